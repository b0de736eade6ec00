//! The tufted intrinsic Delaunay Laplacian of Sharp & Crane (2020), for non-manifold meshes,
//! meshes with bad triangles, and point clouds.

use crate::geometry::area_from_lengths;
use crate::sparse::{adjacency_pattern, find, from_parts, SparseMatrix};
use crate::{Error, Result};
use bodymark_mesh::{DVec3, Mesh};
use std::collections::VecDeque;

/// Options of [`robust_laplacian`] and [`intrinsic_delaunay`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobustOptions {
    /// Intrinsic mollification: every edge length is increased by the smallest `δ` that makes
    /// each triangle satisfy the triangle inequality with margin `mollify_factor · h̄`
    /// (`h̄` the mean edge length). Default `1e-5` (Sharp & Crane 2020, §4.5).
    pub mollify_factor: f64,
}

impl Default for RobustOptions {
    fn default() -> Self {
        RobustOptions {
            mollify_factor: 1e-5,
        }
    }
}

/// Options of [`point_cloud_laplacian`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointCloudOptions {
    /// Neighbours per point for the local triangulations. Default `30` (Sharp & Crane 2020).
    pub neighbors: usize,
    /// Mollification, as in [`RobustOptions`]. Default `1e-5`.
    pub mollify_factor: f64,
}

impl Default for PointCloudOptions {
    fn default() -> Self {
        PointCloudOptions {
            neighbors: 30,
            mollify_factor: 1e-5,
        }
    }
}

/// A Laplacian with its lumped mass.
#[derive(Debug, Clone)]
pub struct RobustLaplacian {
    /// `#V × #V` symmetric positive semi-definite stiffness matrix (intrinsic Delaunay, so every
    /// off-diagonal entry is `≤ 0`).
    pub laplacian: SparseMatrix,
    /// `#V` lumped vertex areas (one third of the incident intrinsic triangle areas).
    pub mass: Vec<f64>,
}

/// An intrinsic triangulation on the vertices of a mesh: faces by vertex index and the
/// intrinsic length of each side. Produced by [`intrinsic_delaunay`] on the tufted cover, so it
/// has twice as many faces as the input (each triangle appears once per side).
#[derive(Debug, Clone, PartialEq)]
pub struct IntrinsicTriangulation {
    /// Faces, `#F'` triples of vertex indices (vertices may repeat after flips across a tuft).
    pub faces: Vec<[u32; 3]>,
    /// `lengths[f][k]` is the intrinsic length of the side opposite corner `k` of face `f`.
    pub lengths: Vec<[f64; 3]>,
    /// Number of edge flips performed.
    pub flips: usize,
}

/// The tufted intrinsic Delaunay Laplacian and mass of a triangle mesh (manifold or not).
///
/// Implements Sharp & Crane 2020, "A Laplacian for Nonmanifold Triangle Meshes", §4: build the
/// tufted cover (every face doubled, sheets glued around each edge in radial order), mollify the
/// edge lengths (§4.5), flip edges intrinsically to Delaunay (§4.3), and take the cotangent
/// Laplacian and lumped mass of the result, halved for the doubling. Deviations from the paper:
/// none known. Faces with a repeated vertex are ignored.
///
/// # Returns
/// `L` (`#V × #V`, PSD, non-positive off-diagonals) and the `#V` lumped masses, which sum to the
/// mesh area (up to mollification).
///
/// # Errors
/// [`Error::EmptyMesh`] when the mesh has no usable face.
pub fn robust_laplacian(mesh: &Mesh, options: &RobustOptions) -> Result<RobustLaplacian> {
    let tri = intrinsic_delaunay(mesh, options)?;
    Ok(laplacian_of(mesh.vertex_count(), &tri, 0.5))
}

