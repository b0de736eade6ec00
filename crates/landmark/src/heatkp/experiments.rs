//! The experiments of paper 002 on labelled bodies: classification error of the four
//! descriptor/classifier pairs with full and merged labels, leave-subject-out (its Table 1),
//! per-landmark sensitivity (Fig. 6) and salient points per scale (Fig. 2).

use super::classify::Examples;
use super::points::Descriptor;
use super::{Classifier, HeatKp, HeatKpSettings, LabelledBody};
use crate::Result;
use std::fmt::Write;

/// The merged label of a side-less class (paper 002 merges close points and regions: 33 → 24
/// labels; ours merge the face, the hand, the foot, the elbow, the knee, the neck and the
/// trunk points).
pub fn merged(class: &str) -> &str {
    match class {
        "nose_tip" | "mouth" | "chin" | "eye" | "ear" => "face",
        "fingertip" | "knuckle" | "wrist" => "hand",
        "toe" | "heel" | "ankle" => "foot",
        "elbow" | "elbow_inner" => "elbow",
        "knee" | "knee_inner" => "knee",
        "neck_front" | "neck_back" => "neck",
        "nipple" | "navel" | "waist" | "iliocristale" | "hip" | "crotch" | "axilla"
        | "acromion" => "trunk",
        other => other,
    }
}

/// One row of the classification table.
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorRow {
    /// Descriptor.
    pub descriptor: Descriptor,
    /// Classifier.
    pub classifier: Classifier,
    /// Error over all held-out points (`none` included), full labels.
    pub error_full: f64,
    /// The same with merged labels (a prediction is right when its merged label is).
    pub error_merged: f64,
    /// Error over held-out points that lie near a landmark, full labels.
    pub error_landmark_points: f64,
    /// Per class: (name, held-out points, sensitivity = share given their own class).
    pub sensitivity: Vec<(String, usize, f64)>,
}

/// What [`cross_validate`] measured.
#[derive(Debug, Clone, PartialEq)]
pub struct Experiments {
    /// Bodies and subjects used.
    pub bodies: usize,
    /// Distinct subjects.
    pub subjects: usize,
    /// Folds.
    pub folds: usize,
    /// Mean maxima per scale (before merging) and mean merged points per body.
    pub per_scale: Vec<(usize, f64)>,
    /// Mean salient points per body after merging.
    pub points_per_body: f64,
    /// Share of points labelled with a landmark.
    pub landmark_share: f64,
    /// The four rows.
    pub rows: Vec<ErrorRow>,
}

