//! Landmarkers: everything that finds named landmarks on a body mesh.
//!
//! Every method — the baselines, `phds` (paper 000), `kcca` (001), `heatkp` (002), `mrf` (003),
//! `scan` (004) — implements [`Landmarker`] and registers a [`Method`] in [`registry`], so the
//! same `bodymark train|detect|cv --method NAME` commands train, run and score all of them.
//! Trained landmarkers are saved as a versioned [`ModelFile`].
//!
//! **Where to add a method:** a module `src/<name>/` with a type implementing [`Landmarker`],
//! a [`Method`] value, and one line in [`registry::METHODS`].

pub mod baselines;
pub mod boost;
mod error;
pub mod heatkp;
pub mod kcca;
pub mod model;
pub mod mrf;
pub mod phds;
pub mod prepare;
pub mod registry;
pub mod scan;
pub mod sequence;
mod types;

pub use error::{Error, Result};
pub use model::{ModelFile, ModelHeader, TrainingSummary};
pub use prepare::{PrepareOptions, PreparedBody};
pub use registry::{load_model, method, Method, METHODS};
pub use types::{Detection, Landmarker, Prediction, StageTime, TrainOptions};
