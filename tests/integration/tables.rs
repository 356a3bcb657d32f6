//! `poulaine ingest` and `poulaine extract` as a lab runs them: the binary
//! on the walk fixtures, the Parquet files read back by pyarrow (not the
//! writer's library), the values against the walkers' truth.

use crate::common;

use common::{poulaine, root, tmp};

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

/// pyarrow's view of a Parquet file, with the values of `columns`.
fn pyarrow(path: &Path, columns: &[&str]) -> Value {
    let python = std::env::var("POULAINE_PYTHON").unwrap_or_else(|_| "python3".to_string());
    let o = Command::new(python)
        .arg(root().join("tests/interop/read_parquet.py"))
        .arg(path)
        .args(columns)
        .output()
        .expect("python3 (pip install -r tests/python-requirements.txt)");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// Columns and types of table `name` from its schema, as pyarrow names them.
fn schema_columns(name: &str) -> Vec<(String, String)> {
    let s: Value = serde_json::from_str(
        &std::fs::read_to_string(root().join(format!("schemas/tables/{name}.json"))).unwrap(),
    )
    .unwrap();
    s["columns"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            let t = match c["type"].as_str().unwrap() {
                "string" => "large_string",
                "float64" => "double",
                "int64" => "int64",
                "bool" => "bool",
                other => panic!("{other}"),
            };
            (c["name"].as_str().unwrap().to_string(), t.to_string())
        })
        .collect()
}

fn check_schema(v: &Value, name: &str) {
    let want = schema_columns(name);
    let names: Vec<String> = v["columns"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_str().unwrap().to_string())
        .collect();
    assert_eq!(
        names,
        want.iter().map(|w| w.0.clone()).collect::<Vec<_>>(),
        "{name}"
    );
    for (n, t) in want {
        let got = v["types"][&n].as_str().unwrap();
        // Arrow has three string types; pyarrow picks by the file's metadata.
        let string = ["string", "large_string", "string_view"];
        assert!(
            got == t || (t == "large_string" && string.contains(&got)),
            "{name}.{n}: {got} vs {t}"
        );
    }
}

