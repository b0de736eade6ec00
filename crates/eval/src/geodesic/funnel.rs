//! Shortest path through a corridor of triangles: unfold the faces into the plane and pull the
//! path taut with the funnel algorithm.
//!
//! Implements the funnel algorithm of Lee & Preparata (1984), "Euclidean shortest paths in the
//! presence of rectilinear barriers", and Hershberger & Snoeyink (1994), "Computing minimum
//! length paths of a given homotopy class", in the "simple stupid funnel" form popularised by
//! Mononen (2010). A sequence of triangles in which each shares an edge (a *portal*) with the
//! next is isometric to a planar strip once unfolded, so the shortest path inside the corridor
//! is the shortest path in that strip: a polyline whose corners are corridor vertices.
//! Deviations from the papers: degenerate funnel sides (a side that collapses onto the apex, as
//! in a fan of faces around the apex vertex) are treated as unconstrained.

use super::Topology;
use bodymark_mesh::glam::DVec2;
use bodymark_mesh::{DVec3, Mesh};

/// `> 0` when `c` is to the left of the directed line `a → b`.
#[inline]
fn cross(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    (b - a).perp_dot(c - a)
}

/// A corner of a taut path: the path touches an end of portal `portal`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Corner {
    /// Index into the portal list.
    pub portal: usize,
    /// `true` for the portal's left end, `false` for its right end.
    pub left: bool,
}

/// Length of the shortest path from `start` to `end` that crosses every portal in order, and
/// the portal ends where it bends.
///
/// `portals[i] = (left, right)` as seen travelling from `start` towards `end`. `tol2` is the
/// squared distance under which two points count as equal. Returns `None` when the funnel
/// does not terminate (inconsistent portals).
pub(crate) fn funnel_length(
    start: DVec2,
    portals: &[(DVec2, DVec2)],
    end: DVec2,
    tol2: f64,
) -> Option<(f64, Vec<Corner>)> {
    let mut pts: Vec<(DVec2, DVec2)> = Vec::with_capacity(portals.len() + 2);
    pts.push((start, start));
    pts.extend_from_slice(portals);
    pts.push((end, end));
    let same = |a: DVec2, b: DVec2| (a - b).length_squared() <= tol2;

    let mut length = 0.0;
    let mut corners = Vec::new();
    let mut last = start;
    let (mut apex, mut left, mut right) = (start, start, start);
    let (mut apex_i, mut left_i, mut right_i) = (0usize, 0usize, 0usize);
    let mut i = 1;
    let mut guard = 0usize;
    let limit = 4 * pts.len() * pts.len() + 16;
    while i < pts.len() {
        guard += 1;
        if guard > limit {
            return None;
        }
        let (l, r) = pts[i];
        // Right side of the funnel.
        if cross(apex, right, r) >= 0.0 {
            if same(apex, right) || same(apex, left) || cross(apex, left, r) < 0.0 {
                right = r;
                right_i = i;
            } else if left_i > apex_i {
                // The right side crosses the left one: the left point is a corner.
                length += (left - last).length();
                corners.push(Corner {
                    portal: left_i - 1,
                    left: true,
                });
                last = left;
                apex = left;
                apex_i = left_i;
                left = apex;
                right = apex;
                right_i = apex_i;
                i = apex_i + 1;
                continue;
            }
        }
        // Left side of the funnel.
        if cross(apex, left, l) <= 0.0 {
            if same(apex, left) || same(apex, right) || cross(apex, right, l) > 0.0 {
                left = l;
                left_i = i;
            } else if right_i > apex_i {
                length += (right - last).length();
                corners.push(Corner {
                    portal: right_i - 1,
                    left: false,
                });
                last = right;
                apex = right;
                apex_i = right_i;
                left = apex;
                right = apex;
                left_i = apex_i;
                i = apex_i + 1;
                continue;
            }
        }
        i += 1;
    }
    length += (end - last).length();
    // The end point itself can be "pushed" as a corner when it closes the funnel.
    corners.retain(|c| c.portal < portals.len());
    Some((length, corners))
}

