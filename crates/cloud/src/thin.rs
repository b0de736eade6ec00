//! Cleaning and thinning a cloud before reconstruction: statistical outlier removal (Rusu et
//! al. 2008, "Towards 3D point cloud based object maps for household environments", §4: a
//! point whose mean distance to its neighbours is far above the cloud's is dropped) and
//! averaging on a voxel grid, which also averages out the scanner's noise.

use bodymark_mesh::DVec3;
use std::collections::HashMap;

/// Which points to keep: those whose mean distance to their neighbours (`nbrs`, from
/// [`crate::PointIndex::neighbourhoods`]) is at most the cloud's mean of that distance plus
/// `sigma` standard deviations.
pub fn statistical_inliers(nbrs: &[Vec<(usize, f64)>], sigma: f64) -> Vec<bool> {
    let means: Vec<f64> = nbrs
        .iter()
        .map(|nb| {
            if nb.is_empty() {
                f64::INFINITY
            } else {
                nb.iter().map(|&(_, d)| d).sum::<f64>() / nb.len() as f64
            }
        })
        .collect();
    let finite: Vec<f64> = means.iter().copied().filter(|m| m.is_finite()).collect();
    if finite.is_empty() {
        return vec![false; nbrs.len()];
    }
    let mu = finite.iter().sum::<f64>() / finite.len() as f64;
    let var = finite.iter().map(|m| (m - mu) * (m - mu)).sum::<f64>() / finite.len() as f64;
    let limit = mu + sigma * var.sqrt();
    means.iter().map(|&m| m <= limit).collect()
}

/// A cloud averaged on a voxel grid: one point per occupied voxel of side `voxel` (the mean
/// of its points) with the mean of their normals when given, and the number of points it
/// stands for. Voxels come in the order of their first point, so the result is deterministic.
pub struct Thinned {
    /// The averaged points.
    pub points: Vec<DVec3>,
    /// Their averaged (unit) normals, when the input had normals.
    pub normals: Option<Vec<DVec3>>,
    /// How many input points each stands for.
    pub counts: Vec<u32>,
}

/// Average `points` (and `normals`) on a grid of side `voxel` (> 0).
pub fn voxel_average(points: &[DVec3], normals: Option<&[DVec3]>, voxel: f64) -> Thinned {
    let mut slot: HashMap<[i64; 3], usize> = HashMap::with_capacity(points.len() / 2);
    let mut sum_p: Vec<DVec3> = Vec::new();
    let mut sum_n: Vec<DVec3> = Vec::new();
    let mut counts: Vec<u32> = Vec::new();
    for (i, p) in points.iter().enumerate() {
        let key = [
            (p.x / voxel).floor() as i64,
            (p.y / voxel).floor() as i64,
            (p.z / voxel).floor() as i64,
        ];
        let s = *slot.entry(key).or_insert_with(|| {
            sum_p.push(DVec3::ZERO);
            sum_n.push(DVec3::ZERO);
            counts.push(0);
            counts.len() - 1
        });
        sum_p[s] += *p;
        if let Some(n) = normals {
            // Normals of one voxel may disagree in sign only where the surface folds; align
            // each to the running sum before adding.
            let v = n[i];
            let aligned = if sum_n[s].dot(v) < 0.0 { -v } else { v };
            sum_n[s] += aligned;
        }
        counts[s] += 1;
    }
    let points = sum_p
        .iter()
        .zip(&counts)
        .map(|(p, &c)| *p / c as f64)
        .collect();
    let normals = normals.map(|_| sum_n.iter().map(|n| n.normalize_or(DVec3::Z)).collect());
    Thinned {
        points,
        normals,
        counts,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::PointIndex;

    #[test]
    fn far_points_are_outliers_and_the_grid_ones_are_not() {
        let mut pts = Vec::new();
        for i in 0..30 {
            for j in 0..30 {
                pts.push(DVec3::new(i as f64, j as f64, 0.0));
            }
        }
        let n_grid = pts.len();
        pts.push(DVec3::new(15.0, 15.0, 40.0));
        pts.push(DVec3::new(-50.0, 3.0, 2.0));
        let index = PointIndex::new(&pts).unwrap();
        let keep = statistical_inliers(&index.neighbourhoods(&pts, 8), 3.0);
        assert!(keep[..n_grid].iter().all(|&k| k));
        assert!(!keep[n_grid] && !keep[n_grid + 1]);
    }

    #[test]
    fn voxel_average_means_each_cell() {
        let pts = vec![
            DVec3::new(0.1, 0.1, 0.1),
            DVec3::new(0.3, 0.5, 0.9),
            DVec3::new(1.5, 0.2, 0.2),
        ];
        let nrm = vec![DVec3::Z, -DVec3::Z, DVec3::X];
        let t = voxel_average(&pts, Some(&nrm), 1.0);
        assert_eq!(t.counts, vec![2, 1]);
        assert!((t.points[0] - DVec3::new(0.2, 0.3, 0.5)).length() < 1e-12);
        assert!((t.points[1] - pts[2]).length() < 1e-12);
        let n = t.normals.unwrap();
        // The opposed normals of the first cell are aligned, not cancelled.
        assert!((n[0].abs() - DVec3::Z).length() < 1e-12);
        assert!((n[1] - DVec3::X).length() < 1e-12);
    }
}
