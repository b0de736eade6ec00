//! Training a [`Segmenter`] on labelled meshes (usually `bodymark synth` output).
//!
//! Each mesh is prepared exactly as at prediction time (largest component, working mesh),
//! its ground-truth parts are carried to the working vertices, features are computed, and a
//! seeded sample of vertices (boundary vertices drawn more often) becomes training rows,
//! weighted by vertex area so that the loss matches the area-weighted accuracy.

use crate::anatomy::LABELS;
use crate::features::{self, FeatureOptions};
use crate::gbdt::{Gbdt, GbdtParams, Objective};
use crate::graph::MeshGraph;
use crate::segmenter::{SegmentOptions, Segmenter, TrainingInfo};
use crate::working;
use crate::{Error, Result};
use bodymark_data::catalog::{parts14_to_parts8, parts17_to_parts14, PARTS14, PARTS17, PARTS8};
use bodymark_data::dataset::{Dataset, Sample};
use bodymark_mesh::bvh::Bvh;
use bodymark_mesh::Mesh;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::time::Instant;

/// Training settings. `Default` gives the stated values.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainOptions {
    /// The boosted trees.
    pub gbdt: GbdtParams,
    /// Vertices drawn per mesh (default 700).
    pub rows_per_mesh: usize,
    /// How much more often a vertex on a part boundary is drawn (default 3).
    pub boundary_boost: f64,
    /// Seed of the vertex sampling (the trees take `gbdt.seed`; default 0).
    pub seed: u64,
    /// Feature settings.
    pub features: FeatureOptions,
    /// Run-time settings stored in the model.
    pub segment: SegmentOptions,
}

impl Default for TrainOptions {
    fn default() -> Self {
        TrainOptions {
            gbdt: GbdtParams::default(),
            rows_per_mesh: 700,
            boundary_boost: 3.0,
            seed: 0,
            features: FeatureOptions::default(),
            segment: SegmentOptions::default(),
        }
    }
}

/// A mesh with ground-truth `parts8` labels (one per vertex, `-1` = unlabelled).
#[derive(Debug, Clone)]
pub struct LabelledMesh {
    /// Name for messages (file or sample stem).
    pub name: String,
    /// Subject id.
    pub subject: String,
    /// The mesh.
    pub mesh: Mesh,
    /// `parts8` label per vertex.
    pub parts8: Vec<i32>,
}

/// Rows of one mesh.
struct Rows {
    x: Vec<f32>,
    y: Vec<f32>,
    w: Vec<f32>,
}

/// Map part labels named by `names` (any of the catalog's `PARTS8`, `PARTS14`, `PARTS17`) to
/// `parts8`.
///
/// # Errors
/// [`Error::Training`] naming the first part name that is not in the catalog.
pub fn to_parts8(names: &[String], labels: &[i32], context: &str) -> Result<Vec<i32>> {
    let map: Vec<i32> = names
        .iter()
        .map(|n| {
            if let Some(i) = PARTS8.iter().position(|p| p == n) {
                Ok(i as i32)
            } else if let Some(i) = PARTS14.iter().position(|p| p == n) {
                Ok(parts14_to_parts8(i) as i32)
            } else if let Some(i) = PARTS17.iter().position(|p| p == n) {
                Ok(parts14_to_parts8(parts17_to_parts14(i)) as i32)
            } else {
                Err(Error::Training(format!(
                    "{context}: unknown part '{n}'; use the names of catalog PARTS8, PARTS14 or PARTS17"
                )))
            }
        })
        .collect::<Result<_>>()?;
    Ok(labels
        .iter()
        .map(|&l| {
            if l < 0 || l as usize >= map.len() {
                -1
            } else {
                map[l as usize]
            }
        })
        .collect())
}

