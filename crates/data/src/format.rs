//! The sidecar files of the dataset format (`docs/evaluation.md`).
//!
//! * `NAME.landmarks.json` – [`LandmarkFile`] (ground truth, or what `detect` writes).
//! * `NAME.parts.json` – [`PartsFile`] (per-vertex body-part labels).
//! * `dataset.json` – [`DatasetMeta`] (subjects, poses, splits, provenance).
//! * `NAME.measurements.json` – [`MeasurementFile`] (what `measure` writes; ground truth
//!   from `synth`).
//!
//! Readers check every name against the [`catalog`](crate::catalog) and name the file in
//! their errors. Writers never overwrite a file unless asked to.

use crate::{catalog, Error, Result};
use bodymark_mesh::Units;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One landmark in a `.landmarks.json` file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LandmarkRecord {
    /// Catalog name.
    pub name: String,
    /// Point on (or within a few mm of) the surface, in the mesh's coordinates and units.
    pub position: [f64; 3],
    /// Nearest mesh vertex (optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vertex: Option<u32>,
    /// Confidence in `[0, 1]` (optional; predictions only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub confidence: Option<f64>,
}

/// The content of a `NAME.landmarks.json` file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct LandmarkFile {
    /// File name of the mesh these landmarks belong to (relative to the sidecar).
    pub mesh: String,
    /// Units of the positions.
    #[serde(default)]
    pub units: Units,
    /// The landmarks; a landmark absent here is not scored (ground truth) or a miss (prediction).
    pub landmarks: Vec<LandmarkRecord>,
    /// Free-form extra fields (method, model, timings, warnings, …) kept on read and write.
    #[serde(flatten)]
    pub extra: BTreeMap<String, serde_json::Value>,
}

impl LandmarkFile {
    /// The record named `name`, if present.
    pub fn get(&self, name: &str) -> Option<&LandmarkRecord> {
        self.landmarks.iter().find(|l| l.name == name)
    }

    /// Check every name against the catalog and every position for finiteness, and reject
    /// duplicates. `context` names the file in messages.
    ///
    /// # Errors
    /// [`Error::UnknownName`] or [`Error::Invalid`].
    pub fn check(&self, context: &Path) -> Result<()> {
        let ctx = context.display().to_string();
        let mut seen = std::collections::HashSet::new();
        for (i, l) in self.landmarks.iter().enumerate() {
            catalog::check_landmark(&l.name, &format!("{ctx}: landmark {i}"))?;
            if !seen.insert(l.name.as_str()) {
                return Err(Error::Invalid {
                    path: context.to_path_buf(),
                    message: format!("landmark '{}' appears more than once", l.name),
                });
            }
            if l.position.iter().any(|x| !x.is_finite()) {
                return Err(Error::Invalid {
                    path: context.to_path_buf(),
                    message: format!(
                        "landmark '{}' has a non-finite position {:?}",
                        l.name, l.position
                    ),
                });
            }
            if let Some(c) = l.confidence {
                if !(0.0..=1.0).contains(&c) {
                    return Err(Error::Invalid {
                        path: context.to_path_buf(),
                        message: format!(
                            "landmark '{}' has confidence {c}, outside [0, 1]",
                            l.name
                        ),
                    });
                }
            }
        }
        Ok(())
    }

    /// Every problem of this file, one message each (unlike [`LandmarkFile::check`], which
    /// stops at the first): unknown names with a suggestion, duplicates, non-finite
    /// positions, confidences outside `[0, 1]`.
    pub fn problems(&self) -> Vec<String> {
        let mut out = Vec::new();
        let mut seen = std::collections::HashSet::new();
        for (i, l) in self.landmarks.iter().enumerate() {
            if let Err(e) = catalog::check_landmark(&l.name, &format!("landmark {i}")) {
                out.push(e.to_string());
            }
            if !seen.insert(l.name.as_str()) {
                out.push(format!("landmark '{}' appears more than once", l.name));
            }
            if l.position.iter().any(|x| !x.is_finite()) {
                out.push(format!(
                    "landmark '{}' has a non-finite position {:?}",
                    l.name, l.position
                ));
            }
            if let Some(c) = l.confidence {
                if !(0.0..=1.0).contains(&c) {
                    out.push(format!(
                        "landmark '{}' has confidence {c}, outside [0, 1]",
                        l.name
                    ));
                }
            }
        }
        out
    }

