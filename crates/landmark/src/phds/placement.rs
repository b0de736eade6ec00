//! Landmark placement from a per-vertex score field, continuous in the field and the mesh.
//!
//! The regressors' field is piecewise constant (boosted trees) and is sampled on a working mesh
//! whose triangulation changes with the input, so its arg-max vertex is not a stable answer:
//! a plateau or two near-tied peaks let a noise far below the mesh resolution move the
//! arg-max by centimetres. Here the landmark is the *heaviest mode* of the field — the
//! candidate whose kernel-weighted mass of field above a floor is largest — refined by mean
//! shift to the local mode (Comaniciu & Meer, "Mean shift: a robust approach toward feature
//! space analysis", PAMI 2002, Eq. 17 and 20, with a biweight kernel). Masses are integrals
//! (vertex-area weighted), so they change continuously with the positions and the scores and
//! do not depend on how densely the surface is sampled.

use bodymark_mesh::triangle::closest_point_on_triangle;
use bodymark_mesh::{DVec3, Mesh, SurfacePoint};
use std::collections::HashMap;

/// Where a landmark goes and what the field says about it.
#[derive(Debug, Clone, PartialEq)]
pub struct Placement {
    /// The mean-shift mode (not exactly on the surface; see [`project_locally`]).
    pub position: DVec3,
    /// The candidate vertices inside the kernel at the mode (the seed when none is).
    pub support: Vec<u32>,
    /// The candidate vertex whose kernel mass was largest (the mode's seed).
    pub vertex: u32,
    /// The largest score of the field.
    pub peak: f64,
}

/// Placement parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlacementOptions {
    /// Kernel radius (in mesh units).
    pub radius: f64,
    /// Scores at or below `floor × peak` weigh nothing; above it they weigh `score − floor ×
    /// peak` times the vertex area.
    pub floor: f64,
    /// Only candidates scoring at least `seed_floor × peak` may seed the mode: among the
    /// near-tied peaks the heaviest wins, and a broad plateau of middling scores never beats a
    /// sharp peak.
    pub seed_floor: f64,
    /// Mean-shift iterations at most.
    pub iterations: usize,
}

/// Biweight kernel profile `(1 − (d/r)²)²` for `d < r`, else 0 (continuous with its first
/// derivative at `r`).
fn biweight(d2: f64, r2: f64) -> f64 {
    if d2 >= r2 {
        0.0
    } else {
        let t = 1.0 - d2 / r2;
        t * t
    }
}

/// A uniform grid of cell size `radius` over weighted points, for radius queries.
struct Grid {
    cell: f64,
    cells: HashMap<(i64, i64, i64), Vec<usize>>,
}

impl Grid {
    fn new(points: &[DVec3], cell: f64) -> Grid {
        let mut cells: HashMap<(i64, i64, i64), Vec<usize>> = HashMap::new();
        for (i, p) in points.iter().enumerate() {
            cells.entry(Self::key(*p, cell)).or_default().push(i);
        }
        Grid { cell, cells }
    }
    fn key(p: DVec3, cell: f64) -> (i64, i64, i64) {
        (
            (p.x / cell).floor() as i64,
            (p.y / cell).floor() as i64,
            (p.z / cell).floor() as i64,
        )
    }
    /// Indices of the points in the 27 cells around `p` (a superset of those within `cell`).
    fn near(&self, p: DVec3, mut f: impl FnMut(usize)) {
        let (x, y, z) = Self::key(p, self.cell);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(v) = self.cells.get(&(x + dx, y + dy, z + dz)) {
                        v.iter().for_each(|&i| f(i));
                    }
                }
            }
        }
    }
}

