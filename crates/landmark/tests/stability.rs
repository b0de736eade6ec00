//! A landmark must not jump because of noise far below the mesh resolution (issue 13): with
//! 1 nm of Gaussian noise on every vertex of a synthetic body, no landmark of the built-in
//! `phds` model moves more than 10 mm. Before the mode-seeking placement (`phds::placement`)
//! single landmarks moved by up to 58 mm (eyes 11 cm) under such noise.
//!
//! Needs the body assets (`BODYMARK_ASSETS`, set by `scripts/test.sh`); skips when they are
//! missing.

use bodymark_mesh::{DVec3, Mesh};
use bodymark_synth::{AssetPaths, BodyModel, Generator, SynthOptions};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// The body model, or `None` (skip) when the assets are missing and `BODYMARK_ASSETS` is unset.
fn body_model() -> Option<BodyModel> {
    match AssetPaths::discover(None) {
        Ok(a) => Some(BodyModel::load(&a).expect("assets load")),
        Err(e) => {
            assert!(
                std::env::var_os("BODYMARK_ASSETS").is_none(),
                "BODYMARK_ASSETS is set but the assets do not load: {e}"
            );
            eprintln!("skipping: body assets missing (run scripts/fetch-assets.sh)");
            None
        }
    }
}

fn noisy(mesh: &Mesh, sigma: f64, seed: u64) -> Mesh {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = Normal::new(0.0, sigma).expect("sigma > 0");
    let mut m = mesh.clone();
    for x in &mut m.positions {
        *x += DVec3::new(n.sample(&mut rng), n.sample(&mut rng), n.sample(&mut rng));
    }
    m
}

#[test]
fn one_nanometre_of_noise_moves_no_landmark_more_than_10_mm() {
    let Some(model) = body_model() else {
        return;
    };
    let generator = Generator::new(
        &model,
        SynthOptions {
            vertices: Some(6890),
            ..SynthOptions::default()
        },
    );
    let phds = bodymark_landmark::phds::builtin().expect("built-in model");
    let mut worst = (0.0f64, String::new());
    for body in 0..2u64 {
        let s = generator.sample(1313, body).expect("sample");
        let clean = phds.predict(&s.mesh).expect("clean body");
        assert_eq!(clean.landmarks.len(), 44);
        for k in 0..2u64 {
            let pred = phds
                .predict(&noisy(&s.mesh, 1e-9, 100 * body + k))
                .expect("noisy body");
            assert_eq!(pred.landmarks.len(), clean.landmarks.len());
            for d in &pred.landmarks {
                let c = clean.get(d.name).expect("same landmarks");
                let moved = (d.position - c.position).length();
                if moved > worst.0 {
                    worst = (moved, format!("{} on body {body}, noise seed {k}", d.name));
                }
            }
        }
    }
    assert!(
        worst.0 <= 0.010,
        "a landmark moved {:.1} mm under 1 nm of noise: {}",
        worst.0 * 1000.0,
        worst.1
    );
}
