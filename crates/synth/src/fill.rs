//! Closing the skin's openings the way a scanner sees them.
//!
//! The MakeHuman skin is lined inside the eyelids and the lips: the eye sockets (behind where
//! the eyeballs sit) and the mouth and throat interior are part of the closed skin surface
//! (anny's `cavities` vertex list). A body scanner sees neither: it records the front of the
//! eyes and closed lips. Left as they are, the sockets become 2–3 cm deep pits in every
//! synthetic body, a feature no real scan has, and the pupil landmark lies at the back of the
//! socket instead of in front of the eye. [`Openings::close`] replaces each cavity by the
//! harmonic membrane spanned by its rim (the eyelid and lip edges): a discrete Tutte / uniform
//! Laplace fill (Tutte, "How to draw a graph", 1963), which on a disk-like region with a
//! nearly convex rim is a fold-free surface.

use glam::DVec3;

/// The cavities of a surface and how to close them.
#[derive(Debug, Clone, Default)]
pub struct Openings {
    /// Cavity vertices in a fixed order.
    inner: Vec<u32>,
    /// Each inner vertex's one-ring neighbours (surface vertex indices).
    neighbours: Vec<Vec<u32>>,
    /// For each inner vertex, its cavity (index into `rims`).
    component: Vec<u32>,
    /// Rim vertices of each component.
    rims: Vec<Vec<u32>>,
}

/// Gauss–Seidel sweeps at most; the fill stops earlier when no vertex moves more than
/// [`TOLERANCE`] × the rim's size in a sweep.
const MAX_SWEEPS: usize = 4000;
/// Relative convergence tolerance of the fill.
const TOLERANCE: f64 = 1e-7;

impl Openings {
    /// The cavities among the vertices of `triangles` flagged in `cavity` (one flag per
    /// vertex), with the non-cavity vertices next to them as their rims. Components without
    /// a rim (a closed cavity surface on its own) are left alone.
    pub fn new(triangles: &[[u32; 3]], cavity: &[bool]) -> Openings {
        let n = cavity.len();
        let nbrs = bodymark_mesh::topology::vertex_neighbours(triangles, n);
        let mut comp = vec![u32::MAX; n];
        let mut out = Openings::default();
        for s in 0..n {
            if !cavity[s] || comp[s] != u32::MAX {
                continue;
            }
            // a rimless component is skipped without taking an id: its vertices keep `c` as
            // a visited mark only, and the next component reuses it
            let c = out.rims.len() as u32;
            let mut members = Vec::new();
            let mut rim = Vec::new();
            let mut stack = vec![s];
            comp[s] = c;
            while let Some(v) = stack.pop() {
                members.push(v as u32);
                for &u in &nbrs[v] {
                    let u = u as usize;
                    if cavity[u] {
                        if comp[u] == u32::MAX {
                            comp[u] = c;
                            stack.push(u);
                        }
                    } else {
                        rim.push(u as u32);
                    }
                }
            }
            rim.sort_unstable();
            rim.dedup();
            if rim.is_empty() {
                continue;
            }
            members.sort_unstable();
            for v in members {
                out.inner.push(v);
                out.neighbours.push(nbrs[v as usize].clone());
                out.component.push(c);
            }
            out.rims.push(rim);
        }
        out
    }

    /// Number of cavity vertices that [`Openings::close`] moves.
    pub fn inner_count(&self) -> usize {
        self.inner.len()
    }

    /// Number of cavities (connected, with a rim).
    pub fn cavity_count(&self) -> usize {
        self.rims.len()
    }

