//! Per-landmark and overall statistics of one model over a set of scored samples.

use crate::metrics::SampleScore;
use crate::stats::{pck, pck_thresholds, PckCurve, Summary};
use bodymark_data::catalog;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The statistics of one landmark (or of all landmarks pooled) for one model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LandmarkStats {
    /// Catalog name, or `all` for the pooled row.
    pub name: String,
    /// Ground-truth instances (samples with this landmark in their ground truth).
    pub truths: usize,
    /// Instances the prediction left out.
    pub misses: usize,
    /// Instances predicted on a part of the mesh not connected to the truth.
    pub unreachable: usize,
    /// Left/right swaps.
    pub swaps: usize,
    /// Instances where a swap could be checked (mirror landmark in the ground truth).
    pub swap_checks: usize,
    /// Geodesic error / geodesic diameter, over placed instances.
    pub geodesic_norm: Option<Summary>,
    /// Geodesic error in mm, over placed instances with known units.
    pub geodesic_mm: Option<Summary>,
    /// Euclidean error / geodesic diameter.
    pub euclidean_norm: Option<Summary>,
    /// Euclidean error in mm, over placed instances with known units.
    pub euclidean_mm: Option<Summary>,
    /// PCK at ε = 0.01 (misses count as wrong).
    pub pck_001: f64,
    /// PCK at ε = 0.05.
    pub pck_005: f64,
}

/// Time of one prediction stage over the scored samples.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageStats {
    /// Stage name (`train` is the training time per fold).
    pub stage: String,
    /// Runs timed.
    pub count: usize,
    /// Mean seconds per run.
    pub mean_s: f64,
    /// Total seconds.
    pub total_s: f64,
}

/// The paper-style "Average" row: the mean over landmarks of the per-landmark values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct AverageRow {
    /// Mean over landmarks of the mean normalised geodesic error.
    pub geodesic_norm: Option<f64>,
    /// Mean over landmarks of the mean geodesic error in mm.
    pub geodesic_mm: Option<f64>,
    /// Mean over landmarks of the mean normalised Euclidean error.
    pub euclidean_norm: Option<f64>,
    /// Mean over landmarks of the mean Euclidean error in mm.
    pub euclidean_mm: Option<f64>,
    /// Mean over landmarks of PCK@0.01.
    pub pck_001: f64,
    /// Mean over landmarks of PCK@0.05.
    pub pck_005: f64,
}

/// Everything a report says about one model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelSummary {
    /// Column label (method name, or a user label).
    pub label: String,
    /// Method name, when known.
    #[serde(default)]
    pub method: Option<String>,
    /// Where the predictions or the model came from.
    #[serde(default)]
    pub source: Option<String>,
    /// The dataset the model was scored on (set by `compare` when reports differ).
    #[serde(default)]
    pub dataset: Option<String>,
    /// Samples scored.
    pub samples: usize,
    /// Per landmark, in catalog order.
    pub landmarks: Vec<LandmarkStats>,
    /// All landmark instances pooled.
    pub overall: LandmarkStats,
    /// Mean over landmarks of the per-landmark values (the papers' "Average" row).
    pub average: AverageRow,
    /// PCK curve over ε ∈ [0, 0.1].
    pub pck: PckCurve,
    /// Time per stage.
    pub timings: Vec<StageStats>,
    /// Samples that could not be predicted or scored, with the reason.
    #[serde(default)]
    pub failed: Vec<(String, String)>,
    /// Per-sample scores (errors only: no positions).
    #[serde(default)]
    pub per_sample: Vec<SampleScore>,
}

#[derive(Default)]
struct Acc {
    truths: usize,
    misses: usize,
    unreachable: usize,
    swaps: usize,
    swap_checks: usize,
    g_norm: Vec<f64>,
    g_mm: Vec<f64>,
    e_norm: Vec<f64>,
    e_mm: Vec<f64>,
}

impl Acc {
    fn stats(&self, name: &str) -> LandmarkStats {
        LandmarkStats {
            name: name.to_string(),
            truths: self.truths,
            misses: self.misses,
            unreachable: self.unreachable,
            swaps: self.swaps,
            swap_checks: self.swap_checks,
            geodesic_norm: Summary::of(&self.g_norm),
            geodesic_mm: Summary::of(&self.g_mm),
            euclidean_norm: Summary::of(&self.e_norm),
            euclidean_mm: Summary::of(&self.e_mm),
            pck_001: pck(&self.g_norm, self.misses, 0.01),
            pck_005: pck(&self.g_norm, self.misses, 0.05),
        }
    }
}

