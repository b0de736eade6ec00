//! From points to a surface: thinning, outlier removal, normals, the implicit moving-least-
//! squares surface ([`crate::implicit`]) and trimming of the surface far from the points.

use crate::implicit::{contour, ImplicitSettings};
use crate::knn::{median_spacing, PointIndex};
use crate::normals::{estimate_normals, orient_normals};
use crate::thin::{statistical_inliers, voxel_average};
use crate::{Error, Result};
use bodymark_mesh::{Aabb, DVec3, Mesh};
use std::time::Instant;

/// How a cloud becomes a surface.
#[derive(Debug, Clone)]
pub struct ReconstructOptions {
    /// The most points the reconstruction works on; a larger cloud is averaged on a voxel
    /// grid down to about this many (which also averages the noise away).
    pub max_points: usize,
    /// Neighbours per point for the outlier filter and the normals.
    pub neighbours: usize,
    /// Outlier threshold in standard deviations of the mean neighbour distance; `None` keeps
    /// every point.
    pub outlier_sigma: Option<f64>,
    /// The contouring grid's cell side in the cloud's units; `None` chooses the side that
    /// leaves about `target_vertices` vertices, and at least the thinned cloud's spacing.
    pub cell: Option<f64>,
    /// The surface's size when `cell` is `None` (150,000: a 7 mm grid on an adult, 0.7 mm
    /// mean distance to the true surface from points with 1 mm of noise).
    pub target_vertices: usize,
    /// The IMLS weights' radius in spacings (larger smooths more noise and bridges wider
    /// gaps).
    pub radius: f64,
    /// Faces whose centre is farther than this many spacings from every point are removed
    /// (the reconstruction's guesses over parts the scan did not see); `None` keeps the
    /// closed surface.
    pub trim: Option<f64>,
    /// Close the holes the points leave (between fingers, under the feet, where the scanner
    /// saw nothing) with a smooth fill, so that the surface is closed.
    pub fill_holes: bool,
    /// Use the file's normals when it has them (oriented as given); `false` estimates them.
    pub use_given_normals: bool,
}

impl Default for ReconstructOptions {
    fn default() -> Self {
        Self {
            max_points: 60_000,
            neighbours: 16,
            outlier_sigma: Some(3.0),
            cell: None,
            target_vertices: 150_000,
            radius: 2.0,
            trim: None,
            fill_holes: true,
            use_given_normals: true,
        }
    }
}

/// Where the normals of the reconstruction came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NormalSource {
    /// The file's normals.
    Given,
    /// Estimated from the points and oriented ([`crate::normals`]).
    Estimated,
}

