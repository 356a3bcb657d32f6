//! `poulaine bench read`: C3D read throughput, measured in-process.
//!
//! Each file is read from disk and decoded repeatedly (at least 3 times and
//! for at least `min_seconds`); the figure is bytes of file per second of
//! wall time, file read included, as a lab's pipeline experiences it.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use serde::Serialize;

use crate::c3d;

/// Throughput of one file.
#[derive(Debug, Clone, Serialize)]
pub struct FileThroughput {
    /// The file.
    pub path: PathBuf,
    /// Its size in bytes.
    pub bytes: u64,
    /// Megabytes (10^6 bytes) read and decoded per second.
    pub mb_s: f64,
    /// Number of reads timed.
    pub iterations: u64,
}

/// Throughput of a set of files.
#[derive(Debug, Clone, Serialize)]
pub struct ReadBenchmark {
    /// Per file.
    pub files: Vec<FileThroughput>,
    /// Total bytes over total time, every file weighted by its reads.
    pub aggregate_mb_s: f64,
}

/// Reads and decodes every file repeatedly. A file that does not read is an
/// error naming it.
pub fn bench_read(paths: &[&Path], min_seconds: f64) -> c3d::Result<ReadBenchmark> {
    let min = Duration::from_secs_f64(min_seconds.max(0.0));
    let mut files = Vec::new();
    let mut total_bytes = 0u64;
    let mut total_time = 0.0f64;
    for &path in paths {
        // Warm up (and fail early on a bad file).
        let first = c3d::read_file(path)?;
        drop(first);
        let bytes = std::fs::metadata(path)
            // The cause in the message only: as the error's source too, a
            // chain would print it twice.
            .map_err(|e| {
                c3d::Error::in_section(c3d::Section::File, format!("cannot stat: {e}"))
                    .with_path(path)
            })?
            .len();
        let start = Instant::now();
        let mut n = 0u64;
        while n < 3 || start.elapsed() < min {
            let c = c3d::read_file(path)?;
            std::hint::black_box(&c);
            n += 1;
        }
        let t = start.elapsed().as_secs_f64();
        total_bytes += bytes * n;
        total_time += t;
        files.push(FileThroughput {
            path: path.to_path_buf(),
            bytes,
            mb_s: bytes as f64 * n as f64 / t / 1e6,
            iterations: n,
        });
    }
    Ok(ReadBenchmark {
        files,
        aggregate_mb_s: if total_time > 0.0 {
            total_bytes as f64 / total_time / 1e6
        } else {
            0.0
        },
    })
}

/// The gap-filling evaluation of every file and its mean over files.
#[derive(Debug, serde::Serialize)]
pub struct FillBench {
    /// Per file: its name, the markers used, and its rows.
    pub files: Vec<FillBenchFile>,
    /// Mean of the files' rows, line by line.
    pub mean: Vec<crate::fill::evaluate::EvalRow>,
}

/// The evaluation of one file.
#[derive(Debug, serde::Serialize)]
pub struct FillBenchFile {
    /// The file.
    pub path: PathBuf,
    /// Frames and markers used (the set's markers measured in every frame).
    pub frames: usize,
    /// Frame rate, Hz.
    pub rate: f64,
    /// Marker labels used.
    pub markers: Vec<String>,
    /// What chose them: the marker set's name, or none (every trajectory
    /// measured in every frame, segments from the data).
    pub markers_by: String,
    /// Rows of [`crate::fill::evaluate::evaluate`].
    pub rows: Vec<crate::fill::evaluate::EvalRow>,
    /// The gaps the rows were scored on, with the markers' data, when
    /// asked for (`bench fill --gaps-out`; not in `--json`).
    #[serde(skip)]
    pub gaps: Option<FillGaps>,
}

