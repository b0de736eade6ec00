//! `bodymark view` end to end against the built binary: a page that holds the mesh, every
//! landmark and the catalog, written beside the mesh by default and never over a file without
//! `--force`; inputs that do not fit refused with the file named; a dataset directory gives a
//! page and a thumbnail per mesh, an index, and goes on past a bad mesh. (The page itself is
//! tested in headless Chromium by python/tests/test_view.py.)

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn run(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_bodymark"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run bodymark")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn a_page_beside_the_mesh_with_its_landmarks_and_no_overwrite() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::copy(repo().join("examples/body.ply"), d.join("body.ply")).unwrap();
    let o = run(&["detect", "body.ply", "-q"], d);
    assert!(o.status.success(), "{}", stderr(&o));
    // the landmarks beside the mesh are found by default
    let o = run(&["view", "body.ply"], d);
    assert!(o.status.success(), "{}", stderr(&o));
    let page = std::fs::read_to_string(d.join("body.view.html")).unwrap();
    let lf = bodymark_data::format::LandmarkFile::read(&d.join("body.landmarks.json")).unwrap();
    assert_eq!(lf.landmarks.len(), 44);
    for l in &lf.landmarks {
        assert!(
            page.contains(&format!("\"name\":\"{}\"", l.name)),
            "{}",
            l.name
        );
    }
    assert!(page.contains("\"full_vertices\":4000") && page.contains("Three.js Authors"));
    // not replaced without --force
    let before = std::fs::metadata(d.join("body.view.html"))
        .unwrap()
        .modified()
        .unwrap();
    let o = run(&["view", "body.ply", "-q"], d);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("body.view.html"), "{}", stderr(&o));
    let after = std::fs::metadata(d.join("body.view.html"))
        .unwrap()
        .modified()
        .unwrap();
    assert_eq!(before, after);
    assert!(run(&["view", "body.ply", "-q", "--force"], d)
        .status
        .success());
}

#[test]
fn inputs_that_do_not_fit_are_refused_with_the_file_named() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::copy(repo().join("examples/body.ply"), d.join("body.ply")).unwrap();
    std::fs::write(
        d.join("p.parts.json"),
        r#"{"mesh":"x","parts":["head"],"labels":[0,0,0]}"#,
    )
    .unwrap();
    let o = run(
        &[
            "view",
            "body.ply",
            "--parts",
            "p.parts.json",
            "-o",
            "v.html",
        ],
        d,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("3 labels") && stderr(&o).contains("body.ply"),
        "{}",
        stderr(&o)
    );
    assert!(!d.join("v.html").exists());
    let o = run(&["view", "nothere.ply"], d);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("nothere.ply"), "{}", stderr(&o));
}

#[test]
fn a_dataset_gives_pages_thumbnails_and_an_index_past_a_bad_mesh() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let data = d.join("data");
    std::fs::create_dir(&data).unwrap();
    std::fs::copy(repo().join("examples/body.ply"), data.join("a.ply")).unwrap();
    std::fs::write(data.join("b.ply"), "ply\nnonsense\n").unwrap();
    let o = run(&["view", "data", "-o", "pages"], d);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("b.ply"), "{}", stderr(&o));
    for f in ["a.html", "a.png", "index.html"] {
        assert!(d.join("pages").join(f).is_file(), "{f}");
    }
    let index = std::fs::read_to_string(d.join("pages/index.html")).unwrap();
    assert!(index.contains("href=\"a.html\"") && !index.contains("b.html"));
}
