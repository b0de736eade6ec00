//! `bodymark detect`: find landmarks on a mesh, or on every mesh of a directory.

use super::{output, Global};
use anyhow::{bail, Context};
use bodymark_data::catalog;
use bodymark_data::format::{self, LandmarkFile};
use bodymark_mesh::Units;
use rayon::prelude::*;
use std::path::{Path, PathBuf};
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
    /// CAESAR landmark file (`.lnd`): `index quality vertex x y z value name` in mm, between
    /// `AUX =` and `END =`, with CAESAR's names where it has the landmark
    /// (`docs/formats.md`).
    Lnd,
    /// CloudCompare's point-list convention (Point List Picking, "label,x,y,z"): one
    /// `name,x,y,z` line per landmark, no header (`.txt`; CloudCompare's ASCII import reads it
    /// as a labelled cloud).
    Cc,
}

impl Format {
    fn suffix(self) -> &'static str {
        match self {
            Format::Json => "landmarks.json",
            Format::Csv => "landmarks.csv",
            Format::Pp => "pp",
            Format::Lnd => "lnd",
            Format::Cc => "landmarks.txt",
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
        } else if n.ends_with(".lnd") {
            Some(Format::Lnd)
        } else if n.ends_with(".txt") {
            Some(Format::Cc)
        } else {
            None
        }
    }
}

/// Arguments of `bodymark detect`.
///
/// Places landmarks on MESH (any units, orientation, pose and resolution) and writes them
/// beside it as MESH_STEM.landmarks.json, never replacing a file without --force and never
/// touching the mesh. -o may name a FIFO, a device (/dev/stdout) or a symlink: the bytes go
/// through it and it is never replaced.
///
/// Given a directory, reads every scan in it (.ply .obj .off .stl .xyz .pts .pcd, also .gz), writes one
/// STEM.landmarks.json per mesh into --out, goes on past meshes that fail and lists them at
/// the end (on stderr, with the summary). When several meshes share a stem (s.ply and
/// s.obj), their outputs are named after the whole file name (s.ply.landmarks.json,
/// s.obj.landmarks.json). Outputs that exist are not replaced: --skip-existing keeps the
/// valid ones as done (invalid ones are computed again), --force replaces them. Several runs
/// into one --out share the work: each output is claimed with a .NAME.claim file holding
/// the run's PID (claims of dead processes are taken over), and a run waits at the end for
/// the outputs another run is doing.
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:\n  \
    bodymark detect scan.ply\n  \
    bodymark detect scan.ply -o scan.pp --render scan.png\n  \
    bodymark detect scan.ply --model my.bmm --landmarks seed17 --units mm\n  \
    bodymark detect scans/ --out predictions/ --model my.bmm")]
pub struct Args {
    /// A mesh (.ply .obj .off .stl) or a point cloud (.xyz .pts .pcd, or a PLY of vertices
    /// only), optionally .gz, or a directory of them. A point cloud is made into a surface
    /// first; its landmarks are then placed on the nearest input point, with that point's
    /// index as `vertex`.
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
    /// Use this method's built-in model (see `bodymark methods`). For one mesh, several
    /// comma-separated methods (`phds,kcca`) share one preparation of the scan (working mesh,
    /// segments, frame, eigenpairs) and each writes its own file, named with the method
    /// (MESH_STEM.phds.landmarks.json, …).
    #[arg(long, value_name = "M", conflicts_with = "model")]
    pub method: Option<String>,
    /// Use a model trained with `bodymark train`.
    #[arg(long, value_name = "F")]
    pub model: Option<PathBuf>,
    /// Only these landmarks: a set (all, seed17, seed16, seed8) or a comma-separated list.
    #[arg(long, value_name = "SET")]
    pub landmarks: Option<String>,
    /// Units of the mesh coordinates, recorded in the output: m, cm, mm, in [default: guessed
    /// from the body's height when the guess is confident (as `bodymark info` shows it), else
    /// unknown].
    #[arg(long, value_name = "U")]
    pub units: Option<Units>,
    /// Replace output files that exist.
    #[arg(long)]
    pub force: bool,
    /// Directory mode: keep outputs that exist and are valid (counted as done) and compute
    /// only the missing or invalid ones; exits 0 when all are done.
    #[arg(long)]
    pub skip_existing: bool,
}

pub(crate) use bodymark_api::Chosen;

