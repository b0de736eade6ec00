//! Output safety (issue 13, items 3 and 6): a closed or full standard output never panics,
//! `-o` onto a FIFO or a symlink writes through it and never replaces it, `-o` into a
//! missing directory fails before the work naming the user's path, stale temporary files
//! of killed runs are removed, and one exit-code convention holds.

mod common;
use bodymark_data::format::LandmarkFile;
use bodymark_mesh::shapes;
use common::{bodymark, stderr};
use std::os::unix::fs::FileTypeExt as _;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_bodymark"))
}

/// A small sphere: the `random-vertex` baseline places 44 landmarks on it in milliseconds.
fn sphere(dir: &Path, name: &str) {
    bodymark_mesh::io::write(&dir.join(name), &shapes::icosphere(0.5, 2)).unwrap();
}

fn assert_no_panic(e: &str, what: &str) {
    assert!(
        !e.contains("panicked") && !e.contains("RUST_BACKTRACE"),
        "{what}: panic: {e}"
    );
}

#[test]
fn closed_stdout_ends_quietly_with_status_0() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    sphere(d, "s.ply");
    let cases: [&[&str]; 2] = [
        &["methods", "--landmarks"],
        &[
            "detect",
            "s.ply",
            "-o",
            "x.json",
            "--method",
            "random-vertex",
        ],
    ];
    for args in cases {
        let mut child = bin()
            .args(args)
            .current_dir(d)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Close the read end before the program writes (like `| head -0`).
        drop(child.stdout.take());
        let o = child.wait_with_output().unwrap();
        let e = stderr(&o);
        assert_no_panic(&e, &args.join(" "));
        assert_eq!(o.status.code(), Some(0), "{args:?}: {e}");
        assert!(!e.contains("error"), "{args:?}: {e}");
    }
    // The detection's output was written before the summary hit the closed pipe.
    assert_eq!(
        LandmarkFile::read(&d.join("x.json"))
            .unwrap()
            .landmarks
            .len(),
        44
    );
}

#[test]
fn full_stdout_is_a_one_line_error_with_status_1() {
    let dir = tempfile::tempdir().unwrap();
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let o = bin()
        .args(["methods"])
        .current_dir(dir.path())
        .stdout(Stdio::from(full))
        .output()
        .unwrap();
    let e = stderr(&o);
    assert_no_panic(&e, "/dev/full");
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert_eq!(e.trim().lines().count(), 1, "{e}");
    assert!(e.contains("standard output") && e.contains("space"), "{e}");
}

#[test]
fn a_fifo_as_output_receives_the_bytes_and_stays_a_fifo() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    sphere(d, "s.ply");
    let fifo = d.join("pipe.json");
    let ok = Command::new("mkfifo").arg(&fifo).status().unwrap();
    assert!(ok.success(), "mkfifo failed");
    for force in [false, true] {
        let (tx, rx) = std::sync::mpsc::channel();
        let reader_path = fifo.clone();
        std::thread::spawn(move || {
            let _ = tx.send(std::fs::read(&reader_path));
        });
        let mut args = vec![
            "detect",
            "s.ply",
            "-o",
            "pipe.json",
            "--method",
            "random-vertex",
            "-q",
        ];
        if force {
            args.push("--force");
        }
        let o = bodymark(&args, d);
        assert!(o.status.success(), "force {force}: {}", stderr(&o));
        // A reader that never gets the bytes (the FIFO was replaced) fails, not hangs.
        let bytes = rx
            .recv_timeout(Duration::from_secs(30))
            .expect("the FIFO's reader got nothing")
            .unwrap();
        let f: LandmarkFile = serde_json::from_slice(&bytes).unwrap();
        assert_eq!(f.landmarks.len(), 44);
        let t = std::fs::symlink_metadata(&fifo).unwrap().file_type();
        assert!(t.is_fifo(), "force {force}: the FIFO was replaced");
    }
}

