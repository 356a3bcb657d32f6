//! The gap-filling evaluation (`poulaine bench fill`): on complete trials,
//! hide one marker over a random window of 0.1, 0.25, 0.5, 1 or 2 s (and,
//! separately, three markers of different segments over overlapping
//! windows), never within 10 frames of either end; and, as a third
//! scenario, one marker from the first frame or up to the last; fill;
//! RMSE over the hidden samples against what was measured. The cascade is
//! compared with each method alone, the time of each cascade fill is
//! measured, and the cascade's expected errors are set against the
//! errors it made (per method it chose).

use std::time::Instant;

use serde::Serialize;

use super::cascade::{FillOptions, fill};
use super::markers::Markers;
use super::{Gap, Method};
use crate::rng::Rng;

/// Gap lengths of the evaluation, s.
pub const LENGTHS_S: [f64; 5] = [0.1, 0.25, 0.5, 1.0, 2.0];

/// One line of the evaluation: a scenario, a length and a method.
#[derive(Clone, Debug, Serialize)]
pub struct EvalRow {
    /// "single" (one marker) or "triple" (three markers of three segments).
    pub scenario: String,
    /// Gap length, s.
    pub length_s: f64,
    /// "cascade" or a method name.
    pub method: String,
    /// Windows filled (of those tried).
    pub filled: usize,
    /// Windows tried.
    pub tried: usize,
    /// Mean RMSE over the windows, mm.
    pub mean_rmse_mm: f64,
    /// Mean time of one fill of the whole trial, ms (cascade only).
    pub mean_ms: Option<f64>,
    /// The cascade's expected errors against the errors it made, per
    /// method chosen (cascade only; empty for a method alone).
    pub honesty: Vec<Honesty>,
}

/// Actual against expected errors of the gaps one method filled in the
/// cascade (blends counted under their first method).
#[derive(Clone, Debug, Serialize)]
pub struct Honesty {
    /// The method the cascade chose.
    pub method: String,
    /// Gaps it filled with an expected error.
    pub gaps: usize,
    /// Of those, the gaps whose estimate came from the pooled fallback
    /// (the gapped marker measured too little for its own probes).
    pub pooled: usize,
    /// Mean RMSE of those gaps, mm.
    pub actual_mm: f64,
    /// Mean expected error of those gaps, mm.
    pub expected_mm: f64,
    /// actual / expected (the goal: within 0.5-2).
    pub ratio: f64,
}

