//! Dense products of a tall basis with a narrow block, the two shapes of block Gram–Schmidt:
//! `C = QᵀW` and `W -= QC` (`Q` is `n × k`, `W` is `n × b` with `b` small). faer 0.24 runs
//! these at 5–8 GF/s for `b ≤ 16` on one core; these register-tiled loops (the micro-kernel
//! idea of Goto & van de Geijn 2008, "Anatomy of high-performance matrix multiplication", §4,
//! without packing) reach several times that. Results are deterministic for a given machine.

use faer::{Accum, MatMut, MatRef, Par};

/// Whether the AVX2+FMA kernels apply: an x86-64 CPU with both features, and `q` and `w`
/// with unit row stride (column-major); `n = 0` has nothing to do.
#[cfg(target_arch = "x86_64")]
#[inline]
fn simd_applies(n: usize, q_row_stride: isize, w_row_stride: isize) -> bool {
    n > 0
        && q_row_stride == 1
        && w_row_stride == 1
        && std::arch::is_x86_feature_detected!("avx2")
        && std::arch::is_x86_feature_detected!("fma")
}

/// `c = qᵀ w` (`c` is `k × b`, overwritten).
///
/// # Panics
/// On mismatched shapes. Views without unit row stride (and other CPUs) use faer's matmul.
pub fn at_b(q: MatRef<'_, f64>, w: MatRef<'_, f64>, c: MatMut<'_, f64>) {
    let (n, k, b) = (q.nrows(), q.ncols(), w.ncols());
    assert!(w.nrows() == n && c.nrows() == k && c.ncols() == b);
    #[cfg(target_arch = "x86_64")]
    if simd_applies(n, q.row_stride(), w.row_stride()) {
        // SAFETY: the CPU has AVX2 and FMA (checked) and both inputs have unit row stride.
        unsafe { simd::at_b(q, w, c) };
        return;
    }
    faer::linalg::matmul::matmul(c, Accum::Replace, q.transpose(), w, 1.0, Par::Seq);
}

/// `w -= q c` (`c` is `k × b`).
///
/// # Panics
/// On mismatched shapes. Views without unit row stride (and other CPUs) use faer's matmul.
pub fn sub_a_b(w: MatMut<'_, f64>, q: MatRef<'_, f64>, c: MatRef<'_, f64>) {
    let (n, k, b) = (q.nrows(), q.ncols(), w.ncols());
    assert!(w.nrows() == n && c.nrows() == k && c.ncols() == b);
    #[cfg(target_arch = "x86_64")]
    if simd_applies(n, q.row_stride(), w.row_stride()) {
        // SAFETY: the CPU has AVX2 and FMA (checked) and both matrices have unit row stride.
        unsafe { simd::sub_a_b(w, q, c) };
        return;
    }
    faer::linalg::matmul::matmul(w, Accum::Add, q, c, -1.0, Par::Seq);
}

