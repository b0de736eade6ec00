//! A dataset directory: meshes with sidecars, subjects and subject-aware splits.

use crate::format::{self, DatasetMeta, LandmarkFile, PartsFile, SampleMeta};
use crate::{Error, Result};
use bodymark_mesh::Mesh;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Scan file extensions a dataset may hold, in order of preference when one stem has several
/// (each also gzip-compressed, `.ply.gz`, ranked after the plain ones): meshes, then the
/// point-cloud formats.
pub const MESH_EXTENSIONS: [&str; 7] = ["ply", "obj", "off", "stl", "xyz", "pts", "pcd"];

/// The stem and preference rank of a mesh file name (`s.ply` → `("s", 0)`, `s.obj.gz` →
/// `("s", 5)`), or `None` when the name is not a mesh file of [`MESH_EXTENSIONS`] (plain or
/// `.gz`) or is hidden.
pub fn mesh_stem(name: &str) -> Option<(String, usize)> {
    if name.starts_with('.') {
        return None;
    }
    let lower = name.to_ascii_lowercase();
    let (base, gz) = match lower.strip_suffix(".gz") {
        Some(b) => (b, true),
        None => (lower.as_str(), false),
    };
    let (_, ext) = base.rsplit_once('.')?;
    let rank = MESH_EXTENSIONS.iter().position(|e| *e == ext)?;
    let stem_len = base.len() - ext.len() - 1;
    let stem = &name[..stem_len];
    if stem.is_empty() || stem.starts_with('.') {
        return None;
    }
    Some((
        stem.to_string(),
        rank + if gz { MESH_EXTENSIONS.len() } else { 0 },
    ))
}

/// Whether a file name has one of [`MESH_EXTENSIONS`]' point-cloud extensions (`.xyz`,
/// `.pts`, `.pcd`, plain or `.gz`).
pub fn is_point_cloud_name(name: &str) -> bool {
    mesh_stem(name).is_some_and(|(_, rank)| rank % MESH_EXTENSIONS.len() >= 4)
}

/// One mesh file of a directory, as [`list_meshes`] finds it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MeshEntry {
    /// The file.
    pub path: PathBuf,
    /// Its stem (`s` for `s.ply.gz`).
    pub stem: String,
    /// A name for its outputs that no other mesh of the directory shares: the stem, or, when
    /// several meshes share the stem, the whole file name (`s.ply`, `s.obj`).
    pub output_stem: String,
}

/// What [`list_meshes`] found.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct MeshListing {
    /// Every mesh file, sorted by stem and then by preference (ply, obj, off, stl, then the
    /// `.gz` ones).
    pub meshes: Vec<MeshEntry>,
    /// Stems that several files share, with those files in order of preference.
    pub collisions: Vec<(String, Vec<PathBuf>)>,
}

/// Every mesh file of a directory (not recursive): `.ply .obj .off .stl`, plain or `.gz`,
/// any case. Stems that several files share are listed in `collisions`, and those files get
/// their whole file name as `output_stem` so that their outputs stay apart.
///
/// # Errors
/// [`Error::Io`] when the directory cannot be read, [`Error::Invalid`] when it holds no mesh.
pub fn list_meshes(root: &Path) -> Result<MeshListing> {
    let rd = std::fs::read_dir(root).map_err(|e| Error::io(root, e))?;
    let mut found: Vec<(String, usize, PathBuf)> = Vec::new();
    for entry in rd {
        let entry = entry.map_err(|e| Error::io(root, e))?;
        let path = entry.path();
        if !path.is_file() {
            continue;
        }
        let Some(name) = path.file_name().and_then(|n| n.to_str()) else {
            continue;
        };
        if let Some((stem, rank)) = mesh_stem(name) {
            found.push((stem, rank, path));
        }
    }
    if found.is_empty() {
        return Err(Error::Invalid {
            path: root.to_path_buf(),
            message: format!(
                "no mesh files ({}, optionally .gz) in this directory",
                MESH_EXTENSIONS.map(|e| format!(".{e}")).join(" ")
            ),
        });
    }
    found.sort();
    let mut count: BTreeMap<&str, usize> = BTreeMap::new();
    for (stem, _, _) in &found {
        *count.entry(stem.as_str()).or_default() += 1;
    }
    let mut collisions: Vec<(String, Vec<PathBuf>)> = Vec::new();
    let mut meshes = Vec::with_capacity(found.len());
    for (stem, _, path) in &found {
        let shared = count[stem.as_str()] > 1;
        let output_stem = if shared {
            match collisions.last_mut() {
                Some((s, v)) if s == stem => v.push(path.clone()),
                _ => collisions.push((stem.clone(), vec![path.clone()])),
            }
            path.file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_else(|| stem.clone())
        } else {
            stem.clone()
        };
        meshes.push(MeshEntry {
            path: path.clone(),
            stem: stem.clone(),
            output_stem,
        });
    }
    Ok(MeshListing { meshes, collisions })
}

