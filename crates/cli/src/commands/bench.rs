//! `bodymark bench`: time the spectral and geodesic primitives on generated (and given) meshes.

use super::describe::read_mesh;
use super::Global;
use anyhow::{bail, Context};
use bodymark_eval::machine::Machine;
use bodymark_mesh::bvh::Bvh;
use bodymark_mesh::{io, shapes, DVec3, Mesh};
use bodymark_spectral::eigen::{eigs_smallest, EigenOptions};
use bodymark_spectral::faer::Mat;
use bodymark_spectral::geodesic::{
    all_pairs, dijkstra, FastMarching, HeatDistanceSolver, HeatOptions,
};
use bodymark_spectral::hks::{hks, HksOptions};
use bodymark_spectral::mds::{canonical_form, smacof, CanonicalOptions, SmacofOptions};
use bodymark_spectral::sihks::{sihks, SihksOptions};
use bodymark_spectral::wks::{wks, WksOptions};
use bodymark_spectral::{curvature, geodesic_circles, laplacian, mass, sdf};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `bodymark bench`.
///
/// Times each primitive (best of --repeat runs; wall-clock and CPU seconds per call, each run
/// repeating a fast primitive for at least 0.2 s) on two generated meshes —
/// a bumpy sphere simplified to 2048 and to 7000 vertices — and on every --mesh given:
/// cotangent Laplacian and mass, k eigenpairs by shift-invert block Lanczos (factorisation
/// included), HKS/SI-HKS/WKS (30 each) from them, the 10 curvature descriptors, normals, the
/// SDF at 5 cones (BVH included), the whole 150-dimensional descriptor set of paper 000 less
/// PHDS, heat-method setup and one solve per source, Dijkstra, fast marching, SMACOF on 300
/// points, the geodesic-circle descriptor, the canonical form and (up to 2500 vertices) all-pair
/// geodesics. Run with `--threads 1` for single-thread figures. `bench/peers.sh` runs this
/// beside the Python peers with --write-meshes and prints the ratios.
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:\n  \
    bodymark bench --threads 1\n  \
    bodymark bench --scan-sizes 1000000,4000000 --scan-base body.ply\n  \
    bodymark bench --mesh body.ply --json > bench.json\n  \
    bodymark bench --threads 1 --json --write-meshes bench-meshes > bench.json")]
pub struct Args {
    /// Also time this mesh (repeatable).
    #[arg(long, value_name = "FILE")]
    pub mesh: Vec<PathBuf>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Eigenpairs for the spectral primitives.
    #[arg(long, short = 'k', value_name = "N", default_value_t = 100,
          value_parser = clap::value_parser!(u64).range(2..=1000))]
    pub k: u64,
    /// Runs of each primitive; the fastest counts.
    #[arg(long, value_name = "N", default_value_t = 3,
          value_parser = clap::value_parser!(u64).range(1..=100))]
    pub repeat: u64,
    /// Heat-method sources timed per mesh (the per-source time is their mean).
    #[arg(long, value_name = "N", default_value_t = 10,
          value_parser = clap::value_parser!(u64).range(1..=1000))]
    pub sources: u64,
    /// Only the generated meshes with at most this many vertices are timed (e.g. 2048 for a
    /// quick run).
    #[arg(long, value_name = "N")]
    pub max_vertices: Option<usize>,
    /// Skip the slow bodymark-only primitives (geodesic circles, canonical form, all pairs).
    #[arg(long)]
    pub quick: bool,
    /// Write every timed mesh as DIR/NAME.obj (for the peer script); refuses existing files.
    #[arg(long, value_name = "DIR")]
    pub write_meshes: Option<PathBuf>,
    /// Time whole scans instead of the primitives: make a scan of about each of these vertex
    /// counts (comma-separated, e.g. 1000000,4000000) from --scan-base, write it as binary
    /// PLY, and run `bodymark detect` on it in a child process, reporting its wall-clock
    /// time, peak resident memory and per-stage timings (`bench/scan.sh` runs the peers
    /// beside it).
    #[arg(long, value_name = "N,N", value_delimiter = ',')]
    pub scan_sizes: Vec<usize>,
    /// The surface the scans are made from (default: the bumpy benchmark sphere, which is not
    /// a body, so detect's later stages are not representative; give a body, e.g. from
    /// `bodymark synth`).
    #[arg(long, value_name = "FILE", requires = "scan_sizes")]
    pub scan_base: Option<PathBuf>,
    /// Keep the scans and detect's outputs in DIR (default: a temporary directory, removed
    /// at the end); refuses existing scan files.
    #[arg(long, value_name = "DIR", requires = "scan_sizes")]
    pub scan_dir: Option<PathBuf>,
}

