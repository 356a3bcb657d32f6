//! Real lab folders (issue 16): captures as labs leave them — partial
//! event labels, one cycle per foot, static trials, other marker sets —
//! each accounted for, every walk kept.

use crate::common;

use std::path::Path;

use common::{ok, poulaine, root, s, tmp};
use poulaine::c3d;

/// The rows of an extract folder's cycles, read by pyarrow (an
/// independent reader) as JSON objects.
fn cycles(dir: &Path) -> Vec<serde_json::Value> {
    let script = "import json, sys, pyarrow.parquet as pq; print(json.dumps(pq.read_table(sys.argv[1]).to_pylist()))";
    let o = common::python(script, &[s(&dir.join("cycles.parquet"))]);
    serde_json::from_str(&ok(&o)).unwrap()
}

#[test]
fn partial_event_labels_are_completed_from_the_kinematics() {
    // A walk with every event, and the same walk left as labs often leave
    // it: one foot strike per side, and no foot off of the right foot.
    let full = root().join("fixtures/walks/S03_W1.c3d");
    let mut c = c3d::read_file(&full).unwrap();
    let mut kept = Vec::new();
    let mut strikes = [0, 0];
    for e in &c.events {
        let side = usize::from(e.context.eq_ignore_ascii_case("right"));
        if e.label.eq_ignore_ascii_case("foot strike") {
            strikes[side] += 1;
            if strikes[side] == 1 {
                kept.push(e.clone());
            }
        } else if side == 0 {
            kept.push(e.clone());
        }
    }
    assert!(kept.len() < c.events.len());
    use c3d::parameter::Parameter;
    let labels: Vec<&str> = kept.iter().map(|e| e.label.as_str()).collect();
    let contexts: Vec<&str> = kept.iter().map(|e| e.context.as_str()).collect();
    let times: Vec<f32> = kept.iter().flat_map(|e| [0.0, e.time as f32]).collect();
    let mut t = Parameter::floats("TIMES", times);
    t.dimensions = vec![2, kept.len()];
    c.parameters
        .set("EVENT", Parameter::strings("LABELS", &labels));
    c.parameters
        .set("EVENT", Parameter::strings("CONTEXTS", &contexts));
    c.parameters.set("EVENT", t);
    c.parameters
        .set("EVENT", Parameter::int16("USED", kept.len() as i16));
    c.events = kept;
    let d = tmp("partial-events");
    std::fs::create_dir_all(&d).unwrap();
    let partial = d.join("partial.c3d");
    c3d::write_file(&c, &partial, c3d::Storage::Float).unwrap();
    let (a, b) = (tmp("partial-full-x"), tmp("partial-x"));
    ok(&poulaine(&["extract", s(&full), "-o", s(&a)]));
    ok(&poulaine(&["extract", s(&partial), "-o", s(&b)]));
    let (want, got) = (cycles(&a), cycles(&b));
    assert_eq!(got.len(), want.len(), "{got:?}");
    assert!(
        got.iter()
            .any(|r| r["events"].as_str().unwrap().contains("detected")),
        "{got:?}"
    );
    for (w, g) in want.iter().zip(&got) {
        assert_eq!((&w["side"], &w["cycle"]), (&g["side"], &g["cycle"]));
        // Detected strikes fall within a few frames of the file's.
        let frames =
            (w["first_frame"].as_i64().unwrap() - g["first_frame"].as_i64().unwrap()).abs();
        assert!(frames <= 3, "{w}\n{g}");
        let dl =
            (w["step_length_mm"].as_f64().unwrap() - g["step_length_mm"].as_f64().unwrap()).abs();
        assert!(dl < 15.0, "step length {dl} mm apart");
    }
    // The file's events alone bound no cycle of the right foot.
    let f = tmp("partial-file-x");
    ok(&poulaine(&[
        "extract",
        s(&partial),
        "-o",
        s(&f),
        "--events",
        "file",
    ]));
    assert!(cycles(&f).len() < want.len());
}

#[test]
fn a_foot_with_one_cycle_in_the_capture_has_its_stride() {
    // Walkers with one complete cycle per foot: no other cycle to take the
    // travel between mid-stances from.
    let d = tmp("one-cycle");
    ok(&poulaine(&[
        "fixtures",
        "--out",
        s(&d),
        "--subjects",
        "3",
        "--walks",
        "1",
        "--cycles",
        "1",
        "--seed",
        "11",
    ]));
    let x = tmp("one-cycle-x");
    ok(&poulaine(&["extract", s(&d), "-o", s(&x)]));
    let rows = cycles(&x);
    assert_eq!(rows.len(), 6, "{rows:?}");
    for r in &rows {
        let subject = r["subject"].as_str().unwrap();
        let truth: serde_json::Value = serde_json::from_slice(
            &std::fs::read(d.join("truth").join(format!("{subject}_W1.json"))).unwrap(),
        )
        .unwrap();
        let want = truth["walk"]["step_length_mm"].as_f64().unwrap();
        let got = r["step_length_mm"].as_f64().unwrap_or(f64::NAN);
        assert!(
            (got - want).abs() < 5.0,
            "{subject} {}: {got} against {want}",
            r["side"]
        );
    }
}

