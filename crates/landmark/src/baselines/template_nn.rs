//! `template-nn`: rigidly align a labelled template by principal axes and take, for each
//! template landmark, the nearest point of the input surface.
//!
//! The baseline a real method must clearly beat: it knows what a body looks like on average
//! and where the landmarks sit on it, but nothing about pose or shape.
//!
//! **Training.** Each training body is centred on its surface centroid, rotated into the
//! principal axes of its surface (exact area moments of the triangles) and scaled by `√area`,
//! then sampled (area-uniform points). The reference body is the
//! medoid of the first `reference_pool` bodies under the fit score below. Every body is then
//! aligned onto the reference by a least-squares rigid fit of the landmarks they share (so
//! left and right never mix; the best of the 24 axis rotations of the surface when fewer than
//! three are shared), and the template keeps the reference's points plus, for every landmark, the mean of
//! its aligned positions over the training bodies (`template = "mean"`, the default) or the
//! reference body's own position (`template = "medoid"`).
//!
//! **Prediction.** The input is put in its own principal frame the same way; of the 24
//! rotations that map principal axes onto principal axes (all sign flips and orderings —
//! everything principal axes cannot tell apart), the one with the best fit is kept; each
//! template landmark is mapped back and snapped to the closest point of the input surface.
//!
//! The fit score is the symmetric mean nearest-neighbour distance between the two point sets
//! (chamfer distance), in units of `√area`. Principal axes follow Hotelling (1933); ICP is Besl
//! & McKay (1992) with Horn's (1987) closed-form rotation, on the 90% closest pairs.
//! Confidence is `1 − fit / 0.1`, clamped to `[0, 1]`: a rough indication of how well the
//! whole body matched, the same for every landmark.

use super::frame::{axis_rotations, horn_rigid, sample_surface, Frame, KdTree};
use crate::model::{decode_payload, encode_payload};
use crate::{
    Detection, Error, Landmarker, ModelFile, Prediction, Result, StageTime, TrainOptions,
    TrainingSummary,
};
use bodymark_data::catalog;
use bodymark_data::dataset::Dataset;
use bodymark_data::format::LandmarkFile;
use bodymark_mesh::bvh::Bvh;
use bodymark_mesh::{DMat3, DVec3, Mesh};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// The method name.
pub const NAME: &str = "template-nn";
const VERSION: u32 = 1;

/// Settings of `template-nn` (`--set key=value` for `bodymark train`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TemplateSettings {
    /// Surface points per body for the alignment (default 1000).
    pub samples: usize,
    /// ICP iterations after the axis choice (default 0: principal axes only).
    pub icp: usize,
    /// `mean` (default): landmark positions averaged over the aligned training bodies;
    /// `medoid`: the reference body's own landmarks.
    pub template: String,
    /// How many training bodies are candidates for the reference (default 12).
    pub reference_pool: usize,
}

impl Default for TemplateSettings {
    fn default() -> Self {
        TemplateSettings {
            samples: 1000,
            icp: 0,
            template: "mean".into(),
            reference_pool: 12,
        }
    }
}

impl TemplateSettings {
    /// Read settings from `--set` values, rejecting unknown keys and bad values.
    ///
    /// # Errors
    /// [`Error::Training`] naming the key and the accepted values.
    pub fn from_options(options: &TrainOptions) -> Result<Self> {
        let mut s = TemplateSettings::default();
        let count = |k: &str, v: &serde_json::Value, min: u64| -> Result<usize> {
            v.as_u64()
                .filter(|&n| n >= min)
                .map(|n| n as usize)
                .ok_or_else(|| {
                    Error::Training(format!(
                        "template-nn setting '{k}' must be an integer >= {min}, not {v}"
                    ))
                })
        };
        for (k, v) in &options.settings {
            match k.as_str() {
                "samples" => s.samples = count(k, v, 50)?,
                "icp" => s.icp = count(k, v, 0)?,
                "reference_pool" => s.reference_pool = count(k, v, 1)?,
                "template" => match v.as_str() {
                    Some(t @ ("mean" | "medoid")) => s.template = t.to_string(),
                    _ => {
                        return Err(Error::Training(format!(
                            "template-nn setting 'template' must be 'mean' or 'medoid', not {v}"
                        )))
                    }
                },
                other => {
                    return Err(Error::Training(format!(
                        "unknown template-nn setting '{other}'; known: samples, icp, template, reference_pool"
                    )))
                }
            }
        }
        Ok(s)
    }
}

