//! The posture prior (issue 19, part 4): what the ankles leave open to
//! the inverse kinematics (pelvis tilt, which moves neither hip centre;
//! obliquity against the knee; each leg's swivel about its hip–ankle
//! line) taken from the database's walks instead of one constant rest
//! posture.
//!
//! Each stored walk carries the joint angles its markers give
//! (`gait::angles`, in `poulaines`' `*_deg` columns). The prior of a
//! synthesis is a time-varying rest posture θ_r(t*) predicted from the
//! walks the synthesis draws on: with the regression, every walk's curve
//! regressed sample by sample on the same dimensionless hypotheses as the
//! poulaine; with the nearest walk per axis or knn, the weighted mean of
//! the interpolation's sources' curves. f3 then draws each frame towards
//! θ_r at its instant instead of towards the species' rest posture.
//!
//! `--prior rest` keeps the paper's constant rest posture, and stays the
//! default for a fossil template: no captured motion of such a skeleton
//! exists, which is the paper's own objection to priors from data.

use std::collections::HashMap;

use crate::db::{Db, DbError, read_table};
use crate::gait::angles::{ChainAngles, mirrored};
use crate::tables::rows::PoulaineRow;

use super::ik::{Model, Q};
use super::interpolate::{Hypotheses, Interpolated, Method, StoredWalk};

/// Samples of a stored walk's angle curve over its cycle, at t* = i /
/// [`SAMPLES`] from its P1.
pub const SAMPLES: usize = 100;

/// Where f3's rest posture comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Prior {
    /// θ_r(t*) predicted from the database's walks' measured angles.
    #[value(help = None::<&str>)]
    Database,
    /// The species' constant rest posture (the paper's).
    #[value(help = None::<&str>)]
    Rest,
}

impl Prior {
    /// "database" or "rest", as `--prior` spells it.
    pub fn name(self) -> &'static str {
        match self {
            Prior::Database => "database",
            Prior::Rest => "rest",
        }
    }

    /// The default for a species: the database's walks for humans (the
    /// walks are human captures), the constant rest posture for any other
    /// skeleton.
    pub fn default_for(species: &str) -> Prior {
        if species == "human" {
            Prior::Database
        } else {
            Prior::Rest
        }
    }
}

/// A walk's joint angles over its cycle, radians, [`SAMPLES`] samples
/// from its P1, the walk's leg as the chain's left (a right leg's cycle
/// mirrored, [`mirrored`]).
pub type AngleCurve = Vec<ChainAngles>;

/// The angle curves of `walks` from the `poulaines` table of `db`'s
/// version `version` (default current): walks whose every sample has its
/// angles, the others left out (no lateral knee marker, or a version
/// written before the angles were stored).
pub fn load_angle_curves(
    db: &Db,
    version: Option<u32>,
    walks: &[StoredWalk],
) -> Result<HashMap<String, AngleCurve>, DbError> {
    let v = match version {
        Some(v) => v,
        None => db.current()?,
    };
    let m = db.manifest(v)?;
    let table = read_table(db, &m, "poulaines")?;
    let rows = PoulaineRow::decode(&table).map_err(|e| DbError::Table {
        db: db.root.display().to_string(),
        version: v,
        table: "poulaines".into(),
        message: e.to_string(),
    })?;
    let mut samples: HashMap<String, Vec<(i64, Option<ChainAngles>)>> = HashMap::new();
    for r in &rows {
        samples
            .entry(r.walk_id())
            .or_default()
            .push((r.sample, r.angles_deg().map(|a| a.map(f64::to_radians))));
    }
    let mut out = HashMap::new();
    for w in walks {
        let Some(s) = samples.get_mut(&w.walk) else {
            continue;
        };
        s.sort_by_key(|x| x.0);
        let Some(frames) = s.iter().map(|x| x.1).collect::<Option<Vec<_>>>() else {
            continue;
        };
        let p1 = w.frames.1[0] - w.frames.0;
        if let Some(c) = curve_from_p1(&frames, p1, w.side == "R") {
            out.insert(w.walk.clone(), c);
        }
    }
    Ok(out)
}

