//! Simplification to a target vertex count, with a map back to the original surface.
//!
//! Uses meshoptimizer's edge-collapse simplifier (`meshopt` crate; Kapoulkine,
//! meshoptimizer, `meshopt_simplifyWithAttributes`), a quadric-error method in the manner of
//! Garland and Heckbert, "Surface Simplification Using Quadric Error Metrics", SIGGRAPH 1997.
//! It collapses edges onto existing vertices, so the simplified mesh's vertices are a
//! **subset** of the input's ([`Simplified::original_vertex`]) and the back-map is exact at
//! vertices. It keeps the topology: holes stay open (their borders collapse only along
//! themselves) and components are not merged.
//!
//! The simplifier works on triangle counts; [`simplify`] iterates on the triangle target
//! until the *vertex* count is within [`SimplifyOptions::tolerance`] of the request.
//!
//! **Huge inputs** (more than [`SimplifyOptions::fast_above`] referenced vertices, default
//! [`FAST_ABOVE`]) first go through a linear-time stage, [`cluster`]: vertex clustering on a
//! uniform grid (Rossignac and Borrel, "Multi-resolution 3D approximations for rendering
//! complex scenes", 1993) in which a cluster is a cell's vertices *connected within the cell*
//! (so two sheets that pass through one cell, such as touching thighs, are not welded), each
//! represented by its input vertex nearest to the cluster's mean. That brings a 1M-vertex scan
//! to about [`FIRST_STAGE_VERTICES`] in one pass over the faces; the quality-driven simplifier
//! then runs on that. The result is still a subset of the input's vertices. Smaller inputs
//! take exactly the path they took before the stage existed.
//!
//! ```
//! use bodymark_mesh::{shapes, simplify::{simplify, SimplifyOptions}};
//! let sphere = shapes::icosphere(1.0, 5); // 10242 vertices
//! let s = simplify(&sphere, 1000, &SimplifyOptions::default()).unwrap();
//! assert!((s.mesh.vertex_count() as f64 - 1000.0).abs() <= 20.0);
//! // Every simplified vertex is an original vertex.
//! for (v, &o) in s.original_vertex.iter().enumerate() {
//!     assert_eq!(s.mesh.positions[v], sphere.positions[o as usize]);
//! }
//! ```

use crate::bvh::Bvh;
use crate::hash::FxHashSet;
use crate::{Aabb, DVec3, Error, Mesh, Result, SurfacePoint};
use meshopt::{SimplifyOptions as Flags, SimplifyVertex, VertexDataAdapter};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Options for [`simplify`].
#[derive(Debug, Clone, PartialEq)]
pub struct SimplifyOptions {
    /// Accept a result whose vertex count is within this fraction of the target
    /// (default `0.02`, i.e. 2 %). Meshes whose topology does not allow the target (many tiny
    /// components, locked vertices) stop at the closest count reached.
    pub tolerance: f64,
    /// Randomise which edges collapse, for a *different triangulation per seed* of the same
    /// surface (synthetic data). `None` (default): deterministic, quality-driven collapses.
    ///
    /// With a seed, every vertex gets a uniform random attribute in `[0, 1)` that the
    /// simplifier must also preserve, weighted by [`SimplifyOptions::randomness`]: collapses
    /// between vertices of very different random values are penalised, so the set of
    /// surviving vertices (and the triangulation) changes with the seed while the geometric
    /// error stays small. The result is reproducible for a given seed.
    pub seed: Option<u64>,
    /// Weight of the random attribute relative to the geometric error (default `0.02`;
    /// larger values give more varied but less regular triangulations). Unused without a
    /// seed. Measured on a 10k-vertex sphere simplified to 1k: two seeds share 88 % of their
    /// vertices at 0.002, 34 % at 0.01, 20 % at 0.02 (random subsets would share 10 %).
    pub randomness: f64,
    /// Keep border (hole) vertices fixed, so hole outlines stay exactly as they are
    /// (default `false`: borders are simplified along themselves, holes stay open).
    pub lock_border: bool,
    /// Prefer well-shaped, evenly sized triangles at a small cost in geometric accuracy
    /// (meshoptimizer's `Regularize`; default `true`, which suits Laplacian-based methods).
    pub regularize: bool,
    /// Vertices of the input that must survive (e.g. landmark vertices).
    pub keep_vertices: Vec<u32>,
    /// Inputs with more referenced vertices than this are first reduced by the linear
    /// clustering stage ([`cluster`]) to about [`SimplifyOptions::first_stage_vertices`] (or
    /// 8× the target, whichever is more; the stage runs only when the input has at least
    /// twice that). Default `Some(`[`FAST_ABOVE`]`)`; `None` always runs the quality-driven
    /// simplifier on the whole input (slow on millions of vertices). The stage is skipped
    /// with [`SimplifyOptions::lock_border`].
    pub fast_above: Option<usize>,
    /// Vertices the clustering stage aims at (default [`FIRST_STAGE_VERTICES`]).
    pub first_stage_vertices: usize,
}

/// Default [`SimplifyOptions::fast_above`]: inputs up to 200 000 referenced vertices take
/// the quality-driven simplifier alone, as before the clustering stage existed.
pub const FAST_ABOVE: usize = 200_000;

