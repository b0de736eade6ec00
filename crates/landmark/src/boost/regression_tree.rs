//! Least-squares regression trees grown on bin histograms.

use super::binning::BinnedDataset;
use rand::seq::index::sample;
use rand::Rng;
use serde::{Deserialize, Serialize};

/// How a [`RegressionTree`] is grown.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TreeOptions {
    /// Maximum depth (the root is depth 0; a depth-`d` tree has at most `2^d` leaves).
    /// Default 8.
    pub max_depth: usize,
    /// Fewest training rows in a leaf. Default 5.
    pub min_samples_leaf: usize,
    /// Fraction of the features drawn (without replacement) for each tree, in `(0, 1]`.
    /// Default 1 (every feature).
    pub max_features: f64,
    /// Smallest decrease of the weighted squared error, relative to the root's, for a split to
    /// be made. Default 1e-7.
    pub min_relative_gain: f64,
}

impl Default for TreeOptions {
    fn default() -> Self {
        TreeOptions {
            max_depth: 8,
            min_samples_leaf: 5,
            max_features: 1.0,
            min_relative_gain: 1e-7,
        }
    }
}

/// One node of a [`RegressionTree`]. A leaf has `child == 0`; an internal node sends `x` to
/// `child` when `x[feature] ≤ threshold` (equivalently `bin ≤ self.bin`) and to `child + 1`
/// otherwise.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TreeNode {
    /// Split feature (internal nodes).
    pub feature: u16,
    /// Split bin: rows whose bin is `≤ bin` go left.
    pub bin: u8,
    /// Split threshold on raw values: `x ≤ threshold` goes left.
    pub threshold: f32,
    /// Index of the left child (the right one follows it); `0` for a leaf.
    pub child: u32,
    /// Weighted mean of the training targets in the node.
    pub value: f32,
}

/// A depth-limited least-squares regression tree (CART, Breiman et al. 1984) whose splits are
/// chosen on per-feature bin histograms, with the sibling's histogram obtained by subtraction
/// from the parent's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RegressionTree {
    /// The nodes; node 0 is the root.
    pub nodes: Vec<TreeNode>,
}

#[derive(Clone, Copy, Default)]
struct Acc {
    w: f64,
    wy: f64,
    n: f64,
}

struct Grower<'a> {
    data: &'a BinnedDataset,
    rows: &'a [u32],
    y: &'a [f32],
    w: &'a [f64],
    feats: Vec<usize>,
    nb: usize,
    opts: &'a TreeOptions,
    min_gain: f64,
    nodes: Vec<TreeNode>,
    gains: Vec<f64>,
}

struct Totals {
    w: f64,
    s: f64,
    ss: f64,
    n: usize,
}

impl Grower<'_> {
    fn totals(&self, pos: &[u32]) -> Totals {
        let mut t = Totals {
            w: 0.0,
            s: 0.0,
            ss: 0.0,
            n: pos.len(),
        };
        for &k in pos {
            let (w, y) = (self.w[k as usize], self.y[k as usize] as f64);
            t.w += w;
            t.s += w * y;
            t.ss += w * y * y;
        }
        t
    }

    fn histogram(&self, pos: &[u32]) -> Vec<Acc> {
        let nb = self.nb;
        let mut h = vec![Acc::default(); self.feats.len() * nb];
        for &k in pos {
            let k = k as usize;
            let row = self.data.row(self.rows[k] as usize);
            let (w, y) = (self.w[k], self.y[k] as f64);
            let wy = w * y;
            for (j, &f) in self.feats.iter().enumerate() {
                let a = &mut h[j * nb + row[f] as usize];
                a.w += w;
                a.wy += wy;
                a.n += 1.0;
            }
        }
        h
    }

    /// Best `(gain, feature slot, bin)` of a node.
    fn best_split(&self, h: &[Acc], t: &Totals) -> Option<(f64, usize, usize)> {
        let nb = self.nb;
        let min_leaf = self.opts.min_samples_leaf.max(1) as f64;
        let parent = t.s * t.s / t.w;
        let mut best: Option<(f64, usize, usize)> = None;
        for j in 0..self.feats.len() {
            let bins = self.data.features()[self.feats[j]].bins();
            let hist = &h[j * nb..j * nb + bins];
            let (mut wl, mut sl, mut nl) = (0.0, 0.0, 0.0);
            for (b, a) in hist[..bins - 1].iter().enumerate() {
                wl += a.w;
                sl += a.wy;
                nl += a.n;
                let nr = t.n as f64 - nl;
                if nl < min_leaf {
                    continue;
                }
                if nr < min_leaf {
                    break;
                }
                let wr = t.w - wl;
                if !(wl > 0.0 && wr > 0.0) {
                    continue;
                }
                let sr = t.s - sl;
                let gain = sl * sl / wl + sr * sr / wr - parent;
                if gain > best.map_or(self.min_gain, |b| b.0) {
                    best = Some((gain, j, b));
                }
            }
        }
        best
    }

    fn leaf(&mut self, idx: usize, t: &Totals) {
        self.nodes[idx] = TreeNode {
            feature: 0,
            bin: 0,
            threshold: 0.0,
            child: 0,
            value: if t.w > 0.0 { (t.s / t.w) as f32 } else { 0.0 },
        };
    }

    fn grow(&mut self, idx: usize, pos: &mut [u32], hist: Option<Vec<Acc>>, depth: usize) {
        let t = self.totals(pos);
        let sse = t.ss - t.s * t.s / t.w.max(f64::MIN_POSITIVE);
        let min_leaf = self.opts.min_samples_leaf.max(1);
        if depth >= self.opts.max_depth
            || t.n < 2 * min_leaf
            || !(t.w > 0.0)
            || sse <= self.min_gain
        {
            return self.leaf(idx, &t);
        }
        let mut hist = hist.unwrap_or_else(|| self.histogram(pos));
        let Some((gain, j, b)) = self.best_split(&hist, &t) else {
            return self.leaf(idx, &t);
        };
        let f = self.feats[j];
        // Partition: rows with bin ≤ b first.
        let (data, rows) = (self.data, self.rows);
        let goes_left = |k: u32| data.row(rows[k as usize] as usize)[f] as usize <= b;
        let mut mid = 0;
        for i in 0..pos.len() {
            if goes_left(pos[i]) {
                pos.swap(i, mid);
                mid += 1;
            }
        }
        let child = self.nodes.len();
        self.nodes.push(self.nodes[idx]);
        self.nodes.push(self.nodes[idx]);
        self.nodes[idx] = TreeNode {
            feature: f as u16,
            bin: b as u8,
            threshold: data.features()[f].edges[b],
            child: child as u32,
            value: (t.s / t.w) as f32,
        };
        self.gains[f] += gain;
        let (left, right) = pos.split_at_mut(mid);
        let (hl, hr) = if depth + 1 < self.opts.max_depth {
            // Histogram of the smaller child; the larger one's is the parent's minus it.
            let left_smaller = left.len() <= right.len();
            let small = self.histogram(if left_smaller { left } else { right });
            for (p, s) in hist.iter_mut().zip(&small) {
                p.w -= s.w;
                p.wy -= s.wy;
                p.n -= s.n;
            }
            if left_smaller {
                (Some(small), Some(hist))
            } else {
                (Some(hist), Some(small))
            }
        } else {
            (None, None)
        };
        self.grow(child, left, hl, depth + 1);
        self.grow(child + 1, right, hr, depth + 1);
    }
}

