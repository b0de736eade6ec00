//! `bodymark view`: one self-contained HTML page per mesh, an interactive 3D viewer and
//! landmark editor that works offline from `file://`.
//!
//! The page embeds three.js (the npm package `three` 0.170.0, MIT, vendored in
//! `vendor/three-0.170.0/` with its licence), the viewer's own script and style
//! (`assets/`), and the data: the display mesh as base64 little-endian arrays (decimated above
//! [`ViewOptions::display_faces`], each kept vertex mapped to its index in the full mesh so
//! that landmarks are placed on the full surface), the body frame, landmarks, ground truth,
//! parts and measurements as JSON. Nothing is fetched at view time. [`index_page`] lists a
//! dataset's pages with thumbnails and errors, sortable.

use base64::Engine as _;
use bodymark_data::catalog::{self, Side};
use bodymark_data::format::{LandmarkFile, MeasurementFile, PartsFile};
use bodymark_mesh::{DVec3, Mesh, Units};
use serde_json::json;

const TEMPLATE: &str = include_str!("../assets/viewer.html");
const SCRIPT: &str = include_str!("../assets/viewer.js");
const STYLE: &str = include_str!("../assets/viewer.css");
const THREE: &str = include_str!("../vendor/three-0.170.0/three.module.min.js");
/// The three.js version embedded in every page.
pub const THREE_VERSION: &str = "0.170.0";

/// Errors of the viewer.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An input that does not fit the mesh (parts of another vertex count, …).
    #[error("{0}")]
    Input(String),
    /// The display mesh could not be made.
    #[error("cannot decimate the mesh for display: {0}")]
    Decimate(#[from] bodymark_mesh::Error),
}

/// What a page shows beside the mesh.
#[derive(Debug, Clone, Default)]
pub struct ViewInput<'a> {
    /// The mesh's file name (the page title, and the name the saved landmarks record).
    pub name: String,
    /// The stem the saved file takes (`STEM.landmarks.json`).
    pub stem: String,
    /// The mesh's units.
    pub units: Units,
    /// Landmarks to show and edit.
    pub landmarks: Option<&'a LandmarkFile>,
    /// Ground truth, drawn with error lines.
    pub truth: Option<&'a LandmarkFile>,
    /// Part labels of the mesh's vertices.
    pub parts: Option<&'a PartsFile>,
    /// Measurements, drawn as tapes and rulers.
    pub measurements: Option<&'a MeasurementFile>,
    /// The body frame (up, front) for the view buttons; `None`: guessed from the mesh.
    pub frame: Option<(DVec3, DVec3)>,
}

/// How a page is made.
#[derive(Debug, Clone)]
pub struct ViewOptions {
    /// Above this many faces the display mesh is decimated (landmarks stay on the full
    /// surface: the kept vertices are the full mesh's own).
    pub display_faces: usize,
}

impl Default for ViewOptions {
    fn default() -> Self {
        ViewOptions {
            display_faces: 400_000,
        }
    }
}

fn b64(bytes: &[u8]) -> String {
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

fn side_name(s: Side) -> &'static str {
    match s {
        Side::Left => "left",
        Side::Right => "right",
        Side::Mid => "mid",
    }
}

/// The display mesh: `mesh` itself, or a decimated copy and the full-mesh index of each of its
/// vertices.
fn display_mesh(mesh: &Mesh, max_faces: usize) -> Result<(Mesh, Option<Vec<u32>>), Error> {
    if mesh.face_count() <= max_faces.max(1000) {
        return Ok((mesh.clone(), None));
    }
    let target = (max_faces / 2).max(500);
    let s = bodymark_mesh::simplify::simplify(mesh, target, &Default::default())?;
    Ok((s.mesh, Some(s.original_vertex)))
}

/// JSON text safe inside a `<script>` element (no `</` can end it early).
fn script_safe(text: &str) -> String {
    text.replace("</", "<\\/").replace("<!--", "<\\!--")
}

