//! Cross-validation: train on some subjects, predict and score on the others
//! (`bodymark cv`).
//!
//! Folds are leave-subjects-out ([`Dataset::subject_folds`]): no subject is ever in the
//! training and the test part of one fold, so a method cannot score well by remembering a
//! person. With `use_splits` the dataset's own `train`/`test` split is used instead.

use crate::evaluate::dataset_info;
use crate::metrics::{SampleScore, ScoreOptions, TruthMesh};
use crate::summary::ModelSummary;
use crate::{Error, Result};
use bodymark_data::dataset::Dataset;
use bodymark_landmark::{Landmarker, Method, TrainOptions};
use rayon::prelude::*;
use std::collections::BTreeSet;
use std::time::Instant;

/// How to split and train.
#[derive(Debug, Clone)]
pub struct CvOptions {
    /// Number of folds (at least 2; at most the number of subjects). Ignored with
    /// `use_splits`.
    pub folds: usize,
    /// Seed of the subject shuffle.
    pub seed: u64,
    /// Use the dataset's `split` fields: train on `train`, test on `test`.
    pub use_splits: bool,
    /// Training options (landmarks, seed, method settings).
    pub train: TrainOptions,
    /// Scoring options.
    pub score: ScoreOptions,
}

/// Progress events, for a progress bar.
#[derive(Debug, Clone, PartialEq)]
pub enum CvEvent {
    /// A model is being trained for fold `fold`.
    Training {
        /// Method name.
        method: String,
        /// Fold index.
        fold: usize,
    },
    /// One test sample was predicted and scored by every method.
    Scored,
}

/// The result of a cross-validation run.
#[derive(Debug, Clone)]
pub struct CrossValidation {
    /// One summary per method.
    pub models: Vec<ModelSummary>,
    /// The protocol, in words, for the report.
    pub protocol: String,
    /// How geodesic distances were computed.
    pub geodesic: String,
    /// The dataset, for the report.
    pub dataset: crate::report::DatasetInfo,
    /// The test stems of each fold.
    pub folds: Vec<Vec<String>>,
}

/// The (train, test) sample indices of each fold.
///
/// # Errors
/// [`Error::Invalid`] when the folds cannot be made (fewer subjects than folds, no `test`
/// split, …).
pub fn make_folds(ds: &Dataset, options: &CvOptions) -> Result<Vec<(Vec<usize>, Vec<usize>)>> {
    if options.use_splits {
        let train = ds.split_named("train");
        let test = ds.split_named("test");
        if train.is_empty() || test.is_empty() {
            return Err(Error::Invalid(format!(
                "{}: dataset.json has {} 'train' and {} 'test' samples; both are needed for --use-splits",
                ds.root.display(),
                train.len(),
                test.len()
            )));
        }
        return Ok(vec![(train, test)]);
    }
    let subjects = ds.subjects().len();
    if options.folds < 2 {
        return Err(Error::Invalid(format!(
            "--folds {} is too few: use at least 2",
            options.folds
        )));
    }
    if options.folds > subjects {
        return Err(Error::Invalid(format!(
            "--folds {} is more than the {subjects} subjects of {}; use at most {subjects}",
            options.folds,
            ds.root.display()
        )));
    }
    let folds = ds.subject_folds(options.folds, options.seed);
    Ok((0..folds.len())
        .map(|k| {
            let test = folds[k].clone();
            let mut train: Vec<usize> = folds
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != k)
                .flat_map(|(_, f)| f.iter().copied())
                .collect();
            train.sort_unstable();
            (train, test)
        })
        .collect())
}

fn landmarker_for(
    method: &Method,
    train: &Dataset,
    options: &TrainOptions,
) -> Result<(Box<dyn Landmarker>, Option<f64>)> {
    if let Some(t) = method.train {
        let start = Instant::now();
        let model = t(train, options)?;
        Ok((model, Some(start.elapsed().as_secs_f64())))
    } else if let Some(b) = method.builtin {
        Ok((b()?, None))
    } else {
        Err(Error::Invalid(format!(
            "method '{}' can neither be trained nor has a built-in model",
            method.name
        )))
    }
}

