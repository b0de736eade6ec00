//! Scoring directories of prediction files against a ground-truth dataset
//! (`bodymark eval --truth DIR --pred DIR…`).

use crate::metrics::{SampleScore, ScoreOptions, TruthMesh};
use crate::report::DatasetInfo;
use crate::summary::ModelSummary;
use crate::{Error, Result};
use bodymark_data::dataset::Dataset;
use bodymark_data::format::LandmarkFile;
use rayon::prelude::*;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// One model's predictions: a directory of `STEM.landmarks.json` files.
#[derive(Debug, Clone, PartialEq)]
pub struct PredictionDir {
    /// Column label; `None` takes the `method` recorded in the files, else the directory name.
    pub label: Option<String>,
    /// The directory.
    pub dir: PathBuf,
}

/// What to score.
#[derive(Debug, Clone)]
pub struct EvalOptions {
    /// Landmarks to score (catalog names); ground-truth landmarks outside the set are ignored.
    pub landmarks: Vec<&'static str>,
    /// Scoring settings.
    pub score: ScoreOptions,
}

/// The result of scoring one or several prediction directories.
#[derive(Debug, Clone)]
pub struct Evaluation {
    /// One summary per prediction directory, in the order given.
    pub models: Vec<ModelSummary>,
    /// The dataset, for the report.
    pub dataset: DatasetInfo,
    /// How geodesic distances were computed.
    pub geodesic: String,
    /// Warnings that concern the whole evaluation.
    pub warnings: Vec<String>,
}

/// Describe a dataset (or the part of it that was scored) for a report.
pub fn dataset_info(ds: &Dataset, root: &Path, samples: &[usize]) -> DatasetInfo {
    let subjects: BTreeSet<&str> = samples
        .iter()
        .map(|&i| ds.samples[i].subject.as_str())
        .collect();
    DatasetInfo {
        name: ds.name(),
        root: root.display().to_string(),
        samples: samples.len(),
        subjects: subjects.len(),
        units: Vec::new(),
    }
}

fn pred_path(dir: &Path, stem: &str) -> PathBuf {
    dir.join(format!("{stem}.landmarks.json"))
}

