//! Interpolation of a new poulaine from the database (paper §3.2): every
//! stored walk is scaled to the new skeleton by the ratio of lower-limb
//! lengths; per axis, the walk nearest in step length gives the x
//! components of P1..P4 and their tangents, the one nearest in step width
//! the y components, the one nearest in posture the z components; then
//! each axis is rescaled exactly to the requested value. Beyond the paper,
//! [`Method::Knn`] blends the k nearest walks of each axis with
//! inverse-distance weights.
//!
//! Walks are taken as left ones: a right walk's y is mirrored. Only walks
//! whose loop is in the paper's order (P1 P2 P3 P4) are mixed: the axes of
//! walks whose segments join other points cannot be put together.

use crate::curve::HermiteLoop;
use crate::db::{Db, DbError, read_table};
use crate::tables::rows::{ModelRow, WalkRow};

/// A stored walk, as interpolation needs it.
#[derive(Clone, Debug)]
pub struct StoredWalk {
    /// Walk id.
    pub walk: String,
    /// Its model, as a left poulaine (a right one's y mirrored).
    pub model: HermiteLoop,
    /// Step length, mm (None for a trial's first cycle of a side).
    pub step_length_mm: Option<f64>,
    /// Step width, mm.
    pub step_width_mm: f64,
    /// Mid-hip to ankle distance at P3, mm.
    pub posture_mm: f64,
    /// Hip and knee angles at P3, degrees, the knee negative when flexed
    /// (hip None without a hip angle).
    pub posture_deg: (Option<f64>, f64),
    /// Femur plus tibia, mm.
    pub leg_mm: f64,
    /// Cycle duration, s.
    pub duration_s: f64,
    /// Femur, mm (the walk's median).
    pub femur_mm: f64,
    /// Tibia, mm.
    pub tibia_mm: f64,
    /// Trial id.
    pub trial: String,
    /// "L" or "R".
    pub side: String,
    /// Cycle index.
    pub cycle: i64,
    /// Subject, when the capture names one.
    pub subject: Option<String>,
    /// C3D frame of the cycle's first sample, and of P1..P4.
    pub frames: (i64, [i64; 4]),
    /// The walk's own dimensionless speed v* on the profile's grid.
    pub v_star: Vec<f64>,
    /// Its v* over each segment P(k)→P(k+1), on the same grid of the
    /// segment's own time.
    pub v_star_segments: [Vec<f64>; 4],
    /// Walking speed, m/s.
    pub speed_m_s: f64,
    /// [`arc_shares`](super::timing::arc_shares) of `model`, computed
    /// once when the walk is read: the per-segment timing regresses on
    /// them for every walk of the pool at every prediction (a
    /// leave-subject-out validation makes one per walk).
    pub arc_shares: [f64; 4],
}

/// Reads the walks of `version` (default: current) of `db`.
pub fn load_walks(db: &Db, version: Option<u32>) -> Result<Vec<StoredWalk>, DbError> {
    let v = match version {
        Some(v) => v,
        None => db.current()?,
    };
    let m = db.manifest(v)?;
    let models = read_table(db, &m, "models")?;
    let walks = read_table(db, &m, "walks")?;
    let bad = |e: crate::tables::ReadError| DbError::Table {
        db: db.root.display().to_string(),
        version: v,
        table: "models/walks".into(),
        message: e.to_string(),
    };
    let walks = WalkRow::decode(&walks).map_err(bad)?;
    let row_of: std::collections::HashMap<&str, &WalkRow> =
        walks.iter().map(|w| (w.walk.as_str(), w)).collect();
    let mut out = Vec::new();
    for m in ModelRow::decode(&models).map_err(bad)? {
        let Some(&r) = row_of.get(m.walk.as_str()) else {
            continue;
        };
        if m.loop_order != "P1 P2 P3 P4" {
            continue;
        }
        let mut l = m.hermite_loop().map_err(bad)?;
        if r.side == "R" {
            l.scale_axis(1, -1.0);
        }
        out.push(StoredWalk {
            walk: m.walk,
            arc_shares: super::timing::arc_shares(&l),
            model: l,
            step_length_mm: r.step_length_mm,
            step_width_mm: r.step_width_mm,
            posture_mm: r.posture_mm,
            // The walks store knee flexion positive; the chain's knee angle
            // (and the hypotheses') is negative when flexed.
            posture_deg: (r.hip_angle_p3_deg, -r.knee_angle_p3_deg),
            leg_mm: r.femur_mm + r.tibia_mm,
            duration_s: r.duration_s,
            femur_mm: r.femur_mm,
            tibia_mm: r.tibia_mm,
            trial: r.trial.clone(),
            side: r.side.clone(),
            cycle: r.cycle,
            subject: r.subject.clone(),
            frames: (r.first_frame, r.point_frames()),
            v_star_segments: [
                m.v_star_segment1,
                m.v_star_segment2,
                m.v_star_segment3,
                m.v_star_segment4,
            ],
            v_star: m.v_star,
            speed_m_s: r.speed_m_s,
        });
    }
    Ok(out)
}

