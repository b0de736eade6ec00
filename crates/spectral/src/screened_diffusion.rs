//! Screened heat diffusion from a vertex set: the equilibrium of paper 000, Eq. (1)–(3), which
//! the part heat diffusion signature (PHDS) is built from.

use crate::cholesky::{CholeskyPattern, SparseCholesky};
use crate::sparse::{diagonal_positions, SparseMatrix};
use crate::{Error, Result};
use bodymark_mesh::Mesh;
use faer::Mat;
use rayon::prelude::*;

/// The `(a, b)` settings of paper 000, Table 1 (PHDS: 3 settings × 14 segments = 42 dims).
pub const PAPER000_SETTINGS: [(f64, f64); 3] = [(0.1, 0.01), (0.1, 0.005), (0.1, 0.001)];

/// The balance constant `c` of paper 000, §4.1 (`c = 2048`).
pub const PAPER000_BALANCE: f64 = 2048.0;

/// Solver for the screened diffusion equilibrium $(-\Delta + H)\,w = H p$ on one mesh, for many
/// vertex sets and `(a, b)` settings; the sparsity analysis of `L + H` is done once and shared.
///
/// Implements paper 000 (Luo et al.), Eq. (1)–(3): `Δ` is the cotangent Laplacian (so `-Δ` is
/// the PSD stiffness matrix `L`), `p` the indicator of the vertex set, and `H` diagonal with
/// $H_{jj} = c\,A_j\,d_j / A$ — `A_j` the barycentric vertex area, `A` the total area, `c` the
/// balance constant (2048), and $d_j = a$ on the set, `b` elsewhere.
/// Deviations from the paper: the paper typesets the weight as "(cA_j)/Ad_j", which could also
/// be read as $cA_j/(A d_j)$; we read it as $cA_j d_j/A$, the only reading consistent with its
/// text ("the larger d_j is, the closer the heat value of vertex j at equilibrium is to its
/// initial heat value"; "the greater the difference between a and b, the larger the range of
/// heat diffusion"). The system is solved by sparse Cholesky rather than least squares (it is
/// symmetric positive definite for `a, b > 0`).
///
/// The result is dimensionless, in `[0, 1]` on meshes with non-negative cotangent weights, and
/// invariant to scaling the mesh.
#[derive(Debug, Clone)]
pub struct ScreenedDiffusion {
    l: SparseMatrix,
    mass: Vec<f64>,
    area: f64,
    balance: f64,
    pattern: CholeskyPattern,
    diag: Vec<usize>,
}

