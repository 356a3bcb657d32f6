//! The files of `poulaine synth`: `angles.parquet` and `angles.csv`,
//! `poulaine.parquet`, `metrics.json`, `motion.c3d` (joint centres as
//! markers) and `motion.mot` (OpenSim's motion format). Each appears whole
//! or not at all.

use std::path::Path;

use super::ik::{DOF, DOF_NAMES, Data, Model, effectors_of, forward_kinematics};
use super::walk::Walk;
use crate::tables::{Table, Values};

/// Why the outputs could not be written.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {message}")]
pub struct OutputError {
    /// The file.
    pub path: String,
    /// What failed.
    pub message: String,
}

fn fail(path: &Path, e: impl std::fmt::Display) -> OutputError {
    OutputError {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// The `angles` table of `walk`.
pub fn angles_table(walk: &Walk) -> Table {
    let n = walk.angles.len();
    let mut columns: Vec<(&'static str, Values)> = vec![
        ("frame", Values::I64((0..n as i64).collect())),
        (
            "time_s",
            Values::F64((0..n).map(|i| i as f64 / walk.rate).collect()),
        ),
    ];
    for (k, name) in DOF_NAMES.iter().enumerate() {
        columns.push((
            name,
            Values::F64(walk.angles.iter().map(|q| q[k]).collect()),
        ));
    }
    Table {
        name: "angles",
        columns,
    }
}

/// The `synth_poulaine` table of `walk` (targets and the solved ankles'
/// distance to them).
pub fn poulaine_table(model: &Model, walk: &Walk) -> Table {
    let mut d = Data::default();
    let (mut frame, mut time, mut side) = (Vec::new(), Vec::new(), Vec::new());
    let (mut x, mut y, mut z, mut err) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (i, (t, q)) in walk.targets.iter().zip(&walk.angles).enumerate() {
        forward_kinematics(model, &mut d, q);
        let got = effectors_of(&d);
        for s in 0..2 {
            frame.push(i as i64);
            time.push(i as f64 / walk.rate);
            side.push(if s == 0 { "L" } else { "R" }.to_string());
            x.push(t[3 * s]);
            y.push(t[3 * s + 1]);
            z.push(t[3 * s + 2]);
            let e: f64 = (0..3)
                .map(|k| (got[3 * s + k] - t[3 * s + k]).powi(2))
                .sum();
            err.push(e.sqrt());
        }
    }
    Table {
        name: "synth_poulaine",
        columns: vec![
            ("frame", Values::I64(frame)),
            ("time_s", Values::F64(time)),
            ("side", Values::Str(side)),
            ("x_mm", Values::F64(x)),
            ("y_mm", Values::F64(y)),
            ("z_mm", Values::F64(z)),
            ("error_mm", Values::F64(err)),
        ],
    }
}

/// `angles.csv`: time, then the 11 DOF in radians.
pub fn angles_csv(walk: &Walk) -> String {
    let mut s = String::from("time_s");
    for n in DOF_NAMES {
        s.push(',');
        s.push_str(n);
    }
    s.push('\n');
    for (i, q) in walk.angles.iter().enumerate() {
        s.push_str(&format!("{:.6}", i as f64 / walk.rate));
        for k in 0..DOF {
            s.push_str(&format!(",{:.9}", q[k]));
        }
        s.push('\n');
    }
    s
}

/// OpenSim's coordinate name (gait2392) of DOF `name`: the same names and
/// conventions, obliquity being OpenSim's pelvis list.
fn opensim_name(name: &str) -> &str {
    if name == "pelvis_obliquity" {
        "pelvis_list"
    } else {
        name
    }
}

/// `motion.mot`: OpenSim's Storage format, angles in degrees.
pub fn motion_mot(walk: &Walk) -> String {
    let n = walk.angles.len();
    let mut s = format!(
        "poulaine synth\nversion=1\nnRows={n}\nnColumns={}\ninDegrees=yes\nendheader\ntime",
        DOF + 1
    );
    for c in DOF_NAMES {
        s.push('\t');
        s.push_str(opensim_name(c));
    }
    s.push('\n');
    for (i, q) in walk.angles.iter().enumerate() {
        s.push_str(&format!("{:.6}", i as f64 / walk.rate));
        for k in 0..DOF {
            s.push_str(&format!("\t{:.6}", q[k].to_degrees()));
        }
        s.push('\n');
    }
    s
}

/// Marker labels of `motion.c3d`.
pub const MARKERS: [&str; 7] = ["PELC", "LHJC", "LKJC", "LAJC", "RHJC", "RKJC", "RAJC"];

/// `motion.c3d`: the pelvis centre and the hip, knee and ankle joint
/// centres as markers, mm, in F advanced along x at `speed_mm_s` (so a
/// viewer shows the walk moving forward).
pub fn motion_c3d(model: &Model, walk: &Walk, speed_mm_s: f64) -> crate::c3d::C3d {
    let n = walk.angles.len();
    let count = MARKERS.len();
    let mut values = Vec::with_capacity(n * count * 4);
    let mut d = Data::default();
    for (i, q) in walk.angles.iter().enumerate() {
        forward_kinematics(model, &mut d, q);
        let dx = speed_mm_s * i as f64 / walk.rate;
        let pts = [
            nalgebra::Vector3::zeros(),
            d.hips[0],
            d.knees[0],
            d.ankles[0],
            d.hips[1],
            d.knees[1],
            d.ankles[1],
        ];
        for p in pts {
            values.extend([(p.x + dx) as f32, p.y as f32, p.z as f32, 0.0]);
        }
    }
    let points = crate::c3d::Points {
        count,
        frames: n,
        values,
        camera_masks: vec![0; n * count],
    };
    crate::c3d::C3d::new(
        walk.rate,
        "mm",
        MARKERS.iter().map(|s| s.to_string()).collect(),
        points,
    )
}

/// Writes `text` to `dir/name` atomically.
pub fn write_text(dir: &Path, name: &str, text: &str) -> Result<(), OutputError> {
    let p = dir.join(name);
    crate::atomic::write_atomic(&p, text.as_bytes()).map_err(|e| fail(&p, e))
}

/// Writes every output of `walk` into `dir` (created): the tables, the
/// CSV, the OpenSim motion, the C3D and `metrics.json` (`metrics`).
pub fn write_all(
    dir: &Path,
    model: &Model,
    walk: &Walk,
    speed_mm_s: f64,
    metrics: &super::report::Report,
) -> Result<(), OutputError> {
    std::fs::create_dir_all(dir)
        .map_err(|e| fail(dir, format!("cannot create the folder: {e}")))?;
    let p = dir.join("angles.parquet");
    crate::tables::write_parquet(&angles_table(walk), &p).map_err(|e| fail(&p, e))?;
    let p = dir.join("poulaine.parquet");
    crate::tables::write_parquet(&poulaine_table(model, walk), &p).map_err(|e| fail(&p, e))?;
    write_text(dir, "angles.csv", &angles_csv(walk))?;
    write_text(dir, "motion.mot", &motion_mot(walk))?;
    let c = motion_c3d(model, walk, speed_mm_s);
    let p = dir.join("motion.c3d");
    crate::c3d::write_file(&c, &p, crate::c3d::Storage::Float).map_err(|e| fail(&p, e))?;
    // Through a JSON value, whose maps are ordered by key: the file's keys
    // are sorted, as every reader of earlier versions saw them.
    let value = serde_json::to_value(metrics).map_err(|e| fail(dir, e))?;
    let mut json = serde_json::to_string_pretty(&value).map_err(|e| fail(dir, e))?;
    json.push('\n');
    write_text(dir, "metrics.json", &json)
}
