//! Helpers shared by the CLI end-to-end tests: run the built `bodymark` binary.
#![allow(dead_code)] // each test file uses a different subset

use std::path::Path;
use std::process::{Command, Output};

/// Run the built `bodymark` binary with `args` in `dir`.
pub fn bodymark(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_bodymark"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run bodymark")
}

/// A command's standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Whether the synthetic-body assets are there (`$BODYMARK_ASSETS` or `assets/anny`); says how
/// to get them when they are not.
pub fn have_assets() -> bool {
    if std::env::var_os("BODYMARK_ASSETS").is_some() {
        return true;
    }
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    if repo
        .join("assets/anny/data/mpfb2/3dobjs/base.obj")
        .is_file()
    {
        return true;
    }
    eprintln!("skipping: body assets missing (run scripts/fetch-assets.sh)");
    false
}
