//! The dimensionless speed profile (paper §3.3, DESIGN.md "speed
//! profile"): every cycle from P1, t* = t / T and v* = v T / S (S the
//! cycle's path length, so that v* integrates to 1 over [0, 1]),
//! resampled on one grid, averaged, and fitted by a degree-20 polynomial
//! in a Chebyshev basis. Also the paper's proposed next step: one profile
//! per Coons segment, P(k) to P(k+1), each normalised by the segment's own
//! duration and path length.

use crate::curve::chebyshev;

/// A point in F, mm.
pub type P3 = [f64; 3];

/// Points of the t* grid on [0, 1], both ends included.
pub const GRID: usize = 101;

/// The degree of the paper's polynomial.
pub const DEGREE: usize = 20;

/// The t* grid.
pub fn grid() -> Vec<f64> {
    (0..GRID).map(|j| j as f64 / (GRID - 1) as f64).collect()
}

/// The cutoff of the low-pass applied before differentiating, Hz: what
/// labs use for walking marker data (Winter, Biomechanics and Motor
/// Control of Human Movement, 6 Hz).
pub const CUTOFF_HZ: f64 = 6.0;

/// `samples` (a closed cycle sampled at `rate`) low-passed at `cutoff_hz`:
/// its Fourier series truncated to the harmonics at or below the cutoff.
/// The cycle is periodic, so the truncation has no edge effects; marker
/// noise (0.5 mm per coordinate) would otherwise lengthen the path by a
/// few per cent, most where the ankle is slowest, and distort v* there.
pub fn lowpass_periodic(samples: &[P3], rate: f64, cutoff_hz: f64) -> Vec<P3> {
    let n = samples.len();
    if n < 3 {
        return samples.to_vec();
    }
    let harmonics = ((cutoff_hz * n as f64 / rate).floor() as usize).min((n - 1) / 2);
    let w = 2.0 * std::f64::consts::PI / n as f64;
    // Coefficients a_k, b_k per axis.
    let mut coef = vec![[[0.0; 2]; 3]; harmonics + 1];
    for (k, c) in coef.iter_mut().enumerate() {
        for (i, p) in samples.iter().enumerate() {
            let (sn, cs) = (w * (k * i) as f64).sin_cos();
            for a in 0..3 {
                c[a][0] += p[a] * cs;
                c[a][1] += p[a] * sn;
            }
        }
    }
    (0..n)
        .map(|i| {
            std::array::from_fn(|a| {
                let mut v = coef[0][a][0] / n as f64;
                for (k, c) in coef.iter().enumerate().skip(1) {
                    let (sn, cs) = (w * (k * i) as f64).sin_cos();
                    v += 2.0 / n as f64 * (c[a][0] * cs + c[a][1] * sn);
                }
                v
            })
        })
        .collect()
}

/// Speed at every sample of a closed cycle (central differences around
/// the loop), mm/s.
fn speeds(samples: &[P3], rate: f64) -> Vec<f64> {
    let n = samples.len();
    (0..n)
        .map(|i| {
            let (a, b) = (&samples[(i + n - 1) % n], &samples[(i + 1) % n]);
            let d: f64 = (0..3).map(|k| (b[k] - a[k]).powi(2)).sum::<f64>().sqrt();
            d * rate / 2.0
        })
        .collect()
}

fn step(a: &P3, b: &P3) -> f64 {
    (0..3).map(|k| (b[k] - a[k]).powi(2)).sum::<f64>().sqrt()
}

/// The dimensionless profile of one cycle and of its four segments.
#[derive(Clone, Debug, PartialEq)]
pub struct CycleProfile {
    /// v* of the cycle from P1, on [`grid`].
    pub v_star: Vec<f64>,
    /// v* of each segment P(k)→P(k+1) on [`grid`] of its own time.
    pub segments: [Vec<f64>; 4],
    /// Each segment's share of the cycle's duration.
    pub time_fractions: [f64; 4],
    /// Each segment's share of the cycle's path length.
    pub length_fractions: [f64; 4],
}

