//! Clothing over a synthetic body, as a scanner sees it (issue 22): the body's surface is
//! sampled as points, each garment moves, removes or adds points (a tight layer follows the
//! skin, a loose one hangs from the widest part above it and bridges the hollows, a skirt or
//! a dress is one tube round both legs), and the points are made into one closed surface by
//! the implicit reconstruction of [`bodymark_cloud`] — which is also what a scanner's software
//! does. Only the outside is kept: the legs inside a dress are gone, as they are from a scan.
//!
//! The garments are built along the vertical of a standing body (the generator's bodies
//! stand on `z = 0` and face −Y), so the loose ones need a standing pose
//! ([`Outfit::needs_standing`]).

use crate::{Error, Result};
use bodymark_cloud::knn::PointIndex;
use bodymark_cloud::{reconstruct, ReconstructOptions};
use bodymark_measure::hull::convex_hull;
use bodymark_mesh::bvh::Bvh;
use bodymark_mesh::holes::fill_holes_fair;
use bodymark_mesh::repair::{repair, RepairOptions};
use bodymark_mesh::sample::sample_surface_with;
use bodymark_mesh::simplify::{simplify, SimplifyOptions};
use bodymark_mesh::{DVec3, Mesh, SurfacePoint};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// `parts17` indices (`catalog::PARTS17`).
pub(crate) mod p17 {
    pub const HEAD: i32 = 0;
    pub const NECK: i32 = 1;
    pub const CHEST: i32 = 2;
    pub const ABDOMEN: i32 = 3;
    pub const PELVIS: i32 = 4;
    pub const UPPER_ARM: [i32; 2] = [5, 6];
    pub const FOREARM: [i32; 2] = [7, 8];
    pub const THIGH: [i32; 2] = [11, 12];
    pub const SHANK: [i32; 2] = [13, 14];
}

/// One garment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Garment {
    /// A tight suit as sizing surveys ask for: torso, arms to the wrists and legs to the
    /// ankles, 1–3 mm over the skin.
    Tight,
    /// A T-shirt: the torso to the hips, hanging from the chest with 5–15 mm of ease, and
    /// short sleeves.
    Tshirt,
    /// A hoodie: a loose torso to below the hips (15–30 mm of ease), long sleeves, and a hood
    /// over the back and top of the head that leaves the face open.
    Hoodie,
    /// Trousers: the pelvis to the ankles, each leg its own tube hanging from the thigh.
    Trousers,
    /// A skirt: the waist to the knees, one tube round both legs.
    Skirt,
    /// A sleeveless dress: the armpits to mid-calf, one tube round the torso and both legs.
    Dress,
}

/// Every garment, in the order of [`Garment::name`].
pub const GARMENTS: [Garment; 6] = [
    Garment::Tight,
    Garment::Tshirt,
    Garment::Hoodie,
    Garment::Trousers,
    Garment::Skirt,
    Garment::Dress,
];

impl Garment {
    /// The name used on the command line and in `dataset.json`.
    pub fn name(self) -> &'static str {
        match self {
            Garment::Tight => "tight",
            Garment::Tshirt => "tshirt",
            Garment::Hoodie => "hoodie",
            Garment::Trousers => "trousers",
            Garment::Skirt => "skirt",
            Garment::Dress => "dress",
        }
    }

    /// The garment of `name`.
    pub fn from_name(name: &str) -> Option<Garment> {
        GARMENTS.iter().copied().find(|g| g.name() == name)
    }

    fn covers_top(self) -> bool {
        matches!(self, Garment::Tshirt | Garment::Hoodie | Garment::Dress)
    }

    fn covers_legs(self) -> bool {
        matches!(self, Garment::Trousers | Garment::Skirt | Garment::Dress)
    }
}

/// What a body wears: garments that do not overlap (one top, one bottom, or a dress; a tight
/// suit alone).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Outfit(pub Vec<Garment>);

/// The outfits `clothes=random` draws from (one each, uniformly), the unclothed body (left
/// as it is, not reconstructed) among them.
pub const RANDOM_OUTFITS: [&[Garment]; 6] = [
    &[],
    &[Garment::Tight],
    &[Garment::Tshirt, Garment::Trousers],
    &[Garment::Hoodie, Garment::Trousers],
    &[Garment::Tshirt, Garment::Skirt],
    &[Garment::Dress],
];

