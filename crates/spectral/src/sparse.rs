//! Small sparse-matrix helpers shared by the operators and solvers: building the symmetric
//! vertex-adjacency pattern of a mesh, locating entries, and products with dense blocks.
//!
//! Matrices are faer [`SparseColMat<usize, f64>`] in compressed-column form with sorted row
//! indices. Symmetric matrices store **both** triangles.

use faer::reborrow::ReborrowMut;
use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use faer::{MatMut, MatRef};

/// The sparse matrix type of this crate: compressed columns, `usize` indices, `f64` values.
pub type SparseMatrix = SparseColMat<usize, f64>;

/// Symmetric sparsity pattern of the vertex adjacency of `faces` on `n` vertices, diagonal
/// included: column `j` lists `j` and every vertex sharing a face edge with `j`, sorted.
/// Returns `(col_ptr, row_idx)`.
pub(crate) fn adjacency_pattern(n: usize, faces: &[[u32; 3]]) -> (Vec<usize>, Vec<usize>) {
    adjacency_pattern_from_edges(
        n,
        faces.iter().flat_map(|&[a, b, c]| [(a, b), (b, c), (c, a)]),
    )
}

/// Like [`adjacency_pattern`] for an explicit list of undirected edges (duplicates and
/// self-loops allowed; both are folded away).
pub(crate) fn adjacency_pattern_from_edges(
    n: usize,
    edges: impl Iterator<Item = (u32, u32)> + Clone,
) -> (Vec<usize>, Vec<usize>) {
    let mut count = vec![1usize; n]; // diagonal
    for (a, b) in edges.clone() {
        if a != b {
            count[a as usize] += 1;
            count[b as usize] += 1;
        }
    }
    let mut start = vec![0usize; n + 1];
    for j in 0..n {
        start[j + 1] = start[j] + count[j];
    }
    let mut fill = start.clone();
    let mut rows = vec![0usize; start[n]];
    for j in 0..n {
        rows[fill[j]] = j;
        fill[j] += 1;
    }
    for (a, b) in edges {
        if a != b {
            let (a, b) = (a as usize, b as usize);
            rows[fill[a]] = b;
            fill[a] += 1;
            rows[fill[b]] = a;
            fill[b] += 1;
        }
    }
    // Sort and deduplicate each column, compacting in place.
    let mut col_ptr = vec![0usize; n + 1];
    let mut out = 0usize;
    for j in 0..n {
        let seg = &mut rows[start[j]..start[j + 1]];
        seg.sort_unstable();
        let mut last = usize::MAX;
        for k in start[j]..start[j + 1] {
            let r = rows[k];
            if r != last {
                rows[out] = r;
                out += 1;
                last = r;
            }
        }
        col_ptr[j + 1] = out;
    }
    rows.truncate(out);
    (col_ptr, rows)
}

/// Position of entry `(i, j)` in a pattern with sorted columns, or `None`.
#[inline]
pub(crate) fn find(col_ptr: &[usize], row_idx: &[usize], i: usize, j: usize) -> Option<usize> {
    let seg = &row_idx[col_ptr[j]..col_ptr[j + 1]];
    if seg.len() <= 16 {
        seg.iter().position(|&r| r == i).map(|p| p + col_ptr[j])
    } else {
        seg.binary_search(&i).ok().map(|p| p + col_ptr[j])
    }
}

/// Assemble a matrix from a pattern and values.
pub(crate) fn from_parts(
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    val: Vec<f64>,
) -> SparseMatrix {
    // SAFETY-free path: `new_checked` validates the pattern (sorted, in range).
    let symbolic = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
    SparseColMat::new(symbolic, val)
}

/// `y = A·x` for a sparse matrix stored with both triangles (or any square matrix: this is a
/// plain CSC product `y_i = Σ_j A_ij x_j`).
pub fn matvec(a: &SparseMatrix, x: &[f64], y: &mut [f64]) {
    let n = a.ncols();
    assert_eq!(x.len(), n, "matvec: x has the wrong length");
    assert_eq!(y.len(), a.nrows(), "matvec: y has the wrong length");
    y.iter_mut().for_each(|v| *v = 0.0);
    let (sym, val) = a.parts();
    let cp = sym.col_ptr();
    let ri = sym.row_idx();
    for j in 0..n {
        let xj = x[j];
        if xj == 0.0 {
            continue;
        }
        for p in cp[j]..cp[j + 1] {
            y[ri[p]] += val[p] * xj;
        }
    }
}

