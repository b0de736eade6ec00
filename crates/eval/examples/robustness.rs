//! The robustness study of `reports/robustness/`: how far landmarks move when a synthetic body
//! is perturbed — vertex noise of σ = 1 nm … 5 mm, scanner-like holes over 0–20% of the
//! surface, resolutions of 1k … 1M vertices, one stray vertex, far debris — for each method with
//! a built-in model, against the clean body's landmarks (displacement) and against the exact
//! ground truth (error).
//!
//! `cargo run --release -p bodymark-eval --example robustness -- OUT_DIR [BODIES] [SEED] [STUDIES]`
//! (needs `BODYMARK_ASSETS`; `STUDIES` is a comma-separated subset of
//! `noise,holes,resolution,stray,debris`, default all). Writes `OUT_DIR/robustness.csv` (one row
//! per body, perturbation, method and landmark), `OUT_DIR/summary.md` and one PNG per study.
use bodymark_landmark::{Landmarker, Prediction};
use bodymark_mesh::simplify::{simplify, SimplifyOptions};
use bodymark_mesh::subdivide::subdivide_to;
use bodymark_mesh::{DVec3, Mesh};
use bodymark_synth::{AssetPaths, BodyModel, Generator, SynthOptions};
use plotters::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One perturbation: its study, its level (the x of the plot) and how to apply it.
#[derive(Clone, Copy, Debug)]
enum Perturbation {
    /// Isotropic Gaussian vertex noise, σ in metres.
    Noise(f64),
    /// Holes: geodesic discs removed until this fraction of the area is gone.
    Holes(f64),
    /// Resampled to about this many vertices.
    Resolution(usize),
    /// One vertex moved this far (metres) along a random direction.
    Stray(f64),
    /// This many small detached fragments 0.5–2 m from the body.
    Debris(usize),
}

impl Perturbation {
    fn study(&self) -> &'static str {
        match self {
            Perturbation::Noise(_) => "noise",
            Perturbation::Holes(_) => "holes",
            Perturbation::Resolution(_) => "resolution",
            Perturbation::Stray(_) => "stray",
            Perturbation::Debris(_) => "debris",
        }
    }
    fn level(&self) -> f64 {
        match *self {
            Perturbation::Noise(s) => s * 1000.0,
            Perturbation::Holes(f) => f * 100.0,
            Perturbation::Resolution(n) => n as f64,
            Perturbation::Stray(d) => d,
            Perturbation::Debris(n) => n as f64,
        }
    }
    fn x_label(study: &str) -> &'static str {
        match study {
            "noise" => "vertex noise σ (mm, log)",
            "holes" => "holes (% of the surface removed)",
            "resolution" => "vertices (log)",
            "stray" => "one vertex moved by (m, log)",
            _ => "debris fragments",
        }
    }
    fn log_x(study: &str) -> bool {
        matches!(study, "noise" | "resolution" | "stray")
    }
}

fn plan(studies: &[String]) -> Vec<Perturbation> {
    let mut v = Vec::new();
    let on = |s: &str| studies.is_empty() || studies.iter().any(|x| x == s);
    if on("noise") {
        for s in [1e-9, 1e-7, 1e-5, 1e-4, 5e-4, 1e-3, 2e-3, 5e-3] {
            v.push(Perturbation::Noise(s));
        }
    }
    if on("holes") {
        for f in [0.01, 0.025, 0.05, 0.1, 0.2] {
            v.push(Perturbation::Holes(f));
        }
    }
    if on("resolution") {
        for n in [
            1000, 2000, 5000, 10_000, 30_000, 100_000, 300_000, 1_000_000,
        ] {
            v.push(Perturbation::Resolution(n));
        }
    }
    if on("stray") {
        for d in [0.1, 0.3, 1.0, 3.0, 10.0, 1e4] {
            v.push(Perturbation::Stray(d));
        }
    }
    if on("debris") {
        for n in [1, 3, 10] {
            v.push(Perturbation::Debris(n));
        }
    }
    v
}

