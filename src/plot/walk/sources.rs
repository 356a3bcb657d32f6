//! The walk figures' data read back from files, for `poulaine plot walk`:
//! a synthesis folder's first cycle (its `motion.c3d` and `metrics.json`),
//! or a capture's first complete gait cycle (its joint centres as
//! `extract` computes them).

use std::path::Path;

use super::WalkFrames;
use crate::gait::V3;
use crate::plot::PlotError;
use crate::synth::centres::{MARKERS, leg};

/// A [`PlotError::Read`] for `path`.
fn read_error(path: &Path, message: impl std::fmt::Display) -> PlotError {
    PlotError::Read {
        path: path.display().to_string(),
        message: message.to_string(),
    }
}

/// Each leg's phase per frame of one cycle of `n` frames, from its ankle's
/// forward coordinate about the pelvis per frame (`forward[f][side]`), by
/// the rule of [`crate::synth::centres::stance`]: in stance from the
/// farthest-forward frame (P2) to the farthest-back (P4), P4 excluded.
pub fn stance_from_forward(forward: &[[f64; 2]]) -> Vec<[bool; 2]> {
    let n = forward.len();
    if n == 0 {
        return Vec::new();
    }
    let extreme = |side: usize, sign: f64| {
        forward
            .iter()
            .enumerate()
            .max_by(|a, b| (sign * a.1[side]).total_cmp(&(sign * b.1[side])))
            .map_or(0, |(i, _)| i)
    };
    let phases: Vec<[usize; 2]> = (0..2)
        .map(|s| [extreme(s, 1.0), extreme(s, -1.0)])
        .collect();
    (0..n)
        .map(|f| {
            let mut on = [false; 2];
            for (s, [strike, off]) in phases.iter().enumerate() {
                let since = (f + n - strike) % n;
                on[s] = since < (off + n - strike) % n;
            }
            on
        })
        .collect()
}

/// The first cycle of the synthesis folder `dir`: the points of its
/// `motion.c3d` (the joint centres of [`MARKERS`], F advanced at the
/// walking speed) over `metrics.json`'s `frames_per_cycle`, the phases by
/// the synthesis's rule from the solved ankles about the pelvis. The
/// error names the file that is missing or wrong.
pub fn from_synthesis(dir: &Path) -> Result<WalkFrames, PlotError> {
    let metrics_path = dir.join("metrics.json");
    let text = std::fs::read_to_string(&metrics_path)
        .map_err(|e| read_error(&metrics_path, format!("cannot read: {e}")))?;
    let metrics: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| read_error(&metrics_path, format!("not JSON: {e}")))?;
    let per_cycle = metrics["frames_per_cycle"]
        .as_u64()
        .filter(|&n| n > 0)
        .ok_or_else(|| read_error(&metrics_path, "no positive frames_per_cycle"))?
        as usize;
    let motion = dir.join("motion.c3d");
    let c = crate::c3d::read_file(&motion).map_err(|e| read_error(&motion, e))?;
    let index: Vec<usize> = MARKERS
        .iter()
        .map(|m| {
            c.point_index(m)
                .ok_or_else(|| read_error(&motion, format!("no point {m}")))
        })
        .collect::<Result<_, _>>()?;
    let n = per_cycle.min(c.points.frames);
    let scale = c.mm_per_unit();
    let centres: Vec<[[f64; 3]; 7]> = (0..n)
        .map(|f| {
            std::array::from_fn(|k| {
                let s = c.points.sample(f, index[k]);
                if c.points.is_valid(f, index[k]) {
                    [0, 1, 2].map(|a| f64::from(s[a]) * scale)
                } else {
                    [f64::NAN; 3]
                }
            })
        })
        .collect();
    let forward: Vec<[f64; 2]> = centres
        .iter()
        .map(|p| [0, 1].map(|side| p[leg(side)[2]][0] - p[0][0]))
        .collect();
    Ok(WalkFrames {
        rate: c.rate,
        stance: stance_from_forward(&forward),
        centres,
    })
}

/// A capture's first complete gait cycle as the walk figures draw it.
#[derive(Clone, Debug)]
pub struct CaptureCycle {
    /// The joint centres and phases, in the cycle's F at its first frame
    /// (origin the mid-hip point there, x the cycle's direction of travel,
    /// z up), fixed over the cycle: the walk moves forward along x.
    pub frames: WalkFrames,
    /// Which leg's cycle (0 left, 1 right).
    pub side: usize,
    /// Its first and last frames, numbered as in the file.
    pub file_frames: (u32, u32),
}

/// The first complete gait cycle of the capture at `path` (the one that
/// starts first, of either leg), read with `set` (`auto`: chosen from its
/// labels) and `extract`'s default options: its hip, knee and ankle joint
/// centres per frame (missing ones NaN), the pelvis centre the mid-hip
/// point; a treadmill walk has the belt's travel added back, as `extract`
/// does. Each leg is in stance from a foot strike to the next foot off
/// (the events the cycles were cut at). The error names the file and says
/// why no cycle could be found.
pub fn from_capture(
    path: &Path,
    set: &crate::markerset::MarkerSet,
) -> Result<CaptureCycle, PlotError> {
    let (c, _) = crate::capture::read_capture(path).map_err(|e| read_error(path, e))?;
    capture_cycle(&c, path, set, None)
}

