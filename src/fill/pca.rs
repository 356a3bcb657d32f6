//! Low-rank reconstruction from all markers, after Gløersen & Federolf 2016
//! (PredictMissingMarkers), changed where `poulaine bench fill` showed it
//! pays: the donors are the markers measured through the gap, trained on
//! the frames of the whole trial where the marker and they are all
//! measured (about [`FIT_FRAMES`] of them spread over it fit the model);
//! positions are taken relative to the donors' centroid in each frame (the
//! walk's translation is not a shape to learn), for gaps from 0.15 s in
//! axes that turn with the nearest donors ([`super::local_axes`]: the
//! limb's rotation is not one either); donors are weighted by their
//! closeness to the gapped marker; the principal components of the donors
//! over the frames where the marker is seen are regressed onto it, with
//! ridge shrinkage (which is ridge regression on the donors: one Cholesky
//! solve, no eigendecomposition), and the regression predicts it through
//! the gap, corrected by the residuals of the training frames whose donors
//! looked most alike in the leading components. The prediction is then
//! offset to meet the measured samples at both ends. Other markers'
//! simultaneous gaps cost training frames, or remove those markers from
//! the donors when they miss too much of the window.

use nalgebra::{DMatrix, SymmetricEigen};

use super::Refusal;
use super::gaps::Gap;
use super::markers::Markers;

/// Training frames whose residuals correct the linear prediction.
pub const NEIGHBOURS: usize = 8;
/// Components defining "donors looked alike" for those neighbours.
pub const LEAD_COMPONENTS: usize = 6;

/// Frames either side for the donors' velocity in the neighbour search.
pub const VELOCITY_LAG: usize = 3;
/// Weight of that velocity against position.
pub const VELOCITY_WEIGHT: f64 = 4.0;

/// Training frames the components and the regression are fitted on: every
/// one of a shorter trial, one in two, three... of a longer one so that
/// between this many and twice as many remain. Consecutive frames at
/// 100 Hz add little to a 30 × 30 covariance; the residual correction
/// still searches every training frame. Measured on the corpus
/// evaluation (40 windows per line): every line within 0.01 mm of fitting
/// on all frames, the cascade 11 % fewer instructions (fitting on a third
/// of the frames *and* searching only those: errors up to 7 % higher).
pub const FIT_FRAMES: usize = 120;

/// Training frames a fill needs at least (donors missing more often are
/// dropped until this many remain).
pub const MIN_TRAINING_FRAMES: usize = 20;

/// Donors used at most, the nearest.
pub const MAX_DONORS: usize = 10;

/// Ridge shrinkage of the regression on the components, as a share of
/// the donors' total variance: component i's coefficient is scaled by
/// λi / (λi + RIDGE · Σλ), so the small components, which the few
/// training frames estimate worst and which carry the marker less, weigh
/// less instead of all or nothing. Every component is kept: on gait data
/// the small ones still carry the marker (measured on the corpus
/// evaluation: keeping 99.9 % of the variance gave errors 2-3 times those
/// of 99.999 %; shrinking instead of truncating, 4-14 % lower errors from
/// 0.25 s; shrinking all of them instead of those up to 99.999 %, every
/// line within 0.04 mm, 1 s single 2.53 -> 2.57 mm, 2 s 1.82 -> 1.78).
pub const RIDGE: f64 = 1e-5;

/// Fills `gap` by principal component regression on its donors.
pub fn fill_pca(m: &Markers, gap: &Gap) -> Result<(Vec<[f64; 3]>, Vec<usize>), Refusal> {
    let (mut fills, donors) = fill_pca_together(m, std::slice::from_ref(gap))?;
    Ok((fills.pop().unwrap_or_default(), donors))
}

/// What [`fill_pca_together`] gives: the positions over each gap, in the
/// order given, and the donors the one model used.
pub type GroupFills = (Vec<Vec<[f64; 3]>>, Vec<usize>);