/// Apply `p` to `mesh` (deterministic for `seed`).
fn perturb(mesh: &Mesh, p: Perturbation, seed: u64) -> Mesh {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut m = mesh.clone();
    match p {
        Perturbation::Noise(sigma) => {
            let n = Normal::new(0.0, sigma).expect("positive sigma");
            for x in &mut m.positions {
                *x += DVec3::new(n.sample(&mut rng), n.sample(&mut rng), n.sample(&mut rng));
            }
        }
        Perturbation::Holes(fraction) => {
            let total = m.area();
            let areas = m.face_areas();
            let centroids: Vec<DVec3> = (0..m.face_count())
                .map(|f| {
                    let [a, b, c] = m.triangle(f);
                    (a + b + c) / 3.0
                })
                .collect();
            let mut removed = vec![false; m.face_count()];
            let mut gone = 0.0;
            // Discs of 2–6 cm radius (Euclidean, about geodesic at that size) at random faces.
            while gone < fraction * total {
                let f0 = rng.random_range(0..m.face_count());
                let r = 0.02 + 0.04 * rng.random::<f64>();
                for f in 0..m.face_count() {
                    if !removed[f] && (centroids[f] - centroids[f0]).length() < r {
                        removed[f] = true;
                        gone += areas[f];
                    }
                }
            }
            m = m.submesh(|f| !removed[f]).0;
        }
        Perturbation::Resolution(n) => {
            let base = if m.vertex_count() < n {
                subdivide_to(&m, n).expect("subdivision").mesh
            } else {
                m
            };
            m = simplify(&base, n, &SimplifyOptions::default())
                .expect("simplification")
                .mesh;
        }
        Perturbation::Stray(d) => {
            let v = rng.random_range(0..m.vertex_count());
            let dir = DVec3::new(
                rng.random::<f64>() - 0.5,
                rng.random::<f64>() - 0.5,
                rng.random::<f64>() - 0.5,
            )
            .normalize();
            m.positions[v] += dir * d;
        }
        Perturbation::Debris(count) => {
            let centre = m.surface_centroid();
            for _ in 0..count {
                let mut blob =
                    bodymark_mesh::shapes::icosphere(0.01 + 0.02 * rng.random::<f64>(), 2);
                let dir = DVec3::new(
                    rng.random::<f64>() - 0.5,
                    rng.random::<f64>() - 0.5,
                    rng.random::<f64>() - 0.5,
                )
                .normalize();
                let at = centre + dir * (0.5 + 1.5 * rng.random::<f64>());
                let off = m.vertex_count() as u32;
                m.positions.extend(blob.positions.drain(..).map(|x| x + at));
                m.faces.extend(
                    blob.faces
                        .iter()
                        .map(|f| [f[0] + off, f[1] + off, f[2] + off]),
                );
            }
        }
    }
    m
}

struct Row {
    body: usize,
    study: &'static str,
    level: f64,
    method: String,
    landmark: String,
    /// Distance from the clean body's prediction (mm); NaN when either is missing.
    displacement_mm: f64,
    /// Distance from the ground truth (mm); NaN when missing.
    error_mm: f64,
}

