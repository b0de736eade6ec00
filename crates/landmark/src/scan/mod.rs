//! `scan`: the landmarker of paper 004 (a range-scan pipeline; primary landmarks by slice
//! analysis, §4.2–4.3).
//!
//! The scan is prepared once: the embedded segmenter gives the body frame (up, front,
//! subject's left) and the 14 segment labels, and the body is cut into horizontal slices
//! along the up axis ([`body`]), each slice's loops labelled by limb. From the slices
//! ([`detect::features`]):
//!
//! * **branching levels** — going down from the head, the first level where an arm's loop
//!   stands apart from the torso's is the axilla, the first where both legs have their own
//!   loop is the crotch (bisected to a fraction of a millimetre; the landmark sits at the
//!   closest points of the two loops; the re-entrancy of the merged loop above, its deepest
//!   convexity defect, rates the armpit);
//! * **narrowest / widest slices** (convex-hull girths) — the neck between shoulders and head,
//!   the waist between crotch and armpits, the hips (widest) between crotch and waist, each
//!   ankle above its foot;
//! * **extremes** — the highest vertex (head top), the shoulder's lateral extreme and the top
//!   of the surface above it (acromion), the front-most and back-most foot points (toe, heel),
//!   the lateral extremes of the waist and hip slices, the front of the knee slice.
//!
//! Each landmark is an operator on a slice taken at its feature's level plus an offset, as
//! a fraction of stature ([`ScanParams`]); the offsets are fitted on synthetic bodies by a
//! coordinate search minimising the mean error ([`params::coordinate_search`], §4.3). The
//! built-in parameters were fitted that way (`reports/scan/README.md` has the command).
//!
//! A scan far from the reference posture of §3.1 — arms against the body, legs together,
//! sitting, squatting, kneeling, bending — is refused with [`Error::Input`] saying why.

pub mod body;
pub mod detect;
pub mod params;

pub use params::ScanParams;

use crate::{
    Detection, Error, Landmarker, ModelFile, Prediction, Result, StageTime, TrainOptions,
    TrainingSummary,
};
use body::Body;
use bodymark_data::catalog;
use bodymark_data::dataset::Dataset;
use bodymark_mesh::{DVec3, Mesh};
use rayon::prelude::*;
use std::time::Instant;

/// The method name.
pub const METHOD: &str = "scan";
/// Version of the payload this build writes and reads.
pub const METHOD_VERSION: u32 = 1;

/// The registry entry of `scan`.
pub const SCAN: crate::Method = crate::Method {
    name: METHOD,
    summary: "paper 004: slice analysis of an upright scan (branching levels, narrowest and \
              widest slices, extremes) with offsets fitted by numeric search",
    train: Some(train),
    load,
    builtin: Some(builtin),
};

/// The built-in parameters (fitted on synthetic bodies; see `reports/scan/README.md`).
pub static DEFAULT_PARAMS: &str = include_str!("default_params.json");

/// The built-in landmarker (the registry's `builtin`).
///
/// # Errors
/// [`Error::Model`] if the embedded parameters do not parse (a build problem).
pub fn builtin() -> Result<Box<dyn Landmarker>> {
    let params: ScanParams = serde_json::from_str(DEFAULT_PARAMS).map_err(|e| Error::Model {
        path: "<embedded>".into(),
        message: format!("scan parameters: {e}"),
    })?;
    Ok(Box::new(Scan::new(params)))
}

/// Train `scan` on a dataset (the registry's `train`).
///
/// # Errors
/// As [`Scan::fit`].
pub fn train(ds: &Dataset, opts: &TrainOptions) -> Result<Box<dyn Landmarker>> {
    Ok(Box::new(Scan::fit(ds, opts)?))
}

/// Load a `scan` model file (the registry's `load`).
///
/// # Errors
/// [`Error::Model`] for a model of another method or a bad payload.
pub fn load(model: &ModelFile) -> Result<Box<dyn Landmarker>> {
    model.expect_method(METHOD, METHOD_VERSION)?;
    let params: ScanParams = serde_json::from_slice(&model.payload).map_err(|e| Error::Model {
        path: "<model>".into(),
        message: format!("scan parameters: {e}"),
    })?;
    let mut s = Scan::new(params);
    s.training = model.header.training.clone();
    Ok(Box::new(s))
}