/// Load one dataset sample as a [`LabelledMesh`].
///
/// # Errors
/// [`Error::Training`] when the sample has no `.parts.json` or it does not match the mesh;
/// reading errors.
pub fn load_sample(sample: &Sample) -> Result<LabelledMesh> {
    let mesh = sample.load_mesh()?;
    let parts = sample.load_parts()?.ok_or_else(|| {
        Error::Training(format!(
            "{}: no part labels ({}.parts.json is missing); make training data with `bodymark synth`",
            sample.mesh_path.display(),
            sample.stem
        ))
    })?;
    if parts.labels.len() != mesh.vertex_count() {
        return Err(Error::Training(format!(
            "{}: {} part labels for {} vertices",
            sample.mesh_path.display(),
            parts.labels.len(),
            mesh.vertex_count()
        )));
    }
    let parts8 = to_parts8(
        &parts.parts,
        &parts.labels,
        &sample.mesh_path.display().to_string(),
    )?;
    Ok(LabelledMesh {
        name: sample.stem.clone(),
        subject: sample.subject.clone(),
        mesh,
        parts8,
    })
}

/// The ground-truth `parts8` label of every working vertex of `mesh`.
pub fn working_truth(mesh: &Mesh, parts8: &[i32], w: &working::Working) -> Vec<i32> {
    let mut bvh: Option<Bvh> = None;
    w.input_vertex
        .iter()
        .enumerate()
        .map(|(v, iv)| match iv {
            Some(i) => parts8[*i as usize],
            None => {
                let b = bvh.get_or_insert_with(|| Bvh::new(mesh));
                let hit = b.closest_point(w.mesh.positions[v]);
                parts8[mesh.nearest_corner(&hit.point) as usize]
            }
        })
        .collect()
}

fn rows_of(sample: &LabelledMesh, opts: &TrainOptions, seed: u64) -> Result<Rows> {
    let w = working::prepare(
        &sample.mesh,
        opts.segment.working_vertices,
        true,
        opts.segment.bridge_gaps,
        opts.segment.fill_holes,
    )?;
    let truth = working_truth(&sample.mesh, &sample.parts8, &w);
    let graph = MeshGraph::new(&w.mesh);
    let f = features::compute(&w.mesh, &graph, &opts.features)?;
    let n = w.mesh.vertex_count();
    let mean_area = graph.area.iter().sum::<f64>() / n as f64;
    let weight: Vec<f64> = (0..n)
        .map(|v| {
            if truth[v] < 0 {
                return 0.0;
            }
            let boundary = graph
                .ring(v)
                .0
                .iter()
                .any(|&u| truth[u as usize] != truth[v]);
            if boundary {
                opts.boundary_boost
            } else {
                1.0
            }
        })
        .collect();
    let total: f64 = weight.iter().sum();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let expected = opts.rows_per_mesh as f64;
    let mut rows = Rows {
        x: Vec::new(),
        y: Vec::new(),
        w: Vec::new(),
    };
    for v in 0..n {
        if weight[v] <= 0.0 {
            continue;
        }
        let p = (expected * weight[v] / total).min(1.0);
        if rng.random::<f64>() < p {
            rows.x
                .extend_from_slice(&f.values[v * f.dims..(v + 1) * f.dims]);
            rows.y.push(truth[v] as f32);
            rows.w.push((graph.area[v] / mean_area) as f32);
        }
    }
    Ok(rows)
}

