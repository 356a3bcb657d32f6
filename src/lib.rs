//! poulaine: a toolchain for motion-capture labs that study bipedal walking.
//!
//! From C3D captures to poulaines (the ankle joint centre's path relative to
//! the mid-hip point), a versioned walk database, and the synthesis of a walk
//! for a new skeleton by inverse kinematics, after Pronost et al.
//! (`shared/seed`). The stages are modules with plain-data inputs and
//! outputs; the binary only parses arguments and calls them.

pub mod atomic;
pub mod bench;
pub mod build;
pub mod c3d;
pub mod capture;
pub mod curve;
pub mod db;
pub mod fill;
pub mod fixtures;
pub mod gait;
pub mod hash;
pub mod ingest;
pub mod inspect;
pub mod markerset;
pub mod model;
pub mod parallel;
pub mod pipeline;
pub mod plot;
pub mod profile;
pub mod regression;
pub mod report;
pub mod rng;
pub mod rotation;
pub mod synth;
pub mod tables;
pub mod validate;
