//! Linear least squares over the stored walks: each of several outputs
//! (a knot coordinate, a tangent, a segment's time share, a profile's
//! value at one instant) regressed on a few dimensionless hypotheses
//! (stride over leg length, speed over √(g · leg length), …) with an
//! intercept. Issue 19's "a model fitted over the whole database".
//!
//! The features are centred and scaled before the solve, and a small
//! ridge term keeps the normal equations solvable when the pool varies
//! little along a feature (every walk at one speed, one subject's walks):
//! such a feature's slope then shrinks to zero and the prediction falls
//! back to the pool's mean, which is what an average of the walks would
//! give.

use nalgebra::{DMatrix, DVector};

/// `asked` with each feature clamped to the range `features` (the rows a
/// model was fitted on) spans: where a linear fit answers for what it
/// has seen, and beyond which the callers scale instead of extrapolating.
pub fn clamp_to_range(features: &[Vec<f64>], asked: &[f64]) -> Vec<f64> {
    asked
        .iter()
        .enumerate()
        .map(|(j, &v)| {
            let lo = features.iter().map(|r| r[j]).fold(f64::INFINITY, f64::min);
            let hi = features
                .iter()
                .map(|r| r[j])
                .fold(f64::NEG_INFINITY, f64::max);
            if lo <= hi { v.clamp(lo, hi) } else { v }
        })
        .collect()
}

/// A fitted linear model: outputs = intercept + slopes · standardised
/// features.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearModel {
    /// Mean of each feature over the fitting rows.
    mean: Vec<f64>,
    /// Standard deviation of each feature (1 where it does not vary).
    scale: Vec<f64>,
    /// Per output: intercept, then one slope per standardised feature.
    coefficients: Vec<Vec<f64>>,
}

impl LinearModel {
    /// Fits `outputs[i]` (one vector per row, all of one length) on
    /// `features[i]` (one vector per row, all of one length) with weights
    /// `weights` (None: all 1) and ridge `lambda` on the standardised
    /// slopes (not the intercept). None without rows, with rows of
    /// different lengths, or with a non-finite value.
    pub fn fit(
        features: &[Vec<f64>],
        outputs: &[Vec<f64>],
        weights: Option<&[f64]>,
        lambda: f64,
    ) -> Option<LinearModel> {
        let n = features.len();
        if n == 0 || outputs.len() != n || weights.is_some_and(|w| w.len() != n) {
            return None;
        }
        let p = features[0].len();
        let m = outputs[0].len();
        if features
            .iter()
            .any(|f| f.len() != p || f.iter().any(|x| !x.is_finite()))
            || outputs
                .iter()
                .any(|o| o.len() != m || o.iter().any(|x| !x.is_finite()))
        {
            return None;
        }
        let w = |i: usize| weights.map_or(1.0, |w| w[i].max(0.0));
        let total: f64 = (0..n).map(w).sum();
        if total.is_nan() || total <= 0.0 {
            return None;
        }
        let mean: Vec<f64> = (0..p)
            .map(|j| (0..n).map(|i| w(i) * features[i][j]).sum::<f64>() / total)
            .collect();
        let scale: Vec<f64> = (0..p)
            .map(|j| {
                let v = (0..n)
                    .map(|i| w(i) * (features[i][j] - mean[j]).powi(2))
                    .sum::<f64>()
                    / total;
                if v.sqrt() > 1e-12 { v.sqrt() } else { 1.0 }
            })
            .collect();
        // Normal equations of the weighted, standardised design.
        let x = DMatrix::from_fn(n, p + 1, |i, j| {
            if j == 0 {
                1.0
            } else {
                (features[i][j - 1] - mean[j - 1]) / scale[j - 1]
            }
        });
        let wv = DVector::from_fn(n, |i, _| w(i));
        let xtw = DMatrix::from_fn(p + 1, n, |j, i| x[(i, j)] * wv[i]);
        let mut a = &xtw * &x;
        // A floor under the ridge: a feature that does not vary has a zero
        // column once centred, and must still leave the system solvable.
        for j in 1..=p {
            a[(j, j)] += (lambda.max(0.0) + 1e-10) * total;
        }
        let chol = a.cholesky()?;
        let coefficients = (0..m)
            .map(|k| {
                let y = DVector::from_fn(n, |i, _| outputs[i][k]);
                chol.solve(&(&xtw * y)).iter().copied().collect()
            })
            .collect();
        Some(LinearModel {
            mean,
            scale,
            coefficients,
        })
    }

    /// The outputs predicted at `features`.
    pub fn predict(&self, features: &[f64]) -> Vec<f64> {
        self.coefficients
            .iter()
            .map(|c| {
                c[0] + features
                    .iter()
                    .zip(self.mean.iter().zip(&self.scale))
                    .zip(&c[1..])
                    .map(|((x, (m, s)), b)| b * (x - m) / s)
                    .sum::<f64>()
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_exact_linear_relation_is_recovered_and_a_constant_feature_is_ignored() {
        // y0 = 2 + 3 a − b, y1 = −a; c constant.
        let f: Vec<Vec<f64>> = (0..20)
            .map(|i| {
                let a = i as f64 * 0.1;
                let b = ((i * 7) % 5) as f64;
                vec![a, b, 4.0]
            })
            .collect();
        let y: Vec<Vec<f64>> = f
            .iter()
            .map(|x| vec![2.0 + 3.0 * x[0] - x[1], -x[0]])
            .collect();
        let m = LinearModel::fit(&f, &y, None, 0.0).unwrap();
        let p = m.predict(&[5.0, -2.0, 4.0]);
        assert!((p[0] - (2.0 + 15.0 + 2.0)).abs() < 1e-6, "{p:?}");
        assert!((p[1] + 5.0).abs() < 1e-6, "{p:?}");
        // A ridge shrinks the slopes towards the mean.
        let r = LinearModel::fit(&f, &y, None, 10.0).unwrap();
        let mean0 = y.iter().map(|v| v[0]).sum::<f64>() / 20.0;
        let q = r.predict(&[5.0, -2.0, 4.0]);
        assert!((q[0] - mean0).abs() < (p[0] - mean0).abs());
        // Weights: rows of weight 0 do not count.
        let mut y2 = y.clone();
        y2[3][0] += 1000.0;
        let mut w = vec![1.0; 20];
        w[3] = 0.0;
        let m2 = LinearModel::fit(&f, &y2, Some(&w), 0.0).unwrap();
        assert!((m2.predict(&[5.0, -2.0, 4.0])[0] - p[0]).abs() < 1e-9);
        assert!(LinearModel::fit(&[], &[], None, 0.0).is_none());
        assert!(LinearModel::fit(&[vec![f64::NAN]], &[vec![1.0]], None, 0.0).is_none());
    }
}
