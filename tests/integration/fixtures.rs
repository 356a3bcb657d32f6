//! The committed fixtures are exactly what the generator writes, and hold
//! what the formulas say.

use crate::common;

use std::path::PathBuf;

use poulaine::c3d::{self, Storage};
use poulaine::fixtures::{self, STATIC_FRAMES, STATIC_GAP, STATIC_MARKERS, STATIC_SUBJECT};

fn static_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures/static_trial.c3d")
}

#[test]
fn committed_static_trial_is_the_generators_output() {
    let bytes = c3d::write_bytes(&fixtures::static_trial(), Storage::Float).unwrap();
    let path = static_path();
    if std::env::var_os("POULAINE_UPDATE_FIXTURES").is_some() {
        std::fs::write(&path, &bytes).unwrap();
    }
    let committed = std::fs::read(&path).expect("fixtures/static_trial.c3d (POULAINE_UPDATE_FIXTURES=1 cargo test --test fixtures writes it)");
    assert!(
        committed == bytes,
        "fixtures/static_trial.c3d differs from the generator: regenerate it with POULAINE_UPDATE_FIXTURES=1 cargo test --test fixtures"
    );
}

#[test]
fn static_trial_reads_back_as_its_formulas() {
    let c = c3d::read_file(static_path()).unwrap();
    assert!(c.warnings.is_empty(), "{:?}", c.warnings);
    assert_eq!(c.points.frames, STATIC_FRAMES);
    assert_eq!(c.points.count, STATIC_MARKERS.len());
    assert_eq!(c.rate, 100.0);
    assert_eq!(c.units.as_deref(), Some("mm"));
    for (m, (name, _)) in STATIC_MARKERS.iter().enumerate() {
        assert_eq!(c.label(m), format!("{STATIC_SUBJECT}:{name}"));
        assert_eq!(c.normalised_label(m), *name);
        for f in 0..STATIC_FRAMES {
            let s = c.points.sample(f, m);
            let hidden = *name == "LTHI" && (STATIC_GAP.0..=STATIC_GAP.1).contains(&f);
            assert_eq!(s[3] < 0.0, hidden, "{name} frame {f}");
            if !hidden {
                let want = fixtures::static_trial_marker(m, f);
                for k in 0..3 {
                    assert!((f64::from(s[k]) - want[k]).abs() < 1e-4, "{name} frame {f}");
                }
                assert!((s[3] - 0.3).abs() < 1e-6);
                assert_eq!(c.points.camera_masks[f * c.points.count + m], 0b1111);
            }
        }
    }
    let ev: Vec<(&str, f64)> = c
        .events
        .iter()
        .map(|e| (e.label.as_str(), e.time))
        .collect();
    assert_eq!(ev.len(), 2);
    assert!(ev[0].0 == "Start" && (ev[0].1 - 0.2).abs() < 1e-6);
    assert_eq!(c.frame_of_time(ev[0].1), 20);
    let leg = c
        .parameters
        .get_path("processing:llEglength")
        .and_then(|p| p.as_f64());
    assert_eq!(leg, Some(900.0));
    assert_eq!(
        c.parameters.get("SUBJECTS", "NAMES").unwrap().as_strings(),
        vec![STATIC_SUBJECT.to_string()]
    );
}

#[test]
fn static_trial_reads_the_same_in_ezc3d() {
    let j = common::read_with("ezc3d", &[static_path()]).remove(0);
    assert!(j.get("error").is_none(), "{j}");
    assert_eq!(j["frames"], STATIC_FRAMES);
    let gap = STATIC_GAP.1 - STATIC_GAP.0 + 1;
    for (m, (name, _)) in STATIC_MARKERS.iter().enumerate() {
        let valid = if *name == "LTHI" {
            STATIC_FRAMES - gap
        } else {
            STATIC_FRAMES
        };
        assert_eq!(j["valid"][m], valid, "{name}");
        let mut sum = [0.0f64; 3];
        for f in 0..STATIC_FRAMES {
            if *name == "LTHI" && (STATIC_GAP.0..=STATIC_GAP.1).contains(&f) {
                continue;
            }
            let p = fixtures::static_trial_marker(m, f);
            for k in 0..3 {
                sum[k] += f64::from(p[k] as f32);
            }
        }
        for k in 0..3 {
            let got = j["sum"][m][k].as_f64().unwrap();
            assert!(
                (got - sum[k]).abs() < 1e-6 * sum[k].abs().max(1.0),
                "{name}: {got} != {}",
                sum[k]
            );
        }
    }
    assert_eq!(j["events"].as_array().unwrap().len(), 2);
    assert_eq!(j["processing"]["LLEGLENGTH"][0], 900.0);
}