#[test]
fn the_clinical_step_width_is_the_distance_between_the_feet() {
    // The walker puts each ankle at its truth's step width from the line of
    // travel, one on each side: the feet are twice that apart.
    let x = tmp("clinical-width-x");
    ok(&poulaine(&[
        "extract",
        s(&root().join("fixtures/walks")),
        "-o",
        s(&x),
    ]));
    let rows = cycles(&x);
    assert_eq!(rows.len(), 80);
    for r in &rows {
        let subject = r["subject"].as_str().unwrap();
        let truth: Vec<f64> = ["W1", "W2"]
            .iter()
            .map(|w| {
                let t: serde_json::Value = serde_json::from_slice(
                    &std::fs::read(root().join(format!("fixtures/walks/truth/{subject}_{w}.json")))
                        .unwrap(),
                )
                .unwrap();
                t["walk"]["step_width_mm"].as_f64().unwrap()
            })
            .collect();
        let paper = r["step_width_mm"].as_f64().unwrap();
        let clinical = r["step_width_clinical_mm"].as_f64().unwrap();
        // The truth of this row's walk: the one whose width the paper's
        // measure matches (both walks of a subject may differ).
        let w = truth
            .iter()
            .copied()
            .min_by(|a, b| (a - paper).abs().total_cmp(&(b - paper).abs()))
            .unwrap();
        assert!(
            (clinical - 2.0 * w).abs() < 5.0,
            "{subject}: {clinical} against 2 × {w}"
        );
    }
}

/// `../shared/data/gait`: real walks of other labs as they left them.
fn gait_data() -> std::path::PathBuf {
    let d = root().join("../shared/data/gait");
    assert!(
        d.is_dir(),
        "{} is missing: the shared data must lie beside the checkout",
        d.display()
    );
    d
}

/// The walks of the current version of `db`, per capture path, read by
/// pyarrow from an export; and the manifest's sources.
fn walks_per_capture(
    db: &Path,
    tag: &str,
) -> (
    std::collections::BTreeMap<String, Vec<serde_json::Value>>,
    Vec<serde_json::Value>,
) {
    let out = tmp(tag);
    ok(&poulaine(&["db", "export", s(db), "-o", s(&out)]));
    let script = r#"
import json, sys, pathlib, pyarrow.parquet as pq
d = pathlib.Path(sys.argv[1])
paths = {r["trial"]: r["path"] for r in pq.read_table(d / "trials.parquet").to_pylist()}
by = {}
for r in pq.read_table(d / "walks.parquet").to_pylist():
    by.setdefault(paths[r["trial"]], []).append(r)
m = json.loads((d / "manifest.json").read_text())
print(json.dumps([by, m["sources"]]))
"#;
    let o = common::python(script, &[s(&out)]);
    let v: serde_json::Value = serde_json::from_str(&ok(&o)).unwrap();
    let by = v[0]
        .as_object()
        .unwrap()
        .iter()
        .map(|(k, w)| (k.clone(), w.as_array().unwrap().clone()))
        .collect();
    (by, v[1].as_array().unwrap().clone())
}