/// Read `dir/dataset.json` if there is one, turning a malformed file into a warning (naming
/// the file and the JSON error) and the default metadata, for commands that only need the
/// meshes.
pub fn read_meta_lenient(dir: &Path) -> (DatasetMeta, Option<String>) {
    let p = dir.join("dataset.json");
    if !p.exists() {
        return (DatasetMeta::default(), None);
    }
    match DatasetMeta::read(&p) {
        Ok(m) => (m, None),
        Err(e) => (
            DatasetMeta::default(),
            Some(format!(
                "{e}; ignoring it and treating the directory as bare meshes"
            )),
        ),
    }
}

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

impl Sample {
    /// Read the ground-truth landmarks, which must exist.
    ///
    /// # Errors
    /// [`Error::Invalid`] naming the expected file when the sample has none; sidecar errors.
    pub fn load_truth(&self) -> Result<LandmarkFile> {
        match &self.landmarks_path {
            Some(p) => LandmarkFile::read(p),
            None => Err(Error::Invalid {
                path: format::landmarks_path(&self.mesh_path),
                message: format!(
                    "missing: sample '{}' has no ground-truth landmarks; add this file or remove {} from the dataset",
                    self.stem,
                    self.mesh_path.display()
                ),
            }),
        }
    }
}

/// One problem found by [`Dataset::check`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Problem {
    /// The file at fault (or the one that is missing).
    pub path: PathBuf,
    /// What is wrong and what to do.
    pub message: String,
}