impl ModelSummary {
    /// Summarise the scores of one model. `extra_timings` are added to the per-sample
    /// prediction timings (e.g. `("train", seconds)` per fold).
    pub fn new(
        label: &str,
        method: Option<&str>,
        source: Option<&str>,
        samples: Vec<SampleScore>,
        extra_timings: &[(String, f64)],
        failed: Vec<(String, String)>,
    ) -> ModelSummary {
        let mut per: BTreeMap<usize, (String, Acc)> = BTreeMap::new();
        let mut all = Acc::default();
        for s in &samples {
            let mm = s.mm_per_unit();
            for l in &s.landmarks {
                let idx = catalog::landmark_index(&l.name).unwrap_or(usize::MAX);
                let (_, acc) = per
                    .entry(idx)
                    .or_insert_with(|| (l.name.clone(), Acc::default()));
                for a in [&mut *acc, &mut all] {
                    a.truths += 1;
                    match &l.error {
                        None => a.misses += 1,
                        Some(e) => {
                            a.unreachable += usize::from(e.unreachable);
                            if let Some(sw) = e.swapped {
                                a.swap_checks += 1;
                                a.swaps += usize::from(sw);
                            }
                            a.g_norm.push(e.geodesic_norm);
                            a.e_norm.push(e.euclidean / s.diameter);
                            if let Some(k) = mm {
                                a.g_mm.push(e.geodesic * k);
                                a.e_mm.push(e.euclidean * k);
                            }
                        }
                    }
                }
            }
        }
        let landmarks: Vec<LandmarkStats> =
            per.values().map(|(name, acc)| acc.stats(name)).collect();
        let mean_of = |f: &dyn Fn(&LandmarkStats) -> Option<f64>| -> Option<f64> {
            let v: Vec<f64> = landmarks.iter().filter_map(f).collect();
            (!v.is_empty() && v.len() == landmarks.len())
                .then(|| v.iter().sum::<f64>() / v.len() as f64)
        };
        let average = AverageRow {
            geodesic_norm: mean_of(&|l| l.geodesic_norm.map(|s| s.mean)),
            geodesic_mm: mean_of(&|l| l.geodesic_mm.map(|s| s.mean)),
            euclidean_norm: mean_of(&|l| l.euclidean_norm.map(|s| s.mean)),
            euclidean_mm: mean_of(&|l| l.euclidean_mm.map(|s| s.mean)),
            pck_001: mean_of(&|l| Some(l.pck_001)).unwrap_or(0.0),
            pck_005: mean_of(&|l| Some(l.pck_005)).unwrap_or(0.0),
        };
        let pck = PckCurve::new(&all.g_norm, all.misses, &pck_thresholds());
        // Timings: per stage over samples, in first-seen order.
        let mut order: Vec<String> = Vec::new();
        let mut times: BTreeMap<String, Vec<f64>> = BTreeMap::new();
        for (stage, secs) in samples
            .iter()
            .flat_map(|s| s.timings.iter().cloned())
            .chain(extra_timings.iter().cloned())
        {
            if !times.contains_key(&stage) {
                order.push(stage.clone());
            }
            times.entry(stage).or_default().push(secs);
        }
        let timings = order
            .into_iter()
            .map(|stage| {
                let v = &times[&stage];
                let total: f64 = v.iter().sum();
                StageStats {
                    count: v.len(),
                    mean_s: total / v.len() as f64,
                    total_s: total,
                    stage,
                }
            })
            .collect();
        ModelSummary {
            label: label.to_string(),
            method: method.map(str::to_string),
            source: source.map(str::to_string),
            dataset: None,
            samples: samples.len(),
            overall: all.stats("all"),
            landmarks,
            average,
            pck,
            timings,
            failed,
            per_sample: samples,
        }
    }

    /// The statistics of landmark `name`, if it was scored.
    pub fn landmark(&self, name: &str) -> Option<&LandmarkStats> {
        self.landmarks.iter().find(|l| l.name == name)
    }

    /// `true` when every scored sample had known units (so mm columns are complete).
    pub fn has_mm(&self) -> bool {
        self.overall
            .geodesic_mm
            .is_some_and(|s| s.n == self.overall.geodesic_norm.map(|g| g.n).unwrap_or(0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::{LandmarkError, LandmarkScore};
    use bodymark_mesh::Units;

    fn err(g: f64, swapped: Option<bool>) -> Option<LandmarkError> {
        Some(LandmarkError {
            geodesic: g,
            geodesic_norm: g / 2.0,
            euclidean: g * 0.9,
            unreachable: false,
            swapped,
            off_surface: 0.0,
        })
    }

    #[test]
    fn pooled_and_per_landmark_statistics() {
        let sample = |stem: &str, a: f64, b: Option<LandmarkError>| SampleScore {
            stem: stem.into(),
            units: Units::Metres,
            diameter: 2.0,
            landmarks: vec![
                LandmarkScore {
                    name: "knee_l".into(),
                    error: err(a, Some(a > 0.5)),
                },
                LandmarkScore {
                    name: "head_top".into(),
                    error: b,
                },
            ],
            timings: vec![("predict".into(), 0.5)],
            warnings: vec![],
        };
        let s = ModelSummary::new(
            "m",
            Some("template-nn"),
            None,
            vec![sample("a", 0.01, err(0.0, None)), sample("b", 0.9, None)],
            &[("train".into(), 3.0)],
            vec![],
        );
        // Catalog order: head_top before knee_l.
        assert_eq!(s.landmarks[0].name, "head_top");
        let head = s.landmark("head_top").unwrap();
        assert_eq!((head.truths, head.misses), (2, 1));
        assert_eq!(head.pck_001, 0.5);
        let knee = s.landmark("knee_l").unwrap();
        assert_eq!((knee.swaps, knee.swap_checks), (1, 2));
        let g = knee.geodesic_mm.unwrap();
        assert!((g.mean - 455.0).abs() < 1e-9);
        assert!((knee.geodesic_norm.unwrap().max - 0.45).abs() < 1e-12);
        assert_eq!(s.overall.truths, 4);
        assert_eq!(s.overall.misses, 1);
        // PCK@0.01 pooled: errors 0.005, 0.45, 0.0 and one miss: 2 of 4.
        assert_eq!(s.overall.pck_001, 0.5);
        assert_eq!(s.pck.pck[0], 0.25);
        let avg = s.average.geodesic_norm.unwrap();
        let expect = (0.0 + (0.005 + 0.45) / 2.0) / 2.0;
        assert!((avg - expect).abs() < 1e-12);
        assert!(s.has_mm());
        let t: Vec<_> = s
            .timings
            .iter()
            .map(|t| (t.stage.as_str(), t.count))
            .collect();
        assert_eq!(t, vec![("predict", 2), ("train", 1)]);
    }
}
