//! The working mesh: the body at about 2k vertices — its largest component, with the pieces
//! that scanner holes cut off bridged back on ([`crate::bridge`]) — and the transfer of
//! per-vertex labels back to every input vertex.

use crate::bridge::{bridge_components, BridgeOptions, Bridged};
use crate::graph::MeshGraph;
use crate::holes::{fill_holes, Filled};
use crate::types::Warning;
use crate::{Error, Result};
use bodymark_mesh::bvh::Bvh;
use bodymark_mesh::simplify::{simplify, SimplifyOptions};
use bodymark_mesh::subdivide::subdivide_to;
use bodymark_mesh::Mesh;

/// A working mesh and how it relates to the input.
#[derive(Debug, Clone)]
pub struct Working {
    /// The working mesh, in input coordinates.
    pub mesh: Mesh,
    /// For each working vertex, the input vertex at the same position, when there is one.
    pub input_vertex: Vec<Option<u32>>,
    /// Number of input components and the area fraction outside the working mesh (the
    /// largest component and the pieces bridged onto it).
    pub components: (usize, f64),
    /// The pieces joined onto the largest component across gaps ([`crate::bridge`]); their
    /// strips are real faces of the working mesh between real vertices.
    pub bridged: Bridged,
    /// The holes capped with synthetic vertices and faces ([`crate::holes::fill_holes`]):
    /// vertices from `filled.first_vertex` and faces from `filled.first_face` on are not on
    /// the input surface (their `input_vertex` is `None`).
    pub filled: Filled,
    /// Spike vertices of the input moved back onto the surface before anything else
    /// ([`bodymark_mesh::repair::outliers`]), and the farthest one's offset.
    pub spikes: (usize, f64),
}

impl Working {
    /// A warning when the input had more than one component of noticeable size.
    pub fn component_warning(&self) -> Option<Warning> {
        let (count, other) = self.components;
        (count > 1 && (other > 1e-3 || self.bridged.components > 0)).then_some(
            Warning::SeveralComponents {
                count,
                joined: self.bridged.components,
                other_area_fraction: other,
            },
        )
    }

    /// A warning when spike vertices of the input were moved back onto the surface.
    pub fn spike_warning(&self) -> Option<Warning> {
        let (count, max_offset) = self.spikes;
        (count > 0).then_some(Warning::Spikes { count, max_offset })
    }
}

/// Take the largest component (by area) of `input`, with `bridge` also the components of at
/// least 1% of the area, and, when `resample` is set, simplify them to about
/// `target` vertices (subdividing first when they have fewer than half as many); with
/// `bridge`, join the pieces to the largest component across their gaps
/// ([`crate::bridge::bridge_components`]) and keep what is then connected to it; with
/// `fill`, cap the holes ([`crate::holes::fill_holes`]).
///
/// # Errors
/// [`Error::BadMesh`] for a mesh without faces or area; mesh errors from validation,
/// simplification or subdivision.
pub fn prepare(
    input: &Mesh,
    target: usize,
    resample: bool,
    bridge: bool,
    fill: bool,
) -> Result<Working> {
    let mut w = prepare_open(input, target, resample, bridge)?;
    let n = w.mesh.vertex_count();
    w.filled = Filled {
        holes: 0,
        first_vertex: n,
        first_face: w.mesh.faces.len(),
    };
    if fill {
        w.filled = fill_holes(&mut w.mesh);
        w.input_vertex.resize(w.mesh.vertex_count(), None);
    }
    Ok(w)
}

