//! Every file of `shared/data/c3d/reference.json` read by our reader and
//! compared with the values of the trusted reference reader.
#![allow(clippy::needless_range_loop)]

use crate::common;

use common::{close, corpus_dir, entries};
use poulaine::c3d::{self, C3d};
use poulaine::inspect::marker_statistics;
use serde_json::Value;

/// Compares a read file with a reference entry (or its `recovered` part);
/// returns the differences.
fn compare(c: &C3d, r: &Value, compare_samples: bool) -> Vec<String> {
    let mut d = Vec::new();
    let mut check = |ok: bool, what: String| {
        if !ok {
            d.push(what);
        }
    };
    let frames = r["frames"].as_u64().unwrap() as usize;
    check(
        c.points.frames == frames,
        format!("frames {} != {frames}", c.points.frames),
    );
    let count = r["point_count"].as_u64().unwrap() as usize;
    check(
        c.points.count == count,
        format!("point count {} != {count}", c.points.count),
    );
    let rate = r["point_rate"].as_f64().unwrap();
    check(close(c.rate, rate), format!("rate {} != {rate}", c.rate));
    let scale = r["point_scale"].as_f64().unwrap();
    check(
        close(f64::from(c.scale), scale),
        format!("scale {} != {scale}", c.scale),
    );
    let proc_ = match c.processor {
        c3d::Processor::Intel => "intel",
        c3d::Processor::Dec => "dec",
        c3d::Processor::Sgi => "mips",
    };
    check(
        r["processor"] == proc_,
        format!("processor {proc_} != {}", r["processor"]),
    );
    check(
        r["storage"] == c.storage.name(),
        format!("storage {} != {}", c.storage.name(), r["storage"]),
    );
    let units = r["point_units"].as_str().map(str::to_string);
    check(
        c.units == units,
        format!("units {:?} != {units:?}", c.units),
    );
    let labels: Vec<String> = r["labels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l.as_str().unwrap().to_string())
        .collect();
    check(
        c.labels == labels,
        format!("labels {:?} != {labels:?}", c.labels),
    );
    let ch = r["analog_channels"].as_u64().unwrap() as usize;
    check(
        c.analog.channels == ch,
        format!("analog channels {} != {ch}", c.analog.channels),
    );
    if ch > 0 {
        let ar = r["analog_rate"].as_f64().unwrap();
        check(
            close(c.analog.rate, ar),
            format!("analog rate {} != {ar}", c.analog.rate),
        );
    }
    let events = r["events"].as_array().unwrap();
    check(
        c.events.len() == events.len(),
        format!("{} events != {}", c.events.len(), events.len()),
    );
    for (e, re) in c.events.iter().zip(events) {
        check(
            e.label == re["label"].as_str().unwrap()
                && e.context == re["context"].as_str().unwrap()
                && (e.time - re["time_s"].as_f64().unwrap()).abs() < 1e-6,
            format!("event {e:?} != {re}"),
        );
    }
    let hev = r["header_events"].as_array().unwrap();
    check(
        c.header.events.len() == hev.len(),
        format!("{} header events != {}", c.header.events.len(), hev.len()),
    );
    for (e, re) in c.header.events.iter().zip(hev) {
        check(
            e.label == re["label"].as_str().unwrap()
                && (f64::from(e.time) - re["time_s"].as_f64().unwrap()).abs() < 1e-6,
            format!("header event {e:?} != {re}"),
        );
    }
    match &r["subjects"] {
        Value::Null => {}
        s => {
            let want: Vec<String> = s
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_str().unwrap().to_string())
                .collect();
            let got = c
                .parameters
                .get("SUBJECTS", "NAMES")
                .map(|p| p.as_strings())
                .unwrap_or_default();
            check(got == want, format!("subjects {got:?} != {want:?}"));
        }
    }
    if let Some(proc_map) = r["processing"].as_object() {
        for (name, vals) in proc_map {
            let got = c.parameters.get("PROCESSING", name).map(|p| p.as_f64s());
            let want: Vec<f64> = vals
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            check(
                got.as_ref().is_some_and(|g| {
                    g.len() == want.len() && g.iter().zip(&want).all(|(a, b)| close(*a, *b))
                }),
                format!("PROCESSING:{name} {got:?} != {want:?}"),
            );
        }
    }
    let stats = marker_statistics(c);
    let markers = r["markers"].as_array().unwrap();
    check(
        stats.len() == markers.len(),
        format!("{} markers != {}", stats.len(), markers.len()),
    );
    if !compare_samples {
        return d;
    }
    for (i, (m, rm)) in stats.iter().zip(markers).enumerate() {
        let valid = rm["valid"].as_u64().unwrap() as usize;
        if m.valid != valid {
            check(
                false,
                format!("marker {i} {:?}: valid {} != {valid}", m.label, m.valid),
            );
            continue;
        }
        let nonfinite = rm["nonfinite_valid"].as_u64().unwrap() as usize;
        let finite = valid - nonfinite;
        if finite > 0 {
            let sum = rm["sum"].as_array().unwrap();
            for k in 0..3 {
                let want = sum[k].as_f64().unwrap() / finite as f64;
                let got = m.sum[k] / finite as f64;
                check(
                    close(got, want),
                    format!("marker {i} {:?}: mean[{k}] {got} != {want}", m.label),
                );
            }
        }
        for key in ["first", "middle", "last"] {
            let s = &rm[key];
            if s.is_null() {
                continue;
            }
            let f = s["frame"].as_u64().unwrap() as usize;
            let got = c.points.sample(f, i);
            check(
                got[3] >= 0.0,
                format!("marker {i} {key} frame {f} not valid"),
            );
            if let Some(xyz) = s["xyz"].as_array() {
                for k in 0..3 {
                    if let Some(v) = xyz[k].as_f64() {
                        check(
                            close(f64::from(got[k]), v),
                            format!("marker {i} {key} frame {f} xyz[{k}] {} != {v}", got[k]),
                        );
                    }
                }
            }
            if let Some(res) = s["residual"].as_f64() {
                check(
                    close(f64::from(got[3]), res),
                    format!("marker {i} {key} frame {f} residual {} != {res}", got[3]),
                );
            }
            if let Some(mask) = s["camera_mask"].as_u64() {
                let m = c.points.camera_masks[f * c.points.count + i];
                check(
                    u64::from(m) == mask,
                    format!("marker {i} {key} frame {f} camera mask {m} != {mask}"),
                );
            }
        }
    }
    d
}

