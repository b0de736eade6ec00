//! The wave kernel signature.

use crate::eigen::Spectrum;
use crate::hks::{first_nonzero, weighted_squares};
use faer::Mat;

/// Options of [`wks`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WksOptions {
    /// Number of energies. Default `30` (paper 000, Table 1).
    pub energies: usize,
    /// Width of the log-normal energy filters as a multiple of the energy step. Default `7`
    /// (Aubry et al. 2011, §3.2).
    pub variance: f64,
    /// Divide each energy's values by the sum of its filter weights (pyfmaps `scaled=True`).
    /// Default `true`.
    pub scaled: bool,
}

impl Default for WksOptions {
    fn default() -> Self {
        WksOptions {
            energies: 30,
            variance: 7.0,
            scaled: true,
        }
    }
}

/// The log-energies and filter width `σ` that [`wks`] uses on a spectrum: `e_min = ln λ_1 + 2σ`,
/// `e_max = ln λ_max - 2σ`, `σ = variance · (ln λ_max - ln λ_1)/count`, `count` values evenly
/// spaced. Empty when the spectrum has fewer than two non-zero eigenvalues.
pub fn wks_energies(spectrum: Spectrum<'_>, options: &WksOptions) -> (Vec<f64>, f64) {
    let Some(i1) = first_nonzero(spectrum.values) else {
        return (vec![], 0.0);
    };
    let lmax = spectrum.values.iter().cloned().fold(0.0, f64::max);
    let (mut e_min, mut e_max) = (spectrum.values[i1].ln(), lmax.ln());
    let n = options.energies;
    if n == 0 || !(e_max > e_min) {
        return (vec![], 0.0);
    }
    let sigma = options.variance * (e_max - e_min) / n as f64;
    e_min += 2.0 * sigma;
    e_max -= 2.0 * sigma;
    let e = if n == 1 {
        vec![e_min]
    } else {
        (0..n)
            .map(|j| e_min + (e_max - e_min) * j as f64 / (n - 1) as f64)
            .collect()
    };
    (e, sigma)
}

/// Wave kernel signature: `#V × #E`, entry `(x, j)` = $\sum_i f_{e_j}(\lambda_i)^2
/// \phi_i(x)^2$ with the log-normal filter $f_e(\lambda)^2 = \exp(-(e - \ln\lambda)^2 / 2\sigma^2)$,
/// over the non-zero eigenvalues, optionally divided by $\sum_i f_e(\lambda_i)^2$.
///
/// Implements Aubry, Schlickewei & Cremers 2011, "The Wave Kernel Signature: A Quantum
/// Mechanical Approach to Shape Analysis", Eq. (10) with the energy sampling of §3.2, exactly as
/// pyfmaps' `auto_WKS` (eigenvalues `≤ 1e-8·λ_max` are dropped). Deviations from the paper:
/// the filter is not normalised by its integral but, when `scaled`, by its sum over the
/// spectrum (Aubry's `C_e`).
///
/// # Returns
/// `#V × #E` matrix; row `i` is vertex `i`. Empty columns when fewer than two non-zero
/// eigenvalues are given.
pub fn wks(spectrum: Spectrum<'_>, options: &WksOptions) -> Mat<f64> {
    let (energies, sigma) = wks_energies(spectrum, options);
    let n = spectrum.vertex_count();
    if energies.is_empty() {
        return Mat::zeros(n, options.energies);
    }
    let i1 = first_nonzero(spectrum.values).expect("checked by wks_energies");
    let sub = Spectrum::new(
        &spectrum.values[i1..],
        spectrum.vectors.subcols(i1, spectrum.len() - i1),
    );
    let k = sub.len();
    let coefs = Mat::<f64>::from_fn(k, energies.len(), |i, j| {
        let d = energies[j] - sub.values[i].ln();
        (-d * d / (2.0 * sigma * sigma)).exp()
    });
    let mut out = weighted_squares(sub, coefs.as_ref());
    if options.scaled {
        for j in 0..energies.len() {
            let s: f64 = (0..k).map(|i| coefs[(i, j)]).sum();
            if s > 0.0 {
                let inv = 1.0 / s;
                out.col_mut(j).iter_mut().for_each(|v| *v *= inv);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::LaplaceBeltrami;
    use bodymark_mesh::shapes;

    #[test]
    fn wks_is_a_weighted_average_of_squared_eigenfunctions() {
        let mesh = shapes::icosphere(1.0, 3);
        let mut lb = LaplaceBeltrami::new(&mesh);
        lb.ensure_eigenpairs(36).unwrap();
        let sp = lb.spectrum(36).unwrap();
        let w = wks(sp, &WksOptions::default());
        assert_eq!((w.nrows(), w.ncols()), (mesh.vertex_count(), 30));
        // Scaled WKS integrates to 1 against the mass (each φ_i² integrates to 1).
        for j in 0..30 {
            let integral: f64 = (0..w.nrows()).map(|i| lb.mass[i] * w[(i, j)]).sum();
            assert!((integral - 1.0).abs() < 1e-10, "energy {j}: {integral}");
        }
        // And is close to constant on the sphere at energies inside complete clusters.
        let col: Vec<f64> = (0..w.nrows()).map(|i| w[(i, 10)]).collect();
        let mean = col.iter().sum::<f64>() / col.len() as f64;
        assert!(col.iter().all(|v| (v - mean).abs() < 0.1 * mean));
        let (e, sigma) = wks_energies(sp, &WksOptions::default());
        let (lo, hi) = (sp.values[1].ln(), sp.values[35].ln());
        assert!((sigma - 7.0 * (hi - lo) / 30.0).abs() < 1e-12);
        assert!((e[0] - (lo + 2.0 * sigma)).abs() < 1e-12);
        assert!((e[29] - (hi - 2.0 * sigma)).abs() < 1e-12);
    }
}
