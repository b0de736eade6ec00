//! The error type of the segmentation crate.

use std::path::PathBuf;

/// Result alias for this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong when segmenting, aligning or training.
///
/// Messages name the offending input (file, sample, vertex, option) and say what to do next.
/// A mesh that is not a body is *not* an error: [`crate::Segmenter::segment`] returns a result
/// with a low confidence and warnings instead.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The input mesh cannot be processed at all (no faces, too few vertices, no area).
    #[error("cannot segment this mesh: {0}")]
    BadMesh(String),
    /// A mesh operation failed (validation, simplification, subdivision, reading).
    #[error(transparent)]
    Mesh(#[from] bodymark_mesh::Error),
    /// A spectral or geodesic computation failed.
    #[error("{stage}: {source}")]
    Spectral {
        /// Which stage (`"eigenpairs of the working mesh"`, …).
        stage: &'static str,
        /// The underlying error.
        #[source]
        source: bodymark_spectral::Error,
    },
    /// A dataset, sample or sidecar could not be read.
    #[error(transparent)]
    Data(#[from] bodymark_data::Error),
    /// A segmentation model file is malformed, truncated or of another kind.
    #[error("{path}: {message}")]
    Model {
        /// Where the model came from (`<embedded>` for the built-in one).
        path: PathBuf,
        /// What is wrong and what to do.
        message: String,
    },
    /// Training could not start or produced nothing (no labelled samples, one class only, …).
    #[error("training the segmentation model: {0}")]
    Training(String),
    /// An option is out of range.
    #[error("invalid option {name}: {message}")]
    Option {
        /// The option (`SegmentOptions::working_vertices`, `--rounds`, …).
        name: &'static str,
        /// What is wrong and the allowed range.
        message: String,
    },
}

impl Error {
    pub(crate) fn spectral(stage: &'static str, source: bodymark_spectral::Error) -> Error {
        Error::Spectral { stage, source }
    }
    pub(crate) fn model(path: impl Into<PathBuf>, message: impl Into<String>) -> Error {
        Error::Model {
            path: path.into(),
            message: message.into(),
        }
    }
}
