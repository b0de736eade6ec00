//! `bodymark render` end to end: files in, PNG out, errors that name the problem.

mod common;
use bodymark_data::format::{LandmarkFile, LandmarkRecord, PartsFile};
use bodymark_mesh::{shapes, DVec3};
use bodymark_render::Image;
use common::{bodymark, stderr};
use std::path::{Path, PathBuf};

/// A sphere of radius 1 (Z up, facing −Y) saved as PLY, with two landmarks and two parts.
fn fixture(dir: &Path) -> PathBuf {
    let mesh = shapes::icosphere(1.0, 3);
    let path = dir.join("ball.ply");
    bodymark_mesh::io::write(&path, &mesh).unwrap();
    let rec = |name: &str, p: DVec3| LandmarkRecord {
        name: name.into(),
        position: p.to_array(),
        vertex: None,
        confidence: None,
    };
    let lm = LandmarkFile {
        mesh: "ball.ply".into(),
        landmarks: vec![
            rec("nose_tip", DVec3::new(0.0, -1.0, 0.0)),
            rec("ear_l", DVec3::new(1.0, 0.0, 0.1)),
        ],
        ..Default::default()
    };
    lm.write(&dir.join("ball.landmarks.json"), false).unwrap();
    let truth = LandmarkFile {
        landmarks: vec![
            rec("nose_tip", DVec3::new(0.1, -0.99, 0.05)),
            rec("ear_l", DVec3::new(0.99, 0.0, 0.0)),
        ],
        ..lm.clone()
    };
    truth
        .write(&dir.join("truth.landmarks.json"), false)
        .unwrap();
    let parts = PartsFile {
        mesh: "ball.ply".into(),
        parts: vec!["hand_l".into(), "hand_r".into()],
        labels: mesh
            .positions
            .iter()
            .map(|p| if p.x > 0.0 { 0 } else { 1 })
            .collect(),
    };
    parts.write(&dir.join("ball.parts.json"), false).unwrap();
    let csv: String = std::iter::once("vertex,height,noise\n".to_string())
        .chain(
            mesh.positions
                .iter()
                .enumerate()
                .map(|(i, p)| format!("{i},{},{}\n", p.z, (i % 7) as f64)),
        )
        .collect();
    std::fs::write(dir.join("values.csv"), csv).unwrap();
    path
}

#[test]
fn renders_landmarks_in_three_views_and_refuses_to_overwrite() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    fixture(d);
    let o = bodymark(
        &[
            "render",
            "ball.ply",
            "--landmarks",
            "ball.landmarks.json",
            "--size",
            "200x240",
            "-o",
            "out.png",
        ],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("out.png"));
    let img = Image::read_png(d.join("out.png")).unwrap();
    assert_eq!(img.width, 3 * 200, "front, side and back by default");
    assert!(img.height > 240, "title and legend add height");
    // The left landmark's blue is in the picture.
    let blue = bodymark_render::LEFT_COLOR;
    assert!(
        img.rgb.chunks(3).any(|p| p == blue),
        "a subject's-left marker is drawn"
    );

    let again = bodymark(
        &[
            "render",
            "ball.ply",
            "--landmarks",
            "ball.landmarks.json",
            "-o",
            "out.png",
        ],
        d,
    );
    assert!(!again.status.success());
    assert!(stderr(&again).contains("--force"), "{}", stderr(&again));
    let before = std::fs::read(d.join("out.png")).unwrap();
    let forced = bodymark(
        &[
            "render",
            "ball.ply",
            "--landmarks",
            "ball.landmarks.json",
            "--size",
            "200x240",
            "-o",
            "out.png",
            "--force",
        ],
        d,
    );
    assert!(forced.status.success(), "{}", stderr(&forced));
    assert_eq!(
        before,
        std::fs::read(d.join("out.png")).unwrap(),
        "same input, same bytes"
    );
}

