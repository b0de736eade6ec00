//! Finding the asset folder (`scripts/fetch-assets.sh` unpacks it) and the files in it.
//!
//! **Architecture invariant:** this module and the readers in [`crate::readers`] are the only
//! code of the crate that reads asset files.

use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// Name of the environment variable that points at the asset folder.
pub const ASSETS_ENV: &str = "BODYMARK_ASSETS";

/// The asset folder's path relative to the repository root.
pub const DEFAULT_ASSETS: &str = "assets/anny";

/// The asset folder (`assets/anny`, laid out as the `anny==0.6.2` wheel's `anny/` package with
/// only the files bodymark reads) and the paths of the files in it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AssetPaths {
    /// The folder holding `data/` (and `anny-0.6.2.dist-info/`).
    pub root: PathBuf,
}

impl AssetPaths {
    /// Find the assets: `explicit` (a `--assets DIR` flag) when given, else `$BODYMARK_ASSETS`,
    /// else `assets/anny` under the current directory or any of its ancestors, else
    /// `assets/anny` next to the running executable's repository (`target/<profile>/bodymark`
    /// → `../../assets/anny`).
    ///
    /// A folder is accepted when it holds `data/mpfb2/3dobjs/base.obj`; a folder that holds
    /// `anny/data/...` (an unzipped wheel) is accepted too.
    ///
    /// # Errors
    /// [`Error::AssetsNotFound`] naming every place tried and saying how to fetch the assets.
    pub fn discover(explicit: Option<&Path>) -> Result<AssetPaths> {
        let mut tried = Vec::new();
        if let Some(p) = explicit {
            return Self::accept(p).ok_or_else(|| Error::AssetsNotFound {
                tried: format!(
                    "--assets {} holds no data/mpfb2/3dobjs/base.obj",
                    p.display()
                ),
            });
        }
        if let Some(p) = std::env::var_os(ASSETS_ENV) {
            let p = PathBuf::from(p);
            return Self::accept(&p).ok_or_else(|| Error::AssetsNotFound {
                tried: format!(
                    "{ASSETS_ENV}={} holds no data/mpfb2/3dobjs/base.obj",
                    p.display()
                ),
            });
        }
        if let Ok(cwd) = std::env::current_dir() {
            for dir in cwd.ancestors() {
                let p = dir.join(DEFAULT_ASSETS);
                if let Some(a) = Self::accept(&p) {
                    return Ok(a);
                }
                tried.push(p.display().to_string());
                if dir.join(".git").exists() {
                    break;
                }
            }
        }
        if let Ok(exe) = std::env::current_exe() {
            for dir in exe.ancestors().skip(1).take(4) {
                let p = dir.join(DEFAULT_ASSETS);
                if let Some(a) = Self::accept(&p) {
                    return Ok(a);
                }
                tried.push(p.display().to_string());
            }
        }
        // The repository this crate was built from (tests, examples, `cargo run`).
        let here = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../..")
            .join(DEFAULT_ASSETS);
        if let Some(a) = Self::accept(&here) {
            return Ok(a);
        }
        tried.push(here.display().to_string());
        tried.dedup();
        Err(Error::AssetsNotFound {
            tried: format!("{ASSETS_ENV} is unset; looked in {}", tried.join(", ")),
        })
    }

    /// Like [`AssetPaths::discover`] with no flag, but `None` when the assets are missing and
    /// `$BODYMARK_ASSETS` is unset: tests that need the assets skip then (CI sets the variable
    /// or fetches to the default path, so there they run).
    ///
    /// # Panics
    /// When `$BODYMARK_ASSETS` is set but does not point at the assets (a broken CI setup
    /// should fail loudly, not skip).
    pub fn for_tests() -> Option<AssetPaths> {
        match Self::discover(None) {
            Ok(a) => Some(a),
            Err(e) => {
                if std::env::var_os(ASSETS_ENV).is_some() {
                    panic!("{e}");
                }
                eprintln!("skipping: the body assets are missing ({e})");
                None
            }
        }
    }

    fn accept(p: &Path) -> Option<AssetPaths> {
        if p.join("data/mpfb2/3dobjs/base.obj").is_file() {
            return Some(AssetPaths {
                root: p.to_path_buf(),
            });
        }
        if p.join("anny/data/mpfb2/3dobjs/base.obj").is_file() {
            return Some(AssetPaths {
                root: p.join("anny"),
            });
        }
        None
    }

    /// `data/` inside the root.
    pub fn data(&self) -> PathBuf {
        self.root.join("data")
    }
    /// `data/mpfb2/` (the CC0 MakeHuman assets).
    pub fn mpfb(&self) -> PathBuf {
        self.root.join("data/mpfb2")
    }
    /// The hm08 base mesh `data/mpfb2/3dobjs/base.obj`.
    pub fn base_obj(&self) -> PathBuf {
        self.mpfb().join("3dobjs/base.obj")
    }
    /// `data/mpfb2/targets/`.
    pub fn targets(&self) -> PathBuf {
        self.mpfb().join("targets")
    }
    /// A rig file in `data/mpfb2/rigs/standard/`.
    pub fn rig(&self, name: &str) -> PathBuf {
        self.mpfb().join("rigs/standard").join(name)
    }
    /// The hm08 mirror table.
    pub fn mirror(&self) -> PathBuf {
        self.mpfb().join("mesh_metadata/hm08.mirror")
    }
    /// A file in `data/shape_calibration/` (`boys.pth`, `girls.pth`).
    pub fn shape_calibration(&self, name: &str) -> PathBuf {
        self.data().join("shape_calibration").join(name)
    }
    /// `data/template_mesh_internal_cavities.pth`.
    pub fn cavities(&self) -> PathBuf {
        self.data().join("template_mesh_internal_cavities.pth")
    }
    /// `data/soma/base_body.obj` (regression fixture only).
    pub fn soma_base_body(&self) -> PathBuf {
        self.data().join("soma/base_body.obj")
    }
    /// The MPFB T-pose `data/mpfb2/poses/default_fk/t-pose.json`.
    pub fn t_pose(&self) -> PathBuf {
        self.mpfb().join("poses/default_fk/t-pose.json")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn explicit_missing_folder_says_how_to_fetch() {
        let dir = std::env::temp_dir().join("bodymark-no-such-assets");
        let e = AssetPaths::discover(Some(&dir)).unwrap_err().to_string();
        assert!(e.contains("scripts/fetch-assets.sh"), "{e}");
        assert!(e.contains("bodymark-no-such-assets"), "{e}");
    }
}
