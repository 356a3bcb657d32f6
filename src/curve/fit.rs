//! Fitting the four-segment Hermite loop to a captured poulaine.
//!
//! The points P1..P4 are samples of the cycle, so the curve goes through
//! them; only the four tangents are unknown. For fixed sample parameters
//! the curve is linear in the tangents, so [`fit_coons`] alternates a
//! linear least-squares solve of the tangents with a re-projection of
//! every sample onto its segment (parameter correction), until the RMS
//! distance stops falling. [`fit_coons_by_search`] is the paper's scheme,
//! a direct search of the tangents, kept as the reference the first must
//! match or beat.

use nalgebra::{Matrix4, Matrix4x3, SMatrix, SVector};

use super::hermite::{HermiteLoop, P3, basis, dist2};

/// A fitted poulaine model.
#[derive(Clone, Debug)]
pub struct CoonsFit {
    /// The model.
    pub model: HermiteLoop,
    /// RMS distance of the samples to the curve, mm.
    pub rms_mm: f64,
    /// Largest distance of a sample to the curve, mm.
    pub max_mm: f64,
    /// Iterations run (solves for [`fit_coons`], objective evaluations
    /// for [`fit_coons_by_search`]).
    pub iterations: usize,
    /// Per sample: its segment (0..4, segment k from P(k+1) to P(k+2))
    /// and its parameter on it.
    pub params: Vec<(usize, f64)>,
}

/// Why a cycle cannot be fitted.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FitError {
    /// Too few samples, or a characteristic point out of range.
    #[error("{0}")]
    Samples(String),
    /// P1..P4 are not met in that order along the cycle.
    #[error("the characteristic points are not in the order P1, P2, P3, P4 along the cycle")]
    Order,
}

/// The samples of the loop, split by segment: for segment k, the sample
/// indices from P(k) to P(k+1) inclusive.
struct Layout {
    n: usize,
    idx: [usize; 4],
    lengths: [usize; 4],
}

impl Layout {
    fn new(samples: &[P3], idx: [usize; 4]) -> Result<Layout, FitError> {
        let n = samples.len();
        if n < 8 {
            return Err(FitError::Samples(format!(
                "{n} samples; a cycle needs at least 8"
            )));
        }
        if let Some(&i) = idx.iter().find(|&&i| i >= n) {
            return Err(FitError::Samples(format!(
                "characteristic point at sample {i} of {n}"
            )));
        }
        if samples.iter().flatten().any(|v| !v.is_finite()) {
            return Err(FitError::Samples("a sample is not a number".into()));
        }
        let lengths: [usize; 4] = std::array::from_fn(|k| (idx[(k + 1) % 4] + n - idx[k]) % n);
        if lengths.contains(&0) || lengths.iter().sum::<usize>() != n {
            return Err(FitError::Order);
        }
        Ok(Layout { n, idx, lengths })
    }

    /// (segment, position in segment, sample index) of every sample,
    /// each once: the start of a segment belongs to it, its end to the
    /// next.
    fn samples(&self) -> impl Iterator<Item = (usize, usize, usize)> + '_ {
        (0..4).flat_map(move |k| {
            (0..self.lengths[k]).map(move |j| (k, j, (self.idx[k] + j) % self.n))
        })
    }

    /// Each segment's share of the cycle's samples (its duration).
    fn spans(&self) -> [f64; 4] {
        self.lengths.map(|m| m as f64 / self.n as f64)
    }

    /// Time-uniform parameters of every sample (u = j / m on a segment
    /// of m steps).
    fn time_parameters(&self) -> Vec<(usize, f64)> {
        let mut params = vec![(0, 0.0); self.n];
        for (k, j, i) in self.samples() {
            params[i] = (k, j as f64 / self.lengths[k] as f64);
        }
        params
    }

    /// Chord-length parameters of every sample.
    fn chord_parameters(&self, samples: &[P3]) -> Vec<(usize, f64)> {
        let mut params = vec![(0, 0.0); self.n];
        for k in 0..4 {
            let m = self.lengths[k];
            let at = |j: usize| samples[(self.idx[k] + j) % self.n];
            let mut cum = vec![0.0; m + 1];
            for j in 1..=m {
                cum[j] = cum[j - 1] + dist2(&at(j), &at(j - 1)).sqrt();
            }
            let total = cum[m].max(f64::MIN_POSITIVE);
            for j in 0..m {
                params[(self.idx[k] + j) % self.n] = (k, cum[j] / total);
            }
        }
        params
    }
}

fn points_of(samples: &[P3], idx: [usize; 4]) -> [P3; 4] {
    idx.map(|i| samples[i])
}

