//! `validate --figures N`: chosen walks seen beside their capture (in
//! `plot`, which may call the validation for its data; the validation
//! draws nothing). For
//! each, one animation (`<role>.gif`) and one strobe (`<role>.svg`): the
//! captured walk above, its left-out synthesis below, at one scale and in
//! step (the capture's cycle frame by frame, the synthesis solved on the
//! same number of frames at the same rate), each row saying what it is
//! and the synthesis its poulaine error. `figures.json` lists them.
//!
//! **Where the captured skeleton comes from.** The database holds each
//! walk's poulaine (the ankle about the mid-hip point) but not the other
//! joint centres, so they are computed again from the capture the trial
//! was built from (the `trials` table's path, its bytes checked against
//! the stored sha256), filled in memory with the default cascade and
//! read with `extract`'s default options, as `db build` does by default:
//! the cycle drawn is the stored walk's own (same leg, same first frame).
//! A capture that moved, or changed, leaves its figure out with the
//! reason.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::db::{Db, DbError, read_table};
use crate::plot::walk::{WalkFrames, gif, sources};
use crate::synth::centres::leg;
use crate::synth::interpolate::StoredWalk;
use crate::tables::rows::TrialRow;
use crate::validate::{
    Configuration, LeftOut, ValidateOptions, Validation, WalkValidation, solve_left_out,
    synthesise_left_out,
};

/// One figure written.
#[derive(Clone, Debug, Serialize)]
pub struct Figure {
    /// Which walk of the ranking: "median", "worst", "best" or `q<percent>` (q25: the quartile).
    pub role: String,
    /// The walk.
    pub walk: String,
    /// Its trial.
    pub trial: String,
    /// Its leg: "L" or "R".
    pub side: String,
    /// The capture its skeleton was read from.
    pub capture: String,
    /// The cycle's first and last frames, numbered as in the capture.
    pub capture_frames: (i64, i64),
    /// The configuration's interpolation.
    pub method: String,
    /// The configuration's timing.
    pub timing: String,
    /// The walk's poulaine RMS in the validation, mm.
    pub poulaine_rms_mm: f64,
    /// The same, from the synthesis drawn (it is solved again), mm.
    pub drawn_poulaine_rms_mm: f64,
    /// The trial's own cycle-to-cycle scatter, mm (None for a trial's
    /// only walk).
    pub scatter_rms_mm: Option<f64>,
    /// The animation's file name in the figures' folder.
    pub animation: String,
    /// The strobe's file name.
    pub strobe: String,
}

/// What `--figures` wrote.
#[derive(Clone, Debug, Serialize)]
pub struct Figures {
    /// The configuration the walks were ranked and drawn with.
    pub method: String,
    /// Its timing.
    pub timing: String,
    /// Walks of that configuration ranked.
    pub ranked: usize,
    /// The figures, in the order chosen (the median, the worst, then the
    /// others from the best).
    pub figures: Vec<Figure>,
    /// Chosen walks that could not be drawn, and why.
    pub left_out: Vec<LeftOut>,
}

/// The configuration the figures rank and draw: the default one when it
/// was validated, else the last of `configurations` (the one `--method`
/// or `--timing` made from the default).
pub fn figure_configuration(configurations: &[Configuration]) -> Option<Configuration> {
    if configurations.contains(&Configuration::DEFAULT) {
        Some(Configuration::DEFAULT)
    } else {
        configurations.last().copied()
    }
}

