//! The `fit` landmarker and the one-call scan fit: default detector → body frame and guide
//! landmarks → [`Fitter::fit`] → the 44 landmarks of the fitted body, projected onto the scan.

use crate::fitter::{project_landmarks, FitInput, FitOptions, Fitted, Fitter, GuideLandmark};
use crate::kinematics::FitModel;
use crate::{Error, Result};
use bodymark_landmark::{Detection, Landmarker, ModelFile, Prediction, StageTime};
use bodymark_mesh::{DVec3, Mesh};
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
    /// Landmarks taken from the detector because the fitted body misses the scan there.
    pub from_detector: Vec<&'static str>,
    /// The body frame the fit started from: `(up, front)`.
    pub frame: (DVec3, DVec3),
    /// Warnings of the detector and of the fit.
    pub warnings: Vec<String>,
    /// Seconds of the detector that started the fit.
    pub detector_seconds: f64,
}

/// Landmarks taken from the detector where the scan is complete: the extremities, which the
/// detector finds as geodesic extremities more exactly than the fitted hands and feet (on
/// SHREC'07, fingertips 0.013–0.021 vs 0.029–0.054 of the diameter, toes 0.007–0.008 vs
/// 0.009–0.051; the same on the synthetic sets with all poses).
pub const DETECTOR_LANDMARKS: [&str; 6] = [
    "fingertip_l",
    "fingertip_r",
    "toe_l",
    "toe_r",
    "heel_l",
    "heel_r",
];

/// An extremity from the detector and one from the fit further apart than this (mm) disagree.
pub const AGREE_MM: f64 = 50.0;

/// A detector landmark further than this from the fitted body (mm) lies on a part of the scan
/// the fit missed (SHREC'07: 10, 15, 20 mm and never give 0.0205, 0.0207, 0.0207 and 0.0213
/// of the diameter).
pub const MISSED_MM: f64 = 10.0;

/// A fitted landmark further than this from the scan (mm) is over a hole.
pub const OFF_SCAN_MM: f64 = 20.0;

/// Confidence of a fitted landmark from its distance to the scan (mm): 1 on the surface,
/// 0.37 at 10 mm (over a hole the fitted body is a guess).
fn confidence(distance_mm: f64) -> f64 {
    (-(distance_mm / 10.0).powi(2)).exp()
}

/// The fit from the capped start is replaced by the one from the open start when its
/// shape-and-pose fit stays this many times further from the scan ([`fit_distance`]).
pub const RESTART_RATIO: f64 = 1.25;

