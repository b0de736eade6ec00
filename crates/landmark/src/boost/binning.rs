//! Dense feature matrices and their quantile binning.

use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// A dense row-major `f32` matrix: `#rows × #cols`, row `i` is `data[i·cols .. (i+1)·cols]`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DenseMatrix {
    data: Vec<f32>,
    rows: usize,
    cols: usize,
}

impl DenseMatrix {
    /// Wrap `data` (row-major) as a `rows × cols` matrix.
    ///
    /// # Errors
    /// [`Error::Training`] when `data.len() != rows·cols` or a value is not finite (naming the
    /// row and column).
    pub fn new(data: Vec<f32>, rows: usize, cols: usize) -> Result<DenseMatrix> {
        if data.len() != rows * cols {
            return Err(Error::Training(format!(
                "feature matrix has {} values, expected {rows} rows × {cols} columns = {}",
                data.len(),
                rows * cols
            )));
        }
        if let Some(i) = data.iter().position(|v| !v.is_finite()) {
            return Err(Error::Training(format!(
                "feature matrix value at row {}, column {} is {}; features must be finite",
                i / cols.max(1),
                i % cols.max(1),
                data[i]
            )));
        }
        Ok(DenseMatrix { data, rows, cols })
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of columns (features).
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Row `i`.
    ///
    /// # Panics
    /// If `i >= rows`.
    #[inline]
    pub fn row(&self, i: usize) -> &[f32] {
        &self.data[i * self.cols..(i + 1) * self.cols]
    }

    /// The row-major values.
    pub fn as_slice(&self) -> &[f32] {
        &self.data
    }
}

/// Bin edges of one feature: value `x` falls in bin `#{e ∈ edges : e < x}`, so that
/// `bin(x) ≤ b ⟺ x ≤ edges[b]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct FeatureBins {
    /// Ascending, distinct edges; at most 255.
    pub edges: Vec<f32>,
}

impl FeatureBins {
    /// Quantile edges of `values` with at most `max_bins` bins (`2 ≤ max_bins ≤ 256`).
    ///
    /// With no more distinct values than bins, the edges are the midpoints between consecutive
    /// distinct values (so the binning is exact); otherwise they are the `k/max_bins` quantiles.
    pub fn from_values(values: &mut [f32], max_bins: usize) -> FeatureBins {
        let max_bins = max_bins.clamp(2, 256);
        values.sort_unstable_by(f32::total_cmp);
        let mut distinct: Vec<f32> = Vec::new();
        for &v in values.iter() {
            if distinct.last() != Some(&v) {
                distinct.push(v);
                if distinct.len() > max_bins {
                    break;
                }
            }
        }
        let edges = if distinct.len() <= max_bins {
            distinct
                .windows(2)
                .map(|w| {
                    let m = 0.5 * (w[0] + w[1]);
                    // Guard against the midpoint rounding up to the upper value.
                    if m < w[1] {
                        m
                    } else {
                        w[0]
                    }
                })
                .collect()
        } else {
            let n = values.len();
            let mut e: Vec<f32> = (1..max_bins)
                .map(|k| values[(k * n / max_bins).min(n - 1)])
                .collect();
            e.dedup();
            // The largest value never needs an edge (nothing would go right of it).
            if e.last() == values.last() {
                e.pop();
            }
            e
        };
        FeatureBins { edges }
    }

    /// Number of bins (`edges.len() + 1`).
    pub fn bins(&self) -> usize {
        self.edges.len() + 1
    }

    /// The bin of `x`.
    #[inline]
    pub fn bin(&self, x: f32) -> u8 {
        self.edges.partition_point(|&e| e < x) as u8
    }
}

/// A feature matrix quantised once into per-feature quantile bins (row-major `u8`), shared by
/// every tree and every target trained on it.
#[derive(Debug, Clone)]
pub struct BinnedDataset {
    bins: Vec<u8>,
    rows: usize,
    cols: usize,
    features: Vec<FeatureBins>,
}

