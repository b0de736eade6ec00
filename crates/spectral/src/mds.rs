//! Multi-dimensional scaling of geodesic distances: bending-invariant canonical forms
//! (paper 003, after Elad & Kimmel 2003).

use crate::eigen::dense_sym_eigen;
use crate::geodesic::{HeatDistanceSolver, HeatOptions};
use crate::{Error, Result};
use bodymark_mesh::{DVec3, Mesh};
use faer::{Mat, MatRef, Par};
use rayon::prelude::*;

/// Classical (Torgerson) MDS: coordinates in `R^dim` whose Euclidean distances best
/// reproduce `distances` (an `n × n` symmetric matrix), from the top eigenpairs of the doubly
/// centred matrix $B = -\tfrac12 J D^{\circ 2} J$.
///
/// Implements Torgerson 1952 / Borg & Groenen 2005, §12.1. Dimensions with non-positive
/// eigenvalues get zero coordinates.
///
/// # Returns
/// `n × dim` coordinates, centred at the origin, axes ordered by decreasing variance.
///
/// # Errors
/// [`Error::InvalidArgument`] for a non-square matrix; [`Error::NotConverged`] if the dense
/// eigensolver fails.
pub fn classical_mds(distances: MatRef<'_, f64>, dim: usize) -> Result<Mat<f64>> {
    let n = distances.nrows();
    if distances.ncols() != n {
        return Err(Error::invalid(
            "distances",
            format!("must be square, got {}×{}", n, distances.ncols()),
        ));
    }
    let (vals, vecs, _) = centred_eigen(distances, dim)?;
    Ok(Mat::from_fn(n, dim, |i, k| {
        vals[k].max(0.0).sqrt() * vecs[(i, k)]
    }))
}

/// Top `dim` eigenpairs of `B = -½ J D² J` and the column means of `D²`.
fn centred_eigen(d: MatRef<'_, f64>, dim: usize) -> Result<(Vec<f64>, Mat<f64>, Vec<f64>)> {
    let n = d.nrows();
    let d2 = Mat::<f64>::from_fn(n, n, |i, j| {
        let v = 0.5 * (d[(i, j)] + d[(j, i)]);
        v * v
    });
    let col_mean: Vec<f64> = (0..n)
        .map(|j| (0..n).map(|i| d2[(i, j)]).sum::<f64>() / n as f64)
        .collect();
    let total = col_mean.iter().sum::<f64>() / n as f64;
    let b = Mat::<f64>::from_fn(n, n, |i, j| {
        -0.5 * (d2[(i, j)] - col_mean[i] - col_mean[j] + total)
    });
    let (vals, vecs) = dense_sym_eigen(b.as_ref(), Par::Seq)?;
    let dim = dim.min(n);
    let top: Vec<f64> = (0..dim).map(|k| vals[n - 1 - k]).collect();
    let v = Mat::from_fn(n, dim, |i, k| vecs[(i, n - 1 - k)]);
    Ok((top, v, col_mean))
}

