//! Geodesic distances on a triangle mesh by Dijkstra's algorithm on a Steiner-point graph,
//! followed by pulling each path taut inside its corridor of faces.
//!
//! Implements Lanthier, Maheshwari & Sack (2001), "Approximating shortest paths on weighted
//! polyhedral surfaces", Algorithmica 30(4) — the *fixed scheme*: `m` evenly spaced Steiner
//! points on every edge, and a graph edge between every two points on the boundary of a common
//! face, weighted by their Euclidean distance; the graph distance over-estimates the surface
//! distance by a term that falls as `m` grows. Each shortest graph path is then shortened to the
//! exact shortest path through the same sequence of faces (unfolding + funnel algorithm, see
//! [`super::funnel`]), which removes almost all of that over-estimate: on flat, cylindrical or
//! box-shaped surfaces the result is exact whenever the graph path's faces contain the true
//! geodesic.
//! Deviations from the paper: the straightening step is ours; graph paths that pass through a
//! mesh vertex are straightened on each side of it separately (the vertex is kept).
//!
//! Distances are in the mesh's own units. `f64::INFINITY` means "not connected".

use super::{funnel, GeodesicOracle, Topology};
use crate::{Error, Result};
use bodymark_mesh::{DVec3, Mesh, SurfacePoint};
use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};

/// Settings of [`SteinerGeodesicSolver`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteinerOptions {
    /// Steiner points per edge (default 3). More points make the graph path closer to the
    /// geodesic before straightening, at a cost linear in `m` in memory and about quadratic in
    /// time.
    pub points_per_edge: usize,
    /// Double-sweep iterations for [`GeodesicOracle::diameter`] (default 4).
    pub diameter_sweeps: usize,
}

impl Default for SteinerOptions {
    fn default() -> Self {
        SteinerOptions {
            points_per_edge: 3,
            diameter_sweeps: 4,
        }
    }
}

const NO_PRED: u32 = u32::MAX;
/// Graph paths up to this much longer than the shortest are straightened too.
const SLACK: f64 = 0.25;
/// At most this many graph paths are straightened per target.
const MAX_CANDIDATES: usize = 8;
const FROM_SOURCE: u32 = u32::MAX - 1;

#[derive(Clone, Copy, PartialEq)]
struct Entry(f64, u32);
impl Eq for Entry {}
impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        // Reversed: BinaryHeap is a max-heap.
        other.0.total_cmp(&self.0).then(other.1.cmp(&self.1))
    }
}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// A geodesic distance solver for one mesh: builds the incidence tables once, then answers
/// point-to-point queries (`O(N log N)` each in the worst case, usually far less because a
/// query stops once its targets are settled) and the geodesic diameter.
///
/// ```
/// use bodymark_eval::geodesic::{GeodesicOracle, SteinerGeodesicSolver, SteinerOptions};
/// use bodymark_mesh::{shapes, SurfacePoint};
/// let grid = shapes::grid(6, 6, 1.0, 1.0);
/// let solver = SteinerGeodesicSolver::new(&grid, SteinerOptions::default()).unwrap();
/// let a = SurfacePoint::at_corner(0, 0); // (0, 0, 0)
/// let b = SurfacePoint::at_corner(49, 1); // (1, 1, 0)
/// let d = solver.distance(&a, &b).unwrap();
/// assert!((d - 2f64.sqrt()).abs() < 1e-9);
/// ```
pub struct SteinerGeodesicSolver<'m> {
    mesh: &'m Mesh,
    topo: Topology,
    m: usize,
    options: SteinerOptions,
    diameter: std::sync::OnceLock<Result<f64, String>>,
}

impl<'m> SteinerGeodesicSolver<'m> {
    /// Prepare the solver for `mesh`.
    ///
    /// # Errors
    /// [`Error::Geometry`] when the mesh has no faces or `points_per_edge` is 0 and the mesh
    /// would have no interior graph edges (it must be at least 1).
    pub fn new(mesh: &'m Mesh, options: SteinerOptions) -> Result<Self> {
        if mesh.is_empty() {
            return Err(Error::Geometry {
                context: "geodesic distances".into(),
                message: "the mesh has no faces".into(),
            });
        }
        if options.points_per_edge == 0 {
            return Err(Error::Geometry {
                context: "geodesic distances".into(),
                message: "points_per_edge must be at least 1".into(),
            });
        }
        Ok(SteinerGeodesicSolver {
            mesh,
            topo: Topology::new(mesh),
            m: options.points_per_edge,
            options,
            diameter: std::sync::OnceLock::new(),
        })
    }

