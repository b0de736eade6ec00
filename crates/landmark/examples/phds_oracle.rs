//! Train `phds` on one dataset directory and score it on another with the ground-truth
//! segments (an "oracle segmentation" run for development and ablations).
//!
//! ```text
//! cargo run --release -p bodymark-landmark --example phds_oracle -- TRAIN_DIR TEST_DIR \
//!     [--landmarks SET] [--set key=value ...] [--save MODEL] [--json OUT.json] \
//!     [--pred PRED_DIR] [--model MODEL] [--predicted-parts]
//! ```
//! Errors are geodesic distances on the test mesh (heat method, from the truth to the
//! prediction), divided by its geodesic diameter. `--pred` also writes one
//! `STEM.landmarks.json` per test body for `bodymark eval`; `--model` skips training; `--predicted-parts`
//! runs the embedded segmenter instead of using the ground-truth segments.

use bodymark_data::catalog;
use bodymark_data::dataset::Dataset;
use bodymark_landmark::phds::{parts14_of, Phds, PhdsSettings};
use bodymark_landmark::Landmarker;
use bodymark_mesh::bvh::Bvh;
use bodymark_mesh::DVec3;
use bodymark_spectral::geodesic::{HeatDistanceSolver, HeatOptions};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut pos = Vec::new();
    let mut set = BTreeMap::new();
    let mut landmarks = "all".to_string();
    let mut save = None;
    let mut json_out = None;
    let mut pred_dir: Option<PathBuf> = None;
    let mut load = None;
    let mut predicted_parts = false;
    let mut i = 0;
    while i < args.len() {
        match args[i].as_str() {
            "--set" => {
                let (k, v) = args[i + 1].split_once('=').expect("--set key=value");
                set.insert(k.to_string(), serde_json::Value::String(v.to_string()));
                i += 1;
            }
            "--landmarks" => {
                landmarks = args[i + 1].clone();
                i += 1;
            }
            "--save" => {
                save = Some(PathBuf::from(&args[i + 1]));
                i += 1;
            }
            "--json" => {
                json_out = Some(PathBuf::from(&args[i + 1]));
                i += 1;
            }
            "--pred" => {
                pred_dir = Some(PathBuf::from(&args[i + 1]));
                i += 1;
            }
            "--predicted-parts" => predicted_parts = true,
            "--model" => {
                load = Some(PathBuf::from(&args[i + 1]));
                i += 1;
            }
            a => pos.push(a.to_string()),
        }
        i += 1;
    }
    let train = Dataset::open(std::path::Path::new(&pos[0])).unwrap();
    let test = Dataset::open(std::path::Path::new(&pos[1])).unwrap();
    let names = catalog::landmark_set(&landmarks).unwrap();
    let settings = PhdsSettings::from_overrides(&set).unwrap();
    let t = Instant::now();
    let model = match &load {
        Some(p) => Phds::from_model(&bodymark_landmark::ModelFile::read(p).unwrap()).unwrap(),
        None => Phds::fit(&train, &names, &settings, 0, false).unwrap(),
    };
    let train_s = t.elapsed().as_secs_f64();
    eprintln!("trained on {} bodies in {train_s:.1} s", train.len());
    if let Some(d) = &pred_dir {
        std::fs::create_dir_all(d).unwrap();
    }
    if let Some(p) = &save {
        model.to_model().unwrap().write(p, true).unwrap();
    }
    let mut errs: BTreeMap<&str, Vec<f64>> = BTreeMap::new();
    let mut swaps = 0usize;
    let mut bodies_with_swap = 0usize;
    let mut stage: BTreeMap<String, f64> = BTreeMap::new();
    for s in &test.samples {
        let mesh = s.load_mesh().unwrap();
        let truth = s.load_truth().unwrap();
        let parts = parts14_of(&s.load_parts().unwrap().unwrap()).unwrap();
        let pred = if predicted_parts {
            model.predict(&mesh).unwrap()
        } else {
            model.predict_with_parts(&mesh, &parts).unwrap()
        };
        if let Some(d) = &pred_dir {
            let mesh_name = s
                .mesh_path
                .file_name()
                .unwrap()
                .to_string_lossy()
                .to_string();
            pred.to_landmark_file(&mesh_name, truth.units, "phds")
                .write(&d.join(format!("{}.landmarks.json", s.stem)), true)
                .unwrap();
        }
        for st in &pred.timings {
            *stage.entry(st.stage.clone()).or_default() += st.seconds;
        }
        let heat = HeatDistanceSolver::new(&mesh, HeatOptions::default()).unwrap();
        let dia = heat.diameter();
        let bvh = Bvh::new(&mesh);
        let mut body_swap = false;
        for d in &pred.landmarks {
            let Some(t) = truth.get(d.name) else { continue };
            let tp = bvh.closest_point(DVec3::from_array(t.position)).point;
            let field = heat.distance_from_points(&[tp]);
            let e = heat.interpolate(&field, &d.point) / dia;
            errs.entry(d.name).or_default().push(e);
            if let Some(m) = catalog::mirror_name(d.name) {
                if let Some(mt) = truth.get(m) {
                    let mp = bvh.closest_point(DVec3::from_array(mt.position)).point;
                    let mf = heat.distance_from_points(&[mp]);
                    if heat.interpolate(&mf, &d.point) < heat.interpolate(&field, &d.point) {
                        swaps += 1;
                        body_swap = true;
                    }
                }
            }
        }
        bodies_with_swap += usize::from(body_swap);
    }
    let all: Vec<f64> = errs.values().flatten().copied().collect();
    let mean = all.iter().sum::<f64>() / all.len() as f64;
    let pck = all.iter().filter(|&&e| e <= 0.01).count() as f64 / all.len() as f64;
    println!("landmark                 mean     pck@0.01");
    let mut per = serde_json::Map::new();
    for (n, v) in &errs {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        let p = v.iter().filter(|&&e| e <= 0.01).count() as f64 / v.len() as f64;
        println!("{n:<22} {m:>8.4} {p:>8.2}");
        per.insert(n.to_string(), serde_json::json!({"mean": m, "pck01": p}));
    }
    let n_test = test.len() as f64;
    println!(
        "ALL mean {mean:.4} pck@0.01 {pck:.3}  swaps {swaps} (bodies with a swap {bodies_with_swap}/{})  train {train_s:.1}s",
        test.len()
    );
    for (k, v) in &stage {
        println!("  stage {k}: {:.3} s/body", v / n_test);
    }
    if let Some(p) = json_out {
        let j = serde_json::json!({"mean": mean, "pck01": pck, "swaps": swaps,
            "bodies_with_swap": bodies_with_swap, "train_seconds": train_s, "per_landmark": per,
            "stages": stage.iter().map(|(k, v)| (k.clone(), v / n_test)).collect::<BTreeMap<_,_>>()});
        std::fs::write(p, serde_json::to_string_pretty(&j).unwrap()).unwrap();
    }
}
