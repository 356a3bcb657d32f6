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
    /// Write synthetic walking captures with exact ground truth: DIR/<subject>_<walk>.c3d
    /// and DIR/truth/<subject>_<walk>.json. The same arguments give the same bytes.
    Fixtures {
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// Number of subjects.
        #[arg(long, default_value_t = 10)]
        subjects: usize,
        /// Walks per subject.
        #[arg(long, default_value_t = 2)]
        walks: usize,
        /// Seed of every random draw.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Occlude markers (gaps of realistic lengths, the hidden samples invalid).
        #[arg(long)]
        gaps: bool,
        /// Standard deviation of the measurement noise on each coordinate, mm.
        #[arg(long, default_value_t = 0.5)]
        noise: f64,
        /// C3D storage.
        #[arg(long, value_enum, default_value_t = StorageArg::Float)]
        storage: StorageArg,
        /// Body kind the skeletons are drawn from.
        #[arg(long, value_enum, default_value_t = SkeletonArg::Adult)]
        skeleton: SkeletonArg,
        /// Frame rate, Hz.
        #[arg(long, default_value_t = 100.0)]
        rate: f64,
        /// Complete gait cycles of each leg per trial.
        #[arg(long, default_value_t = 2)]
        cycles: usize,
        /// Direction of travel in degrees from +x (default: walks alternate +x and -x).
        #[arg(long, allow_hyphen_values = true)]
        heading: Option<f64>,
        /// The lab's vertical axis.
        #[arg(long, value_enum, default_value_t = VerticalArg::Z)]
        vertical: VerticalArg,
        /// Write labels without the Vicon `Subject:` prefix.
        #[arg(long)]
        no_prefix: bool,
        /// Add medial knee and ankle markers (LKNM, LMED, RKNM, RMED).
        #[arg(long)]
        medial: bool,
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

impl StorageArg {
    fn storage(self) -> c3d::Storage {
        match self {
            StorageArg::Float => c3d::Storage::Float,
            StorageArg::Int => c3d::Storage::Int,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum SkeletonArg {
    Adult,
    Child,
    Australopithecus,
}

#[derive(Clone, Copy, ValueEnum)]
enum VerticalArg {
    Z,
    Y,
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
            let storage = storage.map_or(c.storage, StorageArg::storage);
            c3d::write_file(&c, &output, storage)?;
        }
        Command::Fixtures {
            out,
            subjects,
            walks,
            seed,
            gaps,
            noise,
            storage,
            skeleton,
            rate,
            cycles,
            heading,
            vertical,
            no_prefix,
            medial,
        } => {
            use poulaine::fixtures::{capture, database, skeleton::Kind};
            anyhow::ensure!(
                subjects >= 1 && walks >= 1,
                "--subjects and --walks must be at least 1"
            );
            anyhow::ensure!(
                rate.is_finite() && (1.0..=10_000.0).contains(&rate),
                "--rate must be between 1 and 10000 Hz"
            );
            anyhow::ensure!(
                noise.is_finite() && (0.0..=50.0).contains(&noise),
                "--noise must be between 0 and 50 mm"
            );
            anyhow::ensure!(
                (1..=50).contains(&cycles),
                "--cycles must be between 1 and 50"
            );
            anyhow::ensure!(subjects * walks <= 10_000, "at most 10000 trials");
            let o = database::DatabaseOptions {
                subjects,
                walks,
                seed,
                kind: match skeleton {
                    SkeletonArg::Adult => Kind::Adult,
                    SkeletonArg::Child => Kind::Child,
                    SkeletonArg::Australopithecus => Kind::Australopithecus,
                },
                heading_deg: heading,
                capture: capture::CaptureOptions {
                    rate,
                    cycles,
                    noise_mm: noise,
                    gaps,
                    heading_deg: 0.0,
                    vertical: match vertical {
                        VerticalArg::Z => capture::Vertical::Z,
                        VerticalArg::Y => capture::Vertical::Y,
                    },
                    prefix: !no_prefix,
                    medial,
                    storage: storage.storage(),
                },
            };
            let trials = database::generate(&o)?;
            database::write(&out, &trials)?;
            println!("{} trials written to {}", trials.len(), out.display());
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
