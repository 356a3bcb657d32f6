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
