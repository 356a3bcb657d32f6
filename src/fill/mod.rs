//! Reconstruction of occluded markers (`poulaine fill`).
//!
//! A cascade of methods, one file each: [`spline`] for short gaps,
//! [`rigid`] body from donors of the marker's segment, [`pattern`] of a
//! correlated donor, [`pca`] low-rank reconstruction from all markers. Per
//! gap, [`cascade`] picks the method with the lowest error expected for
//! that gap, measured on the trial itself by hiding measured stretches of
//! the same length of the same marker nearby and filling them. Gaps
//! touching the trial's start or end get donor methods only, never a held
//! value. Measured samples are never changed; every gap is reported.

pub mod cascade;
pub mod evaluate;
pub mod file;
pub mod gaps;
pub mod guard;
pub mod local_axes;
pub mod markers;
pub use crate::markerset;
pub mod pattern;
pub mod pca;
pub mod probes;
pub mod report;
pub mod rigid;
pub mod self_test;
pub mod spline;

use serde::Serialize;

pub use cascade::{FillOptions, GapFill, fill};
pub use gaps::{Gap, find_gaps};
pub use markers::{Markers, Trajectories, trajectories};

use crate::c3d::C3d;

/// A reconstruction method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Natural cubic spline through the neighbours.
    Spline,
    /// Rigid-body motion of donors on the same segment.
    Rigid,
    /// Shape of the best-correlated donor's trajectory.
    Pattern,
    /// Principal component regression on all markers.
    Pca,
}

impl Method {
    /// Every method, in cascade order.
    pub const ALL: [Method; 4] = [Method::Spline, Method::Rigid, Method::Pattern, Method::Pca];

    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Method::Spline => "spline",
            Method::Rigid => "rigid",
            Method::Pattern => "pattern",
            Method::Pca => "pca",
        }
    }

    /// Parses a name of [`Method::name`].
    pub fn parse(s: &str) -> Option<Method> {
        Method::ALL.into_iter().find(|m| m.name() == s.trim())
    }

    /// Fills `gap` with this method: positions and donors.
    pub fn run(self, m: &Markers, gap: &Gap) -> Result<(Vec<[f64; 3]>, Vec<usize>), Refusal> {
        match self {
            Method::Spline => spline::fill_spline(m, gap).map(|p| (p, Vec::new())),
            Method::Rigid => rigid::fill_rigid(m, gap),
            Method::Pattern => pattern::fill_pattern(m, gap),
            Method::Pca => pca::fill_pca(m, gap),
        }
    }

    /// Whether the cascade may average this method's fill with another's
    /// (measured by `poulaine bench fill`: with pattern in the pair the
    /// average was worse, so pattern never blends).
    pub fn blends(self) -> bool {
        self != Method::Pattern
    }

    /// Whether the method uses other markers (the only kind allowed at the
    /// trial's edges).
    pub fn uses_donors(self) -> bool {
        self != Method::Spline
    }
}

/// Why a method, or the whole cascade, left a gap missing.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Refusal {
    /// The gap touches the trial's start or end.
    #[error("touches the start or end of the trial (no measured samples on one side)")]
    Edge,
    /// Not enough measured samples next to the gap.
    #[error("too few measured samples next to the gap")]
    TooFewNeighbours,
    /// Not enough donors measured through the gap.
    #[error("too few donor markers measured through the gap")]
    TooFewDonors,
    /// The marker has no measured sample at all.
    #[error("the marker has no measured sample")]
    NoValidSample,
    /// The gap is longer than `--max-gap`.
    #[error("longer than the maximum gap of {max_s} s")]
    TooLong {
        /// The maximum, s.
        max_s: f64,
    },
    /// No method could fill it; the reasons of each.
    #[error("no method could fill it ({0})")]
    NoMethod(String),
}

/// `base(f)` over the gap's frames plus an offset interpolated linearly
/// from `e0` at frame `a` to `e1` at frame `b`: how the donor methods meet
/// the measured samples at both ends of a gap.
pub fn blend_to_ends(
    gap: &Gap,
    (a, e0): (usize, [f64; 3]),
    (b, e1): (usize, [f64; 3]),
    base: impl Fn(usize) -> [f64; 3],
) -> Vec<[f64; 3]> {
    gap.range()
        .map(|f| {
            let w = if b > a {
                (f as f64 - a as f64) / (b - a) as f64
            } else {
                0.0
            };
            let p = base(f);
            [0, 1, 2].map(|k| p[k] + e0[k] * (1.0 - w) + e1[k] * w)
        })
        .collect()
}

/// Writes the filled samples of `fills` into `c3d` (coordinates, residual
/// 0, no camera); measured and unfilled samples are left as they are.
pub fn apply(c3d: &mut C3d, t: &Trajectories, fills: &[GapFill]) {
    for g in fills {
        let Some(filled) = &g.filled else { continue };
        let point = t.points[g.gap.marker];
        for (p, f) in filled.positions.iter().zip(g.gap.range()) {
            let i = c3d.points.index(f, point);
            c3d.points.values[i] = p[0] as f32;
            c3d.points.values[i + 1] = p[1] as f32;
            c3d.points.values[i + 2] = p[2] as f32;
            c3d.points.values[i + 3] = 0.0;
            c3d.points.camera_masks[f * c3d.points.count + point] = 0;
        }
    }
}
