//! Shortest paths along mesh edges.

use crate::topology::VertexGraph;
use bodymark_mesh::{Mesh, SurfacePoint};
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Heap entry ordered by smallest distance first.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Entry {
    pub dist: f64,
    pub vertex: u32,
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

/// Length of the shortest edge path from the nearest of `sources` to every vertex, `#V` values
/// in mesh units (`f64::INFINITY` where no path exists).
///
/// Implements Dijkstra 1959 with a binary heap on the edge graph, edge weights the Euclidean
/// edge lengths. Always an upper bound of the geodesic distance (paths are restricted to
/// edges); on regular triangulations it overestimates by up to about 8%.
///
/// # Panics
/// If a source index is `>= #V`.
///
/// # Example
/// ```
/// let mesh = bodymark_mesh::shapes::grid(3, 3, 2.0, 2.0);
/// let d = bodymark_spectral::geodesic::dijkstra(&mesh, &[0]);
/// assert!((d[8] - 2.0 * 2f64.sqrt()).abs() < 1e-12); // along the diagonal edges
/// ```
pub fn dijkstra(mesh: &Mesh, sources: &[u32]) -> Vec<f64> {
    let graph = VertexGraph::new(mesh);
    let seeds: Vec<(u32, f64)> = sources.iter().map(|&s| (s, 0.0)).collect();
    dijkstra_on(&graph, &mesh.positions, &seeds, f64::INFINITY, None)
}

/// [`dijkstra`] from points on faces: each source seeds its face's three corners with their
/// straight-line distances to it.
///
/// # Panics
/// If a face index is `>= #F`.
pub fn dijkstra_from_points(mesh: &Mesh, sources: &[SurfacePoint]) -> Vec<f64> {
    let graph = VertexGraph::new(mesh);
    let mut seeds = Vec::with_capacity(3 * sources.len());
    for p in sources {
        let x = mesh.point_at(p);
        for &v in &mesh.faces[p.face as usize] {
            seeds.push((v, (mesh.positions[v as usize] - x).length()));
        }
    }
    dijkstra_on(&graph, &mesh.positions, &seeds, f64::INFINITY, None)
}

/// Dijkstra on a prebuilt graph from seeded vertices, stopping at `max_dist`. When `visited`
/// is given, every settled vertex is appended to it in order of distance.
pub(crate) fn dijkstra_on(
    graph: &VertexGraph,
    positions: &[bodymark_mesh::DVec3],
    seeds: &[(u32, f64)],
    max_dist: f64,
    mut visited: Option<&mut Vec<u32>>,
) -> Vec<f64> {
    let n = graph.len();
    let mut dist = vec![f64::INFINITY; n];
    let mut heap = BinaryHeap::new();
    for &(s, d0) in seeds {
        assert!(
            (s as usize) < n,
            "source vertex {s} out of range (#V = {n})"
        );
        if d0 < dist[s as usize] {
            dist[s as usize] = d0;
            heap.push(Entry {
                dist: d0,
                vertex: s,
            });
        }
    }
    while let Some(Entry { dist: d, vertex: v }) = heap.pop() {
        if d > dist[v as usize] {
            continue;
        }
        if d > max_dist {
            break;
        }
        if let Some(vis) = visited.as_deref_mut() {
            vis.push(v);
        }
        let pv = positions[v as usize];
        for &w in graph.of(v as usize) {
            let nd = d + (positions[w as usize] - pv).length();
            if nd < dist[w as usize] {
                dist[w as usize] = nd;
                heap.push(Entry {
                    dist: nd,
                    vertex: w,
                });
            }
        }
    }
    dist
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::shapes;

    #[test]
    fn never_shorter_than_the_polyhedral_geodesic() {
        // A grid folded by 90° along x = 1 is isometric to the flat grid, so its polyhedral
        // geodesic distances are the unfolded Euclidean distances.
        let flat = shapes::grid(21, 11, 2.0, 1.0);
        let mut folded = flat.clone();
        for p in folded.positions.iter_mut() {
            if p.x > 1.0 {
                *p = bodymark_mesh::DVec3::new(1.0, p.y, p.x - 1.0);
            }
        }
        let d = dijkstra(&folded, &[0]);
        let p0 = flat.positions[0];
        for (i, p) in flat.positions.iter().enumerate() {
            let g = (*p - p0).length();
            assert!(d[i] >= g - 1e-12, "vertex {i}: {} < {g}", d[i]);
            assert!(d[i] <= 1.09 * g + 1e-12);
        }
        // On a sphere, edge paths are close to (within 25% of) the great-circle distance.
        let mesh = shapes::icosphere(2.0, 3);
        let d = dijkstra(&mesh, &[0]);
        let p0 = mesh.positions[0].normalize();
        for (i, p) in mesh.positions.iter().enumerate() {
            let g = 2.0 * p0.dot(p.normalize()).clamp(-1.0, 1.0).acos();
            assert!(
                (d[i] - g).abs() <= 0.25 * g + 1e-9,
                "vertex {i}: {} vs {g}",
                d[i]
            );
        }
    }

    #[test]
    fn multiple_and_point_sources() {
        let mesh = shapes::grid(5, 5, 4.0, 4.0);
        let d = dijkstra(&mesh, &[0, 24]);
        assert_eq!(d[0], 0.0);
        assert_eq!(d[24], 0.0);
        assert!((d[4] - 4.0).abs() < 1e-12);
        let p = SurfacePoint {
            face: 0,
            bary: [1.0, 0.0, 0.0],
        };
        let e = dijkstra_from_points(&mesh, &[p]);
        let v = dijkstra(&mesh, &[mesh.faces[0][0]]);
        for (a, b) in e.iter().zip(&v) {
            assert!((a - b).abs() < 1e-12);
        }
        // Disconnected vertex stays infinite.
        let mut m2 = mesh.clone();
        m2.positions.push(bodymark_mesh::DVec3::ONE);
        assert!(dijkstra(&m2, &[0])[25].is_infinite());
    }
}
