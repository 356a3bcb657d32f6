//! The `poulaine` command line: parses arguments, calls the library, prints.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use poulaine::bench;

mod cli;

use cli::common::{bench_seconds, emit, emitln, load_markerset};

#[derive(Parser)]
#[command(
    name = "poulaine",
    version,
    about = "Motion-capture toolchain for bipedal walking"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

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
        #[command(subcommand)]
        what: PlotCommand,
    },
    /// Benchmarks.
    Bench {
        #[command(subcommand)]
        what: BenchCommand,
    },
}

#[derive(Subcommand)]
enum PlotCommand {
    /// The mean dimensionless speed profile and its polynomial (the paper's Figure 5), with
    /// the per-segment profiles, from a database.
    Profile {
        /// The database folder.
        db: PathBuf,
        /// The version (default: current).
        #[arg(long)]
        version: Option<u32>,
        /// The figure: .svg or .png (appears whole or not at all).
        #[arg(short = 'o', long = "out")]
        output: PathBuf,
    },
    /// A captured poulaine against its Coons model (the paper's Figure 7), from a database.
    Fit {
        /// The database folder.
        db: PathBuf,
        /// The walk id (walks.walk, e.g. 3fa2b1c0d9e8f7a6-L0).
        #[arg(long)]
        walk: String,
        /// The version (default: current).
        #[arg(long)]
        version: Option<u32>,
        /// The figure: .svg or .png (appears whole or not at all).
        #[arg(short = 'o', long = "out")]
        output: PathBuf,
    },
    /// A walk's captured poulaine against its Coons model at the same instants, without and
    /// with speed control by the database's mean profile (the paper's Figures 8 and 9).
    Timing {
        /// The database folder.
        db: PathBuf,
        /// The walk id (default: the first walk with a step length).
        #[arg(long)]
        walk: Option<String>,
        /// The figure: .svg or .png (appears whole or not at all).
        #[arg(short = 'o', long = "out")]
        output: PathBuf,
    },
    /// The poulaines of a trial in the x-z and x-y planes of F, with P1..P4 marked (the
    /// paper's Figures 3, 4 and 7), from an extract folder.
    Poulaine {
        /// A folder written by `poulaine extract`.
        dir: PathBuf,
        /// The trial id (default: the first in cycles.parquet).
        #[arg(long)]
        trial: Option<String>,
        /// The figure: .svg or .png (appears whole or not at all).
        #[arg(short = 'o', long = "out")]
        output: PathBuf,
    },
}

