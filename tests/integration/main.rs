//! The integration tests, one binary: each module is one area of the
//! toolchain, run through the library or through the real `poulaine`
//! process. One binary instead of one per file: each links polars and
//! weighed about 250 MB, so thirteen of them filled CI's disk and cost
//! thirteen relinks per change. The mutation test is the one exception
//! (`tests/mutation/`): its counting allocator must see its own
//! allocations only.

mod common;

mod analog_and_long;
mod cli;
mod corpus;
mod db;
mod errors;
mod fill;
mod fill_guard;
mod fixtures;
mod gait;
mod golden;
mod hostile;
mod ingest_long;
mod joint_angles;
mod lab_folders;
mod model;
mod nothing_lost;
mod report_browser;
mod roundtrip;
mod synth;
mod tables;
mod walk_gif;
mod walker;