/// The intrinsic Delaunay triangulation of the tufted cover of `mesh` (see
/// [`robust_laplacian`]); its faces carry the vertex indices of `mesh`.
///
/// # Errors
/// [`Error::EmptyMesh`] when the mesh has no usable face.
pub fn intrinsic_delaunay(mesh: &Mesh, options: &RobustOptions) -> Result<IntrinsicTriangulation> {
    let lengths = |f: usize| {
        let [a, b, c] = mesh.triangle(f);
        [(c - b).length(), (a - c).length(), (b - a).length()]
    };
    let faces: Vec<(usize, [u32; 3])> = mesh
        .faces
        .iter()
        .enumerate()
        .filter(|(_, t)| t[0] != t[1] && t[1] != t[2] && t[2] != t[0])
        .map(|(f, t)| (f, *t))
        .collect();
    if faces.is_empty() {
        return Err(Error::EmptyMesh);
    }
    let tris: Vec<[u32; 3]> = faces.iter().map(|(_, t)| *t).collect();
    let lens: Vec<[f64; 3]> = faces.iter().map(|(f, _)| lengths(*f)).collect();
    let mut cover = TuftedCover::new(&tris, &lens, |f, u, v, w| {
        // Position data for the radial sort around edge (u, v) of face f (third vertex w).
        let _ = f;
        (
            mesh.positions[u as usize],
            mesh.positions[v as usize],
            mesh.positions[w as usize],
        )
    });
    cover.mollify(options.mollify_factor);
    cover.flip_to_delaunay();
    Ok(cover.into_triangulation())
}

/// The Laplacian and mass of a point cloud: the tufted intrinsic Delaunay Laplacian of the union
/// of local tangent-plane Delaunay triangulations of each point's neighbourhood, divided by three
/// (each triangle appears in up to three local triangulations).
///
/// Implements Sharp & Crane 2020, §5.3. Deviations from the paper: normals for the tangent
/// planes come from principal component analysis of the neighbourhood.
///
/// # Errors
/// [`Error::InvalidArgument`] for fewer than 3 points or `neighbors < 3`; [`Error::EmptyMesh`]
/// when no local triangle could be built (all points collinear).
pub fn point_cloud_laplacian(
    points: &[DVec3],
    options: &PointCloudOptions,
) -> Result<RobustLaplacian> {
    if points.len() < 3 {
        return Err(Error::invalid(
            "points",
            format!("need at least 3 points, got {}", points.len()),
        ));
    }
    if options.neighbors < 3 {
        return Err(Error::invalid(
            "neighbors",
            format!("must be at least 3, got {}", options.neighbors),
        ));
    }
    let tris = super::local_triangulation::local_triangles(points, options.neighbors);
    if tris.is_empty() {
        return Err(Error::EmptyMesh);
    }
    let mesh = Mesh {
        positions: points.to_vec(),
        faces: tris,
        ..Default::default()
    };
    let tri = intrinsic_delaunay(
        &mesh,
        &RobustOptions {
            mollify_factor: options.mollify_factor,
        },
    )?;
    Ok(laplacian_of(points.len(), &tri, 0.5 / 3.0))
}

/// Cotangent Laplacian and barycentric mass of an intrinsic triangulation, times `scale`.
fn laplacian_of(n: usize, tri: &IntrinsicTriangulation, scale: f64) -> RobustLaplacian {
    let (cp, ri) = adjacency_pattern(n, &tri.faces);
    let mut val = vec![0.0; ri.len()];
    let mut mass = vec![0.0; n];
    for (t, l) in tri.faces.iter().zip(&tri.lengths) {
        let area = area_from_lengths(l[0], l[1], l[2]);
        if !(area > 0.0) {
            continue;
        }
        for k in 0..3 {
            mass[t[k] as usize] += scale * area / 3.0;
            let (l0, l1, l2) = (l[k], l[(k + 1) % 3], l[(k + 2) % 3]);
            let w = scale * 0.5 * (l1 * l1 + l2 * l2 - l0 * l0) / (4.0 * area);
            let i = t[(k + 1) % 3] as usize;
            let j = t[(k + 2) % 3] as usize;
            if i == j {
                continue;
            }
            val[find(&cp, &ri, i, j).expect("edge")] -= w;
            val[find(&cp, &ri, j, i).expect("edge")] -= w;
            val[find(&cp, &ri, i, i).expect("diag")] += w;
            val[find(&cp, &ri, j, j).expect("diag")] += w;
        }
    }
    RobustLaplacian {
        laplacian: from_parts(n, cp, ri, val),
        mass,
    }
}

/// Halfedge Δ-complex of the tufted cover. Face `F` owns halfedges `3F, 3F+1, 3F+2`; halfedge
/// `3F+k` runs from corner `k` to corner `k+1` of its face.
struct TuftedCover {
    vert: Vec<u32>,
    twin: Vec<u32>,
    len: Vec<f64>,
    flips: usize,
}