impl Outfit {
    /// Parse `tshirt+trousers`, `dress`, … (garment names joined by `+`); `bare` is no
    /// garment, the body still made into points and back into a surface like the clothed
    /// ones (the control that separates the garments' effect from the reconstruction's).
    ///
    /// # Errors
    /// [`Error::Option`] for an unknown garment or garments that overlap.
    pub fn parse(spec: &str) -> Result<Outfit> {
        if spec == "bare" {
            return Ok(Outfit(Vec::new()));
        }
        let mut v = Vec::new();
        for name in spec.split('+').map(str::trim) {
            let g = Garment::from_name(name).ok_or_else(|| {
                Error::option(
                    "--augment",
                    format!(
                        "unknown garment '{name}' in clothes={spec}; use {} joined by '+', or random",
                        GARMENTS.map(|g| g.name()).join(", ")
                    ),
                )
            })?;
            if !v.contains(&g) {
                v.push(g);
            }
        }
        let o = Outfit(v);
        o.check(spec)?;
        Ok(o)
    }

    fn check(&self, spec: &str) -> Result<()> {
        let tops = self.0.iter().filter(|g| g.covers_top()).count();
        let bottoms = self.0.iter().filter(|g| g.covers_legs()).count();
        let tight = self.0.contains(&Garment::Tight);
        if tops > 1 || bottoms > 1 || (tight && self.0.len() > 1) {
            return Err(Error::option(
                "--augment",
                format!("clothes={spec}: the garments overlap; wear one top and one bottom, a dress, or tight alone"),
            ));
        }
        Ok(())
    }

    /// The outfit's name (`tshirt+trousers`; `bare` for no garment).
    pub fn name(&self) -> String {
        if self.0.is_empty() {
            "bare".into()
        } else {
            self.0
                .iter()
                .map(|g| g.name())
                .collect::<Vec<_>>()
                .join("+")
        }
    }

    /// Whether it has a loose garment, which is built along a standing body's vertical.
    pub fn needs_standing(&self) -> bool {
        self.0.iter().any(|g| *g != Garment::Tight)
    }
}

/// Levels and axes of the body the garments are cut to (metres, `z` up, the body facing −Y).
#[derive(Debug, Clone, Copy)]
pub struct BodyLevels {
    /// The crotch (lowest point of the pelvis part).
    pub crotch: f64,
    /// The natural waist (the `spine03` joint's height).
    pub waist: f64,
    /// The armpits (the shoulder joints less 4% of the stature).
    pub armpit: f64,
    /// The knees (the `lowerleg01` joints).
    pub knee: f64,
    /// The ankles (the `foot` joints).
    pub ankle: f64,
    /// Stature.
    pub stature: f64,
    /// The shoulder joints (left, right).
    pub shoulder: [DVec3; 2],
    /// The elbows (left, right).
    pub elbow: [DVec3; 2],
    /// The centre of the head part.
    pub head_centre: DVec3,
}

/// A clothed body: the new surface, and how far each landmark's garment surface lies from
/// the body's own point.
#[derive(Debug, Clone)]
pub struct Clothed {
    /// The closed surface of body and garments.
    pub mesh: Mesh,
    /// `parts17` label of each vertex (of the nearest body vertex).
    pub parts17: Vec<i32>,
    /// Each input landmark on the new surface (the closest point) and its distance from the
    /// body's point, metres.
    pub landmarks: Vec<(SurfacePoint, f64)>,
}

/// A point of the cloud being dressed.
#[derive(Debug, Clone, Copy)]
struct Pt {
    p: DVec3,
    n: DVec3,
    /// `parts17` label, −1 for points a garment made.
    part: i32,
    /// Under a garment (or made by one): wrinkles apply.
    dressed: bool,
}

/// A smooth wrinkle field: a sum of six plane waves of 5–15 cm wavelength in random
/// directions (`amplitude` in metres: the peak is at most twice it).
struct Wrinkles(Vec<(DVec3, f64, f64)>);

