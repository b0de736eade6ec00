//! `bodymark convert`: between mesh formats, optionally repairing, resampling and rescaling.

use super::Global;
use anyhow::{bail, Context};
use bodymark_mesh::io::{self, Encoding, Format, PlyExtras};
use bodymark_mesh::repair::{repair, RepairOptions};
use bodymark_mesh::simplify::{simplify, SimplifyOptions};
use bodymark_mesh::subdivide::subdivide_to;
use bodymark_mesh::{orient, Mesh, Units};
use std::path::{Path, PathBuf};

/// Arguments of `bodymark convert`.
///
/// Reads IN (.ply, .obj, .off, .stl, optionally .gz), and writes OUT in the format of its
/// extension (.ply binary, .obj, .off, .stl binary). With --repair, coincident vertices are
/// merged, spike vertices moved back onto the surface, degenerate and duplicate faces
/// dropped, non-manifold edges and vertices split, orientation made consistent and outward,
/// small and far components (debris) and unused vertices removed; every change is counted on
/// stderr.
/// With --vertices N the mesh is simplified (or subdivided, then simplified) to about N
/// vertices; the kept vertices are vertices of the input. OUT is never IN, and an existing
/// OUT is only replaced with --force.
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:\n  \
    bodymark convert scan.stl scan.ply --repair\n  \
    bodymark convert scan.ply scan_2k.ply --repair --vertices 2048\n  \
    bodymark convert scan.obj scan_m.ply --to-units m")]
pub struct Args {
    /// The mesh to read.
    #[arg(value_name = "IN")]
    pub input: PathBuf,
    /// The file to write; its extension picks the format (.ply, .obj, .off, .stl).
    #[arg(value_name = "OUT")]
    pub output: PathBuf,
    /// Repair the mesh before writing: merge coincident vertices (within 1e-4 of the median
    /// edge length), move spike vertices back to their neighbours, drop degenerate and
    /// duplicate faces, split non-manifold edges and vertices, orient the faces consistently
    /// outward, remove small and far components (debris) and unused vertices. Each change is
    /// counted in one line on stderr.
    #[arg(long)]
    pub repair: bool,
    /// With --repair: remove components smaller than this fraction of the total area.
    #[arg(
        long,
        value_name = "FRACTION",
        default_value_t = 0.01,
        requires = "repair"
    )]
    pub min_component_area: f64,
    /// With --repair: keep only the largest component.
    #[arg(long, requires = "repair")]
    pub largest_only: bool,
    /// With --repair: leave spike vertices where they are and keep components far from the
    /// body (only the other repairs are made).
    #[arg(long, requires = "repair")]
    pub keep_outliers: bool,
    /// Resample to about N vertices (simplify a finer mesh; subdivide, then simplify, a
    /// coarser one).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(4..))]
    pub vertices: Option<u64>,
    /// With --vertices: seed for a randomised (but reproducible) choice of the kept vertices,
    /// giving a different triangulation per seed.
    #[arg(long, value_name = "SEED", requires = "vertices")]
    pub seed: Option<u64>,
    /// The input's length unit (m, cm, mm, in) [default: guessed from the body's height].
    #[arg(long, value_name = "UNIT")]
    pub units: Option<Units>,
    /// Rescale the coordinates to this unit (m, cm, mm, in).
    #[arg(long, value_name = "UNIT")]
    pub to_units: Option<Units>,
    /// Write text instead of binary (PLY and STL).
    #[arg(long)]
    pub ascii: bool,
    /// Write PLY positions as 32-bit floats instead of doubles (half the size).
    #[arg(long)]
    pub float: bool,
    /// Replace OUT if it exists.
    #[arg(long)]
    pub force: bool,
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}

/// Resample to about `n` vertices.
pub fn resample(mesh: &Mesh, n: usize, seed: Option<u64>) -> anyhow::Result<Mesh> {
    let opts = SimplifyOptions {
        seed,
        ..Default::default()
    };
    let fine = if mesh.vertex_count() < n {
        subdivide_to(mesh, n)
            .context("cannot subdivide the mesh")?
            .mesh
    } else {
        mesh.clone()
    };
    if fine.vertex_count() <= n {
        return Ok(fine);
    }
    Ok(simplify(&fine, n, &opts)
        .context("cannot simplify the mesh")?
        .mesh)
}

