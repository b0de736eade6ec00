//! Histogram gradient-boosted decision trees: multi-class soft-max classification and
//! squared-error regression, small enough to embed and fast enough to run per vertex.
//!
//! Implements Friedman (2001), "Greedy function approximation: a gradient boosting machine",
//! Algorithm 6 (K-class logistic boosting), with the second-order (Newton) leaf values and the
//! regularised split gain of Chen & Guestrin (2016), "XGBoost: A scalable tree boosting
//! system", Eq. (6)–(7): $\text{gain} = \tfrac12\big[\tfrac{G_L^2}{H_L+\lambda} +
//! \tfrac{G_R^2}{H_R+\lambda} - \tfrac{G^2}{H+\lambda}\big]$, leaf $w = -G/(H+\lambda)$, and
//! the histogram (quantile-binned) split search of Ke et al. (2017), "LightGBM", §2 (with the
//! parent-minus-sibling histogram subtraction).
//! Deviations from the papers: depth-wise growth only; no missing-value direction (NaN goes
//! right); row subsampling per round (stochastic gradient boosting, Friedman 2002).
//!
//! Training is deterministic for a given seed, whatever the number of threads: histograms are
//! built per feature in parallel, each by one thread in row order.
//!
//! ```
//! use bodymark_segment::gbdt::{Gbdt, GbdtParams, Objective};
//! // Two classes separated at x = 0.5.
//! let x: Vec<f32> = (0..200).map(|i| i as f32 / 200.0).collect();
//! let y: Vec<f32> = x.iter().map(|&v| if v > 0.5 { 1.0 } else { 0.0 }).collect();
//! let params = GbdtParams { rounds: 20, ..GbdtParams::default() };
//! let m = Gbdt::train(&x, 1, &y, None, Objective::Softmax { classes: 2 }, &params).unwrap();
//! assert!(m.predict_proba(&[0.9])[1] > 0.9);
//! assert!(m.predict_proba(&[0.1])[0] > 0.9);
//! ```

use crate::{Error, Result};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// What the trees fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Objective {
    /// `classes`-way soft-max classification; targets are class indices `0..classes` stored as
    /// `f32`. One tree per class and round.
    Softmax {
        /// Number of classes (≥ 2).
        classes: usize,
    },
    /// Least-squares regression of a real target; one tree per round.
    SquaredError,
}

impl Objective {
    /// Number of model outputs (trees per round).
    pub fn outputs(&self) -> usize {
        match *self {
            Objective::Softmax { classes } => classes,
            Objective::SquaredError => 1,
        }
    }
}

/// Training settings. `Default` gives the values stated per field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GbdtParams {
    /// Boosting rounds (default 120).
    pub rounds: usize,
    /// Shrinkage applied to every leaf (default 0.15).
    pub learning_rate: f32,
    /// Largest tree depth (default 6, so at most 64 leaves).
    pub max_depth: usize,
    /// Smallest hessian sum on each side of a split (default 1.0; with unit weights and the
    /// soft-max hessian `p(1-p) ≤ 1/4` this is at least four samples).
    pub min_child_weight: f32,
    /// L2 regularisation `λ` of the leaf values (default 1.0).
    pub lambda: f32,
    /// Smallest gain for a split (default 0).
    pub min_gain: f32,
    /// Fraction of rows drawn (without replacement) for each round (default 0.5).
    pub subsample: f32,
    /// Largest number of histogram bins per feature, 2 … 256 (default 64).
    pub bins: usize,
    /// Seed of the row subsampling (default 7).
    pub seed: u64,
}

impl Default for GbdtParams {
    fn default() -> Self {
        GbdtParams {
            rounds: 120,
            learning_rate: 0.15,
            max_depth: 6,
            min_child_weight: 1.0,
            lambda: 1.0,
            min_gain: 0.0,
            subsample: 0.5,
            bins: 64,
            seed: 7,
        }
    }
}

/// One node of a tree: a split (`feature < u16::MAX`) or a leaf.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct Node {
    /// Split feature, or `u16::MAX` for a leaf.
    feature: u16,
    /// Rows with `x[feature] <= threshold` go left.
    threshold: f32,
    /// Left child (split) or unused (leaf).
    left: u32,
    /// Right child (split) or unused (leaf).
    right: u32,
    /// Leaf value (already shrunk by the learning rate).
    value: f32,
}

const LEAF: u16 = u16::MAX;