    /// The incidence tables.
    pub fn topology(&self) -> &Topology {
        &self.topo
    }

    fn node_count(&self) -> usize {
        self.mesh.vertex_count() + self.m * self.topo.edge_count()
    }

    #[inline]
    fn node_pos(&self, n: u32) -> DVec3 {
        let nv = self.mesh.vertex_count() as u32;
        if n < nv {
            self.mesh.positions[n as usize]
        } else {
            let k = (n - nv) as usize;
            let (e, j) = (k / self.m, k % self.m);
            let [a, b] = self.topo.edges[e];
            let t = (j + 1) as f64 / (self.m + 1) as f64;
            self.mesh.positions[a as usize].lerp(self.mesh.positions[b as usize], t)
        }
    }

    #[inline]
    fn node_faces(&self, n: u32) -> &[u32] {
        let nv = self.mesh.vertex_count() as u32;
        if n < nv {
            self.topo.vertex_faces(n)
        } else {
            self.topo.edge_faces(((n - nv) as usize / self.m) as u32)
        }
    }

    /// Every graph node on the boundary of face `f`.
    #[inline]
    fn face_nodes(&self, f: u32, out: &mut Vec<u32>) {
        out.clear();
        let nv = self.mesh.vertex_count() as u32;
        out.extend_from_slice(&self.mesh.faces[f as usize]);
        for &e in &self.topo.face_edges[f as usize] {
            let base = nv + e * self.m as u32;
            out.extend((0..self.m as u32).map(|j| base + j));
        }
    }

    fn check_point(&self, p: &SurfacePoint) -> Result<()> {
        if p.face as usize >= self.mesh.face_count() || p.bary.iter().any(|b| !b.is_finite()) {
            return Err(Error::Geometry {
                context: "geodesic distances".into(),
                message: format!(
                    "surface point on face {} (bary {:?}) is not on this mesh of {} faces",
                    p.face,
                    p.bary,
                    self.mesh.face_count()
                ),
            });
        }
        Ok(())
    }

    /// Dijkstra from `source`. With targets, runs until no node within `1 + SLACK` times the
    /// farthest target's distance is left and returns, per target, every candidate
    /// `(graph distance, last graph node or FROM_SOURCE)` found (one per boundary node of the
    /// target's faces): graph paths that end on different sides of the target may belong to
    /// different homotopy classes, and straightening picks the shortest. Without targets,
    /// runs to the end.
    #[allow(clippy::type_complexity)]
    fn dijkstra(
        &self,
        source: &SurfacePoint,
        targets: &[SurfacePoint],
    ) -> (Vec<f64>, Vec<u32>, Vec<Vec<(f64, u32)>>) {
        let n = self.node_count();
        let mut dist = vec![f64::INFINITY; n];
        let mut pred = vec![NO_PRED; n];
        let mut done = vec![false; n];
        let mut heap = BinaryHeap::new();
        let mut buf = Vec::new();
        let sp = self.mesh.point_at(source);
        let source_faces = self.topo.faces_of_point(self.mesh, source);
        for &f in &source_faces {
            self.face_nodes(f, &mut buf);
            for &v in &buf {
                let d = (self.node_pos(v) - sp).length();
                if d < dist[v as usize] {
                    dist[v as usize] = d;
                    pred[v as usize] = FROM_SOURCE;
                    heap.push(Entry(d, v));
                }
            }
        }
        // Targets: their positions, the faces they lie in, direct distances.
        let tpos: Vec<DVec3> = targets.iter().map(|t| self.mesh.point_at(t)).collect();
        let mut by_face: HashMap<u32, Vec<usize>> = HashMap::new();
        let mut best: Vec<f64> = vec![f64::INFINITY; targets.len()];
        let mut cands: Vec<Vec<(f64, u32)>> = vec![Vec::new(); targets.len()];
        for (i, t) in targets.iter().enumerate() {
            let tf = self.topo.faces_of_point(self.mesh, t);
            if tf.iter().any(|f| source_faces.contains(f)) {
                best[i] = (tpos[i] - sp).length();
                cands[i].push((best[i], FROM_SOURCE));
            }
            for f in tf {
                by_face.entry(f).or_default().push(i);
            }
        }
        let bound = |best: &[f64]| best.iter().copied().fold(0.0f64, f64::max) * (1.0 + SLACK);
        while let Some(Entry(d, v)) = heap.pop() {
            if done[v as usize] {
                continue;
            }
            if !targets.is_empty() && d >= bound(&best) {
                break;
            }
            done[v as usize] = true;
            let pv = self.node_pos(v);
            for &f in self.node_faces(v) {
                if let Some(ts) = by_face.get(&f) {
                    for &i in ts {
                        let c = d + (tpos[i] - pv).length();
                        best[i] = best[i].min(c);
                        if !cands[i].iter().any(|&(_, u)| u == v) {
                            cands[i].push((c, v));
                        }
                    }
                }
                self.face_nodes(f, &mut buf);
                for &u in &buf {
                    if done[u as usize] {
                        continue;
                    }
                    let c = d + (self.node_pos(u) - pv).length();
                    if c < dist[u as usize] {
                        dist[u as usize] = c;
                        pred[u as usize] = v;
                        heap.push(Entry(c, u));
                    }
                }
            }
        }
        (dist, pred, cands)
    }

