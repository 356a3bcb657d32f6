//! `walk.gif`: one cycle of a walk as an animation that loops forever. The
//! lower-limb chain (pelvis, thighs, shanks) and each ankle's poulaine (its
//! path about the pelvis centre over the cycle, carried along with the
//! pelvis, the ankle running on it), sagittal (x–z) and frontal (y–z, seen
//! from the front) views side by side at one scale, the ground with a tick
//! every 100 mm and the direction of travel drawn, each frame's time and
//! each leg's phase (stance or swing) written on it.
//!
//! **How it is encoded.** Each frame is drawn by plotters onto an RGB
//! bitmap (the ground, the captions and the scale drawn once and copied),
//! mapped to one fixed global palette (white and, per colour drawn, 32
//! blends of it with white: what anti-aliasing and fading make), and
//! written with the `gif` crate, each frame after the first as the
//! rectangle that changed (disposal "keep"). Plotters' own GIF backend
//! quantises every frame with NeuQuant: [`encode_with_plotters`] does the
//! same drawing that way, for `poulaine bench walk-gif` to compare
//! (docs/performance.md).

use std::borrow::Cow;
use std::io::Write;
use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{GROUND, SIDES, WalkFrames};
use crate::plot::{DrawError, PlotError};
use crate::synth::centres::leg;

/// The animation's size, pixels.
pub const SIZE: (u32, u32) = (800, 400);
/// The band above the panels: the title, then the frame's time and phases.
const TOP_PX: f64 = 52.0;
/// The band below the panels: the views' captions and the scale.
const BOTTOM_PX: f64 = 30.0;
/// Left and right margins, pixels.
const SIDE_PX: f64 = 12.0;
/// Between the two panels, pixels.
const GAP_PX: f64 = 24.0;
/// The frontal panel's least width, pixels: room for its captions.
const MIN_FRONTAL_PX: f64 = 150.0;
/// The ankles' dots, left and right: darker than the legs, so that a
/// reader (or a test) tells them from the limbs.
pub const ANKLE_DOTS: [RGBColor; 2] = [RGBColor(8, 48, 107), RGBColor(103, 0, 13)];
/// The captions, ticks and scale.
const GREY: RGBColor = RGBColor(110, 110, 110);
/// Every colour drawn besides white: the palette holds each with its
/// blends towards white.
const INKS: [RGBColor; 7] = [
    BLACK,
    SIDES[0],
    SIDES[1],
    ANKLE_DOTS[0],
    ANKLE_DOTS[1],
    GROUND,
    GREY,
];
/// Blends of each ink with white in the palette (the ink itself included).
const LEVELS: usize = 32;
/// The palette entry no colour maps to: the pixels a frame leaves as the
/// previous one showed them.
const TRANSPARENT: u8 = 255;
const _: () = assert!(INKS.len() * LEVELS < TRANSPARENT as usize);

/// Where the animation puts a millimetre: one scale for both panels and
/// both axes.
#[derive(Clone, Debug)]
pub struct Geometry {
    /// The smallest x, y and z framed, mm.
    pub lo: [f64; 3],
    /// The largest x, y and z framed, mm.
    pub hi: [f64; 3],
    /// Pixels per millimetre, along every axis of both panels.
    pub px_per_mm: f64,
    /// The pixel column of `lo` in each panel: x in the sagittal (0), y in
    /// the frontal (1).
    pub left: [f64; 2],
    /// The pixel row of `hi[2]`.
    pub top: f64,
    /// The ground's height, mm (the lowest ankle centre of the cycle).
    pub ground: f64,
    /// Each panel's first pixel column and width (the frontal panel may be
    /// wider than its points, which it centres).
    pub panels: [(f64, f64); 2],
}

impl Geometry {
    /// The frame of `frames`: every joint centre and both poulaines as the
    /// pelvis carries them, with room above for the direction of travel,
    /// at the largest scale that fits both panels in [`SIZE`]. None when
    /// no point is finite.
    pub fn of(frames: &WalkFrames) -> Option<Geometry> {
        Geometry::of_all(&[frames])
    }

