//! Refinement of each landmark by its own definition (issue 14, item 3) and the joint
//! left/right decision of symmetric pairs (item 4), both in the segmenter's body frame.
//!
//! After the learned placement, a landmark with a rule moves to the point its catalog
//! definition names ("highest point of the head", "most anterior point of the foot", …):
//! the input-mesh vertices within a radius of a few cm (scaled by the body's geodesic
//! diameter) that lie on the landmark's own segments are scored by the rule's height
//! function, and the landmark becomes their soft arg-max (the centroid weighted by a smooth
//! radial taper times `exp((h − h_max)/T)`), projected back onto the input surface. The
//! soft arg-max is continuous in the positions, so invisible noise cannot make it jump
//! between two near-equal vertices (the stability invariant of `ARCHITECTURE.md`).
//!
//! Which rules run by default is the set that helped on held-out synthetic bodies and on
//! SHREC'07 (`reports/real/refinement.md`); it is recorded in the catalog
//! ([`bodymark_data::catalog::LandmarkDef::refinement`]). `BODYMARK_PHDS_REFINE=off|all|a,b,…`
//! overrides it for experiments.

use bodymark_data::catalog::{self, Side};
use bodymark_mesh::{DVec3, Mesh};

/// `parts14` indices (`catalog::PARTS14`).
const HEAD: i32 = 0;
const TORSO: i32 = 1;
const UPPER_ARM: i32 = 2;
const FOREARM: i32 = 4;
const HAND: i32 = 6;
const THIGH: i32 = 8;
const SHANK: i32 = 10;
const FOOT: i32 = 12;

/// The body frame the rules measure in (the segmenter's `BodyFrame`, or the frame of the
/// segments when only labels are known).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Axes {
    /// Unit vector towards the head.
    pub up: DVec3,
    /// Unit vector towards the subject's front.
    pub front: DVec3,
    /// Unit vector towards the subject's left (`up × front`).
    pub left: DVec3,
}

/// What a rule maximises, near the learned prediction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rule {
    /// Height along body up, on the head.
    HeadTop,
    /// Forward position, on the head.
    NoseTip,
    /// Depth (minus up), on the torso.
    Crotch,
    /// Distance from the wrist (the forearm–hand junction), on the hand.
    Fingertip,
    /// Backward position, on the foot.
    Heel,
    /// Forward position, on the foot.
    Toe,
    /// Lateral position, on the torso and the upper arm.
    Acromion,
    /// Lateral position, on the head.
    Ear,
    /// Lateral position across the upper arm's axis, on the upper arm and forearm.
    Elbow,
    /// Forward position across the leg's axis (hip to ankle), on the thigh and shank.
    Knee,
    /// Lateral position across the shank's axis, on the shank and foot.
    Ankle,
}

/// Every rule, by landmark name without its side suffix: the rule, its search radius as a
/// fraction of the body's geodesic diameter, and what it does in words.
///
/// Radii measured on the held-out synthetic bodies and SHREC'07
/// (`reports/real/refinement.md`): 0.01 (about 1.8 cm) for the nose and the toes, whose
/// extremal points are sharp and near the learned prediction; 0.02 elsewhere.
pub const RULES: [(&str, Rule, f64, &str); 11] = [
    (
        "head_top",
        Rule::HeadTop,
        0.02,
        "highest point (body up) of the head",
    ),
    (
        "nose_tip",
        Rule::NoseTip,
        0.01,
        "most anterior point of the head",
    ),
    ("crotch", Rule::Crotch, 0.02, "lowest point of the torso"),
    (
        "fingertip",
        Rule::Fingertip,
        0.01,
        "point of the hand furthest from the wrist",
    ),
    ("heel", Rule::Heel, 0.02, "most posterior point of the foot"),
    ("toe", Rule::Toe, 0.01, "most anterior point of the foot"),
    (
        "acromion",
        Rule::Acromion,
        0.02,
        "most lateral point of the shoulder (torso and upper arm)",
    ),
    ("ear", Rule::Ear, 0.02, "most lateral point of the head"),
    (
        "elbow",
        Rule::Elbow,
        0.02,
        "most lateral point of the elbow, across the upper arm's axis",
    ),
    (
        "knee",
        Rule::Knee,
        0.02,
        "most anterior point of the knee, across the leg's axis",
    ),
    (
        "ankle",
        Rule::Ankle,
        0.02,
        "most lateral point of the ankle, across the shank's axis",
    ),
];

/// The search radius of `name`'s rule as a fraction of the body's geodesic diameter.
fn radius_of(name: &str) -> f64 {
    let base = name
        .strip_suffix("_l")
        .or_else(|| name.strip_suffix("_r"))
        .unwrap_or(name);
    RULES
        .iter()
        .find(|r| r.0 == base)
        .map(|r| r.2)
        .unwrap_or(RADIUS_OF_DIAMETER)
}

/// The `parts14` labels a landmark's own definition allows it on, where the parts learned from
/// training are not enough: the crotch is "the lowest point of the torso between the legs"
/// (catalog), so never on a foot, which squatting and sitting training bodies bring within
/// reach of its label field (a crotch was placed on an ankle, 0.45–0.54 of the diameter away,
/// on a squatting and a sitting body). `None`: the learned parts alone.
pub fn definition_parts(name: &str) -> Option<&'static [i32]> {
    match name {
        "crotch" => Some(&[TORSO, THIGH, THIGH + 1]),
        _ => None,
    }
}

/// The rule of a catalog landmark (`knee_l` → [`Rule::Knee`]), if it has one.
pub fn rule_of(name: &str) -> Option<Rule> {
    let base = name
        .strip_suffix("_l")
        .or_else(|| name.strip_suffix("_r"))
        .unwrap_or(name);
    RULES.iter().find(|r| r.0 == base).map(|r| r.1)
}

