//! Timing the interpolated poulaine by the speed profile (paper §3.3):
//! the arc length travelled by t* is s*(t*) = ∫₀^t* v*, mapped onto the
//! curve's own arc length from P1, so that the ankle runs the loop at the
//! profile's speed whatever the loop's parametrisation.

use crate::curve::{HermiteLoop, chebyshev};
use crate::profile;
use crate::regression::LinearModel;

use super::interpolate::{Hypotheses, Posture, StoredWalk};

/// Points per segment of the arc-length table.
const TABLE: usize = 2000;

/// How the interpolated poulaine is timed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Timing {
    /// The paper's: one whole-cycle profile v*(t*), the database's mean,
    /// run along the whole loop from P1.
    Paper,
    /// Per segment (the paper's outlook): each segment P(k)→P(k+1) takes
    /// a share of the cycle and runs at a profile of its own, both
    /// predicted from the walks by regression on the walking speed over
    /// √(g · leg length), the stride over the leg length, the loop's arc
    /// shares and (as far as the pool bears them out) the width and the
    /// posture; P1..P4 fall at their predicted instants.
    Segments,
}

impl Timing {
    /// Its name in reports and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Timing::Paper => "paper",
            Timing::Segments => "segments",
        }
    }
}

/// Standard gravity, m/s², for the dimensionless speed.
pub const G: f64 = 9.81;

/// The dimensionless speed v / √(g · L) of a walk at `speed_m_s` on legs
/// of `leg_mm` (femur plus tibia): walks of geometrically similar bodies
/// at one value are dynamically similar (Alexander's hypothesis).
pub fn dimensionless_speed(speed_m_s: f64, leg_mm: f64) -> f64 {
    speed_m_s / (G * leg_mm / 1000.0).sqrt()
}

/// What the per-segment timing is conditioned on, for a walk of
/// hypotheses `h` at `speed_m_s` along the loop `model`: the
/// dimensionless speed v / √(g · L) and the stride (the paper's step
/// length, the foot's travel over one cycle) over the leg length L, the
/// two that set a walk's duty factor across body sizes, and the loop's
/// [`arc_shares`] of its first three segments (the fourth is the rest):
/// at one speed along the loop a segment's time share would be its
/// share of the path, and what the regression learns is how far each
/// segment's share departs from it. For a synthesis the loop is the
/// interpolated one, for a stored walk its own.
///
/// The arc shares were added at stop 20 (docs/validate.md, "The timing
/// shares on the loop's arc shares"): leave-subject-out on two synthetic
/// populations, the poulaine RMS 11.7 → 10.4 mm and the timing 8.6–8.7 →
/// 7.0–7.1 mm; on
/// the real captures the timing 11.4–11.9 → 9.9–10.4 mm and the hip and
/// knee slightly better, the poulaine 0.5–1.1 mm worse. The width and
/// the posture are secondary features, under a ridge the pool chooses
/// ([`predict_segment_timing`]).
pub fn timing_features(h: &Hypotheses, speed_m_s: f64, model: &HermiteLoop) -> Vec<f64> {
    features_with(h, speed_m_s, &arc_shares(model))
}

/// [`timing_features`] with the loop's [`arc_shares`] already known.
fn features_with(h: &Hypotheses, speed_m_s: f64, arc: &[f64; 4]) -> Vec<f64> {
    let leg = h.femur_mm + h.tibia_mm;
    vec![
        dimensionless_speed(speed_m_s, leg),
        h.step_length_mm / leg,
        arc[0],
        arc[1],
        arc[2],
    ]
}

/// Each segment's share of `model`'s arc length (P1→P2 .. P4→P1), by
/// chords over 64 steps of each segment's parameter; a quarter each for
/// a loop of no length.
pub fn arc_shares(model: &HermiteLoop) -> [f64; 4] {
    const STEPS: usize = 64;
    let mut a = [0.0; 4];
    for (k, length) in a.iter_mut().enumerate() {
        let mut last = model.point(k, 0.0);
        for j in 1..=STEPS {
            let p = model.point(k, j as f64 / STEPS as f64);
            *length += (0..3).map(|i| (p[i] - last[i]).powi(2)).sum::<f64>().sqrt();
            last = p;
        }
    }
    let total: f64 = a.iter().sum();
    if total.is_finite() && total > 0.0 {
        a.map(|x| x / total)
    } else {
        [0.25; 4]
    }
}

