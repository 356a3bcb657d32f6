//! The `poulaine` command line: parses arguments, calls the library, prints.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};

use poulaine::{bench, c3d, inspect};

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
    Inspect {
        /// The C3D file.
        file: PathBuf,
        /// Print one JSON object instead of the readable summary.
        #[arg(long)]
        json: bool,
    },
    /// Read a C3D file and write it back as standard Intel C3D.
    Convert {
        /// The C3D file to read.
        input: PathBuf,
        /// Where to write (appears whole or not at all).
        output: PathBuf,
        /// Storage of the output file (default: that of the input).
        #[arg(long, value_enum)]
        storage: Option<StorageArg>,
    },
    /// Benchmarks.
    Bench {
        #[command(subcommand)]
        what: BenchCommand,
    },
}

#[derive(Subcommand)]
enum BenchCommand {
    /// C3D read throughput: each file read and decoded repeatedly in-process.
    Read {
        /// The C3D files.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        /// Minimum time spent on each file, in seconds.
        #[arg(long, default_value_t = 0.5)]
        seconds: f64,
    },
}

#[derive(Clone, Copy, ValueEnum)]
enum StorageArg {
    Float,
    Int,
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
        Command::Inspect { file, json } => {
            let c = c3d::read_file(&file)?;
            let s = inspect::summarise(&c);
            if json {
                println!("{}", serde_json::to_string(&s)?);
            } else {
                print!("{}", inspect::render_text(&file.display().to_string(), &s));
            }
        }
        Command::Convert {
            input,
            output,
            storage,
        } => {
            let c = c3d::read_file(&input)?;
            for w in &c.warnings {
                eprintln!("warning: {}: {w}", input.display());
            }
            let storage = match storage {
                Some(StorageArg::Float) => c3d::Storage::Float,
                Some(StorageArg::Int) => c3d::Storage::Int,
                None => c.storage,
            };
            c3d::write_file(&c, &output, storage)?;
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
                println!("{}", serde_json::to_string(&r)?);
            } else {
                for f in &r.files {
                    println!(
                        "{:>10.1} MB/s  {:>10} bytes  {}",
                        f.mb_s,
                        f.bytes,
                        f.path.display()
                    );
                }
                println!(
                    "{:>10.1} MB/s  aggregate over {} files",
                    r.aggregate_mb_s,
                    r.files.len()
                );
            }
        }
    }
    Ok(())
}