/// The [`AngleCurve`] of a cycle's per-frame angles `frames` whose P1 is
/// frame `p1` of them: resampled at t* = i / [`SAMPLES`] from P1 round
/// the cycle (linearly between frames, the last frame followed by the
/// first), mirrored when the cycle is a right leg's. None for fewer than
/// two frames or a P1 outside them.
pub fn curve_from_p1(frames: &[ChainAngles], p1: i64, right: bool) -> Option<AngleCurve> {
    let n = frames.len();
    let p1 = usize::try_from(p1).ok().filter(|&p| p < n && n >= 2)?;
    Some(
        (0..SAMPLES)
            .map(|i| {
                let u = p1 as f64 + i as f64 * n as f64 / SAMPLES as f64;
                let k = u.floor() as usize;
                let f = u - k as f64;
                let (a, b) = (&frames[k % n], &frames[(k + 1) % n]);
                let v: ChainAngles = std::array::from_fn(|d| a[d] + f * (b[d] - a[d]));
                if right { mirrored(&v) } else { v }
            })
            .collect(),
    )
}

/// The ridge of the prior's regression, on standardised features (the
/// poulaine's).
const PRIOR_RIDGE: f64 = 1e-3;

/// θ_r over the cycle for the walk of hypotheses `h`, from the walks
/// `pool` with their `curves`: by `method` as the poulaine was
/// (`interp`, its sources and weights). None when no walk the synthesis
/// draws on has a curve.
pub fn predict_prior(
    pool: &[&StoredWalk],
    curves: &HashMap<String, AngleCurve>,
    h: &Hypotheses,
    interp: &Interpolated,
    method: Method,
) -> Option<AngleCurve> {
    match method {
        Method::Regression => {
            let (x, y): (Vec<Vec<f64>>, Vec<Vec<f64>>) = pool
                .iter()
                .filter_map(|w| {
                    let c = curves.get(&w.walk)?;
                    let f = super::interpolate::walk_features(w, &h.posture)?;
                    Some((f, c.iter().flatten().copied().collect()))
                })
                .unzip();
            let fit = crate::regression::LinearModel::fit(&x, &y, None, PRIOR_RIDGE)?;
            let asked = super::interpolate::hypotheses_features(h);
            let p = fit.predict(&crate::regression::clamp_to_range(&x, &asked));
            Some(
                (0..SAMPLES)
                    .map(|i| std::array::from_fn(|d| p[11 * i + d]))
                    .collect(),
            )
        }
        Method::Nearest | Method::Knn(_) => {
            // Every source of the three axes, its weight a third of its
            // axis's.
            let mut sum: AngleCurve = vec![[0.0; 11]; SAMPLES];
            let mut total = 0.0;
            for (walk, weight) in interp.sources.iter().flatten() {
                let Some(c) = curves.get(walk) else {
                    continue;
                };
                for (s, v) in sum.iter_mut().zip(c) {
                    for d in 0..11 {
                        s[d] += weight * v[d];
                    }
                }
                total += weight;
            }
            (total > 0.0).then(|| sum.into_iter().map(|s| s.map(|v| v / total)).collect())
        }
    }
}

/// Harmonics of the cycle the prior keeps: a walk's joint angles are
/// smooth and periodic, and what lies above is the markers' noise and the
/// resampling's kinks, which f3 would hand to the walk as jerk (C1 goes
/// as the cube of a harmonic's frequency).
pub const PRIOR_HARMONICS: usize = 6;