/// The walks to draw among `ranked` walks sorted by poulaine RMS (best
/// first), as (role, rank): for `count` = 1 the worst; 2, the median and
/// the worst; more, `count` quantiles spread evenly from the best (0) to
/// the worst (1), the one nearest the median moved onto it (the lower on
/// a tie), listed median first, then the worst, then the rest from the
/// best. The median of an even count is the lower middle walk. Ranks
/// that coincide are drawn once; never more than `ranked`.
pub fn choose(ranked: usize, count: usize) -> Vec<(String, usize)> {
    if ranked == 0 || count == 0 {
        return Vec::new();
    }
    // More figures than walks: each walk once (and no allocation the
    // count alone would size).
    let count = count.min(ranked.max(2));
    let last = ranked - 1;
    let median = last / 2;
    let mut quantiles: Vec<f64> = if count == 1 {
        vec![1.0]
    } else {
        (0..count).map(|k| k as f64 / (count - 1) as f64).collect()
    };
    if count >= 2 {
        // The quantile nearest the median, k/(count−1) with k the lower
        // middle: exactly, not by floating-point distances.
        quantiles[(count - 1) / 2] = 0.5;
    }
    let rank = |q: f64| {
        if q == 0.5 {
            median
        } else {
            (q * last as f64).round() as usize
        }
    };
    let role = |q: f64| {
        if q == 0.5 {
            "median".to_string()
        } else if q == 1.0 {
            "worst".to_string()
        } else if q == 0.0 {
            "best".to_string()
        } else {
            format!("q{:02.0}", 100.0 * q)
        }
    };
    let mut order: Vec<f64> = quantiles.clone();
    order.sort_by_key(|&q| {
        if q == 0.5 {
            (0, 0)
        } else if q == 1.0 {
            (1, 0)
        } else {
            (2, (q * 1e6) as i64)
        }
    });
    let mut out: Vec<(String, usize)> = Vec::new();
    for q in order {
        let r = rank(q);
        if !out.iter().any(|(_, s)| *s == r) {
            out.push((role(q), r));
        }
    }
    out
}

/// Settings of the figures.
#[derive(Clone, Debug)]
pub struct FigureOptions {
    /// How many walks to draw.
    pub count: usize,
    /// The folder they go into (made if missing).
    pub dir: PathBuf,
}

/// Why a figure's folder or list could not be written.
fn write_error(path: &Path, e: impl std::fmt::Display) -> DbError {
    DbError::Input(format!("{}: {e}", path.display()))
}

/// Draws the figures of `v`, a validation of `db` with `configurations`
/// and options `o`: the walks [`choose`] picks by the poulaine RMS of
/// [`figure_configuration`], each synthesised again as the validation
/// did and drawn below its capture into `fo.dir`, with `figures.json`.
/// A walk that cannot be drawn (its capture missing or changed) is named
/// in [`Figures::left_out`]; the error is a folder that cannot be written.
pub fn draw_figures(
    db: &Db,
    v: &Validation,
    configurations: &[Configuration],
    o: &ValidateOptions,
    fo: &FigureOptions,
) -> Result<Figures, DbError> {
    let Some(c) = figure_configuration(configurations) else {
        return Err(DbError::Input("no configuration to draw".into()));
    };
    let mut ranked: Vec<&WalkValidation> = v
        .walks
        .iter()
        .filter(|w| {
            w.method == c.method.name() && w.timing == c.timing.name() && w.prior == c.prior.name()
        })
        .collect();
    ranked.sort_by(|a, b| {
        a.poulaine_rms_mm
            .total_cmp(&b.poulaine_rms_mm)
            .then_with(|| a.walk.cmp(&b.walk))
    });
    let chosen = choose(ranked.len(), fo.count);
    std::fs::create_dir_all(&fo.dir).map_err(|e| write_error(&fo.dir, e))?;
    let walks = crate::synth::interpolate::load_walks(db, None)?;
    // The walks' measured angles, for a configuration with the posture
    // prior (the figure's walk is solved as the validation's was).
    let curves = if c.prior == crate::synth::prior::Prior::Database {
        crate::synth::prior::load_angle_curves(db, None, &walks)?
    } else {
        HashMap::new()
    };
    let m = db.manifest(db.current()?)?;
    let poulaines = read_table(db, &m, "poulaines")?;
    let samples =
        crate::model::samples_by_walk(&poulaines).map_err(|e| DbError::Input(e.to_string()))?;
    let trials: Vec<TrialRow> = crate::db::read_rows(db, &m)?;
    let trials: HashMap<&str, &TrialRow> = trials.iter().map(|t| (t.trial.as_str(), t)).collect();
    let species = crate::synth::species::Species::load("human")
        .map_err(|e| DbError::Input(format!("the human species: {e}")))?;
    let set = crate::markerset::MarkerSet::load(crate::markerset::AUTO)
        .unwrap_or_else(|_| crate::markerset::MarkerSet::plug_in_gait());
    let mut figures = Vec::new();
    let mut left_out = Vec::new();
    for (role, rank) in chosen {
        let wv = ranked[rank];
        let drawn = walks
            .iter()
            .position(|w| w.walk == wv.walk)
            .ok_or_else(|| format!("walk {} is not in the database", wv.walk))
            .and_then(|i| {
                let trial = trials.get(walks[i].trial.as_str()).ok_or_else(|| {
                    format!("its trial {} is not in the database", walks[i].trial)
                })?;
                draw_one(
                    &walks, i, c, o, &samples, &curves, trial, &species, &set, wv, &role, &fo.dir,
                )
            });
        match drawn {
            Ok(f) => figures.push(f),
            Err(reason) => left_out.push(LeftOut {
                walk: wv.walk.clone(),
                method: c.method.name(),
                reason: format!("no figure ({role}): {reason}"),
            }),
        }
    }
    let out = Figures {
        method: c.method.name(),
        timing: c.timing.name().to_string(),
        ranked: ranked.len(),
        figures,
        left_out,
    };
    let path = fo.dir.join("figures.json");
    let mut json = serde_json::to_string_pretty(&out).map_err(|e| write_error(&path, e))?;
    json.push('\n');
    crate::atomic::write_atomic(&path, json.as_bytes()).map_err(|e| write_error(&path, e))?;
    Ok(out)
}

