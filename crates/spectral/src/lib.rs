//! Spectral and geodesic core of bodymark: Laplace–Beltrami operators, a sparse generalized
//! eigensolver, spectral descriptors, geodesic distances, curvature, shape diameter and
//! canonical forms.
//!
//! Conventions used everywhere in this crate:
//! * Lengths are in the mesh's own units; scalars are `f64`.
//! * Laplacians are **positive semi-definite** stiffness matrices `L` (weak `-Δ`), paired with a
//!   diagonal lumped mass `M`; eigenpairs solve `Lφ = λMφ` with `λ ≥ 0` ascending and
//!   `φᵀMφ = 1`.
//! * Per-vertex descriptors are `faer::Mat<f64>` of shape `#V × dims`: row `i` is vertex `i`.
//! * Sparse factorisations and solves run sequentially (`faer::Par::Seq`); callers parallelise
//!   over independent problems.
//!
//! ```
//! use bodymark_spectral::{laplacian, mass};
//! let mesh = bodymark_mesh::shapes::icosphere(1.0, 2);
//! let l = laplacian::cotan_laplacian(&mesh);
//! let m = mass::lumped_mass(&mesh);
//! assert_eq!(l.nrows(), m.len());
//! ```

// `!(x > 0.0)` is used on purpose throughout: unlike `x <= 0.0` it is also true for NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// Index loops mirror the formulas of the papers they implement.
#![allow(clippy::needless_range_loop)]

pub mod adf;
pub mod cholesky;
pub mod curvature;
pub mod eigen;
mod error;
pub mod geodesic;
pub mod geodesic_circles;
pub(crate) mod geometry;
pub mod hks;
mod laplace_beltrami;
pub mod laplacian;
pub mod mass;
pub mod mds;
pub mod screened_diffusion;
pub mod sdf;
pub mod sihks;
pub mod skinny;
pub mod sparse;
pub mod topology;
pub mod wks;

pub use error::{Error, Result};
/// The `faer` crate whose matrices this crate's functions take and return.
pub use faer;
pub use laplace_beltrami::LaplaceBeltrami;