/// Landmark MDS: classical MDS of the landmarks, then every point placed by distance-based
/// triangulation from its distances to the landmarks.
///
/// Implements de Silva & Tenenbaum 2004, "Sparse multidimensional scaling using landmark
/// points", §3: $x_a = -\tfrac12 L^{\#}(\delta_a - \bar\delta)$ with $L^{\#}$ the pseudo-inverse
/// of the landmark embedding, $\delta_a$ the squared distances from point `a` to the landmarks
/// and $\bar\delta$ their landmark-wise mean. Deviations from the paper: none.
///
/// # Arguments
/// * `to_landmarks` – `#V × #L` distances from every point to every landmark (column `l` is
///   the distance field of landmark `l`).
/// * `landmarks` – the `#L` landmark point indices (rows of `to_landmarks`), `#L > dim`.
///
/// # Returns
/// `#V × dim` coordinates.
///
/// # Errors
/// [`Error::InvalidArgument`] for inconsistent sizes or too few landmarks.
pub fn classical_landmark_mds(
    to_landmarks: MatRef<'_, f64>,
    landmarks: &[u32],
    dim: usize,
) -> Result<Mat<f64>> {
    let (n, nl) = (to_landmarks.nrows(), to_landmarks.ncols());
    if landmarks.len() != nl || nl <= dim {
        return Err(Error::invalid(
            "landmarks",
            format!("need more than {dim} landmarks, one per column of the distances ({nl} columns, {} landmarks)", landmarks.len()),
        ));
    }
    if let Some(&bad) = landmarks.iter().find(|&&l| l as usize >= n) {
        return Err(Error::VertexOutOfRange {
            index: bad as usize,
            vertex_count: n,
        });
    }
    let block = Mat::<f64>::from_fn(nl, nl, |i, j| to_landmarks[(landmarks[i] as usize, j)]);
    let (vals, vecs, mean_sq) = centred_eigen(block.as_ref(), dim)?;
    // Pseudo-inverse rows: v_k / sqrt(λ_k).
    let pinv: Vec<Vec<f64>> = (0..dim)
        .map(|k| {
            let s = if vals[k] > 1e-12 * vals[0].abs().max(f64::MIN_POSITIVE) {
                1.0 / vals[k].sqrt()
            } else {
                0.0
            };
            (0..nl).map(|l| vecs[(l, k)] * s).collect()
        })
        .collect();
    Ok(Mat::from_fn(n, dim, |a, k| {
        let mut acc = 0.0;
        for l in 0..nl {
            let d = to_landmarks[(a, l)];
            acc += pinv[k][l] * (d * d - mean_sq[l]);
        }
        -0.5 * acc
    }))
}

/// Options of [`smacof`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SmacofOptions {
    /// Largest number of Guttman iterations. Default `300`.
    pub max_iterations: usize,
    /// Stop when the stress decreases by less than this fraction. Default `1e-6`.
    pub tolerance: f64,
}

impl Default for SmacofOptions {
    fn default() -> Self {
        SmacofOptions {
            max_iterations: 300,
            tolerance: 1e-6,
        }
    }
}

/// Least-squares (metric) MDS by stress majorisation: minimises the raw stress
/// $\sigma(X) = \sum_{i<j}(\|x_i - x_j\| - d_{ij})^2$ from a starting configuration.
///
/// Implements de Leeuw 1977 / Borg & Groenen 2005, §8.6 (SMACOF with unit weights): the
/// Guttman transform $X \leftarrow \tfrac1n B(X)X$, which never increases the stress. Each
/// iteration makes one pass over the pairs, computing the stress of the current configuration
/// and its Guttman transform together; it stops when the stress decreased by less than
/// `tolerance` times its value, or after `max_iterations` transforms.
///
/// # Returns
/// The final `n × dim` configuration, its raw stress and the number of Guttman transforms.
///
/// # Errors
/// [`Error::InvalidArgument`] when sizes disagree.
pub fn smacof(
    distances: MatRef<'_, f64>,
    init: MatRef<'_, f64>,
    options: &SmacofOptions,
) -> Result<SmacofResult> {
    let n = distances.nrows();
    if distances.ncols() != n || init.nrows() != n {
        return Err(Error::invalid(
            "init",
            format!(
                "need {n} rows matching the {n}×{n} distances, got {}",
                init.nrows()
            ),
        ));
    }
    let dim = init.ncols();
    // Row-major copies: the pair loop reads whole rows.
    let d: Vec<f64> = (0..n * n)
        .map(|e| {
            let (i, j) = (e / n, e % n);
            0.5 * (distances[(i, j)] + distances[(j, i)])
        })
        .collect();
    let mut x: Vec<f64> = (0..n * dim).map(|e| init[(e / dim, e % dim)]).collect();
    // One pass: (stress of x, Guttman transform of x).
    let step = |x: &[f64]| -> (f64, Vec<f64>) {
        let parts: Vec<(f64, Vec<f64>)> = (0..n)
            .into_par_iter()
            .map(|i| {
                let xi = &x[i * dim..(i + 1) * dim];
                let di = &d[i * n..(i + 1) * n];
                let mut row = vec![0.0; dim];
                let (mut bii, mut s) = (0.0, 0.0);
                for j in 0..n {
                    if j == i {
                        continue;
                    }
                    let xj = &x[j * dim..(j + 1) * dim];
                    let dij = xi
                        .iter()
                        .zip(xj)
                        .map(|(a, b)| (a - b) * (a - b))
                        .sum::<f64>()
                        .sqrt();
                    if j > i {
                        s += (dij - di[j]) * (dij - di[j]);
                    }
                    if dij > 0.0 {
                        let b = di[j] / dij;
                        bii += b;
                        for k in 0..dim {
                            row[k] -= b * xj[k];
                        }
                    }
                }
                for k in 0..dim {
                    row[k] = (row[k] + bii * xi[k]) / n as f64;
                }
                (s, row)
            })
            .collect();
        let stress = parts.iter().map(|p| p.0).sum();
        (stress, parts.into_iter().flat_map(|p| p.1).collect())
    };
    let (mut s, mut next) = step(&x);
    let mut iterations = 0;
    while iterations < options.max_iterations {
        let (s_next, after) = step(&next);
        iterations += 1;
        let done = s - s_next <= options.tolerance * s;
        x = std::mem::replace(&mut next, after);
        s = s_next;
        if done {
            break;
        }
    }
    Ok(SmacofResult {
        positions: Mat::from_fn(n, dim, |i, k| x[i * dim + k]),
        stress: s,
        iterations,
    })
}