/// The tangents minimising the squared distances of the samples to the
/// curve at their current parameters.
fn solve_tangents(
    samples: &[P3],
    points: &[P3; 4],
    spans: &[f64; 4],
    params: &[(usize, f64)],
) -> Option<[P3; 4]> {
    let mut m = Matrix4::<f64>::zeros();
    let mut rhs = Matrix4x3::<f64>::zeros();
    for (s, &(k, u)) in samples.iter().zip(params) {
        let next = (k + 1) % 4;
        let w = basis(u);
        let (a, b) = (w[1] * spans[k], w[3] * spans[k]);
        m[(k, k)] += a * a;
        m[(k, next)] += a * b;
        m[(next, k)] += a * b;
        m[(next, next)] += b * b;
        for ax in 0..3 {
            let r = s[ax] - w[0] * points[k][ax] - w[2] * points[next][ax];
            rhs[(k, ax)] += a * r;
            rhs[(next, ax)] += b * r;
        }
    }
    // A segment without interior samples leaves its tangents free: a
    // tiny ridge keeps the solve defined without moving the others.
    let ridge = 1e-12 * (m.trace() + 1.0);
    for i in 0..4 {
        m[(i, i)] += ridge;
    }
    let t = m.cholesky()?.solve(&rhs);
    Some(std::array::from_fn(|k| [t[(k, 0)], t[(k, 1)], t[(k, 2)]]))
}

/// Projects every sample onto its segment, from its current parameter;
/// returns the RMS and max distances.
fn project_all(model: &HermiteLoop, samples: &[P3], params: &mut [(usize, f64)]) -> (f64, f64) {
    let (mut sum, mut max) = (0.0f64, 0.0f64);
    for (s, p) in samples.iter().zip(params.iter_mut()) {
        if p.1 > 0.0 {
            p.1 = model.project(p.0, s, p.1);
        }
        let d = dist2(&model.point(p.0, p.1), s);
        sum += d;
        max = max.max(d);
    }
    ((sum / samples.len() as f64).sqrt(), max.sqrt())
}

/// The Gauss–Newton step of the tangents for the distances measured
/// across the curve: with every sample at its nearest point, the
/// residual's component along the curve is zero to first order, so the
/// parameters drop out and the step is a 12-unknown linear least-squares
/// solve (the "tangent distance" step of curve fitting).
fn tangent_distance_step(
    model: &HermiteLoop,
    samples: &[P3],
    params: &[(usize, f64)],
) -> Option<[P3; 4]> {
    let mut h = SMatrix::<f64, 12, 12>::zeros();
    let mut g = SVector::<f64, 12>::zeros();
    for (s, &(k, u)) in samples.iter().zip(params) {
        let w = basis(u).map(|x| x * model.spans[k]);
        if w[1] == 0.0 && w[3] == 0.0 {
            continue;
        }
        let c = model.point(k, u);
        let r: [f64; 3] = std::array::from_fn(|a| c[a] - s[a]);
        let d = model.derivative(k, u);
        let dd: f64 = d.iter().map(|x| x * x).sum();
        // The projector across the curve (identity at a clamped end).
        let interior = u > 0.0 && u < 1.0 && dd > 0.0;
        let proj = |a: usize, b: usize| {
            let id = if a == b { 1.0 } else { 0.0 };
            if interior { id - d[a] * d[b] / dd } else { id }
        };
        let next = (k + 1) % 4;
        // J (3×12): proj · [w1 I at T_k, w3 I at T_next].
        let mut j = SMatrix::<f64, 3, 12>::zeros();
        for a in 0..3 {
            for b in 0..3 {
                j[(a, 3 * k + b)] += proj(a, b) * w[1];
                j[(a, 3 * next + b)] += proj(a, b) * w[3];
            }
        }
        let rv = nalgebra::Vector3::new(r[0], r[1], r[2]);
        h += j.transpose() * j;
        g += j.transpose() * rv;
    }
    let ridge = 1e-9 * (h.trace() / 12.0 + 1e-9);
    for i in 0..12 {
        h[(i, i)] += ridge;
    }
    let step = h.cholesky()?.solve(&g);
    Some(std::array::from_fn(|k| {
        std::array::from_fn(|a| model.tangents[k][a] - step[3 * k + a])
    }))
}

