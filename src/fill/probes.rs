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
use serde::Serialize;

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

/// Probes per gap length: `o.probes` up to half a second, half as many
/// beyond, a third beyond 1.5 s (long gaps cost the most to try and vary
/// the least between stretches: 2 s gaps 2.62 -> 2.63 mm single, 2.85 ->
/// 2.89 triple on the corpus evaluation, against goals of 5.35 and 6.55).
pub fn probes_per_length(m: &Markers, len: usize, o: &FillOptions) -> usize {
    if len as f64 > 1.5 * m.rate {
        o.probes.div_ceil(3)
    } else if len as f64 > 0.5 * m.rate {
        o.probes.div_ceil(2)
    } else {
        o.probes
    }
}

/// Where a gap's expected errors were measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ProbeSource {
    /// On measured stretches of the gapped marker itself, of the gap's
    /// length, one-sided like the gap for an edge gap.
    Marker,
    /// The fallback, for a marker measured too little to hide
    /// [`MIN_MARKER_PROBES`] stretches of the gap's length, or whose
    /// stretch would hide more than [`MAX_PROBE_SHARE`] of its measured
    /// frames: stretches
    /// spread over the trial's markers (for an edge gap, at the same
    /// end of the trial).
    Pooled,
}

/// Spacing of one-sided probes, s (at least; a quarter of the gap's
/// length if more): different phases of the movement for the fill to
/// extrapolate from, while staying near the trial's end.
pub const EDGE_PROBE_STEP_S: f64 = 0.1;

/// Stretches of the gapped marker itself needed for its own estimate;
/// fewer, and the gap gets the pooled one ([`ProbeSource::Pooled`]).
pub const MIN_MARKER_PROBES: usize = 2;

/// Largest share of the marker's measured frames one of its probes may
/// hide; a longer gap is estimated on the pooled probes, which leave the
/// methods as many training frames as the real gap does. Measured on the
/// 14 trials of `docs/fill.md`: with no limit, 1 s gaps of 2-3 s trials
/// went to pattern (13-26 mm where the PCA makes 3.6); with half, the
/// PCA's expected error was 2-5 times its actual one on 0.5 s gaps of the
/// 2-3 s trials (actual / expected 0.21-0.45); a quarter was then checked
/// on 7 synthetic walks no test uses (every line within 0.5-2; with half,
/// six of their 1 s lines at 0.28-0.41).
pub const MAX_PROBE_SHARE: f64 = 0.25;

/// One probe: measured samples of `gap.marker` over `gap` (trial frames)
/// hidden and filled in the trial cut to `view`. `view` is the whole
/// trial for an interior probe; for a one-sided probe of the gapped marker
/// it starts (or ends) where the probe does, so that the method sees no
/// measured sample on that side, as at the trial's edge.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Probe {
    /// The hidden stretch, in the trial's frames.
    pub gap: Gap,
    /// The frames of the trial the method sees.
    pub view: std::ops::Range<usize>,
}

/// Up to `n` stretches of `len` frames of `marker` where it is measured
/// with two frames to spare (the method's ends), spread over the trial
/// (one at a seeded random place in each `n`th of the places possible).
/// `Interior`: at least 10 frames from either end of the trial, which
/// the method sees whole. `Start` (`End`): the trial is cut just before
/// (after) the stretch, so the method extrapolates from one side as at
/// the trial's first (last) frame; the places are the `n` nearest that
/// end [`EDGE_PROBE_STEP_S`] apart (a gap at the start leaves the first
/// next to it, and the cut costs the method no measured frame of the
/// marker there; farther ones would cost it training frames a real edge
/// gap has: on a 2.2 s trial, 1 s probes placed over the first half, with
/// the PCA's training count not yet changed either, gave expected errors
/// 10 times the actual ones).
pub fn marker_probes(
    m: &Markers,
    marker: usize,
    len: usize,
    n: usize,
    seed: u64,
    side: Side,
) -> Vec<Probe> {
    if marker >= m.count || len == 0 || n == 0 || m.frames < len + 24 {
        return Vec::new();
    }
    // run[f]: measured frames of the marker from f on, without a break.
    let mut run = vec![0usize; m.frames + 1];
    for f in (0..m.frames).rev() {
        run[f] = if m.is_valid(f, marker) {
            run[f + 1] + 1
        } else {
            0
        };
    }
    // Candidate stretches, by their first frame, nearest the side's end
    // first.
    let starts: Vec<usize> = match side {
        Side::Interior => (10..=m.frames - len - 10)
            .filter(|&f| run[f - 2] >= len + 4)
            .collect(),
        Side::Start => (0..=m.frames - len - 2)
            .filter(|&f| run[f] >= len + 2)
            .collect(),
        Side::End => (2..=m.frames - len)
            .rev()
            .filter(|&f| run[f - 2] >= len + 2)
            .collect(),
    };
    let picked: Vec<usize> = if side == Side::Interior {
        let rng = &mut Rng::new(seed ^ len as u64 ^ (marker as u64).wrapping_mul(0x9e37_79b9));
        if starts.len() <= n {
            starts
        } else {
            let bin = starts.len() / n;
            (0..n).map(|i| starts[i * bin + rng.below(bin)]).collect()
        }
    } else {
        // One-sided: the places nearest the end, [`EDGE_PROBE_STEP_S`]
        // apart (or a quarter of the length, if more): the cut removes the
        // frames between the end and the probe, where the marker was not
        // measured for the first probe (the real gap), so the probe's
        // trial trains on as many of the marker's frames as it can.
        let step = ((EDGE_PROBE_STEP_S * m.rate).round() as usize)
            .max(len / 4)
            .max(1);
        let mut picked: Vec<usize> = Vec::new();
        for f in starts {
            if picked.len() == n {
                break;
            }
            if picked.last().is_none_or(|&p: &usize| p.abs_diff(f) >= step) {
                picked.push(f);
            }
        }
        picked
    };
    picked
        .into_iter()
        .map(|first| {
            let gap = Gap {
                marker,
                first,
                last: first + len - 1,
            };
            let view = match side {
                Side::Interior => 0..m.frames,
                Side::Start => first..m.frames,
                Side::End => 0..first + len,
            };
            Probe { gap, view }
        })
        .collect()
}

