//! Behaviour unchanged across restructuring (issue 18): the outputs of the
//! pipeline and of the stage commands on the fixtures, compared file by
//! file with digests recorded by the binary *before* the first move
//! (commit d39e5a5, release and dev builds agreed on every file).
//!
//! What a run cannot reproduce is masked before hashing, and only that:
//! the output folder's own path, ISO timestamps, the time a solve or the
//! whole run took, and the database's LOCK (a pid and a time). Every other
//! byte counts, Parquet objects and C3D files included.
//!
//! Every command runs from the repository's root with the fixtures named
//! by relative paths: the tables record each capture's path as given, so
//! the digests hold in any checkout (CI's clone included).
//!
//! Outputs added since (`tests/golden/added.txt`, each with the issue that
//! added it) are not reported as new; the recorded files still are all
//! compared.
//!
//! `POULAINE_GOLDEN_RECORD=1 cargo test golden` rewrites
//! `tests/golden/*.sha256`: only ever with the reference behaviour, and
//! said in its commit message. `POULAINE_GOLDEN_BIN` runs another binary
//! (the one built at the reference commit, to record with).

use crate::common::{TmpPath, ok, root, s, tmp};
use std::collections::BTreeMap;
use std::path::Path;

/// Every file under `dir` (relative path with `/`) and the sha256 of its
/// masked content.
fn digests(dir: &Path) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
                continue;
            }
            let rel = p
                .strip_prefix(dir)
                .unwrap()
                .to_str()
                .unwrap()
                .replace('\\', "/");
            if rel.ends_with("LOCK") {
                continue;
            }
            let bytes = std::fs::read(&p).unwrap();
            let masked = mask(&bytes, dir);
            out.insert(rel, poulaine::hash::sha256_hex(&masked));
        }
    }
    out
}

/// `bytes` with what a run cannot reproduce replaced by placeholders (text
/// files only; binary files are hashed as they are).
fn mask(bytes: &[u8], dir: &Path) -> Vec<u8> {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return bytes.to_vec();
    };
    let text = text.replace(s(dir), "$OUT");
    let mut out = String::with_capacity(text.len());
    for line in text.split_inclusive('\n') {
        out.push_str(&mask_line(line));
    }
    out.into_bytes()
}

/// One line masked: ISO timestamps, `"solve_ms": …` and `in N s.`.
fn mask_line(line: &str) -> String {
    let mut l = line.to_string();
    if let Some(i) = l.find("\"solve_ms\": ") {
        let start = i + "\"solve_ms\": ".len();
        let end = l[start..]
            .find([',', '\n', '}'])
            .map_or(l.len(), |e| start + e);
        l.replace_range(start..end, "$MS");
    }
    if let Some(i) = l.find("Made by poulaine") {
        l.truncate(i);
        l.push_str("Made by poulaine $RUN\n");
    }
    // 2026-12-18T14:58:43Z
    let b = l.as_bytes();
    let mut masked = String::with_capacity(l.len());
    let mut i = 0;
    while i < b.len() {
        if i + 20 <= b.len() && is_timestamp(&b[i..i + 20]) {
            masked.push_str("$TIME");
            i += 20;
        } else {
            let c = l[i..].chars().next().unwrap();
            masked.push(c);
            i += c.len_utf8();
        }
    }
    masked
}

fn is_timestamp(b: &[u8]) -> bool {
    let d = |r: std::ops::Range<usize>| b[r].iter().all(u8::is_ascii_digit);
    d(0..4)
        && b[4] == b'-'
        && d(5..7)
        && b[7] == b'-'
        && d(8..10)
        && b[10] == b'T'
        && d(11..13)
        && b[13] == b':'
        && d(14..16)
        && b[16] == b':'
        && d(17..19)
        && b[19] == b'Z'
}

/// The outputs added after the recording (`tests/golden/added.txt`, `#`
/// lines are comments): new files the comparison does not report.
fn added() -> std::collections::BTreeSet<String> {
    let file = root().join("tests/golden/added.txt");
    std::fs::read_to_string(&file)
        .unwrap_or_else(|e| panic!("{}: {e}", file.display()))
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(str::to_string)
        .collect()
}