/// One mesh's results.
#[derive(Serialize, Debug)]
struct MeshReport {
    name: String,
    vertices: usize,
    faces: usize,
    /// Written OBJ file, with --write-meshes.
    file: Option<String>,
    /// Primitive → best wall-clock seconds.
    seconds: BTreeMap<String, f64>,
    /// Primitive → best CPU seconds (all threads).
    cpu_seconds: BTreeMap<String, f64>,
    /// Eigenvalues found (for the peers' cross-check).
    eigenvalues: Vec<f64>,
    /// Largest relative eigen-residual.
    eigen_max_residual: f64,
    /// Shift used by the eigensolver.
    eigen_shift: f64,
    /// Heat-method sources timed.
    heat_sources: Vec<u32>,
    /// SMACOF points, iterations and final stress.
    smacof_points: usize,
    smacof_iterations: usize,
    smacof_stress: f64,
}

/// The whole report.
#[derive(Serialize, Debug)]
struct Report {
    tool: String,
    date_utc: String,
    machine: Machine,
    threads: usize,
    repeat: u64,
    k: usize,
    meshes: Vec<MeshReport>,
}

/// The benchmark mesh (`bodymark_mesh::shapes::bumpy_sphere`) at about `target` vertices.
fn blob(target: usize) -> anyhow::Result<Mesh> {
    shapes::bumpy_sphere(target).context("cannot simplify the benchmark mesh")
}

/// CPU seconds used so far by all threads of this process (from `/proc/self/task/*/schedstat`,
/// nanosecond resolution); `None` where that is not available.
fn cpu_seconds() -> Option<f64> {
    let mut total = 0u64;
    for entry in std::fs::read_dir("/proc/self/task").ok()? {
        let path = entry.ok()?.path().join("schedstat");
        let text = std::fs::read_to_string(path).ok()?;
        total += text.split_whitespace().next()?.parse::<u64>().ok()?;
    }
    Some(total as f64 * 1e-9)
}

/// Best wall-clock and best CPU seconds per call over `repeat` runs of `f`, and its last
/// result. Each run calls `f` until at least 0.2 s have passed (once for slow primitives), so
/// short primitives are timed well above the clock's resolution. CPU time is robust to other
/// programs sharing the machine; wall time is used where it is unavailable.
fn best<T>(repeat: u64, mut f: impl FnMut() -> T) -> (Timing, T) {
    let mut t = Timing {
        wall: f64::INFINITY,
        cpu: f64::INFINITY,
    };
    let mut out = None;
    for _ in 0..repeat {
        let c = cpu_seconds();
        let s = Instant::now();
        let mut calls = 0u32;
        loop {
            out = Some(std::hint::black_box(f()));
            calls += 1;
            if s.elapsed().as_secs_f64() >= 0.2 {
                break;
            }
        }
        let wall = s.elapsed().as_secs_f64();
        let cpu = match (c, cpu_seconds()) {
            (Some(a), Some(b)) => b - a,
            _ => wall,
        };
        t.wall = t.wall.min(wall / calls as f64);
        t.cpu = t.cpu.min(cpu / calls as f64);
    }
    (t, out.expect("repeat ≥ 1"))
}

/// Wall-clock and CPU seconds of one primitive.
#[derive(Debug, Clone, Copy)]
struct Timing {
    wall: f64,
    cpu: f64,
}

/// Per-primitive timings of one mesh.
#[derive(Default)]
struct Timings {
    wall: BTreeMap<String, f64>,
    cpu: BTreeMap<String, f64>,
}

