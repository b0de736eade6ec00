//! The error type of the spectral crate.

/// Result alias for this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong in the spectral and geodesic core.
///
/// Messages name the offending element (vertex, face, argument) and say what to do next.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The mesh has no faces (or no vertices) where a triangle mesh is needed.
    #[error("the mesh has no faces; this operation needs a triangle mesh (for a point cloud use `laplacian::point_cloud_laplacian`)")]
    EmptyMesh,
    /// A vertex is not part of any non-degenerate face, so its lumped mass is zero.
    #[error("vertex {vertex} has zero lumped mass (it belongs to no face of positive area); remove unreferenced vertices and degenerate faces first (`bodymark convert --repair`), or use the robust Laplacian")]
    ZeroMass {
        /// Vertex index.
        vertex: usize,
    },
    /// A sparse Cholesky factorisation failed (matrix not numerically positive definite).
    #[error("sparse Cholesky factorisation of the {what} failed ({message}); the mesh probably has degenerate or badly shaped triangles: repair it or use the robust (intrinsic Delaunay) Laplacian")]
    Factorization {
        /// Which matrix (`"heat operator M + tL"`, …).
        what: &'static str,
        /// faer's message.
        message: String,
    },
    /// More eigenpairs were requested than the problem has.
    #[error("asked for {requested} eigenpairs but the mesh has only {vertices} vertices; ask for at most {vertices}")]
    TooManyEigenpairs {
        /// Requested count.
        requested: usize,
        /// Number of vertices.
        vertices: usize,
    },
    /// The iterative eigensolver stopped before every wanted pair met the tolerance.
    #[error("the eigensolver did not converge: {converged} of {requested} eigenpairs met the tolerance after {restarts} restarts (worst relative residual {worst_residual:.3e}); the mesh may have near-degenerate triangles or an extreme scale: repair it (`bodymark convert --repair`) or resample it (`--vertices N`)")]
    NotConverged {
        /// Pairs that met the tolerance.
        converged: usize,
        /// Pairs requested.
        requested: usize,
        /// Restarts performed.
        restarts: usize,
        /// Largest relative residual among the wanted pairs.
        worst_residual: f64,
    },
    /// A vertex index is out of range.
    #[error("vertex index {index} is out of range: the mesh has {vertex_count} vertices")]
    VertexOutOfRange {
        /// The bad index.
        index: usize,
        /// Number of vertices.
        vertex_count: usize,
    },
    /// A surface point refers to a face that does not exist.
    #[error("surface point on face {face} is out of range: the mesh has {face_count} faces")]
    FaceOutOfRange {
        /// The bad face index.
        face: usize,
        /// Number of faces.
        face_count: usize,
    },
    /// The input is larger than an operation with quadratic memory accepts.
    #[error("{operation} refuses meshes over {limit} vertices (this one has {vertices}, which would need {bytes} bytes); decimate the mesh or raise the limit")]
    TooLarge {
        /// The operation (`"all-pairs geodesic distances"`).
        operation: &'static str,
        /// The limit.
        limit: usize,
        /// The mesh's vertex count.
        vertices: usize,
        /// Memory the result would take.
        bytes: usize,
    },
    /// An argument is outside its valid range.
    #[error("invalid argument `{name}`: {message}")]
    InvalidArgument {
        /// Argument name.
        name: &'static str,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// Two inputs that must agree in size do not.
    #[error("{what} has {got} entries but {expected} were expected (one per vertex)")]
    DimensionMismatch {
        /// Which input.
        what: &'static str,
        /// Its length.
        got: usize,
        /// The expected length.
        expected: usize,
    },
    /// An error from the mesh crate.
    #[error(transparent)]
    Mesh(#[from] bodymark_mesh::Error),
}

impl Error {
    pub(crate) fn invalid(name: &'static str, message: impl Into<String>) -> Self {
        Error::InvalidArgument {
            name,
            message: message.into(),
        }
    }
}
