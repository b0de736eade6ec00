//! The `heatkp` landmarker (paper 002): ADF maxima on analytic shapes, the classifiers
//! against scikit-learn, training through the registry, and the built-in model on synthetic
//! bodies.
//!
//! The body tests need the body assets (`BODYMARK_ASSETS`, set by `scripts/test.sh`) and skip
//! when they are missing.

use bodymark_landmark::heatkp::classify::{Dissimilarity, Examples, Knn, Metric};
use bodymark_landmark::heatkp::points::{adf_scales, salient_points};
use bodymark_landmark::{PrepareOptions, PreparedBody, TrainOptions};
use bodymark_mesh::{shapes, topology, DVec3, Mesh};
use bodymark_spectral::LaplaceBeltrami;
mod common;

use common::{generator, model, stature};

/// The five protrusion directions of the star body: head, two hands, two feet.
fn tips() -> [DVec3; 5] {
    [
        DVec3::new(0.0, 0.0, 1.0),
        DVec3::new(1.0, 0.0, 0.25).normalize(),
        DVec3::new(-1.0, 0.0, 0.25).normalize(),
        DVec3::new(0.35, 0.0, -1.0).normalize(),
        DVec3::new(-0.35, 0.0, -1.0).normalize(),
    ]
}

/// A sphere with five smooth capsule-like limbs (radius grows to 2.2 along each tip).
fn star_body() -> Mesh {
    let mut m = shapes::icosphere(1.0, 4);
    for p in m.positions.iter_mut() {
        let u = p.normalize();
        let bump: f64 = tips()
            .iter()
            .map(|d| 1.2 * (-(1.0 - u.dot(*d)) / 0.03).exp())
            .sum();
        *p = u * (1.0 + bump);
    }
    m
}

#[test]
fn coarse_adf_maxima_are_the_limb_tips_of_a_capsule_body() {
    let mesh = star_body();
    let mut lb = LaplaceBeltrami::new(&mesh);
    let adf = adf_scales(lb.eigenpairs(100).unwrap());
    let nb = topology::vertex_neighbours(&mesh.faces, mesh.vertex_count());
    let pts = salient_points(&mesh, &nb, &adf, &[100, 25], 1, 0.3);
    for d in tips() {
        let tip = d * 2.2;
        let near = pts
            .iter()
            .filter(|p| (mesh.positions[p.vertex as usize] - tip).length() < 0.15)
            .count();
        assert_eq!(near, 1, "one salient point at the tip {d:?}: {pts:?}");
    }
    // The coarsest scale finds the tips and nothing else.
    let coarse = salient_points(&mesh, &nb, &adf, &[100], 1, 0.3);
    assert_eq!(coarse.len(), 5, "{coarse:?}");
    // And a sphere has no stable extremities: far fewer coarse maxima than vertices, none
    // singled out by the ADF (its range is tiny).
    let sphere = shapes::icosphere(1.0, 3);
    let mut lb = LaplaceBeltrami::new(&sphere);
    let a = adf_scales(lb.eigenpairs(30).unwrap());
    let col: Vec<f64> = (0..a.nrows()).map(|i| a[(i, 99)]).collect();
    let (lo, hi) = col
        .iter()
        .fold((f64::INFINITY, 0.0f64), |m, &v| (m.0.min(v), m.1.max(v)));
    assert!((hi - lo) / hi < 0.05, "{lo} {hi}");
}

fn reference() -> serde_json::Value {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/heatkp_sklearn.json"
    ))
    .unwrap();
    serde_json::from_str(&text).unwrap()
}

fn rows(v: &serde_json::Value) -> Vec<Vec<f32>> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|r| {
            r.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap() as f32)
                .collect()
        })
        .collect()
}

