//! `bodymark sequence`: the landmarks of the frames of one capture made consistent, so that
//! no limb trades sides from one frame to the next (`bodymark_landmark::sequence`).

use super::Global;
use anyhow::{bail, Context};
use bodymark_data::format::LandmarkFile;
use bodymark_landmark::sequence::{consistent_sides, swapped_name, SequenceOptions};
use bodymark_mesh::DVec3;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Arguments of `bodymark sequence`.
///
/// Reads every STEM.landmarks.json of PRED_DIR (what `detect DIR --out PRED_DIR` wrote for
/// the frames of one person in one capture volume), in the order of their names (numbers in
/// names compare as numbers: frame2 before frame10), and decides for every frame whether
/// its arms, its legs or its trunk and head pairs came out with left and right exchanged, by
/// following each limb from frame to frame; all frames are decided together. Writes the
/// corrected files under the same names into --out (never into PRED_DIR), each with a
/// `sequence` entry saying what was exchanged and how clear the decision was, and
/// `sequence.json` with every decision and each landmark's frame-to-frame jumps before and
/// after (`frame` counts the frames read). Files that cannot be read, and frames in other
/// units than most, are listed at the end and left out; the others go on. Nothing is written
/// when an output exists, unless --force. The frames must stand in one capture volume: the
/// person may walk and turn, but not turn about between two frames. Frames scanned in
/// different orientations (most up axes, head top over the feet, not within 30°) are written
/// as detected, with a warning.
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:\n  \
    bodymark detect frames/ --out pred/ && bodymark sequence pred/ --out tracked/\n  \
    bodymark sequence pred/ --out tracked/ --swap-cost 0.1")]
pub struct Args {
    /// Directory of the frames' .landmarks.json files.
    #[arg(value_name = "PRED_DIR")]
    pub input: PathBuf,
    /// Output directory (created if needed; not PRED_DIR).
    #[arg(long = "out", value_name = "DIR")]
    pub out: PathBuf,
    /// Cost of exchanging one group's sides in one frame, as a share of the body's size: a
    /// larger value exchanges only where the sequence says so more clearly.
    #[arg(long, value_name = "X", default_value_t = SequenceOptions::default().swap_cost)]
    pub swap_cost: f64,
    /// Replace output files that exist.
    #[arg(long)]
    pub force: bool,
}

/// `a` before `b` with runs of digits compared as numbers.
fn natural_cmp(a: &str, b: &str) -> std::cmp::Ordering {
    let chunks = |s: &str| -> Vec<(bool, String)> {
        let mut out: Vec<(bool, String)> = Vec::new();
        for c in s.chars() {
            let d = c.is_ascii_digit();
            match out.last_mut() {
                Some((k, t)) if *k == d => t.push(c),
                _ => out.push((d, c.to_string())),
            }
        }
        out
    };
    let (x, y) = (chunks(a), chunks(b));
    for ((dx, sx), (dy, sy)) in x.iter().zip(&y) {
        let o = if *dx && *dy {
            let (tx, ty) = (sx.trim_start_matches('0'), sy.trim_start_matches('0'));
            tx.len().cmp(&ty.len()).then_with(|| tx.cmp(ty))
        } else {
            sx.cmp(sy)
        };
        if o.is_ne() {
            return o;
        }
    }
    x.len().cmp(&y.len()).then_with(|| a.cmp(b))
}

/// Median and largest of `v` (`None` when empty).
fn median_max(mut v: Vec<f64>) -> Option<(f64, f64)> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some((v[v.len() / 2], v[v.len() - 1]))
}

/// Each landmark's jumps between consecutive frames that both have it.
fn jumps(frames: &[BTreeMap<String, DVec3>]) -> BTreeMap<String, Vec<f64>> {
    let mut out: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    for w in frames.windows(2) {
        for (n, p) in &w[1] {
            if let Some(q) = w[0].get(n) {
                out.entry(n.clone()).or_default().push((*p - *q).length());
            }
        }
    }
    out
}