fn positions(p: &Prediction) -> BTreeMap<String, DVec3> {
    p.landmarks
        .iter()
        .map(|d| (d.name.to_string(), d.position))
        .collect()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(out) = args.first().map(PathBuf::from) else {
        return Err("usage: robustness OUT_DIR [BODIES] [SEED] [STUDIES]".into());
    };
    let bodies: usize = args.get(1).map(|s| s.parse()).transpose()?.unwrap_or(8);
    let seed: u64 = args.get(2).map(|s| s.parse()).transpose()?.unwrap_or(4242);
    let studies: Vec<String> = args
        .get(3)
        .map(|s| {
            s.split(',')
                .filter(|x| !x.is_empty())
                .map(str::to_string)
                .collect()
        })
        .unwrap_or_default();
    std::fs::create_dir_all(&out)?;
    let model = BodyModel::load(&AssetPaths::discover(None)?)?;
    let gen = Generator::new(
        &model,
        SynthOptions {
            vertices: Some(6890),
            ..Default::default()
        },
    );
    let mut methods: Vec<Box<dyn Landmarker>> = Vec::new();
    for m in bodymark_landmark::METHODS {
        if m.name == "random-vertex" {
            continue; // no meaningful stability to measure
        }
        if let Some(b) = m.builtin {
            methods.push(b()?);
        }
    }
    let plan = plan(&studies);
    let mut rows: Vec<Row> = Vec::new();
    for b in 0..bodies {
        let s = gen.sample(seed, b as u64)?;
        let truth: BTreeMap<String, DVec3> = s
            .landmarks
            .iter()
            .map(|(n, _, x)| (n.to_string(), *x))
            .collect();
        for lm in &methods {
            let clean = positions(&lm.predict(&s.mesh)?);
            for (k, &p) in plan.iter().enumerate() {
                let mesh = perturb(&s.mesh, p, seed ^ ((b as u64) << 20) ^ k as u64);
                let pred = match lm.predict(&mesh) {
                    Ok(pr) => positions(&pr),
                    Err(e) => {
                        eprintln!("body {b} {} {}: {e}", p.study(), p.level());
                        BTreeMap::new()
                    }
                };
                for (name, t) in &truth {
                    let got = pred.get(name);
                    let disp = match (got, clean.get(name)) {
                        (Some(a), Some(c)) => (*a - *c).length() * 1000.0,
                        _ => f64::NAN,
                    };
                    let err = got.map(|a| (*a - *t).length() * 1000.0).unwrap_or(f64::NAN);
                    rows.push(Row {
                        body: b,
                        study: p.study(),
                        level: p.level(),
                        method: lm.method().to_string(),
                        landmark: name.clone(),
                        displacement_mm: disp,
                        error_mm: err,
                    });
                }
                eprintln!(
                    "body {b} {:<10} {:>9} {:<12} done",
                    p.study(),
                    p.level(),
                    lm.method()
                );
            }
        }
    }
    write_outputs(&out, &rows, bodies, seed)?;
    Ok(())
}

/// A level for a table: `1e-6`, not `0.0000010000000000000002`.
fn level_text(x: f64) -> String {
    if x != 0.0 && x.abs() < 0.01 {
        format!("{x:.0e}")
    } else {
        format!("{}", (x * 1e6).round() / 1e6)
    }
}

fn quantile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let i = ((v.len() - 1) as f64 * q).round() as usize;
    v[i]
}

/// Per (study, method, level): median, 95th percentile and max displacement, mean error,
/// share of landmarks missing.
type Key = (String, String, u64);

fn write_outputs(
    out: &Path,
    rows: &[Row],
    bodies: usize,
    seed: u64,
) -> Result<(), Box<dyn std::error::Error>> {
    let mut csv = String::from("body,study,level,method,landmark,displacement_mm,error_mm\n");
    for r in rows {
        writeln!(
            csv,
            "{},{},{},{},{},{:.4},{:.4}",
            r.body, r.study, r.level, r.method, r.landmark, r.displacement_mm, r.error_mm
        )?;
    }
    std::fs::write(out.join("robustness.csv"), csv)?;
    let mut groups: BTreeMap<Key, (Vec<f64>, Vec<f64>, usize, usize)> = BTreeMap::new();
    for r in rows {
        let g = groups
            .entry((r.study.to_string(), r.method.clone(), r.level.to_bits()))
            .or_default();
        g.3 += 1;
        if r.displacement_mm.is_finite() {
            g.0.push(r.displacement_mm);
        }
        if r.error_mm.is_finite() {
            g.1.push(r.error_mm);
        } else {
            g.2 += 1;
        }
    }
    let mut md = format!(
        "# Robustness: landmark displacement under perturbation\n\n{bodies} synthetic bodies \
         (seed {seed}, 6,890 vertices, default poses), 44 landmarks each. Displacement: distance \
         from the landmark found on the clean body (mm); error: distance from the exact ground \
         truth (mm, Euclidean); missing: landmarks not returned.\n\n"
    );
    let mut by_study: BTreeMap<String, Vec<(&Key, [f64; 5])>> = BTreeMap::new();
    for (k, (d, e, miss, n)) in &groups {
        let mut d = d.clone();
        let mut e2 = e.clone();
        let stats = [
            quantile(&mut d, 0.5),
            quantile(&mut d, 0.95),
            d.last().copied().unwrap_or(f64::NAN),
            e2.iter().sum::<f64>() / e2.len().max(1) as f64,
            *miss as f64 / *n as f64,
        ];
        let _ = quantile(&mut e2, 0.5);
        by_study.entry(k.0.clone()).or_default().push((k, stats));
    }
    for (study, entries) in &by_study {
        writeln!(md, "## {study}\n")?;
        writeln!(
            md,
            "| {} | method | median displacement | p95 | max | mean error | missing |",
            Perturbation::x_label(study)
        )?;
        writeln!(md, "|---|---|---|---|---|---|---|")?;
        let mut sorted = entries.clone();
        sorted.sort_by(|a, b| {
            a.0 .1
                .cmp(&b.0 .1)
                .then(f64::from_bits(a.0 .2).total_cmp(&f64::from_bits(b.0 .2)))
        });
        for (k, s) in &sorted {
            writeln!(
                md,
                "| {} | {} | {:.2} | {:.2} | {:.2} | {:.1} | {:.1}% |",
                level_text(f64::from_bits(k.2)),
                k.1,
                s[0],
                s[1],
                s[2],
                s[3],
                100.0 * s[4]
            )?;
        }
        writeln!(md, "\n![{study}]({study}.png)\n")?;
        plot(&out.join(format!("{study}.png")), study, &sorted)?;
    }
    std::fs::write(out.join("summary.md"), md)?;
    println!("wrote {}", out.display());
    Ok(())
}