/// `Y = A·X` for a dense block `X` (`n × b`), written into `Y` (`n × b`). Column-major
/// blocks are processed four columns per pass over `A` (each entry accumulated in the same
/// order as [`matvec`] of its column).
pub fn matmul_dense(a: &SparseMatrix, x: MatRef<'_, f64>, mut y: MatMut<'_, f64>) {
    let n = a.ncols();
    let nr = a.nrows();
    assert_eq!(x.nrows(), n);
    assert_eq!(y.nrows(), nr);
    assert_eq!(x.ncols(), y.ncols());
    let (sym, val) = a.parts();
    let cp = sym.col_ptr();
    let ri = sym.row_idx();
    let nnz = cp[n];
    let (ri, val) = (&ri[..nnz], &val[..nnz]);
    let mut c0 = 0;
    while c0 < x.ncols() {
        let w = if x.ncols() - c0 >= 4 { 4 } else { 1 };
        let xs: Option<Vec<&[f64]>> = (c0..c0 + w)
            .map(|c| x.col(c).try_as_col_major().map(|v| v.as_slice()))
            .collect();
        let ys = y.rb_mut().subcols_mut(c0, w);
        match (w, xs) {
            (4, Some(xs)) if ys.row_stride() == 1 => {
                let [x0, x1, x2, x3] = [xs[0], xs[1], xs[2], xs[3]];
                let (mut y01, mut y23) = ys.split_at_col_mut(2);
                let (mut ya, mut yb) = y01.rb_mut().split_at_col_mut(1);
                let (mut yc, mut yd) = y23.rb_mut().split_at_col_mut(1);
                let col = |m: &mut MatMut<'_, f64>| -> *mut f64 { m.as_ptr_mut() };
                let (p0, p1, p2, p3) = (col(&mut ya), col(&mut yb), col(&mut yc), col(&mut yd));
                assert!(ri.iter().all(|&r| r < nr));
                // SAFETY: the four column pointers are distinct columns of `y` with unit row
                // stride and `nr` rows; every row index is below `nr` (asserted).
                unsafe {
                    for i in 0..nr {
                        *p0.add(i) = 0.0;
                        *p1.add(i) = 0.0;
                        *p2.add(i) = 0.0;
                        *p3.add(i) = 0.0;
                    }
                    for j in 0..n {
                        let xj = [x0[j], x1[j], x2[j], x3[j]];
                        for p in cp[j]..cp[j + 1] {
                            let (r, v) = (*ri.get_unchecked(p), *val.get_unchecked(p));
                            *p0.add(r) += v * xj[0];
                            *p1.add(r) += v * xj[1];
                            *p2.add(r) += v * xj[2];
                            *p3.add(r) += v * xj[3];
                        }
                    }
                }
            }
            _ => {
                // The remaining columns (or strided ones): one `matvec` each.
                let (mut xb, mut yb) = (vec![0.0; n], vec![0.0; nr]);
                for c in c0..c0 + w {
                    xb.iter_mut().enumerate().for_each(|(i, v)| *v = x[(i, c)]);
                    matvec(a, &xb, &mut yb);
                    let mut yc = y.rb_mut().col_mut(c);
                    yb.iter().enumerate().for_each(|(i, v)| yc[i] = *v);
                }
            }
        }
        c0 += w;
    }
}

/// `A ← A + s·diag(d)` in place.
///
/// # Panics
/// If a diagonal entry is missing from the pattern or `d.len() != n`.
pub(crate) fn add_diagonal_in_place(a: &mut SparseMatrix, d: &[f64], s: f64) {
    let n = a.ncols();
    assert_eq!(d.len(), n);
    let diag = diagonal_positions(a);
    let (_, val) = a.parts_mut();
    for j in 0..n {
        val[diag[j]] += s * d[j];
    }
}

/// Positions of the diagonal entries in the value array.
///
/// # Panics
/// If a diagonal entry is missing from the pattern.
pub(crate) fn diagonal_positions(a: &SparseMatrix) -> Vec<usize> {
    let sym = a.symbolic();
    let cp = sym.col_ptr();
    let ri = sym.row_idx();
    (0..a.ncols())
        .map(|j| find(cp, ri, j, j).expect("pattern holds the diagonal"))
        .collect()
}

/// The diagonal of `A`.
pub fn diagonal(a: &SparseMatrix) -> Vec<f64> {
    let pos = diagonal_positions(a);
    let val = a.parts().1;
    pos.into_iter().map(|p| val[p]).collect()
}

/// `Aᵀ == A` up to `tol·max|A|`; used by tests and debug checks.
pub fn is_symmetric(a: &SparseMatrix, tol: f64) -> bool {
    let (sym, val) = a.parts();
    let cp = sym.col_ptr();
    let ri = sym.row_idx();
    let scale = val
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    for j in 0..a.ncols() {
        for p in cp[j]..cp[j + 1] {
            let i = ri[p];
            match find(cp, ri, j, i) {
                Some(q) if (val[q] - val[p]).abs() <= tol * scale => {}
                _ => return false,
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pattern_is_sorted_symmetric_and_has_diagonal() {
        let faces = [[0u32, 1, 2], [0, 2, 3], [3, 2, 0]];
        let (cp, ri) = adjacency_pattern(5, &faces);
        assert_eq!(cp.len(), 6);
        // vertex 0: neighbours 1,2,3 plus itself.
        assert_eq!(&ri[cp[0]..cp[1]], &[0, 1, 2, 3]);
        // isolated vertex 4 keeps its diagonal.
        assert_eq!(&ri[cp[4]..cp[5]], &[4]);
        for j in 0..5 {
            for &i in &ri[cp[j]..cp[j + 1]] {
                assert!(find(&cp, &ri, j, i).is_some());
            }
        }
        assert_eq!(find(&cp, &ri, 1, 3), None);
    }

    #[test]
    fn matvec_matches_dense() {
        let faces = [[0u32, 1, 2], [1, 3, 2]];
        let (cp, ri) = adjacency_pattern(4, &faces);
        let val: Vec<f64> = (0..ri.len()).map(|k| k as f64 + 1.0).collect();
        let a = from_parts(4, cp, ri, val);
        let dense = a.to_dense();
        let x = [1.0, -2.0, 0.5, 3.0];
        let mut y = [0.0; 4];
        matvec(&a, &x, &mut y);
        for i in 0..4 {
            let e: f64 = (0..4).map(|j| dense[(i, j)] * x[j]).sum();
            assert!((e - y[i]).abs() < 1e-12);
        }
        for b in [2usize, 6] {
            let xm = faer::Mat::from_fn(4, b, |i, c| x[i] * (c as f64 + 1.0));
            let mut ym = faer::Mat::from_fn(4, b, |_, _| f64::NAN);
            matmul_dense(&a, xm.as_ref(), ym.as_mut());
            for i in 0..4 {
                for c in 0..b {
                    assert!((ym[(i, c)] - (c as f64 + 1.0) * y[i]).abs() < 1e-12);
                }
            }
        }
    }
}
