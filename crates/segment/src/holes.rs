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

use bodymark_mesh::{DVec3, Mesh};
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
    let mut half: HashMap<(u32, u32), u32> = HashMap::with_capacity(mesh.faces.len() * 3);
    for t in &mesh.faces {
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
    use bodymark_mesh::shapes;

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
        let t = bodymark_mesh::topology::Topology::new(&m);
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
}
