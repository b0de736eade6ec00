//! The body frame and the left/right split (paper 000 §3.2 after Luo & Feng 2020).
//!
//! `up` is the direction of the torso bone `P1 → P0` (chest above waist). The front comes from
//! the feet: each leg is first *straightened* to the standard pose — the shank is rotated onto
//! the thigh's direction, then the thigh onto `−up`, each by the smallest rotation, carrying the
//! foot bone (ankle → foot tip) along — and the straightened foot, made orthogonal to `up`,
//! points forward. The two feet are averaged, then averaged with the front of the hip axis
//! (`(hip_a − hip_b) × up`, signed by the feet), and `left = up × front`. `up` itself is a
//! blend of the bone direction (¾) and the major axis of the torso surface (¼), tilted forward
//! by the calibrated offset between boundary centres and joint centres once the front is known.
//!
//! Each symmetric segment then takes the side of the **chain** it belongs to, decided by where
//! the chain attaches to the torso (the shoulder or hip point projected on `left`), not by
//! where its hand or foot happens to be, so crossed arms and crossed legs come out right.
//! Segments outside every chain take the side of the geodesically nearest chain.

use crate::anatomy::{self, LABELS};
use crate::graph::MeshGraph;
use crate::segments::Segments;
use crate::skeleton::{Chain, RawSkeleton};
use crate::types::{angle_deg, BodyFrame, Skeleton, SkeletonJoint, Warning};
use bodymark_mesh::{DQuat, DVec3, Mesh};

/// The feet may disagree by this much (degrees) before a warning.
pub const FEET_TOLERANCE_DEG: f64 = 45.0;

/// Smallest angle (degrees) between the shank and the foot bone (ankle → foot tip) for a foot
/// to count as one.
pub const MIN_FOOT_ANGLE_DEG: f64 = 25.0;

/// Frame, sides and skeleton of a segmentation.
#[derive(Debug, Clone)]
pub struct Alignment {
    /// The body frame.
    pub frame: BodyFrame,
    /// `parts14` label of every working vertex.
    pub parts14: Vec<i32>,
    /// The named skeleton.
    pub skeleton: Skeleton,
    /// Confidence of the frame, `0 … 1`.
    pub confidence: f64,
    /// Problems seen.
    pub warnings: Vec<Warning>,
    /// Angle between the two straightened feet (degrees), when both were found.
    pub feet_angle: Option<f64>,
}

/// Weight of the torso surface's major axis against the bone `P1 → P0` in the up direction
/// (0.25; chosen on 200 calibration bodies of seed 5001, `SEGMENT_UP_DIAG=1` in the segment
/// crate's `experiment` example, and checked on the unseen seed 9001: reports/segment).
const UP_TORSO_WEIGHT: f64 = 0.25;

/// Forward tilt of the estimated up (degrees): the mean angle, along the body's front, from the
/// boundary-centre up to the hip-joint → shoulder-joint line on the seed-5001 calibration bodies
/// (2.55°; 2.58° on seed 9001), so that the frame follows the joint-centre definition.
const UP_FORWARD_TILT_DEG: f64 = 2.5;

/// The forward direction of one straightened leg (Luo & Feng's standard-pose rotation), or
/// `None` when the leg lacks a knee, ankle or foot tip, or its foot bone leaves the shank at
/// less than [`MIN_FOOT_ANGLE_DEG`].
pub fn straightened_foot(leg: &Chain, up: DVec3) -> Option<DVec3> {
    let (h, k, a, t) = (leg.attach?, leg.middle?, leg.distal?, leg.tip?);
    let thigh = (k - h).try_normalize()?;
    let shank = (a - k).try_normalize()?;
    let foot = t - a;
    // A foot leaves the shank at an angle; a "foot" that only continues the shank is the cut
    // end of a leg (a scan without feet), and gives no front.
    if angle_deg(foot, shank) < MIN_FOOT_ANGLE_DEG {
        return None;
    }
    let r1 = DQuat::from_rotation_arc(shank, thigh);
    let r2 = DQuat::from_rotation_arc(thigh, -up);
    let f = r2 * (r1 * foot);
    (f - up * f.dot(up)).try_normalize()
}

