//! `poulaine bench`: the speed (and, for the fill, the accuracy) of the
//! stages, measured in-process, as a line per result or one JSON object.

use std::path::PathBuf;

use poulaine::bench;

use super::common::{bench_seconds, emit, emitln, load_markerset};

/// The subcommands of `bench`, one per stage measured.
#[derive(clap::Subcommand)]
pub enum Command {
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
    /// Animation speed: the paper's subject 3 synthesised (one cycle at 100 Hz), then its
    /// walk.gif (800 x 400 px, every 2nd frame of the cycle so that it plays in real time)
    /// drawn and written repeatedly, and the two-row animation of validate --figures (800 x
    /// 800 px, the same frames) three times; with --plotters, once more through plotters' own
    /// GIF backend, to compare.
    WalkGif {
        /// The walk database (e.g. `poulaine db build DB fixtures/walks`).
        #[arg(long)]
        db: PathBuf,
        /// The folder the animations are written into (default: a temporary one, removed).
        #[arg(short = 'o', long = "out")]
        output: Option<PathBuf>,
        /// Minimum time spent drawing, in seconds (at least 3 animations).
        #[arg(long, value_parser = bench_seconds, default_value_t = 1.0)]
        seconds: f64,
        /// Also time plotters' own GIF backend (every frame quantised; slow).
        #[arg(long)]
        plotters: bool,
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
        /// The physical markers and their segments: plug-in-gait (built in), a JSON file, auto (the
        /// built-in set the labels fit, or none when it knows fewer than 10 complete markers), or
        /// none (every trajectory measured in every frame, segments found from the data).
        #[arg(long, default_value = "plug-in-gait")]
        markerset: String,
        /// Windows per length and scenario.
        #[arg(long, default_value_t = 20)]
        windows: usize,
        /// Also write the gaps scored, with the markers' data, to this JSON file (one object per
        /// trial under "files"), for scoring other fillers on the same gaps (tools/fill_peers.py).
        #[arg(long)]
        gaps_out: Option<PathBuf>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
}

/// Runs the benchmark asked for and prints its result.
pub fn run(what: Command) -> anyhow::Result<()> {
    match what {
        Command::Sweep {
            db,
            lengths,
            widths,
            json,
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
        Command::WalkGif {
            db,
            output,
            seconds,
            plotters,
            json,
        } => {
            let prepared = poulaine::synth::prepare(&poulaine::db::Db::at(&db))?;
            let dir = output.clone().unwrap_or_else(|| {
                std::env::temp_dir().join(format!("poulaine-bench-walk-gif-{}", std::process::id()))
            });
            let r = bench::bench_walk_gif(&prepared, &dir, seconds, plotters);
            if output.is_none() {
                std::fs::remove_dir_all(&dir).ok();
            }
            let r = r?;
            if json {
                emitln!("{}", serde_json::to_string(&r)?);
            } else {
                emitln!(
                    "walk.gif of subject 3: {} frames (of the cycle's {}, one every {}: real time), {} x {} px, {} bytes, in {:.3} s (fastest of {}; mean {:.3} s); two rows (validate --figures' size): {:.3} s, {} bytes",
                    r.frames,
                    r.cycle_frames,
                    r.every,
                    r.size.0,
                    r.size.1,
                    r.bytes,
                    r.seconds_min,
                    r.iterations,
                    r.seconds_mean,
                    r.beside_seconds_min,
                    r.beside_bytes
                );
                if let (Some(t), Some(b)) = (r.plotters_seconds, r.plotters_bytes) {
                    emitln!("through plotters' GIF backend: {t:.3} s, {b} bytes");
                }
            }
        }
        Command::Ik { frames, json } => {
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
        Command::Extract {
            files,
            markerset,
            seconds,
            json,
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
        Command::Fill {
            files,
            markerset,
            windows,
            gaps_out,
            json,
        } => {
            let set = if markerset.eq_ignore_ascii_case("none") {
                poulaine::fill::markerset::MarkerSet {
                    name: "none".into(),
                    ..poulaine::fill::markerset::MarkerSet::load("auto")
                        .map_err(|e| anyhow::anyhow!(e))?
                }
            } else {
                poulaine::fill::markerset::MarkerSet::load(&markerset)
                    .map_err(|e| anyhow::anyhow!(e))?
            };
            let r = poulaine::bench::bench_fill(&files, &set, windows, gaps_out.is_some())?;
            if let Some(out) = &gaps_out {
                let gaps: Vec<serde_json::Value> = r
                    .files
                    .iter()
                    .map(|f| {
                        serde_json::json!({
                            "path": f.path,
                            "rate": f.rate,
                            "frames": f.frames,
                            "labels": f.markers,
                            "points": f.gaps.as_ref().map(|g| &g.points),
                            "positions": f.gaps.as_ref().map(|g| &g.positions),
                            "lines": f.gaps.as_ref().map(|g| &g.lines),
                        })
                    })
                    .collect();
                let bytes = serde_json::to_vec(&serde_json::json!({
                    "written_by": concat!("poulaine ", env!("CARGO_PKG_VERSION"), " bench fill --gaps-out"),
                    "files": gaps,
                }))?;
                poulaine::atomic::write_atomic(out, &bytes).map_err(|e| {
                    anyhow::anyhow!("{}: cannot write the gaps: {e}", out.display())
                })?;
            }
            if json {
                emitln!("{}", serde_json::to_string(&r)?);
            } else {
                emit!("{}", poulaine::bench::render_fill(&r));
            }
        }
        Command::Read {
            files,
            json,
            seconds,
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
