//! `poulaine ingest` of a capture long enough that its `markers` table
//! spans several row groups (written a batch at a time, so that memory
//! stays bounded whatever the capture's length), read back by pyarrow and
//! checked against ezc3d's reading of the same files and against the
//! values the test wrote.

use crate::common;

use std::path::Path;
use std::process::Command;

use common::{close, poulaine, tmp};
use poulaine::c3d::{self, C3d, Points, Storage};
use poulaine::ingest::MARKER_ROWS_PER_GROUP;
use serde_json::Value;

/// The sample the test writes for marker `k` at frame `f` (0-based):
/// x, y, z in mm (exact in f32) and the residual, negative (invalid) for
/// one sample in 53.
fn sample(f: usize, k: usize) -> [f32; 4] {
    let residual = if (f * 7 + k).is_multiple_of(53) {
        -1.0
    } else {
        0.5
    };
    [
        k as f32 * 100.0 + (f % 1000) as f32 * 0.25,
        (f / 1000) as f32,
        1000.0 + k as f32,
        residual,
    ]
}

/// A capture of `markers` markers (`M1`...) over `frames` frames at
/// 1000 Hz, in mm, of [`sample`]s.
fn capture(markers: usize, frames: usize) -> C3d {
    let mut values = Vec::with_capacity(frames * markers * 4);
    for f in 0..frames {
        for k in 0..markers {
            values.extend(sample(f, k));
        }
    }
    let points = Points {
        count: markers,
        frames,
        values,
        camera_masks: vec![0; frames * markers],
    };
    let labels = (1..=markers).map(|k| format!("M{k}")).collect();
    C3d::new(1000.0, "mm", labels, points)
}

