//! Evaluation harness: metrics, reports and plots for every method on every dataset.

mod error;
pub mod geodesic;

pub use error::{Error, Result};
pub mod cv;
pub mod evaluate;
pub mod machine;
pub mod measurements;
pub mod metrics;
pub mod plot;
pub mod project;
pub mod report;
pub mod stats;
pub mod summary;
pub mod surface_walk;
