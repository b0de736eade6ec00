//! The smallest eigenpairs of the generalized problem `Lφ = λMφ` (`L` sparse symmetric
//! positive semi-definite, `M` diagonal positive): shift-invert block Lanczos with thick
//! restarts and BLAS-3 full re-orthogonalisation, on faer's sparse Cholesky.

use crate::cholesky::SparseCholesky;
use crate::sparse::{matmul_dense, SparseMatrix};
use crate::{Error, Result};
use faer::diag::Diag;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{self_adjoint_evd, self_adjoint_evd_scratch, ComputeEigenvectors};
use faer::linalg::matmul::matmul;
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::{Accum, Mat, MatRef, Par};

/// Options of [`eigs_smallest`]. `Default` gives the settings described per field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EigenOptions {
    /// Shift `σ < 0` of the shift-invert operator `(L - σM)⁻¹M`. Default `None`:
    /// `σ = -0.01 · 4π / area`, which is `-0.01` on the unit sphere and scales with the mesh.
    pub shift: Option<f64>,
    /// Block size of the Lanczos process. Default `None`: `k/12` clamped to 6–16.
    pub block_size: Option<usize>,
    /// Largest basis before a thick restart. Default `None`: about `2k + 2·block`.
    pub max_basis: Option<usize>,
    /// Convergence tolerance on the Ritz residual of the shift-inverted operator,
    /// `‖Cx - θx‖ ≤ tol·θ`. Default `1e-10` (eigenvalues then agree with a dense solver to
    /// about machine precision).
    pub tolerance: f64,
    /// Largest allowed relative residual of the returned pairs,
    /// `‖Lφ - λMφ‖_{M⁻¹} / (λ + |σ|)`, checked explicitly at the end. Default `1e-6`.
    pub residual_tolerance: f64,
    /// Thick restarts allowed before [`Error::NotConverged`]. Default `40`.
    pub max_restarts: usize,
    /// Seed of the deterministic start block. Default `0x5EED`.
    pub seed: u64,
    /// Parallelism of the dense BLAS-3 work (re-orthogonalisation, Rayleigh–Ritz). Sparse
    /// solves are always sequential. Default `Par::Seq`.
    pub par: Par,
    /// Problems with at most this many vertices (or `k ≥ n/3`) are solved densely.
    /// Default `400`.
    pub dense_threshold: usize,
}

impl Default for EigenOptions {
    fn default() -> Self {
        EigenOptions {
            shift: None,
            block_size: None,
            max_basis: None,
            tolerance: 1e-10,
            residual_tolerance: 1e-6,
            max_restarts: 40,
            seed: 0x5EED,
            par: Par::Seq,
            dense_threshold: 400,
        }
    }
}

impl EigenOptions {
    /// Looser settings for spectral descriptors (HKS, SI-HKS, WKS need eigenpairs to about
    /// `1e-6`, not to machine precision): Ritz tolerance `1e-7` and residual check `1e-5`,
    /// which saves about one thick restart at k = 100. Everything else as [`Default`].
    pub fn for_descriptors() -> Self {
        Self::with_tolerance(DESCRIPTOR_TOLERANCE)
    }

    /// Ritz tolerance `tolerance`, with the explicit residual check loosened to
    /// `max(default, 100·tolerance)` so that it can pass; everything else as [`Default`].
    pub fn with_tolerance(tolerance: f64) -> Self {
        let d = Self::default();
        EigenOptions {
            tolerance,
            residual_tolerance: d.residual_tolerance.max(100.0 * tolerance),
            ..d
        }
    }
}

/// The Ritz tolerance of [`EigenOptions::for_descriptors`].
pub const DESCRIPTOR_TOLERANCE: f64 = 1e-7;

/// Eigenpairs of `Lφ = λMφ`.
#[derive(Debug, Clone, PartialEq)]
pub struct EigenPairs {
    /// `k` eigenvalues, ascending, `≥ 0` (in inverse squared length units).
    pub values: Vec<f64>,
    /// `#V × k` eigenvectors, column `i` for `values[i]`, `M`-orthonormal (`ΦᵀMΦ = I`), each
    /// signed so that its largest-magnitude entry is positive.
    pub vectors: Mat<f64>,
    /// Relative residual `‖Lφ - λMφ‖_{M⁻¹} / (λ + |σ|)` of each pair.
    pub residuals: Vec<f64>,
    /// Work done.
    pub stats: EigenStats,
}

/// What [`eigs_smallest`] did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EigenStats {
    /// Applications of the operator (sparse solves, counted per vector).
    pub operator_applications: usize,
    /// Thick restarts.
    pub restarts: usize,
    /// Block size used.
    pub block_size: usize,
    /// Largest basis size.
    pub max_basis: usize,
    /// The shift σ used.
    pub shift: f64,
    /// `true` when the dense path was taken.
    pub dense: bool,
    /// Blocks that needed a second global Gram–Schmidt pass.
    pub second_passes: usize,
    /// Seconds in sparse factorisation and solves.
    pub seconds_solve: f64,
    /// Seconds in re-orthogonalisation and block QR.
    pub seconds_orthogonalize: f64,
    /// Seconds in Rayleigh–Ritz steps and restarts.
    pub seconds_rayleigh_ritz: f64,
}

/// A borrowed view of eigenpairs (possibly the first `k` of a larger set): what the spectral
/// descriptors take.
#[derive(Debug, Clone, Copy)]
pub struct Spectrum<'a> {
    /// Eigenvalues, ascending.
    pub values: &'a [f64],
    /// `#V × k` `M`-orthonormal eigenvectors, column `i` for `values[i]`.
    pub vectors: MatRef<'a, f64>,
}

impl<'a> Spectrum<'a> {
    /// A view of explicit eigenvalues and eigenvectors.
    ///
    /// # Panics
    /// If `vectors.ncols() != values.len()`.
    pub fn new(values: &'a [f64], vectors: MatRef<'a, f64>) -> Self {
        assert_eq!(
            vectors.ncols(),
            values.len(),
            "one eigenvector column per eigenvalue"
        );
        Spectrum { values, vectors }
    }

    /// Number of pairs.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// `true` without pairs.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.vectors.nrows()
    }

    /// The first `k` pairs (all when `k ≥ len`).
    pub fn first(&self, k: usize) -> Spectrum<'a> {
        let k = k.min(self.len());
        Spectrum {
            values: &self.values[..k],
            vectors: self.vectors.subcols(0, k),
        }
    }
}

