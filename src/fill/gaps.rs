//! Gaps: runs of missing samples of one marker.

use super::markers::Markers;

/// Frames `first..=last` (0-based data indices) where marker `marker` is
/// missing, with valid samples (or the trial's ends) on both sides.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Gap {
    /// Marker index.
    pub marker: usize,
    /// First missing frame.
    pub first: usize,
    /// Last missing frame (inclusive).
    pub last: usize,
}

impl Gap {
    /// Number of missing frames.
    pub fn len(&self) -> usize {
        self.last - self.first + 1
    }

    /// Never empty; for clippy's `len` without `is_empty` lint.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Whether the gap touches the first or the last frame of the trial.
    pub fn is_edge(&self, frames: usize) -> bool {
        self.first == 0 || self.last + 1 == frames
    }

    /// The frames of the gap.
    pub fn range(&self) -> std::ops::RangeInclusive<usize> {
        self.first..=self.last
    }
}

/// Every gap of every marker, by marker then frame. A marker with no
/// valid sample at all is one gap over the whole trial.
pub fn find_gaps(m: &Markers) -> Vec<Gap> {
    let mut gaps = Vec::new();
    for marker in 0..m.count {
        let mut start = None;
        for f in 0..m.frames {
            match (m.is_valid(f, marker), start) {
                (false, None) => start = Some(f),
                (true, Some(s)) => {
                    gaps.push(Gap {
                        marker,
                        first: s,
                        last: f - 1,
                    });
                    start = None;
                }
                _ => {}
            }
        }
        if let Some(s) = start {
            gaps.push(Gap {
                marker,
                first: s,
                last: m.frames - 1,
            });
        }
    }
    gaps
}