/// What the reconstruction did, for `info` and the outputs' provenance.
#[derive(Debug, Clone)]
pub struct CloudReport {
    /// Points read.
    pub input_points: usize,
    /// Points after thinning (equal to the input when it was small enough).
    pub thinned_points: usize,
    /// The voxel side of the thinning, in the cloud's units (0 when not thinned).
    pub voxel: f64,
    /// Points dropped as outliers (after thinning).
    pub outliers: usize,
    /// The median spacing of the points reconstructed from.
    pub spacing: f64,
    /// Where the normals came from.
    pub normals: NormalSource,
    /// Normals flipped to make them consistent (estimated normals only).
    pub flipped_normals: usize,
    /// The contouring grid's cell side, in the cloud's units.
    pub cell: f64,
    /// Faces removed by trimming.
    pub trimmed_faces: usize,
    /// Holes closed, and the area of the fill (cloud units²).
    pub filled_holes: (usize, f64),
    /// Seconds per stage.
    pub seconds: Vec<(&'static str, f64)>,
}

/// A reconstructed surface and how it was made.
pub struct Reconstruction {
    /// The surface (vertices and triangles, no attributes).
    pub mesh: Mesh,
    /// What was done.
    pub report: CloudReport,
}

/// The voxel side that leaves about `target` occupied voxels: the occupied count of a
/// surface grows like the inverse square of the side, corrected over a few passes.
fn voxel_for(points: &[DVec3], target: usize, bounds: &Aabb) -> f64 {
    let mut v = bounds.diagonal() / 400.0;
    for _ in 0..4 {
        let mut set = std::collections::HashSet::with_capacity(target * 2);
        for p in points {
            set.insert([
                (p.x / v).floor() as i64,
                (p.y / v).floor() as i64,
                (p.z / v).floor() as i64,
            ]);
        }
        let ratio = set.len() as f64 / target as f64;
        if (0.85..=1.0).contains(&ratio) {
            break;
        }
        // A little above the square-law guess, so the count lands just under the target.
        v *= ratio.sqrt() * 1.02;
    }
    v
}

/// Reconstruct a surface from `points` (with `normals`, when the file has them).
///
/// # Errors
/// [`Error::Input`] for fewer than 100 points, non-finite values, a flat or empty extent, or
/// normals of the wrong count; [`Error::Reconstruction`] when no surface comes out.
pub fn reconstruct(
    points: &[DVec3],
    normals: Option<&[DVec3]>,
    opts: &ReconstructOptions,
) -> Result<Reconstruction> {
    let mut seconds = Vec::new();
    let mut clock = Instant::now();
    let mut lap = |name: &'static str, seconds: &mut Vec<(&'static str, f64)>| {
        seconds.push((name, clock.elapsed().as_secs_f64()));
        clock = Instant::now();
    };
    if points.len() < 100 {
        return Err(Error::Input(format!(
            "{} points are too few to reconstruct a surface from (at least 100)",
            points.len()
        )));
    }
    if let Some(i) = points.iter().position(|p| !p.is_finite()) {
        return Err(Error::Input(format!(
            "point {i} is not finite: {:?}",
            points[i].to_array()
        )));
    }
    if let Some(n) = normals {
        if n.len() != points.len() {
            return Err(Error::Input(format!(
                "{} normals for {} points",
                n.len(),
                points.len()
            )));
        }
    }
    let normals = normals.filter(|n| {
        opts.use_given_normals && n.iter().all(|v| v.is_finite() && v.length_squared() > 0.0)
    });
    let bounds = Aabb::from_points(points).expect("non-empty");
    let extent = bounds.max - bounds.min;
    if extent.min_element() <= 0.0 {
        return Err(Error::Input(format!(
            "the points span a flat box ({:.4} × {:.4} × {:.4}); a surface needs three dimensions",
            extent.x, extent.y, extent.z
        )));
    }
    let bad = if opts.max_points < 100 {
        Some(format!(
            "max_points must be at least 100 (got {})",
            opts.max_points
        ))
    } else if opts.target_vertices < 1000 {
        Some(format!(
            "target_vertices must be at least 1,000 (got {})",
            opts.target_vertices
        ))
    } else if opts.neighbours < 3 {
        Some(format!(
            "neighbours must be at least 3 (got {})",
            opts.neighbours
        ))
    } else if opts.radius.is_nan() || opts.radius <= 0.0 {
        Some(format!("radius must be positive (got {})", opts.radius))
    } else if opts.cell.is_some_and(|c| c.is_nan() || c <= 0.0) {
        Some(format!("cell must be positive (got {:?})", opts.cell))
    } else {
        None
    };
    if let Some(m) = bad {
        return Err(Error::Input(m));
    }

    // Thin.
    let (mut pts, mut nrm, voxel) = if points.len() > opts.max_points {
        let v = voxel_for(points, opts.max_points, &bounds);
        let t = voxel_average(points, normals, v);
        (t.points, t.normals, v)
    } else {
        (points.to_vec(), normals.map(<[DVec3]>::to_vec), 0.0)
    };
    let thinned_points = pts.len();
    lap("thin", &mut seconds);

    // Outliers.
    let k = opts.neighbours;
    let mut index = PointIndex::new(&pts)?;
    let mut nbrs = index.neighbourhoods(&pts, k);
    let mut outliers = 0;
    if let Some(sigma) = opts.outlier_sigma {
        let keep = statistical_inliers(&nbrs, sigma);
        outliers = keep.iter().filter(|&&k| !k).count();
        if outliers > 0 {
            let mut it = keep.iter();
            pts.retain(|_| *it.next().expect("one flag per point"));
            if let Some(n) = nrm.as_mut() {
                let mut it = keep.iter();
                n.retain(|_| *it.next().expect("one flag per point"));
            }
            if pts.len() < 100 {
                return Err(Error::Input(format!(
                    "only {} points are left after removing {outliers} outliers",
                    pts.len()
                )));
            }
            index = PointIndex::new(&pts)?;
            nbrs = index.neighbourhoods(&pts, k);
        }
    }
    let spacing = median_spacing(&pts, &index);
    lap("outliers", &mut seconds);

    // Normals.
    let (source, flipped, nrm) = match nrm {
        Some(n) => (
            NormalSource::Given,
            0,
            n.iter().map(|v| v.normalize_or(DVec3::Z)).collect(),
        ),
        None => {
            let mut n = estimate_normals(&pts, &nbrs);
            let flips = orient_normals(&pts, &mut n, &nbrs);
            (NormalSource::Estimated, flips, n)
        }
    };
    lap("normals", &mut seconds);

