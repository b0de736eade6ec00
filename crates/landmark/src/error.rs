//! The error type of the landmark crate.

use std::path::PathBuf;

/// Result alias for this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Errors training, loading or running a landmarker.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The method name is not registered.
    #[error("unknown method '{0}'; available: {1}")]
    UnknownMethod(String, String),
    /// A model file is malformed, from another method, or from an incompatible version.
    #[error("{path}: {message}")]
    Model {
        /// The model file (or `<embedded>`).
        path: PathBuf,
        /// What is wrong and what to do.
        message: String,
    },
    /// The training data cannot train this method.
    #[error("training data: {0}")]
    Training(String),
    /// The input mesh cannot be processed (too small, no body found, …).
    #[error("{0}")]
    Input(String),
    /// The method does not support this operation (e.g. training a rule-based method).
    #[error("method '{method}' does not support {what}")]
    Unsupported {
        /// Method name.
        method: String,
        /// The operation.
        what: String,
    },
    /// Reading a dataset failed.
    #[error(transparent)]
    Data(#[from] bodymark_data::Error),
    /// A mesh operation failed.
    #[error(transparent)]
    Mesh(#[from] bodymark_mesh::Error),
    /// Any other error from a lower layer, with context.
    #[error("{0}")]
    Other(String),
}