/// Pick the landmarker (see [`bodymark_api::choose`]); its warning goes to stderr unless
/// `--quiet`.
pub(crate) fn choose(
    model: Option<&Path>,
    method: Option<&str>,
    g: &Global,
) -> anyhow::Result<Chosen> {
    let chosen = bodymark_api::choose(model, method)?;
    if let Some(w) = &chosen.warning {
        if !g.quiet {
            eprintln!("warning: {w}");
        }
    }
    Ok(chosen)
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
    let scan = bodymark_api::scan::read(mesh_path)?;
    let read_s = t0.elapsed().as_secs_f64();
    let name = mesh_path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let label = mesh_path.display().to_string();
    let mut file =
        bodymark_api::detect(&scan.mesh, &name, &label, chosen, only, units, Some(read_s))?;
    scan.place_on_points(&mut file);
    Ok((
        scan.mesh,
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
        Format::Lnd => {
            // CAESAR files are in mm; unknown units are written as they are.
            let to_mm = file.units.to_metres().map_or(1.0, |m| m * 1000.0);
            let mut s = String::from("AUX =\n");
            for (i, l) in file.landmarks.iter().enumerate() {
                let [x, y, z] = l.position.map(|c| c * to_mm);
                let name = catalog::caesar_name(&l.name).unwrap_or(&l.name);
                s.push_str(&format!(
                    "{:>4} {:>3} {:>8} {x:>12.3} {y:>12.3} {z:>12.3} {:>3} {name}\n",
                    i + 1,
                    0,
                    l.vertex.map_or(-1, i64::from),
                    0
                ));
            }
            s.push_str("END =\n");
            s.into_bytes()
        }
        Format::Cc => {
            let mut s = String::new();
            for l in &file.landmarks {
                let [x, y, z] = l.position;
                s.push_str(&format!("{},{x},{y},{z}\n", l.name));
            }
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

/// Check an output before the work: not the input mesh, writable, not existing without
/// `--force` (see [`format::check_output`]).
fn check_output(path: &Path, force: bool, input: &Path) -> anyhow::Result<()> {
    if same_file(path, input) {
        bail!(
            "{}: that is the input mesh; choose another output with -o",
            path.display()
        );
    }
    format::check_output(path, force)?;
    Ok(())
}

/// Confidence below which the table notes "low confidence".
const LOW_CONFIDENCE: f64 = 0.3;
/// Confidence below which the table notes "check".
const CHECK_CONFIDENCE: f64 = 0.6;

fn print_summary(
    file: &LandmarkFile,
    source: &str,
    seconds: f64,
    out: &Path,
) -> anyhow::Result<()> {
    outln!(
        "{}: {} by {source} in {seconds:.3} s -> {}",
        file.mesh,
        output::plural(file.landmarks.len(), "landmark", "landmarks"),
        out.display()
    );
    if !file.landmarks.is_empty() {
        outln!(
            "  {:<16} {:>10}  {:>8}  note",
            "landmark",
            "confidence",
            "vertex"
        );
        let mut noted = false;
        for l in &file.landmarks {
            let c = l.confidence.unwrap_or(0.0);
            let note = if c < LOW_CONFIDENCE {
                "low confidence"
            } else if c < CHECK_CONFIDENCE {
                "check"
            } else {
                ""
            };
            noted |= !note.is_empty();
            outln!(
                "  {:<16} {:>10.2}  {:>8}  {note}",
                l.name,
                c,
                l.vertex.map(|v| v.to_string()).unwrap_or_default()
            );
        }
        if noted {
            outln!(
                "  notes: check = confidence below {CHECK_CONFIDENCE}, probably right: look at it (--render)"
            );
            outln!(
                "         low confidence = below {LOW_CONFIDENCE}, probably wrong or not on the mesh"
            );
        }
    }
    if let Some(w) = file.extra.get("warnings").and_then(|w| w.as_array()) {
        outln!("warnings:");
        for x in w {
            outln!("  - {}", x.as_str().unwrap_or_default());
        }
    }
    Ok(())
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
    if args.skip_existing {
        bail!("--skip-existing is for a directory of meshes");
    }
    let format = args
        .format
        .or_else(|| args.output.as_deref().and_then(Format::from_path))
        .unwrap_or(Format::Json);
    let out = match &args.output {
        Some(o) => o.clone(),
        None => {
            let stem = output::mesh_file_stem(&args.input);
            args.input
                .with_file_name(format!("{stem}.{}", format.suffix()))
        }
    };
    if let Some(methods) = args.method.as_deref().filter(|m| m.contains(',')) {
        return run_several(&args, methods, &out, format, only.as_deref(), units, g);
    }
    let chosen = choose(args.model.as_deref(), args.method.as_deref(), g)?;
    // Fail before the (possibly long) detection when an output cannot be written.
    check_output(&out, args.force, &args.input)?;
    if let Some(r) = &args.render {
        check_output(r, args.force, &args.input)?;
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
    format::write_bytes(&out, &encode(&det.file, format)?, args.force)?;
    if let Some(png) = &args.render {
        let t = Instant::now();
        let markers = bodymark_render::markers_from_landmarks(&det.file);
        // Front, side and back, so that heels, the back of the neck and other points hidden
        // from the front can be checked.
        let opts = bodymark_render::RenderOptions {
            title: Some(format!("{} — {}", det.file.mesh, chosen.source)),
            views: vec![
                bodymark_render::View::Front,
                bodymark_render::View::Left,
                bodymark_render::View::Back,
            ],
            width: 480,
            height: 800,
            ..Default::default()
        };
        let image = bodymark_render::Renderer::new(
            &mesh,
            &bodymark_render::Coloring::Flat(bodymark_render::DEFAULT_SURFACE),
            &opts,
        )
        .and_then(|r| r.render(&markers))
        .with_context(|| format!("drawing {}", png.display()))?;
        format::write_bytes(png, &image.to_png()?, args.force)?;
        if !g.quiet {
            outln!(
                "picture: {} (front, side and back; {:.2} s)",
                png.display(),
                t.elapsed().as_secs_f64()
            );
        }
    }
    if !g.quiet {
        print_summary(&det.file, &chosen.source, det.seconds, &out)?;
    }
    Ok(())
}

/// `out` with `.METHOD` before its format suffix (`scan.landmarks.json` →
/// `scan.kcca.landmarks.json`), else before its extension (`scan.json` → `scan.kcca.json`), else
/// appended.
fn with_method(out: &Path, method: &str, format: Format) -> PathBuf {
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let suffix = format!(".{}", format.suffix());
    let new = match name.strip_suffix(&suffix) {
        Some(stem) => format!("{stem}.{method}{suffix}"),
        None => match name.rsplit_once('.') {
            Some((stem, ext)) if !stem.is_empty() => format!("{stem}.{method}.{ext}"),
            _ => format!("{name}.{method}"),
        },
    };
    out.with_file_name(new)
}

/// Several methods on one mesh (`--method phds,kcca`): the scan is read and prepared once
/// (`bodymark_api::detect_many`) and each method's landmarks go to their own file, named
/// with the method (`scan.phds.landmarks.json`, `scan.kcca.landmarks.json`). A method that
/// refuses the mesh is reported and the others are still written.
#[allow(clippy::too_many_arguments)]
fn run_several(
    args: &Args,
    methods: &str,
    out: &Path,
    format: Format,
    only: Option<&[&'static str]>,
    units: Units,
    g: &Global,
) -> anyhow::Result<()> {
    if args.render.is_some() {
        bail!("--render draws one method's landmarks: give one --method with it");
    }
    let names: Vec<&str> = methods
        .split(',')
        .map(str::trim)
        .filter(|m| !m.is_empty())
        .collect();
    if names.is_empty() {
        bail!("--method names no method");
    }
    let mut seen = std::collections::BTreeSet::new();
    if let Some(dup) = names.iter().find(|m| !seen.insert(**m)) {
        bail!("--method names '{dup}' twice");
    }
    let chosen: Vec<Chosen> = names
        .iter()
        .map(|m| choose(None, Some(m), g))
        .collect::<anyhow::Result<_>>()?;
    let outs: Vec<PathBuf> = names.iter().map(|m| with_method(out, m, format)).collect();
    for o in &outs {
        check_output(o, args.force, &args.input)?;
    }
    let t0 = Instant::now();
    let scan = bodymark_api::scan::read(&args.input)?;
    let read_s = t0.elapsed().as_secs_f64();
    let name = args
        .input
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let label = args.input.display().to_string();
    let results = bodymark_api::detect_many(
        &scan.mesh,
        &name,
        &label,
        &chosen,
        only,
        units,
        Some(read_s),
    );
    let mut failed = Vec::new();
    for ((r, o), c) in results.into_iter().zip(&outs).zip(&chosen) {
        match r {
            Ok(mut file) => {
                scan.place_on_points(&mut file);
                format::write_bytes(o, &encode(&file, format)?, args.force)?;
                if !g.quiet {
                    // Each method's own stages (the shared preparation counted in each).
                    let seconds: f64 = file
                        .extra
                        .get("timings_s")
                        .and_then(|t| t.as_object())
                        .map_or(0.0, |t| t.values().filter_map(|v| v.as_f64()).sum());
                    print_summary(&file, &c.source, seconds, o)?;
                }
            }
            Err(e) => failed.push(format!("{}: {e:#}", c.landmarker.method())),
        }
    }
    if !failed.is_empty() {
        bail!(
            "{} of {} methods failed on {}:\n  {}",
            failed.len(),
            chosen.len(),
            args.input.display(),
            failed.join("\n  ")
        );
    }
    Ok(())
}

/// Whether an existing output is complete and valid for `format` (for `--skip-existing`).
fn valid_output(path: &Path, format: Format) -> Result<(), String> {
    match format {
        Format::Json => LandmarkFile::read(path)
            .map(|_| ())
            .map_err(|e| e.to_string()),
        Format::Csv | Format::Pp | Format::Lnd | Format::Cc => {
            let text = std::fs::read_to_string(path).map_err(|e| e.to_string())?;
            let ok = match format {
                Format::Csv => text.starts_with("name,x,y,z,vertex,confidence\n"),
                Format::Cc => {
                    !text.is_empty()
                        && text.lines().all(|l| {
                            let f: Vec<&str> = l.split(',').collect();
                            f.len() == 4 && f[1..].iter().all(|v| v.parse::<f64>().is_ok())
                        })
                }
                Format::Lnd => text.starts_with("AUX =\n") && text.trim_end().ends_with("END ="),
                _ => text.trim_end().ends_with("</PickedPoints>"),
            };
            if ok && text.ends_with('\n') {
                Ok(())
            } else {
                Err("incomplete or not a bodymark output".into())
            }
        }
    }
}

/// How one mesh of a directory run ended.
enum Outcome {
    Written,
    /// Existed and valid, kept (`--skip-existing`).
    Kept,
    /// Existed, not replaced (no `--force`, no `--skip-existing`).
    Exists,
    /// Another run holds its claim (PID).
    Claimed(u32),
    /// Another run wrote it while this one waited.
    DoneByOther,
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
    if args.force && args.skip_existing {
        bail!("--force replaces existing outputs and --skip-existing keeps them: pass one");
    }
    let format = args.format.unwrap_or(Format::Json);
    let listing = bodymark_data::dataset::list_meshes(&args.input)?;
    let (_, meta_warning) = bodymark_data::dataset::read_meta_lenient(&args.input);
    if let Some(w) = meta_warning {
        eprintln!("warning: {w}");
    }
    for (stem, paths) in &listing.collisions {
        let names: Vec<String> = paths
            .iter()
            .map(|p| {
                p.file_name()
                    .unwrap_or_default()
                    .to_string_lossy()
                    .into_owned()
            })
            .collect();
        eprintln!(
            "warning: {} share the stem '{stem}'; their outputs are named after the whole file name: {}",
            names.join(" and "),
            names
                .iter()
                .map(|n| format!("{n}.{}", format.suffix()))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    if same_file(out_dir, &args.input) && format == Format::Json && !args.force {
        bail!(
            "{}: writing predictions into the input directory would replace its ground truth; choose another --out",
            out_dir.display()
        );
    }
    std::fs::create_dir_all(out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let removed = format::remove_stale_temps(out_dir);
    if removed > 0 && !g.quiet {
        eprintln!(
            "removed {} left by killed runs in {}",
            output::plural(removed, "stale temporary file", "stale temporary files"),
            out_dir.display()
        );
    }
    if args.method.as_deref().is_some_and(|m| m.contains(',')) {
        bail!(
            "several methods (--method {}) work on one mesh at a time; for a directory, run \
             detect once per method with its own --out",
            args.method.as_deref().unwrap_or_default()
        );
    }
    let chosen = choose(args.model.as_deref(), args.method.as_deref(), g)?;
    let total = listing.meshes.len();
    let start = Instant::now();
    let bar = if g.progress() {
        let b = indicatif::ProgressBar::new(total as u64);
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
    let out_of = |m: &bodymark_data::dataset::MeshEntry| {
        out_dir.join(format!("{}.{}", m.output_stem, format.suffix()))
    };
    // Outputs there before this run (those that appear later are another run's work).
    let existed: Vec<bool> = listing.meshes.iter().map(|m| out_of(m).exists()).collect();
    // One mesh: keep, skip or claim, then detect and write.
    let process = |i: usize, m: &bodymark_data::dataset::MeshEntry| -> anyhow::Result<Outcome> {
        let out = out_of(m);
        let mut replace = args.force;
        if out.exists() && !existed[i] && valid_output(&out, format).is_ok() {
            return Ok(Outcome::DoneByOther);
        }
        if out.exists() && !args.force {
            if !args.skip_existing {
                return Ok(Outcome::Exists);
            }
            match valid_output(&out, format) {
                Ok(()) => return Ok(Outcome::Kept),
                Err(why) => {
                    bar.suspend(|| {
                        eprintln!(
                            "{}: existing output is invalid ({why}); computing it again",
                            out.display()
                        )
                    });
                    replace = true;
                }
            }
        }
        let _claim = match output::Claim::take(&out)? {
            output::ClaimState::Mine(c) => c,
            output::ClaimState::Taken(pid) => return Ok(Outcome::Claimed(pid)),
        };
        // Another run may have finished this output between the check and the claim.
        if !replace && out.exists() {
            return Ok(if valid_output(&out, format).is_ok() {
                Outcome::DoneByOther
            } else {
                Outcome::Exists
            });
        }
        check_output(&out, replace, &m.path)?;
        let (_, det) = detect_one(&m.path, &chosen, only, units)?;
        format::write_bytes(&out, &encode(&det.file, format)?, replace)?;
        Ok(Outcome::Written)
    };
    let results: Vec<(usize, anyhow::Result<Outcome>)> = listing
        .meshes
        .par_iter()
        .enumerate()
        .map(|(i, m)| {
            let r = process(i, m);
            bar.inc(1);
            (i, r)
        })
        .collect();
    bar.finish_and_clear();
    // Outputs another run was doing: wait for it to finish or die, then take over what it
    // left undone.
    let mut results = results;
    for (i, r) in results.iter_mut() {
        let Ok(Outcome::Claimed(pid)) = r else {
            continue;
        };
        let m = &listing.meshes[*i];
        let claim = output::Claim::path_for(&out_of(m));
        if !g.quiet && output::claim_owner(&claim).is_some() {
            eprintln!(
                "waiting for run {pid}, which is doing {}",
                out_of(m).display()
            );
        }
        while output::claim_owner(&claim).is_some() {
            std::thread::sleep(std::time::Duration::from_millis(200));
        }
        *r = if valid_output(&out_of(m), format).is_ok() {
            Ok(Outcome::DoneByOther)
        } else {
            process(*i, m)
        };
    }
    let (mut written, mut kept, mut exists, mut other) = (0, 0, 0, 0);
    let mut failures: Vec<(PathBuf, String)> = Vec::new();
    for (i, r) in results {
        match r {
            Ok(Outcome::Written) => written += 1,
            Ok(Outcome::Kept) => kept += 1,
            Ok(Outcome::Exists) => exists += 1,
            Ok(Outcome::DoneByOther) | Ok(Outcome::Claimed(_)) => other += 1,
            Err(e) => failures.push((listing.meshes[i].path.clone(), format!("{e:#}"))),
        }
    }
    // The summary goes to stderr: it must reach the user when stdout is a pipe.
    if !g.quiet {
        let mut parts = vec![format!("{written} written")];
        if kept > 0 {
            parts.push(format!("{kept} kept (valid, --skip-existing)"));
        }
        if other > 0 {
            parts.push(format!("{other} done by another run"));
        }
        if exists > 0 {
            parts.push(format!("{exists} not replaced (exist)"));
        }
        if !failures.is_empty() {
            parts.push(format!("{} failed", failures.len()));
        }
        eprintln!(
            "{} by {} in {:.1} s -> {}: {}",
            output::plural(total, "mesh", "meshes"),
            chosen.source,
            start.elapsed().as_secs_f64(),
            out_dir.display(),
            parts.join(", ")
        );
    }
    output::batch_result(&failures, total)?;
    if exists > 0 {
        return Err(bodymark_data::Error::Invalid {
            path: out_dir.clone(),
            message: format!(
                "{} of {} already exist there and were not replaced: pass --skip-existing to keep them and compute only the missing ones, or --force to replace them",
                exists,
                output::plural(total, "output", "outputs")
            ),
        }
        .into());
    }
    Ok(())
}
