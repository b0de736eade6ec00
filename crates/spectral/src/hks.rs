//! The heat kernel signature.

use crate::eigen::Spectrum;
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};

/// How the diffusion times of a heat-kernel descriptor are chosen.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum TimeSamples {
    /// `count` times log-spaced over $[4\ln 10/\lambda_{max}, 4\ln 10/\lambda_1]$ (Sun et al.
    /// 2009, §4; `λ_1` the first non-zero eigenvalue, `λ_max` the largest one used). This is
    /// pyfmaps' `auto_HKS` range.
    Auto {
        /// Number of times.
        count: usize,
    },
    /// `count` times log-spaced over `[min, max]` (squared length units).
    Range {
        /// Smallest time.
        min: f64,
        /// Largest time.
        max: f64,
        /// Number of times.
        count: usize,
    },
    /// Explicit times (squared length units).
    Explicit(Vec<f64>),
}

impl Default for TimeSamples {
    /// 30 automatic times (paper 000, Table 1: HKS has 30 dimensions).
    fn default() -> Self {
        TimeSamples::Auto { count: 30 }
    }
}

/// Normalisation of heat-kernel descriptors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum HksScaling {
    /// Raw values $k_t(x,x)$.
    None,
    /// Divided per time by the heat trace $\sum_i e^{-\lambda_i t}$ (Sun et al. 2009, §4;
    /// pyfmaps `scaled=True`). The default.
    #[default]
    HeatTrace,
    /// Each vertex's row scaled to unit Euclidean norm (paper 002, Eq. 4).
    UnitNorm,
}

/// Options of [`hks`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct HksOptions {
    /// Diffusion times. Default: 30 automatic times.
    pub times: TimeSamples,
    /// Normalisation. Default: heat trace.
    pub scaling: HksScaling,
}

/// Index of the first eigenvalue that is not numerically zero (`> 1e-8 · λ_max`).
pub(crate) fn first_nonzero(values: &[f64]) -> Option<usize> {
    let max = values.iter().cloned().fold(0.0, f64::max);
    values.iter().position(|&v| v > 1e-8 * max)
}

/// `count` values log-spaced from `a` to `b` (inclusive), like `numpy.geomspace`.
pub(crate) fn geomspace(a: f64, b: f64, count: usize) -> Vec<f64> {
    match count {
        0 => vec![],
        1 => vec![a],
        _ => {
            let (la, lb) = (a.ln(), b.ln());
            (0..count)
                .map(|i| {
                    if i == count - 1 {
                        b
                    } else {
                        (la + (lb - la) * i as f64 / (count - 1) as f64).exp()
                    }
                })
                .collect()
        }
    }
}

/// The diffusion times a [`TimeSamples`] stands for on a given spectrum. Empty when the
/// spectrum has no non-zero eigenvalue and the samples are automatic.
pub fn hks_times(spectrum: Spectrum<'_>, samples: &TimeSamples) -> Vec<f64> {
    match samples {
        TimeSamples::Auto { count } => {
            let Some(i1) = first_nonzero(spectrum.values) else {
                return vec![];
            };
            let lmax = spectrum.values.iter().cloned().fold(0.0, f64::max);
            let c = 4.0 * std::f64::consts::LN_10;
            geomspace(c / lmax, c / spectrum.values[i1], *count)
        }
        TimeSamples::Range { min, max, count } => geomspace(*min, *max, *count),
        TimeSamples::Explicit(t) => t.clone(),
    }
}

/// Heat kernel signature at the given times: `#V × #T`, entry `(x, j)` the heat kernel
/// diagonal $k_{t_j}(x,x) = \sum_i e^{-\lambda_i t_j}\phi_i(x)^2$, normalised per `scaling`.
///
/// Implements Sun, Ovsjanikov & Guibas 2009, "A Concise and Provably Informative Multi-Scale
/// Signature Based on Heat Diffusion", Eq. (3), truncated to the given eigenpairs, as one
/// matrix product $(\Phi\circ\Phi)\,E$ with $E_{ij} = e^{-\lambda_i t_j}$.
/// Deviations from the paper: none.
///
/// # Arguments
/// * `spectrum` – `k` eigenpairs (`M`-orthonormal eigenvectors, `#V × k`).
/// * `times` – `#T` diffusion times in squared length units.
///
/// # Returns
/// `#V × #T` matrix; row `i` is vertex `i`. Raw values are in inverse area units.
pub fn heat_kernel_signature(
    spectrum: Spectrum<'_>,
    times: &[f64],
    scaling: HksScaling,
) -> Mat<f64> {
    let k = spectrum.len();
    let coefs = Mat::<f64>::from_fn(k, times.len(), |i, j| {
        (-spectrum.values[i] * times[j]).exp()
    });
    let mut out = weighted_squares(spectrum, coefs.as_ref());
    match scaling {
        HksScaling::None => {}
        HksScaling::HeatTrace => {
            for j in 0..times.len() {
                let trace: f64 = (0..k).map(|i| coefs[(i, j)]).sum();
                if trace > 0.0 {
                    let inv = 1.0 / trace;
                    out.col_mut(j).iter_mut().for_each(|v| *v *= inv);
                }
            }
        }
        HksScaling::UnitNorm => normalize_rows(&mut out),
    }
    out
}

