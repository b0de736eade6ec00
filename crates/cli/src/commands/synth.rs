//! `bodymark synth`: synthetic bodies with exact landmarks and parts.

use super::Global;
use anyhow::Context;
use bodymark_synth::{
    write_dataset, AssetPaths, Augment, BodyModel, Generator, PoseFamily, ShapeOptions, Skinning,
    SynthOptions,
};
use std::path::PathBuf;

/// Arguments of `bodymark synth`.
///
/// Makes COUNT bodies (children to elders, both sexes, slim to obese, in the chosen pose
/// families) with the 44 catalog landmarks and per-vertex parts, and writes them as a
/// dataset directory (`docs/evaluation.md`): `000000.ply`, `000000.landmarks.json`,
/// `000000.parts.json` (14 parts), `000000.parts17.json` and `dataset.json`. The same seed
/// gives byte-identical files whatever the number of threads.
///
/// Needs the body assets: run `scripts/fetch-assets.sh` once (or pass --assets DIR).
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Number of samples.
    #[arg(long, value_name = "N")]
    pub count: u64,
    /// Dataset seed; sample i is determined by (seed, i).
    #[arg(long, value_name = "S", default_value_t = 0)]
    pub seed: u64,
    /// Output directory (created; must be empty unless --force).
    #[arg(long, short, value_name = "DIR", required_unless_present = "bench")]
    pub out: Option<PathBuf>,
    /// Resample every body to about K vertices with its own random triangulation (default:
    /// the 13,348-vertex template topology).
    #[arg(long, value_name = "K")]
    pub vertices: Option<usize>,
    /// Pose families, comma-separated: a_pose, t_pose, relaxed, walk, arms_raised,
    /// arms_crossed, hands_on_hips, sitting, squatting, bending, kneeling, twisting,
    /// asymmetric, rest; or `all` (default), `standing`.
    #[arg(long, value_name = "FAMILY,...", default_value = "all")]
    pub poses: String,
    /// Scanner-like augmentation, comma-separated: noise[=SIGMA_MM] (default 1 mm),
    /// holes[=CAMERAS] (default 6), view=front|back (a single-view scan: only what one depth
    /// camera on that side sees), clothes=OUTFIT (tight, tshirt, hoodie, trousers, skirt,
    /// dress, joined by '+', e.g. clothes=hoodie+trousers; `random` draws an outfit per
    /// sample, bare or clothed; `bare` reconstructs the unclothed body the same way; loose
    /// garments need standing poses), rotate, units, debris; `all` or `none` (default).
    #[arg(long, value_name = "LIST", default_value = "none")]
    pub augment: String,
    /// Skinning: lbs (linear blend, default) or dqs (dual quaternions).
    #[arg(long, value_name = "METHOD", default_value = "lbs")]
    pub skinning: String,
    /// Age range in years, e.g. `18-90` for adults only (default 2-90).
    #[arg(long, value_name = "A-B")]
    pub ages: Option<String>,
    /// Only the calibrated anny phenotype distribution (no race mix, breast or local-change
    /// variation).
    #[arg(long)]
    pub calibrated_only: bool,
    /// Largest |value| of the local-change shape parameters (waist, hips, bust, shoulders,
    /// leg length, torso depth, ...; each body draws about half of them uniformly in
    /// −M … M), 0–1 (default 0.35; 1 is the MakeHuman targets' full range).
    #[arg(long, value_name = "M")]
    pub local_changes: Option<f64>,
    /// Keep self-intersecting poses instead of drawing again.
    #[arg(long)]
    pub allow_self_intersections: bool,
    /// Samples per subject: every K consecutive samples are one body in K poses (the same
    /// person scanned K times; `eval --measurements` then reports each measurement's spread
    /// across a subject's poses).
    #[arg(long, value_name = "K", default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=1000))]
    pub poses_per_subject: u64,
    /// The asset folder (default: $BODYMARK_ASSETS, else assets/anny).
    #[arg(long, value_name = "DIR")]
    pub assets: Option<PathBuf>,
    /// Overwrite files in a non-empty output directory.
    #[arg(long)]
    pub force: bool,
    /// Time the generation without writing files and print samples per second.
    #[arg(long)]
    pub bench: bool,
}

