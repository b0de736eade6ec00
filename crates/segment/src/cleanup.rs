//! The segment clean-ups of paper 000 §3.2 and the structural checks.
//!
//! * **Too many segments of one label** (e.g. three feet): the smaller ones are relabelled by
//!   geodesic distance to their adjacent segments (each vertex takes the label of the nearest
//!   vertex outside them). Segments below [`MIN_AREA_FRACTION`] of the surface are always
//!   relabelled.
//! * **Merged limbs** (paper 000's merged thigh boundaries, Fig. 5): a limb segment that touches
//!   two segments of its child part (a thigh touching both shanks) — or, for hands and feet,
//!   two of its parent part — is split in two by geodesic distance to those two boundaries.
//!   Deviation from the paper: the paper splits the merged boundary *curve* at separation
//!   points A and B; splitting the merged *segment* by the geodesic Voronoi cells of the two
//!   distal boundaries gives the same two boundary curves and also the two segments.
//! * **Checks**: missing parts, parts that touch although they are not neighbours on a body.

use crate::anatomy::{self, LABELS};
use crate::graph::MeshGraph;
use crate::segments::Segments;
use crate::types::Warning;
use crate::working::grow_into;
use bodymark_mesh::Mesh;

/// Segments smaller than this fraction of the surface are noise and always relabelled.
pub const MIN_AREA_FRACTION: f64 = 0.0015;

/// Clean `labels` (`parts8`, one per vertex) in place; returns the warnings about what was
/// found and could not be fixed, and the labels whose segments were split as merged limbs.
pub fn cleanup(mesh: &Mesh, graph: &MeshGraph, labels: &mut [i32]) -> (Vec<Warning>, Vec<usize>) {
    let total: f64 = graph.area.iter().sum();
    let mut merged = Vec::new();
    for _ in 0..5 {
        let mut changed = remove_extra(mesh, graph, labels, total);
        let split = split_merged(mesh, graph, labels);
        changed |= !split.is_empty();
        for l in split {
            if !merged.contains(&l) {
                merged.push(l);
            }
        }
        if !changed {
            break;
        }
    }
    let mut warnings: Vec<Warning> = merged
        .iter()
        .map(|&l| Warning::MergedLimbs {
            part: anatomy::name(l).to_string(),
        })
        .collect();
    warnings.extend(check(mesh, graph, labels));
    (warnings, merged)
}

/// Relabel segments beyond the expected count and tiny ones; `true` when anything changed.
fn remove_extra(mesh: &Mesh, graph: &MeshGraph, labels: &mut [i32], total: f64) -> bool {
    let segs = Segments::new(mesh, graph, labels);
    let mut drop = vec![false; segs.len()];
    for l in 0..LABELS {
        for (rank, &s) in segs.with_label(l).iter().enumerate() {
            if rank >= anatomy::expected_count(l)
                || segs.area[s as usize] < MIN_AREA_FRACTION * total
            {
                drop[s as usize] = true;
            }
        }
    }
    // Never drop everything.
    if drop.iter().all(|&d| d) {
        return false;
    }
    let mut changed = false;
    for (v, &s) in segs.of_vertex.iter().enumerate() {
        if s != u32::MAX && drop[s as usize] {
            labels[v] = -2;
            changed = true;
        }
    }
    if changed {
        grow_into(graph, labels, -2);
        // Anything unreachable (a component of the mesh that was all dropped) keeps its label.
        for l in labels.iter_mut() {
            if *l == -2 {
                *l = anatomy::TORSO as i32;
            }
        }
    }
    changed
}

