//! Scoring one sample: the errors of a prediction against the ground truth on its mesh
//! (`docs/evaluation.md`, "Metrics").
//!
//! For every landmark present in the ground truth:
//! * **geodesic error** – the geodesic distance on the ground-truth mesh between the
//!   predicted point, projected onto the surface, and the ground-truth point (itself projected,
//!   since ground truth may sit a few mm off the surface); normalised by the mesh's geodesic
//!   diameter, and in millimetres when the units are known;
//! * **euclidean error** – the straight-line distance between the predicted and the
//!   ground-truth positions as given (no projection);
//! * **swap** – for a left/right landmark whose mirror is also in the ground truth: the
//!   prediction lies geodesically closer to the mirror's ground truth than to its own;
//! * **miss** – the prediction file has no such landmark (wrong at every PCK threshold).
//!
//! A prediction that lands on a part of the mesh not connected to its ground truth cannot be
//! measured along the surface; it is scored as *unreachable* with a geodesic error of one
//! diameter (normalised error 1), and counted separately.

use crate::geodesic::{GeodesicMethod, GeodesicOracle};
use crate::project::SurfaceProjector;
use crate::{Error, Result};
use bodymark_data::catalog;
use bodymark_data::format::LandmarkFile;
use bodymark_mesh::{DVec3, Mesh, Units};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// The errors of one placed landmark.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LandmarkError {
    /// Geodesic error in the mesh's units (one diameter when unreachable).
    pub geodesic: f64,
    /// Geodesic error divided by the geodesic diameter.
    pub geodesic_norm: f64,
    /// Euclidean error in the mesh's units.
    pub euclidean: f64,
    /// The prediction is on a part of the mesh not connected to the ground truth.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub unreachable: bool,
    /// For a left/right landmark with its mirror in the ground truth: whether the prediction
    /// is closer (geodesically) to the mirror's ground truth. `None` when not checkable.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub swapped: Option<bool>,
    /// How far the predicted position was from the surface before projection (mesh units).
    pub off_surface: f64,
}

/// The score of one ground-truth landmark on one sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LandmarkScore {
    /// Catalog name.
    pub name: String,
    /// The errors, or `None` for a miss (not in the prediction).
    pub error: Option<LandmarkError>,
}

/// The scores of one sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SampleScore {
    /// Sample stem.
    pub stem: String,
    /// Units of the ground truth (lengths below are in these units).
    pub units: Units,
    /// Geodesic diameter of the ground-truth mesh, in its units.
    pub diameter: f64,
    /// One entry per ground-truth landmark that was scored, in catalog order.
    pub landmarks: Vec<LandmarkScore>,
    /// Per-stage prediction time of this sample, seconds (from the prediction file).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub timings: Vec<(String, f64)>,
    /// Things the user should know (no prediction file, units mismatch, …).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
}

impl SampleScore {
    /// Millimetres per mesh unit, when the units are known.
    pub fn mm_per_unit(&self) -> Option<f64> {
        self.units.to_metres().map(|m| m * 1000.0)
    }
}

/// Options for scoring.
#[derive(Debug, Clone, Default)]
pub struct ScoreOptions {
    /// Geodesic solver.
    pub geodesic: GeodesicMethod,
    /// Units to assume for the ground truth when its file says `unknown` (or to override it).
    pub units: Option<Units>,
}

/// Everything about one ground-truth mesh that scoring needs, built once and reused for
/// every prediction of that mesh (several models, several folds).
pub struct TruthMesh<'m> {
    mesh: &'m Mesh,
    stem: String,
    units: Units,
    solver: Box<dyn GeodesicOracle + 'm>,
    projector: SurfaceProjector,
    /// Ground-truth landmarks (name → projected surface point and original position).
    points: HashMap<&'static str, (bodymark_mesh::SurfacePoint, DVec3)>,
    diameter: f64,
    warnings: Vec<String>,
}

