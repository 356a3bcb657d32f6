//! Treadmill walks. The belt carries each stance foot backward at its
//! speed, so the pelvis stays where it is in the lab while the walk is an
//! overground one seen from a frame that moves with the belt. Adding the
//! belt's travel since the first frame to every marker gives that
//! overground walk back, exactly: the poulaine (the ankle relative to the
//! mid-hip, the same at every frame whatever is added to both) is
//! unchanged, and the step length, the speed and the line of travel come
//! out as on the ground, with no other stage knowing.

use super::V3;
use super::input::GaitInput;

/// What the belt does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Belt {
    /// The belt's speed, m/s, as the treadmill's controller gave it.
    Speed(f64),
    /// Measured from the foot markers ([`measured_belt_velocity`]).
    Auto,
}

/// Most the mid-pelvis may move horizontally over a capture, mm, for it to
/// be taken for a treadmill walk ([`looks_like_treadmill`]): about a third
/// of the shortest overground stride, and more than a subject drifts on a
/// belt.
pub const TREADMILL_PELVIS_RANGE_MM: f64 = 250.0;

/// Least horizontal sweep of each ankle marker over a capture, mm, for a
/// still pelvis to be a treadmill walk rather than a standing (static)
/// trial: the feet of the slowest treadmill walks sweep about 500 mm.
pub const TREADMILL_FOOT_SWEEP_MM: f64 = 300.0;

/// Whether capture `g` (lab vertical `up`) is a treadmill walk: its
/// mid-pelvis stays within [`TREADMILL_PELVIS_RANGE_MM`] horizontally
/// while both ankles sweep at least [`TREADMILL_FOOT_SWEEP_MM`] and the
/// capture lasts two seconds or more. Returns the pelvis's range and the
/// feet's smaller sweep (mm) when it is, for the note that says so.
pub fn looks_like_treadmill(g: &GaitInput, up: V3) -> Option<(f64, f64)> {
    if (g.frames as f64) < 2.0 * g.rate {
        return None;
    }
    let (pelvis, feet) = horizontal_motion(g, up)?;
    (pelvis <= TREADMILL_PELVIS_RANGE_MM && feet >= TREADMILL_FOOT_SWEEP_MM)
        .then_some((pelvis, feet))
}

/// How far capture `g`'s mid-pelvis (LASI, RASI) and ankles (LANK, RANK,
/// the smaller of the two) move horizontally over the capture, mm: twice
/// the 98th percentile of their distance from their mean position (a few
/// frames of a mislabelled marker do not count). None without them.
pub fn horizontal_motion(g: &GaitInput, up: V3) -> Option<(f64, f64)> {
    let horizontal = |v: V3| v - up * v.dot(&up);
    let series = |roles: &[&str]| -> Vec<V3> {
        (0..g.frames)
            .filter_map(|f| {
                let p: Vec<V3> = roles.iter().filter_map(|r| g.at(r, f)).collect();
                (p.len() == roles.len()).then(|| horizontal(p.iter().sum::<V3>() / p.len() as f64))
            })
            .collect()
    };
    // The largest horizontal distance of a series from its mean, doubled:
    // its range whichever way it moves.
    let range = |v: &[V3]| -> Option<f64> {
        if v.len() < 10 {
            return None;
        }
        let mean = v.iter().sum::<V3>() / v.len() as f64;
        let mut d: Vec<f64> = v.iter().map(|p| (p - mean).norm()).collect();
        d.sort_by(f64::total_cmp);
        Some(2.0 * d[(d.len() - 1) * 98 / 100])
    };
    let pelvis = range(&series(&["LASI", "RASI"]))?;
    let feet = range(&series(&["LANK"]))?.min(range(&series(&["RANK"]))?);
    Some((pelvis, feet))
}

/// Least speed a belt is taken to run at, mm/s: below, the feet's
/// motion says nothing about a direction.
pub const MIN_BELT_MM_S: f64 = 50.0;

/// Radius of the velocity neighbourhoods [`measured_belt_velocity`]
/// counts, mm/s.
pub const MODE_RADIUS_MM_S: f64 = 20.0;

/// Half the time over which [`measured_belt_velocity`] differentiates, s.
pub const SPAN_S: f64 = 0.05;

/// Mean shifts after the densest neighbourhood is found.
const MEAN_SHIFTS: usize = 5;

/// Most foot-marker velocities [`measured_belt_velocity`] looks at.
const MAX_VELOCITIES: usize = 24_000;