/// The figure of `walks[i]`: its synthesis and its capture's cycle drawn
/// into `dir` as `<role>.gif` and `<role>.svg`; the error says why not.
#[allow(clippy::too_many_arguments)]
fn draw_one(
    walks: &[StoredWalk],
    i: usize,
    c: Configuration,
    o: &ValidateOptions,
    samples: &HashMap<String, Vec<[f64; 3]>>,
    curves: &HashMap<String, crate::synth::prior::AngleCurve>,
    trial: &TrialRow,
    species: &crate::synth::species::Species,
    set: &crate::markerset::MarkerSet,
    wv: &WalkValidation,
    role: &str,
    dir: &Path,
) -> Result<Figure, String> {
    let w = &walks[i];
    let s = synthesise_left_out(walks, i, c, o, samples, curves)?;
    let n = s.captured.len();
    let rate = trial.rate_hz;
    // Solved as the validation's angles were: with a synthetic walker's
    // own rest posture under --rest-from-truth.
    let truth = if o.rest_from_truth {
        crate::validate::walker_truth_cycle(Path::new(&trial.path), w, n)
    } else {
        None
    };
    let prior = s.prior.as_ref().filter(|_| truth.is_none());
    let (chain, walk) = solve_left_out(
        species,
        w,
        &s.interp,
        &s.plan,
        n,
        rate,
        truth.as_ref(),
        prior,
    );
    let drawn_rms =
        crate::validate::rms_distance(&s.plan.timed_loop(&s.interp.model, n), &s.captured);
    // The capture, as the database read it.
    let path = Path::new(&trial.path);
    let (mut capture, sha) = crate::capture::read_capture(path)
        .map_err(|e| format!("its capture cannot be read: {e}"))?;
    if sha != trial.sha256 {
        return Err(format!(
            "{} is not the capture the database was built from (its sha256 differs)",
            path.display()
        ));
    }
    crate::fill::file::fill_capture(
        &mut capture,
        &trial.path,
        &crate::fill::cascade::FillOptions::default(),
        false,
        Some(set),
    );
    let side = usize::from(w.side == "R");
    let cycle = sources::capture_cycle(&capture, path, set, Some((side, w.frames.0)))
        .map_err(|e| e.to_string())?;
    let captured = cycle.frames;
    if captured.centres.len() != n {
        return Err(format!(
            "its cycle has {} frames in the capture but {n} poulaine samples in the database",
            captured.centres.len()
        ));
    }
    let p1 = usize::try_from(w.frames.1[0] - w.frames.0).map_err(|e| e.to_string())?;
    let synthesised = beside(&WalkFrames::of(&chain, &walk, 0.0), &captured, p1, side);
    let file = path
        .file_name()
        .map_or_else(|| trial.path.clone(), |f| f.to_string_lossy().into_owned());
    let captured_title = format!("Captured {} ({role})", w.walk);
    let synth_title = format!("Synthesised, poulaine RMS {drawn_rms:.1} mm");
    let animation = format!("{role}.gif");
    let strobe = format!("{role}.svg");
    gif::draw_gif_rows(
        &[
            gif::Row {
                frames: &captured,
                title: &captured_title,
            },
            gif::Row {
                frames: &synthesised,
                title: &synth_title,
            },
        ],
        &dir.join(&animation),
    )
    .map_err(|e| e.to_string())?;
    let left_out_what = if o.leave_subject_out {
        "its subject"
    } else if o.keep_walk {
        "nothing (--keep-walk)"
    } else {
        "the walk"
    };
    let scatter = wv.scatter_rms_mm.map_or(String::new(), |s| {
        format!("; its trial's cycles scatter {s:.1} mm")
    });
    crate::plot::walk::draw_strobe_rows(
        &[
            (
                &captured,
                &format!(
                    "{role}: walk {} captured ({}, {} leg, frames {}-{}){scatter}",
                    w.walk,
                    file,
                    ["left", "right"][side],
                    cycle.file_frames.0,
                    cycle.file_frames.1
                ),
            ),
            (
                &synthesised,
                &format!(
                    "synthesised with {left_out_what} left out ({}, {} timing): poulaine RMS {drawn_rms:.1} mm",
                    c.method.name(),
                    c.timing.name()
                ),
            ),
        ],
        crate::plot::walk::strobe_step(n),
        &dir.join(&strobe),
    )
    .map_err(|e| e.to_string())?;
    Ok(Figure {
        role: role.to_string(),
        walk: w.walk.clone(),
        trial: w.trial.clone(),
        side: w.side.clone(),
        capture: trial.path.clone(),
        capture_frames: (
            i64::from(cycle.file_frames.0),
            i64::from(cycle.file_frames.1),
        ),
        method: c.method.name(),
        timing: c.timing.name().to_string(),
        poulaine_rms_mm: wv.poulaine_rms_mm,
        drawn_poulaine_rms_mm: drawn_rms,
        scatter_rms_mm: wv.scatter_rms_mm,
        animation,
        strobe,
    })
}

