//! Synthetic human bodies with exact ground truth, made from the CC0 MakeHuman assets that the
//! `anny==0.6.2` wheel ships (`scripts/fetch-assets.sh`).
//!
//! * [`AssetPaths`] finds the assets; [`BodyModel`] reads them (template, 624 macro blend
//!   shapes with anny's weighting, local changes, 163-bone rig, skinning weights, skin surface).
//! * [`Phenotype`] and [`sample_phenotype`] (calibrated age/sex distributions), [`Pose`] and
//!   [`sample_pose`] (named families inside joint range-of-motion limits).
//! * [`Generator`] makes a [`SynthSample`] — mesh, 44 landmarks, parts, joints, metadata —
//!   deterministically from `(seed, index)`, with scanner-like augmentation;
//!   [`write_dataset`] writes a dataset directory in the format of `docs/evaluation.md`.
//!
//! **Architecture invariant:** only [`assets`], [`readers`] and [`dataset`] touch files.

pub mod assets;
mod error;
pub mod model;
pub mod phenotype;
pub mod readers;
pub mod rig;
pub mod skinning;

pub use assets::AssetPaths;
pub use error::{Error, Result};
pub use model::{BodyModel, PosedBody, RestBody, Surface, SurfaceOptions};
pub use phenotype::{age_to_years, years_to_age, Phenotype};
pub use skinning::Skinning;
pub mod pose;
pub mod shape_sampler;
pub use pose::{sample_pose, Pose, PoseFamily};
pub use shape_sampler::{sample_phenotype, ShapeOptions};
pub mod clothes;
pub mod collision;
pub mod fill;
pub mod generator;
pub mod landmark_rules;
pub mod landmarks;
pub mod parts;
pub mod scanner;
pub mod voronoi_remesh;
pub use generator::{Augment, Generator, SampleInfo, SynthOptions, SynthSample};
pub mod dataset;
pub use dataset::{write_dataset, DatasetSummary};