/// Split merged limb segments; returns the labels split.
fn split_merged(mesh: &Mesh, graph: &MeshGraph, labels: &mut [i32]) -> Vec<usize> {
    let segs = Segments::new(mesh, graph, labels);
    let mut split = Vec::new();
    for s in 0..segs.len() as u32 {
        let l = segs.label[s as usize] as usize;
        if l == anatomy::HEAD || l == anatomy::TORSO {
            continue;
        }
        // The two distal (child) neighbours, else for leaves the two proximal ones.
        let pick = |want: Option<usize>| -> Vec<u32> {
            match want {
                None => Vec::new(),
                Some(w) => {
                    let mut v: Vec<(u32, f64)> = segs
                        .neighbours(s)
                        .filter(|(n, _)| segs.label[*n as usize] == w as i32)
                        .map(|(n, b)| (n, b.length))
                        .collect();
                    v.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
                    v.into_iter().map(|x| x.0).collect()
                }
            }
        };
        let mut sides = pick(anatomy::child(l));
        if sides.len() < 2 && anatomy::child(l).is_none() {
            sides = pick(anatomy::parent(l));
        }
        if sides.len() < 2 {
            continue;
        }
        // Geodesic Voronoi inside the segment from the two boundaries.
        let inside = |v: usize| segs.of_vertex[v] == s;
        let seeds_of = |n: u32| -> Vec<(u32, f64)> {
            segs.boundary(s, n)
                .map(|b| {
                    b.cut_edges
                        .iter()
                        .map(|&(a, c)| if inside(a as usize) { a } else { c })
                        .map(|v| (v, 0.0))
                        .collect()
                })
                .unwrap_or_default()
        };
        let sa = seeds_of(sides[0]);
        let sb = seeds_of(sides[1]);
        let mut da = vec![f64::INFINITY; graph.len()];
        let mut db = vec![f64::INFINITY; graph.len()];
        graph.dijkstra_into(&sa, f64::INFINITY, &mut da, Some(&inside));
        graph.dijkstra_into(&sb, f64::INFINITY, &mut db, Some(&inside));
        // The second half gets a temporary label; relabelling to the same parts8 label keeps
        // it, but the two halves must not touch: separate them by marking the vertices nearer
        // to side b that border side-a vertices as a thin seam of the parent label.
        let mut any = false;
        for v in 0..graph.len() {
            if !inside(v) || !(db[v] < da[v]) {
                continue;
            }
            let borders_a = graph
                .ring(v)
                .0
                .iter()
                .any(|&w| inside(w as usize) && da[w as usize] <= db[w as usize]);
            if borders_a {
                let seam = anatomy::parent(l).unwrap_or(anatomy::TORSO);
                labels[v] = seam as i32;
                any = true;
            }
        }
        if any && !split.contains(&l) {
            split.push(l);
        }
    }
    split
}

/// Structural warnings of a cleaned labelling.
pub fn check(mesh: &Mesh, graph: &MeshGraph, labels: &[i32]) -> Vec<Warning> {
    let segs = Segments::new(mesh, graph, labels);
    let mut w = Vec::new();
    for l in 0..LABELS {
        let found = segs.with_label(l).len();
        let expected = anatomy::expected_count(l);
        if found < expected {
            w.push(Warning::MissingPart {
                part: anatomy::name(l).to_string(),
                found,
                expected,
            });
        } else if found > expected {
            w.push(Warning::TooManyComponents {
                part: anatomy::name(l).to_string(),
                count: found,
            });
        }
    }
    let mean_len = mesh.mean_edge_length();
    let mut seen = Vec::new();
    for (&(a, b), bd) in &segs.boundaries {
        let (la, lb) = (
            segs.label[a as usize] as usize,
            segs.label[b as usize] as usize,
        );
        if !anatomy::adjacent(la, lb) && bd.length > 3.0 * mean_len {
            let key = (la.min(lb), la.max(lb));
            if !seen.contains(&key) {
                seen.push(key);
                w.push(Warning::ImplausibleAdjacency {
                    a: anatomy::name(key.0).to_string(),
                    b: anatomy::name(key.1).to_string(),
                });
            }
        }
    }
    w
}

/// Handles (genus) of a connected, closed, manifold working mesh: `g = (2 − χ) / 2` with the
/// Euler characteristic `χ = V − E + F` (Euler–Poincaré formula). A body (its holes capped) is
/// a sphere, `g = 0`; every place where two limbs, or a limb and the torso, are fused into one
/// surface adds a handle. `None` when the mesh is open, not manifold or in several pieces (then
/// `χ` does not tell handles from holes, pinches and debris).
pub fn handles(mesh: &Mesh) -> Option<usize> {
    let t = bodymark_mesh::topology::Topology::new(mesh);
    if !t.is_closed() || !t.is_manifold() || t.components().len() != 1 {
        return None;
    }
    Some(((2 - t.euler_characteristic()).max(0) / 2) as usize)
}

