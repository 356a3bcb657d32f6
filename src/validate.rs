//! `poulaine validate`: the method measured by leaving one walk out.
//! Each stored walk is synthesised from its own skeleton and parameters
//! with that walk (or its whole subject) removed from the database — its
//! model, and its speed curve from the mean profile — and compared with
//! what was captured: the poulaines sample by sample from P1, P1..P4, the
//! part of the error the mean speed profile's timing makes, and, for the
//! synthetic walkers whose truth lies beside their capture, the joint
//! angles.

use std::collections::HashMap;
use std::path::Path;

use serde::Serialize;

use crate::curve::{chebyshev, close_cycle};
use crate::db::{Db, DbError, read_table};
use crate::model;
use crate::profile;
use crate::synth::interpolate::{self, Hypotheses, Method, Posture, StoredWalk};
use crate::synth::prior::{AngleCurve, Prior, load_angle_curves, predict_prior, rest_path};
use crate::synth::timing::{Timing, TimingPlan, predict_segment_timing, timed_loop};
use crate::tables::rows::{ModelRow, TrialRow};

/// One walk left out and synthesised back.
#[derive(Clone, Debug, Serialize)]
pub struct WalkValidation {
    /// Walk id.
    pub walk: String,
    /// "nearest" or "knn".
    pub method: String,
    /// RMS distance between the synthesised and the captured poulaine,
    /// sample by sample from P1, mm.
    pub poulaine_rms_mm: f64,
    /// Distance of each synthesised characteristic point to the captured
    /// one, mm.
    pub point_errors_mm: [f64; 4],
    /// RMS distance between the synthesised poulaine timed by the mean
    /// profile and the same curve timed by the walk's own speed, mm: what
    /// the timing costs.
    pub timing_rms_mm: f64,
    /// RMS error of hip flexion and knee angle of the walk's leg against
    /// the walker's truth, or against the angles the capture itself holds
    /// (Plug-in Gait / CGM model outputs `LHipAngles`, `LKneeAngles`…),
    /// degrees (None without either).
    pub angle_rms_deg: Option<f64>,
    /// RMS error over the pelvis's three DOF and the walk's leg's four
    /// against a synthetic walker's truth, degrees (None without one).
    pub angle_rms_all_deg: Option<f64>,
    /// Those seven DOF's RMS errors, degrees: pelvis tilt, obliquity,
    /// rotation, hip flexion, adduction, rotation, knee.
    pub angle_rms_per_dof_deg: Option<[f64; 7]>,
    /// Where the reference angles came from: "truth" (a synthetic
    /// walker's truth file) or "capture" (the C3D's model outputs).
    pub angle_reference: Option<String>,
    /// The walks that gave x, y and z.
    pub sources: [Vec<String>; 3],
    /// How the synthesis was timed: "paper" or "segments".
    pub timing: String,
    /// The posture prior asked: "database" (θ_r(t*) from the walks
    /// drawn on, `synth::prior`) or "rest" (the species' constant one).
    pub prior: String,
    /// Whether f3 drew towards the database's θ_r(t*): false with
    /// `--prior rest`, without angles solved, or when no walk drawn on
    /// has its angles stored (then the constant rest posture was used).
    pub prior_applied: bool,
    /// The scatter no method can beat: RMS distance between this walk's
    /// captured poulaine and the mean of the other walks of its trial
    /// (either side, right ones mirrored), sample by sample in t* from
    /// P1, mm (None for a trial's only walk).
    pub scatter_rms_mm: Option<f64>,
    /// The model synthesised: pieces a segment of its loop (1: the
    /// paper's four Hermite segments), as the database stores it.
    pub pieces: usize,
}

/// Per method: means and maxima over the walks.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// "nearest" or "knn".
    pub method: String,
    /// Walks validated.
    pub walks: usize,
    /// Mean of `poulaine_rms_mm`.
    pub poulaine_rms_mm_mean: f64,
    /// Largest `poulaine_rms_mm`.
    pub poulaine_rms_mm_max: f64,
    /// Mean of the point errors.
    pub point_error_mm_mean: f64,
    /// Mean of `timing_rms_mm`.
    pub timing_rms_mm_mean: f64,
    /// Mean of `angle_rms_deg` over the walks with a reference.
    pub angle_rms_deg_mean: Option<f64>,
    /// Mean of `angle_rms_all_deg` over the walks with a truth.
    pub angle_rms_all_deg_mean: Option<f64>,
    /// "paper" or "segments".
    pub timing: String,
    /// The prior asked: "database" or "rest".
    pub prior: String,
    /// Walks whose synthesis drew towards the database's θ_r(t*).
    pub prior_applied: usize,
    /// Walks whose trial has another walk (those with a scatter).
    pub scatter_walks: usize,
    /// Mean of `scatter_rms_mm` over them.
    pub scatter_rms_mm_mean: Option<f64>,
    /// Mean `poulaine_rms_mm` over the same walks, divided by
    /// `scatter_rms_mm_mean`: how far the synthesis is from the floor of a
    /// capture's own cycle-to-cycle scatter (1 is the floor).
    pub poulaine_over_scatter: Option<f64>,
    /// The model's pieces a segment (1: the paper's); the largest over
    /// the walks when a version holds loops cut two ways.
    pub pieces: usize,
}