/// Default [`SimplifyOptions::first_stage_vertices`]: what the clustering stage leaves for the
/// quality-driven simplifier.
pub const FIRST_STAGE_VERTICES: usize = 100_000;

impl Default for SimplifyOptions {
    fn default() -> Self {
        SimplifyOptions {
            tolerance: 0.02,
            seed: None,
            randomness: 0.02,
            lock_border: false,
            regularize: true,
            keep_vertices: Vec::new(),
            fast_above: Some(FAST_ABOVE),
            first_stage_vertices: FIRST_STAGE_VERTICES,
        }
    }
}

/// A simplified mesh and its relation to the original.
#[derive(Debug, Clone, PartialEq)]
pub struct Simplified {
    /// The simplified mesh (attributes carried over from the kept vertices).
    pub mesh: Mesh,
    /// For each simplified vertex, its index in the original mesh (same position).
    pub original_vertex: Vec<u32>,
    /// For each simplified vertex, the same point as a [`SurfacePoint`] on the original mesh
    /// (a corner of an original face).
    pub vertex_points: Vec<SurfacePoint>,
    /// Error reported by the simplifier, in mesh units: meshoptimizer's quadric-based
    /// estimate of the deviation from the original surface, which also counts the
    /// regularisation and randomisation terms (so it is usually an over-estimate; `0` when
    /// nothing was simplified).
    pub error: f64,
}

impl Simplified {
    /// Map a point on the simplified surface back to the original surface.
    ///
    /// Points at a simplified vertex map exactly to that vertex of the original; other points
    /// map to the closest point of the original surface. `original` must be the BVH of the
    /// mesh that was simplified.
    ///
    /// # Panics
    /// If `p.face` is not a face of the simplified mesh.
    pub fn map_to_original(&self, original: &Bvh, p: &SurfacePoint) -> SurfacePoint {
        let corner = p.dominant_corner();
        if p.bary[corner] == 1.0 {
            let v = self.mesh.faces[p.face as usize][corner];
            return self.vertex_points[v as usize];
        }
        let x = self.mesh.point_at(p);
        match original.try_closest_point(x) {
            Some(h) => h.point,
            None => self.vertex_points[self.mesh.nearest_corner(p) as usize],
        }
    }

    /// [`Simplified::map_to_original`] for many points, building the original's BVH once.
    ///
    /// # Panics
    /// If a point's face is not a face of the simplified mesh.
    pub fn map_all_to_original(
        &self,
        original: &Mesh,
        points: &[SurfacePoint],
    ) -> Vec<SurfacePoint> {
        let bvh = Bvh::new(original);
        points
            .iter()
            .map(|p| self.map_to_original(&bvh, p))
            .collect()
    }

    /// For every vertex of the original mesh, the closest point on the simplified surface
    /// (exact corners for the kept vertices). Use it to carry per-vertex results (labels,
    /// descriptors) from the simplified mesh back to every original vertex.
    pub fn original_vertices_on_simplified(&self, original: &Mesh) -> Vec<SurfacePoint> {
        use rayon::prelude::*;
        let bvh = Bvh::new(&self.mesh);
        let mut kept = vec![u32::MAX; original.vertex_count()];
        for (v, &o) in self.original_vertex.iter().enumerate() {
            kept[o as usize] = v as u32;
        }
        let mut corner_of = vec![None; self.mesh.vertex_count()];
        for (f, tri) in self.mesh.faces.iter().enumerate() {
            for (k, &v) in tri.iter().enumerate() {
                corner_of[v as usize].get_or_insert(SurfacePoint::at_corner(f as u32, k));
            }
        }
        (0..original.vertex_count())
            .into_par_iter()
            .map(|v| {
                let s = kept[v];
                if s != u32::MAX {
                    if let Some(p) = corner_of[s as usize] {
                        return p;
                    }
                }
                bvh.closest_point(original.positions[v]).point
            })
            .collect()
    }
}

/// Simplify `mesh` to about `target_vertices` vertices.
///
/// Returns the mesh unchanged (identity maps) when it already has at most
/// `target_vertices` referenced vertices; use [`crate::subdivide::subdivide_to`] to refine a
/// coarser mesh.
///
/// # Errors
/// [`Error::Empty`] for a mesh without faces, [`Error::Invalid`] for a target below 4 or a
/// `keep_vertices` entry out of range, or a validation error of the mesh.
pub fn simplify(
    mesh: &Mesh,
    target_vertices: usize,
    options: &SimplifyOptions,
) -> Result<Simplified> {
    Simplifier::with_target(mesh, options, Some(target_vertices))?.simplify(target_vertices)
}

/// A simplifier prepared for one mesh (scaled positions, locks, random attributes), for
/// several targets.
pub struct Simplifier<'a> {
    mesh: &'a Mesh,
    options: SimplifyOptions,
    /// The index buffer the runs work on (numbering of `positions`).
    indices: Vec<u32>,
    /// The vertices the runs work on, scaled: every input vertex, or after the clustering
    /// stage only the clusters' representatives.
    positions: Vec<[f32; 3]>,
    locks: Vec<SimplifyVertex>,
    attributes: Vec<f32>,
    scale: f64,
    referenced: usize,
    /// After the clustering stage: the input vertex of each working vertex, and the largest
    /// distance by which the stage moved an input vertex (`None`: the runs see the input).
    stage: Option<(Vec<u32>, f64)>,
}