/// Which landmarks are refined.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Selection {
    /// None.
    Off,
    /// Every landmark with a rule.
    All,
    /// Those the catalog gives a refinement (the measured-helpful set, the default).
    Catalog,
    /// The named landmarks (full names or names without `_l`/`_r`).
    Named(Vec<String>),
}

impl Selection {
    /// The default, or `BODYMARK_PHDS_REFINE` (`off`, `all`, `default`, or a comma list).
    pub fn from_env() -> Selection {
        match std::env::var("BODYMARK_PHDS_REFINE") {
            Ok(v) => Selection::parse(&v),
            Err(_) => Selection::Catalog,
        }
    }

    /// Parse a knob value (anything unrecognised is a comma list of names).
    pub fn parse(v: &str) -> Selection {
        match v.trim() {
            "off" | "none" | "" => Selection::Off,
            "all" => Selection::All,
            "default" => Selection::Catalog,
            list => Selection::Named(list.split(',').map(|s| s.trim().to_string()).collect()),
        }
    }

    /// Whether `name` is refined.
    pub fn includes(&self, name: &str) -> bool {
        if rule_of(name).is_none() {
            return false;
        }
        match self {
            Selection::Off => false,
            Selection::All => true,
            Selection::Catalog => catalog::landmark(name).is_some_and(|d| d.refinement.is_some()),
            Selection::Named(list) => {
                let base = name
                    .strip_suffix("_l")
                    .or_else(|| name.strip_suffix("_r"))
                    .unwrap_or(name);
                list.iter().any(|n| n == name || n == base)
            }
        }
    }
}

/// Everything the rules read: the input surface, the labelled working mesh and the frame.
pub struct Context<'a> {
    input: &'a Mesh,
    working: &'a Mesh,
    parts: &'a [i32],
    axes: Axes,
    /// Geodesic diameter of the body (input units).
    diameter: f64,
    /// `BODYMARK_PHDS_REFINE_RADIUS`, when set.
    radius_override: Option<f64>,
    /// Soft arg-max temperature as a fraction of the radius.
    temperature_share: f64,
    /// Mean edge length of the working mesh.
    edge: f64,
    centroids: [Option<DVec3>; 14],
    neighbours: &'a [Vec<u32>],
    /// The centre of the head's mid-sagittal plane, when the face is known.
    head_centre: Option<DVec3>,
    /// A point of the body's mid-sagittal plane, when mid-line torso landmarks are known.
    torso_centre: Option<DVec3>,
    /// Per input vertex, its connected component (faces sharing a corner), and the id of the
    /// component of largest area; computed when first needed ([`Context::beyond_cut`]).
    components: std::sync::OnceLock<(Vec<u32>, u32)>,
}

/// The usual search radius as a fraction of the geodesic diameter of the body (about 3.6 cm
/// on a 1.8 m body); each rule has its own in [`RULES`], and `BODYMARK_PHDS_REFINE_RADIUS`
/// overrides them all (for experiments).
pub const RADIUS_OF_DIAMETER: f64 = 0.02;
/// Soft arg-max temperature as a fraction of the radius; `BODYMARK_PHDS_REFINE_TEMP`
/// overrides it.
pub const TEMPERATURE_OF_RADIUS: f64 = 1.0 / 6.0;

fn env_f64(key: &str, default: f64) -> f64 {
    std::env::var(key)
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
        .filter(|v| v.is_finite() && *v > 0.0)
        .unwrap_or(default)
}

