//! Synthesis of a walk for a new skeleton (DESIGN.md, "synth"): the
//! 11-DOF chain and its inverse kinematics with null-space secondary
//! tasks (`ik/`). Interpolation from the database, timing by the speed
//! profile and the metrics follow (issue 7).

pub mod ik;
pub mod interpolate;
pub mod timing;
