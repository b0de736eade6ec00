//! Principal curvatures and the curvature descriptors of paper 000.

use crate::mass::voronoi_corner_areas;
use bodymark_mesh::{DVec3, Mesh};
use faer::Mat;

/// Principal curvatures and directions per vertex.
#[derive(Debug, Clone, PartialEq)]
pub struct PrincipalCurvatures {
    /// Maximal curvature `k1 ≥ k2`, `#V`, in inverse length units; positive where the surface
    /// bends away from its (outward) normal, so `1/r` on a sphere of radius `r`.
    pub k1: Vec<f64>,
    /// Minimal curvature, `#V`.
    pub k2: Vec<f64>,
    /// Unit direction of `k1` in the tangent plane, `#V`.
    pub dir1: Vec<DVec3>,
    /// Unit direction of `k2`, `#V` (`normal × dir1`).
    pub dir2: Vec<DVec3>,
    /// Unit vertex normals used (Max 1999 weights), `#V`.
    pub normals: Vec<DVec3>,
}

/// Principal curvatures `(k1, k2, [dir1, dir2])` per vertex; see [`principal_curvatures`].
pub fn principal(mesh: &Mesh) -> (Vec<f64>, Vec<f64>, Vec<[DVec3; 2]>) {
    let p = principal_curvatures(mesh);
    let dirs = p.dir1.iter().zip(&p.dir2).map(|(a, b)| [*a, *b]).collect();
    (p.k1, p.k2, dirs)
}

/// Principal curvatures and directions of a triangle mesh.
///
/// Implements Rusinkiewicz 2004, "Estimating Curvatures and Their Derivatives on Triangle
/// Meshes", §3: per face, the second fundamental form is fitted by least squares to the
/// differences of the vertex normals along the three edges; per vertex, the face tensors are
/// rotated into the vertex's tangent frame and averaged with mixed Voronoi weights (Meyer et
/// al. 2003); the eigen-decomposition gives `k1 ≥ k2` and their directions. Vertex normals use
/// Max 1999 weights. Deviations from the paper: degenerate faces are skipped; vertices on no
/// usable face get zero curvature.
///
/// # Returns
/// [`PrincipalCurvatures`], all fields `#V` long. Curvatures scale as `1/s` when the mesh is
/// scaled by `s`; the sign follows the face orientation (outward normals: convex is positive).
pub fn principal_curvatures(mesh: &Mesh) -> PrincipalCurvatures {
    let n = mesh.vertex_count();
    let normals = max_normals(mesh);
    // Vertex tangent frames.
    let frames: Vec<(DVec3, DVec3)> = normals
        .iter()
        .map(|&nv| {
            let u = nv.any_orthonormal_vector();
            (u, nv.cross(u))
        })
        .collect();
    let mut tensor = vec![[0.0f64; 3]; n];
    let mut weight = vec![0.0f64; n];
    for (f, tri) in mesh.faces.iter().enumerate() {
        let p = mesh.triangle(f);
        let nf = (p[1] - p[0]).cross(p[2] - p[0]);
        let area2 = nf.length();
        let lmax2 = (p[1] - p[0])
            .length_squared()
            .max((p[2] - p[1]).length_squared())
            .max((p[0] - p[2]).length_squared());
        if !(area2 > 1e-12 * lmax2) {
            continue;
        }
        let nf = nf / area2;
        let uf = (p[1] - p[0]).normalize();
        let vf = nf.cross(uf);
        // Least squares for II = [[a, b], [b, c]] in the face frame: 6 equations.
        let mut ata = [[0.0f64; 3]; 3];
        let mut atb = [0.0f64; 3];
        for i in 0..3 {
            let (j, k) = ((i + 1) % 3, (i + 2) % 3);
            let e = p[k] - p[j];
            let dn = normals[tri[k] as usize] - normals[tri[j] as usize];
            let (eu, ev) = (e.dot(uf), e.dot(vf));
            let (du, dv) = (dn.dot(uf), dn.dot(vf));
            // Row 1: [eu, ev, 0] · x = du ; row 2: [0, eu, ev] · x = dv.
            let rows = [([eu, ev, 0.0], du), ([0.0, eu, ev], dv)];
            for (r, rhs) in rows {
                for a in 0..3 {
                    atb[a] += r[a] * rhs;
                    for b in 0..3 {
                        ata[a][b] += r[a] * r[b];
                    }
                }
            }
        }
        let Some(x) = solve3(ata, atb) else { continue };
        let vor = voronoi_corner_areas(p);
        for c in 0..3 {
            let v = tri[c] as usize;
            let (up, vp) = frames[v];
            let (up, vp) = rotate_frame_to(up, vp, normals[v], nf);
            let ku = [up.dot(uf), up.dot(vf)];
            let kv = [vp.dot(uf), vp.dot(vf)];
            let ii = |a: [f64; 2], b: [f64; 2]| {
                a[0] * (x[0] * b[0] + x[1] * b[1]) + a[1] * (x[1] * b[0] + x[2] * b[1])
            };
            let w = vor[c];
            tensor[v][0] += w * ii(ku, ku);
            tensor[v][1] += w * ii(ku, kv);
            tensor[v][2] += w * ii(kv, kv);
            weight[v] += w;
        }
    }
    let mut k1 = vec![0.0; n];
    let mut k2 = vec![0.0; n];
    let mut dir1 = vec![DVec3::ZERO; n];
    let mut dir2 = vec![DVec3::ZERO; n];
    for v in 0..n {
        let (u, w) = frames[v];
        if !(weight[v] > 0.0) {
            dir1[v] = u;
            dir2[v] = w;
            continue;
        }
        let [a, b, c] = tensor[v].map(|t| t / weight[v]);
        // Eigen-decomposition of [[a, b], [b, c]].
        let mean = 0.5 * (a + c);
        let rad = (0.25 * (a - c) * (a - c) + b * b).sqrt();
        k1[v] = mean + rad;
        k2[v] = mean - rad;
        let angle = 0.5 * (2.0 * b).atan2(a - c);
        let d = u * angle.cos() + w * angle.sin();
        dir1[v] = d;
        dir2[v] = normals[v].cross(d);
    }
    PrincipalCurvatures {
        k1,
        k2,
        dir1,
        dir2,
        normals,
    }
}

