//! Making samples: shape, pose, ground truth and augmentation, deterministic in
//! `(seed, index)`.

use crate::clothes::{self, BodyLevels, Outfit, RANDOM_OUTFITS};
use crate::landmark_rules::closest_point_triangle;
use crate::landmarks::{frozen_table, resolve, SkinLandmark};
use crate::model::BodyModel;
use crate::parts::{parts17_labels, to_parts14, to_parts8};
use crate::pose::{sample_pose, Pose, PoseFamily};
use crate::shape_sampler::{sample_phenotype, ShapeOptions};
use crate::skinning::Skinning;
use crate::voronoi_remesh::{levels_for, resample, FineTopology};
use crate::{collision, scanner, Error, Phenotype, Result};
use bodymark_mesh::{DMat3, DVec3, Mesh, SurfacePoint, Units};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::{Mutex, OnceLock};

/// Scanner-like augmentation (all off by default; resampling is [`SynthOptions::vertices`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Augment {
    /// Gaussian noise along the vertex normals, standard deviation in metres (`None` = off).
    pub noise: Option<f64>,
    /// Holes from a virtual scanner: faces that none of the cameras sees are removed.
    pub holes: bool,
    /// Number of virtual cameras for `holes` (default 6, in a ring around the subject at
    /// two heights, as in a booth scanner).
    pub cameras: usize,
    /// A random rigid transform (uniform rotation, translation up to 1 m).
    pub rotate: bool,
    /// Random units: metres, centimetres or millimetres.
    pub units: bool,
    /// A few small disconnected blobs near the body.
    pub debris: bool,
    /// A single-view scan: only what one depth camera on this side sees (`front` or
    /// `back`), the rest removed (its landmarks listed as hidden).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub view: Option<String>,
    /// Clothing ([`crate::clothes`]): an outfit (`tshirt+trousers`, `dress`, …) or `random`
    /// (one of [`crate::clothes::RANDOM_OUTFITS`] per sample).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clothes: Option<String>,
}

impl Default for Augment {
    fn default() -> Self {
        Augment {
            noise: None,
            holes: false,
            cameras: 6,
            rotate: false,
            units: false,
            debris: false,
            view: None,
            clothes: None,
        }
    }
}

impl Augment {
    /// Parse a `--augment` list: `noise[=SIGMA_MM]`, `holes[=CAMERAS]`, `rotate`, `units`,
    /// `debris`, `all`, `none`. Default noise is 1 mm.
    ///
    /// # Errors
    /// [`Error::Option`] naming the unknown item.
    pub fn parse(spec: &str) -> Result<Augment> {
        let mut a = Augment::default();
        for item in spec.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let (key, val) = match item.split_once('=') {
                Some((k, v)) => (k, Some(v)),
                None => (item, None),
            };
            let num = |v: Option<&str>, default: f64| -> Result<f64> {
                match v {
                    None => Ok(default),
                    Some(s) => s
                        .parse::<f64>()
                        .ok()
                        .filter(|x| x.is_finite() && *x >= 0.0)
                        .ok_or_else(|| {
                            Error::option(
                                "--augment",
                                format!("'{item}': expected a non-negative number after '='"),
                            )
                        }),
                }
            };
            match key {
                "none" => a = Augment::default(),
                "all" => {
                    a.noise = Some(0.001);
                    a.holes = true;
                    a.rotate = true;
                    a.units = true;
                    a.debris = true;
                }
                "noise" => a.noise = Some(num(val, 1.0)? / 1000.0),
                "holes" => {
                    a.holes = true;
                    a.cameras = (num(val, 6.0)? as usize).max(1);
                }
                "rotate" => a.rotate = true,
                "units" => a.units = true,
                "debris" => a.debris = true,
                "view" => match val {
                    Some(v @ ("front" | "back")) => a.view = Some(v.to_string()),
                    _ => {
                        return Err(Error::option(
                            "--augment",
                            format!("'{item}': use view=front or view=back"),
                        ))
                    }
                },
                "clothes" => match val {
                    Some("random") => a.clothes = Some("random".into()),
                    Some(v) => a.clothes = Some(Outfit::parse(v)?.name()),
                    None => {
                        return Err(Error::option(
                            "--augment",
                            "clothes needs an outfit: clothes=random, clothes=dress, clothes=tshirt+trousers, …",
                        ))
                    }
                },
                other => {
                    return Err(Error::option(
                        "--augment",
                        format!("unknown augmentation '{other}'; use noise[=SIGMA_MM], holes[=CAMERAS], view=front|back, clothes=OUTFIT|random, rotate, units, debris, all or none"),
                    ))
                }
            }
        }
        Ok(a)
    }

    /// The names of the augmentations that are on.
    pub fn names(&self) -> Vec<String> {
        let mut v = Vec::new();
        if let Some(s) = self.noise {
            v.push(format!("noise={}", s * 1000.0));
        }
        if self.holes {
            v.push(format!("holes={}", self.cameras));
        }
        if let Some(view) = &self.view {
            v.push(format!("view={view}"));
        }
        if let Some(c) = &self.clothes {
            v.push(format!("clothes={c}"));
        }
        if self.rotate {
            v.push("rotate".into());
        }
        if self.units {
            v.push("units".into());
        }
        if self.debris {
            v.push("debris".into());
        }
        v
    }
}