/// The reference posture asked for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Posture {
    /// Hip and knee angles at P3, degrees (knee negative when flexed).
    Angles {
        /// Hip flexion.
        hip_deg: f64,
        /// Knee angle.
        knee_deg: f64,
    },
    /// Mid-hip to ankle distance at P3, mm.
    Distance(f64),
}

/// How each axis is taken from the database.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// The nearest walk (the paper's).
    Nearest,
    /// The k nearest, inverse-distance weighted.
    Knn(usize),
    /// Every knot coordinate, tangent and time share, as a fraction of
    /// the leg length, regressed linearly over the whole database on the
    /// dimensionless hypotheses (stride and width over the leg length, the
    /// posture) and evaluated at the ones asked ([`regress`]).
    Regression,
}

impl Method {
    /// Its name in reports: `nearest`, `knn<k>` or `regression`.
    pub fn name(self) -> String {
        match self {
            Method::Nearest => "nearest".into(),
            Method::Knn(k) => format!("knn{k}"),
            Method::Regression => "regression".into(),
        }
    }
}

/// `--method nearest|knn` on the command line (written by hand: `Knn`
/// holds its k). `knn` parses as `Knn(4)`; the commands put their `--k`
/// (4 by default) in its place.
impl clap::ValueEnum for Method {
    fn value_variants<'a>() -> &'a [Self] {
        &[Method::Nearest, Method::Knn(4), Method::Regression]
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(clap::builder::PossibleValue::new(match self {
            Method::Nearest => "nearest",
            Method::Knn(_) => "knn",
            Method::Regression => "regression",
        }))
    }
}

/// The skeleton and the locomotor hypotheses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hypotheses {
    /// Femur, mm.
    pub femur_mm: f64,
    /// Tibia, mm.
    pub tibia_mm: f64,
    /// Step length, mm.
    pub step_length_mm: f64,
    /// Step width, mm.
    pub step_width_mm: f64,
    /// Reference posture.
    pub posture: Posture,
}

/// The interpolated poulaine (a left one) and where it came from.
#[derive(Clone, Debug)]
pub struct Interpolated {
    /// The model.
    pub model: HermiteLoop,
    /// The walks that gave x, y and z, with their weights.
    pub sources: [Vec<(String, f64)>; 3],
    /// The cycle duration of the x walks (weighted), scaled by the square
    /// root of the leg ratio (dynamic similarity), s.
    pub duration_s: f64,
    /// Hypotheses outside the database's range, and by how much.
    pub warnings: Vec<String>,
}

/// Why no poulaine can be interpolated.
#[derive(Debug, thiserror::Error)]
pub enum InterpolateError {
    /// No usable walk.
    #[error("{0}")]
    Empty(String),
    /// A hypothesis is not a positive number.
    #[error("{0}")]
    Hypothesis(String),
}

/// The hip-to-ankle vertical distance of a leg of `femur` and `tibia`
/// with the pelvis level at hip flexion `hip` and knee angle `knee`
/// (degrees): what the z of P3 measures.
pub fn p3_depth_mm(femur: f64, tibia: f64, hip_deg: f64, knee_deg: f64) -> f64 {
    let (h, k) = (hip_deg.to_radians(), knee_deg.to_radians());
    femur * h.cos() + tibia * (h + k).cos()
}

