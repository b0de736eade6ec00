//! Bounding volume hierarchy over a mesh's triangles: closest point on the surface (with
//! barycentric coordinates) and ray casting.
//!
//! Built top-down with the surface area heuristic over 16 centroid bins per node
//! (Wald, "On fast Construction of SAH-based Bounding Volume Hierarchies", IEEE Symposium on
//! Interactive Ray Tracing 2007), leaves of at most 8 triangles. Triangles are copied into leaf
//! order, so queries touch contiguous memory. Meshes of more than [`COMPACT_ABOVE`] faces (big
//! scans) get a compact hierarchy instead, built in one sort: faces in Morton order of their
//! centroids split at the middle of each range, and only the positions and the corner indices
//! kept (about 50 instead of 200 bytes a face during the build); queries give the same
//! distances, though a tie between equally close faces may pick another of them. Queries are exact in `f64`: closest points use
//! Ericson's Voronoi-region test ([`closest_point_on_triangle`]) and rays the watertight test
//! of Woop et al. 2013 ([`PreparedRay`]). A `Bvh` is immutable and `Sync`: share one between
//! rayon workers.
//!
//! ```
//! use bodymark_mesh::{bvh::Bvh, shapes, DVec3};
//! let sphere = shapes::icosphere(1.0, 3);
//! let bvh = Bvh::new(&sphere);
//! let hit = bvh.closest_point(DVec3::new(0.0, 0.0, 3.0));
//! assert!((hit.distance - 2.0).abs() < 0.01);
//! let ray = bvh.ray_cast(DVec3::new(0.0, 0.0, 3.0), DVec3::NEG_Z, 10.0).unwrap();
//! assert!((ray.t - 2.0).abs() < 0.01);
//! ```

use crate::triangle::{closest_point_on_triangle, PreparedRay};
use crate::{Aabb, Mesh, SurfacePoint};
use glam::DVec3;
use rayon::prelude::*;

/// The closest point on the surface to a query point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosestHit {
    /// Face and barycentric coordinates of the closest point.
    pub point: SurfacePoint,
    /// Its position.
    pub position: DVec3,
    /// Euclidean distance from the query point (mesh units).
    pub distance: f64,
}

/// Where a ray meets the surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayHit {
    /// Ray parameter: the hit is `origin + t·dir` (a distance when `dir` has unit length).
    pub t: f64,
    /// Face and barycentric coordinates of the hit.
    pub point: SurfacePoint,
    /// The face that was hit (`== point.face`).
    pub face: u32,
    /// Position of the hit.
    pub position: DVec3,
    /// `true` when the ray meets the face's front side (`dir · normal < 0`).
    pub front_face: bool,
}

/// A ray query with all options; [`Bvh::ray_cast`] is the common special case.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    /// Start of the ray.
    pub origin: DVec3,
    /// Direction (any non-zero length; `t` is measured in multiples of it).
    pub dir: DVec3,
    /// Hits need `t > t_min` (default 0).
    pub t_min: f64,
    /// Hits need `t <= t_max`.
    pub t_max: f64,
    /// A face to ignore (e.g. the face a ray starts from), if any.
    pub skip_face: Option<u32>,
}

impl Ray {
    /// The ray `origin + t·dir` for `0 < t <= t_max`.
    pub fn new(origin: DVec3, dir: DVec3, t_max: f64) -> Self {
        Ray {
            origin,
            dir,
            t_min: 0.0,
            t_max,
            skip_face: None,
        }
    }
}

#[derive(Debug, Clone, Copy)]
struct Node {
    min: DVec3,
    max: DVec3,
    /// Leaf: first triangle slot. Internal: index of the left child (the right is `+1`).
    start: u32,
    /// Leaf: number of triangles (> 0). Internal: 0.
    count: u32,
}

impl Node {
    /// A placeholder, filled in once its subtree is built.
    const BLANK: Node = Node {
        min: DVec3::ZERO,
        max: DVec3::ZERO,
        start: 0,
        count: 0,
    };
}

