//! The cascade: per gap, the method with the lowest error expected on this
//! trial for a gap of that length fills it. The expected errors come from
//! the trial itself, as in the self-test: measured stretches of the gapped
//! marker itself, of the gap's length (a marker's gaps of lengths within a
//! factor 1.5 share them), one-sided at the same end for a gap touching
//! the trial's start or end, are hidden and filled by each method; a
//! marker measured too little for them gets stretches pooled across the
//! trial's markers, and the report says so. That error is reported as the
//! gap's expected error.

use super::gaps::{Gap, find_gaps};
use super::guard::{Bounds, Implausible, bounds_for, check};
use super::markers::Markers;
use super::probes::{
    Expected, ProbeSource, Side, complete, expected_errors, marker_expected_errors,
};
use super::{Method, Refusal};

/// How `fill` works.
#[derive(Clone, Debug)]
pub struct FillOptions {
    /// Longest gap filled, s.
    pub max_gap_s: f64,
    /// Methods allowed, in cascade order.
    pub methods: Vec<Method>,
    /// Measured stretches hidden per gap length to estimate each method's
    /// error on this trial.
    pub probes: usize,
}

impl Default for FillOptions {
    fn default() -> FillOptions {
        FillOptions {
            max_gap_s: 2.0,
            methods: Method::ALL.to_vec(),
            probes: 6,
        }
    }
}

/// A filled gap.
#[derive(Clone, Debug)]
pub struct Filled {
    /// The method chosen.
    pub method: Method,
    /// Donor markers it used.
    pub donors: Vec<usize>,
    /// Error expected from the probes, mm (None when no probe could be
    /// placed: the method was the only one to apply).
    pub expected_error_mm: Option<f64>,
    /// Whose stretches the expected errors were measured on: the gapped
    /// marker's own, or, for a marker measured too little, the pooled
    /// ones across the trial's markers.
    pub expected_from: ProbeSource,
    /// Positions over the gap.
    pub positions: Vec<[f64; 3]>,
    /// The second method averaged in, if any.
    pub blended: Option<Method>,
}

/// One gap and what the cascade did with it.
#[derive(Clone, Debug)]
pub struct GapFill {
    /// The gap.
    pub gap: Gap,
    /// The fill, or None.
    pub filled: Option<Filled>,
    /// Why it stays missing.
    pub refused: Option<Refusal>,
    /// The methods tried and refused on this gap (whether or not another
    /// one filled it), in the order tried.
    pub refusals: Vec<MethodRefusal>,
}

/// A method the cascade tried on a gap and did not keep.
#[derive(Clone, Debug)]
pub struct MethodRefusal {
    /// The method.
    pub method: Method,
    /// Why, in words.
    pub reason: String,
    /// When its fill broke the plausibility guard: the peaks against the
    /// marker's bounds.
    pub implausible: Option<Implausible>,
}

/// Length buckets of the expected-error table: a marker's gaps of lengths
/// within a factor 1.5 share their estimate.
fn bucket(len: usize) -> i64 {
    ((len as f64).ln() / 1.5f64.ln()).round() as i64
}

/// The expected errors of each method per marker, length bucket and side
/// of the trial (an edge gap's from one-sided probes at the same edge):
/// the first gap of a marker in a bucket (the shortest, as gaps are
/// filled shortest first) sets the probes' length, the others of that
/// marker and bucket share them.
type Table = std::collections::HashMap<(usize, i64, Side), Expected>;

/// The pooled estimates ([`ProbeSource::Pooled`]) per length bucket and
/// side of the trial: their stretches are spread over the trial's markers
/// whichever marker's gap asks, so the first gap of a bucket and side to
/// need one (the shortest) measures it and the gaps of other markers that
/// need one share it (three gapped markers paid it three times).
type PooledTable = std::collections::HashMap<(i64, Side), Expected>;

/// Second method averaged in when its expected error is within this
/// factor of the best one's.
pub const BLEND_RATIO: f64 = 1.5;

