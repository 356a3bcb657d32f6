//! The walk seen walking: `walk.svg`, a strobe of one cycle (the
//! lower-limb chain every few frames, earlier poses fainter, each pose's
//! time and the legs in stance written at it, the ankles' traces), and
//! `walk.gif`, the cycle as an animation ([`gif`]); sagittal (x–z) and
//! frontal (y–z) views side by side at one scale, the ground and the
//! direction of travel drawn. Drawn from plain data ([`WalkFrames`]): of a
//! synthesis in memory ([`WalkFrames::of`]), or read back from a synthesis
//! folder or a capture ([`sources`]).

pub mod gif;
pub mod sources;

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{DrawError, PlotError};
use crate::synth::centres::{MARKERS, leg};

/// One cycle of a walk as the figure draws it: the joint centres per
/// frame and each leg's phase.
#[derive(Clone, Debug)]
pub struct WalkFrames {
    /// Frame rate, Hz.
    pub rate: f64,
    /// Per frame, the points of [`MARKERS`] (pelvis centre, then each
    /// leg's hip, knee and ankle centres, left leg first), mm, x forward,
    /// y left, z up.
    pub centres: Vec<[[f64; 3]; MARKERS.len()]>,
    /// Per frame, `[left, right]`: true when the leg is in stance.
    pub stance: Vec<[bool; 2]>,
}

impl WalkFrames {
    /// The first cycle of `walk` on the skeleton `model`, F advanced along
    /// x at `speed_mm_s` (as `motion.c3d`: the stance ankle then stays
    /// nearly in place, and a strobe's poses spread along the ground; 0
    /// keeps the pelvis in place and the ankles run their poulaines). The
    /// phases follow [`crate::synth::centres::stance`].
    pub fn of(
        model: &crate::synth::ik::Model,
        walk: &crate::synth::walk::Walk,
        speed_mm_s: f64,
    ) -> WalkFrames {
        let centres = crate::synth::centres::joint_centres(model, walk, speed_mm_s);
        let n = walk.frames_per_cycle.min(centres.points.len());
        WalkFrames {
            rate: walk.rate,
            centres: centres.points[..n]
                .iter()
                .map(|f| f.map(|p| [p.x, p.y, p.z]))
                .collect(),
            stance: crate::synth::centres::stance(walk)
                .into_iter()
                .take(n)
                .collect(),
        }
    }

    /// The height of the ground, mm: the lowest ankle centre of the cycle
    /// (the chain has no foot, so the ground is drawn where the ankles
    /// come lowest).
    pub fn ground(&self) -> f64 {
        self.centres
            .iter()
            .flat_map(|f| [f[leg(0)[2]][2], f[leg(1)[2]][2]])
            .fold(f64::INFINITY, f64::min)
    }
}

/// Pixels of the figure's title band, above the panels.
const TITLE_PX: u32 = 40;
/// Panel margin, pixels.
const MARGIN_PX: u32 = 10;
/// Room for the abscissa's labels, pixels.
const X_LABELS_PX: u32 = 40;
/// Room for the ordinate's labels, pixels.
const Y_LABELS_PX: u32 = 60;
/// The figure's height, pixels.
const HEIGHT_PX: u32 = 520;

/// The colours of the left and right legs.
const SIDES: [RGBColor; 2] = [RGBColor(31, 119, 180), RGBColor(214, 39, 40)];
/// The ground's colour.
const GROUND: RGBColor = RGBColor(120, 100, 80);

/// The strobe: poses every `every` frames, a row per walk (its title
/// first, "" for a lone walk's figure).
struct Strobe<'a> {
    rows: Vec<(&'a WalkFrames, &'a str)>,
    every: usize,
    layout: Layout,
}

/// Where each panel goes so that one millimetre has the same length
/// everywhere: the ranges of x, y and z (mm) and each panel's width.
#[derive(Clone, Debug)]
struct Layout {
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
    z: std::ops::Range<f64>,
    /// Pixel widths of the sagittal and the frontal panels.
    widths: [u32; 2],
}

