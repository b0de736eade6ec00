//! Statures and body masses of 1000 sampled adults follow the calibrated distribution: their
//! means and spreads are within 3% of those of an independent reference (the numpy prototype
//! of SPEC §6 with anny's calibration tables, 4000 adults of 18–90 years, numpy's Beta
//! sampler), stored in `data/calibration_reference.json`.

mod common;

use bodymark_synth::{sample_phenotype, ShapeOptions};
use rand::SeedableRng;

#[derive(serde::Deserialize)]
struct Reference {
    n: usize,
    years: [f64; 2],
    stature_mean: f64,
    stature_std: f64,
    mass_mean: f64,
    mass_std: f64,
}

fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let s = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    (m, s)
}

#[test]
fn adult_statures_and_masses_match_the_calibrated_distribution() {
    let Some(m) = common::model() else { return };
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/calibration_reference.json");
    let r: Reference = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    assert!(r.n >= 1000);
    let opts = ShapeOptions {
        years: (r.years[0], r.years[1]),
        ..ShapeOptions::calibrated()
    };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2024);
    let (mut h, mut w) = (Vec::new(), Vec::new());
    for _ in 0..1000 {
        let (p, _) = sample_phenotype(&mut rng, &m.calibration, &opts);
        let (v, _) = m.rest_vertices(&p).unwrap();
        let mesh = m.skin.mesh(m.skin.pick(&v));
        h.push(mesh.bounding_box().unwrap().extent().z);
        w.push(mesh.signed_volume() * 980.0);
    }
    let (hm, hs) = mean_std(&h);
    let (wm, ws) = mean_std(&w);
    let rel = |a: f64, b: f64| (a - b).abs() / b;
    let report = format!(
        "stature {hm:.4} ± {hs:.4} m (reference {:.4} ± {:.4}); mass {wm:.2} ± {ws:.2} kg (reference {:.2} ± {:.2})",
        r.stature_mean, r.stature_std, r.mass_mean, r.mass_std
    );
    eprintln!("{report}");
    assert!(rel(hm, r.stature_mean) < 0.03, "{report}");
    assert!(rel(hs, r.stature_std) < 0.03, "{report}");
    assert!(rel(wm, r.mass_mean) < 0.03, "{report}");
    assert!(rel(ws, r.mass_std) < 0.03, "{report}");
}
