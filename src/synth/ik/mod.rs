//! Inverse kinematics of the lower-limb chain, after the paper's §2:
//! a constant [`Model`] of the skeleton apart from the per-solve
//! [`Data`] workspaces (as in Pinocchio), and free functions named after
//! the maths: [`forward_kinematics`], [`compute_jacobian`],
//! [`damped_pseudo_inverse_step`], [`null_space_basis`], the secondary
//! tasks ([`tasks`]), Torczon's multidirectional search ([`mds`]) and the
//! per-frame solve ([`solve`]).

pub mod chain;
pub mod mds;
pub mod solve;
pub mod tasks;

pub use chain::effectors as effectors_of;
pub use chain::{
    DOF, DOF_NAMES, Data, Jacobian, Model, Q, SegmentInertia, X, compute_jacobian,
    damped_pseudo_inverse_step, forward_kinematics, null_space_basis,
};
