//! Test meshes: closed surfaces of signed distance functions by marching tetrahedra.

use bodymark_mesh::{DVec3, Mesh};
use std::collections::HashMap;

/// The zero level set of `sdf` (negative inside) in the box `[lo, hi]` on a grid of spacing
/// `h`, by marching tetrahedra (six per cube), with shared vertices and outward faces.
pub(crate) fn polygonise(sdf: impl Fn(DVec3) -> f64, lo: DVec3, hi: DVec3, h: f64) -> Mesh {
    let dims = ((hi - lo) / h).ceil().as_uvec3() + 1;
    let (nx, ny, nz) = (dims.x as usize, dims.y as usize, dims.z as usize);
    let idx = |x: usize, y: usize, z: usize| (z * ny + y) * nx + x;
    let pos = |i: usize| {
        let x = i % nx;
        let y = (i / nx) % ny;
        let z = i / (nx * ny);
        lo + DVec3::new(x as f64, y as f64, z as f64) * h
    };
    let vals: Vec<f64> = (0..nx * ny * nz)
        .map(|i| {
            let v = sdf(pos(i));
            if v.abs() < 1e-9 {
                1e-9
            } else {
                v
            }
        })
        .collect();
    let mut verts: Vec<DVec3> = Vec::new();
    let mut edge_vertex: HashMap<(usize, usize), u32> = HashMap::new();
    let mut faces: Vec<[u32; 3]> = Vec::new();
    let mut vertex_on = |a: usize, b: usize, verts: &mut Vec<DVec3>| -> u32 {
        let key = (a.min(b), a.max(b));
        *edge_vertex.entry(key).or_insert_with(|| {
            let (va, vb) = (vals[key.0], vals[key.1]);
            let t = va / (va - vb);
            verts.push(pos(key.0).lerp(pos(key.1), t));
            (verts.len() - 1) as u32
        })
    };
    // Six tetrahedra of a cube around the main diagonal 0–6 (corner bits x=1, y=2, z=4).
    const TETS: [[usize; 4]; 6] = [
        [0, 1, 3, 7],
        [0, 3, 2, 7],
        [0, 2, 6, 7],
        [0, 6, 4, 7],
        [0, 4, 5, 7],
        [0, 5, 1, 7],
    ];
    for z in 0..nz - 1 {
        for y in 0..ny - 1 {
            for x in 0..nx - 1 {
                let c: [usize; 8] = std::array::from_fn(|k| {
                    idx(x + (k & 1), y + ((k >> 1) & 1), z + ((k >> 2) & 1))
                });
                for t in TETS {
                    let g = t.map(|k| c[k]);
                    let inside: Vec<usize> = g.iter().copied().filter(|&i| vals[i] < 0.0).collect();
                    let outside: Vec<usize> =
                        g.iter().copied().filter(|&i| vals[i] >= 0.0).collect();
                    match inside.len() {
                        1 | 3 => {
                            let (single, others) = if inside.len() == 1 {
                                (inside[0], outside.clone())
                            } else {
                                (outside[0], inside.clone())
                            };
                            let a = vertex_on(single, others[0], &mut verts);
                            let b = vertex_on(single, others[1], &mut verts);
                            let cc = vertex_on(single, others[2], &mut verts);
                            faces.push([a, b, cc]);
                        }
                        2 => {
                            let a = vertex_on(inside[0], outside[0], &mut verts);
                            let b = vertex_on(inside[0], outside[1], &mut verts);
                            let cc = vertex_on(inside[1], outside[1], &mut verts);
                            let d = vertex_on(inside[1], outside[0], &mut verts);
                            faces.push([a, b, cc]);
                            faces.push([a, cc, d]);
                        }
                        _ => {}
                    }
                }
            }
        }
    }
    // Orient every face along the outward gradient.
    let grad = |p: DVec3| {
        let e = 1e-4 * h.max(1e-9);
        DVec3::new(
            sdf(p + DVec3::X * e) - sdf(p - DVec3::X * e),
            sdf(p + DVec3::Y * e) - sdf(p - DVec3::Y * e),
            sdf(p + DVec3::Z * e) - sdf(p - DVec3::Z * e),
        )
    };
    let mut faces: Vec<[u32; 3]> = faces
        .into_iter()
        .filter(|f| f[0] != f[1] && f[1] != f[2] && f[0] != f[2])
        .map(|f| {
            let [a, b, c] = f.map(|v| verts[v as usize]);
            let n = (b - a).cross(c - a);
            if n.dot(grad((a + b + c) / 3.0)) < 0.0 {
                [f[0], f[2], f[1]]
            } else {
                f
            }
        })
        .collect();
    // Drop zero-area faces (vertices merged on grid points).
    faces.retain(|f| {
        let [a, b, c] = f.map(|v| verts[v as usize]);
        (b - a).cross(c - a).length() > 1e-14 * h * h
    });
    let mut m = Mesh::new(verts, faces).expect("valid test mesh");
    // Drop unreferenced vertices.
    let (sub, _) = m.submesh(|_| true);
    m = sub;
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sphere_area_and_volume() {
        let m = polygonise(
            |p| p.length() - 1.0,
            DVec3::splat(-1.3),
            DVec3::splat(1.3),
            0.1,
        );
        let a = m.area();
        let v = m.signed_volume();
        assert!((a / (4.0 * std::f64::consts::PI) - 1.0).abs() < 0.05, "{a}");
        assert!(
            (v / (4.0 / 3.0 * std::f64::consts::PI) - 1.0).abs() < 0.05,
            "{v}"
        );
    }
}
