//! Body-part segmentation and symmetry-aware alignment for bodymark (issue 6).
//!
//! [`Segmenter::segment`] takes any triangle mesh of a human body — any pose, orientation,
//! units, triangulation, with or without scanner holes — and returns:
//!
//! * `parts8` and `parts14` labels for every input vertex (`bodymark_data::catalog`),
//! * the kinematic [`Skeleton`] and the right-handed [`BodyFrame`] (up, front, subject's left),
//! * a [`Confidence`] for the segmentation and for the frame, and [`Warning`]s (no feet,
//!   merged limbs, feet that disagree, not a body, …), and per-stage [`Timing`]s.
//!
//! Pipeline (paper 000 §3.2 for the skeleton and frame):
//! 1. [`working`]: the largest component, with the pieces scanner holes cut off it joined
//!    back on ([`bridge`]), simplified to about 2048 vertices;
//! 2. [`features`]: intrinsic, pose-invariant, size-normalised per-vertex features (geodesic
//!    distances to the typed [`extremities`], HKS, WKS, thickness — [`descriptors`]);
//! 3. a histogram gradient-boosted tree classifier ([`gbdt`]) gives 8 class probabilities;
//! 4. an MRF on the vertex graph smooths them ([`mrf`], by [`alpha_expansion`] graph cuts);
//! 5. the clean-ups of paper 000 ([`cleanup`]: extra segments, merged limbs);
//! 6. the skeleton from the boundary curves between segments ([`segments`], [`skeleton`]),
//!    the Luo & Feng feet-based orientation and the chain-based left/right split ([`frame`]);
//! 7. labels carried back to every input vertex ([`working::transfer`]).
//!
//! ```no_run
//! use bodymark_segment::Segmenter;
//! let mesh = bodymark_mesh::io::read(std::path::Path::new("scan.ply")).unwrap();
//! let seg = Segmenter::default_model().unwrap();
//! let r = seg.segment(&mesh).unwrap();
//! let hand_l = r.parts14.iter().filter(|&&l| l == 6).count();
//! println!("{hand_l} vertices on the left hand; up = {}", r.frame.up);
//! ```

// Index loops mirror the formulas of the papers they implement.
#![allow(clippy::needless_range_loop)]
// `!(x > 0.0)` is used on purpose: unlike `x <= 0.0` it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod alpha_expansion;
pub mod anatomy;
pub mod bridge;
pub mod cleanup;
pub mod descriptors;
mod error;
pub mod eval;
pub mod extremities;
pub mod features;
pub mod frame;
pub mod garments;
pub mod gbdt;
pub mod graph;
pub use bodymark_mesh::holes;
pub mod max_flow;
pub mod mrf;
pub mod refine;
mod segmenter;
pub mod segments;
pub mod skeleton;
#[cfg(test)]
mod testmesh;
pub mod train;
mod types;
pub mod working;

pub use error::{Error, Result};
pub use segmenter::{ModelHeader, SegmentOptions, Segmenter, TrainingInfo, MODEL_VERSION};
pub use train::{train, train_many, train_meshes, LabelledMesh, TrainOptions};
pub use types::*;