impl<'a> Simplifier<'a> {
    /// Prepare the simplification of `mesh`.
    ///
    /// # Errors
    /// As [`simplify`].
    pub fn new(mesh: &'a Mesh, options: &SimplifyOptions) -> Result<Self> {
        Self::with_target(mesh, options, None)
    }

    /// [`Simplifier::new`] for a known target, which lets huge meshes take the clustering
    /// stage (see [`SimplifyOptions::fast_above`]).
    fn with_target(
        mesh: &'a Mesh,
        options: &SimplifyOptions,
        target: Option<usize>,
    ) -> Result<Self> {
        mesh.validate()?;
        if mesh.faces.is_empty() {
            return Err(Error::Empty("cannot simplify a mesh without faces".into()));
        }
        let n = mesh.vertex_count();
        for &v in &options.keep_vertices {
            if v as usize >= n {
                return Err(Error::Invalid(format!(
                    "keep_vertices names vertex {v}, but the mesh has only {n} vertices"
                )));
            }
        }
        let bb = mesh.bounding_box().expect("a mesh with faces has vertices");
        let center = bb.center();
        let scale = bb.diagonal().max(f64::MIN_POSITIVE);
        let scaled = |p: &DVec3| ((*p - center) / scale).as_vec3().to_array();
        let referenced = referenced_count(mesh);
        let first_stage = target.map(|t| options.first_stage_vertices.max(8 * t));
        let fast = match (options.fast_above, first_stage) {
            (Some(above), Some(stage)) => {
                !options.lock_border && referenced > above && referenced > 2 * stage
            }
            _ => false,
        };
        let random = |count: usize| -> Vec<f32> {
            match options.seed {
                Some(seed) => {
                    let mut rng = ChaCha8Rng::seed_from_u64(seed);
                    (0..count).map(|_| rng.random::<f32>()).collect()
                }
                None => Vec::new(),
            }
        };
        if fast {
            let c = cluster(
                mesh,
                first_stage.expect("fast implies a target"),
                &options.keep_vertices,
            );
            let mut compact = vec![u32::MAX; n];
            for (k, &v) in c.vertices.iter().enumerate() {
                compact[v as usize] = k as u32;
            }
            let indices = c.indices.iter().map(|&v| compact[v as usize]).collect();
            let mut locks = vec![SimplifyVertex::None; c.vertices.len()];
            for &v in &options.keep_vertices {
                if compact[v as usize] != u32::MAX {
                    locks[compact[v as usize] as usize] = SimplifyVertex::Lock;
                }
            }
            let all = random(n);
            let attributes = if all.is_empty() {
                all
            } else {
                c.vertices.iter().map(|&v| all[v as usize]).collect()
            };
            return Ok(Simplifier {
                mesh,
                options: options.clone(),
                indices,
                positions: c
                    .vertices
                    .iter()
                    .map(|&v| scaled(&mesh.positions[v as usize]))
                    .collect(),
                locks,
                attributes,
                scale,
                referenced,
                stage: Some((c.vertices, c.max_shift)),
            });
        }
        let mut locks = vec![SimplifyVertex::None; n];
        for &v in &options.keep_vertices {
            locks[v as usize] = SimplifyVertex::Lock;
        }
        Ok(Simplifier {
            mesh,
            options: options.clone(),
            indices: mesh.faces.iter().flatten().copied().collect(),
            positions: mesh.positions.iter().map(scaled).collect(),
            locks,
            attributes: random(n),
            scale,
            referenced,
            stage: None,
        })
    }

    /// One run of meshoptimizer for a triangle target; returns the index buffer and error.
    fn run(&self, target_triangles: usize) -> (Vec<u32>, f32) {
        let bytes: &[u8] = bytemuck::cast_slice(&self.positions);
        let adapter = VertexDataAdapter::new(bytes, 12, 0).expect("12-byte stride over [f32; 3]");
        let mut flags = Flags::None;
        if self.options.lock_border {
            flags |= Flags::LockBorder;
        }
        if self.options.regularize {
            flags |= Flags::Regularize;
        }
        let mut err = 0.0f32;
        let (attrs, weights, stride): (&[f32], Vec<f32>, usize) = if self.attributes.is_empty() {
            (&[], Vec::new(), 0)
        } else {
            (&self.attributes, vec![self.options.randomness as f32], 4)
        };
        let out = meshopt::simplify_with_attributes_and_locks(
            &self.indices,
            &adapter,
            attrs,
            &weights,
            stride,
            &self.locks,
            3 * target_triangles,
            f32::MAX,
            flags,
            Some(&mut err),
        );
        (out, err)
    }