impl EigenPairs {
    /// A borrowed view of all pairs.
    pub fn spectrum(&self) -> Spectrum<'_> {
        Spectrum {
            values: &self.values,
            vectors: self.vectors.as_ref(),
        }
    }

    /// Number of pairs.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// `true` when there are no pairs.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// The first `k` pairs (all of them when `k ≥ len`).
    pub fn truncated(&self, k: usize) -> EigenPairs {
        let k = k.min(self.len());
        EigenPairs {
            values: self.values[..k].to_vec(),
            vectors: self.vectors.as_ref().subcols(0, k).to_owned(),
            residuals: self.residuals[..k].to_vec(),
            stats: self.stats,
        }
    }
}

/// The `k` smallest eigenpairs of `Lφ = λMφ`.
///
/// Implements shift-invert block Lanczos (Grimes, Lewis & Simon 1994, "A shifted block Lanczos
/// algorithm for solving sparse symmetric generalized eigenproblems", §2–3) on the symmetric
/// operator $C = S(L - \sigma M)^{-1}S$, $S = M^{1/2}$, whose eigenvalues are
/// $\theta = 1/(\lambda - \sigma)$: full re-orthogonalisation by block classical Gram–Schmidt
/// with matrix–matrix products and a second pass only for blocks whose norms dropped below
/// 1/√2 (Daniel, Gragg, Kaufman & Stewart 1976), thick restarts keeping the best Ritz vectors (Wu & Simon
/// 2000, "Thick-restart Lanczos method for large symmetric eigenvalue problems") with locking of
/// converged Ritz vectors, convergence checks scheduled by the observed convergence rate, random
/// replacement of rank-deficient block columns, and a final explicit residual check.
/// Deviations from the papers: the Rayleigh–Ritz step uses the full projected matrix from the
/// Gram–Schmidt coefficients rather than the block tridiagonal recurrence.
///
/// # Arguments
/// * `l` – `#V × #V` symmetric positive semi-definite stiffness matrix (both triangles stored),
///   e.g. [`crate::laplacian::cotan_laplacian`].
/// * `mass` – `#V` positive lumped masses, e.g. [`crate::mass::lumped_mass`].
/// * `k` – number of pairs, `≤ #V`.
///
/// # Returns
/// [`EigenPairs`] with ascending eigenvalues and `M`-orthonormal eigenvectors.
///
/// # Errors
/// [`Error::DimensionMismatch`], [`Error::ZeroMass`] (naming the vertex),
/// [`Error::TooManyEigenpairs`], [`Error::Factorization`], [`Error::InvalidArgument`] for a
/// non-negative shift, [`Error::NotConverged`].
///
/// # Example
/// ```
/// use bodymark_spectral::{eigen, laplacian, mass};
/// let mesh = bodymark_mesh::shapes::icosphere(1.0, 3);
/// let (l, m) = (laplacian::cotan_laplacian(&mesh), mass::lumped_mass(&mesh));
/// let pairs = eigen::eigs_smallest(&l, &m, 4, &Default::default()).unwrap();
/// assert!(pairs.values[0].abs() < 1e-8);
/// assert!((pairs.values[1] - 2.0).abs() < 0.02); // l(l+1) = 2 on the unit sphere
/// ```
pub fn eigs_smallest(
    l: &SparseMatrix,
    mass: &[f64],
    k: usize,
    options: &EigenOptions,
) -> Result<EigenPairs> {
    let n = l.nrows();
    if mass.len() != n || l.ncols() != n {
        return Err(Error::DimensionMismatch {
            what: "mass",
            got: mass.len(),
            expected: n,
        });
    }
    if let Some(v) = mass.iter().position(|&m| !(m > 0.0) || !m.is_finite()) {
        return Err(Error::ZeroMass { vertex: v });
    }
    if k > n {
        return Err(Error::TooManyEigenpairs {
            requested: k,
            vertices: n,
        });
    }
    let area: f64 = mass.iter().sum();
    let shift = options
        .shift
        .unwrap_or(-0.01 * 4.0 * std::f64::consts::PI / area);
    if !(shift < 0.0) || !shift.is_finite() {
        return Err(Error::invalid(
            "shift",
            format!("must be negative (below the spectrum of the PSD Laplacian), got {shift}"),
        ));
    }
    if k == 0 {
        return Ok(EigenPairs {
            values: vec![],
            vectors: Mat::zeros(n, 0),
            residuals: vec![],
            stats: EigenStats {
                shift,
                ..Default::default()
            },
        });
    }
    let s: Vec<f64> = mass.iter().map(|m| m.sqrt()).collect();
    let (values, vectors, mut stats) = if n <= options.dense_threshold || 3 * k >= n {
        let (v, x) = dense_smallest(l, &s, k, options.par)?;
        (
            v,
            x,
            EigenStats {
                dense: true,
                shift,
                ..Default::default()
            },
        )
    } else {
        let t = std::time::Instant::now();
        let mut a = l.clone();
        crate::sparse::add_diagonal_in_place(&mut a, mass, -shift);
        let chol = SparseCholesky::new(&a, "shift-invert operator L - σM")?;
        let factor_time = t.elapsed().as_secs_f64();
        let (v, x, mut st) = block_lanczos(&chol, &s, k, shift, options)?;
        st.seconds_solve += factor_time;
        (v, x, st)
    };
    stats.shift = shift;
    finish(l, mass, shift, values, vectors, stats, options)
}