/// Fills every gap of `m` it can, never touching a measured sample.
///
/// Shorter gaps are filled first, and their fills may serve as donors for
/// the longer gaps that follow (several markers hidden at once); measured
/// samples are never changed, and expected errors are estimated on the
/// measured data only.
pub fn fill(m: &Markers, o: &FillOptions) -> Vec<GapFill> {
    let max_frames = (o.max_gap_s * m.rate).round() as usize;
    let mut table: Table = std::collections::HashMap::new();
    let mut pooled: PooledTable = std::collections::HashMap::new();
    let mut gaps = find_gaps(m);
    let mut order: Vec<usize> = (0..gaps.len()).collect();
    order.sort_by_key(|&i| (gaps[i].len(), i));
    let mut xyz = m.xyz.to_vec();
    let mut valid = m.valid.to_vec();
    // The bounds come from the measured samples only, never from fills.
    let mut gapped = vec![false; m.count];
    for g in &gaps {
        gapped[g.marker] = true;
    }
    let limits = bounds_for(m, |k| gapped[k]);
    let mut results: Vec<Option<GapFill>> = gaps.iter().map(|_| None).collect();
    for i in order {
        let gap = gaps[i];
        let work = Markers {
            xyz: &xyz,
            valid: &valid,
            ..*m
        };
        let result = fill_one(
            &work,
            m,
            &gap,
            o,
            max_frames,
            (&mut table, &mut pooled),
            limits[gap.marker],
        );
        if let Some(f) = &result.filled {
            for (p, fr) in f.positions.iter().zip(gap.range()) {
                xyz[fr * m.count + gap.marker] = *p;
                valid[fr * m.count + gap.marker] = true;
            }
        }
        results[i] = Some(result);
    }
    gaps.clear();
    results.into_iter().flatten().collect()
}

