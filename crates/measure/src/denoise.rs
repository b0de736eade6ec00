//! Scanner noise taken off a scan against a smooth, complete surface of the same body (the
//! body model fitted to it), so that tapes and areas measure the body rather than the noise.
//!
//! A taut tape around a noisy section rides on the outward excursions (the convex hull keeps
//! them and bridges the inward ones), and noise adds area: 1 mm of scanner noise on a
//! 12,000-vertex scan adds 2–4 mm to limb and torso girths and 1–2% to the surface area
//! (`reports/measure/`). Smoothing the scan itself shrinks it (a limb of 15 mm edges loses
//! 1–3 mm of girth to a few Taubin steps). Here only the *residual* is smoothed: every scan
//! vertex's signed distance along the reference's normal, `r_i = (p_i − f_i)·n(f_i)` with
//! `f_i` its closest reference point, is averaged over its one-ring a few times (uniform
//! weights, neighbours over the same reference only), and the vertex moves along `n(f_i)` by
//! the change. The shape the reference carries (curvature, the limbs' roundness) is kept
//! exactly; what changes is the part of the scan's deviation from it that varies from vertex
//! to vertex — the noise, and detail finer than a few edges, which the reference's
//! per-vertex offsets already follow. This is the base-plus-detail decomposition of mesh
//! editing (Botsch & Sorkine, "On linear variational surface deformation methods", IEEE TVCG
//! 2008, §2) used as a filter: a low pass on the detail layer only.
//!
//! How much is taken off is decided from the scan itself, as a Wiener filter does: the
//! detail layer `d = r − S(r)` (`S` the smoothing) of a clean scan against its fitted body has
//! a small spread of its own ([`DenoiseOptions::detail_rms_mm`]: the vertices of a remeshed
//! clean body sit on the surface while its fit passes through its faces); a scan whose detail
//! spreads more carries noise of variance `var(d) − detail²`, and the detail is kept in the
//! proportion `detail² / var(d)` (all of it on a clean scan, a few percent of it under 1 mm of
//! noise). The noise estimate is reported.
//!
//! Vertices far from the reference (a limb the fit got wrong, debris) or whose normal
//! disagrees with it are left exactly where they are and do not feed their neighbours.

use bodymark_mesh::bvh::Bvh;
use bodymark_mesh::topology::vertex_neighbours;
use bodymark_mesh::{DVec3, Mesh};

/// Options of [`denoise_against`].
#[derive(Debug, Clone, Copy)]
pub struct DenoiseOptions {
    /// One-ring averaging steps of the residual.
    pub iterations: usize,
    /// A vertex farther than this (mm) from the reference is not moved.
    pub max_residual_mm: f64,
    /// A vertex whose normal makes more than this angle (degrees) with the reference's is
    /// not moved.
    pub max_normal_angle_deg: f64,
    /// Spread (mm; 1.4826 × the median absolute value) of the detail layer of a scan without
    /// noise: below it nothing is taken off, above it the excess is taken as noise.
    pub detail_rms_mm: f64,
}

impl Default for DenoiseOptions {
    fn default() -> Self {
        DenoiseOptions {
            iterations: 3,
            max_residual_mm: 10.0,
            max_normal_angle_deg: 60.0,
            detail_rms_mm: 0.3,
        }
    }
}

/// What [`denoise_against`] returns.
#[derive(Debug, Clone)]
pub struct Denoised {
    /// The scan with its vertices moved (same vertices, faces and order).
    pub mesh: Mesh,
    /// Vertices moved (the others are far from the reference or face another way).
    pub moved: usize,
    /// Root mean square of the moves, mm.
    pub rms_move_mm: f64,
    /// Root mean square of the residual to the reference before and after, mm (moved
    /// vertices only).
    pub rms_residual_mm: (f64, f64),
    /// Spread of the detail layer (mm; 1.4826 × its median absolute value) before the filter.
    pub detail_rms_mm: f64,
    /// The noise that spread implies (mm, root mean square; 0 on a clean scan).
    pub noise_mm: f64,
    /// Share of the detail layer kept (1 on a clean scan).
    pub detail_kept: f64,
}

