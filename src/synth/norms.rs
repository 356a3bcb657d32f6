//! Time-varying normative bands (the paper's Figure 11): per DOF a mean
//! curve over the gait cycle, from the side's foot strike, and a standard
//! deviation, as data in the species file. A synthesised walk is compared
//! frame by frame: the share of the cycle inside mean ± `band_sd` SD and
//! how far outside it goes.

use std::collections::BTreeMap;

use serde::Deserialize;

use super::ik::{DOF, DOF_NAMES, Q};
use super::species::FieldError;

/// The curve names: the pelvis's three DOF, then one per leg DOF (the
/// right leg uses the left's curve half a cycle later).
pub const CURVES: [&str; 7] = [
    "pelvis_tilt",
    "pelvis_obliquity",
    "pelvis_rotation",
    "hip_flexion",
    "hip_adduction",
    "hip_rotation",
    "knee_angle",
];

/// Normative curves of a species file.
#[derive(Clone, Debug, Deserialize)]
pub struct NormativeCurves {
    /// Where the values come from, and the conventions they are in.
    pub source: String,
    /// Per curve, key points [percent of the cycle from foot strike, mean
    /// in degrees], increasing in [0, 100); the curve is the periodic
    /// Catmull-Rom spline through them.
    pub mean_deg: BTreeMap<String, Vec<[f64; 2]>>,
    /// Per curve, the standard deviation between subjects, degrees.
    pub sd_deg: BTreeMap<String, f64>,
    /// The band's half-width in standard deviations.
    pub band_sd: f64,
}

/// How a walk's DOF compares with its band.
#[derive(Clone, Debug, PartialEq)]
pub struct CurveCheck {
    /// The DOF.
    pub dof: String,
    /// Share of the cycle's frames inside the band.
    pub inside_fraction: f64,
    /// RMS over the cycle of the distance outside the band, degrees.
    pub rms_outside_deg: f64,
    /// Largest distance outside the band, degrees.
    pub max_outside_deg: f64,
}

/// The curve of DOF `k` and the phase shift of its side, percent.
pub fn curve_of(k: usize) -> (&'static str, f64) {
    match k {
        0..=6 => (CURVES[k], 0.0),
        _ => (CURVES[k - 4], 50.0),
    }
}

impl NormativeCurves {
    /// Checks every curve is present with increasing key points in
    /// [0, 100) and a positive SD; the error names the field (its path in
    /// the species file).
    pub fn check(&self) -> Result<(), FieldError> {
        if !(self.band_sd.is_finite() && self.band_sd > 0.0) {
            return Err(FieldError::invalid(
                "normative_curves.band_sd",
                "must be a positive number",
            ));
        }
        for c in CURVES {
            let mean = format!("normative_curves.mean_deg.{c}");
            let pts = self
                .mean_deg
                .get(c)
                .ok_or_else(|| FieldError::missing("normative_curves.mean_deg", c))?;
            if pts.len() < 2 {
                return Err(FieldError::invalid(mean, "at least 2 points"));
            }
            for w in pts.windows(2) {
                if w[0][0].partial_cmp(&w[1][0]) != Some(std::cmp::Ordering::Less) {
                    return Err(FieldError::invalid(
                        mean,
                        format!(
                            "the percentages must increase ({} then {})",
                            w[0][0], w[1][0]
                        ),
                    ));
                }
            }
            if pts
                .iter()
                .any(|p| !(0.0..100.0).contains(&p[0]) || !p[1].is_finite())
            {
                return Err(FieldError::invalid(
                    mean,
                    "percentages in [0, 100), finite means",
                ));
            }
            let sd = self
                .sd_deg
                .get(c)
                .ok_or_else(|| FieldError::missing("normative_curves.sd_deg", c))?;
            if !(sd.is_finite() && *sd > 0.0) {
                return Err(FieldError::invalid(
                    format!("normative_curves.sd_deg.{c}"),
                    "must be positive",
                ));
            }
        }
        Ok(())
    }

    /// The mean of DOF `k` at `pct` percent of the cycle from the left
    /// foot strike, degrees.
    pub fn mean_at(&self, k: usize, pct: f64) -> f64 {
        let (name, shift) = curve_of(k);
        self.mean_deg
            .get(name)
            .map_or(f64::NAN, |p| periodic_spline(p, pct - shift))
    }

