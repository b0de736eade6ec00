//! Geodesic distances between surface points, as the metrics need them.
//!
//! [`GeodesicOracle`] is the small interface the metrics use. [`SteinerGeodesicSolver`] (the
//! default) is this crate's solver: a Steiner-point graph, then exact straightening of each
//! path through its corridor of faces; it matches exact polyhedral geodesics (MMP) to rounding
//! on most paths. [`HeatOracle`] puts the spectral crate's heat method behind the same
//! interface. Use [`geodesic_distance`] for a one-off distance; [`GeodesicMethod`] picks one.

mod funnel;
mod heat_oracle;
mod steiner_geodesic;
mod topology;

pub use heat_oracle::HeatOracle;
pub use steiner_geodesic::{SteinerGeodesicSolver, SteinerOptions};
pub use topology::Topology;

pub(crate) use funnel::barycentric;

use crate::Result;
use bodymark_mesh::{Mesh, SurfacePoint};

/// Geodesic distances on the surface of one mesh.
///
/// Distances are in the mesh's own units; `f64::INFINITY` means the points lie on parts of
/// the mesh that are not connected.
pub trait GeodesicOracle: Send + Sync {
    /// The geodesic distance from `source` to each of `targets`.
    ///
    /// # Errors
    /// When a point is not on this mesh (face index out of range, non-finite coordinates).
    fn distances(&self, source: &SurfacePoint, targets: &[SurfacePoint]) -> Result<Vec<f64>>;

    /// The geodesic distance between two points.
    ///
    /// # Errors
    /// As [`GeodesicOracle::distances`].
    fn distance(&self, a: &SurfacePoint, b: &SurfacePoint) -> Result<f64> {
        Ok(self
            .distances(a, std::slice::from_ref(b))?
            .first()
            .copied()
            .unwrap_or(f64::INFINITY))
    }

    /// The geodesic diameter: the largest geodesic distance between two vertices of one
    /// connected part (a lower bound found by repeated farthest-point sweeps, tight on
    /// elongated shapes such as bodies).
    ///
    /// # Errors
    /// When the mesh has no usable vertex.
    fn diameter(&self) -> Result<f64>;

    /// One line that names the method and its settings, for reports.
    fn description(&self) -> String;
}

/// Which geodesic solver the metrics use.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GeodesicMethod {
    /// [`SteinerGeodesicSolver`]: near-exact polyhedral geodesics (default).
    Exact(SteinerOptions),
    /// [`HeatOracle`]: the heat method.
    Heat(bodymark_spectral::geodesic::HeatOptions),
}

impl Default for GeodesicMethod {
    fn default() -> Self {
        GeodesicMethod::Exact(SteinerOptions::default())
    }
}

impl GeodesicMethod {
    /// Build the solver for `mesh`.
    ///
    /// # Errors
    /// When the mesh cannot be used (no faces, …).
    pub fn build<'m>(&self, mesh: &'m Mesh) -> Result<Box<dyn GeodesicOracle + 'm>> {
        Ok(match self {
            GeodesicMethod::Exact(o) => Box::new(SteinerGeodesicSolver::new(mesh, *o)?),
            GeodesicMethod::Heat(o) => Box::new(HeatOracle::new(mesh, *o)?),
        })
    }
}

impl std::str::FromStr for GeodesicMethod {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s.trim() {
            "exact" => Ok(GeodesicMethod::default()),
            "heat" => Ok(GeodesicMethod::Heat(Default::default())),
            other => Err(format!(
                "unknown geodesic method '{other}': use 'exact' (default) or 'heat'"
            )),
        }
    }
}

/// The geodesic distance between two surface points of `mesh` (builds a
/// [`SteinerGeodesicSolver`] with default options; build one yourself for many queries).
///
/// # Errors
/// When the mesh has no faces or a point is not on it.
pub fn geodesic_distance(mesh: &Mesh, a: &SurfacePoint, b: &SurfacePoint) -> Result<f64> {
    SteinerGeodesicSolver::new(mesh, SteinerOptions::default())?.distance(a, b)
}
