//! `bodymark fit`, `detect --method fit` and `measure --on fitted|combined` end to end against the
//! built binary on the example body: a closed fitted body in the model's topology close to the
//! scan, parameters with the landmarks and the dense correspondence, no overwriting without
//! `--force`, the fitted body's sheet agreeing with the scan's, and a sphere refused.

mod common;
use bodymark_data::format::{LandmarkFile, MeasurementFile};
use bodymark_mesh::{io, shapes};
use common::{have_assets, stderr};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Run the binary in `dir` with the body assets found from anywhere.
fn run(args: &[&str], dir: &Path) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_bodymark"));
    c.args(args).current_dir(dir);
    if std::env::var_os("BODYMARK_ASSETS").is_none() {
        c.env("BODYMARK_ASSETS", repo().join("assets/anny"));
    }
    c.output().expect("run bodymark")
}

#[test]
fn the_example_body_is_fitted_measured_and_landmarked() {
    if !have_assets() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::copy(repo().join("examples/body.ply"), d.join("body.ply")).unwrap();
    let o = run(
        &[
            "fit",
            "body.ply",
            "--params",
            "body.fit.json",
            "--render",
            "fit.png",
        ],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("fitted in"), "{}", stderr(&o));
    let scan = io::read(&d.join("body.ply")).unwrap();
    let fitted = io::read(&d.join("body.fitted.ply")).unwrap();
    assert_eq!(fitted.vertex_count(), 13_348);
    // closed: every edge shared by two triangles
    let loops = bodymark_mesh::holes::boundary_loops(&fitted);
    assert!(loops.is_empty(), "{} boundary loops", loops.len());
    assert!(d.join("fit.png").metadata().unwrap().len() > 10_000);
    let p: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("body.fit.json")).unwrap()).unwrap();
    let r = &p["residuals"];
    let s2b = r["scan_to_body_mean_mm"].as_f64().unwrap();
    let b2s = r["body_to_scan_mean_mm"].as_f64().unwrap();
    assert!(s2b < 5.0 && b2s < 5.0, "residuals {r}");
    assert_eq!(p["landmarks"].as_array().unwrap().len(), 44);
    let corr = p["correspondence"]["scan_to_body"].as_array().unwrap();
    assert_eq!(corr.len(), scan.vertex_count());
    assert!(corr.iter().all(|c| c.as_u64().unwrap() < 13_348));
    assert!(p["pose_degrees"]["upperleg01.L"].as_array().is_some());
    let before = std::fs::read(d.join("body.fitted.ply")).unwrap();
    // no overwriting without --force
    let o = run(&["fit", "body.ply", "-q"], d);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("exists"), "{}", stderr(&o));
    assert_eq!(std::fs::read(d.join("body.fitted.ply")).unwrap(), before);

    // the fitted body's sheet against the scan's
    let o = run(
        &["measure", "body.ply", "-o", "scan.measurements.json", "-q"],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(
        &[
            "measure",
            "body.ply",
            "--on",
            "fitted",
            "-o",
            "fit.measurements.json",
            "-q",
        ],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let a = MeasurementFile::read(&d.join("scan.measurements.json")).unwrap();
    let b = MeasurementFile::read(&d.join("fit.measurements.json")).unwrap();
    for (n, tol) in [
        ("stature", 0.01),
        ("hip_girth", 0.03),
        ("body_volume", 0.03),
    ] {
        let (x, y) = (a.get(n).unwrap().value, b.get(n).unwrap().value);
        assert!((x - y).abs() <= tol * x, "{n}: scan {x}, fitted {y}");
    }

    // the scan with the fitted body under its holes: a hole cut at the front of the hips
    // (faces within 6 cm of the front of the scan's hip tape) costs the hip girth little
    let tape = a.get("hip_girth").unwrap().path.clone().unwrap();
    let at = |k: usize| bodymark_mesh::DVec3::from_array(tape[k]);
    let centre = (0..tape.len()).map(at).sum::<bodymark_mesh::DVec3>() / tape.len() as f64;
    let front = (0..tape.len())
        .map(at)
        .max_by(|p, q| p.distance(centre).total_cmp(&q.distance(centre)))
        .unwrap();
    let kept: Vec<[u32; 3]> = scan
        .faces
        .iter()
        .copied()
        .filter(|t| {
            let c = t
                .iter()
                .map(|&v| scan.positions[v as usize])
                .sum::<bodymark_mesh::DVec3>()
                / 3.0;
            c.distance(front) > 0.06
        })
        .collect();
    assert!(kept.len() + 20 < scan.faces.len());
    let holed = bodymark_mesh::Mesh::new(scan.positions.clone(), kept).unwrap();
    io::write(&d.join("holed.ply"), &holed).unwrap();
    for (mesh, out) in [
        ("body.ply", "comb.measurements.json"),
        ("holed.ply", "holed.measurements.json"),
    ] {
        let o = run(&["measure", mesh, "--on", "combined", "-o", out, "-q"], d);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let c = MeasurementFile::read(&d.join("comb.measurements.json")).unwrap();
    let h = MeasurementFile::read(&d.join("holed.measurements.json")).unwrap();
    assert_eq!(
        c.extra["measured_on"],
        "scan, with the fitted body under its holes"
    );
    assert!(h.extra["holes_filled"].as_u64().unwrap() >= 1);
    for (n, tol) in [
        ("stature", 0.01),
        ("hip_girth", 0.03),
        ("volume_torso", 0.05),
    ] {
        let (x, y) = (a.get(n).unwrap().value, c.get(n).unwrap().value);
        assert!((x - y).abs() <= tol * x, "{n}: scan {x}, combined {y}");
    }
    let (x, y) = (
        c.get("hip_girth").unwrap().value,
        h.get("hip_girth").unwrap().value,
    );
    assert!((x - y).abs() <= 0.01 * x, "hip girth: whole {x}, holed {y}");

    // scanner noise: 1.5 mm (uniform, along the normals) on every vertex inflates the tapes
    // and the area; the combined sheet takes it off against the fitted body unless told not to
    let normals = scan.vertex_normals();
    let mut noisy = scan.clone();
    for (i, p) in noisy.positions.iter_mut().enumerate() {
        let x = (i as u64 + 7).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        let x = (x ^ (x >> 29)).wrapping_mul(0xBF58_476D_1CE4_E5B9) >> 11;
        let u = x as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
        *p += normals[i] * (0.0015 * u); // the example body is in metres
    }
    io::write(&d.join("noisy.ply"), &noisy).unwrap();
    for (extra, out) in [
        (None, "noisy.measurements.json"),
        (Some("--keep-noise"), "raw.measurements.json"),
    ] {
        let mut args = vec!["measure", "noisy.ply", "--on", "combined", "-o", out, "-q"];
        args.extend(extra);
        let o = run(&args, d);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let dn = MeasurementFile::read(&d.join("noisy.measurements.json")).unwrap();
    let raw = MeasurementFile::read(&d.join("raw.measurements.json")).unwrap();
    assert!(!raw.extra.contains_key("denoised"));
    let kept = dn.extra["denoised"]["detail_kept"].as_f64().unwrap();
    let noise = dn.extra["denoised"]["noise_estimate_mm"].as_f64().unwrap();
    // the example body is coarse (4,000 vertices, 22 mm edges): its clean facets already
    // spread 0.7 mm against the fit, and the allowance grows with the edge
    let clean_kept = c.extra["denoised"]["detail_kept"].as_f64().unwrap();
    let clean_spread = c.extra["denoised"]["detail_rms_mm"].as_f64().unwrap();
    let noisy_spread = dn.extra["denoised"]["detail_rms_mm"].as_f64().unwrap();
    let allowed = dn.extra["denoised"]["allowed_detail_rms_mm"]
        .as_f64()
        .unwrap();
    assert!(allowed > 0.3, "allowance {allowed} mm for 22 mm edges");
    assert!(
        noisy_spread > 1.3 * clean_spread,
        "spread clean {clean_spread}, noisy {noisy_spread}"
    );
    assert!(
        kept < 0.8 && kept < clean_kept,
        "detail kept {kept} (clean {clean_kept})"
    );
    assert!(noise > 0.4 && noise < 1.5, "noise estimate {noise} mm");
    // summed over the girths and the area, the filtered sheet is closer to the clean scan's
    let girths = [
        "neck_girth",
        "waist_girth",
        "hip_girth",
        "thigh_girth_l",
        "thigh_girth_r",
        "calf_girth_l",
        "calf_girth_r",
        "knee_girth_l",
        "knee_girth_r",
    ];
    let off = |m: &MeasurementFile| -> f64 {
        girths
            .iter()
            .map(|n| (m.get(n).unwrap().value - c.get(n).unwrap().value).abs())
            .sum()
    };
    assert!(
        off(&dn) < 0.6 * off(&raw),
        "girths off by {} (filtered) and {} (raw) mm",
        off(&dn),
        off(&raw)
    );
    let area = |m: &MeasurementFile| m.get("surface_area").unwrap().value;
    let (ac, ad, ar) = (area(&c), area(&dn), area(&raw));
    assert!(ar > ac, "noise adds area: clean {ac}, raw {ar}");
    assert!(
        (ad - ac).abs() < 0.5 * (ar - ac),
        "area: clean {ac}, filtered {ad}, raw {ar}"
    );
    // the filter needs the fitted body
    let o = run(
        &["measure", "body.ply", "--keep-noise", "-o", "x.json", "-q"],
        d,
    );
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--on combined"), "{}", stderr(&o));

    // the fit landmarker
    let o = run(
        &[
            "detect",
            "body.ply",
            "--method",
            "fit",
            "-o",
            "fit.landmarks.json",
            "-q",
        ],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let lf = LandmarkFile::read(&d.join("fit.landmarks.json")).unwrap();
    assert_eq!(lf.landmarks.len(), 44);
    assert_eq!(lf.extra["method"], "fit");
}

#[test]
fn a_body_in_the_wrong_units_is_refused_not_fitted() {
    if !have_assets() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::copy(repo().join("examples/body.ply"), d.join("body.ply")).unwrap();
    // a body in metres declared as millimetres: a 1.7 mm person
    let o = run(&["fit", "body.ply", "--units", "mm"], d);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("units"), "{e}");
    assert!(!d.join("body.fitted.ply").exists());
}

#[test]
fn a_sphere_is_refused_not_fitted() {
    if !have_assets() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    io::write(&d.join("ball.ply"), &shapes::icosphere(0.8, 4)).unwrap();
    let o = run(&["fit", "ball.ply", "--units", "m"], d);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("ball.ply"), "{e}");
    assert!(!d.join("ball.fitted.ply").exists());
}