/// What [`smacof`] returns.
#[derive(Debug, Clone, PartialEq)]
pub struct SmacofResult {
    /// The final `n × dim` configuration.
    pub positions: Mat<f64>,
    /// Its raw stress $\sum_{i<j}(\|x_i - x_j\| - d_{ij})^2$.
    pub stress: f64,
    /// Guttman transforms applied.
    pub iterations: usize,
}

/// Options of [`canonical_form`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CanonicalOptions {
    /// Landmark vertices for the coarse embedding (farthest-point samples). Default `300`.
    pub landmarks: usize,
    /// Stress-majorisation settings for the landmarks.
    pub smacof: SmacofOptions,
    /// Guttman iterations for placing each remaining vertex. Default `20`.
    pub placement_iterations: usize,
    /// How geodesic distances are computed. Default [`GeodesicMethod::FastMarching`] (as paper
    /// 003; exact on flat regions).
    pub method: GeodesicMethod,
}

/// Geodesic distance method for [`canonical_form`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum GeodesicMethod {
    /// Fast marching with point-source updates ([`crate::geodesic::fast_marching`]).
    FastMarching,
    /// The heat method with the given options.
    Heat(HeatOptions),
}

impl Default for CanonicalOptions {
    fn default() -> Self {
        CanonicalOptions {
            landmarks: 300,
            smacof: SmacofOptions::default(),
            placement_iterations: 20,
            method: GeodesicMethod::FastMarching,
        }
    }
}

