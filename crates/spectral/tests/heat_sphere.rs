//! Accuracy acceptance of issue 3: heat-method distances on a 10k-vertex sphere.

use bodymark_mesh::shapes;
use bodymark_spectral::geodesic::{HeatDistanceSolver, HeatOptions};

#[test]
fn heat_distances_on_a_10k_sphere_are_within_one_percent_of_great_circles() {
    let r = 1.3;
    let mesh = shapes::icosphere(r, 5);
    assert_eq!(mesh.vertex_count(), 10242);
    let solver = HeatDistanceSolver::new(&mesh, HeatOptions::default()).unwrap();
    for source in [0u32, 777, 5000] {
        let d = solver.distance_from_vertices(&[source]);
        let p0 = mesh.positions[source as usize].normalize();
        let (mut worst_abs, mut sum_rel, mut count) = (0.0f64, 0.0, 0usize);
        for (i, p) in mesh.positions.iter().enumerate() {
            let exact = r * p0.dot(p.normalize()).clamp(-1.0, 1.0).acos();
            worst_abs = worst_abs.max((d[i] - exact).abs());
            if exact > 0.05 * r {
                sum_rel += (d[i] - exact).abs() / exact;
                count += 1;
            }
        }
        let mean_rel = sum_rel / count as f64;
        // Largest error under 1% of the largest distance (πr); mean relative error under 1%.
        assert!(
            worst_abs < 0.01 * std::f64::consts::PI * r,
            "source {source}: worst error {worst_abs}"
        );
        assert!(
            mean_rel < 0.01,
            "source {source}: mean relative error {mean_rel}"
        );
    }
}
