//! The secondary tasks the null space of the ankles' task is spent on
//! (paper §2.2): f1 keeps the joints from their limits, f2 the rotational
//! kinetic energy of the five segments low, f3 the posture near rest.

use nalgebra::{Matrix3, SMatrix, Vector3};

use super::chain::{DOF, Data, JointTrig, Model, Q, ROTATION_SIGN};

/// f1: per DOF, exp((θ − upper)/w) + exp((lower − θ)/w), w a fortieth of
/// its range: near 0 inside the range, rising steeply at either limit
/// (the bathtub of the paper's Figure 6), e⁻²⁰ ≈ 2·10⁻⁹ at mid-range.
pub fn joint_limit_cost(model: &Model, q: &Q) -> f64 {
    (0..DOF)
        .map(|i| {
            let (l, u) = (model.lower[i], model.upper[i]);
            let w = (u - l).abs().max(1e-6) / 40.0;
            ((q[i] - u) / w).exp() + ((l - q[i]) / w).exp()
        })
        .sum()
}

/// Whether `q` is within the limits of `model` at every DOF.
pub fn within_limits(model: &Model, q: &Q) -> bool {
    (0..DOF).all(|i| q[i] >= model.lower[i] - 1e-9 && q[i] <= model.upper[i] + 1e-9)
}

/// f2: the rotational kinetic energy ½ Σ ωᵀ I ω of the pelvis (with the
/// trunk), the thighs and the shanks, J, at configuration `q` (whose
/// [`forward_kinematics`](super::forward_kinematics) is in `data`) moving
/// from `q_prev` in `dt` seconds. Each segment's angular velocity is the
/// sum of its chain's axes times their rates, taken into the segment's
/// frame for its principal moments.
pub fn rotational_kinetic_energy(model: &Model, data: &Data, q: &Q, q_prev: &Q, dt: f64) -> f64 {
    let rate = (q - q_prev) / dt;
    let mut w_pelvis = Vector3::zeros();
    for d in 0..3 {
        w_pelvis += data.axes[d] * rate[d];
    }
    let energy = |w: &Vector3<f64>, r: &nalgebra::Matrix3<f64>, k: usize| {
        let b = r.transpose() * w;
        let i = model.segments[k].moments_kg_m2;
        0.5 * (i[0] * b.x * b.x + i[1] * b.y * b.y + i[2] * b.z * b.z)
    };
    let mut e = energy(&w_pelvis, &data.pelvis, 0);
    for s in 0..2 {
        let b = 3 + 4 * s;
        let mut w_thigh = w_pelvis;
        for d in 0..3 {
            w_thigh += data.axes[b + d] * rate[b + d];
        }
        let w_shank = w_thigh + data.axes[b + 3] * rate[b + 3];
        e += energy(&w_thigh, &data.thighs[s], 1 + s);
        e += energy(&w_shank, &data.shanks[s], 3 + s);
    }
    e
}

/// f2 as [`rotational_kinetic_energy`] at `q` (the sines and cosines of
/// its elementary rotations in `trig`, [`joint_trig`](super::chain::joint_trig))
/// coming from `q_prev` in `dt`, each segment's angular velocity carried
/// down the chain in the segments' own frames, ω_child = R_jointᵀ
/// ω_parent + e ȧ (e the joint's axis, ȧ its angle's rate): the same
/// energy without the segments' frames, the principal moments applied
/// directly.
pub fn rotational_kinetic_energy_in_body_frames(
    model: &Model,
    trig: &JointTrig,
    q: &Q,
    q_prev: &Q,
    dt: f64,
) -> f64 {
    let (s, c) = (&trig.sin, &trig.cos);
    let rate = |i: usize| ROTATION_SIGN[i] * ((q[i] - q_prev[i]) / dt);
    // Rᵀ w for the elementary rotations of angle i.
    let rx_t = |w: Vector3<f64>, i: usize| {
        Vector3::new(w.x, c[i] * w.y + s[i] * w.z, c[i] * w.z - s[i] * w.y)
    };
    let ry_t = |w: Vector3<f64>, i: usize| {
        Vector3::new(c[i] * w.x - s[i] * w.z, w.y, s[i] * w.x + c[i] * w.z)
    };
    let rz_t = |w: Vector3<f64>, i: usize| {
        Vector3::new(c[i] * w.x + s[i] * w.y, c[i] * w.y - s[i] * w.x, w.z)
    };
    let energy = |b: &Vector3<f64>, k: usize| {
        let i = model.segments[k].moments_kg_m2;
        0.5 * (i[0] * b.x * b.x + i[1] * b.y * b.y + i[2] * b.z * b.z)
    };
    // Pelvis: R_z(2) R_x(1) R_y(0).
    let mut w = Vector3::new(0.0, 0.0, rate(2));
    w = rx_t(w, 1);
    w.x += rate(1);
    w = ry_t(w, 0);
    w.y += rate(0);
    let mut e = energy(&w, 0);
    for side in 0..2 {
        let b = 3 + 4 * side;
        let mut t = ry_t(w, b);
        t.y += rate(b);
        t = rx_t(t, b + 1);
        t.x += rate(b + 1);
        t = rz_t(t, b + 2);
        t.z += rate(b + 2);
        let mut k = ry_t(t, b + 3);
        k.y += rate(b + 3);
        e += energy(&t, 1 + side);
        e += energy(&k, 3 + side);
    }
    e
}