/// A bounding volume hierarchy over the triangles of a mesh. See the [module docs](self).
#[derive(Debug, Clone)]
pub struct Bvh {
    nodes: Vec<Node>,
    /// Triangle corners in leaf order (empty for a compact hierarchy).
    tris: Vec<[DVec3; 3]>,
    /// Compact hierarchy: the mesh's positions and each slot's corner indices.
    compact: Option<(Vec<DVec3>, Vec<[u32; 3]>)>,
    /// Mesh face of each slot.
    face_of: Vec<u32>,
}

/// Meshes with more faces than this get a compact hierarchy (see the [module docs](self)).
pub const COMPACT_ABOVE: usize = 250_000;

const MAX_LEAF: usize = 8;
const BINS: usize = 16;

#[inline]
fn box_dist2(min: DVec3, max: DVec3, p: DVec3) -> f64 {
    let d = (min - p).max(DVec3::ZERO).max(p - max);
    d.length_squared()
}

#[inline]
fn area(min: DVec3, max: DVec3) -> f64 {
    let e = (max - min).max(DVec3::ZERO);
    e.x * e.y + e.y * e.z + e.z * e.x
}

/// Entry and exit of a ray in a box, or `None` when it misses within `[t0, t1]`.
#[inline]
fn slab(min: DVec3, max: DVec3, o: DVec3, inv: DVec3, t0: f64, t1: f64) -> Option<f64> {
    let a = (min - o) * inv;
    let b = (max - o) * inv;
    // `inv` is finite (see `safe_recip`), so no 0·∞ = NaN arises for origins on a slab plane.
    let lo = a.x.min(b.x).max(a.y.min(b.y)).max(a.z.min(b.z)).max(t0);
    let hi = a.x.max(b.x).min(a.y.max(b.y)).min(a.z.max(b.z)).min(t1);
    // Pad by a few ulps so that rays grazing a box boundary are not lost.
    (lo <= hi * (1.0 + 4.0 * f64::EPSILON) + f64::MIN_POSITIVE).then_some(lo)
}

/// Component-wise `1/d`, with zero components replaced by a huge finite value of the same
/// sign so that slab tests never compute `0·∞`.
fn safe_recip(d: DVec3) -> DVec3 {
    let r = |x: f64| {
        if x == 0.0 {
            1.0 / f64::MIN_POSITIVE.copysign(x)
        } else {
            1.0 / x
        }
    };
    DVec3::new(r(d.x), r(d.y), r(d.z))
}

impl Bvh {
    /// Build the hierarchy over all faces of `mesh` (a mesh without faces gives an empty
    /// hierarchy, for which [`Bvh::is_empty`] is true).
    pub fn new(mesh: &Mesh) -> Bvh {
        if mesh.face_count() > COMPACT_ABOVE {
            Self::build_compact(mesh)
        } else {
            Self::build(mesh)
        }
    }

