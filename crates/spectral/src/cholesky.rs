//! An owned sparse Cholesky factorisation on faer 0.24, always run with `Par::Seq`.
//!
//! faer's high-level `Llt` uses the global parallelism, which makes sparse work 5–6× slower on
//! two cores; this wrapper calls the low-level API with sequential parallelism and keeps the
//! symbolic analysis (AMD ordering, elimination tree, supernodes) shareable, so matrices with
//! the same pattern (for example `L + H` for many diagonal `H`) are refactored numerically only.

use crate::sparse::SparseMatrix;
use crate::{Error, Result};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::reborrow::ReborrowMut;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LltRef, SymbolicCholesky,
    SymbolicCholeskyRaw, SymmetricOrdering,
};
use faer::sparse::linalg::SupernodalThreshold;
use faer::{Conj, MatMut, MatRef, Par, Side};
use std::sync::Arc;

/// Layout of the Cholesky factor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FactorKind {
    /// Let faer choose from the estimated flop count (default).
    #[default]
    Auto,
    /// Column-by-column factor (best for very sparse factors and single right-hand sides).
    Simplicial,
    /// Dense supernodes (best for larger factors and blocks of right-hand sides).
    Supernodal,
}

/// The symbolic part of a sparse Cholesky factorisation, shareable between numeric ones.
#[derive(Debug, Clone)]
pub struct CholeskyPattern {
    inner: Arc<SymbolicCholesky<usize>>,
    plan: Arc<SolvePlan>,
}

/// One column group of the factor for the triangular solves: `width` consecutive columns from
/// `start` sharing the off-diagonal row pattern `rows[pat..pat + len]`; their values are a
/// column-major `(width + len) × width` block at `val` (the dense diagonal block on top).
/// A simplicial factor is the special case `width = 1`.
#[derive(Debug, Clone, Copy)]
struct Node {
    start: u32,
    width: u32,
    pat: u32,
    len: u32,
    val: usize,
}

/// Flattened factor structure for [`SparseCholesky::solve_in_place`]: column groups, `u32`
/// row indices, and the fill-reducing permutation (`fwd[i]` is the original row of permuted
/// row `i`).
#[derive(Debug)]
struct SolvePlan {
    nodes: Vec<Node>,
    rows: Vec<u32>,
    fwd: Vec<u32>,
    val_len: usize,
    /// Widest column group.
    max_width: usize,
}

impl SolvePlan {
    fn new(sym: &SymbolicCholesky<usize>) -> Self {
        let n = sym.nrows();
        let fwd: Vec<u32> = match sym.perm() {
            Some(p) => p.arrays().0.iter().map(|&i| i as u32).collect(),
            None => (0..n as u32).collect(),
        };
        let (nodes, rows): (Vec<Node>, Vec<u32>) = match sym.raw() {
            SymbolicCholeskyRaw::Simplicial(s) => {
                // Column j: diagonal first, then its off-diagonal rows.
                let (cp, ri) = (s.col_ptr(), s.row_idx());
                let nodes = (0..n)
                    .map(|j| Node {
                        start: j as u32,
                        width: 1,
                        pat: (cp[j] + 1) as u32,
                        len: (cp[j + 1] - cp[j] - 1) as u32,
                        val: cp[j],
                    })
                    .collect();
                (nodes, ri.iter().map(|&r| r as u32).collect())
            }
            SymbolicCholeskyRaw::Supernodal(s) => {
                let (begin, end) = (s.supernode_begin(), s.supernode_end());
                let (cpr, cpv, nnz) = (
                    s.col_ptr_for_row_idx(),
                    s.col_ptr_for_val(),
                    s.nnz_per_super(),
                );
                let nodes = (0..s.n_supernodes())
                    .map(|k| Node {
                        start: begin[k] as u32,
                        width: (end[k] - begin[k]) as u32,
                        pat: cpr[k] as u32,
                        len: nnz[k] as u32,
                        val: cpv[k],
                    })
                    .collect();
                (nodes, s.row_idx().iter().map(|&r| r as u32).collect())
            }
        };
        // Validate once what the unchecked kernel relies on.
        let mut val_len = 0;
        for nd in &nodes {
            let (s0, w, len) = (nd.start as usize, nd.width as usize, nd.len as usize);
            assert!(s0 + w <= n && nd.pat as usize + len <= rows.len());
            assert!(rows[nd.pat as usize..][..len]
                .iter()
                .all(|&r| (r as usize) < n && !(s0..s0 + w).contains(&(r as usize))));
            val_len = val_len.max(nd.val + (w + len) * w);
        }
        assert!(val_len <= sym.len_val());
        let max_width = nodes.iter().map(|nd| nd.width as usize).max().unwrap_or(0);
        SolvePlan {
            nodes,
            rows,
            fwd,
            val_len,
            max_width,
        }
    }
}

