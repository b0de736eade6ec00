//! Edge and incidence tables of a triangle mesh, shared by the geodesic solver and the
//! surface walker.

use bodymark_mesh::{Mesh, SurfacePoint};
use std::collections::HashMap;

/// Barycentric coordinates at or below this are treated as zero: the point lies on the
/// opposite edge (or, with two such coordinates, on a corner).
pub(crate) const BARY_EPS: f64 = 1e-9;

/// Undirected edges, face–edge, edge–face and vertex–face incidence of a mesh.
///
/// Edge `k` of a face joins its corners `k` and `(k + 1) % 3`. Works on any triangle soup:
/// an edge may have one face (boundary), two (manifold) or more (non-manifold).
#[derive(Debug, Clone)]
pub struct Topology {
    /// Edges as `(a, b)` with `a < b`.
    pub edges: Vec<[u32; 2]>,
    /// For each face, its three edges: edge `k` joins corners `k` and `k + 1`.
    pub face_edges: Vec<[u32; 3]>,
    edge_face_offsets: Vec<u32>,
    edge_face_list: Vec<u32>,
    vertex_face_offsets: Vec<u32>,
    vertex_face_list: Vec<u32>,
}

impl Topology {
    /// Build the tables for `mesh` (`O(#F)` time and memory).
    pub fn new(mesh: &Mesh) -> Topology {
        let nv = mesh.vertex_count();
        let mut index: HashMap<(u32, u32), u32> = HashMap::with_capacity(mesh.face_count() * 2);
        let mut edges: Vec<[u32; 2]> = Vec::with_capacity(mesh.face_count() * 3 / 2 + 1);
        let mut face_edges = Vec::with_capacity(mesh.face_count());
        for tri in &mesh.faces {
            let mut fe = [0u32; 3];
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                let key = (a.min(b), a.max(b));
                let next = edges.len() as u32;
                let e = *index.entry(key).or_insert_with(|| {
                    edges.push([key.0, key.1]);
                    next
                });
                fe[k] = e;
            }
            face_edges.push(fe);
        }
        let (edge_face_offsets, edge_face_list) = csr(
            edges.len(),
            face_edges
                .iter()
                .enumerate()
                .flat_map(|(f, fe)| fe.iter().map(move |&e| (e as usize, f as u32))),
        );
        let (vertex_face_offsets, vertex_face_list) = csr(
            nv,
            mesh.faces
                .iter()
                .enumerate()
                .flat_map(|(f, t)| t.iter().map(move |&v| (v as usize, f as u32))),
        );
        Topology {
            edges,
            face_edges,
            edge_face_offsets,
            edge_face_list,
            vertex_face_offsets,
            vertex_face_list,
        }
    }

    /// Number of edges.
    pub fn edge_count(&self) -> usize {
        self.edges.len()
    }

    /// The faces that share edge `e`.
    #[inline]
    pub fn edge_faces(&self, e: u32) -> &[u32] {
        let e = e as usize;
        &self.edge_face_list
            [self.edge_face_offsets[e] as usize..self.edge_face_offsets[e + 1] as usize]
    }

    /// The faces around vertex `v`.
    #[inline]
    pub fn vertex_faces(&self, v: u32) -> &[u32] {
        let v = v as usize;
        &self.vertex_face_list
            [self.vertex_face_offsets[v] as usize..self.vertex_face_offsets[v + 1] as usize]
    }

    /// The faces a surface point lies in: its own face, plus the neighbours across an edge it
    /// lies on, or every face around a corner it sits on. Sorted, without duplicates.
    pub fn faces_of_point(&self, mesh: &Mesh, p: &SurfacePoint) -> Vec<u32> {
        let tri = mesh.faces[p.face as usize];
        let zeros: Vec<usize> = (0..3).filter(|&k| p.bary[k] <= BARY_EPS).collect();
        let mut out = match zeros.len() {
            1 => {
                // On the edge opposite corner z: the edge joining corners z+1 and z+2, which is
                // edge index (z + 1) % 3.
                let e = self.face_edges[p.face as usize][(zeros[0] + 1) % 3];
                self.edge_faces(e).to_vec()
            }
            2 => {
                let corner = (0..3).find(|k| !zeros.contains(k)).unwrap_or(0);
                self.vertex_faces(tri[corner]).to_vec()
            }
            _ => vec![p.face],
        };
        if !out.contains(&p.face) {
            out.push(p.face);
        }
        out.sort_unstable();
        out.dedup();
        out
    }

    /// The face on the other side of edge `e` from face `f`, if exactly one exists (the
    /// first other face for a non-manifold edge).
    pub fn across(&self, e: u32, f: u32) -> Option<u32> {
        self.edge_faces(e).iter().copied().find(|&g| g != f)
    }
}

/// Compressed sparse rows from `(row, value)` pairs.
fn csr(rows: usize, pairs: impl Iterator<Item = (usize, u32)> + Clone) -> (Vec<u32>, Vec<u32>) {
    let mut counts = vec![0u32; rows + 1];
    for (r, _) in pairs.clone() {
        counts[r + 1] += 1;
    }
    for i in 0..rows {
        counts[i + 1] += counts[i];
    }
    let mut fill = counts.clone();
    let mut list = vec![0u32; counts[rows] as usize];
    for (r, v) in pairs {
        list[fill[r] as usize] = v;
        fill[r] += 1;
    }
    (counts, list)
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::shapes;

    #[test]
    fn closed_sphere_has_two_faces_per_edge() {
        let m = shapes::icosphere(1.0, 2);
        let t = Topology::new(&m);
        // Euler: V - E + F = 2.
        assert_eq!(
            m.vertex_count() as i64 - t.edge_count() as i64 + m.face_count() as i64,
            2
        );
        for e in 0..t.edge_count() as u32 {
            assert_eq!(t.edge_faces(e).len(), 2);
        }
        let total: usize = (0..m.vertex_count() as u32)
            .map(|v| t.vertex_faces(v).len())
            .sum();
        assert_eq!(total, 3 * m.face_count());
    }

    #[test]
    fn faces_of_points_on_edges_and_corners() {
        let m = shapes::grid(3, 3, 1.0, 1.0);
        let t = Topology::new(&m);
        let inside = SurfacePoint {
            face: 4,
            bary: [0.2, 0.3, 0.5],
        };
        assert_eq!(t.faces_of_point(&m, &inside), vec![4]);
        let on_edge = SurfacePoint {
            face: 4,
            bary: [0.5, 0.5, 0.0],
        };
        let fs = t.faces_of_point(&m, &on_edge);
        assert!(
            fs.contains(&4) && (1..=2).contains(&(fs.len() - 1)),
            "{fs:?}"
        );
        let corner = SurfacePoint::at_corner(4, 0);
        let v = m.faces[4][0];
        let mut expected = t.vertex_faces(v).to_vec();
        expected.sort_unstable();
        assert_eq!(t.faces_of_point(&m, &corner), expected);
    }
}
