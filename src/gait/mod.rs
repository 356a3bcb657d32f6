//! Gait analysis of a capture: joint centres, the poulaine frame F, gait
//! cycles, the characteristic points P1..P4 and the walk parameters
//! (DESIGN.md, "extract"; the paper's section 3.1).
//!
//! Every stage is a free function on plain data: [`input::GaitInput`]
//! (marker roles, anthropometry, events, decoded once from the C3D) →
//! [`centres::joint_centres`] → [`events::detect_events`] (or the file's, completed by [`events::complete_events`]) →
//! [`cycles::extract_cycles`].

pub mod angles;
pub mod centres;
pub mod cycles;
pub mod events;
pub mod extract;
pub mod frame;
pub mod input;
pub mod subjects;
pub mod treadmill;

pub use cycles::{Cycle, extract_cycles};
pub use input::{GaitInput, gait_input};

use nalgebra::Vector3;

/// A position, mm.
pub type V3 = Vector3<f64>;

/// A side: index 0 left, 1 right.
pub const SIDES: [&str; 2] = ["L", "R"];
