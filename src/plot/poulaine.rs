//! `poulaine plot poulaine`: the poulaines of a trial in the sagittal
//! (x–z) and horizontal (x–y) planes of F, with P1..P4 marked, as in the
//! paper's Figures 3, 4 and 7.

use std::collections::BTreeMap;
use std::path::Path;

use plotters::prelude::*;

use crate::tables::rows::{CycleRow, PoulaineRow, WalkRow};

/// One cycle's poulaine and its characteristic points.
#[derive(Clone, Debug)]
pub struct PlotCycle {
    /// "L" or "R".
    pub side: String,
    /// Cycle index.
    pub cycle: i64,
    /// Samples (x, y, z) in F, mm.
    pub samples: Vec<[f64; 3]>,
    /// P1..P4 (x, y, z), mm.
    pub points: [[f64; 3]; 4],
}

/// The figures' error, also at this module's path where it was first
/// defined.
#[doc(no_inline)]
pub use super::PlotError;

/// One drawn cycle from its characteristic points (P1..P4, mm in F).
fn plot_cycle(side: &str, cycle: i64, points: [[f64; 3]; 4]) -> PlotCycle {
    PlotCycle {
        side: side.to_string(),
        cycle,
        samples: Vec::new(),
        points,
    }
}

/// P1..P4 of a row with the `cycles`/`walks` columns.
macro_rules! points_of {
    ($r:expr) => {
        [
            [$r.p1_x_mm, $r.p1_y_mm, $r.p1_z_mm],
            [$r.p2_x_mm, $r.p2_y_mm, $r.p2_z_mm],
            [$r.p3_x_mm, $r.p3_y_mm, $r.p3_z_mm],
            [$r.p4_x_mm, $r.p4_y_mm, $r.p4_z_mm],
        ]
    };
}

/// Every trial's cycles, in trial order then side and cycle, each with
/// its samples from `poulaines`: `cycles` are (trial, cycle) pairs.
fn by_trial(
    cycles: Vec<(String, PlotCycle)>,
    poulaines: &[PoulaineRow],
) -> Vec<(String, Vec<PlotCycle>)> {
    let mut out: BTreeMap<String, BTreeMap<(String, i64), PlotCycle>> = BTreeMap::new();
    for (trial, c) in cycles {
        out.entry(trial)
            .or_default()
            .insert((c.side.clone(), c.cycle), c);
    }
    let mut samples = crate::model::samples_of(poulaines);
    for (trial, cycles) in out.iter_mut() {
        for ((side, cycle), c) in cycles.iter_mut() {
            c.samples = samples
                .remove(&crate::model::walk_id(trial, side, *cycle))
                .unwrap_or_default();
        }
    }
    out.into_iter()
        .map(|(t, c)| (t, c.into_values().collect()))
        .collect()
}

/// The cycles of trial `trial` (default: the first) of an extract folder
/// `dir` (`cycles.parquet`, `poulaines.parquet`), with their samples and
/// P1..P4: what `plot poulaine` draws. Each file is read against its
/// schema; an error names the file.
pub fn load(dir: &Path, trial: Option<&str>) -> Result<(String, Vec<PlotCycle>), PlotError> {
    let read = |name: &str| -> Result<crate::tables::Frame, PlotError> {
        let path = dir.join(format!("{name}.parquet"));
        crate::tables::read_parquet(&path, name).map_err(|e| PlotError::Read {
            path: path.display().to_string(),
            message: e.message,
        })
    };
    let table = |e: crate::tables::ReadError| PlotError::Table {
        path: dir.display().to_string(),
        error: e,
    };
    let cycles = CycleRow::decode(&read("cycles")?).map_err(table)?;
    let Some(chosen) = trial
        .map(str::to_string)
        .or_else(|| cycles.first().map(|c| c.trial.clone()))
    else {
        return Err(PlotError::nothing(
            &dir.join("cycles.parquet"),
            "no cycle to draw",
        ));
    };
    let mine: Vec<(String, PlotCycle)> = cycles
        .iter()
        .filter(|c| c.trial == chosen)
        .map(|c| (c.trial.clone(), plot_cycle(&c.side, c.cycle, points_of!(c))))
        .collect();
    if mine.is_empty() {
        return Err(PlotError::nothing(
            &dir.join("cycles.parquet"),
            format!("no cycle of trial {chosen}"),
        ));
    }
    let poulaines: Vec<PoulaineRow> = PoulaineRow::decode(&read("poulaines")?)
        .map_err(table)?
        .into_iter()
        .filter(|p| p.trial == chosen)
        .collect();
    let cycles = by_trial(mine, &poulaines)
        .into_iter()
        .next()
        .map_or_else(Vec::new, |(_, c)| c);
    Ok((chosen, cycles))
}

/// Every trial's cycles in a database version, from its `walks` (P1..P4)
/// and `poulaines` (samples) rows, in trial order.
pub fn from_walks(walks: &[WalkRow], poulaines: &[PoulaineRow]) -> Vec<(String, Vec<PlotCycle>)> {
    by_trial(
        walks
            .iter()
            .map(|w| (w.trial.clone(), plot_cycle(&w.side, w.cycle, points_of!(w))))
            .collect(),
        poulaines,
    )
}

/// Draws `cycles` into `path` (.svg or .png, by extension), written to a
/// temporary file and renamed into place.
pub fn draw(cycles: &[PlotCycle], title: &str, path: &Path) -> Result<(), PlotError> {
    let finite = |c: &PlotCycle| c.samples.iter().any(|p| p.iter().all(|x| x.is_finite()));
    if !cycles.iter().any(finite) {
        return Err(PlotError::nothing(
            path,
            "the poulaines have no samples to draw",
        ));
    }
    super::save(path, (1200, 560), &Poulaines { cycles, title })
}

struct Poulaines<'a> {
    cycles: &'a [PlotCycle],
    title: &'a str,
}

impl super::Figure for Poulaines<'_> {
    fn render<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), super::DrawError> {
        render(root, self.cycles, self.title)
    }
}

fn render<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    cycles: &[PlotCycle],
    title: &str,
) -> Result<(), super::DrawError> {
    let root = super::titled_page(root, title, 22)?;
    let panels = root.split_evenly((1, 2));
    let all: Vec<[f64; 3]> = cycles
        .iter()
        .flat_map(|c| c.samples.iter().copied())
        .filter(|p| p.iter().all(|x| x.is_finite()))
        .collect();
    for (panel, (axis, name)) in panels.iter().zip(super::PLANES) {
        let mut chart = super::plane_chart(panel, &all, axis, name)?;
        for cy in cycles {
            let colour = if cy.side == "L" {
                RGBColor(31, 119, 180)
            } else {
                RGBColor(214, 39, 40)
            };
            chart
                .draw_series(LineSeries::new(
                    cy.samples.iter().map(|p| (p[0], p[axis])),
                    colour.stroke_width(2),
                ))?
                .label(format!("{} cycle {}", cy.side, cy.cycle))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
            for (k, p) in cy.points.iter().enumerate() {
                let at = (p[0], p[axis]);
                chart.draw_series(std::iter::once(Circle::new(at, 5, colour.filled())))?;
                chart.draw_series(std::iter::once(Text::new(
                    format!("P{}", k + 1),
                    at,
                    ("sans-serif", 14),
                )))?;
            }
        }
        super::legend(&mut chart, 13)?;
    }
    Ok(())
}