/// What `bench fill --gaps-out` writes for one trial beside its path,
/// rate, frames and marker labels: the evaluated markers' measured
/// positions and every window the cascade was scored on, so that a filler
/// outside poulaine (`tools/fill_peers.py` runs PredictMissingMarkers and
/// a cubic spline) is scored on the very same gaps.
#[derive(Clone, Debug, serde::Serialize)]
pub struct FillGaps {
    /// The C3D point index (0-based, in `POINT:LABELS` order) of each
    /// evaluated marker, for reading them back with another reader.
    pub points: Vec<usize>,
    /// Positions in mm, frame-major (`frame * markers + marker`): every
    /// evaluated marker is measured in every frame.
    pub positions: Vec<[f64; 3]>,
    /// The windows of each scenario and length, with the cascade's RMSE.
    pub lines: Vec<crate::fill::evaluate::EvalWindows>,
}

/// The markers a file is evaluated on, and what they were chosen by.
///
/// With a named set (`plug-in-gait` or a JSON file): the set's physical
/// markers measured in every frame, segments from the set. With `auto`:
/// the built-in set chosen for the file's labels, the same way, unless it
/// knows fewer than [`MIN_EVAL_MARKERS`] of them; then, as with `none`,
/// every trajectory (model outputs left out) measured in every frame,
/// segments found from the data ([`crate::fill::evaluate::rigid_groups`]).
/// The cascade itself never sees the set: its rigid donors come from the
/// data in every case.
fn eval_markers(
    t: &crate::fill::Trajectories,
    set: &crate::fill::markerset::MarkerSet,
) -> (Vec<usize>, Option<Vec<Option<usize>>>, String) {
    let m = t.markers();
    let complete: Vec<usize> = (0..m.count)
        .filter(|&k| m.valid_over(k, 0..m.frames))
        .collect();
    if set.name != "none" {
        let chosen = set.for_labels(&t.labels);
        let keep: Vec<usize> = complete
            .iter()
            .copied()
            .filter(|&k| chosen.segment_of(&t.labels[k]).is_some())
            .collect();
        if !set.is_auto() || keep.len() >= MIN_EVAL_MARKERS {
            let segments: Vec<String> = chosen.segments.keys().cloned().collect();
            let segment = keep
                .iter()
                .map(|&k| {
                    chosen
                        .segment_of(&t.labels[k])
                        .and_then(|s| segments.iter().position(|x| x == s))
                })
                .collect();
            return (keep, Some(segment), chosen.name.clone());
        }
    }
    (complete, None, "none (segments from the data)".to_string())
}

/// Fewest markers measured in every frame a trial needs to be evaluated
/// by `auto` through its marker set (else every complete trajectory is).
pub const MIN_EVAL_MARKERS: usize = 10;

/// Runs the gap-filling evaluation on `files`, with the markers of `set`
/// that are measured in every frame (`auto`: the built-in set the labels
/// fit; `none`: every complete trajectory, see `eval_markers`); with
/// `keep_gaps`, each file keeps its windows and markers' data
/// ([`FillGaps`]).
pub fn bench_fill(
    files: &[PathBuf],
    set: &crate::fill::markerset::MarkerSet,
    windows: usize,
    keep_gaps: bool,
) -> crate::c3d::Result<FillBench> {
    use crate::fill::{evaluate, markers};
    let mut out = Vec::new();
    for path in files {
        let c = crate::c3d::read_file(path)?;
        let t = markers::trajectories(&c);
        let (keep, segment, by) = eval_markers(&t, set);
        let t = t.select(&keep);
        let segment = segment.unwrap_or_else(|| evaluate::rigid_groups(&t.markers()));
        let e = evaluate::evaluate(&t.markers(), &segment, windows, 1);
        out.push(FillBenchFile {
            path: path.clone(),
            frames: t.frames,
            rate: t.rate,
            markers: t.labels.clone(),
            markers_by: by,
            rows: e.rows,
            gaps: keep_gaps.then(|| FillGaps {
                points: t.points.clone(),
                positions: t.xyz,
                lines: e.windows,
            }),
        });
    }
    let mut mean = Vec::new();
    if let Some(first) = out.first() {
        for row in &first.rows {
            let matching = |r: &&crate::fill::evaluate::EvalRow| {
                r.scenario == row.scenario && r.length_s == row.length_s && r.method == row.method
            };
            let rows: Vec<&crate::fill::evaluate::EvalRow> = out
                .iter()
                .flat_map(|f| f.rows.iter().filter(matching))
                .collect();
            let same: Vec<&crate::fill::evaluate::EvalRow> =
                rows.iter().copied().filter(|r| r.filled > 0).collect();
            let k = same.len().max(1) as f64;
            mean.push(crate::fill::evaluate::EvalRow {
                mean_rmse_mm: same.iter().map(|r| r.mean_rmse_mm).sum::<f64>() / k,
                mean_ms: row
                    .mean_ms
                    .map(|_| same.iter().filter_map(|r| r.mean_ms).sum::<f64>() / k),
                filled: same.iter().map(|r| r.filled).sum(),
                tried: rows.iter().map(|r| r.tried).sum(),
                honesty: pooled_honesty(&rows),
                ..row.clone()
            });
        }
    }
    Ok(FillBench { files: out, mean })
}

