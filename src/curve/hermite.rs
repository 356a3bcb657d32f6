//! Cubic Hermite segments and the closed loop of four of them through the
//! characteristic points P1→P2→P3→P4→P1, one tangent per point (C1 at the
//! joins in the segments' own parameter).

/// A point or vector in F, mm.
pub type P3 = [f64; 3];

/// The four Hermite basis functions at `u` (h00, h10, h01, h11): the
/// curve is `h00 P0 + h10 T0 + h01 P1 + h11 T1`.
pub fn basis(u: f64) -> [f64; 4] {
    let u2 = u * u;
    let u3 = u2 * u;
    [
        2.0 * u3 - 3.0 * u2 + 1.0,
        u3 - 2.0 * u2 + u,
        -2.0 * u3 + 3.0 * u2,
        u3 - u2,
    ]
}

/// The basis functions' first derivatives at `u`.
pub fn basis_d1(u: f64) -> [f64; 4] {
    let u2 = u * u;
    [
        6.0 * u2 - 6.0 * u,
        3.0 * u2 - 4.0 * u + 1.0,
        -6.0 * u2 + 6.0 * u,
        3.0 * u2 - 2.0 * u,
    ]
}

/// The basis functions' second derivatives at `u`.
pub fn basis_d2(u: f64) -> [f64; 4] {
    [
        12.0 * u - 6.0,
        6.0 * u - 4.0,
        -12.0 * u + 6.0,
        6.0 * u - 2.0,
    ]
}

fn combine(w: [f64; 4], p0: &P3, t0: &P3, p1: &P3, t1: &P3) -> P3 {
    std::array::from_fn(|a| w[0] * p0[a] + w[1] * t0[a] + w[2] * p1[a] + w[3] * t1[a])
}

/// The poulaine model: four characteristic points, their tangents, and
/// each segment's span of the loop's parameter. Segment `k` runs from
/// point `k` (u = 0) to point `k + 1 mod 4` (u = 1) over a span `s_k` of
/// the loop's parameter τ = τ_k + s_k u, so that one tangent per point
/// (dC/dτ) makes the loop C1 in τ even where the segments' spans differ.
/// The fit takes τ = t*, the cycle's normalised time: the spans are the
/// segments' shares of the cycle's duration, and the tangents the ankle's
/// velocity at P1..P4 in mm per cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HermiteLoop {
    /// P1..P4, mm.
    pub points: [P3; 4],
    /// The tangents at P1..P4, mm per unit of τ.
    pub tangents: [P3; 4],
    /// Each segment's span of τ (positive; they sum to 1 for t*).
    pub spans: [f64; 4],
}

impl HermiteLoop {
    fn ends(&self, segment: usize) -> (&P3, P3, &P3, P3) {
        let k = segment % 4;
        let n = (k + 1) % 4;
        let s = self.spans[k];
        (
            &self.points[k],
            self.tangents[k].map(|x| x * s),
            &self.points[n],
            self.tangents[n].map(|x| x * s),
        )
    }

    /// The point of segment `segment` at parameter `u` in [0, 1].
    pub fn point(&self, segment: usize, u: f64) -> P3 {
        let (p0, t0, p1, t1) = self.ends(segment);
        combine(basis(u), p0, &t0, p1, &t1)
    }

    /// The first derivative with respect to `u` (dC/dτ times the span).
    pub fn derivative(&self, segment: usize, u: f64) -> P3 {
        let (p0, t0, p1, t1) = self.ends(segment);
        combine(basis_d1(u), p0, &t0, p1, &t1)
    }

    /// The second derivative with respect to `u`.
    pub fn second_derivative(&self, segment: usize, u: f64) -> P3 {
        let (p0, t0, p1, t1) = self.ends(segment);
        combine(basis_d2(u), p0, &t0, p1, &t1)
    }

    /// The parameter in [0, 1] of the point of `segment` nearest `s`:
    /// Newton's method on (C(u) − s)·C'(u) = 0 from `u0` and from the
    /// nearest of 17 evenly spaced points (a cubic may have two local
    /// minima of the distance), the ends also tried.
    pub fn project(&self, segment: usize, s: &P3, u0: f64) -> f64 {
        let d2 = |u: f64| dist2(&self.point(segment, u), s);
        let coarse = (0..=16)
            .map(|i| i as f64 / 16.0)
            .min_by(|a, b| d2(*a).total_cmp(&d2(*b)))
            .unwrap_or(0.0);
        let mut best = (f64::INFINITY, u0);
        for start in [u0, coarse, 0.0, 1.0] {
            let u = self.newton(segment, s, start);
            let d = d2(u);
            if d < best.0 {
                best = (d, u);
            }
        }
        best.1
    }

