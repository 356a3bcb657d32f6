//! The versioned database through the binary, as labs use it: commit,
//! build, log, show, verify, export; its guarantees (crash safety,
//! concurrent writers, corruption detected, objects shared) and pyarrow
//! reading every table.

use crate::common;

use std::path::Path;
use std::process::Command;

use common::{TmpPath, ok, poulaine, root, s, tmp};
use serde_json::Value;

/// The fixture captures of subjects `subjects` (1-based), copied into a
/// fresh folder.
fn captures(tag: &str, subjects: &[usize]) -> TmpPath {
    let d = tmp(tag);
    std::fs::create_dir_all(&d).unwrap();
    for &k in subjects {
        for w in [1, 2] {
            let name = format!("S{k:02}_W{w}.c3d");
            std::fs::copy(root().join("fixtures/walks").join(&name), d.join(&name)).unwrap();
        }
    }
    d
}

/// An extract folder of subjects `subjects`.
fn extracted(tag: &str, subjects: &[usize]) -> TmpPath {
    let c = captures(&format!("{tag}-c3d"), subjects);
    let out = tmp(tag);
    ok(&poulaine(&["extract", s(&c), "-o", s(&out)]));
    out
}

fn current(db: &Path) -> String {
    std::fs::read_to_string(db.join("CURRENT"))
        .unwrap()
        .trim()
        .to_string()
}

fn show(db: &Path, version: Option<u32>) -> Value {
    let mut args = vec!["db", "show", s(db), "--json"];
    let v = version.map(|v| v.to_string());
    if let Some(v) = &v {
        args.extend(["--version", v]);
    }
    serde_json::from_str(&ok(&poulaine(&args))).unwrap()
}

fn objects(db: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(db.join("objects"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|n| n.ends_with(".parquet") && !n.starts_with('.'))
        .collect();
    v.sort();
    v
}

/// The exported bytes of every table of `version`.
fn export(db: &Path, version: u32, tag: &str) -> Vec<(String, Vec<u8>)> {
    let out = tmp(tag);
    ok(&poulaine(&[
        "db",
        "export",
        s(db),
        "--version",
        &version.to_string(),
        "-o",
        s(&out),
    ]));
    poulaine::db::TABLES
        .iter()
        .map(|t| {
            (
                t.to_string(),
                std::fs::read(out.join(format!("{t}.parquet"))).unwrap(),
            )
        })
        .collect()
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let p = e.path();
        if p.is_dir() {
            copy_dir(&p, &to.join(e.file_name()));
        } else {
            std::fs::copy(&p, to.join(e.file_name())).unwrap();
        }
    }
}