#[inline]
fn next(h: usize) -> usize {
    3 * (h / 3) + (h % 3 + 1) % 3
}

impl TuftedCover {
    /// Build the cover of `tris` (side lengths `lens[f][k]` opposite corner `k`); `geom(f, u, v,
    /// w)` gives the positions of an edge `(u, v)` of face `f` and its third vertex `w`, used to
    /// order faces radially around non-manifold edges.
    fn new(
        tris: &[[u32; 3]],
        lens: &[[f64; 3]],
        geom: impl Fn(usize, u32, u32, u32) -> (DVec3, DVec3, DVec3),
    ) -> Self {
        let nf = tris.len();
        let mut vert = vec![0u32; 6 * nf];
        let mut len = vec![0.0; 6 * nf];
        for (f, t) in tris.iter().enumerate() {
            // Sheet 0: corners (a, b, c); sheet 1: corners (a, c, b).
            let l = lens[f];
            // Halfedge k of sheet 0 runs corner k → k+1, opposite corner k+2.
            let plus = 6 * f;
            let minus = 6 * f + 3;
            for k in 0..3 {
                vert[plus + k] = t[k];
                len[plus + k] = l[(k + 2) % 3];
            }
            let m = [t[0], t[2], t[1]];
            let ml = [l[0], l[2], l[1]];
            for k in 0..3 {
                vert[minus + k] = m[k];
                len[minus + k] = ml[(k + 2) % 3];
            }
        }
        // Group halfedges by undirected edge.
        let mut keyed: Vec<(u32, u32, u32)> = Vec::with_capacity(6 * nf);
        for h in 0..6 * nf {
            let u = vert[h];
            let v = vert[next(h)];
            keyed.push((u.min(v), u.max(v), h as u32));
        }
        keyed.sort_unstable();
        let mut twin = vec![u32::MAX; 6 * nf];
        let mut i = 0;
        while i < keyed.len() {
            let mut j = i;
            while j < keyed.len() && keyed[j].0 == keyed[i].0 && keyed[j].1 == keyed[i].1 {
                j += 1;
            }
            let (u, v) = (keyed[i].0, keyed[i].1);
            // For each original face on this edge: its halfedge u→v and its halfedge v→u.
            let mut per_face: Vec<(usize, u32, u32)> = Vec::new(); // (face, h_uv, h_vu)
            for &(_, _, h) in &keyed[i..j] {
                let h = h as usize;
                let f = h / 6;
                if vert[h] == u {
                    match per_face.iter_mut().find(|e| e.0 == f && e.1 == u32::MAX) {
                        Some(e) => e.1 = h as u32,
                        None => per_face.push((f, h as u32, u32::MAX)),
                    }
                } else {
                    match per_face.iter_mut().find(|e| e.0 == f && e.2 == u32::MAX) {
                        Some(e) => e.2 = h as u32,
                        None => per_face.push((f, u32::MAX, h as u32)),
                    }
                }
            }
            if per_face.len() > 2 {
                // Radial order around the edge u→v.
                let (pu, pv, _) = geom(per_face[0].0, u, v, u);
                let axis = (pv - pu).normalize_or_zero();
                let mut x_ref: Option<DVec3> = None;
                let mut keys: Vec<f64> = Vec::with_capacity(per_face.len());
                for e in &per_face {
                    let t = tris[e.0];
                    let w = *t.iter().find(|&&x| x != u && x != v).unwrap_or(&u);
                    let (_, _, pw) = geom(e.0, u, v, w);
                    let d = pw - pu;
                    let d = d - axis * d.dot(axis);
                    let xr = *x_ref.get_or_insert_with(|| d.normalize_or_zero());
                    let yr = axis.cross(xr);
                    keys.push(d.dot(yr).atan2(d.dot(xr)));
                }
                let mut order: Vec<usize> = (0..per_face.len()).collect();
                order.sort_by(|&a, &b| keys[a].total_cmp(&keys[b]).then(a.cmp(&b)));
                per_face = order.into_iter().map(|k| per_face[k]).collect();
            }
            let k = per_face.len();
            for a in 0..k {
                let b = (a + 1) % k;
                let h_uv = per_face[a].1 as usize;
                let h_vu = per_face[b].2 as usize;
                twin[h_uv] = h_vu as u32;
                twin[h_vu] = h_uv as u32;
            }
            i = j;
        }
        debug_assert!(twin.iter().all(|&t| t != u32::MAX));
        TuftedCover {
            vert,
            twin,
            len,
            flips: 0,
        }
    }

