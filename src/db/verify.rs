//! `db verify`: every version, every object's hash, every table's schema
//! and row count; what is wrong is named.

use std::collections::HashSet;

use super::manifest::{self, TABLES};
use super::read::read_table;
use super::{Db, DbError};

/// What `verify` found.
#[derive(Clone, Debug, Default)]
pub struct Report {
    /// Versions checked.
    pub versions: usize,
    /// Distinct objects checked.
    pub objects: usize,
    /// What is wrong (empty: the database is sound).
    pub problems: Vec<String>,
    /// What is odd but harmless (leftovers of an interrupted commit).
    pub notes: Vec<String>,
}

/// Checks every version of `db` up to the current one.
pub fn verify(db: &Db) -> Result<Report, DbError> {
    let current = db.current()?;
    let mut r = Report::default();
    let mut checked: HashSet<String> = HashSet::new();
    for v in 0..=current {
        r.versions += 1;
        let m = match db.manifest(v) {
            Ok(m) => m,
            Err(e) => {
                r.problems.push(format!("version {v}: {e}"));
                continue;
            }
        };
        let want_parent = v.checked_sub(1);
        if m.parent != want_parent {
            r.problems.push(format!(
                "version {v}: parent {:?}, expected {:?}",
                m.parent, want_parent
            ));
        }
        let mut shas = HashSet::new();
        for s in &m.sources {
            if !shas.insert(&s.sha256) {
                r.problems
                    .push(format!("version {v}: source {} is listed twice", s.path));
            }
        }
        for t in TABLES {
            let Some(entry) = m.tables.get(t) else {
                r.problems.push(format!("version {v}: no table {t}"));
                continue;
            };
            // Each object once for its hash; each version's tables whole
            // for schemas and row counts.
            for p in &entry.parts {
                if checked.insert(p.object.clone()) {
                    r.objects += 1;
                }
            }
            if let Err(e) = read_table(db, &m, t) {
                r.problems.push(format!("version {v}: {e}"));
            }
        }
    }
    // Leftovers: manifests beyond CURRENT and temporary files are what an
    // interrupted commit leaves; the next commit overwrites them.
    for (dir, what) in [
        (db.versions_dir(), "manifest"),
        (db.objects_dir(), "object"),
    ] {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            r.problems.push(format!("{} is missing", dir.display()));
            continue;
        };
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().to_string();
            if name.starts_with('.') || name.contains(".tmp") {
                r.notes.push(format!(
                    "{}: a temporary file of an interrupted write (harmless)",
                    e.path().display()
                ));
            } else if what == "manifest"
                && let Some(n) = manifest::parse_name(&name)
                && n > current
            {
                r.notes.push(format!(
                    "{}: a manifest beyond CURRENT (v{current:04}) left by an interrupted commit; the next commit replaces it",
                    e.path().display()
                ));
            }
        }
    }
    Ok(r)
}
