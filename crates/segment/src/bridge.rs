//! Joining the pieces that scanner holes cut a body into, before the features.
//!
//! A hole that runs all the way round a limb (the back of a squatting knee, hidden from every
//! camera, and the strip of knee cap between the cameras' views) leaves the lower leg as a
//! component of its own. Segmenting only the largest component then mistakes the knee for a
//! foot: the geodesic extremities, the heat kernel and the skeleton all lose the shank. This
//! module bridges such pieces back onto the body with strips of faces between the facing
//! rims of the gap — the "bridge edge loops" operation of mesh editors, zipped greedily by
//! the shorter diagonal as in the contour stitching of Fuchs, Kedem and Uselton (1977),
//! "Optimal surface reconstruction from planar contours" (their greedy approximation).
//!
//! The strips use existing vertices only (no new positions) and are oriented like the faces
//! they join; they cross gaps of at most a few working-mesh edges, so debris, a floor or a
//! second object further away is never joined. A rim vertex is joined only to rim vertices
//! that *continue* its surface — normals within 90° of each other, the gap across rather
//! than along them — so two surfaces that merely touch face to face (a calf pressed against
//! the thigh it folds onto) are not glued together: only the cut through the knee is.

use crate::holes::boundary_loops;
use crate::working::component_areas;
use bodymark_mesh::{DVec3, Mesh};
use std::f64::consts::FRAC_1_SQRT_2;

/// Settings of [`bridge_components`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BridgeOptions {
    /// Components smaller than this fraction of the total area are left alone (default
    /// `0.01`: a hand is about 1.2% of a body, a foot 1.5%).
    pub min_area_fraction: f64,
    /// Largest gap bridged, in median edge lengths of the mesh (default `2.5`).
    pub max_gap_edges: f64,
}

impl Default for BridgeOptions {
    fn default() -> Self {
        BridgeOptions {
            min_area_fraction: 0.01,
            max_gap_edges: 2.5,
        }
    }
}

/// What [`bridge_components`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Bridged {
    /// Components joined onto the largest one.
    pub components: usize,
    /// Faces added (appended after the existing faces).
    pub faces: usize,
}

/// Join every component of `mesh` of at least [`BridgeOptions::min_area_fraction`] of the
/// area whose boundary comes within [`BridgeOptions::max_gap_edges`] of the largest
/// component's boundary, by a strip of faces across the gap (appended to `mesh.faces`; the
/// vertices are unchanged). Nearest gaps are bridged first; a component joined becomes part
/// of the body for the next. Closed meshes and single components are left alone.
pub fn bridge_components(mesh: &mut Mesh, opts: &BridgeOptions) -> Bridged {
    let mut done = Bridged::default();
    // Most meshes are one piece: nothing else to look at.
    let mut pieces = component_areas(mesh);
    if pieces.area.len() < 2 {
        return done;
    }
    let Some(h) = median_edge(mesh) else {
        return done;
    };
    let max_gap = opts.max_gap_edges * h;
    let mut refused: Vec<(u32, u32)> = Vec::new();
    // Each pass joins one component (or refuses a pair), so this ends.
    for _ in 0..64 {
        if pieces.area.len() < 2 {
            break;
        }
        let (comp, area) = (&pieces.comp, &pieces.area);
        let total: f64 = area.iter().sum();
        let main = pieces.largest.expect("a component");
        let loops = boundary_loops(mesh);
        let nrm = mesh.vertex_normals();
        let of = |l: &Vec<u32>| comp[l[0] as usize] as usize;
        let main_loops: Vec<&Vec<u32>> = loops.iter().filter(|l| of(l) == main).collect();
        // The closest (main rim vertex, other rim vertex) pair over every eligible loop pair.
        let mut best: Option<(f64, usize, usize, usize, usize)> = None;
        for (lb, b) in loops.iter().enumerate() {
            let c = of(b);
            if c == main || area[c] < opts.min_area_fraction * total {
                continue;
            }
            for (la, a) in main_loops.iter().enumerate() {
                if refused.contains(&(a[0], b[0])) {
                    continue;
                }
                let (d, i, j) = closest_pair(mesh, &nrm, a, b);
                if d <= max_gap && best.is_none_or(|x| d < x.0) {
                    best = Some((d, la, i, lb, j));
                }
            }
        }
        let Some((_, la, i, lb, j)) = best else {
            break;
        };
        let (a, b) = (main_loops[la], &loops[lb]);
        match zip(mesh, &nrm, a, i, b, j, h, max_gap) {
            Some(faces) => {
                done.components += 1;
                done.faces += faces.len();
                mesh.faces.extend(faces);
                pieces = component_areas(mesh);
            }
            None => refused.push((a[0], b[0])),
        }
    }
    done
}

