//! `poulaine fill` as a lab runs it: the binary on the gapped fixtures
//! (whose truth is known) and on real trials of the corpus.

use crate::common;

use common::{poulaine, root, tmp};

use std::path::Path;
use std::process::Command;

use common::corpus_dir;
use poulaine::c3d;
use serde_json::Value;

fn json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Fills the whole gapped fixture folder once (folder mode, with reports).
fn fill_fixtures(out: &Path) {
    let o = poulaine(&[
        "fill",
        root().join("fixtures/walks-gapped").to_str().unwrap(),
        "-o",
        out.join("c3d").to_str().unwrap(),
        "--report",
        out.join("reports").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn names() -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(root().join("fixtures/walks-gapped"))
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            (p.extension()? == "c3d").then(|| p.file_stem().unwrap().to_string_lossy().into_owned())
        })
        .collect();
    v.sort();
    assert_eq!(v.len(), 20);
    v
}

#[test]
fn measured_samples_are_untouched_and_every_gap_is_reported() {
    let out = tmp("folder");
    fill_fixtures(&out);
    let mut reports = Vec::new();
    for name in names() {
        let input =
            c3d::read_file(root().join(format!("fixtures/walks-gapped/{name}.c3d"))).unwrap();
        let output = c3d::read_file(out.join(format!("c3d/{name}.c3d"))).unwrap();
        let report_path = out.join(format!("reports/{name}.json"));
        let report = json(&report_path);
        reports.push(report_path);
        assert_eq!(input.labels, output.labels);
        assert_eq!(input.points.frames, output.points.frames);
        assert_eq!(input.events.len(), output.events.len());
        for group in ["PROCESSING", "SUBJECTS", "EVENT"] {
            let a = input.parameters.group(group).unwrap();
            let b = output.parameters.group(group).unwrap();
            assert_eq!(a.parameters.len(), b.parameters.len(), "{name} {group}");
            for (p, q) in a.parameters.iter().zip(&b.parameters) {
                assert_eq!(p.name, q.name);
                assert_eq!(p.data, q.data, "{name} {group}:{}", p.name);
            }
        }
        // Gaps found here, independently of the filler: runs of invalid samples.
        let n = input.points.count;
        let mut gaps: Vec<(String, usize, usize)> = Vec::new();
        let frames = input.points.frames;
        for m in 0..n {
            let mut f = 0;
            while f < frames {
                if input.points.is_valid(f, m) {
                    f += 1;
                    continue;
                }
                let start = f;
                while f < frames && !input.points.is_valid(f, m) {
                    f += 1;
                }
                // C3D frame numbers (first frame 1).
                gaps.push((input.normalised_label(m).to_string(), start + 1, f));
            }
        }
        let reported: Vec<(String, usize, usize)> = report["gaps"]
            .as_array()
            .unwrap()
            .iter()
            .map(|g| {
                (
                    g["marker"].as_str().unwrap().to_string(),
                    g["first_frame"].as_u64().unwrap() as usize,
                    g["last_frame"].as_u64().unwrap() as usize,
                )
            })
            .collect();
        let mut sorted = reported.clone();
        sorted.sort();
        gaps.sort();
        assert_eq!(sorted, gaps, "{name}: the report's gaps");
        for f in 0..input.points.frames {
            for m in 0..n {
                let (a, b) = (input.points.sample(f, m), output.points.sample(f, m));
                if input.points.is_valid(f, m) {
                    assert_eq!(
                        a.map(f32::to_bits),
                        b.map(f32::to_bits),
                        "{name}: measured sample changed"
                    );
                    assert_eq!(
                        input.points.camera_masks[f * n + m],
                        output.points.camera_masks[f * n + m]
                    );
                }
            }
        }
        for g in report["gaps"].as_array().unwrap() {
            let m = (0..n)
                .find(|&i| input.normalised_label(i) == g["marker"])
                .unwrap();
            let filled = !g["method"].is_null();
            assert_eq!(filled, g["reason"].is_null());
            for frame in g["first_frame"].as_u64().unwrap()..=g["last_frame"].as_u64().unwrap() {
                let s = output.points.sample(frame as usize - 1, m);
                if filled {
                    assert_eq!(s[3], 0.0, "{name}: filled samples have residual 0");
                } else {
                    assert!(s[3] < 0.0);
                }
            }
        }
    }
    // The reports match their schema (the jsonschema package checks).
    let python = std::env::var("POULAINE_PYTHON").unwrap_or_else(|_| "python3".to_string());
    let o = Command::new(python)
        .arg(root().join("tests/interop/validate_json.py"))
        .arg(root().join("schemas/fill-report.schema.json"))
        .args(&reports)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stdout));
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn fills_are_close_to_the_truth() {
    let out = tmp("truth");
    fill_fixtures(&out);
    // Mean RMSE against the noise-free truth per gap length (frames at
    // 100 Hz), and the count, for the README's table.
    let buckets = [(1, 10, 2.0), (11, 30, 3.5), (31, 60, 3.0), (61, 250, 3.0)];
    let mut sums = [(0.0, 0usize); 4];
    for name in names() {
        let truth = json(&root().join(format!("fixtures/walks-gapped/truth/{name}.json")));
        let report = json(&out.join(format!("reports/{name}.json")));
        let c = c3d::read_file(out.join(format!("c3d/{name}.c3d"))).unwrap();
        for (g, r) in truth["gaps"]
            .as_array()
            .unwrap()
            .iter()
            .zip(report["gaps"].as_array().unwrap())
        {
            assert_eq!(g["marker"], r["marker"]);
            assert!(!r["method"].is_null(), "{name}: {r} left missing");
            let m = (0..c.points.count)
                .find(|&i| c.normalised_label(i) == g["marker"])
                .unwrap();
            let first = g["first_frame"].as_u64().unwrap() as usize;
            let pos = g["positions"].as_array().unwrap();
            let mut sq = 0.0;
            for (k, p) in pos.iter().enumerate() {
                let s = c.points.sample(first + k, m);
                for a in 0..3 {
                    sq += (f64::from(s[a]) - p[a].as_f64().unwrap()).powi(2);
                }
            }
            let rmse = (sq / pos.len() as f64).sqrt();
            let b = buckets
                .iter()
                .position(|&(lo, hi, _)| (lo..=hi).contains(&pos.len()))
                .unwrap();
            sums[b].0 += rmse;
            sums[b].1 += 1;
        }
    }
    for (b, &(lo, hi, bound)) in buckets.iter().enumerate() {
        let mean = sums[b].0 / sums[b].1 as f64;
        eprintln!(
            "gaps of {lo}-{hi} frames: {} filled, mean RMSE {mean:.2} mm against the truth",
            sums[b].1
        );
        assert!(sums[b].1 > 10, "too few gaps of {lo}-{hi} frames");
        assert!(
            mean < bound,
            "gaps of {lo}-{hi} frames: mean RMSE {mean:.2} mm (bound {bound})"
        );
    }
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn max_gap_and_methods_are_respected() {
    let out = tmp("options");
    std::fs::create_dir_all(&out).unwrap();
    let input = root().join("fixtures/walks-gapped/S01_W1.c3d");
    let run = |args: &[&str]| -> Value {
        let report = out.join("r.json");
        let mut a: Vec<String> = ["fill", input.to_str().unwrap(), "-o"]
            .map(String::from)
            .to_vec();
        a.push(out.join("o.c3d").display().to_string());
        a.push("--report".into());
        a.push(report.display().to_string());
        a.extend(args.iter().map(|s| s.to_string()));
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        let o = poulaine(&a);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        json(&report)
    };
    let r = run(&["--max-gap", "0.05"]);
    for g in r["gaps"].as_array().unwrap() {
        let long = g["frames"].as_u64().unwrap() > 5;
        assert_eq!(long, g["method"].is_null(), "{g}");
        if long {
            assert!(
                g["reason"]
                    .as_str()
                    .unwrap()
                    .contains("longer than the maximum gap of 0.05 s")
            );
        }
    }
    let r = run(&["--methods", "spline"]);
    let mut edges = 0;
    for g in r["gaps"].as_array().unwrap() {
        assert!(g["method"].is_null() || g["method"] == "spline");
        if g["edge"].as_bool().unwrap() {
            edges += 1;
            assert!(
                g["method"].is_null() && g["reason"].as_str().unwrap().contains("start or end"),
                "{g}"
            );
        }
    }
    assert!(edges > 0);
    let o = poulaine(&[
        "fill",
        input.to_str().unwrap(),
        "-o",
        out.join("o.c3d").to_str().unwrap(),
        "--self-test",
    ]);
    let text = String::from_utf8_lossy(&o.stdout);
    for needle in [
        "self-test",
        "0.10s",
        "0.25s",
        "0.50s",
        "1.00s",
        "2.00s",
        "pca",
        "rigid",
    ] {
        assert!(text.contains(needle), "{needle} missing:\n{text}");
    }
    // The spline does not fill 0.5 s stretches: its row says "-", not NaN.
    assert!(text.contains("0/20"), "{text}");
    assert!(!text.contains("NaN"), "{text}");
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn a_lab_tree_is_filled_into_the_same_tree() {
    // Project/Subject/Session folders, as Nexus keeps them, with the output
    // inside the input: the copies mirror the tree, and a second run does
    // not take the first one's copies for captures.
    let out = tmp("tree");
    let lab = out.join("lab");
    let captures = [("S01/Session 1", "S01_W1"), ("S02/Session 1", "S02_W2")];
    common::lab_tree(&lab, &captures);
    let filled = lab.join("filled");
    let reports = out.join("reports");
    let run = || {
        poulaine(&[
            "fill",
            lab.to_str().unwrap(),
            "-o",
            filled.to_str().unwrap(),
            "--report",
            reports.to_str().unwrap(),
        ])
    };
    for _ in 0..2 {
        let o = run();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let text = String::from_utf8_lossy(&o.stdout);
        assert_eq!(text.matches(" gaps, ").count(), 2, "{text}");
    }
    for (dir, name) in captures {
        let c = c3d::read_file(filled.join(dir).join(format!("{name}.c3d"))).unwrap();
        let input = c3d::read_file(lab.join(dir).join(format!("{name}.c3d"))).unwrap();
        assert_eq!(c.points.frames, input.points.frames);
        let r = json(&reports.join(dir).join(format!("{name}.json")));
        assert!(!r["gaps"].as_array().unwrap().is_empty());
    }
    assert!(!filled.join("filled").exists());
    // The input folder as its own output: refused, nothing touched.
    let before = std::fs::read(lab.join("S01/Session 1/S01_W1.c3d")).unwrap();
    let o = poulaine(&["fill", lab.to_str().unwrap(), "-o", lab.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("the output folder is the input folder"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(
        std::fs::read(lab.join("S01/Session 1/S01_W1.c3d")).unwrap(),
        before
    );
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn bad_input_fails_cleanly() {
    let out = tmp("bad");
    std::fs::create_dir_all(&out).unwrap();
    let target = out.join("out.c3d");
    let missing = out.join("nope.c3d");
    let o = poulaine(&[
        "fill",
        missing.to_str().unwrap(),
        "-o",
        target.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("nope.c3d"));
    // A truncated capture: error naming the file, nothing written.
    let bytes = std::fs::read(root().join("fixtures/walks-gapped/S01_W1.c3d")).unwrap();
    let cut = out.join("cut.c3d");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let o = poulaine(&[
        "fill",
        cut.to_str().unwrap(),
        "-o",
        target.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("cut.c3d"));
    assert!(!target.exists());
    let o = poulaine(&[
        "fill",
        cut.to_str().unwrap(),
        "-o",
        target.to_str().unwrap(),
        "--methods",
        "spline,magic",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("magic"));
    // In a folder, the broken file fails and the others are filled.
    let dir = out.join("in");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(&cut, dir.join("a_cut.c3d")).unwrap();
    std::fs::write(dir.join("b_good.c3d"), &bytes).unwrap();
    let o = poulaine(&[
        "fill",
        dir.to_str().unwrap(),
        "-o",
        out.join("filled").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("a_cut.c3d"));
    assert!(out.join("filled/b_good.c3d").is_file() && !out.join("filled/a_cut.c3d").exists());
    let leftovers: Vec<_> = std::fs::read_dir(out.join("filled")).unwrap().collect();
    assert_eq!(leftovers.len(), 1, "temporary files left behind");
    std::fs::remove_dir_all(&out).ok();
}

/// The mean RMSE of `method` on the `scenario` line of `length` s among
/// the rows of `bench fill --json`'s `mean` (None where it filled nothing).
fn mean_rmse(rows: &[Value], scenario: &str, length: f64, method: &str) -> Option<f64> {
    rows.iter()
        .find(|x| {
            x["scenario"] == scenario
                && x["length_s"].as_f64() == Some(length)
                && x["method"] == method
        })
        .and_then(|x| x["mean_rmse_mm"].as_f64())
}

#[test]
fn the_cascade_holds_its_own_on_real_gait_trials() {
    // The evaluation protocol of `poulaine bench fill` on the two complete
    // gait trials of the corpus (a few windows: this is a check of the
    // cascade's choices, the README's table uses more).
    let dir = corpus_dir().join("c3d-org");
    let files = [
        dir.join("sample_00/pyCGM2 lower limb CGM24 Walking01.c3d"),
        dir.join("sample_03/gait-pig-nz.c3d"),
    ];
    let o = poulaine(&[
        "bench",
        "fill",
        "--json",
        "--windows",
        "20",
        files[0].to_str().unwrap(),
        files[1].to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["files"][0]["markers"].as_array().unwrap().len(), 28);
    assert_eq!(r["files"][1]["markers"].as_array().unwrap().len(), 13);
    let rows = r["mean"].as_array().unwrap();
    let get = |scenario: &str, length: f64, method: &str| mean_rmse(rows, scenario, length, method);
    for scenario in ["single", "triple"] {
        // At 0.1 s, as good as the spline (within the windows' spread).
        let (c, s) = (
            get(scenario, 0.1, "cascade").unwrap(),
            get(scenario, 0.1, "spline").unwrap(),
        );
        assert!(c <= 1.15 * s, "{scenario} 0.1 s: cascade {c} spline {s}");
        // From 0.25 s, never far from the best single method that fills
        // every window, and far better than the spline.
        // And issue 4's goal: at most half of PredictMissingMarkers'
        // published mean errors (Gløersen & Federolf's figures on two
        // real gait trials, as the issue quotes them; tools/fill_peers.py
        // runs it on the same gaps, docs/fill.md).
        let published = match scenario {
            "single" => [3.17, 4.94, 6.96, 10.7],
            _ => [4.62, 4.71, 7.94, 13.1],
        };
        for (length, pmm) in [0.25, 0.5, 1.0, 2.0].into_iter().zip(published) {
            let c = get(scenario, length, "cascade").unwrap();
            let pca = get(scenario, length, "pca").unwrap();
            assert!(
                c <= 1.4 * pca,
                "{scenario} {length} s: cascade {c} pca {pca}"
            );
            assert!(
                c <= pmm / 2.0,
                "{scenario} {length} s: cascade {c} mm, goal {} mm",
                pmm / 2.0
            );
        }
    }
}

#[test]
fn a_marker_set_gives_rigid_donors_from_the_segment() {
    let out = tmp("markerset");
    std::fs::create_dir_all(&out).unwrap();
    let set: Value = serde_json::from_str(
        &std::fs::read_to_string(root().join("markersets/plug-in-gait.json")).unwrap(),
    )
    .unwrap();
    let segment_of = |label: &str| -> String {
        set["segments"]
            .as_object()
            .unwrap()
            .iter()
            .find(|(_, v)| v.as_array().unwrap().iter().any(|m| m == label))
            .map(|(k, _)| k.clone())
            .unwrap_or_default()
    };
    let mut rigid = 0;
    for name in names() {
        let input = root().join(format!("fixtures/walks-gapped/{name}.c3d"));
        let report = out.join("r.json");
        let o = poulaine(&[
            "fill",
            input.to_str().unwrap(),
            "-o",
            out.join("o.c3d").to_str().unwrap(),
            "--report",
            report.to_str().unwrap(),
            "--markerset",
            "plug-in-gait",
            "--methods",
            "rigid",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let r = json(&report);
        // The set's extra markers (CGM 2.x, SACR) are not in the fixtures.
        assert!(
            r["warnings"]
                .as_array()
                .unwrap()
                .iter()
                .any(|w| w.as_str().unwrap().contains("LTHAP"))
        );
        for g in r["gaps"].as_array().unwrap() {
            if g["method"] == "rigid" {
                rigid += 1;
                let seg = segment_of(g["marker"].as_str().unwrap());
                for d in g["donors"].as_array().unwrap() {
                    assert_eq!(segment_of(d.as_str().unwrap()), seg, "{g}");
                }
            }
        }
    }
    assert!(rigid > 5, "{rigid} rigid fills");
    let bad = out.join("bad.json");
    std::fs::write(&bad, "{\"name\": 3}").unwrap();
    let input = root().join("fixtures/walks-gapped/S01_W1.c3d");
    let o = poulaine(&[
        "fill",
        input.to_str().unwrap(),
        "-o",
        out.join("x.c3d").to_str().unwrap(),
        "--markerset",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("bad.json"));
    assert!(!out.join("x.c3d").exists());
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn every_readable_corpus_file_is_filled_or_refused_cleanly() {
    // Real files of every flavour (processors, storages, rates, model
    // outputs, gaps of every kind): each is filled, or refused with an
    // error naming it; never a panic, and measured samples never change.
    let out = tmp("corpus");
    std::fs::create_dir_all(&out).unwrap();
    let mut filled = 0;
    for e in common::entries() {
        let path = corpus_dir().join(e["path"].as_str().unwrap());
        let Ok(input) = c3d::read_file(&path) else {
            continue;
        };
        let target = out.join("o.c3d");
        let o = poulaine::fill::FillOptions::default();
        match poulaine::fill::file::fill_file(&path, &target, &o, false, None) {
            Ok(report) => {
                filled += 1;
                let output = c3d::read_file(&target).unwrap();
                for f in 0..input.points.frames {
                    for m in 0..input.points.count {
                        if input.points.is_valid(f, m) {
                            let (a, b) = (input.points.sample(f, m), output.points.sample(f, m));
                            assert_eq!(
                                a.map(f32::to_bits),
                                b.map(f32::to_bits),
                                "{}",
                                path.display()
                            );
                        }
                    }
                }
                assert_eq!(report.frames, input.points.frames);
            }
            Err(err) => assert!(
                err.to_string()
                    .contains(path.file_name().unwrap().to_str().unwrap()),
                "{err}"
            ),
        }
    }
    assert!(filled >= 40, "only {filled} corpus files filled");
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn long_gaps_in_short_trials_are_filled_from_the_whole_walk() {
    // The fixtures' walks last 3-4 s: a 2 s gap leaves about a second of
    // training frames, which the PCA must accept (it once asked for as
    // many as the gap had, refused, and pattern filled the gap 38 mm off
    // while the noise-free truth is known to the millimetre).
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/walks");
    let files: Vec<String> = ["S01_W1.c3d", "S05_W2.c3d", "S09_W1.c3d"]
        .iter()
        .map(|f| dir.join(f).to_str().unwrap().to_string())
        .collect();
    let mut args = vec!["bench", "fill", "--json", "--windows", "10"];
    args.extend(files.iter().map(String::as_str));
    let o = poulaine(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: Value = serde_json::from_slice(&o.stdout).unwrap();
    let rows = r["mean"].as_array().unwrap();
    for scenario in ["single", "triple"] {
        for length in [1.0, 2.0] {
            let row = |method: &str| mean_rmse(rows, scenario, length, method);
            let c = row("cascade").unwrap();
            assert!(c < 4.0, "{scenario} {length} s: cascade {c} mm");
            assert!(
                row("pca").is_some(),
                "{scenario} {length} s: the PCA refused"
            );
        }
    }
}

#[test]
fn expected_errors_are_honest_and_edge_gaps_are_filled_on_other_labs_trials() {
    // Two labs' complete trials (CGM 2.4 overground, an anatomical set on
    // a treadmill), markers chosen by `auto` (the set the labels fit):
    // per length, the PCA's fills in the cascade within 0.5-2 of the
    // error it expected (issue 20), edge gaps included; every edge window
    // filled. (With `none` the treadmill export's virtual points, PELO,
    // LFEO..., exact functions of the others, join the markers and the
    // ratios fall apart: docs/fill.md.)
    let files = [
        corpus_dir().join("c3d-org/sample_00/pyCGM2 lower limb CGM24 Walking01.c3d"),
        root().join("../shared/data/gait/gaitalytics/treadmill_events.c3d"),
    ];
    for file in &files {
        let o = poulaine(&[
            "bench",
            "fill",
            "--json",
            "--windows",
            "20",
            "--markerset",
            "auto",
            file.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let r: Value = serde_json::from_slice(&o.stdout).unwrap();
        let f = &r["files"][0];
        assert!(f["markers"].as_array().unwrap().len() >= 16);
        let mut judged = 0;
        for row in f["rows"].as_array().unwrap() {
            if row["method"] != "cascade" {
                continue;
            }
            if row["scenario"] == "edge" {
                assert_eq!(row["filled"], row["tried"], "{row}");
                assert!(row["tried"].as_u64().unwrap() > 0);
            }
            for h in row["honesty"].as_array().unwrap() {
                if h["method"] == "pca" && h["gaps"].as_u64().unwrap() >= 5 {
                    judged += 1;
                    let ratio = h["ratio"].as_f64().unwrap();
                    assert!(
                        (0.5..=2.0).contains(&ratio),
                        "{} {} {} s: actual / expected {ratio}",
                        file.display(),
                        row["scenario"],
                        row["length_s"]
                    );
                }
            }
        }
        assert!(judged >= 10, "{judged} lines judged");
    }
}

#[test]
fn the_peers_are_scored_on_the_gaps_the_cascade_was_and_agree_with_its_spline() {
    // `bench fill --gaps-out` writes the windows and the markers' data;
    // tools/fill_peers.py scores PredictMissingMarkers and a cubic spline
    // on them. Checked here: the exported positions are what an
    // independent reader (ezc3d) reads at the exported point indices; the
    // peers' script passes its own checks; the cascade's per-window errors
    // it reads average to the cascade's line of `--json`; and its spline,
    // written apart from poulaine's, agrees with poulaine's spline on the
    // same windows (both are cubic splines through the measured samples
    // either side, with different numbers of knots: within 1 %).
    let file = corpus_dir().join("c3d-org/sample_03/gait-pig-nz.c3d");
    let out = tmp("peers");
    std::fs::create_dir_all(&out).unwrap();
    let gaps = out.join("gaps.json");
    let o = poulaine(&[
        "bench",
        "fill",
        "--markerset",
        "auto",
        "--json",
        "--windows",
        "3",
        "--gaps-out",
        gaps.to_str().unwrap(),
        file.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bench: Value = serde_json::from_slice(&o.stdout).unwrap();
    let exported = json(&gaps);
    let f = &exported["files"][0];
    assert_eq!(f["labels"], bench["files"][0]["markers"]);
    assert_eq!(f["frames"], bench["files"][0]["frames"]);

    let read_back = r#"
import json, sys
import ezc3d, numpy as np
g = json.load(open(sys.argv[1]))["files"][0]
c = ezc3d.c3d(g["path"])
units = c["parameters"]["POINT"]["UNITS"]["value"][0].strip()
scale = 1000.0 if units == "m" else 1.0
x = c["data"]["points"][:3, g["points"], :].transpose(2, 1, 0) * scale
e = np.array(g["positions"]).reshape(g["frames"], len(g["labels"]), 3)
labels = c["parameters"]["POINT"]["LABELS"]["value"]
print(json.dumps({"shape": list(x.shape), "max_diff": float(np.abs(x - e).max()),
                  "labels": [labels[i] for i in g["points"]]}))
"#;
    let o = common::python(read_back, &[gaps.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["shape"][0], f["frames"]);
    assert!(r["max_diff"].as_f64().unwrap() < 1e-3, "{r}");
    for (theirs, ours) in r["labels"]
        .as_array()
        .unwrap()
        .iter()
        .zip(f["labels"].as_array().unwrap())
    {
        assert!(
            theirs.as_str().unwrap().ends_with(ours.as_str().unwrap()),
            "{theirs} {ours}"
        );
    }

    let peers = Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/fill_peers.py");
    let python = std::env::var("POULAINE_PYTHON").unwrap_or_else(|_| "python3".to_string());
    let o = std::process::Command::new(&python)
        .arg(&peers)
        .arg("--self-test")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let scored = out.join("peers.json");
    let o = std::process::Command::new(&python)
        .arg(&peers)
        .arg(&gaps)
        .arg("--json")
        .arg(&scored)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let scored = json(&scored);
    let rows = bench["files"][0]["rows"].as_array().unwrap();
    let mut compared = 0;
    for line in scored["files"][0]["lines"].as_array().unwrap() {
        let scenario = line["scenario"].as_str().unwrap();
        let length = line["length_s"].as_f64().unwrap();
        if line["windows"].as_u64().unwrap() == 0 {
            continue;
        }
        let ours = |method: &str| mean_rmse(rows, scenario, length, method);
        let cascade = line["cascade_mm"].as_f64().unwrap();
        assert!((cascade - ours("cascade").unwrap()).abs() < 1e-9, "{line}");
        for peer in ["pmm_r1_mm", "pmm_r2_mm"] {
            let e = line[peer].as_f64().unwrap_or(f64::NAN);
            assert!(e.is_finite() && e > 0.0 && e < 100.0, "{peer}: {line}");
        }
        if scenario != "edge" && length <= 0.25 {
            let (theirs, ours) = (line["spline_mm"].as_f64().unwrap(), ours("spline").unwrap());
            assert!(
                (theirs - ours).abs() <= 0.01 * ours,
                "{scenario} {length} s: peer {theirs} ours {ours}"
            );
            compared += 1;
        }
    }
    assert_eq!(compared, 4);
}