    fn face_lengths(&self, f: usize) -> [f64; 3] {
        [self.len[3 * f], self.len[3 * f + 1], self.len[3 * f + 2]]
    }

    /// Add the smallest uniform `δ` to all lengths so every triangle inequality holds with
    /// margin `factor · mean length`.
    fn mollify(&mut self, factor: f64) {
        let nf = self.len.len() / 3;
        let mean = self.len.iter().sum::<f64>() / self.len.len().max(1) as f64;
        let eps = factor * mean;
        let mut delta: f64 = 0.0;
        for f in 0..nf {
            let l = self.face_lengths(f);
            for k in 0..3 {
                let slack = l[(k + 1) % 3] + l[(k + 2) % 3] - l[k];
                delta = delta.max(eps - slack);
            }
        }
        if delta > 0.0 {
            self.len.iter_mut().for_each(|l| *l += delta);
        }
    }

    /// Cotangent of the angle at the corner opposite halfedge `h` in its face.
    fn cot_opposite(&self, h: usize) -> f64 {
        let l0 = self.len[h];
        let l1 = self.len[next(h)];
        let l2 = self.len[next(next(h))];
        let area = area_from_lengths(l0, l1, l2);
        if !(area > 0.0) {
            return f64::INFINITY;
        }
        (l1 * l1 + l2 * l2 - l0 * l0) / (4.0 * area)
    }

    fn is_delaunay(&self, h: usize) -> bool {
        let t = self.twin[h] as usize;
        self.cot_opposite(h) + self.cot_opposite(t) >= -1e-12
    }

    fn flip_to_delaunay(&mut self) {
        let nh = self.len.len();
        let mut queued = vec![false; nh];
        let mut queue: VecDeque<usize> = VecDeque::new();
        for h in 0..nh {
            let t = self.twin[h] as usize;
            if h < t {
                queue.push_back(h);
                queued[h] = true;
            }
        }
        let max_flips = 50 * nh + 1000;
        while let Some(h) = queue.pop_front() {
            queued[h] = false;
            if self.flips >= max_flips {
                log::warn!("intrinsic Delaunay: stopped after {max_flips} flips");
                break;
            }
            if self.is_delaunay(h) {
                continue;
            }
            if let Some(outer) = self.flip(h) {
                for e in outer {
                    let r = e.min(self.twin[e] as usize);
                    if !queued[r] {
                        queued[r] = true;
                        queue.push_back(r);
                    }
                }
            }
        }
    }

