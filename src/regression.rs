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
        let p = features.first().map_or(0, |f| f.len());
        Self::fit_penalised(features, outputs, weights, &vec![lambda; p])
    }

    /// [`LinearModel::fit`] with a ridge of its own on each standardised
    /// slope, `penalties[j]` on feature j (None when its length is not
    /// the features').
    pub fn fit_penalised(
        features: &[Vec<f64>],
        outputs: &[Vec<f64>],
        weights: Option<&[f64]>,
        penalties: &[f64],
    ) -> Option<LinearModel> {
        let n = features.len();
        if n == 0 || outputs.len() != n || weights.is_some_and(|w| w.len() != n) {
            return None;
        }
        let p = features[0].len();
        let m = outputs[0].len();
        if penalties.len() != p {
            return None;
        }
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
        let (mean, scale) = standardisation(features, w, total);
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
            a[(j, j)] += (penalties[j - 1].max(0.0) + 1e-10) * total;
        }
        let chol = a.cholesky()?;
        // Every output at once: one product Xᵀ W Y and one solve of it (the
        // per-segment timing has 408 outputs, and a product per output
        // was most of `validate`'s time once its features grew to 44).
        let y = DMatrix::from_fn(n, m, |i, k| outputs[i][k]);
        let solved = chol.solve(&(&xtw * y));
        let coefficients = solved
            .column_iter()
            .map(|c| c.iter().copied().collect())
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

/// Each feature's weighted mean and standard deviation over the rows
/// (weights `w`, summing to `total`), the deviation 1 where the feature
/// does not vary: what [`LinearModel::fit`] and
/// [`choose_ridge_by_groups`] standardise by.
fn standardisation(
    features: &[Vec<f64>],
    w: impl Fn(usize) -> f64,
    total: f64,
) -> (Vec<f64>, Vec<f64>) {
    let n = features.len();
    let p = features.first().map_or(0, |f| f.len());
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
    (mean, scale)
}

/// `f` followed by its second-order terms, every product f_i f_j with
/// i ≤ j: what a linear fit needs to follow a law that curves (the ankle
/// in the pelvis's frame is a sum of cosines of the joint angles).
pub fn with_quadratic_terms(f: &[f64]) -> Vec<f64> {
    let mut out = f.to_vec();
    for i in 0..f.len() {
        for j in i..f.len() {
            out.push(f[i] * f[j]);
        }
    }
    out
}

/// The folds of a grouped cross-validation: at most [`CV_FOLDS`], the
/// groups in the order of their first row dealt to them in turn, so that
/// a group (a subject) is never split between training and test. None
/// with fewer than three groups.
fn group_folds(groups: &[&str]) -> Option<Vec<usize>> {
    // Each group's index in the order of first appearance.
    let mut index: std::collections::HashMap<&str, usize> = std::collections::HashMap::new();
    let of: Vec<usize> = groups
        .iter()
        .map(|g| {
            let next = index.len();
            *index.entry(g).or_insert(next)
        })
        .collect();
    if index.len() < 3 {
        return None;
    }
    let k = index.len().min(CV_FOLDS);
    Some(of.into_iter().map(|i| i % k).collect())
}

/// Folds of [`choose_ridge_by_groups`] at most.
pub const CV_FOLDS: usize = 10;

/// The ridge on the features from `first` on (the others keep `base`)
/// among `grid` that predicts `outputs` best for groups left out: a
/// grouped cross-validation (a subject's walks all in the test fold or
/// all in training), the error summed over the outputs each divided by
/// its variance over the rows. The data choose how much the extra
/// features are believed: many walks that follow a curved law keep them,
/// a few walks of many labs shrink them away. The largest of `grid` with
/// fewer than three groups (nothing to cross-validate on) or where a
/// fold cannot be solved.
pub fn choose_ridge_by_groups(
    features: &[Vec<f64>],
    outputs: &[Vec<f64>],
    groups: &[&str],
    base: f64,
    first: usize,
    grid: &[f64],
) -> f64 {
    let largest = grid.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let n = features.len();
    let (Some(folds), true) = (group_folds(groups), n > 0 && outputs.len() == n) else {
        return largest;
    };
    let p = features[0].len();
    let m = outputs[0].len();
    let (mean, scale) = standardisation(features, |_| 1.0, n as f64);
    let out_var: Vec<f64> = (0..m)
        .map(|k| {
            let mu = outputs.iter().map(|o| o[k]).sum::<f64>() / n as f64;
            let v = outputs.iter().map(|o| (o[k] - mu).powi(2)).sum::<f64>() / n as f64;
            if v > 1e-24 { v } else { 1.0 }
        })
        .collect();
    let k = folds.iter().max().map_or(0, |f| f + 1);
    // Each fold's Gram matrix and cross products, as products of its rows
    // (standardised, with the intercept) and outputs; training's are the
    // whole's less the fold's.
    let mut gram = Vec::with_capacity(k);
    let mut cross = Vec::with_capacity(k);
    let mut squares = vec![vec![0.0; m]; k];
    for (fold, square) in squares.iter_mut().enumerate() {
        let members: Vec<usize> = (0..n).filter(|&i| folds[i] == fold).collect();
        let x = DMatrix::from_fn(members.len(), p + 1, |r, j| {
            if j == 0 {
                1.0
            } else {
                (features[members[r]][j - 1] - mean[j - 1]) / scale[j - 1]
            }
        });
        let y = DMatrix::from_fn(members.len(), m, |r, c| outputs[members[r]][c]);
        for &i in &members {
            for (s, y) in square.iter_mut().zip(&outputs[i]) {
                *s += y * y;
            }
        }
        gram.push(x.tr_mul(&x));
        cross.push(x.tr_mul(&y));
    }
    let gram_all: DMatrix<f64> = gram.iter().fold(DMatrix::zeros(p + 1, p + 1), |s, g| s + g);
    let cross_all: DMatrix<f64> = cross.iter().fold(DMatrix::zeros(p + 1, m), |s, c| s + c);
    let trained: Vec<f64> = (0..k)
        .map(|f| folds.iter().filter(|&&x| x != f).count() as f64)
        .collect();
    let mut best = (f64::INFINITY, largest);
    for &lambda in grid {
        let mut error = 0.0;
        for (f, &trained) in trained.iter().enumerate() {
            let mut a = &gram_all - &gram[f];
            for j in 1..=p {
                let r = if j > first { lambda } else { base };
                a[(j, j)] += (r.max(0.0) + 1e-10) * trained;
            }
            let Some(chol) = a.cholesky() else {
                return largest;
            };
            let b = chol.solve(&(&cross_all - &cross[f]));
            // Σ over the fold's rows of (aᵀb − y)², from its Gram matrix,
            // cross products and squares: bᵀ G b − 2 bᵀ c + Σ y².
            let gb = &gram[f] * &b;
            for (c, v) in out_var.iter().enumerate() {
                let quad: f64 = (0..=p).map(|r| b[(r, c)] * gb[(r, c)]).sum();
                let lin: f64 = (0..=p).map(|r| b[(r, c)] * cross[f][(r, c)]).sum();
                error += (quad - 2.0 * lin + squares[f][c]) / v;
            }
        }
        if error < best.0 {
            best = (error, lambda);
        }
    }
    best.1
}

