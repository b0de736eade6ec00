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
//! weights, over the neighbours that follow the reference too), and the vertex moves along `n(f_i)` by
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
//! proportion `detail² / var(d)` (all of it on most clean scans, 5–11% of it under 1 mm of
//! noise on 12,000-vertex scans). The noise estimate is reported.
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
    /// noise whose mean edge is [`DenoiseOptions::detail_edge_mm`]: below it nothing is taken
    /// off, above it the excess is taken as noise. A coarser scan's facets cut deeper chords
    /// under the curved body (the sag grows with the square of the edge), so the allowance
    /// grows with `(edge / detail_edge_mm)²`; a finer scan keeps this one.
    pub detail_rms_mm: f64,
    /// The mean edge (mm) at which [`DenoiseOptions::detail_rms_mm`] was measured.
    pub detail_edge_mm: f64,
}

impl Default for DenoiseOptions {
    fn default() -> Self {
        DenoiseOptions {
            iterations: 3,
            max_residual_mm: 10.0,
            max_normal_angle_deg: 60.0,
            detail_rms_mm: 0.3,
            detail_edge_mm: 13.0,
        }
    }
}

/// What [`denoise_against`] returns.
#[derive(Debug, Clone)]
pub struct Denoised {
    /// The scan with its vertices moved (same vertices, faces and order).
    pub mesh: Mesh,
    /// Vertices that follow the reference (within reach, facing its way, with at least one
    /// such neighbour): the ones the filter reads and may move.
    pub usable: usize,
    /// Vertices moved (none when the detail's spread is within a clean scan's).
    pub moved: usize,
    /// Root mean square of the moves, mm (over the usable vertices).
    pub rms_move_mm: f64,
    /// Root mean square of the residual to the reference before and after, mm (over the
    /// usable vertices; "after" measured along the same normals).
    pub rms_residual_mm: (f64, f64),
    /// Spread of the detail layer (mm; 1.4826 × its median absolute value) before the filter.
    pub detail_rms_mm: f64,
    /// The spread beyond [`DenoiseOptions::detail_rms_mm`] (mm), taken as noise: usually 0 on
    /// a clean scan (a misfitted part of the body adds to it). It is the noise left in the
    /// detail layer, which three one-ring passes keep most of (about 0.87 of its variance on a
    /// regular mesh), so it reads slightly below the scanner's.
    pub noise_mm: f64,
    /// Share of the detail layer kept (1: nothing moved).
    pub detail_kept: f64,
    /// The spread allowed to a clean scan of this one's mean edge (mm).
    pub allowed_mm: f64,
    /// The scan's mean edge length (mm).
    pub mean_edge_mm: f64,
}

