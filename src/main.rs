//! The `poulaine` command line: parses arguments, calls the library, prints.
//!
//! This file only declares the commands and dispatches to them: each one's
//! arguments and its run live in its module under `cli/` (the shared
//! helpers and argument groups beside them), and the work is the library's.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod cli;

/// The command line: one subcommand (the `about` below is the help's
/// first line).
#[derive(Parser)]
#[command(
    name = "poulaine",
    version,
    about = "Motion-capture toolchain for bipedal walking"
)]
struct Cli {
    /// What to do.
    #[command(subcommand)]
    command: Command,
}

/// The subcommands, in the order `--help` lists them; each variant's doc
/// comment is the command's help.
#[derive(Subcommand)]
enum Command {
    /// Summarise a C3D file: frames, rate, labels, events, per-marker validity.
    Inspect(cli::inspect::Args),
    /// Read a C3D file and write it back as standard Intel C3D.
    Convert(cli::convert::Args),
    /// Write synthetic walking captures with exact ground truth: DIR/<subject>_<walk>.c3d
    /// and DIR/truth/<subject>_<walk>.json. The same arguments give the same bytes.
    Fixtures(cli::fixtures::Args),
    /// Reconstruct occluded markers: a cascade of spline, rigid-body, pattern and PCA fills,
    /// chosen per gap by the error each makes on this trial. Measured samples are never changed.
    Fill(cli::fill::Args),
    /// Captures as tables: OUT_DIR/trials.parquet, markers.parquet (long format, mm) and
    /// events.parquet, for polars, pandas or DuckDB. Folders are read recursively, in parallel.
    Ingest(cli::ingest::Args),
    /// Poulaines per gait cycle: OUT_DIR/trials.parquet (provenance), cycles.parquet (P1..P4,
    /// walk parameters) and poulaines.parquet (the ankle joint centre in the mid-hip frame F).
    Extract(cli::extract::Args),
    /// The versioned walk database.
    Db {
        /// The database subcommand.
        #[command(subcommand)]
        what: cli::db::Command,
    },
    /// Synthesise a walk for a skeleton and locomotor hypotheses: a poulaine interpolated from
    /// the database, timed by its speed profile, solved by 11-DOF inverse kinematics.
    Synth(cli::synth::Args),
    /// Synthesise every hypothesis of a grid of step lengths and widths, in parallel:
    /// OUT_DIR/sweep.parquet, sweep.csv and heat maps of C3 and C1.
    Sweep(cli::sweep::Args),
    /// Leave one walk out: synthesise every stored walk from its own skeleton and parameters
    /// with it removed from the database, and compare with what was captured.
    Validate(cli::validate::Args),
    /// The main job: fill, extract and build a database from captures (default: the embedded
    /// fixtures/walks-gapped), validate it, synthesise the paper's subject 3 and an
    /// Australopithecus-like skeleton, sweep a small grid, and write OUT_DIR/report.md.
    Pipeline(cli::pipeline::Args),
    /// Figures.
    Plot {
        /// The figure.
        #[command(subcommand)]
        what: cli::plot::Command,
    },
    /// Benchmarks.
    Bench {
        /// The benchmark.
        #[command(subcommand)]
        what: cli::bench::Command,
    },
}

/// Runs the command; an error is printed with its chain of causes
/// (`poulaine: what: why`) and exits with status 2, as clap's usage errors
/// do, so scripts tell success (0) from any failure.
fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("poulaine: {e:#}");
            ExitCode::from(2)
        }
    }
}

/// The command's module's `run`.
fn run(args: Cli) -> anyhow::Result<()> {
    match args.command {
        Command::Inspect(a) => cli::inspect::run(a),
        Command::Convert(a) => cli::convert::run(a),
        Command::Fixtures(a) => cli::fixtures::run(a),
        Command::Fill(a) => cli::fill::run(a),
        Command::Ingest(a) => cli::ingest::run(a),
        Command::Extract(a) => cli::extract::run(a),
        Command::Db { what } => cli::db::run(what),
        Command::Synth(a) => cli::synth::run(a),
        Command::Sweep(a) => cli::sweep::run(a),
        Command::Validate(a) => cli::validate::run(a),
        Command::Pipeline(a) => cli::pipeline::run(a),
        Command::Plot { what } => cli::plot::run(what),
        Command::Bench { what } => cli::bench::run(what),
    }
}