/// What a [`Generator`] makes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SynthOptions {
    /// Resample to about this many vertices with a new triangulation per sample; `None`
    /// keeps the 13,348-vertex template topology.
    pub vertices: Option<usize>,
    /// Pose families to draw from (uniformly).
    pub poses: Vec<PoseFamily>,
    /// Augmentation.
    pub augment: Augment,
    /// Phenotype sampling.
    pub shape: ShapeOptions,
    /// Skinning formula.
    pub skinning: Skinning,
    /// Reject self-intersecting posed bodies (and draw again); on by default.
    pub reject_self_intersections: bool,
    /// Samples per subject `K`: samples `K·s … K·s + K − 1` are subject `s`, one body (phenotype, age) in
    /// their own poses and augmentations — the same person scanned several times, for pose
    /// robustness (1: every sample its own body).
    pub poses_per_subject: usize,
}

impl Default for SynthOptions {
    fn default() -> Self {
        SynthOptions {
            vertices: None,
            poses: PoseFamily::default_set(),
            augment: Augment::default(),
            shape: ShapeOptions::default(),
            skinning: Skinning::Lbs,
            reject_self_intersections: true,
            poses_per_subject: 1,
        }
    }
}

/// What is known about how a sample was made (written into `dataset.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SampleInfo {
    /// Dataset seed.
    pub seed: u64,
    /// Sample index.
    pub index: u64,
    /// Subject id (`s{seed}-{subject}`; every sample has its own body unless
    /// [`SynthOptions::poses_per_subject`] is above 1).
    pub subject: String,
    /// Age in years.
    pub age_years: f64,
    /// The phenotype.
    pub phenotype: Phenotype,
    /// The pose.
    pub pose: Pose,
    /// Pose draws rejected for self-intersection before this one.
    pub pose_rejections: u32,
    /// Stature at rest (metres).
    pub stature_m: f64,
    /// Body mass at rest from the closed surface's volume at 980 kg/m³ (kg).
    pub mass_kg: f64,
    /// Augmentations applied.
    pub augment: Vec<String>,
    /// Landmarks dropped because a scanner hole removed the surface under them.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub hidden_landmarks: Vec<String>,
    /// The outfit worn ([`Augment::clothes`]; `none` for a body `clothes=random` left bare).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clothes: Option<String>,
    /// With clothes: how far each landmark's point on the garment's surface lies from the
    /// body's own point, mm.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub garment_depth_mm: BTreeMap<String, f64>,
}

/// One synthetic sample.
#[derive(Debug, Clone)]
pub struct SynthSample {
    /// The mesh (in [`SynthSample::units`]).
    pub mesh: Mesh,
    /// Landmarks on `mesh`: name, surface point, position (`mesh.point_at(point)`).
    pub landmarks: Vec<(&'static str, SurfacePoint, DVec3)>,
    /// The body's true measurements (`bodymark_measure` on the clean, closed,
    /// full-resolution body before any augmentation, with its true landmarks, parts and
    /// skeleton frame); empty when they could not be taken.
    pub measurements: Vec<bodymark_data::format::MeasurementRecord>,
    /// `parts14` label of every vertex (index into `catalog::PARTS14`, −1 = none).
    pub parts14: Vec<i32>,
    /// `parts8` labels.
    pub parts8: Vec<i32>,
    /// `parts17` labels.
    pub parts17: Vec<i32>,
    /// Joint centres (bone heads of the main bones), in the mesh's frame and units.
    pub joints: Vec<(String, DVec3)>,
    /// Units of the coordinates.
    pub units: Units,
    /// How it was made.
    pub meta: SampleInfo,
}

impl SynthSample {
    /// The joint centre `name` (a [`JOINT_BONES`] entry), `None` when it was not reported.
    pub fn joint(&self, name: &str) -> Option<DVec3> {
        self.joints.iter().find(|(n, _)| n == name).map(|j| j.1)
    }

