//! Projection of points onto a mesh surface: the closest surface point.

use bodymark_mesh::{DVec3, Mesh, SurfacePoint};
use rayon::prelude::*;

/// The closest point of a mesh surface to a query point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    /// Face and barycentric coordinates.
    pub point: SurfacePoint,
    /// Position on the surface.
    pub position: DVec3,
    /// Euclidean distance from the query point (mesh units).
    pub distance: f64,
}

/// Projects points onto one mesh (exact closest point over all faces).
pub struct SurfaceProjector<'m> {
    mesh: &'m Mesh,
}

impl<'m> SurfaceProjector<'m> {
    /// Prepare projections onto `mesh`.
    pub fn new(mesh: &'m Mesh) -> Self {
        SurfaceProjector { mesh }
    }

    /// The closest surface point to `p`, or `None` for a mesh without faces.
    pub fn project(&self, p: DVec3) -> Option<Projection> {
        let best = (0..self.mesh.face_count())
            .into_par_iter()
            .map(|f| {
                let [a, b, c] = self.mesh.triangle(f);
                let (q, bary) = closest_point_on_triangle(p, a, b, c);
                ((q - p).length_squared(), f, q, bary)
            })
            .min_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)))?;
        Some(Projection {
            point: SurfacePoint {
                face: best.1 as u32,
                bary: best.3,
            },
            position: best.2,
            distance: best.0.sqrt(),
        })
    }
}

/// Closest point of triangle `abc` to `p`, with barycentric coordinates (Ericson,
/// *Real-Time Collision Detection*, 2005, §5.1.5).
fn closest_point_on_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> (DVec3, [f64; 3]) {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, [1.0, 0.0, 0.0]);
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (b, [0.0, 1.0, 0.0]);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (a + ab * v, [1.0 - v, v, 0.0]);
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (c, [0.0, 0.0, 1.0]);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (a + ac * w, [1.0 - w, 0.0, w]);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + (c - b) * w, [0.0, 1.0 - w, w]);
    }
    let den = va + vb + vc;
    if den.abs() <= f64::MIN_POSITIVE {
        // Degenerate triangle: fall back to the nearest corner.
        let corners = [
            (a, [1.0, 0.0, 0.0]),
            (b, [0.0, 1.0, 0.0]),
            (c, [0.0, 0.0, 1.0]),
        ];
        let best = corners
            .into_iter()
            .min_by(|x, y| (x.0 - p).length().total_cmp(&(y.0 - p).length()))
            .unwrap_or(corners[0]);
        return best;
    }
    let v = vb / den;
    let w = vc / den;
    (a + ab * v + ac * w, [1.0 - v - w, v, w])
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::shapes;

    #[test]
    fn points_project_onto_a_sphere_radially() {
        let m = shapes::icosphere(1.0, 3);
        let pr = SurfaceProjector::new(&m);
        for q in [DVec3::new(0.0, 0.0, 2.0), DVec3::new(0.3, -0.4, 0.1) * 0.5] {
            let h = pr.project(q).unwrap();
            assert!((h.position.length() - 1.0).abs() < 0.01);
            assert!((h.position.normalize() - q.normalize()).length() < 0.05);
            assert!((m.point_at(&h.point) - h.position).length() < 1e-12);
            assert!((h.distance - (q - h.position).length()).abs() < 1e-12);
        }
    }

    #[test]
    fn triangle_regions() {
        let (a, b, c) = (DVec3::ZERO, DVec3::X, DVec3::Y);
        let (q, w) = closest_point_on_triangle(DVec3::new(0.2, 0.3, 1.0), a, b, c);
        assert!((q - DVec3::new(0.2, 0.3, 0.0)).length() < 1e-15);
        assert!((w[0] - 0.5).abs() < 1e-15);
        let (q, _) = closest_point_on_triangle(DVec3::new(-1.0, -1.0, 0.0), a, b, c);
        assert_eq!(q, a);
        let (q, w) = closest_point_on_triangle(DVec3::new(1.0, 1.0, 0.0), a, b, c);
        assert!((q - DVec3::new(0.5, 0.5, 0.0)).length() < 1e-15);
        assert_eq!(w[0], 0.0);
    }
}
