//! Paper 002's experiments on a labelled dataset: `heatkp`'s Table 1 (classification error of
//! HKS/DHKS × K-NN/dissimilarity, full and merged labels, leave-subject-out), Fig. 2 (maxima
//! per scale), Fig. 6 (sensitivity per class), and the coverage of each landmark (share of
//! bodies with a salient point within 5% of the diameter of it: what any classifier can get).
//!
//!     cargo run --release -p bodymark-landmark --example heatkp_experiments -- DATA_DIR [key=value ...]
//!
//! `key=value` are `bodymark train --method heatkp --set` settings (e.g. `scales=100+25+1`).

use bodymark_data::catalog;
use bodymark_data::dataset::Dataset;
use bodymark_landmark::heatkp::{self, experiments, HeatKpSettings};
use bodymark_landmark::TrainOptions;
use rayon::prelude::*;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let dir = args
        .next()
        .ok_or("usage: heatkp_experiments DATA_DIR [key=value ...]")?;
    let mut opts = TrainOptions::default();
    for kv in args {
        let (k, v) = kv.split_once('=').ok_or("settings are key=value")?;
        let value = serde_json::from_str(v).unwrap_or(serde_json::Value::String(v.to_string()));
        opts.settings.insert(k.to_string(), value);
    }
    let settings = HeatKpSettings::from_options(&opts)?;
    let ds = Dataset::open(std::path::Path::new(&dir))?;
    let bodies: Vec<heatkp::LabelledBody> = ds
        .samples
        .par_iter()
        .filter_map(|s| heatkp::labelled_body(s, &opts.landmarks, &settings).ok())
        .collect();
    println!(
        "# heatkp experiments on {} ({} usable bodies)\n",
        ds.name(),
        bodies.len()
    );
    let ex = experiments::cross_validate(&bodies, &settings, 5, 0)?;
    println!("{}", ex.markdown());
    println!("\n| landmark | bodies with a salient point within 5% of it |\n|---|---:|");
    for def in catalog::LANDMARKS.iter() {
        let n = bodies
            .iter()
            .filter(|b| {
                b.truth.iter().find(|t| t.0 == def.name).is_some_and(|t| {
                    b.points
                        .points
                        .iter()
                        .any(|p| t.1[p.vertex as usize] as f64 <= settings.correct_within)
                })
            })
            .count();
        println!(
            "| {} | {:.2} |",
            def.name,
            n as f64 / bodies.len().max(1) as f64
        );
    }
    Ok(())
}
