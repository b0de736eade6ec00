//! `bodymark info` and `bodymark convert` end to end, against the built binary.

mod common;
use bodymark_mesh::{io, shapes, DVec3, Mesh};
use common::{bodymark, stderr};
use serde_json::Value;
use std::path::Path;
use std::process::Output;

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn info_json(path: &Path, dir: &Path) -> Value {
    let o = bodymark(&["info", "--json", path.to_str().unwrap()], dir);
    assert!(o.status.success(), "{}", stderr(&o));
    serde_json::from_str(&stdout(&o)).expect("info --json prints JSON")
}

/// Append `m` to `into`, moved by `offset`; returns the index of its first vertex.
fn append(into: &mut Mesh, m: &Mesh, offset: DVec3) -> u32 {
    let base = into.positions.len() as u32;
    into.positions
        .extend(m.positions.iter().map(|p| *p + offset));
    into.faces
        .extend(m.faces.iter().map(|f| f.map(|v| v + base)));
    base
}

fn tetra(s: f64) -> Mesh {
    Mesh::new(
        vec![DVec3::ZERO, DVec3::X * s, DVec3::Y * s, DVec3::Z * s],
        vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
    )
    .unwrap()
}

/// A mesh with known defects, and the counts `info` must report (derived by construction).
///
/// * A: icosphere (162 vertices, 320 faces) minus face 0 (one hole of 3 edges), and one face
///   far from the hole flipped (3 inconsistent edges);
/// * B: two tetrahedra sharing one vertex (1 non-manifold vertex; 7 vertices, 8 faces);
/// * C: a tetrahedron with a fin on one edge (1 non-manifold edge, an open boundary chain of
///   2 edges; 5 vertices, 5 faces);
/// * D: a zero-area triangle (3 collinear vertices; a loop of 3 edges), whose first vertex has
///   the same position as E's first vertex (1 coincident vertex);
/// * E: a triangle and its reversed duplicate (1 duplicate face; closed, 2 faces);
/// * one unused vertex.
fn defective() -> Mesh {
    let mut m = Mesh::default();
    let sphere = shapes::icosphere(1.0, 2);
    append(&mut m, &sphere, DVec3::ZERO);
    m.faces.remove(0);
    // Flip a face that shares no vertex with the hole.
    let far = m
        .faces
        .iter()
        .position(|f| !f.iter().any(|v| sphere.faces[0].contains(v)))
        .unwrap();
    m.faces[far].swap(1, 2);
    // B: bow-tie of two tetrahedra at x = 5.
    let t = tetra(0.5);
    let b = append(&mut m, &t, DVec3::new(5.0, 0.0, 0.0));
    let t2: Vec<DVec3> = t.positions[1..]
        .iter()
        .map(|p| DVec3::new(5.0, 0.0, 0.0) - *p)
        .collect();
    let b2 = m.positions.len() as u32;
    m.positions.extend(t2);
    for f in &t.faces {
        m.faces.push(f.map(|v| if v == 0 { b } else { b2 + v - 1 }));
    }
    // C: tetrahedron with a fin on edge (1, 2), at x = −5.
    let c = append(&mut m, &t, DVec3::new(-5.0, 0.0, 0.0));
    m.positions.push(DVec3::new(-4.0, 1.0, 0.0));
    let tip = m.positions.len() as u32 - 1;
    m.faces.push([c + 1, c + 2, tip]);
    // E: a small triangle and its reversed duplicate, at y = −5.
    let e0 = DVec3::new(0.0, -5.0, 0.0);
    let e = m.positions.len() as u32;
    m.positions
        .extend([e0, e0 + DVec3::X * 0.1, e0 + DVec3::Y * 0.1]);
    m.faces.push([e, e + 1, e + 2]);
    m.faces.push([e, e + 2, e + 1]);
    // D: collinear triangle starting at E's first vertex position.
    let d = m.positions.len() as u32;
    m.positions.extend([e0, e0 + DVec3::Z * 0.5, e0 + DVec3::Z]);
    m.faces.push([d, d + 1, d + 2]);
    // Unused vertex.
    m.positions.push(DVec3::splat(9.0));
    m.validate().unwrap();
    m
}

