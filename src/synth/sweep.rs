//! `poulaine sweep`: one synthesis per hypothesis of a grid (step length
//! × step width, the rest of the request fixed), in parallel, and the
//! criteria over the grid.

use std::path::Path;

use super::output::OutputError;

use super::{Prepared, Request, synthesise_from};
use crate::tables::Table;
use crate::tables::rows::SweepTableRow;

/// One hypothesis of the grid and what its synthesis gave.
#[derive(Clone, Debug)]
pub struct SweepRow {
    /// Step length, mm.
    pub step_length_mm: f64,
    /// Step width, mm.
    pub step_width_mm: f64,
    /// C1, C2, C3, Willems' C3 (None when it failed).
    pub criteria: Option<[f64; 4]>,
    /// Smallest distance to a joint limit, deg.
    pub limit_margin_deg: Option<f64>,
    /// Largest ankle error, mm.
    pub ankle_error_max_mm: Option<f64>,
    /// Reachable and followed.
    pub reachable: bool,
    /// Warnings of the synthesis.
    pub warnings: usize,
    /// Why it failed.
    pub error: Option<String>,
}

/// The values of `A:B:N` (N ≥ 1 evenly spaced values from A to B).
pub fn parse_range(text: &str) -> Result<Vec<f64>, String> {
    let parts: Vec<&str> = text.split(':').collect();
    let bad = || format!("{text:?} is not A:B:N (from A to B in N values) nor a single value");
    match parts.as_slice() {
        [v] => {
            let v: f64 = v.trim().parse().map_err(|_| bad())?;
            if !v.is_finite() {
                return Err(bad());
            }
            Ok(vec![v])
        }
        [a, b, n] => {
            let (a, b): (f64, f64) = (
                a.trim().parse().map_err(|_| bad())?,
                b.trim().parse().map_err(|_| bad())?,
            );
            let n: usize = n.trim().parse().map_err(|_| bad())?;
            if n == 0 || n > 10_000 || !a.is_finite() || !b.is_finite() {
                return Err(bad());
            }
            Ok(linspace(a, b, n))
        }
        _ => Err(bad()),
    }
}

/// `n` evenly spaced values from `a` to `b` (just `a` when `n` is 1).
pub fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| {
            if n == 1 {
                a
            } else {
                a + (b - a) * i as f64 / (n - 1) as f64
            }
        })
        .collect()
}

/// Synthesises `base` with every (step length, step width) of the grid,
/// on `threads` threads, calling `progress` after each. Each step length
/// is one job that runs its widths in order, each hypothesis's inverse
/// kinematics starting from its neighbour's first pose (continuation):
/// the warm-up then starts near the steady state it converges to from
/// rest anyway, and takes a few cycles instead of up to twenty.
pub fn sweep(
    p: &Prepared,
    base: &Request,
    lengths: &[f64],
    widths: &[f64],
    threads: usize,
    progress: &(dyn Fn() + Sync),
) -> Vec<SweepRow> {
    let rows = crate::parallel::map(
        lengths,
        threads,
        &|&l: &f64| {
            let mut start: Option<crate::synth::ik::Q> = None;
            widths
                .iter()
                .map(|&w| {
                    let row = sweep_one(p, base, l, w, &mut start);
                    progress();
                    row
                })
                .collect::<Vec<_>>()
        },
        &|| {},
    );
    rows.into_iter().flatten().collect()
}