/// Median edge length over the faces, `None` for a mesh without faces or extent.
fn median_edge(mesh: &Mesh) -> Option<f64> {
    let mut e: Vec<f64> = mesh
        .faces
        .iter()
        .flat_map(|t| (0..3).map(move |k| (t[k], t[(k + 1) % 3])))
        .map(|(a, b)| (mesh.positions[a as usize] - mesh.positions[b as usize]).length())
        .filter(|l| l.is_finite())
        .collect();
    if e.is_empty() {
        return None;
    }
    let m = e.len() / 2;
    let h = *e.select_nth_unstable_by(m, |a, b| a.total_cmp(b)).1;
    (h > 0.0).then_some(h)
}

/// Whether rim vertices `u` and `v` (normals `nu`, `nv`) may be joined: their surfaces
/// continue each other — normals within 90°, and the gap closer to the tangent planes than
/// to the normals (at most 45° out of each).
fn continues(pu: DVec3, nu: DVec3, pv: DVec3, nv: DVec3) -> bool {
    let g = (pv - pu).normalize_or_zero();
    nu.dot(nv) >= 0.0 && nu.dot(g).abs() <= FRAC_1_SQRT_2 && nv.dot(g).abs() <= FRAC_1_SQRT_2
}

/// Distance and loop positions of the closest pair of vertices between loops `a` and `b`
/// that [`continues`] allows.
fn closest_pair(mesh: &Mesh, nrm: &[DVec3], a: &[u32], b: &[u32]) -> (f64, usize, usize) {
    let mut best = (f64::INFINITY, 0, 0);
    for (i, &u) in a.iter().enumerate() {
        let p = mesh.positions[u as usize];
        for (j, &v) in b.iter().enumerate() {
            let q = mesh.positions[v as usize];
            let d = (p - q).length_squared();
            if d < best.0 && continues(p, nrm[u as usize], q, nrm[v as usize]) {
                best = (d, i, j);
            }
        }
    }
    (best.0.sqrt(), best.1, best.2)
}

/// Distance from rim vertex `u` to the nearest vertex of `lp` that [`continues`] allows.
fn to_loop(mesh: &Mesh, nrm: &[DVec3], u: u32, lp: &[u32]) -> f64 {
    let p = mesh.positions[u as usize];
    lp.iter()
        .filter(|&&v| {
            continues(
                p,
                nrm[u as usize],
                mesh.positions[v as usize],
                nrm[v as usize],
            )
        })
        .map(|&v| (p - mesh.positions[v as usize]).length_squared())
        .fold(f64::INFINITY, f64::min)
        .sqrt()
}

/// The arc of `lp` (positions, in loop order) around position `at` whose vertices lie within
/// `gap` of `other`, and whether that is the whole loop.
fn near_arc(
    mesh: &Mesh,
    nrm: &[DVec3],
    lp: &[u32],
    at: usize,
    other: &[u32],
    gap: f64,
) -> (Vec<usize>, bool) {
    let n = lp.len();
    let mut near: Vec<bool> = lp
        .iter()
        .map(|&v| to_loop(mesh, nrm, v, other) <= gap)
        .collect();
    near[at] = true;
    if near.iter().all(|&x| x) {
        return ((0..n).map(|k| (at + k) % n).collect(), true);
    }
    let mut lo = at;
    while near[(lo + n - 1) % n] {
        lo = (lo + n - 1) % n;
    }
    let mut hi = at;
    while near[(hi + 1) % n] {
        hi = (hi + 1) % n;
    }
    let len = (hi + n - lo) % n + 1;
    ((0..len).map(|k| (lo + k) % n).collect(), false)
}

