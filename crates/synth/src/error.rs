//! The error type of the synth crate.

use std::path::PathBuf;

/// Result alias for this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong while loading the body assets or making samples.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The asset folder was not found.
    #[error(
        "the MakeHuman/anny body assets were not found ({tried}); run `scripts/fetch-assets.sh` \
         from the bodymark repository (it downloads anny==0.6.2 and unpacks it into assets/anny), \
         then pass `--assets DIR` or set BODYMARK_ASSETS=DIR"
    )]
    AssetsNotFound {
        /// The places that were looked at.
        tried: String,
    },
    /// An I/O error on an asset or output file.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// An asset file is malformed.
    #[error("{path}: {location}: {message} (the asset folder may be damaged; re-run scripts/fetch-assets.sh)")]
    Asset {
        /// The file.
        path: PathBuf,
        /// Where: `line 12`, `bone upperarm01.L`, …
        location: String,
        /// What is wrong.
        message: String,
    },
    /// A JSON asset is malformed.
    #[error("{path}: malformed JSON: {source}")]
    Json {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: serde_json::Error,
    },
    /// An option has a value that cannot be used.
    #[error("{option}: {message}")]
    Option {
        /// The option, e.g. `--poses`.
        option: String,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// No acceptable sample could be made (e.g. every pose drawn self-intersected).
    #[error("sample {index} (seed {seed}): {message}")]
    Sample {
        /// Dataset seed.
        seed: u64,
        /// Sample index.
        index: u64,
        /// What went wrong.
        message: String,
    },
    /// Writing the dataset failed.
    #[error(transparent)]
    Data(#[from] bodymark_data::Error),
    /// A mesh operation failed.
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
    /// Build an [`Error::Asset`].
    pub fn asset(
        path: impl Into<PathBuf>,
        location: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Error::Asset {
            path: path.into(),
            location: location.into(),
            message: message.into(),
        }
    }
    /// Build an [`Error::Option`].
    pub fn option(option: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Option {
            option: option.into(),
            message: message.into(),
        }
    }
}
