//! The auto-diffusion function and the derivative HKS of paper 002.

use crate::eigen::Spectrum;
use crate::hks::{
    first_nonzero, heat_kernel_signature, hks_times, normalize_rows, HksScaling, TimeSamples,
};
use crate::topology::VertexGraph;
use bodymark_mesh::Mesh;
use faer::Mat;

/// Auto-diffusion function at one time, `#V` values: $ADF_t(x) = k_t(x,x) = \sum_i
/// e^{-\lambda_i t / \lambda_1}\phi_i(x)^2$, with `t` in units of $1/\lambda_1$ (the first
/// non-zero eigenvalue), so the same `t` means the same relative scale on every mesh.
///
/// Implements Gębal, Bærentzen, Aanæs & Larsen 2009, "Shape Analysis Using the Auto Diffusion
/// Function", Eq. (3) with the time normalisation of §3, as used by paper 002, Eq. (3).
/// Deviations from the paper: none. Returns zeros when the spectrum has no non-zero eigenvalue.
pub fn adf(spectrum: Spectrum<'_>, t: f64) -> Vec<f64> {
    let m = adf_multi(spectrum, &[t]);
    (0..m.nrows()).map(|i| m[(i, 0)]).collect()
}

/// [`adf`] at several times: `#V × #T`, times in units of `1/λ_1`.
pub fn adf_multi(spectrum: Spectrum<'_>, times: &[f64]) -> Mat<f64> {
    let Some(i1) = first_nonzero(spectrum.values) else {
        return Mat::zeros(spectrum.vertex_count(), times.len());
    };
    let l1 = spectrum.values[i1];
    let abs: Vec<f64> = times.iter().map(|t| t / l1).collect();
    heat_kernel_signature(spectrum, &abs, HksScaling::None)
}

/// Vertices where `values` is strictly larger than at every edge neighbour (paper 002, §4.2:
/// feature points are the local maxima of the ADF over the one-ring). Sorted by decreasing
/// value.
///
/// # Panics
/// If `values.len() != #V`.
pub fn local_maxima(mesh: &Mesh, values: &[f64]) -> Vec<u32> {
    assert_eq!(values.len(), mesh.vertex_count(), "one value per vertex");
    let g = VertexGraph::new(mesh);
    let mut out: Vec<u32> = (0..mesh.vertex_count())
        .filter(|&i| {
            let nb = g.of(i);
            !nb.is_empty() && nb.iter().all(|&j| values[i] > values[j as usize])
        })
        .map(|i| i as u32)
        .collect();
    out.sort_by(|&a, &b| {
        values[b as usize]
            .total_cmp(&values[a as usize])
            .then(a.cmp(&b))
    });
    out
}

/// Options of [`dhks`].
#[derive(Debug, Clone, PartialEq)]
pub struct DhksOptions {
    /// The HKS times the differences are taken over. Default: 100 automatic times (paper
    /// 002, §4.3, after Sun et al.), giving 99 dimensions.
    pub times: TimeSamples,
}

impl Default for DhksOptions {
    fn default() -> Self {
        DhksOptions {
            times: TimeSamples::Auto { count: 100 },
        }
    }
}

/// Derivative HKS: `#V × (#T - 1)`, row `x` is $c(x)\,[\,|h_1 - h_0|, \dots, |h_{T-1} -
/// h_{T-2}|\,]$ where $h_i = k_{t_i}(x,x)$ and `c(x)` makes the row unit length.
///
/// Implements paper 002 (Lovato et al.), Eq. (5). Deviations from the paper: none.
pub fn dhks(spectrum: Spectrum<'_>, options: &DhksOptions) -> Mat<f64> {
    let times = hks_times(spectrum, &options.times);
    let n = spectrum.vertex_count();
    if times.len() < 2 {
        return Mat::zeros(n, 0);
    }
    let h = heat_kernel_signature(spectrum, &times, HksScaling::None);
    let mut d = Mat::<f64>::from_fn(n, times.len() - 1, |x, i| (h[(x, i + 1)] - h[(x, i)]).abs());
    normalize_rows(&mut d);
    d
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::LaplaceBeltrami;
    use bodymark_mesh::{shapes, DVec3};

    #[test]
    fn adf_peaks_at_protrusions() {
        // An ellipsoid: the ADF at a large time peaks at the two tips of the long axis.
        let mut mesh = shapes::icosphere(1.0, 3);
        for p in mesh.positions.iter_mut() {
            *p = DVec3::new(p.x * 3.0, p.y, p.z);
        }
        let mut lb = LaplaceBeltrami::new(&mesh);
        let sp = lb.eigenpairs(30).unwrap();
        let a = adf(sp, 1.0);
        let max = local_maxima(&mesh, &a);
        assert!(max.len() >= 2);
        for &v in &max[..2] {
            assert!(
                mesh.positions[v as usize].x.abs() > 2.9,
                "{:?}",
                mesh.positions[v as usize]
            );
        }
        // ADF at time t equals the raw HKS at time t/λ1.
        let h = heat_kernel_signature(sp, &[1.0 / sp.values[1]], HksScaling::None);
        assert!((h[(7, 0)] - a[7]).abs() < 1e-12 * a[7]);
    }

    #[test]
    fn dhks_rows_are_unit_and_nonnegative() {
        let mesh = shapes::torus(1.0, 0.3, 30, 12);
        let mut lb = LaplaceBeltrami::new(&mesh);
        let d = dhks(lb.eigenpairs(30).unwrap(), &Default::default());
        assert_eq!(d.ncols(), 99);
        for i in 0..d.nrows() {
            let n: f64 = (0..99).map(|j| d[(i, j)] * d[(i, j)]).sum();
            assert!((n - 1.0).abs() < 1e-12);
            assert!((0..99).all(|j| d[(i, j)] >= 0.0));
        }
    }
}
