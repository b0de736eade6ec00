//! The written rules that define the 44 catalog landmarks on the hm08 template.
//!
//! Each rule runs on the template (`base.obj` in world axes: Z up, facing −Y, subject's left
//! = +X) in its rest A-pose, on the skin surface, and yields an anchor: one hm08 vertex or a
//! barycentric point on a skin triangle. The rules are run once and frozen in
//! `crates/synth/data/landmarks.json` (a test re-runs them and compares; `BODYMARK_BLESS=1`
//! rewrites the file). Right-side landmarks are never derived: they are the left anchors
//! mapped through `hm08.mirror`, so pairs are exact mirrors.
//!
//! Anatomical directions on the template: anterior = −Y, posterior = +Y, superior = +Z,
//! lateral (left) = +X. Joint centres are the rig's bone heads on the template.

use crate::model::BodyModel;
use crate::parts::parts17_labels;
use bodymark_data::catalog::{Side, LANDMARKS, PARTS17};
use bodymark_mesh::Mesh;
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// A landmark frozen on the template: a weighted sum of hm08 vertices (one vertex with
/// weight 1, or the three corners of a skin triangle with barycentric weights).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrozenLandmark {
    /// Catalog name.
    pub name: String,
    /// The rule that produced it (for right-side landmarks: the mirror statement).
    pub rule: String,
    /// hm08 vertex indices (1 or 3).
    pub vertices: Vec<u32>,
    /// Weights, summing to 1.
    pub weights: Vec<f64>,
}

/// The content of `data/landmarks.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrozenTable {
    /// What the indices refer to.
    pub template: String,
    /// All 44 landmarks in catalog order.
    pub landmarks: Vec<FrozenLandmark>,
}

