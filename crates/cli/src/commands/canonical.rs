//! `bodymark canonical`: the bending-invariant canonical form of a mesh.

use super::describe::{check_output, read_mesh};
use super::Global;
use anyhow::{bail, Context};
use bodymark_mesh::io::{self, Format};
use bodymark_spectral::geodesic::HeatOptions;
use bodymark_spectral::mds::{canonical_form, CanonicalOptions, GeodesicMethod, SmacofOptions};
use std::path::PathBuf;

/// Geodesic distances used for the canonical form.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Fast marching (as paper 003).
    Fmm,
    /// The heat method.
    Heat,
}

/// Arguments of `bodymark canonical`.
///
/// Moves every vertex of MESH to a point of R³ whose Euclidean distances approximate the
/// geodesic distances on the surface (paper 003 after Elad & Kimmel 2003): geodesic distances
/// from farthest-point landmarks, classical MDS of the landmarks, SMACOF refinement, then
/// out-of-sample placement of the other vertices. The result keeps the faces, is centred and
/// turned to its principal axes (largest spread along x). OUT's extension picks the format
/// (.ply, .obj, .off, .stl); an existing OUT is only replaced with --force.
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:\n  \
    bodymark canonical body.ply -o body_canonical.ply\n  \
    bodymark canonical body.ply --landmarks 500 --method heat -o canon.obj")]
pub struct Args {
    /// The mesh to read (.ply, .obj, .off, .stl, optionally .gz).
    #[arg(value_name = "MESH")]
    pub input: PathBuf,
    /// The mesh file to write.
    #[arg(long, short = 'o', value_name = "OUT.ply")]
    pub output: PathBuf,
    /// Landmark vertices for the coarse embedding.
    #[arg(long, value_name = "N", default_value_t = 300,
          value_parser = clap::value_parser!(u64).range(4..=5000))]
    pub landmarks: u64,
    /// Largest number of SMACOF iterations on the landmarks.
    #[arg(long, value_name = "N", default_value_t = 300)]
    pub iterations: usize,
    /// Geodesic distance method.
    #[arg(long, value_enum, default_value = "fmm")]
    pub method: Method,
    /// Replace OUT if it exists.
    #[arg(long)]
    pub force: bool,
}

/// Run `bodymark canonical`.
pub fn run(args: Args, g: &Global) -> anyhow::Result<()> {
    if Format::from_path(&args.output).is_none() {
        bail!(
            "{}: cannot tell the output format from the extension; use .ply, .obj, .off or .stl",
            args.output.display()
        );
    }
    check_output(&args.output, &[&args.input], args.force)?;
    let mesh = read_mesh(&args.input)?;
    let start = std::time::Instant::now();
    let opts = CanonicalOptions {
        landmarks: args.landmarks as usize,
        smacof: SmacofOptions {
            max_iterations: args.iterations,
            ..Default::default()
        },
        method: match args.method {
            Method::Fmm => GeodesicMethod::FastMarching,
            Method::Heat => GeodesicMethod::Heat(HeatOptions::default()),
        },
        ..Default::default()
    };
    let out = canonical_form(&mesh, &opts).with_context(|| {
        format!(
            "{}: cannot compute the canonical form",
            args.input.display()
        )
    })?;
    let format = Format::from_path(&args.output).expect("checked above");
    bodymark_data::format::write_bytes(&args.output, &io::encode(&out, format)?, args.force)?;
    if !g.quiet {
        outln!(
            "wrote {}: canonical form, {} vertices, {} faces ({:.2} s)",
            args.output.display(),
            out.vertex_count(),
            out.face_count(),
            start.elapsed().as_secs_f64()
        );
    }
    Ok(())
}