/// Rayleigh quotients, residuals, signs and ordering of the final pairs (`x` are the
/// `S`-scaled vectors, orthonormal in the Euclidean sense).
fn finish(
    l: &SparseMatrix,
    mass: &[f64],
    shift: f64,
    _values: Vec<f64>,
    x: Mat<f64>,
    stats: EigenStats,
    options: &EigenOptions,
) -> Result<EigenPairs> {
    let n = mass.len();
    let k = x.ncols();
    let mut phi = x;
    let sqrt_m: Vec<f64> = mass.iter().map(|m| m.sqrt()).collect();
    for c in 0..k {
        let col = phi
            .col_mut(c)
            .try_as_col_major_mut()
            .unwrap()
            .as_slice_mut();
        for i in 0..n {
            col[i] /= sqrt_m[i];
        }
    }
    // Rayleigh quotients and residuals, `Lφ` four columns at a time.
    let inv_m: Vec<f64> = mass.iter().map(|m| 1.0 / m).collect();
    let mut values = vec![0.0; k];
    let mut residuals = vec![0.0; k];
    let mut lphi = Mat::<f64>::zeros(n, 4.min(k));
    let mut c0 = 0;
    while c0 < k {
        let w = 4.min(k - c0);
        matmul_dense(
            l,
            phi.as_ref().subcols(c0, w),
            lphi.as_mut().subcols_mut(0, w),
        );
        for t in 0..w {
            let c = c0 + t;
            let p = phi.col(c).try_as_col_major().unwrap().as_slice();
            let lp = lphi.col(t).try_as_col_major().unwrap().as_slice();
            let norm2 = sum4(n, |i| mass[i] * p[i] * p[i]);
            let lam = (sum4(n, |i| p[i] * lp[i]) / norm2).max(0.0);
            let res2 = sum4(n, |i| {
                let r = lp[i] - lam * mass[i] * p[i];
                r * r * inv_m[i]
            });
            values[c] = lam;
            residuals[c] = res2.sqrt() / norm2.sqrt() / (lam + shift.abs());
        }
        c0 += w;
    }
    // Ascending order, stable.
    let mut order: Vec<usize> = (0..k).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]).then(a.cmp(&b)));
    let signs: Vec<f64> = order
        .iter()
        .map(|&src| {
            let col = phi.col(src).try_as_col_major().unwrap().as_slice();
            // The first entry of largest magnitude: the maximum in four lanes, then its
            // first occurrence.
            let mut lanes = [0.0f64; 4];
            let mut chunks = col.chunks_exact(4);
            for ch in &mut chunks {
                for t in 0..4 {
                    lanes[t] = lanes[t].max(ch[t].abs());
                }
            }
            let big = chunks.remainder().iter().fold(
                lanes[0].max(lanes[1]).max(lanes[2].max(lanes[3])),
                |a, v| a.max(v.abs()),
            );
            let imax = col.iter().position(|v| v.abs() == big).unwrap_or(0);
            if col[imax] < 0.0 {
                -1.0
            } else {
                1.0
            }
        })
        .collect();
    let mut vectors = Mat::<f64>::with_capacity(n, k);
    vectors.resize_with(n, k, |i, c| signs[c] * phi[(i, order[c])]);
    let values: Vec<f64> = order.iter().map(|&i| values[i]).collect();
    let residuals: Vec<f64> = order.iter().map(|&i| residuals[i]).collect();
    let worst = residuals.iter().cloned().fold(0.0, f64::max);
    if !(worst <= options.residual_tolerance) {
        let converged = residuals
            .iter()
            .filter(|&&r| r <= options.residual_tolerance)
            .count();
        return Err(Error::NotConverged {
            converged,
            requested: k,
            restarts: stats.restarts,
            worst_residual: worst,
        });
    }
    Ok(EigenPairs {
        values,
        vectors,
        residuals,
        stats,
    })
}

/// `Σ_{i<n} f(i)` in four interleaved partial sums (vectorisable; a plain iterator sum is a
/// serial dependency chain).
#[inline(always)]
fn sum4(n: usize, f: impl Fn(usize) -> f64) -> f64 {
    let mut acc = [0.0f64; 4];
    let nv = n / 4 * 4;
    let mut i = 0;
    while i < nv {
        for (t, a) in acc.iter_mut().enumerate() {
            *a += f(i + t);
        }
        i += 4;
    }
    for (t, j) in (nv..n).enumerate() {
        acc[t] += f(j);
    }
    (acc[0] + acc[2]) + (acc[1] + acc[3])
}

/// Dense reference solver: eigen-decomposition of `S⁻¹LS⁻¹`. Returns the smallest `k`
/// eigenvalues and the `S`-scaled (Euclidean-orthonormal) eigenvectors.
fn dense_smallest(l: &SparseMatrix, s: &[f64], k: usize, par: Par) -> Result<(Vec<f64>, Mat<f64>)> {
    let n = s.len();
    let d = l.to_dense();
    let a = Mat::from_fn(n, n, |i, j| 0.5 * (d[(i, j)] + d[(j, i)]) / (s[i] * s[j]));
    let (vals, vecs) = dense_sym_eigen(a.as_ref(), par)?;
    Ok((vals[..k].to_vec(), vecs.as_ref().subcols(0, k).to_owned()))
}

/// The smallest `k` eigenpairs of `Lφ = λMφ` by a dense solver (for small problems and as an
/// independent reference in tests): eigen-decomposition of `M^{-1/2} L M^{-1/2}`.
///
/// # Errors
/// As [`eigs_smallest`] for bad input; [`Error::NotConverged`] if the dense solver fails.
pub fn eigs_dense(l: &SparseMatrix, mass: &[f64], k: usize) -> Result<EigenPairs> {
    let opts = EigenOptions {
        dense_threshold: usize::MAX,
        ..Default::default()
    };
    eigs_smallest(l, mass, k, &opts)
}

/// Eigen-decomposition of a dense symmetric matrix: ascending values and column eigenvectors,
/// with the given parallelism (`Par::Seq` gives the same bits whatever the thread count).
///
/// # Errors
/// [`Error::NotConverged`] when faer's dense eigensolver fails.
pub fn dense_sym_eigen(a: MatRef<'_, f64>, par: Par) -> Result<(Vec<f64>, Mat<f64>)> {
    let n = a.nrows();
    let mut s = Diag::<f64>::zeros(n);
    let mut u = Mat::<f64>::zeros(n, n);
    let mut buf = MemBuffer::new(self_adjoint_evd_scratch::<f64>(
        n,
        ComputeEigenvectors::Yes,
        par,
        Default::default(),
    ));
    self_adjoint_evd(
        a,
        s.as_mut(),
        Some(u.as_mut()),
        par,
        MemStack::new(&mut buf),
        Default::default(),
    )
    .map_err(|e| {
        log::warn!("dense symmetric eigensolver failed on a {n}×{n} matrix: {e:?}");
        Error::NotConverged {
            converged: 0,
            requested: n,
            restarts: 0,
            worst_residual: f64::NAN,
        }
    })?;
    let vals: Vec<f64> = (0..n).map(|i| s[i]).collect();
    Ok((vals, u))
}

/// Deterministic uniform numbers in `[-0.5, 0.5)` (SplitMix64).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}

