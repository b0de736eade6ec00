//! Resampling to `K` vertices with a new, random triangulation per sample: the dual of a
//! discrete geodesic Voronoi diagram of `K` random, Lloyd-relaxed seeds.
//!
//! Implements the clustering remesher of Valette & Chassery 2004 ("Approximated centroidal
//! Voronoi diagrams for uniform polygonal mesh coarsening", Computer Graphics Forum 23(3)) in
//! a simple form: the input is subdivided (1→4 midpoint splits, the same piecewise-flat
//! surface) until it has at least [`FINE_PER_SEED`] vertices per seed; seeds are drawn by
//! random-order dart throwing, regions are grown by multi-source Dijkstra over the fine
//! edges, one Lloyd step moves each seed to its region's vertex nearest the region centroid,
//! and every fine triangle whose corners lie in three different regions gives one output
//! triangle. Output vertices are fine vertices (they lie exactly on the input surface, not at
//! the centroids).
//!
//! **Closed 2-manifold output.** The dual of a vertex labelling is a closed triangulated
//! sphere when every region, taken as the union of its vertices' barycentric cells, is a
//! topological disk (Edelsbrunner & Shah 1997, "Triangulating topological spaces", the
//! closed-ball property; the cell complex is trivalent by construction). The final growth
//! therefore only lets a region take a vertex whose ring holds exactly one contiguous run of
//! that region (a *simple point* of digital topology: attaching a disk along one boundary
//! arc keeps a disk); vertices no region may take become new seeds. The dual is then built
//! as a half-edge mesh, the twin of each dual half-edge found by walking the fine triangles
//! along the shared region border, and made simplicial: a second edge between the same two
//! regions (two regions sharing two border arcs, or both sides of a region with only two
//! neighbours) is split at a fine vertex in the middle of its arc.

use glam::DVec3;
use rand::seq::SliceRandom;
use rand::Rng;
use std::collections::HashMap;

/// Fine vertices wanted per seed before subdividing stops (at most two levels).
pub const FINE_PER_SEED: usize = 12;

const NONE: u32 = u32::MAX;

/// A subdivided copy of a fixed topology, reused for every sample.
#[derive(Debug, Clone)]
pub struct FineTopology {
    /// Coarse vertex count (fine vertices `0..coarse` are the coarse ones).
    pub coarse: usize,
    /// For each fine vertex beyond the coarse ones, its two parents (earlier vertices).
    pub parents: Vec<[u32; 2]>,
    /// Fine triangles.
    pub faces: Vec<[u32; 3]>,
    /// Fine vertex adjacency (CSR); each list is in cyclic ring order where `ring_ok`.
    adj_start: Vec<u32>,
    adj: Vec<u32>,
    /// Whether a vertex's faces form one closed fan (its neighbours are a cycle).
    ring_ok: Vec<bool>,
    /// Across edge `k` of face `f` (corners `k → k+1`): `3 g + j` for the face `g` whose
    /// edge `j` runs the other way, or `NONE` on a boundary or non-manifold edge.
    face_adj: Vec<u32>,
    /// The coarse vertex each fine vertex descends from (its first parent, recursively).
    pub root: Vec<u32>,
    /// Coarse vertex adjacency (CSR), for the Lloyd step on dense inputs.
    coarse_start: Vec<u32>,
    coarse_adj: Vec<u32>,
}

