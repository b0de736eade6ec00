//! Normals of a point cloud: the least-variance direction of each point's neighbourhood, made
//! consistent by propagation along a minimum spanning tree (Hoppe et al. 1992, "Surface
//! reconstruction from unorganized points", §3.3–3.4), and turned outward per component.

use bodymark_mesh::orient::sym_eigen3;
use bodymark_mesh::{DMat3, DVec3};
use rayon::prelude::*;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// The unoriented normal of every point: the eigenvector of the smallest eigenvalue of the
/// covariance of the point and its `k` nearest neighbours (Hoppe et al. 1992, §3.2). A point
/// whose neighbourhood has no spread gets `+z`.
pub fn estimate_normals(points: &[DVec3], nbrs: &[Vec<(usize, f64)>]) -> Vec<DVec3> {
    points
        .par_iter()
        .zip(nbrs.par_iter())
        .map(|(&p, nb)| {
            let n = (nb.len() + 1) as f64;
            let mean = (nb.iter().map(|&(j, _)| points[j]).sum::<DVec3>() + p) / n;
            let mut cov = DMat3::ZERO;
            for q in nb.iter().map(|&(j, _)| points[j]).chain(std::iter::once(p)) {
                let d = q - mean;
                cov += DMat3::from_cols(d * d.x, d * d.y, d * d.z);
            }
            let (vals, vecs) = sym_eigen3(cov / n);
            if vals[0] <= 0.0 || !vecs[2].is_finite() {
                DVec3::Z
            } else {
                vecs[2].normalize_or(DVec3::Z)
            }
        })
        .collect()
}

/// The cost of propagating an orientation along the edge `i`–`j`: low when the normals are
/// parallel (Hoppe's `1 − |nᵢ·nⱼ|`) and the edge lies in both tangent planes, so that the
/// tree does not jump across a thin part (two sides of a finger, touching thighs), where the
/// normals are parallel but must point apart.
fn edge_cost(pi: DVec3, ni: DVec3, pj: DVec3, nj: DVec3) -> f64 {
    let e = (pj - pi).normalize_or_zero();
    (1.0 - ni.dot(nj).abs()) + ni.dot(e).abs() + nj.dot(e).abs()
}

/// Make `normals` consistent: propagate the orientation along the minimum spanning tree of
/// the neighbourhood graph (edge cost [`edge_cost`]), each connected component rooted at its
/// point farthest from the cloud's centroid, whose normal is turned outward (a farthest point
/// lies on the convex hull, where outward is away from the centroid). Returns how many normals
/// were flipped.
pub fn orient_normals(
    points: &[DVec3],
    normals: &mut [DVec3],
    nbrs: &[Vec<(usize, f64)>],
) -> usize {
    orient_with(points, normals, nbrs, edge_cost)
}

