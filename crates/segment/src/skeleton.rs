//! The kinematic skeleton of paper 000 §3.2, extracted directly from the segments: the centres
//! of the boundary curves between segments are skeleton points, each leaf segment (head, hand,
//! foot) adds its farthest vertex from its boundary centre (the leaf extension), and the torso
//! gets the two points `P0`, `P1` on the line between the shoulder and hip mid-points `P'0`,
//! `P'1` with `|P'0 P0| = |P'1 P1| = |P'0 P'1| / 5`.

use crate::anatomy::{self, FOOT, FOREARM, HAND, HEAD, SHANK, THIGH, TORSO, UPPER_ARM};
use crate::segments::Segments;
use bodymark_mesh::{DVec3, Mesh};

/// A limb: up to three segments from the torso outwards and the skeleton points along it.
#[derive(Debug, Clone, Default)]
pub struct Chain {
    /// Segments (proximal → distal): upper arm, forearm, hand or thigh, shank, foot.
    pub segments: Vec<u32>,
    /// Boundary centre with the torso (shoulder or hip).
    pub attach: Option<DVec3>,
    /// Boundary centre between the first and second segment (elbow or knee).
    pub middle: Option<DVec3>,
    /// Boundary centre between the second and third segment (wrist or ankle).
    pub distal: Option<DVec3>,
    /// Leaf extension of the third segment (hand or foot tip).
    pub tip: Option<DVec3>,
}

impl Chain {
    /// `true` when the chain has all three segments.
    pub fn complete(&self) -> bool {
        self.segments.len() == 3
    }
}

/// The skeleton points of a segmentation, before left and right are known.
#[derive(Debug, Clone, Default)]
pub struct RawSkeleton {
    /// The torso segment.
    pub torso: Option<u32>,
    /// The head segment.
    pub head: Option<u32>,
    /// Head–torso boundary centre.
    pub neck: Option<DVec3>,
    /// Leaf extension of the head.
    pub head_tip: Option<DVec3>,
    /// Arm chains attached to the torso (at most two, longest boundary first).
    pub arms: Vec<Chain>,
    /// Leg chains attached to the torso (at most two).
    pub legs: Vec<Chain>,
    /// `P'0`: the middle of the shoulder points (or the neck point).
    pub p0_prime: Option<DVec3>,
    /// `P'1`: the middle of the hip points.
    pub p1_prime: Option<DVec3>,
    /// `P0` (chest).
    pub p0: Option<DVec3>,
    /// `P1` (waist).
    pub p1: Option<DVec3>,
}

/// Extract the skeleton points from the cleaned segments.
pub fn extract(mesh: &Mesh, segs: &Segments) -> RawSkeleton {
    let mut sk = RawSkeleton::default();
    let torso = segs.with_label(TORSO).first().copied();
    sk.torso = torso;
    let Some(t) = torso else {
        return sk;
    };
    let head = segs
        .neighbours(t)
        .filter(|(n, _)| segs.label[*n as usize] == HEAD as i32)
        .max_by(|a, b| a.1.length.total_cmp(&b.1.length))
        .map(|(n, b)| (n, b.centre));
    if let Some((h, neck)) = head {
        sk.head = Some(h);
        sk.neck = Some(neck);
        sk.head_tip = farthest(mesh, segs, h, neck);
    }
    sk.arms = chains(mesh, segs, t, [UPPER_ARM, FOREARM, HAND]);
    sk.legs = chains(mesh, segs, t, [THIGH, SHANK, FOOT]);
    let mid = |c: &[Chain]| -> Option<DVec3> {
        let pts: Vec<DVec3> = c.iter().filter_map(|c| c.attach).collect();
        (pts.len() == 2).then(|| (pts[0] + pts[1]) * 0.5)
    };
    sk.p0_prime = mid(&sk.arms).or(sk.neck);
    sk.p1_prime = mid(&sk.legs).or_else(|| {
        // One leg: its hip point; no leg: the torso vertex farthest from the neck.
        sk.legs
            .iter()
            .find_map(|c| c.attach)
            .or_else(|| sk.neck.and_then(|n| farthest(mesh, segs, t, n)))
    });
    if let (Some(a), Some(b)) = (sk.p0_prime, sk.p1_prime) {
        let d = (b - a) / 5.0;
        sk.p0 = Some(a + d);
        sk.p1 = Some(b - d);
    }
    sk
}

/// Limb chains hanging from the torso with the given part sequence.
fn chains(mesh: &Mesh, segs: &Segments, torso: u32, parts: [usize; 3]) -> Vec<Chain> {
    let mut roots: Vec<(u32, f64, DVec3)> = segs
        .neighbours(torso)
        .filter(|(n, _)| segs.label[*n as usize] == parts[0] as i32)
        .map(|(n, b)| (n, b.length, b.centre))
        .collect();
    roots.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    roots.truncate(2);
    let mut used: Vec<u32> = roots.iter().map(|r| r.0).collect();
    roots
        .into_iter()
        .map(|(root, _, attach)| {
            let mut c = Chain {
                segments: vec![root],
                attach: Some(attach),
                ..Default::default()
            };
            let mut prev = root;
            for (k, &p) in parts.iter().enumerate().skip(1) {
                let next = segs
                    .neighbours(prev)
                    .filter(|(n, _)| segs.label[*n as usize] == p as i32 && !used.contains(n))
                    .max_by(|a, b| a.1.length.total_cmp(&b.1.length))
                    .map(|(n, b)| (n, b.centre));
                let Some((n, centre)) = next else { break };
                used.push(n);
                c.segments.push(n);
                if k == 1 {
                    c.middle = Some(centre);
                } else {
                    c.distal = Some(centre);
                }
                prev = n;
            }
            if c.complete() {
                c.tip = c
                    .distal
                    .and_then(|d| farthest(mesh, segs, c.segments[2], d));
            }
            c
        })
        .collect()
}

/// The vertex of segment `s` farthest (Euclidean) from `from`.
fn farthest(mesh: &Mesh, segs: &Segments, s: u32, from: DVec3) -> Option<DVec3> {
    segs.of_vertex
        .iter()
        .enumerate()
        .filter(|(_, &x)| x == s)
        .map(|(v, _)| mesh.positions[v])
        .max_by(|a, b| {
            (*a - from)
                .length_squared()
                .total_cmp(&(*b - from).length_squared())
        })
}

/// `true` when a segment's label is a limb part.
pub fn is_limb(label: i32) -> bool {
    label >= 0 && (anatomy::is_arm(label as usize) || anatomy::is_leg(label as usize))
}