/// f2's joint-space inertia: f2 = ½ θ̇ᵀ M θ̇ with M = Σ J_ωᵀ (R I Rᵀ) J_ω
/// over the five segments, J_ω a segment's chain of axes, R its frame and
/// I its principal moments; kg·m², at the configuration whose
/// [`forward_kinematics`](super::forward_kinematics) is in `data`. It is
/// the curvature of f2 in θ: the quadratic model of the null-space search
/// (see [`solve`](super::solve)).
pub fn rotational_inertia_matrix(model: &Model, data: &Data) -> SMatrix<f64, DOF, DOF> {
    let mut m = SMatrix::<f64, DOF, DOF>::zeros();
    let world = |r: &Matrix3<f64>, k: usize| {
        let i = model.segments[k].moments_kg_m2;
        r * Matrix3::from_diagonal(&Vector3::new(i[0], i[1], i[2])) * r.transpose()
    };
    let mut add = |chain: &[usize], w: &Matrix3<f64>| {
        for &a in chain {
            let wa = w * data.axes[a];
            for &b in chain {
                m[(a, b)] += data.axes[b].dot(&wa);
            }
        }
    };
    add(&[0, 1, 2], &world(&data.pelvis, 0));
    for s in 0..2 {
        let b = 3 + 4 * s;
        add(&[0, 1, 2, b, b + 1, b + 2], &world(&data.thighs[s], 1 + s));
        add(
            &[0, 1, 2, b, b + 1, b + 2, b + 3],
            &world(&data.shanks[s], 3 + s),
        );
    }
    m
}

/// f1's gradient and the diagonal of its Hessian (f1 is a sum of one
/// function per DOF), at `q`.
pub fn joint_limit_derivatives(model: &Model, q: &Q) -> (Q, Q) {
    let mut exps = [Q::zeros(); 2];
    for i in 0..DOF {
        let (l, u) = (model.lower[i], model.upper[i]);
        let w = (u - l).abs().max(1e-6) / 40.0;
        exps[0][i] = ((q[i] - u) / w).exp();
        exps[1][i] = ((l - q[i]) / w).exp();
    }
    joint_limit_derivatives_from(model, &exps)
}

/// [`joint_limit_derivatives`] from f1's two exponentials at q,
/// exp((θ − upper)/w) and exp((lower − θ)/w) per DOF, when they are
/// already known (the null-space search's workspace holds them).
pub fn joint_limit_derivatives_from(model: &Model, exps: &[Q; 2]) -> (Q, Q) {
    let mut g = Q::zeros();
    let mut h = Q::zeros();
    for i in 0..DOF {
        let (l, u) = (model.lower[i], model.upper[i]);
        let w = (u - l).abs().max(1e-6) / 40.0;
        let (a, b) = (exps[0][i], exps[1][i]);
        g[i] = (a - b) / w;
        h[i] = (a + b) / (w * w);
    }
    (g, h)
}

