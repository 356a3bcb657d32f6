//! Parquet tables with their schemas (`schemas/tables/*.json`): columns,
//! types, units and nullability, checked before every write; files
//! appear whole or not at all.

use std::path::Path;

use polars::prelude::{Column, DataFrame, ParquetWriter};
use serde::Deserialize;

/// One column of a table schema.
#[derive(Clone, Debug, Deserialize)]
pub struct ColumnSchema {
    /// Column name (scripts read it: never renamed).
    pub name: String,
    /// "string", "float64", "int64" or "bool".
    #[serde(rename = "type")]
    pub dtype: String,
    /// Unit, if any.
    pub unit: Option<String>,
    /// Whether nulls are allowed.
    pub nullable: bool,
}

/// A table schema.
#[derive(Clone, Debug, Deserialize)]
pub struct TableSchema {
    /// Table name.
    pub table: String,
    /// Columns in order.
    pub columns: Vec<ColumnSchema>,
}

/// The schema of table `name`, embedded from `schemas/tables/`.
pub fn schema(name: &str) -> Option<TableSchema> {
    let text = match name {
        "trials" => include_str!("../schemas/tables/trials.json"),
        "markers" => include_str!("../schemas/tables/markers.json"),
        "events" => include_str!("../schemas/tables/events.json"),
        "cycles" => include_str!("../schemas/tables/cycles.json"),
        "poulaines" => include_str!("../schemas/tables/poulaines.json"),
        _ => return None,
    };
    serde_json::from_str(text).ok()
}

/// The values of one column.
#[derive(Clone, Debug)]
pub enum Values {
    /// Strings.
    Str(Vec<String>),
    /// Nullable strings.
    OptStr(Vec<Option<String>>),
    /// Floats.
    F64(Vec<f64>),
    /// Nullable floats.
    OptF64(Vec<Option<f64>>),
    /// Integers.
    I64(Vec<i64>),
    /// Booleans.
    Bool(Vec<bool>),
}

impl Values {
    fn len(&self) -> usize {
        match self {
            Values::Str(v) => v.len(),
            Values::OptStr(v) => v.len(),
            Values::F64(v) => v.len(),
            Values::OptF64(v) => v.len(),
            Values::I64(v) => v.len(),
            Values::Bool(v) => v.len(),
        }
    }

    fn dtype(&self) -> (&'static str, bool) {
        match self {
            Values::Str(_) => ("string", false),
            Values::OptStr(_) => ("string", true),
            Values::F64(_) => ("float64", false),
            Values::OptF64(_) => ("float64", true),
            Values::I64(_) => ("int64", false),
            Values::Bool(_) => ("bool", false),
        }
    }

    fn column(&self, name: &str) -> Column {
        let n = name.into();
        match self {
            Values::Str(v) => Column::new(n, v),
            Values::OptStr(v) => Column::new(n, v),
            Values::F64(v) => Column::new(n, v),
            Values::OptF64(v) => Column::new(n, v),
            Values::I64(v) => Column::new(n, v),
            Values::Bool(v) => Column::new(n, v),
        }
    }
}

/// A table to write: named columns in the schema's order.
#[derive(Clone, Debug)]
pub struct Table {
    /// Schema name.
    pub name: &'static str,
    /// Columns.
    pub columns: Vec<(&'static str, Values)>,
}

/// Why a table could not be written.
#[derive(Debug, thiserror::Error)]
pub enum TableError {
    /// The table does not match its schema.
    #[error("table {table} does not match schemas/tables/{table}.json: {message}")]
    Schema {
        /// Table name.
        table: String,
        /// What differs.
        message: String,
    },
    /// Writing failed.
    #[error("{path}: {message}")]
    Write {
        /// The file.
        path: String,
        /// What failed.
        message: String,
    },
}

/// Checks `t` against its schema: the same columns in the same order,
/// of the same types; a column that may not hold nulls has no null.
pub fn check(t: &Table) -> Result<(), TableError> {
    let fail = |message: String| TableError::Schema {
        table: t.name.to_string(),
        message,
    };
    let s = schema(t.name).ok_or_else(|| fail("no such schema".into()))?;
    let names: Vec<&str> = t.columns.iter().map(|(n, _)| *n).collect();
    let want: Vec<&str> = s.columns.iter().map(|c| c.name.as_str()).collect();
    if names != want {
        return Err(fail(format!("columns {names:?}, schema {want:?}")));
    }
    let rows = t.columns.first().map_or(0, |(_, v)| v.len());
    for ((name, values), c) in t.columns.iter().zip(&s.columns) {
        let (dtype, nullable) = values.dtype();
        if dtype != c.dtype {
            return Err(fail(format!("{name} is {dtype}, schema says {}", c.dtype)));
        }
        if nullable && !c.nullable {
            let has_null = match values {
                Values::OptStr(v) => v.iter().any(Option::is_none),
                Values::OptF64(v) => v.iter().any(Option::is_none),
                _ => false,
            };
            if has_null {
                return Err(fail(format!(
                    "{name} holds nulls, the schema does not allow them"
                )));
            }
        }
        if values.len() != rows {
            return Err(fail(format!(
                "{name} has {} rows, the others {rows}",
                values.len()
            )));
        }
    }
    Ok(())
}

/// Writes `t` to `path` as Parquet (zstd), after [`check`], through a
/// temporary file renamed into place.
pub fn write_parquet(t: &Table, path: &Path) -> Result<(), TableError> {
    check(t)?;
    let err = |message: String| TableError::Write {
        path: path.display().to_string(),
        message,
    };
    let rows = t.columns.first().map_or(0, |(_, v)| v.len());
    let columns: Vec<Column> = t.columns.iter().map(|(n, v)| v.column(n)).collect();
    let mut df = DataFrame::new(rows, columns).map_err(|e| err(e.to_string()))?;
    let tmp = crate::atomic::temporary_path(path);
    let result = (|| -> Result<(), String> {
        let file = std::fs::File::create(&tmp).map_err(|e| e.to_string())?;
        let mut w = std::io::BufWriter::new(file);
        ParquetWriter::new(&mut w)
            .finish(&mut df)
            .map_err(|e| e.to_string())?;
        let file = w.into_inner().map_err(|e| e.to_string())?;
        file.sync_all().map_err(|e| e.to_string())?;
        std::fs::rename(&tmp, path).map_err(|e| e.to_string())
    })();
    if result.is_err() {
        std::fs::remove_file(&tmp).ok();
    }
    result.map_err(err)
}

/// Writes each of `tables` as `dir/<name>.parquet`, creating `dir`.
pub fn write_all(dir: &Path, tables: &[Table]) -> Result<(), TableError> {
    std::fs::create_dir_all(dir).map_err(|e| TableError::Write {
        path: dir.display().to_string(),
        message: format!("cannot create the folder: {e}"),
    })?;
    for t in tables {
        write_parquet(t, &dir.join(format!("{}.parquet", t.name)))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_schema_parses_and_a_wrong_table_is_refused() {
        for name in ["trials", "markers", "events", "cycles", "poulaines"] {
            let s = schema(name).unwrap();
            assert_eq!(s.table, name);
        }
        let t = Table {
            name: "events",
            columns: vec![
                ("trial", Values::Str(vec!["a".into()])),
                ("label", Values::F64(vec![1.0])),
            ],
        };
        assert!(check(&t).is_err());
    }
}
