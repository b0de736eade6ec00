//! `mrf`: landmarks as the most probable state of a Markov network on the bending-invariant
//! canonical form (paper 003, Wuhrer et al.).
//!
//! Each landmark is a node whose labels are candidate vertices `F_i` of the scan. Its node
//! potential (Eq. 2) is a Gaussian on the geodesic-circle descriptor of §4.1
//! ([`bodymark_spectral::geodesic_circles`]); each edge of a tree of landmarks carries a
//! Gaussian (Eq. 3) on the landmarks' distance and difference vector in the canonical form
//! (MDS of geodesic distances, [`bodymark_spectral::mds::canonical_form`]), scaled by the
//! geodesic diameter. Training (§5) fits the Gaussians by maximum likelihood and the mean
//! landmark positions `p̄_i` on the canonical forms, aligned by their principal axes and the
//! best of the eight sign choices. Prediction (§6) aligns the scan's canonical form the same
//! way, takes `F_i` as the nearest vertices of `p̄_i` (in 3D for the crotch, in the plane of
//! the first two principal axes for the legs, of the first and third for the rest) and runs
//! belief propagation ([`network`]), exact on the tree.
//!
//! Beyond the paper:
//! * fully automatic: all eight alignments are scored by the network's own MAP likelihood and
//!   the best is kept, its share of the eight likelihoods being a confidence; left and right
//!   are then taken from the body frame and the sided segments, which see what an intrinsic
//!   method cannot (a body and its mirror image have the same canonical form);
//! * all 44 catalog landmarks on a tree that follows the kinematic chain ([`chain_parent`]);
//!   `seed8` gives the paper's network;
//! * candidates only on the body parts where the landmark's training positions lie (the
//!   segmenter's parts; learned), each landmark's confidence the marginal probability near its
//!   MAP vertex (sum-product on the same tree);
//! * the descriptor is computed only at farthest-point candidate sites, and each MAP site is
//!   polished to the best working vertex near it ([`Mrf::polish`]);
//! * landmarks defined by an extremity or a segment boundary are then moved by their catalog
//!   definition ([`Mrf::extremal`], [`between_the_legs`], [`Mrf::junction`]), and the
//!   catalog's refinement rules follow.
//!
//! The scan is prepared once ([`crate::PreparedBody`], shared with the other methods); the
//! canonical form and the descriptors are this method's own.

pub mod experiments;
pub mod network;

use crate::model::{decode_payload, encode_payload};
use crate::{
    Detection, Error, Landmarker, ModelFile, Prediction, PrepareOptions, PreparedBody, Result,
    StageTime, TrainOptions, TrainingSummary,
};
use bodymark_data::catalog;
use bodymark_data::dataset::{Dataset, Sample};
use bodymark_mesh::{DVec3, Mesh};
use bodymark_spectral::geodesic_circles::{self, GeodesicCircleOptions};
use bodymark_spectral::mds::{canonical_form, CanonicalOptions};
use network::{Factors, Gaussian};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// The method name.
pub const METHOD: &str = "mrf";
/// Version of the payload this build writes and reads.
pub const METHOD_VERSION: u32 = 1;

/// The registry entry of `mrf`.
pub const MRF: crate::Method = crate::Method {
    name: METHOD,
    summary: "paper 003: Markov network on the canonical form (MDS of geodesic distances), \
              geodesic-circle node potentials, belief propagation on a tree",
    train: Some(train),
    load,
    builtin: Some(builtin),
};

/// The embedded default model (see `crates/landmark/models/README.md`).
pub static DEFAULT_MODEL: &[u8] = include_bytes!("../../models/mrf-default.bmmodel");

/// The embedded model (the registry's `builtin`), decoded once per process.
///
/// # Errors
/// [`Error::Model`] if the embedded bytes do not decode (a build problem).
pub fn builtin() -> Result<Box<dyn Landmarker>> {
    static CACHE: std::sync::OnceLock<std::result::Result<Mrf, String>> =
        std::sync::OnceLock::new();
    crate::model::embedded(&CACHE, DEFAULT_MODEL, "mrf", Mrf::from_model)
        .map(|m| Box::new(m) as Box<dyn Landmarker>)
}

/// Train `mrf` (the registry's `train`).
///
/// # Errors
/// As [`Mrf::fit`].
pub fn train(ds: &Dataset, opts: &TrainOptions) -> Result<Box<dyn Landmarker>> {
    Ok(Box::new(Mrf::fit(ds, opts)?))
}

/// Load an `mrf` model file (the registry's `load`).
///
/// # Errors
/// [`Error::Model`] for a model of another method or a bad payload.
pub fn load(model: &ModelFile) -> Result<Box<dyn Landmarker>> {
    Ok(Box::new(Mrf::from_model(model)?))
}

/// The settings of `mrf` (`--set key=value` when training).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MrfSettings {
    /// Working-mesh vertex count. Default 2048 (shared with `phds`).
    pub working_vertices: usize,
    /// Farthest-point samples `n'` the canonical form is computed on before every other
    /// vertex is placed against them (paper 003 §2, after Wuhrer et al. 2007). Default 100
    /// (150 is as accurate on held-out bodies and 0.12 s slower).
    pub canonical_samples: usize,
    /// Number of geodesic-circle radii (the paper's descriptor has twenty). Default 20.
    pub radii: usize,
    /// Largest radius, as a fraction of the geodesic diameter; the radii are evenly spaced up
    /// to it. Default 0.15.
    pub max_radius: f64,
    /// Candidate sites: the working vertices (farthest-point samples) where the descriptor is
    /// computed and the labels `F_i` are drawn from. Default 768 (1024: 0.1 s slower, the same
    /// on held-out synthetic bodies, a little worse on SHREC'07's `seed8`).
    pub sites: usize,
    /// Candidate sites per landmark and alignment (`|F_i|`). Default 80.
    pub candidates: usize,
    /// Radius (fraction of the diameter) around the MAP vertex within which an extremal
    /// landmark ([`EXTREMAL`]) moves to the point furthest out by its
    /// catalog definition. Default 0.06; 0 turns it off.
    pub extremal_radius: f64,
    /// Covariance shrinkage of every Gaussian (0 = maximum likelihood). Default 0.1.
    pub shrinkage: f64,
    /// Weight of the node potentials' log-likelihood against the edges'. Default 1.
    pub node_weight: f64,
    /// Search candidates only on the body parts where the landmark's training positions lie.
    /// Default true.
    pub part_gate: bool,
    /// Share of a landmark's training positions a part needs to be allowed. Default 0.02.
    pub min_part_share: f64,
    /// Radius (fraction of the diameter) within which the marginal probability around the
    /// MAP vertex counts towards a landmark's confidence. Default 0.03.
    pub confidence_radius: f64,
    /// Radius (fraction of the diameter) within which a landmark defined on a segment
    /// boundary ([`JUNCTIONS`]) moves onto it ([`Mrf::junction`]). Default 0.08; 0 turns it
    /// off.
    #[serde(default = "default_junction_radius")]
    pub junction_radius: f64,
    /// Apply the catalog's refinement rules to the prediction. Default true.
    pub refine: bool,
    /// Move each MAP site to the best working vertex near it ([`Mrf::polish`]). Default true.
    pub polish: bool,
}

impl Default for MrfSettings {
    fn default() -> Self {
        MrfSettings {
            working_vertices: 2048,
            canonical_samples: 100,
            radii: 20,
            max_radius: 0.15,
            sites: 768,
            candidates: 80,
            extremal_radius: 0.06,
            shrinkage: 0.1,
            node_weight: 1.0,
            part_gate: true,
            min_part_share: 0.02,
            confidence_radius: 0.03,
            junction_radius: default_junction_radius(),
            refine: true,
            polish: true,
        }
    }
}

