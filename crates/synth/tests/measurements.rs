//! The true measurements `synth` writes: taken before augmentation (so the same body rotated,
//! scaled or holed has the same ones), plausible for an adult, and what `bodymark_measure`
//! gives when it measures the augmented mesh with the true landmarks, parts and frame.

mod common;

use bodymark_measure::{measure, BodyInput, InputLandmark, MeasureOptions};
use bodymark_synth::{Augment, Generator, SynthOptions, SynthSample};

/// A sample measured on its own (augmented) mesh with its true landmarks, parts and frame.
fn measure_truly(b: &SynthSample) -> bodymark_measure::Sheet {
    let (up, front) = b.torso_frame().unwrap();
    let lms: Vec<InputLandmark> = b
        .landmarks
        .iter()
        .map(|(n, _, x)| InputLandmark {
            name: n.to_string(),
            position: *x,
            confidence: 1.0,
        })
        .collect();
    measure(
        &BodyInput {
            mesh: &b.mesh,
            mm_per_unit: 1000.0 * b.units.to_metres().unwrap(),
            up,
            front,
            parts14: &b.parts14,
            landmarks: &lms,
            support: None,
        },
        &MeasureOptions::default(),
    )
    .unwrap()
}

#[test]
fn true_measurements_ignore_augmentation_and_match_a_rotated_millimetre_mesh() {
    let Some(m) = common::model() else {
        eprintln!("skipped: no body assets");
        return;
    };
    let plain = Generator::new(m, SynthOptions::default());
    let moved = Generator::new(
        m,
        SynthOptions {
            augment: Augment {
                rotate: true,
                units: true,
                ..Default::default()
            },
            ..Default::default()
        },
    );
    for index in [0u64, 3] {
        let a = plain.sample(5, index).unwrap();
        let b = moved.sample(5, index).unwrap();
        assert!(
            a.measurements.len() >= 60,
            "{} measurements",
            a.measurements.len()
        );
        assert_eq!(
            a.measurements, b.measurements,
            "augmentation changed the truth"
        );
        let get = |n: &str| a.measurements.iter().find(|x| x.name == n).unwrap().value;
        // a person: stature matches the generator's own, girths in human ranges
        assert!(
            (get("stature") - 1000.0 * a.meta.stature_m).abs() < 60.0,
            "{} vs {}",
            get("stature"),
            a.meta.stature_m
        );
        assert!(
            (350.0..1700.0).contains(&get("waist_girth")),
            "{}",
            get("waist_girth")
        );
        assert!(
            get("hip_girth") > get("thigh_girth_l") && get("thigh_girth_l") > get("calf_girth_l")
        );
        assert!(
            get("calf_girth_l") > get("ankle_girth_l")
                && get("wrist_girth_l") < get("forearm_girth_l")
        );
        assert!(
            (10.0..250.0).contains(&get("body_volume")),
            "{} L",
            get("body_volume")
        );
        let parts: f64 = a
            .measurements
            .iter()
            .filter(|x| x.name.starts_with("volume_"))
            .map(|x| x.value)
            .sum();
        // (caps at three-segment junctions do not cancel exactly: within 2.5%)
        assert!(
            (parts / get("body_volume") - 1.0).abs() < 0.025,
            "segments {parts} of {}",
            get("body_volume")
        );
        // the rotated, rescaled mesh measured with its true landmarks, parts and frame gives
        // the same numbers: the frame and units are handled, not assumed
        let sheet = measure_truly(&b);
        for t in &a.measurements {
            let x = sheet
                .get(&t.name)
                .unwrap_or_else(|| panic!("{} missing", t.name));
            let tol = if t.unit == "mm" {
                0.5
            } else {
                1e-3 * t.value.abs()
            };
            assert!(
                (x.value - t.value).abs() <= tol,
                "{}: {} vs {}",
                t.name,
                x.value,
                t.value
            );
        }
    }
}

#[test]
fn a_sitting_body_is_measured_with_a_posture_warning_and_a_standing_one_without() {
    let Some(m) = common::model() else {
        eprintln!("skipped: no body assets");
        return;
    };
    for (family, sits) in [
        (bodymark_synth::PoseFamily::Sitting, true),
        (bodymark_synth::PoseFamily::APose, false),
    ] {
        let g = Generator::new(
            m,
            SynthOptions {
                poses: vec![family],
                ..Default::default()
            },
        );
        let b = g.sample(8, 1).unwrap();
        let sheet = measure_truly(&b);
        let warned = sheet
            .warnings
            .iter()
            .any(|w| w.contains("not standing upright"));
        assert_eq!(warned, sits, "{family:?}: {:?}", sheet.warnings);
        let stature = sheet.get("stature").unwrap();
        assert_eq!(
            stature.warnings.iter().any(|w| w.contains("standing")),
            sits
        );
    }
}
