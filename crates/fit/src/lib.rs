//! Template fitting (issue 16): the MakeHuman body model of `bodymark-synth` fitted to any
//! scan — shape (phenotype and local changes), pose (joint rotations inside their range of
//! motion), global scale and translation, then per-vertex offsets — for dense
//! correspondence, landmarks read off the fitted body, and a clean watertight body to measure.
//!
//! * [`kinematics`]: the model as the fitter sees it, posing and the analytic Jacobian of
//!   linear-blend skinning.
//! * [`fitter`]: the stages (landmarks, surface both ways with trimming, offsets).
//! * [`FitLandmarker`]: the `fit` landmarker (`bodymark detect --method fit`).
//! * [`fit_scan`]: detector, segmentation and fit in one call.

// Index loops over parallel arrays read like the equations they implement.
#![allow(clippy::needless_range_loop)]
#![warn(missing_docs)]

pub mod fitter;
pub mod kinematics;
mod landmarker;

pub use fitter::{FitInput, FitOptions, Fitted, Fitter, GuideLandmark, Residuals};
pub use kinematics::{FitModel, State, FIT_BONES};
pub use landmarker::{builtin_model, fit_scan, FitLandmarker, ScanFit};

/// Errors of the fit.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The input cannot be fitted (empty mesh, bad units, …).
    #[error("{0}")]
    Input(String),
    /// The body model or its assets.
    #[error("body model: {0}")]
    Model(String),
    /// The fitted body does not match the mesh: not a body, or a pose out of reach.
    #[error("{0}")]
    NotABody(String),
    /// The landmark detector that starts the fit failed.
    #[error(transparent)]
    Detector(#[from] bodymark_landmark::Error),
}

/// Result alias.
pub type Result<T> = std::result::Result<T, Error>;