/// `c = basisᵀ w`: the register-tiled [`crate::skinny::at_b`] when single-threaded (faster than
/// faer's matmul for narrow `w`), faer's parallel matmul otherwise.
fn gram(c: faer::MatMut<'_, f64>, basis: MatRef<'_, f64>, w: MatRef<'_, f64>, par: Par) {
    if matches!(par, Par::Seq) {
        crate::skinny::at_b(basis, w, c);
    } else {
        matmul(c, Accum::Replace, basis.transpose(), w, 1.0, par);
    }
}

/// `w -= basis · c`: the register-tiled [`crate::skinny::sub_a_b`] when single-threaded (about
/// twice faer's matmul rate for 8-column blocks), faer's parallel matmul otherwise.
fn sub_product(w: faer::MatMut<'_, f64>, basis: MatRef<'_, f64>, c: MatRef<'_, f64>, par: Par) {
    if matches!(par, Par::Seq) {
        crate::skinny::sub_a_b(w, basis, c);
    } else {
        matmul(w, Accum::Add, basis, c, -1.0, par);
    }
}

/// Returns the eigenvalues λ (from the Ritz values), the `S`-scaled eigenvectors and stats.
fn block_lanczos(
    chol: &SparseCholesky,
    s: &[f64],
    k: usize,
    shift: f64,
    options: &EigenOptions,
) -> Result<(Vec<f64>, Mat<f64>, EigenStats)> {
    let n = s.len();
    let par = options.par;
    let b = options
        .block_size
        .unwrap_or_else(|| (k / 12).clamp(6, 16))
        .clamp(1, n / 2);
    let mut m = options.max_basis.unwrap_or(2 * k + 2 * b);
    m = m.max(k + 2 * b).min(n - b);
    m = m.div_ceil(b) * b; // whole blocks
    let m = m.min(n / b * b - b).max(b);
    if m < k + b {
        // Too small for Lanczos; callers route such problems to the dense path.
        return Err(Error::invalid(
            "max_basis",
            format!("basis of {m} cannot hold {k} pairs with block {b}"),
        ));
    }
    // Room for the unprocessed block, the next one, and an extension of the last cycle.
    let cap = m + (2 + EXTEND_BLOCKS) * b;
    let mut q = Mat::<f64>::zeros(n, cap);
    let mut h = Mat::<f64>::zeros(cap, cap);
    let mut rng = Rng(options.seed);
    let mut stats = EigenStats {
        block_size: b,
        max_basis: m,
        shift,
        ..Default::default()
    };

    // The whole iteration runs in the factor's permuted row order (the operator P C Pᵀ has
    // the same spectrum; its eigenvectors are permuted back at the end), so that the solves
    // read and write their blocks sequentially.
    let fwd = chol.permutation();
    let sp: Vec<f64> = fwd.iter().map(|&i| s[i as usize]).collect();
    // Start block.
    {
        let v0 = Mat::<f64>::from_fn(n, b, |_, _| rng.next());
        let v0 = Mat::<f64>::from_fn(n, b, |k, c| v0[(fwd[k] as usize, c)]);
        let qr = v0.qr();
        q.as_mut().subcols_mut(0, b).copy_from(qr.compute_thin_Q());
    }
    let mut p = 0usize; // processed columns
    let mut lo = 0usize; // first column coupled to the unprocessed block
    let mut w = Mat::<f64>::zeros(n, b);
    let mut coef = Mat::<f64>::zeros(cap, b);
    let mut coef2 = Mat::<f64>::zeros(cap, b);
    // Next basis size at which Rayleigh–Ritz checks convergence (m, or earlier when the
    // observed convergence rate predicts that fewer blocks suffice), and the previous check.
    let mut check_at = m;
    let mut last_check: Option<(usize, f64)> = None;
    // Locked (converged) Ritz vectors: the first `nl` basis columns, with their θ.
    let mut nl = 0usize;
    let mut locked_theta: Vec<f64> = Vec::new();
    loop {
        // Expand: process blocks until the basis holds `check_at` processed columns.
        while p < check_at {
            let kcur = p + b; // columns in the basis, the last block unprocessed
                              // W = S A⁻¹ S Q_last.
            let clock = std::time::Instant::now();
            chol.solve_scaled_permuted(q.as_ref().subcols(p, b), w.as_mut(), &sp);
            stats.operator_applications += b;
            stats.seconds_solve += clock.elapsed().as_secs_f64();
            let clock = std::time::Instant::now();
            let norms0: Vec<f64> = (0..b).map(|c| col_norm(w.as_ref(), c)).collect();
            // (1) Local block recurrence: subtract the known couplings of the current block to
            // earlier columns (the previous block, or all kept Ritz vectors after a restart).
            if p > lo {
                sub_product(
                    w.as_mut(),
                    q.as_ref().subcols(lo, p - lo),
                    h.as_ref().submatrix(lo, p, p - lo, b),
                    par,
                );
            }
            // (2) The diagonal block A = Q_jᵀ W.
            let qj = q.as_ref().subcols(p, b);
            let mut diag_blk = Mat::<f64>::zeros(b, b);
            gram(diag_blk.as_mut(), qj, w.as_ref(), par);
            sub_product(w.as_mut(), qj, diag_blk.as_ref(), par);
            // (3) One global classical Gram–Schmidt pass against the whole basis, and a second
            // one only for columns whose norm dropped a lot (Daniel, Gragg, Kaufman & Stewart
            // 1976 criterion, η = 1/√2).
            let basis = q.as_ref().subcols(0, kcur);
            let before: Vec<f64> = (0..b).map(|c| col_norm(w.as_ref(), c)).collect();
            let mut c1 = coef.as_mut().subrows_mut(0, kcur);
            gram(c1.rb_mut(), basis, w.as_ref(), par);
            sub_product(w.as_mut(), basis, c1.rb(), par);
            let again = (0..b)
                .any(|c| col_norm(w.as_ref(), c) < std::f64::consts::FRAC_1_SQRT_2 * before[c]);
            if again {
                stats.second_passes += 1;
                let mut c2 = coef2.as_mut().subrows_mut(0, kcur);
                gram(c2.rb_mut(), basis, w.as_ref(), par);
                sub_product(w.as_mut(), basis, c2.rb(), par);
                for c in 0..b {
                    for r in 0..kcur {
                        coef[(r, c)] += coef2[(r, c)];
                    }
                }
            }
            // Total projection coefficients: known couplings + diagonal block + corrections.
            for c in 0..b {
                for r in lo..p {
                    coef[(r, c)] += h[(r, p + c)];
                }
                for r in 0..b {
                    coef[(p + r, c)] += diag_blk[(r, c)];
                }
            }
            for c in 0..b {
                let col = p + c;
                for r in 0..kcur {
                    let v = if r >= p {
                        0.5 * (coef[(r, c)] + coef[(col, r - p)])
                    } else {
                        coef[(r, c)]
                    };
                    h[(r, col)] = v;
                    h[(col, r)] = v;
                }
            }
            // Orthonormalise the new block, with rank-deficiency handling.
            let (qn, rmat) = orthonormalize_block(
                w.as_ref(),
                &norms0,
                q.as_ref().subcols(0, kcur),
                &mut rng,
                par,
            );
            q.as_mut().subcols_mut(kcur, b).copy_from(&qn);
            for c in 0..b {
                for r in 0..b {
                    let v = if r <= c { rmat[(r, c)] } else { 0.0 };
                    h[(kcur + r, p + c)] = v;
                    h[(p + c, kcur + r)] = v;
                }
            }
            lo = p;
            p += b;
            stats.seconds_orthogonalize += clock.elapsed().as_secs_f64();
        }
        // Rayleigh–Ritz on the active (not locked) part of the processed basis.
        let clock = std::time::Instant::now();
        let act = p - nl;
        let hp = h.as_ref().submatrix(nl, nl, act, act);
        let (theta, y) = dense_sym_eigen(hp, par)?;
        // Residual of Ritz pair i: ‖R · y[p-b..p, i]‖ with R = H[p..p+b, p-b..p] (rows of `y`
        // are offset by the locked columns).
        let resid = |i: usize| -> f64 {
            let mut acc = 0.0;
            for r in 0..b {
                let mut v = 0.0;
                for c in 0..b {
                    v += h[(p + r, p - b + c)] * y[(p - b + c - nl, i)];
                }
                acc += v * v;
            }
            acc.sqrt()
        };
        // Wanted: the k largest θ among the locked and the active Ritz values.
        let mut cand: Vec<(f64, Ritz)> = (0..nl)
            .map(|j| (locked_theta[j], Ritz::Locked(j)))
            .chain((0..act).map(|i| (theta[i], Ritz::Active(i))))
            .collect();
        cand.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        cand.truncate(k);
        let mut converged = 0;
        let mut worst: f64 = 0.0;
        let mut newly_locked = Vec::new();
        for &(t, which) in &cand {
            match which {
                Ritz::Locked(_) => converged += 1,
                Ritz::Active(i) => {
                    let r = resid(i);
                    worst = worst.max(r / t.abs());
                    if r <= options.tolerance * t.abs() {
                        converged += 1;
                    }
                    if r <= LOCK_FACTOR * options.tolerance * t.abs() {
                        newly_locked.push(i);
                    }
                }
            }
        }
        log::debug!(
            "block Lanczos: basis {p} ({nl} locked), restart {}, {converged}/{k} converged, \
             worst {worst:.2e}",
            stats.restarts
        );

        if converged == k {
            let sel: Vec<usize> = cand
                .iter()
                .filter_map(|&(_, w)| match w {
                    Ritz::Active(i) => Some(i),
                    Ritz::Locked(_) => None,
                })
                .collect();
            let mut ysel = Mat::<f64>::zeros(act, sel.len());
            for (j, &i) in sel.iter().enumerate() {
                ysel.col_mut(j).copy_from(y.col(i));
            }
            // In the basis itself: the wanted Ritz vectors into columns nl.., then the wanted
            // locked columns and those moved to the front.
            replace_by_product(&mut q, nl, act, ysel.as_ref(), par);
            let mut wanted_locked: Vec<usize> = cand
                .iter()
                .filter_map(|&(_, w)| match w {
                    Ritz::Locked(j) => Some(j),
                    Ritz::Active(_) => None,
                })
                .collect();
            wanted_locked.sort_unstable();
            let mut values = Vec::with_capacity(k);
            let sources = wanted_locked
                .iter()
                .map(|&j| (j, locked_theta[j]))
                .chain(sel.iter().enumerate().map(|(t, &i)| (nl + t, theta[i])));
            for (col, (src, t)) in sources.enumerate() {
                if src != col {
                    let (mut head, tail) = q.as_mut().split_at_col_mut(src);
                    head.rb_mut().col_mut(col).copy_from(tail.rb().col(0));
                }
                values.push(shift + 1.0 / t);
            }
            // Back to the original row order.
            let mut x = Mat::<f64>::zeros(n, k);
            for c in 0..k {
                let src = q.col(c).try_as_col_major().unwrap().as_slice();
                let dst = x.col_mut(c).try_as_col_major_mut().unwrap().as_slice_mut();
                for (t, &i) in fwd.iter().enumerate() {
                    dst[i as usize] = src[t];
                }
            }
            stats.seconds_rayleigh_ritz += clock.elapsed().as_secs_f64();
            return Ok((values, x, stats));
        }
        // Predict the operator applications still needed from the geometric convergence of
        // the worst wanted residual since the previous check (thick restarts keep the rate).
        let applications = stats.operator_applications;
        let predicted = match last_check {
            Some((a0, w0)) if worst < w0 && applications > a0 && worst > 0.0 => {
                let rate = (worst / w0).ln() / (applications - a0) as f64;
                Some(((options.tolerance / worst).ln() / rate).ceil().max(1.0) as usize)
            }
            _ => None,
        };
        last_check = Some((applications, worst));
        let blocks_needed = predicted.map(|a| a.div_ceil(b));
        if p < m {
            // An early check failed: continue the same cycle.
            check_at = blocks_needed.map_or(m, |nb| (p + nb * b).min(m));
            stats.seconds_rayleigh_ritz += clock.elapsed().as_secs_f64();
            continue;
        }
        let extend = blocks_needed
            .filter(|&nb| p + nb * b <= m + EXTEND_BLOCKS * b && n >= EXTEND_ROWS_PER_COLUMN * p);
        if let Some(nb) = extend {
            // The basis is full but convergence is predicted within a few blocks: grow it past
            // `m` instead of paying for a restart (its Krylov space contains the restarted
            // one, so convergence is no slower). Only for tall bases, where the restart
            // product (∝ n·p²) outweighs the larger dense eigenproblems that follow (∝ p³).
            check_at = p + nb * b;
            stats.seconds_rayleigh_ritz += clock.elapsed().as_secs_f64();
            continue;
        }
        if stats.restarts >= options.max_restarts {
            return Err(Error::NotConverged {
                converged,
                requested: k,
                restarts: stats.restarts,
                worst_residual: worst,
            });
        }
        // Thick restart: keep the best `keep` Ritz vectors and the unprocessed block. Converged
        // wanted Ritz vectors are locked: they stay in the basis (and in the re-orthogonalisation)
        // but leave the Rayleigh–Ritz problem and the restart products, their tiny couplings to
        // new blocks dropped (deflation as in Wu & Simon 2000, §4; Stathopoulos, Saad & Wu 1998).
        stats.restarts += 1;
        // Keeping 40% of the spare Ritz vectors balanced restart cost and convergence best in
        // measurements on body meshes (k = 100).
        let keep = (k + 2 * (m - k) / 5).min(p - b).max(k);
        let active_wanted = cand
            .iter()
            .filter(|c| matches!(c.1, Ritz::Active(_)))
            .count();
        let kact = keep.saturating_sub(nl).max(active_wanted).min(act - b);
        // Kept Ritz vectors: the newly locked first, then the others by decreasing θ.
        let mut chosen = newly_locked.clone();
        for i in (0..act).rev() {
            if chosen.len() >= kact {
                break;
            }
            if !newly_locked.contains(&i) {
                chosen.push(i);
            }
        }
        let kact = chosen.len();
        let mut ykeep = Mat::<f64>::zeros(act, kact);
        for (j, &i) in chosen.iter().enumerate() {
            ykeep.col_mut(j).copy_from(y.col(i));
        }
        // The kept Ritz vectors Q[:, nl..p] · Y_keep replace columns nl.. in place.
        replace_by_product(&mut q, nl, act, ykeep.as_ref(), par);
        // Coupling of the kept vectors to the unprocessed block: G = R · Y_keep[last block].
        let mut g = Mat::<f64>::zeros(b, kact);
        for j in newly_locked.len()..kact {
            for r in 0..b {
                let mut v = 0.0;
                for c in 0..b {
                    v += h[(p + r, p - b + c)] * ykeep[(p - b + c - nl, j)];
                }
                g[(r, j)] = v;
            }
        }
        // The unprocessed block moves down to follow them, column by column in ascending order
        // (the ranges overlap when more vectors were newly locked than were to be kept).
        for c in 0..b {
            let (dst, src) = (nl + kact + c, p + c);
            if dst < src {
                let (mut head, tail) = q.as_mut().split_at_col_mut(src);
                head.rb_mut().col_mut(dst).copy_from(tail.rb().col(0));
            }
        }
        h.fill(0.0);
        let keep = nl + kact;
        for (j, &i) in chosen.iter().enumerate() {
            let col = nl + j;
            h[(col, col)] = theta[i];
            for r in 0..b {
                h[(keep + r, col)] = g[(r, j)];
                h[(col, keep + r)] = g[(r, j)];
            }
        }
        for &i in &newly_locked {
            locked_theta.push(theta[i]);
        }
        nl += newly_locked.len();
        p = keep;
        lo = nl;
        check_at = blocks_needed.map_or(m, |nb| (p + nb * b).min(m));
        stats.seconds_rayleigh_ritz += clock.elapsed().as_secs_f64();
    }
}

