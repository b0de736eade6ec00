//! `heatkp`: heat-kernel feature points named by a classifier (paper 002, Lovato et al.).
//!
//! Unlike `phds`, it does not regress every landmark: it finds the **salient points** of the
//! scan — maxima of the auto-diffusion function (ADF) over the one-ring at the scales
//! `s = 100, 25, 1` of the 100 log-spaced heat times in `[4 ln 10 / λ_max, 4 ln 10 / λ_2]`
//! ([`points`]) — describes each by its HKS (Eq. 4) or derivative HKS (Eq. 5), and names it
//! with a classifier trained on labelled points ([`classify`]: K-NN, or the dissimilarity
//! space of [PPD02] with a Fisher discriminant). A landmark no salient point reaches is
//! absent, not guessed; each returned landmark's confidence is its label's posterior.
//!
//! Beyond the paper:
//! * the training labels are exact: a salient point of a synthetic body takes the side-less
//!   name of the catalog landmark within [`HeatKpSettings::label_radius`] (geodesic, a
//!   fraction of the geodesic diameter), else `none`, so it trains on hundreds of bodies;
//! * a point persisting across scales is one point ([`points::salient_points`]);
//! * a class is only given to points on the body parts where its training points lie (the
//!   segmenter's parts; learned, not hand-written);
//! * a symmetric pair is decided together with the body frame and the sided segments, so left
//!   and right are never both given to one side.
//!
//! The scan is prepared once ([`crate::PreparedBody`]: working mesh, segments, frame and the
//! segmenter's eigenpairs, shared with `phds`).

pub mod classify;
pub mod experiments;
pub mod points;

use crate::model::{decode_payload, encode_payload};
use crate::{
    Detection, Error, Landmarker, ModelFile, Prediction, PrepareOptions, PreparedBody, Result,
    StageTime, TrainOptions, TrainingSummary,
};
use bodymark_data::catalog;
use bodymark_data::dataset::{Dataset, Sample};
use bodymark_mesh::{DVec3, Mesh};
use bodymark_spectral::eigen::Spectrum;
use classify::{Dissimilarity, Examples, Knn, Metric};
use points::{Descriptor, SalientPoint};
use rand::seq::SliceRandom;
use rand::SeedableRng;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// The method name.
pub const METHOD: &str = "heatkp";
/// Version of the payload this build writes and reads.
pub const METHOD_VERSION: u32 = 1;
/// The label of points near no landmark.
pub const NONE: &str = "none";

/// The registry entry of `heatkp`.
pub const HEATKP: crate::Method = crate::Method {
    name: METHOD,
    summary: "paper 002: heat-kernel salient points (ADF maxima at several scales) named by \
              K-NN or a dissimilarity-space Fisher classifier on HKS/DHKS",
    train: Some(train),
    load,
    builtin: Some(builtin),
};

/// The embedded default model (see `crates/landmark/models/README.md`).
pub static DEFAULT_MODEL: &[u8] = include_bytes!("../../models/heatkp-default.bmmodel");

/// The embedded model (the registry's `builtin`), decoded once per process.
///
/// # Errors
/// [`Error::Model`] if the embedded bytes do not decode (a build problem).
pub fn builtin() -> Result<Box<dyn Landmarker>> {
    static CACHE: std::sync::OnceLock<std::result::Result<HeatKp, String>> =
        std::sync::OnceLock::new();
    crate::model::embedded(&CACHE, DEFAULT_MODEL, "heatkp", HeatKp::from_model)
        .map(|m| Box::new(m) as Box<dyn Landmarker>)
}

/// Train `heatkp` (the registry's `train`).
///
/// # Errors
/// As [`HeatKp::fit`].
pub fn train(ds: &Dataset, opts: &TrainOptions) -> Result<Box<dyn Landmarker>> {
    Ok(Box::new(HeatKp::fit(ds, opts)?))
}

/// Load a `heatkp` model file (the registry's `load`).
///
/// # Errors
/// [`Error::Model`] for a model of another method or a bad payload.
pub fn load(model: &ModelFile) -> Result<Box<dyn Landmarker>> {
    Ok(Box::new(HeatKp::from_model(model)?))
}

/// Which classifier names the points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Classifier {
    /// K-nearest neighbours (Euclidean).
    Knn,
    /// Dissimilarity space (χ² for HKS, angular for DHKS) with a Fisher discriminant.
    Dissimilarity,
}

/// The settings of `heatkp` (`--set key=value` when training).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HeatKpSettings {
    /// Working-mesh vertex count.
    pub working_vertices: usize,
    /// Laplace–Beltrami eigenpairs (the HKS times' range follows from them: with 200 on a
    /// 2048-vertex body the finest scale resolves the nose and the heels; 100 does not).
    /// Default 200.
    pub eigenpairs: usize,
    /// ADF scales searched for maxima (1 = finest … 100 = coarsest). Default 100, 25, 1.
    pub scales: Vec<usize>,
    /// Neighbourhood of the maxima, in rings. Default 1.
    pub ring: usize,
    /// Maxima closer than this (fraction of the geodesic diameter) at a finer scale are the
    /// same point. Default 0.02.
    pub merge: f64,
    /// Training: a point within this geodesic distance of a landmark (fraction of the
    /// diameter) is labelled with it. Default 0.03.
    pub label_radius: f64,
    /// The descriptor. Default DHKS.
    pub descriptor: Descriptor,
    /// The classifier used by `detect`. Default K-NN (on SHREC'07 it names more landmarks
    /// than the dissimilarity classifier at the same precision).
    pub classifier: Classifier,
    /// K of the K-NN. Default 10.
    pub k: usize,
    /// Subjects whose points are the dissimilarity prototypes. Default 5.
    pub prototype_subjects: usize,
    /// Training points kept per class (a seeded subsample). Default 400.
    pub max_per_class: usize,
    /// Training points kept of `none` (most salient points are near no landmark; keeping
    /// more of them keeps the K-NN's prior nearer the truth). Default 400.
    #[serde(default = "default_max_none")]
    pub max_none: usize,
    /// Covariance shrinkage of the Fisher discriminant. Default 0.01.
    pub shrinkage: f64,
    /// A class is learned when its landmark has a salient point on at least this share of
    /// the training bodies. Default 0.2.
    pub min_class_share: f64,
    /// Landmarks below this posterior are not returned. Default 0.5.
    pub min_confidence: f64,
    /// Give a class only to points on the parts its training points lie on. Default on.
    pub part_gate: bool,
    /// Per-class posterior thresholds are set by a subject-wise cross-validation on the
    /// training bodies so that at least this share of the landmarks returned lies within
    /// `correct_within` of the true landmark of its name ([`calibrate`]; a class that cannot
    /// reach it is not returned). Default 0.95; 0 turns the
    /// calibration off (every class uses `min_confidence`).
    #[serde(default = "default_precision")]
    pub precision: f64,
    /// What the calibration counts as right: within this geodesic distance of the true
    /// landmark of the same name, as a fraction of the diameter. Default 0.05.
    #[serde(default = "default_within")]
    pub correct_within: f64,
    /// Among the points named as an extremity (head top, fingertip, toe, heel), take the
    /// one furthest out by the landmark's own definition (`bodymark_landmark::phds::rules`)
    /// rather than the most probable. Default on.
    #[serde(default = "default_true")]
    pub extremal: bool,
    /// Move each returned landmark by its catalog refinement rule, as `phds` does. Default
    /// on.
    #[serde(default = "default_true")]
    pub refine: bool,
    /// Move a point named as a fingertip to the middle finger's tip of its hand
    /// ([`furthest_from_junction`]). Default off: it helped on synthetic bodies (60% → 72%
    /// within 5% of the diameter) and hurt on SHREC'07's spread fingers (64–77% → 36–54%).
    #[serde(default)]
    pub snap_fingertips: bool,
}

