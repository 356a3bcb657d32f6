//! The 11-DOF chain: the pelvis rotating about the pelvis centre O (the
//! mid-hip point, origin of F), each hip a ball joint, each knee a hinge;
//! the effectors are the two ankle joint centres in F.
//!
//! Axes of F: x forward (direction of travel), y left, z up. At θ = 0 the
//! legs hang straight down. Rotations (ISB-style, positive the same on
//! both sides):
//!
//! - pelvis: R_p = R_z(rotation) · R_x(obliquity) · R_y(tilt); tilt > 0
//!   anterior (the front goes down), obliquity > 0 raises the left hip,
//!   rotation > 0 turns the pelvis to the left;
//! - hip: R_h = R_p · R_y(−flexion) · R_x(σ · adduction) · R_z(σ · internal
//!   rotation), σ = −1 left, +1 right: flexion > 0 brings the knee forward,
//!   adduction > 0 brings the foot towards the midline, internal rotation
//!   > 0 turns the toes inwards;
//! - knee: R_k = R_h · R_y(−knee), the knee angle negative when flexed
//!   (the paper's Table 1): a flexed knee brings the ankle back.
//!
//! θ = [pelvis tilt, obliquity, rotation, left hip flexion, adduction,
//! rotation, left knee, right hip flexion, adduction, rotation, right
//! knee], radians.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// Degrees of freedom.
pub const DOF: usize = 11;

/// Their names, in θ's order (the columns of `angles.parquet`).
/// The same list as the markers' measured angles (`gait::angles`), so
/// that a stored walk's angles and a synthesised walk's are named alike.
pub const DOF_NAMES: [&str; DOF] = crate::gait::angles::ANGLE_NAMES;

/// A configuration.
pub type Q = SVector<f64, DOF>;
/// The effectors: left ankle (x, y, z) then right ankle, mm in F.
pub type X = SVector<f64, 6>;
/// ∂X/∂θ.
pub type Jacobian = SMatrix<f64, 6, DOF>;

/// A rigid segment's mass and principal moments of inertia about its
/// centre of mass, in the segment's frame (x forward, y left, z along the
/// segment).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentInertia {
    /// Mass, kg.
    pub mass_kg: f64,
    /// Principal moments (about x, y, z), kg·m².
    pub moments_kg_m2: [f64; 3],
}

/// The skeleton: lengths, limits, rest posture and inertias. Constant
/// during a solve.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    /// Distance between the hip joint centres, mm.
    pub hip_width_mm: f64,
    /// Hip to knee joint centre, mm.
    pub femur_mm: f64,
    /// Knee to ankle joint centre, mm.
    pub tibia_mm: f64,
    /// Lower joint limits, rad.
    pub lower: Q,
    /// Upper joint limits, rad.
    pub upper: Q,
    /// The rest posture f3 pulls towards, rad.
    pub rest: Q,
    /// Pelvis with trunk (and upper limbs), left thigh, right thigh, left
    /// shank, right shank.
    pub segments: [SegmentInertia; 5],
}

/// Per-solve workspaces: the frames, joint centres, effectors and
/// Jacobian of the last [`forward_kinematics`] / [`compute_jacobian`].
#[derive(Clone, Debug, Default)]
pub struct Data {
    /// Pelvis orientation in F.
    pub pelvis: Matrix3<f64>,
    /// Thigh orientations (left, right).
    pub thighs: [Matrix3<f64>; 2],
    /// Shank orientations.
    pub shanks: [Matrix3<f64>; 2],
    /// Hip joint centres in F, mm.
    pub hips: [Vector3<f64>; 2],
    /// Knee joint centres.
    pub knees: [Vector3<f64>; 2],
    /// Ankle joint centres.
    pub ankles: [Vector3<f64>; 2],
    /// Each DOF's axis in F, signed so that dR/dθ = `[axis]×` R.
    pub axes: [Vector3<f64>; DOF],
    /// ∂X/∂θ at the last configuration.
    pub jacobian: Jacobian,
}