/// Euclidean norm of column `c` of a column-major block: a plain sum of squares in four
/// lanes (Lanczos vectors are far from overflow; faer's `norm_l2` rescales to avoid it and is
/// several times slower).
fn col_norm(w: MatRef<'_, f64>, c: usize) -> f64 {
    let v = w.col(c).try_as_col_major().unwrap().as_slice();
    let mut acc = [0.0f64; 4];
    let mut chunks = v.chunks_exact(4);
    for ch in &mut chunks {
        for t in 0..4 {
            acc[t] += ch[t] * ch[t];
        }
    }
    for (t, x) in chunks.remainder().iter().enumerate() {
        acc[t] += x * x;
    }
    ((acc[0] + acc[2]) + (acc[1] + acc[3])).sqrt()
}

/// Blocks by which a full basis may grow when the convergence rate predicts that this many
/// more suffice (instead of a thick restart). On blob-7k at k = 100 the third cycle ends at
/// 94/100 converged, worst Ritz residual 7e-10 (tolerance 1e-10), two blocks from convergence;
/// growing the basis instead of restarting saved about 10 ms of 200 there (2-core EPYC, under
/// load), but cost about 2 ms on blob-2k, where the dense Rayleigh–Ritz work dominates.
const EXTEND_BLOCKS: usize = 3;

