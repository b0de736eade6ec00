//! `detect`: choose a landmarker and build the `.landmarks.json` document of one mesh.

use anyhow::{bail, Context};
use bodymark_data::format::LandmarkFile;
use bodymark_landmark::{Landmarker, ModelFile};
use bodymark_mesh::{Mesh, Units};
use std::path::{Path, PathBuf};

/// The landmarker to run and a description of where it came from.
pub struct Chosen {
    /// The landmarker.
    pub landmarker: Box<dyn Landmarker>,
    /// Where it came from, recorded as `model` in the outputs.
    pub source: String,
    /// The model file's absolute path (`--model`), recorded in the outputs so that `eval`
    /// can tell when it scores the model's training data.
    pub model_file: Option<PathBuf>,
    /// A warning for the user (a baseline chosen because no trained model is built in).
    pub warning: Option<String>,
}

/// Pick the landmarker: `model`, else `method`'s built-in model, else the default (`phds`
/// when built in, else the first method with a built-in model).
///
/// # Errors
/// An unreadable model file, an unknown method, or a method without a built-in model.
pub fn choose(model: Option<&Path>, method: Option<&str>) -> anyhow::Result<Chosen> {
    if let Some(path) = model {
        let file = ModelFile::read(path)?;
        let landmarker = bodymark_landmark::load_model(&file)
            .with_context(|| format!("loading the model {}", path.display()))?;
        return Ok(Chosen {
            source: path.display().to_string(),
            landmarker,
            model_file: path.canonicalize().ok(),
            warning: None,
        });
    }
    if method == Some("fit") {
        return Ok(Chosen {
            landmarker: Box::new(bodymark_fit::FitLandmarker::builtin()?),
            source: "fit (the body model fitted to the scan)".to_string(),
            model_file: None,
            warning: None,
        });
    }
    if let Some(name) = method {
        let m = bodymark_landmark::method(name)?;
        let Some(builtin) = m.builtin else {
            bail!(
                "method '{name}' has no built-in model: train one with `bodymark train --method {name} --data DIR -o model.bmm` and pass --model model.bmm"
            );
        };
        return Ok(Chosen {
            landmarker: builtin()?,
            source: format!("{name} (built-in)"),
            model_file: None,
            warning: None,
        });
    }
    let preferred = bodymark_landmark::METHODS
        .iter()
        .find(|m| m.name == "phds" && m.builtin.is_some())
        .or_else(|| {
            bodymark_landmark::METHODS
                .iter()
                .find(|m| m.builtin.is_some())
        });
    let Some(m) = preferred else {
        bail!("this build has no built-in model: pass --model F (train one with `bodymark train`)");
    };
    let warning = (m.name.starts_with("random") || m.name.starts_with("template")).then(|| {
        format!(
            "no trained default model in this build; using the '{}' baseline, whose landmarks are not meaningful. Pass --model F from `bodymark train`.",
            m.name
        )
    });
    let b = m.builtin.expect("filtered on builtin");
    Ok(Chosen {
        landmarker: b()?,
        source: format!("{} (built-in)", m.name),
        model_file: None,
        warning,
    })
}