impl CholeskyPattern {
    /// Analyse the pattern of a symmetric matrix (only its lower triangle is read).
    ///
    /// # Errors
    /// [`Error::Factorization`] when faer cannot allocate the analysis.
    pub fn new(a: &SparseMatrix, what: &'static str) -> Result<Self> {
        Self::with_kind(a, what, FactorKind::Auto)
    }

    /// Like [`Self::new`], choosing the factor layout explicitly.
    ///
    /// # Errors
    /// [`Error::Factorization`] when faer cannot allocate the analysis.
    pub fn with_kind(a: &SparseMatrix, what: &'static str, kind: FactorKind) -> Result<Self> {
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: match kind {
                FactorKind::Auto => SupernodalThreshold::AUTO,
                FactorKind::Simplicial => SupernodalThreshold::FORCE_SIMPLICIAL,
                FactorKind::Supernodal => SupernodalThreshold::FORCE_SUPERNODAL,
            },
            ..Default::default()
        };
        let inner =
            factorize_symbolic_cholesky(a.symbolic(), Side::Lower, SymmetricOrdering::Amd, params)
                .map_err(|e| Error::Factorization {
                    what,
                    message: format!("{e:?}"),
                })?;
        let plan = Arc::new(SolvePlan::new(&inner));
        Ok(CholeskyPattern {
            inner: Arc::new(inner),
            plan,
        })
    }

    /// Number of stored values of the factor.
    pub fn factor_nnz(&self) -> usize {
        self.inner.len_val()
    }

    /// Whether faer chose (or was told to use) the supernodal layout.
    pub fn is_supernodal(&self) -> bool {
        matches!(self.inner.raw(), SymbolicCholeskyRaw::Supernodal(_))
    }
}

/// A numeric sparse `LLᵀ` factorisation of a symmetric positive definite matrix.
#[derive(Debug, Clone)]
pub struct SparseCholesky {
    pattern: CholeskyPattern,
    values: Vec<f64>,
}

impl SparseCholesky {
    /// Analyse and factor `a` (symmetric positive definite, both triangles stored or at least
    /// the lower one).
    ///
    /// # Errors
    /// [`Error::Factorization`] naming `what` when `a` is not numerically positive definite.
    pub fn new(a: &SparseMatrix, what: &'static str) -> Result<Self> {
        let pattern = CholeskyPattern::new(a, what)?;
        Self::with_pattern(&pattern, a, what)
    }

    /// Factor `a`, whose pattern must be the one `pattern` was computed from.
    ///
    /// # Errors
    /// [`Error::Factorization`] when `a` is not numerically positive definite.
    pub fn with_pattern(
        pattern: &CholeskyPattern,
        a: &SparseMatrix,
        what: &'static str,
    ) -> Result<Self> {
        let mut this = SparseCholesky {
            pattern: pattern.clone(),
            values: vec![0.0; pattern.inner.len_val()],
        };
        this.refactor(a, what)?;
        Ok(this)
    }