/// How far the shape-and-pose fit stays from the scan (mm): the mean of both directions'
/// distances.
fn fit_distance(f: &Fitted) -> f64 {
    0.5 * (f.residuals_blend.scan_to_body_mean_mm + f.residuals_blend.body_to_scan_mean_mm)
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
    let phds = bodymark_landmark::phds::builtin_phds()?;
    // rims as the fitter sees them: vertices of edges with one face
    let rim_vertices = bodymark_mesh::topology::Topology::new(mesh).boundary_vertices();
    let holed = guide.is_none() && rim_vertices.iter().any(|&r| r);
    // a landmark at a hole's rim stands for one inside the hole, where the detector cannot
    // see (on a cap it is moved to the rim): the fit does not start from it
    let usable = |pred: &Prediction| -> Vec<GuideLandmark> {
        pred.landmarks
            .iter()
            .filter(|d| {
                !rim_vertices
                    .get(d.vertex as usize)
                    .copied()
                    .unwrap_or(false)
            })
            .map(|d| GuideLandmark {
                name: d.name.to_string(),
                position: d.position,
                confidence: d.confidence,
            })
            .collect()
    };
    let t = Instant::now();
    let (open, open_seg) = phds.predict_with_segmentation(mesh)?;
    let open_guide = usable(&open);
    let fit_from = |guide_lms: &[GuideLandmark], seg: &bodymark_segment::Segmentation| {
        let input = FitInput {
            mesh,
            metres_per_unit,
            up: seg.frame.up,
            front: seg.frame.front,
            landmarks: guide.unwrap_or(guide_lms),
        };
        fitter.fit(&input, opts)
    };
    let mut extra_warnings = Vec::new();
    let (pred, seg, fitted, detector_seconds) = if holed {
        // Holes mislead the detector, and capping them misleads it the other way (on 30
        // synthetic bodies with 6-camera holes the pelvis landmarks came out 5–14 mm too
        // high on the open scan and 10–20 mm too low on the capped one, and with the crotch
        // hidden the surface fit does not correct them): the fit starts from the midpoint of
        // the two (the landmarks the capped scan gives; those only the open scan gives are
        // left out), and the capped scan's detection gives the frame and, below, the
        // extremities. A start can still leave the fit in a local minimum far from the scan,
        // so the scan is also fitted from the open detection, and that fit is kept when the
        // first one stays clearly further from the scan ([`RESTART_RATIO`]).
        let capped = phds.predict_with_segmentation_filled(mesh, true);
        let detector_seconds = t.elapsed().as_secs_f64();
        let from_capped = capped.map(|(capped, seg)| {
            let mut mid = usable(&capped);
            for g in &mut mid {
                if let Some(o) = open_guide.iter().find(|o| o.name == g.name) {
                    g.position = (g.position + o.position) * 0.5;
                    g.confidence = g.confidence.min(o.confidence);
                }
            }
            let fitted = fit_from(&mid, &seg);
            (capped, seg, fitted)
        });
        let from_open = fit_from(&open_guide, &open_seg);
        match (from_capped, from_open) {
            (Ok((capped, seg, Ok(a))), Ok(b)) => {
                if fit_distance(&a) > RESTART_RATIO * fit_distance(&b) {
                    log::info!(
                        "fit: the fit from the open scan's detection is closer to the scan ({:.2} vs {:.2} mm): kept",
                        fit_distance(&b),
                        fit_distance(&a)
                    );
                    (open, open_seg, b, detector_seconds)
                } else {
                    extra_warnings = open.warnings.clone();
                    (capped, seg, a, detector_seconds)
                }
            }
            (Ok((capped, seg, Ok(a))), Err(e)) => {
                log::info!("fit: the fit from the open scan's detection failed: {e}");
                extra_warnings = open.warnings.clone();
                (capped, seg, a, detector_seconds)
            }
            (Ok((_, _, Err(e))), Ok(b)) => {
                log::info!("fit: the fit from the hole-capped start failed: {e}");
                (open, open_seg, b, detector_seconds)
            }
            (Err(e), Ok(b)) => {
                log::info!("fit: the detector on the hole-capped scan failed: {e}");
                (open, open_seg, b, detector_seconds)
            }
            (_, Err(e)) => return Err(e),
        }
    } else {
        let detector_seconds = t.elapsed().as_secs_f64();
        let fitted = fit_from(&open_guide, &open_seg)?;
        (open, open_seg, fitted, detector_seconds)
    };
    let mut warnings = pred.warnings.clone();
    for w in extra_warnings {
        if !warnings.contains(&w) {
            warnings.push(w);
        }
    }
    if fitted.residuals.body_uncovered > 0.2 {
        warnings.push(format!(
            "{:.0}% of the fitted body is more than 30 mm from the scan (holes or missing parts): landmarks there are the model's guess",
            fitted.residuals.body_uncovered * 100.0
        ));
    }
    let fm = &fitter.fm;
    let at_bound: Vec<&str> = (0..crate::kinematics::MACRO.len())
        // gender is 0 or 1 for most bodies: not a sign of a body outside the model
        .filter(|&k| fm.shape_names[k] != "gender")
        .filter(|&k| {
            let v = fitted.state.shape[k];
            v <= fm.shape_lo[k] + 1e-6 || v >= fm.shape_hi[k] - 1e-6
        })
        .map(|k| fm.shape_names[k].as_str())
        .collect();
    if !at_bound.is_empty() {
        let verb = if at_bound.len() == 1 { "is" } else { "are" };
        warnings.push(format!(
            "the fitted {} {verb} at the end of the body model's range: the body is outside the model there, and the per-vertex offsets carry the difference",
            at_bound.join(", ")
        ));
    }
    let mm = metres_per_unit * 1000.0;
    // Where the detector's landmark lies on a part of the scan that the fitted body does not
    // reach (a limb the fit missed), the detector's landmark is kept.
    let body = fitter.fm.model.skin.mesh(fitted.vertices.clone());
    let bvh = bodymark_mesh::bvh::Bvh::new(&body);
    let rim = &rim_vertices;
    let centre = body.positions.iter().sum::<DVec3>() / body.positions.len().max(1) as f64;
    let far: Vec<bool> = {
        use rayon::prelude::*;
        mesh.positions
            .par_iter()
            .map(|&x| bvh.closest_point(x).distance * mm > MISSED_MM)
            .collect()
    };
    // the detector's landmark is on scan the body misses: at least 20 scan vertices within
    // 30 mm of it, most of them more than MISSED_MM from the fitted body (a piece of debris
    // is not enough)
    let missed = |x: DVec3| {
        let r = 0.03 / metres_per_unit;
        let (mut n, mut f) = (0usize, 0usize);
        for (p, &fa) in mesh.positions.iter().zip(&far) {
            if p.distance_squared(x) <= r * r {
                n += 1;
                f += usize::from(fa);
            }
        }
        f >= 20 && 2 * f >= n
    };
    let mut from_detector = Vec::new();
    let mut over_holes = Vec::new();
    let landmarks: Vec<Detection> = project_landmarks(&fitter.fm, &fitted, mesh)
        .into_iter()
        .map(|p| {
            let name = fitter.fm.landmarks[p.index].name;
            if let Some(d) = pred.get(name) {
                // an extremity from the detector where the two agree (the detector refines
                // it); where they do not, the more distal of the two (an extremity is the
                // point of the limb furthest from the body's centre)
                if DETECTOR_LANDMARKS.contains(&name) && p.distance * mm <= MISSED_MM {
                    let agree = d.position.distance(p.position) * mm <= AGREE_MM;
                    if agree || d.position.distance(centre) > p.position.distance(centre) {
                        return d.clone();
                    }
                }
                if missed(d.position) {
                    from_detector.push(name);
                    return Detection {
                        confidence: d.confidence * 0.8,
                        ..d.clone()
                    };
                }
            }
            let off_scan = p.distance * mm > OFF_SCAN_MM;
            if off_scan {
                // off the scan: over a hole when the closest scan point is on a hole's rim,
                // else the fitted body is wrong there and the detector's landmark is kept
                let tri = mesh.faces[p.point.face as usize];
                if !tri.iter().any(|&v| rim[v as usize]) {
                    if let Some(d) = pred.get(name) {
                        from_detector.push(name);
                        return Detection {
                            confidence: d.confidence * 0.8,
                            ..d.clone()
                        };
                    }
                }
                over_holes.push(name);
            }
            Detection {
                name,
                point: p.point,
                // over a hole, the fitted body's own point (the scan has none there)
                position: if off_scan { p.fitted } else { p.position },
                vertex: mesh.nearest_corner(&p.point),
                confidence: confidence(p.distance * mm),
                // Over a hole it is the fitted body's own point, not a guess: kept.
                off_surface: 0.0,
            }
        })
        .collect();
    if !over_holes.is_empty() {
        warnings.push(format!(
            "{} over holes of the scan: their positions are the fitted body's, off the scan's surface, at low confidence",
            over_holes.join(", ")
        ));
    }
    if !from_detector.is_empty() {
        warnings.push(format!(
            "the fitted body misses the scan at {} (more than {MISSED_MM:.0} mm away): the detector's landmarks are kept there",
            from_detector.join(", ")
        ));
    }
    Ok(ScanFit {
        fitted,
        landmarks,
        from_detector,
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
    match bodymark_mesh::orient::confident_units(mesh).map(|u| (u, u.to_metres())) {
        Ok((_, Some(m))) => Ok(m),
        Ok((u, None)) | Err(u) => Err(bodymark_landmark::Error::Input(format!(
            "cannot tell the mesh's units from its size (best guess '{}'); the fit needs them",
            u.as_str()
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
