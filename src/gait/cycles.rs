//! Gait cycles, their poulaines, characteristic points and walk
//! parameters.
//!
//! One cycle of one leg (foot strike to the next foot strike of that leg)
//! gives one poulaine: the ankle joint centre in F over the cycle's frames.
//! Characteristic points (DESIGN.md): P1 the highest z (swing apex), P2
//! the largest x, P3 the stance frame with x closest to 0, P4 the smallest
//! x; around the cycle from P1 they come as P1, P2, P3, P4.
//!
//! Walk parameters per cycle:
//! - step length: the foot's travel on the ground over one cycle, along
//!   the direction of travel: the distance between the ankle joint centre
//!   at P3 (mid-stance, the foot flat; the mean of the 5 frames around it)
//!   in this cycle and in the next of the same side (or the previous one,
//!   for the last cycle);
//! - step width: the mean distance, over the stance frames, of the ankle
//!   joint centre from the line of travel (the straight line fitted to the
//!   mid-hip point's horizontal path over the cycle);
//! - posture: mid-hip to ankle joint centre distance at P3, and the hip
//!   flexion (femur in the pelvis frame's sagittal plane) and knee flexion
//!   (angle between femur and tibia) at P3;
//! - femur and tibia: median joint-centre distances over the cycle;
//! - speed (mid-hip travel over the cycle) and cadence (two steps per
//!   cycle).

use super::V3;
use super::centres::JointCentres;
use super::frame::{Vertical, poulaine_frame};
use super::input::FootEvent;

/// One gait cycle of one leg.
#[derive(Clone, Debug)]
pub struct Cycle {
    /// 0 left, 1 right.
    pub side: usize,
    /// Index of the cycle among this side's cycles of the trial.
    pub index: usize,
    /// First frame (the foot strike).
    pub first: usize,
    /// Foot off frame.
    pub foot_off: usize,
    /// Next foot strike (first frame of the next cycle).
    pub next: usize,
    /// Which of the strike, the foot off and the next strike were
    /// detected from the kinematics rather than read from the file.
    pub detected: [bool; 3],
    /// Ankle joint centre in F, one per frame of `first..next`.
    pub poulaine: Vec<V3>,
    /// Frames of P1..P4.
    pub points: [usize; 4],
    /// Step length, mm.
    pub step_length: Option<f64>,
    /// Step width, mm.
    pub step_width: f64,
    /// The clinical step width, mm: across the line of travel, between
    /// this foot's ankle in its stance and the other foot's in its stance
    /// within the cycle; None when the other foot has no measured stance
    /// there.
    pub step_width_clinical: Option<f64>,
    /// Mid-hip to ankle distance at P3, mm.
    pub posture: f64,
    /// Hip flexion at P3, degrees.
    pub hip_p3_deg: Option<f64>,
    /// Knee flexion at P3, degrees.
    pub knee_p3_deg: f64,
    /// Median hip-to-knee distance, mm.
    pub femur: f64,
    /// Median knee-to-ankle distance, mm.
    pub tibia: f64,
    /// Mid-hip speed, m/s.
    pub speed_m_s: f64,
    /// Steps per minute.
    pub cadence: f64,
    /// Duration, s.
    pub duration_s: f64,
    /// Horizontal direction of travel over the cycle (F's x), lab frame.
    pub direction: V3,
    /// The joint angles the markers give (`gait::angles`, the chain's
    /// conventions, radians), one per frame of `first..next`; None when a
    /// frame lacks a marker they need (no lateral knee marker, no pelvis
    /// frame).
    pub angles: Option<Vec<super::angles::ChainAngles>>,
}

/// A cycle left out, and why.
#[derive(Clone, Debug, PartialEq)]
pub struct Skipped {
    /// 0 left, 1 right.
    pub side: usize,
    /// First frame.
    pub first: usize,
    /// Next foot strike.
    pub next: usize,
    /// Why.
    pub reason: String,
    /// First and last data frames where joint centres are missing, when
    /// that is why.
    pub missing: Option<(usize, usize)>,
}

