//! Timing the interpolated poulaine by the speed profile (paper §3.3):
//! the arc length travelled by t* is s*(t*) = ∫₀^t* v*, mapped onto the
//! curve's own arc length from P1, so that the ankle runs the loop at the
//! profile's speed whatever the loop's parametrisation.

use crate::curve::{HermiteLoop, chebyshev};

/// Points per segment of the arc-length table.
const TABLE: usize = 2000;

/// The loop's points at `frames` instants t* = i / frames of one cycle
/// (i = 0 .. frames − 1, P1 at t* = 0), timed by the speed profile of
/// Chebyshev `coefficients` on [0, 1]. The profile is normalised to
/// integrate to exactly 1, so the cycle ends where it began. A profile
/// that is negative somewhere is clamped to 0 there (the ankle does not
/// run back along its path).
pub fn timed_loop(model: &HermiteLoop, coefficients: &[f64], frames: usize) -> Vec<[f64; 3]> {
    let frames = frames.max(1);
    // Arc length of the loop, densely tabulated from P1.
    let mut table: Vec<(usize, f64, f64)> = Vec::with_capacity(4 * TABLE + 1);
    let mut s = 0.0;
    let mut prev = model.point(0, 0.0);
    table.push((0, 0.0, 0.0));
    for k in 0..4 {
        for j in 1..=TABLE {
            let u = j as f64 / TABLE as f64;
            let p = model.point(k, u);
            s += (0..3).map(|a| (p[a] - prev[a]).powi(2)).sum::<f64>().sqrt();
            table.push((k, u, s));
            prev = p;
        }
    }
    let length = s;
    // s*(t*) by the trapezoidal rule on a fine grid.
    let n = 20 * frames.max(50);
    let v: Vec<f64> = (0..=n)
        .map(|i| chebyshev::eval(coefficients, i as f64 / n as f64).max(0.0))
        .collect();
    let mut cum = vec![0.0; n + 1];
    for i in 1..=n {
        cum[i] = cum[i - 1] + (v[i - 1] + v[i]) / (2.0 * n as f64);
    }
    let total = cum[n];
    let mut out = Vec::with_capacity(frames);
    let mut at = 0;
    for f in 0..frames {
        let t = f as f64 / frames as f64;
        let x = t * n as f64;
        let i = (x.floor() as usize).min(n - 1);
        let star = if total > 0.0 {
            (cum[i] + (cum[i + 1] - cum[i]) * (x - i as f64)) / total
        } else {
            t
        };
        let target = star * length;
        while at + 1 < table.len() && table[at + 1].2 < target {
            at += 1;
        }
        let (k0, u0, s0) = table[at];
        let (k1, u1, s1) = table[(at + 1).min(table.len() - 1)];
        let w = if s1 > s0 {
            (target - s0) / (s1 - s0)
        } else {
            0.0
        };
        // Interpolate the parameter within one table step (same segment
        // or across a join).
        let p = if k0 == k1 {
            model.point(k0, u0 + w * (u1 - u0))
        } else {
            let a = model.point(k0, u0);
            let b = model.point(k1, u1);
            std::array::from_fn(|c| a[c] + w * (b[c] - a[c]))
        };
        out.push(p);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ellipse_loop() -> HermiteLoop {
        // A Hermite approximation of an ellipse of semi-axes 300 and 200
        // (tangent lengths π/2 × the semi-axes per quarter, in τ units).
        let q = std::f64::consts::FRAC_PI_2 / 0.25;
        HermiteLoop {
            points: [
                [0.0, 100.0, -600.0],
                [300.0, 100.0, -800.0],
                [0.0, 100.0, -1000.0],
                [-300.0, 100.0, -800.0],
            ],
            tangents: [
                [300.0 * q, 0.0, 0.0],
                [0.0, 0.0, -200.0 * q],
                [-300.0 * q, 0.0, 0.0],
                [0.0, 0.0, 200.0 * q],
            ],
            spans: [0.25; 4],
        }
    }

    fn dist(a: &[f64; 3], b: &[f64; 3]) -> f64 {
        (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt()
    }

    #[test]
    fn a_constant_profile_runs_at_constant_speed_and_a_profile_is_followed() {
        let l = ellipse_loop();
        let n = 200;
        let p = timed_loop(&l, &[1.0], n);
        assert_eq!(p.len(), n);
        assert!(dist(&p[0], &l.points[0]) < 1e-9);
        let steps: Vec<f64> = (0..n).map(|i| dist(&p[i], &p[(i + 1) % n])).collect();
        let mean = steps.iter().sum::<f64>() / n as f64;
        assert!(
            steps.iter().all(|s| (s - mean).abs() < 0.01 * mean),
            "{steps:?}"
        );
        // v*(t) = 1 + 0.5 cos(2πt), through its Chebyshev fit: the steps
        // follow it within 1 %.
        let g: Vec<f64> = (0..=100).map(|i| i as f64 / 100.0).collect();
        let y: Vec<f64> = g
            .iter()
            .map(|t| 1.0 + 0.5 * (2.0 * std::f64::consts::PI * t).cos())
            .collect();
        let c = chebyshev::fit(&g, &y, 20).unwrap();
        let p = timed_loop(&l, &c, n);
        let steps: Vec<f64> = (0..n).map(|i| dist(&p[i], &p[(i + 1) % n])).collect();
        let total: f64 = steps.iter().sum();
        for (i, s) in steps.iter().enumerate() {
            let t = (i as f64 + 0.5) / n as f64;
            let want = 1.0 + 0.5 * (2.0 * std::f64::consts::PI * t).cos();
            let got = s * n as f64 / total;
            assert!((got - want).abs() < 0.01, "frame {i}: {got} vs {want}");
        }
    }
}