/// Cross-validate `methods` on `ds`: for each fold, train every method on the training part
/// (rule-based methods use their built-in model), predict every test mesh and score it.
///
/// # Errors
/// Dataset problems (listed together), fold errors, training errors.
pub fn cross_validate(
    ds: &Dataset,
    methods: &[&'static Method],
    options: &CvOptions,
    progress: &(dyn Fn(CvEvent) + Sync),
) -> Result<CrossValidation> {
    if methods.is_empty() {
        return Err(Error::Invalid("no method given: pass --method NAME".into()));
    }
    ds.validate(true)?;
    let folds = make_folds(ds, options)?;
    let sizes: Vec<String> = folds.iter().map(|(_, t)| t.len().to_string()).collect();
    let protocol = if options.use_splits {
        format!(
            "trained on the {} samples of split 'train', tested on the {} samples of split 'test' (dataset.json); training seed {}",
            folds[0].0.len(),
            folds[0].1.len(),
            options.train.seed
        )
    } else {
        format!(
            "{}-fold leave-subjects-out cross-validation over {} subjects (fold seed {}, training seed {}); test folds of {} samples; every sample is tested once",
            folds.len(),
            ds.subjects().len(),
            options.seed,
            options.train.seed,
            sizes.join(", ")
        )
    };
    let folds: Vec<(Dataset, Vec<usize>)> = folds
        .into_iter()
        .map(|(train, test)| (ds.subset(&train), test))
        .collect();
    run_folds(ds, folds, methods, options, protocol, progress)
}

/// Train every method on `train` and score it on every sample of `test` (a held-out test
/// set from other subjects, e.g. another `bodymark synth` seed).
///
/// # Errors
/// Dataset problems (listed together), training errors.
pub fn train_test(
    train: &Dataset,
    test: &Dataset,
    methods: &[&'static Method],
    options: &CvOptions,
    progress: &(dyn Fn(CvEvent) + Sync),
) -> Result<CrossValidation> {
    if methods.is_empty() {
        return Err(Error::Invalid("no method given: pass --method NAME".into()));
    }
    train.validate(true)?;
    test.validate(true)?;
    let train_subjects: BTreeSet<String> = train.subjects().into_iter().collect();
    let shared = test
        .subjects()
        .iter()
        .filter(|s| train_subjects.contains(*s))
        .count();
    let protocol = format!(
        "trained on the {} samples ({} subjects) of {}, tested on the {} samples ({} subjects) of {}; {shared} subjects in both; training seed {}",
        train.len(),
        train.subjects().len(),
        train.root.display(),
        test.len(),
        test.subjects().len(),
        test.root.display(),
        options.train.seed
    );
    let all: Vec<usize> = (0..test.len()).collect();
    run_folds(
        test,
        vec![(train.clone(), all)],
        methods,
        options,
        protocol,
        progress,
    )
}

fn run_folds(
    ds: &Dataset,
    folds: Vec<(Dataset, Vec<usize>)>,
    methods: &[&'static Method],
    options: &CvOptions,
    protocol: String,
    progress: &(dyn Fn(CvEvent) + Sync),
) -> Result<CrossValidation> {
    let names: Vec<&'static str> = options.train.landmarks.clone();
    let mut scores: Vec<Vec<SampleScore>> = vec![Vec::new(); methods.len()];
    let mut failed: Vec<Vec<(String, String)>> = vec![Vec::new(); methods.len()];
    let mut train_times: Vec<Vec<(String, f64)>> = vec![Vec::new(); methods.len()];
    let mut geodesic = String::new();
    let mut tested = Vec::new();
    for (k, (train_ds, test)) in folds.iter().enumerate() {
        let mut models = Vec::new();
        for (m, method) in methods.iter().enumerate() {
            progress(CvEvent::Training {
                method: method.name.to_string(),
                fold: k,
            });
            let (model, secs) = landmarker_for(method, train_ds, &options.train)?;
            if let Some(s) = secs {
                train_times[m].push(("train".to_string(), s));
            }
            models.push(model);
        }
        type Row = (
            String,
            Result<(Vec<Result<SampleScore, String>>, String), String>,
        );
        let rows: Vec<Row> = test
            .par_iter()
            .map(|&i| {
                let s = &ds.samples[i];
                let run = || -> Result<(Vec<Result<SampleScore, String>>, String)> {
                    let mesh = s.load_mesh()?;
                    let truth = s.load_truth()?;
                    let tm = TruthMesh::new(&s.stem, &mesh, &truth, &names, &options.score)?;
                    let mesh_name = s
                        .mesh_path
                        .file_name()
                        .map(|n| n.to_string_lossy().into_owned())
                        .unwrap_or_default();
                    let per_model = models
                        .iter()
                        .map(|model| {
                            let start = Instant::now();
                            let pred = model.predict(&mesh).map_err(|e| e.to_string())?;
                            let mut file =
                                pred.to_landmark_file(&mesh_name, truth.units, model.method());
                            if pred.timings.is_empty() {
                                file.extra.insert(
                                    "timings_s".into(),
                                    serde_json::json!({"predict": start.elapsed().as_secs_f64()}),
                                );
                            }
                            tm.score(Some(&file)).map_err(|e| e.to_string())
                        })
                        .collect();
                    Ok((per_model, tm.geodesic_description()))
                };
                let r = run().map_err(|e| e.to_string());
                progress(CvEvent::Scored);
                (s.stem.clone(), r)
            })
            .collect();
        let mut fold_stems = Vec::new();
        for (stem, r) in rows {
            fold_stems.push(stem.clone());
            match r {
                Ok((per_model, desc)) => {
                    geodesic = desc;
                    for (m, sc) in per_model.into_iter().enumerate() {
                        match sc {
                            Ok(s) => scores[m].push(s),
                            Err(e) => failed[m].push((stem.clone(), e)),
                        }
                    }
                }
                Err(e) => {
                    for f in failed.iter_mut() {
                        f.push((stem.clone(), e.clone()));
                    }
                }
            }
        }
        tested.push(fold_stems);
    }
    let models = methods
        .iter()
        .enumerate()
        .map(|(m, method)| {
            ModelSummary::new(
                method.name,
                Some(method.name),
                Some(if method.train.is_some() {
                    "trained per fold"
                } else {
                    "built-in model"
                }),
                std::mem::take(&mut scores[m]),
                &train_times[m],
                std::mem::take(&mut failed[m]),
            )
        })
        .collect::<Vec<_>>();
    let all_test: Vec<usize> = folds.iter().flat_map(|(_, t)| t.iter().copied()).collect();
    let mut dataset = dataset_info(ds, &ds.root, &all_test);
    let units: BTreeSet<String> = models
        .iter()
        .flat_map(|m| m.per_sample.iter().map(|s| s.units.as_str().to_string()))
        .collect();
    dataset.units = units.into_iter().collect();
    Ok(CrossValidation {
        models,
        protocol,
        geodesic,
        dataset,
        folds: tested,
    })
}
