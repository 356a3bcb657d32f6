//! `poulaine plot`: the paper's figures, drawn from a database or from an
//! extract folder, as SVG or PNG.

use std::path::PathBuf;

use super::common::emitln;

/// The subcommands of `plot`, one per figure.
#[derive(clap::Subcommand)]
pub enum Command {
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
    /// The walk seen walking: walk.svg (a strobe of one cycle) and walk.gif (its animation,
    /// looping), sagittal and frontal views at one scale, of a synthesis folder's first cycle or
    /// of a capture's first complete gait cycle (its joint centres as `extract` finds them).
    Walk {
        /// A folder written by `poulaine synth` (motion.c3d, metrics.json), or a C3D capture.
        input: PathBuf,
        /// For a capture, the marker set: auto (chosen from its labels among the built-in
        /// ones), plug-in-gait, helen-hayes, isb-cast, opensim, qualisys-lower-body, or a JSON
        /// file.
        #[arg(long, default_value = "auto")]
        markerset: String,
        /// The folder to draw walk.svg and walk.gif into (made if missing; each file appears
        /// whole or not at all).
        #[arg(short = 'o', long = "out")]
        output: PathBuf,
    },
}

/// Draws the figure asked for and says on stdout what it shows and where.
pub fn run(what: Command) -> anyhow::Result<()> {
    match what {
        Command::Profile {
            db,
            version,
            output,
        } => {
            let db = poulaine::db::Db::at(&db);
            let m = manifest(&db, version)?;
            let n = poulaine::plot::profile::draw_profile(
                &poulaine::db::read_rows(&db, &m)?,
                m.version,
                &db.root,
                &output,
            )?;
            emitln!(
                "the speed profile over {n} walks drawn in {}",
                output.display()
            );
        }
        Command::Fit {
            db,
            walk,
            version,
            output,
        } => {
            let db = poulaine::db::Db::at(&db);
            let m = manifest(&db, version)?;
            let rms = poulaine::plot::fit::draw_fit(
                &poulaine::db::read_rows(&db, &m)?,
                &poulaine::db::read_rows(&db, &m)?,
                (m.version, &db.root),
                &walk,
                &output,
            )?;
            emitln!(
                "walk {walk} and its model ({rms:.2} mm RMS) drawn in {}",
                output.display()
            );
        }
        Command::Timing { db, walk, output } => {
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
        Command::Poulaine { dir, trial, output } => {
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
        Command::Walk {
            input,
            markerset,
            output,
        } => {
            use poulaine::plot::walk::{draw_walk, sources};
            let (frames, title, what) = if input.is_dir() {
                let frames = sources::from_synthesis(&input)?;
                let name = input.file_name().map_or_else(
                    || input.display().to_string(),
                    |n| n.to_string_lossy().into_owned(),
                );
                let what = format!("the first cycle of synthesis {}", input.display());
                (frames, format!("Synthesis {name}"), what)
            } else {
                let set = super::common::load_markerset(&markerset)?;
                let cycle = sources::from_capture(&input, &set)?;
                let name = input.file_name().map_or_else(
                    || input.display().to_string(),
                    |n| n.to_string_lossy().into_owned(),
                );
                let side = ["left", "right"][cycle.side];
                let (a, b) = cycle.file_frames;
                let what = format!(
                    "the first complete gait cycle of {} ({side}, frames {a}-{b})",
                    input.display()
                );
                (cycle.frames, format!("{name}, {side} cycle"), what)
            };
            std::fs::create_dir_all(&output).map_err(|e| {
                anyhow::anyhow!("{}: cannot create the folder: {e}", output.display())
            })?;
            let stats = draw_walk(&frames, &title, &output)?;
            let p = poulaine::plot::walk::gif::playback(frames.rate);
            emitln!(
                "{what}: {} frames drawn in {} and {} (the animation: {} frames, one every {} of the walk's, {}/100 s each, {})",
                stats.cycle_frames,
                output.join("walk.svg").display(),
                output.join("walk.gif").display(),
                stats.frames,
                stats.every,
                stats.delay_cs,
                if (p.speed - 1.0).abs() <= 0.01 {
                    "real time".to_string()
                } else {
                    format!("{:.2}× speed", p.speed)
                }
            );
        }
    }
    Ok(())
}

/// The manifest of `version` (default: the current one) of `db`.
fn manifest(
    db: &poulaine::db::Db,
    version: Option<u32>,
) -> Result<poulaine::db::Manifest, poulaine::db::DbError> {
    db.manifest(match version {
        Some(v) => v,
        None => db.current()?,
    })
}
