//! Slice features and the landmarks placed from them (paper 004 §4.2–4.3).
//!
//! Heights are measured from the floor along the frame's up axis; every offset is a fraction
//! of stature `S` so one set of parameters fits children and adults.

use super::body::{closest_pair, reentrancy, sign, Body, Group, Loop};
use super::params::ScanParams;
use crate::{Error, Result};
use bodymark_mesh::{DVec3, SurfacePoint};

/// Slice spacing of the coarse scans, as a fraction of stature (§4.2: 5 mm on a 1.7 m body
/// is the scanner's own vertical step; 0.005 S).
const STEP: f64 = 0.005;
/// Bisection steps that refine a branching level (each halves the bracket; 10 → S/200/1024).
const BISECT: usize = 10;
/// Closest approach of an arm's loop to the trunk's below the armpit under which the arm
/// counts as touching the body (fraction of stature; 0.0015 S is 2.5 mm on a 1.7 m body).
const TOUCH: f64 = 0.0015;

/// The slice features of one body: the levels the landmarks are placed from.
#[derive(Debug, Clone)]
pub struct Features {
    /// Stature.
    pub stature: f64,
    /// The highest vertex (vertex index).
    pub top_vertex: u32,
    /// Axilla level per side (the highest level where the arm's loop is apart from the
    /// torso's) and the midpoint of the closest points of the two loops there.
    pub axilla: [(f64, DVec3); 2],
    /// Re-entrancy (deepest convexity defect) of the merged loop just above each axilla, in
    /// fractions of stature.
    pub axilla_reentrancy: [f64; 2],
    /// Crotch level (the highest level where the two legs' loops are apart) and the midpoint
    /// of their closest points there.
    pub crotch: (f64, DVec3),
    /// Level of the narrowest head/torso slice between the shoulders and the head.
    pub neck: f64,
    /// Level of the narrowest torso slice between crotch and axillae.
    pub waist: f64,
    /// Level of the widest torso-and-legs slice between crotch and waist.
    pub hip: f64,
}

fn refuse(why: impl Into<String>) -> Error {
    Error::Input(format!(
        "scan: {}; the scan method needs an upright body in the reference posture (standing, \
         arms held a little away from the torso, feet apart), as paper 004 §3.1 scans it",
        why.into()
    ))
}

/// The largest closed loop of a group in a slice (§4.2: data partitioned by body segment).
fn largest(loops: &[Loop], g: Group) -> Option<&Loop> {
    loops.iter().find(|l| l.closed && l.group == g)
}

/// The largest loop of the head or torso (the body's central piece).
fn central(loops: &[Loop]) -> Option<&Loop> {
    loops
        .iter()
        .find(|l| l.closed && matches!(l.group, Group::Torso | Group::Head))
}

