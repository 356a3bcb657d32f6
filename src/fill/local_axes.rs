//! The donors' own axes, for the PCA of gaps longer than
//! [`LOCAL_AXES_MIN_S`]: positions expressed in a frame that turns with
//! the limb, so that the regression need not learn the segment's rotation
//! (which is not linear in the coordinates). The axes come from the three
//! donors, among the gapped marker's nearest, that move most like one rigid
//! body and span the widest triangle; they are smoothed over a few frames,
//! since three markers' noise turns the axes by noise/size radians, which
//! the marker's distance then multiplies.
//!
//! Measured (`poulaine bench fill`, the corpus's two gait trials, 40
//! windows): single gaps of 0.25, 0.5, 1 and 2 s 1.64 → 1.51, 2.22 → 2.00,
//! 3.81 → 2.55 and 2.50 → 1.86 mm; at 0.1 s the lab's axes stay better
//! (0.91 against 0.93–0.98 mm), hence the threshold.

use nalgebra::{Matrix3, Vector3};

use super::markers::Markers;

/// Gaps at least this long (s) are filled in the donors' axes; shorter
/// ones in the lab's.
pub const LOCAL_AXES_MIN_S: f64 = 0.15;

/// Donors, the nearest first, among which the three are chosen.
pub const CANDIDATES: usize = 5;

/// Smoothing of the axes over time, s (the σ of the moving average).
pub const SMOOTHING_S: f64 = 0.02;

/// Inter-marker distance SD (mm) that halves a triple's score.
pub const RIGIDITY_MM: f64 = 5.0;

/// Below this mean sine of its angle at the first marker, a triple is
/// too flat to give axes.
pub const MIN_SINE: f64 = 0.1;

/// Among `nearest` (donor markers, the nearest to the gapped one first),
/// the three whose triangle is widest (mean sine of the angle at the
/// nearest of them) for how rigid it is (1 + the sum of its three
/// distances' SDs over [`RIGIDITY_MM`]), over the frames `train`; None
/// when fewer than three or every triple is flat.
pub fn rigid_triple(m: &Markers, nearest: &[usize], train: &[usize]) -> Option<[usize; 3]> {
    let cand = &nearest[..nearest.len().min(CANDIDATES)];
    if cand.len() < 3 || train.is_empty() {
        return None;
    }
    let at = |f: usize, d: usize| Vector3::from(m.at(f, d));
    // The SD of each pair's distance, once per pair.
    let n = cand.len();
    let mut sd = vec![0.0; n * n];
    for i in 0..n {
        for j in i + 1..n {
            let d: Vec<f64> = train
                .iter()
                .step_by(8)
                .map(|&f| (at(f, cand[i]) - at(f, cand[j])).norm())
                .collect();
            let mean = d.iter().sum::<f64>() / d.len() as f64;
            let s = (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / d.len() as f64).sqrt();
            sd[i * n + j] = s;
        }
    }
    let mut best: Option<(f64, f64, [usize; 3])> = None;
    for i in 0..n {
        for j in i + 1..n {
            for k in j + 1..n {
                let (a, b, c) = (cand[i], cand[j], cand[k]);
                let frames = train.iter().step_by(16);
                let count = frames.len() as f64;
                let sine = frames
                    .map(|&f| {
                        let (u, v) = (at(f, b) - at(f, a), at(f, c) - at(f, a));
                        u.cross(&v).norm() / (u.norm() * v.norm()).max(1e-9)
                    })
                    .sum::<f64>()
                    / count;
                let rigidity = 1.0 + (sd[i * n + j] + sd[i * n + k] + sd[j * n + k]) / RIGIDITY_MM;
                let score = sine / rigidity;
                if best.is_none_or(|(s, _, _)| score > s) {
                    best = Some((score, sine, [a, b, c]));
                }
            }
        }
    }
    best.filter(|&(_, sine, _)| sine >= MIN_SINE).map(|b| b.2)
}

