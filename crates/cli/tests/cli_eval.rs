//! `bodymark eval`, `detect`, `train`, `cv` and `compare` end to end: files in, reports out,
//! errors that name the problem.

use bodymark_data::dataset::Dataset;
use bodymark_data::format::{DatasetMeta, LandmarkFile, LandmarkRecord, SampleMeta};
use bodymark_eval::report::Report;
use bodymark_eval::surface_walk::SurfaceWalker;
use bodymark_mesh::{shapes, DVec3, Mesh, SurfacePoint, Units};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bodymark(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_bodymark"))
        .args(args)
        .current_dir(dir)
        .env("SOURCE_DATE_EPOCH", "1700000000")
        .env_remove("BODYMARK_LOG")
        .output()
        .expect("run bodymark")
}

fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "bodymark failed ({}):\nstdout:\n{}\nstderr:\n{}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn err(o: &Output) -> String {
    assert!(!o.status.success(), "bodymark should have failed");
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Landmark names used by the fixtures: some mid-line, some left/right pairs.
const NAMES: [&str; 10] = [
    "head_top", "navel", "crotch", "knee_l", "knee_r", "heel_l", "heel_r", "wrist_l", "wrist_r",
    "chin",
];

/// Surface points spread over a mesh, deterministic.
fn spread_points(mesh: &Mesh, n: usize) -> Vec<SurfacePoint> {
    (0..n)
        .map(|i| SurfacePoint {
            face: ((i * 7919 + 13) % mesh.face_count()) as u32,
            bary: [
                0.2 + 0.05 * (i % 3) as f64,
                0.35,
                0.45 - 0.05 * (i % 3) as f64,
            ],
        })
        .collect()
}

/// Three human-sized shapes in metres (a ball, a torus and a tall box, i.e. curved, saddle
/// and flat-with-edges surfaces), each with ten landmarks on its surface. Returns the
/// directory and, per sample, its mesh and landmark surface points.
fn shape_dataset(dir: &Path) -> Vec<(String, Mesh, Vec<SurfacePoint>)> {
    std::fs::create_dir_all(dir).unwrap();
    let mut tall = shapes::subdivided_box(DVec3::ZERO, DVec3::new(0.4, 0.25, 1.7), 12);
    tall.positions
        .iter_mut()
        .for_each(|p| *p -= DVec3::new(0.2, 0.125, 0.0));
    let samples = vec![
        ("ball".to_string(), shapes::icosphere(0.3, 4)),
        ("ring".to_string(), shapes::torus(0.5, 0.15, 96, 32)),
        ("tall".to_string(), tall),
    ];
    let mut meta = DatasetMeta {
        name: Some("shapes".into()),
        ..Default::default()
    };
    let mut out = Vec::new();
    for (k, (stem, mesh)) in samples.into_iter().enumerate() {
        bodymark_mesh::io::write(&dir.join(format!("{stem}.ply")), &mesh).unwrap();
        let pts = spread_points(&mesh, NAMES.len());
        let file = LandmarkFile {
            mesh: format!("{stem}.ply"),
            units: Units::Metres,
            landmarks: NAMES
                .iter()
                .zip(&pts)
                .map(|(n, p)| LandmarkRecord {
                    name: n.to_string(),
                    position: mesh.point_at(p).to_array(),
                    vertex: Some(mesh.nearest_corner(p)),
                    confidence: None,
                })
                .collect(),
            ..Default::default()
        };
        file.write(&dir.join(format!("{stem}.landmarks.json")), false)
            .unwrap();
        meta.samples.push(SampleMeta {
            stem: stem.clone(),
            subject: Some(format!("s{k}")),
            split: Some(if k < 2 { "train" } else { "test" }.into()),
            ..Default::default()
        });
        out.push((stem, mesh, pts));
    }
    meta.write(&dir.join("dataset.json"), false).unwrap();
    out
}