#[test]
fn ingest_writes_three_tables_read_back_by_pyarrow() {
    let out = tmp("ingest");
    let walks = root().join("fixtures/walks");
    let o = poulaine(&[
        "ingest",
        walks.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let trials = pyarrow(
        &out.join("trials.parquet"),
        &[
            "trial",
            "subject",
            "frames",
            "vertical",
            "knee_width_l_mm",
            "sha256",
        ],
    );
    check_schema(&trials, "trials");
    assert_eq!(trials["rows"], 20);
    let vertical: Vec<&str> = trials["values"]["vertical"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert!(vertical.iter().all(|v| *v == "z"));
    let markers = pyarrow(&out.join("markers.parquet"), &[]);
    check_schema(&markers, "markers");
    let frames: u64 = trials["values"]["frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .sum();
    assert_eq!(markers["rows"].as_u64().unwrap(), frames * 16);
    assert_eq!(markers["nulls"]["x_mm"], 0, "the clean walks have no gap");
    let events = pyarrow(&out.join("events.parquet"), &["label"]);
    check_schema(&events, "events");
    assert!(events["rows"].as_u64().unwrap() > 150);
    // The sha256 against an independent computation (sha256sum).
    let first = &trials["values"]["sha256"][0];
    let path = walks.join("S01_W1.c3d");
    let sum = Command::new("sha256sum").arg(&path).output().unwrap();
    assert!(String::from_utf8_lossy(&sum.stdout).starts_with(first.as_str().unwrap()));
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn extract_gives_the_truths_cycles_and_poulaines() {
    let out = tmp("extract");
    let walks = root().join("fixtures/walks");
    let o = poulaine(&[
        "extract",
        walks.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut cols = vec![
        "trial",
        "subject",
        "side",
        "first_frame",
        "step_length_mm",
        "step_width_mm",
        "posture_mm",
        "femur_mm",
    ];
    for k in 1..=4 {
        for c in ["frame", "x_mm", "y_mm", "z_mm"] {
            cols.push(Box::leak(format!("p{k}_{c}").into_boxed_str()));
        }
    }
    let c = pyarrow(&out.join("cycles.parquet"), &cols);
    check_schema(&c, "cycles");
    assert_eq!(c["rows"], 80);
    let p = pyarrow(&out.join("poulaines.parquet"), &[]);
    check_schema(&p, "poulaines");
    // Against the truth, with 0.5 mm of noise: frames within 2, lengths
    // within what the noise explains (a few mm on a stride, 1 mm on
    // width and posture averaged over frames).
    let v = &c["values"];
    let mut samples = 0u64;
    for i in 0..80 {
        let subject = v["subject"][i].as_str().unwrap();
        let side = if v["side"][i] == "L" { "Left" } else { "Right" };
        let first = v["first_frame"][i].as_u64().unwrap() - 1;
        // Find the truth file whose cycle starts there.
        let mut found = false;
        for walk in ["W1", "W2"] {
            let t: Value = serde_json::from_str(
                &std::fs::read_to_string(walks.join(format!("truth/{subject}_{walk}.json")))
                    .unwrap(),
            )
            .unwrap();
            let Some(tc) = t["cycles"]
                .as_array()
                .unwrap()
                .iter()
                .find(|x| x["side"] == side && x["foot_strike_frame"].as_u64() == Some(first))
            else {
                continue;
            };
            if (tc["step_width_mm"].as_f64().unwrap() - v["step_width_mm"][i].as_f64().unwrap())
                .abs()
                > 2.0
            {
                continue;
            }
            found = true;
            // Under noise a flat extremum moves its frame (P2 and P4 sit
            // where x barely changes, P1 where z does).
            for k in 1..=4 {
                let ours = v[format!("p{k}_frame")][i].as_i64().unwrap() - 1;
                let theirs = tc[format!("p{k}_frame")].as_i64().unwrap();
                assert!(
                    (ours - theirs).abs() <= 5,
                    "{subject}_{walk} {side} P{k}: {ours} vs {theirs}"
                );
                // The coordinate that defines the point (z for P1, x for
                // the others) is what noise cannot move much; the others
                // follow the frame, and the swing foot moves 20 mm a frame.
                let truth = &t["frames"]["poulaine"][side.to_lowercase()][theirs as usize];
                let (a, axis) = if k == 1 { (2, "z") } else { (0, "x") };
                let got = v[format!("p{k}_{axis}_mm")][i].as_f64().unwrap();
                let want = truth[a].as_f64().unwrap();
                if k == 3 {
                    // x closest to 0: within a frame's travel of the ankle.
                    assert!(got.abs() < 10.0, "{subject}_{walk} {side} P3 x: {got}");
                } else {
                    // The extreme of a noisy curve leans toward the noise.
                    assert!(
                        (got - want).abs() < 4.0,
                        "{subject}_{walk} {side} P{k} {axis}: {got} vs {want}"
                    );
                }
            }
            let close = |ours: &str, theirs: &str, tol: f64| {
                let (a, b) = (v[ours][i].as_f64().unwrap(), tc[theirs].as_f64().unwrap());
                assert!(
                    (a - b).abs() <= tol,
                    "{subject}_{walk} {side} {ours}: {a} vs {b}"
                );
            };
            close("step_length_mm", "step_length_mm", 4.0);
            close("step_width_mm", "step_width_mm", 1.0);
            close("posture_mm", "posture_distance_mm", 2.0);
            assert!(
                (v["femur_mm"][i].as_f64().unwrap() - t["subject"]["femur_mm"].as_f64().unwrap())
                    .abs()
                    < 1.5
            );
            samples += tc["next_foot_strike_frame"].as_u64().unwrap() - first;
        }
        assert!(
            found,
            "cycle {i} of {subject} ({side} at {first}) not in the truth"
        );
    }
    assert_eq!(p["rows"].as_u64().unwrap(), samples);
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn extract_after_fill_marks_filled_samples_and_bad_input_fails_cleanly() {
    let out = tmp("filled");
    let filled = out.join("filled");
    let o = poulaine(&[
        "fill",
        root().join("fixtures/walks-gapped").to_str().unwrap(),
        "-o",
        filled.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let o = poulaine(&[
        "extract",
        filled.to_str().unwrap(),
        "-o",
        out.join("x").to_str().unwrap(),
        "--events",
        "auto",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let p = pyarrow(&out.join("x/poulaines.parquet"), &["filled"]);
    let flags = p["values"]["filled"].as_array().unwrap();
    assert!(flags.iter().any(|f| f == true) && flags.iter().any(|f| f == false));
    // The gapped captures unfilled: cycles with gaps are skipped with a
    // warning that names the frames and suggests poulaine fill.
    let o = poulaine(&[
        "extract",
        root()
            .join("fixtures/walks-gapped/S01_W1.c3d")
            .to_str()
            .unwrap(),
        "-o",
        out.join("y").to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("skipped") && err.contains("poulaine fill"),
        "{err}"
    );
    // ... naming the markers with their gaps (the truth has RASI hidden
    // over data frames 0-18, 69-84 and 138-176: C3D frames 1-19, 70-85
    // and 139-177).
    assert!(err.contains("RASI (") && err.contains("-177)"), "{err}");
    // A capture without the needed markers: an error naming the roles.
    let static_trial = root().join("fixtures/static_trial.c3d");
    let o = poulaine(&[
        "extract",
        static_trial.to_str().unwrap(),
        "-o",
        out.join("z").to_str().unwrap(),
        "--markerset",
        "qualisys-lower-body",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("static_trial.c3d") && err.contains("LASI"),
        "{err}"
    );
    assert!(!out.join("z/cycles.parquet").exists());
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn ingest_and_extract_name_every_bad_capture_and_keep_going_writes_the_others() {
    // Two good captures, a truncated one and one that is not a C3D file.
    let dir = tmp("kg-inputs");
    std::fs::create_dir_all(&dir).unwrap();
    for name in ["S03_W1.c3d", "S03_W2.c3d"] {
        std::fs::copy(root().join("fixtures/walks").join(name), dir.join(name)).unwrap();
    }
    let good = std::fs::read(dir.join("S03_W1.c3d")).unwrap();
    std::fs::write(dir.join("cut.c3d"), &good[..good.len() / 2]).unwrap();
    std::fs::write(dir.join("text.c3d"), b"not a capture").unwrap();
    for command in ["ingest", "extract"] {
        let out = tmp(&format!("kg-{command}"));
        let run = |extra: &[&str]| {
            let mut args = vec![command, dir.to_str().unwrap(), "-o", out.to_str().unwrap()];
            args.extend(extra);
            poulaine(&args)
        };
        for (extra, outcome) in [
            (&[][..], "nothing was written"),
            (&["--keep-going"][..], "the others are in"),
        ] {
            let parts = ["cut.c3d", "text.c3d", "2 of 4 captures", outcome];
            common::assert_fails_naming(&run(extra), &parts);
            assert_eq!(out.exists(), !extra.is_empty(), "{command} {extra:?}");
        }
        let trials = pyarrow(&out.join("trials.parquet"), &["trial"]);
        assert_eq!(trials["rows"], 2, "{command}: {trials}");
    }
}

#[test]
fn a_subject_sheet_overrides_processing() {
    let out = tmp("subjects");
    std::fs::create_dir_all(&out).unwrap();
    let walks = root().join("fixtures/walks");
    let files = [walks.join("S01_W1.c3d"), walks.join("S02_W1.c3d")];
    let run = |sheet: Option<&str>, dir: &str| -> (std::process::Output, PathBuf) {
        let mut args: Vec<String> = vec!["extract".into()];
        args.extend(files.iter().map(|f| f.display().to_string()));
        args.extend(["-o".into(), out.join(dir).display().to_string()]);
        if let Some(text) = sheet {
            let p = out.join(format!("{dir}.csv"));
            std::fs::write(&p, text).unwrap();
            args.extend(["--subjects".into(), p.display().to_string()]);
        }
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        (poulaine(&a), out.join(dir).join("cycles.parquet"))
    };
    let femur = |p: &Path| -> Vec<f64> {
        pyarrow(p, &["femur_mm"])["values"]["femur_mm"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    let (o, plain) = run(None, "plain");
    assert!(o.status.success());
    // S01's true knee widths (its PROCESSING) change nothing...
    let truth: Value =
        serde_json::from_str(&std::fs::read_to_string(walks.join("truth/S01_W1.json")).unwrap())
            .unwrap();
    let kw = truth["subject"]["knee_width_mm"].as_f64().unwrap();
    let (o, same) = run(
        Some(&format!(
            "subject,knee_width_l_mm,knee_width_r_mm\nS01,{kw},{kw}\n"
        )),
        "same",
    );
    assert!(o.status.success());
    assert_eq!(femur(&plain), femur(&same));
    assert!(String::from_utf8_lossy(&o.stderr).contains("\"S02\" is not in the subject sheet"));
    // ...wider knees move S01's knee centres medially (S02 untouched).
    let (o, wide) = run(
        Some("subject,knee_width_l_mm,knee_width_r_mm\nS01,150,150\n"),
        "wide",
    );
    assert!(o.status.success());
    let (a, b) = (femur(&plain), femur(&wide));
    assert!(
        a[..4].iter().zip(&b[..4]).all(|(x, y)| (x - y).abs() > 1.0),
        "{a:?} {b:?}"
    );
    assert_eq!(a[4..], b[4..]);
    // A broken sheet: exit 2 naming the file and the line.
    let (o, _) = run(Some("subject,knee_width_l_mm\nS01,wide\n"), "bad");
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("bad.csv") && err.contains("line 2"), "{err}");
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn plot_poulaine_draws_svg_and_png() {
    let out = tmp("plot");
    let o = poulaine(&[
        "extract",
        root().join("fixtures/walks/S01_W1.c3d").to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let svg = out.join("p.svg");
    let o = poulaine(&[
        "plot",
        "poulaine",
        out.to_str().unwrap(),
        "-o",
        svg.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg"));
    for label in [
        "P1",
        "P2",
        "P3",
        "P4",
        "L cycle 0",
        "R cycle 0",
        "direction of travel",
        "sagittal plane",
    ] {
        assert!(text.contains(label), "the SVG lacks {label}");
    }
    assert!(
        text.matches("<polyline").count() >= 8,
        "two panels of at least four cycles"
    );
    let png = out.join("p.png");
    let o = poulaine(&[
        "plot",
        "poulaine",
        out.to_str().unwrap(),
        "-o",
        png.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    assert_eq!(&std::fs::read(&png).unwrap()[..8], b"\x89PNG\r\n\x1a\n");
    // An unknown trial, a wrong extension, a folder without tables: exit 2, nothing written.
    for (args, needle) in [
        (
            vec!["--trial", "nope", "-o", out.join("a.svg").to_str().unwrap()],
            "nope",
        ),
        (
            vec!["-o", out.join("b.pdf").to_str().unwrap()],
            ".svg or .png",
        ),
    ] {
        let mut a = vec!["plot", "poulaine", out.to_str().unwrap()];
        a.extend(args);
        let o = poulaine(&a);
        assert_eq!(o.status.code(), Some(2));
        assert!(
            String::from_utf8_lossy(&o.stderr).contains(needle),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    assert!(!out.join("a.svg").exists() && !out.join("b.pdf").exists());
    let o = poulaine(&[
        "plot",
        "poulaine",
        root().join("fixtures").to_str().unwrap(),
        "-o",
        out.join("c.svg").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("cycles.parquet"));
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn the_direction_of_travel_is_found_or_forced() {
    // S01_W2 walks along −x: F's x follows the walk unless forced.
    let out = tmp("direction");
    let file = root().join("fixtures/walks/S01_W2.c3d");
    let run = |extra: &[&str], dir: &str, column: &str| -> Vec<f64> {
        let mut a = vec!["extract", file.to_str().unwrap()];
        let o_dir = out.join(dir);
        a.extend(["-o", o_dir.to_str().unwrap()]);
        a.extend(extra);
        let o = poulaine(&a);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        pyarrow(&o_dir.join("cycles.parquet"), &[column])["values"][column]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    let found_p2 = run(&[], "found", "p2_x_mm");
    let found_p4 = run(&[], "found4", "p4_x_mm");
    assert!(found_p2.iter().all(|x| *x > 100.0) && found_p4.iter().all(|x| *x < -100.0));
    // Forced to the walk's own direction: nearly the same (each cycle's
    // travel also carries a little of the pelvis's sway).
    for (a, b) in run(&["--direction", "-x"], "minus", "p2_x_mm")
        .iter()
        .zip(&found_p2)
    {
        assert!((a - b).abs() < 2.0, "{a} vs {b}");
    }
    // Forced the wrong way, F's x flips: the largest x is the old smallest.
    let plus_p2 = run(&["--direction", "+x"], "plus", "p2_x_mm");
    for (a, b) in plus_p2.iter().zip(&found_p4) {
        assert!((a + b).abs() < 5.0, "{a} vs {b}");
    }
    let o = poulaine(&[
        "extract",
        file.to_str().unwrap(),
        "-o",
        out.join("bad").to_str().unwrap(),
        "--direction",
        "up",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--direction"));
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn ingest_converts_metres_to_millimetres() {
    // c3d.org's "Gait with EMG.c3d" is in metres (POINT:UNITS "m").
    let out = tmp("metres");
    let file = common::corpus_dir().join("c3d-org/sample_00/Gait with EMG.c3d");
    let o = poulaine(&[
        "ingest",
        file.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let t = pyarrow(&out.join("trials.parquet"), &["units"]);
    assert_eq!(t["values"]["units"][0], "m");
    let m = pyarrow(&out.join("markers.parquet"), &["x_mm", "z_mm"]);
    let z: Vec<f64> = m["values"]["z_mm"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|v| v.as_f64())
        .collect();
    let top = z.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    // A walking subject's highest marker (the pelvis) is near a metre up.
    assert!(top > 500.0 && top < 2500.0, "highest marker {top} mm");
    std::fs::remove_dir_all(&out).ok();
}
