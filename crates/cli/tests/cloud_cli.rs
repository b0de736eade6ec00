//! Point clouds end to end (issue 22): the example body sampled as a scanner that records only
//! points would (100k points, 1 mm of noise), as `.xyz` without normals and as a PLY of
//! vertices with normals, through `info`, `detect` and `segment`.

mod common;
use bodymark_data::format::{LandmarkFile, PartsFile};
use bodymark_mesh::sample::sample_surface;
use bodymark_mesh::{io, DVec3};
use common::{bodymark, stderr};
use std::fmt::Write as _;
use std::path::Path;

fn example_body() -> bodymark_mesh::Mesh {
    io::read(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/body.ply")).unwrap()
}

/// `n` points over `mesh` with Gaussian noise of `sigma` (Box–Muller on a fixed LCG, so the
/// test needs no random-number crate), and the faces' normals.
fn noisy_points(mesh: &bodymark_mesh::Mesh, n: usize, sigma: f64) -> (Vec<DVec3>, Vec<DVec3>) {
    let s = sample_surface(mesh, n, 5);
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut uniform = || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    let mut gauss = || (-2.0 * uniform().ln()).sqrt() * (std::f64::consts::TAU * uniform()).cos();
    let pts = s
        .iter()
        .map(|p| p.position + DVec3::new(gauss(), gauss(), gauss()) * sigma)
        .collect();
    (pts, s.iter().map(|p| p.normal).collect())
}

fn read_landmarks(p: &Path) -> LandmarkFile {
    serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap()
}

#[test]
fn a_point_cloud_goes_through_info_detect_and_segment() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mesh = example_body();
    io::write(&d.join("body.ply"), &mesh).unwrap();
    // The example body is in metres: 1 mm of noise.
    let (pts, nrm) = noisy_points(&mesh, 100_000, 0.001);
    let mut xyz = String::new();
    for p in &pts {
        let _ = writeln!(xyz, "{:.6} {:.6} {:.6}", p.x, p.y, p.z);
    }
    std::fs::write(d.join("cloud.xyz"), xyz).unwrap();
    let cloud_mesh = bodymark_mesh::Mesh {
        positions: pts.clone(),
        normals: Some(nrm),
        ..Default::default()
    };
    let bytes = io::encode_ply(&cloud_mesh, &io::PlyExtras::default()).unwrap();
    std::fs::write(d.join("cloud_n.ply"), bytes).unwrap();

    // `info` says what it is.
    let o = bodymark(&["info", "cloud.xyz"], d);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("a point cloud (XYZ)"), "{text}");
    assert!(text.contains("100000 (normals estimated"), "{text}");

    // `detect` on the mesh and on both clouds.
    for (input, out) in [
        ("body.ply", "mesh.json"),
        ("cloud.xyz", "xyz.json"),
        ("cloud_n.ply", "ply.json"),
    ] {
        let o = bodymark(&["detect", input, "-o", out, "-q"], d);
        assert!(o.status.success(), "{input}: {}", stderr(&o));
    }
    let on_mesh = read_landmarks(&d.join("mesh.json"));
    for (out, normals) in [("xyz.json", "estimated"), ("ply.json", "from the file")] {
        let f = read_landmarks(&d.join(out));
        let pc = f.extra.get("point_cloud").expect("point_cloud summary");
        assert_eq!(pc["points"], 100_000, "{out}");
        assert_eq!(pc["normals"], normals, "{out}");
        // Every landmark is an input point, named by its index.
        for l in &f.landmarks {
            let v = l.vertex.expect("index") as usize;
            let p = pts[v];
            let q = DVec3::from_array(l.position);
            assert!(
                (p - q).length() < 1e-5,
                "{out}: {} is not point {v}",
                l.name
            );
        }
        // And near where the mesh puts it.
        let d: Vec<f64> = f
            .landmarks
            .iter()
            .filter_map(|l| {
                let m = on_mesh.get(&l.name)?;
                Some((DVec3::from_array(l.position) - DVec3::from_array(m.position)).length())
            })
            .collect();
        assert!(d.len() >= 40, "{out}: {} landmarks in common", d.len());
        let mut sorted = d.clone();
        sorted.sort_by(f64::total_cmp);
        let median = sorted[sorted.len() / 2];
        let mean = d.iter().sum::<f64>() / d.len() as f64;
        eprintln!(
            "{out}: cloud vs mesh landmarks: median {:.1} mm, mean {:.1} mm",
            median * 1e3,
            mean * 1e3
        );
        assert!(median < 0.015, "{out}: median {median}");
        assert!(mean < 0.025, "{out}: mean {mean}");
    }

    // `segment` labels every input point.
    let o = bodymark(&["segment", "cloud.xyz", "-o", "cloud.parts.json", "-q"], d);
    assert!(o.status.success(), "{}", stderr(&o));
    let parts: PartsFile =
        serde_json::from_slice(&std::fs::read(d.join("cloud.parts.json")).unwrap()).unwrap();
    assert_eq!(parts.labels.len(), 100_000);
    assert!(parts
        .labels
        .iter()
        .all(|&l| l >= 0 && (l as usize) < parts.parts.len()));
}

#[test]
fn bad_point_clouds_are_named_not_panics() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // Too few points, a flat cloud, and a ragged file.
    let few: String = (0..20).map(|i| format!("{i} 0 {}\n", i * 2)).collect();
    std::fs::write(d.join("few.xyz"), few).unwrap();
    let flat: String = (0..400)
        .map(|i| format!("{} {} 0\n", i % 20, i / 20))
        .collect();
    std::fs::write(d.join("flat.xyz"), flat).unwrap();
    std::fs::write(d.join("ragged.pts"), "3\n0 0 0\n1 1 1\n2 2\n").unwrap();
    for (name, want) in [
        ("few.xyz", "too few"),
        ("flat.xyz", "flat"),
        ("ragged.pts", "line 4"),
    ] {
        let o = bodymark(&["detect", name, "-o", "x.json"], d);
        let e = stderr(&o);
        assert!(!o.status.success(), "{name}");
        assert!(!e.contains("panicked"), "{name}: {e}");
        assert!(e.contains(name) && e.contains(want), "{name}: {e}");
        assert!(!d.join("x.json").exists());
    }
}

#[test]
fn a_front_only_scan_returns_no_landmark_of_the_back() {
    if !common::have_assets() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let o = bodymark(
        &[
            "synth",
            "--count",
            "6",
            "--seed",
            "902",
            "--poses",
            "standing",
            "--augment",
            "view=front,noise",
            "-o",
            "front",
            "-q",
        ],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    // Half shells that the segmenter cannot take for a body are refused (and listed); the
    // others must not return what the camera could not see.
    let _ = bodymark(&["detect", "front", "--out", "pred", "-q"], d);
    let mut answered = 0;
    for i in 0..6 {
        let p = d.join(format!("pred/{i:06}.landmarks.json"));
        if !p.exists() {
            continue;
        }
        answered += 1;
        let f = read_landmarks(&p);
        let hidden = f
            .extra
            .get("not_visible")
            .and_then(|v| v.as_array())
            .expect("not_visible");
        assert!(hidden.len() >= 10, "{i}: only {} not visible", hidden.len());
        for l in &f.landmarks {
            let n = bodymark_data::catalog::canonical_normal(&l.name).unwrap();
            assert!(
                n[1] > -0.2,
                "{i}: {} (facing the back) returned as visible",
                l.name
            );
        }
        assert!(f
            .landmarks
            .iter()
            .any(|l| l.name == "navel" || l.name == "nose_tip"));
    }
    assert!(answered >= 1, "no front-only scan was answered");
}
