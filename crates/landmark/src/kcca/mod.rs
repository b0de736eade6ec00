//! `kcca`: regression-based landmark detection with two-level kernel CCA (paper 001, Jang &
//! Lee, "Regression-based landmark detection on dynamic human models").
//!
//! Pipeline, per scan (prepared once, [`crate::PreparedBody`], shared with `phds`):
//! 1. **Local descriptors** `p(x)`: the SI-HKS of every working vertex (§4.1.1, Eq. (1)–(2)),
//!    unit length.
//! 2. **Bag of features** (§4.1.2): lasso codes against a dictionary of ν = 64 atoms
//!    (λ = 0.25) learned without supervision and then with the triplet loss of Eq. (3)
//!    ([`sparse`]); the area-pooled code `f` is the global shape descriptor.
//! 3. **Segmented body-part descriptors** (§4.1.3): per landmark, the atoms active at its
//!    vertex on more than 62.5% of the training bodies; `SBD_i` is `f` on those atoms (Eq. (6)).
//! 4. **Two-level regression** (§5, [`cca`]): per landmark, KCCA + RBF network from `SBD_i` to
//!    the landmark's descriptor `p_i` (the part level); from `f` to the spatial relations (the
//!    holistic level): every landmark's descriptor (for the differences `V` of Eq. (7)), the
//!    geodesic distances between landmarks (`g`, Eq. (8)) and between the two members of each
//!    symmetric pair (`u`, Eq. (9)).
//! 5. **Constrained sequential detection** (§6, [`detect`]): landmarks in the trained order,
//!    each at the candidate that best satisfies Eq. (13) with ε_geo = 7, ε_vec = 0.09,
//!    ε_sym = 7 and weights 0.25 / 0.25 / 0.5 — the paper's first candidate (by descriptor
//!    distance) under hard thresholds with `search = first`, the soft cost by default; the first
//!    pair of a run by the symmetry term alone, under hard thresholds in either mode.
//!
//! Beyond the paper:
//! * fully automatic: a sided landmark's candidates are on its own side (the body frame's
//!   mid-sagittal plane and the segmenter's sided parts, as every method here decides sides),
//!   so no click says which side is left and no pair can be swapped;
//! * all catalog landmarks (paper: 16), in an order learned from the training bodies (each
//!   next landmark the nearest, geodesically, to the last);
//! * candidates also on the body parts the training landmarks lie on;
//! * every landmark carries a confidence (descriptor distance against its training spread,
//!   halved at each relaxation of the thresholds), and a link below `restart_below` restarts
//!   the sequence from the most confident remaining landmark, so an error does not propagate
//!   along the chain;
//! * geodesic distances in percent of the geodesic diameter (the paper's units are the
//!   scans' own; a 1.7 m body's diameter is about 2 m, so the paper's thresholds carry over);
//! * the catalog's refinement rules after detection, as `phds` applies them.

pub mod cca;
pub mod detect;
pub mod sparse;

use crate::model::{decode_payload, encode_payload};
use crate::phds::rules;
use crate::{
    Detection, Error, Landmarker, ModelFile, Prediction, PrepareOptions, PreparedBody, Result,
    StageTime, TrainOptions, TrainingSummary,
};
use bodymark_data::catalog;
use bodymark_data::dataset::{Dataset, Sample};
use bodymark_mesh::{DVec3, Mesh};
use bodymark_spectral::eigen::Spectrum;
use bodymark_spectral::sihks::{sihks, SihksOptions};
use cca::{KccaRegressor, KccaSettings};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use sparse::{Bag, Dictionary, TripletLoss};
use std::collections::HashMap;
use std::time::Instant;

/// The method name.
pub const METHOD: &str = "kcca";
/// Version of the payload this build writes and reads.
pub const METHOD_VERSION: u32 = 2;

/// The registry entry of `kcca`.
pub const KCCA: crate::Method = crate::Method {
    name: METHOD,
    summary: "paper 001: SI-HKS bag of features (supervised dictionary), segmented body-part \
              descriptors, two-level kernel CCA + RBF network, constrained sequential detection",
    train: Some(train),
    load,
    builtin: Some(builtin),
};

/// The embedded default model (see `crates/landmark/models/README.md`).
pub static DEFAULT_MODEL: &[u8] = include_bytes!("../../models/kcca-default.bmmodel");

/// The embedded model (the registry's `builtin`), decoded once per process.
///
/// # Errors
/// [`Error::Model`] if the embedded bytes do not decode (a build problem).
pub fn builtin() -> Result<Box<dyn Landmarker>> {
    static CACHE: std::sync::OnceLock<std::result::Result<Kcca, String>> =
        std::sync::OnceLock::new();
    crate::model::embedded(&CACHE, DEFAULT_MODEL, "kcca", Kcca::from_model)
        .map(|m| Box::new(m) as Box<dyn Landmarker>)
}

/// Train `kcca` (the registry's `train`).
///
/// # Errors
/// As [`Kcca::fit`].
pub fn train(ds: &Dataset, opts: &TrainOptions) -> Result<Box<dyn Landmarker>> {
    Ok(Box::new(Kcca::fit(ds, opts)?))
}

/// Load a `kcca` model file (the registry's `load`).
///
/// # Errors
/// [`Error::Model`] for a model of another method or a bad payload.
pub fn load(model: &ModelFile) -> Result<Box<dyn Landmarker>> {
    Ok(Box::new(Kcca::from_model(model)?))
}

