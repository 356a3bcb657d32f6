//! The synthesised walk: both ankles' targets from the interpolated,
//! timed poulaine (the right one mirrored and half a cycle later), solved
//! frame by frame on the chain.

use super::ik::solve::{FrameReport, SolveOptions, solve_frame};
use super::ik::{Data, Model, Q, X};
use super::timing::TimingPlan;
use crate::curve::HermiteLoop;

/// The warm-up stops when the pose at the cycle's end moves less than
/// this from one cycle to the next, rad: a third of issue 7's C2 goal
/// (0.003 rad). The change shrinks by about 0.4 a cycle.
pub const WARM_UP_TOLERANCE: f64 = 1e-3;

/// The warm-up also stops when the change has not reached a new low for
/// this many cycles: it has hit the floor the null-space search's
/// resolution leaves, and more cycles would not lower it.
pub const WARM_UP_STALL: usize = 3;

/// At most this many warm-up cycles.
pub const MAX_WARM_UP: usize = 20;

/// A synthesised walk.
#[derive(Clone, Debug)]
pub struct Walk {
    /// Frame rate, Hz.
    pub rate: f64,
    /// Frames per cycle.
    pub frames_per_cycle: usize,
    /// The ankles' targets per frame (left, right), F, mm.
    pub targets: Vec<X>,
    /// The joint angles per frame, rad; one frame more than the cycles,
    /// the first of the next cycle, for the cyclicity criterion.
    pub angles: Vec<Q>,
    /// Each frame's solve.
    pub reports: Vec<FrameReport>,
    /// Wall time of the solve, ms.
    pub solve_ms: f64,
    /// Warm-up cycles run.
    pub warm_up_cycles: usize,
}

/// The targets of `cycles` cycles (plus one frame) of `frames` frames: the
/// left ankle runs `model` timed by `timing` from P1, the right runs it
/// mirrored in y half a cycle later.
pub fn ankle_targets(
    model: &HermiteLoop,
    timing: &TimingPlan,
    frames: usize,
    cycles: usize,
) -> Vec<X> {
    let path = timing.timed_loop(model, frames);
    let half = frames / 2;
    (0..frames * cycles + 1)
        .map(|f| {
            let l = path[f % frames];
            let r = path[(f + half) % frames];
            X::new(l[0], l[1], l[2], r[0], -r[1], r[2])
        })
        .collect()
}

/// The left foot strike of the first cycle, taken at P2 (the ankle's
/// largest x in F: the leg at full extension forward, just before
/// initial contact): the frame in 0 .. frames_per_cycle − 1 where the
/// left ankle's target is farthest forward. The normative curves are
/// phased from it.
pub fn foot_strike_frame(w: &Walk) -> usize {
    w.targets
        .iter()
        .take(w.frames_per_cycle)
        .enumerate()
        .max_by(|a, b| a.1[0].total_cmp(&b.1[0]))
        .map_or(0, |(i, _)| i)
}

/// Solves the walk of `targets` at `rate` Hz for the skeleton `model`:
/// from `start` (the rest posture when None; a neighbouring hypothesis's
/// first pose when a sweep continues from it) the first target is
/// reached, then warm-up cycles run until the cycle settles
/// ([`WARM_UP_TOLERANCE`], [`WARM_UP_STALL`], at most [`MAX_WARM_UP`];
/// their frames dropped), then every frame is solved and kept. f3 draws
/// each frame towards `prior`'s pose at its frame of the cycle (one pose
/// per frame of the cycle: a time-varying rest posture, `synth::prior`)
/// or, when None, towards the model's constant rest posture (the paper's).
pub fn solve_walk(
    model: &Model,
    targets: &[X],
    frames_per_cycle: usize,
    rate: f64,
    o: &SolveOptions,
    start: Option<&Q>,
    prior: Option<&[Q]>,
) -> Walk {
    let t0 = std::time::Instant::now();
    let dt = 1.0 / rate;
    let mut data = Data::default();
    // Reach the first target from the start with generous corrections.
    let first = SolveOptions {
        max_corrections: 200,
        mds: None,
        ..*o
    };
    let n = frames_per_cycle.max(1);
    let rest = |i: usize| match prior {
        Some(p) if !p.is_empty() => &p[i % n % p.len()],
        _ => &model.rest,
    };
    let mut q = start.copied().unwrap_or(*rest(0));
    if let Some(x) = targets.first() {
        q = solve_frame(model, &mut data, &q, x, dt, &first, rest(0)).0;
    }
    // Warm-up cycles (frames 1 .. n − 1, then 0 .. n − 1) until the pose
    // at the cycle's last frame settles: the null-space solution depends
    // on where it comes from, and a walk starts from its own steady
    // state. The recorded frame 0 is then solved from frame n − 1, as
    // every other frame from its predecessor.
    for (i, x) in targets.iter().enumerate().skip(1).take(n.saturating_sub(1)) {
        q = solve_frame(model, &mut data, &q, x, dt, o, rest(i)).0;
    }
    let mut warm_up = 0;
    let mut best = f64::INFINITY;
    let mut since_best = 0;
    loop {
        let previous = q;
        for (i, x) in targets.iter().enumerate().take(n) {
            q = solve_frame(model, &mut data, &q, x, dt, o, rest(i)).0;
        }
        warm_up += 1;
        let change = (q - previous).norm();
        if change < best {
            best = change;
            since_best = 0;
        } else {
            since_best += 1;
        }
        if change < WARM_UP_TOLERANCE || since_best >= WARM_UP_STALL || warm_up >= MAX_WARM_UP {
            break;
        }
    }
    let mut angles = Vec::with_capacity(targets.len());
    let mut reports = Vec::with_capacity(targets.len());
    for (i, x) in targets.iter().enumerate() {
        let (next, r) = solve_frame(model, &mut data, &q, x, dt, o, rest(i));
        angles.push(next);
        reports.push(r);
        q = next;
    }
    Walk {
        rate,
        frames_per_cycle,
        targets: targets.to_vec(),
        angles,
        reports,
        solve_ms: t0.elapsed().as_secs_f64() * 1e3,
        warm_up_cycles: warm_up,
    }
}
