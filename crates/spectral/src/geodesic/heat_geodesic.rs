//! Geodesic distance by the heat method.

use crate::cholesky::{CholeskyPattern, SparseCholesky};
use crate::geometry::FaceElement;
use crate::sparse::{adjacency_pattern, find, from_parts, SparseMatrix};
use crate::topology::{boundary_vertices, connected_components};
use crate::{Error, Result};
use bodymark_mesh::{Mesh, SurfacePoint};
use faer::Mat;

/// Boundary condition of the heat step of [`HeatDistanceSolver`] on meshes with boundary.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum HeatBoundary {
    /// Zero normal derivative (the default; exact on closed meshes).
    #[default]
    Neumann,
    /// The mean of the Neumann and the zero-Dirichlet heat solutions (Crane et al. 2013,
    /// §3.3), which removes most of the boundary bias of either; costs one more factorisation.
    Average,
}

/// Options of [`HeatDistanceSolver`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeatOptions {
    /// Diffusion time as a multiple of `h²`, `h` the mean edge length. Default `1.0`
    /// (Crane et al. 2013, §3.2.4); larger values give smoother, less accurate distances.
    pub time_factor: f64,
    /// Boundary condition for the heat step. Default [`HeatBoundary::Neumann`].
    pub boundary: HeatBoundary,
    /// Run the method on the intrinsic Delaunay triangulation of the mesh (Sharp & Crane 2020)
    /// instead of the mesh itself: much more accurate on meshes with obtuse or sliver triangles
    /// and non-manifold edges. Default `false`.
    pub intrinsic_delaunay: bool,
}

impl Default for HeatOptions {
    fn default() -> Self {
        HeatOptions {
            time_factor: 1.0,
            boundary: HeatBoundary::Neumann,
            intrinsic_delaunay: false,
        }
    }
}

/// Geodesic distances by the heat method, with both factorisations computed once and reused
/// for every query.
///
/// Implements Crane, Weischedel & Wardetzky 2013, "Geodesics in Heat", Algorithm 1:
/// (I) solve $(M + tL)u = \delta_\gamma$, (II) $X = -\nabla u/|\nabla u|$ per face,
/// (III) solve $L\phi = \int\nabla\psi_i\cdot X$ and shift $\phi$ to vanish at the sources.
/// Deviations from the paper: the Poisson step factors $L + \epsilon M$ with
/// $\epsilon = 10^{-8}/h^2$ instead of pinning a vertex; distances are clamped at zero, and
/// vertices in connected components without a source get `f64::INFINITY`.
///
/// All distances are in the mesh's length units, one value per vertex.
///
/// # Example
/// ```
/// use bodymark_spectral::geodesic::{HeatDistanceSolver, HeatOptions};
/// let mesh = bodymark_mesh::shapes::icosphere(1.0, 4);
/// let solver = HeatDistanceSolver::new(&mesh, HeatOptions::default()).unwrap();
/// let d = solver.distance_from_vertices(&[0]);
/// // Vertex 3 of the icosahedron is the antipode of vertex 0, π away on the unit sphere.
/// assert!((d[3] - std::f64::consts::PI).abs() < 0.05);
/// ```
#[derive(Debug, Clone)]
pub struct HeatDistanceSolver {
    n: usize,
    faces: Vec<[u32; 3]>,
    elements: Vec<FaceElement>,
    mesh_faces: Vec<[u32; 3]>,
    heat: SparseCholesky,
    dirichlet: Option<(SparseCholesky, Vec<bool>)>,
    poisson: SparseCholesky,
    component: Vec<u32>,
    time: f64,
}

const ZERO_ELEMENT: FaceElement = FaceElement {
    grad: [[0.0; 2]; 3],
    area: 0.0,
};

