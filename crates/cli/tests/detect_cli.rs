//! `bodymark detect` with the built-in `phds` model, end to end against the built binary: the
//! README's main-job command on `examples/body.ply`, never overwriting without `--force`, and
//! bad input (empty mesh, a chair, a hand on its own) giving a clear error or low confidence.

mod common;
use bodymark_data::format::LandmarkFile;
use bodymark_mesh::{io, shapes, DVec3, Mesh};
use common::{bodymark, stderr};
use std::path::{Path, PathBuf};
use std::process::Output;

fn example_body() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/body.ply")
}

fn read_landmarks(p: &Path) -> LandmarkFile {
    serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap()
}

fn assert_clean_failure(o: &Output, what: &str) {
    assert!(!o.status.success(), "{what}: expected an error");
    let e = stderr(o);
    assert!(!e.contains("panicked"), "{what}: panic: {e}");
    assert!(e.contains("error"), "{what}: no error message: {e}");
}

/// Either a clear error, or every landmark at low confidence with a warning.
fn assert_error_or_low_confidence(o: &Output, out: &Path, what: &str) {
    let e = stderr(o);
    assert!(!e.contains("panicked"), "{what}: panic: {e}");
    if !o.status.success() {
        assert!(e.contains("error"), "{what}: no error message: {e}");
        return;
    }
    let f = read_landmarks(out);
    assert!(
        f.extra.contains_key("warnings"),
        "{what}: no warning in the output"
    );
    for l in &f.landmarks {
        let c = l.confidence.unwrap();
        assert!(c < 0.3, "{what}: {} at confidence {c}", l.name);
    }
}

#[test]
fn main_job_on_the_example_body_and_bad_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::copy(example_body(), d.join("body.ply")).unwrap();
    let args = [
        "detect",
        "body.ply",
        "--render",
        "body.landmarks.png",
        "-o",
        "body.landmarks.json",
    ];
    let o = bodymark(&args, d);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(d.join("body.landmarks.png").metadata().unwrap().len() > 1000);
    let f = read_landmarks(&d.join("body.landmarks.json"));
    assert_eq!(f.landmarks.len(), 44);
    assert_eq!(f.extra["method"], "phds");
    let body = io::read(&d.join("body.ply")).unwrap();
    let height = body.bounding_box().unwrap().diagonal();
    // Sensible: the head top is the highest landmark along the body's long axis and the
    // left heel is nearer the left toe than the right toe.
    let get = |n: &str| {
        let l = f.landmarks.iter().find(|l| l.name == n).unwrap();
        DVec3::from_array(l.position)
    };
    let up = (get("head_top") - (get("heel_l") + get("heel_r")) * 0.5).normalize();
    for l in &f.landmarks {
        assert!(DVec3::from_array(l.position).dot(up) <= get("head_top").dot(up) + 0.02 * height);
    }
    assert!((get("heel_l") - get("toe_l")).length() < (get("heel_l") - get("toe_r")).length());
    let confident = f
        .landmarks
        .iter()
        .filter(|l| l.confidence.unwrap() > 0.3)
        .count();
    assert!(confident >= 40, "only {confident} confident landmarks");

    // Never overwrite without --force; with --force it replaces.
    let o = bodymark(&args, d);
    assert_clean_failure(&o, "second run");
    assert!(stderr(&o).contains("--force"));
    let mut forced = args.to_vec();
    forced.push("--force");
    assert!(bodymark(&forced, d).status.success());
    // MeshLab picked points.
    let o = bodymark(&["detect", "body.ply", "-o", "body.pp"], d);
    assert!(o.status.success(), "{}", stderr(&o));
    let pp = std::fs::read_to_string(d.join("body.pp")).unwrap();
    assert_eq!(pp.matches("<point ").count(), 44);

    // An empty mesh: a clear error.
    std::fs::write(
        d.join("empty.ply"),
        "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n\
         property float z\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n",
    )
    .unwrap();
    let o = bodymark(&["detect", "empty.ply"], d);
    assert_clean_failure(&o, "empty mesh");
    assert!(stderr(&o).contains("empty"), "{}", stderr(&o));

    // A chair: seat, back and four legs.
    let mut chair = Mesh::default();
    let mut add = |lo: DVec3, hi: DVec3| {
        let b = shapes::subdivided_box(lo, hi, 8);
        let base = chair.positions.len() as u32;
        chair.positions.extend(b.positions.iter().copied());
        chair
            .faces
            .extend(b.faces.iter().map(|f| f.map(|v| v + base)));
    };
    add(DVec3::new(0.0, 0.0, 0.45), DVec3::new(0.45, 0.45, 0.5));
    add(DVec3::new(0.0, 0.4, 0.5), DVec3::new(0.45, 0.45, 0.95));
    for (x, y) in [(0.0, 0.0), (0.4, 0.0), (0.0, 0.4), (0.4, 0.4)] {
        add(DVec3::new(x, y, 0.0), DVec3::new(x + 0.05, y + 0.05, 0.45));
    }
    io::write(&d.join("chair.ply"), &chair).unwrap();
    let o = bodymark(&["detect", "chair.ply"], d);
    assert_error_or_low_confidence(&o, &d.join("chair.landmarks.json"), "chair");

    // A hand on its own: the faces within 9 cm of the detected left fingertip.
    let tip = get("fingertip_l");
    let (hand, _) = body.submesh(|fi| {
        body.faces[fi]
            .iter()
            .all(|&v| (body.positions[v as usize] - tip).length() < 0.09)
    });
    assert!(
        hand.face_count() > 50,
        "hand piece of {} faces",
        hand.face_count()
    );
    io::write(&d.join("hand.ply"), &hand).unwrap();
    let o = bodymark(&["detect", "hand.ply"], d);
    assert_error_or_low_confidence(&o, &d.join("hand.landmarks.json"), "hand");
}