/// Scan levels from `from` down to `to` (`from > to`) for the first where `apart` holds, then
/// bisect to the branching level. Returns the level just below the branch (where `apart`
/// still holds). §4.2: branching points (armpits, crotch) where one loop becomes two.
fn branch_level(body: &Body, from: f64, to: f64, apart: impl Fn(&[Loop]) -> bool) -> Option<f64> {
    let s = body.stature;
    let step = STEP * s;
    let mut upper = from;
    if apart(&body.slice(upper)) {
        return None; // apart already at the top of the range: no branching in it
    }
    let mut h = from - step;
    while h >= to {
        if apart(&body.slice(h)) {
            // confirm it stays apart one step lower (not a sliver)
            if !apart(&body.slice(h - step)) {
                upper = h;
                h -= step;
                continue;
            }
            let (mut lo, mut hi) = (h, upper);
            for _ in 0..BISECT {
                let mid = 0.5 * (lo + hi);
                if apart(&body.slice(mid)) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            return Some(lo);
        }
        upper = h;
        h -= step;
    }
    None
}

/// The level in `[lo, hi]` (coarse steps of `step` S) where `value` is smallest (§4.2: minimum
/// and maximum convex hulls).
fn argmin_level(
    body: &Body,
    lo: f64,
    hi: f64,
    step: f64,
    value: impl Fn(&[Loop]) -> Option<f64>,
) -> Option<f64> {
    let s = body.stature;
    let n = ((hi - lo) / (step * s)).floor().max(0.0) as usize;
    let mut best: Option<(f64, f64)> = None;
    for k in 0..=n {
        let h = lo + k as f64 * step * s;
        if let Some(v) = value(&body.slice(h)) {
            if best.is_none_or(|b| v < b.0) {
                best = Some((v, h));
            }
        }
    }
    best.map(|b| b.1)
}

/// Check the posture from the segmenter's skeleton (§4.1: the subject is always in roughly
/// the reference posture; far from it the operators do not apply).
pub fn check_posture(body: &Body, skeleton: &bodymark_segment::Skeleton) -> Result<()> {
    let s = body.stature;
    // depth of the whole body in the frame: standing bodies are shallow
    let (mut fmin, mut fmax) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in &body.mesh.positions {
        let c = body.coords(*p);
        fmin = fmin.min(c.y);
        fmax = fmax.max(c.y);
    }
    let depth = (fmax - fmin) / s;
    if depth > 0.5 {
        return Err(refuse(format!(
            "the body is {:.0}% of its height deep along the front axis (standing bodies: under \
             50%): sitting, crouching, kneeling, bending or striding",
            depth * 100.0
        )));
    }
    for (side, name) in [(0, "left"), (1, "right")] {
        let sfx = ["_l", "_r"][side];
        let j = |n: &str| skeleton.joint(&format!("{n}{sfx}"));
        if let (Some(hip), Some(knee), Some(ankle)) = (j("hip"), j("knee"), j("ankle")) {
            let (t, k) = (knee - hip, ankle - knee);
            let thigh = t
                .normalize_or_zero()
                .dot(-body.up)
                .clamp(-1.0, 1.0)
                .acos()
                .to_degrees();
            let bend = t
                .normalize_or_zero()
                .dot(k.normalize_or_zero())
                .clamp(-1.0, 1.0)
                .acos()
                .to_degrees();
            if thigh > 40.0 || bend > 45.0 {
                return Err(refuse(format!(
                    "the {name} thigh is {thigh:.0}° from vertical and the knee bent {bend:.0}° \
                     (sitting, squatting or kneeling)"
                )));
            }
        }
    }
    Ok(())
}

/// Find the slice features of a body (§4.2), or refuse a body far from the reference posture.
pub fn features(body: &Body) -> Result<Features> {
    let s = body.stature;
    if s.is_nan() || s <= 0.0 {
        return Err(refuse("the mesh has no height"));
    }
    let top_vertex = (0..body.mesh.vertex_count())
        .max_by(|&a, &b| {
            let ha = body.coords(body.mesh.positions[a]).z;
            let hb = body.coords(body.mesh.positions[b]).z;
            ha.total_cmp(&hb).then(b.cmp(&a))
        })
        .unwrap_or(0) as u32;
    // Armpits: from below the head down to the hips, the first level where the arm's loop
    // stands apart from the torso's.
    let mut axilla = [(0.0, DVec3::ZERO); 2];
    let mut axilla_reentrancy = [0.0; 2];
    for side in 0..2 {
        let apart = |l: &[Loop]| {
            largest(l, Group::Arm(side)).is_some() && largest(l, Group::Torso).is_some()
        };
        let name = ["left", "right"][side];
        let h = branch_level(body, 0.9 * s, 0.45 * s, apart).ok_or_else(|| {
            refuse(format!(
                "the {name} arm is nowhere apart from the torso between shoulder and hip \
                 (arms against the body, raised, or crossed)"
            ))
        })?;
        // the arm must hang from the armpit: reach well below it, and not far above it
        let (lo, hi) = (0..body.mesh.vertex_count())
            .filter(|&v| body.groups[v] == Group::Arm(side))
            .map(|v| body.coords(body.mesh.positions[v]).z)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), z| {
                (a.min(z), b.max(z))
            });
        if lo > h - 0.08 * s || hi > h + 0.15 * s {
            return Err(refuse(format!(
                "the {name} arm does not hang from the armpit (it reaches from {:.0}% to {:.0}% \
                 of stature around an armpit at {:.0}%): arms raised, horizontal or bent up",
                100.0 * lo / s,
                100.0 * hi / s,
                100.0 * h / s
            )));
        }
        // ... and touch the body nowhere below it (hands on the hips, arms folded)
        let mut k = h - 0.04 * s;
        while k > lo.max(0.25 * s) {
            let loops = body.slice(k);
            let merged = loops.iter().any(|l| {
                matches!(l.group, Group::Torso | Group::Leg(_))
                    && l.votes.iter().any(|v| v.0 == Group::Arm(side) && v.1 >= 2)
            });
            let trunk = loops
                .iter()
                .filter(|l| matches!(l.group, Group::Torso | Group::Leg(_)));
            // (the upper arm of a relaxed pose hangs close to the chest: only the forearm and
            // hand, more than 0.1 S below the armpit, are held to the clearance)
            let close = k < h - 0.1 * s
                && loops
                    .iter()
                    .filter(|l| l.group == Group::Arm(side))
                    .any(|a| trunk.clone().any(|t| closest_pair(a, t).2 < TOUCH * s));
            let touching = merged || close;
            if touching {
                return Err(refuse(format!(
                    "the {name} arm touches the body {:.0}% of stature above the floor \
                     (hands on the hips, arms folded or against the body)",
                    100.0 * k / s
                )));
            }
            k -= 0.01 * s;
        }
        let loops = body.slice(h);
        let (arm, torso) = (
            largest(&loops, Group::Arm(side)).expect("apart"),
            largest(&loops, Group::Torso).expect("apart"),
        );
        let (i, j, _) = closest_pair(arm, torso);
        axilla[side] = (h, 0.5 * (arm.points[i] + torso.points[j]));
        // re-entrancy of the merged loop 1% of stature above
        axilla_reentrancy[side] =
            central(&body.slice(h + 0.01 * s)).map_or(0.0, |l| reentrancy(l).0 / s);
    }
    if (axilla[0].0 - axilla[1].0).abs() > 0.06 * s {
        return Err(refuse(format!(
            "the armpits are {:.0}% of stature apart in height (a raised or twisted shoulder)",
            100.0 * (axilla[0].0 - axilla[1].0).abs() / s
        )));
    }
    let ax = 0.5 * (axilla[0].0 + axilla[1].0);
    // Crotch: below the axillae, the first level where both legs have their own loop.
    let legs_apart =
        |l: &[Loop]| largest(l, Group::Leg(0)).is_some() && largest(l, Group::Leg(1)).is_some();
    let ch = branch_level(body, ax - 0.05 * s, 0.2 * s, legs_apart)
        .ok_or_else(|| refuse("the legs are nowhere apart (legs together or crossed)"))?;
    if ch < 0.33 * s {
        return Err(refuse(format!(
            "the legs separate only {:.0}% of stature above the floor (crotch expected above \
             40%): thighs touching",
            100.0 * ch / s
        )));
    }
    let loops = body.slice(ch);
    let (a, b) = (
        largest(&loops, Group::Leg(0)).expect("apart"),
        largest(&loops, Group::Leg(1)).expect("apart"),
    );
    let (i, j, _) = closest_pair(a, b);
    let crotch = (ch, 0.5 * (a.points[i] + b.points[j]));
    // Neck: the narrowest head/torso slice between the shoulders and the head.
    let neck = argmin_level(body, ax + 0.02 * s, s - 0.06 * s, STEP / 2.0, |l| {
        central(l).map(Loop::girth)
    })
    .ok_or_else(|| refuse("no neck slice found"))?;
    // Waist: the narrowest torso slice between the crotch and the armpits.
    let span = ax - ch;
    let waist = argmin_level(body, ch + 0.3 * span, ch + 0.85 * span, STEP, |l| {
        largest(l, Group::Torso).map(Loop::girth)
    })
    .ok_or_else(|| refuse("no torso slice found between crotch and armpits"))?;
    // Hips: the widest torso-and-legs slice between the crotch and the waist.
    let width = |l: &[Loop]| {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for lp in l
            .iter()
            .filter(|x| matches!(x.group, Group::Torso | Group::Leg(_)))
        {
            for p in &lp.lf {
                lo = lo.min(p[0]);
                hi = hi.max(p[0]);
            }
        }
        (hi > lo).then(|| -(hi - lo))
    };
    let hip = argmin_level(body, ch - 0.01 * s, waist, STEP, width).unwrap_or(ch);
    Ok(Features {
        stature: s,
        top_vertex,
        axilla,
        axilla_reentrancy,
        crotch,
        neck,
        waist,
        hip,
    })
}

