//! The Markov network of paper 003 (Wuhrer et al.), §4 and §6: Gaussian potentials and exact
//! inference on a tree by belief propagation (Pearl 1988), in the log domain.
//!
//! A network is a forest given by each node's parent. Node `i` has `unary[i].len()` labels
//! (its candidate vertices `F_i`); each non-root node has a table of log edge potentials
//! `pairwise[i][a * n_parent + b]` for its label `a` and its parent's label `b`.
//! [`max_product`] finds the most probable labelling (Eq. 1's maximum), [`sum_product`] every
//! node's marginal distribution; both are exact on a tree and cost
//! `O(Σ_i |F_i| · |F_parent(i)|)`.

use bodymark_spectral::faer;
use faer::linalg::solvers::Solve;
use serde::{Deserialize, Serialize};

/// A multivariate Gaussian density, kept as mean, precision and log normaliser.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Gaussian {
    /// Mean.
    pub mean: Vec<f64>,
    /// Inverse covariance, row-major `d × d`.
    pub precision: Vec<f64>,
    /// `-(d ln 2π + ln det Σ) / 2`.
    pub log_norm: f64,
}

impl Gaussian {
    /// Maximum-likelihood Gaussian of `rows` (Duda, Hart & Stork 2001, §3.2; paper 003 §5),
    /// the covariance shrunk towards its mean variance times the identity by `shrinkage` in
    /// `[0, 1)` (and floored by `1e-9` of it) so that it is invertible with few samples.
    /// `None` without rows or when the rows differ in length.
    pub fn fit(rows: &[Vec<f64>], shrinkage: f64) -> Option<Gaussian> {
        let n = rows.len();
        let d = rows.first()?.len();
        if d == 0 || rows.iter().any(|r| r.len() != d) {
            return None;
        }
        let mut mean = vec![0.0; d];
        for r in rows {
            for (m, x) in mean.iter_mut().zip(r) {
                *m += x / n as f64;
            }
        }
        let mut cov = faer::Mat::<f64>::zeros(d, d);
        for r in rows {
            for i in 0..d {
                for j in 0..d {
                    cov[(i, j)] += (r[i] - mean[i]) * (r[j] - mean[j]) / n as f64;
                }
            }
        }
        let trace = (0..d).map(|i| cov[(i, i)]).sum::<f64>() / d as f64;
        let floor = trace.max(1e-12);
        let s = shrinkage.clamp(0.0, 0.999);
        for i in 0..d {
            for j in 0..d {
                cov[(i, j)] *= 1.0 - s;
            }
            cov[(i, i)] += s * floor + 1e-9 * floor;
        }
        let llt = cov.llt(faer::Side::Lower).ok()?;
        let log_det: f64 = (0..d).map(|i| 2.0 * llt.L()[(i, i)].ln()).sum();
        let inv = llt.solve(faer::Mat::<f64>::identity(d, d));
        let precision = (0..d * d).map(|k| inv[(k / d, k % d)]).collect();
        Some(Gaussian {
            mean,
            precision,
            log_norm: -0.5 * (d as f64 * (2.0 * std::f64::consts::PI).ln() + log_det),
        })
    }

    /// Dimension.
    pub fn dims(&self) -> usize {
        self.mean.len()
    }

    /// Squared Mahalanobis distance of `x` from the mean.
    pub fn mahalanobis2(&self, x: &[f64]) -> f64 {
        let d = self.dims();
        let mut q = 0.0;
        for i in 0..d {
            let di = x[i] - self.mean[i];
            let row = &self.precision[i * d..(i + 1) * d];
            let mut s = 0.0;
            for j in 0..d {
                s += row[j] * (x[j] - self.mean[j]);
            }
            q += di * s;
        }
        q
    }

    /// Log density at `x` (which must have [`Gaussian::dims`] entries).
    pub fn log_pdf(&self, x: &[f64]) -> f64 {
        self.log_norm - 0.5 * self.mahalanobis2(x)
    }
}

/// Log potentials of a network (see the module documentation for the layout).
#[derive(Debug, Clone, PartialEq)]
pub struct Factors {
    /// Each node's parent (`None` for a root). Parents must form a forest.
    pub parent: Vec<Option<usize>>,
    /// Log node potential of each label of each node.
    pub unary: Vec<Vec<f64>>,
    /// Log edge potentials to the parent, `[a * n_parent + b]`; empty for roots.
    pub pairwise: Vec<Vec<f64>>,
}

/// The nodes of a forest in an order where every parent comes before its children, or `None`
/// when the parents have a cycle or point past the end.
pub fn topological_order(parent: &[Option<usize>]) -> Option<Vec<usize>> {
    let n = parent.len();
    let mut children = vec![Vec::new(); n];
    let mut order = Vec::with_capacity(n);
    for (i, p) in parent.iter().enumerate() {
        match *p {
            None => order.push(i),
            Some(p) if p < n && p != i => children[p].push(i),
            Some(_) => return None,
        }
    }
    let mut k = 0;
    while k < order.len() {
        let i = order[k];
        order.extend(children[i].iter().copied());
        k += 1;
    }
    (order.len() == n).then_some(order)
}

