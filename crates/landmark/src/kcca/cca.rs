//! Kernel canonical correlation analysis and the radial-basis-function network that maps its
//! projections back to the output space: the regression of paper 001 §5 (Jang & Lee), one
//! [`KccaRegressor`] per data pair.
//!
//! Everything here is dense in the number of training bodies `n` (kernel matrices are
//! `n × n`; one symmetric eigendecomposition per side and one SVD of at most `n × n`), never
//! in the number of vertices: `n` = 240 trains in milliseconds, and the cost grows as `n³`
//! (extrapolated, not measured: about 80× at 1,000 bodies, 9,000× at 5,000). Every
//! dense decomposition runs sequentially (`Par::Seq`), so a model's bytes do not depend on the
//! thread count.

use bodymark_spectral::faer;
use faer::diag::Diag;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::{Mat, Par};
use serde::{Deserialize, Serialize};

/// Storage of the regressors' large tables as `f32` (half the model's size; the kernels and
/// weights need far fewer than 7 digits). Read back as `f64`.
mod as_f32 {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    /// A vector.
    pub fn serialize<S: Serializer>(v: &[f64], s: S) -> Result<S::Ok, S::Error> {
        v.iter()
            .map(|&x| x as f32)
            .collect::<Vec<f32>>()
            .serialize(s)
    }

    /// A vector.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
        Ok(Vec::<f32>::deserialize(d)?
            .into_iter()
            .map(f64::from)
            .collect())
    }

    /// Rows of vectors.
    pub mod rows {
        use serde::{Deserialize, Deserializer, Serialize, Serializer};

        /// Rows.
        pub fn serialize<S: Serializer>(v: &[Vec<f64>], s: S) -> Result<S::Ok, S::Error> {
            v.iter()
                .map(|r| r.iter().map(|&x| x as f32).collect::<Vec<f32>>())
                .collect::<Vec<_>>()
                .serialize(s)
        }

        /// Rows.
        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Vec<f64>>, D::Error> {
            Ok(Vec::<Vec<f32>>::deserialize(d)?
                .into_iter()
                .map(|r| r.into_iter().map(f64::from).collect())
                .collect())
        }
    }
}

use super::detect::dist2;

/// The largest Euclidean distance between two rows: paper 001 §7's Gaussian width ("the
/// maximum of the Euclidean distances of input variables among all the training data").
pub fn max_pairwise_distance(rows: &[Vec<f64>]) -> f64 {
    let mut m: f64 = 0.0;
    for i in 0..rows.len() {
        for j in i + 1..rows.len() {
            m = m.max(dist2(&rows[i], &rows[j]));
        }
    }
    m.sqrt()
}

/// Gaussian kernel `k(x, y) = exp(−|x − y|² / (2 w²))` (paper 001 §7).
pub fn gaussian(a: &[f64], b: &[f64], width: f64) -> f64 {
    (-dist2(a, b) / (2.0 * width * width)).exp()
}

/// The Gram matrix of `rows` under the Gaussian kernel of `width`.
pub fn gram(rows: &[Vec<f64>], width: f64) -> Mat<f64> {
    let n = rows.len();
    let mut k = Mat::<f64>::zeros(n, n);
    for i in 0..n {
        k[(i, i)] = 1.0;
        for j in i + 1..n {
            let v = gaussian(&rows[i], &rows[j], width);
            k[(i, j)] = v;
            k[(j, i)] = v;
        }
    }
    k
}

/// What centring a Gram matrix in feature space needs to centre a new kernel vector the same
/// way (Schölkopf, Smola & Müller 1998, Eq. (B.1)–(B.3)).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Centring {
    /// Column means of the uncentred training Gram matrix.
    pub col_means: Vec<f64>,
    /// Its overall mean.
    pub mean: f64,
}

impl Centring {
    /// Centre `k` in place (`K ← HKH`, `H = I − 11ᵀ/n`) and return the statistics.
    pub fn centre(k: &mut Mat<f64>) -> Centring {
        let n = k.nrows();
        let col_means: Vec<f64> = (0..n)
            .map(|j| (0..n).map(|i| k[(i, j)]).sum::<f64>() / n as f64)
            .collect();
        let mean = col_means.iter().sum::<f64>() / n.max(1) as f64;
        for i in 0..n {
            for j in 0..n {
                k[(i, j)] += mean - col_means[i] - col_means[j];
            }
        }
        Centring { col_means, mean }
    }

