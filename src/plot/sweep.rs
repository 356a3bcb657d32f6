//! The heat map of a criterion over a sweep's grid (step length × step
//! width): one cell per hypothesis, coloured from the smallest value
//! (blue) to the largest (red), failures left grey.

use std::path::Path;

use plotters::prelude::*;

use super::PlotError;
use crate::synth::sweep::SweepRow;

struct Heat<'a> {
    rows: &'a [SweepRow],
    lengths: &'a [f64],
    widths: &'a [f64],
    criterion: usize,
    title: &'a str,
}

/// Draws criterion `criterion` (0 C1, 1 C2, 2 C3, 3 Willems) of `rows`
/// into `path`; the error names it.
pub fn draw_heat_map(
    rows: &[SweepRow],
    lengths: &[f64],
    widths: &[f64],
    criterion: usize,
    title: &str,
    path: &Path,
) -> Result<(), PlotError> {
    super::save(
        path,
        (900, 700),
        &Heat {
            rows,
            lengths,
            widths,
            criterion,
            title,
        },
    )
}

/// The cell edges around sorted centres.
fn edges(c: &[f64]) -> Vec<f64> {
    if c.len() == 1 {
        return vec![c[0] - 0.5, c[0] + 0.5];
    }
    let mut e = vec![c[0] - (c[1] - c[0]) / 2.0];
    for i in 0..c.len() - 1 {
        e.push((c[i] + c[i + 1]) / 2.0);
    }
    e.push(c[c.len() - 1] + (c[c.len() - 1] - c[c.len() - 2]) / 2.0);
    e
}

impl super::Figure for Heat<'_> {
    fn render<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), super::DrawError> {
        root.fill(&WHITE)?;
        let values: Vec<f64> = self
            .rows
            .iter()
            .filter_map(|r| r.criteria.map(|c| c[self.criterion]))
            .filter(|v| v.is_finite())
            .collect();
        let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let title = format!(
            "{} over the hypotheses ({:.3} to {:.3})",
            self.title, lo, hi
        );
        let root = root.titled(&title, ("sans-serif", 18))?;
        let (xl, yl) = (edges(self.lengths), edges(self.widths));
        let mut chart = ChartBuilder::on(&root)
            .margin(15)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(xl[0]..xl[xl.len() - 1], yl[0]..yl[yl.len() - 1])?;
        chart
            .configure_mesh()
            .x_desc("step length (mm)")
            .y_desc("step width (mm)")
            .label_style(("sans-serif", 13))
            .draw()?;
        for r in self.rows {
            let i = self
                .lengths
                .iter()
                .position(|&l| l == r.step_length_mm)
                .unwrap_or(0);
            let j = self
                .widths
                .iter()
                .position(|&w| w == r.step_width_mm)
                .unwrap_or(0);
            let colour = match r.criteria.map(|c| c[self.criterion]) {
                Some(v) if v.is_finite() && hi > lo => {
                    let f = (v - lo) / (hi - lo);
                    RGBColor((40.0 + 200.0 * f) as u8, 60, (240.0 - 200.0 * f) as u8)
                }
                Some(v) if v.is_finite() => RGBColor(140, 60, 140),
                _ => RGBColor(190, 190, 190),
            };
            chart.draw_series(std::iter::once(Rectangle::new(
                [(xl[i], yl[j]), (xl[i + 1], yl[j + 1])],
                colour.filled(),
            )))?;
        }
        Ok(())
    }
}

/// Draws the sweep's heat maps into its folder `dir`: C3 and C1 over the
/// grid of `lengths` × `widths`, each as `sweep_<criterion>.svg` and
/// `.png`. The error names the file.
pub fn draw_heat_maps(
    dir: &Path,
    rows: &[SweepRow],
    lengths: &[f64],
    widths: &[f64],
) -> Result<(), PlotError> {
    for (k, name, unit) in [(2usize, "c3", "J/(kg s)"), (0, "c1", "rad/s^3")] {
        for ext in ["svg", "png"] {
            let p = dir.join(format!("sweep_{name}.{ext}"));
            draw_heat_map(
                rows,
                lengths,
                widths,
                k,
                &format!("{} ({unit})", name.to_uppercase()),
                &p,
            )?;
        }
    }
    Ok(())
}
