//! Rigid body: the gapped marker moves with at least three donors of its
//! segment. Donors are the markers whose distance to it stays constant
//! (standard deviation under [`RIGID_SD_MM`] over the frames where both
//! are seen), so no marker set is needed; each frame of the gap gets the
//! least-squares rigid motion (Kabsch, by SVD) of the donors from a
//! reference frame, applied to the marker's position there. Interior gaps
//! use the frames just before and just after as references and blend the
//! two predictions linearly across the gap, so the fill meets the measured
//! samples at both ends.

use nalgebra::{Matrix3, Vector3};

use super::Refusal;
use super::gaps::Gap;
use super::markers::Markers;

/// Largest standard deviation of a donor's distance to the marker, mm.
pub const RIGID_SD_MM: f64 = 2.5;
/// Donors used at most (the most rigid).
pub const MAX_DONORS: usize = 5;

type V3 = Vector3<f64>;

fn v(p: [f64; 3]) -> V3 {
    V3::new(p[0], p[1], p[2])
}

/// Frames a distance's standard deviation is taken on, at least: every
/// frame of a shorter trial, about this many spread over a longer one (the
/// skin's motion repeats each cycle: on the corpus evaluation the donors
/// and errors are those of every frame, in a quarter of the time).
pub const SD_FRAMES: usize = 120;

/// Standard deviation of the distance between markers `a` and `b` over
/// about [`SD_FRAMES`] frames spread over the trial, those where both are
/// measured; over every frame when fewer than 10 of those are (two
/// markers seen together only now and then), and None with fewer than 10
/// even then.
pub fn distance_sd(m: &Markers, a: usize, b: usize) -> Option<f64> {
    distance_sd_under(m, a, b, f64::INFINITY)
}

/// [`distance_sd`] when it is under `limit`, else None: the same value,
/// found without reading every frame of the pairs that are far from
/// rigid. A subset of k of the n frames bounds the whole's variance from
/// below (n·var ≥ Σ over the subset of (d − whole's mean)² ≥ k·var of the
/// subset), so once k·var_k / n_max exceeds limit² (n_max the frames the
/// pass could count, a margin for rounding) the pair is over the limit
/// whatever the remaining frames say. Only from 10 frames on, where the
/// pass is sure to give a value (fewer, and every frame is searched
/// instead). The cascade's rigid probes ask this for every candidate
/// donor of every probe, most of them on other segments.
pub fn distance_sd_under(m: &Markers, a: usize, b: usize, limit: f64) -> Option<f64> {
    let stride = (m.frames / SD_FRAMES).max(1);
    match distance_sd_every_under(m, a, b, stride, limit) {
        Pass::TooFew if stride > 1 => distance_sd_every_under(m, a, b, 1, limit).under(limit),
        pass => pass.under(limit),
    }
}

/// What a pass of [`distance_sd_every_under`] found.
enum Pass {
    /// The standard deviation, over every frame of the pass.
    Sd(f64),
    /// Over the limit, known before the pass's end.
    Over,
    /// Fewer than 10 frames with both measured.
    TooFew,
}

impl Pass {
    /// The deviation if the pass gave one under `limit`.
    fn under(self, limit: f64) -> Option<f64> {
        match self {
            Pass::Sd(sd) => (sd < limit).then_some(sd),
            Pass::Over | Pass::TooFew => None,
        }
    }
}

/// The deviation of the distance between `a` and `b` over every
/// `stride`-th frame where both are measured, stopping once the frames
/// read prove it over `limit` (see [`distance_sd_under`]).
fn distance_sd_every_under(m: &Markers, a: usize, b: usize, stride: usize, limit: f64) -> Pass {
    let stride = stride.max(1);
    let most = m.frames.div_ceil(stride) as f64;
    let bound = limit * limit * (1.0 + 1e-6) + 1e-6;
    let (mut n, mut s, mut s2) = (0usize, 0.0, 0.0);
    for f in (0..m.frames).step_by(stride) {
        if m.is_valid(f, a) && m.is_valid(f, b) {
            let d = (v(m.at(f, a)) - v(m.at(f, b))).norm();
            n += 1;
            s += d;
            s2 += d * d;
            if n >= 10 && n % 4 == 0 {
                let mean = s / n as f64;
                let var = s2 / n as f64 - mean * mean;
                if n as f64 * var / most > bound {
                    return Pass::Over;
                }
            }
        }
    }
    if n < 10 {
        return Pass::TooFew;
    }
    let mean = s / n as f64;
    Pass::Sd((s2 / n as f64 - mean * mean).max(0.0).sqrt())
}

