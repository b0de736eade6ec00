//! Projection of points onto a mesh surface: the closest surface point.

use bodymark_mesh::bvh::Bvh;
use bodymark_mesh::{DVec3, Mesh, SurfacePoint};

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

/// Projects points onto one mesh: exact closest points through a bounding volume hierarchy
/// ([`bodymark_mesh::bvh::Bvh`]), built once.
pub struct SurfaceProjector {
    bvh: Bvh,
}

impl SurfaceProjector {
    /// Prepare projections onto `mesh`.
    pub fn new(mesh: &Mesh) -> Self {
        SurfaceProjector {
            bvh: Bvh::new(mesh),
        }
    }

    /// The closest surface point to `p`, or `None` for a mesh without faces.
    pub fn project(&self, p: DVec3) -> Option<Projection> {
        let hit = self.bvh.try_closest_point(p)?;
        Some(Projection {
            point: hit.point,
            position: hit.position,
            distance: hit.distance,
        })
    }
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
}