#[test]
fn a_real_lab_folder_with_default_options_keeps_its_walks_and_accounts_for_every_capture() {
    let data = gait_data();
    let captures = poulaine::capture::expand(std::slice::from_ref(&data), &[]).unwrap();
    assert!(captures.len() >= 12, "{captures:?}");
    // With the defaults, the whole folder at once.
    let db = tmp("lab-default-db");
    let o = poulaine(&["db", "build", s(&db), s(&data), "--keep-going"]);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    ok(&poulaine(&["db", "verify", s(&db)]));
    let (walks, sources) = walks_per_capture(&db, "lab-default-export");
    // Every capture: walks in the database, a reason in the manifest, or a
    // failure named on stderr.
    for c in &captures {
        let path = c.display().to_string();
        let source = sources.iter().find(|s| s["path"] == path.as_str());
        let n = walks.get(&path).map_or(0, Vec::len);
        match source {
            Some(s) if n == 0 => assert!(
                s["no_walk"].is_string(),
                "{path}: no walk and no reason: {s}"
            ),
            Some(s) => assert!(s["no_walk"].is_null() && s["markerset"].is_string(), "{s}"),
            None => assert!(
                err.contains(&path),
                "{path} is neither in the database nor named:\n{err}"
            ),
        }
    }
    // Every walk has its stride, and the paper's and the clinical width.
    for (path, w) in &walks {
        for r in w {
            assert!(
                r["step_length_mm"].as_f64().is_some_and(|v| v > 100.0),
                "{path}: {r}"
            );
            assert!(r["step_width_mm"].as_f64().is_some(), "{path}: {r}");
        }
    }
    let default: usize = walks.values().map(Vec::len).sum();
    // A careful run: each lab's files with the settings written by hand
    // (the marker set named, events detected, the treadmill said).
    let careful: Vec<(&str, Vec<&str>)> = vec![
        (
            "biomechzoo",
            vec!["--markerset", "plug-in-gait", "--events", "auto"],
        ),
        (
            "gaitalytics/test_small.c3d",
            vec!["--markerset", "plug-in-gait"],
        ),
        (
            "gaitalytics/treadmill_events.c3d",
            vec!["--markerset", "plug-in-gait", "--treadmill", "auto"],
        ),
        ("motonms/UNIPD", vec!["--markerset", "isb-cast"]),
        (
            "opensim",
            vec!["--markerset", "opensim", "--events", "auto"],
        ),
    ];
    let mut by_hand = 0;
    for (k, (sub, opts)) in careful.iter().enumerate() {
        let db = tmp(&format!("lab-careful-{k}"));
        let mut args = vec!["db", "build", s(&db)];
        let p = data.join(sub);
        args.push(s(&p));
        args.extend(opts.iter().copied());
        ok(&poulaine(&args));
        let (w, _) = walks_per_capture(&db, &format!("lab-careful-{k}-export"));
        by_hand += w.values().map(Vec::len).sum::<usize>();
    }
    assert!(by_hand > 0);
    assert!(
        default as f64 >= 0.9 * by_hand as f64,
        "default options kept {default} walks, the careful run {by_hand}"
    );
}

#[test]
fn extract_says_why_a_capture_gives_no_walk_and_which_set_read_it() {
    let x = tmp("static-x");
    let o = poulaine(&[
        "extract",
        s(&root().join("fixtures/static_trial.c3d")),
        "-o",
        s(&x),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("no walk: a static trial"), "{err}");
    assert!(
        err.contains("marker sets: Plug-in Gait lower body ×1"),
        "{err}"
    );
    // A folder of thigh and shank clusters only: named, with why.
    let uwa = gait_data().join("motonms/UWA");
    let o = poulaine(&["extract", s(&uwa), "-o", s(&tmp("uwa-x"))]);
    common::assert_fails_naming(
        &o,
        &["Fast Walking.c3d", "LKNE", "clusters", "static calibration"],
    );
}

#[test]
fn turning_cycles_are_not_stored_as_straight_walks_unless_asked() {
    let turn = gait_data().join("biomechzoo/HC030A22.c3d");
    let (a, b) = (tmp("turn-default"), tmp("turn-kept"));
    let o = poulaine(&["extract", s(&turn), "-o", s(&a)]);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(o.status.success(), "{err}");
    assert!(err.contains("the walk turns by"), "{err}");
    ok(&poulaine(&[
        "extract",
        s(&turn),
        "-o",
        s(&b),
        "--max-turn",
        "180",
    ]));
    let (kept, all) = (cycles(&a).len(), cycles(&b).len());
    assert!(kept > 0 && kept < all, "{kept} of {all} cycles kept");
    // A straight walk loses none.
    let straight = gait_data().join("biomechzoo/HC031A06.c3d");
    let (c, d) = (tmp("straight-default"), tmp("straight-kept"));
    ok(&poulaine(&["extract", s(&straight), "-o", s(&c)]));
    ok(&poulaine(&[
        "extract",
        s(&straight),
        "-o",
        s(&d),
        "--max-turn",
        "180",
    ]));
    assert_eq!(cycles(&c).len(), cycles(&d).len());
}

#[test]
fn the_main_job_takes_db_builds_options_and_lists_the_captures_that_gave_no_walk() {
    // Padova's landmarks and Western Australia's clusters, with the
    // defaults: the first builds, the second gives no walk (no knee or
    // ankle landmark), and the report says so.
    let out = tmp("pipeline-motonms");
    ok(&poulaine(&[
        "pipeline",
        s(&gait_data().join("motonms")),
        "-o",
        s(&out),
    ]));
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("Captures that gave no walk"), "{report}");
    let line = report
        .lines()
        .find(|l| l.contains("Fast Walking.c3d") && l.contains("no walk"))
        .unwrap_or_else(|| panic!("{report}"));
    assert!(line.contains("static calibration"), "{line}");
    // db build's options, recorded in the manifest.
    let out2 = tmp("pipeline-motonms-options");
    ok(&poulaine(&[
        "pipeline",
        s(&gait_data().join("motonms/UNIPD")),
        "-o",
        s(&out2),
        "--max-turn",
        "180",
        "--events",
        "auto",
    ]));
    let m: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out2.join("db/versions/v0001.json")).unwrap())
            .unwrap();
    assert_eq!(m["settings"]["extract"]["max_turn_deg"], 180.0, "{m}");
    assert_eq!(m["settings"]["extract"]["events"], "auto", "{m}");
}

