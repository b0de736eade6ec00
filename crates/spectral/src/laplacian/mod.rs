//! Discrete Laplace–Beltrami operators (stiffness matrices).
//!
//! Every Laplacian here is the **positive semi-definite** "stiffness" matrix `L` (the weak
//! form of `-Δ`): symmetric, off-diagonal entries `-w_ij` for edge weights `w_ij`, diagonal
//! entries `Σ_j w_ij`, so `L·1 = 0` and `xᵀLx ≥ 0` whenever the weights are non-negative
//! (geometry-central's sign; libigl's `cotmatrix` is `-L`). Pair it with a lumped mass matrix
//! from [`crate::mass`] for the generalized eigenproblem `Lφ = λMφ`.
//!
//! * [`cotan_laplacian`] – the cotangent Laplacian of a triangle mesh.
//! * [`robust_laplacian`] / [`point_cloud_laplacian`] – the tufted intrinsic Delaunay
//!   Laplacian of Sharp & Crane (2020) for non-manifold meshes and point clouds.

mod cotan_laplacian;
mod local_triangulation;
mod robust_laplacian;

pub use cotan_laplacian::{cotan_laplacian, cotan_laplacian_with_weights};
pub use robust_laplacian::{
    intrinsic_delaunay, point_cloud_laplacian, robust_laplacian, IntrinsicTriangulation,
    PointCloudOptions, RobustLaplacian, RobustOptions,
};