/// `q = w r⁻¹` for an upper triangular `r` (`b × b`, positive diagonal) given by its strict
/// upper part and the reciprocals `inv` of its diagonal: column `c` of `q` is
/// `(w_c - Σ_{j<c} q_j r[j, c]) · inv[c]`. All `b` columns are carried through the substitution
/// four rows at a time (one pass over `w` and `q` instead of `b(b-1)/2` column updates).
///
/// # Panics
/// On mismatched shapes.
pub fn right_solve_upper(w: MatRef<'_, f64>, r: MatRef<'_, f64>, inv: &[f64], q: MatMut<'_, f64>) {
    let (n, b) = (w.nrows(), w.ncols());
    assert!(q.nrows() == n && q.ncols() == b && r.nrows() == b && r.ncols() == b);
    assert_eq!(inv.len(), b);
    #[cfg(target_arch = "x86_64")]
    if simd_applies(n, w.row_stride(), q.row_stride()) {
        macro_rules! go {
            ($($bb:literal)*) => {
                match b {
                    $($bb => {
                        // SAFETY: AVX2 and FMA present (checked), unit row strides.
                        unsafe { simd::right_solve_upper::<$bb>(w, r, inv, q) };
                        return;
                    })*
                    _ => {}
                }
            };
        }
        go!(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16);
    }
    let mut q = q;
    for i in 0..n {
        for c in 0..b {
            let mut x = w[(i, c)];
            for j in 0..c {
                x = (-q[(i, j)]).mul_add(r[(j, c)], x);
            }
            q[(i, c)] = x * inv[c];
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod simd {
    use super::*;
    use std::arch::x86_64::*;

    /// Horizontal sum in a fixed order.
    #[inline(always)]
    unsafe fn hsum(v: __m256d) -> f64 {
        let mut a = [0.0f64; 4];
        _mm256_storeu_pd(a.as_mut_ptr(), v);
        (a[0] + a[2]) + (a[1] + a[3])
    }

    /// One `TJ × 4` tile of `c = qᵀ w`: `TJ` columns of `q` (from `qs`) against 4 columns
    /// of `w`, 4 rows per step; each entry is summed in four lanes, then [`hsum`], then the
    /// tail rows (the same order for every tile shape). The `TJ` `q` vectors stay in registers
    /// while the `w` vectors are loaded one at a time: `4·TJ` accumulators + `TJ` + 1 ≤ 16.
    #[inline(always)]
    unsafe fn at_b_tile<const TJ: usize>(
        qs: [*const f64; TJ],
        ws: [*const f64; 4],
        n: usize,
    ) -> [[f64; 4]; TJ] {
        let nv = n / 4 * 4;
        let mut acc = [[_mm256_setzero_pd(); 4]; TJ];
        let mut i = 0;
        while i < nv {
            let qv: [__m256d; TJ] = std::array::from_fn(|a| _mm256_loadu_pd(qs[a].add(i)));
            for t in 0..4 {
                let wv = _mm256_loadu_pd(ws[t].add(i));
                for a in 0..TJ {
                    acc[a][t] = _mm256_fmadd_pd(qv[a], wv, acc[a][t]);
                }
            }
            i += 4;
        }
        let mut out = [[0.0; 4]; TJ];
        for a in 0..TJ {
            for t in 0..4 {
                let mut s = hsum(acc[a][t]);
                for r in nv..n {
                    s += *qs[a].add(r) * *ws[t].add(r);
                }
                out[a][t] = s;
            }
        }
        out
    }

    /// 3 × 4 tiles of `q` and `w` columns (12 accumulators, 7 loads per 12 FMAs); 1 × 4 tiles
    /// for the last `q` columns, single entries for the last `w` columns.
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn at_b(q: MatRef<'_, f64>, w: MatRef<'_, f64>, mut c: MatMut<'_, f64>) {
        let (n, k, b) = (q.nrows(), q.ncols(), w.ncols());
        let nv = n / 4 * 4;
        let (qp, qcs) = (q.as_ptr(), q.col_stride());
        let (wp, wcs) = (w.as_ptr(), w.col_stride());
        let qcol = |j: usize| qp.offset(j as isize * qcs);
        let wcol = |j: usize| wp.offset(j as isize * wcs);
        let mut c0 = 0;
        while c0 < b {
            let tc = 4.min(b - c0);
            let mut j0 = 0;
            while j0 < k {
                if tc == 4 {
                    let ws = std::array::from_fn(|t| wcol(c0 + t));
                    let (tj, out) = if k - j0 >= 3 {
                        let o = at_b_tile::<3>(std::array::from_fn(|a| qcol(j0 + a)), ws, n);
                        (3, o.to_vec())
                    } else {
                        (1, at_b_tile::<1>([qcol(j0)], ws, n).to_vec())
                    };
                    for (a, row) in out.iter().enumerate() {
                        for t in 0..4 {
                            c[(j0 + a, c0 + t)] = row[t];
                        }
                    }
                    j0 += tj;
                } else {
                    let qa = qcol(j0);
                    for t in 0..tc {
                        let wt = wcol(c0 + t);
                        let mut acc = _mm256_setzero_pd();
                        let mut i = 0;
                        while i < nv {
                            acc = _mm256_fmadd_pd(
                                _mm256_loadu_pd(qa.add(i)),
                                _mm256_loadu_pd(wt.add(i)),
                                acc,
                            );
                            i += 4;
                        }
                        let mut s = hsum(acc);
                        for r in nv..n {
                            s += *qa.add(r) * *wt.add(r);
                        }
                        c[(j0, c0 + t)] = s;
                    }
                    j0 += 1;
                }
            }
            c0 += tc;
        }
    }

    /// 8 rows × 4 columns of `w` per tile, over panels of 256 rows (the `q` panel stays in
    /// cache across the column tiles).
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn sub_a_b(mut w: MatMut<'_, f64>, q: MatRef<'_, f64>, c: MatRef<'_, f64>) {
        const TC: usize = 4;
        let (n, k, b) = (q.nrows(), q.ncols(), w.ncols());
        if k == 0 {
            return;
        }
        // `c` packed row-major: cp[j * b + t] = c[j, t].
        let cp: Vec<f64> = (0..k)
            .flat_map(|j| (0..b).map(move |t| c[(j, t)]))
            .collect();
        let (qp, qcs) = (q.as_ptr(), q.col_stride());
        let (wp, wcs) = (w.as_ptr_mut(), w.col_stride());
        const PANEL: usize = 256;
        let mut p0 = 0;
        while p0 < n {
            let p1 = (p0 + PANEL).min(n);
            let mut c0 = 0;
            while c0 < b {
                let tc = TC.min(b - c0);
                let mut i = p0;
                while i < p1 {
                    let rows = 8.min(p1 - i);
                    if rows == 8 && tc == TC {
                        let mut acc = [[_mm256_setzero_pd(); 2]; TC];
                        for j in 0..k {
                            let qj = qp.offset(j as isize * qcs).add(i);
                            let cj = cp.as_ptr().add(j * b + c0);
                            let q0 = _mm256_loadu_pd(qj);
                            let q1 = _mm256_loadu_pd(qj.add(4));
                            for t in 0..TC {
                                let cv = _mm256_set1_pd(*cj.add(t));
                                acc[t][0] = _mm256_fmadd_pd(q0, cv, acc[t][0]);
                                acc[t][1] = _mm256_fmadd_pd(q1, cv, acc[t][1]);
                            }
                        }
                        for t in 0..TC {
                            let wt = wp.offset((c0 + t) as isize * wcs).add(i);
                            _mm256_storeu_pd(wt, _mm256_sub_pd(_mm256_loadu_pd(wt), acc[t][0]));
                            _mm256_storeu_pd(
                                wt.add(4),
                                _mm256_sub_pd(_mm256_loadu_pd(wt.add(4)), acc[t][1]),
                            );
                        }
                    } else if rows == 8 {
                        for t in 0..tc {
                            let mut acc = [_mm256_setzero_pd(); 2];
                            for j in 0..k {
                                let qj = qp.offset(j as isize * qcs).add(i);
                                let cv = _mm256_set1_pd(cp[j * b + c0 + t]);
                                acc[0] = _mm256_fmadd_pd(_mm256_loadu_pd(qj), cv, acc[0]);
                                acc[1] = _mm256_fmadd_pd(_mm256_loadu_pd(qj.add(4)), cv, acc[1]);
                            }
                            let wt = wp.offset((c0 + t) as isize * wcs).add(i);
                            _mm256_storeu_pd(wt, _mm256_sub_pd(_mm256_loadu_pd(wt), acc[0]));
                            _mm256_storeu_pd(
                                wt.add(4),
                                _mm256_sub_pd(_mm256_loadu_pd(wt.add(4)), acc[1]),
                            );
                        }
                    } else {
                        for t in 0..tc {
                            let wt = wp.offset((c0 + t) as isize * wcs);
                            for r in i..i + rows {
                                let mut s = 0.0f64;
                                for j in 0..k {
                                    s += *qp.offset(j as isize * qcs).add(r) * cp[j * b + c0 + t];
                                }
                                *wt.add(r) -= s;
                            }
                        }
                    }
                    i += rows;
                }
                c0 += tc;
            }
            p0 = p1;
        }
        let _ = &mut w;
    }

    /// [`super::right_solve_upper`] for `B` columns, four rows per step in `B` registers.
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn right_solve_upper<const B: usize>(
        w: MatRef<'_, f64>,
        r: MatRef<'_, f64>,
        inv: &[f64],
        q: MatMut<'_, f64>,
    ) {
        let n = w.nrows();
        let nv = n / 4 * 4;
        let rr: [[f64; B]; B] = std::array::from_fn(|j| std::array::from_fn(|c| r[(j, c)]));
        let (wp, wcs) = (w.as_ptr(), w.col_stride());
        let (qp, qcs) = (q.as_ptr_mut(), q.col_stride());
        let mut i = 0;
        while i < nv {
            let mut x: [__m256d; B] =
                std::array::from_fn(|c| _mm256_loadu_pd(wp.offset(c as isize * wcs).add(i)));
            for c in 0..B {
                for j in 0..c {
                    x[c] = _mm256_fnmadd_pd(x[j], _mm256_set1_pd(rr[j][c]), x[c]);
                }
                x[c] = _mm256_mul_pd(x[c], _mm256_set1_pd(inv[c]));
                _mm256_storeu_pd(qp.offset(c as isize * qcs).add(i), x[c]);
            }
            i += 4;
        }
        for i in nv..n {
            let mut x = [0.0f64; B];
            for c in 0..B {
                let mut v = *wp.offset(c as isize * wcs).add(i);
                for j in 0..c {
                    v = (-x[j]).mul_add(rr[j][c], v);
                }
                x[c] = v * inv[c];
                *qp.offset(c as isize * qcs).add(i) = x[c];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::linalg::matmul::matmul;
    use faer::Mat;

    #[test]
    fn products_match_faer_on_odd_shapes() {
        for &(n, k, b) in &[
            (1usize, 1usize, 1usize),
            (37, 5, 3),
            (300, 23, 8),
            (1001, 40, 13),
            (64, 8, 16),
        ] {
            let q = Mat::<f64>::from_fn(n, k, |i, j| ((i * 7 + j * 13) % 17) as f64 / 17.0 - 0.5);
            let w0 = Mat::<f64>::from_fn(n, b, |i, j| ((i * 3 + j * 5) % 11) as f64 / 11.0 - 0.5);
            let mut c = Mat::<f64>::zeros(k, b);
            at_b(q.as_ref(), w0.as_ref(), c.as_mut());
            let mut c_ref = Mat::<f64>::zeros(k, b);
            matmul(
                c_ref.as_mut(),
                Accum::Replace,
                q.transpose(),
                w0.as_ref(),
                1.0,
                Par::Seq,
            );
            assert!(
                (&c - &c_ref).norm_max() < 1e-12 * n as f64,
                "QᵀW {n}×{k}×{b}"
            );
            let mut w = w0.clone();
            sub_a_b(w.as_mut(), q.as_ref(), c.as_ref());
            let mut w_ref = w0.clone();
            matmul(
                w_ref.as_mut(),
                Accum::Add,
                q.as_ref(),
                c_ref.as_ref(),
                -1.0,
                Par::Seq,
            );
            assert!(
                (&w - &w_ref).norm_max() < 1e-12 * n as f64,
                "W - QC {n}×{k}×{b}"
            );
        }
        // q = w r⁻¹ against the scalar definition.
        for &(n, b) in &[(1usize, 1usize), (37, 5), (1001, 8), (64, 16), (30, 17)] {
            let w = Mat::<f64>::from_fn(n, b, |i, j| ((i * 3 + j * 5) % 11) as f64 / 11.0 - 0.5);
            let r = Mat::<f64>::from_fn(b, b, |i, j| {
                if i == j {
                    1.0 + 0.1 * i as f64
                } else if i < j {
                    0.01 * (i + 2 * j) as f64
                } else {
                    0.0
                }
            });
            let inv: Vec<f64> = (0..b).map(|c| 1.0 / r[(c, c)]).collect();
            let mut q = Mat::<f64>::zeros(n, b);
            right_solve_upper(w.as_ref(), r.as_ref(), &inv, q.as_mut());
            let back = &q * &r;
            assert!((&back - &w).norm_max() < 1e-12, "W R⁻¹ {n}×{b}");
        }
        // Views with a column stride larger than the number of rows.
        let big = Mat::<f64>::from_fn(50, 30, |i, j| (i as f64 - j as f64) / 50.0);
        let (q, w) = (
            big.as_ref().submatrix(3, 0, 40, 10),
            big.as_ref().submatrix(3, 20, 40, 4),
        );
        let mut c = Mat::<f64>::zeros(10, 4);
        at_b(q, w, c.as_mut());
        let mut c_ref = Mat::<f64>::zeros(10, 4);
        matmul(
            c_ref.as_mut(),
            Accum::Replace,
            q.transpose(),
            w,
            1.0,
            Par::Seq,
        );
        assert!((&c - &c_ref).norm_max() < 1e-12);
    }
}