/// Compute the frame and the `parts14` labels from the cleaned `parts8` labels.
pub fn align(
    mesh: &Mesh,
    graph: &MeshGraph,
    segs: &Segments,
    sk: &RawSkeleton,
    labels8: &[i32],
) -> Alignment {
    let mut warnings = Vec::new();
    let centroid = mesh.surface_centroid();
    // Up: P1 → P0; fallbacks: hips → neck, feet → head.
    let up = match (sk.p0, sk.p1) {
        (Some(a), Some(b)) if (a - b).length() > 0.0 => (a - b).normalize(),
        _ => {
            let feet: Vec<DVec3> = sk.legs.iter().filter_map(|c| c.tip.or(c.attach)).collect();
            let low = if feet.is_empty() {
                None
            } else {
                Some(feet.iter().copied().sum::<DVec3>() / feet.len() as f64)
            };
            match (sk.head_tip.or(sk.neck), low) {
                (Some(h), Some(l)) if (h - l).length() > 0.0 => (h - l).normalize(),
                (Some(h), None) if (h - centroid).length() > 0.0 => (h - centroid).normalize(),
                _ => DVec3::Z,
            }
        }
    };
    // Refined by the major axis of the torso surface, which rests on the whole torso rather
    // than on four boundary centres (measured on unseen synthetic bodies: more bodies within
    // 5°, reports/segment).
    let up = torso_axis(mesh, labels8, up)
        .and_then(|a| (a * UP_TORSO_WEIGHT + up * (1.0 - UP_TORSO_WEIGHT)).try_normalize())
        .unwrap_or(up);
    // Front from the feet.
    let fwd: Vec<DVec3> = sk
        .legs
        .iter()
        .filter_map(|l| straightened_foot(l, up))
        .collect();
    let mut confidence: f64 = 1.0;
    let mut feet_angle = None;
    let front = match fwd.len() {
        2 => {
            let ang = angle_deg(fwd[0], fwd[1]);
            feet_angle = Some(ang);
            if ang > FEET_TOLERANCE_DEG {
                warnings.push(Warning::FeetDisagree { angle_deg: ang });
            }
            confidence *= (1.0 - (ang - 20.0).max(0.0) / 100.0).clamp(0.05, 1.0);
            let s = fwd[0] + fwd[1];
            s.try_normalize().unwrap_or(fwd[0])
        }
        1 => {
            warnings.push(Warning::OneFoot);
            confidence *= 0.6;
            fwd[0]
        }
        _ => {
            warnings.push(Warning::NoFeet);
            confidence *= 0.1;
            fallback_front(mesh, up, sk)
        }
    };
    // The front as seen from the hips: the hip axis × up, on the feet's side.
    let hips_front = match sk.legs.as_slice() {
        [a, b] => match (a.attach, b.attach) {
            (Some(x), Some(y)) => {
                let f = (x - y).cross(up).try_normalize();
                f.map(|f| if f.dot(front) < 0.0 { -f } else { f })
                    .filter(|f| angle_deg(*f, front) < 60.0)
            }
            _ => None,
        },
        _ => None,
    };
    // The feet break the symmetry and give a front; the hip axis gives another, independent
    // of how the feet turn out; their mean is steadier than either (reports/segment).
    let front = hips_front
        .and_then(|h| (h + front).try_normalize())
        .unwrap_or(front);
    let origin = sk.p1_prime.unwrap_or(centroid);
    let frame = BodyFrame::from_up_front(up, front, origin).unwrap_or_else(|| {
        BodyFrame::from_up_front(up, up.any_orthonormal_vector(), origin).expect("orthogonal")
    });
    // The boundary centres sit behind the joint centres' line: tilt up forward by the offset
    // measured on calibration bodies, but only when a foot or the hips give the front.
    let frame = if !fwd.is_empty() || hips_front.is_some() {
        let tilted = (frame.up + frame.front * UP_FORWARD_TILT_DEG.to_radians().tan()).normalize();
        BodyFrame::from_up_front(tilted, frame.front, origin).unwrap_or(frame)
    } else {
        frame
    };
    // Sides of the chains.
    let side_of = |chains: &[Chain], axis_point: Option<DVec3>| -> Vec<bool> {
        let s: Vec<f64> = chains
            .iter()
            .map(|c| {
                c.attach
                    .map(|a| (a - axis_point.unwrap_or(a)).dot(frame.left))
                    .unwrap_or(0.0)
            })
            .collect();
        match chains.len() {
            2 => {
                let proj: Vec<f64> = chains
                    .iter()
                    .map(|c| c.attach.map(|a| a.dot(frame.left)).unwrap_or(0.0))
                    .collect();
                vec![proj[0] >= proj[1], proj[1] > proj[0]]
            }
            1 => vec![s[0] >= 0.0],
            _ => Vec::new(),
        }
    };
    let arm_sides = side_of(&sk.arms, sk.p0);
    let leg_sides = side_of(&sk.legs, sk.p1);
    // Segment → side.
    let mut seg_side: Vec<Option<bool>> = vec![None; segs.len()];
    for (c, &s) in sk
        .arms
        .iter()
        .zip(&arm_sides)
        .chain(sk.legs.iter().zip(&leg_sides))
    {
        for &g in &c.segments {
            seg_side[g as usize] = Some(s);
        }
    }
    // Orphan limb segments: side of the geodesically nearest chain of the same limb kind.
    let orphans: Vec<u32> = (0..segs.len() as u32)
        .filter(|&s| {
            seg_side[s as usize].is_none() && crate::skeleton::is_limb(segs.label[s as usize])
        })
        .collect();
    if !orphans.is_empty() {
        let seeds = |chains: &[Chain], sides: &[bool], want: bool| -> Vec<(u32, f64)> {
            let mut v = Vec::new();
            for (c, &s) in chains.iter().zip(sides) {
                if s == want {
                    for &g in &c.segments {
                        v.extend(
                            segs.of_vertex
                                .iter()
                                .enumerate()
                                .filter(|(_, &x)| x == g)
                                .map(|(i, _)| (i as u32, 0.0)),
                        );
                    }
                }
            }
            v
        };
        let fields: Vec<[Vec<f64>; 2]> = [(&sk.arms, &arm_sides), (&sk.legs, &leg_sides)]
            .iter()
            .map(|(c, s)| {
                [
                    graph.dijkstra(&seeds(c, s, true), f64::INFINITY),
                    graph.dijkstra(&seeds(c, s, false), f64::INFINITY),
                ]
            })
            .collect();
        for s in orphans {
            let l = segs.label[s as usize] as usize;
            let f = &fields[if anatomy::is_arm(l) { 0 } else { 1 }];
            let verts = segs.vertices(s);
            let mean = |d: &Vec<f64>| {
                let v: Vec<f64> = verts
                    .iter()
                    .map(|&v| d[v as usize])
                    .filter(|x| x.is_finite())
                    .collect();
                if v.is_empty() {
                    f64::INFINITY
                } else {
                    v.iter().sum::<f64>() / v.len() as f64
                }
            };
            let (dl, dr) = (mean(&f[0]), mean(&f[1]));
            seg_side[s as usize] = Some(if dl.is_finite() || dr.is_finite() {
                dl <= dr
            } else {
                // No chain at all: the side of the body it lies on.
                let c = verts
                    .iter()
                    .map(|&v| mesh.positions[v as usize])
                    .sum::<DVec3>()
                    / verts.len().max(1) as f64;
                (c - origin).dot(frame.left) >= 0.0
            });
        }
    }
    let parts14: Vec<i32> = labels8
        .iter()
        .zip(&segs.of_vertex)
        .map(|(&l, &s)| {
            if l < 0 || l as usize >= LABELS {
                return -1;
            }
            let side = if s == u32::MAX {
                true
            } else {
                seg_side[s as usize].unwrap_or(true)
            };
            anatomy::to_parts14(l as usize, side) as i32
        })
        .collect();
    if sk.legs.len() < 2 || sk.arms.len() < 2 {
        confidence *= 0.7;
    }
    let skeleton = named_skeleton(sk, &arm_sides, &leg_sides);
    Alignment {
        frame,
        parts14,
        skeleton,
        confidence,
        warnings,
        feet_angle,
    }
}

