//! Exact queries on a single triangle: closest point (with barycentric coordinates) and
//! watertight ray intersection. Used by [`crate::bvh`] and available to other crates.

use glam::DVec3;

/// The point of triangle `(a, b, c)` closest to `p`, and its barycentric coordinates
/// `[wa, wb, wc]` (non-negative, summing to one; `wa·a + wb·b + wc·c` is the point).
///
/// Implements Ericson, *Real-Time Collision Detection* (2005), §5.1.5
/// "ClosestPtPointTriangle": Voronoi-region classification of `p` against the vertices,
/// edges and face. Degenerate (zero-area) triangles give a point on their longest edge.
pub fn closest_point_on_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> (DVec3, [f64; 3]) {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, [1.0, 0.0, 0.0]);
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (b, [0.0, 1.0, 0.0]);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (a + ab * v, [1.0 - v, v, 0.0]);
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (c, [0.0, 0.0, 1.0]);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (a + ac * w, [1.0 - w, 0.0, w]);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + (c - b) * w, [0.0, 1.0 - w, w]);
    }
    let sum = va + vb + vc;
    if sum.abs() <= f64::MIN_POSITIVE || !sum.is_finite() {
        // Degenerate triangle whose regions overlap: take the best of the three edges.
        return degenerate_closest(p, a, b, c);
    }
    let denom = 1.0 / sum;
    let v = vb * denom;
    let w = vc * denom;
    let u = 1.0 - v - w;
    (a * u + b * v + c * w, [u, v, w])
}

