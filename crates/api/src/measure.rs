//! `measure`: the measurement sheet of a body, on the scan itself or on the fitted body.

use anyhow::{bail, Context};
use bodymark_data::format::{LandmarkFile, MeasurementFile, MeasurementRecord};
use bodymark_measure::{BodyInput, InputLandmark, MeasureOptions, Sheet};
use bodymark_mesh::{DVec3, Mesh, Units};
use std::collections::BTreeMap;
use std::time::Instant;

/// What the tapes go around.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum On {
    /// The scan itself (holes are bridged by the tape, or closed for volumes).
    #[default]
    Scan,
    /// The body model fitted to the scan: closed and complete.
    Fitted,
    /// The scan, with the fitted body's landmarks and parts, and the fitted body's surface
    /// under the scan's holes for the tapes ([`bodymark_measure::Support`]); the scan's
    /// noise is taken off against the fitted body first ([`bodymark_measure::denoise`]) unless
    /// [`measure`] is told not to.
    Combined,
}

/// One mesh measured.
pub struct Measured {
    /// The measurement document (`NAME.measurements.json`).
    pub file: MeasurementFile,
    /// The sheet, with the tape paths.
    pub sheet: Sheet,
    /// The fitted body the tapes went around ([`On::Fitted`]), else `None` (the scan).
    pub body: Option<Mesh>,
    /// The body frame's up direction.
    pub up: DVec3,
    /// The body frame's front direction.
    pub front: DVec3,
}

/// Parts14 labels of the input vertices from labels on the working mesh (the label of the
/// closest working-surface point's nearest corner).
fn labels_to_input(input: &Mesh, working: &Mesh, labels: &[i32]) -> Vec<i32> {
    use rayon::prelude::*;
    let bvh = bodymark_mesh::bvh::Bvh::new(working);
    input
        .positions
        .par_iter()
        .map(|&x| match bvh.try_closest_point(x) {
            Some(h) => labels[working.nearest_corner(&h.point) as usize],
            None => -1,
        })
        .collect()
}

/// Measure `mesh` (named `name` in the document, `label` in messages): from the landmarks
/// of `landmarks` (a file and its label) when given, else the built-in detector's; only the
/// measurements of `only` when given. `denoise` turns [`On::Combined`]'s noise filter on (the
/// scan's vertex-to-vertex deviation from the fitted body taken off where it exceeds a clean
/// scan's, [`bodymark_measure::denoise`]); it does nothing in the other modes.
///
/// # Errors
/// Units that cannot be told, landmarks in other units, a mesh that cannot be segmented,
/// detected or fitted, or an unknown measurement name.
#[allow(clippy::too_many_arguments)]
pub fn measure(
    mesh: &Mesh,
    name: &str,
    label: &str,
    landmarks: Option<(&LandmarkFile, &str)>,
    units: Option<Units>,
    only: Option<&[String]>,
    on: On,
    denoise: bool,
) -> anyhow::Result<Measured> {
    let t0 = Instant::now();
    let (units, metres, guessed) = crate::units_for(mesh, label, units)?;
    let scale = metres * 1000.0;
    if on != On::Scan {
        return measure_fitted(
            mesh,
            name,
            label,
            landmarks,
            (units, guessed),
            scale,
            only,
            (on == On::Combined, denoise),
            t0,
        );
    }
    let mut warnings: Vec<String> = Vec::new();
    let (lms, parts, up, front, source) = if let Some((lf, lp)) = landmarks {
        crate::units::check_landmark_units(lf, lp, units)?;
        let seg = bodymark_segment::Segmenter::default_model()?
            .segment(mesh)
            .with_context(|| format!("segmenting {label}"))?;
        warnings.extend(seg.warnings.iter().map(|w| w.to_string()));
        let lms: Vec<InputLandmark> = lf
            .landmarks
            .iter()
            .map(|l| InputLandmark {
                name: l.name.clone(),
                position: DVec3::from_array(l.position),
                confidence: l.confidence.unwrap_or(1.0),
            })
            .collect();
        (
            lms,
            seg.parts14,
            seg.frame.up,
            seg.frame.front,
            lp.to_string(),
        )
    } else {
        let phds = bodymark_landmark::phds::builtin_phds()?;
        // the landmarks as `bodymark detect` finds them (on a holed scan, from the open and the
        // hole-capped scan), the parts from the open scan's segmentation
        let (pred, seg) = bodymark_landmark::PreparedBody::new(mesh, phds.prepare_options())
            .and_then(|body| {
                let pred = phds.predict_open_and_capped(&body)?;
                Ok((pred, body.segmentation))
            })
            .with_context(|| format!("finding the landmarks of {label}"))?;
        warnings.extend(pred.warnings.iter().cloned());
        let parts = labels_to_input(mesh, &seg.working.mesh, &seg.working.parts14);
        (
            input_landmarks(&pred.landmarks),
            parts,
            seg.frame.up,
            seg.frame.front,
            "phds (built-in)".to_string(),
        )
    };
    let t_prep = t0.elapsed().as_secs_f64();
    let input = BodyInput {
        mesh,
        mm_per_unit: scale,
        up,
        front,
        parts14: &parts,
        landmarks: &lms,
        support: None,
    };
    let (sheet, t_measure) = take_sheet(&input, label, only)?;
    warnings.extend(sheet.warnings.iter().cloned());
    let mut extra = BTreeMap::new();
    extra.insert("landmarks_from".into(), serde_json::json!(source));
    hole_fill_extra(&sheet, &mut extra);
    extra.insert(
        "timings_s".into(),
        serde_json::json!({"landmarks_and_segments": t_prep, "measure": t_measure}),
    );
    let file = sheet_file(name, units, guessed, &warnings, &sheet, extra);
    Ok(Measured {
        file,
        sheet,
        body: None,
        up,
        front,
    })
}