/// Fills `gaps`, gaps of one marker of the same length, with one model:
/// the donors are the markers measured through every one of them, the
/// training frames those where the marker (missing over all the gaps) and
/// they are measured, and each gap gets the model's prediction, corrected
/// by its neighbours' residuals and offset to meet its own ends. For one
/// gap, [`fill_pca`]; for several, what the probes of one marker share
/// (one fit instead of one per probe, see
/// [`super::probes::pca_probe_groups`]). The positions of each gap, in
/// the order given, and the donors.
pub fn fill_pca_together(m: &Markers, gaps: &[Gap]) -> Result<GroupFills, Refusal> {
    let Some(&gap) = gaps.first() else {
        return Ok((Vec::new(), Vec::new()));
    };
    let gap = &gap;
    // The whole trial trains: more of the gait cycle's phases than a local
    // window (measured: 10-30 % lower errors beyond 0.25 s).
    let (lo, hi) = (0, m.frames);
    // Donors: measured through the gap; training frames: where the marker
    // and every donor are measured. Donors missing most often in the window
    // are dropped until enough training frames remain.
    let mut donors: Vec<usize> = (0..m.count)
        .filter(|&d| d != gap.marker && gaps.iter().all(|g| m.valid_over(d, g.first..g.last + 1)))
        .collect();
    // The nearest donors only (mean distance over every 4th frame where
    // both are measured): far markers add columns, time and noise.
    let near = |d: usize| {
        let (mut s, mut n) = (0.0, 0usize);
        for f in (lo..hi).step_by(16) {
            if m.is_valid(f, d) && m.is_valid(f, gap.marker) {
                let (p, q) = (m.at(f, d), m.at(f, gap.marker));
                s += ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt();
                n += 1;
            }
        }
        if n == 0 { f64::INFINITY } else { s / n as f64 }
    };
    let mut by_distance: Vec<(f64, usize)> = donors.iter().map(|&d| (near(d), d)).collect();
    by_distance.sort_by(|a, b| a.0.total_cmp(&b.0));
    donors = by_distance
        .into_iter()
        .take(MAX_DONORS)
        .map(|(_, d)| d)
        .collect();
    let missing = |d: usize| (lo..hi).filter(|&f| !m.is_valid(f, d)).count();
    donors.sort_by_cached_key(|&d| missing(d));
    // Training frames needed: as many as the gap has, at least 20, at most
    // about a second's (a gait cycle's phases; asking a 2 s gap's 200 of a
    // 3-4 s trial left its PCA refused and pattern filling it 38 mm off on
    // the fixtures, against 1.6 mm now), and at most half the frames
    // outside the gap (a 1 s gap in a 2 s trial left 93-97 frames, fewer
    // than the second asked: the PCA refused and pattern filled the gaps
    // 37-44 mm off on two biomechzoo trials). The frames outside the gap
    // are those where the marker is measured: a marker with other gaps (or
    // a probe hidden beside its real gap) has fewer to give.
    let outside = (lo..hi).filter(|&f| m.is_valid(f, gap.marker)).count() / 2;
    let needed = gap.len().clamp(
        MIN_TRAINING_FRAMES,
        (m.rate.round() as usize)
            .min(outside)
            .max(MIN_TRAINING_FRAMES),
    );
    let train = loop {
        if donors.len() < 3 {
            return Err(Refusal::TooFewDonors);
        }
        let train: Vec<usize> = (lo..hi)
            .filter(|&f| m.is_valid(f, gap.marker) && donors.iter().all(|&d| m.is_valid(f, d)))
            .collect();
        if train.len() >= needed {
            break train;
        }
        donors.pop();
    };
    donors.sort();
    // The frames the fit uses: every `stride`th training frame.
    let stride = (train.len() / FIT_FRAMES).max(1);
    let fit: Vec<usize> = train.iter().copied().step_by(stride).collect();
    let centroid = |f: usize| -> [f64; 3] {
        let mut c = [0.0; 3];
        for &d in &donors {
            let p = m.at(f, d);
            for k in 0..3 {
                c[k] += p[k];
            }
        }
        c.map(|x| x / donors.len() as f64)
    };
    // Closeness weights: 1 / (1 + (distance / median distance)²).
    let mean_distance: Vec<f64> = donors
        .iter()
        .map(|&d| {
            train
                .iter()
                .map(|&f| {
                    let (p, q) = (m.at(f, d), m.at(f, gap.marker));
                    ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
                })
                .sum::<f64>()
                / train.len() as f64
        })
        .collect();
    let mut sorted = mean_distance.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2].max(1.0);
    let weights: Vec<f64> = mean_distance
        .iter()
        .map(|d| 1.0 / (1.0 + (d / median).powi(2)))
        .collect();
    let cols = 3 * donors.len();
    // Long gaps: positions in the donors' own axes (rotation R per frame,
    // columns the axes; the origin stays the centroid). Short ones, and
    // any gap without a usable triple: the lab's axes.
    let axes: Option<Vec<nalgebra::Matrix3<f64>>> =
        if gap.len() as f64 >= super::local_axes::LOCAL_AXES_MIN_S * m.rate {
            let mut nearest: Vec<usize> = (0..donors.len()).collect();
            nearest.sort_by(|&a, &b| mean_distance[a].total_cmp(&mean_distance[b]));
            let nearest: Vec<usize> = nearest.into_iter().map(|j| donors[j]).collect();
            super::local_axes::rigid_triple(m, &nearest, &train)
                .map(|t| super::local_axes::local_axes(m, t, lo..hi))
        } else {
            None
        };
    // From the lab's axes to frame i's (relative to the centroid c), and back.
    let to_local = |i: usize, p: [f64; 3], c: [f64; 3]| -> [f64; 3] {
        let v = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
        match &axes {
            None => v,
            Some(r) => {
                // Columns of the stored (column-major) rotation.
                let [x, y, z] = r[i].data.0;
                [
                    x[0] * v[0] + x[1] * v[1] + x[2] * v[2],
                    y[0] * v[0] + y[1] * v[1] + y[2] * v[2],
                    z[0] * v[0] + z[1] * v[1] + z[2] * v[2],
                ]
            }
        }
    };
    let to_global = |i: usize, y: [f64; 3], c: [f64; 3]| -> [f64; 3] {
        match &axes {
            None => [y[0] + c[0], y[1] + c[1], y[2] + c[2]],
            Some(r) => {
                let [a0, a1, a2] = r[i].data.0;
                [0, 1, 2].map(|k| c[k] + a0[k] * y[0] + a1[k] * y[1] + a2[k] * y[2])
            }
        }
    };
    // Centroids and features of every frame, computed once, as one
    // frames × features matrix (column-major: the centring below works
    // on columns).
    let centroids: Vec<[f64; 3]> = (lo..hi).map(centroid).collect();
    let rows = hi - lo;
    let mut all = DMatrix::<f64>::zeros(rows, cols);
    {
        let data = all.as_mut_slice();
        for (i, f) in (lo..hi).enumerate() {
            let c = centroids[i];
            for (j, (&d, w)) in donors.iter().zip(&weights).enumerate() {
                let p = to_local(i, m.at(f, d), c);
                for k in 0..3 {
                    data[(3 * j + k) * rows + i] = p[k] * w;
                }
            }
        }
    }
    // The training frames' rows, column by column.
    let nt = fit.len();
    let mut xc = DMatrix::<f64>::zeros(nt, cols);
    for (dst, src) in xc
        .as_mut_slice()
        .chunks_exact_mut(nt)
        .zip(all.as_slice().chunks_exact(rows))
    {
        for (x, &f) in dst.iter_mut().zip(&fit) {
            *x = src[f - lo];
        }
    }
    let mut yc = DMatrix::from_fn(nt, 3, |i, k| {
        let f = fit[i];
        to_local(f - lo, m.at(f, gap.marker), centroids[f - lo])[k]
    });
    let mx = centre_columns(&mut xc, None);
    let my = centre_columns(&mut yc, None);
    let cov = xc.transpose() * &xc;
    // The donors' total variance: the trace (the sum of the eigenvalues).
    let total: f64 = cov.diagonal().sum();
    if total <= 0.0 || !total.is_finite() {
        return Err(Refusal::TooFewDonors);
    }
    // Principal component regression with ridge shrinkage: from features
    // to the marker.
    let xty = xc.tr_mul(&yc);
    let vb = if fit.len() / 3 >= cols {
        ridge_regression(&cov, &xty, total)
    } else {
        truncated_regression(&cov, &xty, total, fit.len() / 3)
    };
    let Some(vb) = vb else {
        return Err(Refusal::TooFewDonors);
    };
    // Scores and linear predictions of every frame, in one product: the
    // first components' scores (the neighbour keys) beside the marker's
    // prediction.
    centre_columns(&mut all, Some(&mx));
    let leading = leading_subspace(&cov, LEAD_COMPONENTS);
    let lead = leading.ncols();
    let mut coefficients = DMatrix::<f64>::zeros(cols, lead + 3);
    coefficients.columns_mut(0, lead).copy_from(&leading);
    coefficients.columns_mut(lead, 3).copy_from(&vb);
    let products = &all * &coefficients;
    let scores_all = products.columns(0, lead);
    let yhat_all = products.columns(lead, 3);
    let linear = |f: usize| -> [f64; 3] {
        let (i, c) = (f - lo, centroids[f - lo]);
        to_global(i, [0, 1, 2].map(|k| yhat_all[(i, k)] + my[k]), c)
    };
    // What the linear model misses (rotations are not linear) comes back
    // from the training frames whose donors looked most alike: the mean
    // residual of the NEIGHBOURS nearest in the space of the first
    // components, weighted by inverse distance.
    let train_residuals: Vec<[f64; 3]> = train
        .iter()
        .map(|&f| {
            let (p, q) = (m.at(f, gap.marker), linear(f));
            [p[0] - q[0], p[1] - q[1], p[2] - q[2]]
        })
        .collect();
    // Each frame's neighbour-search key, once: its first components'
    // scores and (weighted) their change over ±VELOCITY_LAG frames, in a
    // fixed-size array (zeros past the components used) so that the
    // distance below unrolls.
    let n_all = scores_all.nrows();
    let keys: Vec<[f64; 2 * LEAD_COMPONENTS]> = (0..n_all)
        .map(|r| {
            let (a, b) = (
                r.saturating_sub(VELOCITY_LAG),
                (r + VELOCITY_LAG).min(n_all - 1),
            );
            // Score and velocity of each component side by side, the
            // largest components first: the partial distance below grows
            // fastest and prunes soonest.
            let mut k = [0.0; 2 * LEAD_COMPONENTS];
            for c in 0..lead {
                k[2 * c] = scores_all[(r, c)];
                k[2 * c + 1] = VELOCITY_WEIGHT.sqrt() * (scores_all[(b, c)] - scores_all[(a, c)]);
            }
            k
        })
        .collect();
    let train_keys: Vec<[f64; 2 * LEAD_COMPONENTS]> = train.iter().map(|&g| keys[g - lo]).collect();
    let queries = gaps.iter().map(|g| g.len() + 2).sum();
    let search = NeighbourSearch::new(&train_keys, queries);
    let predict = |f: usize| -> [f64; 3] {
        let base = linear(f);
        // A training frame is not its own neighbour (the end points of the
        // gap are training frames, and their residual sets the blend).
        let best = search.nearest(&keys[f - lo], train.binary_search(&f).ok());
        let (mut w, mut r) = (0.0, [0.0; 3]);
        for &(d2, t) in best.iter().filter(|b| b.1 != usize::MAX) {
            let wi = 1.0 / (d2.sqrt() + 1e-6);
            w += wi;
            for a in 0..3 {
                r[a] += wi * train_residuals[t][a];
            }
        }
        if w == 0.0 {
            return base;
        }
        [0, 1, 2].map(|a| base[a] + r[a] / w)
    };
    let residual = |f: usize| {
        let (p, q) = (m.at(f, gap.marker), predict(f));
        [p[0] - q[0], p[1] - q[1], p[2] - q[2]]
    };
    let out = gaps
        .iter()
        .map(|gap| {
            // The end points: the nearest training frames (marker and
            // donors all measured) before and after the gap.
            let before = train.iter().rev().copied().find(|&f| f < gap.first);
            let after = train.iter().copied().find(|&f| f > gap.last);
            let (e0, e1) = match (before, after) {
                (Some(a), Some(b)) => (residual(a), residual(b)),
                (Some(a), None) | (None, Some(a)) => (residual(a), residual(a)),
                (None, None) => ([0.0; 3], [0.0; 3]),
            };
            let (a, bb) = (before.unwrap_or(gap.first), after.unwrap_or(gap.last));
            super::blend_to_ends(gap, (a, e0), (bb, e1), predict)
        })
        .collect();
    Ok((out, donors))
}