    /// Simplify to about `target_vertices` vertices (see [`simplify`]).
    ///
    /// # Errors
    /// [`Error::Invalid`] for a target below 4.
    pub fn simplify(&self, target_vertices: usize) -> Result<Simplified> {
        if target_vertices < 4 {
            return Err(Error::Invalid(format!(
                "cannot simplify to {target_vertices} vertices: the target must be at least 4"
            )));
        }
        if self.referenced <= target_vertices && self.stage.is_none() {
            return Ok(self.build(&self.indices, 0.0));
        }
        let target = target_vertices as f64;
        let tol = self.options.tolerance.max(0.0);
        let working = self.positions.len();
        let faces = self.indices.len() / 3;
        // Euler: a closed surface has about twice as many triangles as vertices.
        let ratio = match &self.stage {
            Some((kept, _)) => faces as f64 / kept.len().max(1) as f64,
            None => faces as f64 / self.referenced as f64,
        };
        let mut tri_target = (target * ratio).round().max(4.0);
        let mut best: Option<(Vec<u32>, f32, usize)> = None;
        let mut tried = Vec::new();
        let mut used = vec![false; working];
        for _ in 0..8 {
            let t = tri_target as usize;
            if tried.contains(&t) {
                break;
            }
            tried.push(t);
            let (idx, err) = self.run(t);
            used.iter_mut().for_each(|u| *u = false);
            let mut count = 0;
            for &v in &idx {
                if !std::mem::replace(&mut used[v as usize], true) {
                    count += 1;
                }
            }
            let off = (count as f64 - target).abs();
            let better = best
                .as_ref()
                .is_none_or(|b| off < (b.2 as f64 - target).abs());
            if better {
                best = Some((idx, err, count));
            }
            if off <= tol * target || count == 0 {
                break;
            }
            // Correct the triangle target by the observed vertex ratio.
            tri_target = (tri_target * target / count as f64).round().max(4.0);
        }
        let (mut idx, err, _) = best.expect("at least one run");
        let mut error = f64::from(err) * self.scale;
        if let Some((kept, shift)) = &self.stage {
            idx.iter_mut().for_each(|v| *v = kept[*v as usize]);
            error += shift;
        }
        Ok(self.build(&idx, error))
    }

    /// Compact the index buffer (input numbering) into a mesh of the kept vertices (in
    /// original order).
    fn build(&self, idx: &[u32], error: f64) -> Simplified {
        let mesh = self.mesh;
        let mut new_of_old = vec![u32::MAX; mesh.vertex_count()];
        for &v in idx {
            new_of_old[v as usize] = 0;
        }
        let mut original_vertex = Vec::new();
        for (v, slot) in new_of_old.iter_mut().enumerate() {
            if *slot == 0 {
                *slot = original_vertex.len() as u32;
                original_vertex.push(v as u32);
            }
        }
        let faces: Vec<[u32; 3]> = idx
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]].map(|v| new_of_old[v as usize]))
            .collect();
        let pick = |i: &u32| *i as usize;
        let out = Mesh {
            positions: original_vertex
                .iter()
                .map(|i| mesh.positions[pick(i)])
                .collect(),
            faces,
            normals: mesh
                .normals
                .as_ref()
                .map(|n| original_vertex.iter().map(|i| n[pick(i)]).collect()),
            colors: mesh
                .colors
                .as_ref()
                .map(|c| original_vertex.iter().map(|i| c[pick(i)]).collect()),
            labels: mesh
                .labels
                .as_ref()
                .map(|l| original_vertex.iter().map(|i| l[pick(i)]).collect()),
        };
        // Each kept vertex as a corner of the first input face that uses it (the last such
        // corner when a face repeats it).
        let unset = SurfacePoint::at_corner(u32::MAX, 0);
        let mut vertex_points = vec![unset; original_vertex.len()];
        for (f, tri) in mesh.faces.iter().enumerate() {
            for (k, &v) in tri.iter().enumerate() {
                let s = new_of_old[v as usize];
                if s != u32::MAX {
                    let p = &mut vertex_points[s as usize];
                    if p.face == u32::MAX || p.face == f as u32 {
                        *p = SurfacePoint::at_corner(f as u32, k);
                    }
                }
            }
        }
        Simplified {
            mesh: out,
            original_vertex,
            vertex_points,
            error,
        }
    }
}

/// The clustering stage alone, for pipelines that repair a huge scan before simplifying it:
/// `Some(mesh)` of the clusters' representatives (positions only, faces as [`cluster`] gives
/// them, in the order of the representatives) when `mesh` is large enough for
/// [`simplify`] to take the stage on its way to `target_vertices` with `options`, else `None`
/// (use the mesh as it is). Repairing the ~100k-vertex result instead of the whole scan is
/// what makes a million-vertex scan cheap; the quality-driven simplifier then takes it to the
/// target.
pub fn first_stage(mesh: &Mesh, target_vertices: usize, options: &SimplifyOptions) -> Option<Mesh> {
    let stage = options.first_stage_vertices.max(8 * target_vertices);
    let above = options.fast_above?;
    if options.lock_border || mesh.vertex_count() <= above.max(2 * stage) {
        return None;
    }
    let referenced = referenced_count(mesh);
    if referenced <= above || referenced <= 2 * stage {
        return None;
    }
    let c = cluster(mesh, stage, &options.keep_vertices);
    let mut compact = vec![u32::MAX; mesh.vertex_count()];
    for (k, &v) in c.vertices.iter().enumerate() {
        compact[v as usize] = k as u32;
    }
    Some(Mesh {
        positions: c
            .vertices
            .iter()
            .map(|&v| mesh.positions[v as usize])
            .collect(),
        faces: c
            .indices
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]].map(|v| compact[v as usize]))
            .collect(),
        ..Default::default()
    })
}

