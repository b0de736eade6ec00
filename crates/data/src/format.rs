//! The sidecar files of the dataset format (`docs/evaluation.md`).
//!
//! * `NAME.landmarks.json` – [`LandmarkFile`] (ground truth, or what `detect` writes).
//! * `NAME.parts.json` – [`PartsFile`] (per-vertex body-part labels).
//! * `dataset.json` – [`DatasetMeta`] (subjects, poses, splits, provenance).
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

/// Write bytes to `path` atomically (temporary file + rename); refuses to replace an existing
/// file unless `overwrite`.
///
/// # Errors
/// [`Error::Io`], or [`Error::Invalid`] when the file exists and `overwrite` is false.
pub fn write_bytes(path: &Path, bytes: &[u8], overwrite: bool) -> Result<()> {
    if !overwrite && path.exists() {
        return Err(Error::Invalid {
            path: path.to_path_buf(),
            message: "file exists; refusing to overwrite it (pass --force to replace it)"
                .to_string(),
        });
    }
    let mut tmp: PathBuf = path.to_path_buf();
    let name = format!(
        ".{}.tmp{}",
        path.file_name().and_then(|s| s.to_str()).unwrap_or("out"),
        std::process::id()
    );
    tmp.set_file_name(name);
    std::fs::write(&tmp, bytes).map_err(|e| Error::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, e)
    })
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
    let stem = mesh_path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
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
            parts_path(Path::new("0001.obj")),
            PathBuf::from("0001.parts.json")
        );
    }
}
