//! The units of a mesh: the user's, else a confident guess from the body's size.

use anyhow::{bail, Context};
use bodymark_data::format::LandmarkFile;
use bodymark_mesh::{Mesh, Units};

/// The units of `mesh` and metres per unit: the user's, else a confident guess (then `true`).
/// `label` names the mesh in messages (its path, or `"the mesh"`).
///
/// # Errors
/// When no units are given and the guess is not confident, or the units have no scale.
pub fn units_for(
    mesh: &Mesh,
    label: &str,
    units: Option<Units>,
) -> anyhow::Result<(Units, f64, bool)> {
    let (u, guessed) = match units {
        Some(u) if u != Units::Unknown => (u, false),
        _ => match bodymark_mesh::orient::confident_units(mesh) {
            Ok(u) => (u, true),
            Err(best) => bail!(
                "{label}: cannot tell the mesh's units from its size (best guess '{}', not confident); pass --units m|cm|mm|in",
                best.as_str()
            ),
        },
    };
    let m = u
        .to_metres()
        .with_context(|| format!("units '{}' have no scale", u.as_str()))?;
    Ok((u, m, guessed))
}

/// The units to record for `mesh`: the user's, else the guess when it is confident (then
/// `true`), else [`Units::Unknown`] (landmarks need no scale).
pub fn units_or_unknown(mesh: &Mesh, units: Units) -> (Units, bool) {
    if units != Units::Unknown {
        return (units, false);
    }
    match bodymark_mesh::orient::confident_units(mesh) {
        Ok(u) => (u, true),
        Err(_) => (Units::Unknown, false),
    }
}

/// Check that a landmark file (named `label` in messages) is in the mesh's `units` (or in
/// unknown units).
///
/// # Errors
/// When the file's units differ from the mesh's.
pub fn check_landmark_units(lf: &LandmarkFile, label: &str, units: Units) -> anyhow::Result<()> {
    if lf.units != Units::Unknown && lf.units != units {
        bail!(
            "{label}: the landmarks are in '{}' but the mesh is in '{}'; pass --units {}",
            lf.units.as_str(),
            units.as_str(),
            lf.units.as_str()
        );
    }
    Ok(())
}