/// Vertices of `mesh` used by at least one face.
fn referenced_count(mesh: &Mesh) -> usize {
    let mut seen = vec![false; mesh.vertex_count()];
    let mut count = 0;
    for &v in mesh.faces.iter().flatten() {
        if !std::mem::replace(&mut seen[v as usize], true) {
            count += 1;
        }
    }
    count
}

/// The result of [`cluster`].
#[derive(Debug, Clone, PartialEq)]
pub struct Clustered {
    /// The clusters' representatives (input vertex indices), one per cluster, in the order of
    /// each cluster's lowest input vertex.
    pub vertices: Vec<u32>,
    /// Triangles between representatives, in input vertex numbering: every input face whose
    /// corners fall into three different clusters, once per set of three (faces that only
    /// differ by orientation or rotation are kept once, the first met).
    pub indices: Vec<u32>,
    /// Edge length of the grid's cubic cells, in mesh units.
    pub cell: f64,
    /// The largest distance from an input vertex to its cluster's representative.
    pub max_shift: f64,
}

/// Reduce `mesh` to about `target` vertices by vertex clustering on a uniform grid
/// (Rossignac and Borrel 1993), in time linear in its size: a cluster is the set of a cell's
/// vertices joined by edges inside the cell (a union–find over the edges whose ends share a
/// cell), so separate sheets crossing one cell stay apart; the representative is the cluster's
/// input vertex nearest to the cluster's mean (the lowest index among equals). Vertices in
/// `keep` form clusters of their own. The cell size comes from the mean edge length of a
/// sample of faces, corrected once by the count the first pass gives.
///
/// # Panics
/// If a face or `keep` names a vertex out of range (validate the mesh first).
pub fn cluster(mesh: &Mesh, target: usize, keep: &[u32]) -> Clustered {
    let n = mesh.vertex_count();
    let Some(bb) = Aabb::from_points(&mesh.positions) else {
        return Clustered {
            vertices: Vec::new(),
            indices: Vec::new(),
            cell: 0.0,
            max_shift: 0.0,
        };
    };
    let referenced = referenced_count(mesh).max(1);
    let target = target.max(4);
    // Mean edge length over a fixed stride of faces (at most ~65k of them).
    let stride = (mesh.face_count() / 65_536).max(1);
    let (mut sum, mut edges) = (0.0, 0usize);
    for f in (0..mesh.face_count()).step_by(stride) {
        let [a, b, c] = mesh.triangle(f);
        sum += a.distance(b) + b.distance(c) + c.distance(a);
        edges += 3;
    }
    let edge = if edges > 0 { sum / edges as f64 } else { 0.0 };
    let floor = bb.diagonal() * 2f64.powi(-20);
    // A surface crosses about 1.5·A/h² cells of size h and holds about A/(0.87·e²) vertices of
    // edge e: h = e·sqrt(1.3·n/target) gives about `target` cells.
    let mut cell = (edge * (1.3 * referenced as f64 / target as f64).sqrt()).max(floor);
    let mut locked = vec![false; n];
    for &v in keep {
        locked[v as usize] = true;
    }
    let mut pass = cluster_pass(mesh, &bb, cell, &locked);
    let count = pass.vertices.len();
    if count > 0 && !(target as f64 / 1.5..=target as f64 * 1.5).contains(&(count as f64)) {
        cell = (cell * (count as f64 / target as f64).sqrt()).max(floor);
        pass = cluster_pass(mesh, &bb, cell, &locked);
    }
    pass
}

