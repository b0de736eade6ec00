//! `fit`: the body model fitted to a scan, and the parameters document `fit --params` writes.

use anyhow::Context;
use bodymark_data::format::LandmarkFile;
use bodymark_fit::{FitModel, FitOptions, Fitter, GuideLandmark, ScanFit};
use bodymark_mesh::{DVec3, Mesh, Units};
use std::time::Instant;

/// Guide landmarks from a landmark file (named `label` in messages), checked against the
/// mesh's units.
///
/// # Errors
/// When the file's units differ from the mesh's.
pub fn guide_from(
    lf: &LandmarkFile,
    label: &str,
    units: Units,
) -> anyhow::Result<Vec<GuideLandmark>> {
    crate::units::check_landmark_units(lf, label, units)?;
    Ok(lf
        .landmarks
        .iter()
        .map(|l| GuideLandmark {
            name: l.name.clone(),
            position: DVec3::from_array(l.position),
            confidence: l.confidence.unwrap_or(1.0),
        })
        .collect())
}

/// The fitter on the built-in body model, prepared once per process (a directory run fits
/// every mesh with the same one).
///
/// # Errors
/// When the body assets cannot be found or read.
pub fn fitter() -> anyhow::Result<&'static Fitter<'static>> {
    static F: std::sync::OnceLock<Result<Fitter<'static>, String>> = std::sync::OnceLock::new();
    F.get_or_init(|| {
        let model = bodymark_fit::builtin_model().map_err(|e| e.to_string())?;
        let fm = FitModel::new(model).map_err(|e| e.to_string())?;
        Ok(Fitter::new(fm, &FitOptions::default()))
    })
    .as_ref()
    .map_err(|e| anyhow::anyhow!("{e}"))
}

/// One mesh fitted.
pub struct FitOne {
    /// The mesh's units (given or guessed).
    pub units: Units,
    /// The fit.
    pub fit: ScanFit,
    /// Seconds it took.
    pub seconds: f64,
}

/// Fit the body model to `mesh` (named `label` in messages), starting from `guide`'s
/// landmarks (a landmark file and its label) when given, else from the default detector's.
///
/// # Errors
/// Units that cannot be told, guide landmarks in other units, or a mesh the fitter refuses
/// (not a body).
pub fn fit(
    fitter: &Fitter,
    mesh: &Mesh,
    label: &str,
    guide: Option<(&LandmarkFile, &str)>,
    units: Option<Units>,
    opts: &FitOptions,
) -> anyhow::Result<FitOne> {
    let t = Instant::now();
    let (units, mpu, _) = crate::units_for(mesh, label, units)?;
    let guide = guide.map(|(lf, l)| guide_from(lf, l, units)).transpose()?;
    let fit = bodymark_fit::fit_scan(fitter, mesh, mpu, guide.as_deref(), opts)
        .with_context(|| format!("{label}: cannot fit the body model"))?;
    Ok(FitOne {
        units,
        fit,
        seconds: t.elapsed().as_secs_f64(),
    })
}

/// The parameters document (`fit --params`): shape, pose, scale, residuals, landmarks and the
/// dense correspondence of `mesh` (named `name`) to the fitted body.
pub fn params_json(fitter: &Fitter, mesh: &Mesh, name: &str, f: &FitOne) -> serde_json::Value {
    use serde_json::json;
    let fm = &fitter.fm;
    let st = &f.fit.fitted.state;
    let local = fm.local_rotations(&f.fit.fitted.frames, st);
    let mut pose = serde_json::Map::new();
    for &j in &fm.fit_bones {
        let e = bodymark_fit::kinematics::euler_from(local[j]);
        pose.insert(
            fm.model.rig.bones[j].name.clone(),
            json!(e.map(|x| (x.to_degrees() * 1000.0).round() / 1000.0)),
        );
    }
    let shape: serde_json::Map<String, serde_json::Value> = fm
        .shape_names
        .iter()
        .zip(&st.shape)
        .map(|(n, v)| (n.clone(), json!(v)))
        .collect();
    let mpu = f.units.to_metres().unwrap_or(1.0);
    let fitted_mesh = &f.fit.fitted.mesh;
    let lms: Vec<serde_json::Value> = fm
        .landmarks
        .iter()
        .map(|l| {
            let x = fitted_mesh.point_at(&l.point);
            let on = f.fit.landmarks.iter().find(|d| d.name == l.name);
            json!({
                "name": l.name,
                "fitted": x.to_array(),
                "on_scan": on.map(|d| d.position.to_array()),
                "distance_mm": on.map(|d| d.position.distance(x) * mpu * 1000.0),
            })
        })
        .collect();
    let bvh = bodymark_mesh::bvh::Bvh::new(fitted_mesh);
    let corr: Vec<u32> = {
        use rayon::prelude::*;
        mesh.positions
            .par_iter()
            .map(|&x| fitted_mesh.nearest_corner(&bvh.closest_point(x).point))
            .collect()
    };
    json!({
        "mesh": name,
        "units": f.units.as_str(),
        "bodymark_version": crate::VERSION,
        "model": "MakeHuman hm08 skin (13,348 vertices), anny 0.6.2 assets",
        "phenotype": fm.phenotype(&st.shape),
        "shape": shape,
        "pose_degrees": pose,
        "pose_convention": "per bone, Blender Euler XYZ in the bone's rest frame, relative to the A pose; the root's rotation is the global orientation",
        "scale": st.scale,
        "translation": (st.translation / mpu).to_array(),
        "frame": {"up": f.fit.frame.0.to_array(), "front": f.fit.frame.1.to_array()},
        "residuals": f.fit.fitted.residuals,
        "residuals_shape_and_pose": f.fit.fitted.residuals_blend,
        "costs": f.fit.fitted.costs,
        "timings_s": {
            "detector": f.fit.detector_seconds,
            "stages": f.fit.fitted.timings,
            "total": f.seconds,
        },
        "warnings": f.fit.warnings,
        "landmarks": lms,
        "correspondence": {
            "what": "for every scan vertex, the nearest vertex of the fitted body (its index in the model's skin topology, the same for every fit)",
            "scan_to_body": corr,
        },
    })
}
