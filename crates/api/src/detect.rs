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
/// resolution and hole filling, e.g. `phds,kcca`); a method that needs another, or none, works on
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
    let mut hidden: Vec<serde_json::Value> = not_visible(&mut pred, mesh)
        .into_iter()
        .map(|(n, d)| serde_json::json!({"name": n, "reason": "over a hole of the scan", "off_scan": d}))
        .collect();
    hidden.extend(
        single_view(&mut pred, mesh)
            .into_iter()
            .map(|(n, c)| serde_json::json!({"name": n, "reason": "faces away from the single view", "facing": c})),
    );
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
        file.extra
            .insert("not_visible".into(), serde_json::Value::Array(hidden));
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

/// How open a scan must be to count as seen from one side: the length of its area-weighted
/// mean face normal, 0 for a closed surface, about 0.5 for a front-only depth scan of a body
/// (a booth scan with its soles, crotch and armpits missing stays under 0.1).
pub const SINGLE_VIEW_OPENNESS: f64 = 0.3;

/// On a single-view scan, a landmark counts as seen when its canonical normal
/// ([`bodymark_data::catalog::canonical_normal`], in the frame its own landmarks give) faces
/// the camera by at least this cosine.
pub const FACING_COSINE: f64 = 0.4;

/// Take out of `pred`, on a scan seen from one side (a front-only or back-only depth scan), the
/// landmarks whose surface faces away from that side, with a warning; return their names and
/// how much they face the camera. The camera's side is the scan's mean face normal; the body's
/// frame comes from the landmarks (up from the feet to the head top, left from the right
/// acromion or hip to the left one). Nothing changes on a closed or booth scan.
fn single_view(pred: &mut bodymark_landmark::Prediction, mesh: &Mesh) -> Vec<(&'static str, f64)> {
    use bodymark_mesh::DVec3;
    let (mut sum, mut area) = (DVec3::ZERO, 0.0);
    for f in 0..mesh.face_count() {
        let [a, b, c] = mesh.triangle(f);
        let cr = (b - a).cross(c - a);
        if cr.is_finite() {
            sum += cr * 0.5;
            area += cr.length() * 0.5;
        }
    }
    if area.is_nan() || area <= 0.0 || sum.length() / area < SINGLE_VIEW_OPENNESS {
        return Vec::new();
    }
    // The faces' winding says which way the camera is (the scan's outward normals face it).
    let camera = sum.normalize();
    let at = |n: &str| pred.get(n).map(|d| d.position);
    let mean = |names: &[&str]| {
        let p: Vec<DVec3> = names.iter().filter_map(|n| at(n)).collect();
        (!p.is_empty()).then(|| p.iter().sum::<DVec3>() / p.len() as f64)
    };
    let pair = |l: &str, r: &str| Some(at(l)? - at(r)?);
    let frame = (|| {
        let up = (at("head_top")?
            - mean(&["toe_l", "toe_r", "heel_l", "heel_r", "ankle_l", "ankle_r"])?)
        .try_normalize()?;
        let lr = pair("acromion_l", "acromion_r")
            .or_else(|| pair("hip_l", "hip_r"))
            .or_else(|| pair("ear_l", "ear_r"))?;
        let left = (lr - up * lr.dot(up)).try_normalize()?;
        Some((left, left.cross(up), up))
    })();
    let Some((mut left, mut front, up)) = frame else {
        pred.warnings.push(
            "the scan looks seen from one side only, but its landmarks give no body frame: which landmarks it shows is not known".into(),
        );
        return Vec::new();
    };
    // Which side the camera is on, from the shape alone (a half shell can fool the
    // detector's sides): seen from the front, the feet reach far towards the camera beyond
    // the shins (the toes); seen from the back, the heels do not pass the calves.
    if let Some(seen_from_front) = toes_towards(mesh, camera, up) {
        if seen_from_front != (camera.dot(front) >= 0.0) {
            left = -left;
            front = -front;
        }
    }
    let facing = |name: &str| {
        bodymark_data::catalog::canonical_normal(name)
            .map(|n| (left * n[0] + front * n[1] + up * n[2]).dot(camera))
    };
    let hidden: Vec<(&'static str, f64)> = pred
        .landmarks
        .iter()
        .filter_map(|d| {
            facing(d.name)
                .filter(|&c| c < FACING_COSINE)
                .map(|c| (d.name, c))
        })
        .collect();
    if !hidden.is_empty() {
        pred.landmarks
            .retain(|d| facing(d.name).is_none_or(|c| c >= FACING_COSINE));
        let side = if camera.dot(front) >= 0.0 {
            "front"
        } else {
            "back"
        };
        pred.warnings.push(format!(
            "a single-view scan (from the {side}): {} landmark(s) on surfaces facing away from it are listed under not_visible, not guessed: {}",
            hidden.len(),
            hidden.iter().map(|h| h.0).collect::<Vec<_>>().join(", ")
        ));
    }
    hidden
}

/// Whether the feet of `mesh` reach towards `camera` beyond its shins by more than 3% of
/// the height (toes seen from the front), or not (heels seen from the back); `None` when the
/// slices are empty.
fn toes_towards(
    mesh: &Mesh,
    camera: bodymark_mesh::DVec3,
    up: bodymark_mesh::DVec3,
) -> Option<bool> {
    let heights: Vec<f64> = mesh.positions.iter().map(|p| p.dot(up)).collect();
    let (lo, hi) = heights
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &h| {
            (a.min(h), b.max(h))
        });
    let tall = hi - lo;
    if tall.is_nan() || tall <= 0.0 {
        return None;
    }
    let reach = |from: f64, to: f64| {
        mesh.positions
            .iter()
            .zip(&heights)
            .filter(|(_, &h)| h >= lo + from * tall && h <= lo + to * tall)
            .map(|(p, _)| p.dot(camera))
            .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x))))
    };
    let feet = reach(0.0, 0.06)?;
    let shins = reach(0.15, 0.25)?;
    Some(feet - shins > 0.03 * tall)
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
