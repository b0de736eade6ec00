//! Intrinsic per-vertex descriptors of the working mesh: scale-invariant heat kernel and wave
//! kernel signatures from the Laplace–Beltrami eigenpairs, and the shape thickness.
//!
//! These are small private implementations on top of `bodymark_spectral::LaplaceBeltrami`,
//! sized for the segmenter (a few scales, normalised for body size).

use crate::{Error, Result};
use bodymark_mesh::bvh::{Bvh, Ray};
use bodymark_mesh::{DVec3, Mesh};
use bodymark_spectral::eigen::{eigs_smallest, EigenOptions, EigenPairs, Spectrum};
use bodymark_spectral::LaplaceBeltrami;

/// The `k` smallest eigenpairs of the Laplace–Beltrami operator of `mesh` as it is (cotangent
/// stiffness and barycentric lumped mass, `bodymark_spectral::LaplaceBeltrami::new`), in the
/// mesh's own units; `k` is clamped to `#V − 1`.
///
/// With `strict` the solver runs with the `LaplaceBeltrami` default options (what other
/// crates compute for themselves, so the pairs can be shared with them); should that fail its
/// final residual check on a poorly shaped mesh, it is retried with the loose options below.
/// Without `strict`, descriptors need eigenvectors to a few digits only: a looser final
/// residual check (1e-3) avoids spurious failures. When the cotangent operator still fails
/// (near-degenerate triangles), the robust Laplacian of the same mesh
/// (`LaplaceBeltrami::robust`) is used instead.
///
/// # Errors
/// [`Error::Spectral`] when the eigensolver fails.
pub fn eigenpairs(mesh: &Mesh, k: usize, strict: bool) -> Result<EigenPairs> {
    let k = k.min(mesh.vertex_count().saturating_sub(1)).max(1);
    let loose = EigenOptions {
        tolerance: 1e-9,
        residual_tolerance: 1e-3,
        ..EigenOptions::default()
    };
    // The pairs are computed once and moved out, not cached in the operator and copied.
    let solve = |lb: &LaplaceBeltrami| eigs_smallest(&lb.laplacian, &lb.mass, k, &lb.options);
    let lb = LaplaceBeltrami::new(mesh);
    if strict {
        match solve(&lb) {
            Ok(pairs) => return Ok(pairs),
            Err(e) => log::info!(
                "eigenpairs with the default tolerances failed ({e}); retrying with looser ones"
            ),
        }
    }
    let lb = lb.with_options(loose);
    match solve(&lb) {
        Ok(pairs) => Ok(pairs),
        Err(e) => {
            // Near-degenerate triangles can make the cotangent operator too ill-conditioned;
            // the intrinsic Delaunay (robust) Laplacian of the same mesh is not.
            log::info!(
                "eigenpairs of the cotangent Laplacian failed ({e}); using the robust Laplacian"
            );
            let lb = LaplaceBeltrami::robust(mesh)
                .map_err(|e| Error::spectral("Laplacian of the working mesh", e))?
                .with_options(EigenOptions {
                    tolerance: 1e-10,
                    residual_tolerance: 1e-2,
                    ..loose
                });
            solve(&lb).map_err(|e| Error::spectral("eigenpairs of the working mesh", e))
        }
    }
}

/// Heat kernel signature at diffusion times `t_j = τ_j · A` (`A` the surface area), each
/// normalised by its area-weighted mean, as `ln`.
///
/// Implements Sun, Ovsjanikov & Guibas (2009), "A concise and provably informative multi-scale
/// signature based on heat diffusion", Eq. (3): $h_t(x) = \sum_i e^{-\lambda_i t}\phi_i(x)^2$,
/// with the normalisation of their §4 ("scaled HKS": divide by $\sum_i e^{-\lambda_i t}$, the
/// integral of $h_t$) times the area, so the values do not depend on the body's size.
/// Deviations from the paper: times are relative to the area instead of to $\lambda_2$.
///
/// # Returns
/// `#V × #τ` values, row-major.
pub fn hks(pairs: Spectrum<'_>, area: f64, taus: &[f64]) -> Vec<f32> {
    let n = pairs.vectors.nrows();
    let k = pairs.len();
    let mut out = vec![0.0f32; n * taus.len()];
    for (j, &tau) in taus.iter().enumerate() {
        let t = tau * area;
        let w: Vec<f64> = pairs
            .values
            .iter()
            .map(|&l| (-l.max(0.0) * t).exp())
            .collect();
        let z: f64 = w.iter().sum();
        for v in 0..n {
            let mut s = 0.0;
            for i in 0..k {
                let p = pairs.vectors[(v, i)];
                s += w[i] * p * p;
            }
            out[v * taus.len() + j] = ((s * area / z).max(1e-12)).ln() as f32;
        }
    }
    out
}

