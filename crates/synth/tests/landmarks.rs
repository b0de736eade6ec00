//! The frozen landmark table agrees with the written rules; left/right pairs are mirrors.

mod common;

use bodymark_synth::landmark_rules::{derive_landmarks, FrozenTable};

#[test]
fn frozen_landmarks_match_the_rules() {
    let Some(m) = common::model() else { return };
    let derived = derive_landmarks(m);
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/landmarks.json");
    if std::env::var_os("BODYMARK_BLESS").is_some() {
        std::fs::write(
            &path,
            serde_json::to_string_pretty(&derived).unwrap() + "\n",
        )
        .unwrap();
    }
    let frozen: FrozenTable =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(frozen.landmarks.len(), 44);
    for (a, b) in frozen.landmarks.iter().zip(&derived.landmarks) {
        assert_eq!(a.name, b.name);
        assert_eq!(
            a.vertices, b.vertices,
            "{}: rule and frozen table differ (BODYMARK_BLESS=1 to refreeze after review)",
            a.name
        );
        for (x, y) in a.weights.iter().zip(&b.weights) {
            assert!((x - y).abs() < 1e-9, "{}", a.name);
        }
    }
}

#[test]
fn pairs_mirror_exactly_on_the_rest_template() {
    use bodymark_data::catalog::{landmark_index, Side, LANDMARKS};
    use bodymark_synth::landmarks::{frozen_table, position, resolve};
    let Some(m) = common::model() else { return };
    let lms = resolve(&m.skin, &frozen_table().unwrap()).unwrap();
    assert_eq!(lms.len(), 44);
    let mesh = m.skin.mesh(m.skin.pick(&m.template));
    for (l, def) in lms.iter().zip(&LANDMARKS) {
        let p = position(l, &m.template);
        // the surface point and the frozen weights agree
        assert!((mesh.point_at(&l.point) - p).length() < 1e-12, "{}", l.name);
        match def.side {
            Side::Mid => assert!(p.x.abs() < 1e-9, "{} off the mid-line: x = {}", l.name, p.x),
            Side::Left => {
                assert!(p.x > 0.0, "{} must be on the subject's left (+X)", l.name);
                let r = &lms[landmark_index(def.mirror().unwrap()).unwrap()];
                let q = position(r, &m.template);
                let mirrored = glam::DVec3::new(-p.x, p.y, p.z);
                assert!((q - mirrored).length() < 1e-9, "{}: {p} vs {q}", l.name);
            }
            Side::Right => {}
        }
    }
}
