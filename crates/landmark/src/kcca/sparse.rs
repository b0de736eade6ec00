//! Sparse coding and the (supervised) bag-of-features dictionary of paper 001 §4.1.2.
//!
//! A body's local descriptors `P` (one unit-length SI-HKS row per vertex) are coded against a
//! dictionary `D` of `ν` unit atoms by the lasso `z*(p) = argmin_z |p − Dz|² + λ|z|₁`; the
//! body's bag of features is the area-weighted pooling `f = Σ_j h_j z*(p_j)`. The dictionary is
//! learned without supervision first (Mairal, Bach, Ponce & Sapiro 2010) and then, as paper
//! 001 does after Litman, Bronstein, Bronstein & Castellani 2014 ("Supervised learning of
//! bag-of-features shape descriptors using sparse coding"), by stochastic gradient descent of
//! the triplet hinge loss of Eq. (3) through the lasso (the implicit gradient of Mairal, Bach
//! & Ponce 2012, "Task-driven dictionary learning", Prop. 1).

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

/// A dictionary of `atoms` unit-norm columns of length `dims`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Dictionary {
    /// Descriptor length.
    pub dims: usize,
    /// Number of atoms `ν`.
    pub atoms: usize,
    /// Atom `k` is `data[k*dims .. (k+1)*dims]`.
    pub data: Vec<f64>,
}

/// The lasso's reusable pieces for one dictionary: its Gram matrix `DᵀD`.
pub struct Coder<'d> {
    dict: &'d Dictionary,
    gram: Vec<f64>,
    /// The lasso weight λ.
    pub lambda: f64,
}

/// Soft threshold.
fn shrink(x: f64, t: f64) -> f64 {
    if x > t {
        x - t
    } else if x < -t {
        x + t
    } else {
        0.0
    }
}

impl Dictionary {
    /// Atom `k`.
    pub fn atom(&self, k: usize) -> &[f64] {
        &self.data[k * self.dims..(k + 1) * self.dims]
    }

    /// `ν` atoms drawn from `samples` without replacement (seeded), normalised; atoms beyond
    /// the number of distinct samples are random unit vectors.
    pub fn from_samples(samples: &[&[f64]], atoms: usize, dims: usize, seed: u64) -> Dictionary {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut idx: Vec<usize> = (0..samples.len()).collect();
        idx.shuffle(&mut rng);
        let mut data = Vec::with_capacity(atoms * dims);
        for k in 0..atoms {
            let v: Vec<f64> = match idx.get(k) {
                Some(&i) => samples[i].to_vec(),
                None => (0..dims).map(|_| rng.random_range(-1.0..1.0)).collect(),
            };
            data.extend(v);
        }
        let mut d = Dictionary { dims, atoms, data };
        d.normalise(&mut rng, samples);
        d
    }

    /// Make every atom unit length; an atom of (near) zero length is replaced by a random
    /// sample.
    fn normalise(&mut self, rng: &mut rand_chacha::ChaCha8Rng, samples: &[&[f64]]) {
        for k in 0..self.atoms {
            let a = &mut self.data[k * self.dims..(k + 1) * self.dims];
            let mut n = a.iter().map(|x| x * x).sum::<f64>().sqrt();
            if n < 1e-9 && !samples.is_empty() {
                a.copy_from_slice(samples[rng.random_range(0..samples.len())]);
                n = a.iter().map(|x| x * x).sum::<f64>().sqrt();
            }
            if n > 1e-12 {
                a.iter_mut().for_each(|x| *x /= n);
            }
        }
    }

