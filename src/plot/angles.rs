//! The synthesised joint angles over the cycle, as the paper's Figure 10:
//! the pelvis's three rotations, the hips' three (left and right), the
//! knees.

use std::path::Path;

use plotters::prelude::*;

use super::PlotError;
use crate::synth::ik::DOF_NAMES;
use crate::synth::walk::Walk;

struct Angles<'a> {
    walk: &'a Walk,
}

/// Draws a synthesis's figures into its folder `out`: `angles.svg` and
/// `angles.png` (the paper's Figure 10), `norms.svg` and `norms.png`
/// (against the normative curves of `species`, Figure 11). The error
/// names the file.
pub fn draw_synthesis(
    out: &Path,
    walk: &Walk,
    species: &crate::synth::species::Species,
) -> Result<(), PlotError> {
    for ext in ["svg", "png"] {
        draw_angles(walk, &out.join(format!("angles.{ext}")))?;
        draw_norms(walk, species, &out.join(format!("norms.{ext}")))?;
    }
    Ok(())
}

/// Draws the angles of `walk` (degrees against time) into `path`; the
/// error names it.
pub fn draw_angles(walk: &Walk, path: &Path) -> Result<(), PlotError> {
    super::save(path, (1100, 1000), &Angles { walk })
}

impl super::Figure for Angles<'_> {
    fn render<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), super::DrawError> {
        let root = super::titled_page(root, "Synthesised joint angles", 20)?;
        let panels = root.split_evenly((3, 1));
        let groups: [(&str, Vec<usize>); 3] = [
            ("pelvis (deg)", vec![0, 1, 2]),
            ("hips (deg)", vec![3, 4, 5, 7, 8, 9]),
            ("knees (deg)", vec![6, 10]),
        ];
        let w = self.walk;
        let t_end = w.angles.len().saturating_sub(1) as f64 / w.rate;
        let colours = [
            RGBColor(31, 119, 180),
            RGBColor(44, 160, 44),
            RGBColor(148, 103, 189),
            RGBColor(214, 39, 40),
            RGBColor(255, 127, 14),
            RGBColor(140, 86, 75),
        ];
        for (panel, (name, dofs)) in panels.iter().zip(groups.iter()) {
            let vals = dofs
                .iter()
                .flat_map(|&k| w.angles.iter().map(move |q| q[k].to_degrees()));
            let (lo, hi) = vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
            let pad = ((hi - lo) * 0.1).max(1.0);
            let mut chart = ChartBuilder::on(panel)
                .margin(10)
                .x_label_area_size(35)
                .y_label_area_size(55)
                .build_cartesian_2d(0.0..t_end.max(1e-3), (lo - pad)..(hi + pad))?;
            chart
                .configure_mesh()
                .x_desc("time (s)")
                .y_desc(*name)
                .label_style(("sans-serif", 13))
                .draw()?;
            for (c, &k) in dofs.iter().enumerate() {
                let colour = colours[c % colours.len()];
                chart
                    .draw_series(LineSeries::new(
                        w.angles
                            .iter()
                            .enumerate()
                            .map(|(i, q)| (i as f64 / w.rate, q[k].to_degrees())),
                        colour.stroke_width(2),
                    ))?
                    .label(DOF_NAMES[k])
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                    });
            }
            super::legend(&mut chart, 12)?;
        }
        Ok(())
    }
}

struct Norms<'a> {
    walk: &'a Walk,
    species: &'a crate::synth::species::Species,
}

/// Draws each DOF of `walk` against the normative range of `species`
/// (the paper's Figure 11), one panel per DOF, into `path`; the error
/// names it.
pub fn draw_norms(
    walk: &Walk,
    species: &crate::synth::species::Species,
    path: &Path,
) -> Result<(), PlotError> {
    super::save(path, (1200, 1000), &Norms { walk, species })
}

impl super::Figure for Norms<'_> {
    fn render<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), super::DrawError> {
        let curves = self.species.normative_curves.as_ref();
        let title = match curves {
            Some(c) => format!(
                "Joint angles against the normative bands ({}, mean ± {} SD), % of the cycle from the side's foot strike",
                self.species.name, c.band_sd
            ),
            None => format!(
                "Joint angles against the normative ranges ({})",
                self.species.name
            ),
        };
        let root = super::titled_page(root, &title, 18)?;
        let panels = root.split_evenly((4, 3));
        let w = self.walk;
        let n = w.frames_per_cycle.clamp(1, w.angles.len().max(1));
        let strike = crate::synth::walk::foot_strike_frame(w);
        let grey = RGBColor(200, 200, 200).mix(0.6);
        for (k, panel) in panels.iter().enumerate().take(DOF_NAMES.len()) {
            // Each frame at its percent of the cycle from its side's strike
            // (the right leg's half a cycle after the left's).
            let shift = crate::synth::norms::curve_of(k).1;
            let mut pts: Vec<(f64, f64)> = w
                .angles
                .iter()
                .take(n)
                .enumerate()
                .map(|(f, q)| {
                    let pct = crate::synth::norms::phase_percent(f, strike, n);
                    ((pct - shift).rem_euclid(100.0), q[k].to_degrees())
                })
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let grid: Vec<f64> = (0..=100).map(f64::from).collect();
            let band: Vec<[f64; 2]> = match curves {
                Some(c) => grid.iter().map(|&x| c.band_at(k, x + shift)).collect(),
                None => {
                    let r = self.species.normative_ranges_deg[DOF_NAMES[k]];
                    grid.iter().map(|_| r).collect()
                }
            };
            let lo = pts
                .iter()
                .map(|p| p.1)
                .chain(band.iter().map(|b| b[0]))
                .fold(f64::INFINITY, f64::min);
            let hi = pts
                .iter()
                .map(|p| p.1)
                .chain(band.iter().map(|b| b[1]))
                .fold(f64::NEG_INFINITY, f64::max);
            let pad = (hi - lo).max(1.0) * 0.08;
            let mut chart = ChartBuilder::on(panel)
                .margin(8)
                .caption(DOF_NAMES[k], ("sans-serif", 14))
                .x_label_area_size(25)
                .y_label_area_size(40)
                .build_cartesian_2d(0.0..100.0, (lo - pad)..(hi + pad))?;
            chart
                .configure_mesh()
                .label_style(("sans-serif", 11))
                .draw()?;
            let outline: Vec<(f64, f64)> = grid
                .iter()
                .zip(&band)
                .map(|(x, b)| (*x, b[1]))
                .chain(grid.iter().zip(&band).rev().map(|(x, b)| (*x, b[0])))
                .collect();
            chart.draw_series(std::iter::once(Polygon::new(outline, grey.filled())))?;
            if let Some(c) = curves {
                chart.draw_series(LineSeries::new(
                    grid.iter().map(|&x| (x, c.mean_at(k, x + shift))),
                    RGBColor(120, 120, 120).stroke_width(1),
                ))?;
            }
            chart.draw_series(LineSeries::new(
                pts.iter().copied(),
                RGBColor(214, 39, 40).stroke_width(2),
            ))?;
        }
        Ok(())
    }
}