    /// Read and check a `.landmarks.json` file.
    ///
    /// # Errors
    /// I/O, JSON, unknown names, duplicates or non-finite positions, naming the file.
    pub fn read(path: &Path) -> Result<LandmarkFile> {
        let f: LandmarkFile = read_json(path)?;
        f.check(path)?;
        Ok(f)
    }

    /// Write as pretty JSON. With `overwrite == false` an existing file is an error.
    ///
    /// # Errors
    /// I/O errors, or [`Error::Invalid`] when the file exists and `overwrite` is false.
    pub fn write(&self, path: &Path, overwrite: bool) -> Result<()> {
        write_json(path, self, overwrite)
    }
}

/// One measurement in a `NAME.measurements.json` file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MeasurementRecord {
    /// Catalog name ([`crate::measurements`]).
    pub name: String,
    /// The value, in `unit`.
    pub value: f64,
    /// `mm`, `m2`, `L` or `kg`.
    pub unit: String,
    /// The standard it follows and how it was taken.
    #[serde(default)]
    pub definition: String,
    /// The landmarks it read.
    #[serde(default)]
    pub landmarks: Vec<String>,
    /// Confidence in `[0, 1]`.
    #[serde(default = "one")]
    pub confidence: f64,
    /// What may be wrong with it (holes bridged, a landmark of low confidence, …).
    #[serde(default)]
    pub warnings: Vec<String>,
    /// The tape or length drawn on the body, in the mesh's coordinates and units (optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub path: Option<Vec<[f64; 3]>>,
}

fn one() -> f64 {
    1.0
}

/// The content of a `NAME.measurements.json` file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct MeasurementFile {
    /// File name of the mesh (relative to the sidecar).
    pub mesh: String,
    /// Units of the mesh (and of the `path`s); the values carry their own units.
    #[serde(default)]
    pub units: Units,
    /// The bodymark version that measured.
    #[serde(default)]
    pub bodymark_version: String,
    /// The measurements; one absent here was not taken.
    pub measurements: Vec<MeasurementRecord>,
    /// Free-form extra fields (landmark source, timings, warnings, …) kept on read and write.
    #[serde(flatten)]
    pub extra: BTreeMap<String, serde_json::Value>,
}

impl MeasurementFile {
    /// The record named `name`, if present.
    pub fn get(&self, name: &str) -> Option<&MeasurementRecord> {
        self.measurements.iter().find(|m| m.name == name)
    }

    /// Check every name and unit against the measurement catalog and every value for
    /// finiteness. `context` names the file in messages.
    ///
    /// # Errors
    /// [`Error::Invalid`] naming the measurement.
    pub fn check(&self, context: &Path) -> Result<()> {
        let bad = |message: String| Error::Invalid {
            path: context.to_path_buf(),
            message,
        };
        let mut seen = std::collections::HashSet::new();
        for m in &self.measurements {
            let Some(def) = crate::measurements::measurement(&m.name) else {
                return Err(bad(format!("unknown measurement '{}'", m.name)));
            };
            if !seen.insert(m.name.as_str()) {
                return Err(bad(format!(
                    "measurement '{}' appears more than once",
                    m.name
                )));
            }
            if m.unit != def.unit {
                return Err(bad(format!(
                    "measurement '{}' is in '{}'; bodymark writes it in '{}'",
                    m.name, m.unit, def.unit
                )));
            }
            if !m.value.is_finite() {
                return Err(bad(format!(
                    "measurement '{}' is not a finite number",
                    m.name
                )));
            }
        }
        Ok(())
    }

    /// Read and check a `.measurements.json` file.
    ///
    /// # Errors
    /// I/O, JSON, unknown names, wrong units or non-finite values, naming the file.
    pub fn read(path: &Path) -> Result<MeasurementFile> {
        let f: MeasurementFile = read_json(path)?;
        f.check(path)?;
        Ok(f)
    }