    /// A coder for this dictionary.
    pub fn coder(&self, lambda: f64) -> Coder<'_> {
        let n = self.atoms;
        let mut gram = vec![0.0; n * n];
        for i in 0..n {
            for j in i..n {
                let v: f64 = self
                    .atom(i)
                    .iter()
                    .zip(self.atom(j))
                    .map(|(a, b)| a * b)
                    .sum();
                gram[i * n + j] = v;
                gram[j * n + i] = v;
            }
        }
        Coder {
            dict: self,
            gram,
            lambda,
        }
    }

    /// `D z`.
    pub fn reconstruct(&self, z: &[f64]) -> Vec<f64> {
        let mut x = vec![0.0; self.dims];
        for (k, &zk) in z.iter().enumerate() {
            if zk != 0.0 {
                for (xi, a) in x.iter_mut().zip(self.atom(k)) {
                    *xi += zk * a;
                }
            }
        }
        x
    }
}

impl Coder<'_> {
    /// The lasso code of `x`: `argmin_z |x − Dz|² + λ|z|₁`, exactly, by the homotopy (LARS-lasso)
    /// path on the Gram matrix (Efron, Hastie, Johnstone & Tibshirani 2004, "Least angle
    /// regression", §3.1 with the lasso modification; the solver SPAMS uses for [LBBC14]):
    /// from `z = 0` the active set grows (and shrinks where a coefficient crosses zero) while
    /// the active correlations fall to `λ/2`. A few cyclic coordinate-descent sweeps polish
    /// the result (and finish it should the path stop early on a degenerate dictionary).
    pub fn code(&self, x: &[f64]) -> Vec<f64> {
        let n = self.dict.atoms;
        let lam = 0.5 * self.lambda;
        let c0: Vec<f64> = (0..n)
            .map(|k| self.dict.atom(k).iter().zip(x).map(|(a, b)| a * b).sum())
            .collect();
        let mut z = vec![0.0; n];
        // r = Dᵀx − G z: the correlations with the residual.
        let mut r = c0.clone();
        let (mut j0, mut cmax) = (0usize, 0.0f64);
        for (k, v) in r.iter().enumerate() {
            if v.abs() > cmax {
                cmax = v.abs();
                j0 = k;
            }
        }
        if cmax <= lam {
            return z;
        }
        let mut active: Vec<usize> = vec![j0];
        let mut sign: Vec<f64> = vec![r[j0].signum()];
        let mut c = cmax;
        for _ in 0..4 * n {
            let k = active.len();
            let mut g = vec![0.0; k * k];
            for (p, &i) in active.iter().enumerate() {
                for (q, &jj) in active.iter().enumerate() {
                    g[p * k + q] = self.gram[i * n + jj];
                }
            }
            let mut w = sign.clone();
            if solve_spd(&mut g, &mut w, k).is_none() {
                break;
            }
            // The correlations change at rate a = G[:, A] w.
            let a: Vec<f64> = (0..n)
                .map(|m| {
                    active
                        .iter()
                        .zip(&w)
                        .map(|(&i, wi)| self.gram[m * n + i] * wi)
                        .sum()
                })
                .collect();
            let mut gamma = c - lam;
            let mut event: Option<(bool, usize)> = None; // (joins, index)
            for m in 0..n {
                if active.contains(&m) {
                    continue;
                }
                for (num, den) in [(c - r[m], 1.0 - a[m]), (c + r[m], 1.0 + a[m])] {
                    if den > 1e-12 {
                        let gm = num / den;
                        if gm > 1e-14 && gm < gamma {
                            gamma = gm;
                            event = Some((true, m));
                        }
                    }
                }
            }
            for (p, &i) in active.iter().enumerate() {
                if w[p] != 0.0 {
                    let gm = -z[i] / w[p];
                    if gm > 1e-14 && gm < gamma {
                        gamma = gm;
                        event = Some((false, p));
                    }
                }
            }
            for (p, &i) in active.iter().enumerate() {
                z[i] += gamma * w[p];
            }
            for m in 0..n {
                r[m] -= gamma * a[m];
            }
            c -= gamma;
            match event {
                None => break,
                Some((true, m)) => {
                    active.push(m);
                    sign.push(r[m].signum());
                }
                Some((false, p)) => {
                    z[active[p]] = 0.0;
                    active.remove(p);
                    sign.remove(p);
                    if active.is_empty() {
                        break;
                    }
                }
            }
        }
        self.polish(&mut z, &c0, 20);
        z
    }

    /// Cyclic coordinate-descent sweeps of the lasso from `z` (Friedman, Hastie & Tibshirani
    /// 2010, §2.2), `c0 = Dᵀx`, until no coordinate moves by more than `1e-12`.
    fn polish(&self, z: &mut [f64], c0: &[f64], sweeps: usize) {
        let n = self.dict.atoms;
        let t = 0.5 * self.lambda;
        let mut r: Vec<f64> = (0..n)
            .map(|m| c0[m] - (0..n).map(|i| self.gram[m * n + i] * z[i]).sum::<f64>())
            .collect();
        for _ in 0..sweeps {
            let mut moved: f64 = 0.0;
            for j in 0..n {
                let g = self.gram[j * n + j];
                if g <= 0.0 {
                    continue;
                }
                let new = shrink(r[j] + g * z[j], t) / g;
                let delta = new - z[j];
                if delta != 0.0 {
                    z[j] = new;
                    let row = &self.gram[j * n..(j + 1) * n];
                    for (rk, gk) in r.iter_mut().zip(row) {
                        *rk -= gk * delta;
                    }
                    moved = moved.max(delta.abs());
                }
            }
            if moved < 1e-12 {
                break;
            }
        }
    }

    /// The lasso objective `|x − Dz|² + λ|z|₁`.
    pub fn objective(&self, x: &[f64], z: &[f64]) -> f64 {
        let dz = self.dict.reconstruct(z);
        let e: f64 = dz.iter().zip(x).map(|(a, b)| (a - b) * (a - b)).sum();
        e + self.lambda * z.iter().map(|v| v.abs()).sum::<f64>()
    }

    /// The pooled code `f = Σ_j h_j z*(x_j)` of rows `xs` with weights `h`.
    pub fn pool(&self, xs: &[&[f64]], h: &[f64]) -> Vec<f64> {
        let codes: Vec<Vec<f64>> = xs.iter().map(|x| self.code(x)).collect();
        pool(&codes, h, self.dict.atoms)
    }
}

