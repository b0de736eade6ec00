//! `bodymark align`: move a body into its own body frame.

use super::segment::{check_new, file_name, frame_json, load_segmenter, report};
use super::Global;
use anyhow::Context;
use bodymark_mesh::io::{Format, PlyExtras};
use std::path::PathBuf;

/// Arguments of `bodymark align`.
///
/// Segments MESH, finds its body frame from the kinematic skeleton (the feet give the front,
/// the torso the up direction, paper 000 §3.2) and writes the mesh moved into that frame:
/// +X = the subject's left, −Y = front, +Z = up, origin between the hips. Units are kept.
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:\n  \
    bodymark align scan.ply -o scan-aligned.ply --frame scan.frame.json\n  \
    bodymark align scan.obj -o aligned.obj --parts aligned.parts.json")]
pub struct Args {
    /// The mesh (.ply, .obj, .off, .stl, optionally gzip-compressed).
    pub mesh: PathBuf,
    /// The aligned mesh; the format follows the extension (.ply, .obj, .off, .stl).
    #[arg(short, long, value_name = "OUT.ply")]
    pub output: PathBuf,
    /// Also write the body frame, the aligning transform, skeleton, confidence and warnings
    /// (in the input's coordinates) as JSON.
    #[arg(long, value_name = "OUT.json")]
    pub frame: Option<PathBuf>,
    /// Also write the 14 part labels of the (same) vertices as a .parts.json file.
    #[arg(long, value_name = "OUT.parts.json")]
    pub parts: Option<PathBuf>,
    /// A segmentation model from `bodymark train --method segment` [default: built in].
    #[arg(long, value_name = "MODEL")]
    pub model: Option<PathBuf>,
    /// Keep the body frame of the boundary-curve centres (paper 000 §3.2) instead of refining
    /// it with the built-in learned correction (see reports/segment, section 1).
    #[arg(long)]
    pub no_refine: bool,
    /// Replace output files that exist.
    #[arg(long)]
    pub force: bool,
}

/// Run `bodymark align`.
pub fn run(args: Args, g: &Global) -> anyhow::Result<()> {
    let format = Format::from_path(&args.output).with_context(|| {
        format!(
            "{}: cannot tell the output format from the extension; use .ply, .obj, .off or .stl",
            args.output.display()
        )
    })?;
    if args.output == args.mesh {
        anyhow::bail!(
            "{}: the output is the input; write the aligned mesh to another file",
            args.output.display()
        );
    }
    check_new(&args.output, args.force)?;
    for p in [&args.frame, &args.parts].into_iter().flatten() {
        check_new(p, args.force)?;
    }
    let mesh = bodymark_api::scan::read(&args.mesh)?.mesh;
    let seg = load_segmenter(args.model.as_deref(), None, !args.no_refine)?;
    let r = seg
        .segment(&mesh)
        .with_context(|| format!("cannot align {}", args.mesh.display()))?;
    report(&args.mesh, &r, g);
    let aligned = bodymark_api::segment::aligned(&mesh, &r);
    let bytes = match format {
        Format::Ply => bodymark_mesh::io::encode_ply(
            &aligned,
            &PlyExtras {
                comments: vec![
                    "aligned by bodymark: +X = subject's left, -Y = front, +Z = up".into(),
                ],
                ..Default::default()
            },
        )?,
        f => bodymark_mesh::io::encode(&aligned, f)?,
    };
    bodymark_data::format::write_bytes(&args.output, &bytes, args.force)?;
    if let Some(p) = &args.frame {
        bodymark_data::format::write_json(p, &frame_json(&r, &args.mesh), args.force)?;
    }
    if let Some(p) = &args.parts {
        let file = bodymark_api::segment::parts_file(&r, &file_name(&args.output), false);
        file.write(p, args.force)?;
    }
    if !g.quiet {
        outln!(
            "wrote {} (up {:.3?} → +Z, front {:.3?} → −Y, left {:.3?} → +X; frame confidence {:.2})",
            args.output.display(),
            r.frame.up.to_array(),
            r.frame.front.to_array(),
            r.frame.left.to_array(),
            r.confidence.frame
        );
    }
    Ok(())
}
