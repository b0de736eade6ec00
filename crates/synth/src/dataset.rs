//! Writing a dataset directory in the format of `docs/evaluation.md`: `STEM.ply`,
//! `STEM.landmarks.json`, `STEM.parts.json` (parts14), `STEM.parts17.json`,
//! `STEM.measurements.json` (the true measurements) and one
//! `dataset.json` with the subject, phenotype, pose and augmentation of every sample.

use crate::generator::{joints_map, Generator, SynthSample};
use crate::{Error, Result};
use bodymark_data::catalog::{PARTS14, PARTS17};
use bodymark_data::format::{
    write_bytes, write_json, DatasetMeta, LandmarkFile, LandmarkRecord, PartsFile, SampleMeta,
};
use bodymark_mesh::io::{encode_ply, PlyExtras};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

/// What [`write_dataset`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct DatasetSummary {
    /// Samples written.
    pub count: u64,
    /// Total vertices over all meshes.
    pub vertices: u64,
    /// Pose draws rejected for self-intersection.
    pub pose_rejections: u64,
    /// Largest distance between a stored landmark and its mesh surface point (m or mesh
    /// units); ~0 by construction.
    pub max_landmark_offset: f64,
    /// Seconds spent.
    pub seconds: f64,
}

/// The file stem of sample `index`.
pub fn stem(index: u64) -> String {
    format!("{index:06}")
}

/// The sidecar records of one sample.
pub fn landmark_file(s: &SynthSample, mesh_name: &str) -> LandmarkFile {
    LandmarkFile {
        mesh: mesh_name.to_string(),
        units: s.units,
        landmarks: s
            .landmarks
            .iter()
            .map(|(name, sp, x)| LandmarkRecord {
                name: name.to_string(),
                position: x.to_array(),
                vertex: Some(s.mesh.nearest_corner(sp)),
                confidence: None,
            })
            .collect(),
        extra: BTreeMap::new(),
    }
}

/// Write one sample's mesh and sidecars into `dir` (overwriting when `force`).
///
/// # Errors
/// I/O errors, or an existing file without `force`.
pub fn write_sample(dir: &Path, s: &SynthSample, force: bool) -> Result<()> {
    let st = stem(s.meta.index);
    let mesh_name = format!("{st}.ply");
    let extras = PlyExtras {
        normals: false,
        comments: vec![
            "made by bodymark synth from the CC0 MakeHuman assets (anny 0.6.2)".to_string(),
            format!("units {}", s.units.as_str()),
        ],
        ..Default::default()
    };
    let bytes = encode_ply(&s.mesh, &extras)?;
    write_bytes(&dir.join(&mesh_name), &bytes, force)?;
    landmark_file(s, &mesh_name).write(&dir.join(format!("{st}.landmarks.json")), force)?;
    PartsFile {
        mesh: mesh_name.clone(),
        parts: PARTS14.iter().map(|p| p.to_string()).collect(),
        labels: s.parts14.clone(),
    }
    .write(&dir.join(format!("{st}.parts.json")), force)?;
    let mesh_name_m = mesh_name.clone();
    PartsFile {
        mesh: mesh_name,
        parts: PARTS17.iter().map(|p| p.to_string()).collect(),
        labels: s.parts17.clone(),
    }
    .write(&dir.join(format!("{st}.parts17.json")), force)?;
    if !s.measurements.is_empty() {
        bodymark_data::format::MeasurementFile {
            mesh: mesh_name_m,
            units: s.units,
            bodymark_version: env!("CARGO_PKG_VERSION").to_string(),
            measurements: s.measurements.clone(),
            extra: BTreeMap::from([(
                "source".to_string(),
                serde_json::json!(
                    "ground truth: the clean, closed, full-resolution body before augmentation"
                ),
            )]),
        }
        .write(&dir.join(format!("{st}.measurements.json")), force)?;
    }
    Ok(())
}