    // The implicit surface.
    // Marching tetrahedra leave about 10 n s² / cell² vertices on a surface sampled by n
    // points at spacing s (measured on synthetic bodies).
    let cell = opts
        .cell
        .unwrap_or_else(|| {
            spacing
                * (10.0 * pts.len() as f64 / opts.target_vertices as f64)
                    .sqrt()
                    .max(1.0)
        })
        .max(inlier_extent(&pts) * 1e-4);
    let settings = ImplicitSettings {
        cell,
        radius: opts.radius * spacing.max(cell),
        band: (3.0 * cell).max(opts.radius * 1.5 * spacing),
        neighbours: 2 * k,
    };
    let c = contour(&pts, &nrm, &index, &settings);
    lap("implicit", &mut seconds);
    let (positions, faces) = (c.positions, c.faces);
    if faces.is_empty() {
        return Err(Error::Reconstruction(
            "the implicit surface has no zero crossing near the points (are the normals consistent?)".into(),
        ));
    }

    // Trim.
    let full = Mesh {
        positions,
        faces,
        ..Default::default()
    };
    let limit = opts.trim.map(|t| t * spacing.max(cell));
    let (mesh, _) = full.submesh(|f| {
        limit.is_none_or(|limit| {
            let [a, b, c] = full.triangle(f);
            index.nearest((a + b + c) / 3.0).1 <= limit
        })
    });
    let trimmed = full.faces.len() - mesh.faces.len();
    if mesh.faces.is_empty() {
        return Err(Error::Reconstruction("trimming left no surface".into()));
    }
    // Where the sampled region pinches (two cubes sharing only an edge), the contour can meet
    // itself at a vertex: split such vertices, and drop specks of surface.
    let repair = bodymark_mesh::repair::RepairOptions {
        merge_tolerance: 0.0,
        relocate_spikes: false,
        ..Default::default()
    };
    let (mut mesh, _) = bodymark_mesh::repair::repair(mesh, &repair)
        .map_err(|e| Error::Reconstruction(format!("cleaning the contour: {e}")))?;
    relax_tangential(&mut mesh, 4);
    let filled = if opts.fill_holes {
        let f = bodymark_mesh::holes::fill_holes_fair(&mut mesh, 50);
        (f.filled.holes, f.area)
    } else {
        (0, 0.0)
    };
    lap("extract", &mut seconds);
    Ok(Reconstruction {
        mesh,
        report: CloudReport {
            input_points: points.len(),
            thinned_points,
            voxel,
            outliers,
            spacing,
            normals: source,
            flipped_normals: flipped,
            cell,
            trimmed_faces: trimmed,
            filled_holes: filled,
            seconds,
        },
    })
}

/// Even out the triangles of a contoured surface: `iterations` steps of tangential Laplacian
/// smoothing (each vertex moves to the mean of its neighbours, minus the move's component
/// along its normal; Ohtake, Belyaev & Pasko 2003, "Dynamic mesh optimization", §2), which
/// removes the slivers marching tetrahedra leave near grid nodes without moving the surface.
/// Boundary vertices are held.
pub fn relax_tangential(mesh: &mut Mesh, iterations: usize) {
    let n = mesh.vertex_count();
    let mut nbrs: Vec<Vec<u32>> = vec![Vec::new(); n];
    for f in &mesh.faces {
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            nbrs[a as usize].push(b);
            nbrs[b as usize].push(a);
        }
    }
    for l in &mut nbrs {
        l.sort_unstable();
        l.dedup();
    }
    // Rim vertices stay where they are (an open rim would shrink every step).
    let mut rim = vec![false; n];
    for lp in bodymark_mesh::holes::boundary_loops(mesh) {
        for v in lp {
            rim[v as usize] = true;
        }
    }
    for _ in 0..iterations {
        let normals = mesh.vertex_normals();
        let pos = &mesh.positions;
        let next: Vec<DVec3> = (0..n)
            .map(|v| {
                let l = &nbrs[v];
                if l.is_empty() || rim[v] {
                    return pos[v];
                }
                let mean = l.iter().map(|&u| pos[u as usize]).sum::<DVec3>() / l.len() as f64;
                let d = mean - pos[v];
                let nv = normals[v];
                pos[v] + d - nv * d.dot(nv)
            })
            .collect();
        mesh.positions = next;
    }
}