/// A regression tree stored as a flat node array (root at 0).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Tree {
    nodes: Vec<Node>,
}

impl Tree {
    #[inline]
    fn eval(&self, row: &[f32]) -> f32 {
        let mut i = 0usize;
        loop {
            let n = &self.nodes[i];
            if n.feature == LEAF {
                return n.value;
            }
            // NaN compares false and goes right.
            i = if row[n.feature as usize] <= n.threshold {
                n.left as usize
            } else {
                n.right as usize
            };
        }
    }
}

/// A trained ensemble.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Gbdt {
    objective: Objective,
    features: usize,
    /// Initial score per output (log class priors, or the weighted mean).
    base: Vec<f32>,
    /// Trees, round-major: tree `r·K + k` is output `k` of round `r`.
    trees: Vec<Tree>,
    /// Total split gain per feature (importance).
    importance: Vec<f32>,
}

/// Per-feature quantile bin edges and the binned design matrix (column-major `u8`).
struct Binned {
    edges: Vec<Vec<f32>>,
    codes: Vec<u8>,
    n: usize,
}

impl Binned {
    fn new(x: &[f32], n: usize, d: usize, bins: usize) -> Binned {
        let edges: Vec<Vec<f32>> = (0..d)
            .into_par_iter()
            .map(|f| {
                // Quantiles over (at most) 200k evenly strided rows.
                let stride = (n / 200_000).max(1);
                let mut v: Vec<f32> = (0..n)
                    .step_by(stride)
                    .map(|i| x[i * d + f])
                    .filter(|v| v.is_finite())
                    .collect();
                v.sort_by(|a, b| a.total_cmp(b));
                let mut e: Vec<f32> = Vec::with_capacity(bins);
                if !v.is_empty() {
                    for b in 1..bins {
                        let q = v[(b * (v.len() - 1)) / bins];
                        if e.last().is_none_or(|&l| q > l) {
                            e.push(q);
                        }
                    }
                    // The largest value needs no edge (everything ≤ it goes left of nothing).
                    if e.last() == v.last() {
                        e.pop();
                    }
                }
                e
            })
            .collect();
        let mut codes = vec![0u8; n * d];
        codes
            .par_chunks_mut(n.max(1))
            .enumerate()
            .for_each(|(f, col)| {
                let e = &edges[f];
                for (i, c) in col.iter_mut().enumerate() {
                    let v = x[i * d + f];
                    *c = if v.is_nan() {
                        e.len() as u8
                    } else {
                        e.partition_point(|&t| t < v) as u8
                    };
                }
            });
        Binned { edges, codes, n }
    }

    #[inline]
    fn code(&self, f: usize, i: usize) -> u8 {
        self.codes[f * self.n + i]
    }
}

/// Gradient/hessian histogram of one node: `[feature][bin] -> (g, h)`.
type Hist = Vec<Vec<(f64, f64)>>;

fn histogram(b: &Binned, rows: &[u32], g: &[f32], h: &[f32]) -> Hist {
    (0..b.edges.len())
        .into_par_iter()
        .map(|f| {
            let mut hist = vec![(0.0f64, 0.0f64); b.edges[f].len() + 1];
            let col = &b.codes[f * b.n..(f + 1) * b.n];
            for &r in rows {
                let r = r as usize;
                let e = &mut hist[col[r] as usize];
                e.0 += g[r] as f64;
                e.1 += h[r] as f64;
            }
            hist
        })
        .collect()
}

fn subtract(parent: &Hist, child: &Hist) -> Hist {
    parent
        .iter()
        .zip(child)
        .map(|(p, c)| {
            p.iter()
                .zip(c)
                .map(|(a, b)| (a.0 - b.0, a.1 - b.1))
                .collect()
        })
        .collect()
}

#[derive(Clone, Copy)]
struct Split {
    feature: usize,
    bin: usize,
    gain: f64,
}

