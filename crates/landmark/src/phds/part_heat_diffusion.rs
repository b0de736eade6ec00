//! The part heat diffusion signature (PHDS) of paper 000 §3.3.

use crate::{Error, Result};
use bodymark_mesh::Mesh;
use bodymark_spectral::cholesky::{CholeskyPattern, SparseCholesky};
use bodymark_spectral::laplacian::cotan_laplacian;
use bodymark_spectral::mass::lumped_mass;
use bodymark_spectral::sparse::SparseMatrix;
use serde::{Deserialize, Serialize};

/// The three `(a, b)` heat-retention pairs of paper 000, Table 1.
pub const PAPER_AB: [(f64, f64); 3] = [(0.1, 0.01), (0.1, 0.005), (0.1, 0.001)];

/// How the heat-retention ratio `d` enters the weight `H_jj` of Eq. (1)–(3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum HeatWeight {
    /// `H_jj = c·A_j·d_j / A` — what paper 000's text describes: "the larger `d_j`, the closer
    /// the heat value of vertex `j` at equilibrium is to its initial heat", and "the greater the
    /// difference between `a` and `b`, the larger the range of heat diffusion". This is the
    /// screened Poisson problem `(−Δ + c·d/A) w = (c·d/A) p` with length scale `√(A/(c·d))`:
    /// about 9, 30, 42 and 94 cm on an adult for `d` = 0.1, 0.01, 0.005, 0.001. The default.
    #[default]
    Text,
    /// `H_jj = c·A_j / (A·d_j)` — the formula as printed after Eq. (1). Its length scales are
    /// below one edge (`√(A·d/c)` ≈ 3–9 mm), so `w ≈ p`: kept for the ablation report.
    Printed,
}

/// Settings of the PHDS descriptor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PhdsOptions {
    /// The `(a, b)` pairs: `d_j = a` inside the source segment, `b` outside (Eq. 2).
    /// Default [`PAPER_AB`].
    pub ab: Vec<(f64, f64)>,
    /// The balance constant `c` (paper: 2048, the working vertex count). Default 2048.
    pub c: f64,
    /// How `d` enters `H`. Default [`HeatWeight::Text`].
    pub weight: HeatWeight,
}

impl Default for PhdsOptions {
    fn default() -> Self {
        PhdsOptions {
            ab: PAPER_AB.to_vec(),
            c: 2048.0,
            weight: HeatWeight::Text,
        }
    }
}

/// Solves the heat-equilibrium systems of PHDS on one mesh, with the Laplacian, vertex areas and
/// the symbolic Cholesky analysis computed once (every system shares the pattern of `L`).
#[derive(Debug, Clone)]
pub struct PhdsSolver {
    laplacian: SparseMatrix,
    diagonal: Vec<usize>,
    areas: Vec<f64>,
    total_area: f64,
    regulariser: f64,
    pattern: CholeskyPattern,
}

fn spectral(e: bodymark_spectral::Error) -> Error {
    Error::Input(format!("part heat diffusion signature: {e}"))
}

impl PhdsSolver {
    /// Assemble the cotangent Laplacian and the barycentric vertex areas of `mesh` and analyse
    /// the pattern.
    ///
    /// # Errors
    /// [`Error::Input`] for a mesh without faces or area.
    pub fn new(mesh: &Mesh) -> Result<PhdsSolver> {
        if mesh.is_empty() {
            return Err(Error::Input(
                "part heat diffusion signature: the mesh has no faces".into(),
            ));
        }
        let laplacian = cotan_laplacian(mesh);
        let areas = lumped_mass(mesh);
        let total_area: f64 = areas.iter().sum();
        if !(total_area > 0.0 && total_area.is_finite()) {
            return Err(Error::Input(
                "part heat diffusion signature: the mesh has no surface area".into(),
            ));
        }
        let (sym, val) = laplacian.parts();
        let (cp, ri) = (sym.col_ptr(), sym.row_idx());
        let diagonal: Vec<usize> = (0..laplacian.ncols())
            .map(|j| {
                (cp[j]..cp[j + 1])
                    .find(|&p| ri[p] == j)
                    .expect("the cotangent Laplacian stores every diagonal entry")
            })
            .collect();
        let mean_diag = diagonal.iter().map(|&p| val[p].abs()).sum::<f64>() / diagonal.len() as f64;
        let pattern = CholeskyPattern::new(&laplacian, "PHDS operator L + H").map_err(spectral)?;
        Ok(PhdsSolver {
            laplacian,
            diagonal,
            areas,
            total_area,
            regulariser: 1e-10 * mean_diag.max(1e-300),
            pattern,
        })
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.areas.len()
    }