    /// [`Geometry::of`] over several walks at once: one frame, one scale
    /// and one ground (the lowest) for all of them, so that walks drawn
    /// one above the other with it compare point for point.
    pub fn of_all(walks: &[&WalkFrames]) -> Option<Geometry> {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        let mut take = |p: [f64; 3]| {
            if p.iter().all(|v| v.is_finite()) {
                for k in 0..3 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
        };
        for frames in walks {
            for f in &frames.centres {
                f.iter().for_each(|p| take(*p));
            }
            // The poulaines carried by the pelvis: pelvis range + loop range.
            let (plo, phi) = bounds(frames.centres.iter().map(|f| f[0]));
            for side in 0..2 {
                let (rlo, rhi) = bounds(poulaine(frames, side).into_iter());
                take(add(plo, rlo));
                take(add(phi, rhi));
            }
        }
        if !lo.iter().chain(&hi).all(|v| v.is_finite()) {
            return None;
        }
        let ground = walks
            .iter()
            .map(|f| f.ground())
            .fold(f64::INFINITY, f64::min);
        let ground = if ground.is_finite() { ground } else { lo[2] };
        let height = (hi[2] - ground).max(1.0);
        let pad = 0.05 * height;
        lo[2] = ground - pad;
        hi[2] += 3.0 * pad;
        for k in 0..2 {
            lo[k] -= pad;
            hi[k] += pad;
        }
        let (w, h) = (f64::from(SIZE.0), f64::from(SIZE.1));
        let avail_h = h - TOP_PX - BOTTOM_PX;
        let avail_w = w - 2.0 * SIDE_PX - GAP_PX;
        let (xr, yr) = (hi[0] - lo[0], hi[1] - lo[1]);
        // The frontal panel is at least wide enough for its captions.
        let px_per_mm = (avail_h / (hi[2] - lo[2]))
            .min(avail_w / (xr + yr))
            .min((avail_w - MIN_FRONTAL_PX) / xr);
        let frontal = (px_per_mm * yr).max(MIN_FRONTAL_PX);
        let extra = avail_w - px_per_mm * xr - frontal;
        let left0 = SIDE_PX + extra / 2.0;
        let start1 = left0 + px_per_mm * xr + GAP_PX;
        let left = [left0, start1 + (frontal - px_per_mm * yr) / 2.0];
        let top = TOP_PX + (avail_h - px_per_mm * (hi[2] - lo[2]));
        Some(Geometry {
            lo,
            hi,
            px_per_mm,
            left,
            top,
            ground,
            panels: [(left0, px_per_mm * xr), (start1, frontal)],
        })
    }

    /// The pixel of point `p` (mm) in panel `panel` (0 sagittal, 1
    /// frontal), unrounded.
    pub fn at(&self, panel: usize, p: &[f64; 3]) -> (f64, f64) {
        (
            self.left[panel] + (p[panel] - self.lo[panel]) * self.px_per_mm,
            self.top + (self.hi[2] - p[2]) * self.px_per_mm,
        )
    }

    /// [`Geometry::at`] rounded to a pixel.
    fn px(&self, panel: usize, p: &[f64; 3]) -> (i32, i32) {
        let (x, y) = self.at(panel, p);
        (x.round() as i32, y.round() as i32)
    }

    /// The pixel columns a panel spans.
    fn span(&self, panel: usize) -> (i32, i32) {
        let (a, w) = self.panels[panel];
        (a.round() as i32, (a + w).round() as i32)
    }
}

/// The smallest and largest coordinates of the finite points of `points`.
fn bounds(points: impl Iterator<Item = [f64; 3]>) -> ([f64; 3], [f64; 3]) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points.filter(|p| p.iter().all(|v| v.is_finite())) {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo, hi)
}

/// `a + b`, per coordinate.
fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// Leg `side`'s poulaine over the cycle: its ankle centre less the pelvis
/// centre, per frame (NaN where either is missing).
fn poulaine(frames: &WalkFrames, side: usize) -> Vec<[f64; 3]> {
    let ankle = leg(side)[2];
    frames
        .centres
        .iter()
        .map(|f| {
            let (a, p) = (f[ankle], f[0]);
            [a[0] - p[0], a[1] - p[1], a[2] - p[2]]
        })
        .collect()
}

/// How an animation of a walk at some frame rate plays: which frames it
/// keeps and how long each shows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Playback {
    /// Every how many frames of the walk one is kept (1: all of them).
    pub every: usize,
    /// How long each kept frame shows, hundredths of a second.
    pub delay_cs: u16,
    /// The playback speed this makes (1: real time).
    pub speed: f64,
}

/// The shortest frame delay browsers honour, hundredths of a second: they
/// show shorter ones for 1/10 s.
pub const MIN_DELAY_CS: u16 = 2;

/// How a walk at `rate` Hz plays in real time: above 50 Hz every k-th
/// frame is kept, k the smallest for which k frames last a whole number
/// of hundredths of a second (within 1 %), at least [`MIN_DELAY_CS`]
/// (100 Hz: every 2nd frame, 2/100 s; 120 Hz: every 6th, 5/100 s; 150 Hz:
/// every 3rd, 2/100 s; 59.94 Hz: every 3rd, 5/100 s at 1.001×). A rate no
/// k fits before the delay passes 10/100 s (47 Hz) keeps every k-th
/// frame with k frames lasting at least 2/100 s, the delay rounded, and
/// plays at the speed that makes (said on the animation).
pub fn playback(rate: f64) -> Playback {
    let rate = if rate.is_finite() && rate > 0.0 {
        rate
    } else {
        100.0
    };
    let min = f64::from(MIN_DELAY_CS);
    for every in 1..=1000usize {
        let real = 100.0 * every as f64 / rate;
        if real > 10.5 {
            break;
        }
        let cs = real.round();
        if cs >= min && (real - cs).abs() <= 0.01 * real {
            return Playback {
                every,
                delay_cs: cs as u16,
                speed: real / cs,
            };
        }
    }
    let every = ((min * rate / 100.0).ceil() as usize).max(1);
    let real = 100.0 * every as f64 / rate;
    let cs = real.round().clamp(min, f64::from(u16::MAX));
    Playback {
        every,
        delay_cs: cs as u16,
        speed: real / cs,
    }
}