/// Femur and tibia lengths accepted, mm: from a toddler's (or a small
/// hominin's: AL 288-1's femur is about 280 mm) to well beyond the
/// tallest human's; outside, the numbers are another unit or a typo.
pub const SEGMENT_MM: std::ops::RangeInclusive<f64> = 50.0..=1500.0;

/// Step lengths and widths accepted, mm: a walk's, with room for any
/// hypothesis about one; beyond, the number is a slip (another unit, a
/// typo) and every figure drawn from it would be meaningless.
pub const STEP_LENGTH_MM: std::ops::RangeInclusive<f64> = 1.0..=5000.0;
/// See [`STEP_LENGTH_MM`].
pub const STEP_WIDTH_MM: std::ops::RangeInclusive<f64> = 0.1..=2000.0;

impl Hypotheses {
    /// Whether every value is one a walk can have: femur and tibia within
    /// [`SEGMENT_MM`], the step within [`STEP_LENGTH_MM`] and
    /// [`STEP_WIDTH_MM`], the posture finite (angles within ±180°, a
    /// distance within 0 to 3,000 mm). The error names the value.
    pub fn check(&self) -> Result<(), InterpolateError> {
        let bad = |m: String| Err(InterpolateError::Hypothesis(m));
        for (name, v, range) in [
            ("femur", self.femur_mm, &SEGMENT_MM),
            ("tibia", self.tibia_mm, &SEGMENT_MM),
            ("step length", self.step_length_mm, &STEP_LENGTH_MM),
            ("step width", self.step_width_mm, &STEP_WIDTH_MM),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(format!(
                    "the {name} must be a positive number of mm, not {v:?}"
                ));
            }
            if !range.contains(&v) {
                let hint = if v < 1.0 || matches!(name, "femur" | "tibia") {
                    "; lengths are in mm, not m"
                } else {
                    ""
                };
                return bad(format!(
                    "a {name} of {v:?} mm is not a {} ({} to {} mm{hint})",
                    if matches!(name, "femur" | "tibia") {
                        "leg segment's length"
                    } else {
                        "walk's"
                    },
                    range.start(),
                    range.end()
                ));
            }
        }
        match self.posture {
            Posture::Angles { hip_deg, knee_deg } => {
                for (name, v) in [("hip", hip_deg), ("knee", knee_deg)] {
                    if !(v.is_finite() && v.abs() <= 180.0) {
                        return bad(format!(
                            "the posture's {name} angle must be a number of degrees within ±180, not {v:?}"
                        ));
                    }
                }
            }
            Posture::Distance(d) => {
                if !(d.is_finite() && d > 0.0 && d <= 3000.0) {
                    return bad(format!(
                        "the posture distance must be a positive number of mm up to 3,000, not {d:?}"
                    ));
                }
            }
        }
        Ok(())
    }
}

