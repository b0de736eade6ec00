//! AdaBoost.R2 (Drucker 1997).

use super::binning::{BinnedDataset, DenseMatrix};
use super::regression_tree::{RegressionTree, TreeOptions};
use crate::{Error, Result};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// The loss that turns a row's absolute error into its AdaBoost.R2 loss (Drucker 1997, step 4).
/// With `D = max_i |ŷ_i − y_i|` and `e_i = |ŷ_i − y_i| / D`:
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Loss {
    /// `L_i = e_i`.
    #[default]
    Linear,
    /// `L_i = e_i²`.
    Square,
    /// `L_i = 1 − exp(−e_i)`.
    Exponential,
}

impl Loss {
    /// The loss of a normalised error `e ∈ [0, 1]`.
    #[inline]
    pub fn of(self, e: f64) -> f64 {
        match self {
            Loss::Linear => e,
            Loss::Square => e * e,
            Loss::Exponential => 1.0 - (-e).exp(),
        }
    }

    /// Parse `linear`, `square` or `exponential`.
    ///
    /// # Errors
    /// [`Error::Training`] for another name.
    pub fn parse(s: &str) -> Result<Loss> {
        match s {
            "linear" => Ok(Loss::Linear),
            "square" => Ok(Loss::Square),
            "exponential" => Ok(Loss::Exponential),
            _ => Err(Error::Training(format!(
                "unknown AdaBoost.R2 loss '{s}'; use linear, square or exponential"
            ))),
        }
    }
}

/// How each round's tree sees the sample weights.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Sampling {
    /// Drucker's original (and scikit-learn's): draw `#rows` rows with replacement with
    /// probability `w_i`, and grow the tree on the draw (a row drawn `k` times counts `k` times).
    #[default]
    Resample,
    /// Grow the tree on every row with the weights themselves (no sampling noise).
    Weighted,
}

/// Settings of [`AdaBoostR2`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AdaBoostOptions {
    /// Largest number of boosting rounds (fewer when a round fits exactly or fails). Default 50.
    pub n_estimators: usize,
    /// Shrinks each round's weight `ln(1/β)` and weight update. Default 1.
    pub learning_rate: f64,
    /// Loss. Default [`Loss::Linear`].
    pub loss: Loss,
    /// Resampling or weight-aware trees. Default [`Sampling::Resample`].
    pub sampling: Sampling,
    /// The trees. Default [`TreeOptions::default`] (depth 8, leaves of 5 rows, all features).
    pub tree: TreeOptions,
    /// Bins per feature when [`AdaBoostR2::fit`] bins the features itself (2–256). Default 256.
    pub max_bins: usize,
    /// Seed for resampling and feature draws.
    pub seed: u64,
}

impl Default for AdaBoostOptions {
    fn default() -> Self {
        AdaBoostOptions {
            n_estimators: 50,
            learning_rate: 1.0,
            loss: Loss::Linear,
            sampling: Sampling::Resample,
            tree: TreeOptions::default(),
            max_bins: 256,
            seed: 0,
        }
    }
}

/// A trained AdaBoost.R2 ensemble: trees and their weights `ln(1/β_t)`, combined by the weighted
/// median.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AdaBoostR2 {
    /// The trees, in boosting order.
    pub trees: Vec<RegressionTree>,
    /// Weight of each tree, `learning_rate · ln(1/β_t)` (Drucker 1997, step 6).
    pub weights: Vec<f64>,
    /// Weighted training loss `L̄_t` of each round.
    pub errors: Vec<f64>,
    /// Summed squared-error decrease of every split, per feature, weighted by the tree weights
    /// (a feature-importance measure; `#features`).
    pub feature_gains: Vec<f64>,
}

