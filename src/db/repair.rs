//! `db repair`: a database whose `CURRENT` was lost, or points where no
//! manifest is, gets its latest sound version made current again. Nothing
//! else is touched: manifests and objects are immutable, and a version
//! that does not read back whole is passed over, not mended.

use super::manifest::{self, TABLES};
use super::read::read_table;
use super::{Db, DbError};

/// What [`repair`] did, one line each: the versions passed over and why,
/// then what `CURRENT` now names.
pub fn repair(db: &Db) -> Result<Vec<String>, DbError> {
    let _lock = db.lock()?;
    let last = db.last_manifest().ok_or_else(|| DbError::Store {
        db: db.root.display().to_string(),
        message: "versions/ holds no manifest: not a poulaine database (make one with `poulaine db init`)".into(),
    })?;
    let mut lines = Vec::new();
    let reads_back = |v: u32| {
        db.manifest(v).and_then(|m| {
            TABLES
                .iter()
                .try_for_each(|t| read_table(db, &m, t).map(|_| ()))
        })
    };
    // A sound CURRENT stays: a manifest above it is an interrupted commit's,
    // not a version to make current.
    if let Ok(v) = db.current()
        && reads_back(v).is_ok()
    {
        lines.push(format!(
            "CURRENT names v{v:04}, which reads back whole: nothing to repair{}",
            if last > v {
                format!(" (the manifests above it, up to v{last:04}, are interrupted commits'; the next commit replaces them)")
            } else {
                String::new()
            }
        ));
        return Ok(lines);
    }
    for v in (0..=last).rev() {
        match reads_back(v) {
            Err(e) => lines.push(format!("v{v:04} passed over: {e}",)),
            Ok(()) => {
                let name = manifest::file_name(v);
                db.set_current(v)?;
                lines.push(format!(
                    "CURRENT now names v{v:04} (versions/{name}), the latest version that reads back whole"
                ));
                return Ok(lines);
            }
        }
    }
    Err(DbError::Store {
        db: db.root.display().to_string(),
        message: format!(
            "no version reads back whole ({}); CURRENT left as it was",
            lines.join("; ")
        ),
    })
}
