//! `bodymark train --method segment`, `bodymark segment` and `bodymark align` end to end:
//! outputs, warnings on a shape that is not a body, refusal to overwrite, clear errors. The
//! training round trip needs the body assets (skips when they are missing and BODYMARK_ASSETS is
//! unset).

mod common;
use bodymark_data::format::PartsFile;
use bodymark_mesh::shapes;
use common::{bodymark, have_assets, stderr};
use std::process::Output;

fn ok(o: &Output) {
    assert!(o.status.success(), "failed: {}", stderr(o));
}

#[test]
fn a_sphere_is_segmented_with_a_clear_warning_and_files_are_not_overwritten() {
    let d = tempfile::tempdir().unwrap();
    bodymark_mesh::io::write(&d.path().join("ball.ply"), &shapes::icosphere(0.3, 4)).unwrap();
    let o = bodymark(
        &[
            "segment",
            "ball.ply",
            "-o",
            "ball.parts.json",
            "--frame",
            "ball.frame.json",
        ],
        d.path(),
    );
    ok(&o);
    let e = stderr(&o);
    assert!(e.contains("does not look like a human body"), "{e}");
    assert!(e.contains("low confidence"), "{e}");
    let parts = PartsFile::read(&d.path().join("ball.parts.json")).unwrap();
    assert_eq!(parts.parts.len(), 14);
    assert_eq!(parts.labels.len(), 2562);
    let frame: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.path().join("ball.frame.json")).unwrap()).unwrap();
    assert!(
        frame["confidence"]["frame"].as_f64().unwrap() < 0.2,
        "{frame}"
    );
    assert_eq!(frame["warnings"][0]["kind"], "not_a_body", "{frame}");
    // Never over an existing file without --force.
    let o = bodymark(&["segment", "ball.ply", "-o", "ball.parts.json"], d.path());
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("refusing to overwrite"),
        "{}",
        stderr(&o)
    );
    // align: the output may not be the input.
    let o = bodymark(&["align", "ball.ply", "-o", "ball.ply"], d.path());
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("the output is the input"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn train_segment_errors_name_the_problem() {
    let d = tempfile::tempdir().unwrap();
    let data = d.path().join("data");
    std::fs::create_dir(&data).unwrap();
    bodymark_mesh::io::write(&data.join("a.ply"), &shapes::icosphere(0.3, 2)).unwrap();
    // No part labels.
    let o = bodymark(
        &[
            "train", "--method", "segment", "--data", "data", "-o", "m.bmseg",
        ],
        d.path(),
    );
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("a.parts.json is missing"),
        "{}",
        stderr(&o)
    );
    // An unknown setting lists the known ones.
    let o = bodymark(
        &[
            "train", "--method", "segment", "--data", "data", "--set", "roundz=3", "-o", "m.bmseg",
        ],
        d.path(),
    );
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("unknown setting 'roundz'") && e.contains("rounds"),
        "{e}"
    );
    // The same directory twice would count its samples double.
    let o = bodymark(
        &[
            "train",
            "--method",
            "template-nn",
            "--data",
            "data",
            "--data",
            "data",
            "-o",
            "t.bmm",
        ],
        d.path(),
    );
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("the same directory is given twice"),
        "{}",
        stderr(&o)
    );
    assert!(!d.path().join("m.bmseg").exists());
}

#[test]
fn train_then_segment_and_align_with_the_trained_model() {
    if !have_assets() {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    for (dir, seed) in [("a", "1"), ("b", "2")] {
        ok(&bodymark(
            &[
                "--quiet",
                "synth",
                "--count",
                "2",
                "--seed",
                seed,
                "--vertices",
                "1500",
                "--poses",
                "a_pose",
                "--out",
                dir,
            ],
            d.path(),
        ));
    }
    let o = bodymark(
        &[
            "train",
            "--method",
            "segment",
            "--data",
            "a",
            "--data",
            "b",
            "--set",
            "rounds=6",
            "--set",
            "rows_per_mesh=300",
            "-o",
            "m.bmseg",
        ],
        d.path(),
    );
    ok(&o);
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        out.contains("trained segment on 4 meshes (4 subjects"),
        "{out}"
    );
    let bytes = std::fs::read(d.path().join("m.bmseg")).unwrap();
    assert!(bytes.starts_with(b"BODYMARK-SEGMENT\n"));
    // Refuses to replace the model without --force.
    let o = bodymark(
        &[
            "train", "--method", "segment", "--data", "a", "-o", "m.bmseg",
        ],
        d.path(),
    );
    assert!(!o.status.success());
    assert!(stderr(&o).contains("exists"), "{}", stderr(&o));
    // The trained model segments a body into the 14 parts and aligns it.
    ok(&bodymark(
        &[
            "segment",
            "a/000000.ply",
            "--model",
            "m.bmseg",
            "-o",
            "p.parts.json",
            "--render",
            "p.png",
        ],
        d.path(),
    ));
    let parts = PartsFile::read(&d.path().join("p.parts.json")).unwrap();
    let mesh = bodymark_mesh::io::read(&d.path().join("a/000000.ply")).unwrap();
    assert_eq!(parts.labels.len(), mesh.vertex_count());
    let used: std::collections::BTreeSet<i32> = parts.labels.iter().copied().collect();
    assert!(used.len() >= 8, "{used:?}");
    assert!(d.path().join("p.png").metadata().unwrap().len() > 1000);
    ok(&bodymark(
        &[
            "align",
            "a/000000.ply",
            "--model",
            "m.bmseg",
            "-o",
            "al.ply",
            "--frame",
            "al.json",
        ],
        d.path(),
    ));
    let aligned = bodymark_mesh::io::read(&d.path().join("al.ply")).unwrap();
    assert_eq!(aligned.vertex_count(), mesh.vertex_count());
    // Moving into the frame is rigid: edge lengths are kept.
    let e = |m: &bodymark_mesh::Mesh| {
        let f = m.faces[0];
        (m.positions[f[0] as usize] - m.positions[f[1] as usize]).length()
    };
    assert!((e(&aligned) - e(&mesh)).abs() < 1e-3 * e(&mesh).max(1e-9));
    // --no-refine keeps the boundary-centre frame: another up (the learned correction moves it
    // by a little), the same parts.
    ok(&bodymark(
        &[
            "align",
            "a/000000.ply",
            "--model",
            "m.bmseg",
            "-o",
            "raw.ply",
            "--frame",
            "raw.json",
            "--no-refine",
        ],
        d.path(),
    ));
    let up = |f: &str| -> [f64; 3] {
        let v: serde_json::Value =
            serde_json::from_slice(&std::fs::read(d.path().join(f)).unwrap()).unwrap();
        let u = &v["frame"]["up"];
        [0, 1, 2].map(|i| u[i].as_f64().unwrap_or_else(|| panic!("{f}: frame.up {u}")))
    };
    let (a, b) = (up("al.json"), up("raw.json"));
    let angle = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2])
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees();
    assert!(angle > 1e-3 && angle < 15.0, "refined vs raw up: {angle}°");
}
