#![allow(clippy::type_complexity, clippy::field_reassign_with_default)]
//! Development harness: make synthetic bodies in memory, train, evaluate.
//!
//! ```text
//! cargo run --release -p bodymark-segment --example experiment -- train MODEL N SEED
//! cargo run --release -p bodymark-segment --example experiment -- eval MODEL N SEED [SMOOTHNESS|-]
//! cargo run --release -p bodymark-segment --example experiment -- refine OUT.json N SEEDS MODEL
//! cargo run --release -p bodymark-segment --example experiment -- dump OUT.ply N SEED
//! ```
//!
//! `dump` writes body N−1 of `eval … N SEED` (the last of the N) as a mesh.
//!
//! `refine` fits the frame refiner (`bodymark_segment::refine`) on N bodies per seed (SEEDS a
//! comma list), made as in `eval` and segmented by MODEL with the refinement off, and writes
//! it as JSON. `SEGMENT_REFINER=FILE` makes `eval` use that refiner instead of the embedded
//! one, `SEGMENT_REFINER=none` turns the refinement off.
//!
//! `eval` makes N unseen bodies (seed SEED: other subjects than the training seeds; all pose
//! families; resolutions cycling through 1.2k … 15k vertices; every other body with scanner
//! holes; each under a random rotation and translation) and prints Markdown tables of the
//! acceptance figures per condition, then every failing body.
//!
//! `SEGMENT_FILL_HOLES=1` (or `0`) overrides `SegmentOptions::fill_holes` for `train` and
//! `eval`. `SEGMENT_HOLE_EVERY=N` (default 3) gives every N-th training body scanner holes.
//! `SEGMENT_UP_DIAG=1` adds to `eval` the up-axis diagnostic (signed error along the
//! estimated front and left, blends of the bone and torso axes, bias-corrected counts; the
//! bodies still over 5° go to stderr), which calibrated `frame.rs`'s `UP_TORSO_WEIGHT` and
//! `UP_FORWARD_TILT_DEG`.
use bodymark_mesh::{DMat3, DQuat, DVec3, Mesh};
use bodymark_segment::eval::{area_accuracy, left_right};
use bodymark_segment::refine::{self, FitOptions, FrameRefiner};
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

/// One evaluated body.
struct Row {
    index: usize,
    family: String,
    vertices: usize,
    holes: bool,
    acc: f64,
    lr: bool,
    swapped: Vec<usize>,
    up: f64,
    front: f64,
    world_up: f64,
    world_front: f64,
    secs: f64,
    conf: (f64, f64),
    warnings: Vec<String>,
    /// Up-axis diagnostic (mesh coordinates), when the skeleton has a torso bone.
    axes: Option<UpAxes>,
}

/// The up-axis candidates of one body and the estimated frame, for `SEGMENT_UP_DIAG=1`.
#[derive(Debug, Clone, Copy)]
struct UpAxes {
    /// The joint-centre up of the synthetic skeleton.
    truth: DVec3,
    /// The torso bone `P1 → P0` (waist → chest).
    bone: DVec3,
    /// The torso surface's major axis (the bone when there is none).
    torso: DVec3,
    /// The estimated front.
    front: DVec3,
    /// The estimated left.
    left: DVec3,
}