/// The rest posture of each of a cycle's `frames` frames from `curve`
/// (its samples taken as one period), within `model`'s limits: the
/// curve's Fourier series up to [`PRIOR_HARMONICS`] evaluated at frame i's
/// t* = i / frames, so that the posture f3 draws towards is smooth.
pub fn rest_path(curve: &AngleCurve, model: &Model, frames: usize) -> Vec<Q> {
    let m = curve.len();
    if m == 0 {
        return vec![model.rest; frames];
    }
    let tau = std::f64::consts::TAU;
    let harmonics = PRIOR_HARMONICS.min((m - 1) / 2);
    // Per DOF: the mean, then (cos, sin) coefficients of each harmonic.
    let mut coef = vec![[[0.0f64; 2]; 11]; harmonics + 1];
    for (j, v) in curve.iter().enumerate() {
        for (h, c) in coef.iter_mut().enumerate() {
            let (sn, cs) = (tau * (h * j) as f64 / m as f64).sin_cos();
            for (cd, vd) in c.iter_mut().zip(v) {
                cd[0] += vd * cs;
                cd[1] += vd * sn;
            }
        }
    }
    for (h, c) in coef.iter_mut().enumerate() {
        let scale = if h == 0 { 1.0 } else { 2.0 } / m as f64;
        for d in c.iter_mut() {
            d[0] *= scale;
            d[1] *= scale;
        }
    }
    (0..frames)
        .map(|i| {
            let t = i as f64 / frames.max(1) as f64;
            let mut q = Q::zeros();
            for (h, c) in coef.iter().enumerate() {
                let (sn, cs) = (tau * h as f64 * t).sin_cos();
                for d in 0..11 {
                    q[d] += c[d][0] * cs + c[d][1] * sn;
                }
            }
            q.sup(&model.lower).inf(&model.upper)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_curve_starts_at_p1_and_a_right_leg_is_mirrored() {
        // Frame j's angles: j in every entry but obliquity, −j there.
        let frames: Vec<ChainAngles> = (0..50)
            .map(|j| {
                let mut a = [j as f64; 11];
                a[1] = -(j as f64);
                a[7] = 100.0 + j as f64;
                a
            })
            .collect();
        let c = curve_from_p1(&frames, 10, false).unwrap();
        assert_eq!(c.len(), SAMPLES);
        assert_eq!(c[0][0], 10.0);
        // Halfway between frames 10 and 11 at the second sample (50
        // frames over 100 samples).
        assert!((c[1][0] - 10.5).abs() < 1e-12);
        // Round the cycle: sample 80 is at frame 10 + 40 = 50 ≡ 0.
        assert!((c[80][0] - 0.0).abs() < 1e-12);
        let r = curve_from_p1(&frames, 10, true).unwrap();
        assert_eq!(r[0][1], 10.0, "obliquity negated");
        assert_eq!(r[0][3], 110.0, "the right leg is the chain's left");
        assert!(curve_from_p1(&frames, 50, false).is_none());
        assert!(curve_from_p1(&frames, -1, false).is_none());
        // A curve made of the kept harmonics comes back at any frame
        // count; a harmonic above them is dropped; within the limits.
        let m = Model::human(450.0, 430.0, 170.0, 70.0);
        let tau = std::f64::consts::TAU;
        let low = |t: f64, d: usize| {
            0.1 + 0.05 * (tau * t).sin() + 0.02 * (tau * 6.0 * t + d as f64).cos()
        };
        let curve: AngleCurve = (0..SAMPLES)
            .map(|i| {
                let t = i as f64 / SAMPLES as f64;
                std::array::from_fn(|d| low(t, d) + 0.03 * (tau * 9.0 * t).sin())
            })
            .collect();
        for frames in [37, 100, 160] {
            let path = rest_path(&curve, &m, frames);
            assert_eq!(path.len(), frames);
            for (i, q) in path.iter().enumerate() {
                for d in 0..11 {
                    let want = low(i as f64 / frames as f64, d).clamp(m.lower[d], m.upper[d]);
                    assert!(
                        (q[d] - want).abs() < 1e-9,
                        "{frames} {i} {d}: {} {want}",
                        q[d]
                    );
                }
            }
        }
    }
}
