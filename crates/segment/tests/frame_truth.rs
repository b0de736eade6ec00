//! The body frame against the synthetic skeleton's joint centres (paper 000 §3.2's torso
//! bone, as `reports/segment` defines the truth: up from the middle of the hip joints to the
//! middle of the shoulder joints). Eight unseen closed bodies in assorted poses: every up
//! within 6°, and no systematic forward or backward lean left (the calibrated tilt of
//! `frame.rs` removes the ≈2.5° lean of the boundary-centre bone).
//!
//! A second test takes bodies with scanner holes, where the learned refinement of
//! `bodymark_segment::refine` must do better than the boundary-centre frame alone.
//!
//! Needs the body assets (`BODYMARK_ASSETS`, set by `scripts/test.sh`); skips when they are
//! missing.

use bodymark_segment::Segmenter;
use bodymark_synth::{Generator, SynthOptions};

mod common;

#[test]
fn up_follows_the_joint_centres_without_a_lean() {
    let Some(model) = common::body_model() else {
        return;
    };
    let opts = SynthOptions {
        vertices: Some(2500),
        ..SynthOptions::default()
    };
    let generator = Generator::new(&model, opts);
    let seg = Segmenter::default_model().expect("embedded model");
    let (mut lean, mut errors) = (Vec::new(), Vec::new());
    for index in 0..8 {
        let s = generator.sample(4242, index).expect("sample");
        let r = seg.segment(&s.mesh).expect("segments");
        let (t, _) = s.torso_frame().expect("the skeleton's frame");
        let err = r.frame.up_error_deg(t);
        errors.push(err);
        // Signed: positive when the truth leans further forward than the estimate.
        lean.push((t - r.frame.up).dot(r.frame.front).to_degrees());
        eprintln!(
            "body {index} ({}): up error {err:.2}°, lean {:.2}°",
            s.meta.pose.family.name(),
            lean[lean.len() - 1]
        );
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    assert!(
        errors.iter().all(|&e| e < 6.0),
        "up errors {errors:?} (degrees)"
    );
    assert!(mean(&errors) < 3.0, "mean up error {:.2}°", mean(&errors));
    assert!(
        mean(&lean).abs() < 1.5,
        "mean forward lean of the truth against the estimate {:.2}° (leans {lean:?})",
        mean(&lean)
    );
}

/// Bodies with scanner holes: the learned refinement (`bodymark_segment::refine`, on by
/// default) must bring the up axis closer to the joint-centre truth than the boundary-centre
/// frame alone, on bodies of a seed it was not fitted on.
#[test]
fn the_refinement_straightens_up_on_holed_bodies() {
    let Some(model) = common::body_model() else {
        return;
    };
    let opts = SynthOptions {
        vertices: Some(5000),
        augment: bodymark_synth::Augment {
            holes: true,
            ..bodymark_synth::Augment::default()
        },
        ..SynthOptions::default()
    };
    let generator = Generator::new(&model, opts);
    let refined = Segmenter::default_model().expect("embedded model");
    let mut plain = refined.clone();
    let mut o = plain.options().clone();
    o.refine_frame = false;
    plain.set_options(o);
    let (mut with, mut without) = (Vec::new(), Vec::new());
    for index in 0..12 {
        let s = generator.sample(4343, index).expect("sample");
        let (t, _) = s.torso_frame().expect("the skeleton's frame");
        let a = refined
            .segment(&s.mesh)
            .expect("segments")
            .frame
            .up_error_deg(t);
        let b = plain
            .segment(&s.mesh)
            .expect("segments")
            .frame
            .up_error_deg(t);
        eprintln!(
            "body {index} ({}): up error {a:.2}° refined, {b:.2}° boundary centres only",
            s.meta.pose.family.name()
        );
        with.push(a);
        without.push(b);
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let within = |v: &[f64]| v.iter().filter(|&&e| e <= 5.0).count();
    assert!(
        mean(&with) < 0.8 * mean(&without),
        "mean up error {:.2}° refined vs {:.2}° without",
        mean(&with),
        mean(&without)
    );
    assert!(within(&with) >= within(&without), "{with:?} vs {without:?}");
}