fn default_junction_radius() -> f64 {
    0.08
}

const SETTING_KEYS: &str = "working_vertices, canonical_samples, radii, max_radius, sites, \
     candidates, extremal_radius, \
     shrinkage, node_weight, part_gate, min_part_share, confidence_radius, junction_radius, refine, polish";

impl MrfSettings {
    /// The defaults with `--set` values applied.
    ///
    /// # Errors
    /// [`Error::Training`] for an unknown key or a value of the wrong kind.
    pub fn from_options(opts: &TrainOptions) -> Result<MrfSettings> {
        let mut s = MrfSettings::default();
        let bad = |k: &str, v: &serde_json::Value, what: &str| {
            Error::Training(format!("mrf setting '{k}' must be {what}, not {v}"))
        };
        for (k, v) in &opts.settings {
            let num = || v.as_f64().ok_or_else(|| bad(k, v, "a number"));
            let whole = || {
                v.as_u64()
                    .map(|n| n as usize)
                    .ok_or_else(|| bad(k, v, "a whole number"))
            };
            let flag = || {
                v.as_bool()
                    .or_else(|| v.as_str().map(|t| t == "true" || t == "on"))
                    .ok_or_else(|| bad(k, v, "true or false"))
            };
            match k.as_str() {
                "working_vertices" => s.working_vertices = whole()?.max(200),
                "canonical_samples" => s.canonical_samples = whole()?.max(10),
                "radii" => s.radii = whole()?.clamp(1, 100),
                "max_radius" => s.max_radius = num()?.clamp(1e-3, 1.0),
                "sites" => s.sites = whole()?.clamp(16, 100_000),
                "candidates" => s.candidates = whole()?.clamp(1, 2000),
                "extremal_radius" => s.extremal_radius = num()?.max(0.0),
                "shrinkage" => s.shrinkage = num()?.clamp(0.0, 0.99),
                "node_weight" => s.node_weight = num()?.max(0.0),
                "part_gate" => s.part_gate = flag()?,
                "min_part_share" => s.min_part_share = num()?.clamp(0.0, 1.0),
                "confidence_radius" => s.confidence_radius = num()?.max(0.0),
                "junction_radius" => s.junction_radius = num()?.max(0.0),
                "refine" => s.refine = flag()?,
                "polish" => s.polish = flag()?,
                other => {
                    return Err(Error::Training(format!(
                        "unknown mrf setting '{other}'; known: {SETTING_KEYS}"
                    )))
                }
            }
        }
        Ok(s)
    }

    /// The shared preparation these settings need (no eigenpairs: the method is geodesic).
    pub fn prepare_options(&self) -> PrepareOptions {
        PrepareOptions {
            fill_holes: false,
            working_vertices: self.working_vertices,
            eigenpairs: 0,
        }
    }

    /// The geodesic-circle radii, as fractions of the diameter.
    pub fn radius_fractions(&self) -> Vec<f64> {
        (1..=self.radii)
            .map(|i| self.max_radius * i as f64 / self.radii as f64)
            .collect()
    }
}

/// The landmarks moved to the point furthest out by their definition near the network's
/// choice ([`Mrf::extremal`]): name, the `parts8` labels its definition names (head, torso,
/// hand, foot), and its search radius as a fraction of the diameter (`None`:
/// [`MrfSettings::extremal_radius`]). Measured on held-out synthetic bodies (val31, 40 bodies):
/// the fingertips went from 58–62 to 19–26 mm mean error, the toes from 33–37 to 18–30, the
/// crotch from 60 to 50 (then to 32 by [`between_the_legs`]); the elbows got worse (50–53 →
/// 80–85), so they are not among them. The heels' "most posterior point of the foot" made them
/// worse at the others' 0.06 (19–21 → 32 mm); at 0.015, heels 15.5/19.5 → 14.6/19.4 mm on val31
/// and 0.0236/0.0146 → 0.0209/0.0133 of the diameter on SHREC'07 (18 bodies); at 0.03 SHREC'07
/// was better (0.0182/0.0115) and val31 worse (25.4/24.6 mm).
pub const EXTREMAL: [(&str, &[i32], Option<f64>); 8] = [
    ("head_top", &[0], None),
    ("crotch", &[1], None),
    ("fingertip_l", &[4], None),
    ("fingertip_r", &[4], None),
    ("toe_l", &[7], None),
    ("toe_r", &[7], None),
    ("heel_l", &[7], Some(0.015)),
    ("heel_r", &[7], Some(0.015)),
];

/// Landmarks on the boundary of two segments (`parts14` of the left side; the right side's
/// are one more): the elbows between upper arm and forearm (the boundary is at the elbow
/// crease), the wrist between forearm and hand, the inner knee between thigh and shank.
/// Measured on held-out synthetic bodies (val31) and SHREC'07 (18 bodies): elbow 48.7/54.5 →
/// 42.1/51.6 mm, inner elbow 72.9/60.8 → 68.3/55.8, inner knee 73.8/80.1 → 57.2/64.3, wrist
/// 34.6/36.2 → 31.5/36.4, and better on SHREC'07 for each; the knee (the patella is in front
/// of the crease: 46.7/61.7 → 70.6/84.7) and the ankle (no change) are not among them.
pub const JUNCTIONS: [(&str, i32, i32); 4] = [
    ("elbow", 2, 4),
    ("elbow_inner", 2, 4),
    ("wrist", 4, 6),
    ("knee_inner", 8, 10),
];

/// The plane a landmark's candidates are searched in (paper 003 §6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Projection {
    /// All three principal axes (the crotch).
    Full,
    /// The first two (the legs' plane: heels and the other leg landmarks).
    Xy,
    /// The first and the third (the arms' plane: everything else).
    Xz,
}

impl Projection {
    /// The paper's plane for a landmark: the crotch in 3D, the heels (and, extending the
    /// paper, every leg landmark) in the first two axes, the rest in the first and third.
    pub fn of(name: &str) -> Projection {
        match crate::heatkp::base_name(name) {
            "crotch" => Projection::Full,
            "heel" | "toe" | "ankle" | "knee" | "knee_inner" | "hip" => Projection::Xy,
            _ => Projection::Xz,
        }
    }

    /// Squared distance of `a` and `b` in this plane.
    pub fn distance2(self, a: DVec3, b: DVec3) -> f64 {
        let d = a - b;
        match self {
            Projection::Full => d.length_squared(),
            Projection::Xy => d.x * d.x + d.y * d.y,
            Projection::Xz => d.x * d.x + d.z * d.z,
        }
    }
}

/// `x` with the principal axes' signs of alignment `s` (bit `k` set: axis `k` negated); the
/// eight alignments of paper 003 §5–6.
pub fn flip(x: DVec3, s: usize) -> DVec3 {
    let f = |bit: usize| if s >> bit & 1 == 1 { -1.0 } else { 1.0 };
    DVec3::new(x.x * f(0), x.y * f(1), x.z * f(2))
}

