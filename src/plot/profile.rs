//! `poulaine plot profile`: the mean dimensionless speed profile of a
//! database version with its degree-20 polynomial (the paper's Figure 5),
//! the walks' spread, and the per-segment profiles put together.

use std::path::Path;

use plotters::prelude::*;

use super::PlotError;
use crate::tables::rows::SpeedProfileRow;

struct Profile {
    grid: Vec<f64>,
    mean: Vec<f64>,
    sd: Vec<f64>,
    polynomial: Vec<f64>,
    segments: Option<Vec<f64>>,
    title: String,
}

/// Draws the speed profile `profiles` (the `speed_profile` rows of
/// version `version` of the database at `source`, named in the title and
/// in errors) into `path`; returns the number of walks it averages.
pub fn draw_profile(
    profiles: &[SpeedProfileRow],
    version: u32,
    source: &Path,
    path: &Path,
) -> Result<usize, PlotError> {
    let v = version;
    let row = |name: &str| profiles.iter().position(|p| p.profile == name);
    let Some(i) = row("cycle") else {
        return Err(PlotError::nothing(
            source,
            format!("version {v} has no walks, so no speed profile"),
        ));
    };
    let walks = profiles[i].walks.len();
    let mean_rms: Vec<f64> = profiles.iter().map(|p| p.mean_rms_rel).collect();
    let worst: Vec<f64> = profiles.iter().map(|p| p.worst_rms_rel).collect();
    let list = |c: fn(&SpeedProfileRow) -> &Vec<f64>, i: usize| -> Result<Vec<f64>, PlotError> {
        Ok(c(&profiles[i]).clone())
    };
    let seg_row = row("segments");
    let title = format!(
        "Speed profile over {walks} walks (v{v:04}): polynomial vs walks RMS {:.1} % mean, {:.1} % worst{}",
        100.0 * mean_rms[i],
        100.0 * worst[i],
        seg_row.map_or(String::new(), |k| format!(
            "; per segment {:.1} % mean",
            100.0 * mean_rms[k]
        ))
    );
    let fig = Profile {
        grid: list(|p| &p.grid_t, i)?,
        mean: list(|p| &p.mean, i)?,
        sd: list(|p| &p.sd, i)?,
        polynomial: list(|p| &p.polynomial, i)?,
        segments: seg_row.map(|k| list(|p| &p.polynomial, k)).transpose()?,
        title,
    };
    super::save(path, (1100, 600), &fig)?;
    Ok(walks)
}

impl super::Figure for Profile {
    fn render<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), super::DrawError> {
        let root = super::titled_page(root, &self.title, 18)?;
        let hi = self
            .mean
            .iter()
            .zip(&self.sd)
            .map(|(m, s)| m + s)
            .chain(self.polynomial.iter().copied())
            .filter(|x| x.is_finite())
            .fold(0.0, f64::max)
            * 1.1;
        let mut chart = ChartBuilder::on(&root)
            .margin(14)
            .x_label_area_size(40)
            .y_label_area_size(55)
            .build_cartesian_2d(0.0..1.0, 0.0..hi.max(1.0))?;
        chart
            .configure_mesh()
            .x_desc("t* = t / T, from P1")
            .y_desc("v* = v T / S")
            .label_style(("sans-serif", 14))
            .draw()?;
        let grey = RGBColor(150, 150, 150);
        for sign in [1.0, -1.0] {
            chart.draw_series(LineSeries::new(
                self.grid
                    .iter()
                    .zip(self.mean.iter().zip(&self.sd))
                    .map(|(&t, (m, s))| (t, m + sign * s)),
                grey.stroke_width(1),
            ))?;
        }
        let series: [(&str, &[f64], RGBColor, u32); 2] = [
            ("mean over the walks (± 1 SD in grey)", &self.mean, BLACK, 2),
            (
                "degree-20 Chebyshev polynomial",
                &self.polynomial,
                RGBColor(214, 39, 40),
                2,
            ),
        ];
        for (label, ys, colour, w) in series {
            chart
                .draw_series(LineSeries::new(
                    self.grid.iter().copied().zip(ys.iter().copied()),
                    colour.stroke_width(w),
                ))?
                .label(label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
        }
        if let Some(s) = &self.segments {
            let colour = RGBColor(31, 119, 180);
            chart
                .draw_series(LineSeries::new(
                    self.grid.iter().copied().zip(s.iter().copied()),
                    colour.stroke_width(1),
                ))?
                .label("four per-segment profiles, mean spans")
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
        }
        super::legend(&mut chart, 13)?;
        Ok(())
    }
}