/// Names of the columns of [`descriptors`].
pub const DESCRIPTOR_NAMES: [&str; 10] = [
    "k1",
    "k2",
    "mean",
    "gaussian",
    "shape_index",
    "curvedness",
    "log_curvedness",
    "anisotropy",
    "abs_sum",
    "bending",
];

/// The 10 curvature descriptors of paper 000 (Table 1: `k1`, `k2` and 8 combinations), as a
/// `#V × 10` matrix with columns [`DESCRIPTOR_NAMES`]:
///
/// | column | formula |
/// |---|---|
/// | `k1`, `k2` | principal curvatures, `k1 ≥ k2` ([`principal_curvatures`]) |
/// | `mean` | $H = (k_1 + k_2)/2$ |
/// | `gaussian` | $K = k_1 k_2$ |
/// | `shape_index` | $S = \tfrac{2}{\pi}\arctan\frac{k_1 + k_2}{k_1 - k_2}$ (Koenderink & van Doorn 1992), in `[-1, 1]`, `1` on convex caps, `0` at umbilic-free saddles and flat points |
/// | `curvedness` | $C = \sqrt{(k_1^2 + k_2^2)/2}$ (Koenderink & van Doorn 1992) |
/// | `log_curvedness` | $\ln(C\,\bar h + 10^{-6})$, `h̄` the mean edge length (dimensionless) |
/// | `anisotropy` | $k_1 - k_2$ |
/// | `abs_sum` | $|k_1| + |k_2|$ |
/// | `bending` | $k_1^2 + k_2^2$ (bending energy density) |
///
/// Paper 000 cites its reference [1] for the 8 combinations without listing them; this is
/// our choice of the standard ones (mean, Gaussian, shape index, curvedness and its log,
/// anisotropy, total absolute curvature, bending energy).
pub fn descriptors(mesh: &Mesh) -> Mat<f64> {
    let p = principal_curvatures(mesh);
    descriptors_from(&p, mesh.mean_edge_length())
}

/// [`descriptors`] from precomputed principal curvatures and the mean edge length.
pub fn descriptors_from(p: &PrincipalCurvatures, mean_edge: f64) -> Mat<f64> {
    let n = p.k1.len();
    Mat::from_fn(n, 10, |v, c| {
        let (a, b) = (p.k1[v], p.k2[v]);
        let curvedness = ((a * a + b * b) / 2.0).sqrt();
        match c {
            0 => a,
            1 => b,
            2 => 0.5 * (a + b),
            3 => a * b,
            4 => {
                if a == b && a == 0.0 {
                    0.0
                } else {
                    std::f64::consts::FRAC_2_PI * (a + b).atan2(a - b)
                }
            }
            5 => curvedness,
            6 => (curvedness * mean_edge + 1e-6).ln(),
            7 => a - b,
            8 => a.abs() + b.abs(),
            _ => a * a + b * b,
        }
    })
}