    /// Move every cavity vertex of `positions` onto the harmonic membrane of its rim: each
    /// ends at the mean of its neighbours, the rim held fixed (uniform-weight Laplace
    /// equation, solved by Gauss–Seidel from the rim's centroid). Deterministic.
    pub fn close(&self, positions: &mut [DVec3]) {
        if self.inner.is_empty() {
            return;
        }
        let mut size = 0.0f64;
        for rim in &self.rims {
            let c = rim.iter().map(|&v| positions[v as usize]).sum::<DVec3>() / rim.len() as f64;
            for &v in rim {
                size = size.max((positions[v as usize] - c).length());
            }
        }
        for (k, &v) in self.inner.iter().enumerate() {
            let rim = &self.rims[self.component[k] as usize];
            positions[v as usize] =
                rim.iter().map(|&r| positions[r as usize]).sum::<DVec3>() / rim.len() as f64;
        }
        let tol = TOLERANCE * size.max(f64::MIN_POSITIVE);
        for _ in 0..MAX_SWEEPS {
            let mut moved = 0.0f64;
            for (k, &v) in self.inner.iter().enumerate() {
                let nb = &self.neighbours[k];
                let m = nb.iter().map(|&u| positions[u as usize]).sum::<DVec3>() / nb.len() as f64;
                moved = moved.max((m - positions[v as usize]).length());
                positions[v as usize] = m;
            }
            if moved <= tol {
                break;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A pit in a flat grid: the cavity's vertices are pushed 1 deep; closing puts them back
    /// on the plane (the harmonic fill of a planar rim is planar) and inside the rim.
    #[test]
    fn a_pit_in_a_plane_is_closed_flat() {
        let n = 11usize;
        let idx = |i: usize, j: usize| (i * n + j) as u32;
        let mut tri = Vec::new();
        for i in 0..n - 1 {
            for j in 0..n - 1 {
                tri.push([idx(i, j), idx(i + 1, j), idx(i + 1, j + 1)]);
                tri.push([idx(i, j), idx(i + 1, j + 1), idx(i, j + 1)]);
            }
        }
        let flat: Vec<DVec3> = (0..n * n)
            .map(|k| DVec3::new((k / n) as f64, (k % n) as f64, 0.0))
            .collect();
        let cavity: Vec<bool> = flat
            .iter()
            .map(|p| (p.x - 5.0).abs() <= 2.0 && (p.y - 5.0).abs() <= 2.0)
            .collect();
        let mut p = flat.clone();
        for (k, q) in p.iter_mut().enumerate() {
            if cavity[k] {
                q.z = -1.0 - 0.1 * (k % 3) as f64;
            }
        }
        let o = Openings::new(&tri, &cavity);
        assert_eq!(o.cavity_count(), 1);
        assert_eq!(o.inner_count(), 25);
        o.close(&mut p);
        for (k, q) in p.iter().enumerate() {
            assert!(q.z.abs() < 1e-5, "vertex {k} left at depth {}", q.z);
            if cavity[k] {
                // uniform grid: the harmonic fill is the grid itself
                assert!((*q - flat[k]).length() < 1e-4, "vertex {k} at {q:?}");
            } else {
                assert_eq!(*q, flat[k], "a rim or outside vertex moved");
            }
        }
    }

    /// Two separate cavities are closed each by its own rim; a surface with no cavity is
    /// left as it was.
    #[test]
    fn cavities_are_closed_separately_and_nothing_else_moves() {
        let tri = vec![[0, 1, 2], [1, 3, 2], [4, 5, 6], [5, 7, 6]];
        let mut cavity = vec![false; 8];
        cavity[3] = true;
        cavity[7] = true;
        let o = Openings::new(&tri, &cavity);
        assert_eq!(o.cavity_count(), 2);
        let mut p: Vec<DVec3> = (0..8).map(|k| DVec3::splat(k as f64)).collect();
        o.close(&mut p);
        assert!((p[3] - (DVec3::splat(1.0) + DVec3::splat(2.0)) / 2.0).length() < 1e-9);
        assert!((p[7] - (DVec3::splat(5.0) + DVec3::splat(6.0)) / 2.0).length() < 1e-9);
        let none = Openings::new(&tri, &[false; 8]);
        let before = p.clone();
        none.close(&mut p);
        assert_eq!(p, before);
    }
}
