//! Validation and repair of scanned or exported meshes, with a report of what each step
//! changed.
//!
//! Steps, in order (each can be switched off in [`RepairOptions`]):
//! 1. **validate** – non-finite coordinates and out-of-range indices are errors;
//! 2. **merge** coincident vertices: clusters of vertices linked by pairs closer than
//!    `merge_tolerance ×` the median edge length become their lowest-index vertex (a robust
//!    scale: a stray vertex kilometres away blows up the bounding box, not the median edge),
//!    then **spikes** moved back to the median of their neighbours (see [`outliers`]);
//! 3. **degenerate faces** dropped: repeated corners (often created by step 2) and zero area
//!    (twice the area below `1e-12 ×` the squared longest edge, i.e. collinear corners);
//! 4. **duplicate faces** dropped (same three vertices in any order or orientation);
//! 5. **non-manifold** edges and vertices made manifold by splitting vertices: around each
//!    vertex, faces are grouped into fans linked across edges with exactly two faces, and
//!    every fan but the first gets its own copy of the vertex;
//! 6. **orientation** made consistent by breadth-first propagation across manifold edges, then
//!    each patch turned outwards when its enclosed volume is negative (closed patches, or
//!    open ones whose volume is at least 1 % of a sphere of the same area, such as a scan with
//!    holes);
//! 7. **small components** (by area, relative to the whole surface) and **far debris**
//!    (small components far from the largest, [`outliers::is_far`]) removed; the largest is
//!    always kept;
//! 8. **unreferenced vertices** removed (isolated input vertices are counted apart).
//!
//! The outliers (isolated vertices, spikes, debris) are summed up in
//! [`RepairReport::outliers`].
//!
//! The report also counts the boundary loops (holes) left, with their lengths. Holes are not
//! filled. [`RepairReport::vertex_map`] maps every output vertex to an input vertex.
//!
//! Split copies of a non-manifold vertex sit at the same position, so repairing a repaired
//! mesh merges them again in step 2 and splits them again in step 5: the mesh comes out the
//! same, though the report lists both steps.
//!
//! ```
//! use bodymark_mesh::{repair::{repair, RepairOptions}, shapes};
//! let mut m = shapes::icosphere(1.0, 2);
//! m.faces[0].swap(1, 2); // one flipped face
//! let (fixed, report) = repair(m, &RepairOptions::default()).unwrap();
//! assert_eq!(report.faces_flipped, 1);
//! assert!(fixed.closed_volume().unwrap() > 0.0);
//! ```

use crate::hash::{FxHashMap, FxHashSet};
use crate::topology::Topology;
use crate::{DVec3, Error, Mesh, Result};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

pub mod outliers;
pub use outliers::{OutlierOptions, OutlierReport};

/// Which repairs to run, and their thresholds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RepairOptions {
    /// Merge vertices closer than this fraction of the median edge length
    /// ([`outliers::median_edge_length`]; default `1e-4`; `0` merges only identical
    /// positions; negative disables merging).
    pub merge_tolerance: f64,
    /// Move spike vertices back to the median of their neighbours (default `true`).
    pub relocate_spikes: bool,
    /// Remove components far from the largest one (debris; default `true`).
    pub remove_far_components: bool,
    /// Thresholds for spikes and far debris.
    pub outliers: OutlierOptions,
    /// Drop faces with repeated corners or zero area (default `true`).
    pub remove_degenerate: bool,
    /// Drop duplicate faces (default `true`).
    pub remove_duplicate_faces: bool,
    /// Split non-manifold edges and vertices (default `true`).
    pub split_non_manifold: bool,
    /// Make face orientation consistent (default `true`).
    pub orient: bool,
    /// After orienting, turn patches with a negative enclosed volume outwards (default `true`).
    pub orient_outward: bool,
    /// Remove components whose area is below this fraction of the total area (default
    /// `0.01`; `0` keeps all). The largest component is always kept.
    pub min_component_area: f64,
    /// Keep only the largest component (default `false`).
    pub keep_largest_only: bool,
    /// Remove vertices no face uses (default `true`).
    pub remove_unreferenced: bool,
}