    /// Centre a new point's kernel vector against the training points.
    pub fn centre_vector(&self, kv: &mut [f64]) {
        let m = kv.iter().sum::<f64>() / kv.len().max(1) as f64;
        for (v, c) in kv.iter_mut().zip(&self.col_means) {
            *v += self.mean - m - c;
        }
    }
}

/// The result of [`kcca`]: `t` pairs of dual directions and their canonical correlations.
#[derive(Debug, Clone)]
pub struct Kcca {
    /// Dual directions of the first variable, `n × t` (`w_Q = φ(Q) α`, paper 001 Eq. (11)).
    pub alpha: Mat<f64>,
    /// Dual directions of the second variable, `n × t`.
    pub beta: Mat<f64>,
    /// Canonical correlations `ρ₁ ≥ … ≥ ρ_t`.
    pub correlations: Vec<f64>,
}

/// The eigenpairs of a symmetric PSD matrix above `1e-10 ×` its largest eigenvalue, largest
/// first: `(values, n × r vectors)`.
fn range_eigen(k: &Mat<f64>) -> Result<(Vec<f64>, Mat<f64>), String> {
    let (s, u) = bodymark_spectral::eigen::dense_sym_eigen(k.as_ref(), Par::Seq)
        .map_err(|e| format!("eigendecomposition of a kernel matrix failed: {e}"))?;
    let n = k.nrows();
    let smax = s.iter().copied().fold(0.0f64, f64::max);
    let mut keep: Vec<usize> = (0..n).filter(|&i| s[i] > 1e-10 * smax).collect();
    keep.sort_by(|&a, &b| s[b].total_cmp(&s[a]).then(a.cmp(&b)));
    let values = keep.iter().map(|&i| s[i]).collect();
    let vectors = Mat::from_fn(n, keep.len(), |r, c| u[(r, keep[c])]);
    Ok((values, vectors))
}

/// Thin SVD `M = U Σ Vᵀ`, singular values in decreasing order, computed sequentially.
#[allow(clippy::type_complexity)]
fn thin_svd(m: &Mat<f64>) -> Result<(Mat<f64>, Vec<f64>, Mat<f64>), String> {
    use faer::linalg::svd::{svd, svd_scratch, ComputeSvdVectors};
    let (r, c) = m.shape();
    let k = r.min(c);
    let mut s = Diag::<f64>::zeros(k);
    let mut u = Mat::<f64>::zeros(r, k);
    let mut v = Mat::<f64>::zeros(c, k);
    let mut buf = MemBuffer::new(svd_scratch::<f64>(
        r,
        c,
        ComputeSvdVectors::Thin,
        ComputeSvdVectors::Thin,
        Par::Seq,
        Default::default(),
    ));
    svd(
        m.as_ref(),
        s.as_mut(),
        Some(u.as_mut()),
        Some(v.as_mut()),
        Par::Seq,
        MemStack::new(&mut buf),
        Default::default(),
    )
    .map_err(|e| format!("SVD failed: {e:?}"))?;
    let sv = s.column_vector();
    Ok((u, (0..k).map(|i| sv[i]).collect(), v))
}

/// Solve `A X = B` for a symmetric positive definite `A` by Cholesky, sequentially.
fn spd_solve(mut a: Mat<f64>, mut b: Mat<f64>, what: &str) -> Result<Mat<f64>, String> {
    use faer::linalg::cholesky::llt::factor::{cholesky_in_place, cholesky_in_place_scratch};
    use faer::linalg::cholesky::llt::solve::{solve_in_place, solve_in_place_scratch};
    let n = a.nrows();
    let mut buf = MemBuffer::new(
        cholesky_in_place_scratch::<f64>(n, Par::Seq, Default::default())
            .or(solve_in_place_scratch::<f64>(n, b.ncols(), Par::Seq)),
    );
    cholesky_in_place(
        a.as_mut(),
        Default::default(),
        Par::Seq,
        MemStack::new(&mut buf),
        Default::default(),
    )
    .map_err(|_| format!("{what}: matrix not positive definite"))?;
    solve_in_place(a.as_ref(), b.as_mut(), Par::Seq, MemStack::new(&mut buf));
    Ok(b)
}