impl FineTopology {
    /// Subdivide `faces` (over `coarse` vertices) `levels` times.
    pub fn new(coarse: usize, faces: &[[u32; 3]], levels: usize) -> FineTopology {
        let (coarse_start, coarse_adj) = {
            let mut nb: Vec<Vec<u32>> = vec![Vec::new(); coarse];
            for f in faces {
                for k in 0..3 {
                    nb[f[k] as usize].push(f[(k + 1) % 3]);
                    nb[f[(k + 1) % 3] as usize].push(f[k]);
                }
            }
            let mut start = vec![0u32];
            let mut adj = Vec::new();
            for l in &mut nb {
                l.sort_unstable();
                l.dedup();
                adj.extend_from_slice(l);
                start.push(adj.len() as u32);
            }
            (start, adj)
        };
        let mut parents: Vec<[u32; 2]> = Vec::new();
        let mut faces = faces.to_vec();
        let mut n = coarse as u32;
        for _ in 0..levels {
            let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
            let mut out = Vec::with_capacity(faces.len() * 4);
            for f in &faces {
                let mut m = [0u32; 3];
                for k in 0..3 {
                    let (a, b) = (f[k], f[(k + 1) % 3]);
                    let key = (a.min(b), a.max(b));
                    m[k] = *mid.entry(key).or_insert_with(|| {
                        parents.push([key.0, key.1]);
                        n += 1;
                        n - 1
                    });
                }
                out.push([f[0], m[0], m[2]]);
                out.push([m[0], f[1], m[1]]);
                out.push([m[2], m[1], f[2]]);
                out.push([m[0], m[1], m[2]]);
            }
            faces = out;
        }
        let nv = n as usize;
        // per vertex, the (next, previous) corners of its faces: (v, u, w) gives u → w
        let mut fans: Vec<Vec<(u32, u32)>> = vec![Vec::new(); nv];
        for f in &faces {
            for k in 0..3 {
                fans[f[k] as usize].push((f[(k + 1) % 3], f[(k + 2) % 3]));
            }
        }
        let mut adj_start = Vec::with_capacity(nv + 1);
        let mut adj = Vec::new();
        let mut ring_ok = Vec::with_capacity(nv);
        for fan in &mut fans {
            adj_start.push(adj.len() as u32);
            fan.sort_unstable();
            if let Some(ring) = cyclic_ring(fan) {
                adj.extend_from_slice(&ring);
                ring_ok.push(true);
            } else {
                let mut l: Vec<u32> = fan.iter().flat_map(|&(u, w)| [u, w]).collect();
                l.sort_unstable();
                l.dedup();
                adj.extend_from_slice(&l);
                ring_ok.push(false);
            }
        }
        adj_start.push(adj.len() as u32);
        // face adjacency across directed edges
        let mut directed: HashMap<(u32, u32), u32> = HashMap::with_capacity(faces.len() * 3);
        let mut repeated = Vec::new();
        for (fi, f) in faces.iter().enumerate() {
            for k in 0..3 {
                let e = (f[k], f[(k + 1) % 3]);
                if directed.insert(e, (3 * fi + k) as u32).is_some() {
                    repeated.push(e);
                }
            }
        }
        for e in repeated {
            directed.insert(e, NONE);
        }
        let mut face_adj = vec![NONE; faces.len() * 3];
        for (fi, f) in faces.iter().enumerate() {
            for k in 0..3 {
                if let Some(&h) = directed.get(&(f[(k + 1) % 3], f[k])) {
                    if directed.get(&(f[k], f[(k + 1) % 3])) == Some(&((3 * fi + k) as u32)) {
                        face_adj[3 * fi + k] = h;
                    }
                }
            }
        }
        let mut root: Vec<u32> = (0..coarse as u32).collect();
        for p in &parents {
            root.push(root[p[0] as usize]);
        }
        FineTopology {
            coarse,
            parents,
            faces,
            adj_start,
            adj,
            ring_ok,
            face_adj,
            root,
            coarse_start,
            coarse_adj,
        }
    }

    /// Number of fine vertices.
    pub fn vertex_count(&self) -> usize {
        self.coarse + self.parents.len()
    }

    /// Fine positions from coarse ones (midpoints, in order).
    pub fn positions(&self, coarse: &[DVec3]) -> Vec<DVec3> {
        let mut p = Vec::with_capacity(self.vertex_count());
        p.extend_from_slice(coarse);
        for q in &self.parents {
            let v = (p[q[0] as usize] + p[q[1] as usize]) * 0.5;
            p.push(v);
        }
        p
    }

    fn range(&self, v: usize) -> std::ops::Range<usize> {
        self.adj_start[v] as usize..self.adj_start[v + 1] as usize
    }
}

/// The neighbours of a vertex in cyclic order from its sorted `(next, previous)` corner
/// pairs, when they form exactly one closed fan.
fn cyclic_ring(fan: &[(u32, u32)]) -> Option<Vec<u32>> {
    let m = fan.len();
    if m < 3 || fan.windows(2).any(|w| w[0].0 == w[1].0) {
        return None;
    }
    let next = |u: u32| fan.binary_search_by_key(&u, |p| p.0).ok().map(|i| fan[i].1);
    let mut ring = Vec::with_capacity(m);
    let mut u = fan[0].0;
    for _ in 0..m {
        ring.push(u);
        u = next(u)?;
    }
    (u == fan[0].0).then_some(ring)
}

/// Largest fine mesh [`levels_for`] builds (vertices); above it subdivision stops.
pub const MAX_FINE: usize = 60_000;

/// The subdivision level [`resample`] uses for `k` seeds on a mesh of `coarse` vertices: the
/// smallest that gives [`FINE_PER_SEED`] fine vertices per seed, within [`MAX_FINE`].
pub fn levels_for(coarse: usize, k: usize) -> usize {
    let mut l = 0;
    let mut n = coarse;
    while n < FINE_PER_SEED * k && n * 4 <= MAX_FINE {
        n *= 4;
        l += 1;
    }
    l
}