/// Run `bodymark synth`.
pub fn run(args: Args, g: &Global) -> anyhow::Result<()> {
    let poses = PoseFamily::parse_list(&args.poses)?;
    let augment = Augment::parse(&args.augment)?;
    let skinning = match args.skinning.as_str() {
        "lbs" => Skinning::Lbs,
        "dqs" => Skinning::Dqs,
        s => anyhow::bail!("--skinning: unknown method '{s}'; use lbs or dqs"),
    };
    let mut shape = if args.calibrated_only {
        ShapeOptions::calibrated()
    } else {
        ShapeOptions::default()
    };
    if let Some(a) = &args.ages {
        let (lo, hi) = a
            .split_once('-')
            .and_then(|(x, y)| Some((x.trim().parse::<f64>().ok()?, y.trim().parse::<f64>().ok()?)))
            .filter(|(x, y)| x.is_finite() && y.is_finite() && *x >= 0.0 && y >= x && *y <= 110.0)
            .with_context(|| {
                format!("--ages '{a}': expected A-B with 0 <= A <= B <= 110, e.g. 18-90")
            })?;
        shape.years = (lo, hi);
    }
    if let Some(m) = args.local_changes {
        if !(0.0..=1.0).contains(&m) {
            anyhow::bail!(
                "--local-changes {m}: expected a value from 0 to 1 (1 = the targets' full range)"
            );
        }
        if args.calibrated_only && m > 0.0 {
            anyhow::bail!("--local-changes and --calibrated-only do not go together (the calibrated distribution has no local changes)");
        }
        shape.local_changes = m;
    }
    let t0 = std::time::Instant::now();
    let assets = AssetPaths::discover(args.assets.as_deref())?;
    let model = BodyModel::load(&assets)
        .with_context(|| format!("loading the body assets from {}", assets.root.display()))?;
    let load_s = t0.elapsed().as_secs_f64();
    let opts = SynthOptions {
        vertices: args.vertices,
        poses,
        augment,
        shape,
        skinning,
        reject_self_intersections: !args.allow_self_intersections,
        poses_per_subject: args.poses_per_subject as usize,
    };
    let gen = Generator::new(&model, opts);
    gen.check()?;
    let bar = if g.progress() {
        let b = indicatif::ProgressBar::new(args.count);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} synth [{bar:40}] {pos}/{len} bodies, {per_sec}, eta {eta}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        Some(b)
    } else {
        None
    };
    let tick = |n: u64| {
        if let Some(b) = &bar {
            b.set_position(n);
        }
    };
    if args.bench {
        use rayon::prelude::*;
        let t1 = std::time::Instant::now();
        let done = std::sync::atomic::AtomicU64::new(0);
        let verts: Vec<usize> = (0..args.count)
            .into_par_iter()
            .map(|i| {
                let s = gen.sample(args.seed, i)?;
                tick(done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1);
                Ok(s.mesh.vertex_count())
            })
            .collect::<bodymark_synth::Result<_>>()?;
        if let Some(b) = &bar {
            b.finish_and_clear();
        }
        let s = t1.elapsed().as_secs_f64();
        outln!(
            "synth bench: {} in {s:.2} s ({:.1} bodies/s, {:.1} ms each) on {} threads; \
             mean {:.0} vertices; model load {load_s:.2} s",
            super::output::plural(args.count as usize, "body", "bodies"),
            args.count as f64 / s,
            1000.0 * s / args.count.max(1) as f64,
            rayon::current_num_threads(),
            verts.iter().sum::<usize>() as f64 / verts.len().max(1) as f64
        );
        return Ok(());
    }
    let out = args.out.expect("clap requires --out without --bench");
    let summary = write_dataset(
        &out,
        &gen,
        args.seed,
        args.count,
        g.threads.unwrap_or(0),
        args.force,
        &tick,
    )?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if !g.quiet {
        eprintln!(
            "wrote {} ({:.0} vertices on average) to {} in {:.1} s (+{load_s:.1} s loading); {} rejected for self-intersection",
            super::output::plural(summary.count as usize, "body", "bodies"),
            summary.vertices as f64 / summary.count.max(1) as f64,
            out.display(),
            summary.seconds,
            super::output::plural(summary.pose_rejections as usize, "pose draw", "pose draws")
        );
    }
    Ok(())
}