/// Place a landmark on the field `cand` (vertex, score) over the vertices `positions` with
/// lumped areas `areas` (`bodymark_spectral::mass::lumped_mass`): the heaviest mode, refined by mean shift (see the module docs).
/// `None` when `cand` is empty.
pub fn place(
    positions: &[DVec3],
    areas: &[f64],
    cand: &[(u32, f32)],
    options: &PlacementOptions,
) -> Option<Placement> {
    let peak = cand
        .iter()
        .map(|c| c.1 as f64)
        .fold(f64::NEG_INFINITY, f64::max);
    if !peak.is_finite() {
        return None;
    }
    let floor = if peak > 0.0 {
        options.floor * peak
    } else {
        peak - 1e-9
    };
    let pts: Vec<(u32, DVec3, f64, f64)> = cand
        .iter()
        .filter(|c| (c.1 as f64) > floor)
        .map(|&(v, p)| {
            let a = areas.get(v as usize).copied().unwrap_or(0.0).max(1e-300);
            (v, positions[v as usize], (p as f64 - floor) * a, p as f64)
        })
        .collect();
    let xs: Vec<DVec3> = pts.iter().map(|p| p.1).collect();
    let r = options.radius.max(1e-12);
    let r2 = r * r;
    let grid = Grid::new(&xs, r);
    // The heaviest mode's seed: the largest kernel mass; ties go to the lower vertex index.
    let seed_floor = if peak > 0.0 {
        options.seed_floor * peak
    } else {
        floor
    };
    let mut best = (f64::NEG_INFINITY, u32::MAX, 0usize);
    for (i, &(v, x, _, score)) in pts.iter().enumerate() {
        if score < seed_floor {
            continue;
        }
        let mut m = 0.0;
        grid.near(x, |j| {
            m += pts[j].2 * biweight((xs[j] - x).length_squared(), r2)
        });
        if m > best.0 || (m == best.0 && v < best.1) {
            best = (m, v, i);
        }
    }
    if best.1 == u32::MAX {
        return None;
    }
    let mut x = pts[best.2].1;
    let mut support = Vec::new();
    for _ in 0..options.iterations {
        let (mut acc, mut wsum) = (DVec3::ZERO, 0.0);
        grid.near(x, |j| {
            let w = pts[j].2 * biweight((xs[j] - x).length_squared(), r2);
            acc += xs[j] * w;
            wsum += w;
        });
        if !(wsum > 0.0) {
            break;
        }
        let next = acc / wsum;
        let moved = (next - x).length();
        x = next;
        if moved < 1e-6 * r {
            break;
        }
    }
    grid.near(x, |j| {
        if (xs[j] - x).length_squared() < r2 {
            support.push(pts[j].0);
        }
    });
    support.sort_unstable();
    if support.is_empty() {
        support.push(best.1);
    }
    Some(Placement {
        position: x,
        support,
        vertex: best.1,
        peak,
    })
}