/// The [`timing_features`] of stored walk `w`; None without a step
/// length, a speed or a segment profile.
fn walk_features(w: &StoredWalk) -> Option<Vec<f64>> {
    let step = w.step_length_mm?;
    if !(w.speed_m_s.is_finite() && w.speed_m_s > 0.0)
        || w.v_star_segments.iter().any(|s| s.len() != profile::GRID)
    {
        return None;
    }
    let h = Hypotheses {
        femur_mm: w.femur_mm,
        tibia_mm: w.tibia_mm,
        step_length_mm: step,
        step_width_mm: w.step_width_mm,
        posture: Posture::Distance(w.posture_mm),
    };
    Some(features_with(&h, w.speed_m_s, &w.arc_shares))
}

/// A cycle's timing by segment: each segment's share of the cycle (P1 at
/// t* = 0, P(k+1) at the sum of the first k+1 shares) and its
/// dimensionless speed over its own time, on [`profile::grid`].
#[derive(Clone, Debug, PartialEq)]
pub struct SegmentTiming {
    /// Shares of the cycle's duration, P1→P2 .. P4→P1; positive, sum 1.
    pub shares: [f64; 4],
    /// v* of each segment over its own time and path, on the grid.
    pub profiles: [Vec<f64>; 4],
}

/// Least share a segment is given, whatever the regression says.
const MIN_SHARE: f64 = 0.02;

/// Four regressed time shares made usable: each at least 0.02,
/// then scaled to sum to 1. The per-segment timing's shares and the
/// regressed model's spans both pass through it.
pub fn normalised_shares(raw: [f64; 4]) -> [f64; 4] {
    let mut shares = raw.map(|s| s.max(MIN_SHARE));
    let total: f64 = shares.iter().sum();
    shares.iter_mut().for_each(|s| *s /= total);
    shares
}

/// The ridge of the timing regressions on their primary features
/// ([`timing_features`], standardised): small, so a feature the pool
/// spans is used and one it does not is dropped.
const RIDGE: f64 = 1e-3;

/// The ridges the timing's secondary features are offered (standardised),
/// from kept whole to shrunk away.
const TIMING_RIDGES: [f64; 8] = [1e-5, 1e-4, 1e-3, 1e-2, 0.1, 1.0, 10.0, 100.0];

/// The secondary features of the per-segment timing, for a walk of
/// dimensionless hypotheses `regression` (those of
/// [`super::interpolate::hypotheses_features`]: stride / leg, width / leg,
/// then the posture): the width and the posture, the stride being a
/// primary feature already.
fn posture_features(regression: &[f64]) -> &[f64] {
    regression.get(1..).unwrap_or(&[])
}

/// The per-segment timing predicted for a walk of hypotheses `h` at
/// `speed_m_s` along the loop `model` (the interpolated one) from
/// `walks`: each share and each profile value regressed on the
/// [`timing_features`] over the walks that have them, and on the walk's
/// width and posture (in the kind `h` gives it) with every second-order
/// product of the lot, those under a ridge the pool chooses by leaving
/// its subjects out ([`crate::regression::choose_ridge_by_groups`] on the
/// shares). A pool whose law of timing depends on posture (a stance share
/// drawn with it) keeps them; a few walks of many labs shrink them away.
/// When no walk has a posture of `h`'s kind, the primary features alone
/// (linear, as before stop 21). None when no walk has them.
///
/// The features are clamped to the pool's range first
/// ([`crate::regression::clamp_to_range`]), as the model regression's
/// are: beyond the pool the timing is the edge's, not a parabola's (nor a
/// line's: a linear term fitted beside a square compensates it, and
/// alone it runs off).
pub fn predict_segment_timing(
    walks: &[&StoredWalk],
    h: &Hypotheses,
    speed_m_s: f64,
    model: &HermiteLoop,
) -> Option<SegmentTiming> {
    let primary = timing_features(h, speed_m_s, model);
    let p =
        predict_with_posture(walks, h, &primary).or_else(|| predict_primary(walks, &primary))?;
    let shares = normalised_shares(std::array::from_fn(|k| p[k]));
    let g = profile::GRID;
    let profiles = std::array::from_fn(|k| p[4 + k * g..4 + (k + 1) * g].to_vec());
    Some(SegmentTiming { shares, profiles })
}

