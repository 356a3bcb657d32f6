//! The paper's criteria of a synthesised walk (§4), computed from its
//! joint angles by finite differences over the cycle.
//!
//! - C1, jerk: the third derivative of each joint angle by the central
//!   difference (θ[i+2] − 2θ[i+1] + 2θ[i−1] − θ[i−2]) / (2 Δt³) around the
//!   periodic cycle. The paper's C1 = 1/11 Σ d³θ/dt³ is read as the mean
//!   over the 11 DOF of the time-mean of |d³θ/dt³| (rad/s³), its reported
//!   order of magnitude being 10⁶ rad·s⁻³; `c1_rms_per_dof` gives each
//!   DOF's RMS jerk as well.
//! - C2 = ‖θ(end) − θ(start)‖, end the first frame of the next cycle.
//! - C3, internal-work power per unit mass: W(t) = |ΔE_k + m g Δh| per
//!   frame, E_k the translational and rotational kinetic energies of the
//!   five segments in F (so relative to the mid-hip point, which carries
//!   the body's forward motion), h the segments' centres of mass height;
//!   C3 = Σ W / (m T). The paper's formula writes − m g Δh: the work of
//!   the internal forces is the change of mechanical energy, so the sign
//!   here is +. Also `c3_willems`: the sum of each segment's positive
//!   increments of kinetic energy, per unit mass and time (Willems et al.
//!   1995), for comparison with the published values.

use serde::Serialize;

use super::ik::{DOF, DOF_NAMES, Data, Model, Q, forward_kinematics};

/// Standard gravity, m/s².
const G: f64 = 9.80665;

/// The criteria of a walk.
#[derive(Clone, Debug, Serialize)]
pub struct Metrics {
    /// C1, rad/s³.
    pub c1: f64,
    /// Each DOF's RMS jerk, rad/s³, by name.
    pub c1_rms_per_dof: Vec<(String, f64)>,
    /// C2, rad.
    pub c2: f64,
    /// C3, J/(kg·s).
    pub c3: f64,
    /// Willems-style internal work power, J/(kg·s).
    pub c3_willems: f64,
}

/// Segment centres of mass in F, m, and their velocities' energies.
fn segment_state(model: &Model, d: &Data) -> [(nalgebra::Vector3<f64>, nalgebra::Matrix3<f64>); 5] {
    let mm = 1e-3;
    // De Leva (1996): thigh COM 40.95 % from the hip, shank 44.59 % from
    // the knee; the trunk's at 30 % of its length above the mid-hip point.
    let trunk = d.pelvis * nalgebra::Vector3::new(0.0, 0.0, 0.3 * model.trunk_length_mm());
    let thigh = |s: usize| d.hips[s] + (d.knees[s] - d.hips[s]) * 0.4095;
    let shank = |s: usize| d.knees[s] + (d.ankles[s] - d.knees[s]) * 0.4459;
    [
        (trunk * mm, d.pelvis),
        (thigh(0) * mm, d.thighs[0]),
        (thigh(1) * mm, d.thighs[1]),
        (shank(0) * mm, d.shanks[0]),
        (shank(1) * mm, d.shanks[1]),
    ]
}

/// The criteria of one cycle: `angles` has the cycle's `n` frames and the
/// next cycle's first, at `rate` Hz.
pub fn metrics(model: &Model, angles: &[Q], rate: f64) -> Metrics {
    let n = angles.len().saturating_sub(1).max(1);
    let dt = 1.0 / rate;
    let at = |i: isize| angles[i.rem_euclid(n as isize) as usize];
    let mut mean_abs = [0.0; DOF];
    let mut sq = [0.0; DOF];
    for i in 0..n as isize {
        let j = (at(i + 2) - 2.0 * at(i + 1) + 2.0 * at(i - 1) - at(i - 2)) / (2.0 * dt.powi(3));
        for k in 0..DOF {
            mean_abs[k] += j[k].abs() / n as f64;
            sq[k] += j[k] * j[k] / n as f64;
        }
    }
    let c1 = mean_abs.iter().sum::<f64>() / DOF as f64;
    let c2 = (angles[angles.len() - 1] - angles[0]).norm();
    // Energies per frame.
    let mass: f64 = model.segments.iter().map(|s| s.mass_kg).sum();
    let mut d = Data::default();
    let states: Vec<_> = (0..=n)
        .map(|i| {
            forward_kinematics(model, &mut d, &at(i as isize));
            segment_state(model, &d)
        })
        .collect();
    let mut energies = Vec::with_capacity(n);
    for i in 0..n {
        let (a, b) = (&states[i], &states[i + 1]);
        let mut seg = [0.0; 5];
        let mut height = 0.0;
        for k in 0..5 {
            let v = (b[k].0 - a[k].0) / dt;
            // Body angular velocity from R_a to R_b.
            let r = a[k].1.transpose() * b[k].1;
            let w = nalgebra::Vector3::new(
                r[(2, 1)] - r[(1, 2)],
                r[(0, 2)] - r[(2, 0)],
                r[(1, 0)] - r[(0, 1)],
            ) / (2.0 * dt);
            let s = &model.segments[k];
            let rot = 0.5
                * (s.moments_kg_m2[0] * w.x * w.x
                    + s.moments_kg_m2[1] * w.y * w.y
                    + s.moments_kg_m2[2] * w.z * w.z);
            seg[k] = 0.5 * s.mass_kg * v.norm_squared() + rot;
            height += s.mass_kg * (a[k].0.z + b[k].0.z) / 2.0;
        }
        energies.push((seg, height));
    }
    let (mut w_total, mut willems) = (0.0, 0.0);
    for i in 0..n {
        let (e0, h0) = &energies[i];
        let (e1, h1) = &energies[(i + 1) % n];
        let de: f64 = e1.iter().sum::<f64>() - e0.iter().sum::<f64>();
        w_total += (de + G * (h1 - h0)).abs();
        willems += (0..5).map(|k| (e1[k] - e0[k]).max(0.0)).sum::<f64>();
    }
    let period = n as f64 * dt;
    Metrics {
        c1,
        c1_rms_per_dof: DOF_NAMES
            .iter()
            .zip(sq)
            .map(|(n, s)| (n.to_string(), s.sqrt()))
            .collect(),
        c2,
        c3: w_total / (mass * period),
        c3_willems: willems / (mass * period),
    }
}
