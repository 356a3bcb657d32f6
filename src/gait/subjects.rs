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
use std::path::{Path, PathBuf};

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

/// Why a subject sheet's text is refused: the line (counted from 1, as an
/// editor or a spreadsheet numbers them) and, for a cell, its column.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SheetError {
    /// No header row.
    #[error("empty: a header row (subject, ...) is needed")]
    Empty,
    /// The header's first cell is not `subject`.
    #[error(
        "line 1: the first column must be `subject`, not {found:?} (columns are separated by commas, semicolons or tabs)"
    )]
    FirstColumn {
        /// The header's first cell.
        found: String,
    },
    /// The header names a column not in [`COLUMNS`].
    #[error("line 1: unknown column {name:?} (known: {})", COLUMNS.join(", "))]
    UnknownColumn {
        /// The column's name.
        name: String,
    },
    /// A row with more or fewer cells than the header.
    #[error("line {line}: {cells} cells, the header has {header}")]
    Cells {
        /// The line.
        line: usize,
        /// Its cells.
        cells: usize,
        /// The header's.
        header: usize,
    },
    /// A cell that is not a number.
    #[error("line {line}, {column}: {cell:?} is not a number")]
    NotANumber {
        /// The line.
        line: usize,
        /// The column.
        column: &'static str,
        /// The cell.
        cell: String,
    },
    /// A length that is zero, negative or not finite.
    #[error("line {line}, {column}: {value} must be a positive length in mm")]
    NotPositive {
        /// The line.
        line: usize,
        /// The column.
        column: &'static str,
        /// The value.
        value: f64,
    },
    /// A length outside its column's [`column_range`]: another unit, or a
    /// typo.
    #[error(
        "line {line}, {column}: {value:?} mm is outside {} to {} mm{}",
        column_range(column).start(),
        column_range(column).end(),
        metres_hint(*value, column)
    )]
    OutOfRange {
        /// The line.
        line: usize,
        /// The column.
        column: &'static str,
        /// The value, mm.
        value: f64,
    },
    /// A subject with a second row.
    #[error("line {line}: subject {subject:?} appears twice")]
    Duplicate {
        /// The second row's line.
        line: usize,
        /// The subject.
        subject: String,
    },
}

/// The hint for a `value` below `column`'s range that would be in it in
/// metres, or nothing.
fn metres_hint(value: f64, column: &str) -> &'static str {
    let start = *column_range(column).start();
    if value < start && value * 1000.0 >= start {
        " (the sheet's lengths are in mm, not m)"
    } else {
        ""
    }
}