/// The coefficients from the features to the marker of the principal
/// component regression with every component kept, each shrunk by its
/// ridge weight: component i's coefficient vᵢᵀXᵀY / λᵢ scaled by λᵢ / (λᵢ +
/// RIDGE·Σλ) is vᵢᵀXᵀY / (λᵢ + RIDGE·Σλ), so the whole is (XᵀX +
/// RIDGE·Σλ·I)⁻¹ XᵀY: one Cholesky solve, no eigendecomposition. `cov` is
/// XᵀX, `xty` XᵀY, `total` Σλ (the trace). None if not positive definite.
fn ridge_regression(cov: &DMatrix<f64>, xty: &DMatrix<f64>, total: f64) -> Option<DMatrix<f64>> {
    let mut regularised = cov.clone();
    for k in 0..cov.nrows() {
        regularised[(k, k)] += RIDGE * total;
    }
    Some(regularised.cholesky()?.solve(xty))
}

/// [`ridge_regression`] on the `cap` largest components only (and those
/// above 10⁻⁹ of the variance): for fewer training frames than three per
/// feature, where keeping every component fits their noise. By the
/// eigendecomposition, which the few frames make the exception.
fn truncated_regression(
    cov: &DMatrix<f64>,
    xty: &DMatrix<f64>,
    total: f64,
    cap: usize,
) -> Option<DMatrix<f64>> {
    let eig = SymmetricEigen::try_new(cov.clone(), f64::EPSILON, 0)?;
    let mut order: Vec<usize> = (0..cov.nrows()).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let mut vb = DMatrix::<f64>::zeros(cov.nrows(), xty.ncols());
    for &i in order.iter().take(cap.max(1)) {
        let l = eig.eigenvalues[i];
        if l <= 1e-9 * total {
            break;
        }
        let v = eig.eigenvectors.column(i);
        let b = v.tr_mul(xty) / (l + RIDGE * total);
        vb += v * b;
    }
    Some(vb)
}