/// What `validate` found.
#[derive(Clone, Debug, Serialize)]
pub struct Validation {
    /// Per walk and method.
    pub walks: Vec<WalkValidation>,
    /// Per method.
    pub summary: Vec<Summary>,
    /// Every stored walk not validated, with why.
    pub left_out: Vec<LeftOut>,
}

/// A stored walk a validation leaves out, and why.
#[derive(Clone, Debug, serde::Serialize)]
pub struct LeftOut {
    /// The walk.
    pub walk: String,
    /// The method it was left out of, or "all".
    pub method: String,
    /// Why.
    pub reason: String,
}

/// Settings of a validation.
#[derive(Clone, Copy, Debug)]
pub struct ValidateOptions {
    /// Remove the walk's whole subject, not only the walk.
    pub leave_subject_out: bool,
    /// Solve the joint angles where a truth exists (slower).
    pub angles: bool,
    /// Validate at most this many walks (in the database's order).
    pub limit: Option<usize>,
    /// Keep the walk in the database: not a validation, the method's
    /// floor (what the model, the timing and the inverse kinematics cost
    /// when the interpolation is exact).
    pub keep_walk: bool,
    /// For synthetic walkers: solve with the walker's own hip width and
    /// mean posture as the rest posture (issue 7's "rest posture the
    /// walker was made with"), instead of the species file's.
    pub rest_from_truth: bool,
}

/// One way of synthesising a walk a validation measures: an
/// interpolation method, a timing and a posture prior.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Configuration {
    /// Interpolation.
    pub method: Method,
    /// Timing.
    pub timing: Timing,
    /// Posture prior.
    pub prior: Prior,
}

impl Configuration {
    /// The paper's method: the nearest walk per axis, the mean profile,
    /// the constant rest posture.
    pub const PAPER: Configuration = Configuration {
        method: Method::Nearest,
        timing: Timing::Paper,
        prior: Prior::Rest,
    };
    /// The default since issue 19: the regression over the database, the
    /// per-segment timing, the posture prior from the database's walks.
    pub const DEFAULT: Configuration = Configuration {
        method: Method::Regression,
        timing: Timing::Segments,
        prior: Prior::Database,
    };
}

fn mean_profile_without(pool: &[&StoredWalk]) -> Option<Vec<f64>> {
    let curves: Vec<&[f64]> = pool
        .iter()
        .map(|w| w.v_star.as_slice())
        .filter(|v| v.len() == profile::GRID)
        .collect();
    profile::mean_profile(&curves, profile::DEGREE).map(|m| m.coefficients)
}

/// The captured poulaine of `w` (closed, as a left one) from P1, and the
/// indices of P1..P4 in it.
fn captured(w: &StoredWalk, samples: &[[f64; 3]]) -> Option<(Vec<[f64; 3]>, [usize; 4])> {
    let n = samples.len();
    let closed = close_cycle(samples).samples;
    let idx: Vec<usize> = w
        .frames
        .1
        .iter()
        .map(|f| (f - w.frames.0) as usize)
        .collect();
    if idx.iter().any(|&i| i >= n) {
        return None;
    }
    let mirror = if w.side == "R" { -1.0 } else { 1.0 };
    let from_p1: Vec<[f64; 3]> = (0..n)
        .map(|i| {
            let p = closed[(idx[0] + i) % n];
            [p[0], mirror * p[1], p[2]]
        })
        .collect();
    let rel = [0, 1, 2, 3].map(|k| (idx[k] + n - idx[0]) % n);
    Some((from_p1, rel))
}

fn dist(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt()
}

/// RMS distance between `a` and `b`, point by point (over the shorter).
pub(crate) fn rms_distance(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    let n = a.len().min(b.len()).max(1);
    (a.iter()
        .zip(b)
        .map(|(p, q)| dist(p, q).powi(2))
        .sum::<f64>()
        / n as f64)
        .sqrt()
}

/// `cycle` (closed, from P1) resampled at `n` instants t* = i / n of its
/// own period, linearly between samples.
fn resample_cycle(cycle: &[[f64; 3]], n: usize) -> Vec<[f64; 3]> {
    let m = cycle.len();
    (0..n)
        .map(|i| {
            let x = i as f64 * m as f64 / n as f64;
            let j = (x.floor() as usize).min(m - 1);
            let f = x - j as f64;
            let (a, b) = (&cycle[j], &cycle[(j + 1) % m]);
            std::array::from_fn(|k| a[k] + f * (b[k] - a[k]))
        })
        .collect()
}