/// What the timing regressions predict: the four shares, then the four
/// profiles on the grid, one after the other.
fn timing_outputs(w: &StoredWalk) -> Vec<f64> {
    let mut o = w.model.spans.to_vec();
    for s in &w.v_star_segments {
        o.extend_from_slice(s);
    }
    o
}

/// [`predict_segment_timing`] on the primary features alone, linear.
fn predict_primary(walks: &[&StoredWalk], asked: &[f64]) -> Option<Vec<f64>> {
    let (x, y): (Vec<Vec<f64>>, Vec<Vec<f64>>) = walks
        .iter()
        .filter_map(|w| Some((walk_features(w)?, timing_outputs(w))))
        .unzip();
    Some(LinearModel::fit(&x, &y, None, RIDGE)?.predict(asked))
}

/// [`predict_segment_timing`] on the primary features, the width and the
/// posture and their second-order products; None when no walk of
/// `walks` has a posture of `h`'s kind.
fn predict_with_posture(
    walks: &[&StoredWalk],
    h: &Hypotheses,
    primary: &[f64],
) -> Option<Vec<f64>> {
    let mut groups: Vec<&str> = Vec::new();
    let (x, y): (Vec<Vec<f64>>, Vec<Vec<f64>>) = walks
        .iter()
        .filter_map(|w| {
            let mut f = walk_features(w)?;
            let regression = super::interpolate::walk_features(w, &h.posture)?;
            f.extend_from_slice(posture_features(&regression));
            groups.push(w.subject.as_deref().unwrap_or(&w.trial));
            Some((f, timing_outputs(w)))
        })
        .unzip();
    if x.is_empty() {
        return None;
    }
    let mut asked = primary.to_vec();
    asked.extend_from_slice(posture_features(&super::interpolate::hypotheses_features(
        h,
    )));
    let expanded: Vec<Vec<f64>> = x
        .iter()
        .map(|f| crate::regression::with_quadratic_terms(f))
        .collect();
    let shares: Vec<Vec<f64>> = y.iter().map(|o| o[..4].to_vec()).collect();
    let fit = crate::regression::fit_with_chosen_ridge(
        &expanded,
        &y,
        &shares,
        &groups,
        (RIDGE, primary.len()),
        &TIMING_RIDGES,
    )?;
    let features =
        crate::regression::with_quadratic_terms(&crate::regression::clamp_to_range(&x, &asked));
    Some(fit.predict(&features))
}