impl std::fmt::Display for Problem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.path.display(), self.message)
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
        let listing = list_meshes(root)?;
        let mut by_stem: BTreeMap<String, PathBuf> = BTreeMap::new();
        // `list_meshes` sorts one stem's files by preference: the first is kept. A dataset's
        // samples are meshes (ground truth lives on their vertices): point clouds are left
        // to `detect`.
        for m in listing.meshes {
            let name = m.path.file_name().map(|n| n.to_string_lossy().into_owned());
            if name.as_deref().is_some_and(is_point_cloud_name) {
                continue;
            }
            by_stem.entry(m.stem).or_insert(m.path);
        }
        for (stem, paths) in &listing.collisions {
            log::warn!(
                "{}: {} meshes share the stem '{stem}' ({}); using {} (its sidecars are {stem}.*.json)",
                root.display(),
                paths.len(),
                paths
                    .iter()
                    .map(|p| p.file_name().unwrap_or_default().to_string_lossy())
                    .collect::<Vec<_>>()
                    .join(", "),
                by_stem[stem].display()
            );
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

    /// Check every sidecar of the dataset without stopping at the first problem: malformed
    /// JSON, unknown landmark or part names (with the closest catalog name), duplicates,
    /// non-finite positions, labels out of range, samples listed in `dataset.json` without a
    /// mesh, sidecars without a mesh, and — with `require_landmarks` — samples without
    /// ground truth. Meshes are not read.
    pub fn check(&self, require_landmarks: bool) -> Vec<Problem> {
        let mut out = Vec::new();
        // Stems with a mesh on disk (not only those of this view: a subset is checked
        // against the whole directory).
        let on_disk: BTreeSet<String> = std::fs::read_dir(&self.root)
            .map(|rd| {
                rd.flatten()
                    .filter_map(|e| e.file_name().to_str().and_then(mesh_stem))
                    .map(|(stem, _)| stem)
                    .collect()
            })
            .unwrap_or_default();
        let have: BTreeSet<&str> = on_disk.iter().map(String::as_str).collect();
        let meta_path = self.root.join("dataset.json");
        for m in &self.meta.samples {
            if !have.contains(m.stem.as_str()) {
                out.push(Problem {
                    path: meta_path.clone(),
                    message: format!(
                        "sample '{}' is listed but there is no mesh {}.{{{}}}",
                        m.stem,
                        m.stem,
                        MESH_EXTENSIONS.join(",")
                    ),
                });
            }
        }
        for s in &self.samples {
            match &s.landmarks_path {
                None if require_landmarks => out.push(Problem {
                    path: format::landmarks_path(&s.mesh_path),
                    message: format!("missing: sample '{}' has no ground-truth landmarks", s.stem),
                }),
                None => {}
                Some(p) => match format::read_json::<LandmarkFile>(p) {
                    Err(e) => out.push(Problem {
                        path: p.clone(),
                        message: strip_path(&e.to_string(), p),
                    }),
                    Ok(f) => out.extend(f.problems().into_iter().map(|message| Problem {
                        path: p.clone(),
                        message,
                    })),
                },
            }
            if let Some(p) = &s.parts_path {
                let r = format::read_json::<PartsFile>(p).and_then(|f| f.check(p, None));
                if let Err(e) = r {
                    out.push(Problem {
                        path: p.clone(),
                        message: strip_path(&e.to_string(), p),
                    });
                }
            }
        }
        // Sidecars whose mesh is missing.
        if let Ok(rd) = std::fs::read_dir(&self.root) {
            let mut orphans: Vec<PathBuf> = rd
                .flatten()
                .map(|e| e.path())
                .filter(|p| {
                    let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
                    let stem = name
                        .strip_suffix(".landmarks.json")
                        .or_else(|| name.strip_suffix(".parts.json"));
                    stem.is_some_and(|st| !have.contains(st))
                })
                .collect();
            orphans.sort();
            out.extend(orphans.into_iter().map(|path| Problem {
                path,
                message:
                    "sidecar without a mesh of the same stem; add the mesh or remove it".into(),
            }));
        }
        out
    }

    /// [`Dataset::check`], as an error listing every problem when there is any.
    ///
    /// # Errors
    /// [`Error::Invalid`] on the dataset directory, with one line per problem.
    pub fn validate(&self, require_landmarks: bool) -> Result<()> {
        let problems = self.check(require_landmarks);
        if problems.is_empty() {
            return Ok(());
        }
        let mut message = format!(
            "{} problem{} in this dataset:",
            problems.len(),
            if problems.len() == 1 { "" } else { "s" }
        );
        for p in &problems {
            message.push_str(&format!("\n  - {p}"));
        }
        Err(Error::Invalid {
            path: self.root.clone(),
            message,
        })
    }

    /// The dataset's name: `dataset.json`'s, else the directory name.
    pub fn name(&self) -> String {
        self.meta.name.clone().unwrap_or_else(|| {
            self.root
                .canonicalize()
                .unwrap_or_else(|_| self.root.clone())
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_else(|| self.root.display().to_string())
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

    /// Several datasets as one, for training on all of them: the samples of each in order,
    /// the first one's root and metadata, the names joined with " + ". A stem that an earlier
    /// dataset already has is prefixed with its own dataset's name (`name/stem`), so stems
    /// stay unique; subjects are kept as they are (the same subject in two directories is the
    /// same person, which subject-aware splits must know).
    ///
    /// # Errors
    /// [`Error::Invalid`] when `sets` is empty.
    pub fn merge(sets: Vec<Dataset>) -> Result<Dataset> {
        let mut it = sets.into_iter();
        let mut out = it.next().ok_or_else(|| Error::Invalid {
            path: PathBuf::new(),
            message: "no dataset to merge".into(),
        })?;
        let mut names = vec![out.name()];
        let mut stems: BTreeSet<String> = out.samples.iter().map(|s| s.stem.clone()).collect();
        for d in it {
            let name = d.name();
            for mut s in d.samples {
                if stems.contains(&s.stem) {
                    s.stem = format!("{name}/{}", s.stem);
                }
                stems.insert(s.stem.clone());
                out.samples.push(s);
            }
            names.push(name);
        }
        if names.len() > 1 {
            out.meta.name = Some(names.join(" + "));
        }
        Ok(out)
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

/// An error message without its leading `PATH: ` (the problem list names the file itself).
fn strip_path(message: &str, path: &Path) -> String {
    let prefix = format!("{}: ", path.display());
    message.strip_prefix(&prefix).unwrap_or(message).to_string()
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
    fn merged_datasets_keep_every_sample_with_unique_stems() {
        let a = tempfile::tempdir().unwrap();
        let b = tempfile::tempdir().unwrap();
        make(a.path(), &[("0000", "s1"), ("0001", "s2")]);
        make(b.path(), &[("0000", "t1"), ("0002", "s2")]);
        let da = Dataset::open(a.path()).unwrap();
        let db = Dataset::open(b.path()).unwrap();
        let bname = db.name();
        let m = Dataset::merge(vec![da, db]).unwrap();
        assert_eq!(m.len(), 4);
        let stems: Vec<&str> = m.samples.iter().map(|s| s.stem.as_str()).collect();
        let clash = format!("{bname}/0000");
        assert_eq!(stems, ["0000", "0001", clash.as_str(), "0002"]);
        // the files are still the right ones, and a shared subject stays one subject
        assert_eq!(m.samples[2].mesh_path, b.path().join("0000.ply"));
        assert_eq!(m.subjects(), ["s1", "s2", "t1"]);
        assert!(m.name().contains(" + "));
        assert!(Dataset::merge(Vec::new()).is_err());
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
        for &i in &te {
            assert!(tr
                .iter()
                .all(|&j| ds.samples[i].subject != ds.samples[j].subject));
        }
        assert_eq!(
            (tr.clone(), te.clone()),
            ds.subject_split(0.3, 1),
            "deterministic"
        );
    }

    #[test]
    fn check_lists_every_problem() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        make(d, &[("a", "s1"), ("b", "s1"), ("c", "s2")]);
        // a: fine; b: unknown name and bad JSON in parts; c: no landmarks; orphan sidecar.
        std::fs::write(
            d.join("a.landmarks.json"),
            r#"{"mesh":"a.ply","units":"m","landmarks":[{"name":"knee_l","position":[0,0,0]}]}"#,
        )
        .unwrap();
        std::fs::write(
            d.join("b.landmarks.json"),
            r#"{"mesh":"b.ply","landmarks":[{"name":"nee_l","position":[0,0,0]},{"name":"hed_top","position":[0,0,0]}]}"#,
        )
        .unwrap();
        std::fs::write(d.join("b.parts.json"), "{oops").unwrap();
        std::fs::write(d.join("zz.landmarks.json"), "{}").unwrap();
        let mut meta = DatasetMeta::read(&d.join("dataset.json")).unwrap();
        meta.samples.push(SampleMeta {
            stem: "gone".into(),
            ..Default::default()
        });
        meta.write(&d.join("dataset.json"), true).unwrap();
        let ds = Dataset::open(d).unwrap();
        let p = ds.check(true);
        let text: Vec<String> = p.iter().map(|x| x.to_string()).collect();
        assert_eq!(p.len(), 6, "{text:#?}");
        assert!(text.iter().any(|t| t.contains("'gone' is listed")));
        assert!(text
            .iter()
            .any(|t| t.contains("b.landmarks.json") && t.contains("did you mean 'knee_l'")));
        assert!(text
            .iter()
            .any(|t| t.contains("b.landmarks.json") && t.contains("did you mean 'head_top'")));
        assert!(text
            .iter()
            .any(|t| t.contains("b.parts.json") && t.contains("malformed JSON")));
        assert!(text
            .iter()
            .any(|t| t.contains("c.landmarks.json") && t.contains("missing")));
        assert!(text.iter().any(|t| t.contains("zz.landmarks.json")));
        assert_eq!(ds.check(false).len(), 5);
        // A view of some samples is checked against the whole directory: only the
        // directory-level problems ('gone', the orphan) remain for the fine sample a.
        assert_eq!(ds.subset(&[0]).check(true).len(), 2);
        let e = ds.validate(true).unwrap_err().to_string();
        assert!(e.contains("6 problems"), "{e}");
        let e = ds.samples[2].load_truth().unwrap_err().to_string();
        assert!(
            e.contains("c.landmarks.json") && e.contains("missing"),
            "{e}"
        );
        assert!(ds.samples[0].load_truth().is_ok());
    }

    #[test]
    fn empty_directory_is_a_clear_error() {
        let dir = tempfile::tempdir().unwrap();
        let e = Dataset::open(dir.path()).unwrap_err().to_string();
        assert!(e.contains("no mesh files"), "{e}");
    }

    #[test]
    fn listing_takes_gz_and_keeps_colliding_stems_apart() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        for n in [
            "only.ply.gz",
            "s.ply",
            "s.OBJ",
            "t.stl.gz",
            "cloud.xyz",
            ".hidden.ply",
            "notes.txt",
        ] {
            std::fs::write(d.join(n), b"x").unwrap();
        }
        let l = list_meshes(d).unwrap();
        let got: Vec<(&str, &str)> = l
            .meshes
            .iter()
            .map(|m| (m.stem.as_str(), m.output_stem.as_str()))
            .collect();
        assert_eq!(
            got,
            [
                ("cloud", "cloud"),
                ("only", "only"),
                ("s", "s.ply"),
                ("s", "s.OBJ"),
                ("t", "t")
            ]
        );
        assert_eq!(l.collisions.len(), 1);
        assert_eq!(l.collisions[0].0, "s");
        assert_eq!(
            mesh_stem("a.b.off.GZ"),
            Some(("a.b".into(), 2 + MESH_EXTENSIONS.len()))
        );
        assert_eq!(mesh_stem("cloud.pcd"), Some(("cloud".into(), 6)));
        assert!(is_point_cloud_name("c.xyz.gz") && !is_point_cloud_name("c.stl.gz"));
        assert_eq!(mesh_stem("a.gz"), None);
        // The dataset keeps the preferred file of a stem and reads .gz meshes.
        let ds = Dataset::open(d).unwrap();
        let names: Vec<_> = ds.samples.iter().map(|s| s.stem.as_str()).collect();
        assert_eq!(names, ["only", "s", "t"]);
        assert!(ds.samples[1].mesh_path.ends_with("s.ply"));
    }

    #[test]
    fn malformed_dataset_json_is_a_warning_for_mesh_only_commands() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("dataset.json"), "{oops").unwrap();
        let (m, w) = read_meta_lenient(dir.path());
        assert_eq!(m, DatasetMeta::default());
        let w = w.unwrap();
        assert!(
            w.contains("dataset.json") && w.contains("malformed JSON"),
            "{w}"
        );
        assert_eq!(read_meta_lenient(&dir.path().join("none")).1, None);
    }
}
