//! Midpoint (1-to-4) subdivision for meshes coarser than a working resolution, with an
//! exact map back to the original surface.
//!
//! Each step splits every edge at its midpoint and every triangle into four. The surface does
//! not move (no smoothing, unlike Loop subdivision), so every point of the subdivided mesh *is*
//! a point of the original and [`Subdivided::map_to_original`] is exact. Per-vertex normals are
//! averaged and re-normalised, colours averaged, labels taken from the edge's first endpoint.

use crate::hash::FxHashMap;
use crate::{Error, Mesh, Result, SurfacePoint};

/// A subdivided mesh and its exact relation to the original.
#[derive(Debug, Clone, PartialEq)]
pub struct Subdivided {
    /// The subdivided mesh. Its first `#V` vertices are the original vertices, in order.
    pub mesh: Mesh,
    /// For each face of `mesh`, the original face it lies in.
    pub face_parent: Vec<u32>,
    /// For each face of `mesh`, the barycentric coordinates of its three corners in the
    /// parent face.
    pub corner_bary: Vec<[[f64; 3]; 3]>,
    /// Number of 1-to-4 steps applied (0: the mesh is unchanged).
    pub levels: u32,
}

impl Subdivided {
    /// The same point on the original mesh (exact).
    ///
    /// # Panics
    /// If `p.face` is not a face of the subdivided mesh.
    pub fn map_to_original(&self, p: &SurfacePoint) -> SurfacePoint {
        let f = p.face as usize;
        let c = &self.corner_bary[f];
        let mut bary = [0.0; 3];
        for (k, b) in bary.iter_mut().enumerate() {
            *b = p.bary[0] * c[0][k] + p.bary[1] * c[1][k] + p.bary[2] * c[2][k];
        }
        SurfacePoint {
            face: self.face_parent[f],
            bary,
        }
    }
}

/// Apply `levels` midpoint subdivision steps.
///
/// # Errors
/// [`Error::Invalid`] when the result would exceed `u32` indices, or a validation error.
pub fn subdivide(mesh: &Mesh, levels: u32) -> Result<Subdivided> {
    mesh.validate()?;
    let f0 = mesh.face_count();
    let mut out = Subdivided {
        mesh: mesh.clone(),
        face_parent: (0..f0 as u32).collect(),
        corner_bary: vec![[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]; f0],
        levels: 0,
    };
    for _ in 0..levels {
        step(&mut out)?;
    }
    Ok(out)
}

/// Subdivide until the mesh has at least `min_vertices` vertices (no step when it already
/// has). Each step multiplies the vertex count by about four.
///
/// # Errors
/// [`Error::Empty`] for a mesh without faces (it cannot grow), or as [`subdivide`].
pub fn subdivide_to(mesh: &Mesh, min_vertices: usize) -> Result<Subdivided> {
    if mesh.faces.is_empty() && mesh.vertex_count() < min_vertices {
        return Err(Error::Empty("cannot subdivide a mesh without faces".into()));
    }
    let mut out = subdivide(mesh, 0)?;
    while out.mesh.vertex_count() < min_vertices {
        step(&mut out)?;
    }
    Ok(out)
}

fn step(s: &mut Subdivided) -> Result<()> {
    let m = &s.mesh;
    let nv = m.vertex_count();
    let nf = m.face_count();
    let mut positions = m.positions.clone();
    let mut normals = m.normals.clone();
    let mut colors = m.colors.clone();
    let mut labels = m.labels.clone();
    let mut mid: FxHashMap<(u32, u32), u32> =
        FxHashMap::with_capacity_and_hasher(nf * 3 / 2, Default::default());
    let mut faces = Vec::with_capacity(nf * 4);
    let mut parent = Vec::with_capacity(nf * 4);
    let mut corner = Vec::with_capacity(nf * 4);
    if nv + nf * 3 > u32::MAX as usize {
        return Err(Error::Invalid(format!(
            "subdividing {nf} faces would exceed the supported vertex count"
        )));
    }
    for (f, &[a, b, c]) in m.faces.iter().enumerate() {
        let mut midpoint = |x: u32, y: u32| -> u32 {
            *mid.entry((x.min(y), x.max(y))).or_insert_with(|| {
                let (i, j) = (x as usize, y as usize);
                positions.push((m.positions[i] + m.positions[j]) * 0.5);
                if let (Some(n), Some(src)) = (&mut normals, &m.normals) {
                    n.push((src[i] + src[j]).normalize_or_zero());
                }
                if let (Some(cs), Some(src)) = (&mut colors, &m.colors) {
                    let avg = |k: usize| {
                        ((u16::from(src[i][k]) + u16::from(src[j][k])).div_ceil(2)) as u8
                    };
                    cs.push([avg(0), avg(1), avg(2)]);
                }
                if let (Some(ls), Some(src)) = (&mut labels, &m.labels) {
                    ls.push(src[x.min(y) as usize]);
                }
                (positions.len() - 1) as u32
            })
        };
        let (ab, bc, ca) = (midpoint(a, b), midpoint(b, c), midpoint(c, a));
        let [pa, pb, pc] = s.corner_bary[f];
        let half = |u: [f64; 3], v: [f64; 3]| {
            [
                (u[0] + v[0]) * 0.5,
                (u[1] + v[1]) * 0.5,
                (u[2] + v[2]) * 0.5,
            ]
        };
        let (pab, pbc, pca) = (half(pa, pb), half(pb, pc), half(pc, pa));
        faces.extend_from_slice(&[[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        corner.extend_from_slice(&[
            [pa, pab, pca],
            [pb, pbc, pab],
            [pc, pca, pbc],
            [pab, pbc, pca],
        ]);
        let p = s.face_parent[f];
        parent.extend_from_slice(&[p, p, p, p]);
    }
    s.mesh = Mesh {
        positions,
        faces,
        normals,
        colors,
        labels,
    };
    s.face_parent = parent;
    s.corner_bary = corner;
    s.levels += 1;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn subdivision_keeps_the_surface_and_maps_back_exactly() {
        let mut m = shapes::torus(1.0, 0.4, 8, 5);
        m.labels = Some((0..m.vertex_count() as i32).collect());
        m.normals = Some(m.vertex_normals());
        let s = subdivide_to(&m, 500).unwrap();
        assert_eq!(s.levels, 2);
        let sm = &s.mesh;
        sm.validate().unwrap();
        assert_eq!(sm.face_count(), 16 * m.face_count());
        // Still a closed torus: Euler characteristic 0.
        let e = 3 * sm.face_count() / 2;
        assert_eq!(
            sm.vertex_count() as i64 - e as i64 + sm.face_count() as i64,
            0
        );
        assert_eq!(&sm.positions[..m.vertex_count()], &m.positions[..]);
        assert!((sm.area() - m.area()).abs() < 1e-12 * m.area());
        assert!((sm.signed_volume() - m.signed_volume()).abs() < 1e-12);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..500 {
            let f = rng.random_range(0..sm.face_count()) as u32;
            let (u, v): (f64, f64) = (rng.random(), rng.random());
            let (u, v) = if u + v > 1.0 {
                (1.0 - u, 1.0 - v)
            } else {
                (u, v)
            };
            let p = SurfacePoint {
                face: f,
                bary: [1.0 - u - v, u, v],
            };
            let q = s.map_to_original(&p);
            assert!(m.point_at(&q).distance(sm.point_at(&p)) < 1e-12);
            assert!(q.bary.iter().all(|&b| b >= -1e-12));
        }
        assert_eq!(subdivide_to(&m, 10).unwrap().mesh, m);
        assert!(subdivide_to(&Mesh::default(), 10).is_err());
    }
}
