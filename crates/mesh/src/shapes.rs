//! Analytic test shapes: spheres, tori, grids, boxes. Used by tests and benchmarks everywhere.

use crate::{DVec3, Mesh};
use std::collections::HashMap;

/// An icosphere of radius `radius` centred at the origin: the icosahedron subdivided
/// `subdivisions` times with vertices pushed to the sphere. `10·4^s + 2` vertices, closed,
/// outward-oriented.
pub fn icosphere(radius: f64, subdivisions: u32) -> Mesh {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut positions: Vec<DVec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| DVec3::new(x, y, z).normalize())
    .collect();
    let mut faces: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdivisions {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
        let mut midpoint = |a: u32, b: u32, pos: &mut Vec<DVec3>| -> u32 {
            let key = (a.min(b), a.max(b));
            *mid.entry(key).or_insert_with(|| {
                pos.push(((pos[a as usize] + pos[b as usize]) * 0.5).normalize());
                (pos.len() - 1) as u32
            })
        };
        let mut next = Vec::with_capacity(faces.len() * 4);
        for [a, b, c] in faces {
            let ab = midpoint(a, b, &mut positions);
            let bc = midpoint(b, c, &mut positions);
            let ca = midpoint(c, a, &mut positions);
            next.extend_from_slice(&[[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        faces = next;
    }
    for p in &mut positions {
        *p *= radius;
    }
    Mesh {
        positions,
        faces,
        ..Default::default()
    }
}

/// A UV sphere with `rings` latitude bands and `segments` longitude segments
/// (`(rings-1)·segments + 2` vertices), closed and outward-oriented. Useful when a vertex count
/// between icosphere levels is needed.
///
/// # Panics
/// If `rings < 2` or `segments < 3`.
pub fn uv_sphere(radius: f64, rings: usize, segments: usize) -> Mesh {
    assert!(
        rings >= 2 && segments >= 3,
        "uv_sphere needs rings >= 2 and segments >= 3"
    );
    let mut positions = vec![DVec3::new(0.0, 0.0, radius)];
    for i in 1..rings {
        let theta = std::f64::consts::PI * i as f64 / rings as f64;
        for j in 0..segments {
            let phi = std::f64::consts::TAU * j as f64 / segments as f64;
            positions.push(
                DVec3::new(
                    theta.sin() * phi.cos(),
                    theta.sin() * phi.sin(),
                    theta.cos(),
                ) * radius,
            );
        }
    }
    positions.push(DVec3::new(0.0, 0.0, -radius));
    let south = (positions.len() - 1) as u32;
    let ring = |i: usize, j: usize| (1 + (i - 1) * segments + (j % segments)) as u32;
    let mut faces = Vec::new();
    for j in 0..segments {
        faces.push([0, ring(1, j), ring(1, j + 1)]);
        faces.push([south, ring(rings - 1, j + 1), ring(rings - 1, j)]);
    }
    for i in 1..rings - 1 {
        for j in 0..segments {
            let (a, b, c, d) = (
                ring(i, j),
                ring(i, j + 1),
                ring(i + 1, j),
                ring(i + 1, j + 1),
            );
            faces.push([a, c, d]);
            faces.push([a, d, b]);
        }
    }
    Mesh {
        positions,
        faces,
        ..Default::default()
    }
}

/// A torus around the z axis with major radius `major`, minor radius `minor`, `nu` segments
/// around the axis and `nv` around the tube; closed, outward-oriented, `nu·nv` vertices.
///
/// # Panics
/// If `nu < 3` or `nv < 3`.
pub fn torus(major: f64, minor: f64, nu: usize, nv: usize) -> Mesh {
    assert!(
        nu >= 3 && nv >= 3,
        "torus needs at least 3 segments each way"
    );
    let mut positions = Vec::with_capacity(nu * nv);
    for i in 0..nu {
        let u = std::f64::consts::TAU * i as f64 / nu as f64;
        for j in 0..nv {
            let v = std::f64::consts::TAU * j as f64 / nv as f64;
            let r = major + minor * v.cos();
            positions.push(DVec3::new(r * u.cos(), r * u.sin(), minor * v.sin()));
        }
    }
    let id = |i: usize, j: usize| ((i % nu) * nv + (j % nv)) as u32;
    let mut faces = Vec::with_capacity(2 * nu * nv);
    for i in 0..nu {
        for j in 0..nv {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            faces.push([a, b, c]);
            faces.push([a, c, d]);
        }
    }
    Mesh {
        positions,
        faces,
        ..Default::default()
    }
}

/// A flat `nx × ny` grid of vertices over `[0, sx] × [0, sy]` in the z = 0 plane, normals +z;
/// an open mesh with one boundary loop.
///
/// # Panics
/// If `nx < 2` or `ny < 2`.
pub fn grid(nx: usize, ny: usize, sx: f64, sy: f64) -> Mesh {
    assert!(
        nx >= 2 && ny >= 2,
        "grid needs at least 2 vertices each way"
    );
    let mut positions = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            positions.push(DVec3::new(
                sx * i as f64 / (nx - 1) as f64,
                sy * j as f64 / (ny - 1) as f64,
                0.0,
            ));
        }
    }
    let id = |i: usize, j: usize| (j * nx + i) as u32;
    let mut faces = Vec::new();
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            faces.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            faces.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    Mesh {
        positions,
        faces,
        ..Default::default()
    }
}

/// An axis-aligned box from `min` to `max` with each face split into `n × n` quads (two
/// triangles each); closed, outward-oriented.
///
/// # Panics
/// If `n == 0`.
pub fn subdivided_box(min: DVec3, max: DVec3, n: usize) -> Mesh {
    assert!(n > 0, "subdivided_box needs n >= 1");
    let mut positions = Vec::new();
    let mut index: HashMap<[i64; 3], u32> = HashMap::new();
    let mut faces = Vec::new();
    let mut vid = |g: [i64; 3], pos: &mut Vec<DVec3>| -> u32 {
        *index.entry(g).or_insert_with(|| {
            let t = DVec3::new(g[0] as f64, g[1] as f64, g[2] as f64) / n as f64;
            pos.push(min + (max - min) * t);
            (pos.len() - 1) as u32
        })
    };
    let n_i = n as i64;
    // For each axis and side, walk an n×n grid on that face.
    for axis in 0..3 {
        for side in [0, n_i] {
            let (u_ax, v_ax) = ((axis + 1) % 3, (axis + 2) % 3);
            for a in 0..n_i {
                for b in 0..n_i {
                    let corner = |da: i64, db: i64| {
                        let mut g = [0i64; 3];
                        g[axis] = side;
                        g[u_ax] = a + da;
                        g[v_ax] = b + db;
                        g
                    };
                    let q = [corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)];
                    let ids: Vec<u32> = q.iter().map(|g| vid(*g, &mut positions)).collect();
                    // (u, v, axis) is right-handed, so counter-clockwise in (u, v) faces +axis.
                    if side == n_i {
                        faces.push([ids[0], ids[1], ids[2]]);
                        faces.push([ids[0], ids[2], ids[3]]);
                    } else {
                        faces.push([ids[0], ids[2], ids[1]]);
                        faces.push([ids[0], ids[3], ids[2]]);
                    }
                }
            }
        }
    }
    Mesh {
        positions,
        faces,
        ..Default::default()
    }
}

