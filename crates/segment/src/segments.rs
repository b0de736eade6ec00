//! Segments (connected components of one label), their adjacency and the boundary curves
//! between them.

use crate::graph::MeshGraph;
use bodymark_mesh::{DVec3, Mesh};
use std::collections::BTreeMap;

/// The segments of a labelling.
#[derive(Debug, Clone)]
pub struct Segments {
    /// Segment of every vertex (`u32::MAX` for unlabelled vertices).
    pub of_vertex: Vec<u32>,
    /// Label of every segment.
    pub label: Vec<i32>,
    /// Area of every segment (sum of vertex areas).
    pub area: Vec<f64>,
    /// For each pair of touching segments `(a, b)` with `a < b`: the boundary curve.
    pub boundaries: BTreeMap<(u32, u32), Boundary>,
}

/// The boundary curve between two segments: the polyline through the midpoints of the edges
/// that join them (one piece per face that straddles the two).
#[derive(Debug, Clone, Default)]
pub struct Boundary {
    /// Total curve length (mesh units).
    pub length: f64,
    /// Length-weighted centre of the curve.
    pub centre: DVec3,
    /// Midpoints of the cut edges (with the edge's two vertices).
    pub cut_edges: Vec<(u32, u32)>,
}

impl Segments {
    /// Analyse `labels` on `mesh`.
    pub fn new(mesh: &Mesh, graph: &MeshGraph, labels: &[i32]) -> Segments {
        let (of_vertex, label) = graph.label_components(labels);
        let mut area = vec![0.0; label.len()];
        for (v, &s) in of_vertex.iter().enumerate() {
            if s != u32::MAX {
                area[s as usize] += graph.area[v];
            }
        }
        // Per segment pair: curve length, length-weighted sum of piece midpoints, cut edges.
        type Acc = (f64, DVec3, Vec<(u32, u32)>);
        let mut acc: BTreeMap<(u32, u32), Acc> = BTreeMap::new();
        let key = |a: u32, b: u32| (a.min(b), a.max(b));
        for &(u, v) in &graph.edges {
            let (su, sv) = (of_vertex[u as usize], of_vertex[v as usize]);
            if su != sv && su != u32::MAX && sv != u32::MAX {
                acc.entry(key(su, sv)).or_default().2.push((u, v));
            }
        }
        let mid = |a: u32, b: u32| (mesh.positions[a as usize] + mesh.positions[b as usize]) * 0.5;
        for t in &mesh.faces {
            let s = t.map(|v| of_vertex[v as usize]);
            if s.contains(&u32::MAX) {
                continue;
            }
            // Faces with exactly two segments: one curve piece between the two cut edges.
            let (odd, pair) = if s[0] == s[1] && s[1] != s[2] {
                (2, (0, 1))
            } else if s[1] == s[2] && s[0] != s[1] {
                (0, (1, 2))
            } else if s[0] == s[2] && s[0] != s[1] {
                (1, (0, 2))
            } else {
                continue;
            };
            let p = mid(t[odd], t[pair.0]);
            let q = mid(t[odd], t[pair.1]);
            let len = (p - q).length();
            let e = acc.entry(key(s[odd], s[pair.0])).or_default();
            e.0 += len;
            e.1 += (p + q) * 0.5 * len;
        }
        let boundaries = acc
            .into_iter()
            .map(|(k, (len, sum, cut))| {
                let centre = if len > 0.0 {
                    sum / len
                } else {
                    cut.iter().map(|&(a, b)| mid(a, b)).sum::<DVec3>() / cut.len().max(1) as f64
                };
                (
                    k,
                    Boundary {
                        length: len,
                        centre,
                        cut_edges: cut,
                    },
                )
            })
            .collect();
        Segments {
            of_vertex,
            label,
            area,
            boundaries,
        }
    }

    /// Number of segments.
    pub fn len(&self) -> usize {
        self.label.len()
    }

    /// `true` without segments.
    pub fn is_empty(&self) -> bool {
        self.label.is_empty()
    }

    /// Segments touching `s`, with the boundary.
    pub fn neighbours(&self, s: u32) -> impl Iterator<Item = (u32, &Boundary)> + '_ {
        self.boundaries.iter().filter_map(move |(&(a, b), bd)| {
            if a == s {
                Some((b, bd))
            } else if b == s {
                Some((a, bd))
            } else {
                None
            }
        })
    }

    /// The boundary between two segments, if they touch.
    pub fn boundary(&self, a: u32, b: u32) -> Option<&Boundary> {
        self.boundaries.get(&(a.min(b), a.max(b)))
    }

    /// Segments with label `l`, largest first.
    pub fn with_label(&self, l: usize) -> Vec<u32> {
        let mut v: Vec<u32> = (0..self.len() as u32)
            .filter(|&s| self.label[s as usize] == l as i32)
            .collect();
        v.sort_by(|&a, &b| {
            self.area[b as usize]
                .total_cmp(&self.area[a as usize])
                .then(a.cmp(&b))
        });
        v
    }

    /// Vertices of segment `s`.
    pub fn vertices(&self, s: u32) -> Vec<u32> {
        (0..self.of_vertex.len() as u32)
            .filter(|&v| self.of_vertex[v as usize] == s)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::shapes;

    #[test]
    fn hemispheres_meet_on_the_equator() {
        let m = shapes::icosphere(1.0, 4);
        let g = MeshGraph::new(&m);
        let labels: Vec<i32> = m.positions.iter().map(|p| (p.z > 0.0) as i32).collect();
        let s = Segments::new(&m, &g, &labels);
        assert_eq!(s.len(), 2);
        let b = s.boundary(0, 1).unwrap();
        // The curve zig-zags around the equator: length a little over 2π, centre ≈ origin.
        let ratio = b.length / (2.0 * std::f64::consts::PI);
        assert!(ratio > 0.99 && ratio < 1.15, "{}", b.length);
        assert!(b.centre.length() < 0.05);
        assert_eq!(s.neighbours(0).count(), 1);
        let total: f64 = s.area.iter().sum();
        assert!((total - m.area()).abs() < 1e-9);
    }
}