/// The point of the faces around `support` (their incident faces, `faces_of` from
/// [`bodymark_mesh::topology::vertex_faces`]) closest to `x`: the mode put back on the surface it came from, never on a
/// nearby limb that a global closest-point query could pick.
pub fn project_locally(
    mesh: &Mesh,
    faces_of: &[Vec<u32>],
    support: &[u32],
    x: DVec3,
) -> Option<SurfacePoint> {
    let mut best: Option<(f64, SurfacePoint)> = None;
    let mut seen = std::collections::BTreeSet::new();
    for &v in support {
        for &f in faces_of.get(v as usize).map(Vec::as_slice).unwrap_or(&[]) {
            if !seen.insert(f) {
                continue;
            }
            let [a, b, c] = mesh.triangle(f as usize);
            let (q, bary) = closest_point_on_triangle(x, a, b, c);
            let d = (q - x).length_squared();
            if best.as_ref().is_none_or(|(bd, _)| d < *bd) {
                best = Some((d, SurfacePoint { face: f, bary }));
            }
        }
    }
    best.map(|b| b.1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::shapes;
    use bodymark_spectral::mass::lumped_mass;

    fn options(radius: f64) -> PlacementOptions {
        PlacementOptions {
            radius,
            floor: 0.5,
            seed_floor: 0.9,
            iterations: 30,
        }
    }

    /// A field with a Gaussian bump around `c` on a sphere's vertices.
    fn bump(mesh: &Mesh, c: DVec3, s: f64, h: f64) -> Vec<(u32, f32)> {
        mesh.positions
            .iter()
            .enumerate()
            .map(|(v, &x)| {
                (
                    v as u32,
                    (h * (-(x - c).length_squared() / (2.0 * s * s)).exp()) as f32,
                )
            })
            .collect()
    }

    #[test]
    fn finds_a_smooth_peak_between_vertices() {
        let mesh = shapes::icosphere(1.0, 4);
        let areas = lumped_mass(&mesh);
        // A peak direction between vertices.
        let c = DVec3::new(0.3, 0.5, 0.81).normalize();
        let field = bump(&mesh, c, 0.15, 1.0);
        let p = place(&mesh.positions, &areas, &field, &options(0.2)).unwrap();
        // The mode of the sampled bump, projected on the sphere, is at the peak (the
        // arg-max vertex is up to half an edge away: edge ≈ 0.077).
        let dir = p.position.normalize();
        assert!((dir - c).length() < 0.01, "{}", (dir - c).length());
        let argmax = field.iter().max_by(|a, b| a.1.total_cmp(&b.1)).unwrap().0;
        let arg_err = (mesh.positions[argmax as usize] - c).length();
        assert!(
            (dir - c).length() < arg_err,
            "mode no better than the arg-max"
        );
    }

    #[test]
    fn a_plateau_gives_its_centre_not_an_arbitrary_vertex() {
        let mesh = shapes::icosphere(1.0, 4);
        let areas = lumped_mass(&mesh);
        let c = DVec3::Z;
        // Flat top: every vertex within 0.3 of the pole scores exactly 1.
        let field: Vec<(u32, f32)> = mesh
            .positions
            .iter()
            .enumerate()
            .map(|(v, &x)| (v as u32, if (x - c).length() < 0.3 { 1.0 } else { 0.2 }))
            .collect();
        let p = place(&mesh.positions, &areas, &field, &options(0.4)).unwrap();
        assert!((p.position.normalize() - c).length() < 0.02);
    }

    #[test]
    fn the_heavier_of_two_near_tied_peaks_wins_and_small_changes_do_not_flip_it() {
        let mesh = shapes::icosphere(1.0, 4);
        let areas = lumped_mass(&mesh);
        let a = DVec3::X;
        let b = DVec3::Y;
        // Peak a is slightly higher but narrow; peak b is broad: b carries more mass.
        let mut field = bump(&mesh, a, 0.06, 1.0);
        let fb = bump(&mesh, b, 0.2, 0.97);
        for (f, g) in field.iter_mut().zip(&fb) {
            f.1 = f.1.max(g.1);
        }
        let p = place(&mesh.positions, &areas, &field, &options(0.25)).unwrap();
        assert!((p.position.normalize() - b).length() < 0.05);
        // Nudging scores by 1e-6 and positions by 1e-9 leaves the answer where it was.
        let nudged: Vec<(u32, f32)> = field
            .iter()
            .map(|&(v, s)| (v, s + 1e-6 * ((v % 7) as f32 - 3.0)))
            .collect();
        let moved: Vec<DVec3> = mesh
            .positions
            .iter()
            .enumerate()
            .map(|(i, &x)| x + DVec3::splat(1e-9 * ((i % 5) as f64 - 2.0)))
            .collect();
        let q = place(&moved, &areas, &nudged, &options(0.25)).unwrap();
        assert!((q.position - p.position).length() < 1e-4);
    }

    #[test]
    fn empty_field_and_areas() {
        assert!(place(&[], &[], &[], &options(1.0)).is_none());
        let mesh = shapes::icosphere(1.0, 1);
        let a = lumped_mass(&mesh);
        let total: f64 = a.iter().sum();
        assert!((total - mesh.area()).abs() < 1e-12);
    }
}
