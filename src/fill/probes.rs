//! Probes: measured stretches of the trial itself, hidden and filled by
//! each method, so that a method's error is measured on this very capture
//! before it fills a real gap (the cascade's expected errors) or for the
//! user (`fill --self-test`). Where the stretches go, how each is scored
//! against what was measured, and each method's mean error per gap length.

use super::Method;
use super::cascade::FillOptions;
use super::gaps::Gap;
use super::markers::Markers;
use crate::rng::Rng;

/// Up to `per_length` stretches of each length, one per marker in turn at
/// a seeded random place, at least 10 frames from either end, where the
/// marker is measured with two frames to spare.
pub fn stretches(m: &Markers, len: usize, per_length: usize, seed: u64) -> Vec<Gap> {
    let mut rng = Rng::new(seed ^ len as u64);
    let mut out = Vec::new();
    if m.frames < len + 24 || m.count == 0 {
        return out;
    }
    let mut attempts = 0;
    while out.len() < per_length && attempts < 50 * per_length {
        attempts += 1;
        let marker = rng.below(m.count);
        let first = 10 + rng.below(m.frames - len - 20);
        if m.valid_over(marker, first - 2..first + len + 2) {
            out.push(Gap {
                marker,
                first,
                last: first + len - 1,
            });
        }
    }
    out
}

/// Root-mean-square distance between `a` and the measured samples of
/// `marker` over `frames`.
pub fn rmse(m: &Markers, marker: usize, frames: std::ops::Range<usize>, a: &[[f64; 3]]) -> f64 {
    let mut s = 0.0;
    for (p, f) in a.iter().zip(frames.clone()) {
        let q = m.at(f, marker);
        s += (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2);
    }
    (s / frames.len().max(1) as f64).sqrt()
}

/// Root-mean-square error of `method` over `probes` (None if it refuses
/// them all).
pub fn probe_error(
    m: &Markers,
    method: Method,
    probes: &[(Gap, std::ops::Range<usize>)],
) -> Option<f64> {
    probe_error_in(m, method, probes, &mut m.valid.to_vec())
}

/// [`probe_error`] with `valid`, a copy of `m.valid`, as the workspace the
/// probes are hidden in (given back as it came): one copy serves every
/// probe of a gap length.
fn probe_error_in(
    m: &Markers,
    method: Method,
    probes: &[(Gap, std::ops::Range<usize>)],
    valid: &mut [bool],
) -> Option<f64> {
    let mut errors = Vec::new();
    for (probe, measured) in probes {
        for f in probe.range() {
            valid[f * m.count + probe.marker] = false;
        }
        let hidden = Markers { valid, ..*m };
        if let Ok((p, _)) = method.run(&hidden, probe) {
            let offset = measured.start - probe.first;
            errors.push(rmse(
                m,
                probe.marker,
                measured.clone(),
                &p[offset..offset + measured.len()],
            ));
        }
        for f in probe.range() {
            valid[f * m.count + probe.marker] = m.valid[f * m.count + probe.marker];
        }
    }
    // Quadratic mean: one bad probe weighs more than in a plain mean, as a
    // method that fails somewhere in the cycle can fail on the gap too.
    (!errors.is_empty())
        .then(|| (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt())
}

/// Expected error of each method (in [`Method::ALL`] order) for gaps of
/// about `len` frames on this trial: the mean RMSE of the method on
/// `o.probes` measured stretches of that length hidden across the trial's
/// markers, as the self-test does.
pub fn expected_errors(m: &Markers, len: usize, o: &FillOptions) -> [Option<f64>; 4] {
    // Long gaps cost the most to try and vary the least between stretches:
    // half as many beyond half a second (measured: the same errors), a
    // third beyond 1.5 s (2 s gaps: 2.62 -> 2.63 mm single, 2.85 -> 2.89
    // triple on the corpus evaluation, against goals of 5.35 and 6.55).
    let probes = if len as f64 > 1.5 * m.rate {
        o.probes.div_ceil(3)
    } else if len as f64 > 0.5 * m.rate {
        o.probes.div_ceil(2)
    } else {
        o.probes
    };
    let stretches = stretches(m, len, probes, 0xf111);
    let mut out = [None; 4];
    let mut valid = m.valid.to_vec();
    for (i, method) in Method::ALL.into_iter().enumerate() {
        if !o.methods.contains(&method) {
            continue;
        }
        let errors: Vec<f64> = stretches
            .iter()
            .filter_map(|g| probe_error_in(m, method, &[(*g, g.first..g.last + 1)], &mut valid))
            .collect();
        if !errors.is_empty() {
            out[i] = Some(errors.iter().sum::<f64>() / errors.len() as f64);
        }
    }
    out
}
