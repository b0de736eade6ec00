//! Issue 13, outliers: `info` and `convert --repair` on `examples/body.ply` (4000 vertices,
//! metres) with one vertex moved 10 km away, on a single triangle, and their messages.
//! Before: `convert --repair` merged vertices within 1 cm (1e-6 of the blown-up bounding box)
//! without saying how many were lost, `info` guessed the units from the bounding box, a
//! single triangle had units "confidence 1.00", `info` repeated the same cause three times
//! and `convert --help` said "(see above)" with nothing above.

mod common;
use bodymark_mesh::{io, DVec3, Mesh};
use common::{bodymark, stderr};
use serde_json::Value;
use std::path::Path;

fn stray_body(d: &Path) -> Mesh {
    let body_path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/body.ply");
    let mut m = io::read(&body_path).unwrap();
    m.positions[321] += DVec3::new(0.0, 0.0, 10_000.0);
    io::write(&d.join("stray.ply"), &m).unwrap();
    m
}

fn info_json(d: &Path, file: &str) -> Value {
    let o = bodymark(&["info", "--json", file], d);
    assert!(o.status.success(), "{}", stderr(&o));
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn info_reports_the_spike_and_guesses_units_robustly() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    stray_body(d);
    let j = info_json(d, "stray.ply");
    assert_eq!(j["outliers"]["spike_vertices"], 1, "{}", j["outliers"]);
    assert_eq!(j["outliers"]["debris_components"], 0, "{}", j["outliers"]);
    assert_eq!(j["units"]["value"], "m", "{}", j["units"]);
    let h = j["height"].as_f64().unwrap();
    assert!(h > 1.0 && h < 2.2, "height {h}");
    let o = bodymark(&["info", "stray.ply"], d);
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        text.contains("0 isolated vertices, 1 spikes, 0 debris components"),
        "{text}"
    );
}

#[test]
fn a_single_triangle_has_unknown_units() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(
        d.join("tri.obj"),
        "v 0 0 0\nv 0.3 0 0\nv 0 0 1.7\nf 1 2 3\n",
    )
    .unwrap();
    let j = info_json(d, "tri.obj");
    assert_eq!(j["units"]["value"], "unknown", "{}", j["units"]);
    assert_eq!(j["units"]["confidence"], 0.0);
    let o = bodymark(&["info", "tri.obj"], d);
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(!text.contains("confidence 1.00"), "{text}");
}

#[test]
fn convert_repair_keeps_every_vertex_and_counts_each_change() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let m = stray_body(d);
    let o = bodymark(&["convert", "stray.ply", "fixed.ply", "--repair"], d);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    let fixed = io::read(&d.join("fixed.ply")).unwrap();
    assert_eq!(fixed.vertex_count(), m.vertex_count(), "{e}");
    assert_eq!(fixed.face_count(), m.face_count(), "{e}");
    assert!(e.contains("moved 1 spike vertices"), "{e}");
    assert!(!e.contains("merged"), "{e}");
    assert!(e.contains("4000 → 4000 vertices"), "{e}");
    // The spike is back among its neighbours: the output is a 1.7 m body again.
    let size = fixed.bounding_box().unwrap().extent().max_element();
    assert!(size < 2.2, "{size}");
    // Nothing else moved.
    let moved = (0..m.vertex_count())
        .filter(|&v| fixed.positions[v] != m.positions[v])
        .collect::<Vec<_>>();
    assert_eq!(moved, vec![321]);
}

#[test]
fn messages_say_things_once_and_help_stands_alone() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let o = bodymark(&["convert", "--help"], d);
    let help = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(!help.contains("see above"), "{help}");
    assert!(help.contains("spike"), "{help}");
    std::fs::write(d.join("broken.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n").unwrap();
    let o = bodymark(&["info", "broken.obj"], d);
    let e = stderr(&o);
    assert_eq!(e.matches("line 4").count(), 1, "{e}");
    assert_eq!(e.matches("broken.obj").count(), 1, "{e}");
}
