//! Summary statistics and PCK curves.

use serde::{Deserialize, Serialize};

/// Mean, median, standard deviation and maximum of a set of errors.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Number of values.
    pub n: usize,
    /// Arithmetic mean.
    pub mean: f64,
    /// Median (mean of the two middle values for an even count).
    pub median: f64,
    /// Sample standard deviation (denominator `n − 1`; 0 for a single value).
    pub std: f64,
    /// Largest value.
    pub max: f64,
}

impl Summary {
    /// The summary of `values`, or `None` when there are none. Non-finite values are
    /// ignored (the callers never produce them).
    pub fn of(values: &[f64]) -> Option<Summary> {
        let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let n = v.len();
        let mean = v.iter().sum::<f64>() / n as f64;
        let median = if n % 2 == 1 {
            v[n / 2]
        } else {
            0.5 * (v[n / 2 - 1] + v[n / 2])
        };
        let std = if n > 1 {
            (v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1) as f64).sqrt()
        } else {
            0.0
        };
        Some(Summary {
            n,
            mean,
            median,
            std,
            max: v[n - 1],
        })
    }

    /// Every statistic multiplied by `k` (a unit change).
    pub fn scaled(&self, k: f64) -> Summary {
        Summary {
            n: self.n,
            mean: self.mean * k,
            median: self.median * k,
            std: self.std * k,
            max: self.max * k,
        }
    }
}

/// The PCK thresholds used for curves: ε = 0, 0.001, …, 0.1 (101 values), as fractions of
/// the geodesic diameter (paper 000, Fig. 15).
pub fn pck_thresholds() -> Vec<f64> {
    (0..=100).map(|i| i as f64 * 0.001).collect()
}

/// A PCK curve: for each threshold ε, the fraction of ground-truth landmarks whose prediction
/// lies within normalised geodesic error ε.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PckCurve {
    /// Thresholds ε (fractions of the geodesic diameter), ascending.
    pub eps: Vec<f64>,
    /// PCK at each threshold, in `[0, 1]`.
    pub pck: Vec<f64>,
}

impl PckCurve {
    /// The curve of `errors` (normalised geodesic errors of the placed landmarks) when
    /// `misses` further landmarks were not placed at all (wrong at every ε).
    pub fn new(errors: &[f64], misses: usize, eps: &[f64]) -> PckCurve {
        PckCurve {
            eps: eps.to_vec(),
            pck: eps.iter().map(|&e| pck(errors, misses, e)).collect(),
        }
    }
}

/// PCK(ε): the fraction of `errors.len() + misses` landmarks with normalised error `≤ ε`;
/// misses are wrong at every ε. 0 when there is nothing to score.
pub fn pck(errors: &[f64], misses: usize, eps: f64) -> f64 {
    let total = errors.len() + misses;
    if total == 0 {
        return 0.0;
    }
    // A small relative tolerance so that an error of exactly ε computed with rounding counts.
    let hit = errors
        .iter()
        .filter(|&&x| x <= eps + 1e-12 * eps.max(1e-12))
        .count();
    hit as f64 / total as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summary_of_known_values() {
        let s = Summary::of(&[4.0, 1.0, 3.0, 2.0]).unwrap();
        assert_eq!(s.n, 4);
        assert!((s.mean - 2.5).abs() < 1e-15);
        assert!((s.median - 2.5).abs() < 1e-15);
        // Sample variance of 1..4 is 5/3.
        assert!((s.std - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert_eq!(s.max, 4.0);
        let one = Summary::of(&[7.0]).unwrap();
        assert_eq!((one.median, one.std), (7.0, 0.0));
        assert!(Summary::of(&[]).is_none());
        assert_eq!(Summary::of(&[1.0, 2.0, 9.0]).unwrap().median, 2.0);
    }

    #[test]
    fn pck_counts_misses_as_wrong_everywhere() {
        let errors = [0.0, 0.005, 0.02];
        assert_eq!(pck(&errors, 0, 0.01), 2.0 / 3.0);
        assert_eq!(pck(&errors, 1, 0.01), 0.5);
        assert_eq!(pck(&errors, 1, 1.0), 0.75);
        assert_eq!(pck(&[], 3, 0.1), 0.0);
        let c = PckCurve::new(&errors, 0, &pck_thresholds());
        assert_eq!(c.eps.len(), 101);
        assert_eq!(c.pck[0], 1.0 / 3.0);
        assert_eq!(*c.pck.last().unwrap(), 1.0);
        assert!(c.pck.windows(2).all(|w| w[0] <= w[1]));
    }
}
