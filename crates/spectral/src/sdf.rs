//! The shape diameter function.

use crate::topology::VertexGraph;
use bodymark_mesh::bvh::{Bvh, Ray};
use bodymark_mesh::{DVec3, Mesh};
use faer::Mat;
use rayon::prelude::*;

/// The cone angles of paper 000, Table 1, in degrees (full aperture).
pub const PAPER000_CONE_ANGLES: [f64; 5] = [40.0, 50.0, 60.0, 70.0, 80.0];

/// Options of [`shape_diameter_with`].
#[derive(Debug, Clone, PartialEq)]
pub struct SdfOptions {
    /// Full cone apertures in degrees, each in `(0, 180)`. Default [`PAPER000_CONE_ANGLES`].
    pub cone_angles: Vec<f64>,
    /// Rays per ring of the sampling pattern (rings every 5°, successive rings staggered).
    /// Default `3` (25 rays for the 80° cone): on a 2048-vertex body, 6 per ring (49 rays)
    /// changed the values by 0.4% (median; 3% at the 95th percentile) and not their
    /// agreement with pymeshlab's SDF (correlation 0.79–0.83 either way), at twice the cost.
    pub rays_per_ring: usize,
    /// Drop rays whose length is more than one standard deviation from the median before
    /// averaging (Shapira et al. 2008, §3). Default `true`.
    pub remove_outliers: bool,
}

impl Default for SdfOptions {
    fn default() -> Self {
        SdfOptions {
            cone_angles: PAPER000_CONE_ANGLES.to_vec(),
            rays_per_ring: 3,
            remove_outliers: true,
        }
    }
}

/// Shape diameter function per vertex for each cone angle (degrees, full aperture): `#V ×
/// #angles` in mesh length units. See [`shape_diameter_with`].
pub fn shape_diameter(mesh: &Mesh, bvh: &Bvh, cone_angles: &[f64]) -> Mat<f64> {
    shape_diameter_with(
        mesh,
        bvh,
        &SdfOptions {
            cone_angles: cone_angles.to_vec(),
            ..Default::default()
        },
    )
}