    /// Recompute the numeric factor for a new matrix with the same pattern, reusing storage.
    ///
    /// # Errors
    /// [`Error::Factorization`] when `a` is not numerically positive definite.
    pub fn refactor(&mut self, a: &SparseMatrix, what: &'static str) -> Result<()> {
        let sym = &*self.pattern.inner;
        let par = Par::Seq;
        let mut buf =
            MemBuffer::try_new(sym.factorize_numeric_llt_scratch::<f64>(par, Default::default()))
                .map_err(|e| Error::Factorization {
                what,
                message: format!("out of memory: {e:?}"),
            })?;
        sym.factorize_numeric_llt::<f64>(
            &mut self.values,
            a.as_ref(),
            Side::Lower,
            Default::default(),
            par,
            MemStack::new(&mut buf),
            Default::default(),
        )
        .map_err(|e| Error::Factorization {
            what,
            message: format!("{e:?}"),
        })?;
        Ok(())
    }

    /// Order of the matrix.
    pub fn dim(&self) -> usize {
        self.pattern.inner.nrows()
    }

    /// The shared symbolic analysis.
    pub fn pattern(&self) -> &CholeskyPattern {
        &self.pattern
    }

    /// Solve `A X = B` in place for a block of right-hand sides (`n × b`), sequentially.
    ///
    /// The right-hand sides are permuted into a row-interleaved buffer (groups of up to 16
    /// columns) and both triangular solves run column-oriented over the factor, every nonzero
    /// updating a whole row of the group at once (the dense-RHS form of Davis 2006, "Direct
    /// Methods for Sparse Linear Systems", §3.1 `cs_lsolve`/`cs_ltsolve`). About 3–10× faster
    /// than faer 0.24's own solve for the narrow blocks used here.
    ///
    /// # Panics
    /// If `rhs.nrows()` is not the order of the matrix.
    pub fn solve_in_place(&self, rhs: MatMut<'_, f64>) {
        let n = self.dim();
        assert_eq!(
            rhs.nrows(),
            n,
            "right-hand side rows must match the matrix order"
        );
        let mut rhs = rhs;
        for (c0, w) in column_groups(rhs.ncols()) {
            let block = rhs.rb_mut().subcols_mut(c0, w);
            match w {
                16 => self.solve_group::<16>(block),
                8 => self.solve_group::<8>(block),
                4 => self.solve_group::<4>(block),
                2 => self.solve_group::<2>(block),
                _ => self.solve_group::<1>(block),
            }
        }
    }

    /// `dst = D A⁻¹ D src` for a diagonal `D = diag(d)` and a block of right-hand sides
    /// (`n × b`, column-major), the scaling fused into the permutation passes of the solve
    /// (bit-identical to scaling, solving in place and scaling again).
    ///
    /// # Panics
    /// If the shapes do not match the matrix order or each other, or a block is not
    /// column-major.
    pub fn solve_scaled(&self, src: MatRef<'_, f64>, dst: MatMut<'_, f64>, d: &[f64]) {
        self.solve_scaled_impl(src, dst, d, false);
    }

    /// The fill-reducing permutation of the factor: permuted row `k` is original row
    /// `permutation()[k]`.
    pub fn permutation(&self) -> &[u32] {
        &self.pattern.plan.fwd
    }

    /// [`Self::solve_scaled`] with `src`, `dst` and `d` all in the permuted row order of
    /// [`Self::permutation`]: `dst = D (P A Pᵀ)⁻¹ D src`. The rows are then gathered and
    /// scattered sequentially instead of through the permutation.
    ///
    /// # Panics
    /// As [`Self::solve_scaled`].
    pub fn solve_scaled_permuted(&self, src: MatRef<'_, f64>, dst: MatMut<'_, f64>, d: &[f64]) {
        self.solve_scaled_impl(src, dst, d, true);
    }

