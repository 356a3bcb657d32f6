//! The plausibility guard: no fill moves faster, or turns harder, than the
//! marker itself is measured to move. Each marker's bounds come from its
//! own measured samples (a high quantile of its frame-to-frame speed and
//! of its second difference, times a margin, plus a floor for the
//! cameras' noise); a fill is checked over its own frames and across its
//! joins with the measured samples at the gap's ends, so a fill that
//! jumps off the last measured sample is caught as well as one that
//! flies apart inside the gap. The cascade refuses a fill that breaks a
//! bound and hands the gap to the next method; the report says which
//! methods were refused, with the peak found against the bound.
//!
//! Why: on a Padova capture with both malleoli missing up to the last
//! frame the PCA once filled them with steps of 60–104 mm a frame (the
//! pelvis moved about 20 mm a frame), and the spike reached the database
//! as a poulaine. A speed bound alone does not catch that on a foot (its
//! swing is fast); the acceleration does: a foot's second difference
//! stays under about 10 mm a frame² at 100 Hz.

use serde::Serialize;

use super::gaps::Gap;
use super::markers::Markers;

/// Quantile of the measured speeds and accelerations taken as the
/// marker's own: high enough to keep its fastest phases (heel strike lasts
/// a few frames a stride, 2–3 % of a walk), low enough that one measured
/// spike (a swapped label for a frame: two steps and three second
/// differences) does not set the bound on a trial of 400 frames or more.
pub const QUANTILE: f64 = 0.99;
/// Margin on the measured speed quantile.
pub const SPEED_MARGIN: f64 = 1.5;
/// Margin on the measured acceleration quantile (the fills carry their
/// donors' noise, whose second difference is √6 times its SD).
pub const ACCEL_MARGIN: f64 = 2.0;
/// Floor added to the speed bound, mm a frame: a marker measured still
/// still gets a bound its noise-carrying fill can meet.
pub const SPEED_FLOOR_MM: f64 = 2.0;
/// Floor added to the acceleration bound, mm a frame²: fills from donors
/// carry the donors' noise, turned by a lever arm (a rigid fill of a
/// pelvis marker from three donors on the 0.5 mm-noise fixtures peaks at
/// 10.8 mm a frame² where the marker's measured 99th percentile is 3.7);
/// a jump is tens of mm a frame².
pub const ACCEL_FLOOR_MM: f64 = 5.0;
/// Measured steps a marker needs for bounds of its own; one measured less
/// often gets the fastest bounds of the trial's other markers.
pub const MIN_SAMPLES: usize = 20;

/// Bounds of one marker, mm a frame and mm a frame².
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    /// Largest plausible frame-to-frame displacement.
    pub speed: f64,
    /// Largest plausible second difference.
    pub accel: f64,
}

/// What the guard found on a refused fill, in mm/s and mm/s² (the
/// report's units; bounds in the same).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Implausible {
    /// Peak speed of the fill, its joins included, mm/s.
    pub peak_speed_mm_s: f64,
    /// The marker's speed bound, mm/s.
    pub speed_bound_mm_s: f64,
    /// Peak acceleration of the fill, its joins included, mm/s².
    pub peak_accel_mm_s2: f64,
    /// The marker's acceleration bound, mm/s².
    pub accel_bound_mm_s2: f64,
    /// Data index of the frame where the first broken bound peaks.
    pub frame: usize,
}

impl std::fmt::Display for Implausible {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let speed = self.peak_speed_mm_s > self.speed_bound_mm_s;
        let accel = self.peak_accel_mm_s2 > self.accel_bound_mm_s2;
        let mut parts = Vec::new();
        if speed || !accel {
            parts.push(format!(
                "peak speed {:.0} mm/s against a bound of {:.0}",
                self.peak_speed_mm_s, self.speed_bound_mm_s
            ));
        }
        if accel || !speed {
            parts.push(format!(
                "peak acceleration {:.0} mm/s² against a bound of {:.0}",
                self.peak_accel_mm_s2, self.accel_bound_mm_s2
            ));
        }
        write!(
            f,
            "implausible fill: {} (the marker's measured samples, quantile {QUANTILE}, margins {SPEED_MARGIN}/{ACCEL_MARGIN})",
            parts.join(", ")
        )
    }
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// The `q` quantile of `x` (reordered in place), by the nearest rank.
fn quantile(x: &mut [f64], q: f64) -> f64 {
    let i = ((x.len() as f64 * q).ceil() as usize).clamp(1, x.len()) - 1;
    *x.select_nth_unstable_by(i, f64::total_cmp).1
}