/// The files' honesty lines of one row pooled per method (weighted by
/// their gaps).
fn pooled_honesty(rows: &[&crate::fill::evaluate::EvalRow]) -> Vec<crate::fill::evaluate::Honesty> {
    let mut out: Vec<crate::fill::evaluate::Honesty> = Vec::new();
    for h in rows.iter().flat_map(|r| &r.honesty) {
        match out.iter_mut().find(|o| o.method == h.method) {
            Some(o) => {
                let n = (o.gaps + h.gaps) as f64;
                o.actual_mm = (o.actual_mm * o.gaps as f64 + h.actual_mm * h.gaps as f64) / n;
                o.expected_mm = (o.expected_mm * o.gaps as f64 + h.expected_mm * h.gaps as f64) / n;
                o.gaps += h.gaps;
                o.pooled += h.pooled;
            }
            None => out.push(h.clone()),
        }
    }
    for o in &mut out {
        o.ratio = if o.expected_mm > 0.0 {
            o.actual_mm / o.expected_mm
        } else {
            f64::INFINITY
        };
    }
    out
}

/// The evaluation as tables: the mean over files, one line per scenario
/// and length, one column per method (mean RMSE, mm), then the cascade's
/// time per fill and its actual / expected error per method chosen; then
/// each file alone, the cascade beside the spline per length.
pub fn render_fill(r: &FillBench) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    for f in &r.files {
        let _ = writeln!(
            s,
            "{}: {} frames at {} Hz, {} markers ({})",
            f.path.display(),
            f.frames,
            f.rate,
            f.markers.len(),
            f.markers_by
        );
    }
    let _ = writeln!(s, "mean RMSE (mm) over {} file(s):", r.files.len());
    let _ = writeln!(
        s,
        "{:<8} {:>6}  {:>8} {:>8} {:>8} {:>8} {:>8}  {:>9}  actual/expected (gaps, of which estimated on pooled probes)",
        "gaps", "length", "cascade", "spline", "rigid", "pattern", "pca", "ms/fill"
    );
    let cell = |row: Option<&crate::fill::evaluate::EvalRow>| {
        row.map_or("-".to_string(), |row| {
            if row.filled == 0 {
                "-".into()
            } else {
                format!("{:.2}", row.mean_rmse_mm)
            }
        })
    };
    for chunk in r.mean.chunks(5) {
        let get = |name: &str| chunk.iter().find(|row| row.method == name);
        let first = &chunk[0];
        let honesty: Vec<String> = get("cascade")
            .map(|c| {
                c.honesty
                    .iter()
                    .map(|h| {
                        if h.pooled > 0 {
                            format!(
                                "{} {:.2} ({}, {} pooled)",
                                h.method, h.ratio, h.gaps, h.pooled
                            )
                        } else {
                            format!("{} {:.2} ({})", h.method, h.ratio, h.gaps)
                        }
                    })
                    .collect()
            })
            .unwrap_or_default();
        let _ = writeln!(
            s,
            "{:<8} {:>5.2}s  {:>8} {:>8} {:>8} {:>8} {:>8}  {:>9}  {}",
            first.scenario,
            first.length_s,
            cell(get("cascade")),
            cell(get("spline")),
            cell(get("rigid")),
            cell(get("pattern")),
            cell(get("pca")),
            get("cascade")
                .and_then(|r| r.mean_ms)
                .map_or("-".into(), |ms| format!("{ms:.2}")),
            honesty.join(", ")
        );
    }
    let _ = writeln!(s, "per file, cascade / spline (mm):");
    for f in &r.files {
        let _ = writeln!(s, "{}", f.path.display());
        for scenario in ["single", "triple", "edge"] {
            let cells: Vec<String> = crate::fill::evaluate::LENGTHS_S
                .iter()
                .map(|&l| {
                    let get = |name: &str| {
                        f.rows
                            .iter()
                            .find(|x| x.scenario == scenario && x.length_s == l && x.method == name)
                    };
                    format!("{}/{}", cell(get("cascade")), cell(get("spline")))
                })
                .collect();
            let _ = writeln!(s, "  {scenario:<8} {}", cells.join("  "));
        }
    }
    s
}

