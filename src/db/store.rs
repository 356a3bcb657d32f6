//! The database's files: `CURRENT`, `versions/`, `objects/`, `LOCK`.
//! Objects are content-addressed and immutable; every file appears
//! whole (written to a temporary name, synced, renamed, and the folder
//! synced) or not at all.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use super::DbError;
use super::manifest::{self, Manifest};

/// A database folder.
#[derive(Clone, Debug)]
pub struct Db {
    /// Its root.
    pub root: PathBuf,
}

/// The crash points of a commit, for the fault-injection tests: with
/// `POULAINE_DB_CRASH_AT=n` the process aborts at the n-th point it
/// reaches (as a power cut or `kill -9` would stop it, without unwinding).
pub fn crash_point() {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static REACHED: AtomicUsize = AtomicUsize::new(0);
    let Some(at) = std::env::var("POULAINE_DB_CRASH_AT")
        .ok()
        .and_then(|v| v.parse::<usize>().ok())
    else {
        return;
    };
    if REACHED.fetch_add(1, Ordering::SeqCst) + 1 == at {
        std::process::abort();
    }
}

fn sync_dir(dir: &Path) -> std::io::Result<()> {
    File::open(dir)?.sync_all()
}

/// Writes `bytes` to `path` through a temporary file in the same folder:
/// written, synced, renamed, folder synced; crash points between.
pub(crate) fn write_durably(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = crate::atomic::temporary_path(path);
    let result = (|| {
        let mut f = File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        crash_point();
        std::fs::rename(&tmp, path)?;
        if let Some(dir) = path.parent() {
            sync_dir(dir)?;
        }
        crash_point();
        Ok(())
    })();
    if result.is_err() {
        std::fs::remove_file(&tmp).ok();
    }
    result
}

/// The advisory lock of a writer, held until dropped (the operating
/// system releases it too when the process dies).
#[derive(Debug)]
pub struct Lock {
    _file: File,
}

impl Db {
    /// The database at `root` (not checked: see [`Db::current`]).
    pub fn at(root: &Path) -> Db {
        Db {
            root: root.to_path_buf(),
        }
    }

    fn err(&self, what: impl std::fmt::Display) -> DbError {
        DbError::Store {
            db: self.root.display().to_string(),
            message: what.to_string(),
        }
    }

    /// `versions/`.
    pub fn versions_dir(&self) -> PathBuf {
        self.root.join("versions")
    }

    /// `objects/`.
    pub fn objects_dir(&self) -> PathBuf {
        self.root.join("objects")
    }

    /// The path of object `sha`.
    pub fn object_path(&self, sha: &str) -> PathBuf {
        self.objects_dir().join(format!("{sha}.parquet"))
    }

    /// Whether `root` holds a database (a `CURRENT` file).
    pub fn exists(&self) -> bool {
        self.root.join("CURRENT").is_file()
    }

    /// The highest version whose manifest is in `versions/`, if any.
    pub fn last_manifest(&self) -> Option<u32> {
        std::fs::read_dir(self.versions_dir())
            .ok()?
            .flatten()
            .filter_map(|e| {
                let name = e.file_name().to_string_lossy().to_string();
                (name.ends_with(".json") && !name.starts_with('.'))
                    .then(|| manifest::parse_name(&name))
                    .flatten()
            })
            .max()
    }

    /// An error unless `root` is free for a new database: a folder whose
    /// `CURRENT` is lost but which holds versions is a database, never to
    /// be created again over its history.
    ///
    /// A folder that looks so may instead be a database another writer is
    /// creating right now (its first manifest written, `CURRENT` not yet):
    /// the verdict is taken again under the writers' lock, once that writer
    /// is done. Call `refuse_lost_current_locked` when holding the
    /// lock already.
    pub fn refuse_lost_current(&self) -> Result<(), DbError> {
        if self.refuse_lost_current_locked().is_ok() {
            return Ok(());
        }
        let _lock = self.lock()?;
        self.refuse_lost_current_locked()
    }

    /// [`Db::refuse_lost_current`] for a caller holding the writers' lock.
    pub(crate) fn refuse_lost_current_locked(&self) -> Result<(), DbError> {
        match (self.exists(), self.last_manifest()) {
            (false, Some(last)) => Err(self.err(format!(
                "CURRENT is missing, but versions/ holds manifests up to {} (versions/{}): \
                 this is a database whose CURRENT was lost, not a new one; \
                 `poulaine db repair {}` makes its latest sound version current",
                manifest::file_name(last).trim_end_matches(".json"),
                manifest::file_name(last),
                self.root.display()
            ))),
            _ => Ok(()),
        }
    }