/// Write, for each sample, its landmarks moved `distance` along the surface (straightest
/// geodesics in directions that turn from sample to sample).
fn moved_copy(dir: &Path, samples: &[(String, Mesh, Vec<SurfacePoint>)], distance: f64) {
    std::fs::create_dir_all(dir).unwrap();
    for (stem, mesh, pts) in samples {
        let walker = SurfaceWalker::new(mesh);
        let landmarks = NAMES
            .iter()
            .zip(pts)
            .enumerate()
            .map(|(i, (n, p))| {
                let a = 0.7 * i as f64 + 0.3;
                let [e1, e2] = {
                    let [x, y, _] = mesh.triangle(p.face as usize);
                    let u = (y - x).normalize();
                    [u, mesh.face_normal(p.face as usize).cross(u)]
                };
                let end = walker
                    .walk(p, e1 * a.cos() + e2 * a.sin(), distance)
                    .unwrap();
                assert!(!end.hit_boundary);
                LandmarkRecord {
                    name: n.to_string(),
                    position: end.position.to_array(),
                    vertex: None,
                    confidence: Some(0.5),
                }
            })
            .collect();
        LandmarkFile {
            mesh: format!("{stem}.ply"),
            units: Units::Metres,
            landmarks,
            ..Default::default()
        }
        .write(&dir.join(format!("{stem}.landmarks.json")), false)
        .unwrap();
    }
}

fn overall(report: &Report, model: usize) -> &bodymark_eval::summary::LandmarkStats {
    &report.models[model].overall
}

#[test]
fn eval_against_itself_scores_exactly_zero() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    shape_dataset(&data);
    let out = ok(&bodymark(
        &[
            "eval", "--truth", "data", "--pred", "data", "--report", "rep",
        ],
        tmp.path(),
    ));
    assert!(out.contains("report:"), "{out}");
    let r = Report::read(&tmp.path().join("rep")).unwrap();
    let o = overall(&r, 0);
    assert_eq!(o.truths, 30);
    assert_eq!(o.misses, 0);
    assert_eq!(o.swaps, 0);
    let g = o.geodesic_norm.unwrap();
    assert_eq!((g.mean, g.max), (0.0, 0.0));
    assert_eq!(o.geodesic_mm.unwrap().max, 0.0);
    assert_eq!(o.euclidean_mm.unwrap().max, 0.0);
    assert_eq!(o.pck_001, 1.0);
    assert!(r.models[0].pck.pck.iter().all(|&p| p == 1.0));
    for f in [
        "report.md",
        "report.json",
        "per_landmark.csv",
        "pck.png",
        "pck.svg",
    ] {
        assert!(tmp.path().join("rep").join(f).is_file(), "{f}");
    }
    let md = std::fs::read_to_string(tmp.path().join("rep/report.md")).unwrap();
    assert!(md.contains("bodymark eval --truth data --pred data --report rep"));
    // An existing report is not replaced without --force.
    let e = err(&bodymark(
        &[
            "eval", "--truth", "data", "--pred", "data", "--report", "rep",
        ],
        tmp.path(),
    ));
    assert!(e.contains("--force"), "{e}");
}

#[test]
fn landmarks_moved_2cm_along_the_surface_score_20mm() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    let samples = shape_dataset(&data);
    moved_copy(&tmp.path().join("moved"), &samples, 0.02);
    ok(&bodymark(
        &[
            "eval", "--truth", "data", "--pred", "moved", "--report", "rep", "-q",
        ],
        tmp.path(),
    ));
    let r = Report::read(&tmp.path().join("rep")).unwrap();
    let g = overall(&r, 0).geodesic_mm.unwrap();
    assert!((g.mean - 20.0).abs() <= 1.0, "mean {} mm", g.mean);
    // Every single one, not just the mean: the walk and the solver agree closely.
    for s in &r.models[0].per_sample {
        for l in &s.landmarks {
            let mm = l.error.unwrap().geodesic * 1000.0;
            assert!((mm - 20.0).abs() < 0.5, "{} {}: {mm} mm", s.stem, l.name);
        }
    }
    // Euclidean error is at most the geodesic one.
    assert!(overall(&r, 0).euclidean_mm.unwrap().max <= g.max + 1e-9);
    assert_eq!(overall(&r, 0).swaps, 0);
}

