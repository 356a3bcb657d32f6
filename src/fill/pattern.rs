//! Pattern: the gapped marker follows the shape of the trajectory of the
//! donor that moved most like it (highest correlation of velocities over
//! the second before and after the gap), offset so that the fill meets
//! the measured samples at both ends (the offset interpolated linearly
//! across the gap; held constant for a gap at the trial's start or end).

use super::Refusal;
use super::gaps::Gap;
use super::markers::Markers;

/// Frame-to-frame velocities of marker `a` over `frames` (None where it is
/// not measured at both ends of the step), computed once per gap for all
/// the donors it is correlated with.
fn velocities(m: &Markers, a: usize, frames: std::ops::Range<usize>) -> Vec<Option<[f64; 3]>> {
    frames
        .map(|f| {
            (f + 1 < m.frames && m.is_valid(f, a) && m.is_valid(f + 1, a)).then(|| {
                let (p, q) = (m.at(f, a), m.at(f + 1, a));
                [q[0] - p[0], q[1] - p[1], q[2] - p[2]]
            })
        })
        .collect()
}

/// Correlation of the frame-to-frame velocities `va` of the gapped marker
/// (from [`velocities`] over the frames from `first`) with those of each
/// donor of `donors`, over the frames where the donor is measured at
/// consecutive frames; None for a donor with fewer than 10 such frames or
/// without motion. One pass over the frames for all the donors, each
/// frame's samples side by side in memory (the per-donor sums run in the
/// frames' order, as a pass per donor would add them): the cascade's
/// probes call this for every donor of every probe.
fn velocity_correlations(
    m: &Markers,
    va: &[Option<[f64; 3]>],
    donors: &[usize],
    first: usize,
) -> Vec<Option<f64>> {
    let c = m.count;
    // Per donor: Σ va², Σ vb², Σ va·vb, frames.
    let mut sums = vec![(0.0, 0.0, 0.0, 0usize); donors.len()];
    for (f, va) in (first..).zip(va) {
        let Some(va) = va else { continue };
        // A velocity of the marker at f means f + 1 is a frame.
        let (row0, row1) = (f * c, (f + 1) * c);
        for (s, &b) in sums.iter_mut().zip(donors) {
            if !(m.valid[row0 + b] && m.valid[row1 + b]) {
                continue;
            }
            let (pb, qb) = (m.xyz[row0 + b], m.xyz[row1 + b]);
            for k in 0..3 {
                let vb = qb[k] - pb[k];
                s.0 += va[k] * va[k];
                s.1 += vb * vb;
                s.2 += va[k] * vb;
            }
            s.3 += 1;
        }
    }
    sums.into_iter()
        .map(|(saa, sbb, sab, n)| {
            (n >= 10 && saa > 0.0 && sbb > 0.0).then(|| sab / (saa * sbb).sqrt())
        })
        .collect()
}

/// Fills `gap` from the best-correlated donor, returning the positions and
/// the donor.
pub fn fill_pattern(m: &Markers, gap: &Gap) -> Result<(Vec<[f64; 3]>, Vec<usize>), Refusal> {
    let before = gap.first.checked_sub(1);
    let after = (gap.last + 1 < m.frames).then_some(gap.last + 1);
    let window = m.rate.round().max(10.0) as usize;
    let around = gap.first.saturating_sub(window)..(gap.last + window).min(m.frames);
    let span = before.unwrap_or(gap.first)..after.map_or(gap.last + 1, |a| a + 1);
    let va = velocities(m, gap.marker, around.clone());
    let candidates: Vec<usize> = (0..m.count)
        .filter(|&d| d != gap.marker && m.valid_over(d, span.clone()))
        .collect();
    let donor = velocity_correlations(m, &va, &candidates, around.start)
        .into_iter()
        .zip(&candidates)
        .filter_map(|(r, &d)| Some((r?, d)))
        .max_by(|a, b| a.0.total_cmp(&b.0));
    let Some((r, donor)) = donor else {
        return Err(Refusal::TooFewDonors);
    };
    if r < 0.5 {
        return Err(Refusal::TooFewDonors);
    }
    let offset = |f: usize| -> [f64; 3] {
        let (p, q) = (m.at(f, gap.marker), m.at(f, donor));
        [p[0] - q[0], p[1] - q[1], p[2] - q[2]]
    };
    let (o0, o1) = match (before, after) {
        (Some(a), Some(b)) => (offset(a), offset(b)),
        (Some(a), None) | (None, Some(a)) => (offset(a), offset(a)),
        (None, None) => return Err(Refusal::NoValidSample),
    };
    let (a, b) = (before.unwrap_or(gap.first), after.unwrap_or(gap.last));
    let out = super::blend_to_ends(gap, (a, o0), (b, o1), |f| m.at(f, donor));
    Ok((out, vec![donor]))
}