/// The area-pooled bag of features `f = Σ_j h_j z_j` of codes `z_j` (`atoms` long) with weights
/// `h` (paper 001 §4.1.2).
pub fn pool<Z: AsRef<[f64]>>(codes: &[Z], h: &[f64], atoms: usize) -> Vec<f64> {
    let mut f = vec![0.0; atoms];
    for (z, &w) in codes.iter().zip(h) {
        for (fk, zk) in f.iter_mut().zip(z.as_ref()) {
            *fk += w * zk;
        }
    }
    f
}

/// Unsupervised dictionary learning: alternate lasso codes of every sample and the block
/// coordinate update of the atoms from the sufficient statistics `A = Σzzᵀ`, `B = Σxzᵀ`
/// (Mairal et al. 2010, "Online learning for matrix factorization and sparse coding",
/// Algorithm 2, in batch form), `epochs` times.
pub fn learn(dict: &mut Dictionary, samples: &[&[f64]], lambda: f64, epochs: usize, seed: u64) {
    use rayon::prelude::*;
    let (n, d) = (dict.atoms, dict.dims);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x4c45_4152);
    for _ in 0..epochs {
        let coder = dict.coder(lambda);
        // Sums in fixed chunks, then reduced in order: the same result for any thread count.
        let chunks: Vec<(Vec<f64>, Vec<f64>)> = samples
            .par_chunks(256)
            .map(|chunk| {
                let mut a = vec![0.0; n * n];
                let mut b = vec![0.0; d * n];
                for x in chunk {
                    let z = coder.code(x);
                    let nz: Vec<usize> = (0..n).filter(|&k| z[k] != 0.0).collect();
                    for &i in &nz {
                        for &j in &nz {
                            a[i * n + j] += z[i] * z[j];
                        }
                        for (r, xr) in x.iter().enumerate() {
                            b[i * d + r] += xr * z[i];
                        }
                    }
                }
                (a, b)
            })
            .collect();
        let mut a = vec![0.0; n * n];
        let mut b = vec![0.0; d * n];
        for (ca, cb) in chunks {
            a.iter_mut().zip(ca).for_each(|(x, y)| *x += y);
            b.iter_mut().zip(cb).for_each(|(x, y)| *x += y);
        }
        for j in 0..n {
            let ajj = a[j * n + j];
            if ajj < 1e-12 {
                // An unused atom takes a random sample.
                let s = samples[rng.random_range(0..samples.len())];
                dict.data[j * d..(j + 1) * d].copy_from_slice(s);
            } else {
                // u_j = (b_j − D a_j) / A_jj + d_j
                let mut u: Vec<f64> = (0..d).map(|r| b[j * d + r]).collect();
                for k in 0..n {
                    let akj = a[k * n + j];
                    if akj != 0.0 {
                        for (ur, dk) in u.iter_mut().zip(&dict.data[k * d..(k + 1) * d]) {
                            *ur -= dk * akj;
                        }
                    }
                }
                for (dj, ur) in dict.data[j * d..(j + 1) * d].iter_mut().zip(&u) {
                    *dj += ur / ajj;
                }
            }
        }
        dict.normalise(&mut rng, samples);
    }
}