/// The length of every edge of a CSR adjacency (`w[e]` for `adj[e]`), over the vertices
/// `0..start.len() - 1` of `p`, in single precision (region growing only compares sums of
/// a few dozen edges; half the memory traffic of `f64`).
fn edge_lengths(start: &[u32], adj: &[u32], p: &[DVec3]) -> Vec<f32> {
    let mut w = Vec::with_capacity(adj.len());
    for (v, r) in start.windows(2).enumerate() {
        let pv = p[v];
        w.extend(
            adj[r[0] as usize..r[1] as usize]
                .iter()
                .map(|&u| (p[u as usize] - pv).length() as f32),
        );
    }
    w
}

/// A monotone priority queue of vertices keyed by non-negative `f32` distances (radix heap,
/// Ahuja, Mehlhorn, Orlin & Tarjan 1990, "Faster algorithms for the shortest path problem",
/// J. ACM 37(2)), on the distances' bit patterns, which order like the values: keys pushed
/// must not be below the last key popped. Equal keys pop last-in first-out (deterministic).
struct RadixHeap {
    last: u32,
    /// Entries `key << 32 | vertex`; bucket `i` holds keys whose highest bit differing from
    /// `last` is bit `i - 1` (bucket 0: equal to `last`).
    buckets: Vec<Vec<u64>>,
}

impl RadixHeap {
    fn new() -> RadixHeap {
        RadixHeap {
            last: 0,
            buckets: (0..33).map(|_| Vec::new()).collect(),
        }
    }

    fn bucket(x: u32) -> usize {
        (32 - x.leading_zeros()) as usize
    }

    /// The last distance popped.
    fn last(&self) -> f32 {
        f32::from_bits(self.last)
    }

    fn push(&mut self, d: f32, v: u32) {
        let key = d.to_bits();
        debug_assert!(key >= self.last);
        self.buckets[Self::bucket(key ^ self.last)].push((u64::from(key) << 32) | u64::from(v));
    }

    fn pop(&mut self) -> Option<(f32, u32)> {
        if self.buckets[0].is_empty() {
            let i = (1..33).find(|&i| !self.buckets[i].is_empty())?;
            let mut items = std::mem::take(&mut self.buckets[i]);
            self.last = (items.iter().copied().min().expect("non-empty bucket") >> 32) as u32;
            for &e in &items {
                self.buckets[Self::bucket((e >> 32) as u32 ^ self.last)].push(e);
            }
            items.clear();
            self.buckets[i] = items;
        }
        self.buckets[0]
            .pop()
            .map(|e| (f32::from_bits((e >> 32) as u32), e as u32))
    }
}

/// Multi-source Dijkstra over the edges of a CSR adjacency (lengths `w` from
/// [`edge_lengths`]): the seed index owning each vertex.
fn regions(start: &[u32], adj: &[u32], w: &[f32], seeds: &[u32]) -> Vec<u32> {
    let n = start.len() - 1;
    let mut dist = vec![f32::INFINITY; n];
    let mut owner = vec![NONE; n];
    let mut done = vec![false; n];
    let mut heap = RadixHeap::new();
    for (i, &s) in seeds.iter().enumerate() {
        dist[s as usize] = 0.0;
        owner[s as usize] = i as u32;
        heap.push(0.0, s);
    }
    while let Some((d, v)) = heap.pop() {
        let v = v as usize;
        if done[v] || d > dist[v] {
            continue;
        }
        done[v] = true;
        let r = start[v] as usize..start[v + 1] as usize;
        for (&u, &len) in adj[r.clone()].iter().zip(&w[r]) {
            let u = u as usize;
            let nd = d + len;
            if nd < dist[u] {
                dist[u] = nd;
                owner[u] = owner[v];
                heap.push(nd, u as u32);
            }
        }
    }
    owner
}

/// Whether `ring` (cyclic) holds exactly one contiguous run of label `l`.
fn one_run(ring: &[u32], owner: &[u32], l: u32) -> bool {
    let m = ring.len();
    let mut runs = 0;
    let mut prev = owner[ring[m - 1] as usize] == l;
    for &u in ring {
        let cur = owner[u as usize] == l;
        if prev && !cur {
            runs += 1;
        }
        prev = cur;
    }
    runs == 1
}

