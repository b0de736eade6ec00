//! Point clouds for bodymark: what depth cameras, LiDAR and photogrammetry give instead of a
//! mesh. Outliers are dropped, the cloud is thinned on a voxel grid, normals are estimated and
//! oriented where the file has none, a surface is contoured from the points' implicit
//! moving-least-squares function ([`implicit`]) near the points only, and its holes (what the
//! scanner did not see) are closed by a smooth fill unless
//! [`ReconstructOptions::fill_holes`] is off. Everything downstream then works on that
//! surface; [`knn::PointIndex`] maps its points back to the input points.
//!
//! **Architecture invariant:** knows nothing of bodies or landmarks; depends only on
//! `bodymark-mesh`.

mod error;
pub mod implicit;
pub mod knn;
pub mod normals;
pub mod reconstruct;
pub mod thin;

#[cfg(test)]
mod testing;

pub use error::{Error, Result};
pub use knn::PointIndex;
pub use reconstruct::{reconstruct, CloudReport, ReconstructOptions, Reconstruction};
