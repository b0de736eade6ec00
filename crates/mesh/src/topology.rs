//! Connectivity of a triangle mesh, built on demand: unique edges with their faces,
//! vertex→face and vertex→neighbour lists, boundary loops, connected components, and the
//! defects that matter downstream (non-manifold edges and vertices, inconsistent orientation).
//!
//! Everything is built in `O(V + F)` (edges by bucketing on their smaller vertex, no global
//! sort) and stored in compressed (CSR) arrays.
//!
//! Definitions used by the counts:
//! * **boundary edge**: an edge with exactly one face;
//! * **non-manifold edge**: an edge with more than two faces;
//! * **non-manifold vertex**: a vertex that is on no non-manifold edge but whose faces form
//!   more than one fan, linked across edges with exactly two faces (a "bow-tie" or pinch
//!   vertex);
//! * **inconsistent edge**: an edge with two faces that traverse it in the same direction;
//! * **component**: a maximal set of faces connected through shared *vertices*;
//! * **closed**: every edge has exactly two faces.
//!
//! ```
//! use bodymark_mesh::{shapes, topology::Topology};
//! let t = Topology::new(&shapes::icosphere(1.0, 2));
//! assert!(t.is_closed() && t.components().len() == 1 && t.euler_characteristic() == 2);
//! ```

use crate::Mesh;
use serde::{Deserialize, Serialize};

/// A closed (or, on broken meshes, open) chain of boundary edges: a hole's rim.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoundaryLoop {
    /// Vertices in order along the loop (the closing edge back to the first is implied when
    /// `closed`), following the orientation of the adjacent faces where it is consistent.
    pub vertices: Vec<u32>,
    /// Total edge length, closing edge included (mesh units).
    pub length: f64,
    /// `false` when the chain could not be closed (only on non-manifold or inconsistently
    /// oriented meshes).
    pub closed: bool,
}

/// A connected component: faces connected through shared vertices.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Component {
    /// Its faces, ascending.
    pub faces: Vec<u32>,
    /// Its surface area (mesh units²).
    pub area: f64,
    /// Number of distinct vertices.
    pub vertex_count: usize,
}

/// Counts of a [`Topology`], for reports (`bodymark info --json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TopologySummary {
    /// Unique undirected edges.
    pub edges: usize,
    /// Edges with one face.
    pub boundary_edges: usize,
    /// Number of boundary loops (holes and open rims).
    pub boundary_loops: usize,
    /// Lengths of the boundary loops, longest first (mesh units).
    pub boundary_loop_lengths: Vec<f64>,
    /// Vertex counts of the boundary loops, in the same order.
    pub boundary_loop_vertices: Vec<usize>,
    /// Number of connected components.
    pub components: usize,
    /// Areas of the components, largest first (mesh units²).
    pub component_areas: Vec<f64>,
    /// Edges with more than two faces.
    pub non_manifold_edges: usize,
    /// Pinch ("bow-tie") vertices, see the module docs.
    pub non_manifold_vertices: usize,
    /// Two-face edges whose faces disagree on orientation.
    pub inconsistent_edges: usize,
    /// Vertices used by no face.
    pub isolated_vertices: usize,
    /// Every edge has exactly two faces.
    pub closed: bool,
    /// `V − E + F`, counting only vertices used by faces.
    pub euler_characteristic: i64,
}

/// Connectivity of a mesh. See the [module docs](self).
#[derive(Debug, Clone)]
pub struct Topology {
    vertex_count: usize,
    edges: Vec<[u32; 2]>,
    edge_face_offsets: Vec<u32>,
    edge_faces: Vec<u32>,
    face_edges: Vec<[u32; 3]>,
    vf_offsets: Vec<u32>,
    vf: Vec<u32>,
    vv_offsets: Vec<u32>,
    vv: Vec<u32>,
    boundary_loops: Vec<BoundaryLoop>,
    components: Vec<Component>,
    face_component: Vec<u32>,
    non_manifold_edges: Vec<u32>,
    non_manifold_vertices: Vec<u32>,
    inconsistent_edges: Vec<u32>,
    isolated_vertices: usize,
}

