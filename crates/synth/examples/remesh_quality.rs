//! Resampling quality on the rest template: vertex count, boundary edges, components.
use bodymark_synth::voronoi_remesh::{levels_for, resample, FineTopology};
use bodymark_synth::{AssetPaths, BodyModel};
use rand::SeedableRng;
use std::collections::HashMap;
fn main() {
    let m = BodyModel::load(&AssetPaths::discover(None).unwrap()).unwrap();
    let mesh = m.skin.mesh(m.skin.pick(&m.template));
    for k in [500usize, 2048, 5000, 13348, 20000] {
        let top = FineTopology::new(
            mesh.vertex_count(),
            &mesh.faces,
            levels_for(mesh.vertex_count(), k),
        );
        let t = std::time::Instant::now();
        let r = resample(
            &top,
            &mesh.positions,
            k,
            &mut rand_chacha::ChaCha8Rng::seed_from_u64(k as u64),
        );
        let dt = t.elapsed().as_secs_f64() * 1e3;
        let mut e: HashMap<(u32, u32), usize> = HashMap::new();
        for f in &r.faces {
            for i in 0..3 {
                let (a, b) = (f[i], f[(i + 1) % 3]);
                *e.entry((a.min(b), a.max(b))).or_default() += 1;
            }
        }
        let bnd = e.values().filter(|&&c| c == 1).count();
        let nm = e.values().filter(|&&c| c > 2).count();
        // components
        let n = r.positions.len();
        let mut parent: Vec<usize> = (0..n).collect();
        fn find(p: &mut [usize], x: usize) -> usize {
            let mut x = x;
            while p[x] != x {
                p[x] = p[p[x]];
                x = p[x];
            }
            x
        }
        for f in &r.faces {
            let a = find(&mut parent, f[0] as usize);
            for &v in &f[1..] {
                let b = find(&mut parent, v as usize);
                parent[b] = a;
            }
        }
        let comps = (0..n).filter(|&v| find(&mut parent, v) == v).count();
        let bm = bodymark_mesh::Mesh::new(r.positions.clone(), r.faces.clone()).unwrap();
        println!("K={k}: {n} vertices, {} faces, {bnd} boundary edges, {nm} non-manifold, {comps} components, volume {:.4} vs {:.4}, {dt:.0} ms (levels {})", r.faces.len(), bm.signed_volume(), mesh.signed_volume(), levels_for(mesh.vertex_count(), k));
    }
}