/// The loop's points at `frames` instants t* = i / frames of one cycle
/// timed by segment: segment k runs from the sum of the shares before it
/// for its share, its arc length following the cumulative integral of
/// its profile (clamped at 0, normalised to 1), so that P1..P4 fall at the
/// shares' instants whatever the profiles.
pub fn timed_loop_segments(model: &HermiteLoop, t: &SegmentTiming, frames: usize) -> Vec<[f64; 3]> {
    let frames = frames.max(1);
    // Per segment: arc length at u = j / TABLE.
    let tables: [Vec<f64>; 4] = std::array::from_fn(|k| {
        let mut s = 0.0;
        let mut prev = model.point(k, 0.0);
        let mut out = Vec::with_capacity(TABLE + 1);
        out.push(0.0);
        for j in 1..=TABLE {
            let p = model.point(k, j as f64 / TABLE as f64);
            s += (0..3).map(|a| (p[a] - prev[a]).powi(2)).sum::<f64>().sqrt();
            out.push(s);
            prev = p;
        }
        out
    });
    // Per segment: the cumulative integral of its profile on the grid.
    let cumulative: [Vec<f64>; 4] = std::array::from_fn(|k| {
        let v = &t.profiles[k];
        let n = v.len();
        let mut c = vec![0.0; n.max(1)];
        for i in 1..n {
            c[i] = c[i - 1] + (v[i - 1].max(0.0) + v[i].max(0.0)) / 2.0;
        }
        c
    });
    let mut starts = [0.0; 5];
    for k in 0..4 {
        starts[k + 1] = starts[k] + t.shares[k];
    }
    (0..frames)
        .map(|f| {
            let time = f as f64 / frames as f64 * starts[4];
            let k = (0..4).rfind(|&k| time >= starts[k]).unwrap_or(0);
            let u = ((time - starts[k]) / t.shares[k]).clamp(0.0, 1.0);
            let c = &cumulative[k];
            let fraction = if c.len() > 1 && c[c.len() - 1] > 0.0 {
                let x = u * (c.len() - 1) as f64;
                let i = (x.floor() as usize).min(c.len() - 2);
                (c[i] + (c[i + 1] - c[i]) * (x - i as f64)) / c[c.len() - 1]
            } else {
                u
            };
            let table = &tables[k];
            let target = fraction * table[TABLE];
            let j = table.partition_point(|&s| s < target).clamp(1, TABLE);
            let (s0, s1) = (table[j - 1], table[j]);
            let w = if s1 > s0 {
                (target - s0) / (s1 - s0)
            } else {
                0.0
            };
            model.point(k, (j as f64 - 1.0 + w) / TABLE as f64)
        })
        .collect()
}

/// How a synthesis times its poulaine: what [`Timing`] chose, with its
/// data.
#[derive(Clone, Debug, PartialEq)]
pub enum TimingPlan {
    /// The whole-cycle profile's Chebyshev coefficients on [0, 1].
    Cycle(Vec<f64>),
    /// Per segment.
    Segments(SegmentTiming),
}

impl TimingPlan {
    /// The loop's points at `frames` instants of one cycle, from P1.
    pub fn timed_loop(&self, model: &HermiteLoop, frames: usize) -> Vec<[f64; 3]> {
        match self {
            TimingPlan::Cycle(c) => timed_loop(model, c, frames),
            TimingPlan::Segments(s) => timed_loop_segments(model, s, frames),
        }
    }
}