/// Iterations of `leading_subspace`.
pub const SUBSPACE_ITERATIONS: usize = 6;

/// Directions beyond the `k` wanted that `leading_subspace` iterates
/// with (the k-th converges as (λ(k+p+1) / λk) per iteration).
pub const OVERSAMPLING: usize = 2;

/// An orthonormal basis (columns, the largest first) of the span of the
/// `k` leading eigenvectors of the symmetric positive semi-definite `c`
/// (at most its size), by subspace iteration: k + [`OVERSAMPLING`]
/// columns of `c` (those of its largest diagonal entries) multiplied by
/// `c` [`SUBSPACE_ITERATIONS`] times with a QR between each, then the
/// Rayleigh–Ritz step on them. The neighbour keys need only that span
/// (their distances do not change under a rotation within it), and this
/// costs a fifth of the full eigendecomposition it replaced.
fn leading_subspace(c: &DMatrix<f64>, k: usize) -> DMatrix<f64> {
    let n = c.nrows();
    let k = k.min(n);
    let width = (k + OVERSAMPLING).min(n);
    let mut diagonal: Vec<usize> = (0..n).collect();
    diagonal.sort_by(|&a, &b| c[(b, b)].total_cmp(&c[(a, a)]));
    let mut q = DMatrix::from_fn(n, width, |r, j| c[(r, diagonal[j])]);
    orthonormalise(&mut q, 1);
    for i in 0..SUBSPACE_ITERATIONS {
        q = c * &q;
        // Between multiplications the columns need only stay apart; the
        // basis returned must be orthonormal to rounding.
        orthonormalise(&mut q, if i + 1 == SUBSPACE_ITERATIONS { 2 } else { 1 });
    }
    let ritz = SymmetricEigen::new(q.tr_mul(&(c * &q)));
    let mut order: Vec<usize> = (0..width).collect();
    order.sort_by(|&a, &b| ritz.eigenvalues[b].total_cmp(&ritz.eigenvalues[a]));
    let u = DMatrix::from_fn(width, k, |r, j| ritz.eigenvectors[(r, order[j])]);
    q * u
}