/// Rule texts, one per mid-line or left landmark (the right ones mirror them).
pub const RULES: [(&str, &str); 26] = [
    ("head_top", "Vertex: the highest mid-line skin vertex (max Z)."),
    ("nose_tip", "Pronasale: the most anterior mid-line skin vertex of the head part (min Y)."),
    ("mouth", "Stomion: on the mid-line, the lip-edge vertices (skin vertices next to the mouth cavity, in front of the teeth) closest to the front; the point half-way between the upper and the lower lip edge where they share an edge, else the most anterior one."),
    ("chin", "Menton: among mid-line head/neck skin vertices between 4 and 12 cm below the nose tip and in front of the mid-neck, the one furthest in the anterior-inferior direction (−Y−Z)/√2: the lowest point of the chin's front."),
    ("neck_front", "Suprasternale: the deepest (most posterior, max Y) anterior mid-line skin vertex between 1 cm below and 5 cm above the sternoclavicular joints (clavicle heads): the jugular notch."),
    ("neck_back", "Cervicale: the most posterior (max Y) mid-line skin vertex within ±3 cm of the height of the base of the neck (neck01 head): the C7 spinous process."),
    ("navel", "Omphalion: the deepest (max Y) anterior mid-line skin vertex between the hip joints' height + 4 cm and + 20 cm: the umbilical dimple."),
    ("crotch", "Crotch point: from the midpoint of the hip joint centres (upperleg01 heads), straight down (−Z), the first skin hit: the lowest point of the torso between the legs, where the inseams meet under the hip joints (the lowest mid-line vertex of the A-posed template lies 7 cm further back, on the perineum; SHREC'07's hand-picked crotch points lie under the hips)."),
    ("eye_l", "Pupil point: where the line of sight through the eyeball centre (eye.L head), from in front along +Y, first meets the skin surface: the membrane that closes the eye opening between the lids (fill.rs; the skin's socket behind it is not what a scanner sees)."),
    ("ear_l", "Ear centre: of the head skin vertices at least 3 mm more lateral than the side of the skull (within 1 cm of the head's greatest half-width, between the eye and the mouth height), the one closest to their centroid."),
    ("acromion_l", "Acromion: the highest skin vertex over the shoulder joint (upperarm01.L head), 0.5–3 cm lateral of its centre and within ±2 cm of it front-to-back: the lateral edge of the acromion at the top of the shoulder."),
    ("axilla_l", "Axilla: in the coronal slab ±1.5 cm about the shoulder joint, 2–14 cm below it and medial of it, the highest skin vertex whose normal points downwards (n·Z < −0.5): the apex of the armpit hollow."),
    ("nipple_l", "Thelion: the point of the left nipple cap (the nudity-edit cap quads) nearest to the centroid of its ring vertices 8434–8449."),
    ("elbow_l", "Radiale region: from the elbow joint centre (lowerarm01.L head), along the elbow's lateral axis (upper-arm direction × anterior direction, pointing to +X), the first skin hit: the lateral epicondyle."),
    ("elbow_inner_l", "Cubital fossa: from the elbow joint centre, along the anterior direction (the forearm direction's component perpendicular to the upper arm), the first skin hit: the middle of the elbow crease."),
    ("wrist_l", "Stylion: from the wrist joint centre (wrist.L head), along the thumb-side direction (towards the thumb base finger1-1.L, perpendicular to the forearm), the first skin hit: the radial styloid."),
    ("knuckle_l", "Metacarpale III: from the third finger's MCP joint (finger3-1.L head), along the back-of-hand normal (pointing laterally in the rest A-pose, palms face medially), the first skin hit."),
    ("fingertip_l", "Dactylion: the hand skin vertex furthest along the middle finger's distal phalanx (finger3-3.L) within 1.5 cm of its axis."),
    ("waist_l", "Natural waist, lateral: the level between 2 cm below and 4 cm above the navel (× stature / 1.7 m; ISO 8559-1: midway between the lowest rib and the iliac crest) where the torso without the arms is narrowest (smallest half-width of its cross-section, 2 mm steps); there, from the mid-sagittal plane at half the torso's depth, straight out laterally (+X), the first skin hit: the side of the waist on the lateral midline."),
    ("iliocristale_l", "Iliocristale: at the hip joint height + 0.085 × stature (the adult ratio of iliac crest to hip joint height, ANSUR II), from the mid-sagittal plane at half the torso's depth (arms left out), straight out laterally (+X), the first skin hit: the top of the iliac crest on the lateral midline."),
    ("hip_l", "Trochanterion: the most lateral thigh/pelvis skin vertex within ±1 cm of 1.5 cm below the hip joint centre (upperleg01.L head): the greater trochanter."),
    ("knee_l", "Mid-patella: from 1.5 cm above the knee joint centre (lowerleg01.L head, along the thigh), straight forward (−Y), the first skin hit."),
    ("knee_inner_l", "Knee crease (popliteal fossa): from 1.5 cm above the knee joint centre (lowerleg01.L head, along the thigh), straight backward (+Y), the first skin hit: the centre of the back of the knee, behind the mid-patella point. BIM 6/7's hand-picked knee-inner points lie there (straight behind the knee cap on all 20 SHREC'07 bodies), not on the medial epicondyle."),
    ("ankle_l", "Lateral malleolus: the most lateral (max X) shank/foot skin vertex within ±2 cm of the ankle joint centre's height (foot.L head) and within 3 cm of it front-to-back."),
    ("heel_l", "Calcaneus, posterior: the most posterior (max Y) foot skin vertex within 4 cm of the sole (the foot's lowest vertex)."),
    ("toe_l", "Acropodion: the most anterior (min Y) skin vertex of the big toe (vertices weighted mostly to toe1-*.L)."),
];

struct Ctx<'a> {
    m: &'a BodyModel,
    /// Skin-surface template positions.
    p: Vec<DVec3>,
    n: Vec<DVec3>,
    mesh: Mesh,
    p17: Vec<i32>,
    mid: Vec<bool>,
    cavity: Vec<bool>,
    nbrs: Vec<Vec<u32>>,
    heads: Vec<DVec3>,
    tails: Vec<DVec3>,
    stature: f64,
}

/// An anchor on the skin surface (skin vertex indices).
#[derive(Debug, Clone)]
struct Anchor {
    v: Vec<u32>,
    w: Vec<f64>,
}

impl Anchor {
    fn vertex(v: u32) -> Anchor {
        Anchor {
            v: vec![v],
            w: vec![1.0],
        }
    }
}

/// A half cross-section of the torso (template axes, metres).
struct Slice {
    /// Largest X of the cut.
    half_width: f64,
    /// Smallest Y (most anterior).
    front: f64,
    /// Largest Y (most posterior).
    back: f64,
}

/// How far above the navel (× stature / 1.7 m) the natural waist is looked for. ISO 8559-1
/// puts the waist midway between the lowest rib and the iliac crest, 0–4 cm above the navel
/// on adults; the template's narrowest level overall is about 9 cm above it, under the ribs,
/// and the SHREC'07 annotators' waist points lie a median 2.5 cm above the navel's level.
const WAIST_ABOVE_NAVEL: f64 = 0.04;

