//! Phenotype parameters and anny's weighting of the 624 macro blend shapes (SPEC §3.3–3.4).

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The macro parameters of a body, in anny's conventions (which differ from MPFB's).
///
/// * `gender` – 0 = male, 1 = female.
/// * `age` – −1/3 = newborn, 0 = baby (1 y), 1/3 = child, 2/3 = young adult, 1 = old;
///   [`crate::years_to_age`] maps years to it.
/// * `muscle`, `weight`, `cupsize`, `firmness` – 0 … 1, 0.5 = average.
/// * `height` – 0 … 1 over the min/max targets (0.5 is their average, not the base mesh).
/// * `proportions` – 0 = ideal, 1 = uncommon.
/// * `african`, `asian`, `caucasian` – race mix, normalised to sum 1 (all 0 = one third each).
/// * `local` – local-change parameters in −1 … 1 by name (e.g. `measure-waist-circ-incr`); each
///   must be one the model loaded ([`crate::BodyModel::local_change_names`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Phenotype {
    /// 0 = male, 1 = female.
    pub gender: f64,
    /// −1/3 … 1 (see the type's docs).
    pub age: f64,
    /// 0 … 1.
    pub muscle: f64,
    /// 0 … 1.
    pub weight: f64,
    /// 0 … 1.
    pub height: f64,
    /// 0 = ideal … 1 = uncommon.
    pub proportions: f64,
    /// 0 … 1 (female bodies only).
    pub cupsize: f64,
    /// 0 … 1 (female bodies only).
    pub firmness: f64,
    /// Race mix.
    pub african: f64,
    /// Race mix.
    pub asian: f64,
    /// Race mix.
    pub caucasian: f64,
    /// Local changes by name, −1 … 1.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub local: BTreeMap<String, f64>,
}

impl Default for Phenotype {
    /// Anny's default phenotype: every macro parameter 0.5, race one third each.
    fn default() -> Self {
        Phenotype {
            gender: 0.5,
            age: 0.5,
            muscle: 0.5,
            weight: 0.5,
            height: 0.5,
            proportions: 0.5,
            cupsize: 0.5,
            firmness: 0.5,
            african: 0.5,
            asian: 0.5,
            caucasian: 0.5,
            local: BTreeMap::new(),
        }
    }
}

/// The 27 factor names in anny's `PHENOTYPE_VARIATIONS` order.
pub const FACTORS: [&str; 27] = [
    "african",
    "asian",
    "caucasian",
    "male",
    "female",
    "newborn",
    "baby",
    "child",
    "young",
    "old",
    "minmuscle",
    "averagemuscle",
    "maxmuscle",
    "minweight",
    "averageweight",
    "maxweight",
    "minheight",
    "maxheight",
    "idealproportions",
    "uncommonproportions",
    "mincup",
    "averagecup",
    "maxcup",
    "minfirmness",
    "averagefirmness",
    "maxfirmness",
    // sentinel so that indices stay in range for keys of length < 6
    "one",
];

const RACE: [usize; 3] = [0, 1, 2];
const GENDER: [usize; 2] = [3, 4];
const AGE: [usize; 5] = [5, 6, 7, 8, 9];
const MUSCLE: [usize; 3] = [10, 11, 12];
const WEIGHT: [usize; 3] = [13, 14, 15];
const HEIGHT: [usize; 2] = [16, 17];
const PROP: [usize; 2] = [18, 19];
const CUP: [usize; 3] = [20, 21, 22];
const FIRM: [usize; 3] = [23, 24, 25];
/// Index of the factor that is always 1.
const ONE: usize = 26;

