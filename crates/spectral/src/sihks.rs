//! The scale-invariant heat kernel signature.

use crate::eigen::Spectrum;
use crate::hks::{first_nonzero, heat_kernel_signature, HksScaling};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};

/// Options of [`sihks`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SihksOptions {
    /// Base `α` of the logarithmic time scale `t = α^τ`. Default `2`.
    pub base: f64,
    /// Samples per unit of `τ`. Default `16` (Bronstein & Kokkinos 2010 use a step of 1/16).
    pub samples_per_unit: usize,
    /// Smallest and largest diffusion time. Default `None`: the automatic HKS range
    /// $[4\ln 10/\lambda_{max}, 4\ln 10/\lambda_1]$.
    pub time_range: Option<(f64, f64)>,
    /// Number of Fourier magnitudes kept, starting with the zero frequency. Default `30`
    /// (paper 000, Table 1).
    pub frequencies: usize,
}

impl Default for SihksOptions {
    fn default() -> Self {
        SihksOptions {
            base: 2.0,
            samples_per_unit: 16,
            time_range: None,
            frequencies: 30,
        }
    }
}

/// Scale-invariant heat kernel signature: `#V × frequencies`.
///
/// Implements Bronstein & Kokkinos 2010, "Scale-invariant heat kernel signatures for non-rigid
/// shape recognition", §3: sample $h(\tau) = k_{\alpha^\tau}(x,x)$ on a uniform grid of `τ`,
/// take $\log h$, its forward difference (which removes the scale factor), and the magnitude of
/// its discrete Fourier transform (which removes the shift in `τ` caused by scaling); keep the
/// lowest `frequencies` magnitudes. Deviations from the paper: the `τ` range is derived from the
/// eigenvalues (the HKS range of Sun et al.) unless given, and the grid is refined if needed so
/// that at least `2·frequencies` differences are available.
///
/// # Returns
/// `#V × frequencies` matrix; row `i` is vertex `i` (dimensionless).
pub fn sihks(spectrum: Spectrum<'_>, options: &SihksOptions) -> Mat<f64> {
    let n = spectrum.vertex_count();
    let nf = options.frequencies;
    let (tmin, tmax) = match options.time_range {
        Some(r) => r,
        None => {
            let Some(i1) = first_nonzero(spectrum.values) else {
                return Mat::zeros(n, nf);
            };
            let lmax = spectrum.values.iter().cloned().fold(0.0, f64::max);
            let c = 4.0 * std::f64::consts::LN_10;
            (c / lmax, c / spectrum.values[i1])
        }
    };
    if !(tmax > tmin && tmin > 0.0) || nf == 0 {
        return Mat::zeros(n, nf);
    }
    let alpha = options.base;
    let (tau0, tau1) = (tmin.ln() / alpha.ln(), tmax.ln() / alpha.ln());
    let mut count = ((tau1 - tau0) * options.samples_per_unit as f64).ceil() as usize + 1;
    count = count.max(2 * nf + 1);
    let times: Vec<f64> = (0..count)
        .map(|i| alpha.powf(tau0 + (tau1 - tau0) * i as f64 / (count - 1) as f64))
        .collect();
    let h = heat_kernel_signature(spectrum, &times, HksScaling::None);
    let m = count - 1; // number of differences
                       // d(x, τ_i) = log h(τ_{i+1}) - log h(τ_i).
    let floor = f64::MIN_POSITIVE;
    let d = Mat::<f64>::from_fn(n, m, |x, i| {
        h[(x, i + 1)].max(floor).ln() - h[(x, i)].max(floor).ln()
    });
    // |DFT| at frequencies 0..nf as two real products with cosine and sine tables.
    let cos = Mat::<f64>::from_fn(m, nf, |i, f| {
        (std::f64::consts::TAU * (f * i) as f64 / m as f64).cos()
    });
    let sin = Mat::<f64>::from_fn(m, nf, |i, f| {
        (std::f64::consts::TAU * (f * i) as f64 / m as f64).sin()
    });
    let mut re = Mat::<f64>::zeros(n, nf);
    let mut im = Mat::<f64>::zeros(n, nf);
    matmul(
        re.as_mut(),
        Accum::Replace,
        d.as_ref(),
        cos.as_ref(),
        1.0,
        Par::Seq,
    );
    matmul(
        im.as_mut(),
        Accum::Replace,
        d.as_ref(),
        sin.as_ref(),
        1.0,
        Par::Seq,
    );
    Mat::from_fn(n, nf, |x, f| {
        (re[(x, f)] * re[(x, f)] + im[(x, f)] * im[(x, f)]).sqrt()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::LaplaceBeltrami;
    use bodymark_mesh::shapes;

    #[test]
    fn invariant_to_scaling_the_mesh() {
        // With a fixed τ window shifted by the scale, SI-HKS is unchanged up to the boundary
        // effect of the finite window; with the automatic (eigenvalue-derived) window it is
        // exactly invariant, since the window scales with the mesh.
        // A tri-axial ellipsoid has simple eigenvalues, so the truncated spectrum does not cut
        // through a degenerate eigenspace (whose basis would be arbitrary).
        let mut mesh = shapes::icosphere(1.0, 3);
        for p in mesh.positions.iter_mut() {
            *p = bodymark_mesh::DVec3::new(p.x * 2.0, p.y * 1.3, p.z);
        }
        let mut big = mesh.clone();
        big.scale(2.5);
        let mut a = LaplaceBeltrami::new(&mesh);
        let mut b = LaplaceBeltrami::new(&big);
        let sa = sihks(a.eigenpairs(40).unwrap(), &Default::default());
        let sb = sihks(b.eigenpairs(40).unwrap(), &Default::default());
        assert_eq!(sa.ncols(), 30);
        let scale = sa.norm_max();
        assert!((&sa - &sb).norm_max() < 1e-6 * scale);
        // The raw HKS is not scale invariant.
        let t = [0.1, 0.2];
        let ha = heat_kernel_signature(a.eigenpairs(40).unwrap(), &t, HksScaling::None);
        let hb = heat_kernel_signature(b.eigenpairs(40).unwrap(), &t, HksScaling::None);
        assert!((&ha - &hb).norm_max() > 0.1 * ha.norm_max());
        // Fixed window: (tmin, tmax) on the small mesh vs scaled by 2.5² on the big one.
        let w = (0.01, 2.0);
        let fa = sihks(
            a.eigenpairs(40).unwrap(),
            &SihksOptions {
                time_range: Some(w),
                ..Default::default()
            },
        );
        let fb = sihks(
            b.eigenpairs(40).unwrap(),
            &SihksOptions {
                time_range: Some((w.0 * 6.25, w.1 * 6.25)),
                ..Default::default()
            },
        );
        assert!((&fa - &fb).norm_max() < 1e-6 * fa.norm_max());
        assert!(sa.col(0).iter().all(|v| v.is_finite() && *v >= 0.0));
    }
}