    /// The body frame of the skeleton, in the spirit of paper 000 §3.2 — the reference the
    /// segmenter's frame is scored against: `up` from the middle of the hip joints
    /// (`upperleg01`) to the middle of the shoulder joints (`upperarm01`), `left` along the hip
    /// joints made orthogonal to `up`, `front = left × up`. Returns `(up, front)` (unit), `None`
    /// without those joints or for a degenerate skeleton.
    pub fn torso_frame(&self) -> Option<(DVec3, DVec3)> {
        let (hl, hr) = (self.joint("upperleg01.L")?, self.joint("upperleg01.R")?);
        let (sl, sr) = (self.joint("upperarm01.L")?, self.joint("upperarm01.R")?);
        torso_frame_of(hl, hr, sl, sr)
    }
}

/// Bones whose heads are reported as joint centres.
pub const JOINT_BONES: [&str; 25] = [
    "root",
    "spine05",
    "spine03",
    "spine01",
    "neck01",
    "head",
    "clavicle.L",
    "clavicle.R",
    "upperarm01.L",
    "upperarm01.R",
    "lowerarm01.L",
    "lowerarm01.R",
    "wrist.L",
    "wrist.R",
    "upperleg01.L",
    "upperleg01.R",
    "lowerleg01.L",
    "lowerleg01.R",
    "foot.L",
    "foot.R",
    "toe1-1.L",
    "toe1-1.R",
    "eye.L",
    "eye.R",
    "finger3-1.L",
];

/// Makes samples from a model; cheap to share between threads.
pub struct Generator<'m> {
    model: &'m BodyModel,
    opts: SynthOptions,
    landmarks: Vec<SkinLandmark>,
    parts17: Vec<i32>,
    fine: OnceLock<FineTopology>,
    fine_lock: Mutex<()>,
}

