//! Foot events: from the C3D, or detected from the kinematics.
//!
//! Automatic detection refines Zeni et al. 2008 (Gait Posture 27:710):
//! Zeni's foot strike (the heel's largest lead over the pelvis along the
//! direction of travel) and foot off (the toe's largest trail) place each
//! event within a few frames; the event is then the lowest point of the
//! heel marker (strike) or of the toe marker (off) within a tenth of a
//! second of Zeni's frame: the heel stops descending when it lands, and the
//! toe marker, above the metatarsal heads the foot rolls over, is lowest
//! when the foot leaves the floor.

use super::V3;
use super::input::{FootEvent, GaitInput};

/// The pelvis centre (ASIS and PSIS or SACR, whichever are there).
fn pelvis_centre(g: &GaitInput, f: usize) -> Option<V3> {
    let pts: Vec<V3> = super::input::PELVIS_ROLES
        .iter()
        .filter_map(|r| g.at(r, f))
        .collect();
    (pts.len() >= 2).then(|| pts.iter().sum::<V3>() / pts.len() as f64)
}

/// Detects foot strikes and foot offs of both feet, by frame. `up` is the
/// lab's vertical.
pub fn detect_events(g: &GaitInput, up: V3) -> Vec<FootEvent> {
    let n = g.frames;
    let half_window = ((0.1 * g.rate).round() as usize).max(2);
    let mut out = Vec::new();
    // The direction of travel, per frame, from the pelvis's motion over
    // ±0.25 s (back-and-forth trials turn).
    let span = ((0.25 * g.rate).round() as usize).max(1);
    // Per frame, once for the four event kinds.
    let centre: Vec<Option<V3>> = (0..n).map(|f| pelvis_centre(g, f)).collect();
    let directions: Vec<Option<V3>> = (0..n)
        .map(|f| {
            let a = centre[f.saturating_sub(span)]?;
            let b = centre[(f + span).min(n - 1)]?;
            let d = b - a;
            (d - up * d.dot(&up)).try_normalize(1.0)
        })
        .collect();
    let direction = |f: usize| directions[f];
    for (s, side) in ["L", "R"].iter().enumerate() {
        for (strike, role, sign) in [(true, "HEE", 1.0), (false, "TOE", -1.0)] {
            let marker = format!("{side}{role}");
            let lead: Vec<Option<f64>> = (0..n)
                .map(|f| {
                    let p = g.at(&marker, f)?;
                    let c = centre[f]?;
                    Some(sign * (p - c).dot(&direction(f)?))
                })
                .collect();
            // Zeni: local maxima of the lead, at least 0.4 s apart.
            let min_gap = (0.4 * g.rate).round() as usize;
            let mut peaks: Vec<usize> = Vec::new();
            for f in 1..n.saturating_sub(1) {
                let (Some(a), Some(b), Some(c)) = (lead[f - 1], lead[f], lead[f + 1]) else {
                    continue;
                };
                if b >= a && b > c && b > 0.0 {
                    match peaks.last() {
                        Some(&p) if f - p < min_gap => {
                            if lead[p].is_some_and(|lp| b > lp)
                                && let Some(last) = peaks.last_mut()
                            {
                                *last = f;
                            }
                        }
                        _ => peaks.push(f),
                    }
                }
            }
            for p in peaks {
                // Refine: the marker's lowest point near Zeni's frame.
                let lo = p.saturating_sub(half_window);
                let hi = (p + half_window + 1).min(n);
                let best = (lo..hi)
                    .filter_map(|f| Some((g.at(&marker, f)?.dot(&up), f)))
                    .min_by(|a, b| a.0.total_cmp(&b.0));
                if let Some((_, f)) = best {
                    // Not at the window's edge of the trial: a true minimum.
                    if f > 0 && f + 1 < n {
                        out.push(FootEvent {
                            side: s,
                            strike,
                            frame: f,
                            detected: true,
                        });
                    }
                }
            }
        }
    }
    out.sort_by_key(|e| (e.frame, e.side));
    out
}

/// The file's events completed by the `detected` ones where the file has
/// none: a detected event is kept when no file event of its foot and kind
/// lies within 0.4 of that foot's stride (the median interval of its
/// detected strikes; 0.4 s without two of them), so that a lab's partial
/// labelling (one strike per side, strikes without foot offs, one foot
/// only) still bounds every cycle the kinematics show, and where the file
/// has an event, the file's is used.
pub fn complete_events(file: &[FootEvent], detected: Vec<FootEvent>, rate: f64) -> Vec<FootEvent> {
    let stride = |side: usize| {
        let strikes: Vec<usize> = detected
            .iter()
            .filter(|e| e.side == side && e.strike)
            .map(|e| e.frame)
            .collect();
        let mut gaps: Vec<usize> = strikes.windows(2).map(|w| w[1] - w[0]).collect();
        gaps.sort_unstable();
        gaps.get(gaps.len() / 2).map_or(rate, |&g| g as f64)
    };
    let tolerance = [0.4 * stride(0), 0.4 * stride(1)];
    let mut out: Vec<FootEvent> = file.to_vec();
    for d in detected {
        let near = file.iter().any(|f| {
            f.side == d.side
                && f.strike == d.strike
                && (f.frame as f64 - d.frame as f64).abs() <= tolerance[d.side]
        });
        if !near {
            out.push(d);
        }
    }
    out.sort_by_key(|e| (e.frame, e.side));
    out
}
