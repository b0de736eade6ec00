//! The error type of the evaluation crate.

use std::path::PathBuf;

/// Result alias for this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong while scoring, cross-validating or writing a report.
///
/// Messages name the file, sample or landmark and say what to do next.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An I/O error on a file.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A report file is malformed or from an incompatible version.
    #[error("{path}: {message}")]
    Report {
        /// The report file.
        path: PathBuf,
        /// What is wrong and what to do.
        message: String,
    },
    /// The mesh cannot be used for geodesic scoring (no faces, a landmark on a face that does
    /// not exist, …).
    #[error("{context}: {message}")]
    Geometry {
        /// Which mesh or sample.
        context: String,
        /// What is wrong.
        message: String,
    },
    /// The evaluation has nothing to score, or its inputs do not fit together.
    #[error("{0}")]
    Invalid(String),
    /// Drawing a plot failed.
    #[error("{path}: cannot draw the plot: {message}")]
    Plot {
        /// The image file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// Reading a dataset or sidecar failed.
    #[error(transparent)]
    Data(#[from] bodymark_data::Error),
    /// A mesh operation failed.
    #[error(transparent)]
    Mesh(#[from] bodymark_mesh::Error),
    /// Training or running a landmarker failed.
    #[error(transparent)]
    Landmark(#[from] bodymark_landmark::Error),
}

impl Error {
    /// Build an [`Error::Io`] for `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }
}
