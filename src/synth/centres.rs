//! The joint centres of a synthesised walk per frame, by forward
//! kinematics (the points `motion.c3d` and `motion.trc` hold and the walk
//! figures draw, computed in one place so that every output shows the
//! same skeleton), and each leg's stance or swing per frame.

use nalgebra::Vector3;

use super::ik::{Data, Model, forward_kinematics};
use super::walk::Walk;

/// The points' labels, in the order of [`JointCentres::points`]: the
/// pelvis centre, then the hip, knee and ankle joint centres of the left
/// leg, then of the right.
pub const MARKERS: [&str; 7] = ["PELC", "LHJC", "LKJC", "LAJC", "RHJC", "RKJC", "RAJC"];

/// Index in [`MARKERS`] of the hip, knee and ankle centres of leg `side`
/// (0 left, 1 right): `[hip, knee, ankle]`.
pub const fn leg(side: usize) -> [usize; 3] {
    [1 + 3 * side, 2 + 3 * side, 3 + 3 * side]
}

/// One frame's joint centres, mm, in the order of [`MARKERS`].
pub type Frame = [Vector3<f64>; 7];

/// The joint centres of a walk, every frame of it (the extra first frame
/// of the next cycle included), in F advanced along x at the walking
/// speed so that the walk moves forward as a viewer shows it.
#[derive(Clone, Debug)]
pub struct JointCentres {
    /// Frame rate, Hz.
    pub rate: f64,
    /// Per frame, the points of [`MARKERS`], mm.
    pub points: Vec<Frame>,
}

/// The joint centres of `walk` on the skeleton `model`, F advanced along
/// x by `speed_mm_s` × t (0 leaves them in F, the pelvis at the origin).
pub fn joint_centres(model: &Model, walk: &Walk, speed_mm_s: f64) -> JointCentres {
    let mut d = Data::default();
    let points = walk
        .angles
        .iter()
        .enumerate()
        .map(|(i, q)| {
            forward_kinematics(model, &mut d, q);
            let dx = speed_mm_s * i as f64 / walk.rate;
            // Only x moves: y and z are F's, bit for bit (−0 stays −0).
            let at = |p: &Vector3<f64>| Vector3::new(p.x + dx, p.y, p.z);
            [
                at(&Vector3::zeros()),
                at(&d.hips[0]),
                at(&d.knees[0]),
                at(&d.ankles[0]),
                at(&d.hips[1]),
                at(&d.knees[1]),
                at(&d.ankles[1]),
            ]
        })
        .collect();
    JointCentres {
        rate: walk.rate,
        points,
    }
}

/// Each leg's phase per frame of `walk`, `[left, right]`, true in stance.
///
/// The rule: a leg is in stance from its ankle target's farthest-forward
/// frame of the cycle (P2, the foot strike of
/// [`super::walk::foot_strike_frame`]) to its farthest-back frame (P4,
/// taken as the foot off), P4 excluded, and in swing from P4 to P2: in F
/// the stance ankle moves backward, the swing ankle forward. The chain has
/// no foot, so this is the poulaine's own phasing, not a contact
/// detected on a ground.
pub fn stance(walk: &Walk) -> Vec<[bool; 2]> {
    let n = walk.frames_per_cycle.min(walk.targets.len());
    if n == 0 {
        return vec![[false; 2]; walk.targets.len()];
    }
    let extreme = |side: usize, forward: bool| {
        walk.targets
            .iter()
            .take(n)
            .enumerate()
            .max_by(|a, b| {
                let (x, y) = (a.1[3 * side], b.1[3 * side]);
                if forward {
                    x.total_cmp(&y)
                } else {
                    y.total_cmp(&x)
                }
            })
            .map_or(0, |(i, _)| i)
    };
    let phases: Vec<[usize; 2]> = (0..2)
        .map(|s| [extreme(s, true), extreme(s, false)])
        .collect();
    (0..walk.targets.len())
        .map(|f| {
            let mut on = [false; 2];
            for (s, [strike, off]) in phases.iter().enumerate() {
                // Frames since the strike, around the cycle.
                let since = (f % n + n - strike) % n;
                on[s] = since < (off + n - strike) % n;
            }
            on
        })
        .collect()
}
