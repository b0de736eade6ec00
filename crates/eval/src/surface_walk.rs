//! Walking a given distance along the surface: the straightest geodesic from a point in a
//! tangent direction.
//!
//! Implements the straightest geodesics of Polthier & Schmies (1998), "Straightest geodesics on
//! polyhedral surfaces", for paths that cross edges: inside a face the path is a straight
//! line; at an edge the next face is unfolded into the plane of the current one, so the path
//! keeps its angle to the edge and goes on straight. Such a path is locally shortest wherever
//! it does not pass through a vertex, so a short walk of length `s` ends at geodesic distance
//! `s` from its start (up to a vertex it grazes). Deviations from the paper: a path that hits
//! a vertex exactly is nudged into one of the faces at it instead of using the paper's
//! angle-halving rule at vertices.
//!
//! The evaluation tests use it to make predictions that are a known distance from the truth.

use crate::geodesic::{barycentric, Topology};
use crate::{Error, Result};
use bodymark_mesh::{DVec3, Mesh, SurfacePoint};

/// Where a walk along the surface ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WalkEnd {
    /// The end point.
    pub point: SurfacePoint,
    /// Its position.
    pub position: DVec3,
    /// Distance walked: the requested distance, or less when the walk met the boundary.
    pub travelled: f64,
    /// `true` when the walk stopped at a boundary edge before the requested distance.
    pub hit_boundary: bool,
    /// Number of edges crossed.
    pub edges_crossed: usize,
}

/// Walks straightest geodesics on one mesh; builds the edge tables once.
pub struct SurfaceWalker<'m> {
    mesh: &'m Mesh,
    topo: Topology,
}

impl<'m> SurfaceWalker<'m> {
    /// Prepare walks on `mesh`.
    pub fn new(mesh: &'m Mesh) -> Self {
        SurfaceWalker {
            mesh,
            topo: Topology::new(mesh),
        }
    }

    /// Walk `distance` (mesh units) from `start` in `direction`, which is projected onto the
    /// plane of the start face (its length does not matter).
    ///
    /// # Errors
    /// [`Error::Geometry`] when `start` is not on the mesh, the start face is degenerate, or
    /// the direction is (nearly) normal to the start face.
    pub fn walk(&self, start: &SurfacePoint, direction: DVec3, distance: f64) -> Result<WalkEnd> {
        let bad = |message: String| Error::Geometry {
            context: "surface walk".into(),
            message,
        };
        let nf = self.mesh.face_count();
        if start.face as usize >= nf {
            return Err(bad(format!(
                "start face {} does not exist ({nf} faces)",
                start.face
            )));
        }
        if !(distance.is_finite() && distance >= 0.0) {
            return Err(bad(format!(
                "distance {distance} is not a non-negative number"
            )));
        }
        let mut face = start.face;
        let mut pos = self.mesh.point_at(start);
        let n = self.mesh.face_normal(face as usize);
        if n == DVec3::ZERO {
            return Err(bad(format!("start face {face} has zero area")));
        }
        let mut dir = (direction - n * direction.dot(n)).normalize_or_zero();
        if dir == DVec3::ZERO {
            return Err(bad(format!(
                "direction {direction:?} is normal to face {face}: give a tangent direction"
            )));
        }
        let mut left = distance;
        let mut entered_by: Option<u32> = None;
        let mut crossed = 0usize;
        let limit = 4 * nf + 16;
        for _ in 0..limit {
            let tri = self.mesh.triangle(face as usize);
            let edges = self.topo.face_edges[face as usize];
            // The exit: the nearest edge the ray meets ahead, other than the one we came in by.
            let nrm = self.mesh.face_normal(face as usize);
            let mut exit: Option<(f64, usize, f64)> = None; // (t, edge slot, s along edge)
            for k in 0..3 {
                if Some(edges[k]) == entered_by {
                    continue;
                }
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                // Solve pos + t·dir = a + s·(b − a) inside the face plane.
                let ab = b - a;
                let den = dir.cross(ab).dot(nrm);
                if den.abs() <= 1e-300 {
                    continue;
                }
                let ap = a - pos;
                let t = ap.cross(ab).dot(nrm) / den;
                let s = ap.cross(dir).dot(nrm) / den;
                if t > -1e-12 * (1.0 + left) && (-1e-9..=1.0 + 1e-9).contains(&s) {
                    let t = t.max(0.0);
                    if exit.is_none_or(|(bt, _, _)| t < bt) {
                        exit = Some((t, k, s.clamp(0.0, 1.0)));
                    }
                }
            }
            let Some((t, k, s)) = exit else {
                return Err(bad(format!(
                    "the walk lost its way in face {face} (degenerate face?)"
                )));
            };
            if left <= t {
                let p = pos + dir * left;
                return Ok(self.finish(face, p, distance, false, crossed));
            }
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            // Nudge off the corners so the walk never runs exactly through a vertex.
            let s = s.clamp(1e-9, 1.0 - 1e-9);
            pos = a + (b - a) * s;
            left -= t;
            let e = edges[k];
            let Some(next) = self.topo.across(e, face) else {
                return Ok(self.finish(face, pos, distance - left, true, crossed));
            };
            // Keep the angle to the edge: the component along the edge stays, the component
            // across it turns into the next face's plane.
            let axis = (b - a).normalize();
            let along = dir.dot(axis);
            let across_len = (1.0 - along * along).max(0.0).sqrt();
            let ntri = self.mesh.faces[next as usize];
            let [ea, eb] = self.topo.edges[e as usize];
            let third = ntri
                .iter()
                .copied()
                .find(|&v| v != ea && v != eb)
                .ok_or_else(|| bad(format!("face {next} is degenerate")))?;
            let w = self.mesh.positions[third as usize] - a;
            let inward = (w - axis * w.dot(axis)).normalize_or_zero();
            if inward == DVec3::ZERO {
                return Err(bad(format!("face {next} has zero area")));
            }
            dir = (axis * along + inward * across_len).normalize();
            face = next;
            entered_by = Some(e);
            crossed += 1;
        }
        Err(bad(format!(
            "the walk did not end after {limit} faces (is the mesh degenerate?)"
        )))
    }

