//! The implicit surface of oriented points: Kolluri's implicit moving least squares (IMLS,
//! Kolluri 2008, "Provably good moving least squares", Eq. 1; Shen et al. 2004),
//! `f(x) = Σᵢ φᵢ(x) nᵢ·(x − pᵢ) / Σᵢ φᵢ(x)` with Gaussian weights `φᵢ(x) = exp(−|x − pᵢ|²/h²)`,
//! sampled on the nodes of a sparse grid near the points and contoured by marching
//! tetrahedra (Doi & Koide 1991) on the Kuhn split of each cube (six tetrahedra about the
//! main diagonal, the same on shared faces, so the surface has no cracks). Outside is
//! where `f > 0`.

use crate::knn::PointIndex;
use bodymark_mesh::DVec3;
use rayon::prelude::*;
use std::collections::HashMap;

/// A grid node `(i, j, k)` packed in 63 bits (21 per axis, offset so that negative indices
/// fit).
type Key = u64;

const OFF: i64 = 1 << 20;

fn pack(i: i64, j: i64, k: i64) -> Key {
    (((i + OFF) as u64) << 42) | (((j + OFF) as u64) << 21) | ((k + OFF) as u64)
}

fn unpack(key: Key) -> [i64; 3] {
    let m = (1u64 << 21) - 1;
    [
        ((key >> 42) & m) as i64 - OFF,
        ((key >> 21) & m) as i64 - OFF,
        (key & m) as i64 - OFF,
    ]
}

/// The contouring's settings, in the cloud's units.
#[derive(Debug, Clone, Copy)]
pub struct ImplicitSettings {
    /// The grid's cell side.
    pub cell: f64,
    /// The Gaussian weights' radius `h`.
    pub radius: f64,
    /// Nodes are sampled within this distance of a point (the band the surface can be in).
    pub band: f64,
    /// Neighbours weighed per node (the nearest ones within `3h`).
    pub neighbours: usize,
}

/// The IMLS value at `x` from the points near it, or `None` when no point is within `3h`.
/// Only the points whose normals agree with the nearest point's (`nⱼ·n₀ > 0`) are weighed,
/// so that two surfaces closer than the kernel (a hand by the thigh, the sides of a thin
/// part) do not blend into one, in the manner of robust IMLS (Öztireli, Guennebaud & Gross
/// 2009, "Feature preserving point set surfaces based on non-linear kernel regression",
/// Eq. 10, with a 0/1 weight on the normals).
pub fn imls(
    x: DVec3,
    points: &[DVec3],
    normals: &[DVec3],
    index: &PointIndex,
    s: &ImplicitSettings,
) -> Option<f64> {
    let h2 = s.radius * s.radius;
    let cut = 3.0 * s.radius;
    let (mut num, mut den) = (0.0, 0.0);
    let mut first: Option<DVec3> = None;
    for (j, d) in index.nearest_k(x, s.neighbours) {
        if d > cut {
            break;
        }
        let n0 = *first.get_or_insert(normals[j]);
        if normals[j].dot(n0) <= 0.0 {
            continue;
        }
        let w = (-(d * d) / h2).exp();
        num += w * normals[j].dot(x - points[j]);
        den += w;
    }
    (den > 1e-300).then(|| num / den)
}

/// The two corners of each of the six tetrahedra of the Kuhn split of the unit cube besides
/// corners 0 = (0,0,0) and 7 = (1,1,1): the paths 0 → a → b → 7 along the axes.
const KUHN: [[usize; 2]; 6] = [[1, 3], [1, 5], [2, 3], [2, 6], [4, 5], [4, 6]];

/// Corner `c` (bits x, y, z) of the cube at `base`.
fn corner(base: [i64; 3], c: usize) -> [i64; 3] {
    [
        base[0] + (c & 1) as i64,
        base[1] + ((c >> 1) & 1) as i64,
        base[2] + ((c >> 2) & 1) as i64,
    ]
}

