//! The [`Segmenter`]: a trained model plus the whole pipeline — working mesh, features,
//! classifier, MRF smoothing, clean-up, skeleton, body frame, left/right split, transfer back to
//! the input — and its model file.

use crate::anatomy::{self, LABELS};
use crate::cleanup::cleanup;
use crate::descriptors;
use crate::features::{self, FeatureOptions, FEATURE_VERSION};
use crate::gbdt::Gbdt;
use crate::graph::MeshGraph;
use crate::mrf::{self, MrfOptions};
use crate::refine::{self, FrameRefiner};
use crate::segments::Segments;
use crate::types::{Confidence, Segmentation, Timing, Warning, WorkingSegmentation};
use crate::working::{self, Working};
use crate::{frame, skeleton, Error, Result};
use bodymark_data::catalog::parts14_to_parts8;
use bodymark_mesh::Mesh;
use bodymark_spectral::eigen::EigenPairs;
use serde::{Deserialize, Serialize};
use std::io::{Read, Write};
use std::path::Path;
use std::sync::OnceLock;
use std::time::Instant;

const MAGIC: &[u8] = b"BODYMARK-SEGMENT\n";

/// Version of the model file layout written by this build.
pub const MODEL_VERSION: u32 = 1;

/// The default model, trained on synthetic bodies (see `crates/segment/models/README.md` for
/// the command that made it).
static DEFAULT_MODEL: &[u8] = include_bytes!("../models/segment-default.bmseg");

/// Run-time settings of [`Segmenter::segment`]. `Default` gives the stated values; a model
/// stores the values it was tuned with and [`Segmenter::options`] starts from them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SegmentOptions {
    /// Vertices of the working mesh (default 2048). Meshes with more are simplified, meshes
    /// with fewer than half as many are subdivided first.
    pub working_vertices: usize,
    /// MRF smoothing.
    pub mrf: MrfOptions,
    /// Apply the clean-ups (default `true`).
    pub cleanup: bool,
    /// Cap the holes of the working mesh with synthetic vertices and faces before the features
    /// ([`crate::holes`]; default `false`: on the synthetic test set it changed little, see
    /// `reports/segment/README.md`). The caps are labelled like the rest but never pass
    /// labels to the input.
    pub fill_holes: bool,
    /// Laplace–Beltrami eigenpairs of the working mesh to hand back in
    /// [`WorkingSegmentation::eigenpairs`] (default 0: none), so that a later stage on the
    /// same mesh (e.g. `phds`) need not compute them again. When it is larger than the
    /// features' [`FeatureOptions::eigenpairs`] (40), that many pairs are computed once —
    /// cotangent Laplacian and lumped mass of the working mesh, in its own (input) units, with
    /// the `bodymark_spectral::LaplaceBeltrami` default solver options — and the first 40 feed
    /// the features, which are then the same as without it. A run-time request of the
    /// caller, never stored in model files (`serde(skip)`: old files load unchanged).
    #[serde(skip)]
    pub keep_eigenpairs: usize,
    /// Refine the body frame with the learned correction of [`crate::refine`] (default
    /// `true`; `false` gives the boundary-centre frame of paper 000 §3.2 alone, which is what
    /// a refiner is fitted on). A run-time setting, never stored in model files.
    #[serde(skip, default = "yes")]
    pub refine_frame: bool,
    /// Join the pieces that scanner holes cut off the body (a lower leg behind a squatting
    /// knee) back onto it before the features, by strips across the gaps
    /// ([`crate::bridge`]; default `true`; `false` segments the largest component alone). A
    /// run-time setting, never stored in model files.
    #[serde(skip, default = "yes")]
    pub bridge_gaps: bool,
}

fn yes() -> bool {
    true
}

impl Default for SegmentOptions {
    fn default() -> Self {
        SegmentOptions {
            working_vertices: 2048,
            mrf: MrfOptions::default(),
            cleanup: true,
            fill_holes: false,
            keep_eigenpairs: 0,
            refine_frame: true,
            bridge_gaps: true,
        }
    }
}

/// What a model was trained on (stored in its header).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct TrainingInfo {
    /// Dataset name or directory.
    pub dataset: String,
    /// Training meshes.
    pub samples: usize,
    /// Distinct subjects.
    pub subjects: usize,
    /// Training rows (sampled vertices).
    pub rows: usize,
    /// Seed.
    pub seed: u64,
    /// Wall time, seconds.
    pub seconds: f64,
    /// Free-form settings, for the record.
    #[serde(default)]
    pub settings: serde_json::Value,
}

