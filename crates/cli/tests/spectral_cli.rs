//! `bodymark describe`, `eigen`, `geodesic`, `canonical` and `bench` end to end, against the
//! built binary, on small analytic meshes.

mod common;
use bodymark_mesh::{io, shapes};
use common::{bodymark, stderr};
use std::path::Path;

fn ok(args: &[&str], dir: &Path) {
    let o = bodymark(args, dir);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
}

fn fails(args: &[&str], dir: &Path, needle: &str) {
    let o = bodymark(args, dir);
    assert!(!o.status.success(), "{args:?} should fail");
    let e = stderr(&o);
    assert!(e.contains(needle), "{args:?}: expected '{needle}' in: {e}");
}

/// Header and rows of a CSV file.
fn csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap()).collect())
        .collect();
    (header, rows)
}

fn sphere(dir: &Path) -> &'static str {
    // 642 vertices, unit radius.
    io::write(&dir.join("s.ply"), &shapes::icosphere(1.0, 3)).unwrap();
    "s.ply"
}

#[test]
fn eigen_writes_the_sphere_spectrum_and_vectors() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let s = sphere(d);
    ok(
        &[
            "eigen",
            s,
            "--k",
            "9",
            "-o",
            "vals.txt",
            "--vectors",
            "vecs.csv",
        ],
        d,
    );
    let vals: Vec<f64> = std::fs::read_to_string(d.join("vals.txt"))
        .unwrap()
        .lines()
        .map(|l| l.parse().unwrap())
        .collect();
    assert_eq!(vals.len(), 9);
    assert!(vals[0].abs() < 1e-8);
    for v in &vals[1..4] {
        assert!((v - 2.0).abs() < 0.05, "{vals:?}");
    }
    for v in &vals[4..9] {
        assert!((v - 6.0).abs() < 0.2, "{vals:?}");
    }
    assert!(vals.windows(2).all(|w| w[0] <= w[1]));
    let (h, rows) = csv(&d.join("vecs.csv"));
    assert_eq!(h.len(), 9);
    assert_eq!(h[0], "phi_0");
    assert_eq!(rows.len(), 642);
    // The first eigenvector is constant.
    let c = rows[0][0];
    assert!(rows.iter().all(|r| (r[0] - c).abs() < 1e-6 * c.abs()));
    // Never overwrites without --force; refuses too many pairs and bad tolerances.
    fails(&["eigen", s, "--k", "9", "-o", "vals.txt"], d, "--force");
    ok(&["eigen", s, "--k", "3", "-o", "vals.txt", "--force"], d);
    fails(
        &["eigen", s, "--k", "700", "-o", "v2.txt"],
        d,
        "642 vertices",
    );
    fails(&["eigen", s, "-o", s, "--force"], d, "input");
    fails(&["eigen", "missing.ply", "-o", "v3.txt"], d, "missing.ply");
}

#[test]
fn describe_writes_one_row_per_vertex_with_named_columns() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let s = sphere(d);
    ok(
        &[
            "describe",
            s,
            "--descriptor",
            "hks",
            "--k",
            "25",
            "-o",
            "hks.csv",
        ],
        d,
    );
    let (h, rows) = csv(&d.join("hks.csv"));
    assert_eq!(h.len(), 31);
    assert_eq!(
        (h[0].as_str(), h[1].as_str(), h[30].as_str()),
        ("vertex", "hks_0", "hks_29")
    );
    assert_eq!(rows.len(), 642);
    assert_eq!(rows[641][0], 641.0);
    // HKS on a round sphere is nearly the same at every vertex.
    for c in 1..31 {
        let (lo, hi) = rows
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), r| (a.min(r[c]), b.max(r[c])));
        assert!(hi - lo < 0.05 * hi.abs(), "column {c}: {lo}..{hi}");
    }
    ok(&["describe", s, "-d", "curvature", "-o", "curv.csv"], d);
    let (h, rows) = csv(&d.join("curv.csv"));
    assert_eq!(h[1..3], ["k1".to_string(), "k2".to_string()]);
    assert!(rows
        .iter()
        .all(|r| (r[1] - 1.0).abs() < 0.05 && (r[2] - 1.0).abs() < 0.05));
    ok(
        &[
            "describe", s, "-d", "sdf", "--cones", "60,120", "-o", "sdf.csv",
        ],
        d,
    );
    let (h, rows) = csv(&d.join("sdf.csv"));
    assert_eq!(h, ["vertex", "sdf_60", "sdf_120"]);
    // A sphere's shape diameter is about its diameter.
    assert!(
        rows.iter().all(|r| r[1] > 1.8 && r[1] < 2.05),
        "{:?}",
        rows[0]
    );
    for (desc, cols) in [("sihks", 8), ("wks", 8), ("gcircle", 8)] {
        let out = format!("{desc}.csv");
        ok(
            &[
                "describe", s, "-d", desc, "--k", "30", "--dims", "8", "-o", &out,
            ],
            d,
        );
        let (h, rows) = csv(&d.join(&out));
        assert_eq!(h.len(), cols + 1, "{desc}");
        assert!(rows.iter().flatten().all(|v| v.is_finite()), "{desc}");
    }
    ok(
        &[
            "describe", s, "-d", "adf", "--k", "30", "--times", "0.1,1", "-o", "adf.csv",
        ],
        d,
    );
    assert_eq!(csv(&d.join("adf.csv")).0, ["vertex", "adf_0", "adf_1"]);
    fails(&["describe", s, "-d", "hks", "-o", "hks.csv"], d, "--force");
    fails(
        &[
            "describe",
            s,
            "-d",
            "curvature",
            "--dims",
            "3",
            "-o",
            "x.csv",
        ],
        d,
        "--dims",
    );
    fails(
        &["describe", s, "-d", "sdf", "--cones", "200", "-o", "x.csv"],
        d,
        "cone",
    );
    fails(&["describe", s, "-d", "nope", "-o", "x.csv"], d, "nope");
}