/// A contoured surface: positions and triangles oriented outward (toward `f > 0`).
pub struct Contour {
    /// Vertex positions (one per grid edge the surface crosses).
    pub positions: Vec<DVec3>,
    /// Triangles.
    pub faces: Vec<[u32; 3]>,
}

/// Sample `f` on the nodes of the cubes near `points` and contour its zero set.
pub fn contour(
    points: &[DVec3],
    normals: &[DVec3],
    index: &PointIndex,
    s: &ImplicitSettings,
) -> Contour {
    let c = s.cell;
    let reach = (s.band / c).ceil() as i64;
    // Grid indices from the cloud's own corner, so that far-off coordinates (a georeferenced
    // scan) do not overflow the packed keys.
    let origin = points
        .iter()
        .fold(DVec3::splat(f64::INFINITY), |m, p| m.min(*p));
    // The nodes near some point: the cells holding points, dilated.
    let mut cells: Vec<Key> = points
        .iter()
        .map(|p| {
            let q = *p - origin;
            pack(
                (q.x / c).floor() as i64,
                (q.y / c).floor() as i64,
                (q.z / c).floor() as i64,
            )
        })
        .collect();
    cells.par_sort_unstable();
    cells.dedup();
    let mut keys: Vec<Key> = Vec::with_capacity(cells.len() * 27);
    for &cell in &cells {
        let g = unpack(cell);
        for i in -reach..=reach + 1 {
            for j in -reach..=reach + 1 {
                for k in -reach..=reach + 1 {
                    keys.push(pack(g[0] + i, g[1] + j, g[2] + k));
                }
            }
        }
    }
    keys.par_sort_unstable();
    keys.dedup();
    let node_pos = |k: Key| {
        let [i, j, l] = unpack(k);
        origin + DVec3::new(i as f64 * c, j as f64 * c, l as f64 * c)
    };
    // Values, where a point is within the band.
    let values: Vec<f64> = keys
        .par_iter()
        .map(|&k| {
            let x = node_pos(k);
            if index.nearest(x).1 > s.band {
                return f64::NAN;
            }
            imls(x, points, normals, index, s).unwrap_or(f64::NAN)
        })
        .collect();
    let value_of: HashMap<Key, f64> = keys
        .iter()
        .zip(&values)
        .filter(|(_, v)| v.is_finite())
        .map(|(&k, &v)| (k, v))
        .collect();

    let mut positions: Vec<DVec3> = Vec::new();
    let mut faces: Vec<[u32; 3]> = Vec::new();
    let mut edge_vertex: HashMap<(Key, Key), u32> = HashMap::new();
    // Cubes whose 8 corners all have values: every node is a cube's lowest corner once.
    for &k in &keys {
        let base = unpack(k);
        let mut cv = [0.0; 8];
        let mut ck = [0u64; 8];
        let mut complete = true;
        for (ci, (v, key)) in cv.iter_mut().zip(ck.iter_mut()).enumerate() {
            let [i, j, l] = corner(base, ci);
            *key = pack(i, j, l);
            match value_of.get(key) {
                Some(&x) => *v = x,
                None => {
                    complete = false;
                    break;
                }
            }
        }
        if !complete {
            continue;
        }
        let inside = cv.iter().filter(|&&v| v < 0.0).count();
        if inside == 0 || inside == 8 {
            continue;
        }
        for [a, b] in KUHN {
            let tet = [0, a, b, 7];
            march_tet(
                tet,
                &cv,
                &ck,
                &node_pos,
                &mut positions,
                &mut faces,
                &mut edge_vertex,
            );
        }
    }
    Contour { positions, faces }
}

