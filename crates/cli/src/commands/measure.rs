//! `bodymark measure`: anthropometric measurements of a body scan (issue 15).

use super::Global;
use anyhow::{bail, Context};
use bodymark_data::format::{self, LandmarkFile, MeasurementFile};
use bodymark_mesh::{Mesh, Units};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Output formats.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// `NAME.measurements.json` (what `eval --measurements` reads).
    Json,
    /// `name,value,unit,confidence,warnings,definition`.
    Csv,
}

impl Format {
    fn suffix(self) -> &'static str {
        match self {
            Format::Json => "measurements.json",
            Format::Csv => "measurements.csv",
        }
    }
}

/// What the tapes go around.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum On {
    /// The scan itself (holes are bridged by the tape, or closed for volumes).
    #[default]
    Scan,
    /// The body model fitted to the scan (`bodymark fit`): closed and complete, for scans with
    /// holes or missing parts; landmarks and parts are the fitted body's.
    Fitted,
    /// The scan, with the landmarks and parts of the body model fitted to it and the fitted
    /// surface under the scan's holes (needs the body assets): the most accurate.
    Combined,
}

/// Arguments of `bodymark measure`.
///
/// Takes the anthropometric measurements of ISO 8559-1 / ISO 7250-1 on MESH (any units,
/// orientation and resolution; holes are fine): stature and heights, tape-measure girths of
/// plane sections around the right segment only (one thigh, the torso without the arms),
/// breadths, depths, surface lengths, body volume, surface area, the 14 segment volumes and a
/// mass estimate. Lengths are in mm, areas in m2, volumes in L, mass in kg, whatever the
/// mesh's units. Landmarks come from --landmarks or from the default detector; segments and
/// the body frame from the built-in segmenter. `bodymark methods --measurements` lists every
/// measurement with its definition.
///
/// Given a directory, measures every mesh in it into --out (one STEM.measurements.json
/// each; --landmarks then names a directory of STEM.landmarks.json), goes on past meshes
/// that fail and lists them at the end. Existing outputs are not replaced without --force.
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:\n  \
    bodymark measure scan.ply --render scan-tapes.png\n  \
    bodymark measure scan.ply --landmarks scan.landmarks.json --units mm --format csv\n  \
    bodymark measure scans/ --out sheets/")]
pub struct Args {
    /// A mesh (.ply .obj .off .stl, optionally .gz), or a directory of meshes.
    pub input: PathBuf,
    /// Output file for one mesh [default: MESH_STEM.measurements.json beside it].
    #[arg(short, long, value_name = "OUT")]
    pub output: Option<PathBuf>,
    /// Output directory for a directory of meshes (created if needed).
    #[arg(long = "out", value_name = "DIR")]
    pub out_dir: Option<PathBuf>,
    /// Output format [default: from the extension of -o, else json].
    #[arg(long, value_enum)]
    pub format: Option<Format>,
    /// Landmarks to measure from (a .landmarks.json; for a directory, a directory of them)
    /// [default: detected with the built-in model].
    #[arg(long, value_name = "L")]
    pub landmarks: Option<PathBuf>,
    /// Units of the mesh coordinates: m, cm, mm, in [default: guessed from the body's height;
    /// an error when the guess is not confident].
    #[arg(long, value_name = "U")]
    pub units: Option<Units>,
    /// Only these measurements (comma-separated names).
    #[arg(long, value_name = "LIST")]
    pub only: Option<String>,
    /// Also draw every tape and ruler on the body (front, side, back) into this PNG (one
    /// mesh only).
    #[arg(long, value_name = "OUT.png")]
    pub render: Option<PathBuf>,
    /// Height in pixels of each view of --render.
    #[arg(long, value_name = "PX", default_value_t = 900, value_parser = clap::value_parser!(u32).range(200..=4000))]
    pub size: u32,
    /// Measure the scan itself, or the body model fitted to it (needs the body assets).
    #[arg(long, value_enum, default_value_t = On::Scan)]
    pub on: On,
    /// With --on combined: measure the scan's vertices as they are. By default the scanner
    /// noise (the scan's vertex-to-vertex deviation from the fitted body beyond what a clean
    /// scan shows) is taken off first, since a tape rides on noise: 1 mm of it adds 2–4 mm to
    /// girths and 1–2% to the area. The sheet's `denoised` says how much was taken.
    #[arg(long)]
    pub keep_noise: bool,
    /// Replace output files that exist.
    #[arg(long)]
    pub force: bool,
}