/// The settings of `kcca` (`--set key=value` when training; all are kept in the model).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Settings {
    /// Working-mesh vertex count. Default 2048 (shared with `phds`).
    pub working_vertices: usize,
    /// Laplace–Beltrami eigenpairs. Default 100 (shared with `phds`).
    pub eigenpairs: usize,
    /// SI-HKS frequencies kept (the descriptor length `n`). Default 16.
    pub frequencies: usize,
    /// Dictionary size ν. Default 64 (paper 001 §7).
    pub atoms: usize,
    /// Lasso weight λ. Default 0.25 (paper 001 §7).
    pub lambda: f64,
    /// An atom is related to a landmark when active at its vertex on more than this share of
    /// the training bodies. Default 0.625 (paper 001 §4.1.3).
    pub related_share: f64,
    /// Descriptor rows per body for dictionary learning (a seeded subsample). Default 256.
    pub dictionary_rows: usize,
    /// Passes of unsupervised dictionary learning. Default 10.
    pub dictionary_epochs: usize,
    /// Learn the dictionary with the triplet supervision of Eq. (3) (needs several poses
    /// of a subject in the training set). Default on.
    pub supervised: bool,
    /// Passes of supervised learning. Default 3.
    pub supervised_epochs: usize,
    /// Descriptor rows per body in the supervised passes. Default 96.
    pub supervised_rows: usize,
    /// Step of the supervised passes (divided by 1 + pass). Default 0.05.
    pub rate: f64,
    /// `α` of Eq. (3). Default 0.5.
    pub alpha: f64,
    /// Margin `μ` of Eq. (3), on the L1 distance of pooled codes. Default 0.02.
    pub margin: f64,
    /// KCCA regularisation (relative to the mean kernel eigenvalue). Default 0.1.
    pub reg: f64,
    /// Canonical directions kept per KCCA. Default 16.
    pub directions: usize,
    /// Ridge of the RBF networks. Default 0.001.
    pub rbf_reg: f64,
    /// Two-level regression (part level for the positions); off: the positions come from the
    /// holistic level alone (the paper's ablation). Default on.
    pub two_level: bool,
    /// Apply the constraints of Eq. (13); off: the nearest descriptor in the candidate set.
    /// Default on.
    pub constraints: bool,
    /// ε_geo (percent of the diameter, squared). Default 7.
    pub eps_geo: f64,
    /// ε_vec. Default 0.09.
    pub eps_vec: f64,
    /// ε_sym (percent of the diameter, squared). Default 7.
    pub eps_sym: f64,
    /// Weights of the relations to the current run's first landmark, to `i−2` and to `i−1`.
    /// Default 0.25, 0.25, 0.5.
    pub weights: [f64; 3],
    /// Left candidates tried for the first pair. Default 30 (the paper shows 30 to the user).
    pub first_candidates: usize,
    /// How Eq. (13) is solved: `first` (the paper: the first candidate by descriptor distance
    /// that satisfies the thresholds) or `cost` (beyond the paper: the constraints as soft
    /// terms, [`detect::search_cost`]). Default `cost`; with the multilateration passes the two
    /// are within 0.5 mm of each other (`reports/kcca/`). The first pair of a run always uses
    /// the hard thresholds.
    pub search: Search,
    /// Beyond the paper: passes of multilateration after the sequence, each landmark moved to
    /// the candidate that best fits its descriptor and the regressed geodesic distances to
    /// every other landmark found within `reach` (weighted by their inverse). Default 2.
    pub passes: usize,
    /// The reach of the multilateration (percent of the diameter): only landmarks regressed at
    /// most this far away (and found with a confidence of at least `restart_below`; at least
    /// three of them) count. Default 100 (the whole diameter).
    pub reach: f64,
    /// A landmark found with a confidence below this restarts the sequence. Default 0.25.
    pub restart_below: f64,
    /// Candidates only on the parts the training landmarks lie on. Default on.
    pub part_gate: bool,
    /// Move each landmark by its catalog refinement rule, as `phds` does. Default on.
    pub refine: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            working_vertices: 2048,
            eigenpairs: 100,
            frequencies: 16,
            atoms: 64,
            lambda: 0.25,
            related_share: 0.625,
            dictionary_rows: 256,
            dictionary_epochs: 10,
            supervised: true,
            supervised_epochs: 3,
            supervised_rows: 96,
            rate: 0.05,
            alpha: 0.5,
            margin: 0.02,
            reg: 0.1,
            directions: 16,
            rbf_reg: 1e-3,
            two_level: true,
            constraints: true,
            eps_geo: 7.0,
            eps_vec: 0.09,
            eps_sym: 7.0,
            weights: [0.25, 0.25, 0.5],
            first_candidates: 30,
            search: Search::Cost,
            passes: 2,
            reach: 100.0,
            restart_below: 0.25,
            part_gate: true,
            refine: true,
        }
    }
}

impl Settings {
    /// The defaults with `--set` values applied.
    ///
    /// # Errors
    /// [`Error::Training`] for an unknown key or a value of the wrong kind.
    pub fn from_options(opts: &TrainOptions) -> Result<Settings> {
        let mut v = serde_json::to_value(Settings::default())
            .map_err(|e| Error::Other(format!("kcca settings: {e}")))?;
        let obj = v.as_object_mut().expect("settings are an object");
        let known: Vec<String> = obj.keys().cloned().collect();
        for (k, val) in &opts.settings {
            let Some(slot) = obj.get_mut(k) else {
                return Err(Error::Training(format!(
                    "unknown kcca setting '{k}'; known: {}",
                    known.join(", ")
                )));
            };
            // `--set weights=0.2+0.3+0.5` and `--set refine=off` as well as JSON values.
            let val = match (slot.clone(), val) {
                (serde_json::Value::Array(_), serde_json::Value::String(s)) => {
                    serde_json::Value::Array(
                        s.split(['+', ','])
                            .map(|t| {
                                t.trim()
                                    .parse::<f64>()
                                    .map(serde_json::Value::from)
                                    .unwrap_or(serde_json::Value::Null)
                            })
                            .collect(),
                    )
                }
                (serde_json::Value::Bool(_), serde_json::Value::String(t)) => match t.as_str() {
                    "true" | "on" | "yes" | "1" => serde_json::Value::Bool(true),
                    "false" | "off" | "no" | "0" => serde_json::Value::Bool(false),
                    _ => {
                        return Err(Error::Training(format!(
                            "kcca setting '{k}' must be true or false (on/off, yes/no, 1/0), \
                                 not '{t}'"
                        )))
                    }
                },
                (serde_json::Value::Bool(_), serde_json::Value::Number(n))
                    if n.as_u64().is_some_and(|x| x <= 1) =>
                {
                    serde_json::Value::Bool(n.as_u64() == Some(1))
                }
                (_, v) => v.clone(),
            };
            *slot = val;
        }
        let s: Settings = serde_json::from_value(v)
            .map_err(|e| Error::Training(format!("kcca settings: {e}")))?;
        s.check()?;
        Ok(s)
    }

    /// Refuse settings the method cannot work with.
    ///
    /// # Errors
    /// [`Error::Training`] naming the setting and its allowed range.
    pub fn check(&self) -> Result<()> {
        let bad = |what: &str| Err(Error::Training(format!("kcca settings: {what}")));
        if self.atoms < 2
            || self.frequencies < 2
            || self.working_vertices < 200
            || self.eigenpairs < 10
        {
            return bad(
                "atoms and frequencies must be at least 2, working_vertices at least 200, \
                 eigenpairs at least 10",
            );
        }
        if self.dictionary_rows == 0 || self.directions == 0 || self.first_candidates == 0 {
            return bad("dictionary_rows, directions and first_candidates must be at least 1");
        }
        if !(self.lambda >= 0.0 && self.lambda.is_finite() && self.reg > 0.0 && self.rbf_reg >= 0.0)
        {
            return bad("lambda and rbf_reg must be non-negative, reg positive");
        }
        let pos = |x: f64| x.is_finite() && x > 0.0;
        if !(pos(self.eps_geo) && pos(self.eps_vec) && pos(self.eps_sym) && pos(self.reach)) {
            return bad("eps_geo, eps_vec, eps_sym and reach must be positive numbers");
        }
        if self.weights.iter().any(|w| !w.is_finite() || *w < 0.0)
            || self.weights.iter().sum::<f64>() <= 0.0
        {
            return bad("weights must be three non-negative numbers with a positive sum");
        }
        let in_unit = |x: f64| (0.0..=1.0).contains(&x);
        if !(in_unit(self.restart_below)
            && in_unit(self.alpha)
            && self.margin >= 0.0
            && self.rate >= 0.0
            && self.related_share >= 0.0)
        {
            return bad(
                "restart_below and alpha must be in 0..1; margin, rate and related_share \
                 non-negative",
            );
        }
        Ok(())
    }

    /// The shared preparation these settings need.
    pub fn prepare_options(&self) -> PrepareOptions {
        PrepareOptions {
            fill_holes: false,
            working_vertices: self.working_vertices,
            eigenpairs: self.eigenpairs,
        }
    }

    fn regression(&self) -> KccaSettings {
        KccaSettings {
            reg: self.reg,
            directions: self.directions,
            rbf_reg: self.rbf_reg,
        }
    }

