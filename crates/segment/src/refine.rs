//! Learned refinement of the body frame: a robust ridge regression from the shape of the
//! segmented torso, seen in the provisional frame of [`crate::frame::align`], to the
//! correction of that frame (up tilt along front and left, yaw about up).
//!
//! The provisional frame rests on boundary-curve centres (paper 000 §3.2). Where the scan
//! has holes around the hips and shoulders (occluded crotch, armpits, a folded lap) those
//! centres move by several centimetres and the up axis by 5–20°. The surface of the torso
//! between them is still mostly there: in the provisional frame, the torso is cut into
//! [`SLABS`] slabs along up, and each slab's mean, 5th and 95th percentile along front and
//! left (its centre, back, front and sides) together with the skeleton's neck, head, limb
//! directions and left–right axes make the feature vector (the pose and shape context that
//! tells how far the boundary centres sit from the joint centres, as hip-joint-centre
//! regressions do from pelvic landmarks in gait analysis, e.g. Bell, Pedersen & Brand 1990).
//!
//! The model is fitted on synthetic bodies, whose skeleton gives the truth (the
//! joint-centre frame of `bodymark_synth::SynthSample::torso_frame`), by ridge regression
//! on standardised features with Huber weights (iteratively reweighted least squares,
//! Huber 1964), and applied only within [`FrameRefiner::max_tilt_deg`] and
//! [`FrameRefiner::max_yaw_deg`]. The default model is embedded (`models/frame-refine.json`,
//! made by `models/train-frame-refine.sh`).

use crate::anatomy;
use crate::types::{BodyFrame, Skeleton};
use crate::{Error, Result};
use bodymark_mesh::{DVec3, Mesh};
use faer::prelude::Solve;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::OnceLock;

/// Slabs of the torso along up, from `SLAB_RANGE.0` to `SLAB_RANGE.1` in units of the
/// hip-mid → shoulder-mid distance, measured from the hip mid-point.
pub const SLABS: usize = 10;

/// Height range of the slabs (see [`SLABS`]).
pub const SLAB_RANGE: (f64, f64) = (-0.3, 1.3);

/// Format version of [`FrameRefiner`] files.
pub const REFINER_VERSION: u32 = 2;

/// Length of the feature vector of [`features`]: 6 per slab, neck and head tip (2 each),
/// thigh, shank and upper-arm directions per side (3 each), four left–right axes (2 each), two
/// feet (3 each).
pub const FEATURES: usize = 6 * SLABS + 4 + 18 + 8 + 6;

/// The embedded default refiner (see `crates/segment/models/README.md`).
static DEFAULT_REFINER: &str = include_str!("../models/frame-refine.json");

/// A fitted frame refinement: standardisation and ridge weights for the three corrections.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameRefiner {
    /// [`REFINER_VERSION`] of the file.
    pub version: u32,
    /// What it was fitted on (free text: data, seeds, command).
    pub provenance: String,
    /// Bodies used in the fit (after leaving out those with corrections beyond the limits).
    pub bodies: usize,
    /// Mean of each feature over the fitting bodies.
    pub mean: Vec<f64>,
    /// Standard deviation of each feature (plus 1e-9).
    pub scale: Vec<f64>,
    /// Intercepts of the three corrections (degrees): tilt towards front, tilt towards left,
    /// yaw from front towards left.
    pub intercept: [f64; 3],
    /// Weights, one row of three per standardised feature.
    pub weights: Vec<[f64; 3]>,
    /// Largest tilt correction applied (degrees); larger predictions leave the frame as it is.
    pub max_tilt_deg: f64,
    /// Largest yaw correction applied (degrees); larger predictions leave the front as it is.
    pub max_yaw_deg: f64,
}

/// Options of [`FrameRefiner::fit`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitOptions {
    /// Ridge penalty on the standardised weights (default 30).
    pub lambda: f64,
    /// Bodies whose true tilt correction exceeds this (degrees) are left out (default 15).
    pub max_tilt_deg: f64,
    /// Bodies whose true yaw correction exceeds this (degrees) are left out (default 30).
    pub max_yaw_deg: f64,
    /// Reweighting rounds (default 8).
    pub rounds: usize,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            lambda: 30.0,
            max_tilt_deg: 15.0,
            max_yaw_deg: 30.0,
            rounds: 8,
        }
    }
}

