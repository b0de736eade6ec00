//! First-order fast marching on triangle meshes.

use super::Entry;
use bodymark_mesh::{DVec3, Mesh};
use std::collections::BinaryHeap;

/// Fast-marching geodesic distance from the nearest of `sources`, truncated at
/// `max_distance` (vertices farther away get `f64::INFINITY`; pass `f64::INFINITY` for no
/// truncation). `#V` values in mesh units.
///
/// Implements fast marching on triangulated domains (Kimmel & Sethian 1998, "Computing
/// geodesic paths on manifolds", §3) with the point-source triangle update of Novotni & Klein
/// 2002 ("Computing geodesic distances on triangular meshes", §3.2) instead of the planar
/// wavefront: the source is unfolded into the plane of each triangle from the distances of two
/// known corners, which makes the method exact on flat meshes away from obtuse triangles.
/// Updates whose straight path does not cross the triangle fall back to the edge (Dijkstra)
/// update. Deviations from the papers: obtuse triangles are not split or unfolded further.
///
/// # Panics
/// If a source index is `>= #V`.
pub fn fast_marching(mesh: &Mesh, sources: &[u32], max_distance: f64) -> Vec<f64> {
    let fm = FastMarching::new(mesh);
    let mut ws = fm.workspace();
    fm.run(sources, max_distance, &mut ws);
    ws.dist
}

/// A reusable fast-marching engine for many (typically truncated) queries on one mesh.
#[derive(Debug, Clone)]
pub struct FastMarching<'a> {
    mesh: &'a Mesh,
    face_start: Vec<usize>,
    vertex_faces: Vec<u32>,
}

/// Scratch state of one query; reused across queries so each costs only the visited region.
#[derive(Debug, Clone)]
pub struct Workspace {
    /// Distance per vertex (`INFINITY` where not reached).
    pub dist: Vec<f64>,
    known: Vec<bool>,
    /// Vertices settled by the last query, in order of distance.
    pub settled: Vec<u32>,
    touched: Vec<u32>,
    heap: BinaryHeap<Entry>,
}

impl<'a> FastMarching<'a> {
    /// Prepare the vertex–face incidence of `mesh`.
    pub fn new(mesh: &'a Mesh) -> Self {
        let n = mesh.vertex_count();
        let mut count = vec![0usize; n + 1];
        for tri in &mesh.faces {
            for &v in tri {
                count[v as usize + 1] += 1;
            }
        }
        for i in 0..n {
            count[i + 1] += count[i];
        }
        let mut fill = count.clone();
        let mut vertex_faces = vec![0u32; count[n]];
        for (f, tri) in mesh.faces.iter().enumerate() {
            for &v in tri {
                vertex_faces[fill[v as usize]] = f as u32;
                fill[v as usize] += 1;
            }
        }
        FastMarching {
            mesh,
            face_start: count,
            vertex_faces,
        }
    }

    /// A fresh workspace for this mesh.
    pub fn workspace(&self) -> Workspace {
        let n = self.mesh.vertex_count();
        Workspace {
            dist: vec![f64::INFINITY; n],
            known: vec![false; n],
            settled: Vec::new(),
            touched: Vec::new(),
            heap: BinaryHeap::new(),
        }
    }

    /// Run one query into `ws` (resetting what the previous query touched). Afterwards
    /// `ws.dist` holds the distances and `ws.settled` the vertices within `max_distance`.
    ///
    /// # Panics
    /// If a source index is `>= #V`.
    pub fn run(&self, sources: &[u32], max_distance: f64, ws: &mut Workspace) {
        for &v in &ws.touched {
            ws.dist[v as usize] = f64::INFINITY;
            ws.known[v as usize] = false;
        }
        ws.touched.clear();
        ws.settled.clear();
        ws.heap.clear();
        let n = self.mesh.vertex_count();
        for &s in sources {
            assert!(
                (s as usize) < n,
                "source vertex {s} out of range (#V = {n})"
            );
            if ws.dist[s as usize] > 0.0 {
                ws.dist[s as usize] = 0.0;
                ws.touched.push(s);
                ws.heap.push(Entry {
                    dist: 0.0,
                    vertex: s,
                });
            }
        }
        let pos = &self.mesh.positions;
        while let Some(Entry { dist: d, vertex: v }) = ws.heap.pop() {
            let vi = v as usize;
            if ws.known[vi] || d > ws.dist[vi] {
                continue;
            }
            if d > max_distance {
                break;
            }
            ws.known[vi] = true;
            ws.settled.push(v);
            for &f in &self.vertex_faces[self.face_start[vi]..self.face_start[vi + 1]] {
                let tri = self.mesh.faces[f as usize];
                for k in 0..3 {
                    let x = tri[k] as usize;
                    if ws.known[x] {
                        continue;
                    }
                    let (y, z) = (tri[(k + 1) % 3] as usize, tri[(k + 2) % 3] as usize);
                    let mut cand = f64::INFINITY;
                    for (a, b) in [(y, z), (z, y)] {
                        if ws.known[a] {
                            cand = cand.min(ws.dist[a] + (pos[x] - pos[a]).length());
                            if ws.known[b] {
                                if let Some(t) = point_source_update(
                                    pos[x], pos[a], ws.dist[a], pos[b], ws.dist[b],
                                ) {
                                    cand = cand.min(t);
                                }
                            }
                        }
                    }
                    if cand < ws.dist[x] {
                        if ws.dist[x].is_infinite() {
                            ws.touched.push(x as u32);
                        }
                        ws.dist[x] = cand;
                        ws.heap.push(Entry {
                            dist: cand,
                            vertex: x as u32,
                        });
                    }
                }
            }
        }
        // Vertices reached but beyond the radius are reported as unreached.
        for &v in &ws.touched {
            if !ws.known[v as usize] {
                ws.dist[v as usize] = f64::INFINITY;
            }
        }
    }
}