/// The weighted median of `values` (Drucker 1997, step 8): the smallest `v` such that the
/// weights of the values `≤ v` reach half of the total. `scratch` is reused between calls.
///
/// # Panics
/// If `values` and `weights` differ in length or are empty.
pub fn weighted_median(values: &[f32], weights: &[f64], scratch: &mut Vec<(f32, f64)>) -> f32 {
    assert!(!values.is_empty() && values.len() == weights.len());
    scratch.clear();
    scratch.extend(values.iter().copied().zip(weights.iter().copied()));
    scratch.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
    let total: f64 = weights.iter().sum();
    let half = 0.5 * total;
    let mut acc = 0.0;
    for &(v, w) in scratch.iter() {
        acc += w;
        if acc >= half {
            return v;
        }
    }
    scratch.last().expect("non-empty").0
}

impl AdaBoostR2 {
    /// Bin `x` and train on all its rows (the one-off form).
    ///
    /// # Errors
    /// [`Error::Training`] when `y` does not have one finite value per row, or `x` is empty.
    pub fn fit(x: &DenseMatrix, y: &[f32], opts: &AdaBoostOptions) -> Result<AdaBoostR2> {
        let data = BinnedDataset::new(x, opts.max_bins, 1 << 20);
        let rows: Vec<u32> = (0..x.rows() as u32).collect();
        AdaBoostR2::fit_rows(&data, &rows, y, None, opts)
    }

    /// Train on the rows `rows` of a binned dataset, with targets `y` (aligned with `rows`) and
    /// optional initial sample weights (aligned with `rows`; uniform when `None`).
    ///
    /// Implements Drucker (1997), "Improving regressors using boosting techniques", AdaBoost.R2:
    /// 1. `w_i = 1/N` (or the given weights, normalised).
    /// 2. Grow a tree on a weighted resample of the rows (or with the weights).
    /// 3. `L_i = loss(|ŷ_i − y_i| / max_j |ŷ_j − y_j|)`, `L̄ = Σ w_i L_i`.
    /// 4. Stop when `L̄ ≥ 0.5` (the round is discarded unless it is the first); keep the tree
    ///    with weight 1 and stop when `L̄ = 0`.
    /// 5. `β = L̄ / (1 − L̄)`, tree weight `η·ln(1/β)`, `w_i ← w_i β^{η(1 − L_i)}`, normalise.
    ///
    /// Deviations: none, beyond the binned split search (splits between bin edges only).
    ///
    /// # Errors
    /// [`Error::Training`] for empty or mismatched inputs and non-finite targets or weights.
    pub fn fit_rows(
        data: &BinnedDataset,
        rows: &[u32],
        y: &[f32],
        sample_weight: Option<&[f64]>,
        opts: &AdaBoostOptions,
    ) -> Result<AdaBoostR2> {
        let n = rows.len();
        if n == 0 {
            return Err(Error::Training("no training rows".into()));
        }
        if y.len() != n {
            return Err(Error::Training(format!(
                "{} targets for {n} training rows",
                y.len()
            )));
        }
        if let Some(i) = y.iter().position(|v| !v.is_finite()) {
            return Err(Error::Training(format!("target of row {i} is {}", y[i])));
        }
        if let Some(&r) = rows.iter().find(|&&r| r as usize >= data.rows()) {
            return Err(Error::Training(format!(
                "row {r} is out of range for a dataset of {} rows",
                data.rows()
            )));
        }
        let mut w: Vec<f64> = match sample_weight {
            None => vec![1.0 / n as f64; n],
            Some(sw) => {
                if sw.len() != n || sw.iter().any(|v| !(v.is_finite() && *v >= 0.0)) {
                    return Err(Error::Training(format!(
                        "sample weights must be {n} finite non-negative values"
                    )));
                }
                let s: f64 = sw.iter().sum();
                if !(s > 0.0) {
                    return Err(Error::Training("sample weights sum to zero".into()));
                }
                sw.iter().map(|v| v / s).collect()
            }
        };
        let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
        let mut model = AdaBoostR2 {
            trees: Vec::new(),
            weights: Vec::new(),
            errors: Vec::new(),
            feature_gains: vec![0.0; data.cols()],
        };
        let mut tree_w = vec![0.0f64; n];
        let mut cdf = vec![0.0f64; n];
        let mut err = vec![0.0f64; n];
        let mut gains = vec![0.0f64; data.cols()];
        let eta = opts.learning_rate;
        for round in 0..opts.n_estimators.max(1) {
            // Step 2: the tree's view of the weights.
            match opts.sampling {
                Sampling::Resample => {
                    let mut acc = 0.0;
                    for (c, wi) in cdf.iter_mut().zip(&w) {
                        acc += wi;
                        *c = acc;
                    }
                    tree_w.iter_mut().for_each(|v| *v = 0.0);
                    for _ in 0..n {
                        let u: f64 = rng.random::<f64>() * acc;
                        let k = cdf.partition_point(|&c| c <= u).min(n - 1);
                        tree_w[k] += 1.0;
                    }
                }
                Sampling::Weighted => {
                    for (t, wi) in tree_w.iter_mut().zip(&w) {
                        *t = wi * n as f64;
                    }
                }
            }
            gains.iter_mut().for_each(|g| *g = 0.0);
            let tree = RegressionTree::fit(
                data,
                rows,
                y,
                &tree_w,
                &opts.tree,
                &mut rng,
                Some(&mut gains),
            );
            // Step 3: losses on every row.
            let mut max_e = 0.0f64;
            for (k, &r) in rows.iter().enumerate() {
                let e = (tree.predict_binned(data.row(r as usize)) as f64 - y[k] as f64).abs();
                err[k] = e;
                max_e = max_e.max(e);
            }
            let mut mean_loss = 0.0;
            for (e, wi) in err.iter_mut().zip(&w) {
                let l = if max_e > 0.0 {
                    opts.loss.of(*e / max_e)
                } else {
                    0.0
                };
                *e = l;
                mean_loss += wi * l;
            }
            // Step 4.
            if !(mean_loss > 0.0) {
                model.push(tree, 1.0, 0.0, &gains);
                break;
            }
            if mean_loss >= 0.5 {
                if round == 0 {
                    model.push(tree, 1.0, mean_loss, &gains);
                }
                break;
            }
            // Step 5.
            let beta = mean_loss / (1.0 - mean_loss);
            model.push(tree, eta * (1.0 / beta).ln(), mean_loss, &gains);
            let mut s = 0.0;
            for (wi, l) in w.iter_mut().zip(&err) {
                *wi *= beta.powf(eta * (1.0 - l));
                s += *wi;
            }
            if !(s > 0.0 && s.is_finite()) {
                break;
            }
            w.iter_mut().for_each(|v| *v /= s);
        }
        Ok(model)
    }