impl From<On> for bodymark_api::measure::On {
    fn from(o: On) -> Self {
        match o {
            On::Scan => bodymark_api::measure::On::Scan,
            On::Fitted => bodymark_api::measure::On::Fitted,
            On::Combined => bodymark_api::measure::On::Combined,
        }
    }
}

/// One mesh measured: the scan and what [`bodymark_api::measure::measure`] gives.
pub(crate) struct Measured {
    /// The scan as read.
    pub scan: Mesh,
    /// The sheet and document.
    pub m: bodymark_api::measure::Measured,
}

impl Measured {
    /// The body the tapes went around: the fitted body, else the scan.
    fn body(&self) -> &Mesh {
        self.m.body.as_ref().unwrap_or(&self.scan)
    }
}

/// Measure one mesh.
pub(crate) fn measure_one(
    mesh_path: &Path,
    landmarks: Option<&Path>,
    units: Option<Units>,
    only: Option<&[String]>,
    on: On,
    keep_noise: bool,
) -> anyhow::Result<Measured> {
    let scan = bodymark_api::scan::read(mesh_path)?.mesh;
    let lf = landmarks.map(LandmarkFile::read).transpose()?;
    let lp = landmarks.map(|p| p.display().to_string());
    let guide = lf.as_ref().zip(lp.as_deref());
    let m = bodymark_api::measure::measure(
        &scan,
        &super::segment::file_name(mesh_path),
        &mesh_path.display().to_string(),
        guide,
        units,
        only,
        on.into(),
        !keep_noise,
    )?;
    Ok(Measured { scan, m })
}

fn csv(file: &MeasurementFile) -> String {
    let q = |s: &str| format!("\"{}\"", s.replace('"', "\"\""));
    let mut out = String::from("name,value,unit,confidence,warnings,definition\n");
    for m in &file.measurements {
        out.push_str(&format!(
            "{},{:.3},{},{:.3},{},{}\n",
            m.name,
            m.value,
            m.unit,
            m.confidence,
            q(&m.warnings.join("; ")),
            q(&m.definition)
        ));
    }
    out
}

fn write_output(
    file: &MeasurementFile,
    out: &Path,
    fmt: Format,
    force: bool,
) -> anyhow::Result<()> {
    match fmt {
        Format::Json => file.write(out, force)?,
        Format::Csv => format::write_bytes(out, csv(file).as_bytes(), force)?,
    }
    Ok(())
}

/// Draw the tapes and rulers of a measured body.
fn render(m: &Measured, title: &str, out: &Path, size: u32, force: bool) -> anyhow::Result<()> {
    let body = m.body();
    let m = &m.m;
    use bodymark_data::measurements::MeasurementKind as K;
    use bodymark_render::{Coloring, Marker, MarkerStyle, Polyline, RenderOptions, Renderer, View};
    let mut lines = Vec::new();
    let mut markers = Vec::new();
    for x in &m.sheet.measurements {
        if x.path.len() < 2 {
            continue;
        }
        let color = match x.def.kind {
            K::Girth => [20, 120, 200],
            K::Height => [120, 120, 130],
            K::Length => [230, 130, 20],
            _ => [30, 160, 90],
        };
        lines.push(Polyline {
            points: x.path.clone(),
            closed: x.closed,
            color,
        });
        // label at the path's most lateral point towards the subject's left (girths) or its
        // end (rulers)
        let left = m.up.cross(m.front);
        let at = if x.closed {
            x.path
                .iter()
                .copied()
                .max_by(|a, b| a.dot(left).total_cmp(&b.dot(left)))
                .unwrap_or(x.path[0])
        } else {
            x.path[x.path.len() - 1]
        };
        markers.push(Marker {
            label: format!("{} {:.0}", x.def.name, x.value),
            position: at,
            color,
            style: MarkerStyle::Dot,
        });
    }
    let opts = RenderOptions {
        views: vec![View::Front, View::Left, View::Back],
        width: (size * 4 / 5).max(80),
        height: size,
        up: Some(m.up),
        front: Some(m.front),
        title: Some(title.to_string()),
        ..Default::default()
    };
    let image = Renderer::new(body, &Coloring::default(), &opts)
        .with_context(|| format!("cannot draw {title}"))?
        .render_with_polylines(&markers, &lines)?;
    format::write_bytes(out, &image.to_png()?, force)?;
    Ok(())
}

