//! Timings of the mesh core on synthetic meshes (stable harness, no nightly needed).
//!
//! ```text
//! cargo bench -p bodymark-mesh --bench mesh_bench            # all
//! cargo bench -p bodymark-mesh --bench mesh_bench -- io      # only names containing "io"
//! ```
//! Prints the best of a few runs for each case; record the machine with the numbers.
//!
//! Last figures (2-core project machine shared with other jobs, load average 5–7, so wall
//! times are pessimistic): `simplify` 199,082 → 2,002 vertices in 0.55–0.72 s (default) and
//! 0.74–1.0 s (seeded); `analysis` on 998,286 vertices: topology 1.4–2.2 s, orientation
//! guesses 1.1 s, repair of the clean mesh 10.6 s, weld of its 6M-corner soup 14.6 s.

use bodymark_mesh::bvh::Bvh;
use bodymark_mesh::repair::{repair, RepairOptions};
use bodymark_mesh::simplify::{simplify, SimplifyOptions};
use bodymark_mesh::topology::Topology;
use bodymark_mesh::{io, orient, shapes, DVec3, Mesh};
use std::time::Instant;

fn best_of<T>(runs: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..runs {
        let t = Instant::now();
        let r = f();
        best = best.min(t.elapsed().as_secs_f64());
        out = Some(r);
    }
    (best, out.unwrap())
}

/// A closed sphere with about `n` vertices.
fn sphere(n: usize) -> Mesh {
    let rings = ((n as f64 / 2.0).sqrt()).round() as usize;
    shapes::uv_sphere(1.0, rings.max(3), 2 * rings.max(3))
}

fn bench_io() {
    let m = sphere(1_000_000);
    let dir = std::env::temp_dir().join(format!("bodymark-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (name, ext) in [
        ("ply binary", "ply"),
        ("obj", "obj"),
        ("off", "off"),
        ("stl binary", "stl"),
    ] {
        let path = dir.join(format!("sphere.{ext}"));
        let (tw, _) = best_of(1, || io::write(&path, &m).unwrap());
        let size = std::fs::metadata(&path).unwrap().len();
        let (tr, back) = best_of(3, || io::read(&path).unwrap());
        assert_eq!(back.face_count(), m.face_count());
        println!(
            "io/{name:<11} {} vertices, {:>5.1} MB: read {:>7.3} s, write {:>7.3} s",
            m.vertex_count(),
            size as f64 / 1e6,
            tr,
            tw
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

fn bench_simplify() {
    let m = sphere(200_000);
    for (name, opts) in [
        ("default", SimplifyOptions::default()),
        (
            "seeded",
            SimplifyOptions {
                seed: Some(1),
                ..Default::default()
            },
        ),
    ] {
        let (t, s) = best_of(3, || simplify(&m, 2000, &opts).unwrap());
        println!(
            "simplify/{name:<8} {} -> {} vertices: {t:.3} s",
            m.vertex_count(),
            s.mesh.vertex_count()
        );
    }
}

/// `n` deterministic points on a spiral over the unit sphere, scaled by `radius`.
fn spiral(n: usize, radius: f64) -> Vec<DVec3> {
    (0..n)
        .map(|i| {
            let t = i as f64 * 0.618_033_988_75 * std::f64::consts::TAU;
            let z = 1.0 - 2.0 * ((i as f64 + 0.5) / n as f64);
            let r = (1.0 - z * z).sqrt();
            DVec3::new(r * t.cos(), r * t.sin(), z) * radius
        })
        .collect()
}

fn bench_bvh() {
    let m = sphere(200_000);
    let (tb, bvh) = best_of(3, || Bvh::new(&m));
    println!("bvh/build {} faces: {tb:.3} s", m.face_count());
    for (what, radius) in [
        ("near the surface (r = 1.01)", 1.01),
        ("far off it (r = 2)", 2.0),
    ] {
        let queries = spiral(100_000, radius);
        let (t, _) = best_of(3, || {
            queries
                .iter()
                .map(|&q| bvh.closest_point(q).distance)
                .sum::<f64>()
        });
        println!(
            "bvh/closest point, {what}: {:.2} us per query (1 thread)",
            t / queries.len() as f64 * 1e6
        );
    }
    let dirs = spiral(100_000, 1.0);
    let (tr, hits) = best_of(3, || {
        dirs.iter()
            .filter(|&&d| bvh.ray_cast(DVec3::ZERO, d, 10.0).is_some())
            .count()
    });
    assert_eq!(hits, dirs.len());
    println!(
        "bvh/ray cast from the centre: {:.2} us per ray (1 thread)",
        tr / dirs.len() as f64 * 1e6
    );
}

fn bench_analysis() {
    let m = sphere(1_000_000);
    let (tt, t) = best_of(3, || Topology::new(&m));
    assert!(t.is_closed());
    let (to, _) = best_of(3, || orient::guess_frame(&m));
    let (tr, (_, report)) = best_of(1, || repair(m.clone(), &RepairOptions::default()).unwrap());
    assert!(!report.changed());
    // An unwelded soup of the same sphere (what STL-like exports give).
    let soup = Mesh {
        positions: m
            .faces
            .iter()
            .flat_map(|f| f.map(|v| m.positions[v as usize]))
            .collect(),
        faces: (0..m.face_count() as u32)
            .map(|f| [3 * f, 3 * f + 1, 3 * f + 2])
            .collect(),
        ..Default::default()
    };
    let (ts, (_, report)) = best_of(1, || {
        repair(soup.clone(), &RepairOptions::default()).unwrap()
    });
    assert_eq!(report.output_vertices, m.vertex_count());
    println!(
        "analysis/{} vertices: topology {tt:.3} s, orientation guesses {to:.3} s, repair of a clean mesh {tr:.3} s, repair (weld) of its {}-corner soup {ts:.3} s",
        m.vertex_count(),
        soup.vertex_count()
    );
}

fn main() {
    let filter: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with('-'))
        .collect();
    let want = |name: &str| filter.is_empty() || filter.iter().any(|f| name.contains(f.as_str()));
    if want("simplify") {
        bench_simplify();
    }
    if want("bvh") {
        bench_bvh();
    }
    if want("io") {
        bench_io();
    }
    if want("analysis") {
        bench_analysis();
    }
}
