//! `bodymark cv`: leave-subjects-out cross-validation of one or several methods.

use super::eval::{command_line, progress_bar, write_report};
use super::train::{parse_setting, train_options};
use super::Global;
use anyhow::Context;
use bodymark_data::dataset::Dataset;
use bodymark_eval::cv::{cross_validate, train_test, CvEvent, CvOptions};
use bodymark_eval::geodesic::GeodesicMethod;
use bodymark_eval::metrics::ScoreOptions;
use bodymark_eval::report::Report;
use bodymark_mesh::Units;
use std::path::PathBuf;

/// Arguments of `bodymark cv`.
///
/// Splits the subjects of DIR into K folds (no subject in two folds), and for each fold
/// trains every METHOD on the other folds (rule-based methods use their built-in model),
/// predicts the fold's meshes and scores them; every sample is tested once. With
/// --use-splits, trains on the dataset's `train` split and tests on `test` instead; with
/// --train-data, trains on another dataset and tests on all of DIR. Writes the same report
/// as `bodymark eval`, with training time per fold.
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:\n  \
    bodymark cv --method template-nn --data shrec07/ --folds 5 --report cv/\n  \
    bodymark cv --method random-vertex,template-nn --data synth/ --use-splits --report baselines/\n  \
    bodymark cv --method random-vertex,template-nn --train-data train/ --data test/ --report r/")]
pub struct Args {
    /// Method(s) to evaluate: repeat, or separate with commas.
    #[arg(long, value_name = "M", required = true, value_delimiter = ',')]
    pub method: Vec<String>,
    /// The dataset directory.
    #[arg(long, value_name = "DIR")]
    pub data: PathBuf,
    /// Number of folds (leave-subjects-out).
    #[arg(long, value_name = "K", default_value_t = 5)]
    pub folds: usize,
    /// Use the dataset.json splits (train on `train`, test on `test`) instead of folds.
    #[arg(long, conflicts_with_all = ["folds", "train_data"])]
    pub use_splits: bool,
    /// Train on this dataset instead and test on every sample of --data (a held-out test
    /// set, e.g. another `bodymark synth` seed).
    #[arg(long, value_name = "DIR", conflicts_with = "folds")]
    pub train_data: Option<PathBuf>,
    /// Where to write the report.
    #[arg(long, value_name = "OUT_DIR")]
    pub report: PathBuf,
    /// Seed of the fold assignment and of training.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The landmarks to learn and score: a set (all, seed17, seed16, seed8) or a list.
    #[arg(long, value_name = "SET", default_value = "all")]
    pub landmarks: String,
    /// A method setting KEY=VALUE for training (repeatable; applies to every method).
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = parse_setting)]
    pub settings: Vec<(String, serde_json::Value)>,
    /// Units of the ground truth when its files say "unknown": m, cm, mm, in.
    #[arg(long, value_name = "U")]
    pub units: Option<Units>,
    /// Geodesic distances: exact (default) or heat.
    #[arg(long, value_name = "METHOD", default_value = "exact")]
    pub geodesic: GeodesicMethod,
    /// Report title.
    #[arg(long, value_name = "TEXT")]
    pub title: Option<String>,
    /// Replace a report that exists in --report.
    #[arg(long)]
    pub force: bool,
}

/// Run `bodymark cv`.
pub fn run(args: Args, g: &Global) -> anyhow::Result<()> {
    let methods = args
        .method
        .iter()
        .map(|m| bodymark_landmark::method(m.trim()))
        .collect::<Result<Vec<_>, _>>()?;
    if args.report.join("report.json").exists() && !args.force {
        anyhow::bail!(
            "{}: a report already exists here; pass --force to replace it or choose another directory",
            args.report.join("report.json").display()
        );
    }
    let ds = Dataset::open(&args.data)?;
    let options = CvOptions {
        folds: args.folds,
        seed: args.seed,
        use_splits: args.use_splits,
        train: train_options(&args.landmarks, args.seed, &args.settings, false)?,
        score: ScoreOptions {
            geodesic: args.geodesic,
            units: args.units,
        },
    };
    let total = if args.use_splits {
        ds.split_named("test").len()
    } else {
        ds.len()
    };
    let bar = progress_bar(total as u64, "cv", g);
    let on_event = |e: CvEvent| match e {
        CvEvent::Training { method, fold } => {
            bar.set_message(format!("training {method} (fold {})", fold + 1))
        }
        CvEvent::Scored => bar.inc(1),
    };
    let cv = match &args.train_data {
        Some(train_dir) => {
            let train = Dataset::open(train_dir)?;
            train_test(&train, &ds, &methods, &options, &on_event).with_context(|| {
                format!(
                    "training on {} and testing on {}",
                    train_dir.display(),
                    args.data.display()
                )
            })?
        }
        None => cross_validate(&ds, &methods, &options, &on_event)
            .with_context(|| format!("cross-validating on {}", args.data.display()))?,
    };
    bar.finish_and_clear();
    let title = args
        .title
        .clone()
        .unwrap_or_else(|| format!("bodymark cross-validation on {}", cv.dataset.name));
    let report = Report::new(
        &title,
        &command_line(),
        cv.dataset,
        &cv.protocol,
        &args.landmarks,
        &cv.geodesic,
        cv.models,
    );
    write_report(&report, &args.report, args.force, g)
}
