//! `bodymark fit`: the body model fitted to a scan (issue 16).

use super::Global;
use anyhow::{bail, Context};
use bodymark_data::format::{self, LandmarkFile};
use bodymark_fit::{FitOptions, Fitter};
use bodymark_mesh::{Mesh, Units};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `bodymark fit`.
///
/// Fits the MakeHuman body model (the one `bodymark synth` uses) to MESH: shape (phenotype
/// and 14 local proportions), pose (20 joint rotations inside their range of motion), global
/// scale and translation, then per-vertex offsets for the detail the blend shapes miss. The
/// fit starts from the default detector's landmarks and body frame (or from --landmarks),
/// and matches the surface both ways with a robust kernel and trimming, so holes and debris
/// do not pull it. Writes the fitted body in the model's 13,348-vertex skin topology — a
/// closed person-specific body with the scan's units and placement — and, with --params,
/// its parameters, residuals, the 44 landmarks read off the fitted body and the dense
/// correspondence (the fitted-body vertex of every scan vertex). A mesh that is not a body
/// is refused, not fitted.
///
/// Needs the CC0 body assets (scripts/fetch-assets.sh, or $BODYMARK_ASSETS).
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:\n  \
    bodymark fit scan.ply -o scan.fitted.ply --params scan.fit.json --render scan-fit.png\n  \
    bodymark fit scans/ --out fitted/\n  \
    bodymark detect scan.ply --method fit   # the landmarks of the fitted body")]
pub struct Args {
    /// A mesh (.ply .obj .off .stl, optionally .gz), or a directory of meshes.
    pub input: PathBuf,
    /// The fitted body [default: MESH_STEM.fitted.ply beside the mesh].
    #[arg(short, long, value_name = "FITTED.ply")]
    pub output: Option<PathBuf>,
    /// Output directory for a directory of meshes: STEM.fitted.ply and STEM.fit.json each.
    #[arg(long = "out", value_name = "DIR")]
    pub out_dir: Option<PathBuf>,
    /// Also write the parameters, residuals, landmarks and correspondence (JSON).
    #[arg(long, value_name = "OUT.json")]
    pub params: Option<PathBuf>,
    /// Start from these landmarks (a .landmarks.json) instead of the default detector's.
    #[arg(long, value_name = "L")]
    pub landmarks: Option<PathBuf>,
    /// Units of the mesh coordinates: m, cm, mm, in [default: guessed from the body's height].
    #[arg(long, value_name = "U")]
    pub units: Option<Units>,
    /// Shape and pose only: no per-vertex offsets.
    #[arg(long)]
    pub no_offsets: bool,
    /// Draw the scan and the fitted body coloured by its distance to the scan (front, side,
    /// back) into this PNG (one mesh only).
    #[arg(long, value_name = "OUT.png")]
    pub render: Option<PathBuf>,
    /// Height in pixels of each view of --render.
    #[arg(long, value_name = "PX", default_value_t = 700, value_parser = clap::value_parser!(u32).range(200..=4000))]
    pub size: u32,
    /// Replace output files that exist.
    #[arg(long)]
    pub force: bool,
}

pub(crate) use bodymark_api::fit::fitter;

/// One mesh fitted: the scan and its fit.
pub(crate) struct FitOne {
    pub mesh: Mesh,
    pub one: bodymark_api::fit::FitOne,
}

pub(crate) fn fit_one(
    fitter: &Fitter,
    path: &Path,
    landmarks: Option<&Path>,
    units: Option<Units>,
    opts: &FitOptions,
) -> anyhow::Result<FitOne> {
    let mesh = bodymark_api::scan::read(path)?.mesh;
    let lf = landmarks.map(LandmarkFile::read).transpose()?;
    let lp = landmarks.map(|p| p.display().to_string());
    let one = bodymark_api::fit::fit(
        fitter,
        &mesh,
        &path.display().to_string(),
        lf.as_ref().zip(lp.as_deref()),
        units,
        opts,
    )?;
    Ok(FitOne { mesh, one })
}

/// The parameters file.
fn params_json(fitter: &Fitter, path: &Path, f: &FitOne) -> serde_json::Value {
    bodymark_api::fit::params_json(fitter, &f.mesh, &super::segment::file_name(path), &f.one)
}

fn render(f: &FitOne, title: &str, out: &Path, size: u32, force: bool) -> anyhow::Result<()> {
    use bodymark_render::{Coloring, Image, Marker, MarkerStyle, RenderOptions, Renderer, View};
    let (up, front) = f.one.fit.frame;
    let opts = |t: String| RenderOptions {
        views: vec![View::Front, View::Left, View::Back],
        width: (size * 4 / 5).max(80),
        height: size,
        up: Some(up),
        front: Some(front),
        title: Some(t),
        ..Default::default()
    };
    let markers: Vec<Marker> = f
        .one
        .fit
        .landmarks
        .iter()
        .map(|d| Marker {
            label: d.name.to_string(),
            position: d.position,
            color: [200, 40, 40],
            style: MarkerStyle::Dot,
        })
        .collect();
    let scan = Renderer::new(
        &f.mesh,
        &Coloring::default(),
        &opts(format!("{title}: scan and fitted landmarks")),
    )?
    .render(&markers)?;
    let bvh = bodymark_mesh::bvh::Bvh::new(&f.mesh);
    let mm = f.one.units.to_metres().unwrap_or(1.0) * 1000.0;
    let values: Vec<f64> = f
        .one
        .fit
        .fitted
        .mesh
        .positions
        .iter()
        .map(|&x| bvh.closest_point(x).distance * mm)
        .collect();
    let body = Renderer::new(
        &f.one.fit.fitted.mesh,
        &Coloring::Scalar {
            values,
            range: Some((0.0, 20.0)),
            label: "distance to the scan (mm)".into(),
        },
        &opts(format!("{title}: fitted body")),
    )?
    .render(&[])?;
    let image = Image::vstack(&[scan, body], [255, 255, 255]);
    format::write_bytes(out, &image.to_png()?, force)?;
    Ok(())
}

