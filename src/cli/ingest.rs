//! `poulaine ingest`: captures as tables (trials, markers in long format,
//! events) for polars, pandas or DuckDB, folders read in parallel.

use super::args::TableIo;
use super::common::{c3d_inputs, emitln, kept_going, load_markerset, split_failures};

/// The arguments of `ingest`: only the tables' inputs and output.
#[derive(clap::Args)]
pub struct Args {
    /// The captures, the output folder and the marker set.
    #[command(flatten)]
    io: TableIo,
}

/// Reads every capture, then writes the three tables; without
/// `--keep-going` a capture that cannot be read writes nothing.
pub fn run(args: Args) -> anyhow::Result<()> {
    let io = &args.io;
    let set = load_markerset(&io.markerset)?;
    let files = c3d_inputs(&io.inputs)?;
    let bar = indicatif::ProgressBar::new(files.len() as u64);
    let parts =
        poulaine::ingest::ingest_each(&files, &set, poulaine::parallel::threads(), &|| bar.inc(1));
    bar.finish_and_clear();
    let (good, failed) = split_failures(parts, &files, io.keep_going, "read")?;
    let read = good.len();
    poulaine::ingest::write_tables(&io.output, good, "ingest")?;
    emitln!("{read} captures ingested into {}", io.output.display());
    kept_going(
        failed.len(),
        &files,
        "read",
        &io.output.display().to_string(),
    )
}
