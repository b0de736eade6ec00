//! Outliers of a scan — isolated vertices, spikes and far-away debris — found with robust
//! statistics (medians and median absolute deviations), so that one wild vertex cannot hide
//! itself by inflating the scale it is compared with (a bounding box or a mean would).
//!
//! * **Spikes** ([`find_spikes`]): a vertex `v` whose distance `d(v)` from the coordinate-wise
//!   median of its neighbours is more than [`OutlierOptions::spike_ratio`] times the median
//!   length `s(v)` of the edges between those neighbours (the link of `v`), and above the
//!   median of `d` over the mesh by more than [`OutlierOptions::spike_mads`] scaled MADs (the
//!   Hampel identifier; Hampel, *JASA* 69 (1974); Leys et al., *J. Exp. Soc. Psychol.* 49
//!   (2013)). A vertex in the middle of a fan of long edges (a flat cap) sits at the median of
//!   its ring and is not a spike; a vertex pulled metres out of the surface is.
//! * **Debris**: components other than the largest that are tiny in area (handled by
//!   [`super::RepairOptions::min_component_area`]) or far from the main component
//!   ([`is_far`]: their bounding box stays more than [`OutlierOptions::far_fraction`] of the
//!   main component's robust size away from its robust box, [`robust_box`]).
//!
//! Spikes are *relocated* to the median of their neighbours rather than removed: the vertex
//! and face counts, the connectivity and the closedness of the surface are kept (removing
//! them would cut a hole that every later step would have to explain), and the relocated
//! vertex lies on the surface its neighbours span, which is where the scanner would have put
//! it without the glitch.

use crate::{Aabb, DVec3, Mesh};
use serde::{Deserialize, Serialize};

/// Thresholds of the outlier steps of [`super::repair`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct OutlierOptions {
    /// A spike stands farther from the median of its neighbours than this multiple of the
    /// median length of the edges between them (default `20`).
    pub spike_ratio: f64,
    /// … and farther than the median of that distance over the mesh plus this many scaled
    /// median absolute deviations (`1.4826 × MAD`, default `20`).
    pub spike_mads: f64,
    /// A component is far debris when the gap between its bounding box and the main
    /// component's robust box exceeds this fraction of the main component's robust size
    /// (its largest extent; default `0.25`).
    pub far_fraction: f64,
    /// Far components of at least this fraction of the total area are kept (a second body is
    /// not debris; default `0.1`).
    pub far_max_area: f64,
}

impl Default for OutlierOptions {
    fn default() -> Self {
        OutlierOptions {
            spike_ratio: 20.0,
            spike_mads: 20.0,
            far_fraction: 0.25,
            far_max_area: 0.1,
        }
    }
}

/// What the outlier steps of [`super::repair`] found and changed.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct OutlierReport {
    /// Input vertices used by no face (removed with the unreferenced vertices).
    pub isolated_vertices: usize,
    /// Spike vertices moved back to the median of their neighbours.
    pub spike_vertices: usize,
    /// The largest distance a spike vertex was moved (mesh units; 0 without spikes).
    pub spike_max_offset: f64,
    /// Components removed as debris (tiny in area or far from the main component).
    pub debris_components: usize,
    /// Of those, the ones removed because they were far from the main component.
    pub far_components: usize,
    /// Vertices of the removed debris components.
    pub debris_vertices: usize,
    /// Area of the removed debris as a fraction of the total area (after merging and moving
    /// the spikes back).
    pub debris_area_fraction: f64,
}

impl OutlierReport {
    /// Whether no outlier was found.
    pub fn is_empty(&self) -> bool {
        self.isolated_vertices + self.spike_vertices + self.debris_components == 0
    }

    /// One line for users, e.g. `1 spike vertex (3.0 from its neighbours) moved back onto
    /// the surface, 2 debris pieces (40 vertices, 0.10% of the area) removed`; `None` when
    /// nothing was found.
    pub fn summary(&self) -> Option<String> {
        let plural = |n: usize, one: &str, many: &str| {
            if n == 1 {
                format!("{n} {one}")
            } else {
                format!("{n} {many}")
            }
        };
        let mut parts = Vec::new();
        if self.spike_vertices > 0 {
            parts.push(format!(
                "{} (up to {:.4} from its neighbours) moved back onto the surface",
                plural(self.spike_vertices, "spike vertex", "spike vertices"),
                self.spike_max_offset
            ));
        }
        if self.debris_components > 0 {
            let far = if self.far_components > 0 {
                format!(", {} far from the body", self.far_components)
            } else {
                String::new()
            };
            parts.push(format!(
                "{} ({}, {:.2}% of the area{far}) removed",
                plural(self.debris_components, "debris piece", "debris pieces"),
                plural(self.debris_vertices, "vertex", "vertices"),
                100.0 * self.debris_area_fraction
            ));
        }
        if self.isolated_vertices > 0 {
            parts.push(format!(
                "{} (on no face) removed",
                plural(
                    self.isolated_vertices,
                    "isolated vertex",
                    "isolated vertices"
                )
            ));
        }
        (!parts.is_empty()).then(|| parts.join(", "))
    }
}

