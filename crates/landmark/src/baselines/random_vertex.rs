//! `random-vertex`: every landmark on a random vertex of the surface.
//!
//! The floor of every report: a method that knows nothing about bodies. The vertex of each
//! landmark is drawn uniformly from the vertices that lie on a face, from a SplitMix64 stream
//! keyed by the seed, the landmark and a fingerprint of the mesh, so the same mesh always
//! gets the same answer, and different meshes (or seeds) different ones. Confidence is 0.

use super::frame::{fingerprint, SplitMix};
use crate::model::{decode_payload, encode_payload};
use crate::{
    Detection, Error, Landmarker, ModelFile, Prediction, Result, StageTime, TrainOptions,
    TrainingSummary,
};
use bodymark_data::catalog;
use bodymark_data::dataset::Dataset;
use bodymark_mesh::{Mesh, SurfacePoint};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// The method name.
pub const NAME: &str = "random-vertex";
const VERSION: u32 = 1;

#[derive(Serialize, Deserialize)]
struct Payload {
    seed: u64,
    landmarks: Vec<String>,
}

/// The `random-vertex` baseline.
#[derive(Debug, Clone, PartialEq)]
pub struct RandomVertex {
    landmarks: Vec<&'static str>,
    seed: u64,
    training: TrainingSummary,
}

impl RandomVertex {
    /// A landmarker for `landmarks` (catalog names) with `seed`.
    pub fn new(landmarks: Vec<&'static str>, seed: u64) -> Self {
        RandomVertex {
            landmarks,
            seed,
            training: TrainingSummary::default(),
        }
    }

    /// "Training": records the landmarks and the seed (the data are not looked at).
    ///
    /// # Errors
    /// [`Error::Training`] when no landmark is asked for.
    pub fn train(ds: &Dataset, options: &TrainOptions) -> Result<Self> {
        if options.landmarks.is_empty() {
            return Err(Error::Training(
                "no landmarks to place: check --landmarks".into(),
            ));
        }
        let mut r = RandomVertex::new(options.landmarks.clone(), options.seed);
        r.training = TrainingSummary {
            dataset: ds.name(),
            samples: ds.len(),
            subjects: ds.subjects().len(),
            seed: options.seed,
            seconds: 0.0,
        };
        Ok(r)
    }

    /// Load from a model file.
    ///
    /// # Errors
    /// [`Error::Model`] when the file is not a `random-vertex` model or names an unknown
    /// landmark.
    pub fn from_model(model: &ModelFile) -> Result<Self> {
        model.expect_method(NAME, VERSION)?;
        let p: Payload = decode_payload(&model.payload)?;
        let landmarks = p
            .landmarks
            .iter()
            .map(|n| {
                catalog::landmark(n)
                    .map(|d| d.name)
                    .ok_or_else(|| Error::Model {
                        path: "<model>".into(),
                        message: format!("unknown landmark '{n}' in a random-vertex model"),
                    })
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(RandomVertex {
            landmarks,
            seed: p.seed,
            training: model.header.training.clone(),
        })
    }
}

impl Landmarker for RandomVertex {
    fn method(&self) -> &'static str {
        NAME
    }

    fn landmarks(&self) -> Vec<&'static str> {
        self.landmarks.clone()
    }

    fn predict(&self, mesh: &Mesh) -> Result<Prediction> {
        let start = Instant::now();
        // One face per vertex that lies on a face, lowest face index first.
        let mut face_of = vec![u32::MAX; mesh.vertex_count()];
        for (f, tri) in mesh.faces.iter().enumerate() {
            for (k, &v) in tri.iter().enumerate() {
                if face_of[v as usize] == u32::MAX {
                    face_of[v as usize] = ((f as u32) << 2) | k as u32;
                }
            }
        }
        let used: Vec<u32> = (0..mesh.vertex_count() as u32)
            .filter(|&v| face_of[v as usize] != u32::MAX)
            .collect();
        if used.is_empty() {
            return Err(Error::Input(
                "the mesh has no faces: there is no surface to place landmarks on".into(),
            ));
        }
        let key = fingerprint(mesh) ^ self.seed.rotate_left(17);
        let landmarks = self
            .landmarks
            .iter()
            .map(|&name| {
                let idx = catalog::landmark_index(name).unwrap_or(0) as u64;
                let mut rng = SplitMix::new(key ^ idx.wrapping_mul(0xD6E8_FEB8_6659_FD93));
                let v = used[(rng.next_u64() % used.len() as u64) as usize];
                let fc = face_of[v as usize];
                let point = SurfacePoint::at_corner(fc >> 2, (fc & 3) as usize);
                Detection {
                    name,
                    point,
                    position: mesh.positions[v as usize],
                    vertex: v,
                    confidence: 0.0,
                    off_surface: 0.0,
                }
            })
            .collect();
        Ok(Prediction {
            landmarks,
            warnings: Vec::new(),
            timings: vec![StageTime {
                stage: "draw".into(),
                seconds: start.elapsed().as_secs_f64(),
            }],
        })
    }

    fn to_model(&self) -> Result<ModelFile> {
        let payload = encode_payload(&Payload {
            seed: self.seed,
            landmarks: self.landmarks.iter().map(|s| s.to_string()).collect(),
        })?;
        Ok(ModelFile::new(
            NAME,
            VERSION,
            &self.landmarks,
            self.training.clone(),
            serde_json::json!({ "seed": self.seed }),
            payload,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::shapes;

    fn all() -> Vec<&'static str> {
        catalog::LANDMARKS.iter().map(|d| d.name).collect()
    }

    #[test]
    fn deterministic_per_mesh_and_seed() {
        let m = shapes::icosphere(1.0, 3);
        let r = RandomVertex::new(all(), 7);
        let a = r.predict(&m).unwrap();
        assert_eq!(a.landmarks.len(), 44);
        assert_eq!(a.landmarks, r.predict(&m).unwrap().landmarks);
        for d in &a.landmarks {
            assert_eq!(m.point_at(&d.point), d.position);
            assert_eq!(m.positions[d.vertex as usize], d.position);
        }
        let b = RandomVertex::new(all(), 8).predict(&m).unwrap();
        assert_ne!(a.landmarks, b.landmarks);
        let mut moved = m.clone();
        moved.positions[0].x += 1e-9;
        let c = r.predict(&moved).unwrap();
        assert_ne!(a.landmarks, c.landmarks);
        // Landmarks do not all share one vertex.
        let mut v: Vec<u32> = a.landmarks.iter().map(|d| d.vertex).collect();
        v.sort_unstable();
        v.dedup();
        assert!(v.len() > 30);
    }

    #[test]
    fn model_round_trip_and_empty_mesh() {
        let r = RandomVertex::new(vec!["knee_l", "toe_r"], 3);
        let m = r.to_model().unwrap();
        let back = ModelFile::from_bytes(&m.to_bytes(), std::path::Path::new("x")).unwrap();
        let r2 = RandomVertex::from_model(&back).unwrap();
        assert_eq!(r2.landmarks, r.landmarks);
        let mesh = shapes::torus(1.0, 0.3, 12, 6);
        assert_eq!(
            r.predict(&mesh).unwrap().landmarks,
            r2.predict(&mesh).unwrap().landmarks
        );
        let e = r.predict(&Mesh::default()).unwrap_err();
        assert!(e.to_string().contains("no faces"));
    }
}