/// Shape diameter function: for every vertex and cone, the weighted mean length of rays cast
/// from the vertex into the mesh within the cone around the inward normal.
///
/// Implements Shapira, Shamir & Cohen-Or 2008, "Consistent mesh partitioning and
/// skeletonisation using the shape diameter function", §3: rays are cast inside a cone around
/// the inward normal; hits on front-facing triangles (whose normal faces the ray) are
/// discarded; rays farther than one standard deviation from the median length are removed;
/// the rest are averaged with weights inversely proportional to their angle to the cone axis.
/// Deviations from the paper: rays lie on fixed rings every 5° (plus the axis) so all cones
/// share one set of casts; the axis ray's weight uses half the first ring angle instead of zero;
/// vertices without any valid ray take the mean of their neighbours (repeatedly).
///
/// # Arguments
/// * `mesh` – closed (or mostly closed), outward-oriented triangle mesh.
/// * `bvh` – [`Bvh`] of the same mesh.
///
/// # Returns
/// `#V × #angles` matrix in mesh units; column `c` for `options.cone_angles[c]`. Values are not
/// normalised (divide by the geodesic diameter or the height for scale invariance).
///
/// # Panics
/// If a cone angle is outside `(0°, 180°)`.
pub fn shape_diameter_with(mesh: &Mesh, bvh: &Bvh, options: &SdfOptions) -> Mat<f64> {
    let n = mesh.vertex_count();
    let na = options.cone_angles.len();
    for &a in &options.cone_angles {
        assert!(a > 0.0 && a < 180.0, "cone angle {a}° is not in (0°, 180°)");
    }
    let half_max = options
        .cone_angles
        .iter()
        .cloned()
        .fold(0.0, f64::max)
        .to_radians()
        / 2.0;
    // Ring angles: 0, 5°, 10°, … up to the largest half-aperture.
    let step = 5f64.to_radians();
    let mut rings = vec![0.0];
    let mut a = step;
    while a <= half_max + 1e-9 {
        rings.push(a);
        a += step;
    }
    // Also make sure every half-aperture is a ring (for apertures not multiple of 10°).
    for &c in &options.cone_angles {
        let h = c.to_radians() / 2.0;
        if !rings.iter().any(|r| (r - h).abs() < 1e-9) {
            rings.push(h);
        }
    }
    rings.sort_by(|a, b| a.total_cmp(b));
    // Local ray directions (z = cone axis) with their polar angles.
    let mut local: Vec<(DVec3, f64)> = vec![(DVec3::Z, 0.0)];
    for (ri, &alpha) in rings.iter().enumerate().skip(1) {
        let m = options.rays_per_ring.max(1);
        let offset = if ri % 2 == 0 { 0.5 } else { 0.0 }; // stagger successive rings
        for j in 0..m {
            let phi = std::f64::consts::TAU * (j as f64 + offset) / m as f64;
            local.push((
                DVec3::new(
                    alpha.sin() * phi.cos(),
                    alpha.sin() * phi.sin(),
                    alpha.cos(),
                ),
                alpha,
            ));
        }
    }
    let axis_weight_angle = if rings.len() > 1 {
        rings[1] / 2.0
    } else {
        step / 2.0
    };
    let normals = mesh.vertex_normals();
    let diag = mesh
        .bounding_box()
        .map_or(1.0, |b| b.diagonal())
        .max(f64::MIN_POSITIVE);
    let offset = 1e-7 * diag;
    let mut rows: Vec<Vec<f64>> = (0..n)
        .into_par_iter()
        .map(|v| {
            let nrm = normals[v];
            if nrm == DVec3::ZERO {
                return vec![f64::NAN; na];
            }
            let axis = -nrm;
            let ux = axis.any_orthonormal_vector();
            let uy = axis.cross(ux);
            let origin = mesh.positions[v] + axis * offset;
            let mut lengths: Vec<(f64, f64)> = Vec::with_capacity(local.len()); // (length, angle)
            for &(d, alpha) in &local {
                let dir = ux * d.x + uy * d.y + axis * d.z;
                let ray = Ray::new(origin, dir, 2.0 * diag);
                if let Some(hit) = bvh.ray_cast_with(&ray) {
                    if !hit.front_face {
                        lengths.push((hit.t + offset, alpha));
                    }
                }
            }
            options
                .cone_angles
                .iter()
                .map(|&c| {
                    let h = c.to_radians() / 2.0 + 1e-9;
                    let inside: Vec<(f64, f64)> =
                        lengths.iter().copied().filter(|&(_, a)| a <= h).collect();
                    cone_mean(&inside, options.remove_outliers, axis_weight_angle)
                })
                .collect()
        })
        .collect();
    fill_missing(mesh, &mut rows, na);
    Mat::from_fn(n, na, |v, c| rows[v][c])
}

/// Weighted mean of ray lengths after the median ± one standard deviation filter.
fn cone_mean(rays: &[(f64, f64)], remove_outliers: bool, axis_angle: f64) -> f64 {
    if rays.is_empty() {
        return f64::NAN;
    }
    let mut kept: Vec<(f64, f64)> = rays.to_vec();
    if remove_outliers && rays.len() > 2 {
        let mut ls: Vec<f64> = rays.iter().map(|r| r.0).collect();
        ls.sort_by(|a, b| a.total_cmp(b));
        let median = if ls.len() % 2 == 1 {
            ls[ls.len() / 2]
        } else {
            0.5 * (ls[ls.len() / 2 - 1] + ls[ls.len() / 2])
        };
        let mean = ls.iter().sum::<f64>() / ls.len() as f64;
        let sd = (ls.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / ls.len() as f64).sqrt();
        kept.retain(|r| (r.0 - median).abs() <= sd + 1e-12 * median);
        if kept.is_empty() {
            kept = rays.to_vec();
        }
    }
    let (mut s, mut w) = (0.0, 0.0);
    for &(l, a) in &kept {
        let wt = 1.0 / a.max(axis_angle);
        s += wt * l;
        w += wt;
    }
    s / w
}