/// What was drawn: for the bench and the tests.
#[derive(Clone, Debug)]
pub struct GifStats {
    /// Frames written: the cycle's, every [`Playback::every`]-th kept.
    pub frames: usize,
    /// Frames of the cycle drawn from (before thinning).
    pub cycle_frames: usize,
    /// Every how many of the cycle's frames one was written.
    pub every: usize,
    /// Width and height, pixels.
    pub size: (u32, u32),
    /// Bytes of the file.
    pub bytes: u64,
    /// Each frame's delay, hundredths of a second.
    pub delay_cs: u16,
}

/// Draws the animation of `frames` into `path` (a GIF, whatever its
/// name), titled `title`, through a temporary file renamed into place
/// (removed on failure). The error names `path`.
pub fn draw_gif(frames: &WalkFrames, title: &str, path: &Path) -> Result<GifStats, PlotError> {
    draw_gif_rows(&[Row { frames, title }], path)
}

/// [`draw_gif`] of several walks, one row each from the top, at one
/// scale and in step (frame i of every walk at once): a capture above
/// its synthesis. [`SIZE`] a row.
pub fn draw_gif_rows(rows: &[Row<'_>], path: &Path) -> Result<GifStats, PlotError> {
    let tmp = crate::atomic::temporary_path(path);
    let draw_error = |cause: DrawError| PlotError::Draw {
        path: path.display().to_string(),
        cause,
    };
    let result = (|| {
        let file = std::fs::File::create(&tmp)
            .map_err(|e| draw_error(DrawError(format!("cannot create the file: {e}"))))?;
        let mut out = std::io::BufWriter::new(file);
        let mut stats = encode_gif(rows, &mut out).map_err(|e| match e {
            EncodeError::Nothing(what) => PlotError::nothing(path, what),
            EncodeError::Draw(d) => draw_error(d),
        })?;
        let file = out
            .into_inner()
            .map_err(|e| draw_error(DrawError(format!("cannot write the file: {e}"))))?;
        file.sync_all()
            .map_err(|e| draw_error(DrawError(format!("cannot write the file: {e}"))))?;
        stats.bytes = file
            .metadata()
            .map_err(|e| draw_error(DrawError(format!("cannot stat the file: {e}"))))?
            .len();
        std::fs::rename(&tmp, path).map_err(|io| PlotError::Rename {
            path: path.display().to_string(),
            io,
        })?;
        Ok(stats)
    })();
    if result.is_err() {
        std::fs::remove_file(&tmp).ok();
    }
    result
}

/// Why an animation could not be encoded (the caller names the file).
#[derive(Debug)]
enum EncodeError {
    /// Nothing to draw.
    Nothing(&'static str),
    /// Drawing or writing failed.
    Draw(DrawError),
}

impl From<DrawError> for EncodeError {
    fn from(e: DrawError) -> EncodeError {
        EncodeError::Draw(e)
    }
}

impl From<gif::EncodingError> for EncodeError {
    fn from(e: gif::EncodingError) -> EncodeError {
        EncodeError::Draw(DrawError(format!("GIF encoding: {e}")))
    }
}

/// One walk of an animation, drawn in its row: its frames and its title.
#[derive(Clone, Copy, Debug)]
pub struct Row<'a> {
    /// The walk.
    pub frames: &'a WalkFrames,
    /// What the row's first line says before the cycle's duration (the
    /// walk's name, its error).
    pub title: &'a str,
}

/// The scene of one animation: what every frame shares, a row per walk.
struct Scene<'a> {
    rows: Vec<RowScene<'a>>,
    playback: Playback,
    /// The frames of the longest walk.
    frames: usize,
}

/// One row of a [`Scene`].
struct RowScene<'a> {
    frames: &'a WalkFrames,
    title: &'a str,
    g: Geometry,
    loops: [Vec<[f64; 3]>; 2],
    /// How it plays, for the title ("", or which frames and at what speed).
    speed_note: String,
    /// The row's first pixel row.
    dy: i32,
}

/// "2nd", "3rd", "4th", …
fn ordinal(k: usize) -> String {
    let suffix = match (k % 10, k % 100) {
        (1, 11) | (2, 12) | (3, 13) => "th",
        (1, _) => "st",
        (2, _) => "nd",
        (3, _) => "rd",
        _ => "th",
    };
    format!("{k}{suffix}")
}

