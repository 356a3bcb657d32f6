//! One frame of the synthesis: Δθ = J⁺ΔX + (I − J⁺J)δ, with ΔX from the
//! current pose to the frame's target (closed loop: the ankles' error does
//! not accumulate), the damped pseudo-inverse near singularities, and δ
//! chosen in an orthonormal basis of the null space (5 dimensions) by
//! multidirectional search on α1 f1 + α2 f2 + α3 f3.

use nalgebra::{SMatrix, SVector};

use super::chain::{
    DOF, Data, JointTrig, Model, Q, ROTATION_SIGN, X, compute_jacobian, damped_pseudo_inverse_step,
    effectors, forward_kinematics, joint_trig, null_space_basis,
};
#[cfg(test)]
use super::mds::multidirectional_search;
use super::mds::{MdsOptions, multidirectional_search_from};
use super::tasks::{
    joint_limit_cost, joint_limit_derivatives_from, rest_posture_cost, rotational_inertia_matrix,
    rotational_kinetic_energy, rotational_kinetic_energy_in_body_frames,
};

/// How a frame is solved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolveOptions {
    /// Weights of f1 (joint limits), f2 (rotational kinetic energy, J)
    /// and f3 (distance to rest, rad²).
    pub alpha: [f64; 3],
    /// Below this smallest singular value of J (mm/rad), steps are damped.
    pub dls_threshold: f64,
    /// Ankle error to reach, mm.
    pub tolerance_mm: f64,
    /// Corrections of the ankles per frame, at most.
    pub max_corrections: usize,
    /// The largest ankle move one correction aims at, mm: a target farther
    /// away is approached in steps, so that the linearisation holds (a
    /// first pose reached from rest, a jump in the path).
    pub max_step_mm: f64,
    /// The null-space search (None: the minimum-norm solution only).
    pub mds: Option<MdsOptions>,
}

impl Default for SolveOptions {
    fn default() -> SolveOptions {
        SolveOptions {
            alpha: [1.0, 0.05, 1.0],
            dls_threshold: 20.0,
            tolerance_mm: 1e-4,
            max_corrections: 12,
            max_step_mm: 25.0,
            // A first simplex of 2.5·10⁻⁴ rad from the quadratic model's
            // minimiser, two contractions to the tolerance: with 10⁻³
            // (before issue 19's speed work) and 5·10⁻⁴ (until stop 20),
            // one and two contractions, ten and twenty evaluations, more.
            // The pipeline's three syntheses' angles are the same to the
            // bit with all three (the search keeps the minimiser there);
            // on bench ik's path the mean secondary cost is 4·10⁻⁶ of
            // itself above 5·10⁻⁴'s and the angles within 0.008°
            // (docs/synth.md, "Speed").
            mds: Some(MdsOptions {
                initial_step: 0.00025,
                tolerance: 1e-4,
                max_iterations: 12,
            }),
        }
    }
}

/// What a frame's solve did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrameReport {
    /// The ankles' distance to their targets at the end, mm (the larger).
    pub error_mm: f64,
    /// Damped pseudo-inverse corrections made.
    pub corrections: usize,
    /// Evaluations of the secondary cost.
    pub evaluations: usize,
    /// The secondary cost at the end.
    pub cost: f64,
}

/// The larger of the two ankles' distances to `target`.
fn ankle_error(data: &Data, target: &X) -> f64 {
    let d = target - effectors(data);
    let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let r = (d[3] * d[3] + d[4] * d[4] + d[5] * d[5]).sqrt();
    l.max(r)
}

/// `target` with each ankle brought within its leg's reach of its hip at
/// the kinematics in `data` (at most [`REACH`] of femur + tibia, along the
/// hip-to-target line): a target beyond reach is approached as near as
/// the straight leg goes instead of driving the chain (the pelvis above
/// all) anywhere in search of it. The ankles' error is still measured
/// against the target itself.
pub fn reachable_target(model: &Model, data: &Data, target: &X) -> X {
    let reach = REACH * (model.femur_mm + model.tibia_mm);
    let mut goal = *target;
    for s in 0..2 {
        let hip = data.hips[s];
        let v = nalgebra::Vector3::new(target[3 * s], target[3 * s + 1], target[3 * s + 2]) - hip;
        let d = v.norm();
        if d > reach {
            let p = hip + v * (reach / d);
            for k in 0..3 {
                goal[3 * s + k] = p[k];
            }
        }
    }
    goal
}