/// Train on labelled meshes. Meshes whose preparation fails are skipped with a log message.
///
/// # Errors
/// [`Error::Training`] when no mesh gives rows or the labels cover fewer than two parts.
pub fn train_meshes(
    samples: &[LabelledMesh],
    dataset: &str,
    opts: &TrainOptions,
) -> Result<Segmenter> {
    let t = Instant::now();
    let results: Vec<(usize, Result<Rows>)> = samples
        .par_iter()
        .enumerate()
        .map(|(i, s)| {
            (
                i,
                rows_of(
                    s,
                    opts,
                    opts.seed.wrapping_mul(1_000_003).wrapping_add(i as u64),
                ),
            )
        })
        .collect();
    let mut x = Vec::new();
    let mut y = Vec::new();
    let mut w = Vec::new();
    let mut used = 0;
    for (i, r) in results {
        match r {
            Ok(r) => {
                x.extend(r.x);
                y.extend(r.y);
                w.extend(r.w);
                used += 1;
            }
            Err(e) => log::warn!("skipping {}: {e}", samples[i].name),
        }
    }
    if y.is_empty() {
        return Err(Error::Training(
            "no training rows: every mesh failed or had no labels".into(),
        ));
    }
    let mut present = [false; LABELS];
    for &c in &y {
        present[c as usize] = true;
    }
    if present.iter().filter(|&&p| p).count() < 2 {
        return Err(Error::Training(
            "the labels cover fewer than two parts".into(),
        ));
    }
    log::info!(
        "features of {used} meshes: {} rows in {:.1} s",
        y.len(),
        t.elapsed().as_secs_f64()
    );
    let dims = opts.features.dims();
    let classifier = Gbdt::train(
        &x,
        dims,
        &y,
        Some(&w),
        Objective::Softmax { classes: LABELS },
        &opts.gbdt,
    )?;
    let mut subjects: Vec<&str> = samples.iter().map(|s| s.subject.as_str()).collect();
    subjects.sort_unstable();
    subjects.dedup();
    let info = TrainingInfo {
        dataset: dataset.to_string(),
        samples: used,
        subjects: subjects.len(),
        rows: y.len(),
        seed: opts.seed,
        seconds: t.elapsed().as_secs_f64(),
        settings: serde_json::json!({
            "gbdt": opts.gbdt,
            "rows_per_mesh": opts.rows_per_mesh,
            "boundary_boost": opts.boundary_boost,
        }),
    };
    Ok(Segmenter::from_parts(
        classifier,
        opts.features.clone(),
        opts.segment.clone(),
        info,
    ))
}

/// The keys [`TrainOptions::from_settings`] understands, with what they set.
pub const SETTINGS: &[(&str, &str)] = &[
    ("rounds", "boosting rounds (default 120)"),
    ("learning_rate", "shrinkage of every leaf (default 0.15)"),
    ("max_depth", "largest tree depth (default 6)"),
    ("subsample", "fraction of rows per round (default 0.5)"),
    ("bins", "histogram bins per feature, 2 … 256 (default 64)"),
    ("lambda", "L2 regularisation of the leaves (default 1)"),
    (
        "rows_per_mesh",
        "vertices drawn per training mesh (default 700)",
    ),
    (
        "boundary_boost",
        "how much more often part-boundary vertices are drawn (default 3)",
    ),
    (
        "working_vertices",
        "vertices of the working mesh (default 2048)",
    ),
    (
        "smoothness",
        "MRF boundary weight stored in the model (default 1)",
    ),
    (
        "eigenpairs",
        "Laplace–Beltrami eigenpairs for HKS/WKS (default 40)",
    ),
    (
        "fill_holes",
        "cap the working mesh's holes before the features, 0 or 1 (default 0)",
    ),
];