    fn solve_scaled_impl(
        &self,
        src: MatRef<'_, f64>,
        dst: MatMut<'_, f64>,
        d: &[f64],
        permuted: bool,
    ) {
        let n = self.dim();
        assert!(src.nrows() == n && dst.nrows() == n && d.len() == n);
        assert_eq!(
            src.ncols(),
            dst.ncols(),
            "one solution column per right-hand side"
        );
        let mut dst = dst;
        for (c0, w) in column_groups(src.ncols()) {
            let (s, t) = (src.subcols(c0, w), dst.rb_mut().subcols_mut(c0, w));
            match w {
                16 => self.solve_group_scaled::<16>(s, t, d, permuted),
                8 => self.solve_group_scaled::<8>(s, t, d, permuted),
                4 => self.solve_group_scaled::<4>(s, t, d, permuted),
                2 => self.solve_group_scaled::<2>(s, t, d, permuted),
                _ => self.solve_group_scaled::<1>(s, t, d, permuted),
            }
        }
    }

    fn solve_group_scaled<const B: usize>(
        &self,
        src: MatRef<'_, f64>,
        mut dst: MatMut<'_, f64>,
        d: &[f64],
        permuted: bool,
    ) {
        let plan = &*self.pattern.plan;
        let n = plan.fwd.len();
        let cols: [&[f64]; B] = std::array::from_fn(|c| {
            &src.col(c)
                .try_as_col_major()
                .expect("column-major right-hand sides")
                .as_slice()[..n]
        });
        let d = &d[..n];
        let mut x: Vec<[f64; B]> = if permuted {
            (0..n)
                .map(|k| std::array::from_fn(|c| d[k] * cols[c][k]))
                .collect()
        } else {
            plan.fwd
                .iter()
                .map(|&i| {
                    let i = i as usize;
                    std::array::from_fn(|c| d[i] * cols[c][i])
                })
                .collect()
        };
        self.solve_permuted(&mut x);
        for c in 0..B {
            let col = dst
                .rb_mut()
                .col_mut(c)
                .try_as_col_major_mut()
                .expect("column-major solutions")
                .as_slice_mut();
            let col = &mut col[..n];
            if permuted {
                for k in 0..n {
                    col[k] = x[k][c] * d[k];
                }
            } else {
                for (k, &i) in plan.fwd.iter().enumerate() {
                    let i = i as usize;
                    col[i] = x[k][c] * d[i];
                }
            }
        }
    }

    /// Solve `A x = b` in place for one right-hand side.
    ///
    /// # Panics
    /// If `rhs.len()` is not the order of the matrix.
    pub fn solve_vec_in_place(&self, rhs: &mut [f64]) {
        assert_eq!(
            rhs.len(),
            self.dim(),
            "right-hand side length must match the matrix order"
        );
        let n = rhs.len();
        self.solve_group::<1>(MatMut::from_column_major_slice_mut(rhs, n, 1));
    }

    /// The reference solve of faer itself (slower; kept for tests and comparisons).
    pub fn solve_in_place_faer(&self, rhs: MatMut<'_, f64>) {
        let sym = &*self.pattern.inner;
        let par = Par::Seq;
        let mut buf = MemBuffer::new(sym.solve_in_place_scratch::<f64>(rhs.ncols(), par));
        LltRef::<'_, usize, f64>::new(sym, &self.values).solve_in_place_with_conj(
            Conj::No,
            rhs,
            par,
            MemStack::new(&mut buf),
        );
    }

    fn solve_group<const B: usize>(&self, mut rhs: MatMut<'_, f64>) {
        let plan = &*self.pattern.plan;
        let mut x: Vec<[f64; B]> = plan
            .fwd
            .iter()
            .map(|&i| std::array::from_fn(|c| rhs[(i as usize, c)]))
            .collect();
        self.solve_permuted(&mut x);
        for c in 0..B {
            let mut col = rhs.rb_mut().col_mut(c);
            for (k, &i) in plan.fwd.iter().enumerate() {
                col[i as usize] = x[k][c];
            }
        }
    }

    /// `L Lᵀ x = b` for permuted, row-interleaved right-hand sides.
    fn solve_permuted<const B: usize>(&self, x: &mut [[f64; B]]) {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU supports AVX2 (checked above); `solve_kernel`'s own
                // preconditions are asserted inside it. Only AVX2 is enabled (no FMA
                // contraction), so both paths compute bit-identical results.
                unsafe { solve_avx2::<B>(&self.pattern.plan, &self.values, x) };
                return;
            }
        }
        solve_kernel::<B>(&self.pattern.plan, &self.values, x);
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn solve_avx2<const B: usize>(plan: &SolvePlan, val: &[f64], x: &mut [[f64; B]]) {
    solve_kernel::<B>(plan, val, x)
}