/// Barycentric coordinates of the point of the plane of `tri` nearest to `p`, or `None` for a
/// degenerate triangle.
pub(crate) fn barycentric(p: DVec3, tri: [DVec3; 3]) -> Option<[f64; 3]> {
    let v0 = tri[1] - tri[0];
    let v1 = tri[2] - tri[0];
    let v2 = p - tri[0];
    let d00 = v0.dot(v0);
    let d01 = v0.dot(v1);
    let d11 = v1.dot(v1);
    let d20 = v2.dot(v0);
    let d21 = v2.dot(v1);
    let den = d00 * d11 - d01 * d01;
    if den <= f64::EPSILON * d00 * d11 || den <= 0.0 {
        return None;
    }
    let v = (d11 * d20 - d01 * d21) / den;
    let w = (d00 * d21 - d01 * d20) / den;
    Some([1.0 - v - w, v, w])
}

/// The shortest path from `start` (a point of face `faces[0]`) to `end` (a point of the last
/// face) inside the corridor `faces`, where consecutive faces share an edge: its length and
/// the vertices it bends at, as `(portal index, vertex)` (portal `j` joins `faces[j]` and
/// `faces[j + 1]`). `None` when the corridor is degenerate (a zero-length edge, a zero-area
/// face, or two consecutive faces without a common edge); the caller then keeps its own
/// estimate.
pub(crate) fn corridor_path(
    mesh: &Mesh,
    topo: &Topology,
    faces: &[u32],
    start: DVec3,
    end: DVec3,
) -> Option<(f64, Vec<(usize, u32)>)> {
    let first = *faces.first()?;
    let last = *faces.last()?;
    if faces.len() == 1 {
        return Some(((end - start).length(), Vec::new()));
    }
    // 2-D corners of each corridor face, as (vertex id, position).
    let mut placed: Vec<[(u32, DVec2); 3]> = Vec::with_capacity(faces.len());
    let tri0 = mesh.faces[first as usize];
    let [a, b, c] = mesh.triangle(first as usize);
    let d = (b - a).length();
    if d <= 0.0 {
        return None;
    }
    let la = (c - a).length_squared();
    let lb = (c - b).length_squared();
    let x = (la - lb + d * d) / (2.0 * d);
    let y = (la - x * x).max(0.0).sqrt();
    placed.push([
        (tri0[0], DVec2::ZERO),
        (tri0[1], DVec2::new(d, 0.0)),
        (tri0[2], DVec2::new(x, y)),
    ]);
    let mut portals = Vec::with_capacity(faces.len() - 1);
    let mut portal_ids: Vec<(u32, u32)> = Vec::with_capacity(faces.len() - 1);
    let mut scale2: f64 = d * d;
    for j in 1..faces.len() {
        let (fp, fc) = (faces[j - 1], faces[j]);
        let shared = topo.face_edges[fp as usize]
            .iter()
            .find(|e| topo.face_edges[fc as usize].contains(e))?;
        let [u, w] = topo.edges[*shared as usize];
        let prev = placed[j - 1];
        let pos2 = |v: u32| prev.iter().find(|(id, _)| *id == v).map(|(_, p)| *p);
        let (u2, w2) = (pos2(u)?, pos2(w)?);
        let s2 = prev.iter().find(|(id, _)| *id != u && *id != w)?.1;
        let tri = mesh.faces[fc as usize];
        let xv = *tri.iter().find(|&&v| v != u && v != w)?;
        let (pu, pw, px) = (
            mesh.positions[u as usize],
            mesh.positions[w as usize],
            mesh.positions[xv as usize],
        );
        let d = (w2 - u2).length();
        if d <= 0.0 {
            return None;
        }
        let e = (w2 - u2) / d;
        let mut n = e.perp();
        if n.dot(s2 - u2) > 0.0 {
            n = -n;
        }
        let lu = (px - pu).length_squared();
        let lw = (px - pw).length_squared();
        let along = (lu - lw + d * d) / (2.0 * d);
        let h = (lu - along * along).max(0.0).sqrt();
        let x2 = u2 + e * along + n * h;
        scale2 = scale2.max(lu);
        let corner = |v: u32| {
            if v == u {
                u2
            } else if v == w {
                w2
            } else {
                x2
            }
        };
        let cur = [
            (tri[0], corner(tri[0])),
            (tri[1], corner(tri[1])),
            (tri[2], corner(tri[2])),
        ];
        let centroid = |f: &[(u32, DVec2); 3]| (f[0].1 + f[1].1 + f[2].1) / 3.0;
        let dir = centroid(&cur) - centroid(&prev);
        let mid = (u2 + w2) * 0.5;
        if dir.perp_dot(u2 - mid) > 0.0 {
            portals.push((u2, w2));
            portal_ids.push((u, w));
        } else {
            portals.push((w2, u2));
            portal_ids.push((w, u));
        }
        placed.push(cur);
    }
    let to2 = |f: u32, k: usize, p: DVec3| -> Option<DVec2> {
        let b = barycentric(p, mesh.triangle(f as usize))?;
        let q = placed[k];
        Some(q[0].1 * b[0] + q[1].1 * b[1] + q[2].1 * b[2])
    };
    let s2 = to2(first, 0, start)?;
    let e2 = to2(last, faces.len() - 1, end)?;
    let (length, corners) = funnel_length(s2, &portals, e2, scale2 * 1e-24)?;
    let corners = corners
        .into_iter()
        .map(|c| {
            let (l, r) = portal_ids[c.portal];
            (c.portal, if c.left { l } else { r })
        })
        .collect();
    Some((length, corners))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_corridor_gives_the_straight_line() {
        let p = |x: f64, y: f64| DVec2::new(x, y);
        // Portals across a horizontal strip 0 <= y <= 1, travelling in +x.
        let portals: Vec<_> = (1..5)
            .map(|i| (p(i as f64, 1.0), p(i as f64, 0.0)))
            .collect();
        let (l, c) = funnel_length(p(0.0, 0.5), &portals, p(5.0, 0.5), 1e-20).unwrap();
        assert!(c.is_empty());
        assert!((l - 5.0).abs() < 1e-12, "{l}");
    }

    #[test]
    fn path_bends_around_a_corner() {
        let p = |x: f64, y: f64| DVec2::new(x, y);
        // An L-shaped corridor: go right along y in [0, 1], then up along x in [2, 3].
        // The inner corner is (2, 1); from (0, 0.5) to (2.5, 3) the path bends there.
        let portals = vec![
            (p(1.0, 1.0), p(1.0, 0.0)),
            (p(2.0, 1.0), p(3.0, 0.0)),
            (p(2.0, 2.0), p(3.0, 2.0)),
        ];
        let (l, c) = funnel_length(p(0.0, 0.5), &portals, p(2.5, 3.0), 1e-20).unwrap();
        assert_eq!(
            c,
            vec![Corner {
                portal: 1,
                left: true
            }]
        );
        let expected = (p(2.0, 1.0) - p(0.0, 0.5)).length() + (p(2.5, 3.0) - p(2.0, 1.0)).length();
        assert!((l - expected).abs() < 1e-12, "{l} vs {expected}");
    }

    #[test]
    fn fan_around_the_apex_is_unconstrained() {
        let p = |x: f64, y: f64| DVec2::new(x, y);
        // Start at the fan centre (0,0) and turn anticlockwise: every portal has the centre as
        // its left end.
        let portals: Vec<_> = (1..6)
            .map(|k| {
                let a = 0.3 * k as f64;
                (p(0.0, 0.0), p(a.cos(), a.sin()))
            })
            .collect();
        let end = p(0.5 * 1.7f64.cos(), 0.5 * 1.7f64.sin());
        let (l, c) = funnel_length(p(0.0, 0.0), &portals, end, 1e-20).unwrap();
        assert!(c.is_empty());
        assert!((l - 0.5).abs() < 1e-12, "{l}");
    }

    #[test]
    fn barycentric_round_trip() {
        let tri = [DVec3::ZERO, DVec3::X * 2.0, DVec3::new(0.5, 1.5, 0.0)];
        let w = [0.2, 0.3, 0.5];
        let p = tri[0] * w[0] + tri[1] * w[1] + tri[2] * w[2];
        let b = barycentric(p + DVec3::Z * 0.7, tri).unwrap();
        for k in 0..3 {
            assert!((b[k] - w[k]).abs() < 1e-12);
        }
        assert!(barycentric(p, [DVec3::ZERO, DVec3::X, DVec3::X * 2.0]).is_none());
    }
}