/// The share of femur + tibia a target is kept within (the knee then
/// bends at least about 3.6°, away from the straight-knee singularity).
pub const REACH: f64 = 0.9995;

/// Moves `q` until the ankles are within the tolerance of `target`, or of
/// its [`reachable_target`] when it is out of reach (or the corrections
/// run out); returns the corrections made. `data` holds the kinematics
/// of the final `q` (its Jacobian only where a correction was made from
/// it: the caller computes it when it needs it).
fn reach(model: &Model, data: &mut Data, q: &mut Q, target: &X, o: &SolveOptions) -> usize {
    let mut n = 0;
    loop {
        forward_kinematics(model, data, q);
        let goal = reachable_target(model, data, target);
        if ankle_error(data, &goal) < o.tolerance_mm || n >= o.max_corrections {
            return n;
        }
        compute_jacobian(data);
        let mut dx = goal - effectors(data);
        let norm = dx.norm();
        if norm > o.max_step_mm {
            dx *= o.max_step_mm / norm;
        }
        *q += damped_pseudo_inverse_step(&data.jacobian, &dx, o.dls_threshold);
        n += 1;
    }
}

/// The secondary cost α1 f1 + α2 f2 + α3 f3 at `q` (kinematics in `data`)
/// coming from `q_prev` in `dt`, f3 towards the rest posture `rest`.
pub fn secondary_cost(
    model: &Model,
    data: &Data,
    q: &Q,
    q_prev: &Q,
    dt: f64,
    alpha: &[f64; 3],
    rest: &Q,
) -> f64 {
    alpha[0] * joint_limit_cost(model, q)
        + alpha[1] * rotational_kinetic_energy(model, data, q, q_prev, dt)
        + alpha[2] * rest_posture_cost(rest, q)
}

/// The null-space search's workspace for one frame: what the secondary
/// cost at base + B δ needs that does not depend on δ, computed once per
/// frame by [`prepare_null_space_search`].
#[derive(Clone, Debug, Default)]
pub struct SearchData {
    /// The pose the search moves from (the ankles on their targets).
    pub base: Q,
    /// The previous frame's pose, for f2's rates.
    pub q_prev: Q,
    /// The frame's duration, s.
    pub dt: f64,
    /// The weights of f1, f2, f3.
    pub alpha: [f64; 3],
    /// The rest posture f3 draws towards at this frame.
    pub rest: Q,
    /// The orthonormal basis B of the null space at `base`.
    pub basis: SMatrix<f64, DOF, 5>,
    /// The sines and cosines of `base`'s elementary rotations.
    pub trig: JointTrig,
    /// f1's two exponentials at `base`, exp((θ − upper)/w) and
    /// exp((lower − θ)/w), per DOF.
    pub limit_exp: [Q; 2],
    /// 1/w per DOF, w f1's width (a fortieth of the range).
    pub limit_inv_width: Q,
}

/// Fills `search` for a search from `base` (whose null-space basis is
/// `basis`) coming from `q_prev` in `dt`, f3 towards `rest`.
#[allow(clippy::too_many_arguments)]
pub fn prepare_null_space_search(
    model: &Model,
    search: &mut SearchData,
    base: &Q,
    q_prev: &Q,
    dt: f64,
    alpha: &[f64; 3],
    basis: &SMatrix<f64, DOF, 5>,
    rest: &Q,
) {
    search.rest = *rest;
    search.base = *base;
    search.q_prev = *q_prev;
    search.dt = dt;
    search.alpha = *alpha;
    search.basis = *basis;
    search.trig = joint_trig(base);
    for i in 0..DOF {
        let (l, u) = (model.lower[i], model.upper[i]);
        let w = (u - l).abs().max(1e-6) / 40.0;
        search.limit_exp[0][i] = ((base[i] - u) / w).exp();
        search.limit_exp[1][i] = ((l - base[i]) / w).exp();
        search.limit_inv_width[i] = 1.0 / w;
    }
}