/// The quantiles of `marker`'s measured speed and acceleration (steps and
/// second differences over consecutive measured frames), None with fewer
/// than [`MIN_SAMPLES`] measured steps.
pub fn measured_quantiles(m: &Markers, marker: usize) -> Option<(f64, f64)> {
    let mut speeds = Vec::new();
    let mut accels = Vec::new();
    for f in 1..m.frames {
        if !(m.is_valid(f, marker) && m.is_valid(f - 1, marker)) {
            continue;
        }
        let (p, q) = (m.at(f, marker), m.at(f - 1, marker));
        let v = norm(sub(p, q));
        if !v.is_finite() {
            continue;
        }
        speeds.push(v);
        if f >= 2 && m.is_valid(f - 2, marker) {
            let r = m.at(f - 2, marker);
            let a = norm([0, 1, 2].map(|k| p[k] - 2.0 * q[k] + r[k]));
            if a.is_finite() {
                accels.push(a);
            }
        }
    }
    if speeds.len() < MIN_SAMPLES || accels.is_empty() {
        return None;
    }
    Some((
        quantile(&mut speeds, QUANTILE),
        quantile(&mut accels, QUANTILE),
    ))
}

/// Every marker's bounds: its measured quantiles times the margins, plus
/// the floors; a marker measured too little gets the largest bounds of
/// the others (the fastest marker of the trial), and with none measured
/// enough, no bound at all (infinite).
pub fn bounds(m: &Markers) -> Vec<Bounds> {
    bounds_for(m, |_| true)
}

/// [`bounds`] for the markers `wanted` says (the gapped ones, for the
/// cascade), the same figures: the others' bounds are measured only when
/// a wanted marker, measured too little, needs the fallback from them,
/// and are otherwise the wanted markers' fallback (never read). Why: the
/// quantiles of every marker were a tenth of a trial's fill with three
/// gapped markers.
pub fn bounds_for(m: &Markers, wanted: impl Fn(usize) -> bool) -> Vec<Bounds> {
    let own_of = |k: usize| {
        measured_quantiles(m, k).map(|(v, a)| Bounds {
            speed: SPEED_MARGIN * v + SPEED_FLOOR_MM,
            accel: ACCEL_MARGIN * a + ACCEL_FLOOR_MM,
        })
    };
    let mut own: Vec<Option<Bounds>> = (0..m.count)
        .map(|k| if wanted(k) { own_of(k) } else { None })
        .collect();
    let needs_fallback = (0..m.count).any(|k| wanted(k) && own[k].is_none());
    if needs_fallback {
        for (k, b) in own.iter_mut().enumerate() {
            if !wanted(k) {
                *b = own_of(k);
            }
        }
    }
    let fallback = own.iter().flatten().fold(None, |acc: Option<Bounds>, b| {
        Some(match acc {
            None => *b,
            Some(a) => Bounds {
                speed: a.speed.max(b.speed),
                accel: a.accel.max(b.accel),
            },
        })
    });
    let unbounded = Bounds {
        speed: f64::INFINITY,
        accel: f64::INFINITY,
    };
    own.into_iter()
        .map(|b| b.or(fallback).unwrap_or(unbounded))
        .collect()
}