/// The three corrections (degrees) that take `frame` to the true frame `(up, front)`:
/// up's tilt towards `frame.front` and `frame.left`, and the yaw about `frame.up` from
/// `frame.front` to the true front (projected on the plane orthogonal to `frame.up`).
pub fn corrections(frame: &BodyFrame, true_up: DVec3, true_front: DVec3) -> Option<[f64; 3]> {
    let u = true_up.try_normalize()?;
    let d = u - frame.up;
    let f = (true_front - frame.up * true_front.dot(frame.up)).try_normalize()?;
    Some([
        d.dot(frame.front).to_degrees(),
        d.dot(frame.left).to_degrees(),
        f.dot(frame.left).atan2(f.dot(frame.front)).to_degrees(),
    ])
}

/// Accumulated torso vertices of one slab (area-weighted sums and the coordinates).
#[derive(Clone, Default)]
struct Slab {
    area: f64,
    front: f64,
    left: f64,
    fronts: Vec<f64>,
    lefts: Vec<f64>,
}

/// `q`-quantile of `v` (sorted in place) with linear interpolation between order statistics.
fn quantile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    let pos = q * (v.len() - 1) as f64;
    let (i, t) = (pos.floor() as usize, pos.fract());
    if i + 1 < v.len() {
        v[i] * (1.0 - t) + v[i + 1] * t
    } else {
        v[i]
    }
}

/// The feature vector of a segmented body (see the module documentation), or `None` without
/// both hips and both shoulders (or the neck) in `skeleton`. `labels8` are the working mesh's
/// `parts8` labels and `frame` the provisional frame, all in `mesh` coordinates. Invariant
/// under rigid motions and uniform scaling of the mesh, frame and skeleton together.
pub fn features(
    mesh: &Mesh,
    labels8: &[i32],
    skeleton: &Skeleton,
    frame: &BodyFrame,
) -> Option<Vec<f64>> {
    let j = |n: &str| skeleton.joint(n);
    let mid = |a: &str, b: &str| Some((j(a)? + j(b)?) * 0.5);
    let hip = mid("hip_l", "hip_r").or_else(|| j("waist"))?;
    let shoulder = mid("shoulder_l", "shoulder_r").or_else(|| j("neck"))?;
    let scale = (shoulder - hip).length();
    if !(scale > 0.0) {
        return None;
    }
    let (up, fr, le) = (frame.up, frame.front, frame.left);
    let mut x = Vec::with_capacity(FEATURES);
    // Torso slabs.
    let areas = crate::eval::vertex_areas(mesh);
    let mut slabs = vec![Slab::default(); SLABS];
    let width = (SLAB_RANGE.1 - SLAB_RANGE.0) / SLABS as f64;
    for (v, p) in mesh.positions.iter().enumerate() {
        if labels8.get(v) != Some(&(anatomy::TORSO as i32)) {
            continue;
        }
        let q = (*p - hip) / scale;
        let h = (q.dot(up) - SLAB_RANGE.0) / width;
        if !(h >= 0.0) || h >= SLABS as f64 {
            continue;
        }
        let s = &mut slabs[h as usize];
        let (f, l) = (q.dot(fr), q.dot(le));
        s.area += areas[v];
        s.front += areas[v] * f;
        s.left += areas[v] * l;
        s.fronts.push(f);
        s.lefts.push(l);
    }
    for mut s in slabs {
        if s.area > 0.0 {
            x.extend([
                s.front / s.area,
                s.left / s.area,
                quantile(&mut s.fronts, 0.05),
                quantile(&mut s.fronts, 0.95),
                quantile(&mut s.lefts, 0.05),
                quantile(&mut s.lefts, 0.95),
            ]);
        } else {
            x.extend([0.0; 6]);
        }
    }
    // Neck and head tip.
    for n in ["neck", "head_tip"] {
        let q = j(n).map_or(DVec3::ZERO, |p| (p - hip) / scale);
        x.extend([q.dot(fr), q.dot(le)]);
    }
    // Thigh, shank and upper-arm directions.
    for side in ["l", "r"] {
        for (a, b) in [("hip", "knee"), ("knee", "ankle"), ("shoulder", "elbow")] {
            let t = match (j(&format!("{a}_{side}")), j(&format!("{b}_{side}"))) {
                (Some(p), Some(q)) => (q - p).normalize_or_zero(),
                _ => DVec3::ZERO,
            };
            x.extend([t.dot(up), t.dot(fr), t.dot(le)]);
        }
    }
    // Left–right axes.
    for n in ["hip", "shoulder", "knee", "ankle"] {
        let v = match (j(&format!("{n}_l")), j(&format!("{n}_r"))) {
            (Some(a), Some(b)) => (a - b) / scale,
            _ => DVec3::ZERO,
        };
        x.extend([v.dot(fr), v.dot(le)]);
    }
    // Feet.
    for side in ["l", "r"] {
        let v = match (j(&format!("ankle_{side}")), j(&format!("foot_tip_{side}"))) {
            (Some(a), Some(t)) => (t - a).normalize_or_zero(),
            _ => DVec3::ZERO,
        };
        x.extend([v.dot(fr), v.dot(le), v.dot(up)]);
    }
    debug_assert_eq!(x.len(), FEATURES);
    Some(x)
}