/// One body for supervised dictionary learning: a subsample of its descriptor rows and their
/// normalised area weights.
pub struct Bag {
    /// Descriptor rows.
    pub rows: Vec<Vec<f64>>,
    /// Area weights (summing to 1).
    pub weights: Vec<f64>,
}

/// A training triplet of bags: anchor, positive (the same subject in another pose) and
/// negative (another subject).
pub type Triplet = (usize, usize, usize);

/// The parameters of the triplet loss of paper 001 Eq. (3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TripletLoss {
    /// Trade-off `α` between the positive term and the hinge.
    pub alpha: f64,
    /// Margin `μ`.
    pub margin: f64,
}

fn l1(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum()
}

fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

impl TripletLoss {
    /// `ℓ = α|f − f₊|₁ + (1 − α) max(0, μ + |f − f₊|₁ − |f − f₋|₁)` and its gradients with
    /// respect to `f`, `f₊`, `f₋`.
    pub fn eval(&self, f: &[f64], fp: &[f64], fm: &[f64]) -> (f64, [Vec<f64>; 3]) {
        let lp = l1(f, fp);
        let lm = l1(f, fm);
        let hinge = self.margin + lp - lm;
        let active = hinge > 0.0;
        let loss = self.alpha * lp + (1.0 - self.alpha) * hinge.max(0.0);
        let sp: Vec<f64> = f.iter().zip(fp).map(|(a, b)| sign(a - b)).collect();
        let sm: Vec<f64> = f.iter().zip(fm).map(|(a, b)| sign(a - b)).collect();
        let h = if active { 1.0 - self.alpha } else { 0.0 };
        let gf = sp
            .iter()
            .zip(&sm)
            .map(|(p, m)| self.alpha * p + h * (p - m))
            .collect();
        let gp = sp.iter().map(|p| -(self.alpha + h) * p).collect();
        let gm = sm.iter().map(|m| h * m).collect();
        (loss, [gf, gp, gm])
    }
}

