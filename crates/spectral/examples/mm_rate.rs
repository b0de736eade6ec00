//! Rates of the block Gram–Schmidt products (`QᵀW`, `W - QC`) on Lanczos shapes: faer's matmul
//! against `bodymark_spectral::skinny`. `cargo run --release --example mm_rate -p bodymark-spectral`.
use bodymark_spectral::skinny;
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};

mod common;
use common::cpu_time;

fn rate(fl: f64, reps: usize, mut f: impl FnMut()) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        let t = cpu_time();
        for _ in 0..reps {
            f();
        }
        best = best.min((cpu_time() - t) / reps as f64);
    }
    fl / best / 1e9
}

fn main() {
    restart_rate();
    let n = 7000;
    for &(kc, b) in &[
        (100usize, 8usize),
        (216, 6),
        (216, 8),
        (216, 10),
        (216, 12),
        (216, 16),
        (216, 32),
    ] {
        let q = Mat::<f64>::from_fn(n, kc, |i, j| ((i * 7 + j * 13) % 17) as f64);
        let mut w = Mat::<f64>::from_fn(n, b, |i, j| ((i * 3 + j) % 11) as f64);
        let mut c = Mat::<f64>::zeros(kc, b);
        let reps = (800 / b).max(1);
        let fl = 2.0 * n as f64 * kc as f64 * b as f64;
        let f1 = rate(fl, reps, || {
            matmul(
                c.as_mut(),
                Accum::Replace,
                q.transpose(),
                w.as_ref(),
                1.0,
                Par::Seq,
            )
        });
        let f2 = rate(fl, reps, || {
            matmul(
                w.as_mut(),
                Accum::Add,
                q.as_ref(),
                c.as_ref(),
                -1e-9,
                Par::Seq,
            )
        });
        let s1 = rate(fl, reps, || {
            skinny::at_b(q.as_ref(), w.as_ref(), c.as_mut())
        });
        let cc = c.as_ref().to_owned() * 1e-9;
        let s2 = rate(fl, reps, || {
            skinny::sub_a_b(w.as_mut(), q.as_ref(), cc.as_ref())
        });
        println!(
            "k {kc} b {b}: QᵀW faer {f1:.1} skinny {s1:.1} GF/s; W-QC faer {f2:.1} skinny {s2:.1} GF/s"
        );
    }
}

/// The thick-restart product `Q Y` (basis times kept Ritz coefficients) at k = 100 shapes.
fn restart_rate() {
    let n = 7000;
    for &(act, kact) in &[(216usize, 140usize), (216, 100), (100, 60)] {
        let q = Mat::<f64>::from_fn(n, act, |i, j| ((i * 7 + j * 13) % 17) as f64);
        let y = Mat::<f64>::from_fn(act, kact, |i, j| ((i * 3 + j) % 11) as f64);
        let mut out = Mat::<f64>::zeros(n, kact);
        let fl = 2.0 * (n * act * kact) as f64;
        let r = rate(fl, 10, || {
            matmul(
                out.as_mut(),
                Accum::Replace,
                q.as_ref(),
                y.as_ref(),
                1.0,
                Par::Seq,
            )
        });
        println!("restart product {n}x{act}x{kact}: faer {r:.1} GF/s");
    }
}
