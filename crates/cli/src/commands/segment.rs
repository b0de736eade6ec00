//! `bodymark segment`: the 14 body parts of a mesh, its body frame and skeleton.

use super::Global;
use anyhow::Context;
use bodymark_data::catalog::PARTS14;
use bodymark_mesh::Mesh;
use bodymark_segment::Segmentation;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Which label set to write.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum LabelSet {
    /// The 14 segments, left and right apart.
    Parts14,
    /// The 8 symmetric labels.
    Parts8,
}

/// Arguments of `bodymark segment`.
///
/// Segments MESH (any orientation, units and triangulation) into head, torso and the left and
/// right upper arm, forearm, hand, thigh, shank and foot, and finds its body frame (up, front,
/// subject's left) from the kinematic skeleton. Writes per-vertex labels as a .parts.json
/// file; warnings (no feet, merged limbs, feet that disagree, not a body) go to stderr.
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:\n  \
    bodymark segment scan.ply -o scan.parts.json --render scan-parts.png\n  \
    bodymark segment scan.ply --frame scan.frame.json --labels parts8\n  \
    bodymark --threads 1 segment body.ply -o /tmp/b.parts.json --force --repeat 20   (timing)")]
pub struct Args {
    /// The mesh (.ply, .obj, .off, .stl, optionally gzip-compressed).
    pub mesh: PathBuf,
    /// Output labels [default: MESH_STEM.parts.json beside the mesh].
    #[arg(short, long, value_name = "OUT.parts.json")]
    pub output: Option<PathBuf>,
    /// Label set to write.
    #[arg(long, value_enum, default_value = "parts14")]
    pub labels: LabelSet,
    /// Also draw the segmentation (front, side, back in the body frame) to this PNG.
    #[arg(long, value_name = "OUT.png")]
    pub render: Option<PathBuf>,
    /// Also write the scan coloured by part as a PLY (per-vertex `red green blue` and
    /// `int label`, the label indexing the parts file's list): the mesh, or a point cloud's
    /// points. MeshLab and CloudCompare show the colours; `label` is a scalar field there.
    #[arg(long, value_name = "OUT.ply")]
    pub ply: Option<PathBuf>,
    /// Height in pixels of each of the three views of --render (width 3/5 of it).
    #[arg(long, value_name = "PX", default_value_t = 600, value_parser = clap::value_parser!(u32).range(100..=4000))]
    pub size: u32,
    /// Also write the body frame, skeleton, confidence and warnings as JSON.
    #[arg(long, value_name = "OUT.json")]
    pub frame: Option<PathBuf>,
    /// A segmentation model from `bodymark train --method segment` [default: built in].
    #[arg(long, value_name = "MODEL")]
    pub model: Option<PathBuf>,
    /// Vertices of the working mesh [default: the model's, 2048].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(200..=50000))]
    pub working_vertices: Option<u32>,
    /// Keep the body frame of the boundary-curve centres (paper 000 §3.2) instead of refining
    /// it with the built-in learned correction (see reports/segment, section 1).
    #[arg(long)]
    pub no_refine: bool,
    /// Run the segmentation this many times and print the median time of each stage (the
    /// outputs are written once).
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub repeat: u32,
    /// Replace output files that exist.
    #[arg(long)]
    pub force: bool,
}

pub(crate) use bodymark_api::segment::load_segmenter;

/// Refuse to overwrite unless forced.
pub(crate) fn check_new(path: &Path, force: bool) -> anyhow::Result<()> {
    bodymark_data::format::check_output(path, force)?;
    Ok(())
}

/// Print warnings and the confidence to stderr.
pub(crate) fn report(mesh_path: &Path, r: &Segmentation, g: &Global) {
    for w in &r.warnings {
        log::warn!("{}: {w}", mesh_path.display());
    }
    if !g.quiet && (r.confidence.segmentation < 0.5 || r.confidence.frame < 0.5) {
        eprintln!(
            "warning: {}: low confidence (segmentation {:.2}, frame {:.2}); check the result",
            mesh_path.display(),
            r.confidence.segmentation,
            r.confidence.frame
        );
    }
}

/// The frame/skeleton/confidence JSON written by `--frame`.
pub(crate) fn frame_json(r: &Segmentation, mesh_path: &Path) -> serde_json::Value {
    bodymark_api::segment::frame_json(r, &file_name(mesh_path))
}