    /// The compact hierarchy of a huge mesh: faces sorted by the Morton code of their
    /// centroid (Lauterbach et al., "Fast BVH Construction on GPUs", Eurographics 2009),
    /// split at the middle of each range, bounds formed bottom-up; positions and corner
    /// indices instead of copied triangles. Time `O(n log n)` for the sort alone, no per-face
    /// temporaries beyond the 16-byte sort keys.
    fn build_compact(mesh: &Mesh) -> Bvh {
        let n = mesh.face_count();
        let mut bvh = Bvh {
            nodes: Vec::with_capacity(n / 2 + 1),
            tris: Vec::new(),
            compact: Some((mesh.positions.clone(), Vec::with_capacity(n))),
            face_of: Vec::with_capacity(n),
        };
        if n == 0 {
            return bvh;
        }
        let centroid = |f: usize| {
            let t = mesh.triangle(f);
            (t[0] + t[1] + t[2]) / 3.0
        };
        let (mut cmin, mut cmax) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
        for f in 0..n {
            let c = centroid(f);
            cmin = cmin.min(c);
            cmax = cmax.max(c);
        }
        let scale = ((1u64 << 21) - 1) as f64 / (cmax - cmin).max_element().max(f64::MIN_POSITIVE);
        // Spread the low 21 bits of x to every third bit.
        fn spread(mut x: u64) -> u64 {
            x &= 0x1f_ffff;
            x = (x | x << 32) & 0x001f_0000_0000_ffff;
            x = (x | x << 16) & 0x001f_0000_ff00_00ff;
            x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
            x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
            x = (x | x << 2) & 0x1249_2492_4924_9249;
            x
        }
        let mut keys: Vec<(u64, u32)> = (0..n)
            .into_par_iter()
            .map(|f| {
                let q = (centroid(f) - cmin) * scale;
                let code = spread(q.x as u64) | spread(q.y as u64) << 1 | spread(q.z as u64) << 2;
                (code, f as u32)
            })
            .collect();
        keys.par_sort_unstable();
        let (positions, corners) = bvh.compact.as_mut().expect("compact");
        for &(_, f) in &keys {
            corners.push(mesh.faces[f as usize]);
            bvh.face_of.push(f);
        }
        drop(keys);
        let positions: &[DVec3] = positions;
        let corners: &[[u32; 3]] = corners;
        bvh.nodes.push(Node::BLANK);
        /// Fill node `node` over slots `start..end` and its subtree; returns its bounds.
        fn fill(
            nodes: &mut Vec<Node>,
            node: usize,
            start: usize,
            end: usize,
            positions: &[DVec3],
            corners: &[[u32; 3]],
        ) -> (DVec3, DVec3) {
            let (min, max) = if end - start <= MAX_LEAF {
                let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
                for c in &corners[start..end] {
                    for &v in c {
                        lo = lo.min(positions[v as usize]);
                        hi = hi.max(positions[v as usize]);
                    }
                }
                nodes[node].start = start as u32;
                nodes[node].count = (end - start) as u32;
                (lo, hi)
            } else {
                let left = nodes.len();
                let blank = nodes[node];
                nodes.push(blank);
                nodes.push(blank);
                let mid = start + (end - start) / 2;
                let (a, b) = fill(nodes, left, start, mid, positions, corners);
                let (c, d) = fill(nodes, left + 1, mid, end, positions, corners);
                nodes[node].start = left as u32;
                nodes[node].count = 0;
                (a.min(c), b.max(d))
            };
            nodes[node].min = min;
            nodes[node].max = max;
            (min, max)
        }
        fill(&mut bvh.nodes, 0, 0, n, positions, corners);
        bvh
    }

    fn build(mesh: &Mesh) -> Bvh {
        let n = mesh.face_count();
        let mut bvh = Bvh {
            nodes: Vec::with_capacity(2 * n / 3 + 1),
            tris: Vec::with_capacity(n),
            compact: None,
            face_of: Vec::with_capacity(n),
        };
        if n == 0 {
            return bvh;
        }
        let centroid: Vec<DVec3> = (0..n)
            .map(|f| {
                let t = mesh.triangle(f);
                (t[0] + t[1] + t[2]) / 3.0
            })
            .collect();
        let tmin: Vec<DVec3> = (0..n)
            .map(|f| {
                let t = mesh.triangle(f);
                t[0].min(t[1]).min(t[2])
            })
            .collect();
        let tmax: Vec<DVec3> = (0..n)
            .map(|f| {
                let t = mesh.triangle(f);
                t[0].max(t[1]).max(t[2])
            })
            .collect();
        let mut order: Vec<u32> = (0..n as u32).collect();
        bvh.nodes.push(Node {
            min: DVec3::ZERO,
            max: DVec3::ZERO,
            start: 0,
            count: 0,
        });
        // (node, start, end) ranges of `order` still to build.
        let mut stack = vec![(0usize, 0usize, n)];
        while let Some((node, start, end)) = stack.pop() {
            let items = &mut order[start..end];
            let (mut bmin, mut bmax) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
            let (mut cmin, mut cmax) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
            for &i in items.iter() {
                let i = i as usize;
                bmin = bmin.min(tmin[i]);
                bmax = bmax.max(tmax[i]);
                cmin = cmin.min(centroid[i]);
                cmax = cmax.max(centroid[i]);
            }
            let count = end - start;
            let split = if count <= 2 {
                None
            } else {
                choose_split(items, &centroid, &tmin, &tmax, cmin, cmax, bmin, bmax)
            };
            let mid = match split {
                Some(m) => Some(start + m),
                None if count > MAX_LEAF => Some(start + count / 2), // coincident centroids
                None => None,
            };
            match mid {
                Some(mid) => {
                    let left = bvh.nodes.len();
                    bvh.nodes.push(Node::BLANK);
                    bvh.nodes.push(Node::BLANK);
                    bvh.nodes[node] = Node {
                        min: bmin,
                        max: bmax,
                        start: left as u32,
                        count: 0,
                    };
                    stack.push((left + 1, mid, end));
                    stack.push((left, start, mid));
                }
                None => {
                    let first = bvh.face_of.len();
                    for &i in items.iter() {
                        bvh.tris.push(mesh.triangle(i as usize));
                        bvh.face_of.push(i);
                    }
                    bvh.nodes[node] = Node {
                        min: bmin,
                        max: bmax,
                        start: first as u32,
                        count: count as u32,
                    };
                }
            }
        }
        bvh
    }