    /// Write as pretty JSON. With `overwrite == false` an existing file is an error.
    ///
    /// # Errors
    /// I/O errors, or [`Error::Invalid`] when the file exists and `overwrite` is false.
    pub fn write(&self, path: &Path, overwrite: bool) -> Result<()> {
        write_json(path, self, overwrite)
    }
}

/// The sidecar path `DIR/STEM.measurements.json` for a mesh path `DIR/STEM.ext`.
pub fn measurements_path(mesh_path: &Path) -> PathBuf {
    sidecar(mesh_path, "measurements.json")
}

/// The content of a `NAME.parts.json` file: per-vertex part labels.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, Default)]
pub struct PartsFile {
    /// File name of the mesh.
    pub mesh: String,
    /// Part names (from the catalog's `PARTS8`, `PARTS14` or `PARTS17`).
    pub parts: Vec<String>,
    /// `labels[i]` indexes `parts` for vertex `i`; `-1` means unlabelled.
    pub labels: Vec<i32>,
}

impl PartsFile {
    /// Check part names and label ranges; `vertex_count`, when given, must match.
    ///
    /// # Errors
    /// [`Error::UnknownName`] or [`Error::Invalid`] naming `context`.
    pub fn check(&self, context: &Path, vertex_count: Option<usize>) -> Result<()> {
        let known = catalog::PARTS8
            .iter()
            .chain(&catalog::PARTS14)
            .chain(&catalog::PARTS17);
        let known: std::collections::HashSet<&str> = known.copied().collect();
        for p in &self.parts {
            if !known.contains(p.as_str()) {
                return Err(Error::UnknownName {
                    context: context.display().to_string(),
                    kind: "part",
                    name: p.clone(),
                    hint: String::new(),
                });
            }
        }
        let n = self.parts.len() as i32;
        if let Some((i, l)) = self
            .labels
            .iter()
            .enumerate()
            .find(|(_, &l)| l < -1 || l >= n)
        {
            return Err(Error::Invalid {
                path: context.to_path_buf(),
                message: format!(
                    "vertex {i} has label {l}, but there are only {n} parts (use -1 for none)"
                ),
            });
        }
        if let Some(v) = vertex_count {
            if v != self.labels.len() {
                return Err(Error::Invalid {
                    path: context.to_path_buf(),
                    message: format!("{} labels for a mesh of {v} vertices", self.labels.len()),
                });
            }
        }
        Ok(())
    }

    /// Read and check a `.parts.json` file.
    ///
    /// # Errors
    /// I/O, JSON, unknown part names or labels out of range.
    pub fn read(path: &Path) -> Result<PartsFile> {
        let f: PartsFile = read_json(path)?;
        f.check(path, None)?;
        Ok(f)
    }

    /// Write as compact JSON. With `overwrite == false` an existing file is an error.
    ///
    /// # Errors
    /// I/O errors, or an existing file without `overwrite`.
    pub fn write(&self, path: &Path, overwrite: bool) -> Result<()> {
        write_json(path, self, overwrite)
    }
}

/// One sample's entry in `dataset.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct SampleMeta {
    /// File stem shared by the mesh and its sidecars.
    pub stem: String,
    /// Subject id (samples of one subject never straddle a train/test split).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub subject: Option<String>,
    /// Pose family name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pose: Option<String>,
    /// Predefined split (`train`, `test`, …).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub split: Option<String>,
    /// Other fields (phenotype, augmentation, …), kept verbatim.
    #[serde(flatten)]
    pub extra: BTreeMap<String, serde_json::Value>,
}

/// The content of `dataset.json` (all fields optional).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct DatasetMeta {
    /// Dataset name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Per-sample metadata.
    #[serde(default)]
    pub samples: Vec<SampleMeta>,
    /// How it was made, licence.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
    /// Other fields, kept verbatim.
    #[serde(flatten)]
    pub extra: BTreeMap<String, serde_json::Value>,
}

