//! `bodymark describe`: per-vertex descriptors as CSV. Also holds the small helpers that the
//! spectral commands (`describe`, `eigen`, `geodesic`, `canonical`, `bench`) share.

use super::Global;
use anyhow::{bail, Context};
use bodymark_mesh::bvh::Bvh;
use bodymark_mesh::{io, Mesh};
use bodymark_spectral::faer::Mat;
use bodymark_spectral::geodesic_circles::{self, GeodesicCircleOptions};
use bodymark_spectral::hks::{hks, hks_times, HksOptions, TimeSamples};
use bodymark_spectral::sihks::{sihks, SihksOptions};
use bodymark_spectral::wks::{wks, WksOptions};
use bodymark_spectral::{adf, curvature, sdf, LaplaceBeltrami};
use std::path::{Path, PathBuf};

/// The descriptors `bodymark describe` computes.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum Descriptor {
    /// Heat kernel signature (Sun et al. 2009): DIMS log-spaced times, heat-trace scaled.
    Hks,
    /// Scale-invariant HKS (Bronstein & Kokkinos 2010): DIMS Fourier magnitudes.
    Sihks,
    /// Wave kernel signature (Aubry et al. 2011): DIMS energies, scaled.
    Wks,
    /// Auto-diffusion function (Gębal et al. 2009) at --times in units of 1/λ₁.
    Adf,
    /// Principal curvatures k1, k2 and 8 combinations (paper 000): 10 columns.
    Curvature,
    /// Shape diameter function (Shapira et al. 2008) at --cones degrees.
    Sdf,
    /// Geodesic-circle area distortion (paper 003) at DIMS radii 1%, 2%, … of the diameter.
    Gcircle,
}

impl Descriptor {
    fn name(self) -> &'static str {
        match self {
            Descriptor::Hks => "hks",
            Descriptor::Sihks => "sihks",
            Descriptor::Wks => "wks",
            Descriptor::Adf => "adf",
            Descriptor::Curvature => "curvature",
            Descriptor::Sdf => "sdf",
            Descriptor::Gcircle => "gcircle",
        }
    }

    fn spectral(self) -> bool {
        matches!(
            self,
            Descriptor::Hks | Descriptor::Sihks | Descriptor::Wks | Descriptor::Adf
        )
    }
}

/// Arguments of `bodymark describe`.
///
/// Computes one per-vertex descriptor of MESH and writes it as CSV: a header row naming the
/// columns (`vertex`, then e.g. `hks_0` … `hks_29`), then one row per vertex in vertex order.
/// The spectral descriptors (hks, sihks, wks, adf) use the K smallest eigenpairs of the
/// cotangent Laplace–Beltrami operator with the barycentric lumped mass (or the robust tufted
/// Laplacian with --robust). Lengths are in the mesh's own units. An existing OUT is only
/// replaced with --force.
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:\n  \
    bodymark describe body.ply --descriptor hks -o hks.csv\n  \
    bodymark describe body.ply --descriptor wks --k 200 --dims 50 -o wks.csv\n  \
    bodymark describe body.ply --descriptor sdf --cones 60,120 -o sdf.csv\n  \
    bodymark render body.ply --scalar hks.csv --column hks_3 -o hks.png")]
pub struct Args {
    /// The mesh to read (.ply, .obj, .off, .stl, optionally .gz).
    #[arg(value_name = "MESH")]
    pub input: PathBuf,
    /// Which descriptor to compute.
    #[arg(long, short = 'd', value_enum)]
    pub descriptor: Descriptor,
    /// Eigenpairs used by hks, sihks, wks and adf.
    #[arg(long, short = 'k', value_name = "N", default_value_t = 100,
          value_parser = clap::value_parser!(u64).range(2..=2000))]
    pub k: u64,
    /// Ritz tolerance of the eigensolver for hks, sihks, wks and adf (default 1e-10, about
    /// machine precision). `--eigen-tolerance 1e-7` is the faster descriptor setting of
    /// `bodymark bench` (eigenpairs then accurate to about 1e-6, residual check 1e-5).
    #[arg(long, value_name = "TOL", default_value_t = 1e-10)]
    pub eigen_tolerance: f64,
    /// Columns of hks, sihks, wks (default 30) and gcircle (default 20).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=1000))]
    pub dims: Option<u64>,
    /// adf: diffusion times in units of 1/λ₁; hks: explicit diffusion times in squared mesh
    /// units instead of the automatic range.
    #[arg(long, value_name = "T,...", value_delimiter = ',')]
    pub times: Vec<f64>,
    /// sdf: full cone apertures in degrees.
    #[arg(long, value_name = "DEG,...", value_delimiter = ',',
          default_values_t = sdf::PAPER000_CONE_ANGLES.to_vec())]
    pub cones: Vec<f64>,
    /// Use the robust (tufted intrinsic Delaunay) Laplacian of Sharp & Crane 2020, for
    /// non-manifold meshes.
    #[arg(long)]
    pub robust: bool,
    /// The CSV file to write.
    #[arg(long, short = 'o', value_name = "OUT.csv")]
    pub output: PathBuf,
    /// Replace OUT if it exists.
    #[arg(long)]
    pub force: bool,
}