/// Score every prediction directory against the ground truth of `truth` (all its samples,
/// or those listed in `samples`). A missing prediction file makes every landmark of that
/// sample a miss (with a warning); a malformed one is an error, listed with all the others
/// before any scoring starts. `progress` is called once per scored sample.
///
/// # Errors
/// [`Error::Invalid`] listing every dataset or prediction problem; [`Error::Invalid`] when
/// there is nothing to score.
pub fn evaluate_directories(
    truth: &Dataset,
    samples: Option<&[usize]>,
    preds: &[PredictionDir],
    options: &EvalOptions,
    progress: &(dyn Fn() + Sync),
) -> Result<Evaluation> {
    if preds.is_empty() {
        return Err(Error::Invalid(
            "no prediction directory given: pass --pred DIR (one or more)".into(),
        ));
    }
    let indices: Vec<usize> = match samples {
        Some(s) => s.to_vec(),
        None => (0..truth.len()).collect(),
    };
    if indices.is_empty() {
        return Err(Error::Invalid(format!(
            "{}: no samples to score (check --split)",
            truth.root.display()
        )));
    }
    let sub = truth.subset(&indices);
    sub.validate(true)?;
    // Every prediction file must parse before we spend time scoring.
    let mut problems = Vec::new();
    let mut warnings = Vec::new();
    let mut labels = Vec::new();
    let mut methods: Vec<Option<String>> = Vec::new();
    for p in preds {
        if !p.dir.is_dir() {
            problems.push(format!(
                "{}: prediction directory does not exist",
                p.dir.display()
            ));
            labels.push(String::new());
            methods.push(None);
            continue;
        }
        let mut method: Option<String> = None;
        let mut missing = 0;
        for s in &sub.samples {
            let f = pred_path(&p.dir, &s.stem);
            if !f.exists() {
                missing += 1;
                continue;
            }
            match bodymark_data::format::read_json::<LandmarkFile>(&f) {
                Err(e) => problems.push(e.to_string()),
                Ok(lf) => {
                    for m in lf.problems() {
                        problems.push(format!("{}: {m}", f.display()));
                    }
                    if method.is_none() {
                        method = lf
                            .extra
                            .get("method")
                            .and_then(|m| m.as_str())
                            .map(str::to_string);
                    }
                }
            }
        }
        if missing > 0 {
            warnings.push(format!(
                "{}: {missing} of {} samples have no prediction file (scored as misses)",
                p.dir.display(),
                sub.len()
            ));
        }
        let stems: BTreeSet<&str> = sub.samples.iter().map(|s| s.stem.as_str()).collect();
        if let Ok(rd) = std::fs::read_dir(&p.dir) {
            let extra = rd
                .flatten()
                .filter_map(|e| {
                    let n = e.file_name().to_string_lossy().into_owned();
                    n.strip_suffix(".landmarks.json").map(str::to_string)
                })
                .filter(|st| !stems.contains(st.as_str()))
                .count();
            if extra > 0 {
                warnings.push(format!(
                    "{}: {extra} prediction files have no ground-truth sample and are ignored",
                    p.dir.display()
                ));
            }
        }
        let dir_name = p
            .dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| p.dir.display().to_string());
        labels.push(p.label.clone().or(method.clone()).unwrap_or(dir_name));
        methods.push(method);
    }
    if !problems.is_empty() {
        let mut message = format!(
            "{} problem{} in the prediction files (fix or delete them):",
            problems.len(),
            if problems.len() == 1 { "" } else { "s" }
        );
        for p in &problems {
            message.push_str(&format!("\n  - {p}"));
        }
        return Err(Error::Invalid(message));
    }
    // Make labels unique.
    for i in 0..labels.len() {
        let dup = labels[..i].iter().filter(|l| **l == labels[i]).count();
        if dup > 0 {
            labels[i] = format!("{} #{}", labels[i], dup + 1);
        }
    }

    type PerSample = (
        usize,
        Result<Vec<Result<SampleScore>>, String>,
        Option<String>,
    );
    let scored: Vec<PerSample> = sub
        .samples
        .par_iter()
        .enumerate()
        .map(|(i, s)| {
            let run = || -> Result<(Vec<Result<SampleScore>>, String)> {
                let mesh = s.load_mesh()?;
                let truth_file = s.load_truth()?;
                let tm = TruthMesh::new(
                    &s.stem,
                    &mesh,
                    &truth_file,
                    &options.landmarks,
                    &options.score,
                )?;
                let scores = preds
                    .iter()
                    .map(|p| {
                        let f = pred_path(&p.dir, &s.stem);
                        let lf = if f.exists() {
                            Some(LandmarkFile::read(&f)?)
                        } else {
                            None
                        };
                        tm.score(lf.as_ref())
                    })
                    .collect();
                Ok((scores, tm.geodesic_description()))
            };
            let out = match run() {
                Ok((scores, desc)) => (i, Ok(scores), Some(desc)),
                Err(e) => (i, Err(e.to_string()), None),
            };
            progress();
            out
        })
        .collect();

    let geodesic = scored
        .iter()
        .find_map(|(_, _, d)| d.clone())
        .unwrap_or_default();
    let mut units = BTreeSet::new();
    let mut models = Vec::new();
    for (k, p) in preds.iter().enumerate() {
        let mut samples = Vec::new();
        let mut failed = Vec::new();
        for (i, r, _) in &scored {
            let stem = sub.samples[*i].stem.clone();
            match r {
                Ok(v) => match &v[k] {
                    Ok(s) => {
                        units.insert(s.units.as_str().to_string());
                        samples.push(s.clone());
                    }
                    Err(e) => failed.push((stem, e.to_string())),
                },
                Err(e) => failed.push((stem, e.clone())),
            }
        }
        models.push(ModelSummary::new(
            &labels[k],
            methods[k].as_deref(),
            Some(&p.dir.display().to_string()),
            samples,
            &[],
            failed,
        ));
    }
    if models.iter().all(|m| m.samples == 0) {
        let why = models
            .first()
            .and_then(|m| m.failed.first())
            .map(|(s, e)| format!("{s}: {e}"))
            .unwrap_or_default();
        return Err(Error::Invalid(format!(
            "no sample could be scored; the first failure was {why}"
        )));
    }
    let mut dataset = dataset_info(truth, &truth.root, &indices);
    dataset.units = units.into_iter().collect();
    Ok(Evaluation {
        models,
        dataset,
        geodesic,
        warnings,
    })
}
