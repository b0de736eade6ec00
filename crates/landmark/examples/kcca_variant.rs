//! Write a copy of a `kcca` model with detection-time settings changed, for the ablations of
//! `reports/kcca/` without retraining:
//!
//! `cargo run --example kcca_variant -- IN.bmmodel OUT.bmmodel constraints=false search=cost`

use bodymark_landmark::kcca::Kcca;
use bodymark_landmark::{Landmarker, ModelFile};
use std::collections::BTreeMap;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 2 {
        return Err("usage: kcca_variant IN.bmmodel OUT.bmmodel [key=value ...]".into());
    }
    let model = Kcca::from_model(&ModelFile::read(std::path::Path::new(&args[0]))?)?;
    let mut overrides = BTreeMap::new();
    for kv in &args[2..] {
        let (k, v) = kv
            .split_once('=')
            .ok_or_else(|| format!("'{kv}' is not key=value"))?;
        let v = serde_json::from_str(v).unwrap_or_else(|_| serde_json::Value::String(v.into()));
        overrides.insert(k.to_string(), v);
    }
    let out = model.with_detection_settings(&overrides)?;
    out.to_model()?
        .write(std::path::Path::new(&args[1]), true)?;
    Ok(())
}
