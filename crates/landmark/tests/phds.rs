//! The `phds` landmarker end to end on "toy bodies" (deformed ellipsoids with 14 labelled
//! patches and six landmarks, no assets needed), plus bad inputs. Real synthetic bodies are
//! used when `BODYMARK_ASSETS` points at the body assets.

use bodymark_data::catalog::PARTS14;
use bodymark_data::dataset::Dataset;
use bodymark_data::format::{LandmarkFile, LandmarkRecord, PartsFile};
use bodymark_landmark::phds::{Phds, PhdsSettings};
use bodymark_landmark::{Landmarker, ModelFile};
use bodymark_mesh::{shapes, DMat3, DQuat, DVec3, Mesh, Units};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;
use std::path::Path;

const TOY_LANDMARKS: [&str; 6] = [
    "head_top", "navel", "knee_l", "knee_r", "elbow_l", "elbow_r",
];

/// Canonical directions of the toy landmarks on the unit sphere before deformation
/// (x front, y subject's left, z up).
fn toy_directions() -> [DVec3; 6] {
    [
        DVec3::Z,
        DVec3::X,
        DVec3::new(0.6, 0.6, -0.45).normalize(),
        DVec3::new(0.6, -0.6, -0.45).normalize(),
        DVec3::new(-0.6, 0.7, 0.4).normalize(),
        DVec3::new(-0.6, -0.7, 0.4).normalize(),
    ]
}

/// The parts14 label of a point of the unit sphere.
fn toy_part(p: DVec3) -> i32 {
    let u = p.z;
    if u > 0.75 {
        return 0; // head
    }
    let side = if p.y > 0.0 { 0 } else { 1 };
    if u < -0.75 {
        return 12 + side; // foot
    }
    if p.y.abs() < 0.35 {
        return 1; // torso
    }
    let base = match u {
        u if u > 0.45 => 2,  // upper arm
        u if u > 0.2 => 4,   // forearm
        u if u > 0.0 => 6,   // hand
        u if u > -0.35 => 8, // thigh
        _ => 10,             // shank
    };
    base + side
}

/// One toy body: an ellipsoid with random proportions and bumps, a random rotation,
/// translation and scale; returns mesh, parts and landmark positions.
fn toy_body(seed: u64) -> (Mesh, Vec<i32>, Vec<DVec3>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut mesh = shapes::icosphere(1.0, 4);
    // Spin the triangulation relative to the body so every sample is meshed differently.
    let spin = DQuat::from_rotation_z(rng.random::<f64>() * std::f64::consts::TAU)
        * DQuat::from_rotation_x(rng.random::<f64>() * 0.3);
    for p in &mut mesh.positions {
        *p = spin * *p;
    }
    let labels: Vec<i32> = mesh.positions.iter().map(|&p| toy_part(p)).collect();
    let radii = DVec3::new(
        0.25 * (0.85 + 0.3 * rng.random::<f64>()),
        0.45 * (0.85 + 0.3 * rng.random::<f64>()),
        0.9 * (0.9 + 0.2 * rng.random::<f64>()),
    );
    let bumps: Vec<(DVec3, f64)> = (0..6)
        .map(|_| {
            let d = DVec3::new(
                rng.random::<f64>() - 0.5,
                rng.random::<f64>() - 0.5,
                rng.random::<f64>() - 0.5,
            )
            .normalize();
            (d, 0.06 * (rng.random::<f64>() - 0.5))
        })
        .collect();
    let deform = |p: DVec3| {
        let r: f64 = 1.0
            + bumps
                .iter()
                .map(|(d, a)| a * (-(p - *d).length_squared() / 0.3).exp())
                .sum::<f64>();
        p * r * radii
    };
    let dirs = toy_directions();
    let marks: Vec<DVec3> = dirs.iter().map(|&d| deform(d)).collect();
    for p in &mut mesh.positions {
        *p = deform(*p);
    }
    let q = DQuat::from_euler(
        bodymark_mesh::glam::EulerRot::XYZ,
        rng.random::<f64>() * 6.0,
        rng.random::<f64>() * 6.0,
        rng.random::<f64>() * 6.0,
    );
    let t = DVec3::new(rng.random(), rng.random(), rng.random());
    let scale = if rng.random::<bool>() { 1000.0 } else { 1.0 };
    mesh.transform(DMat3::from_quat(q), t);
    mesh.scale(scale);
    let marks = marks.iter().map(|&m| (q * m + t) * scale).collect();
    (mesh, labels, marks)
}