/// RMSE of `method` on `probe` against what was measured (None if it
/// refuses), with `valid`, a copy of `m.valid`, as the workspace the
/// probe is hidden in (given back as it came).
pub fn probe_error_on(
    m: &Markers,
    method: Method,
    probe: &Probe,
    valid: &mut [bool],
) -> Option<f64> {
    let (g, c) = (probe.gap, m.count);
    for f in g.range() {
        valid[f * c + g.marker] = false;
    }
    let (a, b) = (probe.view.start, probe.view.end);
    let hidden = Markers {
        frames: b - a,
        xyz: &m.xyz[a * c..b * c],
        valid: &valid[a * c..b * c],
        ..*m
    };
    let local = Gap {
        marker: g.marker,
        first: g.first - a,
        last: g.last - a,
    };
    let error = method
        .run(&hidden, &local)
        .ok()
        .map(|(p, _)| rmse(m, g.marker, g.first..g.last + 1, &p));
    for f in g.range() {
        valid[f * c + g.marker] = m.valid[f * c + g.marker];
    }
    error
}

/// The interior probes `probes` (of one marker, one length) in groups
/// that one PCA fit serves ([`super::pca::fill_pca_together`]), as
/// indices into `probes`, in their order: first fit, each probe joins the
/// first group whose probes it keeps two measured frames from (the
/// method's ends: no probe's end points hidden by another), whose donors
/// are the same (the markers of `work` measured through the probe), and
/// whose probes hide, with it, at most `budget` frames of the marker. The
/// budget is what one probe may hide ([`MAX_PROBE_SHARE`] of the
/// marker's measured frames): a fit then trains on no fewer frames than a
/// single probe of the longest length the marker's own probes serve
/// would leave it, beyond which its expected errors were measured
/// pessimistic. Why: the PCA's fit and its every-frame features are most
/// of a fill's time, and six probes of a gapped marker each paid them.
pub fn pca_probe_groups(work: &Markers, probes: &[Probe], budget: usize) -> Vec<Vec<usize>> {
    let donors_of = |p: &Probe| -> Vec<usize> {
        (0..work.count)
            .filter(|&d| d != p.gap.marker && work.valid_over(d, p.gap.first..p.gap.last + 1))
            .collect()
    };
    let mut groups: Vec<(Vec<usize>, Vec<usize>, usize)> = Vec::new();
    for (i, p) in probes.iter().enumerate() {
        let donors = donors_of(p);
        let apart = |q: &Probe| p.gap.last + 2 < q.gap.first || q.gap.last + 2 < p.gap.first;
        let fits = |(members, d, hidden): &(Vec<usize>, Vec<usize>, usize)| {
            *d == donors
                && hidden + p.gap.len() <= budget
                && members.iter().all(|&j| apart(&probes[j]))
        };
        match groups.iter_mut().find(|g| fits(g)) {
            Some(g) => {
                g.0.push(i);
                g.2 += p.gap.len();
            }
            None => groups.push((vec![i], donors, p.gap.len())),
        }
    }
    groups.into_iter().map(|g| g.0).collect()
}

