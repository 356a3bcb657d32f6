//! Closing a captured cycle into a loop. A real poulaine does not end
//! where it began: the walker speeds up, turns or drifts against F, and
//! the ankle's position at the next foot strike differs from this one's
//! by 10 to 70 mm on the corpus's walks. The loop model and the
//! periodic speed need a closed cycle, so the drift is removed linearly
//! over the cycle, as gait-cycle averaging does before taking means:
//! sample i of n moves by −(i / n) · gap, the first sample stays.

use super::hermite::P3;

/// A cycle made periodic, and the gap that was removed.
#[derive(Clone, Debug, PartialEq)]
pub struct ClosedCycle {
    /// The samples, drift removed.
    pub samples: Vec<P3>,
    /// The gap between where the cycle would continue (its last sample
    /// extrapolated one frame) and its first sample, mm.
    pub gap_mm: f64,
}

/// Closes `samples` (one cycle in time order, from a foot strike to the
/// frame before the next). The next strike's sample is taken as the last
/// one extrapolated by its last step.
pub fn close_cycle(samples: &[P3]) -> ClosedCycle {
    let n = samples.len();
    if n < 3 {
        return ClosedCycle {
            samples: samples.to_vec(),
            gap_mm: 0.0,
        };
    }
    let (a, b) = (samples[n - 2], samples[n - 1]);
    let gap: P3 = std::array::from_fn(|k| 2.0 * b[k] - a[k] - samples[0][k]);
    let closed = samples
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let w = i as f64 / n as f64;
            std::array::from_fn(|k| s[k] - w * gap[k])
        })
        .collect();
    ClosedCycle {
        samples: closed,
        gap_mm: gap.iter().map(|g| g * g).sum::<f64>().sqrt(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_drifting_circle_is_closed_and_a_closed_one_untouched() {
        let n = 100;
        let circle: Vec<P3> = (0..n)
            .map(|i| {
                let a = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
                [100.0 * a.cos(), 0.0, 100.0 * a.sin()]
            })
            .collect();
        let c = close_cycle(&circle);
        // Extrapolating a circle by one chord misses by its sagitta.
        assert!(c.gap_mm < 0.5, "{}", c.gap_mm);
        let drift: Vec<P3> = circle
            .iter()
            .enumerate()
            .map(|(i, p)| [p[0], p[1] + 0.5 * i as f64, p[2]])
            .collect();
        let d = close_cycle(&drift);
        assert!((d.gap_mm - 50.0).abs() < 0.5, "{}", d.gap_mm);
        for (a, b) in d.samples.iter().zip(&circle) {
            assert!((a[1] - b[1]).abs() < 0.01);
        }
    }
}