/// One hypothesis of the grid, from `start` (updated to its first pose
/// when it solved).
fn sweep_one(
    p: &Prepared,
    base: &Request,
    l: f64,
    w: f64,
    start: &mut Option<crate::synth::ik::Q>,
) -> SweepRow {
    let mut r = base.clone();
    r.hypotheses.step_length_mm = l;
    r.hypotheses.step_width_mm = w;
    match synthesise_from(p, &r, start.as_ref()) {
        Ok(s) => {
            if s.reachable {
                *start = s.walk.angles.first().copied();
            }
            let m = &s.report;
            SweepRow {
                step_length_mm: l,
                step_width_mm: w,
                criteria: Some([m.c1, m.c2, m.c3, m.c3_willems]),
                limit_margin_deg: Some(s.limit_margin_deg),
                ankle_error_max_mm: Some(m.ankle_error_max_mm),
                reachable: s.reachable,
                warnings: m.warnings.len(),
                error: None,
            }
        }
        Err(e) => SweepRow {
            step_length_mm: l,
            step_width_mm: w,
            criteria: None,
            limit_margin_deg: None,
            ankle_error_max_mm: None,
            reachable: false,
            warnings: 0,
            error: Some(e.to_string()),
        },
    }
}

/// The `sweep` table of `rows`.
pub fn sweep_table(rows: &[SweepRow]) -> Table {
    SweepTableRow::encode(
        rows.iter()
            .map(|r| {
                let c = |k: usize| r.criteria.map(|c| c[k]);
                SweepTableRow {
                    step_length_mm: r.step_length_mm,
                    step_width_mm: r.step_width_mm,
                    c1: c(0),
                    c2: c(1),
                    c3: c(2),
                    c3_willems: c(3),
                    limit_margin_deg: r.limit_margin_deg,
                    ankle_error_max_mm: r.ankle_error_max_mm,
                    reachable: r.reachable,
                    warnings: r.warnings as i64,
                    error: r.error.clone(),
                }
            })
            .collect(),
    )
}

/// `sweep.csv`.
pub fn sweep_csv(rows: &[SweepRow]) -> String {
    let mut s = String::from(
        "step_length_mm,step_width_mm,c1,c2,c3,c3_willems,limit_margin_deg,ankle_error_max_mm,reachable,warnings,error\n",
    );
    let o = |v: Option<f64>| v.map_or(String::new(), |x| format!("{x}"));
    for r in rows {
        let c = |k: usize| o(r.criteria.map(|c| c[k]));
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{}\n",
            r.step_length_mm,
            r.step_width_mm,
            c(0),
            c(1),
            c(2),
            c(3),
            o(r.limit_margin_deg),
            o(r.ankle_error_max_mm),
            r.reachable,
            r.warnings,
            r.error.as_deref().unwrap_or("").replace([',', '\n'], ";")
        ));
    }
    s
}

/// Writes the sweep's tables into `dir`: `sweep.parquet` and `sweep.csv`
/// (its heat maps are drawn from the same rows by `plot::sweep`).
pub fn write_sweep(dir: &Path, rows: &[SweepRow]) -> Result<(), SweepWriteError> {
    std::fs::create_dir_all(dir).map_err(|e| OutputError {
        path: dir.display().to_string(),
        message: format!("cannot create the folder: {e}"),
    })?;
    crate::tables::write_parquet(&sweep_table(rows), &dir.join("sweep.parquet"))?;
    let p = dir.join("sweep.csv");
    crate::atomic::write_atomic(&p, sweep_csv(rows).as_bytes()).map_err(|e| OutputError {
        path: p.display().to_string(),
        message: e.to_string(),
    })?;
    Ok(())
}

/// Why a sweep's tables could not be written: a file or folder (named),
/// or the table itself (its error names the file or the schema).
#[derive(Debug, thiserror::Error)]
pub enum SweepWriteError {
    /// A file or folder.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The Parquet table.
    #[error(transparent)]
    Table(#[from] crate::tables::TableError),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_parse() {
        assert_eq!(parse_range("400:600:3").unwrap(), vec![400.0, 500.0, 600.0]);
        assert_eq!(parse_range("105").unwrap(), vec![105.0]);
        assert_eq!(parse_range("1:2:1").unwrap(), vec![1.0]);
        assert!(parse_range("1:2").is_err());
        assert!(parse_range("1:2:0").is_err());
        assert!(parse_range("a:2:3").is_err());
    }
}