/// Extraction time of one capture.
#[derive(Debug, serde::Serialize)]
pub struct ExtractBenchFile {
    /// The file.
    pub path: PathBuf,
    /// Frames.
    pub frames: usize,
    /// Cycles found.
    pub cycles: usize,
    /// Mean time of one extraction (decoded capture to cycles), ms.
    pub ms: f64,
    /// Extractions timed.
    pub iterations: u64,
    /// Mean time to choose the capture's marker set from its labels
    /// (`--markerset auto`, included in `ms` when that is the set), µs.
    pub markerset_choice_us: f64,
}

/// Times the extraction of each of `files` (already read and decoded:
/// roles, joint centres, events, cycles, poulaines and walk parameters),
/// repeated for at least `seconds` each.
pub fn bench_extract(
    files: &[PathBuf],
    set: &crate::markerset::MarkerSet,
    seconds: f64,
) -> crate::c3d::Result<Vec<ExtractBenchFile>> {
    use crate::gait::gait_input;
    let mut out = Vec::new();
    for path in files {
        let c = crate::c3d::read_file(path)?;
        let o = crate::gait::extract::ExtractOptions::default();
        let run = || -> usize {
            let g = gait_input(&c, set);
            crate::gait::extract::analyse(&g, &o).map_or(0, |a| a.cycles.len())
        };
        let cycles = run();
        let start = Instant::now();
        let mut iterations = 0u64;
        while start.elapsed() < Duration::from_secs_f64(seconds) || iterations < 3 {
            std::hint::black_box(run());
            iterations += 1;
        }
        let ms = start.elapsed().as_secs_f64() * 1000.0 / iterations as f64;
        let labels: Vec<String> = (0..c.points.count)
            .map(|i| c.normalised_label(i).to_string())
            .collect();
        let choose = Instant::now();
        let mut chosen = 0u64;
        while choose.elapsed() < Duration::from_millis(200) || chosen < 3 {
            std::hint::black_box(crate::markerset::MarkerSet::choose(&labels));
            chosen += 1;
        }
        out.push(ExtractBenchFile {
            path: path.clone(),
            frames: c.points.frames,
            cycles,
            ms,
            iterations,
            markerset_choice_us: choose.elapsed().as_secs_f64() * 1e6 / chosen as f64,
        });
    }
    Ok(out)
}