    fn constraints(&self) -> detect::Constraints {
        detect::Constraints {
            geo: self.eps_geo,
            vec: self.eps_vec,
            sym: self.eps_sym,
            relax: 4.0,
            max_relax: 2,
        }
    }
}

/// How the constrained detection picks a candidate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Search {
    /// The first candidate that satisfies the thresholds (paper 001 §6).
    First,
    /// The candidate of least soft cost ([`detect::search_cost`]).
    Cost,
}

/// A step of the detection sequence: a symmetric pair (`left`, `right`) or one mid-line
/// landmark (`right` is `None`); indices into the model's landmarks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Step {
    /// The `_l` (or mid-line) landmark.
    pub left: usize,
    /// The `_r` landmark of a pair.
    pub right: Option<usize>,
}

/// A trained `kcca` model.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Kcca {
    /// Settings it was trained with.
    pub settings: Settings,
    /// The landmarks (catalog names), in the order training was given them.
    pub landmarks: Vec<String>,
    /// The descriptors' standardisation.
    pub standard: Standard,
    /// The bag-of-features dictionary.
    pub dictionary: Dictionary,
    /// Per landmark, its related atoms (§4.1.3).
    pub related: Vec<Vec<usize>>,
    /// Per landmark, the part-level regressor `SBD_i → p_i`.
    pub position: Vec<KccaRegressor>,
    /// Holistic level: `f →` every landmark's descriptor, concatenated.
    pub descriptors: KccaRegressor,
    /// Holistic level: `f →` the geodesic distance between every two landmarks (upper
    /// triangle, row-major, percent of the diameter).
    pub geodesics: KccaRegressor,
    /// Holistic level: `f →` `u`, the distance between the members of each pair in
    /// [`Kcca::sequence`] order of pairs.
    pub symmetry: KccaRegressor,
    /// The detection order.
    pub sequence: Vec<Step>,
    /// Per landmark, the `parts14` labels its candidates may have.
    pub allowed_parts: Vec<[bool; 14]>,
    /// Per landmark, the spread of its training descriptors (RMS distance from their mean).
    pub spread: Vec<f64>,
    /// The mean triplet loss before supervised learning and after each pass.
    pub triplet_loss: Vec<f64>,
    /// What it was trained on (kept in the model file's header).
    #[serde(skip)]
    pub training: TrainingSummary,
}

/// Index of pair `(i, j)`, `i < j`, in the row-major upper triangle of an `n × n` matrix.
fn tri(i: usize, j: usize, n: usize) -> usize {
    let (i, j) = if i < j { (i, j) } else { (j, i) };
    i * n - i * (i + 1) / 2 + (j - i - 1)
}

/// The raw SI-HKS rows of a prepared body, `#V × frequencies` (§4.1.1, Eq. (1)–(2)).
///
/// # Errors
/// When the eigenpairs cannot be had.
pub fn raw_descriptors(body: &PreparedBody<'_>, settings: &Settings) -> Result<Vec<Vec<f64>>> {
    let pairs = body.eigenpairs(settings.eigenpairs)?;
    let k = settings.eigenpairs.min(pairs.len());
    let spectrum = Spectrum::new(&pairs.values[..k], pairs.vectors.subcols(0, k));
    let m = sihks(
        spectrum,
        &SihksOptions {
            frequencies: settings.frequencies,
            ..Default::default()
        },
    );
    Ok((0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect())
}

/// The standardisation of the descriptors learned on the training bodies: each SI-HKS
/// frequency centred and scaled by its training mean and standard deviation, then the row
/// made unit length. Beyond the paper (which does not say how its descriptors are scaled):
/// raw SI-HKS rows are dominated by the zero frequency and all point almost the same way, so
/// unit rows alone give a dictionary of near-parallel atoms.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Standard {
    /// Per-frequency mean.
    pub mean: Vec<f64>,
    /// Per-frequency standard deviation (floored).
    pub scale: Vec<f64>,
}

impl Standard {
    /// Learn from rows.
    pub fn fit(rows: &[&[f64]]) -> Standard {
        let d = rows.first().map_or(0, |r| r.len());
        let n = rows.len().max(1) as f64;
        let mean: Vec<f64> = (0..d)
            .map(|k| rows.iter().map(|r| r[k]).sum::<f64>() / n)
            .collect();
        let scale = (0..d)
            .map(|k| {
                let v = rows.iter().map(|r| (r[k] - mean[k]).powi(2)).sum::<f64>() / n;
                v.sqrt().max(1e-12)
            })
            .collect();
        Standard { mean, scale }
    }

    /// Standardise one row in place.
    pub fn apply(&self, r: &mut [f64]) {
        for ((x, m), s) in r.iter_mut().zip(&self.mean).zip(&self.scale) {
            *x = (*x - m) / s;
        }
        let n = r.iter().map(|x| x * x).sum::<f64>().sqrt();
        if n > 0.0 && n.is_finite() {
            r.iter_mut().for_each(|x| *x /= n);
        } else {
            r.iter_mut().for_each(|x| *x = 0.0);
        }
    }
}

/// Normalised vertex areas of the working mesh (the pooling weights `h`).
fn area_weights(mesh: &Mesh) -> Vec<f64> {
    let a = bodymark_spectral::mass::lumped_mass(mesh);
    let s: f64 = a.iter().sum();
    a.iter().map(|x| x / s.max(f64::MIN_POSITIVE)).collect()
}

/// Geodesic distances from working vertex `v` to every vertex, percent of the diameter.
fn field(mesh: &Mesh, v: u32, diameter: f64) -> Vec<f64> {
    let scale = 100.0 / diameter.max(f64::MIN_POSITIVE);
    bodymark_spectral::geodesic::dijkstra(mesh, &[v])
        .into_iter()
        .map(|d| d * scale)
        .collect()
}

/// One training body, prepared.
struct TrainBody {
    subject: String,
    rows: Vec<Vec<f64>>,
    weights: Vec<f64>,
    /// Per landmark: (working vertex, parts14 label) where the body has it.
    at: Vec<Option<(u32, i32)>>,
    /// Geodesic distances between landmarks (upper triangle, percent; NaN where missing).
    geodesics: Vec<f64>,
}

fn train_body(s: &Sample, landmarks: &[&'static str], settings: &Settings) -> Result<TrainBody> {
    let mesh = s.load_mesh()?;
    let truth = s.load_truth()?;
    let body = PreparedBody::new(&mesh, settings.prepare_options())?;
    let rows = raw_descriptors(&body, settings)?;
    let wm = body.mesh();
    let parts = body.parts14();
    let at: Vec<Option<(u32, i32)>> = landmarks
        .iter()
        .map(|n| {
            truth.get(n).map(|r| {
                let v =
                    rules::nearest_vertex(wm, DVec3::from_array(r.position)).unwrap_or(0) as u32;
                (v, parts.get(v as usize).copied().unwrap_or(-1))
            })
        })
        .collect();
    let n = landmarks.len();
    let diameter = body.diameter();
    let mut geodesics = vec![f64::NAN; n * (n - 1) / 2];
    for i in 0..n {
        let Some((vi, _)) = at[i] else { continue };
        let f = field(wm, vi, diameter);
        for j in i + 1..n {
            if let Some((vj, _)) = at[j] {
                geodesics[tri(i, j, n)] = f[vj as usize];
            }
        }
    }
    Ok(TrainBody {
        subject: s.subject.clone(),
        weights: area_weights(wm),
        rows,
        at,
        geodesics,
    })
}

/// The detection order: pairs and mid-line landmarks as steps; the first the pair furthest
/// apart (the symmetry term alone is most selective there), then each next step the one
/// nearest (mean training geodesic distance between the steps' `_l`/mid members) to the last.
fn learn_sequence(steps: &[Step], mean_geo: &dyn Fn(usize, usize) -> f64) -> Vec<Step> {
    if steps.is_empty() {
        return Vec::new();
    }
    let first = steps
        .iter()
        .enumerate()
        .filter_map(|(k, s)| s.right.map(|r| (k, mean_geo(s.left, r))))
        .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)))
        .map_or(0, |x| x.0);
    let mut left: Vec<usize> = (0..steps.len()).filter(|&k| k != first).collect();
    let mut out = vec![steps[first]];
    while !left.is_empty() {
        let last = out.last().expect("non-empty").left;
        let (pos, _) = left
            .iter()
            .enumerate()
            .map(|(p, &k)| (p, mean_geo(last, steps[k].left)))
            .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
            .expect("non-empty");
        out.push(steps[left.remove(pos)]);
    }
    out
}

