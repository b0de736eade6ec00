//! The two classifiers of paper 002 (§4.4, §5): K-nearest neighbours, and the
//! dissimilarity-based classifier of Pękalska, Paclík & Duin (2002) — distances to a set of
//! prototypes as the feature space, a Fisher linear discriminant in it.

use bodymark_spectral::faer;
use faer::linalg::solvers::Solve;
use serde::{Deserialize, Serialize};

/// Labelled training descriptors, row-major.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Examples {
    /// Descriptor length.
    pub dims: usize,
    /// `len × dims` values.
    pub data: Vec<f32>,
    /// Class index of each row.
    pub labels: Vec<u16>,
}

impl Examples {
    /// No examples of `dims` dimensions.
    pub fn new(dims: usize) -> Examples {
        Examples {
            dims,
            data: Vec::new(),
            labels: Vec::new(),
        }
    }

    /// Add one row.
    ///
    /// # Panics
    /// If `row.len() != dims`.
    pub fn push(&mut self, row: &[f32], label: u16) {
        assert_eq!(row.len(), self.dims, "descriptor length");
        self.data.extend_from_slice(row);
        self.labels.push(label);
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.labels.len()
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.labels.is_empty()
    }

    /// Row `i`.
    pub fn row(&self, i: usize) -> &[f32] {
        &self.data[i * self.dims..(i + 1) * self.dims]
    }
}

/// A distance between two descriptors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Metric {
    /// Euclidean.
    Euclidean,
    /// χ² distance `½ Σ (a−b)² / (a+b)` (for non-negative histograms such as the HKS).
    ChiSquare,
    /// Angle between the two vectors, radians.
    Angular,
}

impl Metric {
    /// The distance between `a` and `b`.
    pub fn distance(self, a: &[f32], b: &[f32]) -> f64 {
        match self {
            Metric::Euclidean => a
                .iter()
                .zip(b)
                .map(|(x, y)| {
                    let d = (*x - *y) as f64;
                    d * d
                })
                .sum::<f64>()
                .sqrt(),
            Metric::ChiSquare => {
                0.5 * a
                    .iter()
                    .zip(b)
                    .map(|(x, y)| {
                        let (x, y) = (*x as f64, *y as f64);
                        let s = x + y;
                        if s.abs() > 1e-30 {
                            (x - y) * (x - y) / s
                        } else {
                            0.0
                        }
                    })
                    .sum::<f64>()
            }
            Metric::Angular => {
                let (mut ab, mut aa, mut bb) = (0.0f64, 0.0f64, 0.0f64);
                for (x, y) in a.iter().zip(b) {
                    let (x, y) = (*x as f64, *y as f64);
                    ab += x * y;
                    aa += x * x;
                    bb += y * y;
                }
                if aa <= 0.0 || bb <= 0.0 {
                    return std::f64::consts::FRAC_PI_2;
                }
                (ab / (aa * bb).sqrt()).clamp(-1.0, 1.0).acos()
            }
        }
    }
}

/// K-nearest-neighbour classifier (PRTools `knnc`): the posterior of a class is the share of
/// the `k` nearest training rows (Euclidean) that carry it; ties in distance go to the earlier
/// training row.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Knn {
    /// Neighbours that vote.
    pub k: usize,
    /// Number of classes.
    pub classes: usize,
    /// The training rows.
    pub examples: Examples,
}

impl Knn {
    /// Class posteriors of one descriptor (`classes` values summing to 1; all zero when there
    /// are no training rows).
    pub fn posteriors(&self, x: &[f32]) -> Vec<f64> {
        let mut out = vec![0.0; self.classes];
        let n = self.examples.len();
        if n == 0 {
            return out;
        }
        let k = self.k.clamp(1, n);
        let mut d: Vec<(f32, u32)> = (0..n)
            .map(|i| {
                let r = self.examples.row(i);
                let s: f32 = r.iter().zip(x).map(|(a, b)| (a - b) * (a - b)).sum();
                (s, i as u32)
            })
            .collect();
        d.select_nth_unstable_by(k - 1, |a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for &(_, i) in &d[..k] {
            out[self.examples.labels[i as usize] as usize] += 1.0 / k as f64;
        }
        out
    }
}

/// The dissimilarity-based classifier of [PPD02] as paper 002 uses it: each descriptor is
/// represented by its distances to `prototypes` (training points of a few subjects), and a
/// Fisher linear discriminant (shared within-class covariance, regularised) classifies in that
/// space; posteriors are the discriminant's softmax.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Dissimilarity {
    /// The distance to the prototypes.
    pub metric: Metric,
    /// The prototypes (their labels are not used).
    pub prototypes: Examples,
    /// Number of classes.
    pub classes: usize,
    /// Per class, the weights `Σ⁻¹ μ_c` (prototype count values each).
    pub weights: Vec<Vec<f64>>,
    /// Per class, the bias `−½ μ_cᵀ Σ⁻¹ μ_c + ln π_c` (`-inf` for a class without training
    /// rows).
    pub bias: Vec<f64>,
}