/// The profiles of the closed cycle `samples` (in time order, sampled at
/// `rate` Hz, low-passed at [`CUTOFF_HZ`] first) whose characteristic points are the samples `idx` (P1..P4,
/// in this order along the cycle). None if the cycle does not move or its
/// points are not in order.
pub fn cycle_profile(samples: &[P3], rate: f64, idx: [usize; 4]) -> Option<CycleProfile> {
    let n = samples.len();
    if n < 8 || idx.iter().any(|&i| i >= n) || rate.is_nan() || rate <= 0.0 {
        return None;
    }
    let lengths: [usize; 4] = std::array::from_fn(|k| (idx[(k + 1) % 4] + n - idx[k]) % n);
    if lengths.contains(&0) || lengths.iter().sum::<usize>() != n {
        return None;
    }
    let smooth = lowpass_periodic(samples, rate, CUTOFF_HZ);
    let samples = smooth.as_slice();
    let v = speeds(samples, rate);
    let total_t = n as f64 / rate;
    let path: f64 = (0..n)
        .map(|i| step(&samples[i], &samples[(i + 1) % n]))
        .sum();
    if path.is_nan() || path <= 0.0 {
        return None;
    }
    // The cycle from P1, periodic: v*(t*) at t* = i / n.
    let from_p1: Vec<f64> = (0..n)
        .map(|i| v[(idx[0] + i) % n] * total_t / path)
        .collect();
    let g = grid();
    let v_star = g
        .iter()
        .map(|&t| {
            let x = t * n as f64;
            let i = (x.floor() as usize).min(n);
            let f = x - i as f64;
            from_p1[i % n] * (1.0 - f) + from_p1[(i + 1) % n] * f
        })
        .collect();
    let mut seg_len = [0.0; 4];
    let segments = std::array::from_fn(|k| {
        let m = lengths[k];
        let at = |j: usize| (idx[k] + j) % n;
        let s: f64 = (0..m)
            .map(|j| step(&samples[at(j)], &samples[at(j + 1)]))
            .sum();
        seg_len[k] = s;
        let t = m as f64 / rate;
        let local: Vec<f64> = (0..=m)
            .map(|j| v[at(j)] * t / s.max(f64::MIN_POSITIVE))
            .collect();
        g.iter()
            .map(|&u| {
                let x = u * m as f64;
                let i = (x.floor() as usize).min(m - 1);
                let f = x - i as f64;
                local[i] * (1.0 - f) + local[i + 1] * f
            })
            .collect()
    });
    Some(CycleProfile {
        v_star,
        segments,
        time_fractions: lengths.map(|m| m as f64 / n as f64),
        length_fractions: seg_len.map(|s| s / path),
    })
}

/// The error of a model profile against one cycle's, relative to the
/// cycle's mean v* (1 by construction): a pointwise relative error would
/// be undefined where the ankle turns back and its speed nears zero.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProfileError {
    /// RMS over the grid.
    pub rms: f64,
    /// Largest over the grid.
    pub max: f64,
}

/// `model` against `cycle`, both on [`grid`].
pub fn relative_error(model: &[f64], cycle: &[f64]) -> ProfileError {
    let mean = cycle.iter().sum::<f64>() / cycle.len().max(1) as f64;
    let d: Vec<f64> = model
        .iter()
        .zip(cycle)
        .map(|(m, c)| (m - c).abs() / mean)
        .collect();
    ProfileError {
        rms: (d.iter().map(|x| x * x).sum::<f64>() / d.len().max(1) as f64).sqrt(),
        max: d.iter().copied().fold(0.0, f64::max),
    }
}

/// A mean profile and its polynomial.
#[derive(Clone, Debug, PartialEq)]
pub struct MeanProfile {
    /// Degree of the polynomial.
    pub degree: usize,
    /// Chebyshev coefficients on [0, 1] ([`chebyshev::BASIS`]).
    pub coefficients: Vec<f64>,
    /// The grid average.
    pub mean: Vec<f64>,
    /// The grid standard deviation across cycles.
    pub sd: Vec<f64>,
    /// The polynomial on the grid.
    pub polynomial: Vec<f64>,
    /// The polynomial against each source curve, in their order.
    pub errors: Vec<ProfileError>,
}