impl<'a> Context<'a> {
    /// A context for `input`, its working mesh `working` with `parts14` labels `parts` and
    /// one-rings `neighbours`, the body frame `axes` and the body's geodesic `diameter`.
    pub fn new(
        input: &'a Mesh,
        working: &'a Mesh,
        parts: &'a [i32],
        neighbours: &'a [Vec<u32>],
        axes: Axes,
        diameter: f64,
    ) -> Context<'a> {
        let radius_override = std::env::var("BODYMARK_PHDS_REFINE_RADIUS")
            .ok()
            .and_then(|v| v.parse::<f64>().ok())
            .filter(|v| v.is_finite() && *v > 0.0);
        let temperature_share = env_f64("BODYMARK_PHDS_REFINE_TEMP", TEMPERATURE_OF_RADIUS);
        let areas = bodymark_spectral::mass::lumped_mass(working);
        let moments = super::part_frame::PartMoments::new(working, parts, &areas);
        let centroids = std::array::from_fn(|i| moments.centroid(i));
        Context {
            input,
            working,
            parts,
            axes,
            diameter,
            radius_override,
            temperature_share,
            edge: working.mean_edge_length(),
            centroids,
            neighbours,
            head_centre: None,
            torso_centre: None,
            components: std::sync::OnceLock::new(),
        }
    }

    /// Put the body's mid-sagittal plane through `c` (e.g. the mean of the predicted
    /// mid-line torso landmarks) instead of the torso's centroid, which an asymmetric
    /// segmentation of the shoulders or hips shifts sideways.
    pub fn set_torso_centre(&mut self, c: Option<DVec3>) {
        self.torso_centre = c;
    }

    /// Turn the head's mid-sagittal plane to contain `c` (e.g. the mean of the predicted
    /// face landmarks), so that it follows a head turned against the torso: the plane then
    /// holds the head's centroid, body up and the direction to `c`.
    pub fn set_head_centre(&mut self, c: Option<DVec3>) {
        self.head_centre = c;
    }

    /// The mid-sagittal plane (a point and its unit normal towards the subject's left) that
    /// decides the side of a point on segment `label`: the head's own plane for the head,
    /// the body's plane through the torso's centroid otherwise.
    fn plane(&self, label: i32) -> Option<(DVec3, DVec3)> {
        let left = self.axes.left;
        if label == HEAD {
            let c = self.centroid(HEAD)?;
            let normal = self
                .head_centre
                .and_then(|f| {
                    let front = f - c;
                    let front = front - self.axes.up * front.dot(self.axes.up);
                    self.axes.up.cross(front).try_normalize()
                })
                .filter(|n| n.dot(left) > 0.5)
                .unwrap_or(left);
            Some((c, normal))
        } else {
            Some((self.torso_centre.or_else(|| self.centroid(TORSO))?, left))
        }
    }

    /// The search radius of `name`'s rule, in input units.
    pub fn radius(&self, name: &str) -> f64 {
        self.radius_override.unwrap_or_else(|| radius_of(name)) * self.diameter
    }

    /// The centroid of the working vertices of segment `a` that touch segment `b` (the
    /// centre of the boundary between them), `None` when they do not touch.
    fn junction(&self, a: i32, b: i32) -> Option<DVec3> {
        let mut acc = DVec3::ZERO;
        let mut n = 0usize;
        for (v, nb) in self.neighbours.iter().enumerate() {
            if self.parts.get(v) == Some(&a) && nb.iter().any(|&u| self.parts[u as usize] == b) {
                acc += self.working.positions[v];
                n += 1;
            }
        }
        (n > 0).then(|| acc / n as f64)
    }

    /// The centroid of segment `i`.
    pub fn centroid(&self, i: i32) -> Option<DVec3> {
        usize::try_from(i)
            .ok()
            .and_then(|i| self.centroids.get(i).copied().flatten())
    }

    /// `d` made orthogonal to the unit `axis` (when both exist and the result is not
    /// degenerate), else `d`.
    fn across(d: DVec3, axis: Option<DVec3>) -> DVec3 {
        axis.and_then(|a| (d - a * d.dot(a)).try_normalize())
            .unwrap_or(d)
    }

    /// The height function and the allowed segments of `rule` for a landmark on `side`.
    fn objective(&self, rule: Rule, side: Side) -> Option<(Height, Vec<i32>)> {
        let ax = self.axes;
        let (s, o) = match side {
            Side::Right => (-1.0, 1),
            _ => (1.0, 0),
        };
        let lateral = ax.left * s;
        let axis = |a: Option<DVec3>, b: Option<DVec3>| match (a, b) {
            (Some(a), Some(b)) => (b - a).try_normalize(),
            _ => None,
        };
        Some(match rule {
            Rule::HeadTop => {
                // Body up, or (`BODYMARK_PHDS_REFINE_HEAD=axis`) the head's own axis from
                // the neck.
                let own = matches!(
                    std::env::var("BODYMARK_PHDS_REFINE_HEAD").as_deref(),
                    Ok("axis")
                );
                let d = if own {
                    axis(self.junction(HEAD, TORSO), self.centroid(HEAD)).unwrap_or(ax.up)
                } else {
                    ax.up
                };
                (Height::Along(d), vec![HEAD])
            }
            Rule::NoseTip => (Height::Along(ax.front), vec![HEAD]),
            Rule::Crotch => (Height::Along(-ax.up), vec![TORSO]),
            Rule::Fingertip => {
                let wrist = self
                    .junction(HAND + o, FOREARM + o)
                    .or_else(|| self.centroid(FOREARM + o))?;
                (Height::From(wrist), vec![HAND + o])
            }
            Rule::Heel => (Height::Along(-ax.front), vec![FOOT + o]),
            Rule::Toe => (Height::Along(ax.front), vec![FOOT + o]),
            Rule::Acromion => (Height::Along(lateral), vec![TORSO, UPPER_ARM + o]),
            Rule::Ear => (Height::Along(lateral), vec![HEAD]),
            Rule::Elbow => {
                let a = axis(
                    self.junction(UPPER_ARM + o, TORSO),
                    self.junction(UPPER_ARM + o, FOREARM + o),
                );
                (
                    Height::Along(Self::across(lateral, a)),
                    vec![UPPER_ARM + o, FOREARM + o],
                )
            }
            Rule::Knee => {
                let a = axis(
                    self.junction(THIGH + o, TORSO),
                    self.junction(SHANK + o, FOOT + o),
                );
                (
                    Height::Along(Self::across(ax.front, a)),
                    vec![THIGH + o, SHANK + o],
                )
            }
            Rule::Ankle => {
                let a = axis(
                    self.junction(SHANK + o, THIGH + o),
                    self.junction(SHANK + o, FOOT + o),
                );
                (
                    Height::Along(Self::across(lateral, a)),
                    vec![SHANK + o, FOOT + o],
                )
            }
        })
    }

    /// The value at `x` of the height function of landmark `name`'s rule (what its
    /// definition maximises: height along body up for the head top, distance from the wrist
    /// for a fingertip, …), `None` when it has no rule or the rule's reference is missing.
    pub fn height(&self, name: &str, x: DVec3) -> Option<f64> {
        let rule = rule_of(name)?;
        let side = catalog::landmark(name)?.side;
        let (h, _) = self.objective(rule, side)?;
        Some(h.at(x))
    }

    /// The refined position of landmark `name` predicted at `x0` (a point to project onto
    /// the input surface), `None` when it has no rule or no input vertex of its segments lies
    /// within the radius.
    pub fn refine(&self, name: &str, x0: DVec3) -> Option<DVec3> {
        let rule = rule_of(name)?;
        let side = catalog::landmark(name)?.side;
        let (height, allowed) = self.objective(rule, side)?;
        let radius = self.radius(name);
        // Labels come from the working vertices within the radius plus two edges.
        let reach = radius + 2.0 * self.edge;
        let local: Vec<u32> = (0..self.working.vertex_count() as u32)
            .filter(|&v| (self.working.positions[v as usize] - x0).length() < reach)
            .collect();
        if local.is_empty() {
            return None;
        }
        let label_of = |p: DVec3| self.nearest_label(&local, p);
        let r2 = radius * radius;
        let mut cands: Vec<(DVec3, f64, f64)> = Vec::new();
        for &p in &self.input.positions {
            let d2 = (p - x0).length_squared();
            if !(d2 < r2) {
                continue;
            }
            if !allowed.contains(&label_of(p)) {
                continue;
            }
            let t = 1.0 - d2 / r2;
            cands.push((p, height.at(p), t * t));
        }
        let refined = soft_argmax(&cands, self.temperature_share * radius)?;
        if rule == Rule::Toe {
            // beyond the cut along the foot's own axis (ankle to toe), not the body's front: an
            // out-turned foot's little toes are further front than the big toe
            let o = if side == Side::Right { 1 } else { 0 };
            let axis = self
                .junction(SHANK + o, FOOT + o)
                .and_then(|a| (refined - a).try_normalize());
            if let Some(axis) = axis {
                if let Some(x) = self.beyond_cut(refined, Height::Along(axis), &allowed) {
                    return Some(x);
                }
            }
        }
        Some(refined)
    }

    /// The segment label of the working vertex of `local` nearest `p` (the lowest index on a
    /// tie), `-1` when `local` is empty.
    fn nearest_label(&self, local: &[u32], p: DVec3) -> i32 {
        let mut best = (f64::INFINITY, u32::MAX);
        for &v in local {
            let d = (self.working.positions[v as usize] - p).length_squared();
            if d < best.0 || (d == best.0 && v < best.1) {
                best = (d, v);
            }
        }
        self.parts.get(best.1 as usize).copied().unwrap_or(-1)
    }

    /// The extremity on a piece of the input that a hole cut off the body, when there is one
    /// just beyond the refined point `x`: the repair keeps only the body's largest component
    /// for the working mesh, so toes separated from the foot by a band of holes (the soles and
    /// toes of standing scans are poorly seen) are not on it, and the rule's arg-max stops at
    /// the cut. A piece counts when it lies wholly within [`CUT_REACH`] of `x`, comes within
    /// [`CUT_GAP`] of the rest of the body, is nearest to a working vertex of the landmark's
    /// own segments, and reaches further than `x` along the rule's height; the landmark is then
    /// the soft arg-max of the height over those pieces. Floor remnants and other debris are
    /// larger than the reach or further than the gap.
    fn beyond_cut(&self, x: DVec3, height: Height, allowed: &[i32]) -> Option<DVec3> {
        let reach = CUT_REACH * self.diameter;
        let gap = CUT_GAP * self.diameter;
        let (comp, main) = self.components.get_or_init(|| {
            let c = bodymark_mesh::topology::vertex_components(self.input);
            let mut area = std::collections::BTreeMap::<u32, f64>::new();
            for f in &self.input.faces {
                let [a, b, d] = f.map(|v| self.input.positions[v as usize]);
                *area.entry(c[f[0] as usize]).or_default() += 0.5 * (b - a).cross(d - a).length();
            }
            let main = area
                .iter()
                .max_by(|a, b| a.1.total_cmp(b.1).then(b.0.cmp(a.0)))
                .map(|(&k, _)| k)
                .unwrap_or(u32::MAX);
            (c, main)
        });
        if comp.iter().all(|&k| k == *main || k == u32::MAX) {
            return None;
        }
        // only where the body ends at a hole's rim next to x: a toe on whole skin stays (an
        // edge of one face, counted over the faces with a corner that near: all of its faces)
        let at_rim = (self.radius("toe_l") * 1.5).powi(2);
        let near = |v: u32| (self.input.positions[v as usize] - x).length_squared() <= at_rim;
        let mut edges = std::collections::HashMap::<(u32, u32), u32>::new();
        for f in &self.input.faces {
            if comp[f[0] as usize] == *main && f.iter().any(|&v| near(v)) {
                for k in 0..3 {
                    let (a, b) = (f[k], f[(k + 1) % 3]);
                    *edges.entry((a.min(b), a.max(b))).or_default() += 1;
                }
            }
        }
        if !edges
            .iter()
            .any(|(&(a, b), &n)| n == 1 && (near(a) || near(b)))
        {
            return None;
        }
        let h0 = height.at(x);
        let min_ahead = 0.5 * self.radius("toe_l");
        let r2 = reach * reach;
        // pieces near x: id -> (vertices, any vertex outside the reach)
        let mut pieces: std::collections::BTreeMap<u32, (Vec<DVec3>, bool)> = Default::default();
        let mut body_near: Vec<DVec3> = Vec::new();
        for (v, &p) in self.input.positions.iter().enumerate() {
            let k = comp[v];
            if k == u32::MAX {
                continue;
            }
            let d2 = (p - x).length_squared();
            if k == *main {
                if d2 < (reach + gap) * (reach + gap) {
                    body_near.push(p);
                }
                continue;
            }
            if d2 < r2 {
                pieces.entry(k).or_default().0.push(p);
            }
        }
        if pieces.is_empty() {
            return None;
        }
        // a piece that reaches out of the sphere is not a toe (a floor remnant, another limb)
        for (v, &p) in self.input.positions.iter().enumerate() {
            if let Some(e) = pieces.get_mut(&comp[v]) {
                if (p - x).length_squared() >= r2 {
                    e.1 = true;
                }
            }
        }
        let local: Vec<u32> = (0..self.working.vertex_count() as u32)
            .filter(|&v| (self.working.positions[v as usize] - x).length() < reach + gap)
            .collect();
        let label_of = |p: DVec3| self.nearest_label(&local, p);
        let mut cands: Vec<(DVec3, f64, f64)> = Vec::new();
        for (pts, outside) in pieces.values() {
            if *outside || pts.len() < MIN_PIECE_VERTICES {
                continue;
            }
            let centre = pts.iter().fold(DVec3::ZERO, |a, &b| a + b) / pts.len() as f64;
            if !pts.iter().any(|&p| height.at(p) > h0 + min_ahead)
                || !allowed.contains(&label_of(centre))
            {
                continue;
            }
            // within the gap of the body, but apart from it: a piece that touches the body
            // (vertices split along a seam of the file) is the body itself
            let nearest = pts
                .iter()
                .flat_map(|p| body_near.iter().map(move |b| (*b - *p).length_squared()))
                .fold(f64::INFINITY, f64::min);
            if nearest <= gap * gap && nearest > (SEAM * self.diameter).powi(2) {
                cands.extend(pts.iter().map(|&p| (p, height.at(p), 1.0)));
            }
        }
        if cands.is_empty() {
            return None;
        }
        soft_argmax(&cands, self.temperature_share * self.radius("toe_l"))
            .filter(|y| height.at(*y) > h0 + min_ahead)
    }
}

