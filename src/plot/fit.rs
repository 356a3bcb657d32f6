//! `poulaine plot fit`: a captured poulaine against its four-segment
//! Coons model (the paper's Figure 7), in the sagittal (x–z) and
//! horizontal (x–y) planes of F.

use std::path::Path;

use plotters::prelude::*;

use super::PlotError;
use crate::curve::{HermiteLoop, close_cycle};
use crate::db::Db;

struct Fit {
    samples: Vec<[f64; 3]>,
    model: HermiteLoop,
    title: String,
}

/// Draws walk `walk` of `version` (default: current) of `db` and its
/// model into `path`; returns the fit's RMS distance, mm.
pub fn draw_fit(db: &Db, version: Option<u32>, walk: &str, path: &Path) -> Result<f64, PlotError> {
    let col = super::column_error(db);
    let (v, [models, p]) = super::db_tables(db, version, ["models", "poulaines"])?;
    let ids = models.str("walk").map_err(col)?;
    let Some(i) = ids.iter().position(|w| w == walk) else {
        let some: Vec<&str> = ids.iter().take(3).map(String::as_str).collect();
        return Err(PlotError::nothing(
            &db.root,
            format!(
                "version {v} has no walk {walk:?} (walks look like {})",
                some.join(", ")
            ),
        ));
    };
    let f = |name: &str| models.f64s(name).map(|c| c[i]).map_err(col);
    let model = crate::model::loop_of(&models, i).map_err(col)?;
    let rms = f("fit_rms_mm")?;
    let (trial, side, cycle) = (
        models.str("trial").map_err(col)?[i].clone(),
        models.str("side").map_err(col)?[i].clone(),
        models.i64s("cycle").map_err(col)?[i],
    );
    let raw = crate::model::samples_by_walk(&p)
        .map_err(col)?
        .remove(&crate::model::walk_id(&trial, &side, cycle))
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
