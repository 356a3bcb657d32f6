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
            for k in 0..4 {
                l.points[k][1] = -l.points[k][1];
                l.tangents[k][1] = -l.tangents[k][1];
            }
        }
        out.push(StoredWalk {
            walk: m.walk,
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
            v_star: m.v_star,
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
}

/// `--method nearest|knn` on the command line (written by hand: `Knn`
/// holds its k). `knn` parses as `Knn(4)`; the commands put their `--k`
/// (4 by default) in its place.
impl clap::ValueEnum for Method {
    fn value_variants<'a>() -> &'a [Self] {
        &[Method::Nearest, Method::Knn(4)]
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(clap::builder::PossibleValue::new(match self {
            Method::Nearest => "nearest",
            Method::Knn(_) => "knn",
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
    let leg = h.femur_mm + h.tibia_mm;
    let scale = |w: &StoredWalk| leg / w.leg_mm;
    let k = match method {
        Method::Nearest => 1,
        Method::Knn(k) => k.max(1),
    };
    let mut warnings = Vec::new();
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
    // Blend each axis of the scaled models.
    let blend = |sel: &[(usize, f64, f64)], axis: usize| {
        let mut pts = [0.0; 4];
        let mut tan = [0.0; 4];
        for &(i, w, _) in sel {
            let s = scale(walks[i]);
            for p in 0..4 {
                pts[p] += w * s * walks[i].model.points[p][axis];
                tan[p] += w * s * walks[i].model.tangents[p][axis];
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
    let depth_now = -pz[2];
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
        for k in 0..4 {
            p[k] *= f;
            t[k] *= f;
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
    Ok(Interpolated {
        model: HermiteLoop {
            points: std::array::from_fn(|k| [px[k], py[k], pz[k]]),
            tangents: std::array::from_fn(|k| [tx[k], ty[k], tz[k]]),
            spans,
        },
        sources: [named(&xs), named(&ys), named(&zs)],
        duration_s,
        warnings,
    })
}
