//! The cotangent Laplacian.

use crate::sparse::{adjacency_pattern, find, from_parts, SparseMatrix};
use bodymark_mesh::{DVec3, Mesh};

/// The cotangent Laplacian of a triangle mesh, as a `#V × #V` positive semi-definite matrix.
///
/// Implements Pinkall & Polthier 1993 / Meyer et al. 2003, Eq. (8) (the linear finite-element
/// stiffness matrix): $L_{ij} = -\tfrac12(\cot\alpha_{ij} + \cot\beta_{ij})$ for every edge
/// `ij`, where `α`, `β` are the angles opposite the edge, and $L_{ii} = -\sum_{j\ne i} L_{ij}$.
/// Deviations from the paper: faces of (numerically) zero area contribute nothing; they are
/// counted and reported with `log::warn!`. Non-manifold edges simply sum the contributions of
/// all their faces.
///
/// # Arguments
/// * `mesh` – triangle mesh, `#V` vertices, `#F` faces, in its own length units.
///
/// # Returns
/// A symmetric `#V × #V` matrix in compressed columns with both triangles stored and every
/// diagonal entry present (also for vertices on no face, whose row is zero). Its entries are
/// dimensionless (cotangents), so `L` does not change when the mesh is scaled. `L·1 = 0`; `L` is
/// positive semi-definite when all cotangent weights are non-negative (e.g. a Delaunay mesh),
/// and symmetric with zero row sums always.
///
/// # Example
/// ```
/// use bodymark_spectral::laplacian::cotan_laplacian;
/// let mesh = bodymark_mesh::shapes::icosphere(1.0, 2);
/// let l = cotan_laplacian(&mesh);
/// let ones = vec![1.0; mesh.vertex_count()];
/// let mut y = vec![0.0; mesh.vertex_count()];
/// bodymark_spectral::sparse::matvec(&l, &ones, &mut y);
/// assert!(y.iter().all(|v| v.abs() < 1e-12));
/// ```
pub fn cotan_laplacian(mesh: &Mesh) -> SparseMatrix {
    cotan_laplacian_with_weights(mesh).0
}

/// [`cotan_laplacian`] plus the three half-cotangent weights of every face: entry `f` holds
/// `[½cot θ0, ½cot θ1, ½cot θ2]` for the angles at corners 0, 1, 2 of face `f` (zero for
/// degenerate faces). The weight of corner `k` belongs to the edge opposite it.
pub fn cotan_laplacian_with_weights(mesh: &Mesh) -> (SparseMatrix, Vec<[f64; 3]>) {
    let n = mesh.vertex_count();
    let (cp, ri) = adjacency_pattern(n, &mesh.faces);
    let mut val = vec![0.0; ri.len()];
    let mut weights = Vec::with_capacity(mesh.faces.len());
    let mut degenerate = 0usize;
    for (f, tri) in mesh.faces.iter().enumerate() {
        let w = face_half_cotans(mesh.triangle(f));
        let Some(w) = w else {
            degenerate += 1;
            weights.push([0.0; 3]);
            continue;
        };
        weights.push(w);
        for k in 0..3 {
            let i = tri[(k + 1) % 3] as usize;
            let j = tri[(k + 2) % 3] as usize;
            if i == j {
                continue;
            }
            let wk = w[k];
            let pij = find(&cp, &ri, i, j).expect("edge in pattern");
            let pji = find(&cp, &ri, j, i).expect("edge in pattern");
            let pii = find(&cp, &ri, i, i).expect("diagonal in pattern");
            let pjj = find(&cp, &ri, j, j).expect("diagonal in pattern");
            val[pij] -= wk;
            val[pji] -= wk;
            val[pii] += wk;
            val[pjj] += wk;
        }
    }
    if degenerate > 0 {
        // Debug, not a warning: pipelines call this on their own working meshes, whose
        // flat faces the user can neither see nor act on.
        log::debug!("cotan Laplacian: skipped {degenerate} degenerate (zero-area) faces");
    }
    (from_parts(n, cp, ri, val), weights)
}