impl<'a> Scene<'a> {
    /// The scene of `rows`, one above the other at one scale; played at
    /// the first walk's rate (the walks of one animation share it).
    fn new(rows: &[Row<'a>]) -> Result<Scene<'a>, EncodeError> {
        let first = rows
            .first()
            .ok_or(EncodeError::Nothing("no walk to draw"))?;
        if rows.iter().any(|r| r.frames.centres.is_empty()) {
            return Err(EncodeError::Nothing("a walk without frames"));
        }
        let walks: Vec<&WalkFrames> = rows.iter().map(|r| r.frames).collect();
        let g = Geometry::of_all(&walks).ok_or(EncodeError::Nothing("a walk without a point"))?;
        let playback = playback(first.frames.rate);
        let speed_note = match (playback.every, (playback.speed - 1.0).abs() > 0.01) {
            (1, false) => String::new(),
            (k, false) => format!(", every {} frame shown (real time)", ordinal(k)),
            (1, true) => format!(", played at {:.2}× speed", playback.speed),
            (k, true) => format!(
                ", every {} frame shown, played at {:.2}× speed",
                ordinal(k),
                playback.speed
            ),
        };
        let rows = rows
            .iter()
            .enumerate()
            .map(|(k, r)| {
                let dy = (k as u32 * SIZE.1) as i32;
                let ground = r.frames.ground();
                let mut g = g.clone();
                g.top += f64::from(dy);
                if ground.is_finite() {
                    g.ground = ground;
                }
                RowScene {
                    frames: r.frames,
                    title: r.title,
                    g,
                    loops: [poulaine(r.frames, 0), poulaine(r.frames, 1)],
                    speed_note: speed_note.clone(),
                    dy,
                }
            })
            .collect();
        Ok(Scene {
            frames: walks.iter().map(|w| w.centres.len()).max().unwrap_or(0),
            rows,
            playback,
        })
    }

    /// The animation's size, pixels: [`SIZE`] a row.
    fn size(&self) -> (u32, u32) {
        (SIZE.0, SIZE.1 * self.rows.len() as u32)
    }

    /// The frames of the cycle the animation shows.
    fn kept(&self) -> impl Iterator<Item = usize> {
        (0..self.frames).step_by(self.playback.every.max(1))
    }

    /// Every row's background.
    fn background<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawError> {
        root.fill(&WHITE)?;
        self.rows.iter().try_for_each(|r| r.background(root))
    }

    /// Every row's pose at the cycle's frame `i` (a shorter walk shows its
    /// last).
    fn pose<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        i: usize,
    ) -> Result<(), DrawError> {
        self.rows
            .iter()
            .try_for_each(|r| r.pose(root, i.min(r.frames.centres.len() - 1)))
    }
}

impl RowScene<'_> {
    /// What every frame shows: the title, the ground with its ticks, the
    /// direction of travel, the captions and the scale.
    fn background<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), DrawError> {
        let g = &self.g;
        let f = self.frames;
        let text = |size: u32| ("sans-serif", size).into_font();
        root.draw(&Text::new(
            format!(
                "{}: one cycle, {:.2} s at {:.0} Hz{}",
                self.title,
                f.centres.len() as f64 / f.rate,
                f.rate,
                self.speed_note
            ),
            (SIDE_PX as i32, 8 + self.dy),
            text(14),
        ))?;
        root.draw(&Text::new(
            "left blue, right red, stance leg thick",
            (SIDE_PX as i32 + 500, 31 + self.dy),
            ("sans-serif", 13).into_font().color(&GREY),
        ))?;
        let ground_px = g.px(0, &[0.0, 0.0, g.ground]).1;
        for panel in 0..2 {
            let (a, b) = g.span(panel);
            root.draw(&PathElement::new(
                vec![(a, ground_px), (b, ground_px)],
                GROUND.stroke_width(2),
            ))?;
        }
        // A tick every 100 mm of the lab along the sagittal ground: the
        // walk passes them.
        let first = (g.lo[0] / 100.0).ceil() as i64;
        let last = (g.hi[0] / 100.0).floor() as i64;
        for k in first..=last {
            let x = g.px(0, &[100.0 * k as f64, 0.0, g.ground]).0;
            let len = if k % 5 == 0 { 8 } else { 4 };
            root.draw(&PathElement::new(
                vec![(x, ground_px), (x, ground_px + len)],
                GROUND.stroke_width(1),
            ))?;
        }
        // The direction of travel, near the top of the sagittal panel.
        let (a, _) = g.span(0);
        let y = (g.top + 10.0) as i32;
        let (x0, x1) = (a + 6, a + 66);
        root.draw(&PathElement::new(
            vec![(x0, y), (x1, y)],
            BLACK.stroke_width(2),
        ))?;
        root.draw(&PathElement::new(
            vec![(x1 - 7, y - 5), (x1, y), (x1 - 7, y + 5)],
            BLACK.stroke_width(2),
        ))?;
        root.draw(&Text::new("direction of travel", (x1 + 6, y - 7), text(13)))?;
        // Frontal: travel towards the viewer (a dot in a circle).
        let (a, _) = g.span(1);
        root.draw(&Circle::new((a + 10, y), 6, BLACK.stroke_width(1)))?;
        root.draw(&Circle::new((a + 10, y), 2, BLACK.filled()))?;
        root.draw(&Text::new("travel: towards you", (a + 22, y - 7), text(13)))?;
        // The captions and the scale, below the ground.
        let below = (f64::from(SIZE.1) - BOTTOM_PX + 8.0) as i32 + self.dy;
        let (a0, b0) = g.span(0);
        root.draw(&Text::new(
            "sagittal view (x forward, z up)",
            (a0, below),
            ("sans-serif", 12).into_font().color(&GREY),
        ))?;
        let (a1, _) = g.span(1);
        root.draw(&Text::new(
            "frontal view, from ahead",
            (a1, below),
            ("sans-serif", 12).into_font().color(&GREY),
        ))?;
        // The scale: the longest round length within 30 % of the panel,
        // clear of its caption.
        let mm = [1000.0, 500.0, 200.0, 100.0, 50.0]
            .into_iter()
            .find(|mm| mm * g.px_per_mm <= 0.3 * f64::from(b0 - a0))
            .unwrap_or(50.0);
        let bar = (mm * g.px_per_mm).round() as i32;
        let (bx1, by) = (b0, below + 7);
        root.draw(&PathElement::new(
            vec![
                (bx1 - bar, by - 4),
                (bx1 - bar, by),
                (bx1, by),
                (bx1, by - 4),
            ],
            GREY.stroke_width(1),
        ))?;
        root.draw(&Text::new(
            format!("{mm:.0} mm"),
            (bx1 - bar - 56, by - 8),
            ("sans-serif", 12).into_font().color(&GREY),
        ))?;
        Ok(())
    }

    /// What frame `i` adds: its time and phases, the poulaines carried by
    /// the pelvis, the chain.
    fn pose<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        i: usize,
    ) -> Result<(), DrawError> {
        let f = self.frames;
        let g = &self.g;
        let c = &f.centres[i];
        let stance = f.stance.get(i).copied().unwrap_or([false; 2]);
        let y = 30 + self.dy;
        root.draw(&Text::new(
            format!(
                "t = {:.2} s (frame {} of {})",
                i as f64 / f.rate,
                i + 1,
                f.centres.len()
            ),
            (SIDE_PX as i32, y),
            ("sans-serif", 14).into_font(),
        ))?;
        for (side, name) in ["left", "right"].into_iter().enumerate() {
            let phase = if stance[side] { "stance" } else { "swing" };
            root.draw(&Text::new(
                format!("{name}: {phase}"),
                (SIDE_PX as i32 + 230 + 130 * side as i32, y),
                ("sans-serif", 14).into_font().color(&SIDES[side]),
            ))?;
        }
        let finite = |p: &[f64; 3]| p.iter().all(|v| v.is_finite());
        for panel in 0..2 {
            // The poulaines, about the pelvis where it is now.
            for (side, poulaine) in self.loops.iter().enumerate() {
                let pelvis = c[0];
                let mut run: Vec<(i32, i32)> = Vec::new();
                let mut runs = Vec::new();
                for r in poulaine.iter().chain(poulaine.first()) {
                    let p = add(pelvis, *r);
                    if finite(&p) {
                        run.push(g.px(panel, &p));
                    } else if !run.is_empty() {
                        runs.push(std::mem::take(&mut run));
                    }
                }
                runs.push(run);
                for run in runs.into_iter().filter(|r| r.len() > 1) {
                    root.draw(&PathElement::new(run, SIDES[side].mix(0.6).stroke_width(1)))?;
                }
            }
            // The pelvis, then the far leg (left, seen from the right in
            // the sagittal view) and the near one.
            let hips = [c[leg(0)[0]], c[leg(1)[0]]];
            if hips.iter().all(finite) {
                root.draw(&PathElement::new(
                    hips.iter().map(|p| g.px(panel, p)).collect::<Vec<_>>(),
                    BLACK.stroke_width(3),
                ))?;
            }
            for side in 0..2 {
                let joints = leg(side);
                let width = if stance[side] { 5 } else { 2 };
                for pair in joints.windows(2) {
                    let (a, b) = (&c[pair[0]], &c[pair[1]]);
                    if finite(a) && finite(b) {
                        root.draw(&PathElement::new(
                            vec![g.px(panel, a), g.px(panel, b)],
                            SIDES[side].stroke_width(width),
                        ))?;
                    }
                }
                for &j in &joints[..2] {
                    if finite(&c[j]) {
                        root.draw(&Circle::new(g.px(panel, &c[j]), 3, SIDES[side].filled()))?;
                    }
                }
            }
            if finite(&c[0]) {
                root.draw(&Circle::new(g.px(panel, &c[0]), 4, BLACK.filled()))?;
            }
            for side in 0..2 {
                let a = &c[leg(side)[2]];
                if finite(a) {
                    root.draw(&Circle::new(g.px(panel, a), 5, ANKLE_DOTS[side].filled()))?;
                }
            }
        }
        Ok(())
    }
}