/// sin(a + e) and cos(a + e) from `s` = sin a and `c` = cos a: the
/// addition formulas, sin e and cos e − 1 by their Taylor series below
/// 0.1 rad (the first term left out is below 2·10⁻²³), libm's beyond.
fn sin_cos_offset(s: f64, c: f64, e: f64) -> (f64, f64) {
    let a = e.abs();
    let e2 = e * e;
    let (se, cm1) = if a < 0.02 {
        // Terms left out below 2·10⁻²¹ of e.
        let se =
            e * (1.0 - e2 * (1.0 / 6.0) * (1.0 - e2 * (1.0 / 20.0) * (1.0 - e2 * (1.0 / 42.0))));
        let cm1 = -e2
            * 0.5
            * (1.0 - e2 * (1.0 / 12.0) * (1.0 - e2 * (1.0 / 30.0) * (1.0 - e2 * (1.0 / 56.0))));
        (se, cm1)
    } else if a < 0.1 {
        let se = e
            * (1.0
                - e2 * (1.0 / 6.0)
                    * (1.0
                        - e2 * (1.0 / 20.0)
                            * (1.0
                                - e2 * (1.0 / 42.0)
                                    * (1.0 - e2 * (1.0 / 72.0) * (1.0 - e2 * (1.0 / 110.0))))));
        let cm1 = -e2
            * 0.5
            * (1.0
                - e2 * (1.0 / 12.0)
                    * (1.0
                        - e2 * (1.0 / 30.0)
                            * (1.0
                                - e2 * (1.0 / 56.0)
                                    * (1.0 - e2 * (1.0 / 90.0) * (1.0 - e2 * (1.0 / 132.0))))));
        (se, cm1)
    } else {
        let (se, ce) = e.sin_cos();
        (se, ce - 1.0)
    };
    (s + (s * cm1 + c * se), c + (c * cm1 - s * se))
}

/// 1/k! for k = 0..=17.
const INVERSE_FACTORIALS: [f64; 18] = {
    let mut a = [1.0; 18];
    let mut k = 1;
    while k < 18 {
        a[k] = a[k - 1] / k as f64;
        k += 1;
    }
    a
};

/// cosh x and sinh x by their Taylor series below |x| = 0.5, to x¹⁶
/// and x¹⁷ (to x⁸, x⁹ below 0.03 and x¹², x¹³ below 0.125: the first
/// terms left out below 10⁻¹⁹ of cosh x), so that exp(±x) = cosh x ±
/// sinh x come together without a division; None beyond.
fn cosh_sinh_near_zero(x: f64) -> Option<(f64, f64)> {
    let a = x.abs();
    let y = x * x;
    // One Horner pair per range, of a constant length, unrolled.
    let (even, odd) = if a < 0.03 {
        cosh_sinh_series::<4>(y)
    } else if a < 0.125 {
        cosh_sinh_series::<6>(y)
    } else if a < 0.5 {
        cosh_sinh_series::<8>(y)
    } else {
        return None;
    };
    Some((even, odd * x))
}

/// Σ y^k/(2k)! and Σ y^k/(2k+1)! for k = 0..=N, by Horner (cosh x and
/// sinh x / x at y = x²).
#[inline(always)]
fn cosh_sinh_series<const N: usize>(y: f64) -> (f64, f64) {
    let (mut even, mut odd) = (INVERSE_FACTORIALS[2 * N], INVERSE_FACTORIALS[2 * N + 1]);
    for k in (0..N).rev() {
        even = even * y + INVERSE_FACTORIALS[2 * k];
        odd = odd * y + INVERSE_FACTORIALS[2 * k + 1];
    }
    (even, odd)
}