/// Half cotangents `½cot θk` of the corner angles of a triangle, or `None` when the triangle
/// is degenerate (area below `1e-14` of its squared longest edge, or non-finite).
#[inline]
pub(crate) fn face_half_cotans([a, b, c]: [DVec3; 3]) -> Option<[f64; 3]> {
    let (ab, bc, ca) = (b - a, c - b, a - c);
    let double_area = ab.cross(-ca).length();
    let lmax2 = ab
        .length_squared()
        .max(bc.length_squared())
        .max(ca.length_squared());
    if !(double_area > 1e-14 * lmax2) {
        return None;
    }
    let s = 0.5 / double_area;
    Some([
        ab.dot(-ca) * s, // at a: between ab and ac
        bc.dot(-ab) * s, // at b: between bc and ba
        ca.dot(-bc) * s, // at c: between ca and cb
    ])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sparse::{is_symmetric, matvec};
    use bodymark_mesh::shapes;

    #[test]
    fn right_triangle_weights_match_hand_computation() {
        // Right isoceles triangle: angles 90°, 45°, 45°: cot = 0, 1, 1.
        let m = Mesh::new(vec![DVec3::ZERO, DVec3::X, DVec3::Y], vec![[0, 1, 2]]).unwrap();
        let l = cotan_laplacian(&m).to_dense();
        // Edge 1-2 is opposite the right angle at 0: weight 0.
        assert!(l[(1, 2)].abs() < 1e-15);
        // Edge 0-1 is opposite the 45° angle at 2: weight ½.
        assert!((l[(0, 1)] + 0.5).abs() < 1e-15);
        assert!((l[(0, 2)] + 0.5).abs() < 1e-15);
        assert!((l[(0, 0)] - 1.0).abs() < 1e-15);
    }

    #[test]
    fn kills_constants_is_symmetric_and_psd_on_sphere() {
        let m = shapes::icosphere(2.0, 2);
        let l = cotan_laplacian(&m);
        assert!(is_symmetric(&l, 1e-14));
        let ones = vec![1.0; m.vertex_count()];
        let mut y = vec![0.0; m.vertex_count()];
        matvec(&l, &ones, &mut y);
        assert!(y.iter().all(|v| v.abs() < 1e-12));
        // Dense eigenvalues are all >= 0.
        let d = l.to_dense();
        let eig = d.self_adjoint_eigen(faer::Side::Lower).unwrap();
        let s = eig.S().column_vector();
        assert!(s[0] > -1e-10, "smallest eigenvalue {}", s[0]);
        assert!(s[1] > 1e-3);
    }

    #[test]
    fn dirichlet_energy_of_linear_function_is_exact() {
        // For a linear function u = a·x on a flat grid, uᵀLu = |a|² · area (FEM is exact).
        let m = shapes::grid(7, 5, 3.0, 2.0);
        let l = cotan_laplacian(&m);
        let a = DVec3::new(0.7, -1.3, 0.0);
        let u: Vec<f64> = m.positions.iter().map(|p| a.dot(*p)).collect();
        let mut lu = vec![0.0; u.len()];
        matvec(&l, &u, &mut lu);
        let energy: f64 = u.iter().zip(&lu).map(|(x, y)| x * y).sum();
        assert!((energy - a.length_squared() * m.area()).abs() < 1e-10 * energy);
    }

    #[test]
    fn scale_invariant_and_degenerate_faces_skipped() {
        let mut m = shapes::torus(1.0, 0.3, 12, 8);
        let l1 = cotan_laplacian(&m).to_dense();
        m.scale(1e-3);
        let l2 = cotan_laplacian(&m).to_dense();
        assert!((&l1 - &l2).norm_max() < 1e-9);
        // Add a zero-area face: no NaN appears.
        m.faces.push([0, 0, 1]);
        m.faces.push([0, 1, 2]);
        m.positions[2] = (m.positions[0] + m.positions[1]) * 0.5;
        let l3 = cotan_laplacian(&m);
        assert!(l3.parts().1.iter().all(|v| v.is_finite()));
    }
}