#[derive(Serialize, Deserialize)]
struct Payload {
    settings: TemplateSettings,
    seed: u64,
    reference: String,
    points: Vec<[f64; 3]>,
    landmarks: Vec<(String, [f64; 3])>,
}

/// A body in its own principal frame.
struct Body {
    stem: String,
    points: Vec<DVec3>,
    tree: KdTree,
    landmarks: Vec<(&'static str, DVec3)>,
}

/// A rigid map in canonical space, `x ↦ R·x + t`.
#[derive(Debug, Clone, Copy)]
struct Rigid {
    r: DMat3,
    t: DVec3,
}

impl Rigid {
    fn apply(&self, x: DVec3) -> DVec3 {
        self.r * x + self.t
    }
    fn inverse_apply(&self, y: DVec3) -> DVec3 {
        self.r.transpose() * (y - self.t)
    }
}

/// Symmetric mean nearest-neighbour distance between `T(src)` and `dst`.
fn chamfer(src: &[DVec3], src_tree: &KdTree, dst: &[DVec3], dst_tree: &KdTree, t: &Rigid) -> f64 {
    let mean = |v: &mut dyn Iterator<Item = f64>, n: usize| v.sum::<f64>() / n.max(1) as f64;
    let a = mean(
        &mut src
            .iter()
            .map(|p| dst_tree.nearest(t.apply(*p)).map_or(0.0, |x| x.1.sqrt())),
        src.len(),
    );
    let b = mean(
        &mut dst.iter().map(|q| {
            src_tree
                .nearest(t.inverse_apply(*q))
                .map_or(0.0, |x| x.1.sqrt())
        }),
        dst.len(),
    );
    0.5 * (a + b)
}

/// The best map of `src` onto `dst` among the 24 axis rotations, refined by `icp` ICP
/// iterations. Returns the map, its fit and the fit of the runner-up rotation.
fn best_fit(
    src: &[DVec3],
    src_tree: &KdTree,
    dst: &[DVec3],
    dst_tree: &KdTree,
    icp: usize,
) -> (Rigid, f64, f64) {
    // Screen the 24 rotations on a prefix of the points (the samples are in random order,
    // so a prefix is a random subset), then score the three best on all of them.
    const SCREEN: usize = 250;
    let (ss, ds) = (&src[..src.len().min(SCREEN)], &dst[..dst.len().min(SCREEN)]);
    let mut fits: Vec<(f64, Rigid)> = axis_rotations()
        .into_iter()
        .map(|r| {
            let t = Rigid { r, t: DVec3::ZERO };
            (chamfer(ss, src_tree, ds, dst_tree, &t), t)
        })
        .collect();
    fits.sort_by(|a, b| a.0.total_cmp(&b.0));
    fits.truncate(3);
    for f in &mut fits {
        f.0 = chamfer(src, src_tree, dst, dst_tree, &f.1);
    }
    fits.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut best, mut map) = fits[0];
    let runner_up = fits.get(1).map_or(f64::INFINITY, |f| f.0);
    for _ in 0..icp {
        // Pairs: each source point with its nearest target, closest 90% kept.
        let mut pairs: Vec<(f64, DVec3, DVec3)> = src
            .iter()
            .filter_map(|p| {
                let (i, d2) = dst_tree.nearest(map.apply(*p))?;
                Some((d2, *p, dst[i]))
            })
            .collect();
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
        pairs.truncate((pairs.len() * 9).div_ceil(10));
        let (s, d): (Vec<DVec3>, Vec<DVec3>) = pairs.iter().map(|x| (x.1, x.2)).unzip();
        let (r, t) = horn_rigid(&s, &d);
        let next = Rigid { r, t };
        let fit = chamfer(src, src_tree, dst, dst_tree, &next);
        if fit >= best * (1.0 - 1e-9) {
            break;
        }
        best = fit;
        map = next;
    }
    (map, best, runner_up)
}

