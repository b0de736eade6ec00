//! The `kcca` landmarker (paper 001): training through the registry (deterministic, the
//! supervised dictionary lowering its triplet loss), detection on held-out bodies with no
//! left/right swap, the ablation settings, and the built-in model on a preparation shared
//! with `phds`.
//!
//! The body tests need the body assets (`BODYMARK_ASSETS`, set by `scripts/test.sh`) and skip
//! when they are missing.

use bodymark_landmark::kcca::Kcca;
use bodymark_landmark::{PreparedBody, TrainOptions};
use bodymark_synth::{Generator, PoseFamily, SynthOptions};
mod common;

use common::{generator, model, stature};

#[test]
fn trains_through_the_registry_deterministically_and_detects_on_held_out_bodies() {
    let Some(model) = model() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    // Two poses per subject, so the dictionary's triplet supervision has positive pairs.
    let gen = Generator::new(
        model,
        SynthOptions {
            vertices: Some(2048),
            poses: vec![PoseFamily::APose, PoseFamily::Relaxed],
            poses_per_subject: 2,
            ..SynthOptions::default()
        },
    );
    bodymark_synth::write_dataset(dir.path(), &gen, 7, 16, 2, false, &|_| {}).unwrap();
    let ds = bodymark_data::dataset::Dataset::open(dir.path()).unwrap();
    let mut opts = TrainOptions {
        landmarks: bodymark_data::catalog::landmark_set("seed16").unwrap(),
        ..TrainOptions::default()
    };
    opts.settings
        .insert("dictionary_epochs".into(), serde_json::json!(4));
    let train = bodymark_landmark::method("kcca")
        .unwrap()
        .train
        .expect("trainable");
    let a = train(&ds, &opts).unwrap();
    let file = a.to_model().unwrap();
    let b = train(&ds, &opts).unwrap().to_model().unwrap();
    assert_eq!(file.payload, b.payload, "deterministic");
    assert_eq!(a.landmarks().len(), 16);
    let k = Kcca::from_model(&file).unwrap();
    let loss = &k.triplet_loss;
    assert!(loss.len() >= 2, "supervised passes ran: {loss:?}");
    assert!(
        loss.last().unwrap() < &loss[0],
        "triplet loss falls: {loss:?}"
    );
    let back = bodymark_landmark::load_model(&file).unwrap();
    let held_out = generator(model);
    let (mut sum, mut n) = (0.0, 0usize);
    for i in 0..2 {
        let s = held_out.sample(4242, i).unwrap();
        let pred = back.predict(&s.mesh).unwrap();
        assert_eq!(pred.landmarks.len(), 16, "{:?}", pred.warnings);
        let truth = |n: &str| s.landmarks.iter().find(|t| t.0 == n).unwrap().2;
        let h = stature(&s.mesh);
        for d in &pred.landmarks {
            assert!((0.0..=1.0).contains(&d.confidence));
            sum += (d.position - truth(d.name)).length() / h;
            n += 1;
        }
        // Left is left for every pair.
        for base in ["knuckle", "elbow", "acromion", "knee", "heel", "toe"] {
            let l = pred.get(&format!("{base}_l")).unwrap().position;
            let (tl, tr) = (truth(&format!("{base}_l")), truth(&format!("{base}_r")));
            assert!(
                (l - tl).length() < (l - tr).length(),
                "{base}_l on the left"
            );
        }
    }
    // Trained on 16 bodies only: a loose bound (the built-in model is tested below).
    let mean = sum / n as f64;
    assert!(mean < 0.08, "mean error {:.3} of stature", mean);
    // Each ablation setting takes effect on its own: the constraints (without the
    // multilateration, which would otherwise take over), and the multilateration passes.
    let set = |pairs: &[(&str, serde_json::Value)]| {
        let m: std::collections::BTreeMap<String, serde_json::Value> = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.clone()))
            .collect();
        k.with_detection_settings(&m).unwrap()
    };
    let s = held_out.sample(4242, 0).unwrap();
    let vertices = |m: &Kcca| -> Vec<u32> {
        bodymark_landmark::Landmarker::predict(m, &s.mesh)
            .unwrap()
            .landmarks
            .iter()
            .map(|d| d.vertex)
            .collect()
    };
    let no_passes = set(&[("passes", serde_json::json!(0))]);
    let no_constraints = set(&[
        ("passes", serde_json::json!(0)),
        ("constraints", serde_json::json!(false)),
    ]);
    assert!(!no_constraints.settings.constraints);
    assert_ne!(
        vertices(&no_passes),
        vertices(&no_constraints),
        "constraints"
    );
    assert_ne!(vertices(&no_passes), vertices(&k), "multilateration passes");
    // Bad detection settings are refused, not run.
    let mut bad = std::collections::BTreeMap::new();
    bad.insert("eps_geo".to_string(), serde_json::json!(0.0));
    assert!(k.with_detection_settings(&bad).is_err());
    let mut bad = std::collections::BTreeMap::new();
    bad.insert("refine".to_string(), serde_json::json!("ture"));
    assert!(k.with_detection_settings(&bad).is_err());
    // A model whose parts do not fit together is refused when loaded, not during detection.
    let mut broken = k.clone();
    broken.spread.pop();
    let f = bodymark_landmark::Landmarker::to_model(&broken).unwrap();
    let e = Kcca::from_model(&f).unwrap_err().to_string();
    assert!(e.contains("inconsistent"), "{e}");
    // A training-time key is refused as a detection setting; unknown keys are refused.
    let mut bad = std::collections::BTreeMap::new();
    bad.insert("atoms".to_string(), serde_json::json!(8));
    assert!(k.with_detection_settings(&bad).is_err());
    opts.settings.insert("bogus".into(), serde_json::json!(1));
    assert!(train(&ds, &opts).is_err());
}

#[test]
fn the_built_in_model_is_precise_and_shares_the_preparation_with_phds() {
    let Some(model) = model() else {
        return;
    };
    let kcca = bodymark_landmark::method("kcca").unwrap().builtin.unwrap()().unwrap();
    assert_eq!(kcca.landmarks().len(), 44);
    let phds = bodymark_landmark::method("phds").unwrap().builtin.unwrap()().unwrap();
    let prep = phds.preparation().unwrap();
    assert!(prep.serves(&kcca.preparation().unwrap()));
    let gen = generator(model);
    let seed16 = bodymark_data::catalog::landmark_set("seed16").unwrap();
    let (mut sum, mut n) = (0.0, 0usize);
    for i in 0..3 {
        let s = gen.sample(31337, i).unwrap();
        let body = PreparedBody::new(&s.mesh, prep).unwrap();
        let shared = kcca.predict_prepared(&body).unwrap();
        let alone = kcca.predict(&s.mesh).unwrap();
        assert_eq!(
            shared.landmarks, alone.landmarks,
            "same on a shared preparation"
        );
        let h = stature(&s.mesh);
        for name in &seed16 {
            let d = shared.get(name).unwrap();
            let t = s.landmarks.iter().find(|t| t.0 == *name).unwrap().2;
            sum += (d.position - t).length() / h;
            n += 1;
        }
    }
    // About 2% of the stature (35 mm) on A-pose bodies; phds is at about 0.6%.
    let mean = sum / n as f64;
    assert!(mean < 0.035, "mean seed16 error {:.4} of stature", mean);
}