/// The viewer page of `mesh`, as one HTML document.
///
/// # Errors
/// Parts whose labels do not match the vertex count, or a mesh that cannot be decimated.
pub fn page(mesh: &Mesh, input: &ViewInput, opts: &ViewOptions) -> Result<String, Error> {
    if let Some(p) = input.parts {
        if p.labels.len() != mesh.vertex_count() {
            return Err(Error::Input(format!(
                "the parts have {} labels but the mesh has {} vertices",
                p.labels.len(),
                mesh.vertex_count()
            )));
        }
    }
    let (shown, full_index) = display_mesh(mesh, opts.display_faces)?;
    let positions: Vec<u8> = shown
        .positions
        .iter()
        .flat_map(|p| p.to_array())
        .flat_map(f64::to_le_bytes)
        .collect();
    let faces: Vec<u8> = shown
        .faces
        .iter()
        .flatten()
        .flat_map(|i| i.to_le_bytes())
        .collect();
    let (up, front) = input.frame.unwrap_or_else(|| {
        let g = bodymark_mesh::orient::guess_frame(mesh);
        (g.up.axis, g.front.axis)
    });
    let parts = input.parts.map(|p| {
        let labels: Vec<u8> = (0..shown.vertex_count())
            .map(|v| {
                let full = full_index.as_ref().map_or(v, |m| m[v] as usize);
                p.labels[full].clamp(-1, 127) as i8 as u8
            })
            .collect();
        json!({
            "names": p.parts,
            "colors": p.parts.iter().map(|n| bodymark_render::part_color(n)).collect::<Vec<_>>(),
            "labels": b64(&labels),
        })
    });
    let measurements = input.measurements.map(|m| {
        m.measurements
            .iter()
            .map(|r| {
                let closed = bodymark_data::measurements::measurement(&r.name)
                    .is_some_and(|d| d.kind == bodymark_data::measurements::MeasurementKind::Girth);
                json!({"name": r.name, "value": r.value, "unit": r.unit, "closed": closed,
                       "path": r.path})
            })
            .collect::<Vec<_>>()
    });
    let catalog: Vec<serde_json::Value> = catalog::LANDMARKS
        .iter()
        .map(|d| json!({"name": d.name, "definition": d.definition, "side": side_name(d.side)}))
        .collect();
    let side = |s| bodymark_render::side_color(s);
    let data = json!({
        "name": input.name,
        "stem": input.stem,
        "units": input.units.as_str(),
        "mm_per_unit": input.units.to_metres().map(|m| m * 1000.0),
        "version": env!("CARGO_PKG_VERSION"),
        "mesh": {
            "positions": b64(&positions),
            "faces": b64(&faces),
            "full_index": full_index.as_ref().map(|m| {
                b64(&m.iter().flat_map(|i| i.to_le_bytes()).collect::<Vec<u8>>())
            }),
            "full_vertices": mesh.vertex_count(),
            "full_faces": mesh.face_count(),
            "decimated": full_index.is_some(),
        },
        "frame": {"up": up.to_array(), "front": front.to_array()},
        "landmarks": input.landmarks,
        "truth": input.truth,
        "parts": parts,
        "measurements": measurements,
        "catalog": catalog,
        "side_colors": {"left": side(Side::Left), "right": side(Side::Right), "mid": side(Side::Mid)},
    });
    let data = script_safe(&serde_json::to_string(&data).expect("JSON of plain values"));
    Ok(TEMPLATE
        .replace("{{TITLE}}", &html_escape(&input.name))
        .replace("{{VERSION}}", env!("CARGO_PKG_VERSION"))
        .replace("{{CSS}}", STYLE)
        .replace("{{JS}}", SCRIPT)
        .replace("{{DATA}}", &data)
        .replace("{{THREE}}", THREE))
}

/// Text safe in HTML.
pub fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// One sample of a dataset index.
#[derive(Debug, Clone)]
pub struct IndexEntry {
    /// The sample's stem.
    pub stem: String,
    /// Its viewer page, relative to the index.
    pub page: String,
    /// Its thumbnail (PNG), relative to the index.
    pub thumbnail: Option<String>,
    /// Mean landmark error in mm (or mesh units when unknown), from an eval report.
    pub error: Option<f64>,
    /// Landmarks scored and missed, from the report.
    pub scored: Option<(usize, usize)>,
}