fn default_precision() -> f64 {
    0.95
}

fn default_max_none() -> usize {
    400
}

fn default_within() -> f64 {
    0.05
}

fn default_true() -> bool {
    true
}

/// Landmarks whose named point, when on the segment `hand` (`parts14`), moves to the vertex
/// of that segment geodesically furthest from its boundary with `forearm`: a fingertip is
/// "the point of the hand furthest from the wrist", and on a coarse working mesh the salient
/// point of a hand is as often the tip of the thumb or of another finger.
pub const SNAP: [(&str, i32, i32); 2] = [("fingertip_l", 6, 4), ("fingertip_r", 7, 5)];

/// The tip of the middle finger of the hand segment `a` (boundary with the forearm `b`):
/// among the vertices of `a` that are local maxima of the geodesic distance (edge graph)
/// from the boundary and reach at least 70% of its largest value (the finger tips), the one
/// nearest to the hand's axis (boundary centre → hand centroid) — the middle finger is the
/// central one, the thumb the furthest off the axis. `None` when the segments do not touch.
pub fn furthest_from_junction(
    mesh: &Mesh,
    neighbours: &[Vec<u32>],
    parts: &[i32],
    a: i32,
    b: i32,
) -> Option<u32> {
    let n = mesh.vertex_count();
    let sources: Vec<u32> = (0..n)
        .filter(|&v| parts[v] == a && neighbours[v].iter().any(|&u| parts[u as usize] == b))
        .map(|v| v as u32)
        .collect();
    if sources.is_empty() {
        return None;
    }
    let d = bodymark_spectral::geodesic::dijkstra(mesh, &sources);
    let on: Vec<usize> = (0..n)
        .filter(|&v| parts[v] == a && d[v].is_finite())
        .collect();
    let max = on.iter().map(|&v| d[v]).fold(0.0, f64::max);
    let centre = |vs: &mut dyn Iterator<Item = usize>| {
        let (mut acc, mut k) = (DVec3::ZERO, 0usize);
        for v in vs {
            acc += mesh.positions[v];
            k += 1;
        }
        (k > 0).then(|| acc / k as f64)
    };
    let root = centre(&mut sources.iter().map(|&v| v as usize))?;
    let mid = centre(&mut on.iter().copied())?;
    let axis = (mid - root).try_normalize();
    let tips: Vec<usize> = on
        .iter()
        .copied()
        .filter(|&v| {
            d[v] >= 0.7 * max
                && neighbours[v]
                    .iter()
                    .all(|&u| parts[u as usize] != a || d[u as usize] <= d[v])
        })
        .collect();
    let off_axis = |v: usize| {
        let r = mesh.positions[v] - root;
        axis.map_or(0.0, |ax| (r - ax * r.dot(ax)).length())
    };
    tips.iter()
        .copied()
        .min_by(|&x, &y| off_axis(x).total_cmp(&off_axis(y)).then(x.cmp(&y)))
        .map(|v| v as u32)
}

/// The landmarks picked by their definition's extremity among the named points
/// ([`HeatKpSettings::extremal`]).
pub const EXTREMAL: [&str; 7] = [
    "head_top",
    "fingertip_l",
    "fingertip_r",
    "toe_l",
    "toe_r",
    "heel_l",
    "heel_r",
];

impl Default for HeatKpSettings {
    fn default() -> Self {
        HeatKpSettings {
            working_vertices: 2048,
            eigenpairs: 200,
            scales: vec![100, 25, 1],
            ring: 1,
            merge: 0.02,
            label_radius: 0.03,
            descriptor: Descriptor::Dhks,
            classifier: Classifier::Knn,
            k: 10,
            prototype_subjects: 5,
            max_per_class: 400,
            max_none: 400,
            shrinkage: 0.01,
            min_class_share: 0.2,
            min_confidence: 0.5,
            part_gate: true,
            precision: 0.95,
            correct_within: 0.05,
            extremal: true,
            refine: true,
            snap_fingertips: false,
        }
    }
}

