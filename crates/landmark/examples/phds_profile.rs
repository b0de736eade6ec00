//! Time the stages of `phds` feature extraction on one dataset sample (ground-truth parts).
//!
//! ```text
//! RAYON_NUM_THREADS=1 cargo run --release -p bodymark-landmark --example phds_profile -- DIR [STEM]
//! ```

use bodymark_data::dataset::Dataset;
use bodymark_landmark::phds::working_mesh::WorkingMesh;
use bodymark_landmark::phds::{parts14_of, transfer_labels, vertex_features, FeatureSettings};
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let ds = Dataset::open(std::path::Path::new(&args[0])).unwrap();
    let s = match args.get(1) {
        Some(stem) => ds.samples.iter().find(|s| &s.stem == stem).unwrap(),
        None => &ds.samples[0],
    };
    let mesh = s.load_mesh().unwrap();
    let parts = parts14_of(&s.load_parts().unwrap().unwrap()).unwrap();
    let t = Instant::now();
    let w = WorkingMesh::new(&mesh, 2048).unwrap();
    println!(
        "working mesh {} -> {} vertices: {:.3} s",
        mesh.vertex_count(),
        w.mesh.vertex_count(),
        t.elapsed().as_secs_f64()
    );
    let t = Instant::now();
    let p = transfer_labels(&mesh, &parts, &w.mesh);
    println!("label transfer: {:.3} s", t.elapsed().as_secs_f64());
    let t = Instant::now();
    let f = vertex_features(&w.mesh, &p, &FeatureSettings::default()).unwrap();
    println!("features: {:.3} s", t.elapsed().as_secs_f64());
    for (k, v) in &f.timings {
        println!("  {k}: {v:.3} s");
    }
}