impl DatasetMeta {
    /// Read `dataset.json`.
    ///
    /// # Errors
    /// I/O or JSON errors naming the file.
    pub fn read(path: &Path) -> Result<DatasetMeta> {
        read_json(path)
    }
    /// Write `dataset.json` as pretty JSON.
    ///
    /// # Errors
    /// I/O errors, or an existing file without `overwrite`.
    pub fn write(&self, path: &Path, overwrite: bool) -> Result<()> {
        write_json(path, self, overwrite)
    }
}

/// Read a JSON file into `T`, naming the file in errors.
///
/// # Errors
/// [`Error::Io`] or [`Error::Json`].
pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    serde_json::from_slice(&bytes).map_err(|source| Error::Json {
        path: path.to_path_buf(),
        source,
    })
}

/// Write `value` as pretty JSON to `path` (via a temporary file renamed into place, so a
/// crash never leaves half a file). With `overwrite == false` an existing file is an error.
///
/// # Errors
/// [`Error::Io`], or [`Error::Invalid`] when the file exists and `overwrite` is false.
pub fn write_json<T: Serialize>(path: &Path, value: &T, overwrite: bool) -> Result<()> {
    let text = serde_json::to_vec_pretty(value).map_err(|source| Error::Json {
        path: path.to_path_buf(),
        source,
    })?;
    write_bytes(path, &text, overwrite)
}

/// Where [`write_bytes`] will put the bytes of a path, decided without writing anything.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Target {
    /// A regular file (existing or not) written atomically: temporary file beside it, then
    /// renamed or hard-linked into place. A symlink resolves to its target's path here.
    File(PathBuf),
    /// A FIFO, character or block device or socket (`/dev/null`, `/dev/stdout`, a named
    /// pipe): opened and written through, never replaced.
    Special(PathBuf),
}

impl Target {
    /// The path that receives the bytes.
    pub fn path(&self) -> &Path {
        match self {
            Target::File(p) | Target::Special(p) => p,
        }
    }
}

fn exists_error(path: &Path) -> Error {
    Error::Exists {
        path: path.to_path_buf(),
    }
}

/// Decide where the bytes for `path` go and check that they can go there, before any work:
/// symlinks are followed (the link stays, its target is written), special files are written
/// through, an existing regular file needs `overwrite`, the directory must exist and be
/// writable. Errors name `path` as the user gave it.
///
/// # Errors
/// [`Error::Exists`] for an existing file without `overwrite`; [`Error::Invalid`] for a
/// directory, a missing or read-only output directory, or a symlink loop.
pub fn check_output(path: &Path, overwrite: bool) -> Result<Target> {
    let target = resolve_target(path)?;
    let file = match &target {
        Target::Special(_) => return Ok(target),
        Target::File(f) => f.clone(),
    };
    match std::fs::metadata(&file) {
        Ok(m) if m.is_dir() => {
            return Err(Error::Invalid {
                path: path.to_path_buf(),
                message: "is a directory; give a file name".into(),
            })
        }
        Ok(_) if !overwrite => return Err(exists_error(path)),
        _ => {}
    }
    let dir = parent_dir(&file);
    match std::fs::metadata(&dir) {
        Ok(m) if m.is_dir() => {}
        Ok(_) => {
            return Err(Error::Invalid {
                path: path.to_path_buf(),
                message: format!("{} is not a directory", dir.display()),
            })
        }
        Err(_) => {
            return Err(Error::Invalid {
                path: path.to_path_buf(),
                message: format!(
                    "the output directory {} does not exist; create it first (mkdir -p)",
                    dir.display()
                ),
            })
        }
    }
    // Prove the directory is writable with the temporary name the write will use.
    let tmp = temp_path(&file);
    match std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&tmp)
    {
        Ok(_) => {
            let _ = std::fs::remove_file(&tmp);
        }
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
        Err(e) => {
            return Err(Error::Invalid {
                path: path.to_path_buf(),
                message: format!("cannot write in {}: {e}", dir.display()),
            })
        }
    }
    Ok(target)
}