fn best_split(hist: &Hist, params: &GbdtParams) -> Option<Split> {
    let lambda = params.lambda as f64;
    let mcw = params.min_child_weight as f64;
    let mut best: Option<Split> = None;
    for (f, hf) in hist.iter().enumerate() {
        let (gt, ht) = hf.iter().fold((0.0, 0.0), |a, e| (a.0 + e.0, a.1 + e.1));
        let parent = gt * gt / (ht + lambda);
        let (mut gl, mut hl) = (0.0, 0.0);
        for (bin, e) in hf.iter().enumerate().take(hf.len().saturating_sub(1)) {
            gl += e.0;
            hl += e.1;
            let (gr, hr) = (gt - gl, ht - hl);
            if hl < mcw || hr < mcw {
                continue;
            }
            let gain = 0.5 * (gl * gl / (hl + lambda) + gr * gr / (hr + lambda) - parent);
            if gain > params.min_gain as f64 && best.is_none_or(|b| gain > b.gain) {
                best = Some(Split {
                    feature: f,
                    bin,
                    gain,
                });
            }
        }
    }
    best
}

/// Grow one tree on `rows`; returns the tree in binned form (threshold = bin index) and the
/// importance gains. `leaf_of` receives, for every row, the leaf it ends in is *not* computed
/// here: callers re-evaluate on bins.
fn grow(
    b: &Binned,
    rows: Vec<u32>,
    g: &[f32],
    h: &[f32],
    params: &GbdtParams,
    importance: &mut [f32],
) -> (Vec<Node>, Vec<u8>) {
    let lambda = params.lambda as f64;
    let lr = params.learning_rate as f64;
    // Each node: (rows, histogram, depth, node index).
    let mut nodes: Vec<Node> = vec![Node {
        feature: LEAF,
        threshold: 0.0,
        left: 0,
        right: 0,
        value: 0.0,
    }];
    // The split bin of every split node (for evaluation on codes during training).
    let mut split_bins: Vec<u8> = vec![0];
    let root_hist = histogram(b, &rows, g, h);
    let mut frontier = vec![(rows, root_hist, 0usize, 0usize)];
    while let Some((rows, hist, depth, id)) = frontier.pop() {
        let (gs, hs) = hist[0]
            .iter()
            .fold((0.0, 0.0), |a, e| (a.0 + e.0, a.1 + e.1));
        let leaf_value = (-gs / (hs + lambda) * lr) as f32;
        nodes[id].value = leaf_value;
        if depth >= params.max_depth || rows.len() < 2 {
            continue;
        }
        let Some(s) = best_split(&hist, params) else {
            continue;
        };
        let (left_rows, right_rows): (Vec<u32>, Vec<u32>) = rows
            .iter()
            .partition(|&&r| (b.code(s.feature, r as usize) as usize) <= s.bin);
        if left_rows.is_empty() || right_rows.is_empty() {
            continue;
        }
        importance[s.feature] += s.gain as f32;
        let (small_is_left, small) = if left_rows.len() <= right_rows.len() {
            (true, &left_rows)
        } else {
            (false, &right_rows)
        };
        let small_hist = histogram(b, small, g, h);
        let big_hist = subtract(&hist, &small_hist);
        let (lh, rh) = if small_is_left {
            (small_hist, big_hist)
        } else {
            (big_hist, small_hist)
        };
        let l = nodes.len();
        let leaf = Node {
            feature: LEAF,
            threshold: 0.0,
            left: 0,
            right: 0,
            value: 0.0,
        };
        nodes.push(leaf);
        nodes.push(leaf);
        split_bins.push(0);
        split_bins.push(0);
        nodes[id] = Node {
            feature: s.feature as u16,
            threshold: b.edges[s.feature][s.bin],
            left: l as u32,
            right: l as u32 + 1,
            value: leaf_value,
        };
        split_bins[id] = s.bin as u8;
        frontier.push((right_rows, rh, depth + 1, l + 1));
        frontier.push((left_rows, lh, depth + 1, l));
    }
    (nodes, split_bins)
}

/// Evaluate a tree in binned form for row `i`.
fn eval_binned(nodes: &[Node], split_bins: &[u8], b: &Binned, i: usize) -> f32 {
    let mut k = 0usize;
    loop {
        let n = &nodes[k];
        if n.feature == LEAF {
            return n.value;
        }
        k = if b.code(n.feature as usize, i) <= split_bins[k] {
            n.left as usize
        } else {
            n.right as usize
        };
    }
}

fn softmax_in_place(s: &mut [f32]) {
    let m = s.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let mut z = 0.0;
    for v in s.iter_mut() {
        *v = (*v - m).exp();
        z += *v;
    }
    for v in s.iter_mut() {
        *v /= z;
    }
}