/// Each walk's [`WalkValidation::scatter_rms_mm`], by walk id.
fn trial_scatter(
    walks: &[StoredWalk],
    samples: &HashMap<String, Vec<[f64; 3]>>,
) -> HashMap<String, f64> {
    let cycles: Vec<(&StoredWalk, Vec<[f64; 3]>)> = walks
        .iter()
        .filter_map(|w| Some((w, captured(w, samples.get(&w.walk)?)?.0)))
        .filter(|(_, c)| !c.is_empty())
        .collect();
    let mut out = HashMap::new();
    for (w, c) in &cycles {
        let n = c.len();
        let others: Vec<Vec<[f64; 3]>> = cycles
            .iter()
            .filter(|(o, _)| o.trial == w.trial && o.walk != w.walk)
            .map(|(_, o)| resample_cycle(o, n))
            .collect();
        if others.is_empty() {
            continue;
        }
        let k = others.len() as f64;
        let mean: Vec<[f64; 3]> = (0..n)
            .map(|i| std::array::from_fn(|a| others.iter().map(|o| o[i][a]).sum::<f64>() / k))
            .collect();
        out.insert(w.walk.clone(), rms_distance(c, &mean));
    }
    out
}

/// A synthetic walker's cycle from its truth file, in the chain's
/// conventions with the walk's leg as the left one (a right leg's
/// poulaine is mirrored in y, so the pelvis's obliquity and rotation
/// change sign): per frame from P1, [pelvis tilt, obliquity, rotation,
/// hip flexion, adduction, rotation, knee (negative flexed)] in degrees;
/// and the distance between its hip joint centres, mm.
pub(crate) struct TruthCycle {
    angles: Vec<[f64; 7]>,
    hip_width_mm: f64,
}

/// The truth file of a synthetic walker's capture `source`
/// (`truth/<stem>.json` beside it), parsed; None for any other capture.
fn truth_file(source: &Path) -> Option<serde_json::Value> {
    let stem = source.file_stem()?.to_str()?;
    let truth = source.parent()?.join("truth").join(format!("{stem}.json"));
    serde_json::from_str(&std::fs::read_to_string(truth).ok()?).ok()
}

/// The [`TruthCycle`] of walk `w`'s `n` frames from P1 when its capture
/// `source` is a synthetic walker's (its truth file beside it); None for
/// any other capture.
pub(crate) fn walker_truth_cycle(source: &Path, w: &StoredWalk, n: usize) -> Option<TruthCycle> {
    truth_file(source).and_then(|v| truth_cycle(&v, &w.side, w.frames.0, w.frames.1[0], n))
}

/// `a` (degrees, [`TruthCycle`]'s order) with its pelvis angles, which
/// the walker gives as R = Ry(tilt)·Rx(obliquity)·Rz(rotation) (Plug-in
/// Gait's sequence), re-expressed in the chain's sequence R = Rz(rotation)·
/// Rx(obliquity)·Ry(tilt), the same orientation, so that the IK's angles
/// are compared with angles of the same definition (with the pelvis
/// tilted by 20°, a crouched walker's, the two sequences' obliquities
/// differ by a third of the rotation). The hip angles are relative to the
/// pelvis's orientation, which is the same, so they stay.
fn pelvis_in_chain_order(mut a: [f64; 7]) -> [f64; 7] {
    use crate::rotation::{rot_x, rot_y, rot_z};
    let r = rot_y(a[0].to_radians()) * rot_x(a[1].to_radians()) * rot_z(a[2].to_radians());
    // Rz(c)·Rx(b)·Ry(a): r[(2, 1)] = sin b, r[(2, 0)] = −cos b sin a,
    // r[(2, 2)] = cos b cos a, r[(0, 1)] = −sin c cos b, r[(1, 1)] = cos c cos b.
    a[1] = r[(2, 1)].clamp(-1.0, 1.0).asin().to_degrees();
    a[0] = (-r[(2, 0)]).atan2(r[(2, 2)]).to_degrees();
    a[2] = (-r[(0, 1)]).atan2(r[(1, 1)]).to_degrees();
    a
}