/// Run `bodymark measure`.
pub fn run(args: Args, g: &Global) -> anyhow::Result<()> {
    if args.keep_noise && args.on != On::Combined {
        anyhow::bail!(
            "--keep-noise applies to --on combined only (the noise filter needs the fitted body)"
        );
    }
    let only: Option<Vec<String>> = args.only.as_ref().map(|s| {
        s.split(',')
            .map(|x| x.trim().to_string())
            .filter(|x| !x.is_empty())
            .collect()
    });
    if let Some(o) = &only {
        bodymark_api::measure::check_names(o)?;
    }
    if args.input.is_dir() {
        return run_directory(&args, only.as_deref(), g);
    }
    let fmt = args.format.unwrap_or_else(|| match &args.output {
        Some(p) if p.to_string_lossy().to_ascii_lowercase().ends_with(".csv") => Format::Csv,
        _ => Format::Json,
    });
    let out = args.output.clone().unwrap_or_else(|| match fmt {
        Format::Json => format::measurements_path(&args.input),
        Format::Csv => format::measurements_path(&args.input).with_extension("csv"),
    });
    if out == args.input {
        bail!("{}: the output would replace the mesh", out.display());
    }
    format::check_output(&out, args.force)?;
    if let Some(r) = &args.render {
        format::check_output(r, args.force)?;
    }
    let m = measure_one(
        &args.input,
        args.landmarks.as_deref(),
        args.units,
        only.as_deref(),
        args.on,
        args.keep_noise,
    )?;
    write_output(&m.m.file, &out, fmt, args.force)?;
    if let Some(r) = &args.render {
        render(&m, &m.m.file.mesh, r, args.size, args.force)?;
    }
    let m = &m.m;
    if !g.quiet {
        if let Some(w) = m.file.extra.get("warnings").and_then(|w| w.as_array()) {
            for x in w {
                eprintln!("warning: {}", x.as_str().unwrap_or_default());
            }
        }
        let get = |n: &str| {
            m.file
                .get(n)
                .map(|r| format!("{:.0}", r.value))
                .unwrap_or_else(|| "-".into())
        };
        eprintln!(
            "{}: {} measurements (stature {} mm, chest {} mm, waist {} mm, hip {} mm, volume {} L) -> {}",
            args.input.display(),
            m.file.measurements.len(),
            get("stature"),
            get("chest_girth"),
            get("waist_girth"),
            get("hip_girth"),
            m.file.get("body_volume").map(|r| format!("{:.1}", r.value)).unwrap_or_else(|| "-".into()),
            out.display()
        );
    }
    Ok(())
}

fn run_directory(args: &Args, only: Option<&[String]>, g: &Global) -> anyhow::Result<()> {
    let Some(out_dir) = args.out_dir.clone().or_else(|| args.output.clone()) else {
        bail!(
            "{} is a directory: pass --out DIR for the measurements",
            args.input.display()
        );
    };
    if args.render.is_some() {
        bail!("--render draws one mesh; it cannot be used with a directory");
    }
    if out_dir.canonicalize().ok() == args.input.canonicalize().ok() {
        bail!(
            "{}: writing measurements into the input directory would replace its ground truth; choose another --out",
            out_dir.display()
        );
    }
    std::fs::create_dir_all(&out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let listing = bodymark_data::dataset::list_meshes(&args.input)?;
    let fmt = args.format.unwrap_or(Format::Json);
    let mut failed: Vec<(PathBuf, String)> = Vec::new();
    let mut done = 0usize;
    let t = Instant::now();
    for entry in &listing.meshes {
        let path = &entry.path;
        let stem = &entry.output_stem;
        let out = out_dir.join(format!("{stem}.{}", fmt.suffix()));
        if out.exists() && !args.force {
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
        if let Some(l) = &lm {
            if !l.exists() {
                failed.push((path.clone(), format!("no landmarks file {}", l.display())));
                continue;
            }
        }
        match measure_one(
            path,
            lm.as_deref(),
            args.units,
            only,
            args.on,
            args.keep_noise,
        )
        .and_then(|m| write_output(&m.m.file, &out, fmt, args.force))
        {
            Ok(()) => done += 1,
            Err(e) => failed.push((path.clone(), format!("{e:#}"))),
        }
    }
    if !g.quiet {
        eprintln!(
            "measured {done} of {} meshes into {} in {:.1} s",
            listing.meshes.len(),
            out_dir.display(),
            t.elapsed().as_secs_f64()
        );
    }
    super::output::batch_result(&failed, listing.meshes.len())
}