/// The file name of a path, for the documents' `mesh` field.
pub(crate) fn file_name(p: &Path) -> String {
    p.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// Draw the parts in the body frame.
pub(crate) fn render_parts(
    mesh: &Mesh,
    r: &Segmentation,
    title: &str,
    out: &Path,
    size: u32,
    force: bool,
) -> anyhow::Result<()> {
    use bodymark_render::{Coloring, RenderOptions, Renderer, View};
    let coloring = Coloring::Parts {
        labels: r.parts14.clone(),
        names: PARTS14.iter().map(|s| s.to_string()).collect(),
    };
    let opts = RenderOptions {
        views: vec![View::Front, View::Left, View::Back],
        width: (size * 3 / 5).max(60),
        height: size,
        up: Some(r.frame.up),
        front: Some(r.frame.front),
        title: Some(title.to_string()),
        ..Default::default()
    };
    let image = Renderer::new(mesh, &coloring, &opts)
        .with_context(|| format!("cannot draw {title}"))?
        .render(&[])?;
    bodymark_data::format::write_bytes(out, &image.to_png()?, force)?;
    Ok(())
}

/// The scan (a mesh, or a cloud's points) with each vertex coloured by its part
/// ([`bodymark_render::part_color`]) and labelled with its index in `file.parts`.
fn write_coloured_parts(
    scan: &bodymark_api::scan::Scan,
    file: &bodymark_data::format::PartsFile,
    out: &Path,
    force: bool,
) -> anyhow::Result<()> {
    let colours: Vec<[u8; 3]> = file
        .labels
        .iter()
        .map(
            |&l| match usize::try_from(l).ok().and_then(|i| file.parts.get(i)) {
                Some(name) => bodymark_render::part_color(name),
                None => bodymark_render::NO_DATA,
            },
        )
        .collect();
    let base = match &scan.cloud {
        Some(c) => Mesh {
            positions: c.points.positions.clone(),
            ..Default::default()
        },
        None => Mesh {
            positions: scan.mesh.positions.clone(),
            faces: scan.mesh.faces.clone(),
            ..Default::default()
        },
    };
    let extras = bodymark_mesh::io::PlyExtras {
        colors: Some(&colours),
        labels: Some(&file.labels),
        ..Default::default()
    };
    let bytes = bodymark_mesh::io::encode_ply(&base, &extras)?;
    bodymark_data::format::write_bytes(out, &bytes, force)?;
    Ok(())
}

/// Run `bodymark segment`.
pub fn run(args: Args, g: &Global) -> anyhow::Result<()> {
    let out = args
        .output
        .clone()
        .unwrap_or_else(|| bodymark_data::format::parts_path(&args.mesh));
    check_new(&out, args.force)?;
    for p in [&args.render, &args.frame, &args.ply].into_iter().flatten() {
        check_new(p, args.force)?;
    }
    let scan = bodymark_api::scan::read(&args.mesh)?;
    let mesh = &scan.mesh;
    let seg = load_segmenter(
        args.model.as_deref(),
        args.working_vertices,
        !args.no_refine,
    )?;
    let mut runs: Vec<(f64, Vec<(String, f64)>)> = Vec::new();
    let mut result = None;
    for _ in 0..args.repeat {
        let t = Instant::now();
        let r = seg
            .segment(mesh)
            .with_context(|| format!("cannot segment {}", args.mesh.display()))?;
        let total = t.elapsed().as_secs_f64();
        runs.push((
            total,
            r.timings
                .iter()
                .map(|t| (t.stage.clone(), t.seconds))
                .collect(),
        ));
        result = Some(r);
    }
    let r = result.expect("at least one run");
    report(&args.mesh, &r, g);
    let mut file = bodymark_api::segment::parts_file(
        &r,
        &file_name(&args.mesh),
        args.labels == LabelSet::Parts8,
    );
    // A point cloud's parts are given per input point.
    file.labels = scan.labels_on_points(&file.labels);
    file.write(&out, args.force)?;
    if let Some(p) = &args.frame {
        let v = frame_json(&r, &args.mesh);
        bodymark_data::format::write_json(p, &v, args.force)?;
    }
    if let Some(p) = &args.render {
        render_parts(mesh, &r, &file.mesh, p, args.size, args.force)?;
    }
    if let Some(p) = &args.ply {
        write_coloured_parts(&scan, &file, p, args.force)?;
    }
    if !g.quiet {
        outln!(
            "wrote {} ({} {}; confidence: segmentation {:.2}, frame {:.2}; {} warning{})",
            out.display(),
            file.labels.len(),
            if scan.is_cloud() {
                "points"
            } else {
                "vertices"
            },
            r.confidence.segmentation,
            r.confidence.frame,
            r.warnings.len(),
            if r.warnings.len() == 1 { "" } else { "s" }
        );
        outln!(
            "frame: up {:.3?}  front {:.3?}  left {:.3?}",
            r.frame.up.to_array(),
            r.frame.front.to_array(),
            r.frame.left.to_array()
        );
        if args.repeat > 1 {
            let median = |mut v: Vec<f64>| {
                v.sort_by(|a, b| a.total_cmp(b));
                v[v.len() / 2]
            };
            outln!(
                "timing over {} runs ({} threads), median seconds:",
                runs.len(),
                rayon::current_num_threads()
            );
            for (k, (stage, _)) in runs[0].1.iter().enumerate() {
                let m = median(
                    runs.iter()
                        .map(|r| r.1.get(k).map(|x| x.1).unwrap_or(0.0))
                        .collect(),
                );
                outln!("  {stage:<20} {m:.4}");
            }
            outln!(
                "  {:<20} {:.4}",
                "total",
                median(runs.iter().map(|r| r.0).collect())
            );
        }
    }
    Ok(())
}