impl Kcca {
    /// Train on every sample of `ds` with ground truth (others are skipped with a log line).
    ///
    /// # Errors
    /// [`Error::Training`] for bad settings, when fewer than 5 bodies can be used, or when a
    /// regression cannot be fitted.
    pub fn fit(ds: &Dataset, opts: &TrainOptions) -> Result<Kcca> {
        use rayon::prelude::*;
        let t0 = Instant::now();
        let settings = Settings::from_options(opts)?;
        let names: Vec<&'static str> = opts.landmarks.clone();
        let nl = names.len();
        if nl < 2 {
            return Err(Error::Training("kcca needs at least two landmarks".into()));
        }
        let bar = crate::phds::progress_bar(opts.progress, ds.len(), "kcca: descriptors");
        let bodies: Vec<TrainBody> = ds
            .samples
            .par_iter()
            .filter_map(|s| {
                let r = train_body(s, &names, &settings);
                bar.inc(1);
                match r {
                    Ok(b) => Some(b),
                    Err(e) => {
                        log::warn!("kcca: skipping {}: {e}", s.stem);
                        None
                    }
                }
            })
            .collect();
        bar.finish_and_clear();
        if bodies.len() < 5 {
            return Err(Error::Training(format!(
                "kcca needs at least 5 usable bodies; {} of the {} samples of {} could be used",
                bodies.len(),
                ds.len(),
                ds.name()
            )));
        }
        log::info!(
            "kcca: {} bodies prepared in {:.1} s",
            bodies.len(),
            t0.elapsed().as_secs_f64()
        );
        let mut bodies = bodies;
        let standard = {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(opts.seed ^ 0x5354_4400);
            let mut rows: Vec<&[f64]> = Vec::new();
            for b in &bodies {
                for _ in 0..256 {
                    rows.push(&b.rows[rng.random_range(0..b.rows.len())]);
                }
            }
            Standard::fit(&rows)
        };
        bodies.par_iter_mut().for_each(|b| {
            for r in b.rows.iter_mut() {
                standard.apply(r);
            }
        });

        // The dictionary: unsupervised, then supervised (§4.1.2).
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(opts.seed ^ 0x4b43_4341);
        let pick = |b: &TrainBody, k: usize, rng: &mut rand_chacha::ChaCha8Rng| -> Vec<usize> {
            let mut idx: Vec<usize> = (0..b.rows.len()).collect();
            idx.shuffle(rng);
            idx.truncate(k);
            idx.sort_unstable();
            idx
        };
        let mut samples: Vec<&[f64]> = Vec::new();
        for b in &bodies {
            for i in pick(b, settings.dictionary_rows, &mut rng) {
                samples.push(&b.rows[i]);
            }
        }
        let mut dictionary =
            Dictionary::from_samples(&samples, settings.atoms, settings.frequencies, opts.seed);
        sparse::learn(
            &mut dictionary,
            &samples,
            settings.lambda,
            settings.dictionary_epochs,
            opts.seed,
        );
        log::info!(
            "kcca: dictionary learned at {:.1} s",
            t0.elapsed().as_secs_f64()
        );
        let mut triplet_loss = Vec::new();
        if settings.supervised && settings.supervised_epochs > 0 {
            let mut by_subject: HashMap<&str, Vec<usize>> = HashMap::new();
            for (i, b) in bodies.iter().enumerate() {
                by_subject.entry(b.subject.as_str()).or_default().push(i);
            }
            let mut triplets = Vec::new();
            for (i, b) in bodies.iter().enumerate() {
                let same = &by_subject[b.subject.as_str()];
                let Some(&p) = same.iter().find(|&&j| j != i) else {
                    continue;
                };
                let others: Vec<usize> = (0..bodies.len())
                    .filter(|&j| bodies[j].subject != b.subject)
                    .collect();
                if others.is_empty() {
                    continue;
                }
                triplets.push((i, p, others[rng.random_range(0..others.len())]));
            }
            if triplets.is_empty() {
                log::warn!(
                    "kcca: no subject has two training bodies; the dictionary is learned \
                     without supervision (synth --poses-per-subject 2 makes such a set)"
                );
            } else {
                let bags: Vec<Bag> = bodies
                    .iter()
                    .map(|b| {
                        let idx = pick(b, settings.supervised_rows, &mut rng);
                        let w: f64 = idx.iter().map(|&i| b.weights[i]).sum();
                        Bag {
                            rows: idx.iter().map(|&i| b.rows[i].clone()).collect(),
                            weights: idx.iter().map(|&i| b.weights[i] / w).collect(),
                        }
                    })
                    .collect();
                let loss = TripletLoss {
                    alpha: settings.alpha,
                    margin: settings.margin,
                };
                triplet_loss = sparse::supervise(
                    &mut dictionary,
                    settings.lambda,
                    &bags,
                    &triplets,
                    &loss,
                    settings.supervised_epochs,
                    settings.rate,
                    opts.seed,
                );
                log::info!("kcca: triplet loss {triplet_loss:?}");
            }
        }

        log::info!(
            "kcca: supervision done at {:.1} s",
            t0.elapsed().as_secs_f64()
        );
        // Codes: every body's pooled code, and the code at each landmark.
        let coder = dictionary.coder(settings.lambda);
        // Per body: the pooled code `f` and the code at each landmark.
        type Coded = (Vec<f64>, Vec<Option<Vec<f64>>>);
        let coded: Vec<Coded> = bodies
            .par_iter()
            .map(|b| {
                let rows: Vec<&[f64]> = b.rows.iter().map(Vec::as_slice).collect();
                let f = coder.pool(&rows, &b.weights);
                let at =
                    b.at.iter()
                        .map(|a| a.map(|(v, _)| coder.code(&b.rows[v as usize])))
                        .collect();
                (f, at)
            })
            .collect();

        // Related atoms per landmark (§4.1.3).
        let related: Vec<Vec<usize>> = (0..nl)
            .map(|i| {
                let codes: Vec<&Vec<f64>> =
                    coded.iter().filter_map(|(_, at)| at[i].as_ref()).collect();
                let mut share: Vec<(usize, f64)> = (0..settings.atoms)
                    .map(|k| {
                        let on = codes.iter().filter(|z| z[k] != 0.0).count();
                        (k, on as f64 / codes.len().max(1) as f64)
                    })
                    .collect();
                let mut atoms: Vec<usize> = share
                    .iter()
                    .filter(|x| x.1 > settings.related_share)
                    .map(|x| x.0)
                    .collect();
                if atoms.len() < 2 {
                    // Beyond the paper: at least the two most often active atoms.
                    share.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
                    atoms = share.iter().take(2).map(|x| x.0).collect();
                    atoms.sort_unstable();
                }
                atoms
            })
            .collect();

        log::info!(
            "kcca: codes at {:.1} s; related atoms per landmark {:?}",
            t0.elapsed().as_secs_f64(),
            related.iter().map(Vec::len).collect::<Vec<_>>()
        );
        let rs = settings.regression();
        // Part level: SBD_i → p_i.
        let position: Vec<KccaRegressor> = (0..nl)
            .into_par_iter()
            .map(|i| {
                let (q, r): (Vec<Vec<f64>>, Vec<Vec<f64>>) = bodies
                    .iter()
                    .zip(&coded)
                    .filter_map(|(b, (f, _))| {
                        b.at[i].map(|(v, _)| {
                            (
                                related[i].iter().map(|&k| f[k]).collect(),
                                b.rows[v as usize].clone(),
                            )
                        })
                    })
                    .unzip();
                KccaRegressor::fit(&q, &r, &rs)
                    .map_err(|e| Error::Training(format!("kcca: {} position: {e}", names[i])))
            })
            .collect::<Result<_>>()?;

        // Steps and the symmetric pairs.
        let mut steps = Vec::new();
        for (i, n) in names.iter().enumerate() {
            let def = catalog::landmark(n);
            match def.map(|d| d.side) {
                Some(catalog::Side::Right) => {
                    let has_left = def
                        .and_then(|d| d.mirror())
                        .is_some_and(|m| names.contains(&m));
                    if !has_left {
                        steps.push(Step {
                            left: i,
                            right: None,
                        });
                    }
                }
                Some(catalog::Side::Left) => {
                    let right = def
                        .and_then(|d| d.mirror())
                        .and_then(|m| names.iter().position(|x| *x == m));
                    steps.push(Step { left: i, right });
                }
                _ => steps.push(Step {
                    left: i,
                    right: None,
                }),
            }
        }
        let full: Vec<usize> = (0..bodies.len())
            .filter(|&b| bodies[b].at.iter().all(Option::is_some))
            .collect();
        if full.len() < 5 {
            return Err(Error::Training(format!(
                "kcca: only {} training bodies have all {nl} landmarks (at least 5 needed)",
                full.len()
            )));
        }
        let mean_geo = |i: usize, j: usize| -> f64 {
            if i == j {
                return 0.0;
            }
            let t = tri(i, j, nl);
            full.iter().map(|&b| bodies[b].geodesics[t]).sum::<f64>() / full.len() as f64
        };
        let sequence = learn_sequence(&steps, &mean_geo);
        let pairs: Vec<(usize, usize)> = sequence
            .iter()
            .filter_map(|s| s.right.map(|r| (s.left, r)))
            .collect();

        // Holistic level: f → descriptors, geodesics, u.
        let f_rows: Vec<Vec<f64>> = full.iter().map(|&b| coded[b].0.clone()).collect();
        let desc_rows: Vec<Vec<f64>> = full
            .iter()
            .map(|&b| {
                bodies[b]
                    .at
                    .iter()
                    .flat_map(|a| bodies[b].rows[a.expect("full").0 as usize].clone())
                    .collect()
            })
            .collect();
        let geo_rows: Vec<Vec<f64>> = full.iter().map(|&b| bodies[b].geodesics.clone()).collect();
        let sym_rows: Vec<Vec<f64>> = full
            .iter()
            .map(|&b| {
                pairs
                    .iter()
                    .map(|&(l, r)| bodies[b].geodesics[tri(l, r, nl)])
                    .collect()
            })
            .collect();
        let holistic = |y: &[Vec<f64>], what: &str| -> Result<KccaRegressor> {
            // No pairs: a constant regressor on one zero output.
            let zeros: Vec<Vec<f64>>;
            let y = if y.first().is_some_and(|r| r.is_empty()) {
                zeros = y.iter().map(|_| vec![0.0]).collect();
                &zeros
            } else {
                y
            };
            KccaRegressor::fit(&f_rows, y, &rs)
                .map_err(|e| Error::Training(format!("kcca: {what}: {e}")))
        };
        let descriptors_reg = holistic(&desc_rows, "descriptors")?;
        let geodesics = holistic(&geo_rows, "geodesics")?;
        let symmetry = holistic(&sym_rows, "symmetry")?;

        // Part gate and descriptor spread.
        let allowed_parts: Vec<[bool; 14]> = (0..nl)
            .map(|i| {
                let mut count = [0usize; 14];
                for b in &bodies {
                    if let Some((_, p)) = b.at[i] {
                        if (0..14).contains(&p) {
                            count[p as usize] += 1;
                        }
                    }
                }
                let total: usize = count.iter().sum();
                let mut a = [false; 14];
                for p in 0..14 {
                    a[p] = count[p] >= 2 && count[p] as f64 >= 0.02 * total as f64;
                }
                if let Some(def) = rules::definition_parts(names[i]) {
                    for (p, v) in a.iter_mut().enumerate() {
                        *v &= def.contains(&(p as i32));
                    }
                }
                a
            })
            .collect();
        let spread: Vec<f64> = (0..nl)
            .map(|i| {
                let ps: Vec<&Vec<f64>> = bodies
                    .iter()
                    .filter_map(|b| b.at[i].map(|(v, _)| &b.rows[v as usize]))
                    .collect();
                let d = settings.frequencies;
                let mean: Vec<f64> = (0..d)
                    .map(|k| ps.iter().map(|p| p[k]).sum::<f64>() / ps.len().max(1) as f64)
                    .collect();
                (ps.iter().map(|p| detect::dist2(p, &mean)).sum::<f64>() / ps.len().max(1) as f64)
                    .sqrt()
                    .max(1e-6)
            })
            .collect();
        let mut subjects: Vec<&str> = bodies.iter().map(|b| b.subject.as_str()).collect();
        subjects.sort_unstable();
        subjects.dedup();
        Ok(Kcca {
            landmarks: names.iter().map(|s| s.to_string()).collect(),
            standard,
            dictionary,
            related,
            position,
            descriptors: descriptors_reg,
            geodesics,
            symmetry,
            sequence,
            allowed_parts,
            spread,
            triplet_loss,
            training: TrainingSummary {
                dataset: ds.name(),
                samples: bodies.len(),
                subjects: subjects.len(),
                seed: opts.seed,
                seconds: t0.elapsed().as_secs_f64(),
            },
            settings,
        })
    }