impl Timings {
    fn insert(&mut self, key: impl Into<String>, t: Timing) {
        let key = key.into();
        self.wall.insert(key.clone(), t.wall);
        self.cpu.insert(key, t.cpu);
    }
}

/// The SMACOF problem the peers also solve: `n` vertices spread over the mesh, dissimilarity
/// `|p - q|^0.8` (not exactly embeddable, so the stress stays positive), start at the points.
pub(crate) fn smacof_problem(mesh: &Mesh, n: usize) -> (Mat<f64>, Mat<f64>) {
    let nv = mesh.vertex_count();
    let n = n.min(nv);
    let idx: Vec<usize> = (0..n).map(|i| i * nv / n).collect();
    let p: Vec<DVec3> = idx.iter().map(|&i| mesh.positions[i]).collect();
    let d = Mat::from_fn(n, n, |i, j| (p[i] - p[j]).length().powf(0.8));
    let x = Mat::from_fn(n, 3, |i, k| p[i][k]);
    (d, x)
}

fn bench_mesh(
    name: &str,
    mesh: &Mesh,
    args: &Args,
    file: Option<String>,
) -> anyhow::Result<MeshReport> {
    let r = args.repeat;
    let k = (args.k as usize).min(mesh.vertex_count() - 1);
    let mut sec = Timings::default();
    let (t, (l, m)) = best(r, || {
        (laplacian::cotan_laplacian(mesh), mass::lumped_mass(mesh))
    });
    sec.insert("laplacian", t);
    let opts = EigenOptions::default();
    let (t, pairs) = best(r, || eigs_smallest(&l, &m, k, &opts));
    let pairs = pairs.with_context(|| format!("{name}: eigensolver failed"))?;
    sec.insert(format!("eigen_k{k}"), t);
    let s = pairs.spectrum();
    sec.insert(
        "hks30".to_string(),
        best(r, || hks(s, &HksOptions::default())).0,
    );
    sec.insert(
        "sihks30".to_string(),
        best(r, || sihks(s, &SihksOptions::default())).0,
    );
    sec.insert(
        "wks30".to_string(),
        best(r, || wks(s, &WksOptions::default())).0,
    );
    sec.insert(
        "curvature10".to_string(),
        best(r, || curvature::descriptors(mesh)).0,
    );
    sec.insert("normals".to_string(), best(r, || mesh.vertex_normals()).0);
    sec.insert(
        "sdf5".to_string(),
        best(r, || {
            let bvh = Bvh::new(mesh);
            sdf::shape_diameter(mesh, &bvh, &sdf::PAPER000_CONE_ANGLES)
        })
        .0,
    );
    // The whole 150-d set less PHDS, from the mesh, with the descriptor eigen tolerance
    // (`EigenOptions::for_descriptors`: Ritz 1e-7, residual check 1e-5).
    let dopts = EigenOptions::for_descriptors();
    sec.insert(
        format!("eigen_k{k}_descriptor_tol"),
        best(r, || eigs_smallest(&l, &m, k, &dopts)).0,
    );
    let (t, ok) = best(r, || -> anyhow::Result<usize> {
        let l = laplacian::cotan_laplacian(mesh);
        let m = mass::lumped_mass(mesh);
        let p = eigs_smallest(&l, &m, k, &dopts)?;
        let s = p.spectrum();
        let a = hks(s, &HksOptions::default());
        let b = sihks(s, &SihksOptions::default());
        let c = wks(s, &WksOptions::default());
        let d = curvature::descriptors(mesh);
        let nrm = mesh.vertex_normals();
        let bvh = Bvh::new(mesh);
        let e = sdf::shape_diameter(mesh, &bvh, &sdf::PAPER000_CONE_ANGLES);
        Ok(a.ncols()
            + b.ncols()
            + c.ncols()
            + d.ncols()
            + 3 * usize::from(!nrm.is_empty())
            + e.ncols())
    });
    let dims = ok?;
    if dims != 108 {
        bail!("{name}: the descriptor set has {dims} columns, expected 108");
    }
    sec.insert("descriptors108".to_string(), t);
    let (t, solver) = best(r, || HeatDistanceSolver::new(mesh, HeatOptions::default()));
    let solver = solver.with_context(|| format!("{name}: heat method set-up failed"))?;
    sec.insert("heat_setup".to_string(), t);
    let nv = mesh.vertex_count();
    let ns = (args.sources as usize).min(nv);
    let sources: Vec<u32> = (0..ns).map(|i| (i * nv / ns) as u32).collect();
    let (t, _) = best(r, || {
        for &s in &sources {
            std::hint::black_box(solver.distance_from_vertices(&[s]));
        }
    });
    sec.insert(
        "heat_solve",
        Timing {
            wall: t.wall / ns as f64,
            cpu: t.cpu / ns as f64,
        },
    );
    sec.insert(
        "dijkstra".to_string(),
        best(r, || dijkstra(mesh, &[sources[0]])).0,
    );
    let fm = FastMarching::new(mesh);
    sec.insert(
        "fast_marching".to_string(),
        best(r, || {
            let mut ws = fm.workspace();
            fm.run(&[sources[0]], f64::INFINITY, &mut ws);
            ws.dist
        })
        .0,
    );
    let (d, x0) = smacof_problem(mesh, 300);
    let sm_opts = SmacofOptions {
        max_iterations: 100,
        tolerance: 0.0,
    };
    let (t, sm) = best(r, || smacof(d.as_ref(), x0.as_ref(), &sm_opts));
    let sm = sm?;
    sec.insert("smacof300".to_string(), t);
    if !args.quick {
        let (t, g) = best(1, || {
            geodesic_circles::descriptor(mesh, &Default::default())
        });
        g?;
        sec.insert("gcircle20".to_string(), t);
        let (t, c) = best(1, || canonical_form(mesh, &CanonicalOptions::default()));
        c?;
        sec.insert("canonical".to_string(), t);
        if nv <= 2500 {
            let (t, a) = best(1, || all_pairs(mesh, 2500));
            a?;
            sec.insert("all_pairs".to_string(), t);
        }
    }
    Ok(MeshReport {
        name: name.to_string(),
        vertices: nv,
        faces: mesh.face_count(),
        file,
        seconds: sec.wall,
        cpu_seconds: sec.cpu,
        eigen_max_residual: pairs.residuals.iter().cloned().fold(0.0, f64::max),
        eigen_shift: pairs.stats.shift,
        eigenvalues: pairs.values.clone(),
        heat_sources: sources,
        smacof_points: d.nrows(),
        smacof_iterations: sm.iterations,
        smacof_stress: sm.stress,
    })
}