/// Piecewise-linear "hat" weights of `x` over sorted `anchors` (anny's
/// `linear_interpolation_coefficients`, clamped): at most two neighbouring weights are non-zero
/// and they sum to 1.
pub fn hat_weights(x: f64, anchors: &[f64]) -> Vec<f64> {
    let n = anchors.len();
    let x = x.clamp(anchors[0], anchors[n - 1]);
    let mut w = vec![0.0; n];
    // searchsorted(side = "left"): first index with anchors[i] >= x
    let ss = anchors.iter().position(|&a| a >= x).unwrap_or(n);
    let i = ss.clamp(1, n - 1);
    let t = (x - anchors[i - 1]) / (anchors[i] - anchors[i - 1]);
    w[i - 1] = 1.0 - t;
    w[i] = t;
    w
}

/// The 27 factor weights of a phenotype (SPEC §3.3): hat weights per variable over its anchors
/// (age over `[−1/3, 0, 1/3, 2/3, 1]`, the others over `linspace(0, 1, n)`), and the race mix
/// normalised.
pub fn factor_weights(p: &Phenotype) -> [f64; 27] {
    let mut f = [0.0; 27];
    let mut put = |idx: &[usize], w: Vec<f64>| {
        for (i, x) in idx.iter().zip(w) {
            f[*i] = x;
        }
    };
    put(&GENDER, hat_weights(p.gender, &[0.0, 1.0]));
    put(
        &AGE,
        hat_weights(p.age, &[-1.0 / 3.0, 0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0]),
    );
    put(&MUSCLE, hat_weights(p.muscle, &[0.0, 0.5, 1.0]));
    put(&WEIGHT, hat_weights(p.weight, &[0.0, 0.5, 1.0]));
    put(&HEIGHT, hat_weights(p.height, &[0.0, 1.0]));
    put(&PROP, hat_weights(p.proportions, &[0.0, 1.0]));
    put(&CUP, hat_weights(p.cupsize, &[0.0, 0.5, 1.0]));
    put(&FIRM, hat_weights(p.firmness, &[0.0, 0.5, 1.0]));
    let r = [p.african.max(0.0), p.asian.max(0.0), p.caucasian.max(0.0)];
    let s: f64 = r.iter().sum();
    for (k, i) in RACE.iter().enumerate() {
        f[*i] = if s > 0.0 { r[k] / s } else { 1.0 / 3.0 };
    }
    f[ONE] = 1.0;
    f
}

/// Which of anny's five blocks a macro shape belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Block {
    /// `universal-{g}-{a}-{m}-{w}`.
    Universal,
    /// `{race}-{g}-{a}`.
    Race,
    /// `height/{g}-{a}-{m}-{w}-{h}`.
    Height,
    /// `proportions/{g}-{a}-{m}-{w}-{p}`.
    Proportions,
    /// `breast/female-{a}-{m}-{w}-{cup}-{firm}` (only the files that exist).
    Breast,
}

/// One macro blend shape: its key (the factors whose weights multiply into its coefficient),
/// the target file relative to `targets/`, and whether it is a synthesised newborn shape.
#[derive(Debug, Clone, PartialEq)]
pub struct MacroShape {
    /// Block.
    pub block: Block,
    /// Factor indices into [`FACTORS`]; the coefficient is the product of their weights.
    pub key: Vec<usize>,
    /// Target file relative to `targets/` (newborn keys name the baby file).
    pub file: String,
    /// `true` for newborn keys (synthesised from the baby file, SPEC §3.4).
    pub newborn: bool,
}

impl MacroShape {
    /// The label anny gives it, e.g. `universal:female-young-maxmuscle-minweight`.
    pub fn label(&self) -> String {
        let block = match self.block {
            Block::Universal => "universal",
            Block::Race => "race",
            Block::Height => "height",
            Block::Proportions => "proportions",
            Block::Breast => "breast",
        };
        let names: Vec<&str> = self.key.iter().map(|&i| FACTORS[i]).collect();
        format!("{block}:{}", names.join("-"))
    }

    /// Its coefficient for the given factor weights: `Π_{v ∈ key} w_v`.
    #[inline]
    pub fn coefficient(&self, w: &[f64; 27]) -> f64 {
        self.key.iter().map(|&i| w[i]).product()
    }
}

