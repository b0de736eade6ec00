//! The body frame against the synthetic skeleton's joint centres (paper 000 §3.2's torso
//! bone, as `reports/segment` defines the truth: up from the middle of the hip joints to the
//! middle of the shoulder joints). Eight unseen closed bodies in assorted poses: every up
//! within 6°, and no systematic forward or backward lean left (the calibrated tilt of
//! `frame.rs` removes the ≈2.5° lean of the boundary-centre bone).
//!
//! Needs the body assets (`BODYMARK_ASSETS`, set by `scripts/test.sh`); skips when they are
//! missing.

use bodymark_mesh::DVec3;
use bodymark_segment::Segmenter;
use bodymark_synth::{AssetPaths, BodyModel, Generator, SynthOptions, SynthSample};

/// The joint-centre up of a synthetic body.
fn true_up(s: &SynthSample) -> DVec3 {
    let j = |n: &str| {
        s.joints
            .iter()
            .find(|(m, _)| m == n)
            .map(|x| x.1)
            .unwrap_or_else(|| panic!("joint {n}"))
    };
    let hips = (j("upperleg01.L") + j("upperleg01.R")) / 2.0;
    let shoulders = (j("upperarm01.L") + j("upperarm01.R")) / 2.0;
    (shoulders - hips).normalize()
}

#[test]
fn up_follows_the_joint_centres_without_a_lean() {
    let assets = match AssetPaths::discover(None) {
        Ok(a) => a,
        Err(e) => {
            assert!(
                std::env::var_os("BODYMARK_ASSETS").is_none(),
                "BODYMARK_ASSETS is set but the assets do not load: {e}"
            );
            eprintln!("skipping: body assets missing (run scripts/fetch-assets.sh)");
            return;
        }
    };
    let model = BodyModel::load(&assets).expect("assets load");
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
        let t = true_up(&s);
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
