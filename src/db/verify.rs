//! `db verify`: every version, every object's hash, every table's schema
//! and row count; what is wrong is named.

use crate::tables::rows::{ModelRow, WalkRow};
use std::collections::HashSet;

use super::manifest::{self, TABLES};
use super::read::read_table_noting;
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
            match read_table_noting(db, &m, t, &mut r.notes) {
                Err(e) => r.problems.push(format!("version {v}: {e}")),
                Ok(f) if matches!(t, "walks" | "models") => {
                    let ids: Vec<String> = if t == "walks" {
                        WalkRow::decode(&f).map(|r| r.into_iter().map(|w| w.walk).collect())
                    } else {
                        ModelRow::decode(&f).map(|r| r.into_iter().map(|m| m.walk).collect())
                    }
                    .unwrap_or_default();
                    {
                        let mut seen = HashSet::new();
                        let twice: std::collections::BTreeSet<&str> = ids
                            .iter()
                            .filter(|w| !seen.insert(w.as_str()))
                            .map(String::as_str)
                            .collect();
                        if !twice.is_empty() {
                            r.problems.push(format!(
                                "version {v}: table {t}: {} walk ids appear more than once (a walk is stored once), e.g. {}",
                                twice.len(),
                                twice.iter().next().copied().unwrap_or_default()
                            ));
                        }
                    }
                }
                Ok(_) => {}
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
    // An object shared by several versions is tolerated once.
    let mut said = HashSet::new();
    r.notes.retain(|n| said.insert(n.clone()));
    Ok(r)
}