impl Gbdt {
    /// Train on a row-major design matrix.
    ///
    /// # Arguments
    /// * `x` – `n × d` features, row-major (`x[i·d + j]` is feature `j` of row `i`); NaN is
    ///   allowed and always goes to the right of a split.
    /// * `d` – number of features (1 … 65535).
    /// * `y` – `n` targets: class indices `0..classes` for [`Objective::Softmax`], real values
    ///   for [`Objective::SquaredError`].
    /// * `w` – optional `n` non-negative sample weights (default all 1).
    ///
    /// # Errors
    /// [`Error::Training`] for empty or inconsistent inputs, a class index out of range, or
    /// fewer than two classes; [`Error::Option`] for parameters out of range.
    pub fn train(
        x: &[f32],
        d: usize,
        y: &[f32],
        w: Option<&[f32]>,
        objective: Objective,
        params: &GbdtParams,
    ) -> Result<Gbdt> {
        if d == 0 || d >= LEAF as usize {
            return Err(Error::Option {
                name: "features",
                message: format!("{d} features; use 1 … 65534"),
            });
        }
        if !(2..=256).contains(&params.bins) {
            return Err(Error::Option {
                name: "GbdtParams::bins",
                message: format!("{}; use 2 … 256", params.bins),
            });
        }
        if !(params.subsample > 0.0 && params.subsample <= 1.0) {
            return Err(Error::Option {
                name: "GbdtParams::subsample",
                message: format!("{}; use a fraction in (0, 1]", params.subsample),
            });
        }
        let n = y.len();
        if n == 0 || x.len() != n * d {
            return Err(Error::Training(format!(
                "{} feature values for {n} rows of {d} features",
                x.len()
            )));
        }
        let ones;
        let w = match w {
            Some(w) if w.len() == n => w,
            Some(w) => {
                return Err(Error::Training(format!("{} weights for {n} rows", w.len())));
            }
            None => {
                ones = vec![1.0f32; n];
                &ones
            }
        };
        if let Some(i) = w.iter().position(|v| !(*v >= 0.0 && v.is_finite())) {
            return Err(Error::Training(format!("row {i} has weight {}", w[i])));
        }
        let k = objective.outputs();
        let base: Vec<f32> = match objective {
            Objective::Softmax { classes } => {
                if classes < 2 {
                    return Err(Error::Training(
                        "soft-max needs at least two classes".into(),
                    ));
                }
                let mut prior = vec![0.0f64; classes];
                for (i, (&yi, &wi)) in y.iter().zip(w).enumerate() {
                    if !(yi >= 0.0 && (yi as usize) < classes && yi.fract() == 0.0) {
                        return Err(Error::Training(format!(
                            "row {i} has class {yi}, expected 0 … {}",
                            classes - 1
                        )));
                    }
                    prior[yi as usize] += wi as f64;
                }
                let total: f64 = prior.iter().sum();
                if total <= 0.0 {
                    return Err(Error::Training("all weights are zero".into()));
                }
                prior
                    .iter()
                    .map(|p| ((p / total).max(1e-6)).ln() as f32)
                    .collect()
            }
            Objective::SquaredError => {
                if let Some(i) = y.iter().position(|v| !v.is_finite()) {
                    return Err(Error::Training(format!("row {i} has target {}", y[i])));
                }
                let (s, t) = y.iter().zip(w).fold((0.0f64, 0.0f64), |a, (&yi, &wi)| {
                    (a.0 + (yi * wi) as f64, a.1 + wi as f64)
                });
                vec![if t > 0.0 { (s / t) as f32 } else { 0.0 }]
            }
        };
        let binned = Binned::new(x, n, d, params.bins);
        let mut score: Vec<f32> = (0..n).flat_map(|_| base.iter().copied()).collect();
        let mut g = vec![0.0f32; n];
        let mut h = vec![0.0f32; n];
        let mut prob = vec![0.0f32; n * k];
        let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
        let mut trees = Vec::with_capacity(params.rounds * k);
        let mut importance = vec![0.0f32; d];
        for _round in 0..params.rounds {
            // Rows of this round.
            let rows: Vec<u32> = if params.subsample >= 1.0 {
                (0..n as u32).collect()
            } else {
                (0..n as u32)
                    .filter(|_| rng.random::<f32>() < params.subsample)
                    .collect()
            };
            if let Objective::Softmax { .. } = objective {
                prob.copy_from_slice(&score);
                prob.par_chunks_mut(k).for_each(softmax_in_place);
            }
            for c in 0..k {
                match objective {
                    Objective::Softmax { .. } => {
                        g.par_iter_mut().zip(h.par_iter_mut()).enumerate().for_each(
                            |(i, (gi, hi))| {
                                let p = prob[i * k + c];
                                let t = if y[i] as usize == c { 1.0 } else { 0.0 };
                                *gi = w[i] * (p - t);
                                *hi = w[i] * (p * (1.0 - p)).max(1e-6);
                            },
                        );
                    }
                    Objective::SquaredError => {
                        g.par_iter_mut().zip(h.par_iter_mut()).enumerate().for_each(
                            |(i, (gi, hi))| {
                                *gi = w[i] * (score[i] - y[i]);
                                *hi = w[i];
                            },
                        );
                    }
                }
                let (nodes, split_bins) =
                    grow(&binned, rows.clone(), &g, &h, params, &mut importance);
                score
                    .par_chunks_mut(k)
                    .enumerate()
                    .for_each(|(i, s)| s[c] += eval_binned(&nodes, &split_bins, &binned, i));
                trees.push(Tree { nodes });
            }
        }
        Ok(Gbdt {
            objective,
            features: d,
            base,
            trees,
            importance,
        })
    }

