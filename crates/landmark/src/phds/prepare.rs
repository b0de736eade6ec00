//! Turning a dataset sample into what `phds` trains on: working mesh, segments, features and
//! label fields.

use super::features::{vertex_features, VertexFeatures};
use super::label_field::label_field;
use super::settings::{PartSource, PhdsSettings};
use super::working_mesh::WorkingMesh;
use crate::{Error, Result};
use bodymark_data::catalog::{parts17_to_parts14, PARTS14, PARTS17};
use bodymark_data::dataset::Sample;
use bodymark_data::format::PartsFile;
use bodymark_mesh::bvh::Bvh;
use bodymark_mesh::{DVec3, Mesh};
use bodymark_spectral::geodesic::{HeatDistanceSolver, HeatOptions};

/// One training body, ready for the regressors.
#[derive(Debug, Clone)]
pub struct PreparedSample {
    /// The working mesh.
    pub working: WorkingMesh,
    /// `parts14` label of every working vertex.
    pub parts: Vec<i32>,
    /// Features of every working vertex.
    pub features: VertexFeatures,
    /// Per requested landmark, the label field on the working mesh (`None` when the ground
    /// truth lacks the landmark).
    pub labels: Vec<Option<Vec<f32>>>,
    /// Geodesic diameter of the working mesh (its units).
    pub diameter: f64,
}

/// The `parts14` index of every vertex of a parts file written with `parts14` or `parts17`
/// names (`-1` where unlabelled).
///
/// # Errors
/// [`Error::Input`] when the file uses side-less `parts8` names (`upper_arm`, …), which cannot
/// tell left from right.
pub fn parts14_of(pf: &PartsFile) -> Result<Vec<i32>> {
    let map: Vec<i32> = pf
        .parts
        .iter()
        .map(|name| {
            if let Some(i) = PARTS14.iter().position(|p| p == name) {
                Ok(i as i32)
            } else if let Some(i) = PARTS17.iter().position(|p| p == name) {
                Ok(parts17_to_parts14(i) as i32)
            } else {
                Err(Error::Input(format!(
                    "part '{name}' has no side; phds needs parts14 or parts17 labels \
                     (left and right told apart)"
                )))
            }
        })
        .collect::<Result<_>>()?;
    Ok(pf
        .labels
        .iter()
        .map(|&l| if l >= 0 { map[l as usize] } else { -1 })
        .collect())
}

/// Carry per-vertex labels from `input` to the vertices of `working` (the label of the input
/// vertex nearest to each working vertex's closest input point).
pub fn transfer_labels(input: &Mesh, labels: &[i32], working: &Mesh) -> Vec<i32> {
    use rayon::prelude::*;
    let bvh = Bvh::new(input);
    working
        .positions
        .par_iter()
        .map(|&x| match bvh.try_closest_point(x) {
            Some(h) => labels[input.nearest_corner(&h.point) as usize],
            None => -1,
        })
        .collect()
}

impl PreparedSample {
    /// Read a dataset sample (mesh, `.landmarks.json`, and `.parts.json` unless the settings
    /// train on the segmenter's parts) and prepare it.
    ///
    /// # Errors
    /// Reading errors; [`Error::Input`] when the parts do not match the mesh.
    pub fn from_sample(
        s: &Sample,
        landmarks: &[&'static str],
        settings: &PhdsSettings,
    ) -> Result<PreparedSample> {
        let mesh = s.load_mesh()?;
        let truth = s.load_truth()?;
        let parts = match settings.train_parts {
            PartSource::Truth => {
                let pf = s
                    .load_parts()?
                    .ok_or_else(|| Error::Input("no .parts.json".into()))?;
                if pf.labels.len() != mesh.vertex_count() {
                    return Err(Error::Input(format!(
                        "{} part labels for a mesh of {} vertices",
                        pf.labels.len(),
                        mesh.vertex_count()
                    )));
                }
                parts14_of(&pf)?
            }
            PartSource::Predicted => {
                let segmenter = bodymark_segment::Segmenter::default_model()
                    .map_err(|e| Error::Other(format!("the embedded segmenter: {e}")))?;
                super::segment_mesh(&segmenter, &mesh)?.parts14
            }
        };
        let points: Vec<Option<DVec3>> = landmarks
            .iter()
            .map(|n| truth.get(n).map(|r| DVec3::from_array(r.position)))
            .collect();
        PreparedSample::from_mesh(&mesh, &parts, &points, settings)
    }

    /// Prepare a mesh with `parts14` labels per input vertex and ground-truth positions (input
    /// coordinates) of the requested landmarks.
    ///
    /// # Errors
    /// Working-mesh, feature and geodesic errors.
    pub fn from_mesh(
        mesh: &Mesh,
        parts14: &[i32],
        truth: &[Option<DVec3>],
        settings: &PhdsSettings,
    ) -> Result<PreparedSample> {
        let working = WorkingMesh::new(mesh, settings.working_vertices)?;
        let parts = transfer_labels(mesh, parts14, &working.mesh);
        let features = vertex_features(&working.mesh, &parts, &settings.features)?;
        let heat = HeatDistanceSolver::new(&working.mesh, HeatOptions::default())
            .map_err(|e| Error::Input(format!("geodesic distances: {e}")))?;
        let diameter = heat.diameter();
        let bvh = Bvh::new(&working.mesh);
        let labels = truth
            .iter()
            .map(|p| {
                p.map(|x| {
                    let sp = bvh.closest_point(x).point;
                    let d = heat.distance_from_points(&[sp]);
                    label_field(&d, diameter, &settings.labels)
                })
            })
            .collect();
        Ok(PreparedSample {
            working,
            parts,
            features,
            labels,
            diameter,
        })
    }
}
