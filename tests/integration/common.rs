//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// `shared/data/c3d`, the public corpus with reference values. Tests fail
/// loudly when it is missing: CI lays it beside the checkout.
pub fn corpus_dir() -> PathBuf {
    let dir = match std::env::var_os("POULAINE_SHARED") {
        Some(s) => PathBuf::from(s).join("data/c3d"),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data/c3d"),
    };
    assert!(
        dir.join("reference.json").is_file(),
        "the C3D corpus is missing: expected {} (set POULAINE_SHARED to the shared/ folder)",
        dir.display()
    );
    dir
}

/// The parsed `reference.json`.
pub fn reference() -> serde_json::Value {
    let p = corpus_dir().join("reference.json");
    let text = std::fs::read_to_string(&p).expect("read reference.json");
    serde_json::from_str(&text).expect("parse reference.json")
}

/// Every corpus file entry.
pub fn entries() -> Vec<serde_json::Value> {
    reference()["files"].as_array().expect("files").clone()
}

/// Tolerance of the corpus README: 1e-3 in file units or 1e-6 relative.
pub fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-3_f64.max(1e-6 * b.abs())
}

/// Runs the independent reader `reader` ("ezc3d" or "pyc3d", through
/// `tests/interop/read_c3d.py`) over `files`: one JSON object per file.
pub fn read_with(reader: &str, files: &[PathBuf]) -> Vec<serde_json::Value> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/interop/read_c3d.py");
    let python = std::env::var("POULAINE_PYTHON").unwrap_or_else(|_| "python3".to_string());
    let out = Command::new(python)
        .arg(&script)
        .arg(reader)
        .args(files)
        .output()
        .expect("run python3 (install: pip install -r tests/python-requirements.txt)");
    assert!(
        out.status.success(),
        "{reader} reader failed (pip install -r tests/python-requirements.txt): {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// The project's root folder.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The stdout of `o`, asserting it succeeded (its stdout and stderr in
/// the failure message).
pub fn ok(o: &std::process::Output) -> String {
    assert!(
        o.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).to_string()
}

/// `p` as a command-line argument.
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Runs a Python `script` with `args` (`POULAINE_PYTHON`, or python3 with
/// pyarrow: `pip install -r tests/python-requirements.txt`).
pub fn python(script: &str, args: &[&str]) -> std::process::Output {
    Command::new(std::env::var("POULAINE_PYTHON").unwrap_or_else(|_| "python3".into()))
        .arg("-c")
        .arg(script)
        .args(args)
        .output()
        .expect("python3 with pyarrow (pip install -r tests/python-requirements.txt)")
}

/// Runs the `poulaine` binary with `args`.
pub fn poulaine(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_poulaine"))
        .args(args)
        .output()
        .expect("run poulaine")
}

/// Runs the `poulaine` binary with `args` for at most `limit`: its output,
/// or None when it had to be killed (a hang fails the test that asked
/// instead of hanging the suite). Its output goes through files, so a
/// run that prints without end cannot block on a full pipe.
pub fn poulaine_within(args: &[&str], limit: std::time::Duration) -> Option<std::process::Output> {
    let dir = tmp(&format!(
        "within-{}",
        NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
    ));
    std::fs::create_dir_all(&dir).unwrap();
    let (out, err) = (dir.join("stdout"), dir.join("stderr"));
    let mut child = Command::new(env!("CARGO_BIN_EXE_poulaine"))
        .args(args)
        .stdin(std::process::Stdio::null())
        .stdout(std::fs::File::create(&out).unwrap())
        .stderr(std::fs::File::create(&err).unwrap())
        .spawn()
        .expect("run poulaine");
    let t = std::time::Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break Some(status);
        }
        if t.elapsed() > limit {
            child.kill().ok();
            child.wait().ok();
            break None;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    // Only the first megabyte of each stream: a run that printed without
    // end is already a failure.
    let head = |p: &Path| {
        use std::io::Read;
        let mut v = Vec::new();
        std::fs::File::open(p)
            .unwrap()
            .take(1 << 20)
            .read_to_end(&mut v)
            .unwrap();
        v
    };
    status.map(|status| std::process::Output {
        status,
        stdout: head(&out),
        stderr: head(&err),
    })
}

static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// Asserts that `o` exited 2 with every one of `parts` in its stderr, and
/// gives the stderr back.
pub fn assert_fails_naming(o: &std::process::Output, parts: &[&str]) -> String {
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "{err}");
    for part in parts {
        assert!(err.contains(part), "{part}: {err}");
    }
    err
}

/// A fresh temporary folder path (not created) for `tag`, unique to
/// this test process, removed with everything in it when the test ends,
/// unless the test failed: then it stays for a look, and its path is
/// printed.
pub fn tmp(tag: &str) -> TmpPath {
    let d = std::env::temp_dir().join(format!("poulaine-test-{}-{tag}", std::process::id()));
    std::fs::remove_dir_all(&d).ok();
    TmpPath(d)
}

/// A path under the temporary folder that [`tmp`] gave; see there.
#[derive(Debug)]
pub struct TmpPath(PathBuf);

impl std::ops::Deref for TmpPath {
    type Target = PathBuf;
    fn deref(&self) -> &PathBuf {
        &self.0
    }
}

impl AsRef<std::path::Path> for TmpPath {
    fn as_ref(&self) -> &std::path::Path {
        &self.0
    }
}

impl AsRef<std::ffi::OsStr> for TmpPath {
    fn as_ref(&self) -> &std::ffi::OsStr {
        self.0.as_os_str()
    }
}

impl Drop for TmpPath {
    fn drop(&mut self) {
        if std::thread::panicking() {
            eprintln!("kept for a look: {}", self.0.display());
        } else if self.0.is_dir() {
            std::fs::remove_dir_all(&self.0).ok();
        } else {
            std::fs::remove_file(&self.0).ok();
        }
    }
}

/// The default walk database without noise (optionally another vertical
/// and one heading for all), written and read back through our C3D writer
/// and reader: (capture, truth as JSON).
pub fn noise_free_walks(
    vertical: poulaine::fixtures::capture::Vertical,
    heading: Option<f64>,
) -> Vec<(poulaine::c3d::C3d, serde_json::Value)> {
    use poulaine::fixtures::capture::CaptureOptions;
    use poulaine::fixtures::database::{self, DatabaseOptions};
    let o = DatabaseOptions {
        heading_deg: heading,
        capture: CaptureOptions {
            noise_mm: 0.0,
            vertical,
            ..CaptureOptions::default()
        },
        ..DatabaseOptions::default()
    };
    database::generate(&o)
        .expect("the default database")
        .into_iter()
        .map(|t| {
            let bytes = poulaine::c3d::write_bytes(&t.c3d, t.c3d.storage).expect("write");
            (
                poulaine::c3d::read_bytes(&bytes).expect("read back"),
                serde_json::to_value(&t.truth).expect("truth"),
            )
        })
        .collect()
}

/// A lab's capture tree below `lab`: each `(folder, fixture)` is the gapped
/// fixture `fixture`.c3d copied into `lab/folder/`.
pub fn lab_tree(lab: &Path, captures: &[(&str, &str)]) {
    for (dir, name) in captures {
        std::fs::create_dir_all(lab.join(dir)).unwrap();
        std::fs::copy(
            root().join(format!("fixtures/walks-gapped/{name}.c3d")),
            lab.join(dir).join(format!("{name}.c3d")),
        )
        .unwrap();
    }
}