impl FrameRefiner {
    /// The embedded default refiner, decoded once per process.
    pub fn default_model() -> &'static FrameRefiner {
        static R: OnceLock<FrameRefiner> = OnceLock::new();
        R.get_or_init(|| {
            Self::from_json(DEFAULT_REFINER, Path::new("<embedded frame refiner>"))
                .expect("the embedded frame refiner is valid")
        })
    }

    /// Decode a refiner from JSON; `origin` names it in errors.
    ///
    /// # Errors
    /// [`Error::Model`] for malformed JSON, another version or inconsistent sizes.
    pub fn from_json(text: &str, origin: &Path) -> Result<FrameRefiner> {
        let r: FrameRefiner = serde_json::from_str(text)
            .map_err(|e| Error::model(origin, format!("not a frame refiner: {e}")))?;
        if r.version != REFINER_VERSION {
            return Err(Error::model(
                origin,
                format!(
                    "frame refiner version {} (this build reads {REFINER_VERSION}); refit it",
                    r.version
                ),
            ));
        }
        if r.mean.len() != FEATURES || r.scale.len() != FEATURES || r.weights.len() != FEATURES {
            return Err(Error::model(
                origin,
                format!(
                    "frame refiner has {} features (this build computes {FEATURES}); refit it",
                    r.weights.len()
                ),
            ));
        }
        Ok(r)
    }

    /// Encode as pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a refiner is serialisable")
    }

    /// The predicted corrections (degrees; see [`corrections`]) for a feature vector.
    pub fn predict(&self, x: &[f64]) -> [f64; 3] {
        let mut c = self.intercept;
        for (k, w) in self.weights.iter().enumerate() {
            let z = (x[k] - self.mean[k]) / self.scale[k];
            for i in 0..3 {
                c[i] += w[i] * z;
            }
        }
        c
    }

    /// `frame` with the predicted corrections applied (origin unchanged): up tilted by the
    /// first two, then front turned about the new up by the third. A tilt above
    /// [`FrameRefiner::max_tilt_deg`] leaves the frame as it is; a yaw above
    /// [`FrameRefiner::max_yaw_deg`] leaves the front direction as it is.
    pub fn apply(&self, frame: &BodyFrame, x: &[f64]) -> BodyFrame {
        let c = self.predict(x);
        if !(c[0].hypot(c[1]) <= self.max_tilt_deg) {
            return *frame;
        }
        let up = frame.up + frame.front * c[0].to_radians() + frame.left * c[1].to_radians();
        let front = if c[2].abs() <= self.max_yaw_deg {
            let y = c[2].to_radians();
            frame.front * y.cos() + frame.left * y.sin()
        } else {
            frame.front
        };
        BodyFrame::from_up_front(up, front, frame.origin).unwrap_or(*frame)
    }

    /// Fit on feature vectors `x` and true corrections `y` (degrees, see [`corrections`]):
    /// ridge regression on standardised features with Huber weights on the tilt residual
    /// (iteratively reweighted least squares, Huber 1964; scale 1.4826 × the median
    /// residual, threshold 1.345 scales). Rows whose true corrections exceed the limits of
    /// `opts` are left out (catastrophic segmentations teach nothing about the offsets).
    ///
    /// # Errors
    /// [`Error::Training`] with fewer usable rows than twice the feature count, rows of the
    /// wrong length or singular normal equations.
    pub fn fit(
        x: &[Vec<f64>],
        y: &[[f64; 3]],
        opts: &FitOptions,
        provenance: &str,
    ) -> Result<FrameRefiner> {
        if x.len() != y.len() || x.iter().any(|r| r.len() != FEATURES) {
            return Err(Error::Training(format!(
                "frame refiner: {} feature rows of {FEATURES} and {} targets expected",
                x.len(),
                y.len()
            )));
        }
        let rows: Vec<usize> = (0..x.len())
            .filter(|&i| {
                y[i][0].hypot(y[i][1]) < opts.max_tilt_deg && y[i][2].abs() < opts.max_yaw_deg
            })
            .collect();
        let n = rows.len();
        if n < 2 * FEATURES {
            return Err(Error::Training(format!(
                "frame refiner: {n} usable bodies, at least {} needed",
                2 * FEATURES
            )));
        }
        let d = FEATURES;
        let mut mean = vec![0.0; d];
        let mut scale = vec![0.0; d];
        for &i in &rows {
            for k in 0..d {
                mean[k] += x[i][k] / n as f64;
            }
        }
        for &i in &rows {
            for k in 0..d {
                scale[k] += (x[i][k] - mean[k]).powi(2) / n as f64;
            }
        }
        for s in &mut scale {
            *s = s.sqrt() + 1e-9;
        }
        // Design matrix with the intercept in column 0.
        let z = faer::Mat::<f64>::from_fn(n, d + 1, |r, c| {
            if c == 0 {
                1.0
            } else {
                (x[rows[r]][c - 1] - mean[c - 1]) / scale[c - 1]
            }
        });
        let t = faer::Mat::<f64>::from_fn(n, 3, |r, c| y[rows[r]][c]);
        let mut w = vec![1.0; n];
        let mut beta = faer::Mat::<f64>::zeros(d + 1, 3);
        for _ in 0..opts.rounds.max(1) {
            let zw = faer::Mat::<f64>::from_fn(n, d + 1, |r, c| z[(r, c)] * w[r]);
            let mut a = zw.transpose() * &z;
            for k in 1..=d {
                a[(k, k)] += opts.lambda;
            }
            let b = zw.transpose() * &t;
            beta = a
                .llt(faer::Side::Lower)
                .map_err(|_| Error::Training("frame refiner: singular normal equations".into()))?
                .solve(&b);
            let pred = &z * &beta;
            let res: Vec<f64> = (0..n)
                .map(|r| (t[(r, 0)] - pred[(r, 0)]).hypot(t[(r, 1)] - pred[(r, 1)]))
                .collect();
            let mut sorted = res.clone();
            let s = 1.4826 * quantile(&mut sorted, 0.5);
            for r in 0..n {
                w[r] = if s > 0.0 {
                    (1.345 * s / res[r].max(1e-12)).min(1.0)
                } else {
                    1.0
                };
            }
        }
        Ok(FrameRefiner {
            version: REFINER_VERSION,
            provenance: provenance.to_string(),
            bodies: n,
            mean,
            scale,
            intercept: [beta[(0, 0)], beta[(0, 1)], beta[(0, 2)]],
            weights: (1..=d)
                .map(|k| [beta[(k, 0)], beta[(k, 1)], beta[(k, 2)]])
                .collect(),
            max_tilt_deg: opts.max_tilt_deg,
            max_yaw_deg: opts.max_yaw_deg,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::types::SkeletonJoint;
    use bodymark_mesh::{DMat3, DQuat};
    use rand::{Rng, SeedableRng};

    /// An ellipsoidal "torso" labelled torso, with a skeleton and a frame around it.
    fn body() -> (Mesh, Vec<i32>, Skeleton, BodyFrame) {
        let mesh = crate::testmesh::polygonise(
            |p| (p / DVec3::new(0.18, 0.12, 0.35)).length() - 1.0,
            DVec3::splat(-0.5),
            DVec3::splat(0.5),
            0.037,
        );
        let labels = mesh
            .positions
            .iter()
            .map(|p| {
                if p.z.abs() < 0.3 {
                    anatomy::TORSO as i32
                } else {
                    0
                }
            })
            .collect();
        let joints = [
            ("hip_l", DVec3::new(0.1, 0.0, -0.25)),
            ("hip_r", DVec3::new(-0.1, 0.01, -0.25)),
            ("shoulder_l", DVec3::new(0.17, -0.02, 0.28)),
            ("shoulder_r", DVec3::new(-0.16, 0.0, 0.27)),
            ("neck", DVec3::new(0.0, -0.03, 0.33)),
            ("head_tip", DVec3::new(0.0, -0.05, 0.6)),
            ("knee_l", DVec3::new(0.12, -0.2, -0.6)),
            ("elbow_r", DVec3::new(-0.3, 0.0, 0.05)),
            ("ankle_l", DVec3::new(0.12, -0.1, -0.9)),
            ("ankle_r", DVec3::new(-0.1, 0.0, -0.95)),
            ("foot_tip_l", DVec3::new(0.13, -0.3, -0.95)),
        ];
        let skeleton = Skeleton {
            joints: joints
                .iter()
                .map(|(n, p)| SkeletonJoint {
                    name: n.to_string(),
                    position: *p,
                })
                .collect(),
            bones: Vec::new(),
        };
        let frame = BodyFrame::from_up_front(
            DVec3::new(0.02, -0.01, 1.0),
            DVec3::new(0.0, -1.0, 0.05),
            DVec3::ZERO,
        )
        .unwrap();
        (mesh, labels, skeleton, frame)
    }

    fn identity() -> FrameRefiner {
        FrameRefiner {
            version: REFINER_VERSION,
            provenance: "test".into(),
            bodies: 0,
            mean: vec![0.0; FEATURES],
            scale: vec![1.0; FEATURES],
            intercept: [0.0; 3],
            weights: vec![[0.0; 3]; FEATURES],
            max_tilt_deg: 15.0,
            max_yaw_deg: 30.0,
        }
    }

    #[test]
    fn features_do_not_depend_on_pose_in_space_or_units() {
        let (mesh, labels, sk, frame) = body();
        let x = features(&mesh, &labels, &sk, &frame).expect("features");
        assert_eq!(x.len(), FEATURES);
        // Torso slabs are populated (the ellipsoid spans the hip → shoulder range).
        assert!(x[..6 * SLABS].iter().filter(|v| **v != 0.0).count() > 4 * SLABS);
        let rot = DMat3::from_quat(DQuat::from_xyzw(0.3, -0.5, 0.2, 0.7).normalize());
        let (s, t) = (3.7, DVec3::new(1.0, -2.0, 0.5));
        let mv = |p: DVec3| rot * p * s + t;
        let mut m2 = mesh.clone();
        m2.positions.iter_mut().for_each(|p| *p = mv(*p));
        let mut sk2 = sk.clone();
        sk2.joints
            .iter_mut()
            .for_each(|j| j.position = mv(j.position));
        let f2 =
            BodyFrame::from_up_front(rot * frame.up, rot * frame.front, mv(frame.origin)).unwrap();
        let y = features(&m2, &labels, &sk2, &f2).expect("features");
        for (k, (a, b)) in x.iter().zip(&y).enumerate() {
            assert!((a - b).abs() < 1e-9, "feature {k}: {a} vs {b}");
        }
        // Without shoulders and neck there is no scale: no features.
        let mut sk3 = sk.clone();
        sk3.joints
            .retain(|j| !j.name.starts_with("shoulder") && j.name != "neck");
        assert!(features(&mesh, &labels, &sk3, &frame).is_none());
    }

    #[test]
    fn apply_turns_the_frame_by_the_predicted_angles_within_the_limits() {
        let (mesh, labels, sk, frame) = body();
        let x = features(&mesh, &labels, &sk, &frame).unwrap();
        let mut r = identity();
        let same = |a: &BodyFrame, b: &BodyFrame| {
            (a.up - b.up).length() < 1e-12 && (a.front - b.front).length() < 1e-12
        };
        assert!(same(&r.apply(&frame, &x), &frame));
        // 3° of tilt towards the front, 10° of yaw towards the left.
        r.intercept = [3.0, 0.0, 10.0];
        let g = r.apply(&frame, &x);
        let tilt = g.up.dot(frame.up).acos().to_degrees();
        assert!((tilt - 3.0).abs() < 0.01, "tilt {tilt}");
        assert!(g.up.dot(frame.front) > 0.0);
        let c = corrections(&frame, g.up, g.front).unwrap();
        assert!((c[0] - 3.0).abs() < 0.01 && c[1].abs() < 1e-9, "{c:?}");
        assert!((c[2] - 10.0).abs() < 0.05, "{c:?}");
        // Orthonormal and right-handed.
        assert!((g.up.cross(g.front) - g.left).length() < 1e-12);
        assert!(g.up.dot(g.front).abs() < 1e-12);
        // Beyond the limits: the frame (or the front) stays.
        r.intercept = [12.0, 12.0, 0.0];
        assert_eq!(r.apply(&frame, &x), frame);
        r.intercept = [0.0, 2.0, 40.0];
        let h = r.apply(&frame, &x);
        assert!(h.up != frame.up);
        let c = corrections(&frame, h.up, h.front).unwrap();
        assert!(c[2].abs() < 1e-6, "yaw {c:?}");
    }

    #[test]
    fn fit_recovers_a_linear_map_despite_outliers() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let w: Vec<[f64; 3]> = (0..FEATURES)
            .map(|k| {
                if k % 7 == 0 {
                    [
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-1.0..1.0),
                        2.0,
                    ]
                } else {
                    [0.0; 3]
                }
            })
            .collect();
        let truth = |x: &[f64]| {
            let mut c = [1.5, -0.5, 3.0];
            for (k, wk) in w.iter().enumerate() {
                for i in 0..3 {
                    c[i] += wk[i] * x[k];
                }
            }
            c
        };
        let n: usize = 600;
        let mut xs = Vec::new();
        let mut ys = Vec::new();
        for i in 0..n {
            let x: Vec<f64> = (0..FEATURES).map(|_| rng.random_range(-1.0..1.0)).collect();
            let mut y = truth(&x);
            if i % 50 == 0 {
                y[0] += 6.0; // moderate outliers: down-weighted
            }
            if i % 97 == 0 {
                y[2] = 90.0; // beyond the yaw limit: left out
            }
            xs.push(x);
            ys.push(y);
        }
        let opts = FitOptions {
            lambda: 1e-6,
            ..FitOptions::default()
        };
        let r = FrameRefiner::fit(&xs, &ys, &opts, "test").unwrap();
        assert_eq!(r.bodies, n - n.div_ceil(97));
        for _ in 0..20 {
            let x: Vec<f64> = (0..FEATURES).map(|_| rng.random_range(-1.0..1.0)).collect();
            let (p, t) = (r.predict(&x), truth(&x));
            for i in 0..3 {
                assert!((p[i] - t[i]).abs() < 0.05, "{p:?} vs {t:?}");
            }
        }
        // Round trip through JSON (to the last bits of the decimal form).
        let back = FrameRefiner::from_json(&r.to_json(), Path::new("t.json")).unwrap();
        assert_eq!(back.bodies, r.bodies);
        let x: Vec<f64> = (0..FEATURES).map(|_| rng.random_range(-1.0..1.0)).collect();
        let (p, q) = (back.predict(&x), r.predict(&x));
        assert!(
            (0..3).all(|i| (p[i] - q[i]).abs() < 1e-12),
            "{p:?} vs {q:?}"
        );
        // Too few rows is an error, not a panic.
        let e = FrameRefiner::fit(&xs[..10], &ys[..10], &opts, "test").unwrap_err();
        assert!(e.to_string().contains("usable bodies"), "{e}");
    }

    #[test]
    fn refiner_files_are_checked() {
        let r = FrameRefiner::default_model();
        assert_eq!(r.weights.len(), FEATURES);
        assert!(
            r.bodies > 1000,
            "the embedded refiner was fitted on {}",
            r.bodies
        );
        let mut bad = identity();
        bad.version = 99;
        let e = FrameRefiner::from_json(&bad.to_json(), Path::new("old.json")).unwrap_err();
        assert!(e.to_string().contains("old.json") && e.to_string().contains("version 99"));
        let mut short = identity();
        short.weights.pop();
        let e = FrameRefiner::from_json(&short.to_json(), Path::new("s.json")).unwrap_err();
        assert!(e.to_string().contains("features"), "{e}");
        let e = FrameRefiner::from_json("{", Path::new("x.json")).unwrap_err();
        assert!(e.to_string().contains("x.json"), "{e}");
    }
}