impl Default for RepairOptions {
    fn default() -> Self {
        RepairOptions {
            merge_tolerance: 1e-4,
            relocate_spikes: true,
            remove_far_components: true,
            outliers: OutlierOptions::default(),
            remove_degenerate: true,
            remove_duplicate_faces: true,
            split_non_manifold: true,
            orient: true,
            orient_outward: true,
            min_component_area: 0.01,
            keep_largest_only: false,
            remove_unreferenced: true,
        }
    }
}

/// What [`repair`] found and changed, step by step.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RepairReport {
    /// Vertices of the input.
    pub input_vertices: usize,
    /// Faces of the input.
    pub input_faces: usize,
    /// Median edge length of the input (mesh units): the scale of the merge distance.
    #[serde(default)]
    pub median_edge_length: f64,
    /// Absolute merge distance used (mesh units).
    pub merge_distance: f64,
    /// Step 2: vertices merged into another (coincident) vertex.
    pub vertices_merged: usize,
    /// Step 3: faces dropped because two corners were the same vertex.
    pub degenerate_faces_removed: usize,
    /// Step 3: faces dropped because their corners were collinear.
    pub zero_area_faces_removed: usize,
    /// Step 4: duplicate faces dropped.
    pub duplicate_faces_removed: usize,
    /// Step 5: non-manifold edges found (more than two faces).
    pub non_manifold_edges: usize,
    /// Step 5: non-manifold (pinch) vertices found.
    pub non_manifold_vertices: usize,
    /// Step 5: vertex copies added by splitting.
    pub vertices_split: usize,
    /// Step 6: faces whose orientation was reversed (net, relative to the input).
    pub faces_flipped: usize,
    /// Step 6: patches turned outwards as a whole.
    pub patches_turned_outward: usize,
    /// Step 6: edges left inconsistent because a patch is not orientable (Möbius-like).
    pub orientation_conflicts: usize,
    /// Step 7: components before removal.
    pub components_found: usize,
    /// Step 7: components removed.
    pub components_removed: usize,
    /// Step 7: areas of the removed components (mesh units²), largest first.
    pub removed_component_areas: Vec<f64>,
    /// Step 7: faces removed with them.
    pub faces_removed_with_components: usize,
    /// Step 8: unreferenced vertices removed (isolated input vertices and those left over by
    /// the merge and the component removal).
    pub unreferenced_vertices_removed: usize,
    /// Isolated vertices, spikes and debris (steps 2, 7 and 8).
    #[serde(default)]
    pub outliers: OutlierReport,
    /// Vertices of the output.
    pub output_vertices: usize,
    /// Faces of the output.
    pub output_faces: usize,
    /// Components of the output.
    pub output_components: usize,
    /// Boundary loops (holes) of the output.
    pub boundary_loops: usize,
    /// Their lengths, longest first (mesh units).
    pub boundary_loop_lengths: Vec<f64>,
    /// Whether the output is closed (every edge has two faces).
    pub closed: bool,
    /// For each output vertex, an input vertex at the same position (merged vertices map to
    /// the one that was kept, split copies to the vertex they were split from). `#V_out`.
    #[serde(skip)]
    pub vertex_map: Vec<u32>,
    /// For each output face, the input face it came from. `#F_out`.
    #[serde(skip)]
    pub face_map: Vec<u32>,
}

impl RepairReport {
    /// Whether any step changed the mesh.
    pub fn changed(&self) -> bool {
        self.vertices_merged
            + self.outliers.spike_vertices
            + self.degenerate_faces_removed
            + self.zero_area_faces_removed
            + self.duplicate_faces_removed
            + self.vertices_split
            + self.faces_flipped
            + self.faces_removed_with_components
            + self.unreferenced_vertices_removed
            > 0
    }