    fn push(&mut self, tree: RegressionTree, weight: f64, error: f64, gains: &[f64]) {
        for (a, g) in self.feature_gains.iter_mut().zip(gains) {
            *a += weight * g;
        }
        self.trees.push(tree);
        self.weights.push(weight);
        self.errors.push(error);
    }

    /// The weighted-median prediction for one row of raw features.
    pub fn predict_row(&self, x: &[f32]) -> f64 {
        let mut preds = Vec::with_capacity(self.trees.len());
        let mut scratch = Vec::with_capacity(self.trees.len());
        self.predict_row_with(x, &mut preds, &mut scratch)
    }

    /// [`AdaBoostR2::predict_row`] with caller-owned buffers (no allocation).
    pub fn predict_row_with(
        &self,
        x: &[f32],
        preds: &mut Vec<f32>,
        scratch: &mut Vec<(f32, f64)>,
    ) -> f64 {
        preds.clear();
        preds.extend(self.trees.iter().map(|t| t.predict(x)));
        weighted_median(preds, &self.weights, scratch) as f64
    }

    /// Predictions for every row of `x`.
    pub fn predict(&self, x: &DenseMatrix) -> Vec<f64> {
        let mut preds = Vec::new();
        let mut scratch = Vec::new();
        (0..x.rows())
            .map(|r| self.predict_row_with(x.row(r), &mut preds, &mut scratch))
            .collect()
    }

