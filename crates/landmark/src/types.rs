//! The landmarker interface shared by every method.

use crate::{ModelFile, Result};
use bodymark_data::format::{LandmarkFile, LandmarkRecord};
use bodymark_mesh::{DVec3, Mesh, SurfacePoint, Units};
use std::collections::BTreeMap;

/// One landmark found on a mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct Detection {
    /// Catalog name.
    pub name: &'static str,
    /// The point on the *input* mesh's surface.
    pub point: SurfacePoint,
    /// Its position, in the input mesh's coordinates.
    pub position: DVec3,
    /// The input-mesh vertex nearest to the point.
    pub vertex: u32,
    /// Confidence in `[0, 1]`: how much the method trusts this landmark.
    pub confidence: f64,
    /// How far the method's own point (on its working surface, where the scan's holes are
    /// capped) was from the input surface it was moved onto, in the input's units; 0 for
    /// methods that place on the input directly. A landmark placed on a cap over a hole lies
    /// far from every input point: the scanner did not see it (`bodymark_api` reports it as
    /// not visible).
    pub off_surface: f64,
}

/// Wall-clock time of one stage of a prediction or training run.
#[derive(Debug, Clone, PartialEq)]
pub struct StageTime {
    /// Stage name (`resample`, `segment`, `descriptors`, `regress`, …).
    pub stage: String,
    /// Seconds.
    pub seconds: f64,
}

/// What [`Landmarker::predict`] returns.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Prediction {
    /// The landmarks found (a landmark the method could not place is left out: a miss).
    pub landmarks: Vec<Detection>,
    /// Warnings for the user (low confidence, missing feet, merged limbs, …).
    pub warnings: Vec<String>,
    /// Time per stage.
    pub timings: Vec<StageTime>,
}

impl Prediction {
    /// The detection named `name`.
    pub fn get(&self, name: &str) -> Option<&Detection> {
        self.landmarks.iter().find(|d| d.name == name)
    }

    /// Convert to the `.landmarks.json` schema (`mesh` is the mesh file name).
    pub fn to_landmark_file(&self, mesh: &str, units: Units, method: &str) -> LandmarkFile {
        let mut extra = BTreeMap::new();
        extra.insert("method".to_string(), serde_json::json!(method));
        if !self.warnings.is_empty() {
            extra.insert("warnings".to_string(), serde_json::json!(self.warnings));
        }
        if !self.timings.is_empty() {
            let t: serde_json::Map<String, serde_json::Value> = self
                .timings
                .iter()
                .map(|s| (s.stage.clone(), serde_json::json!(s.seconds)))
                .collect();
            extra.insert("timings_s".to_string(), serde_json::Value::Object(t));
        }
        LandmarkFile {
            mesh: mesh.to_string(),
            units,
            landmarks: self
                .landmarks
                .iter()
                .map(|d| LandmarkRecord {
                    name: d.name.to_string(),
                    position: d.position.to_array(),
                    vertex: Some(d.vertex),
                    confidence: Some(d.confidence.clamp(0.0, 1.0)),
                })
                .collect(),
            extra,
        }
    }
}

/// Options common to every method's training.
#[derive(Debug, Clone)]
pub struct TrainOptions {
    /// The landmarks to learn (catalog names, catalog order).
    pub landmarks: Vec<&'static str>,
    /// Seed for every random choice (training is deterministic for a seed).
    pub seed: u64,
    /// Show a progress bar.
    pub progress: bool,
    /// Method-specific settings (`--set key=value` on the command line), as JSON values.
    pub settings: BTreeMap<String, serde_json::Value>,
}

impl Default for TrainOptions {
    fn default() -> Self {
        TrainOptions {
            landmarks: bodymark_data::catalog::LANDMARKS
                .iter()
                .map(|d| d.name)
                .collect(),
            seed: 0,
            progress: false,
            settings: BTreeMap::new(),
        }
    }
}

/// A trained (or rule-based) landmark detector.
///
/// Implementations take a mesh in **any** units, orientation, pose and resolution, and return
/// points on that mesh's own surface.
pub trait Landmarker: Send + Sync {
    /// The method name (`phds`, `template-nn`, …), as used by `--method`.
    fn method(&self) -> &'static str;

    /// The landmarks this landmarker places, in catalog order.
    fn landmarks(&self) -> Vec<&'static str>;

    /// Find the landmarks on `mesh`.
    ///
    /// # Errors
    /// [`crate::Error::Input`] when the mesh cannot be processed (empty, far too small, …).
    /// A mesh that is processed but doubtful gives low confidences and warnings, not an error.
    fn predict(&self, mesh: &Mesh) -> Result<Prediction>;

    /// What this method needs prepared per scan (`None`: it prepares nothing shared and
    /// works on the input mesh alone).
    fn preparation(&self) -> Option<crate::PrepareOptions> {
        None
    }

    /// Find the landmarks on a scan prepared once for every method
    /// ([`crate::PreparedBody`]). The default runs [`Landmarker::predict`] on the input mesh;
    /// methods that use the shared working mesh, segments, frame or eigenpairs override it
    /// and fall back to `predict` when the body was prepared with options that do not serve
    /// them ([`crate::PrepareOptions::serves`]).
    ///
    /// # Errors
    /// As [`Landmarker::predict`].
    fn predict_prepared(&self, body: &crate::PreparedBody<'_>) -> Result<Prediction> {
        self.predict(body.input)
    }

    /// Serialise as a model file.
    ///
    /// # Errors
    /// When serialisation fails.
    fn to_model(&self) -> Result<ModelFile>;
}
