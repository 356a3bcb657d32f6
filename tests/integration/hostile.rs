//! Hostile inputs and kills (issue 17, "How it is measured"): every
//! subcommand's numeric options given NaN, ±inf, 0, negatives and 1e308
//! (no panic, no run over 30 s), and extract, db export and pipeline
//! killed at random moments (what they leave is whole or absent).

use crate::common;

use std::path::Path;
use std::process::Command;
use std::time::Duration;

use common::{ok, poulaine, root, s, tmp};

fn fixture(name: &str) -> String {
    root().join("fixtures").join(name).display().to_string()
}

#[test]
fn numeric_options_never_panic_nor_hang() {
    let db = tmp("numeric-db");
    ok(&poulaine(&[
        "db",
        "build",
        s(&db),
        &fixture("walks/S01_W1.c3d"),
        &fixture("walks/S02_W1.c3d"),
    ]));
    let db = s(&db).to_string();
    let (w1, w2) = (
        fixture("walks/S01_W1.c3d"),
        fixture("walks-gapped/S01_W1.c3d"),
    );
    let out = tmp("numeric-out");
    let o = s(&out).to_string();
    let synth = |flag: &'static str| -> (Vec<String>, &'static str) {
        let mut a: Vec<String> = [
            "synth",
            "--db",
            &db,
            "--femur",
            "479",
            "--tibia",
            "458",
            "--step-length",
            "600",
            "--step-width",
            "100",
            "--posture-angles",
            "22,-45",
            "-o",
            &o,
        ]
        .iter()
        .map(|x| x.to_string())
        .collect();
        if let Some(i) = a.iter().position(|x| x == flag) {
            a.remove(i + 1);
            a.remove(i);
        }
        (a, flag)
    };
    let mut cases: Vec<(Vec<String>, &'static str)> = Vec::new();
    let v = |x: &[&str]| x.iter().map(|s| s.to_string()).collect::<Vec<String>>();
    for flag in [
        "--subjects",
        "--walks",
        "--seed",
        "--noise",
        "--rate",
        "--cycles",
        "--heading",
    ] {
        let mut a = v(&["fixtures", "--out", &o, "--subjects", "1", "--walks", "1"]);
        if let Some(i) = a.iter().position(|x| x == flag) {
            a.remove(i + 1);
            a.remove(i);
        }
        cases.push((a, flag));
    }
    cases.push((v(&["fill", &w2, "-o", &format!("{o}/f.c3d")]), "--max-gap"));
    for flag in ["--max-turn", "--treadmill"] {
        cases.push((v(&["extract", &w1, "-o", &o]), flag));
    }
    for flag in ["--max-gap", "--max-turn"] {
        cases.push((v(&["db", "build", &format!("{o}/db"), &w1]), flag));
    }
    for cmd in ["show", "export"] {
        let mut a = v(&["db", cmd, &db]);
        if cmd == "export" {
            a.extend(v(&["-o", &format!("{o}/x")]));
        }
        cases.push((a, "--version"));
    }
    for flag in [
        "--femur",
        "--tibia",
        "--hip-width",
        "--step-length",
        "--step-width",
        "--cadence",
        "--speed",
        "--k",
        "--cycles",
        "--posture-angles",
        "--posture-distance",
    ] {
        let (mut a, f) = synth(flag);
        if flag == "--posture-distance" {
            let i = a.iter().position(|x| x == "--posture-angles").unwrap();
            a.remove(i + 1);
            a.remove(i);
        }
        if flag == "--k" {
            a.extend(v(&["--method", "knn"]));
        }
        cases.push((a, f));
    }
    for flag in ["--step-length", "--step-width", "--femur"] {
        let mut a = v(&[
            "sweep",
            "--db",
            &db,
            "--femur",
            "479",
            "--tibia",
            "458",
            "--step-length",
            "600:700:2",
            "--step-width",
            "100",
            "--posture-angles",
            "22,-45",
            "-o",
            &o,
        ]);
        let i = a.iter().position(|x| x == flag).unwrap();
        a.remove(i + 1);
        a.remove(i);
        cases.push((a, flag));
    }
    for flag in ["--k", "--limit"] {
        cases.push((v(&["validate", &db, "--no-angles", "--limit", "2"]), flag));
    }
    cases.push((
        v(&[
            "validate",
            &db,
            "--no-angles",
            "--limit",
            "2",
            "--figures-dir",
            &format!("{o}/figures"),
        ]),
        "--figures",
    ));
    for (cmd, flag) in [("profile", "--version"), ("fit", "--version")] {
        let mut a = v(&["plot", cmd, &db, "-o", &format!("{o}/p.svg")]);
        if cmd == "fit" {
            a.extend(v(&["--walk", "x"]));
        }
        cases.push((a, flag));
    }
    cases.push((v(&["bench", "ik"]), "--frames"));
    cases.push((
        v(&[
            "bench",
            "sweep",
            "--db",
            &db,
            "--lengths",
            "2",
            "--widths",
            "2",
        ]),
        "--lengths",
    ));
    cases.push((v(&["bench", "read", &w1]), "--seconds"));
    cases.push((v(&["bench", "extract", &w1]), "--seconds"));
    cases.push((v(&["bench", "fill", &w1, "--windows", "1"]), "--windows"));
    let mut ran = 0;
    for (base, flag) in &cases {
        for value in ["nan", "inf", "-inf", "0", "-1", "1e308"] {
            let mut args: Vec<String> = base.clone();
            if let Some(i) = args.iter().position(|x| x == flag) {
                args.remove(i + 1);
                args.remove(i);
            }
            args.push(format!("{flag}={value}"));
            let refs: Vec<&str> = args.iter().map(String::as_str).collect();
            let got = common::poulaine_within(&refs, Duration::from_secs(30))
                .unwrap_or_else(|| panic!("{args:?} ran over 30 s"));
            let err = String::from_utf8_lossy(&got.stderr);
            assert_ne!(got.status.code(), Some(101), "{args:?} panicked: {err}");
            assert!(
                got.status.code().is_some(),
                "{args:?} died of a signal: {err}"
            );
            assert!(!err.contains("panicked"), "{args:?}: {err}");
            ran += 1;
            std::fs::remove_dir_all(&out).ok();
        }
    }
    assert!(ran >= 200, "{ran} runs");
}

