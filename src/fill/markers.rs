//! Marker trajectories as the gap filler sees them: one flat array of
//! positions and one validity flag per sample, decoded once from the C3D
//! and borrowed by every method.

use crate::c3d::C3d;
use crate::capture::is_model_output;

/// Positions (mm or the file's units) of `count` markers over `frames`
/// frames, frame-major: sample (f, m) is at `f * count + m`.
#[derive(Clone, Copy, Debug)]
pub struct Markers<'a> {
    /// Frames.
    pub frames: usize,
    /// Markers.
    pub count: usize,
    /// Frame rate, Hz.
    pub rate: f64,
    /// Positions.
    pub xyz: &'a [[f64; 3]],
    /// Whether each sample was measured (valid, finite).
    pub valid: &'a [bool],
    /// Segment of each marker in the marker set given (`--markerset`), or
    /// empty when none was: rigid donors then come from the data alone.
    pub segments: &'a [Option<u16>],
}

#[cfg(test)]
impl<'a> Markers<'a> {
    /// A trial of `frames` × `count` markers at 100 Hz without a marker
    /// set, as the fill's unit tests build them.
    pub(crate) fn at_100_hz(
        frames: usize,
        count: usize,
        xyz: &'a [[f64; 3]],
        valid: &'a [bool],
    ) -> Markers<'a> {
        Markers {
            frames,
            count,
            rate: 100.0,
            xyz,
            valid,
            segments: &[],
        }
    }
}

impl Markers<'_> {
    /// Position of marker `m` at frame `f` (meaningful only if valid).
    pub fn at(&self, f: usize, m: usize) -> [f64; 3] {
        self.xyz[f * self.count + m]
    }

    /// Whether marker `m` was measured at frame `f`.
    pub fn is_valid(&self, f: usize, m: usize) -> bool {
        self.valid[f * self.count + m]
    }

    /// Whether marker `m` is valid over `frames`.
    pub fn valid_over(&self, m: usize, frames: std::ops::Range<usize>) -> bool {
        frames.into_iter().all(|f| self.is_valid(f, m))
    }
}

/// The owned data behind a [`Markers`]: which C3D points they are, their
/// positions and validity.
#[derive(Clone, Debug)]
pub struct Trajectories {
    /// C3D point index of each marker.
    pub points: Vec<usize>,
    /// Labels without their subject prefix.
    pub labels: Vec<String>,
    /// Frames.
    pub frames: usize,
    /// Frame rate, Hz.
    pub rate: f64,
    /// Positions, frame-major.
    pub xyz: Vec<[f64; 3]>,
    /// Validity, frame-major.
    pub valid: Vec<bool>,
    /// Valid samples whose coordinates are not finite (treated as missing):
    /// (marker, frame).
    pub non_finite: Vec<(usize, usize)>,
    /// Segment of each marker in the marker set, if one was given.
    pub segments: Vec<Option<u16>>,
}

impl Trajectories {
    /// The borrowed view.
    pub fn markers(&self) -> Markers<'_> {
        Markers {
            frames: self.frames,
            count: self.points.len(),
            rate: self.rate,
            xyz: &self.xyz,
            valid: &self.valid,
            segments: &self.segments,
        }
    }
}

/// The trajectories of every point of `c3d` that is not a model output.
pub fn trajectories(c3d: &C3d) -> Trajectories {
    let points: Vec<usize> = (0..c3d.points.count)
        .filter(|&i| !is_model_output(c3d, i))
        .collect();
    let n = points.len();
    let frames = c3d.points.frames;
    let mut xyz = vec![[0.0; 3]; frames * n];
    let mut valid = vec![false; frames * n];
    let mut non_finite = Vec::new();
    for f in 0..frames {
        for (k, &p) in points.iter().enumerate() {
            let s = c3d.points.sample(f, p);
            let v = [f64::from(s[0]), f64::from(s[1]), f64::from(s[2])];
            let finite = v.iter().all(|x| x.is_finite());
            if s[3] >= 0.0 && !finite {
                non_finite.push((k, f));
            }
            xyz[f * n + k] = v;
            valid[f * n + k] = s[3] >= 0.0 && finite;
        }
    }
    Trajectories {
        labels: points
            .iter()
            .map(|&p| c3d.normalised_label(p).to_string())
            .collect(),
        points,
        frames,
        rate: c3d.rate,
        xyz,
        valid,
        non_finite,
        segments: Vec::new(),
    }
}

impl Trajectories {
    /// The trajectories of markers `keep` only (indices into this one).
    pub fn select(&self, keep: &[usize]) -> Trajectories {
        let n = self.points.len();
        let mut xyz = Vec::with_capacity(self.frames * keep.len());
        let mut valid = Vec::with_capacity(self.frames * keep.len());
        for f in 0..self.frames {
            for &k in keep {
                xyz.push(self.xyz[f * n + k]);
                valid.push(self.valid[f * n + k]);
            }
        }
        Trajectories {
            points: keep.iter().map(|&k| self.points[k]).collect(),
            labels: keep.iter().map(|&k| self.labels[k].clone()).collect(),
            frames: self.frames,
            rate: self.rate,
            xyz,
            valid,
            non_finite: Vec::new(),
            segments: if self.segments.is_empty() {
                Vec::new()
            } else {
                keep.iter().map(|&k| self.segments[k]).collect()
            },
        }
    }
}

impl Trajectories {
    /// Assigns each marker its segment in `set` and returns the set's
    /// labels the file lacks.
    pub fn apply_marker_set(&mut self, set: &super::markerset::MarkerSet) -> Vec<String> {
        // `auto`: the built-in set that fits the labels, whose other sets'
        // spellings the file need not have (no labels said to be lacking).
        let auto = set.is_auto();
        let set = set.for_labels(&self.labels);
        let names: Vec<&String> = set.segments.keys().collect();
        self.segments = self
            .labels
            .iter()
            .map(|l| {
                let s = set.segment_of(l)?;
                names.iter().position(|n| n.as_str() == s).map(|i| i as u16)
            })
            .collect();
        if auto {
            return Vec::new();
        }
        set.segments
            .values()
            .flatten()
            .filter(|m| !self.labels.iter().any(|l| l.eq_ignore_ascii_case(m)))
            .cloned()
            .collect()
    }
}