    /// Flip the edge of halfedge `h`; returns the four outer halfedges of the quad.
    fn flip(&mut self, h: usize) -> Option<[usize; 4]> {
        let t = self.twin[h] as usize;
        let (fa, fb) = (h / 3, t / 3);
        if fa == fb {
            return None;
        }
        let (h1, h2) = (next(h), next(next(h)));
        let (t1, t2) = (next(t), next(next(t)));
        // h: a→b, h1: b→c, h2: c→a; t: b→a, t1: a→d, t2: d→b.
        let c = self.vert[h2];
        let d = self.vert[t2];
        let l_ab = self.len[h];
        let (l_bc, l_ca) = (self.len[h1], self.len[h2]);
        let (l_ad, l_db) = (self.len[t1], self.len[t2]);
        let area_a = area_from_lengths(l_ab, l_bc, l_ca);
        let area_b = area_from_lengths(l_ab, l_ad, l_db);
        if !(area_a > 0.0 && area_b > 0.0) {
            return None;
        }
        let xc = (l_ab * l_ab + l_ca * l_ca - l_bc * l_bc) / (2.0 * l_ab);
        let yc = 2.0 * area_a / l_ab;
        let xd = (l_ab * l_ab + l_ad * l_ad - l_db * l_db) / (2.0 * l_ab);
        let yd = -2.0 * area_b / l_ab;
        let l_cd = ((xc - xd).powi(2) + (yc - yd).powi(2)).sqrt();
        // The new triangles (c, d, b) and (d, c, a) must be valid.
        if !(area_from_lengths(l_cd, l_db, l_bc) > 0.0 && area_from_lengths(l_cd, l_ca, l_ad) > 0.0)
        {
            return None;
        }
        // New layout: face A = [c→d, d→b (t2), b→c (h1)], face B = [d→c, c→a (h2), a→d (t1)].
        let slots_a = [3 * fa, 3 * fa + 1, 3 * fa + 2];
        let slots_b = [3 * fb, 3 * fb + 1, 3 * fb + 2];
        let old = [h1, h2, t1, t2];
        let new_slot = |x: usize| -> usize {
            match x {
                _ if x == h1 => slots_a[2],
                _ if x == t2 => slots_a[1],
                _ if x == h2 => slots_b[1],
                _ if x == t1 => slots_b[2],
                _ if x == h => slots_a[0],
                _ if x == t => slots_b[0],
                _ => x,
            }
        };
        let recs: Vec<(u32, f64, usize)> = old
            .iter()
            .map(|&x| (self.vert[x], self.len[x], self.twin[x] as usize))
            .collect();
        for (k, &x) in old.iter().enumerate() {
            let s = new_slot(x);
            let (v, l, tw) = recs[k];
            self.vert[s] = v;
            self.len[s] = l;
            let tw_new = new_slot(tw);
            self.twin[s] = tw_new as u32;
            self.twin[tw_new] = s as u32;
        }
        self.vert[slots_a[0]] = c;
        self.len[slots_a[0]] = l_cd;
        self.twin[slots_a[0]] = slots_b[0] as u32;
        self.vert[slots_b[0]] = d;
        self.len[slots_b[0]] = l_cd;
        self.twin[slots_b[0]] = slots_a[0] as u32;
        self.flips += 1;
        Some([slots_a[1], slots_a[2], slots_b[1], slots_b[2]])
    }