impl Wrinkles {
    fn new<R: Rng>(rng: &mut R, amplitude: f64) -> Wrinkles {
        Wrinkles(
            (0..6)
                .map(|_| {
                    let d = loop {
                        let v = DVec3::new(
                            rng.random_range(-1.0..1.0),
                            rng.random_range(-1.0..1.0),
                            rng.random_range(-1.0..1.0),
                        );
                        if (0.01..1.0).contains(&v.length_squared()) {
                            break v.normalize();
                        }
                    };
                    let lambda = rng.random_range(0.05..0.15);
                    let phase = rng.random_range(0.0..std::f64::consts::TAU);
                    (d * (std::f64::consts::TAU / lambda), phase, amplitude / 3.0)
                })
                .collect(),
        )
    }

    fn at(&self, p: DVec3) -> f64 {
        self.0
            .iter()
            .map(|(k, ph, a)| a * (k.dot(p) + ph).sin())
            .sum()
    }
}

/// A tube garment: between heights `lo` and `hi`, the points of `members` are replaced by
/// the convex outline of each height's slice (`groups`: each its own outline, e.g. one per
/// trouser leg), hanging from the slice above (`drape` scales the outline above per slice:
/// below 1 tapers, above 1 flares), `ease` outside it.
struct Tube {
    lo: f64,
    hi: f64,
    groups: Vec<Vec<i32>>,
    ease: f64,
    drape: f64,
    /// Close the bottom with a ring of points facing down (a hem the legs come out of).
    hem: bool,
    /// Close the top with a ring facing up (a waistband or a strapless top).
    rim: bool,
    /// Worn over the garments below it (a top over trousers): their fabric in its height is
    /// covered like the body.
    over: bool,
}

/// Slice thickness and point spacing of the garments (metres).
const DZ: f64 = 0.006;
const STEP: f64 = 0.004;

/// Points of the body's surface (about 4 mm apart).
const BODY_POINTS: usize = 120_000;