/// Seconds since the epoch as `YYYY-MM-DD HH:MM`.
pub(crate) fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0) as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Civil date from days (Howard Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let mo = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(mo <= 2);
    format!(
        "{y:04}-{mo:02}-{d:02} {:02}:{:02}",
        rem / 3600,
        (rem % 3600) / 60
    )
}

/// Run `bodymark bench`.
pub fn run(args: Args, g: &Global) -> anyhow::Result<()> {
    if !args.scan_sizes.is_empty() {
        return run_scans(&args, g);
    }
    let mut meshes: Vec<(String, Mesh)> = Vec::new();
    for target in [2048usize, 7000] {
        if args.max_vertices.is_some_and(|m| target > m) {
            continue;
        }
        let label = if target == 2048 { "blob-2k" } else { "blob-7k" };
        meshes.push((label.to_string(), blob(target)?));
    }
    for path in &args.mesh {
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().trim_end_matches(".ply").to_string())
            .unwrap_or_else(|| "mesh".into());
        meshes.push((name, read_mesh(path)?));
    }
    if meshes.is_empty() {
        bail!("nothing to time: --max-vertices leaves no generated mesh and no --mesh was given");
    }
    let mut files = vec![None; meshes.len()];
    if let Some(dir) = &args.write_meshes {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create the directory {}", dir.display()))?;
        for (i, (name, mesh)) in meshes.iter().enumerate() {
            let p = dir.join(format!("{name}.obj"));
            if p.exists() {
                bail!(
                    "{} exists; remove it or choose another --write-meshes directory",
                    p.display()
                );
            }
            io::write(&p, mesh).with_context(|| format!("cannot write {}", p.display()))?;
            files[i] = Some(p.display().to_string());
        }
    }
    let mut reports = Vec::new();
    for ((name, mesh), file) in meshes.iter().zip(files) {
        if !g.quiet && !args.json {
            eprintln!("timing {name} ({} vertices)…", mesh.vertex_count());
        }
        reports.push(bench_mesh(name, mesh, &args, file)?);
    }
    let report = Report {
        tool: format!("bodymark {}", env!("CARGO_PKG_VERSION")),
        date_utc: utc_now(),
        machine: Machine::current(),
        threads: rayon::current_num_threads(),
        repeat: args.repeat,
        k: args.k as usize,
        meshes: reports,
    };
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    outln!(
        "bodymark bench, {} UTC, {} ({} threads), best of {}; wall / CPU seconds",
        report.date_utc,
        report.machine.cpu,
        report.threads,
        report.repeat
    );
    let mut names: Vec<&String> = Vec::new();
    for m in &report.meshes {
        for k in m.seconds.keys() {
            if !names.contains(&k) {
                names.push(k);
            }
        }
    }
    print!("{:<16}", "primitive");
    for m in &report.meshes {
        print!(" {:>22}", format!("{} ({})", m.name, m.vertices));
    }
    outln!();
    for n in names {
        print!("{n:<16}");
        for m in &report.meshes {
            match (m.seconds.get(n), m.cpu_seconds.get(n)) {
                (Some(w), Some(c)) => print!(" {:>22}", format!("{w:.4} / {c:.4}")),
                _ => print!(" {:>22}", "-"),
            }
        }
        outln!();
    }
    Ok(())
}