/// Interpolates a poulaine for `h` from `walks`.
/// `walks` may be the walks or references to them (a validation's pool
/// without the walk left out), so no walk is copied.
pub fn interpolate<W: std::borrow::Borrow<StoredWalk>>(
    walks: &[W],
    h: &Hypotheses,
    method: Method,
) -> Result<Interpolated, InterpolateError> {
    let walks: Vec<&StoredWalk> = walks.iter().map(|w| w.borrow()).collect();
    h.check()?;
    if walks.is_empty() {
        return Err(InterpolateError::Empty(
            "the database has no walk in the paper's loop order to interpolate from".into(),
        ));
    }
    let mut warnings = Vec::new();
    let walks = of_common_pieces(walks, &mut warnings);
    let leg = h.femur_mm + h.tibia_mm;
    let scale = |w: &StoredWalk| leg / w.leg_mm;
    let k = match method {
        Method::Nearest => 1,
        Method::Knn(k) => k.max(1),
        Method::Regression => walks.len(),
    };
    // Candidates per axis: (index, distance, the walk's scaled value).
    let pick = |values: Vec<(usize, f64, f64)>,
                target: f64,
                what: &str,
                warnings: &mut Vec<String>| {
        if values.is_empty() {
            return Err(InterpolateError::Empty(format!(
                "no walk of the database has a {what}"
            )));
        }
        let lo = values.iter().map(|v| v.2).fold(f64::INFINITY, f64::min);
        let hi = values.iter().map(|v| v.2).fold(f64::NEG_INFINITY, f64::max);
        if target < lo || target > hi {
            let by = if target < lo {
                lo - target
            } else {
                target - hi
            };
            warnings.push(format!(
                "the {what} asked ({target:.1}) is {by:.1} outside the database's range scaled to this skeleton ({lo:.1} to {hi:.1})"
            ));
        }
        let mut v = values;
        v.sort_by(|a, b| a.1.total_cmp(&b.1));
        v.truncate(k);
        let w: Vec<f64> = v.iter().map(|c| 1.0 / (c.1 + 1e-6)).collect();
        let total: f64 = w.iter().sum();
        Ok(v.into_iter()
            .zip(w)
            .map(|(c, w)| (c.0, w / total, c.2))
            .collect::<Vec<_>>())
    };
    let x_values: Vec<(usize, f64, f64)> = walks
        .iter()
        .enumerate()
        .filter_map(|(i, w)| {
            let s = w.step_length_mm? * scale(w);
            Some((i, (s - h.step_length_mm).abs(), s))
        })
        .collect();
    let y_values = walks
        .iter()
        .enumerate()
        .map(|(i, w)| {
            let s = w.step_width_mm * scale(w);
            (i, (s - h.step_width_mm).abs(), s)
        })
        .collect();
    let xs = pick(
        x_values,
        h.step_length_mm,
        "step length (mm)",
        &mut warnings,
    )?;
    let ys = pick(y_values, h.step_width_mm, "step width (mm)", &mut warnings)?;
    // z: nearest in posture, in angles when angles are asked.
    let zs = match h.posture {
        Posture::Angles { hip_deg, knee_deg } => {
            let values: Vec<(usize, f64, f64)> = walks
                .iter()
                .enumerate()
                .filter_map(|(i, w)| {
                    let hip = w.posture_deg.0?;
                    let d = ((hip - hip_deg).powi(2) + (w.posture_deg.1 - knee_deg).powi(2)).sqrt();
                    Some((i, d, w.posture_deg.1))
                })
                .collect();
            let hips: Vec<(usize, f64, f64)> = walks
                .iter()
                .enumerate()
                .filter_map(|(i, w)| Some((i, 0.0, w.posture_deg.0?)))
                .collect();
            // The hip angle's range is checked as the knee's is (the
            // nearest walk is chosen on both together).
            if !hips.is_empty() {
                pick(hips, hip_deg, "hip angle at P3 (degrees)", &mut warnings)?;
            }
            pick(
                values,
                knee_deg,
                "knee angle at P3 (degrees)",
                &mut warnings,
            )?
        }
        Posture::Distance(d) => {
            let values = walks
                .iter()
                .enumerate()
                .map(|(i, w)| {
                    let s = w.posture_mm * scale(w);
                    (i, (s - d).abs(), s)
                })
                .collect();
            pick(values, d, "posture (mm)", &mut warnings)?
        }
    };
    if method == Method::Regression {
        return regress(&walks, h, warnings);
    }
    // Blend each axis of the scaled models.
    let nodes = walks[0].model.pieces();
    let p3 = 2 * walks[0].model.pieces_per_segment();
    let blend = |sel: &[(usize, f64, f64)], axis: usize| {
        let mut pts = vec![0.0; nodes];
        let mut tan = vec![0.0; nodes];
        for &(i, w, _) in sel {
            let s = scale(walks[i]);
            for g in 0..nodes {
                let (p, t) = walks[i].model.node(g);
                pts[g] += w * s * p[axis];
                tan[g] += w * s * t[axis];
            }
        }
        (pts, tan)
    };
    let (mut px, mut tx) = blend(&xs, 0);
    let (mut py, mut ty) = blend(&ys, 1);
    let (mut pz, mut tz) = blend(&zs, 2);
    // Exact rescaling to the requested values.
    let weighted = |sel: &[(usize, f64, f64)]| sel.iter().map(|c| c.1 * c.2).sum::<f64>();
    let fx = h.step_length_mm / weighted(&xs);
    let fy = h.step_width_mm / weighted(&ys);
    let depth_now = -pz[p3];
    if depth_now.is_nan() || depth_now <= 0.0 {
        return Err(InterpolateError::Empty(format!(
            "the walks nearest in posture put P3 {depth_now:.1} mm below the hips: not a poulaine"
        )));
    }
    let fz = match h.posture {
        // Relative to the walks that gave z: the depth the angles give this
        // skeleton over the depth their own angles give them, scaled. The
        // stored hip angle is measured from the pelvis, whose tilt F does
        // not share, so a depth from angles alone would be off by the
        // walks' pelvic tilt; the ratio is exact for a walk's own angles
        // and skeleton.
        Posture::Angles { hip_deg, knee_deg } => {
            let source: f64 = zs
                .iter()
                .map(|&(i, w, _)| {
                    let s = scale(walks[i]);
                    let (hip, knee) = walks[i].posture_deg;
                    w * p3_depth_mm(
                        walks[i].femur_mm * s,
                        walks[i].tibia_mm * s,
                        hip.unwrap_or(hip_deg),
                        knee,
                    )
                })
                .sum();
            if source.is_nan() || source <= 0.0 {
                return Err(InterpolateError::Empty(format!(
                    "the walks nearest in posture have no depth at P3 ({source:.1} mm)"
                )));
            }
            p3_depth_mm(h.femur_mm, h.tibia_mm, hip_deg, knee_deg) / source
        }
        Posture::Distance(d) => {
            let posture_now: f64 = zs
                .iter()
                .map(|&(i, w, _)| w * walks[i].posture_mm * scale(walks[i]))
                .sum();
            d / posture_now
        }
    };
    for (p, t, f) in [
        (&mut px, &mut tx, fx),
        (&mut py, &mut ty, fy),
        (&mut pz, &mut tz, fz),
    ] {
        for v in p.iter_mut().chain(t.iter_mut()) {
            *v *= f;
        }
    }
    let spans = {
        let mut s = [0.0; 4];
        for &(i, w, _) in &xs {
            for (acc, span) in s.iter_mut().zip(&walks[i].model.spans) {
                *acc += w * span;
            }
        }
        s
    };
    let duration_s = xs
        .iter()
        .map(|&(i, w, _)| w * walks[i].duration_s * scale(walks[i]).sqrt())
        .sum();
    let named = |sel: &[(usize, f64, f64)]| {
        sel.iter()
            .map(|&(i, w, _)| (walks[i].walk.clone(), w))
            .collect::<Vec<_>>()
    };
    let points: Vec<[f64; 3]> = (0..nodes).map(|g| [px[g], py[g], pz[g]]).collect();
    let tangents: Vec<[f64; 3]> = (0..nodes).map(|g| [tx[g], ty[g], tz[g]]).collect();
    let model = HermiteLoop::from_nodes(&points, &tangents, spans)
        .ok_or_else(|| InterpolateError::Empty("the walks' loops have no nodes".into()))?;
    Ok(Interpolated {
        model,
        sources: [named(&xs), named(&ys), named(&zs)],
        duration_s,
        warnings,
    })
}