    /// The equilibrium `w^i` of Eq. (3), `(−Δ + H^i) w^i = H^i p^i`, for the segment made of
    /// the vertices with `labels[j] == part`.
    ///
    /// Implements paper 000 (Luo et al.), Eq. (1)–(3): `−Δ` is the positive semi-definite
    /// cotangent Laplacian `L`, `p^i` the indicator of segment `i`, `H^i` diagonal with
    /// `d_j = a` in the segment and `b` elsewhere (Eq. 2), `A_j` one third of the area of the
    /// triangles at `j` and `A` the total area. Deviations: see [`HeatWeight`]; a diagonal
    /// regulariser of `1e-10·mean(L_jj)` keeps isolated vertices solvable.
    ///
    /// # Returns
    /// `#V` values in `[0, 1]`; all zero when no vertex has the label.
    ///
    /// # Errors
    /// [`Error::Input`] when the factorisation fails (degenerate mesh).
    ///
    /// # Panics
    /// If `labels.len() != #V`.
    pub fn equilibrium(
        &self,
        labels: &[i32],
        part: i32,
        (a, b): (f64, f64),
        c: f64,
        weight: HeatWeight,
    ) -> Result<Vec<f64>> {
        let n = self.vertex_count();
        assert_eq!(labels.len(), n, "one label per vertex");
        if !labels.contains(&part) {
            return Ok(vec![0.0; n]);
        }
        let mut m = self.laplacian.clone();
        let mut rhs = vec![0.0; n];
        {
            let (_, val) = m.parts_mut();
            for j in 0..n {
                let inside = labels[j] == part;
                let d = if inside { a } else { b };
                let h = match weight {
                    HeatWeight::Text => c * self.areas[j] * d / self.total_area,
                    HeatWeight::Printed => c * self.areas[j] / (self.total_area * d),
                };
                val[self.diagonal[j]] += h + self.regulariser;
                if inside {
                    rhs[j] = h;
                }
            }
        }
        let chol = SparseCholesky::with_pattern(&self.pattern, &m, "PHDS operator L + H")
            .map_err(spectral)?;
        chol.solve_vec_in_place(&mut rhs);
        rhs.iter_mut().for_each(|v| *v = v.clamp(0.0, 1.0));
        Ok(rhs)
    }

    /// The PHDS of every vertex: for each `(a, b)` pair (outer) and each part `0..parts`
    /// (inner), the equilibrium of [`PhdsSolver::equilibrium`]. Row-major `#V × (#pairs·parts)`.
    ///
    /// # Errors
    /// As [`PhdsSolver::equilibrium`].
    pub fn signature(&self, labels: &[i32], parts: usize, opts: &PhdsOptions) -> Result<Vec<f64>> {
        let n = self.vertex_count();
        let dims = opts.ab.len() * parts;
        let mut out = vec![0.0; n * dims];
        for (k, &ab) in opts.ab.iter().enumerate() {
            for part in 0..parts {
                let w = self.equilibrium(labels, part as i32, ab, opts.c, opts.weight)?;
                let col = k * parts + part;
                for (j, v) in w.into_iter().enumerate() {
                    out[j * dims + col] = v;
                }
            }
        }
        Ok(out)
    }
}