#[test]
fn info_json_reports_exact_defect_counts() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("defects.ply");
    io::write(&path, &defective()).unwrap();
    let j = info_json(&path, dir.path());
    assert_eq!(j["vertices"], 181);
    assert_eq!(j["faces"], 335);
    assert_eq!(j["read"]["format"], "ply");
    let t = &j["topology"];
    assert_eq!(t["components"], 5);
    assert_eq!(t["boundary_edges"], 8);
    assert_eq!(t["boundary_loops"], 3);
    assert_eq!(t["non_manifold_edges"], 1);
    assert_eq!(t["non_manifold_vertices"], 1);
    assert_eq!(t["inconsistent_edges"], 3);
    assert_eq!(t["isolated_vertices"], 1);
    assert_eq!(t["closed"], false);
    assert_eq!(t["euler_characteristic"], 9);
    let d = &j["defects"];
    assert_eq!(d["degenerate_faces"], 0);
    assert_eq!(d["zero_area_faces"], 1);
    assert_eq!(d["duplicate_faces"], 1);
    assert_eq!(d["coincident_vertices"], 1);
    assert_eq!(d["isolated_vertices"], 1);
    assert_eq!(d["non_manifold_edges"], 1);
    assert_eq!(d["non_manifold_vertices"], 1);
    assert_eq!(d["inconsistent_edges"], 3);
    assert!(j["volume"].is_null());
    // The hole's rim: the perimeter of the removed face.
    let sphere = shapes::icosphere(1.0, 2);
    let [a, b, c] = sphere.triangle(0);
    let perimeter = a.distance(b) + b.distance(c) + c.distance(a);
    let lengths: Vec<f64> = t["boundary_loop_lengths"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert!(
        lengths.iter().any(|l| (l - perimeter).abs() < 1e-12),
        "{lengths:?}"
    );
}

#[test]
fn info_on_a_closed_body_like_mesh() {
    let dir = tempfile::tempdir().unwrap();
    // A 1.7 m tall, 0.3 m wide box in millimetres, z up: closed, volume known.
    let m = shapes::subdivided_box(
        DVec3::new(-150.0, -100.0, 0.0),
        DVec3::new(150.0, 100.0, 1700.0),
        4,
    );
    let path = dir.path().join("box.obj");
    io::write(&path, &m).unwrap();
    let j = info_json(&path, dir.path());
    assert_eq!(j["topology"]["closed"], true);
    assert_eq!(j["topology"]["euler_characteristic"], 2);
    let vol = j["volume"].as_f64().unwrap();
    assert!((vol - 300.0 * 200.0 * 1700.0).abs() < 1e-3 * vol, "{vol}");
    assert_eq!(j["units"]["value"], "mm");
    assert_eq!(j["units"]["source"], "guess");
    assert_eq!(
        j["up"]["axis"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap().abs())
            .collect::<Vec<_>>(),
        vec![0.0, 0.0, 1.0]
    );
    // Overrides are reported as given.
    let o = bodymark(
        &["info", "--json", "--units", "cm", "--up", "-z", "box.obj"],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let j: Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(j["units"]["value"], "cm");
    assert_eq!(j["units"]["source"], "given");
    assert_eq!(j["up"]["axis"][2], -1.0);
    assert_eq!(j["up"]["source"], "given");
    assert!((j["height_m"].as_f64().unwrap() - 17.0).abs() < 1e-9);
    // Text form names the important numbers.
    let o = bodymark(&["info", "box.obj"], dir.path());
    let s = stdout(&o);
    for needle in [
        "vertices",
        "boundary loops",
        "non-manifold",
        "volume",
        "units",
        "up axis",
        "mm",
    ] {
        assert!(s.contains(needle), "missing '{needle}' in:\n{s}");
    }
}

#[test]
fn info_errors_name_the_file_and_exit_non_zero() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("broken.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n",
    )
    .unwrap();
    let o = bodymark(&["info", "broken.obj"], dir.path());
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("broken.obj") && e.contains("line 4"), "{e}");
    let o = bodymark(&["info", "missing.ply"], dir.path());
    assert!(!o.status.success());
    assert!(stderr(&o).contains("missing.ply"));
    std::fs::write(dir.path().join("empty.stl"), "").unwrap();
    let o = bodymark(&["info", "empty.stl"], dir.path());
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("empty"), "{}", stderr(&o));
    let o = bodymark(&["info", "--up", "sideways", "x.ply"], dir.path());
    assert!(!o.status.success());
    assert!(stderr(&o).contains("not an axis"), "{}", stderr(&o));
}

