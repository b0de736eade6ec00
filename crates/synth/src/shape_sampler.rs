//! Realistic phenotypes from anny's calibrated age/sex distributions (SPEC §3.7).

use crate::model::{Calibration, SAMPLED_LOCAL_CHANGES};
use crate::phenotype::{interp_clamped, interp_extrapolate, Phenotype};
use rand::Rng;
use rand_distr::{Beta, Distribution};
use serde::{Deserialize, Serialize};

/// What the phenotype sampler varies beyond anny's calibrated parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShapeOptions {
    /// Ages in years are drawn uniformly from this range.
    pub years: (f64, f64),
    /// Draw the race mix (three uniform weights) instead of one third each.
    pub race: bool,
    /// Draw cup size and firmness uniformly instead of 0.5.
    pub breasts: bool,
    /// Largest |value| of the symmetric local changes ([`SAMPLED_LOCAL_CHANGES`]) drawn
    /// uniformly; 0 turns them off.
    pub local_changes: f64,
    /// Width of each sex's gender band: `gender ~ U(0, w)` for males and `U(1 − w, 1)` for
    /// females, each with probability ½. `1.0` is anny's `U(0, 1)` (many androgynous
    /// bodies); the dataset default 0.3 gives clearly male and female bodies.
    #[serde(default = "one")]
    pub sex_band: f64,
}

fn one() -> f64 {
    1.0
}

impl ShapeOptions {
    /// Exactly anny's `SimpleShapeDistribution`: years U(0, 90), the calibrated Beta
    /// distributions for height, weight, muscle and proportions, everything else at 0.5.
    pub fn calibrated() -> ShapeOptions {
        ShapeOptions {
            years: (0.0, 90.0),
            race: false,
            breasts: false,
            local_changes: 0.0,
            sex_band: 1.0,
        }
    }
}

impl Default for ShapeOptions {
    /// The dataset default: calibrated ages 2–90 y and body build, clearly male or female
    /// bodies (`sex_band` 0.3), plus race mix, breast shape and local changes up to ±0.35 for
    /// more varied proportions.
    fn default() -> Self {
        ShapeOptions {
            years: (2.0, 90.0),
            race: true,
            breasts: true,
            local_changes: 0.35,
            sex_band: 0.3,
        }
    }
}

/// Draw a phenotype (SPEC §3.7): `years ~ U(years)`, `age = interp(years)` (extrapolating),
/// `gender ~ U(0,1)` choosing the boys (≤ 0.5) or girls table, and for height, weight, muscle
/// and proportions `x ~ Beta(α(age), β(age))` with α, β piecewise linear in age (clamped).
/// Returns the phenotype and the age in years.
///
/// `calibration` is `[boys, girls]` ([`crate::BodyModel::calibration`]).
pub fn sample_phenotype<R: Rng>(
    rng: &mut R,
    calibration: &[Calibration; 2],
    opts: &ShapeOptions,
) -> (Phenotype, f64) {
    let (y0, y1) = opts.years;
    let years = if y1 > y0 {
        rng.random_range(y0..y1)
    } else {
        y0
    };
    let gender: f64 = if opts.sex_band >= 1.0 {
        rng.random()
    } else {
        let w = opts.sex_band.clamp(0.0, 1.0);
        let u: f64 = rng.random::<f64>() * w;
        if rng.random_bool(0.5) {
            u
        } else {
            1.0 - u
        }
    };
    let table = &calibration[usize::from(gender > 0.5)];
    let age = interp_extrapolate(years, &table.years_anchors, &table.age_anchors);
    let mut draw = |name: &str| -> f64 {
        let [ages, alpha, beta] = &table.conditional[name];
        let a = interp_clamped(age, ages, alpha).max(1e-3);
        let b = interp_clamped(age, ages, beta).max(1e-3);
        match Beta::new(a, b) {
            Ok(d) => d.sample(rng).clamp(0.0, 1.0),
            Err(_) => a / (a + b),
        }
    };
    let height = draw("height");
    let weight = draw("weight");
    let muscle = draw("muscle");
    let proportions = draw("proportions");
    let mut p = Phenotype {
        gender,
        age,
        muscle,
        weight,
        height,
        proportions,
        ..Default::default()
    };
    if opts.race {
        p.african = rng.random();
        p.asian = rng.random();
        p.caucasian = rng.random();
    }
    if opts.breasts {
        p.cupsize = rng.random();
        p.firmness = rng.random();
    }
    if opts.local_changes > 0.0 {
        let m = opts.local_changes.min(1.0);
        for name in SAMPLED_LOCAL_CHANGES {
            // about half the parameters per body, so that bodies differ in different ways
            if rng.random_bool(0.5) {
                p.local.insert(name.to_string(), rng.random_range(-m..m));
            }
        }
    }
    (p, years)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use std::collections::BTreeMap;

    fn toy() -> [Calibration; 2] {
        let mut c = BTreeMap::new();
        for k in ["height", "weight", "muscle", "proportions"] {
            c.insert(
                k.to_string(),
                [vec![0.0, 1.0], vec![2.0, 8.0], vec![8.0, 2.0]],
            );
        }
        let cal = Calibration {
            age_anchors: vec![0.0, 0.05, 0.215, 0.415, 0.67, 0.77, 0.83, 1.0],
            years_anchors: vec![0.0, 1.0, 4.0, 11.0, 16.0, 18.0, 64.0, 110.0],
            conditional: c,
        };
        [cal.clone(), cal]
    }

    #[test]
    fn beta_moments_follow_the_table() {
        let cal = toy();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let opts = ShapeOptions {
            years: (100.0, 100.0),
            ..ShapeOptions::calibrated()
        };
        let n = 20000;
        let mut s = 0.0;
        for _ in 0..n {
            let (p, y) = sample_phenotype(&mut rng, &cal, &opts);
            assert_eq!(y, 100.0);
            assert!(p.local.is_empty() && p.cupsize == 0.5);
            s += p.height;
        }
        // age(100 y) ≈ 0.963 → α ≈ 7.78, β ≈ 2.22: mean α/(α+β) ≈ 0.778
        let age = interp_extrapolate(100.0, &cal[0].years_anchors, &cal[0].age_anchors);
        let a = 2.0 + 6.0 * age;
        let b = 8.0 - 6.0 * age;
        assert!((s / n as f64 - a / (a + b)).abs() < 0.005);
    }

    #[test]
    fn deterministic_for_a_seed() {
        let cal = toy();
        let o = ShapeOptions::default();
        let a = sample_phenotype(&mut rand_chacha::ChaCha8Rng::seed_from_u64(9), &cal, &o);
        let b = sample_phenotype(&mut rand_chacha::ChaCha8Rng::seed_from_u64(9), &cal, &o);
        assert_eq!(a, b);
        assert!(!a.0.local.is_empty());
    }
}