#[test]
fn several_methods_share_one_preparation_and_each_writes_its_own_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::copy(example_body(), d.join("body.ply")).unwrap();
    let o = bodymark(&["detect", "body.ply", "--method", "phds,kcca", "-q"], d);
    assert!(o.status.success(), "{}", stderr(&o));
    let phds = read_landmarks(&d.join("body.phds.landmarks.json"));
    let kcca = read_landmarks(&d.join("body.kcca.landmarks.json"));
    assert_eq!(phds.extra["method"], "phds");
    assert_eq!(kcca.extra["method"], "kcca");
    assert_eq!(phds.landmarks.len(), 44);
    assert_eq!(kcca.landmarks.len(), 44);
    assert!(!d.join("body.landmarks.json").exists());
    // The same landmarks as each method alone (the shared preparation changes nothing).
    for (m, shared) in [("phds", &phds), ("kcca", &kcca)] {
        let out = format!("{m}.json");
        let o = bodymark(&["detect", "body.ply", "--method", m, "-o", &out, "-q"], d);
        assert!(o.status.success(), "{}", stderr(&o));
        let alone = read_landmarks(&d.join(&out));
        assert_eq!(alone.landmarks, shared.landmarks, "{m}");
    }
    // Outputs are not replaced without --force, and the errors are clear.
    let o = bodymark(&["detect", "body.ply", "--method", "phds,kcca"], d);
    assert_clean_failure(&o, "existing outputs");
    let o = bodymark(
        &["detect", "body.ply", "--method", "kcca,kcca", "--force"],
        d,
    );
    assert_clean_failure(&o, "a method twice");
    let o = bodymark(
        &[
            "detect",
            "body.ply",
            "--method",
            "phds,kcca",
            "--render",
            "b.png",
            "--force",
        ],
        d,
    );
    assert_clean_failure(&o, "--render with several methods");
    let o = bodymark(&["detect", ".", "--method", "phds,kcca", "--out", "p"], d);
    assert_clean_failure(&o, "several methods on a directory");
    assert!(stderr(&o).contains("once per method"), "{}", stderr(&o));
}