impl<'m> TruthMesh<'m> {
    /// Prepare scoring on `mesh` against `truth`, restricted to the landmarks `names`
    /// (catalog names; those the truth lacks are not scored).
    ///
    /// # Errors
    /// [`Error::Geometry`] when the mesh has no faces or no measurable diameter.
    pub fn new(
        stem: &str,
        mesh: &'m Mesh,
        truth: &'m LandmarkFile,
        names: &[&'static str],
        options: &ScoreOptions,
    ) -> Result<TruthMesh<'m>> {
        let ctx = |message: String| Error::Geometry {
            context: format!("sample '{stem}'"),
            message,
        };
        if mesh.is_empty() {
            return Err(ctx("the ground-truth mesh has no faces".into()));
        }
        let solver = options.geodesic.build(mesh)?;
        let projector = SurfaceProjector::new(mesh);
        let diameter = solver.diameter()?;
        if !(diameter > 0.0 && diameter.is_finite()) {
            return Err(ctx(format!(
                "the geodesic diameter of the mesh is {diameter}: is it degenerate?"
            )));
        }
        let units = match (truth.units, options.units) {
            (_, Some(u)) => u,
            (u, None) => u,
        };
        let mut warnings = Vec::new();
        let mut points = HashMap::new();
        for &name in names {
            let Some(rec) = truth.get(name) else {
                continue;
            };
            let p = DVec3::from_array(rec.position);
            let proj = projector
                .project(p)
                .ok_or_else(|| ctx("the mesh has no faces".into()))?;
            if proj.distance > 0.01 * diameter {
                warnings.push(format!(
                    "ground truth '{name}' is {:.3} diameters off the surface; check the file",
                    proj.distance / diameter
                ));
            }
            points.insert(name, (proj.point, p));
        }
        Ok(TruthMesh {
            mesh,
            stem: stem.to_string(),
            units,
            solver,
            projector,
            points,
            diameter,
            warnings,
        })
    }

    /// The geodesic diameter (mesh units).
    pub fn diameter(&self) -> f64 {
        self.diameter
    }

    /// The mesh.
    pub fn mesh(&self) -> &Mesh {
        self.mesh
    }

    /// One line describing the geodesic method, for reports.
    pub fn geodesic_description(&self) -> String {
        self.solver.description()
    }