    /// Creates the folders (not the first version).
    pub(crate) fn create_layout(&self) -> Result<(), DbError> {
        for d in [self.root.clone(), self.versions_dir(), self.objects_dir()] {
            std::fs::create_dir_all(&d)
                .map_err(|e| self.err(format!("cannot create {}: {e}", d.display())))?;
        }
        Ok(())
    }

    /// Takes the writers' lock (`LOCK`), waiting for another writer to
    /// finish (saying so on stderr, with the holder's process id and
    /// since when), then records who holds it and removes the temporary
    /// files that killed writers left (no other writer can be at work).
    pub fn lock(&self) -> Result<Lock, DbError> {
        let path = self.root.join("LOCK");
        let mut file = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .read(true)
            .write(true)
            .open(&path)
            .map_err(|e| self.err(format!("cannot open {}: {e}", path.display())))?;
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                let holder = std::fs::read_to_string(&path).unwrap_or_default();
                let holder = holder.trim();
                eprintln!(
                    "note: {}: another writer holds the lock ({}); waiting for it to finish",
                    path.display(),
                    if holder.is_empty() {
                        "who, it does not say"
                    } else {
                        holder
                    }
                );
                file.lock()
                    .map_err(|e| self.err(format!("cannot lock {}: {e}", path.display())))?;
            }
            Err(std::fs::TryLockError::Error(e)) => {
                return Err(self.err(format!("cannot lock {}: {e}", path.display())));
            }
        }
        let me = format!("pid {} since {}\n", std::process::id(), manifest::now_utc());
        // Who holds it is a courtesy to a waiting writer: not worth failing for.
        let _ = file.set_len(0).and_then(|()| file.write_all(me.as_bytes()));
        self.remove_leftovers();
        Ok(Lock { _file: file })
    }

    /// Removes the temporary files of interrupted writes (hidden
    /// `.NAME.PID.tmp` files in the database's folders). Only under the
    /// lock: a live writer's temporary files are its own.
    fn remove_leftovers(&self) {
        for dir in [self.root.clone(), self.versions_dir(), self.objects_dir()] {
            let Ok(entries) = std::fs::read_dir(&dir) else {
                continue;
            };
            for e in entries.flatten() {
                let name = e.file_name().to_string_lossy().to_string();
                if name.starts_with('.') && name.ends_with(".tmp") {
                    let _ = std::fs::remove_file(e.path());
                }
            }
        }
    }

    /// The current version (`CURRENT`).
    pub fn current(&self) -> Result<u32, DbError> {
        let path = self.root.join("CURRENT");
        let text = std::fs::read_to_string(&path).map_err(|e| {
            if e.kind() == std::io::ErrorKind::NotFound {
                self.err(
                    "not a poulaine database (no CURRENT file; make one with `poulaine db init`)",
                )
            } else {
                self.err(format!("cannot read {}: {e}", path.display()))
            }
        })?;
        let v = manifest::parse_name(&text).ok_or_else(|| {
            self.err(format!(
                "CURRENT holds {:?}, not a version name",
                text.trim()
            ))
        })?;
        if !self.versions_dir().join(manifest::file_name(v)).is_file() {
            let last = self.last_manifest();
            let what = match last {
                Some(l) if v > l => format!(
                    "past the last manifest {}",
                    manifest::file_name(l).trim_end_matches(".json")
                ),
                Some(_) => "which has no manifest".to_string(),
                None => "but versions/ holds no manifest".to_string(),
            };
            return Err(self.err(format!(
                "CURRENT names v{v:04}, {what}; `poulaine db repair {}` makes the latest sound version current",
                self.root.display()
            )));
        }
        Ok(v)
    }

    /// Makes `version` current, atomically.
    pub(crate) fn set_current(&self, version: u32) -> Result<(), DbError> {
        let name = manifest::file_name(version);
        let text = format!("{}\n", name.trim_end_matches(".json"));
        write_durably(&self.root.join("CURRENT"), text.as_bytes())
            .map_err(|e| self.err(format!("cannot replace CURRENT: {e}")))
    }

    /// The manifest of `version`.
    pub fn manifest(&self, version: u32) -> Result<Manifest, DbError> {
        let path = self.versions_dir().join(manifest::file_name(version));
        let bytes = std::fs::read(&path).map_err(|e| {
            self.err(format!(
                "version {version}: cannot read {}: {e}",
                path.display()
            ))
        })?;
        let m: Manifest = serde_json::from_slice(&bytes)
            .map_err(|e| self.err(format!("{}: not a manifest: {e}", path.display())))?;
        if m.format != manifest::FORMAT {
            return Err(self.err(format!(
                "{}: format {:?}, not {:?}",
                path.display(),
                m.format,
                manifest::FORMAT
            )));
        }
        if m.format_version > manifest::FORMAT_VERSION {
            return Err(self.err(format!(
                "{}: format version {} is newer than this poulaine reads ({}); upgrade poulaine",
                path.display(),
                m.format_version,
                manifest::FORMAT_VERSION
            )));
        }
        if m.version != version {
            return Err(self.err(format!(
                "{}: says it is version {}",
                path.display(),
                m.version
            )));
        }
        Ok(m)
    }

    /// Writes the manifest of a new version; refuses to replace one that
    /// a current version could refer to.
    pub(crate) fn write_manifest(&self, m: &Manifest) -> Result<(), DbError> {
        let path = self.versions_dir().join(manifest::file_name(m.version));
        let mut bytes = serde_json::to_vec_pretty(m).map_err(|e| self.err(e))?;
        bytes.push(b'\n');
        write_durably(&path, &bytes)
            .map_err(|e| self.err(format!("cannot write {}: {e}", path.display())))
    }

    /// Stores `bytes` as an object and returns its sha256, and whether it
    /// was written (false: an object with these bytes was there).
    pub(crate) fn put_object(&self, bytes: &[u8]) -> Result<(String, bool), DbError> {
        let sha = crate::hash::sha256_hex(bytes);
        let path = self.object_path(&sha);
        if let Ok(existing) = std::fs::read(&path)
            && crate::hash::sha256_hex(&existing) == sha
        {
            return Ok((sha, false));
        }
        write_durably(&path, bytes)
            .map_err(|e| self.err(format!("cannot write object {}: {e}", path.display())))?;
        Ok((sha, true))
    }

    /// The bytes of object `sha`, checked against their hash.
    pub fn get_object(&self, sha: &str) -> Result<Vec<u8>, DbError> {
        let path = self.object_path(sha);
        let bytes = std::fs::read(&path).map_err(|e| DbError::Object {
            db: self.root.display().to_string(),
            object: sha.to_string(),
            message: if e.kind() == std::io::ErrorKind::NotFound {
                format!("missing ({} does not exist)", path.display())
            } else {
                format!("cannot read {}: {e}", path.display())
            },
        })?;
        let got = crate::hash::sha256_hex(&bytes);
        if got != sha {
            return Err(DbError::Object {
                db: self.root.display().to_string(),
                object: sha.to_string(),
                message: format!("corrupted: its bytes hash to {got}"),
            });
        }
        Ok(bytes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A database being created by another writer (its first manifest
    /// written, CURRENT not yet) is waited for under the lock, not taken
    /// for one whose CURRENT was lost; a lost CURRENT is still refused.
    #[test]
    fn a_database_being_created_is_not_taken_for_a_lost_one() {
        let root = std::env::temp_dir().join(format!("poulaine-lost-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let made = crate::db::init(&root).unwrap();
        let current = root.join("CURRENT");
        let kept = std::fs::read(&current).unwrap();
        std::fs::remove_file(&current).unwrap();
        // CURRENT lost, nobody writing: refused.
        assert!(made.refuse_lost_current().is_err());
        // A writer holds the lock and puts CURRENT back a moment later.
        let (tx, rx) = std::sync::mpsc::channel();
        let writer = {
            let (db, current, kept) = (Db::at(&root), current.clone(), kept.clone());
            std::thread::spawn(move || {
                let lock = db.lock().unwrap();
                tx.send(()).unwrap();
                std::thread::sleep(std::time::Duration::from_millis(300));
                std::fs::write(&current, &kept).unwrap();
                drop(lock);
            })
        };
        rx.recv().unwrap();
        assert!(Db::at(&root).refuse_lost_current().is_ok());
        writer.join().unwrap();
        std::fs::remove_dir_all(&root).unwrap();
    }
}
