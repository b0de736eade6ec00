//! Closing scanner holes on the working mesh before the features: geodesic distances and the
//! heat kernel are what holes damage most (a hole in a sole cuts the foot's geodesics short and
//! changes the heat flow around it), so every boundary loop is capped by a patch of
//! **synthetic** vertices and faces, appended after the real ones so that labels are never
//! carried from them back to the input.
//!
//! The patch is a few concentric rings shrinking towards the loop's centroid (each ring half
//! as many vertices as the one outside it) and a final fan — a cheap stand-in for the
//! minimal-area fills of Liepa (2003), "Filling holes in meshes", §3, with the same aim of
//! roughly even triangles; the patch is the cone over the rim, not a smooth surface.
//! [`fill_holes_fair`] then fairs the patch into a smooth surface that continues the
//! curvature around the hole (what volumes and areas need, e.g. `bodymark measure`).

use crate::{DVec3, Mesh};
use std::collections::HashMap;

/// What [`fill_holes`] added.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Filled {
    /// Holes (closed boundary loops) capped.
    pub holes: usize,
    /// Index of the first synthetic vertex (= the vertex count before filling).
    pub first_vertex: usize,
    /// Index of the first synthetic face (= the face count before filling).
    pub first_face: usize,
}

/// Closed boundary loops of `mesh`, each in the direction of its faces' half-edges: for
/// consecutive `a, b` on a loop some face holds the half-edge `a → b` and none holds `b → a`.
/// Chains that do not close (non-manifold rims) are left out.
pub fn boundary_loops(mesh: &Mesh) -> Vec<Vec<u32>> {
    face_boundary_loops(&mesh.faces)
}

/// [`boundary_loops`] of any set of faces (a labelled part of a mesh, say): the closed loops
/// of its boundary half-edges, in the direction of the faces.
pub fn face_boundary_loops(faces: &[[u32; 3]]) -> Vec<Vec<u32>> {
    let mut half: HashMap<(u32, u32), u32> = HashMap::with_capacity(faces.len() * 3);
    for t in faces {
        for k in 0..3 {
            *half.entry((t[k], t[(k + 1) % 3])).or_insert(0) += 1;
        }
    }
    // Boundary half-edges by their start vertex.
    let mut next: HashMap<u32, Vec<u32>> = HashMap::new();
    let mut edges: Vec<(u32, u32)> = half
        .keys()
        .filter(|&&(a, b)| !half.contains_key(&(b, a)))
        .copied()
        .collect();
    edges.sort_unstable();
    for &(a, b) in &edges {
        next.entry(a).or_default().push(b);
    }
    let mut used: HashMap<(u32, u32), bool> = edges.iter().map(|&e| (e, false)).collect();
    let mut loops = Vec::new();
    for &(a0, b0) in &edges {
        if used[&(a0, b0)] {
            continue;
        }
        let mut lp = vec![a0];
        used.insert((a0, b0), true);
        let mut cur = b0;
        let mut closed = false;
        while lp.len() <= edges.len() {
            if cur == a0 {
                closed = true;
                break;
            }
            lp.push(cur);
            let Some(n) = next
                .get(&cur)
                .and_then(|c| c.iter().copied().find(|&n| !used[&(cur, n)]))
            else {
                break;
            };
            used.insert((cur, n), true);
            cur = n;
        }
        if closed && lp.len() >= 3 {
            loops.push(lp);
        }
    }
    loops
}

/// Cap every closed boundary loop of `mesh` (in place) with rings shrinking to the loop's
/// centroid; new vertices and faces are appended after the existing ones, oriented like the
/// faces around the hole.
pub fn fill_holes(mesh: &mut Mesh) -> Filled {
    let first_vertex = mesh.vertex_count();
    let first_face = mesh.faces.len();
    let loops = boundary_loops(mesh);
    for lp in &loops {
        cap(mesh, lp);
    }
    Filled {
        holes: loops.len(),
        first_vertex,
        first_face,
    }
}

/// What [`fill_holes_fair`] added: the [`Filled`] caps and their area.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FairFilled {
    /// The caps ([`fill_holes`]).
    pub filled: Filled,
    /// Total area of the added faces (mesh units²).
    pub area: f64,
    /// The largest hole's area (mesh units²).
    pub largest: f64,
}