    /// One human-readable line per step that changed something (empty when nothing did).
    pub fn lines(&self) -> Vec<String> {
        let mut out = Vec::new();
        let mut say = |n: usize, text: String| {
            if n > 0 {
                out.push(text);
            }
        };
        say(
            self.vertices_merged,
            format!(
                "merged {} coincident vertices (within {:.3e}, 1e-4 of the median edge {:.3e})",
                self.vertices_merged, self.merge_distance, self.median_edge_length
            ),
        );
        let o = &self.outliers;
        say(
            o.spike_vertices,
            format!(
                "moved {} spike vertices back to the median of their neighbours (the farthest \
                 stood {:.4} from them)",
                o.spike_vertices, o.spike_max_offset
            ),
        );
        say(
            self.degenerate_faces_removed,
            format!(
                "removed {} faces with repeated corners",
                self.degenerate_faces_removed
            ),
        );
        say(
            self.zero_area_faces_removed,
            format!("removed {} zero-area faces", self.zero_area_faces_removed),
        );
        say(
            self.duplicate_faces_removed,
            format!("removed {} duplicate faces", self.duplicate_faces_removed),
        );
        say(
            self.vertices_split,
            format!(
                "split {} non-manifold edges and {} non-manifold vertices ({} vertex copies)",
                self.non_manifold_edges, self.non_manifold_vertices, self.vertices_split
            ),
        );
        say(
            self.faces_flipped,
            format!(
                "flipped {} faces for a consistent outward orientation",
                self.faces_flipped
            ),
        );
        say(
            self.orientation_conflicts,
            format!(
                "{} edges stay inconsistently oriented (non-orientable surface)",
                self.orientation_conflicts
            ),
        );
        say(
            self.components_removed,
            format!(
                "removed {} of {} components as debris ({} small, {} far from the body; {} \
                 vertices, {} faces, {:.3}% of the area)",
                self.components_removed,
                self.components_found,
                self.components_removed - o.far_components,
                o.far_components,
                o.debris_vertices,
                self.faces_removed_with_components,
                100.0 * o.debris_area_fraction
            ),
        );
        say(
            o.isolated_vertices,
            format!(
                "removed {} isolated vertices (used by no face of the input)",
                o.isolated_vertices
            ),
        );
        let left_over = self
            .unreferenced_vertices_removed
            .saturating_sub(o.isolated_vertices);
        say(
            left_over,
            format!(
                "removed {left_over} vertices left on no face by the merge and the component \
                 removal"
            ),
        );
        out
    }
}

/// Defects of a mesh, counted without changing it (what [`repair`] would find).
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Defects {
    /// Faces with a repeated corner.
    pub degenerate_faces: usize,
    /// Faces with distinct but collinear corners (twice the area below `1e-12 ×` the squared
    /// longest edge).
    pub zero_area_faces: usize,
    /// Faces with the same three vertices as an earlier face (any order or orientation).
    pub duplicate_faces: usize,
    /// Vertices at exactly the same position as an earlier vertex.
    pub coincident_vertices: usize,
    /// Vertices used by no face.
    pub isolated_vertices: usize,
    /// Edges with more than two faces.
    pub non_manifold_edges: usize,
    /// Pinch (bow-tie) vertices.
    pub non_manifold_vertices: usize,
    /// Edges whose two faces disagree on orientation.
    pub inconsistent_edges: usize,
}

impl Defects {
    /// Whether there is no defect at all.
    pub fn is_clean(&self) -> bool {
        *self == Defects::default()
    }
}

/// `true` when the corners of a triangle are collinear (see [`Defects::zero_area_faces`]).
#[inline]
fn is_zero_area(a: DVec3, b: DVec3, c: DVec3) -> bool {
    let longest = (b - a)
        .length_squared()
        .max((c - b).length_squared())
        .max((a - c).length_squared());
    (b - a).cross(c - a).length() <= 1e-12 * longest
}