#[test]
fn geodesic_and_canonical() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let s = sphere(d);
    let mesh = shapes::icosphere(1.0, 3);
    let p0 = mesh.positions[0];
    for method in ["heat", "fmm", "dijkstra"] {
        let out = format!("{method}.csv");
        ok(
            &["geodesic", s, "--from", "0", "--method", method, "-o", &out],
            d,
        );
        let (h, rows) = csv(&d.join(&out));
        assert_eq!(h, ["vertex", "distance"]);
        assert_eq!(rows.len(), 642);
        assert_eq!(rows[0][1], 0.0);
        for (i, r) in rows.iter().enumerate() {
            let exact = p0.dot(mesh.positions[i]).clamp(-1.0, 1.0).acos();
            assert!(
                (r[1] - exact).abs() < 0.1 * std::f64::consts::PI,
                "{method} vertex {i}"
            );
        }
    }
    fails(
        &["geodesic", s, "--from", "642", "-o", "g.csv"],
        d,
        "642 vertices",
    );
    fails(
        &["geodesic", s, "--from", "0", "-o", "heat.csv"],
        d,
        "--force",
    );
    ok(&["canonical", s, "--landmarks", "40", "-o", "c.ply"], d);
    let c = io::read(&d.join("c.ply")).unwrap();
    assert_eq!(c.faces, mesh.faces);
    // A sphere's canonical form is centred and still round-ish: all points at similar radii.
    let r: Vec<f64> = c.positions.iter().map(|p| p.length()).collect();
    let mean = r.iter().sum::<f64>() / r.len() as f64;
    assert!(
        r.iter().all(|x| (x - mean).abs() < 0.25 * mean),
        "radii around {mean}"
    );
    fails(&["canonical", s, "-o", "c.ply"], d, "--force");
    fails(&["canonical", s, "-o", "c.xyz"], d, "extension");
}

#[test]
fn bench_runs_on_a_given_mesh_and_prints_json() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let s = sphere(d);
    let o = bodymark(
        &[
            "--threads",
            "1",
            "bench",
            "--mesh",
            s,
            "--max-vertices",
            "0",
            "--k",
            "20",
            "--repeat",
            "1",
            "--sources",
            "2",
            "--quick",
            "--json",
            "--write-meshes",
            "m",
        ],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let m = &v["meshes"][0];
    assert_eq!(m["vertices"], 642);
    for key in [
        "eigen_k20",
        "hks30",
        "heat_solve",
        "descriptors108",
        "smacof300",
    ] {
        assert!(m["seconds"][key].as_f64().unwrap() >= 0.0, "{key}");
    }
    assert!((m["eigenvalues"][1].as_f64().unwrap() - 2.0).abs() < 0.05);
    assert!(d.join("m/s.obj").exists());
    // The mesh file is never overwritten.
    let o = bodymark(
        &[
            "bench",
            "--mesh",
            s,
            "--max-vertices",
            "0",
            "--quick",
            "--write-meshes",
            "m",
        ],
        d,
    );
    assert!(!o.status.success() && stderr(&o).contains("exists"));
}