    /// The objective the model was trained for.
    pub fn objective(&self) -> Objective {
        self.objective
    }

    /// Number of input features.
    pub fn features(&self) -> usize {
        self.features
    }

    /// Number of trees.
    pub fn tree_count(&self) -> usize {
        self.trees.len()
    }

    /// Total split gain per feature (larger = more used), `#features` entries.
    pub fn importance(&self) -> &[f32] {
        &self.importance
    }

    /// Raw scores (one per output) of one row of `features()` values.
    ///
    /// # Panics
    /// If `row.len() != self.features()`.
    pub fn predict_raw(&self, row: &[f32]) -> Vec<f32> {
        assert_eq!(row.len(), self.features, "row length");
        let k = self.base.len();
        let mut s = self.base.clone();
        for (t, tree) in self.trees.iter().enumerate() {
            s[t % k] += tree.eval(row);
        }
        s
    }

    /// Class probabilities (soft-max of the raw scores) of one row; for a regression model
    /// the single prediction.
    ///
    /// # Panics
    /// If `row.len() != self.features()`.
    pub fn predict_proba(&self, row: &[f32]) -> Vec<f32> {
        let mut s = self.predict_raw(row);
        if let Objective::Softmax { .. } = self.objective {
            softmax_in_place(&mut s);
        }
        s
    }