fn prepare_open(input: &Mesh, target: usize, resample: bool, bridge: bool) -> Result<Working> {
    input.validate()?;
    if input.faces.is_empty() {
        return Err(Error::BadMesh("the mesh has no faces".into()));
    }
    // Spikes first: a vertex metres off the surface would wreck every later step.
    let outliers = bodymark_mesh::repair::OutlierOptions::default();
    let despiked = bodymark_mesh::repair::outliers::without_spikes(input, &outliers);
    let spikes = despiked.as_ref().map_or((0, 0.0), |d| (d.1, d.2));
    let input = despiked.as_ref().map_or(input, |d| &d.0);
    let ComponentAreas {
        comp,
        area,
        largest,
    } = component_areas(input);
    let count = area.len();
    let total: f64 = area.iter().sum();
    if !(total > 0.0) {
        return Err(Error::BadMesh("the mesh has zero surface area".into()));
    }
    let largest = largest.expect("at least one face");
    let real_components = (0..count).filter(|&c| area[c] > 0.0).count();
    let opts = BridgeOptions::default();
    let keep: Vec<bool> = (0..count)
        .map(|c| c == largest || (bridge && area[c] >= opts.min_area_fraction * total))
        .collect();
    let (body, body_to_input) = input.submesh(|f| keep[comp[input.faces[f][0] as usize] as usize]);
    if body.vertex_count() < 20 {
        return Err(Error::BadMesh(format!(
            "the largest component has only {} vertices; a body needs at least a few hundred",
            body.vertex_count()
        )));
    }
    let strip = |mut m: Mesh| {
        m.normals = None;
        m.colors = None;
        m.labels = None;
        m
    };
    let finish = |mesh: Mesh, input_vertex: Vec<Option<u32>>| -> Working {
        let (mut mesh, mut input_vertex) = (strip(mesh), input_vertex);
        let bridged = if bridge {
            bridge_components(&mut mesh, &opts)
        } else {
            Bridged::default()
        };
        // Simplification can leave vertices on no face and cut off small islands (e.g. a
        // sliver between two scanner holes), and pieces too far to bridge stay apart: the
        // working mesh keeps only the largest connected piece (the rest takes the nearest
        // label in `transfer`).
        if let Some((m, kept)) = largest_piece(&mesh) {
            input_vertex = kept.iter().map(|&k| input_vertex[k as usize]).collect();
            mesh = m;
        }
        let mut used = vec![false; count];
        for v in input_vertex.iter().flatten() {
            used[comp[*v as usize] as usize] = true;
        }
        let inside: f64 = (0..count).filter(|&c| used[c]).map(|c| area[c]).sum();
        Working {
            mesh,
            input_vertex,
            components: (real_components, (1.0 - inside / total).max(0.0)),
            bridged,
            filled: Filled::default(),
            spikes,
        }
    };
    if !resample {
        return Ok(finish(
            body,
            body_to_input.iter().map(|&v| Some(v)).collect(),
        ));
    }
    let nb = body.vertex_count();
    let (source, source_to_input): (Mesh, Vec<Option<u32>>) = if nb * 2 < target {
        let s = subdivide_to(&body, target)?;
        let map = (0..s.mesh.vertex_count())
            .map(|v| (v < nb).then(|| body_to_input[v]))
            .collect();
        (s.mesh, map)
    } else {
        (body, body_to_input.iter().map(|&v| Some(v)).collect())
    };
    if source.vertex_count() as f64 <= target as f64 * 1.1 {
        return Ok(finish(source, source_to_input));
    }
    let s = simplify(&source, target, &SimplifyOptions::default())?;
    let input_vertex: Vec<Option<u32>> = s
        .original_vertex
        .iter()
        .map(|&o| source_to_input[o as usize])
        .collect();
    Ok(finish(s.mesh, input_vertex))
}

/// The largest connected piece of `mesh` by area and the vertices it kept, `None` when the
/// mesh is one piece with every vertex on a face.
fn largest_piece(mesh: &Mesh) -> Option<(Mesh, Vec<u32>)> {
    let ca = component_areas(mesh);
    let mut on_face = vec![false; mesh.vertex_count()];
    for t in &mesh.faces {
        for &v in t {
            on_face[v as usize] = true;
        }
    }
    if ca.area.len() <= 1 && on_face.iter().all(|&x| x) {
        return None;
    }
    let largest = ca.largest?;
    Some(mesh.submesh(|f| ca.comp[mesh.faces[f][0] as usize] as usize == largest))
}

/// The connected components of a mesh and their areas ([`component_areas`]).
pub(crate) struct ComponentAreas {
    /// Component of each vertex.
    pub comp: Vec<u32>,
    /// Surface area of each component.
    pub area: Vec<f64>,
    /// The component of largest area (the lowest index among equals); `None` without vertices.
    pub largest: Option<usize>,
}

/// Connected components of `mesh` with their areas and the largest one.
pub(crate) fn component_areas(mesh: &Mesh) -> ComponentAreas {
    let (comp, count) = bodymark_spectral::topology::connected_components(mesh);
    let mut area = vec![0.0; count];
    for (f, t) in mesh.faces.iter().enumerate() {
        area[comp[t[0] as usize] as usize] += mesh.face_area(f);
    }
    let largest = (0..count).max_by(|&a, &b| area[a].total_cmp(&area[b]).then(b.cmp(&a)));
    ComponentAreas {
        comp,
        area,
        largest,
    }
}

