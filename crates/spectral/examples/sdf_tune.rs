//! SDF tuning harness: `cargo run --release --example sdf_tune -p bodymark-spectral -- MESH
//! [RAYS_PER_RING...]`. Prints the CPU time per setting and the relative deviation from the
//! first setting; with `SDF_CSV=prefix` writes `prefix{rays}.csv` (one row per vertex).

use bodymark_mesh::bvh::Bvh;
use bodymark_mesh::io;
use bodymark_spectral::sdf;

mod common;
use common::cpu_time;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mesh = io::read(std::path::Path::new(&args[0])).expect("read mesh");
    let rays: Vec<usize> = args[1..].iter().map(|s| s.parse().unwrap()).collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    pool.install(|| {
        let mut reference: Option<faer::Mat<f64>> = None;
        for &r in &rays {
            let opts = sdf::SdfOptions {
                rays_per_ring: r,
                ..Default::default()
            };
            let mut best = f64::INFINITY;
            let mut out = None;
            for _ in 0..3 {
                let c = cpu_time();
                let bvh = Bvh::new(&mesh);
                let m = sdf::shape_diameter_with(&mesh, &bvh, &opts);
                best = best.min(cpu_time() - c);
                out = Some(m);
            }
            let m = out.unwrap();
            if let Ok(prefix) = std::env::var("SDF_CSV") {
                let mut s = String::new();
                for i in 0..m.nrows() {
                    let row: Vec<String> =
                        (0..m.ncols()).map(|c| format!("{}", m[(i, c)])).collect();
                    s.push_str(&row.join(","));
                    s.push('\n');
                }
                std::fs::write(format!("{prefix}{r}.csv"), s).unwrap();
            }
            let dev = reference.as_ref().map(|a| {
                let mut d: Vec<f64> = (0..m.nrows())
                    .flat_map(|i| (0..m.ncols()).map(move |c| (i, c)))
                    .map(|(i, c)| (m[(i, c)] - a[(i, c)]).abs() / a[(i, c)].abs().max(1e-12))
                    .collect();
                d.sort_by(|a, b| a.total_cmp(b));
                (d[d.len() / 2], d[d.len() * 95 / 100])
            });
            println!(
                "rays/ring {r}: {:.1} ms cpu; vs first: {:?}",
                best * 1e3,
                dev
            );
            if reference.is_none() {
                reference = Some(m);
            }
        }
    });
}
