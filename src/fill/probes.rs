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

/// Which end of the trial a probe touches, for gaps that touch one: their
/// expected errors come from probes that touch the same end (a method
/// extrapolates there, with one measured side only).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Side {
    /// An interior gap: measured samples on both sides.
    Interior,
    /// The gap starts at the first frame.
    Start,
    /// The gap ends at the last frame.
    End,
}

impl Side {
    /// The side of `gap` in a trial of `frames` frames (a gap over the
    /// whole trial counts as Start; no method fills it).
    pub fn of(gap: &Gap, frames: usize) -> Side {
        if gap.first == 0 {
            Side::Start
        } else if gap.last + 1 == frames {
            Side::End
        } else {
            Side::Interior
        }
    }
}

/// Up to `per_length` stretches of `len` frames touching `side` (Start or
/// End), on distinct markers measured over the stretch and two frames
/// beyond it, chosen in a seeded random order; for `Interior`, the
/// [`stretches`].
pub fn stretches_at(m: &Markers, len: usize, per_length: usize, seed: u64, side: Side) -> Vec<Gap> {
    if side == Side::Interior {
        return stretches(m, len, per_length, seed);
    }
    let mut out = Vec::new();
    if m.frames < len + 24 || m.count == 0 {
        return out;
    }
    let mut rng = Rng::new(seed ^ len as u64 ^ 0xed9e);
    let mut order: Vec<usize> = (0..m.count).collect();
    for i in (1..order.len()).rev() {
        order.swap(i, rng.below(i + 1));
    }
    for marker in order {
        if out.len() == per_length {
            break;
        }
        let (first, span) = match side {
            Side::Start => (0, 0..len + 2),
            _ => (m.frames - len, m.frames - len - 2..m.frames),
        };
        if m.valid_over(marker, span) {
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
/// about `len` frames touching `side` on this trial: the mean RMSE of the
/// method on `o.probes` measured stretches of that length hidden across
/// the trial's markers, as the self-test does, touching the same end of
/// the trial as the gap.
pub fn expected_errors(m: &Markers, len: usize, o: &FillOptions, side: Side) -> [Option<f64>; 4] {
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
    let stretches = stretches_at(m, len, probes, 0xf111, side);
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edge_probes_touch_the_same_end_on_markers_measured_there() {
        // 4 markers, 200 frames; marker 2 missing over the first 40
        // frames, marker 3 over the last 40.
        let (frames, count) = (200, 4);
        let xyz = vec![[0.0; 3]; frames * count];
        let mut valid = vec![true; frames * count];
        for f in 0..40 {
            valid[f * count + 2] = false;
            valid[(frames - 1 - f) * count + 3] = false;
        }
        let m = Markers {
            frames,
            count,
            rate: 100.0,
            xyz: &xyz,
            valid: &valid,
            segments: &[],
        };
        let start = stretches_at(&m, 25, 10, 1, Side::Start);
        assert_eq!(start.len(), 3, "{start:?}");
        assert!(
            start
                .iter()
                .all(|g| g.first == 0 && g.last == 24 && g.marker != 2)
        );
        let end = stretches_at(&m, 25, 2, 1, Side::End);
        assert_eq!(end.len(), 2);
        assert!(
            end.iter()
                .all(|g| g.last == frames - 1 && g.len() == 25 && g.marker != 3)
        );
        assert_eq!(Side::of(&start[0], frames), Side::Start);
        assert_eq!(Side::of(&end[0], frames), Side::End);
        let inside = stretches_at(&m, 25, 4, 1, Side::Interior);
        assert!(inside.iter().all(|g| Side::of(g, frames) == Side::Interior));
    }
}
