//! Timings of the mesh core on synthetic meshes (stable harness, no nightly needed).
//!
//! ```text
//! cargo bench -p bodymark-mesh --bench mesh_bench            # all
//! cargo bench -p bodymark-mesh --bench mesh_bench -- io      # only names containing "io"
//! ```
//! Prints the best of a few runs for each case; record the machine with the numbers.

use bodymark_mesh::{io, shapes, Mesh};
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

fn main() {
    let filter: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with('-'))
        .collect();
    let want = |name: &str| filter.is_empty() || filter.iter().any(|f| name.contains(f.as_str()));
    if want("io") {
        bench_io();
    }
}