/// The bending-invariant canonical form of a mesh: the same faces with vertices moved to
/// points of `R³` whose Euclidean distances approximate the geodesic distances on the mesh.
///
/// Implements paper 003 (Wuhrer et al.), §3, after Elad & Kimmel 2003 and the coarse-to-fine
/// scheme of Wuhrer et al.: geodesic distances ([`CanonicalOptions::method`], fast marching by
/// default) from `n'` farthest-point landmarks,
/// classical landmark MDS ([`classical_landmark_mds`]) as the start, SMACOF on the landmarks
/// ([`smacof`]), then each remaining vertex placed by minimising its own stress to the
/// landmarks (single-point Guttman iterations from its landmark-MDS position). The result is
/// centred and rotated to its principal axes (largest variance along x), with each axis signed
/// so the third moment is positive. Deviations from the paper: the heat method may replace
/// fast marching; the diameter end point that seeds the sampling comes from the heat method.
///
/// Memory is `O(#V · n')`; nothing is quadratic in `#V`.
///
/// # Errors
/// [`Error::EmptyMesh`]; errors of the heat method or the dense eigensolver.
pub fn canonical_form(mesh: &Mesh, options: &CanonicalOptions) -> Result<Mesh> {
    let n = mesh.vertex_count();
    if n < 4 || mesh.faces.is_empty() {
        return Err(Error::EmptyMesh);
    }
    let solver = HeatDistanceSolver::new(mesh, HeatOptions::default())?;
    let fm = crate::geodesic::FastMarching::new(mesh);
    let field = |s: u32| -> Vec<f64> {
        match options.method {
            GeodesicMethod::FastMarching => {
                let mut ws = fm.workspace();
                fm.run(&[s], f64::INFINITY, &mut ws);
                ws.dist
            }
            GeodesicMethod::Heat(h) if h == HeatOptions::default() => {
                solver.distance_from_vertices(&[s])
            }
            GeodesicMethod::Heat(h) => HeatDistanceSolver::new(mesh, h)
                .map(|s2| s2.distance_from_vertices(&[s]))
                .unwrap_or_else(|_| solver.distance_from_vertices(&[s])),
        }
    };
    let nl = options.landmarks.clamp(4, n);
    // Farthest-point sampling, starting at one end of the diameter.
    let (start, _, _) = solver.diameter_endpoints();
    let mut landmarks = vec![start];
    let mut columns: Vec<Vec<f64>> = Vec::with_capacity(nl);
    let mut nearest = vec![f64::INFINITY; n];
    while landmarks.len() <= nl {
        let last = *landmarks.last().expect("non-empty");
        let d = field(last);
        for (m, v) in nearest.iter_mut().zip(&d) {
            *m = m.min(*v);
        }
        columns.push(d);
        if landmarks.len() == nl {
            break;
        }
        let (far, _) = nearest
            .iter()
            .enumerate()
            .filter(|(_, v)| v.is_finite())
            .fold(
                (0usize, -1.0),
                |b, (i, &v)| if v > b.1 { (i, v) } else { b },
            );
        landmarks.push(far as u32);
    }
    landmarks.truncate(columns.len());
    let nl = landmarks.len();
    // Unreachable vertices (other components) are placed at the landmark centroid.
    let big = columns
        .iter()
        .flatten()
        .filter(|v| v.is_finite())
        .fold(0.0f64, |m, &v| m.max(v));
    let to_l = Mat::<f64>::from_fn(n, nl, |v, l| {
        let x = columns[l][v];
        if x.is_finite() {
            x
        } else {
            big
        }
    });
    let start_x = classical_landmark_mds(to_l.as_ref(), &landmarks, 3)?;
    let block = Mat::<f64>::from_fn(nl, nl, |i, j| to_l[(landmarks[i] as usize, j)]);
    let init = Mat::<f64>::from_fn(nl, 3, |i, k| start_x[(landmarks[i] as usize, k)]);
    let lx = smacof(block.as_ref(), init.as_ref(), &options.smacof)?.positions;
    let is_landmark = {
        let mut f = vec![usize::MAX; n];
        for (i, &l) in landmarks.iter().enumerate() {
            f[l as usize] = i;
        }
        f
    };
    let sym = |v: usize, l: usize| -> f64 {
        // Symmetrise with the landmark's own distance field where both are landmarks.
        let li = is_landmark[v];
        if li != usize::MAX {
            0.5 * (to_l[(v, l)] + to_l[(landmarks[l] as usize, li)])
        } else {
            to_l[(v, l)]
        }
    };
    let positions: Vec<DVec3> = (0..n)
        .into_par_iter()
        .map(|v| {
            if is_landmark[v] != usize::MAX {
                let i = is_landmark[v];
                return DVec3::new(lx[(i, 0)], lx[(i, 1)], lx[(i, 2)]);
            }
            let mut x = DVec3::new(start_x[(v, 0)], start_x[(v, 1)], start_x[(v, 2)]);
            for _ in 0..options.placement_iterations {
                let mut acc = DVec3::ZERO;
                for l in 0..nl {
                    let xl = DVec3::new(lx[(l, 0)], lx[(l, 1)], lx[(l, 2)]);
                    let diff = x - xl;
                    let len = diff.length();
                    acc += xl
                        + if len > 0.0 {
                            diff * (sym(v, l) / len)
                        } else {
                            DVec3::ZERO
                        };
                }
                x = acc / nl as f64;
            }
            x
        })
        .collect();
    let mut out = mesh.clone();
    out.positions = principal_axes(&positions);
    out.normals = None;
    Ok(out)
}