/// The index page of a dataset: a sortable grid of thumbnails (worst first when errors are
/// known), each opening its viewer page.
pub fn index_page(title: &str, entries: &[IndexEntry]) -> String {
    let cards: Vec<String> = entries
        .iter()
        .map(|e| {
            let err = e
                .error
                .map(|x| format!("{x:.1} mm"))
                .unwrap_or_else(|| "—".into());
            let scored = e
                .scored
                .map(|(n, m)| format!("{n} scored, {m} missed"))
                .unwrap_or_default();
            let img = e
                .thumbnail
                .as_ref()
                .map(|t| format!("<img src=\"{}\" alt=\"{}\">", html_escape(t), html_escape(&e.stem)))
                .unwrap_or_default();
            format!(
                "<a class=\"card\" href=\"{}\" data-stem=\"{}\" data-error=\"{}\">{img}<div><b>{}</b> {err}</div><div class=\"s\">{scored}</div></a>",
                html_escape(&e.page),
                html_escape(&e.stem),
                e.error.unwrap_or(-1.0),
                html_escape(&e.stem)
            )
        })
        .collect();
    format!(
        r#"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><link rel="icon" href="data:,"><title>{t}</title>
<style>
body {{ font: 13px system-ui, sans-serif; margin: 12px; background: #f4f4f6; }}
#grid {{ display: flex; flex-wrap: wrap; gap: 10px; }}
.card {{ display: block; width: 170px; padding: 6px; background: #fff; border: 1px solid #d8d8de;
  border-radius: 6px; color: inherit; text-decoration: none; }}
.card img {{ width: 100%; }} .s {{ color: #666; font-size: 11px; }}
</style></head><body>
<h2>{t}</h2>
<p>{n} samples. Sort: <button id="worst">worst first</button> <button id="name">by name</button></p>
<div id="grid">{cards}</div>
<script>
"use strict";
const grid = document.getElementById("grid");
function sortBy(key) {{
  const cards = Array.from(grid.children);
  cards.sort((a, b) => key === "error" ? (+b.dataset.error) - (+a.dataset.error)
    : a.dataset.stem.localeCompare(b.dataset.stem));
  for (const c of cards) grid.appendChild(c);
}}
document.getElementById("worst").onclick = () => sortBy("error");
document.getElementById("name").onclick = () => sortBy("stem");
sortBy("{first}");
</script></body></html>
"#,
        t = html_escape(title),
        n = entries.len(),
        cards = cards.join("\n"),
        first = if entries.iter().any(|e| e.error.is_some()) {
            "error"
        } else {
            "stem"
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_script_cannot_end_its_element_early() {
        for (name, text) in [("three", THREE), ("viewer.js", SCRIPT)] {
            for bad in ["</script", "<!--", "<script"] {
                assert!(
                    !text.to_ascii_lowercase().contains(bad),
                    "{name} holds {bad}"
                );
            }
        }
        assert_eq!(
            script_safe(r#"{"a":"</script><!--"}"#),
            r#"{"a":"<\/script><\!--"}"#
        );
    }

    #[test]
    fn a_page_embeds_everything_and_decimates_big_meshes() {
        let mesh = bodymark_mesh::shapes::icosphere(1.0, 5); // 20,480 faces
        let lf = LandmarkFile {
            mesh: "s.ply".into(),
            units: Units::Metres,
            landmarks: vec![bodymark_data::format::LandmarkRecord {
                name: "head_top".into(),
                position: [0.0, 0.0, 1.0],
                vertex: Some(0),
                confidence: Some(0.9),
            }],
            extra: Default::default(),
        };
        let input = ViewInput {
            name: "s<1>.ply".into(),
            stem: "s".into(),
            units: Units::Metres,
            landmarks: Some(&lf),
            ..Default::default()
        };
        let full = page(&mesh, &input, &ViewOptions::default()).unwrap();
        assert!(full.contains("<title>s&lt;1&gt;.ply</title>"));
        assert!(!full.contains("{{"), "a placeholder left");
        assert!(full.contains("\"decimated\":false") && full.contains("head_top"));
        let small = page(
            &mesh,
            &input,
            &ViewOptions {
                display_faces: 4000,
            },
        )
        .unwrap();
        assert!(small.contains("\"decimated\":true"));
        assert!(
            small.len() < full.len() - 200_000,
            "{} vs {}",
            small.len(),
            full.len()
        );
        // no network reference anywhere in the page
        for s in ["http://", "https://", "src=\"//"] {
            let viewer_only = full.replace(THREE, "");
            assert!(!viewer_only.contains(s), "{s}");
        }
        let wrong = PartsFile {
            mesh: "s".into(),
            parts: vec!["head".into()],
            labels: vec![0; 3],
        };
        let bad = ViewInput {
            parts: Some(&wrong),
            ..input.clone()
        };
        assert!(page(&mesh, &bad, &ViewOptions::default()).is_err());
    }

    #[test]
    fn the_index_sorts_worst_first_when_errors_are_known() {
        let e = |s: &str, err| IndexEntry {
            stem: s.into(),
            page: format!("{s}.html"),
            thumbnail: None,
            error: err,
            scored: Some((44, 0)),
        };
        let html = index_page("set", &[e("a", Some(3.0)), e("b", Some(9.0))]);
        assert!(html.contains("sortBy(\"error\")") && html.contains("href=\"b.html\""));
        let html = index_page("set", &[e("a", None)]);
        assert!(html.contains("sortBy(\"stem\");"));
    }
}
