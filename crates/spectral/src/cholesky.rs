//! An owned sparse Cholesky factorisation on faer 0.24, always run with `Par::Seq`.
//!
//! faer's high-level `Llt` uses the global parallelism, which makes sparse work 5–6× slower on
//! two cores; this wrapper calls the low-level API with sequential parallelism and keeps the
//! symbolic analysis (AMD ordering, elimination tree, supernodes) shareable, so matrices with
//! the same pattern (for example `L + H` for many diagonal `H`) are refactored numerically only.

use crate::sparse::SparseMatrix;
use crate::{Error, Result};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LltRef, SymbolicCholesky,
    SymmetricOrdering,
};
use faer::sparse::linalg::SupernodalThreshold;
use faer::{Conj, MatMut, Par, Side};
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
        Ok(CholeskyPattern {
            inner: Arc::new(inner),
        })
    }

    /// Number of stored values of the factor.
    pub fn factor_nnz(&self) -> usize {
        self.inner.len_val()
    }

    /// Whether faer chose (or was told to use) the supernodal layout.
    pub fn is_supernodal(&self) -> bool {
        matches!(
            self.inner.raw(),
            faer::sparse::linalg::cholesky::SymbolicCholeskyRaw::Supernodal(_)
        )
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
    /// # Panics
    /// If `rhs.nrows()` is not the order of the matrix.
    pub fn solve_in_place(&self, rhs: MatMut<'_, f64>) {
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

    /// Solve `A x = b` in place for one right-hand side.
    ///
    /// # Panics
    /// If `rhs.len()` is not the order of the matrix.
    pub fn solve_vec_in_place(&self, rhs: &mut [f64]) {
        let n = rhs.len();
        let view = faer::MatMut::from_column_major_slice_mut(rhs, n, 1);
        self.solve_in_place(view);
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
}
