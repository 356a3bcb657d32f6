//! Chebyshev polynomials of the first kind on [0, 1] (x = 2t − 1), and
//! their least-squares fit. A degree-20 fit in the monomial basis is
//! ill-conditioned (its normal matrix is a Hilbert-like matrix); in this
//! basis the design matrix is well conditioned on a uniform grid.

use nalgebra::{DMatrix, DVector};

/// The name stored with the coefficients, so that a reader knows how to
/// evaluate them.
pub const BASIS: &str = "chebyshev-t on [0,1], x = 2t - 1";

/// T_0(x) .. T_degree(x) at x = 2t − 1.
pub fn terms(t: f64, degree: usize) -> Vec<f64> {
    let x = 2.0 * t - 1.0;
    let mut v = Vec::with_capacity(degree + 1);
    v.push(1.0);
    if degree >= 1 {
        v.push(x);
    }
    for n in 2..=degree {
        let next = 2.0 * x * v[n - 1] - v[n - 2];
        v.push(next);
    }
    v
}

/// The polynomial with Chebyshev `coefficients` at `t` (Clenshaw's
/// recurrence).
pub fn eval(coefficients: &[f64], t: f64) -> f64 {
    let x = 2.0 * t - 1.0;
    let (mut b1, mut b2) = (0.0, 0.0);
    for &c in coefficients.iter().skip(1).rev() {
        let b0 = 2.0 * x * b1 - b2 + c;
        b2 = b1;
        b1 = b0;
    }
    coefficients.first().copied().unwrap_or(0.0) + x * b1 - b2
}

/// The least-squares Chebyshev coefficients of degree `degree` through
/// (`t`, `y`), by singular value decomposition of the design matrix; None
/// when there are fewer points than coefficients.
pub fn fit(t: &[f64], y: &[f64], degree: usize) -> Option<Vec<f64>> {
    let n = t.len().min(y.len());
    if n < degree + 1 {
        return None;
    }
    let a = DMatrix::from_fn(n, degree + 1, |i, j| terms(t[i], degree)[j]);
    let b = DVector::from_column_slice(&y[..n]);
    let svd = a.svd(true, true);
    let x = svd.solve(&b, 1e-12).ok()?;
    Some(x.iter().copied().collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn terms_are_cosines_and_a_polynomial_is_recovered() {
        // T_n(cos θ) = cos(nθ).
        for &theta in &[0.1, 0.7, 2.0] {
            let t = (f64::cos(theta) + 1.0) / 2.0;
            let v = terms(t, 20);
            for (n, tn) in v.iter().enumerate() {
                assert!((tn - (n as f64 * theta).cos()).abs() < 1e-12);
            }
        }
        // A degree-20 polynomial given by its values is recovered.
        let c: Vec<f64> = (0..=20).map(|k| 1.0 / (1.0 + k as f64)).collect();
        let t: Vec<f64> = (0..=100).map(|i| i as f64 / 100.0).collect();
        let y: Vec<f64> = t.iter().map(|&t| eval(&c, t)).collect();
        let got = fit(&t, &y, 20).unwrap();
        for (a, b) in got.iter().zip(&c) {
            assert!((a - b).abs() < 1e-9, "{a} {b}");
        }
        // Clenshaw agrees with the explicit sum.
        let s: f64 = terms(0.3, 20).iter().zip(&c).map(|(a, b)| a * b).sum();
        assert!((eval(&c, 0.3) - s).abs() < 1e-12);
        assert!(fit(&t[..5], &y[..5], 20).is_none());
    }
}