/// The [`TruthCycle`] of the walker's `side` leg over its cycle of `n`
/// frames from `first_frame`, taken from P1 round to P1 as the poulaine
/// is, from its parsed truth file `v`.
fn truth_cycle(
    v: &serde_json::Value,
    side: &str,
    first_frame: i64,
    p1_frame: i64,
    n: usize,
) -> Option<TruthCycle> {
    let leg = if side == "L" { "left" } else { "right" };
    let mirror = if side == "L" { 1.0 } else { -1.0 };
    let a = &v["frames"]["angles_deg"];
    let series = [
        (&a["pelvis_tilt"], 1.0),
        (&a["pelvis_obliquity"], mirror),
        (&a["pelvis_rotation"], mirror),
        (&a["hip_flexion"][leg], 1.0),
        (&a["hip_adduction"][leg], 1.0),
        (&a["hip_rotation"][leg], 1.0),
        (&a["knee_flexion"][leg], -1.0),
    ];
    let arrays: Vec<(&Vec<serde_json::Value>, f64)> = series
        .iter()
        .map(|(s, k)| s.as_array().map(|a| (a, *k)))
        .collect::<Option<_>>()?;
    let len = arrays.iter().map(|a| a.0.len()).min()?;
    let offset = usize::try_from(p1_frame - first_frame).ok()?;
    let angles = (0..n)
        .map(|i| {
            // C3D frame f is index f − 1 of the truth's arrays.
            let j = usize::try_from(first_frame - 1).ok()? + (offset + i) % n;
            (j < len).then(|| {
                std::array::from_fn(|k| arrays[k].0[j].as_f64().unwrap_or(f64::NAN) * arrays[k].1)
            })
        })
        .collect::<Option<Vec<[f64; 7]>>>()?;
    let angles = angles.into_iter().map(pelvis_in_chain_order).collect();
    let hips = &v["frames"]["hip_joint_centre"];
    let (l, r) = (hips["left"].as_array()?, hips["right"].as_array()?);
    let widths: Vec<f64> = (0..l.len().min(r.len()))
        .filter_map(|j| {
            let p = |x: &serde_json::Value| -> Option<[f64; 3]> {
                let a = x.as_array()?;
                Some([
                    a.first()?.as_f64()?,
                    a.get(1)?.as_f64()?,
                    a.get(2)?.as_f64()?,
                ])
            };
            Some(dist(&p(&l[j])?, &p(&r[j])?))
        })
        .collect();
    let hip_width_mm = widths.iter().sum::<f64>() / widths.len().max(1) as f64;
    Some(TruthCycle {
        angles,
        hip_width_mm,
    })
}

/// The paper's Figures 8 and 9 for one walk: its captured poulaine from
/// P1 (as a left one), sampled at t* = i / n, and its own Coons model
/// sampled at the same instants without control of the speed (the Hermite
/// parameter running uniformly, a quarter of the cycle per segment) and
/// with it (the arc length following the database's mean speed profile).
#[derive(Clone, Debug)]
pub struct TimingComparison {
    /// The walk.
    pub walk: String,
    /// Captured samples, F, mm.
    pub captured: Vec<[f64; 3]>,
    /// The model without speed control, at the same instants.
    pub uncontrolled: Vec<[f64; 3]>,
    /// The model timed by the speed profile.
    pub controlled: Vec<[f64; 3]>,
    /// RMS distance to the captured samples, sample by sample, mm:
    /// uncontrolled, controlled.
    pub rms_mm: [f64; 2],
}

/// The [`TimingComparison`] of `walk` (default: the first walk with a
/// step length) in `db`'s current version.
pub fn timing_comparison(db: &Db, walk: Option<&str>) -> Result<TimingComparison, DbError> {
    let prepared = crate::synth::prepare_with(db, false)
        .map_err(|e| DbError::Input(format!("{}: {e}", db.root.display())))?;
    let m = db.manifest(db.current()?)?;
    let poulaines = read_table(db, &m, "poulaines")?;
    let bad = |e: crate::tables::ReadError| DbError::Input(e.to_string());
    let samples = model::samples_by_walk(&poulaines).map_err(bad)?;
    let w = prepared
        .walks
        .iter()
        .find(|w| match walk {
            Some(id) => w.walk == id,
            None => w.step_length_mm.is_some(),
        })
        .ok_or_else(|| {
            DbError::Input(format!(
                "{}: no walk {}",
                db.root.display(),
                walk.unwrap_or("with a step length")
            ))
        })?;
    let (cap, _) = samples
        .get(&w.walk)
        .and_then(|s| captured(w, s))
        .ok_or_else(|| {
            DbError::Input(format!(
                "{}: walk {} has no usable samples",
                db.root.display(),
                w.walk
            ))
        })?;
    let n = cap.len();
    let uncontrolled: Vec<[f64; 3]> = (0..n)
        .map(|i| {
            let t = 4.0 * i as f64 / n as f64;
            let k = (t.floor() as usize).min(3);
            w.model.point(k, t - k as f64)
        })
        .collect();
    let controlled = timed_loop(&w.model, &prepared.coefficients, n);
    Ok(TimingComparison {
        walk: w.walk.clone(),
        rms_mm: [
            rms_distance(&uncontrolled, &cap),
            rms_distance(&controlled, &cap),
        ],
        captured: cap,
        uncontrolled,
        controlled,
    })
}

/// The hip and knee flexion a capture's own model computed (Plug-in Gait
/// and CGM 2.x write them as points `LHipAngles`, `LKneeAngles`,
/// `RHipAngles`, `RKneeAngles`, x the flexion in degrees, positive): per
/// side (L, R), by C3D frame number from `first_frame`; None when the file
/// has none of them.
struct CaptureAngles {
    first_frame: i64,
    /// [side][hip, knee][data index].
    series: [[Vec<Option<f64>>; 2]; 2],
}

