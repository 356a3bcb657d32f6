//! The subject sheet (`extract --subjects SUBJECTS.csv`): anthropometry a
//! lab measured, per subject, overriding what the captures' PROCESSING
//! says (or filling it in when a capture has none).
//!
//! A CSV file with a header row; the first column is `subject` (the name
//! in SUBJECTS:NAMES); the others, any of `knee_width_l_mm`,
//! `knee_width_r_mm`, `ankle_width_l_mm`, `ankle_width_r_mm`,
//! `leg_length_l_mm`, `leg_length_r_mm`, `marker_diameter_mm`, in any
//! order; an empty cell keeps the capture's value.

use std::collections::BTreeMap;

use super::input::Anthropometry;

/// Columns a sheet may have after `subject`.
pub const COLUMNS: [&str; 7] = [
    "knee_width_l_mm",
    "knee_width_r_mm",
    "ankle_width_l_mm",
    "ankle_width_r_mm",
    "leg_length_l_mm",
    "leg_length_r_mm",
    "marker_diameter_mm",
];

/// Subject → column → value (mm).
#[derive(Clone, Debug, Default)]
pub struct SubjectSheet {
    rows: BTreeMap<String, BTreeMap<&'static str, f64>>,
}

impl SubjectSheet {
    /// Parses a sheet; errors name the line and column.
    pub fn parse(text: &str) -> Result<SubjectSheet, String> {
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let Some((_, header)) = lines.next() else {
            return Err("empty: a header row (subject, ...) is needed".into());
        };
        let names: Vec<&str> = header.split(',').map(str::trim).collect();
        if names.first().map(|n| n.eq_ignore_ascii_case("subject")) != Some(true) {
            return Err("line 1: the first column must be `subject`".into());
        }
        let mut columns = Vec::new();
        for n in &names[1..] {
            let Some(c) = COLUMNS.iter().find(|c| c.eq_ignore_ascii_case(n)) else {
                return Err(format!(
                    "line 1: unknown column {n:?} (known: {})",
                    COLUMNS.join(", ")
                ));
            };
            columns.push(*c);
        }
        let mut rows = BTreeMap::new();
        for (i, line) in lines {
            let cells: Vec<&str> = line.split(',').map(str::trim).collect();
            if cells.len() != names.len() {
                return Err(format!(
                    "line {}: {} cells, the header has {}",
                    i + 1,
                    cells.len(),
                    names.len()
                ));
            }
            let mut values = BTreeMap::new();
            for (c, cell) in columns.iter().zip(&cells[1..]) {
                if cell.is_empty() {
                    continue;
                }
                let v: f64 = cell
                    .parse()
                    .map_err(|_| format!("line {}, {c}: {cell:?} is not a number", i + 1))?;
                if !(v.is_finite() && v > 0.0) {
                    return Err(format!(
                        "line {}, {c}: {v} must be a positive length in mm",
                        i + 1
                    ));
                }
                values.insert(*c, v);
            }
            if rows.insert(cells[0].to_string(), values).is_some() {
                return Err(format!(
                    "line {}: subject {:?} appears twice",
                    i + 1,
                    cells[0]
                ));
            }
        }
        Ok(SubjectSheet { rows })
    }

    /// Applies `subject`'s row to `body`; false when the sheet has no row
    /// for it.
    pub fn apply(&self, subject: &str, body: &mut Anthropometry) -> bool {
        let Some(row) = self.rows.get(subject) else {
            return false;
        };
        let set = |slot: &mut Option<f64>, key: &str| {
            if let Some(v) = row.get(key) {
                *slot = Some(*v);
            }
        };
        set(&mut body.knee_width[0], "knee_width_l_mm");
        set(&mut body.knee_width[1], "knee_width_r_mm");
        set(&mut body.ankle_width[0], "ankle_width_l_mm");
        set(&mut body.ankle_width[1], "ankle_width_r_mm");
        set(&mut body.leg_length[0], "leg_length_l_mm");
        set(&mut body.leg_length[1], "leg_length_r_mm");
        if let Some(v) = row.get("marker_diameter_mm") {
            body.marker_diameter = *v;
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sheet_overrides_and_errors_name_the_line() {
        let s = SubjectSheet::parse(
            "subject, knee_width_l_mm, marker_diameter_mm\nS01, 101.5, \nS02,,9.5\n",
        )
        .unwrap();
        let mut b = Anthropometry {
            marker_diameter: 14.0,
            ..Anthropometry::default()
        };
        assert!(s.apply("S01", &mut b));
        assert_eq!((b.knee_width[0], b.marker_diameter), (Some(101.5), 14.0));
        assert!(s.apply("S02", &mut b));
        assert_eq!(b.marker_diameter, 9.5);
        assert!(!s.apply("S03", &mut b));
        assert!(
            SubjectSheet::parse("subject,height\nS01,3")
                .unwrap_err()
                .contains("height")
        );
        assert!(
            SubjectSheet::parse("subject,knee_width_l_mm\nS01,abc")
                .unwrap_err()
                .contains("line 2")
        );
        assert!(
            SubjectSheet::parse("subject,knee_width_l_mm\nS01,-3")
                .unwrap_err()
                .contains("positive")
        );
        assert!(SubjectSheet::parse("").is_err());
    }
}
