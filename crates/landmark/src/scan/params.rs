//! The tunable parameters of the scan landmarker and their numeric search (paper 004 §4.3:
//! "numeric search is used to optimize the parameters").

use serde::{Deserialize, Serialize};

/// Offsets of each landmark from its slice feature, as fractions of stature unless noted.
/// `Default` gives the rule-based values (every offset zero, anatomical fractions).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ScanParams {
    /// Forward shift of the vertical ray through the head's top slice that finds the vertex.
    pub head_df: f64,
    /// Slice of `neck_front` above the narrowest neck slice.
    pub neck_front_dh: f64,
    /// Slice of `neck_back` above the narrowest neck slice.
    pub neck_back_dh: f64,
    /// Shift towards the front of the vertical ray that finds the crotch.
    pub crotch_df: f64,
    /// Slice of the shoulder's lateral extreme above the axilla.
    pub acromion_dh: f64,
    /// Inward step from that extreme to the downward ray that finds the acromion.
    pub acromion_dl: f64,
    /// Forward shift of that ray.
    pub acromion_df: f64,
    /// Offset up of `axilla` from the branching point of arm and torso.
    pub axilla_dh: f64,
    /// Offset forward of `axilla` from the branching point.
    pub axilla_df: f64,
    /// Slice of `waist` above the narrowest torso slice.
    pub waist_dh: f64,
    /// Waist level of the rule, as a fraction of the way from the crotch to the axillae.
    pub waist_fraction: f64,
    /// Weight of that rule against the narrowest torso slice (0: the slice alone).
    pub waist_blend: f64,
    /// Hip level of the rule, as a fraction of the way from the crotch to the axillae.
    pub hip_fraction: f64,
    /// Weight of that rule against the widest hip slice (0: the slice alone).
    pub hip_blend: f64,
    /// Forward shift of the coronal line whose lateral crossings are `waist_l/r`.
    pub waist_df: f64,
    /// Slice of `hip` above the widest hip slice.
    pub hip_dh: f64,
    /// Forward shift of the coronal line whose lateral crossings are `hip_l/r`.
    pub hip_df: f64,
    /// Knee slice as a fraction of the crotch height.
    pub knee_fraction: f64,
    /// Lateral component (per unit of front) of the direction whose extreme is the knee cap.
    pub knee_lateral: f64,
    /// Ankle slice as a fraction of the crotch height.
    pub ankle_fraction: f64,
    /// Front component (per unit of lateral) of the direction whose extreme is the malleolus.
    pub ankle_front: f64,
    /// Highest level (fraction of stature) of foot vertices that can be the heel.
    pub heel_hmax: f64,
    /// Highest level of foot vertices that can be the toe.
    pub toe_hmax: f64,
    /// Medial component (per unit of front) of the direction whose extreme is the big toe.
    pub toe_medial: f64,
    /// Navel slice as a fraction of the way from the crotch to the axillae.
    pub navel_fraction: f64,
    /// Depth of the navel pit behind the front of its slice.
    pub navel_depth: f64,
}

impl Default for ScanParams {
    fn default() -> Self {
        ScanParams {
            head_df: 0.0,
            neck_front_dh: -0.03,
            neck_back_dh: 0.0,
            crotch_df: 0.0,
            acromion_dh: 0.04,
            acromion_dl: 0.02,
            acromion_df: 0.0,
            axilla_dh: 0.0,
            axilla_df: 0.0,
            waist_dh: 0.0,
            waist_df: 0.0,
            waist_fraction: 0.55,
            waist_blend: 0.0,
            hip_fraction: 0.05,
            hip_blend: 0.0,
            hip_df: 0.0,
            hip_dh: 0.0,
            knee_fraction: 0.6,
            knee_lateral: 0.0,
            ankle_fraction: 0.09,
            ankle_front: 0.0,
            heel_hmax: 0.05,
            toe_hmax: 0.05,
            toe_medial: 0.0,
            navel_fraction: 0.35,
            navel_depth: 0.0,
        }
    }
}

/// One searched parameter: name, the landmarks whose error it changes, and its range.
pub struct Tunable {
    /// Field name (as in the JSON).
    pub name: &'static str,
    /// The landmarks it moves.
    pub landmarks: &'static [&'static str],
    /// Lowest value searched.
    pub lo: f64,
    /// Highest value searched.
    pub hi: f64,
}