fn fitted_path(input: &Path) -> PathBuf {
    let stem = super::output::mesh_file_stem(input);
    input.with_file_name(format!("{stem}.fitted.ply"))
}

fn write_outputs(
    fitter: &Fitter,
    path: &Path,
    f: &FitOne,
    out: &Path,
    params: Option<&Path>,
    force: bool,
) -> anyhow::Result<()> {
    let fmt = bodymark_mesh::io::Format::from_path(out).with_context(|| {
        format!(
            "{}: cannot tell the mesh format from the extension; use .ply, .obj, .off or .stl",
            out.display()
        )
    })?;
    let bytes = bodymark_mesh::io::encode(&f.one.fit.fitted.mesh, fmt)?;
    format::write_bytes(out, &bytes, force)?;
    if let Some(p) = params {
        let v = params_json(fitter, path, f);
        format::write_bytes(p, serde_json::to_string(&v)?.as_bytes(), force)?;
    }
    Ok(())
}

/// Run `bodymark fit`.
pub fn run(args: Args, g: &Global) -> anyhow::Result<()> {
    let opts = FitOptions {
        offsets: !args.no_offsets,
        ..Default::default()
    };
    if args.input.is_dir() {
        return run_directory(&args, &opts, g);
    }
    let out = args
        .output
        .clone()
        .unwrap_or_else(|| fitted_path(&args.input));
    for p in [Some(&out), args.params.as_ref(), args.render.as_ref()]
        .into_iter()
        .flatten()
    {
        if *p == args.input {
            bail!("{}: the output would replace the mesh", p.display());
        }
        format::check_output(p, args.force)?;
    }
    if bodymark_mesh::io::Format::from_path(&out).is_none() {
        bail!(
            "{}: cannot tell the mesh format from the extension; use .ply, .obj, .off or .stl",
            out.display()
        );
    }
    let fitter = fitter()?;
    let f = fit_one(
        fitter,
        &args.input,
        args.landmarks.as_deref(),
        args.units,
        &opts,
    )?;
    write_outputs(
        fitter,
        &args.input,
        &f,
        &out,
        args.params.as_deref(),
        args.force,
    )?;
    if let Some(r) = &args.render {
        let title = args
            .input
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        render(&f, &title, r, args.size, args.force)?;
    }
    if !g.quiet {
        for w in &f.one.fit.warnings {
            eprintln!("warning: {w}");
        }
        let r = &f.one.fit.fitted.residuals;
        eprintln!(
            "{}: fitted in {:.1} s; scan to body {:.1} mm mean ({:.1} median, {:.1} p95), body to scan {:.1} mm, {:.0}% of the body over holes -> {}",
            args.input.display(),
            f.one.seconds,
            r.scan_to_body_mean_mm,
            r.scan_to_body_median_mm,
            r.scan_to_body_p95_mm,
            r.body_to_scan_mean_mm,
            r.body_uncovered * 100.0,
            out.display()
        );
    }
    Ok(())
}

fn run_directory(args: &Args, opts: &FitOptions, g: &Global) -> anyhow::Result<()> {
    let Some(out_dir) = args.out_dir.clone().or_else(|| args.output.clone()) else {
        bail!(
            "{} is a directory: pass --out DIR for the fitted bodies",
            args.input.display()
        );
    };
    if args.render.is_some() || args.params.is_some() {
        bail!("--render and --params take one mesh; a directory writes STEM.fit.json beside each fitted body");
    }
    if out_dir.canonicalize().ok() == args.input.canonicalize().ok() {
        bail!(
            "{}: choose an --out other than the input directory",
            out_dir.display()
        );
    }
    std::fs::create_dir_all(&out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let listing = bodymark_data::dataset::list_meshes(&args.input)?;
    let fitter = fitter()?;
    let mut failed: Vec<(PathBuf, String)> = Vec::new();
    let mut done = 0usize;
    let t = Instant::now();
    for entry in &listing.meshes {
        let path = &entry.path;
        let stem = &entry.output_stem;
        let out = out_dir.join(format!("{stem}.fitted.ply"));
        let params = out_dir.join(format!("{stem}.fit.json"));
        if (out.exists() || params.exists()) && !args.force {
            failed.push((
                path.clone(),
                format!("{} exists (pass --force to replace it)", out.display()),
            ));
            continue;
        }
        let lm = args
            .landmarks
            .as_ref()
            .map(|d| d.join(format!("{stem}.landmarks.json")));
        let r = fit_one(fitter, path, lm.as_deref(), args.units, opts)
            .and_then(|f| write_outputs(fitter, path, &f, &out, Some(&params), args.force));
        match r {
            Ok(()) => done += 1,
            Err(e) => failed.push((path.clone(), format!("{e:#}"))),
        }
    }
    if !g.quiet {
        eprintln!(
            "fitted {done} of {} meshes into {} in {:.1} s",
            listing.meshes.len(),
            out_dir.display(),
            t.elapsed().as_secs_f64()
        );
    }
    super::output::batch_result(&failed, listing.meshes.len())
}