#[test]
fn swaps_misses_and_missing_files_are_counted() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    shape_dataset(&data);
    let pred = tmp.path().join("pred");
    std::fs::create_dir_all(&pred).unwrap();
    // ball: knee_l/knee_r exchanged, chin left out; ring: no file at all; tall: exact.
    let mut ball = LandmarkFile::read(&data.join("ball.landmarks.json")).unwrap();
    let (l, r) = (
        ball.get("knee_l").unwrap().position,
        ball.get("knee_r").unwrap().position,
    );
    for rec in &mut ball.landmarks {
        match rec.name.as_str() {
            "knee_l" => rec.position = r,
            "knee_r" => rec.position = l,
            _ => {}
        }
    }
    ball.landmarks.retain(|x| x.name != "chin");
    ball.write(&pred.join("ball.landmarks.json"), false)
        .unwrap();
    std::fs::copy(
        data.join("tall.landmarks.json"),
        pred.join("tall.landmarks.json"),
    )
    .unwrap();
    ok(&bodymark(
        &[
            "eval", "--truth", "data", "--pred", "pred", "--report", "rep", "-q",
        ],
        tmp.path(),
    ));
    let rep = Report::read(&tmp.path().join("rep")).unwrap();
    let m = &rep.models[0];
    assert_eq!(m.overall.swaps, 2);
    assert_eq!(m.landmark("knee_l").unwrap().swaps, 1);
    // chin on ball + all ten of ring.
    assert_eq!(m.overall.misses, 11);
    assert_eq!(m.landmark("chin").unwrap().misses, 2);
    // A miss is wrong at every ε: PCK never reaches 1.
    assert!(m.pck.pck.iter().all(|&p| p <= 19.0 / 30.0 + 1e-12));
    assert!(rep
        .warnings
        .iter()
        .any(|w| w.contains("no prediction file")));
    // The landmark set restricts scoring.
    ok(&bodymark(
        &[
            "eval",
            "--truth",
            "data",
            "--pred",
            "pred",
            "--report",
            "rep2",
            "-q",
            "--landmarks",
            "knee_l,knee_r",
        ],
        tmp.path(),
    ));
    let rep = Report::read(&tmp.path().join("rep2")).unwrap();
    assert_eq!(rep.models[0].landmarks.len(), 2);
}

#[test]
fn malformed_and_unknown_names_are_clear_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    shape_dataset(&data);
    let pred = tmp.path().join("pred");
    std::fs::create_dir_all(&pred).unwrap();
    std::fs::write(
        pred.join("ball.landmarks.json"),
        r#"{"mesh":"ball.ply","landmarks":[{"name":"kne_l","position":[0,0,0]}]}"#,
    )
    .unwrap();
    std::fs::write(pred.join("ring.landmarks.json"), "{ not json").unwrap();
    let o = bodymark(
        &[
            "eval", "--truth", "data", "--pred", "pred", "--report", "rep",
        ],
        tmp.path(),
    );
    let e = err(&o);
    assert!(
        e.contains("ball.landmarks.json") && e.contains("'kne_l'"),
        "{e}"
    );
    assert!(e.contains("did you mean 'knee_l'"), "{e}");
    assert!(
        e.contains("ring.landmarks.json") && e.contains("malformed JSON"),
        "{e}"
    );
    // Ground truth: a missing sidecar names the file.
    std::fs::remove_file(data.join("tall.landmarks.json")).unwrap();
    let e = err(&bodymark(
        &[
            "eval", "--truth", "data", "--pred", "data", "--report", "rep",
        ],
        tmp.path(),
    ));
    assert!(
        e.contains("tall.landmarks.json") && e.contains("missing"),
        "{e}"
    );
    let e = err(&bodymark(
        &[
            "eval",
            "--truth",
            "data",
            "--pred",
            "data",
            "--report",
            "r",
            "--landmarks",
            "seed71",
        ],
        tmp.path(),
    ));
    assert!(e.contains("did you mean 'seed17'"), "{e}");
}

