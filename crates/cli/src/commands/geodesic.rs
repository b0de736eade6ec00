//! `bodymark geodesic`: geodesic distances from one or more vertices.

use super::describe::{check_output, csv_table, read_mesh, write_atomic};
use super::Global;
use anyhow::{bail, Context};
use bodymark_spectral::geodesic::{dijkstra, fast_marching, HeatDistanceSolver, HeatOptions};
use std::path::PathBuf;

/// How `bodymark geodesic` measures distance.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// The heat method (Crane et al. 2013).
    Heat,
    /// Fast marching (first-order upwind, exact on flat meshes).
    Fmm,
    /// Shortest paths along mesh edges (an upper bound).
    Dijkstra,
}

/// Arguments of `bodymark geodesic`.
///
/// Distances along the surface of MESH from the vertex (or the nearest of the vertices) given
/// with --from, in the mesh's own units. OUT gets CSV: a header row `vertex,distance` and one
/// row per vertex; vertices not connected to a source get `inf`. An existing OUT is only
/// replaced with --force.
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:\n  \
    bodymark geodesic body.ply --from 0 -o dist.csv\n  \
    bodymark geodesic body.ply --from 10,250 --method fmm -o dist.csv\n  \
    bodymark render body.ply --scalar dist.csv -o dist.png")]
pub struct Args {
    /// The mesh to read (.ply, .obj, .off, .stl, optionally .gz).
    #[arg(value_name = "MESH")]
    pub input: PathBuf,
    /// Source vertex index (0-based); several, comma-separated, give the distance to the
    /// nearest.
    #[arg(long, value_name = "VERTEX", value_delimiter = ',', required = true)]
    pub from: Vec<u32>,
    /// The CSV file to write.
    #[arg(long, short = 'o', value_name = "OUT.csv")]
    pub output: PathBuf,
    /// Distance method.
    #[arg(long, value_enum, default_value = "heat")]
    pub method: Method,
    /// Heat method: diffusion time as a multiple of the squared mean edge length.
    #[arg(long, value_name = "F", default_value_t = 1.0)]
    pub time_factor: f64,
    /// Heat method: work on the intrinsic Delaunay triangulation (better on poor meshes).
    #[arg(long)]
    pub intrinsic_delaunay: bool,
    /// Replace OUT if it exists.
    #[arg(long)]
    pub force: bool,
}

/// Run `bodymark geodesic`.
pub fn run(args: Args, g: &Global) -> anyhow::Result<()> {
    check_output(&args.output, &[&args.input], args.force)?;
    if !(args.time_factor > 0.0 && args.time_factor.is_finite()) {
        bail!("--time-factor {}: use a positive number", args.time_factor);
    }
    let mesh = read_mesh(&args.input)?;
    let n = mesh.vertex_count();
    if let Some(bad) = args.from.iter().find(|&&v| v as usize >= n) {
        bail!(
            "--from {bad}: {} has {n} vertices, numbered 0 to {}",
            args.input.display(),
            n - 1
        );
    }
    let start = std::time::Instant::now();
    let d = match args.method {
        Method::Heat => {
            let opts = HeatOptions {
                time_factor: args.time_factor,
                intrinsic_delaunay: args.intrinsic_delaunay,
                ..Default::default()
            };
            HeatDistanceSolver::new(&mesh, opts)
                .with_context(|| {
                    format!("{}: cannot set up the heat method", args.input.display())
                })?
                .distance_from_vertices(&args.from)
        }
        Method::Fmm => fast_marching(&mesh, &args.from, f64::INFINITY),
        Method::Dijkstra => dijkstra(&mesh, &args.from),
    };
    let text = csv_table(&["distance".to_string()], n, true, |r, _| d[r]);
    write_atomic(&args.output, text.as_bytes(), args.force)?;
    if !g.quiet {
        let far = d
            .iter()
            .cloned()
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max);
        outln!(
            "wrote {}: distances from {} source(s) to {n} vertices, farthest {far:.6} ({:.2} s)",
            args.output.display(),
            args.from.len(),
            start.elapsed().as_secs_f64()
        );
    }
    Ok(())
}
