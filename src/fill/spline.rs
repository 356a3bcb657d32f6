//! Spline: a natural cubic spline through the measured samples on both
//! sides of the gap (up to [`NEIGHBOURS`] each side, contiguous with the
//! gap), evaluated inside it. For short gaps: it knows nothing of the
//! other markers, and its error grows quickly with the gap's length.

use super::Refusal;
use super::gaps::Gap;
use super::markers::Markers;

/// Measured samples used on each side of the gap.
pub const NEIGHBOURS: usize = 6;
/// Longest gap the spline fills, s: on gait data its error passes 10 mm
/// by 0.25 s (`poulaine bench fill`).
pub const MAX_SPLINE_S: f64 = 0.3;

/// Fills `gap` from its neighbours, or says why it cannot.
pub fn fill_spline(m: &Markers, gap: &Gap) -> Result<Vec<[f64; 3]>, Refusal> {
    if gap.is_edge(m.frames) {
        return Err(Refusal::Edge);
    }
    if gap.len() as f64 > MAX_SPLINE_S * m.rate {
        return Err(Refusal::TooLong {
            max_s: MAX_SPLINE_S,
        });
    }
    let mut knots: Vec<usize> = Vec::with_capacity(2 * NEIGHBOURS);
    let mut f = gap.first;
    while f > 0 && knots.len() < NEIGHBOURS && m.is_valid(f - 1, gap.marker) {
        f -= 1;
        knots.push(f);
    }
    let before = knots.len();
    knots.reverse();
    let mut f = gap.last + 1;
    while f < m.frames && knots.len() < before + NEIGHBOURS && m.is_valid(f, gap.marker) {
        knots.push(f);
        f += 1;
    }
    if before < 2 || knots.len() - before < 2 {
        return Err(Refusal::TooFewNeighbours);
    }
    let t: Vec<f64> = knots.iter().map(|&k| k as f64).collect();
    let mut out = vec![[0.0; 3]; gap.len()];
    for axis in 0..3 {
        let y: Vec<f64> = knots.iter().map(|&k| m.at(k, gap.marker)[axis]).collect();
        let second = natural_second_derivatives(&t, &y);
        for (o, frame) in out.iter_mut().zip(gap.range()) {
            o[axis] = evaluate(&t, &y, &second, frame as f64);
        }
    }
    Ok(out)
}

/// Second derivatives of the natural cubic spline through (t, y), by the
/// tridiagonal (Thomas) solve.
fn natural_second_derivatives(t: &[f64], y: &[f64]) -> Vec<f64> {
    let n = t.len();
    let mut m = vec![0.0; n];
    if n < 3 {
        return m;
    }
    let mut c = vec![0.0; n];
    let mut d = vec![0.0; n];
    for i in 1..n - 1 {
        let h0 = t[i] - t[i - 1];
        let h1 = t[i + 1] - t[i];
        let a = h0 / 6.0;
        let b = (h0 + h1) / 3.0;
        let cc = h1 / 6.0;
        let r = (y[i + 1] - y[i]) / h1 - (y[i] - y[i - 1]) / h0;
        let denom = b - a * c[i - 1];
        c[i] = cc / denom;
        d[i] = (r - a * d[i - 1]) / denom;
    }
    for i in (1..n - 1).rev() {
        m[i] = d[i] - c[i] * m[i + 1];
    }
    m
}

/// The spline at `x` (inside the knots' span).
fn evaluate(t: &[f64], y: &[f64], m: &[f64], x: f64) -> f64 {
    let i = t.windows(2).position(|w| x <= w[1]).unwrap_or(t.len() - 2);
    let h = t[i + 1] - t[i];
    let a = (t[i + 1] - x) / h;
    let b = (x - t[i]) / h;
    a * y[i] + b * y[i + 1] + ((a * a * a - a) * m[i] + (b * b * b - b) * m[i + 1]) * h * h / 6.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cubic_spline_reproduces_a_straight_line_and_a_smooth_curve() {
        // 1 marker, 40 frames: x linear, y a slow sine, z constant.
        let frames = 40;
        let xyz: Vec<[f64; 3]> = (0..frames)
            .map(|f| {
                let t = f as f64;
                [2.0 * t, 50.0 * (t / 15.0).sin(), 7.0]
            })
            .collect();
        let mut valid = vec![true; frames];
        for v in &mut valid[15..20] {
            *v = false;
        }
        let m = Markers {
            frames,
            count: 1,
            rate: 100.0,
            xyz: &xyz,
            valid: &valid,
            segments: &[],
        };
        let gap = Gap {
            marker: 0,
            first: 15,
            last: 19,
        };
        let out = fill_spline(&m, &gap).unwrap();
        for (k, o) in out.iter().enumerate() {
            let want = xyz[15 + k];
            assert!((o[0] - want[0]).abs() < 1e-9);
            assert!((o[1] - want[1]).abs() < 0.05, "{} {}", o[1], want[1]);
            assert!((o[2] - 7.0).abs() < 1e-12);
        }
        let edge = Gap {
            marker: 0,
            first: 0,
            last: 3,
        };
        assert!(matches!(fill_spline(&m, &edge), Err(Refusal::Edge)));
    }
}