/// Multi-source Dijkstra growth that keeps every region a topological disk (see the module
/// docs): a vertex joins the region of its nearest assigned neighbour among those for which
/// it is a simple point; a vertex that no region may take waits until its ring changes, and
/// vertices still unassigned at the end become new seeds (appended to `seeds`, in vertex
/// order). Returns the owner of every fine vertex.
fn disk_regions(top: &FineTopology, w: &[f32], seeds: &mut Vec<u32>) -> Vec<u32> {
    let n = top.vertex_count();
    let mut dist = vec![f32::INFINITY; n];
    let mut owner = vec![NONE; n];
    let mut blocked = vec![false; n];
    let mut heap = RadixHeap::new();
    let relax =
        |v: usize, owner: &[u32], dist: &mut [f32], blocked: &[bool], heap: &mut RadixHeap| {
            let r = top.range(v);
            let dv = dist[v];
            for (&u, &len) in top.adj[r.clone()].iter().zip(&w[r]) {
                let u = u as usize;
                if owner[u] != NONE {
                    continue;
                }
                let nd = dv + len;
                if nd < dist[u] {
                    dist[u] = nd;
                    heap.push(nd, u as u32);
                } else if blocked[u] {
                    heap.push(nd, u as u32);
                }
            }
        };
    for (i, &s) in seeds.iter().enumerate() {
        dist[s as usize] = 0.0;
        owner[s as usize] = i as u32;
    }
    for &s in seeds.iter() {
        relax(s as usize, &owner, &mut dist, &blocked, &mut heap);
    }
    let mut cursor = 0usize;
    loop {
        while let Some((d, v)) = heap.pop() {
            let v = v as usize;
            if owner[v] != NONE || (!blocked[v] && d > dist[v]) {
                continue;
            }
            let r = top.range(v);
            let ring = &top.adj[r.clone()];
            let lens = &w[r];
            // the nearest assigned neighbour's region, then (rarely) the nearest other
            // region for which v is simple
            let mut choice: Option<(f32, u32)> = None;
            for (&u, &len) in ring.iter().zip(lens) {
                let l = owner[u as usize];
                if l != NONE {
                    let offer = dist[u as usize] + len;
                    if choice.is_none_or(|(o, _)| offer < o) {
                        choice = Some((offer, l));
                    }
                }
            }
            if let Some((_, l)) = choice {
                if top.ring_ok[v] && !one_run(ring, &owner, l) {
                    choice = None;
                    for (&u, &len) in ring.iter().zip(lens) {
                        let l = owner[u as usize];
                        if l == NONE {
                            continue;
                        }
                        let offer = dist[u as usize] + len;
                        if choice.is_none_or(|(o, _)| offer < o) && one_run(ring, &owner, l) {
                            choice = Some((offer, l));
                        }
                    }
                }
            }
            match choice {
                Some((offer, l)) => {
                    owner[v] = l;
                    dist[v] = offer.max(d);
                    blocked[v] = false;
                    relax(v, &owner, &mut dist, &blocked, &mut heap);
                }
                None => blocked[v] = true,
            }
        }
        while cursor < n && owner[cursor] != NONE {
            cursor += 1;
        }
        if cursor == n {
            break;
        }
        owner[cursor] = seeds.len() as u32;
        seeds.push(cursor as u32);
        dist[cursor] = heap.last();
        relax(cursor, &owner, &mut dist, &blocked, &mut heap);
    }
    owner
}

/// The result of [`resample`].
#[derive(Debug, Clone)]
pub struct Resampled {
    /// Output vertex positions (fine vertices, on the input surface).
    pub positions: Vec<DVec3>,
    /// Output triangles.
    pub faces: Vec<[u32; 3]>,
    /// The coarse (input) vertex each output vertex descends from.
    pub coarse_vertex: Vec<u32>,
    /// The output vertex whose region holds each coarse vertex (`u32::MAX` if its region
    /// was dropped).
    pub region_of_coarse: Vec<u32>,
    /// What making the dual simplicial took.
    pub repairs: Repairs,
}

/// Counts of the topological repairs of one [`resample`] call (see the module docs).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Repairs {
    /// Seeds added for vertices that no region could take as a simple point.
    pub new_seeds: usize,
    /// Edges split (second border arcs between the same two regions).
    pub split: usize,
}

/// Dart-throwing radius as a fraction of the hexagonal spacing `sqrt(2 A / (√3 K))`: small
/// enough that random-order dart throwing usually places all `K` seeds.
const DART_RADIUS: f64 = 0.65;

/// Coarse vertices per seed above which the Lloyd step grows its regions on the coarse mesh.
const LLOYD_PER_SEED: usize = 6;

