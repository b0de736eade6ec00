//! Procedural poses: named families of joint-angle templates with random variation, inside
//! joint range-of-motion limits (SPEC §4.6).
//!
//! Angles are Blender Euler `XYZ` in each bone's rest frame, in degrees, relative to the rest
//! A-pose. They are written for the subject's left (`.L`) bone; the right bone mirrors them
//! (X kept, Y and Z negated) unless a family sets both sides itself.

use crate::rig::{euler_xyz, Rig};
use crate::{Error, Result};
use glam::DMat3;
use rand::Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A named pose family.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PoseFamily {
    /// The rest A-pose exactly (no variation).
    Rest,
    /// Standing A-pose with small variation.
    APose,
    /// Standing T-pose (arms horizontal, elbows straight).
    TPose,
    /// Standing relaxed, arms hanging at the sides.
    Relaxed,
    /// A walking step at a random gait phase.
    Walk,
    /// Both arms raised (sideways or forwards).
    ArmsRaised,
    /// Arms folded in front of the chest.
    ArmsCrossed,
    /// Hands on the hips, elbows out.
    HandsOnHips,
    /// Sitting (on an invisible seat), hands on the thighs.
    Sitting,
    /// Deep squat, arms forward.
    Squatting,
    /// Bending forward at the hips and spine, arms hanging.
    Bending,
    /// Kneeling on both knees or on one.
    Kneeling,
    /// Trunk twisted to one side.
    Twisting,
    /// Independent random poses of each limb.
    Asymmetric,
}

impl PoseFamily {
    /// Every family, in a fixed order.
    pub const ALL: [PoseFamily; 14] = [
        PoseFamily::Rest,
        PoseFamily::APose,
        PoseFamily::TPose,
        PoseFamily::Relaxed,
        PoseFamily::Walk,
        PoseFamily::ArmsRaised,
        PoseFamily::ArmsCrossed,
        PoseFamily::HandsOnHips,
        PoseFamily::Sitting,
        PoseFamily::Squatting,
        PoseFamily::Bending,
        PoseFamily::Kneeling,
        PoseFamily::Twisting,
        PoseFamily::Asymmetric,
    ];

    /// Whether the body stands upright on both legs (the `standing` list; the rest pose too).
    pub fn is_standing(self) -> bool {
        !matches!(
            self,
            PoseFamily::Sitting
                | PoseFamily::Squatting
                | PoseFamily::Bending
                | PoseFamily::Kneeling
                | PoseFamily::Asymmetric
        )
    }

    /// The families drawn by default (all but the exact rest pose).
    pub fn default_set() -> Vec<PoseFamily> {
        Self::ALL[1..].to_vec()
    }

    /// The name used on the command line and in `dataset.json`.
    pub fn name(self) -> &'static str {
        match self {
            PoseFamily::Rest => "rest",
            PoseFamily::APose => "a_pose",
            PoseFamily::TPose => "t_pose",
            PoseFamily::Relaxed => "relaxed",
            PoseFamily::Walk => "walk",
            PoseFamily::ArmsRaised => "arms_raised",
            PoseFamily::ArmsCrossed => "arms_crossed",
            PoseFamily::HandsOnHips => "hands_on_hips",
            PoseFamily::Sitting => "sitting",
            PoseFamily::Squatting => "squatting",
            PoseFamily::Bending => "bending",
            PoseFamily::Kneeling => "kneeling",
            PoseFamily::Twisting => "twisting",
            PoseFamily::Asymmetric => "asymmetric",
        }
    }

    /// Parse a comma-separated list of family names; `all` means [`PoseFamily::default_set`],
    /// `standing` the upright ones.
    ///
    /// # Errors
    /// [`Error::Option`] naming the unknown family and listing the known ones.
    pub fn parse_list(spec: &str) -> Result<Vec<PoseFamily>> {
        let mut out = Vec::new();
        for name in spec.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            match name {
                "all" => out.extend(Self::default_set()),
                "standing" => out.extend(Self::ALL[1..].iter().filter(|f| f.is_standing())),
                n => {
                    let f = Self::ALL
                        .iter()
                        .find(|f| f.name() == n || f.name().replace('_', "-") == n)
                        .ok_or_else(|| {
                            Error::option(
                                "--poses",
                                format!(
                                    "unknown pose family '{n}'; use all, standing or a list of: {}",
                                    Self::ALL.map(|f| f.name()).join(", ")
                                ),
                            )
                        })?;
                    out.push(*f);
                }
            }
        }
        out.sort();
        out.dedup();
        if out.is_empty() {
            return Err(Error::option("--poses", "no pose family given"));
        }
        Ok(out)
    }
}