/// The rigid motion (R, t) that best maps points `from` onto `to`.
pub fn kabsch(from: &[V3], to: &[V3]) -> (Matrix3<f64>, V3) {
    let n = from.len() as f64;
    let cf = from.iter().sum::<V3>() / n;
    let ct = to.iter().sum::<V3>() / n;
    let mut h = Matrix3::zeros();
    for (a, b) in from.iter().zip(to) {
        h += (a - cf) * (b - ct).transpose();
    }
    let svd = h.svd(true, true);
    let (Some(u), Some(vt)) = (svd.u, svd.v_t) else {
        return (Matrix3::identity(), ct - cf);
    };
    let mut d = Matrix3::identity();
    if (vt.transpose() * u.transpose()).determinant() < 0.0 {
        d[(2, 2)] = -1.0;
    }
    let r = vt.transpose() * d * u.transpose();
    (r, ct - r * cf)
}

/// Donors of the gap's marker measured through the gap and at the
/// references, rigid with it and with each other, most rigid first.
pub fn rigid_donors(m: &Markers, gap: &Gap, references: &[usize]) -> Vec<usize> {
    let span = gap.first..gap.last + 1;
    // With a marker set, the donors are the marker's segment mates (still
    // checked for rigidity, with the margin of skin motion); without one,
    // any marker rigid with it.
    let segment = m.segments.get(gap.marker).copied().flatten();
    let limit = if segment.is_some() {
        2.0 * RIGID_SD_MM
    } else {
        RIGID_SD_MM
    };
    let mut donors: Vec<(f64, usize)> = (0..m.count)
        .filter(|&d| d != gap.marker)
        .filter(|&d| segment.is_none() || m.segments.get(d).copied().flatten() == segment)
        .filter(|&d| m.valid_over(d, span.clone()) && references.iter().all(|&r| m.is_valid(r, d)))
        .filter_map(|d| Some((distance_sd_under(m, gap.marker, d, limit)?, d)))
        .collect();
    donors.sort_by(|a, b| a.0.total_cmp(&b.0));
    // The donors must be rigid with each other too: a marker on a hinge
    // axis (the lateral knee marker) keeps its distance to both segments,
    // which do not move together.
    let mut chosen: Vec<usize> = Vec::new();
    for (_, d) in donors {
        if chosen.len() == MAX_DONORS {
            break;
        }
        if chosen
            .iter()
            .all(|&c| distance_sd_under(m, c, d, limit).is_some())
        {
            chosen.push(d);
        }
    }
    chosen
}