/// Count the defects of `mesh`; `topology` must be `Topology::new(mesh)`.
pub fn find_defects(mesh: &Mesh, topology: &Topology) -> Defects {
    let mut d = Defects {
        isolated_vertices: topology.isolated_vertex_count(),
        non_manifold_edges: topology.non_manifold_edges().len(),
        non_manifold_vertices: topology.non_manifold_vertices().len(),
        inconsistent_edges: topology.inconsistent_edges().len(),
        ..Default::default()
    };
    let mut seen = FxHashSet::with_capacity_and_hasher(mesh.face_count(), Default::default());
    for (f, tri) in mesh.faces.iter().enumerate() {
        let [a, b, c] = *tri;
        if a == b || b == c || a == c {
            d.degenerate_faces += 1;
            continue;
        }
        let [p, q, r] = mesh.triangle(f);
        if is_zero_area(p, q, r) {
            d.zero_area_faces += 1;
        }
        let mut k = *tri;
        k.sort_unstable();
        if !seen.insert(k) {
            d.duplicate_faces += 1;
        }
    }
    let mut positions =
        FxHashSet::with_capacity_and_hasher(mesh.vertex_count(), Default::default());
    d.coincident_vertices = mesh
        .positions
        .iter()
        .filter(|p| !positions.insert([p.x + 0.0, p.y + 0.0, p.z + 0.0].map(f64::to_bits)))
        .count();
    d
}

/// Working state: the mesh plus maps back to the input.
struct Work {
    mesh: Mesh,
    vertex_map: Vec<u32>,
    face_map: Vec<u32>,
    /// Per face: reversed relative to the input.
    flipped: Vec<bool>,
}

impl Work {
    fn keep_faces(&mut self, keep: impl Fn(usize) -> bool) -> usize {
        let before = self.mesh.faces.len();
        let mut k = 0;
        for f in 0..before {
            if keep(f) {
                self.mesh.faces[k] = self.mesh.faces[f];
                self.face_map[k] = self.face_map[f];
                self.flipped[k] = self.flipped[f];
                k += 1;
            }
        }
        self.mesh.faces.truncate(k);
        self.face_map.truncate(k);
        self.flipped.truncate(k);
        before - k
    }

    /// Append a copy of vertex `v` (position and attributes); returns its index.
    fn copy_vertex(&mut self, v: usize) -> u32 {
        let m = &mut self.mesh;
        m.positions.push(m.positions[v]);
        if let Some(n) = &mut m.normals {
            n.push(n[v]);
        }
        if let Some(c) = &mut m.colors {
            c.push(c[v]);
        }
        if let Some(l) = &mut m.labels {
            l.push(l[v]);
        }
        self.vertex_map.push(self.vertex_map[v]);
        (m.positions.len() - 1) as u32
    }
}