/// Up to `k` of the vertices `order` (in that order) at least `r` apart (dart throwing on a
/// grid of cells of size `r`), topped up with the first rejected ones when fewer fit.
fn dart_throwing(p: &[DVec3], order: &[u32], k: usize, r: f64) -> Vec<u32> {
    let (lo, hi) = order.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(a, b), &v| (a.min(p[v as usize]), b.max(p[v as usize])),
    );
    let dims = ((hi - lo) / r).floor().as_ivec3() + glam::IVec3::ONE;
    let cell = |q: DVec3| {
        ((q - lo) / r)
            .floor()
            .as_ivec3()
            .clamp(glam::IVec3::ZERO, dims - glam::IVec3::ONE)
    };
    let flat = |c: glam::IVec3| (c.x + dims.x * (c.y + dims.y * c.z)) as usize;
    // linked lists of the seeds in each cell
    let mut head = vec![NONE; (dims.x * dims.y * dims.z) as usize];
    let mut link: Vec<u32> = Vec::with_capacity(k);
    let mut seeds: Vec<u32> = Vec::with_capacity(k);
    let mut rest: Vec<u32> = Vec::new();
    let r2 = r * r;
    for &v in order {
        if seeds.len() == k {
            break;
        }
        let q = p[v as usize];
        let c = cell(q);
        let (a, b) = (
            (c - glam::IVec3::ONE).max(glam::IVec3::ZERO),
            (c + glam::IVec3::ONE).min(dims - glam::IVec3::ONE),
        );
        let mut ok = true;
        'outer: for z in a.z..=b.z {
            for y in a.y..=b.y {
                for x in a.x..=b.x {
                    let mut s = head[flat(glam::IVec3::new(x, y, z))];
                    while s != NONE {
                        if (p[seeds[s as usize] as usize] - q).length_squared() < r2 {
                            ok = false;
                            break 'outer;
                        }
                        s = link[s as usize];
                    }
                }
            }
        }
        if ok {
            let slot = flat(c);
            link.push(head[slot]);
            head[slot] = seeds.len() as u32;
            seeds.push(v);
        } else if rest.len() < k {
            rest.push(v);
        }
    }
    let missing = k.saturating_sub(seeds.len());
    seeds.extend(rest.into_iter().take(missing));
    seeds
}

/// Resample a surface to about `k` vertices with a new random triangulation (see the module
/// docs). `top` must be `FineTopology::new(coarse.len(), faces, levels_for(..))`. On a
/// closed, connected, orientable input (every vertex fan closed) the output is a closed,
/// consistently oriented 2-manifold of the same genus without duplicate faces; a few
/// vertices more than `k` may come from new seeds and split edges.
pub fn resample<R: Rng>(top: &FineTopology, coarse: &[DVec3], k: usize, rng: &mut R) -> Resampled {
    let p = top.positions(coarse);
    let n = p.len();
    let k = k.clamp(4, n);
    // area → dart-throwing radius (hexagonal spacing d = sqrt(2A / (√3 K)))
    let area: f64 = top
        .faces
        .iter()
        .map(|f| {
            0.5 * (p[f[1] as usize] - p[f[0] as usize])
                .cross(p[f[2] as usize] - p[f[0] as usize])
                .length()
        })
        .sum();
    let spacing = (2.0 * area / (3f64.sqrt() * k as f64)).sqrt();
    // Candidates: the coarse vertices when there are enough of them (the Lloyd step moves
    // the seeds onto fine vertices anyway), else all fine vertices.
    let candidates = if top.coarse >= 2 * k { top.coarse } else { n };
    let mut order: Vec<u32> = (0..candidates as u32).collect();
    order.shuffle(rng);
    let mut seeds = dart_throwing(&p, &order, k, DART_RADIUS * spacing);
    let w = edge_lengths(&top.adj_start, &top.adj, &p);
    // One Lloyd step (when regions are large enough for it to matter): move each seed to
    // the fine vertex nearest its region's centroid. Regions are grown on the coarse mesh
    // when it has enough vertices per seed (a fine vertex then counts in the region of its
    // root), else on the fine mesh.
    let lloyd_on_coarse =
        top.coarse >= LLOYD_PER_SEED * k && seeds.iter().all(|&s| (s as usize) < top.coarse);
    if lloyd_on_coarse || n >= 8 * seeds.len() {
        let owner = if lloyd_on_coarse {
            let cw = edge_lengths(&top.coarse_start, &top.coarse_adj, &p);
            regions(&top.coarse_start, &top.coarse_adj, &cw, &seeds)
        } else {
            regions(&top.adj_start, &top.adj, &w, &seeds)
        };
        let of = |v: usize| {
            if lloyd_on_coarse {
                top.root[v] as usize
            } else {
                v
            }
        };
        let m = owner.len();
        let mut sum = vec![DVec3::ZERO; seeds.len()];
        let mut cnt = vec![0usize; seeds.len()];
        for (q, &o) in p[..m].iter().zip(&owner) {
            sum[o as usize] += *q;
            cnt[o as usize] += 1;
        }
        for (s, c) in sum.iter_mut().zip(&cnt) {
            *s /= *c as f64;
        }
        let mut best = vec![(f64::INFINITY, u32::MAX); seeds.len()];
        for (v, q) in p.iter().enumerate() {
            let o = owner[of(v)] as usize;
            let d = (*q - sum[o]).length_squared();
            if d < best[o].0 {
                best[o] = (d, v as u32);
            }
        }
        seeds = best.iter().map(|b| b.1).collect();
    }
    let wanted = seeds.len();
    let owner = disk_regions(top, &w, &mut seeds);
    let mut r = dual(top, &p, &seeds, &owner);
    r.repairs.new_seeds = seeds.len() - wanted;
    r
}