/// The parent of a catalog landmark on the full network's tree: the kinematic chain from the
/// crotch (the root) up the spine to the face and down each limb. A sided landmark's parent
/// is on its own side.
pub fn chain_parent(name: &str) -> Option<&'static str> {
    let base = crate::heatkp::base_name(name);
    let parent = match base {
        "crotch" => return None,
        "navel" | "hip" => "crotch",
        "neck_front" | "waist" => "navel",
        "neck_back" | "chin" | "nipple" => "neck_front",
        "mouth" => "chin",
        "nose_tip" => "mouth",
        "head_top" | "eye" => "nose_tip",
        "ear" => "eye",
        "acromion" => "neck_back",
        "axilla" | "elbow" => "acromion",
        "elbow_inner" | "wrist" => "elbow",
        "knuckle" => "wrist",
        "fingertip" => "knuckle",
        "iliocristale" => "waist",
        "knee" => "hip",
        "knee_inner" | "ankle" => "knee",
        "heel" => "ankle",
        "toe" => "heel",
        _ => return None,
    };
    let suffix = &name[base.len()..];
    catalog::landmark(&format!("{parent}{suffix}"))
        .or_else(|| catalog::landmark(parent))
        .map(|d| d.name)
}

/// The network over `names`: each landmark's parent is its nearest ancestor on the
/// [`chain_parent`] chain that is among `names`; the roots other than the first are hung
/// under the first, so the network is one tree.
pub fn network_tree(names: &[&str]) -> Vec<Option<usize>> {
    let index = |n: &str| names.iter().position(|m| *m == n);
    let mut parent: Vec<Option<usize>> = names
        .iter()
        .map(|n| {
            let mut cur = chain_parent(n);
            while let Some(c) = cur {
                if let Some(i) = index(c) {
                    return Some(i);
                }
                cur = chain_parent(c);
            }
            None
        })
        .collect();
    if let Some(root) = parent.iter().position(|p| p.is_none()) {
        for (i, p) in parent.iter_mut().enumerate() {
            if p.is_none() && i != root {
                *p = Some(root);
            }
        }
    }
    parent
}

/// What `mrf` derives from a prepared body: the canonical form and the per-vertex labels it
/// reads.
#[derive(Debug, Clone)]
pub struct MrfBody {
    /// Canonical position of every working vertex, on its principal axes (largest variance
    /// first), divided by the geodesic diameter.
    pub canon: Vec<DVec3>,
    /// `parts14` label of every working vertex.
    pub parts14: Vec<i32>,
    /// Signed distance of every working vertex along the body frame's left axis.
    pub lateral: Vec<f64>,
    /// The body frame's up axis.
    pub up: DVec3,
    /// Geodesic diameter of the working mesh.
    pub diameter: f64,
    /// The candidate sites (working vertices, farthest-point order).
    pub sites: Vec<u32>,
    /// Seconds the canonical form took.
    pub canonical_s: f64,
}

impl MrfBody {
    /// Compute the canonical form of `body`'s working mesh.
    ///
    /// # Errors
    /// [`Error::Input`] when the canonical form cannot be computed.
    pub fn new(body: &PreparedBody<'_>, settings: &MrfSettings) -> Result<MrfBody> {
        let t = Instant::now();
        let mesh = body.mesh();
        let opts = CanonicalOptions {
            landmarks: settings.canonical_samples,
            ..Default::default()
        };
        let c = canonical_form(mesh, &opts)
            .map_err(|e| Error::Input(format!("canonical form: {e}")))?;
        let diameter = body.diameter().max(f64::MIN_POSITIVE);
        let frame = &body.segmentation.frame;
        Ok(MrfBody {
            canon: c.positions.iter().map(|p| *p / diameter).collect(),
            parts14: body.parts14().to_vec(),
            lateral: mesh
                .positions
                .iter()
                .map(|p| (*p - frame.origin).dot(frame.left))
                .collect(),
            up: frame.up,
            diameter,
            sites: farthest_points(&mesh.positions, settings.sites),
            canonical_s: t.elapsed().as_secs_f64(),
        })
    }

    /// Whether working vertex `v` is on the body's left: its sided segment's side, else the
    /// side of the body frame's left axis it is on.
    pub fn is_left(&self, v: usize) -> bool {
        crate::heatkp::side_of(self.parts14[v]).unwrap_or(self.lateral[v] > 0.0)
    }

    /// The geodesic-circle descriptors (paper 003 §4.1) at `vertices`, radii relative to the
    /// diameter.
    ///
    /// # Errors
    /// [`Error::Input`] when the descriptor fails.
    pub fn descriptors(
        &self,
        mesh: &Mesh,
        settings: &MrfSettings,
        vertices: &[u32],
    ) -> Result<Vec<Vec<f64>>> {
        let opts = GeodesicCircleOptions {
            radii: settings.radius_fractions(),
            scale: Some(self.diameter),
        };
        let m = geodesic_circles::descriptor_at(mesh, &opts, vertices)
            .map_err(|e| Error::Input(format!("geodesic circles: {e}")))?;
        Ok((0..m.nrows())
            .map(|r| (0..m.ncols()).map(|c| m[(r, c)]).collect())
            .collect())
    }
}

/// `k` farthest-point samples of `points` (Euclidean, starting from the point nearest the
/// centroid's farthest point; deterministic), in sampling order; all of them when `k` is at
/// least their number.
pub fn farthest_points(points: &[DVec3], k: usize) -> Vec<u32> {
    let n = points.len();
    if n == 0 {
        return Vec::new();
    }
    if k >= n {
        return (0..n as u32).collect();
    }
    let c = points.iter().copied().sum::<DVec3>() / n as f64;
    let far = |from: &dyn Fn(usize) -> f64| {
        (0..n).fold((0usize, f64::NEG_INFINITY), |b, i| {
            let d = from(i);
            if d > b.1 {
                (i, d)
            } else {
                b
            }
        })
    };
    let mut out = vec![far(&|i| (points[i] - c).length_squared()).0 as u32];
    let mut nearest: Vec<f64> = points
        .iter()
        .map(|p| (*p - points[out[0] as usize]).length_squared())
        .collect();
    while out.len() < k {
        let (i, _) = far(&|i| nearest[i]);
        out.push(i as u32);
        for (m, p) in nearest.iter_mut().zip(points) {
            *m = m.min((*p - points[i]).length_squared());
        }
    }
    out
}

/// The crotch by its definition, "the lowest point of the torso between the legs": the torso
/// vertex within `r` of `x0` that minimises its distance to the boundary with the left thigh
/// plus its distance to the boundary with the right thigh plus half its height along the body
/// frame's up (relative to `x0`). `None` when the torso does not touch both thighs.
///
/// Measured on held-out synthetic bodies (val31): crotch 49.9 → 32.1 mm mean (the lowest
/// torso point alone: 49.9; the legs' term alone: 41.1; weights 1 and 2 for the height: 30.8
/// and 34.2), SHREC'07 (18 bodies) 0.0401 → 0.0318 of the diameter.
pub fn between_the_legs(
    neighbours: &[Vec<u32>],
    mb: &MrfBody,
    mesh: &Mesh,
    x0: DVec3,
    r: f64,
) -> Option<u32> {
    const TORSO: i32 = 1;
    const THIGH_L: i32 = 8;
    let boundary = |thigh: i32| -> Vec<DVec3> {
        (0..mesh.vertex_count())
            .filter(|&u| {
                mb.parts14[u] == TORSO
                    && neighbours[u]
                        .iter()
                        .any(|&w| mb.parts14[w as usize] == thigh)
            })
            .map(|u| mesh.positions[u])
            .collect()
    };
    let (bl, br) = (boundary(THIGH_L), boundary(THIGH_L + 1));
    if bl.is_empty() || br.is_empty() {
        return None;
    }
    let near = |x: DVec3, s: &[DVec3]| {
        s.iter()
            .map(|p| (*p - x).length())
            .fold(f64::INFINITY, f64::min)
    };
    (0..mesh.vertex_count())
        .filter(|&u| mb.parts14[u] == TORSO && (mesh.positions[u] - x0).length() <= r)
        .map(|u| {
            let x = mesh.positions[u];
            (
                u as u32,
                near(x, &bl) + near(x, &br) + 0.5 * (x - x0).dot(mb.up),
            )
        })
        .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
        .map(|b| b.0)
}