/// The secondary cost α1 f1 + α2 f2 + α3 f3 at base + B δ (`search` from
/// [`prepare_null_space_search`]): [`secondary_cost`] to a few ulps, with
/// the sines and cosines from the base's by the addition formulas, f1's
/// exponentials from the base's times exp(±φ/w), φ = B δ, and f2 carried
/// down the chain in the segments' own frames (no frame nor joint centre
/// placed).
pub fn null_space_secondary_cost(model: &Model, search: &mut SearchData, delta: &[f64; 5]) -> f64 {
    let phi = search.basis * SVector::<f64, 5>::from_column_slice(delta);
    let q = search.base + phi;
    let mut t = JointTrig::default();
    for i in 0..DOF {
        let (s, c) = sin_cos_offset(
            search.trig.sin[i],
            search.trig.cos[i],
            ROTATION_SIGN[i] * phi[i],
        );
        t.sin[i] = s;
        t.cos[i] = c;
    }
    let a = &search.alpha;
    let mut f1 = 0.0;
    for i in 0..DOF {
        // exp((θ − upper)/w) = exp((base − upper)/w) · exp(φ/w), and
        // exp((lower − θ)/w) = exp((lower − base)/w) · exp(−φ/w).
        let x = phi[i] * search.limit_inv_width[i];
        let (up, low) = (search.limit_exp[0][i], search.limit_exp[1][i]);
        f1 += match cosh_sinh_near_zero(x) {
            Some((ch, sh)) => up * (ch + sh) + low * (ch - sh),
            None => {
                let e = x.exp();
                up * e + low / e
            }
        };
    }
    a[0] * f1
        + a[1] * rotational_kinetic_energy_in_body_frames(model, &t, &q, &search.q_prev, search.dt)
        + a[2] * rest_posture_cost(&search.rest, &q)
}

/// The minimiser in the null space (coordinates in `basis`) of the
/// secondary cost's quadratic model at `q` (kinematics in `data`): f1's
/// gradient and diagonal curvature, f2 = ½ θ̇ᵀ M θ̇ with M frozen at `q`,
/// f3 exactly; a Newton step. The search starts from it: the cost is
/// smooth, and f2's curvature (α2 M / Δt²) differs between null-space
/// directions by orders of magnitude, a valley a simplex started at 0
/// creeps along. Zero when the model's curvature is not positive.
#[allow(clippy::too_many_arguments)]
pub fn quadratic_model_minimiser(
    model: &Model,
    data: &Data,
    q: &Q,
    q_prev: &Q,
    dt: f64,
    alpha: &[f64; 3],
    basis: &nalgebra::SMatrix<f64, { super::DOF }, 5>,
    rest: &Q,
) -> [f64; 5] {
    let mut search = SearchData::default();
    prepare_null_space_search(model, &mut search, q, q_prev, dt, alpha, basis, rest);
    quadratic_model_minimiser_of(model, data, &search)
}

/// [`quadratic_model_minimiser`] at the search's base, from the
/// workspace [`prepare_null_space_search`] filled (f1's exponentials
/// there are not computed again).
pub fn quadratic_model_minimiser_of(model: &Model, data: &Data, search: &SearchData) -> [f64; 5] {
    let (q, alpha, dt) = (&search.base, &search.alpha, search.dt);
    let inertia = rotational_inertia_matrix(model, data);
    let (g1, h1) = joint_limit_derivatives_from(model, &search.limit_exp);
    let rate = (q - search.q_prev) / dt;
    let gradient =
        alpha[0] * g1 + (alpha[1] / dt) * (inertia * rate) + 2.0 * alpha[2] * (q - search.rest);
    let mut hessian = (alpha[1] / (dt * dt)) * inertia;
    for i in 0..super::DOF {
        hessian[(i, i)] += alpha[0] * h1[i] + 2.0 * alpha[2];
    }
    let g = search.basis.transpose() * gradient;
    let h = search.basis.transpose() * hessian * search.basis;
    match h.cholesky() {
        Some(c) => {
            let d = -c.solve(&g);
            if d.iter().all(|v| v.is_finite()) {
                [d[0], d[1], d[2], d[3], d[4]]
            } else {
                [0.0; 5]
            }
        }
        None => [0.0; 5],
    }
}

