//! Plane sections of a triangle mesh: the polylines where a plane cuts the surface.
//!
//! Every face whose corners lie on both sides of the plane contributes one segment between
//! the crossing points on two of its edges; segments that share a crossing (the same mesh
//! edge) are chained into pieces — closed loops where the surface is closed, open chains
//! where a hole or a face filter cuts them. A corner exactly on the plane counts as being
//! on its positive side, so every crossing is on an edge's interior and no segment is
//! degenerate.

use bodymark_mesh::DVec3;
use std::collections::HashMap;

/// A plane through `point` with unit `normal`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    /// A point of the plane.
    pub point: DVec3,
    /// Unit normal.
    pub normal: DVec3,
}

impl Plane {
    /// The plane through `point` perpendicular to `normal` (normalised here; `None` for a
    /// zero or non-finite normal).
    pub fn new(point: DVec3, normal: DVec3) -> Option<Plane> {
        let normal = normal.try_normalize()?;
        point.is_finite().then_some(Plane { point, normal })
    }

    /// Signed distance of `p` from the plane.
    pub fn distance(&self, p: DVec3) -> f64 {
        (p - self.point).dot(self.normal)
    }

    /// An orthonormal basis `(u, v)` of the plane with `u × v = normal`; `u` is `hint`
    /// projected into the plane when that is not degenerate.
    pub fn basis(&self, hint: DVec3) -> (DVec3, DVec3) {
        let n = self.normal;
        let u = (hint - n * hint.dot(n))
            .try_normalize()
            .unwrap_or_else(|| n.any_orthonormal_vector());
        (u, n.cross(u))
    }
}

/// One connected piece of a section.
#[derive(Debug, Clone, PartialEq)]
pub struct Piece {
    /// The crossing points in order along the piece.
    pub points: Vec<DVec3>,
    /// Whether the last point joins the first (a closed loop).
    pub closed: bool,
}

impl Piece {
    /// Length of the polyline (with the closing segment for a loop).
    pub fn length(&self) -> f64 {
        let open: f64 = self.points.windows(2).map(|w| (w[1] - w[0]).length()).sum();
        match (self.closed, self.points.first(), self.points.last()) {
            (true, Some(a), Some(b)) if self.points.len() > 2 => open + (*a - *b).length(),
            _ => open,
        }
    }
}