/// Compares `dir`'s digests with `tests/golden/<name>.sha256`, or records
/// them when `POULAINE_GOLDEN_RECORD` is set.
fn check(name: &str, dir: &Path) {
    let file = root().join("tests/golden").join(format!("{name}.sha256"));
    let now = digests(dir);
    if std::env::var_os("POULAINE_GOLDEN_RECORD").is_some() {
        let mut text = String::new();
        for (path, digest) in &now {
            text.push_str(&format!("{digest}  {path}\n"));
        }
        std::fs::create_dir_all(file.parent().unwrap()).unwrap();
        std::fs::write(&file, text).unwrap();
        return;
    }
    let recorded: BTreeMap<String, String> = std::fs::read_to_string(&file)
        .unwrap_or_else(|e| panic!("{}: {e}", file.display()))
        .lines()
        .map(|l| {
            let (d, p) = l.split_once("  ").unwrap();
            (p.to_string(), d.to_string())
        })
        .collect();
    let mut differ = Vec::new();
    for (path, digest) in &recorded {
        match now.get(path) {
            None => differ.push(format!("missing: {path}")),
            Some(d) if d != digest => differ.push(format!("changed: {path}")),
            _ => {}
        }
    }
    let added = added();
    for path in now
        .keys()
        .filter(|p| !recorded.contains_key(*p) && !added.contains(*p))
    {
        differ.push(format!("new: {path}"));
    }
    assert!(
        differ.is_empty(),
        "{name}: outputs differ from those recorded before the restructuring:\n{}",
        differ.join("\n")
    );
}

/// The masking itself: each placeholder replaces what it should and
/// nothing else.
#[test]
fn masking_hides_times_and_paths_only() {
    let dir = Path::new("/tmp/x-out");
    let a = mask(
        b"/tmp/x-out/db v0001, 2026-12-18T14:58:43Z\n  \"solve_ms\": 34.5,\nMade by poulaine 0.1.0 in 3.7 s.\nstep 477.0\n",
        dir,
    );
    assert_eq!(
        String::from_utf8(a).unwrap(),
        "$OUT/db v0001, $TIME\n  \"solve_ms\": $MS,\nMade by poulaine $RUN\nstep 477.0\n"
    );
    // A changed number is still seen.
    assert_ne!(
        mask(b"step 477.0\n", dir),
        mask(b"step 477.1\n", dir),
        "a value must not be masked"
    );
    // Binary content is hashed as it is.
    assert_eq!(mask(&[0xff, 0x00, 0x10], dir), vec![0xff, 0x00, 0x10]);
}

/// Runs the binary under test (or `POULAINE_GOLDEN_BIN`) from the
/// repository's root.
fn poulaine(args: &[&str]) -> std::process::Output {
    let bin = std::env::var_os("POULAINE_GOLDEN_BIN").map_or_else(
        || env!("CARGO_BIN_EXE_poulaine").into(),
        std::path::PathBuf::from,
    );
    std::process::Command::new(bin)
        .current_dir(root())
        .args(args)
        .output()
        .expect("run poulaine")
}

/// The pipeline on the embedded fixtures: db, fill, poulaines, profile,
/// validation, the three syntheses, the sweep and the report.
#[test]
fn the_pipeline_writes_what_it_wrote_before_the_restructuring() {
    let out = tmp("golden-pipeline");
    ok(&poulaine(&[
        "pipeline",
        "fixtures/walks-gapped",
        "-o",
        s(&out),
    ]));
    check("pipeline", &out);
}

/// The stage commands one by one on the fixtures: ingest, fill, extract,
/// db build, synth (the paper's subject 3) and validate.
#[test]
fn the_stage_commands_write_what_they_wrote_before_the_restructuring() {
    let out: TmpPath = tmp("golden-stages");
    std::fs::create_dir_all(&*out).unwrap();
    let one = "fixtures/walks-gapped/S01_W1.c3d";
    let db = out.join("db");
    ok(&poulaine(&["ingest", one, "-o", s(&out.join("ingest"))]));
    ok(&poulaine(&[
        "fill",
        one,
        "-o",
        s(&out.join("filled.c3d")),
        "--report",
        s(&out.join("filled.json")),
    ]));
    ok(&poulaine(&["extract", one, "-o", s(&out.join("extract"))]));
    ok(&poulaine(&["db", "build", s(&db), "fixtures/walks"]));
    ok(&poulaine(&[
        "synth",
        "--db",
        s(&db),
        "--femur",
        "479",
        "--tibia",
        "458",
        "--step-length",
        "477",
        "--step-width",
        "105",
        "--posture-angles",
        "22.2,-45.5",
        "-o",
        s(&out.join("synth")),
    ]));
    let v = ok(&poulaine(&["validate", s(&db), "--json"]));
    std::fs::write(out.join("validate.json"), v).unwrap();
    let show = ok(&poulaine(&["db", "show", s(&db), "--json"]));
    std::fs::write(out.join("show.json"), show).unwrap();
    check("stages", &out);
}
