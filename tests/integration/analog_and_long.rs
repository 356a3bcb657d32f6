//! Analog values against ezc3d on the original corpus files, and captures
//! longer than the header's 65535 frames.

use crate::common;

use std::path::PathBuf;

use common::{corpus_dir, entries};
use poulaine::c3d::{self, C3d, Points, Storage};
use serde_json::Value;

fn ezc3d(files: &[PathBuf]) -> Vec<Value> {
    common::read_with("ezc3d", files)
}

/// Per channel, the sum of (raw − offset) · scale · gen_scale equals
/// ezc3d's sum of its scaled analog values, on every corpus file whose
/// reference reader is ezc3d (ezc3d misreads or refuses the others).
#[test]
fn analog_values_match_ezc3d() {
    let dir = corpus_dir();
    let chosen: Vec<String> = entries()
        .into_iter()
        .filter(|e| {
            e["expected"] == "ok"
                && e["trusted_by"] == "ezc3d"
                && e["analog_channels"].as_u64() > Some(0)
        })
        .map(|e| e["path"].as_str().unwrap().to_string())
        .filter(|p| !p.ends_with("evart.c3d")) // ezc3d uses the wrong layout there (tests/corpus.rs)
        .collect();
    assert!(chosen.len() >= 10, "{} files", chosen.len());
    let files: Vec<PathBuf> = chosen.iter().map(|p| dir.join(p)).collect();
    let theirs = ezc3d(&files);
    let mut failures = Vec::new();
    for ((name, path), t) in chosen.iter().zip(&files).zip(&theirs) {
        if t.get("error").is_some() {
            continue;
        }
        let c = c3d::read_file(path).unwrap();
        let sums = t["analog_sum"].as_array().unwrap();
        if sums.len() != c.analog.channels
            || t["analog_samples"].as_u64() != Some(c.analog.samples() as u64)
        {
            failures.push(format!(
                "{name}: {} channels × {} samples, ezc3d {} × {}",
                c.analog.channels,
                c.analog.samples(),
                sums.len(),
                t["analog_samples"]
            ));
            continue;
        }
        for (ch, s) in sums.iter().enumerate() {
            let ours: f64 = c.analog.channel(ch).iter().sum();
            let want = s.as_f64().unwrap();
            let scale = f64::from(c.analog.scale[ch] * c.analog.gen_scale).abs();
            let tol = 1e-6 * want.abs() + 1e-6 * scale * c.analog.samples() as f64 + 1e-9;
            if (ours - want).abs() > tol {
                failures.push(format!("{name} channel {ch}: {ours} != {want}"));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

fn long_capture(frames: usize) -> C3d {
    let mut p = Points {
        count: 1,
        frames,
        values: vec![0.0; frames * 4],
        camera_masks: vec![0; frames],
    };
    for f in 0..frames {
        p.values[4 * f] = (f % 1000) as f32;
        p.values[4 * f + 1] = (f / 1000) as f32;
        p.values[4 * f + 2] = 1.0;
    }
    C3d::new(1000.0, "mm", vec!["M1".into()], p)
}

fn rename(bytes: &mut [u8], from: &[u8], to: &[u8]) {
    let i = bytes
        .windows(from.len())
        .position(|w| w == from)
        .expect("name present");
    bytes[i..i + to.len()].copy_from_slice(to);
}

#[test]
fn more_than_65535_frames_from_trial_fields_or_the_data_size() {
    let frames = 70_000;
    let bytes = c3d::write_bytes(&long_capture(frames), Storage::Float).unwrap();
    let check = |b: &[u8], how: &str| {
        let c = c3d::read_bytes(b).unwrap();
        assert_eq!(c.points.frames, frames, "{how}");
        assert_eq!(c.header.last_frame, 65535, "{how}");
        let s = c.points.sample(frames - 1, 0);
        assert_eq!((s[0], s[1]), (999.0, 69.0), "{how}");
        c
    };
    // TRIAL:ACTUAL_START_FIELD / END_FIELD, as the writer stores them.
    let c = check(&bytes, "TRIAL");
    assert!(c.parameters.get("TRIAL", "ACTUAL_END_FIELD").is_some());
    // Without TRIAL, POINT:FRAMES saturates at 65535 like the header: the
    // data size (less the zero padding of the last block) decides.
    let mut b = bytes.clone();
    rename(&mut b, b"TRIAL", b"TRIAX");
    check(&b, "POINT:FRAMES saturated");
    // Without either: the data size, since the header count saturates.
    rename(&mut b, b"FRAMES", b"FRAMEZ");
    let c = check(&b, "data size");
    assert!(c.warnings.iter().any(|w| w.message.contains("data size")));
    // ezc3d reads our long file the same way.
    let tmp = std::env::temp_dir().join(format!("poulaine-long-{}.c3d", std::process::id()));
    std::fs::write(&tmp, &bytes).unwrap();
    let t = ezc3d(std::slice::from_ref(&tmp));
    std::fs::remove_file(&tmp).ok();
    assert_eq!(t[0]["frames"], frames, "{}", t[0]);
    assert_eq!(t[0]["valid"][0], frames);
}