/// Repair `mesh` (see the [module docs](self) for the steps).
///
/// # Errors
/// [`Error::NonFinite`], [`Error::IndexOutOfRange`] or [`Error::AttributeLength`] for an
/// invalid mesh; [`Error::Empty`] when no face is left (for example when every face was
/// degenerate).
pub fn repair(mesh: Mesh, options: &RepairOptions) -> Result<(Mesh, RepairReport)> {
    mesh.validate()?;
    let mut report = RepairReport {
        input_vertices: mesh.vertex_count(),
        input_faces: mesh.face_count(),
        ..Default::default()
    };
    let nv = mesh.vertex_count();
    let nf = mesh.face_count();
    {
        let mut used = vec![false; nv];
        for f in &mesh.faces {
            for &v in f {
                used[v as usize] = true;
            }
        }
        report.outliers.isolated_vertices = used.iter().filter(|&&u| !u).count();
    }
    let mut w = Work {
        mesh,
        vertex_map: (0..nv as u32).collect(),
        face_map: (0..nf as u32).collect(),
        flipped: vec![false; nf],
    };
    report.median_edge_length = outliers::median_edge_length(&w.mesh).unwrap_or(0.0);
    if options.merge_tolerance >= 0.0 && nv > 0 {
        report.merge_distance = options.merge_tolerance * report.median_edge_length;
        report.vertices_merged = merge_vertices(&mut w, report.merge_distance);
    }
    if options.relocate_spikes {
        let (n, largest) = outliers::relocate_spikes(&mut w.mesh, &options.outliers);
        report.outliers.spike_vertices = n;
        report.outliers.spike_max_offset = largest;
    }
    if options.remove_degenerate {
        let m = &w.mesh;
        let repeated = |f: usize| {
            let [a, b, c] = m.faces[f];
            a == b || b == c || a == c
        };
        let zero = |f: usize| {
            let [a, b, c] = m.triangle(f);
            is_zero_area(a, b, c)
        };
        let flags: Vec<u8> = (0..m.faces.len())
            .map(|f| {
                if repeated(f) {
                    1
                } else if zero(f) {
                    2
                } else {
                    0
                }
            })
            .collect();
        report.degenerate_faces_removed = flags.iter().filter(|&&x| x == 1).count();
        report.zero_area_faces_removed = flags.iter().filter(|&&x| x == 2).count();
        w.keep_faces(|f| flags[f] == 0);
    }
    if options.remove_duplicate_faces {
        let mut seen = FxHashSet::with_capacity_and_hasher(w.mesh.faces.len(), Default::default());
        let keep: Vec<bool> = w
            .mesh
            .faces
            .iter()
            .map(|f| {
                let mut k = *f;
                k.sort_unstable();
                seen.insert(k)
            })
            .collect();
        report.duplicate_faces_removed = w.keep_faces(|f| keep[f]);
    }
    // One topology serves the split check, the orientation and the component step; it is
    // rebuilt only when splitting changed the connectivity (flips keep the components).
    let clock = std::time::Instant::now();
    let mut topo = Topology::new(&w.mesh);
    if options.split_non_manifold {
        report.non_manifold_edges = topo.non_manifold_edges().len();
        report.non_manifold_vertices = topo.non_manifold_vertices().len();
        if !topo.is_manifold() {
            report.vertices_split = split_fans(&mut w, &topo);
            topo = Topology::new(&w.mesh);
        }
    }
    log::debug!(
        "repair: non-manifold split in {:.3} s",
        clock.elapsed().as_secs_f64()
    );
    let clock = std::time::Instant::now();
    if options.orient {
        let (conflicts, turned) = orient(&mut w, &topo, options.orient_outward);
        report.orientation_conflicts = conflicts;
        report.patches_turned_outward = turned;
    }
    log::debug!(
        "repair: orientation in {:.3} s",
        clock.elapsed().as_secs_f64()
    );
    report.faces_flipped = w.flipped.iter().filter(|&&f| f).count();
    if w.mesh.faces.is_empty() {
        return Err(Error::Empty(
            "no faces are left after removing degenerate and duplicate faces".into(),
        ));
    }
    {
        let t = &topo;
        let comps = t.components();
        report.components_found = comps.len();
        let total: f64 = comps.iter().map(|c| c.area).sum();
        let mut remove = vec![false; comps.len()];
        let mut far = vec![false; comps.len()];
        for (i, c) in comps.iter().enumerate().skip(1) {
            remove[i] = options.keep_largest_only || c.area < options.min_component_area * total;
        }
        if options.remove_far_components && comps.len() > 1 {
            far = far_components(&w.mesh, t, &options.outliers, total);
            for (r, f) in remove.iter_mut().zip(&far).skip(1) {
                *r |= *f;
            }
        }
        if remove.iter().any(|&r| r) {
            let mut removed_area = 0.0;
            for (i, c) in comps.iter().enumerate() {
                if remove[i] {
                    report.components_removed += 1;
                    report.removed_component_areas.push(c.area);
                    report.outliers.debris_components += 1;
                    report.outliers.debris_vertices += c.vertex_count;
                    // Far pieces that the area rule would have removed anyway count as small.
                    let small =
                        options.keep_largest_only || c.area < options.min_component_area * total;
                    if far[i] && !small {
                        report.outliers.far_components += 1;
                    }
                    removed_area += c.area;
                }
            }
            if total > 0.0 {
                report.outliers.debris_area_fraction = removed_area / total;
            }
            let fc = t.face_component();
            report.faces_removed_with_components = w.keep_faces(|f| !remove[fc[f] as usize]);
        }
    }
    drop(topo);
    if options.remove_unreferenced {
        report.unreferenced_vertices_removed = compact_vertices(&mut w);
    }
    let t = Topology::new(&w.mesh);
    let s = t.summary();
    report.output_vertices = w.mesh.vertex_count();
    report.output_faces = w.mesh.face_count();
    report.output_components = s.components;
    report.boundary_loops = s.boundary_loops;
    report.boundary_loop_lengths = s.boundary_loop_lengths;
    report.closed = s.closed;
    report.vertex_map = w.vertex_map;
    report.face_map = w.face_map;
    w.mesh.validate()?;
    Ok((w.mesh, report))
}

