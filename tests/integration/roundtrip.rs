//! Read → `poulaine convert` (a real process) → read, for every readable
//! corpus file in float and integer storage: our reader, ezc3d and pyc3d
//! must see the same points, validity, labels, rate and events in what we
//! wrote, and every parameter must survive.

#![allow(clippy::needless_range_loop)]

use crate::common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{close, corpus_dir, entries, read_with};
use poulaine::c3d::{self, C3d, ParameterData, Storage};
use poulaine::inspect::marker_statistics;
use serde_json::Value;

/// Parameters the writer sets from the layout of the file it writes.
const LAYOUT: &[(&str, &str)] = &[
    ("POINT", "USED"),
    ("POINT", "SCALE"),
    ("POINT", "RATE"),
    ("POINT", "DATA_START"),
    ("POINT", "FRAMES"),
    ("POINT", "LABELS"),
    ("ANALOG", "USED"),
    ("ANALOG", "RATE"),
    ("ANALOG", "SCALE"),
    ("ANALOG", "OFFSET"),
    ("ANALOG", "GEN_SCALE"),
    ("ANALOG", "FORMAT"),
    ("ANALOG", "LABELS"),
    ("TRIAL", "ACTUAL_START_FIELD"),
    ("TRIAL", "ACTUAL_END_FIELD"),
];

fn readable() -> Vec<(String, PathBuf)> {
    let dir = corpus_dir();
    entries()
        .into_iter()
        .filter(|e| e["expected"] == "ok" || e.get("recovered").is_some())
        .map(|e| {
            let p = e["path"].as_str().unwrap().to_string();
            let full = dir.join(&p);
            (p, full)
        })
        .collect()
}

