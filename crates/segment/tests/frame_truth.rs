//! The body frame against the synthetic skeleton's joint centres (paper 000 §3.2's torso
//! bone, as `reports/segment` defines the truth: up from the middle of the hip joints to the
//! middle of the shoulder joints). Eight unseen closed bodies in assorted poses: every up
//! within 6°, and no systematic forward or backward lean left (the calibrated tilt of
//! `frame.rs` removes the ≈2.5° lean of the boundary-centre bone).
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
