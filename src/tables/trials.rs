//! The `trials` table: one row per capture, its identity (sha256 and the
//! trial id made of it), its file, rate, frames and units, the vertical
//! found in it, its marker count and its PROCESSING parameters (the
//! subject measurements a Vicon session stores). Written by `ingest` and
//! by `extract`, beside their other tables.

use std::path::Path;

use super::Table;
use super::rows::TrialRow;
use crate::c3d;
use crate::capture::trial_id;

/// Rows of `trials`, as ingest and extract add them.
#[derive(Clone, Debug, Default)]
pub struct TrialRows(pub Vec<TrialRow>);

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
        let p: [Option<f64>; 10] = PROCESSING.map(|name| {
            c.parameters
                .get("PROCESSING", name)
                .and_then(|p| p.as_f64())
        });
        self.0.push(TrialRow {
            trial: trial_id(&sha),
            path: path.display().to_string(),
            sha256: sha,
            subject: c.subject(),
            rate_hz: c.rate,
            frames: c.points.frames as i64,
            first_frame: i64::from(c.first_frame),
            units: c.units.clone(),
            vertical,
            markers: markers as i64,
            bodymass_kg: p[0],
            height_mm: p[1],
            leg_length_l_mm: p[2],
            leg_length_r_mm: p[3],
            knee_width_l_mm: p[4],
            knee_width_r_mm: p[5],
            ankle_width_l_mm: p[6],
            ankle_width_r_mm: p[7],
            inter_asis_mm: p[8],
            marker_diameter_mm: p[9],
        });
    }

    /// Appends the rows of `u`.
    pub fn append(&mut self, u: TrialRows) {
        self.0.extend(u.0);
    }

    /// The `trials` table.
    pub fn table(self) -> Table {
        TrialRow::encode(self.0)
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
