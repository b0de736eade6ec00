//! The error type of the data crate.

use std::path::PathBuf;

/// Result alias for this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Errors reading or writing datasets and sidecars.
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
    /// A JSON sidecar is malformed.
    #[error("{path}: malformed JSON: {source}")]
    Json {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: serde_json::Error,
    },
    /// A landmark or part name is not in the catalog.
    #[error("{context}: unknown {kind} name '{name}'{hint}")]
    UnknownName {
        /// Where it was found (file or argument).
        context: String,
        /// `landmark`, `part`, `landmark set`.
        kind: &'static str,
        /// The bad name.
        name: String,
        /// A suggestion, e.g. "; did you mean 'knee_l'?".
        hint: String,
    },
    /// A sidecar is well-formed JSON but its content is invalid.
    #[error("{path}: {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// An output file exists and replacing it was not asked for.
    #[error("{path}: file exists; refusing to overwrite it (pass --force to replace it)")]
    Exists {
        /// The file.
        path: PathBuf,
    },
    /// A mesh could not be read.
    #[error(transparent)]
    Mesh(#[from] bodymark_mesh::Error),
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