/// Which components (the largest first, as [`Topology::components`] orders them) are far
/// debris: smaller than `far_max_area` of `total` and far from the largest component's
/// robust box ([`outliers::is_far`]). The largest is never far.
fn far_components(mesh: &Mesh, t: &Topology, o: &OutlierOptions, total: f64) -> Vec<bool> {
    let comps = t.components();
    let fc = t.face_component();
    let mut in_main = vec![false; mesh.vertex_count()];
    let mut boxes: Vec<Option<crate::Aabb>> = vec![None; comps.len()];
    for (f, tri) in mesh.faces.iter().enumerate() {
        let c = fc[f] as usize;
        for &v in tri {
            let p = mesh.positions[v as usize];
            if c == 0 {
                in_main[v as usize] = true;
            }
            let b = boxes[c].get_or_insert(crate::Aabb { min: p, max: p });
            b.min = b.min.min(p);
            b.max = b.max.max(p);
        }
    }
    let Some(main) = outliers::robust_box(mesh, |v| in_main[v]) else {
        return vec![false; comps.len()];
    };
    comps
        .iter()
        .zip(&boxes)
        .enumerate()
        .map(|(i, (c, b))| {
            i > 0
                && c.area < o.far_max_area * total
                && b.as_ref().is_some_and(|b| outliers::is_far(b, &main, o))
        })
        .collect()
}

