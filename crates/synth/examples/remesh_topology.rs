//! Topology of resampled bodies: `cargo run -p bodymark-synth --release --example
//! remesh_topology -- COUNT [VERTICES] [SEED]`. For samples `0..COUNT` of the dataset seed,
//! prints the defect counts of `bodymark_mesh` (what `bodymark info` reports) and a summary.

use bodymark_mesh::repair::find_defects;
use bodymark_mesh::topology::Topology;
use bodymark_synth::{AssetPaths, BodyModel, Generator, SynthOptions};
use rayon::prelude::*;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut a = std::env::args().skip(1);
    let count: u64 = a.next().map(|s| s.parse()).transpose()?.unwrap_or(20);
    let k: usize = a.next().map(|s| s.parse()).transpose()?.unwrap_or(2048);
    let seed: u64 = a.next().map(|s| s.parse()).transpose()?.unwrap_or(1);
    let model = BodyModel::load(&AssetPaths::discover(None)?)?;
    let gen = Generator::new(
        &model,
        SynthOptions {
            vertices: Some(k),
            ..Default::default()
        },
    );
    let rows: Vec<(u64, usize, String, bool)> = (0..count)
        .into_par_iter()
        .map(|i| {
            let s = gen.sample(seed, i).expect("sample");
            let t = Topology::new(&s.mesh);
            let d = find_defects(&s.mesh, &t);
            let sm = t.summary();
            let clean = d.is_clean()
                && sm.closed
                && sm.components == 1
                && sm.euler_characteristic == 2
                && t.is_consistently_oriented();
            let line = format!(
                "{i}: {} v, boundary loops {} ({:?} v), comps {}, nm edges {}, nm vertices {}, dup {}, zero-area {}, inconsistent {}, chi {}",
                s.mesh.vertex_count(),
                sm.boundary_loops,
                sm.boundary_loop_vertices,
                sm.components,
                d.non_manifold_edges,
                d.non_manifold_vertices,
                d.duplicate_faces,
                d.zero_area_faces,
                d.inconsistent_edges,
                sm.euler_characteristic
            );
            (i, s.mesh.vertex_count(), line, clean)
        })
        .collect();
    for r in &rows {
        if !r.3 {
            println!("{}", r.2);
        }
    }
    let nv: Vec<usize> = rows.iter().map(|r| r.1).collect();
    println!(
        "{} of {count} clean closed genus-0 manifolds; vertices {}..{} (mean {:.1})",
        rows.iter().filter(|r| r.3).count(),
        nv.iter().min().unwrap_or(&0),
        nv.iter().max().unwrap_or(&0),
        nv.iter().sum::<usize>() as f64 / count.max(1) as f64
    );
    Ok(())
}