/// The benchmark mesh of `bodymark bench`: a smooth bumpy sphere (radius 1 ± 0.15) made from a
/// 10242-vertex icosphere, simplified to about `target` vertices (returned whole when `target`
/// is at least 10242).
///
/// # Errors
/// Simplification errors (a `target` below 4).
pub fn bumpy_sphere(target: usize) -> crate::Result<Mesh> {
    let mut m = icosphere(1.0, 5);
    for p in m.positions.iter_mut() {
        let u = p.normalize();
        let r = 1.0
            + 0.1 * (3.0 * u.x).sin() * (2.0 * u.y).cos()
            + 0.05 * (5.0 * u.z + 1.0).sin()
            + 0.3 * u.z.max(0.0).powi(4);
        *p = u * r;
    }
    if target >= m.vertex_count() {
        return Ok(m);
    }
    Ok(crate::simplify::simplify(&m, target, &Default::default())?.mesh)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bumpy_sphere_has_the_asked_size_and_radius() {
        let m = bumpy_sphere(2048).unwrap();
        assert!(
            (2048..2064).contains(&m.vertex_count()),
            "{}",
            m.vertex_count()
        );
        m.validate().unwrap();
        for p in &m.positions {
            let r = p.length();
            assert!((0.84..1.46).contains(&r), "radius {r}");
        }
        assert_eq!(bumpy_sphere(20_000).unwrap().vertex_count(), 10242);
        assert!(bumpy_sphere(2).is_err());
    }

    fn closed_euler(m: &Mesh) -> i64 {
        let mut edges = std::collections::HashSet::new();
        for f in &m.faces {
            for k in 0..3 {
                let (a, b) = (f[k], f[(k + 1) % 3]);
                edges.insert((a.min(b), a.max(b)));
            }
        }
        m.vertex_count() as i64 - edges.len() as i64 + m.face_count() as i64
    }

    #[test]
    fn shapes_are_valid_closed_and_outward() {
        let s = icosphere(2.0, 3);
        assert_eq!(s.vertex_count(), 10 * 64 + 2);
        assert_eq!(closed_euler(&s), 2);
        let v = 4.0 / 3.0 * std::f64::consts::PI * 8.0;
        assert!((s.signed_volume() - v).abs() / v < 0.02);
        let u = uv_sphere(1.0, 20, 40);
        assert_eq!(u.vertex_count(), 19 * 40 + 2);
        assert_eq!(closed_euler(&u), 2);
        assert!(u.signed_volume() > 4.0);
        let t = torus(2.0, 0.5, 40, 20);
        assert_eq!(closed_euler(&t), 0);
        let tv = 2.0 * std::f64::consts::PI.powi(2) * 2.0 * 0.25;
        assert!((t.signed_volume() - tv).abs() / tv < 0.03);
        let b = subdivided_box(DVec3::ZERO, DVec3::new(1.0, 2.0, 3.0), 4);
        assert_eq!(closed_euler(&b), 2);
        assert!((b.signed_volume() - 6.0).abs() < 1e-12);
        assert!((b.area() - 22.0).abs() < 1e-12);
        let g = grid(5, 4, 4.0, 3.0);
        assert!((g.area() - 12.0).abs() < 1e-12);
        assert!(g.face_normal(0).z > 0.99);
        for m in [&s, &u, &t, &b, &g] {
            m.validate().unwrap();
        }
    }
}