/// Regularised kernel CCA of two centred Gram matrices.
///
/// Implements Hardoon, Szedmak & Shawe-Taylor 2004, "Canonical correlation analysis: an
/// overview with application to learning methods", §3.2 (the regularised dual problem
/// `max αᵀKxKyβ / √((αᵀKx²α + κx αᵀKxα)(βᵀKy²β + κy βᵀKyβ))`, paper 001 Eq. (11) with
/// regularisation), solved exactly in each kernel's range: with `K = U S Uᵀ` and `α = U S^{-1/2} a`
/// the problem is linear CCA with covariances `S + κI` (diagonal) and cross-covariance
/// `S_x^{1/2} U_xᵀ U_y S_y^{1/2}`, i.e. one SVD of the whitened cross-covariance. `κ` is
/// `reg` times the mean eigenvalue of each Gram matrix (scale-free). At most
/// `max_directions` pairs with correlation above `1e-6` are kept.
///
/// # Errors
/// When an eigendecomposition or the SVD fails, or the matrices differ in size.
pub fn kcca(kx: &Mat<f64>, ky: &Mat<f64>, reg: f64, max_directions: usize) -> Result<Kcca, String> {
    let n = kx.nrows();
    if ky.nrows() != n || kx.ncols() != n || ky.ncols() != n {
        return Err("kcca: the two Gram matrices differ in size".into());
    }
    let (sx, ux) = range_eigen(kx)?;
    let (sy, uy) = range_eigen(ky)?;
    if sx.is_empty() || sy.is_empty() {
        return Ok(Kcca {
            alpha: Mat::zeros(n, 0),
            beta: Mat::zeros(n, 0),
            correlations: Vec::new(),
        });
    }
    let kap_x = reg * sx.iter().sum::<f64>() / n as f64;
    let kap_y = reg * sy.iter().sum::<f64>() / n as f64;
    let uxy = ux.transpose() * &uy;
    let wx: Vec<f64> = sx.iter().map(|s| s.sqrt() / (s + kap_x).sqrt()).collect();
    let wy: Vec<f64> = sy.iter().map(|s| s.sqrt() / (s + kap_y).sqrt()).collect();
    let m = Mat::from_fn(sx.len(), sy.len(), |i, j| wx[i] * uxy[(i, j)] * wy[j]);
    let (p, sv, q) = thin_svd(&m).map_err(|e| format!("kcca: {e}"))?;
    let r = sx.len().min(sy.len());
    let t = (0..r).filter(|&k| sv[k] > 1e-6).count().min(max_directions);
    // α = U S^{-1/2} (S + κ)^{-1/2} P, and the same for β.
    let alpha = Mat::from_fn(n, t, |row, k| {
        (0..sx.len())
            .map(|i| ux[(row, i)] * p[(i, k)] / (sx[i].sqrt() * (sx[i] + kap_x).sqrt()))
            .sum()
    });
    let beta = Mat::from_fn(n, t, |row, k| {
        (0..sy.len())
            .map(|j| uy[(row, j)] * q[(j, k)] / (sy[j].sqrt() * (sy[j] + kap_y).sqrt()))
            .sum()
    });
    Ok(Kcca {
        alpha,
        beta,
        correlations: (0..t).map(|k| sv[k]).collect(),
    })
}

/// Least squares `argmin_C |A C − B|² + ε|C|²` (ε tiny, for rank-deficient `A`).
fn least_squares(a: &Mat<f64>, b: &Mat<f64>) -> Result<Mat<f64>, String> {
    let mut ata = a.transpose() * a;
    let tr = (0..ata.nrows()).map(|i| ata[(i, i)]).sum::<f64>() / ata.nrows().max(1) as f64;
    for i in 0..ata.nrows() {
        ata[(i, i)] += 1e-9 * tr.max(1e-300);
    }
    let atb = a.transpose() * b;
    spd_solve(ata, atb, "least squares")
}

/// A Gaussian radial-basis-function network `y = ȳ + Σ_i w_i exp(−|x − c_i|²/(2σ²))` with
/// one centre per training point (paper 001 §5.2's `f_RBFN`; Broomhead & Lowe 1988). The
/// paper gives no width; `σ` is its kernels' rule, the largest distance between two centres
/// (Haykin's `d_max/√(2n)` was measured too: on a smooth 2-d → 3-d map with 120 samples it
/// left 10–45% of the variance unexplained against under 0.1% with `d_max`). The weights
/// interpolate the training outputs with a ridge `reg` (relative to the kernel's unit
/// diagonal).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Rbfn {
    /// Centres, one per row (stored as `f32`).
    #[serde(with = "as_f32::rows")]
    pub centres: Vec<Vec<f64>>,
    /// Width σ.
    pub width: f64,
    /// Output mean ȳ.
    pub mean: Vec<f64>,
    /// Weights, `n × dim(y)` row-major (stored as `f32`).
    #[serde(with = "as_f32")]
    pub weights: Vec<f64>,
}