impl Layout {
    /// The ranges framing `walks` with margins (room above for the
    /// direction of travel), and the panels' widths at one scale: one
    /// frame and one scale for all of them.
    fn of_all(walks: &[&WalkFrames]) -> Layout {
        let range = |k: usize| {
            let all = walks
                .iter()
                .flat_map(|f| f.centres.iter().flatten())
                .map(|p| p[k]);
            let lo = all.clone().fold(f64::INFINITY, f64::min);
            let hi = all.fold(f64::NEG_INFINITY, f64::max);
            if lo.is_finite() && hi.is_finite() {
                (lo, hi)
            } else {
                (0.0, 1.0)
            }
        };
        let (x, y, (_, z_hi)) = (range(0), range(1), range(2));
        let ground = walks
            .iter()
            .map(|f| f.ground())
            .fold(f64::INFINITY, f64::min);
        let ground = if ground.is_finite() { ground } else { 0.0 };
        let height = (z_hi - ground).max(1.0);
        let pad = 0.08 * height;
        let z = (ground - pad)..(z_hi + 3.0 * pad);
        let x = (x.0 - pad)..(x.1 + pad);
        let y = (y.0 - pad)..(y.1 + pad);
        let plot_h = f64::from(HEIGHT_PX - TITLE_PX - 2 * MARGIN_PX - X_LABELS_PX);
        let scale = plot_h / (z.end - z.start);
        let overhead = 2 * MARGIN_PX + Y_LABELS_PX;
        let width =
            |r: &std::ops::Range<f64>| (scale * (r.end - r.start)).round() as u32 + overhead;
        let widths = [width(&x), width(&y)];
        Layout { x, y, z, widths }
    }

    /// The figure's size, pixels.
    fn size(&self) -> (u32, u32) {
        (self.widths[0] + self.widths[1], HEIGHT_PX)
    }
}

/// How many poses a strobe of `frames` frames every `every` draws.
pub fn poses(frames: usize, every: usize) -> usize {
    frames.div_ceil(every.max(1))
}

/// Draws the strobe of `frames` (a pose every `every` frames, at least 1)
/// into `path` (SVG or PNG by extension); the error names the file.
pub fn draw_strobe(frames: &WalkFrames, every: usize, path: &Path) -> Result<(), PlotError> {
    draw_strobe_rows(&[(frames, "")], every, path)
}

/// [`draw_strobe`] of several walks, one row each from the top, each
/// titled by its `&str`, at one scale and with the same frames posed (a
/// capture above its synthesis).
pub fn draw_strobe_rows(
    rows: &[(&WalkFrames, &str)],
    every: usize,
    path: &Path,
) -> Result<(), PlotError> {
    if rows.is_empty() || rows.iter().any(|(f, _)| f.centres.is_empty()) {
        return Err(PlotError::nothing(path, "a walk without frames"));
    }
    let walks: Vec<&WalkFrames> = rows.iter().map(|r| r.0).collect();
    let layout = Layout::of_all(&walks);
    let (w, h) = layout.size();
    super::save(
        path,
        (w, h * rows.len() as u32),
        &Strobe {
            rows: rows.to_vec(),
            every: every.max(1),
            layout,
        },
    )
}

/// The number of frames between two poses of a synthesis's strobe: about
/// twelve poses a cycle.
pub fn strobe_step(frames_per_cycle: usize) -> usize {
    (frames_per_cycle / 12).max(1)
}

/// Draws a synthesis's walk figures into its folder `out`: `walk.svg`, the
/// strobe of its first cycle, and `walk.gif`, the cycle's animation, F
/// advanced at `speed_mm_s` as in `motion.c3d`, titled with the folder's
/// name. The error names the file.
pub fn draw_synthesis_walk(
    out: &Path,
    model: &crate::synth::ik::Model,
    walk: &crate::synth::walk::Walk,
    speed_mm_s: f64,
) -> Result<(), PlotError> {
    let frames = WalkFrames::of(model, walk, speed_mm_s);
    let name = out.file_name().map_or_else(
        || "synthesis".to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    draw_walk(&frames, &format!("Synthesis {name}"), out).map(|_| ())
}

/// Draws `walk.svg` (the strobe, about twelve poses a cycle) and
/// `walk.gif` (the animation, titled `title`) of `frames` into the folder
/// `out`. The error names the file.
pub fn draw_walk(frames: &WalkFrames, title: &str, out: &Path) -> Result<gif::GifStats, PlotError> {
    draw_strobe(
        frames,
        strobe_step(frames.centres.len()),
        &out.join("walk.svg"),
    )?;
    gif::draw_gif(frames, title, &out.join("walk.gif"))
}

impl super::Figure for Strobe<'_> {
    fn render<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        root.fill(&WHITE)?;
        let areas = root.split_evenly((self.rows.len(), 1));
        for (area, &(f, name)) in areas.iter().zip(&self.rows) {
            let (title, body) = area.split_vertically(TITLE_PX);
            let n = f.centres.len();
            let dt_ms = 1e3 * self.every as f64 / f.rate;
            let what = format!(
                "One cycle ({:.2} s): a pose every {} frames ({dt_ms:.0} ms), earlier poses fainter, its time above; left blue, right red, stance leg thick, its letter below the ground",
                n as f64 / f.rate,
                self.every
            );
            if name.is_empty() {
                title.draw(&Text::new(what, (MARGIN_PX as i32, 12), ("sans-serif", 15)))?;
            } else {
                title.draw(&Text::new(name, (MARGIN_PX as i32, 4), ("sans-serif", 15)))?;
                title.draw(&Text::new(what, (MARGIN_PX as i32, 22), ("sans-serif", 12)))?;
            }
            let (sagittal, frontal) = body.split_horizontally(self.layout.widths[0]);
            self.panel(
                &sagittal,
                f,
                0,
                "x (mm), direction of travel",
                "z (mm), sagittal view",
            )?;
            self.panel(&frontal, f, 1, "y (mm), left", "z (mm), frontal view")?;
        }
        Ok(())
    }
}

