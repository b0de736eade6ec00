//! The working mesh: the input repaired and resampled to a fixed vertex count (paper 000 works
//! at 2048 vertices), with a way back to the input surface.

use crate::{Error, Result};
use bodymark_mesh::bvh::Bvh;
use bodymark_mesh::repair::{repair, RepairOptions};
use bodymark_mesh::simplify::{self, simplify, SimplifyOptions};
use bodymark_mesh::subdivide::subdivide_to;
use bodymark_mesh::{DVec3, Mesh, SurfacePoint};

/// Fewest faces a mesh must have to be processed at all.
pub const MIN_FACES: usize = 100;

/// A mesh resampled for the method, in the input's coordinates and units.
#[derive(Debug, Clone)]
pub struct WorkingMesh {
    /// The working mesh (repaired, simplified or subdivided, largest component first).
    pub mesh: Mesh,
    /// Vertex count of the input.
    pub input_vertices: usize,
    /// Components dropped by the repair (debris), as a fraction of the input's area.
    pub dropped_area_fraction: f64,
}

impl WorkingMesh {
    /// Repair `input` (merge duplicates, drop degenerate faces and components under 1% of the
    /// area, orient outwards) and resample it to about `target` vertices: meshoptimizer
    /// simplification for finer meshes, 1-to-4 subdivision then simplification for coarser
    /// ones. The mesh's own units and orientation are kept.
    ///
    /// # Errors
    /// [`Error::Input`] for an empty mesh, one with fewer than [`MIN_FACES`] faces, or one
    /// the repair or simplifier cannot handle.
    pub fn new(input: &Mesh, target: usize) -> Result<WorkingMesh> {
        if input.is_empty() || input.vertex_count() == 0 {
            return Err(Error::Input(
                "the mesh is empty (no faces); bodymark needs a triangle mesh of a body".into(),
            ));
        }
        if input.face_count() < MIN_FACES {
            return Err(Error::Input(format!(
                "the mesh has only {} faces; a body needs at least {MIN_FACES} (is this a point \
                 cloud or a placeholder?)",
                input.face_count()
            )));
        }
        // A huge scan is first reduced in linear time (vertex clustering to ~100k vertices),
        // so that the repair below works on that instead of millions of vertices.
        let bare = simplify::first_stage(input, target, &SimplifyOptions::default())
            .unwrap_or_else(|| Mesh {
                positions: input.positions.clone(),
                faces: input.faces.clone(),
                ..Default::default()
            });
        let total = bare.area();
        if !(total > 0.0) {
            return Err(Error::Input("the mesh has no surface area".into()));
        }
        let (repaired, _report) = repair(bare, &RepairOptions::default())
            .map_err(|e| Error::Input(format!("repairing the mesh failed: {e}")))?;
        let dropped = (1.0 - repaired.area() / total).max(0.0);
        if repaired.face_count() < MIN_FACES {
            return Err(Error::Input(format!(
                "after repair the mesh has only {} faces; is it a body surface?",
                repaired.face_count()
            )));
        }
        let base = if repaired.vertex_count() < target {
            subdivide_to(&repaired, target)
                .map_err(|e| Error::Input(format!("subdividing the mesh failed: {e}")))?
                .mesh
        } else {
            repaired
        };
        let simplified = simplify(&base, target, &SimplifyOptions::default())
            .map_err(|e| Error::Input(format!("simplifying the mesh failed: {e}")))?
            .mesh;
        let mesh = drop_needles(&simplified);
        Ok(WorkingMesh {
            mesh,
            input_vertices: input.vertex_count(),
            dropped_area_fraction: dropped,
        })
    }
}

/// `mesh` without its needle faces (twice the area at most `1e-10` of the longest edge
/// squared, which the cotangent Laplacian skips) and the vertices only they used: such a
/// vertex would have zero lumped mass and break the eigensolver.
fn drop_needles(mesh: &Mesh) -> Mesh {
    let needle = |f: usize| {
        let [a, b, c] = mesh.triangle(f);
        let (ab, bc, ca) = (b - a, c - b, a - c);
        let lmax2 = ab
            .length_squared()
            .max(bc.length_squared())
            .max(ca.length_squared());
        !(ab.cross(-ca).length() > 1e-10 * lmax2)
    };
    if !(0..mesh.face_count()).any(needle) {
        return mesh.clone();
    }
    mesh.submesh(|f| !needle(f)).0
}

/// Maps points of the working mesh onto the input surface (closest point), exact wherever the
/// two surfaces coincide (kept vertices, subdivided faces).
pub struct BackMap {
    bvh: Bvh,
}

impl BackMap {
    /// Build the input's BVH.
    pub fn new(input: &Mesh) -> BackMap {
        BackMap {
            bvh: Bvh::new(input),
        }
    }

    /// The input surface point closest to `x`, or `None` for an input without faces.
    pub fn project(&self, x: DVec3) -> Option<SurfacePoint> {
        self.bvh.try_closest_point(x).map(|h| h.point)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::shapes;

    #[test]
    fn resamples_both_ways_and_maps_back() {
        let fine = shapes::icosphere(2.0, 5); // 10242 vertices
        let w = WorkingMesh::new(&fine, 2048).unwrap();
        let n = w.mesh.vertex_count() as f64;
        assert!((n - 2048.0).abs() <= 0.03 * 2048.0, "{n}");
        let coarse = shapes::icosphere(2.0, 2); // 162 vertices
        let w2 = WorkingMesh::new(&coarse, 2048).unwrap();
        assert!((w2.mesh.vertex_count() as f64 - 2048.0).abs() <= 0.03 * 2048.0);
        let back = BackMap::new(&fine);
        let p = back.project(w.mesh.positions[10]).unwrap();
        assert!((fine.point_at(&p) - w.mesh.positions[10]).length() < 1e-9);
    }

    #[test]
    fn needle_faces_and_their_lonely_vertices_are_dropped() {
        // A square of two faces plus a needle hanging off one corner.
        let mesh = Mesh::new(
            vec![
                DVec3::ZERO,
                DVec3::X,
                DVec3::new(1.0, 1.0, 0.0),
                DVec3::Y,
                DVec3::new(2.0, 0.0, 0.0),
            ],
            vec![[0, 1, 2], [0, 2, 3], [0, 4, 1]],
        )
        .unwrap();
        let clean = drop_needles(&mesh);
        assert_eq!(clean.face_count(), 2);
        assert_eq!(clean.vertex_count(), 4);
        let sphere = shapes::icosphere(1.0, 2);
        assert_eq!(drop_needles(&sphere), sphere);
    }

    #[test]
    fn rejects_empty_and_tiny_meshes() {
        let e = WorkingMesh::new(&Mesh::default(), 2048).unwrap_err();
        assert!(e.to_string().contains("empty"), "{e}");
        let tetra = Mesh::new(
            vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z],
            vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        )
        .unwrap();
        let e = WorkingMesh::new(&tetra, 2048).unwrap_err();
        assert!(e.to_string().contains("only 4 faces"), "{e}");
    }
}
