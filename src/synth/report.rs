//! `metrics.json`: what a synthesis measured and on what it stood, as one
//! typed record. The criteria of the paper (C1 jerk, C2 cyclicity, C3
//! internal work and Willems' variant), the ankles' error and the limits,
//! the frames and pace, the checks against the species' normative ranges
//! and curves, the hypotheses as solved, the walks each axis came from,
//! the database version, and every warning. Maps are ordered by key, so
//! the file's bytes depend on the values alone.

use std::collections::BTreeMap;

use serde::Serialize;

/// The content of `metrics.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// C1: mean over the 11 DOF of the time-mean |d³θ/dt³|, rad/s³.
    pub c1: f64,
    /// C1's RMS per DOF, rad/s³.
    pub c1_rms_per_dof: BTreeMap<String, f64>,
    /// C2: |θ(end) − θ(start)|, rad.
    pub c2: f64,
    /// C3: internal work rate, J/kg/s.
    pub c3: f64,
    /// C3 by Willems' positive kinetic-energy increments, J/kg/s.
    pub c3_willems: f64,
    /// Largest distance of an ankle from its target, mm.
    pub ankle_error_max_mm: f64,
    /// Whether every frame is within the joint limits.
    pub limits_respected: bool,
    /// Frames written (every cycle).
    pub frames: usize,
    /// Frames of one cycle.
    pub frames_per_cycle: usize,
    /// Cycles written.
    pub cycles: usize,
    /// Frame rate, Hz.
    pub rate_hz: f64,
    /// Duration of a cycle, s.
    pub cycle_s: f64,
    /// Time the inverse kinematics took, ms (the one value that differs
    /// from run to run).
    pub solve_ms: f64,
    /// Cycles solved before the one kept, for a steady start.
    pub warm_up_cycles: usize,
    /// Everything the user should know about this walk.
    pub warnings: Vec<String>,
    /// The species file's name.
    pub species: String,
    /// The walk against the species' normative curves, if it has them.
    pub normative_curves: Option<CurvesReport>,
    /// The walk's ranges of motion against the species' ranges.
    pub normative: RangesReport,
    /// The hypotheses as solved.
    pub hypotheses: HypothesesReport,
    /// The stored walks each axis of the poulaine came from, with weights
    /// (every walk the fit used, for the regression).
    pub sources: SourcesReport,
    /// The interpolation: `nearest`, `knn<k>` or `regression`.
    pub method: String,
    /// The timing: "paper" or "segments".
    pub timing: String,
    /// f3's rest posture as solved: "database" (θ_r(t*) predicted from
    /// the walks' measured angles) or "rest" (the species' constant one).
    pub prior: String,
    /// The database's folder.
    pub database: String,
    /// The database version read.
    pub database_version: u32,
    /// How the criteria are computed, in words.
    pub criteria: &'static str,
}

/// How C1, C2, C3 and Willems' C3 are computed (`criteria` of the file).
pub const CRITERIA: &str = "c1: mean over the 11 DOF of the time-mean |d3theta/dt3| (rad/s^3, central differences around the cycle); c2: |theta(end) - theta(start)| (rad); c3: sum |dEk + m g dh| / (m T) (J/kg/s); c3_willems: sum of positive segment kinetic-energy increments / (m T)";

/// The walk against the normative curves of its species.
#[derive(Clone, Debug, Serialize)]
pub struct CurvesReport {
    /// Where the curves come from.
    pub source: String,
    /// The band's half-width, in standard deviations.
    pub band_sd: f64,
    /// The frame the curves' 0 % is put at.
    pub foot_strike_frame: usize,
    /// Per DOF.
    pub dof: BTreeMap<String, CurveReport>,
}

/// One DOF against its normative curve.
#[derive(Clone, Debug, Serialize)]
pub struct CurveReport {
    /// Share of the cycle's frames inside the band.
    pub inside_fraction: f64,
    /// RMS of the distance outside the band, degrees.
    pub rms_outside_deg: f64,
    /// Largest distance outside the band, degrees.
    pub max_outside_deg: f64,
}

/// The walk's ranges of motion against the species' normative ranges.
#[derive(Clone, Debug, Serialize)]
pub struct RangesReport {
    /// Where the ranges come from.
    pub source: String,
    /// Per DOF.
    pub dof: BTreeMap<String, RangeReport>,
}

/// One DOF's range of motion against its normative range.
#[derive(Clone, Debug, Serialize)]
pub struct RangeReport {
    /// The walk's smallest and largest angle, degrees.
    pub range_deg: [f64; 2],
    /// The normative range, degrees.
    pub normative_deg: [f64; 2],
    /// Whether the walk's range is inside it.
    pub inside: bool,
}

/// The hypotheses as solved (the hip width filled in when it was not given).
#[derive(Clone, Debug, Serialize)]
pub struct HypothesesReport {
    /// Femur length, mm.
    pub femur_mm: f64,
    /// Tibia length, mm.
    pub tibia_mm: f64,
    /// Distance between the hip joint centres, mm.
    pub hip_width_mm: f64,
    /// Step length, mm.
    pub step_length_mm: f64,
    /// Step width, mm.
    pub step_width_mm: f64,
    /// The reference posture.
    pub posture: PostureReport,
}

/// The reference posture as given: angles, or the hip–ankle distance.
#[derive(Clone, Debug, Serialize)]
#[serde(untagged)]
pub enum PostureReport {
    /// Hip and knee flexion at P3, degrees.
    Angles {
        /// Hip flexion, degrees.
        hip_deg: f64,
        /// Knee flexion, degrees.
        knee_deg: f64,
    },
    /// The hip–ankle distance at P3, mm.
    Distance {
        /// The distance, mm.
        distance_mm: f64,
    },
}

/// The stored walks each axis came from: (walk, weight).
#[derive(Clone, Debug, Serialize)]
pub struct SourcesReport {
    /// Forward axis.
    pub x: Vec<(String, f64)>,
    /// Lateral axis.
    pub y: Vec<(String, f64)>,
    /// Vertical axis.
    pub z: Vec<(String, f64)>,
}