/// One scan's results (`bench --scan-sizes`).
#[derive(Serialize, Debug)]
struct ScanReport {
    /// Vertex count asked for.
    requested: usize,
    vertices: usize,
    faces: usize,
    /// The binary PLY file (float positions) and its size.
    file: String,
    bytes: u64,
    /// Seconds to make the scan (not part of the timing).
    make_s: f64,
    /// Wall-clock seconds of the whole `bodymark detect` process.
    wall_s: f64,
    /// Peak resident memory of the `detect` process, MiB (`None`: not measurable here).
    peak_rss_mib: Option<f64>,
    /// How the peak was measured (`/usr/bin/time` or `/proc polling`).
    rss_source: String,
    /// detect's own per-stage timings (`timings_s` of its output), seconds.
    stages: BTreeMap<String, f64>,
    /// Landmarks detect returned.
    landmarks: usize,
    /// detect's error, when it failed.
    error: Option<String>,
}

/// The `--scan-sizes` report.
#[derive(Serialize, Debug)]
struct ScanBench {
    tool: String,
    date_utc: String,
    machine: Machine,
    /// `--threads` passed to detect (`None`: all cores).
    threads: Option<usize>,
    base: String,
    load: String,
    scans: Vec<ScanReport>,
}

/// A scan of about `n` vertices made from `base`: simplified to `n / 4^k` vertices (10k–40k)
/// and midpoint-subdivided `k` times, then every vertex moved by Gaussian noise of 5% of the
/// mean edge length per axis (so the subdivided faces are not exactly flat, as on a real
/// scan). Deterministic.
fn make_scan(base: &Mesh, n: usize) -> anyhow::Result<Mesh> {
    use bodymark_mesh::simplify::{simplify, SimplifyOptions};
    use bodymark_mesh::subdivide::{subdivide, subdivide_to};
    let mut levels = 0u32;
    while n / 4usize.pow(levels + 1) >= 10_000 {
        levels += 1;
    }
    let coarse_n = (n / 4usize.pow(levels)).max(100);
    let fine = if base.vertex_count() < coarse_n {
        subdivide_to(base, coarse_n)?.mesh
    } else {
        base.clone()
    };
    let coarse = if fine.vertex_count() > coarse_n {
        simplify(&fine, coarse_n, &SimplifyOptions::default())?.mesh
    } else {
        fine
    };
    let mut m = subdivide(&coarse, levels)?.mesh;
    let sigma = 0.05 * m.mean_edge_length();
    // SplitMix64 and Box–Muller: deterministic Gaussian noise.
    let mut state = 0x5ca1_ab1e_u64;
    let mut uniform = || {
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    for p in &mut m.positions {
        let mut g = [0.0; 3];
        for x in &mut g {
            let (u1, u2) = (uniform().max(1e-300), uniform());
            *x = (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
        }
        *p += DVec3::from_array(g) * sigma;
    }
    m.normals = None;
    m.colors = None;
    m.labels = None;
    Ok(m)
}

/// Peak resident memory of a child, by polling `/proc/PID/status` (`VmHWM`) until it ends;
/// returns its exit status and the peak in KiB.
fn wait_polling(mut child: std::process::Child) -> anyhow::Result<(std::process::ExitStatus, u64)> {
    let path = format!("/proc/{}/status", child.id());
    let mut peak = 0u64;
    loop {
        if let Ok(text) = std::fs::read_to_string(&path) {
            if let Some(kb) = text
                .lines()
                .find_map(|l| l.strip_prefix("VmHWM:"))
                .and_then(|v| v.split_whitespace().next()?.parse::<u64>().ok())
            {
                peak = peak.max(kb);
            }
        }
        if let Some(status) = child.try_wait()? {
            return Ok((status, peak));
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
}

/// `bodymark bench --scan-sizes`: make each scan, then time `bodymark detect` on it in a
/// child process.
fn run_scans(args: &Args, g: &Global) -> anyhow::Result<()> {
    use std::process::{Command, Stdio};
    let (base, base_name) = match &args.scan_base {
        Some(p) => (read_mesh(p)?, p.display().to_string()),
        None => (
            shapes::bumpy_sphere(usize::MAX).context("cannot make the bumpy sphere")?,
            "bumpy sphere (not a body)".to_string(),
        ),
    };
    let (dir, temporary) = match &args.scan_dir {
        Some(d) => (d.clone(), false),
        None => (
            std::env::temp_dir().join(format!("bodymark-scan-bench.{}", std::process::id())),
            true,
        ),
    };
    std::fs::create_dir_all(&dir)
        .with_context(|| format!("cannot create the directory {}", dir.display()))?;
    let exe = std::env::current_exe().context("cannot find the bodymark executable")?;
    let time = std::path::Path::new("/usr/bin/time");
    let load = std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_default();
    let mut scans = Vec::new();
    let result = (|| -> anyhow::Result<()> {
        for &n in &args.scan_sizes {
            if n < 1000 {
                bail!("--scan-sizes {n}: a scan needs at least 1000 vertices");
            }
            let ply = dir.join(format!("scan-{n}.ply"));
            if ply.exists() {
                bail!(
                    "{} exists; remove it or choose another --scan-dir",
                    ply.display()
                );
            }
            if !g.quiet && !args.json {
                eprintln!("making a scan of about {n} vertices…");
            }
            let t = Instant::now();
            let scan = make_scan(&base, n)?;
            let extras = io::PlyExtras {
                double_precision: false,
                normals: false,
                ..Default::default()
            };
            io::write_ply(&ply, &scan, &extras)
                .with_context(|| format!("cannot write {}", ply.display()))?;
            let make_s = t.elapsed().as_secs_f64();
            let (vertices, faces) = (scan.vertex_count(), scan.face_count());
            drop(scan);
            let out = dir.join(format!("scan-{n}.landmarks.json"));
            let timing = dir.join(format!("scan-{n}.time.txt"));
            let mut cmd = if time.exists() {
                let mut c = Command::new(time);
                c.arg("-f").arg("%e %M").arg("-o").arg(&timing).arg(&exe);
                c
            } else {
                Command::new(&exe)
            };
            if let Some(t) = g.threads {
                cmd.arg("--threads").arg(t.to_string());
            }
            cmd.arg("-q")
                .arg("detect")
                .arg(&ply)
                .arg("-o")
                .arg(&out)
                .arg("--force")
                .stdout(Stdio::null())
                .stderr(Stdio::piped());
            if !g.quiet && !args.json {
                eprintln!("timing bodymark detect on {} …", ply.display());
            }
            let t = Instant::now();
            let child = cmd
                .spawn()
                .with_context(|| format!("cannot run {}", exe.display()))?;
            let (status, peak_kib, wall, err_text) = if time.exists() {
                let o = child.wait_with_output()?;
                let wall = t.elapsed().as_secs_f64();
                let text = std::fs::read_to_string(&timing).unwrap_or_default();
                let last = text.lines().last().unwrap_or_default().to_string();
                let mut f = last.split_whitespace();
                let wall = f.next().and_then(|x| x.parse().ok()).unwrap_or(wall);
                let kib = f.next().and_then(|x| x.parse().ok()).unwrap_or(0u64);
                (
                    o.status,
                    kib,
                    wall,
                    String::from_utf8_lossy(&o.stderr).into_owned(),
                )
            } else {
                let (status, kib) = wait_polling(child)?;
                (status, kib, t.elapsed().as_secs_f64(), String::new())
            };
            let mut stages = BTreeMap::new();
            let mut landmarks = 0;
            let error = if status.success() {
                let v: serde_json::Value = serde_json::from_slice(
                    &std::fs::read(&out)
                        .with_context(|| format!("cannot read {}", out.display()))?,
                )
                .with_context(|| format!("{} is not JSON", out.display()))?;
                if let Some(t) = v.get("timings_s").and_then(|t| t.as_object()) {
                    for (k, s) in t {
                        if let Some(s) = s.as_f64() {
                            stages.insert(k.clone(), s);
                        }
                    }
                }
                landmarks = v
                    .get("landmarks")
                    .and_then(|l| l.as_array())
                    .map_or(0, |l| l.len());
                None
            } else {
                Some(format!(
                    "detect exited with {status}: {}",
                    err_text.lines().last().unwrap_or_default()
                ))
            };
            scans.push(ScanReport {
                requested: n,
                vertices,
                faces,
                file: ply.display().to_string(),
                bytes: std::fs::metadata(&ply).map(|m| m.len()).unwrap_or(0),
                make_s,
                wall_s: wall,
                peak_rss_mib: (peak_kib > 0).then(|| peak_kib as f64 / 1024.0),
                rss_source: if time.exists() {
                    "/usr/bin/time".into()
                } else {
                    "/proc polling".into()
                },
                stages,
                landmarks,
                error,
            });
            if temporary {
                let _ = std::fs::remove_file(&ply);
                let _ = std::fs::remove_file(&out);
                let _ = std::fs::remove_file(&timing);
            }
        }
        Ok(())
    })();
    if temporary {
        let _ = std::fs::remove_dir_all(&dir);
    }
    result?;
    let report = ScanBench {
        tool: format!("bodymark {}", env!("CARGO_PKG_VERSION")),
        date_utc: utc_now(),
        machine: Machine::current(),
        threads: g.threads,
        base: base_name,
        load,
        scans,
    };
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    outln!(
        "bodymark bench --scan-sizes, {} UTC, {}, load {}; scans from {}; detect with {} threads",
        report.date_utc,
        report.machine.cpu,
        report.load,
        report.base,
        report
            .threads
            .map_or_else(|| "all".to_string(), |t| t.to_string())
    );
    outln!(
        "{:>9} {:>9} {:>8} {:>8} {:>9}  stages (s)",
        "vertices",
        "faces",
        "MB",
        "wall s",
        "peak MiB"
    );
    for s in &report.scans {
        let stages: Vec<String> = s
            .stages
            .iter()
            .map(|(k, v)| format!("{k} {v:.2}"))
            .collect();
        outln!(
            "{:>9} {:>9} {:>8.1} {:>8.2} {:>9}  {}{}",
            s.vertices,
            s.faces,
            s.bytes as f64 / 1e6,
            s.wall_s,
            s.peak_rss_mib
                .map_or_else(|| "-".to_string(), |m| format!("{m:.0}")),
            stages.join(", "),
            s.error
                .as_ref()
                .map(|e| format!("  FAILED: {e}"))
                .unwrap_or_default()
        );
    }
    Ok(())
}