/// The PCA's RMSE on each of the interior `probes` it fills, in their
/// order, by [`pca_probe_groups`] of at most `budget` hidden frames: each
/// group's probes hidden together in `valid` (a copy of `work.valid`,
/// given back as it came) and filled by one fit.
fn pca_probe_errors(
    work: &Markers,
    probes: &[Probe],
    budget: usize,
    valid: &mut [bool],
) -> Vec<f64> {
    let c = work.count;
    let mut errors: Vec<Option<f64>> = vec![None; probes.len()];
    for group in pca_probe_groups(work, probes, budget) {
        for &i in &group {
            let g = probes[i].gap;
            for f in g.range() {
                valid[f * c + g.marker] = false;
            }
        }
        let gaps: Vec<Gap> = group.iter().map(|&i| probes[i].gap).collect();
        let hidden = Markers { valid, ..*work };
        if let Ok((fills, _)) = super::pca::fill_pca_together(&hidden, &gaps) {
            for (&i, p) in group.iter().zip(&fills) {
                let g = probes[i].gap;
                errors[i] = Some(rmse(work, g.marker, g.first..g.last + 1, p));
            }
        }
        for &i in &group {
            let g = probes[i].gap;
            for f in g.range() {
                valid[f * c + g.marker] = work.valid[f * c + g.marker];
            }
        }
    }
    errors.into_iter().flatten().collect()
}

/// A gap's expected errors: per method (in [`Method::ALL`] order) and
/// where they were measured.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Expected {
    /// Mean RMSE of each method on the probes it filled (None: it refused
    /// them all, or is not allowed).
    pub errors: [Option<f64>; 4],
    /// Whose stretches were hidden.
    pub source: ProbeSource,
    /// How many.
    pub probes: usize,
    /// Methods whose probes stopped early (as `errors`): their error is a
    /// lower bound, above the best method's, so they rank after the fill
    /// that is kept; [`complete`] measures them in full when the cascade
    /// reaches one (the best refused by the guard).
    pub lower_bound: [bool; 4],
    /// The probes' length, frames (for [`complete`]).
    pub len: usize,
}

/// The method whose probes stop early once they cannot rank it first
/// (it never blends, so it is never tried as the second fill): pattern,
/// whose probes were a quarter of a fill's instructions with three
/// gapped markers, and which from 0.25 s makes 5-40 times the PCA's
/// error (docs/fill.md).
pub const RACED: Method = Method::Pattern;

/// One method's errors on a set of probes: every probe's, or, stopped
/// early, a lower bound of their mean.
enum Estimate {
    /// The error of every probe the method filled.
    Errors(Vec<f64>),
    /// Stopped early: the mean is at least this.
    AtLeast(f64),
}

/// The errors `error` gives on `probes` in turn, stopped as soon as their
/// mean over all of them can no longer be `limit` or less: the errors are
/// non-negative, so k of n probes summing to S leave a mean of at least
/// S / n (over the probes filled, at least that too).
fn raced<T>(probes: &[T], limit: f64, mut error: impl FnMut(&T) -> Option<f64>) -> Estimate {
    let bar = limit * probes.len() as f64;
    let (mut errors, mut sum) = (Vec::with_capacity(probes.len()), 0.0);
    for (i, p) in probes.iter().enumerate() {
        if let Some(e) = error(p) {
            sum += e;
            errors.push(e);
            if sum > bar && i + 1 < probes.len() {
                return Estimate::AtLeast(sum / probes.len() as f64);
            }
        }
    }
    Estimate::Errors(errors)
}

/// Measures in full the errors of `e`'s methods whose probes stopped
/// early, on the same probes (`marker`'s own, or the pooled ones, as
/// `e.source` says) in `work` as it is now: the same as when `e` was made
/// if that was for this gap, with the fills of the gaps since if it was
/// for an earlier gap of the marker and length bucket (whose probes these
/// are).
pub fn complete(
    work: &Markers,
    measured: &Markers,
    marker: usize,
    o: &FillOptions,
    side: Side,
    e: &mut Expected,
) {
    let n = probes_per_length(measured, e.len, o);
    let mut valid = work.valid.to_vec();
    for (i, method) in Method::ALL.into_iter().enumerate() {
        if !e.lower_bound[i] {
            continue;
        }
        let errors = match e.source {
            ProbeSource::Marker => {
                let probes = marker_probes(measured, marker, e.len, n, PROBE_SEED, side);
                let budget = (MAX_PROBE_SHARE * measured_frames(measured, marker) as f64) as usize;
                marker_method_errors(
                    work,
                    method,
                    &probes,
                    side,
                    budget,
                    &mut valid,
                    f64::INFINITY,
                )
            }
            ProbeSource::Pooled => {
                let stretches = stretches_at(measured, e.len, n, PROBE_SEED, side);
                pooled_method_errors(work, method, &stretches, &mut valid, f64::INFINITY)
            }
        };
        if let Estimate::Errors(errors) = errors {
            e.errors[i] = mean(&errors);
        }
        e.lower_bound[i] = false;
    }
}

