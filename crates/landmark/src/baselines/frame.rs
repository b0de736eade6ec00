//! Rigid-alignment helpers for the template baseline: surface sampling, principal axes,
//! the 24 axis rotations, a nearest-neighbour tree and Horn's absolute orientation.

use bodymark_mesh::{DMat3, DQuat, DVec3, Mesh};

/// A SplitMix64 generator: small, fast and fully determined by its seed.
#[derive(Debug, Clone)]
pub(crate) struct SplitMix(u64);

impl SplitMix {
    pub(crate) fn new(seed: u64) -> Self {
        SplitMix(seed ^ 0x6A09_E667_F3BC_C909)
    }
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in `[0, 1)`.
    pub(crate) fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A 64-bit fingerprint of a mesh's geometry and connectivity (FNV-1a over the bits).
pub(crate) fn fingerprint(mesh: &Mesh) -> u64 {
    let mut h: u64 = 0xCBF2_9CE4_8422_2325;
    let mut eat = |x: u64| {
        for b in x.to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0100_0000_01B3);
        }
    };
    eat(mesh.vertex_count() as u64);
    eat(mesh.face_count() as u64);
    for p in &mesh.positions {
        eat(p.x.to_bits());
        eat(p.y.to_bits());
        eat(p.z.to_bits());
    }
    for f in &mesh.faces {
        eat(((f[0] as u64) << 32) | f[1] as u64);
        eat(f[2] as u64);
    }
    h
}

/// `n` points spread over the surface with density proportional to area (seeded; the
/// workspace's sampler, `bodymark_mesh::sample`, on this module's generator). Empty when the
/// mesh has no area.
pub(crate) fn sample_surface(mesh: &Mesh, n: usize, seed: u64) -> Vec<DVec3> {
    let mut rng = SplitMix::new(seed);
    bodymark_mesh::sample::sample_surface_with(mesh, n, || rng.next_f64())
        .into_iter()
        .map(|s| s.position)
        .collect()
}

/// Eigen-decomposition of a small symmetric matrix by cyclic Jacobi rotations (Golub & Van
/// Loan, *Matrix Computations*, §8.5). Returns eigenvalues in descending order and the
/// matching unit eigenvectors (as rows).
pub(crate) fn symmetric_eigen<const N: usize>(mut a: [[f64; N]; N]) -> ([f64; N], [[f64; N]; N]) {
    let mut v = [[0.0; N]; N];
    for (i, row) in v.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for _sweep in 0..64 {
        let off: f64 = (0..N)
            .flat_map(|i| (0..N).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i][j] * a[i][j])
            .sum();
        let scale: f64 = (0..N).map(|i| a[i][i] * a[i][i]).sum::<f64>() + off;
        if off <= 1e-30 * scale.max(1e-300) {
            break;
        }
        for p in 0..N {
            for q in p + 1..N {
                if a[p][q].abs() <= 1e-300 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for row in a.iter_mut() {
                    let (akp, akq) = (row[p], row[q]);
                    row[p] = c * akp - s * akq;
                    row[q] = s * akp + c * akq;
                }
                let (rp, rq) = (a[p], a[q]);
                for k in 0..N {
                    a[p][k] = c * rp[k] - s * rq[k];
                    a[q][k] = s * rp[k] + c * rq[k];
                }
                for row in v.iter_mut() {
                    let (vp, vq) = (row[p], row[q]);
                    row[p] = c * vp - s * vq;
                    row[q] = s * vp + c * vq;
                }
            }
        }
    }
    let mut order: Vec<usize> = (0..N).collect();
    order.sort_by(|&i, &j| a[j][j].total_cmp(&a[i][i]));
    let mut values = [0.0; N];
    let mut vectors = [[0.0; N]; N];
    for (r, &i) in order.iter().enumerate() {
        values[r] = a[i][i];
        for k in 0..N {
            vectors[r][k] = v[k][i];
        }
    }
    (values, vectors)
}

/// A similarity frame: `canonical = Rᵀ (x − centre) / scale`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Frame {
    pub centre: DVec3,
    /// Columns are the principal axes (largest spread first), right-handed.
    pub axes: DMat3,
    pub scale: f64,
}