/// Carry working-mesh labels to every input vertex: exact at vertices the working mesh kept,
/// the closest working-surface point's dominant corner elsewhere, then one neighbour vote on
/// the input mesh for the vertices that were not exact, and the removal of label islands that
/// hold no exact vertex. Vertices on no face get `-1`.
pub fn transfer(input: &Mesh, working: &Working, labels: &[i32]) -> Vec<i32> {
    use rayon::prelude::*;
    let n = input.vertex_count();
    let mut out = vec![i32::MIN; n];
    let mut exact = vec![false; n];
    for (w, iv) in working.input_vertex.iter().enumerate() {
        if let Some(i) = iv {
            out[*i as usize] = labels[w];
            exact[*i as usize] = true;
        }
    }
    let mut referenced = vec![false; n];
    for t in &input.faces {
        for &v in t {
            referenced[v as usize] = true;
        }
    }
    // Only the real surface passes labels on (not the caps of filled holes).
    let first_fill = working.filled.first_face;
    let (real, real_to_working) = if first_fill < working.mesh.faces.len() && first_fill > 0 {
        let (m, map) = working.mesh.submesh(|f| f < first_fill);
        (std::borrow::Cow::Owned(m), Some(map))
    } else {
        (std::borrow::Cow::Borrowed(&working.mesh), None)
    };
    let bvh = Bvh::new(&real);
    let projected: Vec<(usize, i32)> = (0..n)
        .into_par_iter()
        .filter(|&v| !exact[v] && referenced[v])
        .map(|v| {
            let hit = bvh.closest_point(input.positions[v]);
            let c = real.nearest_corner(&hit.point) as usize;
            let w = real_to_working.as_ref().map_or(c, |m| m[c] as usize);
            (v, labels[w])
        })
        .collect();
    for (v, l) in projected {
        out[v] = l;
    }
    for (v, r) in referenced.iter().enumerate() {
        if !r {
            out[v] = -1;
        }
    }
    if exact.iter().all(|&e| e) {
        return out;
    }
    // One neighbour vote for the projected vertices.
    let graph = MeshGraph::new(input);
    let voted: Vec<i32> = (0..n)
        .map(|v| {
            if exact[v] || out[v] < 0 {
                return out[v];
            }
            majority(out[v], graph.ring(v).0.iter().map(|&w| out[w as usize]))
        })
        .collect();
    out = voted;
    // Islands without an exact vertex take the label around them.
    let (comp, comp_label) = graph.label_components(&out);
    let mut anchored = vec![false; comp_label.len()];
    for v in 0..n {
        if exact[v] && comp[v] != u32::MAX {
            anchored[comp[v] as usize] = true;
        }
    }
    let floating: Vec<bool> = (0..n)
        .map(|v| comp[v] != u32::MAX && !anchored[comp[v] as usize])
        .collect();
    if floating.iter().any(|&f| f) {
        let mut lab = out.clone();
        for v in 0..n {
            if floating[v] {
                lab[v] = -2;
            }
        }
        grow_into(&graph, &mut lab, -2);
        for v in 0..n {
            if lab[v] >= 0 {
                out[v] = lab[v];
            }
        }
    }
    out
}

/// Most frequent label among `own` and `others` (ties keep `own`).
fn majority(own: i32, others: impl Iterator<Item = i32>) -> i32 {
    let mut counts: Vec<(i32, usize)> = vec![(own, 1)];
    for l in others {
        if l < 0 {
            continue;
        }
        match counts.iter_mut().find(|c| c.0 == l) {
            Some(c) => c.1 += 1,
            None => counts.push((l, 1)),
        }
    }
    let best = counts.iter().map(|c| c.1).max().unwrap_or(0);
    if counts[0].1 == best {
        own
    } else {
        counts
            .iter()
            .find(|c| c.1 == best)
            .map(|c| c.0)
            .unwrap_or(own)
    }
}