/// The walks whose loops have the pieces a segment most of `walks` have
/// (ties to the finer model): loops cut differently have no knots in
/// common to mix. A warning says how many were left out.
fn of_common_pieces<'a>(
    walks: Vec<&'a StoredWalk>,
    warnings: &mut Vec<String>,
) -> Vec<&'a StoredWalk> {
    let mut count = std::collections::BTreeMap::<usize, usize>::new();
    for w in &walks {
        *count.entry(w.model.pieces_per_segment()).or_default() += 1;
    }
    let Some((&pieces, _)) = count.iter().max_by_key(|(m, c)| (**c, **m)) else {
        return walks;
    };
    let total = walks.len();
    let kept: Vec<&StoredWalk> = walks
        .into_iter()
        .filter(|w| w.model.pieces_per_segment() == pieces)
        .collect();
    if kept.len() < total {
        warnings.push(format!(
            "{} of the database's {total} walks have loops of another number of pieces than {pieces} a segment and are left out (loops cut differently cannot be mixed; rebuild the database with one --pieces)",
            total - kept.len()
        ));
    }
    kept
}

/// The dimensionless hypotheses the regression is fitted on, for a walk
/// of leg length `leg_mm`, step `step_mm`, width `width_mm` and
/// posture `posture` (angles, or a distance): stride / leg, width / leg,
/// and the hip and knee angles at P3 in radians, or the distance over the
/// leg.
fn regression_features(leg_mm: f64, step_mm: f64, width_mm: f64, posture: &Posture) -> Vec<f64> {
    // The step length is the foot's travel over a cycle: the stride.
    let mut f = vec![step_mm / leg_mm, width_mm / leg_mm];
    match posture {
        Posture::Angles { hip_deg, knee_deg } => {
            f.push(hip_deg.to_radians());
            f.push(knee_deg.to_radians());
        }
        Posture::Distance(d) => f.push(d / leg_mm),
    }
    f
}