fn sample_meta(s: &SynthSample) -> SampleMeta {
    let mut extra = BTreeMap::new();
    let mut put = |k: &str, v: serde_json::Value| {
        extra.insert(k.to_string(), v);
    };
    put("seed", s.meta.seed.into());
    put("index", s.meta.index.into());
    put("age_years", s.meta.age_years.into());
    put("stature_m", s.meta.stature_m.into());
    put("mass_kg", s.meta.mass_kg.into());
    put("units", s.units.as_str().into());
    put("vertices", s.mesh.vertex_count().into());
    put(
        "phenotype",
        serde_json::to_value(&s.meta.phenotype).unwrap_or_default(),
    );
    put(
        "pose_angles_deg",
        serde_json::to_value(&s.meta.pose.bones).unwrap_or_default(),
    );
    put("pose_rejections", s.meta.pose_rejections.into());
    put(
        "augment",
        serde_json::to_value(&s.meta.augment).unwrap_or_default(),
    );
    put(
        "joints",
        serde_json::to_value(joints_map(s)).unwrap_or_default(),
    );
    if let Some(c) = &s.meta.clothes {
        put("clothes", c.clone().into());
    }
    if !s.meta.garment_depth_mm.is_empty() {
        put(
            "garment_depth_mm",
            serde_json::to_value(&s.meta.garment_depth_mm).unwrap_or_default(),
        );
    }
    if !s.meta.hidden_landmarks.is_empty() {
        put(
            "hidden_landmarks",
            serde_json::to_value(&s.meta.hidden_landmarks).unwrap_or_default(),
        );
    }
    SampleMeta {
        stem: stem(s.meta.index),
        subject: Some(s.meta.subject.clone()),
        pose: Some(s.meta.pose.family.name().to_string()),
        split: None,
        extra,
    }
}

/// Make samples `0..count` with `seed` and write them into `dir` (created when missing),
/// using `threads` worker threads (0 = rayon's default). `progress` is called with the number
/// of samples done after each one. The files are byte-identical for the same seed, options
/// and count whatever the number of threads.
///
/// # Errors
/// [`Error::Option`] when `dir` holds files and `force` is false; I/O errors naming the file;
/// the first sample that fails.
pub fn write_dataset(
    dir: &Path,
    gen: &Generator,
    seed: u64,
    count: u64,
    threads: usize,
    force: bool,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<DatasetSummary> {
    gen.check()?;
    let t0 = std::time::Instant::now();
    if dir.exists() {
        let non_empty = std::fs::read_dir(dir)
            .map_err(|e| Error::io(dir, e))?
            .next()
            .is_some();
        if non_empty && !force {
            return Err(Error::option(
                "--out",
                format!(
                    "{} is not empty; choose a new directory or pass --force to overwrite the samples in it",
                    dir.display()
                ),
            ));
        }
    } else {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    let done = AtomicU64::new(0);
    let run = || -> Result<Vec<(SampleMeta, usize, u32, f64)>> {
        (0..count)
            .into_par_iter()
            .map(|i| {
                let s = gen.sample(seed, i)?;
                write_sample(dir, &s, force)?;
                let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                progress(n);
                Ok((
                    sample_meta(&s),
                    s.mesh.vertex_count(),
                    s.meta.pose_rejections,
                    crate::generator::landmark_self_check(&s),
                ))
            })
            .collect()
    };
    let rows = if threads > 0 {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| Error::option("--threads", e.to_string()))?
            .install(run)?
    } else {
        run()?
    };
    let mut meta = DatasetMeta {
        name: Some(format!("bodymark-synth seed {seed}")),
        samples: Vec::with_capacity(rows.len()),
        source: Some(
            "bodymark synth: synthetic bodies from the CC0 MakeHuman/MPFB2 assets shipped in \
             anny==0.6.2 (shape calibration and skinning weights Apache-2.0, NAVER Corp.); \
             the generated data is free to use (CC0)"
                .to_string(),
        ),
        extra: BTreeMap::new(),
    };
    meta.extra.insert("seed".into(), seed.into());
    meta.extra.insert("count".into(), count.into());
    meta.extra.insert(
        "options".into(),
        serde_json::to_value(gen.options()).unwrap_or_default(),
    );
    meta.extra.insert(
        "generator".into(),
        format!("bodymark-synth {}", env!("CARGO_PKG_VERSION")).into(),
    );
    let mut summary = DatasetSummary {
        count,
        vertices: 0,
        pose_rejections: 0,
        max_landmark_offset: 0.0,
        seconds: 0.0,
    };
    for (sm, nv, rej, off) in rows {
        meta.samples.push(sm);
        summary.vertices += nv as u64;
        summary.pose_rejections += rej as u64;
        summary.max_landmark_offset = summary.max_landmark_offset.max(off);
    }
    write_json(&dir.join("dataset.json"), &meta, force)?;
    summary.seconds = t0.elapsed().as_secs_f64();
    Ok(summary)
}