/// Files whose reference sample values are wrong, with the independent
/// check that shows it in its own test below.
///
/// `evart.c3d`: the corpus README says the data are laid out with 16 analog
/// samples per frame (448 words) and that the header's 17 gives garbage;
/// the bytes say the opposite. With 476 words per frame the data end in the
/// file's last block and every trajectory is continuous (RSHO moves from
/// x = 1758 mm to −1897 mm at shoulder height, z ≈ 1440 mm); with 448, from
/// frame 1 on, the "points" are analog words (x ≈ y ≈ z ≈ 141 mm). The
/// reference was read by ezc3d with 448, so its counts and sums are those
/// of misaligned words. Everything else of the entry is still compared.
const REFERENCE_SAMPLES_WRONG: &[&str] = &["c3d-org/sample_11/evart.c3d"];

#[test]
fn evart_is_read_with_the_layout_its_bytes_have() {
    let c = c3d::read_file(corpus_dir().join("c3d-org/sample_11/evart.c3d")).unwrap();
    assert_eq!(c.analog.channels, 28);
    assert_eq!(
        c.analog.samples_per_frame, 17,
        "header layout: 17 samples per frame"
    );
    assert!(
        c.warnings
            .iter()
            .any(|w| w.message.contains("not a whole number")),
        "{:?}",
        c.warnings
    );
    // Continuity: at 60 Hz no marker of a walking subject moves 100 mm
    // between two consecutive valid frames (a swinging foot: about 4 m/s).
    let p = &c.points;
    let mut max_jump = 0.0f32;
    let mut pairs = 0;
    for m in 0..p.count {
        for f in 1..p.frames {
            let (a, b) = (p.sample(f - 1, m), p.sample(f, m));
            if a[3] >= 0.0 && b[3] >= 0.0 {
                let d =
                    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
                max_jump = max_jump.max(d);
                pairs += 1;
            }
        }
    }
    assert!(pairs > 4000, "{pairs} pairs");
    assert!(max_jump < 100.0, "max jump {max_jump} mm");
    let rsho = c.point_index("RSHO").unwrap();
    let z: Vec<f32> = (0..p.frames)
        .filter(|&f| p.is_valid(f, rsho))
        .map(|f| p.sample(f, rsho)[2])
        .collect();
    assert!(
        z.iter().all(|&z| (1350.0..1550.0).contains(&z)),
        "RSHO height"
    );
}

#[test]
fn every_corpus_file_matches_its_reference() {
    let dir = corpus_dir();
    let mut failures = Vec::new();
    let mut checked = 0;
    for e in entries() {
        let path = e["path"].as_str().unwrap();
        let result = c3d::read_file(dir.join(path));
        match (e["expected"].as_str().unwrap(), result) {
            ("ok", Ok(c)) => {
                let samples = !REFERENCE_SAMPLES_WRONG.contains(&path);
                for diff in compare(&c, &e, samples) {
                    failures.push(format!("{path}: {diff}"));
                }
                checked += 1;
            }
            ("ok", Err(err)) => failures.push(format!("{path}: expected ok, got error {err}")),
            ("error", Err(err)) => {
                let msg = err.to_string();
                assert!(
                    msg.contains(path.rsplit('/').next().unwrap()),
                    "{path}: error does not name the file: {msg}"
                );
                checked += 1;
            }
            ("error", Ok(c)) => match e.get("recovered") {
                Some(rec) => {
                    assert!(
                        !c.warnings.is_empty(),
                        "{path}: recovered without a warning"
                    );
                    for diff in compare(&c, rec, true) {
                        failures.push(format!("{path} (recovered): {diff}"));
                    }
                    checked += 1;
                }
                None => failures.push(format!("{path}: expected an error, read without one")),
            },
            (x, _) => failures.push(format!("{path}: unknown expectation {x}")),
        }
    }
    assert!(checked >= 46, "only {checked} files checked");
    assert!(
        failures.is_empty(),
        "{} differences:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
