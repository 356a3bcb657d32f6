//! `poulaine fixtures`: synthetic walking captures with exact ground truth,
//! the test data of every stage (the same arguments give the same bytes).

use std::path::PathBuf;

use poulaine::c3d::Storage;
use poulaine::fixtures::{capture, database, skeleton::Kind};

use super::common::{emitln, finite, noise_mm, rate_hz};

/// The arguments of `fixtures`: how many walkers and walks, and how they
/// are captured.
#[derive(clap::Args)]
pub struct Args {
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
    #[arg(long, value_parser = noise_mm, default_value_t = 0.5)]
    noise: f64,
    /// C3D storage.
    #[arg(long, value_enum, default_value_t = Storage::Float)]
    storage: Storage,
    /// Body kind the skeletons are drawn from.
    #[arg(long, value_enum, default_value_t = Kind::Adult)]
    skeleton: Kind,
    /// Frame rate, Hz.
    #[arg(long, value_parser = rate_hz, default_value_t = 100.0)]
    rate: f64,
    /// Complete gait cycles of each leg per trial.
    #[arg(long, default_value_t = 2)]
    cycles: usize,
    /// Direction of travel in degrees from +x (default: walks alternate +x and -x).
    #[arg(long, value_parser = finite, allow_hyphen_values = true)]
    heading: Option<f64>,
    /// The lab's vertical axis.
    #[arg(long, value_enum, default_value_t = capture::Vertical::Z)]
    vertical: capture::Vertical,
    /// Write labels without the Vicon `Subject:` prefix.
    #[arg(long)]
    no_prefix: bool,
    /// Add medial knee and ankle markers (LKNM, LMED, RKNM, RMED).
    #[arg(long)]
    medial: bool,
    /// Walk on a treadmill: the belt runs at the walk's mean speed and the pelvis stays
    /// in place (`extract --treadmill auto` gives the overground walk back).
    #[arg(long)]
    treadmill: bool,
}

/// Checks the ranges the options' parsers leave open, generates the trials
/// and writes them with their truth files under `--out`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let Args {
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
        treadmill,
    } = args;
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
        kind: skeleton,
        heading_deg: heading,
        capture: capture::CaptureOptions {
            rate,
            cycles,
            noise_mm: noise,
            gaps,
            heading_deg: 0.0,
            vertical,
            prefix: !no_prefix,
            medial,
            storage,
            treadmill,
        },
    };
    let trials = database::generate(&o)?;
    database::write(&out, &trials)?;
    emitln!("{} trials written to {}", trials.len(), out.display());
    Ok(())
}
