//! Errors of the point-cloud pipeline.

/// What can go wrong turning points into a surface.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The input cannot be reconstructed (too few points, non-finite values, no extent).
    #[error("{0}")]
    Input(String),
    /// The reconstruction produced no usable surface.
    #[error("the surface reconstruction failed: {0}")]
    Reconstruction(String),
}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, Error>;
