//! `bodymark detect`: find landmarks on a mesh, or on every mesh of a directory.

use super::Global;
use anyhow::{bail, Context};
use bodymark_data::catalog;
use bodymark_data::dataset::Dataset;
use bodymark_data::format::{self, LandmarkFile};
use bodymark_landmark::{Landmarker, ModelFile};
use bodymark_mesh::Units;
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

/// Output formats.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// `.landmarks.json`, the dataset format (what `eval` reads).
    Json,
    /// `name,x,y,z,vertex,confidence`.
    Csv,
    /// MeshLab's PickedPoints XML (`.pp`).
    Pp,
}

impl Format {
    fn suffix(self) -> &'static str {
        match self {
            Format::Json => "landmarks.json",
            Format::Csv => "landmarks.csv",
            Format::Pp => "pp",
        }
    }
    fn from_path(p: &Path) -> Option<Format> {
        let n = p.file_name()?.to_str()?.to_ascii_lowercase();
        if n.ends_with(".json") {
            Some(Format::Json)
        } else if n.ends_with(".csv") {
            Some(Format::Csv)
        } else if n.ends_with(".pp") {
            Some(Format::Pp)
        } else {
            None
        }
    }
}

/// Arguments of `bodymark detect`.
///
/// Places landmarks on MESH (any units, orientation, pose and resolution) and writes them
/// beside it as MESH_STEM.landmarks.json, never replacing a file without --force and never
/// touching the mesh. Given a directory, writes one STEM.landmarks.json per mesh into --out,
/// goes on past meshes that fail and lists them at the end.
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:\n  \
    bodymark detect scan.ply\n  \
    bodymark detect scan.ply -o scan.pp --render scan.png\n  \
    bodymark detect scan.ply --model my.bmm --landmarks seed17 --units mm\n  \
    bodymark detect scans/ --out predictions/ --model my.bmm")]
pub struct Args {
    /// A mesh (.ply .obj .off .stl, optionally .gz), or a directory of meshes.
    pub input: PathBuf,
    /// Output file for one mesh [default: MESH_STEM.landmarks.json beside it]; for a
    /// directory, the same as --out.
    #[arg(short, long, value_name = "OUT")]
    pub output: Option<PathBuf>,
    /// Output directory for a directory of meshes (created if needed).
    #[arg(long = "out", value_name = "PRED_DIR")]
    pub out_dir: Option<PathBuf>,
    /// Output format [default: from the extension of -o, else json].
    #[arg(long, value_enum)]
    pub format: Option<Format>,
    /// Also draw the mesh with its landmarks into this PNG (one mesh only).
    #[arg(long, value_name = "OUT.png")]
    pub render: Option<PathBuf>,
    /// Use this method's built-in model (see `bodymark methods`).
    #[arg(long, value_name = "M", conflicts_with = "model")]
    pub method: Option<String>,
    /// Use a model trained with `bodymark train`.
    #[arg(long, value_name = "F")]
    pub model: Option<PathBuf>,
    /// Only these landmarks: a set (all, seed17, seed16, seed8) or a comma-separated list.
    #[arg(long, value_name = "SET")]
    pub landmarks: Option<String>,
    /// Units of the mesh coordinates, recorded in the output: m, cm, mm, in [default: unknown].
    #[arg(long, value_name = "U")]
    pub units: Option<Units>,
    /// Replace output files that exist.
    #[arg(long)]
    pub force: bool,
}

/// The landmarker to run and a description of where it came from.
pub(crate) struct Chosen {
    pub landmarker: Box<dyn Landmarker>,
    pub source: String,
}