/// Dress `body` (metres, standing on `z = 0`, facing −Y) in `outfit`. `parts17` labels its
/// vertices, `landmarks` are the body's true points, `vertices` the size of the result (the
/// reconstruction runs at about 150,000 vertices and is simplified to it). Deterministic in `rng`.
///
/// # Errors
/// [`Error::Option`] when the reconstruction fails (a degenerate body).
pub fn dress<R: Rng>(
    body: &Mesh,
    parts17: &[i32],
    levels: &BodyLevels,
    outfit: &Outfit,
    landmarks: &[DVec3],
    vertices: usize,
    rng: &mut R,
) -> Result<Clothed> {
    let samples = sample_surface_with(body, BODY_POINTS, || rng.random::<f64>());
    let mut pts: Vec<Pt> = samples
        .iter()
        .map(|s| {
            let f = body.faces[s.face as usize];
            Pt {
                p: s.position,
                n: s.normal,
                part: parts17[f[0] as usize],
                dressed: false,
            }
        })
        .collect();
    let scale = levels.stature / 1.7;
    let mut jitter = |lo: f64, hi: f64| rng.random_range(lo..hi);

    // Offsets along the normal per point (ease, metres).
    let mut offset = vec![0.0f64; pts.len()];
    let mut tubes = Vec::new();
    let torso = [p17::CHEST, p17::ABDOMEN, p17::PELVIS];
    let arms_upper = p17::UPPER_ARM;
    let arms_lower = p17::FOREARM;
    let legs: Vec<i32> = p17::THIGH.iter().chain(&p17::SHANK).copied().collect();
    let mut wrinkle_amp: f64 = 0.0;
    for g in &outfit.0 {
        match g {
            Garment::Tight => {
                let e = jitter(0.001, 0.003);
                for (i, q) in pts.iter().enumerate() {
                    let covered = torso.contains(&q.part)
                        || arms_upper.contains(&q.part)
                        || arms_lower.contains(&q.part)
                        || legs.contains(&q.part);
                    if covered {
                        offset[i] = e;
                    }
                }
                wrinkle_amp = wrinkle_amp.max(0.0003);
            }
            Garment::Tshirt | Garment::Hoodie => {
                let hoodie = *g == Garment::Hoodie;
                let ease = if hoodie {
                    jitter(0.015, 0.03)
                } else {
                    jitter(0.005, 0.015)
                };
                let sleeve = ease * 0.6;
                for (i, q) in pts.iter().enumerate() {
                    let side = arms_upper
                        .iter()
                        .position(|&a| a == q.part)
                        .or_else(|| arms_lower.iter().position(|&a| a == q.part));
                    let covered = if let Some(s) = side {
                        hoodie || {
                            // short sleeve: the upper arm's first 55% from the shoulder
                            let (a, b) = (levels.shoulder[s], levels.elbow[s]);
                            let t = (q.p - a).dot(b - a) / (b - a).length_squared().max(1e-9);
                            arms_upper.contains(&q.part) && t < 0.55
                        }
                    } else {
                        q.part == p17::NECK && hoodie || torso.contains(&q.part)
                    };
                    if covered {
                        offset[i] = if side.is_some() { sleeve } else { ease * 0.8 };
                    }
                    if hoodie && q.part == p17::HEAD {
                        // the hood: the back and top of the head, the face left open
                        let d = (q.p - levels.head_centre).normalize_or_zero();
                        if d.dot(DVec3::NEG_Y) < 0.35 {
                            offset[i] = ease * 1.2;
                        }
                    }
                }
                let hem = if hoodie {
                    levels.crotch + 0.06 * scale
                } else {
                    levels.crotch + 0.1 * scale
                };
                tubes.push(Tube {
                    lo: hem,
                    hi: levels.armpit,
                    groups: vec![torso.to_vec()],
                    ease,
                    drape: 0.996,
                    hem: true,
                    rim: false,
                    over: true,
                });
                wrinkle_amp = wrinkle_amp.max(if hoodie { 0.002 } else { 0.0012 });
            }
            Garment::Trousers => {
                let ease = jitter(0.006, 0.015);
                let split = levels.crotch + 0.03 * scale;
                let hem = levels.ankle + 0.03 * scale;
                for (i, q) in pts.iter().enumerate() {
                    if (q.part == p17::PELVIS || legs.contains(&q.part)) && q.p.z > hem {
                        offset[i] = offset[i].max(ease * 0.3);
                    }
                }
                tubes.push(Tube {
                    lo: split,
                    hi: levels.waist,
                    groups: vec![vec![p17::PELVIS, p17::ABDOMEN]],
                    ease: ease * 0.5,
                    drape: 1.0,
                    hem: false,
                    rim: true,
                    over: false,
                });
                for s in 0..2 {
                    tubes.push(Tube {
                        lo: hem,
                        hi: split,
                        groups: vec![vec![p17::THIGH[s], p17::SHANK[s]]],
                        ease,
                        drape: 0.985,
                        hem: true,
                        rim: false,
                        over: false,
                    });
                }
                wrinkle_amp = wrinkle_amp.max(0.0012);
            }
            Garment::Skirt | Garment::Dress => {
                let dress = *g == Garment::Dress;
                let ease = jitter(0.006, 0.015);
                let lo = if dress {
                    levels.ankle + (levels.knee - levels.ankle) * jitter(0.3, 0.6)
                } else {
                    levels.knee + (levels.crotch - levels.knee) * jitter(-0.1, 0.4)
                };
                let hi = if dress { levels.armpit } else { levels.waist };
                let mut group = vec![p17::PELVIS];
                group.extend(&legs);
                group.push(p17::ABDOMEN);
                if dress {
                    group.push(p17::CHEST);
                }
                tubes.push(Tube {
                    lo,
                    hi,
                    groups: vec![group],
                    ease,
                    drape: jitter(1.0005, 1.003),
                    hem: true,
                    rim: true,
                    over: false,
                });
                wrinkle_amp = wrinkle_amp.max(0.0015);
            }
        }
    }
    for (q, &e) in pts.iter_mut().zip(&offset) {
        if e > 0.0 {
            q.p += q.n * e;
            q.dressed = true;
        }
    }
    // Bottoms first, tops over them.
    tubes.sort_by_key(|t| t.over);
    for t in &tubes {
        apply_tube(&mut pts, t);
    }
    if wrinkle_amp > 0.0 {
        let w = Wrinkles::new(rng, wrinkle_amp);
        for q in pts.iter_mut().filter(|q| q.dressed) {
            q.p += q.n * w.at(q.p);
        }
    }

    let positions: Vec<DVec3> = pts.iter().map(|q| q.p).collect();
    let normals: Vec<DVec3> = pts.iter().map(|q| q.n).collect();
    // The default 150,000-vertex grid (7 mm on an adult): finer than the gaps between
    // the arms and the torso, which a coarser grid closes.
    let opts = ReconstructOptions {
        outlier_sigma: None,
        ..Default::default()
    };
    let rec = reconstruct(&positions, Some(&normals), &opts)
        .map_err(|e| Error::option("--augment", format!("clothes: {e}")))?;
    // Only the outside: pieces left inside the garments (a closed bubble) go.
    let mut mesh = rec.mesh;
    let topo = bodymark_mesh::topology::Topology::new(&mesh);
    if topo.components().len() > 1 {
        let main = topo.face_component();
        mesh = mesh.submesh(|f| main[f] == 0).0;
    }
    if vertices < mesh.vertex_count() {
        let fail = |e: bodymark_mesh::Error| Error::option("--augment", format!("clothes: {e}"));
        mesh = simplify(&mesh, vertices, &SimplifyOptions::default())
            .map_err(fail)?
            .mesh;
        // The simplifier can pinch thin parts (a hem's edge) into non-manifold edges and
        // duplicate faces: split and drop them, keep the body, close what opened.
        let opts = RepairOptions {
            keep_largest_only: true,
            ..Default::default()
        };
        mesh = repair(mesh, &opts).map_err(fail)?.0;
        fill_holes_fair(&mut mesh, 20);
    }
    // Parts from the nearest body vertex; landmarks to the closest point of the surface.
    let index = PointIndex::new(&body.positions)
        .map_err(|e| Error::option("--augment", format!("clothes: {e}")))?;
    let parts = mesh
        .positions
        .iter()
        .map(|p| parts17[index.nearest(*p).0])
        .collect();
    let bvh = Bvh::new(&mesh);
    let lms = landmarks
        .iter()
        .map(|x| {
            let h = bvh.closest_point(*x);
            (h.point, h.distance)
        })
        .collect();
    Ok(Clothed {
        mesh,
        parts17: parts,
        landmarks: lms,
    })
}