    /// `true` when the mesh had no faces (queries then find nothing).
    pub fn is_empty(&self) -> bool {
        self.face_of.is_empty()
    }

    /// Number of triangles.
    pub fn len(&self) -> usize {
        self.face_of.len()
    }

    /// The corners of the triangle in `slot`.
    #[inline]
    fn tri(&self, slot: usize) -> [DVec3; 3] {
        match &self.compact {
            None => self.tris[slot],
            Some((positions, corners)) => corners[slot].map(|v| positions[v as usize]),
        }
    }

    /// Bounding box of all triangles, or `None` when empty.
    pub fn bounding_box(&self) -> Option<Aabb> {
        (!self.is_empty()).then(|| Aabb {
            min: self.nodes[0].min,
            max: self.nodes[0].max,
        })
    }

    /// The closest point on the surface to `p`.
    ///
    /// # Panics
    /// If the mesh has no faces ([`Bvh::is_empty`]); use [`Bvh::try_closest_point`] when
    /// that can happen.
    pub fn closest_point(&self, p: DVec3) -> ClosestHit {
        self.try_closest_point(p)
            .expect("Bvh::closest_point on a mesh without faces")
    }

    /// The closest point on the surface to `p`, or `None` when the mesh has no faces or `p`
    /// is not finite.
    pub fn try_closest_point(&self, p: DVec3) -> Option<ClosestHit> {
        self.closest_point_within(p, f64::INFINITY)
    }

    /// The closest point on the surface to `p` if it is at most `max_distance` away.
    pub fn closest_point_within(&self, p: DVec3, max_distance: f64) -> Option<ClosestHit> {
        if self.is_empty() || !p.is_finite() {
            return None;
        }
        let mut best = if max_distance.is_finite() {
            max_distance * max_distance
        } else {
            f64::INFINITY
        };
        let mut found: Option<(usize, DVec3, [f64; 3])> = None;
        let mut stack: Vec<u32> = Vec::with_capacity(64);
        stack.push(0);
        while let Some(n) = stack.pop() {
            let node = &self.nodes[n as usize];
            if box_dist2(node.min, node.max, p) > best {
                continue;
            }
            if node.count > 0 {
                let s = node.start as usize;
                for slot in s..s + node.count as usize {
                    let [a, b, c] = self.tri(slot);
                    let (q, w) = closest_point_on_triangle(p, a, b, c);
                    let d2 = q.distance_squared(p);
                    if d2 < best || (d2 == best && found.is_none()) {
                        best = d2;
                        found = Some((slot, q, w));
                    }
                }
            } else {
                let l = node.start;
                let (ln, rn) = (&self.nodes[l as usize], &self.nodes[l as usize + 1]);
                let dl = box_dist2(ln.min, ln.max, p);
                let dr = box_dist2(rn.min, rn.max, p);
                // Visit the nearer child first (pushed last).
                let (near, dn, far, df) = if dl <= dr {
                    (l, dl, l + 1, dr)
                } else {
                    (l + 1, dr, l, dl)
                };
                if df <= best {
                    stack.push(far);
                }
                if dn <= best {
                    stack.push(near);
                }
            }
        }
        found.map(|(slot, q, w)| ClosestHit {
            point: SurfacePoint {
                face: self.face_of[slot],
                bary: w,
            },
            position: q,
            distance: q.distance(p),
        })
    }

