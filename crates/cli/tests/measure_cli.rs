//! `bodymark measure` end to end against the built binary: the measurement sheet of the
//! example body (plausible values, catalog units, a picture), the same body in millimetres
//! giving the same numbers, never overwriting without `--force`, and bad input (a sphere,
//! unknown names, landmarks in other units, a broken file in a directory) giving clear
//! errors.

mod common;
use bodymark_data::format::{LandmarkFile, MeasurementFile};
use bodymark_mesh::{io, shapes};
use common::{bodymark, stderr};
use std::path::{Path, PathBuf};

fn example_body() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/body.ply")
}

#[test]
fn the_example_body_is_measured_the_same_in_metres_and_millimetres() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::copy(example_body(), d.join("body.ply")).unwrap();
    // landmarks first (so that both runs read the same ones)
    let o = bodymark(
        &["detect", "body.ply", "-o", "body.landmarks.json", "-q"],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = bodymark(
        &[
            "measure",
            "body.ply",
            "--landmarks",
            "body.landmarks.json",
            "--render",
            "tapes.png",
            "-q",
        ],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(d.join("tapes.png").metadata().unwrap().len() > 10_000);
    let m = MeasurementFile::read(&d.join("body.measurements.json")).unwrap();
    assert!(
        m.measurements.len() >= 55,
        "{} measurements",
        m.measurements.len()
    );
    let v = |f: &MeasurementFile, n: &str| f.get(n).unwrap_or_else(|| panic!("{n} missing")).value;
    assert!(
        (1400.0..2100.0).contains(&v(&m, "stature")),
        "stature {}",
        v(&m, "stature")
    );
    assert!(v(&m, "waist_girth") < v(&m, "hip_girth"));
    assert!(
        v(&m, "crotch_height") < v(&m, "waist_height") && v(&m, "waist_height") < v(&m, "stature")
    );
    assert!((25.0..150.0).contains(&v(&m, "body_volume")));
    assert!(m
        .get("chest_girth")
        .unwrap()
        .path
        .as_ref()
        .is_some_and(|p| p.len() >= 8));

    // The same body in millimetres, with its landmarks scaled: the same sheet.
    let mut mm = io::read(&d.join("body.ply")).unwrap();
    mm.scale(1000.0);
    io::write(&d.join("body_mm.ply"), &mm).unwrap();
    let mut lf = LandmarkFile::read(&d.join("body.landmarks.json")).unwrap();
    lf.units = bodymark_mesh::Units::Millimetres;
    for l in &mut lf.landmarks {
        for x in &mut l.position {
            *x *= 1000.0;
        }
    }
    lf.write(&d.join("body_mm.landmarks.json"), false).unwrap();
    let o = bodymark(
        &[
            "measure",
            "body_mm.ply",
            "--landmarks",
            "body_mm.landmarks.json",
            "--units",
            "mm",
            "-q",
        ],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let m2 = MeasurementFile::read(&d.join("body_mm.measurements.json")).unwrap();
    for name in [
        "stature",
        "waist_girth",
        "hip_girth",
        "neck_girth",
        "thigh_girth_l",
        "arm_length_r",
    ] {
        assert!(
            (v(&m, name) - v(&m2, name)).abs() < 0.01 * v(&m, name),
            "{name}: {} vs {}",
            v(&m, name),
            v(&m2, name)
        );
    }
    assert!((v(&m, "body_volume") - v(&m2, "body_volume")).abs() < 0.005 * v(&m, "body_volume"));

    // Never replaced without --force; the old file stays as it was.
    let before = std::fs::read(d.join("body.measurements.json")).unwrap();
    let o = bodymark(
        &["measure", "body.ply", "--landmarks", "body.landmarks.json"],
        d,
    );
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("body.measurements.json"),
        "{}",
        stderr(&o)
    );
    assert_eq!(
        std::fs::read(d.join("body.measurements.json")).unwrap(),
        before
    );

    // Landmarks in other units than the mesh: a clear error, nothing written.
    let o = bodymark(
        &[
            "measure",
            "body.ply",
            "--landmarks",
            "body_mm.landmarks.json",
            "-o",
            "x.json",
        ],
        d,
    );
    assert!(
        !o.status.success() && stderr(&o).contains("units"),
        "{}",
        stderr(&o)
    );
    assert!(!d.join("x.json").exists());
    // An unknown measurement name.
    let o = bodymark(
        &[
            "measure",
            "body.ply",
            "--only",
            "waist_grith",
            "-o",
            "y.json",
        ],
        d,
    );
    assert!(
        !o.status.success() && stderr(&o).contains("waist_grith"),
        "{}",
        stderr(&o)
    );
    // CSV.
    let o = bodymark(
        &[
            "measure",
            "body.ply",
            "--landmarks",
            "body.landmarks.json",
            "--only",
            "stature,waist_girth",
            "-o",
            "s.csv",
            "-q",
        ],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(d.join("s.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
    assert!(csv.lines().nth(1).unwrap().starts_with("stature,"));
}

#[test]
fn a_directory_goes_on_past_bad_files_and_a_sphere_is_not_measured_as_a_body() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir(d.join("in")).unwrap();
    std::fs::copy(example_body(), d.join("in/body.ply")).unwrap();
    std::fs::write(
        d.join("in/broken.ply"),
        b"ply\nformat ascii 1.0\nelement vertex 3\n",
    )
    .unwrap();
    let s = shapes::icosphere(0.9, 4);
    io::write(&d.join("in/ball.ply"), &s).unwrap();
    let o = bodymark(&["measure", "in", "--out", "out", "--units", "m"], d);
    assert!(
        !o.status.success(),
        "failures must make the exit status non-zero"
    );
    let e = stderr(&o);
    assert!(!e.contains("panicked"), "{e}");
    assert!(e.contains("broken.ply"), "{e}");
    assert!(d.join("out/body.measurements.json").exists(), "{e}");
    assert!(!d.join("out/broken.measurements.json").exists());
    // the sphere: refused, or measured with warnings — never a confident body
    if let Ok(f) = MeasurementFile::read(&d.join("out/ball.measurements.json")) {
        assert!(
            f.extra.contains_key("warnings"),
            "a sphere measured without a warning"
        );
        let low = f.measurements.iter().filter(|m| m.confidence < 0.3).count();
        assert!(
            low * 2 >= f.measurements.len(),
            "{low} of {} low",
            f.measurements.len()
        );
    } else {
        assert!(e.contains("ball.ply"), "{e}");
    }
}
