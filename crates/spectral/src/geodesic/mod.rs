//! Geodesic distances on triangle meshes.
//!
//! * [`HeatDistanceSolver`] / [`heat_distance`] – the heat method (Crane et al. 2013), one
//!   factorisation reused for every query; distances from vertices or from surface points.
//! * [`dijkstra`] – shortest edge paths (an upper bound of the geodesic distance).
//! * [`point_to_point`] – distance between two [`SurfacePoint`]s, on a mesh or a solver.
//! * [`all_pairs`] – the full `#V × #V` matrix for small meshes (refuses big ones).
//! * [`diameter`] – the largest geodesic distance, by repeated farthest-point sweeps.
//! * [`fast_marching`] – fast marching with point-source updates (exact on flat meshes),
//!   optionally truncated at a radius, for local distance queries around many centres.
//!
//! All distances are in the mesh's own length units.

mod dijkstra;
mod fast_marching;
mod heat_geodesic;

pub(crate) use dijkstra::Entry;
pub use dijkstra::{dijkstra, dijkstra_from_points};
pub use fast_marching::{fast_marching, FastMarching};
pub use heat_geodesic::{heat_distance, HeatBoundary, HeatDistanceSolver, HeatOptions};

use crate::{Error, Result};
use bodymark_mesh::{Mesh, SurfacePoint};
use rayon::prelude::*;

/// Default vertex limit of [`all_pairs`] callers that have no better idea (`8 000` vertices,
/// a 512 MB result).
pub const ALL_PAIRS_DEFAULT_MAX_VERTICES: usize = 8_000;

/// Something geodesic distances between surface points can be measured on: a [`Mesh`]
/// (builds a heat solver each call, so returns a `Result`) or a prebuilt
/// [`HeatDistanceSolver`] (returns the distance directly).
pub trait PointToPoint {
    /// `f64` for a solver, `Result<f64>` for a mesh.
    type Output;
    /// See [`point_to_point`].
    fn point_to_point(&self, a: SurfacePoint, b: SurfacePoint) -> Self::Output;
}

impl PointToPoint for HeatDistanceSolver {
    type Output = f64;
    fn point_to_point(&self, a: SurfacePoint, b: SurfacePoint) -> f64 {
        HeatDistanceSolver::point_to_point(self, a, b)
    }
}

impl PointToPoint for Mesh {
    type Output = Result<f64>;
    fn point_to_point(&self, a: SurfacePoint, b: SurfacePoint) -> Result<f64> {
        for p in [a, b] {
            if p.face as usize >= self.face_count() {
                return Err(Error::FaceOutOfRange {
                    face: p.face as usize,
                    face_count: self.face_count(),
                });
            }
        }
        let solver = HeatDistanceSolver::new(self, HeatOptions::default())?;
        Ok(HeatDistanceSolver::point_to_point(&solver, a, b))
    }
}

/// Geodesic distance between two surface points by the heat method: the distance field of
/// each point, interpolated at the other point's barycentric coordinates, averaged over the
/// two directions (so the result is symmetric).
///
/// Call it on a [`HeatDistanceSolver`] (returns `f64`; panics on a face index out of range) or
/// on a [`Mesh`] (returns `Result<f64>`; builds a solver, errors on bad input).
///
/// # Example
/// ```
/// use bodymark_mesh::{shapes, SurfacePoint};
/// use bodymark_spectral::geodesic::point_to_point;
/// let mesh = shapes::grid(21, 21, 1.0, 1.0);
/// let a = SurfacePoint::at_corner(0, 0);
/// let b = SurfacePoint { face: 799, bary: [0.0, 1.0, 0.0] };
/// let d = point_to_point(&mesh, a, b).unwrap();
/// assert!((d - 2f64.sqrt()).abs() < 0.05);
/// ```
pub fn point_to_point<S: PointToPoint + ?Sized>(
    on: &S,
    a: SurfacePoint,
    b: SurfacePoint,
) -> S::Output {
    on.point_to_point(a, b)
}

/// All-pairs geodesic distances by the heat method, as a row-major `#V × #V` vector
/// (`d[i·#V + j]`), symmetrised as `(D + Dᵀ)/2` with a zero diagonal; `f64::INFINITY` between
/// components.
///
/// Memory is `8·#V²` bytes, so meshes over `max_vertices` vertices are refused; use
/// [`HeatDistanceSolver::distances_from_each`] for distances from a subset of vertices.
/// Sources are solved in blocks, in parallel over rayon's pool.
///
/// # Errors
/// [`Error::TooLarge`] when `#V > max_vertices`; errors of [`HeatDistanceSolver::new`].
pub fn all_pairs(mesh: &Mesh, max_vertices: usize) -> Result<Vec<f64>> {
    let n = mesh.vertex_count();
    if n > max_vertices {
        return Err(Error::TooLarge {
            operation: "all-pairs geodesic distances",
            limit: max_vertices,
            vertices: n,
            bytes: n.saturating_mul(n).saturating_mul(8),
        });
    }
    let solver = HeatDistanceSolver::new(mesh, HeatOptions::default())?;
    let mut d = vec![0.0; n * n];
    let sources: Vec<u32> = (0..n as u32).collect();
    const CHUNK: usize = 64;
    d.par_chunks_mut(CHUNK * n)
        .zip(sources.par_chunks(CHUNK))
        .for_each(|(rows, src)| {
            let block = solver.distances_from_each(src);
            for (r, row) in rows.chunks_mut(n).enumerate() {
                let col = block.col(r);
                for (j, v) in row.iter_mut().enumerate() {
                    *v = col[j];
                }
            }
        });
    for i in 0..n {
        d[i * n + i] = 0.0;
        for j in i + 1..n {
            let s = 0.5 * (d[i * n + j] + d[j * n + i]);
            d[i * n + j] = s;
            d[j * n + i] = s;
        }
    }
    Ok(d)
}