/// Cap every hole like [`fill_holes`], then fair the added vertices so the patch continues the
/// surface around it: `iterations` Jacobi steps of the bi-Laplacian (umbrella²) fairing of
/// Kobbelt et al. (1998), "Interactive multi-resolution modeling on arbitrary meshes", §3.2
/// (Δ²x = 0 on the patch, the real vertices held fixed). A sphere with a cap cut off gets
/// most of its volume back (a flat cap loses it).
pub fn fill_holes_fair(mesh: &mut Mesh, iterations: usize) -> FairFilled {
    let filled = fill_holes(mesh);
    let n = mesh.vertex_count();
    let first = filled.first_vertex;
    if n > first {
        // Neighbours of every vertex that touches the patch (patch vertices and their rims,
        // and the rims' one-rings, which the bi-Laplacian of a patch vertex reads).
        let nb = crate::topology::vertex_neighbours(&mesh.faces, n);
        let umbrella = |pos: &[DVec3], i: usize| -> DVec3 {
            let r = &nb[i];
            if r.is_empty() {
                return DVec3::ZERO;
            }
            r.iter().map(|&j| pos[j as usize]).sum::<DVec3>() / r.len() as f64 - pos[i]
        };
        let mut touched: Vec<usize> = (first..n).collect();
        for ring in &nb[first..n] {
            touched.extend(ring.iter().map(|&j| j as usize).filter(|&j| j < first));
        }
        touched.sort_unstable();
        touched.dedup();
        let mut u = vec![DVec3::ZERO; n];
        for _ in 0..iterations {
            for &i in &touched {
                u[i] = umbrella(&mesh.positions, i);
            }
            let mut next = mesh.positions.clone();
            for i in first..n {
                let r = &nb[i];
                if r.is_empty() {
                    continue;
                }
                let ni = r.len() as f64;
                let u2 = r.iter().map(|&j| u[j as usize]).sum::<DVec3>() / ni - u[i];
                let nu = 1.0
                    + r.iter()
                        .map(|&j| 1.0 / nb[j as usize].len().max(1) as f64)
                        .sum::<f64>()
                        / ni;
                next[i] = mesh.positions[i] - u2 / nu;
            }
            mesh.positions = next;
        }
    }
    // Areas of the patches (faces are appended hole by hole).
    let area: f64 = (filled.first_face..mesh.faces.len())
        .map(|f| mesh.face_area(f))
        .sum();
    let mut largest = 0.0f64;
    if filled.holes > 0 {
        // Group the added faces by connected patch through their synthetic vertices.
        let mut owner: std::collections::HashMap<u32, usize> = std::collections::HashMap::new();
        let mut patch_area: Vec<f64> = Vec::new();
        for f in filled.first_face..mesh.faces.len() {
            let syn = mesh.faces[f].iter().copied().find(|&v| v as usize >= first);
            let k = match syn.and_then(|v| owner.get(&v).copied()) {
                Some(k) => k,
                None => {
                    patch_area.push(0.0);
                    patch_area.len() - 1
                }
            };
            for &v in &mesh.faces[f] {
                if v as usize >= first {
                    owner.insert(v, k);
                }
            }
            patch_area[k] += mesh.face_area(f);
        }
        largest = patch_area.iter().copied().fold(0.0, f64::max);
    }
    FairFilled {
        filled,
        area,
        largest,
    }
}