/// Position on `lp` of the vertex nearest to `p`.
fn nearest_on(mesh: &Mesh, lp: &[u32], p: DVec3) -> usize {
    (0..lp.len())
        .min_by(|&x, &y| {
            let dx = (mesh.positions[lp[x] as usize] - p).length_squared();
            let dy = (mesh.positions[lp[y] as usize] - p).length_squared();
            dx.total_cmp(&dy)
        })
        .unwrap_or(0)
}

/// The strip between loop `a` (on the body) and loop `b` (on the piece), around their
/// closest vertices `a[i]`, `b[j]`: both whole loops when they face each other all round (a
/// limb cut through), else the arcs of each that lie about as close to the other as the
/// closest pair (within one edge `h` more, at most `gap`), and as a last resort a narrow band
/// of two edges on each side of the closest pair. `None` when none of these has all rungs of
/// at most `2·gap`.
#[allow(clippy::too_many_arguments)]
fn zip(
    mesh: &Mesh,
    nrm: &[DVec3],
    a: &[u32],
    i: usize,
    b: &[u32],
    j: usize,
    h: f64,
    gap: f64,
) -> Option<Vec<[u32; 3]>> {
    let (na, nb) = (a.len(), b.len());
    let d0 = (mesh.positions[a[i] as usize] - mesh.positions[b[j] as usize]).length();
    let near = gap.min(d0 + h);
    let (arc_a, whole_a) = near_arc(mesh, nrm, a, i, b, near);
    let (arc_b, whole_b) = near_arc(mesh, nrm, b, j, a, near);
    // A is walked backwards and B forwards: the orientation that continues both surfaces,
    // with both walks starting at the same side of the gap.
    let back = |start: usize, len: usize| -> Vec<u32> {
        (0..len).map(|k| a[(start + na - k % na) % na]).collect()
    };
    let fwd =
        |start: usize, len: usize| -> Vec<u32> { (0..len).map(|k| b[(start + k) % nb]).collect() };
    let mut tries: Vec<(Vec<u32>, Vec<u32>)> = Vec::new();
    match (whole_a, whole_b) {
        // Both loops whole, from the closest pair back to it.
        (true, true) => tries.push((back(i, na + 1), fwd(j, nb + 1))),
        (false, false) => tries.push((
            arc_a.iter().rev().map(|&k| a[k]).collect(),
            arc_b.iter().map(|&k| b[k]).collect(),
        )),
        // One side whole: it is opened where the other side's walk starts.
        (true, false) => {
            let q0 = mesh.positions[b[arc_b[0]] as usize];
            tries.push((
                back(nearest_on(mesh, a, q0), na),
                arc_b.iter().map(|&k| b[k]).collect(),
            ));
        }
        (false, true) => {
            let p0 = mesh.positions[a[*arc_a.last().expect("an arc")] as usize];
            tries.push((
                arc_a.iter().rev().map(|&k| a[k]).collect(),
                fwd(nearest_on(mesh, b, p0), nb),
            ));
        }
    }
    let w = 2.min((na.min(nb) - 1) / 2);
    tries.push((
        back((i + w) % na, 2 * w + 1),
        fwd((j + nb - w) % nb, 2 * w + 1),
    ));
    for (p, q) in tries {
        if p.len() < 2 && q.len() < 2 {
            continue;
        }
        let faces = stitch(mesh, &p, &q);
        let longest = rungs(&faces)
            .map(|(u, v)| (mesh.positions[u as usize] - mesh.positions[v as usize]).length())
            .fold(0.0, f64::max);
        if !faces.is_empty() && longest <= 2.0 * gap {
            return Some(faces);
        }
    }
    None
}