fn log_sum_exp(x: impl Iterator<Item = f64>) -> f64 {
    let v: Vec<f64> = x.collect();
    let m = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !m.is_finite() {
        return m;
    }
    m + v.iter().map(|x| (x - m).exp()).sum::<f64>().ln()
}

/// Check the factors' shapes; the topological order on success.
fn check(f: &Factors) -> Result<Vec<usize>, String> {
    let n = f.parent.len();
    if f.unary.len() != n || f.pairwise.len() != n {
        return Err("one unary and one pairwise table per node".into());
    }
    if let Some(i) = (0..n).find(|&i| f.unary[i].is_empty()) {
        return Err(format!("node {i} has no label"));
    }
    let order = topological_order(&f.parent).ok_or("the parents do not form a forest")?;
    for i in 0..n {
        let want = f.parent[i].map_or(0, |p| f.unary[i].len() * f.unary[p].len());
        if f.pairwise[i].len() != want {
            return Err(format!(
                "node {i}: {} edge potentials, {want} expected",
                f.pairwise[i].len()
            ));
        }
    }
    Ok(order)
}

/// Per node: beliefs, messages to the parent, and the maximising labels.
type Upward = (Vec<Vec<f64>>, Vec<Vec<f64>>, Vec<Vec<usize>>);

/// Upward messages: `belief[i][a]` = unary plus the messages of `i`'s children; `msg[i][b]`
/// = the message of `i` to its parent (reduced by max or log-sum-exp); `arg[i][b]` the
/// maximising label of `i` (max only).
fn upward(f: &Factors, order: &[usize], max: bool) -> Upward {
    let n = f.parent.len();
    let mut belief: Vec<Vec<f64>> = f.unary.clone();
    let mut msg: Vec<Vec<f64>> = vec![Vec::new(); n];
    let mut arg: Vec<Vec<usize>> = vec![Vec::new(); n];
    for &i in order.iter().rev() {
        let Some(p) = f.parent[i] else {
            continue;
        };
        let (na, nb) = (f.unary[i].len(), f.unary[p].len());
        let mut m = vec![f64::NEG_INFINITY; nb];
        let mut am = vec![0usize; nb];
        for (b, (mb, ab)) in m.iter_mut().zip(am.iter_mut()).enumerate() {
            let vals = (0..na).map(|a| belief[i][a] + f.pairwise[i][a * nb + b]);
            if max {
                for (a, v) in vals.enumerate() {
                    if v > *mb {
                        *mb = v;
                        *ab = a;
                    }
                }
            } else {
                *mb = log_sum_exp(vals);
            }
        }
        for (bp, mb) in belief[p].iter_mut().zip(&m) {
            *bp += mb;
        }
        msg[i] = m;
        arg[i] = am;
    }
    (belief, msg, arg)
}

/// The most probable labelling of a forest (max-product belief propagation) and its log
/// score `Σ unary + Σ pairwise`.
///
/// # Errors
/// A message for factors of the wrong shape or parents that are not a forest.
pub fn max_product(f: &Factors) -> Result<(Vec<usize>, f64), String> {
    let order = check(f)?;
    let (belief, _, arg) = upward(f, &order, true);
    let mut label = vec![0usize; f.parent.len()];
    let mut score = 0.0;
    for &i in &order {
        match f.parent[i] {
            None => {
                let (a, v) =
                    belief[i]
                        .iter()
                        .enumerate()
                        .fold(
                            (0, f64::NEG_INFINITY),
                            |b, (a, &v)| if v > b.1 { (a, v) } else { b },
                        );
                label[i] = a;
                score += v;
            }
            Some(p) => label[i] = arg[i][label[p]],
        }
    }
    Ok((label, score))
}

