//! The `fit` landmarker and the one-call scan fit: default detector → body frame and guide
//! landmarks → [`Fitter::fit`] → the 44 landmarks of the fitted body, projected onto the scan.

use crate::fitter::{project_landmarks, FitInput, FitOptions, Fitted, Fitter, GuideLandmark};
use crate::kinematics::FitModel;
use crate::{Error, Result};
use bodymark_landmark::{Detection, Landmarker, ModelFile, Prediction, StageTime};
use bodymark_mesh::{DVec3, Mesh, Units};
use bodymark_synth::{AssetPaths, BodyModel};
use std::sync::OnceLock;
use std::time::Instant;

/// The body model from the assets (`$BODYMARK_ASSETS`, else `assets/anny`), loaded once.
///
/// # Errors
/// [`Error::Model`] when the assets are missing or unreadable (run `scripts/fetch-assets.sh`).
pub fn builtin_model() -> Result<&'static BodyModel> {
    static M: OnceLock<std::result::Result<BodyModel, String>> = OnceLock::new();
    M.get_or_init(|| {
        let a = AssetPaths::discover(None).map_err(|e| e.to_string())?;
        BodyModel::load(&a).map_err(|e| e.to_string())
    })
    .as_ref()
    .map_err(|e| {
        Error::Model(format!(
            "{e} (the fit needs the CC0 body assets: run scripts/fetch-assets.sh or set BODYMARK_ASSETS)"
        ))
    })
}

/// A scan fitted in one call.
#[derive(Debug, Clone)]
pub struct ScanFit {
    /// The fitted body.
    pub fitted: Fitted,
    /// The 44 landmarks of the fitted body on the scan.
    pub landmarks: Vec<Detection>,
    /// The body frame the fit started from: `(up, front)`.
    pub frame: (DVec3, DVec3),
    /// Warnings of the detector and of the fit.
    pub warnings: Vec<String>,
    /// Seconds of the detector that started the fit.
    pub detector_seconds: f64,
}

/// Confidence of a fitted landmark from its distance to the scan (mm): 1 on the surface,
/// 0.37 at 10 mm (over a hole the fitted body is a guess).
fn confidence(distance_mm: f64) -> f64 {
    (-(distance_mm / 10.0).powi(2)).exp()
}

/// Fit a scan: the default detector (or `guide`) gives the body frame and the landmarks the
/// fit starts from.
///
/// # Errors
/// The detector's refusal of a mesh that is not a body, [`Error::NotABody`] when the fitted
/// body stays far from the scan, [`Error::Input`] for bad input.
pub fn fit_scan(
    fitter: &Fitter,
    mesh: &Mesh,
    metres_per_unit: f64,
    guide: Option<&[GuideLandmark]>,
    opts: &FitOptions,
) -> Result<ScanFit> {
    let t = Instant::now();
    let phds = bodymark_landmark::phds::builtin_phds()?;
    let (pred, seg) = phds.predict_with_segmentation(mesh)?;
    let detector_seconds = t.elapsed().as_secs_f64();
    let mut warnings = pred.warnings.clone();
    let detected: Vec<GuideLandmark> = pred
        .landmarks
        .iter()
        .map(|d| GuideLandmark {
            name: d.name.to_string(),
            position: d.position,
            confidence: d.confidence,
        })
        .collect();
    let lms = guide.unwrap_or(&detected);
    let input = FitInput {
        mesh,
        metres_per_unit,
        up: seg.frame.up,
        front: seg.frame.front,
        landmarks: lms,
    };
    let fitted = fitter.fit(&input, opts)?;
    if fitted.residuals.body_uncovered > 0.2 {
        warnings.push(format!(
            "{:.0}% of the fitted body is more than 30 mm from the scan (holes or missing parts): landmarks there are the model's guess",
            fitted.residuals.body_uncovered * 100.0
        ));
    }
    let mm = metres_per_unit * 1000.0;
    let landmarks = project_landmarks(&fitter.fm, &fitted, mesh)
        .into_iter()
        .map(|p| Detection {
            name: fitter.fm.landmarks[p.index].name,
            point: p.point,
            position: p.position,
            vertex: mesh.nearest_corner(&p.point),
            confidence: confidence(p.distance * mm),
        })
        .collect();
    Ok(ScanFit {
        fitted,
        landmarks,
        frame: (seg.frame.up, seg.frame.front),
        warnings,
        detector_seconds,
    })
}

/// The `fit` landmarker: landmarks read off the body model fitted to the scan.
pub struct FitLandmarker {
    fitter: Fitter<'static>,
    opts: FitOptions,
}

impl FitLandmarker {
    /// The landmarker on the built-in body model.
    ///
    /// # Errors
    /// As [`builtin_model`].
    pub fn builtin() -> Result<FitLandmarker> {
        let opts = FitOptions::default();
        let fm = FitModel::new(builtin_model()?)?;
        Ok(FitLandmarker {
            fitter: Fitter::new(fm, &opts),
            opts,
        })
    }

    /// The fitter.
    pub fn fitter(&self) -> &Fitter<'static> {
        &self.fitter
    }
}

fn units_of(mesh: &Mesh) -> bodymark_landmark::Result<f64> {
    let g = bodymark_mesh::orient::guess_frame(mesh).units;
    match g.units.to_metres() {
        Some(m) if g.confidence >= 0.5 && g.units != Units::Unknown => Ok(m),
        _ => Err(bodymark_landmark::Error::Input(format!(
            "cannot tell the mesh's units from its size (best guess '{}'); the fit needs them",
            g.units.as_str()
        ))),
    }
}

impl Landmarker for FitLandmarker {
    fn method(&self) -> &'static str {
        "fit"
    }

    fn landmarks(&self) -> Vec<&'static str> {
        self.fitter.fm.landmarks.iter().map(|l| l.name).collect()
    }

    fn predict(&self, mesh: &Mesh) -> bodymark_landmark::Result<Prediction> {
        let m = units_of(mesh)?;
        let t = Instant::now();
        let f = fit_scan(&self.fitter, mesh, m, None, &self.opts).map_err(|e| match e {
            Error::Detector(d) => d,
            other => bodymark_landmark::Error::Input(other.to_string()),
        })?;
        let total = t.elapsed().as_secs_f64();
        let mut timings = vec![StageTime {
            stage: "detector".into(),
            seconds: f.detector_seconds,
        }];
        timings.extend(f.fitted.timings.iter().map(|(s, x)| StageTime {
            stage: format!("fit: {s}"),
            seconds: *x,
        }));
        timings.push(StageTime {
            stage: "total".into(),
            seconds: total,
        });
        Ok(Prediction {
            landmarks: f.landmarks,
            warnings: f.warnings,
            timings,
        })
    }

    fn to_model(&self) -> bodymark_landmark::Result<ModelFile> {
        Err(bodymark_landmark::Error::Unsupported {
            method: "fit".into(),
            what: "saving a model (it is the body model itself, read from the assets)".into(),
        })
    }
}