/// The regression's dimensionless features (stride / leg, width / leg,
/// the P3 hip and knee angles in radians or the P3 distance / leg) of the
/// stored walk `w`, its posture taken in the kind `like` asks for (angles or a distance); None without a step
/// length, or without a hip angle when angles are asked.
pub fn walk_features(w: &StoredWalk, like: &Posture) -> Option<Vec<f64>> {
    let step = w.step_length_mm?;
    let posture = match like {
        Posture::Angles { .. } => Posture::Angles {
            hip_deg: w.posture_deg.0?,
            knee_deg: w.posture_deg.1,
        },
        Posture::Distance(_) => Posture::Distance(w.posture_mm),
    };
    Some(regression_features(
        w.leg_mm,
        step,
        w.step_width_mm,
        &posture,
    ))
}

/// The regression's dimensionless features of the hypotheses `h` (as
/// [`walk_features`] gives a stored walk's).
pub fn hypotheses_features(h: &Hypotheses) -> Vec<f64> {
    regression_features(
        h.femur_mm + h.tibia_mm,
        h.step_length_mm,
        h.step_width_mm,
        &h.posture,
    )
}

/// The ridge of the model regression, on standardised features.
const REGRESSION_RIDGE: f64 = 1e-3;

/// The ridges the model regression's second-order terms are offered, from
/// kept whole to shrunk away; the pool chooses by leaving subjects out
/// ([`crate::regression::choose_ridge_by_groups`]).
pub const QUADRATIC_RIDGES: [f64; 6] = [1e-3, 1e-2, 0.1, 1.0, 10.0, 100.0];