/// Run `chosen` on `mesh` (named `name` in the document, `label` in messages) and build its `.landmarks.json`
/// document: only the landmarks of `only` when given, the units given or else guessed when
/// the guess is confident, and `read_seconds` as the first stage time when the mesh was read
/// from a file.
///
/// # Errors
/// When the landmarker refuses the mesh (its message, prefixed by `label`).
pub fn detect(
    mesh: &Mesh,
    name: &str,
    label: &str,
    chosen: &Chosen,
    only: Option<&[&'static str]>,
    units: Units,
    read_seconds: Option<f64>,
) -> anyhow::Result<LandmarkFile> {
    let pred = chosen
        .landmarker
        .predict(mesh)
        .with_context(|| format!("{label}: landmark detection failed"))?;
    Ok(finish(pred, mesh, name, chosen, only, units, read_seconds))
}

/// [`detect`] with several landmarkers on one mesh, the scan prepared once
/// ([`bodymark_landmark::PreparedBody`]: working mesh, segments, frame, eigenpairs) for every
/// method whose preparation the shared one serves (the union of their needs at one working
/// resolution, e.g. `phds,kcca`); a method that needs another resolution, or none, works on
/// the mesh alone. One result per landmarker, in order: one method's refusal does not stop
/// the others.
///
/// # Errors
/// Per landmarker, as [`detect`]; the shared preparation's failure is every sharing method's.
pub fn detect_many(
    mesh: &Mesh,
    name: &str,
    label: &str,
    chosen: &[Chosen],
    only: Option<&[&'static str]>,
    units: Units,
    read_seconds: Option<f64>,
) -> Vec<anyhow::Result<LandmarkFile>> {
    // The union of the preparations at the first method's working resolution.
    let mut shared: Option<bodymark_landmark::PrepareOptions> = None;
    for c in chosen {
        if let Some(p) = c.landmarker.preparation() {
            shared = match shared {
                None => Some(p),
                Some(s) => Some(s.union(&p).unwrap_or(s)),
            };
        }
    }
    let body = shared.map(|opts| bodymark_landmark::PreparedBody::new(mesh, opts));
    chosen
        .iter()
        .map(|c| {
            let serves = match (&body, c.landmarker.preparation()) {
                (Some(Ok(b)), Some(need)) => b.options.serves(&need).then_some(b),
                _ => None,
            };
            let pred = match (serves, &body, c.landmarker.preparation()) {
                (Some(b), _, _) => c.landmarker.predict_prepared(b),
                (None, Some(Err(e)), Some(need)) if shared.is_some_and(|s| s.serves(&need)) => {
                    Err(bodymark_landmark::Error::Input(e.to_string()))
                }
                _ => c.landmarker.predict(mesh),
            }
            .with_context(|| {
                format!(
                    "{label}: landmark detection failed ({})",
                    c.landmarker.method()
                )
            })?;
            Ok(finish(pred, mesh, name, c, only, units, read_seconds))
        })
        .collect()
}

/// A prediction as its `.landmarks.json` document (see [`detect`]).
fn finish(
    mut pred: bodymark_landmark::Prediction,
    mesh: &Mesh,
    name: &str,
    chosen: &Chosen,
    only: Option<&[&'static str]>,
    units: Units,
    read_seconds: Option<f64>,
) -> LandmarkFile {
    if let Some(only) = only {
        pred.landmarks.retain(|d| only.contains(&d.name));
    }
    let hidden = not_visible(&mut pred, mesh);
    if let Some(s) = read_seconds {
        pred.timings.insert(
            0,
            bodymark_landmark::StageTime {
                stage: "read".into(),
                seconds: s,
            },
        );
    }
    let (units, guessed) = crate::units::units_or_unknown(mesh, units);
    let mut file = pred.to_landmark_file(name, units, chosen.landmarker.method());
    if guessed {
        file.extra
            .insert("units_guessed".into(), serde_json::json!(true));
    }
    file.extra
        .insert("model".into(), serde_json::json!(chosen.source));
    if let Some(p) = &chosen.model_file {
        file.extra.insert(
            "model_file".into(),
            serde_json::json!(p.display().to_string()),
        );
    }
    if !hidden.is_empty() {
        file.extra.insert(
            "not_visible".into(),
            serde_json::Value::Array(
                hidden
                    .iter()
                    .map(|(n, d)| serde_json::json!({"name": n, "off_scan": d}))
                    .collect(),
            ),
        );
    }
    file.extra
        .insert("bodymark_version".into(), serde_json::json!(crate::VERSION));
    file
}

/// How far from the scan, as a share of its bounding-box diagonal, a method's point may be
/// before its landmark counts as not seen: 2% (about 4 cm on an adult), beyond the few mm a
/// working mesh differs from its scan and the caps of the small holes a booth scanner leaves.
pub const NOT_VISIBLE_FRACTION: f64 = 0.02;

/// Take out of `pred` the landmarks the method placed over a hole of the scan (farther than
/// [`NOT_VISIBLE_FRACTION`] of the diagonal from it: on the cap of a missing back, a missing
/// head), with a warning, and return their names and distances. A partial scan thus gets the
/// landmarks that are on it and a list of those that are not, never a guess on the wrong
/// side of a hole.
fn not_visible(pred: &mut bodymark_landmark::Prediction, mesh: &Mesh) -> Vec<(&'static str, f64)> {
    let Some(bb) = mesh.bounding_box() else {
        return Vec::new();
    };
    let limit = NOT_VISIBLE_FRACTION * bb.diagonal();
    for d in &pred.landmarks {
        log::debug!(
            "{}: {:.4} from the scan (limit {limit:.4})",
            d.name,
            d.off_surface
        );
    }
    let hidden: Vec<(&'static str, f64)> = pred
        .landmarks
        .iter()
        .filter(|d| d.off_surface > limit)
        .map(|d| (d.name, d.off_surface))
        .collect();
    if !hidden.is_empty() {
        pred.landmarks.retain(|d| d.off_surface <= limit);
        pred.warnings.push(format!(
            "not visible: {} ({}) fell over holes of the scan, farther than {:.3} units from it; they are listed under not_visible, not guessed",
            hidden.len(),
            hidden.iter().map(|h| h.0).collect::<Vec<_>>().join(", "),
            limit
        ));
    }
    hidden
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_landmark::{Detection, Prediction};
    use bodymark_mesh::{shapes, SurfacePoint};

    #[test]
    fn landmarks_far_over_holes_are_listed_not_kept() {
        let mesh = shapes::icosphere(1.0, 2);
        let limit = NOT_VISIBLE_FRACTION * mesh.bounding_box().unwrap().diagonal();
        let at = |name, off| Detection {
            name,
            point: SurfacePoint {
                face: 0,
                bary: [1.0, 0.0, 0.0],
            },
            position: mesh.positions[mesh.faces[0][0] as usize],
            vertex: mesh.faces[0][0],
            confidence: 0.9,
            off_surface: off,
        };
        let mut pred = Prediction {
            landmarks: vec![
                at("head_top", 0.0),
                at("neck_back", 2.0 * limit),
                at("crotch", 0.5 * limit),
            ],
            ..Default::default()
        };
        let hidden = not_visible(&mut pred, &mesh);
        assert_eq!(
            hidden.iter().map(|h| h.0).collect::<Vec<_>>(),
            ["neck_back"]
        );
        let kept: Vec<&str> = pred.landmarks.iter().map(|d| d.name).collect();
        assert_eq!(kept, ["head_top", "crotch"]);
        assert!(pred
            .warnings
            .iter()
            .any(|w| w.contains("not visible") && w.contains("neck_back")));
        // Nothing over a hole: nothing changes.
        let before = pred.clone();
        assert!(not_visible(&mut pred, &mesh).is_empty());
        assert_eq!(pred, before);
    }
}
