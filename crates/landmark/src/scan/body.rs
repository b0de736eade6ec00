//! A scan in its body frame, cut into horizontal slices (paper 004 §4.2: slices along the
//! primary axis, binned by body segment).
//!
//! The frame (up, front, subject's left) and the 14 segment labels come from the embedded
//! segmenter; the slices are [`bodymark_measure::section`] plane sections and their widths
//! the perimeters of [`bodymark_measure::hull`] convex hulls.

use bodymark_measure::hull::{convex_hull, perimeter};
use bodymark_measure::section::{section, Plane};
use bodymark_mesh::bvh::Bvh;
use bodymark_mesh::{DVec3, Mesh, SurfacePoint};
use bodymark_segment::BodyFrame;

/// Which limb group a vertex or a slice loop belongs to (the 14 segments folded by limb).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Group {
    /// No label.
    None,
    /// The head.
    Head,
    /// The torso.
    Torso,
    /// Upper arm, forearm and hand of one side (0 = subject's left, 1 = right).
    Arm(usize),
    /// Thigh, shank and foot of one side (0 = subject's left, 1 = right).
    Leg(usize),
}

impl Group {
    /// The group of a `parts14` label.
    pub fn of_part(p: i32) -> Group {
        match p {
            0 => Group::Head,
            1 => Group::Torso,
            2..=7 => Group::Arm(((p - 2) % 2) as usize),
            8..=13 => Group::Leg(((p - 8) % 2) as usize),
            _ => Group::None,
        }
    }
}

/// The lateral sign of a side index: +1 for the subject's left (0), −1 for the right (1).
pub fn sign(side: usize) -> f64 {
    if side == 0 {
        1.0
    } else {
        -1.0
    }
}

/// One connected piece of a horizontal slice.
#[derive(Debug, Clone)]
pub struct Loop {
    /// The points, in mesh coordinates.
    pub points: Vec<DVec3>,
    /// The points in slice coordinates `(lateral, front)`.
    pub lf: Vec<[f64; 2]>,
    /// Whether the piece is a closed loop.
    pub closed: bool,
    /// The majority limb group of its points.
    pub group: Group,
    /// The mean of `lf`.
    pub centre: [f64; 2],
    /// How many of the sampled points fell on each group.
    pub votes: Vec<(Group, usize)>,
}

impl Loop {
    /// Perimeter of the convex hull (the girth a taut tape measures).
    pub fn girth(&self) -> f64 {
        perimeter(&self.lf, &convex_hull(&self.lf))
    }

    /// Index of the point with the largest `dir · (l, f)`.
    pub fn extreme(&self, dir: [f64; 2]) -> usize {
        let mut best = (f64::NEG_INFINITY, 0);
        for (i, p) in self.lf.iter().enumerate() {
            let v = p[0] * dir[0] + p[1] * dir[1];
            if v > best.0 {
                best = (v, i);
            }
        }
        best.1
    }

    /// The crossings of the (closed) polyline with the line `coord[axis] = value`, in mesh
    /// coordinates, with their other slice coordinate.
    pub fn crossings(&self, axis: usize, value: f64) -> Vec<(f64, DVec3)> {
        let n = self.points.len();
        let mut out = Vec::new();
        let segs = if self.closed { n } else { n.saturating_sub(1) };
        for i in 0..segs {
            let j = (i + 1) % n;
            let (a, b) = (self.lf[i][axis] - value, self.lf[j][axis] - value);
            if (a >= 0.0) != (b >= 0.0) {
                let t = a / (a - b);
                let other =
                    self.lf[i][1 - axis] + t * (self.lf[j][1 - axis] - self.lf[i][1 - axis]);
                out.push((
                    other,
                    self.points[i] + (self.points[j] - self.points[i]) * t,
                ));
            }
        }
        out
    }
}

/// The scan with its frame, labels and a BVH for snapping points to the surface.
pub struct Body<'a> {
    /// The input mesh.
    pub mesh: &'a Mesh,
    /// Closest-point and ray queries on the mesh.
    pub bvh: Bvh,
    /// Unit up.
    pub up: DVec3,
    /// Unit front.
    pub front: DVec3,
    /// Unit subject's left.
    pub left: DVec3,
    /// A point of the floor plane (the lowest vertex's level), below the frame origin.
    pub base: DVec3,
    /// Height of the highest vertex above the floor (stature).
    pub stature: f64,
    /// Limb group of every vertex.
    pub groups: Vec<Group>,
}