impl ScreenedDiffusion {
    /// Prepare the solver from the mesh's stiffness matrix `l` (cotangent Laplacian) and
    /// barycentric lumped mass `m`, with the paper's balance `c = 2048`.
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] when `l` or `m` do not have one row/entry per vertex;
    /// [`Error::ZeroMass`] for a vertex of zero area; [`Error::Factorization`].
    pub fn new(mesh: &Mesh, l: &SparseMatrix, m: &[f64]) -> Result<Self> {
        let n = mesh.vertex_count();
        if l.nrows() != n || l.ncols() != n {
            return Err(Error::DimensionMismatch {
                what: "Laplacian rows",
                got: l.nrows(),
                expected: n,
            });
        }
        if m.len() != n {
            return Err(Error::DimensionMismatch {
                what: "mass",
                got: m.len(),
                expected: n,
            });
        }
        if let Some(v) = m.iter().position(|&x| !(x > 0.0)) {
            return Err(Error::ZeroMass { vertex: v });
        }
        let area: f64 = m.iter().sum();
        let pattern = CholeskyPattern::new(l, "screened diffusion operator L + H")?;
        Ok(ScreenedDiffusion {
            l: l.clone(),
            mass: m.to_vec(),
            area,
            balance: PAPER000_BALANCE,
            pattern,
            diag: diagonal_positions(l),
        })
    }

    /// Use balance constant `c` instead of 2048.
    pub fn with_balance(mut self, c: f64) -> Self {
        self.balance = c;
        self
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.mass.len()
    }

    /// The equilibrium `w` (`#V` values) for the vertex set `in_set` (`#V` flags) and the
    /// retention ratios `a` (on the set) and `b` (elsewhere).
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] for a wrong-length set; [`Error::InvalidArgument`] unless
    /// `a, b > 0`; [`Error::Factorization`].
    pub fn solve(&self, in_set: &[bool], a: f64, b: f64) -> Result<Vec<f64>> {
        let n = self.vertex_count();
        if in_set.len() != n {
            return Err(Error::DimensionMismatch {
                what: "vertex set",
                got: in_set.len(),
                expected: n,
            });
        }
        for (name, v) in [("a", a), ("b", b)] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(Error::invalid(
                    name,
                    format!("retention ratio must be positive, got {v}"),
                ));
            }
        }
        let scale = self.balance / self.area;
        let h: Vec<f64> = (0..n)
            .map(|j| scale * self.mass[j] * if in_set[j] { a } else { b })
            .collect();
        let mut mat = self.l.clone();
        {
            let (_, val) = mat.parts_mut();
            for j in 0..n {
                val[self.diag[j]] += h[j];
            }
        }
        let chol =
            SparseCholesky::with_pattern(&self.pattern, &mat, "screened diffusion operator L + H")?;
        let mut w: Vec<f64> = (0..n).map(|j| if in_set[j] { h[j] } else { 0.0 }).collect();
        chol.solve_vec_in_place(&mut w);
        Ok(w)
    }

    /// [`Self::solve`] for every label in `segments` (vertex `j` is in segment `s` when
    /// `labels[j] == s`) and every `(a, b)` in `settings`, in parallel. Returns a
    /// `#V × (#settings · #segments)` matrix, setting-major: column `i·#segments + s`.
    ///
    /// # Errors
    /// As [`Self::solve`]; [`Error::DimensionMismatch`] for a wrong-length `labels`.
    pub fn solve_segments(
        &self,
        labels: &[i32],
        segments: &[i32],
        settings: &[(f64, f64)],
    ) -> Result<Mat<f64>> {
        let n = self.vertex_count();
        if labels.len() != n {
            return Err(Error::DimensionMismatch {
                what: "labels",
                got: labels.len(),
                expected: n,
            });
        }
        let jobs: Vec<(usize, usize)> = (0..settings.len())
            .flat_map(|i| (0..segments.len()).map(move |s| (i, s)))
            .collect();
        let cols: Vec<Vec<f64>> = jobs
            .par_iter()
            .map(|&(i, s)| {
                let set: Vec<bool> = labels.iter().map(|&l| l == segments[s]).collect();
                self.solve(&set, settings[i].0, settings[i].1)
            })
            .collect::<Result<_>>()?;
        Ok(Mat::from_fn(n, cols.len(), |r, c| cols[c][r]))
    }

    /// The part heat diffusion signature of paper 000 (§3.3): [`Self::solve_segments`] with
    /// [`PAPER000_SETTINGS`], plus column names `phds_a{a}_b{b}_seg{s}`.
    ///
    /// # Errors
    /// As [`Self::solve_segments`].
    pub fn phds(&self, labels: &[i32], segments: &[i32]) -> Result<(Mat<f64>, Vec<String>)> {
        let m = self.solve_segments(labels, segments, &PAPER000_SETTINGS)?;
        let names = PAPER000_SETTINGS
            .iter()
            .flat_map(|(a, b)| {
                segments
                    .iter()
                    .map(move |s| format!("phds_a{a}_b{b}_seg{s}"))
            })
            .collect();
        Ok((m, names))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::laplacian::cotan_laplacian;
    use crate::mass::lumped_mass;
    use bodymark_mesh::shapes;
    use faer::prelude::Solve;

    fn solver(mesh: &Mesh) -> ScreenedDiffusion {
        ScreenedDiffusion::new(mesh, &cotan_laplacian(mesh), &lumped_mass(mesh)).unwrap()
    }

    #[test]
    fn matches_a_dense_solve_and_trivial_sets() {
        let mesh = shapes::icosphere(1.0, 2);
        let n = mesh.vertex_count();
        let s = solver(&mesh);
        let set: Vec<bool> = mesh.positions.iter().map(|p| p.z > 0.3).collect();
        let w = s.solve(&set, 0.1, 0.01).unwrap();
        // Dense reference.
        let l = cotan_laplacian(&mesh).to_dense();
        let m = lumped_mass(&mesh);
        let area: f64 = m.iter().sum();
        let h: Vec<f64> = (0..n)
            .map(|j| 2048.0 * m[j] * if set[j] { 0.1 } else { 0.01 } / area)
            .collect();
        let a = faer::Mat::from_fn(n, n, |i, j| l[(i, j)] + if i == j { h[i] } else { 0.0 });
        let rhs = faer::Mat::from_fn(n, 1, |i, _| if set[i] { h[i] } else { 0.0 });
        let x = a.partial_piv_lu().solve(&rhs);
        for i in 0..n {
            assert!((x[(i, 0)] - w[i]).abs() < 1e-10);
            assert!(w[i] > 0.0 && w[i] < 1.0);
        }
        // Whole surface → 1, empty set → 0.
        let all = s.solve(&vec![true; n], 0.1, 0.01).unwrap();
        assert!(all.iter().all(|v| (v - 1.0).abs() < 1e-10));
        let none = s.solve(&vec![false; n], 0.1, 0.01).unwrap();
        assert!(none.iter().all(|v| v.abs() < 1e-14));
    }

    #[test]
    fn smaller_b_spreads_heat_farther_and_scale_does_not_matter() {
        let mut mesh = shapes::icosphere(1.0, 3);
        let set: Vec<bool> = mesh.positions.iter().map(|p| p.z > 0.5).collect();
        let s = solver(&mesh);
        let cols = s
            .solve_segments(
                &set.iter().map(|&b| b as i32).collect::<Vec<_>>(),
                &[1],
                &PAPER000_SETTINGS,
            )
            .unwrap();
        assert_eq!(cols.ncols(), 3);
        // Mean heat outside the set grows as b shrinks (paper 000, Fig. 7).
        let outside = |c: usize| -> f64 {
            let v: Vec<f64> = (0..set.len())
                .filter(|&i| !set[i])
                .map(|i| cols[(i, c)])
                .collect();
            v.iter().sum::<f64>() / v.len() as f64
        };
        assert!(
            outside(0) < outside(1) && outside(1) < outside(2),
            "{} {} {}",
            outside(0),
            outside(1),
            outside(2)
        );
        let w0 = s.solve(&set, 0.1, 0.005).unwrap();
        mesh.scale(7.0);
        let w1 = solver(&mesh).solve(&set, 0.1, 0.005).unwrap();
        for (a, b) in w0.iter().zip(&w1) {
            assert!((a - b).abs() < 1e-10);
        }
        let (m, names) = s
            .phds(
                &set.iter()
                    .map(|&b| if b { 4 } else { 0 })
                    .collect::<Vec<_>>(),
                &[0, 4],
            )
            .unwrap();
        assert_eq!(m.ncols(), 6);
        assert_eq!(names[1], "phds_a0.1_b0.01_seg4");
        // Every value lies in [0, 1] (maximum principle; the icosphere is Delaunay).
        assert!(
            (0..m.nrows()).all(|i| (0..6).all(|c| m[(i, c)] >= 0.0 && m[(i, c)] <= 1.0 + 1e-12))
        );
        assert!(s.solve(&set, 0.0, 0.1).is_err());
        assert!(s.solve(&set[1..], 0.1, 0.1).is_err());
    }
}