/// The mean triplet loss of `triplets` under `dict`.
pub fn mean_loss(
    dict: &Dictionary,
    lambda: f64,
    bags: &[Bag],
    triplets: &[Triplet],
    loss: &TripletLoss,
) -> f64 {
    let coder = dict.coder(lambda);
    let f: Vec<Vec<f64>> = bags
        .iter()
        .map(|b| {
            coder.pool(
                &b.rows.iter().map(Vec::as_slice).collect::<Vec<_>>(),
                &b.weights,
            )
        })
        .collect();
    let total: f64 = triplets
        .iter()
        .map(|&(a, p, m)| loss.eval(&f[a], &f[p], &f[m]).0)
        .sum();
    total / triplets.len().max(1) as f64
}

/// Solve the small SPD system `G x = b` (Cholesky; `None` when not positive definite).
fn solve_spd(g: &mut [f64], b: &mut [f64], n: usize) -> Option<()> {
    for j in 0..n {
        let mut d = g[j * n + j];
        for k in 0..j {
            d -= g[j * n + k] * g[j * n + k];
        }
        if d <= 1e-14 {
            return None;
        }
        let d = d.sqrt();
        g[j * n + j] = d;
        for i in j + 1..n {
            let mut v = g[i * n + j];
            for k in 0..j {
                v -= g[i * n + k] * g[j * n + k];
            }
            g[i * n + j] = v / d;
        }
    }
    for i in 0..n {
        let mut v = b[i];
        for k in 0..i {
            v -= g[i * n + k] * b[k];
        }
        b[i] = v / g[i * n + i];
    }
    for i in (0..n).rev() {
        let mut v = b[i];
        for k in i + 1..n {
            v -= g[k * n + i] * b[k];
        }
        b[i] = v / g[i * n + i];
    }
    Some(())
}

/// Supervised dictionary learning (paper 001 Eq. (3)): `epochs` passes of stochastic gradient
/// descent over the triplets (seeded order), step `rate / (1 + pass)`, atoms renormalised
/// after each step. The gradient of the loss through the lasso codes is Mairal et al. 2012,
/// Prop. 1: with `Λ` the active set of code `z` of row `x` and `β_Λ = (D_ΛᵀD_Λ)⁻¹ ∂ℓ/∂z_Λ`,
/// `∂ℓ/∂D = −Dβzᵀ + (x − Dz)βᵀ`. Returns the mean loss before training and after each pass.
#[allow(clippy::too_many_arguments)]
pub fn supervise(
    dict: &mut Dictionary,
    lambda: f64,
    bags: &[Bag],
    triplets: &[Triplet],
    loss: &TripletLoss,
    epochs: usize,
    rate: f64,
    seed: u64,
) -> Vec<f64> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x5342_4f46);
    let mut history = vec![mean_loss(dict, lambda, bags, triplets, loss)];
    let (na, d) = (dict.atoms, dict.dims);
    let mut order: Vec<usize> = (0..triplets.len()).collect();
    let empty: Vec<&[f64]> = Vec::new();
    for pass in 0..epochs {
        order.shuffle(&mut rng);
        let step = rate / (1.0 + pass as f64);
        for &t in &order {
            let (a, p, m) = triplets[t];
            let coder = dict.coder(lambda);
            let codes: Vec<Vec<Vec<f64>>> = [a, p, m]
                .iter()
                .map(|&b| bags[b].rows.iter().map(|x| coder.code(x)).collect())
                .collect();
            let pooled: Vec<Vec<f64>> = codes
                .iter()
                .zip([a, p, m])
                .map(|(zs, b)| pool(zs, &bags[b].weights, na))
                .collect();
            let (_, grads) = loss.eval(&pooled[0], &pooled[1], &pooled[2]);
            let mut gd = vec![0.0; na * d];
            for (slot, &b) in [a, p, m].iter().enumerate() {
                for (j, z) in codes[slot].iter().enumerate() {
                    let act: Vec<usize> = (0..na).filter(|&k| z[k] != 0.0).collect();
                    if act.is_empty() {
                        continue;
                    }
                    let w = bags[b].weights[j];
                    let k = act.len();
                    let mut g = vec![0.0; k * k];
                    for (r, &i) in act.iter().enumerate() {
                        for (c, &jj) in act.iter().enumerate() {
                            g[r * k + c] = coder.gram[i * na + jj];
                        }
                    }
                    let mut beta: Vec<f64> = act.iter().map(|&i| w * grads[slot][i]).collect();
                    if solve_spd(&mut g, &mut beta, k).is_none() {
                        continue;
                    }
                    let x = &bags[b].rows[j];
                    let dz = dict.reconstruct(z);
                    let mut dbeta = vec![0.0; d];
                    for (r, &i) in act.iter().enumerate() {
                        for (q, v) in dbeta.iter_mut().zip(dict.atom(i)) {
                            *q += beta[r] * v;
                        }
                    }
                    // −Dβ zᵀ on the active columns of z, (x − Dz) βᵀ on the active set.
                    for (r, &i) in act.iter().enumerate() {
                        for q in 0..d {
                            gd[i * d + q] += -dbeta[q] * z[i] + (x[q] - dz[q]) * beta[r];
                        }
                    }
                }
            }
            for (v, g) in dict.data.iter_mut().zip(&gd) {
                *v -= step * g;
            }
            dict.normalise(&mut rng, &empty);
        }
        history.push(mean_loss(dict, lambda, bags, triplets, loss));
    }
    history
}