/// How far beyond the refined toe a piece cut off by holes is looked for, as a fraction of
/// the body's geodesic diameter (about 7 cm; on 20 synthetic scans with 6-camera holes the
/// toes were cut 2–7 cm from the rest of the foot).
pub const CUT_REACH: f64 = 0.04;
/// The widest hole between such a piece and the rest of the body, as a fraction of the
/// diameter (about 2.7 cm).
pub const CUT_GAP: f64 = 0.015;
/// Pieces closer than this to the body (fraction of the diameter) touch it: split vertices
/// of a seam, not a hole.
const SEAM: f64 = 1e-4;
/// The fewest vertices of a piece within the reach (fewer is a speck of noise).
const MIN_PIECE_VERTICES: usize = 4;

/// A rule's height function.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Height {
    /// `x · d`.
    Along(DVec3),
    /// `|x − c|`.
    From(DVec3),
}

impl Height {
    fn at(self, x: DVec3) -> f64 {
        match self {
            Height::Along(d) => x.dot(d),
            Height::From(c) => (x - c).length(),
        }
    }
}

/// The soft arg-max of `(position, height, taper)` triples: the centroid weighted by
/// `taper · exp((h − h_max)/temperature)` (a Boltzmann-weighted mean, the smooth maximum of
/// e.g. Cuturi & Blondel 2017 §2), `None` for no candidate or no weight.
pub fn soft_argmax(cands: &[(DVec3, f64, f64)], temperature: f64) -> Option<DVec3> {
    let hmax = cands.iter().map(|c| c.1).fold(f64::NEG_INFINITY, f64::max);
    if !hmax.is_finite() || !(temperature > 0.0) {
        return None;
    }
    let mut acc = DVec3::ZERO;
    let mut wsum = 0.0;
    for &(p, h, t) in cands {
        let w = t * ((h - hmax) / temperature).exp();
        acc += p * w;
        wsum += w;
    }
    (wsum > 0.0 && wsum.is_finite()).then(|| acc / wsum)
}

