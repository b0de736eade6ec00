//! Garments that change a body's shape: a skirt, a dress or a long coat joins the legs into
//! one tube (as do legs pressed together in a scan), so the legs meet far from the crotch
//! (issue 22).
//!
//! [`legs_join`] measures it intrinsically, so it holds in any pose: the points as far from
//! one foot as from the other form the body's mid-line, and the nearest of them to the feet
//! is where the legs join — the crotch on a bare body, the hem of a skirt. Its distance
//! along the surface from the feet, as a share of the feet's distance to the head, is about
//! 0.5 on a bare body, 0.36–0.40 with a knee-length skirt and 0.25–0.31 with a mid-calf dress.

use crate::graph::MeshGraph;

/// Below this share of the feet-to-head distance the legs are taken to be joined. Measured
/// (`reports/clothes/`): bare synthetic bodies 0.45–0.54, SHREC'07's bodies 0.37–0.54,
/// knee-length skirts 0.36–0.40 (so most are not caught), mid-calf dresses 0.25–0.31.
pub const JOINED_LEGS_BELOW: f64 = 0.33;

/// Where the legs join, as a share of the geodesic distance from the feet to the head:
/// the smallest mean distance from the two feet on the set of points equidistant from them
/// (found on the graph's edges, where `foot_a − foot_b` changes sign, by linear
/// interpolation), divided by the mean of `head_a` and `head_b` (the head's distance from
/// each foot). `None` when the fields never meet or the head distance is not positive.
pub fn legs_join(
    graph: &MeshGraph,
    foot_a: &[f64],
    foot_b: &[f64],
    head_a: f64,
    head_b: f64,
) -> Option<f64> {
    let head = (head_a + head_b) / 2.0;
    if !(head > 0.0) || !head.is_finite() {
        return None;
    }
    let n = graph.len().min(foot_a.len()).min(foot_b.len());
    let mut best = f64::INFINITY;
    for u in 0..n {
        let du = foot_a[u] - foot_b[u];
        if !du.is_finite() {
            continue;
        }
        let (nb, _) = graph.ring(u);
        for &v in nb {
            let v = v as usize;
            if v >= n || v < u {
                continue;
            }
            let dv = foot_a[v] - foot_b[v];
            if !dv.is_finite() || (du > 0.0) == (dv > 0.0) && du != 0.0 {
                continue;
            }
            // where the difference crosses zero along the edge
            let t = if du == dv { 0.0 } else { du / (du - dv) };
            let t = t.clamp(0.0, 1.0);
            let mean = |f: &[f64]| f[u] + (f[v] - f[u]) * t;
            best = best.min((mean(foot_a) + mean(foot_b)) / 2.0);
        }
    }
    best.is_finite().then(|| best / head)
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::shapes::subdivided_box;
    use bodymark_mesh::{DVec3, Mesh};

    /// Two legs joined above `join` (stature 1): a tall thin box split from the bottom up to
    /// `join` by removing a slot of faces between the legs.
    fn legs(join: f64) -> Mesh {
        let b = subdivided_box(DVec3::new(-0.1, -0.02, 0.0), DVec3::new(0.1, 0.02, 1.0), 50);
        // cut the slot: faces whose centroid is within 1 cm of x = 0 below `join`
        let (m, _) = b.submesh(|f| {
            let [p, q, r] = b.triangle(f);
            let c = (p + q + r) / 3.0;
            !(c.x.abs() < 0.01 && c.z < join)
        });
        m
    }

    /// The lowest vertex on each side of the slot, and the top.
    fn fields(m: &Mesh) -> (MeshGraph, Vec<f64>, Vec<f64>, usize) {
        let g = MeshGraph::new(m);
        let pick = |side: f64| {
            (0..m.vertex_count())
                .filter(|&v| m.positions[v].x * side > 0.05)
                .min_by(|&a, &b| m.positions[a].z.total_cmp(&m.positions[b].z))
                .unwrap()
        };
        let (a, b) = (pick(1.0), pick(-1.0));
        let top = (0..m.vertex_count())
            .max_by(|&x, &y| m.positions[x].z.total_cmp(&m.positions[y].z))
            .unwrap();
        let fa = g.dijkstra(&[(a as u32, 0.0)], f64::INFINITY);
        let fb = g.dijkstra(&[(b as u32, 0.0)], f64::INFINITY);
        (g, fa, fb, top)
    }

    #[test]
    fn the_join_follows_the_slot() {
        let mut last = f64::INFINITY;
        for join in [0.5, 0.3, 0.15] {
            let m = legs(join);
            let (g, fa, fb, top) = fields(&m);
            let r = legs_join(&g, &fa, &fb, fa[top], fb[top]).unwrap();
            // the feet reach the join after about `join` plus the way round the leg's foot
            // (≤ 0.1); the head is about 1 away
            assert!(r > join * 0.8 && r < join + 0.15, "join {join}: {r}");
            assert!(r < last, "join {join}: {r} not below {last}");
            last = r;
        }
    }

    #[test]
    fn fields_that_never_meet_give_none() {
        let m = legs(0.3);
        let (g, fa, _, top) = fields(&m);
        let far: Vec<f64> = fa.iter().map(|d| d + 10.0).collect();
        // `far` is everywhere larger: no sign change
        assert_eq!(legs_join(&g, &fa, &far, fa[top], far[top]), None);
        assert_eq!(legs_join(&g, &fa, &fa.clone(), 0.0, 0.0), None);
    }
}