impl Rbfn {
    /// Fit on inputs `x` and outputs `y` (one row per training point).
    ///
    /// # Errors
    /// When the interpolation system cannot be solved.
    pub fn fit(x: &[Vec<f64>], y: &[Vec<f64>], reg: f64) -> Result<Rbfn, String> {
        let n = x.len();
        let dy = y.first().map_or(0, Vec::len);
        let width = max_pairwise_distance(x).max(1e-12);
        let mean: Vec<f64> = (0..dy)
            .map(|d| y.iter().map(|r| r[d]).sum::<f64>() / n.max(1) as f64)
            .collect();
        let mut phi = gram(x, width);
        for i in 0..n {
            phi[(i, i)] += reg.max(1e-10);
        }
        let rhs = Mat::from_fn(n, dy, |i, d| y[i][d] - mean[d]);
        let w = spd_solve(phi, rhs, "RBF network interpolation")?;
        Ok(Rbfn {
            centres: x.to_vec(),
            width,
            mean,
            weights: (0..n)
                .flat_map(|i| (0..dy).map(move |d| (i, d)))
                .map(|(i, d)| w[(i, d)])
                .collect(),
        })
    }

    /// The network's output at `x`.
    pub fn eval(&self, x: &[f64]) -> Vec<f64> {
        let dy = self.mean.len();
        let mut y = self.mean.clone();
        for (i, c) in self.centres.iter().enumerate() {
            let k = gaussian(x, c, self.width);
            if k < 1e-300 {
                continue;
            }
            for (yd, w) in y.iter_mut().zip(&self.weights[i * dy..(i + 1) * dy]) {
                *yd += k * w;
            }
        }
        y
    }
}

/// KCCA regression of one data pair `(Q, R)` (paper 001 §5.1–5.2, Algorithm 1): Gaussian
/// kernels on both sides with the maximum-distance width, regularised KCCA ([`kcca`]), the
/// linear map `C` from the projections of `K_Q` to those of `K_R` (Eq. (12): with the KCCA
/// normalisation the projections are near-orthonormal and `C = proj(K_Q)ᵀ proj(K_R)` is their
/// least-squares map, which is what is solved here), and an [`Rbfn`] from the projection of
/// `K_R` back to `R`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KccaRegressor {
    /// The training inputs (rows of `Q`; stored as `f32`).
    #[serde(with = "as_f32::rows")]
    pub inputs: Vec<Vec<f64>>,
    /// Gaussian width of the input kernel.
    pub width: f64,
    /// Centring of the input Gram matrix.
    pub centring: Centring,
    /// Dual input directions `A`, `n × t` row-major (stored as `f32`).
    #[serde(with = "as_f32")]
    pub alpha: Vec<f64>,
    /// Number of directions `t`.
    pub directions: usize,
    /// `C`, `t × t` row-major.
    pub map: Vec<f64>,
    /// The canonical correlations.
    pub correlations: Vec<f64>,
    /// Back from `proj(K_R)` to `R`.
    pub rbfn: Rbfn,
}

/// Settings of a [`KccaRegressor`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KccaSettings {
    /// KCCA regularisation, relative to the mean kernel eigenvalue.
    pub reg: f64,
    /// Most canonical directions kept.
    pub directions: usize,
    /// Ridge of the RBF network.
    pub rbf_reg: f64,
}