/// Kills `cmd` after a delay drawn in [0, `full`] from `state`, `runs`
/// times, calling `check` after each kill.
fn kill_at_random(
    runs: usize,
    full: Duration,
    mut prepare: impl FnMut(usize) -> Command,
    mut check: impl FnMut(usize),
) {
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    for k in 0..runs {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        let mut child = prepare(k)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let us = state % (full.as_micros() as u64 + 1);
        std::thread::sleep(Duration::from_micros(us));
        child.kill().ok();
        child.wait().unwrap();
        check(k);
    }
}

fn timed(mut c: Command) -> Duration {
    let t = std::time::Instant::now();
    ok(&c.output().unwrap());
    t.elapsed()
}

/// Every table of folder `dir` read by pyarrow: the number of rows of each.
fn pyarrow_rows(dir: &Path) -> Option<serde_json::Value> {
    let script = r#"
import json, sys, pathlib, pyarrow.parquet as pq
d = pathlib.Path(sys.argv[1])
print(json.dumps({p.stem: pq.read_table(p).num_rows for p in sorted(d.glob("*.parquet"))}))
"#;
    let o = common::python(script, &[s(dir)]);
    o.status
        .success()
        .then(|| serde_json::from_slice(&o.stdout).unwrap())
}

#[test]
fn a_killed_extract_leaves_a_folder_db_commit_either_takes_whole_or_refuses() {
    let bin = env!("CARGO_BIN_EXE_poulaine");
    let walks = fixture("walks");
    // The folder holds an earlier run's tables (subject 2) when the new
    // run (20 captures) is killed.
    let earlier = tmp("kx-earlier");
    ok(&poulaine(&[
        "extract",
        &fixture("walks/S02_W1.c3d"),
        "-o",
        s(&earlier),
    ]));
    let old = pyarrow_rows(&earlier).unwrap();
    let fresh = tmp("kx-fresh");
    let full = timed({
        let mut c = Command::new(bin);
        c.args(["extract", &walks, "-o", s(&fresh)]);
        c
    });
    let new = pyarrow_rows(&fresh).unwrap();
    let (mut whole, mut refused) = (0, 0);
    let dirs = std::cell::RefCell::new(Vec::new());
    kill_at_random(
        12,
        full,
        |k| {
            let d = tmp(&format!("kx-{k}"));
            std::fs::create_dir_all(&*d).unwrap();
            for f in ["trials", "cycles", "poulaines"] {
                std::fs::copy(
                    earlier.join(format!("{f}.parquet")),
                    d.join(format!("{f}.parquet")),
                )
                .unwrap();
            }
            std::fs::copy(
                earlier.join("poulaine-tables.json"),
                d.join("poulaine-tables.json"),
            )
            .unwrap();
            let mut c = Command::new(bin);
            c.args(["extract", &walks, "-o", s(&d)]);
            dirs.borrow_mut().push(d);
            c
        },
        |k| {
            let d = dirs.borrow()[k].to_path_buf();
            let db = tmp(&format!("kx-db-{k}"));
            ok(&poulaine(&["db", "init", s(&db)]));
            let o = poulaine(&["db", "commit", s(&db), "--from", s(&d)]);
            if o.status.success() {
                // Whole: the earlier run's tables or the new run's, not a mix.
                let rows = pyarrow_rows(&d).unwrap();
                let rows: serde_json::Value = ["trials", "cycles", "poulaines"]
                    .iter()
                    .map(|t| (t.to_string(), rows[*t].clone()))
                    .collect::<serde_json::Map<_, _>>()
                    .into();
                let pick = |v: &serde_json::Value| -> serde_json::Value {
                    ["trials", "cycles", "poulaines"]
                        .iter()
                        .map(|t| (t.to_string(), v[*t].clone()))
                        .collect::<serde_json::Map<_, _>>()
                        .into()
                };
                assert!(rows == pick(&old) || rows == pick(&new), "kill {k}: {rows}");
                ok(&poulaine(&["db", "verify", s(&db)]));
                whole += 1;
            } else {
                let err = String::from_utf8_lossy(&o.stderr);
                assert!(
                    err.contains("poulaine-tables.json")
                        || err.contains("not of one run")
                        || err.contains("not the file"),
                    "kill {k}: {err}"
                );
                refused += 1;
            }
        },
    );
    assert!(whole > 0, "no run left a whole folder ({refused} refused)");
}

