//! Triangle geometry from edge lengths, shared by the extrinsic (positions) and intrinsic
//! (edge-length) code paths: areas, 2-D layouts and the gradients of the hat functions.

use bodymark_mesh::Mesh;

/// Area of a triangle with side lengths `a, b, c`, by Kahan's numerically stable Heron formula
/// ("Miscalculating Area and Angles of a Needle-like Triangle", 2014). Returns 0 for lengths
/// that violate the triangle inequality.
#[inline]
pub(crate) fn area_from_lengths(a: f64, b: f64, c: f64) -> f64 {
    // Sort so that a >= b >= c.
    let (mut a, mut b, mut c) = (a, b, c);
    if a < b {
        std::mem::swap(&mut a, &mut b);
    }
    if b < c {
        std::mem::swap(&mut b, &mut c);
    }
    if a < b {
        std::mem::swap(&mut a, &mut b);
    }
    let p = (a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c));
    if p > 0.0 {
        0.25 * p.sqrt()
    } else {
        0.0
    }
}

/// Per-face data of the linear finite elements: the gradients of the three hat functions in a
/// 2-D layout of the face, and its area.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct FaceElement {
    /// `grad[k]` is ∇ψ_k, the gradient of the hat function of corner `k`, in the face's layout.
    pub grad: [[f64; 2]; 3],
    /// Face area.
    pub area: f64,
}

impl FaceElement {
    /// The element of a triangle with `l[k]` the length of the side opposite corner `k`,
    /// laid out as `p0 = (0,0)`, `p1 = (|p0p1|, 0)`, `p2` above the x-axis. `None` for a
    /// degenerate triangle (area below `1e-14` of its squared longest side).
    #[inline]
    pub fn from_lengths(l: [f64; 3]) -> Option<FaceElement> {
        let (l12, l20, l01) = (l[0], l[1], l[2]);
        let area = area_from_lengths(l12, l20, l01);
        let lmax = l12.max(l20).max(l01);
        if !(area > 1e-14 * lmax * lmax) || !(l01 > 0.0) {
            return None;
        }
        let x2 = (l01 * l01 + l20 * l20 - l12 * l12) / (2.0 * l01);
        let y2 = 2.0 * area / l01;
        let p = [[0.0, 0.0], [l01, 0.0], [x2, y2]];
        let s = 1.0 / (2.0 * area);
        let mut grad = [[0.0; 2]; 3];
        for (k, g) in grad.iter_mut().enumerate() {
            let a = p[(k + 1) % 3];
            let b = p[(k + 2) % 3];
            let e = [b[0] - a[0], b[1] - a[1]];
            // Rotate the opposite edge by +90°: points into the triangle, towards corner k.
            *g = [-e[1] * s, e[0] * s];
        }
        Some(FaceElement { grad, area })
    }

    /// Side lengths `[|p1p2|, |p2p0|, |p0p1|]` of face `f` of `mesh`.
    #[inline]
    pub fn lengths_of(mesh: &Mesh, f: usize) -> [f64; 3] {
        let [a, b, c] = mesh.triangle(f);
        [(c - b).length(), (a - c).length(), (b - a).length()]
    }

    /// Local stiffness entry `A ∇ψ_i·∇ψ_j` (equals `-½cot θ_k` for `i ≠ j`, `k` the third corner).
    #[inline]
    pub fn stiffness(&self, i: usize, j: usize) -> f64 {
        self.area * (self.grad[i][0] * self.grad[j][0] + self.grad[i][1] * self.grad[j][1])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kahan_area_matches_cross_product() {
        assert!((area_from_lengths(3.0, 4.0, 5.0) - 6.0).abs() < 1e-14);
        assert_eq!(area_from_lengths(1.0, 1.0, 3.0), 0.0);
        // Needle: 1, 1, 1e-9·… stays accurate.
        let a = area_from_lengths(1.0, 1.0, 1e-8);
        assert!((a - 0.5e-8).abs() < 1e-20);
    }

    #[test]
    fn hat_gradients_reproduce_linear_functions() {
        let e = FaceElement::from_lengths([5.0, 4.0, 3.0]).unwrap(); // right angle at p1? sides
                                                                     // Values of u = 2x - y at the layout points reproduce the gradient (2, -1).
        let l01 = 3.0;
        let x2 = (9.0 + 16.0 - 25.0) / 6.0;
        let y2 = 2.0 * e.area / l01;
        let p = [[0.0, 0.0], [l01, 0.0], [x2, y2]];
        let u: Vec<f64> = p.iter().map(|q| 2.0 * q[0] - q[1]).collect();
        let gx: f64 = (0..3).map(|k| u[k] * e.grad[k][0]).sum();
        let gy: f64 = (0..3).map(|k| u[k] * e.grad[k][1]).sum();
        assert!((gx - 2.0).abs() < 1e-12 && (gy + 1.0).abs() < 1e-12);
        // Partition of unity: gradients sum to zero.
        let sx: f64 = e.grad.iter().map(|g| g[0]).sum();
        assert!(sx.abs() < 1e-14);
        assert!(FaceElement::from_lengths([1.0, 1.0, 2.0]).is_none());
    }
}

/// Eigen-decomposition of a symmetric 3×3 matrix (the workspace's one solver,
/// [`bodymark_mesh::orient::sym_eigen3`]). Returns the eigenvalues in ascending order and the
/// matching unit eigenvectors (`vecs[k]` for `vals[k]`).
pub(crate) fn symmetric_eigen3(m: [[f64; 3]; 3]) -> ([f64; 3], [[f64; 3]; 3]) {
    let mat = bodymark_mesh::DMat3::from_cols_array_2d(&m).transpose();
    let (vals, vecs) = bodymark_mesh::orient::sym_eigen3(mat);
    (
        [vals[2], vals[1], vals[0]],
        [vecs[2].to_array(), vecs[1].to_array(), vecs[0].to_array()],
    )
}

#[cfg(test)]
mod eigen3_tests {
    use super::symmetric_eigen3;

    #[test]
    fn jacobi_diagonalises() {
        let m = [[4.0, 1.0, -2.0], [1.0, 2.0, 0.5], [-2.0, 0.5, 3.0]];
        let (vals, vecs) = symmetric_eigen3(m);
        assert!(vals[0] <= vals[1] && vals[1] <= vals[2]);
        for k in 0..3 {
            for r in 0..3 {
                let mv: f64 = (0..3).map(|c| m[r][c] * vecs[k][c]).sum();
                assert!((mv - vals[k] * vecs[k][r]).abs() < 1e-12);
            }
        }
        assert!((vals.iter().sum::<f64>() - 9.0).abs() < 1e-12);
    }
}