fn convert(input: &Path, output: &Path, storage: &str) {
    let out = Command::new(env!("CARGO_BIN_EXE_poulaine"))
        .args(["convert"])
        .arg(input)
        .arg(output)
        .args(["--storage", storage])
        .output()
        .expect("run poulaine convert");
    assert!(
        out.status.success(),
        "convert {} failed: {}",
        input.display(),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Differences between the original reading and the reading of our output.
fn compare_c3d(orig: &C3d, back: &C3d, storage: Storage) -> Vec<String> {
    let mut d = Vec::new();
    let p = &orig.points;
    let q = &back.points;
    if (p.frames, p.count) != (q.frames, q.count) {
        return vec![format!(
            "shape {}x{} != {}x{}",
            p.frames, p.count, q.frames, q.count
        )];
    }
    if orig.rate as f32 != back.rate as f32 {
        d.push(format!("rate {} != {}", orig.rate, back.rate));
    }
    let mut labels = orig.labels.clone();
    if labels.len() < p.count {
        labels.resize(p.count, String::new());
    }
    if labels != back.labels {
        d.push(format!("labels {:?} != {:?}", labels, back.labels));
    }
    if orig.events != back.events {
        d.push(format!("events {:?} != {:?}", orig.events, back.events));
    }
    if orig.header.events != back.header.events {
        d.push("header events differ".into());
    }
    let tol = match storage {
        Storage::Float => 0.0,
        Storage::Int => back.scale * 0.5,
    };
    let mut bad = 0;
    for f in 0..p.frames {
        for m in 0..p.count {
            let a = p.sample(f, m);
            let b = q.sample(f, m);
            let finite = a[..3].iter().all(|v| v.is_finite());
            let want_valid = a[3] >= 0.0 && (storage == Storage::Float || finite);
            if want_valid != (b[3] >= 0.0) {
                bad += 1;
                continue;
            }
            if !want_valid {
                continue;
            }
            for k in 0..3 {
                // Half a quantisation step, plus the f32 rounding of v / scale.
                let allowed = tol + 4.0 * f32::EPSILON * a[k].abs();
                let same = if a[k].is_nan() {
                    b[k].is_nan()
                } else {
                    (a[k] - b[k]).abs() <= allowed
                };
                if !same {
                    bad += 1;
                }
            }
            let rtol = back.scale.abs() * 0.5001 + 1e-6;
            if a[3] <= 255.0 * back.scale.abs()
                && (a[3] - b[3]).abs() > rtol.max(orig.scale.abs() * 0.5001)
            {
                bad += 1;
            }
            if p.camera_masks[f * p.count + m] != q.camera_masks[f * q.count + m] {
                bad += 1;
            }
        }
    }
    if bad > 0 {
        d.push(format!("{bad} sample differences"));
    }
    // Analog: same scaled values.
    let (a, b) = (&orig.analog, &back.analog);
    if a.channels != b.channels || a.raw.len() != b.raw.len() {
        d.push(format!(
            "analog {}ch/{} != {}ch/{}",
            a.channels,
            a.raw.len(),
            b.channels,
            b.raw.len()
        ));
    } else if a.channels > 0 {
        let mut worst = 0.0f64;
        for c in 0..a.channels {
            let step = f64::from(b.scale[c] * b.gen_scale).abs();
            for s in 0..a.samples() {
                let (x, y) = (a.value(s, c), b.value(s, c));
                if x.is_finite() {
                    let allowed = match storage {
                        Storage::Float => 1e-6 * x.abs().max(1.0),
                        Storage::Int => step * 0.5 + 1e-6 * x.abs().max(step),
                    };
                    worst = worst.max((x - y).abs() / allowed);
                }
            }
        }
        if worst > 1.0 {
            d.push(format!("analog values differ ({worst:.2} × tolerance)"));
        }
    }
    // Every parameter survives (first occurrence of each name).
    for g in &orig.parameters.groups {
        for prm in &g.parameters {
            if LAYOUT.iter().any(|(lg, ln)| {
                lg.eq_ignore_ascii_case(&g.name) && ln.eq_ignore_ascii_case(&prm.name)
            }) || prm.name.to_ascii_uppercase().starts_with("LABELS")
                && (g.name.eq_ignore_ascii_case("POINT") || g.name.eq_ignore_ascii_case("ANALOG"))
            {
                continue;
            }
            let first = orig.parameters.get(&g.name, &prm.name).unwrap();
            match back.parameters.get(&g.name, &prm.name) {
                None => d.push(format!("{}:{} lost", g.name, prm.name)),
                Some(bp) => {
                    let same_data = match (&first.data, &bp.data) {
                        (ParameterData::Float(x), ParameterData::Float(y)) => {
                            x.len() == y.len()
                                && x.iter().zip(y).all(|(u, v)| {
                                    u.to_bits() == v.to_bits() || (u.is_nan() && v.is_nan())
                                })
                        }
                        (x, y) => x == y,
                    };
                    if !same_data
                        || bp.dimensions != first.dimensions
                        || bp.description != first.description
                        || bp.locked != first.locked
                    {
                        d.push(format!("{}:{} changed", g.name, prm.name));
                    }
                }
            }
        }
    }
    d
}

/// `nan_invalid`: the reader counts valid samples with NaN coordinates as
/// invalid (pyc3d does, on the original files as on ours).
fn compare_external(ours: &C3d, theirs: &Value, nan_invalid: bool) -> Vec<String> {
    let mut d = Vec::new();
    if let Some(e) = theirs.get("error") {
        return vec![format!("refused the file: {e}")];
    }
    let p = &ours.points;
    if theirs["frames"].as_u64() != Some(p.frames as u64) {
        d.push(format!("frames {} != {}", theirs["frames"], p.frames));
    }
    if theirs["points"].as_u64() != Some(p.count as u64) {
        d.push(format!("points {} != {}", theirs["points"], p.count));
    }
    if !close(theirs["rate"].as_f64().unwrap(), ours.rate) {
        d.push(format!("rate {} != {}", theirs["rate"], ours.rate));
    }
    let labels: Vec<String> = theirs["labels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l.as_str().unwrap().to_string())
        .collect();
    if labels != ours.labels {
        d.push(format!("labels {labels:?} != {:?}", ours.labels));
    }
    let ev = theirs["events"].as_array().unwrap();
    if ev.len() != ours.events.len() {
        d.push(format!("{} events != {}", ev.len(), ours.events.len()));
    } else {
        for (e, t) in ours.events.iter().zip(ev) {
            if e.label != t["label"].as_str().unwrap()
                || e.context != t["context"].as_str().unwrap()
                || (e.time - t["time"].as_f64().unwrap()).abs() > 1e-5
            {
                d.push(format!("event {e:?} != {t}"));
            }
        }
    }
    if theirs["analog_channels"].as_u64() != Some(ours.analog.channels as u64) {
        d.push(format!(
            "analog channels {} != {}",
            theirs["analog_channels"], ours.analog.channels
        ));
    }
    let stats = marker_statistics(ours);
    let valid = theirs["valid"].as_array().unwrap();
    let sums = theirs["sum"].as_array().unwrap();
    for (i, m) in stats.iter().enumerate() {
        let nonfinite = (0..p.frames)
            .filter(|&f| p.is_valid(f, i) && p.sample(f, i)[..3].iter().any(|v| !v.is_finite()))
            .count();
        let expected = if nan_invalid {
            m.valid - nonfinite
        } else {
            m.valid
        };
        if valid[i].as_u64() != Some(expected as u64) {
            d.push(format!(
                "marker {i} {:?}: valid {} != {expected}",
                m.label, valid[i]
            ));
            continue;
        }
        let finite = m.valid - nonfinite;
        if finite == 0 {
            continue;
        }
        for k in 0..3 {
            let t = sums[i][k].as_f64().unwrap() / finite as f64;
            let o = m.sum[k] / finite as f64;
            if !close(t, o) {
                d.push(format!("marker {i} {:?}: mean[{k}] {t} != {o}", m.label));
            }
        }
    }
    d
}

#[test]
fn convert_round_trips_and_other_readers_agree() {
    let tmp = std::env::temp_dir().join(format!("poulaine-roundtrip-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).unwrap();
    let mut failures = Vec::new();
    let mut outputs = Vec::new();
    for (i, (name, path)) in readable().iter().enumerate() {
        let orig = c3d::read_file(path).unwrap();
        for (storage, sname) in [(Storage::Float, "float"), (Storage::Int, "int")] {
            let out = tmp.join(format!("{i:02}_{sname}.c3d"));
            convert(path, &out, sname);
            let back = c3d::read_file(&out)
                .unwrap_or_else(|e| panic!("{name} ({sname}) written unreadable: {e}"));
            assert_eq!(back.storage, storage);
            for diff in compare_c3d(&orig, &back, storage) {
                failures.push(format!("{name} ({sname}): {diff}"));
            }
            outputs.push((format!("{name} ({sname})"), out, back));
        }
    }
    assert!(outputs.len() >= 90, "{} outputs", outputs.len());
    let files: Vec<PathBuf> = outputs.iter().map(|o| o.1.clone()).collect();
    for reader in ["ezc3d", "pyc3d"] {
        let results = read_with(reader, &files);
        assert_eq!(results.len(), files.len());
        for ((name, _, back), theirs) in outputs.iter().zip(&results) {
            for diff in compare_external(back, theirs, reader == "pyc3d") {
                failures.push(format!("{reader} on {name}: {diff}"));
            }
        }
    }
    std::fs::remove_dir_all(&tmp).ok();
    assert!(
        failures.is_empty(),
        "{} differences:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