#[test]
fn a_killed_export_leaves_a_whole_folder_or_none() {
    let bin = env!("CARGO_BIN_EXE_poulaine");
    let db = tmp("ke-db");
    ok(&poulaine(&["db", "build", s(&db), &fixture("walks")]));
    let fresh = tmp("ke-fresh");
    let full = timed({
        let mut c = Command::new(bin);
        c.args(["db", "export", s(&db), "-o", s(&fresh)]);
        c
    });
    let want = pyarrow_rows(&fresh).unwrap();
    let mut absent = 0;
    let dirs = std::cell::RefCell::new(Vec::new());
    kill_at_random(
        12,
        full,
        |k| {
            let d = tmp(&format!("ke-{k}"));
            let mut c = Command::new(bin);
            c.args(["db", "export", s(&db), "-o", s(&d)]);
            dirs.borrow_mut().push(d);
            c
        },
        |k| {
            let d = dirs.borrow()[k].to_path_buf();
            if !d.exists() {
                absent += 1;
                return;
            }
            assert!(d.join("manifest.json").is_file(), "kill {k}: no manifest");
            assert_eq!(pyarrow_rows(&d).as_ref(), Some(&want), "kill {k}");
        },
    );
    let _ = absent;
}

#[test]
fn a_killed_pipeline_leaves_only_whole_files() {
    let bin = env!("CARGO_BIN_EXE_poulaine");
    let inputs = [
        fixture("walks-gapped/S01_W1.c3d"),
        fixture("walks-gapped/S02_W1.c3d"),
        fixture("walks-gapped/S03_W1.c3d"),
    ];
    let fresh = tmp("kp-fresh");
    let full = timed({
        let mut c = Command::new(bin);
        c.arg("pipeline").args(&inputs).args(["-o", s(&fresh)]);
        c
    });
    let dirs = std::cell::RefCell::new(Vec::new());
    kill_at_random(
        6,
        full,
        |k| {
            let d = tmp(&format!("kp-{k}"));
            let mut c = Command::new(bin);
            c.arg("pipeline").args(&inputs).args(["-o", s(&d)]);
            dirs.borrow_mut().push(d);
            c
        },
        |k| {
            let d = dirs.borrow()[k].to_path_buf();
            if d.join("db/CURRENT").is_file() {
                ok(&poulaine(&["db", "verify", s(&d.join("db"))]));
            }
            let mut stack = vec![d.clone()];
            while let Some(p) = stack.pop() {
                if p.file_name().is_some_and(|n| n == "db") {
                    continue;
                }
                let Ok(entries) = std::fs::read_dir(&p) else {
                    continue;
                };
                for e in entries.flatten() {
                    let path = e.path();
                    let name = e.file_name().to_string_lossy().to_string();
                    if path.is_dir() {
                        if !name.starts_with('.') {
                            stack.push(path);
                        }
                        continue;
                    }
                    if name.starts_with('.') {
                        continue; // a killed writer's temporary file
                    }
                    let bytes = std::fs::read(&path).unwrap();
                    let ext = path
                        .extension()
                        .map(|x| x.to_string_lossy().to_string())
                        .unwrap_or_default();
                    match ext.as_str() {
                        "json" => {
                            serde_json::from_slice::<serde_json::Value>(&bytes)
                                .unwrap_or_else(|e| panic!("kill {k}: {}: {e}", path.display()));
                        }
                        "svg" => assert!(
                            String::from_utf8_lossy(&bytes)
                                .trim_end()
                                .ends_with("</svg>"),
                            "kill {k}: {} is cut",
                            path.display()
                        ),
                        "c3d" => {
                            ok(&poulaine(&["inspect", s(&path)]));
                        }
                        "parquet" => assert!(
                            pyarrow_rows(path.parent().unwrap()).is_some(),
                            "kill {k}: {}",
                            path.display()
                        ),
                        "md" | "html" => assert!(
                            String::from_utf8_lossy(&bytes).contains("poulaine report"),
                            "kill {k}: {}",
                            path.display()
                        ),
                        _ => {}
                    }
                }
            }
        },
    );
}