/// The model file header (JSON, readable with `head -c`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelHeader {
    /// Model layout version ([`MODEL_VERSION`]).
    pub model_version: u32,
    /// Feature layout version ([`FEATURE_VERSION`]).
    pub feature_version: u32,
    /// The labels the classifier predicts (`catalog::PARTS8`).
    pub labels: Vec<String>,
    /// Feature names.
    pub features: Vec<String>,
    /// Training summary.
    pub training: TrainingInfo,
    /// The bodymark version that wrote it.
    pub bodymark_version: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Payload {
    features: FeatureOptions,
    options: SegmentOptions,
    classifier: Gbdt,
}

/// A body-part segmenter: a trained classifier and the settings of the pipeline.
///
/// ```no_run
/// use bodymark_segment::Segmenter;
/// let mesh = bodymark_mesh::io::read(std::path::Path::new("scan.ply")).unwrap();
/// let seg = Segmenter::default_model().unwrap();
/// let r = seg.segment(&mesh).unwrap();
/// println!("up {} front {} confidence {:?}", r.frame.up, r.frame.front, r.confidence);
/// for w in &r.warnings {
///     eprintln!("warning: {w}");
/// }
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Segmenter {
    header: ModelHeader,
    payload: Payload,
    /// The frame refiner, when not the embedded default.
    refiner: Option<FrameRefiner>,
}

impl Segmenter {
    /// The segmenter embedded in the binary (decoded once per process).
    ///
    /// # Errors
    /// [`Error::Model`] if the embedded model does not decode (a build problem).
    pub fn default_model() -> Result<Segmenter> {
        static CACHE: OnceLock<std::result::Result<Segmenter, String>> = OnceLock::new();
        CACHE
            .get_or_init(|| {
                Segmenter::from_bytes(DEFAULT_MODEL, Path::new("<embedded>"))
                    .map_err(|e| e.to_string())
            })
            .clone()
            .map_err(|m| Error::model("<embedded>", m))
    }

    /// Build a segmenter from its parts (used by training).
    pub(crate) fn from_parts(
        classifier: Gbdt,
        features: FeatureOptions,
        options: SegmentOptions,
        training: TrainingInfo,
    ) -> Segmenter {
        Segmenter {
            header: ModelHeader {
                model_version: MODEL_VERSION,
                feature_version: FEATURE_VERSION,
                labels: bodymark_data::catalog::PARTS8
                    .iter()
                    .map(|s| s.to_string())
                    .collect(),
                features: features.names(),
                training,
                bodymark_version: env!("CARGO_PKG_VERSION").to_string(),
            },
            payload: Payload {
                features,
                options,
                classifier,
            },
            refiner: None,
        }
    }

    /// The model header.
    pub fn header(&self) -> &ModelHeader {
        &self.header
    }

    /// The run-time settings.
    pub fn options(&self) -> &SegmentOptions {
        &self.payload.options
    }

    /// Replace the run-time settings.
    pub fn set_options(&mut self, options: SegmentOptions) {
        self.payload.options = options;
    }

    /// The frame refiner in use ([`FrameRefiner::default_model`] unless replaced).
    pub fn refiner(&self) -> &FrameRefiner {
        self.refiner
            .as_ref()
            .unwrap_or_else(|| FrameRefiner::default_model())
    }

    /// Replace the frame refiner (`None`: the embedded default).
    pub fn set_refiner(&mut self, refiner: Option<FrameRefiner>) {
        self.refiner = refiner;
    }

    /// The feature settings the model was trained with.
    pub fn feature_options(&self) -> &FeatureOptions {
        &self.payload.features
    }

    /// The classifier.
    pub fn classifier(&self) -> &Gbdt {
        &self.payload.classifier
    }

