//! Directory mode of `detect` (issue 13, item 4): every format single-file mode reads
//! (`.ply.gz` too), colliding stems kept apart, a malformed `dataset.json` only warned about,
//! `--skip-existing` resumes without recomputing, a plain rerun says "exists" once, two
//! concurrent runs into one `--out` share the work, and the summary goes to stderr.

mod common;
use bodymark_data::format::LandmarkFile;
use bodymark_mesh::shapes;
use common::{bodymark, stderr};
use std::io::Write as _;
use std::path::Path;
use std::process::{Command, Stdio};

/// A small sphere: the `random-vertex` baseline places 44 landmarks on it in milliseconds.
fn sphere(dir: &Path, name: &str) {
    let mesh = shapes::icosphere(0.5, 2);
    let (plain, gz) = match name.strip_suffix(".gz") {
        Some(p) => (p, true),
        None => (name, false),
    };
    let format = bodymark_mesh::io::Format::from_path(Path::new(plain)).unwrap();
    let bytes = bodymark_mesh::io::encode(&mesh, format).unwrap();
    let bytes = if gz {
        let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        e.write_all(&bytes).unwrap();
        e.finish().unwrap()
    } else {
        bytes
    };
    std::fs::write(dir.join(name), bytes).unwrap();
}

fn detect_dir(d: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["detect", "in", "--out", "out", "--method", "random-vertex"];
    args.extend_from_slice(extra);
    bodymark(&args, d)
}

fn landmarks(p: &Path) -> usize {
    LandmarkFile::read(p)
        .unwrap_or_else(|e| panic!("{e}"))
        .landmarks
        .len()
}

#[test]
fn gz_meshes_colliding_stems_and_a_malformed_dataset_json() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir(d.join("in")).unwrap();
    sphere(&d.join("in"), "a.ply.gz");
    sphere(&d.join("in"), "b.obj.gz");
    sphere(&d.join("in"), "s.ply");
    sphere(&d.join("in"), "s.obj");
    std::fs::write(d.join("in/dataset.json"), "{\"samples\": [oops").unwrap();
    let o = detect_dir(d, &[]);
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    // The malformed dataset.json is a warning naming it and the JSON error.
    assert!(
        e.contains("dataset.json") && e.contains("malformed JSON"),
        "{e}"
    );
    // The colliding stems are reported and both outputs are kept apart.
    assert!(e.contains("s.ply and s.obj"), "{e}");
    for n in [
        "a.landmarks.json",
        "b.landmarks.json",
        "s.ply.landmarks.json",
        "s.obj.landmarks.json",
    ] {
        assert_eq!(landmarks(&d.join("out").join(n)), 44, "{n}");
    }
    assert!(!d.join("out/s.landmarks.json").exists());
    // The summary is on stderr with the right grammar.
    assert!(e.contains("4 meshes") && e.contains("4 written"), "{e}");

    // A directory of only .ply.gz.
    std::fs::create_dir(d.join("gz")).unwrap();
    sphere(&d.join("gz"), "only.ply.gz");
    let o = bodymark(
        &[
            "detect",
            "gz",
            "--out",
            "gzout",
            "--method",
            "random-vertex",
        ],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("1 mesh "), "{}", stderr(&o));
    assert_eq!(landmarks(&d.join("gzout/only.landmarks.json")), 44);
}

#[test]
fn reruns_skip_existing_and_report_failures_once() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir(d.join("in")).unwrap();
    for n in ["a.ply", "b.ply", "c.ply"] {
        sphere(&d.join("in"), n);
    }
    let o = detect_dir(d, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = d.join("out");
    let snapshot = |n: &str| {
        let p = out.join(n);
        (
            std::fs::read(&p).unwrap(),
            std::fs::metadata(&p).unwrap().modified().unwrap(),
        )
    };
    let a = snapshot("a.landmarks.json");
    std::thread::sleep(std::time::Duration::from_millis(20));

    // A plain rerun: one message suggesting --skip-existing or --force, not 3 failures.
    let o = detect_dir(d, &[]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("--skip-existing") && e.contains("--force"),
        "{e}"
    );
    assert!(!e.contains("failed"), "{e}");
    assert_eq!(snapshot("a.landmarks.json"), a);

    // --skip-existing: valid outputs kept untouched, an invalid one computed again, exit 0.
    std::fs::write(
        out.join("b.landmarks.json"),
        "{\"mesh\": \"b.ply\", \"landm",
    )
    .unwrap();
    std::fs::remove_file(out.join("c.landmarks.json")).unwrap();
    let o = detect_dir(d, &["--skip-existing"]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{e}");
    assert_eq!(
        snapshot("a.landmarks.json"),
        a,
        "a valid output was rewritten"
    );
    assert!(
        e.contains("b.landmarks.json") && e.contains("invalid"),
        "{e}"
    );
    assert!(e.contains("2 written") && e.contains("1 kept"), "{e}");
    assert_eq!(landmarks(&out.join("b.landmarks.json")), 44);
    assert_eq!(landmarks(&out.join("c.landmarks.json")), 44);
    // All done: exit 0, nothing written.
    let o = detect_dir(d, &["--skip-existing"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).contains("0 written"), "{}", stderr(&o));

    // A mesh that fails: its path is printed once, the run exits 1.
    std::fs::write(d.join("in/bad.ply"), "ply\nformat ascii 1.0\nend_header\n").unwrap();
    let o = detect_dir(d, &["--skip-existing"]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert_eq!(e.matches("bad.ply").count(), 1, "{e}");
    assert!(e.contains("1 mesh failed"), "{e}");
}

#[test]
fn two_concurrent_runs_into_one_out_share_the_work() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir(d.join("in")).unwrap();
    let n = 8;
    for i in 0..n {
        sphere(&d.join("in"), &format!("m{i}.ply"));
    }
    let spawn = || {
        Command::new(env!("CARGO_BIN_EXE_bodymark"))
            .args([
                "detect",
                "in",
                "--out",
                "out",
                "--method",
                "random-vertex",
                "--skip-existing",
            ])
            .current_dir(d)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (a, b) = (spawn(), spawn());
    let mut written = 0;
    for c in [a, b] {
        let o = c.wait_with_output().unwrap();
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(0), "{e}");
        let at = e
            .find(" written")
            .unwrap_or_else(|| panic!("no summary: {e}"));
        let digits: String = e[..at]
            .chars()
            .rev()
            .take_while(char::is_ascii_digit)
            .collect();
        let w: usize = digits.chars().rev().collect::<String>().parse().unwrap();
        written += w;
    }
    assert_eq!(written, n, "outputs computed twice or not at all");
    let mut names: Vec<String> = std::fs::read_dir(d.join("out"))
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names.len(), n, "claims or temporary files left: {names:?}");
    for name in &names {
        assert_eq!(landmarks(&d.join("out").join(name)), 44);
    }
}