/// The synthesis `synth` (one cycle in F from P1, the walk's leg the
/// chain's left) put where the capture `captured` walks: its frames turned
/// so that frame i is the capture's frame i (P1 is the capture's frame
/// `p1`), mirrored for a right leg's walk (`side` 1) so that each leg is
/// drawn as the capture's same leg, and carried forward at the capture's
/// mean speed over the cycle from its pelvis's first place, so that the
/// two compare as the poulaine error does: the legs about the pelvis.
pub fn beside(synth: &WalkFrames, captured: &WalkFrames, p1: usize, side: usize) -> WalkFrames {
    let n = synth.centres.len().min(captured.centres.len());
    if n == 0 {
        return synth.clone();
    }
    let pelvis: Vec<[f64; 3]> = captured.centres.iter().map(|f| f[0]).collect();
    let start = pelvis.iter().find(|p| p.iter().all(|v| v.is_finite()));
    let (x0, y0) = start.map_or((0.0, 0.0), |p| (p[0], p[1]));
    let finite: Vec<(usize, f64)> = pelvis
        .iter()
        .enumerate()
        .filter(|(_, p)| p[0].is_finite())
        .map(|(i, p)| (i, p[0]))
        .collect();
    let per_frame = match (finite.first(), finite.last()) {
        (Some(a), Some(b)) if b.0 > a.0 => (b.1 - a.1) / (b.0 - a.0) as f64,
        _ => 0.0,
    };
    let mirror = |p: [f64; 3]| [p[0], -p[1], p[2]];
    let mut centres = Vec::with_capacity(n);
    let mut stance = Vec::with_capacity(n);
    for i in 0..n {
        let j = (i + n - p1 % n) % n;
        let mut f = synth.centres[j];
        let mut s = synth.stance.get(j).copied().unwrap_or([false; 2]);
        if side == 1 {
            let mut g = f;
            g[0] = mirror(f[0]);
            for k in 0..3 {
                g[leg(0)[k]] = mirror(f[leg(1)[k]]);
                g[leg(1)[k]] = mirror(f[leg(0)[k]]);
            }
            f = g;
            s = [s[1], s[0]];
        }
        let dx = x0 + per_frame * i as f64;
        for p in f.iter_mut() {
            p[0] += dx;
            p[1] += y0;
        }
        centres.push(f);
        stance.push(s);
    }
    WalkFrames {
        rate: synth.rate,
        centres,
        stance,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_figures_are_the_median_and_the_worst_and_more_spread_over_the_quantiles() {
        let roles = |ranked, count| choose(ranked, count);
        assert_eq!(
            roles(10, 2),
            [("median".to_string(), 4), ("worst".to_string(), 9)]
        );
        assert_eq!(roles(10, 1), [("worst".to_string(), 9)]);
        assert_eq!(
            roles(11, 3),
            [
                ("median".to_string(), 5),
                ("worst".to_string(), 10),
                ("best".to_string(), 0)
            ]
        );
        // Five: the quartiles too.
        let five: Vec<usize> = roles(9, 5).into_iter().map(|r| r.1).collect();
        assert_eq!(five, [4, 8, 0, 2, 6]);
        // Four: 0, 1/3 → the median, 2/3, 1.
        let four = roles(10, 4);
        assert_eq!(four[0], ("median".to_string(), 4));
        assert_eq!(four[3], ("q67".to_string(), 6));
        // Fewer walks than figures: each walk once.
        assert_eq!(roles(1, 2), [("median".to_string(), 0)]);
        assert_eq!(roles(2, 5).len(), 2);
        assert!(roles(0, 2).is_empty() && roles(5, 0).is_empty());
        assert_eq!(roles(3, usize::MAX).len(), 3);
    }

    #[test]
    fn the_synthesis_is_turned_to_the_captures_frames_and_mirrored_for_a_right_leg() {
        // A synthesis of 4 frames whose left ankle's x is the frame index.
        let frame = |i: usize| {
            let mut f = [[0.0; 3]; 7];
            f[leg(0)[2]] = [i as f64, 90.0, -900.0];
            f[leg(1)[2]] = [-(i as f64), -90.0, -900.0];
            f
        };
        let synth = WalkFrames {
            rate: 100.0,
            centres: (0..4).map(frame).collect(),
            stance: vec![[true, false], [true, false], [false, true], [false, true]],
        };
        // The capture's pelvis moves 10 mm a frame from x = 5.
        let captured = WalkFrames {
            rate: 100.0,
            centres: (0..4)
                .map(|i| {
                    let mut f = [[0.0; 3]; 7];
                    f[0] = [5.0 + 10.0 * i as f64, 2.0, 0.0];
                    f
                })
                .collect(),
            stance: vec![[false; 2]; 4],
        };
        // P1 at the capture's frame 1: the synthesis's frame 0 shows there.
        let b = beside(&synth, &captured, 1, 0);
        let xs: Vec<f64> = b.centres.iter().map(|f| f[leg(0)[2]][0]).collect();
        assert_eq!(xs, [3.0 + 5.0, 0.0 + 15.0, 1.0 + 25.0, 2.0 + 35.0]);
        assert_eq!(b.centres[2][0], [25.0, 2.0, 0.0]);
        assert_eq!(b.stance[1], [true, false]);
        // A right leg's walk: the chain's left is drawn as the right, in
        // y mirrored.
        let r = beside(&synth, &captured, 1, 1);
        assert_eq!(r.centres[1][leg(1)[2]], [15.0, -88.0, -900.0]);
        assert_eq!(r.centres[1][leg(0)[2]], [15.0, 92.0, -900.0]);
        assert_eq!(r.stance[1], [false, true]);
    }
}