/// Inverse-kinematics speed on one core.
#[derive(Clone, Debug, Serialize)]
pub struct IkBench {
    /// Frames solved.
    pub frames: usize,
    /// Frames per second, the multidirectional search of the null space
    /// included (the whole per-frame solve).
    pub frames_per_s_mds: f64,
    /// Frames per second of the minimum-norm solve (no secondary task).
    pub frames_per_s_dls: f64,
    /// One damped least-squares correction: forward kinematics, the
    /// analytic Jacobian and the damped pseudo-inverse, µs.
    pub us_per_step_dls: f64,
    /// The damped pseudo-inverse alone, J given, µs.
    pub us_per_dls_solve: f64,
    /// The largest ankle error over the frames with the null-space
    /// search (the solve `synth` runs), mm.
    pub ankle_error_max_mm: f64,
    /// The same for the minimum-norm solve alone, mm: without secondary
    /// tasks the posture drifts in the null space from cycle to cycle
    /// until the leg straightens and the target leaves its reach (after
    /// about 48 cycles of this path), which is what the tasks are for.
    pub ankle_error_max_mm_dls: f64,
    /// Mean secondary-cost evaluations per frame.
    pub evaluations_per_frame: f64,
    /// The secondary cost α1 f1 + α2 f2 + α3 f3 at each frame's solution
    /// with the null-space search, its mean over the frames: what the
    /// search lowers, to check that a faster solve solves as well.
    pub secondary_cost_mean: f64,
}

/// Solves `frames` frames of a reachable walk-like ankle path (120 frames
/// a cycle at 100 Hz, cycled) for a 479/458 mm skeleton, then times the
/// damped least-squares step alone.
pub fn bench_ik(frames: usize) -> IkBench {
    use crate::synth::ik::solve::{SolveOptions, sinusoidal_walk, solve_frame};
    use crate::synth::ik::{
        Data, Model, X, compute_jacobian, damped_pseudo_inverse_step, forward_kinematics,
    };
    use std::hint::black_box;
    let m = Model::human(479.0, 458.0, 180.0, 70.0);
    let (qs, xs) = sinusoidal_walk(&m, 120);
    let frames = frames.max(1);
    let mut d = Data::default();
    let run = |o: &SolveOptions, d: &mut Data| {
        let mut q = qs[0];
        let (mut worst, mut evals, mut cost) = (0.0f64, 0usize, 0.0);
        let t = Instant::now();
        for f in 0..frames {
            let (next, r) = solve_frame(&m, d, &q, &xs[(f + 1) % xs.len()], 0.01, o, &m.rest);
            worst = worst.max(r.error_mm);
            evals += r.evaluations;
            cost += r.cost;
            q = next;
        }
        let fps = frames as f64 / t.elapsed().as_secs_f64();
        (fps, worst, evals, cost / frames as f64)
    };
    let (fps_mds, worst_mds, evals, cost_mds) = run(&SolveOptions::default(), &mut d);
    let plain = SolveOptions {
        mds: None,
        ..SolveOptions::default()
    };
    let (fps_dls, worst_dls, _, _) = run(&plain, &mut d);
    let reps = 200_000;
    let dx = X::new(1.0, -0.5, 0.8, -0.6, 0.4, 1.2);
    let t = Instant::now();
    for i in 0..reps {
        let q = black_box(&qs[i % qs.len()]);
        forward_kinematics(&m, &mut d, q);
        compute_jacobian(&mut d);
        black_box(damped_pseudo_inverse_step(
            &d.jacobian,
            black_box(&dx),
            20.0,
        ));
    }
    let us_step = t.elapsed().as_secs_f64() * 1e6 / reps as f64;
    forward_kinematics(&m, &mut d, &qs[7]);
    compute_jacobian(&mut d);
    let j = d.jacobian;
    let t = Instant::now();
    for _ in 0..reps {
        black_box(damped_pseudo_inverse_step(
            black_box(&j),
            black_box(&dx),
            20.0,
        ));
    }
    let us_solve = t.elapsed().as_secs_f64() * 1e6 / reps as f64;
    IkBench {
        frames,
        frames_per_s_mds: fps_mds,
        frames_per_s_dls: fps_dls,
        us_per_step_dls: us_step,
        us_per_dls_solve: us_solve,
        ankle_error_max_mm: worst_mds,
        ankle_error_max_mm_dls: worst_dls,
        evaluations_per_frame: evals as f64 / frames as f64,
        secondary_cost_mean: cost_mds,
    }
}