/// Wave kernel signature at `count` log-energies spread evenly over the non-zero spectrum,
/// multiplied by the area (so it does not depend on the body's size), as `ln`.
///
/// Implements Aubry, Schlickewei & Cremers (2011), "The wave kernel signature: a quantum
/// mechanical approach to shape analysis", Eq. (7)–(8): $\mathrm{WKS}(x,e) = C_e \sum_i
/// \phi_i(x)^2 e^{-(e-\log\lambda_i)^2/2\sigma^2}$ with $C_e^{-1} = \sum_i
/// e^{-(e-\log\lambda_i)^2/2\sigma^2}$ and σ equal to the energy spacing.
/// Deviations from the paper: σ is one energy step rather than seven increments of a
/// 100-step grid.
///
/// # Returns
/// `#V × count` values, row-major.
pub fn wks(pairs: Spectrum<'_>, area: f64, count: usize) -> Vec<f32> {
    let n = pairs.vectors.nrows();
    let nz: Vec<usize> = (0..pairs.len())
        .filter(|&i| {
            pairs.values[i] > 1e-9 * pairs.values.last().copied().unwrap_or(1.0).max(1e-300)
        })
        .collect();
    let mut out = vec![0.0f32; n * count];
    if nz.len() < 2 || count == 0 {
        return out;
    }
    let loge: Vec<f64> = nz.iter().map(|&i| pairs.values[i].ln()).collect();
    let (lo, hi) = (loge[0], *loge.last().expect("non-empty"));
    let step = (hi - lo) / (count as f64 + 1.0);
    let sigma = step.max(1e-6);
    for j in 0..count {
        let e = lo + step * (j as f64 + 1.0);
        let w: Vec<f64> = loge
            .iter()
            .map(|&l| (-(e - l).powi(2) / (2.0 * sigma * sigma)).exp())
            .collect();
        let z: f64 = w.iter().sum::<f64>().max(1e-300);
        for v in 0..n {
            let mut s = 0.0;
            for (wi, &i) in w.iter().zip(&nz) {
                let p = pairs.vectors[(v, i)];
                s += wi * p * p;
            }
            out[v * count + j] = ((s * area / z).max(1e-12)).ln() as f32;
        }
    }
    out
}

