//! The tape-measure contour of a section: the convex hull of its points in the section
//! plane. A tape pulled taut around a body part spans its hollows (between the buttocks, over
//! the spine, under the breasts) and follows its convex bulges, which is the planar convex
//! hull; its length is the girth.

use bodymark_mesh::DVec3;

/// The convex hull of 2-D points by Andrew's monotone chain (Andrew 1979, "Another efficient
/// algorithm for convex hulls in two dimensions"): indices of the hull's corners in
/// counter-clockwise order, collinear points left out. Fewer than three distinct points give
/// what there is (0, 1 or 2 indices).
pub fn convex_hull(points: &[[f64; 2]]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..points.len())
        .filter(|&i| points[i][0].is_finite() && points[i][1].is_finite())
        .collect();
    idx.sort_by(|&a, &b| {
        points[a][0]
            .total_cmp(&points[b][0])
            .then(points[a][1].total_cmp(&points[b][1]))
    });
    idx.dedup_by(|a, b| points[*a] == points[*b]);
    if idx.len() < 3 {
        return idx;
    }
    let cross = |o: usize, a: usize, b: usize| {
        let (o, a, b) = (points[o], points[a], points[b]);
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut hull: Vec<usize> = Vec::with_capacity(idx.len() * 2);
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &usize>> = if pass == 0 {
            Box::new(idx.iter())
        } else {
            Box::new(idx.iter().rev())
        };
        for &i in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], i) <= 0.0
            {
                hull.pop();
            }
            hull.push(i);
        }
        hull.pop();
    }
    hull
}

/// Perimeter of the closed polygon through `points[hull[0]], points[hull[1]], …`.
pub fn perimeter(points: &[[f64; 2]], hull: &[usize]) -> f64 {
    if hull.len() < 2 {
        return 0.0;
    }
    let d = |a: [f64; 2], b: [f64; 2]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
    let mut s = 0.0;
    for k in 0..hull.len() {
        s += d(points[hull[k]], points[hull[(k + 1) % hull.len()]]);
    }
    s // two corners: there and back, a flat section's tape is twice its width
}

/// The points of a 3-D planar set in the plane's coordinates `(p·u, p·v)`.
pub fn to_plane(points: &[DVec3], u: DVec3, v: DVec3) -> Vec<[f64; 2]> {
    points.iter().map(|p| [p.dot(u), p.dot(v)]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hull_of_a_star_is_its_outer_ring() {
        // 12-point star: outer radius 2 at even k, inner radius 1 at odd k, plus the centre
        let mut pts: Vec<[f64; 2]> = (0..12)
            .map(|k| {
                let a = k as f64 * std::f64::consts::PI / 6.0;
                let r = if k % 2 == 0 { 2.0 } else { 1.0 };
                [r * a.cos(), r * a.sin()]
            })
            .collect();
        pts.push([0.0, 0.0]);
        let h = convex_hull(&pts);
        assert_eq!(h.len(), 6);
        assert!(h.iter().all(|&i| i % 2 == 0 && i < 12));
        // counter-clockwise: positive signed area
        let area: f64 = (0..h.len())
            .map(|k| {
                let (a, b) = (pts[h[k]], pts[h[(k + 1) % h.len()]]);
                a[0] * b[1] - a[1] * b[0]
            })
            .sum::<f64>()
            / 2.0;
        assert!((area - 6.0 * 3f64.sqrt()).abs() < 1e-12, "{area}");
        // a regular hexagon of circumradius 2 has perimeter 12
        assert!((perimeter(&pts, &h) - 12.0).abs() < 1e-12);
    }

    #[test]
    fn degenerate_inputs() {
        assert!(convex_hull(&[]).is_empty());
        assert_eq!(convex_hull(&[[1.0, 1.0], [1.0, 1.0]]).len(), 1);
        let line = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]];
        let h = convex_hull(&line);
        assert_eq!(h.len(), 2);
        assert!((perimeter(&line, &h) - 4.0).abs() < 1e-12);
        assert!(convex_hull(&[[f64::NAN, 0.0], [0.0, 0.0]]).len() == 1);
    }
}