/// Whether 2-D point `q` lies inside the counter-clockwise convex polygon `poly` by more
/// than `margin`.
fn inside(poly: &[[f64; 2]], q: [f64; 2], margin: f64) -> bool {
    if poly.len() < 3 {
        return false;
    }
    (0..poly.len()).all(|i| {
        let a = poly[i];
        let b = poly[(i + 1) % poly.len()];
        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
        let len = (ex * ex + ey * ey).sqrt().max(1e-12);
        // left of the edge (inside) by more than the margin
        (ex * (q[1] - a[1]) - ey * (q[0] - a[0])) / len > margin
    })
}

/// The convex outline (counter-clockwise corners) of 2-D points.
fn outline(points: &[[f64; 2]]) -> Vec<[f64; 2]> {
    convex_hull(points).into_iter().map(|i| points[i]).collect()
}

/// The area centroid of a closed polygon (the corners' mean when it has no area): steady
/// from slice to slice, unlike the corners' mean, which follows where the hull has most
/// corners.
fn centroid(poly: &[[f64; 2]]) -> [f64; 2] {
    let (mut a, mut cx, mut cy) = (0.0, 0.0, 0.0);
    for i in 0..poly.len() {
        let (p, q) = (poly[i], poly[(i + 1) % poly.len()]);
        let w = p[0] * q[1] - q[0] * p[1];
        a += w;
        cx += (p[0] + q[0]) * w;
        cy += (p[1] + q[1]) * w;
    }
    if a.abs() > 1e-12 {
        return [cx / (3.0 * a), cy / (3.0 * a)];
    }
    let n = poly.len().max(1) as f64;
    let (x, y) = poly
        .iter()
        .fold((0.0, 0.0), |(x, y), p| (x + p[0], y + p[1]));
    [x / n, y / n]
}

/// Points every [`STEP`] along the closed polygon, moved `ease` outwards, with their
/// outward unit normals.
fn offset_ring(poly: &[[f64; 2]], ease: f64) -> Vec<([f64; 2], [f64; 2])> {
    let mut out = Vec::new();
    for i in 0..poly.len() {
        let a = poly[i];
        let b = poly[(i + 1) % poly.len()];
        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
        let len = (ex * ex + ey * ey).sqrt();
        if len < 1e-9 {
            continue;
        }
        // counter-clockwise: the outward normal is the edge turned clockwise
        let n = [ey / len, -ex / len];
        let k = (len / STEP).ceil().max(1.0) as usize;
        for j in 0..k {
            let t = j as f64 / k as f64;
            out.push((
                [a[0] + ex * t + n[0] * ease, a[1] + ey * t + n[1] * ease],
                n,
            ));
        }
    }
    out
}