impl RegressionTree {
    /// Grow a tree on the rows `rows` of `data`, with targets `y` and non-negative weights `w`
    /// (both aligned with `rows`; rows of weight 0 are left out).
    ///
    /// Each split maximises the decrease of the weighted squared error
    /// `Σ w (y − ȳ)²` (Breiman et al. 1984, CART least squares) over the features drawn for this
    /// tree and the bin boundaries of each. `feature_gains`, when given (length `#features`),
    /// accumulates the error decrease of every split by feature.
    ///
    /// # Panics
    /// If `y` or `w` are not as long as `rows`, or a row index is out of range.
    pub fn fit<R: Rng>(
        data: &BinnedDataset,
        rows: &[u32],
        y: &[f32],
        w: &[f64],
        opts: &TreeOptions,
        rng: &mut R,
        feature_gains: Option<&mut [f64]>,
    ) -> RegressionTree {
        assert_eq!(rows.len(), y.len(), "one target per row");
        assert_eq!(rows.len(), w.len(), "one weight per row");
        let cols = data.cols();
        let m = ((opts.max_features.clamp(0.0, 1.0) * cols as f64).ceil() as usize)
            .clamp(1, cols.max(1));
        let mut feats: Vec<usize> = if m >= cols {
            (0..cols).collect()
        } else {
            sample(rng, cols, m).into_vec()
        };
        feats.sort_unstable();
        let mut pos: Vec<u32> = (0..rows.len() as u32)
            .filter(|&k| w[k as usize] > 0.0)
            .collect();
        let mut g = Grower {
            data,
            rows,
            y,
            w,
            feats,
            nb: data.max_bins(),
            opts,
            min_gain: 0.0,
            nodes: vec![TreeNode {
                feature: 0,
                bin: 0,
                threshold: 0.0,
                child: 0,
                value: 0.0,
            }],
            gains: vec![0.0; cols],
        };
        let root = g.totals(&pos);
        let root_sse = (root.ss - root.s * root.s / root.w.max(f64::MIN_POSITIVE)).max(0.0);
        g.min_gain = (opts.min_relative_gain * root_sse)
            .max(root_sse * 1e-12)
            .max(1e-300);
        if cols == 0 || pos.is_empty() {
            g.leaf(0, &root);
        } else {
            g.grow(0, &mut pos, None, 0);
        }
        if let Some(out) = feature_gains {
            for (o, v) in out.iter_mut().zip(&g.gains) {
                *o += v;
            }
        }
        RegressionTree { nodes: g.nodes }
    }

