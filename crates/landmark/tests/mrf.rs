//! The `mrf` landmarker (paper 003): the canonical form and the sign alignment it rests on,
//! training through the registry, and the built-in model on synthetic bodies.
//!
//! The body tests need the body assets (`BODYMARK_ASSETS`, set by `scripts/test.sh`) and skip
//! when they are missing.

use bodymark_landmark::mrf::{align_signs, flip};
use bodymark_landmark::{PreparedBody, TrainOptions};
use bodymark_mesh::{shapes, DVec3};
use bodymark_spectral::mds::{canonical_form, CanonicalOptions};
mod common;

use common::{generator, model, stature};

#[test]
fn canonical_forms_of_isometric_shapes_agree_after_the_sign_alignment() {
    // A 3 × 1 strip, and the same strip folded twice (a Z), which is isometric to it.
    let flat = shapes::grid(37, 13, 3.0, 1.0);
    let mut folded = flat.clone();
    for p in folded.positions.iter_mut() {
        *p = if p.x <= 1.0 {
            *p
        } else if p.x <= 2.0 {
            DVec3::new(1.0, p.y, p.x - 1.0)
        } else {
            DVec3::new(p.x - 1.0, p.y, 1.0)
        };
    }
    assert!(flat.bounding_box().unwrap().extent().x > 2.9);
    assert!(folded.bounding_box().unwrap().extent().x < 2.1);
    let opts = CanonicalOptions {
        landmarks: 60,
        ..Default::default()
    };
    let a = canonical_form(&flat, &opts).unwrap();
    let b = canonical_form(&folded, &opts).unwrap();
    // What mrf does with them: take a few vertices' canonical positions and find the sign
    // choice that brings the second onto the first.
    let picks: Vec<usize> = (0..flat.vertex_count()).step_by(17).collect();
    let sets: Vec<Vec<Option<DVec3>>> = [&a, &b]
        .iter()
        .map(|m| picks.iter().map(|&v| Some(m.positions[v])).collect())
        .collect();
    let (signs, _) = align_signs(&sets);
    let rms = (a
        .positions
        .iter()
        .zip(&b.positions)
        .map(|(p, q)| (flip(*p, signs[0]) - flip(*q, signs[1])).length_squared())
        .sum::<f64>()
        / a.vertex_count() as f64)
        .sqrt();
    assert!(rms < 0.03, "rms {rms} on a 3 × 1 strip");
    // Without the sign alignment they do not agree (the folds flip an axis).
    let raw = (a
        .positions
        .iter()
        .zip(&b.positions)
        .map(|(p, q)| (*p - *q).length_squared())
        .sum::<f64>()
        / a.vertex_count() as f64)
        .sqrt();
    assert!(signs[0] != signs[1] || raw < 0.03, "raw rms {raw}");
}

#[test]
fn trains_through_the_registry_deterministically_and_finds_the_feet_and_hands() {
    let Some(model) = model() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let gen = generator(model);
    bodymark_synth::write_dataset(dir.path(), &gen, 5, 12, 2, false, &|_| {}).unwrap();
    let ds = bodymark_data::dataset::Dataset::open(dir.path()).unwrap();
    let mut opts = TrainOptions {
        landmarks: bodymark_data::catalog::landmark_set("seed8").unwrap(),
        ..TrainOptions::default()
    };
    let train = bodymark_landmark::method("mrf")
        .unwrap()
        .train
        .expect("trainable");
    let a = train(&ds, &opts).unwrap();
    let file = a.to_model().unwrap();
    let b = train(&ds, &opts).unwrap().to_model().unwrap();
    assert_eq!(file.payload, b.payload, "deterministic");
    assert_eq!(a.landmarks().len(), 8);
    let back = bodymark_landmark::load_model(&file).unwrap();
    for i in 0..2 {
        let s = gen.sample(4242, i).unwrap();
        let pred = back.predict(&s.mesh).unwrap();
        assert_eq!(pred.landmarks.len(), 8, "{:?}", pred.warnings);
        let truth = |n: &str| s.landmarks.iter().find(|t| t.0 == n).unwrap().2;
        let h = stature(&s.mesh);
        for n in ["heel_l", "heel_r", "fingertip_l", "fingertip_r", "head_top"] {
            let d = pred.get(n).unwrap();
            let e = (d.position - truth(n)).length();
            assert!(e < 0.06 * h, "{n} on body {i} is {:.0} mm off", e * 1e3);
            assert!((0.0..=1.0).contains(&d.confidence));
        }
        // Left is left.
        for n in ["heel", "fingertip"] {
            let l = pred.get(&format!("{n}_l")).unwrap().position;
            let (tl, tr) = (truth(&format!("{n}_l")), truth(&format!("{n}_r")));
            assert!((l - tl).length() < (l - tr).length(), "{n}_l on the left");
        }
    }
    opts.settings.insert("bogus".into(), serde_json::json!(1));
    assert!(train(&ds, &opts).is_err());
}

#[test]
fn the_built_in_model_places_the_paper_s_landmarks_on_a_shared_preparation() {
    let Some(model) = model() else {
        return;
    };
    let mrf = bodymark_landmark::method("mrf").unwrap().builtin.unwrap()().unwrap();
    assert_eq!(mrf.landmarks().len(), 44);
    let phds = bodymark_landmark::method("phds").unwrap().builtin.unwrap()().unwrap();
    // phds's preparation (2048 vertices, 100 eigenpairs) serves mrf (2048, none).
    let prep = phds.preparation().unwrap();
    assert!(prep.serves(&mrf.preparation().unwrap()));
    let gen = generator(model);
    let seed8 = bodymark_data::catalog::landmark_set("seed8").unwrap();
    let (mut sum, mut n) = (0.0, 0usize);
    for i in 0..3 {
        let s = gen.sample(31337, i).unwrap();
        let body = PreparedBody::new(&s.mesh, prep).unwrap();
        let shared = mrf.predict_prepared(&body).unwrap();
        let alone = mrf.predict(&s.mesh).unwrap();
        assert_eq!(
            shared.landmarks, alone.landmarks,
            "same on a shared preparation"
        );
        assert_eq!(shared.landmarks.len(), 44);
        let h = stature(&s.mesh);
        for name in &seed8 {
            let d = shared.get(name).unwrap();
            let t = s.landmarks.iter().find(|t| t.0 == *name).unwrap().2;
            let e = (d.position - t).length() / h;
            assert!(e < 0.12, "{name} on body {i}: {:.3} of the stature", e);
            sum += e;
            n += 1;
        }
    }
    // Held-out synthetic bodies (reports/mrf): about 2% of the stature on seed8.
    assert!(
        sum / (n as f64) < 0.035,
        "mean {:.4} of the stature",
        sum / n as f64
    );
}