    /// Closest points for many query points, in parallel.
    ///
    /// # Panics
    /// If the mesh has no faces.
    pub fn closest_points(&self, points: &[DVec3]) -> Vec<ClosestHit> {
        points.par_iter().map(|&p| self.closest_point(p)).collect()
    }

    /// The first hit of the ray `origin + t·dir`, `0 < t <= max_t`, or `None`.
    pub fn ray_cast(&self, origin: DVec3, dir: DVec3, max_t: f64) -> Option<RayHit> {
        self.ray_cast_with(&Ray::new(origin, dir, max_t))
    }

    /// The first hit of a [`Ray`] with all options.
    pub fn ray_cast_with(&self, ray: &Ray) -> Option<RayHit> {
        let mut best: Option<RayHit> = None;
        let mut t_max = ray.t_max;
        self.traverse(ray, |slot, t, w, bvh| {
            if t < t_max || best.is_none() {
                t_max = t;
                best = Some(bvh.hit(ray, slot, t, w));
            }
            (false, t_max)
        });
        best
    }

    /// Every hit of the ray `origin + t·dir`, `0 < t <= max_t`, sorted by `t`. A ray through a
    /// shared edge or vertex may report each face there.
    pub fn ray_cast_all(&self, origin: DVec3, dir: DVec3, max_t: f64) -> Vec<RayHit> {
        let ray = Ray::new(origin, dir, max_t);
        let mut hits = Vec::new();
        self.traverse(&ray, |slot, t, w, bvh| {
            hits.push(bvh.hit(&ray, slot, t, w));
            (false, ray.t_max)
        });
        hits.sort_by(|a, b| a.t.total_cmp(&b.t).then(a.face.cmp(&b.face)));
        hits
    }

    /// Whether the ray `origin + t·dir` meets the surface for some `0 < t <= max_t`
    /// (visibility tests; stops at the first hit found).
    pub fn any_hit(&self, origin: DVec3, dir: DVec3, max_t: f64) -> bool {
        let mut hit = false;
        self.traverse(&Ray::new(origin, dir, max_t), |_, t, _, _| {
            hit = true;
            (true, t)
        });
        hit
    }

    fn hit(&self, ray: &Ray, slot: usize, t: f64, w: [f64; 3]) -> RayHit {
        let [a, b, c] = self.tri(slot);
        let face = self.face_of[slot];
        RayHit {
            t,
            point: SurfacePoint { face, bary: w },
            face,
            position: a * w[0] + b * w[1] + c * w[2],
            front_face: (b - a).cross(c - a).dot(ray.dir) < 0.0,
        }
    }

    /// Visit triangle hits; `on_hit(slot, t, bary, self)` returns `(stop, new_t_max)`.
    fn traverse(
        &self,
        ray: &Ray,
        mut on_hit: impl FnMut(usize, f64, [f64; 3], &Bvh) -> (bool, f64),
    ) {
        if self.is_empty() || ray.t_max.partial_cmp(&ray.t_min) != Some(std::cmp::Ordering::Greater)
        {
            return;
        }
        let Some(pr) = PreparedRay::new(ray.origin, ray.dir) else {
            return;
        };
        let inv = safe_recip(ray.dir);
        let mut t_max = ray.t_max;
        let mut stack: Vec<(u32, f64)> = Vec::with_capacity(64);
        if slab(
            self.nodes[0].min,
            self.nodes[0].max,
            ray.origin,
            inv,
            ray.t_min,
            t_max,
        )
        .is_none()
        {
            return;
        }
        stack.push((0, ray.t_min));
        while let Some((n, t_enter)) = stack.pop() {
            if t_enter > t_max {
                continue;
            }
            let node = &self.nodes[n as usize];
            if node.count > 0 {
                let s = node.start as usize;
                for slot in s..s + node.count as usize {
                    if ray.skip_face == Some(self.face_of[slot]) {
                        continue;
                    }
                    let [a, b, c] = self.tri(slot);
                    if let Some((t, w)) = pr.intersect(a, b, c, ray.t_min, t_max) {
                        let (stop, new_max) = on_hit(slot, t, w, self);
                        if stop {
                            return;
                        }
                        t_max = new_max;
                    }
                }
            } else {
                let l = node.start;
                let (ln, rn) = (&self.nodes[l as usize], &self.nodes[l as usize + 1]);
                let hl = slab(ln.min, ln.max, ray.origin, inv, ray.t_min, t_max);
                let hr = slab(rn.min, rn.max, ray.origin, inv, ray.t_min, t_max);
                match (hl, hr) {
                    (Some(a), Some(b)) => {
                        if a <= b {
                            stack.push((l + 1, b));
                            stack.push((l, a));
                        } else {
                            stack.push((l, a));
                            stack.push((l + 1, b));
                        }
                    }
                    (Some(a), None) => stack.push((l, a)),
                    (None, Some(b)) => stack.push((l + 1, b)),
                    (None, None) => {}
                }
            }
        }
    }
}