/// Solves one frame: from the previous frame's `q_prev`, the pose whose
/// ankles are at `target` (F, mm) `dt` seconds later, the null space spent
/// on the secondary cost, f3 towards `rest` (the model's rest posture, or
/// the frame's of a posture prior).
pub fn solve_frame(
    model: &Model,
    data: &mut Data,
    q_prev: &Q,
    target: &X,
    dt: f64,
    o: &SolveOptions,
    rest: &Q,
) -> (Q, FrameReport) {
    let mut q = *q_prev;
    let mut report = FrameReport {
        corrections: reach(model, data, &mut q, target, o),
        ..FrameReport::default()
    };
    if let Some(mds) = &o.mds {
        compute_jacobian(data);
        let basis = null_space_basis(&data.jacobian);
        let base = q;
        let mut search = SearchData::default();
        prepare_null_space_search(
            model,
            &mut search,
            &base,
            q_prev,
            dt,
            &o.alpha,
            &basis,
            rest,
        );
        let newton = quadratic_model_minimiser_of(model, data, &search);
        let mut cost = |d: &[f64; 5]| null_space_secondary_cost(model, &mut search, d);
        let (at_newton, at_zero) = (cost(&newton), cost(&[0.0; 5]));
        let (x0, f0) = if at_newton < at_zero {
            (newton, at_newton)
        } else {
            ([0.0; 5], at_zero)
        };
        let r = multidirectional_search_from(&mut cost, x0, f0, mds);
        report.evaluations = r.evaluations + 2;
        q = base + basis * SVector::<f64, 5>::from_column_slice(&r.x);
        // The null space is the tangent space: a finite move along it
        // shifts the ankles at second order; bring them back.
        report.corrections += reach(model, data, &mut q, target, o);
    }
    report.error_mm = ankle_error(data, target);
    report.cost = secondary_cost(model, data, &q, q_prev, dt, &o.alpha, rest);
    (q, report)
}