/// Vertex normals with Max 1999 weights ("Weights for computing vertex normals from facet
/// normals"): $\sum_f \frac{e_1\times e_2}{|e_1|^2|e_2|^2}$ over the two edges at the vertex,
/// exact for points on a sphere.
pub fn max_normals(mesh: &Mesh) -> Vec<DVec3> {
    let mut nrm = vec![DVec3::ZERO; mesh.vertex_count()];
    for (f, tri) in mesh.faces.iter().enumerate() {
        let p = mesh.triangle(f);
        for c in 0..3 {
            let e1 = p[(c + 1) % 3] - p[c];
            let e2 = p[(c + 2) % 3] - p[c];
            let d = e1.length_squared() * e2.length_squared();
            if d > 0.0 {
                nrm[tri[c] as usize] += e1.cross(e2) / d;
            }
        }
    }
    nrm.iter().map(|v| v.normalize_or_zero()).collect()
}

/// Rotate the frame `(u, v)` with normal `from` so that its normal becomes `to`.
fn rotate_frame_to(u: DVec3, v: DVec3, from: DVec3, to: DVec3) -> (DVec3, DVec3) {
    let d = from.dot(to);
    if d <= -1.0 + 1e-12 {
        return (-u, -v);
    }
    // Rodrigues rotation about from × to, written without trigonometry.
    let axis = from.cross(to);
    let rot = |x: DVec3| x * d + axis.cross(x) + axis * (axis.dot(x) / (1.0 + d));
    (rot(u), rot(v))
}

/// Solve a symmetric 3×3 system by Cramer's rule; `None` when singular.
fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(a);
    let scale = a.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    if !(d.abs() > 1e-14 * scale * scale * scale) {
        return None;
    }
    let mut x = [0.0; 3];
    for i in 0..3 {
        let mut m = a;
        for r in 0..3 {
            m[r][i] = b[r];
        }
        x[i] = det(m) / d;
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::shapes;

    #[test]
    fn sphere_curvatures_are_one_over_r() {
        let r = 2.5;
        let mesh = shapes::icosphere(r, 4);
        let p = principal_curvatures(&mesh);
        for v in 0..mesh.vertex_count() {
            assert!((p.k1[v] - 1.0 / r).abs() < 0.005 / r, "k1 {}", p.k1[v]);
            assert!((p.k2[v] - 1.0 / r).abs() < 0.005 / r, "k2 {}", p.k2[v]);
        }
        let d = descriptors(&mesh);
        assert!(
            (d[(0, 4)] - 1.0).abs() < 0.01,
            "shape index of a convex cap {}",
            d[(0, 4)]
        );
        assert!((d[(0, 3)] - 1.0 / (r * r)).abs() < 0.01 / (r * r));
    }

    #[test]
    fn torus_curvatures_match_the_analytic_ones() {
        // Torus (R, r): around the tube 1/r; along the ring cos v / (R + r cos v).
        let (big, small) = (1.0, 0.3);
        let (nu, nv) = (120, 40);
        let mesh = shapes::torus(big, small, nu, nv);
        let p = principal_curvatures(&mesh);
        let mut worst: f64 = 0.0;
        for i in 0..nu {
            for j in 0..nv {
                let v = std::f64::consts::TAU * j as f64 / nv as f64;
                let a = 1.0 / small;
                let b = v.cos() / (big + small * v.cos());
                let (e1, e2) = (a.max(b), a.min(b));
                let id = i * nv + j;
                worst = worst.max((p.k1[id] - e1).abs()).max((p.k2[id] - e2).abs());
                // The k1 direction runs around the tube (perpendicular to the ring direction).
                let u = std::f64::consts::TAU * i as f64 / nu as f64;
                let ring_dir = DVec3::new(-u.sin(), u.cos(), 0.0);
                assert!(p.dir1[id].dot(ring_dir).abs() < 0.1);
            }
        }
        eprintln!(
            "torus: worst curvature error {worst:.2e} (1/r = {})",
            1.0 / small
        );
        assert!(worst < 0.03 / small, "worst error {worst}");
        // Saddle points on the inner equator have negative Gaussian curvature.
        let d = descriptors(&mesh);
        let inner = nv / 2;
        assert!(d[(inner, 3)] < 0.0);
        assert!(d.col(6).iter().all(|x| x.is_finite()));
    }

    #[test]
    fn flat_grid_has_zero_curvature() {
        let mesh = shapes::grid(10, 10, 1.0, 1.0);
        let p = principal_curvatures(&mesh);
        assert!(p.k1.iter().chain(&p.k2).all(|k| k.abs() < 1e-9));
    }
}
