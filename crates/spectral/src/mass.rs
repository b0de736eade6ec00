//! Lumped (diagonal) mass matrices: the area each vertex stands for.

use bodymark_mesh::Mesh;

/// How [`lumped_mass_with`] splits each triangle's area among its corners.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum MassKind {
    /// One third of every incident triangle (the row sums of the FEM mass matrix).
    #[default]
    Barycentric,
    /// The mixed Voronoi area of Meyer et al. 2003, Fig. 4: Voronoi regions for non-obtuse
    /// triangles, half / quarter of the area at / beside an obtuse corner.
    Voronoi,
}

/// Barycentric lumped mass: `#V` vertex areas, each one third of the area of the incident
/// triangles, in squared mesh units.
///
/// Implements the row-sum lumping of the linear FEM mass matrix, $M_{ii} = \sum_{f\ni i}
/// A_f/3$. Vertices on no face get zero. The entries sum to the surface area.
///
/// # Example
/// ```
/// let mesh = bodymark_mesh::shapes::icosphere(1.0, 3);
/// let m = bodymark_spectral::mass::lumped_mass(&mesh);
/// let total: f64 = m.iter().sum();
/// assert!((total - mesh.area()).abs() < 1e-12);
/// ```
pub fn lumped_mass(mesh: &Mesh) -> Vec<f64> {
    lumped_mass_with(mesh, MassKind::Barycentric)
}

/// Lumped mass of the chosen [`MassKind`]: `#V` vertex areas in squared mesh units, summing to
/// the surface area (exactly for both kinds).
///
/// The Voronoi kind implements Meyer, Desbrun, Schröder & Barr 2003, "Discrete
/// Differential-Geometry Operators for Triangulated 2-Manifolds", Eq. (7) and the `A_mixed`
/// rule of Fig. 4. Deviations from the paper: none.
pub fn lumped_mass_with(mesh: &Mesh, kind: MassKind) -> Vec<f64> {
    let mut m = vec![0.0; mesh.vertex_count()];
    for (f, tri) in mesh.faces.iter().enumerate() {
        let corners = mesh.triangle(f);
        let areas = match kind {
            MassKind::Barycentric => {
                let a = mesh.face_area(f) / 3.0;
                [a, a, a]
            }
            MassKind::Voronoi => voronoi_corner_areas(corners),
        };
        for k in 0..3 {
            m[tri[k] as usize] += areas[k];
        }
    }
    m
}

/// Mixed Voronoi areas of the three corners of a triangle (Meyer et al. 2003, Fig. 4).
pub(crate) fn voronoi_corner_areas([a, b, c]: [bodymark_mesh::DVec3; 3]) -> [f64; 3] {
    let p = [a, b, c];
    let area = 0.5 * (b - a).cross(c - a).length();
    if !(area > 0.0) {
        return [0.0; 3];
    }
    // Dot products at each corner.
    let dots = [(b - a).dot(c - a), (c - b).dot(a - b), (a - c).dot(b - c)];
    if let Some(obtuse) = (0..3).find(|&k| dots[k] < 0.0) {
        let mut out = [area / 4.0; 3];
        out[obtuse] = area / 2.0;
        return out;
    }
    // Non-obtuse: A_i = 1/8 Σ over the two edges at i of |e|² cot(opposite angle).
    let cot = |k: usize| dots[k] / (2.0 * area);
    let mut out = [0.0; 3];
    for i in 0..3 {
        let j = (i + 1) % 3;
        let k = (i + 2) % 3;
        // Edge ij is opposite corner k, edge ik is opposite corner j.
        out[i] = ((p[j] - p[i]).length_squared() * cot(k)
            + (p[k] - p[i]).length_squared() * cot(j))
            / 8.0;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::{shapes, DVec3};

    #[test]
    fn both_kinds_sum_to_the_area() {
        for mesh in [shapes::icosphere(1.3, 3), shapes::torus(1.0, 0.4, 20, 9)] {
            for kind in [MassKind::Barycentric, MassKind::Voronoi] {
                let total: f64 = lumped_mass_with(&mesh, kind).iter().sum();
                assert!(
                    (total - mesh.area()).abs() < 1e-10 * mesh.area(),
                    "{kind:?}"
                );
            }
        }
    }

    #[test]
    fn voronoi_of_equilateral_triangle_is_a_third() {
        let t = [
            DVec3::ZERO,
            DVec3::X,
            DVec3::new(0.5, 3f64.sqrt() / 2.0, 0.0),
        ];
        let area = 3f64.sqrt() / 4.0;
        for a in voronoi_corner_areas(t) {
            assert!((a - area / 3.0).abs() < 1e-14);
        }
        // Right triangle: the right-angle corner (not obtuse) gets the Voronoi share.
        let r = voronoi_corner_areas([DVec3::ZERO, DVec3::X, DVec3::Y]);
        assert!((r.iter().sum::<f64>() - 0.5).abs() < 1e-15);
        assert!((r[0] - 0.25).abs() < 1e-15);
        // Obtuse at corner 0.
        let o = voronoi_corner_areas([
            DVec3::ZERO,
            DVec3::new(1.0, 0.1, 0.0),
            DVec3::new(-1.0, 0.1, 0.0),
        ]);
        assert!(o[0] > o[1] && (o[1] - o[2]).abs() < 1e-15);
    }
}
