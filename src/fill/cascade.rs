//! The cascade: per gap, the method with the lowest error expected on this
//! trial for a gap of that length fills it. The expected errors come from
//! the trial itself, as in the self-test: measured stretches of about the
//! gap's length (lengths within a factor 1.5 share them) are hidden across
//! the trial's markers and filled by each method. That error is reported
//! as the gap's expected error.

use super::gaps::{Gap, find_gaps};
use super::markers::Markers;
use super::probes::expected_errors;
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
}

/// Length buckets of the expected-error table: lengths within a factor
/// 1.5 share their estimate.
fn bucket(len: usize) -> (i64, usize) {
    let b = ((len as f64).ln() / 1.5f64.ln()).round() as i64;
    (b, (1.5f64.powi(b as i32).round() as usize).max(1))
}

/// Second method averaged in when its expected error is within this
/// factor of the best one's.
pub const BLEND_RATIO: f64 = 1.5;

/// Largest frame-to-frame displacement of `marker` over its measured
/// samples.
fn max_step(m: &Markers, marker: usize) -> f64 {
    (1..m.frames)
        .filter(|&f| m.is_valid(f, marker) && m.is_valid(f - 1, marker))
        .map(|f| {
            let (p, q) = (m.at(f, marker), m.at(f - 1, marker));
            ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
        })
        .fold(0.0, f64::max)
}

/// Whether a fill moves no faster than 1.5 times the fastest the marker
/// was measured (plus 2 mm a frame), joins at both ends included: a fill
/// that flies off is refused and the next method tried.
fn plausible(m: &Markers, gap: &Gap, p: &[[f64; 3]], limit: f64) -> bool {
    let mut prev = gap
        .first
        .checked_sub(1)
        .filter(|&f| m.is_valid(f, gap.marker))
        .map(|f| m.at(f, gap.marker));
    let next = Some(gap.last + 1)
        .filter(|&f| f < m.frames && m.is_valid(f, gap.marker))
        .map(|f| m.at(f, gap.marker));
    for q in p.iter().copied().chain(next) {
        if let Some(a) = prev {
            let d = ((q[0] - a[0]).powi(2) + (q[1] - a[1]).powi(2) + (q[2] - a[2]).powi(2)).sqrt();
            if d > limit || !d.is_finite() {
                return false;
            }
        }
        prev = Some(q);
    }
    true
}

/// Fills every gap of `m` it can, never touching a measured sample.
///
/// Shorter gaps are filled first, and their fills may serve as donors for
/// the longer gaps that follow (several markers hidden at once); measured
/// samples are never changed, and expected errors are estimated on the
/// measured data only.
pub fn fill(m: &Markers, o: &FillOptions) -> Vec<GapFill> {
    let max_frames = (o.max_gap_s * m.rate).round() as usize;
    let mut table: std::collections::HashMap<i64, [Option<f64>; 4]> =
        std::collections::HashMap::new();
    let mut gaps = find_gaps(m);
    let mut order: Vec<usize> = (0..gaps.len()).collect();
    order.sort_by_key(|&i| (gaps[i].len(), i));
    let mut xyz = m.xyz.to_vec();
    let mut valid = m.valid.to_vec();
    let limits: Vec<f64> = (0..m.count).map(|k| 1.5 * max_step(m, k) + 2.0).collect();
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
    table: &mut std::collections::HashMap<i64, [Option<f64>; 4]>,
    limit: f64,
) -> GapFill {
    let gap = *gap;
    if gap.len() == work.frames {
        return GapFill {
            gap,
            filled: None,
            refused: Some(Refusal::NoValidSample),
        };
    }
    if gap.len() > max_frames {
        return GapFill {
            gap,
            filled: None,
            refused: Some(Refusal::TooLong { max_s: o.max_gap_s }),
        };
    }
    let edge = gap.is_edge(work.frames);
    let (key, len) = bucket(gap.len());
    let expected = *table
        .entry(key)
        .or_insert_with(|| expected_errors(measured, len, o));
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
    let mut reasons = Vec::new();
    for method in methods {
        if candidates.len() == 2 {
            break;
        }
        if edge && !method.uses_donors() {
            reasons.push(format!("{}: {}", method.name(), Refusal::Edge));
            continue;
        }
        let (positions, donors) = match method.run(work, &gap) {
            Ok(p) => p,
            Err(e) => {
                reasons.push(format!("{}: {e}", method.name()));
                continue;
            }
        };
        if !plausible(work, &gap, &positions, limit) {
            reasons.push(format!(
                "{}: its fill moves faster than the marker ever does",
                method.name()
            ));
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
        for (p, q) in b.positions.iter_mut().zip(&second.positions) {
            for k in 0..3 {
                p[k] = (w1 * p[k] + w2 * q[k]) / (w1 + w2);
            }
        }
        for d in &second.donors {
            if !b.donors.contains(d) {
                b.donors.push(*d);
            }
        }
        b.blended = Some(second.method);
    }
    match best {
        Some(f) => GapFill {
            gap,
            filled: Some(f),
            refused: None,
        },
        None => GapFill {
            gap,
            filled: None,
            refused: Some(Refusal::NoMethod(reasons.join("; "))),
        },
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