/// Pick the landmarker: `--model`, else `--method`'s built-in model, else the default
/// (`phds` when built in, else the first method with a built-in model).
pub(crate) fn choose(
    model: Option<&Path>,
    method: Option<&str>,
    g: &Global,
) -> anyhow::Result<Chosen> {
    if let Some(path) = model {
        let file = ModelFile::read(path)?;
        let landmarker = bodymark_landmark::load_model(&file)
            .with_context(|| format!("loading the model {}", path.display()))?;
        return Ok(Chosen {
            source: path.display().to_string(),
            landmarker,
        });
    }
    if let Some(name) = method {
        let m = bodymark_landmark::method(name)?;
        let Some(builtin) = m.builtin else {
            bail!(
                "method '{name}' has no built-in model: train one with `bodymark train --method {name} --data DIR -o model.bmm` and pass --model model.bmm"
            );
        };
        return Ok(Chosen {
            landmarker: builtin()?,
            source: format!("{name} (built-in)"),
        });
    }
    let preferred = bodymark_landmark::METHODS
        .iter()
        .find(|m| m.name == "phds" && m.builtin.is_some())
        .or_else(|| {
            bodymark_landmark::METHODS
                .iter()
                .find(|m| m.builtin.is_some())
        });
    let Some(m) = preferred else {
        bail!("this build has no built-in model: pass --model F (train one with `bodymark train`)");
    };
    if (m.name.starts_with("random") || m.name.starts_with("template")) && !g.quiet {
        eprintln!(
            "warning: no trained default model in this build; using the '{}' baseline, whose landmarks are not meaningful. Pass --model F from `bodymark train`.",
            m.name
        );
    }
    let b = m.builtin.expect("filtered on builtin");
    Ok(Chosen {
        landmarker: b()?,
        source: format!("{} (built-in)", m.name),
    })
}

/// Run the landmarker on one mesh and build the output record.
struct Detected {
    file: LandmarkFile,
    seconds: f64,
}