/// Prefix sums of counts (CSR offsets, `n + 1` entries).
fn offsets(counts: &[u32]) -> Vec<u32> {
    let mut o = Vec::with_capacity(counts.len() + 1);
    let mut s = 0u32;
    o.push(0);
    for &c in counts {
        s += c;
        o.push(s);
    }
    o
}

/// Union–find with path halving.
pub(crate) struct UnionFind(Vec<u32>);

impl UnionFind {
    pub(crate) fn new(n: usize) -> Self {
        UnionFind((0..n as u32).collect())
    }
    pub(crate) fn find(&mut self, mut x: u32) -> u32 {
        while self.0[x as usize] != x {
            let p = self.0[self.0[x as usize] as usize];
            self.0[x as usize] = p;
            x = p;
        }
        x
    }
    /// Join two sets; the smaller root index becomes the root (deterministic).
    pub(crate) fn union(&mut self, a: u32, b: u32) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            let (lo, hi) = (ra.min(rb), ra.max(rb));
            self.0[hi as usize] = lo;
        }
    }
}

/// Per vertex, the id of its connected component (vertices joined by faces), the lowest vertex
/// index of the component; `u32::MAX` for a vertex of no face. One union–find pass over the
/// faces, without building the [`Topology`] (for a quick look at whether a mesh is in pieces).
pub fn vertex_components(mesh: &Mesh) -> Vec<u32> {
    let n = mesh.vertex_count();
    let mut uf = UnionFind::new(n);
    let mut used = vec![false; n];
    for f in &mesh.faces {
        for &v in f {
            if let Some(u) = used.get_mut(v as usize) {
                *u = true;
            }
        }
        if f.iter().all(|&v| (v as usize) < n) {
            uf.union(f[0], f[1]);
            uf.union(f[0], f[2]);
        }
    }
    (0..n as u32)
        .map(|v| {
            if used[v as usize] {
                uf.find(v)
            } else {
                u32::MAX
            }
        })
        .collect()
}