#[test]
fn default_output_sits_beside_the_mesh() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    fixture(d);
    let o = bodymark(
        &[
            "render", "ball.ply", "--views", "front", "--size", "100x100", "-q",
        ],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(o.stdout.is_empty(), "-q prints nothing");
    let img = Image::read_png(d.join("ball.png")).unwrap();
    assert_eq!(img.width, 100);
}

#[test]
fn truth_parts_and_scalar_colourings() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    fixture(d);
    let o = bodymark(
        &[
            "render",
            "ball.ply",
            "--landmarks",
            "ball.landmarks.json",
            "--truth",
            "truth.landmarks.json",
            "--parts",
            "ball.parts.json",
            "--views",
            "front,yaw30,top",
            "--size",
            "160x160",
            "-o",
            "a.png",
        ],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let img = Image::read_png(d.join("a.png")).unwrap();
    assert_eq!(img.width, 480);
    let o = bodymark(
        &[
            "render",
            "ball.ply",
            "--scalar",
            "values.csv",
            "--column",
            "height",
            "--range",
            "-1,1",
            "--views",
            "front",
            "--size",
            "160x160",
            "--up",
            "z",
            "--front",
            "-y",
            "--wireframe",
            "-o",
            "s.png",
        ],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(Image::read_png(d.join("s.png")).is_ok());
}

#[test]
fn bad_input_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    fixture(d);
    let run = |args: &[&str]| {
        let o = bodymark(args, d);
        assert!(!o.status.success(), "{args:?} should fail");
        (o.status.code(), stderr(&o))
    };
    let (code, e) = run(&["render", "ball.ply", "--views", "sideways", "-o", "x.png"]);
    assert_eq!(code, Some(2), "usage errors exit 2");
    assert!(e.contains("sideways") && e.contains("front"), "{e}");
    let (_, e) = run(&["render", "ball.ply", "--size", "big", "-o", "x.png"]);
    assert!(e.contains("WIDTHxHEIGHT"), "{e}");
    let (_, e) = run(&[
        "render",
        "ball.ply",
        "--scalar",
        "values.csv",
        "-o",
        "x.png",
    ]);
    assert!(
        e.contains("--column") && e.contains("height") && e.contains("noise"),
        "{e}"
    );
    let (_, e) = run(&[
        "render",
        "ball.ply",
        "--scalar",
        "values.csv",
        "--column",
        "hks",
        "-o",
        "x.png",
    ]);
    assert!(e.contains("no column 'hks'"), "{e}");
    let (code, e) = run(&["render", "missing.ply", "-o", "x.png"]);
    assert_eq!(code, Some(2));
    assert!(e.contains("missing.ply"), "{e}");
    // Parts of another mesh.
    let other = PartsFile {
        mesh: "other.ply".into(),
        parts: vec!["head".into()],
        labels: vec![0; 5],
    };
    other.write(&d.join("other.parts.json"), false).unwrap();
    let (code, e) = run(&[
        "render",
        "ball.ply",
        "--parts",
        "other.parts.json",
        "-o",
        "x.png",
    ]);
    assert_eq!(code, Some(2));
    assert!(
        e.contains("other.parts.json") && e.contains("5 labels"),
        "{e}"
    );
    std::fs::write(
        d.join("bad.landmarks.json"),
        "{\"mesh\":\"b\",\"landmarks\":[{\"name\":\"kne_l\",\"position\":[0,0,0]}]}",
    )
    .unwrap();
    let (_, e) = run(&[
        "render",
        "ball.ply",
        "--landmarks",
        "bad.landmarks.json",
        "-o",
        "x.png",
    ]);
    assert!(
        e.contains("bad.landmarks.json") && e.contains("knee_l"),
        "{e}"
    );
    let (_, e) = run(&[
        "render", "ball.ply", "--up", "z", "--front", "z", "-o", "x.png",
    ]);
    assert!(e.contains("parallel"), "{e}");
    assert!(!d.join("x.png").exists(), "failed runs write nothing");
}
