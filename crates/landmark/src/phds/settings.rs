//! Settings of the `phds` method and their `--set key=value` parsing.

use super::features::{Block, FeatureSettings};
use super::label_field::LabelOptions;
use super::part_heat_diffusion::HeatWeight;
use crate::boost::{AdaBoostOptions, Loss, Sampling, TreeOptions};
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Everything that defines a `phds` model besides its training data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PhdsSettings {
    /// Working-mesh vertex count (paper: 2048). Key `vertices`.
    pub working_vertices: usize,
    /// The descriptors. Keys `descriptors` (comma list) or `without` (blocks to drop),
    /// `phds_weight` (`text` | `printed`), `phds_c`, `eigenpairs`, `normals` (`body` |
    /// `world`).
    pub features: FeatureSettings,
    /// The regression targets. Keys `tau`, `k`, `labels` (`gaussian` | `0-1`).
    pub labels: LabelOptions,
    /// AdaBoost.R2. Keys `estimators`, `depth`, `min_leaf`, `max_features`, `loss`,
    /// `sampling`, `learning_rate`, `bins`.
    pub boost: AdaBoostOptions,
    /// Label-0 vertices drawn per training body and landmark (all labelled vertices are kept).
    /// Key `negatives`.
    pub negatives_per_sample: usize,
    /// A segment is a candidate for a landmark when it holds at least this share of the
    /// landmark's label mass over the training bodies. Key `candidate_share`.
    pub candidate_share: f64,
    /// Train with the ground-truth segments (`truth`) or the segmenter's (`predicted`). Key
    /// `train_parts`.
    pub train_parts: PartSource,
}

/// Where the 14 segments come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PartSource {
    /// The dataset's `.parts.json` (paper 000 trains on ground-truth segments).
    Truth,
    /// The segmenter's prediction, as at test time.
    Predicted,
}

impl Default for PhdsSettings {
    fn default() -> Self {
        PhdsSettings {
            working_vertices: 2048,
            features: FeatureSettings::default(),
            labels: LabelOptions::default(),
            boost: AdaBoostOptions {
                n_estimators: 40,
                learning_rate: 1.0,
                loss: Loss::Linear,
                sampling: Sampling::Weighted,
                tree: TreeOptions {
                    max_depth: 8,
                    min_samples_leaf: 5,
                    max_features: 0.5,
                    min_relative_gain: 1e-6,
                },
                max_bins: 64,
                seed: 0,
            },
            negatives_per_sample: 150,
            candidate_share: 0.01,
            train_parts: PartSource::Truth,
        }
    }
}

fn as_f64(key: &str, v: &serde_json::Value) -> Result<f64> {
    v.as_f64()
        .or_else(|| v.as_str().and_then(|s| s.parse().ok()))
        .ok_or_else(|| Error::Training(format!("--set {key}: expected a number, got {v}")))
}

fn as_usize(key: &str, v: &serde_json::Value) -> Result<usize> {
    let x = as_f64(key, v)?;
    if x >= 0.0 && x.fract() == 0.0 {
        Ok(x as usize)
    } else {
        Err(Error::Training(format!(
            "--set {key}: expected a non-negative integer, got {v}"
        )))
    }
}

fn as_str(_key: &str, v: &serde_json::Value) -> Result<String> {
    Ok(match v {
        serde_json::Value::String(s) => s.clone(),
        other => other.to_string(),
    })
}