/// The vertices on the boundary between segments `a` and `b` (`parts14`): a vertex of one
/// with an edge neighbour in the other, in index order.
pub fn boundary_vertices(neighbours: &[Vec<u32>], parts14: &[i32], (a, b): (i32, i32)) -> Vec<u32> {
    let touches =
        |u: usize, other: i32| neighbours[u].iter().any(|&w| parts14[w as usize] == other);
    (0..parts14.len().min(neighbours.len()))
        .filter(|&u| (parts14[u] == a && touches(u, b)) || (parts14[u] == b && touches(u, a)))
        .map(|u| u as u32)
        .collect()
}

/// The vertex of `set` nearest `x0` within `r` (the lowest index on ties), if any.
fn nearest_of(set: &[u32], mesh: &Mesh, x0: DVec3, r: f64) -> Option<u32> {
    set.iter()
        .map(|&u| (u, (mesh.positions[u as usize] - x0).length()))
        .filter(|x| x.1 <= r)
        .min_by(|p, q| p.1.total_cmp(&q.1).then(p.0.cmp(&q.0)))
        .map(|x| x.0)
}

/// The vertex nearest `x0`, within `r`, on the boundary between segments `a` and `b`
/// ([`boundary_vertices`]); `None` when there is none.
pub fn nearest_on_boundary(
    neighbours: &[Vec<u32>],
    parts14: &[i32],
    mesh: &Mesh,
    x0: DVec3,
    r: f64,
    ab: (i32, i32),
) -> Option<u32> {
    nearest_of(&boundary_vertices(neighbours, parts14, ab), mesh, x0, r)
}

/// How far (fraction of the diameter) along the upper arm / forearm boundary an elbow moves
/// to its most lateral point ([`Mrf::junction`]). Measured on val31 and SHREC'07 (18 bodies):
/// elbows 48.1/51.3 → 44.4/43.5 mm, SHREC'07 0.0398/0.0459 → 0.0365/0.0399 of the diameter
/// (0.06: 47.0/42.6 mm, 0.0366/0.0422).
pub const ELBOW_RING: f64 = 0.03;

/// The edge descriptor of paper 003 Eq. 3: `[‖a − b‖, a − b]` of two aligned canonical
/// positions.
pub fn edge_feature(a: DVec3, b: DVec3) -> [f64; 4] {
    let d = a - b;
    [d.length(), d.x, d.y, d.z]
}

/// Which of the eight sign choices brings each point set closest (sum of squared differences
/// over the points both have) to their mean, and that mean (paper 003 §5: every training
/// canonical form aligned to the first, here iterated three times against the running mean so
/// that the first body does not decide alone).
#[allow(clippy::type_complexity)]
pub fn align_signs(sets: &[Vec<Option<DVec3>>]) -> (Vec<usize>, Vec<Option<DVec3>>) {
    let k = sets.iter().map(|s| s.len()).max().unwrap_or(0);
    let mut signs = vec![0usize; sets.len()];
    let Some(first) = sets.iter().find(|s| s.iter().any(|p| p.is_some())) else {
        return (signs, vec![None; k]);
    };
    let mut reference: Vec<Option<DVec3>> = first.clone();
    reference.resize(k, None);
    for _ in 0..3 {
        for (b, set) in sets.iter().enumerate() {
            let cost = |s: usize| -> f64 {
                set.iter()
                    .zip(&reference)
                    .filter_map(|(p, r)| Some((flip((*p)?, s) - (*r)?).length_squared()))
                    .sum()
            };
            signs[b] = (0..8)
                .fold((0, f64::INFINITY), |best, s| {
                    let c = cost(s);
                    if c < best.1 {
                        (s, c)
                    } else {
                        best
                    }
                })
                .0;
        }
        reference = (0..k)
            .map(|i| {
                let pts: Vec<DVec3> = sets
                    .iter()
                    .zip(&signs)
                    .filter_map(|(set, &s)| set.get(i).copied().flatten().map(|p| flip(p, s)))
                    .collect();
                (!pts.is_empty()).then(|| pts.iter().copied().sum::<DVec3>() / pts.len() as f64)
            })
            .collect();
    }
    (signs, reference)
}

/// One training body: where its landmarks are on the working mesh and what the model learns
/// from them.
#[derive(Debug, Clone)]
pub struct TrainingBody {
    /// The body's subject.
    pub subject: String,
    /// Per model landmark: canonical position (normalised, unaligned).
    pub canon: Vec<Option<DVec3>>,
    /// Per model landmark: geodesic-circle descriptor.
    pub descriptor: Vec<Option<Vec<f64>>>,
    /// Per model landmark: `parts8` label under it.
    pub part8: Vec<i32>,
}

/// The nearest working vertex to `x`.
pub(crate) fn nearest_vertex(mesh: &Mesh, x: DVec3) -> u32 {
    mesh.positions
        .iter()
        .enumerate()
        .fold((0u32, f64::INFINITY), |b, (i, p)| {
            let d = (*p - x).length_squared();
            if d < b.1 {
                (i as u32, d)
            } else {
                b
            }
        })
        .0
}

/// Prepare a dataset sample and read its landmarks off the canonical form.
///
/// # Errors
/// Reading, preparation and canonical-form errors.
pub fn training_body(
    s: &Sample,
    names: &[&'static str],
    settings: &MrfSettings,
) -> Result<TrainingBody> {
    let mesh = s.load_mesh()?;
    let truth = s.load_truth()?;
    let body = PreparedBody::new(&mesh, settings.prepare_options())?;
    let mb = MrfBody::new(&body, settings)?;
    let wm = body.mesh();
    let vertex: Vec<Option<u32>> = names
        .iter()
        .map(|n| {
            truth
                .get(n)
                .map(|r| nearest_vertex(wm, DVec3::from_array(r.position)))
        })
        .collect();
    let present: Vec<u32> = vertex.iter().flatten().copied().collect();
    let mut desc = mb.descriptors(wm, settings, &present)?.into_iter();
    Ok(TrainingBody {
        subject: s.subject.clone(),
        canon: vertex
            .iter()
            .map(|v| v.map(|v| mb.canon[v as usize]))
            .collect(),
        descriptor: vertex.iter().map(|v| v.and_then(|_| desc.next())).collect(),
        part8: vertex
            .iter()
            .map(|v| v.map_or(-1, |v| crate::heatkp::part8_of(mb.parts14[v as usize])))
            .collect(),
    })
}

/// A trained `mrf` model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Mrf {
    /// Its settings.
    pub settings: MrfSettings,
    /// The network's landmarks (catalog names, catalog order).
    pub names: Vec<String>,
    /// Each landmark's parent on the tree.
    pub parent: Vec<Option<usize>>,
    /// Node potentials (Eq. 2).
    pub node: Vec<Gaussian>,
    /// Edge potentials to the parent (Eq. 3; `None` for the root).
    pub edge: Vec<Option<Gaussian>>,
    /// Mean aligned canonical position `p̄_i` of each landmark.
    pub mean_position: Vec<[f64; 3]>,
    /// The `parts8` labels each landmark's candidates may lie on.
    pub allowed_parts: Vec<[bool; 8]>,
    /// How it was trained.
    #[serde(skip)]
    pub training: TrainingSummary,
}