/// Forward `L y = b` then backward `Lᵀ x = y` over the column groups of `plan`.
///
/// `x.len()` must be the order of the factor; the row indices of `plan` were checked against it
/// when the plan was built, which makes the unchecked indexing below sound.
#[inline(always)]
/// The column groups `(first, width)` the solves take a block of `ncols` right-hand sides in:
/// widths 16, 8, 4, 2, 1, widest first.
fn column_groups(ncols: usize) -> impl Iterator<Item = (usize, usize)> {
    let mut c0 = 0;
    std::iter::from_fn(move || {
        let left = ncols - c0;
        let w = [16, 8, 4, 2, 1].into_iter().find(|&w| w <= left)?;
        let g = (c0, w);
        c0 += w;
        Some(g)
    })
}

fn solve_kernel<const B: usize>(plan: &SolvePlan, val: &[f64], x: &mut [[f64; B]]) {
    assert_eq!(x.len(), plan.fwd.len());
    assert!(val.len() >= plan.val_len);
    let rows = &plan.rows[..];
    let xp = x.as_mut_ptr();
    // SAFETY (all `get_unchecked` / pointer accesses): every node's columns, pattern range and
    // value block lie inside `x`, `rows` and `val` (checked in `SolvePlan::new` and the two
    // asserts above), and the columns of a node are distinct from its pattern rows.
    unsafe {
        for nd in &plan.nodes {
            let (s0, w, len) = (nd.start as usize, nd.width as usize, nd.len as usize);
            let nr = w + len;
            let pat = rows.get_unchecked(nd.pat as usize..nd.pat as usize + len);
            // Dense diagonal block first.
            for j in 0..w {
                let col = val.get_unchecked(nd.val + j * nr..nd.val + (j + 1) * nr);
                let d = *col.get_unchecked(j);
                let mut xj = *xp.add(s0 + j);
                for v in xj.iter_mut() {
                    *v /= d;
                }
                *xp.add(s0 + j) = xj;
                for i in j + 1..w {
                    let l = *col.get_unchecked(i);
                    let xi = &mut *xp.add(s0 + i);
                    for c in 0..B {
                        xi[c] -= l * xj[c];
                    }
                }
            }
            // Then each pattern row once (a dot over the node's columns), which avoids the
            // read-modify-write chains of column-by-column updates of the same rows.
            let vals = val.as_ptr().add(nd.val + w);
            if w == 1 {
                // One column: scatter with the solved value held in registers.
                let xj = *xp.add(s0);
                for q in 0..len {
                    let l = *vals.add(q);
                    let xr = &mut *xp.add(*pat.get_unchecked(q) as usize);
                    for c in 0..B {
                        xr[c] -= l * xj[c];
                    }
                }
                continue;
            }
            // Four pattern rows at a time share the loads of the node's solved rows (each
            // row's dot still summed over the columns in order).
            let mut q = 0;
            while q + 4 <= len {
                let mut acc = [[0.0f64; B]; 4];
                for j in 0..w {
                    let lj = vals.add(j * nr + q);
                    let xj = &*xp.add(s0 + j);
                    for (t, a) in acc.iter_mut().enumerate() {
                        let l = *lj.add(t);
                        for c in 0..B {
                            a[c] += l * xj[c];
                        }
                    }
                }
                for (t, a) in acc.iter().enumerate() {
                    let xr = &mut *xp.add(*pat.get_unchecked(q + t) as usize);
                    for c in 0..B {
                        xr[c] -= a[c];
                    }
                }
                q += 4;
            }
            while q < len {
                let mut acc = [0.0f64; B];
                for j in 0..w {
                    let l = *vals.add(j * nr + q);
                    let xj = &*xp.add(s0 + j);
                    for c in 0..B {
                        acc[c] += l * xj[c];
                    }
                }
                let xr = &mut *xp.add(*pat.get_unchecked(q) as usize);
                for c in 0..B {
                    xr[c] -= acc[c];
                }
                q += 1;
            }
        }
        let mut off = vec![[0.0f64; B]; plan.max_width];
        for nd in plan.nodes.iter().rev() {
            let (s0, w, len) = (nd.start as usize, nd.width as usize, nd.len as usize);
            let nr = w + len;
            let pat = rows.get_unchecked(nd.pat as usize..nd.pat as usize + len);
            if w >= 4 {
                // Wide group: the pattern-row dots of four columns at a time (one gather of
                // each pattern row for all four), then the dense triangle.
                let mut j0 = 0;
                while j0 < w {
                    let jc = if w - j0 >= 4 { 4 } else { 1 };
                    let mut acc = [[0.0f64; B]; 4];
                    let l0 = val.as_ptr().add(nd.val + j0 * nr + w);
                    for q in 0..len {
                        let xr = &*xp.add(*pat.get_unchecked(q) as usize);
                        for (t, a) in acc.iter_mut().enumerate().take(jc) {
                            let l = *l0.add(t * nr + q);
                            for c in 0..B {
                                a[c] += l * xr[c];
                            }
                        }
                    }
                    for t in 0..jc {
                        *off.get_unchecked_mut(j0 + t) = acc[t];
                    }
                    j0 += jc;
                }
                for j in (0..w).rev() {
                    let col = val.get_unchecked(nd.val + j * nr..nd.val + (j + 1) * nr);
                    let mut acc = *off.get_unchecked(j);
                    for i in j + 1..w {
                        let l = *col.get_unchecked(i);
                        let xi = &*xp.add(s0 + i);
                        for c in 0..B {
                            acc[c] += l * xi[c];
                        }
                    }
                    let d = *col.get_unchecked(j);
                    let xj = &mut *xp.add(s0 + j);
                    for c in 0..B {
                        xj[c] = (xj[c] - acc[c]) / d;
                    }
                }
                continue;
            }
            for j in (0..w).rev() {
                let col = val.get_unchecked(nd.val + j * nr..nd.val + (j + 1) * nr);
                // Four partial sums break the dependency chain of the dot product.
                let mut acc = [[0.0f64; B]; 4];
                let off = col.get_unchecked(w..);
                let mut q = 0;
                while q + 4 <= len {
                    for t in 0..4 {
                        let l = *off.get_unchecked(q + t);
                        let xr = &*xp.add(*pat.get_unchecked(q + t) as usize);
                        for c in 0..B {
                            acc[t][c] += l * xr[c];
                        }
                    }
                    q += 4;
                }
                while q < len {
                    let l = *off.get_unchecked(q);
                    let xr = &*xp.add(*pat.get_unchecked(q) as usize);
                    for c in 0..B {
                        acc[0][c] += l * xr[c];
                    }
                    q += 1;
                }
                for i in j + 1..w {
                    let l = *col.get_unchecked(i);
                    let xi = &*xp.add(s0 + i);
                    for c in 0..B {
                        acc[1][c] += l * xi[c];
                    }
                }
                let d = *col.get_unchecked(j);
                let xj = &mut *xp.add(s0 + j);
                for c in 0..B {
                    xj[c] = (xj[c] - ((acc[0][c] + acc[1][c]) + (acc[2][c] + acc[3][c]))) / d;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sparse::{adjacency_pattern, from_parts, matvec};

    #[test]
    fn solves_a_small_spd_system() {
        // Path-graph Laplacian plus identity: SPD.
        let faces = [[0u32, 1, 2], [1, 2, 3], [2, 3, 4]];
        let (cp, ri) = adjacency_pattern(5, &faces);
        let mut val = vec![0.0; ri.len()];
        for j in 0..5 {
            for p in cp[j]..cp[j + 1] {
                val[p] = if ri[p] == j { 0.0 } else { -1.0 };
            }
        }
        for j in 0..5 {
            let deg: f64 = (cp[j]..cp[j + 1]).filter(|&p| ri[p] != j).count() as f64;
            let p = crate::sparse::find(&cp, &ri, j, j).unwrap();
            val[p] = deg + 1.0;
        }
        let a = from_parts(5, cp, ri, val);
        let chol = SparseCholesky::new(&a, "test matrix").unwrap();
        let b = [1.0, 2.0, -1.0, 0.5, 3.0];
        let mut x = b;
        chol.solve_vec_in_place(&mut x);
        let mut ax = [0.0; 5];
        matvec(&a, &x, &mut ax);
        for i in 0..5 {
            assert!((ax[i] - b[i]).abs() < 1e-12);
        }
    }

    #[test]
    fn indefinite_matrix_is_an_error() {
        let faces = [[0u32, 1, 2]];
        let (cp, ri) = adjacency_pattern(3, &faces);
        let val: Vec<f64> = (0..ri.len()).map(|_| -1.0).collect();
        let a = from_parts(3, cp, ri, val);
        let e = SparseCholesky::new(&a, "test matrix").unwrap_err();
        assert!(e.to_string().contains("test matrix"), "{e}");
    }

    #[test]
    fn fast_solve_matches_faer_for_both_layouts_and_block_widths() {
        let mesh = bodymark_mesh::shapes::icosphere(1.0, 3);
        let mut a = crate::laplacian::cotan_laplacian(&mesh);
        let m = crate::mass::lumped_mass(&mesh);
        crate::sparse::add_diagonal_in_place(&mut a, &m, 0.05);
        let n = a.nrows();
        for kind in [
            FactorKind::Simplicial,
            FactorKind::Supernodal,
            FactorKind::Auto,
        ] {
            let pat = CholeskyPattern::with_kind(&a, "test", kind).unwrap();
            let chol = SparseCholesky::with_pattern(&pat, &a, "test").unwrap();
            for b in [1usize, 3, 8, 16, 29] {
                let rhs =
                    faer::Mat::<f64>::from_fn(n, b, |i, j| ((i * 7 + j * 13) % 17) as f64 - 8.0);
                let mut x = rhs.clone();
                chol.solve_in_place(x.as_mut());
                let mut y = rhs.clone();
                chol.solve_in_place_faer(y.as_mut());
                let scale = y.norm_max();
                assert!((&x - &y).norm_max() < 1e-12 * scale, "{kind:?} b = {b}");
                let d: Vec<f64> = (0..n).map(|i| 0.5 + (i % 7) as f64 * 0.25).collect();
                let mut scaled = rhs.clone();
                for c in 0..b {
                    for i in 0..n {
                        scaled[(i, c)] *= d[i];
                    }
                }
                chol.solve_in_place(scaled.as_mut());
                for c in 0..b {
                    for i in 0..n {
                        scaled[(i, c)] *= d[i];
                    }
                }
                let mut z = faer::Mat::<f64>::zeros(n, b);
                chol.solve_scaled(rhs.as_ref(), z.as_mut(), &d);
                assert!(
                    z == scaled,
                    "{kind:?} b = {b}: fused scaling is not bit-identical"
                );
                if b == 1 {
                    let mut v: Vec<f64> = (0..n).map(|i| rhs[(i, 0)]).collect();
                    chol.solve_vec_in_place(&mut v);
                    assert!((0..n).all(|i| (v[i] - y[(i, 0)]).abs() < 1e-12 * scale));
                }
            }
        }
        assert!(CholeskyPattern::with_kind(&a, "t", FactorKind::Supernodal)
            .unwrap()
            .is_supernodal());
    }
}
