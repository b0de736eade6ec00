//! The error type of the render crate.

use std::path::PathBuf;

/// Result alias for this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong when drawing a picture.
///
/// Messages name the offending input (vertex, marker, option, file) and say what to do.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The mesh has nothing to draw.
    #[error("cannot render an empty mesh ({0}); check that the file was read correctly")]
    EmptyMesh(String),
    /// A per-vertex colouring has the wrong length.
    #[error(
        "{what} has {len} entries but the mesh has {vertex_count} vertices; \
         the file probably belongs to another mesh"
    )]
    ColoringLength {
        /// What was given (`vertex colours`, `part labels`, `scalar values`).
        what: &'static str,
        /// Its length.
        len: usize,
        /// Number of mesh vertices.
        vertex_count: usize,
    },
    /// A part label refers to a part that does not exist.
    #[error("vertex {vertex} has part label {label}, but only {parts} part names were given (use -1 for none)")]
    PartLabel {
        /// Vertex index.
        vertex: usize,
        /// The bad label.
        label: i32,
        /// Number of part names.
        parts: usize,
    },
    /// A marker has a non-finite position.
    #[error("marker {index} ('{label}') has a non-finite position {position:?}")]
    MarkerPosition {
        /// Marker index.
        index: usize,
        /// Its label.
        label: String,
        /// The position.
        position: [f64; 3],
    },
    /// An option is out of range or inconsistent.
    #[error("invalid render option {option}: {message}")]
    Option {
        /// The option's name.
        option: &'static str,
        /// What is wrong and what to do.
        message: String,
    },
    /// A view name could not be parsed.
    #[error(
        "unknown view '{0}'; use front, back, side (= left), left, right, top or an angle \
         such as yaw45 or 30 (degrees, 0 = front, 90 = subject's left)"
    )]
    UnknownView(String),
    /// An axis name could not be parsed.
    #[error("unknown axis '{0}'; use x, y, z, -x, -y, -z or three numbers such as 0,0,1")]
    UnknownAxis(String),
    /// A file could not be written or read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The mesh breaks its invariant.
    #[error(transparent)]
    Mesh(#[from] bodymark_mesh::Error),
    /// PNG encoding or decoding failed.
    #[error("{path}: PNG error: {message}")]
    Png {
        /// The file (empty when encoding to memory).
        path: PathBuf,
        /// What failed.
        message: String,
    },
}

impl Error {
    /// Build an [`Error::Option`].
    pub(crate) fn option(option: &'static str, message: impl Into<String>) -> Self {
        Error::Option {
            option,
            message: message.into(),
        }
    }
}
