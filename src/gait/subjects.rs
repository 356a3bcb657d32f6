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

/// The range each column's values may take, mm: a toddler's to the
/// largest adult's, with margin (AL 288-1's reconstructed leg is about
/// 530 mm). Beyond, the value is in another unit or a typo, and would
/// move every joint centre made from it.
pub fn column_range(column: &str) -> std::ops::RangeInclusive<f64> {
    match column {
        "knee_width_l_mm" | "knee_width_r_mm" => 40.0..=250.0,
        "ankle_width_l_mm" | "ankle_width_r_mm" => 30.0..=200.0,
        "leg_length_l_mm" | "leg_length_r_mm" => 200.0..=1500.0,
        _ => 2.0..=40.0,
    }
}

/// The cells of one line of a sheet split at `delimiter`: surrounding
/// spaces trimmed, a cell in double quotes unquoted (`""` inside it is a
/// quote, and the delimiter inside it is text).
fn cells(line: &str, delimiter: char) -> Vec<String> {
    let mut out = Vec::new();
    let mut cell = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(ch) = chars.next() {
        match ch {
            '"' if quoted && chars.peek() == Some(&'"') => {
                cell.push('"');
                chars.next();
            }
            '"' if quoted => quoted = false,
            '"' if cell.trim().is_empty() => {
                cell.clear();
                quoted = true;
            }
            c if c == delimiter && !quoted => out.push(std::mem::take(&mut cell)),
            c => cell.push(c),
        }
    }
    out.push(cell);
    out.into_iter().map(|c| c.trim().to_string()).collect()
}

/// Subject → column → value (mm).
#[derive(Clone, Debug, Default)]
pub struct SubjectSheet {
    rows: BTreeMap<String, BTreeMap<&'static str, f64>>,
}

impl SubjectSheet {
    /// Parses a sheet as spreadsheets save it: comma-separated, or
    /// semicolon-separated with decimal commas (a European Excel's
    /// "CSV"), or tab-separated; a UTF-8 byte-order mark ignored; cells
    /// in double quotes unquoted. Errors name the line and column.
    pub fn parse(text: &str) -> Result<SubjectSheet, String> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let Some((_, header)) = lines.next() else {
            return Err("empty: a header row (subject, ...) is needed".into());
        };
        // The header names no column with a comma, a semicolon or a tab
        // in it: whichever of them it holds separates the cells.
        let delimiter = [',', ';', '\t']
            .into_iter()
            .find(|d| header.contains(*d))
            .unwrap_or(',');
        let names = cells(header, delimiter);
        if names.first().map(|n| n.eq_ignore_ascii_case("subject")) != Some(true) {
            return Err(format!(
                "line 1: the first column must be `subject`, not {:?} (columns are separated by commas, semicolons or tabs)",
                names.first().map(String::as_str).unwrap_or_default()
            ));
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
            let cells = cells(line, delimiter);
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
                // A decimal comma, where commas do not separate cells.
                let number = if delimiter == ',' {
                    cell.clone()
                } else {
                    cell.replace(',', ".")
                };
                let v: f64 = number
                    .parse()
                    .map_err(|_| format!("line {}, {c}: {cell:?} is not a number", i + 1))?;
                if !(v.is_finite() && v > 0.0) {
                    return Err(format!(
                        "line {}, {c}: {v} must be a positive length in mm",
                        i + 1
                    ));
                }
                let range = column_range(c);
                if !range.contains(&v) {
                    return Err(format!(
                        "line {}, {c}: {v:?} mm is outside {} to {} mm{}",
                        i + 1,
                        range.start(),
                        range.end(),
                        if v < *range.start() && v * 1000.0 >= *range.start() {
                            " (the sheet's lengths are in mm, not m)"
                        } else {
                            ""
                        }
                    ));
                }
                values.insert(*c, v);
            }
            if rows.insert(cells[0].clone(), values).is_some() {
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

    #[test]
    fn sheets_as_spreadsheets_save_them_and_values_in_the_wrong_unit() {
        // A byte-order mark, semicolons and decimal commas, quotes.
        let s = SubjectSheet::parse(
            "\u{feff}subject;knee_width_l_mm;marker_diameter_mm\r\n\"S01\";101,5;14\r\n",
        )
        .unwrap();
        let mut b = Anthropometry::default();
        assert!(s.apply("S01", &mut b));
        assert_eq!((b.knee_width[0], b.marker_diameter), (Some(101.5), 14.0));
        let s = SubjectSheet::parse("subject\tknee_width_r_mm\n\"Doe, J\"\t99\n").unwrap();
        assert!(s.apply("Doe, J", &mut b));
        assert_eq!(b.knee_width[1], Some(99.0));
        // 0.105 (metres) and 1e6 are refused, naming the line and column.
        let e = SubjectSheet::parse("subject,knee_width_l_mm\nS01,0.105").unwrap_err();
        assert!(
            e.contains("line 2") && e.contains("knee_width_l_mm") && e.contains("not m"),
            "{e}"
        );
        let e = SubjectSheet::parse("subject,leg_length_l_mm\nS01,1e6").unwrap_err();
        assert!(e.contains("outside"), "{e}");
    }
}