/// Pairs of `parts14` segments (names, `a–b`) that share at least `min_edges` mesh edges
/// although they are not neighbours on a body: a left limb touching a right one, a hand or a
/// forearm touching the torso, … (`labels` are `parts14` per vertex).
pub fn implausible_contacts14(mesh: &Mesh, labels: &[i32], min_edges: usize) -> Vec<String> {
    use bodymark_data::catalog::{parts14_to_parts8, PARTS14};
    let side = |l: usize| if l < 2 { 2 } else { (l - 2) % 2 };
    let neighbours = |a: usize, b: usize| {
        let (pa, pb) = (parts14_to_parts8(a), parts14_to_parts8(b));
        anatomy::adjacent(pa, pb)
            && (pa <= anatomy::TORSO || pb <= anatomy::TORSO || side(a) == side(b))
    };
    let mut count = [[0usize; 14]; 14];
    for t in &mesh.faces {
        for k in 0..3 {
            let (a, b) = (labels[t[k] as usize], labels[t[(k + 1) % 3] as usize]);
            if a >= 0 && b >= 0 && a != b && (a as usize) < 14 && (b as usize) < 14 {
                let (a, b) = (a.min(b) as usize, a.max(b) as usize);
                count[a][b] += 1;
            }
        }
    }
    let mut out = Vec::new();
    for a in 0..14 {
        for b in a + 1..14 {
            // Every interior edge is seen from its two faces.
            if count[a][b] >= 2 * min_edges && !neighbours(a, b) {
                out.push(format!("{}–{}", PARTS14[a], PARTS14[b]));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::anatomy::{FOOT, SHANK, THIGH, TORSO};
    use bodymark_mesh::shapes;

    #[test]
    fn extra_and_tiny_segments_are_absorbed() {
        let m = shapes::icosphere(1.0, 4);
        let g = MeshGraph::new(&m);
        // Torso everywhere, one big "head" cap, and three small "foot" islands.
        let mut labels: Vec<i32> = m
            .positions
            .iter()
            .map(|p| if p.z > 0.6 { 0 } else { TORSO as i32 })
            .collect();
        let islands = [
            bodymark_mesh::DVec3::new(1.0, 0.0, -0.2),
            bodymark_mesh::DVec3::new(-1.0, 0.0, -0.2),
            bodymark_mesh::DVec3::new(0.0, 1.0, -0.2),
        ];
        for (k, c) in islands.iter().enumerate() {
            let r = [0.35, 0.3, 0.12][k];
            for (v, p) in m.positions.iter().enumerate() {
                if (*p - *c).length() < r {
                    labels[v] = FOOT as i32;
                }
            }
        }
        let (warnings, _) = cleanup(&m, &g, &mut labels);
        let segs = Segments::new(&m, &g, &labels);
        assert_eq!(segs.with_label(FOOT).len(), 2);
        assert_eq!(segs.with_label(0).len(), 1);
        // The smallest island went back to torso.
        let c = islands[2];
        for (v, p) in m.positions.iter().enumerate() {
            if (*p - c).length() < 0.1 {
                assert_eq!(labels[v], TORSO as i32);
            }
        }
        // Feet touch the torso: not neighbours on a body.
        assert!(warnings
            .iter()
            .any(|w| matches!(w, Warning::ImplausibleAdjacency { .. })));
        assert!(warnings
            .iter()
            .any(|w| matches!(w, Warning::MissingPart { .. })));
    }

    #[test]
    fn a_thigh_touching_two_shanks_is_split() {
        // A long capsule-like sphere: torso on top, one "thigh" band, two "shank" caps.
        let m = shapes::icosphere(1.0, 4);
        let g = MeshGraph::new(&m);
        let mut labels: Vec<i32> = m
            .positions
            .iter()
            .map(|p| {
                if p.z > 0.3 {
                    TORSO as i32
                } else if p.z > -0.5 {
                    THIGH as i32
                } else if p.x.abs() > 0.15 {
                    SHANK as i32
                } else {
                    THIGH as i32
                }
            })
            .collect();
        let before = Segments::new(&m, &g, &labels).with_label(THIGH).len();
        assert_eq!(before, 1);
        let (warnings, merged) = cleanup(&m, &g, &mut labels);
        assert_eq!(merged, vec![THIGH]);
        assert!(warnings
            .iter()
            .any(|w| matches!(w, Warning::MergedLimbs { .. })));
        let segs = Segments::new(&m, &g, &labels);
        let thighs = segs.with_label(THIGH);
        assert_eq!(thighs.len(), 2);
        // Each thigh touches exactly one shank.
        for t in thighs {
            let n = segs
                .neighbours(t)
                .filter(|(s, _)| segs.label[*s as usize] == SHANK as i32)
                .count();
            assert_eq!(n, 1);
        }
    }
}