/// Merge vertices closer than `dist` (clusters of vertices linked by such pairs; each
/// cluster keeps its lowest-index vertex). Identical positions are merged first through a
/// hash of their bits; the remaining distinct positions are sorted into grid cells of size
/// `dist` and compared with the 27 neighbouring cells by a sweep (no worst case on flat or
/// axis-aligned meshes, unlike a sweep along one axis). `dist == 0` merges identical positions
/// only. Returns the number of vertices merged away.
fn merge_vertices(w: &mut Work, dist: f64) -> usize {
    let m = &mut w.mesh;
    let n = m.positions.len();
    let p = &m.positions;
    let mut uf = crate::topology::UnionFind::new(n);
    let mut any = false;
    // 1. Exact duplicates (-0.0 == 0.0): each joins the first vertex with its bits.
    let mut first: FxHashMap<[u64; 3], u32> =
        FxHashMap::with_capacity_and_hasher(n, Default::default());
    let mut distinct: Vec<u32> = Vec::with_capacity(n);
    for (v, q) in p.iter().enumerate() {
        let key = [q.x + 0.0, q.y + 0.0, q.z + 0.0].map(f64::to_bits);
        match first.entry(key) {
            std::collections::hash_map::Entry::Occupied(e) => {
                uf.union(*e.get(), v as u32);
                any = true;
            }
            std::collections::hash_map::Entry::Vacant(e) => {
                e.insert(v as u32);
                distinct.push(v as u32);
            }
        }
    }
    drop(first);
    // 2. Distinct positions within `dist`: grid cells of size `dist`. The distinct vertices
    //    are sorted by cell (x, y, z, then index); a partner of a vertex lies in one of the 27
    //    neighbouring cells, and each pair is found once from the vertex whose cell column
    //    (x, y) comes first: its own column (cells z .. z+1, later vertices) and the columns
    //    (x, y+1), (x+1, y-1), (x+1, y), (x+1, y+1) (cells z-1 .. z+1). In sorted order the
    //    start of each of those ranges only moves forward, so five pointers sweep the list
    //    once: O(V log V) for the sort plus the pairs checked, memory accessed in order.
    if dist > 0.0 && dist.is_finite() && distinct.len() > 1 {
        let inv = 1.0 / dist;
        // `as i64` saturates, so absurd ratios only crowd a cell, never wrap.
        let cell = |q: DVec3| {
            let c = (q * inv).floor();
            [c.x as i64, c.y as i64, c.z as i64]
        };
        let mut keyed: Vec<([i64; 3], u32)> =
            distinct.iter().map(|&v| (cell(p[v as usize]), v)).collect();
        keyed.sort_unstable();
        let d2 = dist * dist;
        const COLUMNS: [(i64, i64); 5] = [(0, 0), (0, 1), (1, -1), (1, 0), (1, 1)];
        let mut ptr = [0usize; 5];
        for i in 0..keyed.len() {
            let ([cx, cy, cz], v) = keyed[i];
            let q = p[v as usize];
            for (slot, &(dx, dy)) in COLUMNS.iter().enumerate() {
                let col = [cx.saturating_add(dx), cy.saturating_add(dy)];
                let (from, to) = if slot == 0 {
                    ([cx, cy, cz], [cx, cy, cz.saturating_add(1)])
                } else {
                    (
                        [col[0], col[1], cz.saturating_sub(1)],
                        [col[0], col[1], cz.saturating_add(1)],
                    )
                };
                let mut j = if slot == 0 { i + 1 } else { ptr[slot] };
                while j < keyed.len() && keyed[j].0 < from {
                    j += 1;
                }
                if slot != 0 {
                    ptr[slot] = j;
                }
                while j < keyed.len() && keyed[j].0 <= to {
                    let u = keyed[j].1;
                    if p[u as usize].distance_squared(q) <= d2 {
                        uf.union(u, v);
                        any = true;
                    }
                    j += 1;
                }
            }
        }
    }
    if !any {
        return 0;
    }
    // The union-find keeps the smaller index as root: the lowest index of each cluster.
    let target: Vec<u32> = (0..n as u32).map(|v| uf.find(v)).collect();
    let merged = target
        .iter()
        .enumerate()
        .filter(|(v, &t)| t as usize != *v)
        .count();
    for f in &mut m.faces {
        for v in f.iter_mut() {
            *v = target[*v as usize];
        }
    }
    merged
}

/// Give every fan but the first of each vertex its own vertex copy. Returns copies added.
fn split_fans(w: &mut Work, t: &Topology) -> usize {
    let nv = w.mesh.vertex_count();
    let mut added = 0;
    let (mut fan, mut scratch) = (Vec::new(), Vec::new());
    let mut copies: Vec<u32> = Vec::new();
    for v in 0..nv {
        if t.vertex_faces(v).len() < 2 {
            continue;
        }
        let n = t.fans_into(&w.mesh, v, &mut fan, &mut scratch);
        if n < 2 {
            continue;
        }
        // Fan 0 keeps `v`; fans 1.. get copies.
        copies.clear();
        copies.push(v as u32);
        for _ in 1..n {
            copies.push(w.copy_vertex(v));
            added += 1;
        }
        for (&f, &id) in t.vertex_faces(v).iter().zip(&fan) {
            if id == 0 {
                continue;
            }
            for slot in w.mesh.faces[f as usize].iter_mut() {
                if *slot as usize == v {
                    *slot = copies[id as usize];
                }
            }
        }
    }
    added
}

