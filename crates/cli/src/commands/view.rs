//! `bodymark view`: an interactive 3D viewer and landmark editor in one offline HTML page.

use super::Global;
use anyhow::{bail, Context};
use bodymark_api::view::Sidecars;
use bodymark_data::format::{self, LandmarkFile, MeasurementFile, PartsFile};
use bodymark_mesh::{Mesh, Units};
use bodymark_view::{IndexEntry, ViewOptions};
use std::path::{Path, PathBuf};

/// Arguments of `bodymark view`.
///
/// Writes one self-contained HTML page that shows MESH in 3D (orbit with the left button, pan
/// with the right one or shift, zoom with the wheel; front, side, back and top buttons in the
/// body frame) with its landmarks, coloured by side and sized by confidence, their labels and
/// definitions; --truth adds the ground truth and error lines, --parts colours the 14 parts,
/// --measurements draws the tapes. Landmarks can be dragged over the surface, added from the
/// catalog and deleted; "Save" downloads a NAME.landmarks.json in the format `detect` writes
/// (each landmark with an `edited` flag) that `bodymark train` reads. The page works offline
/// from file:// (three.js is embedded) and requests nothing from any network.
///
/// Given a directory (a dataset), writes one page and one thumbnail per mesh into -o DIR and
/// an index.html of thumbnails with each sample's error from --report, worst first.
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:\n  \
    bodymark view scan.ply --landmarks scan.landmarks.json -o scan.html --open\n  \
    bodymark view body.ply --truth body.landmarks.json --landmarks pred/body.landmarks.json -o body.html\n  \
    bodymark view data/ --pred pred/ --report rep/ -o pages/")]
pub struct Args {
    /// A mesh (.ply .obj .off .stl, optionally .gz), or a dataset directory.
    pub input: PathBuf,
    /// The page [default: MESH_STEM.view.html beside the mesh]; for a directory, the output
    /// directory (created).
    #[arg(short, long, value_name = "OUT.html")]
    pub output: Option<PathBuf>,
    /// Landmarks to show and edit [default: MESH_STEM.landmarks.json beside the mesh, if any].
    #[arg(long, value_name = "L.json")]
    pub landmarks: Option<PathBuf>,
    /// Ground-truth landmarks, drawn with error lines to the landmarks.
    #[arg(long, value_name = "T.json")]
    pub truth: Option<PathBuf>,
    /// Part labels (.parts.json) to colour the surface.
    #[arg(long, value_name = "P.json")]
    pub parts: Option<PathBuf>,
    /// Measurements (.measurements.json) to draw as tapes and rulers.
    #[arg(long, value_name = "M.json")]
    pub measurements: Option<PathBuf>,
    /// Units of the mesh [default: the landmarks', else guessed from the body's height].
    #[arg(long, value_name = "U")]
    pub units: Option<Units>,
    /// Decimate the displayed mesh above this many faces (landmarks stay on the full surface).
    #[arg(long, value_name = "N", default_value_t = 400_000, value_parser = clap::value_parser!(u64).range(2000..))]
    pub display_faces: u64,
    /// Directory mode: predictions to show (PRED/STEM.landmarks.json); the dataset's own
    /// landmarks are the truth.
    #[arg(long, value_name = "PRED_DIR")]
    pub pred: Option<PathBuf>,
    /// Directory mode: an evaluation report (`bodymark eval --report`) for each sample's error.
    #[arg(long, value_name = "REPORT_DIR")]
    pub report: Option<PathBuf>,
    /// Open the page in the default browser.
    #[arg(long)]
    pub open: bool,
    /// Replace output files that exist.
    #[arg(long)]
    pub force: bool,
}

fn file_name(p: &Path) -> String {
    super::segment::file_name(p)
}

fn stem_of(p: &Path) -> String {
    super::output::mesh_file_stem(p)
}

fn write_page(
    mesh_path: &Path,
    side: &Sidecars,
    units: Option<Units>,
    out: &Path,
    opts: &ViewOptions,
    force: bool,
) -> anyhow::Result<Mesh> {
    let mesh = bodymark_api::scan::read(mesh_path)?.mesh;
    let html = bodymark_api::view::page(
        &mesh,
        &file_name(mesh_path),
        &stem_of(mesh_path),
        &mesh_path.display().to_string(),
        side,
        units,
        opts,
    )?;
    format::write_bytes(out, html.as_bytes(), force)?;
    Ok(mesh)
}

fn open_in_browser(page: &Path) {
    let opener = if cfg!(target_os = "macos") {
        "open"
    } else if cfg!(target_os = "windows") {
        "explorer"
    } else {
        "xdg-open"
    };
    if let Err(e) = std::process::Command::new(opener).arg(page).spawn() {
        eprintln!("warning: cannot open {} with {opener}: {e}", page.display());
    }
}

