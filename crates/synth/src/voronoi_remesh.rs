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
//! triangle. Deviations: output vertices are fine vertices (they lie exactly on the input
//! surface, not at the centroids); non-manifold edges are removed and small holes closed by
//! fans, so the output is closed or nearly closed.

use glam::DVec3;
use rand::seq::SliceRandom;
use rand::Rng;
use std::collections::{BinaryHeap, HashMap, HashSet};

/// Fine vertices wanted per seed before subdividing stops (at most two levels).
pub const FINE_PER_SEED: usize = 12;

/// A subdivided copy of a fixed topology, reused for every sample.
#[derive(Debug, Clone)]
pub struct FineTopology {
    /// Coarse vertex count (fine vertices `0..coarse` are the coarse ones).
    pub coarse: usize,
    /// For each fine vertex beyond the coarse ones, its two parents (earlier vertices).
    pub parents: Vec<[u32; 2]>,
    /// Fine triangles.
    pub faces: Vec<[u32; 3]>,
    /// Fine vertex adjacency (CSR).
    adj_start: Vec<u32>,
    adj: Vec<u32>,
    /// The coarse vertex each fine vertex descends from (its first parent, recursively).
    pub root: Vec<u32>,
}

impl FineTopology {
    /// Subdivide `faces` (over `coarse` vertices) `levels` times.
    pub fn new(coarse: usize, faces: &[[u32; 3]], levels: usize) -> FineTopology {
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
        let mut nb: Vec<Vec<u32>> = vec![Vec::new(); nv];
        for f in &faces {
            for k in 0..3 {
                let (a, b) = (f[k], f[(k + 1) % 3]);
                nb[a as usize].push(b);
                nb[b as usize].push(a);
            }
        }
        let mut adj_start = Vec::with_capacity(nv + 1);
        let mut adj = Vec::new();
        for l in &mut nb {
            l.sort_unstable();
            l.dedup();
            adj_start.push(adj.len() as u32);
            adj.extend_from_slice(l);
        }
        adj_start.push(adj.len() as u32);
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
            root,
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

    fn neighbours(&self, v: usize) -> &[u32] {
        &self.adj[self.adj_start[v] as usize..self.adj_start[v + 1] as usize]
    }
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

/// The length of every fine edge, in the order of the CSR adjacency (`w[e]` for `adj[e]`).
fn edge_lengths(top: &FineTopology, p: &[DVec3]) -> Vec<f64> {
    let mut w = Vec::with_capacity(top.adj.len());
    for v in 0..p.len() {
        w.extend(
            top.neighbours(v)
                .iter()
                .map(|&u| (p[u as usize] - p[v]).length()),
        );
    }
    w
}

/// Multi-source Dijkstra over the fine edges (lengths `w` from [`edge_lengths`]): the seed
/// index owning each fine vertex. Ties pop the smaller vertex first (deterministic).
fn regions(top: &FineTopology, w: &[f64], seeds: &[u32]) -> Vec<u32> {
    use std::cmp::Reverse;
    let n = top.vertex_count();
    let mut dist = vec![f64::INFINITY; n];
    let mut owner = vec![u32::MAX; n];
    // Distances are finite and non-negative, so their bit patterns order like the values:
    // the heap compares plain integers.
    let mut heap: BinaryHeap<Reverse<(u64, u32)>> = BinaryHeap::with_capacity(n);
    for (i, &s) in seeds.iter().enumerate() {
        dist[s as usize] = 0.0;
        owner[s as usize] = i as u32;
        heap.push(Reverse((0f64.to_bits(), s)));
    }
    while let Some(Reverse((bits, v))) = heap.pop() {
        let v = v as usize;
        let d = f64::from_bits(bits);
        if d > dist[v] {
            continue;
        }
        let (a, b) = (top.adj_start[v] as usize, top.adj_start[v + 1] as usize);
        for (&u, &len) in top.adj[a..b].iter().zip(&w[a..b]) {
            let u = u as usize;
            let nd = d + len;
            if nd < dist[u] {
                dist[u] = nd;
                owner[u] = owner[v];
                heap.push(Reverse((nd.to_bits(), u as u32)));
            }
        }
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
}

/// Resample a surface to about `k` vertices with a new random triangulation (see the module
/// docs). `top` must be `FineTopology::new(coarse.len(), faces, levels_for(..))`.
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
    let r = 0.8 * (2.0 * area / (3f64.sqrt() * k as f64)).sqrt();
    let mut order: Vec<u32> = (0..n as u32).collect();
    order.shuffle(rng);
    // dart throwing on a dense grid of cells of size r (linked lists of seeds per cell)
    let (lo, hi) = p.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(a, b), q| (a.min(*q), b.max(*q)),
    );
    let dims = ((hi - lo) / r).floor().as_ivec3() + glam::IVec3::ONE;
    let cell = |q: DVec3| {
        ((q - lo) / r)
            .floor()
            .as_ivec3()
            .clamp(glam::IVec3::ZERO, dims - glam::IVec3::ONE)
    };
    let flat = |c: glam::IVec3| (c.x + dims.x * (c.y + dims.y * c.z)) as usize;
    let mut head = vec![u32::MAX; (dims.x * dims.y * dims.z) as usize];
    let mut link: Vec<u32> = Vec::with_capacity(k);
    let mut seeds: Vec<u32> = Vec::with_capacity(k);
    let mut rest: Vec<u32> = Vec::new();
    let r2 = r * r;
    for (oi, &v) in order.iter().enumerate() {
        if seeds.len() == k {
            break;
        }
        let q = p[v as usize];
        let c = cell(q);
        let mut ok = true;
        'outer: for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let cc = c + glam::IVec3::new(dx, dy, dz);
                    if cc.cmplt(glam::IVec3::ZERO).any() || cc.cmpge(dims).any() {
                        continue;
                    }
                    let mut s = head[flat(cc)];
                    while s != u32::MAX {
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
        let _ = oi;
    }
    // top up to exactly k with random remaining vertices
    let mut i = 0;
    while seeds.len() < k && i < rest.len() {
        seeds.push(rest[i]);
        i += 1;
    }
    // one Lloyd step (when regions are large enough for it to matter): move each seed to its
    // region's vertex nearest the region centroid
    let w = edge_lengths(top, &p);
    let owner = regions(top, &w, &seeds);
    if n < 8 * seeds.len() {
        return dual(top, &p, &seeds, &owner);
    }
    let mut sum = vec![DVec3::ZERO; seeds.len()];
    let mut cnt = vec![0usize; seeds.len()];
    for v in 0..n {
        let o = owner[v] as usize;
        sum[o] += p[v];
        cnt[o] += 1;
    }
    let mut best = vec![(f64::INFINITY, u32::MAX); seeds.len()];
    for v in 0..n {
        let o = owner[v] as usize;
        let c = sum[o] / cnt[o] as f64;
        let d = (p[v] - c).length_squared();
        if d < best[o].0 {
            best[o] = (d, v as u32);
        }
    }
    let seeds: Vec<u32> = best.iter().map(|b| b.1).collect();
    let owner = regions(top, &w, &seeds);
    dual(top, &p, &seeds, &owner)
}

/// The dual triangulation of the regions `owner` of `seeds`.
fn dual(top: &FineTopology, p: &[DVec3], seeds: &[u32], owner: &[u32]) -> Resampled {
    // dual triangles
    let mut seen: HashSet<[u32; 3]> = HashSet::new();
    let mut faces: Vec<[u32; 3]> = Vec::new();
    for f in &top.faces {
        let t = [
            owner[f[0] as usize],
            owner[f[1] as usize],
            owner[f[2] as usize],
        ];
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
            continue;
        }
        let mut key = t;
        key.sort_unstable();
        if seen.insert(key) {
            faces.push(t);
        }
    }
    let faces = clean(
        faces,
        &seeds.iter().map(|&s| p[s as usize]).collect::<Vec<_>>(),
    );
    // drop unreferenced seeds
    let mut new_index = vec![u32::MAX; seeds.len()];
    let mut positions = Vec::with_capacity(seeds.len());
    let mut coarse_vertex = Vec::with_capacity(seeds.len());
    for f in &faces {
        for &v in f {
            if new_index[v as usize] == u32::MAX {
                new_index[v as usize] = positions.len() as u32;
                positions.push(p[seeds[v as usize] as usize]);
                coarse_vertex.push(top.root[seeds[v as usize] as usize]);
            }
        }
    }
    let faces = faces
        .iter()
        .map(|f| f.map(|v| new_index[v as usize]))
        .collect();
    let region_of_coarse = (0..top.coarse)
        .map(|v| new_index[owner[v] as usize])
        .collect();
    Resampled {
        positions,
        faces,
        coarse_vertex,
        region_of_coarse,
    }
}

/// Make the dual triangulation manifold and close small holes, then keep the largest
/// connected component (thin parts thinner than a region, e.g. fingertips at low `K`, can
/// come off as islands).
fn clean(faces: Vec<[u32; 3]>, p: &[DVec3]) -> Vec<[u32; 3]> {
    let faces = clean_once(faces, p, true);
    let faces = clean_once(faces, p, true);
    let faces = clean_once(faces, p, false);
    largest_component(faces, p.len())
}

/// The faces of the largest edge-connected component (by face count).
fn largest_component(faces: Vec<[u32; 3]>, n: usize) -> Vec<[u32; 3]> {
    let mut parent: Vec<u32> = (0..n as u32).collect();
    fn find(p: &mut [u32], mut x: u32) -> u32 {
        while p[x as usize] != x {
            p[x as usize] = p[p[x as usize] as usize];
            x = p[x as usize];
        }
        x
    }
    for f in &faces {
        let a = find(&mut parent, f[0]);
        for &v in &f[1..] {
            let b = find(&mut parent, v);
            if a != b {
                parent[b as usize] = a;
            }
        }
    }
    let mut count: HashMap<u32, usize> = HashMap::new();
    for f in &faces {
        *count.entry(find(&mut parent, f[0])).or_default() += 1;
    }
    let Some((&best, _)) = count
        .iter()
        .max_by_key(|(r, c)| (**c, std::cmp::Reverse(**r)))
    else {
        return faces;
    };
    faces
        .into_iter()
        .filter(|f| find(&mut parent, f[0]) == best)
        .collect()
}

/// Make the dual triangulation manifold: drop faces on edges with more than two faces
/// (smallest first) and close boundary loops of up to 8 edges with fans.
fn clean_once(mut faces: Vec<[u32; 3]>, p: &[DVec3], fill: bool) -> Vec<[u32; 3]> {
    let area = |f: &[u32; 3]| {
        (p[f[1] as usize] - p[f[0] as usize])
            .cross(p[f[2] as usize] - p[f[0] as usize])
            .length()
    };
    for _ in 0..4 {
        let mut edge_faces: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
        for (i, f) in faces.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (f[k], f[(k + 1) % 3]);
                edge_faces.entry((a.min(b), a.max(b))).or_default().push(i);
            }
        }
        let mut drop: HashSet<usize> = HashSet::new();
        let mut crowded: Vec<&Vec<usize>> = edge_faces.values().filter(|l| l.len() > 2).collect();
        crowded.sort_unstable();
        for l in crowded {
            {
                let mut l: Vec<usize> = l.iter().copied().filter(|i| !drop.contains(i)).collect();
                l.sort_by(|&a, &b| area(&faces[a]).total_cmp(&area(&faces[b])));
                while l.len() > 2 {
                    drop.insert(l.remove(0));
                }
            }
        }
        // directed-edge conflicts (two faces traversing an edge the same way)
        let mut directed: HashMap<(u32, u32), usize> = HashMap::new();
        for (i, f) in faces.iter().enumerate() {
            if drop.contains(&i) {
                continue;
            }
            for k in 0..3 {
                if let Some(&j) = directed.get(&(f[k], f[(k + 1) % 3])) {
                    drop.insert(if area(&faces[j]) < area(f) { j } else { i });
                } else {
                    directed.insert((f[k], f[(k + 1) % 3]), i);
                }
            }
        }
        if drop.is_empty() {
            break;
        }
        let mut i = 0;
        faces.retain(|_| {
            i += 1;
            !drop.contains(&(i - 1))
        });
    }
    if !fill {
        return faces;
    }
    // close small holes
    let mut directed: HashSet<(u32, u32)> = HashSet::new();
    for f in &faces {
        for k in 0..3 {
            directed.insert((f[k], f[(k + 1) % 3]));
        }
    }
    // boundary half-edges: (a, b) present, (b, a) missing → the hole runs b → a
    let mut next: HashMap<u32, Vec<u32>> = HashMap::new();
    for f in &faces {
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            if !directed.contains(&(b, a)) {
                next.entry(b).or_default().push(a);
            }
        }
    }
    let mut used: HashSet<(u32, u32)> = HashSet::new();
    let mut starts: Vec<u32> = next.keys().copied().collect();
    starts.sort_unstable();
    for s in starts {
        for &first in next.get(&s).cloned().unwrap_or_default().iter() {
            if used.contains(&(s, first)) {
                continue;
            }
            let mut lp = vec![s];
            let mut cur = first;
            let mut prev = s;
            let mut ok = false;
            for _ in 0..8 {
                lp.push(cur);
                used.insert((prev, cur));
                if cur == s {
                    ok = true;
                    break;
                }
                let Some(nx) = next
                    .get(&cur)
                    .and_then(|l| l.iter().copied().find(|&x| !used.contains(&(cur, x))))
                else {
                    break;
                };
                prev = cur;
                cur = nx;
            }
            if ok {
                lp.pop();
                if lp.len() >= 3 && lp.iter().collect::<HashSet<_>>().len() == lp.len() {
                    for i in 1..lp.len() - 1 {
                        faces.push([lp[0], lp[i], lp[i + 1]]);
                    }
                }
            }
        }
    }
    faces
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::shapes;
    use rand::SeedableRng;

    #[test]
    fn sphere_resamples_to_a_closed_surface_on_the_sphere() {
        let s = shapes::icosphere(1.0, 4);
        let top = FineTopology::new(
            s.vertex_count(),
            &s.faces,
            levels_for(s.vertex_count(), 300),
        );
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let r = resample(&top, &s.positions, 300, &mut rng);
        assert!(
            r.positions.len() > 280 && r.positions.len() <= 300,
            "{}",
            r.positions.len()
        );
        // on the (polyhedral) sphere
        for q in &r.positions {
            assert!((q.length() - 1.0).abs() < 0.01);
        }
        // Euler characteristic 2 and few boundary edges
        let mut e: HashMap<(u32, u32), usize> = HashMap::new();
        for f in &r.faces {
            for k in 0..3 {
                let (a, b) = (f[k], f[(k + 1) % 3]);
                *e.entry((a.min(b), a.max(b))).or_default() += 1;
            }
        }
        let boundary = e.values().filter(|&&c| c == 1).count();
        assert!(boundary <= 6, "{boundary} boundary edges");
        if boundary == 0 {
            let chi = r.positions.len() as i64 - e.len() as i64 + r.faces.len() as i64;
            assert_eq!(chi, 2);
        }
        // outward orientation kept
        let m = bodymark_mesh::Mesh::new(r.positions.clone(), r.faces.clone()).unwrap();
        assert!(m.signed_volume() > 3.5);
        // a different seed gives a different triangulation
        let r2 = resample(
            &top,
            &s.positions,
            300,
            &mut rand_chacha::ChaCha8Rng::seed_from_u64(2),
        );
        assert_ne!(r.positions, r2.positions);
    }
}