/// Centre a point set and rotate it to its principal axes (largest variance first), each axis
/// signed so that the third moment along it is non-negative.
fn principal_axes(points: &[DVec3]) -> Vec<DVec3> {
    let n = points.len().max(1) as f64;
    let c = points.iter().copied().sum::<DVec3>() / n;
    let mut cov = [[0.0; 3]; 3];
    for p in points {
        let d = (*p - c).to_array();
        for r in 0..3 {
            for s in 0..3 {
                cov[r][s] += d[r] * d[s] / n;
            }
        }
    }
    let (_, vecs) = crate::geometry::symmetric_eigen3(cov);
    let mut axes = [
        DVec3::from_array(vecs[2]),
        DVec3::from_array(vecs[1]),
        DVec3::from_array(vecs[0]),
    ];
    for a in axes.iter_mut() {
        let m3: f64 = points.iter().map(|p| (*p - c).dot(*a).powi(3)).sum();
        if m3 < 0.0 {
            *a = -*a;
        }
    }
    points
        .iter()
        .map(|p| {
            let d = *p - c;
            DVec3::new(d.dot(axes[0]), d.dot(axes[1]), d.dot(axes[2]))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::shapes;

    /// RMS distance between point sets after the best rigid motion (with reflection).
    fn procrustes_rms(a: &[DVec3], b: &[DVec3]) -> f64 {
        let n = a.len() as f64;
        let ca = a.iter().copied().sum::<DVec3>() / n;
        let cb = b.iter().copied().sum::<DVec3>() / n;
        let mut h = Mat::<f64>::zeros(3, 3);
        for (p, q) in a.iter().zip(b) {
            let (p, q) = ((*p - ca).to_array(), (*q - cb).to_array());
            for r in 0..3 {
                for s in 0..3 {
                    h[(r, s)] += p[r] * q[s];
                }
            }
        }
        let svd = h.svd().unwrap();
        let rot = svd.U() * svd.V().transpose(); // maps b-frame to a-frame (reflections allowed)
        let mut e = 0.0;
        for (p, q) in a.iter().zip(b) {
            let q = (*q - cb).to_array();
            let rq: Vec<f64> = (0..3)
                .map(|r| (0..3).map(|s| rot[(r, s)] * q[s]).sum())
                .collect();
            let d = (*p - ca).to_array();
            e += (0..3).map(|r| (d[r] - rq[r]).powi(2)).sum::<f64>();
        }
        (e / n).sqrt()
    }

    #[test]
    fn classical_mds_recovers_a_point_set_up_to_rigid_motion() {
        let grid = shapes::grid(6, 5, 2.0, 1.0);
        let mut pts = grid.positions.clone();
        for (i, p) in pts.iter_mut().enumerate() {
            p.z = 0.3 * ((i as f64) * 0.7).sin();
        }
        let n = pts.len();
        let d = Mat::<f64>::from_fn(n, n, |i, j| (pts[i] - pts[j]).length());
        let x = classical_mds(d.as_ref(), 3).unwrap();
        let y: Vec<DVec3> = (0..n)
            .map(|i| DVec3::new(x[(i, 0)], x[(i, 1)], x[(i, 2)]))
            .collect();
        assert!(procrustes_rms(&pts, &y) < 1e-9);
        // Landmark MDS with all points as landmarks agrees; with a subset it is still exact.
        let lm: Vec<u32> = (0..n as u32).step_by(3).collect();
        let cols = Mat::<f64>::from_fn(n, lm.len(), |i, l| d[(i, lm[l] as usize)]);
        let z = classical_landmark_mds(cols.as_ref(), &lm, 3).unwrap();
        let z: Vec<DVec3> = (0..n)
            .map(|i| DVec3::new(z[(i, 0)], z[(i, 1)], z[(i, 2)]))
            .collect();
        assert!(procrustes_rms(&pts, &z) < 1e-9);
        // SMACOF from a perturbed start decreases the stress to ~0.
        let init = Mat::<f64>::from_fn(n, 3, |i, k| x[(i, k)] + 0.05 * ((i * 3 + k) as f64).cos());
        let s = smacof(
            d.as_ref(),
            init.as_ref(),
            &SmacofOptions {
                max_iterations: 2000,
                tolerance: 1e-12,
            },
        )
        .unwrap()
        .stress;
        assert!(s < 1e-8, "stress {s}");
    }

    #[test]
    fn smacof_step_matches_the_dense_guttman_transform_and_never_increases_stress() {
        // Non-Euclidean dissimilarities (|p - q|^0.8) so the stress stays positive.
        let n = 12;
        let pts: Vec<DVec3> = (0..n)
            .map(|i| {
                let t = i as f64;
                DVec3::new(t.cos(), (1.3 * t).sin(), 0.1 * t)
            })
            .collect();
        let d = Mat::<f64>::from_fn(n, n, |i, j| (pts[i] - pts[j]).length().powf(0.8));
        let init = Mat::<f64>::from_fn(n, 3, |i, k| pts[i][k] + 0.01 * (i + k) as f64);
        // Dense reference of one step: B(X)_ij = -d_ij/|x_i - x_j| (i ≠ j), B_ii = -Σ_j B_ij,
        // X⁺ = B(X) X / n.
        let mut b = Mat::<f64>::zeros(n, n);
        for i in 0..n {
            for j in 0..n {
                if i != j {
                    let e = (0..3)
                        .map(|k| (init[(i, k)] - init[(j, k)]).powi(2))
                        .sum::<f64>()
                        .sqrt();
                    b[(i, j)] = -d[(i, j)] / e;
                }
            }
            let row: f64 = (0..n).map(|j| b[(i, j)]).sum();
            b[(i, i)] = -row;
        }
        let want = &b * &init * faer::Scale(1.0 / n as f64);
        let one = |it: usize| {
            smacof(
                d.as_ref(),
                init.as_ref(),
                &SmacofOptions {
                    max_iterations: it,
                    tolerance: 0.0,
                },
            )
            .unwrap()
        };
        let r1 = one(1);
        assert_eq!(r1.iterations, 1);
        for i in 0..n {
            for k in 0..3 {
                assert!((r1.positions[(i, k)] - want[(i, k)]).abs() < 1e-12);
            }
        }
        let mut last = one(0).stress;
        for it in 1..8 {
            let r = one(it);
            assert!(
                r.stress <= last + 1e-12,
                "iteration {it}: {} > {last}",
                r.stress
            );
            assert!(r.stress > 0.0);
            last = r.stress;
        }
        assert!(smacof(d.as_ref(), init.subrows(0, 5), &SmacofOptions::default()).is_err());
    }

    #[test]
    fn canonical_form_of_a_folded_grid_is_the_flat_grid() {
        // Bending invariance: a grid folded by 90° is isometric to the flat grid.
        let flat = shapes::grid(25, 13, 2.0, 1.0);
        let mut folded = flat.clone();
        for p in folded.positions.iter_mut() {
            if p.x > 1.0 {
                *p = DVec3::new(1.0, p.y, p.x - 1.0);
            }
        }
        let opts = CanonicalOptions {
            landmarks: 60,
            ..Default::default()
        };
        let c = canonical_form(&folded, &opts).unwrap();
        assert_eq!(c.faces, folded.faces);
        let rms = procrustes_rms(&flat.positions, &c.positions);
        assert!(rms < 0.02, "rms {rms} (grid is 2 × 1)");
        // Principal axes: the long side lies along x.
        let ext = c.bounding_box().unwrap().extent();
        assert!(ext.x > 1.8 && ext.y > 0.9 && ext.z < 0.1, "{ext:?}");
        assert!(canonical_form(&Mesh::default(), &opts).is_err());
    }
}