/// Seed of the probes' places.
const PROBE_SEED: u64 = 0xf111;

/// `method`'s errors on the marker's own `probes` touching `side`
/// (stopped early past `limit`, see [`raced`]); the PCA's interior probes
/// in groups of at most `budget` hidden frames that one fit serves
/// ([`pca_probe_errors`], never stopped early).
fn marker_method_errors(
    work: &Markers,
    method: Method,
    probes: &[Probe],
    side: Side,
    budget: usize,
    valid: &mut [bool],
    limit: f64,
) -> Estimate {
    if method == Method::Pca && side == Side::Interior {
        Estimate::Errors(pca_probe_errors(work, probes, budget, valid))
    } else {
        raced(probes, limit, |p| probe_error_on(work, method, p, valid))
    }
}

/// `method`'s errors on the pooled `stretches` (stopped early past
/// `limit`, see [`raced`]), none if it filled fewer than
/// [`MIN_POOLED_SHARE`] of them (the markers it suits, not the gap's).
fn pooled_method_errors(
    work: &Markers,
    method: Method,
    stretches: &[Gap],
    valid: &mut [bool],
    limit: f64,
) -> Estimate {
    match raced(stretches, limit, |g| {
        probe_error_in(work, method, &[(*g, g.first..g.last + 1)], valid)
    }) {
        Estimate::Errors(e) if (e.len() as f64) < MIN_POOLED_SHARE * stretches.len() as f64 => {
            Estimate::Errors(Vec::new())
        }
        e => e,
    }
}

/// Frames where `marker` is measured.
fn measured_frames(measured: &Markers, marker: usize) -> usize {
    (0..measured.frames)
        .filter(|&f| measured.is_valid(f, marker))
        .count()
}

/// The mean of `errors`, or None if there are none.
fn mean(errors: &[f64]) -> Option<f64> {
    (!errors.is_empty()).then(|| errors.iter().sum::<f64>() / errors.len() as f64)
}

/// Expected error of each method for a gap of `len` frames of `marker`
/// touching `side`: the mean RMSE of the method on measured stretches of
/// the same marker and length ([`marker_probes`]: one-sided at the same
/// end for an edge gap), each hidden alone in the measured data and
/// filled; for a marker measured too little for [`MIN_MARKER_PROBES`]
/// of them, the pooled stretches across the trial's markers
/// ([`expected_errors`]).
///
/// Why the marker itself: the trial's markers are not alike (a dancer's
/// hand against her pelvis, a foot against a thigh), and one estimate for
/// all of them made the PCA's expected error 4 times too low on a
/// dance's 0.1 s gaps, so that it was chosen over the spline.
pub fn expected_errors_of(
    work: &Markers,
    measured: &Markers,
    marker: usize,
    len: usize,
    o: &FillOptions,
    side: Side,
) -> Expected {
    marker_expected_errors(work, measured, marker, len, o, side)
        .unwrap_or_else(|| expected_errors(work, measured, len, o, side))
}

/// The estimate of [`expected_errors_of`] from the marker's own probes,
/// or None where it gets the pooled one (too few of them, or too long):
/// the pooled estimate is then the same for every marker, and the cascade
/// computes it once per gap length and side of the trial.
pub fn marker_expected_errors(
    work: &Markers,
    measured: &Markers,
    marker: usize,
    len: usize,
    o: &FillOptions,
    side: Side,
) -> Option<Expected> {
    let n = probes_per_length(measured, len, o);
    // A probe hides `len` more of the marker's measured frames beside its
    // real gap, which the methods then cannot train on: where that is more
    // than MAX_PROBE_SHARE of them, the model-based methods (the PCA)
    // would be estimated on far fewer training frames than the real gap
    // leaves them, pessimistically, while those that need none (pattern)
    // would not, and the wrong one would be chosen.
    let measured_frames = measured_frames(measured, marker);
    let probes = if len as f64 > MAX_PROBE_SHARE * measured_frames as f64 {
        Vec::new()
    } else {
        marker_probes(measured, marker, len, n, PROBE_SEED, side)
    };
    if probes.len() < MIN_MARKER_PROBES.min(n) {
        return None;
    }
    // The PCA's probes in groups that one fit serves (interior probes
    // only: a one-sided probe has its own cut of the trial).
    let budget = (MAX_PROBE_SHARE * measured_frames as f64) as usize;
    let (errors, lower_bound) = mean_error_per_method(work, o, |method, valid, limit| {
        marker_method_errors(work, method, &probes, side, budget, valid, limit)
    });
    Some(Expected {
        errors,
        source: ProbeSource::Marker,
        probes: probes.len(),
        lower_bound,
        len,
    })
}