/// Follow symlinks (up to 32) to the path that receives the bytes, and classify it.
fn resolve_target(path: &Path) -> Result<Target> {
    // Let the kernel follow the links first: `/dev/stdout` ends in `/proc/self/fd/1`, whose
    // target (`pipe:[…]`) is no path. What lives under /dev and /proc is always written
    // through, like every FIFO, device or socket.
    if let Ok(m) = std::fs::metadata(path) {
        let virtual_fs = path.starts_with("/dev") || path.starts_with("/proc");
        if !m.is_dir() && (!m.is_file() || virtual_fs) {
            return Ok(Target::Special(path.to_path_buf()));
        }
    }
    let mut cur = path.to_path_buf();
    for _ in 0..32 {
        match std::fs::symlink_metadata(&cur) {
            Err(_) => return Ok(Target::File(cur)),
            Ok(m) if m.file_type().is_symlink() => {
                let link = std::fs::read_link(&cur).map_err(|e| Error::io(path, e))?;
                cur = if link.is_absolute() {
                    link
                } else {
                    parent_dir(&cur).join(link)
                };
            }
            Ok(m) if m.is_file() || m.is_dir() => return Ok(Target::File(cur)),
            Ok(_) => return Ok(Target::Special(cur)),
        }
    }
    Err(Error::Invalid {
        path: path.to_path_buf(),
        message: "too many levels of symbolic links".into(),
    })
}

fn parent_dir(p: &Path) -> PathBuf {
    match p.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// The temporary name `.NAME.tmpPID` beside `path` that [`write_bytes`] writes first.
pub fn temp_path(path: &Path) -> PathBuf {
    let name = format!(
        ".{}.tmp{}",
        path.file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "out".into()),
        std::process::id()
    );
    path.with_file_name(name)
}

/// Whether process `pid` is alive: `Some` on Linux (from `/proc`), `None` where unknown.
pub fn pid_alive(pid: u32) -> Option<bool> {
    if !Path::new("/proc/self").exists() {
        return None;
    }
    Some(Path::new(&format!("/proc/{pid}")).exists())
}

/// Remove the temporary files `.NAME.tmpPID` that dead processes (killed mid-write) left in
/// `dir`; returns how many were removed. Does nothing where liveness is unknown (no `/proc`).
pub fn remove_stale_temps(dir: &Path) -> usize {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return 0;
    };
    let mut removed = 0;
    for e in rd.flatten() {
        let name = e.file_name();
        let Some(name) = name.to_str() else { continue };
        if !name.starts_with('.') {
            continue;
        }
        let Some((_, pid)) = name.rsplit_once(".tmp") else {
            continue;
        };
        let Ok(pid) = pid.parse::<u32>() else {
            continue;
        };
        if pid == std::process::id() || pid_alive(pid) != Some(false) {
            continue;
        }
        if e.file_type().is_ok_and(|t| t.is_file()) && std::fs::remove_file(e.path()).is_ok() {
            log::info!("removed the stale temporary file {}", e.path().display());
            removed += 1;
        }
    }
    removed
}

/// [`remove_stale_temps`] on `dir` once per process (writers of many files into one
/// directory, like `synth`, scan it once, not once per file).
fn clean_once(dir: &Path) {
    static CLEANED: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());
    let key = dir.canonicalize().unwrap_or_else(|_| dir.to_path_buf());
    let Ok(mut done) = CLEANED.lock() else { return };
    if !done.contains(&key) {
        remove_stale_temps(dir);
        done.push(key);
    }
}

