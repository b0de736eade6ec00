//! Local tangent-plane Delaunay triangulations of point-cloud neighbourhoods (for
//! [`super::point_cloud_laplacian`]).

use crate::geometry::symmetric_eigen3;
use bodymark_mesh::DVec3;
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use rayon::prelude::*;
use std::num::NonZeroUsize;

/// For every point, the triangles of the 2-D Delaunay triangulation of its `k` nearest
/// neighbours (projected on the PCA tangent plane) that contain the point. Triangles are
/// returned as global index triples, once per local triangulation they appear in.
pub(crate) fn local_triangles(points: &[DVec3], k: usize) -> Vec<[u32; 3]> {
    let entries: Vec<[f64; 3]> = points.iter().map(|p| p.to_array()).collect();
    let tree: ImmutableKdTree<f64, 3> = ImmutableKdTree::new_from_slice(&entries).expect("kd-tree");
    let want = NonZeroUsize::new((k + 1).min(points.len())).expect("k >= 1");
    let per_point: Vec<Vec<[u32; 3]>> = (0..points.len())
        .into_par_iter()
        .map(|i| {
            let found = tree
                .query(&entries[i])
                .nearest_n::<SquaredEuclidean<f64>>(want)
                .execute();
            let c = points[i];
            let nbrs: Vec<u32> = found
                .iter()
                .map(|r| r.item)
                .filter(|&j| j as usize != i && (points[j as usize] - c).length_squared() > 0.0)
                .collect();
            if nbrs.len() < 2 {
                return Vec::new();
            }
            // PCA normal of the neighbourhood.
            let mean = (nbrs.iter().map(|&j| points[j as usize]).sum::<DVec3>() + c)
                / (nbrs.len() + 1) as f64;
            let mut cov = [[0.0; 3]; 3];
            for p in nbrs
                .iter()
                .map(|&j| points[j as usize])
                .chain(std::iter::once(c))
            {
                let d = (p - mean).to_array();
                for r in 0..3 {
                    for s in 0..3 {
                        cov[r][s] += d[r] * d[s];
                    }
                }
            }
            let (_, vecs) = symmetric_eigen3(cov);
            let t1 = DVec3::from_array(vecs[2]);
            let t2 = DVec3::from_array(vecs[1]);
            let mut pts2 = Vec::with_capacity(nbrs.len() + 1);
            pts2.push([0.0, 0.0]);
            for &j in &nbrs {
                let d = points[j as usize] - c;
                pts2.push([d.dot(t1), d.dot(t2)]);
            }
            delaunay_fan_of_first(&pts2)
                .into_iter()
                .map(|[a, b]| [i as u32, nbrs[a - 1], nbrs[b - 1]])
                .collect()
        })
        .collect();
    per_point.into_iter().flatten().collect()
}

/// Bowyer–Watson Delaunay triangulation of `pts` (2-D); returns, for every triangle incident to
/// point 0, its two other corners `[a, b]` (indices into `pts`, both ≥ 1).
fn delaunay_fan_of_first(pts: &[[f64; 2]]) -> Vec<[usize; 2]> {
    let n = pts.len();
    let scale = pts
        .iter()
        .fold(0.0f64, |m, p| m.max(p[0].abs()).max(p[1].abs()))
        .max(1e-300);
    // Work in normalised coordinates; super-triangle far outside.
    let mut p: Vec<[f64; 2]> = pts.iter().map(|q| [q[0] / scale, q[1] / scale]).collect();
    let big = 1e3;
    p.push([-big, -big]);
    p.push([big, -big]);
    p.push([0.0, big]);
    let mut tris: Vec<[usize; 3]> = vec![[n, n + 1, n + 2]];
    let mut edges: Vec<[usize; 2]> = Vec::new();
    let mut keep: Vec<[usize; 3]> = Vec::new();
    for i in 0..n {
        let q = p[i];
        edges.clear();
        keep.clear();
        for &t in &tris {
            if in_circumcircle(p[t[0]], p[t[1]], p[t[2]], q) {
                for e in [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]] {
                    // Boundary of the cavity: edges that appear once.
                    if let Some(pos) = edges.iter().position(|x| x[0] == e[1] && x[1] == e[0]) {
                        edges.swap_remove(pos);
                    } else {
                        edges.push(e);
                    }
                }
            } else {
                keep.push(t);
            }
        }
        std::mem::swap(&mut tris, &mut keep);
        for e in &edges {
            if orient(p[e[0]], p[e[1]], q) > 0.0 {
                tris.push([e[0], e[1], i]);
            }
        }
    }
    tris.iter()
        .filter(|t| t.contains(&0) && t.iter().all(|&v| v < n))
        .map(|t| {
            let k = t.iter().position(|&v| v == 0).unwrap();
            [t[(k + 1) % 3], t[(k + 2) % 3]]
        })
        .collect()
}

#[inline]
fn orient(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// Whether `d` lies strictly inside the circumcircle of the counter-clockwise triangle `abc`.
#[inline]
fn in_circumcircle(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let (adx, ady) = (a[0] - d[0], a[1] - d[1]);
    let (bdx, bdy) = (b[0] - d[0], b[1] - d[1]);
    let (cdx, cdy) = (c[0] - d[0], c[1] - d[1]);
    let det = (adx * adx + ady * ady) * (bdx * cdy - cdx * bdy)
        - (bdx * bdx + bdy * bdy) * (adx * cdy - cdx * ady)
        + (cdx * cdx + cdy * cdy) * (adx * bdy - bdx * ady);
    det > 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fan_of_a_regular_hexagon_centre() {
        let mut pts = vec![[0.0, 0.0]];
        for k in 0..6 {
            let a = std::f64::consts::TAU * k as f64 / 6.0 + 0.1;
            pts.push([a.cos(), a.sin()]);
        }
        // A far point that must not connect to the centre.
        pts.push([5.0, 0.3]);
        let fan = delaunay_fan_of_first(&pts);
        assert_eq!(fan.len(), 6);
        assert!(fan.iter().all(|e| e[0] != 7 && e[1] != 7));
    }
}