/// A landmark placed by the rules: surface point, position, confidence factor.
pub type Placed = (SurfacePoint, DVec3, f64);

/// The landmarks this method places, in catalog order.
pub const LANDMARKS: [&str; 21] = [
    "head_top",
    "neck_front",
    "neck_back",
    "crotch",
    "acromion_l",
    "acromion_r",
    "axilla_l",
    "axilla_r",
    "waist_l",
    "waist_r",
    "hip_l",
    "hip_r",
    "knee_l",
    "knee_r",
    "ankle_l",
    "ankle_r",
    "heel_l",
    "heel_r",
    "toe_l",
    "toe_r",
    "navel",
];

/// Place one landmark from the features with the parameters (§4.3: each landmark is an
/// operator on a slice at its feature's level plus a tuned offset). `None` when the slice it
/// needs is empty.
pub fn place(body: &Body, f: &Features, p: &ScanParams, name: &str) -> Option<Placed> {
    let s = f.stature;
    let side = if name.ends_with("_r") { 1 } else { 0 };
    let sg = sign(side);
    let at = |pos: DVec3, c: f64| body.snap(pos).map(|(sp, x)| (sp, x, c));
    match name {
        "head_top" => {
            // the vertex: down the vertical through the centre of the head's top slice
            let loops = body.slice(s - 0.04 * s);
            let hit = central(&loops).and_then(|c| {
                let from = body.point(c.centre[0], c.centre[1] + p.head_df * s, 1.1 * s);
                body.cast(from, -body.up)
            });
            match hit {
                Some((sp, x)) if body.coords(x).z > s - 0.04 * s => Some((sp, x, 1.0)),
                _ => at(body.mesh.positions[f.top_vertex as usize], 0.8),
            }
        }
        "neck_front" | "neck_back" => {
            let (dh, dir) = if name == "neck_front" {
                (p.neck_front_dh, 1.0)
            } else {
                (p.neck_back_dh, -1.0)
            };
            let loops = body.slice(f.neck + dh * s);
            let c = central(&loops)?;
            let best = c
                .crossings(0, c.centre[0])
                .into_iter()
                .max_by(|a, b| (a.0 * dir).total_cmp(&(b.0 * dir)))
                .map(|x| x.1)
                .unwrap_or_else(|| c.points[c.extreme([0.0, dir])]);
            at(best, 0.9)
        }
        "crotch" => {
            let c = body.coords(f.crotch.1);
            let from = body.point(c.x, c.y + p.crotch_df * s, c.z - 0.05 * s);
            match body.cast(from, body.up) {
                Some((sp, x)) if body.coords(x).z < c.z + 0.05 * s => Some((sp, x, 0.9)),
                _ => at(f.crotch.1, 0.6),
            }
        }
        "acromion_l" | "acromion_r" => {
            let loops = body.slice(f.axilla[side].0 + p.acromion_dh * s);
            let mut best: Option<(f64, [f64; 2])> = None;
            for l in loops
                .iter()
                .filter(|l| matches!(l.group, Group::Torso | Group::Arm(_) | Group::Head))
            {
                let i = l.extreme([sg, 0.0]);
                let v = l.lf[i][0] * sg;
                if best.is_none_or(|b| v > b.0) {
                    best = Some((v, l.lf[i]));
                }
            }
            let (_, e) = best?;
            let from = body.point(
                e[0] - sg * p.acromion_dl * s,
                e[1] + p.acromion_df * s,
                1.1 * s,
            );
            body.cast(from, -body.up).map(|(sp, x)| (sp, x, 0.8))
        }
        "axilla_l" | "axilla_r" => {
            let x = f.axilla[side].1 + body.up * (p.axilla_dh * s) + body.front * (p.axilla_df * s);
            let c = (f.axilla_reentrancy[side] / 0.02).clamp(0.3, 1.0);
            at(x, c)
        }
        "waist_l" | "waist_r" => {
            let ax = 0.5 * (f.axilla[0].0 + f.axilla[1].0);
            let ruled = f.crotch.0 + p.waist_fraction * (ax - f.crotch.0);
            let level = (1.0 - p.waist_blend) * f.waist + p.waist_blend * ruled;
            let loops = body.slice(level + p.waist_dh * s);
            let t = largest(&loops, Group::Torso)?;
            let best = t
                .crossings(1, t.centre[1] + p.waist_df * s)
                .into_iter()
                .max_by(|a, b| (a.0 * sg).total_cmp(&(b.0 * sg)))
                .map(|x| x.1)
                .unwrap_or_else(|| t.points[t.extreme([sg, 0.0])]);
            at(best, 0.8)
        }
        "hip_l" | "hip_r" => {
            let ax = 0.5 * (f.axilla[0].0 + f.axilla[1].0);
            let ruled = f.crotch.0 + p.hip_fraction * (ax - f.crotch.0);
            let level = (1.0 - p.hip_blend) * f.hip + p.hip_blend * ruled;
            let loops = body.slice(level + p.hip_dh * s);
            let mut best: Option<(f64, DVec3)> = None;
            for l in loops
                .iter()
                .filter(|l| matches!(l.group, Group::Torso | Group::Leg(_)))
            {
                let i = l.extreme([sg, 0.0]);
                let cand = l
                    .crossings(1, l.centre[1] + p.hip_df * s)
                    .into_iter()
                    .max_by(|a, b| (a.0 * sg).total_cmp(&(b.0 * sg)))
                    .unwrap_or((l.lf[i][0], l.points[i]));
                let v = cand.0 * sg;
                if best.is_none_or(|b| v > b.0) {
                    best = Some((v, cand.1));
                }
            }
            at(best?.1, 0.7)
        }
        "knee_l" | "knee_r" => {
            let loops = body.slice(f.crotch.0 * p.knee_fraction);
            let l = largest(&loops, Group::Leg(side))?;
            let i = l.extreme([p.knee_lateral * sg, 1.0]);
            at(l.points[i], 0.7)
        }
        "ankle_l" | "ankle_r" => {
            let loops = body.slice(f.crotch.0 * p.ankle_fraction);
            let l = largest(&loops, Group::Leg(side))
                .or_else(|| loops.iter().find(|l| l.group == Group::Leg(side)))?;
            let i = l.extreme([sg, p.ankle_front]);
            at(l.points[i], 0.7)
        }
        "heel_l" | "heel_r" | "toe_l" | "toe_r" => {
            let dir = if name.starts_with("toe") { 1.0 } else { -1.0 };
            let bottom = (0..body.mesh.vertex_count())
                .filter(|&v| body.groups[v] == Group::Leg(side))
                .map(|v| body.coords(body.mesh.positions[v]).z)
                .fold(f64::INFINITY, f64::min);
            let hmax = bottom + if dir > 0.0 { p.toe_hmax } else { p.heel_hmax } * s;
            let lat = if dir > 0.0 { -p.toe_medial } else { 0.0 };
            let mut best: Option<(f64, usize)> = None;
            for (v, pos) in body.mesh.positions.iter().enumerate() {
                if body.groups[v] != Group::Leg(side) {
                    continue;
                }
                let c = body.coords(*pos);
                if c.z > hmax {
                    continue;
                }
                let score = c.y * dir + lat * sg * c.x;
                if best.is_none_or(|b| score > b.0) {
                    best = Some((score, v));
                }
            }
            at(body.mesh.positions[best?.1], 0.8)
        }
        "navel" => {
            let loops = body.slice(
                f.crotch.0
                    + p.navel_fraction * (0.5 * (f.axilla[0].0 + f.axilla[1].0) - f.crotch.0),
            );
            let t = largest(&loops, Group::Torso)?;
            let best = t
                .crossings(0, t.centre[0])
                .into_iter()
                .max_by(|a, b| a.0.total_cmp(&b.0))
                .map(|x| x.1)?;
            // the navel is a pit: step into it by the tuned depth
            at(best - body.front * (p.navel_depth * s), 0.5)
        }
        _ => None,
    }
}