/// Every node's marginal distribution over its labels (sum-product belief propagation) and
/// the log partition function `ln Σ exp(score)`.
///
/// # Errors
/// As [`max_product`].
pub fn sum_product(f: &Factors) -> Result<(Vec<Vec<f64>>, f64), String> {
    let order = check(f)?;
    let n = f.parent.len();
    let (belief, msg, _) = upward(f, &order, false);
    // `down[i][a]`: the message into `i` from its parent's side.
    let mut down: Vec<Vec<f64>> = (0..n).map(|i| vec![0.0; f.unary[i].len()]).collect();
    let mut log_z = 0.0;
    for &i in &order {
        let Some(p) = f.parent[i] else {
            log_z += log_sum_exp(belief[i].iter().copied());
            continue;
        };
        let (na, nb) = (f.unary[i].len(), f.unary[p].len());
        // The parent's full belief without `i`'s own message.
        let rest: Vec<f64> = (0..nb)
            .map(|b| belief[p][b] + down[p][b] - msg[i][b])
            .collect();
        down[i] = (0..na)
            .map(|a| log_sum_exp((0..nb).map(|b| rest[b] + f.pairwise[i][a * nb + b])))
            .collect();
    }
    let marginals = (0..n)
        .map(|i| {
            let lp: Vec<f64> = (0..f.unary[i].len())
                .map(|a| belief[i][a] + down[i][a])
                .collect();
            let z = log_sum_exp(lp.iter().copied());
            lp.iter().map(|v| (v - z).exp()).collect()
        })
        .collect();
    Ok((marginals, log_z))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn random_factors(parent: Vec<Option<usize>>, labels: &[usize], seed: u64) -> Factors {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let unary: Vec<Vec<f64>> = labels
            .iter()
            .map(|&k| (0..k).map(|_| rng.random_range(-2.0..2.0)).collect())
            .collect();
        let pairwise = (0..labels.len())
            .map(|i| match parent[i] {
                None => Vec::new(),
                Some(p) => (0..labels[i] * labels[p])
                    .map(|_| rng.random_range(-2.0..2.0))
                    .collect(),
            })
            .collect();
        Factors {
            parent,
            unary,
            pairwise,
        }
    }

    /// Every labelling with its log score.
    fn brute_force(f: &Factors) -> Vec<(Vec<usize>, f64)> {
        let n = f.parent.len();
        let mut out = Vec::new();
        let mut x = vec![0usize; n];
        loop {
            let mut s = 0.0;
            for i in 0..n {
                s += f.unary[i][x[i]];
                if let Some(p) = f.parent[i] {
                    s += f.pairwise[i][x[i] * f.unary[p].len() + x[p]];
                }
            }
            out.push((x.clone(), s));
            let mut k = 0;
            loop {
                if k == n {
                    return out;
                }
                x[k] += 1;
                if x[k] < f.unary[k].len() {
                    break;
                }
                x[k] = 0;
                k += 1;
            }
        }
    }

    #[test]
    fn belief_propagation_equals_brute_force_on_small_forests() {
        // A tree of five (a root with a chain and a leaf) and a forest of two trees.
        let shapes: [(Vec<Option<usize>>, Vec<usize>); 2] = [
            (
                vec![None, Some(0), Some(1), Some(0), Some(2)],
                vec![3, 2, 4, 3, 2],
            ),
            (vec![Some(2), None, None, Some(1)], vec![2, 3, 3, 4]),
        ];
        for (seed, (parent, labels)) in shapes.into_iter().enumerate() {
            let f = random_factors(parent, &labels, seed as u64);
            let all = brute_force(&f);
            let z = log_sum_exp(all.iter().map(|c| c.1));
            let best = all
                .iter()
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap()
                .clone();
            let (map, score) = max_product(&f).unwrap();
            assert_eq!(map, best.0);
            assert!((score - best.1).abs() < 1e-12);
            let (marg, log_z) = sum_product(&f).unwrap();
            assert!((log_z - z).abs() < 1e-10, "{log_z} vs {z}");
            for i in 0..labels.len() {
                for (a, m) in marg[i].iter().enumerate() {
                    let want: f64 = all
                        .iter()
                        .filter(|c| c.0[i] == a)
                        .map(|c| (c.1 - z).exp())
                        .sum();
                    assert!((m - want).abs() < 1e-10, "node {i} label {a}");
                }
                assert_eq!(marg[i].len(), labels[i]);
            }
        }
    }

    #[test]
    fn bad_shapes_are_refused() {
        let mut f = random_factors(vec![None, Some(0)], &[2, 2], 1);
        f.pairwise[1].pop();
        assert!(max_product(&f).unwrap_err().contains("edge potentials"));
        let cyc = random_factors(vec![Some(1), Some(0)], &[2, 2], 1);
        assert!(sum_product(&cyc).unwrap_err().contains("forest"));
        assert_eq!(
            topological_order(&[None, Some(0), Some(1)]),
            Some(vec![0, 1, 2])
        );
        assert_eq!(topological_order(&[Some(5)]), None);
    }

    #[test]
    fn gaussian_fit_matches_the_sample_moments() {
        // Two-dimensional samples: mean (1, -2), covariance diag(4, 1) and correlation.
        let rows: Vec<Vec<f64>> = vec![
            vec![3.0, -1.0],
            vec![-1.0, -3.0],
            vec![1.0, -1.0],
            vec![1.0, -3.0],
        ];
        let g = Gaussian::fit(&rows, 0.0).unwrap();
        assert_eq!(g.mean, vec![1.0, -2.0]);
        // Σ = [[2, 1], [1, 1]] → Σ⁻¹ = [[1, -1], [-1, 2]], det 1.
        let want = [1.0, -1.0, -1.0, 2.0];
        for (a, b) in g.precision.iter().zip(want) {
            assert!((a - b).abs() < 1e-6, "{:?}", g.precision);
        }
        let ln2pi = (2.0 * std::f64::consts::PI).ln();
        assert!((g.log_pdf(&[1.0, -2.0]) + ln2pi).abs() < 1e-6);
        assert!((g.mahalanobis2(&[2.0, -2.0]) - 1.0).abs() < 1e-6);
        // Shrinkage makes one sample's covariance invertible.
        assert!(Gaussian::fit(&rows[..1], 0.5).is_some());
        assert!(Gaussian::fit(&[], 0.1).is_none());
        assert!(Gaussian::fit(&[vec![1.0], vec![1.0, 2.0]], 0.1).is_none());
    }
}
