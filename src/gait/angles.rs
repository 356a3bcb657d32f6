//! The joint angles a capture's markers give, in the synthesis chain's
//! conventions, per frame of a gait cycle: what the posture prior of
//! synthesis learns from (issue 19, part 4), stored beside each poulaine
//! sample in the database.
//!
//! The angles are those of `synth::ik::chain` (θ's order and signs, its
//! module doc), so that a stored walk's angles and a synthesised walk's
//! are the same quantities:
//!
//! - pelvis: the pelvis frame of the markers (origin mid-ASIS, y toward
//!   the left ASIS, x anterior in the plane of the ASIS and the PSIS
//!   midpoint or the sacral marker, z up; the Plug-in Gait pelvis) in
//!   the cycle's frame F (x the direction of travel, z up), as
//!   R_z(rotation) · R_x(obliquity) · R_y(tilt): tilt > 0 anterior,
//!   obliquity > 0 the left hip up, rotation > 0 turned to the left;
//! - hip: the femur frame (z from the knee joint centre to the hip joint
//!   centre, y the knee's flexion axis made perpendicular to it, pointing
//!   left on both sides, x = y × z forward) in the pelvis frame, as
//!   R_y(−flexion) · R_x(σ · adduction) · R_z(σ · internal rotation),
//!   σ = −1 left, +1 right;
//! - knee: the shank (ankle to knee joint centre) in the femur frame's
//!   sagittal plane, R_y(−knee): negative when flexed (the paper's Table 1).
//!
//! The knee's flexion axis is `JointCentres::knee_axis`, from the knee
//! joint centre to the lateral knee marker. Radians; None at a frame where a marker they need is
//! missing or degenerate.

use nalgebra::Matrix3;

use super::V3;
use super::centres::JointCentres;

/// The angles per frame, in the chain's order: pelvis tilt, obliquity,
/// rotation, left hip flexion, adduction, rotation, left knee, right hip
/// flexion, adduction, rotation, right knee (the same names and order as
/// `synth::ik::chain::DOF_NAMES`).
pub type ChainAngles = [f64; 11];

/// Names of [`ChainAngles`]' entries, in order.
pub const ANGLE_NAMES: [&str; 11] = [
    "pelvis_tilt",
    "pelvis_obliquity",
    "pelvis_rotation",
    "hip_flexion_l",
    "hip_adduction_l",
    "hip_rotation_l",
    "knee_angle_l",
    "hip_flexion_r",
    "hip_adduction_r",
    "hip_rotation_r",
    "knee_angle_r",
];

/// The pelvis angles (tilt, obliquity, rotation) of the pelvis frame `p`
/// given in F: `p` = R_z(rotation) · R_x(obliquity) · R_y(tilt).
pub fn pelvis_angles(p: &Matrix3<f64>) -> [f64; 3] {
    // R_z(c) R_x(b) R_y(a): r21 = sin b, r20 = −cos b sin a,
    // r22 = cos b cos a, r01 = −sin c cos b, r11 = cos c cos b.
    let b = p[(2, 1)].clamp(-1.0, 1.0).asin();
    let a = (-p[(2, 0)]).atan2(p[(2, 2)]);
    let c = (-p[(0, 1)]).atan2(p[(1, 1)]);
    [a, b, c]
}

/// The hip angles (flexion, adduction, internal rotation) of the femur
/// frame `femur` relative to the pelvis frame `pelvis` (both in one frame)
/// for the leg `side` (0 left, 1 right).
pub fn hip_angles(pelvis: &Matrix3<f64>, femur: &Matrix3<f64>, side: usize) -> [f64; 3] {
    let r = pelvis.transpose() * femur;
    // R_y(α) R_x(β) R_z(γ): r12 = −sin β, r02 = cos β sin α,
    // r22 = cos β cos α, r10 = cos β sin γ, r11 = cos β cos γ.
    let beta = (-r[(1, 2)]).clamp(-1.0, 1.0).asin();
    let alpha = r[(0, 2)].atan2(r[(2, 2)]);
    let gamma = r[(1, 0)].atan2(r[(1, 1)]);
    let sigma = if side == 0 { -1.0 } else { 1.0 };
    [-alpha, sigma * beta, sigma * gamma]
}

/// The knee angle of the shank running from `ankle` to `knee` in the
/// femur frame `femur` (its sagittal plane): negative when flexed.
pub fn knee_angle(femur: &Matrix3<f64>, knee: V3, ankle: V3) -> Option<f64> {
    let d = femur.transpose() * (knee - ankle).try_normalize(1e-9)?;
    Some(-d.x.atan2(d.z))
}