/// The heat kernel signature with automatic or given times (default: the 30 automatic times
/// and heat-trace scaling, as pyfmaps' `mesh_HKS`). See [`heat_kernel_signature`].
///
/// # Example
/// ```
/// use bodymark_spectral::{hks, LaplaceBeltrami};
/// let mesh = bodymark_mesh::shapes::icosphere(1.0, 3);
/// let mut lb = LaplaceBeltrami::new(&mesh);
/// let h = hks::hks(lb.eigenpairs(50).unwrap(), &Default::default());
/// assert_eq!((h.nrows(), h.ncols()), (mesh.vertex_count(), 30));
/// ```
pub fn hks(spectrum: Spectrum<'_>, options: &HksOptions) -> Mat<f64> {
    let times = hks_times(spectrum, &options.times);
    heat_kernel_signature(spectrum, &times, options.scaling)
}

/// `(Φ∘Φ) · C` for a `k × T` coefficient matrix.
pub(crate) fn weighted_squares(spectrum: Spectrum<'_>, coefs: faer::MatRef<'_, f64>) -> Mat<f64> {
    let phi = spectrum.vectors;
    let sq = Mat::<f64>::from_fn(phi.nrows(), phi.ncols(), |i, j| {
        let v = phi[(i, j)];
        v * v
    });
    let mut out = Mat::<f64>::zeros(phi.nrows(), coefs.ncols());
    matmul(
        out.as_mut(),
        Accum::Replace,
        sq.as_ref(),
        coefs,
        1.0,
        Par::Seq,
    );
    out
}

/// Scale every row to unit Euclidean norm (zero rows stay zero).
pub(crate) fn normalize_rows(m: &mut Mat<f64>) {
    for i in 0..m.nrows() {
        let n: f64 = (0..m.ncols())
            .map(|j| m[(i, j)] * m[(i, j)])
            .sum::<f64>()
            .sqrt();
        if n > 0.0 {
            for j in 0..m.ncols() {
                m[(i, j)] /= n;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::LaplaceBeltrami;
    use bodymark_mesh::shapes;

    #[test]
    fn sphere_hks_is_constant_and_matches_the_spectral_sum() {
        // On a sphere every point is alike, and Σ_i φ_i(x)² over a full eigenspace is constant:
        // HKS(x, t) = Σ_l (2l+1)/(4π) e^{-λ_l t} for the continuous sphere. Use complete
        // clusters (l = 0..6 → 49 pairs) on a fine mesh.
        let mesh = shapes::icosphere(1.0, 4);
        let mut lb = LaplaceBeltrami::new(&mesh);
        lb.ensure_eigenpairs(49).unwrap();
        let sp = lb.spectrum(49).unwrap();
        let times = [0.05, 0.2, 1.0];
        let h = heat_kernel_signature(sp, &times, HksScaling::None);
        for (j, &t) in times.iter().enumerate() {
            let col: Vec<f64> = (0..h.nrows()).map(|i| h[(i, j)]).collect();
            let mean = col.iter().sum::<f64>() / col.len() as f64;
            let spread = col.iter().map(|v| (v - mean).abs()).fold(0.0, f64::max);
            assert!(
                spread < 0.02 * mean,
                "t = {t}: spread {spread} vs mean {mean}"
            );
            // Discrete check: M-weighted mean of HKS equals Σ e^{-λt} / area exactly.
            let area = lb.area();
            let weighted: f64 = (0..col.len()).map(|i| lb.mass[i] * col[i]).sum::<f64>() / area;
            let trace: f64 = sp.values.iter().map(|l| (-l * t).exp()).sum();
            assert!((weighted - trace / area).abs() < 1e-12 * trace);
            // Continuous value.
            let cont: f64 = (0..7)
                .map(|l: usize| {
                    (2 * l + 1) as f64 / (4.0 * std::f64::consts::PI)
                        * (-((l * (l + 1)) as f64) * t).exp()
                })
                .sum();
            assert!(
                (mean - cont).abs() < 0.02 * cont,
                "t = {t}: {mean} vs {cont}"
            );
        }
    }

    #[test]
    fn auto_times_and_scalings() {
        let mesh = shapes::torus(1.0, 0.4, 40, 16);
        let mut lb = LaplaceBeltrami::new(&mesh);
        let sp = lb.eigenpairs(40).unwrap();
        let t = hks_times(sp, &TimeSamples::Auto { count: 30 });
        assert_eq!(t.len(), 30);
        let c = 4.0 * std::f64::consts::LN_10;
        assert!((t[0] - c / sp.values[39]).abs() < 1e-12 * t[0]);
        assert!((t[29] - c / sp.values[1]).abs() < 1e-12 * t[29]);
        let scaled = hks(sp, &HksOptions::default());
        let raw = heat_kernel_signature(sp, &t, HksScaling::None);
        let trace0: f64 = sp.values.iter().map(|l| (-l * t[0]).exp()).sum();
        assert!((scaled[(5, 0)] * trace0 - raw[(5, 0)]).abs() < 1e-12 * raw[(5, 0)]);
        let unit = heat_kernel_signature(sp, &t, HksScaling::UnitNorm);
        let n: f64 = (0..30).map(|j| unit[(3, j)].powi(2)).sum();
        assert!((n - 1.0).abs() < 1e-12);
        // HKS decreases with time at every vertex (sum of decreasing exponentials).
        for i in 0..raw.nrows() {
            for j in 1..30 {
                assert!(raw[(i, j)] <= raw[(i, j - 1)] + 1e-12);
            }
        }
    }
}