/// Which side of the body a point on the working mesh is on, for the left/right decision.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SideVote {
    /// `+1` subject's left, `-1` right.
    pub sign: f64,
    /// Whether a sided segment label decided it (else the lateral coordinate did).
    pub by_label: bool,
    /// Lateral coordinate from the mid-sagittal plane of its segment (input units).
    pub lateral: f64,
}

/// Pairs fixed to the trunk or the head: their side is the side of the mid-sagittal plane
/// whatever the pose and whatever segment the prediction fell on (a limb label there is
/// itself a segmentation error); other pairs are on the limbs, where the segmenter's
/// left/right labels decide (an arm may cross the mid-line).
pub const TRUNK_PAIRS: [&str; 8] = [
    "eye",
    "ear",
    "acromion",
    "axilla",
    "nipple",
    "waist",
    "iliocristale",
    "hip",
];

/// How the side of a landmark is decided.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Decider {
    /// By the segment label on the limbs, else by the body's (or head's) plane.
    Label,
    /// By the head's mid-sagittal plane.
    Head,
    /// By the body's mid-sagittal plane through the torso's centroid.
    Torso,
}

/// The decider of landmark `name`.
pub fn decider_of(name: &str) -> Decider {
    let base = name
        .strip_suffix("_l")
        .or_else(|| name.strip_suffix("_r"))
        .unwrap_or(name);
    match base {
        "eye" | "ear" => Decider::Head,
        b if TRUNK_PAIRS.contains(&b) => Decider::Torso,
        _ => Decider::Label,
    }
}

/// The side of a working-mesh point with label `label` at `x`.
fn vote_at(ctx: &Context<'_>, label: i32, x: DVec3, decider: Decider) -> Option<SideVote> {
    let plane_label = match decider {
        Decider::Head => HEAD,
        Decider::Torso => TORSO,
        Decider::Label => label,
    };
    let (centre, normal) = ctx.plane(plane_label)?;
    let lateral = (x - centre).dot(normal);
    if decider == Decider::Label && (2..14).contains(&label) {
        Some(SideVote {
            sign: if label % 2 == 0 { 1.0 } else { -1.0 },
            by_label: true,
            lateral,
        })
    } else {
        Some(SideVote {
            sign: if lateral >= 0.0 { 1.0 } else { -1.0 },
            by_label: false,
            lateral,
        })
    }
}