fn cap(mesh: &mut Mesh, rim: &[u32]) {
    let centre = rim
        .iter()
        .map(|&v| mesh.positions[v as usize])
        .fold(DVec3::ZERO, |a, p| a + p)
        / rim.len() as f64;
    let mut ring: Vec<u32> = rim.to_vec();
    // Rings until at most 6 vertices remain: m → ⌊m/2⌋ each time.
    let mut levels = 0;
    let mut m = ring.len();
    while m > 6 {
        m /= 2;
        levels += 1;
    }
    for level in 0..levels {
        let m = ring.len();
        let k = m / 2;
        let f = 1.0 / (levels - level + 1) as f64;
        let base = mesh.positions.len() as u32;
        for j in 0..k {
            let p = mesh.positions[ring[2 * j] as usize];
            mesh.positions.push(p + (centre - p) * f);
        }
        let inner: Vec<u32> = (0..k as u32).map(|j| base + j).collect();
        for j in 0..k {
            let a = ring[2 * j];
            let b = ring[2 * j + 1];
            let c = ring[(2 * j + 2) % m];
            let r = inner[j];
            let s = inner[(j + 1) % k];
            mesh.faces.push([b, a, r]);
            mesh.faces.push([c, b, r]);
            mesh.faces.push([c, r, s]);
        }
        if m % 2 == 1 {
            // The last rim edge ring[m-1] → ring[0].
            mesh.faces.push([ring[0], ring[m - 1], inner[0]]);
        }
        ring = inner;
    }
    let c = mesh.positions.len() as u32;
    mesh.positions.push(centre);
    let m = ring.len();
    for i in 0..m {
        mesh.faces.push([ring[(i + 1) % m], ring[i], c]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes;

    /// A sphere with the faces around two poles removed (two holes of different sizes).
    fn holed_sphere() -> Mesh {
        let m = shapes::icosphere(1.0, 4);
        let keep = |f: usize| {
            let z = m.faces[f]
                .iter()
                .map(|&v| m.positions[v as usize].z)
                .fold(f64::MIN, f64::max);
            let zl = m.faces[f]
                .iter()
                .map(|&v| m.positions[v as usize].z)
                .fold(f64::MAX, f64::min);
            z < 0.8 && zl > -0.95
        };
        m.submesh(keep).0
    }

    #[test]
    fn holes_are_closed_consistently_and_the_real_part_is_kept() {
        let mut m = holed_sphere();
        let before = m.clone();
        assert_eq!(boundary_loops(&m).len(), 2);
        let f = fill_holes(&mut m);
        assert_eq!(f.holes, 2);
        assert_eq!(f.first_vertex, before.vertex_count());
        assert_eq!(f.first_face, before.faces.len());
        assert_eq!(&m.positions[..f.first_vertex], &before.positions[..]);
        assert_eq!(&m.faces[..f.first_face], &before.faces[..]);
        // Closed and consistently oriented: every half-edge has its twin exactly once.
        let t = crate::topology::Topology::new(&m);
        assert!(t.is_closed(), "still open");
        assert!(t.inconsistent_edges().is_empty());
        assert!(t.non_manifold_edges().is_empty());
        assert_eq!(t.euler_characteristic(), 2);
        // The caps are close to the missing caps of the unit sphere: the volume grows towards
        // the full sphere's (the cone patches lie inside it).
        let full = 4.0 / 3.0 * std::f64::consts::PI;
        let v = m.signed_volume();
        assert!(v > 0.95 * full && v <= full, "{v} of {full}");
        // The added triangles are not slivers: no synthetic edge longer than the rim radius.
        let longest = m.faces[f.first_face..]
            .iter()
            .flat_map(|t| (0..3).map(move |k| (t[k], t[(k + 1) % 3])))
            .map(|(a, b)| (m.positions[a as usize] - m.positions[b as usize]).length())
            .fold(0.0, f64::max);
        assert!(longest < 0.6, "{longest}");
        // A closed mesh is left alone.
        let mut s = shapes::icosphere(1.0, 2);
        let n = s.vertex_count();
        assert_eq!(fill_holes(&mut s).holes, 0);
        assert_eq!(s.vertex_count(), n);
    }

    #[test]
    fn fairing_brings_back_the_curvature_of_a_cut_sphere() {
        let full = 4.0 / 3.0 * std::f64::consts::PI;
        let mut cone = holed_sphere();
        fill_holes(&mut cone);
        let mut fair = holed_sphere();
        let r = fill_holes_fair(&mut fair, 300);
        let t = crate::topology::Topology::new(&fair);
        assert!(t.is_closed() && t.inconsistent_edges().is_empty());
        let (vc, vf) = (cone.signed_volume(), fair.signed_volume());
        // The faired caps bulge outwards like the missing sphere caps: 40% closer to the
        // full volume than the cones, and not past it by more than a little.
        assert!(
            (full - vf).abs() < 0.7 * (full - vc),
            "cone {vc} fair {vf} full {full}"
        );
        assert!(vf < 1.01 * full, "{vf}");
        // The reported area is the area of the added faces.
        let added: f64 = (r.filled.first_face..fair.faces.len())
            .map(|f| fair.face_area(f))
            .sum();
        assert!((r.area - added).abs() < 1e-12 && r.largest <= r.area && r.largest > 0.5 * r.area);
    }
}