/// Run `bodymark sequence`.
pub fn run(a: Args, g: &Global) -> anyhow::Result<()> {
    if !(a.swap_cost.is_finite() && a.swap_cost > 0.0) {
        bail!("--swap-cost must be a number above 0, not {}", a.swap_cost);
    }
    if !a.input.is_dir() {
        bail!(
            "{}: not a directory of .landmarks.json files",
            a.input.display()
        );
    }
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("{}: cannot create the output directory", a.out.display()))?;
    let canon = |p: &Path| {
        std::fs::canonicalize(p).with_context(|| format!("{}: cannot resolve", p.display()))
    };
    if canon(&a.input)? == canon(&a.out)? {
        bail!(
            "{}: --out is the input directory; the frames' files are never replaced",
            a.out.display()
        );
    }
    let mut names: Vec<String> = std::fs::read_dir(&a.input)
        .with_context(|| format!("{}: cannot list", a.input.display()))?
        .filter_map(|e| e.ok())
        .filter_map(|e| e.file_name().into_string().ok())
        .filter(|n| n.ends_with(".landmarks.json") && !n.starts_with('.'))
        .collect();
    names.sort_by(|x, y| natural_cmp(x, y));
    let mut read: Vec<(String, LandmarkFile)> = Vec::new();
    let mut failed: Vec<String> = Vec::new();
    for n in &names {
        match LandmarkFile::read(&a.input.join(n)) {
            Ok(f) => read.push((n.clone(), f)),
            // the reader's message names the file
            Err(e) => failed.push(e.to_string()),
        }
    }
    // the units most frames have; a frame in others is left out
    let mut count: BTreeMap<String, usize> = BTreeMap::new();
    for (_, f) in &read {
        *count.entry(f.units.to_string()).or_default() += 1;
    }
    let units = count
        .iter()
        .max_by_key(|(_, c)| **c)
        .map(|(u, _)| u.clone())
        .unwrap_or_default();
    let mut files: Vec<(String, LandmarkFile)> = Vec::new();
    for (n, f) in read {
        if f.units.to_string() == units {
            files.push((n, f));
        } else {
            failed.push(format!(
                "{}: units {} where the other frames have {units}",
                a.input.join(&n).display(),
                f.units
            ));
        }
    }
    if files.is_empty() {
        for f in &failed {
            eprintln!("error: {f}");
        }
        bail!("{}: no readable .landmarks.json files", a.input.display());
    }
    let frames: Vec<BTreeMap<String, DVec3>> = files
        .iter()
        .map(|(_, f)| {
            f.landmarks
                .iter()
                .map(|l| (l.name.clone(), DVec3::from_array(l.position)))
                .collect()
        })
        .collect();
    let opts = SequenceOptions {
        swap_cost: a.swap_cost,
        ..Default::default()
    };
    // nothing is written when any output exists (without --force)
    let report = a.out.join("sequence.json");
    for dest in files
        .iter()
        .map(|(n, _)| a.out.join(n))
        .chain([report.clone()])
    {
        bodymark_data::format::check_output(&dest, a.force)?;
    }
    let plan = consistent_sides(&frames, &opts);
    let mut fixed_frames = Vec::with_capacity(frames.len());
    let mut decisions = Vec::new();
    for (t, (name, file)) in files.iter().enumerate() {
        let groups: Vec<&str> = plan.frames[t]
            .iter()
            .filter(|d| d.swap)
            .map(|d| d.group)
            .collect();
        let mut out = file.clone();
        let by_name: BTreeMap<&str, &bodymark_data::format::LandmarkRecord> = file
            .landmarks
            .iter()
            .map(|l| (l.name.as_str(), l))
            .collect();
        for l in &mut out.landmarks {
            if let Some(o) = swapped_name(&l.name, &groups) {
                match by_name.get(o.as_str()) {
                    Some(src) => {
                        l.position = src.position;
                        l.vertex = src.vertex;
                        l.confidence = src.confidence;
                    }
                    // the other side is missing in this frame: the record changes sides
                    None => l.name = o,
                }
            }
        }
        let margins: BTreeMap<&str, Option<f64>> =
            plan.frames[t].iter().map(|d| (d.group, d.margin)).collect();
        out.extra.insert(
            "sequence".into(),
            serde_json::json!({"frame": t, "exchanged": groups, "margins": margins}),
        );
        for d in &plan.frames[t] {
            decisions.push(serde_json::json!({
                "frame": t, "file": name, "group": d.group, "exchanged": d.swap,
                "margin": d.margin,
                "close": d.margin.is_some_and(|m| m < 2.0 * opts.swap_cost),
            }));
        }
        let dest = a.out.join(name);
        out.write(&dest, a.force)
            .with_context(|| format!("{}: cannot write", dest.display()))?;
        fixed_frames.push(
            out.landmarks
                .iter()
                .map(|l| (l.name.clone(), DVec3::from_array(l.position)))
                .collect::<BTreeMap<_, _>>(),
        );
    }
    let (before, after) = (jumps(&frames), jumps(&fixed_frames));
    let jump_table: BTreeMap<&String, serde_json::Value> = before
        .iter()
        .map(|(n, v)| {
            let b = median_max(v.clone());
            let f = after.get(n).and_then(|v| median_max(v.clone()));
            (
                n,
                serde_json::json!({
                    "median_before": b.map(|x| x.0), "max_before": b.map(|x| x.1),
                    "median_after": f.map(|x| x.0), "max_after": f.map(|x| x.1),
                }),
            )
        })
        .collect();
    let summary = serde_json::json!({
        "bodymark_version": env!("CARGO_PKG_VERSION"),
        "input": a.input.display().to_string(),
        "units": files[0].1.units.to_string(),
        "frames": files.iter().map(|(n, _)| n).collect::<Vec<_>>(),
        "swap_cost": opts.swap_cost,
        "body_size": plan.body_size,
        "one_volume": plan.one_volume,
        "exchanged": plan.swaps(),
        "decisions": decisions,
        "jumps": jump_table,
        "failed": failed,
    });
    bodymark_data::format::write_json(&report, &summary, a.force)?;
    if !plan.one_volume {
        eprintln!(
            "warning: {}: the frames are not in one capture volume (their bodies' up axes \
             differ by more than 30°): left and right are left as detected",
            a.input.display()
        );
    }
    if !g.quiet {
        let mut said: Vec<String> = Vec::new();
        for (t, f) in plan.frames.iter().enumerate() {
            for d in f.iter().filter(|d| d.swap) {
                said.push(format!("{} in {}", d.group, files[t].0));
            }
        }
        outln!(
            "{} frames, {} exchanged{}{}; {}",
            files.len(),
            plan.swaps(),
            if said.is_empty() { "" } else { ": " },
            said.join(", "),
            report.display()
        );
    }
    if !failed.is_empty() {
        for f in &failed {
            eprintln!("error: {f}");
        }
        return Err(super::output::Failed(format!(
            "{} of {} files failed (listed above)",
            failed.len(),
            names.len()
        ))
        .into());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_sort_with_their_numbers() {
        let mut v = vec!["f10", "f2", "f1", "g", "f02b", "f2a"];
        v.sort_by(|a, b| natural_cmp(a, b));
        assert_eq!(v, ["f1", "f2", "f2a", "f02b", "f10", "g"]);
        assert_eq!(median_max(vec![3.0, 1.0, 2.0]), Some((2.0, 3.0)));
        assert_eq!(median_max(vec![]), None);
    }
}