/// Contour one tetrahedron (corner numbers `tet` of a cube with values `cv` and node keys
/// `ck`), sharing the vertex of each crossed grid edge through `edge_vertex`.
fn march_tet(
    tet: [usize; 4],
    cv: &[f64; 8],
    ck: &[Key; 8],
    node_pos: &impl Fn(Key) -> DVec3,
    positions: &mut Vec<DVec3>,
    faces: &mut Vec<[u32; 3]>,
    edge_vertex: &mut HashMap<(Key, Key), u32>,
) {
    let inside: Vec<usize> = tet.iter().copied().filter(|&c| cv[c] < 0.0).collect();
    let outside: Vec<usize> = tet.iter().copied().filter(|&c| cv[c] >= 0.0).collect();
    if inside.is_empty() || outside.is_empty() {
        return;
    }
    let mut vertex = |a: usize, b: usize| -> u32 {
        let (ka, kb) = (ck[a], ck[b]);
        let key = if ka < kb { (ka, kb) } else { (kb, ka) };
        *edge_vertex.entry(key).or_insert_with(|| {
            let (fa, fb) = (cv[a], cv[b]);
            let t = (fa / (fa - fb)).clamp(0.0, 1.0);
            let (pa, pb) = (node_pos(ka), node_pos(kb));
            positions.push(pa + (pb - pa) * t);
            (positions.len() - 1) as u32
        })
    };
    // The direction the surface must face: from the inside corners to the outside ones.
    let centroid =
        |cs: &[usize]| cs.iter().map(|&c| node_pos(ck[c])).sum::<DVec3>() / cs.len() as f64;
    let outward = centroid(&outside) - centroid(&inside);
    let mut emit = |tri: [u32; 3], positions: &Vec<DVec3>| {
        let [p, q, r] = tri.map(|v| positions[v as usize]);
        let n = (q - p).cross(r - p);
        faces.push(if n.dot(outward) >= 0.0 {
            tri
        } else {
            [tri[0], tri[2], tri[1]]
        });
    };
    match (inside.len(), outside.len()) {
        (1, 3) | (3, 1) => {
            let (lone, others) = if inside.len() == 1 {
                (inside[0], &outside)
            } else {
                (outside[0], &inside)
            };
            let tri = [
                vertex(lone, others[0]),
                vertex(lone, others[1]),
                vertex(lone, others[2]),
            ];
            emit(tri, positions);
        }
        _ => {
            // Two and two: a quad across the four crossed edges, in cyclic order.
            let (i0, i1, o0, o1) = (inside[0], inside[1], outside[0], outside[1]);
            let v00 = vertex(i0, o0);
            let v01 = vertex(i0, o1);
            let v11 = vertex(i1, o1);
            let v10 = vertex(i1, o0);
            emit([v00, v01, v11], positions);
            emit([v00, v11, v10], positions);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_round_trip() {
        for p in [[0, 0, 0], [-5, 7, 123_456], [-(1 << 19), 1 << 19, -1]] {
            assert_eq!(unpack(pack(p[0], p[1], p[2])), p);
        }
    }

    #[test]
    fn a_sphere_of_points_contours_to_a_closed_sphere() {
        // Fibonacci points on the unit sphere with radial normals.
        let n = 4000;
        let pts = crate::testing::fibonacci_sphere(n);
        let index = PointIndex::new(&pts).unwrap();
        let spacing = (4.0 * std::f64::consts::PI / n as f64).sqrt();
        let s = ImplicitSettings {
            cell: spacing,
            radius: 2.0 * spacing,
            band: 2.5 * spacing,
            neighbours: 24,
        };
        let c = contour(&pts, &pts, &index, &s);
        let mesh = bodymark_mesh::Mesh::new(c.positions, c.faces).unwrap();
        // Closed and outward: no boundary edge, Euler characteristic 2, volume ≈ 4π/3.
        let topo = bodymark_mesh::holes::boundary_loops(&mesh);
        assert!(topo.is_empty(), "{} boundary loops", topo.len());
        let v = mesh.signed_volume();
        let exact = 4.0 * std::f64::consts::PI / 3.0;
        assert!((v - exact).abs() / exact < 0.02, "{v} vs {exact}");
        let worst = mesh
            .positions
            .iter()
            .map(|p| (p.length() - 1.0).abs())
            .fold(0.0, f64::max);
        assert!(worst < 0.2 * spacing, "{worst} vs spacing {spacing}");
    }
}
