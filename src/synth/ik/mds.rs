//! Torczon's multidirectional search (Torczon 1989, "Multi-directional
//! search: a direct search algorithm for parallel machines"): a simplex
//! of n + 1 points that reflects every vertex through the best one,
//! expands the reflection when it improves, and contracts otherwise. It
//! needs no derivatives (f2 and f1 are cheap to evaluate, awkward to
//! differentiate through the finite-difference velocities) and, unlike
//! Nelder–Mead, its simplex never degenerates.

/// Search settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MdsOptions {
    /// Edge length of the first simplex (along each coordinate).
    pub initial_step: f64,
    /// Stop when the simplex's largest edge from the best vertex is below.
    pub tolerance: f64,
    /// Stop after this many iterations.
    pub max_iterations: usize,
}

/// The result of a search.
#[derive(Clone, Debug, PartialEq)]
pub struct MdsResult<const N: usize> {
    /// The best point found.
    pub x: [f64; N],
    /// f there.
    pub f: f64,
    /// Iterations run.
    pub iterations: usize,
    /// Evaluations of f.
    pub evaluations: usize,
}

/// The n + 1 vertices of a simplex (or their values), on the stack:
/// vertex 0 apart from the n others, since `[T; N + 1]` cannot be
/// written for a generic N.
#[derive(Clone, Copy)]
struct Vertices<T: Copy, const N: usize> {
    first: T,
    rest: [T; N],
}

impl<T: Copy, const N: usize> Vertices<T, N> {
    fn new(fill: T) -> Self {
        Vertices {
            first: fill,
            rest: [fill; N],
        }
    }
}

impl<T: Copy, const N: usize> std::ops::Index<usize> for Vertices<T, N> {
    type Output = T;
    fn index(&self, i: usize) -> &T {
        if i == 0 {
            &self.first
        } else {
            &self.rest[i - 1]
        }
    }
}

impl<T: Copy, const N: usize> std::ops::IndexMut<usize> for Vertices<T, N> {
    fn index_mut(&mut self, i: usize) -> &mut T {
        if i == 0 {
            &mut self.first
        } else {
            &mut self.rest[i - 1]
        }
    }
}

/// The first vertex of least value (ties to the lowest index).
fn best_of<const N: usize>(fv: &Vertices<f64, N>) -> usize {
    (0..=N)
        .min_by(|&a, &b| fv[a].total_cmp(&fv[b]))
        .unwrap_or(0)
}

/// Minimises `f` from `x0` by multidirectional search. The best value
/// never increases from one iteration to the next, and is at most f(x0).
pub fn multidirectional_search<const N: usize>(
    f: &mut dyn FnMut(&[f64; N]) -> f64,
    x0: [f64; N],
    o: &MdsOptions,
) -> MdsResult<N> {
    let f0 = f(&x0);
    let mut r = multidirectional_search_from(f, x0, f0, o);
    r.evaluations += 1;
    r
}

