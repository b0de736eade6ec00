//! Paper 003's alignment choice, made automatic: on each body of a labelled dataset, the
//! alignment of the canonical form that `mrf`'s network likelihood picks against the one the
//! ground truth picks, and how often they agree.
//!
//!     cargo run --release -p bodymark-landmark --example mrf_alignment -- MODEL DATA_DIR [-v]
//!
//! `MODEL` is an `mrf` model file, or `builtin`.

use bodymark_data::dataset::Dataset;
use bodymark_landmark::mrf::{self, experiments, Mrf};
use bodymark_landmark::ModelFile;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [model, dir, rest @ ..] = args.as_slice() else {
        return Err("usage: mrf_alignment MODEL|builtin DATA_DIR [-v]".into());
    };
    let verbose = rest.iter().any(|a| a == "-v");
    let file = if model == "builtin" {
        ModelFile::from_bytes(mrf::DEFAULT_MODEL, std::path::Path::new("<embedded mrf>"))?
    } else {
        ModelFile::read(std::path::Path::new(model))?
    };
    let m = Mrf::from_model(&file)?;
    let ds = Dataset::open(std::path::Path::new(dir))?;
    let mut c = experiments::alignment_choices(&m, &ds)?;
    c.sort_by(|a, b| a.stem.cmp(&b.stem));
    if verbose {
        println!("| sample | chosen | truth | confidence | margin | covered |\n|---|---:|---:|---:|---:|---:|");
        for x in &c {
            println!(
                "| {} | {} | {} | {:.3} | {:.1} | {}/{} |",
                x.stem, x.chosen, x.truth, x.confidence, x.margin, x.covered, x.landmarks
            );
        }
        println!();
    }
    let n = c.len().max(1) as f64;
    let exact = c.iter().filter(|x| x.chosen == x.truth).count();
    let axis = c.iter().filter(|x| x.axis_agrees()).count();
    println!(
        "{}: {} bodies; the likelihood's alignment is the truth's on {} ({:.0}%), its head–feet \
         axis on {} ({:.0}%); median confidence {:.3}",
        ds.name(),
        c.len(),
        exact,
        100.0 * exact as f64 / n,
        axis,
        100.0 * axis as f64 / n,
        {
            let mut v: Vec<f64> = c.iter().map(|x| x.confidence).collect();
            v.sort_by(|a, b| a.total_cmp(b));
            v.get(v.len() / 2).copied().unwrap_or(0.0)
        }
    );
    Ok(())
}