/// σ of side `s` (0 left, 1 right).
fn sigma(s: usize) -> f64 {
    if s == 0 { -1.0 } else { 1.0 }
}

/// The sign each DOF's angle takes in its elementary rotation: the
/// pelvis's three as they are, flexion and knee negated (R_y(−θ)), the
/// adduction and rotation by σ (−1 left, +1 right).
pub const ROTATION_SIGN: [f64; DOF] = [1.0, 1.0, 1.0, -1.0, -1.0, -1.0, -1.0, -1.0, 1.0, 1.0, -1.0];

/// The sines and cosines of the elementary rotations of a configuration:
/// entry i is of `ROTATION_SIGN[i] · θ[i]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointTrig {
    /// sin of each elementary rotation's angle.
    pub sin: [f64; DOF],
    /// cos of each elementary rotation's angle.
    pub cos: [f64; DOF],
}

impl Default for JointTrig {
    fn default() -> JointTrig {
        JointTrig {
            sin: [0.0; DOF],
            cos: [1.0; DOF],
        }
    }
}

/// The sines and cosines of the elementary rotations at `q`.
pub fn joint_trig(q: &Q) -> JointTrig {
    let mut t = JointTrig::default();
    for i in 0..DOF {
        let (s, c) = (ROTATION_SIGN[i] * q[i]).sin_cos();
        t.sin[i] = s;
        t.cos[i] = c;
    }
    t
}

/// R_z of the angle whose sine and cosine are `s`, `c`.
fn rz(s: f64, c: f64) -> Matrix3<f64> {
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// m · R_x: columns 1 and 2 mixed, the products and sums in the order of
/// the full 3 × 3 product (whose other terms are exact zeros), so the
/// result is the same to the bit.
fn mul_rx(m: &Matrix3<f64>, s: f64, c: f64) -> Matrix3<f64> {
    let (c0, c1, c2) = (m.column(0), m.column(1), m.column(2));
    Matrix3::from_columns(&[c0.into_owned(), c1 * c + c2 * s, c1 * -s + c2 * c])
}

/// m · R_y: columns 0 and 2 mixed (as [`mul_rx`]).
fn mul_ry(m: &Matrix3<f64>, s: f64, c: f64) -> Matrix3<f64> {
    let (c0, c1, c2) = (m.column(0), m.column(1), m.column(2));
    Matrix3::from_columns(&[c0 * c + c2 * -s, c1.into_owned(), c0 * s + c2 * c])
}

/// m · R_z: columns 0 and 1 mixed (as [`mul_rx`]).
fn mul_rz(m: &Matrix3<f64>, s: f64, c: f64) -> Matrix3<f64> {
    let (c0, c1, c2) = (m.column(0), m.column(1), m.column(2));
    Matrix3::from_columns(&[c0 * c + c1 * s, c0 * -s + c1 * c, c2.into_owned()])
}

/// Orients every segment in `data` from the sines and cosines `t` of a
/// configuration ([`joint_trig`]): the pelvis, thigh and shank frames and
/// the DOFs' axes, not the joint centres (what f2 needs).
pub fn frame_kinematics(data: &mut Data, t: &JointTrig) {
    let (s, c) = (&t.sin, &t.cos);
    let rot_z = rz(s[2], c[2]);
    let rot_zx = mul_rx(&rot_z, s[1], c[1]);
    let pelvis = mul_ry(&rot_zx, s[0], c[0]);
    data.pelvis = pelvis;
    data.axes[2] = Vector3::z();
    data.axes[1] = rot_z.column(0).into_owned();
    data.axes[0] = rot_zx.column(1).into_owned();
    for side in 0..2 {
        let b = 3 + 4 * side;
        let sg = sigma(side);
        let f = mul_ry(&pelvis, s[b], c[b]);
        let fa = mul_rx(&f, s[b + 1], c[b + 1]);
        let thigh = mul_rz(&fa, s[b + 2], c[b + 2]);
        let shank = mul_ry(&thigh, s[b + 3], c[b + 3]);
        data.axes[b] = -pelvis.column(1);
        data.axes[b + 1] = sg * f.column(0);
        data.axes[b + 2] = sg * fa.column(2);
        data.axes[b + 3] = -thigh.column(1);
        data.thighs[side] = thigh;
        data.shanks[side] = shank;
    }
}

/// Places every segment of `model` at configuration `q` in `data`: frames,
/// joint centres, ankles and the DOFs' axes.
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &Q) {
    frame_kinematics(data, &joint_trig(q));
    let half = model.hip_width_mm / 2.0;
    for s in 0..2 {
        let offset = Vector3::new(0.0, if s == 0 { half } else { -half }, 0.0);
        let hip = data.pelvis * offset;
        let knee = hip + data.thighs[s] * Vector3::new(0.0, 0.0, -model.femur_mm);
        let ankle = knee + data.shanks[s] * Vector3::new(0.0, 0.0, -model.tibia_mm);
        data.hips[s] = hip;
        data.knees[s] = knee;
        data.ankles[s] = ankle;
    }
}