    /// Read a model file.
    ///
    /// # Errors
    /// [`Error::Model`] for another method or a bad payload.
    pub fn from_model(model: &ModelFile) -> Result<Kcca> {
        model.expect_method(METHOD, METHOD_VERSION)?;
        let mut k: Kcca = decode_payload(&model.payload)?;
        k.training = model.header.training.clone();
        k.validate().map_err(|message| Error::Model {
            path: "<model>".into(),
            message: format!("inconsistent kcca model: {message}"),
        })?;
        Ok(k)
    }

    /// Check that the parts of a decoded model fit together, so that a damaged or foreign
    /// payload is refused instead of failing during detection.
    fn validate(&self) -> std::result::Result<(), String> {
        let s = &self.settings;
        s.check().map_err(|e| e.to_string())?;
        let nl = self.landmarks.len();
        if nl < 2 {
            return Err(format!("{nl} landmarks"));
        }
        if let Some(n) = self
            .landmarks
            .iter()
            .find(|n| catalog::landmark(n).is_none())
        {
            return Err(format!("unknown landmark '{n}'"));
        }
        let d = s.frequencies;
        if self.dictionary.dims != d
            || self.dictionary.atoms != s.atoms
            || self.dictionary.data.len() != d * s.atoms
            || self.standard.mean.len() != d
            || self.standard.scale.len() != d
        {
            return Err("dictionary or standardisation does not match the settings".into());
        }
        if self.related.len() != nl
            || self.position.len() != nl
            || self.allowed_parts.len() != nl
            || self.spread.len() != nl
        {
            return Err("per-landmark tables of the wrong length".into());
        }
        if self.related.iter().flatten().any(|&k| k >= s.atoms) {
            return Err("a related atom outside the dictionary".into());
        }
        let pairs = self.sequence.iter().filter(|st| st.right.is_some()).count();
        let in_range = |i: usize| i < nl;
        if self
            .sequence
            .iter()
            .any(|st| !in_range(st.left) || st.right.is_some_and(|r| !in_range(r)))
        {
            return Err("a detection step names a landmark outside the model".into());
        }
        let check = |r: &KccaRegressor, din: usize, dout: usize, what: &str| {
            r.check(din, dout).map_err(|e| format!("{what}: {e}"))
        };
        for (i, r) in self.position.iter().enumerate() {
            check(r, self.related[i].len(), d, &self.landmarks[i])?;
        }
        check(&self.descriptors, s.atoms, nl * d, "descriptors")?;
        check(&self.geodesics, s.atoms, nl * (nl - 1) / 2, "geodesics")?;
        check(&self.symmetry, s.atoms, pairs.max(1), "symmetry")?;
        Ok(())
    }