/// The `scan` landmarker: slice features plus fitted offsets.
#[derive(Debug, Clone)]
pub struct Scan {
    /// The offsets and fractions.
    pub params: ScanParams,
    training: TrainingSummary,
}

/// A training body: its mesh, segmentation and true landmark positions.
struct TrainBody {
    subject: String,
    mesh: Mesh,
    seg: bodymark_segment::Segmentation,
    truth: Vec<(String, DVec3)>,
}

impl Scan {
    /// A landmarker with these parameters.
    pub fn new(params: ScanParams) -> Scan {
        Scan {
            params,
            training: TrainingSummary::default(),
        }
    }

    /// Fit the parameters on a dataset with ground truth by coordinate search (§4.3), from
    /// the rule-based defaults. Bodies the method refuses are left out. Settings (`--set`):
    /// `grid` (values per range, default 11), `rounds` (refinements, default 2), `passes`
    /// (sweeps over all parameters, default 2).
    ///
    /// # Errors
    /// [`Error::Training`] for unknown settings or when no body can be used.
    pub fn fit(ds: &Dataset, opts: &TrainOptions) -> Result<Scan> {
        let t0 = Instant::now();
        let (mut grid, mut rounds, mut passes) = (11usize, 2usize, 2usize);
        for (k, v) in &opts.settings {
            let n = v.as_u64().map(|n| n as usize).ok_or_else(|| {
                Error::Training(format!(
                    "scan setting '{k}' must be a whole number, not {v}"
                ))
            });
            match k.as_str() {
                "grid" => grid = n?.max(2),
                "rounds" => rounds = n?,
                "passes" => passes = n?.max(1),
                other => {
                    return Err(Error::Training(format!(
                        "unknown scan setting '{other}'; known: grid, rounds, passes"
                    )))
                }
            }
        }
        let segmenter = bodymark_segment::Segmenter::default_model()
            .map_err(|e| Error::Other(format!("the embedded segmenter: {e}")))?;
        let loaded: Vec<Option<TrainBody>> = ds
            .samples
            .par_iter()
            .map(|s| {
                let mesh = s.load_mesh().ok()?;
                let truth = s.load_truth().ok()?;
                let seg = crate::phds::segment_mesh(&segmenter, &mesh).ok()?;
                let truth = truth
                    .landmarks
                    .iter()
                    .map(|r| (r.name.clone(), DVec3::from_array(r.position)))
                    .collect();
                Some(TrainBody {
                    subject: s.subject.clone(),
                    mesh,
                    seg,
                    truth,
                })
            })
            .collect();
        let loaded: Vec<TrainBody> = loaded.into_iter().flatten().collect();
        // Prepare each body once; keep those the method does not refuse.
        let prepared: Vec<(Body, detect::Features, &TrainBody)> = loaded
            .par_iter()
            .filter_map(|tb| {
                let b = Body::new(&tb.mesh, &tb.seg.frame, &tb.seg.parts14);
                detect::check_posture(&b, &tb.seg.skeleton).ok()?;
                let f = detect::features(&b).ok()?;
                Some((b, f, tb))
            })
            .collect();
        if prepared.is_empty() {
            return Err(Error::Training(format!(
                "none of the {} bodies of {} could be used (no ground truth, or all far from \
                 the reference posture)",
                ds.len(),
                ds.name()
            )));
        }
        log::info!("scan: fitting on {} of {} bodies", prepared.len(), ds.len());
        // Error in mm of a 1.7 m body (stature-normalised, so units and size do not matter).
        let error = |p: &ScanParams, names: &[&str]| -> f64 {
            let per: Vec<(f64, usize)> = prepared
                .par_iter()
                .map(|(b, f, tb)| {
                    let mut sum = (0.0, 0);
                    for n in names {
                        let Some(t) = tb.truth.iter().find(|x| x.0 == *n) else {
                            continue;
                        };
                        let e = match detect::place(b, f, p, n) {
                            Some(x) => (x.1 - t.1).length() / f.stature,
                            None => 0.1,
                        };
                        sum.0 += e * 1700.0;
                        sum.1 += 1;
                    }
                    sum
                })
                .collect();
            let (s, n) = per.iter().fold((0.0, 0), |a, x| (a.0 + x.0, a.1 + x.1));
            if n == 0 {
                0.0
            } else {
                s / n as f64
            }
        };
        let mut params = ScanParams::default();
        for _ in 0..passes {
            params = params::coordinate_search(&params, grid, rounds, error);
        }
        let subjects = {
            let mut s: Vec<&str> = prepared.iter().map(|x| x.2.subject.as_str()).collect();
            s.sort_unstable();
            s.dedup();
            s.len()
        };
        Ok(Scan {
            params,
            training: TrainingSummary {
                dataset: ds.name(),
                samples: prepared.len(),
                subjects,
                seed: opts.seed,
                seconds: t0.elapsed().as_secs_f64(),
            },
        })
    }
}