/// Makes the columns of `q` orthonormal, in order, by `passes` of
/// modified Gram–Schmidt (one loses orthogonality in proportion to how
/// nearly parallel they are, which the multiplications by the covariance
/// make them; two restore it to rounding); a column left without length
/// (dependent on those before) becomes zero.
fn orthonormalise(q: &mut DMatrix<f64>, passes: usize) {
    let n = q.nrows();
    if n == 0 {
        return;
    }
    let data = q.as_mut_slice();
    let w = data.len() / n;
    for _ in 0..passes {
        for j in 0..w {
            let (done, rest) = data.split_at_mut(j * n);
            let col = &mut rest[..n];
            for i in 0..j {
                let prev = &done[i * n..(i + 1) * n];
                let d: f64 = prev.iter().zip(col.iter()).map(|(a, b)| a * b).sum();
                for (x, p) in col.iter_mut().zip(prev) {
                    *x -= d * p;
                }
            }
            let norm = col.iter().map(|x| x * x).sum::<f64>().sqrt();
            let scale = if norm > 1e-300 { 1.0 / norm } else { 0.0 };
            for x in col.iter_mut() {
                *x *= scale;
            }
        }
    }
}

/// Subtracts from each column of `a` its mean, or `mean` when given, and
/// returns what was subtracted. On the matrix's column-major storage
/// directly: nalgebra's per-column views and `row_mean` go through a
/// generic strided iterator that cost a tenth of the fill's time.
fn centre_columns(a: &mut DMatrix<f64>, mean: Option<&[f64]>) -> Vec<f64> {
    let n = a.nrows();
    if n == 0 {
        return vec![0.0; a.ncols()];
    }
    let mut out = Vec::with_capacity(a.ncols());
    for (j, col) in a.as_mut_slice().chunks_exact_mut(n).enumerate() {
        let m = match mean {
            Some(mean) => mean[j],
            None => col.iter().sum::<f64>() / n as f64,
        };
        for e in col.iter_mut() {
            *e -= m;
        }
        out.push(m);
    }
    out
}

/// A neighbour-search key: the first components' scores and velocities.
type Key = [f64; 2 * LEAD_COMPONENTS];

/// The [`NEIGHBOURS`] nearest training frames of a key, found exactly
/// without scanning them all, by the structure that suits the number of
/// queries: a [`SortedWalk`] for a few (short gaps), a [`KdTree`] from
/// [`TREE_MIN_QUERIES`] (measured on the corpus evaluation: 2 s gaps
/// filled about a fifth faster, while for 0.1 s gaps building the tree
/// cost more than it saved). Either way each candidate's distance is
/// summed by chunks of four and abandoned once it exceeds the eighth
/// nearest so far (every term is positive).
enum NeighbourSearch {
    /// For a few queries.
    Walk(SortedWalk),
    /// For many.
    Tree(KdTree),
}

/// Queries from which the `KdTree` is built.
pub const TREE_MIN_QUERIES: usize = 60;