/// The global palette (RGB triples) and, per colour at 5 bits a channel,
/// its nearest entry.
struct Palette {
    rgb: Vec<u8>,
    lut: Vec<u8>,
}

impl Palette {
    /// White, then each of [`INKS`] blended with white in [`LEVELS`] steps.
    fn get() -> &'static Palette {
        static PALETTE: std::sync::OnceLock<Palette> = std::sync::OnceLock::new();
        PALETTE.get_or_init(|| {
            let mut colours: Vec<[u8; 3]> = vec![[255, 255, 255]];
            for ink in INKS {
                let ink = [ink.0, ink.1, ink.2];
                for level in 1..=LEVELS {
                    let t = level as f64 / LEVELS as f64;
                    colours.push(ink.map(|v| (255.0 + (f64::from(v) - 255.0) * t).round() as u8));
                }
            }
            let lut = (0..1usize << 15)
                .map(|k| {
                    let centre =
                        [(k >> 10) & 31, (k >> 5) & 31, k & 31].map(|v| (v << 3 | 4) as i32);
                    nearest(&colours, centre)
                })
                .collect::<Vec<u8>>();
            // 256 entries, the last (transparent) white like the first.
            let mut rgb: Vec<u8> = colours.iter().flatten().copied().collect();
            rgb.resize(3 * 256, 255);
            let mut palette = Palette { rgb, lut };
            // The inks themselves map to themselves exactly.
            for (k, c) in colours
                .iter()
                .enumerate()
                .filter(|(k, _)| *k == 0 || *k % LEVELS == 0)
            {
                palette.lut[Palette::key(c[0], c[1], c[2])] = k as u8;
            }
            palette
        })
    }

    /// The LUT's index of a colour.
    fn key(r: u8, g: u8, b: u8) -> usize {
        (usize::from(r >> 3) << 10) | (usize::from(g >> 3) << 5) | usize::from(b >> 3)
    }

    /// The palette entries of an RGB buffer, into `out`.
    fn index(&self, rgb: &[u8], out: &mut [u8]) {
        for (o, p) in out.iter_mut().zip(rgb.chunks_exact(3)) {
            *o = self.lut[Palette::key(p[0], p[1], p[2])];
        }
    }
}

