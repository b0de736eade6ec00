//! The alignment study of the `mrf` report: on each body of a dataset, the alignment the
//! network's likelihood picks against the one the ground truth picks.

use super::{flip, nearest_vertex, Mrf, MrfBody};
use crate::{PreparedBody, Result};
use bodymark_data::dataset::Dataset;
use bodymark_mesh::DVec3;

/// One body's alignment choice.
#[derive(Debug, Clone, PartialEq)]
pub struct AlignmentChoice {
    /// The sample's stem.
    pub stem: String,
    /// The sign the network's MAP likelihood picks.
    pub chosen: usize,
    /// The sign that brings the true landmarks' canonical positions closest to the model's
    /// mean positions `p̄` (what a user choosing among the paper's eight would pick).
    pub truth: usize,
    /// The chosen alignment's share of the eight likelihoods.
    pub confidence: f64,
    /// Best minus second-best MAP log score.
    pub margin: f64,
    /// Per alignment, the sum of squared differences of the true landmarks to `p̄`.
    pub truth_cost: Vec<f64>,
    /// Landmarks with truth on this body.
    pub landmarks: usize,
    /// Of those, how many have a candidate (for the truth's alignment) within 3% of the
    /// diameter of the true position: what inference can reach at all.
    pub covered: usize,
}

impl AlignmentChoice {
    /// Whether the choice agrees with the truth's on the first principal axis (head–feet):
    /// the part of the choice the frame cannot repair (left and right are decided after it).
    pub fn axis_agrees(&self) -> bool {
        (self.chosen & 1) == (self.truth & 1)
    }
}

/// The alignment choice on every sample of `ds` with ground truth (samples that fail are
/// skipped with a log line).
///
/// # Errors
/// None at present beyond what a sample's failure logs; the `Result` leaves room for them.
pub fn alignment_choices(model: &Mrf, ds: &Dataset) -> Result<Vec<AlignmentChoice>> {
    use rayon::prelude::*;
    let out = ds
        .samples
        .par_iter()
        .filter_map(|s| {
            let run = || -> Result<AlignmentChoice> {
                let mesh = s.load_mesh()?;
                let truth = s.load_truth()?;
                let body = PreparedBody::new(&mesh, model.settings.prepare_options())?;
                let mb = MrfBody::new(&body, &model.settings)?;
                let inf = model.infer(&body, &mb)?;
                let pts: Vec<(usize, DVec3)> = model
                    .names
                    .iter()
                    .enumerate()
                    .filter_map(|(i, n)| {
                        let r = truth.get(n)?;
                        let v = nearest_vertex(body.mesh(), DVec3::from_array(r.position));
                        Some((i, mb.canon[v as usize]))
                    })
                    .collect();
                let truth_cost: Vec<f64> = (0..8)
                    .map(|sg| {
                        pts.iter()
                            .map(|(i, p)| {
                                (flip(*p, sg) - DVec3::from_array(model.mean_position[*i]))
                                    .length_squared()
                            })
                            .sum()
                    })
                    .collect();
                let best = (0..8)
                    .min_by(|&a, &b| truth_cost[a].total_cmp(&truth_cost[b]))
                    .unwrap_or(0);
                let cands = model.candidates(&mb, best);
                let wm = body.mesh();
                let covered = model
                    .names
                    .iter()
                    .enumerate()
                    .filter(|(i, n)| {
                        truth.get(n).is_some_and(|r| {
                            let x = DVec3::from_array(r.position);
                            cands[*i].iter().any(|&v| {
                                (wm.positions[v as usize] - x).length() < 0.03 * mb.diameter
                            })
                        })
                    })
                    .count();
                let mut scores: Vec<f64> = inf.alignments.iter().map(|a| a.score).collect();
                scores.sort_by(|a, b| b.total_cmp(a));
                Ok(AlignmentChoice {
                    stem: s.stem.clone(),
                    chosen: inf.chosen,
                    truth: best,
                    confidence: inf.alignment_confidence,
                    margin: scores[0] - scores.get(1).copied().unwrap_or(f64::NEG_INFINITY),
                    truth_cost,
                    landmarks: pts.len(),
                    covered,
                })
            };
            match run() {
                Ok(c) => Some(c),
                Err(e) => {
                    log::warn!("mrf: skipping {}: {e}", s.stem);
                    None
                }
            }
        })
        .collect();
    Ok(out)
}