/// Mix `(seed, index, stream)` into one RNG seed (SplitMix64 finaliser).
fn stream_seed(seed: u64, index: u64, stream: u64) -> u64 {
    let mut z = seed
        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add(index.wrapping_mul(0xD1B5_4A32_D192_ED03))
        .wrapping_add(stream.wrapping_mul(0x8CB9_2BA7_2F3D_8DD7));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl<'m> Generator<'m> {
    /// A generator for `model` with `opts`.
    ///
    /// # Panics
    /// If the frozen landmark table does not resolve on the model's skin (it is shipped with
    /// the crate and tested against the assets).
    pub fn new(model: &'m BodyModel, opts: SynthOptions) -> Generator<'m> {
        let landmarks = resolve(&model.skin, &frozen_table().expect("frozen landmark table"))
            .expect("frozen landmarks resolve on the skin");
        let parts17 = parts17_labels(&model.rig, model.skin_weights());
        Generator {
            model,
            opts,
            landmarks,
            parts17,
            fine: OnceLock::new(),
            fine_lock: Mutex::new(()),
        }
    }

    /// The options.
    pub fn options(&self) -> &SynthOptions {
        &self.opts
    }

    /// The model.
    pub fn model(&self) -> &BodyModel {
        self.model
    }

    fn fine(&self, k: usize) -> &FineTopology {
        if let Some(f) = self.fine.get() {
            return f;
        }
        let _g = self.fine_lock.lock().unwrap();
        self.fine.get_or_init(|| {
            let n = self.model.skin.vertex_count();
            FineTopology::new(n, &self.model.skin.triangles, levels_for(n, k))
        })
    }

    /// Check the options before making samples.
    ///
    /// # Errors
    /// [`Error::Option`] for no pose family or a vertex count below 100 or above 200,000.
    pub fn check(&self) -> Result<()> {
        if self.opts.poses.is_empty() {
            return Err(Error::option("--poses", "no pose family given"));
        }
        if let Some(c) = &self.opts.augment.clothes {
            let loose = c == "random" || Outfit::parse(c)?.needs_standing();
            if let Some(f) = self.opts.poses.iter().find(|f| loose && !f.is_standing()) {
                return Err(Error::option(
                    "--augment",
                    format!(
                        "clothes={c}: loose garments hang along a standing body's vertical; pose family '{}' is not standing (use a_pose, t_pose, relaxed, walk, arms_raised, arms_crossed, hands_on_hips or twisting, or clothes=tight)",
                        f.name()
                    ),
                ));
            }
        }
        if let Some(k) = self.opts.vertices {
            if !(100..=200_000).contains(&k) {
                return Err(Error::option(
                    "--vertices",
                    format!("{k} is outside 100 … 200000"),
                ));
            }
        }
        Ok(())
    }

    /// Make sample `index` of the dataset with seed `seed`. The same `(seed, index)` and
    /// options always give the same sample, whatever thread makes it.
    ///
    /// # Errors
    /// [`Error::Option`] for bad options ([`Generator::check`]).
    pub fn sample(&self, seed: u64, index: u64) -> Result<SynthSample> {
        self.check()?;
        let m = self.model;
        let subject = index / self.opts.poses_per_subject.max(1) as u64;
        let mut rng_shape = ChaCha8Rng::seed_from_u64(stream_seed(seed, subject, 1));
        let mut rng_pose = ChaCha8Rng::seed_from_u64(stream_seed(seed, index, 2));
        let mut rng_aug = ChaCha8Rng::seed_from_u64(stream_seed(seed, index, 3));

        let (phenotype, years) = sample_phenotype(&mut rng_shape, &m.calibration, &self.opts.shape);
        let rest = m.rest_body(&phenotype)?;
        let rest_skin = m.skin.mesh(m.skin.pick(&rest.vertices));
        let bb = rest_skin.bounding_box().expect("non-empty");
        let stature = bb.extent().z;
        let mass = rest_skin.signed_volume() * 980.0;

        let family = self.opts.poses[rng_pose.random_range(0..self.opts.poses.len())];
        let mut rejections = 0u32;
        let mut pose = sample_pose(&mut rng_pose, family);
        let posed = loop {
            let local: Vec<DMat3> = pose.local_rotations(&m.rig)?;
            let posed = m.pose(&rest, &local, DVec3::ZERO, self.opts.skinning);
            if !self.opts.reject_self_intersections || family == PoseFamily::Rest {
                break posed;
            }
            let mesh = m.skin.mesh(posed.skin.clone());
            let hits = collision::self_intersections(&mesh, &self.parts17);
            if hits <= collision::TOLERATED_PAIRS {
                break posed;
            }
            rejections += 1;
            pose = if rejections < 12 {
                sample_pose(&mut rng_pose, family)
            } else if rejections < 16 {
                sample_pose(&mut rng_pose, PoseFamily::Relaxed)
            } else {
                Pose::rest()
            };
        };

        // stand on z = 0, root above the origin
        let root = posed.heads[0];
        let low = posed.skin.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
        let shift = DVec3::new(-root.x, -root.y, -low);
        let mut skin: Vec<DVec3> = posed.skin.iter().map(|p| *p + shift).collect();
        // eye sockets and mouth closed as a scanner sees them (fill.rs)
        m.openings.close(&mut skin);
        let heads: Vec<DVec3> = posed.heads.iter().map(|p| *p + shift).collect();
        let body = m.skin.mesh(skin);

        // ground truth on the template topology
        let mut lms: Vec<(&'static str, SurfacePoint, DVec3)> = self
            .landmarks
            .iter()
            .map(|l| (l.name, l.point, body.point_at(&l.point)))
            .collect();
        let measurements = self.true_measurements(&body, &lms, &heads);
        let mut mesh = body.clone();
        let mut p17 = self.parts17.clone();

        let outfit = self.outfit(seed, index)?;
        // `random` may leave a body bare: it is then not reconstructed (`bare` asks for that)
        let rebuild = outfit
            .as_ref()
            .filter(|o| !o.0.is_empty() || self.opts.augment.clothes.as_deref() == Some("bare"));
        let mut garment_depth_mm = BTreeMap::new();
        if let Some(outfit) = rebuild {
            let mut rng_cloth = ChaCha8Rng::seed_from_u64(stream_seed(seed, index, 4));
            let levels = self.levels(&body, &heads, stature)?;
            let xs: Vec<DVec3> = lms.iter().map(|l| l.2).collect();
            let k = self.opts.vertices.unwrap_or(m.skin.vertex_count());
            let c = clothes::dress(
                &body,
                &self.parts17,
                &levels,
                outfit,
                &xs,
                k,
                &mut rng_cloth,
            )?;
            lms = lms
                .into_iter()
                .zip(&c.landmarks)
                .map(|((name, _, _), (sp, d))| {
                    garment_depth_mm.insert(name.to_string(), (d * 1e4).round() / 10.0);
                    (name, *sp, c.mesh.point_at(sp))
                })
                .collect();
            mesh = c.mesh;
            p17 = c.parts17;
        } else if let Some(k) = self.opts.vertices {
            let fine = self.fine(k);
            let r = resample(fine, &body.positions, k, &mut rng_aug);
            let new_mesh = Mesh::new(r.positions, r.faces)?;
            let vf =
                bodymark_mesh::topology::vertex_faces(&new_mesh.faces, new_mesh.vertex_count());
            p17 = r
                .coarse_vertex
                .iter()
                .map(|&c| self.parts17[c as usize])
                .collect();
            lms = lms
                .into_iter()
                .map(|(name, sp, x)| {
                    let region = r.region_of_coarse[body.nearest_corner(&sp) as usize];
                    let np = project_near(&new_mesh, &vf, region, x);
                    (name, np, new_mesh.point_at(&np))
                })
                .collect();
            mesh = new_mesh;
        }

        let mut hidden = Vec::new();
        if self.opts.augment.holes || self.opts.augment.view.is_some() {
            let keep = match self.opts.augment.view.as_deref() {
                Some("back") => scanner::single_view(&mesh, std::f64::consts::FRAC_PI_2),
                Some(_) => scanner::single_view(&mesh, -std::f64::consts::FRAC_PI_2),
                None => scanner::visible_faces(&mesh, self.opts.augment.cameras, &mut rng_aug),
            };
            let (sub, old_of_new) = mesh.submesh(|f| keep[f]);
            let mut new_of_old = vec![u32::MAX; mesh.vertex_count()];
            for (n, &o) in old_of_new.iter().enumerate() {
                new_of_old[o as usize] = n as u32;
            }
            p17 = old_of_new.iter().map(|&o| p17[o as usize]).collect();
            let mut kept = Vec::new();
            for (name, sp, x) in lms {
                let tri = mesh.faces[sp.face as usize];
                if keep[sp.face as usize] {
                    let face = face_index(&sub, tri.map(|v| new_of_old[v as usize]));
                    kept.push((
                        name,
                        SurfacePoint {
                            face,
                            bary: sp.bary,
                        },
                        x,
                    ));
                } else {
                    hidden.push(name.to_string());
                }
            }
            lms = kept;
            mesh = sub;
        }

        if let Some(sigma) = self.opts.augment.noise {
            let n = mesh.vertex_normals();
            let d = Normal::new(0.0, sigma).expect("sigma is finite");
            for (p, nv) in mesh.positions.iter_mut().zip(&n) {
                *p += *nv * d.sample(&mut rng_aug);
            }
        }

        let mut joints: Vec<(String, DVec3)> = JOINT_BONES
            .iter()
            .filter_map(|b| m.rig.index(b).map(|j| (b.to_string(), heads[j])))
            .collect();

        if self.opts.augment.debris {
            scanner::add_debris(&mut mesh, &mut p17, &mut rng_aug);
        }

        let mut units = Units::Metres;
        if self.opts.augment.rotate {
            let q = random_rotation(&mut rng_aug);
            let t = DVec3::new(
                rng_aug.random_range(-1.0..1.0),
                rng_aug.random_range(-1.0..1.0),
                rng_aug.random_range(-1.0..1.0),
            );
            mesh.transform(q, t);
            for (_, x) in &mut joints {
                *x = q * *x + t;
            }
        }
        if self.opts.augment.units {
            let (u, s) = match rng_aug.random_range(0..3) {
                0 => (Units::Metres, 1.0),
                1 => (Units::Centimetres, 100.0),
                _ => (Units::Millimetres, 1000.0),
            };
            units = u;
            mesh.scale(s);
            for (_, x) in &mut joints {
                *x *= s;
            }
        }
        let clothes = outfit.as_ref().map(|o| {
            if o.0.is_empty() && rebuild.is_none() {
                "none".to_string()
            } else {
                o.name()
            }
        });
        // landmark positions follow the final mesh exactly
        let landmarks = lms
            .into_iter()
            .map(|(n, sp, _)| (n, sp, mesh.point_at(&sp)))
            .collect();
        mesh.validate()?;
        let parts14 = to_parts14(&p17);
        let parts8 = to_parts8(&parts14);
        Ok(SynthSample {
            mesh,
            landmarks,
            measurements,
            parts14,
            parts8,
            parts17: p17,
            joints,
            units,
            meta: SampleInfo {
                seed,
                index,
                subject: format!("s{seed}-{subject:06}"),
                age_years: years,
                phenotype,
                pose,
                pose_rejections: rejections,
                stature_m: stature,
                mass_kg: mass,
                augment: self.opts.augment.names(),
                hidden_landmarks: hidden,
                clothes,
                garment_depth_mm,
            },
        })
    }
}

impl Generator<'_> {
    /// The outfit of sample `index` (`None` without `clothes`).
    fn outfit(&self, seed: u64, index: u64) -> Result<Option<Outfit>> {
        match self.opts.augment.clothes.as_deref() {
            None => Ok(None),
            Some("random") => {
                let mut rng = ChaCha8Rng::seed_from_u64(stream_seed(seed, index, 5));
                let k = rng.random_range(0..RANDOM_OUTFITS.len());
                Ok(Some(Outfit(RANDOM_OUTFITS[k].to_vec())))
            }
            Some(spec) => Outfit::parse(spec).map(Some),
        }
    }

    /// The levels garments are cut to, from the skeleton and the parts of a standing body.
    fn levels(&self, body: &Mesh, heads: &[DVec3], stature: f64) -> Result<BodyLevels> {
        let m = self.model;
        let joint = |b: &str| {
            m.rig
                .index(b)
                .map(|j| heads[j])
                .ok_or_else(|| Error::option("--augment", format!("clothes: the rig has no {b}")))
        };
        let both = |b: &str| -> Result<[DVec3; 2]> {
            Ok([joint(&format!("{b}.L"))?, joint(&format!("{b}.R"))?])
        };
        let mean_z = |v: [DVec3; 2]| (v[0].z + v[1].z) / 2.0;
        let crotch = body
            .positions
            .iter()
            .zip(&self.parts17)
            .filter(|(_, &l)| l == clothes::p17::PELVIS)
            .map(|(p, _)| p.z)
            .fold(f64::INFINITY, f64::min);
        let (mut c, mut n) = (DVec3::ZERO, 0.0f64);
        for (p, &l) in body.positions.iter().zip(&self.parts17) {
            if l == clothes::p17::HEAD {
                c += *p;
                n += 1.0;
            }
        }
        let shoulder = both("upperarm01")?;
        Ok(BodyLevels {
            crotch,
            waist: joint("spine03")?.z,
            armpit: mean_z(shoulder) - 0.04 * stature,
            knee: mean_z(both("lowerleg01")?),
            ankle: mean_z(both("foot")?),
            stature,
            shoulder,
            elbow: both("lowerarm01")?,
            head_centre: c / n.max(1.0),
        })
    }

    /// The true measurements of a posed body on the template topology (metres, z up): its
    /// landmarks, its template parts and the skeleton's torso frame.
    fn true_measurements(
        &self,
        body: &Mesh,
        lms: &[(&'static str, SurfacePoint, DVec3)],
        heads: &[DVec3],
    ) -> Vec<bodymark_data::format::MeasurementRecord> {
        let m = self.model;
        let joint = |b: &str| m.rig.index(b).map(|j| heads[j]);
        let (Some(hl), Some(hr), Some(sl), Some(sr)) = (
            joint("upperleg01.L"),
            joint("upperleg01.R"),
            joint("upperarm01.L"),
            joint("upperarm01.R"),
        ) else {
            return Vec::new();
        };
        let Some((up, front)) = torso_frame_of(hl, hr, sl, sr) else {
            return Vec::new();
        };
        let parts14 = to_parts14(&self.parts17);
        let landmarks: Vec<bodymark_measure::InputLandmark> = lms
            .iter()
            .map(|(n, _, x)| bodymark_measure::InputLandmark {
                name: n.to_string(),
                position: *x,
                confidence: 1.0,
            })
            .collect();
        let input = bodymark_measure::BodyInput {
            mesh: body,
            mm_per_unit: 1000.0,
            up,
            front,
            parts14: &parts14,
            landmarks: &landmarks,
            support: None,
        };
        let opts = bodymark_measure::MeasureOptions {
            cylinders: false,
            ..Default::default()
        };
        match bodymark_measure::measure(&input, &opts) {
            Ok(sheet) => sheet
                .measurements
                .iter()
                .map(|x| bodymark_data::format::MeasurementRecord {
                    name: x.def.name.to_string(),
                    value: x.value,
                    unit: x.def.unit.to_string(),
                    definition: x.def.definition(),
                    landmarks: x.def.landmarks.iter().map(|s| s.to_string()).collect(),
                    confidence: 1.0,
                    warnings: Vec::new(),
                    path: None,
                })
                .collect(),
            Err(e) => {
                log::warn!("true measurements not taken: {e}");
                Vec::new()
            }
        }
    }
}

/// The torso frame of paper 000 §3.2 from the hip and shoulder joints: `up` from the hips'
/// middle to the shoulders' middle, `left` along the hips made orthogonal to `up`, `front =
/// left × up`. Returns `(up, front)`.
fn torso_frame_of(hl: DVec3, hr: DVec3, sl: DVec3, sr: DVec3) -> Option<(DVec3, DVec3)> {
    let up = ((sl + sr) / 2.0 - (hl + hr) / 2.0).try_normalize()?;
    let left = hl - hr;
    let left = (left - up * left.dot(up)).try_normalize()?;
    Some((up, left.cross(up)))
}

/// The face of `mesh` with exactly these corners in this order.
fn face_index(mesh: &Mesh, tri: [u32; 3]) -> u32 {
    mesh.faces
        .iter()
        .position(|f| *f == tri)
        .expect("a kept face is in the sub-mesh") as u32
}

/// The closest point to `x` on the faces of `mesh` within two rings of vertex `v` (all faces
/// when `v` is `u32::MAX`). `vf` lists the faces of each vertex.
fn project_near(mesh: &Mesh, vf: &[Vec<u32>], v: u32, x: DVec3) -> SurfacePoint {
    let mut faces: Vec<u32> = Vec::new();
    if v != u32::MAX {
        let mut ring = vec![v];
        for _ in 0..2 {
            let mut next = ring.clone();
            for &a in &ring {
                for &f in &vf[a as usize] {
                    next.extend_from_slice(&mesh.faces[f as usize]);
                }
            }
            next.sort_unstable();
            next.dedup();
            ring = next;
        }
        for &a in &ring {
            faces.extend_from_slice(&vf[a as usize]);
        }
        faces.sort_unstable();
        faces.dedup();
    }
    if faces.is_empty() {
        faces = (0..mesh.faces.len() as u32).collect();
    }
    let mut best: Option<(f64, SurfacePoint)> = None;
    for &fi in &faces {
        let [a, b, c] = mesh.triangle(fi as usize);
        let (q, bary) = closest_point_triangle(x, a, b, c);
        let d = (q - x).length_squared();
        if best.as_ref().is_none_or(|(bd, _)| d < *bd) {
            best = Some((d, SurfacePoint { face: fi, bary }));
        }
    }
    best.map(|b| b.1).expect("a mesh with faces")
}

/// A uniformly random rotation (Shoemake 1992, "Uniform random rotations", Graphics Gems III).
fn random_rotation<R: Rng>(rng: &mut R) -> DMat3 {
    let (u1, u2, u3): (f64, f64, f64) = (rng.random(), rng.random(), rng.random());
    let tau = std::f64::consts::TAU;
    let q = glam::DQuat::from_xyzw(
        (1.0 - u1).sqrt() * (tau * u2).sin(),
        (1.0 - u1).sqrt() * (tau * u2).cos(),
        u1.sqrt() * (tau * u3).sin(),
        u1.sqrt() * (tau * u3).cos(),
    );
    DMat3::from_quat(q.normalize())
}

/// A summary of a sample's landmark accuracy: the largest distance between a landmark's
/// stored position and the mesh surface at its surface point (should be ~0).
pub fn landmark_self_check(s: &SynthSample) -> f64 {
    s.landmarks
        .iter()
        .map(|(_, sp, x)| (s.mesh.point_at(sp) - *x).length())
        .fold(0.0, f64::max)
}

/// Named joints as a map (for JSON).
pub fn joints_map(s: &SynthSample) -> BTreeMap<String, [f64; 3]> {
    s.joints
        .iter()
        .map(|(n, p)| (n.clone(), p.to_array()))
        .collect()
}
