#![allow(clippy::type_complexity, clippy::field_reassign_with_default)]
//! Development harness: make synthetic bodies in memory, train, evaluate.
//!
//! ```text
//! cargo run --release -p bodymark-segment --example experiment -- train MODEL N SEED
//! cargo run --release -p bodymark-segment --example experiment -- eval MODEL N SEED
//! ```
use bodymark_mesh::{DMat3, DQuat, DVec3, Mesh};
use bodymark_segment::eval::{area_accuracy, left_right};
use bodymark_segment::{train_meshes, LabelledMesh, Segmenter, TrainOptions};
use bodymark_synth::{AssetPaths, Augment, BodyModel, Generator, SynthOptions, SynthSample};
use rand::{Rng, SeedableRng};
use rayon::prelude::*;
use std::path::Path;
use std::time::Instant;

const RES: [usize; 5] = [1200, 2500, 5000, 9000, 15000];

fn generators(m: &BodyModel, holes: bool) -> Vec<Generator<'_>> {
    RES.iter()
        .map(|&k| {
            let mut o = SynthOptions::default();
            o.vertices = Some(k);
            if holes {
                o.augment = Augment {
                    holes: true,
                    ..Augment::default()
                };
            }
            Generator::new(m, o)
        })
        .collect()
}

fn make(
    gens: &[Generator],
    gens_holes: &[Generator],
    seed: u64,
    n: usize,
    hole_every: usize,
) -> Vec<SynthSample> {
    (0..n)
        .into_par_iter()
        .map(|i| {
            let g = if hole_every > 0 && i % hole_every == 0 {
                &gens_holes[i % RES.len()]
            } else {
                &gens[i % RES.len()]
            };
            g.sample(seed, i as u64).expect("sample")
        })
        .collect()
}

fn random_rotation(rng: &mut impl Rng) -> DMat3 {
    let q = DQuat::from_xyzw(
        rng.random::<f64>() - 0.5,
        rng.random::<f64>() - 0.5,
        rng.random::<f64>() - 0.5,
        rng.random::<f64>() - 0.5,
    )
    .normalize();
    DMat3::from_quat(q)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let a = AssetPaths::discover(None).unwrap();
    let m = BodyModel::load(&a).unwrap();
    let gens = generators(&m, false);
    let gens_h = generators(&m, true);
    let cmd = args[1].as_str();
    let path = Path::new(&args[2]);
    let n: usize = args[3].parse().unwrap();
    let seed: u64 = args[4].parse().unwrap();
    match cmd {
        "train" => {
            let t = Instant::now();
            let samples = make(&gens, &gens_h, seed, n, 3);
            eprintln!("generated {n} in {:.1}s", t.elapsed().as_secs_f64());
            let lm: Vec<LabelledMesh> = samples
                .into_iter()
                .map(|s| LabelledMesh {
                    name: s.meta.subject.clone(),
                    subject: s.meta.subject.clone(),
                    mesh: s.mesh,
                    parts8: s.parts8,
                })
                .collect();
            let mut o = TrainOptions::default();
            if let Some(r) = args.get(5) {
                o.gbdt.rounds = r.parse().unwrap();
            }
            let t = Instant::now();
            let seg = train_meshes(&lm, "synthetic", &o).unwrap();
            eprintln!(
                "trained in {:.1}s, {} rows",
                t.elapsed().as_secs_f64(),
                seg.header().training.rows
            );
            let names = seg.feature_options().names();
            let imp = seg.classifier().importance();
            let mut order: Vec<usize> = (0..imp.len()).collect();
            order.sort_by(|&a, &b| imp[b].total_cmp(&imp[a]));
            for &i in order.iter().take(12) {
                eprintln!("  {:>16} {:.0}", names[i], imp[i]);
            }
            seg.write(path, true).unwrap();
        }
        "eval" => {
            let mut seg = Segmenter::read(path).unwrap();
            if let Some(l) = args.get(5) {
                let mut o = seg.options().clone();
                o.mrf.smoothness = l.parse().unwrap();
                seg.set_options(o);
            }
            let samples = make(&gens, &gens_h, seed, n, 2);
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let rots: Vec<DMat3> = (0..n).map(|_| random_rotation(&mut rng)).collect();
            let res: Vec<(String, f64, bool, f64, f64, f64, usize, Vec<String>)> = samples
                .par_iter()
                .zip(&rots)
                .map(|(s, r)| {
                    let mut mesh: Mesh = s.mesh.clone();
                    mesh.transform(*r, DVec3::new(0.3, -2.0, 1.0));
                    let t = Instant::now();
                    let out = seg.segment(&mesh).unwrap();
                    let secs = t.elapsed().as_secs_f64();
                    let acc = area_accuracy(&mesh, &s.parts8, &out.parts8);
                    let lr = left_right(&mesh, &s.parts14, &out.parts14);
                    let up = out.frame.up_error_deg(*r * DVec3::Z);
                    let front = out.frame.front_error_deg(*r * -DVec3::Y);
                    let w: Vec<String> = out
                        .warnings
                        .iter()
                        .map(|w| format!("{w:?}").chars().take(40).collect())
                        .collect();
                    (
                        s.meta.pose.family.name().to_string(),
                        acc,
                        lr.correct,
                        up,
                        front,
                        secs,
                        s.mesh.vertex_count(),
                        w,
                    )
                })
                .collect();
            let mut fams: Vec<String> = res.iter().map(|r| r.0.clone()).collect();
            fams.sort();
            fams.dedup();
            let summary = |rs: &[&(String, f64, bool, f64, f64, f64, usize, Vec<String>)],
                           name: &str| {
                let k = rs.len() as f64;
                let acc = rs.iter().map(|r| r.1).sum::<f64>() / k;
                let minacc = rs.iter().map(|r| r.1).fold(1.0, f64::min);
                let lr = rs.iter().filter(|r| r.2).count() as f64 / k;
                let up = rs.iter().filter(|r| r.3 <= 5.0).count() as f64 / k;
                let fr = rs.iter().filter(|r| r.4 <= 10.0).count() as f64 / k;
                let upm = {
                    let mut v: Vec<f64> = rs.iter().map(|r| r.3).collect();
                    v.sort_by(|a, b| a.total_cmp(b));
                    v[v.len() / 2]
                };
                let frm = {
                    let mut v: Vec<f64> = rs.iter().map(|r| r.4).collect();
                    v.sort_by(|a, b| a.total_cmp(b));
                    v[v.len() / 2]
                };
                println!("{name:>14} n={:3} acc {:.4} (min {:.3}) lr {:.3} up<5 {:.3} (med {:.1}) front<10 {:.3} (med {:.1})", rs.len(), acc, minacc, lr, up, upm, fr, frm);
            };
            for f in &fams {
                let rs: Vec<_> = res.iter().filter(|r| &r.0 == f).collect();
                summary(&rs, f);
            }
            let all: Vec<_> = res.iter().collect();
            summary(&all, "ALL");
            let t: f64 = res.iter().map(|r| r.5).sum::<f64>() / res.len() as f64;
            println!("mean time {t:.3}s (parallel)");
            if args.get(6).is_some() {
                for r in &res {
                    if r.1 < 0.93 || !r.2 || r.3 > 5.0 || r.4 > 10.0 {
                        println!(
                            "  {} acc {:.3} lr {} up {:.1} front {:.1} v {} {:?}",
                            r.0, r.1, r.2, r.3, r.4, r.6, r.7
                        );
                    }
                }
            }
        }
        _ => panic!("train|eval"),
    }
}