    /// Straighten the graph path that ends at node `last` (or goes straight from the source
    /// when `last == FROM_SOURCE`) and return its length.
    ///
    /// The path's faces form one corridor from the source to the target. Where the graph path
    /// runs through a mesh vertex, the corridor goes round the vertex through the fan of faces
    /// on the side of the smaller angle (the side a taut path would cut through); a vertex
    /// whose fan is blocked by the boundary on both sides stays a fixed corner.
    fn straighten(
        &self,
        source: &SurfacePoint,
        target: &SurfacePoint,
        pred: &[u32],
        last: u32,
        graph_length: f64,
    ) -> f64 {
        let mut chain: Vec<u32> = Vec::new();
        let mut cur = last;
        while cur != FROM_SOURCE && cur != NO_PRED {
            chain.push(cur);
            cur = pred[cur as usize];
            if chain.len() > pred.len() {
                return graph_length;
            }
        }
        if cur == NO_PRED {
            return graph_length;
        }
        chain.reverse();
        let nv = self.mesh.vertex_count() as u32;
        // Points of the path: position, the faces containing it, and the vertex it sits on.
        struct Pt<'a> {
            pos: DVec3,
            faces: std::borrow::Cow<'a, [u32]>,
            vertex: Option<u32>,
        }
        let mut pts: Vec<Pt> = Vec::with_capacity(chain.len() + 2);
        pts.push(Pt {
            pos: self.mesh.point_at(source),
            faces: self.topo.faces_of_point(self.mesh, source).into(),
            vertex: None,
        });
        let scale = graph_length.max(f64::MIN_POSITIVE);
        for &n in &chain {
            let pos = self.node_pos(n);
            // A node that coincides with the previous point (the source sitting on it) adds
            // nothing to the path.
            if (pos - pts[pts.len() - 1].pos).length() <= 1e-12 * scale {
                continue;
            }
            pts.push(Pt {
                pos,
                faces: self.node_faces(n).into(),
                vertex: (n < nv).then_some(n),
            });
        }
        let tpos = self.mesh.point_at(target);
        if pts.len() > 1 && (tpos - pts[pts.len() - 1].pos).length() <= 1e-12 * scale {
            pts.pop();
        }
        pts.push(Pt {
            pos: tpos,
            faces: self.topo.faces_of_point(self.mesh, target).into(),
            vertex: None,
        });
        // The face each segment lies in, preferring to stay in the previous one.
        let mut seg_faces: Vec<u32> = Vec::with_capacity(pts.len());
        for i in 0..pts.len() - 1 {
            let common = |f: &u32| pts[i + 1].faces.contains(f);
            let prev = seg_faces
                .last()
                .copied()
                .filter(|f| pts[i].faces.contains(f) && common(f));
            let Some(f) = prev.or_else(|| pts[i].faces.iter().copied().find(common)) else {
                return graph_length;
            };
            seg_faces.push(f);
        }
        // Build the corridor; where the path runs through a vertex, go round it on the side
        // of the smaller angle. A vertex blocked both ways splits the path into pieces.
        let mut total = 0.0;
        let mut piece_start = 0usize;
        let mut corridor: Vec<u32> = vec![seg_faces[0]];
        for i in 1..pts.len() {
            let last_point = i == pts.len() - 1;
            if !last_point {
                let (fa, fb) = (seg_faces[i - 1], seg_faces[i]);
                if fa == fb {
                    continue;
                }
                let Some(v) = pts[i].vertex else {
                    corridor.push(fb);
                    continue;
                };
                let fans = self.fans(v, fa, fb, pts[i - 1].pos, pts[i + 1].pos);
                let pick = match fans {
                    [Some(a), Some(b)] => Some(if b.0 < a.0 { b.1 } else { a.1 }),
                    [Some(a), None] => Some(a.1),
                    [None, Some(b)] => Some(b.1),
                    [None, None] => None,
                };
                if let Some(fan) = pick {
                    corridor.extend_from_slice(&fan);
                    continue;
                }
            }
            let graph: f64 = (piece_start..i)
                .map(|k| (pts[k + 1].pos - pts[k].pos).length())
                .sum();
            let straight = self
                .shorten(corridor.clone(), pts[piece_start].pos, pts[i].pos)
                .unwrap_or(graph);
            total += straight.min(graph);
            piece_start = i;
            corridor.clear();
            if !last_point {
                corridor.push(seg_faces[i]);
            }
        }
        total.min(graph_length)
    }

    /// The taut path through `corridor`, made shorter while it can be: wherever the path bends
    /// round a vertex, try the faces on the vertex's other side instead, and keep the change
    /// when the path gets shorter. Stops at a path that is locally shortest at every corner it
    /// can improve (or after a bounded number of changes).
    fn shorten(&self, mut corridor: Vec<u32>, start: DVec3, end: DVec3) -> Option<f64> {
        let (mut best, mut corners) =
            funnel::corridor_path(self.mesh, &self.topo, &corridor, start, end)?;
        let contains = |f: u32, v: u32| self.mesh.faces[f as usize].contains(&v);
        let mut changes = 0;
        'outer: while changes < 64 {
            for &(j, v) in &corners {
                // The run of corridor faces round v that holds portal j.
                let (mut a, mut b) = (j, j + 1);
                while a > 0 && contains(corridor[a - 1], v) {
                    a -= 1;
                }
                while b + 1 < corridor.len() && contains(corridor[b + 1], v) {
                    b += 1;
                }
                let current = &corridor[a + 1..=b];
                let pv = self.mesh.positions[v as usize];
                for (_, fan) in self
                    .fans(v, corridor[a], corridor[b], pv, pv)
                    .into_iter()
                    .flatten()
                {
                    if fan.as_slice() == current {
                        continue;
                    }
                    let mut trial = corridor[..=a].to_vec();
                    trial.extend_from_slice(&fan);
                    trial.extend_from_slice(&corridor[b + 1..]);
                    if let Some((l, c)) =
                        funnel::corridor_path(self.mesh, &self.topo, &trial, start, end)
                    {
                        if l < best * (1.0 - 1e-12) {
                            best = l;
                            corners = c;
                            corridor = trial;
                            changes += 1;
                            continue 'outer;
                        }
                    }
                }
            }
            break;
        }
        Some(best)
    }

    /// The two ways round vertex `v` from face `from` to face `to`: for each, the angle swept
    /// at `v` between the directions `v → before` and `v → after`, and the faces met (excluding
    /// `from`, including `to`); `None` for a way blocked by the boundary.
    fn fans(
        &self,
        v: u32,
        from: u32,
        to: u32,
        before: DVec3,
        after: DVec3,
    ) -> [Option<(f64, Vec<u32>)>; 2] {
        let pv = self.mesh.positions[v as usize];
        let angle = |a: DVec3, b: DVec3| a.cross(b).length().atan2(a.dot(b));
        // The two edges of face f at v, as (edge id, other end).
        let v_edges = |f: u32| -> Option<[(u32, u32); 2]> {
            let tri = self.mesh.faces[f as usize];
            let c = tri.iter().position(|&x| x == v)?;
            let fe = self.topo.face_edges[f as usize];
            Some([
                (fe[c], tri[(c + 1) % 3]),
                (fe[(c + 2) % 3], tri[(c + 2) % 3]),
            ])
        };
        let limit = self.topo.vertex_faces(v).len() + 1;
        let way = |w: usize| -> Option<(f64, Vec<u32>)> {
            let (mut edge, far) = v_edges(from)?[w];
            let mut total = angle(before - pv, self.mesh.positions[far as usize] - pv);
            let mut face = from;
            let mut faces = Vec::new();
            for _ in 0..limit {
                let next = self.topo.across(edge, face)?;
                faces.push(next);
                let es = v_edges(next)?;
                // The edge we came in by, and the one we leave by.
                let (ein, eout) = if es[0].0 == edge {
                    (es[0], es[1])
                } else {
                    (es[1], es[0])
                };
                let dir_in = self.mesh.positions[ein.1 as usize] - pv;
                if next == to {
                    total += angle(dir_in, after - pv);
                    return Some((total, faces));
                }
                total += angle(dir_in, self.mesh.positions[eout.1 as usize] - pv);
                face = next;
                edge = eout.0;
            }
            None
        };
        [way(0), way(1)]
    }

    fn full_sweep(&self, v: u32) -> Option<(u32, f64)> {
        let &f = self.topo.vertex_faces(v).first()?;
        let corner = self.mesh.faces[f as usize].iter().position(|&x| x == v)?;
        let (dist, _, _) = self.dijkstra(&SurfacePoint::at_corner(f, corner), &[]);
        let nv = self.mesh.vertex_count();
        dist[..nv]
            .iter()
            .enumerate()
            .filter(|(_, d)| d.is_finite())
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map(|(i, d)| (i as u32, *d))
    }

    fn vertex_point(&self, v: u32) -> Option<SurfacePoint> {
        let &f = self.topo.vertex_faces(v).first()?;
        let corner = self.mesh.faces[f as usize].iter().position(|&x| x == v)?;
        Some(SurfacePoint::at_corner(f, corner))
    }

    fn compute_diameter(&self) -> Result<f64, String> {
        // Start from the vertex (with faces) farthest from the centroid.
        let c = self.mesh.surface_centroid();
        let start = (0..self.mesh.vertex_count() as u32)
            .filter(|&v| !self.topo.vertex_faces(v).is_empty())
            .max_by(|&a, &b| {
                let da = (self.mesh.positions[a as usize] - c).length_squared();
                let db = (self.mesh.positions[b as usize] - c).length_squared();
                da.total_cmp(&db).then(b.cmp(&a))
            })
            .ok_or("the mesh has no vertex on a face")?;
        let (mut a, _) = self.full_sweep(start).ok_or("sweep failed")?;
        let (mut b, mut d_ab) = self.full_sweep(a).ok_or("sweep failed")?;
        for _ in 2..self.options.diameter_sweeps.max(2) {
            let Some((c, d_bc)) = self.full_sweep(b) else {
                break;
            };
            if d_bc <= d_ab * (1.0 + 1e-12) {
                break;
            }
            (a, b, d_ab) = (b, c, d_bc);
        }
        let pa = self.vertex_point(a).ok_or("bad vertex")?;
        let pb = self.vertex_point(b).ok_or("bad vertex")?;
        let d = self
            .distances(&pa, &[pb])
            .map_err(|e| e.to_string())?
            .first()
            .copied()
            .unwrap_or(d_ab);
        Ok(d)
    }
}