/// Write bytes to `path` safely:
/// * a regular file is written atomically (temporary `.NAME.tmpPID` beside it, then moved
///   into place), and without `overwrite` it is created exclusively: a file that appeared
///   meanwhile is never replaced (hard link into place, which fails if the name exists);
/// * a symlink is followed: the link stays and its target is written as above;
/// * a FIFO or device (`/dev/null`, `/dev/stdout`, a named pipe) is opened and written
///   through, never replaced by a regular file;
/// * the temporary file is removed on every error path, and stale temporary files of dead
///   processes in the directory are removed first (once per directory and process).
///
/// Errors name `path`, never the temporary file.
///
/// # Errors
/// [`Error::Exists`] when the file exists and `overwrite` is false; [`Error::Invalid`] when
/// the directory is missing or not writable; [`Error::Io`] when writing fails.
pub fn write_bytes(path: &Path, bytes: &[u8], overwrite: bool) -> Result<()> {
    use std::io::Write as _;
    let target = check_output(path, overwrite)?;
    let file = match target {
        Target::Special(p) => {
            let mut f = std::fs::OpenOptions::new()
                .write(true)
                .open(&p)
                .map_err(|e| Error::io(path, e))?;
            return f.write_all(bytes).map_err(|e| Error::io(path, e));
        }
        Target::File(f) => f,
    };
    clean_once(&parent_dir(&file));
    let tmp = temp_path(&file);
    // Our own leftover (an earlier write of this process that failed) may be replaced.
    let _ = std::fs::remove_file(&tmp);
    let write = || -> std::io::Result<()> {
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)?;
        f.write_all(bytes)?;
        f.flush()
    };
    if let Err(e) = write() {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::io(path, e));
    }
    let placed = if overwrite {
        std::fs::rename(&tmp, &file)
    } else {
        match std::fs::hard_link(&tmp, &file) {
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                let _ = std::fs::remove_file(&tmp);
                return Err(exists_error(path));
            }
            // A file system without hard links: check again and rename (a small race).
            Err(_) if !file.exists() => std::fs::rename(&tmp, &file),
            r => r,
        }
    };
    let _ = std::fs::remove_file(&tmp);
    placed.map_err(|e| Error::io(path, e))
}

/// The sidecar path `DIR/STEM.landmarks.json` for a mesh path `DIR/STEM.ext`.
pub fn landmarks_path(mesh_path: &Path) -> PathBuf {
    sidecar(mesh_path, "landmarks.json")
}

/// The sidecar path `DIR/STEM.parts.json` for a mesh path `DIR/STEM.ext`.
pub fn parts_path(mesh_path: &Path) -> PathBuf {
    sidecar(mesh_path, "parts.json")
}