/// Distance at `c` from a point source consistent with distances `ta` at `a` and `tb` at `b`:
/// the source is placed in the plane of the triangle `(a, b, c)`, unfolded across the edge `ab`
/// (away from `c`), at distance `ta` from `a` and `tb` from `b`; the result is `|c - source|`,
/// or `None` when the circles do not meet or the straight path does not cross the edge `ab`.
#[inline]
fn point_source_update(c: DVec3, a: DVec3, ta: f64, b: DVec3, tb: f64) -> Option<f64> {
    // 2-D frame: a = (0, 0), b = (l, 0), c above the x axis.
    let eb = b - a;
    let l = eb.length();
    if !(l > 0.0) {
        return None;
    }
    let ex = eb / l;
    let ec = c - a;
    let cx = ec.dot(ex);
    let cy = (ec - ex * cx).length();
    if !(cy > 1e-12 * l) {
        return None;
    }
    let sx = (ta * ta - tb * tb + l * l) / (2.0 * l);
    let h2 = ta * ta - sx * sx;
    if h2 < 0.0 {
        return None;
    }
    let sy = -h2.sqrt();
    // Where the segment source → c crosses the x axis.
    let t = -sy / (cy - sy);
    let px = sx + t * (cx - sx);
    if px < -1e-12 * l || px > l * (1.0 + 1e-12) {
        return None;
    }
    Some(((cx - sx).powi(2) + (cy - sy).powi(2)).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::shapes;

    #[test]
    fn flat_grid_is_nearly_euclidean_and_beats_dijkstra() {
        let mesh = shapes::grid(41, 41, 1.0, 1.0);
        let c = 20 * 41 + 20;
        let fm = fast_marching(&mesh, &[c], f64::INFINITY);
        let dj = super::super::dijkstra(&mesh, &[c]);
        let p = mesh.positions[c as usize];
        let (mut efm, mut edj) = (0.0f64, 0.0f64);
        for (i, q) in mesh.positions.iter().enumerate() {
            let e = (*q - p).length();
            assert!(fm[i] >= e - 1e-9);
            efm = efm.max(fm[i] - e);
            edj = edj.max(dj[i] - e);
        }
        // Exact on a flat mesh (the point-source update unfolds straight lines).
        assert!(efm < 1e-9, "fast marching error {efm}");
        assert!(edj > 0.01, "dijkstra {edj}");
    }

    #[test]
    fn sphere_and_truncation() {
        let mesh = shapes::icosphere(1.0, 4);
        let d = fast_marching(&mesh, &[0], f64::INFINITY);
        let p0 = mesh.positions[0];
        let mut max_err: f64 = 0.0;
        for (i, p) in mesh.positions.iter().enumerate() {
            let g = p0.dot(*p).clamp(-1.0, 1.0).acos();
            max_err = max_err.max((d[i] - g).abs());
        }
        // Unfolding accumulates curvature error far away (the antipode, at the cut locus, is
        // 1.3% short on this mesh); locally the distances are accurate.
        assert!(max_err < 0.015 * std::f64::consts::PI, "{max_err}");
        let local = mesh
            .positions
            .iter()
            .enumerate()
            .filter(|(_, p)| p0.dot(**p) > 1f64.cos())
            .map(|(i, p)| (d[i] - p0.dot(*p).clamp(-1.0, 1.0).acos()).abs())
            .fold(0.0, f64::max);
        assert!(local < 0.005, "within one radian: {local}");
        let fm = FastMarching::new(&mesh);
        let mut ws = fm.workspace();
        fm.run(&[0], 0.5, &mut ws);
        for (i, &v) in ws.dist.iter().enumerate() {
            if v.is_finite() {
                assert!(v <= 0.5 && (v - d[i]).abs() < 1e-12);
            } else {
                assert!(d[i] > 0.5 - 1e-12);
            }
        }
        let settled = ws.settled.len();
        // Reuse: a second query resets the first.
        fm.run(&[5], 0.3, &mut ws);
        assert_eq!(ws.dist[5], 0.0);
        assert!(ws.dist[0].is_infinite() || ws.dist[0] <= 0.3);
        assert!(settled > ws.settled.len());
    }
}