/// Rows per basis column from which the basis is grown rather than restarted (blob-7k at
/// k = 100 has 32, blob-2k 9).
const EXTEND_ROWS_PER_COLUMN: usize = 16;

/// Rows per panel of [`replace_by_product`].
const RESTART_PANEL: usize = 256;

/// `Q[:, first..first + y.ncols()] = Q[:, first..first + width] · y` in place (`y` is
/// `width × r`, `r ≤ width`), one row panel at a time: no `n × r` temporary.
fn replace_by_product(q: &mut Mat<f64>, first: usize, width: usize, y: MatRef<'_, f64>, par: Par) {
    let (n, r) = (q.nrows(), y.ncols());
    assert!(y.nrows() == width && r <= width && first + width <= q.ncols());
    let mut panel = Mat::<f64>::zeros(RESTART_PANEL.min(n), r);
    let mut i0 = 0;
    while i0 < n {
        let rows = RESTART_PANEL.min(n - i0);
        let mut pm = panel.as_mut().subrows_mut(0, rows);
        matmul(
            pm.rb_mut(),
            Accum::Replace,
            q.as_ref().submatrix(i0, first, rows, width),
            y,
            1.0,
            par,
        );
        q.as_mut()
            .submatrix_mut(i0, first, rows, r)
            .copy_from(pm.rb());
        i0 += rows;
    }
}

/// Ritz pairs are locked only once their residual is this fraction of the tolerance: a locked
/// vector is no longer refined, and its explicit residual can exceed its Ritz residual by two to
/// three orders of magnitude (measured on blob-7k: locking at the tolerance itself gave explicit
/// residuals of 3.6e-5 at the descriptor tolerance 1e-7, 1e-3 of it the same 1.5e-7 as without
/// locking).
const LOCK_FACTOR: f64 = 1e-3;

