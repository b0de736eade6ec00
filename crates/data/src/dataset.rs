//! A dataset directory: meshes with sidecars, subjects and subject-aware splits.

use crate::format::{self, DatasetMeta, LandmarkFile, PartsFile, SampleMeta};
use crate::{Error, Result};
use bodymark_mesh::Mesh;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Mesh file extensions a dataset may hold, in order of preference when one stem has several.
pub const MESH_EXTENSIONS: [&str; 4] = ["ply", "obj", "off", "stl"];

/// One sample of a dataset: a mesh and its sidecars.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// The shared file stem.
    pub stem: String,
    /// The mesh file.
    pub mesh_path: PathBuf,
    /// `STEM.landmarks.json`, when it exists.
    pub landmarks_path: Option<PathBuf>,
    /// `STEM.parts.json`, when it exists.
    pub parts_path: Option<PathBuf>,
    /// The subject (from `dataset.json`; the stem when absent).
    pub subject: String,
    /// Metadata from `dataset.json` (empty when absent).
    pub meta: SampleMeta,
}

impl Sample {
    /// Read the mesh.
    ///
    /// # Errors
    /// Mesh reading errors, naming the file.
    pub fn load_mesh(&self) -> Result<Mesh> {
        Ok(bodymark_mesh::io::read(&self.mesh_path)?)
    }
    /// Read the landmarks, or `Ok(None)` when the sample has none.
    ///
    /// # Errors
    /// Sidecar errors, naming the file.
    pub fn load_landmarks(&self) -> Result<Option<LandmarkFile>> {
        self.landmarks_path
            .as_deref()
            .map(LandmarkFile::read)
            .transpose()
    }
    /// Read the part labels, or `Ok(None)` when the sample has none.
    ///
    /// # Errors
    /// Sidecar errors, naming the file.
    pub fn load_parts(&self) -> Result<Option<PartsFile>> {
        self.parts_path.as_deref().map(PartsFile::read).transpose()
    }
}

/// A dataset directory (`docs/evaluation.md`).
#[derive(Debug, Clone)]
pub struct Dataset {
    /// The directory.
    pub root: PathBuf,
    /// `dataset.json`, or the default when absent.
    pub meta: DatasetMeta,
    /// Samples sorted by stem.
    pub samples: Vec<Sample>,
}