/// A fit on `features` whose first `first` columns keep ridge `base` and
/// whose others get the ridge among `grid` that best predicts `judged`
/// (the outputs the choice is made on: all of them, or the few that
/// matter) for `groups` left out ([`choose_ridge_by_groups`]); the fit
/// is of every `outputs` column, with the ridge chosen. What the model
/// regression and the per-segment timing both do with their second-order
/// terms. None where [`LinearModel::fit_penalised`] is.
pub fn fit_with_chosen_ridge(
    features: &[Vec<f64>],
    outputs: &[Vec<f64>],
    judged: &[Vec<f64>],
    groups: &[&str],
    (base, first): (f64, usize),
    grid: &[f64],
) -> Option<LinearModel> {
    let lambda = choose_ridge_by_groups(features, judged, groups, base, first, grid);
    let penalties: Vec<f64> = (0..features.first().map_or(0, |f| f.len()))
        .map(|j| if j < first { base } else { lambda })
        .collect();
    LinearModel::fit_penalised(features, outputs, None, &penalties)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pool_keeps_second_order_terms_where_its_law_curves_and_shrinks_them_where_it_does_not() {
        assert_eq!(
            with_quadratic_terms(&[2.0, 3.0]),
            vec![2.0, 3.0, 4.0, 6.0, 9.0]
        );
        let mut state = 12345u64;
        let mut noise = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        // 30 subjects of 4 rows each.
        let rows: Vec<(String, f64, f64)> = (0..120)
            .map(|i| (format!("s{}", i / 4), noise() * 2.0, noise() * 2.0))
            .collect();
        let groups: Vec<&str> = rows.iter().map(|r| r.0.as_str()).collect();
        let features: Vec<Vec<f64>> = rows
            .iter()
            .map(|r| with_quadratic_terms(&[r.1, r.2]))
            .collect();
        let grid = [1e-3, 1e-2, 0.1, 1.0, 10.0, 100.0];
        // A law that curves, measured exactly: the terms are kept.
        let curved: Vec<Vec<f64>> = rows
            .iter()
            .map(|r| vec![1.0 + r.1 - 0.5 * r.1 * r.1 + 0.3 * r.1 * r.2])
            .collect();
        assert_eq!(
            choose_ridge_by_groups(&features, &curved, &groups, 1e-3, 2, &grid),
            1e-3
        );
        // A straight law under noise: the terms only fit the noise, and
        // a stronger ridge than the smallest predicts left-out subjects
        // better.
        let straight: Vec<Vec<f64>> = rows
            .iter()
            .map(|r| vec![1.0 + r.1 + 2.0 * noise()])
            .collect();
        let chosen = choose_ridge_by_groups(&features, &straight, &groups, 1e-3, 2, &grid);
        assert!(chosen >= 1.0, "{chosen}");
        // Too few groups to cross-validate: shrunk away.
        let two: Vec<&str> = (0..120).map(|i| if i < 60 { "a" } else { "b" }).collect();
        assert_eq!(
            choose_ridge_by_groups(&features, &curved, &two, 1e-3, 2, &grid),
            100.0
        );
        // One ridge per feature is the one ridge when all are equal.
        let a = LinearModel::fit(&features, &curved, None, 0.1).unwrap();
        let b = LinearModel::fit_penalised(&features, &curved, None, &[0.1; 5]).unwrap();
        assert_eq!(a, b);
    }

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
