//! The bodymark vocabulary and dataset format.
//!
//! * [`catalog`] – the 44 landmarks of `docs/landmarks.md`, their mirror pairs and named sets,
//!   and the body-part label sets (`parts8`, `parts14`).
//! * [`format`] – the `NAME.landmarks.json`, `NAME.parts.json` and `dataset.json` sidecars.
//! * [`dataset`] – a dataset directory: samples, subjects, splits.
//! * [`measurements`] – the anthropometric measurement catalog (names, units, standards,
//!   allowable errors) behind `NAME.measurements.json`.
//!
//! **Architecture invariant:** every landmark and part name in the workspace comes from
//! [`catalog`]; nothing else spells them.

pub mod catalog;
pub mod dataset;
mod error;
pub mod format;
pub mod measurements;

pub use error::{Error, Result};