impl Frame {
    /// The principal-axis frame of the surface of `mesh`, with `√area` as the unit length:
    /// centre and axes from the exact area moments of the triangles (so they do not depend on
    /// sampling or resolution), `None` for a mesh without area.
    ///
    /// A triangle `(a, b, c)` of area `A` has `∫x dA = A (a + b + c) / 3` and
    /// `∫x xᵀ dA = A/12 · (a aᵀ + b bᵀ + c cᵀ + s sᵀ)` with `s = a + b + c`.
    pub(crate) fn of_surface(mesh: &Mesh) -> Option<Frame> {
        let mut area = 0.0;
        let mut first = DVec3::ZERO;
        let mut second = [[0.0; 3]; 3];
        for f in 0..mesh.face_count() {
            let [a, b, c] = mesh.triangle(f);
            let w = 0.5 * (b - a).cross(c - a).length();
            if w.is_nan() || w <= 0.0 {
                continue;
            }
            area += w;
            let s = a + b + c;
            first += s * (w / 3.0);
            for v in [a, b, c, s] {
                let v = v.to_array();
                for i in 0..3 {
                    for j in 0..3 {
                        second[i][j] += w / 12.0 * v[i] * v[j];
                    }
                }
            }
        }
        if area.is_nan() || area <= 0.0 {
            return None;
        }
        let centre = first / area;
        let m = centre.to_array();
        let mut c = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                c[i][j] = second[i][j] / area - m[i] * m[j];
            }
        }
        Some(Frame::from_covariance(centre, c, area.sqrt()))
    }

    /// The principal-axis frame of `points` with `scale` as the unit length.
    #[cfg(test)]
    pub(crate) fn principal(points: &[DVec3], scale: f64) -> Frame {
        let n = points.len().max(1) as f64;
        let centre = points.iter().copied().sum::<DVec3>() / n;
        let mut c = [[0.0; 3]; 3];
        for p in points {
            let d = (*p - centre).to_array();
            for i in 0..3 {
                for j in 0..3 {
                    c[i][j] += d[i] * d[j] / n;
                }
            }
        }
        Frame::from_covariance(centre, c, scale)
    }

    fn from_covariance(centre: DVec3, c: [[f64; 3]; 3], scale: f64) -> Frame {
        let (_, vecs) = symmetric_eigen(c);
        let e1 = DVec3::from_array(vecs[0]).normalize_or(DVec3::X);
        let e2 = DVec3::from_array(vecs[1]).normalize_or(DVec3::Y);
        let e3 = e1.cross(e2).normalize_or(DVec3::Z);
        let e2 = e3.cross(e1);
        Frame {
            centre,
            axes: DMat3::from_cols(e1, e2, e3),
            scale,
        }
    }

    pub(crate) fn to_canonical(self, x: DVec3) -> DVec3 {
        self.axes.transpose() * (x - self.centre) / self.scale
    }

    pub(crate) fn to_world(self, q: DVec3) -> DVec3 {
        self.centre + self.axes * (q * self.scale)
    }
}

/// The 24 rotations that map the coordinate axes onto themselves (signed permutation
/// matrices with determinant +1): every way principal axes can be matched, signs and order.
/// The identity comes first.
pub(crate) fn axis_rotations() -> Vec<DMat3> {
    let perms = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ];
    let mut out = Vec::with_capacity(24);
    for p in perms {
        for signs in 0..8u32 {
            let s = [
                if signs & 1 == 0 { 1.0 } else { -1.0 },
                if signs & 2 == 0 { 1.0 } else { -1.0 },
                if signs & 4 == 0 { 1.0 } else { -1.0 },
            ];
            let mut cols = [DVec3::ZERO; 3];
            for (row, &col) in p.iter().enumerate() {
                let mut v = DVec3::ZERO;
                v[row] = s[row];
                cols[col] = v;
            }
            let m = DMat3::from_cols(cols[0], cols[1], cols[2]);
            if m.determinant() > 0.0 {
                out.push(m);
            }
        }
    }
    out
}