/// Replace NaN rows by the mean of their valid neighbours, sweeping until nothing changes.
fn fill_missing(mesh: &Mesh, rows: &mut [Vec<f64>], na: usize) {
    if !rows.iter().any(|r| r.iter().any(|v| v.is_nan())) {
        return;
    }
    let g = VertexGraph::new(mesh);
    loop {
        let mut changed = false;
        for v in 0..rows.len() {
            for c in 0..na {
                if rows[v][c].is_nan() {
                    let vals: Vec<f64> = g
                        .of(v)
                        .iter()
                        .map(|&u| rows[u as usize][c])
                        .filter(|x| !x.is_nan())
                        .collect();
                    if !vals.is_empty() {
                        rows[v][c] = vals.iter().sum::<f64>() / vals.len() as f64;
                        changed = true;
                    }
                }
            }
        }
        if !changed {
            break;
        }
    }
    for r in rows.iter_mut() {
        for x in r.iter_mut() {
            if x.is_nan() {
                *x = 0.0;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::shapes;

    #[test]
    fn sphere_sdf_is_close_to_the_diameter() {
        let r = 1.5;
        let mesh = shapes::icosphere(r, 3);
        let bvh = Bvh::new(&mesh);
        let s = shape_diameter(&mesh, &bvh, &PAPER000_CONE_ANGLES);
        assert_eq!(s.ncols(), 5);
        for v in 0..mesh.vertex_count() {
            for c in 0..5 {
                let half = PAPER000_CONE_ANGLES[c].to_radians() / 2.0;
                // Every chord at angle α from the axis has length 2r·cos α.
                assert!(
                    s[(v, c)] <= 2.0 * r * 1.001 && s[(v, c)] >= 2.0 * r * half.cos() * 0.99,
                    "{}",
                    s[(v, c)]
                );
            }
            // Wider cones include shorter chords.
            assert!(s[(v, 4)] <= s[(v, 0)] + 1e-9);
        }
    }

    #[test]
    fn cylinder_sdf_is_about_twice_the_radius() {
        // A closed cylinder of radius 0.5 and length 8 along z.
        let (r, len, nu, nz) = (0.5, 8.0, 48usize, 160usize);
        let mut positions = Vec::new();
        for k in 0..=nz {
            for i in 0..nu {
                let a = std::f64::consts::TAU * i as f64 / nu as f64;
                positions.push(DVec3::new(
                    r * a.cos(),
                    r * a.sin(),
                    len * k as f64 / nz as f64,
                ));
            }
        }
        let id = |k: usize, i: usize| (k * nu + i % nu) as u32;
        let mut faces = Vec::new();
        for k in 0..nz {
            for i in 0..nu {
                faces.push([id(k, i), id(k, i + 1), id(k + 1, i + 1)]);
                faces.push([id(k, i), id(k + 1, i + 1), id(k + 1, i)]);
            }
        }
        let bottom = positions.len() as u32;
        positions.push(DVec3::ZERO);
        let top = positions.len() as u32;
        positions.push(DVec3::new(0.0, 0.0, len));
        for i in 0..nu {
            faces.push([bottom, id(0, i + 1), id(0, i)]);
            faces.push([top, id(nz, i), id(nz, i + 1)]);
        }
        let mesh = Mesh::new(positions, faces).unwrap();
        assert!(mesh.signed_volume() > 0.0);
        let bvh = Bvh::new(&mesh);
        let s = shape_diameter(&mesh, &bvh, &[40.0, 80.0]);
        for k in [nz / 3, nz / 2] {
            for i in 0..nu {
                let v = k * nu + i;
                for c in 0..2 {
                    assert!(
                        (s[(v, c)] - 2.0 * r).abs() < 0.1 * 2.0 * r,
                        "vertex {v}: {}",
                        s[(v, c)]
                    );
                }
            }
        }
    }
}