    /// Score a prediction (`None`: no prediction file, every landmark a miss).
    ///
    /// Prediction positions in other known units than the truth are converted; when one side
    /// says `unknown` they are taken to be in the truth's units.
    ///
    /// # Errors
    /// Geodesic query errors (which indicate a bug rather than bad input).
    pub fn score(&self, prediction: Option<&LandmarkFile>) -> Result<SampleScore> {
        let mut warnings = self.warnings.clone();
        let scale = match prediction {
            Some(p) => match (p.units.to_metres(), self.units.to_metres()) {
                (Some(pu), Some(tu)) if (pu - tu).abs() > 1e-15 => {
                    warnings.push(format!(
                        "prediction is in {} and the ground truth in {}: converted",
                        p.units, self.units
                    ));
                    pu / tu
                }
                _ => 1.0,
            },
            None => {
                warnings.push("no prediction file: every landmark is a miss".to_string());
                1.0
            }
        };
        let mut landmarks = Vec::new();
        let mut ordered: Vec<&'static str> = self.points.keys().copied().collect();
        ordered.sort_by_key(|n| catalog::landmark_index(n));
        for name in ordered {
            let (truth_sp, truth_pos) = self.points[name];
            let pred = prediction.and_then(|p| p.get(name));
            let Some(rec) = pred else {
                landmarks.push(LandmarkScore {
                    name: name.to_string(),
                    error: None,
                });
                continue;
            };
            let pos = DVec3::from_array(rec.position) * scale;
            let proj = self
                .projector
                .project(pos)
                .ok_or_else(|| Error::Invalid("the mesh has no faces".into()))?;
            let mirror = catalog::mirror_name(name).and_then(|m| self.points.get(m));
            let mut targets = vec![truth_sp];
            if let Some((msp, _)) = mirror {
                targets.push(*msp);
            }
            let d = self.solver.distances(&proj.point, &targets)?;
            let unreachable = !d[0].is_finite();
            let geodesic = if unreachable { self.diameter } else { d[0] };
            let swapped = mirror.map(|_| d[1] < d[0]);
            landmarks.push(LandmarkScore {
                name: name.to_string(),
                error: Some(LandmarkError {
                    geodesic,
                    geodesic_norm: geodesic / self.diameter,
                    euclidean: (pos - truth_pos).length(),
                    unreachable,
                    swapped,
                    off_surface: proj.distance,
                }),
            });
        }
        let timings = prediction
            .and_then(|p| p.extra.get("timings_s"))
            .and_then(|t| t.as_object())
            .map(|o| {
                o.iter()
                    .filter_map(|(k, v)| v.as_f64().map(|s| (k.clone(), s)))
                    .collect()
            })
            .unwrap_or_default();
        Ok(SampleScore {
            stem: self.stem.clone(),
            units: self.units,
            diameter: self.diameter,
            landmarks,
            timings,
            warnings,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surface_walk::SurfaceWalker;
    use bodymark_data::format::LandmarkRecord;
    use bodymark_mesh::{shapes, SurfacePoint};
    use std::collections::BTreeMap;

    fn file(units: Units, lms: &[(&str, DVec3)]) -> LandmarkFile {
        LandmarkFile {
            mesh: "m.ply".into(),
            units,
            landmarks: lms
                .iter()
                .map(|(n, p)| LandmarkRecord {
                    name: n.to_string(),
                    position: p.to_array(),
                    vertex: None,
                    confidence: None,
                })
                .collect(),
            extra: BTreeMap::new(),
        }
    }

    fn names() -> Vec<&'static str> {
        catalog::LANDMARKS.iter().map(|d| d.name).collect()
    }

    #[test]
    fn sphere_error_is_the_great_circle_distance() {
        let r = 0.9;
        let m = shapes::icosphere(r, 4);
        let dirs = [
            ("head_top", DVec3::Z),
            ("knee_l", DVec3::new(1.0, 0.2, -0.3).normalize()),
            ("knee_r", DVec3::new(-1.0, 0.2, -0.3).normalize()),
            ("navel", DVec3::new(0.1, -1.0, 0.2).normalize()),
        ];
        let truth = file(
            Units::Metres,
            &dirs.iter().map(|(n, d)| (*n, *d * r)).collect::<Vec<_>>(),
        );
        // Predictions rotated about different axes by known angles.
        let angles = [0.3, 0.05, 0.7, 1.4];
        let axes = [
            DVec3::X,
            DVec3::Z,
            DVec3::Y,
            DVec3::new(1.0, 1.0, 0.0).normalize(),
        ];
        let pred_pts: Vec<(&str, DVec3)> = dirs
            .iter()
            .zip(angles.iter().zip(axes))
            .map(|((n, d), (a, ax))| (*n, bodymark_mesh::DQuat::from_axis_angle(ax, *a) * *d * r))
            .collect();
        let pred = file(Units::Metres, &pred_pts);
        let tm = TruthMesh::new("s", &m, &truth, &names(), &ScoreOptions::default()).unwrap();
        let s = tm.score(Some(&pred)).unwrap();
        assert_eq!(s.landmarks.len(), 4);
        for l in &s.landmarks {
            let e = l.error.unwrap();
            let (_, d) = dirs.iter().find(|(n, _)| *n == l.name).unwrap();
            let (_, p) = pred_pts.iter().find(|(n, _)| *n == l.name).unwrap();
            let gc = r * d.dot(p.normalize()).clamp(-1.0, 1.0).acos();
            assert!(
                (e.geodesic - gc).abs() <= 0.01 * gc,
                "{}: {} vs great circle {gc}",
                l.name,
                e.geodesic
            );
            assert!((e.euclidean - (*d * r - *p).length()).abs() < 1e-12);
        }
        assert!((s.diameter - std::f64::consts::PI * r).abs() < 0.01 * std::f64::consts::PI * r);
        assert_eq!(s.mm_per_unit(), Some(1000.0));
    }

    #[test]
    fn identical_prediction_scores_zero_and_misses_are_misses() {
        let m = shapes::icosphere(1.0, 3);
        let truth = file(
            Units::Millimetres,
            &[
                ("head_top", m.positions[0]),
                ("toe_l", m.positions[100]),
                ("toe_r", m.positions[200]),
            ],
        );
        let tm = TruthMesh::new("s", &m, &truth, &names(), &ScoreOptions::default()).unwrap();
        let s = tm.score(Some(&truth)).unwrap();
        for l in &s.landmarks {
            let e = l.error.unwrap();
            assert_eq!(e.geodesic, 0.0, "{}", l.name);
            assert_eq!(e.euclidean, 0.0);
            assert!(e.off_surface < 1e-12);
        }
        assert_eq!(s.landmarks[1].error.unwrap().swapped, Some(false));
        let partial = file(Units::Millimetres, &[("head_top", m.positions[0])]);
        let s = tm.score(Some(&partial)).unwrap();
        assert!(s.landmarks.iter().filter(|l| l.error.is_none()).count() == 2);
        let s = tm.score(None).unwrap();
        assert!(s.landmarks.iter().all(|l| l.error.is_none()));
        assert!(s.warnings.iter().any(|w| w.contains("no prediction")));
        // A landmark set restricts what is scored.
        let only = TruthMesh::new("s", &m, &truth, &["toe_l"], &ScoreOptions::default()).unwrap();
        assert_eq!(only.score(Some(&truth)).unwrap().landmarks.len(), 1);
    }

    #[test]
    fn swapped_pair_is_a_swap() {
        let m = shapes::icosphere(1.0, 3);
        let (l, r) = (DVec3::new(1.0, 0.0, -0.2), DVec3::new(-1.0, 0.0, -0.2));
        let truth = file(Units::Metres, &[("knee_l", l), ("knee_r", r)]);
        let pred = file(Units::Metres, &[("knee_l", r), ("knee_r", l)]);
        let tm = TruthMesh::new("s", &m, &truth, &names(), &ScoreOptions::default()).unwrap();
        let s = tm.score(Some(&pred)).unwrap();
        assert!(s
            .landmarks
            .iter()
            .all(|x| x.error.unwrap().swapped == Some(true)));
        let s = tm.score(Some(&truth)).unwrap();
        assert!(s
            .landmarks
            .iter()
            .all(|x| x.error.unwrap().swapped == Some(false)));
    }

    #[test]
    fn units_are_converted_and_walked_offsets_are_recovered() {
        // A 2 m sphere in metres; predictions in millimetres moved 2 cm along the surface.
        let m = shapes::icosphere(1.0, 4);
        let walker = SurfaceWalker::new(&m);
        let mut truth_pts = Vec::new();
        let mut pred_pts = Vec::new();
        for (k, name) in ["head_top", "navel", "chin", "crotch"]
            .into_iter()
            .enumerate()
        {
            let sp = SurfacePoint {
                face: 700 * k as u32 + 13,
                bary: [0.2, 0.5, 0.3],
            };
            let p = m.point_at(&sp);
            let end = walker
                .walk(&sp, p.cross(DVec3::new(0.1, 0.7, 0.3)), 0.02)
                .unwrap();
            truth_pts.push((name, p));
            pred_pts.push((name, end.position * 1000.0));
        }
        let truth = file(Units::Metres, &truth_pts);
        let pred = file(Units::Millimetres, &pred_pts);
        let tm = TruthMesh::new("s", &m, &truth, &names(), &ScoreOptions::default()).unwrap();
        let s = tm.score(Some(&pred)).unwrap();
        assert!(s.warnings.iter().any(|w| w.contains("converted")));
        for l in &s.landmarks {
            let mm = l.error.unwrap().geodesic * s.mm_per_unit().unwrap();
            assert!((mm - 20.0).abs() < 0.05, "{}: {mm} mm", l.name);
        }
    }
}
