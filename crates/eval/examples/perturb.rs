//! Write a copy of a dataset's landmarks, each moved a given distance along the surface
//! (straightest geodesics in deterministic directions): a prediction set with a known
//! geodesic error, for checking `bodymark eval`.
//!
//! `cargo run -p bodymark-eval --example perturb -- TRUTH_DIR OUT_DIR DISTANCE`
//! (DISTANCE in the meshes' units).
use bodymark_data::dataset::Dataset;
use bodymark_eval::surface_walk::SurfaceWalker;
use bodymark_mesh::{bvh::Bvh, DVec3};
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [truth, out, dist] = args.as_slice() else {
        return Err("usage: perturb TRUTH_DIR OUT_DIR DISTANCE".into());
    };
    let distance: f64 = dist.parse()?;
    let out = PathBuf::from(out);
    std::fs::create_dir_all(&out)?;
    let ds = Dataset::open(std::path::Path::new(truth))?;
    let (mut walks, mut turned) = (0usize, 0usize);
    for s in &ds.samples {
        let mesh = s.load_mesh()?;
        let bvh = Bvh::new(&mesh);
        let walker = SurfaceWalker::new(&mesh);
        let mut file = s.load_truth()?;
        for (i, rec) in file.landmarks.iter_mut().enumerate() {
            let hit = bvh.closest_point(DVec3::from_array(rec.position));
            let f = hit.point.face as usize;
            let [x, y, _] = mesh.triangle(f);
            let u = (y - x).normalize();
            let v = mesh.face_normal(f).cross(u);
            // Turn until the walk does not run into a hole of the mesh.
            for k in 0..24 {
                let a = 1.3 * i as f64 + 0.5 * k as f64;
                let end = walker.walk(&hit.point, u * a.cos() + v * a.sin(), distance)?;
                if !end.hit_boundary {
                    rec.position = end.position.to_array();
                    turned += usize::from(k > 0);
                    break;
                }
            }
            walks += 1;
        }
        file.write(&out.join(format!("{}.landmarks.json", s.stem)), true)?;
    }
    println!("moved {walks} landmarks by {distance} ({turned} turned away from a hole)");
    Ok(())
}