impl Strobe<'_> {
    /// One panel of the walk `f`: abscissa F's axis `axis` (0 x, 1 y)
    /// against z.
    fn panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        f: &WalkFrames,
        axis: usize,
        x_desc: &str,
        y_desc: &str,
    ) -> Result<(), DrawError> {
        let l = &self.layout;
        let h = if axis == 0 { l.x.clone() } else { l.y.clone() };
        let mut chart = ChartBuilder::on(area)
            .margin(MARGIN_PX)
            .x_label_area_size(X_LABELS_PX)
            .y_label_area_size(Y_LABELS_PX)
            .build_cartesian_2d(h.clone(), l.z.clone())?;
        chart
            .configure_mesh()
            .light_line_style(WHITE)
            .bold_line_style(BLACK.mix(0.08))
            // The frontal panel is narrow: fewer labels, or they overlap.
            .x_labels(if axis == 0 { 10 } else { 3 })
            .x_desc(x_desc)
            .y_desc(y_desc)
            .label_style(("sans-serif", 13))
            .draw()?;
        let p2 = |p: &[f64; 3]| (p[axis], p[2]);
        // The ground.
        let ground = f.ground();
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(h.start, ground), (h.end, ground)],
            GROUND.stroke_width(2),
        )))?;
        // The direction of travel, near the top.
        let top = l.z.end - 0.06 * (l.z.end - l.z.start);
        let span = h.end - h.start;
        let text = ("sans-serif", 13).into_font();
        if axis == 0 {
            let (a, b) = (h.start + 0.05 * span, h.start + 0.25 * span);
            let head = 0.025 * (l.z.end - l.z.start);
            chart.draw_series([
                PathElement::new(vec![(a, top), (b, top)], BLACK.stroke_width(2)),
                PathElement::new(
                    vec![(b - head, top + head), (b, top), (b - head, top - head)],
                    BLACK.stroke_width(2),
                ),
            ])?;
            chart.draw_series(std::iter::once(Text::new(
                "direction of travel",
                (b + 0.02 * span, top + 0.02 * (l.z.end - l.z.start)),
                text,
            )))?;
        } else {
            chart.draw_series(std::iter::once(Text::new(
                "travel: towards the viewer",
                (h.start + 0.05 * span, top + 0.02 * (l.z.end - l.z.start)),
                text,
            )))?;
        }
        // The ankles' traces over the cycle.
        for (side, colour) in SIDES.iter().enumerate() {
            let ankle = leg(side)[2];
            chart.draw_series(std::iter::once(PathElement::new(
                f.centres.iter().map(|c| p2(&c[ankle])).collect::<Vec<_>>(),
                colour.mix(0.6).stroke_width(1),
            )))?;
        }
        // The poses, earliest faintest.
        let count = poses(f.centres.len(), self.every);
        for (k, i) in (0..f.centres.len()).step_by(self.every).enumerate() {
            let c = &f.centres[i];
            let alpha = if count > 1 {
                0.2 + 0.8 * k as f64 / (count - 1) as f64
            } else {
                1.0
            };
            let hips = [c[leg(0)[0]], c[leg(1)[0]]];
            chart.draw_series(std::iter::once(PathElement::new(
                hips.iter().map(p2).collect::<Vec<_>>(),
                BLACK.mix(alpha).stroke_width(2),
            )))?;
            for (side, colour) in SIDES.iter().enumerate() {
                let width = if f.stance.get(i).is_some_and(|s| s[side]) {
                    3
                } else {
                    1
                };
                chart.draw_series(std::iter::once(PathElement::new(
                    leg(side).iter().map(|&j| p2(&c[j])).collect::<Vec<_>>(),
                    colour.mix(alpha).stroke_width(width),
                )))?;
            }
            // The pelvis centre: one dot a pose and panel.
            chart.draw_series(std::iter::once(Circle::new(
                p2(&c[0]),
                3,
                BLACK.mix(alpha).filled(),
            )))?;
            // In the sagittal view, where the poses spread along the
            // ground: the pose's time above it (two rows, alternately, so
            // that neighbours do not overlap) and the letters of the legs
            // in stance below the ground.
            if axis == 0 && c[0][0].is_finite() {
                let zr = l.z.end - l.z.start;
                let row = if k % 2 == 0 { 0.115 } else { 0.155 };
                let centred = |colour: &RGBColor| {
                    ("sans-serif", 12)
                        .into_font()
                        .color(colour)
                        .pos(Pos::new(HPos::Center, VPos::Center))
                };
                chart.draw_series(std::iter::once(Text::new(
                    format!("{:.2} s", i as f64 / f.rate),
                    (c[0][0], l.z.end - row * zr),
                    centred(&BLACK),
                )))?;
                let on = f.stance.get(i).copied().unwrap_or([false; 2]);
                let below = (c[0][0], ground - 0.45 * (ground - l.z.start));
                for (side, (letter, dx)) in [("L", -4), ("R", 4)].into_iter().enumerate() {
                    if on[side] {
                        let dx = if on[1 - side] { dx } else { 0 };
                        chart.draw_series(std::iter::once(
                            EmptyElement::at(below)
                                + Text::new(letter, (dx, 0), centred(&SIDES[side])),
                        ))?;
                    }
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A hand-made walk of three frames: the pelvis moving forward 100 mm
    /// a frame, legs straight down, the left in stance first.
    fn three_frames() -> WalkFrames {
        let centres = (0..3)
            .map(|i| {
                let x = 100.0 * i as f64;
                [
                    [x, 0.0, 0.0],
                    [x, 90.0, 0.0],
                    [x + 20.0, 90.0, -450.0],
                    [x, 90.0, -900.0],
                    [x, -90.0, 0.0],
                    [x - 20.0, -90.0, -450.0],
                    [x + 50.0, -90.0, -850.0],
                ]
            })
            .collect();
        WalkFrames {
            rate: 100.0,
            centres,
            stance: vec![[true, false], [true, false], [false, true]],
        }
    }

    #[test]
    fn the_strobe_draws_every_pose_from_the_data_at_one_scale() {
        let dir = std::env::temp_dir().join(format!("poulaine-walk-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let frames = three_frames();
        assert_eq!(frames.ground(), -900.0);
        let path = dir.join("walk.svg");
        draw_strobe(&frames, 1, &path).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        assert!(svg.starts_with("<svg"), "{}", &svg[..80]);
        assert!(svg.trim_end().ends_with("</svg>"));
        // One pelvis dot a pose and panel, nothing else round.
        assert_eq!(svg.matches("<circle").count(), 2 * 3, "{svg}");
        assert_eq!(poses(3, 1), 3);
        assert_eq!(poses(3, 2), 2);
        draw_strobe(&frames, 2, &path).unwrap();
        let svg2 = std::fs::read_to_string(&path).unwrap();
        assert_eq!(svg2.matches("<circle").count(), 2 * 2);
        // Drawn from the data: other points, another figure.
        let mut moved = frames.clone();
        moved.centres[1][0][2] = -40.0;
        draw_strobe(&moved, 2, &path).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), svg2);
        draw_strobe(&moved, 1, &path).unwrap();
        assert_ne!(std::fs::read_to_string(&path).unwrap(), svg);
        // One scale: a millimetre is as long across as up, in both panels.
        let l = Layout::of_all(&[&frames]);
        let plot_h = f64::from(HEIGHT_PX - TITLE_PX - 2 * MARGIN_PX - X_LABELS_PX);
        let per_mm = plot_h / (l.z.end - l.z.start);
        let overhead = f64::from(2 * MARGIN_PX + Y_LABELS_PX);
        for (w, r) in l.widths.iter().zip([&l.x, &l.y]) {
            assert!((f64::from(*w) - overhead - per_mm * (r.end - r.start)).abs() <= 0.5);
        }
        // Nothing to draw: an error naming the file.
        let empty = WalkFrames {
            rate: 100.0,
            centres: vec![],
            stance: vec![],
        };
        let e = draw_strobe(&empty, 1, &path).unwrap_err();
        assert!(
            e.to_string().starts_with(&path.display().to_string()),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}