/// Refines the tangents from the sample parameters `params`: a
/// point-distance least-squares solve, then Gauss–Newton steps across
/// the curve (halved up to three times when a full one does not lower
/// the RMS), each followed by the re-projection of every sample.
fn refine(
    samples: &[P3],
    points: [P3; 4],
    spans: [f64; 4],
    mut params: Vec<(usize, f64)>,
) -> Option<CoonsFit> {
    const MAX_ITERATIONS: usize = 100;
    let tangents = solve_tangents(samples, &points, &spans, &params)?;
    let mut model = HermiteLoop {
        points,
        tangents,
        spans,
    };
    let (rms, max) = project_all(&model, samples, &mut params);
    let mut best = CoonsFit {
        model,
        rms_mm: rms,
        max_mm: max,
        iterations: 1,
        params: params.clone(),
    };
    for it in 2..=MAX_ITERATIONS {
        let Some(full) = tangent_distance_step(&model, samples, &params) else {
            break;
        };
        let mut accepted = None;
        for halving in 0..4 {
            let f = 0.5f64.powi(halving);
            let tangents: [P3; 4] = std::array::from_fn(|k| {
                std::array::from_fn(|a| {
                    model.tangents[k][a] + f * (full[k][a] - model.tangents[k][a])
                })
            });
            let trial = HermiteLoop {
                points,
                tangents,
                spans,
            };
            let mut trial_params = params.clone();
            let (rms, max) = project_all(&trial, samples, &mut trial_params);
            if rms < best.rms_mm * (1.0 - 1e-9) {
                accepted = Some((trial, trial_params, rms, max));
                break;
            }
        }
        let Some((trial, trial_params, rms, max)) = accepted else {
            break;
        };
        (model, params) = (trial, trial_params);
        best = CoonsFit {
            model,
            rms_mm: rms,
            max_mm: max,
            iterations: it,
            params: params.clone(),
        };
        if rms < 1e-9 {
            break;
        }
    }
    Some(best)
}

/// Fits the loop through the samples `idx` (P1..P4, in this order along
/// the cycle) to `samples` (one cycle, in time order, closing on itself).
/// Each iteration solves the tangents by linear least squares (the point
/// distances first, then the distances across the curve) and re-projects
/// every sample onto its segment (parameter correction), until the RMS
/// distance falls by less than a billionth. The distance has local
/// minima, so the fit starts three times, from time-uniform and
/// chord-length parameters and from the samples' projections onto the
/// Catmull–Rom loop, and keeps the best; `iterations` counts all runs.
pub fn fit_coons(samples: &[P3], idx: [usize; 4]) -> Result<CoonsFit, FitError> {
    let layout = Layout::new(samples, idx)?;
    let points = points_of(samples, idx);
    let spans = layout.spans();
    let mut best: Option<CoonsFit> = None;
    let mut iterations = 0;
    // The third start: the samples projected onto the Catmull–Rom loop
    // (the paper's search starts there).
    let catmull_rom = HermiteLoop {
        points,
        tangents: catmull_rom_tangents(&points, &spans),
        spans,
    };
    let mut projected = layout.time_parameters();
    project_all(&catmull_rom, samples, &mut projected);
    for params in [
        layout.time_parameters(),
        layout.chord_parameters(samples),
        projected,
    ] {
        if let Some(f) = refine(samples, points, spans, params) {
            iterations += f.iterations;
            if best.as_ref().is_none_or(|b| f.rms_mm < b.rms_mm) {
                best = Some(f);
            }
        }
    }
    let mut best = best.ok_or_else(|| {
        FitError::Samples("the tangents' least-squares system is singular".into())
    })?;
    best.iterations = iterations;
    Ok(best)
}

/// Tangents from the neighbouring points: (P(k+1) − P(k−1)) over the
/// two spans.
fn catmull_rom_tangents(points: &[P3; 4], spans: &[f64; 4]) -> [P3; 4] {
    std::array::from_fn(|k| {
        let (a, b) = (points[(k + 3) % 4], points[(k + 1) % 4]);
        let span = spans[(k + 3) % 4] + spans[k];
        std::array::from_fn(|ax| (b[ax] - a[ax]) / span)
    })
}