/// The largest side of the box of `points` (after outliers are dropped, so that one far
/// return does not coarsen the grid).
fn inlier_extent(points: &[DVec3]) -> f64 {
    Aabb::from_points(points).map_or(0.0, |b| b.extent().max_element())
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::sample::sample_surface;

    /// Distance from `p` to the torus of radii `r` (tube centre) and `a` (tube) about z.
    fn torus_distance(p: DVec3, r: f64, a: f64) -> f64 {
        let q = (p.x * p.x + p.y * p.y).sqrt() - r;
        (q * q + p.z * p.z).sqrt() - a
    }

    /// Every vertex of `m` within `tolerance` of the torus, and its enclosed volume within the
    /// share `volume_share` of the torus's 2π²Ra².
    fn assert_on_torus(m: &Mesh, r: f64, a: f64, tolerance: f64, volume_share: f64) {
        let worst = m
            .positions
            .iter()
            .map(|&p| torus_distance(p, r, a).abs())
            .fold(0.0, f64::max);
        assert!(worst < tolerance, "worst {worst} vs {tolerance}");
        let exact = 2.0 * std::f64::consts::PI.powi(2) * r * a * a;
        let v = m.signed_volume();
        assert!(
            (v - exact).abs() / exact < volume_share,
            "volume {v} vs {exact}"
        );
    }

    #[test]
    fn a_noisy_torus_cloud_becomes_a_closed_torus() {
        let (r, a) = (1.0, 0.3);
        let torus = bodymark_mesh::shapes::torus(r, a, 96, 48);
        let s = sample_surface(&torus, 40_000, 3);
        // Deterministic noise of ±0.2% of the size along the normal.
        let pts: Vec<DVec3> = s
            .iter()
            .enumerate()
            .map(|(i, p)| p.position + p.normal * 0.002 * (((i * 7919) % 13) as f64 / 6.0 - 1.0))
            .collect();
        for normals in [None, Some(s.iter().map(|p| p.normal).collect::<Vec<_>>())] {
            let r0 = reconstruct(&pts, normals.as_deref(), &ReconstructOptions::default()).unwrap();
            let m = &r0.mesh;
            // Closed, one piece, genus one: χ = V − E + F = 0.
            assert!(bodymark_mesh::holes::boundary_loops(m).is_empty());
            let edges = m.face_count() * 3 / 2;
            let chi = m.vertex_count() as i64 - edges as i64 + m.face_count() as i64;
            assert_eq!(chi, 0, "Euler characteristic");
            // On the torus, outward, with its volume.
            assert_on_torus(m, r, a, 0.3 * r0.report.cell, 0.02);
            assert_eq!(r0.report.normals == NormalSource::Given, normals.is_some());
        }
    }

    #[test]
    fn scattered_outliers_do_not_change_the_surface() {
        let (r, a) = (1.0, 0.3);
        let torus = bodymark_mesh::shapes::torus(r, a, 96, 48);
        let s = sample_surface(&torus, 30_000, 4);
        let mut pts: Vec<DVec3> = s.iter().map(|p| p.position).collect();
        // 1% of the points scattered through the box around the torus, away from it.
        let mut k = 0u64;
        while pts.len() < 30_300 {
            k += 1;
            let h = |m: u64| ((k.wrapping_mul(m) >> 7) % 10_000) as f64 / 10_000.0;
            let p = DVec3::new(
                3.0 * h(2_654_435_761) - 1.5,
                3.0 * h(40_503) - 1.5,
                1.5 * h(97_787) - 0.75,
            );
            if torus_distance(p, r, a).abs() > 0.15 {
                pts.push(p);
            }
        }
        let rec = reconstruct(&pts, None, &ReconstructOptions::default()).unwrap();
        assert!(
            rec.report.outliers >= 250,
            "{} outliers removed",
            rec.report.outliers
        );
        assert_on_torus(&rec.mesh, r, a, 0.5 * rec.report.cell, 0.03);
    }

    #[test]
    fn bad_clouds_are_refused() {
        let few = vec![DVec3::ZERO; 50];
        assert!(
            matches!(reconstruct(&few, None, &ReconstructOptions::default()), Err(Error::Input(m)) if m.contains("too few"))
        );
        let flat: Vec<DVec3> = (0..500)
            .map(|i| DVec3::new((i % 25) as f64, (i / 25) as f64, 0.0))
            .collect();
        assert!(
            matches!(reconstruct(&flat, None, &ReconstructOptions::default()), Err(Error::Input(m)) if m.contains("flat"))
        );
        let mut nan = flat.clone();
        nan[7].z = f64::NAN;
        assert!(
            matches!(reconstruct(&nan, None, &ReconstructOptions::default()), Err(Error::Input(m)) if m.contains("point 7"))
        );
        let bad = ReconstructOptions {
            radius: 0.0,
            ..Default::default()
        };
        let cube: Vec<DVec3> = (0..1000)
            .map(|i| DVec3::new((i % 10) as f64, ((i / 10) % 10) as f64, (i / 100) as f64))
            .collect();
        assert!(
            matches!(reconstruct(&cube, None, &bad), Err(Error::Input(m)) if m.starts_with("radius"))
        );
        let few_vertices = ReconstructOptions {
            target_vertices: 0,
            ..Default::default()
        };
        assert!(
            matches!(reconstruct(&cube, None, &few_vertices), Err(Error::Input(m)) if m.starts_with("target_vertices"))
        );
    }
}