/// f3: the squared distance to the rest posture `rest`, rad²: the
/// model's constant one (`Model::rest`, the paper's) or the frame's of a
/// time-varying posture prior (`synth::prior`).
pub fn rest_posture_cost(rest: &Q, q: &Q) -> f64 {
    (q - rest).norm_squared()
}

#[cfg(test)]
mod tests {
    use super::super::chain::forward_kinematics;
    use super::*;

    #[test]
    fn the_tasks_behave() {
        let m = Model::human(450.0, 430.0, 170.0, 70.0);
        let mid = (m.lower + m.upper) / 2.0;
        assert!(joint_limit_cost(&m, &mid) < 1e-6);
        let mut near = mid;
        near[6] = m.lower[6] + 0.01;
        assert!(joint_limit_cost(&m, &near) > 0.5);
        assert!(within_limits(&m, &mid) && within_limits(&m, &near));
        near[6] = m.lower[6] - 0.01;
        assert!(!within_limits(&m, &near));
        assert_eq!(rest_posture_cost(&m.rest, &m.rest), 0.0);
        // A thigh alone swinging at ω about its lateral axis: ½ I_yy ω².
        let mut d = Data::default();
        let q0 = Q::zeros();
        let mut q1 = Q::zeros();
        q1[3] = 0.01;
        forward_kinematics(&m, &mut d, &q1);
        let dt = 0.01;
        let e = rotational_kinetic_energy(&m, &d, &q1, &q0, dt);
        let (ti, si) = (
            m.segments[1].moments_kg_m2[1],
            m.segments[3].moments_kg_m2[1],
        );
        let want = 0.5 * (ti + si) * 1.0; // ω = 1 rad/s, the shank turns with it
        assert!((e - want).abs() < 1e-12, "{e} {want}");
        assert_eq!(rotational_kinetic_energy(&m, &d, &q1, &q1, dt), 0.0);
    }

    #[test]
    fn the_inertia_matrix_gives_f2_and_the_limit_derivatives_match_differences() {
        let m = Model::human(450.0, 430.0, 170.0, 70.0);
        let mut d = Data::default();
        let mut q = Q::zeros();
        let mut q_prev = Q::zeros();
        for i in 0..DOF {
            q[i] = 0.1 * ((i as f64) * 0.7).sin() + m.rest[i];
            q_prev[i] = q[i] - 0.003 * ((i as f64) * 1.3).cos();
        }
        forward_kinematics(&m, &mut d, &q);
        let dt = 0.01;
        let rate = (q - q_prev) / dt;
        let mi = rotational_inertia_matrix(&m, &d);
        let quadratic = 0.5 * (rate.transpose() * mi * rate)[(0, 0)];
        let direct = rotational_kinetic_energy(&m, &d, &q, &q_prev, dt);
        assert!(
            (quadratic - direct).abs() < 1e-12 * direct.max(1.0),
            "{quadratic} {direct}"
        );
        assert!((mi - mi.transpose()).norm() < 1e-12);
        // The same energy carried down the chain in the segments' frames.
        let body = rotational_kinetic_energy_in_body_frames(
            &m,
            &super::super::chain::joint_trig(&q),
            &q,
            &q_prev,
            dt,
        );
        assert!(
            (body - direct).abs() < 1e-12 * direct.max(1.0),
            "{body} {direct}"
        );
        // f1 near a limit, where it is steep.
        let mut near = q;
        near[6] = m.lower[6] + 0.02;
        let (g, h) = joint_limit_derivatives(&m, &near);
        let eps = 1e-6;
        for i in 0..DOF {
            let (mut a, mut b) = (near, near);
            a[i] += eps;
            b[i] -= eps;
            let (fa, fb, f0) = (
                joint_limit_cost(&m, &a),
                joint_limit_cost(&m, &b),
                joint_limit_cost(&m, &near),
            );
            let gd = (fa - fb) / (2.0 * eps);
            let hd = (fa - 2.0 * f0 + fb) / (eps * eps);
            assert!(
                (g[i] - gd).abs() <= 1e-5 * gd.abs().max(1.0),
                "{i}: {} {gd}",
                g[i]
            );
            assert!(
                (h[i] - hd).abs() <= 1e-3 * hd.abs().max(1.0),
                "{i}: {} {hd}",
                h[i]
            );
        }
    }
}