fn sidecar(mesh_path: &Path, suffix: &str) -> PathBuf {
    // `s.ply.gz` → `s`, like the dataset listing.
    let stem = mesh_path
        .file_name()
        .and_then(|n| n.to_str())
        .and_then(crate::dataset::mesh_stem)
        .map(|(s, _)| s)
        .or_else(|| {
            mesh_path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
        })
        .unwrap_or_default();
    mesh_path.with_file_name(format!("{stem}.{suffix}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn landmark_file_round_trip_and_checks() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.landmarks.json");
        let f = LandmarkFile {
            mesh: "a.ply".into(),
            units: Units::Metres,
            landmarks: vec![LandmarkRecord {
                name: "knee_l".into(),
                position: [0.1, 0.2, 0.3],
                vertex: Some(4),
                confidence: Some(0.5),
            }],
            extra: BTreeMap::new(),
        };
        f.write(&p, false).unwrap();
        assert!(f.write(&p, false).is_err(), "must not overwrite");
        let g = LandmarkFile::read(&p).unwrap();
        assert_eq!(f, g);

        std::fs::write(
            &p,
            r#"{"mesh":"a.ply","units":"m","landmarks":[{"name":"kneee_l","position":[0,0,0]}]}"#,
        )
        .unwrap();
        let e = LandmarkFile::read(&p).unwrap_err().to_string();
        assert!(
            e.contains("a.landmarks.json") && e.contains("knee_l"),
            "{e}"
        );
        std::fs::write(&p, "{not json").unwrap();
        let e = LandmarkFile::read(&p).unwrap_err().to_string();
        assert!(e.contains("malformed JSON"), "{e}");
    }

    #[test]
    fn problems_lists_every_issue() {
        let f: LandmarkFile = serde_json::from_str(
            r#"{"mesh":"a.ply","landmarks":[
                {"name":"kneee_l","position":[0,0,0]},
                {"name":"head_top","position":[0,0,0],"confidence":1.5},
                {"name":"head_top","position":[0,0,0]},
                {"name":"toe_x","position":[0,0,0]}]}"#,
        )
        .unwrap();
        let p = f.problems();
        assert_eq!(p.len(), 4, "{p:?}");
        assert!(p[0].contains("kneee_l") && p[0].contains("did you mean 'knee_l'"));
        assert!(p.iter().any(|m| m.contains("confidence 1.5")));
        assert!(p.iter().any(|m| m.contains("more than once")));
        assert!(p.iter().any(|m| m.contains("'toe_x'")));
    }

    #[test]
    fn parts_file_checks_labels() {
        let p = PartsFile {
            mesh: "a.ply".into(),
            parts: vec!["head".into(), "torso".into()],
            labels: vec![0, 1, -1, 2],
        };
        let e = p.check(Path::new("a.parts.json"), None).unwrap_err();
        assert!(e.to_string().contains("vertex 3 has label 2"), "{e}");
        let q = PartsFile {
            labels: vec![0, 1],
            ..p
        };
        q.check(Path::new("x"), Some(2)).unwrap();
        assert!(q.check(Path::new("x"), Some(3)).is_err());
    }

    #[test]
    fn sidecar_paths() {
        assert_eq!(
            landmarks_path(Path::new("d/0001.ply")),
            PathBuf::from("d/0001.landmarks.json")
        );
        assert_eq!(
            landmarks_path(Path::new("d/s.PLY.gz")),
            PathBuf::from("d/s.landmarks.json")
        );
        assert_eq!(
            parts_path(Path::new("0001.obj")),
            PathBuf::from("0001.parts.json")
        );
    }

    #[test]
    fn write_bytes_goes_through_symlinks_and_special_files() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        // A symlink stays a symlink; its target gets the bytes.
        std::fs::write(d.join("target.json"), b"old").unwrap();
        std::os::unix::fs::symlink("target.json", d.join("link.json")).unwrap();
        write_bytes(&d.join("link.json"), b"new", true).unwrap();
        assert!(std::fs::symlink_metadata(d.join("link.json"))
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(std::fs::read(d.join("target.json")).unwrap(), b"new");
        // Without overwrite an existing target is refused, naming the user's path.
        let e = write_bytes(&d.join("link.json"), b"x", false).unwrap_err();
        assert!(matches!(e, Error::Exists { .. }), "{e}");
        assert!(e.to_string().contains("link.json"), "{e}");
        // A dangling symlink: the target is created, the link stays.
        std::os::unix::fs::symlink("later.json", d.join("dangling.json")).unwrap();
        write_bytes(&d.join("dangling.json"), b"made", false).unwrap();
        assert_eq!(std::fs::read(d.join("later.json")).unwrap(), b"made");
        // A character device is written through and stays what it is, also behind the
        // /proc links of /dev/stdout.
        write_bytes(Path::new("/dev/null"), b"gone", false).unwrap();
        assert!(matches!(
            check_output(Path::new("/dev/stdout"), false),
            Ok(Target::Special(_))
        ));
        assert!(!std::fs::metadata("/dev/null").unwrap().is_file());
        // No temporary file is left behind.
        let left: Vec<_> = std::fs::read_dir(d)
            .unwrap()
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
            .collect();
        assert!(left.is_empty(), "{left:?}");
    }

    #[test]
    fn write_bytes_checks_the_directory_and_cleans_stale_temps() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let p = d.join("missing").join("a.json");
        let e = write_bytes(&p, b"x", false).unwrap_err().to_string();
        assert!(e.contains("a.json") && e.contains("does not exist"), "{e}");
        assert!(!e.contains(".a.json.tmp"), "names the temporary file: {e}");
        assert!(check_output(&p, true).is_err());
        assert!(check_output(d, true).is_err(), "a directory is no output");
        // A stale temporary file of a dead process (no pid is ever above 2^22 on Linux)
        // is removed; one of a live process (ours) is kept.
        let stale = d.join(".b.json.tmp4999999");
        let live = d.join(format!(".c.json.tmp{}", std::process::id()));
        std::fs::write(&stale, b"half").unwrap();
        std::fs::write(&live, b"half").unwrap();
        write_bytes(&d.join("b.json"), b"{}", false).unwrap();
        assert!(!stale.exists(), "stale temporary file left");
        assert!(live.exists());
        assert_eq!(std::fs::read(d.join("b.json")).unwrap(), b"{}");
    }
}