/// The edges of a strip's faces that join its two sides (every face has two).
fn rungs(faces: &[[u32; 3]]) -> impl Iterator<Item = (u32, u32)> + '_ {
    faces.iter().flat_map(|t| [(t[0], t[2]), (t[1], t[2])])
}

/// Greedy stitching of the polylines `p` (bottom) and `q` (top), both running the same way
/// (for a closed strip each ends where it starts): from the rung `p[0]–q[0]`, advance along
/// the side whose next rung is shorter. Faces `[p_i, p_{i+1}, q_j]` and `[q_{j+1}, q_j, p_i]`
/// (rung pair in positions 0/2 and 1/2 for [`rungs`]) use `p`'s edges forwards and `q`'s
/// backwards.
fn stitch(mesh: &Mesh, p: &[u32], q: &[u32]) -> Vec<[u32; 3]> {
    let d = |u: u32, v: u32| (mesh.positions[u as usize] - mesh.positions[v as usize]).length();
    let (pn, qn) = (p.len() - 1, q.len() - 1);
    let mut faces = Vec::with_capacity(pn + qn);
    let (mut i, mut j) = (0, 0);
    while i < pn || j < qn {
        let along_p = j == qn || (i < pn && d(p[i + 1], q[j]) <= d(p[i], q[j + 1]));
        if along_p {
            faces.push([p[i], p[i + 1], q[j]]);
            i += 1;
        } else {
            faces.push([q[j + 1], q[j], p[i]]);
            j += 1;
        }
    }
    faces
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::topology::Topology;

    /// An open cylinder of radius 1 along z from `z0` to `z1`, `m` vertices round, `rows`
    /// rings, outward-facing, starting at angle `phase`.
    fn tube(z0: f64, z1: f64, m: usize, rows: usize, phase: f64) -> Mesh {
        let mut mesh = Mesh::default();
        for r in 0..rows {
            let z = z0 + (z1 - z0) * r as f64 / (rows - 1) as f64;
            for k in 0..m {
                let t = phase + std::f64::consts::TAU * k as f64 / m as f64;
                mesh.positions.push(DVec3::new(t.cos(), t.sin(), z));
            }
        }
        for r in 0..rows - 1 {
            for k in 0..m {
                let a = (r * m + k) as u32;
                let b = (r * m + (k + 1) % m) as u32;
                let c = a + m as u32;
                let d = b + m as u32;
                mesh.faces.push([a, b, d]);
                mesh.faces.push([a, d, c]);
            }
        }
        mesh
    }

    /// A 4 × 6 grid on the cylinder of `radius` about z, angles −0.6 … 0.6, row `r` at height
    /// `z0 + r·dz`; faces `(a, a+6, a+1)`, which point outward when the rows go down
    /// (`dz < 0`) and towards the axis when they go up.
    fn arc_patch(radius: f64, z0: f64, dz: f64) -> Mesh {
        let mut m = Mesh::default();
        for r in 0..4 {
            for k in 0..6 {
                let t = -0.6 + 1.2 * k as f64 / 5.0;
                let z = z0 + dz * r as f64;
                m.positions
                    .push(DVec3::new(radius * t.cos(), radius * t.sin(), z));
            }
        }
        for r in 0..3u32 {
            for k in 0..5u32 {
                let a = r * 6 + k;
                m.faces.push([a, a + 6, a + 1]);
                m.faces.push([a + 1, a + 6, a + 7]);
            }
        }
        m
    }

    fn join(mut a: Mesh, b: &Mesh) -> Mesh {
        let off = a.vertex_count() as u32;
        a.positions.extend(&b.positions);
        a.faces.extend(b.faces.iter().map(|f| f.map(|v| v + off)));
        a
    }

    #[test]
    fn a_limb_cut_through_is_rejoined_by_a_whole_ring() {
        // A long tube cut at z = 0 with a gap of 0.2 (edge length ≈ 0.3), the two rims with
        // different vertex counts and phases.
        let upper = tube(0.1, 3.0, 20, 10, 0.0);
        let lower = tube(-1.5, -0.1, 17, 5, 0.3);
        let mut m = join(upper, &lower);
        let before = m.faces.len();
        assert_eq!(bodymark_spectral::topology::connected_components(&m).1, 2);
        let r = bridge_components(&mut m, &BridgeOptions::default());
        assert_eq!(r.components, 1);
        // A full ring: one face per rim edge.
        assert_eq!(r.faces, 20 + 17);
        assert_eq!(m.faces.len(), before + r.faces);
        assert_eq!(bodymark_spectral::topology::connected_components(&m).1, 1);
        let t = Topology::new(&m);
        assert!(t.non_manifold_edges().is_empty());
        assert!(t.inconsistent_edges().is_empty(), "orientation broken");
        // An open tube again: the two far rims are its only boundary.
        assert_eq!(boundary_loops(&m).len(), 2);
        // No rung crosses the tube: all strip edges are short.
        for f in &m.faces[before..] {
            for k in 0..3 {
                let (u, v) = (f[k] as usize, f[(k + 1) % 3] as usize);
                assert!((m.positions[u] - m.positions[v]).length() < 0.5);
            }
        }
    }

    #[test]
    fn a_piece_touching_along_part_of_its_rim_gets_a_band() {
        // A tube and a small patch beside it whose lower edge runs along part of the tube's
        // rim 0.15 away.
        let body = tube(0.0, 2.0, 24, 8, 0.0);
        // Rows going down: outward, like the tube.
        let patch = arc_patch(1.0, -0.15, -0.4);
        let mut m = join(body, &patch);
        let before = m.faces.len();
        let r = bridge_components(&mut m, &BridgeOptions::default());
        assert_eq!(r.components, 1);
        assert!(r.faces >= 4 && r.faces <= 16, "{} faces", r.faces);
        assert_eq!(bodymark_spectral::topology::connected_components(&m).1, 1);
        let t = Topology::new(&m);
        assert!(t.non_manifold_edges().is_empty());
        assert!(t.inconsistent_edges().is_empty(), "orientation broken");
        assert!(m.faces[before..]
            .iter()
            .all(|f| f.iter().all(|&v| (v as usize) < m.vertex_count())));
    }

    #[test]
    fn surfaces_touching_face_to_face_are_not_glued() {
        // A sheet 0.1 outside the tube round its lower rim, facing the tube (inward normals):
        // close, but a contact, not a cut.
        let body = tube(0.0, 2.0, 24, 8, 0.0);
        // Rows going up: facing the axis.
        let sheet = arc_patch(1.1, -0.3, 0.2);
        let n = sheet.vertex_normals();
        assert!(
            n[8].dot(DVec3::new(1.0, 0.0, 0.0)) < -0.9,
            "the sheet faces the tube"
        );
        let mut m = join(body, &sheet);
        let faces = m.faces.len();
        assert_eq!(
            bridge_components(&mut m, &BridgeOptions::default()).components,
            0
        );
        assert_eq!(m.faces.len(), faces);
    }

    #[test]
    fn far_or_tiny_pieces_and_closed_meshes_are_left_alone() {
        // A piece 1.0 away (≈3 edges; the limit is 2.5).
        let mut far = join(tube(0.1, 3.0, 20, 10, 0.0), &tube(-2.0, -0.9, 20, 4, 0.0));
        let n = far.faces.len();
        assert_eq!(
            bridge_components(&mut far, &BridgeOptions::default()),
            Bridged::default()
        );
        assert_eq!(far.faces.len(), n);
        // A tiny piece right at the rim (below 1% of the area).
        let mut tiny = join(tube(0.1, 3.0, 40, 30, 0.0), &tube(-0.15, -0.05, 6, 2, 0.0));
        assert_eq!(
            bridge_components(&mut tiny, &BridgeOptions::default()).components,
            0
        );
        // A closed mesh.
        let mut s = bodymark_mesh::shapes::icosphere(1.0, 2);
        assert_eq!(
            bridge_components(&mut s, &BridgeOptions::default()),
            Bridged::default()
        );
    }
}
