//! Triangle meshes for bodymark.
//!
//! The lowest layer of the workspace: the [`Mesh`] type (indexed triangles, `f64` positions),
//! [`SurfacePoint`] (a point on a triangle in barycentric coordinates), [`Units`], and the
//! geometry every other crate needs (areas, normals, bounding boxes, volume).
//!
//! **Architecture invariant:** this crate knows nothing of eigenvalues, landmarks or bodies.
//!
//! ```
//! use bodymark_mesh::{Mesh, DVec3};
//! let mesh = Mesh::new(
//!     vec![DVec3::ZERO, DVec3::X, DVec3::Y],
//!     vec![[0, 1, 2]],
//! ).unwrap();
//! assert!((mesh.area() - 0.5).abs() < 1e-12);
//! ```

pub mod bvh;
mod error;
mod hash;
pub mod holes;
pub mod io;
mod mesh;
pub mod orient;
pub mod repair;
pub mod sample;
pub mod shapes;
pub mod simplify;
pub mod subdivide;
pub mod topology;
pub mod triangle;
mod units;

pub use error::{Error, Result};
pub use glam::{self, DMat3, DQuat, DVec3};
pub use mesh::{Aabb, Mesh, SurfacePoint};
pub use units::Units;