#[cfg(test)]
mod tests {
    use super::*;

    fn random_dict(atoms: usize, dims: usize, seed: u64) -> Dictionary {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let rows: Vec<Vec<f64>> = (0..atoms)
            .map(|_| (0..dims).map(|_| rng.random_range(-1.0..1.0)).collect())
            .collect();
        let refs: Vec<&[f64]> = rows.iter().map(Vec::as_slice).collect();
        Dictionary::from_samples(&refs, atoms, dims, 0)
    }

    /// The lasso by enumeration: for every sign pattern `s ∈ {−1, 0, 1}^ν` the stationary
    /// point `z_Λ = G_Λ⁻¹(D_Λᵀx − λ s_Λ / 2)`, kept when its signs agree with `s`; the
    /// smallest objective among them is the (convex problem's) minimum.
    fn lasso_by_enumeration(d: &Dictionary, x: &[f64], lambda: f64) -> Vec<f64> {
        let n = d.atoms;
        let coder = d.coder(lambda);
        let mut best = (coder.objective(x, &vec![0.0; n]), vec![0.0; n]);
        for code in 0..3usize.pow(n as u32) {
            let mut s = vec![0i32; n];
            let mut c = code;
            for v in s.iter_mut() {
                *v = (c % 3) as i32 - 1;
                c /= 3;
            }
            let act: Vec<usize> = (0..n).filter(|&k| s[k] != 0).collect();
            if act.is_empty() {
                continue;
            }
            let k = act.len();
            let mut g = vec![0.0; k * k];
            for (r, &i) in act.iter().enumerate() {
                for (q, &j) in act.iter().enumerate() {
                    g[r * k + q] = coder.gram[i * n + j];
                }
            }
            let mut b: Vec<f64> = act
                .iter()
                .map(|&i| {
                    d.atom(i).iter().zip(x).map(|(a, b)| a * b).sum::<f64>()
                        - 0.5 * lambda * s[i] as f64
                })
                .collect();
            if solve_spd(&mut g, &mut b, k).is_none() {
                continue;
            }
            if act.iter().zip(&b).any(|(&i, &v)| v * s[i] as f64 <= 0.0) {
                continue;
            }
            let mut z = vec![0.0; n];
            for (&i, &v) in act.iter().zip(&b) {
                z[i] = v;
            }
            let o = coder.objective(x, &z);
            if o < best.0 {
                best = (o, z);
            }
        }
        best.1
    }

