//! Time the geodesic solver on a mesh: `cargo run --release -p bodymark-eval --example
//! geodesic_timing -- MESH`.
use bodymark_eval::geodesic::{GeodesicOracle, SteinerGeodesicSolver, SteinerOptions};
use std::time::Instant;
fn main() {
    let path = std::env::args()
        .nth(1)
        .expect("usage: geodesic_timing MESH");
    let mesh = bodymark_mesh::io::read(std::path::Path::new(&path)).expect("readable mesh");
    let t = Instant::now();
    let s = SteinerGeodesicSolver::new(&mesh, SteinerOptions::default()).expect("solver");
    println!("setup {:.3} s", t.elapsed().as_secs_f64());
    let t = Instant::now();
    let d = s.diameter().expect("diameter");
    println!("diameter {d:.4} in {:.3} s", t.elapsed().as_secs_f64());
}