    fn into_triangulation(self) -> IntrinsicTriangulation {
        let nf = self.len.len() / 3;
        let mut faces = Vec::with_capacity(nf);
        let mut lengths = Vec::with_capacity(nf);
        for f in 0..nf {
            faces.push([self.vert[3 * f], self.vert[3 * f + 1], self.vert[3 * f + 2]]);
            // Halfedge k runs corner k → k+1, i.e. it is the side opposite corner k+2.
            lengths.push([self.len[3 * f + 1], self.len[3 * f + 2], self.len[3 * f]]);
        }
        IntrinsicTriangulation {
            faces,
            lengths,
            flips: self.flips,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::laplacian::cotan_laplacian;
    use crate::sparse::{is_symmetric, matvec};
    use bodymark_mesh::shapes;

    fn off_diagonal_max(l: &SparseMatrix) -> f64 {
        let (sym, val) = l.parts();
        let mut m = f64::NEG_INFINITY;
        for j in 0..l.ncols() {
            for p in sym.col_ptr()[j]..sym.col_ptr()[j + 1] {
                if sym.row_idx()[p] != j {
                    m = m.max(val[p]);
                }
            }
        }
        m
    }

    #[test]
    fn delaunay_mesh_is_unchanged() {
        // An icosphere is Delaunay: the robust Laplacian equals the cotan Laplacian.
        let mesh = shapes::icosphere(1.0, 2);
        let r = robust_laplacian(
            &mesh,
            &RobustOptions {
                mollify_factor: 0.0,
            },
        )
        .unwrap();
        let l = cotan_laplacian(&mesh);
        assert!((r.laplacian.to_dense() - l.to_dense()).norm_max() < 1e-10);
        let m = crate::mass::lumped_mass(&mesh);
        for (a, b) in r.mass.iter().zip(&m) {
            assert!((a - b).abs() < 1e-12);
        }
    }

    #[test]
    fn flips_remove_negative_weights_and_keep_the_area() {
        // A grid with vertices jittered in-plane has obtuse pairs; after flipping all
        // off-diagonal entries are ≤ 0 and the Dirichlet energy of linear functions is exact.
        let mut mesh = shapes::grid(12, 12, 1.0, 1.0);
        let mut s = 12345u64;
        for p in mesh.positions.iter_mut() {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let a = ((s >> 33) as f64 / (1u64 << 31) as f64 - 0.5) * 0.06;
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let b = ((s >> 33) as f64 / (1u64 << 31) as f64 - 0.5) * 0.06;
            if p.x > 0.0 && p.x < 1.0 && p.y > 0.0 && p.y < 1.0 {
                p.x += a;
                p.y += b;
            }
        }
        let l = cotan_laplacian(&mesh);
        assert!(off_diagonal_max(&l) > 0.0, "test needs a non-Delaunay mesh");
        let r = robust_laplacian(
            &mesh,
            &RobustOptions {
                mollify_factor: 0.0,
            },
        )
        .unwrap();
        assert!(off_diagonal_max(&r.laplacian) <= 1e-12);
        assert!(is_symmetric(&r.laplacian, 1e-12));
        let total: f64 = r.mass.iter().sum();
        assert!((total - mesh.area()).abs() < 1e-10);
        // Linear functions: flat intrinsic triangulation, so uᵀLu = |∇u|²·area exactly.
        let u: Vec<f64> = mesh.positions.iter().map(|p| 2.0 * p.x - p.y).collect();
        let mut lu = vec![0.0; u.len()];
        matvec(&r.laplacian, &u, &mut lu);
        let e: f64 = u.iter().zip(&lu).map(|(a, b)| a * b).sum();
        assert!((e - 5.0 * mesh.area()).abs() < 1e-8, "{e}");
    }

    #[test]
    fn non_manifold_fan_gives_a_valid_laplacian() {
        // Three triangles sharing one edge (a "book"), plus a dangling vertex-joined triangle.
        let positions = vec![
            DVec3::ZERO,
            DVec3::Z,
            DVec3::X,
            DVec3::Y,
            DVec3::new(-1.0, -1.0, 0.0),
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(2.0, 1.0, 0.0),
        ];
        let faces = vec![[0, 1, 2], [0, 1, 3], [1, 0, 4], [2, 5, 6]];
        let mesh = Mesh::new(positions, faces).unwrap();
        let r = robust_laplacian(&mesh, &Default::default()).unwrap();
        assert!(off_diagonal_max(&r.laplacian) <= 1e-12);
        let ones = vec![1.0; 7];
        let mut y = vec![0.0; 7];
        matvec(&r.laplacian, &ones, &mut y);
        assert!(y.iter().all(|v| v.abs() < 1e-10));
        let d = r.laplacian.to_dense();
        let s = d.self_adjoint_eigen(faer::Side::Lower).unwrap();
        assert!(s.S().column_vector()[0] > -1e-10);
        assert!((r.mass.iter().sum::<f64>() - mesh.area()).abs() < 1e-4);
    }

    #[test]
    fn point_cloud_of_a_sphere() {
        let mesh = shapes::icosphere(1.0, 3);
        let r = point_cloud_laplacian(&mesh.positions, &PointCloudOptions::default()).unwrap();
        let n = mesh.vertex_count();
        let total: f64 = r.mass.iter().sum();
        assert!(
            (total - 4.0 * std::f64::consts::PI).abs() < 0.05 * 4.0 * std::f64::consts::PI,
            "{total}"
        );
        assert!(off_diagonal_max(&r.laplacian) <= 1e-12);
        let ones = vec![1.0; n];
        let mut y = vec![0.0; n];
        matvec(&r.laplacian, &ones, &mut y);
        assert!(y.iter().all(|v| v.abs() < 1e-9));
        // The first non-zero eigenvalue of the unit sphere is 2 (multiplicity 3).
        let d = r.laplacian.to_dense();
        let minv = faer::Mat::from_fn(n, n, |i, j| d[(i, j)] / (r.mass[i] * r.mass[j]).sqrt());
        let s = minv.self_adjoint_eigen(faer::Side::Lower).unwrap();
        let s = s.S().column_vector();
        assert!(s[0].abs() < 1e-8);
        for k in 1..4 {
            assert!((s[k] - 2.0).abs() < 0.1, "eigenvalue {k}: {}", s[k]);
        }
        assert!(point_cloud_laplacian(&mesh.positions[..2], &Default::default()).is_err());
    }

    #[test]
    fn empty_input_is_an_error() {
        let m = Mesh::new(vec![DVec3::ZERO, DVec3::X], vec![[0, 0, 1]]).unwrap();
        assert!(matches!(
            robust_laplacian(&m, &Default::default()),
            Err(Error::EmptyMesh)
        ));
    }
}
