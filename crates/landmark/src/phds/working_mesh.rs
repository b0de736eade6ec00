//! The working mesh: the input repaired and resampled to a fixed vertex count (paper 000 works
//! at 2048 vertices), with a way back to the input surface.

use crate::{Error, Result};
use bodymark_mesh::bvh::Bvh;
use bodymark_mesh::repair::{repair, OutlierReport, RepairOptions};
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
    /// Isolated vertices, spikes and debris the repair fixed before anything else.
    pub outliers: OutlierReport,
    /// Holes capped before the resampling ([`WorkingMesh::with_fill`]; 0 without).
    pub filled_holes: usize,
    /// Holes (boundary loops) of the repaired scan before any capping or resampling: the
    /// scan's own, not rims the resampling may leave.
    pub holes: usize,
}

/// Jacobi iterations of the caps' fairing ([`WorkingMesh::with_fill`]).
const FILL_FAIRING: usize = 50;

/// Largest area of all caps together, as a share of the open mesh's area, that
/// [`WorkingMesh::with_fill`] adds (6-camera synthetic scans lose 9–14% of their area).
pub const MAX_CAP_SHARE: f64 = 0.3;

impl WorkingMesh {
    /// Repair `input` (merge duplicates, move spike vertices back, drop degenerate faces,
    /// components under 1% of the area and far debris, orient outwards; the outliers are
    /// counted in [`WorkingMesh::outliers`]) and resample it to about `target` vertices: meshoptimizer
    /// simplification for finer meshes, 1-to-4 subdivision then simplification for coarser
    /// ones. The mesh's own units and orientation are kept.
    ///
    /// # Errors
    /// [`Error::Input`] for an empty mesh, one with fewer than [`MIN_FACES`] faces, or one
    /// the repair or simplifier cannot handle.
    pub fn new(input: &Mesh, target: usize) -> Result<WorkingMesh> {
        WorkingMesh::with_fill(input, target, false)
    }

    /// [`WorkingMesh::new`], and with `fill` every hole of the repaired mesh capped and faired
    /// ([`bodymark_mesh::holes::fill_holes_fair`]) before the resampling, unless the caps
    /// together would exceed [`MAX_CAP_SHARE`] of its area: scanner holes cut
    /// the heat flow and the geodesics the descriptors read (on 20 synthetic bodies with
    /// 6-camera holes the `phds` landmarks went from 18.5 to 14.0 mm mean error, though a cap
    /// over a hole that spans a limb and the torso webs them: elbows 10 → 24 mm). The caps'
    /// vertices are working vertices like the others; the back-map puts a landmark on one
    /// onto the input's nearest surface point.
    ///
    /// # Errors
    /// As [`WorkingMesh::new`].
    pub fn with_fill(input: &Mesh, target: usize, fill: bool) -> Result<WorkingMesh> {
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
        let (repaired, report) = repair(bare, &RepairOptions::default())
            .map_err(|e| Error::Input(format!("repairing the mesh failed: {e}")))?;
        // The debris the repair removed (not `1 − area after / before`: a spike's long faces
        // add area that moving it back takes away).
        let dropped = report.outliers.debris_area_fraction;
        if repaired.face_count() < MIN_FACES {
            return Err(Error::Input(format!(
                "after repair the mesh has only {} faces; is it a body surface?",
                repaired.face_count()
            )));
        }
        let (repaired, filled) = if fill {
            // caps that would make up much of the body (a front-only scan, a missing back) are
            // a guess, not a repair: then the mesh stays open
            let mut capped = repaired.clone();
            let f = bodymark_mesh::holes::fill_holes_fair(&mut capped, FILL_FAIRING);
            if f.area <= MAX_CAP_SHARE * repaired.area() {
                (capped, f.filled.holes)
            } else {
                (repaired, 0)
            }
        } else {
            (repaired, 0)
        };
        let base = if repaired.vertex_count() < target {
            subdivide_to(&repaired, target)
                .map_err(|e| Error::Input(format!("subdividing the mesh failed: {e}")))?
                .mesh
        } else {
            repaired
        };
        let simplified = simplify_snapped(&base, target)?;
        let mesh = drop_needles(&simplified);
        Ok(WorkingMesh {
            mesh,
            input_vertices: input.vertex_count(),
            dropped_area_fraction: dropped,
            outliers: report.outliers,
            filled_holes: filled,
            holes: report.boundary_loops,
        })
    }

    /// A warning for the prediction when the repair found outliers, e.g. "before detection:
    /// 1 spike vertex … moved back onto the surface".
    pub fn outlier_warning(&self) -> Option<String> {
        self.outliers
            .summary()
            .map(|s| format!("before detection: {s}"))
    }
}

/// The snapping step for the simplifier's decisions: the power of two nearest below 5% of the
/// median edge length, so that it is itself insensitive to small changes of the mesh.
pub fn decision_grid(mesh: &Mesh) -> f64 {
    let mut lengths: Vec<f64> = mesh
        .faces
        .iter()
        .flat_map(|&[a, b, c]| [(a, b), (b, c), (c, a)])
        .map(|(a, b)| (mesh.positions[a as usize] - mesh.positions[b as usize]).length())
        .filter(|l| *l > 0.0 && l.is_finite())
        .collect();
    if lengths.is_empty() {
        return 0.0;
    }
    let mid = lengths.len() / 2;
    let median = *lengths.select_nth_unstable_by(mid, f64::total_cmp).1;
    (0.05 * median).log2().floor().exp2()
}