/// The part heat diffusion signature of `mesh` for per-vertex `labels` (`0..parts`, `-1` =
/// none): row-major `#V × (#pairs·parts)`, see [`PhdsSolver::signature`].
///
/// # Errors
/// As [`PhdsSolver::new`] and [`PhdsSolver::equilibrium`].
pub fn part_heat_diffusion_signature(
    mesh: &Mesh,
    labels: &[i32],
    parts: usize,
    opts: &PhdsOptions,
) -> Result<Vec<f64>> {
    PhdsSolver::new(mesh)?.signature(labels, parts, opts)
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::shapes;
    use bodymark_spectral::sparse::matvec;

    fn hemispheres(mesh: &Mesh) -> Vec<i32> {
        mesh.positions
            .iter()
            .map(|p| {
                if p.z > 1e-9 {
                    0
                } else if p.z < -1e-9 {
                    1
                } else {
                    -1
                }
            })
            .collect()
    }

    #[test]
    fn solves_the_equilibrium_equation() {
        let mesh = shapes::icosphere(1.0, 3);
        let labels = hemispheres(&mesh);
        let s = PhdsSolver::new(&mesh).unwrap();
        let w = s
            .equilibrium(&labels, 0, (0.1, 0.005), 2048.0, HeatWeight::Text)
            .unwrap();
        // Residual of (L + H) w = H p, assembled independently.
        let l = cotan_laplacian(&mesh);
        let area = lumped_mass(&mesh);
        let total: f64 = area.iter().sum();
        let mut lw = vec![0.0; w.len()];
        matvec(&l, &w, &mut lw);
        let mut worst = 0.0f64;
        for j in 0..w.len() {
            let d = if labels[j] == 0 { 0.1 } else { 0.005 };
            let h = 2048.0 * area[j] * d / total;
            let p = if labels[j] == 0 { 1.0 } else { 0.0 };
            worst = worst.max((lw[j] + h * w[j] - h * p).abs());
        }
        assert!(worst < 1e-9, "residual {worst}");
        // A maximum principle: heat stays in [0, 1], higher inside the source.
        let (mut inside, mut outside) = (f64::INFINITY, 0.0f64);
        for j in 0..w.len() {
            assert!((0.0..=1.0).contains(&w[j]));
            if labels[j] == 0 {
                inside = inside.min(w[j]);
            } else if labels[j] == 1 {
                outside = outside.max(w[j]);
            }
        }
        assert!(inside > outside, "{inside} {outside}");
    }

    #[test]
    fn symmetric_segments_give_mirrored_signatures() {
        let mesh = shapes::icosphere(1.0, 3);
        let labels = hemispheres(&mesh);
        let sig =
            part_heat_diffusion_signature(&mesh, &labels, 2, &PhdsOptions::default()).unwrap();
        let n = mesh.vertex_count();
        let dims = 6;
        // Mirror z → −z maps each vertex to another vertex of the icosphere.
        for i in 0..n {
            let p = mesh.positions[i];
            if p.z.abs() < 1e-9 {
                continue;
            }
            let m = (0..n)
                .min_by(|&a, &b| {
                    let q = bodymark_mesh::DVec3::new(p.x, p.y, -p.z);
                    (mesh.positions[a] - q)
                        .length()
                        .total_cmp(&(mesh.positions[b] - q).length())
                })
                .unwrap();
            for k in 0..3 {
                let a = sig[i * dims + 2 * k];
                let b = sig[m * dims + 2 * k + 1];
                assert!((a - b).abs() < 1e-6, "vertex {i} pair {k}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn scale_invariant_and_wider_for_smaller_b() {
        let mut mesh = shapes::icosphere(1.0, 3);
        let labels = hemispheres(&mesh);
        let a = part_heat_diffusion_signature(&mesh, &labels, 2, &PhdsOptions::default()).unwrap();
        mesh.scale(1000.0);
        let b = part_heat_diffusion_signature(&mesh, &labels, 2, &PhdsOptions::default()).unwrap();
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < 1e-9);
        }
        // Heat from segment 0 reaches the far pole further for smaller b.
        let south = (0..mesh.vertex_count())
            .min_by(|&i, &j| mesh.positions[i].z.total_cmp(&mesh.positions[j].z))
            .unwrap();
        let far: Vec<f64> = (0..3).map(|k| a[south * 6 + 2 * k]).collect();
        assert!(far[0] < far[1] && far[1] < far[2], "{far:?}");
        // The printed formula keeps w ≈ p.
        let opts = PhdsOptions {
            weight: HeatWeight::Printed,
            ..Default::default()
        };
        let p = part_heat_diffusion_signature(&mesh, &labels, 2, &opts).unwrap();
        assert!(p[south * 6] < 1e-3);
    }

    #[test]
    fn robust_to_resolution() {
        // The value at the south pole for a given (a, b) barely depends on the resolution.
        let values: Vec<f64> = [3, 4]
            .iter()
            .map(|&level| {
                let mesh = shapes::icosphere(1.0, level);
                let labels = hemispheres(&mesh);
                let s = PhdsSolver::new(&mesh).unwrap();
                let south = (0..mesh.vertex_count())
                    .min_by(|&i, &j| mesh.positions[i].z.total_cmp(&mesh.positions[j].z))
                    .unwrap();
                // A fixed c: `L + c·d·M/A` discretises one screened Poisson problem at every
                // resolution (paper 000: "c = 2048 is also effective at other resolutions").
                s.equilibrium(&labels, 0, (0.1, 0.005), 2048.0, HeatWeight::Text)
                    .unwrap()[south]
            })
            .collect();
        assert!(values[0] > 0.01);
        assert!(
            (values[0] - values[1]).abs() < 0.1 * values[0],
            "{values:?}"
        );
    }

    #[test]
    fn missing_part_is_zero() {
        let mesh = shapes::icosphere(1.0, 1);
        let labels = vec![0; mesh.vertex_count()];
        let s = PhdsSolver::new(&mesh).unwrap();
        let w = s
            .equilibrium(&labels, 5, (0.1, 0.01), 2048.0, HeatWeight::Text)
            .unwrap();
        assert!(w.iter().all(|&v| v == 0.0));
        assert!(PhdsSolver::new(&Mesh::default()).is_err());
    }
}