/// The effectors of the last [`forward_kinematics`].
pub fn effectors(data: &Data) -> X {
    let (l, r) = (data.ankles[0], data.ankles[1]);
    X::new(l.x, l.y, l.z, r.x, r.y, r.z)
}

/// ∂X/∂θ at the last [`forward_kinematics`], analytic: a DOF turning
/// about axis a through point p moves an effector at A by a × (A − p).
pub fn compute_jacobian(data: &mut Data) {
    let mut j = Jacobian::zeros();
    for s in 0..2 {
        let a = data.ankles[s];
        let rows = 3 * s;
        let mut put = |col: usize, v: Vector3<f64>| {
            for k in 0..3 {
                j[(rows + k, col)] = v[k];
            }
        };
        // The pelvis turns about O.
        for d in 0..3 {
            put(d, data.axes[d].cross(&a));
        }
        let b = 3 + 4 * s;
        for d in 0..3 {
            put(b + d, data.axes[b + d].cross(&(a - data.hips[s])));
        }
        put(b + 3, data.axes[b + 3].cross(&(a - data.knees[s])));
    }
    data.jacobian = j;
}

/// Δθ = Jᵀ (J Jᵀ + λ² I)⁻¹ ΔX, the damped least-squares step towards
/// ΔX; λ grows from 0 as the smallest singular value of J falls below
/// `threshold` (mm per rad), so that the straight-knee singularity gives
/// a bounded step instead of an infinite one (Nakamura & Hanafusa 1986).
pub fn damped_pseudo_inverse_step(j: &Jacobian, dx: &X, threshold: f64) -> Q {
    let jjt = j * j.transpose();
    // σ_min² from below: the pivots of the LDLᵀ elimination of the
    // symmetric positive matrix J Jᵀ are Schur-complement diagonals, each
    // at least its smallest eigenvalue σ_min², and one of them goes to 0
    // with it; their minimum is a cheap measure of how near singular J is.
    let mut lambda2 = 0.0;
    let mut m = jjt;
    let mut min_pivot = f64::INFINITY;
    for k in 0..6 {
        let p = m[(k, k)];
        min_pivot = min_pivot.min(p);
        if p <= 0.0 {
            break;
        }
        for i in k + 1..6 {
            let f = m[(i, k)] / p;
            for c in k..6 {
                m[(i, c)] -= f * m[(k, c)];
            }
        }
    }
    // λ² = λ_max² (1 − (σ/ε)²) below ε = `threshold`, λ_max = ε / 10.
    let t2 = threshold * threshold;
    if min_pivot < t2 {
        let r = (min_pivot.max(0.0) / t2).min(1.0);
        lambda2 = (1.0 - r) * t2 * 0.01;
    }
    let mut a = jjt;
    for k in 0..6 {
        a[(k, k)] += lambda2;
    }
    match a.cholesky() {
        Some(c) => j.transpose() * c.solve(dx),
        None => Q::zeros(),
    }
}

