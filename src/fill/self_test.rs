//! `fill --self-test`: hides measured stretches of the user's own trial
//! (0.1, 0.25, 0.5, 1 and 2 s by default), fills them with each method and
//! reports the mean and 90th percentile error per length and method: how
//! far each method can be trusted on this very capture.

use serde::Serialize;

use super::Method;
use super::markers::Markers;
use super::probes::{probe_error, stretches};

/// Gap lengths of the self-test, s.
pub const LENGTHS_S: [f64; 5] = [0.1, 0.25, 0.5, 1.0, 2.0];

/// One line of the self-test table.
#[derive(Clone, Debug, Serialize)]
pub struct SelfTestRow {
    /// Length of the hidden stretches, s.
    pub length_s: f64,
    /// The method.
    pub method: Method,
    /// Stretches it filled.
    pub filled: usize,
    /// Stretches tried.
    pub tried: usize,
    /// Mean RMSE over the filled stretches, mm.
    pub mean_mm: f64,
    /// 90th percentile of the RMSE, mm.
    pub p90_mm: f64,
}

/// The self-test table of `methods` on `m`.
pub fn self_test(
    m: &Markers,
    lengths_s: &[f64],
    methods: &[Method],
    per_length: usize,
) -> Vec<SelfTestRow> {
    let mut rows = Vec::new();
    for &length_s in lengths_s {
        let len = ((length_s * m.rate).round() as usize).max(1);
        let gaps = stretches(m, len, per_length, 0x5e1f);
        for &method in methods {
            let mut errors: Vec<f64> = gaps
                .iter()
                .filter_map(|g| probe_error(m, method, &[(*g, g.first..g.last + 1)]))
                .collect();
            errors.sort_by(f64::total_cmp);
            let mean = if errors.is_empty() {
                f64::NAN
            } else {
                errors.iter().sum::<f64>() / errors.len() as f64
            };
            let p90 = errors
                .get(((errors.len() as f64 * 0.9).ceil() as usize).saturating_sub(1))
                .copied()
                .unwrap_or(f64::NAN);
            rows.push(SelfTestRow {
                length_s,
                method,
                filled: errors.len(),
                tried: gaps.len(),
                mean_mm: mean,
                p90_mm: p90,
            });
        }
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_markers_or_too_few_frames_give_an_empty_table() {
        let m = Markers {
            frames: 100,
            count: 0,
            rate: 100.0,
            xyz: &[],
            valid: &[],
            segments: &[],
        };
        let rows = self_test(&m, &LENGTHS_S, &Method::ALL, 5);
        assert!(rows.iter().all(|r| r.tried == 0 && r.filled == 0));
        let xyz = vec![[0.0; 3]; 10];
        let valid = vec![true; 10];
        let m = Markers {
            frames: 10,
            count: 1,
            rate: 100.0,
            xyz: &xyz,
            valid: &valid,
            segments: &[],
        };
        assert!(stretches(&m, 5, 5, 1).is_empty());
    }
}