impl HeatDistanceSolver {
    /// Build the solver: assemble and factor `M + tL` and `L + εM` on `mesh` (or on its
    /// intrinsic Delaunay triangulation when [`HeatOptions::intrinsic_delaunay`] is set).
    ///
    /// # Errors
    /// [`Error::EmptyMesh`] for a mesh without faces, [`Error::InvalidArgument`] for a
    /// non-positive time factor, [`Error::Factorization`] when a factorisation fails.
    pub fn new(mesh: &Mesh, options: HeatOptions) -> Result<Self> {
        if mesh.faces.is_empty() || mesh.positions.is_empty() {
            return Err(Error::EmptyMesh);
        }
        if !(options.time_factor > 0.0 && options.time_factor.is_finite()) {
            return Err(Error::invalid(
                "time_factor",
                format!("must be a positive number, got {}", options.time_factor),
            ));
        }
        let (faces, lengths): (Vec<[u32; 3]>, Vec<[f64; 3]>) = if options.intrinsic_delaunay {
            let tri = crate::laplacian::intrinsic_delaunay(mesh, &Default::default())?;
            (tri.faces, tri.lengths)
        } else {
            (
                mesh.faces.clone(),
                (0..mesh.faces.len())
                    .map(|f| FaceElement::lengths_of(mesh, f))
                    .collect(),
            )
        };
        let h = mesh.mean_edge_length();
        if !(h > 0.0) {
            return Err(Error::EmptyMesh);
        }
        let time = options.time_factor * h * h;
        let elements: Vec<FaceElement> = lengths
            .iter()
            .map(|&l| FaceElement::from_lengths(l).unwrap_or(ZERO_ELEMENT))
            .collect();
        let n = mesh.vertex_count();
        let (stiffness, mass) = assemble(n, &faces, &elements);
        // Vertices on no face of positive area are decoupled: give them a unit diagonal.
        let isolated: Vec<bool> = mass.iter().map(|&m| !(m > 0.0)).collect();
        let heat_m = combine(&stiffness, time, &mass, 1.0, &isolated);
        let pattern = CholeskyPattern::new(&heat_m, "heat operator M + tL")?;
        let heat = SparseCholesky::with_pattern(&pattern, &heat_m, "heat operator M + tL")?;
        let eps = 1e-8 / (h * h);
        let poisson_m = combine(&stiffness, 1.0, &mass, eps, &isolated);
        let poisson =
            SparseCholesky::with_pattern(&pattern, &poisson_m, "Poisson operator L + εM")?;
        let dirichlet = match options.boundary {
            HeatBoundary::Neumann => None,
            HeatBoundary::Average => {
                let on = boundary_vertices(mesh);
                if on.iter().any(|&b| b) {
                    let mut fixed = on.clone();
                    for (f, iso) in fixed.iter_mut().zip(&isolated) {
                        *f |= *iso;
                    }
                    let d = pin_rows(&heat_m, &fixed);
                    Some((
                        SparseCholesky::with_pattern(&pattern, &d, "Dirichlet heat operator")?,
                        on,
                    ))
                } else {
                    None
                }
            }
        };
        let (component, _) = connected_components(mesh);
        Ok(HeatDistanceSolver {
            n,
            faces,
            elements,
            mesh_faces: mesh.faces.clone(),
            heat,
            dirichlet,
            poisson,
            component,
            time,
        })
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.n
    }

    /// The diffusion time `t` used (squared length units).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Distance from the nearest of `sources` (vertex indices) to every vertex, `#V` values.
    /// An empty source list gives all `f64::INFINITY`.
    ///
    /// # Panics
    /// If a source index is `>= #V`.
    pub fn distance_from_vertices(&self, sources: &[u32]) -> Vec<f64> {
        let mut rhs = vec![0.0; self.n];
        for &s in sources {
            assert!(
                (s as usize) < self.n,
                "source vertex {s} out of range (#V = {})",
                self.n
            );
            rhs[s as usize] = 1.0;
        }
        let points: Vec<(u32, f64)> = sources.iter().map(|&s| (s, 1.0)).collect();
        self.solve_one(rhs, &[points])
    }

    /// Distance from the nearest of `sources` (points on faces of the mesh the solver was built
    /// from) to every vertex, `#V` values.
    ///
    /// # Panics
    /// If a source's face index is `>= #F`.
    pub fn distance_from_points(&self, sources: &[SurfacePoint]) -> Vec<f64> {
        let mut rhs = vec![0.0; self.n];
        let mut groups = Vec::with_capacity(sources.len());
        for p in sources {
            let tri = self.mesh_faces[p.face as usize];
            let mut g = Vec::with_capacity(3);
            for k in 0..3 {
                rhs[tri[k] as usize] += p.bary[k];
                g.push((tri[k], p.bary[k]));
            }
            groups.push(g);
        }
        self.solve_one(rhs, &groups)
    }

