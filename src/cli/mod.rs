//! The subcommands of `poulaine`, one module each, and what they share.
//!
//! Each command module holds its clap arguments (`Args`, or a `Command`
//! enum for the command groups `db`, `plot` and `bench`) and a `run` that
//! calls the library and prints; `main.rs` only declares the commands and
//! dispatches to them. What several commands share, the output, the inputs
//! and the value parsers ([`common`]) and the argument groups ([`args`]),
//! lives beside them. These modules belong to the binary: the library
//! knows nothing of the command line.

pub mod args;
pub mod bench;
pub mod common;
pub mod convert;
pub mod db;
pub mod extract;
pub mod fill;
pub mod fixtures;
pub mod ingest;
pub mod inspect;
pub mod pipeline;
pub mod plot;
pub mod sweep;
pub mod synth;
pub mod validate;