    /// Total number of tree nodes.
    pub fn node_count(&self) -> usize {
        self.trees.iter().map(|t| t.nodes.len()).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weighted_median_matches_hand_cases() {
        let mut s = Vec::new();
        assert_eq!(
            weighted_median(&[3.0, 1.0, 2.0], &[1.0, 1.0, 1.0], &mut s),
            2.0
        );
        // Heavy weight on the largest value.
        assert_eq!(
            weighted_median(&[3.0, 1.0, 2.0], &[5.0, 1.0, 1.0], &mut s),
            3.0
        );
        // Exactly half reached at the first value: the lower median (scikit-learn's rule).
        assert_eq!(weighted_median(&[1.0, 2.0], &[1.0, 1.0], &mut s), 1.0);
        assert_eq!(weighted_median(&[7.0], &[0.3], &mut s), 7.0);
    }

    #[test]
    fn losses() {
        assert_eq!(Loss::Linear.of(0.5), 0.5);
        assert_eq!(Loss::Square.of(0.5), 0.25);
        assert!((Loss::Exponential.of(1.0) - (1.0 - (-1.0f64).exp())).abs() < 1e-15);
        assert_eq!(Loss::parse("square").unwrap(), Loss::Square);
        assert!(Loss::parse("huber")
            .unwrap_err()
            .to_string()
            .contains("huber"));
    }

    #[test]
    fn a_perfect_first_tree_stops_boosting() {
        let xs: Vec<f32> = (0..100).map(|i| i as f32).collect();
        let y: Vec<f32> = xs
            .iter()
            .map(|&x| if x < 40.0 { -1.0 } else { 3.0 })
            .collect();
        let x = DenseMatrix::new(xs, 100, 1).unwrap();
        let m = AdaBoostR2::fit(&x, &y, &AdaBoostOptions::default()).unwrap();
        assert_eq!(m.trees.len(), 1);
        assert_eq!(m.errors, vec![0.0]);
        assert_eq!(
            m.predict(&x),
            y.iter().map(|&v| v as f64).collect::<Vec<_>>()
        );
    }

    #[test]
    fn one_weighted_round_updates_weights_as_drucker() {
        // Stumps on 4 rows where the best stump cannot fit: check β and the tree weight.
        let x = DenseMatrix::new(vec![0.0, 1.0, 2.0, 3.0, 4.0], 5, 1).unwrap();
        let y = vec![0.0, 0.0, 0.0, 1.0, 1.2];
        let opts = AdaBoostOptions {
            n_estimators: 1,
            sampling: Sampling::Weighted,
            tree: TreeOptions {
                max_depth: 1,
                min_samples_leaf: 1,
                ..Default::default()
            },
            ..Default::default()
        };
        let m = AdaBoostR2::fit(&x, &y, &opts).unwrap();
        let preds: Vec<f64> = m.predict(&x);
        let e: Vec<f64> = preds
            .iter()
            .zip(&y)
            .map(|(p, t)| (p - *t as f64).abs())
            .collect();
        let d = e.iter().cloned().fold(0.0, f64::max);
        let lbar: f64 = e.iter().map(|v| v / d).sum::<f64>() / 5.0;
        assert!((lbar - 0.4).abs() < 1e-6, "{lbar}");
        assert!(
            (m.errors[0] - lbar).abs() < 1e-12,
            "{:?} vs {lbar}",
            m.errors
        );
        let beta = lbar / (1.0 - lbar);
        assert!((m.weights[0] - (1.0 / beta).ln()).abs() < 1e-12);
    }

    #[test]
    fn mismatched_inputs_are_errors() {
        let x = DenseMatrix::new(vec![0.0, 1.0], 2, 1).unwrap();
        assert!(AdaBoostR2::fit(&x, &[0.0], &AdaBoostOptions::default()).is_err());
        assert!(AdaBoostR2::fit(&x, &[0.0, f32::NAN], &AdaBoostOptions::default()).is_err());
        let d = BinnedDataset::new(&x, 16, 10);
        let e = AdaBoostR2::fit_rows(&d, &[0, 5], &[0.0, 1.0], None, &AdaBoostOptions::default())
            .unwrap_err();
        assert!(e.to_string().contains("row 5"), "{e}");
    }
}