/// Segments from the data alone, for picking markers of different
/// segments: markers whose distance stays within 2 × [`RIGID_SD_MM`] (SD)
/// are joined, and joined groups merge (union-find). A hinge marker joins
/// both its segments into one group, which only makes the choice of three
/// markers of different groups stricter.
///
/// [`RIGID_SD_MM`]: super::rigid::RIGID_SD_MM
pub fn rigid_groups(m: &Markers) -> Vec<Option<usize>> {
    let mut parent: Vec<usize> = (0..m.count).collect();
    fn root(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    for a in 0..m.count {
        for b in a + 1..m.count {
            if super::rigid::distance_sd(m, a, b)
                .is_some_and(|sd| sd < 2.0 * super::rigid::RIGID_SD_MM)
            {
                let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
                parent[ra.max(rb)] = ra.min(rb);
            }
        }
    }
    (0..m.count).map(|i| Some(root(&mut parent, i))).collect()
}

/// The evaluation of `m`: `windows` random windows per length and
/// scenario; `segment` gives each marker's segment (None: every marker its
/// own segment).
pub fn evaluate(m: &Markers, segment: &[Option<usize>], windows: usize, seed: u64) -> Evaluation {
    let mut rows = Vec::new();
    let mut drawn = Vec::new();
    let mut rng = Rng::new(seed);
    for scenario in ["single", "triple", "edge"] {
        let count = if scenario == "triple" { 3 } else { 1 };
        let edge = scenario == "edge";
        for &length_s in &LENGTHS_S {
            let len = ((length_s * m.rate).round() as usize).max(1);
            if m.count == 0 || m.frames < len + 2 * 10 + len / 2 + 1 {
                continue;
            }
            // The windows: `count` markers of distinct segments (edge: one
            // marker from the first frame, or up to the last, in turn).
            let mut trials: Vec<Vec<Gap>> = Vec::new();
            for w in 0..windows {
                let mut gaps: Vec<Gap> = Vec::new();
                let start = if edge {
                    if w % 2 == 0 { 0 } else { m.frames - len }
                } else {
                    10 + rng.below(m.frames - 20 - len - len / 2)
                };
                for _attempt in 0..100 {
                    if gaps.len() == count {
                        break;
                    }
                    let marker = rng.below(m.count);
                    let seg = segment[marker].unwrap_or(usize::MAX - marker);
                    if gaps.iter().any(|g| {
                        g.marker == marker
                            || segment[g.marker].unwrap_or(usize::MAX - g.marker) == seg
                    }) {
                        continue;
                    }
                    let first = start
                        + if gaps.is_empty() {
                            0
                        } else {
                            rng.below(len / 2 + 1)
                        };
                    gaps.push(Gap {
                        marker,
                        first,
                        last: first + len - 1,
                    });
                }
                if gaps.len() == count
                    && gaps
                        .iter()
                        .all(|g| m.valid_over(g.marker, g.first..g.last + 1))
                {
                    trials.push(gaps);
                }
            }
            let mut cascade_rmse = Vec::with_capacity(trials.len());
            let mut methods: Vec<Option<Method>> = vec![None];
            methods.extend(Method::ALL.into_iter().map(Some));
            for method in methods {
                let mut errors = Vec::new();
                let mut times = Vec::new();
                // (method chosen, expected, actual, pooled estimate) of each
                // cascade fill.
                let mut judged: Vec<Judged> = Vec::new();
                for gaps in &trials {
                    let mut valid = m.valid.to_vec();
                    for g in gaps {
                        for f in g.range() {
                            valid[f * m.count + g.marker] = false;
                        }
                    }
                    let hidden = Markers {
                        valid: &valid,
                        ..*m
                    };
                    let mut sq = 0.0;
                    let mut n = 0usize;
                    let mut complete = true;
                    let fills: Vec<(Gap, Option<Vec<[f64; 3]>>)> = match method {
                        None => {
                            let o = FillOptions::default();
                            let t0 = Instant::now();
                            let out = fill(&hidden, &o);
                            times.push(t0.elapsed().as_secs_f64() * 1000.0);
                            for g in &out {
                                if let Some(f) = &g.filled
                                    && let Some(e) = f.expected_error_mm
                                {
                                    let actual = super::probes::rmse(
                                        m,
                                        g.gap.marker,
                                        g.gap.first..g.gap.last + 1,
                                        &f.positions,
                                    );
                                    judged.push((
                                        f.method,
                                        e,
                                        actual,
                                        f.expected_from == super::probes::ProbeSource::Pooled,
                                    ));
                                }
                            }
                            out.into_iter()
                                .map(|g| (g.gap, g.filled.map(|f| f.positions)))
                                .collect()
                        }
                        Some(method) => gaps
                            .iter()
                            .map(|g| (*g, method.run(&hidden, g).ok().map(|p| p.0)))
                            .collect(),
                    };
                    for (g, p) in fills {
                        let Some(p) = p else {
                            complete = false;
                            continue;
                        };
                        for (q, f) in p.iter().zip(g.range()) {
                            let r = m.at(f, g.marker);
                            sq += (q[0] - r[0]).powi(2)
                                + (q[1] - r[1]).powi(2)
                                + (q[2] - r[2]).powi(2);
                            n += 1;
                        }
                    }
                    let rmse = (complete && n > 0).then(|| (sq / n as f64).sqrt());
                    if method.is_none() {
                        cascade_rmse.push(rmse);
                    }
                    errors.extend(rmse);
                }
                rows.push(EvalRow {
                    scenario: scenario.to_string(),
                    length_s,
                    method: method.map_or("cascade", Method::name).to_string(),
                    filled: errors.len(),
                    tried: trials.len(),
                    mean_rmse_mm: if errors.is_empty() {
                        f64::NAN
                    } else {
                        errors.iter().sum::<f64>() / errors.len() as f64
                    },
                    mean_ms: (!times.is_empty())
                        .then(|| times.iter().sum::<f64>() / times.len() as f64),
                    honesty: honesty(&judged),
                });
            }
            drawn.push(EvalWindows {
                scenario: scenario.to_string(),
                length_s,
                windows: trials,
                cascade_rmse_mm: cascade_rmse,
            });
        }
    }
    Evaluation {
        rows,
        windows: drawn,
    }
}

/// The windows of one line of the evaluation (a scenario and a length),
/// so that other fillers can be scored on the very gaps the cascade was
/// (`poulaine bench fill --gaps-out`, `tools/fill_peers.py`).
#[derive(Clone, Debug, Serialize)]
pub struct EvalWindows {
    /// "single", "triple" or "edge".
    pub scenario: String,
    /// Gap length, s.
    pub length_s: f64,
    /// Each window's hidden stretches (markers index into the evaluated
    /// markers, frames 0-based).
    pub windows: Vec<Vec<Gap>>,
    /// The cascade's RMSE on each window, mm (None: not every stretch
    /// filled).
    pub cascade_rmse_mm: Vec<Option<f64>>,
}

/// The whole evaluation of one trial: its lines, and the windows they
/// were scored on.
#[derive(Clone, Debug)]
pub struct Evaluation {
    /// One line per scenario, length and method.
    pub rows: Vec<EvalRow>,
    /// The windows of each scenario and length.
    pub windows: Vec<EvalWindows>,
}

/// One cascade fill judged: the method chosen, its expected and actual
/// errors (mm), and whether the estimate was the pooled fallback.
type Judged = (Method, f64, f64, bool);

/// Per method chosen: mean actual and expected errors, and their ratio.
fn honesty(judged: &[Judged]) -> Vec<Honesty> {
    Method::ALL
        .into_iter()
        .filter_map(|method| {
            let of: Vec<&Judged> = judged.iter().filter(|j| j.0 == method).collect();
            if of.is_empty() {
                return None;
            }
            let n = of.len() as f64;
            let expected = of.iter().map(|j| j.1).sum::<f64>() / n;
            let actual = of.iter().map(|j| j.2).sum::<f64>() / n;
            Some(Honesty {
                method: method.name().to_string(),
                gaps: of.len(),
                pooled: of.iter().filter(|j| j.3).count(),
                actual_mm: actual,
                expected_mm: expected,
                ratio: if expected > 0.0 {
                    actual / expected
                } else {
                    f64::INFINITY
                },
            })
        })
        .collect()
}