    /// Distances from each source separately: a `#V × #S` matrix whose column `s` is the
    /// distance field of `sources[s]`. Solves in blocks of right-hand sides, which is several
    /// times faster than calling [`Self::distance_from_vertices`] in a loop.
    ///
    /// # Panics
    /// If a source index is `>= #V`.
    pub fn distances_from_each(&self, sources: &[u32]) -> Mat<f64> {
        const BLOCK: usize = 32;
        let mut out = Mat::<f64>::zeros(self.n, sources.len());
        for (b, chunk) in sources.chunks(BLOCK).enumerate() {
            let mut rhs = Mat::<f64>::zeros(self.n, chunk.len());
            for (c, &s) in chunk.iter().enumerate() {
                assert!(
                    (s as usize) < self.n,
                    "source vertex {s} out of range (#V = {})",
                    self.n
                );
                rhs[(s as usize, c)] = 1.0;
            }
            let u = self.heat_block(rhs);
            let mut div = Mat::<f64>::zeros(self.n, chunk.len());
            for c in 0..chunk.len() {
                self.divergence_of_normalized_gradient(
                    u.col(c).try_as_col_major().unwrap().as_slice(),
                    div.col_mut(c)
                        .try_as_col_major_mut()
                        .unwrap()
                        .as_slice_mut(),
                );
            }
            self.poisson.solve_in_place(div.as_mut());
            for (c, &s) in chunk.iter().enumerate() {
                let col = div
                    .col_mut(c)
                    .try_as_col_major_mut()
                    .unwrap()
                    .as_slice_mut();
                self.finish(col, &[vec![(s, 1.0)]]);
                out.col_mut(b * BLOCK + c)
                    .try_as_col_major_mut()
                    .unwrap()
                    .as_slice_mut()
                    .copy_from_slice(col);
            }
        }
        out
    }

    /// Geodesic distance between two surface points: the field from each point interpolated
    /// at the other with its barycentric coordinates, averaged over the two directions.
    ///
    /// # Panics
    /// If a face index is `>= #F`.
    pub fn point_to_point(&self, a: SurfacePoint, b: SurfacePoint) -> f64 {
        let da = self.distance_from_points(&[a]);
        let db = self.distance_from_points(&[b]);
        0.5 * (self.interpolate(&da, &b) + self.interpolate(&db, &a))
    }

    /// Value of a per-vertex field at a surface point (linear interpolation on its face).
    ///
    /// # Panics
    /// If the face index is `>= #F` or `field.len() != #V`.
    pub fn interpolate(&self, field: &[f64], p: &SurfacePoint) -> f64 {
        let tri = self.mesh_faces[p.face as usize];
        (0..3).map(|k| p.bary[k] * field[tri[k] as usize]).sum()
    }

    /// Number of faces of the mesh the solver was built from (valid `SurfacePoint::face` range).
    pub fn face_count(&self) -> usize {
        self.mesh_faces.len()
    }

    /// Component of each vertex (by faces).
    pub(crate) fn components(&self) -> &[u32] {
        &self.component
    }

    fn heat_block(&self, rhs: Mat<f64>) -> Mat<f64> {
        let mut u = rhs.clone();
        self.heat.solve_in_place(u.as_mut());
        if let Some((dir, on)) = &self.dirichlet {
            let mut ud = rhs;
            for c in 0..ud.ncols() {
                for (i, &b) in on.iter().enumerate() {
                    if b {
                        ud[(i, c)] = 0.0;
                    }
                }
            }
            dir.solve_in_place(ud.as_mut());
            for c in 0..u.ncols() {
                for i in 0..self.n {
                    let d = if on[i] { 0.0 } else { ud[(i, c)] };
                    u[(i, c)] = 0.5 * (u[(i, c)] + d);
                }
            }
        }
        u
    }

    fn solve_one(&self, rhs: Vec<f64>, sources: &[Vec<(u32, f64)>]) -> Vec<f64> {
        if sources.is_empty() {
            return vec![f64::INFINITY; self.n];
        }
        let n = self.n;
        let u = self.heat_block(Mat::from_fn(n, 1, |i, _| rhs[i]));
        let mut phi = vec![0.0; n];
        self.divergence_of_normalized_gradient(
            u.col(0).try_as_col_major().unwrap().as_slice(),
            &mut phi,
        );
        self.poisson.solve_vec_in_place(&mut phi);
        self.finish(&mut phi, sources);
        phi
    }

