//! Outputs that appear whole or not at all: written to a temporary file in
//! the destination's folder, flushed to disk, then renamed into place.

use std::fs::{self, File};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// The temporary path used while `path` is being written: a hidden file in
/// the same folder (so the final rename stays on one file system).
pub fn temporary_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".to_string());
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

/// Writes `bytes` to `path` atomically: on any error the destination is left
/// as it was and the temporary file is removed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let tmp = temporary_path(path);
    let result = (|| {
        let mut f = File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// The name of the seal a [`FolderWriter`] leaves last in its folder: which
/// files belong together, with their sha256, so that a reader can tell a
/// whole folder from one a killed writer left mixed.
pub const SEAL: &str = "poulaine-tables.json";

/// One file of a folder written as a unit.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize, PartialEq, Eq)]
pub struct SealedFile {
    /// The file's name in the folder.
    pub file: String,
    /// The sha256 of its bytes.
    pub sha256: String,
}

/// The seal's content.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Seal {
    /// What wrote the folder (`poulaine 0.1.0 extract`).
    pub written_by: String,
    /// The files that belong together.
    pub files: Vec<SealedFile>,
}

/// A folder of outputs written as one unit, with the seal [`SEAL`] naming
/// its files last. A folder that does not exist yet appears whole or not
/// at all: the files are written into a hidden staging folder beside it,
/// renamed into place by [`FolderWriter::finish`]. Into an existing folder
/// (which may hold other files of the user's, left alone), each file is
/// written to a temporary name and kept there until `finish`, which
/// removes the old seal, renames them all into place and writes the new
/// seal last: an error before `finish` leaves the previous output as it
/// was, and a writer killed within it leaves no seal, so [`read_sealed`]
/// refuses the folder. A file named [`SEAL`] that is not poulaine's is
/// never replaced.
#[derive(Debug)]
pub struct FolderWriter {
    dir: PathBuf,
    staging: Option<PathBuf>,
    written_by: String,
    files: Vec<SealedFile>,
    /// Into an existing folder: each file's temporary and final paths,
    /// until `finish`.
    pending: Vec<(PathBuf, PathBuf)>,
}

impl FolderWriter {
    /// Starts writing the folder `dir`; `written_by` names the writer in
    /// the seal (`poulaine 0.1.0 extract`).
    pub fn new(dir: &Path, written_by: &str) -> io::Result<FolderWriter> {
        let staging = if dir.exists() {
            let seal = dir.join(SEAL);
            if seal.exists()
                && fs::read(&seal)
                    .ok()
                    .and_then(|b| serde_json::from_slice::<Seal>(&b).ok())
                    .is_none()
            {
                return Err(io::Error::other(format!(
                    "{} is there and is not poulaine's seal: poulaine will not replace it (write into another folder)",
                    seal.display()
                )));
            }
            None
        } else {
            if let Some(parent) = dir.parent().filter(|p| !p.as_os_str().is_empty()) {
                fs::create_dir_all(parent)?;
            }
            let staging = temporary_path(dir);
            let _ = fs::remove_dir_all(&staging);
            fs::create_dir_all(&staging)?;
            Some(staging)
        };
        Ok(FolderWriter {
            dir: dir.to_path_buf(),
            staging,
            written_by: written_by.to_string(),
            files: Vec::new(),
            pending: Vec::new(),
        })
    }

    /// Writes file `name` with `write`, which is given the path to write
    /// it to (a temporary one): a file written in parts (row groups of a
    /// long table) need never be whole in memory.
    pub fn write_with(
        &mut self,
        name: &str,
        write: impl FnOnce(&Path) -> io::Result<()>,
    ) -> io::Result<()> {
        let path = match &self.staging {
            Some(s) => s.join(name),
            None => temporary_path(&self.dir.join(name)),
        };
        let result = (|| {
            write(&path)?;
            File::open(&path)?.sync_all()?;
            sha256_of_file(&path)
        })();
        match result {
            Ok(sha256) => {
                if self.staging.is_none() {
                    self.pending.push((path, self.dir.join(name)));
                }
                self.files.push(SealedFile {
                    file: name.to_string(),
                    sha256,
                });
                Ok(())
            }
            Err(e) => {
                let _ = fs::remove_file(&path);
                Err(e)
            }
        }
    }

    /// Writes file `name` with `bytes`.
    pub fn write(&mut self, name: &str, bytes: &[u8]) -> io::Result<()> {
        self.write_with(name, |p| write_synced(p, bytes))
    }

    /// Writes the seal and puts the folder in place.
    pub fn finish(mut self) -> io::Result<()> {
        let seal = Seal {
            written_by: self.written_by.clone(),
            files: std::mem::take(&mut self.files),
        };
        let mut bytes = serde_json::to_vec_pretty(&seal).map_err(io::Error::other)?;
        bytes.push(b'\n');
        match self.staging.take() {
            Some(staging) => {
                let result = write_synced(&staging.join(SEAL), &bytes)
                    .and_then(|()| fs::rename(&staging, &self.dir));
                if result.is_err() {
                    let _ = fs::remove_dir_all(&staging);
                }
                result
            }
            None => {
                // Whole (the old output) until the seal goes, unsealed while
                // the files are renamed in, whole (the new) with the seal.
                match fs::remove_file(self.dir.join(SEAL)) {
                    Err(e) if e.kind() != io::ErrorKind::NotFound => return Err(e),
                    _ => {}
                }
                for (tmp, path) in std::mem::take(&mut self.pending) {
                    fs::rename(&tmp, &path)?;
                }
                write_atomic(&self.dir.join(SEAL), &bytes)
            }
        }
    }
}

impl Drop for FolderWriter {
    /// A writer dropped unfinished (an error on the way) leaves no staging
    /// folder and no temporary file behind, and the previous output as it
    /// was.
    fn drop(&mut self) {
        if let Some(staging) = &self.staging {
            let _ = fs::remove_dir_all(staging);
        }
        for (tmp, _) in &self.pending {
            let _ = fs::remove_file(tmp);
        }
    }
}

fn sha256_of_file(path: &Path) -> io::Result<String> {
    use sha2::Digest;
    use std::io::Read;
    let mut f = File::open(path)?;
    let mut h = sha2::Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    loop {
        let n = f.read(&mut buf)?;
        if n == 0 {
            break;
        }
        h.update(&buf[..n]);
    }
    Ok(format!("{:x}", h.finalize()))
}

fn write_synced(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let mut f = File::create(path)?;
    f.write_all(bytes)?;
    f.sync_all()
}

/// The files `names` of a folder a [`FolderWriter`] wrote, checked against
/// its seal: each one listed there, its bytes hashing as the seal says.
/// The error says what is wrong in words a user can act on.
pub fn read_sealed(dir: &Path, names: &[&str]) -> Result<Vec<Vec<u8>>, String> {
    let seal_path = dir.join(SEAL);
    let text = match fs::read(&seal_path) {
        Ok(t) => t,
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            return Err(format!(
                "{}: no {SEAL}, so its tables may not belong together (a writer was interrupted, or an older poulaine wrote the folder); write it again",
                dir.display()
            ));
        }
        Err(e) => return Err(format!("{}: cannot read: {e}", seal_path.display())),
    };
    let seal: Seal = serde_json::from_slice(&text)
        .map_err(|e| format!("{}: not a seal: {e}", seal_path.display()))?;
    names
        .iter()
        .map(|name| {
            let entry = seal
                .files
                .iter()
                .find(|f| f.file == *name)
                .ok_or_else(|| format!("{}: {SEAL} does not list {name}", dir.display()))?;
            let path = dir.join(name);
            let bytes = fs::read(&path).map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
            if crate::hash::sha256_hex(&bytes) != entry.sha256 {
                return Err(format!(
                    "{}: not the file {SEAL} lists (another run replaced it, or it was edited); the folder's tables do not belong together, write it again",
                    path.display()
                ));
            }
            Ok(bytes)
        })
        .collect()
}
