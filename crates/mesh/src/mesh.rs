//! The indexed triangle mesh and points on its surface.

use crate::{Error, Result};
use glam::{DMat3, DVec3};
use serde::{Deserialize, Serialize};

/// An indexed triangle mesh with `f64` positions and optional per-vertex attributes.
///
/// * `positions` – `#V` vertex positions, in the mesh's own units.
/// * `faces` – `#F` triangles as vertex indices, counter-clockwise seen from outside.
/// * `normals` – optional `#V` unit normals (as read from a file or computed).
/// * `colors` – optional `#V` RGB colours.
/// * `labels` – optional `#V` integer labels (body parts, segments; `-1` = none).
///
/// **Invariant** (checked by [`Mesh::new`] and [`Mesh::validate`]): every face index is
/// `< #V`, every position is finite and every attribute has `#V` entries. Functions that build
/// a `Mesh` field by field must call [`Mesh::validate`] before handing it on.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Mesh {
    /// Vertex positions, `#V`.
    pub positions: Vec<DVec3>,
    /// Triangles, `#F`, as indices into `positions`.
    pub faces: Vec<[u32; 3]>,
    /// Optional per-vertex normals, `#V`.
    pub normals: Option<Vec<DVec3>>,
    /// Optional per-vertex RGB colours, `#V`.
    pub colors: Option<Vec<[u8; 3]>>,
    /// Optional per-vertex integer labels, `#V` (`-1` = unlabelled).
    pub labels: Option<Vec<i32>>,
}

/// An axis-aligned bounding box.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Aabb {
    /// Smallest corner.
    pub min: DVec3,
    /// Largest corner.
    pub max: DVec3,
}

impl Aabb {
    /// The box of a set of points, or `None` when there are none.
    pub fn from_points<'a>(points: impl IntoIterator<Item = &'a DVec3>) -> Option<Aabb> {
        let mut it = points.into_iter();
        let first = *it.next()?;
        let (min, max) = it.fold((first, first), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
        Some(Aabb { min, max })
    }
    /// `max - min`.
    pub fn extent(&self) -> DVec3 {
        self.max - self.min
    }
    /// Length of the diagonal.
    pub fn diagonal(&self) -> f64 {
        self.extent().length()
    }
    /// Centre of the box.
    pub fn center(&self) -> DVec3 {
        (self.min + self.max) * 0.5
    }
}

/// A point on a mesh surface: a face and barycentric coordinates on it.
///
/// The position is `bary[0]·p0 + bary[1]·p1 + bary[2]·p2` where `p0, p1, p2` are the face's
/// corners in order; the coordinates are non-negative and sum to one for points inside the face.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SurfacePoint {
    /// Face index.
    pub face: u32,
    /// Barycentric coordinates on that face.
    pub bary: [f64; 3],
}

impl SurfacePoint {
    /// The surface point that sits exactly on corner `corner` (0, 1 or 2) of `face`.
    pub fn at_corner(face: u32, corner: usize) -> Self {
        let mut bary = [0.0; 3];
        bary[corner] = 1.0;
        SurfacePoint { face, bary }
    }

    /// The face corner with the largest barycentric weight (0, 1 or 2).
    pub fn dominant_corner(&self) -> usize {
        let b = self.bary;
        if b[0] >= b[1] && b[0] >= b[2] {
            0
        } else if b[1] >= b[2] {
            1
        } else {
            2
        }
    }
}

impl Mesh {
    /// Build a mesh from positions and faces and check it.
    ///
    /// # Errors
    /// [`Error::NonFinite`] or [`Error::IndexOutOfRange`] when the invariant does not hold.
    pub fn new(positions: Vec<DVec3>, faces: Vec<[u32; 3]>) -> Result<Mesh> {
        let m = Mesh {
            positions,
            faces,
            ..Default::default()
        };
        m.validate()?;
        Ok(m)
    }