/// Register the plot font once: `BODYMARK_FONT`, else DejaVu Sans.
fn register_font() {
    static DONE: std::sync::Once = std::sync::Once::new();
    DONE.call_once(|| {
        let path = std::env::var("BODYMARK_FONT")
            .unwrap_or_else(|_| "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf".into());
        if let Ok(bytes) = std::fs::read(&path) {
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, bytes);
        }
    });
}

fn plot(
    path: &Path,
    study: &str,
    entries: &[(&Key, [f64; 5])],
) -> Result<(), Box<dyn std::error::Error>> {
    let log = Perturbation::log_x(study);
    let xs: Vec<f64> = entries.iter().map(|(k, _)| f64::from_bits(k.2)).collect();
    let (x0, x1) = xs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let ymax = entries
        .iter()
        .flat_map(|(_, s)| [s[1], s[3]])
        .filter(|y| y.is_finite())
        .fold(1.0f64, f64::max)
        * 1.1;
    register_font();
    let root = BitMapBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let colours = [
        RGBColor(0, 114, 178),
        RGBColor(213, 94, 0),
        RGBColor(0, 158, 115),
        RGBColor(204, 121, 167),
    ];
    let tx = |x: f64| if log { x.max(1e-12).log10() } else { x };
    let mut chart = ChartBuilder::on(&root)
        .margin(16)
        .caption(format!("landmarks under {study}"), ("sans-serif", 22))
        .x_label_area_size(44)
        .y_label_area_size(56)
        .build_cartesian_2d(tx(x0)..tx(x1) + 1e-9, 0f64..ymax)?;
    chart
        .configure_mesh()
        .x_desc(Perturbation::x_label(study))
        .y_desc("mm")
        .x_label_formatter(&|x| {
            if log {
                format!("1e{x:.0}")
            } else {
                format!("{x:.0}")
            }
        })
        .draw()?;
    let methods: Vec<&String> = {
        let mut m: Vec<&String> = entries.iter().map(|(k, _)| &k.1).collect();
        m.dedup();
        m
    };
    for (i, m) in methods.iter().enumerate() {
        let c = colours[i % colours.len()];
        let pts = |j: usize| -> Vec<(f64, f64)> {
            entries
                .iter()
                .filter(|(k, _)| &k.1 == *m)
                .map(|(k, s)| (tx(f64::from_bits(k.2)), s[j]))
                .filter(|p| p.1.is_finite())
                .collect()
        };
        chart
            .draw_series(LineSeries::new(pts(0), c.stroke_width(3)))?
            .label(format!("{m}: median displacement"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3)));
        chart
            .draw_series(LineSeries::new(pts(1), c.stroke_width(1)))?
            .label(format!("{m}: p95 displacement"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(1)));
        let dashed = pts(3);
        chart
            .draw_series(DashedLineSeries::new(dashed, 6, 4, c.stroke_width(2)))?
            .label(format!("{m}: mean error vs truth"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}