/// Expected error of each method (in [`Method::ALL`] order) for gaps of
/// about `len` frames touching `side` on this trial, pooled over its
/// markers: the mean RMSE of the method on `o.probes` measured stretches
/// of that length hidden across the trial's markers, as the self-test
/// does, touching the same end of the trial as the gap; and the number of
/// stretches. The fallback of [`expected_errors_of`]. The stretches are
/// placed on `measured` samples and filled in `work` (the same samples
/// and the fills so far, which the real gap's fill has too).
pub fn expected_errors(
    work: &Markers,
    measured: &Markers,
    len: usize,
    o: &FillOptions,
    side: Side,
) -> Expected {
    let probes = probes_per_length(measured, len, o);
    let stretches = stretches_at(measured, len, probes, PROBE_SEED, side);
    let (errors, lower_bound) = mean_error_per_method(work, o, |method, valid, limit| {
        pooled_method_errors(work, method, &stretches, valid, limit)
    });
    Expected {
        errors,
        source: ProbeSource::Pooled,
        probes: stretches.len(),
        lower_bound,
        len,
    }
}

/// Least share of the pooled stretches a method must fill for its pooled
/// estimate to stand: one that fills fewer was measured on the markers it
/// suits, not on the gap's. Rigid fills only the markers of a rigid
/// cluster: on the short full-body walks of docs/fill.md (arms and head,
/// 2-3 s, whose 1 s gaps get the pooled estimate) the head's markers gave
/// it 0.3 mm, and it was chosen for elbows, fingers and the spine at
/// 2-10 mm (actual / expected 2.5-15). Without an estimate a method ranks
/// after those with one. Measured on those 14 trials: 9 cascade lines
/// lower by 2-34 %, none higher, the ratio lines outside 0.5-2 15 of 245
/// -> 7 of 235; the trials without upper-body markers unchanged.
pub const MIN_POOLED_SHARE: f64 = 0.5;