impl Dataset {
    /// Scan a directory for meshes and their sidecars.
    ///
    /// # Errors
    /// [`Error::Io`] when the directory cannot be read, [`Error::Json`] for a malformed
    /// `dataset.json`, [`Error::Invalid`] when it holds no mesh at all.
    pub fn open(root: &Path) -> Result<Dataset> {
        let rd = std::fs::read_dir(root).map_err(|e| Error::io(root, e))?;
        let mut by_stem: BTreeMap<String, PathBuf> = BTreeMap::new();
        for entry in rd {
            let entry = entry.map_err(|e| Error::io(root, e))?;
            let path = entry.path();
            if !path.is_file() {
                continue;
            }
            let Some(ext) = path
                .extension()
                .and_then(|e| e.to_str())
                .map(str::to_ascii_lowercase)
            else {
                continue;
            };
            let Some(rank) = MESH_EXTENSIONS.iter().position(|e| *e == ext) else {
                continue;
            };
            let stem = path
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or_default()
                .to_string();
            if stem.starts_with('.') {
                continue;
            }
            let replace = match by_stem.get(&stem) {
                Some(old) => {
                    let old_ext = old
                        .extension()
                        .and_then(|e| e.to_str())
                        .map(str::to_ascii_lowercase)
                        .unwrap_or_default();
                    MESH_EXTENSIONS
                        .iter()
                        .position(|e| *e == old_ext)
                        .is_none_or(|r| rank < r)
                }
                None => true,
            };
            if replace {
                by_stem.insert(stem, path);
            }
        }
        if by_stem.is_empty() {
            return Err(Error::Invalid {
                path: root.to_path_buf(),
                message: format!(
                    "no mesh files ({}) in this directory",
                    MESH_EXTENSIONS.map(|e| format!(".{e}")).join(" ")
                ),
            });
        }
        let meta_path = root.join("dataset.json");
        let meta = if meta_path.exists() {
            DatasetMeta::read(&meta_path)?
        } else {
            DatasetMeta::default()
        };
        let by_meta: BTreeMap<&str, &SampleMeta> =
            meta.samples.iter().map(|s| (s.stem.as_str(), s)).collect();
        let samples = by_stem
            .into_iter()
            .map(|(stem, mesh_path)| {
                let lp = format::landmarks_path(&mesh_path);
                let pp = format::parts_path(&mesh_path);
                let sm = by_meta.get(stem.as_str()).map(|s| (*s).clone());
                let subject = sm
                    .as_ref()
                    .and_then(|s| s.subject.clone())
                    .unwrap_or_else(|| stem.clone());
                Sample {
                    landmarks_path: lp.exists().then_some(lp),
                    parts_path: pp.exists().then_some(pp),
                    subject,
                    meta: sm.unwrap_or_else(|| SampleMeta {
                        stem: stem.clone(),
                        ..Default::default()
                    }),
                    stem,
                    mesh_path,
                }
            })
            .collect();
        Ok(Dataset {
            root: root.to_path_buf(),
            meta,
            samples,
        })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// `true` when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// The distinct subjects, sorted.
    pub fn subjects(&self) -> Vec<String> {
        let s: BTreeSet<&str> = self.samples.iter().map(|s| s.subject.as_str()).collect();
        s.into_iter().map(str::to_string).collect()
    }

    /// A view with only the samples whose indices are given.
    pub fn subset(&self, indices: &[usize]) -> Dataset {
        Dataset {
            root: self.root.clone(),
            meta: self.meta.clone(),
            samples: indices.iter().map(|&i| self.samples[i].clone()).collect(),
        }
    }

    /// Samples whose `dataset.json` split equals `split` (e.g. `train`, `test`).
    pub fn split_named(&self, split: &str) -> Vec<usize> {
        (0..self.samples.len())
            .filter(|&i| self.samples[i].meta.split.as_deref() == Some(split))
            .collect()
    }

    /// Assign each subject to one of `k` folds, deterministically for a seed: subjects are
    /// shuffled (SplitMix64 keyed by `seed`) and dealt round-robin. Returns, per fold, the
    /// sample indices of that fold. No subject appears in two folds.
    ///
    /// # Panics
    /// If `k == 0`.
    pub fn subject_folds(&self, k: usize, seed: u64) -> Vec<Vec<usize>> {
        assert!(k > 0, "the number of folds must be positive");
        let mut subjects = self.subjects();
        shuffle(&mut subjects, seed);
        let fold_of: BTreeMap<&str, usize> = subjects
            .iter()
            .enumerate()
            .map(|(i, s)| (s.as_str(), i % k))
            .collect();
        let mut folds = vec![Vec::new(); k];
        for (i, s) in self.samples.iter().enumerate() {
            folds[fold_of[s.subject.as_str()]].push(i);
        }
        folds
    }

    /// Split by subject into (train, test) with about `test_fraction` of the subjects in test,
    /// deterministically for a seed.
    pub fn subject_split(&self, test_fraction: f64, seed: u64) -> (Vec<usize>, Vec<usize>) {
        let mut subjects = self.subjects();
        shuffle(&mut subjects, seed);
        let n_test = ((subjects.len() as f64) * test_fraction.clamp(0.0, 1.0)).round() as usize;
        let test: BTreeSet<&str> = subjects[..n_test].iter().map(String::as_str).collect();
        let (mut tr, mut te) = (Vec::new(), Vec::new());
        for (i, s) in self.samples.iter().enumerate() {
            if test.contains(s.subject.as_str()) {
                te.push(i);
            } else {
                tr.push(i);
            }
        }
        (tr, te)
    }
}

/// Deterministic Fisher–Yates shuffle driven by SplitMix64.
fn shuffle<T>(v: &mut [T], seed: u64) {
    let mut state = seed ^ 0x9E37_79B9_7F4A_7C15;
    let mut next = || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    };
    for i in (1..v.len()).rev() {
        let j = (next() % (i as u64 + 1)) as usize;
        v.swap(i, j);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn make(dir: &Path, stems: &[(&str, &str)]) {
        let mut meta = DatasetMeta::default();
        for (stem, subject) in stems {
            std::fs::write(dir.join(format!("{stem}.ply")), b"placeholder").unwrap();
            meta.samples.push(SampleMeta {
                stem: stem.to_string(),
                subject: Some(subject.to_string()),
                ..Default::default()
            });
        }
        meta.write(&dir.join("dataset.json"), false).unwrap();
    }

    #[test]
    fn folds_never_split_a_subject() {
        let dir = tempfile::tempdir().unwrap();
        let stems: Vec<(String, String)> = (0..30)
            .map(|i| (format!("{i:04}"), format!("s{}", i / 3)))
            .collect();
        let refs: Vec<(&str, &str)> = stems
            .iter()
            .map(|(a, b)| (a.as_str(), b.as_str()))
            .collect();
        make(dir.path(), &refs);
        let ds = Dataset::open(dir.path()).unwrap();
        assert_eq!(ds.len(), 30);
        assert_eq!(ds.subjects().len(), 10);
        let folds = ds.subject_folds(4, 7);
        assert_eq!(folds.iter().map(Vec::len).sum::<usize>(), 30);
        for (a, fa) in folds.iter().enumerate() {
            for (b, fb) in folds.iter().enumerate() {
                if a == b {
                    continue;
                }
                for &i in fa {
                    for &j in fb {
                        assert_ne!(ds.samples[i].subject, ds.samples[j].subject);
                    }
                }
            }
        }
        assert_eq!(folds, ds.subject_folds(4, 7), "deterministic");
        assert_ne!(folds, ds.subject_folds(4, 8), "seed matters");
        let (tr, te) = ds.subject_split(0.3, 1);
        assert_eq!(te.len(), 9);
        assert_eq!(tr.len() + te.len(), 30);
    }

    #[test]
    fn empty_directory_is_a_clear_error() {
        let dir = tempfile::tempdir().unwrap();
        let e = Dataset::open(dir.path()).unwrap_err().to_string();
        assert!(e.contains("no mesh files"), "{e}");
    }
}