impl<'a> Body<'a> {
    /// The body in the segmenter's `frame`, with the `parts14` label of every vertex.
    pub fn new(mesh: &'a Mesh, frame: &BodyFrame, parts14: &[i32]) -> Body<'a> {
        let (up, front, left) = (frame.up, frame.front, frame.left);
        let hs = mesh.positions.iter().map(|p| (*p - frame.origin).dot(up));
        let (lo, hi) = hs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), h| {
            (a.min(h), b.max(h))
        });
        Body {
            mesh,
            bvh: Bvh::new(mesh),
            up,
            front,
            left,
            base: frame.origin + up * lo,
            stature: hi - lo,
            groups: (0..mesh.vertex_count())
                .map(|v| Group::of_part(parts14.get(v).copied().unwrap_or(-1)))
                .collect(),
        }
    }

    /// `(lateral, front, height)` of a mesh point.
    pub fn coords(&self, p: DVec3) -> DVec3 {
        let d = p - self.base;
        DVec3::new(d.dot(self.left), d.dot(self.front), d.dot(self.up))
    }

    /// The mesh point with body coordinates `(l, f, h)`.
    pub fn point(&self, l: f64, f: f64, h: f64) -> DVec3 {
        self.base + self.left * l + self.front * f + self.up * h
    }

    /// The group of the surface under a surface point.
    pub fn group_at(&self, sp: &SurfacePoint) -> Group {
        let v = self.mesh.faces[sp.face as usize][sp.dominant_corner()];
        self.groups[v as usize]
    }

    /// The closest surface point to `p` and its position.
    pub fn snap(&self, p: DVec3) -> Option<(SurfacePoint, DVec3)> {
        self.bvh.try_closest_point(p).map(|h| (h.point, h.position))
    }

    /// The first surface hit from `(l, f, h)` along `dir` (a unit vector in mesh coordinates).
    pub fn cast(&self, from: DVec3, dir: DVec3) -> Option<(SurfacePoint, DVec3)> {
        self.bvh
            .ray_cast(from, dir, 3.0 * self.stature)
            .map(|h| (h.point, h.position))
    }

    /// The horizontal slice at height `h` above the floor, its loops longest first, each
    /// labelled with the majority group of (up to 24 of) its points.
    pub fn slice(&self, h: f64) -> Vec<Loop> {
        let Some(plane) = Plane::new(self.base + self.up * h, self.up) else {
            return Vec::new();
        };
        section(&self.mesh.positions, &self.mesh.faces, |_| true, &plane)
            .into_iter()
            .filter(|p| p.points.len() >= 3)
            .map(|piece| {
                let lf: Vec<[f64; 2]> = piece
                    .points
                    .iter()
                    .map(|&p| {
                        let c = self.coords(p);
                        [c.x, c.y]
                    })
                    .collect();
                let n = lf.len() as f64;
                let centre = [
                    lf.iter().map(|p| p[0]).sum::<f64>() / n,
                    lf.iter().map(|p| p[1]).sum::<f64>() / n,
                ];
                let votes = self.votes(&piece.points);
                let mut group = (Group::None, 0);
                for v in &votes {
                    // ties go to the group seen first (deterministic)
                    if v.1 > group.1 {
                        group = *v;
                    }
                }
                let group = group.0;
                Loop {
                    votes,
                    points: piece.points,
                    lf,
                    closed: piece.closed,
                    group,
                    centre,
                }
            })
            .collect()
    }

    fn votes(&self, points: &[DVec3]) -> Vec<(Group, usize)> {
        let step = points.len().div_ceil(24).max(1);
        let mut votes: Vec<(Group, usize)> = Vec::new();
        for p in points.iter().step_by(step) {
            let Some(hit) = self.bvh.try_closest_point(*p) else {
                continue;
            };
            let g = self.group_at(&hit.point);
            match votes.iter_mut().find(|v| v.0 == g) {
                Some(v) => v.1 += 1,
                None => votes.push((g, 1)),
            }
        }
        votes
    }
}

/// The closest pair of points between two loops, as indices `(i in a, j in b)` and distance
/// (§4.2: the cusp between two branches, bisected where they meet).
pub fn closest_pair(a: &Loop, b: &Loop) -> (usize, usize, f64) {
    let mut best = (0, 0, f64::INFINITY);
    for (i, p) in a.points.iter().enumerate() {
        for (j, q) in b.points.iter().enumerate() {
            let d = p.distance_squared(*q);
            if d < best.2 {
                best = (i, j, d);
            }
        }
    }
    (best.0, best.1, best.2.sqrt())
}

/// The re-entrancy of a slice loop (paper 004 §4.2): the deepest convexity defect, i.e. the
/// largest distance of a contour point from the convex hull edge that spans it, with the
/// index of that point. `(0.0, 0)` for a convex loop.
pub fn reentrancy(l: &Loop) -> (f64, usize) {
    let hull = convex_hull(&l.lf);
    let n = l.lf.len();
    if hull.len() < 3 || n < 4 {
        return (0.0, 0);
    }
    let mut best = (0.0, 0);
    for k in 0..hull.len() {
        let (a, b) = (hull[k], hull[(k + 1) % hull.len()]);
        let (pa, pb) = (l.lf[a], l.lf[b]);
        let e = [pb[0] - pa[0], pb[1] - pa[1]];
        let len = (e[0] * e[0] + e[1] * e[1]).sqrt();
        if len <= 0.0 {
            continue;
        }
        // contour points from a to b (either way round: take the shorter walk)
        let fwd = (b + n - a) % n;
        let (start, count) = if fwd <= n / 2 { (a, fwd) } else { (b, n - fwd) };
        for s in 1..count {
            let i = (start + s) % n;
            let p = l.lf[i];
            let d = ((p[0] - pa[0]) * e[1] - (p[1] - pa[1]) * e[0]).abs() / len;
            if d > best.0 {
                best = (d, i);
            }
        }
    }
    best
}