fn closest_on_segment(p: DVec3, a: DVec3, b: DVec3) -> (DVec3, f64) {
    let ab = b - a;
    let l2 = ab.length_squared();
    let t = if l2 > 0.0 {
        ((p - a).dot(ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + ab * t, t)
}

fn degenerate_closest(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> (DVec3, [f64; 3]) {
    let (q0, t0) = closest_on_segment(p, a, b);
    let (q1, t1) = closest_on_segment(p, b, c);
    let (q2, t2) = closest_on_segment(p, c, a);
    let cands = [
        (q0, [1.0 - t0, t0, 0.0]),
        (q1, [0.0, 1.0 - t1, t1]),
        (q2, [t2, 0.0, 1.0 - t2]),
    ];
    let mut best = cands[0];
    for c in &cands[1..] {
        if c.0.distance_squared(p) < best.0.distance_squared(p) {
            best = *c;
        }
    }
    best
}

/// A ray prepared for watertight intersection tests against many triangles.
///
/// Implements Woop, Benthin and Wald, "Watertight Ray/Triangle Intersection", *Journal of
/// Computer Graphics Techniques* 2(1), 2013, Fig. 1 (the ray is sheared so that it runs along
/// +z, then 2-D edge functions decide the hit). A ray through an edge or vertex shared by two
/// triangles hits at least one of them. Both faces of a triangle are hit.
#[derive(Debug, Clone, Copy)]
pub struct PreparedRay {
    origin: DVec3,
    kx: usize,
    ky: usize,
    kz: usize,
    sx: f64,
    sy: f64,
    sz: f64,
}

impl PreparedRay {
    /// Prepare the ray `origin + t·dir`. `None` when `dir` is zero or not finite.
    pub fn new(origin: DVec3, dir: DVec3) -> Option<Self> {
        if !dir.is_finite() || !origin.is_finite() || dir == DVec3::ZERO {
            return None;
        }
        let a = dir.abs();
        let kz = if a.x >= a.y && a.x >= a.z {
            0
        } else if a.y >= a.z {
            1
        } else {
            2
        };
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        if dir[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        Some(PreparedRay {
            origin,
            kx,
            ky,
            kz,
            sx: dir[kx] / dir[kz],
            sy: dir[ky] / dir[kz],
            sz: 1.0 / dir[kz],
        })
    }

    /// Intersect with triangle `(a, b, c)`: `Some((t, [wa, wb, wc]))` when the ray meets it
    /// at parameter `t` with `t_min < t <= t_max`.
    #[inline]
    pub fn intersect(
        &self,
        a: DVec3,
        b: DVec3,
        c: DVec3,
        t_min: f64,
        t_max: f64,
    ) -> Option<(f64, [f64; 3])> {
        let (kx, ky, kz) = (self.kx, self.ky, self.kz);
        let a = a - self.origin;
        let b = b - self.origin;
        let c = c - self.origin;
        let ax = a[kx] - self.sx * a[kz];
        let ay = a[ky] - self.sy * a[kz];
        let bx = b[kx] - self.sx * b[kz];
        let by = b[ky] - self.sy * b[kz];
        let cx = c[kx] - self.sx * c[kz];
        let cy = c[ky] - self.sy * c[kz];
        let u = cx * by - cy * bx;
        let v = ax * cy - ay * cx;
        let w = bx * ay - by * ax;
        if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
            return None;
        }
        let det = u + v + w;
        if det == 0.0 {
            return None;
        }
        let az = self.sz * a[kz];
        let bz = self.sz * b[kz];
        let cz = self.sz * c[kz];
        let t = (u * az + v * bz + w * cz) / det;
        if t.is_nan() || t <= t_min || t > t_max {
            return None;
        }
        let inv = 1.0 / det;
        Some((t, [u * inv, v * inv, w * inv]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Brute-force reference: minimise over a dense barycentric grid plus the exact edges.
    fn reference_distance(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> f64 {
        let mut best = f64::INFINITY;
        for (x, y) in [(a, b), (b, c), (c, a)] {
            best = best.min(closest_on_segment(p, x, y).0.distance(p));
        }
        // Interior: the orthogonal projection, when it falls inside.
        let n = (b - a).cross(c - a);
        if n.length_squared() > 0.0 {
            let q = p - n * ((p - a).dot(n) / n.length_squared());
            let inside = [(a, b), (b, c), (c, a)]
                .iter()
                .all(|&(x, y)| (y - x).cross(q - x).dot(n) >= 0.0);
            if inside {
                best = best.min(q.distance(p));
            }
        }
        best
    }

    #[test]
    fn closest_point_matches_reference_and_barycentrics_reproduce_it() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut r = || {
            DVec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            )
        };
        for _ in 0..20_000 {
            let (a, b, c, p) = (r(), r(), r(), r() * 2.0);
            let (q, w) = closest_point_on_triangle(p, a, b, c);
            assert!(w.iter().all(|&x| x >= -1e-12) && (w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            assert!((a * w[0] + b * w[1] + c * w[2]).distance(q) < 1e-12);
            let d = reference_distance(p, a, b, c);
            assert!(
                (q.distance(p) - d).abs() < 1e-12,
                "{} vs {d}",
                q.distance(p)
            );
        }
    }

    #[test]
    fn closest_point_on_degenerate_triangles() {
        let (a, b) = (DVec3::ZERO, DVec3::X);
        let (q, w) =
            closest_point_on_triangle(DVec3::new(0.5, 1.0, 0.0), a, b, DVec3::new(0.25, 0.0, 0.0));
        assert!(q.distance(DVec3::new(0.5, 0.0, 0.0)) < 1e-15, "{q}");
        assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        let (q, _) = closest_point_on_triangle(DVec3::ONE, a, a, a);
        assert_eq!(q, a);
    }

    #[test]
    fn ray_hits_are_watertight_across_a_shared_edge() {
        // Two triangles sharing the diagonal of the unit square; rays exactly through the
        // diagonal and the shared vertices must hit at least one of them.
        let (p0, p1, p2, p3) = (DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y);
        for k in 0..=100 {
            let s = k as f64 / 100.0;
            let o = DVec3::new(s, s, 1.0);
            let ray = PreparedRay::new(o, DVec3::NEG_Z).unwrap();
            let h0 = ray.intersect(p0, p1, p2, 0.0, 10.0);
            let h1 = ray.intersect(p0, p2, p3, 0.0, 10.0);
            assert!(h0.is_some() || h1.is_some(), "missed at s = {s}");
            for (t, w) in h0.into_iter().chain(h1) {
                assert!((t - 1.0).abs() < 1e-15);
                assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn ray_matches_moller_trumbore_on_random_cases() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut r = || {
            DVec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            )
        };
        let mut hits = 0;
        for _ in 0..20_000 {
            let (a, b, c, o, jitter) = (r(), r(), r(), r() * 2.0, r());
            // Aim near the triangle so that about half of the rays hit.
            let d = (a + b + c) / 3.0 + jitter * 0.5 - o;
            // Möller–Trumbore (1997) as an independent reference.
            let e1 = b - a;
            let e2 = c - a;
            let pv = d.cross(e2);
            let det = e1.dot(pv);
            if det.abs() < 1e-6 {
                continue; // nearly parallel: both answers are fragile
            }
            let reference = {
                let tv = o - a;
                let u = tv.dot(pv) / det;
                let qv = tv.cross(e1);
                let v = d.dot(qv) / det;
                let t = e2.dot(qv) / det;
                (u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t > 0.0 && t <= 5.0)
                    .then_some((t, [1.0 - u - v, u, v]))
            };
            let got = PreparedRay::new(o, d).unwrap().intersect(a, b, c, 0.0, 5.0);
            match (got, reference) {
                (Some((t, w)), Some((tr, wr))) => {
                    hits += 1;
                    assert!((t - tr).abs() < 1e-9 * (1.0 + tr), "{t} vs {tr}");
                    for k in 0..3 {
                        assert!((w[k] - wr[k]).abs() < 1e-8);
                    }
                }
                (None, None) => {}
                // Only grazing cases may differ.
                (g, r) => {
                    let w = g.or(r).unwrap().1;
                    assert!(w.iter().any(|&x| x.abs() < 1e-7), "{g:?} vs {r:?}");
                }
            }
        }
        assert!(hits > 5000, "too few hits to test anything: {hits}");
        assert!(PreparedRay::new(DVec3::ZERO, DVec3::ZERO).is_none());
    }
}