/// Fills `gap` by rigid-body motion of its donors, returning the positions
/// and the donors used.
pub fn fill_rigid(m: &Markers, gap: &Gap) -> Result<(Vec<[f64; 3]>, Vec<usize>), Refusal> {
    let before = gap.first.checked_sub(1);
    let after = (gap.last + 1 < m.frames).then_some(gap.last + 1);
    let references: Vec<usize> = before.into_iter().chain(after).collect();
    if references.is_empty() {
        return Err(Refusal::NoValidSample);
    }
    let donors = rigid_donors(m, gap, &references);
    if donors.len() < 3 {
        return Err(Refusal::TooFewDonors);
    }
    let predict = |reference: usize, f: usize| -> V3 {
        let from: Vec<V3> = donors.iter().map(|&d| v(m.at(reference, d))).collect();
        let to: Vec<V3> = donors.iter().map(|&d| v(m.at(f, d))).collect();
        let (r, t) = kabsch(&from, &to);
        r * v(m.at(reference, gap.marker)) + t
    };
    let out = gap
        .range()
        .map(|f| {
            let p = match (before, after) {
                (Some(a), Some(b)) => {
                    let w = (f - a) as f64 / (b - a) as f64;
                    predict(a, f) * (1.0 - w) + predict(b, f) * w
                }
                (Some(a), None) | (None, Some(a)) => predict(a, f),
                (None, None) => V3::zeros(),
            };
            [p.x, p.y, p.z]
        })
        .collect();
    Ok((out, donors))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kabsch_recovers_a_rotation_and_translation() {
        let r = nalgebra::Rotation3::from_euler_angles(0.3, -0.2, 1.1).into_inner();
        let t = V3::new(10.0, -4.0, 2.5);
        let from = [
            V3::new(0.0, 0.0, 0.0),
            V3::new(100.0, 0.0, 0.0),
            V3::new(0.0, 80.0, 0.0),
            V3::new(10.0, 20.0, 50.0),
        ];
        let to: Vec<V3> = from.iter().map(|p| r * p + t).collect();
        let (r2, t2) = kabsch(&from, &to);
        assert!((r2 - r).norm() < 1e-12 && (t2 - t).norm() < 1e-9);
    }

    #[test]
    fn the_early_stop_gives_distance_sd_under_every_limit() {
        // Pairs whose distance varies little, then a lot late in the
        // trial (the first frames alone would call them rigid), or a lot
        // first and little after (the first frames alone would call them
        // loose), by amounts from none to 20 mm, with gaps: under every
        // limit the early stop answers what the whole pass does.
        let mut rng = crate::rng::Rng::new(9);
        for trial in 0..40 {
            let (frames, count) = (150 + 40 * trial, 6);
            let mut xyz = vec![[0.0; 3]; frames * count];
            let mut valid = vec![true; frames * count];
            let late = rng.uniform() * frames as f64;
            for f in 0..frames {
                for k in 0..count {
                    // Calm then wobbling on even trials, the reverse on odd
                    // ones (a partial variance above the whole's).
                    let early = (f as f64) < late;
                    let wobble = if early == (trial % 2 == 0) {
                        0.5
                    } else {
                        4.0 * k as f64
                    };
                    xyz[f * count + k] = [
                        f as f64 + 60.0 * k as f64 + wobble * (rng.uniform() - 0.5),
                        10.0 * k as f64,
                        0.0,
                    ];
                    valid[f * count + k] = rng.uniform() > 0.1 * (k % 3) as f64;
                }
            }
            let m = Markers::at_100_hz(frames, count, &xyz, &valid);
            for a in 0..count {
                for b in 0..count {
                    let whole = distance_sd(&m, a, b);
                    for limit in [0.1, 0.3, 1.0, 2.5, 5.0, 10.0, 40.0] {
                        assert_eq!(
                            distance_sd_under(&m, a, b, limit),
                            whole.filter(|&sd| sd < limit),
                            "trial {trial}, markers {a} and {b}, limit {limit}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn markers_seen_together_rarely_still_get_a_distance_sd() {
        // 3,000 frames (a stride of 25): marker 1 is measured only on 40
        // frames off the stride's grid, its distance to marker 0 varying
        // by ±1 mm.
        let frames = 3_000;
        let mut xyz = vec![[0.0; 3]; frames * 2];
        let mut valid = vec![false; frames * 2];
        for f in 0..frames {
            xyz[2 * f] = [f as f64, 0.0, 0.0];
            valid[2 * f] = true;
        }
        for j in 0..40 {
            let f = 70 * j + 7;
            let wobble = if j % 2 == 0 { 1.0 } else { -1.0 };
            xyz[2 * f + 1] = [f as f64 + 50.0 + wobble, 0.0, 0.0];
            valid[2 * f + 1] = true;
        }
        let m = Markers {
            frames,
            count: 2,
            rate: 100.0,
            xyz: &xyz,
            valid: &valid,
            segments: &[],
        };
        assert!(matches!(
            distance_sd_every_under(&m, 0, 1, 25, f64::INFINITY),
            Pass::TooFew
        ));
        let sd = distance_sd(&m, 0, 1).expect("every frame is searched");
        assert!((sd - 1.0).abs() < 1e-9, "{sd}");
        assert_eq!(distance_sd_under(&m, 0, 1, 2.5), Some(sd));
        assert_eq!(distance_sd_under(&m, 0, 1, 0.5), None);
        // Fewer than 10 frames together even then: no SD.
        let mut sparse = valid.clone();
        for j in 9..40 {
            sparse[2 * (70 * j + 7) + 1] = false;
        }
        let m = Markers {
            valid: &sparse,
            ..m
        };
        assert_eq!(distance_sd(&m, 0, 1), None);
        assert_eq!(distance_sd_under(&m, 0, 1, 100.0), None);
    }
}