#[test]
fn detect_one_mesh_writes_beside_it_and_never_overwrites() {
    let tmp = tempfile::tempdir().unwrap();
    let mesh = shapes::icosphere(0.5, 3);
    bodymark_mesh::io::write(&tmp.path().join("scan.ply"), &mesh).unwrap();
    let before = std::fs::read(tmp.path().join("scan.ply")).unwrap();
    let out = ok(&bodymark(
        &["detect", "scan.ply", "--method", "random-vertex"],
        tmp.path(),
    ));
    assert!(
        out.contains("44 landmarks") && out.contains("head_top"),
        "{out}"
    );
    let f = LandmarkFile::read(&tmp.path().join("scan.landmarks.json")).unwrap();
    assert_eq!(f.landmarks.len(), 44);
    assert_eq!(f.extra["method"], "random-vertex");
    assert!(f.extra["timings_s"].get("read").is_some());
    // Again: refused; with --force: replaced, and identical (deterministic).
    let e = err(&bodymark(
        &["detect", "scan.ply", "--method", "random-vertex"],
        tmp.path(),
    ));
    assert!(e.contains("exists") && e.contains("--force"), "{e}");
    ok(&bodymark(
        &[
            "detect",
            "scan.ply",
            "--method",
            "random-vertex",
            "--force",
            "-q",
        ],
        tmp.path(),
    ));
    let g = LandmarkFile::read(&tmp.path().join("scan.landmarks.json")).unwrap();
    assert_eq!(f.landmarks, g.landmarks);
    assert_eq!(std::fs::read(tmp.path().join("scan.ply")).unwrap(), before);
    // Other formats and a landmark subset.
    ok(&bodymark(
        &[
            "detect",
            "scan.ply",
            "-o",
            "scan.csv",
            "--landmarks",
            "seed8",
            "-q",
            "--units",
            "m",
            "--method",
            "random-vertex",
        ],
        tmp.path(),
    ));
    let csv = std::fs::read_to_string(tmp.path().join("scan.csv")).unwrap();
    assert_eq!(csv.lines().next(), Some("name,x,y,z,vertex,confidence"));
    assert_eq!(csv.lines().count(), 9);
    ok(&bodymark(
        &[
            "detect",
            "scan.ply",
            "-o",
            "scan.pp",
            "-q",
            "--method",
            "random-vertex",
        ],
        tmp.path(),
    ));
    let pp = std::fs::read_to_string(tmp.path().join("scan.pp")).unwrap();
    assert!(pp.starts_with("<!DOCTYPE PickedPoints>") && pp.contains("name=\"head_top\""));
    assert_eq!(pp.matches("<point ").count(), 44);
    // CloudCompare's point list: `label,x,y,z`, no header, the same points as the CSV.
    ok(&bodymark(
        &[
            "detect",
            "scan.ply",
            "-o",
            "scan.txt",
            "--landmarks",
            "seed8",
            "-q",
            "--units",
            "m",
            "--method",
            "random-vertex",
        ],
        tmp.path(),
    ));
    let cc = std::fs::read_to_string(tmp.path().join("scan.txt")).unwrap();
    assert_eq!(cc.lines().count(), 8);
    for (a, b) in cc.lines().zip(csv.lines().skip(1)) {
        let fa: Vec<&str> = a.split(',').collect();
        let fb: Vec<&str> = b.split(',').collect();
        assert_eq!(fa.len(), 4, "{a}");
        assert_eq!(fa[..], fb[..4], "{a} vs {b}");
    }
    // The input is never the output.
    let e = err(&bodymark(
        &[
            "detect",
            "scan.ply",
            "-o",
            "scan.ply",
            "--force",
            "--method",
            "random-vertex",
        ],
        tmp.path(),
    ));
    assert!(e.contains("input mesh"), "{e}");
    let e = err(&bodymark(
        &["detect", "scan.ply", "--method", "template-nn"],
        tmp.path(),
    ));
    assert!(
        e.contains("no built-in model") && e.contains("bodymark train"),
        "{e}"
    );
    let e = err(&bodymark(
        &["detect", "scan.ply", "--method", "nope"],
        tmp.path(),
    ));
    assert!(
        e.contains("unknown method 'nope'") && e.contains("random-vertex"),
        "{e}"
    );
}

#[test]
fn detect_directory_goes_on_past_bad_files() {
    let tmp = tempfile::tempdir().unwrap();
    let scans = tmp.path().join("scans");
    std::fs::create_dir_all(&scans).unwrap();
    for (i, r) in [0.4, 0.6].iter().enumerate() {
        bodymark_mesh::io::write(&scans.join(format!("s{i}.ply")), &shapes::icosphere(*r, 2))
            .unwrap();
    }
    std::fs::write(scans.join("broken.obj"), "v 0 0 0\nf 1 2 3\n").unwrap();
    let o = bodymark(
        &[
            "detect",
            "scans",
            "--out",
            "pred",
            "--method",
            "random-vertex",
        ],
        tmp.path(),
    );
    let e = err(&o);
    assert!(
        e.contains("1 mesh failed") && e.contains("broken.obj"),
        "{e}"
    );
    assert!(tmp.path().join("pred/s0.landmarks.json").is_file());
    assert!(tmp.path().join("pred/s1.landmarks.json").is_file());
    assert!(!tmp.path().join("pred/broken.landmarks.json").exists());
    let e = err(&bodymark(
        &["detect", "scans", "--method", "random-vertex"],
        tmp.path(),
    ));
    assert!(e.contains("--out"), "{e}");
}