/// Leave-subject-out classification of the labelled points of `bodies` (`folds` folds of
/// subjects, deterministic for `seed`), for HKS and DHKS with K-NN and the dissimilarity
/// classifier. The part gate is applied as in `detect`.
///
/// # Errors
/// When a fold's classifier cannot be fitted.
pub fn cross_validate(
    bodies: &[LabelledBody],
    settings: &HeatKpSettings,
    folds: usize,
    seed: u64,
) -> Result<Experiments> {
    let mut subjects: Vec<&str> = bodies.iter().map(|b| b.subject.as_str()).collect();
    subjects.sort_unstable();
    subjects.dedup();
    let folds = folds.clamp(2, subjects.len().max(2));
    let fold = super::subject_folds(bodies, folds);
    let mut rows = Vec::new();
    for descriptor in [Descriptor::Hks, Descriptor::Dhks] {
        for classifier in [Classifier::Knn, Classifier::Dissimilarity] {
            let st = HeatKpSettings {
                descriptor,
                classifier,
                ..settings.clone()
            };
            let (mut wrong, mut wrong_m, mut total) = (0usize, 0usize, 0usize);
            let (mut wrong_l, mut total_l) = (0usize, 0usize);
            let mut per: std::collections::BTreeMap<String, (usize, usize)> = Default::default();
            for f in 0..folds {
                let train: Vec<&LabelledBody> = bodies
                    .iter()
                    .zip(&fold)
                    .filter(|(_, &k)| k != f)
                    .map(|(b, _)| b)
                    .collect();
                let test: Vec<&LabelledBody> = bodies
                    .iter()
                    .zip(&fold)
                    .filter(|(_, &k)| k == f)
                    .map(|(b, _)| b)
                    .collect();
                if train.is_empty() || test.is_empty() {
                    continue;
                }
                let model = HeatKp::fit_on(&train, &st, seed)?;
                for b in test {
                    for (i, truth) in b.labels.iter().enumerate() {
                        let p = model.posteriors(&b.points, i);
                        let c = super::best_class(&p).0;
                        let got = model.classes[c].as_str();
                        // A truth label the training folds never learned counts as `none`.
                        let truth = if model.classes.iter().any(|x| x == truth) {
                            *truth
                        } else {
                            super::NONE
                        };
                        total += 1;
                        let ok = got == truth;
                        wrong += usize::from(!ok);
                        wrong_m += usize::from(merged(got) != merged(truth));
                        if truth != super::NONE {
                            total_l += 1;
                            wrong_l += usize::from(!ok);
                        }
                        let e = per.entry(truth.to_string()).or_default();
                        e.0 += 1;
                        e.1 += usize::from(ok);
                    }
                }
            }
            let rate = |w: usize, t: usize| if t > 0 { w as f64 / t as f64 } else { 0.0 };
            rows.push(ErrorRow {
                descriptor,
                classifier,
                error_full: rate(wrong, total),
                error_merged: rate(wrong_m, total),
                error_landmark_points: rate(wrong_l, total_l),
                sensitivity: per
                    .into_iter()
                    .map(|(k, (n, ok))| (k, n, rate(ok, n)))
                    .collect(),
            });
        }
    }
    let nb = bodies.len().max(1) as f64;
    let mut per_scale: Vec<(usize, f64)> = settings.scales.iter().map(|&s| (s, 0.0)).collect();
    for b in bodies {
        for (s, n) in &b.points.per_scale {
            if let Some(e) = per_scale.iter_mut().find(|e| e.0 == *s) {
                e.1 += *n as f64 / nb;
            }
        }
    }
    let points: usize = bodies.iter().map(|b| b.labels.len()).sum();
    let near: usize = bodies
        .iter()
        .map(|b| b.labels.iter().filter(|l| **l != super::NONE).count())
        .sum();
    Ok(Experiments {
        bodies: bodies.len(),
        subjects: subjects.len(),
        folds,
        per_scale,
        points_per_body: points as f64 / nb,
        landmark_share: if points > 0 {
            near as f64 / points as f64
        } else {
            0.0
        },
        rows,
    })
}

impl Experiments {
    /// The tables as Markdown.
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{} bodies, {} subjects, {}-fold leave-subject-out; {:.1} salient points per body \
             after merging, {:.0}% of them within the label radius of a landmark.\n",
            self.bodies,
            self.subjects,
            self.folds,
            self.points_per_body,
            100.0 * self.landmark_share
        );
        let _ = writeln!(s, "| scale s | maxima per body |\n|---:|---:|");
        for (sc, n) in &self.per_scale {
            let _ = writeln!(s, "| {sc} | {n:.1} |");
        }
        let _ = writeln!(
            s,
            "\n| descriptor | classifier | error, full labels | error, merged labels | error on landmark points |\n|---|---|---:|---:|---:|"
        );
        for r in &self.rows {
            let _ = writeln!(
                s,
                "| {} | {} | {:.3} | {:.3} | {:.3} |",
                r.descriptor.name(),
                match r.classifier {
                    Classifier::Knn => "K-NN",
                    Classifier::Dissimilarity => "dissimilarity + Fisher",
                },
                r.error_full,
                r.error_merged,
                r.error_landmark_points
            );
        }
        let _ = write!(s, "\n| class | points |");
        for r in &self.rows {
            let _ = write!(
                s,
                " {} {} |",
                r.descriptor.name(),
                match r.classifier {
                    Classifier::Knn => "K-NN",
                    Classifier::Dissimilarity => "diss.",
                }
            );
        }
        let _ = write!(s, "\n|---|---:|");
        for _ in &self.rows {
            let _ = write!(s, "---:|");
        }
        s.push('\n');
        if let Some(first) = self.rows.first() {
            for (k, (name, n, _)) in first.sensitivity.iter().enumerate() {
                let _ = write!(s, "| {name} | {n} |");
                for r in &self.rows {
                    let _ = write!(s, " {:.2} |", r.sensitivity.get(k).map_or(0.0, |x| x.2));
                }
                s.push('\n');
            }
        }
        s
    }
}

/// The rows of a set of examples per class (for tests and reports).
pub fn class_counts(e: &Examples, classes: usize) -> Vec<usize> {
    let mut c = vec![0; classes];
    for &l in &e.labels {
        c[l as usize] += 1;
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn merged_labels_group_neighbours() {
        assert_eq!(merged("fingertip"), "hand");
        assert_eq!(merged("heel"), "foot");
        assert_eq!(merged("head_top"), "head_top");
        assert_eq!(merged("none"), "none");
    }
}