/// The major axis of the torso surface (area-weighted covariance of the vertices labelled
/// torso in the 8-label `labels8`, by power iteration), pointed like `guess`; `None` without a
/// torso or when the axis is more than 40° from `guess`. One of the two up candidates of
/// [`align`].
pub fn torso_axis(mesh: &Mesh, labels8: &[i32], guess: DVec3) -> Option<DVec3> {
    let areas = crate::eval::vertex_areas(mesh);
    let (mut w, mut c) = (0.0, DVec3::ZERO);
    for v in 0..mesh.vertex_count() {
        if labels8[v] == anatomy::TORSO as i32 {
            w += areas[v];
            c += mesh.positions[v] * areas[v];
        }
    }
    if !(w > 0.0) {
        return None;
    }
    let c = c / w;
    let mut m = bodymark_mesh::DMat3::ZERO;
    for v in 0..mesh.vertex_count() {
        if labels8[v] == anatomy::TORSO as i32 {
            let d = mesh.positions[v] - c;
            m += bodymark_mesh::DMat3::from_cols(d * d.x, d * d.y, d * d.z) * areas[v];
        }
    }
    let mut e = guess;
    for _ in 0..100 {
        e = (m * e).try_normalize()?;
    }
    if e.dot(guess) < 0.0 {
        e = -e;
    }
    (angle_deg(e, guess) < 40.0).then_some(e)
}

/// Without feet: the knees' bending direction is forward when the legs are bent; otherwise
/// a weak guess from the head (the face side of the head tip relative to the neck axis).
fn fallback_front(mesh: &Mesh, up: DVec3, sk: &RawSkeleton) -> DVec3 {
    // Knee flexion: the knee point lies in front of the hip–ankle line.
    let mut acc = DVec3::ZERO;
    for l in &sk.legs {
        if let (Some(h), Some(k), Some(a)) = (l.attach, l.middle, l.distal) {
            let line = (a - h).normalize_or_zero();
            let off = (k - h) - line * (k - h).dot(line);
            acc += off - up * off.dot(up);
        }
    }
    if let Some(f) = acc.try_normalize() {
        return f;
    }
    let c = mesh.surface_centroid();
    let any = up.any_orthonormal_vector();
    sk.head_tip
        .and_then(|h| {
            let d = h - c;
            (d - up * d.dot(up)).try_normalize()
        })
        .unwrap_or(any)
}

