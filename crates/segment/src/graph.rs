//! The vertex graph of a mesh with edge lengths and vertex areas, shortest paths on it and
//! connected components of labelled vertex sets.

use bodymark_mesh::Mesh;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Undirected vertex graph of a triangle mesh (one edge per distinct face side) in compressed
/// form, with Euclidean edge lengths and lumped (one-third) vertex areas.
#[derive(Debug, Clone)]
pub struct MeshGraph {
    /// `start[i]..start[i+1]` indexes the neighbours of vertex `i`.
    pub start: Vec<usize>,
    /// Neighbour indices.
    pub neighbors: Vec<u32>,
    /// Length of the edge to each neighbour (mesh units).
    pub lengths: Vec<f64>,
    /// One third of the area of the faces around each vertex (mesh units²).
    pub area: Vec<f64>,
    /// Each undirected edge once, `(a, b)` with `a < b`.
    pub edges: Vec<(u32, u32)>,
}

impl MeshGraph {
    /// Build the graph of `mesh`.
    pub fn new(mesh: &Mesh) -> MeshGraph {
        let n = mesh.vertex_count();
        let mut pairs: Vec<(u32, u32)> = Vec::with_capacity(mesh.faces.len() * 6);
        let mut area = vec![0.0; n];
        for (f, t) in mesh.faces.iter().enumerate() {
            let a = mesh.face_area(f) / 3.0;
            for k in 0..3 {
                let (u, v) = (t[k], t[(k + 1) % 3]);
                if u != v {
                    pairs.push((u, v));
                    pairs.push((v, u));
                }
                area[t[k] as usize] += a;
            }
        }
        pairs.sort_unstable();
        pairs.dedup();
        let mut start = vec![0usize; n + 1];
        for &(u, _) in &pairs {
            start[u as usize + 1] += 1;
        }
        for i in 0..n {
            start[i + 1] += start[i];
        }
        let neighbors: Vec<u32> = pairs.iter().map(|p| p.1).collect();
        let lengths: Vec<f64> = pairs
            .iter()
            .map(|&(u, v)| (mesh.positions[u as usize] - mesh.positions[v as usize]).length())
            .collect();
        let edges = pairs.iter().copied().filter(|&(u, v)| u < v).collect();
        MeshGraph {
            start,
            neighbors,
            lengths,
            area,
            edges,
        }
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.area.len()
    }

    /// `true` without vertices.
    pub fn is_empty(&self) -> bool {
        self.area.is_empty()
    }

    /// Neighbours of `v` and the edge lengths to them.
    #[inline]
    pub fn ring(&self, v: usize) -> (&[u32], &[f64]) {
        let r = self.start[v]..self.start[v + 1];
        (&self.neighbors[r.clone()], &self.lengths[r])
    }

    /// Shortest edge-path distance from the nearest seed `(vertex, initial distance)`, up to
    /// `max_distance` (farther vertices get `f64::INFINITY`). Dijkstra (1959) with a binary
    /// heap; an upper bound of the geodesic distance.
    pub fn dijkstra(&self, seeds: &[(u32, f64)], max_distance: f64) -> Vec<f64> {
        let mut dist = vec![f64::INFINITY; self.len()];
        self.dijkstra_into(seeds, max_distance, &mut dist, None);
        dist
    }

    /// [`MeshGraph::dijkstra`] into a caller's buffer (reset here), optionally restricted to
    /// vertices where `allowed` is true; returns the vertices reached, in order of settling.
    pub fn dijkstra_into(
        &self,
        seeds: &[(u32, f64)],
        max_distance: f64,
        dist: &mut [f64],
        allowed: Option<&dyn Fn(usize) -> bool>,
    ) -> Vec<u32> {
        dist.iter_mut().for_each(|d| *d = f64::INFINITY);
        let mut heap = BinaryHeap::new();
        for &(s, d0) in seeds {
            if (s as usize) < dist.len() && d0 < dist[s as usize] {
                dist[s as usize] = d0;
                heap.push(Entry {
                    dist: d0,
                    vertex: s,
                });
            }
        }
        let mut settled = Vec::new();
        while let Some(Entry { dist: d, vertex }) = heap.pop() {
            let v = vertex as usize;
            if d > dist[v] {
                continue;
            }
            settled.push(vertex);
            let (nb, len) = self.ring(v);
            for (&w, &l) in nb.iter().zip(len) {
                let nd = d + l;
                let wi = w as usize;
                if nd < dist[wi] && nd <= max_distance && allowed.is_none_or(|f| f(wi)) {
                    dist[wi] = nd;
                    heap.push(Entry {
                        dist: nd,
                        vertex: w,
                    });
                }
            }
        }
        settled
    }

    /// Connected components of the vertices with `label[v] == l`, for every label `l ≥ 0`,
    /// through graph edges whose ends share the label. Returns the component id of every vertex
    /// (`u32::MAX` for negative labels) and, per component, its label.
    pub fn label_components(&self, label: &[i32]) -> (Vec<u32>, Vec<i32>) {
        let n = self.len();
        let mut comp = vec![u32::MAX; n];
        let mut comp_label = Vec::new();
        let mut stack = Vec::new();
        for s in 0..n {
            if comp[s] != u32::MAX || label[s] < 0 {
                continue;
            }
            let id = comp_label.len() as u32;
            comp_label.push(label[s]);
            comp[s] = id;
            stack.push(s);
            while let Some(v) = stack.pop() {
                for &w in self.ring(v).0 {
                    let w = w as usize;
                    if comp[w] == u32::MAX && label[w] == label[s] {
                        comp[w] = id;
                        stack.push(w);
                    }
                }
            }
        }
        (comp, comp_label)
    }
}

/// Heap entry ordered by smallest distance first (ties by vertex index, for determinism).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Entry {
    dist: f64,
    vertex: u32,
}

impl Eq for Entry {}

impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .dist
            .total_cmp(&self.dist)
            .then_with(|| other.vertex.cmp(&self.vertex))
    }
}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::shapes;

    #[test]
    fn grid_distances_areas_and_components() {
        let m = shapes::grid(5, 5, 4.0, 4.0);
        let g = MeshGraph::new(&m);
        assert_eq!(g.len(), 25);
        let total: f64 = g.area.iter().sum();
        assert!((total - m.area()).abs() < 1e-12);
        let d = g.dijkstra(&[(0, 0.0)], f64::INFINITY);
        // Along the axis: exact.
        let far_x = (0..25)
            .find(|&i| {
                (m.positions[i] - m.positions[0]).length() > 3.99
                    && m.positions[i].y == m.positions[0].y
            })
            .unwrap();
        assert!((d[far_x] - 4.0).abs() < 1e-12);
        // Never shorter than the straight line.
        for (i, p) in m.positions.iter().enumerate() {
            assert!(d[i] >= (*p - m.positions[0]).length() - 1e-12);
        }
        // Truncation.
        let t = g.dijkstra(&[(0, 0.0)], 1.5);
        assert!(t.iter().filter(|v| v.is_finite()).all(|&v| v <= 1.5));
        // Two labels split by x: two components, one per label.
        let labels: Vec<i32> = m
            .positions
            .iter()
            .map(|p| (p.x > m.positions[0].x + 2.0) as i32)
            .collect();
        let (comp, cl) = g.label_components(&labels);
        assert_eq!(cl.len(), 2);
        assert!(comp.iter().all(|&c| c < 2));
    }
}