/// A pose: per-bone Euler angles (degrees, bone frame, relative to rest).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// The family it was drawn from.
    pub family: PoseFamily,
    /// Bone name → `[x, y, z]` degrees (Blender Euler `XYZ` in the bone's rest frame).
    pub bones: BTreeMap<String, [f64; 3]>,
}

impl Pose {
    /// The rest pose.
    pub fn rest() -> Pose {
        Pose {
            family: PoseFamily::Rest,
            bones: BTreeMap::new(),
        }
    }

    /// Local rotation matrices, one per rig bone (identity for bones the pose leaves alone).
    ///
    /// # Errors
    /// [`Error::Option`] for a bone name the rig does not have.
    pub fn local_rotations(&self, rig: &Rig) -> Result<Vec<DMat3>> {
        let mut local = vec![DMat3::IDENTITY; rig.len()];
        for (name, a) in &self.bones {
            let j = rig
                .index(name)
                .ok_or_else(|| Error::option("pose", format!("the rig has no bone '{name}'")))?;
            let r = a.map(f64::to_radians);
            local[j] = euler_xyz(r[0], r[1], r[2]);
        }
        Ok(local)
    }

    fn set(&mut self, bone: &str, a: [f64; 3]) {
        self.bones.insert(bone.to_string(), a);
    }
    /// Set a bone on both sides (`stem` without `.L`/`.R`), mirroring for the right.
    fn both(&mut self, stem: &str, a: [f64; 3]) {
        self.set(&format!("{stem}.L"), a);
        self.set(&format!("{stem}.R"), mirror(a));
    }
    /// Set the left (`left = true`) or right bone from left-convention angles.
    fn side(&mut self, stem: &str, left: bool, a: [f64; 3]) {
        if left {
            self.set(&format!("{stem}.L"), a);
        } else {
            self.set(&format!("{stem}.R"), mirror(a));
        }
    }
}

/// Left-convention angles for the right side: X kept, Y and Z negated.
fn mirror(a: [f64; 3]) -> [f64; 3] {
    [a[0], -a[1], -a[2]]
}