/// Ankle targets of `frames` frames over one cycle, from a known joint
/// trajectory (walk-like sinusoids) through forward kinematics: reachable
/// by construction; with the joint angles that make them. For tests and
/// benchmarks.
pub fn sinusoidal_walk(model: &Model, frames: usize) -> (Vec<Q>, Vec<X>) {
    let mut d = Data::default();
    let mut qs = Vec::new();
    let mut xs = Vec::new();
    for f in 0..frames {
        let t = 2.0 * std::f64::consts::PI * f as f64 / frames as f64;
        let mut q = Q::zeros();
        q[0] = 0.05 + 0.02 * t.sin();
        q[1] = 0.04 * t.cos();
        q[2] = 0.06 * t.sin();
        for s in 0..2 {
            let ph = t + s as f64 * std::f64::consts::PI;
            let b = 3 + 4 * s;
            q[b] = 0.2 + 0.35 * ph.sin();
            q[b + 1] = 0.03 * ph.cos();
            q[b + 2] = 0.05 * ph.sin();
            q[b + 3] = -0.5 - 0.45 * (ph + 0.8).sin();
        }
        forward_kinematics(model, &mut d, &q);
        qs.push(q);
        xs.push(effectors(&d));
    }
    (qs, xs)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_quadratic_models_minimiser_is_near_the_null_space_optimum() {
        // Along a walk-like path, at each frame: the Newton start is below
        // the cost at 0 and takes most of the way down to the optimum a
        // long search finds (the cost is close to quadratic in the null
        // space at a frame's scale); the solve's short search does the rest.
        let m = Model::human(479.0, 458.0, 180.0, 70.0);
        let (qs, _) = sinusoidal_walk(&m, 60);
        let (dt, alpha) = (0.01, SolveOptions::default().alpha);
        let mut d = Data::default();
        for f in 1..qs.len() {
            let (q_prev, q) = (qs[f - 1], qs[f]);
            forward_kinematics(&m, &mut d, &q);
            compute_jacobian(&mut d);
            let basis = null_space_basis(&d.jacobian);
            let newton =
                quadratic_model_minimiser(&m, &d, &q, &q_prev, dt, &alpha, &basis, &m.rest);
            let mut work = d.clone();
            let mut cost = |x: &[f64; 5]| {
                let qd = q + basis * nalgebra::SVector::<f64, 5>::from_column_slice(x);
                forward_kinematics(&m, &mut work, &qd);
                secondary_cost(&m, &work, &qd, &q_prev, dt, &alpha, &m.rest)
            };
            let (at_zero, at_newton) = (cost(&[0.0; 5]), cost(&newton));
            assert!(at_newton < at_zero, "frame {f}: {at_newton} vs {at_zero}");
            let long = MdsOptions {
                initial_step: 0.01,
                tolerance: 1e-9,
                max_iterations: 2000,
            };
            let best = multidirectional_search(&mut cost, newton, &long).f;
            assert!(
                at_newton - best <= 0.2 * (at_zero - best),
                "frame {f}: Newton {at_newton}, zero {at_zero}, optimum {best}"
            );
        }
    }

    #[test]
    fn the_null_space_cost_is_the_secondary_cost() {
        // At poses along a walk and points of the null space near and far
        // (beyond the series' ranges, where libm takes over), the
        // precomputed evaluation gives the secondary cost to rounding.
        let m = Model::human(479.0, 458.0, 180.0, 70.0);
        let (qs, _) = sinusoidal_walk(&m, 24);
        let (dt, alpha) = (0.01, SolveOptions::default().alpha);
        let mut d = Data::default();
        let mut search = SearchData::default();
        for f in 1..qs.len() {
            let (q_prev, q) = (qs[f - 1], qs[f]);
            forward_kinematics(&m, &mut d, &q);
            compute_jacobian(&mut d);
            let basis = null_space_basis(&d.jacobian);
            prepare_null_space_search(&m, &mut search, &q, &q_prev, dt, &alpha, &basis, &m.rest);
            for (k, scale) in [0.0, 1e-4, 3e-3, 0.03, 0.3].iter().enumerate() {
                let delta: [f64; 5] =
                    std::array::from_fn(|i| scale * ((f * 5 + i + k) as f64 * 1.7).sin());
                let qd = q + basis * SVector::<f64, 5>::from_column_slice(&delta);
                forward_kinematics(&m, &mut d, &qd);
                let want = secondary_cost(&m, &d, &qd, &q_prev, dt, &alpha, &m.rest);
                let got = null_space_secondary_cost(&m, &mut search, &delta);
                assert!(
                    (got - want).abs() <= 1e-13 * want.abs().max(1e-3),
                    "frame {f}, scale {scale}: {got} vs {want}"
                );
            }
        }
    }

    #[test]
    fn a_target_beyond_reach_straightens_the_leg_towards_it() {
        let m = Model::human(450.0, 430.0, 170.0, 70.0);
        let mut d = Data::default();
        forward_kinematics(&m, &mut d, &m.rest);
        // The left ankle asked 1.5 leg lengths forward and down of its hip,
        // the right one reachable.
        let leg = m.femur_mm + m.tibia_mm;
        let hip = d.hips[0];
        let far = hip + nalgebra::Vector3::new(0.9, 0.0, -1.2) * leg;
        let right = effectors(&d);
        let target = X::new(far.x, far.y, far.z, right[3], right[4], right[5]);
        let mut q = m.rest;
        for _ in 0..30 {
            q = solve_frame(
                &m,
                &mut d,
                &q,
                &target,
                0.01,
                &SolveOptions::default(),
                &m.rest,
            )
            .0;
        }
        assert!(q.iter().all(|v| v.is_finite()));
        forward_kinematics(&m, &mut d, &q);
        let v = d.ankles[0] - d.hips[0];
        let want = far - d.hips[0];
        assert!(
            (v.norm() - REACH * leg).abs() < 0.3,
            "{} {}",
            v.norm(),
            REACH * leg
        );
        assert!(v.angle(&want) < 1e-3, "{}", v.angle(&want));
        assert!((d.ankles[1] - nalgebra::Vector3::new(right[3], right[4], right[5])).norm() < 0.01);
        // Sane angles: the pelvis stays within its limits.
        for k in 0..3 {
            assert!(
                q[k] >= m.lower[k] && q[k] <= m.upper[k],
                "pelvis {k}: {}",
                q[k]
            );
        }
    }

    #[test]
    fn a_cycle_is_tracked_and_the_null_space_lowers_the_cost() {
        let m = Model::human(479.0, 458.0, 180.0, 70.0);
        let (qs, xs) = sinusoidal_walk(&m, 120);
        let dt = 0.01;
        let mut d = Data::default();
        let run = |o: &SolveOptions, d: &mut Data| {
            let mut q = qs[0];
            let mut total = 0.0;
            let mut worst: f64 = 0.0;
            for x in &xs[1..] {
                let (next, r) = solve_frame(&m, d, &q, x, dt, o, &m.rest);
                worst = worst.max(r.error_mm);
                total += r.cost;
                q = next;
                assert!(q.iter().all(|v| v.is_finite()));
            }
            (worst, total)
        };
        let plain = SolveOptions {
            mds: None,
            ..SolveOptions::default()
        };
        let (e0, c0) = run(&plain, &mut d);
        let (e1, c1) = run(&SolveOptions::default(), &mut d);
        assert!(e0 < 0.01 && e1 < 0.01, "{e0} {e1}");
        assert!(c1 < c0, "null-space search {c1} vs minimum norm {c0}");
    }
}