impl Dissimilarity {
    /// Fit on `train` with `prototypes`; `shrinkage` in `[0, 1)` blends the within-class
    /// covariance with its mean variance times the identity (0.01 is a safe default).
    ///
    /// # Errors
    /// A message when there are no prototypes or no training rows, or the covariance cannot
    /// be factorised.
    pub fn fit(
        train: &Examples,
        prototypes: Examples,
        classes: usize,
        metric: Metric,
        shrinkage: f64,
    ) -> Result<Dissimilarity, String> {
        let p = prototypes.len();
        if p == 0 || train.is_empty() {
            return Err("the dissimilarity classifier needs prototypes and training rows".into());
        }
        let rows: Vec<Vec<f64>> = {
            use rayon::prelude::*;
            (0..train.len())
                .into_par_iter()
                .map(|i| dissimilarities(metric, &prototypes, train.row(i)))
                .collect()
        };
        let n = rows.len();
        let mut count = vec![0usize; classes];
        let mut mean = vec![vec![0.0; p]; classes];
        for (r, &l) in rows.iter().zip(&train.labels) {
            let c = l as usize;
            count[c] += 1;
            for (m, v) in mean[c].iter_mut().zip(r) {
                *m += v;
            }
        }
        for c in 0..classes {
            if count[c] > 0 {
                mean[c].iter_mut().for_each(|m| *m /= count[c] as f64);
            }
        }
        let mut cov = faer::Mat::<f64>::zeros(p, p);
        let mut centred = faer::Mat::<f64>::zeros(n, p);
        for (i, (r, &l)) in rows.iter().zip(&train.labels).enumerate() {
            for j in 0..p {
                centred[(i, j)] = r[j] - mean[l as usize][j];
            }
        }
        faer::linalg::matmul::matmul(
            cov.as_mut(),
            faer::Accum::Replace,
            centred.transpose(),
            centred.as_ref(),
            1.0 / (n.saturating_sub(classes).max(1)) as f64,
            faer::Par::Seq,
        );
        let trace: f64 = (0..p).map(|j| cov[(j, j)]).sum::<f64>() / p as f64;
        let s = shrinkage.clamp(0.0, 0.999);
        let floor = trace.max(1e-12);
        for i in 0..p {
            for j in 0..p {
                cov[(i, j)] *= 1.0 - s;
            }
            cov[(i, i)] += s * floor + 1e-9 * floor;
        }
        let llt = cov
            .llt(faer::Side::Lower)
            .map_err(|_| "the within-class covariance is not positive definite".to_string())?;
        let mut weights = Vec::with_capacity(classes);
        let mut bias = Vec::with_capacity(classes);
        for c in 0..classes {
            if count[c] == 0 {
                weights.push(vec![0.0; p]);
                bias.push(f64::NEG_INFINITY);
                continue;
            }
            let mu = faer::Mat::<f64>::from_fn(p, 1, |j, _| mean[c][j]);
            let w = llt.solve(&mu);
            let wv: Vec<f64> = (0..p).map(|j| w[(j, 0)]).collect();
            let q: f64 = wv.iter().zip(&mean[c]).map(|(a, b)| a * b).sum();
            bias.push(-0.5 * q + (count[c] as f64 / n as f64).ln());
            weights.push(wv);
        }
        Ok(Dissimilarity {
            metric,
            prototypes,
            classes,
            weights,
            bias,
        })
    }

