//! Time sample generation: `cargo run -p bodymark-synth --release --example synth_bench --
//! COUNT [VERTICES] [THREADS]`. Prints bodies per second and per-stage checks.

use bodymark_synth::{AssetPaths, BodyModel, Generator, SynthOptions};
use rayon::prelude::*;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut a = std::env::args().skip(1);
    let count: u64 = a.next().map(|s| s.parse()).transpose()?.unwrap_or(100);
    let vertices: Option<usize> = a.next().and_then(|s| s.parse().ok()).filter(|&k| k > 0);
    let threads: usize = a.next().map(|s| s.parse()).transpose()?.unwrap_or(0);
    if threads > 0 {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build_global()?;
    }
    let t0 = std::time::Instant::now();
    let model = BodyModel::load(&AssetPaths::discover(None)?)?;
    let load = t0.elapsed().as_secs_f64();
    let gen = Generator::new(
        &model,
        SynthOptions {
            vertices,
            ..Default::default()
        },
    );
    let t1 = std::time::Instant::now();
    let stats: Vec<(usize, u32, f64)> = (0..count)
        .into_par_iter()
        .map(|i| {
            let s = gen.sample(1, i).expect("sample");
            (
                s.mesh.vertex_count(),
                s.meta.pose_rejections,
                s.meta.stature_m,
            )
        })
        .collect();
    let dt = t1.elapsed().as_secs_f64();
    let rej: u32 = stats.iter().map(|s| s.1).sum();
    println!(
        "{count} bodies ({:?} vertices) in {dt:.2} s = {:.1} ms/body on {} threads (load {load:.2} s); mean {:.0} vertices; {rej} pose rejections",
        vertices,
        1000.0 * dt / count as f64,
        rayon::current_num_threads(),
        stats.iter().map(|s| s.0).sum::<usize>() as f64 / count as f64
    );
    Ok(())
}