/// The sheet of a body, and the seconds it took.
fn take_sheet(
    input: &BodyInput,
    label: &str,
    only: Option<&[String]>,
) -> anyhow::Result<(Sheet, f64)> {
    let t = Instant::now();
    let opts = MeasureOptions {
        only: only.map(|o| o.to_vec()),
        ..Default::default()
    };
    let sheet =
        bodymark_measure::measure(input, &opts).map_err(|e| anyhow::anyhow!("{label}: {e}"))?;
    Ok((sheet, t.elapsed().as_secs_f64()))
}

/// Measure the body model fitted to the scan, or (`combined`) the scan with the fitted body's
/// landmarks and parts and the fitted surface under its holes.
#[allow(clippy::too_many_arguments)]
fn measure_fitted(
    mesh: &Mesh,
    name: &str,
    label: &str,
    landmarks: Option<(&LandmarkFile, &str)>,
    (units, guessed): (Units, bool),
    mm_per_unit: f64,
    only: Option<&[String]>,
    (combined, denoise): (bool, bool),
    t0: Instant,
) -> anyhow::Result<Measured> {
    let opts = bodymark_fit::FitOptions::default();
    let fitter = crate::fit::fitter()?;
    let guide = landmarks
        .map(|(lf, lp)| crate::fit::guide_from(lf, lp, units))
        .transpose()?;
    let f = bodymark_fit::fit_scan(fitter, mesh, mm_per_unit / 1000.0, guide.as_deref(), &opts)
        .with_context(|| format!("{label}: cannot fit the body model"))?;
    let body = f.fitted.mesh.clone();
    let body_parts = fitter.fm.skin_parts14();
    let (lms, scan_parts): (Vec<InputLandmark>, Vec<i32>) = if combined {
        // the fit landmarker's landmarks (on the scan; over a hole, the fitted body's point)
        // and every scan vertex labelled by the fitted body's part nearest to it: the
        // segments the body model defines, as the true measurements use them
        (
            input_landmarks(&f.landmarks),
            labels_to_input(mesh, &body, &body_parts),
        )
    } else {
        let lms = fitter
            .fm
            .landmarks
            .iter()
            .map(|l| InputLandmark {
                name: l.name.to_string(),
                position: body.point_at(&l.point),
                confidence: 1.0,
            })
            .collect();
        (lms, Vec::new())
    };
    let t_prep = t0.elapsed().as_secs_f64();
    let (up, front) = f.frame;
    // the scan's noise taken off against the fitted body before the tapes and the area
    let t_denoise = Instant::now();
    let denoised = (combined && denoise).then(|| {
        bodymark_measure::denoise::denoise_against(
            mesh,
            &body,
            mm_per_unit,
            &bodymark_measure::denoise::DenoiseOptions::default(),
        )
    });
    let t_denoise = t_denoise.elapsed().as_secs_f64();
    let input = if combined {
        BodyInput {
            mesh: denoised.as_ref().map_or(mesh, |d| &d.mesh),
            mm_per_unit,
            up,
            front,
            parts14: &scan_parts,
            landmarks: &lms,
            support: Some(bodymark_measure::Support {
                mesh: &body,
                parts14: &body_parts,
            }),
        }
    } else {
        BodyInput {
            mesh: &body,
            mm_per_unit,
            up,
            front,
            parts14: &body_parts,
            landmarks: &lms,
            support: None,
        }
    };
    let (sheet, t_measure) = take_sheet(&input, label, only)?;
    let mut warnings = f.warnings.clone();
    warnings.extend(sheet.warnings.iter().cloned());
    let r = &f.fitted.residuals;
    let mut extra = BTreeMap::new();
    let (on, from) = if combined {
        (
            "scan, with the fitted body under its holes",
            "bodymark fit (detect --method fit)",
        )
    } else {
        ("fitted body", "the fitted body (bodymark fit)")
    };
    extra.insert("measured_on".into(), serde_json::json!(on));
    extra.insert("landmarks_from".into(), serde_json::json!(from));
    extra.insert("fit_residuals".into(), serde_json::json!(r));
    if combined {
        hole_fill_extra(&sheet, &mut extra);
    }
    if let Some(d) = &denoised {
        extra.insert(
            "denoised".into(),
            serde_json::json!({
                "against": "the fitted body",
                "vertices_usable": d.usable,
                "vertices_moved": d.moved,
                "rms_move_mm": d.rms_move_mm,
                "rms_residual_mm_before": d.rms_residual_mm.0,
                "rms_residual_mm_after": d.rms_residual_mm.1,
                "detail_rms_mm": d.detail_rms_mm,
                "noise_estimate_mm": d.noise_mm,
                "detail_kept": d.detail_kept,
                "allowed_detail_rms_mm": d.allowed_mm,
                "mean_edge_mm": d.mean_edge_mm,
            }),
        );
    }
    extra.insert(
        "timings_s".into(),
        serde_json::json!({"fit": t_prep, "denoise": t_denoise, "measure": t_measure}),
    );
    let file = sheet_file(name, units, guessed, &warnings, &sheet, extra);
    Ok(Measured {
        file,
        sheet,
        body: (!combined).then_some(body),
        up,
        front,
    })
}