    /// `out_i = Σ_f A_f ∇ψ_i · X_f` with `X = -∇u/|∇u|`.
    fn divergence_of_normalized_gradient(&self, u: &[f64], out: &mut [f64]) {
        out.iter_mut().for_each(|v| *v = 0.0);
        for (tri, e) in self.faces.iter().zip(&self.elements) {
            if e.area == 0.0 {
                continue;
            }
            let (u0, u1, u2) = (u[tri[0] as usize], u[tri[1] as usize], u[tri[2] as usize]);
            let gx = u0 * e.grad[0][0] + u1 * e.grad[1][0] + u2 * e.grad[2][0];
            let gy = u0 * e.grad[0][1] + u1 * e.grad[1][1] + u2 * e.grad[2][1];
            let norm = (gx * gx + gy * gy).sqrt();
            if !(norm > 0.0) || !norm.is_finite() {
                continue;
            }
            let s = -e.area / norm;
            let (xx, xy) = (gx * s, gy * s);
            for k in 0..3 {
                out[tri[k] as usize] += e.grad[k][0] * xx + e.grad[k][1] * xy;
            }
        }
    }

    /// Shift so the (weighted) source values average to zero, clamp at zero, mark unreachable
    /// components.
    fn finish(&self, phi: &mut [f64], sources: &[Vec<(u32, f64)>]) {
        let mut reach = vec![false; 0];
        let mut shift = 0.0;
        let mut count = 0usize;
        for g in sources {
            let wsum: f64 = g.iter().map(|&(_, w)| w).sum();
            if wsum > 0.0 {
                shift += g.iter().map(|&(v, w)| w * phi[v as usize]).sum::<f64>() / wsum;
                count += 1;
            }
        }
        if count > 0 {
            shift /= count as f64;
        }
        let ncomp = self
            .component
            .iter()
            .copied()
            .max()
            .map_or(0, |m| m as usize + 1);
        if ncomp > 1 {
            reach = vec![false; ncomp];
            for g in sources {
                for &(v, w) in g {
                    if w > 0.0 {
                        reach[self.component[v as usize] as usize] = true;
                    }
                }
            }
        }
        for (i, p) in phi.iter_mut().enumerate() {
            if !reach.is_empty() && !reach[self.component[i] as usize] {
                *p = f64::INFINITY;
            } else {
                *p = (*p - shift).max(0.0);
            }
        }
    }
}

/// Heat-method distance from the nearest of `sources` to every vertex, with default options.
/// Builds a [`HeatDistanceSolver`]; keep one instead when querying more than once.
///
/// # Errors
/// As [`HeatDistanceSolver::new`], plus [`Error::VertexOutOfRange`] for a bad source.
pub fn heat_distance(mesh: &Mesh, sources: &[u32]) -> Result<Vec<f64>> {
    for &s in sources {
        if s as usize >= mesh.vertex_count() {
            return Err(Error::VertexOutOfRange {
                index: s as usize,
                vertex_count: mesh.vertex_count(),
            });
        }
    }
    Ok(HeatDistanceSolver::new(mesh, HeatOptions::default())?.distance_from_vertices(sources))
}

/// Stiffness matrix and barycentric mass from per-face elements.
pub(crate) fn assemble(
    n: usize,
    faces: &[[u32; 3]],
    elements: &[FaceElement],
) -> (SparseMatrix, Vec<f64>) {
    let (cp, ri) = adjacency_pattern(n, faces);
    let mut val = vec![0.0; ri.len()];
    let mut mass = vec![0.0; n];
    for (tri, e) in faces.iter().zip(elements) {
        if e.area == 0.0 {
            continue;
        }
        for a in 0..3 {
            let i = tri[a] as usize;
            mass[i] += e.area / 3.0;
            for b in 0..3 {
                let j = tri[b] as usize;
                let p = find(&cp, &ri, i, j).expect("entry in pattern");
                val[p] += e.stiffness(a, b);
            }
        }
    }
    (from_parts(n, cp, ri, val), mass)
}