#[derive(Subcommand)]
enum BenchCommand {
    /// Inverse-kinematics speed on one core: frames per second with the null-space search,
    /// and one damped least-squares step.
    Ik {
        /// Frames to solve.
        #[arg(long, default_value_t = 20_000)]
        frames: usize,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Sweep speed: issue 8's 1,000 hypotheses (subject 3's skeleton and posture, step lengths
    /// 500 to 1200 mm, widths 60 to 160 mm) from a database, on every core.
    Sweep {
        /// The walk database (e.g. `poulaine db build DB fixtures/walks`).
        #[arg(long)]
        db: PathBuf,
        /// Step lengths in the grid.
        #[arg(long, default_value_t = 40)]
        lengths: usize,
        /// Step widths in the grid.
        #[arg(long, default_value_t = 25)]
        widths: usize,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// C3D read throughput: each file read and decoded repeatedly in-process.
    Read {
        /// The C3D files.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        /// Minimum time spent on each file, in seconds.
        #[arg(long, value_parser = bench_seconds, default_value_t = 0.5)]
        seconds: f64,
    },
    /// Extraction time per capture (decoded capture to cycles and walk parameters).
    Extract {
        /// C3D files.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Marker set: auto (chosen per capture from its labels among the built-in ones),
        /// plug-in-gait, helen-hayes, isb-cast, opensim, qualisys-lower-body, or a JSON file.
        #[arg(long, default_value = "auto")]
        markerset: String,
        /// Minimum time spent on each file, in seconds.
        #[arg(long, value_parser = bench_seconds, default_value_t = 0.5)]
        seconds: f64,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Gap-filling accuracy and speed on complete trials: markers hidden over random windows
    /// (0.1-2 s, one marker or three of different segments), filled, compared with what was measured.
    Fill {
        /// Complete C3D trials.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// The physical markers and their segments: plug-in-gait (built in) or a JSON file.
        #[arg(long, default_value = "plug-in-gait")]
        markerset: String,
        /// Windows per length and scenario.
        #[arg(long, default_value_t = 20)]
        windows: usize,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
}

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

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Inspect(a) => cli::inspect::run(a)?,
        Command::Convert(a) => cli::convert::run(a)?,
        Command::Fixtures(a) => cli::fixtures::run(a)?,
        Command::Fill(a) => cli::fill::run(a)?,
        Command::Ingest(a) => cli::ingest::run(a)?,
        Command::Extract(a) => cli::extract::run(a)?,
        Command::Db { what } => cli::db::run(what)?,
        Command::Pipeline(a) => cli::pipeline::run(a)?,
        Command::Sweep(a) => cli::sweep::run(a)?,
        Command::Validate(a) => cli::validate::run(a)?,
        Command::Synth(a) => cli::synth::run(a)?,
        Command::Plot {
            what:
                PlotCommand::Profile {
                    db,
                    version,
                    output,
                },
        } => {
            let db = poulaine::db::Db::at(&db);
            let n = poulaine::plot::profile::draw_profile(&db, version, &output)?;
            emitln!(
                "the speed profile over {n} walks drawn in {}",
                output.display()
            );
        }
        Command::Plot {
            what:
                PlotCommand::Fit {
                    db,
                    walk,
                    version,
                    output,
                },
        } => {
            let db = poulaine::db::Db::at(&db);
            let rms = poulaine::plot::fit::draw_fit(&db, version, &walk, &output)?;
            emitln!(
                "walk {walk} and its model ({rms:.2} mm RMS) drawn in {}",
                output.display()
            );
        }
        Command::Plot {
            what: PlotCommand::Timing { db, walk, output },
        } => {
            let db = poulaine::db::Db::at(&db);
            let c = poulaine::validate::timing_comparison(&db, walk.as_deref())?;
            poulaine::plot::timing::draw_timing(&c, &output)?;
            emitln!(
                "walk {}: {:.1} mm RMS without speed control, {:.1} mm timed by the speed profile; drawn in {}",
                c.walk,
                c.rms_mm[0],
                c.rms_mm[1],
                output.display()
            );
        }
        Command::Plot {
            what: PlotCommand::Poulaine { dir, trial, output },
        } => {
            let (trial, cycles) = poulaine::plot::poulaine::load(&dir, trial.as_deref())?;
            poulaine::plot::poulaine::draw(
                &cycles,
                &format!("Poulaines of trial {trial}"),
                &output,
            )?;
            emitln!(
                "{} cycles of trial {trial} drawn in {}",
                cycles.len(),
                output.display()
            );
        }
        Command::Bench {
            what:
                BenchCommand::Sweep {
                    db,
                    lengths,
                    widths,
                    json,
                },
        } => {
            let prepared = poulaine::synth::prepare(&poulaine::db::Db::at(&db))?;
            let threads = poulaine::parallel::threads();
            let r = bench::bench_sweep(&prepared, lengths, widths, threads)
                .map_err(anyhow::Error::msg)?;
            if json {
                emitln!("{}", serde_json::to_string(&r)?);
            } else {
                emitln!(
                    "{} hypotheses in {:.2} s on {} threads ({:.0} a second): {} reachable, largest C2 {:.4} rad",
                    r.hypotheses,
                    r.seconds,
                    r.threads,
                    r.hypotheses_per_s,
                    r.reachable,
                    r.c2_max
                );
            }
        }
        Command::Bench {
            what: BenchCommand::Ik { frames, json },
        } => {
            let r = bench::bench_ik(frames);
            if json {
                emitln!("{}", serde_json::to_string(&r)?);
            } else {
                emitln!(
                    "{} frames: {:.0} frames/s with the null-space search ({:.1} evaluations a frame), {:.0} frames/s without; one damped least-squares step {:.2} µs (the solve alone {:.2} µs); largest ankle error {:.2e} mm with the search, {:.2e} mm without (the minimum-norm posture drifts from cycle to cycle)",
                    r.frames,
                    r.frames_per_s_mds,
                    r.evaluations_per_frame,
                    r.frames_per_s_dls,
                    r.us_per_step_dls,
                    r.us_per_dls_solve,
                    r.ankle_error_max_mm,
                    r.ankle_error_max_mm_dls
                );
            }
        }
        Command::Bench {
            what:
                BenchCommand::Extract {
                    files,
                    markerset,
                    seconds,
                    json,
                },
        } => {
            let set = load_markerset(&markerset)?;
            let r = poulaine::bench::bench_extract(&files, &set, seconds)?;
            if json {
                emitln!("{}", serde_json::to_string(&r)?);
            } else {
                for f in &r {
                    emitln!(
                        "{:>8.3} ms  {:>6} frames  {:>3} cycles  {}  (marker set chosen in {:.0} µs)",
                        f.ms,
                        f.frames,
                        f.cycles,
                        f.path.display(),
                        f.markerset_choice_us
                    );
                }
            }
        }
        Command::Bench {
            what:
                BenchCommand::Fill {
                    files,
                    markerset,
                    windows,
                    json,
                },
        } => {
            let set = poulaine::fill::markerset::MarkerSet::load(&markerset)
                .map_err(|e| anyhow::anyhow!(e))?;
            let r = poulaine::bench::bench_fill(&files, &set, windows)?;
            if json {
                emitln!("{}", serde_json::to_string(&r)?);
            } else {
                emit!("{}", poulaine::bench::render_fill(&r));
            }
        }
        Command::Bench {
            what:
                BenchCommand::Read {
                    files,
                    json,
                    seconds,
                },
        } => {
            let paths: Vec<&std::path::Path> = files.iter().map(PathBuf::as_path).collect();
            let r = bench::bench_read(&paths, seconds)?;
            if json {
                emitln!("{}", serde_json::to_string(&r)?);
            } else {
                for f in &r.files {
                    emitln!(
                        "{:>10.1} MB/s  {:>10} bytes  {}",
                        f.mb_s,
                        f.bytes,
                        f.path.display()
                    );
                }
                emitln!(
                    "{:>10.1} MB/s  aggregate over {} files",
                    r.aggregate_mb_s,
                    r.files.len()
                );
            }
        }
    }
    Ok(())
}