/// Why a subject sheet file cannot be used: the file, and what failed.
///
/// The cause is part of the message and not a
/// [`std::error::Error::source`], so that it shows once whether the error
/// is printed alone or as a chain.
#[derive(Debug, thiserror::Error)]
pub enum SheetFileError {
    /// The file could not be read.
    #[error("{}: cannot read the subject sheet: {io}", file.display())]
    Read {
        /// The file.
        file: PathBuf,
        /// The read's error.
        io: std::io::Error,
    },
    /// The file's text is refused.
    #[error("{}: {error}", file.display())]
    Parse {
        /// The file.
        file: PathBuf,
        /// The line and column, and what is wrong.
        error: SheetError,
    },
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
    pub fn parse(text: &str) -> Result<SubjectSheet, SheetError> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let Some((_, header)) = lines.next() else {
            return Err(SheetError::Empty);
        };
        // The header names no column with a comma, a semicolon or a tab
        // in it: whichever of them it holds separates the cells.
        let delimiter = [',', ';', '\t']
            .into_iter()
            .find(|d| header.contains(*d))
            .unwrap_or(',');
        let names = cells(header, delimiter);
        if names.first().map(|n| n.eq_ignore_ascii_case("subject")) != Some(true) {
            return Err(SheetError::FirstColumn {
                found: names.first().cloned().unwrap_or_default(),
            });
        }
        let mut columns = Vec::new();
        for n in &names[1..] {
            let Some(c) = COLUMNS.iter().find(|c| c.eq_ignore_ascii_case(n)) else {
                return Err(SheetError::UnknownColumn { name: n.clone() });
            };
            columns.push(*c);
        }
        let mut rows = BTreeMap::new();
        for (i, line) in lines {
            let cells = cells(line, delimiter);
            let line = i + 1;
            if cells.len() != names.len() {
                return Err(SheetError::Cells {
                    line,
                    cells: cells.len(),
                    header: names.len(),
                });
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
                let v: f64 = number.parse().map_err(|_| SheetError::NotANumber {
                    line,
                    column: c,
                    cell: cell.clone(),
                })?;
                if !(v.is_finite() && v > 0.0) {
                    return Err(SheetError::NotPositive {
                        line,
                        column: c,
                        value: v,
                    });
                }
                if !column_range(c).contains(&v) {
                    return Err(SheetError::OutOfRange {
                        line,
                        column: c,
                        value: v,
                    });
                }
                values.insert(*c, v);
            }
            if rows.insert(cells[0].clone(), values).is_some() {
                return Err(SheetError::Duplicate {
                    line,
                    subject: cells[0].clone(),
                });
            }
        }
        Ok(SubjectSheet { rows })
    }

    /// Reads and parses ([`SubjectSheet::parse`]) the sheet at `file`;
    /// the error names the file, and the line and column.
    pub fn read(file: &Path) -> Result<SubjectSheet, SheetFileError> {
        let text = std::fs::read_to_string(file).map_err(|io| SheetFileError::Read {
            file: file.to_path_buf(),
            io,
        })?;
        SubjectSheet::parse(&text).map_err(|error| SheetFileError::Parse {
            file: file.to_path_buf(),
            error,
        })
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
        assert_eq!(
            SubjectSheet::parse("subject,height\nS01,3")
                .unwrap_err()
                .to_string(),
            format!(
                "line 1: unknown column \"height\" (known: {})",
                COLUMNS.join(", ")
            )
        );
        assert_eq!(
            SubjectSheet::parse("subject,knee_width_l_mm\nS01,abc")
                .unwrap_err()
                .to_string(),
            "line 2, knee_width_l_mm: \"abc\" is not a number"
        );
        assert_eq!(
            SubjectSheet::parse("subject,knee_width_l_mm\nS01,-3")
                .unwrap_err()
                .to_string(),
            "line 2, knee_width_l_mm: -3 must be a positive length in mm"
        );
        assert_eq!(SubjectSheet::parse("").unwrap_err(), SheetError::Empty);
        assert_eq!(
            SubjectSheet::parse("name\nS01").unwrap_err().to_string(),
            "line 1: the first column must be `subject`, not \"name\" (columns are separated by commas, semicolons or tabs)"
        );
        assert_eq!(
            SubjectSheet::parse("subject\nS01\n\nS01")
                .unwrap_err()
                .to_string(),
            "line 4: subject \"S01\" appears twice"
        );
        assert_eq!(
            SubjectSheet::parse("subject,knee_width_l_mm\nS01,1,2")
                .unwrap_err()
                .to_string(),
            "line 2: 3 cells, the header has 2"
        );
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
        assert_eq!(
            e.to_string(),
            "line 2, knee_width_l_mm: 0.105 mm is outside 40 to 250 mm (the sheet's lengths are in mm, not m)"
        );
        let e = SubjectSheet::parse("subject,leg_length_l_mm\nS01,1e6").unwrap_err();
        assert_eq!(
            e.to_string(),
            "line 2, leg_length_l_mm: 1000000.0 mm is outside 200 to 1500 mm"
        );
    }

    #[test]
    fn a_sheet_file_is_named_with_the_line_and_its_cause_once() {
        let dir = std::env::temp_dir().join(format!("poulaine-sheet-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let missing = dir.join("missing.csv");
        let os = std::fs::read(&missing).unwrap_err().to_string();
        let e = SubjectSheet::read(&missing).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!("{}: cannot read the subject sheet: {os}", missing.display())
        );
        assert!(std::error::Error::source(&e).is_none());
        let bad = dir.join("bad.csv");
        std::fs::write(&bad, "subject,knee_width_l_mm\nS01,abc\n").unwrap();
        assert_eq!(
            SubjectSheet::read(&bad).unwrap_err().to_string(),
            format!(
                "{}: line 2, knee_width_l_mm: \"abc\" is not a number",
                bad.display()
            )
        );
        std::fs::write(&bad, "subject,knee_width_l_mm\nS01,101\n").unwrap();
        assert!(SubjectSheet::read(&bad).is_ok());
        std::fs::remove_dir_all(&dir).ok();
    }
}
