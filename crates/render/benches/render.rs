//! Timing of `render` on analytic meshes (plain `main`, no harness):
//! `cargo bench -p bodymark-render` prints the median of several runs per case.

use bodymark_mesh::{shapes, DVec3, Mesh};
use bodymark_render::{render, Coloring, Marker, RenderOptions, View};
use std::time::Instant;

fn case(name: &str, mesh: &Mesh, views: Vec<View>, size: u32, markers: &[Marker]) {
    let opts = RenderOptions {
        width: size,
        height: size,
        views,
        up: Some(DVec3::Z),
        front: Some(DVec3::NEG_Y),
        ..Default::default()
    };
    let mut times = Vec::new();
    for _ in 0..5 {
        let t = Instant::now();
        let img = render(mesh, &Coloring::default(), markers, &opts).expect("render");
        times.push(t.elapsed().as_secs_f64());
        std::hint::black_box(img);
    }
    times.sort_by(f64::total_cmp);
    println!(
        "{name:<40} {:>8} faces  {:>4}×{:<4} × {} views  median {:7.1} ms  (min {:.1})",
        mesh.face_count(),
        size,
        size,
        opts.views.len(),
        times[2] * 1e3,
        times[0] * 1e3
    );
}

fn main() {
    let markers: Vec<Marker> = (0..44)
        .map(|i| {
            let a = i as f64 * 0.4;
            Marker::new(
                format!("landmark_{i}_l"),
                DVec3::new(a.cos(), -a.sin().abs(), (i as f64 / 22.0) - 1.0).normalize(),
            )
        })
        .collect();
    let torus = shapes::torus(1.0, 0.35, 320, 160); // 102 400 faces
    let sphere = shapes::icosphere(1.0, 6); // 81 920 faces
    case(
        "torus, front+side",
        &torus,
        vec![View::Front, View::Left],
        800,
        &[],
    );
    case(
        "torus, front+side, 44 markers",
        &torus,
        vec![View::Front, View::Left],
        800,
        &markers,
    );
    case(
        "icosphere 6, front+side+back",
        &sphere,
        vec![View::Front, View::Left, View::Back],
        800,
        &markers,
    );
    case(
        "torus, front, 1600 px",
        &torus,
        vec![View::Front],
        1600,
        &[],
    );
}