impl KccaRegressor {
    /// Fit on paired rows `q[i] ↔ r[i]`.
    ///
    /// # Errors
    /// When there are fewer than 3 pairs, the rows differ in length, or a solve fails.
    pub fn fit(q: &[Vec<f64>], r: &[Vec<f64>], s: &KccaSettings) -> Result<KccaRegressor, String> {
        let n = q.len();
        if r.len() != n {
            return Err(format!(
                "kcca regression: {n} inputs but {} outputs",
                r.len()
            ));
        }
        if n < 3 {
            return Err(format!("kcca regression needs at least 3 pairs, got {n}"));
        }
        let dq = q[0].len();
        let dr = r[0].len();
        if q.iter().any(|x| x.len() != dq) || r.iter().any(|x| x.len() != dr) {
            return Err("kcca regression: rows of different lengths".into());
        }
        let width = max_pairwise_distance(q).max(1e-12);
        let width_r = max_pairwise_distance(r).max(1e-12);
        let mut kq = gram(q, width);
        let mut kr = gram(r, width_r);
        let centring = Centring::centre(&mut kq);
        Centring::centre(&mut kr);
        let k = kcca(&kq, &kr, s.reg, s.directions)?;
        let t = k.correlations.len();
        let pq = &kq * &k.alpha;
        let pr = &kr * &k.beta;
        let c = if t > 0 {
            least_squares(&pq, &pr)?
        } else {
            Mat::zeros(0, 0)
        };
        let pr_rows: Vec<Vec<f64>> = (0..n)
            .map(|i| (0..t).map(|j| pr[(i, j)]).collect())
            .collect();
        let rbfn = Rbfn::fit(&pr_rows, r, s.rbf_reg)?;
        Ok(KccaRegressor {
            inputs: q.to_vec(),
            width,
            centring,
            alpha: (0..n)
                .flat_map(|i| (0..t).map(move |j| (i, j)))
                .map(|(i, j)| k.alpha[(i, j)])
                .collect(),
            directions: t,
            map: (0..t)
                .flat_map(|i| (0..t).map(move |j| (i, j)))
                .map(|(i, j)| c[(i, j)])
                .collect(),
            correlations: k.correlations,
            rbfn,
        })
    }

    /// Check the sizes of a decoded regressor against its input and output lengths.
    ///
    /// # Errors
    /// A message naming the first part that does not fit.
    pub fn check(&self, din: usize, dout: usize) -> Result<(), String> {
        let n = self.inputs.len();
        let t = self.directions;
        if n < 3 || self.inputs.iter().any(|r| r.len() != din) {
            return Err(format!("inputs are not {n} ≥ 3 rows of {din}"));
        }
        if self.alpha.len() != n * t
            || self.map.len() != t * t
            || self.centring.col_means.len() != n
        {
            return Err("directions of the wrong size".into());
        }
        let r = &self.rbfn;
        if r.mean.len() != dout
            || r.centres.iter().any(|c| c.len() != t)
            || r.weights.len() != r.centres.len() * dout
        {
            return Err("RBF network of the wrong size".into());
        }
        if !(self.width > 0.0 && r.width > 0.0) {
            return Err("non-positive kernel width".into());
        }
        Ok(())
    }

    /// The projection of a new input onto the input directions, `proj(K_Q^new)`.
    pub fn project(&self, x: &[f64]) -> Vec<f64> {
        let mut kv: Vec<f64> = self
            .inputs
            .iter()
            .map(|q| gaussian(x, q, self.width))
            .collect();
        self.centring.centre_vector(&mut kv);
        let t = self.directions;
        let mut p = vec![0.0; t];
        for (i, k) in kv.iter().enumerate() {
            for (pj, a) in p.iter_mut().zip(&self.alpha[i * t..(i + 1) * t]) {
                *pj += k * a;
            }
        }
        p
    }