/// The axes of `triple` at every frame of `frames` (in that order), as
/// the columns of a rotation: x from the first marker to the second, y
/// towards the third in their plane, z = x × y; x and y averaged over
/// the frames within [`SMOOTHING_S`] (σ) where all three are measured,
/// then made orthonormal again. A frame where one is missing (or the three
/// coincide) gets the lab's axes: the PCA never trains or predicts there.
pub fn local_axes(
    m: &Markers,
    triple: [usize; 3],
    frames: std::ops::Range<usize>,
) -> Vec<Matrix3<f64>> {
    let valid = |f: usize| triple.iter().all(|&d| m.is_valid(f, d));
    let at = |f: usize, d: usize| Vector3::from(m.at(f, d));
    let raw: Vec<Option<[Vector3<f64>; 2]>> = frames
        .clone()
        .map(|f| {
            if !valid(f) {
                return None;
            }
            let o = at(f, triple[0]);
            let (u, v) = (at(f, triple[1]) - o, at(f, triple[2]) - o);
            let x = u.try_normalize(1e-9)?;
            let y = (v - x * x.dot(&v)).try_normalize(1e-9)?;
            Some([x, y])
        })
        .collect();
    // A moving average of 2h + 1 frames (σ = √(h(h + 1)/3), the σ of
    // SMOOTHING_S), by running sums: the same work at any width.
    let sigma = SMOOTHING_S * m.rate;
    let half = ((-1.0 + (1.0 + 12.0 * sigma * sigma).sqrt()) / 2.0).round() as usize;
    let n = raw.len();
    let mut sums = vec![[Vector3::zeros(); 2]; n + 1];
    for (i, r) in raw.iter().enumerate() {
        let [a, b] = r.unwrap_or([Vector3::zeros(); 2]);
        sums[i + 1] = [sums[i][0] + a, sums[i][1] + b];
    }
    (0..n)
        .map(|i| {
            if raw[i].is_none() {
                return Matrix3::identity();
            }
            let (a, b) = (i.saturating_sub(half), (i + half + 1).min(n));
            let x = sums[b][0] - sums[a][0];
            let y = sums[b][1] - sums[a][1];
            let Some(x) = x.try_normalize(1e-9) else {
                return Matrix3::identity();
            };
            let Some(y) = (y - x * x.dot(&y)).try_normalize(1e-9) else {
                return Matrix3::identity();
            };
            Matrix3::from_columns(&[x, y, x.cross(&y)])
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Markers 0-2 and 4 on one body turning 1° a frame about a tilted
    /// axis and travelling; marker 3 sliding against them by up to 30 mm.
    fn trial(frames: usize) -> (Vec<[f64; 3]>, Vec<bool>) {
        let body = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(120.0, 10.0, 0.0),
            Vector3::new(20.0, 90.0, 15.0),
            Vector3::new(60.0, 40.0, 5.0),
            Vector3::new(50.0, 30.0, 140.0),
        ];
        let axis = nalgebra::Unit::new_normalize(Vector3::new(0.3, -0.2, 1.0));
        let mut xyz = Vec::new();
        for f in 0..frames {
            let r = nalgebra::Rotation3::from_axis_angle(&axis, (f as f64).to_radians());
            let t = Vector3::new(12.0 * f as f64, 3.0, 900.0);
            for (k, p) in body.iter().enumerate() {
                let slide = if k == 3 {
                    Vector3::new(30.0 * (f as f64 * 0.2).sin(), 0.0, 0.0)
                } else {
                    Vector3::zeros()
                };
                let q = r * (p + slide) + t;
                xyz.push([q.x, q.y, q.z]);
            }
        }
        let valid = vec![true; xyz.len()];
        (xyz, valid)
    }

    fn markers<'a>(xyz: &'a [[f64; 3]], valid: &'a [bool], frames: usize) -> Markers<'a> {
        Markers {
            frames,
            count: 5,
            rate: 100.0,
            xyz,
            valid,
            segments: &[],
        }
    }

    #[test]
    fn the_triple_is_the_rigid_one() {
        let (xyz, valid) = trial(200);
        let m = markers(&xyz, &valid, 200);
        let train: Vec<usize> = (0..200).collect();
        // The sliding marker is among the nearest; it is left out.
        let t = rigid_triple(&m, &[3, 0, 1, 2], &train).unwrap();
        assert!(!t.contains(&3), "{t:?}");
        // Three markers on one line give no axes.
        let line: Vec<[f64; 3]> = (0..200 * 5)
            .map(|i| [(i % 5) as f64 * 50.0, 0.0, (i / 5) as f64])
            .collect();
        let m = markers(&line, &valid, 200);
        assert_eq!(rigid_triple(&m, &[0, 1, 2], &train), None);
    }

    #[test]
    fn a_rigid_markers_local_coordinates_stay_put() {
        let (xyz, valid) = trial(200);
        let m = markers(&xyz, &valid, 200);
        let axes = local_axes(&m, [0, 1, 2], 0..200);
        let local = |f: usize| {
            let r = &axes[f];
            assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-12);
            assert!((r.determinant() - 1.0).abs() < 1e-12);
            let d = Vector3::from(m.at(f, 4)) - Vector3::from(m.at(f, 0));
            r.transpose() * d
        };
        // Away from the ends (where the average is one-sided) the smoothed
        // axes turn with the body: a uniform turn averages to the same turn.
        let first = local(10);
        for f in 10..190 {
            assert!((local(f) - first).norm() < 1e-9, "frame {f}");
        }
        // While the lab's coordinates of that vector move by a lot.
        let lab = |f: usize| Vector3::from(m.at(f, 4)) - Vector3::from(m.at(f, 0));
        assert!((lab(100) - lab(10)).norm() > 50.0);
        // A frame where a triple marker is missing gets the lab's axes.
        let mut v = valid.clone();
        v[50 * 5 + 1] = false;
        let m = markers(&xyz, &v, 200);
        assert_eq!(local_axes(&m, [0, 1, 2], 0..200)[50], Matrix3::identity());
    }
}