/// Give every vertex labelled `hole` the label of the geodesically nearest vertex with a
/// label `≥ 0` (multi-source Dijkstra); vertices that cannot be reached keep `hole`.
pub fn grow_into(graph: &MeshGraph, labels: &mut [i32], hole: i32) {
    let seeds: Vec<(u32, f64)> = (0..labels.len())
        .filter(|&v| labels[v] >= 0 && graph.ring(v).0.iter().any(|&w| labels[w as usize] == hole))
        .map(|v| (v as u32, 0.0))
        .collect();
    if seeds.is_empty() {
        return;
    }
    // Dijkstra carrying the source label.
    let n = labels.len();
    let mut dist = vec![f64::INFINITY; n];
    let mut src = vec![-1i32; n];
    let mut heap = std::collections::BinaryHeap::new();
    for &(s, _) in &seeds {
        dist[s as usize] = 0.0;
        src[s as usize] = labels[s as usize];
        heap.push(HeapItem(0.0, s));
    }
    while let Some(HeapItem(d, v)) = heap.pop() {
        let v = v as usize;
        if d > dist[v] {
            continue;
        }
        let (nb, len) = graph.ring(v);
        for (&w, &l) in nb.iter().zip(len) {
            let w = w as usize;
            if labels[w] != hole {
                continue;
            }
            let nd = d + l;
            if nd < dist[w] {
                dist[w] = nd;
                src[w] = src[v];
                heap.push(HeapItem(nd, w as u32));
            }
        }
    }
    for v in 0..n {
        if labels[v] == hole && src[v] >= 0 {
            labels[v] = src[v];
        }
    }
}

#[derive(PartialEq)]
struct HeapItem(f64, u32);
impl Eq for HeapItem {}
impl Ord for HeapItem {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        o.0.total_cmp(&self.0).then_with(|| o.1.cmp(&self.1))
    }
}
impl PartialOrd for HeapItem {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::{shapes, DVec3};

    #[test]
    fn largest_component_is_kept_and_labels_come_back() {
        // A fine sphere plus a small far-away sphere (debris).
        let mut m = shapes::icosphere(1.0, 5);
        let small = shapes::icosphere(0.1, 1);
        let off = m.vertex_count() as u32;
        m.positions.extend(
            small
                .positions
                .iter()
                .map(|p| *p + DVec3::new(3.0, 0.0, 0.0)),
        );
        m.faces
            .extend(small.faces.iter().map(|f| f.map(|v| v + off)));
        let w = prepare(&m, 1000, true, true, true).unwrap();
        assert!((w.mesh.vertex_count() as f64 - 1000.0).abs() < 60.0);
        assert_eq!(w.components.0, 2);
        assert!(w.component_warning().is_some());
        // Every working vertex is an input vertex here (simplification only).
        for (v, iv) in w.input_vertex.iter().enumerate() {
            let i = iv.expect("kept vertex") as usize;
            assert_eq!(w.mesh.positions[v], m.positions[i]);
        }
        // Label by hemisphere on the working mesh and carry back.
        let lab: Vec<i32> = w
            .mesh
            .positions
            .iter()
            .map(|p| (p.z > 0.0) as i32)
            .collect();
        let back = transfer(&m, &w, &lab);
        let wrong = (0..off as usize)
            .filter(|&v| back[v] != (m.positions[v].z > 0.0) as i32 && m.positions[v].z.abs() > 0.1)
            .count();
        assert_eq!(wrong, 0);
        // Debris takes the nearest label (the body's +x side straddles z = 0; either is fine).
        assert!(back[off as usize..].iter().all(|&l| l == 0 || l == 1));
    }

    #[test]
    fn a_spike_is_moved_back_and_warned_about() {
        let mut m = shapes::icosphere(1.0, 4);
        m.positions[7] *= 4.0;
        let w = prepare(&m, 1000, true, true, true).unwrap();
        assert_eq!(w.spikes.0, 1);
        assert!(w.mesh.positions.iter().all(|p| p.length() < 1.01));
        let text = w.spike_warning().expect("a warning").to_string();
        assert!(text.contains("1 spike"), "{text}");
    }

    #[test]
    fn coarse_meshes_are_subdivided() {
        let m = shapes::icosphere(1.0, 2); // 162 vertices
        let w = prepare(&m, 1000, true, true, true).unwrap();
        assert!(w.mesh.vertex_count() >= 500, "{}", w.mesh.vertex_count());
        assert!(w.input_vertex.iter().any(|v| v.is_none()));
        let e = prepare(&Mesh::default(), 1000, true, true, true).unwrap_err();
        assert!(e.to_string().contains("no faces"));
    }
}
