//! The heat method of the spectral crate behind the [`GeodesicOracle`] interface.

use super::GeodesicOracle;
use crate::{Error, Result};
use bodymark_mesh::{Mesh, SurfacePoint};
use bodymark_spectral::geodesic::{HeatDistanceSolver, HeatOptions};

/// Geodesic distances by the heat method (Crane, Weischedel & Wardetzky 2013, "Geodesics in
/// Heat", via [`bodymark_spectral::geodesic::HeatDistanceSolver`]).
///
/// A point-to-point distance is the average of the two directions (the field of each point
/// read at the other). Fast for many queries on one mesh, but smoothed: at distances of a
/// few edge lengths it is noticeably less accurate than [`super::SteinerGeodesicSolver`].
pub struct HeatOracle {
    solver: HeatDistanceSolver,
    faces: usize,
    options: HeatOptions,
}

impl HeatOracle {
    /// Factor the heat and Poisson systems of `mesh`.
    ///
    /// # Errors
    /// [`Error::Geometry`] when the spectral crate cannot build its solver (empty mesh, …).
    pub fn new(mesh: &Mesh, options: HeatOptions) -> Result<Self> {
        let solver = HeatDistanceSolver::new(mesh, options).map_err(|e| Error::Geometry {
            context: "heat-method geodesics".into(),
            message: e.to_string(),
        })?;
        Ok(HeatOracle {
            solver,
            faces: mesh.face_count(),
            options,
        })
    }
}

impl GeodesicOracle for HeatOracle {
    fn distances(&self, source: &SurfacePoint, targets: &[SurfacePoint]) -> Result<Vec<f64>> {
        for p in std::iter::once(source).chain(targets) {
            if p.face as usize >= self.faces || p.bary.iter().any(|b| !b.is_finite()) {
                return Err(Error::Geometry {
                    context: "heat-method geodesics".into(),
                    message: format!("surface point on face {} is not on this mesh", p.face),
                });
            }
        }
        let from_source = self.solver.distance_from_points(&[*source]);
        Ok(targets
            .iter()
            .map(|t| {
                let from_target = self.solver.distance_from_points(&[*t]);
                0.5 * (self.solver.interpolate(&from_source, t)
                    + self.solver.interpolate(&from_target, source))
            })
            .collect())
    }

    fn diameter(&self) -> Result<f64> {
        Ok(self.solver.diameter())
    }

    fn description(&self) -> String {
        format!(
            "heat method (Crane et al. 2013), t = {}·h²{}",
            self.options.time_factor,
            if self.options.intrinsic_delaunay {
                ", intrinsic Delaunay"
            } else {
                ""
            }
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::shapes;

    #[test]
    fn heat_distances_on_a_sphere_are_close_to_great_circles() {
        let m = shapes::icosphere(1.0, 4);
        let o = HeatOracle::new(&m, HeatOptions::default()).unwrap();
        let a = SurfacePoint::at_corner(0, 0);
        let pa = m.point_at(&a);
        let targets: Vec<SurfacePoint> = [10u32, 900, 3000, 5000]
            .iter()
            .map(|&f| SurfacePoint {
                face: f,
                bary: [0.3, 0.3, 0.4],
            })
            .collect();
        let d = o.distances(&a, &targets).unwrap();
        for (t, d) in targets.iter().zip(d) {
            let gc = pa.normalize().dot(m.point_at(t).normalize()).acos();
            // The heat method smooths: within a few edge lengths (here ~0.2, three edges)
            // it is ~10% short, so only longer distances are held to 3%.
            let tol = if gc > 0.5 { 0.03 * gc } else { 0.15 * gc };
            assert!((d - gc).abs() < tol, "{d} vs {gc}");
        }
        assert!((o.diameter().unwrap() - std::f64::consts::PI).abs() < 0.05);
        assert!(o.description().starts_with("heat method"));
    }
}