/// Averages `curves` (each on [`grid`]) and fits the polynomial of
/// `degree`. None without curves.
pub fn mean_profile(curves: &[&[f64]], degree: usize) -> Option<MeanProfile> {
    if curves.is_empty() {
        return None;
    }
    let g = grid();
    let n = curves.len() as f64;
    let mean: Vec<f64> = (0..GRID)
        .map(|j| curves.iter().map(|c| c[j]).sum::<f64>() / n)
        .collect();
    let sd = (0..GRID)
        .map(|j| {
            let v = curves.iter().map(|c| (c[j] - mean[j]).powi(2)).sum::<f64>();
            (v / (n - 1.0).max(1.0)).sqrt()
        })
        .collect();
    let coefficients = chebyshev::fit(&g, &mean, degree)?;
    let polynomial: Vec<f64> = g
        .iter()
        .map(|&t| chebyshev::eval(&coefficients, t))
        .collect();
    let errors = curves
        .iter()
        .map(|c| relative_error(&polynomial, c))
        .collect();
    Some(MeanProfile {
        degree,
        coefficients,
        mean,
        sd,
        polynomial,
        errors,
    })
}

/// The whole-cycle profile predicted by the four segment polynomials, for
/// a cycle whose segments take `length_fractions` of its path (known from
/// the curve in synthesis) and the mean `time_fractions` of its duration.
pub fn from_segments(
    segments: &[Vec<f64>; 4],
    time_fractions: &[f64; 4],
    length_fractions: &[f64; 4],
) -> Vec<f64> {
    grid()
        .iter()
        .map(|&t| {
            let mut start = 0.0;
            for k in 0..4 {
                let tau = time_fractions[k];
                if t <= start + tau || k == 3 {
                    let u = ((t - start) / tau).clamp(0.0, 1.0);
                    return length_fractions[k] / tau * chebyshev::eval(&segments[k], u);
                }
                start += tau;
            }
            f64::NAN
        })
        .collect()
}

/// The database's speed profiles: the paper's one, the four per-segment
/// ones, and both models' errors against every cycle.
#[derive(Clone, Debug, PartialEq)]
pub struct SpeedProfiles {
    /// The whole-cycle profile.
    pub cycle: MeanProfile,
    /// One per segment, P(k)→P(k+1).
    pub segments: [MeanProfile; 4],
    /// Mean share of the cycle's duration per segment.
    pub time_fractions: [f64; 4],
    /// The four segment polynomials put together ([`from_segments`]) with
    /// the mean spans, against each cycle.
    pub composite_errors: Vec<ProfileError>,
    /// The same with each cycle's own spans (its segments' shares of its
    /// duration, which its Coons model carries).
    pub own_span_errors: Vec<ProfileError>,
}

