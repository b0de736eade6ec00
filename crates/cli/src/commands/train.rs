//! `bodymark train`: train a landmarker on a dataset directory and save it as a model file.

use super::Global;
use anyhow::{bail, Context};
use bodymark_data::catalog;
use bodymark_data::dataset::Dataset;
use bodymark_landmark::TrainOptions;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `bodymark train`.
///
/// Trains METHOD on the meshes of DIR that have ground truth (STEM.landmarks.json) and writes
/// the model to -o. Training is deterministic for a seed.
///
/// `--data` may be given several times to train on several directories together (e.g. one
/// `bodymark synth` directory per resolution). `--method segment` trains the body-part
/// segmenter instead (`bodymark segment --model`) on the meshes' part labels (STEM.parts.json).
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:\n  \
    bodymark train --method template-nn --data train/ -o template.bmm\n  \
    bodymark train --method phds --data synth-2k/ --data synth-12k/ -o phds.bmmodel\n  \
    bodymark train --method template-nn --data synth/ --split train --landmarks seed17 --set icp=10 -o t.bmm\n  \
    bodymark train --method segment --data synth-2k/ --data synth-9k/ --set rounds=80 -o parts.bmseg")]
pub struct Args {
    /// The method to train (see `bodymark methods`), or `segment` for the body-part segmenter.
    #[arg(long, value_name = "M")]
    pub method: String,
    /// A dataset directory (meshes with .landmarks.json sidecars, optional dataset.json);
    /// repeat to train on several together.
    #[arg(long, value_name = "DIR", required = true)]
    pub data: Vec<PathBuf>,
    /// The landmarks to learn: a set (all, seed17, seed16, seed8) or a comma-separated list.
    #[arg(long, value_name = "SET", default_value = "all")]
    pub landmarks: String,
    /// Where to write the model.
    #[arg(short, long, value_name = "MODEL")]
    pub output: PathBuf,
    /// A method setting, KEY=VALUE (repeatable); VALUE is read as JSON when it parses
    /// (numbers, true/false, "strings"), else as a string.
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = parse_setting)]
    pub settings: Vec<(String, serde_json::Value)>,
    /// Seed for every random choice of the training.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Train only on the samples whose dataset.json split is NAME (e.g. train).
    #[arg(long, value_name = "NAME")]
    pub split: Option<String>,
    /// Replace the model file if it exists.
    #[arg(long)]
    pub force: bool,
}

/// Parse `KEY=VALUE`.
pub(crate) fn parse_setting(s: &str) -> Result<(String, serde_json::Value), String> {
    let (k, v) = s
        .split_once('=')
        .ok_or_else(|| format!("'{s}' is not KEY=VALUE (e.g. icp=10)"))?;
    let k = k.trim();
    if k.is_empty() {
        return Err(format!("'{s}': the key is empty"));
    }
    let v = v.trim();
    let value = serde_json::from_str(v).unwrap_or_else(|_| serde_json::Value::String(v.into()));
    Ok((k.to_string(), value))
}

/// Build the training options from the common arguments.
pub(crate) fn train_options(
    landmarks: &str,
    seed: u64,
    settings: &[(String, serde_json::Value)],
    progress: bool,
) -> anyhow::Result<TrainOptions> {
    Ok(TrainOptions {
        landmarks: catalog::landmark_set(landmarks)?,
        seed,
        progress,
        settings: settings.iter().cloned().collect::<BTreeMap<_, _>>(),
    })
}