    /// Newton's method alone from `u0` (a warm start: the parameter of
    /// the previous iteration), clamped to [0, 1]. The segment is taken in
    /// its power form C(u) = a0 + a1 u + a2 u² + a3 u³ once, so that each
    /// step's point and two derivatives cost a few multiplications (the
    /// fit calls this for every sample at every step; the same curve as
    /// the Hermite form to rounding).
    pub fn newton(&self, segment: usize, s: &P3, u0: f64) -> f64 {
        let (p0, t0, p1, t1) = self.ends(segment);
        // Per axis, the coefficients of C(u) - s.
        let a: [[f64; 4]; 3] = std::array::from_fn(|k| {
            [
                p0[k] - s[k],
                t0[k],
                3.0 * (p1[k] - p0[k]) - 2.0 * t0[k] - t1[k],
                2.0 * (p0[k] - p1[k]) + t0[k] + t1[k],
            ]
        });
        let mut u = u0.clamp(0.0, 1.0);
        for _ in 0..8 {
            // f = (C - s)·C', f' = C'·C' + (C - s)·C''.
            let (mut f, mut df) = (0.0, 0.0);
            for c in &a {
                let r = c[0] + u * (c[1] + u * (c[2] + u * c[3]));
                let d1 = c[1] + u * (2.0 * c[2] + 3.0 * u * c[3]);
                let dd = 2.0 * c[2] + 6.0 * u * c[3];
                f += r * d1;
                df += d1 * d1 + r * dd;
            }
            if df <= 0.0 || !df.is_finite() {
                break;
            }
            let next = (u - f / df).clamp(0.0, 1.0);
            let done = (next - u).abs() < 1e-12;
            u = next;
            if done {
                break;
            }
        }
        u
    }

    /// `n` points per segment (the segment's start included, its end
    /// left to the next), for drawing.
    pub fn polyline(&self, n: usize) -> Vec<P3> {
        let n = n.max(1);
        (0..4)
            .flat_map(|k| (0..n).map(move |i| (k, i as f64 / n as f64)))
            .map(|(k, u)| self.point(k, u))
            .collect()
    }
}

/// Squared distance.
pub fn dist2(a: &P3, b: &P3) -> f64 {
    (0..3).map(|i| (a[i] - b[i]).powi(2)).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_loop_interpolates_its_points_with_its_tangents() {
        let l = HermiteLoop {
            points: [
                [0.0, 0.0, 100.0],
                [300.0, 0.0, 0.0],
                [0.0, 0.0, -50.0],
                [-300.0, 0.0, 0.0],
            ],
            tangents: [
                [400.0, 0.0, 0.0],
                [0.0, 0.0, -200.0],
                [-400.0, 0.0, 0.0],
                [0.0, 0.0, 200.0],
            ],
            spans: [1.0; 4],
        };
        for k in 0..4 {
            assert_eq!(l.point(k, 0.0), l.points[k]);
            assert_eq!(l.point(k, 1.0), l.points[(k + 1) % 4]);
            assert_eq!(l.derivative(k, 0.0), l.tangents[k]);
            assert_eq!(l.derivative(k, 1.0), l.tangents[(k + 1) % 4]);
        }
        // A numerical derivative agrees with the analytic ones.
        let h = 1e-6;
        let (a, b) = (l.point(1, 0.4 + h), l.point(1, 0.4 - h));
        let d = l.derivative(1, 0.4);
        for i in 0..3 {
            assert!(((a[i] - b[i]) / (2.0 * h) - d[i]).abs() < 1e-4);
        }
        let (a, b) = (l.derivative(2, 0.3 + h), l.derivative(2, 0.3 - h));
        let dd = l.second_derivative(2, 0.3);
        for i in 0..3 {
            assert!(((a[i] - b[i]) / (2.0 * h) - dd[i]).abs() < 1e-3);
        }
        // Projection finds a point's own parameter.
        let s = l.point(3, 0.37);
        assert!((l.project(3, &s, 0.8) - 0.37).abs() < 1e-9);
        // Newton in the power form stops where the Hermite form says the
        // distance is stationary, from points off the curve too.
        for k in 0..4 {
            for &(u, off) in &[(0.2, 5.0), (0.5, -12.0), (0.83, 30.0)] {
                let c = l.point(k, u);
                let n = l.derivative(k, u);
                // Off the curve along a normal in the plane y = 0.
                let normal = [-n[2], 0.0, n[0]];
                let len = (normal[0] * normal[0] + normal[2] * normal[2]).sqrt();
                let s = [
                    c[0] + off * normal[0] / len,
                    c[1],
                    c[2] + off * normal[2] / len,
                ];
                let found = l.newton(k, &s, u + 0.05);
                assert!((found - u).abs() < 1e-6, "segment {k}: {found} vs {u}");
            }
        }
    }
}