/// One row of [`ROM`]: `(bone stem, x range, y range, z range)`, degrees.
pub type RomLimit = (&'static str, [f64; 2], [f64; 2], [f64; 2]);

/// Range-of-motion limits in degrees (left convention, relative to rest):
/// `(bone stem, [x_min, x_max], [y_min, y_max], [z_min, z_max])`. Typical adult active ranges
/// (SPEC §4.6), split across the spine and neck bones.
pub const ROM: [RomLimit; 21] = [
    ("upperleg01", [-125.0, 20.0], [-40.0, 40.0], [-45.0, 25.0]),
    ("upperleg02", [0.0, 0.0], [-25.0, 25.0], [0.0, 0.0]),
    ("lowerleg01", [0.0, 130.0], [-10.0, 10.0], [-3.0, 3.0]),
    ("foot", [-25.0, 45.0], [-15.0, 15.0], [-20.0, 20.0]),
    ("spine05", [-8.0, 22.0], [-8.0, 8.0], [-8.0, 8.0]),
    ("spine04", [-6.0, 20.0], [-8.0, 8.0], [-7.0, 7.0]),
    ("spine03", [-5.0, 16.0], [-9.0, 9.0], [-7.0, 7.0]),
    ("spine02", [-4.0, 12.0], [-9.0, 9.0], [-6.0, 6.0]),
    ("spine01", [-4.0, 10.0], [-9.0, 9.0], [-5.0, 5.0]),
    ("neck01", [-15.0, 13.0], [-18.0, 18.0], [-10.0, 10.0]),
    ("neck02", [-15.0, 13.0], [-18.0, 18.0], [-10.0, 10.0]),
    ("neck03", [-15.0, 13.0], [-18.0, 18.0], [-10.0, 10.0]),
    ("head", [-15.0, 13.0], [-18.0, 18.0], [-10.0, 10.0]),
    ("clavicle", [-15.0, 15.0], [-15.0, 15.0], [-10.0, 30.0]),
    ("shoulder01", [-15.0, 15.0], [-10.0, 10.0], [-10.0, 30.0]),
    ("upperarm01", [-50.0, 150.0], [-60.0, 60.0], [-45.0, 120.0]),
    ("upperarm02", [0.0, 0.0], [-90.0, 90.0], [0.0, 0.0]),
    ("lowerarm01", [-40.0, 105.0], [-5.0, 5.0], [-5.0, 5.0]),
    ("lowerarm02", [0.0, 0.0], [-80.0, 80.0], [0.0, 0.0]),
    ("wrist", [-70.0, 80.0], [-10.0, 10.0], [-25.0, 30.0]),
    ("finger", [-10.0, 90.0], [-15.0, 15.0], [-15.0, 15.0]),
];

/// The ROM limits of a bone (by name), in the bone's own sign convention (mirrored for `.R`).
pub fn rom_of(bone: &str) -> Option<[[f64; 2]; 3]> {
    let (stem, right) = match bone.strip_suffix(".R") {
        Some(s) => (s, true),
        None => (bone.strip_suffix(".L").unwrap_or(bone), false),
    };
    let stem_key = if stem.starts_with("finger") {
        "finger"
    } else {
        stem
    };
    let (_, x, y, z) = ROM.iter().find(|(n, ..)| *n == stem_key)?;
    Some(if right {
        [*x, [-y[1], -y[0]], [-z[1], -z[0]]]
    } else {
        [*x, *y, *z]
    })
}

/// Clamp every angle of a pose to its bone's ROM limits (bones without limits are left alone).
pub fn clamp_to_rom(pose: &mut Pose) {
    for (name, a) in pose.bones.iter_mut() {
        if let Some(l) = rom_of(name) {
            for k in 0..3 {
                a[k] = a[k].clamp(l[k][0], l[k][1]);
            }
        }
    }
}

const SPINE: [&str; 5] = ["spine05", "spine04", "spine03", "spine02", "spine01"];
const NECK: [&str; 4] = ["neck01", "neck02", "neck03", "head"];

/// Draw a pose of `family` (SPEC §4.6): the family's template with random parameters, small
/// Gaussian noise on every main joint, then clamped to the ROM limits. The same `rng` state
/// gives the same pose.
/// Random draws for the pose sampler.
struct Draw<'a, R>(&'a mut R);

impl<R: Rng> Draw<'_, R> {
    /// Normal(mean, sd).
    fn n(&mut self, mean: f64, sd: f64) -> f64 {
        let z: f64 = Normal::new(0.0, 1.0).unwrap().sample(self.0);
        mean + sd * z
    }
    /// Uniform in a range.
    fn u<T: rand::distr::uniform::SampleUniform + PartialOrd>(
        &mut self,
        r: std::ops::Range<T>,
    ) -> T {
        self.0.random_range(r)
    }
    /// `true` with probability `p`.
    fn b(&mut self, p: f64) -> bool {
        self.0.random_bool(p)
    }
}