/// Replace the tube's member points by its outline, slice by slice from the top down.
fn apply_tube(pts: &mut Vec<Pt>, t: &Tube) {
    if t.hi <= t.lo {
        return;
    }
    let slices = ((t.hi - t.lo) / DZ).ceil() as usize;
    let slice_of = |z: f64| -> Option<usize> {
        if z < t.lo || z >= t.hi {
            return None;
        }
        Some((((t.hi - z) / DZ) as usize).min(slices - 1))
    };
    let member = |q: &Pt, parts: &[i32]| parts.contains(&q.part) || (t.over && q.part < 0);
    // Member points per group and slice.
    let mut by: Vec<Vec<Vec<[f64; 2]>>> = vec![vec![Vec::new(); slices]; t.groups.len()];
    for q in pts.iter() {
        if let Some(s) = slice_of(q.p.z) {
            for (g, parts) in t.groups.iter().enumerate() {
                if member(q, parts) {
                    by[g][s].push([q.p.x, q.p.y]);
                }
            }
        }
    }
    let mut polys: Vec<Vec<Option<Vec<[f64; 2]>>>> = vec![vec![None; slices]; t.groups.len()];
    for (g, slices_g) in by.iter().enumerate() {
        let mut above: Option<Vec<[f64; 2]>> = None;
        for s in 0..slices {
            // the slice with its neighbours: more points, a steadier outline
            let mut input = slices_g[s].clone();
            if input.len() < 3 {
                above = None;
                continue;
            }
            for k in [s.wrapping_sub(1), s + 1] {
                if let Some(v) = slices_g.get(k) {
                    input.extend(v);
                }
            }
            if input.len() < 3 {
                above = None;
                continue;
            }
            if let Some(prev) = &above {
                let c_now = centroid(&outline(&input));
                let c_prev = centroid(prev);
                input.extend(prev.iter().map(|p| {
                    [
                        c_now[0] + (p[0] - c_prev[0]) * t.drape,
                        c_now[1] + (p[1] - c_prev[1]) * t.drape,
                    ]
                }));
            }
            let poly = outline(&input);
            if poly.len() >= 3 {
                above = Some(poly.clone());
                polys[g][s] = Some(poly);
            }
        }
    }
    // Remove what the tube covers: its members in its height, anything else inside its
    // outline (a hand pressed into the fabric).
    let members: Vec<i32> = t.groups.iter().flatten().copied().collect();
    pts.retain(|q| {
        let Some(s) = slice_of(q.p.z) else {
            return true;
        };
        let covered = polys.iter().any(|pg| {
            pg[s]
                .as_ref()
                .is_some_and(|poly| member(q, &members) || inside(poly, [q.p.x, q.p.y], STEP))
        });
        !covered
    });
    // What stays beside the tube in its height (an arm along a loose top, the other trouser
    // leg): the fabric gives way to it rather than passing through it.
    let beside: Vec<DVec3> = pts
        .iter()
        .filter(|q| slice_of(q.p.z).is_some())
        .map(|q| q.p)
        .collect();
    let obstacles = PointIndex::new(&beside).ok();
    let clear = |p: DVec3| {
        obstacles
            .as_ref()
            .is_none_or(|o| o.is_empty() || o.nearest(p).1 > 2.0 * STEP)
    };
    // The garment's own surface.
    for pg in &polys {
        for (s, poly) in pg.iter().enumerate() {
            let Some(poly) = poly else { continue };
            let z = t.hi - (s as f64 + 0.5) * DZ;
            let rows = (DZ / STEP).round().max(1.0) as usize;
            for r in 0..rows {
                let zr = z + DZ * ((r as f64 + 0.5) / rows as f64 - 0.5);
                for (xy, n) in offset_ring(poly, t.ease) {
                    let p = DVec3::new(xy[0], xy[1], zr);
                    if !clear(p) {
                        continue;
                    }
                    pts.push(Pt {
                        p,
                        n: DVec3::new(n[0], n[1], 0.0),
                        part: -1,
                        dressed: true,
                    });
                }
            }
        }
    }
    // A hem (facing down) or a rim (facing up): the ring between the outline and what
    // continues beyond it.
    let mut ring = |s: usize, z: f64, beyond: f64, down: bool| {
        for pg in &polys {
            let Some(poly) = &pg[s] else { continue };
            let grown: Vec<[f64; 2]> = offset_ring(poly, t.ease).into_iter().map(|r| r.0).collect();
            let grown = outline(&grown);
            // the parts beyond, each its own outline
            let mut parts: Vec<(i32, Vec<[f64; 2]>)> = Vec::new();
            for q in pts.iter() {
                if (q.p.z - beyond).abs() < DZ {
                    match parts.iter_mut().find(|(p, _)| *p == q.part) {
                        Some((_, v)) => v.push([q.p.x, q.p.y]),
                        None => parts.push((q.part, vec![[q.p.x, q.p.y]])),
                    }
                }
            }
            let holes: Vec<Vec<[f64; 2]>> = parts
                .iter()
                .filter(|(_, v)| v.len() >= 3)
                .map(|(_, v)| outline(v))
                .collect();
            let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
            for p in &grown {
                x0 = x0.min(p[0]);
                y0 = y0.min(p[1]);
                x1 = x1.max(p[0]);
                y1 = y1.max(p[1]);
            }
            let mut new = Vec::new();
            let mut y = y0;
            while y <= y1 {
                let mut x = x0;
                while x <= x1 {
                    let q = [x, y];
                    if inside(&grown, q, STEP * 0.5)
                        && !holes.iter().any(|h| inside(h, q, -STEP * 0.5))
                    {
                        new.push(Pt {
                            p: DVec3::new(x, y, z),
                            n: if down { DVec3::NEG_Z } else { DVec3::Z },
                            part: -1,
                            dressed: true,
                        });
                    }
                    x += STEP;
                }
                y += STEP;
            }
            pts.extend(new);
        }
    };
    if t.hem {
        ring(slices - 1, t.lo, t.lo - DZ, true);
    }
    if t.rim {
        ring(0, t.hi, t.hi + DZ, false);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outfits_parse_and_refuse_overlaps() {
        assert_eq!(
            Outfit::parse("tshirt+trousers").unwrap().0,
            vec![Garment::Tshirt, Garment::Trousers]
        );
        assert_eq!(Outfit::parse("dress").unwrap().name(), "dress");
        assert!(Outfit::parse("dress+trousers").is_err());
        assert!(Outfit::parse("tshirt+hoodie").is_err());
        assert!(Outfit::parse("tight+skirt").is_err());
        let e = Outfit::parse("kilt").unwrap_err().to_string();
        assert!(e.contains("kilt") && e.contains("hoodie"), "{e}");
        assert!(!Outfit(vec![Garment::Tight]).needs_standing());
        assert!(Outfit(vec![Garment::Skirt]).needs_standing());
    }

    #[test]
    fn inside_and_ring_follow_the_polygon() {
        let sq = vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        assert!(inside(&sq, [0.5, 0.5], 0.1));
        assert!(!inside(&sq, [0.5, 0.5], 0.6));
        assert!(!inside(&sq, [1.2, 0.5], 0.0));
        assert!(inside(&sq, [1.05, 0.5], -0.1));
        let ring = offset_ring(&sq, 0.1);
        // every point 0.1 outside the square, its normal pointing away from the centre
        for (p, n) in &ring {
            let dx = (p[0] - 0.5).abs() - 0.5;
            let dy = (p[1] - 0.5).abs() - 0.5;
            assert!((dx.max(dy) - 0.1).abs() < 1e-9, "{p:?}");
            assert!((p[0] - 0.5) * n[0] + (p[1] - 0.5) * n[1] > 0.0);
        }
        // the perimeter sampled at STEP
        assert!((ring.len() as f64 - 4.0 / STEP).abs() <= 4.0);
        // the area centroid, whatever the corners' spacing
        let c = centroid(&[
            [0.0, 0.0],
            [0.5, 0.0],
            [0.9, 0.0],
            [1.0, 0.0],
            [1.0, 1.0],
            [0.0, 1.0],
        ]);
        assert!(
            (c[0] - 0.5).abs() < 1e-12 && (c[1] - 0.5).abs() < 1e-12,
            "{c:?}"
        );
    }
}