    /// Encode as a model file.
    pub fn to_bytes(&self) -> Vec<u8> {
        let header = serde_json::to_vec(&self.header).expect("header serialises");
        let payload = postcard::to_allocvec(&self.payload).expect("payload serialises");
        let mut out = Vec::with_capacity(payload.len() / 2 + header.len() + 32);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&(header.len() as u32).to_le_bytes());
        out.extend_from_slice(&header);
        let mut gz = flate2::write::GzEncoder::new(out, flate2::Compression::best());
        gz.write_all(&payload).expect("writing to memory");
        gz.finish().expect("writing to memory")
    }

    /// Decode a model file; `origin` names it in errors.
    ///
    /// # Errors
    /// [`Error::Model`] when the bytes are not a segmentation model, are truncated, or come
    /// from a newer or incompatible version.
    pub fn from_bytes(bytes: &[u8], origin: &Path) -> Result<Segmenter> {
        let err = |m: String| Error::model(origin, m);
        let rest = bytes.strip_prefix(MAGIC).ok_or_else(|| {
            err("not a bodymark segmentation model (bad magic); train one with `bodymark train --method segment`".into())
        })?;
        if rest.len() < 4 {
            return Err(err("truncated model file".into()));
        }
        let n = u32::from_le_bytes(rest[..4].try_into().expect("4 bytes")) as usize;
        let rest = &rest[4..];
        if rest.len() < n {
            return Err(err("truncated model header".into()));
        }
        let header: ModelHeader = serde_json::from_slice(&rest[..n])
            .map_err(|e| err(format!("malformed model header: {e}")))?;
        if header.model_version > MODEL_VERSION {
            return Err(err(format!(
                "model version {} is newer than this bodymark understands ({MODEL_VERSION}); upgrade bodymark",
                header.model_version
            )));
        }
        if header.feature_version != FEATURE_VERSION {
            return Err(err(format!(
                "the model uses feature layout {} but this bodymark computes layout {FEATURE_VERSION}; retrain it with `bodymark train --method segment`",
                header.feature_version
            )));
        }
        let mut raw = Vec::new();
        flate2::read::GzDecoder::new(&rest[n..])
            .read_to_end(&mut raw)
            .map_err(|e| err(format!("corrupt model payload: {e}")))?;
        let payload: Payload = postcard::from_bytes(&raw)
            .map_err(|e| err(format!("corrupt or incompatible model payload: {e}")))?;
        if payload.classifier.features() != payload.features.dims() {
            return Err(err(format!(
                "the classifier takes {} features but the feature settings give {}",
                payload.classifier.features(),
                payload.features.dims()
            )));
        }
        Ok(Segmenter {
            header,
            payload,
            refiner: None,
        })
    }

    /// Read a model file.
    ///
    /// # Errors
    /// I/O or format errors naming the file.
    pub fn read(path: &Path) -> Result<Segmenter> {
        let bytes = std::fs::read(path).map_err(|e| Error::model(path, e.to_string()))?;
        Segmenter::from_bytes(&bytes, path)
    }

    /// Write a model file (refuses to replace an existing file unless `overwrite`).
    ///
    /// # Errors
    /// I/O errors naming the file.
    pub fn write(&self, path: &Path, overwrite: bool) -> Result<()> {
        Ok(bodymark_data::format::write_bytes(
            path,
            &self.to_bytes(),
            overwrite,
        )?)
    }

    /// Segment and align any mesh, in any orientation and units: the largest component (with
    /// the pieces scanner holes cut off it bridged back on) is resampled to the working
    /// resolution, segmented, and the labels carried back to every
    /// input vertex.
    ///
    /// A mesh that does not look like a body is not an error: the result then carries a low
    /// confidence and [`Warning::NotABody`].
    ///
    /// # Errors
    /// [`Error::BadMesh`] for meshes without faces or area, [`Error::Mesh`] for invalid meshes,
    /// [`Error::Spectral`] when the eigensolver fails.
    pub fn segment(&self, mesh: &Mesh) -> Result<Segmentation> {
        let t = Instant::now();
        let o = &self.payload.options;
        let w = working::prepare(mesh, o.working_vertices, true, o.bridge_gaps, o.fill_holes)?;
        self.run(mesh, w, t.elapsed().as_secs_f64())
    }

    /// [`Segmenter::segment`] on a mesh that is already at the working resolution: no
    /// resampling (only debris components are set aside).
    ///
    /// # Errors
    /// As [`Segmenter::segment`].
    pub fn segment_working(&self, mesh: &Mesh) -> Result<Segmentation> {
        let t = Instant::now();
        let o = &self.payload.options;
        let w = working::prepare(mesh, o.working_vertices, false, o.bridge_gaps, o.fill_holes)?;
        self.run(mesh, w, t.elapsed().as_secs_f64())
    }

    /// Class probabilities of the working mesh's vertices, with the features (for training
    /// diagnostics).
    ///
    /// # Errors
    /// As [`Segmenter::segment`].
    pub fn classify(&self, working: &Mesh) -> Result<(Vec<[f32; LABELS]>, features::Features)> {
        let graph = MeshGraph::new(working);
        let f = features::compute(working, &graph, &self.payload.features)?;
        Ok((self.probabilities(&f), f))
    }

    fn probabilities(&self, f: &features::Features) -> Vec<[f32; LABELS]> {
        let p = self.payload.classifier.predict_matrix(&f.values);
        p.chunks(LABELS)
            .map(|c| std::array::from_fn(|i| c[i]))
            .collect()
    }

    fn run(&self, input: &Mesh, w: Working, prepare_s: f64) -> Result<Segmentation> {
        let mut timings = vec![Timing {
            stage: "working mesh".into(),
            seconds: prepare_s,
        }];
        let mut lap = {
            let mut t = Instant::now();
            move |name: &str, timings: &mut Vec<Timing>| {
                timings.push(Timing {
                    stage: name.into(),
                    seconds: t.elapsed().as_secs_f64(),
                });
                t = Instant::now();
            }
        };
        let mut warnings: Vec<Warning> = w.component_warning().into_iter().collect();
        warnings.extend(w.spike_warning());
        let mesh = &w.mesh;
        let graph = MeshGraph::new(mesh);
        let keep = self.payload.options.keep_eigenpairs;
        let fo = &self.payload.features;
        let pairs = descriptors::eigenpairs(mesh, keep.max(fo.eigenpairs), keep > 0)?;
        lap("eigenpairs", &mut timings);
        let feats = features::compute_with(mesh, &graph, fo, &pairs);
        lap("features", &mut timings);
        let eigenpairs = (keep > 0).then(|| first_pairs(pairs, keep));
        let probs = self.probabilities(&feats);
        lap("classifier", &mut timings);
        let mut labels8 = mrf::smooth(mesh, &graph, &probs, &self.payload.options.mrf);
        lap("mrf", &mut timings);
        let mut structural = Vec::new();
        if self.payload.options.cleanup {
            let (ws, _) = cleanup(mesh, &graph, &mut labels8);
            structural = ws;
        } else {
            structural.extend(crate::cleanup::check(mesh, &graph, &labels8));
        }
        lap("clean-up", &mut timings);
        let segs = Segments::new(mesh, &graph, &labels8);
        let sk = skeleton::extract(mesh, &segs);
        let mut al = frame::align(mesh, &graph, &segs, &sk, &labels8);
        if self.payload.options.refine_frame {
            if let Some(x) = refine::features(mesh, &labels8, &al.skeleton, &al.frame) {
                al.frame = self.refiner().apply(&al.frame, &x);
            }
        }
        lap("skeleton and frame", &mut timings);
        // Confidence of the segmentation.
        let total: f64 = graph.area.iter().sum::<f64>().max(f64::MIN_POSITIVE);
        let mut agree = 0.0;
        let mut low = 0.0;
        for v in 0..graph.len() {
            let p = &probs[v];
            let l = labels8[v].max(0) as usize;
            agree += graph.area[v] * p[l] as f64;
            let mut s = *p;
            s.sort_by(|a, b| b.total_cmp(a));
            if s[0] - s[1] < 0.2 {
                low += graph.area[v];
            }
        }
        let mut seg_conf = agree / total;
        let low_fraction = low / total;
        if low_fraction > 0.25 {
            warnings.push(Warning::LowMargin {
                fraction: low_fraction,
            });
        }
        let ext = &feats.extremities;
        let mut frame_conf = al.confidence;
        let mut not_body = Vec::new();
        if ext.candidates.len() < 5 {
            not_body.push(format!("{} extremities instead of 5", ext.candidates.len()));
        } else if ext.prominence < 0.25 {
            not_body.push(format!(
                "the extremities stand out by only {:.0}% of the central geodesic distance",
                ext.prominence * 100.0
            ));
        }
        let missing_core = structural.iter().any(|w| {
            matches!(w, Warning::MissingPart { part, .. } if part == anatomy::name(anatomy::HEAD) || part == anatomy::name(anatomy::TORSO))
        });
        let missing = structural
            .iter()
            .filter(|w| matches!(w, Warning::MissingPart { .. }))
            .count();
        if missing_core || missing >= 4 {
            not_body.push(format!("{missing} of 8 parts missing or incomplete"));
        }
        for w in &structural {
            seg_conf *= match w {
                Warning::MissingPart { .. } => 0.7,
                Warning::TooManyComponents { .. } => 0.85,
                Warning::ImplausibleAdjacency { .. } => 0.85,
                Warning::MergedLimbs { .. } => 0.9,
                _ => 1.0,
            };
        }
        if ext.head.is_some() && (ext.margins.1 < 1.08 || ext.margins.0 < 0.02) {
            warnings.push(Warning::AmbiguousExtremities {
                reason: format!(
                    "head margin {:.2}, feet/hands distance ratio {:.2}",
                    ext.margins.0, ext.margins.1
                ),
            });
            frame_conf *= 0.5;
        }
        if !not_body.is_empty() {
            warnings.insert(
                0,
                Warning::NotABody {
                    reason: not_body.join("; "),
                },
            );
            seg_conf *= 0.1;
            frame_conf *= 0.1;
        }
        // Fused limbs: a body (with its holes capped) is a sphere; handles mean a join.
        // The input's own topology first (simplification can pinch a thin bridge), else the
        // working mesh's (closed once its holes are capped).
        let g = crate::cleanup::handles(input)
            .or_else(|| crate::cleanup::handles(mesh))
            .unwrap_or(0);
        if g > 0 && not_body.is_empty() {
            let contacts = crate::cleanup::implausible_contacts14(mesh, &al.parts14, 2);
            warnings.push(Warning::JoinedLimbs {
                handles: g,
                contacts,
            });
            seg_conf *= 0.85;
            frame_conf *= 0.7;
        }
        // A skirt or a dress: the legs join far below the crotch.
        if not_body.is_empty() && ext.fields.len() == 5 {
            let (fa, fb) = (&ext.fields[3], &ext.fields[4]);
            let head = ext.head.map(|h| h as usize);
            if let Some(h) = head {
                let join = crate::garments::legs_join(&graph, fa, fb, fa[h], fb[h]);
                log::debug!("legs join at {join:?} of the feet-to-head distance");
                if let Some(split) = join.filter(|&j| j < crate::garments::JOINED_LEGS_BELOW) {
                    warnings.push(Warning::JoinedLegs { split });
                    seg_conf *= 0.85;
                    frame_conf *= 0.8;
                }
            }
        }
        warnings.extend(structural);
        warnings.extend(al.warnings.iter().cloned());
        // Back to the input.
        let parts14 = working::transfer(input, &w, &al.parts14);
        let parts8: Vec<i32> = parts14
            .iter()
            .map(|&l| {
                if l < 0 {
                    -1
                } else {
                    parts14_to_parts8(l as usize) as i32
                }
            })
            .collect();
        lap("transfer", &mut timings);
        let working_parts8: Vec<i32> = al
            .parts14
            .iter()
            .map(|&l| {
                if l < 0 {
                    -1
                } else {
                    parts14_to_parts8(l as usize) as i32
                }
            })
            .collect();
        Ok(Segmentation {
            parts14,
            parts8,
            frame: al.frame,
            skeleton: al.skeleton,
            confidence: Confidence {
                segmentation: seg_conf.clamp(0.0, 1.0),
                frame: frame_conf.clamp(0.0, 1.0),
            },
            warnings,
            timings,
            working: WorkingSegmentation {
                mesh: w.mesh.clone(),
                input_vertex: w.input_vertex.clone(),
                parts14: al.parts14,
                parts8: working_parts8,
                probabilities: probs,
                eigenpairs,
                synthetic_from: w.filled.first_vertex,
                synthetic_faces_from: w.filled.first_face,
            },
        })
    }
}

/// The first `k` of a set of eigenpairs (all when there are fewer).
fn first_pairs(pairs: EigenPairs, k: usize) -> EigenPairs {
    if pairs.len() <= k {
        return pairs;
    }
    EigenPairs {
        values: pairs.values[..k].to_vec(),
        vectors: pairs.vectors.subcols(0, k).to_owned(),
        residuals: pairs.residuals[..k].to_vec(),
        stats: pairs.stats,
    }
}
