//! Evaluation harness: metrics, reports and plots for every method on every dataset.

mod error;
pub mod geodesic;

pub use error::{Error, Result};
pub mod surface_walk;
