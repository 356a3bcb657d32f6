//! `poulaine extract`: poulaines per gait cycle, with the cycles'
//! characteristic points and walk parameters, as tables.

use std::path::PathBuf;

use poulaine::gait::extract::{ExtractTables, extract_file};

use super::args::{ExtractArgs, TableIo};
use super::common::{c3d_inputs, emitln, kept_going, load_markerset, split_failures};

/// The arguments of `extract`: the tables' inputs and output, and how the
/// poulaines are extracted.
#[derive(clap::Args)]
pub struct Args {
    /// The captures, the output folder and the marker set.
    #[command(flatten)]
    io: TableIo,
    /// Hip centres, vertical, events, subject sheet, direction, treadmill.
    #[command(flatten)]
    x: ExtractArgs,
}

/// Extracts every capture in parallel and writes the tables; the warnings,
/// the captures without a walk and the marker sets used go to stderr.
pub fn run(args: Args) -> anyhow::Result<()> {
    let (io, o) = (&args.io, args.x.options()?);
    let (output, set) = (&io.output, load_markerset(&io.markerset)?);
    let files = c3d_inputs(&io.inputs)?;
    let bar = indicatif::ProgressBar::new(files.len() as u64);
    let parts = poulaine::parallel::map(
        &files,
        poulaine::parallel::threads(),
        &|path: &PathBuf| {
            let mut t = ExtractTables::default();
            extract_file(path, &set, &o, &mut t).map(|()| t)
        },
        &|| bar.inc(1),
    );
    bar.finish_and_clear();
    let (good, failed) = split_failures(parts, &files, io.keep_going, "extracted")?;
    let read = good.len();
    let mut all = ExtractTables::default();
    for part in good {
        all.append(part);
    }
    for w in &all.warnings {
        eprintln!("warning: {w}");
    }
    for (_, path, why) in &all.no_walks {
        eprintln!("warning: {path}: no walk: {why}");
    }
    eprintln!("note: marker sets: {}", all.markersets_used());
    let cycles = all.cycle_count();
    poulaine::tables::write_all(output, &all.tables(), "extract")?;
    emitln!(
        "{read} captures, {cycles} cycles extracted into {}",
        output.display()
    );
    kept_going(
        failed.len(),
        &files,
        "extracted",
        &output.display().to_string(),
    )
}