/// An orthonormal basis of the null space of J (5 columns when J has
/// full rank 6), from the Householder QR of Jᵀ: the last five columns of
/// its full Q. On plain arrays in loops of constant length (a reflector's
/// entries above its own index are zeros, which add nothing), so that
/// they unroll: nalgebra's indexing made it the largest share of a
/// frame's solve after the search itself.
pub fn null_space_basis(j: &Jacobian) -> SMatrix<f64, DOF, 5> {
    // a[c] is column c of Jᵀ (row c of J).
    let mut a = [[0.0; DOF]; 6];
    for (c, col) in a.iter_mut().enumerate() {
        for (i, x) in col.iter_mut().enumerate() {
            *x = j[(c, i)];
        }
    }
    let dot = |p: &[f64; DOF], q: &[f64; DOF]| {
        let mut d = 0.0;
        for i in 0..DOF {
            d += p[i] * q[i];
        }
        d
    };
    // vs[k]: the k-th unit reflector H_k = I − 2 v vᵀ, zero above k.
    let mut vs = [[0.0; DOF]; 6];
    for k in 0..6 {
        let mut v = [0.0; DOF];
        for i in 0..DOF {
            if i >= k {
                v[i] = a[k][i];
            }
        }
        let norm = dot(&v, &v).sqrt();
        let alpha = if a[k][k] > 0.0 { -norm } else { norm };
        v[k] -= alpha;
        let vn = dot(&v, &v);
        if vn > 0.0 {
            let inv = 1.0 / vn.sqrt();
            for x in v.iter_mut() {
                *x *= inv;
            }
            // A ← (I − 2vvᵀ) A, on the columns not yet reduced.
            for col in a[k..].iter_mut() {
                let d = 2.0 * dot(&v, col);
                for i in 0..DOF {
                    col[i] -= v[i] * d;
                }
            }
        }
        vs[k] = v;
    }
    // Q e_c for c = 6..11: H_6 .. H_1 applied in reverse order, each to
    // the five columns at once (five independent dot products: one
    // column's chain of reflectors is one long dependency).
    let mut e = [[0.0; DOF]; 5];
    for (c, col) in e.iter_mut().enumerate() {
        col[6 + c] = 1.0;
    }
    for v in vs.iter().rev() {
        for col in e.iter_mut() {
            let d = 2.0 * dot(v, col);
            for i in 0..DOF {
                col[i] -= v[i] * d;
            }
        }
    }
    let mut basis = SMatrix::<f64, DOF, 5>::zeros();
    for (c, col) in e.iter().enumerate() {
        for (i, x) in col.iter().enumerate() {
            basis[(i, c)] = *x;
        }
    }
    basis
}

impl Model {
    /// The length of the pelvis-and-trunk segment, scaled from the leg
    /// (0.6 m for a 0.88 m femur + tibia), mm.
    pub fn trunk_length_mm(&self) -> f64 {
        0.6 * (self.femur_mm + self.tibia_mm) / 0.88
    }