/// The side of `x` (on the working mesh) as `decider` decides it: by the side of its
/// segment when that is a limb and the landmark is a limb's ([`Decider::Label`]), else by
/// the sign of its lateral coordinate from the mid-sagittal plane (the head's own for the
/// head, the body's through the torso's centroid otherwise).
pub fn side_vote(ctx: &Context<'_>, x: DVec3, decider: Decider) -> Option<SideVote> {
    let v = nearest_vertex(ctx.working, x)?;
    let label = ctx.parts.get(v).copied().unwrap_or(-1);
    vote_at(ctx, label, x, decider)
}

/// Whether working vertex `v` lies on side `sign` (`+1` left, `-1` right), by more than
/// `margin` where a plane decides (as [`side_vote`] measures it).
pub fn vertex_on_side(
    ctx: &Context<'_>,
    v: usize,
    sign: f64,
    margin: f64,
    decider: Decider,
) -> bool {
    let label = ctx.parts.get(v).copied().unwrap_or(-1);
    match vote_at(ctx, label, ctx.working.positions[v], decider) {
        Some(vote) if vote.by_label => vote.sign == sign,
        Some(vote) => vote.lateral * sign > margin,
        None => false,
    }
}

/// What the left/right decision of one pair concluded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PairFix {
    /// The assignment agrees with the frame.
    Keep,
    /// The two predictions are the right way round once exchanged.
    Swap,
    /// Both are on one side, or one is (almost) on the mid-sagittal plane while its mirror
    /// is clearly on its side: the left one (`true`) or the right one must be placed again
    /// on its own side, more than `margin` from the plane.
    Replace {
        /// Whether it is the `_l` landmark that is on the wrong side.
        left: bool,
        /// Lateral distance from the plane the new place must have (input units).
        margin: f64,
    },
}

/// A head or torso prediction whose lateral distance from the plane is under this share of
/// its mirror's is taken to be on the plane, i.e. undecided, and placed again.
pub const NEAR_PLANE_SHARE: f64 = 0.25;

/// Decide a pair from the side votes of its `_l` and `_r` predictions, and the confidence
/// factor of the decision: 1 when limb labels decided it, else the lateral separation of the
/// two points over `scale`, clamped to `[0, 1]` (close to the mid-sagittal plane = unsure).
pub fn decide_pair(l: SideVote, r: SideVote, scale: f64) -> (PairFix, f64) {
    let fix = match (l.sign > 0.0, r.sign > 0.0) {
        (true, false) => {
            // Right way round; but one that is barely off the plane while its mirror is well
            // out on its side has not really been decided.
            if !r.by_label && -r.lateral < NEAR_PLANE_SHARE * l.lateral.abs() {
                PairFix::Replace {
                    left: false,
                    margin: NEAR_PLANE_SHARE * l.lateral.abs(),
                }
            } else if !l.by_label && l.lateral < NEAR_PLANE_SHARE * r.lateral.abs() {
                PairFix::Replace {
                    left: true,
                    margin: NEAR_PLANE_SHARE * r.lateral.abs(),
                }
            } else {
                PairFix::Keep
            }
        }
        (false, true) => PairFix::Swap,
        (true, true) => PairFix::Replace {
            left: false,
            margin: 0.0,
        },
        (false, false) => PairFix::Replace {
            left: true,
            margin: 0.0,
        },
    };
    let conf = if l.by_label && r.by_label {
        1.0
    } else {
        let sep = match fix {
            PairFix::Swap => r.lateral - l.lateral,
            _ => l.lateral - r.lateral,
        };
        if scale > 0.0 {
            (sep / scale).clamp(0.0, 1.0)
        } else {
            1.0
        }
    };
    (fix, conf)
}

