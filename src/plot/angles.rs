//! The synthesised joint angles over the cycle, as the paper's Figure 10:
//! the pelvis's three rotations, the hips' three (left and right), the
//! knees.

use std::path::Path;

use plotters::prelude::*;

use crate::synth::ik::DOF_NAMES;
use crate::synth::walk::Walk;

struct Angles<'a> {
    walk: &'a Walk,
}

/// Draws the angles of `walk` (degrees against time) into `path`.
pub fn draw_angles(walk: &Walk, path: &Path) -> Result<(), String> {
    super::save(path, (1100, 1000), &Angles { walk })
}

impl super::Figure for Angles<'_> {
    fn render<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), String> {
        let e = |x: &dyn std::fmt::Display| x.to_string();
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let root = root
            .titled("Synthesised joint angles", ("sans-serif", 20))
            .map_err(|x| e(&x))?;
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
                .build_cartesian_2d(0.0..t_end.max(1e-3), (lo - pad)..(hi + pad))
                .map_err(|x| e(&x))?;
            chart
                .configure_mesh()
                .x_desc("time (s)")
                .y_desc(*name)
                .label_style(("sans-serif", 13))
                .draw()
                .map_err(|x| e(&x))?;
            for (c, &k) in dofs.iter().enumerate() {
                let colour = colours[c % colours.len()];
                chart
                    .draw_series(LineSeries::new(
                        w.angles
                            .iter()
                            .enumerate()
                            .map(|(i, q)| (i as f64 / w.rate, q[k].to_degrees())),
                        colour.stroke_width(2),
                    ))
                    .map_err(|x| e(&x))?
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
/// (the paper's Figure 11), one panel per DOF, into `path`.
pub fn draw_norms(
    walk: &Walk,
    species: &crate::synth::species::Species,
    path: &Path,
) -> Result<(), String> {
    super::save(path, (1200, 1000), &Norms { walk, species })
}

impl super::Figure for Norms<'_> {
    fn render<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), String> {
        let e = |x: &dyn std::fmt::Display| x.to_string();
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let root = root
            .titled(
                &format!(
                    "Joint angles against the normative ranges ({})",
                    self.species.name
                ),
                ("sans-serif", 18),
            )
            .map_err(|x| e(&x))?;
        let panels = root.split_evenly((4, 3));
        let w = self.walk;
        let n = w.angles.len().max(2) - 1;
        for (k, panel) in panels.iter().enumerate().take(DOF_NAMES.len()) {
            let band = self.species.normative_ranges_deg[DOF_NAMES[k]];
            let vals: Vec<f64> = w.angles.iter().map(|q| q[k].to_degrees()).collect();
            let lo = vals.iter().copied().fold(band[0], f64::min);
            let hi = vals.iter().copied().fold(band[1], f64::max);
            let pad = (hi - lo) * 0.08;
            let mut chart = ChartBuilder::on(panel)
                .margin(8)
                .caption(DOF_NAMES[k], ("sans-serif", 14))
                .x_label_area_size(25)
                .y_label_area_size(40)
                .build_cartesian_2d(0.0..100.0, (lo - pad)..(hi + pad))
                .map_err(|x| e(&x))?;
            chart
                .configure_mesh()
                .label_style(("sans-serif", 11))
                .draw()
                .map_err(|x| e(&x))?;
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(0.0, band[0]), (100.0, band[1])],
                    RGBColor(200, 200, 200).mix(0.5).filled(),
                )))
                .map_err(|x| e(&x))?;
            chart
                .draw_series(LineSeries::new(
                    vals.iter()
                        .enumerate()
                        .map(|(i, v)| (100.0 * i as f64 / n as f64, *v)),
                    RGBColor(214, 39, 40).stroke_width(2),
                ))
                .map_err(|x| e(&x))?;
        }
        Ok(())
    }
}