/// What `poulaine bench sweep` measures.
#[derive(Debug, Clone, Serialize)]
pub struct SweepBench {
    /// Hypotheses synthesised (step lengths × widths).
    pub hypotheses: usize,
    /// Threads used.
    pub threads: usize,
    /// Wall time of the sweep, the database already read, s.
    pub seconds: f64,
    /// Hypotheses per second.
    pub hypotheses_per_s: f64,
    /// How many were reachable and tracked.
    pub reachable: usize,
    /// The largest C2 over the grid, rad.
    pub c2_max: f64,
}

/// Sweeps issue 8's benchmark grid from `prepared`: the paper's subject 3
/// (femur 479 mm, tibia 458 mm, hip/knee 22.2°/−45.5°, human species,
/// 100 Hz, one cycle, the database's own pace), step lengths 500 to 1200
/// mm in `lengths` steps and widths 60 to 160 mm in `widths` steps, on
/// `threads` threads. Fails only if the built-in human species does not
/// load.
pub fn bench_sweep(
    prepared: &crate::synth::Prepared,
    lengths: usize,
    widths: usize,
    threads: usize,
) -> Result<SweepBench, crate::synth::species::SpeciesError> {
    use crate::synth::sweep::linspace;
    use crate::synth::{Request, species::Species};
    let (ls, ws) = (
        linspace(500.0, 1200.0, lengths.max(1)),
        linspace(60.0, 160.0, widths.max(1)),
    );
    let base = Request::paper_subject3(Species::load("human")?, ls[0], ws[0]);
    let t = Instant::now();
    let rows = crate::synth::sweep::sweep(prepared, &base, &ls, &ws, threads, &|| {});
    let seconds = t.elapsed().as_secs_f64();
    Ok(SweepBench {
        hypotheses: rows.len(),
        threads,
        seconds,
        hypotheses_per_s: rows.len() as f64 / seconds,
        reachable: rows.iter().filter(|r| r.reachable).count(),
        c2_max: rows
            .iter()
            .filter_map(|r| r.criteria.map(|c| c[1]))
            .fold(0.0, f64::max),
    })
}

/// What `poulaine bench walk-gif` measures: the animation of the paper's
/// subject 3 (one cycle at 100 Hz), drawn and written as `walk.gif`.
#[derive(Debug, Clone, Serialize)]
pub struct WalkGifBench {
    /// Frames of the animation: the cycle's, every [`WalkGifBench::every`]-th
    /// kept so that it plays in real time.
    pub frames: usize,
    /// Frames of the cycle drawn from.
    pub cycle_frames: usize,
    /// Every how many of the cycle's frames one is drawn.
    pub every: usize,
    /// Its width and height, pixels.
    pub size: (u32, u32),
    /// Bytes of the file.
    pub bytes: u64,
    /// Animations drawn and timed.
    pub iterations: u64,
    /// Wall time of one animation, drawing, palette, encoding and the
    /// file's writing included, the fastest of the iterations, s.
    pub seconds_min: f64,
    /// The mean over the iterations, s.
    pub seconds_mean: f64,
    /// The same animation through plotters' own GIF backend (every frame
    /// drawn whole and quantised by NeuQuant), once, s; None unless asked.
    pub plotters_seconds: Option<f64>,
    /// The bytes of that file.
    pub plotters_bytes: Option<u64>,
    /// The animation of two rows (`walk-beside.gif`, the size of
    /// `validate --figures`' capture above its synthesis: 800 × 800 px,
    /// the same frames), fastest of at least 3, s.
    pub beside_seconds_min: f64,
    /// Its bytes.
    pub beside_bytes: u64,
}