#[test]
fn train_detect_cv_and_compare() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    shape_dataset(&data);
    // Train on the train split and detect the test mesh with the model.
    let out = ok(&bodymark(
        &[
            "train",
            "--method",
            "template-nn",
            "--data",
            "data",
            "--split",
            "train",
            "-o",
            "t.bmm",
            "--set",
            "samples=400",
        ],
        tmp.path(),
    ));
    assert!(out.contains("trained template-nn on 2 samples"), "{out}");
    // Two directories train together (the same split of each: 2 + 2 samples).
    std::fs::create_dir(tmp.path().join("data2")).unwrap();
    for e in std::fs::read_dir(&data).unwrap() {
        let p = e.unwrap().path();
        std::fs::copy(&p, tmp.path().join("data2").join(p.file_name().unwrap())).unwrap();
    }
    let out = ok(&bodymark(
        &[
            "train",
            "--method",
            "template-nn",
            "--data",
            "data",
            "--data",
            "data2",
            "--split",
            "train",
            "-o",
            "t2.bmm",
            "--set",
            "samples=400",
        ],
        tmp.path(),
    ));
    assert!(out.contains("trained template-nn on 4 samples"), "{out}");
    let e = err(&bodymark(
        &[
            "train",
            "--method",
            "template-nn",
            "--data",
            "data",
            "-o",
            "t.bmm",
        ],
        tmp.path(),
    ));
    assert!(e.contains("exists"), "{e}");
    let e = err(&bodymark(
        &[
            "train",
            "--method",
            "template-nn",
            "--data",
            "data",
            "-o",
            "u.bmm",
            "--set",
            "icpp=3",
        ],
        tmp.path(),
    ));
    assert!(e.contains("unknown template-nn setting 'icpp'"), "{e}");
    ok(&bodymark(
        &[
            "detect",
            "data/tall.ply",
            "--model",
            "t.bmm",
            "-o",
            "tall.json",
            "-q",
        ],
        tmp.path(),
    ));
    let f = LandmarkFile::read(&tmp.path().join("tall.json")).unwrap();
    assert_eq!(f.landmarks.len(), NAMES.len());
    assert_eq!(f.extra["method"], "template-nn");

    // Cross-validation of both baselines, twice with the same seed: identical numbers.
    let cv = |rep: &str| {
        ok(&bodymark(
            &[
                "cv",
                "--method",
                "random-vertex,template-nn",
                "--data",
                "data",
                "--folds",
                "3",
                "--report",
                rep,
                "-q",
                "--set",
                "samples=400",
            ],
            tmp.path(),
        ))
    };
    cv("cv1");
    cv("cv2");
    let a = std::fs::read_to_string(tmp.path().join("cv1/per_landmark.csv")).unwrap();
    let b = std::fs::read_to_string(tmp.path().join("cv2/per_landmark.csv")).unwrap();
    assert_eq!(a, b, "cross-validation is deterministic for a seed");
    let r = Report::read(&tmp.path().join("cv1")).unwrap();
    assert_eq!(r.models.len(), 2);
    assert_eq!(r.models[0].samples, 3);
    assert!(r.protocol.contains("3-fold leave-subjects-out"));
    assert!(r.models[1]
        .timings
        .iter()
        .any(|t| t.stage == "train" && t.count == 3));
    let e = err(&bodymark(
        &[
            "cv",
            "--method",
            "template-nn",
            "--data",
            "data",
            "--folds",
            "4",
            "--report",
            "x",
        ],
        tmp.path(),
    ));
    assert!(e.contains("more than the 3 subjects"), "{e}");
    ok(&bodymark(
        &[
            "cv",
            "--method",
            "random-vertex",
            "--data",
            "data",
            "--use-splits",
            "--report",
            "split",
            "-q",
        ],
        tmp.path(),
    ));
    let s = Report::read(&tmp.path().join("split")).unwrap();
    assert_eq!(s.models[0].samples, 1);

    // Compare: one table, one plot, every model.
    let out = ok(&bodymark(&["compare", "cv1", "split"], tmp.path()));
    assert!(
        out.contains("random-vertex") && out.contains("template-nn"),
        "{out}"
    );
    ok(&bodymark(
        &["compare", "cv1", "split", "--out", "cmp", "-q"],
        tmp.path(),
    ));
    let c = Report::read(&tmp.path().join("cmp")).unwrap();
    assert_eq!(c.models.len(), 3);
    let labels: Vec<&str> = c.models.iter().map(|m| m.label.as_str()).collect();
    assert_eq!(
        labels
            .iter()
            .collect::<std::collections::BTreeSet<_>>()
            .len(),
        3
    );
    assert!(tmp.path().join("cmp/pck.svg").is_file());
    let e = err(&bodymark(&["compare", "data"], tmp.path()));
    assert!(e.contains("report.json"), "{e}");
}