/// [`Method::Regression`]: the model of the walk of hypotheses `h`,
/// every coordinate of its knots and tangents over the leg length, its
/// time shares and its dimensionless duration T √(g / L) fitted linearly
/// on the dimensionless hypotheses (stride and width over the leg, the
/// posture) over `walks` (those with a step length, and
/// a hip angle when angles are asked), then scaled to `h`'s leg. The fit
/// has no walk to pick, so the poulaine meets the step asked only as well
/// as the database's walks follow a linear law; every walk is a source,
/// with equal weight.
pub fn regress(
    walks: &[&StoredWalk],
    h: &Hypotheses,
    warnings: Vec<String>,
) -> Result<Interpolated, InterpolateError> {
    let leg = h.femur_mm + h.tibia_mm;
    let mut used: Vec<&StoredWalk> = Vec::new();
    let (x, y): (Vec<Vec<f64>>, Vec<Vec<f64>>) = walks
        .iter()
        .filter_map(|w| {
            let f = walk_features(w, &h.posture)?;
            let nodes = w.model.pieces();
            let mut o = Vec::with_capacity(6 * nodes + 5);
            for g in 0..nodes {
                o.extend(w.model.node(g).0.iter().map(|c| c / w.leg_mm));
            }
            for g in 0..nodes {
                o.extend(w.model.node(g).1.iter().map(|c| c / w.leg_mm));
            }
            o.extend_from_slice(&w.model.spans);
            o.push(w.duration_s * (crate::synth::timing::G / (w.leg_mm / 1000.0)).sqrt());
            used.push(w);
            Some((f, o))
        })
        .unzip();
    // The features with their second-order terms, those shrunk by a ridge
    // the pool itself chooses (grouped by subject: `QUADRATIC_RIDGES`).
    let quadratic: Vec<Vec<f64>> = x
        .iter()
        .map(|f| crate::regression::with_quadratic_terms(f))
        .collect();
    let linear = x.first().map_or(0, |f| f.len());
    let groups: Vec<&str> = used
        .iter()
        .map(|w| w.subject.as_deref().unwrap_or(&w.trial))
        .collect();
    let fit = crate::regression::fit_with_chosen_ridge(
        &quadratic,
        &y,
        &y,
        &groups,
        (REGRESSION_RIDGE, linear),
        &QUADRATIC_RIDGES,
    )
    .ok_or_else(|| {
            InterpolateError::Empty(
                "no walk of the database has a step length (and a hip angle, for a posture in angles) to regress on".into(),
            )
        })?;
    // Within the walks' range the fit answers; beyond it, it answers at
    // the range's edge and the paper's exact rescaling carries the rest
    // (x by the stride, y by the width, z by the posture's depth), so a
    // hypothesis far outside is scaled from the nearest the database
    // knows instead of extrapolated along a straight line.
    let asked = hypotheses_features(h);
    let clamped = crate::regression::clamp_to_range(&x, &asked);
    let p = fit.predict(&crate::regression::with_quadratic_terms(&clamped));
    let fx = asked[0] / clamped[0];
    let fy = asked[1] / clamped[1];
    let fz = match h.posture {
        Posture::Angles { hip_deg, knee_deg } => {
            p3_depth_mm(h.femur_mm, h.tibia_mm, hip_deg, knee_deg)
                / p3_depth_mm(
                    h.femur_mm,
                    h.tibia_mm,
                    clamped[2].to_degrees(),
                    clamped[3].to_degrees(),
                )
        }
        Posture::Distance(_) => asked[2] / clamped[2],
    };
    if !(fx.is_finite() && fy.is_finite() && fz.is_finite() && fz > 0.0) {
        return Err(InterpolateError::Empty(
            "the hypotheses cannot be scaled from the database's range".into(),
        ));
    }
    let factor = [fx, fy, fz];
    let at = |i: usize| p[i] * leg;
    let nodes = used[0].model.pieces();
    let spans = crate::synth::timing::normalised_shares(std::array::from_fn(|k| p[6 * nodes + k]));
    let points: Vec<[f64; 3]> = (0..nodes)
        .map(|g| std::array::from_fn(|a| factor[a] * at(3 * g + a)))
        .collect();
    let tangents: Vec<[f64; 3]> = (0..nodes)
        .map(|g| std::array::from_fn(|a| factor[a] * at(3 * nodes + 3 * g + a)))
        .collect();
    let model = HermiteLoop::from_nodes(&points, &tangents, spans)
        .ok_or_else(|| InterpolateError::Empty("the walks' loops have no nodes".into()))?;
    if model.points[2][2].is_nan() || model.points[2][2] >= 0.0 {
        return Err(InterpolateError::Empty(format!(
            "the regression puts P3 {:.1} mm below the hips: not a poulaine",
            -model.points[2][2]
        )));
    }
    let duration_s = p[6 * nodes + 4] / (crate::synth::timing::G / (leg / 1000.0)).sqrt();
    let weight = 1.0 / used.len() as f64;
    let named: Vec<(String, f64)> = used.iter().map(|w| (w.walk.clone(), weight)).collect();
    Ok(Interpolated {
        model,
        sources: [named.clone(), named.clone(), named],
        duration_s,
        warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A walk whose model follows an exact linear law of its dimensionless
    /// hypotheses: every coordinate over the leg is a + b · stride/leg +
    /// c · width/leg + d · knee (rad), one (a, b, c, d) per coordinate.
    fn walk(i: usize, leg: f64, step: f64, width: f64, knee_deg: f64) -> StoredWalk {
        let f = [step / leg, width / leg, 0.3, knee_deg.to_radians()];
        let law = |j: usize| {
            let j = j as f64;
            let base = [0.2 * (j * 0.7).sin(), 0.1 + 0.05 * j.cos(), 0.02 * j, -0.03];
            base[0] + base[1] * f[0] + base[2] * f[1] + base[3] * f[3]
        };
        let mut points: [[f64; 3]; 4] =
            std::array::from_fn(|k| std::array::from_fn(|a| leg * law(3 * k + a)));
        for p in &mut points {
            p[2] -= 0.9 * leg; // below the hips
        }
        let model = HermiteLoop {
            points,
            tangents: std::array::from_fn(|k| std::array::from_fn(|a| leg * law(12 + 3 * k + a))),
            spans: [0.25; 4],
            knots: Vec::new(),
        };
        StoredWalk {
            walk: format!("w{i}"),
            arc_shares: super::super::timing::arc_shares(&model),
            model,
            step_length_mm: Some(step),
            step_width_mm: width,
            posture_mm: 0.9 * leg,
            posture_deg: (Some(0.3f64.to_degrees()), knee_deg),
            leg_mm: leg,
            duration_s: 1.1,
            femur_mm: 0.52 * leg,
            tibia_mm: 0.48 * leg,
            trial: format!("t{i}"),
            side: "L".into(),
            cycle: 0,
            subject: None,
            frames: (1, [1, 2, 3, 4]),
            v_star: vec![1.0; crate::profile::GRID],
            v_star_segments: std::array::from_fn(|_| vec![1.0; crate::profile::GRID]),
            speed_m_s: 1.2,
        }
    }

    fn walks() -> Vec<StoredWalk> {
        (0..30)
            .map(|i| {
                let t = i as f64;
                walk(
                    i,
                    800.0 + 10.0 * (t * 1.3).sin() * 10.0,
                    500.0 + 11.0 * t,
                    80.0 + 3.0 * ((t * 0.9).cos() * 10.0),
                    -10.0 - (t * 2.1).sin().abs() * 20.0,
                )
            })
            .collect()
    }

    #[test]
    fn the_regression_recovers_a_linear_law_and_scales_beyond_the_range() {
        let pool = walks();
        // A walk the pool does not hold, inside its range: the law exactly
        // (the nearest walk per axis is not).
        let truth = walk(99, 850.0, 640.0, 95.0, -18.0);
        let h = Hypotheses {
            femur_mm: truth.femur_mm,
            tibia_mm: truth.tibia_mm,
            step_length_mm: 640.0,
            step_width_mm: 95.0,
            posture: Posture::Angles {
                hip_deg: truth.posture_deg.0.unwrap(),
                knee_deg: -18.0,
            },
        };
        let r = interpolate(&pool, &h, Method::Regression).unwrap();
        let n = interpolate(&pool, &h, Method::Nearest).unwrap();
        let err = |m: &HermiteLoop| {
            (0..4)
                .flat_map(|k| (0..3).map(move |a| (k, a)))
                .map(|(k, a)| (m.points[k][a] - truth.model.points[k][a]).abs())
                .fold(0.0, f64::max)
        };
        assert!(err(&r.model) < 0.05, "{}", err(&r.model));
        assert!(err(&n.model) > 1.0, "{}", err(&n.model));
        assert!(r.warnings.is_empty(), "{:?}", r.warnings);
        assert_eq!(r.sources[0].len(), pool.len());
        // Twice the longest stride: the fit at the range's edge, x scaled
        // by the stride ratio; a warning says how far outside.
        let longest = pool
            .iter()
            .map(|w| w.step_length_mm.unwrap() / w.leg_mm)
            .fold(0.0, f64::max);
        let far = Hypotheses {
            step_length_mm: 2.0 * longest * 850.0,
            ..h
        };
        let edge = Hypotheses {
            step_length_mm: longest * 850.0,
            ..h
        };
        let rf = interpolate(&pool, &far, Method::Regression).unwrap();
        let re = interpolate(&pool, &edge, Method::Regression).unwrap();
        for k in 0..4 {
            assert!((rf.model.points[k][0] - 2.0 * re.model.points[k][0]).abs() < 1e-6);
            assert!((rf.model.points[k][1] - re.model.points[k][1]).abs() < 1e-6);
        }
        assert!(
            rf.warnings.iter().any(|w| w.contains("outside")),
            "{:?}",
            rf.warnings
        );
    }
}