/// Why `bench walk-gif` could not run.
#[derive(Debug, thiserror::Error)]
pub enum WalkGifBenchError {
    /// The built-in human species.
    #[error(transparent)]
    Species(#[from] crate::synth::species::SpeciesError),
    /// The synthesis of subject 3.
    #[error(transparent)]
    Synth(#[from] crate::synth::SynthError),
    /// Drawing or writing the animation.
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
    /// The folder the animations are written into.
    #[error("{path}: {message}")]
    Folder {
        /// The folder.
        path: String,
        /// What failed.
        message: String,
    },
}

/// Synthesises the paper's subject 3 (step 477 × 105 mm) from `prepared`,
/// then draws its `walk.gif` into the folder `out` at least 3 times and
/// for at least `min_seconds`, and once through plotters' GIF backend
/// (`walk-plotters.gif`) when `plotters` is set.
pub fn bench_walk_gif(
    prepared: &crate::synth::Prepared,
    out: &Path,
    min_seconds: f64,
    plotters: bool,
) -> Result<WalkGifBench, WalkGifBenchError> {
    use crate::plot::walk::{WalkFrames, gif};
    use crate::synth::{Request, species::Species};
    std::fs::create_dir_all(out).map_err(|e| WalkGifBenchError::Folder {
        path: out.display().to_string(),
        message: format!("cannot create: {e}"),
    })?;
    let request = Request::paper_subject3(Species::load("human")?, 477.0, 105.0);
    let s = crate::synth::synthesise_prepared(prepared, &request)?;
    let frames = WalkFrames::of(&s.model, &s.walk, s.speed_mm_s);
    let path = out.join("walk.gif");
    let min = Duration::from_secs_f64(min_seconds.max(0.0));
    let (mut times, mut stats) = (Vec::new(), None);
    let start = Instant::now();
    while times.len() < 3 || start.elapsed() < min {
        let t = Instant::now();
        stats = Some(gif::draw_gif(&frames, "Subject 3", &path)?);
        times.push(t.elapsed().as_secs_f64());
    }
    let (plotters_seconds, plotters_bytes) = if plotters {
        let p = out.join("walk-plotters.gif");
        let t = Instant::now();
        gif::encode_with_plotters(&frames, "Subject 3", &p)?;
        let secs = t.elapsed().as_secs_f64();
        let bytes = std::fs::metadata(&p).map(|m| m.len()).ok();
        (Some(secs), bytes)
    } else {
        (None, None)
    };
    // Two rows, as validate --figures draws a capture above its synthesis:
    // here the synthesis above itself, which draws as many pixels.
    let beside = out.join("walk-beside.gif");
    let rows = [
        gif::Row {
            frames: &frames,
            title: "Subject 3",
        },
        gif::Row {
            frames: &frames,
            title: "Subject 3 again",
        },
    ];
    let (mut beside_min, mut beside_bytes) = (f64::INFINITY, 0);
    for _ in 0..3 {
        let t = Instant::now();
        beside_bytes = gif::draw_gif_rows(&rows, &beside)?.bytes;
        beside_min = beside_min.min(t.elapsed().as_secs_f64());
    }
    let (frames_n, cycle_frames, every, size, bytes) = stats.map_or((0, 0, 0, (0, 0), 0), |s| {
        (s.frames, s.cycle_frames, s.every, s.size, s.bytes)
    });
    Ok(WalkGifBench {
        frames: frames_n,
        cycle_frames,
        every,
        beside_seconds_min: beside_min,
        beside_bytes,
        size,
        bytes,
        iterations: times.len() as u64,
        seconds_min: times.iter().copied().fold(f64::INFINITY, f64::min),
        seconds_mean: times.iter().sum::<f64>() / times.len() as f64,
        plotters_seconds,
        plotters_bytes,
    })
}