/// The entry of `colours` nearest to `c` (squared RGB distance).
fn nearest(colours: &[[u8; 3]], c: [i32; 3]) -> u8 {
    let d = |p: &[u8; 3]| -> i32 { (0..3).map(|k| (i32::from(p[k]) - c[k]).pow(2)).sum() };
    colours
        .iter()
        .enumerate()
        .min_by_key(|(_, p)| d(p))
        .map_or(0, |(k, _)| k as u8)
}

/// Encodes the animation of `rows` into `out`: the cycle's frames as
/// [`playback`] keeps them, looping forever.
fn encode_gif<W: Write>(rows: &[Row<'_>], out: W) -> Result<GifStats, EncodeError> {
    crate::plot::register_fonts();
    let scene = Scene::new(rows)?;
    let size = scene.size();
    let (w, h) = size;
    let palette = Palette::get();
    let mut background = vec![0u8; 3 * (w * h) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut background, size).into_drawing_area();
        scene.background(&root)?;
        root.present().map_err(DrawError::from)?;
    }
    let mut encoder = gif::Encoder::new(out, w as u16, h as u16, &palette.rgb)?;
    encoder.set_repeat(gif::Repeat::Infinite)?;
    let delay = scene.playback.delay_cs;
    let mut rgb = background.clone();
    let mut previous: Vec<u8> = Vec::new();
    let mut current = vec![0u8; (w * h) as usize];
    let mut written = 0;
    for i in scene.kept() {
        written += 1;
        rgb.copy_from_slice(&background);
        {
            let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
            scene.pose(&root, i)?;
            root.present().map_err(DrawError::from)?;
        }
        palette.index(&rgb, &mut current);
        let (left, top, fw, fh) = if previous.is_empty() {
            (0, 0, w as usize, h as usize)
        } else {
            changed(&previous, &current, w as usize)
        };
        // Within the rectangle, what did not change is transparent: the
        // frame below shows through, and the runs compress.
        let mut buffer = Vec::with_capacity(fw * fh);
        for row in top..top + fh {
            let start = row * w as usize + left;
            let now = &current[start..start + fw];
            if previous.is_empty() {
                buffer.extend_from_slice(now);
            } else {
                let before = &previous[start..start + fw];
                buffer.extend(
                    now.iter()
                        .zip(before)
                        .map(|(n, b)| if n == b { TRANSPARENT } else { *n }),
                );
            }
        }
        let frame = gif::Frame {
            delay,
            dispose: gif::DisposalMethod::Keep,
            transparent: (!previous.is_empty()).then_some(TRANSPARENT),
            left: left as u16,
            top: top as u16,
            width: fw as u16,
            height: fh as u16,
            buffer: Cow::Owned(buffer),
            ..gif::Frame::default()
        };
        encoder.write_frame(&frame)?;
        std::mem::swap(&mut previous, &mut current);
        if current.is_empty() {
            current = vec![0u8; (w * h) as usize];
        }
    }
    encoder
        .into_inner()
        .map_err(|e| DrawError(format!("cannot write the file: {e}")))?;
    Ok(GifStats {
        frames: written,
        cycle_frames: scene.frames,
        every: scene.playback.every,
        size,
        bytes: 0,
        delay_cs: delay,
    })
}

