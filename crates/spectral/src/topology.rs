//! Combinatorial helpers on indexed triangle meshes: edges, vertex neighbourhoods, boundary,
//! connected components.

use bodymark_mesh::Mesh;

/// Undirected edge graph of a mesh: sorted neighbour lists in compressed form.
#[derive(Debug, Clone)]
pub struct VertexGraph {
    /// `start[i]..start[i+1]` indexes the neighbours of vertex `i` in `neighbors`.
    pub start: Vec<usize>,
    /// Neighbour vertex indices, sorted per vertex.
    pub neighbors: Vec<u32>,
}

impl VertexGraph {
    /// The edge graph of `mesh` (an edge for every side of every face, duplicates folded).
    pub fn new(mesh: &Mesh) -> Self {
        let (cp, ri) = crate::sparse::adjacency_pattern(mesh.vertex_count(), &mesh.faces);
        let n = mesh.vertex_count();
        let mut start = Vec::with_capacity(n + 1);
        let mut neighbors = Vec::with_capacity(ri.len().saturating_sub(n));
        start.push(0);
        for j in 0..n {
            for &i in &ri[cp[j]..cp[j + 1]] {
                if i != j {
                    neighbors.push(i as u32);
                }
            }
            start.push(neighbors.len());
        }
        VertexGraph { start, neighbors }
    }

    /// Neighbours of vertex `i`.
    #[inline]
    pub fn of(&self, i: usize) -> &[u32] {
        &self.neighbors[self.start[i]..self.start[i + 1]]
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.start.len() - 1
    }

    /// `true` for a graph without vertices.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Connected components of the vertices through faces. Returns the component of every vertex
/// (`0..count`, numbered in order of first appearance by vertex index) and the count. A vertex
/// on no face is its own component.
pub fn connected_components(mesh: &Mesh) -> (Vec<u32>, usize) {
    let n = mesh.vertex_count();
    let mut parent: Vec<u32> = (0..n as u32).collect();
    fn root(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            let p = parent[x as usize];
            parent[x as usize] = parent[p as usize];
            x = p;
        }
        x
    }
    for &[a, b, c] in &mesh.faces {
        for (u, v) in [(a, b), (b, c)] {
            let (ru, rv) = (root(&mut parent, u), root(&mut parent, v));
            if ru != rv {
                let (lo, hi) = (ru.min(rv), ru.max(rv));
                parent[hi as usize] = lo;
            }
        }
    }
    let mut label = vec![u32::MAX; n];
    let mut comp = vec![0u32; n];
    let mut count = 0usize;
    for i in 0..n {
        let r = root(&mut parent, i as u32) as usize;
        if label[r] == u32::MAX {
            label[r] = count as u32;
            count += 1;
        }
        comp[i] = label[r];
    }
    (comp, count)
}

/// `true` for every vertex on a boundary edge (an edge with exactly one incident face).
pub fn boundary_vertices(mesh: &Mesh) -> Vec<bool> {
    let mut edges: Vec<(u32, u32)> = mesh
        .faces
        .iter()
        .flat_map(|&[a, b, c]| [(a, b), (b, c), (c, a)])
        .filter(|(a, b)| a != b)
        .map(|(a, b)| (a.min(b), a.max(b)))
        .collect();
    edges.sort_unstable();
    let mut on = vec![false; mesh.vertex_count()];
    let mut k = 0;
    while k < edges.len() {
        let mut m = k + 1;
        while m < edges.len() && edges[m] == edges[k] {
            m += 1;
        }
        if m - k == 1 {
            on[edges[k].0 as usize] = true;
            on[edges[k].1 as usize] = true;
        }
        k = m;
    }
    on
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::{shapes, DVec3};

    #[test]
    fn components_boundary_and_graph() {
        let mut m = shapes::grid(3, 3, 1.0, 1.0);
        let n0 = m.vertex_count() as u32;
        // A second, separate triangle and an isolated vertex.
        m.positions.extend([
            DVec3::new(5.0, 0.0, 0.0),
            DVec3::new(6.0, 0.0, 0.0),
            DVec3::new(5.0, 1.0, 0.0),
            DVec3::ZERO,
        ]);
        m.faces.push([n0, n0 + 1, n0 + 2]);
        let (comp, count) = connected_components(&m);
        assert_eq!(count, 3);
        assert_eq!(comp[0], 0);
        assert_eq!(comp[n0 as usize], 1);
        assert_eq!(comp[n0 as usize + 3], 2);
        let b = boundary_vertices(&m);
        // The grid's centre vertex (index 4 of a 3×3 grid) is interior.
        let interior = b.iter().take(n0 as usize).filter(|x| !**x).count();
        assert_eq!(interior, 1);
        let g = VertexGraph::new(&m);
        assert_eq!(g.of(n0 as usize), &[n0 + 1, n0 + 2]);
        assert!(g.of(n0 as usize + 3).is_empty());
        assert!(boundary_vertices(&shapes::icosphere(1.0, 1))
            .iter()
            .all(|x| !x));
    }
}