    /// [`Gbdt::predict_proba`] for every row of a row-major `n × features()` matrix, in
    /// parallel; returns `n × outputs` values, row-major.
    ///
    /// # Panics
    /// If `x.len()` is not a multiple of `features()`.
    pub fn predict_matrix(&self, x: &[f32]) -> Vec<f32> {
        assert_eq!(x.len() % self.features, 0, "matrix size");
        let k = self.base.len();
        let d = self.features;
        let n = x.len() / d;
        let mut out = vec![0.0f32; n * k];
        // Tree-major over blocks of rows: one tree's nodes stay in cache while it meets every
        // row of the block (row-major evaluation walks all trees per row and misses the cache
        // on most nodes); no allocation per row.
        const BLOCK: usize = 128;
        let softmax = matches!(self.objective, Objective::Softmax { .. });
        out.par_chunks_mut(BLOCK * k)
            .zip(x.par_chunks(BLOCK * d))
            .for_each(|(o, rows)| {
                let m = rows.len() / d;
                for r in 0..m {
                    o[r * k..(r + 1) * k].copy_from_slice(&self.base);
                }
                for (t, tree) in self.trees.iter().enumerate() {
                    let c = t % k;
                    for r in 0..m {
                        o[r * k + c] += tree.eval(&rows[r * d..(r + 1) * d]);
                    }
                }
                if softmax {
                    for r in 0..m {
                        softmax_in_place(&mut o[r * k..(r + 1) * k]);
                    }
                }
            });
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn data(n: usize, seed: u64) -> (Vec<f32>, Vec<f32>) {
        // Three classes by the sign pattern of two informative features, one noise feature.
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut x = Vec::new();
        let mut y = Vec::new();
        for _ in 0..n {
            let a: f32 = rng.random_range(-1.0..1.0);
            let b: f32 = rng.random_range(-1.0..1.0);
            let c: f32 = rng.random_range(-1.0..1.0);
            x.extend_from_slice(&[a, b, c]);
            y.push(if a < -0.2 {
                0.0
            } else if b < 0.3 {
                1.0
            } else {
                2.0
            });
        }
        (x, y)
    }

    #[test]
    fn learns_axis_aligned_classes_and_is_deterministic() {
        let (x, y) = data(3000, 1);
        let p = GbdtParams {
            rounds: 30,
            ..Default::default()
        };
        let obj = Objective::Softmax { classes: 3 };
        let m = Gbdt::train(&x, 3, &y, None, obj, &p).unwrap();
        let (xt, yt) = data(1000, 2);
        let probs = m.predict_matrix(&xt);
        // The blocked tree-major evaluation gives exactly the row-by-row result.
        for (r, row) in xt.chunks(3).enumerate() {
            assert_eq!(&probs[r * 3..(r + 1) * 3], &m.predict_proba(row)[..]);
        }
        let correct = probs
            .chunks(3)
            .zip(&yt)
            .filter(|(p, &t)| {
                let arg = (0..3).max_by(|&i, &j| p[i].total_cmp(&p[j])).unwrap();
                arg as f32 == t
            })
            .count();
        assert!(correct >= 985, "{correct} of 1000");
        // The noise feature earns (almost) no gain.
        let imp = m.importance();
        assert!(imp[2] < 0.02 * (imp[0] + imp[1]), "{imp:?}");
        // Probabilities sum to one.
        for p in probs.chunks(3) {
            assert!((p.iter().sum::<f32>() - 1.0).abs() < 1e-5);
        }
        // Same seed, same model, on any thread count.
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let m1 = pool.install(|| Gbdt::train(&x, 3, &y, None, obj, &p).unwrap());
        assert_eq!(m, m1);
        // A round trip through the binary encoding is exact.
        let bytes = postcard::to_allocvec(&m).unwrap();
        let back: Gbdt = postcard::from_bytes(&bytes).unwrap();
        assert_eq!(back.predict_matrix(&xt), probs);
    }

    #[test]
    fn weights_shift_the_decision() {
        // Same x for both classes; the weighted majority wins.
        let x = vec![0.0f32; 100];
        let y: Vec<f32> = (0..100).map(|i| (i % 2) as f32).collect();
        let w: Vec<f32> = (0..100)
            .map(|i| if i % 2 == 1 { 3.0 } else { 1.0 })
            .collect();
        let p = GbdtParams {
            rounds: 5,
            ..Default::default()
        };
        let m = Gbdt::train(&x, 1, &y, Some(&w), Objective::Softmax { classes: 2 }, &p).unwrap();
        let pr = m.predict_proba(&[0.0]);
        assert!((pr[1] - 0.75).abs() < 0.01, "{pr:?}");
    }

    #[test]
    fn regression_fits_a_step_and_a_slope() {
        let n = 2000;
        let x: Vec<f32> = (0..n).map(|i| i as f32 / n as f32).collect();
        let y: Vec<f32> = x
            .iter()
            .map(|&v| if v < 0.3 { -1.0 } else { 2.0 * v })
            .collect();
        let p = GbdtParams {
            rounds: 100,
            subsample: 1.0,
            ..Default::default()
        };
        let m = Gbdt::train(&x, 1, &y, None, Objective::SquaredError, &p).unwrap();
        for (&xi, &yi) in x.iter().zip(&y).step_by(37) {
            let e = (m.predict_proba(&[xi])[0] - yi).abs();
            assert!(e < 0.05, "x {xi}: error {e}");
        }
    }

    #[test]
    fn bad_inputs_are_errors() {
        let p = GbdtParams::default();
        let obj = Objective::Softmax { classes: 2 };
        assert!(Gbdt::train(&[], 1, &[], None, obj, &p).is_err());
        assert!(Gbdt::train(&[1.0, 2.0], 1, &[0.0, 5.0], None, obj, &p)
            .unwrap_err()
            .to_string()
            .contains("row 1 has class 5"));
        assert!(Gbdt::train(&[1.0], 2, &[0.0], None, obj, &p).is_err());
        let bad = GbdtParams {
            bins: 1,
            ..Default::default()
        };
        assert!(Gbdt::train(&[1.0], 1, &[0.0], None, obj, &bad).is_err());
    }
}