/// Every searched parameter (§4.3), grouped by the landmarks it moves.
pub const TUNABLES: &[Tunable] = &[
    Tunable {
        name: "head_df",
        landmarks: &["head_top"],
        lo: -0.04,
        hi: 0.04,
    },
    Tunable {
        name: "neck_front_dh",
        landmarks: &["neck_front"],
        lo: -0.08,
        hi: 0.02,
    },
    Tunable {
        name: "neck_back_dh",
        landmarks: &["neck_back"],
        lo: -0.06,
        hi: 0.04,
    },
    Tunable {
        name: "crotch_df",
        landmarks: &["crotch"],
        lo: -0.03,
        hi: 0.03,
    },
    Tunable {
        name: "acromion_dh",
        landmarks: &["acromion_l", "acromion_r"],
        lo: 0.0,
        hi: 0.1,
    },
    Tunable {
        name: "acromion_dl",
        landmarks: &["acromion_l", "acromion_r"],
        lo: -0.01,
        hi: 0.06,
    },
    Tunable {
        name: "acromion_df",
        landmarks: &["acromion_l", "acromion_r"],
        lo: -0.04,
        hi: 0.04,
    },
    Tunable {
        name: "axilla_dh",
        landmarks: &["axilla_l", "axilla_r"],
        lo: -0.03,
        hi: 0.03,
    },
    Tunable {
        name: "axilla_df",
        landmarks: &["axilla_l", "axilla_r"],
        lo: -0.03,
        hi: 0.03,
    },
    Tunable {
        name: "waist_dh",
        landmarks: &["waist_l", "waist_r"],
        lo: -0.06,
        hi: 0.06,
    },
    Tunable {
        name: "waist_fraction",
        landmarks: &["waist_l", "waist_r"],
        lo: 0.3,
        hi: 0.8,
    },
    Tunable {
        name: "waist_blend",
        landmarks: &["waist_l", "waist_r"],
        lo: 0.0,
        hi: 1.0,
    },
    Tunable {
        name: "hip_fraction",
        landmarks: &["hip_l", "hip_r"],
        lo: -0.1,
        hi: 0.4,
    },
    Tunable {
        name: "hip_blend",
        landmarks: &["hip_l", "hip_r"],
        lo: 0.0,
        hi: 1.0,
    },
    Tunable {
        name: "waist_df",
        landmarks: &["waist_l", "waist_r"],
        lo: -0.04,
        hi: 0.04,
    },
    Tunable {
        name: "hip_dh",
        landmarks: &["hip_l", "hip_r"],
        lo: -0.06,
        hi: 0.12,
    },
    Tunable {
        name: "hip_df",
        landmarks: &["hip_l", "hip_r"],
        lo: -0.05,
        hi: 0.05,
    },
    Tunable {
        name: "knee_fraction",
        landmarks: &["knee_l", "knee_r"],
        lo: 0.4,
        hi: 0.75,
    },
    Tunable {
        name: "knee_lateral",
        landmarks: &["knee_l", "knee_r"],
        lo: -0.6,
        hi: 0.6,
    },
    Tunable {
        name: "ankle_fraction",
        landmarks: &["ankle_l", "ankle_r"],
        lo: 0.03,
        hi: 0.2,
    },
    Tunable {
        name: "ankle_front",
        landmarks: &["ankle_l", "ankle_r"],
        lo: -0.8,
        hi: 0.8,
    },
    Tunable {
        name: "heel_hmax",
        landmarks: &["heel_l", "heel_r"],
        lo: 0.01,
        hi: 0.08,
    },
    Tunable {
        name: "toe_hmax",
        landmarks: &["toe_l", "toe_r"],
        lo: 0.01,
        hi: 0.08,
    },
    Tunable {
        name: "toe_medial",
        landmarks: &["toe_l", "toe_r"],
        lo: -0.5,
        hi: 0.8,
    },
    Tunable {
        name: "navel_fraction",
        landmarks: &["navel"],
        lo: 0.15,
        hi: 0.55,
    },
    Tunable {
        name: "navel_depth",
        landmarks: &["navel"],
        lo: 0.0,
        hi: 0.05,
    },
];

impl ScanParams {
    /// The value of a tunable by name.
    pub fn get(&self, name: &str) -> Option<f64> {
        let v = serde_json::to_value(self).ok()?;
        v.get(name)?.as_f64()
    }

    /// Set a tunable by name; `false` when there is none of that name.
    pub fn set(&mut self, name: &str, value: f64) -> bool {
        let Ok(mut v) = serde_json::to_value(&*self) else {
            return false;
        };
        match v.get_mut(name) {
            Some(x) => *x = serde_json::json!(value),
            None => return false,
        }
        match serde_json::from_value(v) {
            Ok(p) => {
                *self = p;
                true
            }
            Err(_) => false,
        }
    }
}

/// Coordinate search (§4.3): for each tunable in turn, the best of `grid` evenly spaced values
/// over its range, then `rounds` refinements on a grid a quarter as wide around the best.
/// `error(params, landmarks)` is the mean error of those landmarks; lower is better. Ties keep
/// the earlier value, so the search is deterministic.
pub fn coordinate_search(
    start: &ScanParams,
    grid: usize,
    rounds: usize,
    error: impl Fn(&ScanParams, &[&str]) -> f64,
) -> ScanParams {
    let mut p = start.clone();
    let grid = grid.max(2);
    for t in TUNABLES {
        let (mut lo, mut hi) = (t.lo, t.hi);
        let mut best = (error(&p, t.landmarks), p.get(t.name).unwrap_or(0.0));
        for _ in 0..=rounds {
            for k in 0..grid {
                let v = lo + (hi - lo) * k as f64 / (grid - 1) as f64;
                let mut q = p.clone();
                q.set(t.name, v);
                let e = error(&q, t.landmarks);
                if e < best.0 {
                    best = (e, v);
                }
            }
            let w = (hi - lo) / 4.0;
            lo = (best.1 - w / 2.0).max(t.lo);
            hi = (best.1 + w / 2.0).min(t.hi);
        }
        p.set(t.name, best.1);
    }
    p
}