/// The median of `xs` (reordered in place); `None` when empty.
pub(crate) fn median(xs: &mut [f64]) -> Option<f64> {
    if xs.is_empty() {
        return None;
    }
    let k = xs.len() / 2;
    let (_, m, _) = xs.select_nth_unstable_by(k, f64::total_cmp);
    Some(*m)
}

/// The median length of the distinct edges of `mesh`'s faces that are longer than zero: a
/// scale that a few stray vertices cannot move (unlike the bounding box or the mean edge
/// length); `None` without such edges.
pub fn median_edge_length(mesh: &Mesh) -> Option<f64> {
    let p = &mesh.positions;
    let mut lengths: Vec<f64> = Vec::with_capacity(mesh.faces.len() * 3 / 2 + 1);
    for &[a, b, c] in &mesh.faces {
        // Each interior edge appears in two faces, once in each direction: keep it once.
        for (u, v) in [(a, b), (b, c), (c, a)] {
            if u < v {
                let l = p[u as usize].distance(p[v as usize]);
                if l > 0.0 && l.is_finite() {
                    lengths.push(l);
                }
            }
        }
    }
    if lengths.is_empty() {
        // A mesh whose faces all run the other way round (or a soup of one face).
        for &[a, b, c] in &mesh.faces {
            for (u, v) in [(a, b), (b, c), (c, a)] {
                let l = p[u as usize].distance(p[v as usize]);
                if l > 0.0 && l.is_finite() {
                    lengths.push(l);
                }
            }
        }
    }
    median(&mut lengths)
}

/// The robust range of `values` (reordered in place): from the 1 % to the 99 % quantile,
/// widened to every value within 20 % of that span of it, so that a clean shape keeps its
/// exact extremes (the crown of a head, the fingertips) while up to 1 % of the points far
/// outside (a stray vertex, a speck of debris) are left out. `None` when empty or not
/// finite.
pub fn robust_range(values: &mut [f64]) -> Option<(f64, f64)> {
    values.sort_unstable_by(f64::total_cmp);
    let n = values.len();
    if n == 0 || !values[0].is_finite() || !values[n - 1].is_finite() {
        return None;
    }
    let lo_q = values[((n - 1) as f64 * 0.01).floor() as usize];
    let hi_q = values[((n - 1) as f64 * 0.99).ceil() as usize];
    let margin = 0.2 * (hi_q - lo_q);
    let first = values.partition_point(|&x| x < lo_q - margin);
    let last = values.partition_point(|&x| x <= hi_q + margin);
    Some((values[first], values[last - 1]))
}

/// The robust box of the vertices of `mesh` that `keep` selects: [`robust_range`] of each
/// coordinate; `None` when none is selected.
pub fn robust_box(mesh: &Mesh, mut keep: impl FnMut(usize) -> bool) -> Option<Aabb> {
    let mut min = DVec3::ZERO;
    let mut max = DVec3::ZERO;
    let mut coord = Vec::new();
    for k in 0..3 {
        coord.clear();
        coord.extend(
            mesh.positions
                .iter()
                .enumerate()
                .filter(|&(v, _)| keep(v))
                .map(|(_, p)| p[k]),
        );
        let (lo, hi) = robust_range(&mut coord)?;
        min[k] = lo;
        max[k] = hi;
    }
    Some(Aabb { min, max })
}

/// Whether a piece with bounding box `piece` is far from a main component with robust box
/// `main` (see [`OutlierOptions::far_fraction`]).
pub fn is_far(piece: &Aabb, main: &Aabb, options: &OutlierOptions) -> bool {
    let gap = (main.min - piece.max)
        .max(piece.min - main.max)
        .max(DVec3::ZERO);
    let size = main.extent().max_element();
    size > 0.0 && gap.length() > options.far_fraction * size
}

/// A spike vertex found by [`find_spikes`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spike {
    /// The vertex.
    pub vertex: u32,
    /// The coordinate-wise median of its neighbours, where it is moved.
    pub target: DVec3,
    /// Its distance from there (mesh units).
    pub offset: f64,
}