/// Read a mesh, with the file name in the error.
pub(crate) fn read_mesh(path: &Path) -> anyhow::Result<Mesh> {
    let mesh =
        io::read(path).with_context(|| format!("cannot read the mesh {}", path.display()))?;
    if mesh.vertex_count() == 0 || mesh.face_count() == 0 {
        bail!("{}: the mesh has no triangles", path.display());
    }
    log::info!(
        "read {}: {} vertices, {} faces",
        path.display(),
        mesh.vertex_count(),
        mesh.face_count()
    );
    Ok(mesh)
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}

/// Refuse to write `output` over one of `inputs`, or over an existing file without `force`.
pub(crate) fn check_output(output: &Path, inputs: &[&Path], force: bool) -> anyhow::Result<()> {
    for input in inputs {
        if same_file(input, output) {
            bail!(
                "{} is an input file; choose another output name",
                output.display()
            );
        }
    }
    bodymark_data::format::check_output(output, force)?;
    Ok(())
}

/// Write `bytes` to `path` safely (see [`bodymark_data::format::write_bytes`]: atomic for a
/// file, through a FIFO or device, never replacing a file that appeared without `force`).
pub(crate) fn write_atomic(path: &Path, bytes: &[u8], force: bool) -> anyhow::Result<()> {
    bodymark_data::format::write_bytes(path, bytes, force)?;
    Ok(())
}

/// A number for a CSV cell: shortest round-trip decimal, scientific for very small or large
/// magnitudes.
pub(crate) fn fmt_num(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || (1e-4..1e15).contains(&a) || !v.is_finite() {
        if v.is_nan() {
            "nan".into()
        } else if v.is_infinite() {
            if v > 0.0 { "inf" } else { "-inf" }.into()
        } else {
            format!("{v}")
        }
    } else {
        format!("{v:e}")
    }
}

/// CSV text: a header row (`vertex` first when `with_index`), then one row per entry of
/// `rows`, each from `cell(row, column)`.
pub(crate) fn csv_table(
    columns: &[String],
    rows: usize,
    with_index: bool,
    cell: impl Fn(usize, usize) -> f64,
) -> String {
    let mut s = String::with_capacity(rows * (columns.len() + 1) * 12);
    if with_index {
        s.push_str("vertex");
        if !columns.is_empty() {
            s.push(',');
        }
    }
    s.push_str(&columns.join(","));
    s.push('\n');
    for r in 0..rows {
        if with_index {
            s.push_str(&r.to_string());
            if !columns.is_empty() {
                s.push(',');
            }
        }
        for c in 0..columns.len() {
            if c > 0 {
                s.push(',');
            }
            s.push_str(&fmt_num(cell(r, c)));
        }
        s.push('\n');
    }
    s
}

/// The Laplace–Beltrami operator of a mesh (cotangent, or tufted with `robust`).
pub(crate) fn operator(mesh: &Mesh, robust: bool, path: &Path) -> anyhow::Result<LaplaceBeltrami> {
    if robust {
        LaplaceBeltrami::robust(mesh)
            .with_context(|| format!("{}: cannot build the robust Laplacian", path.display()))
    } else {
        Ok(LaplaceBeltrami::new(mesh))
    }
}