    #[test]
    fn lasso_matches_the_direct_solution() {
        let d = random_dict(6, 4, 11);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
        for lambda in [0.05, 0.25, 1.0] {
            for _ in 0..20 {
                let x: Vec<f64> = (0..4).map(|_| rng.random_range(-1.0..1.0)).collect();
                let z = d.coder(lambda).code(&x);
                let r = lasso_by_enumeration(&d, &x, lambda);
                for (a, b) in z.iter().zip(&r) {
                    assert!((a - b).abs() < 1e-6, "λ {lambda}: {z:?} vs {r:?}");
                }
            }
        }
        // A large λ codes everything as zero; λ = 0 on an orthonormal dictionary is exact.
        let x = [0.3, -0.2, 0.1, 0.4];
        assert!(d.coder(100.0).code(&x).iter().all(|v| *v == 0.0));
        let eye = Dictionary {
            dims: 4,
            atoms: 4,
            data: (0..16)
                .map(|i| if i % 5 == 0 { 1.0 } else { 0.0 })
                .collect(),
        };
        let z = eye.coder(0.0).code(&x);
        assert!(z.iter().zip(&x).all(|(a, b)| (a - b).abs() < 1e-12));
    }

    #[test]
    fn unsupervised_learning_lowers_the_coding_objective() {
        // Samples are sparse combinations of 3 hidden atoms.
        let hidden = random_dict(3, 5, 21);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(22);
        let rows: Vec<Vec<f64>> = (0..300)
            .map(|_| {
                let mut z = vec![0.0; 3];
                z[rng.random_range(0..3)] = rng.random_range(0.5..1.5);
                hidden.reconstruct(&z)
            })
            .collect();
        let refs: Vec<&[f64]> = rows.iter().map(Vec::as_slice).collect();
        let mut d = random_dict(3, 5, 23);
        let obj = |d: &Dictionary| {
            let c = d.coder(0.05);
            refs.iter().map(|x| c.objective(x, &c.code(x))).sum::<f64>()
        };
        let before = obj(&d);
        learn(&mut d, &refs, 0.05, 10, 1);
        let after = obj(&d);
        assert!(after < 0.5 * before, "{before} -> {after}");
    }

    #[test]
    fn supervision_lowers_the_triplet_loss() {
        // Two "subjects": bags whose rows come from subject-specific mixtures; the positive is
        // the same subject's other bag. An unsupervised dictionary does not separate them.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(31);
        let centres: [Vec<f64>; 2] = [vec![1.0, 0.2, 0.0, 0.1], vec![0.9, 0.3, 0.2, 0.0]];
        let bags: Vec<Bag> = (0..8)
            .map(|i| {
                let c = &centres[i % 2];
                let rows: Vec<Vec<f64>> = (0..30)
                    .map(|_| {
                        let mut r: Vec<f64> = c
                            .iter()
                            .map(|v| v + rng.random_range(-0.15..0.15))
                            .collect();
                        let n = r.iter().map(|x| x * x).sum::<f64>().sqrt();
                        r.iter_mut().for_each(|x| *x /= n);
                        r
                    })
                    .collect();
                Bag {
                    weights: vec![1.0 / 30.0; 30],
                    rows,
                }
            })
            .collect();
        let triplets: Vec<Triplet> = (0..8).map(|i| (i, (i + 2) % 8, (i + 1) % 8)).collect();
        let loss = TripletLoss {
            alpha: 0.5,
            margin: 0.2,
        };
        let all: Vec<&[f64]> = bags
            .iter()
            .flat_map(|b| b.rows.iter().map(Vec::as_slice))
            .collect();
        let mut d = Dictionary::from_samples(&all, 6, 4, 5);
        learn(&mut d, &all, 0.05, 5, 5);
        let history = supervise(&mut d, 0.05, &bags, &triplets, &loss, 20, 0.5, 7);
        let (first, last) = (history[0], *history.last().unwrap());
        assert!(last < 0.8 * first, "{history:?}");
    }
}
