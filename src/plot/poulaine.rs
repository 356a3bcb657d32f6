//! `poulaine plot poulaine`: the poulaines of a trial in the sagittal
//! (x–z) and horizontal (x–y) planes of F, with P1..P4 marked, as in the
//! paper's Figures 3, 4 and 7.

use std::collections::BTreeMap;
use std::path::Path;

use plotters::prelude::*;
use polars::prelude::{DataFrame, ParquetReader, SerReader};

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

fn read(path: &Path) -> Result<DataFrame, PlotError> {
    let err = |m: String| PlotError::Read {
        path: path.display().to_string(),
        message: m,
    };
    let f = std::fs::File::open(path).map_err(|e| err(e.to_string()))?;
    ParquetReader::new(f)
        .finish()
        .map_err(|e| err(e.to_string()))
}

/// The cycles of `trial` (default: the first trial) from an extract
/// folder's `cycles.parquet` and `poulaines.parquet`; the trial drawn.
pub fn load(dir: &Path, trial: Option<&str>) -> Result<(String, Vec<PlotCycle>), PlotError> {
    let cycles_path = dir.join("cycles.parquet");
    let poulaines_path = dir.join("poulaines.parquet");
    let c = read(&cycles_path)?;
    let p = read(&poulaines_path)?;
    let col_err = |path: &Path, e: polars::prelude::PolarsError| PlotError::Read {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let strs = |df: &DataFrame, name: &str, path: &Path| -> Result<Vec<String>, PlotError> {
        df.column(name)
            .and_then(|c| {
                c.str()
                    .map(|s| s.iter().map(|v| v.unwrap_or("").to_string()).collect())
            })
            .map_err(|e| col_err(path, e))
    };
    let ints = |df: &DataFrame, name: &str, path: &Path| -> Result<Vec<i64>, PlotError> {
        df.column(name)
            .and_then(|c| c.i64().map(|s| s.iter().map(|v| v.unwrap_or(0)).collect()))
            .map_err(|e| col_err(path, e))
    };
    let floats = |df: &DataFrame, name: &str, path: &Path| -> Result<Vec<f64>, PlotError> {
        df.column(name)
            .and_then(|c| {
                c.f64()
                    .map(|s| s.iter().map(|v| v.unwrap_or(f64::NAN)).collect())
            })
            .map_err(|e| col_err(path, e))
    };
    let trials = strs(&c, "trial", &cycles_path)?;
    let Some(chosen) = trial
        .map(str::to_string)
        .or_else(|| trials.first().cloned())
    else {
        return Err(PlotError::nothing(&cycles_path, "no cycle to draw"));
    };
    let sides = strs(&c, "side", &cycles_path)?;
    let indices = ints(&c, "cycle", &cycles_path)?;
    let mut pts: Vec<Vec<f64>> = Vec::new();
    for k in 1..=4 {
        for a in ["x", "y", "z"] {
            pts.push(floats(&c, &format!("p{k}_{a}_mm"), &cycles_path)?);
        }
    }
    let mut out: BTreeMap<(String, i64), PlotCycle> = BTreeMap::new();
    for i in 0..trials.len() {
        if trials[i] != chosen {
            continue;
        }
        let points = std::array::from_fn(|k| [pts[3 * k][i], pts[3 * k + 1][i], pts[3 * k + 2][i]]);
        out.insert(
            (sides[i].clone(), indices[i]),
            PlotCycle {
                side: sides[i].clone(),
                cycle: indices[i],
                samples: Vec::new(),
                points,
            },
        );
    }
    if out.is_empty() {
        return Err(PlotError::nothing(
            &cycles_path,
            format!("no cycle of trial {chosen}"),
        ));
    }
    let pt = strs(&p, "trial", &poulaines_path)?;
    let ps = strs(&p, "side", &poulaines_path)?;
    let pc = ints(&p, "cycle", &poulaines_path)?;
    let (x, y, z) = (
        floats(&p, "x_mm", &poulaines_path)?,
        floats(&p, "y_mm", &poulaines_path)?,
        floats(&p, "z_mm", &poulaines_path)?,
    );
    for i in 0..pt.len() {
        if pt[i] == chosen
            && let Some(cy) = out.get_mut(&(ps[i].clone(), pc[i]))
        {
            cy.samples.push([x[i], y[i], z[i]]);
        }
    }
    Ok((chosen, out.into_values().collect()))
}

/// Every trial's cycles in `version` (default: current) of the database
/// `db`, from its `walks` (P1..P4) and `poulaines` (samples) tables, in
/// trial order: what `plot poulaine` draws from an extract folder.
pub fn from_db(
    db: &crate::db::Db,
    version: Option<u32>,
) -> Result<Vec<(String, Vec<PlotCycle>)>, PlotError> {
    let col = super::column_error(db);
    let (_, [w, p]) = super::db_tables(db, version, ["walks", "poulaines"])?;
    let (trials, sides, cycles) = (
        w.str("trial").map_err(col)?,
        w.str("side").map_err(col)?,
        w.i64s("cycle").map_err(col)?,
    );
    let mut pts: Vec<Vec<f64>> = Vec::new();
    for k in 1..=4 {
        for a in ["x", "y", "z"] {
            pts.push(w.f64s(&format!("p{k}_{a}_mm")).map_err(col)?);
        }
    }
    let mut out: BTreeMap<String, BTreeMap<(String, i64), PlotCycle>> = BTreeMap::new();
    for i in 0..trials.len() {
        let points = std::array::from_fn(|k| [pts[3 * k][i], pts[3 * k + 1][i], pts[3 * k + 2][i]]);
        out.entry(trials[i].clone()).or_default().insert(
            (sides[i].clone(), cycles[i]),
            PlotCycle {
                side: sides[i].clone(),
                cycle: cycles[i],
                samples: Vec::new(),
                points,
            },
        );
    }
    let mut samples = crate::model::samples_by_walk(&p).map_err(col)?;
    for (trial, cycles) in out.iter_mut() {
        for ((side, cycle), c) in cycles.iter_mut() {
            c.samples = samples
                .remove(&crate::model::walk_id(trial, side, *cycle))
                .unwrap_or_default();
        }
    }
    Ok(out
        .into_iter()
        .map(|(t, c)| (t, c.into_values().collect()))
        .collect())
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