impl Topology {
    /// Build the connectivity of `mesh` (which must satisfy the [`Mesh`] invariant).
    pub fn new(mesh: &Mesh) -> Topology {
        let nv = mesh.vertex_count();
        let nf = mesh.face_count();
        // Half-edges bucketed by their smaller vertex: (larger vertex, face·3 + side).
        let mut bucket_count = vec![0u32; nv];
        for f in &mesh.faces {
            for k in 0..3 {
                let (a, b) = (f[k], f[(k + 1) % 3]);
                bucket_count[a.min(b) as usize] += 1;
            }
        }
        let bucket_off = offsets(&bucket_count);
        let mut fill = bucket_off.clone();
        let mut half = vec![(0u32, 0u32); 3 * nf];
        for (fi, f) in mesh.faces.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (f[k], f[(k + 1) % 3]);
                let slot = &mut fill[a.min(b) as usize];
                half[*slot as usize] = (a.max(b), (3 * fi + k) as u32);
                *slot += 1;
            }
        }
        let mut edges = Vec::with_capacity(3 * nf / 2 + 1);
        let mut edge_face_offsets = vec![0u32];
        let mut edge_faces = Vec::with_capacity(3 * nf);
        let mut face_edges = vec![[0u32; 3]; nf];
        for a in 0..nv {
            let run = &mut half[bucket_off[a] as usize..bucket_off[a + 1] as usize];
            run.sort_unstable();
            let mut i = 0;
            while i < run.len() {
                let b = run[i].0;
                let e = edges.len() as u32;
                edges.push([a as u32, b]);
                while i < run.len() && run[i].0 == b {
                    let fs = run[i].1;
                    face_edges[(fs / 3) as usize][(fs % 3) as usize] = e;
                    edge_faces.push(fs / 3);
                    i += 1;
                }
                edge_face_offsets.push(edge_faces.len() as u32);
            }
        }
        drop(half);
        // Vertex → faces.
        let mut vcount = vec![0u32; nv];
        for f in &mesh.faces {
            for &v in f {
                vcount[v as usize] += 1;
            }
        }
        let vf_offsets = offsets(&vcount);
        let mut fill = vf_offsets.clone();
        let mut vf = vec![0u32; 3 * nf];
        for (fi, f) in mesh.faces.iter().enumerate() {
            for &v in f {
                vf[fill[v as usize] as usize] = fi as u32;
                fill[v as usize] += 1;
            }
        }
        let isolated_vertices = vcount.iter().filter(|&&c| c == 0).count();
        // Vertex → neighbours (sorted).
        let mut ncount = vec![0u32; nv];
        for &[a, b] in &edges {
            ncount[a as usize] += 1;
            ncount[b as usize] += 1;
        }
        let vv_offsets = offsets(&ncount);
        let mut fill = vv_offsets.clone();
        let mut vv = vec![0u32; 2 * edges.len()];
        for &[a, b] in &edges {
            vv[fill[a as usize] as usize] = b;
            fill[a as usize] += 1;
            vv[fill[b as usize] as usize] = a;
            fill[b as usize] += 1;
        }
        for v in 0..nv {
            vv[vv_offsets[v] as usize..vv_offsets[v + 1] as usize].sort_unstable();
        }
        let mut t = Topology {
            vertex_count: nv,
            edges,
            edge_face_offsets,
            edge_faces,
            face_edges,
            vf_offsets,
            vf,
            vv_offsets,
            vv,
            boundary_loops: Vec::new(),
            components: Vec::new(),
            face_component: Vec::new(),
            non_manifold_edges: Vec::new(),
            non_manifold_vertices: Vec::new(),
            inconsistent_edges: Vec::new(),
            isolated_vertices,
        };
        t.classify_edges(mesh);
        t.find_non_manifold_vertices(mesh);
        t.find_boundary_loops(mesh);
        t.find_components(mesh);
        t
    }

    fn classify_edges(&mut self, mesh: &Mesh) {
        for e in 0..self.edges.len() {
            let fs = self.edge_faces(e);
            if fs.len() > 2 {
                self.non_manifold_edges.push(e as u32);
            } else if fs.len() == 2 {
                let [a, b] = self.edges[e];
                let dir = |f: u32| {
                    let t = mesh.faces[f as usize];
                    (0..3).any(|k| t[k] == a && t[(k + 1) % 3] == b)
                };
                if fs[0] != fs[1] && dir(fs[0]) == dir(fs[1]) {
                    self.inconsistent_edges.push(e as u32);
                }
            }
        }
    }

    fn find_non_manifold_vertices(&mut self, mesh: &Mesh) {
        let mut on_nm_edge = vec![false; self.vertex_count];
        for &e in &self.non_manifold_edges {
            for v in self.edges[e as usize] {
                on_nm_edge[v as usize] = true;
            }
        }
        let (mut fans, mut scratch) = (Vec::new(), Vec::new());
        for (v, &skip) in on_nm_edge.iter().enumerate() {
            if skip || self.vertex_faces(v).len() < 2 {
                continue;
            }
            if self.fans_into(mesh, v, &mut fans, &mut scratch) > 1 {
                self.non_manifold_vertices.push(v as u32);
            }
        }
    }

    /// Group the faces around `v` into fans linked across edges with exactly two faces.
    /// Fills `fan` with one fan id per entry of [`Topology::vertex_faces`] (fan 0 holds the
    /// first face, ids in order of first appearance) and returns the number of fans.
    pub(crate) fn fans_into(
        &self,
        mesh: &Mesh,
        v: usize,
        fan: &mut Vec<u32>,
        parent: &mut Vec<u32>,
    ) -> usize {
        let faces = self.vertex_faces(v);
        parent.clear();
        parent.extend(0..faces.len() as u32);
        fn root(p: &mut [u32], mut x: u32) -> u32 {
            while p[x as usize] != x {
                p[x as usize] = p[p[x as usize] as usize];
                x = p[x as usize];
            }
            x
        }
        for (i, &f) in faces.iter().enumerate() {
            let tri = mesh.faces[f as usize];
            for (k, &corner) in tri.iter().enumerate() {
                if corner as usize != v {
                    continue;
                }
                // The two sides of `f` that meet at corner k.
                for side in [k, (k + 2) % 3] {
                    let ef = self.edge_faces(self.face_edges[f as usize][side] as usize);
                    if ef.len() != 2 {
                        continue;
                    }
                    let g = if ef[0] == f { ef[1] } else { ef[0] };
                    if let Ok(j) = faces.binary_search(&g) {
                        let (ri, rj) = (root(parent, i as u32), root(parent, j as u32));
                        parent[ri.max(rj) as usize] = ri.min(rj);
                    }
                }
            }
        }
        // Label fans 0, 1, 2, … in order of first appearance (a root is the smallest index of
        // its set, so it is labelled before the other members).
        fan.clear();
        fan.resize(faces.len(), 0);
        let mut count = 0;
        for i in 0..faces.len() {
            let r = root(parent, i as u32) as usize;
            if r == i {
                fan[i] = count;
                count += 1;
            } else {
                fan[i] = fan[r];
            }
        }
        count as usize
    }

    /// Fan id of each face around `v` (see [`Topology::vertex_faces`]): faces linked across
    /// edges with exactly two faces share an id. A manifold vertex has a single fan (all 0).
    ///
    /// # Panics
    /// If `v >= #V` or `mesh` is not the mesh this topology was built from.
    pub fn vertex_fans(&self, mesh: &Mesh, v: usize) -> Vec<u32> {
        let mut fan = Vec::new();
        self.fans_into(mesh, v, &mut fan, &mut Vec::new());
        fan
    }

    fn find_boundary_loops(&mut self, mesh: &Mesh) {
        // Directed boundary half-edges a → b following their face.
        let mut out: Vec<(u32, u32, u32)> = Vec::new(); // (a, b, edge)
        for e in 0..self.edges.len() {
            let fs = self.edge_faces(e);
            if fs.len() != 1 {
                continue;
            }
            let [x, y] = self.edges[e];
            let t = mesh.faces[fs[0] as usize];
            let forward = (0..3).any(|k| t[k] == x && t[(k + 1) % 3] == y);
            let (a, b) = if forward { (x, y) } else { (y, x) };
            out.push((a, b, e as u32));
        }
        if out.is_empty() {
            return;
        }
        // Incidence lists of boundary edges per vertex (both directions).
        let mut count = vec![0u32; self.vertex_count];
        for &(a, b, _) in &out {
            count[a as usize] += 1;
            count[b as usize] += 1;
        }
        let off = offsets(&count);
        let mut fill = off.clone();
        let mut inc = vec![0u32; 2 * out.len()];
        for (i, &(a, b, _)) in out.iter().enumerate() {
            inc[fill[a as usize] as usize] = i as u32;
            fill[a as usize] += 1;
            inc[fill[b as usize] as usize] = i as u32;
            fill[b as usize] += 1;
        }
        let mut used = vec![false; out.len()];
        let len = |a: u32, b: u32| mesh.positions[a as usize].distance(mesh.positions[b as usize]);
        for start in 0..out.len() {
            if used[start] {
                continue;
            }
            used[start] = true;
            let (first, mut cur, _) = out[start];
            let mut vertices = vec![first];
            let mut length = len(first, cur);
            let mut closed = false;
            loop {
                if cur == first {
                    closed = true;
                    break;
                }
                vertices.push(cur);
                let cands = &inc[off[cur as usize] as usize..off[cur as usize + 1] as usize];
                // Prefer an unused edge leaving `cur` along the face orientation.
                let next = cands
                    .iter()
                    .copied()
                    .find(|&i| !used[i as usize] && out[i as usize].0 == cur)
                    .or_else(|| cands.iter().copied().find(|&i| !used[i as usize]));
                let Some(i) = next else { break };
                used[i as usize] = true;
                let (a, b, _) = out[i as usize];
                let nxt = if a == cur { b } else { a };
                length += len(cur, nxt);
                cur = nxt;
            }
            if !closed {
                // An open chain: extend it backwards from its first vertex too.
                let mut head = first;
                let mut before = Vec::new();
                loop {
                    let cands = &inc[off[head as usize] as usize..off[head as usize + 1] as usize];
                    let prev = cands
                        .iter()
                        .copied()
                        .find(|&i| !used[i as usize] && out[i as usize].1 == head)
                        .or_else(|| cands.iter().copied().find(|&i| !used[i as usize]));
                    let Some(i) = prev else { break };
                    used[i as usize] = true;
                    let (a, b, _) = out[i as usize];
                    let p = if b == head { a } else { b };
                    length += len(p, head);
                    if p == cur {
                        closed = true; // the backward walk met the forward end
                        break;
                    }
                    before.push(p);
                    head = p;
                }
                before.reverse();
                before.extend(vertices);
                vertices = before;
            }
            self.boundary_loops.push(BoundaryLoop {
                vertices,
                length,
                closed,
            });
        }
        self.boundary_loops.sort_by(|a, b| {
            b.length
                .total_cmp(&a.length)
                .then(a.vertices.cmp(&b.vertices))
        });
    }

    fn find_components(&mut self, mesh: &Mesh) {
        let nf = mesh.face_count();
        let mut uf = UnionFind::new(self.vertex_count);
        for f in &mesh.faces {
            uf.union(f[0], f[1]);
            uf.union(f[1], f[2]);
        }
        let mut id_of_root = vec![u32::MAX; self.vertex_count];
        let mut comps: Vec<Component> = Vec::new();
        let mut face_component = vec![0u32; nf];
        for (fi, f) in mesh.faces.iter().enumerate() {
            let r = uf.find(f[0]) as usize;
            if id_of_root[r] == u32::MAX {
                id_of_root[r] = comps.len() as u32;
                comps.push(Component {
                    faces: Vec::new(),
                    area: 0.0,
                    vertex_count: 0,
                });
            }
            let c = id_of_root[r];
            face_component[fi] = c;
            comps[c as usize].faces.push(fi as u32);
            comps[c as usize].area += mesh.face_area(fi);
        }
        for v in 0..self.vertex_count {
            if self.vf_offsets[v + 1] > self.vf_offsets[v] {
                let r = uf.find(v as u32) as usize;
                comps[id_of_root[r] as usize].vertex_count += 1;
            }
        }
        // Largest first; ties by first face (deterministic).
        let mut order: Vec<usize> = (0..comps.len()).collect();
        order.sort_by(|&a, &b| {
            comps[b]
                .area
                .total_cmp(&comps[a].area)
                .then(comps[a].faces[0].cmp(&comps[b].faces[0]))
        });
        let mut rank = vec![0u32; comps.len()];
        for (new, &old) in order.iter().enumerate() {
            rank[old] = new as u32;
        }
        for c in &mut face_component {
            *c = rank[*c as usize];
        }
        let mut slots: Vec<Option<Component>> = comps.into_iter().map(Some).collect();
        self.components = order
            .iter()
            .map(|&o| slots[o].take().expect("each once"))
            .collect();
        self.face_component = face_component;
    }

    /// Number of vertices of the mesh (isolated ones included).
    pub fn vertex_count(&self) -> usize {
        self.vertex_count
    }

    /// Unique undirected edges `[a, b]` with `a < b`, sorted.
    pub fn edges(&self) -> &[[u32; 2]] {
        &self.edges
    }

    /// Faces of edge `e` (one for a boundary edge, two for an interior edge, more for a
    /// non-manifold edge).
    ///
    /// # Panics
    /// If `e` is not an edge index.
    pub fn edge_faces(&self, e: usize) -> &[u32] {
        &self.edge_faces[self.edge_face_offsets[e] as usize..self.edge_face_offsets[e + 1] as usize]
    }

    /// Edge index of each side of each face: side `k` joins corners `k` and `k + 1`.
    pub fn face_edges(&self) -> &[[u32; 3]] {
        &self.face_edges
    }

    /// The edge between two vertices, if there is one.
    pub fn edge_between(&self, a: u32, b: u32) -> Option<u32> {
        let (lo, hi) = (a.min(b), a.max(b));
        let v = lo as usize;
        if v >= self.vertex_count {
            return None;
        }
        let faces = self.vertex_faces(v);
        faces.iter().find_map(|&f| {
            self.face_edges[f as usize]
                .iter()
                .copied()
                .find(|&e| self.edges[e as usize] == [lo, hi])
        })
    }

    /// Faces around vertex `v`, ascending.
    ///
    /// # Panics
    /// If `v >= #V`.
    pub fn vertex_faces(&self, v: usize) -> &[u32] {
        &self.vf[self.vf_offsets[v] as usize..self.vf_offsets[v + 1] as usize]
    }

    /// Neighbours of vertex `v` (its one-ring), ascending.
    ///
    /// # Panics
    /// If `v >= #V`.
    pub fn one_ring(&self, v: usize) -> &[u32] {
        &self.vv[self.vv_offsets[v] as usize..self.vv_offsets[v + 1] as usize]
    }

    /// Number of neighbours of vertex `v`.
    pub fn degree(&self, v: usize) -> usize {
        (self.vv_offsets[v + 1] - self.vv_offsets[v]) as usize
    }

    /// Edges with exactly one face.
    pub fn boundary_edges(&self) -> impl Iterator<Item = u32> + '_ {
        (0..self.edges.len())
            .filter(|&e| self.edge_faces(e).len() == 1)
            .map(|e| e as u32)
    }

    /// `true` for vertices on at least one boundary edge (`#V` flags).
    pub fn boundary_vertices(&self) -> Vec<bool> {
        let mut b = vec![false; self.vertex_count];
        for e in self.boundary_edges() {
            for v in self.edges[e as usize] {
                b[v as usize] = true;
            }
        }
        b
    }

    /// Boundary loops, longest first.
    pub fn boundary_loops(&self) -> &[BoundaryLoop] {
        &self.boundary_loops
    }

    /// Connected components, largest area first.
    pub fn components(&self) -> &[Component] {
        &self.components
    }

    /// Component index of each face (into [`Topology::components`]).
    pub fn face_component(&self) -> &[u32] {
        &self.face_component
    }

    /// Edges with more than two faces.
    pub fn non_manifold_edges(&self) -> &[u32] {
        &self.non_manifold_edges
    }

    /// Pinch vertices (see the module docs).
    pub fn non_manifold_vertices(&self) -> &[u32] {
        &self.non_manifold_vertices
    }

    /// Two-face edges whose faces traverse them in the same direction.
    pub fn inconsistent_edges(&self) -> &[u32] {
        &self.inconsistent_edges
    }

    /// Vertices used by no face.
    pub fn isolated_vertex_count(&self) -> usize {
        self.isolated_vertices
    }

    /// Every edge has exactly two faces (and there is at least one face).
    pub fn is_closed(&self) -> bool {
        !self.face_edges.is_empty() && (0..self.edges.len()).all(|e| self.edge_faces(e).len() == 2)
    }

    /// No non-manifold edges or vertices.
    pub fn is_manifold(&self) -> bool {
        self.non_manifold_edges.is_empty() && self.non_manifold_vertices.is_empty()
    }

    /// Neighbouring faces agree on orientation everywhere.
    pub fn is_consistently_oriented(&self) -> bool {
        self.inconsistent_edges.is_empty()
    }

    /// `V − E + F` over the vertices used by faces (2 for a sphere, 0 for a torus).
    pub fn euler_characteristic(&self) -> i64 {
        (self.vertex_count - self.isolated_vertices) as i64 - self.edges.len() as i64
            + self.face_edges.len() as i64
    }

    /// The counts, for reports.
    pub fn summary(&self) -> TopologySummary {
        TopologySummary {
            edges: self.edges.len(),
            boundary_edges: self.boundary_edges().count(),
            boundary_loops: self.boundary_loops.len(),
            boundary_loop_lengths: self.boundary_loops.iter().map(|l| l.length).collect(),
            boundary_loop_vertices: self
                .boundary_loops
                .iter()
                .map(|l| l.vertices.len())
                .collect(),
            components: self.components.len(),
            component_areas: self.components.iter().map(|c| c.area).collect(),
            non_manifold_edges: self.non_manifold_edges.len(),
            non_manifold_vertices: self.non_manifold_vertices.len(),
            inconsistent_edges: self.inconsistent_edges.len(),
            isolated_vertices: self.isolated_vertices,
            closed: self.is_closed(),
            euler_characteristic: self.euler_characteristic(),
        }
    }
}