#[test]
fn convert_between_formats_and_refuse_overwrites() {
    let dir = tempfile::tempdir().unwrap();
    let m = shapes::icosphere(1.0, 3);
    io::write(&dir.path().join("s.ply"), &m).unwrap();
    for out in ["s.obj", "s.off", "s.stl", "s2.ply"] {
        let o = bodymark(&["convert", "s.ply", out], dir.path());
        assert!(o.status.success(), "{out}: {}", stderr(&o));
        let back = io::read(&dir.path().join(out)).unwrap();
        assert_eq!(back.face_count(), m.face_count(), "{out}");
        assert_eq!(back.vertex_count(), m.vertex_count(), "{out}");
    }
    // Existing output: refused without --force, replaced with it.
    let before = std::fs::read(dir.path().join("s.obj")).unwrap();
    let o = bodymark(&["convert", "s.off", "s.obj"], dir.path());
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--force"), "{}", stderr(&o));
    assert_eq!(std::fs::read(dir.path().join("s.obj")).unwrap(), before);
    let o = bodymark(&["convert", "s.off", "s.obj", "--force"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    // Never over the input, even with --force (also through another spelling of the path).
    let input = std::fs::read(dir.path().join("s.ply")).unwrap();
    let o = bodymark(&["convert", "s.ply", "./s.ply", "--force"], dir.path());
    assert!(!o.status.success());
    assert!(stderr(&o).contains("input"), "{}", stderr(&o));
    assert_eq!(std::fs::read(dir.path().join("s.ply")).unwrap(), input);
    // Unknown output format.
    let o = bodymark(&["convert", "s.ply", "s.xyz"], dir.path());
    assert!(
        !o.status.success() && stderr(&o).contains(".ply, .obj"),
        "{}",
        stderr(&o)
    );
    // ASCII and single-precision PLY.
    let o = bodymark(
        &["convert", "s.ply", "a.ply", "--ascii", "--float"],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read(dir.path().join("a.ply")).unwrap();
    assert!(text.starts_with(b"ply\nformat ascii 1.0\n"));
    assert!(String::from_utf8_lossy(&text).contains("property float x"));
}

#[test]
fn convert_repairs_resamples_and_rescales() {
    let dir = tempfile::tempdir().unwrap();
    io::write(&dir.path().join("bad.ply"), &defective()).unwrap();
    let o = bodymark(&["convert", "bad.ply", "fixed.ply", "--repair"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("repair:"),
        "the repairs are reported: {}",
        stderr(&o)
    );
    let j = info_json(&dir.path().join("fixed.ply"), dir.path());
    let d = &j["defects"];
    for k in [
        "degenerate_faces",
        "zero_area_faces",
        "duplicate_faces",
        "isolated_vertices",
        "non_manifold_edges",
        "non_manifold_vertices",
        "inconsistent_edges",
    ] {
        assert_eq!(d[k], 0, "{k} after repair: {d}");
    }
    // The sphere's hole stays (holes are not filled).
    assert!(j["topology"]["boundary_loops"].as_u64().unwrap() >= 1);
    // Resampling: a 40k-vertex sphere to about 2000 vertices, and a coarse one up to 2000.
    io::write(&dir.path().join("fine.ply"), &shapes::icosphere(1.0, 6)).unwrap();
    io::write(&dir.path().join("coarse.ply"), &shapes::icosphere(1.0, 1)).unwrap();
    for input in ["fine.ply", "coarse.ply"] {
        let o = bodymark(
            &["convert", input, "out.ply", "--vertices", "2000", "--force"],
            dir.path(),
        );
        assert!(o.status.success(), "{}", stderr(&o));
        let out = io::read(&dir.path().join("out.ply")).unwrap();
        let n = out.vertex_count() as f64;
        assert!((n - 2000.0).abs() <= 40.0, "{input}: {n}");
        // Every output vertex lies on the input surface (subdivision does not move it).
        let original = io::read(&dir.path().join(input)).unwrap();
        let bvh = bodymark_mesh::bvh::Bvh::new(&original);
        for p in &out.positions {
            assert!(bvh.closest_point(*p).distance < 1e-12, "{input}: {p}");
        }
    }
    // Rescaling from a guessed unit (mm) to metres.
    let body = shapes::subdivided_box(
        DVec3::new(-150.0, -100.0, 0.0),
        DVec3::new(150.0, 100.0, 1700.0),
        3,
    );
    io::write(&dir.path().join("mm.ply"), &body).unwrap();
    let o = bodymark(
        &["convert", "mm.ply", "m.ply", "--to-units", "m"],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("guessed as mm"), "{}", stderr(&o));
    let m = io::read(&dir.path().join("m.ply")).unwrap();
    let bb = m.bounding_box().unwrap();
    assert!((bb.extent().z - 1.7).abs() < 1e-12);
    let o = bodymark(
        &[
            "convert",
            "mm.ply",
            "in.ply",
            "--units",
            "cm",
            "--to-units",
            "mm",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let bb = io::read(&dir.path().join("in.ply"))
        .unwrap()
        .bounding_box()
        .unwrap();
    assert!((bb.extent().z - 17000.0).abs() < 1e-9);
}

#[test]
fn help_is_complete() {
    let dir = tempfile::tempdir().unwrap();
    for (cmd, flags) in [
        ("info", &["--json", "--units", "--up", "--front"][..]),
        (
            "convert",
            &[
                "--repair",
                "--vertices",
                "--force",
                "--seed",
                "--to-units",
                "--ascii",
            ][..],
        ),
    ] {
        let o = bodymark(&[cmd, "--help"], dir.path());
        assert!(o.status.success());
        let s = stdout(&o);
        for f in flags {
            assert!(s.contains(f), "{cmd} --help lacks {f}:\n{s}");
        }
        assert!(s.contains("Examples:"), "{s}");
    }
}