/// A Ritz value of the current basis: a locked column or an active Ritz pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Ritz {
    Locked(usize),
    Active(usize),
}

/// Orthonormalise `w` (already orthogonal to `basis`) into `b` columns. Columns that have lost
/// (almost) all their norm relative to `norms0` are replaced by random vectors orthogonal to
/// the basis and the rest, with zero coefficients. Returns `(Q, R)` with `W = Q R`.
fn orthonormalize_block(
    w: MatRef<'_, f64>,
    norms0: &[f64],
    basis: MatRef<'_, f64>,
    rng: &mut Rng,
    par: Par,
) -> (Mat<f64>, Mat<f64>) {
    let (n, b) = (w.nrows(), w.ncols());
    // CholeskyQR2 when `w` is well conditioned, Householder QR otherwise.
    let (mut qn, mut r) = match cholesky_qr2(w) {
        Some(qr) => qr,
        None => {
            let qr = w.qr();
            (qr.compute_thin_Q(), qr.thin_R().to_owned())
        }
    };
    let scale = norms0
        .iter()
        .cloned()
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let deficient: Vec<usize> = (0..b)
        .filter(|&c| !(r[(c, c)].abs() > 1e-10 * scale))
        .collect();
    let weak = (0..b).any(|c| r[(c, c)].abs() < 1e-6 * norms0[c].max(f64::MIN_POSITIVE));
    if deficient.is_empty() && !weak {
        return (qn, r);
    }
    // Slow path: explicit Gram–Schmidt with replacement, against basis and accepted columns.
    let mut out = Mat::<f64>::zeros(n, b);
    r.fill(0.0);
    let project_out = |v: &mut Vec<f64>, cols: MatRef<'_, f64>, coeff: Option<&mut [f64]>| {
        let mut acc = vec![0.0; cols.ncols()];
        for _ in 0..2 {
            let vm = MatRef::from_column_major_slice(v.as_slice(), n, 1);
            let mut hc = Mat::<f64>::zeros(cols.ncols(), 1);
            matmul(hc.as_mut(), Accum::Replace, cols.transpose(), vm, 1.0, par);
            let mut upd = Mat::<f64>::zeros(n, 1);
            matmul(upd.as_mut(), Accum::Replace, cols, hc.as_ref(), 1.0, par);
            for i in 0..n {
                v[i] -= upd[(i, 0)];
            }
            for j in 0..cols.ncols() {
                acc[j] += hc[(j, 0)];
            }
        }
        if let Some(c) = coeff {
            c.copy_from_slice(&acc);
        }
    };
    for c in 0..b {
        let mut v: Vec<f64> = (0..n).map(|i| w[(i, c)]).collect();
        let mut coeff = vec![0.0; c];
        project_out(&mut v, out.as_ref().subcols(0, c), Some(&mut coeff));
        project_out(&mut v, basis, None);
        let nv = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        if nv > 1e-10 * scale {
            for j in 0..c {
                r[(j, c)] = coeff[j];
            }
            r[(c, c)] = nv;
            for i in 0..n {
                out[(i, c)] = v[i] / nv;
            }
        } else {
            // Replace by a random direction; its coupling to W is zero.
            let mut v: Vec<f64> = (0..n).map(|_| rng.next()).collect();
            project_out(&mut v, basis, None);
            project_out(&mut v, out.as_ref().subcols(0, c), None);
            let nv = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            for i in 0..n {
                out[(i, c)] = v[i] / nv;
            }
        }
    }
    qn.copy_from(&out);
    (qn, r)
}

/// `W = QR` by Cholesky QR applied twice (Yamamoto, Nakatsukasa, Yanagisawa & Fukaya 2015,
/// "Roundoff error analysis of the CholeskyQR2 algorithm"): `R₁ = chol(WᵀW)`, `Q₁ = W R₁⁻¹`,
/// then the same for `Q₁`. As accurate as Householder QR (orthogonality and residual to
/// machine precision) when `cond(W) ≲ ε^{-1/2}`, at a fraction of its cost for narrow blocks.
/// `None` when a Cholesky factorisation breaks down or the second Gram matrix is not within
/// 0.1 of the identity (`W` too ill conditioned): callers then use Householder QR.
fn cholesky_qr2(w: MatRef<'_, f64>) -> Option<(Mat<f64>, Mat<f64>)> {
    let (n, b) = (w.nrows(), w.ncols());
    let mut q1 = Mat::<f64>::zeros(n, b);
    let r1 = cholesky_qr(w, q1.as_mut())?;
    let mut q = Mat::<f64>::zeros(n, b);
    let r2 = cholesky_qr(q1.as_ref(), q.as_mut())?;
    for c in 0..b {
        for r in 0..=c {
            let e = if r == c { 1.0 } else { 0.0 };
            if !((r2[(r, c)] - e).abs() <= 0.1) {
                return None;
            }
        }
    }
    // R = R₂ R₁ (both upper triangular).
    let r = Mat::<f64>::from_fn(b, b, |i, j| {
        if i > j {
            0.0
        } else {
            (i..=j).map(|t| r2[(i, t)] * r1[(t, j)]).sum()
        }
    });
    Some((q, r))
}