/// Simplify `mesh` to about `target` vertices with every decision taken on the positions
/// snapped to [`decision_grid`] (an absolute grid, anchored at the origin), and the kept
/// vertices at their true positions.
///
/// The edge-collapse order of a quadric simplifier is a chaotic function of the positions:
/// without the snap, 1 nm of noise on a 7k-vertex body gives a different working mesh, and
/// every landmark moves by the difference between two triangulations (up to 2–4 cm). With it,
/// noise below the grid leaves the working mesh's triangulation unchanged unless a coordinate
/// crosses a grid line (probability about 2σ/grid per coordinate).
fn simplify_snapped(mesh: &Mesh, target: usize) -> Result<Mesh> {
    let grid = decision_grid(mesh);
    let snapped = Mesh {
        positions: if grid > 0.0 {
            mesh.positions
                .iter()
                .map(|p| (*p / grid).round() * grid)
                .collect()
        } else {
            mesh.positions.clone()
        },
        faces: mesh.faces.clone(),
        ..Default::default()
    };
    let s = simplify(&snapped, target, &SimplifyOptions::default())
        .map_err(|e| Error::Input(format!("simplifying the mesh failed: {e}")))?;
    let mut out = s.mesh;
    for (p, &o) in out.positions.iter_mut().zip(&s.original_vertex) {
        *p = mesh.positions[o as usize];
    }
    Ok(out)
}

/// Faces flatter than this (twice the area over the longest edge squared, i.e. the height over
/// the longest edge) are dropped from the working mesh.
///
/// Far above what invisible noise does to an exactly flat face (1 nm of noise on a 2 cm face
/// gives about 5e-8) and far below any face that carries geometry (1e-4 is an angle of
/// 0.006°): a flat face and its noisy copy are both dropped, so the working mesh does not
/// depend on the noise, and no sliver with huge cotangent weights reaches the eigensolver.
pub const NEEDLE_QUALITY: f64 = 1e-4;

/// `mesh` without its needle and cap faces (flatter than [`NEEDLE_QUALITY`], which the
/// cotangent Laplacian cannot weigh sensibly) and the vertices only they used: such a
/// vertex would have zero lumped mass and break the eigensolver.
fn drop_needles(mesh: &Mesh) -> Mesh {
    let needle = |f: usize| {
        let [a, b, c] = mesh.triangle(f);
        let (ab, bc, ca) = (b - a, c - b, a - c);
        let lmax2 = ab
            .length_squared()
            .max(bc.length_squared())
            .max(ca.length_squared());
        !(ab.cross(-ca).length() > NEEDLE_QUALITY * lmax2)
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
    fn capping_closes_the_holes_before_the_resampling() {
        let s = shapes::icosphere(1.0, 4);
        // two holes: the faces around vertices 0 and 1 (far apart on the sphere)
        let far = (0..s.vertex_count())
            .max_by(|&a, &b| {
                let (da, db) = (
                    s.positions[a].distance(s.positions[0]),
                    s.positions[b].distance(s.positions[0]),
                );
                da.total_cmp(&db)
            })
            .unwrap() as u32;
        let faces: Vec<[u32; 3]> = s
            .faces
            .iter()
            .copied()
            .filter(|f| !f.contains(&0) && !f.contains(&far))
            .collect();
        let holed = Mesh::new(s.positions.clone(), faces).unwrap();
        let open = WorkingMesh::new(&holed, 1000).unwrap();
        assert_eq!(open.filled_holes, 0);
        assert_eq!(open.holes, 2);
        assert_eq!(bodymark_mesh::holes::boundary_loops(&open.mesh).len(), 2);
        let capped = WorkingMesh::with_fill(&holed, 1000, true).unwrap();
        assert_eq!(capped.filled_holes, 2);
        assert!(bodymark_mesh::holes::boundary_loops(&capped.mesh).is_empty());
        let n = capped.mesh.vertex_count() as f64;
        assert!((n - 1000.0).abs() <= 0.05 * 1000.0, "{n}");
        // the faired caps continue the sphere: every working vertex near radius 1
        let worst = capped
            .mesh
            .positions
            .iter()
            .map(|p| (p.length() - 1.0).abs())
            .fold(0.0, f64::max);
        assert!(worst < 0.05, "{worst}");
        // half a sphere: a cap as large as the rest is a guess, and the mesh stays open
        let half: Vec<[u32; 3]> = s
            .faces
            .iter()
            .copied()
            .filter(|f| f.iter().all(|&v| s.positions[v as usize].z > -0.05))
            .collect();
        let half = Mesh::new(s.positions.clone(), half).unwrap();
        let w = WorkingMesh::with_fill(&half, 1000, true).unwrap();
        assert_eq!(w.filled_holes, 0);
        assert_eq!(w.holes, 1);
        assert_eq!(bodymark_mesh::holes::boundary_loops(&w.mesh).len(), 1);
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