/// The macro shapes in anny's order (`blendshape_labels[:624]`). `exists(rel)` tells whether a
/// breast file is present (only existing breast files are shapes).
pub fn macro_shapes(exists: impl Fn(&str) -> bool) -> Vec<MacroShape> {
    let f = |i: usize| FACTORS[i];
    let a2f = |a: usize| if a == AGE[0] { "baby" } else { FACTORS[a] };
    let mut out = Vec::new();
    for &g in &GENDER {
        for &a in &AGE {
            for &m in &MUSCLE {
                for &w in &WEIGHT {
                    out.push(MacroShape {
                        block: Block::Universal,
                        key: vec![g, a, m, w],
                        file: format!(
                            "macrodetails/universal-{}-{}-{}-{}.target.gz",
                            f(g),
                            a2f(a),
                            f(m),
                            f(w)
                        ),
                        newborn: a == AGE[0],
                    });
                }
            }
        }
    }
    for &r in &RACE {
        for &g in &GENDER {
            for &a in &AGE {
                out.push(MacroShape {
                    block: Block::Race,
                    key: vec![r, g, a],
                    file: format!("macrodetails/{}-{}-{}.target.gz", f(r), f(g), a2f(a)),
                    newborn: a == AGE[0],
                });
            }
        }
    }
    for &g in &GENDER {
        for &a in &AGE {
            for &m in &MUSCLE {
                for &w in &WEIGHT {
                    for &h in &HEIGHT {
                        out.push(MacroShape {
                            block: Block::Height,
                            key: vec![g, a, m, w, h],
                            file: format!(
                                "macrodetails/height/{}-{}-{}-{}-{}.target.gz",
                                f(g),
                                a2f(a),
                                f(m),
                                f(w),
                                f(h)
                            ),
                            newborn: a == AGE[0],
                        });
                    }
                }
            }
        }
    }
    for &g in &GENDER {
        for &a in &AGE[2..] {
            for &m in &MUSCLE {
                for &w in &WEIGHT {
                    for &p in &PROP {
                        out.push(MacroShape {
                            block: Block::Proportions,
                            key: vec![g, a, m, w, p],
                            file: format!(
                                "macrodetails/proportions/{}-{}-{}-{}-{}.target.gz",
                                f(g),
                                f(a),
                                f(m),
                                f(w),
                                f(p)
                            ),
                            newborn: false,
                        });
                    }
                }
            }
        }
    }
    for &a in &AGE {
        for &m in &MUSCLE {
            for &w in &WEIGHT {
                for &c in &CUP {
                    for &fm in &FIRM {
                        let file = format!(
                            "breast/female-{}-{}-{}-{}-{}.target.gz",
                            f(a),
                            f(m),
                            f(w),
                            f(c),
                            f(fm)
                        );
                        if exists(&file) {
                            out.push(MacroShape {
                                block: Block::Breast,
                                key: vec![GENDER[1], a, m, w, c, fm],
                                file,
                                newborn: false,
                            });
                        }
                    }
                }
            }
        }
    }
    out
}

/// Newborn scale on world (x, y, z): `B_newborn = s ⊙ B_baby + ((s − 1)/3) ⊙ T` (SPEC §3.4).
pub const NEWBORN_SCALE: [f64; 3] = [0.922, 0.922, 0.75];

/// Anny age (−1/3 … 1) from years, with anny's calibration (`morphological_age_mapping`),
/// piecewise-linear with extrapolation.
pub fn years_to_age(years: f64) -> f64 {
    interp_extrapolate(years, &YEARS, &AGES)
}

/// Years from anny age (inverse of [`years_to_age`]).
pub fn age_to_years(age: f64) -> f64 {
    interp_extrapolate(age, &AGES, &YEARS)
}