/// The principal frame of a mesh from `n` sampled points, and the points in that frame.
fn canonical(mesh: &Mesh, n: usize, seed: u64) -> Option<(Frame, Vec<DVec3>)> {
    let pts = sample_surface(mesh, n, seed);
    if pts.len() < 4 {
        return None;
    }
    let frame = Frame::of_surface(mesh)?;
    let canon = pts.iter().map(|p| frame.to_canonical(*p)).collect();
    Some((frame, canon))
}

/// The `template-nn` baseline.
pub struct TemplateNn {
    settings: TemplateSettings,
    seed: u64,
    reference: String,
    points: Vec<DVec3>,
    tree: KdTree,
    landmarks: Vec<(&'static str, DVec3)>,
    training: TrainingSummary,
}

impl std::fmt::Debug for TemplateNn {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TemplateNn")
            .field("settings", &self.settings)
            .field("reference", &self.reference)
            .field("points", &self.points.len())
            .field("landmarks", &self.landmarks.len())
            .finish()
    }
}

impl TemplateNn {
    /// Train on meshes with ground truth, given in memory as `(stem, mesh, landmarks)`.
    ///
    /// # Errors
    /// [`Error::Training`] when no body has any of the requested landmarks, or for bad
    /// settings.
    pub fn train_on(
        bodies: &[(String, Mesh, LandmarkFile)],
        options: &TrainOptions,
    ) -> Result<TemplateNn> {
        let start = Instant::now();
        let settings = TemplateSettings::from_options(options)?;
        let wanted: Vec<&'static str> = options.landmarks.clone();
        let mut canon: Vec<Body> = bodies
            .par_iter()
            .enumerate()
            .filter_map(|(i, (stem, mesh, truth))| {
                let seed = options.seed ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
                let (frame, points) = canonical(mesh, settings.samples, seed)?;
                let landmarks: Vec<(&'static str, DVec3)> = wanted
                    .iter()
                    .filter_map(|&n| {
                        truth
                            .get(n)
                            .map(|r| (n, frame.to_canonical(DVec3::from_array(r.position))))
                    })
                    .collect();
                Some(Body {
                    stem: stem.clone(),
                    tree: KdTree::new(&points),
                    points,
                    landmarks,
                })
            })
            .collect();
        canon.retain(|b| !b.landmarks.is_empty());
        if canon.is_empty() {
            return Err(Error::Training(format!(
                "none of the {} training bodies has any of the {} requested landmarks (or a surface)",
                bodies.len(),
                wanted.len()
            )));
        }
        // The reference: the medoid of the first bodies under the fit score.
        let pool = canon.len().min(settings.reference_pool.max(1));
        let costs: Vec<f64> = (0..pool)
            .into_par_iter()
            .map(|i| {
                (0..pool)
                    .filter(|&j| j != i)
                    .map(|j| {
                        let (a, b) = (&canon[j], &canon[i]);
                        best_fit(&a.points, &a.tree, &b.points, &b.tree, 0).1
                    })
                    .sum()
            })
            .collect();
        let ref_i = (0..pool)
            .min_by(|&a, &b| costs[a].total_cmp(&costs[b]).then(a.cmp(&b)))
            .unwrap_or(0);
        let reference = &canon[ref_i];
        // Align every body onto the reference by its landmarks (Horn's least-squares rigid
        // fit on the landmarks both have, which knows left from right), falling back to the
        // best axis rotation of the surface when fewer than three landmarks are shared.
        let maps: Vec<Rigid> = canon
            .par_iter()
            .enumerate()
            .map(|(i, b)| {
                if i == ref_i {
                    return Rigid {
                        r: DMat3::IDENTITY,
                        t: DVec3::ZERO,
                    };
                }
                let (src, dst): (Vec<DVec3>, Vec<DVec3>) = b
                    .landmarks
                    .iter()
                    .filter_map(|(n, p)| {
                        reference
                            .landmarks
                            .iter()
                            .find(|(m, _)| m == n)
                            .map(|(_, q)| (*p, *q))
                    })
                    .unzip();
                if src.len() >= 3 {
                    let (r, t) = horn_rigid(&src, &dst);
                    Rigid { r, t }
                } else {
                    best_fit(
                        &b.points,
                        &b.tree,
                        &reference.points,
                        &reference.tree,
                        settings.icp,
                    )
                    .0
                }
            })
            .collect();
        let mut landmarks = Vec::new();
        let mut absent = Vec::new();
        for &name in &wanted {
            let pos: Vec<DVec3> = if settings.template == "medoid" {
                reference
                    .landmarks
                    .iter()
                    .filter(|(n, _)| *n == name)
                    .map(|(_, p)| *p)
                    .collect()
            } else {
                canon
                    .iter()
                    .zip(&maps)
                    .filter_map(|(b, m)| {
                        b.landmarks
                            .iter()
                            .find(|(n, _)| *n == name)
                            .map(|(_, p)| m.apply(*p))
                    })
                    .collect()
            };
            if pos.is_empty() {
                absent.push(name);
                continue;
            }
            landmarks.push((name, pos.iter().copied().sum::<DVec3>() / pos.len() as f64));
        }
        if !absent.is_empty() {
            log::info!(
                "template-nn: no training body has {} of the requested landmarks: {}",
                absent.len(),
                absent.join(", ")
            );
        }
        if landmarks.is_empty() {
            return Err(Error::Training(
                "the reference body has none of the requested landmarks; use template=mean".into(),
            ));
        }
        let subjects = bodies.len();
        Ok(TemplateNn {
            seed: options.seed,
            reference: reference.stem.clone(),
            points: reference.points.clone(),
            tree: KdTree::new(&reference.points),
            landmarks,
            training: TrainingSummary {
                dataset: String::new(),
                samples: bodies.len(),
                subjects,
                seed: options.seed,
                seconds: start.elapsed().as_secs_f64(),
            },
            settings,
        })
    }

    /// Train on a dataset directory (samples without ground truth are skipped).
    ///
    /// # Errors
    /// Mesh and sidecar errors naming the file; [`Error::Training`] as
    /// [`TemplateNn::train_on`].
    pub fn train(ds: &Dataset, options: &TrainOptions) -> Result<TemplateNn> {
        // Check the settings before reading any mesh.
        TemplateSettings::from_options(options)?;
        let bodies: Vec<(String, Mesh, LandmarkFile)> = ds
            .samples
            .par_iter()
            .filter_map(|s| match s.load_landmarks() {
                Ok(None) => None,
                Ok(Some(l)) => Some(s.load_mesh().map(|m| (s.stem.clone(), m, l))),
                Err(e) => Some(Err(e)),
            })
            .collect::<std::result::Result<_, _>>()?;
        if bodies.is_empty() {
            return Err(Error::Training(format!(
                "{}: no sample has ground-truth landmarks (NAME.landmarks.json)",
                ds.root.display()
            )));
        }
        let mut t = TemplateNn::train_on(&bodies, options)?;
        t.training.dataset = ds.name();
        t.training.subjects = ds.subjects().len();
        Ok(t)
    }

    /// Load from a model file.
    ///
    /// # Errors
    /// [`Error::Model`] when the file is not a `template-nn` model or is inconsistent.
    pub fn from_model(model: &ModelFile) -> Result<TemplateNn> {
        model.expect_method(NAME, VERSION)?;
        let p: Payload = decode_payload(&model.payload)?;
        let bad = |m: String| Error::Model {
            path: "<model>".into(),
            message: m,
        };
        if p.points.len() < 4 {
            return Err(bad("template-nn model has no template surface".into()));
        }
        let landmarks = p
            .landmarks
            .iter()
            .map(|(n, x)| {
                catalog::landmark(n)
                    .map(|d| (d.name, DVec3::from_array(*x)))
                    .ok_or_else(|| bad(format!("unknown landmark '{n}' in a template-nn model")))
            })
            .collect::<Result<Vec<_>>>()?;
        let points: Vec<DVec3> = p.points.iter().map(|x| DVec3::from_array(*x)).collect();
        Ok(TemplateNn {
            tree: KdTree::new(&points),
            points,
            landmarks,
            seed: p.seed,
            reference: p.reference,
            settings: p.settings,
            training: model.header.training.clone(),
        })
    }

    /// The stem of the training body used as the reference shape.
    pub fn reference(&self) -> &str {
        &self.reference
    }
}

impl Landmarker for TemplateNn {
    fn method(&self) -> &'static str {
        NAME
    }