impl Landmarker for Scan {
    fn method(&self) -> &'static str {
        METHOD
    }

    fn landmarks(&self) -> Vec<&'static str> {
        let mut v: Vec<&'static str> = detect::LANDMARKS.to_vec();
        v.sort_by_key(|n| catalog::landmark_index(n).unwrap_or(usize::MAX));
        v
    }

    fn predict(&self, mesh: &Mesh) -> Result<Prediction> {
        let mut timings = Vec::new();
        let mut t = Instant::now();
        let mut lap = |stage: &str, timings: &mut Vec<StageTime>| {
            timings.push(StageTime {
                stage: stage.to_string(),
                seconds: t.elapsed().as_secs_f64(),
            });
            t = Instant::now();
        };
        let segmenter = bodymark_segment::Segmenter::default_model()
            .map_err(|e| Error::Other(format!("the embedded segmenter: {e}")))?;
        let seg = crate::phds::segment_mesh(&segmenter, mesh)?;
        lap("segment", &mut timings);
        if let Some(w) = seg
            .warnings
            .iter()
            .find(|w| matches!(w, bodymark_segment::Warning::NotABody { .. }))
        {
            return Err(Error::Input(format!("scan: {w}")));
        }
        let body = Body::new(mesh, &seg.frame, &seg.parts14);
        detect::check_posture(&body, &seg.skeleton)?;
        let f = detect::features(&body)?;
        log::debug!("scan features: {f:?}");
        lap("slices", &mut timings);
        let cs = seg.confidence.segmentation.clamp(0.0, 1.0);
        let cf = seg.confidence.frame.clamp(0.0, 1.0);
        let mut landmarks = Vec::new();
        let mut warnings: Vec<String> = seg.warnings.iter().map(|w| w.to_string()).collect();
        for name in self.landmarks() {
            match detect::place(&body, &f, &self.params, name) {
                Some((point, position, c)) => {
                    let sided = name.ends_with("_l") || name.ends_with("_r");
                    let vertex = mesh.faces[point.face as usize][point.dominant_corner()];
                    landmarks.push(Detection {
                        name,
                        point,
                        position,
                        vertex,
                        confidence: c * if sided { cs * cf } else { cs },
                        off_surface: 0.0,
                    });
                }
                None => warnings.push(format!("scan: no slice to place {name} on")),
            }
        }
        lap("place", &mut timings);
        Ok(Prediction {
            landmarks,
            warnings,
            timings,
        })
    }

    fn to_model(&self) -> Result<ModelFile> {
        let payload = serde_json::to_vec(&self.params)
            .map_err(|e| Error::Other(format!("encoding scan parameters: {e}")))?;
        Ok(ModelFile::new(
            METHOD,
            METHOD_VERSION,
            &self.landmarks(),
            self.training.clone(),
            serde_json::to_value(&self.params).unwrap_or_default(),
            payload,
        ))
    }
}