/// Per method allowed by `o` (in [`Method::ALL`] order): the mean of the
/// probe errors `errors` gives for it (each call gets the validity mask
/// of `work` to hide probes in, restored by the probes, and a limit on
/// the mean past which it may stop early), None for a method not allowed
/// or without a probe it could fill; and which of them stopped early.
///
/// [`RACED`] goes last, with the best error of the others as its limit
/// (it never blends, so only first place counts; the second-best if it
/// did): stopped early, its lower bound still ranks it after the fill
/// that is kept unless the guard refuses that one (then the cascade
/// [`complete`]s it), so the fills are the same.
fn mean_error_per_method(
    work: &Markers,
    o: &FillOptions,
    mut errors: impl FnMut(Method, &mut [bool], f64) -> Estimate,
) -> ([Option<f64>; 4], [bool; 4]) {
    let mut out = [None; 4];
    let mut bound = [false; 4];
    let mut valid = work.valid.to_vec();
    let order = Method::ALL
        .into_iter()
        .enumerate()
        .filter(|(_, m)| *m != RACED)
        .chain(
            Method::ALL
                .into_iter()
                .enumerate()
                .filter(|(_, m)| *m == RACED),
        );
    for (i, method) in order {
        if !o.methods.contains(&method) {
            continue;
        }
        let limit = if method == RACED {
            // A method that never blends is never tried second, so it
            // counts only if it ranks first.
            let mut known: Vec<f64> = out.iter().flatten().copied().collect();
            known.sort_by(f64::total_cmp);
            known
                .get(usize::from(RACED.blends()))
                .copied()
                .unwrap_or(f64::INFINITY)
        } else {
            f64::INFINITY
        };
        match errors(method, &mut valid, limit) {
            Estimate::Errors(e) => out[i] = mean(&e),
            Estimate::AtLeast(b) => {
                out[i] = Some(b);
                bound[i] = true;
            }
        }
    }
    (out, bound)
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
        let m = Markers::at_100_hz(frames, count, &xyz, &valid);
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

    /// A trial of `count` markers on circles of different radii and
    /// speeds (each its own motion), `frames` frames at 100 Hz.
    fn circles(frames: usize, count: usize) -> (Vec<[f64; 3]>, Vec<bool>) {
        let mut xyz = Vec::with_capacity(frames * count);
        for f in 0..frames {
            for k in 0..count {
                let (r, w) = (50.0 + 40.0 * k as f64, 0.02 + 0.015 * k as f64);
                let t = f as f64 * w;
                xyz.push([r * t.cos() + 300.0 * k as f64, r * t.sin(), 10.0 * k as f64]);
            }
        }
        (xyz, vec![true; frames * count])
    }

    #[test]
    fn a_raced_estimate_stops_only_past_its_limit_and_bounds_the_full_mean() {
        let mut rng = Rng::new(11);
        for _ in 0..500 {
            let n = 1 + rng.below(8);
            let errors: Vec<Option<f64>> = (0..n)
                .map(|_| (rng.below(5) > 0).then(|| rng.below(1000) as f64 / 100.0))
                .collect();
            let filled: Vec<f64> = errors.iter().flatten().copied().collect();
            let full = mean(&filled);
            let limit = rng.below(600) as f64 / 100.0;
            let mut calls = 0;
            match raced(&errors, limit, |e| {
                calls += 1;
                *e
            }) {
                Estimate::Errors(e) => {
                    assert_eq!(e, filled);
                    assert_eq!(calls, n);
                }
                Estimate::AtLeast(b) => {
                    assert!(b > limit, "{b} {limit}");
                    assert!(b <= full.unwrap() + 1e-12, "{b} {full:?}");
                    assert!(calls < n);
                }
            }
        }
    }

    #[test]
    fn a_stopped_method_ranks_after_the_best_and_completes_to_the_full_estimate() {
        // Walking-like markers, each its own phase and amplitude: the
        // PCA (linear in the donors) is far better than pattern (one
        // donor's shape), which stops early.
        let (frames, count) = (400, 6);
        let mut xyz = Vec::with_capacity(frames * count);
        for f in 0..frames {
            let t = f as f64 * 0.01;
            for k in 0..count {
                let k = k as f64;
                xyz.push([
                    1000.0 * t + (20.0 + 5.0 * k) * (6.0 * t + 0.3 * k).sin() + 60.0 * k,
                    20.0 * (3.0 * t + k).cos() + 40.0 * (k % 2.0),
                    900.0 + (8.0 + 2.0 * k) * (6.0 * t + 0.5 * k).cos() + 15.0 * k,
                ]);
            }
        }
        let valid = vec![true; frames * count];
        let m = Markers::at_100_hz(frames, count, &xyz, &valid);
        let o = FillOptions::default();
        let mut stopped = 0;
        for marker in 0..count {
            for len in [10, 25, 50] {
                let e = marker_expected_errors(&m, &m, marker, len, &o, Side::Interior).unwrap();
                // The same probes measured in full, every method.
                let mut full = e;
                full.lower_bound = [true; 4];
                complete(&m, &m, marker, &o, Side::Interior, &mut full);
                assert_eq!(full.lower_bound, [false; 4]);
                let best = full
                    .errors
                    .iter()
                    .zip(Method::ALL)
                    .filter(|(_, m)| *m != RACED)
                    .filter_map(|(e, _)| *e)
                    .fold(f64::INFINITY, f64::min);
                for (i, method) in Method::ALL.into_iter().enumerate() {
                    if e.lower_bound[i] {
                        assert_eq!(method, RACED);
                        stopped += 1;
                        let (b, f) = (e.errors[i].unwrap(), full.errors[i].unwrap());
                        assert!(b <= f + 1e-12 && b > best, "{b} {f} {best}");
                        let mut done = e;
                        complete(&m, &m, marker, &o, Side::Interior, &mut done);
                        assert_eq!(done.errors, full.errors);
                    } else {
                        assert_eq!(e.errors[i], full.errors[i], "{method:?}");
                    }
                }
            }
        }
        assert!(stopped > 0, "pattern never stopped early");
    }

    #[test]
    fn a_method_that_fills_few_of_the_pooled_stretches_gets_no_pooled_estimate() {
        // 16 markers: 4 move as one rigid cluster, the others each on
        // their own (rigid, which needs three donors, can fill only the
        // cluster's stretches); then the same trial with every marker in a
        // rigid cluster of four.
        let (frames, count) = (400, 16);
        let build = |clusters: bool| {
            let mut xyz = Vec::with_capacity(frames * count);
            for f in 0..frames {
                let t = f as f64 * 0.01;
                for k in 0..count {
                    let c = if clusters || k < 4 { k / 4 } else { k };
                    let a = 0.7 * c as f64;
                    let (s, co) = ((3.0 * t + a).sin(), (3.0 * t + a).cos());
                    let off = [
                        30.0 * (k % 4) as f64,
                        20.0 * ((k + 1) % 3) as f64,
                        10.0 * k as f64,
                    ];
                    // A rigid rotation of the offset about z, the cluster's
                    // origin moving along its own path.
                    xyz.push([
                        1000.0 * t + 40.0 * s + co * off[0] - s * off[1] + 300.0 * c as f64,
                        25.0 * (2.0 * t + a).cos() + s * off[0] + co * off[1],
                        900.0 + 15.0 * co + off[2],
                    ]);
                }
            }
            xyz
        };
        let o = FillOptions::default();
        let rigid = Method::ALL
            .iter()
            .position(|m| *m == Method::Rigid)
            .unwrap();
        let pca = Method::ALL.iter().position(|m| *m == Method::Pca).unwrap();
        for (clusters, has_rigid) in [(false, false), (true, true)] {
            let xyz = build(clusters);
            let valid = vec![true; frames * count];
            let m = Markers::at_100_hz(frames, count, &xyz, &valid);
            let stretches = stretches_at(
                &m,
                40,
                probes_per_length(&m, 40, &o),
                PROBE_SEED,
                Side::Interior,
            );
            let mut work = valid.clone();
            let filled = stretches
                .iter()
                .filter(|g| {
                    probe_error_in(&m, Method::Rigid, &[(**g, g.first..g.last + 1)], &mut work)
                        .is_some()
                })
                .count();
            let e = expected_errors(&m, &m, 40, &o, Side::Interior);
            assert!(e.errors[pca].is_some());
            assert_eq!(
                e.errors[rigid].is_some(),
                has_rigid,
                "clusters {clusters}: rigid filled {filled} of {} stretches, {:?}",
                stretches.len(),
                e.errors
            );
            assert_eq!(
                (filled as f64) >= MIN_POOLED_SHARE * stretches.len() as f64,
                has_rigid
            );
        }
    }

    #[test]
    fn marker_probes_hide_the_gapped_marker_where_it_is_measured() {
        let (frames, count) = (300, 4);
        let (xyz, mut valid) = circles(frames, count);
        // Marker 1 missing over frames 100..160 (its real gap).
        for f in 100..160 {
            valid[f * count + 1] = false;
        }
        let m = Markers::at_100_hz(frames, count, &xyz, &valid);
        let p = marker_probes(&m, 1, 20, 6, 7, Side::Interior);
        assert_eq!(p.len(), 6, "{p:?}");
        for q in &p {
            assert_eq!(q.gap.marker, 1);
            assert_eq!(q.gap.len(), 20);
            assert_eq!(q.view, 0..frames);
            assert!(q.gap.first >= 10 && q.gap.last + 10 < frames);
            assert!(m.valid_over(1, q.gap.first - 2..q.gap.last + 3), "{q:?}");
        }
        // Spread over the trial: before and after the real gap.
        assert!(p.iter().any(|q| q.gap.last < 100) && p.iter().any(|q| q.gap.first >= 160));
        // One-sided at the start: the view begins at the probe, which the
        // marker's two next samples follow, in the half of the places
        // nearest the start.
        let s = marker_probes(&m, 1, 20, 3, 7, Side::Start);
        assert_eq!(s.len(), 3);
        for q in &s {
            assert_eq!(q.view, q.gap.first..frames);
            assert!(m.valid_over(1, q.gap.first..q.gap.last + 3));
            assert!(q.gap.first < frames / 2, "{q:?}");
        }
        let e = marker_probes(&m, 1, 20, 3, 7, Side::End);
        assert_eq!(e.len(), 3);
        for q in &e {
            assert_eq!(q.view, 0..q.gap.last + 1);
            assert!(m.valid_over(1, q.gap.first - 2..q.gap.last + 1));
            assert!(q.gap.first > frames / 2, "{q:?}");
        }
        // A marker measured only over 30 frames has no room for a 40-frame
        // probe: no stretch of it, and the estimate falls back to the
        // pooled probes.
        let mut sparse = valid.clone();
        for f in 0..frames {
            sparse[f * count + 3] = (200..230).contains(&f);
        }
        let m = Markers {
            valid: &sparse,
            ..m
        };
        assert!(marker_probes(&m, 3, 40, 6, 7, Side::Interior).is_empty());
        let o = FillOptions::default();
        let e = expected_errors_of(&m, &m, 3, 40, &o, Side::Interior);
        assert_eq!(e.source, ProbeSource::Pooled);
        assert!(e.probes > 0);
        let e = expected_errors_of(&m, &m, 1, 40, &o, Side::Interior);
        assert_eq!(e.source, ProbeSource::Marker);
        // Nor for a probe longer than a quarter of the frames it is
        // measured in (240 here): it would leave the methods far fewer to
        // train on than the real gap has.
        let e = expected_errors_of(&m, &m, 1, 61, &o, Side::Interior);
        assert_eq!(e.source, ProbeSource::Pooled);
        let e = expected_errors_of(&m, &m, 1, 60, &o, Side::Interior);
        assert_eq!(e.source, ProbeSource::Marker);
    }

    #[test]
    fn pca_probes_share_a_fit_within_the_budget_apart_and_with_the_same_donors() {
        let (frames, count) = (300, 5);
        let (xyz, valid) = circles(frames, count);
        let m = Markers::at_100_hz(frames, count, &xyz, &valid);
        let gap = |first: usize| Gap {
            marker: 1,
            first,
            last: first + 9,
        };
        let probes: Vec<Probe> = [20, 31, 100, 200]
            .map(|f| Probe {
                gap: gap(f),
                view: 0..frames,
            })
            .to_vec();
        // The second starts one frame after the first ends (the method's
        // end point there would be hidden): never in its group.
        assert_eq!(
            pca_probe_groups(&m, &probes, 30),
            vec![vec![0, 2, 3], vec![1]]
        );
        assert_eq!(
            pca_probe_groups(&m, &probes, 20),
            vec![vec![0, 2], vec![1, 3]]
        );
        // Marker 4 missing over the last probe: other donors, its own fit.
        let mut other = valid.clone();
        for f in 195..215 {
            other[f * count + 4] = false;
        }
        let o = Markers { valid: &other, ..m };
        assert_eq!(
            pca_probe_groups(&o, &probes, 30),
            vec![vec![0, 2], vec![1], vec![3]]
        );
        // One fit for a group: each gap's fill is the one fill_pca makes
        // of it alone with the group's gaps hidden, and its error the RMSE
        // of that fill against the measured samples.
        let mut hidden = valid.clone();
        for g in [gap(20), gap(100)] {
            for f in g.range() {
                hidden[f * count + 1] = false;
            }
        }
        let h = Markers {
            valid: &hidden,
            ..m
        };
        let (fills, _) = super::super::pca::fill_pca_together(&h, &[gap(20), gap(100)]).unwrap();
        assert_eq!(fills.len(), 2);
        for (g, fill) in [gap(20), gap(100)].iter().zip(&fills) {
            assert_eq!(&super::super::pca::fill_pca(&h, g).unwrap().0, fill);
        }
        let mut work = valid.clone();
        let errors = pca_probe_errors(&m, &probes[..3], 20, &mut work);
        assert_eq!(work, valid);
        assert_eq!(errors.len(), 3);
        assert_eq!(errors[0], rmse(&m, 1, 20..30, &fills[0]));
        assert_eq!(errors[2], rmse(&m, 1, 100..110, &fills[1]));
        assert!(errors.iter().all(|e| e.is_finite() && *e > 0.0));
    }

    #[test]
    fn a_probe_is_scored_in_its_view_and_the_workspace_comes_back_whole() {
        let (frames, count) = (240, 5);
        let (xyz, valid) = circles(frames, count);
        let m = Markers::at_100_hz(frames, count, &xyz, &valid);
        let mut work = valid.clone();
        // One-sided at the start of a view cut at frame 50: the spline,
        // which needs both sides, refuses; the same stretch inside the
        // whole trial it fills.
        let one_sided = Probe {
            gap: Gap {
                marker: 2,
                first: 50,
                last: 59,
            },
            view: 50..frames,
        };
        assert_eq!(
            probe_error_on(&m, Method::Spline, &one_sided, &mut work),
            None
        );
        assert_eq!(work, valid);
        let inside = Probe {
            view: 0..frames,
            ..one_sided.clone()
        };
        let e = probe_error_on(&m, Method::Spline, &inside, &mut work).unwrap();
        assert_eq!(work, valid);
        // Against an independent check: the error of the fill the spline
        // makes on the trial with those frames hidden, by hand.
        let mut hidden = valid.clone();
        for f in 50..60 {
            hidden[f * count + 2] = false;
        }
        let h = Markers {
            valid: &hidden,
            ..m
        };
        let (p, _) = Method::Spline.run(&h, &inside.gap).unwrap();
        let mut s = 0.0;
        for (q, f) in p.iter().zip(50..60) {
            let r = xyz[f * count + 2];
            s += (0..3).map(|k| (q[k] - r[k]).powi(2)).sum::<f64>();
        }
        assert!((e - (s / 10.0).sqrt()).abs() < 1e-12);
        assert!(e > 0.0);
        // The one-sided PCA fill is that of the trial rebuilt from frame
        // 50 on (copied, its first 10 samples of marker 2 hidden), scored
        // against the samples measured at frames 50-59.
        let e = probe_error_on(&m, Method::Pca, &one_sided, &mut work).unwrap();
        assert_eq!(work, valid);
        let cut: Vec<[f64; 3]> = xyz[50 * count..].to_vec();
        let mut cut_valid = vec![true; cut.len()];
        for f in 0..10 {
            cut_valid[f * count + 2] = false;
        }
        let c = Markers {
            frames: frames - 50,
            xyz: &cut,
            valid: &cut_valid,
            ..m
        };
        let g = Gap {
            marker: 2,
            first: 0,
            last: 9,
        };
        let (p, _) = Method::Pca.run(&c, &g).unwrap();
        let mut s = 0.0;
        for (q, f) in p.iter().zip(50..60) {
            let r = xyz[f * count + 2];
            s += (0..3).map(|k| (q[k] - r[k]).powi(2)).sum::<f64>();
        }
        assert!((e - (s / 10.0).sqrt()).abs() < 1e-12, "{e}");
    }
}
