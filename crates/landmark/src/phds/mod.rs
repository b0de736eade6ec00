//! `phds`: the landmarker of paper 000 (Luo et al., "Automatic location and semantic labeling
//! of landmarks on 3D human body models").
//!
//! Pipeline (paper §3): the input is repaired and resampled to a 2048-vertex working mesh; its
//! 14 body segments (left and right told apart) give a body frame and the part heat diffusion
//! signature (PHDS, Eq. 1–3); with the other descriptors of Table 1 they form one feature
//! vector per vertex. One AdaBoost.R2 regressor per landmark (Drucker 1997) predicts the
//! truncated geodesic Gaussian field of Eq. 4 on the vertices of the segments where that
//! landmark can be; the landmark is the vertex of maximal prediction, refined to a surface
//! point (the prediction-weighted centroid of its one-ring) and mapped back onto the input
//! surface.
//!
//! * [`part_heat_diffusion`] – PHDS ([`PhdsSolver`]).
//! * [`label_field`] – Eq. 4 ([`label_field::label_field`]).
//! * [`features`] – the feature vector ([`FeatureSettings`], [`vertex_features`]).
//! * [`rules`] – after placement, symmetric pairs are decided together in the body frame
//!   (issue 14 item 4) and landmarks with a catalog `refinement` are moved to the point their
//!   definition names (item 3; `reports/real/refinement.md`).
//! * [`Phds`] – the trained landmarker: [`Phds::fit`], [`Landmarker::predict`],
//!   [`Phds::predict_with_parts`].

// `!(x > 0.0)` is used on purpose: unlike `x <= 0.0` it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod features;
pub mod label_field;
pub mod part_frame;
pub mod part_heat_diffusion;
pub mod placement;
mod prepare;
pub mod rules;
mod settings;
pub mod shape_diameter;
pub mod working_mesh;

pub use features::{vertex_features, vertex_features_with, Block, FeatureSettings, VertexFeatures};
pub use label_field::LabelOptions;
pub use part_heat_diffusion::{HeatWeight, PhdsOptions, PhdsSolver};
pub use prepare::{parts14_of, transfer_labels, PreparedSample};
pub use settings::{PartSource, PhdsSettings};

use crate::boost::{AdaBoostOptions, AdaBoostR2, BinnedDataset, DenseMatrix};
use crate::model::{decode_payload, encode_payload};
use crate::{
    Detection, Error, Landmarker, ModelFile, Prediction, Result, StageTime, TrainOptions,
    TrainingSummary,
};
use bodymark_data::catalog;
use bodymark_data::dataset::Dataset;
use bodymark_mesh::{DVec3, Mesh};
use rand::seq::index::sample as sample_indices;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::time::Instant;
use working_mesh::{BackMap, WorkingMesh};

/// The method name.
pub const METHOD: &str = "phds";
/// Version of the payload this build writes and reads.
pub const METHOD_VERSION: u32 = 1;

/// The registry entry of `phds`.
pub const PHDS: crate::Method = crate::Method {
    name: METHOD,
    summary: "paper 000: PHDS + spectral/curvature/SDF descriptors, AdaBoost.R2 per landmark \
              on the 14 body segments (the default)",
    train: Some(train),
    load,
    builtin: Some(builtin),
};

/// The default model embedded in the binary (`crates/landmark/models/README.md` has the
/// command that made it).
pub static DEFAULT_MODEL: &[u8] = include_bytes!("../../models/phds-default.bmmodel");

/// The embedded default model (the registry's `builtin`), decoded once per process.
///
/// # Errors
/// [`Error::Model`] if the embedded bytes do not decode (a build problem).
pub fn builtin() -> Result<Box<dyn Landmarker>> {
    builtin_phds().map(|p| Box::new(p) as Box<dyn Landmarker>)
}

/// The embedded default model as the concrete [`Phds`] (for
/// [`Phds::predict_with_segmentation`]), decoded once per process.
///
/// # Errors
/// [`Error::Model`] if the embedded bytes do not decode (a build problem).
pub fn builtin_phds() -> Result<Phds> {
    static CACHE: std::sync::OnceLock<std::result::Result<Phds, String>> =
        std::sync::OnceLock::new();
    crate::model::embedded(&CACHE, DEFAULT_MODEL, "phds", Phds::from_model)
}

/// The regressor of one landmark.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LandmarkRegressor {
    /// Catalog name.
    pub name: String,
    /// The `parts14` segments whose vertices are candidates.
    pub parts: Vec<u8>,
    /// The AdaBoost.R2 ensemble.
    pub booster: AdaBoostR2,
}

#[derive(Serialize, Deserialize)]
struct Payload {
    settings: PhdsSettings,
    training: TrainingSummary,
    regressors: Vec<LandmarkRegressor>,
}

/// A trained `phds` landmarker.
#[derive(Debug, Clone, PartialEq)]
pub struct Phds {
    /// The settings it was trained with.
    pub settings: PhdsSettings,
    /// What it was trained on.
    pub training: TrainingSummary,
    /// One regressor per landmark, in catalog order.
    pub regressors: Vec<LandmarkRegressor>,
}

/// Train `phds` on a dataset (the registry's `train`). `--set` keys: see [`PhdsSettings`].
///
/// # Errors
/// As [`Phds::fit`].
pub fn train(ds: &Dataset, opts: &TrainOptions) -> Result<Box<dyn Landmarker>> {
    let settings = PhdsSettings::from_overrides(&opts.settings)?;
    Ok(Box::new(Phds::fit(
        ds,
        &opts.landmarks,
        &settings,
        opts.seed,
        opts.progress,
    )?))
}