impl<'a> Ctx<'a> {
    fn new(m: &'a BodyModel) -> Ctx<'a> {
        let mut p = m.skin.pick(&m.template);
        // the rules run on the surface the datasets emit: eye sockets and mouth closed
        m.openings.close(&mut p);
        let mesh = m.skin.mesh(p.clone());
        let n = mesh.vertex_normals();
        let p17 = parts17_labels(&m.rig, m.skin_weights());
        let mid = m
            .skin
            .hm08
            .iter()
            .map(|&v| m.mirror[v as usize] == v)
            .collect();
        let cavity = m.skin.hm08.iter().map(|&v| m.cavity[v as usize]).collect();
        let nbrs = bodymark_mesh::topology::vertex_neighbours(&m.skin.triangles, p.len());
        let (heads, tails) = m.rig.joints(&m.template);
        let (lo, hi) = p
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), q| (a.min(q.z), b.max(q.z)));
        Ctx {
            m,
            p,
            n,
            mesh,
            p17,
            mid,
            cavity,
            nbrs,
            heads,
            tails,
            stature: hi - lo,
        }
    }

    fn head(&self, bone: &str) -> DVec3 {
        self.heads[self.m.rig.index(bone).expect("rig bone")]
    }
    fn tail(&self, bone: &str) -> DVec3 {
        self.tails[self.m.rig.index(bone).expect("rig bone")]
    }
    fn part(&self, v: usize) -> &'static str {
        PARTS17[self.p17[v] as usize]
    }
    fn in_parts(&self, v: usize, parts: &[&str]) -> bool {
        parts.contains(&self.part(v))
    }
    /// Non-cavity skin vertices that satisfy `f`.
    fn verts(&self, f: impl Fn(usize) -> bool) -> Vec<usize> {
        (0..self.p.len())
            .filter(|&v| !self.cavity[v] && f(v))
            .collect()
    }
    fn argmax(&self, c: &[usize], score: impl Fn(usize) -> f64) -> usize {
        *c.iter()
            .max_by(|&&a, &&b| score(a).total_cmp(&score(b)).then(b.cmp(&a)))
            .expect("a landmark rule found no candidate vertex")
    }

    /// First skin hit of the ray `o + t·d`, `t > 0`, as a barycentric anchor.
    fn ray(&self, o: DVec3, d: DVec3) -> Anchor {
        let d = d.normalize();
        let mut best: Option<(f64, usize, [f64; 3])> = None;
        for (f, tri) in self.mesh.faces.iter().enumerate() {
            let [a, b, c] = self.mesh.triangle(f);
            if let Some((t, u, v)) = ray_triangle(o, d, a, b, c) {
                if t > 1e-9 && best.is_none_or(|(bt, ..)| t < bt) {
                    best = Some((t, f, [1.0 - u - v, u, v]));
                }
                let _ = tri;
            }
        }
        let (_, f, bary) = best.expect("a landmark ray missed the body");
        Anchor {
            v: self.mesh.faces[f].to_vec(),
            w: bary.to_vec(),
        }
    }

    fn rule(&self, name: &str) -> Anchor {
        let p = &self.p;
        match name {
            "head_top" => {
                Anchor::vertex(self.argmax(&self.verts(|v| self.mid[v]), |v| p[v].z) as u32)
            }
            "nose_tip" => Anchor::vertex(self.argmax(
                &self.verts(|v| self.mid[v] && self.part(v) == "head"),
                |v| -p[v].y,
            ) as u32),
            "mouth" => {
                let nose = p[self.rule("nose_tip").v[0] as usize];
                let lips = self.verts(|v| {
                    self.mid[v]
                        && self.nbrs[v].iter().any(|&u| self.cavity[u as usize])
                        && p[v].y < nose.y + 0.03
                        && p[v].z < nose.z
                });
                // the upper (highest) lip-edge vertex below the nose and the one below it
                let front = self.argmax(&lips, |v| -p[v].y);
                let pair = lips
                    .iter()
                    .copied()
                    .filter(|&u| u != front && self.nbrs[front].contains(&(u as u32)))
                    .min_by(|&a, &b| p[a].y.total_cmp(&p[b].y));
                match pair {
                    Some(u) => Anchor {
                        v: vec![front as u32, u as u32],
                        w: vec![0.5, 0.5],
                    },
                    None => Anchor::vertex(front as u32),
                }
            }
            "chin" => {
                let nose = p[self.rule("nose_tip").v[0] as usize];
                let neck_y = self.head("neck02").y;
                let c = self.verts(|v| {
                    self.mid[v]
                        && self.in_parts(v, &["head", "neck"])
                        && p[v].z < nose.z - 0.04
                        && p[v].z > nose.z - 0.12
                        && p[v].y < neck_y - 0.03
                });
                Anchor::vertex(self.argmax(&c, |v| -p[v].y - p[v].z) as u32)
            }
            "neck_front" => {
                let zc = self.head("clavicle.L").z;
                let yc = self.head("neck01").y;
                let c = self.verts(|v| {
                    self.mid[v] && p[v].y < yc && p[v].z > zc - 0.01 && p[v].z < zc + 0.05
                });
                Anchor::vertex(self.argmax(&c, |v| p[v].y) as u32)
            }
            "neck_back" => {
                let h = self.head("neck01");
                let c = self.verts(|v| self.mid[v] && p[v].y > h.y && (p[v].z - h.z).abs() < 0.03);
                Anchor::vertex(self.argmax(&c, |v| p[v].y) as u32)
            }
            "navel" => {
                let hz = self.head("upperleg01.L").z;
                let yc = self.head("spine04").y;
                let c = self.verts(|v| {
                    self.mid[v] && p[v].y < yc && p[v].z > hz + 0.04 && p[v].z < hz + 0.20
                });
                Anchor::vertex(self.argmax(&c, |v| p[v].y) as u32)
            }
            "crotch" => {
                let h = (self.head("upperleg01.L") + self.head("upperleg01.R")) * 0.5;
                self.ray(h, DVec3::NEG_Z)
            }
            "eye_l" => {
                let e = self.head("eye.L");
                self.ray(e - DVec3::Y * 0.3, DVec3::Y)
            }
            "ear_l" => {
                let eye = self.head("eye.L");
                let mouth_z = self.p[self.rule("nose_tip").v[0] as usize].z - 0.03;
                let band = self.verts(|v| {
                    self.part(v) == "head" && p[v].z < eye.z && p[v].z > mouth_z && p[v].x > 0.0
                });
                let maxx = band.iter().map(|&v| p[v].x).fold(f64::MIN, f64::max);
                let ear = self.verts(|v| {
                    self.part(v) == "head"
                        && p[v].x > maxx - 0.01
                        && p[v].z < eye.z + 0.02
                        && p[v].z > mouth_z - 0.01
                });
                let cen = ear.iter().map(|&v| p[v]).sum::<DVec3>() / ear.len() as f64;
                Anchor::vertex(self.argmax(&ear, |v| -(p[v] - cen).length()) as u32)
            }
            "acromion_l" => {
                let s = self.head("upperarm01.L");
                let c = self.verts(|v| {
                    p[v].x > s.x + 0.005
                        && p[v].x < s.x + 0.03
                        && (p[v].y - s.y).abs() < 0.02
                        && (p[v] - s).length() < 0.12
                });
                Anchor::vertex(self.argmax(&c, |v| p[v].z) as u32)
            }
            "axilla_l" => {
                let s = self.head("upperarm01.L");
                let c = self.verts(|v| {
                    (p[v].y - s.y).abs() < 0.015
                        && p[v].z < s.z - 0.02
                        && p[v].z > s.z - 0.14
                        && p[v].x < s.x
                        && p[v].x > s.x - 0.10
                        && self.n[v].z < -0.5
                });
                Anchor::vertex(self.argmax(&c, |v| p[v].z) as u32)
            }
            "nipple_l" => {
                let ring: Vec<usize> = (8434..=8449)
                    .map(|h| self.m.skin.of_hm08[h] as usize)
                    .collect();
                let cen = ring.iter().map(|&v| p[v]).sum::<DVec3>() / ring.len() as f64;
                self.closest_on_faces(cen, |f| {
                    self.mesh.faces[f]
                        .iter()
                        .all(|&v| ring.contains(&(v as usize)))
                })
            }
            "elbow_l" | "elbow_inner_l" => {
                let s = self.head("upperarm01.L");
                let e = self.head("lowerarm01.L");
                let w = self.head("wrist.L");
                let u = (e - s).normalize();
                let f = (w - e).normalize();
                let ant = (f - u * f.dot(u)).normalize();
                let mut lat = u.cross(ant).normalize();
                if lat.x < 0.0 {
                    lat = -lat;
                }
                self.ray(e, if name == "elbow_l" { lat } else { ant })
            }
            "wrist_l" => {
                let w = self.head("wrist.L");
                let e = self.head("lowerarm01.L");
                let t = self.head("finger1-1.L");
                let axis = (w - e).normalize();
                let d = t - w;
                self.ray(w, d - axis * d.dot(axis))
            }
            "knuckle_l" => {
                let k = self.head("finger3-1.L");
                let a = self.head("finger2-1.L") - self.head("finger5-1.L");
                let b = k - self.head("wrist.L");
                let mut n = a.cross(b).normalize();
                if n.x < 0.0 {
                    n = -n;
                }
                self.ray(k, n)
            }
            "fingertip_l" => {
                let h = self.head("finger3-3.L");
                let d = (self.tail("finger3-3.L") - h).normalize();
                let c = self.verts(|v| {
                    let r = p[v] - h;
                    self.part(v) == "hand_l" && (r - d * r.dot(d)).length() < 0.015
                });
                Anchor::vertex(self.argmax(&c, |v| (p[v] - h).dot(d)) as u32)
            }
            "waist_l" => {
                let navel = p[self.rule("navel").v[0] as usize].z;
                let scale = self.stature / 1.7;
                let mut best = (f64::MAX, navel);
                let mut z = navel - 0.02 * scale;
                while z < navel + WAIST_ABOVE_NAVEL * scale {
                    if let Some(s) = self.torso_slice(z) {
                        if s.half_width < best.0 {
                            best = (s.half_width, z);
                        }
                    }
                    z += 0.002;
                }
                self.lateral_midline(best.1)
            }
            "iliocristale_l" => {
                let z = self.head("upperleg01.L").z + 0.085 * self.stature;
                self.lateral_midline(z)
            }
            "hip_l" => {
                let z = self.head("upperleg01.L").z - 0.015;
                let c = self.verts(|v| {
                    self.in_parts(v, &["thigh_l", "pelvis"]) && (p[v].z - z).abs() < 0.01
                });
                Anchor::vertex(self.argmax(&c, |v| p[v].x) as u32)
            }
            "knee_l" => {
                let k = self.head("lowerleg01.L");
                let up = (self.head("upperleg01.L") - k).normalize();
                self.ray(k + up * 0.015, DVec3::NEG_Y)
            }
            "knee_inner_l" => {
                let k = self.head("lowerleg01.L");
                let up = (self.head("upperleg01.L") - k).normalize();
                self.ray(k + up * 0.015, DVec3::Y)
            }
            "ankle_l" => {
                let a = self.head("foot.L");
                let c = self.verts(|v| {
                    self.in_parts(v, &["shank_l", "foot_l"])
                        && (p[v].z - a.z).abs() < 0.02
                        && (p[v].y - a.y).abs() < 0.03
                });
                Anchor::vertex(self.argmax(&c, |v| p[v].x) as u32)
            }
            "heel_l" => {
                let foot = self.verts(|v| self.part(v) == "foot_l");
                let sole = foot.iter().map(|&v| p[v].z).fold(f64::MAX, f64::min);
                let c: Vec<usize> = foot.into_iter().filter(|&v| p[v].z < sole + 0.04).collect();
                Anchor::vertex(self.argmax(&c, |v| p[v].y) as u32)
            }
            "toe_l" => {
                let toe1: Vec<usize> = ["toe1-1.L", "toe1-2.L"]
                    .iter()
                    .filter_map(|b| self.m.rig.index(b))
                    .collect();
                let w = self.m.skin_weights();
                let c = self.verts(|v| {
                    let t: f64 = w
                        .row(v)
                        .filter(|(j, _)| toe1.contains(j))
                        .map(|(_, x)| x)
                        .sum();
                    t > 0.5
                });
                Anchor::vertex(self.argmax(&c, |v| -p[v].y) as u32)
            }
            other => panic!("no rule for landmark {other}"),
        }
    }

    /// The left half (X > 0) of the torso's cross-section at height `z`, the arms left out:
    /// where the plane cuts the skin triangles (not which vertices lie near it, which on the
    /// template's 1–2 cm rows misses the side of the body and lands on its back).
    fn torso_slice(&self, z: f64) -> Option<Slice> {
        const ARMS: [&str; 6] = [
            "upper_arm_l",
            "forearm_l",
            "hand_l",
            "upper_arm_r",
            "forearm_r",
            "hand_r",
        ];
        let mut s = Slice {
            half_width: f64::MIN,
            front: f64::MAX,
            back: f64::MIN,
        };
        for t in &self.m.skin.triangles {
            let idx = t.map(|v| v as usize);
            if idx
                .iter()
                .any(|&v| self.cavity[v] || self.in_parts(v, &ARMS))
            {
                continue;
            }
            for k in 0..3 {
                let (a, b) = (self.p[idx[k]], self.p[idx[(k + 1) % 3]]);
                if (a.z - z) * (b.z - z) > 0.0 || a.z == b.z {
                    continue;
                }
                let q = a + (b - a) * ((z - a.z) / (b.z - a.z));
                if q.x <= 0.0 {
                    continue;
                }
                s.half_width = s.half_width.max(q.x);
                s.front = s.front.min(q.y);
                s.back = s.back.max(q.y);
            }
        }
        (s.half_width > 0.0).then_some(s)
    }

    /// The torso's lateral midline at height `z`: from the mid-sagittal plane at half the
    /// torso's depth, straight out to the left (+X), the first skin hit.
    fn lateral_midline(&self, z: f64) -> Anchor {
        let s = self
            .torso_slice(z)
            .expect("the torso has a cross-section at the waist");
        self.ray(DVec3::new(0.0, 0.5 * (s.front + s.back), z), DVec3::X)
    }

    /// The closest point to `q` on the faces selected by `keep`, as a barycentric anchor.
    fn closest_on_faces(&self, q: DVec3, keep: impl Fn(usize) -> bool) -> Anchor {
        let mut best: Option<(f64, usize, [f64; 3])> = None;
        for f in 0..self.mesh.faces.len() {
            if !keep(f) {
                continue;
            }
            let [a, b, c] = self.mesh.triangle(f);
            let (x, bary) = closest_point_triangle(q, a, b, c);
            let d = (x - q).length();
            if best.is_none_or(|(bd, ..)| d < bd) {
                best = Some((d, f, bary));
            }
        }
        let (_, f, bary) = best.expect("no face for a landmark");
        Anchor {
            v: self.mesh.faces[f].to_vec(),
            w: bary.to_vec(),
        }
    }
}