fn named_skeleton(sk: &RawSkeleton, arm_sides: &[bool], leg_sides: &[bool]) -> Skeleton {
    let mut joints = Vec::new();
    let mut bones = Vec::new();
    let mut push = |name: String, p: Option<DVec3>| {
        if let Some(p) = p {
            joints.push(SkeletonJoint { name, position: p });
        }
    };
    push("head_tip".into(), sk.head_tip);
    push("neck".into(), sk.neck);
    push("chest".into(), sk.p0);
    push("waist".into(), sk.p1);
    let sfx = |left: bool| if left { "l" } else { "r" };
    for (c, &s) in sk.arms.iter().zip(arm_sides) {
        let x = sfx(s);
        push(format!("shoulder_{x}"), c.attach);
        push(format!("elbow_{x}"), c.middle);
        push(format!("wrist_{x}"), c.distal);
        push(format!("hand_tip_{x}"), c.tip);
    }
    for (c, &s) in sk.legs.iter().zip(leg_sides) {
        let x = sfx(s);
        push(format!("hip_{x}"), c.attach);
        push(format!("knee_{x}"), c.middle);
        push(format!("ankle_{x}"), c.distal);
        push(format!("foot_tip_{x}"), c.tip);
    }
    let names: Vec<String> = joints.iter().map(|j| j.name.clone()).collect();
    let has = |n: &str| names.iter().any(|x| x == n);
    let mut bone = |a: &str, b: &str| {
        if has(a) && has(b) {
            bones.push((a.to_string(), b.to_string()));
        }
    };
    bone("head_tip", "neck");
    bone("neck", "chest");
    bone("chest", "waist");
    for x in ["l", "r"] {
        bone("chest", &format!("shoulder_{x}"));
        bone(&format!("shoulder_{x}"), &format!("elbow_{x}"));
        bone(&format!("elbow_{x}"), &format!("wrist_{x}"));
        bone(&format!("wrist_{x}"), &format!("hand_tip_{x}"));
        bone("waist", &format!("hip_{x}"));
        bone(&format!("hip_{x}"), &format!("knee_{x}"));
        bone(&format!("knee_{x}"), &format!("ankle_{x}"));
        bone(&format!("ankle_{x}"), &format!("foot_tip_{x}"));
    }
    Skeleton { joints, bones }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn leg(h: DVec3, k: DVec3, a: DVec3, t: DVec3) -> Chain {
        Chain {
            segments: vec![0, 1, 2],
            attach: Some(h),
            middle: Some(k),
            distal: Some(a),
            tip: Some(t),
        }
    }

    #[test]
    fn straightening_recovers_the_front_of_bent_legs() {
        // Standing: the foot points to −Y (front).
        let up = DVec3::Z;
        let l = leg(
            DVec3::new(0.1, 0.0, 1.0),
            DVec3::new(0.1, 0.0, 0.5),
            DVec3::new(0.1, 0.0, 0.1),
            DVec3::new(0.1, -0.2, 0.0),
        );
        let f = straightened_foot(&l, up).unwrap();
        assert!(angle_deg(f, -DVec3::Y) < 15.0, "{f}");
        // Kneeling: shank horizontal backwards (+Y), foot pointing down-back.
        let l = leg(
            DVec3::new(0.1, 0.0, 1.0),
            DVec3::new(0.1, 0.0, 0.5),
            DVec3::new(0.1, 0.4, 0.5),
            DVec3::new(0.1, 0.45, 0.3),
        );
        let f = straightened_foot(&l, up).unwrap();
        assert!(angle_deg(f, -DVec3::Y) < 20.0, "kneeling {f}");
        // Sitting: thigh forward (−Y), shank down, foot forward.
        let l = leg(
            DVec3::new(0.1, 0.0, 1.0),
            DVec3::new(0.1, -0.5, 1.0),
            DVec3::new(0.1, -0.5, 0.6),
            DVec3::new(0.1, -0.7, 0.55),
        );
        let f = straightened_foot(&l, up).unwrap();
        assert!(angle_deg(f, -DVec3::Y) < 20.0, "sitting {f}");
        // The foot vector alone would say "down" for the kneeling leg: straightening matters.
        let missing = Chain {
            tip: None,
            ..l.clone()
        };
        assert!(straightened_foot(&missing, up).is_none());
    }
}