/// The body assets for `bodymark synth`, when present (CI fetches them).
fn assets() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("BODYMARK_ASSETS") {
        return Some(PathBuf::from(p));
    }
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/anny");
    if repo.join("data/mpfb2/3dobjs/base.obj").is_file() {
        return Some(repo);
    }
    eprintln!("skipping: body assets missing (run scripts/fetch-assets.sh)");
    None
}

#[test]
fn synthetic_bodies_score_zero_against_themselves_and_20mm_when_moved_2cm() {
    let Some(assets) = assets() else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    ok(&bodymark(
        &[
            "synth",
            "--count",
            "4",
            "--seed",
            "5",
            "--vertices",
            "2048",
            "--out",
            "synth",
            "--assets",
            assets.to_str().unwrap(),
            "-q",
        ],
        tmp.path(),
    ));
    ok(&bodymark(
        &[
            "eval", "--truth", "synth", "--pred", "synth", "--report", "self", "-q",
        ],
        tmp.path(),
    ));
    let r = Report::read(&tmp.path().join("self")).unwrap();
    let o = overall(&r, 0);
    assert_eq!(o.truths, 4 * 44);
    assert_eq!(o.geodesic_norm.unwrap().max, 0.0);
    assert_eq!(o.euclidean_mm.unwrap().max, 0.0);
    assert_eq!(o.pck_001, 1.0);
    // Every landmark walked 2 cm along the body surface.
    let ds = Dataset::open(&tmp.path().join("synth")).unwrap();
    let moved = tmp.path().join("moved");
    std::fs::create_dir_all(&moved).unwrap();
    for s in &ds.samples {
        let mesh = s.load_mesh().unwrap();
        let bvh = bodymark_mesh::bvh::Bvh::new(&mesh);
        let walker = SurfaceWalker::new(&mesh);
        let mut file = s.load_truth().unwrap();
        for (i, rec) in file.landmarks.iter_mut().enumerate() {
            let hit = bvh.closest_point(DVec3::from_array(rec.position));
            let f = hit.point.face as usize;
            let [x, y, _] = mesh.triangle(f);
            let u = (y - x).normalize();
            let v = mesh.face_normal(f).cross(u);
            // The resampled bodies have a few tiny holes: turn until the walk misses them.
            let end = (0..12)
                .map(|k| {
                    let a = 1.3 * i as f64 + 0.5 * k as f64;
                    walker
                        .walk(&hit.point, u * a.cos() + v * a.sin(), 0.02)
                        .unwrap()
                })
                .find(|e| !e.hit_boundary)
                .unwrap_or_else(|| panic!("{} {}: every walk hit a hole", s.stem, rec.name));
            rec.position = end.position.to_array();
        }
        file.write(&moved.join(format!("{}.landmarks.json", s.stem)), false)
            .unwrap();
    }
    ok(&bodymark(
        &[
            "eval",
            "--truth",
            "synth",
            "--pred",
            "moved",
            "--report",
            "moved-rep",
            "-q",
        ],
        tmp.path(),
    ));
    let r = Report::read(&tmp.path().join("moved-rep")).unwrap();
    let g = overall(&r, 0).geodesic_mm.unwrap();
    eprintln!("synthetic bodies, landmarks walked 20 mm: geodesic error {g:?}");
    assert!((g.mean - 20.0).abs() <= 1.0, "mean {} mm", g.mean);
    assert!(g.median > 19.0 && g.max < 21.0, "{g:?}");
}

#[test]
fn dataset_helpers_see_the_fixture() {
    let tmp = tempfile::tempdir().unwrap();
    let data: PathBuf = tmp.path().join("data");
    shape_dataset(&data);
    let ds = Dataset::open(&data).unwrap();
    assert_eq!(ds.len(), 3);
    assert!(ds.check(true).is_empty(), "{:?}", ds.check(true));
}