/// Walk along the border arc between two regions from the fine half-edge `start` (running
/// from a vertex of region `a` to one of region `b`) through the fine triangles with only
/// these two labels; `visit` sees every fine half-edge crossed. Returns the fine half-edge
/// where the arc ends, in a triangle with three labels (running from `b` to `a`), or `None`
/// on a boundary.
fn walk_arc(
    top: &FineTopology,
    owner: &[u32],
    dface: &[u32],
    start: u32,
    mut visit: impl FnMut(u32),
) -> Option<u32> {
    let mut h = start;
    for _ in 0..top.faces.len() {
        let g = top.face_adj[h as usize];
        if g == NONE {
            return None;
        }
        let (gf, j) = ((g / 3) as usize, (g % 3) as usize);
        if dface[gf] != NONE {
            return Some(g);
        }
        visit(g);
        let f = top.faces[gf];
        let third = owner[f[(j + 2) % 3] as usize];
        let b = owner[f[j] as usize];
        h = (3 * gf + if third == b { (j + 1) % 3 } else { (j + 2) % 3 }) as u32;
    }
    None
}

/// The dual half-edge mesh under repair: half-edge `3 f + k` runs from corner `k` to corner
/// `k + 1` of face `f`.
struct HalfEdges {
    faces: Vec<[u32; 3]>,
    twin: Vec<u32>,
    /// The fine half-edge where a half-edge's border arc starts (`NONE` for new edges).
    arc: Vec<u32>,
}

impl HalfEdges {
    /// Alive half-edges `h < twin(h)` that repeat an earlier edge between the same two
    /// vertices.
    fn repeated_edges(&self) -> Vec<u32> {
        let mut keys: Vec<(u64, u32)> = Vec::with_capacity(self.twin.len() / 2);
        for (f, t) in self.faces.iter().enumerate() {
            for k in 0..3 {
                let h = (3 * f + k) as u32;
                let tw = self.twin[h as usize];
                if tw != NONE && h < tw {
                    let (a, b) = (t[k], t[(k + 1) % 3]);
                    keys.push(((u64::from(a.min(b)) << 32) | u64::from(a.max(b)), h));
                }
            }
        }
        keys.sort_unstable();
        keys.windows(2)
            .filter(|w| w[0].0 == w[1].0)
            .map(|w| w[1].1)
            .collect()
    }

    /// Split the edge of half-edge `h` (faces `a b c` and `b a d`) at a new vertex `m`:
    /// faces `a m c`, `m b c`, `b m d`, `m a d`.
    fn split(&mut self, h: u32, m: u32) {
        let (f, i) = ((h / 3) as usize, (h % 3) as usize);
        let t = self.twin[h as usize];
        let (g, j) = ((t / 3) as usize, (t % 3) as usize);
        let [a, b, c] = [0, 1, 2].map(|s| self.faces[f][(i + s) % 3]);
        let d = self.faces[g][(j + 2) % 3];
        let old = |face: usize, k: usize| (3 * face + k % 3) as u32;
        let (hb, hc, ta, td) = (old(f, i + 1), old(f, i + 2), old(g, j + 1), old(g, j + 2));
        let outer = [hb, hc, ta, td].map(|x| (self.twin[x as usize], self.arc[x as usize]));
        let p = self.faces.len();
        let q = p + 1;
        let he = |face: usize, k: usize| (3 * face + k) as u32;
        // the persistent outer edges: b→c, c→a, a→d, d→b
        let new_of = [he(p, 1), he(f, 2), he(q, 1), he(g, 2)];
        self.faces[f] = [a, m, c];
        self.faces.push([m, b, c]);
        self.faces[g] = [b, m, d];
        self.faces.push([m, a, d]);
        self.twin.resize(3 * self.faces.len(), NONE);
        self.arc.resize(3 * self.faces.len(), NONE);
        for k in 0..3 {
            for face in [f, g] {
                self.arc[3 * face + k] = NONE;
            }
        }
        let mut link = |x: u32, y: u32| {
            self.twin[x as usize] = y;
            self.twin[y as usize] = x;
        };
        link(he(f, 0), he(q, 0));
        link(he(f, 1), he(p, 2));
        link(he(p, 0), he(g, 0));
        link(he(g, 1), he(q, 2));
        let olds = [hb, hc, ta, td];
        for (n, &(tw, arc)) in new_of.iter().zip(&outer) {
            self.arc[*n as usize] = arc;
            if tw == NONE {
                self.twin[*n as usize] = NONE;
                continue;
            }
            // the outer twin may itself be one of the rewritten half-edges
            let tw = olds.iter().position(|&o| o == tw).map_or(tw, |s| new_of[s]);
            self.twin[*n as usize] = tw;
            self.twin[tw as usize] = *n;
        }
    }
}