    /// Predict the output for a new input (Algorithm 1, lines 3–5).
    pub fn predict(&self, x: &[f64]) -> Vec<f64> {
        let pq = self.project(x);
        let t = self.directions;
        let pr: Vec<f64> = (0..t)
            .map(|j| (0..t).map(|i| pq[i] * self.map[i * t + j]).sum())
            .collect();
        self.rbfn.eval(&pr)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Side;
    use rand::{Rng, SeedableRng};

    fn rows(n: usize, d: usize, seed: u64) -> Vec<Vec<f64>> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|_| (0..d).map(|_| rng.random_range(-1.0..1.0)).collect())
            .collect()
    }

    /// The canonical correlations of the regularised dual problem by a dense generalised
    /// symmetric eigensolver: `[0 KxKy; KyKx 0] v = ρ [Kx²+κxKx 0; 0 Ky²+κyKy] v` solved by
    /// Cholesky of the right-hand side (Hardoon et al. 2004, Eq. (3.2)).
    fn dense_reference(kx: &Mat<f64>, ky: &Mat<f64>, kap_x: f64, kap_y: f64) -> Vec<f64> {
        let n = kx.nrows();
        let kxky = kx * ky;
        let bx = kx * kx + kx * kap_x;
        let by = ky * ky + ky * kap_y;
        let mut a = Mat::<f64>::zeros(2 * n, 2 * n);
        let mut b = Mat::<f64>::zeros(2 * n, 2 * n);
        for i in 0..n {
            for j in 0..n {
                a[(i, n + j)] = kxky[(i, j)];
                a[(n + j, i)] = kxky[(i, j)];
                b[(i, j)] = bx[(i, j)];
                b[(n + i, n + j)] = by[(i, j)];
            }
        }
        // B^{-1/2} A B^{-1/2} has the eigenvalues of B⁻¹A (B is positive definite here).
        let eb = b.self_adjoint_eigen(Side::Lower).unwrap();
        let d = eb.S().column_vector();
        let v = eb.U();
        let bmh = Mat::from_fn(2 * n, 2 * n, |i, j| {
            (0..2 * n)
                .map(|k| v[(i, k)] * v[(j, k)] / d[k].sqrt())
                .sum::<f64>()
        });
        let c = &bmh * &a * &bmh;
        let eig = c.self_adjoint_eigen(Side::Lower).unwrap();
        let s = eig.S().column_vector();
        let mut v: Vec<f64> = (0..2 * n).map(|i| s[i]).filter(|x| *x > 1e-6).collect();
        v.sort_by(|a, b| b.total_cmp(a));
        v
    }

    #[test]
    fn kcca_correlations_match_a_dense_generalised_eigensolver() {
        let x = rows(14, 3, 1);
        let y: Vec<Vec<f64>> = x
            .iter()
            .zip(rows(14, 2, 2))
            .map(|(a, e)| vec![(a[0] * 2.0).sin() + 0.3 * e[0], a[1] * a[2] + 0.3 * e[1]])
            .collect();
        // Uncentred Gaussian Gram matrices of distinct points are positive definite, so the
        // reference's right-hand side can be inverted as it is.
        let kx = gram(&x, 0.8);
        let ky = gram(&y, 0.7);
        let reg = 0.05;
        let k = kcca(&kx, &ky, reg, 100).unwrap();
        let mean_eig =
            |k: &Mat<f64>| (0..k.nrows()).map(|i| k[(i, i)]).sum::<f64>() / k.nrows() as f64;
        let reference = dense_reference(&kx, &ky, reg * mean_eig(&kx), reg * mean_eig(&ky));
        assert_eq!(k.correlations.len(), reference.len(), "{reference:?}");
        for (a, b) in k.correlations.iter().zip(&reference) {
            assert!(
                (a - b).abs() < 1e-6,
                "{:?} vs {:?}",
                k.correlations,
                reference
            );
        }
        // The directions satisfy the normalisation αᵀ(Kx² + κKx)α = 1.
        let a0 = Mat::from_fn(14, 1, |i, _| k.alpha[(i, 0)]);
        let kap = reg * mean_eig(&kx);
        let v = a0.transpose() * (&kx * &kx + &kx * kap) * &a0;
        assert!((v[(0, 0)] - 1.0).abs() < 1e-8, "{}", v[(0, 0)]);
    }

    #[test]
    fn regressor_learns_a_smooth_map_and_generalises() {
        let x = rows(120, 2, 3);
        let f = |a: &[f64]| vec![a[0] + 0.5 * a[1], (a[0] - a[1]) * 0.5, a[0] * a[1]];
        let y: Vec<Vec<f64>> = x.iter().map(|a| f(a)).collect();
        let s = KccaSettings {
            reg: 1e-3,
            directions: 16,
            rbf_reg: 1e-6,
        };
        let m = KccaRegressor::fit(&x, &y, &s).unwrap();
        assert!(m.correlations[0] > 0.95, "{:?}", m.correlations);
        let test = rows(40, 2, 4);
        let mut err = 0.0;
        let mut base = 0.0;
        for a in &test {
            let p = m.predict(a);
            let t = f(a);
            err += dist2(&p, &t);
            base += dist2(&m.rbfn.mean, &t);
        }
        // Far better than predicting the mean (the map is learned, not memorised).
        assert!(err < 0.01 * base, "error {err} vs mean-only {base}");
    }

    #[test]
    fn centring_a_training_row_reproduces_the_centred_gram_matrix() {
        let x = rows(9, 3, 5);
        let k0 = gram(&x, 0.9);
        let mut k = k0.clone();
        let c = Centring::centre(&mut k);
        let mut kv: Vec<f64> = (0..9).map(|j| k0[(4, j)]).collect();
        c.centre_vector(&mut kv);
        for j in 0..9 {
            assert!((kv[j] - k[(4, j)]).abs() < 1e-12);
        }
    }
}