    /// Predict from raw feature values.
    #[inline]
    pub fn predict(&self, x: &[f32]) -> f32 {
        let mut i = 0usize;
        loop {
            let n = &self.nodes[i];
            if n.child == 0 {
                return n.value;
            }
            i = n.child as usize + usize::from(x[n.feature as usize] > n.threshold);
        }
    }

    /// Predict from a binned row (of the dataset the tree was grown on).
    #[inline]
    pub fn predict_binned(&self, x: &[u8]) -> f32 {
        let mut i = 0usize;
        loop {
            let n = &self.nodes[i];
            if n.child == 0 {
                return n.value;
            }
            i = n.child as usize + usize::from(x[n.feature as usize] > n.bin);
        }
    }

    /// Number of leaves.
    pub fn leaves(&self) -> usize {
        self.nodes.iter().filter(|n| n.child == 0).count()
    }

    /// Depth (0 for a single leaf).
    pub fn depth(&self) -> usize {
        fn d(t: &RegressionTree, i: usize) -> usize {
            let c = t.nodes[i].child as usize;
            if c == 0 {
                0
            } else {
                1 + d(t, c).max(d(t, c + 1))
            }
        }
        d(self, 0)
    }
}

#[cfg(test)]
mod tests {
    use super::super::binning::DenseMatrix;
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn grid(n: usize) -> (DenseMatrix, Vec<f32>) {
        // Two features on an n×n grid; y = 2 on the quadrant x0 > 0.5, x1 ≤ 0.25, else x0.
        let mut data = Vec::new();
        let mut y = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let (a, b) = (i as f32 / n as f32, j as f32 / n as f32);
                data.extend([a, b]);
                y.push(if a > 0.5 && b <= 0.25 { 2.0 } else { 0.0 });
            }
        }
        (DenseMatrix::new(data, n * n, 2).unwrap(), y)
    }

    #[test]
    fn recovers_a_piecewise_constant_target_exactly() {
        let (x, y) = grid(32);
        let d = BinnedDataset::new(&x, 256, 1 << 20);
        let rows: Vec<u32> = (0..x.rows() as u32).collect();
        let w = vec![1.0; rows.len()];
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut gains = vec![0.0; 2];
        let t = RegressionTree::fit(
            &d,
            &rows,
            &y,
            &w,
            &TreeOptions::default(),
            &mut rng,
            Some(&mut gains),
        );
        assert_eq!(t.leaves(), 3, "{t:?}");
        assert_eq!(t.depth(), 2);
        for (r, &yr) in y.iter().enumerate() {
            assert_eq!(t.predict(x.row(r)), yr);
            assert_eq!(t.predict_binned(d.row(r)), yr);
        }
        // Total gain = total squared error of the target (the tree explains all of it).
        let mean = y.iter().map(|&v| v as f64).sum::<f64>() / y.len() as f64;
        let sse: f64 = y.iter().map(|&v| (v as f64 - mean).powi(2)).sum();
        assert!((gains.iter().sum::<f64>() - sse).abs() < 1e-6 * sse);
    }

    #[test]
    fn weights_move_the_leaf_values_and_zero_weight_rows_are_ignored() {
        // One feature, two clusters; weighted means in each leaf.
        let x = DenseMatrix::new(vec![0.0, 0.0, 0.0, 1.0, 1.0, 1.0], 6, 1).unwrap();
        let y = vec![1.0, 2.0, 100.0, 5.0, 7.0, 9.0];
        let w = vec![1.0, 3.0, 0.0, 1.0, 1.0, 2.0];
        let d = BinnedDataset::new(&x, 16, 100);
        let rows: Vec<u32> = (0..6).collect();
        let opts = TreeOptions {
            min_samples_leaf: 1,
            ..Default::default()
        };
        let t = RegressionTree::fit(
            &d,
            &rows,
            &y,
            &w,
            &opts,
            &mut ChaCha8Rng::seed_from_u64(0),
            None,
        );
        assert!((t.predict(&[0.0]) - 1.75).abs() < 1e-6);
        assert!((t.predict(&[1.0]) - 7.5).abs() < 1e-6);
    }

    #[test]
    fn depth_and_leaf_size_limits_hold() {
        let n = 500;
        let xs: Vec<f32> = (0..n).map(|i| i as f32).collect();
        let y: Vec<f32> = xs.iter().map(|v| (v * 0.05).sin()).collect();
        let x = DenseMatrix::new(xs, n, 1).unwrap();
        let d = BinnedDataset::new(&x, 256, 10_000);
        let rows: Vec<u32> = (0..n as u32).collect();
        let w = vec![1.0; n];
        let opts = TreeOptions {
            max_depth: 4,
            min_samples_leaf: 20,
            ..Default::default()
        };
        let t = RegressionTree::fit(
            &d,
            &rows,
            &y,
            &w,
            &opts,
            &mut ChaCha8Rng::seed_from_u64(0),
            None,
        );
        assert!(t.depth() <= 4);
        assert!(t.leaves() <= 16);
        let mut counts = std::collections::HashMap::new();
        for r in 0..n {
            *counts.entry(t.predict(x.row(r)).to_bits()).or_insert(0) += 1;
        }
        assert!(counts.values().all(|&c| c >= 20), "{counts:?}");
    }
}