#[test]
fn validate_names_every_walk_it_leaves_out() {
    // One subject: left out, nothing remains to synthesise its walks from.
    let db = tmp("validate-left-out-db");
    ok(&poulaine(&[
        "db",
        "build",
        s(&db),
        s(&root().join("fixtures/walks/S01_W1.c3d")),
    ]));
    let o = poulaine(&["validate", s(&db), "--leave-subject-out", "--no-angles"]);
    let err = common::assert_fails_naming(&o, &["no walk could be validated"]);
    let named = err.lines().filter(|l| l.contains("left out of")).count();
    // Four walks (two cycles a side), each for nearest and knn4.
    assert_eq!(named, 8, "{err}");
    assert!(
        err.contains("cannot be interpolated from the others") || err.contains("no other walk"),
        "{err}"
    );
}

#[test]
fn a_capture_built_again_with_other_settings_replaces_its_walks() {
    let db = tmp("rebuild-db");
    let (w1, w2) = (
        root().join("fixtures/walks/S01_W1.c3d"),
        root().join("fixtures/walks/S02_W1.c3d"),
    );
    // Every cycle turns by more than 0 degrees: S01 gives no walk.
    ok(&poulaine(&[
        "db",
        "build",
        s(&db),
        s(&w1),
        "--max-turn",
        "0",
    ]));
    ok(&poulaine(&["db", "build", s(&db), s(&w2)]));
    let (walks, sources) = walks_per_capture(&db, "rebuild-x1");
    assert_eq!(walks.get(&w1.display().to_string()).map_or(0, Vec::len), 0);
    let s1 = sources
        .iter()
        .find(|x| x["path"] == w1.display().to_string().as_str())
        .unwrap();
    assert!(s1["no_walk"].as_str().unwrap().contains("turns"), "{s1}");
    // The same settings: skipped, no version.
    let out = ok(&poulaine(&["db", "build", s(&db), s(&w2)]));
    assert!(out.contains("no version made"), "{out}");
    // Other settings: S01 made again, its walks in, said so.
    let o = poulaine(&["db", "build", s(&db), s(&w1)]);
    let said = format!("{}{}", ok(&o), String::from_utf8_lossy(&o.stderr));
    assert!(said.contains("under other settings"), "{said}");
    ok(&poulaine(&["db", "verify", s(&db)]));
    let (walks, sources) = walks_per_capture(&db, "rebuild-x2");
    assert_eq!(
        walks.get(&w1.display().to_string()).map_or(0, Vec::len),
        4,
        "{walks:?}"
    );
    assert_eq!(walks.get(&w2.display().to_string()).map_or(0, Vec::len), 4);
    assert_eq!(sources.len(), 2, "{sources:?}");
    let s1 = sources
        .iter()
        .find(|x| x["path"] == w1.display().to_string().as_str())
        .unwrap();
    assert!(s1["no_walk"].is_null(), "{s1}");
}

#[test]
fn a_walk_replaced_leaves_its_subjects_other_walks_as_they_were() {
    let db = tmp("replace-part-db");
    let (w1, w2) = (
        root().join("fixtures/walks/S01_W1.c3d"),
        root().join("fixtures/walks/S01_W2.c3d"),
    );
    ok(&poulaine(&["db", "build", s(&db), s(&w1), s(&w2)]));
    let (before, _) = walks_per_capture(&db, "replace-part-x1");
    // One capture of the subject made again under settings that keep none
    // of its cycles: its walks leave the subject's part, the other's stay.
    ok(&poulaine(&[
        "db",
        "build",
        s(&db),
        s(&w1),
        "--max-turn",
        "0",
    ]));
    ok(&poulaine(&["db", "verify", s(&db)]));
    let (after, sources) = walks_per_capture(&db, "replace-part-x2");
    assert_eq!(after.get(&w1.display().to_string()).map_or(0, Vec::len), 0);
    assert_eq!(
        after.get(&w2.display().to_string()),
        before.get(&w2.display().to_string())
    );
    assert_eq!(sources.len(), 2);
    // Version 1 is as it was.
    let out = tmp("replace-part-v1");
    ok(&poulaine(&[
        "db",
        "export",
        s(&db),
        "--version",
        "1",
        "-o",
        s(&out),
    ]));
}