/// The faces incident to each of `n` vertices, in face order: a plain list per vertex, for
/// the callers that need no more than that of a [`Topology`]. Corners `>= n` are skipped.
pub fn vertex_faces(faces: &[[u32; 3]], n: usize) -> Vec<Vec<u32>> {
    let mut vf = vec![Vec::new(); n];
    for (f, face) in faces.iter().enumerate() {
        for &v in face {
            if let Some(l) = vf.get_mut(v as usize) {
                l.push(f as u32);
            }
        }
    }
    vf
}

/// The one-ring of each of `n` vertices (sorted, without repeats): the vertices sharing an
/// edge with it. Edges with a corner `>= n` are skipped.
pub fn vertex_neighbours(faces: &[[u32; 3]], n: usize) -> Vec<Vec<u32>> {
    let mut nb = vec![Vec::new(); n];
    for &[a, b, c] in faces {
        for (x, y) in [(a, b), (b, c), (c, a)] {
            if (x as usize) < n && (y as usize) < n {
                nb[x as usize].push(y);
                nb[y as usize].push(x);
            }
        }
    }
    for l in &mut nb {
        l.sort_unstable();
        l.dedup();
    }
    nb
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{shapes, DVec3};

    #[test]
    fn closed_shapes() {
        for (m, chi) in [
            (shapes::icosphere(1.0, 2), 2),
            (shapes::torus(1.0, 0.3, 12, 8), 0),
            (shapes::uv_sphere(1.0, 6, 9), 2),
        ] {
            let t = Topology::new(&m);
            assert!(t.is_closed() && t.is_manifold() && t.is_consistently_oriented());
            assert_eq!(t.euler_characteristic(), chi);
            assert_eq!(t.edges().len(), 3 * m.face_count() / 2);
            assert_eq!(t.components().len(), 1);
            assert!((t.components()[0].area - m.area()).abs() < 1e-12);
            assert!(t.boundary_loops().is_empty());
            // One-rings agree with the edge list, and vertex faces contain the vertex.
            for v in 0..m.vertex_count() {
                for &w in t.one_ring(v) {
                    assert!(t.edge_between(v as u32, w).is_some());
                    assert!(t.one_ring(w as usize).contains(&(v as u32)));
                }
                for &f in t.vertex_faces(v) {
                    assert!(m.faces[f as usize].contains(&(v as u32)));
                }
                // Closed manifold: as many neighbours as faces.
                assert_eq!(t.degree(v), t.vertex_faces(v).len());
            }
            for (f, es) in t.face_edges().iter().enumerate() {
                for (k, &e) in es.iter().enumerate() {
                    let [a, b] = t.edges()[e as usize];
                    let (x, y) = (m.faces[f][k], m.faces[f][(k + 1) % 3]);
                    assert_eq!([a, b], [x.min(y), x.max(y)]);
                }
            }
        }
    }

    #[test]
    fn grid_boundary_loop_is_its_perimeter() {
        let m = shapes::grid(5, 3, 2.0, 1.0); // 2 × 1 rectangle
        let t = Topology::new(&m);
        assert!(!t.is_closed());
        assert_eq!(t.boundary_loops().len(), 1);
        let l = &t.boundary_loops()[0];
        assert!(l.closed);
        assert!((l.length - 6.0).abs() < 1e-12, "{}", l.length);
        assert_eq!(l.vertices.len(), 2 * (5 - 1) + 2 * (3 - 1));
        assert_eq!(t.euler_characteristic(), 1);
    }

    #[test]
    fn sphere_with_two_holes() {
        let m = shapes::icosphere(1.0, 3);
        let (open, _) = m.submesh(|f| {
            let z = m.triangle(f).iter().map(|p| p.z).sum::<f64>() / 3.0;
            z.abs() < 0.7
        });
        let t = Topology::new(&open);
        assert_eq!(t.boundary_loops().len(), 2);
        assert_eq!(t.euler_characteristic(), 0); // annulus
        for l in t.boundary_loops() {
            assert!(l.closed);
            // Each rim zig-zags around a circle of radius ≈ 0.71–0.78 (length 4.5–4.9).
            assert!(l.length > 4.4 && l.length < 7.0, "{}", l.length);
        }
    }

    #[test]
    fn defects_are_counted() {
        // A fan of three triangles on one edge (non-manifold edge), a bow-tie (non-manifold
        // vertex), an inconsistently oriented pair, and an isolated vertex.
        let p = vec![
            DVec3::ZERO,
            DVec3::X,
            DVec3::Y,
            DVec3::Z,
            DVec3::NEG_Y,
            // bow-tie around vertex 5
            DVec3::new(5.0, 0.0, 0.0),
            DVec3::new(6.0, 1.0, 0.0),
            DVec3::new(6.0, -1.0, 0.0),
            DVec3::new(4.0, 1.0, 0.0),
            DVec3::new(4.0, -1.0, 0.0),
            // flipped pair
            DVec3::new(10.0, 0.0, 0.0),
            DVec3::new(11.0, 0.0, 0.0),
            DVec3::new(10.0, 1.0, 0.0),
            DVec3::new(11.0, 1.0, 0.0),
            // isolated
            DVec3::splat(50.0),
        ];
        let faces = vec![
            [0, 1, 2],
            [1, 0, 3],
            [0, 1, 4],
            [5, 6, 7],
            [5, 8, 9],
            [10, 11, 12],
            [11, 12, 13], // same direction on edge 11–12 as the face before
        ];
        let m = Mesh::new(p, faces).unwrap();
        let t = Topology::new(&m);
        assert_eq!(t.non_manifold_edges().len(), 1);
        assert_eq!(t.edges()[t.non_manifold_edges()[0] as usize], [0, 1]);
        assert_eq!(t.non_manifold_vertices(), &[5]);
        assert_eq!(t.vertex_fans(&m, 5), vec![0, 1]);
        assert_eq!(t.vertex_fans(&m, 11), vec![0, 0]);
        assert_eq!(t.inconsistent_edges().len(), 1);
        assert_eq!(t.isolated_vertex_count(), 1);
        assert_eq!(t.components().len(), 3);
        let s = t.summary();
        assert_eq!(s.components, 3);
        assert!(!s.closed);
        assert_eq!(s.boundary_loops, t.boundary_loops().len());
        // Every boundary edge belongs to exactly one loop.
        let in_loops: usize = t
            .boundary_loops()
            .iter()
            .map(|l| l.vertices.len() - usize::from(!l.closed))
            .sum();
        assert_eq!(in_loops, s.boundary_edges);
    }

    #[test]
    fn a_fin_gives_one_open_chain_whatever_the_edge_order() {
        // Closed tetrahedron plus a fin on edge (1, 2): the fin's two free edges form one
        // open chain 2 → tip → 1 (or reversed), not two.
        for fin in [[1, 2, 4], [2, 1, 4]] {
            let mut faces = vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
            faces.push(fin);
            let m = Mesh::new(
                vec![
                    DVec3::ZERO,
                    DVec3::X,
                    DVec3::Y,
                    DVec3::Z,
                    DVec3::new(1.0, 1.0, -1.0),
                ],
                faces,
            )
            .unwrap();
            let t = Topology::new(&m);
            assert_eq!(t.boundary_loops().len(), 1, "{:?}", t.boundary_loops());
            let l = &t.boundary_loops()[0];
            assert!(!l.closed);
            assert_eq!(l.vertices.len(), 3);
            assert_eq!(l.vertices[1], 4);
            let expect = m.positions[4].distance(DVec3::X) + m.positions[4].distance(DVec3::Y);
            assert!((l.length - expect).abs() < 1e-12);
        }
    }

    #[test]
    fn plain_adjacency_lists_agree_with_the_topology() {
        let m = shapes::icosphere(1.0, 2);
        let t = Topology::new(&m);
        let vf = vertex_faces(&m.faces, m.vertex_count());
        let nb = vertex_neighbours(&m.faces, m.vertex_count());
        for v in 0..m.vertex_count() {
            let mut a = vf[v].clone();
            let mut b = t.vertex_faces(v).to_vec();
            a.sort_unstable();
            b.sort_unstable();
            assert_eq!(a, b, "faces of {v}");
            let mut r = t.one_ring(v).to_vec();
            r.sort_unstable();
            assert_eq!(nb[v], r, "one-ring of {v}");
        }
        // out-of-range corners are skipped, not a panic
        assert_eq!(vertex_faces(&[[0, 1, 9]], 2), vec![vec![0], vec![0]]);
        assert_eq!(vertex_neighbours(&[[0, 1, 9]], 2), vec![vec![1], vec![0]]);
    }
}
