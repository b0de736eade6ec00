//! `segment` and `align`: the 14 body parts, the body frame and the documents they write.

use anyhow::Context;
use bodymark_data::catalog::{PARTS14, PARTS8};
use bodymark_data::format::PartsFile;
use bodymark_mesh::Mesh;
use bodymark_segment::{Segmentation, Segmenter};
use std::path::Path;

/// Load the segmenter: a model file or the built-in one, with an optional working size and the
/// frame refinement on or off.
///
/// # Errors
/// An unreadable model file.
pub fn load_segmenter(
    model: Option<&Path>,
    working: Option<u32>,
    refine: bool,
) -> anyhow::Result<Segmenter> {
    let mut seg = match model {
        Some(p) => Segmenter::read(p)?,
        None => Segmenter::default_model().context("the built-in segmentation model")?,
    };
    let mut o = seg.options().clone();
    if let Some(n) = working {
        o.working_vertices = n as usize;
    }
    o.refine_frame = refine;
    seg.set_options(o);
    Ok(seg)
}

/// The frame/skeleton/confidence document of a segmentation (`segment --frame`, `align
/// --frame`); `mesh` is the mesh's file name.
pub fn frame_json(r: &Segmentation, mesh: &str) -> serde_json::Value {
    let (rot, t) = r.frame.aligning_transform();
    let rows = [rot.row(0), rot.row(1), rot.row(2)].map(|v| v.to_array());
    serde_json::json!({
        "mesh": mesh,
        "frame": r.frame,
        "aligning_transform": {
            "note": "p' = R p + t moves the body into its frame: +X = subject's left, -Y = front, +Z = up, origin at the hips",
            "rotation_rows": rows,
            "translation": t.to_array(),
        },
        "confidence": r.confidence,
        "warnings": r.warnings,
        "warning_messages": r.warnings.iter().map(|w| w.to_string()).collect::<Vec<_>>(),
        "skeleton": r.skeleton,
        "timings": r.timings,
    })
}

/// The `.parts.json` document of a segmentation: the 14 parts, or the 8 symmetric labels
/// when `parts8`.
pub fn parts_file(r: &Segmentation, mesh: &str, parts8: bool) -> PartsFile {
    let (names, labels): (&[&str], &[i32]) = if parts8 {
        (&PARTS8, &r.parts8)
    } else {
        (&PARTS14, &r.parts14)
    };
    PartsFile {
        mesh: mesh.to_string(),
        parts: names.iter().map(|s| s.to_string()).collect(),
        labels: labels.to_vec(),
    }
}

/// `mesh` moved into its body frame (+X = subject's left, −Y = front, +Z = up, origin between
/// the hips), units kept.
pub fn aligned(mesh: &Mesh, r: &Segmentation) -> Mesh {
    let (rot, t) = r.frame.aligning_transform();
    let mut out = mesh.clone();
    out.transform(rot, t);
    out
}