/// The femur frame from the hip and knee joint centres and the knee's
/// flexion axis `axis` (any length, pointing left): z up the femur, y the
/// axis made perpendicular to it, x = y × z.
pub fn femur_frame(hip: V3, knee: V3, axis: V3) -> Option<Matrix3<f64>> {
    let z = (hip - knee).try_normalize(1e-9)?;
    let y = (axis - z * axis.dot(&z)).try_normalize(1e-6)?;
    let x = y.cross(&z);
    Some(Matrix3::from_columns(&[x, y, z]))
}

/// The angles at data frame `f` from the joint centres `c`, with F the
/// rows of `f_frame` (lab → F, as `frame::poulaine_frame` gives).
pub fn angles_at(c: &JointCentres, f_frame: &Matrix3<f64>, f: usize) -> Option<ChainAngles> {
    let pelvis = f_frame * c.pelvis.get(f).copied().flatten()?;
    let mut out = [0.0; 11];
    out[..3].copy_from_slice(&pelvis_angles(&pelvis));
    for s in 0..2 {
        let at = |v: &[Option<V3>]| v.get(f).copied().flatten().map(|p| f_frame * p);
        let (hip, knee, ankle) = (at(&c.hip[s])?, at(&c.knee[s])?, at(&c.ankle[s])?);
        let axis = at(&c.knee_axis[s])?;
        let femur = femur_frame(hip, knee, axis)?;
        let h = hip_angles(&pelvis, &femur, s);
        let b = 3 + 4 * s;
        out[b..b + 3].copy_from_slice(&h);
        out[b + 3] = knee_angle(&femur, knee, ankle)?;
    }
    Some(out)
}

/// The angles over frames `first..next` (a cycle), or None when a frame
/// lacks them.
pub fn cycle_angles(
    c: &JointCentres,
    f_frame: &Matrix3<f64>,
    first: usize,
    next: usize,
) -> Option<Vec<ChainAngles>> {
    (first..next).map(|f| angles_at(c, f_frame, f)).collect()
}

/// `a` with the body mirrored left for right (through F's x–z plane):
/// the legs exchanged, pelvis obliquity and rotation negated, every
/// other angle kept (the hip's and knee's signs mean the same on both
/// sides). A right leg's cycle mirrored is a left leg's.
pub fn mirrored(a: &ChainAngles) -> ChainAngles {
    let mut m = *a;
    m[1] = -a[1];
    m[2] = -a[2];
    m[3..7].copy_from_slice(&a[7..11]);
    m[7..11].copy_from_slice(&a[3..7]);
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::{rot_x, rot_y, rot_z};

    #[test]
    fn the_decompositions_invert_the_chains_rotations() {
        let (tilt, obl, rot) = (0.21, -0.07, 0.13);
        let p = rot_z(rot) * rot_x(obl) * rot_y(tilt);
        let got = pelvis_angles(&p);
        for (g, w) in got.iter().zip([tilt, obl, rot]) {
            assert!((g - w).abs() < 1e-12, "{got:?}");
        }
        for side in 0..2 {
            let sigma = if side == 0 { -1.0 } else { 1.0 };
            let (flex, add, int) = (0.6, 0.09, -0.2);
            let femur = p * rot_y(-flex) * rot_x(sigma * add) * rot_z(sigma * int);
            let h = hip_angles(&p, &femur, side);
            for (g, w) in h.iter().zip([flex, add, int]) {
                assert!((g - w).abs() < 1e-12, "{side}: {h:?}");
            }
            // A knee flexed by 0.8 rad: the shank's axis turned by R_y(0.8).
            let shank = femur * rot_y(0.8);
            let knee = V3::new(0.0, 0.0, 0.0);
            let ankle = knee - shank * V3::new(0.0, 0.0, 400.0);
            let k = knee_angle(&femur, knee, ankle).unwrap();
            assert!((k + 0.8).abs() < 1e-12, "{k}");
        }
        // The femur frame of a leg hanging straight, axis to the left, is F.
        let f = femur_frame(
            V3::new(0.0, 0.0, 0.0),
            V3::new(0.0, 0.0, -400.0),
            V3::new(0.1, 1.0, 0.05),
        )
        .unwrap();
        assert!((f - Matrix3::identity()).norm() < 0.2);
        assert!((f.determinant() - 1.0).abs() < 1e-12);
        let a: ChainAngles = std::array::from_fn(|i| i as f64);
        assert_eq!(mirrored(&mirrored(&a)), a);
        assert_eq!(mirrored(&a)[3], 7.0);
        assert_eq!(mirrored(&a)[1], -1.0);
    }
}
