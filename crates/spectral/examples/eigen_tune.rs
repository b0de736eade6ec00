//! Tuning harness for the eigensolver: `cargo run --release --example eigen_tune -p
//! bodymark-spectral -- [MESH] [K] [BLOCK...]`. Without a mesh, a unit icosphere simplified to
//! 7000 vertices is used; `BLOB=N` instead builds the bumpy sphere of `bodymark bench`
//! simplified to `N` vertices (2048 and 7000 there). Prints time, operator applications and
//! restarts per block size.

use bodymark_mesh::{io, shapes, simplify};
use bodymark_spectral::{eigen, laplacian, mass};
use std::time::Instant;

/// CPU time of this thread in seconds (robust to other load on the machine).
mod common;
use common::cpu_time;

fn main() {
    faer::set_global_parallelism(faer::Par::Seq);
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mesh = match args.first().filter(|a| a.contains('.')) {
        Some(path) => io::read(std::path::Path::new(path)).expect("read mesh"),
        None if std::env::var("BLOB").is_ok() => {
            shapes::bumpy_sphere(std::env::var("BLOB").unwrap().parse().expect("BLOB=N"))
                .expect("the benchmark mesh")
        }
        None => {
            let s = shapes::icosphere(1.0, 6);
            simplify::simplify(&s, 7000, &Default::default())
                .expect("simplify")
                .mesh
        }
    };
    let rest: Vec<&String> = args.iter().filter(|a| !a.contains('.')).collect();
    let k: usize = rest.first().map(|s| s.parse().unwrap()).unwrap_or(100);
    let blocks: Vec<usize> = if rest.len() > 1 {
        rest[1..].iter().map(|s| s.parse().unwrap()).collect()
    } else {
        vec![0]
    };
    if let Ok(out) = std::env::var("WRITE_MESH") {
        io::write(std::path::Path::new(&out), &mesh).expect("write");
    }
    let t = Instant::now();
    let l = laplacian::cotan_laplacian(&mesh);
    let m = mass::lumped_mass(&mesh);
    println!(
        "{} vertices, operators {:.1} ms",
        mesh.vertex_count(),
        t.elapsed().as_secs_f64() * 1e3
    );
    if std::env::var("SOLVE_RATE").is_ok() {
        solve_rate(&l, &m);
        return;
    }
    let basis_factor: f64 = std::env::var("BASIS")
        .ok()
        .map(|s| s.parse().unwrap())
        .unwrap_or(0.0);
    let tol: f64 = std::env::var("TOL")
        .ok()
        .map(|s| s.parse().unwrap())
        .unwrap_or(1e-10);
    for &b in &blocks {
        let opts = eigen::EigenOptions {
            block_size: if b == 0 { None } else { Some(b) },
            max_basis: if basis_factor > 0.0 {
                Some((basis_factor * k as f64) as usize)
            } else {
                None
            },
            tolerance: tol,
            residual_tolerance: std::env::var("RESTOL")
                .ok()
                .map(|s| s.parse().unwrap())
                .unwrap_or(1e-6),
            ..Default::default()
        };
        let mut best = f64::INFINITY;
        let mut best_cpu = f64::INFINITY;
        let mut last = None;
        for _ in 0..5 {
            let t = Instant::now();
            let c = cpu_time();
            let p = eigen::eigs_smallest(&l, &m, k, &opts).expect("eigs");
            best = best.min(t.elapsed().as_secs_f64());
            best_cpu = best_cpu.min(cpu_time() - c);
            last = Some(p);
        }
        let p = last.unwrap();
        let worst = p.residuals.iter().cloned().fold(0.0, f64::max);
        println!(
            "block {:>3} basis {:>4}: {:7.1} ms cpu {:7.1} ms (solve {:.0} orth {:.0} rr {:.0}) applications {:5} restarts {} second passes {} worst residual {:.1e}  λ_max {:.6}",
            p.stats.block_size,
            p.stats.max_basis,
            best * 1e3,
            best_cpu * 1e3,
            p.stats.seconds_solve * 1e3,
            p.stats.seconds_orthogonalize * 1e3,
            p.stats.seconds_rayleigh_ritz * 1e3,
            p.stats.operator_applications,
            p.stats.restarts,
            p.stats.second_passes,
            worst,
            p.values[k - 1]
        );
    }
}

#[allow(dead_code)]
pub fn solve_rate(l: &bodymark_spectral::sparse::SparseMatrix, m: &[f64]) {
    use bodymark_spectral::cholesky::SparseCholesky;
    let mut a = l.clone();
    {
        let diag: Vec<usize> = (0..a.ncols()).collect();
        let _ = diag;
    }
    let n = a.ncols();
    let (sym, val) = a.parts_mut();
    let cp = sym.col_ptr().to_vec();
    let ri = sym.row_idx().to_vec();
    for j in 0..n {
        for p in cp[j]..cp[j + 1] {
            if ri[p] == j {
                val[p] += 0.01 * m[j];
            }
        }
    }
    for kind in [
        bodymark_spectral::cholesky::FactorKind::Simplicial,
        bodymark_spectral::cholesky::FactorKind::Supernodal,
    ] {
        let t = Instant::now();
        let pat =
            bodymark_spectral::cholesky::CholeskyPattern::with_kind(&a, "test", kind).unwrap();
        let chol = SparseCholesky::with_pattern(&pat, &a, "test").unwrap();
        println!(
            "{kind:?} factor {:.1} ms, nnz(L) = {}",
            t.elapsed().as_secs_f64() * 1e3,
            chol.pattern().factor_nnz()
        );
        for b in [1usize, 4, 8, 16, 32, 64] {
            let x0 = faer::Mat::<f64>::from_fn(n, b, |i, j| ((i * 7 + j * 13) % 17) as f64);
            let mut x = x0.clone();
            let reps = 4096 / b; // ≥ 0.4 s per width: the CPU clock ticks in ms
            let mut total = 0.0;
            for _ in 0..reps {
                x.copy_from(&x0);
                let t = cpu_time();
                chol.solve_in_place(x.as_mut());
                total += cpu_time() - t;
            }
            let per = total / (reps * b) as f64;
            let mut total_faer = 0.0;
            for _ in 0..reps {
                x.copy_from(&x0);
                let t = cpu_time();
                chol.solve_in_place_faer(x.as_mut());
                total_faer += cpu_time() - t;
            }
            let per_faer = total_faer / (reps * b) as f64;
            println!(
                "  block {b:>3}: {:.3} ms per vector (faer's solve {:.3})",
                per * 1e3,
                per_faer * 1e3
            );
        }
    }
}