impl HeatKpSettings {
    /// The defaults with `--set` values applied.
    ///
    /// # Errors
    /// [`Error::Training`] for an unknown key or a value of the wrong kind.
    pub fn from_options(opts: &TrainOptions) -> Result<HeatKpSettings> {
        let mut s = HeatKpSettings::default();
        let bad = |k: &str, v: &serde_json::Value, what: &str| {
            Error::Training(format!("heatkp setting '{k}' must be {what}, not {v}"))
        };
        for (k, v) in &opts.settings {
            let num = || v.as_f64().ok_or_else(|| bad(k, v, "a number"));
            let whole = || {
                v.as_u64()
                    .map(|n| n as usize)
                    .ok_or_else(|| bad(k, v, "a whole number"))
            };
            match k.as_str() {
                "working_vertices" => s.working_vertices = whole()?.max(200),
                "eigenpairs" => s.eigenpairs = whole()?.max(10),
                "scales" => {
                    let text = v.as_str().map(str::to_string).unwrap_or_else(|| v.to_string());
                    s.scales = text
                        .split([',', '+', ' '])
                        .filter(|t| !t.is_empty())
                        .map(|t| t.parse::<usize>().ok().filter(|&n| (1..=100).contains(&n)))
                        .collect::<Option<Vec<_>>>()
                        .filter(|x| !x.is_empty())
                        .ok_or_else(|| bad(k, v, "scales 1..100 separated by '+' or ','"))?;
                }
                "ring" => s.ring = whole()?.max(1),
                "merge" => s.merge = num()?.max(0.0),
                "label_radius" => s.label_radius = num()?.max(1e-4),
                "descriptor" => {
                    s.descriptor = v
                        .as_str()
                        .and_then(Descriptor::parse)
                        .ok_or_else(|| bad(k, v, "hks or dhks"))?
                }
                "classifier" => {
                    s.classifier = match v.as_str() {
                        Some("knn") => Classifier::Knn,
                        Some("dissimilarity") => Classifier::Dissimilarity,
                        _ => return Err(bad(k, v, "knn or dissimilarity")),
                    }
                }
                "k" => s.k = whole()?.max(1),
                "prototype_subjects" => s.prototype_subjects = whole()?.max(1),
                "max_per_class" => s.max_per_class = whole()?.max(10),
                "max_none" => s.max_none = whole()?.max(10),
                "shrinkage" => s.shrinkage = num()?.clamp(0.0, 0.99),
                "min_class_share" => s.min_class_share = num()?.clamp(0.0, 1.0),
                "min_confidence" => s.min_confidence = num()?.clamp(0.0, 1.0),
                "part_gate" => {
                    s.part_gate = v
                        .as_bool()
                        .or_else(|| v.as_str().map(|t| t == "true" || t == "on"))
                        .ok_or_else(|| bad(k, v, "true or false"))?
                }
                "precision" => s.precision = num()?.clamp(0.0, 1.0),
                "correct_within" => s.correct_within = num()?.max(1e-4),
                "extremal" | "refine" | "snap_fingertips" => {
                    let b = v
                        .as_bool()
                        .or_else(|| v.as_str().map(|t| t == "true" || t == "on"))
                        .ok_or_else(|| bad(k, v, "true or false"))?;
                    match k.as_str() {
                        "extremal" => s.extremal = b,
                        "refine" => s.refine = b,
                        _ => s.snap_fingertips = b,
                    }
                }
                other => {
                    return Err(Error::Training(format!(
                        "unknown heatkp setting '{other}'; known: working_vertices, eigenpairs, \
                         scales, ring, merge, label_radius, descriptor, classifier, k, \
                         prototype_subjects, max_per_class, max_none, shrinkage, min_class_share, \
                         min_confidence, part_gate, precision, correct_within, extremal, refine, snap_fingertips"
                    )))
                }
            }
        }
        Ok(s)
    }

    /// The shared preparation these settings need.
    pub fn prepare_options(&self) -> PrepareOptions {
        PrepareOptions {
            fill_holes: false,
            working_vertices: self.working_vertices,
            eigenpairs: self.eigenpairs,
        }
    }

    /// The distance the dissimilarity classifier uses with this descriptor (the paper's best:
    /// χ² for HKS, angular for DHKS).
    pub fn metric(&self) -> Metric {
        match self.descriptor {
            Descriptor::Hks => Metric::ChiSquare,
            Descriptor::Dhks => Metric::Angular,
        }
    }
}

/// The `parts8` index of a `parts14` label (`-1` stays `-1`).
pub fn part8_of(p14: i32) -> i32 {
    usize::try_from(p14).map_or(-1, |i| catalog::parts14_to_parts8(i) as i32)
}

/// The side of a `parts14` label: `Some(true)` left, `Some(false)` right, `None` for head,
/// torso and unlabelled.
pub fn side_of(p14: i32) -> Option<bool> {
    (p14 >= 2).then_some((p14 - 2) % 2 == 0)
}

/// The side-less name of a catalog landmark (`fingertip_l` → `fingertip`).
pub fn base_name(name: &str) -> &str {
    name.strip_suffix("_l")
        .or_else(|| name.strip_suffix("_r"))
        .unwrap_or(name)
}