impl GeodesicOracle for SteinerGeodesicSolver<'_> {
    fn distances(&self, source: &SurfacePoint, targets: &[SurfacePoint]) -> Result<Vec<f64>> {
        self.check_point(source)?;
        for t in targets {
            self.check_point(t)?;
        }
        if targets.is_empty() {
            return Ok(Vec::new());
        }
        let (_, pred, cands) = self.dijkstra(source, targets);
        Ok(cands
            .into_iter()
            .zip(targets)
            .map(|(mut c, t)| {
                c.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                let Some(&(g0, _)) = c.first() else {
                    return f64::INFINITY;
                };
                c.iter()
                    .take_while(|(g, _)| *g <= g0 * (1.0 + SLACK))
                    .take(MAX_CANDIDATES)
                    .map(|&(g, last)| self.straighten(source, t, &pred, last, g))
                    .fold(f64::INFINITY, f64::min)
            })
            .collect())
    }

    fn diameter(&self) -> Result<f64> {
        self.diameter
            .get_or_init(|| self.compute_diameter())
            .clone()
            .map_err(|message| Error::Geometry {
                context: "geodesic diameter".into(),
                message,
            })
    }

    fn description(&self) -> String {
        format!(
            "Steiner-graph Dijkstra ({} points per edge) + funnel straightening; diameter by {}-sweep",
            self.m,
            self.options.diameter_sweeps.max(2)
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::shapes;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_point(mesh: &Mesh, rng: &mut ChaCha8Rng) -> SurfacePoint {
        let face = rng.random_range(0..mesh.face_count()) as u32;
        let (mut u, mut v): (f64, f64) = (rng.random(), rng.random());
        if u + v > 1.0 {
            (u, v) = (1.0 - u, 1.0 - v);
        }
        SurfacePoint {
            face,
            bary: [1.0 - u - v, u, v],
        }
    }

    #[test]
    fn flat_grid_distances_are_euclidean() {
        let g = shapes::grid(9, 7, 2.0, 1.5);
        let s = SteinerGeodesicSolver::new(&g, SteinerOptions::default()).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..40 {
            let a = random_point(&g, &mut rng);
            let bs: Vec<_> = (0..3).map(|_| random_point(&g, &mut rng)).collect();
            let d = s.distances(&a, &bs).unwrap();
            for (b, d) in bs.iter().zip(d) {
                let e = (g.point_at(&a) - g.point_at(b)).length();
                assert!((d - e).abs() < 1e-9 * (1.0 + e), "{d} vs {e}");
            }
        }
        // The diameter of a rectangle is its diagonal.
        let diag = (2.0f64 * 2.0 + 1.5 * 1.5).sqrt();
        assert!((s.diameter().unwrap() - diag).abs() < 1e-9);
    }

    #[test]
    fn l_shaped_domain_bends_at_the_reflex_corner() {
        // Remove the upper-right quarter of a grid over [0,2]²: an L shape with its reflex
        // corner at (1, 1).
        let g = shapes::grid(9, 9, 2.0, 2.0);
        let (l, _) = g.submesh(|f| {
            let [a, b, c] = g.triangle(f);
            let m = (a + b + c) / 3.0;
            !(m.x > 1.0 && m.y > 1.0)
        });
        let s = SteinerGeodesicSolver::new(&l, SteinerOptions::default()).unwrap();
        let find = |p: DVec3| {
            let v = l
                .positions
                .iter()
                .position(|q| (*q - p).length() < 1e-12)
                .unwrap() as u32;
            s.vertex_point(v).unwrap()
        };
        let a = find(DVec3::new(2.0, 0.5, 0.0));
        let b = find(DVec3::new(0.5, 2.0, 0.0));
        let d = s.distance(&a, &b).unwrap();
        let expected = 2.0 * (1.0f64 + 0.25).sqrt();
        assert!((d - expected).abs() < 1e-9, "{d} vs {expected}");
    }

    #[test]
    fn box_surface_distances_match_unfolding() {
        // Unit cube: from the centre of the bottom face to the centre of the top face the
        // geodesic crosses a side: 0.5 + 1 + 0.5 = 2.
        let b = shapes::subdivided_box(DVec3::ZERO, DVec3::ONE, 4);
        let s = SteinerGeodesicSolver::new(&b, SteinerOptions::default()).unwrap();
        let near = |p: DVec3| {
            let v = b
                .positions
                .iter()
                .position(|q| (*q - p).length() < 1e-12)
                .unwrap() as u32;
            s.vertex_point(v).unwrap()
        };
        let bottom = near(DVec3::new(0.5, 0.5, 0.0));
        let top = near(DVec3::new(0.5, 0.5, 1.0));
        let d = s.distance(&bottom, &top).unwrap();
        assert!((d - 2.0).abs() < 1e-9, "{d}");
        // Two adjacent faces: (0.5, 0.5, 0) to (1, 0.5, 0.5) unfolds to a right angle,
        // sqrt(0.5² + ... ) = 0.5 + 0.5 straight after unfolding = 1.0.
        let side = near(DVec3::new(1.0, 0.5, 0.5));
        let d = s.distance(&bottom, &side).unwrap();
        assert!((d - 1.0).abs() < 1e-9, "{d}");
        // Corner to opposite corner of the cube: sqrt(1 + 4) = sqrt(5).
        let d = s.distance(&near(DVec3::ZERO), &near(DVec3::ONE)).unwrap();
        assert!((d - 5f64.sqrt()).abs() < 1e-9, "{d}");
    }

    #[test]
    fn sphere_distances_match_great_circles() {
        let r = 1.3;
        let m = shapes::icosphere(r, 4);
        let s = SteinerGeodesicSolver::new(&m, SteinerOptions::default()).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut worst: f64 = 0.0;
        for _ in 0..20 {
            let a = random_point(&m, &mut rng);
            let b = random_point(&m, &mut rng);
            let d = s.distance(&a, &b).unwrap();
            let (pa, pb) = (m.point_at(&a), m.point_at(&b));
            let gc = r * pa.normalize().dot(pb.normalize()).clamp(-1.0, 1.0).acos();
            if gc > 0.05 {
                worst = worst.max((d - gc).abs() / gc);
            }
        }
        // The polyhedron is slightly inside the sphere, so distances are a little shorter.
        assert!(worst < 0.01, "worst relative error {worst}");
        let diam = s.diameter().unwrap();
        assert!((diam - std::f64::consts::PI * r).abs() / (std::f64::consts::PI * r) < 0.01);
    }

    /// A torus with bumps (tube radius `0.4 + 0.1·sin 3u·cos 2v`), 40 × 20 vertices: curved
    /// both ways, with saddles, so geodesics bend round vertices.
    fn bumpy_torus() -> Mesh {
        let (nu, nv, big, small) = (40usize, 20usize, 1.0f64, 0.4f64);
        let mut positions = Vec::new();
        for i in 0..nu {
            let u = std::f64::consts::TAU * i as f64 / nu as f64;
            for j in 0..nv {
                let v = std::f64::consts::TAU * j as f64 / nv as f64;
                let rr = small + 0.1 * (3.0 * u).sin() * (2.0 * v).cos();
                let radial = DVec3::new(u.cos(), u.sin(), 0.0);
                positions.push(radial * big + (radial * v.cos() + DVec3::Z * v.sin()) * rr);
            }
        }
        let id = |i: usize, j: usize| ((i % nu) * nv + (j % nv)) as u32;
        let mut faces = Vec::new();
        for i in 0..nu {
            for j in 0..nv {
                let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
                faces.push([a, b, c]);
                faces.push([a, c, d]);
            }
        }
        Mesh::new(positions, faces).unwrap()
    }

    #[test]
    fn bumpy_torus_matches_exact_geodesics() {
        // Reference: exact polyhedral geodesics (MMP, Surazhsky et al. 2005) from the Python
        // package gdist 2.1 on the same mesh, vertex to vertex.
        const EXACT: [(u32, u32, f64); 10] = [
            (0, 1, 0.125147572032),
            (0, 37, 0.435150833258),
            (5, 410, 2.248043178976),
            (17, 799, 0.320342925181),
            (123, 456, 2.561781290686),
            (300, 333, 0.878958170523),
            (250, 610, 1.774265694497),
            (42, 424, 2.810919910994),
            (777, 7, 1.286671578475),
            (99, 501, 3.361856953040),
        ];
        let m = bumpy_torus();
        for points_per_edge in [1, 3] {
            let s = SteinerGeodesicSolver::new(
                &m,
                SteinerOptions {
                    points_per_edge,
                    ..Default::default()
                },
            )
            .unwrap();
            for (a, b, exact) in EXACT {
                let d = s
                    .distance(&s.vertex_point(a).unwrap(), &s.vertex_point(b).unwrap())
                    .unwrap();
                let rel = (d - exact) / exact;
                // Exact to rounding on all but one pair, which ends 6e-5 long (a locally
                // shortest path round the other side of a bump).
                assert!(
                    rel.abs() < 2e-4,
                    "m={points_per_edge} {a}->{b}: {d} vs {exact}"
                );
            }
        }
    }

    #[test]
    fn disconnected_parts_are_infinitely_far() {
        let mut a = shapes::grid(3, 3, 1.0, 1.0);
        let b = shapes::grid(3, 3, 1.0, 1.0);
        let off = a.positions.len() as u32;
        a.positions
            .extend(b.positions.iter().map(|p| *p + DVec3::Z * 5.0));
        a.faces
            .extend(b.faces.iter().map(|t| [t[0] + off, t[1] + off, t[2] + off]));
        let s = SteinerGeodesicSolver::new(&a, SteinerOptions::default()).unwrap();
        let p = SurfacePoint::at_corner(0, 0);
        let q = SurfacePoint::at_corner(9, 0);
        assert_eq!(s.distance(&p, &q).unwrap(), f64::INFINITY);
        assert!(s
            .distance(
                &p,
                &SurfacePoint {
                    face: 99,
                    bary: [1.0, 0.0, 0.0]
                }
            )
            .is_err());
    }
}