fn write_toy_dataset(dir: &Path, seeds: std::ops::Range<u64>) {
    for seed in seeds {
        let (mesh, labels, marks) = toy_body(seed);
        let stem = format!("toy{seed:03}");
        bodymark_mesh::io::write(&dir.join(format!("{stem}.ply")), &mesh).unwrap();
        LandmarkFile {
            mesh: format!("{stem}.ply"),
            units: Units::Unknown,
            landmarks: TOY_LANDMARKS
                .iter()
                .zip(&marks)
                .map(|(n, p)| LandmarkRecord {
                    name: n.to_string(),
                    position: p.to_array(),
                    vertex: None,
                    confidence: None,
                })
                .collect(),
            extra: BTreeMap::new(),
        }
        .write(&dir.join(format!("{stem}.landmarks.json")), false)
        .unwrap();
        PartsFile {
            mesh: format!("{stem}.ply"),
            parts: PARTS14.iter().map(|s| s.to_string()).collect(),
            labels,
        }
        .write(&dir.join(format!("{stem}.parts.json")), false)
        .unwrap();
    }
}

fn small_settings() -> PhdsSettings {
    let mut s = PhdsSettings::default();
    s.boost.n_estimators = 15;
    s.boost.tree.max_depth = 6;
    s
}

fn trained(dir: &Path) -> Phds {
    write_toy_dataset(dir, 0..10);
    let ds = Dataset::open(dir).unwrap();
    Phds::fit(&ds, &TOY_LANDMARKS, &small_settings(), 3, false).unwrap()
}

#[test]
fn learns_toy_landmarks_and_round_trips() {
    let dir = tempfile::tempdir().unwrap();
    let model = trained(dir.path());
    assert_eq!(model.landmarks(), TOY_LANDMARKS.to_vec());
    // Unseen bodies, in any orientation and scale.
    let mut worst = 0.0f64;
    let mut total = 0.0;
    for seed in 100..104 {
        let (mesh, labels, marks) = toy_body(seed);
        let height = mesh.bounding_box().unwrap().diagonal();
        let pred = model.predict_with_parts(&mesh, &labels).unwrap();
        assert_eq!(pred.landmarks.len(), 6);
        let stages: Vec<&str> = pred.timings.iter().map(|t| t.stage.as_str()).collect();
        assert_eq!(
            stages,
            [
                "resample",
                "segment",
                "descriptors",
                "regress",
                "place",
                "refine"
            ]
        );
        for (d, m) in pred.landmarks.iter().zip(&marks) {
            let e = (d.position - *m).length() / height;
            worst = worst.max(e);
            total += e;
            assert!((0.0..=1.0).contains(&d.confidence));
            assert!((mesh.point_at(&d.point) - d.position).length() < 1e-9 * height.max(1.0));
        }
        // Left and right are not swapped.
        let kl = pred.get("knee_l").unwrap().position;
        assert!((kl - marks[2]).length() < (kl - marks[3]).length());
    }
    let mean = total / 24.0;
    assert!(
        mean < 0.03,
        "mean error {mean} of the bounding-box diagonal"
    );
    assert!(worst < 0.1, "worst error {worst}");

    // Model file round trip: same predictions.
    let bytes = model.to_model().unwrap().to_bytes();
    let back = ModelFile::from_bytes(&bytes, Path::new("toy.bmm")).unwrap();
    assert_eq!(back.header.method, "phds");
    assert_eq!(back.header.landmarks.len(), 6);
    let loaded = Phds::from_model(&back).unwrap();
    assert!(loaded == model, "the model changed in the round trip");
    // Deterministic training.
    let again = Phds::fit(
        &Dataset::open(dir.path()).unwrap(),
        &TOY_LANDMARKS,
        &small_settings(),
        3,
        false,
    )
    .unwrap();
    assert!(
        again.regressors == model.regressors,
        "training is not deterministic"
    );
    // Importance shares sum to one per landmark.
    for (_, per) in model.block_importance() {
        let s: f64 = per.iter().map(|p| p.1).sum();
        assert!((s - 1.0).abs() < 1e-9);
    }
}

#[test]
fn bad_inputs_give_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    write_toy_dataset(dir.path(), 0..4);
    let ds = Dataset::open(dir.path()).unwrap();
    let mut s = small_settings();
    s.boost.n_estimators = 3;
    let model = Phds::fit(&ds, &TOY_LANDMARKS, &s, 0, false).unwrap();

    let e = model.predict(&Mesh::default()).unwrap_err().to_string();
    assert!(e.contains("segments") || e.contains("empty"), "{e}");
    let e = model
        .predict_with_parts(&Mesh::default(), &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("empty"), "{e}");
    // A box labelled as torso only: no head, no limbs, no body frame.
    let mut chair = shapes::subdivided_box(DVec3::ZERO, DVec3::new(0.5, 0.5, 0.9), 12);
    let labels = vec![1; chair.vertex_count()];
    let e = model
        .predict_with_parts(&chair, &labels)
        .unwrap_err()
        .to_string();
    assert!(e.contains("body frame"), "{e}");
    chair.labels = None;
    // Through the segmenter: an error, or nothing but low confidences.
    match model.predict(&chair) {
        Err(e) => assert!(!e.to_string().is_empty()),
        Ok(p) => {
            assert!(!p.warnings.is_empty(), "no warning on a box");
            for d in &p.landmarks {
                assert!(
                    d.confidence < 0.3,
                    "{} at confidence {}",
                    d.name,
                    d.confidence
                );
            }
        }
    }
    let e = model
        .predict_with_parts(&chair, &labels[..10])
        .unwrap_err()
        .to_string();
    assert!(e.contains("10 part labels"), "{e}");
    // A dataset without parts cannot train phds.
    let empty = tempfile::tempdir().unwrap();
    let (mesh, _, _) = toy_body(1);
    bodymark_mesh::io::write(&empty.path().join("a.ply"), &mesh).unwrap();
    let e = Phds::fit(
        &Dataset::open(empty.path()).unwrap(),
        &TOY_LANDMARKS,
        &s,
        0,
        false,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("parts"), "{e}");
}