    /// The same model with detection-time settings changed (`two_level`, `constraints`,
    /// `search`, `eps_geo`, `eps_vec`, `eps_sym`, `weights`, `first_candidates`, `passes`,
    /// `reach`, `restart_below`, `part_gate`, `refine`): the paper's ablations without retraining.
    ///
    /// # Errors
    /// [`Error::Training`] for a training-time or unknown key, or a bad value.
    pub fn with_detection_settings(
        &self,
        overrides: &std::collections::BTreeMap<String, serde_json::Value>,
    ) -> Result<Kcca> {
        const DETECTION: [&str; 13] = [
            "passes",
            "reach",
            "two_level",
            "constraints",
            "search",
            "eps_geo",
            "eps_vec",
            "eps_sym",
            "weights",
            "first_candidates",
            "restart_below",
            "part_gate",
            "refine",
        ];
        if let Some(k) = overrides.keys().find(|k| !DETECTION.contains(&k.as_str())) {
            return Err(Error::Training(format!(
                "kcca: '{k}' is not a detection setting (those are {})",
                DETECTION.join(", ")
            )));
        }
        let mut base = serde_json::to_value(&self.settings)
            .map_err(|e| Error::Other(format!("kcca settings: {e}")))?;
        let opts = TrainOptions {
            settings: overrides.clone(),
            ..TrainOptions::default()
        };
        // Parse the overrides as training options would, then copy them over.
        let parsed = serde_json::to_value(Settings::from_options(&opts)?)
            .map_err(|e| Error::Other(format!("kcca settings: {e}")))?;
        for k in overrides.keys() {
            base[k.as_str()] = parsed[k.as_str()].clone();
        }
        let mut out = self.clone();
        out.settings = serde_json::from_value(base)
            .map_err(|e| Error::Training(format!("kcca settings: {e}")))?;
        out.settings.check()?;
        Ok(out)
    }