/// The paper's scheme: a direct (compass) search of the twelve tangent
/// components minimising the RMS distance of the samples to the curve,
/// each sample projected onto its segment; from Catmull–Rom tangents,
/// the step halved when no move helps, down to 1 µm or `max_evaluations`.
pub fn fit_coons_by_search(
    samples: &[P3],
    idx: [usize; 4],
    max_evaluations: usize,
) -> Result<CoonsFit, FitError> {
    let layout = Layout::new(samples, idx)?;
    let points = points_of(samples, idx);
    let mut params = layout.chord_parameters(samples);
    let spans = layout.spans();
    let mut tangents = catmull_rom_tangents(&points, &spans);
    let chord: f64 = (0..4)
        .map(|k| dist2(&points[k], &points[(k + 1) % 4]).sqrt())
        .sum::<f64>()
        / 4.0;
    let evaluate = |t: &[P3; 4], params: &[(usize, f64)]| {
        let model = HermiteLoop {
            points,
            tangents: *t,
            spans,
        };
        let mut trial = params.to_vec();
        let (rms, max) = project_all(&model, samples, &mut trial);
        (rms, max, trial)
    };
    let (mut rms, mut max, p) = evaluate(&tangents, &params);
    params = p;
    let mut evaluations = 1;
    let mut step = chord;
    while step > 1e-3 && evaluations < max_evaluations {
        let mut moved = false;
        for c in 0..12 {
            for sign in [1.0, -1.0] {
                let mut t = tangents;
                t[c / 3][c % 3] += sign * step;
                let (r, m, p) = evaluate(&t, &params);
                evaluations += 1;
                if r < rms {
                    (tangents, rms, max, params, moved) = (t, r, m, p, true);
                    break;
                }
            }
        }
        if !moved {
            step /= 2.0;
        }
    }
    Ok(CoonsFit {
        model: HermiteLoop {
            points,
            tangents,
            spans,
        },
        rms_mm: rms,
        max_mm: max,
        iterations: evaluations,
        params,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A poulaine-like loop whose segments span the shares of
    /// `per_segment` samples.
    fn loop_(per_segment: [usize; 4]) -> HermiteLoop {
        let n: usize = per_segment.iter().sum();
        let spans = per_segment.map(|m| m as f64 / n as f64);
        HermiteLoop {
            points: [
                [-50.0, 90.0, -700.0],
                [380.0, 95.0, -840.0],
                [0.0, 100.0, -880.0],
                [-320.0, 95.0, -860.0],
            ],
            tangents: [
                [650.0, 5.0, -120.0],
                [-60.0, 4.0, -130.0],
                [-420.0, -3.0, 5.0],
                [40.0, -2.0, 330.0],
            ]
            .map(|t| t.map(|x| 4.0 * x)),
            spans,
        }
    }

    /// Samples of `l` at uneven parameters (a speed that varies along
    /// each segment, as a walk's does), and the indices of P1..P4.
    fn sample(l: &HermiteLoop, per_segment: [usize; 4], start: usize) -> (Vec<P3>, [usize; 4]) {
        let mut s = Vec::new();
        let mut idx = [0; 4];
        for k in 0..4 {
            idx[k] = s.len();
            let m = per_segment[k];
            for j in 0..m {
                let v = j as f64 / m as f64;
                let u = v + 0.15 * (std::f64::consts::PI * v).sin() * (1.0 - v);
                s.push(l.point(k, u));
            }
        }
        // Start the cycle elsewhere than at P1, as a foot strike does.
        let n = s.len();
        s.rotate_left(start);
        (s, idx.map(|i| (i + n - start) % n))
    }

    #[test]
    fn a_hermite_loop_is_recovered_exactly() {
        let l = loop_([30, 25, 35, 30]);
        let (s, idx) = sample(&l, [30, 25, 35, 30], 37);
        let f = fit_coons(&s, idx).unwrap();
        eprintln!("exact: {} mm in {} iterations", f.rms_mm, f.iterations);
        assert!(f.rms_mm < 0.01 && f.max_mm < 0.05, "{f:?}");
        for k in 0..4 {
            for a in 0..3 {
                assert!(
                    (f.model.tangents[k][a] - l.tangents[k][a]).abs() < 4.0,
                    "{f:?}"
                );
            }
        }
    }

    #[test]
    fn least_squares_beats_the_papers_search() {
        // A loop that is not a Hermite curve: a perturbed one.
        let l = loop_([30, 25, 35, 30]);
        let (mut s, idx) = sample(&l, [30, 25, 35, 30], 11);
        for (i, p) in s.iter_mut().enumerate() {
            p[2] += 4.0 * (i as f64 * 0.37).sin();
            p[0] += 3.0 * (i as f64 * 0.21).cos();
        }
        for &i in &idx {
            // The characteristic points stay samples.
            let _ = s[i];
        }
        let a = fit_coons(&s, idx).unwrap();
        let b = fit_coons_by_search(&s, idx, 20_000).unwrap();
        eprintln!(
            "lsq {} mm in {} iterations, search {} mm in {} evaluations",
            a.rms_mm, a.iterations, b.rms_mm, b.iterations
        );
        assert!(a.rms_mm <= b.rms_mm * 1.001, "{} {}", a.rms_mm, b.rms_mm);
        assert!(a.rms_mm > 1.0, "the perturbation is not a Hermite loop");
    }

    #[test]
    fn out_of_order_points_are_refused() {
        let (s, idx) = sample(&loop_([10; 4]), [10, 10, 10, 10], 0);
        assert_eq!(
            fit_coons(&s, [idx[0], idx[2], idx[1], idx[3]]).unwrap_err(),
            FitError::Order
        );
        assert!(fit_coons(&s[..5], [0, 1, 2, 3]).is_err());
        assert!(fit_coons(&s, [0, 1, 2, 99]).is_err());
    }
}