impl PhdsSettings {
    /// The default settings with `--set` overrides applied.
    ///
    /// # Errors
    /// [`Error::Training`] naming an unknown key or a bad value.
    pub fn from_overrides(map: &BTreeMap<String, serde_json::Value>) -> Result<PhdsSettings> {
        let mut s = PhdsSettings::default();
        for (key, v) in map {
            match key.as_str() {
                "vertices" => s.working_vertices = as_usize(key, v)?.max(100),
                "tau" => s.labels.tau = as_f64(key, v)?,
                "k" => s.labels.k = as_f64(key, v)?,
                "labels" => {
                    s.labels.zero_one = match as_str(key, v)?.as_str() {
                        "gaussian" => false,
                        "0-1" | "01" | "zero-one" => true,
                        other => {
                            return Err(Error::Training(format!(
                                "--set labels: '{other}'; use gaussian or 0-1"
                            )))
                        }
                    }
                }
                "estimators" => s.boost.n_estimators = as_usize(key, v)?.max(1),
                "depth" => s.boost.tree.max_depth = as_usize(key, v)?.max(1),
                "min_leaf" => s.boost.tree.min_samples_leaf = as_usize(key, v)?.max(1),
                "max_features" => s.boost.tree.max_features = as_f64(key, v)?.clamp(0.01, 1.0),
                "learning_rate" => s.boost.learning_rate = as_f64(key, v)?,
                "bins" => s.boost.max_bins = as_usize(key, v)?.clamp(2, 256),
                "loss" => s.boost.loss = Loss::parse(&as_str(key, v)?)?,
                "sampling" => {
                    s.boost.sampling = match as_str(key, v)?.as_str() {
                        "resample" => Sampling::Resample,
                        "weighted" => Sampling::Weighted,
                        other => {
                            return Err(Error::Training(format!(
                                "--set sampling: '{other}'; use resample or weighted"
                            )))
                        }
                    }
                }
                "negatives" => s.negatives_per_sample = as_usize(key, v)?,
                "candidate_share" => s.candidate_share = as_f64(key, v)?,
                "descriptors" => {
                    s.features.blocks = as_str(key, v)?
                        .split(',')
                        .map(str::trim)
                        .filter(|t| !t.is_empty())
                        .map(Block::parse)
                        .collect::<Result<_>>()?;
                }
                "without" => {
                    let drop: Vec<Block> = as_str(key, v)?
                        .split(',')
                        .map(str::trim)
                        .filter(|t| !t.is_empty())
                        .map(Block::parse)
                        .collect::<Result<_>>()?;
                    s.features.blocks.retain(|b| !drop.contains(b));
                }
                "phds_weight" => {
                    s.features.phds.weight = match as_str(key, v)?.as_str() {
                        "text" => HeatWeight::Text,
                        "printed" => HeatWeight::Printed,
                        other => {
                            return Err(Error::Training(format!(
                                "--set phds_weight: '{other}'; use text or printed"
                            )))
                        }
                    }
                }
                "phds_c" => s.features.phds.c = as_f64(key, v)?,
                "eigenpairs" => s.features.eigenpairs = as_usize(key, v)?.max(3),
                "normals" => {
                    s.features.world_normals = match as_str(key, v)?.as_str() {
                        "body" => false,
                        "world" => true,
                        other => {
                            return Err(Error::Training(format!(
                                "--set normals: '{other}'; use body or world"
                            )))
                        }
                    }
                }
                "train_parts" => {
                    s.train_parts = match as_str(key, v)?.as_str() {
                        "truth" => PartSource::Truth,
                        "predicted" => PartSource::Predicted,
                        other => {
                            return Err(Error::Training(format!(
                                "--set train_parts: '{other}'; use truth or predicted"
                            )))
                        }
                    }
                }
                other => {
                    return Err(Error::Training(format!(
                        "unknown phds setting '{other}'; known: vertices, tau, k, labels, \
                         estimators, depth, min_leaf, max_features, learning_rate, bins, loss, \
                         sampling, negatives, candidate_share, descriptors, without, \
                         phds_weight, phds_c, eigenpairs, normals, train_parts"
                    )))
                }
            }
        }
        if s.features.blocks.is_empty() {
            return Err(Error::Training(
                "no descriptors left: keep at least one".into(),
            ));
        }
        if !(s.labels.tau > 0.0 && s.labels.k > 0.0) {
            return Err(Error::Training("tau and k must be positive".into()));
        }
        Ok(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_parse_and_unknown_keys_are_named() {
        let mut m = BTreeMap::new();
        m.insert("tau".to_string(), serde_json::json!("0.1"));
        m.insert("labels".to_string(), serde_json::json!("0-1"));
        m.insert("descriptors".to_string(), serde_json::json!("phds,normal"));
        m.insert("without".to_string(), serde_json::json!("normal"));
        m.insert("estimators".to_string(), serde_json::json!(7));
        let s = PhdsSettings::from_overrides(&m).unwrap();
        assert_eq!(s.labels.tau, 0.1);
        assert!(s.labels.zero_one);
        assert_eq!(s.features.blocks, vec![Block::Phds]);
        assert_eq!(s.boost.n_estimators, 7);
        m.insert("taux".to_string(), serde_json::json!(1));
        let e = PhdsSettings::from_overrides(&m).unwrap_err().to_string();
        assert!(e.contains("'taux'"), "{e}");
    }
}