#[test]
fn a_symlink_as_output_stays_a_symlink_and_its_target_gets_the_data() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    sphere(d, "s.ply");
    std::fs::create_dir(d.join("real")).unwrap();
    std::os::unix::fs::symlink("real/x.json", d.join("link.json")).unwrap();
    // Dangling at first: the target is created; then replaced with --force.
    for extra in [None, Some("--force")] {
        let mut args = vec![
            "detect",
            "s.ply",
            "-o",
            "link.json",
            "--method",
            "random-vertex",
            "-q",
        ];
        args.extend(extra);
        let o = bodymark(&args, d);
        assert!(o.status.success(), "{extra:?}: {}", stderr(&o));
        let t = std::fs::symlink_metadata(d.join("link.json"))
            .unwrap()
            .file_type();
        assert!(t.is_symlink(), "{extra:?}: the symlink was replaced");
        assert_eq!(
            LandmarkFile::read(&d.join("real/x.json"))
                .unwrap()
                .landmarks
                .len(),
            44
        );
    }
    // Without --force an existing target is refused (bad usage: status 2).
    let o = bodymark(
        &[
            "detect",
            "s.ply",
            "-o",
            "link.json",
            "--method",
            "random-vertex",
        ],
        d,
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--force"), "{}", stderr(&o));
}

#[test]
fn output_into_a_missing_directory_fails_before_the_work() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // The mesh is unreadable: an error about the output proves it was checked first.
    std::fs::write(
        d.join("bad.ply"),
        "ply\nformat ascii 1.0\nelement vertex 0\nend_header\n",
    )
    .unwrap();
    let o = bodymark(&["detect", "bad.ply", "-o", "nowhere/x.json"], d);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("nowhere/x.json") && e.contains("does not exist"),
        "{e}"
    );
    assert!(!e.contains(".x.json.tmp"), "names the temporary file: {e}");
    assert!(!e.contains("empty"), "ran the work first: {e}");
}

#[test]
fn stale_temporary_files_of_dead_processes_are_removed() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    sphere(d, "s.ply");
    std::fs::create_dir(d.join("out")).unwrap();
    // What a run killed mid-write leaves (no Linux PID is above 2^22).
    let stale = d.join("out/.x.json.tmp4999999");
    std::fs::write(&stale, b"{\"half").unwrap();
    let o = bodymark(
        &[
            "detect",
            "s.ply",
            "-o",
            "out/x.json",
            "--method",
            "random-vertex",
            "-q",
        ],
        d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stale.exists(), "the stale temporary file is still there");
    let left: Vec<_> = std::fs::read_dir(d.join("out"))
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .collect();
    assert_eq!(left, ["x.json"], "{left:?}");
}

#[test]
fn one_exit_code_convention_and_causes_printed_once() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    sphere(d, "s.ply");
    // An existing output without --force is bad usage in every command: status 2.
    std::fs::write(d.join("s.parts.json"), "{}").unwrap();
    std::fs::write(d.join("s.landmarks.json"), "{}").unwrap();
    std::fs::write(d.join("s.png"), "x").unwrap();
    for args in [
        &["detect", "s.ply", "--method", "random-vertex"][..],
        &["segment", "s.ply"][..],
        &["render", "s.ply"][..],
    ] {
        let o = bodymark(args, d);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert!(e.contains("--force"), "{args:?}: {e}");
    }
    // A missing input: status 2, and its cause is not repeated on further lines.
    for args in [
        &["detect", "missing.ply"][..],
        &["segment", "missing.ply"][..],
        &["info", "missing.ply"][..],
    ] {
        let o = bodymark(args, d);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert_eq!(
            e.matches("missing.ply").count(),
            1,
            "{args:?}: the cause is repeated: {e}"
        );
    }
    // The convention is in the top-level help.
    let o = bodymark(&["--help"], d);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("Exit status") && out.contains("bad input"),
        "{out}"
    );
}