/// `scan` with the vertex-to-vertex variation of its residual to `reference` smoothed (see
/// the module documentation); both in the same coordinates, `mm_per_unit` millimetres per
/// unit. Either winding of the scan is fine (its normals are compared with the reference's
/// after the majority sign); non-finite vertices are left alone.
pub fn denoise_against(
    scan: &Mesh,
    reference: &Mesh,
    mm_per_unit: f64,
    opts: &DenoiseOptions,
) -> Denoised {
    let n = scan.positions.len();
    let mut mesh = scan.clone();
    let mut out = Denoised {
        mesh: Mesh::default(),
        usable: 0,
        moved: 0,
        rms_move_mm: 0.0,
        rms_residual_mm: (0.0, 0.0),
        detail_rms_mm: 0.0,
        noise_mm: 0.0,
        detail_kept: 1.0,
        allowed_mm: opts.detail_rms_mm,
        mean_edge_mm: 0.0,
    };
    if n == 0
        || reference.faces.is_empty()
        || opts.iterations == 0
        || mm_per_unit.is_nan()
        || mm_per_unit <= 0.0
    {
        out.mesh = mesh;
        return out;
    }
    let bvh = Bvh::new(reference);
    let ref_normals = reference.vertex_normals();
    let scan_normals = scan.vertex_normals();
    let max_d = opts.max_residual_mm / mm_per_unit;
    let min_cos = opts.max_normal_angle_deg.to_radians().cos();
    // (foot point, normal there, cosine with the scan's normal) of every vertex within reach
    let feet: Vec<Option<(DVec3, DVec3, f64)>> = (0..n)
        .map(|i| {
            let p = scan.positions[i];
            if !p.is_finite() {
                return None;
            }
            let h = bvh.closest_point_within(p, max_d)?;
            let f = reference.faces[h.point.face as usize];
            let nf = (0..3)
                .map(|k| ref_normals[f[k] as usize] * h.point.bary[k])
                .fold(DVec3::ZERO, |a, b| a + b)
                .try_normalize()?;
            Some((h.position, nf, scan_normals[i].dot(nf)))
        })
        .collect();
    // the scan's winding relative to the reference's, by majority (an inward-wound scan
    // faces the other way everywhere)
    let agree = feet.iter().flatten().filter(|x| x.2 > 0.0).count();
    let disagree = feet.iter().flatten().filter(|x| x.2 < 0.0).count();
    let sign = if disagree > agree { -1.0 } else { 1.0 };
    let mut normal = vec![DVec3::ZERO; n];
    let mut resid = vec![0.0; n];
    let mut valid = vec![false; n];
    for (i, foot) in feet.iter().enumerate() {
        if let Some((q, nf, c)) = *foot {
            if sign * c >= min_cos {
                normal[i] = nf;
                resid[i] = (scan.positions[i] - q).dot(nf);
                valid[i] = true;
            }
        }
    }
    let nb = vertex_neighbours(&scan.faces, n);
    // a vertex without a usable neighbour has no detail to tell from its residual
    let usable: Vec<bool> = (0..n)
        .map(|i| valid[i] && nb[i].iter().any(|&j| valid[j as usize]))
        .collect();
    let mut smooth = resid.clone();
    for _ in 0..opts.iterations {
        let prev = smooth.clone();
        for i in 0..n {
            if !usable[i] {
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
    let idx: Vec<usize> = (0..n).filter(|&i| usable[i]).collect();
    out.usable = idx.len();
    if idx.is_empty() {
        out.mesh = mesh;
        return out;
    }
    // the Wiener share of the detail layer to keep, from its robust spread (1.4826 × the
    // median absolute value, a standard deviation for normal noise): a misfitted limb makes a
    // few vertices' detail large, noise makes all of them
    let mut abs_detail: Vec<f64> = idx
        .iter()
        .map(|&i| ((resid[i] - smooth[i]) * mm_per_unit).abs())
        .collect();
    let mid = abs_detail.len() / 2;
    let (_, m, _) = abs_detail.select_nth_unstable_by(mid, f64::total_cmp);
    let detail_var = (1.4826 * *m).powi(2);
    let edge = scan.mean_edge_length() * mm_per_unit;
    out.mean_edge_mm = if edge.is_finite() { edge } else { 0.0 };
    let coarse = if opts.detail_edge_mm > 0.0 {
        (out.mean_edge_mm / opts.detail_edge_mm).powi(2).max(1.0)
    } else {
        1.0
    };
    out.allowed_mm = opts.detail_rms_mm * coarse;
    let prior = out.allowed_mm.powi(2);
    let kept = if detail_var > prior {
        prior / detail_var
    } else {
        1.0
    };
    let (mut sum_move, mut sum_before, mut sum_after) = (0.0, 0.0, 0.0);
    for &i in &idx {
        let target = if kept < 1.0 {
            smooth[i] + kept * (resid[i] - smooth[i])
        } else {
            resid[i]
        };
        let delta = target - resid[i];
        if kept < 1.0 {
            mesh.positions[i] += normal[i] * delta;
            out.moved += 1;
        }
        sum_move += (delta * mm_per_unit).powi(2);
        sum_before += (resid[i] * mm_per_unit).powi(2);
        sum_after += (target * mm_per_unit).powi(2);
    }
    let rms = |s: f64| (s / idx.len() as f64).sqrt();
    out.mesh = mesh;
    out.rms_move_mm = rms(sum_move);
    out.rms_residual_mm = (rms(sum_before), rms(sum_after));
    out.detail_rms_mm = detail_var.sqrt();
    out.noise_mm = (detail_var - prior).max(0.0).sqrt();
    out.detail_kept = kept;
    out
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
        // no shrinkage: the mean radius stays (three plain Laplacian passes of the positions
        // would take about 0.65 mm off it)
        let (rb, ra) = (mean_r(&noisy), mean_r(&d.mesh));
        assert!((ra - rb).abs() < 0.1, "mean radius {rb} -> {ra}");
        // the vertices move along the normal only
        for (a, b) in noisy.positions.iter().zip(&d.mesh.positions) {
            let t = (*b - *a).reject_from(a.normalize()).length();
            assert!(t < 0.05, "tangential move {t}");
        }
    }

    #[test]
    fn the_share_of_detail_kept_follows_the_prior_and_the_winding_does_not_matter() {
        let r = 100.0;
        let mut noisy = shapes::icosphere(r, 4);
        for (i, p) in noisy.positions.iter_mut().enumerate() {
            *p *= 1.0 + 1.5 * noise(i) / r;
        }
        let reference = shapes::icosphere(r, 3);
        let with = |prior: f64| DenoiseOptions {
            detail_rms_mm: prior,
            ..Default::default()
        };
        let all = denoise_against(&noisy, &reference, 1.0, &with(0.0));
        assert_eq!(all.detail_kept, 0.0);
        let spread = all.detail_rms_mm;
        assert!(spread > 0.5, "{spread}");
        // a prior below the spread keeps prior² / spread² of the detail: the moves are the
        // full filter's times the share taken
        let p = 0.6 * spread;
        let part = denoise_against(&noisy, &reference, 1.0, &with(p));
        let kept = (p / spread).powi(2);
        assert!((part.detail_kept - kept).abs() < 1e-9);
        let ratio = part.rms_move_mm / all.rms_move_mm;
        assert!(
            (ratio - (1.0 - kept)).abs() < 1e-6,
            "{ratio} vs {}",
            1.0 - kept
        );
        assert!((part.noise_mm - (spread * spread - p * p).sqrt()).abs() < 1e-9);
        // a prior above it keeps everything, though the statistics are still reported
        let none = denoise_against(&noisy, &reference, 1.0, &with(2.0 * spread));
        assert_eq!((none.moved, none.detail_kept), (0, 1.0));
        assert_eq!(none.usable, noisy.positions.len());
        assert!((none.rms_residual_mm.0 - all.rms_residual_mm.0).abs() < 1e-12);
        assert_eq!(none.mesh.positions, noisy.positions);
        // an inward-wound scan is filtered the same way
        let mut inward = noisy.clone();
        for f in &mut inward.faces {
            f.swap(1, 2);
        }
        let d = denoise_against(&inward, &reference, 1.0, &DenoiseOptions::default());
        let e = denoise_against(&noisy, &reference, 1.0, &DenoiseOptions::default());
        assert_eq!(d.moved, e.moved);
        for (a, b) in d.mesh.positions.iter().zip(&e.mesh.positions) {
            assert!((*a - *b).length() < 1e-9);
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
        assert_eq!((d.moved, d.usable), (0, 0));
        assert_eq!(d.mesh.positions, far.positions);
        // the 10 mm reach in metres: a noisy sphere 12 mm outside its reference is left
        // alone, 8 mm outside it is filtered
        for (gap_mm, moves) in [(12.0, false), (8.0, true)] {
            let mut scan = shapes::icosphere(0.1 + gap_mm / 1000.0, 3);
            for (i, p) in scan.positions.iter_mut().enumerate() {
                *p *= 1.0 + 0.0015 * noise(i) / p.length();
            }
            let reference = shapes::icosphere(0.1, 3);
            let d = denoise_against(&scan, &reference, 1000.0, &DenoiseOptions::default());
            assert_eq!(d.moved > 0, moves, "{gap_mm} mm: {} moved", d.moved);
        }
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
