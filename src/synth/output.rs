//! The files of `poulaine synth`: `angles.parquet` and `angles.csv`,
//! `poulaine.parquet`, `metrics.json`, `motion.c3d` (joint centres as
//! markers), `motion.mot` (OpenSim's motion format) and `motion.trc` (the
//! joint centres as an OpenSim marker file). Each appears whole or not at
//! all.

use std::path::Path;

use super::centres::joint_centres;
use super::ik::{DOF, DOF_NAMES, Data, Model, effectors_of, forward_kinematics};
use super::walk::Walk;
use crate::tables::Table;
use crate::tables::rows::{AngleRow, SynthPoulaineRow};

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
    AngleRow::encode(
        walk.angles
            .iter()
            .enumerate()
            .map(|(i, q)| AngleRow {
                frame: i as i64,
                time_s: i as f64 / walk.rate,
                pelvis_tilt: q[0],
                pelvis_obliquity: q[1],
                pelvis_rotation: q[2],
                hip_flexion_l: q[3],
                hip_adduction_l: q[4],
                hip_rotation_l: q[5],
                knee_angle_l: q[6],
                hip_flexion_r: q[7],
                hip_adduction_r: q[8],
                hip_rotation_r: q[9],
                knee_angle_r: q[10],
            })
            .collect(),
    )
}

/// The `synth_poulaine` table of `walk` (targets and the solved ankles'
/// distance to them).
pub fn poulaine_table(model: &Model, walk: &Walk) -> Table {
    let mut d = Data::default();
    let mut rows = Vec::with_capacity(2 * walk.angles.len());
    for (i, (t, q)) in walk.targets.iter().zip(&walk.angles).enumerate() {
        forward_kinematics(model, &mut d, q);
        let got = effectors_of(&d);
        for s in 0..2 {
            let e: f64 = (0..3)
                .map(|k| (got[3 * s + k] - t[3 * s + k]).powi(2))
                .sum();
            rows.push(SynthPoulaineRow {
                frame: i as i64,
                time_s: i as f64 / walk.rate,
                side: if s == 0 { "L" } else { "R" }.to_string(),
                x_mm: t[3 * s],
                y_mm: t[3 * s + 1],
                z_mm: t[3 * s + 2],
                error_mm: e.sqrt(),
            });
        }
    }
    SynthPoulaineRow::encode(rows)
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

/// Marker labels of `motion.c3d` and `motion.trc`.
pub const MARKERS: [&str; 7] = super::centres::MARKERS;

/// `motion.c3d`: the pelvis centre and the hip, knee and ankle joint
/// centres as markers, mm, in F advanced along x at `speed_mm_s` (so a
/// viewer shows the walk moving forward).
pub fn motion_c3d(model: &Model, walk: &Walk, speed_mm_s: f64) -> crate::c3d::C3d {
    let centres = joint_centres(model, walk, speed_mm_s);
    let n = centres.points.len();
    let count = MARKERS.len();
    let mut values = Vec::with_capacity(n * count * 4);
    for frame in &centres.points {
        for p in frame {
            values.extend([p.x as f32, p.y as f32, p.z as f32, 0.0]);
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

/// `motion.trc`: the points of `motion.c3d` (same frames, same advance
/// along x at `speed_mm_s`) as an OpenSim marker file, so that an OpenSim
/// model's own inverse kinematics can be driven by the synthesis.
///
/// Axes: OpenSim's ground is Y-up, F is Z-up, and OpenSim's IK reads a
/// TRC's coordinates as they are; so they are written in OpenSim's axes,
/// rotated exactly: X = x (forward), Y = z (up), Z = −y (to the right),
/// a rotation of −90° about x, the frame still right-handed. Units mm,
/// the rate written in full (a synthesis's rate need not be round),
/// frame numbers from 1, time from 0, tab-separated.
pub fn motion_trc(model: &Model, walk: &Walk, speed_mm_s: f64) -> String {
    let centres = joint_centres(model, walk, speed_mm_s);
    let n = centres.points.len();
    let rate = walk.rate;
    let mut s = format!(
        "PathFileType\t4\t(X/Y/Z)\tmotion.trc\n\
         DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n\
         {rate}\t{rate}\t{n}\t{}\tmm\t{rate}\t1\t{n}\nFrame#\tTime",
        MARKERS.len()
    );
    for m in MARKERS {
        s.push_str(&format!("\t{m}\t\t"));
    }
    s.push_str("\n\t");
    for k in 1..=MARKERS.len() {
        s.push_str(&format!("\tX{k}\tY{k}\tZ{k}"));
    }
    s.push('\n');
    for (i, frame) in centres.points.iter().enumerate() {
        s.push_str(&format!("{}\t{:.6}", i + 1, i as f64 / rate));
        for p in frame {
            // + 0.0: a y of 0 is written 0, not −0.
            s.push_str(&format!("\t{:.6}\t{:.6}\t{:.6}", p.x, p.z, -p.y + 0.0));
        }
        s.push('\n');
    }
    s
}

/// Writes `text` to `dir/name` atomically.
pub fn write_text(dir: &Path, name: &str, text: &str) -> Result<(), OutputError> {
    let p = dir.join(name);
    crate::atomic::write_atomic(&p, text.as_bytes()).map_err(|e| fail(&p, e))
}

/// Writes every output of `walk` into `dir` (created): the tables, the
/// CSV, the OpenSim motion and markers, the C3D and `metrics.json`
/// (`metrics`).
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
    write_text(dir, "motion.trc", &motion_trc(model, walk, speed_mm_s))?;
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
