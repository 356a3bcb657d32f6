//! The cascade: per gap, the method with the lowest error expected on this
//! trial for a gap of that length fills it. The expected errors come from
//! the trial itself, as in the self-test: measured stretches of about the
//! gap's length (lengths within a factor 1.5 share them) are hidden across
//! the trial's markers and filled by each method. That error is reported
//! as the gap's expected error.

use super::gaps::{Gap, find_gaps};
use super::guard::{Bounds, Implausible, bounds, check};
use super::markers::Markers;
use super::probes::{Side, expected_errors};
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

/// Length buckets of the expected-error table: lengths within a factor
/// 1.5 share their estimate.
fn bucket(len: usize) -> (i64, usize) {
    let b = ((len as f64).ln() / 1.5f64.ln()).round() as i64;
    (b, (1.5f64.powi(b as i32).round() as usize).max(1))
}

/// The expected errors of each method per length bucket and side of the
/// trial (an edge gap's from probes at the same edge).
type Table = std::collections::HashMap<(i64, Side), [Option<f64>; 4]>;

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
    let mut gaps = find_gaps(m);
    let mut order: Vec<usize> = (0..gaps.len()).collect();
    order.sort_by_key(|&i| (gaps[i].len(), i));
    let mut xyz = m.xyz.to_vec();
    let mut valid = m.valid.to_vec();
    // The bounds come from the measured samples only, never from fills.
    let limits = bounds(m);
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
            &mut table,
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
    table: &mut Table,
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
    let (key, len) = bucket(gap.len());
    let side = Side::of(&gap, work.frames);
    let expected = *table
        .entry((key, side))
        .or_insert_with(|| expected_errors(measured, len, o, side));
    let expected_of = |method: Method| {
        Method::ALL
            .iter()
            .position(|x| *x == method)
            .and_then(|i| expected[i])
    };
    // Tried in the order of their expected errors (a method without an
    // estimate last, ties in the cascade's order), until two fills are
    // plausible: only the best and the second can make the fill, so the
    // others need not run (the same fills, a tenth less time).
    let mut methods = o.methods.clone();
    methods.sort_by(|&a, &b| {
        let key = |m: Method| expected_of(m).unwrap_or(f64::INFINITY);
        key(a).total_cmp(&key(b))
    });
    let mut candidates: Vec<Filled> = Vec::new();
    let mut refusals: Vec<MethodRefusal> = Vec::new();
    let refuse = |method: Method, reason: String, implausible: Option<Implausible>| MethodRefusal {
        method,
        reason,
        implausible,
    };
    for method in methods {
        if candidates.len() == 2 {
            break;
        }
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
            expected_error_mm: expected_of(method),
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
        && b.method != Method::Pattern
        && second.method != Method::Pattern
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
            let m = Markers {
                frames,
                count,
                rate: 100.0,
                xyz: &xyz,
                valid: &valid,
                segments: &[],
            };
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
}
