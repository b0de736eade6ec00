//! The shape diameter function (SDF) at several cone angles.

use bodymark_mesh::bvh::{Bvh, Ray};
use bodymark_mesh::{DVec3, Mesh};

/// Paper 000's cone angles (Table 1), degrees.
pub const PAPER_CONES: [f64; 5] = [40.0, 50.0, 60.0, 70.0, 80.0];

/// Azimuths per ring of rays.
const AZIMUTHS: usize = 3;

/// The shape diameter of every vertex for each cone (full apex angle, degrees): the median
/// length of the rays cast inwards (against the outward normal) within the cone, in mesh units;
/// 0 when no ray hits.
///
/// Implements Shapira, Shamir & Cohen-Or 2008, "Consistent mesh partitioning and skeletonisation
/// using the shape diameter function", §3: rays in a cone around the inward normal, robust
/// average of their lengths. Deviations: one central ray plus one ring of rays at half the
/// apex angle of each cone — three rays per ring, the rings rotated against each other by half a step (rings are shared: the cone of angle `θ` uses the rings of every
/// cone up to `θ`), and the median instead of the paper's outlier-trimmed weighted mean.
pub fn shape_diameter(mesh: &Mesh, normals: &[DVec3], cones_deg: &[f64]) -> Vec<Vec<f64>> {
    use rayon::prelude::*;
    let bvh = Bvh::new(mesh);
    let diag = mesh.bounding_box().map_or(1.0, |b| b.diagonal());
    let eps = 1e-6 * diag;
    let mut order: Vec<usize> = (0..cones_deg.len()).collect();
    order.sort_by(|&a, &b| cones_deg[a].total_cmp(&cones_deg[b]));
    (0..mesh.vertex_count())
        .into_par_iter()
        .map(|v| {
            let n = normals[v];
            let mut out = vec![0.0; cones_deg.len()];
            if n == DVec3::ZERO {
                return out;
            }
            let p = mesh.positions[v];
            let inward = -n;
            let tx = inward.any_orthonormal_vector();
            let ty = inward.cross(tx);
            let cast = |d: DVec3| -> Option<f64> {
                let mut ray = Ray::new(p + inward * eps, d, 2.0 * diag);
                ray.t_min = eps;
                bvh.ray_cast_with(&ray)
                    .filter(|h| !h.front_face)
                    .map(|h| h.t)
            };
            let mut lengths: Vec<f64> = Vec::new();
            lengths.extend(cast(inward));
            for &c in &order {
                let half = (0.5 * cones_deg[c]).to_radians();
                for k in 0..AZIMUTHS {
                    let phi =
                        std::f64::consts::TAU * (k as f64 + 0.5 * (c % 2) as f64) / AZIMUTHS as f64;
                    let d = inward * half.cos() + (tx * phi.cos() + ty * phi.sin()) * half.sin();
                    lengths.extend(cast(d));
                }
                if !lengths.is_empty() {
                    let mut s = lengths.clone();
                    s.sort_by(f64::total_cmp);
                    out[c] = s[s.len() / 2];
                }
            }
            out
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::shapes;

    #[test]
    fn sphere_diameter() {
        let r = 1.5;
        let s = shapes::icosphere(r, 3);
        let sdf = shape_diameter(&s, &s.vertex_normals(), &PAPER_CONES);
        for row in &sdf {
            // A chord at angle θ from the normal has length 2r·cos θ.
            assert!((row[0] - 2.0 * r).abs() < 0.15 * r, "{row:?}");
            for w in row.windows(2) {
                assert!(w[1] <= w[0] + 1e-9);
            }
        }
    }
}