    fn landmarks(&self) -> Vec<&'static str> {
        self.landmarks.iter().map(|(n, _)| *n).collect()
    }

    fn predict(&self, mesh: &Mesh) -> Result<Prediction> {
        let t0 = Instant::now();
        let seed = self.seed ^ 0x5EED;
        let (frame, points) = canonical(mesh, self.settings.samples, seed).ok_or_else(|| {
            Error::Input("the mesh has no surface area: nothing to align the template to".into())
        })?;
        let tree = KdTree::new(&points);
        let t1 = Instant::now();
        let (map, fit, runner_up) =
            best_fit(&points, &tree, &self.points, &self.tree, self.settings.icp);
        let t2 = Instant::now();
        let bvh = Bvh::new(mesh);
        let confidence = (1.0 - fit / 0.1).clamp(0.0, 1.0);
        let landmarks = self
            .landmarks
            .iter()
            .filter_map(|&(name, t)| {
                let world = frame.to_world(map.inverse_apply(t));
                let hit = bvh.try_closest_point(world)?;
                Some(Detection {
                    name,
                    point: hit.point,
                    position: hit.position,
                    vertex: mesh.nearest_corner(&hit.point),
                    confidence,
                    off_surface: 0.0,
                })
            })
            .collect();
        let mut warnings = Vec::new();
        if runner_up < fit * 1.05 {
            warnings.push(format!(
                "orientation is ambiguous (two axis choices fit within 5%: {fit:.4} vs {runner_up:.4}): left/right or front/back may be swapped"
            ));
        }
        if fit > 0.1 {
            warnings.push(format!(
                "the template fits poorly (mean distance {fit:.3} of √area): is this a whole body?"
            ));
        }
        let t3 = Instant::now();
        Ok(Prediction {
            landmarks,
            warnings,
            timings: vec![
                StageTime {
                    stage: "sample".into(),
                    seconds: (t1 - t0).as_secs_f64(),
                },
                StageTime {
                    stage: "align".into(),
                    seconds: (t2 - t1).as_secs_f64(),
                },
                StageTime {
                    stage: "project".into(),
                    seconds: (t3 - t2).as_secs_f64(),
                },
            ],
        })
    }

    fn to_model(&self) -> Result<ModelFile> {
        let names = self.landmarks();
        let payload = encode_payload(&Payload {
            settings: self.settings.clone(),
            seed: self.seed,
            reference: self.reference.clone(),
            points: self.points.iter().map(|p| p.to_array()).collect(),
            landmarks: self
                .landmarks
                .iter()
                .map(|(n, p)| (n.to_string(), p.to_array()))
                .collect(),
        })?;
        Ok(ModelFile::new(
            NAME,
            VERSION,
            &names,
            self.training.clone(),
            serde_json::to_value(&self.settings).unwrap_or_default(),
            payload,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_data::format::LandmarkRecord;
    use bodymark_mesh::{shapes, DQuat};
    use std::collections::BTreeMap;

    /// A lumpy "body": a box with a bump on its +x side and a smaller one on +y, so that
    /// every axis direction can be told apart; landmarks on the bumps and a corner.
    fn lumpy() -> (Mesh, LandmarkFile) {
        let mut m =
            shapes::subdivided_box(DVec3::new(-0.5, -0.3, -1.0), DVec3::new(0.5, 0.3, 1.0), 8);
        for p in &mut m.positions {
            let bump_x = (-((p.y).powi(2) + (p.z - 0.6).powi(2)) / 0.05).exp();
            let bump_y = (-((p.x + 0.2).powi(2) + (p.z + 0.5).powi(2)) / 0.04).exp();
            if p.x > 0.49 {
                p.x += 0.4 * bump_x;
            }
            if p.y > 0.29 {
                p.y += 0.25 * bump_y;
            }
        }
        let tip = m
            .positions
            .iter()
            .copied()
            .max_by(|a, b| a.x.total_cmp(&b.x))
            .unwrap();
        let nose = m
            .positions
            .iter()
            .copied()
            .max_by(|a, b| a.y.total_cmp(&b.y))
            .unwrap();
        let rec = |name: &str, p: DVec3| LandmarkRecord {
            name: name.into(),
            position: p.to_array(),
            vertex: None,
            confidence: None,
        };
        let lf = LandmarkFile {
            mesh: "lumpy.ply".into(),
            units: bodymark_mesh::Units::Metres,
            landmarks: vec![
                rec("fingertip_l", tip),
                rec("nose_tip", nose),
                rec("heel_r", DVec3::new(-0.5, -0.3, -1.0)),
            ],
            extra: BTreeMap::new(),
        };
        (m, lf)
    }

    fn options() -> TrainOptions {
        TrainOptions {
            landmarks: vec!["nose_tip", "fingertip_l", "heel_r"],
            ..Default::default()
        }
    }

    #[test]
    fn recovers_landmarks_on_a_moved_scaled_copy() {
        let (m, lf) = lumpy();
        let t = TemplateNn::train_on(&[("a".into(), m.clone(), lf.clone())], &options()).unwrap();
        assert_eq!(t.landmarks().len(), 3);
        // The same body, rotated, translated and in millimetres.
        let q = DQuat::from_euler(bodymark_mesh::glam::EulerRot::ZXY, 2.5, -0.7, 1.9);
        let shift = DVec3::new(300.0, -50.0, 1200.0);
        let mut moved = m.clone();
        moved.transform(DMat3::from_quat(q) * 1000.0, shift);
        let p = t.predict(&moved).unwrap();
        assert_eq!(p.landmarks.len(), 3);
        for d in &p.landmarks {
            let truth = q * DVec3::from_array(lf.get(d.name).unwrap().position) * 1000.0 + shift;
            let err = (d.position - truth).length();
            // Exact surface moments make the frames agree to rounding.
            assert!(err < 1e-6, "{}: {err} mm off", d.name);
            assert!((moved.point_at(&d.point) - d.position).length() < 1e-9);
            assert!(d.confidence > 0.5, "{}", d.confidence);
        }
        // Deterministic, and the model round-trips.
        assert_eq!(p.landmarks, t.predict(&moved).unwrap().landmarks);
        let model = t.to_model().unwrap();
        let back = TemplateNn::from_model(
            &ModelFile::from_bytes(&model.to_bytes(), std::path::Path::new("m")).unwrap(),
        )
        .unwrap();
        assert_eq!(back.predict(&moved).unwrap().landmarks, p.landmarks);
    }

    #[test]
    fn icp_and_medoid_settings_work_and_bad_settings_are_rejected() {
        let (m, lf) = lumpy();
        let mut o = options();
        o.settings.insert("icp".into(), serde_json::json!(10));
        o.settings
            .insert("template".into(), serde_json::json!("medoid"));
        let t = TemplateNn::train_on(&[("a".into(), m.clone(), lf.clone())], &o).unwrap();
        let p = t.predict(&m).unwrap();
        for d in &p.landmarks {
            let truth = DVec3::from_array(lf.get(d.name).unwrap().position);
            assert!((d.position - truth).length() < 0.06, "{}", d.name);
        }
        o.settings.insert("tempalte".into(), serde_json::json!("x"));
        let e = TemplateNn::train_on(&[("a".into(), m.clone(), lf.clone())], &o).unwrap_err();
        assert!(
            e.to_string()
                .contains("unknown template-nn setting 'tempalte'"),
            "{e}"
        );
        let mut o = options();
        o.settings.insert("samples".into(), serde_json::json!(3));
        assert!(TemplateNn::train_on(&[("a".into(), m, lf)], &o).is_err());
        let mut o = options();
        o.landmarks = vec!["knee_l"];
        let (m, lf) = lumpy();
        let e = TemplateNn::train_on(&[("a".into(), m, lf)], &o).unwrap_err();
        assert!(e.to_string().contains("requested landmarks"), "{e}");
    }
}
