//! The fixed command-line interfaces, run as real processes.

use crate::common;

use std::path::Path;
use std::process::{Command, Output};

use common::{corpus_dir, entries};
use serde_json::Value;

fn poulaine(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_poulaine"))
        .args(args)
        .output()
        .expect("run poulaine")
}

fn corpus(p: &str) -> String {
    corpus_dir().join(p).to_string_lossy().into_owned()
}

#[test]
fn inspect_json_has_the_fixed_keys_and_the_reference_values() {
    let path = "c3d-org/sample_00/pyCGM2 lower limb CGM24 Walking01.c3d";
    let out = poulaine(&["inspect", &corpus(path), "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    for key in [
        "frames",
        "first_frame",
        "rate",
        "units",
        "scale",
        "processor",
        "storage",
        "labels",
        "events",
        "markers",
        "analog",
        "warnings",
    ] {
        assert!(j.get(key).is_some(), "missing key {key}");
    }
    // Exactly the keys the schema in schemas/ names, no more.
    let schema: Value = serde_json::from_str(
        &std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("schemas/inspect.schema.json"),
        )
        .unwrap(),
    )
    .unwrap();
    let props = schema["properties"].as_object().unwrap();
    for k in j.as_object().unwrap().keys() {
        assert!(
            props.contains_key(k),
            "key {k} not in schemas/inspect.schema.json"
        );
    }
    for k in schema["required"].as_array().unwrap() {
        assert!(
            j.get(k.as_str().unwrap()).is_some(),
            "required key {k} missing"
        );
    }
    let r = entries().into_iter().find(|e| e["path"] == path).unwrap();
    assert_eq!(j["frames"], r["frames"]);
    assert_eq!(j["first_frame"], r["header"]["first_frame"]);
    assert_eq!(j["rate"].as_f64(), r["point_rate"].as_f64());
    assert_eq!(j["units"], "mm");
    assert_eq!(j["processor"], "intel");
    assert_eq!(j["storage"], "float");
    assert_eq!(j["labels"], r["labels"]);
    assert_eq!(j["analog"]["channels"], r["analog_channels"]);
    assert_eq!(j["analog"]["rate"].as_f64(), r["analog_rate"].as_f64());
    let ev = j["events"].as_array().unwrap();
    let rev = r["events"].as_array().unwrap();
    assert_eq!(ev.len(), rev.len());
    for (a, b) in ev.iter().zip(rev) {
        assert_eq!(a["label"], b["label"]);
        assert_eq!(a["context"], b["context"]);
        assert!((a["time"].as_f64().unwrap() - b["time_s"].as_f64().unwrap()).abs() < 1e-9);
    }
    let m = &j["markers"][0];
    assert_eq!(m["label"], "PELO");
    assert_eq!(m["valid"], r["markers"][0]["valid"]);
    let s = m["sum"].as_array().unwrap();
    let rs = r["markers"][0]["sum"].as_array().unwrap();
    for k in 0..3 {
        let (a, b) = (s[k].as_f64().unwrap(), rs[k].as_f64().unwrap());
        assert!((a - b).abs() <= 1e-6 * b.abs(), "{a} != {b}");
    }
    // The readable form names the events and PROCESSING values.
    let out = poulaine(&["inspect", &corpus(path)]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("Foot Strike") && text.contains("LLEGLENGTH") && text.contains("860"),
        "{text}"
    );
}

#[test]
fn inspect_names_processor_types() {
    for (p, want) in [
        ("c3d-org/sample_01/Eb015vi.c3d", "dec"),
        ("c3d-org/sample_01/Eb015si.c3d", "sgi"),
        ("c3d-org/sample_01/Eb015pr.c3d", "intel"),
    ] {
        let out = poulaine(&["inspect", &corpus(p), "--json"]);
        let j: Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(j["processor"], want, "{p}");
    }
}

#[test]
fn unreadable_files_exit_2_with_one_line_naming_the_file() {
    for p in ["btk/others/Empty.c3d", "c3d-org/does-not-exist.c3d"] {
        let out = poulaine(&["inspect", &corpus(p)]);
        assert_eq!(out.status.code(), Some(2), "{p}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(err.contains(p.rsplit('/').next().unwrap()), "{err}");
        assert!(out.stdout.is_empty());
    }
    // A file cut inside its data section: the error gives the byte offset.
    let tmp = std::env::temp_dir().join(format!("poulaine-cli-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).unwrap();
    let full = std::fs::read(corpus("c3d-org/sample_01/Eb015pi.c3d")).unwrap();
    let cut = tmp.join("cut.c3d");
    std::fs::write(&cut, &full[..full.len() / 2]).unwrap();
    let out = poulaine(&["inspect", cut.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("cut.c3d")
            && err.contains("data section at byte")
            && err.contains("truncated"),
        "{err}"
    );
    std::fs::remove_dir_all(&tmp).ok();
}

#[test]
fn convert_leaves_nothing_behind_on_failure() {
    let tmp = std::env::temp_dir().join(format!("poulaine-convert-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).unwrap();
    let out_path = tmp.join("out.c3d");
    let out = poulaine(&[
        "convert",
        &corpus("btk/others/Empty.c3d"),
        out_path.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(!out_path.exists());
    // A destination folder that does not exist: an error, no stray file.
    let missing = tmp.join("no/such/dir/out.c3d");
    let out = poulaine(&[
        "convert",
        &corpus("c3d-org/sample_01/Eb015pi.c3d"),
        missing.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    // Success replaces an existing file whole.
    std::fs::write(&out_path, b"old").unwrap();
    let out = poulaine(&[
        "convert",
        &corpus("c3d-org/sample_01/Eb015pi.c3d"),
        out_path.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    assert!(std::fs::metadata(&out_path).unwrap().len() > 512);
    let leftovers: Vec<_> = std::fs::read_dir(&tmp)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    std::fs::remove_dir_all(&tmp).ok();
}

#[test]
fn bench_read_json_reports_throughput() {
    let a = corpus("c3d-org/sample_01/Eb015pi.c3d");
    let b = corpus("c3d-org/sample_01/Eb015vr.c3d");
    let out = poulaine(&["bench", "read", &a, &b, "--json", "--seconds", "0.05"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: Value = serde_json::from_slice(&out.stdout).unwrap();
    let files = j["files"].as_array().unwrap();
    assert_eq!(files.len(), 2);
    assert_eq!(files[0]["path"], a);
    assert_eq!(
        files[0]["bytes"].as_u64(),
        Some(std::fs::metadata(Path::new(&a)).unwrap().len())
    );
    assert!(files[0]["mb_s"].as_f64().unwrap() > 0.0);
    assert!(j["aggregate_mb_s"].as_f64().unwrap() > 0.0);
}

#[test]
fn bench_ik_json_has_its_fixed_keys() {
    // 8,000 frames, 66 cycles of the bench's path: the null-space search
    // holds the ankles within 0.01 mm all along; the minimum-norm solve
    // alone drifts from cycle to cycle (reported apart, measured at 2.6 mm
    // by frame 5,786 and 96 mm by 10,000).
    let o = common::poulaine(&["bench", "ik", "--frames", "8000", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["frames_per_s_mds"].as_f64().unwrap() > 0.0);
    assert!(v["us_per_step_dls"].as_f64().unwrap() > 0.0);
    assert!(v["ankle_error_max_mm"].as_f64().unwrap() < 0.01, "{v}");
    assert!(
        v["ankle_error_max_mm_dls"].as_f64().unwrap().is_finite(),
        "{v}"
    );
    assert_eq!(v["frames"], 8000);
}
