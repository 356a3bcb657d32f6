//! The `trials` table: one row per capture, its identity (sha256 and the
//! trial id made of it), its file, rate, frames and units, the vertical
//! found in it, its marker count and its PROCESSING parameters (the
//! subject measurements a Vicon session stores). Written by `ingest` and
//! by `extract`, beside their other tables.

use std::path::Path;

use super::{Table, Values};
use crate::c3d;
use crate::capture::trial_id;

/// Columns of `trials`.
#[derive(Clone, Debug, Default)]
pub struct TrialRows {
    trial: Vec<String>,
    path: Vec<String>,
    sha256: Vec<String>,
    subject: Vec<Option<String>>,
    rate: Vec<f64>,
    frames: Vec<i64>,
    first_frame: Vec<i64>,
    units: Vec<Option<String>>,
    vertical: Vec<Option<String>>,
    markers: Vec<i64>,
    processing: [Vec<Option<f64>>; 10],
}

impl TrialRows {
    /// Adds the trial of capture `c` read from `path` (its `sha256`, its
    /// vertical axis's name, if found, its `markers` trajectories).
    pub fn push(
        &mut self,
        path: &Path,
        c: &c3d::C3d,
        sha: String,
        vertical: Option<String>,
        markers: usize,
    ) {
        let t = self;
        t.trial.push(trial_id(&sha));
        t.path.push(path.display().to_string());
        t.sha256.push(sha);
        t.subject.push(c.subject());
        t.rate.push(c.rate);
        t.frames.push(c.points.frames as i64);
        t.first_frame.push(i64::from(c.first_frame));
        t.units.push(c.units.clone());
        t.vertical.push(vertical);
        t.markers.push(markers as i64);
        for (col, name) in t.processing.iter_mut().zip(PROCESSING) {
            col.push(
                c.parameters
                    .get("PROCESSING", name)
                    .and_then(|p| p.as_f64()),
            );
        }
    }

    /// Appends the rows of `u`.
    pub fn append(&mut self, u: TrialRows) {
        let t = self;
        t.trial.extend(u.trial);
        t.path.extend(u.path);
        t.sha256.extend(u.sha256);
        t.subject.extend(u.subject);
        t.rate.extend(u.rate);
        t.frames.extend(u.frames);
        t.first_frame.extend(u.first_frame);
        t.units.extend(u.units);
        t.vertical.extend(u.vertical);
        t.markers.extend(u.markers);
        for (a, b) in t.processing.iter_mut().zip(u.processing) {
            a.extend(b);
        }
    }

    /// The `trials` table.
    pub fn table(self) -> Table {
        let t = self;
        let [bm, h, ll, rl, lk, rk, la, ra, asis, md] = t.processing;
        Table {
            name: "trials",
            columns: vec![
                ("trial", Values::Str(t.trial)),
                ("path", Values::Str(t.path)),
                ("sha256", Values::Str(t.sha256)),
                ("subject", Values::OptStr(t.subject)),
                ("rate_hz", Values::F64(t.rate)),
                ("frames", Values::I64(t.frames)),
                ("first_frame", Values::I64(t.first_frame)),
                ("units", Values::OptStr(t.units)),
                ("vertical", Values::OptStr(t.vertical)),
                ("markers", Values::I64(t.markers)),
                ("bodymass_kg", Values::OptF64(bm)),
                ("height_mm", Values::OptF64(h)),
                ("leg_length_l_mm", Values::OptF64(ll)),
                ("leg_length_r_mm", Values::OptF64(rl)),
                ("knee_width_l_mm", Values::OptF64(lk)),
                ("knee_width_r_mm", Values::OptF64(rk)),
                ("ankle_width_l_mm", Values::OptF64(la)),
                ("ankle_width_r_mm", Values::OptF64(ra)),
                ("inter_asis_mm", Values::OptF64(asis)),
                ("marker_diameter_mm", Values::OptF64(md)),
            ],
        }
    }
}

/// PROCESSING parameters of the trials table, in column order.
const PROCESSING: [&str; 10] = [
    "Bodymass",
    "Height",
    "LLegLength",
    "RLegLength",
    "LKneeWidth",
    "RKneeWidth",
    "LAnkleWidth",
    "RAnkleWidth",
    "InterAsisDistance",
    "MarkerDiameter",
];
