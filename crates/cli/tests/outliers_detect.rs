//! Issue 13, outliers: `bodymark detect` on `examples/body.ply` (a synthetic 4000-vertex body
//! in metres) with one vertex moved 3 m away, and with a small fragment 2 m away, must give
//! the clean body's landmarks (all 44, within a median of 10 mm) and say what it removed in
//! the output's warnings. Before: a median 69 cm off with 32 of 44 landmarks.

mod common;
use bodymark_data::format::LandmarkFile;
use bodymark_mesh::{io, shapes, DVec3, Mesh};
use common::{bodymark, stderr};
use std::path::Path;

fn detect(d: &Path, mesh: &str) -> LandmarkFile {
    let out = format!("{mesh}.json");
    let o = bodymark(&["detect", mesh, "-o", &out], d);
    assert!(o.status.success(), "{mesh}: {}", stderr(&o));
    serde_json::from_slice(&std::fs::read(d.join(out)).unwrap()).unwrap()
}

fn warnings(f: &LandmarkFile) -> String {
    f.extra
        .get("warnings")
        .map(|w| w.to_string())
        .unwrap_or_default()
}

/// Median and largest distance between the landmarks of `a` and `b` by name, and how many
/// of `a`'s names `b` has.
fn compare(a: &LandmarkFile, b: &LandmarkFile) -> (f64, f64, usize) {
    let mut d: Vec<f64> = a
        .landmarks
        .iter()
        .filter_map(|x| {
            b.landmarks
                .iter()
                .find(|y| y.name == x.name)
                .map(|y| DVec3::from_array(x.position).distance(DVec3::from_array(y.position)))
        })
        .collect();
    let n = d.len();
    d.sort_by(f64::total_cmp);
    (d[n / 2], d[n - 1], n)
}

#[test]
fn a_stray_vertex_or_far_debris_does_not_move_the_landmarks() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let body_path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/body.ply");
    let body = io::read(&body_path).unwrap();
    io::write(&d.join("clean.ply"), &body).unwrap();
    let mut stray = body.clone();
    stray.positions[1234] += DVec3::new(3.0, 0.0, 0.0);
    io::write(&d.join("stray.ply"), &stray).unwrap();
    // 80 triangles 2 m to the side of the body's centre.
    let mut debris: Mesh = body.clone();
    let c = body.bounding_box().unwrap().center() + DVec3::new(0.0, 2.0, 0.0);
    let speck = shapes::icosphere(0.03, 1);
    let base = debris.positions.len() as u32;
    debris
        .positions
        .extend(speck.positions.iter().map(|p| *p + c));
    debris
        .faces
        .extend(speck.faces.iter().map(|f| f.map(|v| v + base)));
    io::write(&d.join("debris.ply"), &debris).unwrap();

    let clean = detect(d, "clean.ply");
    assert_eq!(clean.landmarks.len(), 44);
    for (name, what) in [
        ("stray.ply", "spike vertex"),
        ("debris.ply", "debris piece"),
    ] {
        let f = detect(d, name);
        let (median, max, common) = compare(&clean, &f);
        eprintln!(
            "{name}: {} landmarks, median {:.2} mm, max {:.2} mm from the clean body's",
            f.landmarks.len(),
            median * 1e3,
            max * 1e3
        );
        assert_eq!(f.landmarks.len(), 44, "{name}");
        assert_eq!(common, 44, "{name}");
        assert!(median < 0.010, "{name}: median {:.1} mm", median * 1e3);
        let w = warnings(&f);
        assert!(w.contains(what), "{name}: warnings {w}");
    }
}