    /// The band [mean − band_sd·SD, mean + band_sd·SD] of DOF `k` at `pct`.
    pub fn band_at(&self, k: usize, pct: f64) -> [f64; 2] {
        let m = self.mean_at(k, pct);
        let h = self.band_sd * self.sd_deg.get(curve_of(k).0).copied().unwrap_or(f64::NAN);
        [m - h, m + h]
    }

    /// Each DOF of the cycle `angles` (frames 0 .. n − 1 used; the left
    /// foot strikes at frame `strike`) against its band.
    pub fn check_walk(&self, angles: &[Q], strike: usize) -> Vec<CurveCheck> {
        let n = angles.len().saturating_sub(1).max(1);
        (0..DOF)
            .map(|k| {
                let (mut inside, mut sq, mut worst) = (0usize, 0.0, 0.0f64);
                for (f, q) in angles.iter().take(n).enumerate() {
                    let pct = phase_percent(f, strike, n);
                    let [lo, hi] = self.band_at(k, pct);
                    let v = q[k].to_degrees();
                    let out = (lo - v).max(v - hi).max(0.0);
                    if out == 0.0 {
                        inside += 1;
                    }
                    sq += out * out;
                    worst = worst.max(out);
                }
                CurveCheck {
                    dof: DOF_NAMES[k].to_string(),
                    inside_fraction: inside as f64 / n as f64,
                    rms_outside_deg: (sq / n as f64).sqrt(),
                    max_outside_deg: worst,
                }
            })
            .collect()
    }
}

/// Percent of the cycle of `n` frames at frame `f`, from frame `strike`.
pub fn phase_percent(f: usize, strike: usize, n: usize) -> f64 {
    let n = n.max(1);
    100.0 * ((f + n - strike % n) % n) as f64 / n as f64
}

/// The periodic (period 100) Catmull-Rom spline through `points` at `x`.
fn periodic_spline(points: &[[f64; 2]], x: f64) -> f64 {
    let n = points.len();
    if n == 0 {
        return f64::NAN;
    }
    let x = x.rem_euclid(100.0);
    // The key point at or before x (wrapping to the last one).
    let i = points.iter().rposition(|p| p[0] <= x).unwrap_or(n - 1);
    let at = |j: isize| -> [f64; 2] {
        let m = n as isize;
        let w = j.rem_euclid(m) as usize;
        let laps = j.div_euclid(m) as f64;
        [points[w][0] + 100.0 * laps, points[w][1]]
    };
    let i = i as isize;
    // Unwrap so that p1.x <= x < p2.x.
    let (p0, mut p1, mut p2, mut p3) = (at(i - 1), at(i), at(i + 1), at(i + 2));
    let mut p0 = p0;
    if x < p1[0] {
        for p in [&mut p0, &mut p1, &mut p2, &mut p3] {
            p[0] -= 100.0;
        }
    }
    let h = p2[0] - p1[0];
    let t = (x - p1[0]) / h;
    // Tangents (per unit x) by central differences of the neighbours.
    let m1 = (p2[1] - p0[1]) / (p2[0] - p0[0]) * h;
    let m2 = (p3[1] - p1[1]) / (p3[0] - p1[0]) * h;
    let (t2, t3) = (t * t, t * t * t);
    (2.0 * t3 - 3.0 * t2 + 1.0) * p1[1]
        + (t3 - 2.0 * t2 + t) * m1
        + (-2.0 * t3 + 3.0 * t2) * p2[1]
        + (t3 - t2) * m2
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_spline_passes_through_its_points_and_is_periodic() {
        let p = [[0.0, 5.0], [12.0, 18.0], [40.0, 5.0], [73.0, 62.0]];
        for q in &p {
            assert!((periodic_spline(&p, q[0]) - q[1]).abs() < 1e-12);
        }
        for x in [0.5, 30.0, 80.0, 99.9] {
            let a = periodic_spline(&p, x);
            assert!((a - periodic_spline(&p, x + 100.0)).abs() < 1e-9);
            assert!((a - periodic_spline(&p, x - 100.0)).abs() < 1e-9);
        }
        // Continuous across the wrap, between the last point and 100.
        let (a, b) = (periodic_spline(&p, 99.999_999), periodic_spline(&p, 0.0));
        assert!((a - b).abs() < 1e-4, "{a} {b}");
        assert_eq!(phase_percent(10, 10, 100), 0.0);
        assert_eq!(phase_percent(5, 10, 100), 95.0);
    }
}