/// Foot markers whose velocity shows the belt's: each rests on the belt,
/// and so moves with it, for part of every stance (the heel from strike to
/// heel off, the toe from foot flat to foot off, the ankle while the foot
/// is flat).
const FOOT_ROLES: [&str; 6] = ["LANK", "RANK", "LHEE", "RHEE", "LTOE", "RTOE"];

/// The belt's velocity (mm/s, lab frame, horizontal to `up`) measured from
/// the foot markers: the most common of their horizontal velocities (the
/// centre of the densest [`MODE_RADIUS_MM_S`] neighbourhood, then the
/// mean of that neighbourhood), since each rests on the belt for a while
/// in every stance. No single marker is still for half the cycle (the
/// ankle only while the foot is flat, a third of it), so a median would
/// not do: on a fixture walk it gave 0.41 m/s for a 0.60 m/s belt. None
/// without foot markers, or when that velocity is slower than
/// [`MIN_BELT_MM_S`].
pub fn measured_belt_velocity(g: &GaitInput, up: V3) -> Option<V3> {
    let mut velocities: Vec<V3> = Vec::new();
    // At most about MAX_VELOCITIES of them over the trial: a 70,000-frame
    // capture costs what a 4,000-frame one does.
    let frames = g.frames.max(1);
    let stride = (frames * FOOT_ROLES.len() / MAX_VELOCITIES).max(1);
    // Differences over ±SPAN_S: the noise of a 2-frame difference (35 mm/s
    // for 0.5 mm of noise at 100 Hz) would blur the mode, and a foot rests
    // on the belt for longer than 2 × SPAN_S in each stance.
    let half = ((SPAN_S * g.rate).round() as usize).max(1);
    for role in FOOT_ROLES {
        let Some((_, series)) = g.roles.get(role) else {
            continue;
        };
        let n = series.len();
        for f in (half..n.saturating_sub(half)).step_by(stride) {
            if let (Some(a), Some(b)) = (series[f - half], series[f + half]) {
                let v = (b - a) * g.rate / (2 * half) as f64;
                velocities.push(v - up * v.dot(&up));
            }
        }
    }
    // Every n-th sample as a candidate centre keeps this O(n × 400).
    let step = (velocities.len() / 400).max(1);
    let r2 = MODE_RADIUS_MM_S * MODE_RADIUS_MM_S;
    let near = |c: V3| {
        velocities
            .iter()
            .filter(move |v| (*v - c).norm_squared() <= r2)
    };
    let mut centre = *velocities
        .iter()
        .step_by(step)
        .max_by_key(|c| near(**c).count())?;
    // Then a few mean shifts: the neighbourhood's mean, again.
    for _ in 0..MEAN_SHIFTS {
        let (sum, n) = near(centre).fold((V3::zeros(), 0usize), |(s, n), v| (s + v, n + 1));
        centre = sum / n.max(1) as f64;
    }
    let v = centre;
    (v.norm() >= MIN_BELT_MM_S).then_some(v)
}

/// The belt's velocity for `belt` (mm/s, the way the stance foot moves):
/// measured, or the speed given along the walking direction `direction`
/// (a horizontal lab direction; None: opposite the measured velocity).
/// Also what the feet measured, when they could. Err says why it cannot
/// be known.
pub fn belt_velocity(
    g: &GaitInput,
    up: V3,
    belt: Belt,
    direction: Option<V3>,
) -> Result<(V3, Option<V3>), String> {
    let measured = measured_belt_velocity(g, up);
    let velocity = match belt {
        Belt::Auto => measured.ok_or(
            "treadmill: the foot markers do not show a belt moving (give its speed: --treadmill M_S)",
        )?,
        Belt::Speed(v) => {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!(
                    "treadmill: the belt speed must be a positive number of m/s, not {v}"
                ));
            }
            let walking = match direction {
                Some(d) => (d - up * d.dot(&up)).try_normalize(1e-9).ok_or(
                    "treadmill: the direction of travel given is vertical",
                )?,
                None => -measured
                    .ok_or(
                        "treadmill: the foot markers do not show which way the belt runs (give --direction)",
                    )?
                    .normalize(),
            };
            -walking * v * 1000.0
        }
    };
    Ok((velocity, measured))
}

/// Moves every marker of `g` from the lab into the frame of the ground
/// the belt stands for: at frame f, minus the belt's travel `velocity` ×
/// f / rate.
pub fn to_ground_frame(g: &mut GaitInput, velocity: V3) {
    let rate = g.rate;
    for (_, series) in g.roles.values_mut() {
        for (f, p) in series.iter_mut().enumerate() {
            if let Some(p) = p {
                *p -= velocity * (f as f64 / rate);
            }
        }
    }
}