/// The scores of one alignment.
#[derive(Debug, Clone, PartialEq)]
pub struct AlignmentScore {
    /// The sign choice (see [`flip`]).
    pub sign: usize,
    /// Log score of the network's MAP labelling.
    pub score: f64,
}

/// The result of inference on one body.
#[derive(Debug, Clone, PartialEq)]
pub struct Inference {
    /// The eight alignments and their MAP scores, in sign order.
    pub alignments: Vec<AlignmentScore>,
    /// The chosen alignment's sign.
    pub chosen: usize,
    /// The chosen alignment's share of the eight likelihoods.
    pub alignment_confidence: f64,
    /// Per landmark: the working vertex (sides decided by the frame).
    pub vertex: Vec<u32>,
    /// Per landmark: confidence (marginal probability near the vertex times the alignment's).
    pub confidence: Vec<f64>,
    /// Pairs whose sides the frame swapped.
    pub swapped_pairs: usize,
    /// Seconds: canonical form, descriptors, inference.
    pub seconds: [f64; 3],
}

impl Mrf {
    /// Train on every sample of `ds` with ground truth (others are skipped with a log line).
    ///
    /// # Errors
    /// [`Error::Training`] for bad settings, when no body can be used, or when a landmark's
    /// Gaussian cannot be fitted.
    pub fn fit(ds: &Dataset, opts: &TrainOptions) -> Result<Mrf> {
        use rayon::prelude::*;
        let t0 = Instant::now();
        let settings = MrfSettings::from_options(opts)?;
        let names: Vec<&'static str> = opts.landmarks.clone();
        if names.is_empty() {
            return Err(Error::Training("no landmarks to learn".into()));
        }
        let bar = crate::phds::progress_bar(opts.progress, ds.len(), "mrf: canonical forms");
        let bodies: Vec<TrainingBody> = ds
            .samples
            .par_iter()
            .filter_map(|s| {
                let r = training_body(s, &names, &settings);
                bar.inc(1);
                match r {
                    Ok(b) => Some(b),
                    Err(e) => {
                        log::warn!("mrf: skipping {}: {e}", s.stem);
                        None
                    }
                }
            })
            .collect();
        bar.finish_and_clear();
        if bodies.is_empty() {
            return Err(Error::Training(format!(
                "none of the {} samples of {} could be used",
                ds.len(),
                ds.name()
            )));
        }
        let mut m = Mrf::fit_on(&bodies, &names, &settings)?;
        let mut subjects: Vec<&str> = bodies.iter().map(|b| b.subject.as_str()).collect();
        subjects.sort_unstable();
        subjects.dedup();
        m.training = TrainingSummary {
            dataset: ds.name(),
            samples: bodies.len(),
            subjects: subjects.len(),
            seed: opts.seed,
            seconds: t0.elapsed().as_secs_f64(),
        };
        Ok(m)
    }

    /// Fit the network on prepared training bodies (deterministic: no random choice).
    ///
    /// # Errors
    /// [`Error::Training`] when a landmark is on no body or a Gaussian cannot be fitted.
    pub fn fit_on(
        bodies: &[TrainingBody],
        names: &[&'static str],
        settings: &MrfSettings,
    ) -> Result<Mrf> {
        let sets: Vec<Vec<Option<DVec3>>> = bodies.iter().map(|b| b.canon.clone()).collect();
        let (signs, mean) = align_signs(&sets);
        let parent = network_tree(names);
        let mut node = Vec::with_capacity(names.len());
        let mut edge = Vec::with_capacity(names.len());
        let mut allowed_parts = Vec::with_capacity(names.len());
        for (i, name) in names.iter().enumerate() {
            let rows: Vec<Vec<f64>> = bodies
                .iter()
                .filter_map(|b| b.descriptor[i].clone())
                .collect();
            node.push(
                Gaussian::fit(&rows, settings.shrinkage)
                    .ok_or_else(|| Error::Training(format!("{name}: no training body has it")))?,
            );
            edge.push(match parent[i] {
                None => None,
                Some(p) => {
                    let rows: Vec<Vec<f64>> = bodies
                        .iter()
                        .zip(&signs)
                        .filter_map(|(b, &s)| {
                            Some(edge_feature(flip(b.canon[i]?, s), flip(b.canon[p]?, s)).to_vec())
                        })
                        .collect();
                    Some(Gaussian::fit(&rows, settings.shrinkage).ok_or_else(|| {
                        Error::Training(format!("{name}: no training body has it and {}", names[p]))
                    })?)
                }
            });
            let mut count = [0usize; 8];
            for b in bodies {
                if let Ok(k) = usize::try_from(b.part8[i]) {
                    count[k.min(7)] += 1;
                }
            }
            let total = count.iter().sum::<usize>().max(1) as f64;
            let mut allowed = [false; 8];
            for k in 0..8 {
                allowed[k] = count[k] as f64 / total >= settings.min_part_share && count[k] > 0;
            }
            allowed_parts.push(allowed);
        }
        Ok(Mrf {
            settings: settings.clone(),
            names: names.iter().map(|n| n.to_string()).collect(),
            parent,
            node,
            edge,
            mean_position: mean
                .iter()
                .map(|p| p.unwrap_or(DVec3::ZERO).to_array())
                .collect(),
            allowed_parts,
            training: TrainingSummary::default(),
        })
    }

    /// Read a model file.
    ///
    /// # Errors
    /// [`Error::Model`] for another method, a bad payload, or landmarks not in the catalog.
    pub fn from_model(model: &ModelFile) -> Result<Mrf> {
        model.expect_method(METHOD, METHOD_VERSION)?;
        let mut m: Mrf = decode_payload(&model.payload)?;
        m.training = model.header.training.clone();
        let n = m.names.len();
        if m.parent.len() != n
            || m.node.len() != n
            || m.edge.len() != n
            || m.mean_position.len() != n
            || m.allowed_parts.len() != n
            || m.names.iter().any(|x| catalog::landmark(x).is_none())
        {
            return Err(Error::Model {
                path: format!("<{METHOD} model>").into(),
                message: "the mrf payload is inconsistent (tables of different lengths or \
                          landmarks not in the catalog)"
                    .into(),
            });
        }
        Ok(m)
    }

    /// The catalog names of the network's landmarks.
    pub fn landmark_names(&self) -> Vec<&'static str> {
        self.names
            .iter()
            .filter_map(|n| catalog::landmark(n).map(|d| d.name))
            .collect()
    }

