//! The paper's Figures 8 and 9: a captured poulaine (triangles) against
//! its Coons model sampled at the same instants, without control of the
//! speed (left) and timed by the speed profile (right), in the sagittal
//! plane; a thin line joins each captured sample to its model sample, so
//! the timing error shows as the lines' length.

use std::path::Path;

use plotters::prelude::*;

use super::PlotError;
use crate::validate::TimingComparison;

/// Draws `c` into `path` (.svg or .png); the error names it.
pub fn draw_timing(c: &TimingComparison, path: &Path) -> Result<(), PlotError> {
    if c.captured.is_empty() {
        return Err(PlotError::nothing(
            path,
            format!("walk {} has no samples", c.walk),
        ));
    }
    super::save(path, (1200, 520), c)
}

impl super::Figure for TimingComparison {
    fn render<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), super::DrawError> {
        let root = super::titled_page(
            root,
            &format!(
                "Walk {}: captured poulaine (triangles) and its model at the same instants (circles)",
                self.walk
            ),
            18,
        )?;
        let all: Vec<[f64; 3]> = self
            .captured
            .iter()
            .chain(&self.uncontrolled)
            .chain(&self.controlled)
            .copied()
            .collect();
        let panels = [
            (&self.uncontrolled, "without speed control", self.rms_mm[0]),
            (
                &self.controlled,
                "timed by the speed profile",
                self.rms_mm[1],
            ),
        ];
        for (area, (model, name, rms)) in root.split_evenly((1, 2)).iter().zip(panels) {
            let area = area.titled(&format!("{name}: {rms:.1} mm RMS"), ("sans-serif", 15))?;
            let mut chart = super::plane_chart(&area, &all, 2, "z (mm), sagittal plane")?;
            let grey = RGBColor(150, 150, 150);
            chart.draw_series(self.captured.iter().zip(model.iter()).map(|(a, b)| {
                PathElement::new(vec![(a[0], a[2]), (b[0], b[2])], grey.stroke_width(1))
            }))?;
            let captured = RGBColor(40, 40, 40);
            chart
                .draw_series(
                    self.captured
                        .iter()
                        .map(|p| TriangleMarker::new((p[0], p[2]), 4, captured.filled())),
                )?
                .label("captured")
                .legend(move |(x, y)| TriangleMarker::new((x + 10, y), 4, captured.filled()));
            let colour = RGBColor(214, 39, 40);
            chart
                .draw_series(
                    model
                        .iter()
                        .map(|p| Circle::new((p[0], p[2]), 3, colour.filled())),
                )?
                .label("model")
                .legend(move |(x, y)| Circle::new((x + 10, y), 3, colour.filled()));
            super::legend(&mut chart, 13)?;
        }
        Ok(())
    }
}
