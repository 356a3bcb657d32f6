//! `poulaine plot fit`: a captured poulaine against its four-segment
//! Coons model (the paper's Figure 7), in the sagittal (x–z) and
//! horizontal (x–y) planes of F.

use std::path::Path;

use plotters::prelude::*;

use super::PlotError;
use crate::curve::{HermiteLoop, close_cycle};
use crate::tables::rows::{ModelRow, PoulaineRow};

struct Fit {
    samples: Vec<[f64; 3]>,
    model: HermiteLoop,
    title: String,
}

/// Draws walk `walk` and its model into `path`, from the `models` and
/// `poulaines` rows of version `version` of the database at `source`
/// (named in errors); returns the fit's RMS distance, mm.
pub fn draw_fit(
    models: &[ModelRow],
    poulaines: &[PoulaineRow],
    (version, source): (u32, &Path),
    walk: &str,
    path: &Path,
) -> Result<f64, PlotError> {
    let v = version;
    let Some(m) = models.iter().find(|m| m.walk == walk) else {
        let some: Vec<&str> = models.iter().take(3).map(|m| m.walk.as_str()).collect();
        return Err(PlotError::nothing(
            source,
            format!(
                "version {v} has no walk {walk:?} (walks look like {})",
                some.join(", ")
            ),
        ));
    };
    let model = m.hermite_loop().map_err(|error| PlotError::Table {
        path: source.display().to_string(),
        error,
    })?;
    let rms = m.fit_rms_mm;
    let mine: Vec<PoulaineRow> = poulaines
        .iter()
        .filter(|p| p.trial == m.trial && p.side == m.side && p.cycle == m.cycle)
        .cloned()
        .collect();
    let raw = crate::model::samples_of(&mine)
        .remove(&crate::model::walk_id(&m.trial, &m.side, m.cycle))
        .unwrap_or_default();
    let closed = close_cycle(&raw);
    let fig = Fit {
        samples: closed.samples,
        model,
        title: format!(
            "Walk {walk}: captured poulaine (closed, gap {:.1} mm) and its Coons model, {rms:.2} mm RMS",
            closed.gap_mm
        ),
    };
    super::save(path, (1200, 560), &fig)?;
    Ok(rms)
}

impl super::Figure for Fit {
    fn render<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), super::DrawError> {
        let root = super::titled_page(root, &self.title, 18)?;
        let curve = self.model.polyline(60);
        let all: Vec<[f64; 3]> = self.samples.iter().chain(&curve).copied().collect();
        for (panel, (axis, name)) in root.split_evenly((1, 2)).iter().zip(super::PLANES) {
            let mut chart = super::plane_chart(panel, &all, axis, name)?;
            let captured = RGBColor(60, 60, 60);
            chart
                .draw_series(
                    self.samples
                        .iter()
                        .map(|p| Circle::new((p[0], p[axis]), 2, captured.filled())),
                )?
                .label("captured")
                .legend(move |(x, y)| Circle::new((x + 10, y), 3, captured.filled()));
            let colour = RGBColor(214, 39, 40);
            let mut closed = curve.clone();
            closed.push(curve[0]);
            chart
                .draw_series(LineSeries::new(
                    closed.iter().map(|p| (p[0], p[axis])),
                    colour.stroke_width(2),
                ))?
                .label("Coons model")
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
            for (k, p) in self.model.points.iter().enumerate() {
                let at = (p[0], p[axis]);
                chart.draw_series(std::iter::once(Circle::new(at, 5, colour.filled())))?;
                chart.draw_series(std::iter::once(Text::new(
                    format!("P{}", k + 1),
                    at,
                    ("sans-serif", 14),
                )))?;
            }
            super::legend(&mut chart, 13)?;
        }
        Ok(())
    }
}