    /// Candidate vertices `F_i` of every landmark for alignment `s`: the
    /// [`MrfSettings::candidates`] sites ([`MrfBody::sites`]) nearest `p̄_i` in the landmark's
    /// [`Projection`], among those on its allowed parts (all sites when fewer than a quarter of
    /// that many are allowed).
    pub fn candidates(&self, mb: &MrfBody, s: usize) -> Vec<Vec<u32>> {
        let k = self.settings.candidates.min(mb.sites.len()).max(1);
        self.names
            .iter()
            .enumerate()
            .map(|(i, name)| {
                let proj = Projection::of(name);
                let target = DVec3::from_array(self.mean_position[i]);
                let on_part = |v: u32| {
                    let p8 = crate::heatkp::part8_of(mb.parts14[v as usize]);
                    p8 >= 0 && self.allowed_parts[i][p8 as usize]
                };
                let mut pool: Vec<u32> = if self.settings.part_gate {
                    mb.sites.iter().copied().filter(|&v| on_part(v)).collect()
                } else {
                    Vec::new()
                };
                if pool.len() * 4 < k {
                    pool = mb.sites.clone();
                }
                let mut d: Vec<(f64, u32)> = pool
                    .iter()
                    .map(|&v| (proj.distance2(flip(mb.canon[v as usize], s), target), v))
                    .collect();
                let kk = k.min(d.len());
                let order =
                    |a: &(f64, u32), b: &(f64, u32)| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1));
                if kk > 0 && kk < d.len() {
                    d.select_nth_unstable_by(kk - 1, order);
                    d.truncate(kk);
                }
                d.sort_by(order);
                d.into_iter().map(|x| x.1).collect()
            })
            .collect()
    }

    /// The network's log potentials for alignment `s` on candidates `cands`, the descriptors
    /// looked up by `desc(vertex)`.
    pub fn factors<'d>(
        &self,
        mb: &MrfBody,
        s: usize,
        cands: &[Vec<u32>],
        desc: &dyn Fn(u32) -> Option<&'d [f64]>,
    ) -> Factors {
        let unary = cands
            .iter()
            .enumerate()
            .map(|(i, c)| {
                c.iter()
                    .map(|&v| {
                        desc(v).map_or(-1e9, |d: &[f64]| {
                            self.settings.node_weight * self.node[i].log_pdf(d)
                        })
                    })
                    .collect()
            })
            .collect();
        let pairwise = (0..self.names.len())
            .map(|i| match (self.parent[i], &self.edge[i]) {
                (Some(p), Some(g)) if g.dims() == 4 => {
                    // The 4-dimensional edge Gaussian unrolled on fixed-size arrays: this loop
                    // is most of inference's time.
                    let mean: [f64; 4] = std::array::from_fn(|k| g.mean[k]);
                    let prec: [f64; 16] = std::array::from_fn(|k| g.precision[k]);
                    let xb: Vec<DVec3> = cands[p]
                        .iter()
                        .map(|&b| flip(mb.canon[b as usize], s))
                        .collect();
                    let mut t = Vec::with_capacity(cands[i].len() * cands[p].len());
                    for &a in &cands[i] {
                        let xa = flip(mb.canon[a as usize], s);
                        for b in &xb {
                            let f = edge_feature(xa, *b);
                            let d: [f64; 4] = std::array::from_fn(|k| f[k] - mean[k]);
                            let mut q = 0.0;
                            for r in 0..4 {
                                let row = &prec[4 * r..4 * r + 4];
                                q += d[r]
                                    * (row[0] * d[0]
                                        + row[1] * d[1]
                                        + row[2] * d[2]
                                        + row[3] * d[3]);
                            }
                            t.push(g.log_norm - 0.5 * q);
                        }
                    }
                    t
                }
                _ => Vec::new(),
            })
            .collect();
        Factors {
            parent: self.parent.clone(),
            unary,
            pairwise,
        }
    }

    /// The MAP sites moved to the best working vertex near each (within three quarters of the
    /// sites' mean spacing), parents first: node potential plus the edges to the parent's
    /// moved vertex and to the children's sites. Undoes the sites' quantisation.
    ///
    /// # Errors
    /// [`Error::Input`] when the descriptors fail.
    pub fn polish(&self, mesh: &Mesh, mb: &MrfBody, s: usize, map: &[u32]) -> Result<Vec<u32>> {
        let spacing = (mesh.area() / mb.sites.len().max(1) as f64).sqrt();
        let r = 0.75 * spacing;
        let near: Vec<Vec<u32>> = map
            .iter()
            .map(|&v| {
                let x = mesh.positions[v as usize];
                (0..mesh.vertex_count() as u32)
                    .filter(|&u| (mesh.positions[u as usize] - x).length() <= r)
                    .collect()
            })
            .collect();
        let mut all: Vec<u32> = near.iter().flatten().copied().collect();
        all.sort_unstable();
        all.dedup();
        let rows = mb.descriptors(mesh, &self.settings, &all)?;
        let order = network::topological_order(&self.parent)
            .ok_or_else(|| Error::Other("the mrf network is not a tree".into()))?;
        let mut children = vec![Vec::new(); self.names.len()];
        for (i, p) in self.parent.iter().enumerate() {
            if let Some(p) = p {
                children[*p].push(i);
            }
        }
        let at = |v: u32| flip(mb.canon[v as usize], s);
        let mut out = map.to_vec();
        for &i in &order {
            let score = |u: u32| -> f64 {
                let Ok(k) = all.binary_search(&u) else {
                    return f64::NEG_INFINITY;
                };
                let mut sc = self.settings.node_weight * self.node[i].log_pdf(&rows[k]);
                if let (Some(p), Some(g)) = (self.parent[i], &self.edge[i]) {
                    sc += g.log_pdf(&edge_feature(at(u), at(out[p])));
                }
                for &c in &children[i] {
                    if let Some(g) = &self.edge[c] {
                        sc += g.log_pdf(&edge_feature(at(map[c]), at(u)));
                    }
                }
                sc
            };
            let mut best = (map[i], score(map[i]));
            for &u in &near[i] {
                let sc = score(u);
                if sc > best.1 {
                    best = (u, sc);
                }
            }
            out[i] = best.0;
        }
        Ok(out)
    }

    /// Inference on a body: candidates and MAP labelling for each of the eight alignments,
    /// the best alignment kept, marginals on it, sides from the body frame.
    ///
    /// # Errors
    /// [`Error::Input`] when the descriptors fail; [`Error::Other`] for a network that does
    /// not fit the body (a bug).
    pub fn infer(&self, body: &PreparedBody<'_>, mb: &MrfBody) -> Result<Inference> {
        let t = Instant::now();
        let mesh = body.mesh();
        let cands: Vec<Vec<Vec<u32>>> = (0..8).map(|s| self.candidates(mb, s)).collect();
        let mut all: Vec<u32> = cands.iter().flatten().flatten().copied().collect();
        all.sort_unstable();
        all.dedup();
        let rows = mb.descriptors(mesh, &self.settings, &all)?;
        let desc = |v: u32| all.binary_search(&v).ok().map(|i| rows[i].as_slice());
        let desc_s = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let mut alignments = Vec::with_capacity(8);
        // The best alignment's sign, labels, score and factors (kept for its marginals).
        let mut best: Option<(usize, Vec<usize>, f64, Factors)> = None;
        for (s, c) in cands.iter().enumerate() {
            let f = self.factors(mb, s, c, &desc);
            let (labels, score) = network::max_product(&f).map_err(Error::Other)?;
            alignments.push(AlignmentScore { sign: s, score });
            if best.as_ref().is_none_or(|b| score > b.2) {
                best = Some((s, labels, score, f));
            }
        }
        let (chosen, labels, top, f) = best.ok_or_else(|| Error::Other("no alignment".into()))?;
        let z: f64 = alignments.iter().map(|a| (a.score - top).exp()).sum();
        let alignment_confidence = 1.0 / z.max(1.0);
        let c = &cands[chosen];
        let (marginals, _) = network::sum_product(&f).map_err(Error::Other)?;
        let mut vertex: Vec<u32> = labels.iter().enumerate().map(|(i, &a)| c[i][a]).collect();
        if self.settings.polish {
            vertex = self.polish(mesh, mb, chosen, &vertex)?;
        }
        let radius = self.settings.confidence_radius * mb.diameter;
        let mut confidence: Vec<f64> = (0..self.names.len())
            .map(|i| {
                let x = mesh.positions[vertex[i] as usize];
                let near: f64 = c[i]
                    .iter()
                    .zip(&marginals[i])
                    .filter(|(&v, _)| (mesh.positions[v as usize] - x).length() <= radius)
                    .map(|(_, p)| p)
                    .sum();
                (near * alignment_confidence).clamp(0.0, 1.0)
            })
            .collect();
        // Sides: an intrinsic network cannot tell a body from its mirror image; the sided
        // segments (else the frame's left axis) can.
        let side = |v: u32| mb.is_left(v as usize);
        let mut swapped_pairs = 0;
        for i in 0..self.names.len() {
            let Some(def) = catalog::landmark(&self.names[i]) else {
                continue;
            };
            if def.side != catalog::Side::Left {
                continue;
            }
            let Some(j) = def
                .mirror()
                .and_then(|m| self.names.iter().position(|n| n == m))
            else {
                if !side(vertex[i]) {
                    confidence[i] *= 0.5;
                }
                continue;
            };
            let (li, rj) = (side(vertex[i]), side(vertex[j]));
            if !li && rj {
                vertex.swap(i, j);
                confidence.swap(i, j);
                swapped_pairs += 1;
            } else if li == rj {
                // Both on one side: the one on the wrong side moves to its most probable
                // candidate on the other side, with half the confidence.
                let (wrong, want) = if li { (j, false) } else { (i, true) };
                let best = c[wrong]
                    .iter()
                    .zip(&marginals[wrong])
                    .filter(|(&v, _)| side(v) == want)
                    .max_by(|a, b| a.1.total_cmp(b.1).then(b.0.cmp(a.0)));
                if let Some((&v, _)) = best {
                    vertex[wrong] = v;
                }
                confidence[wrong] *= 0.5;
            }
        }
        Ok(Inference {
            alignments,
            chosen,
            alignment_confidence,
            vertex,
            confidence,
            swapped_pairs,
            seconds: [mb.canonical_s, desc_s, t.elapsed().as_secs_f64()],
        })
    }

    /// Where landmark `i`, placed at working vertex `v`, goes by its catalog definition when
    /// it is extremal ([`EXTREMAL`]: head top, fingertips, toes, heels; the crotch by
    /// [`between_the_legs`]): the vertex within its radius, on the part its definition names
    /// and on its side, that is furthest out by the definition's height function; `v`
    /// otherwise.
    pub fn extremal(
        &self,
        ctx: &crate::phds::rules::Context<'_>,
        neighbours: &[Vec<u32>],
        mb: &MrfBody,
        i: usize,
        v: u32,
        mesh: &Mesh,
    ) -> u32 {
        let name = self.names[i].as_str();
        let Some(&(_, own, radius)) = EXTREMAL.iter().find(|e| e.0 == name) else {
            return v;
        };
        if self.settings.extremal_radius <= 0.0 {
            return v;
        }
        let want = catalog::landmark(name).map(|d| d.side);
        let x0 = mesh.positions[v as usize];
        let r = radius.unwrap_or(self.settings.extremal_radius) * mb.diameter;
        let ok = |u: usize| {
            let p14 = mb.parts14[u];
            let part = own.contains(&crate::heatkp::part8_of(p14));
            let side = mb.is_left(u);
            let sided = match want {
                Some(catalog::Side::Left) => side,
                Some(catalog::Side::Right) => !side,
                _ => true,
            };
            part && sided && (mesh.positions[u] - x0).length() <= r
        };
        if name == "crotch" {
            if let Some(u) = between_the_legs(neighbours, mb, mesh, x0, r) {
                return u;
            }
        }
        let mut best = (v, ctx.height(name, x0).unwrap_or(f64::NEG_INFINITY));
        for u in (0..mesh.vertex_count()).filter(|&u| ok(u)) {
            if let Some(h) = ctx.height(name, mesh.positions[u]) {
                if h > best.1 {
                    best = (u as u32, h);
                }
            }
        }
        best.0
    }

    /// Where landmark `i`, placed at working vertex `v`, goes when its definition puts it on
    /// the boundary between two segments ([`JUNCTIONS`]: the elbow between upper arm and
    /// forearm, …): the nearest vertex of that boundary on its side, when within
    /// [`MrfSettings::junction_radius`]; `v` otherwise. The network keeps the position around
    /// the limb, the boundary fixes the position along it.
    pub fn junction(
        &self,
        ctx: &crate::phds::rules::Context<'_>,
        neighbours: &[Vec<u32>],
        mb: &MrfBody,
        i: usize,
        v: u32,
        mesh: &Mesh,
    ) -> u32 {
        let name = self.names[i].as_str();
        if self.settings.junction_radius <= 0.0 {
            return v;
        }
        let base = crate::heatkp::base_name(name);
        let Some(&(_, a, b)) = JUNCTIONS.iter().find(|j| j.0 == base) else {
            return v;
        };
        let right = i32::from(matches!(
            catalog::landmark(name).map(|d| d.side),
            Some(catalog::Side::Right)
        ));
        let ring = boundary_vertices(neighbours, &mb.parts14, (a + right, b + right));
        let x0 = mesh.positions[v as usize];
        let Some(u) = nearest_of(&ring, mesh, x0, self.settings.junction_radius * mb.diameter)
        else {
            return v;
        };
        if base != "elbow" {
            return u;
        }
        // The elbow is the outside of the ring: the most lateral point across the upper arm's
        // axis (the `phds` rule), searched along the ring near the snapped vertex.
        let xu = mesh.positions[u as usize];
        let reach = ELBOW_RING * mb.diameter;
        ring.iter()
            .filter(|&&w| (mesh.positions[w as usize] - xu).length() <= reach)
            .filter_map(|&w| ctx.height(name, mesh.positions[w as usize]).map(|h| (w, h)))
            .max_by(|p, q| p.1.total_cmp(&q.1).then(q.0.cmp(&p.0)))
            .map_or(u, |x| x.0)
    }

    /// Prediction on a prepared body whose options serve this model.
    fn predict_on(&self, body: &PreparedBody<'_>) -> Result<Prediction> {
        let mut timings = body.timings();
        let mb = MrfBody::new(body, &self.settings)?;
        let inf = self.infer(body, &mb)?;
        for (stage, s) in ["canonical form", "descriptors", "belief propagation"]
            .iter()
            .zip(inf.seconds)
        {
            timings.push(StageTime {
                stage: (*stage).into(),
                seconds: s,
            });
        }
        let t = Instant::now();
        let ctx = crate::heatkp::rules_context(body);
        let selection = crate::phds::rules::Selection::from_env();
        let mesh = body.mesh();
        let back = body.back_map();
        let mut landmarks = Vec::new();
        for (i, name) in self.landmark_names().into_iter().enumerate() {
            let v = self.extremal(&ctx, body.neighbours(), &mb, i, inf.vertex[i], mesh);
            let v = self.junction(&ctx, body.neighbours(), &mb, i, v, mesh);
            let mut x = mesh.positions[v as usize];
            if self.settings.refine && selection.includes(name) {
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
                confidence: inf.confidence[i],
                off_surface: (position - x).length(),
            });
        }
        timings.push(StageTime {
            stage: "refine".into(),
            seconds: t.elapsed().as_secs_f64(),
        });
        let mut warnings = Vec::new();
        if inf.alignment_confidence < 0.5 {
            warnings.push(format!(
                "the canonical form's alignment is uncertain (the best of eight has {:.0}% of \
                 the likelihood)",
                100.0 * inf.alignment_confidence
            ));
        }
        let pred = Prediction {
            landmarks,
            warnings,
            timings,
        };
        crate::phds::fold_segmentation(Ok(pred), &body.segmentation, body.segment_s)
    }
}