fn capture_angles(path: &Path) -> Option<CaptureAngles> {
    let c = crate::c3d::read_file(path).ok()?;
    let series = |name: &str| -> Vec<Option<f64>> {
        match c.point_index(name) {
            Some(i) => (0..c.points.frames)
                .map(|f| {
                    let s = c.points.sample(f, i);
                    (c.points.is_valid(f, i) && s[0].is_finite()).then_some(f64::from(s[0]))
                })
                .collect(),
            None => Vec::new(),
        }
    };
    let a = CaptureAngles {
        first_frame: i64::from(c.first_frame),
        series: [
            [series("LHipAngles"), series("LKneeAngles")],
            [series("RHipAngles"), series("RKneeAngles")],
        ],
    };
    a.series
        .iter()
        .flatten()
        .any(|s| !s.is_empty())
        .then_some(a)
}

/// The hip flexion and knee flexion of `side` over the cycle of `n`
/// frames from `first_frame`, from P1 round to P1 as the poulaine is.
fn captured_angles(
    a: &CaptureAngles,
    side: &str,
    first_frame: i64,
    p1_frame: i64,
    n: usize,
) -> Option<Vec<[f64; 2]>> {
    let s = usize::from(side != "L");
    let offset = (p1_frame - first_frame) as usize;
    (0..n)
        .map(|i| {
            let frame = first_frame + ((offset + i) % n) as i64;
            let j = usize::try_from(frame - a.first_frame).ok()?;
            Some([(*a.series[s][0].get(j)?)?, (*a.series[s][1].get(j)?)?])
        })
        .collect()
}

/// A walk left out and synthesised back, before it is scored: the
/// timing and the model interpolated from the others, and its captured
/// poulaine from P1 with P1..P4's indices in it.
pub(crate) struct LeftOutSynthesis {
    /// The timing predicted from the others.
    pub(crate) plan: TimingPlan,
    /// The model interpolated from the others.
    pub(crate) interp: interpolate::Interpolated,
    /// Its captured poulaine from P1, as a left one.
    pub(crate) captured: Vec<[f64; 3]>,
    /// P1..P4's indices in `captured`.
    pub(crate) points: [usize; 4],
    /// The posture prior θ_r(t*) predicted from the others, under
    /// `--prior database` when some of them have angles stored.
    pub(crate) prior: Option<AngleCurve>,
}

/// The subject a walk is left out with: its capture's, else its trial.
fn subject_of(w: &StoredWalk) -> String {
    w.subject.clone().unwrap_or_else(|| w.trial.clone())
}

/// Walk `walks[i]` left out of `walks` (with its subject under
/// `leave_subject_out`; kept under `keep_walk`) and synthesised back with
/// configuration `c` (its posture prior from the walks' angle `curves`):
/// the error says why it cannot be.
pub(crate) fn synthesise_left_out(
    walks: &[StoredWalk],
    i: usize,
    c: Configuration,
    o: &ValidateOptions,
    samples: &HashMap<String, Vec<[f64; 3]>>,
    curves: &HashMap<String, AngleCurve>,
) -> Result<LeftOutSynthesis, String> {
    let w = &walks[i];
    let pool: Vec<&StoredWalk> = walks
        .iter()
        .filter(|x| {
            o.keep_walk
                || (x.walk != w.walk && !(o.leave_subject_out && subject_of(x) == subject_of(w)))
        })
        .collect();
    let posture = match w.posture_deg {
        (Some(hip), knee) => Posture::Angles {
            hip_deg: hip,
            knee_deg: knee,
        },
        (None, _) => Posture::Distance(w.posture_mm),
    };
    let h = Hypotheses {
        femur_mm: w.femur_mm,
        tibia_mm: w.tibia_mm,
        step_length_mm: w.step_length_mm.ok_or("it has no step length")?,
        step_width_mm: w.step_width_mm,
        posture,
    };
    let interp = interpolate::interpolate(&pool, &h, c.method)
        .map_err(|e| format!("it cannot be interpolated from the others: {e}"))?;
    let plan = match c.timing {
        Timing::Paper => TimingPlan::Cycle(
            mean_profile_without(&pool).ok_or("no other walk has a speed profile to time it by")?,
        ),
        Timing::Segments => TimingPlan::Segments(
            predict_segment_timing(&pool, &h, w.speed_m_s, &interp.model)
                .ok_or("no other walk has a speed and a step to time it by")?,
        ),
    };
    let (captured, points) = captured(
        w,
        samples
            .get(&w.walk)
            .ok_or("its poulaine samples are not in the database")?,
    )
    .ok_or("its P1..P4 do not fall on its poulaine samples")?;
    let prior = match c.prior {
        Prior::Database => predict_prior(&pool, curves, &h, &interp, c.method),
        Prior::Rest => None,
    };
    Ok(LeftOutSynthesis {
        plan,
        interp,
        captured,
        points,
        prior,
    })
}

