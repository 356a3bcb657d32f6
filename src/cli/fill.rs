//! `poulaine fill`: occluded markers reconstructed by a cascade of spline,
//! rigid-body, pattern and PCA fills, for one capture or a folder of them.

use std::path::{Path, PathBuf};

use poulaine::fill::{FillOptions, file, markerset::MarkerSet, report as fill_report};

use super::common::{emit, gap_seconds, parse_methods, same_file};

/// The arguments of `fill`.
#[derive(clap::Args)]
pub struct Args {
    /// A C3D file, or a folder of them (filled in parallel).
    input: PathBuf,
    /// The filled C3D file, or the output folder (appears whole or not at all).
    #[arg(short = 'o', long = "out")]
    output: PathBuf,
    /// Write the gap report as JSON here (a folder: one report per file).
    #[arg(long)]
    report: Option<PathBuf>,
    /// Longest gap filled, s.
    #[arg(long, value_parser = gap_seconds, default_value_t = 2.0)]
    max_gap: f64,
    /// Methods allowed, comma-separated, from spline,rigid,pattern,pca.
    #[arg(long, value_delimiter = ',')]
    methods: Option<Vec<String>>,
    /// Hide measured stretches (0.1, 0.25, 0.5, 1, 2 s), fill them with each method and
    /// print the mean and p90 error per length and method.
    #[arg(long)]
    self_test: bool,
    /// Marker set whose segments give the rigid-body donors: plug-in-gait (built in) or a
    /// JSON file (see markersets/). Without it, rigid groups are found from the data.
    #[arg(long)]
    markerset: Option<String>,
}

/// Fills `input` (a file, or every capture of a folder, in parallel) into
/// `-o`, writes the gap reports asked for and prints them; in a folder, a
/// capture that fails is listed and the others are still written.
pub fn run(args: Args) -> anyhow::Result<()> {
    let Args {
        input,
        output,
        report,
        max_gap,
        methods,
        self_test,
        markerset,
    } = args;
    let (input, output, report) = (input.as_path(), output.as_path(), report.as_deref());
    let set = markerset
        .as_deref()
        .map(MarkerSet::load)
        .transpose()
        .map_err(|e| anyhow::anyhow!("--markerset: {e}"))?;
    anyhow::ensure!(
        max_gap.is_finite() && max_gap >= 0.0,
        "--max-gap must be a non-negative number of seconds"
    );
    let methods = parse_methods(methods)?;
    let o = FillOptions {
        max_gap_s: max_gap,
        methods,
        ..FillOptions::default()
    };
    let write_report = |path: &Path, r: &fill_report::FillReport| -> anyhow::Result<()> {
        let mut json = serde_json::to_string_pretty(r)?;
        json.push('\n');
        poulaine::atomic::write_atomic(path, json.as_bytes())
            .map_err(|e| anyhow::anyhow!("{}: cannot write the report: {e}", path.display()))
    };
    if input.is_dir() {
        let job = file::FolderJob::new(input, output, report).map_err(anyhow::Error::msg)?;
        std::fs::create_dir_all(output)
            .map_err(|e| anyhow::anyhow!("{}: cannot create the folder: {e}", output.display()))?;
        let bar = indicatif::ProgressBar::new(job.files.len() as u64);
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
        let results =
            file::fill_folder(&job, &o, self_test, set.as_ref(), threads, &|_| bar.inc(1));
        bar.finish_and_clear();
        let mut failed = 0;
        let mut texts = Vec::new();
        for (rel, r) in job.files.iter().zip(results) {
            match r {
                Ok(rep) => {
                    if let Some(dir) = report {
                        let path = file::FolderJob::report_path(dir, rel);
                        if let Some(parent) = path.parent() {
                            std::fs::create_dir_all(parent).map_err(|e| {
                                anyhow::anyhow!(
                                    "{}: cannot create the folder: {e}",
                                    parent.display()
                                )
                            })?;
                        }
                        write_report(&path, &rep)?;
                    }
                    texts.push(fill_report::render_text(&rep));
                }
                Err(e) => {
                    failed += 1;
                    eprintln!("poulaine: {e}");
                }
            }
        }
        emit!("{}", texts.concat());
        anyhow::ensure!(
            failed == 0,
            "{failed} of {} files could not be filled",
            job.files.len()
        );
    } else {
        if let Some(r) = report {
            for (other, what) in [
                (input, "the capture being filled"),
                (output, "the filled capture (-o)"),
            ] {
                anyhow::ensure!(
                    !same_file(r, other),
                    "--report {}: that is {what}; the report is JSON and would replace it (give a .json path)",
                    r.display()
                );
            }
        }
        let rep = file::fill_file(input, output, &o, self_test, set.as_ref())?;
        if let Some(r) = report {
            write_report(r, &rep)?;
        }
        emit!("{}", fill_report::render_text(&rep));
    }
    Ok(())
}