/// The pelvis's heading: its anterior axis (the frame's first column,
/// lab coordinates) made horizontal against `up`; None when it is
/// vertical.
fn pelvis_heading(pelvis: &nalgebra::Matrix3<f64>, up: V3) -> Option<V3> {
    let x: V3 = pelvis.column(0).into_owned();
    (x - up * x.dot(&up)).try_normalize(1e-9)
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Cycles of both legs from `events`, with the joint centres `c`.
pub fn extract_cycles(
    c: &JointCentres,
    events: &[FootEvent],
    vertical: Vertical,
    rate: f64,
) -> (Vec<Cycle>, Vec<Skipped>) {
    extract_cycles_towards(c, events, vertical, rate, None)
}

/// Longest a cycle may last against the median of the trial's others:
/// stride durations within a walk vary by about a tenth; two strides
/// taken as one last twice as long.
pub const MAX_DURATION_RATIO: f64 = 1.6;

/// Least horizontal travel of the mid-hip over a cycle, mm: below, the
/// walk is not over the ground (a treadmill's, or walking on the spot),
/// and the direction of travel, the step length and the speed would come
/// from noise. The slowest overground walks travel about 300 mm a cycle.
pub const MIN_TRAVEL_MM: f64 = 100.0;

/// [`extract_cycles`] with F's x forced to the horizontal part of
/// `direction` (a lab direction) instead of each cycle's own travel.
pub fn extract_cycles_towards(
    c: &JointCentres,
    events: &[FootEvent],
    vertical: Vertical,
    rate: f64,
    direction: Option<V3>,
) -> (Vec<Cycle>, Vec<Skipped>) {
    extract_straight_cycles(c, events, vertical, rate, direction, MAX_TURN_DEG)
}

/// Most a cycle's heading may turn (the pelvis's anterior axis at the next
/// strike against the strike), degrees, for it to be a straight walk.
/// Measured on the straight walks of `../shared/data/gait` (four labs) and
/// the fixtures: 0–9°; on the turning trial there (biomechzoo HC030A22):
/// 1–66°, four of its ten cycles over 20°.
pub const MAX_TURN_DEG: f64 = 20.0;

/// [`extract_cycles_towards`], a cycle whose heading turns by more than
/// `max_turn_deg` skipped as no straight walk.
pub fn extract_straight_cycles(
    c: &JointCentres,
    events: &[FootEvent],
    vertical: Vertical,
    rate: f64,
    direction: Option<V3>,
    max_turn_deg: f64,
) -> (Vec<Cycle>, Vec<Skipped>) {
    let up = vertical.up();
    let mut cycles = Vec::new();
    let mut skipped = Vec::new();
    for side in 0..2 {
        let strikes: Vec<usize> = events
            .iter()
            .filter(|e| e.side == side && e.strike)
            .map(|e| e.frame)
            .collect();
        let offs: Vec<usize> = events
            .iter()
            .filter(|e| e.side == side && !e.strike)
            .map(|e| e.frame)
            .collect();
        let detected = |strike: bool, frame: usize| {
            events
                .iter()
                .any(|e| e.side == side && e.strike == strike && e.frame == frame && e.detected)
        };
        let mid_hip = |f: usize| -> Option<V3> { Some((c.hip[0][f]? + c.hip[1][f]?) / 2.0) };
        let ankle = &c.ankle[side];
        for (k, w) in strikes.windows(2).enumerate() {
            let (a, b) = (w[0], w[1]);
            let skip = |reason: String| Skipped {
                side,
                first: a,
                next: b,
                reason,
                missing: None,
            };
            let Some(&off) = offs.iter().find(|&&o| o > a && o < b) else {
                skipped.push(skip("no foot off between the two foot strikes".into()));
                continue;
            };
            // Two foot offs: a strike between them is missing, and the
            // "cycle" is two strides (its poulaine two loops).
            if offs.iter().filter(|&&o| o > a && o < b).count() > 1 {
                skipped.push(skip(
                    "two foot offs between the two foot strikes: a foot strike between them is missing (the cycle would be two strides)".into(),
                ));
                continue;
            }
            // The cycle's frames, and the next strike's mid-hip (its travel).
            let missing: Vec<usize> = (a..=b)
                .filter(|&f| {
                    mid_hip(f).is_none()
                        || (f < b && (ankle[f].is_none() || c.knee[side][f].is_none()))
                })
                .collect();
            if let (Some(&first), Some(&last)) = (missing.first(), missing.last()) {
                let mut s = skip(format!("joint centres missing on {} frames", missing.len()));
                s.missing = Some((first, last));
                skipped.push(s);
                continue;
            }
            let (Some(h0), Some(h1)) = (mid_hip(a), mid_hip(b)) else {
                continue;
            };
            let travel = (h1 - h0) - up * (h1 - h0).dot(&up);
            if travel.norm() < MIN_TRAVEL_MM {
                skipped.push(skip(format!(
                    "the pelvis travels {:.0} mm over the cycle, not a walk over the ground (a treadmill walk? give --treadmill M_S or --treadmill auto)",
                    travel.norm()
                )));
                continue;
            }
            // A turn: the pelvis's heading (its anterior axis, horizontal) at
            // the next strike against the strike. The same instant of the
            // gait a stride apart, so the pelvis's own rotation and sway
            // within the stride cancel out, where the mid-hip's path over the
            // cycle's halves would count the sway as a turn.
            let heading = |f: usize| pelvis_heading(&c.pelvis.get(f).copied().flatten()?, up);
            let turn_deg = match (heading(a), heading(b)) {
                (Some(p), Some(q)) => p.dot(&q).clamp(-1.0, 1.0).acos().to_degrees(),
                _ => 0.0,
            };
            if turn_deg > max_turn_deg {
                skipped.push(skip(format!(
                    "the walk turns by {turn_deg:.0}° over the cycle (more than {max_turn_deg:.0}°): not a straight walk (--max-turn DEG keeps it)"
                )));
                continue;
            }
            let Some(f_frame) = poulaine_frame(direction.unwrap_or(h1 - h0), vertical) else {
                skipped.push(skip("the pelvis does not travel over the cycle".into()));
                continue;
            };
            let poulaine: Vec<V3> = (a..b)
                .filter_map(|f| Some(f_frame * (ankle[f]? - mid_hip(f)?)))
                .collect();
            let angles = super::angles::cycle_angles(c, &f_frame, a, b);
            let by = |key: &dyn Fn(&V3) -> f64| {
                (0..poulaine.len())
                    .max_by(|&i, &j| key(&poulaine[i]).total_cmp(&key(&poulaine[j])))
                    .unwrap_or(0)
                    + a
            };
            let p1 = by(&|v| v.z);
            let p2 = by(&|v| v.x);
            let p4 = by(&|v| -v.x);
            let p3 = (a..off)
                .min_by(|&i, &j| poulaine[i - a].x.abs().total_cmp(&poulaine[j - a].x.abs()))
                .unwrap_or(a);
            // Line of travel: the mid-hip's horizontal path over the cycle.
            let hips: Vec<V3> = (a..b)
                .filter_map(mid_hip)
                .map(|p| p - up * p.dot(&up))
                .collect();
            let centroid = hips.iter().sum::<V3>() / hips.len() as f64;
            let dir = f_frame.row(0).transpose();
            let width = (a..off)
                .filter_map(|f| ankle[f])
                .map(|p| {
                    let d = (p - up * p.dot(&up)) - centroid;
                    (d - dir * d.dot(&dir)).norm()
                })
                .sum::<f64>()
                / (off - a) as f64;
            // The clinical step width: this foot's stance against the other
            // foot's stance frames of the cycle (the other foot is in stance
            // when its last event was a strike), across the line of travel.
            let lateral = up.cross(&dir);
            let across = |p: V3| ((p - up * p.dot(&up)) - centroid).dot(&lateral);
            let other = 1 - side;
            let other_events: Vec<(usize, bool)> = events
                .iter()
                .filter(|e| e.side == other)
                .map(|e| (e.frame, e.strike))
                .collect();
            let other_in_stance = |f: usize| {
                other_events
                    .iter()
                    .rev()
                    .find(|(frame, _)| *frame <= f)
                    .is_some_and(|(_, strike)| *strike)
            };
            let mean = |v: Vec<f64>| (v.len() >= 3).then(|| v.iter().sum::<f64>() / v.len() as f64);
            let this_foot = mean((a..off).filter_map(|f| ankle[f]).map(across).collect());
            let other_foot = mean(
                (a..b)
                    .filter(|&f| other_in_stance(f))
                    .filter_map(|f| c.ankle[other][f])
                    .map(across)
                    .collect(),
            );
            let step_width_clinical = this_foot.zip(other_foot).map(|(t, o)| (t - o).abs());
            // Step length: set below, from consecutive cycles' P3.
            let step_length = None;
            let femur = median(
                (a..b)
                    .filter_map(|f| Some((c.hip[side][f]? - c.knee[side][f]?).norm()))
                    .collect(),
            );
            let tibia = median(
                (a..b)
                    .filter_map(|f| Some((c.knee[side][f]? - ankle[f]?).norm()))
                    .collect(),
            );
            let (hip, knee, ank) = (c.hip[side][p3], c.knee[side][p3], ankle[p3]);
            let knee_p3 = match (hip, knee, ank) {
                (Some(h), Some(k), Some(an)) => 180.0 - (h - k).angle(&(an - k)).to_degrees(),
                _ => f64::NAN,
            };
            let hip_p3 = match (c.pelvis[p3], hip, knee) {
                (Some(m), Some(h), Some(k)) => {
                    let w = m.transpose() * (k - h);
                    Some(w.x.atan2(-w.z).to_degrees())
                }
                _ => None,
            };
            let duration_s = (b - a) as f64 / rate;
            cycles.push(Cycle {
                side,
                index: k,
                first: a,
                foot_off: off,
                next: b,
                detected: [detected(true, a), detected(false, off), detected(true, b)],
                posture: poulaine[p3 - a].norm(),
                poulaine,
                points: [p1, p2, p3, p4],
                step_length,
                step_width: width,
                step_width_clinical,
                hip_p3_deg: hip_p3,
                knee_p3_deg: knee_p3,
                femur,
                tibia,
                speed_m_s: (h1 - h0).dot(&dir) / duration_s / 1000.0,
                cadence: 120.0 / duration_s,
                duration_s,
                direction: dir,
                angles,
            });
        }
    }
    // A cycle far longer than the trial's others is two strides whose
    // middle strike and foot off are both missing, or a pause: not a
    // stride. Judged against the median of the others (at least two).
    let durations: Vec<f64> = cycles.iter().map(|c| c.duration_s).collect();
    let mut kept = Vec::with_capacity(cycles.len());
    for (i, cy) in cycles.into_iter().enumerate() {
        let others: Vec<f64> = (0..durations.len())
            .filter(|&j| j != i)
            .map(|j| durations[j])
            .collect();
        let enough = others.len() >= 2;
        let typical = median(others);
        if enough && cy.duration_s > MAX_DURATION_RATIO * typical {
            skipped.push(Skipped {
                side: cy.side,
                first: cy.first,
                next: cy.next,
                reason: format!(
                    "the cycle lasts {:.2} s against {typical:.2} s for the trial's others: two strides with their middle events missing, or a pause",
                    cy.duration_s
                ),
                missing: None,
            });
        } else {
            kept.push(cy);
        }
    }
    let mut cycles = kept;
    // Step length: the travel, along this cycle's direction, of the ankle
    // joint centre at P3 (mid-stance, the foot flat) from this cycle to the
    // next of the same side (for the last, from the previous one), each the
    // mean over the 5 frames around P3 to average the noise out; a foot with
    // one cycle in the capture has the travel between its two strikes.
    let around_p3 = |cy: &Cycle| -> Option<V3> {
        let p3 = cy.points[2];
        let frames: Vec<V3> = (p3.saturating_sub(2)..=p3 + 2)
            .filter(|&f| f < cy.foot_off.max(p3 + 1))
            .filter_map(|f| c.ankle[cy.side][f])
            .collect();
        (!frames.is_empty()).then(|| frames.iter().sum::<V3>() / frames.len() as f64)
    };
    let with_p3: Vec<(usize, usize, Option<V3>, V3)> = cycles
        .iter()
        .map(|cy| (cy.side, cy.index, around_p3(cy), cy.direction))
        .collect();
    for (i, cy) in cycles.iter_mut().enumerate() {
        let (side, index, here, dir) = with_p3[i];
        let other = with_p3
            .iter()
            .find(|x| x.0 == side && x.1 == index + 1)
            .or_else(|| {
                with_p3
                    .iter()
                    .find(|x| x.0 == side && index > 0 && x.1 == index - 1)
            });
        cy.step_length = match (here, other.and_then(|x| x.2)) {
            (Some(a), Some(b)) => Some((b - a).dot(&dir).abs()),
            // No other cycle of this foot in the capture: the ankle's
            // travel from this cycle's foot strike to the next, the same
            // instant of the gait a stride apart (so the same length), each
            // the mean over the strike's frame and the two after it.
            _ => {
                let at = |f: usize| -> Option<V3> {
                    let v: Vec<V3> = (f..f + 3)
                        .filter_map(|k| c.ankle[cy.side].get(k).copied().flatten())
                        .collect();
                    (!v.is_empty()).then(|| v.iter().sum::<V3>() / v.len() as f64)
                };
                match (at(cy.first), at(cy.next)) {
                    (Some(a), Some(b)) => Some((b - a).dot(&dir).abs()),
                    _ => None,
                }
            }
        };
    }
    (cycles, skipped)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::{rot_x, rot_y, rot_z};

    #[test]
    fn a_turn_is_the_angle_between_the_pelvis_headings_in_either_vertical() {
        // A pelvis tilted 12° and dropped 4° on one side, walking along x,
        // then turned by 30° about the vertical: in a z-up lab, and in a
        // y-up lab (x forward, y up, z to the right).
        let posture = rot_y(12f64.to_radians()) * rot_x(0.07);
        let y_up = nalgebra::Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -1.0, 0.0);
        for (lab, up) in [(nalgebra::Matrix3::identity(), V3::z()), (y_up, V3::y())] {
            let before = lab * posture;
            let after = lab * rot_z(30f64.to_radians()) * posture;
            let (a, b) = (
                pelvis_heading(&before, up).unwrap(),
                pelvis_heading(&after, up).unwrap(),
            );
            let turn = a.dot(&b).clamp(-1.0, 1.0).acos().to_degrees();
            assert!((turn - 30.0).abs() < 1e-9, "{up}: {turn}");
            assert!((a - lab * V3::x()).norm() < 1e-9, "{up}: {a}");
        }
    }
}