/// The loop's points at `frames` instants t* = i / frames of one cycle
/// (i = 0 .. frames − 1, P1 at t* = 0), timed by the speed profile of
/// Chebyshev `coefficients` on [0, 1]. The profile is normalised to
/// integrate to exactly 1, so the cycle ends where it began. A profile
/// that is negative somewhere is clamped to 0 there (the ankle does not
/// run back along its path).
pub fn timed_loop(model: &HermiteLoop, coefficients: &[f64], frames: usize) -> Vec<[f64; 3]> {
    let frames = frames.max(1);
    // Arc length of the loop, densely tabulated from P1.
    let mut table: Vec<(usize, f64, f64)> = Vec::with_capacity(4 * TABLE + 1);
    let mut s = 0.0;
    let mut prev = model.point(0, 0.0);
    table.push((0, 0.0, 0.0));
    for k in 0..4 {
        for j in 1..=TABLE {
            let u = j as f64 / TABLE as f64;
            let p = model.point(k, u);
            s += (0..3).map(|a| (p[a] - prev[a]).powi(2)).sum::<f64>().sqrt();
            table.push((k, u, s));
            prev = p;
        }
    }
    let length = s;
    // s*(t*) by the trapezoidal rule on a fine grid.
    let n = 20 * frames.max(50);
    let v: Vec<f64> = (0..=n)
        .map(|i| chebyshev::eval(coefficients, i as f64 / n as f64).max(0.0))
        .collect();
    let mut cum = vec![0.0; n + 1];
    for i in 1..=n {
        cum[i] = cum[i - 1] + (v[i - 1] + v[i]) / (2.0 * n as f64);
    }
    let total = cum[n];
    let mut out = Vec::with_capacity(frames);
    let mut at = 0;
    for f in 0..frames {
        let t = f as f64 / frames as f64;
        let x = t * n as f64;
        let i = (x.floor() as usize).min(n - 1);
        let star = if total > 0.0 {
            (cum[i] + (cum[i + 1] - cum[i]) * (x - i as f64)) / total
        } else {
            t
        };
        let target = star * length;
        while at + 1 < table.len() && table[at + 1].2 < target {
            at += 1;
        }
        let (k0, u0, s0) = table[at];
        let (k1, u1, s1) = table[(at + 1).min(table.len() - 1)];
        let w = if s1 > s0 {
            (target - s0) / (s1 - s0)
        } else {
            0.0
        };
        // Interpolate the parameter within one table step (same segment
        // or across a join).
        let p = if k0 == k1 {
            model.point(k0, u0 + w * (u1 - u0))
        } else {
            let a = model.point(k0, u0);
            let b = model.point(k1, u1);
            std::array::from_fn(|c| a[c] + w * (b[c] - a[c]))
        };
        out.push(p);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ellipse_loop() -> HermiteLoop {
        // A Hermite approximation of an ellipse of semi-axes 300 and 200
        // (tangent lengths π/2 × the semi-axes per quarter, in τ units).
        let q = std::f64::consts::FRAC_PI_2 / 0.25;
        HermiteLoop {
            points: [
                [0.0, 100.0, -600.0],
                [300.0, 100.0, -800.0],
                [0.0, 100.0, -1000.0],
                [-300.0, 100.0, -800.0],
            ],
            tangents: [
                [300.0 * q, 0.0, 0.0],
                [0.0, 0.0, -200.0 * q],
                [-300.0 * q, 0.0, 0.0],
                [0.0, 0.0, 200.0 * q],
            ],
            spans: [0.25; 4],
            knots: Vec::new(),
        }
    }

    /// The ellipse loop with P2 pushed `forward` mm further forward (its
    /// tangent kept), so that P1→P2 and P2→P3 lengthen; its spans its arc
    /// shares (the tangents are in units of the spans, so the shares move
    /// with them: a few rounds to where they agree).
    fn pushed_loop(forward: f64) -> HermiteLoop {
        let mut l = ellipse_loop();
        l.points[1][0] += forward;
        for _ in 0..50 {
            l.spans = arc_shares(&l);
        }
        l
    }

    /// A stored walk on `model` (from [`pushed_loop`]) that keeps one
    /// speed along its path: its time shares are its arc shares, its
    /// profiles flat.
    fn constant_speed_walk(i: usize, model: HermiteLoop) -> StoredWalk {
        let leg = 900.0 + 3.0 * i as f64;
        StoredWalk {
            walk: format!("w{i}"),
            step_length_mm: Some(1.3 * leg + 5.0 * (i as f64 * 1.7).sin()),
            step_width_mm: 100.0,
            posture_mm: 0.9 * leg,
            posture_deg: (None, -10.0),
            leg_mm: leg,
            duration_s: 1.1,
            femur_mm: 0.52 * leg,
            tibia_mm: 0.48 * leg,
            trial: format!("t{i}"),
            side: "L".into(),
            cycle: 0,
            subject: None,
            frames: (1, [1, 2, 3, 4]),
            v_star: vec![1.0; profile::GRID],
            v_star_segments: std::array::from_fn(|_| vec![1.0; profile::GRID]),
            speed_m_s: 1.2 + 0.01 * (i as f64 * 0.9).cos(),
            arc_shares: arc_shares(&model),
            model,
        }
    }

    #[test]
    fn the_predicted_shares_follow_the_loops_arc_shares() {
        // The ellipse's quarters are of one length whatever its axes.
        let quarter = arc_shares(&ellipse_loop());
        assert!(
            quarter.iter().all(|s| (s - 0.25).abs() < 1e-3),
            "{quarter:?}"
        );
        // A pool of walks at one speed along their paths, P2 pushed by
        // 0 to 190 mm: a loop of the pool's range the pool never held is
        // timed by its own arc shares (the speed and the stride, which
        // barely vary, cannot tell them).
        let pool: Vec<StoredWalk> = (0..20)
            .map(|i| constant_speed_walk(i, pushed_loop(10.0 * i as f64)))
            .collect();
        let refs: Vec<&StoredWalk> = pool.iter().collect();
        let query = pushed_loop(125.0);
        let want = arc_shares(&query);
        assert!(
            (want[0] - query.spans[0]).abs() < 1e-9,
            "{want:?} {:?}",
            query.spans
        );
        let h = Hypotheses {
            femur_mm: 0.52 * 930.0,
            tibia_mm: 0.48 * 930.0,
            step_length_mm: 1.3 * 930.0,
            step_width_mm: 100.0,
            posture: Posture::Distance(0.9 * 930.0),
        };
        let t = predict_segment_timing(&refs, &h, 1.2, &query).unwrap();
        for k in 0..4 {
            assert!(
                (t.shares[k] - want[k]).abs() < 2e-3,
                "segment {k}: {:?} vs {want:?}",
                t.shares
            );
        }
        // The pool's mean, what speed and stride alone would give, is
        // farther off than that.
        let mean: f64 = pool.iter().map(|w| w.model.spans[0]).sum::<f64>() / pool.len() as f64;
        assert!((mean - want[0]).abs() > 5e-3, "{mean} vs {}", want[0]);
    }

    #[test]
    fn the_predicted_shares_follow_a_posture_law_that_curves_and_the_primary_features_cannot() {
        // 30 subjects of two walks on one loop at about one speed: the
        // first segment's time share grows with the square of the
        // posture's distance from the middle of the pool's range (the
        // stance share of the synthetic walkers is drawn with their
        // posture), the third gives it back.
        let law = |d: f64| 0.25 + 3.0 * (d - 0.85).powi(2);
        let pool: Vec<StoredWalk> = (0..60)
            .map(|i| {
                let mut w = constant_speed_walk(i, ellipse_loop());
                let d = 0.75 + 0.2 * ((i * 37) % 60) as f64 / 59.0;
                w.posture_mm = d * w.leg_mm;
                let s = law(d);
                w.model.spans = [s, 0.25, 0.5 - s, 0.25];
                w.subject = Some(format!("s{}", i / 2));
                w
            })
            .collect();
        let refs: Vec<&StoredWalk> = pool.iter().collect();
        let leg = 930.0;
        let at = |d: f64| {
            let h = Hypotheses {
                femur_mm: 0.52 * leg,
                tibia_mm: 0.48 * leg,
                step_length_mm: 1.3 * leg,
                step_width_mm: 100.0,
                posture: Posture::Distance(d * leg),
            };
            predict_segment_timing(&refs, &h, 1.2, &ellipse_loop()).unwrap()
        };
        for d in [0.77, 0.85, 0.93] {
            let t = at(d);
            assert!(
                (t.shares[0] - law(d)).abs() < 1e-3 && (t.shares[2] - (0.5 - law(d))).abs() < 1e-3,
                "posture {d}: {:?} against {}",
                t.shares,
                law(d)
            );
        }
        // The primary features alone (speed, stride, arc shares) give
        // nearly the pool's mean (0.26) whatever the posture: at the
        // middle of the range they are off by more than five times that.
        let primary = timing_features(
            &Hypotheses {
                femur_mm: 0.52 * leg,
                tibia_mm: 0.48 * leg,
                step_length_mm: 1.3 * leg,
                step_width_mm: 100.0,
                posture: Posture::Distance(0.85 * leg),
            },
            1.2,
            &ellipse_loop(),
        );
        let p = predict_primary(&refs, &primary).unwrap();
        assert!((p[0] - law(0.85)).abs() > 5e-3, "{} vs {}", p[0], law(0.85));
        // Far outside the pool the share is the range's edge's, not a
        // parabola's (law(2.0) is 4.2).
        let far = at(2.0);
        assert!(
            (far.shares[0] - law(0.95)).abs() < 1e-3,
            "{:?} against the edge's {}",
            far.shares,
            law(0.95)
        );
    }

    fn dist(a: &[f64; 3], b: &[f64; 3]) -> f64 {
        (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt()
    }

    #[test]
    fn segment_timing_puts_each_point_at_its_share_and_follows_its_profile() {
        let l = ellipse_loop();
        let n = 400;
        let shares = [0.1, 0.2, 0.3, 0.4];
        let flat = vec![1.0; profile::GRID];
        // Segment 3 runs twice as fast in its second half.
        let ramp: Vec<f64> = profile::grid()
            .iter()
            .map(|&u| if u < 0.5 { 2.0 / 3.0 } else { 4.0 / 3.0 })
            .collect();
        let t = SegmentTiming {
            shares,
            profiles: [flat.clone(), flat.clone(), ramp, flat],
        };
        let p = timed_loop_segments(&l, &t, n);
        let mut start = 0.0;
        for (k, share) in shares.iter().enumerate() {
            let f = (start * n as f64).round() as usize;
            assert!(dist(&p[f], &l.points[k]) < 1e-6, "P{} at frame {f}", k + 1);
            start += share;
        }
        // Within segment 1 (frames 40..120), constant speed along the arc.
        let steps: Vec<f64> = (40..119).map(|i| dist(&p[i], &p[i + 1])).collect();
        let mean = steps.iter().sum::<f64>() / steps.len() as f64;
        assert!(
            steps.iter().all(|s| (s - mean).abs() < 0.01 * mean),
            "{steps:?}"
        );
        // Segment 3 (frames 120..240): the second half's steps are about
        // twice the first's.
        let first: f64 = (125..175).map(|i| dist(&p[i], &p[i + 1])).sum();
        let second: f64 = (185..235).map(|i| dist(&p[i], &p[i + 1])).sum();
        assert!((second / first - 2.0).abs() < 0.05, "{}", second / first);
    }

    #[test]
    fn a_constant_profile_runs_at_constant_speed_and_a_profile_is_followed() {
        let l = ellipse_loop();
        let n = 200;
        let p = timed_loop(&l, &[1.0], n);
        assert_eq!(p.len(), n);
        assert!(dist(&p[0], &l.points[0]) < 1e-9);
        let steps: Vec<f64> = (0..n).map(|i| dist(&p[i], &p[(i + 1) % n])).collect();
        let mean = steps.iter().sum::<f64>() / n as f64;
        assert!(
            steps.iter().all(|s| (s - mean).abs() < 0.01 * mean),
            "{steps:?}"
        );
        // v*(t) = 1 + 0.5 cos(2πt), through its Chebyshev fit: the steps
        // follow it within 1 %.
        let g: Vec<f64> = (0..=100).map(|i| i as f64 / 100.0).collect();
        let y: Vec<f64> = g
            .iter()
            .map(|t| 1.0 + 0.5 * (2.0 * std::f64::consts::PI * t).cos())
            .collect();
        let c = chebyshev::fit(&g, &y, 20).unwrap();
        let p = timed_loop(&l, &c, n);
        let steps: Vec<f64> = (0..n).map(|i| dist(&p[i], &p[(i + 1) % n])).collect();
        let total: f64 = steps.iter().sum();
        for (i, s) in steps.iter().enumerate() {
            let t = (i as f64 + 0.5) / n as f64;
            let want = 1.0 + 0.5 * (2.0 * std::f64::consts::PI * t).cos();
            let got = s * n as f64 / total;
            assert!((got - want).abs() < 0.01, "frame {i}: {got} vs {want}");
        }
    }
}