/// `SEGMENT_UP_DIAG=1`: for blends `w·torso + (1 − w)·bone` of the two up candidates (before
/// the forward tilt), the signed error along the estimated front and left, and the share of
/// bodies within 5° before and after removing the mean error — the calibration of
/// `frame.rs`'s `UP_TORSO_WEIGHT` and `UP_FORWARD_TILT_DEG`.
fn up_diagnostic(res: &[Row]) {
    let rows: Vec<(&Row, UpAxes)> = res.iter().filter_map(|r| r.axes.map(|a| (r, a))).collect();
    let est = |w: f64, a: &UpAxes| (a.torso * w + a.bone * (1.0 - w)).normalize();
    let ang = |e: DVec3, t: DVec3| e.dot(t).clamp(-1.0, 1.0).acos().to_degrees();
    println!();
    println!(
        "up diagnostic ({} bodies): w = weight of the torso axis (current: 0.25, then tilted)",
        rows.len()
    );
    println!();
    println!("| w | bias front° | bias left° | sd front° | sd left° | ≤5° | ≤5° corrected | median corrected |");
    println!("|---|---|---|---|---|---|---|---|");
    for w in [0.0, 0.25, 0.5, 0.75, 1.0] {
        let d: Vec<(f64, f64)> = rows
            .iter()
            .map(|(_, a)| {
                let dd = a.truth - est(w, a);
                (dd.dot(a.front).to_degrees(), dd.dot(a.left).to_degrees())
            })
            .collect();
        let n = d.len() as f64;
        let (mf, ml) = (
            d.iter().map(|x| x.0).sum::<f64>() / n,
            d.iter().map(|x| x.1).sum::<f64>() / n,
        );
        let sf = (d.iter().map(|x| (x.0 - mf).powi(2)).sum::<f64>() / n).sqrt();
        let sl = (d.iter().map(|x| (x.1 - ml).powi(2)).sum::<f64>() / n).sqrt();
        let ok = rows
            .iter()
            .filter(|(_, a)| ang(est(w, a), a.truth) <= 5.0)
            .count();
        let corr: Vec<f64> = rows
            .iter()
            .map(|(_, a)| {
                let e = est(w, a) + a.front * mf.to_radians() + a.left * ml.to_radians();
                ang(e.normalize(), a.truth)
            })
            .collect();
        let okc = corr.iter().filter(|x| **x <= 5.0).count();
        if w == 0.25 {
            for (((r, _), c), dd) in rows.iter().zip(&corr).zip(&d) {
                if *c > 5.0 {
                    eprintln!(
                        "up> 5: #{} {} {} v{}: corrected {c:.1}°, dev front {:.1}° left {:.1}°",
                        r.index,
                        r.family,
                        if r.holes { "holes" } else { "closed" },
                        r.vertices,
                        dd.0 - mf,
                        dd.1 - ml
                    );
                }
            }
        }
        println!(
            "| {w} | {mf:.2} | {ml:.2} | {sf:.2} | {sl:.2} | {:.1}% | {:.1}% | {:.2}° |",
            100.0 * ok as f64 / n,
            100.0 * okc as f64 / n,
            median(corr)
        );
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// One Markdown table row.
fn summary(rs: &[&Row], name: &str) {
    if rs.is_empty() {
        return;
    }
    let k = rs.len() as f64;
    let frac = |f: &dyn Fn(&Row) -> bool| 100.0 * rs.iter().filter(|r| f(r)).count() as f64 / k;
    println!(
        "| {name} | {} | {:.2}% | {:.2}% | {:.0}% | {:.1}% | {:.1}% | {:.2}° | {:.1}% | {:.2}° |",
        rs.len(),
        100.0 * rs.iter().map(|r| r.acc).sum::<f64>() / k,
        100.0 * rs.iter().map(|r| r.acc).fold(1.0, f64::min),
        frac(&|r| r.acc >= 0.95),
        frac(&|r| r.lr),
        frac(&|r| r.up <= 5.0),
        median(rs.iter().map(|r| r.up).collect()),
        frac(&|r| r.front <= 10.0),
        median(rs.iter().map(|r| r.front).collect()),
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let a = AssetPaths::discover(None).unwrap();
    let m = BodyModel::load(&a).unwrap();
    let gens = generators(&m, false);
    let gens_h = generators(&m, true);
    let cmd = args[1].as_str();
    let path = Path::new(&args[2]);
    let n: usize = args[3].parse().unwrap_or(0);
    let seed: u64 = args.get(4).and_then(|a| a.parse().ok()).unwrap_or(0);
    match cmd {
        "train" => {
            let t = Instant::now();
            let hole_every = std::env::var("SEGMENT_HOLE_EVERY")
                .ok()
                .and_then(|v| v.parse().ok())
                .unwrap_or(3);
            let samples = make(&gens, &gens_h, seed, n, hole_every);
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
            if let Ok(f) = std::env::var("SEGMENT_FILL_HOLES") {
                o.segment.fill_holes = f == "1";
            }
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
        "dump" => {
            // dump OUT.ply N SEED: body N-1 of `eval`'s seed SEED, as `eval` makes it (moved and
            // rotated), written as a mesh for a closer look.
            let samples = make(&gens, &gens_h, seed, n, 2);
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let rots: Vec<DMat3> = (0..n).map(|_| random_rotation(&mut rng)).collect();
            let mut mesh = samples[n - 1].mesh.clone();
            mesh.transform(rots[n - 1], DVec3::new(0.3, -2.0, 1.0));
            bodymark_mesh::io::write(path, &mesh).unwrap();
        }
        "working" => {
            // working IN.ply OUT.ply: the working mesh of IN (simplified, pieces bridged), with
            // label 1 on the vertices of the bridging strips.
            let input = bodymark_mesh::io::read(path).unwrap();
            let w = bodymark_segment::working::prepare(&input, 2048, true, true, false).unwrap();
            let mut mesh = w.mesh.clone();
            let mut lab = vec![0i32; mesh.vertex_count()];
            let nf = mesh.faces.len();
            for t in &mesh.faces[nf - w.bridged.faces.min(nf)..] {
                for &v in t {
                    lab[v as usize] = 1;
                }
            }
            mesh.labels = Some(lab);
            let first_strip = nf - w.bridged.faces.min(nf);
            let flat = |r: std::ops::Range<usize>| {
                r.filter(|&f| mesh.face_area(f).is_nan() || mesh.face_area(f) <= 1e-14)
                    .count()
            };
            eprintln!(
                "{:?} components {:?}; zero-area faces: {} before the strips, {} in them",
                w.bridged,
                w.components,
                flat(0..first_strip),
                flat(first_strip..nf)
            );
            bodymark_mesh::io::write(Path::new(&args[3]), &mesh).unwrap();
        }
        "refine" => {
            // refine OUT N SEEDS MODEL: fit the frame refiner on N bodies per seed (comma list)
            // segmented by MODEL with the refinement off.
            let seeds: Vec<u64> = args[4].split(',').map(|x| x.parse().unwrap()).collect();
            let mut seg = Segmenter::read(Path::new(&args[5])).unwrap();
            let mut o = seg.options().clone();
            o.refine_frame = false;
            seg.set_options(o);
            let t = Instant::now();
            let mut xs = Vec::new();
            let mut ys = Vec::new();
            for &sd in &seeds {
                let samples = make(&gens, &gens_h, sd, n, 2);
                let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(sd);
                let rots: Vec<DMat3> = (0..n).map(|_| random_rotation(&mut rng)).collect();
                let rows: Vec<Option<(Vec<f64>, [f64; 3])>> = samples
                    .par_iter()
                    .zip(&rots)
                    .map(|(s, r)| {
                        let mut mesh: Mesh = s.mesh.clone();
                        mesh.transform(*r, DVec3::new(0.3, -2.0, 1.0));
                        let out = seg.segment(&mesh).ok()?;
                        let (tu, tf) = s.torso_frame()?;
                        let x = refine::features(
                            &out.working.mesh,
                            &out.working.parts8,
                            &out.skeleton,
                            &out.frame,
                        )?;
                        let y = refine::corrections(&out.frame, *r * tu, *r * tf)?;
                        Some((x, y))
                    })
                    .collect();
                for (x, y) in rows.into_iter().flatten() {
                    xs.push(x);
                    ys.push(y);
                }
                eprintln!(
                    "seed {sd}: {} rows, {:.0} s",
                    xs.len(),
                    t.elapsed().as_secs_f64()
                );
            }
            let provenance = format!(
                "{} synthetic bodies per seed, seeds {}, every other with scanner holes, \
                 random rotations, 1.2k-15k vertices, segmented by {} with the refinement off \
                 (cargo run --release -p bodymark-segment --example experiment -- refine OUT \
                 {n} {} MODEL)",
                n,
                args[4],
                Path::new(&args[5]).file_name().unwrap().to_string_lossy(),
                args[4]
            );
            let r = FrameRefiner::fit(&xs, &ys, &FitOptions::default(), &provenance).unwrap();
            eprintln!("fitted on {} of {} bodies", r.bodies, xs.len());
            std::fs::write(path, r.to_json() + "\n").unwrap();
        }
        "eval" => {
            let mut seg = Segmenter::read(path).unwrap();
            match std::env::var("SEGMENT_REFINER").ok().as_deref() {
                Some("none") => {
                    let mut o = seg.options().clone();
                    o.refine_frame = false;
                    seg.set_options(o);
                }
                Some(f) => seg.set_refiner(Some(
                    FrameRefiner::from_json(&std::fs::read_to_string(f).unwrap(), Path::new(f))
                        .unwrap(),
                )),
                None => {}
            }
            if let Some(l) = args.get(5).filter(|l| *l != "-") {
                let mut o = seg.options().clone();
                o.mrf.smoothness = l.parse().unwrap();
                seg.set_options(o);
            }
            if let Ok(f) = std::env::var("SEGMENT_FILL_HOLES") {
                let mut o = seg.options().clone();
                o.fill_holes = f == "1";
                seg.set_options(o);
            }
            if let Ok(f) = std::env::var("SEGMENT_WORKING") {
                let mut o = seg.options().clone();
                o.working_vertices = f.parse().unwrap();
                seg.set_options(o);
            }
            if let Ok(f) = std::env::var("SEGMENT_BRIDGE") {
                let mut o = seg.options().clone();
                o.bridge_gaps = f == "1";
                seg.set_options(o);
            }
            let samples = make(&gens, &gens_h, seed, n, 2);
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let rots: Vec<DMat3> = (0..n).map(|_| random_rotation(&mut rng)).collect();
            let res: Vec<Row> = samples
                .par_iter()
                .enumerate()
                .zip(&rots)
                .map(|((i, s), r)| {
                    let mut mesh: Mesh = s.mesh.clone();
                    mesh.transform(*r, DVec3::new(0.3, -2.0, 1.0));
                    let t = Instant::now();
                    let out = seg.segment(&mesh).unwrap();
                    let secs = t.elapsed().as_secs_f64();
                    let acc = area_accuracy(&mesh, &s.parts8, &out.parts8);
                    let lr = left_right(&mesh, &s.parts14, &out.parts14);
                    let (tu, tf) = s.torso_frame().expect("the synthetic skeleton's frame");
                    let up = out.frame.up_error_deg(*r * tu);
                    let front = out.frame.front_error_deg(*r * tf);
                    let world_up = out.frame.up_error_deg(*r * DVec3::Z);
                    let world_front = out.frame.front_error_deg(*r * -DVec3::Y);
                    Row {
                        index: i,
                        family: s.meta.pose.family.name().to_string(),
                        vertices: RES[i % RES.len()],
                        holes: i % 2 == 0,
                        acc,
                        lr: lr.correct,
                        swapped: lr.swapped.clone(),
                        up,
                        front,
                        world_up,
                        world_front,
                        secs,
                        conf: (out.confidence.segmentation, out.confidence.frame),
                        warnings: out.warnings.iter().map(|w| w.to_string()).collect(),
                        axes: match (out.skeleton.joint("chest"), out.skeleton.joint("waist")) {
                            (Some(c), Some(w)) if (c - w).length() > 0.0 => {
                                let bone = (c - w).normalize();
                                let torso = bodymark_segment::frame::torso_axis(
                                    &out.working.mesh,
                                    &out.working.parts8,
                                    bone,
                                )
                                .unwrap_or(bone);
                                Some(UpAxes {
                                    truth: *r * tu,
                                    bone,
                                    torso,
                                    front: out.frame.front,
                                    left: out.frame.left,
                                })
                            }
                            _ => None,
                        },
                    }
                })
                .collect();
            if let Ok(f) = std::env::var("SEGMENT_ROWS") {
                // One line per body: index, accuracy, L/R, up°, front°, confidences.
                let mut t = String::new();
                for r in &res {
                    t += &format!(
                        "{}\t{:.4}\t{}\t{:.3}\t{:.3}\t{:.3}\t{:.3}\t{}\n",
                        r.index,
                        r.acc,
                        r.lr as u8,
                        r.up,
                        r.front,
                        r.conf.0,
                        r.conf.1,
                        r.holes as u8
                    );
                }
                std::fs::write(f, t).unwrap();
            }
            println!("| condition | bodies | accuracy (mean) | accuracy (min) | ≥95% | L/R correct | up ≤5° | up median | front ≤10° | front median |");
            println!("|---|---|---|---|---|---|---|---|---|---|");
            let mut fams: Vec<String> = res.iter().map(|r| r.family.clone()).collect();
            fams.sort();
            fams.dedup();
            summary(&res.iter().collect::<Vec<_>>(), "**all**");
            for f in &fams {
                summary(
                    &res.iter().filter(|r| &r.family == f).collect::<Vec<_>>(),
                    f,
                );
            }
            for k in RES {
                summary(
                    &res.iter().filter(|r| r.vertices == k).collect::<Vec<_>>(),
                    &format!("~{k} vertices"),
                );
            }
            summary(
                &res.iter().filter(|r| r.holes).collect::<Vec<_>>(),
                "with holes",
            );
            summary(
                &res.iter().filter(|r| !r.holes).collect::<Vec<_>>(),
                "without holes",
            );
            println!();
            println!("Against the world axes (+Z up, -Y front), standing families only:");
            println!();
            println!("| condition | bodies | up ≤5° | up median | front ≤10° | front median |");
            println!("|---|---|---|---|---|---|");
            let standing = [
                "a_pose",
                "t_pose",
                "relaxed",
                "walk",
                "arms_raised",
                "arms_crossed",
                "hands_on_hips",
                "asymmetric",
                "twisting",
                "rest",
            ];
            for f in fams.iter().filter(|f| standing.contains(&f.as_str())) {
                let rs: Vec<&Row> = res.iter().filter(|r| &r.family == f).collect();
                let k = rs.len() as f64;
                println!(
                    "| {f} | {} | {:.1}% | {:.2}° | {:.1}% | {:.2}° |",
                    rs.len(),
                    100.0 * rs.iter().filter(|r| r.world_up <= 5.0).count() as f64 / k,
                    median(rs.iter().map(|r| r.world_up).collect()),
                    100.0 * rs.iter().filter(|r| r.world_front <= 10.0).count() as f64 / k,
                    median(rs.iter().map(|r| r.world_front).collect()),
                );
            }
            let t: f64 = res.iter().map(|r| r.secs).sum::<f64>() / res.len() as f64;
            println!();
            println!("mean time per body {t:.3} s (two bodies at a time)");
            let lo = |r: &Row| r.conf.0.min(r.conf.1) < 0.5;
            let bad = |r: &Row| r.acc < 0.95 || !r.lr || r.up > 5.0 || r.front > 10.0;
            println!(
                "low confidence (< 0.5): {} of {} bodies; of the {} failing bodies, {} had low confidence or a warning",
                res.iter().filter(|r| lo(r)).count(),
                res.len(),
                res.iter().filter(|r| bad(r)).count(),
                res.iter().filter(|r| bad(r) && (lo(r) || !r.warnings.is_empty())).count()
            );
            if std::env::var("SEGMENT_UP_DIAG").is_ok_and(|v| v == "1") {
                up_diagnostic(&res);
            }
            println!();
            println!("failures (accuracy < 95%, L/R wrong, up > 5° or front > 10°):");
            println!();
            for r in res.iter().filter(|r| bad(r)) {
                println!(
                    "- #{} {} {} v{}: acc {:.3}, L/R {}{}, up {:.1}°, front {:.1}°, confidence {:.2}/{:.2}; {}",
                    r.index,
                    r.family,
                    if r.holes { "holes" } else { "closed" },
                    r.vertices,
                    r.acc,
                    if r.lr { "ok" } else { "WRONG" },
                    if r.swapped.is_empty() { String::new() } else { format!(" (swapped {:?})", r.swapped) },
                    r.up,
                    r.front,
                    r.conf.0,
                    r.conf.1,
                    r.warnings.join(" | ")
                );
            }
        }
        _ => panic!("train|eval"),
    }
}