    fn finish(
        &self,
        face: u32,
        p: DVec3,
        travelled: f64,
        hit_boundary: bool,
        edges_crossed: usize,
    ) -> WalkEnd {
        let tri = self.mesh.triangle(face as usize);
        let mut bary = barycentric(p, tri).unwrap_or([1.0 / 3.0; 3]);
        for b in &mut bary {
            *b = b.max(0.0);
        }
        let sum: f64 = bary.iter().sum();
        bary.iter_mut().for_each(|b| *b /= sum);
        let point = SurfacePoint { face, bary };
        WalkEnd {
            point,
            position: self.mesh.point_at(&point),
            travelled,
            hit_boundary,
            edges_crossed,
        }
    }
}

/// Walk `distance` along the surface of `mesh` from `start` in `direction` (one-off form of
/// [`SurfaceWalker::walk`]).
///
/// # Errors
/// As [`SurfaceWalker::walk`].
pub fn walk_along_surface(
    mesh: &Mesh,
    start: &SurfacePoint,
    direction: DVec3,
    distance: f64,
) -> Result<WalkEnd> {
    SurfaceWalker::new(mesh).walk(start, direction, distance)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geodesic::{GeodesicOracle, SteinerGeodesicSolver, SteinerOptions};
    use bodymark_mesh::shapes;

    #[test]
    fn flat_walks_are_straight_lines() {
        let g = shapes::grid(11, 11, 1.0, 1.0);
        let w = SurfaceWalker::new(&g);
        // Face 110 is in the middle square (0.5..0.6)².
        let start = SurfacePoint {
            face: 110,
            bary: [0.2, 0.3, 0.5],
        };
        let p0 = g.point_at(&start);
        for k in 0..12 {
            let a = k as f64 * 0.52 + 0.1;
            let dir = DVec3::new(a.cos(), a.sin(), 0.0);
            let end = w.walk(&start, dir, 0.3).unwrap();
            assert!(!end.hit_boundary);
            assert!((end.position - (p0 + dir * 0.3)).length() < 1e-9);
            assert!(end.edges_crossed > 0);
        }
        // Walking off the grid stops at the boundary.
        let end = w.walk(&start, DVec3::X, 5.0).unwrap();
        assert!(end.hit_boundary);
        assert!((end.position.x - 1.0).abs() < 1e-9);
        assert!((end.travelled - (1.0 - p0.x)).abs() < 1e-9);
    }

    #[test]
    fn box_walk_unfolds_across_an_edge() {
        // From (0.5, 0, 0.3) on the front face (y = 0) of a unit cube, walk at 45° up and
        // towards +x for 0.6·√2: 0.5 across the front face reaches the edge x = 1 at z = 0.8,
        // the last 0.1 continues on the right face (x = 1): the end is (1, 0.1, 0.9).
        let b = shapes::subdivided_box(DVec3::ZERO, DVec3::ONE, 4);
        let w = SurfaceWalker::new(&b);
        let p = DVec3::new(0.5, 0.0, 0.3);
        let start = (0..b.face_count())
            .find_map(|f| {
                let tri = b.triangle(f);
                if tri.iter().any(|q| q.y.abs() > 1e-12) {
                    return None;
                }
                let bary = barycentric(p, tri)?;
                bary.iter().all(|x| *x >= 0.0).then_some(SurfacePoint {
                    face: f as u32,
                    bary,
                })
            })
            .unwrap();
        let end = w
            .walk(&start, DVec3::new(1.0, 0.0, 1.0), 0.6 * 2f64.sqrt())
            .unwrap();
        assert!(
            (end.position - DVec3::new(1.0, 0.1, 0.9)).length() < 1e-9,
            "{:?}",
            end.position
        );
        assert!(!end.hit_boundary);
    }

    #[test]
    fn sphere_walks_end_at_the_walked_geodesic_distance() {
        let m = shapes::icosphere(1.0, 4);
        let w = SurfaceWalker::new(&m);
        let s = SteinerGeodesicSolver::new(&m, SteinerOptions::default()).unwrap();
        for (k, f) in [3u32, 400, 1777, 2900, 5000].into_iter().enumerate() {
            let start = SurfacePoint {
                face: f,
                bary: [0.3, 0.3, 0.4],
            };
            let p = m.point_at(&start);
            let dir = p.cross(DVec3::new(0.3, 1.0, 0.1 * k as f64)).normalize();
            for dist in [0.02, 0.1, 0.5] {
                let end = w.walk(&start, dir, dist).unwrap();
                let d = s.distance(&start, &end.point).unwrap();
                assert!((d - dist).abs() < 1e-3 * dist, "{d} vs {dist}");
            }
        }
    }

    #[test]
    fn bad_input_is_an_error() {
        let g = shapes::grid(3, 3, 1.0, 1.0);
        let w = SurfaceWalker::new(&g);
        let p = SurfacePoint {
            face: 0,
            bary: [0.3, 0.3, 0.4],
        };
        assert!(w
            .walk(&p, DVec3::Z, 0.1)
            .unwrap_err()
            .to_string()
            .contains("normal"));
        assert!(w
            .walk(&SurfacePoint { face: 80, ..p }, DVec3::X, 0.1)
            .is_err());
        assert!(w.walk(&p, DVec3::X, f64::NAN).is_err());
    }
}