fn detect_one(
    mesh_path: &Path,
    chosen: &Chosen,
    only: Option<&[&'static str]>,
    units: Units,
) -> anyhow::Result<(bodymark_mesh::Mesh, Detected)> {
    let t0 = Instant::now();
    let mesh = bodymark_mesh::io::read(mesh_path)?;
    let read_s = t0.elapsed().as_secs_f64();
    let mut pred = chosen
        .landmarker
        .predict(&mesh)
        .with_context(|| format!("{}: landmark detection failed", mesh_path.display()))?;
    if let Some(only) = only {
        pred.landmarks.retain(|d| only.contains(&d.name));
    }
    pred.timings.insert(
        0,
        bodymark_landmark::StageTime {
            stage: "read".into(),
            seconds: read_s,
        },
    );
    let name = mesh_path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut file = pred.to_landmark_file(&name, units, chosen.landmarker.method());
    file.extra
        .insert("model".into(), serde_json::json!(chosen.source));
    file.extra.insert(
        "bodymark_version".into(),
        serde_json::json!(env!("CARGO_PKG_VERSION")),
    );
    Ok((
        mesh,
        Detected {
            file,
            seconds: t0.elapsed().as_secs_f64(),
        },
    ))
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Encode landmarks in `format`.
pub(crate) fn encode(file: &LandmarkFile, format: Format) -> anyhow::Result<Vec<u8>> {
    Ok(match format {
        Format::Json => serde_json::to_vec_pretty(file)?,
        Format::Csv => {
            let mut s = String::from("name,x,y,z,vertex,confidence\n");
            for l in &file.landmarks {
                let [x, y, z] = l.position;
                s.push_str(&format!(
                    "{},{x},{y},{z},{},{}\n",
                    l.name,
                    l.vertex.map(|v| v.to_string()).unwrap_or_default(),
                    l.confidence.map(|c| c.to_string()).unwrap_or_default()
                ));
            }
            s.into_bytes()
        }
        Format::Pp => {
            let mut s = String::from("<!DOCTYPE PickedPoints>\n<PickedPoints>\n <DocumentData>\n");
            s.push_str("  <User name=\"bodymark\"/>\n");
            s.push_str(&format!(
                "  <DataFileName name=\"{}\"/>\n  <templateName name=\"\"/>\n </DocumentData>\n",
                xml_escape(&file.mesh)
            ));
            for l in &file.landmarks {
                let [x, y, z] = l.position;
                s.push_str(&format!(
                    " <point name=\"{}\" active=\"1\" x=\"{x}\" y=\"{y}\" z=\"{z}\"/>\n",
                    xml_escape(&l.name)
                ));
            }
            s.push_str("</PickedPoints>\n");
            s.into_bytes()
        }
    })
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}

fn write_output(path: &Path, bytes: &[u8], force: bool, input: &Path) -> anyhow::Result<()> {
    if same_file(path, input) {
        bail!(
            "{}: that is the input mesh; choose another output with -o",
            path.display()
        );
    }
    if path.exists() && !force {
        bail!(
            "{}: exists; pass --force to replace it, or -o to write elsewhere",
            path.display()
        );
    }
    format::write_bytes(path, bytes, true)?;
    Ok(())
}

fn print_summary(file: &LandmarkFile, source: &str, seconds: f64, out: &Path) {
    println!(
        "{}: {} landmarks by {source} in {seconds:.3} s -> {}",
        file.mesh,
        file.landmarks.len(),
        out.display()
    );
    if !file.landmarks.is_empty() {
        println!(
            "  {:<16} {:>10}  {:>8}  note",
            "landmark", "confidence", "vertex"
        );
        for l in &file.landmarks {
            let c = l.confidence.unwrap_or(0.0);
            let note = if c < 0.3 {
                "low confidence"
            } else if c < 0.6 {
                "check"
            } else {
                ""
            };
            println!(
                "  {:<16} {:>10.2}  {:>8}  {note}",
                l.name,
                c,
                l.vertex.map(|v| v.to_string()).unwrap_or_default()
            );
        }
    }
    if let Some(w) = file.extra.get("warnings").and_then(|w| w.as_array()) {
        println!("warnings:");
        for x in w {
            println!("  - {}", x.as_str().unwrap_or_default());
        }
    }
}

/// Run `bodymark detect`.
pub fn run(args: Args, g: &Global) -> anyhow::Result<()> {
    let only = match &args.landmarks {
        Some(spec) => Some(catalog::landmark_set(spec)?),
        None => None,
    };
    let units = args.units.unwrap_or(Units::Unknown);
    if args.input.is_dir() {
        return run_directory(&args, only.as_deref(), units, g);
    }
    if !args.input.exists() {
        bail!("{}: no such file or directory", args.input.display());
    }
    if args.out_dir.is_some() {
        bail!("--out is for a directory of meshes; for one mesh use -o FILE");
    }
    let format = args
        .format
        .or_else(|| args.output.as_deref().and_then(Format::from_path))
        .unwrap_or(Format::Json);
    let out = match &args.output {
        Some(o) => o.clone(),
        None => {
            let stem = args
                .input
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            // `scan.ply.gz` → `scan`
            let stem = stem
                .strip_suffix(".gz")
                .unwrap_or(&stem)
                .rsplit_once('.')
                .map(|(s, _)| s.to_string())
                .unwrap_or(stem.clone());
            args.input
                .with_file_name(format!("{stem}.{}", format.suffix()))
        }
    };
    let chosen = choose(args.model.as_deref(), args.method.as_deref(), g)?;
    // Fail before the (possibly long) detection when the output cannot be written.
    if out.exists() && !args.force {
        bail!(
            "{}: exists; pass --force to replace it, or -o to write elsewhere",
            out.display()
        );
    }
    if let Some(r) = &args.render {
        if r.exists() && !args.force {
            bail!("{}: exists; pass --force to replace it", r.display());
        }
    }
    if let Some(only) = &only {
        let placed = chosen.landmarker.landmarks();
        let absent: Vec<&str> = only
            .iter()
            .copied()
            .filter(|n| !placed.contains(n))
            .collect();
        if !absent.is_empty() && !g.quiet {
            eprintln!(
                "warning: the model does not place {} of the requested landmarks: {}",
                absent.len(),
                absent.join(", ")
            );
        }
    }
    let (mesh, det) = detect_one(&args.input, &chosen, only.as_deref(), units)?;
    write_output(&out, &encode(&det.file, format)?, args.force, &args.input)?;
    if let Some(png) = &args.render {
        let t = Instant::now();
        let markers = bodymark_render::markers_from_landmarks(&det.file);
        let opts = bodymark_render::RenderOptions {
            title: Some(format!("{} — {}", det.file.mesh, chosen.source)),
            ..Default::default()
        };
        let image = bodymark_render::render(
            &mesh,
            &bodymark_render::Coloring::Flat(bodymark_render::DEFAULT_SURFACE),
            &markers,
            &opts,
        )
        .with_context(|| format!("drawing {}", png.display()))?;
        if same_file(png, &args.input) {
            bail!("{}: that is the input mesh", png.display());
        }
        image.save_png(png)?;
        if !g.quiet {
            println!(
                "picture: {} ({:.2} s)",
                png.display(),
                t.elapsed().as_secs_f64()
            );
        }
    }
    if !g.quiet {
        print_summary(&det.file, &chosen.source, det.seconds, &out);
    }
    Ok(())
}

fn run_directory(
    args: &Args,
    only: Option<&[&'static str]>,
    units: Units,
    g: &Global,
) -> anyhow::Result<()> {
    let Some(out_dir) = args.out_dir.as_ref().or(args.output.as_ref()) else {
        bail!(
            "{} is a directory: pass --out PRED_DIR for the predictions",
            args.input.display()
        );
    };
    if args.render.is_some() {
        bail!("--render draws one mesh; run `bodymark render` on single files instead");
    }
    let format = args.format.unwrap_or(Format::Json);
    let ds = Dataset::open(&args.input)?;
    if same_file(out_dir, &args.input) && format == Format::Json && !args.force {
        bail!(
            "{}: writing predictions into the input directory would replace its ground truth; choose another --out",
            out_dir.display()
        );
    }
    std::fs::create_dir_all(out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let chosen = choose(args.model.as_deref(), args.method.as_deref(), g)?;
    let start = Instant::now();
    let bar = if g.progress() {
        let b = indicatif::ProgressBar::new(ds.len() as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} detect [{bar:30}] {pos}/{len} meshes, {elapsed} (eta {eta}) {msg}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        b
    } else {
        indicatif::ProgressBar::hidden()
    };
    let failures: Mutex<Vec<(PathBuf, String)>> = Mutex::new(Vec::new());
    let written = std::sync::atomic::AtomicUsize::new(0);
    ds.samples.par_iter().for_each(|s| {
        let out = out_dir.join(format!("{}.{}", s.stem, format.suffix()));
        let r = (|| -> anyhow::Result<()> {
            if out.exists() && !args.force {
                bail!("{}: exists; pass --force to replace it", out.display());
            }
            let (_, det) = detect_one(&s.mesh_path, &chosen, only, units)?;
            write_output(&out, &encode(&det.file, format)?, args.force, &s.mesh_path)?;
            Ok(())
        })();
        match r {
            Ok(()) => {
                written.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            }
            Err(e) => {
                let msg = format!("{e:#}");
                bar.println(format!("failed: {}: {msg}", s.mesh_path.display()));
                failures
                    .lock()
                    .expect("no panics while holding the lock")
                    .push((s.mesh_path.clone(), msg));
            }
        }
        bar.inc(1);
    });
    bar.finish_and_clear();
    let mut failures = failures.into_inner().expect("no poisoned lock");
    failures.sort();
    let n = written.load(std::sync::atomic::Ordering::Relaxed);
    if !g.quiet {
        println!(
            "{n} of {} meshes done by {} in {:.1} s -> {}",
            ds.len(),
            chosen.source,
            start.elapsed().as_secs_f64(),
            out_dir.display()
        );
    }
    if !failures.is_empty() {
        eprintln!("{} meshes failed:", failures.len());
        for (p, e) in &failures {
            eprintln!("  {}: {e}", p.display());
        }
        bail!(
            "{} of {} meshes failed (listed above)",
            failures.len(),
            ds.len()
        );
    }
    Ok(())
}