/// The left-out synthesis of walk `w` solved on its skeleton: the chain
/// of `species` with `w`'s femur and tibia and a hip width of 0.19 of the
/// leg, its rest posture the species' (or, given `rest`, a synthetic
/// walker's own hip width and mean posture, within the limits), one cycle
/// of `n` frames at `rate` Hz from P1; with a posture `prior`, f3 draws
/// towards it, weighted by the species' `alpha_prior`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn solve_left_out(
    species: &crate::synth::species::Species,
    w: &StoredWalk,
    interp: &interpolate::Interpolated,
    plan: &TimingPlan,
    n: usize,
    rate: f64,
    rest: Option<&TruthCycle>,
    prior: Option<&AngleCurve>,
) -> (crate::synth::ik::Model, crate::synth::walk::Walk) {
    let mut chain = species.model(w.femur_mm, w.tibia_mm, 0.19 * (w.femur_mm + w.tibia_mm));
    if let Some(t) = rest {
        // The walker's own hip width and mean posture (both legs at the
        // walk's leg's), within the limits.
        chain = species.model(w.femur_mm, w.tibia_mm, t.hip_width_mm);
        let mean = |k: usize| t.angles.iter().map(|a| a[k]).sum::<f64>() / n as f64;
        for k in 0..3 {
            chain.rest[k] = mean(k).to_radians();
        }
        for side in 0..2 {
            for d in 0..4 {
                chain.rest[3 + 4 * side + d] = mean(3 + d).to_radians();
            }
        }
        chain.rest = chain.rest.sup(&chain.lower).inf(&chain.upper);
    }
    let targets = crate::synth::walk::ankle_targets(&interp.model, plan, n, 1);
    let path = prior.map(|curve| rest_path(curve, &chain, n));
    let mut alpha = species.alpha;
    if let (Some(_), Some(a)) = (&path, species.alpha_prior) {
        alpha[2] = a;
    }
    let so = crate::synth::ik::solve::SolveOptions {
        alpha,
        ..Default::default()
    };
    let walk =
        crate::synth::walk::solve_walk(&chain, &targets, n, rate, &so, None, path.as_deref());
    (chain, walk)
}