    /// Check the invariant: finite positions, face indices in range, attribute lengths.
    ///
    /// # Errors
    /// The first violation found, naming the vertex or face.
    pub fn validate(&self) -> Result<()> {
        let n = self.positions.len();
        for (i, p) in self.positions.iter().enumerate() {
            if !p.is_finite() {
                return Err(Error::NonFinite {
                    vertex: i,
                    value: p.to_array(),
                });
            }
        }
        for (f, tri) in self.faces.iter().enumerate() {
            for &v in tri {
                if v as usize >= n {
                    return Err(Error::IndexOutOfRange {
                        face: f,
                        index: v as i64,
                        vertex_count: n,
                    });
                }
            }
        }
        let check = |attribute: &'static str, len: Option<usize>| match len {
            Some(len) if len != n => Err(Error::AttributeLength {
                attribute,
                len,
                vertex_count: n,
            }),
            _ => Ok(()),
        };
        check("normals", self.normals.as_ref().map(Vec::len))?;
        check("colors", self.colors.as_ref().map(Vec::len))?;
        check("labels", self.labels.as_ref().map(Vec::len))?;
        Ok(())
    }

    /// Number of vertices `#V`.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Number of faces `#F`.
    pub fn face_count(&self) -> usize {
        self.faces.len()
    }

    /// `true` when the mesh has no faces.
    pub fn is_empty(&self) -> bool {
        self.faces.is_empty()
    }

    /// The three corner positions of face `f`.
    ///
    /// # Panics
    /// If `f >= #F`.
    #[inline]
    pub fn triangle(&self, f: usize) -> [DVec3; 3] {
        let [a, b, c] = self.faces[f];
        [
            self.positions[a as usize],
            self.positions[b as usize],
            self.positions[c as usize],
        ]
    }

    /// Area of face `f`.
    #[inline]
    pub fn face_area(&self, f: usize) -> f64 {
        let [a, b, c] = self.triangle(f);
        0.5 * (b - a).cross(c - a).length()
    }

    /// Areas of all faces, `#F`.
    pub fn face_areas(&self) -> Vec<f64> {
        (0..self.faces.len()).map(|f| self.face_area(f)).collect()
    }

    /// Total surface area.
    pub fn area(&self) -> f64 {
        (0..self.faces.len()).map(|f| self.face_area(f)).sum()
    }

    /// Unit normal of face `f` (zero for a degenerate face), oriented by the right-hand rule.
    #[inline]
    pub fn face_normal(&self, f: usize) -> DVec3 {
        let [a, b, c] = self.triangle(f);
        (b - a).cross(c - a).normalize_or_zero()
    }

    /// Unit face normals, `#F`.
    pub fn face_normals(&self) -> Vec<DVec3> {
        (0..self.faces.len()).map(|f| self.face_normal(f)).collect()
    }

    /// Area-weighted unit vertex normals, `#V` (zero for isolated vertices).
    pub fn vertex_normals(&self) -> Vec<DVec3> {
        let mut n = vec![DVec3::ZERO; self.positions.len()];
        for (f, tri) in self.faces.iter().enumerate() {
            let [a, b, c] = self.triangle(f);
            let w = (b - a).cross(c - a); // length = 2·area, so this is area-weighted
            for &v in tri {
                n[v as usize] += w;
            }
        }
        n.iter_mut().for_each(|x| *x = x.normalize_or_zero());
        n
    }

    /// Signed enclosed volume `Σ_f (p0 × p1)·p2 / 6`; meaningful only for closed meshes,
    /// positive when the faces are oriented outwards.
    pub fn signed_volume(&self) -> f64 {
        (0..self.faces.len())
            .map(|f| {
                let [a, b, c] = self.triangle(f);
                a.cross(b).dot(c)
            })
            .sum::<f64>()
            / 6.0
    }

    /// Enclosed volume when the mesh is closed (every edge has two faces) and consistently
    /// oriented; `None` otherwise. Negative when the faces point inwards. Builds a
    /// [`crate::topology::Topology`]; reuse [`Mesh::signed_volume`] when that is known.
    pub fn closed_volume(&self) -> Option<f64> {
        let t = crate::topology::Topology::new(self);
        (t.is_closed() && t.is_consistently_oriented()).then(|| self.signed_volume())
    }

    /// Bounding box of the vertices, or `None` for a mesh without vertices.
    pub fn bounding_box(&self) -> Option<Aabb> {
        Aabb::from_points(&self.positions)
    }

    /// Area-weighted centroid of the surface (falls back to the vertex mean without faces).
    pub fn surface_centroid(&self) -> DVec3 {
        let mut acc = DVec3::ZERO;
        let mut total = 0.0;
        for f in 0..self.faces.len() {
            let [a, b, c] = self.triangle(f);
            let w = 0.5 * (b - a).cross(c - a).length();
            acc += (a + b + c) * (w / 3.0);
            total += w;
        }
        if total > 0.0 {
            acc / total
        } else if !self.positions.is_empty() {
            self.positions.iter().copied().sum::<DVec3>() / self.positions.len() as f64
        } else {
            DVec3::ZERO
        }
    }

    /// Mean edge length over all face edges (each interior edge counted twice; edges at a
    /// non-finite vertex left out, 0 when none is left).
    pub fn mean_edge_length(&self) -> f64 {
        if self.faces.is_empty() {
            return 0.0;
        }
        let (mut s, mut n) = (0.0, 0usize);
        for f in 0..self.faces.len() {
            let [a, b, c] = self.triangle(f);
            for l in [(b - a).length(), (c - b).length(), (a - c).length()] {
                // an edge at a non-finite vertex has no length
                if l.is_finite() {
                    s += l;
                    n += 1;
                }
            }
        }
        if n == 0 {
            0.0
        } else {
            s / n as f64
        }
    }

    /// Position of a surface point.
    ///
    /// # Panics
    /// If `p.face >= #F`.
    #[inline]
    pub fn point_at(&self, p: &SurfacePoint) -> DVec3 {
        let [a, b, c] = self.triangle(p.face as usize);
        a * p.bary[0] + b * p.bary[1] + c * p.bary[2]
    }

    /// The vertex of a surface point nearest to it (its dominant corner).
    pub fn nearest_corner(&self, p: &SurfacePoint) -> u32 {
        self.faces[p.face as usize][p.dominant_corner()]
    }

    /// Apply `x ↦ R·x + t` to positions, and `R` (re-normalised) to normals.
    pub fn transform(&mut self, rotation: DMat3, translation: DVec3) {
        for p in &mut self.positions {
            *p = rotation * *p + translation;
        }
        if let Some(ns) = &mut self.normals {
            for n in ns {
                *n = (rotation * *n).normalize_or_zero();
            }
        }
    }

    /// Multiply every coordinate by `s`.
    pub fn scale(&mut self, s: f64) {
        for p in &mut self.positions {
            *p *= s;
        }
    }

    /// Reverse the orientation of every face.
    pub fn flip_faces(&mut self) {
        for f in &mut self.faces {
            f.swap(1, 2);
        }
    }

    /// The sub-mesh made of the faces for which `keep_face` is true, with unreferenced vertices
    /// dropped. Returns the mesh and, for each new vertex, its index in `self`.
    pub fn submesh(&self, mut keep_face: impl FnMut(usize) -> bool) -> (Mesh, Vec<u32>) {
        let mut new_index = vec![u32::MAX; self.positions.len()];
        let mut old_of_new = Vec::new();
        let mut faces = Vec::new();
        for (f, tri) in self.faces.iter().enumerate() {
            if !keep_face(f) {
                continue;
            }
            let mut t = [0u32; 3];
            for (k, &v) in tri.iter().enumerate() {
                let slot = &mut new_index[v as usize];
                if *slot == u32::MAX {
                    *slot = old_of_new.len() as u32;
                    old_of_new.push(v);
                }
                t[k] = *slot;
            }
            faces.push(t);
        }
        let pick = |i: &u32| *i as usize;
        let mesh = Mesh {
            positions: old_of_new.iter().map(|i| self.positions[pick(i)]).collect(),
            faces,
            normals: self
                .normals
                .as_ref()
                .map(|n| old_of_new.iter().map(|i| n[pick(i)]).collect()),
            colors: self
                .colors
                .as_ref()
                .map(|c| old_of_new.iter().map(|i| c[pick(i)]).collect()),
            labels: self
                .labels
                .as_ref()
                .map(|l| old_of_new.iter().map(|i| l[pick(i)]).collect()),
        };
        (mesh, old_of_new)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_edge_length_leaves_out_edges_at_non_finite_vertices() {
        // two unit right triangles sharing the edge 0-2 (legs 1, hypotenuse √2)
        let mut m = Mesh {
            positions: vec![DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y],
            faces: vec![[0, 1, 2], [0, 2, 3]],
            ..Default::default()
        };
        let want = (4.0 + 2.0 * 2f64.sqrt()) / 6.0;
        assert!((m.mean_edge_length() - want).abs() < 1e-12);
        m.positions[3] = DVec3::new(f64::NAN, 0.0, 0.0);
        // the second face keeps only its edge 0-2
        let want = (2.0 + 2.0 * 2f64.sqrt()) / 4.0;
        assert!((m.mean_edge_length() - want).abs() < 1e-12);
        assert_eq!(Mesh::default().mean_edge_length(), 0.0);
    }

    fn tetra() -> Mesh {
        // Outward-oriented unit right tetrahedron.
        Mesh::new(
            vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z],
            vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        )
        .unwrap()
    }

    #[test]
    fn tetra_volume_area_and_normals() {
        let m = tetra();
        assert!((m.signed_volume() - 1.0 / 6.0).abs() < 1e-15);
        let expected_area = 1.5 + 3f64.sqrt() / 2.0;
        assert!((m.area() - expected_area).abs() < 1e-12);
        // The normal of the face on z = 0 points down (outwards).
        assert!((m.face_normal(0) - DVec3::NEG_Z).length() < 1e-12);
        assert!((m.closed_volume().unwrap() - 1.0 / 6.0).abs() < 1e-15);
        let (open, _) = m.submesh(|f| f > 0);
        assert_eq!(open.closed_volume(), None);
        let mut flipped = m.clone();
        flipped.flip_faces();
        assert!((flipped.signed_volume() + 1.0 / 6.0).abs() < 1e-15);
        for n in m.vertex_normals() {
            assert!((n.length() - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn validation_names_the_problem() {
        let e = Mesh::new(vec![DVec3::ZERO, DVec3::X], vec![[0, 1, 2]]).unwrap_err();
        assert!(e.to_string().contains("face 0 refers to vertex 2"), "{e}");
        let e = Mesh::new(vec![DVec3::new(f64::NAN, 0.0, 0.0)], vec![]).unwrap_err();
        assert!(matches!(e, Error::NonFinite { vertex: 0, .. }));
        let mut m = tetra();
        m.labels = Some(vec![0; 3]);
        assert!(matches!(
            m.validate(),
            Err(Error::AttributeLength { len: 3, .. })
        ));
    }

    #[test]
    fn surface_points_and_submesh() {
        let m = tetra();
        let p = SurfacePoint {
            face: 3,
            bary: [0.2, 0.3, 0.5],
        };
        let x = m.point_at(&p);
        assert!((x - DVec3::new(0.2, 0.3, 0.5)).length() < 1e-15);
        assert_eq!(m.nearest_corner(&p), 3);
        let (sub, map) = m.submesh(|f| f == 3);
        assert_eq!(sub.face_count(), 1);
        assert_eq!(map, vec![1, 2, 3]);
        sub.validate().unwrap();
        let bb = m.bounding_box().unwrap();
        assert_eq!(bb.extent(), DVec3::ONE);
    }
}