/// Möller–Trumbore ray/triangle intersection: `(t, u, v)` with the hit at `o + t·d` and
/// barycentric `(1−u−v, u, v)` on `(a, b, c)`.
pub fn ray_triangle(o: DVec3, d: DVec3, a: DVec3, b: DVec3, c: DVec3) -> Option<(f64, f64, f64)> {
    let e1 = b - a;
    let e2 = c - a;
    let h = d.cross(e2);
    let det = e1.dot(h);
    if det.abs() < 1e-14 {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - a;
    let u = inv * s.dot(h);
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = inv * d.dot(q);
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    Some((inv * e2.dot(q), u, v))
}

/// Closest point on triangle `(a, b, c)` to `p` and its barycentric coordinates (Ericson,
/// "Real-Time Collision Detection", 2005, §5.1.5).
pub fn closest_point_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> (DVec3, [f64; 3]) {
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
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    (a + ab * v + ac * w, [1.0 - v - w, v, w])
}

/// Run every rule on the model's template and return the 44 landmarks in catalog order, the
/// right ones mirrored from the left through `hm08.mirror`.
///
/// # Panics
/// When a rule finds no candidate (the assets are not the hm08 mesh).
pub fn derive_landmarks(m: &BodyModel) -> FrozenTable {
    let ctx = Ctx::new(m);
    let mut out = Vec::new();
    for def in &LANDMARKS {
        let (source, mirrored) = match def.side {
            Side::Right => (def.mirror().expect("paired"), true),
            _ => (def.name, false),
        };
        let rule = RULES
            .iter()
            .find(|(n, _)| *n == source)
            .map(|(_, r)| *r)
            .expect("every mid/left landmark has a rule");
        let a = ctx.rule(source);
        let mut vertices: Vec<u32> = a.v.iter().map(|&s| m.skin.hm08[s as usize]).collect();
        if mirrored {
            vertices = vertices.iter().map(|&h| m.mirror[h as usize]).collect();
        }
        out.push(FrozenLandmark {
            name: def.name.to_string(),
            rule: if mirrored {
                format!("Mirror of {source} under hm08.mirror.")
            } else {
                rule.to_string()
            },
            vertices,
            weights: a.w.clone(),
        });
    }
    FrozenTable {
        template: "hm08 base mesh (data/mpfb2/3dobjs/base.obj, anny==0.6.2) vertex indices; \
                   position = sum of weights x vertex positions"
            .to_string(),
        landmarks: out,
    }
}