/// `bodymark train --method segment`: the body-part segmenter of `bodymark segment`.
fn run_segment(args: &Args, g: &Global) -> anyhow::Result<()> {
    bodymark_data::format::check_output(&args.output, args.force)?;
    if args.landmarks != "all" {
        bail!("--landmarks does not apply to --method segment (it learns the body parts)");
    }
    let options = bodymark_segment::TrainOptions::from_settings(
        args.seed,
        args.settings.iter().map(|(k, v)| (k, v)),
    )
    .context("--set")?;
    let mut sets = Vec::new();
    for dir in &args.data {
        let ds = open_split(dir, args.split.as_deref(), false)?;
        if let Some(s) = ds.samples.iter().find(|s| s.parts_path.is_none()) {
            bail!(
                "{}: no part labels ({}.parts.json is missing); --method segment trains on .parts.json labels, as `bodymark synth` writes them",
                s.mesh_path.display(),
                s.stem
            );
        }
        sets.push(ds);
    }
    let start = Instant::now();
    let seg = bodymark_segment::train_many(&sets, &options).with_context(|| {
        format!(
            "training the segmenter on {}",
            args.data
                .iter()
                .map(|d| d.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        )
    })?;
    let seconds = start.elapsed().as_secs_f64();
    seg.write(&args.output, args.force)?;
    if !g.quiet {
        let size = std::fs::metadata(&args.output)
            .map(|m| m.len())
            .unwrap_or(0);
        let t = &seg.header().training;
        outln!(
            "trained segment on {} ({}, {}) of {} in {seconds:.1} s -> {} ({:.1} KiB)",
            super::output::plural(t.samples, "mesh", "meshes"),
            super::output::plural(t.subjects, "subject", "subjects"),
            super::output::plural(t.rows, "row", "rows"),
            t.dataset,
            args.output.display(),
            size as f64 / 1024.0
        );
    }
    Ok(())
}

/// Run `bodymark train`.
pub fn run(args: Args, g: &Global) -> anyhow::Result<()> {
    let mut seen = std::collections::BTreeSet::new();
    for d in &args.data {
        let key = d.canonicalize().unwrap_or_else(|_| d.clone());
        if !seen.insert(key) {
            bail!(
                "--data {}: the same directory is given twice (its samples would count double)",
                d.display()
            );
        }
    }
    if args.method == "segment" {
        return run_segment(&args, g);
    }
    let data_names = args
        .data
        .iter()
        .map(|d| d.display().to_string())
        .collect::<Vec<_>>()
        .join(", ");
    let method = bodymark_landmark::method(&args.method)?;
    let Some(train) = method.train else {
        bail!(
            "method '{}' is rule-based and needs no training: run `bodymark detect --method {}`",
            method.name,
            method.name
        );
    };
    bodymark_data::format::check_output(&args.output, args.force)?;
    let options = train_options(&args.landmarks, args.seed, &args.settings, g.progress())?;
    let mut sets = Vec::new();
    for data in &args.data {
        sets.push(open_split(data, args.split.as_deref(), true)?);
    }
    let ds = Dataset::merge(sets)?;
    let start = Instant::now();
    let model = train(&ds, &options)
        .with_context(|| format!("training '{}' on {data_names}", method.name))?;
    let seconds = start.elapsed().as_secs_f64();
    let mut file = model.to_model()?;
    file.header.training.seconds = seconds;
    if file.header.training.dataset.is_empty() {
        file.header.training.dataset = ds.name();
    }
    file.write(&args.output, args.force)?;
    if !g.quiet {
        let size = std::fs::metadata(&args.output)
            .map(|m| m.len())
            .unwrap_or(0);
        outln!(
            "trained {} on {} ({}) of {} in {seconds:.2} s: {} -> {} ({:.1} KiB)",
            method.name,
            super::output::plural(ds.len(), "sample", "samples"),
            super::output::plural(ds.subjects().len(), "subject", "subjects"),
            ds.name(),
            super::output::plural(file.header.landmarks.len(), "landmark", "landmarks"),
            args.output.display(),
            size as f64 / 1024.0
        );
        let missing: Vec<&str> = options
            .landmarks
            .iter()
            .copied()
            .filter(|n| !file.header.landmarks.iter().any(|l| l == n))
            .collect();
        if !missing.is_empty() {
            eprintln!(
                "warning: the model will not place {} of the requested landmarks (absent from the training data, or, for heatkp, near no salient point on enough bodies): {}",
                missing.len(),
                missing.join(", ")
            );
        }
    }
    Ok(())
}

/// A training directory, only its samples of `split` when one is named, validated
/// (`require_landmarks`: every sample needs its .landmarks.json).
fn open_split(
    dir: &std::path::Path,
    split: Option<&str>,
    require_landmarks: bool,
) -> anyhow::Result<Dataset> {
    let mut ds = Dataset::open(dir)?;
    if let Some(split) = split {
        let idx = ds.split_named(split);
        if idx.is_empty() {
            bail!(
                "{}: no sample has split '{split}' in dataset.json",
                dir.display()
            );
        }
        ds = ds.subset(&idx);
    }
    ds.validate(require_landmarks)?;
    Ok(ds)
}
