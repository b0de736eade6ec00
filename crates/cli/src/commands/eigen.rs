//! `bodymark eigen`: the smallest Laplace–Beltrami eigenpairs of a mesh.

use super::describe::{check_output, csv_table, fmt_num, operator, read_mesh, write_atomic};
use super::Global;
use anyhow::{bail, Context};
use bodymark_spectral::eigen::EigenOptions;
use std::path::PathBuf;

/// Arguments of `bodymark eigen`.
///
/// Solves `L φ = λ M φ` for the K smallest eigenvalues, with `L` the cotangent Laplacian
/// (positive semi-definite; or the robust tufted Laplacian with --robust) and `M` the
/// barycentric lumped mass, by shift-invert block Lanczos on a sparse Cholesky factorisation.
/// OUT gets the K eigenvalues in ascending order, one per line (inverse squared mesh units).
/// With --vectors, FILE gets the M-orthonormal eigenvectors as CSV: a header row `phi_0` …
/// `phi_{K-1}` and one row per vertex. Existing files are only replaced with --force.
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:\n  \
    bodymark eigen body.ply --k 100 -o values.txt\n  \
    bodymark eigen body.ply --k 50 -o values.txt --vectors vectors.csv")]
pub struct Args {
    /// The mesh to read (.ply, .obj, .off, .stl, optionally .gz).
    #[arg(value_name = "MESH")]
    pub input: PathBuf,
    /// Number of eigenpairs (at most the vertex count).
    #[arg(long, short = 'k', value_name = "N", default_value_t = 100,
          value_parser = clap::value_parser!(u64).range(1..=5000))]
    pub k: u64,
    /// Where to write the eigenvalues, one per line.
    #[arg(long, short = 'o', value_name = "OUT")]
    pub output: PathBuf,
    /// Also write the eigenvectors to this CSV file.
    #[arg(long, value_name = "FILE")]
    pub vectors: Option<PathBuf>,
    /// Use the robust (tufted intrinsic Delaunay) Laplacian of Sharp & Crane 2020.
    #[arg(long)]
    pub robust: bool,
    /// Convergence tolerance of the Lanczos iteration (relative Ritz residual).
    #[arg(long, value_name = "TOL", default_value_t = 1e-10)]
    pub tolerance: f64,
    /// Replace existing output files.
    #[arg(long)]
    pub force: bool,
}

/// Run `bodymark eigen`.
pub fn run(args: Args, g: &Global) -> anyhow::Result<()> {
    check_output(&args.output, &[&args.input], args.force)?;
    if let Some(v) = &args.vectors {
        check_output(v, &[&args.input, &args.output], args.force)?;
        if v == &args.output {
            bail!("--vectors and -o name the same file {}", v.display());
        }
    }
    if !(args.tolerance > 0.0 && args.tolerance < 1e-2) {
        bail!(
            "--tolerance {}: use a small positive number such as 1e-10",
            args.tolerance
        );
    }
    let mesh = read_mesh(&args.input)?;
    let n = mesh.vertex_count();
    let k = args.k as usize;
    if k > n {
        bail!(
            "--k {k}: {} has only {n} vertices, so at most {n} eigenpairs exist",
            args.input.display()
        );
    }
    let start = std::time::Instant::now();
    let mut lb = operator(&mesh, args.robust, &args.input)?.with_options(EigenOptions {
        tolerance: args.tolerance,
        ..Default::default()
    });
    lb.ensure_eigenpairs(k)
        .with_context(|| format!("{}: cannot compute {k} eigenpairs", args.input.display()))?;
    let seconds = start.elapsed().as_secs_f64();
    let pairs = lb.cached().expect("computed");
    let mut text = String::with_capacity(k * 24);
    for v in &pairs.values[..k] {
        text.push_str(&fmt_num(*v));
        text.push('\n');
    }
    write_atomic(&args.output, text.as_bytes(), args.force)?;
    if let Some(path) = &args.vectors {
        let cols: Vec<String> = (0..k).map(|i| format!("phi_{i}")).collect();
        let v = &pairs.vectors;
        write_atomic(
            path,
            csv_table(&cols, n, false, |r, c| v[(r, c)]).as_bytes(),
            args.force,
        )?;
    }
    if !g.quiet {
        let worst = pairs.residuals[..k].iter().cloned().fold(0.0, f64::max);
        outln!(
            "wrote {}: {k} eigenvalues from {} to {} (largest relative residual {worst:.1e}, {seconds:.2} s){}",
            args.output.display(),
            fmt_num(pairs.values[0]),
            fmt_num(pairs.values[k - 1]),
            args.vectors
                .as_ref()
                .map(|p| format!("; eigenvectors in {}", p.display()))
                .unwrap_or_default()
        );
    }
    Ok(())
}