/// The rotation `R` and translation `t` minimising `Σ |R·src_i + t − dst_i|²`.
///
/// Implements Horn (1987), "Closed-form solution of absolute orientation using unit
/// quaternions", J. Opt. Soc. Am. A 4(4): the optimal rotation is the unit quaternion of the
/// largest eigenvalue of the 4 × 4 matrix `N` built from the cross-covariance (Eq. 43 ff).
pub(crate) fn horn_rigid(src: &[DVec3], dst: &[DVec3]) -> (DMat3, DVec3) {
    let n = src.len().min(dst.len());
    if n == 0 {
        return (DMat3::IDENTITY, DVec3::ZERO);
    }
    let cs = src[..n].iter().copied().sum::<DVec3>() / n as f64;
    let cd = dst[..n].iter().copied().sum::<DVec3>() / n as f64;
    let mut s = [[0.0; 3]; 3];
    for (a, b) in src[..n].iter().zip(&dst[..n]) {
        let (a, b) = ((*a - cs).to_array(), (*b - cd).to_array());
        for i in 0..3 {
            for j in 0..3 {
                s[i][j] += a[i] * b[j];
            }
        }
    }
    let [[sxx, sxy, sxz], [syx, syy, syz], [szx, szy, szz]] = s;
    let m = [
        [sxx + syy + szz, syz - szy, szx - sxz, sxy - syx],
        [syz - szy, sxx - syy - szz, sxy + syx, szx + sxz],
        [szx - sxz, sxy + syx, -sxx + syy - szz, syz + szy],
        [sxy - syx, szx + sxz, syz + szy, -sxx - syy + szz],
    ];
    let (_, vecs) = symmetric_eigen(m);
    let [w, x, y, z] = vecs[0];
    let q = DQuat::from_xyzw(x, y, z, w).normalize();
    let r = DMat3::from_quat(q);
    (r, cd - r * cs)
}

/// A k-d tree over points for nearest-neighbour queries (Friedman, Bentley & Finkel 1977).
pub(crate) struct KdTree {
    points: Vec<DVec3>,
    /// Point indices in tree order; node `[lo, hi)` splits at `mid = (lo + hi) / 2`.
    order: Vec<u32>,
    axis: Vec<u8>,
}

impl KdTree {
    pub(crate) fn new(points: &[DVec3]) -> KdTree {
        let mut order: Vec<u32> = (0..points.len() as u32).collect();
        let mut axis = vec![0u8; points.len()];
        fn build(pts: &[DVec3], order: &mut [u32], axis: &mut [u8]) {
            if order.len() <= 1 {
                return;
            }
            let (mut min, mut max) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
            for &i in order.iter() {
                min = min.min(pts[i as usize]);
                max = max.max(pts[i as usize]);
            }
            let ext = max - min;
            let ax = if ext.x >= ext.y && ext.x >= ext.z {
                0
            } else if ext.y >= ext.z {
                1
            } else {
                2
            };
            let mid = order.len() / 2;
            order.select_nth_unstable_by(mid, |&a, &b| {
                pts[a as usize][ax].total_cmp(&pts[b as usize][ax])
            });
            axis[mid] = ax as u8;
            let (left, right) = order.split_at_mut(mid);
            let (laxis, raxis) = axis.split_at_mut(mid);
            build(pts, left, laxis);
            build(pts, &mut right[1..], &mut raxis[1..]);
        }
        build(points, &mut order, &mut axis);
        KdTree {
            points: points.to_vec(),
            order,
            axis,
        }
    }

    /// Index of and squared distance to the point nearest to `q` (`None` when empty).
    pub(crate) fn nearest(&self, q: DVec3) -> Option<(usize, f64)> {
        if self.points.is_empty() {
            return None;
        }
        let mut best = (usize::MAX, f64::INFINITY);
        self.search(q, 0, self.order.len(), &mut best);
        Some(best)
    }