/// Validates the walks of `db`'s current version with each of `configurations`,
/// on `threads` threads, calling `progress` after each walk.
pub fn validate(
    db: &Db,
    configurations: &[Configuration],
    o: &ValidateOptions,
    threads: usize,
    progress: &(dyn Fn() + Sync),
) -> Result<Validation, DbError> {
    let walks = interpolate::load_walks(db, None)?;
    let m = db.manifest(db.current()?)?;
    let poulaines = read_table(db, &m, "poulaines")?;
    let trials: Vec<TrialRow> = crate::db::read_rows(db, &m)?;
    let bad = |e: crate::tables::ReadError| DbError::Input(e.to_string());
    let samples = model::samples_by_walk(&poulaines).map_err(bad)?;
    let trial_info: HashMap<&str, (f64, &str)> = trials
        .iter()
        .map(|t| (t.trial.as_str(), (t.rate_hz, t.path.as_str())))
        .collect();
    // The reference angles, read once per capture: a synthetic walker's
    // truth file, or else the angles a real capture's own model wrote.
    let (truths, capture_refs): (
        HashMap<&str, serde_json::Value>,
        HashMap<&str, CaptureAngles>,
    ) = if o.angles {
        let truths: HashMap<&str, serde_json::Value> = trial_info
            .iter()
            .filter_map(|(&id, &(_, path))| Some((id, truth_file(Path::new(path))?)))
            .collect();
        let captures = trial_info
            .iter()
            .filter(|(id, _)| !truths.contains_key(*id))
            .filter_map(|(&id, &(_, path))| Some((id, capture_angles(Path::new(path))?)))
            .collect();
        (truths, captures)
    } else {
        (HashMap::new(), HashMap::new())
    };
    // Every stored walk is validated or named with why it is not: those
    // the interpolation does not draw on (not in the paper's loop order),
    // those without a step length, those past --limit.
    let mut left_out: Vec<LeftOut> = Vec::new();
    let mut leave = |walk: &str, method: String, reason: String| {
        left_out.push(LeftOut {
            walk: walk.to_string(),
            method,
            reason,
        })
    };
    {
        let models: Vec<ModelRow> = crate::db::read_rows(db, &m)?;
        let loaded: std::collections::HashSet<&str> =
            walks.iter().map(|w| w.walk.as_str()).collect();
        for ModelRow {
            walk: w,
            loop_order: ord,
            ..
        } in &models
        {
            if !loaded.contains(w.as_str()) {
                leave(
                    w,
                    "all".into(),
                    format!(
                        "its characteristic points come in the order {ord}, not the paper's P1 P2 P3 P4, so no synthesis draws on it"
                    ),
                );
            }
        }
    }
    let mut targets: Vec<usize> = Vec::new();
    for (i, w) in walks.iter().enumerate() {
        if w.step_length_mm.is_none() {
            leave(&w.walk, "all".into(), "it has no step length".into());
        } else if targets.len() < o.limit.unwrap_or(usize::MAX) {
            targets.push(i);
        }
    }
    let scatter = trial_scatter(&walks, &samples);
    // The walks' measured angles, for the posture prior.
    let curves = if o.angles && configurations.iter().any(|c| c.prior == Prior::Database) {
        load_angle_curves(db, None, &walks)?
    } else {
        HashMap::new()
    };
    // The chain's limits, rest posture and weights, read once.
    let human = crate::synth::species::Species::load("human").ok();
    let jobs: Vec<(usize, Configuration)> = targets
        .iter()
        .flat_map(|&i| configurations.iter().map(move |&c| (i, c)))
        .collect();
    let results = crate::parallel::map(
        &jobs,
        threads,
        &|&(i, c): &(usize, Configuration)| -> Result<WalkValidation, String> {
            let method = c.method;
            let w = &walks[i];
            let LeftOutSynthesis {
                plan,
                interp,
                captured: cap,
                points: idx,
                prior,
            } = synthesise_left_out(&walks, i, c, o, &samples, &curves)?;
            let n = cap.len();
            let syn = plan.timed_loop(&interp.model, n);
            let rms = rms_distance(&syn, &cap);
            let point_errors = [0, 1, 2, 3].map(|k| dist(&interp.model.points[k], &cap[idx[k]]));
            // The same curve timed by the walk's own speed curve.
            let grid = profile::grid();
            let own = chebyshev::fit(&grid, &w.v_star, profile::DEGREE)
                .ok_or("its own speed curve cannot be fitted")?;
            let own_timed = timed_loop(&interp.model, &own, n);
            let timing = rms_distance(&syn, &own_timed);
            let angle_rms = if o.angles {
                trial_info.get(w.trial.as_str()).and_then(|&(rate, _)| {
                    let truth = truths
                        .get(w.trial.as_str())
                        .and_then(|v| truth_cycle(v, &w.side, w.frames.0, w.frames.1[0], n));
                    let (reference, kind): (Vec<[f64; 2]>, &str) = match &truth {
                        Some(t) => (t.angles.iter().map(|a| [a[3], -a[6]]).collect(), "truth"),
                        None => (
                            captured_angles(
                                capture_refs.get(w.trial.as_str())?,
                                &w.side,
                                w.frames.0,
                                w.frames.1[0],
                                n,
                            )?,
                            "capture",
                        ),
                    };
                    let species = human.as_ref()?;
                    let rest = if o.rest_from_truth {
                        truth.as_ref()
                    } else {
                        None
                    };
                    let prior = prior.as_ref().filter(|_| rest.is_none());
                    let (_, walk) =
                        solve_left_out(species, w, &interp, &plan, n, rate, rest, prior);
                    let applied = prior.is_some();
                    let mut sq = 0.0;
                    for (q, t) in walk.angles.iter().zip(&reference) {
                        sq += (q[3].to_degrees() - t[0]).powi(2)
                            + (-q[6].to_degrees() - t[1]).powi(2);
                    }
                    // Every DOF the truth has for this walk: the pelvis and
                    // the walk's leg (the chain's left).
                    let all = truth.as_ref().map(|t| {
                        let mut per_dof = [0.0; 7];
                        for (q, a) in walk.angles.iter().zip(&t.angles) {
                            for k in 0..7 {
                                per_dof[k] += (q[k].to_degrees() - a[k]).powi(2);
                            }
                        }
                        let all = (per_dof.iter().sum::<f64>() / (7.0 * n as f64)).sqrt();
                        (all, per_dof.map(|v| (v / n as f64).sqrt()))
                    });
                    Some(((sq / (2.0 * n as f64)).sqrt(), kind, all, applied))
                })
            } else {
                None
            };
            let names = |k: usize| interp.sources[k].iter().map(|s| s.0.clone()).collect();
            Ok(WalkValidation {
                walk: w.walk.clone(),
                method: method.name(),
                poulaine_rms_mm: rms,
                point_errors_mm: point_errors,
                timing_rms_mm: timing,
                angle_reference: angle_rms.map(|a| a.1.to_string()),
                angle_rms_deg: angle_rms.map(|a| a.0),
                angle_rms_all_deg: angle_rms.and_then(|a| a.2.map(|x| x.0)),
                angle_rms_per_dof_deg: angle_rms.and_then(|a| a.2.map(|x| x.1)),
                sources: [names(0), names(1), names(2)],
                timing: c.timing.name().to_string(),
                prior: c.prior.name().to_string(),
                prior_applied: angle_rms.is_some_and(|a| a.3),
                scatter_rms_mm: scatter.get(&w.walk).copied(),
                pieces: interp.model.pieces_per_segment(),
            })
        },
        progress,
    );
    let mut walks_out: Vec<WalkValidation> = Vec::new();
    for (r, &(i, c)) in results.into_iter().zip(&jobs) {
        match r {
            Ok(v) => walks_out.push(v),
            Err(why) => leave(&walks[i].walk, c.method.name(), why),
        }
    }
    let summary = configurations
        .iter()
        .map(|&c| {
            let name = c.method.name();
            let v: Vec<&WalkValidation> = walks_out
                .iter()
                .filter(|w| {
                    w.method == name && w.timing == c.timing.name() && w.prior == c.prior.name()
                })
                .collect();
            let n = v.len().max(1) as f64;
            let angles: Vec<f64> = v.iter().filter_map(|w| w.angle_rms_deg).collect();
            let all: Vec<f64> = v.iter().filter_map(|w| w.angle_rms_all_deg).collect();
            let scattered: Vec<(f64, f64)> = v
                .iter()
                .filter_map(|w| Some((w.poulaine_rms_mm, w.scatter_rms_mm?)))
                .collect();
            let k = scattered.len() as f64;
            let scatter_mean = (k > 0.0).then(|| scattered.iter().map(|p| p.1).sum::<f64>() / k);
            Summary {
                method: name,
                walks: v.len(),
                poulaine_rms_mm_mean: v.iter().map(|w| w.poulaine_rms_mm).sum::<f64>() / n,
                poulaine_rms_mm_max: v.iter().map(|w| w.poulaine_rms_mm).fold(0.0, f64::max),
                point_error_mm_mean: v
                    .iter()
                    .map(|w| w.point_errors_mm.iter().sum::<f64>() / 4.0)
                    .sum::<f64>()
                    / n,
                timing_rms_mm_mean: v.iter().map(|w| w.timing_rms_mm).sum::<f64>() / n,
                angle_rms_deg_mean: (!angles.is_empty())
                    .then(|| angles.iter().sum::<f64>() / angles.len() as f64),
                angle_rms_all_deg_mean: (!all.is_empty())
                    .then(|| all.iter().sum::<f64>() / all.len() as f64),
                timing: c.timing.name().to_string(),
                prior: c.prior.name().to_string(),
                prior_applied: v.iter().filter(|w| w.prior_applied).count(),
                scatter_walks: scattered.len(),
                scatter_rms_mm_mean: scatter_mean,
                poulaine_over_scatter: scatter_mean
                    .filter(|s| *s > 0.0)
                    .map(|s| scattered.iter().map(|p| p.0).sum::<f64>() / k / s),
                pieces: v.iter().map(|w| w.pieces).max().unwrap_or(1),
            }
        })
        .collect();
    Ok(Validation {
        walks: walks_out,
        summary,
        left_out,
    })
}