    /// A human lower body for a subject of `femur_mm`, `tibia_mm` and
    /// `hip_width_mm`, of `mass_kg`: joint limits from the normal ranges
    /// of motion, the rest posture standing (knees slightly bent), and
    /// segment inertias from de Leva (1996), trunk, head and arms one
    /// rigid body with the pelvis.
    pub fn human(femur_mm: f64, tibia_mm: f64, hip_width_mm: f64, mass_kg: f64) -> Model {
        let d = f64::to_radians;
        let limits = |l: [f64; 4], u: [f64; 4]| -> (Q, Q) {
            let mut lo = Q::zeros();
            let mut hi = Q::zeros();
            // Pelvis: tilt, obliquity, rotation.
            lo[0] = d(-20.0);
            hi[0] = d(30.0);
            lo[1] = d(-20.0);
            hi[1] = d(20.0);
            lo[2] = d(-30.0);
            hi[2] = d(30.0);
            for s in 0..2 {
                for k in 0..4 {
                    lo[3 + 4 * s + k] = d(l[k]);
                    hi[3 + 4 * s + k] = d(u[k]);
                }
            }
            (lo, hi)
        };
        // Hip flexion −30..120, adduction −45..30, rotation −45..45, knee
        // −140..0 (negative flexed).
        let (lower, upper) = limits([-30.0, -45.0, -45.0, -140.0], [120.0, 30.0, 45.0, 0.0]);
        let mut rest = Q::zeros();
        for s in 0..2 {
            rest[3 + 4 * s] = d(5.0);
            rest[3 + 4 * s + 3] = d(-5.0);
        }
        // de Leva (1996), male: mass fractions and radii of gyration
        // (sagittal, transverse, longitudinal) as fractions of the
        // segment length; thigh 14.16 %, (0.329, 0.329, 0.149); shank
        // 4.33 %, (0.255, 0.249, 0.103); the rest of the body above the
        // hips (trunk, head, arms) 100 − 2 (14.16 + 4.33 + 1.37) %.
        let seg = |fraction: f64, length_mm: f64, r: [f64; 3]| {
            let m = mass_kg * fraction;
            let l = length_mm / 1000.0;
            SegmentInertia {
                mass_kg: m,
                moments_kg_m2: [
                    m * (r[0] * l).powi(2),
                    m * (r[1] * l).powi(2),
                    m * (r[2] * l).powi(2),
                ],
            }
        };
        let thigh = seg(0.1416, femur_mm, [0.329, 0.329, 0.149]);
        let shank = seg(0.0433, tibia_mm, [0.255, 0.249, 0.103]);
        // Trunk with head and arms: about 0.6 m tall for a 1.75 m adult,
        // scaled by the leg; radii from de Leva's trunk (0.328, 0.306,
        // 0.169 of its length).
        let trunk_len = 0.6 * (femur_mm + tibia_mm) / 0.88;
        let trunk = seg(
            1.0 - 2.0 * (0.1416 + 0.0433 + 0.0137),
            trunk_len,
            [0.328, 0.306, 0.169],
        );
        Model {
            hip_width_mm,
            femur_mm,
            tibia_mm,
            lower,
            upper,
            rest,
            segments: [trunk, thigh, thigh, shank, shank],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> Model {
        Model::human(479.0, 458.0, 180.0, 70.0)
    }

    fn pose(seed: u64) -> Q {
        let mut s = seed;
        Q::from_fn(|_, _| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 1.2
        })
    }

    #[test]
    fn forward_kinematics_at_known_poses() {
        let m = model();
        let mut d = Data::default();
        forward_kinematics(&m, &mut d, &Q::zeros());
        let leg = m.femur_mm + m.tibia_mm;
        assert!((d.ankles[0] - Vector3::new(0.0, 90.0, -leg)).norm() < 1e-9);
        assert!((d.ankles[1] - Vector3::new(0.0, -90.0, -leg)).norm() < 1e-9);
        // Left hip flexed 90°: the leg points forward.
        let mut q = Q::zeros();
        q[3] = std::f64::consts::FRAC_PI_2;
        forward_kinematics(&m, &mut d, &q);
        assert!((d.ankles[0] - Vector3::new(leg, 90.0, 0.0)).norm() < 1e-9);
        // Right knee flexed 90° (−π/2): the ankle goes back.
        let mut q = Q::zeros();
        q[10] = -std::f64::consts::FRAC_PI_2;
        forward_kinematics(&m, &mut d, &q);
        let want = Vector3::new(-m.tibia_mm, -90.0, -m.femur_mm);
        assert!((d.ankles[1] - want).norm() < 1e-9);
        // Adduction brings each foot towards the midline.
        let mut q = Q::zeros();
        q[4] = 0.2;
        q[8] = 0.2;
        forward_kinematics(&m, &mut d, &q);
        assert!(d.ankles[0].y < 90.0 && d.ankles[1].y > -90.0);
        // Anterior tilt moves both hips' fronts down: with the legs hanging,
        // the ankles go backward... the legs rotate with the pelvis, so the
        // ankles swing back.
        let mut q = Q::zeros();
        q[0] = 0.3;
        forward_kinematics(&m, &mut d, &q);
        assert!(d.ankles[0].x < 0.0 && d.ankles[1].x < 0.0);
        // Obliquity raises the left hip.
        let mut q = Q::zeros();
        q[1] = 0.1;
        forward_kinematics(&m, &mut d, &q);
        assert!(d.hips[0].z > 0.0 && d.hips[1].z < 0.0);
        // Segment lengths hold at any pose.
        forward_kinematics(&m, &mut d, &pose(3));
        for s in 0..2 {
            assert!(((d.knees[s] - d.hips[s]).norm() - m.femur_mm).abs() < 1e-9);
            assert!(((d.ankles[s] - d.knees[s]).norm() - m.tibia_mm).abs() < 1e-9);
            assert!((d.hips[s].norm() - 90.0).abs() < 1e-9);
        }
    }

    #[test]
    fn the_jacobian_matches_finite_differences() {
        let m = model();
        let mut d = Data::default();
        for seed in 0..20 {
            let q = pose(seed);
            forward_kinematics(&m, &mut d, &q);
            compute_jacobian(&mut d);
            let j = d.jacobian;
            let h = 1e-6;
            for c in 0..DOF {
                let (mut a, mut b) = (q, q);
                a[c] += h;
                b[c] -= h;
                forward_kinematics(&m, &mut d, &a);
                let xa = effectors(&d);
                forward_kinematics(&m, &mut d, &b);
                let xb = effectors(&d);
                let fd = (xa - xb) / (2.0 * h);
                for r in 0..6 {
                    assert!(
                        (fd[r] - j[(r, c)]).abs() < 1e-4,
                        "seed {seed} dof {c} row {r}: {} vs {}",
                        fd[r],
                        j[(r, c)]
                    );
                }
            }
        }
    }

    #[test]
    fn the_null_space_basis_is_orthonormal_and_annihilated_by_j() {
        let m = model();
        let mut d = Data::default();
        for seed in 0..10 {
            forward_kinematics(&m, &mut d, &pose(seed));
            compute_jacobian(&mut d);
            let b = null_space_basis(&d.jacobian);
            assert!((d.jacobian * b).norm() < 1e-9 * d.jacobian.norm());
            assert!((b.transpose() * b - SMatrix::<f64, 5, 5>::identity()).norm() < 1e-12);
        }
    }

    #[test]
    fn damped_steps_converge_and_stay_bounded_at_the_straight_knee() {
        let m = model();
        let mut d = Data::default();
        let q0 = pose(5);
        forward_kinematics(&m, &mut d, &q0);
        let target = effectors(&d) + X::new(10.0, -5.0, 8.0, -6.0, 4.0, 12.0);
        let mut q = q0;
        for _ in 0..6 {
            forward_kinematics(&m, &mut d, &q);
            compute_jacobian(&mut d);
            let dx = target - effectors(&d);
            q += damped_pseudo_inverse_step(&d.jacobian, &dx, 50.0);
        }
        forward_kinematics(&m, &mut d, &q);
        assert!((target - effectors(&d)).norm() < 1e-6);
        // Straight legs, a target beyond reach: the step stays finite.
        forward_kinematics(&m, &mut d, &Q::zeros());
        compute_jacobian(&mut d);
        let dx = X::new(0.0, 0.0, -50.0, 0.0, 0.0, -50.0);
        let step = damped_pseudo_inverse_step(&d.jacobian, &dx, 50.0);
        assert!(
            step.iter().all(|x| x.is_finite()) && step.norm() < 10.0,
            "{step}"
        );
    }
}