/// One Cholesky QR step: `R = chol(WᵀW)` (upper triangular) and `Q = W R⁻¹` written to `q`.
/// `None` when a pivot is not positive.
fn cholesky_qr(w: MatRef<'_, f64>, mut q: faer::MatMut<'_, f64>) -> Option<Mat<f64>> {
    let b = w.ncols();
    let mut g = Mat::<f64>::zeros(b, b);
    crate::skinny::at_b(w, w, g.as_mut());
    let mut r = Mat::<f64>::zeros(b, b);
    for j in 0..b {
        let d = g[(j, j)] - (0..j).map(|i| r[(i, j)] * r[(i, j)]).sum::<f64>();
        if !(d > 0.0) || !d.is_finite() {
            return None;
        }
        let rjj = d.sqrt();
        r[(j, j)] = rjj;
        for c in j + 1..b {
            let v = g[(j, c)] - (0..j).map(|i| r[(i, j)] * r[(i, c)]).sum::<f64>();
            r[(j, c)] = v / rjj;
        }
    }
    // Column c of Q: (w_c - Σ_{j<c} q_j r[j, c]) / r[c, c], all columns in one row pass.
    let inv: Vec<f64> = (0..b).map(|c| 1.0 / r[(c, c)]).collect();
    crate::skinny::right_solve_upper(w, r.as_ref(), &inv, q.rb_mut());
    Some(r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::laplacian::cotan_laplacian;
    use crate::mass::lumped_mass;
    use bodymark_mesh::shapes;

    fn m_orthonormality_error(v: &Mat<f64>, mass: &[f64]) -> f64 {
        let k = v.ncols();
        let mut worst: f64 = 0.0;
        for a in 0..k {
            for b in 0..k {
                let dot: f64 = (0..mass.len())
                    .map(|i| mass[i] * v[(i, a)] * v[(i, b)])
                    .sum();
                let e = if a == b { 1.0 } else { 0.0 };
                worst = worst.max((dot - e).abs());
            }
        }
        worst
    }

    #[test]
    fn lanczos_matches_dense_on_small_meshes() {
        for mesh in [
            shapes::icosphere(1.0, 3),
            shapes::torus(1.0, 0.3, 30, 14),
            shapes::grid(25, 20, 2.0, 1.5),
        ] {
            let l = cotan_laplacian(&mesh);
            let m = lumped_mass(&mesh);
            let k = 40;
            let opts = EigenOptions {
                dense_threshold: 0,
                ..Default::default()
            };
            let it = eigs_smallest(&l, &m, k, &opts).unwrap();
            assert!(!it.stats.dense);
            let de = eigs_dense(&l, &m, k).unwrap();
            assert!(de.stats.dense);
            let scale = de.values[k - 1];
            for i in 0..k {
                let rel = (it.values[i] - de.values[i]).abs() / de.values[i].max(1e-3 * scale);
                assert!(
                    rel < 1e-8,
                    "pair {i}: {} vs {} (rel {rel:e})",
                    it.values[i],
                    de.values[i]
                );
            }
            assert!(m_orthonormality_error(&it.vectors, &m) < 1e-8);
            assert!(m_orthonormality_error(&de.vectors, &m) < 1e-8);
            assert!(it.residuals.iter().all(|&r| r < 1e-6));
        }
    }

    #[test]
    fn unit_sphere_spectrum_is_l_times_l_plus_one() {
        // Clusters of 2l+1 eigenvalues near l(l+1), with second-order convergence under
        // refinement (the error drops about 4× per subdivision).
        let k = 36; // l = 0..5: 1 + 3 + 5 + 7 + 9 + 11
        let mut errs = Vec::new();
        let mut coarse_values = Vec::new();
        for sub in [3u32, 4] {
            let mesh = shapes::icosphere(1.0, sub);
            let pairs = eigs_smallest(
                &cotan_laplacian(&mesh),
                &lumped_mass(&mesh),
                k,
                &Default::default(),
            )
            .unwrap();
            let mut idx = 0;
            let mut worst: f64 = 0.0;
            for deg in 0..6usize {
                let exact = (deg * (deg + 1)) as f64;
                for _ in 0..2 * deg + 1 {
                    let got = pairs.values[idx];
                    let rel = if deg == 0 {
                        got.abs()
                    } else {
                        (got - exact).abs() / exact
                    };
                    assert!(
                        rel < 0.05,
                        "subdivision {sub}: λ_{idx} = {got}, expected {exact}"
                    );
                    worst = worst.max(rel);
                    idx += 1;
                }
            }
            errs.push(worst);
            coarse_values = pairs.values;
        }
        assert!(errs[1] < 0.015, "{errs:?}");
        assert!(errs[0] > 3.0 * errs[1], "not second order: {errs:?}");
        // Eigenvalues scale with 1/r².
        let big = shapes::icosphere(3.0, 4);
        let p3 = eigs_smallest(
            &cotan_laplacian(&big),
            &lumped_mass(&big),
            10,
            &Default::default(),
        )
        .unwrap();
        for i in 1..10 {
            assert!((p3.values[i] * 9.0 - coarse_values[i]).abs() < 1e-8 * coarse_values[i]);
        }
    }

    #[test]
    fn errors_name_the_problem() {
        let mesh = shapes::icosphere(1.0, 1);
        let l = cotan_laplacian(&mesh);
        let mut m = lumped_mass(&mesh);
        assert!(matches!(
            eigs_smallest(&l, &m, 1000, &Default::default()),
            Err(Error::TooManyEigenpairs { .. })
        ));
        assert!(matches!(
            eigs_smallest(&l, &m[1..], 3, &Default::default()),
            Err(Error::DimensionMismatch { .. })
        ));
        let bad = EigenOptions {
            shift: Some(1.0),
            ..Default::default()
        };
        assert!(matches!(
            eigs_smallest(&l, &m, 3, &bad),
            Err(Error::InvalidArgument { name: "shift", .. })
        ));
        m[7] = 0.0;
        let e = eigs_smallest(&l, &m, 3, &Default::default()).unwrap_err();
        assert!(e.to_string().contains("vertex 7"), "{e}");
        assert!(
            eigs_smallest(&l, &lumped_mass(&mesh), 0, &Default::default())
                .unwrap()
                .is_empty()
        );
    }

    #[test]
    fn deterministic_and_handles_disconnected_meshes() {
        // Two separate spheres: eigenvalue 0 twice, then each sphere's spectrum.
        let mut mesh = shapes::icosphere(1.0, 3);
        let other = shapes::icosphere(1.0, 3);
        let n = mesh.vertex_count() as u32;
        mesh.positions.extend(
            other
                .positions
                .iter()
                .map(|p| *p + bodymark_mesh::DVec3::X * 3.0),
        );
        mesh.faces
            .extend(other.faces.iter().map(|t| [t[0] + n, t[1] + n, t[2] + n]));
        let l = cotan_laplacian(&mesh);
        let m = lumped_mass(&mesh);
        let a = eigs_smallest(&l, &m, 8, &Default::default()).unwrap();
        assert!(a.values[0].abs() < 1e-9 && a.values[1].abs() < 1e-9);
        assert!((a.values[2] - 2.0).abs() < 0.05 && (a.values[7] - 2.0).abs() < 0.05);
        let b = eigs_smallest(&l, &m, 8, &Default::default()).unwrap();
        assert_eq!(a.values, b.values);
        assert_eq!(a.vectors, b.vectors);
    }
}