/// The section of the faces `faces` of a mesh with `positions` for which `keep(face)` is
/// true, by `plane`: its pieces, longest first.
pub fn section(
    positions: &[DVec3],
    faces: &[[u32; 3]],
    keep: impl Fn(usize) -> bool,
    plane: &Plane,
) -> Vec<Piece> {
    // crossing id by mesh edge, its point, and the crossings joined to it
    let mut id: HashMap<(u32, u32), u32> = HashMap::new();
    let mut points: Vec<DVec3> = Vec::new();
    let mut links: Vec<[u32; 2]> = Vec::new();
    let mut degree: Vec<u8> = Vec::new();
    let side = |v: u32| plane.distance(positions[v as usize]);
    for (f, tri) in faces.iter().enumerate() {
        let d = tri.map(side);
        let pos = d.map(|x| x >= 0.0);
        if pos[0] == pos[1] && pos[1] == pos[2] {
            continue;
        }
        if !keep(f) {
            continue;
        }
        let mut ends = [u32::MAX; 2];
        let mut k = 0;
        for e in 0..3 {
            let (a, b) = (e, (e + 1) % 3);
            if pos[a] == pos[b] {
                continue;
            }
            let (va, vb) = (tri[a], tri[b]);
            let key = if va < vb { (va, vb) } else { (vb, va) };
            let c = *id.entry(key).or_insert_with(|| {
                let (pa, pb) = (positions[va as usize], positions[vb as usize]);
                let t = d[a] / (d[a] - d[b]);
                points.push(pa + (pb - pa) * t);
                links.push([u32::MAX; 2]);
                degree.push(0);
                (points.len() - 1) as u32
            });
            if k < 2 {
                ends[k] = c;
                k += 1;
            }
        }
        if k == 2 && ends[0] != ends[1] {
            for (x, y) in [(ends[0], ends[1]), (ends[1], ends[0])] {
                let dx = &mut degree[x as usize];
                if (*dx as usize) < 2 {
                    links[x as usize][*dx as usize] = y;
                }
                *dx = dx.saturating_add(1);
            }
        }
    }
    // Walk: open chains from their ends first, then the loops that remain.
    let n = points.len();
    let mut used = vec![false; n];
    let mut pieces = Vec::new();
    let walk = |start: u32, used: &mut Vec<bool>| -> (Vec<DVec3>, bool) {
        let mut out = vec![points[start as usize]];
        used[start as usize] = true;
        let mut prev = u32::MAX;
        let mut cur = start;
        loop {
            let next = links[cur as usize]
                .iter()
                .copied()
                .find(|&x| x != u32::MAX && x != prev && !used[x as usize]);
            match next {
                Some(x) => {
                    out.push(points[x as usize]);
                    used[x as usize] = true;
                    prev = cur;
                    cur = x;
                }
                None => {
                    let closes = out.len() > 2 && links[cur as usize].contains(&start);
                    return (out, closes);
                }
            }
        }
    };
    for s in 0..n {
        if !used[s] && degree[s] <= 1 {
            let (pts, _) = walk(s as u32, &mut used);
            pieces.push(Piece {
                points: pts,
                closed: false,
            });
        }
    }
    for s in 0..n {
        if !used[s] {
            let (pts, closed) = walk(s as u32, &mut used);
            pieces.push(Piece {
                points: pts,
                closed,
            });
        }
    }
    pieces.sort_by(|a, b| b.length().total_cmp(&a.length()));
    pieces
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::shapes;

    #[test]
    fn a_sphere_cut_through_its_centre_gives_one_great_circle() {
        let m = shapes::icosphere(1.0, 5);
        let p = Plane::new(DVec3::new(0.0, 0.0, 0.1234), DVec3::new(0.3, 0.2, 1.0)).unwrap();
        let s = section(&m.positions, &m.faces, |_| true, &p);
        assert_eq!(s.len(), 1);
        assert!(s[0].closed);
        // circle radius sqrt(1 - d²) for the plane's distance d from the centre
        let d = p.distance(DVec3::ZERO).abs();
        let r = (1.0 - d * d).sqrt();
        let l = s[0].length();
        let exact = 2.0 * std::f64::consts::PI * r;
        assert!((l - exact).abs() < 0.003 * exact, "{l} vs {exact}");
        assert!(s[0].points.iter().all(|q| p.distance(*q).abs() < 1e-12));
    }

    #[test]
    fn a_face_filter_opens_the_loop_and_a_torus_gives_two() {
        let m = shapes::icosphere(1.0, 4);
        let p = Plane::new(DVec3::ZERO, DVec3::Z).unwrap();
        let keep = |f: usize| m.faces[f].iter().all(|&v| m.positions[v as usize].x < 0.5);
        let s = section(&m.positions, &m.faces, keep, &p);
        assert_eq!(s.len(), 1);
        assert!(!s[0].closed);
        let t = shapes::torus(2.0, 0.5, 64, 32);
        let s = section(
            &t.positions,
            &t.faces,
            |_| true,
            &Plane::new(DVec3::ZERO, DVec3::X).unwrap(),
        );
        assert_eq!(s.len(), 2, "a plane through the axis cuts the tube twice");
        for piece in &s {
            assert!(piece.closed);
            let exact = 2.0 * std::f64::consts::PI * 0.5;
            assert!((piece.length() - exact).abs() < 0.01 * exact);
        }
        let far = Plane::new(DVec3::new(0.0, 0.0, 5.0), DVec3::Z).unwrap();
        assert!(section(&t.positions, &t.faces, |_| true, &far).is_empty());
    }
}