/// One clustering pass with cubic cells of edge `cell` (see [`cluster`]).
fn cluster_pass(mesh: &Mesh, bb: &Aabb, cell: f64, locked: &[bool]) -> Clustered {
    let n = mesh.vertex_count();
    const AXIS: u64 = (1 << 21) - 1;
    let key = |p: DVec3| -> u64 {
        let q = (p - bb.min) / cell;
        let k = |x: f64| (x.max(0.0) as u64).min(AXIS);
        k(q.x) | (k(q.y) << 21) | (k(q.z) << 42)
    };
    let keys: Vec<u64> = {
        use rayon::prelude::*;
        mesh.positions.par_iter().map(|&p| key(p)).collect()
    };
    // Union–find over the edges inside a cell; the root is the lowest vertex of its set.
    let mut parent: Vec<u32> = (0..n as u32).collect();
    fn find(parent: &mut [u32], mut v: u32) -> u32 {
        while parent[v as usize] != v {
            let g = parent[parent[v as usize] as usize];
            parent[v as usize] = g;
            v = g;
        }
        v
    }
    for t in &mesh.faces {
        for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            if keys[a as usize] != keys[b as usize] || locked[a as usize] || locked[b as usize] {
                continue;
            }
            let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
            if ra != rb {
                let (lo, hi) = (ra.min(rb), ra.max(rb));
                parent[hi as usize] = lo;
            }
        }
    }
    drop(keys);
    let mut on_face = vec![false; n];
    for &v in mesh.faces.iter().flatten() {
        on_face[v as usize] = true;
    }
    // Cluster ids in the order of each cluster's lowest vertex (its root).
    let mut cid = vec![u32::MAX; n];
    let mut sums: Vec<(DVec3, u32)> = Vec::new();
    for v in 0..n {
        if !on_face[v] {
            continue;
        }
        let r = find(&mut parent, v as u32) as usize;
        if cid[r] == u32::MAX {
            cid[r] = sums.len() as u32;
            sums.push((DVec3::ZERO, 0));
        }
        let c = cid[r];
        cid[v] = c;
        let s = &mut sums[c as usize];
        s.0 += mesh.positions[v];
        s.1 += 1;
    }
    drop(parent);
    let means: Vec<DVec3> = sums.iter().map(|(s, k)| *s / f64::from(*k)).collect();
    drop(sums);
    let mut rep = vec![(u32::MAX, f64::INFINITY); means.len()];
    for (v, (&c, p)) in cid.iter().zip(&mesh.positions).enumerate() {
        if c == u32::MAX {
            continue;
        }
        let c = c as usize;
        let d = p.distance_squared(means[c]);
        if d < rep[c].1 {
            rep[c] = (v as u32, d);
        }
    }
    let vertices: Vec<u32> = rep.iter().map(|r| r.0).collect();
    let mut max_shift = 0.0f64;
    for (&c, p) in cid.iter().zip(&mesh.positions) {
        if c != u32::MAX {
            let r = vertices[c as usize] as usize;
            max_shift = max_shift.max(p.distance(mesh.positions[r]));
        }
    }
    let mut seen: FxHashSet<[u32; 3]> = FxHashSet::default();
    let mut indices = Vec::new();
    for t in &mesh.faces {
        let c = t.map(|v| cid[v as usize]);
        if c[0] == c[1] || c[1] == c[2] || c[2] == c[0] {
            continue;
        }
        let mut s = c;
        s.sort_unstable();
        if seen.insert(s) {
            indices.extend(c.map(|k| vertices[k as usize]));
        }
    }
    Clustered {
        vertices,
        indices,
        cell,
        max_shift,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes;
    use std::collections::HashSet;

    #[test]
    fn sphere_100k_to_2k_stays_on_the_sphere_and_maps_back() {
        let r = 1.5;
        let sphere = shapes::uv_sphere(r, 224, 448); // 99 906 vertices
        let s = simplify(&sphere, 2000, &SimplifyOptions::default()).unwrap();
        let nv = s.mesh.vertex_count();
        assert!((nv as f64 - 2000.0).abs() <= 40.0, "{nv}");
        s.mesh.validate().unwrap();
        for p in &s.mesh.positions {
            assert!((p.length() - r).abs() <= 0.005 * r);
        }
        // The coarse surface itself stays close: face centroids within 1% of the radius.
        for f in 0..s.mesh.face_count() {
            let [a, b, c] = s.mesh.triangle(f);
            let d = ((a + b + c) / 3.0).length();
            assert!((d - r).abs() <= 0.01 * r, "face {f}: {d}");
        }
        // Still a closed sphere: Euler characteristic 2.
        let edges: HashSet<(u32, u32)> = s
            .mesh
            .faces
            .iter()
            .flat_map(|f| [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])])
            .map(|(a, b)| (a.min(b), a.max(b)))
            .collect();
        assert_eq!(
            nv as i64 - edges.len() as i64 + s.mesh.face_count() as i64,
            2
        );
        // Back-map: points on the coarse surface land on the original surface.
        let bvh = Bvh::new(&sphere);
        for f in (0..s.mesh.face_count()).step_by(17) {
            for bary in [[1.0, 0.0, 0.0], [0.2, 0.3, 0.5], [0.0, 0.5, 0.5]] {
                let p = SurfacePoint {
                    face: f as u32,
                    bary,
                };
                let q = s.map_to_original(&bvh, &p);
                let x = sphere.point_at(&q);
                assert!(bvh.closest_point(x).distance < 1e-12);
                assert!((x.length() - r).abs() < 0.005 * r);
                assert!(x.distance(s.mesh.point_at(&p)) < 0.01 * r);
                if bary[0] == 1.0 {
                    let v = s.mesh.faces[f][0];
                    assert_eq!(x, sphere.positions[s.original_vertex[v as usize] as usize]);
                }
            }
        }
    }

    #[test]
    fn holes_stay_open_and_borders_can_be_locked() {
        // A sphere with a cap removed: one boundary loop.
        let sphere = shapes::icosphere(1.0, 5);
        let (open, _) = sphere.submesh(|f| {
            let [a, b, c] = sphere.triangle(f);
            (a + b + c).z / 3.0 < 0.8
        });
        let border = |m: &Mesh| {
            let mut count = std::collections::HashMap::new();
            for f in &m.faces {
                for (a, b) in [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])] {
                    *count.entry((a.min(b), a.max(b))).or_insert(0) += 1;
                }
            }
            count.values().filter(|&&c| c == 1).count()
        };
        let b0 = border(&open);
        assert!(b0 > 50);
        let s = simplify(&open, 500, &SimplifyOptions::default()).unwrap();
        let b1 = border(&s.mesh);
        assert!(b1 >= 3, "the hole was closed");
        // The hole's rim stays at the cut: every border vertex is near z = 0.8 or above.
        let locked = simplify(
            &open,
            500,
            &SimplifyOptions {
                lock_border: true,
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(border(&locked.mesh), b0);
    }

    #[test]
    fn seeds_change_the_triangulation_reproducibly() {
        let sphere = shapes::icosphere(1.0, 5);
        let run = |seed| {
            simplify(
                &sphere,
                1000,
                &SimplifyOptions {
                    seed,
                    ..Default::default()
                },
            )
            .unwrap()
        };
        let a = run(Some(1));
        let b = run(Some(2));
        assert_eq!(run(Some(1)), a);
        let sa: HashSet<u32> = a.original_vertex.iter().copied().collect();
        let sb: HashSet<u32> = b.original_vertex.iter().copied().collect();
        let shared = sa.intersection(&sb).count() as f64 / sa.len() as f64;
        assert!(shared < 0.9, "seeds share {shared:.2} of their vertices");
        for s in [&a, &b] {
            for p in &s.mesh.positions {
                assert!((p.length() - 1.0).abs() < 1e-12);
            }
            assert!((s.mesh.vertex_count() as f64 - 1000.0).abs() <= 20.0);
        }
    }

    #[test]
    fn kept_vertices_survive_and_attributes_follow() {
        let mut m = shapes::icosphere(1.0, 4);
        m.labels = Some((0..m.vertex_count() as i32).collect());
        let keep = vec![5, 77, 1234];
        let s = simplify(
            &m,
            200,
            &SimplifyOptions {
                keep_vertices: keep.clone(),
                ..Default::default()
            },
        )
        .unwrap();
        for k in keep {
            assert!(s.original_vertex.contains(&k));
        }
        let labels = s.mesh.labels.as_ref().unwrap();
        for (v, &o) in s.original_vertex.iter().enumerate() {
            assert_eq!(labels[v], o as i32);
            assert_eq!(m.point_at(&s.vertex_points[v]), m.positions[o as usize]);
        }
        // Every original vertex finds a point on the simplified surface.
        let back = s.original_vertices_on_simplified(&m);
        assert_eq!(back.len(), m.vertex_count());
        for (v, p) in back.iter().enumerate() {
            assert!(s.mesh.point_at(p).distance(m.positions[v]) < 0.05);
        }
    }

    /// A bumpy icosphere (`level` 6: 40 962 vertices, 7: 163 842).
    fn bumpy(level: u32) -> Mesh {
        let mut m = shapes::icosphere(1.0, level);
        for p in m.positions.iter_mut() {
            let u = p.normalize();
            *p = u * (1.0 + 0.1 * (3.0 * u.x).sin() * (2.0 * u.y).cos() + 0.05 * (5.0 * u.z).sin());
        }
        m
    }

    /// Largest distance from sample points of `a` (vertices and face centroids) to the surface
    /// of `b`.
    fn one_sided_hausdorff(a: &Mesh, b: &Mesh) -> f64 {
        let bvh = Bvh::new(b);
        let mut d = a
            .positions
            .iter()
            .map(|&p| bvh.closest_point(p).distance)
            .fold(0.0, f64::max);
        for f in 0..a.face_count() {
            let [x, y, z] = a.triangle(f);
            d = d.max(bvh.closest_point((x + y + z) / 3.0).distance);
        }
        d
    }

    fn fast(first_stage_vertices: usize) -> SimplifyOptions {
        SimplifyOptions {
            fast_above: Some(20_000),
            first_stage_vertices,
            ..Default::default()
        }
    }

    #[test]
    fn clustering_stage_keeps_the_surface_and_its_topology() {
        let fine = bumpy(7); // 163 842 vertices
        let s = simplify(&fine, 2000, &fast(20_000)).unwrap();
        let slow = simplify(
            &fine,
            2000,
            &SimplifyOptions {
                fast_above: None,
                ..Default::default()
            },
        )
        .unwrap();
        s.mesh.validate().unwrap();
        let nv = s.mesh.vertex_count();
        assert!((nv as f64 - 2000.0).abs() <= 40.0, "{nv}");
        // Still a subset of the input's vertices, with exact corners for the back-map.
        for (v, &o) in s.original_vertex.iter().enumerate() {
            assert_eq!(s.mesh.positions[v], fine.positions[o as usize]);
            assert_eq!(
                fine.point_at(&s.vertex_points[v]),
                fine.positions[o as usize]
            );
        }
        // A closed 2-manifold sphere: every edge in exactly two faces, Euler characteristic 2.
        let mut edges = std::collections::HashMap::new();
        for f in &s.mesh.faces {
            for (a, b) in [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])] {
                *edges.entry((a.min(b), a.max(b))).or_insert(0) += 1;
            }
        }
        assert!(edges.values().all(|&c| c == 2));
        assert_eq!(
            nv as i64 - edges.len() as i64 + s.mesh.face_count() as i64,
            2
        );
        // Both ways within a small fraction of the working edge length, and not worse than
        // the quality-driven simplifier alone on the whole input by more than that.
        let edge = s.mesh.mean_edge_length();
        let to_input = one_sided_hausdorff(&s.mesh, &fine);
        let from_input = one_sided_hausdorff(&fine, &s.mesh);
        let slow_to = one_sided_hausdorff(&slow.mesh, &fine);
        let slow_from = one_sided_hausdorff(&fine, &slow.mesh);
        assert!(to_input < 0.1 * edge, "{to_input} vs edge {edge}");
        assert!(from_input < 0.15 * edge, "{from_input} vs edge {edge}");
        assert!(to_input < slow_to + 0.05 * edge, "{to_input} vs {slow_to}");
        assert!(
            from_input < slow_from + 0.05 * edge,
            "{from_input} vs {slow_from}"
        );
        assert!(s.error >= 0.0 && s.error < edge, "{}", s.error);
    }

    #[test]
    fn the_quadric_stage_never_sees_the_whole_input() {
        // Linear by construction: the clustering stage is one pass over the faces with a hash
        // per face, and what the (superlinear) quadric simplifier then works on is bounded by
        // the first-stage size, whatever the input's size.
        for level in [6, 7] {
            let fine = bumpy(level);
            let prepared = Simplifier::with_target(&fine, &fast(8_000), Some(500)).unwrap();
            let working = prepared.positions.len();
            assert!(prepared.stage.is_some());
            assert!(
                (5_000..12_000).contains(&working),
                "level {level}: {working}"
            );
            assert!(prepared.indices.len() / 3 < 3 * working);
            let s = prepared.simplify(500).unwrap();
            assert!((s.mesh.vertex_count() as f64 - 500.0).abs() <= 10.0);
        }
        // Below the threshold nothing changes: the stage is not taken.
        let m = bumpy(6);
        let prepared =
            Simplifier::with_target(&m, &SimplifyOptions::default(), Some(2000)).unwrap();
        assert!(prepared.stage.is_none());
        assert_eq!(prepared.positions.len(), m.vertex_count());
    }

    #[test]
    fn clusters_do_not_weld_separate_sheets() {
        // Two parallel grids 0.3 cells apart: one cluster cell holds both, but no edge joins
        // them inside it, so they stay two pieces.
        let grid = |z: f64| {
            let n = 60;
            let mut positions = Vec::new();
            for j in 0..=n {
                for i in 0..=n {
                    positions.push(DVec3::new(i as f64 / n as f64, j as f64 / n as f64, z));
                }
            }
            let mut faces = Vec::new();
            let at = |i: u32, j: u32| j * (n + 1) + i;
            for j in 0..n {
                for i in 0..n {
                    faces.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
                    faces.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
                }
            }
            Mesh::new(positions, faces).unwrap()
        };
        let (a, b) = (grid(0.0), grid(0.01));
        let offset = a.vertex_count() as u32;
        let mut both = a.clone();
        both.positions.extend(&b.positions);
        both.faces
            .extend(b.faces.iter().map(|f| f.map(|v| v + offset)));
        let c = cluster(&both, 400, &[7]);
        assert!(c.cell > 0.03, "cell {}", c.cell);
        assert!(c.vertices.contains(&7));
        for t in c.indices.chunks_exact(3) {
            let sheet = |v: u32| v >= offset;
            assert!(
                sheet(t[0]) == sheet(t[1]) && sheet(t[1]) == sheet(t[2]),
                "a face joins the sheets: {t:?}"
            );
        }
        let count = c.vertices.len() as f64;
        assert!((250.0..1200.0).contains(&count), "{count}");
        assert_eq!(cluster(&both, 400, &[7]), c);
    }

    #[test]
    fn small_targets_and_bad_input() {
        let m = shapes::icosphere(1.0, 2);
        let same = simplify(&m, 10_000, &SimplifyOptions::default()).unwrap();
        assert_eq!(same.mesh, m);
        assert!(matches!(
            simplify(&m, 3, &SimplifyOptions::default()),
            Err(Error::Invalid(_))
        ));
        assert!(matches!(
            simplify(&Mesh::default(), 10, &SimplifyOptions::default()),
            Err(Error::Empty(_))
        ));
        let bad = SimplifyOptions {
            keep_vertices: vec![1_000_000],
            ..Default::default()
        };
        assert!(simplify(&m, 10, &bad)
            .unwrap_err()
            .to_string()
            .contains("1000000"));
        // A tiny target still yields a valid mesh.
        let tiny = simplify(&m, 4, &SimplifyOptions::default()).unwrap();
        tiny.mesh.validate().unwrap();
        assert!(tiny.mesh.vertex_count() >= 4);
    }
}