/// Consistent orientation by BFS over manifold edges, then outward per patch. Returns
/// (conflicting edges, patches turned outward).
fn orient(w: &mut Work, t: &Topology, outward: bool) -> (usize, usize) {
    let nf = w.mesh.faces.len();
    let mut visited = vec![false; nf];
    let mut conflicts = 0;
    let mut turned = 0;
    let mut queue = VecDeque::new();
    // Does face f traverse a → b?
    let forward = |faces: &[[u32; 3]], f: usize, a: u32, b: u32| {
        let t = faces[f];
        (0..3).any(|k| t[k] == a && t[(k + 1) % 3] == b)
    };
    let mut patch: Vec<usize> = Vec::new();
    for seed in 0..nf {
        if visited[seed] {
            continue;
        }
        visited[seed] = true;
        queue.push_back(seed);
        patch.clear();
        while let Some(f) = queue.pop_front() {
            patch.push(f);
            for side in 0..3 {
                let e = t.face_edges()[f][side] as usize;
                let ef = t.edge_faces(e);
                if ef.len() != 2 {
                    continue;
                }
                let g = if ef[0] as usize == f { ef[1] } else { ef[0] } as usize;
                let [a, b] = t.edges()[e];
                let same = forward(&w.mesh.faces, f, a, b) == forward(&w.mesh.faces, g, a, b);
                if !visited[g] {
                    visited[g] = true;
                    if same {
                        w.mesh.faces[g].swap(1, 2);
                        w.flipped[g] = !w.flipped[g];
                    }
                    queue.push_back(g);
                } else if same && g > f {
                    conflicts += 1;
                }
            }
        }
        if outward {
            // Signed volume about the patch centroid, compared with a sphere of equal area.
            let m = &w.mesh;
            let (mut area, mut c) = (0.0, DVec3::ZERO);
            for &f in &patch {
                let a = m.face_area(f);
                let [p, q, r] = m.triangle(f);
                area += a;
                c += (p + q + r) * (a / 3.0);
            }
            if area <= 0.0 {
                continue;
            }
            c /= area;
            let vol: f64 = patch
                .iter()
                .map(|&f| {
                    let [p, q, r] = m.triangle(f);
                    (p - c).cross(q - c).dot(r - c) / 6.0
                })
                .sum();
            let closed = patch
                .iter()
                .all(|&f| (0..3).all(|s| t.edge_faces(t.face_edges()[f][s] as usize).len() == 2));
            let sphere = area.powf(1.5) / (6.0 * std::f64::consts::PI.sqrt());
            if vol < 0.0 && (closed || -vol >= 0.01 * sphere) {
                turned += 1;
                for &f in &patch {
                    w.mesh.faces[f].swap(1, 2);
                    w.flipped[f] = !w.flipped[f];
                }
            }
        }
    }
    (conflicts, turned)
}

/// Drop vertices no face uses; returns how many.
fn compact_vertices(w: &mut Work) -> usize {
    let n = w.mesh.vertex_count();
    let mut used = vec![false; n];
    for f in &w.mesh.faces {
        for &v in f {
            used[v as usize] = true;
        }
    }
    let removed = used.iter().filter(|&&u| !u).count();
    if removed == 0 {
        return 0;
    }
    let mut new_of_old = vec![u32::MAX; n];
    let mut k = 0u32;
    for v in 0..n {
        if used[v] {
            new_of_old[v] = k;
            k += 1;
        }
    }
    fn keep<T: Copy>(xs: &mut Vec<T>, used: &[bool]) {
        let mut k = 0;
        for v in 0..xs.len() {
            if used[v] {
                xs[k] = xs[v];
                k += 1;
            }
        }
        xs.truncate(k);
    }
    let m = &mut w.mesh;
    keep(&mut m.positions, &used);
    if let Some(x) = &mut m.normals {
        keep(x, &used);
    }
    if let Some(x) = &mut m.colors {
        keep(x, &used);
    }
    if let Some(x) = &mut m.labels {
        keep(x, &used);
    }
    keep(&mut w.vertex_map, &used);
    for f in &mut m.faces {
        for v in f.iter_mut() {
            *v = new_of_old[*v as usize];
        }
    }
    removed
}

#[cfg(test)]
mod tests;