/// Geodesic diameter: the largest heat-method distance between two vertices of the connected
/// component with the most vertices, found by farthest-point sweeps (start anywhere, jump to
/// the farthest vertex, repeat until the distance stops growing; at most 8 sweeps).
///
/// # Errors
/// Errors of [`HeatDistanceSolver::new`].
pub fn diameter(mesh: &Mesh) -> Result<f64> {
    Ok(HeatDistanceSolver::new(mesh, HeatOptions::default())?.diameter())
}

impl HeatDistanceSolver {
    /// Geodesic diameter of the largest component (see [`diameter`]); also returns nothing
    /// heavier than a few distance fields.
    pub fn diameter(&self) -> f64 {
        self.diameter_endpoints().2
    }

    /// The two endpoints of the diameter found by [`Self::diameter`] and their distance.
    pub fn diameter_endpoints(&self) -> (u32, u32, f64) {
        let comp = self.components();
        let n = comp.len();
        if n == 0 {
            return (0, 0, 0.0);
        }
        let mut size = vec![0usize; comp.iter().copied().max().unwrap_or(0) as usize + 1];
        for &c in comp {
            size[c as usize] += 1;
        }
        let big = (0..size.len())
            .max_by_key(|&c| (size[c], std::cmp::Reverse(c)))
            .unwrap_or(0) as u32;
        let start = comp.iter().position(|&c| c == big).unwrap_or(0) as u32;
        let farthest = |d: &[f64]| -> (u32, f64) {
            let mut best = (start, 0.0);
            for (i, &v) in d.iter().enumerate() {
                if v.is_finite() && v > best.1 {
                    best = (i as u32, v);
                }
            }
            best
        };
        let (mut a, _) = farthest(&self.distance_from_vertices(&[start]));
        let mut best = (a, a, 0.0);
        for _ in 0..8 {
            let (b, dist) = farthest(&self.distance_from_vertices(&[a]));
            if dist <= best.2 * (1.0 + 1e-12) {
                break;
            }
            best = (a, b, dist);
            a = b;
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::shapes;

    #[test]
    fn all_pairs_is_symmetric_and_refuses_big_meshes() {
        let mesh = shapes::torus(1.0, 0.4, 24, 10);
        let n = mesh.vertex_count();
        let d = all_pairs(&mesh, 1000).unwrap();
        for i in 0..n {
            assert_eq!(d[i * n + i], 0.0);
            for j in 0..n {
                assert_eq!(d[i * n + j], d[j * n + i]);
            }
        }
        let e = all_pairs(&mesh, 100).unwrap_err();
        assert!(e.to_string().contains("has 240"), "{e}");
    }

    #[test]
    fn diameter_matches_all_pairs_maximum() {
        for mesh in [
            shapes::icosphere(1.0, 2),
            shapes::torus(2.0, 0.5, 30, 10),
            shapes::grid(15, 9, 3.0, 1.5),
        ] {
            let n = mesh.vertex_count();
            let d = all_pairs(&mesh, 2000).unwrap();
            let max = d.iter().cloned().fold(0.0, f64::max);
            let dia = diameter(&mesh).unwrap();
            assert!(dia <= max * (1.0 + 1e-6) + 1e-12, "{dia} > {max}");
            assert!(dia >= 0.98 * max, "{dia} vs {max} on {n} vertices");
        }
        // Grid diagonal ≈ Euclidean diagonal.
        let g = shapes::grid(31, 21, 3.0, 2.0);
        let dia = diameter(&g).unwrap();
        assert!((dia - 13f64.sqrt()).abs() < 0.03 * 13f64.sqrt(), "{dia}");
    }

    #[test]
    fn point_to_point_on_mesh_checks_faces() {
        let mesh = shapes::icosphere(1.0, 2);
        let p = SurfacePoint::at_corner(0, 0);
        let q = SurfacePoint::at_corner(100_000, 0);
        assert!(matches!(
            point_to_point(&mesh, p, q),
            Err(Error::FaceOutOfRange { .. })
        ));
        let d = point_to_point(&mesh, p, p).unwrap();
        assert!(d.abs() < 1e-9);
    }
}