/// The validation as a readable table.
pub fn render(v: &Validation) -> String {
    let mut s = String::from(
        "method     timing    walks  poulaine RMS mean / max (mm)  P1..P4 error (mm)  timing RMS (mm)  hip, knee RMS (deg)  all 7 DOF (deg)  over the trials' scatter\n",
    );
    let opt = |x: Option<f64>| x.map_or("-".to_string(), |a| format!("{a:.1}"));
    for m in &v.summary {
        s.push_str(&format!(
            "{:<10} {:<8} {:>6}  {:>12.1} / {:<12.1}  {:>17.1}  {:>15.1}  {:>19}  {:>15}  {:>24}\n",
            m.method,
            m.timing,
            m.walks,
            m.poulaine_rms_mm_mean,
            m.poulaine_rms_mm_max,
            m.point_error_mm_mean,
            m.timing_rms_mm_mean,
            opt(m.angle_rms_deg_mean),
            opt(m.angle_rms_all_deg_mean),
            match (m.poulaine_over_scatter, m.scatter_rms_mm_mean) {
                (Some(r), Some(f)) => format!("{r:.2}x of {f:.1} mm"),
                _ => "-".to_string(),
            }
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::{rot_x, rot_y, rot_z};

    #[test]
    fn the_walkers_pelvis_angles_are_re_expressed_in_the_chains_sequence() {
        for (t, o, r) in [
            (21.6, 3.5, -2.8),
            (-5.0, -4.0, 6.0),
            (0.0, 2.0, 3.0),
            (35.0, 0.0, 0.0),
        ] {
            let walker =
                rot_y(f64::to_radians(t)) * rot_x(f64::to_radians(o)) * rot_z(f64::to_radians(r));
            let a = pelvis_in_chain_order([t, o, r, 1.0, 2.0, 3.0, 4.0]);
            // The chain's forward kinematics builds Rz(rotation)·Rx(obliquity)·Ry(tilt).
            let chain =
                rot_z(a[2].to_radians()) * rot_x(a[1].to_radians()) * rot_y(a[0].to_radians());
            assert!((chain - walker).norm() < 1e-12, "{t} {o} {r}: {a:?}");
            assert_eq!(&a[3..], &[1.0, 2.0, 3.0, 4.0]);
        }
        // Tilted 21.6°, the sequences differ by degrees, not rounding.
        let a = pelvis_in_chain_order([21.6, 3.5, -2.8, 0.0, 0.0, 0.0, 0.0]);
        assert!((a[1] - 3.5).abs() > 0.5, "{a:?}");
    }
}