/// [`from_capture`] of the capture `c` read from `path` (filled or not):
/// its cycle of leg `which.0` (0 left, 1 right) whose first frame is
/// `which.1` (numbered as in the file), as the database stores a walk's;
/// None takes the first complete cycle. The error names `path`.
pub fn capture_cycle(
    c: &crate::c3d::C3d,
    path: &Path,
    set: &crate::markerset::MarkerSet,
    which: Option<(usize, i64)>,
) -> Result<CaptureCycle, PlotError> {
    use crate::gait::extract::{ExtractOptions, analyse};
    let o = ExtractOptions::default();
    let mut g = crate::gait::gait_input(c, set);
    let vertical = crate::gait::frame::find_vertical(&g).ok_or_else(|| {
        read_error(
            path,
            "cannot find the vertical (no ASIS and ankle markers measured together)",
        )
    })?;
    if crate::gait::treadmill::looks_like_treadmill(&g, vertical.up()).is_some() {
        let (velocity, _) = crate::gait::treadmill::belt_velocity(
            &g,
            vertical.up(),
            crate::gait::treadmill::Belt::Auto,
            None,
        )
        .map_err(|e| read_error(path, e))?;
        crate::gait::treadmill::to_ground_frame(&mut g, velocity);
    }
    let a = analyse(&g, &o).map_err(|e| read_error(path, e))?;
    let ff = i64::from(c.first_frame);
    let cycle = match which {
        None => a
            .cycles
            .iter()
            .min_by_key(|cy| (cy.first, cy.side))
            .ok_or_else(|| read_error(path, "no complete gait cycle (see `poulaine extract`)"))?,
        Some((side, first)) => a
            .cycles
            .iter()
            .find(|cy| cy.side == side && cy.first as i64 + ff == first)
            .ok_or_else(|| {
                read_error(
                    path,
                    format!(
                        "no complete {} gait cycle from frame {first} (extract's default options find {})",
                        ["left", "right"][side.min(1)],
                        a.cycles
                            .iter()
                            .map(|cy| format!(
                                "{} from {}",
                                ["L", "R"][cy.side.min(1)],
                                cy.first as i64 + ff
                            ))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                )
            })?,
    };
    let jc = crate::gait::centres::joint_centres(&g, o.hip).map_err(|e| read_error(path, e))?;
    let rot = crate::gait::frame::poulaine_frame(cycle.direction, vertical)
        .ok_or_else(|| read_error(path, "the cycle has no horizontal direction of travel"))?;
    let mid = |f: usize| match (jc.hip[0][f], jc.hip[1][f]) {
        (Some(l), Some(r)) => Some((l + r) / 2.0),
        _ => None,
    };
    let origin = mid(cycle.first)
        .ok_or_else(|| read_error(path, "no hip joint centres at the cycle's first frame"))?;
    let at = |p: Option<V3>| {
        p.map_or([f64::NAN; 3], |p| {
            let v = rot * (p - origin);
            [v.x, v.y, v.z]
        })
    };
    let frames: Vec<usize> = (cycle.first..cycle.next).collect();
    let centres = frames
        .iter()
        .map(|&f| {
            [
                at(mid(f)),
                at(jc.hip[0][f]),
                at(jc.knee[0][f]),
                at(jc.ankle[0][f]),
                at(jc.hip[1][f]),
                at(jc.knee[1][f]),
                at(jc.ankle[1][f]),
            ]
        })
        .collect();
    let stance = frames
        .iter()
        .map(|&f| [0, 1].map(|side| in_stance(&a.events, side, f)))
        .collect();
    let ff = c.first_frame;
    Ok(CaptureCycle {
        frames: WalkFrames {
            rate: g.rate,
            centres,
            stance,
        },
        side: cycle.side,
        file_frames: (
            ff + cycle.first as u32,
            ff + cycle.next.saturating_sub(1) as u32,
        ),
    })
}

/// Whether leg `side` is in stance at frame `f` by `events`: the latest of
/// its events at or before `f` is a foot strike; before its first event,
/// the first is a foot off.
fn in_stance(events: &[crate::gait::input::FootEvent], side: usize, f: usize) -> bool {
    let mut own: Vec<_> = events.iter().filter(|e| e.side == side).collect();
    own.sort_by_key(|e| e.frame);
    match own.iter().rev().find(|e| e.frame <= f) {
        Some(e) => e.strike,
        None => own.first().is_some_and(|e| !e.strike),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stance_runs_from_the_farthest_forward_frame_to_the_farthest_back() {
        // Left: forward at frame 1, back at frame 4 of 6; right: half a
        // cycle later.
        let x = [0.0, 10.0, 5.0, 0.0, -10.0, -5.0];
        let forward: Vec<[f64; 2]> = (0..6).map(|f| [x[f], x[(f + 3) % 6]]).collect();
        let s = stance_from_forward(&forward);
        let left: Vec<bool> = s.iter().map(|p| p[0]).collect();
        let right: Vec<bool> = s.iter().map(|p| p[1]).collect();
        assert_eq!(left, [false, true, true, true, false, false]);
        assert_eq!(right, [true, false, false, false, true, true]);
        assert!(stance_from_forward(&[]).is_empty());
    }

    #[test]
    fn a_leg_is_in_stance_from_a_strike_to_the_next_foot_off() {
        use crate::gait::input::FootEvent;
        let e = |side, strike, frame| FootEvent {
            side,
            strike,
            frame,
            detected: false,
        };
        let events = [
            e(0, true, 10),
            e(0, false, 70),
            e(0, true, 110),
            e(1, false, 20),
        ];
        assert!(!in_stance(&events, 0, 5));
        assert!(in_stance(&events, 0, 10));
        assert!(in_stance(&events, 0, 69));
        assert!(!in_stance(&events, 0, 70));
        assert!(in_stance(&events, 0, 120));
        // Before the right's first event, a foot off: in stance until it.
        assert!(in_stance(&events, 1, 0));
        assert!(!in_stance(&events, 1, 25));
        assert!(!in_stance(&[], 1, 25));
    }
}