/// Run `bodymark convert`.
pub fn run(args: Args, g: &Global) -> anyhow::Result<()> {
    let format = Format::from_path(&args.output).with_context(|| {
        format!(
            "{}: cannot tell the output format from the extension; use .ply, .obj, .off or .stl",
            args.output.display()
        )
    })?;
    if args
        .output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gz"))
    {
        bail!(
            "{}: compressed output is not supported; write .{} and compress it afterwards",
            args.output.display(),
            format.extension()
        );
    }
    if same_file(&args.input, &args.output) {
        bail!(
            "{} is the input file; choose another output name (convert never writes over its input)",
            args.output.display()
        );
    }
    if args.output.exists() && !args.force {
        bail!(
            "{} exists; add --force to replace it",
            args.output.display()
        );
    }
    if !(0.0..1.0).contains(&args.min_component_area) {
        bail!(
            "--min-component-area {}: use a fraction from 0 (keep all) to below 1",
            args.min_component_area
        );
    }
    let mut mesh = match io::read_scan(&args.input)
        .with_context(|| format!("cannot read the mesh {}", args.input.display()))?
    {
        io::Scan::Mesh(mesh, info) => {
            log::info!(
                "read {}: {} vertices, {} faces ({} {:?})",
                args.input.display(),
                mesh.vertex_count(),
                mesh.face_count(),
                info.format,
                info.encoding
            );
            for s in &info.skipped {
                log::info!("not kept from {}: {s}", args.input.display());
            }
            mesh
        }
        // A point cloud becomes the surface every command works on.
        io::Scan::Cloud(points, info) => {
            let scan = bodymark_api::scan::Scan::from_cloud_file(points, info, &args.input)?;
            let label = args.input.display();
            if !g.quiet {
                eprintln!(
                    "{label}: a point cloud of {} points; writing the surface made from it ({} vertices)",
                    scan.cloud.as_ref().map_or(0, |c| c.points.positions.len()),
                    scan.mesh.vertex_count()
                );
            }
            scan.mesh
        }
    };
    if args.repair {
        let opts = RepairOptions {
            min_component_area: args.min_component_area,
            keep_largest_only: args.largest_only,
            relocate_spikes: !args.keep_outliers,
            remove_far_components: !args.keep_outliers,
            ..Default::default()
        };
        let (fixed, report) = repair(mesh, &opts)
            .with_context(|| format!("cannot repair {}", args.input.display()))?;
        mesh = fixed;
        let lines = report.lines();
        if lines.is_empty() {
            log::info!("repair: nothing to fix");
        } else {
            for l in lines {
                log::warn!("repair: {l}");
            }
            log::warn!(
                "repair: {} → {} vertices, {} → {} faces",
                report.input_vertices,
                report.output_vertices,
                report.input_faces,
                report.output_faces
            );
        }
        if report.boundary_loops > 0 {
            log::warn!(
                "repair: {} hole(s) remain (not filled), longest rim {:.4}",
                report.boundary_loops,
                report.boundary_loop_lengths[0]
            );
        }
    }
    if let Some(to) = args.to_units {
        if to == Units::Unknown {
            bail!("--to-units must be m, cm, mm or in");
        }
        let from = match args.units {
            Some(u) => u,
            None => {
                let up = orient::guess_up(&mesh);
                let u = orient::guess_units(&mesh, up.axis);
                if u.units == Units::Unknown || u.confidence < 0.5 {
                    bail!(
                        "cannot tell the input's units ({}); give them with --units",
                        u.reason
                    );
                }
                log::warn!(
                    "input units guessed as {} (confidence {:.2}: {}); give --units to be sure",
                    u.units,
                    u.confidence,
                    u.reason
                );
                u.units
            }
        };
        if from == Units::Unknown {
            bail!("--units unknown cannot be rescaled; give m, cm, mm or in");
        }
        let s = from.to_metres().expect("known") / to.to_metres().expect("known");
        mesh.scale(s);
        log::info!("rescaled from {from} to {to} (× {s})");
    }
    if let Some(n) = args.vertices {
        let n = usize::try_from(n).context("--vertices is too large")?;
        let before = mesh.vertex_count();
        mesh = resample(&mesh, n, args.seed)?;
        log::info!("resampled {before} → {} vertices", mesh.vertex_count());
    }
    let dropped: Vec<&str> = match format {
        Format::Obj => [(mesh.labels.is_some(), "labels")].to_vec(),
        Format::Off => [
            (mesh.labels.is_some(), "labels"),
            (mesh.normals.is_some(), "normals"),
        ]
        .to_vec(),
        Format::Stl => [
            (mesh.labels.is_some(), "labels"),
            (mesh.normals.is_some(), "normals"),
            (mesh.colors.is_some(), "colours"),
        ]
        .to_vec(),
        Format::Ply => Vec::new(),
    }
    .into_iter()
    .filter(|d| d.0)
    .map(|d| d.1)
    .collect();
    if !dropped.is_empty() {
        log::warn!(
            "{} cannot store per-vertex {}; they are not written",
            format,
            dropped.join(" or ")
        );
    }
    let out = &args.output;
    match format {
        Format::Ply => {
            let extras = PlyExtras {
                encoding: if args.ascii {
                    Encoding::Ascii
                } else {
                    Encoding::BinaryLittleEndian
                },
                double_precision: !args.float,
                ..Default::default()
            };
            io::write_ply(out, &mesh, &extras)
        }
        Format::Stl => io::write_stl(out, &mesh, args.ascii),
        _ => io::write(out, &mesh),
    }
    .with_context(|| format!("cannot write {}", out.display()))?;
    if !g.quiet {
        outln!(
            "wrote {}: {} vertices, {} faces",
            out.display(),
            mesh.vertex_count(),
            mesh.face_count()
        );
    }
    Ok(())
}