/// [`orient_normals`] with another edge cost.
fn orient_with(
    points: &[DVec3],
    normals: &mut [DVec3],
    nbrs: &[Vec<(usize, f64)>],
    cost: impl Fn(DVec3, DVec3, DVec3, DVec3) -> f64,
) -> usize {
    let n = points.len();
    if n == 0 {
        return 0;
    }
    // Symmetric adjacency: the k-nearest relation is not symmetric.
    let mut adj: Vec<Vec<u32>> = nbrs
        .iter()
        .map(|nb| nb.iter().map(|&(j, _)| j as u32).collect())
        .collect();
    for (i, nb) in nbrs.iter().enumerate() {
        for &(j, _) in nb {
            if !nbrs[j].iter().any(|&(k, _)| k == i) {
                adj[j].push(i as u32);
            }
        }
    }
    let centroid = points.iter().sum::<DVec3>() / n as f64;
    // Roots in order of distance from the centroid, farthest first (deterministic ties).
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| {
        let (da, db) = (
            (points[a] - centroid).length_squared(),
            (points[b] - centroid).length_squared(),
        );
        db.total_cmp(&da).then(a.cmp(&b))
    });
    let mut done = vec![false; n];
    let mut flips = 0;
    let mut heap: BinaryHeap<Reverse<(u64, u32, u32)>> = BinaryHeap::new();
    for &root in &order {
        if done[root] {
            continue;
        }
        if normals[root].dot(points[root] - centroid) < 0.0 {
            normals[root] = -normals[root];
            flips += 1;
        }
        done[root] = true;
        let push = |heap: &mut BinaryHeap<_>, i: usize, normals: &[DVec3], done: &[bool]| {
            for &j in &adj[i] {
                let j = j as usize;
                if !done[j] {
                    let c = cost(points[i], normals[i], points[j], normals[j]);
                    // Costs are non-negative: their bits order like the values.
                    heap.push(Reverse((c.max(0.0).to_bits(), j as u32, i as u32)));
                }
            }
        };
        push(&mut heap, root, normals, &done);
        while let Some(Reverse((_, j, parent))) = heap.pop() {
            let (j, parent) = (j as usize, parent as usize);
            if done[j] {
                continue;
            }
            done[j] = true;
            if normals[j].dot(normals[parent]) < 0.0 {
                normals[j] = -normals[j];
                flips += 1;
            }
            push(&mut heap, j, normals, &done);
        }
    }
    flips
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::PointIndex;

    /// Points on a sphere with their exact outward normals.
    fn sphere(n: usize) -> (Vec<DVec3>, Vec<DVec3>) {
        let pts = crate::testing::fibonacci_sphere(n);
        (pts.clone(), pts)
    }

    #[test]
    fn sphere_normals_are_radial_and_outward() {
        let (pts, truth) = sphere(3000);
        let index = PointIndex::new(&pts).unwrap();
        let nb = index.neighbourhoods(&pts, 12);
        let mut n = estimate_normals(&pts, &nb);
        let worst_unoriented = n
            .iter()
            .zip(&truth)
            .map(|(a, b)| a.dot(*b).abs())
            .fold(1.0, f64::min);
        assert!(worst_unoriented > 0.99, "{worst_unoriented}");
        orient_normals(&pts, &mut n, &nb);
        let inward = n
            .iter()
            .zip(&truth)
            .filter(|(a, b)| a.dot(**b) < 0.0)
            .count();
        assert_eq!(inward, 0);
    }

    #[test]
    fn a_thin_disc_keeps_its_two_sides_apart() {
        // A flat ellipsoid (a thin part, like a hand): the tree must go round the rim, not
        // across the thickness, or one face would point inward.
        let (a, c) = (1.0, 0.06);
        let (unit, _) = sphere(6000);
        let pts: Vec<DVec3> = unit
            .iter()
            .map(|p| DVec3::new(a * p.x, a * p.y, c * p.z))
            .collect();
        let truth: Vec<DVec3> = unit
            .iter()
            .map(|p| DVec3::new(p.x / a, p.y / a, p.z / c).normalize())
            .collect();
        let index = PointIndex::new(&pts).unwrap();
        let nb = index.neighbourhoods(&pts, 12);
        let mut n = estimate_normals(&pts, &nb);
        orient_normals(&pts, &mut n, &nb);
        // Inward among the normals that are well defined (not on the sharp rim, where the
        // neighbourhood's least-variance direction is not the normal).
        let inward_of = |n: &[DVec3]| {
            n.iter()
                .zip(&truth)
                .filter(|(a, b)| a.dot(**b) < -0.5)
                .count()
        };
        let inward = inward_of(&n);
        assert!(inward * 200 < pts.len(), "{inward} of {} inward", pts.len());
        // Without the tangent-plane terms the tree crosses the thickness.
        let mut naive = estimate_normals(&pts, &nb);
        orient_with(&pts, &mut naive, &nb, |_, ni, _, nj| 1.0 - ni.dot(nj).abs());
        let inward_naive = inward_of(&naive);
        assert!(inward_naive > inward, "{inward_naive} vs {inward}");
    }
}