pub fn sample_pose<R: Rng>(rng: &mut R, family: PoseFamily) -> Pose {
    let mut p = Pose {
        family,
        bones: BTreeMap::new(),
    };
    if family == PoseFamily::Rest {
        return p;
    }
    let mut g = Draw(rng);
    let left_first = g.b(0.5);
    match family {
        PoseFamily::Rest => {}
        PoseFamily::APose => {
            for left in [true, false] {
                p.side(
                    "upperarm01",
                    left,
                    [g.n(0.0, 5.0), g.n(0.0, 5.0), g.n(0.0, 6.0)],
                );
                p.side("lowerarm01", left, [g.n(-10.0, 8.0), 0.0, 0.0]);
                p.side(
                    "upperleg01",
                    left,
                    [g.n(0.0, 3.0), g.n(0.0, 4.0), g.n(-3.0, 2.0)],
                );
            }
        }
        PoseFamily::TPose => {
            p.both("clavicle", [0.0, 0.0, 10.0]);
            p.both("shoulder01", [0.0, 0.0, 8.0]);
            for left in [true, false] {
                p.side(
                    "upperarm01",
                    left,
                    [g.n(0.0, 5.0), g.n(0.0, 5.0), g.n(30.0, 4.0)],
                );
                p.side("lowerarm01", left, [g.n(-37.0, 4.0), 0.0, 0.0]);
                p.side("upperleg01", left, [g.n(0.0, 2.0), 0.0, g.n(-3.0, 2.0)]);
            }
        }
        PoseFamily::Relaxed => {
            for left in [true, false] {
                p.side(
                    "upperarm01",
                    left,
                    [g.n(3.0, 6.0), g.n(0.0, 8.0), g.n(-30.0, 4.0)],
                );
                p.side("lowerarm01", left, [g.n(-15.0, 8.0), 0.0, 0.0]);
                p.side("lowerarm02", left, [0.0, g.n(0.0, 15.0), 0.0]);
            }
            // weight on one leg
            let shift = g.n(0.0, 3.0);
            p.both(
                "upperleg01",
                [g.n(0.0, 2.0), g.n(0.0, 4.0), -shift.abs() * 0.5],
            );
            p.set("spine05", [0.0, 0.0, shift]);
        }
        PoseFamily::Walk => {
            let s = g.u(0.5..1.25);
            let (f, b) = (left_first, !left_first);
            p.side("upperleg01", f, [-25.0 * s, 0.0, g.n(-2.0, 1.5)]);
            p.side("lowerleg01", f, [10.0 * s + g.n(3.0, 3.0), 0.0, 0.0]);
            p.side("foot", f, [-5.0 * s, 0.0, 0.0]);
            p.side("upperleg01", b, [18.0 * s, 0.0, g.n(-2.0, 1.5)]);
            p.side("lowerleg01", b, [45.0 * s + g.n(0.0, 5.0), 0.0, 0.0]);
            p.side("foot", b, [15.0 * s, 0.0, 0.0]);
            // arms swing opposite to the legs
            p.side("upperarm01", f, [-25.0 * s, 0.0, -38.0 + g.n(0.0, 3.0)]);
            p.side("upperarm01", b, [20.0 * s, 0.0, -38.0 + g.n(0.0, 3.0)]);
            p.side("lowerarm01", f, [g.n(-5.0, 5.0), 0.0, 0.0]);
            p.side("lowerarm01", b, [g.n(-10.0, 5.0) + 15.0 * s, 0.0, 0.0]);
            let twist = if f { 6.0 } else { -6.0 } * s;
            p.set("spine03", [0.0, -twist, 0.0]);
            p.set("spine01", [0.0, twist, 0.0]);
        }
        PoseFamily::ArmsRaised => {
            if g.b(0.5) {
                // sideways
                p.both("clavicle", [0.0, 0.0, g.n(18.0, 5.0)]);
                for left in [true, false] {
                    p.side(
                        "upperarm01",
                        left,
                        [g.n(0.0, 8.0), g.n(0.0, 10.0), g.n(100.0, 12.0)],
                    );
                    p.side("lowerarm01", left, [g.n(-30.0, 10.0), 0.0, 0.0]);
                }
            } else {
                // forwards and up
                p.both("clavicle", [0.0, 0.0, g.n(15.0, 5.0)]);
                for left in [true, false] {
                    p.side(
                        "upperarm01",
                        left,
                        [g.n(130.0, 15.0), g.n(0.0, 10.0), g.n(-20.0, 8.0)],
                    );
                    p.side("lowerarm01", left, [g.n(-25.0, 10.0), 0.0, 0.0]);
                }
            }
        }
        PoseFamily::ArmsCrossed => {
            // humeral internal rotation (+Y on upperarm02.L) brings the forearms across the
            // body; the first arm lies a little further out so the forearms do not cross
            let outer = left_first;
            for left in [true, false] {
                let o = if left == outer { 1.0 } else { 0.0 };
                p.side(
                    "upperarm01",
                    left,
                    [g.n(32.0 + 8.0 * o, 3.0), 0.0, g.n(-40.0, 3.0)],
                );
                p.side("upperarm02", left, [0.0, g.n(75.0 - 5.0 * o, 4.0), 0.0]);
                p.side("lowerarm01", left, [g.n(50.0 + 4.0 * o, 4.0), 0.0, 0.0]);
                p.side("wrist", left, [g.n(0.0, 8.0), 0.0, g.n(0.0, 8.0)]);
            }
        }
        PoseFamily::HandsOnHips => {
            for left in [true, false] {
                p.side("upperarm01", left, [g.n(-20.0, 4.0), 0.0, g.n(10.0, 4.0)]);
                p.side("upperarm02", left, [0.0, g.n(70.0, 5.0), 0.0]);
                p.side("lowerarm01", left, [g.n(65.0, 5.0), 0.0, 0.0]);
                p.side("wrist", left, [g.n(-15.0, 6.0), 0.0, 0.0]);
            }
        }
        PoseFamily::Sitting => {
            for left in [true, false] {
                p.side(
                    "upperleg01",
                    left,
                    [g.n(-90.0, 6.0), g.n(0.0, 4.0), g.n(-5.0, 3.0)],
                );
                p.side("lowerleg01", left, [g.n(95.0, 8.0), 0.0, 0.0]);
                // hands resting on the thighs
                p.side("upperarm01", left, [g.n(35.0, 5.0), 0.0, g.n(-35.0, 4.0)]);
                p.side("upperarm02", left, [0.0, g.n(30.0, 10.0), 0.0]);
                p.side("lowerarm01", left, [g.n(0.0, 8.0), 0.0, 0.0]);
            }
            p.set("spine04", [g.n(8.0, 4.0), 0.0, 0.0]);
        }
        PoseFamily::Squatting => {
            for left in [true, false] {
                p.side(
                    "upperleg01",
                    left,
                    [g.n(-108.0, 5.0), g.n(0.0, 3.0), g.n(-15.0, 4.0)],
                );
                p.side("lowerleg01", left, [g.n(122.0, 4.0), 0.0, 0.0]);
                p.side("foot", left, [g.n(-20.0, 3.0), 0.0, 0.0]);
                p.side("upperarm01", left, [g.n(70.0, 8.0), 0.0, g.n(-30.0, 5.0)]);
                p.side("lowerarm01", left, [g.n(-20.0, 8.0), 0.0, 0.0]);
            }
            p.set("spine05", [g.n(20.0, 3.0), 0.0, 0.0]);
            p.set("spine04", [g.n(15.0, 3.0), 0.0, 0.0]);
        }
        PoseFamily::Bending => {
            let trunk = g.u(25.0..70.0);
            let hip = g.u(20.0..60.0);
            for (b, w) in SPINE.iter().zip([0.3, 0.25, 0.2, 0.15, 0.1]) {
                p.set(b, [trunk * w, g.n(0.0, 1.5), 0.0]);
            }
            // the pelvis tilts forward about the hips (root), the legs stay upright
            p.set("root", [hip, 0.0, 0.0]);
            for left in [true, false] {
                p.side("upperleg01", left, [-hip, 0.0, g.n(-3.0, 2.0)]);
                p.side("lowerleg01", left, [g.n(8.0, 5.0).max(0.0), 0.0, 0.0]);
                p.side("foot", left, [g.n(-5.0, 3.0), 0.0, 0.0]);
                // arms hang under gravity: flex by the tilt of the trunk
                p.side(
                    "upperarm01",
                    left,
                    [0.85 * (trunk + hip) + g.n(0.0, 6.0), 0.0, g.n(-32.0, 4.0)],
                );
                p.side("lowerarm01", left, [g.n(-10.0, 8.0), 0.0, 0.0]);
            }
            p.set("neck01", [g.n(-10.0, 4.0), 0.0, 0.0]);
        }
        PoseFamily::Kneeling => {
            if g.b(0.5) {
                for left in [true, false] {
                    p.side("upperleg01", left, [g.n(-5.0, 5.0), 0.0, g.n(-4.0, 2.0)]);
                    p.side("lowerleg01", left, [g.n(100.0, 6.0), 0.0, 0.0]);
                    p.side("foot", left, [g.n(38.0, 4.0), 0.0, 0.0]);
                }
            } else {
                let down = left_first;
                p.side("upperleg01", down, [g.n(-5.0, 5.0), 0.0, g.n(-4.0, 2.0)]);
                p.side("lowerleg01", down, [g.n(100.0, 6.0), 0.0, 0.0]);
                p.side("foot", down, [g.n(38.0, 4.0), 0.0, 0.0]);
                p.side("upperleg01", !down, [g.n(-88.0, 5.0), 0.0, g.n(-6.0, 3.0)]);
                p.side("lowerleg01", !down, [g.n(88.0, 5.0), 0.0, 0.0]);
            }
            for left in [true, false] {
                p.side("upperarm01", left, [g.n(5.0, 8.0), 0.0, g.n(-30.0, 5.0)]);
                p.side("lowerarm01", left, [g.n(-5.0, 10.0), 0.0, 0.0]);
            }
        }
        PoseFamily::Twisting => {
            let total = g.u(15.0..35.0) * if left_first { 1.0 } else { -1.0 };
            for (b, w) in SPINE.iter().zip([0.1, 0.15, 0.2, 0.25, 0.3]) {
                p.set(b, [g.n(0.0, 1.5), total * w, g.n(0.0, 1.0)]);
            }
            let neck = total * g.u(0.0..1.0);
            for b in NECK {
                p.set(b, [g.n(0.0, 2.0), neck / 4.0, 0.0]);
            }
            for left in [true, false] {
                p.side(
                    "upperarm01",
                    left,
                    [g.n(10.0, 15.0), g.n(0.0, 10.0), g.n(-20.0, 12.0)],
                );
                p.side("lowerarm01", left, [g.n(10.0, 15.0), 0.0, 0.0]);
            }
        }
        PoseFamily::Asymmetric => {
            for left in [true, false] {
                let a = match g.u(0..5) {
                    0 => [g.n(0.0, 8.0), g.n(0.0, 10.0), g.n(-32.0, 5.0)], // down
                    1 => [g.n(80.0, 15.0), g.n(0.0, 10.0), g.n(-25.0, 8.0)], // forward
                    2 => [g.n(0.0, 10.0), g.n(0.0, 10.0), g.n(50.0, 15.0)], // sideways
                    3 => [g.n(10.0, 10.0), g.n(0.0, 10.0), g.n(105.0, 12.0)], // up
                    _ => [g.n(40.0, 15.0), g.n(0.0, 10.0), g.n(-10.0, 10.0)], // half forward
                };
                p.side("upperarm01", left, a);
                p.side("lowerarm01", left, [g.u(-30.0..90.0), 0.0, 0.0]);
                p.side("lowerarm02", left, [0.0, g.n(0.0, 30.0), 0.0]);
                p.side("wrist", left, [g.n(0.0, 20.0), 0.0, g.n(0.0, 10.0)]);
                let (hx, hz, kx) = match g.u(0..4) {
                    0 => (g.n(0.0, 4.0), g.n(-3.0, 2.0), g.n(3.0, 3.0)),
                    1 => (g.n(-35.0, 10.0), g.n(-5.0, 3.0), g.n(30.0, 10.0)),
                    2 => (g.n(5.0, 5.0), g.n(-20.0, 6.0), g.n(5.0, 4.0)),
                    _ => (g.n(10.0, 5.0), g.n(-4.0, 3.0), g.n(50.0, 15.0)),
                };
                p.side("upperleg01", left, [hx, g.n(0.0, 10.0), hz]);
                p.side("lowerleg01", left, [kx.max(0.0), 0.0, 0.0]);
            }
            p.set("spine03", [g.n(0.0, 4.0), g.n(0.0, 5.0), g.n(0.0, 4.0)]);
            p.set("neck02", [g.n(0.0, 6.0), g.n(0.0, 10.0), g.n(0.0, 5.0)]);
        }
    }
    // small natural variation everywhere else
    for b in SPINE {
        let e = p.bones.entry(b.to_string()).or_insert([0.0; 3]);
        e[0] += g.n(0.0, 1.5);
        e[1] += g.n(0.0, 1.5);
        e[2] += g.n(0.0, 1.0);
    }
    for b in NECK {
        let e = p.bones.entry(b.to_string()).or_insert([0.0; 3]);
        e[0] += g.n(0.0, 3.0);
        e[1] += g.n(0.0, 4.0);
        e[2] += g.n(0.0, 2.0);
    }
    for side in ["L", "R"] {
        let w = p.bones.entry(format!("wrist.{side}")).or_insert([0.0; 3]);
        w[0] += g.n(0.0, 6.0);
        w[2] += g.n(0.0, 4.0);
        let curl = g.n(12.0, 8.0).max(0.0);
        for f in 2..=5 {
            for k in 1..=3 {
                let e = p
                    .bones
                    .entry(format!("finger{f}-{k}.{side}"))
                    .or_insert([0.0; 3]);
                e[0] += curl + g.n(0.0, 3.0);
            }
        }
    }
    clamp_to_rom(&mut p);
    p
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn families_parse_and_name() {
        for f in PoseFamily::ALL {
            assert_eq!(PoseFamily::parse_list(f.name()).unwrap(), vec![f]);
        }
        assert_eq!(PoseFamily::parse_list("all").unwrap().len(), 13);
        assert_eq!(
            PoseFamily::parse_list("walk, sitting,walk").unwrap(),
            vec![PoseFamily::Walk, PoseFamily::Sitting]
        );
        let e = PoseFamily::parse_list("walk,sleeping")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("'sleeping'") && e.contains("arms_crossed"),
            "{e}"
        );
    }

    #[test]
    fn samples_stay_inside_rom_and_are_deterministic() {
        for f in PoseFamily::ALL {
            for seed in 0..30 {
                let p = sample_pose(&mut rand_chacha::ChaCha8Rng::seed_from_u64(seed), f);
                let q = sample_pose(&mut rand_chacha::ChaCha8Rng::seed_from_u64(seed), f);
                assert_eq!(p, q);
                for (b, a) in &p.bones {
                    if let Some(l) = rom_of(b) {
                        for k in 0..3 {
                            assert!(
                                a[k] >= l[k][0] - 1e-9 && a[k] <= l[k][1] + 1e-9,
                                "{f:?} {b} {a:?}"
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn right_limits_mirror_left_limits() {
        let l = rom_of("upperarm01.L").unwrap();
        let r = rom_of("upperarm01.R").unwrap();
        assert_eq!(l[0], r[0]);
        assert_eq!(r[2], [-l[2][1], -l[2][0]]);
        assert!(rom_of("finger3-2.R").is_some());
        assert!(rom_of("jaw").is_none());
    }
}