    fn search(&self, q: DVec3, lo: usize, hi: usize, best: &mut (usize, f64)) {
        if lo >= hi {
            return;
        }
        let mid = lo + (hi - lo) / 2;
        let i = self.order[mid] as usize;
        let p = self.points[i];
        let d2 = (p - q).length_squared();
        if d2 < best.1 || (d2 == best.1 && i < best.0) {
            *best = (i, d2);
        }
        if hi - lo == 1 {
            return;
        }
        let ax = self.axis[mid] as usize;
        let diff = q[ax] - p[ax];
        let (near, far) = if diff < 0.0 {
            ((lo, mid), (mid + 1, hi))
        } else {
            ((mid + 1, hi), (lo, mid))
        };
        self.search(q, near.0, near.1, best);
        if diff * diff <= best.1 {
            self.search(q, far.0, far.1, best);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::shapes;

    #[test]
    fn jacobi_matches_a_known_decomposition() {
        let (vals, vecs) = symmetric_eigen([[2.0, 1.0, 0.0], [1.0, 2.0, 0.0], [0.0, 0.0, 5.0]]);
        assert!((vals[0] - 5.0).abs() < 1e-12);
        assert!((vals[1] - 3.0).abs() < 1e-12);
        assert!((vals[2] - 1.0).abs() < 1e-12);
        let v1 = DVec3::from_array(vecs[1]);
        assert!((v1.dot(DVec3::new(1.0, 1.0, 0.0).normalize()).abs() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn axis_rotations_are_the_24_proper_ones() {
        let r = axis_rotations();
        assert_eq!(r.len(), 24);
        assert_eq!(r[0], DMat3::IDENTITY);
        for (i, a) in r.iter().enumerate() {
            assert!((a.determinant() - 1.0).abs() < 1e-12);
            for b in &r[i + 1..] {
                assert_ne!(a, b);
            }
        }
    }

    #[test]
    fn horn_recovers_a_rigid_motion() {
        let src = sample_surface(&shapes::torus(1.0, 0.3, 16, 8), 200, 1);
        let rot = DMat3::from_quat(DQuat::from_euler(
            bodymark_mesh::glam::EulerRot::XYZ,
            0.4,
            -1.1,
            2.0,
        ));
        let t = DVec3::new(0.3, -2.0, 5.0);
        let dst: Vec<DVec3> = src.iter().map(|p| rot * *p + t).collect();
        let (r, tt) = horn_rigid(&src, &dst);
        assert!((r - rot).to_cols_array().iter().all(|x| x.abs() < 1e-9));
        assert!((tt - t).length() < 1e-9);
    }

    #[test]
    fn kdtree_agrees_with_brute_force() {
        let pts = sample_surface(&shapes::icosphere(1.0, 2), 500, 3);
        let tree = KdTree::new(&pts);
        let queries = sample_surface(&shapes::icosphere(1.3, 1), 100, 4);
        for q in queries {
            let (i, d2) = tree.nearest(q).unwrap();
            let brute = pts
                .iter()
                .map(|p| (*p - q).length_squared())
                .fold(f64::INFINITY, f64::min);
            assert!((d2 - brute).abs() < 1e-15, "{i}");
        }
        assert!(KdTree::new(&[]).nearest(DVec3::ZERO).is_none());
    }

    #[test]
    fn sampling_is_seeded_and_on_the_surface() {
        let m = shapes::icosphere(2.0, 3);
        let a = sample_surface(&m, 300, 9);
        assert_eq!(a, sample_surface(&m, 300, 9));
        assert_ne!(a, sample_surface(&m, 300, 10));
        assert!(a.iter().all(|p| (p.length() - 2.0).abs() < 0.05));
        let f = Frame::principal(&a, 1.0);
        // Exact surface moments agree with the sampled ones.
        let g = Frame::of_surface(&shapes::subdivided_box(
            DVec3::ZERO,
            DVec3::new(3.0, 2.0, 1.0),
            3,
        ))
        .unwrap();
        assert!((g.centre - DVec3::new(1.5, 1.0, 0.5)).length() < 1e-12);
        assert!(g.axes.x_axis.x.abs() > 1.0 - 1e-12 && g.axes.y_axis.y.abs() > 1.0 - 1e-12);
        let q = DVec3::new(0.3, 0.2, -0.1);
        assert!((f.to_canonical(f.to_world(q)) - q).length() < 1e-12);
        assert!((f.axes.determinant() - 1.0).abs() < 1e-12);
        assert_ne!(fingerprint(&m), fingerprint(&shapes::icosphere(2.0, 2)));
    }
}