    /// The catalog name of landmark `i`.
    fn name(&self, i: usize) -> &'static str {
        catalog::landmark(&self.landmarks[i])
            .map(|d| d.name)
            .unwrap_or("unknown")
    }

    /// Prediction on a prepared body whose options serve this model.
    fn predict_on(&self, body: &PreparedBody<'_>) -> Result<Prediction> {
        let not_body = body
            .segmentation
            .warnings
            .iter()
            .any(|w| matches!(w, bodymark_segment::Warning::NotABody { .. }));
        if not_body {
            // Every step of the method rests on the parts and the sides: on a shape the
            // segmenter does not take for a body it would only guess.
            return crate::phds::fold_segmentation(
                Err(Error::Input(
                    "kcca finds no landmarks on a shape that does not look like a body".into(),
                )),
                &body.segmentation,
                body.segment_s,
            );
        }
        self.predict_sequence(body)
    }

    /// [`Kcca::predict_on`] on a body the segmenter takes for a body.
    fn predict_sequence(&self, body: &PreparedBody<'_>) -> Result<Prediction> {
        use rayon::prelude::*;
        let s = &self.settings;
        let nl = self.landmarks.len();
        let mut timings = body.timings();
        let clock = Instant::now();
        let mut p = raw_descriptors(body, s)?;
        for r in p.iter_mut() {
            self.standard.apply(r);
        }
        timings.push(StageTime {
            stage: "descriptors".into(),
            seconds: clock.elapsed().as_secs_f64(),
        });
        let clock = Instant::now();
        let mesh = body.mesh();
        let h = area_weights(mesh);
        let coder = self.dictionary.coder(s.lambda);
        let codes: Vec<Vec<f64>> = p.par_iter().map(|r| coder.code(r)).collect();
        let f = sparse::pool(&codes, &h, s.atoms);
        timings.push(StageTime {
            stage: "bag of features".into(),
            seconds: clock.elapsed().as_secs_f64(),
        });
        let clock = Instant::now();
        let holistic = self.descriptors.predict(&f);
        let d = s.frequencies;
        let p_hat: Vec<Vec<f64>> = (0..nl)
            .map(|i| {
                if s.two_level {
                    let sbd: Vec<f64> = self.related[i].iter().map(|&k| f[k]).collect();
                    self.position[i].predict(&sbd)
                } else {
                    holistic[i * d..(i + 1) * d].to_vec()
                }
            })
            .collect();
        let g_hat = self.geodesics.predict(&f);
        let u_hat = self.symmetry.predict(&f);
        timings.push(StageTime {
            stage: "regress".into(),
            seconds: clock.elapsed().as_secs_f64(),
        });

        let clock = Instant::now();
        let ctx = crate::heatkp::rules_context(body);
        let parts = body.parts14();
        let diameter = body.diameter();
        let mut warnings = Vec::new();
        // Candidate sets X_i (Algorithm 2, with the part gate and the side); `false` where no
        // vertex is on the landmark's side and both sides had to be taken.
        let candidates: Vec<(Vec<u32>, bool)> = (0..nl)
            .map(|i| {
                let name = self.name(i);
                let side = match catalog::landmark(name).map(|d| d.side) {
                    Some(catalog::Side::Left) => Some(1.0),
                    Some(catalog::Side::Right) => Some(-1.0),
                    _ => None,
                };
                let decider = rules::decider_of(name);
                let on_side = |v: usize| {
                    side.is_none_or(|sign| rules::vertex_on_side(&ctx, v, sign, 0.0, decider))
                };
                let part_ok = |v: usize| {
                    !s.part_gate
                        || parts.get(v).is_some_and(|&l| {
                            (0..14).contains(&l) && self.allowed_parts[i][l as usize]
                        })
                };
                let atom_ok = |v: usize| self.related[i].iter().any(|&k| codes[v][k] != 0.0);
                let all: Vec<u32> = (0..mesh.vertex_count() as u32).collect();
                for level in 0..3 {
                    let c: Vec<u32> = all
                        .iter()
                        .copied()
                        .filter(|&v| {
                            let v = v as usize;
                            on_side(v) && (level >= 2 || part_ok(v)) && (level >= 1 || atom_ok(v))
                        })
                        .collect();
                    if !c.is_empty() {
                        return (c, true);
                    }
                }
                (all, side.is_none())
            })
            .collect();
        for (i, (_, sided)) in candidates.iter().enumerate() {
            if !sided {
                warnings.push(format!(
                    "kcca: no vertex is on the side of {} (body frame and segments); it was \
                     sought on both sides and its confidence halved",
                    self.name(i)
                ));
            }
        }
        let desc = |v: u32| p[v as usize].as_slice();
        let ranked: Vec<Vec<(u32, f64)>> = (0..nl)
            .map(|i| detect::by_descriptor(&candidates[i].0, &p_hat[i], &desc))
            .collect();
        let conf_of = |i: usize, found: &detect::Found| -> f64 {
            let z = found.distance2 / (2.0 * self.spread[i] * self.spread[i]);
            let side = if candidates[i].1 { 1.0 } else { 0.5 };
            (-z).exp() * 0.5f64.powi(found.relaxations as i32) * side
        };
        let c = s.constraints();
        let find = |i: usize, rel: &[detect::Relation<'_>], sym: Option<&detect::Symmetry<'_>>| {
            match s.search {
                Search::First => detect::search(&ranked[i], &desc, rel, sym, &c),
                Search::Cost => {
                    detect::search_cost(&ranked[i], &desc, rel, sym, &c, self.spread[i])
                }
            }
            .ok_or_else(|| Error::Input("kcca: no candidate vertex".into()))
        };
        let g_of = |i: usize, j: usize| g_hat[tri(i, j, nl)];
        let mut fields: HashMap<u32, Vec<f64>> = HashMap::new();
        let mut found: Vec<Option<(u32, f64)>> = vec![None; nl];
        let pair_index: HashMap<usize, usize> = self
            .sequence
            .iter()
            .filter_map(|st| st.right.map(|_| st.left))
            .enumerate()
            .map(|(k, l)| (l, k))
            .collect();
        let mut remaining: Vec<Step> = self.sequence.clone();
        let mut anchor: Option<Step> = None;
        let mut recent: Vec<Step> = Vec::new();
        let mut restarts = 0usize;
        while !remaining.is_empty() {
            // A new run starts with the sequence's first step, and after a weak link with the
            // remaining step whose best candidate is the most confident.
            let pos = if anchor.is_none() && restarts > 0 {
                let best = |i: usize| {
                    ranked[i].first().map_or(0.0, |&(v, d2)| {
                        conf_of(
                            i,
                            &detect::Found {
                                vertex: v,
                                distance2: d2,
                                relaxations: 0,
                            },
                        )
                    })
                };
                (0..remaining.len())
                    .map(|k| {
                        let st = remaining[k];
                        (
                            k,
                            st.right
                                .map_or(best(st.left), |r| best(st.left).min(best(r))),
                        )
                    })
                    .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)))
                    .map_or(0, |x| x.0)
            } else {
                0
            };
            let step = remaining.remove(pos);
            let first_of_run = anchor.is_none();
            // The predecessors of each side: the run's first step, i−2 and i−1.
            let member = |st: Step, left: bool| {
                if left {
                    st.left
                } else {
                    st.right.unwrap_or(st.left)
                }
            };
            let preds = |left: bool| -> Vec<(usize, f64)> {
                let mut v: Vec<(usize, f64)> = Vec::new();
                if let Some(a) = anchor {
                    v.push((member(a, left), s.weights[0]));
                }
                let n = recent.len();
                if n >= 2 {
                    v.push((member(recent[n - 2], left), s.weights[1]));
                }
                if n >= 1 {
                    v.push((member(recent[n - 1], left), s.weights[2]));
                }
                // A predecessor twice (the anchor is also i−1) counts once, with both weights.
                let mut out: Vec<(usize, f64)> = Vec::new();
                for (j, w) in v {
                    match out.iter_mut().find(|x| x.0 == j) {
                        Some(x) => x.1 += w,
                        None => out.push((j, w)),
                    }
                }
                out
            };
            for (j, _) in preds(true).into_iter().chain(preds(false)) {
                if let Some((v, _)) = found[j] {
                    fields.entry(v).or_insert_with(|| field(mesh, v, diameter));
                }
            }
            let diffs: HashMap<(usize, usize), Vec<f64>> = {
                let mut m = HashMap::new();
                for &left in &[true, false] {
                    let i = member(step, left);
                    for (j, _) in preds(left) {
                        let dv: Vec<f64> = (0..d)
                            .map(|k| holistic[i * d + k] - holistic[j * d + k])
                            .collect();
                        m.insert((i, j), dv);
                    }
                }
                m
            };
            let make = |i: usize, left: bool| -> Vec<detect::Relation<'_>> {
                if !s.constraints {
                    return Vec::new();
                }
                preds(left)
                    .into_iter()
                    .filter_map(|(j, w)| {
                        let (v, _) = found[j]?;
                        Some(detect::Relation {
                            weight: w,
                            geodesic: g_of(i, j),
                            difference: diffs.get(&(i, j))?,
                            found: &p[v as usize],
                            field: fields.get(&v)?,
                        })
                    })
                    .collect()
            };
            let (fl, fr) = match step.right {
                Some(r) if first_of_run => {
                    let u = pair_index.get(&step.left).map_or(f64::NAN, |&k| u_hat[k]);
                    let mut fieldf = |v: u32| field(mesh, v, diameter);
                    // A run's first step has no predecessors: the symmetry term alone.
                    let (a, b) = detect::search_first_pair(
                        &ranked[step.left],
                        &ranked[r],
                        u,
                        s.first_candidates,
                        &mut fieldf,
                        &c,
                        s.constraints && u.is_finite(),
                    )
                    .ok_or_else(|| Error::Input("kcca: no candidate vertex".into()))?;
                    (a, Some(b))
                }
                Some(r) => {
                    let a = find(step.left, &make(step.left, true), None)?;
                    let u = pair_index.get(&step.left).map_or(f64::NAN, |&k| u_hat[k]);
                    let fa = field(mesh, a.vertex, diameter);
                    let sym = (s.constraints && u.is_finite()).then_some(detect::Symmetry {
                        distance: u,
                        field: &fa,
                    });
                    let b = find(r, &make(r, false), sym.as_ref())?;
                    (a, Some(b))
                }
                None => {
                    let a = find(step.left, &make(step.left, true), None)?;
                    (a, None)
                }
            };
            let cl = conf_of(step.left, &fl);
            found[step.left] = Some((fl.vertex, cl));
            let mut conf = cl;
            if let (Some(r), Some(fr)) = (step.right, fr) {
                let cr = conf_of(r, &fr);
                found[r] = Some((fr.vertex, cr));
                conf = conf.min(cr);
            }
            if first_of_run {
                anchor = Some(step);
            }
            if conf < s.restart_below && !remaining.is_empty() {
                anchor = None;
                recent.clear();
                restarts += 1;
            } else {
                recent.push(step);
            }
        }
        // Beyond the paper: every landmark again against all the others found (multilateration
        // on the holistic level's geodesic distances), `passes` times in sequence order.
        // Which landmarks anchor the others: the sequence's confidence at first, then the
        // descriptor's support of each new place (its reported confidence also counts the
        // geodesic fit).
        let mut trust: Vec<f64> = found.iter().map(|f| f.map_or(0.0, |x| x.1)).collect();
        for _ in 0..s.passes {
            for v in found.iter().flatten().map(|f| f.0).collect::<Vec<_>>() {
                fields.entry(v).or_insert_with(|| field(mesh, v, diameter));
            }
            for st in &self.sequence {
                for i in std::iter::once(st.left).chain(st.right) {
                    if found[i].is_none() {
                        continue;
                    }
                    let anchors: Vec<(f64, f64, &Vec<f64>)> = (0..nl)
                        .filter(|&j| j != i)
                        .filter_map(|j| {
                            let (v, _) = found[j]?;
                            let cj = trust[j];
                            let g = g_of(i, j);
                            let f = fields.get(&v)?;
                            (cj >= s.restart_below && g.is_finite() && g > 0.5 && g <= s.reach)
                                .then_some((g, 1.0 / g, f))
                        })
                        .collect();
                    let wsum: f64 = anchors.iter().map(|a| a.1).sum();
                    if anchors.len() < 3 || wsum <= 0.0 {
                        continue;
                    }
                    let s2 = 2.0 * self.spread[i] * self.spread[i];
                    let best = ranked[i]
                        .iter()
                        .map(|&(v, d2)| {
                            let geo: f64 = anchors
                                .iter()
                                .map(|(g, w, f)| w * (g - f[v as usize]).powi(2))
                                .sum::<f64>()
                                / wsum;
                            (v, d2, geo, d2 / s2 + geo / s.eps_geo)
                        })
                        .min_by(|a, b| a.3.total_cmp(&b.3).then(a.0.cmp(&b.0)));
                    if let Some((v, d2, geo, _)) = best {
                        // The confidence of the new place: its descriptor distance, halved for
                        // each ×4 relaxation its geodesic deviation would need under ε_geo.
                        let conf = conf_of(
                            i,
                            &detect::Found {
                                vertex: v,
                                distance2: d2,
                                relaxations: detect::relaxations_for(geo / s.eps_geo, &c),
                            },
                        );
                        found[i] = Some((v, conf));
                        trust[i] = conf_of(
                            i,
                            &detect::Found {
                                vertex: v,
                                distance2: d2,
                                relaxations: 0,
                            },
                        );
                        fields.entry(v).or_insert_with(|| field(mesh, v, diameter));
                    }
                }
            }
        }
        if restarts > 0 {
            log::debug!("kcca: the sequence restarted {restarts} time(s)");
        }
        timings.push(StageTime {
            stage: "detect".into(),
            seconds: clock.elapsed().as_secs_f64(),
        });

        let back = body.back_map();
        let selection = rules::Selection::from_env();
        let mut landmarks = Vec::new();
        for (i, f) in found.iter().enumerate() {
            let Some((v, conf)) = *f else { continue };
            let name = self.name(i);
            let mut x = mesh.positions[v as usize];
            if s.refine && selection.includes(name) {
                x = ctx.refine(name, x).unwrap_or(x);
            }
            let Some(point) = back.project(x) else {
                continue;
            };
            let position = body.input.point_at(&point);
            landmarks.push(Detection {
                name,
                point,
                position,
                vertex: body.input.nearest_corner(&point),
                confidence: conf.clamp(0.0, 1.0),
                off_surface: (position - x).length(),
            });
        }
        if landmarks.is_empty() {
            warnings.push("kcca placed no landmark".to_string());
        }
        let pred = Prediction {
            landmarks,
            warnings,
            timings,
        };
        crate::phds::fold_segmentation(Ok(pred), &body.segmentation, body.segment_s)
    }
}