/// The dual triangulation of the regions `owner` of `seeds`, made simplicial (see the
/// module docs).
fn dual(top: &FineTopology, p: &[DVec3], seeds: &[u32], owner: &[u32]) -> Resampled {
    let mut dface = vec![NONE; top.faces.len()];
    let mut hm = HalfEdges {
        faces: Vec::new(),
        twin: Vec::new(),
        arc: Vec::new(),
    };
    for (fi, f) in top.faces.iter().enumerate() {
        let t = f.map(|v| owner[v as usize]);
        if t[0] != t[1] && t[1] != t[2] && t[0] != t[2] {
            dface[fi] = hm.faces.len() as u32;
            hm.faces.push(t);
            hm.arc
                .extend([3 * fi as u32, 3 * fi as u32 + 1, 3 * fi as u32 + 2]);
        }
    }
    hm.twin = vec![NONE; 3 * hm.faces.len()];
    for h in 0..hm.twin.len() {
        if hm.twin[h] != NONE {
            continue;
        }
        if let Some(g) = walk_arc(top, owner, &dface, hm.arc[h], |_| {}) {
            let th = 3 * dface[(g / 3) as usize] + g % 3;
            if hm.twin[th as usize] == NONE && th as usize != h {
                hm.twin[h] = th;
                hm.twin[th as usize] = h as u32;
            }
        }
    }
    // output vertices: seeds, then split points
    let mut vpos: Vec<DVec3> = seeds.iter().map(|&s| p[s as usize]).collect();
    let mut vroot: Vec<u32> = seeds.iter().map(|&s| top.root[s as usize]).collect();
    let mut used = vec![false; p.len()];
    for &s in seeds {
        used[s as usize] = true;
    }
    let mut split = 0;
    for _ in 0..8 {
        let splits = hm.repeated_edges();
        if splits.is_empty() {
            break;
        }
        let mut done = vec![false; hm.faces.len()];
        for h in splits {
            let (f, t) = ((h / 3) as usize, hm.twin[h as usize]);
            if done[f] || done[(t / 3) as usize] {
                continue; // rewritten by an earlier split of this round
            }
            done[f] = true;
            done[(t / 3) as usize] = true;
            // the split point: a free fine vertex in the middle of the border arc
            let start = [h, t]
                .into_iter()
                .map(|x| hm.arc[x as usize])
                .find(|&a| a != NONE);
            let (q, root) = match start {
                Some(s) => {
                    let mut crossed = vec![s];
                    walk_arc(top, owner, &dface, s, |g| crossed.push(g));
                    let e = crossed[crossed.len() / 2];
                    let ft = top.faces[(e / 3) as usize];
                    let (u, v) = (ft[(e % 3) as usize], ft[(e % 3 + 1) as usize % 3]);
                    match [u, v].into_iter().find(|&x| !used[x as usize]) {
                        Some(x) => {
                            used[x as usize] = true;
                            (p[x as usize], top.root[x as usize])
                        }
                        None => ((p[u as usize] + p[v as usize]) * 0.5, top.root[u as usize]),
                    }
                }
                None => {
                    let [a, b] = [
                        hm.faces[f][(h % 3) as usize],
                        hm.faces[(t / 3) as usize][(t % 3) as usize],
                    ];
                    (
                        (vpos[a as usize] + vpos[b as usize]) * 0.5,
                        vroot[a as usize],
                    )
                }
            };
            let m = vpos.len() as u32;
            vpos.push(q);
            vroot.push(root);
            hm.split(h, m);
            done.extend([true, true]);
            split += 1;
        }
    }
    // compact: vertices in order of first use
    let mut new_index = vec![NONE; vpos.len()];
    let mut positions = Vec::with_capacity(vpos.len());
    let mut coarse_vertex = Vec::with_capacity(vpos.len());
    let mut faces = Vec::with_capacity(hm.faces.len());
    for t in &hm.faces {
        faces.push(t.map(|v| {
            if new_index[v as usize] == NONE {
                new_index[v as usize] = positions.len() as u32;
                positions.push(vpos[v as usize]);
                coarse_vertex.push(vroot[v as usize]);
            }
            new_index[v as usize]
        }));
    }
    let region_of_coarse = (0..top.coarse)
        .map(|v| new_index[owner[v] as usize])
        .collect();
    Resampled {
        positions,
        faces,
        coarse_vertex,
        region_of_coarse,
        repairs: Repairs {
            new_seeds: 0,
            split,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::repair::find_defects;
    use bodymark_mesh::topology::Topology;
    use bodymark_mesh::{shapes, Mesh};
    use rand::SeedableRng;

    /// Assert that `r` is a clean closed 2-manifold with Euler characteristic `chi`, as
    /// `bodymark_mesh` counts it, and return the mesh.
    fn assert_clean(r: &Resampled, chi: i64, what: &str) -> Mesh {
        let m = Mesh::new(r.positions.clone(), r.faces.clone()).unwrap();
        let t = Topology::new(&m);
        let d = find_defects(&m, &t);
        let s = t.summary();
        assert!(d.is_clean(), "{what}: {d:?}");
        assert_eq!(s.boundary_loops, 0, "{what}: holes");
        assert_eq!(s.components, 1, "{what}: components");
        assert!(t.is_manifold() && t.is_consistently_oriented(), "{what}");
        assert_eq!(s.euler_characteristic, chi, "{what}: Euler characteristic");
        m
    }

    #[test]
    fn sphere_resamples_to_a_closed_manifold_on_the_sphere() {
        let s = shapes::icosphere(1.0, 4);
        let top = FineTopology::new(
            s.vertex_count(),
            &s.faces,
            levels_for(s.vertex_count(), 300),
        );
        let mut first = None;
        for seed in 0..12 {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let r = resample(&top, &s.positions, 300, &mut rng);
            let n = r.positions.len();
            assert!((285..=315).contains(&n), "{n} vertices");
            // on the (polyhedral) sphere
            for q in &r.positions {
                assert!((q.length() - 1.0).abs() < 0.01);
            }
            let m = assert_clean(&r, 2, &format!("sphere, seed {seed}"));
            // outward orientation kept
            assert!(m.signed_volume() > 3.5);
            // every coarse vertex maps to an output vertex near it
            for (c, &o) in r.region_of_coarse.iter().enumerate() {
                assert!((r.positions[o as usize] - s.positions[c]).length() < 0.5);
            }
            // a different seed gives a different triangulation
            match &first {
                None => first = Some(r.positions),
                Some(f) => assert_ne!(f, &r.positions),
            }
        }
    }

    #[test]
    fn thin_torus_stays_a_torus() {
        // tube circumference (0.19) about the seed spacing: regions would wrap round the
        // tube without the disk rule
        let t = shapes::torus(1.0, 0.03, 240, 12);
        for (k, seed) in [(60, 1), (100, 2), (160, 3), (100, 4)] {
            let top =
                FineTopology::new(t.vertex_count(), &t.faces, levels_for(t.vertex_count(), k));
            let r = resample(
                &top,
                &t.positions,
                k,
                &mut rand_chacha::ChaCha8Rng::seed_from_u64(seed),
            );
            assert_clean(&r, 0, &format!("torus, K {k}"));
            let n = r.positions.len();
            eprintln!("torus K {k}: {n} vertices, {:?}", r.repairs);
            // regions meeting on both sides of the tube need many splits here
            assert!(n >= k * 4 / 5 && n < 5 * k / 2, "{n} vertices for {k}");
        }
    }

    #[test]
    fn radix_heap_pops_in_order() {
        let mut h = RadixHeap::new();
        let mut x = 12345u64;
        let mut keys = Vec::new();
        for i in 0..500u32 {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let k = (x >> 44) as f32 * 1e-3;
            keys.push(k);
            h.push(k, i);
        }
        keys.sort_unstable_by(f32::total_cmp);
        let mut got = Vec::new();
        while let Some((k, _)) = h.pop() {
            got.push(k);
            if got.len() == 250 {
                // pushes at or above the last key popped are allowed
                h.push(k, 9999);
                h.push(k * 1.5, 9998);
                keys.extend([k, k * 1.5]);
                keys.sort_unstable_by(f32::total_cmp);
            }
        }
        assert_eq!(got, keys);
    }
}