/// Builds the profiles from every cycle's; the per-segment polynomials
/// have degree `segment_degree`. None without cycles.
pub fn speed_profiles(cycles: &[&CycleProfile], segment_degree: usize) -> Option<SpeedProfiles> {
    let whole: Vec<&[f64]> = cycles.iter().map(|c| c.v_star.as_slice()).collect();
    let cycle = mean_profile(&whole, DEGREE)?;
    let mut segs = Vec::with_capacity(4);
    for k in 0..4 {
        let curves: Vec<&[f64]> = cycles.iter().map(|c| c.segments[k].as_slice()).collect();
        segs.push(mean_profile(&curves, segment_degree)?);
    }
    let segments: [MeanProfile; 4] = segs.try_into().ok()?;
    let n = cycles.len() as f64;
    let time_fractions =
        std::array::from_fn(|k| cycles.iter().map(|c| c.time_fractions[k]).sum::<f64>() / n);
    let coefficients = std::array::from_fn(|k| segments[k].coefficients.clone());
    let composite_errors = cycles
        .iter()
        .map(|c| {
            let p = from_segments(&coefficients, &time_fractions, &c.length_fractions);
            relative_error(&p, &c.v_star)
        })
        .collect();
    let own_span_errors = cycles
        .iter()
        .map(|c| {
            let p = from_segments(&coefficients, &c.time_fractions, &c.length_fractions);
            relative_error(&p, &c.v_star)
        })
        .collect();
    Some(SpeedProfiles {
        cycle,
        segments,
        time_fractions,
        composite_errors,
        own_span_errors,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An ellipse run at a speed that varies along it.
    fn ellipse(n: usize, phase: f64) -> (Vec<P3>, [usize; 4]) {
        let s = (0..n)
            .map(|i| {
                let a = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
                let th = a + 0.3 * (a + phase).sin();
                [300.0 * th.cos(), 100.0, -800.0 + 80.0 * th.sin()]
            })
            .collect();
        (s, [0, n / 4, n / 2, 3 * n / 4])
    }

    #[test]
    fn the_low_pass_keeps_slow_harmonics_and_removes_fast_ones() {
        let n = 120;
        let rate = 100.0;
        let s: Vec<P3> = (0..n)
            .map(|i| {
                let t = i as f64 / rate;
                let slow = 50.0 * (2.0 * std::f64::consts::PI * (rate / n as f64) * 2.0 * t).sin();
                let fast = 3.0 * (2.0 * std::f64::consts::PI * 20.0 * t).sin();
                [slow + fast, 7.0, -slow]
            })
            .collect();
        let f = lowpass_periodic(&s, rate, CUTOFF_HZ);
        for (i, (a, b)) in f.iter().zip(&s).enumerate() {
            let t = i as f64 / rate;
            let fast = 3.0 * (2.0 * std::f64::consts::PI * 20.0 * t).sin();
            assert!((a[0] - (b[0] - fast)).abs() < 1e-9, "{i}");
            assert!((a[1] - 7.0).abs() < 1e-9 && (a[2] - b[2]).abs() < 1e-9);
        }
    }

    #[test]
    fn v_star_integrates_to_one_and_identical_cycles_give_a_zero_error() {
        let (s, idx) = ellipse(120, 0.4);
        let c = cycle_profile(&s, 100.0, idx).unwrap();
        let integral: f64 = c.v_star[..GRID - 1].iter().sum::<f64>() / (GRID - 1) as f64;
        assert!((integral - 1.0).abs() < 0.01, "{integral}");
        // Periodic: t* = 0 and 1 are the same point (P1).
        assert!((c.v_star[0] - c.v_star[GRID - 1]).abs() < 1e-9);
        assert!((c.time_fractions.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert!((c.length_fractions.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        // The same cycle at another rate and size gives the same profile.
        let big: Vec<P3> = s.iter().map(|p| p.map(|x| 1.7 * x)).collect();
        let d = cycle_profile(&big, 100.0, idx).unwrap();
        for (a, b) in c.v_star.iter().zip(&d.v_star) {
            assert!((a - b).abs() < 1e-9);
        }
        let p = speed_profiles(&[&c, &d], 8).unwrap();
        assert!(
            p.cycle.errors.iter().all(|e| e.rms < 0.01),
            "{:?}",
            p.cycle.errors
        );
        assert!(
            p.composite_errors.iter().all(|e| e.rms < 0.02),
            "{:?}",
            p.composite_errors
        );
        // A cycle run differently is farther from the mean.
        let (s2, idx2) = ellipse(120, 2.0);
        let e = cycle_profile(&s2, 100.0, idx2).unwrap();
        let q = speed_profiles(&[&c, &d, &e], 8).unwrap();
        assert!(q.cycle.errors[2].rms > 0.05, "{:?}", q.cycle.errors);
        assert!(cycle_profile(&s, 100.0, [idx[1], idx[0], idx[2], idx[3]]).is_none());
    }
}