/// The cascade on one gap of `work` (measured samples plus the fills so
/// far); `measured` estimates the expected errors.
fn fill_one(
    work: &Markers,
    measured: &Markers,
    gap: &Gap,
    o: &FillOptions,
    max_frames: usize,
    (table, pooled): (&mut Table, &mut PooledTable),
    limit: Bounds,
) -> GapFill {
    let gap = *gap;
    if gap.len() == work.frames {
        return GapFill {
            gap,
            filled: None,
            refused: Some(Refusal::NoValidSample),
            refusals: Vec::new(),
        };
    }
    if gap.len() > max_frames {
        return GapFill {
            gap,
            filled: None,
            refused: Some(Refusal::TooLong { max_s: o.max_gap_s }),
            refusals: Vec::new(),
        };
    }
    let edge = gap.is_edge(work.frames);
    let key = bucket(gap.len());
    let side = Side::of(&gap, work.frames);
    let mut expected = *table.entry((gap.marker, key, side)).or_insert_with(|| {
        marker_expected_errors(work, measured, gap.marker, gap.len(), o, side).unwrap_or_else(
            || {
                *pooled
                    .entry((key, side))
                    .or_insert_with(|| expected_errors(work, measured, gap.len(), o, side))
            },
        )
    });
    let index = |method: Method| Method::ALL.iter().position(|x| *x == method);
    let expected_of = |e: &Expected, method: Method| index(method).and_then(|i| e.errors[i]);
    // Tried in the order of their expected errors (a method without an
    // estimate last, ties in the cascade's order), until two fills are
    // plausible: only the best and the second can make the fill, so the
    // others need not run (the same fills, a tenth less time).
    let rank = |e: &Expected, methods: &mut [Method]| {
        let key = |m: Method| {
            (
                expected_of(e, m).unwrap_or(f64::INFINITY),
                o.methods.iter().position(|x| *x == m),
            )
        };
        methods.sort_by(|&a, &b| {
            let (ka, kb) = (key(a), key(b));
            ka.0.total_cmp(&kb.0).then(ka.1.cmp(&kb.1))
        });
    };
    let mut methods = o.methods.clone();
    rank(&expected, &mut methods);
    let mut candidates: Vec<Filled> = Vec::new();
    let mut refusals: Vec<MethodRefusal> = Vec::new();
    let refuse = |method: Method, reason: String, implausible: Option<Implausible>| MethodRefusal {
        method,
        reason,
        implausible,
    };
    let mut next = 0;
    while next < methods.len() && candidates.len() < 2 {
        let method = methods[next];
        // The second fill only serves an average: none with a method that
        // never blends (so not tried as the second, and none tried beside
        // one chosen first).
        if let Some(first) = candidates.first() {
            if !first.method.blends() {
                break;
            }
            if !method.blends() {
                next += 1;
                continue;
            }
        }
        // A method whose probes stopped early is reached only when the
        // methods ranked before it were refused: measured in full now, on
        // the same probes, and the rest ranked again.
        if index(method).is_some_and(|i| expected.lower_bound[i]) {
            complete(work, measured, gap.marker, o, side, &mut expected);
            table.insert((gap.marker, key, side), expected);
            rank(&expected, &mut methods[next..]);
            continue;
        }
        next += 1;
        if edge && !method.uses_donors() {
            refusals.push(refuse(method, Refusal::Edge.to_string(), None));
            continue;
        }
        let (positions, donors) = match method.run(work, &gap) {
            Ok(p) => p,
            Err(e) => {
                refusals.push(refuse(method, e.to_string(), None));
                continue;
            }
        };
        // Judged against the measured samples next to the gap (`work`
        // holds only measured samples and earlier fills, and a gap's
        // neighbours are measured or the trial's ends).
        if let Err(e) = check(work, &gap, &positions, &limit) {
            refusals.push(refuse(method, e.to_string(), Some(e)));
            continue;
        }
        candidates.push(Filled {
            method,
            donors,
            expected_error_mm: expected_of(&expected, method),
            expected_from: expected.source,
            positions,
            blended: None,
        });
    }
    let mut best = candidates.first().cloned();
    // Two methods nearly as good make different errors: their average,
    // weighted by the inverse squared expected errors, is better than
    // either (measured by `poulaine bench fill`: a fifth lower at 0.1 s;
    // with pattern in the pair it was worse, so pattern is never blended).
    if let (Some(b), Some(second)) = (&mut best, candidates.get(1))
        && let (Some(e1), Some(e2)) = (b.expected_error_mm, second.expected_error_mm)
        && e2 <= BLEND_RATIO * e1
        && e1 > 0.0
        && b.method.blends()
        && second.method.blends()
    {
        let (w1, w2) = (1.0 / (e1 * e1), 1.0 / (e2 * e2));
        let mut blend = b.positions.clone();
        for (p, q) in blend.iter_mut().zip(&second.positions) {
            for k in 0..3 {
                p[k] = (w1 * p[k] + w2 * q[k]) / (w1 + w2);
            }
        }
        // The average of two plausible fills moves no faster than the
        // faster of them (the triangle inequality), but checked all the
        // same: the guard is the last word on what is written.
        if check(work, &gap, &blend, &limit).is_ok() {
            b.positions = blend;
            for d in &second.donors {
                if !b.donors.contains(d) {
                    b.donors.push(*d);
                }
            }
            b.blended = Some(second.method);
        }
    }
    match best {
        Some(f) => GapFill {
            gap,
            filled: Some(f),
            refused: None,
            refusals,
        },
        None => {
            let reasons: Vec<String> = refusals
                .iter()
                .map(|r| format!("{}: {}", r.method.name(), r.reason))
                .collect();
            GapFill {
                gap,
                filled: None,
                refused: Some(Refusal::NoMethod(reasons.join("; "))),
                refusals,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    #[test]
    fn random_trials_never_panic_and_fills_stay_in_their_gaps() {
        for seed in 0..150u64 {
            let mut rng = Rng::new(seed);
            let frames = 1 + rng.below(120);
            let count = rng.below(7);
            let kind = rng.below(4);
            let xyz: Vec<[f64; 3]> = (0..frames * count)
                .map(|i| match kind {
                    // Constant markers (no variance at all).
                    0 => [1.0, 2.0, 3.0],
                    // Markers moving together (rigid, collinear).
                    1 => {
                        let f = (i / count.max(1)) as f64;
                        [f, 2.0 * f, (i % count.max(1)) as f64]
                    }
                    // Noise.
                    2 => [rng.normal() * 100.0, rng.normal(), rng.normal() * 1e6],
                    // Smooth motion.
                    _ => {
                        let f = (i / count.max(1)) as f64 * 0.05;
                        let k = (i % count.max(1)) as f64;
                        [f.sin() * 100.0 + k * 50.0, f.cos() * 80.0, k * 30.0 + f]
                    }
                })
                .collect();
            let valid: Vec<bool> = (0..frames * count).map(|_| rng.uniform() > 0.3).collect();
            let m = Markers::at_100_hz(frames, count, &xyz, &valid);
            for g in fill(&m, &FillOptions::default()) {
                assert!(g.gap.last < frames);
                for f in g.gap.range() {
                    assert!(!m.is_valid(f, g.gap.marker), "a gap over a measured sample");
                }
                if let Some(filled) = g.filled {
                    assert_eq!(filled.positions.len(), g.gap.len());
                    assert!(
                        filled
                            .positions
                            .iter()
                            .all(|p| p.iter().all(|x| x.is_finite()))
                    );
                }
            }
        }
    }

    /// Six markers moving together along a smooth path over 400 frames
    /// at 100 Hz, marker 0 with `noise` mm of (seeded) measurement noise,
    /// the others with 0.1 mm.
    fn walk(noise: f64) -> (Vec<[f64; 3]>, Vec<bool>) {
        let (frames, count) = (400, 6);
        let mut rng = Rng::new(3);
        let mut xyz = Vec::with_capacity(frames * count);
        for f in 0..frames {
            let t = f as f64 * 0.01;
            for k in 0..count {
                let sd = if k == 0 { noise } else { 0.1 };
                let o = [
                    60.0 * (k % 3) as f64,
                    40.0 * (k / 3) as f64,
                    15.0 * k as f64,
                ];
                xyz.push([
                    1000.0 * t + 30.0 * (6.0 * t).sin() + o[0] + sd * rng.normal(),
                    20.0 * (3.0 * t + k as f64).cos() + o[1] + sd * rng.normal(),
                    900.0 + 10.0 * (6.0 * t).cos() + o[2] + sd * rng.normal(),
                ]);
            }
        }
        (xyz, vec![true; frames * count])
    }

    #[test]
    fn each_gap_is_estimated_on_its_own_marker() {
        // Marker 0 is measured with 4 mm of noise, marker 3 with 0.1:
        // hidden stretches of marker 0 cannot be filled closer than its
        // noise to what was measured, marker 3's can. One estimate pooled
        // over the markers would give both gaps about the same figure.
        let (xyz, mut valid) = walk(4.0);
        let count = 6;
        for f in 150..160 {
            valid[f * count] = false;
            valid[(f + 100) * count + 3] = false;
        }
        let m = Markers {
            frames: 400,
            count,
            rate: 100.0,
            xyz: &xyz,
            valid: &valid,
            segments: &[],
        };
        let fills = fill(&m, &FillOptions::default());
        let of = |marker: usize| {
            let g = fills.iter().find(|g| g.gap.marker == marker).unwrap();
            g.filled.clone().unwrap()
        };
        let (noisy, clean) = (of(0), of(3));
        let (en, ec) = (
            noisy.expected_error_mm.unwrap(),
            clean.expected_error_mm.unwrap(),
        );
        // RMSE against samples with 4 mm of noise per axis: at least the
        // noise's 4·√3 ≈ 6.9 mm less what a fill could follow of it.
        assert!(en > 4.0, "noisy marker expected {en} mm");
        assert!(ec < 1.0, "clean marker expected {ec} mm");
        assert_eq!(noisy.expected_from, ProbeSource::Marker);
        assert_eq!(clean.expected_from, ProbeSource::Marker);
    }

    #[test]
    fn an_edge_gap_is_estimated_on_one_sided_probes_of_its_marker() {
        let (xyz, mut valid) = walk(0.3);
        let count = 6;
        // Marker 2 missing over the first 20 frames.
        for f in 0..20 {
            valid[f * count + 2] = false;
        }
        let m = Markers {
            frames: 400,
            count,
            rate: 100.0,
            xyz: &xyz,
            valid: &valid,
            segments: &[],
        };
        let o = FillOptions::default();
        let fills = fill(&m, &o);
        assert_eq!(fills.len(), 1);
        let f = fills[0].filled.clone().unwrap();
        assert!(f.method.uses_donors());
        assert_eq!(f.expected_from, ProbeSource::Marker);
        // The probes: stretches of marker 2 alone, each the first frames
        // of a trial cut where it starts.
        let probes = super::super::probes::marker_probes(&m, 2, 20, o.probes, 0xf111, Side::Start);
        assert!(probes.len() >= 2);
        assert!(
            probes
                .iter()
                .all(|p| p.gap.marker == 2 && p.view.start == p.gap.first && p.view.end == 400)
        );
        // Its expected error is the mean of that method's errors on them,
        // recomputed here probe by probe, and not the interior estimate.
        let mut work = valid.clone();
        let e: Vec<f64> = probes
            .iter()
            .filter_map(|p| super::super::probes::probe_error_on(&m, f.method, p, &mut work))
            .collect();
        let mean = e.iter().sum::<f64>() / e.len() as f64;
        assert!((f.expected_error_mm.unwrap() - mean).abs() < 1e-12);
        let i = Method::ALL.iter().position(|x| *x == f.method).unwrap();
        let interior = super::super::probes::expected_errors_of(&m, &m, 2, 20, &o, Side::Interior)
            .errors[i]
            .unwrap();
        assert!((interior - mean).abs() > 1e-9, "{interior} {mean}");
    }
}