/// The working vertex nearest to `x` (ties to the lower index).
pub fn nearest_vertex(mesh: &Mesh, x: DVec3) -> Option<usize> {
    let mut best = (f64::INFINITY, usize::MAX);
    for (v, p) in mesh.positions.iter().enumerate() {
        let d = (*p - x).length_squared();
        if d < best.0 {
            best = (d, v);
        }
    }
    (best.1 != usize::MAX).then_some(best.1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn soft_argmax_finds_the_top_of_a_cap_and_ignores_far_noise() {
        // A dense grid of a paraboloid cap z = −(x² + y²), top at the origin.
        let mut c = Vec::new();
        for i in -20..=20 {
            for j in -20..=20 {
                let (x, y) = (i as f64 * 0.002, j as f64 * 0.002);
                let p = DVec3::new(x, y, -(x * x + y * y) * 10.0);
                let d2 = (x - 0.02) * (x - 0.02) + y * y; // searched around (0.02, 0)
                if d2 < 0.04 * 0.04 {
                    let t = 1.0 - d2 / (0.04 * 0.04);
                    c.push((p, p.z, t * t));
                }
            }
        }
        let top = soft_argmax(&c, 0.04 / 6.0).unwrap();
        // One step pulls it from (0.02, 0) towards the summit, not past it (the radial taper
        // holds it near the search centre: about 40% of the way here).
        assert!(top.x < 0.013 && top.x > 0.0 && top.y.abs() < 1e-9, "{top}");
        assert!(soft_argmax(&[], 1.0).is_none());
    }

    #[test]
    fn pairs_are_decided_by_labels_then_lateral_coordinates() {
        let limb = |sign: f64| SideVote {
            sign,
            by_label: true,
            lateral: 0.0,
        };
        assert_eq!(
            decide_pair(limb(1.0), limb(-1.0), 0.05),
            (PairFix::Keep, 1.0)
        );
        assert_eq!(
            decide_pair(limb(-1.0), limb(1.0), 0.05),
            (PairFix::Swap, 1.0)
        );
        let mid = |lateral: f64| SideVote {
            sign: if lateral >= 0.0 { 1.0 } else { -1.0 },
            by_label: false,
            lateral,
        };
        // Both on the left: the right one is re-placed; near the plane: low confidence.
        let (f, c) = decide_pair(mid(0.03), mid(0.001), 0.05);
        assert_eq!(
            f,
            PairFix::Replace {
                left: false,
                margin: 0.0
            }
        );
        assert!(c < 0.6, "{c}");
        // Right way round, but the right one is almost on the plane: placed again.
        let (f, _) = decide_pair(mid(0.04), mid(-0.002), 0.05);
        assert_eq!(
            f,
            PairFix::Replace {
                left: false,
                margin: 0.01
            }
        );
        assert_eq!(decide_pair(mid(0.04), mid(-0.02), 0.05).0, PairFix::Keep);
        let (f, c) = decide_pair(mid(-0.04), mid(0.04), 0.05);
        assert_eq!(f, PairFix::Swap);
        assert_eq!(c, 1.0);
        assert_eq!(
            decide_pair(mid(-0.01), mid(-0.03), 0.05).0,
            PairFix::Replace {
                left: true,
                margin: 0.0
            }
        );
    }

    /// A sphere of radius 0.1 standing in for a head: every vertex is `head`, up is +Z.
    fn head_ball() -> (Mesh, Vec<i32>, Vec<Vec<u32>>) {
        let m = bodymark_mesh::shapes::icosphere(0.1, 4);
        let parts = vec![HEAD; m.vertex_count()];
        let mut nb = vec![Vec::new(); m.vertex_count()];
        for &[a, b, c] in &m.faces {
            for (x, y) in [(a, b), (b, c), (c, a)] {
                nb[x as usize].push(y);
                nb[y as usize].push(x);
            }
        }
        (m, parts, nb)
    }

    const AXES: Axes = Axes {
        up: DVec3::Z,
        front: DVec3::NEG_Y,
        left: DVec3::X,
    };

    #[test]
    fn a_perturbed_head_top_goes_back_to_the_highest_point() {
        let (m, parts, nb) = head_ball();
        // Radius 0.02 · 3 = 6 cm; the prediction sits 20° off the top (3.5 cm away).
        let ctx = Context::new(&m, &m, &parts, &nb, AXES, 3.0);
        let a = 20f64.to_radians();
        let x0 = DVec3::new(0.1 * a.sin(), 0.0, 0.1 * a.cos());
        let top = DVec3::new(0.0, 0.0, 0.1);
        let x = ctx.refine("head_top", x0).unwrap();
        // One step goes a good part of the way (about 40%), upwards, staying on the ball.
        assert!(
            (x - top).length() < 0.7 * (x0 - top).length() && x.z > x0.z,
            "{x} vs {x0}"
        );
        // The nose tip goes to the front (−Y), the left ear to +X.
        let n0 = DVec3::new(0.02, -0.095, 0.02);
        let n = ctx.refine("nose_tip", n0).unwrap();
        assert!(n.y < n0.y - 0.001 && n.x.abs() < n0.x.abs(), "{n}");
        // (`refine` gives a point inside the surface, to be projected: compare directions.)
        let e0 = DVec3::new(0.095, 0.02, 0.02);
        let e = ctx.refine("ear_l", e0).unwrap();
        assert!(e.normalize().x > e0.normalize().x + 0.005, "{e}");
        // Stable: a nanometre moves it by far less than a millimetre.
        let y = ctx.refine("head_top", x0 + DVec3::splat(1e-9)).unwrap();
        assert!((y - x).length() < 1e-6);
        // No rule, or a segment that is not there: nothing.
        assert!(ctx.refine("navel", x0).is_none());
        assert!(ctx.refine("toe_l", x0).is_none());
    }

    /// A flat "foot" (a grid along +X, the front; its first 2 cm labelled shank) and, in the
    /// input only, a piece `gap` ahead of it, `len` long: the toes cut off by a hole.
    fn cut_foot(gap: f64, len: f64) -> (Mesh, Mesh, Vec<i32>, Vec<Vec<u32>>) {
        let foot = bodymark_mesh::shapes::grid(21, 9, 0.10, 0.04);
        let parts: Vec<i32> = foot
            .positions
            .iter()
            .map(|p| if p.x < 0.02 { SHANK } else { FOOT })
            .collect();
        let mut nb = vec![Vec::new(); foot.vertex_count()];
        for &[a, b, c] in &foot.faces {
            for (x, y) in [(a, b), (b, c), (c, a)] {
                nb[x as usize].push(y);
                nb[y as usize].push(x);
            }
        }
        let mut piece = bodymark_mesh::shapes::grid(7, 5, len, 0.02);
        for p in &mut piece.positions {
            *p += DVec3::new(0.10 + gap, 0.01, 0.0);
        }
        let mut input = foot.clone();
        let n = input.vertex_count() as u32;
        input.positions.extend(piece.positions);
        input
            .faces
            .extend(piece.faces.iter().map(|f| [f[0] + n, f[1] + n, f[2] + n]));
        (input, foot, parts, nb)
    }

    #[test]
    fn a_toe_cut_off_by_a_hole_is_found_on_its_piece_and_debris_is_not_taken() {
        // front +X, up +Z, left +Y; diameter 1.75: reach 7 cm, gap 2.6 cm, radius 1.75 cm
        let axes = Axes {
            up: DVec3::Z,
            front: DVec3::X,
            left: DVec3::Y,
        };
        let x0 = DVec3::new(0.095, 0.02, 0.0);
        let refine = |gap: f64, len: f64| {
            let (input, foot, parts, nb) = cut_foot(gap, len);
            Context::new(&input, &foot, &parts, &nb, axes, 1.75)
                .refine("toe_l", x0)
                .unwrap()
        };
        // toes 2 cm beyond the cut, 3 cm long: the toe is at their front
        let x = refine(0.02, 0.03);
        assert!(x.x > 0.14 && x.x <= 0.15 + 1e-9, "{x}");
        // without the piece the toe stays at the foot's front edge
        let (_, foot, parts, nb) = cut_foot(0.02, 0.03);
        let alone = Context::new(&foot, &foot, &parts, &nb, axes, 1.75)
            .refine("toe_l", x0)
            .unwrap();
        assert!(alone.x > 0.09 && alone.x <= 0.10 + 1e-9, "{alone}");
        // a piece beyond the widest gap, or one reaching out of the search (a floor
        // remnant), is not a toe
        assert!((refine(0.04, 0.02) - alone).length() < 1e-12);
        assert!((refine(0.02, 0.20) - alone).length() < 1e-12);
        // the right foot (segments shank_r, foot_r) the same
        let (input, foot, parts, nb) = cut_foot(0.02, 0.03);
        let parts_r: Vec<i32> = parts.iter().map(|&p| p + 1).collect();
        let r = Context::new(&input, &foot, &parts_r, &nb, axes, 1.75)
            .refine("toe_r", x0)
            .unwrap();
        assert!((r - x).length() < 1e-12, "{r}");
        // a piece touching the foot (split vertices of a seam) is the foot: only the rule's
        // own 1.75 cm, not the piece's front at 13 cm
        let seam = refine(0.0, 0.03);
        assert!(seam.x < 0.11, "{seam}");
        // the components: two, the foot the larger
        let (input, ..) = cut_foot(0.02, 0.03);
        let c = bodymark_mesh::topology::vertex_components(&input);
        assert_eq!(c[0], c[188]);
        assert_ne!(c[0], c[189]);
        assert_eq!(c[189], c[input.vertex_count() - 1]);
    }

    #[test]
    fn reversed_eyes_are_swapped_and_one_sided_eyes_replaced() {
        let (m, parts, nb) = head_ball();
        let ctx = Context::new(&m, &m, &parts, &nb, AXES, 3.0);
        // eye_l predicted on the subject's right (−X), eye_r on the left.
        let l = side_vote(&ctx, DVec3::new(-0.03, -0.09, 0.03), Decider::Head).unwrap();
        let r = side_vote(&ctx, DVec3::new(0.03, -0.09, 0.03), Decider::Head).unwrap();
        assert!(!l.by_label && l.sign < 0.0 && r.sign > 0.0);
        assert_eq!(decide_pair(l, r, 0.05), (PairFix::Swap, 1.0));
        // Both on the left, the right one barely: it is re-placed, with a low confidence.
        let r2 = side_vote(&ctx, DVec3::new(0.004, -0.099, 0.0), Decider::Head).unwrap();
        let l2 = side_vote(&ctx, DVec3::new(0.03, -0.09, 0.03), Decider::Head).unwrap();
        let (f, c) = decide_pair(l2, r2, 0.05);
        assert_eq!(
            f,
            PairFix::Replace {
                left: false,
                margin: 0.0
            }
        );
        assert!(c < 0.6);
        let v = nearest_vertex(&m, DVec3::new(-0.1, 0.0, 0.0)).unwrap();
        assert!(vertex_on_side(&ctx, v, -1.0, 0.05, Decider::Head));
        assert!(!vertex_on_side(&ctx, v, 1.0, 0.0, Decider::Label));
        assert_eq!(decider_of("hip_r"), Decider::Torso);
        assert_eq!(decider_of("knee_l"), Decider::Label);
    }

    #[test]
    fn catalog_refinements_are_rules_with_their_radius() {
        let mut on = 0;
        for d in &catalog::LANDMARKS {
            if let Some(text) = d.refinement {
                assert!(rule_of(d.name).is_some(), "{} has no rule", d.name);
                let pct = format!("{}%", (radius_of(d.name) * 100.0).round());
                assert!(text.contains(&pct), "{}: '{text}' lacks {pct}", d.name);
                assert!(Selection::Catalog.includes(d.name));
                on += 1;
            } else {
                assert!(!Selection::Catalog.includes(d.name));
            }
        }
        assert!(on > 0);
    }

    #[test]
    fn the_crotch_is_never_looked_for_on_a_foot_or_a_limb_end() {
        let own = definition_parts("crotch").expect("crotch has definition parts");
        assert!(own.contains(&TORSO) && own.contains(&THIGH) && own.contains(&(THIGH + 1)));
        for p in [HEAD, FOOT, FOOT + 1, HAND, HAND + 1, SHANK, SHANK + 1] {
            assert!(!own.contains(&p), "part {p} allowed for the crotch");
        }
        assert!(definition_parts("nose_tip").is_none());
    }

    #[test]
    fn knob_parses() {
        assert_eq!(Selection::parse("off"), Selection::Off);
        assert_eq!(Selection::parse("all"), Selection::All);
        let s = Selection::parse("knee, head_top");
        assert!(s.includes("knee_l") && s.includes("head_top") && !s.includes("toe_l"));
        assert!(!Selection::All.includes("navel"));
        assert_eq!(rule_of("fingertip_r"), Some(Rule::Fingertip));
    }
}