/// Checks the fill `p` of `gap` against `b`, over the fill and its joins
/// with the (up to two) measured samples on each side: Ok with the peaks
/// found, or what broke the bounds. A non-finite position always breaks
/// them.
pub fn check(m: &Markers, gap: &Gap, p: &[[f64; 3]], b: &Bounds) -> Result<(), Implausible> {
    // The sequence: measured samples before (up to two, contiguous), the
    // fill, measured samples after (up to two).
    let measured = |f: usize| m.is_valid(f, gap.marker).then(|| m.at(f, gap.marker));
    let mut seq: Vec<(usize, [f64; 3])> = Vec::with_capacity(p.len() + 4);
    let before: Vec<usize> = (1..=2)
        .filter_map(|k| gap.first.checked_sub(k))
        .take_while(|&f| m.is_valid(f, gap.marker))
        .collect();
    for &f in before.iter().rev() {
        if let Some(q) = measured(f) {
            seq.push((f, q));
        }
    }
    seq.extend(gap.range().zip(p.iter().copied()));
    for f in (gap.last + 1..m.frames).take(2) {
        match measured(f) {
            Some(q) => seq.push((f, q)),
            None => break,
        }
    }
    let (mut peak_v, mut at_v) = (0.0f64, gap.first);
    let (mut peak_a, mut at_a) = (0.0f64, gap.first);
    let mut finite = true;
    for i in 1..seq.len() {
        let v = norm(sub(seq[i].1, seq[i - 1].1));
        if !v.is_finite() {
            finite = false;
        } else if v > peak_v {
            (peak_v, at_v) = (v, seq[i].0);
        }
        if i >= 2 {
            let (x, y, z) = (seq[i].1, seq[i - 1].1, seq[i - 2].1);
            let a = norm([0, 1, 2].map(|k| x[k] - 2.0 * y[k] + z[k]));
            if !a.is_finite() {
                finite = false;
            } else if a > peak_a {
                (peak_a, at_a) = (a, seq[i - 1].0);
            }
        }
    }
    if finite && peak_v <= b.speed && peak_a <= b.accel {
        return Ok(());
    }
    let (r, r2) = (m.rate, m.rate * m.rate);
    Err(Implausible {
        peak_speed_mm_s: if finite { peak_v * r } else { f64::INFINITY },
        speed_bound_mm_s: b.speed * r,
        peak_accel_mm_s2: if finite { peak_a * r2 } else { f64::INFINITY },
        accel_bound_mm_s2: b.accel * r2,
        frame: if peak_v > b.speed { at_v } else { at_a },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One marker on a circle of 100 mm at 0.05 rad a frame (5 mm a
    /// frame, 0.25 mm a frame² exactly), 400 frames.
    fn circle() -> (Vec<[f64; 3]>, Vec<bool>) {
        let xyz: Vec<[f64; 3]> = (0..400)
            .map(|f| {
                let t = f as f64 * 0.05;
                [100.0 * t.cos(), 100.0 * t.sin(), 0.0]
            })
            .collect();
        (xyz, vec![true; 400])
    }

    fn markers<'a>(xyz: &'a [[f64; 3]], valid: &'a [bool]) -> Markers<'a> {
        Markers {
            frames: xyz.len(),
            count: 1,
            rate: 100.0,
            xyz,
            valid,
            segments: &[],
        }
    }

    #[test]
    fn bounds_are_the_measured_motion_times_the_margins() {
        let (xyz, valid) = circle();
        let m = markers(&xyz, &valid);
        let b = bounds(&m)[0];
        // Chord 2·100·sin(0.025), second difference 100·(2 - 2cos 0.05).
        let v = 200.0 * 0.025f64.sin();
        let a = 100.0 * (2.0 - 2.0 * 0.05f64.cos());
        assert!((b.speed - (SPEED_MARGIN * v + SPEED_FLOOR_MM)).abs() < 1e-9);
        assert!((b.accel - (ACCEL_MARGIN * a + ACCEL_FLOOR_MM)).abs() < 1e-9);
        // One measured spike of 80 mm does not raise them (the quantile).
        let mut spiked = xyz.clone();
        spiked[100][2] += 80.0;
        let s = bounds(&markers(&spiked, &valid))[0];
        assert!((s.speed - b.speed).abs() < 1e-9 && (s.accel - b.accel).abs() < 1e-9);
    }

    #[test]
    fn a_fill_that_follows_the_motion_passes_and_one_that_jumps_is_refused() {
        let (xyz, mut valid) = circle();
        // The marker missing from frame 350 to the end.
        for v in &mut valid[350..] {
            *v = false;
        }
        let m = markers(&xyz, &valid);
        let b = bounds(&m)[0];
        let gap = Gap {
            marker: 0,
            first: 350,
            last: 399,
        };
        // The truth passes.
        assert_eq!(check(&m, &gap, &xyz[350..], &b), Ok(()));
        // The truth 30 mm off from the first filled frame: a jump at the
        // join with the measured samples, caught by the speed.
        let off: Vec<[f64; 3]> = xyz[350..].iter().map(|p| [p[0], p[1], 30.0]).collect();
        let e = check(&m, &gap, &off, &b).unwrap_err();
        assert_eq!(e.frame, 350);
        assert!(
            (e.peak_speed_mm_s - 100.0 * 30.0f64.hypot(5.0)).abs() < 1.0,
            "{e:?}"
        );
        // A fill at the marker's own speed but turning back every frame:
        // no faster than the marker, caught by the acceleration.
        let zigzag: Vec<[f64; 3]> = (0..50)
            .map(|i| {
                let p = xyz[349];
                [p[0], p[1], if i % 2 == 0 { 2.5 } else { -2.5 }]
            })
            .collect();
        let e = check(&m, &gap, &zigzag, &b).unwrap_err();
        assert!(e.peak_speed_mm_s <= e.speed_bound_mm_s, "{e:?}");
        assert!(e.peak_accel_mm_s2 > e.accel_bound_mm_s2, "{e:?}");
        assert!(e.to_string().contains("acceleration"), "{e}");
        // A non-finite position never passes.
        let mut nan = xyz[350..].to_vec();
        nan[10][0] = f64::NAN;
        assert!(check(&m, &gap, &nan, &b).is_err());
    }

    #[test]
    fn a_marker_measured_too_little_gets_the_fastest_others_bounds() {
        let (xyz1, _) = circle();
        // Two markers: 0 the circle, 1 the circle at twice the radius but
        // measured on 10 frames only.
        let mut xyz = Vec::new();
        let mut valid = Vec::new();
        for (f, p) in xyz1.iter().enumerate() {
            xyz.push(*p);
            xyz.push([2.0 * p[0], 2.0 * p[1], 0.0]);
            valid.push(true);
            valid.push(f < 10);
        }
        let m = Markers {
            count: 2,
            frames: 400,
            ..markers(&xyz, &valid)
        };
        let b = bounds(&m);
        assert_eq!(b[1], b[0]);
        assert!(measured_quantiles(&m, 1).is_none());
    }
}