/// Run `bodymark describe`.
pub fn run(args: Args, g: &Global) -> anyhow::Result<()> {
    check_output(&args.output, &[&args.input], args.force)?;
    if let Some(bad) = args.times.iter().find(|t| !(**t > 0.0 && t.is_finite())) {
        bail!("--times {bad}: every time must be a positive number");
    }
    if let Some(bad) = args.cones.iter().find(|a| !(**a > 0.0 && **a < 180.0)) {
        bail!("--cones {bad}: every cone angle must be between 0 and 180 degrees");
    }
    if args.descriptor == Descriptor::Sdf && args.cones.is_empty() {
        bail!("--cones: give at least one cone angle");
    }
    if !args.times.is_empty() && !matches!(args.descriptor, Descriptor::Hks | Descriptor::Adf) {
        bail!("--times applies to hks and adf only");
    }
    if args.dims.is_some()
        && !matches!(
            args.descriptor,
            Descriptor::Hks | Descriptor::Sihks | Descriptor::Wks | Descriptor::Gcircle
        )
    {
        bail!("--dims applies to hks, sihks, wks and gcircle only");
    }
    let mesh = read_mesh(&args.input)?;
    let n = mesh.vertex_count();
    let name = args.descriptor.name();
    let start = std::time::Instant::now();
    let mut lb;
    let spectrum = if args.descriptor.spectral() {
        let k = (args.k as usize).min(n);
        if !(args.eigen_tolerance > 0.0 && args.eigen_tolerance < 1e-2) {
            bail!(
                "--eigen-tolerance must be in (0, 0.01), got {}",
                args.eigen_tolerance
            );
        }
        let base = operator(&mesh, args.robust, &args.input)?;
        let tol = bodymark_spectral::eigen::EigenOptions::with_tolerance(args.eigen_tolerance);
        let options = bodymark_spectral::eigen::EigenOptions {
            tolerance: tol.tolerance,
            residual_tolerance: tol.residual_tolerance,
            ..base.options
        };
        lb = base.with_options(options);
        Some(lb.eigenpairs(k).with_context(|| {
            format!(
                "{}: cannot compute {k} Laplace–Beltrami eigenpairs",
                args.input.display()
            )
        })?)
    } else {
        None
    };
    let dims = args.dims.map(|d| d as usize);
    let (values, columns): (Mat<f64>, Vec<String>) = match args.descriptor {
        Descriptor::Hks => {
            let s = spectrum.expect("spectral");
            let times = if args.times.is_empty() {
                TimeSamples::Auto {
                    count: dims.unwrap_or(30),
                }
            } else {
                TimeSamples::Explicit(args.times.clone())
            };
            log::info!("hks times: {:?}", hks_times(s, &times));
            let m = hks(
                s,
                &HksOptions {
                    times,
                    ..Default::default()
                },
            );
            let c = numbered(name, m.ncols());
            (m, c)
        }
        Descriptor::Sihks => {
            let m = sihks(
                spectrum.expect("spectral"),
                &SihksOptions {
                    frequencies: dims.unwrap_or(30),
                    ..Default::default()
                },
            );
            let c = numbered(name, m.ncols());
            (m, c)
        }
        Descriptor::Wks => {
            let m = wks(
                spectrum.expect("spectral"),
                &WksOptions {
                    energies: dims.unwrap_or(30),
                    ..Default::default()
                },
            );
            let c = numbered(name, m.ncols());
            (m, c)
        }
        Descriptor::Adf => {
            let times = if args.times.is_empty() {
                vec![0.1, 0.25, 0.5, 1.0]
            } else {
                args.times.clone()
            };
            let m = adf::adf_multi(spectrum.expect("spectral"), &times);
            (m, numbered(name, times.len()))
        }
        Descriptor::Curvature => (
            curvature::descriptors(&mesh),
            curvature::DESCRIPTOR_NAMES
                .iter()
                .map(|s| s.to_string())
                .collect(),
        ),
        Descriptor::Sdf => {
            let bvh = Bvh::new(&mesh);
            let m = sdf::shape_diameter(&mesh, &bvh, &args.cones);
            let c = args.cones.iter().map(|a| format!("sdf_{a}")).collect();
            (m, c)
        }
        Descriptor::Gcircle => {
            let d = dims.unwrap_or(20);
            let opts = GeodesicCircleOptions {
                radii: (1..=d).map(|i| 0.01 * i as f64).collect(),
                scale: None,
            };
            let m = geodesic_circles::descriptor(&mesh, &opts).with_context(|| {
                format!(
                    "{}: cannot compute the geodesic-circle descriptor",
                    args.input.display()
                )
            })?;
            (m, numbered(name, d))
        }
    };
    if values.ncols() == 0 {
        bail!(
            "{}: the spectrum has too few non-zero eigenvalues for {name}; raise --k",
            args.input.display()
        );
    }
    let text = csv_table(&columns, n, true, |r, c| values[(r, c)]);
    write_atomic(&args.output, text.as_bytes(), args.force)?;
    if !g.quiet {
        outln!(
            "wrote {}: {name}, {} vertices × {} columns ({:.2} s)",
            args.output.display(),
            n,
            columns.len(),
            start.elapsed().as_secs_f64()
        );
    }
    Ok(())
}

/// `name_0`, `name_1`, …
fn numbered(name: &str, count: usize) -> Vec<String> {
    (0..count).map(|i| format!("{name}_{i}")).collect()
}