    /// Class posteriors of one descriptor.
    pub fn posteriors(&self, x: &[f32]) -> Vec<f64> {
        let d = dissimilarities(self.metric, &self.prototypes, x);
        let g: Vec<f64> = (0..self.classes)
            .map(|c| {
                self.bias[c]
                    + self.weights[c]
                        .iter()
                        .zip(&d)
                        .map(|(w, v)| w * v)
                        .sum::<f64>()
            })
            .collect();
        softmax(&g)
    }
}

/// Distances from `x` to every prototype.
fn dissimilarities(metric: Metric, prototypes: &Examples, x: &[f32]) -> Vec<f64> {
    (0..prototypes.len())
        .map(|j| metric.distance(prototypes.row(j), x))
        .collect()
}

/// `exp(g_c − max g) / Σ`, with `-inf` entries at 0.
pub fn softmax(g: &[f64]) -> Vec<f64> {
    let m = g.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    if !m.is_finite() {
        return vec![0.0; g.len()];
    }
    let e: Vec<f64> = g.iter().map(|v| (v - m).exp()).collect();
    let s: f64 = e.iter().sum();
    e.iter().map(|v| v / s).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn examples(rows: &[(&[f32], u16)]) -> Examples {
        let mut e = Examples::new(rows[0].0.len());
        for (r, l) in rows {
            e.push(r, *l);
        }
        e
    }

    #[test]
    fn knn_by_hand() {
        // Three of class 0 near the origin, two of class 1 near (1, 1).
        let e = examples(&[
            (&[0.0, 0.0], 0),
            (&[0.1, 0.0], 0),
            (&[0.0, 0.1], 0),
            (&[1.0, 1.0], 1),
            (&[0.9, 1.0], 1),
        ]);
        let knn = Knn {
            k: 3,
            classes: 2,
            examples: e,
        };
        let p = knn.posteriors(&[0.05, 0.05]);
        assert_eq!(p, vec![1.0, 0.0]);
        // At (0.8, 0.8) the nearest three are the two class-1 rows and (0.1, 0) or (0, 0.1).
        let p = knn.posteriors(&[0.8, 0.8]);
        assert!((p[1] - 2.0 / 3.0).abs() < 1e-12 && (p[0] - 1.0 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn metrics_by_hand() {
        let a = [1.0f32, 0.0];
        let b = [0.0f32, 1.0];
        assert!((Metric::Euclidean.distance(&a, &b) - 2f64.sqrt()).abs() < 1e-12);
        assert!((Metric::ChiSquare.distance(&a, &b) - 1.0).abs() < 1e-12);
        assert!((Metric::Angular.distance(&a, &b) - std::f64::consts::FRAC_PI_2).abs() < 1e-7);
        assert!(Metric::Angular.distance(&a, &a).abs() < 1e-6);
        assert_eq!(Metric::ChiSquare.distance(&[0.0], &[0.0]), 0.0);
    }

    #[test]
    fn dissimilarity_separates_two_clusters_and_is_calibrated() {
        // Two classes on two rays; prototypes one of each; the discriminant must give the
        // training rows their classes and a point halfway a posterior near ½.
        let mut train = Examples::new(2);
        for i in 0..20 {
            let t = 0.02 * i as f32;
            train.push(&[1.0, t], 0);
            train.push(&[t, 1.0], 1);
        }
        let protos = examples(&[(&[1.0, 0.0], 0), (&[0.0, 1.0], 1)]);
        let d = Dissimilarity::fit(&train, protos, 2, Metric::Angular, 0.01).unwrap();
        for i in 0..train.len() {
            let p = d.posteriors(train.row(i));
            assert!(p[train.labels[i] as usize] > 0.9, "{i}: {p:?}");
        }
        let mid = d.posteriors(&[1.0, 1.0]);
        assert!((mid[0] - 0.5).abs() < 0.05, "{mid:?}");
        // A class with no training rows gets no posterior.
        let d3 = Dissimilarity::fit(
            &train,
            examples(&[(&[1.0, 0.0], 0), (&[0.0, 1.0], 1)]),
            3,
            Metric::Angular,
            0.01,
        )
        .unwrap();
        assert_eq!(d3.posteriors(&[1.0, 0.1])[2], 0.0);
    }

    #[test]
    fn errors_without_prototypes() {
        let train = examples(&[(&[1.0], 0)]);
        assert!(Dissimilarity::fit(&train, Examples::new(1), 1, Metric::Euclidean, 0.01).is_err());
    }
}