/// pyarrow's view of the ingest folder `dir`: the markers table's row
/// groups, its rows as runs of one trial (path, rows, first and last
/// frame, whether the frames only go up by 0 or 1), per trial and marker
/// the valid rows and the coordinate sums, and the rows at `rows`.
fn pyarrow(dir: &Path, rows: &[usize]) -> Value {
    const SCRIPT: &str = r#"
import json, sys
import pyarrow.parquet as pq
d = sys.argv[1]
f = pq.ParquetFile(d + "/markers.parquet")
t = f.read()
trials = pq.read_table(d + "/trials.parquet")
path = dict(zip(trials.column("trial").to_pylist(), trials.column("path").to_pylist()))
runs = []
for trial, frame in zip(t.column("trial").to_pylist(), t.column("frame").to_pylist()):
    if runs and runs[-1][0] == path[trial]:
        r = runs[-1]
        r[4] = r[4] and frame - r[3] in (0, 1)
        r[1] += 1
        r[3] = frame
    else:
        runs.append([path[trial], 1, frame, frame, True])
sums = t.group_by(["trial", "marker"]).aggregate(
    [("valid", "sum"), ("x_mm", "sum"), ("y_mm", "sum"), ("z_mm", "sum")])
columns = ["trial", "frame", "time_s", "marker", "role", "x_mm", "y_mm", "z_mm", "residual", "valid"]
rows = []
for i in [int(a) for a in sys.argv[2:]]:
    r = {c: t.column(c)[i].as_py() for c in columns}
    r["path"] = path[r["trial"]]
    rows.append(r)
print(json.dumps({
    "rows": t.num_rows,
    "row_groups": [f.metadata.row_group(i).num_rows for i in range(f.metadata.num_row_groups)],
    "compression": f.metadata.row_group(0).column(0).compression,
    "runs": runs,
    "sums": [{"path": path[s["trial"]], "marker": s["marker"], "valid": s["valid_sum"],
              "sum": [s["x_mm_sum"], s["y_mm_sum"], s["z_mm_sum"]]} for s in sums.to_pylist()],
    "sampled": rows,
}))
"#;
    let python = std::env::var("POULAINE_PYTHON").unwrap_or_else(|_| "python3".to_string());
    let o = Command::new(python)
        .arg("-c")
        .arg(SCRIPT)
        .arg(dir)
        .args(rows.iter().map(|r| r.to_string()))
        .output()
        .expect("python3 (pip install -r tests/python-requirements.txt)");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn ingest_writes_a_long_capture_in_row_groups_that_pyarrow_and_ezc3d_agree_on() {
    let dir = tmp("ingest-long");
    std::fs::create_dir_all(&*dir).unwrap();
    // More frames than the header's 65535, rows for three row groups; a
    // short second capture, whose rows share the last row group.
    let (long, short) = ((5, 70_000), (3, 1_000));
    let files = [dir.join("a_long.c3d"), dir.join("b_short.c3d")];
    for (path, (markers, frames)) in files.iter().zip([long, short]) {
        c3d::write_file(&capture(markers, frames), path, Storage::Float).unwrap();
    }
    let out = dir.join("out");
    let o = poulaine(&["ingest", dir.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    let long_rows = long.0 * long.1;
    let rows = long_rows + short.0 * short.1;
    let first_group = MARKER_ROWS_PER_GROUP.div_ceil(long.0) * long.0;
    // Row 0 is an invalid sample; the others straddle the first row
    // group's end and the captures' boundary.
    let picks = [
        0,
        1,
        long.0 + 2,
        first_group - 1,
        first_group,
        long_rows - 1,
        long_rows,
        long_rows + 4,
        rows - 1,
    ];
    let v = pyarrow(&out, &picks);
    assert_eq!(v["rows"], rows as u64);
    assert_eq!(v["compression"], "ZSTD");
    let groups: Vec<usize> = v["row_groups"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| g.as_u64().unwrap() as usize)
        .collect();
    assert_eq!(groups.iter().sum::<usize>(), rows, "{groups:?}");
    assert!(groups.len() >= 3, "{groups:?}");
    // Whole frames of the long capture, never fewer rows than the
    // constant says, but in the last group.
    assert_eq!(groups[0], first_group, "{groups:?}");
    assert!(
        groups[..groups.len() - 1]
            .iter()
            .all(|&g| g >= MARKER_ROWS_PER_GROUP),
        "{groups:?}"
    );

    // The captures in the folder's order, each frame by frame.
    let path = |f: &Path| Value::from(f.display().to_string());
    let runs = serde_json::json!([
        [path(&files[0]), long_rows, 1, long.1, true],
        [path(&files[1]), short.0 * short.1, 1, short.1, true],
    ]);
    assert_eq!(v["runs"], runs);

    // Per marker, the valid samples and their sums as ezc3d reads them.
    let theirs = common::read_with("ezc3d", &files);
    let sums = v["sums"].as_array().unwrap();
    assert_eq!(sums.len(), long.0 + short.0);
    for (file, t) in files.iter().zip(&theirs) {
        assert!(t.get("error").is_none(), "{t}");
        for (k, label) in t["labels"].as_array().unwrap().iter().enumerate() {
            let ours = sums
                .iter()
                .find(|s| s["path"] == path(file) && s["marker"] == *label)
                .unwrap_or_else(|| panic!("{label} of {}", file.display()));
            assert_eq!(ours["valid"], t["valid"][k], "{label}");
            for axis in 0..3 {
                let (a, b) = (ours["sum"][axis].as_f64(), t["sum"][k][axis].as_f64());
                assert!(close(a.unwrap(), b.unwrap()), "{label} {axis}: {a:?} {b:?}");
            }
        }
    }

    // Sampled rows against what was written.
    for (&i, r) in picks.iter().zip(v["sampled"].as_array().unwrap()) {
        let (file, markers, j) = if i < long_rows {
            (&files[0], long.0, i)
        } else {
            (&files[1], short.0, i - long_rows)
        };
        let (f, k) = (j / markers, j % markers);
        let s = sample(f, k);
        let valid = s[3] >= 0.0;
        let coordinate = |a: usize| {
            if valid {
                Value::from(f64::from(s[a]))
            } else {
                Value::Null
            }
        };
        let want = serde_json::json!({
            "path": path(file),
            "frame": f + 1,
            "time_s": f as f64 / 1000.0,
            "marker": format!("M{}", k + 1),
            "role": null,
            "x_mm": coordinate(0),
            "y_mm": coordinate(1),
            "z_mm": coordinate(2),
            "residual": if valid { 0.5 } else { -1.0 },
            "valid": valid,
        });
        let mut got = r.clone();
        got.as_object_mut().unwrap().remove("trial");
        assert_eq!(got, want, "row {i}");
    }
}