/// [`multidirectional_search`] from `x0` whose value `f0` = f(x0) is
/// already known (not evaluated again, nor counted). No heap allocation.
pub fn multidirectional_search_from<const N: usize>(
    f: &mut dyn FnMut(&[f64; N]) -> f64,
    x0: [f64; N],
    f0: f64,
    o: &MdsOptions,
) -> MdsResult<N> {
    // Vertices: x0 and x0 + h e_i.
    let mut v = Vertices::<[f64; N], N>::new(x0);
    let mut fv = Vertices::<f64, N>::new(f0);
    for i in 1..=N {
        v[i][i - 1] += o.initial_step;
        fv[i] = f(&v[i]);
    }
    let mut evaluations = N;
    let mut iterations = 0;
    let mut b = best_of(&fv);
    let mut trial = Vertices::<[f64; N], N>::new([0.0; N]);
    let mut ft = Vertices::<f64, N>::new(0.0);
    let mut expanded = Vertices::<[f64; N], N>::new([0.0; N]);
    let mut fe = Vertices::<f64, N>::new(f64::INFINITY);
    while iterations < o.max_iterations {
        let mut size = 0.0;
        for i in 0..=N {
            let d = v[i]
                .iter()
                .zip(&v[b])
                .map(|(a, c)| (a - c).abs())
                .fold(0.0, f64::max);
            size = f64::max(size, d);
        }
        if size < o.tolerance {
            break;
        }
        iterations += 1;
        let best = v[b];
        let fbest = fv[b];
        // Reflection: r_i = 2 v_b − v_i.
        let mut reflected_min = f64::INFINITY;
        for i in 0..=N {
            if i == b {
                continue;
            }
            trial[i] = std::array::from_fn(|k| 2.0 * best[k] - v[i][k]);
            ft[i] = f(&trial[i]);
            evaluations += 1;
            reflected_min = reflected_min.min(ft[i]);
        }
        if reflected_min < fbest {
            // Expansion: e_i = 3 v_b − 2 v_i.
            let mut expanded_min = f64::INFINITY;
            for i in 0..=N {
                if i == b {
                    fe[i] = f64::INFINITY;
                    continue;
                }
                expanded[i] = std::array::from_fn(|k| 3.0 * best[k] - 2.0 * v[i][k]);
                fe[i] = f(&expanded[i]);
                evaluations += 1;
                expanded_min = expanded_min.min(fe[i]);
            }
            let (pts, vals) = if expanded_min < reflected_min {
                (&expanded, &fe)
            } else {
                (&trial, &ft)
            };
            for i in 0..=N {
                if i != b {
                    v[i] = pts[i];
                    fv[i] = vals[i];
                }
            }
        } else {
            // Contraction: c_i = (v_b + v_i) / 2.
            for i in 0..=N {
                if i == b {
                    continue;
                }
                v[i] = std::array::from_fn(|k| (best[k] + v[i][k]) / 2.0);
                fv[i] = f(&v[i]);
                evaluations += 1;
            }
        }
        b = best_of(&fv);
    }
    MdsResult {
        x: v[b],
        f: fv[b],
        iterations,
        evaluations,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn it_finds_the_minimum_of_known_functions() {
        let o = MdsOptions {
            initial_step: 0.5,
            tolerance: 1e-9,
            max_iterations: 10_000,
        };
        // A shifted, scaled bowl in 5 dimensions.
        let mut bowl = |x: &[f64; 5]| {
            x.iter()
                .enumerate()
                .map(|(i, v)| (i as f64 + 1.0) * (v - 0.1 * i as f64).powi(2))
                .sum::<f64>()
        };
        let r = multidirectional_search(&mut bowl, [1.0; 5], &o);
        for (i, v) in r.x.iter().enumerate() {
            assert!((v - 0.1 * i as f64).abs() < 1e-6, "{r:?}");
        }
        // Rosenbrock's curved valley, where an axis-aligned simplex crawls
        // (Torczon's method is known to be slow there): near (1, 1).
        let mut rosen = |x: &[f64; 2]| 100.0 * (x[1] - x[0] * x[0]).powi(2) + (1.0 - x[0]).powi(2);
        let r = multidirectional_search(&mut rosen, [-1.2, 1.0], &o);
        assert!(
            (r.x[0] - 1.0).abs() < 1e-2 && (r.x[1] - 1.0).abs() < 1e-2,
            "{r:?}"
        );
        assert!(r.f < 1e-4, "{r:?}");
        // Never worse than the start, and monotone: a function that
        // records every value seen.
        let mut best = f64::INFINITY;
        let mut history = Vec::new();
        let mut abs = |x: &[f64; 3]| {
            let v = x.iter().map(|a| a.abs()).sum::<f64>();
            best = f64::min(best, v);
            history.push(best);
            v
        };
        let r = multidirectional_search(
            &mut abs,
            [0.3, -0.7, 2.0],
            &MdsOptions {
                max_iterations: 50,
                ..o
            },
        );
        assert!(r.f < 0.1, "{r:?}");
        assert_eq!(r.evaluations, history.len());
        // The best vertex is the best point ever evaluated.
        assert_eq!(Some(&r.f), history.last());
    }
}