#[test]
fn commit_log_show_export_and_pyarrow_reads_every_table() {
    let ex = extracted("db-ex", &[1, 2, 3]);
    let db = tmp("db-main");
    ok(&poulaine(&["db", "init", s(&db)]));
    assert_eq!(current(&db), "v0000");
    // A second init refuses.
    assert!(!poulaine(&["db", "init", s(&db)]).status.success());
    let out = ok(&poulaine(&[
        "db",
        "commit",
        s(&db),
        "--from",
        s(&ex),
        "-m",
        "three subjects",
    ]));
    assert!(out.contains("v0001: +6 trials, 3 subjects"), "{out}");
    assert_eq!(current(&db), "v0001");
    let v = show(&db, None);
    assert_eq!(v["version"], 1);
    assert_eq!(v["subjects"], 3);
    assert_eq!(v["tables"]["trials"]["rows"], 6);
    // Every walk extracted is in the database, modelled.
    let cycles: Value = serde_json::from_slice(
        &Command::new("python3")
            .arg(root().join("tests/interop/read_parquet.py"))
            .arg(ex.join("cycles.parquet"))
            .output()
            .unwrap()
            .stdout,
    )
    .unwrap();
    assert_eq!(v["tables"]["walks"]["rows"], cycles["rows"]);
    assert_eq!(v["tables"]["models"]["rows"], cycles["rows"]);
    assert!(v["fit"]["worst_rms_mm"].as_f64().unwrap() < 10.0, "{v}");
    assert_eq!(v["speed_profile"].as_array().unwrap().len(), 6);
    // The log, newest first.
    let log = ok(&poulaine(&["db", "log", s(&db)]));
    let lines: Vec<&str> = log.lines().collect();
    assert_eq!(lines.len(), 2, "{log}");
    assert!(lines[0].starts_with("v0001") && lines[0].contains("three subjects"));
    assert!(lines[1].starts_with("v0000") && lines[1].contains("init"));
    // The same captures again: nothing new, no version.
    let again = ok(&poulaine(&["db", "commit", s(&db), "--from", s(&ex)]));
    assert!(
        again.contains("already in the database") && again.contains("no version"),
        "{again}"
    );
    assert_eq!(current(&db), "v0001");
    // pyarrow reads every table from the objects, checks hashes, rows
    // and types against schemas/.
    let o = Command::new(std::env::var("POULAINE_PYTHON").unwrap_or_else(|_| "python3".into()))
        .arg(root().join("tests/interop/read_db.py"))
        .arg(&db)
        .arg(root().join("schemas/tables"))
        .output()
        .expect("python3 with pyarrow");
    let seen: Value = serde_json::from_slice(&o.stdout).unwrap_or(Value::Null);
    assert!(
        o.status.success(),
        "{seen}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    for t in poulaine::db::TABLES {
        assert_eq!(seen["tables"][t]["rows"], v["tables"][t]["rows"], "{t}");
    }
    assert_eq!(
        seen["tables"]["models"]["types"]["v_star"],
        "large_list<element: double>"
    );
    // Export writes plain Parquet files pyarrow reads with the same rows.
    let out = tmp("db-export");
    ok(&poulaine(&["db", "export", s(&db), "-o", s(&out)]));
    for t in poulaine::db::TABLES {
        let o = Command::new("python3")
            .arg(root().join("tests/interop/read_parquet.py"))
            .arg(out.join(format!("{t}.parquet")))
            .output()
            .unwrap();
        let r: Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(r["rows"], v["tables"][t]["rows"], "{t}");
    }
    // Plots of the paper's Figures 5 and 7.
    let walk = {
        let m: Value =
            serde_json::from_str(&std::fs::read_to_string(db.join("versions/v0001.json")).unwrap())
                .unwrap();
        let obj = m["tables"]["models"]["parts"][0]["object"]
            .as_str()
            .unwrap()
            .to_string();
        let o = Command::new("python3")
            .arg(root().join("tests/interop/read_parquet.py"))
            .arg(db.join("objects").join(format!("{obj}.parquet")))
            .arg("walk")
            .output()
            .unwrap();
        let r: Value = serde_json::from_slice(&o.stdout).unwrap();
        r["values"]["walk"][0].as_str().unwrap().to_string()
    };
    let fig = tmp("db-fig");
    std::fs::create_dir_all(&fig).unwrap();
    ok(&poulaine(&[
        "plot",
        "profile",
        s(&db),
        "-o",
        s(&fig.join("profile.svg")),
    ]));
    ok(&poulaine(&[
        "plot",
        "fit",
        s(&db),
        "--walk",
        &walk,
        "-o",
        s(&fig.join("fit.png")),
    ]));
    let svg = std::fs::read_to_string(fig.join("profile.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("polyline"));
    assert!(
        std::fs::read(fig.join("fit.png"))
            .unwrap()
            .starts_with(b"\x89PNG")
    );
    let bad = poulaine(&[
        "plot",
        "fit",
        s(&db),
        "--walk",
        "nope",
        "-o",
        s(&fig.join("x.png")),
    ]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("no walk \"nope\""));
}

#[test]
fn adding_a_subject_writes_only_its_objects_and_leaves_the_old_version_as_it_was() {
    let base = captures("db-grow-a", &[1, 2, 3, 4]);
    let more = captures("db-grow-b", &[5]);
    let db = tmp("db-grow");
    let out = ok(&poulaine(&["db", "build", s(&db), s(&base), "-m", "four"]));
    assert!(
        out.contains("new database") && out.contains("v0001"),
        "{out}"
    );
    let before = objects(&db);
    let v1 = export(&db, 1, "db-grow-v1a");
    let out = ok(&poulaine(&[
        "db",
        "build",
        s(&db),
        s(&more),
        s(&base),
        "-m",
        "fifth",
    ]));
    assert!(out.contains("v0002: +2 trials, 1 subjects"), "{out}");
    assert_eq!(out.matches("already in the database").count(), 8, "{out}");
    let after = objects(&db);
    // Four per-subject parts (trials, walks, poulaines, models) and the
    // two tables over all walks (subjects, speed_profile).
    assert_eq!(after.len(), before.len() + 6, "{before:?}\n{after:?}");
    assert!(before.iter().all(|o| after.contains(o)));
    let m2: Value =
        serde_json::from_str(&std::fs::read_to_string(db.join("versions/v0002.json")).unwrap())
            .unwrap();
    assert_eq!(m2["parent"], 1);
    assert_eq!(m2["tables"]["walks"]["parts"].as_array().unwrap().len(), 5);
    assert_eq!(m2["sources"].as_array().unwrap().len(), 10);
    // Version 1 reads exactly as before.
    assert_eq!(v1, export(&db, 1, "db-grow-v1b"));
    // A build that adds nothing makes no version.
    let out = ok(&poulaine(&["db", "build", s(&db), s(&base)]));
    assert!(out.contains("no version"), "{out}");
    assert_eq!(current(&db), "v0002");
    ok(&poulaine(&["db", "verify", s(&db)]));
}

#[test]
fn a_build_that_fails_on_a_bad_capture_leaves_nothing_behind() {
    // One truncated capture among good ones: the build names it and exits
    // 2; a new database is not even created, an existing one keeps its
    // version.
    let c = captures("db-bad-c", &[7]);
    let good = std::fs::read(c.join("S07_W1.c3d")).unwrap();
    std::fs::write(c.join("S07_W3.c3d"), &good[..good.len() / 3]).unwrap();
    let db = tmp("db-bad");
    let o = poulaine(&["db", "build", s(&db), s(&c)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("S07_W3.c3d"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(!db.exists());
    ok(&poulaine(&[
        "db",
        "build",
        s(&db),
        s(&captures("db-bad-good", &[7])),
    ]));
    let o = poulaine(&["db", "build", s(&db), s(&c)]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(current(&db), "v0001");
    ok(&poulaine(&["db", "verify", s(&db)]));
}

#[test]
fn every_bad_capture_is_named_and_keep_going_commits_the_others() {
    // Two bad captures (one truncated, one not a C3D file at all) among
    // four: both are named, and nothing is committed...
    let c = captures("db-kg-c", &[5, 6]);
    let good = std::fs::read(c.join("S05_W1.c3d")).unwrap();
    std::fs::write(c.join("S05_W1.c3d"), &good[..good.len() / 2]).unwrap();
    std::fs::write(c.join("S06_W2.c3d"), b"not a capture").unwrap();
    let db = tmp("db-kg");
    let bad = ["S05_W1.c3d", "S06_W2.c3d", "2 of 4 captures"];
    let o = poulaine(&["db", "build", s(&db), s(&c)]);
    common::assert_fails_naming(&o, &[&bad[..], &["nothing was committed"]].concat());
    assert!(!db.exists());
    // ...unless asked to keep going: the two good ones make v0001, the
    // bad ones are named and the exit status still says something failed.
    let o = poulaine(&["db", "build", s(&db), s(&c), "--keep-going"]);
    common::assert_fails_naming(&o, &[&bad[..], &["in v0001"]].concat());
    assert_eq!(current(&db), "v0001");
    let v = show(&db, None);
    assert_eq!(v["tables"]["trials"]["rows"], 2);
    ok(&poulaine(&["db", "verify", s(&db)]));
    // The failed captures are not in the database: once repaired, the
    // next build adds them (and skips the two it has).
    std::fs::write(c.join("S05_W1.c3d"), &good).unwrap();
    std::fs::copy(
        root().join("fixtures/walks/S06_W2.c3d"),
        c.join("S06_W2.c3d"),
    )
    .unwrap();
    let out = ok(&poulaine(&["db", "build", s(&db), s(&c)]));
    assert_eq!(current(&db), "v0002", "{out}");
    assert_eq!(show(&db, None)["tables"]["trials"]["rows"], 4);
    // Nothing buildable at all: no database is made, even when keeping
    // going.
    let bad = tmp("db-kg-bad");
    std::fs::create_dir_all(&bad).unwrap();
    std::fs::write(bad.join("x.c3d"), b"not a capture").unwrap();
    let empty = tmp("db-kg-none");
    let o = poulaine(&["db", "build", s(&empty), s(&bad), "--keep-going"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("x.c3d"));
    assert!(!empty.exists());
}

#[test]
fn a_corrupted_or_missing_object_is_named_and_refused() {
    let db = tmp("db-corrupt");
    ok(&poulaine(&[
        "db",
        "build",
        s(&db),
        s(&captures("db-corrupt-c", &[6])),
    ]));
    ok(&poulaine(&["db", "verify", s(&db)]));
    let m: Value =
        serde_json::from_str(&std::fs::read_to_string(db.join("versions/v0001.json")).unwrap())
            .unwrap();
    let obj = m["tables"]["poulaines"]["parts"][0]["object"]
        .as_str()
        .unwrap()
        .to_string();
    let path = db.join("objects").join(format!("{obj}.parquet"));
    let mut bytes = std::fs::read(&path).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x55;
    std::fs::write(&path, &bytes).unwrap();
    let v = poulaine(&["db", "verify", s(&db)]);
    assert!(!v.status.success());
    let err = String::from_utf8_lossy(&v.stderr);
    assert!(err.contains(&obj) && err.contains("corrupted"), "{err}");
    let e = poulaine(&["db", "export", s(&db), "-o", s(&tmp("db-corrupt-x"))]);
    assert!(!e.status.success());
    assert!(String::from_utf8_lossy(&e.stderr).contains(&obj));
    std::fs::remove_file(&path).unwrap();
    let v = poulaine(&["db", "verify", s(&db)]);
    let err = String::from_utf8_lossy(&v.stderr);
    assert!(
        !v.status.success() && err.contains(&obj) && err.contains("missing"),
        "{err}"
    );
    // Not a database at all.
    let none = poulaine(&["db", "log", s(&tmp("db-none"))]);
    assert!(!none.status.success());
    assert!(String::from_utf8_lossy(&none.stderr).contains("not a poulaine database"));
}

/// A tiny deterministic generator for kill times.
fn next(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// After a crash: verify is clean, and the current version is the
/// previous one (unchanged) or the new one complete.
fn check_after_crash(db: &Path, v1: &[(String, Vec<u8>)], tag: &str) -> bool {
    let v = poulaine(&["db", "verify", s(db)]);
    assert!(
        v.status.success(),
        "{tag}: {}",
        String::from_utf8_lossy(&v.stderr)
    );
    let c = current(db);
    assert!(c == "v0001" || c == "v0002", "{tag}: CURRENT {c}");
    assert_eq!(export(db, 1, &format!("{tag}-x")), v1, "{tag}");
    c == "v0002"
}

#[test]
fn a_commit_killed_anywhere_leaves_the_previous_version_current_and_intact() {
    let base = tmp("db-crash-base");
    ok(&poulaine(&[
        "db",
        "build",
        s(&base),
        s(&captures("db-crash-c", &[7])),
    ]));
    let v1 = export(&base, 1, "db-crash-v1");
    let ex = extracted("db-crash-ex", &[8]);
    let commit = |db: &Path| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_poulaine"));
        c.args(["db", "commit", s(db), "--from", s(&ex)]);
        c
    };
    let mut runs = 0;
    // Fault injection: abort at each crash point in turn, until the
    // commit runs past them all.
    let mut completed = false;
    for k in 1..60 {
        let db = tmp(&format!("db-crash-f{k}"));
        copy_dir(&base, &db);
        let o = commit(&db)
            .env("POULAINE_DB_CRASH_AT", k.to_string())
            .output()
            .unwrap();
        runs += 1;
        let landed = check_after_crash(&db, &v1, &format!("crash point {k}"));
        std::fs::remove_dir_all(&db).ok();
        if o.status.success() {
            assert!(landed);
            completed = true;
            break;
        }
    }
    assert!(completed, "the commit never got past its crash points");
    assert!(runs > 10, "only {runs} crash points");
    // Kills at random moments of a real commit.
    let t0 = std::time::Instant::now();
    let db = tmp("db-crash-timing");
    copy_dir(&base, &db);
    ok(&commit(&db).output().unwrap());
    let full = t0.elapsed().as_micros() as u64;
    std::fs::remove_dir_all(&db).ok();
    let mut state = 7u64;
    let (mut before, mut after) = (0, 0);
    while runs < 100 {
        let db = tmp(&format!("db-crash-k{runs}"));
        copy_dir(&base, &db);
        let mut child = commit(&db)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_micros(
            next(&mut state) % (full + 1),
        ));
        child.kill().ok();
        child.wait().unwrap();
        runs += 1;
        if check_after_crash(&db, &v1, &format!("kill {runs}")) {
            after += 1;
        } else {
            before += 1;
        }
        std::fs::remove_dir_all(&db).ok();
    }
    eprintln!("random kills: {before} left v0001 current, {after} landed v0002 (commit {full} µs)");
    assert!(before > 0, "no kill landed inside the commit");
}

#[test]
fn two_concurrent_committers_both_land() {
    let db = tmp("db-concurrent");
    ok(&poulaine(&["db", "init", s(&db)]));
    let a = extracted("db-conc-a", &[9]);
    let b = extracted("db-conc-b", &[10]);
    let spawn = |ex: &Path, m: &str| {
        Command::new(env!("CARGO_BIN_EXE_poulaine"))
            .args(["db", "commit", s(&db), "--from", s(ex), "-m", m])
            .output()
    };
    let (ra, rb) = std::thread::scope(|sc| {
        let ha = sc.spawn(|| spawn(&a, "a").unwrap());
        let hb = sc.spawn(|| spawn(&b, "b").unwrap());
        (ha.join().unwrap(), hb.join().unwrap())
    });
    ok(&ra);
    ok(&rb);
    assert_eq!(current(&db), "v0002");
    ok(&poulaine(&["db", "verify", s(&db)]));
    let v1 = show(&db, Some(1));
    let v2 = show(&db, Some(2));
    assert_eq!(v1["subjects"], 1);
    assert_eq!(v2["subjects"], 2);
    assert_eq!(v2["sources"], 4);
    // Nothing lost or interleaved: version 2 holds version 1's rows and
    // the other committer's, each subject in its own objects.
    for t in ["trials", "walks", "poulaines", "models"] {
        assert_eq!(v2["tables"][t]["objects"], 2, "{t}");
        assert!(v2["tables"][t]["rows"].as_u64() > v1["tables"][t]["rows"].as_u64());
    }
    let m1: Value =
        serde_json::from_str(&std::fs::read_to_string(db.join("versions/v0001.json")).unwrap())
            .unwrap();
    let m2: Value =
        serde_json::from_str(&std::fs::read_to_string(db.join("versions/v0002.json")).unwrap())
            .unwrap();
    assert_eq!(
        m1["tables"]["walks"]["parts"][0],
        m2["tables"]["walks"]["parts"][0]
    );
    let messages: Vec<&str> = [&m1, &m2]
        .iter()
        .map(|m| m["message"].as_str().unwrap())
        .collect();
    assert!(
        messages.contains(&"a") && messages.contains(&"b"),
        "{messages:?}"
    );
}

#[test]
fn two_builds_creating_one_database_both_land() {
    let db = tmp("db-concurrent-build");
    let a = captures("db-cb-a", &[3]);
    let b = captures("db-cb-b", &[4]);
    let run = |c: &Path| {
        Command::new(env!("CARGO_BIN_EXE_poulaine"))
            .args(["db", "build", s(&db), s(c)])
            .output()
            .unwrap()
    };
    let (ra, rb) = std::thread::scope(|sc| {
        let ha = sc.spawn(|| run(&a));
        let hb = sc.spawn(|| run(&b));
        (ha.join().unwrap(), hb.join().unwrap())
    });
    let (oa, ob) = (ok(&ra), ok(&rb));
    // One of them made the database, both committed.
    assert_eq!(
        [&oa, &ob]
            .iter()
            .filter(|o| o.contains("new database"))
            .count(),
        1,
        "{oa}\n{ob}"
    );
    assert_eq!(current(&db), "v0002");
    assert_eq!(show(&db, None)["subjects"], 2);
    ok(&poulaine(&["db", "verify", s(&db)]));
}