impl Landmarker for Mrf {
    fn method(&self) -> &'static str {
        METHOD
    }

    fn landmarks(&self) -> Vec<&'static str> {
        self.landmark_names()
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
    fn the_paper_network_and_the_full_tree() {
        let seed8 = catalog::landmark_set("seed8").unwrap();
        let p = network_tree(&seed8);
        let name = |i: Option<usize>| i.map(|i| seed8[i]);
        for (i, n) in seed8.iter().enumerate() {
            let want = match *n {
                "crotch" => None,
                "fingertip_l" => Some("elbow_l"),
                "fingertip_r" => Some("elbow_r"),
                _ => Some("crotch"),
            };
            assert_eq!(name(p[i]), want, "{n}");
        }
        let all: Vec<&str> = catalog::LANDMARKS.iter().map(|d| d.name).collect();
        let p = network_tree(&all);
        assert!(network::topological_order(&p).is_some());
        assert_eq!(p.iter().filter(|x| x.is_none()).count(), 1);
        // Sided landmarks hang on their own side or on the mid-line.
        for (i, n) in all.iter().enumerate() {
            if let Some(j) = p[i] {
                let (a, b) = (
                    catalog::landmark(n).unwrap().side,
                    catalog::landmark(all[j]).unwrap().side,
                );
                assert!(b == catalog::Side::Mid || a == b, "{n} → {}", all[j]);
            }
        }
        assert_eq!(chain_parent("ear_r"), Some("eye_r"));
        assert_eq!(chain_parent("nipple_l"), Some("neck_front"));
        // A set without the crotch is still one tree.
        let p = network_tree(&["elbow_l", "heel_r", "fingertip_l"]);
        assert_eq!(p, vec![None, Some(0), Some(0)]);
    }

    #[test]
    fn sign_alignment_undoes_flips() {
        let base = vec![
            Some(DVec3::new(0.4, 0.0, 0.0)),
            Some(DVec3::new(-0.4, 0.1, 0.0)),
            Some(DVec3::new(0.0, 0.0, 0.3)),
            None,
        ];
        let sets: Vec<Vec<Option<DVec3>>> = [0usize, 5, 3, 7]
            .iter()
            .map(|&s| base.iter().map(|p| p.map(|p| flip(p, s))).collect())
            .collect();
        let (signs, mean) = align_signs(&sets);
        for (set, &s) in sets.iter().zip(&signs) {
            for (p, b) in set.iter().zip(&base) {
                if let (Some(p), Some(b)) = (p, b) {
                    // Aligned to the first body's frame.
                    assert!((flip(*p, s) - *b).length() < 1e-12);
                }
            }
        }
        assert!(mean[3].is_none());
        assert!((mean[0].unwrap() - base[0].unwrap()).length() < 1e-12);
        assert_eq!(
            flip(flip(DVec3::new(1.0, 2.0, 3.0), 6), 6),
            DVec3::new(1.0, 2.0, 3.0)
        );
    }

    /// A flat 9 × 9 grid (x right, y up) labelled like the bottom of a torso: torso above
    /// `y = 0.5`, the left thigh below it on the left, the right thigh on the right.
    fn hips() -> (Mesh, Vec<i32>, Vec<Vec<u32>>) {
        let m = bodymark_mesh::shapes::grid(9, 9, 1.0, 1.0);
        let parts: Vec<i32> = m
            .positions
            .iter()
            .map(|p| {
                if p.y > 0.5 {
                    1
                } else if p.x < 0.45 {
                    8
                } else if p.x > 0.55 {
                    9
                } else {
                    -1
                }
            })
            .collect();
        let nb = bodymark_mesh::topology::vertex_neighbours(&m.faces, m.vertex_count());
        (m, parts, nb)
    }

    #[test]
    fn the_crotch_is_between_the_legs_and_a_junction_on_its_boundary() {
        let (m, parts, nb) = hips();
        let mb = MrfBody {
            canon: m.positions.clone(),
            parts14: parts.clone(),
            lateral: m.positions.iter().map(|p| p.x - 0.5).collect(),
            up: DVec3::Y,
            diameter: 2.0,
            sites: Vec::new(),
            canonical_s: 0.0,
        };
        // Started at the torso's top-left corner, within reach of everything.
        let start = DVec3::new(0.0, 1.0, 0.0);
        let u = between_the_legs(&nb, &mb, &m, start, 2.0).unwrap();
        let x = m.positions[u as usize];
        // The lowest torso row, in the middle between the two thighs.
        assert!(
            (x.y - 0.625).abs() < 1e-9 && (x.x - 0.5).abs() < 0.13,
            "{x:?}"
        );
        // With a tiny radius only `start` itself is in reach.
        let v = between_the_legs(&nb, &mb, &m, start, 1e-6).unwrap();
        assert_eq!(m.positions[v as usize], start);
        // Without a right thigh there is no crotch.
        let mut one = mb.clone();
        one.parts14 = parts.iter().map(|&p| if p == 9 { -1 } else { p }).collect();
        assert!(between_the_legs(&nb, &one, &m, start, 2.0).is_none());
        // The torso/left-thigh boundary nearest a point on the thigh.
        let b =
            nearest_on_boundary(&nb, &parts, &m, DVec3::new(0.1, 0.0, 0.0), 2.0, (1, 8)).unwrap();
        let xb = m.positions[b as usize];
        assert!(
            (xb.y - 0.5).abs() < 0.13 && xb.x < 0.45 && xb.x < 0.2,
            "{xb:?}"
        );
        assert!(
            nearest_on_boundary(&nb, &parts, &m, DVec3::new(0.1, 0.0, 0.0), 0.1, (1, 8)).is_none()
        );
        assert!(nearest_on_boundary(&nb, &parts, &m, DVec3::ZERO, 2.0, (8, 9)).is_none());
    }

    #[test]
    fn farthest_points_spread_and_are_deterministic() {
        let m = bodymark_mesh::shapes::grid(11, 11, 1.0, 1.0);
        let s = farthest_points(&m.positions, 4);
        assert_eq!(s, farthest_points(&m.positions, 4));
        // The four corners of the square.
        for v in &s {
            let p = m.positions[*v as usize];
            assert!(
                (p.x == 0.0 || p.x == 1.0) && (p.y == 0.0 || p.y == 1.0),
                "{p:?}"
            );
        }
        assert_eq!(farthest_points(&m.positions, 500).len(), m.vertex_count());
        assert!(farthest_points(&[], 3).is_empty());
    }

    #[test]
    fn settings_parse_and_reject() {
        let mut o = TrainOptions::default();
        o.settings
            .insert("candidates".into(), serde_json::json!(12));
        o.settings
            .insert("part_gate".into(), serde_json::json!("off"));
        let s = MrfSettings::from_options(&o).unwrap();
        assert_eq!(s.candidates, 12);
        assert!(!s.part_gate);
        assert_eq!(s.radius_fractions().len(), 20);
        assert!((s.radius_fractions()[19] - 0.15).abs() < 1e-12);
        o.settings.insert("bogus".into(), serde_json::json!(1));
        let e = MrfSettings::from_options(&o).unwrap_err().to_string();
        assert!(
            e.contains("bogus") && e.contains("canonical_samples"),
            "{e}"
        );
        assert_eq!(Projection::of("heel_l"), Projection::Xy);
        assert_eq!(Projection::of("crotch"), Projection::Full);
        assert_eq!(Projection::of("elbow_r"), Projection::Xz);
        let (a, b) = (DVec3::new(1.0, 2.0, 3.0), DVec3::ZERO);
        assert_eq!(Projection::Xz.distance2(a, b), 10.0);
        assert_eq!(Projection::Xy.distance2(a, b), 5.0);
    }
}