impl TrainOptions {
    /// Defaults with the seed and `KEY=VALUE` settings of `bodymark train --set` applied
    /// (keys: [`SETTINGS`]).
    ///
    /// # Errors
    /// [`Error::Training`] naming an unknown key or a value of the wrong type or range.
    pub fn from_settings<'a>(
        seed: u64,
        settings: impl IntoIterator<Item = (&'a String, &'a serde_json::Value)>,
    ) -> Result<TrainOptions> {
        let mut o = TrainOptions {
            seed,
            ..TrainOptions::default()
        };
        o.gbdt.seed = seed.wrapping_add(7);
        for (k, v) in settings {
            let num = || {
                v.as_f64()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| Error::Training(format!("setting {k}={v}: expected a number")))
            };
            let int = |lo: u64, hi: u64| {
                v.as_u64().filter(|x| (lo..=hi).contains(x)).ok_or_else(|| {
                    Error::Training(format!(
                        "setting {k}={v}: expected a whole number from {lo} to {hi}"
                    ))
                })
            };
            let positive = |x: f64| {
                if x > 0.0 {
                    Ok(x)
                } else {
                    Err(Error::Training(format!(
                        "setting {k}={v}: must be positive"
                    )))
                }
            };
            match k.as_str() {
                "rounds" => o.gbdt.rounds = int(1, 10_000)? as usize,
                "learning_rate" => o.gbdt.learning_rate = positive(num()?)? as f32,
                "max_depth" => o.gbdt.max_depth = int(1, 12)? as usize,
                "subsample" => {
                    let x = positive(num()?)?;
                    if x > 1.0 {
                        return Err(Error::Training(format!(
                            "setting {k}={v}: must be in (0, 1]"
                        )));
                    }
                    o.gbdt.subsample = x as f32;
                }
                "bins" => o.gbdt.bins = int(2, 256)? as usize,
                "lambda" => o.gbdt.lambda = num()?.max(0.0) as f32,
                "rows_per_mesh" => o.rows_per_mesh = int(1, 1_000_000)? as usize,
                "boundary_boost" => o.boundary_boost = positive(num()?)?,
                "working_vertices" => o.segment.working_vertices = int(200, 50_000)? as usize,
                "smoothness" => o.segment.mrf.smoothness = num()?.max(0.0),
                "eigenpairs" => o.features.eigenpairs = int(8, 300)? as usize,
                "fill_holes" => o.segment.fill_holes = int(0, 1)? == 1,
                _ => {
                    return Err(Error::Training(format!(
                        "unknown setting '{k}' for the segment method; known: {}",
                        SETTINGS.iter().map(|s| s.0).collect::<Vec<_>>().join(", ")
                    )))
                }
            }
        }
        Ok(o)
    }
}

/// Train on the labelled samples of several dataset directories together (e.g. one
/// `bodymark synth` directory per resolution).
///
/// # Errors
/// Reading errors naming the sample, or as [`train_meshes`].
pub fn train_many(datasets: &[Dataset], opts: &TrainOptions) -> Result<Segmenter> {
    let mut samples = Vec::new();
    for (i, ds) in datasets.iter().enumerate() {
        let part: Vec<LabelledMesh> = ds
            .samples
            .par_iter()
            .map(load_sample)
            .collect::<Result<_>>()?;
        // Subjects are named per directory: two directories made with other seeds hold other
        // people even when their subject ids coincide.
        samples.extend(part.into_iter().map(|mut s| {
            s.subject = format!("{i}/{}", s.subject);
            s
        }));
    }
    if samples.is_empty() {
        return Err(Error::Training("no samples to train on".into()));
    }
    let names: Vec<String> = datasets.iter().map(|d| d.name()).collect();
    train_meshes(&samples, &names.join("+"), opts)
}

/// Train on the samples of a dataset directory that have `.parts.json` labels (all of them,
/// or those listed in `indices`).
///
/// # Errors
/// Reading errors naming the sample, or as [`train_meshes`].
pub fn train(
    dataset: &Dataset,
    indices: Option<&[usize]>,
    opts: &TrainOptions,
) -> Result<Segmenter> {
    let all: Vec<usize> = (0..dataset.len()).collect();
    let idx = indices.unwrap_or(&all);
    let samples: Vec<LabelledMesh> = idx
        .par_iter()
        .map(|&i| load_sample(&dataset.samples[i]))
        .collect::<Result<_>>()?;
    if samples.is_empty() {
        return Err(Error::Training(format!(
            "{}: no samples to train on",
            dataset.root.display()
        )));
    }
    train_meshes(&samples, &dataset.name(), opts)
}