impl BinnedDataset {
    /// Bin `x` with at most `max_bins` (2–256) quantile bins per feature. Quantiles are taken
    /// over at most `quantile_rows` rows picked at a fixed stride (deterministic).
    pub fn new(x: &DenseMatrix, max_bins: usize, quantile_rows: usize) -> BinnedDataset {
        use rayon::prelude::*;
        let (rows, cols) = (x.rows(), x.cols());
        let stride = rows.div_ceil(quantile_rows.max(1)).max(1);
        let features: Vec<FeatureBins> = (0..cols)
            .into_par_iter()
            .map(|c| {
                let mut v: Vec<f32> = (0..rows).step_by(stride).map(|r| x.row(r)[c]).collect();
                FeatureBins::from_values(&mut v, max_bins)
            })
            .collect();
        let mut bins = vec![0u8; rows * cols];
        bins.par_chunks_mut(cols.max(1))
            .enumerate()
            .for_each(|(r, out)| {
                let row = x.row(r);
                for c in 0..cols {
                    out[c] = features[c].bin(row[c]);
                }
            });
        BinnedDataset {
            bins,
            rows,
            cols,
            features,
        }
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of features.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// The bins of row `r`.
    #[inline]
    pub fn row(&self, r: usize) -> &[u8] {
        &self.bins[r * self.cols..(r + 1) * self.cols]
    }

    /// The bin edges of every feature.
    pub fn features(&self) -> &[FeatureBins] {
        &self.features
    }

    /// The most bins any feature has.
    pub fn max_bins(&self) -> usize {
        self.features
            .iter()
            .map(FeatureBins::bins)
            .max()
            .unwrap_or(1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn few_distinct_values_bin_exactly() {
        let mut v = vec![3.0, 1.0, 2.0, 2.0, 1.0, 3.0];
        let b = FeatureBins::from_values(&mut v, 16);
        assert_eq!(b.edges, vec![1.5, 2.5]);
        assert_eq!((b.bin(1.0), b.bin(2.0), b.bin(3.0)), (0, 1, 2));
        assert_eq!(b.bin(1.5), 0, "x ≤ edge goes left");
        assert_eq!(b.bins(), 3);
    }

    #[test]
    fn quantile_bins_are_balanced_and_consistent() {
        let mut v: Vec<f32> = (0..10_000).map(|i| ((i * 7919) % 10_000) as f32).collect();
        let original = v.clone();
        let b = FeatureBins::from_values(&mut v, 100);
        assert!(b.bins() <= 100 && b.bins() >= 95, "{}", b.bins());
        let mut counts = vec![0usize; b.bins()];
        for &x in &original {
            let k = b.bin(x) as usize;
            counts[k] += 1;
            // bin(x) ≤ k ⟺ x ≤ edges[k]
            if k < b.edges.len() {
                assert!(x <= b.edges[k]);
            }
            if k > 0 {
                assert!(x > b.edges[k - 1]);
            }
        }
        let (lo, hi) = (counts.iter().min().unwrap(), counts.iter().max().unwrap());
        assert!(*lo >= 80 && *hi <= 120, "{lo}..{hi}");
    }

    #[test]
    fn matrix_checks_shape_and_finiteness() {
        assert!(DenseMatrix::new(vec![0.0; 5], 2, 3).is_err());
        let e = DenseMatrix::new(vec![0.0, 1.0, f32::NAN, 0.0], 2, 2).unwrap_err();
        assert!(e.to_string().contains("row 1, column 0"), "{e}");
        let m = DenseMatrix::new(vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0], 3, 2).unwrap();
        assert_eq!(m.row(1), &[3.0, 4.0]);
        let b = BinnedDataset::new(&m, 256, 1000);
        assert_eq!(b.row(2), &[2, 2]);
        assert_eq!(b.max_bins(), 3);
    }
}