/// `a·L + b·diag(m)`, with a unit diagonal on `isolated` vertices.
fn combine(l: &SparseMatrix, a: f64, m: &[f64], b: f64, isolated: &[bool]) -> SparseMatrix {
    let mut out = l.clone();
    let diag = crate::sparse::diagonal_positions(&out);
    let (_, val) = out.parts_mut();
    val.iter_mut().for_each(|v| *v *= a);
    for j in 0..m.len() {
        val[diag[j]] += if isolated[j] { 1.0 } else { b * m[j] };
    }
    out
}

/// Same pattern, with the rows and columns of `fixed` vertices replaced by the identity.
fn pin_rows(a: &SparseMatrix, fixed: &[bool]) -> SparseMatrix {
    let mut out = a.clone();
    let n = out.ncols();
    let (sym, val) = out.parts_mut();
    let cp = sym.col_ptr();
    let ri = sym.row_idx();
    for j in 0..n {
        for p in cp[j]..cp[j + 1] {
            let i = ri[p];
            if fixed[i] || fixed[j] {
                val[p] = if i == j { 1.0 } else { 0.0 };
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::{shapes, DVec3};

    fn great_circle(a: DVec3, b: DVec3, r: f64) -> f64 {
        r * a.normalize().dot(b.normalize()).clamp(-1.0, 1.0).acos()
    }

    #[test]
    fn sphere_distances_are_close_to_great_circles() {
        let r = 1.7;
        let mesh = shapes::icosphere(r, 4);
        let solver = HeatDistanceSolver::new(&mesh, HeatOptions::default()).unwrap();
        let d = solver.distance_from_vertices(&[5]);
        let p0 = mesh.positions[5];
        let mut max_err: f64 = 0.0;
        for (i, p) in mesh.positions.iter().enumerate() {
            let e = great_circle(p0, *p, r);
            max_err = max_err.max((d[i] - e).abs());
        }
        assert!(
            max_err < 0.02 * std::f64::consts::PI * r,
            "max error {max_err}"
        );
        assert_eq!(d[5], 0.0);
    }

    #[test]
    fn flat_grid_distances_match_euclidean_and_scale() {
        let mut mesh = shapes::grid(31, 31, 2.0, 2.0);
        let centre = 15 * 31 + 15;
        for boundary in [HeatBoundary::Neumann, HeatBoundary::Average] {
            let opts = HeatOptions {
                boundary,
                ..Default::default()
            };
            let d = HeatDistanceSolver::new(&mesh, opts)
                .unwrap()
                .distance_from_vertices(&[centre]);
            let c = mesh.positions[centre as usize];
            for (i, p) in mesh.positions.iter().enumerate() {
                let e = (*p - c).length();
                assert!(
                    (d[i] - e).abs() < 0.05 * 2.0,
                    "{boundary:?} vertex {i}: {} vs {e}",
                    d[i]
                );
            }
        }
        // Scaling the mesh scales the distances.
        let d1 = heat_distance(&mesh, &[0]).unwrap();
        mesh.scale(1e-3);
        let d2 = heat_distance(&mesh, &[0]).unwrap();
        for (a, b) in d1.iter().zip(&d2) {
            assert!((a * 1e-3 - b).abs() < 1e-9);
        }
    }

    #[test]
    fn intrinsic_delaunay_helps_on_skinny_triangles() {
        // A sheared grid: every cell diagonal is the long one, so all triangles are obtuse
        // and the mesh is far from Delaunay. The domain stays convex and flat, so the exact
        // geodesic distance is the Euclidean one.
        let mut mesh = shapes::grid(30, 30, 1.0, 1.0);
        for p in mesh.positions.iter_mut() {
            p.x += 0.8 * p.y;
        }
        let src = 0u32;
        let err = |opts: HeatOptions| {
            let d = HeatDistanceSolver::new(&mesh, opts)
                .unwrap()
                .distance_from_vertices(&[src]);
            let p0 = mesh.positions[src as usize];
            mesh.positions
                .iter()
                .enumerate()
                .map(|(i, p)| (d[i] - (*p - p0).length()).abs())
                .fold(0.0f64, f64::max)
        };
        let plain = err(HeatOptions::default());
        let idt = err(HeatOptions {
            intrinsic_delaunay: true,
            ..Default::default()
        });
        eprintln!("max error: plain {plain:.4}, intrinsic Delaunay {idt:.4}");
        assert!(idt < plain, "intrinsic Delaunay {idt} vs plain {plain}");
        assert!(idt < 0.05, "{idt}");
    }

    #[test]
    fn point_sources_and_batches_agree_with_vertex_sources() {
        let mesh = shapes::torus(1.0, 0.35, 40, 16);
        let solver = HeatDistanceSolver::new(&mesh, HeatOptions::default()).unwrap();
        let f = 17u32;
        let corner = mesh.faces[f as usize][1];
        let a = solver.distance_from_vertices(&[corner]);
        let b = solver.distance_from_points(&[SurfacePoint::at_corner(f, 1)]);
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < 1e-9);
        }
        let batch = solver.distances_from_each(&[corner, 3, 99]);
        for i in 0..mesh.vertex_count() {
            assert!((batch[(i, 0)] - a[i]).abs() < 1e-9);
        }
        let c = solver.distance_from_vertices(&[99]);
        assert!((batch[(7, 2)] - c[7]).abs() < 1e-9);
        // Symmetrised point-to-point distance is symmetric.
        let p = SurfacePoint {
            face: 3,
            bary: [0.2, 0.3, 0.5],
        };
        let q = SurfacePoint {
            face: 400,
            bary: [0.6, 0.3, 0.1],
        };
        assert!((solver.point_to_point(p, q) - solver.point_to_point(q, p)).abs() < 1e-12);
    }

    #[test]
    fn unreachable_components_are_infinite_and_bad_input_errors() {
        let mut mesh = shapes::icosphere(1.0, 1);
        let n = mesh.vertex_count() as u32;
        let other = shapes::icosphere(1.0, 1);
        mesh.positions
            .extend(other.positions.iter().map(|p| *p + DVec3::X * 5.0));
        mesh.faces
            .extend(other.faces.iter().map(|t| [t[0] + n, t[1] + n, t[2] + n]));
        let d = heat_distance(&mesh, &[0]).unwrap();
        assert!(d[..n as usize].iter().all(|v| v.is_finite()));
        assert!(d[n as usize..].iter().all(|v| v.is_infinite()));
        assert!(matches!(
            heat_distance(&mesh, &[9999]),
            Err(Error::VertexOutOfRange { index: 9999, .. })
        ));
        assert!(matches!(
            heat_distance(&Mesh::default(), &[]),
            Err(Error::EmptyMesh)
        ));
        let bad = HeatOptions {
            time_factor: -1.0,
            ..Default::default()
        };
        assert!(HeatDistanceSolver::new(&mesh, bad).is_err());
    }
}

#[cfg(test)]
mod acceptance {
    use super::*;
    use bodymark_mesh::shapes;

    /// Issue 3 acceptance: heat-method distances on a sphere at ~10k vertices are within 1% of
    /// great-circle distances (relative to the half circumference πr, the largest distance).
    #[test]
    fn sphere_10k_vertices_within_one_percent() {
        let r = 1.0;
        let mesh = shapes::icosphere(r, 5);
        assert!(mesh.vertex_count() >= 10_000);
        let solver = HeatDistanceSolver::new(&mesh, HeatOptions::default()).unwrap();
        for source in [0u32, 777] {
            let d = solver.distance_from_vertices(&[source]);
            let p0 = mesh.positions[source as usize];
            let (mut max_err, mut sum_rel, mut cnt) = (0.0f64, 0.0, 0);
            for (i, p) in mesh.positions.iter().enumerate() {
                let g = r * p0.dot(*p).clamp(-1.0, 1.0).acos();
                max_err = max_err.max((d[i] - g).abs());
                if g > 0.1 {
                    sum_rel += (d[i] - g).abs() / g;
                    cnt += 1;
                }
            }
            let mean_rel = sum_rel / cnt as f64;
            eprintln!(
                "source {source}: max error {:.4}% of πr, mean relative {:.4}%",
                100.0 * max_err / std::f64::consts::PI,
                100.0 * mean_rel
            );
            assert!(
                max_err < 0.01 * std::f64::consts::PI * r,
                "max error {max_err}"
            );
            assert!(mean_rel < 0.01, "mean relative error {mean_rel}");
        }
    }
}