/// The rectangle (left, top, width, height) where `a` and `b` (rows of
/// `width` pixels) differ; one pixel at the origin when they do not.
fn changed(a: &[u8], b: &[u8], width: usize) -> (usize, usize, usize, usize) {
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
    for (y, (ra, rb)) in a.chunks_exact(width).zip(b.chunks_exact(width)).enumerate() {
        if ra == rb {
            continue;
        }
        let first = ra.iter().zip(rb).position(|(p, q)| p != q).unwrap_or(0);
        let last = width
            - 1
            - ra.iter()
                .rev()
                .zip(rb.iter().rev())
                .position(|(p, q)| p != q)
                .unwrap_or(0);
        x0 = x0.min(first);
        x1 = x1.max(last);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0 == usize::MAX {
        (0, 0, 1, 1)
    } else {
        (x0, y0, x1 - x0 + 1, y1 - y0 + 1)
    }
}

/// The same animation through plotters' own GIF backend (every frame drawn
/// whole and quantised by NeuQuant): for `poulaine bench walk-gif` to
/// compare with [`draw_gif`]. The error names `path`.
pub fn encode_with_plotters(
    frames: &WalkFrames,
    title: &str,
    path: &Path,
) -> Result<(), PlotError> {
    crate::plot::register_fonts();
    let draw_error = |cause: DrawError| PlotError::Draw {
        path: path.display().to_string(),
        cause,
    };
    let scene = Scene::new(&[Row { frames, title }]).map_err(|e| match e {
        EncodeError::Nothing(what) => PlotError::nothing(path, what),
        EncodeError::Draw(d) => draw_error(d),
    })?;
    let delay = scene.playback.delay_cs;
    let backend = BitMapBackend::gif(path, SIZE, 10 * u32::from(delay))
        .map_err(|e| draw_error(DrawError(e.to_string())))?;
    let root = backend.into_drawing_area();
    for i in scene.kept() {
        scene
            .background(&root)
            .and_then(|()| scene.pose(&root, i))
            .and_then(|()| Ok(root.present()?))
            .map_err(draw_error)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Four frames: the pelvis moving forward 100 mm a frame, the left
    /// ankle swinging forward 150 mm a frame and lifting 20 mm.
    fn walking() -> WalkFrames {
        let centres = (0..4)
            .map(|i| {
                let x = 100.0 * f64::from(i);
                let lx = -200.0 + 150.0 * f64::from(i);
                [
                    [x, 0.0, 0.0],
                    [x, 90.0, 0.0],
                    [(x + lx) / 2.0, 90.0, -450.0],
                    [lx, 90.0, -900.0 + 20.0 * f64::from(i)],
                    [x, -90.0, 0.0],
                    [x, -90.0, -450.0],
                    [x, -90.0, -900.0],
                ]
            })
            .collect();
        WalkFrames {
            rate: 50.0,
            centres,
            stance: vec![[false, true]; 4],
        }
    }

    /// Decodes `bytes`, each frame composited over the ones before: the
    /// frames' RGB and the delays; the size must be `size`.
    fn decode_sized(bytes: &[u8], size: (u32, u32)) -> (Vec<Vec<u8>>, Vec<u16>) {
        let mut options = ::gif::DecodeOptions::new();
        options.set_color_output(::gif::ColorOutput::RGBA);
        let mut d = options.read_info(bytes).unwrap();
        assert_eq!((u32::from(d.width()), u32::from(d.height())), size);
        let mut canvas = vec![0u8; 3 * (size.0 * size.1) as usize];
        let (mut frames, mut delays) = (Vec::new(), Vec::new());
        while let Some(f) = d.read_next_frame().unwrap() {
            let w = usize::from(f.width);
            for (k, px) in f.buffer.chunks_exact(4).enumerate() {
                if px[3] > 0 {
                    let (x, y) = (usize::from(f.left) + k % w, usize::from(f.top) + k / w);
                    let i = 3 * (y * size.0 as usize + x);
                    canvas[i..i + 3].copy_from_slice(&px[..3]);
                }
            }
            frames.push(canvas.clone());
            delays.push(f.delay);
        }
        (frames, delays)
    }

    /// [`decode_sized`] of one row.
    fn decode(bytes: &[u8]) -> (Vec<Vec<u8>>, Vec<u16>) {
        decode_sized(bytes, SIZE)
    }

    #[test]
    fn playback_keeps_real_time_with_delays_browsers_honour() {
        let p = |rate: f64| {
            let p = playback(rate);
            (p.every, p.delay_cs)
        };
        assert_eq!(p(100.0), (2, 2));
        assert_eq!(p(50.0), (1, 2));
        assert_eq!(p(25.0), (1, 4));
        assert_eq!(p(60.0), (3, 5));
        assert_eq!(p(120.0), (6, 5));
        assert_eq!(p(150.0), (3, 2));
        assert_eq!(p(200.0), (4, 2));
        assert_eq!(p(1000.0), (20, 2));
        for rate in [
            25.0, 50.0, 60.0, 100.0, 120.0, 150.0, 200.0, 240.0, 250.0, 1000.0,
        ] {
            let b = playback(rate);
            // k frames of the walk last exactly the delay: real time.
            let shown = f64::from(b.delay_cs) / 100.0;
            assert!(
                (b.every as f64 / rate - shown).abs() < 1e-12,
                "{rate}: {b:?}"
            );
            assert!(
                b.delay_cs >= MIN_DELAY_CS && b.speed == 1.0,
                "{rate}: {b:?}"
            );
        }
        // Within 1 %: a synthesis's 100.16 Hz, NTSC's 59.94 Hz.
        let b = playback(100.156);
        assert_eq!((b.every, b.delay_cs), (2, 2));
        assert!((b.speed - 1.0).abs() < 0.01, "{b:?}");
        let b = playback(59.94);
        assert_eq!((b.every, b.delay_cs), (3, 5));
        // No whole number fits: the nearest, and the speed said.
        let b = playback(47.0);
        assert!(
            b.delay_cs >= MIN_DELAY_CS && (b.speed - 1.0).abs() > 0.01,
            "{b:?}"
        );
        let played = f64::from(b.delay_cs) / 100.0 * b.speed;
        assert!((played - b.every as f64 / 47.0).abs() < 1e-12);
        assert_eq!(ordinal(2), "2nd");
        assert_eq!(ordinal(3), "3rd");
        assert_eq!(ordinal(11), "11th");
        assert_eq!(ordinal(21), "21st");
    }

    #[test]
    fn a_100_hz_walk_keeps_every_2nd_frame_and_rows_share_one_scale() {
        let mut top = walking();
        top.rate = 100.0;
        // The second walk: the first 100 mm further forward and its left
        // ankle 60 mm lower.
        let mut below = top.clone();
        for f in &mut below.centres {
            for p in f.iter_mut() {
                p[0] += 100.0;
            }
            f[3][2] -= 60.0;
        }
        let mut bytes = Vec::new();
        let rows = [
            Row {
                frames: &top,
                title: "captured",
            },
            Row {
                frames: &below,
                title: "synthesised",
            },
        ];
        let stats = encode_gif(&rows, &mut bytes).unwrap();
        assert_eq!((stats.frames, stats.cycle_frames, stats.every), (2, 4, 2));
        assert_eq!(stats.size, (SIZE.0, 2 * SIZE.1));
        let (decoded, delays) = decode_sized(&bytes, stats.size);
        assert_eq!(delays, [2, 2]);
        let g = Geometry::of_all(&[&top, &below]).unwrap();
        let dot = [ANKLE_DOTS[0].0, ANKLE_DOTS[0].1, ANKLE_DOTS[0].2];
        let w = stats.size.0 as usize;
        for (k, rgb) in decoded.iter().enumerate() {
            // Frames 0 and 2 of the cycle.
            let i = 2 * k;
            for (row, walk) in [&top, &below].into_iter().enumerate() {
                let (x, y) = g.px(0, &walk.centres[i][3]);
                let y = y + (row as u32 * SIZE.1) as i32;
                let at = 3 * (y as usize * w + x as usize);
                assert_eq!(rgb[at..at + 3], dot, "frame {i}, row {row} at {x},{y}");
            }
        }
        // One scale: the rows' dots 100 mm apart along x are 100 mm of
        // pixels apart, and 60 mm apart in z.
        let (a, b) = (g.at(0, &top.centres[0][3]), g.at(0, &below.centres[0][3]));
        assert!(((b.0 - a.0) - 100.0 * g.px_per_mm).abs() < 1e-9);
        assert!(((b.1 - a.1) - 60.0 * g.px_per_mm).abs() < 1e-9);
    }

    #[test]
    fn every_frame_is_encoded_and_the_ankle_is_drawn_where_the_data_put_it() {
        let frames = walking();
        let mut bytes = Vec::new();
        let stats = encode_gif(
            &[Row {
                frames: &frames,
                title: "test",
            }],
            &mut bytes,
        )
        .unwrap();
        assert_eq!(stats.frames, 4);
        let (decoded, delays) = decode(&bytes);
        assert_eq!(decoded.len(), 4);
        // 50 Hz: every frame, 2/100 s a frame, real time.
        assert_eq!(delays, [2, 2, 2, 2]);
        assert_eq!((stats.every, stats.cycle_frames), (1, 4));
        let g = Geometry::of(&frames).unwrap();
        let dot = [ANKLE_DOTS[0].0, ANKLE_DOTS[0].1, ANKLE_DOTS[0].2];
        for (i, rgb) in decoded.iter().enumerate() {
            // The pixel at the left ankle's place in the sagittal panel
            // has the dot's exact colour, and so have its neighbours.
            let (x, y) = g.px(0, &frames.centres[i][3]);
            for (dx, dy) in [(0, 0), (2, 0), (-2, 0), (0, 2), (0, -2)] {
                let k = 3 * ((y + dy) as usize * SIZE.0 as usize + (x + dx) as usize);
                assert_eq!(rgb[k..k + 3], dot, "frame {i} at {x},{y}");
            }
            if i > 0 {
                assert_ne!(rgb, &decoded[i - 1]);
            }
        }
        // One scale: a millimetre as long across as up, in both panels.
        let (a, b) = (g.at(0, &[0.0, 0.0, 0.0]), g.at(0, &[100.0, 0.0, 100.0]));
        assert!(((b.0 - a.0) - (a.1 - b.1)).abs() < 1e-9);
        let (c, d) = (g.at(1, &[0.0, 0.0, 0.0]), g.at(1, &[0.0, 100.0, 0.0]));
        assert!(((d.0 - c.0) - (b.0 - a.0)).abs() < 1e-9);
        // Both panels inside the image, side by side.
        assert!(g.span(0).1 < g.span(1).0 && g.span(1).1 <= SIZE.0 as i32);
        // Nothing to draw: said.
        let empty = WalkFrames {
            rate: 100.0,
            centres: vec![],
            stance: vec![],
        };
        let dir = std::env::temp_dir().join(format!("poulaine-gif-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("walk.gif");
        let e = draw_gif(&empty, "x", &path).unwrap_err();
        assert!(
            e.to_string().starts_with(&path.display().to_string()),
            "{e}"
        );
        assert!(!path.exists());
        let s = draw_gif(&frames, "test", &path).unwrap();
        assert_eq!(s.bytes, std::fs::metadata(&path).unwrap().len());
        assert!(
            std::fs::read(&path).unwrap() == bytes,
            "the file is the animation"
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}
