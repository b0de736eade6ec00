//! Where a tiny perturbation changes the `phds` pipeline: compares the working mesh, the
//! segmentation and the landmarks of two meshes (e.g. a body and a copy with 1 nm noise).
//!
//! `cargo run --release -p bodymark-landmark --example stability_probe -- A.ply B.ply`
use bodymark_landmark::phds::working_mesh::WorkingMesh;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let a = bodymark_mesh::io::read(args[0].as_ref())?;
    let b = bodymark_mesh::io::read(args[1].as_ref())?;
    let (wa, wb) = (WorkingMesh::new(&a, 2048)?, WorkingMesh::new(&b, 2048)?);
    let (ma, mb) = (&wa.mesh, &wb.mesh);
    let same_topology = ma.faces == mb.faces;
    let max_dx = if ma.vertex_count() == mb.vertex_count() {
        ma.positions
            .iter()
            .zip(&mb.positions)
            .map(|(x, y)| (*x - *y).length())
            .fold(0.0, f64::max)
    } else {
        f64::NAN
    };
    println!(
        "working: {} / {} vertices, same faces: {same_topology}, max vertex offset {max_dx:.3e}",
        ma.vertex_count(),
        mb.vertex_count()
    );
    {
        // Vertices of one working mesh with no vertex of the other within 1 µm.
        let bvh_b = bodymark_mesh::bvh::Bvh::new(mb);
        let lonely = ma
            .positions
            .iter()
            .filter(|&&x| {
                bvh_b
                    .try_closest_point(x)
                    .map(|h| (mb.point_at(&h.point) - x).length() > 1e-6)
                    .unwrap_or(true)
            })
            .count();
        let quality = |m: &bodymark_mesh::Mesh| {
            let mut q: Vec<f64> = (0..m.face_count())
                .map(|f| {
                    let [a, b, c] = m.triangle(f);
                    let l = (b - a)
                        .length_squared()
                        .max((c - b).length_squared())
                        .max((a - c).length_squared());
                    (b - a).cross(c - a).length() / l
                })
                .collect();
            q.sort_by(f64::total_cmp);
            format!("{:.2e} {:.2e} {:.2e}", q[0], q[1], q[2])
        };
        println!("worst face qualities A {} / B {}", quality(ma), quality(mb));
        println!(
            "input worst qualities A {} / B {}",
            quality(&a),
            quality(&b)
        );
        println!("working vertices of A not within 1 um of B's surface: {lonely}");
        println!(
            "decision grids: {} {}",
            bodymark_landmark::phds::working_mesh::decision_grid(&a),
            bodymark_landmark::phds::working_mesh::decision_grid(&b)
        );
    }
    {
        use bodymark_mesh::repair::{repair, RepairOptions};
        use bodymark_mesh::simplify::{simplify, SimplifyOptions};
        let bare = |m: &bodymark_mesh::Mesh| bodymark_mesh::Mesh {
            positions: m.positions.clone(),
            faces: m.faces.clone(),
            ..Default::default()
        };
        let (ra, _) = repair(bare(&a), &RepairOptions::default())?;
        let (rb, _) = repair(bare(&b), &RepairOptions::default())?;
        println!("repaired faces equal: {}", ra.faces == rb.faces);
        let g = bodymark_landmark::phds::working_mesh::decision_grid(&ra);
        let snap = |m: &bodymark_mesh::Mesh| bodymark_mesh::Mesh {
            positions: m.positions.iter().map(|p| (*p / g).round() * g).collect(),
            faces: m.faces.clone(),
            ..Default::default()
        };
        let (sa, sb) = (snap(&ra), snap(&rb));
        println!("snapped equal: {}", sa == sb);
        let (xa, xb) = (
            simplify(&sa, 2048, &SimplifyOptions::default())?,
            simplify(&sb, 2048, &SimplifyOptions::default())?,
        );
        println!(
            "simplified equal: {} {}",
            xa.mesh.faces == xb.mesh.faces,
            xa.original_vertex == xb.original_vertex
        );
    }
    let seg = bodymark_segment::Segmenter::default_model()?;
    let (sa, sb) = (seg.segment_working(ma)?, seg.segment_working(mb)?);
    if same_topology {
        let diff = sa
            .working
            .parts14
            .iter()
            .zip(&sb.working.parts14)
            .filter(|(x, y)| x != y)
            .count();
        println!("segmentation: {diff} working vertices change part");
    }
    println!(
        "frame up {:.2e} front {:.2e}",
        (sa.frame.up - sb.frame.up).length(),
        (sa.frame.front - sb.frame.front).length()
    );
    let phds = bodymark_landmark::phds::builtin()?;
    let (pa, pb) = (phds.predict(&a)?, phds.predict(&b)?);
    let mut d: Vec<(f64, &str)> = pa
        .landmarks
        .iter()
        .filter_map(|x| {
            pb.get(x.name)
                .map(|y| ((x.position - y.position).length() * 1000.0, x.name))
        })
        .collect();
    d.sort_by(|x, y| y.0.total_cmp(&x.0));
    for (mm, n) in d.iter().take(6) {
        println!("  {n}: {mm:.1} mm");
    }
    Ok(())
}