/// Shape thickness at every vertex: the median length of a few rays cast inwards in a 20°
/// cone around the inward normal, up to `max_length` (rays that hit nothing count as
/// `max_length`).
///
/// Implements the shape diameter function of Shapira, Shamir & Cohen-Or (2008), "Consistent
/// mesh partitioning and skeletonisation using the shape diameter function", §3.1.
/// Deviations from the paper: 5 rays and the median instead of 30 rays with outlier removal and
/// a weighted mean; rays that meet a face from its front side (a fold of the surface, not the
/// opposite wall) are ignored.
///
/// `normals` must point outwards.
pub fn thickness(mesh: &Mesh, bvh: &Bvh, normals: &[DVec3], max_length: f64) -> Vec<f64> {
    use rayon::prelude::*;
    let eps = 1e-4 * max_length;
    // A reference neighbour per vertex (the next corner of its first face) fixes the cone's
    // tangent directions intrinsically, so the result follows rigid motions exactly.
    let mut reference = vec![u32::MAX; mesh.vertex_count()];
    for t in &mesh.faces {
        for k in 0..3 {
            if reference[t[k] as usize] == u32::MAX {
                reference[t[k] as usize] = t[(k + 1) % 3];
            }
        }
    }
    (0..mesh.vertex_count())
        .into_par_iter()
        .map(|v| {
            let n = normals[v];
            if n == DVec3::ZERO {
                return max_length;
            }
            let d0 = -n;
            let r = reference[v];
            let towards = if r == u32::MAX {
                DVec3::ZERO
            } else {
                mesh.positions[r as usize] - mesh.positions[v]
            };
            let a = (towards - d0 * towards.dot(d0))
                .try_normalize()
                .unwrap_or_else(|| d0.any_orthonormal_vector());
            let b = d0.cross(a);
            let tilt = 20f64.to_radians();
            let dirs = [
                d0,
                (d0 * tilt.cos() + a * tilt.sin()),
                (d0 * tilt.cos() - a * tilt.sin()),
                (d0 * tilt.cos() + b * tilt.sin()),
                (d0 * tilt.cos() - b * tilt.sin()),
            ];
            let mut lens: Vec<f64> = dirs
                .iter()
                .filter_map(|&d| {
                    let ray = Ray {
                        origin: mesh.positions[v] + d * eps,
                        dir: d,
                        t_min: 0.0,
                        t_max: max_length,
                        skip_face: None,
                    };
                    match bvh.ray_cast_with(&ray) {
                        Some(h) if !h.front_face => Some(h.t),
                        Some(_) => None,
                        None => Some(max_length),
                    }
                })
                .collect();
            if lens.is_empty() {
                return max_length;
            }
            lens.sort_by(|x, y| x.total_cmp(y));
            lens[lens.len() / 2]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::shapes;

    #[test]
    fn sphere_signatures_are_constant_and_scale_free() {
        // On a sphere every point is alike: HKS and WKS are constant; scaling the sphere does
        // not change them.
        let m1 = shapes::icosphere(1.0, 3);
        let mut m2 = m1.clone();
        m2.scale(7.0);
        let taus = [0.01, 0.05, 0.2];
        let mut prev: Option<Vec<f32>> = None;
        for m in [&m1, &m2] {
            // 25 = complete multiplets l = 0 … 4, so the truncated kernel stays isotropic.
            let pairs = eigenpairs(m, 25, false).unwrap();
            let area = m.area();
            let h = hks(pairs.spectrum(), area, &taus);
            let w = wks(pairs.spectrum(), area, 4);
            for j in 0..3 {
                let col: Vec<f32> = (0..m.vertex_count()).map(|v| h[v * 3 + j]).collect();
                let (lo, hi) = col
                    .iter()
                    .fold((f32::MAX, f32::MIN), |a, &x| (a.0.min(x), a.1.max(x)));
                assert!(hi - lo < 0.02, "hks spread {lo} … {hi}");
                // The normalised HKS of a homogeneous shape is ln(1) = 0.
                assert!(lo.abs() < 0.02 && hi.abs() < 0.02, "{lo} {hi}");
            }
            for j in 0..4 {
                let col: Vec<f32> = (0..m.vertex_count()).map(|v| w[v * 4 + j]).collect();
                let (lo, hi) = col
                    .iter()
                    .fold((f32::MAX, f32::MIN), |a, &x| (a.0.min(x), a.1.max(x)));
                assert!(hi - lo < 0.1, "wks spread {lo} … {hi}");
            }
            if let Some(p) = &prev {
                for (a, b) in p.iter().zip(&h) {
                    assert!((a - b).abs() < 1e-3);
                }
            }
            prev = Some(h);
        }
    }

    #[test]
    fn thickness_of_a_sphere_is_its_diameter() {
        let m = shapes::icosphere(2.0, 3);
        let bvh = Bvh::new(&m);
        let t = thickness(&m, &bvh, &m.vertex_normals(), 10.0);
        for x in t {
            // Chords in a 20° cone: 4·cos(20°) … 4.
            assert!(x > 4.0 * 20f64.to_radians().cos() - 0.05 && x < 4.01, "{x}");
        }
    }
}