/// Vertices → incident faces (compressed rows), skipping faces with a repeated corner.
fn vertex_faces(mesh: &Mesh) -> (Vec<u32>, Vec<u32>) {
    let n = mesh.vertex_count();
    let mut start = vec![0u32; n + 1];
    let ok = |f: &[u32; 3]| f[0] != f[1] && f[1] != f[2] && f[0] != f[2];
    for f in mesh.faces.iter().filter(|f| ok(f)) {
        for &v in f {
            start[v as usize + 1] += 1;
        }
    }
    for v in 0..n {
        start[v + 1] += start[v];
    }
    let mut fill = start.clone();
    let mut faces = vec![0u32; start[n] as usize];
    for (i, f) in mesh.faces.iter().enumerate().filter(|(_, f)| ok(f)) {
        for &v in f {
            faces[fill[v as usize] as usize] = i as u32;
            fill[v as usize] += 1;
        }
    }
    (start, faces)
}

/// The spike vertices of `mesh` (see the [module docs](self)), ascending. Rings are read
/// from the faces (coincident vertices should be merged first: in an unwelded soup every
/// ring is a single face).
pub fn find_spikes(mesh: &Mesh, options: &OutlierOptions) -> Vec<Spike> {
    let (start, vf) = vertex_faces(mesh);
    let p = &mesh.positions;
    let n = mesh.vertex_count();
    // Per vertex: distance d from the neighbours' median, link scale s, the median itself.
    let mut stats: Vec<Option<(f64, f64, DVec3)>> = vec![None; n];
    let (mut ring, mut link, mut coord) = (Vec::new(), Vec::new(), Vec::new());
    for (v, st) in stats.iter_mut().enumerate() {
        let faces = &vf[start[v] as usize..start[v + 1] as usize];
        if faces.is_empty() {
            continue;
        }
        ring.clear();
        link.clear();
        for &f in faces {
            let t = mesh.faces[f as usize];
            let k = t.iter().position(|&x| x as usize == v).expect("incident");
            let (a, b) = (t[(k + 1) % 3], t[(k + 2) % 3]);
            ring.push(a);
            ring.push(b);
            link.push(p[a as usize].distance(p[b as usize]));
        }
        ring.sort_unstable();
        ring.dedup();
        if ring.len() < 2 {
            continue;
        }
        let mut c = DVec3::ZERO;
        for k in 0..3 {
            coord.clear();
            coord.extend(ring.iter().map(|&u| p[u as usize][k]));
            c[k] = median(&mut coord).expect("two neighbours");
        }
        let s = median(&mut link).expect("a face");
        *st = Some((p[v].distance(c), s, c));
    }
    let mut d: Vec<f64> = stats.iter().flatten().map(|s| s.0).collect();
    let Some(med) = median(&mut d) else {
        return Vec::new();
    };
    for x in &mut d {
        *x = (*x - med).abs();
    }
    let mad = 1.4826 * median(&mut d).unwrap_or(0.0);
    let mut ss: Vec<f64> = stats.iter().flatten().map(|s| s.1).collect();
    let global_s = median(&mut ss).unwrap_or(0.0);
    let floor = med + options.spike_mads * mad;
    stats
        .iter()
        .enumerate()
        .filter_map(|(v, st)| {
            let (d, s, c) = (*st)?;
            let s = if s > 0.0 { s } else { global_s };
            (d.is_finite() && d > options.spike_ratio * s && d > floor).then_some(Spike {
                vertex: v as u32,
                target: c,
                offset: d,
            })
        })
        .collect()
}

/// Move spike vertices back to the median of their neighbours, in rounds until none is
/// left (at most 4: a spike of two or three vertices next to each other is resolved in
/// the first rounds). Returns the number of distinct vertices moved and the largest
/// offset.
pub fn relocate_spikes(mesh: &mut Mesh, options: &OutlierOptions) -> (usize, f64) {
    let mut moved = vec![false; mesh.vertex_count()];
    let mut largest = 0.0f64;
    for _ in 0..4 {
        let spikes = find_spikes(mesh, options);
        if spikes.is_empty() {
            break;
        }
        for s in spikes {
            mesh.positions[s.vertex as usize] = s.target;
            moved[s.vertex as usize] = true;
            largest = largest.max(s.offset);
        }
    }
    (moved.iter().filter(|&&m| m).count(), largest)
}

/// `mesh` with its spikes moved back ([`relocate_spikes`]) and how many there were and how
/// far the farthest stood, or `None` when it has none (then no copy is made).
pub fn without_spikes(mesh: &Mesh, options: &OutlierOptions) -> Option<(Mesh, usize, f64)> {
    if find_spikes(mesh, options).is_empty() {
        return None;
    }
    let mut m = mesh.clone();
    let (n, largest) = relocate_spikes(&mut m, options);
    Some((m, n, largest))
}
