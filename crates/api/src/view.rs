//! `view`: the viewer page of a mesh and its sidecars.

use anyhow::{bail, Context};
use bodymark_data::format::{LandmarkFile, MeasurementFile, PartsFile};
use bodymark_mesh::{DVec3, Mesh, Units};
pub use bodymark_view::ViewOptions;

/// What a page shows beside the mesh.
#[derive(Debug, Clone, Default)]
pub struct Sidecars {
    /// Landmarks to show and edit.
    pub landmarks: Option<LandmarkFile>,
    /// Ground truth, drawn with error lines.
    pub truth: Option<LandmarkFile>,
    /// Part labels of the mesh's vertices.
    pub parts: Option<PartsFile>,
    /// Measurements, drawn as tapes.
    pub measurements: Option<MeasurementFile>,
}

/// The body frame (up, front) from the segmentation, else `None` (the page guesses it).
pub fn frame_of(mesh: &Mesh) -> Option<(DVec3, DVec3)> {
    let seg = bodymark_segment::Segmenter::default_model().ok()?;
    seg.segment(mesh).ok().map(|r| (r.frame.up, r.frame.front))
}

/// The viewer page of `mesh` (named `name`, saved edits named `stem.landmarks.json`, `label`
/// in messages): units given, else the landmarks', else guessed when confident.
///
/// # Errors
/// Parts of another vertex count, or a mesh the page cannot be made of.
pub fn page(
    mesh: &Mesh,
    name: &str,
    stem: &str,
    label: &str,
    side: &Sidecars,
    units: Option<Units>,
    opts: &ViewOptions,
) -> anyhow::Result<String> {
    if let Some(p) = &side.parts {
        if p.labels.len() != mesh.vertex_count() {
            bail!(
                "the parts have {} labels but {label} has {} vertices",
                p.labels.len(),
                mesh.vertex_count()
            );
        }
    }
    let units = units
        .or_else(|| side.landmarks.as_ref().map(|l| l.units))
        .filter(|u| *u != Units::Unknown)
        .unwrap_or_else(|| crate::units::units_or_unknown(mesh, Units::Unknown).0);
    let input = bodymark_view::ViewInput {
        name: name.to_string(),
        stem: stem.to_string(),
        units,
        landmarks: side.landmarks.as_ref(),
        truth: side.truth.as_ref(),
        parts: side.parts.as_ref(),
        measurements: side.measurements.as_ref(),
        frame: frame_of(mesh),
    };
    bodymark_view::page(mesh, &input, opts)
        .with_context(|| format!("cannot make the page of {label}"))
}
