//! How close a reconstruction from points comes to the surface they were drawn from.
//!
//! `cargo run --release -p bodymark-cloud --example cloud_quality -- MESH [POINTS] [NOISE_MM]
//! [normals|none] [CELL_MM] [OUT]` draws POINTS points (default 100,000) over MESH (in metres) with
//! Gaussian noise of NOISE_MM mm, reconstructs, and prints each stage's time and the
//! distances between the two surfaces both ways (mean, 95th percentile, max, in mm).

use bodymark_cloud::{reconstruct, ReconstructOptions};
use bodymark_mesh::bvh::Bvh;
use bodymark_mesh::sample::sample_surface;
use bodymark_mesh::DVec3;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

fn stats(mut d: Vec<f64>) -> String {
    d.sort_by(f64::total_cmp);
    let mean = d.iter().sum::<f64>() / d.len() as f64;
    format!(
        "mean {:.2} p95 {:.2} max {:.2}",
        mean * 1e3,
        d[d.len() * 95 / 100] * 1e3,
        d[d.len() - 1] * 1e3
    )
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mesh = bodymark_mesh::io::read(std::path::Path::new(&args[1])).expect("mesh");
    let n: usize = args.get(2).map_or(100_000, |s| s.parse().expect("POINTS"));
    let noise: f64 = args.get(3).map_or(1.0, |s| s.parse().expect("NOISE_MM")) * 1e-3;
    let with_normals = args.get(4).is_none_or(|s| s == "normals");
    let cell = args
        .get(5)
        .filter(|s| s.as_str() != "auto")
        .map(|s| s.parse::<f64>().expect("cell mm") * 1e-3);
    let s = sample_surface(&mesh, n, 1);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
    let g = Normal::new(0.0, noise.max(1e-12)).expect("sigma");
    let pts: Vec<DVec3> = s
        .iter()
        .map(|p| {
            p.position + DVec3::new(g.sample(&mut rng), g.sample(&mut rng), g.sample(&mut rng))
        })
        .collect();
    let nrm: Vec<DVec3> = s.iter().map(|p| p.normal).collect();
    let opts = ReconstructOptions {
        cell,
        ..Default::default()
    };
    let t = std::time::Instant::now();
    let r = reconstruct(&pts, with_normals.then_some(&nrm[..]), &opts).expect("reconstruct");
    let total = t.elapsed().as_secs_f64();
    println!("{:?}", r.report);
    println!(
        "total {total:.2} s; {} vertices {} faces",
        r.mesh.vertex_count(),
        r.mesh.face_count()
    );
    let truth = Bvh::new(&mesh);
    let rec = Bvh::new(&r.mesh);
    let to_truth: Vec<f64> = r
        .mesh
        .positions
        .iter()
        .map(|&p| truth.closest_point(p).distance)
        .collect();
    let to_rec: Vec<f64> = mesh
        .positions
        .iter()
        .map(|&p| rec.closest_point(p).distance)
        .collect();
    println!("reconstruction -> truth: {}", stats(to_truth));
    println!("truth -> reconstruction: {}", stats(to_rec));
    // Orientation: the reconstruction's face normals against the truth's nearest face.
    let wrong = (0..r.mesh.face_count())
        .filter(|&f| {
            let [a, b, c] = r.mesh.triangle(f);
            let hit = truth.closest_point((a + b + c) / 3.0);
            r.mesh
                .face_normal(f)
                .dot(mesh.face_normal(hit.point.face as usize))
                < 0.0
        })
        .count();
    println!(
        "faces facing against the truth: {:.2}%",
        100.0 * wrong as f64 / r.mesh.face_count() as f64
    );
    if let Some(out) = args.get(6) {
        bodymark_mesh::io::write(std::path::Path::new(out), &r.mesh).expect("write");
    }
}