impl Landmarker for Kcca {
    fn method(&self) -> &'static str {
        METHOD
    }

    fn landmarks(&self) -> Vec<&'static str> {
        (0..self.landmarks.len()).map(|i| self.name(i)).collect()
    }

    fn predict(&self, mesh: &Mesh) -> Result<Prediction> {
        let body = PreparedBody::new(mesh, self.settings.prepare_options())?;
        self.predict_on(&body)
    }

    fn preparation(&self) -> Option<PrepareOptions> {
        Some(self.settings.prepare_options())
    }

    fn predict_prepared(&self, body: &PreparedBody<'_>) -> Result<Prediction> {
        if body.options.serves(&self.settings.prepare_options()) {
            self.predict_on(body)
        } else {
            self.predict(body.input)
        }
    }

    fn to_model(&self) -> Result<ModelFile> {
        let payload = encode_payload(self)?;
        let names = self.landmarks();
        ModelFile::with_settings(
            METHOD,
            METHOD_VERSION,
            &names,
            self.training.clone(),
            &self.settings,
            payload,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triangle_index_is_a_bijection() {
        let n = 7;
        let mut seen = vec![false; n * (n - 1) / 2];
        for i in 0..n {
            for j in i + 1..n {
                let t = tri(i, j, n);
                assert!(!seen[t]);
                seen[t] = true;
                assert_eq!(tri(j, i, n), t);
            }
        }
        assert!(seen.iter().all(|x| *x));
    }

    #[test]
    fn settings_parse_and_reject() {
        let mut o = TrainOptions::default();
        o.settings.insert("atoms".into(), serde_json::json!(32));
        o.settings.insert("refine".into(), serde_json::json!("off"));
        o.settings
            .insert("weights".into(), serde_json::json!("0.2+0.3+0.5"));
        let s = Settings::from_options(&o).unwrap();
        assert_eq!(s.atoms, 32);
        assert!(!s.refine);
        assert_eq!(s.weights, [0.2, 0.3, 0.5]);
        o.settings.insert("colour".into(), serde_json::json!(1));
        let e = Settings::from_options(&o).unwrap_err().to_string();
        assert!(e.contains("colour") && e.contains("lambda"), "{e}");
        let mut o = TrainOptions::default();
        o.settings.insert("atoms".into(), serde_json::json!("many"));
        assert!(Settings::from_options(&o).is_err());
    }

    #[test]
    fn the_sequence_starts_at_the_widest_pair_and_walks_to_the_nearest() {
        // Landmarks 0/1 a pair 10 apart, 2/3 a pair 50 apart, 4 mid-line; distances from the
        // left members: 2→0 is 5, 2→4 is 30, 0→4 is 20.
        let steps = vec![
            Step {
                left: 0,
                right: Some(1),
            },
            Step {
                left: 2,
                right: Some(3),
            },
            Step {
                left: 4,
                right: None,
            },
        ];
        let g = |i: usize, j: usize| -> f64 {
            let (a, b) = if i < j { (i, j) } else { (j, i) };
            match (a, b) {
                (0, 1) => 10.0,
                (2, 3) => 50.0,
                (0, 2) => 5.0,
                (2, 4) => 30.0,
                (0, 4) => 20.0,
                _ => 100.0,
            }
        };
        let seq = learn_sequence(&steps, &g);
        assert_eq!(
            seq.iter().map(|s| s.left).collect::<Vec<_>>(),
            vec![2, 0, 4]
        );
    }
}