/// Run `bodymark view`.
pub fn run(args: Args, g: &Global) -> anyhow::Result<()> {
    let opts = ViewOptions {
        display_faces: args.display_faces as usize,
    };
    if args.input.is_dir() {
        return run_directory(&args, &opts, g);
    }
    if !args.input.exists() {
        bail!("{}: no such file or directory", args.input.display());
    }
    if args.pred.is_some() || args.report.is_some() {
        bail!("--pred and --report are for a dataset directory; for one mesh use --landmarks and --truth");
    }
    let out = args.output.clone().unwrap_or_else(|| {
        args.input
            .with_file_name(format!("{}.view.html", stem_of(&args.input)))
    });
    if out == args.input {
        bail!("{}: the output would replace the mesh", out.display());
    }
    format::check_output(&out, args.force)?;
    let beside = format::landmarks_path(&args.input);
    let landmarks = match &args.landmarks {
        Some(p) => Some(LandmarkFile::read(p)?),
        None if beside.is_file() => {
            if !g.quiet {
                eprintln!("landmarks: {}", beside.display());
            }
            Some(LandmarkFile::read(&beside)?)
        }
        None => None,
    };
    let side = Sidecars {
        landmarks,
        truth: args.truth.as_deref().map(LandmarkFile::read).transpose()?,
        parts: args.parts.as_deref().map(PartsFile::read).transpose()?,
        measurements: args
            .measurements
            .as_deref()
            .map(MeasurementFile::read)
            .transpose()?,
    };
    let mesh = write_page(&args.input, &side, args.units, &out, &opts, args.force)?;
    if !g.quiet {
        let size = std::fs::metadata(&out).map(|m| m.len()).unwrap_or(0);
        outln!(
            "{}: {} vertices, {} landmarks -> {} ({:.1} MB, opens offline)",
            args.input.display(),
            mesh.vertex_count(),
            side.landmarks.as_ref().map_or(0, |l| l.landmarks.len()),
            out.display(),
            size as f64 / 1e6
        );
    }
    if args.open {
        open_in_browser(&out);
    }
    Ok(())
}

/// Mean landmark error (mm when the units are known) and (scored, missed) of each sample of
/// a report's first model.
fn report_errors(
    report: &Path,
) -> anyhow::Result<std::collections::HashMap<String, (f64, usize, usize)>> {
    let r = bodymark_eval::report::Report::read(report)?;
    let mut out = std::collections::HashMap::new();
    let Some(m) = r.models.first() else {
        return Ok(out);
    };
    for s in &m.per_sample {
        let k = s.mm_per_unit().unwrap_or(1.0);
        let errs: Vec<f64> = s
            .landmarks
            .iter()
            .filter_map(|l| l.error.as_ref().map(|e| e.geodesic * k))
            .collect();
        let missed = s.landmarks.len() - errs.len();
        if !errs.is_empty() {
            let mean = errs.iter().sum::<f64>() / errs.len() as f64;
            out.insert(s.stem.clone(), (mean, errs.len(), missed));
        }
    }
    Ok(out)
}

fn run_directory(args: &Args, opts: &ViewOptions, g: &Global) -> anyhow::Result<()> {
    let Some(out_dir) = args.output.clone() else {
        bail!(
            "{} is a directory: pass -o OUT_DIR for the pages",
            args.input.display()
        );
    };
    if args.landmarks.is_some() || args.truth.is_some() || args.parts.is_some() {
        bail!("for a directory, the truth is the dataset's own landmarks and --pred names the predictions");
    }
    if out_dir.canonicalize().ok() == args.input.canonicalize().ok() {
        bail!("{}: choose an -o other than the dataset", out_dir.display());
    }
    std::fs::create_dir_all(&out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let errors = args
        .report
        .as_deref()
        .map(report_errors)
        .transpose()?
        .unwrap_or_default();
    let listing = bodymark_data::dataset::list_meshes(&args.input)?;
    let mut entries = Vec::new();
    let mut failed: Vec<(PathBuf, String)> = Vec::new();
    for m in &listing.meshes {
        let stem = &m.output_stem;
        let page = out_dir.join(format!("{stem}.html"));
        let thumb = out_dir.join(format!("{stem}.png"));
        let r = (|| -> anyhow::Result<()> {
            let truth_path = args.input.join(format!("{stem}.landmarks.json"));
            let truth = truth_path
                .is_file()
                .then(|| LandmarkFile::read(&truth_path))
                .transpose()?;
            let pred = match &args.pred {
                Some(d) => {
                    let p = d.join(format!("{stem}.landmarks.json"));
                    p.is_file().then(|| LandmarkFile::read(&p)).transpose()?
                }
                None => None,
            };
            // With predictions, the dataset's landmarks are the truth; without, they are
            // what is shown and edited.
            let (landmarks, truth) = if args.pred.is_some() {
                (pred, truth)
            } else {
                (truth, None)
            };
            let side = Sidecars {
                landmarks,
                truth,
                parts: None,
                measurements: None,
            };
            let mesh = write_page(&m.path, &side, args.units, &page, opts, args.force)?;
            let markers = side
                .landmarks
                .as_ref()
                .map(bodymark_render::markers_from_landmarks)
                .unwrap_or_default();
            let ropts = bodymark_render::RenderOptions {
                views: vec![bodymark_render::View::Front],
                width: 160,
                height: 240,
                ..Default::default()
            };
            let image = bodymark_render::Renderer::new(
                &mesh,
                &bodymark_render::Coloring::Flat(bodymark_render::DEFAULT_SURFACE),
                &ropts,
            )?
            .render(&markers)?;
            format::write_bytes(&thumb, &image.to_png()?, args.force)?;
            Ok(())
        })();
        match r {
            Ok(()) => {
                let e = errors.get(stem);
                entries.push(IndexEntry {
                    stem: stem.clone(),
                    page: format!("{stem}.html"),
                    thumbnail: Some(format!("{stem}.png")),
                    error: e.map(|x| x.0),
                    scored: e.map(|x| (x.1, x.2)),
                });
            }
            Err(e) => failed.push((m.path.clone(), format!("{e:#}"))),
        }
    }
    let index = out_dir.join("index.html");
    let title = format!("bodymark view: {}", args.input.display());
    format::write_bytes(
        &index,
        bodymark_view::index_page(&title, &entries).as_bytes(),
        args.force,
    )?;
    if !g.quiet {
        eprintln!(
            "{} pages and thumbnails -> {} (open index.html)",
            entries.len(),
            out_dir.display()
        );
    }
    if args.open {
        open_in_browser(&index);
    }
    super::output::batch_result(&failed, listing.meshes.len())
}