/// `scan` with the vertex-to-vertex variation of its residual to `reference` smoothed (see
/// the module documentation); both in the same coordinates, `mm_per_unit` millimetres per
/// unit.
pub fn denoise_against(
    scan: &Mesh,
    reference: &Mesh,
    mm_per_unit: f64,
    opts: &DenoiseOptions,
) -> Denoised {
    let n = scan.positions.len();
    let mut mesh = scan.clone();
    if n == 0 || reference.faces.is_empty() || opts.iterations == 0 {
        return Denoised {
            mesh,
            moved: 0,
            rms_move_mm: 0.0,
            rms_residual_mm: (0.0, 0.0),
            detail_rms_mm: 0.0,
            noise_mm: 0.0,
            detail_kept: 1.0,
        };
    }
    let bvh = Bvh::new(reference);
    let ref_normals = reference.vertex_normals();
    let scan_normals = scan.vertex_normals();
    let hits = bvh.closest_points(&scan.positions);
    let max_d = opts.max_residual_mm / mm_per_unit;
    let min_cos = opts.max_normal_angle_deg.to_radians().cos();
    // (normal at the foot point, residual) of the vertices that follow the reference
    let mut normal = vec![DVec3::ZERO; n];
    let mut resid = vec![0.0; n];
    let mut valid = vec![false; n];
    for (i, h) in hits.iter().enumerate() {
        if h.distance.is_nan() || h.distance > max_d {
            continue;
        }
        let f = reference.faces[h.point.face as usize];
        let nf = (0..3)
            .map(|k| ref_normals[f[k] as usize] * h.point.bary[k])
            .fold(DVec3::ZERO, |a, b| a + b)
            .normalize_or_zero();
        if nf == DVec3::ZERO || scan_normals[i].dot(nf) < min_cos {
            continue;
        }
        normal[i] = nf;
        resid[i] = (scan.positions[i] - h.position).dot(nf);
        valid[i] = true;
    }
    let nb = vertex_neighbours(&scan.faces, n);
    let mut smooth = resid.clone();
    for _ in 0..opts.iterations {
        let prev = smooth.clone();
        for i in 0..n {
            if !valid[i] {
                continue;
            }
            let (mut s, mut c) = (prev[i], 1.0);
            for &j in &nb[i] {
                let j = j as usize;
                if valid[j] {
                    s += prev[j];
                    c += 1.0;
                }
            }
            smooth[i] = s / c;
        }
    }
    // the Wiener share of the detail layer to keep
    // robust spread (1.4826 × the median absolute value, a standard deviation for normal
    // noise): a misfitted limb makes a few vertices' detail large, noise makes all of them
    let mut abs_detail: Vec<f64> = (0..n)
        .filter(|&i| valid[i])
        .map(|i| ((resid[i] - smooth[i]) * mm_per_unit).abs())
        .collect();
    let detail_var = if abs_detail.is_empty() {
        0.0
    } else {
        let mid = abs_detail.len() / 2;
        let (_, m, _) = abs_detail.select_nth_unstable_by(mid, f64::total_cmp);
        (1.4826 * *m).powi(2)
    };
    let prior = opts.detail_rms_mm.powi(2);
    let kept = if detail_var > prior {
        prior / detail_var
    } else {
        1.0
    };
    let (mut moved, mut sum_move, mut sum_before, mut sum_after) = (0usize, 0.0, 0.0, 0.0);
    for i in 0..n {
        if !valid[i] || kept >= 1.0 {
            continue;
        }
        let target = smooth[i] + kept * (resid[i] - smooth[i]);
        let delta = target - resid[i];
        mesh.positions[i] += normal[i] * delta;
        moved += 1;
        sum_move += (delta * mm_per_unit).powi(2);
        sum_before += (resid[i] * mm_per_unit).powi(2);
        sum_after += (target * mm_per_unit).powi(2);
    }
    let rms = |s: f64| {
        if moved > 0 {
            (s / moved as f64).sqrt()
        } else {
            0.0
        }
    };
    Denoised {
        mesh,
        moved,
        rms_move_mm: rms(sum_move),
        rms_residual_mm: (rms(sum_before), rms(sum_after)),
        detail_rms_mm: detail_var.sqrt(),
        noise_mm: (detail_var - prior).max(0.0).sqrt(),
        detail_kept: kept,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::shapes;

    /// A deterministic pseudo-random number in [-1, 1] for vertex `i`.
    fn noise(i: usize) -> f64 {
        let x = (i as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        let x = (x ^ (x >> 31)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        ((x >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    #[test]
    fn radial_noise_on_a_sphere_is_taken_off_without_shrinking_it() {
        let r = 100.0;
        let clean = shapes::icosphere(r, 4);
        let mut noisy = clean.clone();
        for (i, p) in noisy.positions.iter_mut().enumerate() {
            *p *= 1.0 + 1.5 * noise(i) / r;
        }
        // the reference: a coarser sphere of the same radius (another triangulation)
        let reference = shapes::icosphere(r, 3);
        let d = denoise_against(&noisy, &reference, 1.0, &DenoiseOptions::default());
        assert_eq!(d.moved, noisy.positions.len());
        let rms = |m: &Mesh| {
            (m.positions
                .iter()
                .map(|p| (p.length() - r).powi(2))
                .sum::<f64>()
                / m.positions.len() as f64)
                .sqrt()
        };
        let mean_r = |m: &Mesh| {
            m.positions.iter().map(|p| p.length()).sum::<f64>() / m.positions.len() as f64
        };
        let (before, after) = (rms(&noisy), rms(&d.mesh));
        assert!(after < 0.5 * before, "radial rms {before} -> {after}");
        // no shrinkage beyond the reference's own chord sag (about r·(1 − cos) of its edges)
        assert!((mean_r(&d.mesh) - r).abs() < 0.5, "{}", mean_r(&d.mesh));
        // the vertices move along the normal only
        for (a, b) in noisy.positions.iter().zip(&d.mesh.positions) {
            let t = (*b - *a).reject_from(a.normalize()).length();
            assert!(t < 0.05, "tangential move {t}");
        }
    }

    #[test]
    fn vertices_far_from_the_reference_stay_put() {
        let mut far = shapes::icosphere(100.0, 3);
        for (i, p) in far.positions.iter_mut().enumerate() {
            *p *= 1.0 + 1.5 * noise(i) / 100.0;
        }
        let reference = shapes::icosphere(60.0, 3);
        let d = denoise_against(&far, &reference, 1.0, &DenoiseOptions::default());
        assert_eq!(d.moved, 0);
        assert_eq!(d.mesh.positions, far.positions);
    }

    #[test]
    fn a_clean_scan_is_left_alone_and_units_are_honoured() {
        // 1 mm off its reference everywhere, without noise: the detail layer is flat
        let reference = shapes::icosphere(0.1, 3);
        let near = shapes::icosphere(0.101, 4);
        let d = denoise_against(&near, &reference, 1000.0, &DenoiseOptions::default());
        assert_eq!(d.moved, 0);
        assert_eq!(d.detail_kept, 1.0);
        assert_eq!(d.noise_mm, 0.0);
        assert_eq!(d.mesh.positions, near.positions);
        // in metres, 1.5 mm of noise (0.0015 units) is seen as about that much
        let mut noisy = near.clone();
        for (i, p) in noisy.positions.iter_mut().enumerate() {
            *p *= 1.0 + 0.0015 * noise(i) / 0.101;
        }
        let d = denoise_against(&noisy, &reference, 1000.0, &DenoiseOptions::default());
        assert_eq!(d.moved, noisy.positions.len());
        assert!(d.detail_kept < 0.2, "{}", d.detail_kept);
        // uniform noise in [-1.5, 1.5] mm has an rms of 0.87 mm; the detail layer sees most of it
        assert!(d.noise_mm > 0.5 && d.noise_mm < 1.0, "{}", d.noise_mm);
    }
}
