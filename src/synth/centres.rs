//! The joint centres of a synthesised walk per frame, by forward
//! kinematics: the points `motion.c3d` and `motion.trc` hold and the walk
//! figures draw, computed in one place so that every output shows the
//! same skeleton.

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