impl NeighbourSearch {
    /// The search over `keys` for about `queries` queries.
    fn new(keys: &[Key], queries: usize) -> Self {
        if queries >= TREE_MIN_QUERIES {
            NeighbourSearch::Tree(KdTree::new(keys))
        } else {
            NeighbourSearch::Walk(SortedWalk::new(keys))
        }
    }

    /// The nearest keys to `query` as (squared distance, index), nearest
    /// first (index `usize::MAX` past the last found), `skip` left out.
    fn nearest(&self, query: &Key, skip: Option<usize>) -> [(f64, usize); NEIGHBOURS] {
        match self {
            NeighbourSearch::Walk(w) => w.nearest(query, skip),
            NeighbourSearch::Tree(t) => t.nearest(query, skip),
        }
    }
}

/// Puts key `t` (`key`) among the `best` so far (nearest first) if it is
/// nearer to `query` than the last of them; its squared distance summed by
/// chunks of four and abandoned once it exceeds that last (every term is
/// positive).
#[inline(always)]
fn consider(query: &Key, key: &Key, t: usize, best: &mut [(f64, usize); NEIGHBOURS]) {
    let worst = best[NEIGHBOURS - 1].0;
    let mut d = 0.0;
    for (ka, kb) in query.chunks_exact(4).zip(key.chunks_exact(4)) {
        let (e0, e1, e2, e3) = (ka[0] - kb[0], ka[1] - kb[1], ka[2] - kb[2], ka[3] - kb[3]);
        d += (e0 * e0 + e1 * e1) + (e2 * e2 + e3 * e3);
        if d >= worst {
            return;
        }
    }
    let mut j = NEIGHBOURS - 1;
    while j > 0 && best[j - 1].0 > d {
        best[j] = best[j - 1];
        j -= 1;
    }
    best[j] = (d, t);
}

/// Exact nearest keys by a walk over the keys sorted on their first
/// coordinate (the largest component's score): from the query's place in
/// that order outwards, the nearer side first, stopping on a side once that
/// coordinate alone puts its next key beyond the eighth nearest so far.
/// Cheap to build; the k-d tree answers faster once there are many queries.
struct SortedWalk {
    /// The keys in the order of their first coordinate (walked in memory
    /// order).
    sorted: Vec<Key>,
    /// The index of each of them among the keys given.
    order: Vec<usize>,
    /// Their first coordinates.
    firsts: Vec<f64>,
}

impl SortedWalk {
    fn new(keys: &[Key]) -> Self {
        let mut order: Vec<usize> = (0..keys.len()).collect();
        order.sort_by(|&a, &b| keys[a][0].total_cmp(&keys[b][0]));
        SortedWalk {
            sorted: order.iter().map(|&t| keys[t]).collect(),
            firsts: order.iter().map(|&t| keys[t][0]).collect(),
            order,
        }
    }

    /// The nearest keys to `query` as (squared distance, index), nearest
    /// first (index `usize::MAX` past the last found), `skip` left out.
    fn nearest(&self, query: &Key, skip: Option<usize>) -> [(f64, usize); NEIGHBOURS] {
        let mut best = [(f64::INFINITY, usize::MAX); NEIGHBOURS];
        let q0 = query[0];
        let n = self.sorted.len();
        let start = self.firsts.partition_point(|&x| x < q0);
        let (mut left, mut right) = (start, start);
        loop {
            let worst = best[NEIGHBOURS - 1].0;
            let bound = |x: f64| (q0 - x) * (q0 - x);
            let dl = if left > 0 {
                bound(self.firsts[left - 1])
            } else {
                f64::INFINITY
            };
            let dr = if right < n {
                bound(self.firsts[right])
            } else {
                f64::INFINITY
            };
            // The nearer side's next key, unless even its first coordinate
            // puts it beyond the eighth nearest (then the other side's too).
            let pos = if dl <= dr {
                if dl >= worst {
                    break;
                }
                left -= 1;
                left
            } else {
                if dr >= worst {
                    break;
                }
                right += 1;
                right - 1
            };
            let t = self.order[pos];
            if Some(t) == skip {
                continue;
            }
            consider(query, &self.sorted[pos], t, &mut best);
        }
        best
    }
}

/// Exact nearest keys by a k-d tree: each node splits its keys at the
/// median of their widest coordinate, down to leaves of at most
/// [`LEAF_KEYS`]; searched nearer side first, a far side skipped once its
/// splitting plane lies beyond the eighth nearest so far. The keys of a
/// gait trial lie near one closed curve (the cycle, repeated), so few
/// leaves are opened.
struct KdTree {
    /// The keys, those of each leaf contiguous.
    keys: Vec<Key>,
    /// The index of each of them among the keys given.
    index: Vec<usize>,
    /// The tree, its root first.
    nodes: Vec<Node>,
}

/// Keys per leaf of the [`KdTree`], at most.
const LEAF_KEYS: usize = 8;