#[test]
fn knn_matches_scikit_learn() {
    let r = reference();
    let train = rows(&r["train"]);
    let labels: Vec<u16> = r["labels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_u64().unwrap() as u16)
        .collect();
    let mut ex = Examples::new(train[0].len());
    for (row, &l) in train.iter().zip(&labels) {
        ex.push(row, l);
    }
    let knn = Knn {
        k: 5,
        classes: 3,
        examples: ex.clone(),
    };
    let test = rows(&r["test"]);
    let proba = rows(&r["knn5_proba"]);
    for (x, want) in test.iter().zip(&proba) {
        let got = knn.posteriors(x);
        for c in 0..3 {
            assert!(
                (got[c] - want[c] as f64).abs() < 1e-6,
                "{got:?} vs scikit-learn {want:?}"
            );
        }
    }
    // The Fisher discriminant in the angular dissimilarity space picks the classes
    // scikit-learn's shrunk LDA picks in the same space.
    let mut protos = Examples::new(train[0].len());
    for i in r["prototype_rows"].as_array().unwrap() {
        let i = i.as_u64().unwrap() as usize;
        protos.push(&train[i], labels[i]);
    }
    let d = Dissimilarity::fit(&ex, protos, 3, Metric::Angular, 0.01).unwrap();
    let want: Vec<usize> = r["lda_angular_pred"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_u64().unwrap() as usize)
        .collect();
    let agree = test
        .iter()
        .zip(&want)
        .filter(|(x, w)| {
            let p = d.posteriors(x);
            let c = (0..3).max_by(|&a, &b| p[a].total_cmp(&p[b])).unwrap();
            c == **w
        })
        .count();
    assert!(agree * 100 >= 95 * test.len(), "{agree} of {}", test.len());
}

#[test]
fn trains_through_the_registry_and_names_extremities_on_their_side() {
    let Some(model) = model() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let gen = generator(model);
    bodymark_synth::write_dataset(dir.path(), &gen, 5, 10, 2, false, &|_| {}).unwrap();
    let ds = bodymark_data::dataset::Dataset::open(dir.path()).unwrap();
    let mut opts = TrainOptions::default();
    // Ten bodies are too few to calibrate on, and to let ten neighbours vote.
    opts.settings
        .insert("precision".into(), serde_json::json!(0.0));
    opts.settings.insert("k".into(), serde_json::json!(1));
    let train = bodymark_landmark::method("heatkp")
        .unwrap()
        .train
        .expect("trainable");
    let a = train(&ds, &opts).unwrap();
    let model_file = a.to_model().unwrap();
    let b = train(&ds, &opts).unwrap().to_model().unwrap();
    assert_eq!(model_file.payload, b.payload, "deterministic");
    let names = a.landmarks();
    for n in ["head_top", "toe_l", "toe_r"] {
        assert!(names.contains(&n), "{n} learned: {names:?}");
    }
    // Through the model file and on held-out bodies.
    let back = bodymark_landmark::load_model(&model_file).unwrap();
    for i in 0..2 {
        let s = gen.sample(777, i).unwrap();
        let pred = back.predict(&s.mesh).unwrap();
        let truth = |n: &str| s.landmarks.iter().find(|t| t.0 == n).unwrap().2;
        // Trained on ten bodies, the feet are told apart from everything; the head top
        // needs the built-in model's hundreds (tested below).
        for n in ["toe_l", "toe_r", "heel_l", "heel_r"] {
            let d = pred.get(n).unwrap_or_else(|| {
                panic!(
                    "{n} found on body {i}: {:?} {:?}",
                    pred.landmarks.iter().map(|d| d.name).collect::<Vec<_>>(),
                    pred.warnings
                )
            });
            assert!(
                (d.position - truth(n)).length() < 0.08,
                "{n} is {:.0} mm off",
                (d.position - truth(n)).length() * 1e3
            );
            assert!((0.0..=1.0).contains(&d.confidence));
        }
        // Left is left: each toe is nearer its own truth than the other side's.
        let l = pred.get("toe_l").unwrap().position;
        assert!((l - truth("toe_l")).length() < (l - truth("toe_r")).length());
    }
    opts.settings.insert("bogus".into(), serde_json::json!(1));
    assert!(train(&ds, &opts).is_err());
}

#[test]
fn the_built_in_model_is_precise_and_shares_the_preparation_with_phds() {
    let Some(model) = model() else {
        return;
    };
    let heatkp = bodymark_landmark::method("heatkp")
        .unwrap()
        .builtin
        .unwrap()()
    .unwrap();
    let phds = bodymark_landmark::method("phds").unwrap().builtin.unwrap()().unwrap();
    let need = heatkp.preparation().unwrap();
    assert!(need.union(&phds.preparation().unwrap()).is_some());
    let gen = generator(model);
    let (mut returned, mut within) = (0usize, 0usize);
    for i in 0..3 {
        let s = gen.sample(31337, i).unwrap();
        let opts: PrepareOptions = need.union(&phds.preparation().unwrap()).unwrap();
        let body = PreparedBody::new(&s.mesh, opts).unwrap();
        let shared = heatkp.predict_prepared(&body).unwrap();
        let alone = heatkp.predict(&s.mesh).unwrap();
        assert_eq!(
            shared.landmarks, alone.landmarks,
            "same result on a shared preparation"
        );
        let p = phds.predict_prepared(&body).unwrap();
        assert_eq!(p.landmarks, phds.predict(&s.mesh).unwrap().landmarks);
        // Stature ≈ 0.9 of the geodesic diameter for an A pose: 5% of the diameter is
        // about 5.5% of the stature; Euclidean error bounds the geodesic one from below, so
        // this is a looser check than the acceptance's.
        // The body's largest extent (its stature in an A pose, whatever the up axis).
        let stature = stature(&s.mesh);
        for d in &shared.landmarks {
            let t = s.landmarks.iter().find(|t| t.0 == d.name).unwrap().2;
            returned += 1;
            within += usize::from((d.position - t).length() <= 0.055 * stature);
        }
    }
    assert!(returned >= 3 * 6, "{returned} landmarks on 3 bodies");
    assert!(
        within * 100 >= 85 * returned,
        "{within} of {returned} within 5.5% of stature"
    );
}