/// The salient points of one prepared body, with everything the classifiers and the
/// placement need.
#[derive(Debug, Clone)]
pub struct BodyPoints {
    /// The points.
    pub points: Vec<SalientPoint>,
    /// Their HKS descriptors (Eq. 4).
    pub hks: Vec<Vec<f32>>,
    /// Their DHKS descriptors (Eq. 5).
    pub dhks: Vec<Vec<f32>>,
    /// Their `parts14` labels.
    pub parts14: Vec<i32>,
    /// Their signed distance along the body frame's left axis from the frame origin.
    pub lateral: Vec<f64>,
    /// Geodesic diameter of the working mesh.
    pub diameter: f64,
    /// Maxima found at each scale of `settings.scales`, before merging.
    pub per_scale: Vec<(usize, usize)>,
    /// For each [`EXTREMAL`] landmark, the height of its definition's rule at every point
    /// (`None` where the rule's reference, e.g. the wrist, is missing).
    pub heights: Vec<(&'static str, Vec<f64>)>,
    /// For each [`SNAP`] landmark, the working vertex each point moves to when named so.
    pub snaps: Vec<(&'static str, Vec<u32>)>,
}

impl BodyPoints {
    /// The working vertex landmark `name` is placed at when given to point `i`.
    pub fn vertex_for(&self, name: &str, i: usize) -> u32 {
        self.snaps
            .iter()
            .find(|s| s.0 == name)
            .map_or(self.points[i].vertex, |s| s.1[i])
    }

    /// The descriptors of `kind`.
    pub fn descriptors(&self, kind: Descriptor) -> &[Vec<f32>] {
        match kind {
            Descriptor::Hks => &self.hks,
            Descriptor::Dhks => &self.dhks,
        }
    }
}

/// Salient points and descriptors of a prepared body.
///
/// # Errors
/// [`Error::Input`] when the eigenpairs cannot be had.
pub fn body_points(body: &PreparedBody<'_>, settings: &HeatKpSettings) -> Result<BodyPoints> {
    body_points_in(body, settings, &rules_context(body))
}

/// [`body_points`] with the refinement rules' context made by the caller
/// ([`rules_context`]), so that a prediction makes it once.
///
/// # Errors
/// As [`body_points`].
pub fn body_points_in(
    body: &PreparedBody<'_>,
    settings: &HeatKpSettings,
    ctx: &crate::phds::rules::Context<'_>,
) -> Result<BodyPoints> {
    let clock = Instant::now();
    let pairs = body.eigenpairs(settings.eigenpairs)?;
    log::debug!(
        "heatkp: eigenpairs {:.3} s ({})",
        clock.elapsed().as_secs_f64(),
        if body
            .shared_eigenpairs()
            .is_some_and(|p| p.len() >= settings.eigenpairs)
        {
            "the segmenter's"
        } else {
            "solved here"
        }
    );
    let k = settings.eigenpairs.min(pairs.len());
    let spectrum = Spectrum::new(&pairs.values[..k], pairs.vectors.subcols(0, k));
    let adf = points::adf_scales(spectrum);
    let mesh = body.mesh();
    let diameter = body.diameter();
    let nb = body.neighbours();
    let per_scale = settings
        .scales
        .iter()
        .filter(|&&s| s >= 1 && s <= adf.ncols())
        .map(|&s| {
            let col: Vec<f64> = (0..adf.nrows()).map(|i| adf[(i, s - 1)]).collect();
            (s, points::ring_maxima(nb, &col, settings.ring).len())
        })
        .collect();
    let pts = points::salient_points(
        mesh,
        nb,
        &adf,
        &settings.scales,
        settings.ring,
        settings.merge * diameter,
    );
    log::debug!("heatkp: maxima {:.3} s", clock.elapsed().as_secs_f64());
    let frame = &body.segmentation.frame;
    let parts = body.parts14();
    let heights = EXTREMAL
        .iter()
        .filter_map(|&name| {
            pts.iter()
                .map(|p| ctx.height(name, mesh.positions[p.vertex as usize]))
                .collect::<Option<Vec<f64>>>()
                .map(|h| (name, h))
        })
        .collect();
    let snaps = if settings.snap_fingertips {
        SNAP.iter()
            .filter_map(|&(name, hand, forearm)| {
                let far = furthest_from_junction(mesh, nb, parts, hand, forearm)?;
                Some((
                    name,
                    pts.iter()
                        .map(|p| {
                            if parts[p.vertex as usize] == hand {
                                far
                            } else {
                                p.vertex
                            }
                        })
                        .collect(),
                ))
            })
            .collect()
    } else {
        Vec::new()
    };
    Ok(BodyPoints {
        heights,
        snaps,
        hks: pts
            .iter()
            .map(|p| points::descriptor(&adf, p.vertex as usize, Descriptor::Hks))
            .collect(),
        dhks: pts
            .iter()
            .map(|p| points::descriptor(&adf, p.vertex as usize, Descriptor::Dhks))
            .collect(),
        parts14: pts
            .iter()
            .map(|p| parts.get(p.vertex as usize).copied().unwrap_or(-1))
            .collect(),
        lateral: pts
            .iter()
            .map(|p| (mesh.positions[p.vertex as usize] - frame.origin).dot(frame.left))
            .collect(),
        points: pts,
        diameter,
        per_scale,
    })
}

/// The refinement rules' context on a prepared body (its frame, segments and diameter).
pub fn rules_context<'b>(body: &'b PreparedBody<'_>) -> crate::phds::rules::Context<'b> {
    crate::phds::rules::Context::new(
        body.input,
        body.mesh(),
        body.parts14(),
        body.neighbours(),
        crate::phds::axes_of(&body.segmentation.frame),
        body.diameter(),
    )
}

/// The side-less class name (or [`NONE`]) of each salient point of a training body: the
/// catalog landmark of `truth` geodesically nearest to the point (on the input surface),
/// when within `radius` × the diameter.
pub fn label_points(
    body: &PreparedBody<'_>,
    pts: &BodyPoints,
    truth: &[(&'static str, DVec3)],
    radius: f64,
) -> Vec<&'static str> {
    label_points_with_distances(body, pts, truth, radius).0
}

/// [`label_points`], also handing back, per truth landmark, the geodesic distance of every
/// working vertex from it as a fraction of the diameter.
#[allow(clippy::type_complexity)]
pub fn label_points_with_distances(
    body: &PreparedBody<'_>,
    pts: &BodyPoints,
    truth: &[(&'static str, DVec3)],
    radius: f64,
) -> (Vec<&'static str>, Vec<(&'static str, Vec<f32>)>) {
    let mut distances = Vec::with_capacity(truth.len());
    // Distances are taken on the input (the truth's own surface), as `bodymark eval` takes
    // them: the resampled working mesh can weld touching fingers or thighs together.
    let input = body.input;
    let back = body.back_map();
    let nearest: Vec<Option<u32>> = body
        .mesh()
        .positions
        .iter()
        .map(|&x| back.project(x).map(|sp| input.nearest_corner(&sp)))
        .collect();
    let limit = radius * pts.diameter;
    let inv = 1.0 / pts.diameter.max(f64::MIN_POSITIVE);
    let mut best: Vec<(f64, &'static str)> = vec![(f64::INFINITY, NONE); pts.points.len()];
    for (name, x) in truth {
        let Some(sp) = back.project(*x) else {
            continue;
        };
        let d_in = bodymark_spectral::geodesic::dijkstra_from_points(input, &[sp]);
        let d: Vec<f64> = nearest
            .iter()
            .map(|v| v.map_or(f64::INFINITY, |v| d_in[v as usize]))
            .collect();
        for (i, p) in pts.points.iter().enumerate() {
            let di = d[p.vertex as usize];
            if di <= limit && di < best[i].0 {
                best[i] = (di, base_name(name));
            }
        }
        distances.push((*name, d.iter().map(|x| (x * inv) as f32).collect()));
    }
    (best.into_iter().map(|(_, n)| n).collect(), distances)
}

/// One training body's labelled points.
#[derive(Debug, Clone)]
pub struct LabelledBody {
    /// The body's subject.
    pub subject: String,
    /// Its points.
    pub points: BodyPoints,
    /// Their side-less labels.
    pub labels: Vec<&'static str>,
    /// Per truth landmark, the geodesic distance of every working vertex from it (fraction
    /// of the diameter).
    pub truth: Vec<(&'static str, Vec<f32>)>,
}

/// Prepare a dataset sample and label its salient points.
///
/// # Errors
/// Reading, preparation and eigenpair errors.
pub fn labelled_body(
    s: &Sample,
    landmarks: &[&'static str],
    settings: &HeatKpSettings,
) -> Result<LabelledBody> {
    let mesh = s.load_mesh()?;
    let truth = s.load_truth()?;
    let truth: Vec<(&'static str, DVec3)> = landmarks
        .iter()
        .filter_map(|n| truth.get(n).map(|r| (*n, DVec3::from_array(r.position))))
        .collect();
    let body = PreparedBody::new(&mesh, settings.prepare_options())?;
    let points = body_points(&body, settings)?;
    let (labels, truth) =
        label_points_with_distances(&body, &points, &truth, settings.label_radius);
    Ok(LabelledBody {
        subject: s.subject.clone(),
        points,
        labels,
        truth,
    })
}

/// The fold (`0..folds`) of each body: its subject's rank among the sorted distinct subjects,
/// modulo `folds`, so no subject is in two folds.
pub fn subject_folds(bodies: &[LabelledBody], folds: usize) -> Vec<usize> {
    let mut subjects: Vec<&str> = bodies.iter().map(|b| b.subject.as_str()).collect();
    subjects.sort_unstable();
    subjects.dedup();
    bodies
        .iter()
        .map(|b| subjects.binary_search(&b.subject.as_str()).unwrap_or(0) % folds.max(1))
        .collect()
}

/// The index and value of the largest posterior (the first on ties; `(0, -inf)` when empty).
pub fn best_class(p: &[f64]) -> (usize, f64) {
    p.iter().enumerate().fold(
        (0, f64::NEG_INFINITY),
        |b, (c, &v)| if v > b.1 { (c, v) } else { b },
    )
}

impl HeatKp {
    /// A model with uncalibrated thresholds trained on `bodies` (a cross-validation's training
    /// folds).
    ///
    /// # Errors
    /// As [`fit_classifiers`].
    pub fn fit_on(
        bodies: &[&LabelledBody],
        settings: &HeatKpSettings,
        seed: u64,
    ) -> Result<HeatKp> {
        let set = training_set(bodies, settings.descriptor, settings, seed);
        let (knn, dissimilarity) = fit_classifiers(&set, settings, seed)?;
        Ok(HeatKp {
            settings: settings.clone(),
            classes: set.classes,
            allowed_parts: set.allowed_parts,
            knn,
            dissimilarity,
            thresholds: Vec::new(),
            training: TrainingSummary::default(),
        })
    }
}

/// Per-class thresholds by a 3-fold subject-wise cross-validation on the training bodies: the
/// held-out bodies' points are named with every threshold at 0, each returned landmark is
/// right when it lies within `settings.correct_within` of the diameter (geodesic) of the true
/// landmark of its name, and a class's threshold is the lowest
/// posterior above which at least `settings.precision` of its returned landmarks are right
/// (2.0, never returned, when no threshold reaches it on at least 5 landmarks).
///
/// # Errors
/// When a fold's classifiers cannot be fitted.
pub fn calibrate(
    bodies: &[LabelledBody],
    classes: &[String],
    settings: &HeatKpSettings,
    seed: u64,
) -> Result<Vec<f64>> {
    let folds = 3usize;
    let fold = subject_folds(bodies, folds);
    let mut seen: Vec<Vec<(f64, bool)>> = vec![Vec::new(); classes.len()];
    for f in 0..folds {
        let train: Vec<&LabelledBody> = bodies
            .iter()
            .zip(&fold)
            .filter(|(_, &k)| k != f)
            .map(|(b, _)| b)
            .collect();
        if train.is_empty() || train.len() == bodies.len() {
            continue;
        }
        let model = HeatKp::fit_on(&train, settings, seed)?;
        for b in bodies
            .iter()
            .zip(&fold)
            .filter(|(_, &k)| k == f)
            .map(|(b, _)| b)
        {
            for (name, i, p) in model.name_points_above(&b.points, Some(0.0)) {
                let base = base_name(name);
                let Some(c) = classes.iter().position(|x| x == base) else {
                    continue;
                };
                let Some(d) = b.truth.iter().find(|t| t.0 == name) else {
                    continue;
                };
                let v = b.points.vertex_for(name, i) as usize;
                seen[c].push((p, (d.1[v] as f64) <= settings.correct_within));
            }
        }
    }
    Ok(seen
        .into_iter()
        .enumerate()
        .map(|(c, mut v)| {
            if c == 0 {
                return 0.0;
            }
            v.sort_by(|a, b| b.0.total_cmp(&a.0));
            log::info!(
                "heatkp calibration: {}: {} of {} held-out landmarks right",
                classes[c],
                v.iter().filter(|x| x.1).count(),
                v.len()
            );
            let mut right = 0usize;
            let mut best = 2.0;
            for (k, (p, ok)) in v.iter().enumerate() {
                right += usize::from(*ok);
                let n = k + 1;
                let tie = v.get(k + 1).is_some_and(|x| x.0 == *p);
                if !tie && n >= 5 && right as f64 >= settings.precision * n as f64 {
                    best = *p;
                }
            }
            best
        })
        .collect())
}

/// The trained `heatkp` landmarker.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HeatKp {
    /// Settings it was trained with.
    pub settings: HeatKpSettings,
    /// Class names: [`NONE`] first, then side-less landmark names in catalog order.
    pub classes: Vec<String>,
    /// Per class, the `parts8` it may be given on (the part gate).
    pub allowed_parts: Vec<[bool; 8]>,
    /// The K-NN classifier.
    pub knn: Knn,
    /// The dissimilarity classifier.
    pub dissimilarity: Dissimilarity,
    /// Per class, the posterior a point needs to be returned (empty: `min_confidence` for
    /// all; above 1: never returned).
    #[serde(default)]
    pub thresholds: Vec<f64>,
    /// What it was trained on (kept in the model file's header, not in the payload, so that
    /// the payload is the same for the same data and seed).
    #[serde(skip)]
    pub training: TrainingSummary,
}

/// The classes, part gates and examples of a set of labelled bodies.
pub struct TrainingSet {
    /// Class names, [`NONE`] first.
    pub classes: Vec<String>,
    /// Per class, the parts its points lie on.
    pub allowed_parts: Vec<[bool; 8]>,
    /// The (subsampled) examples.
    pub examples: Examples,
    /// The subject of each example.
    pub subjects: Vec<String>,
}

/// Classes and examples from labelled bodies: a landmark becomes a class when at least
/// `min_class_share` of the bodies have a point labelled with it; each class keeps at most
/// `max_per_class` examples (a seeded subsample).
pub fn training_set(
    bodies: &[&LabelledBody],
    kind: Descriptor,
    settings: &HeatKpSettings,
    seed: u64,
) -> TrainingSet {
    let mut classes: Vec<String> = vec![NONE.to_string()];
    for def in catalog::LANDMARKS.iter() {
        let b = base_name(def.name);
        if classes.iter().any(|c| c == b) {
            continue;
        }
        let with = bodies.iter().filter(|lb| lb.labels.contains(&b)).count();
        if with > 0 && with as f64 >= settings.min_class_share * bodies.len() as f64 {
            classes.push(b.to_string());
        }
    }
    let class_of = |l: &str| classes.iter().position(|c| c == l).unwrap_or(0);
    let mut rows: Vec<Vec<(usize, usize)>> = vec![Vec::new(); classes.len()];
    let mut part_count = vec![[0usize; 8]; classes.len()];
    for (b, lb) in bodies.iter().enumerate() {
        for (i, l) in lb.labels.iter().enumerate() {
            let c = class_of(l);
            rows[c].push((b, i));
            let p = part8_of(lb.points.parts14[i]);
            if p >= 0 {
                part_count[c][p as usize] += 1;
            }
        }
    }
    let allowed_parts = part_count
        .iter()
        .enumerate()
        .map(|(c, pc)| {
            let total: usize = pc.iter().sum();
            let mut a = [c == 0; 8];
            for p in 0..8 {
                a[p] |= pc[p] >= 2 && pc[p] as f64 >= 0.02 * total as f64;
            }
            a
        })
        .collect();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x4845_4154);
    let dims = match kind {
        Descriptor::Hks => points::TIME_SAMPLES,
        Descriptor::Dhks => points::TIME_SAMPLES - 1,
    };
    let mut examples = Examples::new(dims);
    let mut subjects = Vec::new();
    for (c, r) in rows.iter_mut().enumerate() {
        r.shuffle(&mut rng);
        r.truncate(if c == 0 {
            settings.max_none
        } else {
            settings.max_per_class
        });
        r.sort_unstable();
        for &(b, i) in r.iter() {
            examples.push(&bodies[b].points.descriptors(kind)[i], c as u16);
            subjects.push(bodies[b].subject.clone());
        }
    }
    TrainingSet {
        classes,
        allowed_parts,
        examples,
        subjects,
    }
}

/// The two classifiers trained on a training set; the dissimilarity prototypes are the
/// examples of `prototype_subjects` subjects (seeded choice).
///
/// # Errors
/// [`Error::Training`] when the Fisher discriminant cannot be fitted.
pub fn fit_classifiers(
    set: &TrainingSet,
    settings: &HeatKpSettings,
    seed: u64,
) -> Result<(Knn, Dissimilarity)> {
    let knn = Knn {
        k: settings.k,
        classes: set.classes.len(),
        examples: set.examples.clone(),
    };
    let mut subjects: Vec<&String> = set.subjects.iter().collect();
    subjects.sort();
    subjects.dedup();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x5052_4f54);
    subjects.shuffle(&mut rng);
    subjects.truncate(settings.prototype_subjects);
    let mut protos = Examples::new(set.examples.dims);
    for i in 0..set.examples.len() {
        if subjects.contains(&&set.subjects[i]) {
            protos.push(set.examples.row(i), set.examples.labels[i]);
        }
    }
    let dissimilarity = Dissimilarity::fit(
        &set.examples,
        protos,
        set.classes.len(),
        settings.metric(),
        settings.shrinkage,
    )
    .map_err(Error::Training)?;
    Ok((knn, dissimilarity))
}

impl HeatKp {
    /// Train on every sample of `ds` with ground truth (others are skipped with a log line).
    ///
    /// # Errors
    /// [`Error::Training`] for bad settings, when no body can be used, or when no landmark
    /// has salient points.
    pub fn fit(ds: &Dataset, opts: &TrainOptions) -> Result<HeatKp> {
        use rayon::prelude::*;
        let t0 = Instant::now();
        let settings = HeatKpSettings::from_options(opts)?;
        let bar = crate::phds::progress_bar(opts.progress, ds.len(), "heatkp: salient points");
        let bodies: Vec<LabelledBody> = ds
            .samples
            .par_iter()
            .filter_map(|s| {
                let r = labelled_body(s, &opts.landmarks, &settings);
                bar.inc(1);
                match r {
                    Ok(b) => Some(b),
                    Err(e) => {
                        log::warn!("heatkp: skipping {}: {e}", s.stem);
                        None
                    }
                }
            })
            .collect();
        bar.finish_and_clear();
        if bodies.is_empty() {
            return Err(Error::Training(format!(
                "none of the {} samples of {} could be used",
                ds.len(),
                ds.name()
            )));
        }
        let refs: Vec<&LabelledBody> = bodies.iter().collect();
        let set = training_set(&refs, settings.descriptor, &settings, opts.seed);
        if set.classes.len() < 2 {
            return Err(Error::Training(
                "no landmark has salient points near it on enough bodies".into(),
            ));
        }
        let (knn, dissimilarity) = fit_classifiers(&set, &settings, opts.seed)?;
        let thresholds = if settings.precision > 0.0 {
            calibrate(&bodies, &set.classes, &settings, opts.seed)?
        } else {
            Vec::new()
        };
        let mut subjects: Vec<&str> = bodies.iter().map(|b| b.subject.as_str()).collect();
        subjects.sort_unstable();
        subjects.dedup();
        Ok(HeatKp {
            settings,
            classes: set.classes,
            allowed_parts: set.allowed_parts,
            knn,
            dissimilarity,
            thresholds,
            training: TrainingSummary {
                dataset: ds.name(),
                samples: bodies.len(),
                subjects: subjects.len(),
                seed: opts.seed,
                seconds: t0.elapsed().as_secs_f64(),
            },
        })
    }

    /// Read a model file.
    ///
    /// # Errors
    /// [`Error::Model`] for another method or a bad payload.
    pub fn from_model(model: &ModelFile) -> Result<HeatKp> {
        model.expect_method(METHOD, METHOD_VERSION)?;
        let mut h: HeatKp = decode_payload(&model.payload)?;
        h.training = model.header.training.clone();
        Ok(h)
    }

    /// Class posteriors of point `i`, after the part gate (renormalised; all mass on `none`
    /// when the gate leaves nothing).
    pub fn posteriors(&self, pts: &BodyPoints, i: usize) -> Vec<f64> {
        let x = &pts.descriptors(self.settings.descriptor)[i];
        let mut p = match self.settings.classifier {
            Classifier::Knn => self.knn.posteriors(x),
            Classifier::Dissimilarity => self.dissimilarity.posteriors(x),
        };
        if self.settings.part_gate {
            let part = part8_of(pts.parts14[i]);
            for (c, v) in p.iter_mut().enumerate().skip(1) {
                if part < 0 || !self.allowed_parts[c][part as usize] {
                    *v = 0.0;
                }
            }
            let s: f64 = p.iter().sum();
            if s > 0.0 {
                p.iter_mut().for_each(|v| *v /= s);
            } else {
                p[0] = 1.0;
            }
        }
        p
    }

    /// The posterior class `c` needs to be returned.
    pub fn threshold(&self, c: usize) -> f64 {
        self.thresholds
            .get(c)
            .copied()
            .unwrap_or(self.settings.min_confidence)
            .max(self.settings.min_confidence)
    }

    /// The named points of a body: per catalog landmark, `(point index, posterior)`. Each
    /// point takes its most probable class; a class goes to its most probable point above
    /// its threshold ([`HeatKp::threshold`]; an [`EXTREMAL`] landmark to the point furthest
    /// out by its definition); a sided class goes to its best point on each side, the side
    /// taken from the sided segment under the point, else from the body frame's left axis.
    pub fn name_points(&self, pts: &BodyPoints) -> Vec<(&'static str, usize, f64)> {
        self.name_points_above(pts, None)
    }

    /// [`HeatKp::name_points`] with one threshold for every class (`None`: the model's).
    fn name_points_above(
        &self,
        pts: &BodyPoints,
        threshold: Option<f64>,
    ) -> Vec<(&'static str, usize, f64)> {
        let post: Vec<Vec<f64>> = (0..pts.points.len())
            .map(|i| self.posteriors(pts, i))
            .collect();
        let arg: Vec<(usize, f64)> = post.iter().map(|p| best_class(p)).collect();
        let mut out = Vec::new();
        for def in catalog::LANDMARKS.iter() {
            let base = base_name(def.name);
            let Some(c) = self.classes.iter().position(|x| x == base) else {
                continue;
            };
            let want = match def.side {
                catalog::Side::Mid => None,
                catalog::Side::Left => Some(true),
                catalog::Side::Right => Some(false),
            };
            let limit = threshold.unwrap_or_else(|| self.threshold(c));
            let heights = self
                .settings
                .extremal
                .then(|| pts.heights.iter().find(|h| h.0 == def.name))
                .flatten();
            let best = (0..pts.points.len())
                .filter(|&i| arg[i].0 == c && arg[i].1 >= limit)
                .filter(|&i| match want {
                    None => true,
                    Some(left) => side_of(pts.parts14[i]).unwrap_or(pts.lateral[i] > 0.0) == left,
                })
                .map(|i| {
                    // A side the frame and the segment disagree on is less certain.
                    let agree = match (want, side_of(pts.parts14[i])) {
                        (Some(_), Some(seg)) => seg == (pts.lateral[i] > 0.0),
                        _ => true,
                    };
                    (i, arg[i].1 * if agree { 1.0 } else { 0.5 })
                })
                .max_by(|a, b| {
                    let key = |x: &(usize, f64)| heights.map_or(x.1, |h| h.1[x.0]);
                    key(a).total_cmp(&key(b)).then(b.0.cmp(&a.0))
                });
            if let Some((i, p)) = best {
                out.push((def.name, i, p));
            }
        }
        out
    }

    /// Prediction on a prepared body whose options serve this model.
    fn predict_on(&self, body: &PreparedBody<'_>) -> Result<Prediction> {
        let mut timings = body.timings();
        let t = Instant::now();
        let ctx = rules_context(body);
        let pts = body_points_in(body, &self.settings, &ctx)?;
        timings.push(StageTime {
            stage: "salient points".into(),
            seconds: t.elapsed().as_secs_f64(),
        });
        let t = Instant::now();
        let named = self.name_points(&pts);
        timings.push(StageTime {
            stage: "classify".into(),
            seconds: t.elapsed().as_secs_f64(),
        });
        let mesh = body.mesh();
        let back = body.back_map();
        let selection = crate::phds::rules::Selection::from_env();
        let mut landmarks = Vec::new();
        for (name, i, p) in named {
            let mut x = mesh.positions[pts.vertex_for(name, i) as usize];
            if self.settings.refine && selection.includes(name) {
                x = ctx.refine(name, x).unwrap_or(x);
            }
            let Some(point) = back.project(x) else {
                continue;
            };
            let position = body.input.point_at(&point);
            landmarks.push(Detection {
                name,
                point,
                position,
                vertex: body.input.nearest_corner(&point),
                confidence: p.clamp(0.0, 1.0),
                off_surface: (position - x).length(),
            });
        }
        let mut warnings = Vec::new();
        if landmarks.is_empty() {
            warnings.push(format!(
                "no salient point was named with confidence {} or more ({} points found)",
                self.settings.min_confidence,
                pts.points.len()
            ));
        }
        let not_body = body
            .segmentation
            .warnings
            .iter()
            .any(|w| matches!(w, bodymark_segment::Warning::NotABody { .. }));
        if not_body && !landmarks.is_empty() {
            // The method returns only what it is sure of: on a shape the segmenter says is
            // not a body, nothing.
            warnings.push(format!(
                "{} salient point(s) were named, but none is returned on a shape the \
                 segmenter says is not a body",
                landmarks.len()
            ));
            landmarks.clear();
        }
        let pred = Prediction {
            landmarks,
            warnings,
            timings,
        };
        crate::phds::fold_segmentation(Ok(pred), &body.segmentation, body.segment_s)
    }
}

impl Landmarker for HeatKp {
    fn method(&self) -> &'static str {
        METHOD
    }

    fn landmarks(&self) -> Vec<&'static str> {
        catalog::LANDMARKS
            .iter()
            .filter(|d| self.classes.iter().any(|c| c == base_name(d.name)))
            .map(|d| d.name)
            .collect()
    }

    fn predict(&self, mesh: &Mesh) -> Result<Prediction> {
        let body = PreparedBody::new(mesh, self.settings.prepare_options())?;
        self.predict_on(&body)
    }

    fn preparation(&self) -> Option<PrepareOptions> {
        Some(self.settings.prepare_options())
    }

    fn predict_prepared(&self, body: &PreparedBody<'_>) -> Result<Prediction> {
        if body.options.serves(&self.settings.prepare_options()) {
            self.predict_on(body)
        } else {
            self.predict(body.input)
        }
    }

    fn to_model(&self) -> Result<ModelFile> {
        let payload = encode_payload(self)?;
        let names = self.landmarks();
        ModelFile::with_settings(
            METHOD,
            METHOD_VERSION,
            &names,
            self.training.clone(),
            &self.settings,
            payload,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parts_and_sides() {
        assert_eq!(part8_of(0), 0);
        assert_eq!(part8_of(1), 1);
        assert_eq!(part8_of(6), 4); // hand_l
        assert_eq!(part8_of(7), 4); // hand_r
        assert_eq!(part8_of(13), 7); // foot_r
        assert_eq!(part8_of(-1), -1);
        assert_eq!(side_of(6), Some(true));
        assert_eq!(side_of(7), Some(false));
        assert_eq!(side_of(1), None);
        assert_eq!(base_name("fingertip_l"), "fingertip");
        assert_eq!(base_name("head_top"), "head_top");
    }

    #[test]
    fn settings_parse_and_reject() {
        let mut o = TrainOptions::default();
        o.settings
            .insert("scales".into(), serde_json::json!("100+50+1"));
        o.settings
            .insert("descriptor".into(), serde_json::json!("hks"));
        o.settings.insert("k".into(), serde_json::json!(3));
        let s = HeatKpSettings::from_options(&o).unwrap();
        assert_eq!(s.scales, vec![100, 50, 1]);
        assert_eq!(s.descriptor, Descriptor::Hks);
        assert_eq!(s.metric(), Metric::ChiSquare);
        assert_eq!(s.k, 3);
        o.settings
            .insert("scales".into(), serde_json::json!("0+200"));
        assert!(HeatKpSettings::from_options(&o).is_err());
        let mut o = TrainOptions::default();
        o.settings.insert("colour".into(), serde_json::json!(1));
        assert!(HeatKpSettings::from_options(&o).is_err());
    }

    fn toy_points(parts14: Vec<i32>, lateral: Vec<f64>, dhks: Vec<Vec<f32>>) -> BodyPoints {
        let n = parts14.len();
        BodyPoints {
            points: (0..n)
                .map(|i| SalientPoint {
                    vertex: i as u32,
                    scales: vec![1],
                })
                .collect(),
            hks: dhks
                .iter()
                .map(|r| {
                    let mut h = r.clone();
                    h.push(0.0);
                    h
                })
                .collect(),
            dhks,
            parts14,
            lateral,
            diameter: 1.0,
            per_scale: vec![],
            heights: vec![],
            snaps: vec![],
        }
    }

    /// A model with classes none / fingertip / head_top over 2-dimensional toy descriptors.
    fn toy_model(gate: bool) -> HeatKp {
        let mut ex = Examples::new(2);
        ex.push(&[1.0, 0.0], 1);
        ex.push(&[0.99, 0.01], 1);
        ex.push(&[0.0, 1.0], 2);
        ex.push(&[0.01, 0.99], 2);
        ex.push(&[0.7, 0.7], 0);
        ex.push(&[0.71, 0.69], 0);
        let mut allowed = vec![[true; 8], [false; 8], [false; 8]];
        allowed[1][4] = true; // fingertips on hands
        allowed[2][0] = true; // head top on the head
        let settings = HeatKpSettings {
            classifier: Classifier::Knn,
            k: 1,
            part_gate: gate,
            ..Default::default()
        };
        let protos = ex.clone();
        HeatKp {
            dissimilarity: Dissimilarity::fit(&ex, protos, 3, Metric::Angular, 0.01).unwrap(),
            knn: Knn {
                k: 1,
                classes: 3,
                examples: ex,
            },
            settings,
            classes: vec![NONE.into(), "fingertip".into(), "head_top".into()],
            allowed_parts: allowed,
            thresholds: Vec::new(),
            training: TrainingSummary::default(),
        }
    }

    #[test]
    fn pairs_are_split_by_side_and_the_gate_holds() {
        let m = toy_model(true);
        // Two fingertip-like points on the left and right hands, one on the head, one
        // fingertip-like point on the torso (gated out) and one head-like point on a hand.
        let pts = toy_points(
            vec![6, 7, 0, 1, 6],
            vec![0.5, -0.5, 0.0, 0.1, 0.5],
            vec![
                vec![1.0, 0.0],
                vec![0.99, 0.02],
                vec![0.0, 1.0],
                vec![1.0, 0.01],
                vec![0.02, 1.0],
            ],
        );
        let named = m.name_points(&pts);
        let get = |n: &str| named.iter().find(|x| x.0 == n).map(|x| x.1);
        assert_eq!(get("fingertip_l"), Some(0));
        assert_eq!(get("fingertip_r"), Some(1));
        assert_eq!(get("head_top"), Some(2));
        assert_eq!(named.len(), 3, "{named:?}");
        // Without the gate the torso point competes for a fingertip and the hand point for
        // the head top.
        let m = toy_model(false);
        let named = m.name_points(&pts);
        assert!(named.len() >= 3);
        let head = named.iter().find(|x| x.0 == "head_top").unwrap();
        assert!(head.1 == 2 || head.1 == 4);
    }

    #[test]
    fn one_side_is_never_given_twice() {
        let m = toy_model(true);
        // Both fingertip points on the left hand: only fingertip_l is returned.
        let pts = toy_points(
            vec![6, 6],
            vec![0.5, 0.4],
            vec![vec![1.0, 0.0], vec![0.99, 0.01]],
        );
        let named = m.name_points(&pts);
        assert_eq!(named.len(), 1);
        assert_eq!(named[0].0, "fingertip_l");
    }
}