/// The two position blocks (segment-relative and torso-relative, in the body frame) do not
/// change under a rigid motion and a uniform scale of the mesh, and they do change when the
/// body is mirrored (left and right swap sign in the body frame's "left" column).
#[test]
fn position_blocks_are_invariant_to_rigid_motion_and_scale() {
    use bodymark_landmark::phds::{vertex_features, Block, FeatureSettings};
    let (mesh, labels, _) = toy_body(7);
    let settings = FeatureSettings {
        blocks: vec![Block::Position, Block::BodyPosition],
        ..Default::default()
    };
    assert_eq!(settings.dims(), 6);
    let a = vertex_features(&mesh, &labels, &settings).unwrap();
    let mut moved = mesh.clone();
    let q = DQuat::from_euler(bodymark_mesh::glam::EulerRot::XYZ, 0.7, -1.9, 2.4);
    moved.transform(DMat3::from_quat(q), DVec3::new(3.0, -1.0, 0.5));
    moved.scale(25.4);
    let b = vertex_features(&moved, &labels, &settings).unwrap();
    let mut worst = 0.0f32;
    let mut spread = 0.0f32;
    for v in 0..mesh.vertex_count() {
        for j in 0..6 {
            worst = worst.max((a.matrix.row(v)[j] - b.matrix.row(v)[j]).abs());
            spread = spread.max(a.matrix.row(v)[j].abs());
        }
    }
    assert!(spread > 0.1, "the blocks carry information ({spread})");
    assert!(
        worst < 1e-4,
        "rigid motion + scale changed the features by {worst}"
    );
    // Columns: segment (front, left, up), torso (front, left, up). The toy body is built with
    // +y as the subject's left, so left-side vertices have a positive torso "left" coordinate.
    let left_side: Vec<usize> = (0..mesh.vertex_count())
        .filter(|&v| [2, 4, 6, 8, 10, 12].contains(&labels[v]))
        .collect();
    let mean_left: f32 =
        left_side.iter().map(|&v| a.matrix.row(v)[4]).sum::<f32>() / left_side.len() as f32;
    assert!(
        mean_left > 0.05,
        "left limbs lie to the subject's left ({mean_left})"
    );
}

#[test]
fn a_holed_scan_takes_each_landmark_from_the_open_or_the_capped_scan() {
    use bodymark_landmark::phds::{builtin_phds, FROM_OPEN_SCAN};
    let model = builtin_phds().unwrap();
    let body = bodymark_mesh::io::read(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/body.ply"),
    )
    .unwrap();
    let stages = |p: &bodymark_landmark::Prediction| -> Vec<String> {
        p.timings.iter().map(|t| t.stage.clone()).collect()
    };
    // A closed body: one detection, the open one.
    let pred = model.predict(&body).unwrap();
    let (open, _) = model.predict_with_segmentation(&body).unwrap();
    assert!(!stages(&pred).iter().any(|s| s == "capped scan"));
    assert_eq!(pred.landmarks, open.landmarks);
    // Two holes, at the belly and the back (5 cm across): the landmarks in FROM_OPEN_SCAN
    // come from the open scan, the rest from the capped one.
    let navel = open.get("navel").unwrap().position;
    let back = open.get("neck_back").unwrap().position;
    let size = body.bounding_box().unwrap().diagonal();
    let mut holed = body.clone();
    holed.faces.retain(|f| {
        f.iter().all(|&v| {
            let p = holed.positions[v as usize];
            (p - navel).length() > 0.015 * size && (p - back).length() > 0.015 * size
        })
    });
    assert!(holed.face_count() < body.face_count());
    let pred = model.predict(&holed).unwrap();
    assert!(stages(&pred).iter().any(|s| s == "capped scan"));
    let (open, _) = model.predict_with_segmentation(&holed).unwrap();
    let (capped, _) = model
        .predict_with_segmentation_filled(&holed, true)
        .unwrap();
    let mut from_open = 0;
    for d in &pred.landmarks {
        let want = if FROM_OPEN_SCAN.contains(&d.name) {
            from_open += 1;
            open.get(d.name)
        } else {
            capped.get(d.name)
        };
        assert_eq!(Some(d), want, "{}", d.name);
    }
    assert_eq!(from_open, FROM_OPEN_SCAN.len());
    // the merged detection is not the open one, or the test would show nothing
    assert!(pred.landmarks != open.landmarks);
}
