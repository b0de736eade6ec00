//! The error type of the mesh crate.

use std::path::PathBuf;

/// Result alias for this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong when reading, checking or processing a mesh.
///
/// Messages name the file, the line or element index and what to do next.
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
    /// A file could not be parsed.
    #[error("{path}: {location}: {message}")]
    Parse {
        /// The file (empty when parsing from memory).
        path: PathBuf,
        /// Where in the file: `line 12`, `byte 3400`, `vertex 17`, `face 9`, …
        location: String,
        /// What is wrong.
        message: String,
    },
    /// The file's format could not be determined or is not supported.
    #[error("{path}: unsupported or unrecognised mesh format ({message}); supported: .ply .obj .off .stl")]
    UnknownFormat {
        /// The file.
        path: PathBuf,
        /// Details.
        message: String,
    },
    /// A vertex coordinate is NaN or infinite.
    #[error("vertex {vertex} has a non-finite coordinate {value:?}")]
    NonFinite {
        /// Vertex index.
        vertex: usize,
        /// The offending position.
        value: [f64; 3],
    },
    /// A face refers to a vertex that does not exist.
    #[error("face {face} refers to vertex {index}, but the mesh has only {vertex_count} vertices")]
    IndexOutOfRange {
        /// Face index.
        face: usize,
        /// The bad vertex index.
        index: i64,
        /// Number of vertices.
        vertex_count: usize,
    },
    /// A per-vertex attribute has the wrong length.
    #[error("per-vertex {attribute} has {len} entries but the mesh has {vertex_count} vertices")]
    AttributeLength {
        /// Attribute name (`normals`, `colors`, `labels`, …).
        attribute: &'static str,
        /// Its length.
        len: usize,
        /// Number of vertices.
        vertex_count: usize,
    },
    /// The mesh has no vertices or no faces where some are needed.
    #[error("the mesh is empty: {0}")]
    Empty(String),
    /// Any other invalid input, with an explanation.
    #[error("{0}")]
    Invalid(String),
}

impl Error {
    /// Attach a file path to an error that has none (parse errors from memory buffers).
    pub fn with_path(self, p: impl Into<PathBuf>) -> Self {
        match self {
            Error::Parse {
                path,
                location,
                message,
            } if path.as_os_str().is_empty() => Error::Parse {
                path: p.into(),
                location,
                message,
            },
            other => other,
        }
    }
}
