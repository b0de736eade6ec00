//! Nearest-neighbour queries over a point set (kiddo's immutable k-d tree), shared by the
//! outlier filter, the normal estimator and the map back to the input points.

use crate::{Error, Result};
use bodymark_mesh::DVec3;
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use rayon::prelude::*;
use std::num::NonZeroUsize;

/// A k-d tree over a fixed set of points.
pub struct PointIndex {
    tree: ImmutableKdTree<f64, 3>,
    len: usize,
}

impl PointIndex {
    /// Index `points` (at least one, all finite).
    ///
    /// # Errors
    /// [`Error::Input`] when the tree cannot be built (no points, or more than it can number).
    pub fn new(points: &[DVec3]) -> Result<Self> {
        if points.is_empty() {
            return Err(Error::Input("there are no points".into()));
        }
        let entries: Vec<[f64; 3]> = points.iter().map(|p| p.to_array()).collect();
        let tree = ImmutableKdTree::new_from_slice(&entries)
            .map_err(|e| Error::Input(format!("cannot index the points: {e:?}")))?;
        Ok(Self {
            tree,
            len: points.len(),
        })
    }

    /// The number of indexed points.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the index holds no points.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The index of the point nearest to `p` and its distance.
    pub fn nearest(&self, p: DVec3) -> (usize, f64) {
        let r = self
            .tree
            .query(&p.to_array())
            .nearest_one::<SquaredEuclidean<f64>>()
            .execute();
        (r.item as usize, r.distance.sqrt())
    }

    /// The `k` nearest points to `p` (closest first, `p` itself included when indexed), as
    /// (index, distance) pairs.
    pub fn nearest_k(&self, p: DVec3, k: usize) -> Vec<(usize, f64)> {
        let Some(k) = NonZeroUsize::new(k.min(self.len)) else {
            return Vec::new();
        };
        self.tree
            .query(&p.to_array())
            .nearest_n::<SquaredEuclidean<f64>>(k)
            .execute()
            .into_iter()
            .map(|r| (r.item as usize, r.distance.sqrt()))
            .collect()
    }

    /// For every point of `points` (the indexed ones), its `k` nearest other points.
    pub fn neighbourhoods(&self, points: &[DVec3], k: usize) -> Vec<Vec<(usize, f64)>> {
        points
            .par_iter()
            .enumerate()
            .map(|(i, &p)| {
                self.nearest_k(p, k + 1)
                    .into_iter()
                    .filter(|&(j, _)| j != i)
                    .take(k)
                    .collect()
            })
            .collect()
    }
}

/// The median distance from a point to its nearest other point, over at most 4,096 evenly
/// chosen points: the sampling spacing of a cloud.
pub fn median_spacing(points: &[DVec3], index: &PointIndex) -> f64 {
    if points.len() < 2 {
        return 0.0;
    }
    let step = (points.len() / 4096).max(1);
    let mut d: Vec<f64> = (0..points.len())
        .step_by(step)
        .map(|i| {
            index
                .nearest_k(points[i], 2)
                .into_iter()
                .find(|&(j, _)| j != i)
                .map_or(0.0, |(_, d)| d)
        })
        .collect();
    d.retain(|&x| x > 0.0);
    if d.is_empty() {
        return 0.0;
    }
    d.sort_by(f64::total_cmp);
    d[d.len() / 2]
}