/// Binned SAH split of `items` (reordered in place); returns the split position or `None`
/// when a leaf is cheaper (or the centroids coincide).
#[allow(clippy::too_many_arguments)]
fn choose_split(
    items: &mut [u32],
    centroid: &[DVec3],
    tmin: &[DVec3],
    tmax: &[DVec3],
    cmin: DVec3,
    cmax: DVec3,
    bmin: DVec3,
    bmax: DVec3,
) -> Option<usize> {
    let ext = cmax - cmin;
    let axis = if ext.x >= ext.y && ext.x >= ext.z {
        0
    } else if ext.y >= ext.z {
        1
    } else {
        2
    };
    if ext[axis].is_nan() || ext[axis] <= 0.0 {
        return None;
    }
    let scale = BINS as f64 / ext[axis];
    let bin_of =
        |i: u32| (((centroid[i as usize][axis] - cmin[axis]) * scale) as usize).min(BINS - 1);
    let mut count = [0usize; BINS];
    let mut lo = [DVec3::INFINITY; BINS];
    let mut hi = [DVec3::NEG_INFINITY; BINS];
    for &i in items.iter() {
        let b = bin_of(i);
        count[b] += 1;
        lo[b] = lo[b].min(tmin[i as usize]);
        hi[b] = hi[b].max(tmax[i as usize]);
    }
    // Sweep from the right to get suffix areas, then from the left.
    let mut right_area = [0.0; BINS];
    let (mut rlo, mut rhi, mut rcount) = (DVec3::INFINITY, DVec3::NEG_INFINITY, 0usize);
    let mut right_count = [0usize; BINS];
    for b in (1..BINS).rev() {
        rlo = rlo.min(lo[b]);
        rhi = rhi.max(hi[b]);
        rcount += count[b];
        right_area[b] = area(rlo, rhi);
        right_count[b] = rcount;
    }
    let (mut llo, mut lhi, mut lcount) = (DVec3::INFINITY, DVec3::NEG_INFINITY, 0usize);
    let mut best = (f64::INFINITY, 0usize);
    for b in 1..BINS {
        llo = llo.min(lo[b - 1]);
        lhi = lhi.max(hi[b - 1]);
        lcount += count[b - 1];
        if lcount == 0 || right_count[b] == 0 {
            continue;
        }
        let cost = area(llo, lhi) * lcount as f64 + right_area[b] * right_count[b] as f64;
        if cost < best.0 {
            best = (cost, b);
        }
    }
    if best.1 == 0 {
        return None;
    }
    let n = items.len();
    // Leaf cost (1 per triangle) against traversal (~1) + child costs, relative to the node area.
    let leaf_cost = n as f64;
    let split_cost = 1.0 + best.0 / area(bmin, bmax).max(f64::MIN_POSITIVE);
    if n <= MAX_LEAF && leaf_cost <= split_cost {
        return None;
    }
    // Partition: bins < best.1 to the left.
    let mut left = 0;
    for k in 0..n {
        if bin_of(items[k]) < best.1 {
            items.swap(k, left);
            left += 1;
        }
    }
    (left > 0 && left < n).then_some(left)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn compact_layout_gives_the_same_answers() {
        let m = jittered(7);
        let (full, compact) = (Bvh::build(&m), Bvh::build_compact(&m));
        assert!(compact.tris.is_empty() && !full.tris.is_empty());
        assert_eq!(full.len(), compact.len());
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut hits = 0;
        for _ in 0..300 {
            let p = DVec3::new(
                rng.random_range(-2.0..2.0),
                rng.random_range(-2.0..2.0),
                rng.random_range(-1.0..1.0),
            );
            let (a, b) = (full.closest_point(p), compact.closest_point(p));
            assert_eq!(a.distance, b.distance);
            assert!(m.point_at(&b.point).distance(b.position) < 1e-12);
            let d = DVec3::new(rng.random_range(-1.0..1.0), 0.3, -0.2);
            let (a, b) = (full.ray_cast(p, d, 10.0), compact.ray_cast(p, d, 10.0));
            assert_eq!(a.map(|h| h.t), b.map(|h| h.t));
            hits += usize::from(a.is_some());
        }
        assert!(hits > 30, "{hits}");
        assert_eq!(
            full.bounding_box().unwrap(),
            compact.bounding_box().unwrap()
        );
    }

    fn jittered(seed: u64) -> Mesh {
        let mut m = shapes::torus(1.0, 0.3, 40, 20);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        for p in &mut m.positions {
            *p += DVec3::new(
                rng.random_range(-0.02..0.02),
                rng.random_range(-0.02..0.02),
                rng.random_range(-0.02..0.02),
            );
        }
        m
    }

    fn random_point(rng: &mut ChaCha8Rng, s: f64) -> DVec3 {
        DVec3::new(
            rng.random_range(-s..s),
            rng.random_range(-s..s),
            rng.random_range(-s..s),
        )
    }

    #[test]
    fn closest_point_matches_brute_force() {
        let m = jittered(1);
        let bvh = Bvh::new(&m);
        assert_eq!(bvh.len(), m.face_count());
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        for k in 0..3000 {
            let p = random_point(&mut rng, if k % 2 == 0 { 1.5 } else { 4.0 });
            let hit = bvh.closest_point(p);
            let brute = (0..m.face_count())
                .map(|f| {
                    let [a, b, c] = m.triangle(f);
                    closest_point_on_triangle(p, a, b, c).0.distance(p)
                })
                .fold(f64::INFINITY, f64::min);
            assert!(
                (hit.distance - brute).abs() <= 1e-12,
                "{} vs {brute}",
                hit.distance
            );
            // The surface point reproduces the position on the reported face.
            assert!(m.point_at(&hit.point).distance(hit.position) < 1e-12);
            assert!((hit.position.distance(p) - hit.distance).abs() < 1e-12);
        }
    }

    #[test]
    fn closest_point_on_surface_vertices_is_exact() {
        let m = shapes::icosphere(2.0, 3);
        let bvh = Bvh::new(&m);
        for (v, &p) in m.positions.iter().enumerate().step_by(7) {
            let hit = bvh.closest_point(p);
            assert_eq!(hit.distance, 0.0);
            assert!(m.faces[hit.point.face as usize].contains(&(v as u32)));
        }
        assert!(bvh
            .closest_point_within(DVec3::new(0.0, 0.0, 5.0), 2.9)
            .is_none());
        assert!(bvh
            .closest_point_within(DVec3::new(0.0, 0.0, 5.0), 3.1)
            .is_some());
        assert!(bvh.try_closest_point(DVec3::NAN).is_none());
    }

    #[test]
    fn rays_match_brute_force() {
        let m = jittered(3);
        let bvh = Bvh::new(&m);
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let mut hits = 0;
        for _ in 0..3000 {
            let o = random_point(&mut rng, 2.0);
            let d = random_point(&mut rng, 1.0);
            let max_t = rng.random_range(0.5..5.0);
            let pr = PreparedRay::new(o, d).unwrap();
            let mut brute: Vec<(f64, u32)> = (0..m.face_count())
                .filter_map(|f| {
                    let [a, b, c] = m.triangle(f);
                    pr.intersect(a, b, c, 0.0, max_t)
                        .map(|(t, _)| (t, f as u32))
                })
                .collect();
            brute.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            let first = bvh.ray_cast(o, d, max_t);
            assert_eq!(first.map(|h| h.t), brute.first().map(|b| b.0));
            let all = bvh.ray_cast_all(o, d, max_t);
            assert_eq!(all.iter().map(|h| (h.t, h.face)).collect::<Vec<_>>(), brute);
            assert_eq!(bvh.any_hit(o, d, max_t), !brute.is_empty());
            if let Some(h) = first {
                hits += 1;
                assert!((o + d * h.t).distance(h.position) < 1e-9);
                assert!(m.point_at(&h.point).distance(h.position) < 1e-12);
                let n = m.face_normal(h.face as usize);
                assert_eq!(h.front_face, n.dot(d) < 0.0);
            }
        }
        assert!(hits > 300, "{hits}");
    }

    #[test]
    fn ray_options_and_analytic_sphere() {
        let m = shapes::icosphere(1.0, 4);
        let bvh = Bvh::new(&m);
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for _ in 0..200 {
            let d = random_point(&mut rng, 1.0).normalize();
            // From the centre, every direction hits the sphere from inside at t ≈ 1.
            let h = bvh
                .ray_cast(DVec3::ZERO, d, 2.0)
                .expect("watertight sphere");
            assert!(h.t > 0.995 && h.t <= 1.0, "{}", h.t);
            assert!(!h.front_face);
            // Restarting at the hit and skipping its face: the ray leaves the sphere.
            let again = bvh.ray_cast_with(&Ray {
                origin: h.position,
                dir: d,
                t_min: 0.0,
                t_max: 10.0,
                skip_face: Some(h.face),
            });
            assert!(again.is_none_or(|a| a.t < 1e-9), "{again:?}");
            // A ray from outside towards the centre enters from the front at t ≈ 2.
            let h = bvh.ray_cast(d * 3.0, -d, 10.0).unwrap();
            assert!(h.front_face && (h.t - 2.0).abs() < 0.005);
            assert_eq!(bvh.ray_cast_all(d * 3.0, -d, 10.0).len(), 2);
            assert!(bvh.ray_cast(d * 3.0, -d, 1.9).is_none());
        }
        assert!(bvh.ray_cast(DVec3::ZERO, DVec3::ZERO, 1.0).is_none());
    }

    #[test]
    fn axis_aligned_rays_in_box_planes_are_not_lost() {
        // Rays with zero direction components whose origin lies exactly on node box planes
        // (the sphere is split at x = 0 and y = 0): every one must hit.
        let m = shapes::uv_sphere(1.0, 40, 80);
        let bvh = Bvh::new(&m);
        for k in 0..400 {
            let a = k as f64 * std::f64::consts::TAU / 400.0;
            for d in [
                DVec3::new(a.cos(), 0.0, a.sin()),
                DVec3::new(0.0, a.cos(), a.sin()),
                DVec3::new(a.cos(), a.sin(), 0.0),
            ] {
                assert!(bvh.ray_cast(DVec3::ZERO, d, 10.0).is_some(), "{d}");
            }
        }
        assert!(bvh.ray_cast(DVec3::ZERO, DVec3::X, 10.0).is_some());
    }

    #[test]
    fn degenerate_inputs() {
        let empty = Bvh::new(&Mesh::default());
        assert!(empty.is_empty() && empty.try_closest_point(DVec3::ZERO).is_none());
        assert!(empty.ray_cast(DVec3::ZERO, DVec3::X, 1.0).is_none());
        // Many coincident triangles: still a valid tree with bounded leaves.
        let tri = [DVec3::ZERO, DVec3::X, DVec3::Y];
        let m = Mesh::new(tri.to_vec(), vec![[0, 1, 2]; 1000]).unwrap();
        let bvh = Bvh::new(&m);
        assert!(bvh.nodes.iter().all(|n| n.count as usize <= MAX_LEAF));
        let h = bvh.closest_point(DVec3::new(0.2, 0.2, 1.0));
        assert!((h.distance - 1.0).abs() < 1e-15);
        assert_eq!(
            bvh.ray_cast_all(DVec3::new(0.2, 0.2, 1.0), DVec3::NEG_Z, 2.0)
                .len(),
            1000
        );
        fn is_sync<T: Sync + Send>() {}
        is_sync::<Bvh>();
    }
}