const YEARS: [f64; 8] = [0.0, 1.0, 4.0, 11.0, 16.0, 18.0, 64.0, 110.0];
const AGES: [f64; 8] = [0.0, 0.05, 0.215, 0.415, 0.67, 0.77, 0.83, 1.0];

/// Piecewise-linear interpolation of `(xs, ys)` at `x`, extrapolating with the end segments
/// (numpy-style `searchsorted` bracket, as anny's `interp`).
pub fn interp_extrapolate(x: f64, xs: &[f64], ys: &[f64]) -> f64 {
    let n = xs.len();
    let ss = xs.iter().position(|&a| a >= x).unwrap_or(n);
    let i = ss.clamp(1, n - 1);
    let t = (x - xs[i - 1]) / (xs[i] - xs[i - 1]);
    (1.0 - t) * ys[i - 1] + t * ys[i]
}

/// Like [`interp_extrapolate`] but clamping `x` to the anchor range.
pub fn interp_clamped(x: f64, xs: &[f64], ys: &[f64]) -> f64 {
    interp_extrapolate(x.clamp(xs[0], xs[xs.len() - 1]), xs, ys)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hat_weights_partition_unity() {
        let a = [-1.0 / 3.0, 0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0];
        for k in 0..=40 {
            let x = -0.5 + k as f64 * 0.04;
            let w = hat_weights(x, &a);
            assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            assert!(w.iter().filter(|&&v| v != 0.0).count() <= 2);
            // reproduces x on the anchors (linear precision)
            let xr: f64 = w.iter().zip(&a).map(|(w, a)| w * a).sum();
            assert!((xr - x.clamp(a[0], a[4])).abs() < 1e-12);
        }
        assert_eq!(hat_weights(0.0, &[0.0, 0.5, 1.0]), vec![1.0, 0.0, 0.0]);
        assert_eq!(hat_weights(0.5, &[0.0, 0.5, 1.0]), vec![0.0, 1.0, 0.0]);
    }

    #[test]
    fn shape_list_matches_anny_counts() {
        let all = macro_shapes(|_| true);
        // without the existence filter breast would have 5·3·3·9 = 405
        assert_eq!(all.len(), 90 + 30 + 180 + 108 + 405);
        // anny's files exist for child/young/old and all but averagecup-averagefirmness
        let real = macro_shapes(|f| {
            !(f.contains("newborn")
                || f.contains("baby")
                || f.contains("averagecup-averagefirmness"))
        });
        assert_eq!(real.len(), 624);
        assert_eq!(
            real[0].label(),
            "universal:male-newborn-minmuscle-minweight"
        );
        assert!(real[0].file.contains("universal-male-baby-minmuscle"));
        assert!(real[0].newborn);
    }

    #[test]
    fn coefficients_sum_to_one_per_block() {
        let shapes = macro_shapes(|f| !f.contains("averagecup-averagefirmness"));
        let p = Phenotype {
            gender: 0.3,
            age: 0.8,
            muscle: 0.7,
            weight: 0.2,
            height: 0.6,
            proportions: 0.1,
            ..Default::default()
        };
        let w = factor_weights(&p);
        for block in [
            Block::Universal,
            Block::Race,
            Block::Height,
            Block::Proportions,
        ] {
            let s: f64 = shapes
                .iter()
                .filter(|s| s.block == block)
                .map(|s| s.coefficient(&w))
                .sum();
            assert!((s - 1.0).abs() < 1e-12, "{block:?} {s}");
        }
    }

    #[test]
    fn age_mapping_round_trips() {
        assert!((years_to_age(18.0) - 0.77).abs() < 1e-12);
        assert!((years_to_age(41.0) - 0.8).abs() < 1e-12);
        for y in [0.5, 3.0, 25.0, 70.0, 95.0] {
            assert!((age_to_years(years_to_age(y)) - y).abs() < 1e-9);
        }
    }
}