/// The landmarks a detector or the fit landmarker placed, as the measuring reads them.
fn input_landmarks(ds: &[bodymark_landmark::Detection]) -> Vec<InputLandmark> {
    ds.iter()
        .map(|d| InputLandmark {
            name: d.name.to_string(),
            position: d.position,
            confidence: d.confidence,
        })
        .collect()
}

/// The holes the sheet filled before volume and area, into the document's extra fields.
fn hole_fill_extra(sheet: &Sheet, extra: &mut BTreeMap<String, serde_json::Value>) {
    extra.insert("holes_filled".into(), serde_json::json!(sheet.holes_filled));
    extra.insert(
        "filled_area_m2".into(),
        serde_json::json!(sheet.filled_area_m2),
    );
}

/// The measurement file of a sheet: `extra` plus the units guess and the warnings.
fn sheet_file(
    name: &str,
    units: Units,
    guessed: bool,
    warnings: &[String],
    sheet: &Sheet,
    mut extra: BTreeMap<String, serde_json::Value>,
) -> MeasurementFile {
    if guessed {
        extra.insert("units_guessed".into(), serde_json::json!(true));
    }
    if !warnings.is_empty() {
        extra.insert("warnings".into(), serde_json::json!(warnings));
    }
    if let Some(m) = &sheet.cylinder_model {
        let segs: Vec<serde_json::Value> = m
            .segments
            .iter()
            .map(|s| {
                serde_json::json!({"name": s.name, "volume_l": s.volume_l,
                    "bspline_volume_l": s.bspline_volume_l, "filled_share": s.filled_share})
            })
            .collect();
        extra.insert(
            "deformed_cylinders".into(),
            serde_json::json!({"volume_l": m.volume_l, "bspline_volume_l": m.bspline_volume_l,
                "filled_share": m.filled_share, "segments": segs}),
        );
    }
    MeasurementFile {
        mesh: name.to_string(),
        units,
        bodymark_version: crate::VERSION.to_string(),
        measurements: sheet.measurements.iter().map(record).collect(),
        extra,
    }
}

fn record(m: &bodymark_measure::Measurement) -> MeasurementRecord {
    MeasurementRecord {
        name: m.def.name.to_string(),
        value: m.value,
        unit: m.def.unit.to_string(),
        definition: m.def.definition(),
        landmarks: m.def.landmarks.iter().map(|s| s.to_string()).collect(),
        confidence: m.confidence,
        warnings: m.warnings.clone(),
        path: (!m.path.is_empty()).then(|| m.path.iter().map(|p| p.to_array()).collect()),
    }
}

/// Check measurement names against the catalog.
///
/// # Errors
/// The first unknown name.
pub fn check_names(only: &[String]) -> anyhow::Result<()> {
    for n in only {
        if bodymark_data::measurements::measurement(n).is_none() {
            bail!("unknown measurement '{n}'; `bodymark methods --measurements` lists them");
        }
    }
    Ok(())
}
