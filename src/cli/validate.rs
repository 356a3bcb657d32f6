//! `poulaine validate`: the method measured by leaving one walk (or one
//! subject) out of the database and synthesising it back.

use std::path::PathBuf;

use poulaine::synth::interpolate::Method;
use poulaine::synth::prior::Prior;
use poulaine::synth::timing::Timing;
use poulaine::validate::Configuration;

use super::common::{emit, emitln};

/// The arguments of `validate`.
#[derive(clap::Args)]
pub struct Args {
    /// The database.
    db: PathBuf,
    /// Interpolation of every configuration validated (default: the paper's nearest
    /// walk with its timing, beside the regression with the per-segment timing).
    #[arg(long, value_enum)]
    method: Option<Method>,
    /// k of knn.
    #[arg(long, default_value_t = 4)]
    k: usize,
    /// Leave the walk's whole subject out, not only the walk.
    #[arg(long)]
    leave_subject_out: bool,
    /// Skip the joint angles (no inverse kinematics; faster).
    #[arg(long)]
    no_angles: bool,
    /// Validate at most this many walks.
    #[arg(long)]
    limit: Option<usize>,
    /// Keep each walk in the database: not a validation, the method's floor (the model,
    /// the timing and the inverse kinematics with an exact interpolation).
    #[arg(long, conflicts_with = "leave_subject_out")]
    keep_walk: bool,
    /// Synthetic walkers: solve with the walker's own hip width and mean posture as the
    /// rest posture (from its truth file) instead of the species file's.
    #[arg(long)]
    rest_from_truth: bool,
    /// Timing of every configuration validated: `segments` (each segment's share and
    /// profile regressed on the walking speed) or `paper` (the whole-cycle mean profile).
    #[arg(long, value_enum)]
    timing: Option<Timing>,
    /// Posture prior of every configuration validated: `database` (f3's rest posture a
    /// θ_r(t*) predicted from the walks' measured angles) or `rest` (the species' constant
    /// one, the paper's). Default: the paper's configuration with `rest`, the default one
    /// with `database`.
    #[arg(long, value_enum)]
    prior: Option<Prior>,
    /// Print one JSON object: `walks` and `summary`.
    #[arg(long)]
    json: bool,
    /// Draw N walks beside their capture (the captured walk above its left-out synthesis,
    /// one animation and one strobe each, at one scale and in step): 2 is the median and
    /// the worst by poulaine RMS of the default configuration; more spread over the
    /// quantiles from the best (docs/validate.md). Each capture is read again from the
    /// path the database recorded.
    #[arg(long, value_name = "N")]
    figures: Option<usize>,
    /// Where --figures draws (made if missing): <role>.gif, <role>.svg, figures.json.
    #[arg(
        long,
        value_name = "DIR",
        default_value = "validate-figures",
        requires = "figures"
    )]
    figures_dir: PathBuf,
}

/// Validates the walks with each method asked for and prints the table (or
/// one JSON object); no walk validated at all is the error.
pub fn run(args: Args) -> anyhow::Result<()> {
    let Args {
        db,
        method,
        k,
        leave_subject_out,
        no_angles,
        limit,
        keep_walk,
        rest_from_truth,
        timing,
        prior,
        json,
        figures,
        figures_dir,
    } = args;
    anyhow::ensure!(
        k >= 1 || matches!(method, Some(Method::Nearest)),
        "--k must be at least 1 (the k nearest walks blended), not 0"
    );
    // Each of --method, --timing and --prior fixes its axis of the two default
    // configurations (the paper's, and the default one).
    let mut configurations: Vec<Configuration> = Vec::new();
    for c in [Configuration::PAPER, Configuration::DEFAULT] {
        let c = Configuration {
            method: match method {
                Some(Method::Knn(_)) => Method::Knn(k),
                Some(m) => m,
                None => c.method,
            },
            timing: timing.unwrap_or(c.timing),
            prior: prior.unwrap_or(c.prior),
        };
        if !configurations.contains(&c) {
            configurations.push(c);
        }
    }
    let store = poulaine::db::Db::at(&db);
    let o = poulaine::validate::ValidateOptions {
        leave_subject_out,
        angles: !no_angles,
        limit,
        keep_walk,
        rest_from_truth,
    };
    let bar = indicatif::ProgressBar::no_length();
    let v = poulaine::validate::validate(
        &store,
        &configurations,
        &o,
        poulaine::parallel::threads(),
        &|| bar.inc(1),
    )?;
    bar.finish_and_clear();
    for l in &v.left_out {
        eprintln!(
            "note: walk {} left out of {}: {}",
            l.walk, l.method, l.reason
        );
    }
    anyhow::ensure!(
        !v.walks.is_empty(),
        "{}: no walk could be validated",
        db.display()
    );
    if let Some(count) = figures {
        let f = poulaine::plot::validation::draw_figures(
            &store,
            &v,
            &configurations,
            &o,
            &poulaine::plot::validation::FigureOptions {
                count,
                dir: figures_dir.clone(),
            },
        )?;
        for l in &f.left_out {
            eprintln!("note: walk {}: {}", l.walk, l.reason);
        }
        for fig in &f.figures {
            eprintln!(
                "figure {}: walk {} ({}, {} timing), poulaine RMS {:.1} mm: {} and {}",
                fig.role,
                fig.walk,
                fig.method,
                fig.timing,
                fig.drawn_poulaine_rms_mm,
                figures_dir.join(&fig.animation).display(),
                figures_dir.join(&fig.strobe).display()
            );
        }
    }
    if json {
        emitln!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        emit!("{}", poulaine::validate::render(&v));
    }
    Ok(())
}