/// A node of the [`KdTree`].
enum Node {
    /// Keys `start..end`.
    Leaf { start: usize, end: usize },
    /// Keys with coordinate `axis` at most `value` under `low`, at least
    /// `value` under `high`.
    Split {
        axis: usize,
        value: f64,
        low: usize,
        high: usize,
    },
}

impl KdTree {
    fn new(keys: &[Key]) -> Self {
        let mut index: Vec<usize> = (0..keys.len()).collect();
        let mut nodes = Vec::new();
        Self::build(keys, &mut index, 0, &mut nodes);
        KdTree {
            keys: index.iter().map(|&t| keys[t]).collect(),
            index,
            nodes,
        }
    }

    /// Builds the subtree of `index` (the keys at `offset..` of the final
    /// order), returning its node.
    fn build(keys: &[Key], index: &mut [usize], offset: usize, nodes: &mut Vec<Node>) -> usize {
        let id = nodes.len();
        let n = index.len();
        if n <= LEAF_KEYS {
            nodes.push(Node::Leaf {
                start: offset,
                end: offset + n,
            });
            return id;
        }
        // The widest coordinate, over about 32 of the keys (which one is
        // split changes only how fast the search is, never what it finds).
        let mut lo = [f64::INFINITY; 2 * LEAD_COMPONENTS];
        let mut hi = [f64::NEG_INFINITY; 2 * LEAD_COMPONENTS];
        for &t in index.iter().step_by((n / 32).max(1)) {
            for (a, &x) in keys[t].iter().enumerate() {
                if x < lo[a] {
                    lo[a] = x;
                }
                if x > hi[a] {
                    hi[a] = x;
                }
            }
        }
        let axis = (0..2 * LEAD_COMPONENTS)
            .max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b])))
            .unwrap_or(0);
        let mid = n / 2;
        // The median on (coordinate, key) pairs side by side in memory.
        let mut pairs: Vec<(f64, usize)> = index.iter().map(|&t| (keys[t][axis], t)).collect();
        pairs.select_nth_unstable_by(mid, |a, b| a.0.total_cmp(&b.0));
        for (slot, p) in index.iter_mut().zip(&pairs) {
            *slot = p.1;
        }
        let value = pairs[mid].0;
        nodes.push(Node::Leaf { start: 0, end: 0 });
        let (low_keys, high_keys) = index.split_at_mut(mid);
        let low = Self::build(keys, low_keys, offset, nodes);
        let high = Self::build(keys, high_keys, offset + mid, nodes);
        nodes[id] = Node::Split {
            axis,
            value,
            low,
            high,
        };
        id
    }

    /// The nearest keys to `query` as (squared distance, index), nearest
    /// first (index `usize::MAX` past the last found), `skip` left out.
    fn nearest(&self, query: &Key, skip: Option<usize>) -> [(f64, usize); NEIGHBOURS] {
        let mut best = [(f64::INFINITY, usize::MAX); NEIGHBOURS];
        if self.keys.is_empty() {
            return best;
        }
        // Nodes still to open, with a lower bound on their keys' distance.
        let mut stack: Vec<(usize, f64)> = Vec::with_capacity(32);
        stack.push((0, 0.0));
        while let Some((node, bound)) = stack.pop() {
            if bound >= best[NEIGHBOURS - 1].0 {
                continue;
            }
            match self.nodes[node] {
                Node::Split {
                    axis,
                    value,
                    low,
                    high,
                } => {
                    let diff = query[axis] - value;
                    let (near, far) = if diff < 0.0 { (low, high) } else { (high, low) };
                    stack.push((far, bound.max(diff * diff)));
                    stack.push((near, bound));
                }
                Node::Leaf { start, end } => {
                    for pos in start..end {
                        let t = self.index[pos];
                        if Some(t) == skip {
                            continue;
                        }
                        consider(query, &self.keys[pos], t, &mut best);
                    }
                }
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    #[test]
    fn ridge_regression_is_the_shrunk_regression_on_every_component() {
        let mut rng = Rng::new(5);
        let (frames, n) = (60, 9);
        let x = DMatrix::from_fn(frames, n, |_, j| (rng.uniform() - 0.5) * (1.0 + j as f64));
        let y = DMatrix::from_fn(frames, 3, |f, k| x[(f, k)] - 0.5 * x[(f, k + 3)]);
        let cov = x.transpose() * &x;
        let xty = x.transpose() * &y;
        let total = cov.diagonal().sum();
        let ridge = ridge_regression(&cov, &xty, total).unwrap();
        // Component by component through the eigendecomposition.
        let all = truncated_regression(&cov, &xty, total, n).unwrap();
        assert!((&ridge - &all).norm() < 1e-9 * ridge.norm());
        // Nearly the least-squares solution (the shrinkage, 1e-5 of the
        // total variance, is a few thousandths of the smallest component's
        // here): the marker's coefficients come back.
        assert!((ridge[(0, 0)] - 1.0).abs() < 1e-2 && (ridge[(3, 0)] + 0.5).abs() < 1e-2);
        // Fewer components: another, smaller fit.
        let two = truncated_regression(&cov, &xty, total, 2).unwrap();
        assert!((&two - &ridge).norm() > 0.1 * ridge.norm());
    }

    #[test]
    fn the_leading_subspace_is_the_leading_eigenvectors_span() {
        let mut rng = Rng::new(11);
        // A covariance like the donors': 30 features from a few dominant
        // directions, a decaying tail and noise; then one of rank 4 < 6.
        for rank in [30, 4] {
            let (n, frames) = (30, 200);
            // Component c: a sinusoid in time on random loadings, its
            // amplitude decaying with c (distinct eigenvalues).
            let loadings: Vec<f64> = (0..rank * n).map(|_| rng.uniform() - 0.5).collect();
            let noise: Vec<f64> = (0..frames * n).map(|_| rng.uniform() - 0.5).collect();
            let x = DMatrix::from_fn(frames, n, |f, j| {
                (0..rank)
                    .map(|c| {
                        let amplitude = 100.0 / (1.0 + c as f64).powf(1.5);
                        amplitude
                            * (f as f64 * 0.05 * (c + 1) as f64 + c as f64).sin()
                            * loadings[c * n + j]
                    })
                    .sum::<f64>()
                    + if rank == n {
                        0.01 * noise[f * n + j]
                    } else {
                        0.0
                    }
            });
            let c = x.transpose() * &x;
            let basis = leading_subspace(&c, LEAD_COMPONENTS);
            assert_eq!(basis.ncols(), LEAD_COMPONENTS);
            assert!(basis.iter().all(|v| v.is_finite()));
            let eig = SymmetricEigen::new(c.clone());
            let mut order: Vec<usize> = (0..n).collect();
            order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
            let k = LEAD_COMPONENTS.min(rank);
            let v = DMatrix::from_fn(n, k, |r, j| eig.eigenvectors[(r, order[j])]);
            // Every leading eigenvector lies in the span found (its
            // projection keeps its length), and what is found is
            // orthonormal.
            for j in 0..k {
                let e = v.column(j);
                let projected = &basis * (basis.transpose() * e);
                assert!(
                    (projected - e).norm() < 1e-3,
                    "rank {rank}, eigenvector {j}"
                );
            }
            let gram = basis.transpose() * &basis;
            for i in 0..k {
                assert!((gram[(i, i)] - 1.0).abs() < 1e-9);
                for j in 0..k {
                    if i != j {
                        assert!(gram[(i, j)].abs() < 1e-9);
                    }
                }
            }
        }
    }

    #[test]
    fn the_neighbour_search_finds_what_a_full_scan_finds() {
        let mut rng = Rng::new(7);
        for n in [0, 3, 8, 9, 50, 400] {
            // Gait-like keys: the first coordinate spread widest, and runs
            // of equal first coordinates.
            let keys: Vec<Key> = (0..n)
                .map(|i| {
                    std::array::from_fn(|c| {
                        let x = rng.uniform() * 2.0 - 1.0;
                        if c == 0 {
                            100.0 * ((i / 3) as f64 * 0.37).sin()
                        } else {
                            10.0 * x
                        }
                    })
                })
                .collect();
            for q in 0..20 {
                let query: Key = std::array::from_fn(|c| {
                    (rng.uniform() * 2.0 - 1.0) * if c == 0 { 120.0 } else { 12.0 }
                });
                let skip = (n > 0 && q % 2 == 0).then(|| q % n);
                let mut all: Vec<(f64, usize)> = (0..n)
                    .filter(|&t| Some(t) != skip)
                    .map(|t| {
                        let d = query
                            .iter()
                            .zip(&keys[t])
                            .map(|(a, b)| (a - b) * (a - b))
                            .sum::<f64>();
                        (d, t)
                    })
                    .collect();
                all.sort_by(|a, b| a.0.total_cmp(&b.0));
                // Both structures: the walk (few queries), the tree (many).
                for queries in [1, TREE_MIN_QUERIES] {
                    let found = NeighbourSearch::new(&keys, queries).nearest(&query, skip);
                    for (j, want) in all.iter().take(NEIGHBOURS).enumerate() {
                        assert_eq!(found[j].1, want.1, "n {n}, query {q}, rank {j}");
                        assert!((found[j].0 - want.0).abs() <= 1e-9 * want.0.max(1.0));
                    }
                    for b in found.iter().skip(all.len().min(NEIGHBOURS)) {
                        assert_eq!(b.1, usize::MAX);
                    }
                }
            }
        }
    }
}
