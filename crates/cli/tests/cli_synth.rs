//! `bodymark synth` end to end: files, determinism across thread counts, refusal to overwrite,
//! clear errors. Needs the body assets (skips when they are missing and BODYMARK_ASSETS is
//! unset; CI fetches them).

mod common;
use common::have_assets;
use std::path::{Path, PathBuf};
use std::process::Command;

fn bodymark() -> Command {
    Command::new(env!("CARGO_BIN_EXE_bodymark"))
}

fn run_ok(args: &[&str]) -> String {
    let out = bodymark().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "bodymark {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let p: PathBuf = e.unwrap().path();
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

#[test]
fn synth_writes_a_reproducible_dataset() {
    if !have_assets() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let a = tmp.path().join("a");
    let b = tmp.path().join("b");
    let (sa, sb) = (a.to_str().unwrap(), b.to_str().unwrap());
    run_ok(&[
        "synth",
        "--count",
        "3",
        "--seed",
        "4",
        "--vertices",
        "600",
        "--out",
        sa,
        "-q",
        "--threads",
        "2",
    ]);
    run_ok(&[
        "synth",
        "--count",
        "3",
        "--seed",
        "4",
        "--vertices",
        "600",
        "--out",
        sb,
        "-q",
        "--threads",
        "1",
    ]);
    let fa = files(&a);
    // per sample: mesh, landmarks, parts14, parts17, true measurements; plus dataset.json
    assert_eq!(
        fa.len(),
        3 * 5 + 1,
        "{:?}",
        fa.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    assert!(
        fa == files(&b),
        "same seed, different thread counts: files differ"
    );
    let lm: serde_json::Value =
        serde_json::from_slice(&std::fs::read(a.join("000002.landmarks.json")).unwrap()).unwrap();
    assert_eq!(lm["landmarks"].as_array().unwrap().len(), 44);
    assert_eq!(lm["mesh"], "000002.ply");
    let ms =
        bodymark_data::format::MeasurementFile::read(&a.join("000002.measurements.json")).unwrap();
    assert!(
        ms.measurements.len() >= 60,
        "{} true measurements",
        ms.measurements.len()
    );
    assert_eq!(ms.get("stature").unwrap().unit, "mm");
    let ds: serde_json::Value =
        serde_json::from_slice(&std::fs::read(a.join("dataset.json")).unwrap()).unwrap();
    let s0 = &ds["samples"][0];
    assert_eq!(s0["stem"], "000000");
    assert!(
        s0["subject"].is_string()
            && s0["pose"].is_string()
            && s0["phenotype"]["gender"].is_number()
    );
    let mesh = bodymark_mesh::io::read(&a.join("000001.ply")).unwrap();
    // about K: a few split vertices may come on top (closed 2-manifold resampling)
    assert!(
        mesh.vertex_count().abs_diff(600) <= 600 / 25,
        "{}",
        mesh.vertex_count()
    );
    let t = bodymark_mesh::topology::Topology::new(&mesh);
    assert!(t.is_closed() && t.is_manifold() && t.components().len() == 1);
    let parts: serde_json::Value =
        serde_json::from_slice(&std::fs::read(a.join("000001.parts.json")).unwrap()).unwrap();
    assert_eq!(
        parts["labels"].as_array().unwrap().len(),
        mesh.vertex_count()
    );
}

#[test]
fn synth_refuses_a_non_empty_directory_without_force() {
    if !have_assets() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("keep.txt"), "x").unwrap();
    let d = tmp.path().to_str().unwrap();
    let out = bodymark()
        .args(["synth", "--count", "1", "--out", d, "-q"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("not empty") && err.contains("--force"),
        "{err}"
    );
    run_ok(&[
        "synth",
        "--count",
        "1",
        "--out",
        d,
        "-q",
        "--force",
        "--vertices",
        "400",
        "--poses",
        "rest",
    ]);
    assert!(tmp.path().join("000000.ply").is_file() && tmp.path().join("keep.txt").is_file());
}

#[test]
fn synth_explains_bad_options_and_missing_assets() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path().join("o");
    let d = d.to_str().unwrap();
    let out = bodymark()
        .args([
            "synth",
            "--count",
            "1",
            "--out",
            d,
            "--poses",
            "walk,moonwalk",
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("moonwalk") && err.contains("arms_crossed"),
        "{err}"
    );
    let out = bodymark()
        .args(["synth", "--count", "1", "--out", d, "--augment", "blur"])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown augmentation 'blur'"));
    let out = bodymark()
        .args([
            "synth",
            "--count",
            "1",
            "--out",
            d,
            "--local-changes",
            "1.5",
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr)
            .contains("--local-changes 1.5: expected a value from 0 to 1"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = bodymark()
        .args([
            "synth",
            "--count",
            "1",
            "--out",
            d,
            "--assets",
            "/nonexistent/anny",
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("scripts/fetch-assets.sh") && err.contains("/nonexistent/anny"),
        "{err}"
    );
}
