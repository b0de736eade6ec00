//! Boosted regression trees: AdaBoost.R2 (Drucker 1997) over histogram-binned regression trees.
//!
//! The learner behind the `phds` landmarker (paper 000 §3.4) and reusable by any method that
//! regresses a per-vertex field from per-vertex descriptors.
//!
//! * [`DenseMatrix`] – a row-major `f32` feature matrix (`#rows × #features`).
//! * [`BinnedDataset`] – the features quantised once into at most 256 quantile bins per feature;
//!   bin many targets against it without re-binning (the stateful half).
//! * [`RegressionTree`] – a depth-limited least-squares tree grown on bin histograms, weight-aware.
//! * [`AdaBoostR2`] – Drucker's AdaBoost.R2 with linear / square / exponential losses, weighted
//!   resampling or weight-aware trees, and the weighted-median combination.
//!
//! Everything is deterministic for a seed, whatever the number of threads.
//!
//! ```
//! use bodymark_landmark::boost::{AdaBoostOptions, AdaBoostR2, DenseMatrix};
//! // y = 1 when x > 0.3, else 0: one split explains it.
//! let xs: Vec<f32> = (0..200).map(|i| i as f32 / 200.0).collect();
//! let ys: Vec<f32> = xs.iter().map(|&x| if x > 0.3 { 1.0 } else { 0.0 }).collect();
//! let x = DenseMatrix::new(xs, 200, 1).unwrap();
//! let model = AdaBoostR2::fit(&x, &ys, &AdaBoostOptions::default()).unwrap();
//! assert!((model.predict_row(&[0.9]) - 1.0).abs() < 1e-6);
//! assert!(model.predict_row(&[0.1]).abs() < 1e-6);
//! ```

// `!(x > 0.0)` is used on purpose: unlike `x <= 0.0` it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod adaboost_r2;
mod binning;
mod regression_tree;

pub use adaboost_r2::{weighted_median, AdaBoostOptions, AdaBoostR2, Loss, Sampling};
pub use binning::{BinnedDataset, DenseMatrix, FeatureBins};
pub use regression_tree::{RegressionTree, TreeNode, TreeOptions};