/// Load a `phds` model file (the registry's `load`).
///
/// # Errors
/// As [`Phds::from_model`].
pub fn load(model: &ModelFile) -> Result<Box<dyn Landmarker>> {
    Ok(Box::new(Phds::from_model(model)?))
}

pub(crate) fn progress_bar(show: bool, len: usize, what: &str) -> indicatif::ProgressBar {
    if !show {
        return indicatif::ProgressBar::hidden();
    }
    let pb = indicatif::ProgressBar::new(len as u64);
    pb.set_style(
        indicatif::ProgressStyle::with_template(
            "{msg:>12} [{bar:40}] {pos}/{len} {elapsed_precise}",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    pb.set_message(what.to_string());
    pb
}

/// A per-landmark, per-sample seed (SplitMix64 finaliser).
fn mix(seed: u64, a: u64, b: u64) -> u64 {
    let mut z = seed
        .wrapping_add(a.wrapping_mul(0x9E37_79B9_7F4A_7C15))
        .wrapping_add(b.wrapping_mul(0xD1B5_4A32_D192_ED03));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl Phds {
    /// Train on every sample of `ds` that has ground-truth landmarks (and, with
    /// [`PartSource::Truth`], parts): features per body in parallel, then one AdaBoost.R2 per
    /// landmark in parallel. Deterministic for a seed whatever the thread count.
    ///
    /// # Errors
    /// [`Error::Training`] when no sample is usable or a landmark never occurs; reading and
    /// feature errors naming the sample.
    pub fn fit(
        ds: &Dataset,
        landmarks: &[&'static str],
        settings: &PhdsSettings,
        seed: u64,
        progress: bool,
    ) -> Result<Phds> {
        use rayon::prelude::*;
        let start = Instant::now();
        if landmarks.is_empty() {
            return Err(Error::Training("no landmarks to learn".into()));
        }
        let need_parts = settings.train_parts == PartSource::Truth;
        let usable: Vec<usize> = (0..ds.samples.len())
            .filter(|&i| {
                ds.samples[i].landmarks_path.is_some()
                    && (!need_parts || ds.samples[i].parts_path.is_some())
            })
            .collect();
        if usable.is_empty() {
            return Err(Error::Training(if need_parts {
                format!(
                    "{}: no sample has both ground-truth landmarks (.landmarks.json) and parts \
                     (.parts.json); make training data with `bodymark synth`, or pass \
                     --set train_parts=predicted to train on the segmenter's parts",
                    ds.root.display()
                )
            } else {
                format!(
                    "{}: no sample has ground-truth landmarks (.landmarks.json)",
                    ds.root.display()
                )
            }));
        }
        let pb = progress_bar(progress, usable.len(), "descriptors");
        let results: Vec<(usize, Result<PreparedSample>)> = usable
            .par_iter()
            .map(|&i| {
                let s = &ds.samples[i];
                let r = PreparedSample::from_sample(s, landmarks, settings)
                    .map_err(|e| Error::Training(format!("{}: {e}", s.mesh_path.display())));
                pb.inc(1);
                (i, r)
            })
            .collect();
        pb.finish_and_clear();
        // A body that cannot be processed is left out (and named), unless all fail.
        let mut prepared = Vec::with_capacity(results.len());
        let mut used = Vec::with_capacity(results.len());
        let mut first_error = None;
        let mut failed = 0usize;
        for (i, r) in results {
            match r {
                Ok(p) => {
                    prepared.push(p);
                    used.push(i);
                }
                Err(e) => {
                    log::warn!("phds: skipping a training body: {e}");
                    failed += 1;
                    first_error.get_or_insert(e);
                }
            }
        }
        if prepared.is_empty() {
            return Err(first_error.unwrap_or_else(|| Error::Training("no usable body".into())));
        }
        if failed * 10 > usable.len() {
            return Err(Error::Training(format!(
                "{failed} of {} training bodies could not be processed; the first: {}",
                usable.len(),
                first_error.map(|e| e.to_string()).unwrap_or_default()
            )));
        }
        let usable = used;
        log::info!(
            "phds: descriptors of {} bodies in {:.1} s",
            prepared.len(),
            start.elapsed().as_secs_f64()
        );

        // One feature matrix for every body, binned once.
        let dims = settings.features.dims();
        let offsets: Vec<usize> = prepared
            .iter()
            .scan(0usize, |acc, p| {
                let o = *acc;
                *acc += p.features.matrix.rows();
                Some(o)
            })
            .collect();
        let total_rows: usize = prepared.iter().map(|p| p.features.matrix.rows()).sum();
        let mut all = Vec::with_capacity(total_rows * dims);
        for p in &prepared {
            all.extend_from_slice(p.features.matrix.as_slice());
        }
        let all = DenseMatrix::new(all, total_rows, dims)?;
        let binned = BinnedDataset::new(&all, settings.boost.max_bins, 200_000);
        drop(all);

        let pb = progress_bar(progress, landmarks.len(), "regressors");
        let regressors: Vec<LandmarkRegressor> = landmarks
            .par_iter()
            .enumerate()
            .map(|(li, &name)| {
                let r = Self::fit_landmark(li, name, &prepared, &offsets, &binned, settings, seed);
                pb.inc(1);
                r
            })
            .collect::<Result<_>>()?;
        pb.finish_and_clear();

        let subjects: std::collections::BTreeSet<&str> = usable
            .iter()
            .map(|&i| ds.samples[i].subject.as_str())
            .collect();
        let training = TrainingSummary {
            dataset: ds.name(),
            samples: prepared.len(),
            subjects: subjects.len(),
            seed,
            seconds: start.elapsed().as_secs_f64(),
        };
        log::info!("phds: trained in {:.1} s", training.seconds);
        Ok(Phds {
            settings: settings.clone(),
            training,
            regressors,
        })
    }

    fn fit_landmark(
        li: usize,
        name: &'static str,
        prepared: &[PreparedSample],
        offsets: &[usize],
        binned: &BinnedDataset,
        settings: &PhdsSettings,
        seed: u64,
    ) -> Result<LandmarkRegressor> {
        // Candidate segments: those holding a share of the label mass.
        let mut mass = [0.0f64; 14];
        for p in prepared {
            if let Some(y) = &p.labels[li] {
                for (v, &g) in y.iter().enumerate() {
                    if g > 0.0 && (0..14).contains(&p.parts[v]) {
                        mass[p.parts[v] as usize] += g as f64;
                    }
                }
            }
        }
        let total: f64 = mass.iter().sum();
        if !(total > 0.0) {
            return Err(Error::Training(format!(
                "landmark '{name}' has no labelled vertex on any training body (is it in the \
                 ground truth?)"
            )));
        }
        let best = (0..14)
            .max_by(|&a, &b| mass[a].total_cmp(&mass[b]))
            .unwrap_or(0);
        let parts: Vec<u8> = (0..14)
            .filter(|&k| k == best || mass[k] >= settings.candidate_share * total)
            .map(|k| k as u8)
            .collect();
        let mut allowed = [false; 14];
        parts.iter().for_each(|&k| allowed[k as usize] = true);

        let mut rows = Vec::new();
        let mut y = Vec::new();
        for (si, p) in prepared.iter().enumerate() {
            let Some(lab) = &p.labels[li] else { continue };
            let mut negatives = Vec::new();
            for (v, &g) in lab.iter().enumerate() {
                let part = p.parts[v];
                if !(0..14).contains(&part) || !allowed[part as usize] {
                    continue;
                }
                if g > 0.0 {
                    rows.push((offsets[si] + v) as u32);
                    y.push(g);
                } else {
                    negatives.push((offsets[si] + v) as u32);
                }
            }
            let k = settings.negatives_per_sample.min(negatives.len());
            let mut rng = ChaCha8Rng::seed_from_u64(mix(seed, li as u64, si as u64));
            let mut pick = sample_indices(&mut rng, negatives.len(), k).into_vec();
            pick.sort_unstable();
            for j in pick {
                rows.push(negatives[j]);
                y.push(0.0);
            }
        }
        let opts = AdaBoostOptions {
            seed: mix(seed, li as u64, u64::MAX),
            ..settings.boost.clone()
        };
        let booster = AdaBoostR2::fit_rows(binned, &rows, &y, None, &opts)?;
        Ok(LandmarkRegressor {
            name: name.to_string(),
            parts,
            booster,
        })
    }

    /// The settings the model was trained with.
    pub fn settings(&self) -> &PhdsSettings {
        &self.settings
    }

    /// Decode a model file.
    ///
    /// # Errors
    /// [`Error::Model`] for another method, a newer version, a corrupt payload or unknown
    /// landmark names.
    pub fn from_model(model: &ModelFile) -> Result<Phds> {
        model.expect_method(METHOD, METHOD_VERSION)?;
        let p: Payload = decode_payload(&model.payload)?;
        for r in &p.regressors {
            if catalog::landmark(&r.name).is_none() {
                return Err(Error::Model {
                    path: "<model>".into(),
                    message: format!("unknown landmark '{}' in the model", r.name),
                });
            }
        }
        Ok(Phds {
            settings: p.settings,
            training: p.training,
            regressors: p.regressors,
        })
    }

    /// Per-descriptor importance of each landmark's regressor: the share of the weighted split
    /// gains that fall on each block (paper 000, Fig. 10). Rows follow [`Phds::regressors`].
    pub fn block_importance(&self) -> Vec<(String, Vec<(Block, f64)>)> {
        let cols = self.settings.features.column_blocks();
        self.regressors
            .iter()
            .map(|r| {
                let total: f64 = r.booster.feature_gains.iter().sum();
                let per: Vec<(Block, f64)> = self
                    .settings
                    .features
                    .blocks
                    .iter()
                    .map(|&b| {
                        let g: f64 = r
                            .booster
                            .feature_gains
                            .iter()
                            .zip(&cols)
                            .filter(|(_, &c)| c == b)
                            .map(|(g, _)| *g)
                            .sum();
                        (b, if total > 0.0 { g / total } else { 0.0 })
                    })
                    .collect();
                (r.name.clone(), per)
            })
            .collect()
    }

    /// Find the landmarks on `input` given the `parts14` label of each input vertex (from a
    /// segmenter, or the ground truth for oracle experiments).
    ///
    /// # Errors
    /// [`Error::Input`] for empty or tiny meshes, or segments from which no body frame can be
    /// made.
    pub fn predict_with_parts(&self, input: &Mesh, parts_input: &[i32]) -> Result<Prediction> {
        self.predict_with_parts_in(input, parts_input, None)
    }

    /// [`Phds::predict_with_parts`] in a known body frame (`None`: the frame of the segments).
    fn predict_with_parts_in(
        &self,
        input: &Mesh,
        parts_input: &[i32],
        axes: Option<rules::Axes>,
    ) -> Result<Prediction> {
        let mut timings = Vec::new();
        let mut t = Instant::now();
        let mut lap = |stage: &str, timings: &mut Vec<StageTime>| {
            timings.push(StageTime {
                stage: stage.to_string(),
                seconds: t.elapsed().as_secs_f64(),
            });
            t = Instant::now();
        };
        if parts_input.len() != input.vertex_count() {
            return Err(Error::Input(format!(
                "{} part labels for a mesh of {} vertices",
                parts_input.len(),
                input.vertex_count()
            )));
        }
        let working = WorkingMesh::new(input, self.settings.working_vertices)?;
        lap("resample", &mut timings);
        let parts = transfer_labels(input, parts_input, &working.mesh);
        lap("segment", &mut timings);
        let mut pred = self.predict_working(input, &working, &parts, None, axes, &mut timings)?;
        pred.timings = timings;
        Ok(pred)
    }

    /// Find the landmarks on `input` from a segmentation of it (`segment_s`: the seconds the
    /// segmentation took, reported as the `segment` stage).
    ///
    /// Each landmark's confidence is multiplied by the segmentation confidence, and those of
    /// sided landmarks (`_l`/`_r`) also by the body-frame confidence (left/right comes from
    /// the frame); the segmenter's warnings are passed on. A shape that the segmenter says is
    /// not a body has every confidence capped at 0.1.
    ///
    /// # Errors
    /// As [`Phds::predict_with_parts`].
    pub fn predict_segmented(
        &self,
        input: &Mesh,
        seg: &bodymark_segment::Segmentation,
        segment_s: f64,
    ) -> Result<Prediction> {
        let pred = self.predict_with_parts_in(input, &seg.parts14, Some(axes_of(&seg.frame)));
        self.fold_segmentation(pred, seg, segment_s)
    }

    /// Fold the segmenter's confidences and warnings into a prediction (see
    /// [`Phds::predict_segmented`]).
    fn fold_segmentation(
        &self,
        pred: Result<Prediction>,
        seg: &bodymark_segment::Segmentation,
        segment_s: f64,
    ) -> Result<Prediction> {
        fold_segmentation(pred, seg, segment_s)
    }
}

/// Fold the segmenter's confidences and warnings into a prediction: every confidence times
/// the segmentation confidence, sided ones also times the frame confidence, capped at 0.1 on
/// a shape the segmenter says is not a body; the segmenter's warnings first; `segment_s` added
/// to the `segment` stage.
///
/// # Errors
/// `pred`'s error, with the segmenter's warnings when it says the shape is not a body.
pub(crate) fn fold_segmentation(
    pred: Result<Prediction>,
    seg: &bodymark_segment::Segmentation,
    segment_s: f64,
) -> Result<Prediction> {
    let not_body = seg
        .warnings
        .iter()
        .any(|w| matches!(w, bodymark_segment::Warning::NotABody { .. }));
    let mut pred = match pred {
        Ok(p) => p,
        Err(Error::Input(m)) if not_body => {
            return Err(Error::Input(format!(
                "{m}; the segmenter says: {}",
                seg.warnings
                    .iter()
                    .map(|w| w.to_string())
                    .collect::<Vec<_>>()
                    .join("; ")
            )))
        }
        Err(e) => return Err(e),
    };
    let cs = seg.confidence.segmentation.clamp(0.0, 1.0);
    let cf = seg.confidence.frame.clamp(0.0, 1.0);
    for d in &mut pred.landmarks {
        let sided = d.name.ends_with("_l") || d.name.ends_with("_r");
        d.confidence *= if sided { cs * cf } else { cs };
        if not_body {
            d.confidence = d.confidence.min(0.1);
        }
    }
    let mut warnings: Vec<String> = seg.warnings.iter().map(|w| w.to_string()).collect();
    if not_body {
        warnings.push(
            "landmarks on a shape that does not look like a body are meaningless; every \
                 confidence was capped at 0.1"
                .into(),
        );
    }
    // The low-confidence summary is recomputed after the segmenter's factors.
    pred.warnings.retain(|w| !is_low_confidence_summary(w));
    pred.warnings
        .extend(low_confidence_summary(&pred.landmarks));
    warnings.append(&mut pred.warnings);
    pred.warnings = warnings;
    for st in &mut pred.timings {
        if st.stage == "segment" {
            st.seconds += segment_s;
        }
    }
    Ok(pred)
}

impl Phds {
    /// The shared second half of prediction: descriptors, regression and placement on a
    /// working mesh whose vertices carry `parts`.
    fn predict_working(
        &self,
        input: &Mesh,
        working: &WorkingMesh,
        parts: &[i32],
        eigenpairs: Option<bodymark_spectral::eigen::EigenPairs>,
        axes: Option<rules::Axes>,
        timings: &mut Vec<StageTime>,
    ) -> Result<Prediction> {
        let mut t = Instant::now();
        let mut lap = |stage: &str, timings: &mut Vec<StageTime>| {
            timings.push(StageTime {
                stage: stage.to_string(),
                seconds: t.elapsed().as_secs_f64(),
            });
            t = Instant::now();
        };
        let mesh = &working.mesh;
        let n = mesh.vertex_count();
        let mut warnings: Vec<String> = working.outlier_warning().into_iter().collect();
        if working.dropped_area_fraction > 0.02 {
            warnings.push(format!(
                "{:.1}% of the surface was in small disconnected pieces and was ignored",
                100.0 * working.dropped_area_fraction
            ));
        }
        let features = vertex_features_with(mesh, parts, &self.settings.features, eigenpairs)?;
        lap("descriptors", timings);

        let scores: Vec<Vec<(u32, f32)>> = {
            use rayon::prelude::*;
            self.regressors
                .par_iter()
                .map(|r| {
                    let mut allowed = [false; 14];
                    r.parts.iter().for_each(|&k| allowed[k as usize] = true);
                    if let Some(own) = rules::definition_parts(&r.name) {
                        let mut narrowed = [false; 14];
                        own.iter()
                            .for_each(|&k| narrowed[k as usize] = allowed[k as usize]);
                        if narrowed.iter().any(|&a| a) {
                            allowed = narrowed;
                        }
                    }
                    let mut preds = Vec::new();
                    let mut scratch = Vec::new();
                    (0..n)
                        .filter(|&v| (0..14).contains(&parts[v]) && allowed[parts[v] as usize])
                        .map(|v| {
                            let p = r.booster.predict_row_with(
                                features.matrix.row(v),
                                &mut preds,
                                &mut scratch,
                            );
                            (v as u32, p as f32)
                        })
                        .collect()
                })
                .collect()
        };
        lap("regress", timings);

        let neighbours = bodymark_mesh::topology::vertex_neighbours(&mesh.faces, n);
        let diameter = approximate_diameter(mesh);
        let back = BackMap::new(input);
        let far = 3.0 * self.settings.labels.tau * diameter;
        let place_mode = PlaceMode::from_env();
        let areas = bodymark_spectral::mass::lumped_mass(mesh);
        let edge = mesh.mean_edge_length();
        let faces_of = bodymark_mesh::topology::vertex_faces(&mesh.faces, n);
        // One landmark placed on a field: (surface point, its vertex-side anchor, peak).
        let place_on = |cand: &[(u32, f32)]| -> Option<(DVec3, DVec3, f64)> {
            match place_mode {
                PlaceMode::Mode {
                    radius_edges,
                    floor,
                } => {
                    let p = placement::place(
                        &mesh.positions,
                        &areas,
                        cand,
                        &placement::PlacementOptions {
                            radius: radius_edges * edge,
                            floor,
                            seed_floor: 0.9,
                            iterations: 30,
                        },
                    )?;
                    let on = placement::project_locally(mesh, &faces_of, &p.support, p.position)
                        .map(|sp| mesh.point_at(&sp))
                        .unwrap_or(p.position);
                    Some((on, on, p.peak.max(0.0)))
                }
                PlaceMode::ArgMax => {
                    let &(best, pmax) = cand
                        .iter()
                        .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)))?;
                    let pm = pmax.max(0.0) as f64;
                    // One-ring refinement (a wider radius was tried: better median, but a
                    // centroid between two limbs can project onto the wrong one).
                    let x = refine(mesh, &neighbours, cand, best, pm, 0.0, 0.5);
                    Some((x, mesh.positions[best as usize], pm))
                }
            }
        };
        let mut missing_parts = Vec::new();
        // (regressor index, name, position, anchor, peak, confidence factor)
        let mut placed: Vec<(usize, &'static str, DVec3, DVec3, f64, f64)> = Vec::new();
        for (ri, (r, cand)) in self.regressors.iter().zip(&scores).enumerate() {
            let name = catalog::landmark(&r.name)
                .map(|d| d.name)
                .unwrap_or("unknown");
            match place_on(cand) {
                Some((x, xb, pm)) => placed.push((ri, name, x, xb, pm, 1.0)),
                None => missing_parts.push(name),
            }
        }
        // Left/right: each symmetric pair decided together in the body frame (issue 14 item 4).
        let axes = axes.unwrap_or_else(|| {
            part_frame::frame_from_parts(mesh, parts, &areas)
                .map(|f| rules::Axes {
                    up: f.up,
                    front: f.front,
                    left: f.left,
                })
                .unwrap_or(rules::Axes {
                    up: DVec3::Z,
                    front: DVec3::NEG_Y,
                    left: DVec3::X,
                })
        });
        let mut ctx = rules::Context::new(input, mesh, parts, &neighbours, axes, diameter);
        // The head's mid-sagittal plane through the predicted face (it follows a turned head).
        let face: Vec<DVec3> = placed
            .iter()
            .filter(|p| matches!(p.1, "nose_tip" | "mouth" | "chin"))
            .map(|p| p.2)
            .collect();
        if !face.is_empty() {
            ctx.set_head_centre(Some(
                face.iter().fold(DVec3::ZERO, |a, &b| a + b) / face.len() as f64,
            ));
        }
        // The body's plane through the predicted mid-line torso landmarks.
        let midline: Vec<DVec3> = placed
            .iter()
            .filter(|p| matches!(p.1, "neck_front" | "neck_back" | "navel" | "crotch"))
            .map(|p| p.2)
            .collect();
        if !midline.is_empty() && torso_plane_from_env() {
            ctx.set_torso_centre(Some(
                midline.iter().fold(DVec3::ZERO, |a, &b| a + b) / midline.len() as f64,
            ));
        }
        if sides_from_env() {
            let index: std::collections::HashMap<&str, usize> =
                placed.iter().enumerate().map(|(i, p)| (p.1, i)).collect();
            for (i, p) in placed.clone().iter().enumerate() {
                let Some(mirror) = catalog::mirror_name(p.1) else {
                    continue;
                };
                if !p.1.ends_with("_l") {
                    continue;
                }
                let Some(&j) = index.get(mirror) else {
                    continue;
                };
                // Decided again after each fix (a re-placed one may leave its mirror the one
                // that is undecided), at most three times; the least sure decision counts.
                let mut conf = 1.0f64;
                let decider = rules::decider_of(p.1);
                for _round in 0..3 {
                    let (Some(vl), Some(vr)) = (
                        rules::side_vote(&ctx, placed[i].2, decider),
                        rules::side_vote(&ctx, placed[j].2, decider),
                    ) else {
                        break;
                    };
                    let (fix, c) = rules::decide_pair(vl, vr, 0.03 * diameter);
                    conf = conf.min(c);
                    match fix {
                        rules::PairFix::Keep => break,
                        rules::PairFix::Swap => {
                            let (a, b) = (placed[i], placed[j]);
                            placed[i] = (a.0, a.1, b.2, b.3, b.4, a.5);
                            placed[j] = (b.0, b.1, a.2, a.3, a.4, b.5);
                        }
                        rules::PairFix::Replace { left, margin } => {
                            let k = if left { i } else { j };
                            let want = if left { 1.0 } else { -1.0 };
                            let ri = placed[k].0;
                            let own: Vec<(u32, f32)> = scores[ri]
                                .iter()
                                .copied()
                                .filter(|&(v, _)| {
                                    rules::vertex_on_side(&ctx, v as usize, want, margin, decider)
                                })
                                .collect();
                            match place_on(&own) {
                                Some((x, xb, pm)) => {
                                    placed[k].2 = x;
                                    placed[k].3 = xb;
                                    placed[k].4 = pm;
                                }
                                None => break,
                            }
                        }
                    }
                }
                let c = conf;
                placed[i].5 *= c;
                placed[j].5 *= c;
            }
        }
        lap("place", timings);
        let selection = rules::Selection::from_env();
        let mut landmarks = Vec::new();
        for &(ri, name, x, xb, pm, side_conf) in &placed {
            let cand = &scores[ri];
            // Runner-up far from the landmark.
            let pfar = cand
                .iter()
                .filter(|(v, _)| (mesh.positions[*v as usize] - xb).length() > far)
                .map(|c| c.1)
                .fold(0.0f32, f32::max);
            let margin = if pm > 0.0 {
                (1.0 - pfar.max(0.0) as f64 / pm).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let confidence = (pm.min(1.0) * margin * side_conf).clamp(0.0, 1.0);
            let x = if selection.includes(name) {
                ctx.refine(name, x).unwrap_or(x)
            } else {
                x
            };
            let Some(point) = back.project(x) else {
                continue;
            };
            let position = input.point_at(&point);
            landmarks.push(Detection {
                name,
                point,
                position,
                vertex: input.nearest_corner(&point),
                confidence,
                off_surface: (position - x).length(),
            });
        }
        if !missing_parts.is_empty() {
            warnings.push(format!(
                "no vertex in the segments of {} (segment missing?)",
                missing_parts.join(", ")
            ));
        }
        warnings.extend(low_confidence_summary(&landmarks));
        lap("refine", timings);
        Ok(Prediction {
            landmarks,
            warnings,
            timings: Vec::new(),
        })
    }
}

/// The segmenter's body frame as the refinement rules' axes.
pub(crate) fn axes_of(f: &bodymark_segment::BodyFrame) -> rules::Axes {
    rules::Axes {
        up: f.up,
        front: f.front,
        left: f.left,
    }
}

/// Whether symmetric pairs are decided together (`BODYMARK_PHDS_SIDES=off` turns it off, for
/// experiments).
fn sides_from_env() -> bool {
    !matches!(std::env::var("BODYMARK_PHDS_SIDES").as_deref(), Ok("off"))
}

/// Whether the body's mid-sagittal plane passes through the predicted mid-line torso
/// landmarks (the default) or the torso's centroid (`BODYMARK_PHDS_TORSO_PLANE=centroid`).
fn torso_plane_from_env() -> bool {
    !matches!(
        std::env::var("BODYMARK_PHDS_TORSO_PLANE").as_deref(),
        Ok("centroid")
    )
}

/// How a landmark is placed on its regressor's field.
#[derive(Debug, Clone, Copy, PartialEq)]
enum PlaceMode {
    /// The heaviest mode refined by mean shift ([`placement::place`]), kernel radius in mean
    /// working-mesh edges.
    Mode {
        /// Kernel radius in mean edge lengths of the working mesh.
        radius_edges: f64,
        /// Score floor as a fraction of the peak.
        floor: f64,
    },
    /// The arg-max vertex and its one-ring centroid (the placement before 2026-12).
    ArgMax,
}

impl PlaceMode {
    /// The default, or `BODYMARK_PHDS_PLACEMENT` (`argmax`, or `mode:RADIUS_EDGES:FLOOR`) for
    /// experiments.
    fn from_env() -> PlaceMode {
        // Chosen on 40 held-out synthetic bodies (seed 31; not the seed-17 test set):
        // radius 1/1.5/2/2.5/3/4 edges gave mean geodesic error 14.8/11.9/11.3/11.1/11.0/11.1
        // mm and PCK@0.01 0.790/0.888/0.897/0.899/0.901/0.902 (arg-max: 11.3 mm, 0.884).
        let default = PlaceMode::Mode {
            radius_edges: 3.0,
            floor: 0.5,
        };
        let Ok(v) = std::env::var("BODYMARK_PHDS_PLACEMENT") else {
            return default;
        };
        let parts: Vec<&str> = v.split(':').collect();
        match parts.as_slice() {
            ["argmax"] => PlaceMode::ArgMax,
            ["mode", r, f] => match (r.parse(), f.parse()) {
                (Ok(radius_edges), Ok(floor)) => PlaceMode::Mode {
                    radius_edges,
                    floor,
                },
                _ => default,
            },
            _ => default,
        }
    }
}

/// The refined landmark position: the centroid of the maximum and its candidate neighbours
/// weighted by `p - floor·p_max` (those above the floor), over the one-ring when `radius` is 0,
/// else over every candidate within `radius` of the maximum.
fn refine(
    mesh: &Mesh,
    neighbours: &[Vec<u32>],
    cand: &[(u32, f32)],
    best: u32,
    pm: f64,
    radius: f64,
    floor: f64,
) -> bodymark_mesh::DVec3 {
    let xb = mesh.positions[best as usize];
    let mut acc = xb * pm.max(1e-12);
    let mut wsum = pm.max(1e-12);
    let mut add = |u: u32, p: f32| {
        let w = (p as f64 - floor * pm).max(0.0);
        acc += mesh.positions[u as usize] * w;
        wsum += w;
    };
    if radius > 0.0 {
        for &(u, p) in cand {
            if u != best && (mesh.positions[u as usize] - xb).length() <= radius {
                add(u, p);
            }
        }
    } else {
        for &u in &neighbours[best as usize] {
            if let Some(c) = cand.iter().find(|c| c.0 == u) {
                add(u, c.1);
            }
        }
    }
    acc / wsum
}

/// Run the segmenter on a mesh, with its errors as this crate's.
///
/// # Errors
/// [`Error::Input`] for meshes the segmenter rejects (no faces, no area, tiny).
pub fn segment_mesh(
    segmenter: &bodymark_segment::Segmenter,
    mesh: &Mesh,
) -> Result<bodymark_segment::Segmentation> {
    if mesh.is_empty() || mesh.vertex_count() == 0 {
        return Err(Error::Input(
            "the mesh is empty (no faces); bodymark needs a triangle mesh of a body".into(),
        ));
    }
    segmenter.segment(mesh).map_err(segment_error)
}

/// The segmenter's errors as this crate's.
pub(crate) fn segment_error(e: bodymark_segment::Error) -> Error {
    match e {
        bodymark_segment::Error::BadMesh(m) => Error::Input(format!("segmentation: {m}")),
        bodymark_segment::Error::Mesh(m) => Error::Input(format!("segmentation: {m}")),
        other => Error::Other(format!("segmentation failed: {other}")),
    }
}

/// Landmarks that the detector finds better on a scan with holes as it is than on the same
/// scan with its holes capped ([`Phds::predict_open_and_capped`]). Chosen by symmetric pair on
/// 30 synthetic scans with 6-camera holes, noise and units (seed 41; not the seed-17 sets it is
/// reported on): mean error open vs capped, elbows 12.5–17.8 vs 23.1–40.2 mm, ankles 13.7/20.2
/// vs 19.4/22.5, iliac crests 15.9/15.1 vs 16.4/18.6, inner knees 12.2/12.1 vs 13.3/12.4,
/// nipples 8.8/8.4 vs 8.8/9.5; every other landmark was better capped
/// (`reports/real/refinement.md`, "Holes"). 6-camera holes hide the head top and the crotch
/// on every scan, so they were chosen by the measurements that read them, on the same seed-41
/// scans (`bodymark measure`): the crotch open (crotch height 21.3 vs 31.9 mm, crotch length
/// 21.9 vs 25.7 mm off), the head top capped (head girth 1.7 vs 4.5 mm off).
pub const FROM_OPEN_SCAN: [&str; 13] = [
    "crotch",
    "elbow_l",
    "elbow_r",
    "elbow_inner_l",
    "elbow_inner_r",
    "ankle_l",
    "ankle_r",
    "iliocristale_l",
    "iliocristale_r",
    "knee_inner_l",
    "knee_inner_r",
    "nipple_l",
    "nipple_r",
];

/// The landmarks of the capped scan, with those of [`FROM_OPEN_SCAN`] from the open one (each
/// from the other where one of the two missed it), in the model's order (`names`); the
/// warnings of both without their low-confidence summaries, which are recomputed on the merged
/// landmarks as in [`fold_segmentation`] (the capped scan's own warnings marked as such); the
/// open scan's timings and the capped scan's total as `capped scan`.
fn merge_open_and_capped(
    names: &[&'static str],
    open: Prediction,
    capped: Prediction,
    capped_s: f64,
) -> Prediction {
    let landmarks: Vec<Detection> = names
        .iter()
        .filter_map(|&name| {
            let (first, second) = if FROM_OPEN_SCAN.contains(&name) {
                (&open, &capped)
            } else {
                (&capped, &open)
            };
            first.get(name).or_else(|| second.get(name)).cloned()
        })
        .collect();
    let mut warnings: Vec<String> = open
        .warnings
        .into_iter()
        .filter(|w| !is_low_confidence_summary(w))
        .collect();
    for w in capped
        .warnings
        .into_iter()
        .filter(|w| !is_low_confidence_summary(w))
    {
        if !warnings.contains(&w) {
            warnings.push(format!("with the holes capped: {w}"));
        }
    }
    warnings.extend(low_confidence_summary(&landmarks));
    let mut timings = open.timings;
    timings.push(StageTime {
        stage: "capped scan".into(),
        seconds: capped_s,
    });
    Prediction {
        landmarks,
        warnings,
        timings,
    }
}

/// The warning when more than half of `landmarks` have a confidence under 0.3 (the body is
/// likely incomplete, or not a body).
fn low_confidence_summary(landmarks: &[Detection]) -> Option<String> {
    let low = landmarks.iter().filter(|d| d.confidence < 0.3).count();
    (!landmarks.is_empty() && low * 2 > landmarks.len()).then(|| {
        format!(
            "{low} of {} landmarks have low confidence: is this a complete human body?",
            landmarks.len()
        )
    })
}

/// Whether `w` is a [`low_confidence_summary`] (recomputed when the confidences change).
fn is_low_confidence_summary(w: &str) -> bool {
    w.contains("have low confidence")
}

/// Geodesic diameter estimate: two Dijkstra sweeps on the edge graph.
pub(crate) fn approximate_diameter(mesh: &Mesh) -> f64 {
    use bodymark_spectral::geodesic::dijkstra;
    let far = |d: &[f64]| {
        d.iter()
            .enumerate()
            .filter(|(_, v)| v.is_finite())
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map(|(i, v)| (i as u32, *v))
            .unwrap_or((0, 0.0))
    };
    let (a, _) = far(&dijkstra(mesh, &[0]));
    far(&dijkstra(mesh, &[a])).1
}

impl Landmarker for Phds {
    fn method(&self) -> &'static str {
        METHOD
    }

    fn landmarks(&self) -> Vec<&'static str> {
        self.regressors
            .iter()
            .filter_map(|r| catalog::landmark(&r.name).map(|d| d.name))
            .collect()
    }

    /// Segment `mesh` with the embedded segmenter (`bodymark-segment`), then
    /// [`Phds::predict_with_parts`]; the segmenter's confidence and warnings are folded into
    /// the result (see [`Phds::predict_segmented`]).
    /// The segmenter runs on this model's working mesh and hands back its Laplace–Beltrami
    /// eigenpairs, so they are computed once for both.
    /// On a scan with holes the landmarks come from the scan with its holes capped as well
    /// ([`Phds::predict_open_and_capped`]).
    fn predict(&self, mesh: &Mesh) -> Result<Prediction> {
        let body = crate::PreparedBody::new(mesh, self.prepare_options())?;
        self.predict_open_and_capped(&body)
    }

    fn preparation(&self) -> Option<crate::PrepareOptions> {
        Some(self.prepare_options())
    }

    fn predict_prepared(&self, body: &crate::PreparedBody<'_>) -> Result<Prediction> {
        if body.options.serves(&self.prepare_options()) {
            self.predict_open_and_capped(body)
        } else {
            self.predict(body.input)
        }
    }

    fn to_model(&self) -> Result<ModelFile> {
        let payload = encode_payload(&Payload {
            settings: self.settings.clone(),
            training: self.training.clone(),
            regressors: self.regressors.clone(),
        })?;
        let names: Vec<&str> = self.regressors.iter().map(|r| r.name.as_str()).collect();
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

impl Phds {
    /// The shared preparation this model needs: its working resolution, and its eigenpairs
    /// when a feature block is spectral.
    pub fn prepare_options(&self) -> crate::PrepareOptions {
        let spectral = self.settings.features.blocks.iter().any(|b| b.spectral());
        crate::PrepareOptions {
            fill_holes: false,
            working_vertices: self.settings.working_vertices,
            eigenpairs: if spectral {
                self.settings.features.eigenpairs
            } else {
                0
            },
        }
    }

    /// The prediction on the scan as it is (without [`Phds::predict_open_and_capped`]'s second
    /// detection on the hole-capped scan, which [`Landmarker::predict`] adds on holed scans),
    /// also handing back the segmentation it ran on its working mesh
    /// (labels on the working mesh's vertices, `seg.working.mesh`; the frame in the input's
    /// coordinates), so that callers that need the segments or the frame as well (`bodymark
    /// measure`) do not segment the body a second time.
    ///
    /// # Errors
    /// As [`Landmarker::predict`].
    pub fn predict_with_segmentation(
        &self,
        mesh: &Mesh,
    ) -> Result<(Prediction, bodymark_segment::Segmentation)> {
        self.predict_with_segmentation_filled(mesh, false)
    }

    /// [`Phds::predict_with_segmentation`] with the scan's holes capped first when `fill`
    /// ([`crate::PrepareOptions::fill_holes`]).
    ///
    /// # Errors
    /// As [`Landmarker::predict`].
    pub fn predict_with_segmentation_filled(
        &self,
        mesh: &Mesh,
        fill: bool,
    ) -> Result<(Prediction, bodymark_segment::Segmentation)> {
        let options = crate::PrepareOptions {
            fill_holes: fill,
            ..self.prepare_options()
        };
        let body = crate::PreparedBody::new(mesh, options)?;
        let pred = self.predict_on(&body)?;
        Ok((pred, body.segmentation))
    }

    /// The prediction on `body` (prepared without hole filling), and where its working mesh
    /// has holes, on the scan with its holes capped as well: each landmark then comes from the
    /// capped scan, except those in [`FROM_OPEN_SCAN`]. Holes change the Laplace–Beltrami
    /// spectrum and the descriptors far from them, which the model never saw in training;
    /// caps restore most of it. When capping is refused (caps over
    /// [`working_mesh::MAX_CAP_SHARE`] of the area: a one-sided scan) or fails, the open
    /// prediction stands.
    ///
    /// # Errors
    /// As [`Landmarker::predict`] (of the open scan).
    pub fn predict_open_and_capped(&self, body: &crate::PreparedBody<'_>) -> Result<Prediction> {
        let open = self.predict_on(body)?;
        if body.options.fill_holes || body.working.holes == 0 {
            return Ok(open);
        }
        let t = std::time::Instant::now();
        let options = crate::PrepareOptions {
            fill_holes: true,
            ..body.options
        };
        // the working mesh first: when capping is refused (a one-sided scan) nothing else is
        // paid for
        let capped = match WorkingMesh::with_fill(body.input, options.working_vertices, true) {
            Ok(w) if w.filled_holes > 0 => {
                let resample_s = t.elapsed().as_secs_f64();
                crate::PreparedBody::from_working(body.input, options, w, resample_s)
                    .and_then(|b| self.predict_on(&b))
            }
            Ok(_) => return Ok(open),
            Err(e) => Err(e),
        };
        let capped = match capped {
            Ok(c) => c,
            Err(e) => {
                log::info!(
                    "phds: the hole-capped scan failed ({e}); the open scan's landmarks stand"
                );
                return Ok(open);
            }
        };
        Ok(merge_open_and_capped(
            &self.landmarks(),
            open,
            capped,
            t.elapsed().as_secs_f64(),
        ))
    }

    /// Prediction on a body prepared with options that serve this model.
    fn predict_on(&self, body: &crate::PreparedBody<'_>) -> Result<Prediction> {
        let mut timings = body.timings();
        let seg = &body.segmentation;
        let eigenpairs = match self.prepare_options().eigenpairs {
            0 => None,
            _ => body.shared_eigenpairs().cloned(),
        };
        let pred = self
            .predict_working(
                body.input,
                &body.working,
                &seg.parts14,
                eigenpairs,
                Some(axes_of(&seg.frame)),
                &mut timings,
            )
            .map(|mut p| {
                p.timings = timings;
                p
            });
        self.fold_segmentation(pred, seg, body.segment_s)
    }
}
