//! The landmark catalog and body-part label sets (`docs/landmarks.md`).
//!
//! `_l` / `_r` is always the **subject's own** left / right.

use crate::{Error, Result};

/// Which side of the body a landmark is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Side {
    /// On the mid-sagittal plane.
    Mid,
    /// Subject's left.
    Left,
    /// Subject's right.
    Right,
}

/// One landmark of the catalog.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LandmarkDef {
    /// The catalog name, e.g. `knee_l`.
    pub name: &'static str,
    /// Side of the body.
    pub side: Side,
    /// Definition in the standing reference posture.
    pub definition: &'static str,
    /// ISO 7250-1 / ISO 8559-1 / CAESAR name.
    pub iso: &'static str,
    /// The geometric rule by which the built-in `phds` detector moves its learned prediction
    /// onto the point this definition names (searched within a few cm, in the body frame and
    /// the landmark's own segments), or `None` where no rule is applied because none helped
    /// on held-out synthetic bodies and SHREC'07 (`reports/real/refinement.md`).
    pub refinement: Option<&'static str>,
}

impl LandmarkDef {
    /// The mirror landmark's name (`knee_l` ↔ `knee_r`), or `None` on the mid-line.
    pub fn mirror(&self) -> Option<&'static str> {
        mirror_name(self.name)
    }
    /// Index of this landmark in [`LANDMARKS`].
    pub fn index(&self) -> usize {
        landmark_index(self.name).expect("catalog entries are in the catalog")
    }
}

macro_rules! mid {
    ($n:literal, $d:literal, $iso:literal) => {
        mid!(@ $n, $d, $iso, None)
    };
    ($n:literal, $d:literal, $iso:literal, refine: $r:literal) => {
        mid!(@ $n, $d, $iso, Some($r))
    };
    (@ $n:literal, $d:literal, $iso:literal, $r:expr) => {
        LandmarkDef {
            name: $n,
            side: Side::Mid,
            definition: $d,
            iso: $iso,
            refinement: $r,
        }
    };
}
macro_rules! pair {
    ($l:literal, $r:literal, $d:literal, $iso:literal) => {
        pair!(@ $l, $r, $d, $iso, None)
    };
    ($l:literal, $r:literal, $d:literal, $iso:literal, refine: $f:literal) => {
        pair!(@ $l, $r, $d, $iso, Some($f))
    };
    (@ $l:literal, $r:literal, $d:literal, $iso:literal, $f:expr) => {
        [
            LandmarkDef {
                name: $l,
                side: Side::Left,
                definition: $d,
                iso: $iso,
                refinement: $f,
            },
            LandmarkDef {
                name: $r,
                side: Side::Right,
                definition: $d,
                iso: $iso,
                refinement: $f,
            },
        ]
    };
}

const fn flat(pairs: [[LandmarkDef; 2]; 18]) -> [LandmarkDef; 36] {
    let mut out = [pairs[0][0]; 36];
    let mut i = 0;
    while i < 18 {
        out[2 * i] = pairs[i][0];
        out[2 * i + 1] = pairs[i][1];
        i += 1;
    }
    out
}

const MID: [LandmarkDef; 8] = [
    mid!(
        "head_top",
        "highest point of the head in the mid-sagittal plane (vertex)",
        "Vertex"
    ),
    mid!(
        "nose_tip",
        "most anterior point of the nose (pronasale)",
        "Pronasale",
        refine: "most anterior point (body front) of the head within 1% of the body's geodesic diameter"
    ),
    mid!("mouth", "midpoint of the lip line (stomion)", "Stomion"),
    mid!(
        "chin",
        "lowest point of the chin in the mid-sagittal plane (menton)",
        "Menton / Gnathion"
    ),
    mid!(
        "neck_front",
        "jugular notch, top of the sternum (suprasternale)",
        "Suprasternale"
    ),
    mid!(
        "neck_back",
        "tip of the spinous process of the 7th cervical vertebra (cervicale)",
        "Cervicale"
    ),
    mid!("navel", "centre of the umbilicus (omphalion)", "Omphalion"),
    mid!(
        "crotch",
        "lowest point of the torso between the legs (crotch point)",
        "Crotch"
    ),
];

const PAIRS: [LandmarkDef; 36] = flat([
    pair!(
        "eye_l",
        "eye_r",
        "centre of the closed or open eye, on the surface (pupil point)",
        "Pupil / Ectocanthus proxy"
    ),
    pair!(
        "ear_l",
        "ear_r",
        "centre of the outer ear (tragion region, most lateral ear point)",
        "Tragion",
        refine: "most lateral point (body left/right) of the head within 2% of the body's geodesic diameter"
    ),
    pair!(
        "acromion_l",
        "acromion_r",
        "most lateral point of the top of the shoulder (acromion)",
        "Acromion"
    ),
    pair!(
        "axilla_l",
        "axilla_r",
        "apex of the armpit, highest point of the axillary hollow",
        "Axilla (anterior/posterior mid)"
    ),
    pair!(
        "nipple_l",
        "nipple_r",
        "centre of the nipple; on women the bust point",
        "Thelion / Bust point"
    ),
    pair!(
        "elbow_l",
        "elbow_r",
        "lateral epicondyle of the humerus, outside of the elbow (radiale region)",
        "Radiale / Humeral lateral epicondyle"
    ),
    pair!(
        "elbow_inner_l",
        "elbow_inner_r",
        "centre of the crease on the inside (anterior) of the elbow",
        "Cubital fossa"
    ),
    pair!(
        "wrist_l",
        "wrist_r",
        "radial styloid, thumb side of the wrist (stylion)",
        "Stylion / Radial styloid"
    ),
    pair!(
        "knuckle_l",
        "knuckle_r",
        "back of the hand over the head of the 3rd metacarpal (proximal phalanx base)",
        "Metacarpale III"
    ),
    pair!(
        "fingertip_l",
        "fingertip_r",
        "tip of the middle finger (dactylion)",
        "Dactylion"
    ),
    pair!(
        "waist_l",
        "waist_r",
        "side of the natural waist, narrowest level of the torso, on the lateral midline",
        "Waist, lateral"
    ),
    pair!(
        "iliocristale_l",
        "iliocristale_r",
        "highest palpable point of the iliac crest, on the lateral midline",
        "Iliocristale"
    ),
    pair!(
        "hip_l",
        "hip_r",
        "most lateral point of the greater trochanter (trochanterion)",
        "Trochanterion"
    ),
    pair!(
        "knee_l",
        "knee_r",
        "centre of the front of the knee cap (patella)",
        "Mid-patella"
    ),
    pair!(
        "knee_inner_l",
        "knee_inner_r",
        "centre of the back of the knee, the knee crease behind the knee cap (popliteal fossa), \
         the inside of the knee's bend as elbow_inner is of the elbow's",
        "Knee crease, posterior (popliteal)"
    ),
    pair!(
        "ankle_l",
        "ankle_r",
        "most lateral point of the lateral malleolus",
        "Lateral malleolus"
    ),
    pair!(
        "heel_l",
        "heel_r",
        "most posterior point of the heel (calcaneus)",
        "Calcaneus, posterior"
    ),
    pair!(
        "toe_l",
        "toe_r",
        "tip of the big toe (hallux, acropodion)",
        "Acropodion",
        refine: "most anterior point (body front) of the foot within 1% of the body's geodesic diameter; where a hole cut the toes off the foot, the front of that piece along the foot's axis (within 4%)"
    ),
]);

const fn concat<const A: usize, const B: usize>(
    a: [LandmarkDef; A],
    b: [LandmarkDef; B],
) -> [LandmarkDef; 44] {
    let mut out = [a[0]; 44];
    let mut i = 0;
    while i < A {
        out[i] = a[i];
        i += 1;
    }
    let mut j = 0;
    while j < B {
        out[A + j] = b[j];
        j += 1;
    }
    out
}

/// All 44 landmarks: the 8 mid-line ones first, then the 18 pairs as (left, right).
pub const LANDMARKS: [LandmarkDef; 44] = concat(MID, PAIRS);

/// The names of the named landmark sets, for help texts.
pub const SET_NAMES: [&str; 4] = ["all", "seed17", "seed16", "seed8"];

const SEED17: [&str; 17] = [
    "head_top",
    "nose_tip",
    "neck_back",
    "navel",
    "crotch",
    "acromion_l",
    "acromion_r",
    "elbow_l",
    "elbow_r",
    "wrist_l",
    "wrist_r",
    "knee_l",
    "knee_r",
    "heel_l",
    "heel_r",
    "toe_l",
    "toe_r",
];
const SEED16: [&str; 16] = [
    "knuckle_l",
    "knuckle_r",
    "elbow_l",
    "elbow_r",
    "acromion_l",
    "acromion_r",
    "iliocristale_l",
    "iliocristale_r",
    "hip_l",
    "hip_r",
    "knee_l",
    "knee_r",
    "heel_l",
    "heel_r",
    "toe_l",
    "toe_r",
];
const SEED8: [&str; 8] = [
    "head_top",
    "crotch",
    "fingertip_l",
    "fingertip_r",
    "elbow_l",
    "elbow_r",
    "heel_l",
    "heel_r",
];

/// The name a CAESAR `.lnd` file gives the landmark (`acromion_l` → `Lt. Acromion`), where
/// the CAESAR survey's 73 landmarks have one that means the same point (Blackwell et al.
/// 2002, CAESAR final report vol. II); `None` for the others (head top, nose, chin, eyes,
/// axillae, elbow creases, knuckles, waist, navel, knee caps, toes).
pub fn caesar_name(name: &str) -> Option<&'static str> {
    Some(match name {
        "neck_front" => "Suprasternale",
        "neck_back" => "Cervicale",
        "crotch" => "Crotch",
        "ear_l" => "Lt. Tragion",
        "ear_r" => "Rt. Tragion",
        "acromion_l" => "Lt. Acromion",
        "acromion_r" => "Rt. Acromion",
        "nipple_l" => "Lt. Thelion/Bustpoint",
        "nipple_r" => "Rt. Thelion/Bustpoint",
        "elbow_l" => "Lt. Humeral Lateral Epicn",
        "elbow_r" => "Rt. Humeral Lateral Epicn",
        "wrist_l" => "Lt. Radial Styloid",
        "wrist_r" => "Rt. Radial Styloid",
        "fingertip_l" => "Lt. Dactylion",
        "fingertip_r" => "Rt. Dactylion",
        "iliocristale_l" => "Lt. Iliocristale",
        "iliocristale_r" => "Rt. Iliocristale",
        "hip_l" => "Lt. Trochanterion",
        "hip_r" => "Rt. Trochanterion",
        "knee_inner_l" => "Lt. Knee Crease",
        "knee_inner_r" => "Rt. Knee Crease",
        "ankle_l" => "Lt. Lateral Malleolus",
        "ankle_r" => "Rt. Lateral Malleolus",
        "heel_l" => "Lt. Calcaneous, Post.",
        "heel_r" => "Rt. Calcaneous, Post.",
        _ => return None,
    })
}

/// The outward surface normal at each landmark in the body frame (`[left, front, up]`, unit),
/// in the standing reference posture: the mean over 20 synthetic standing bodies
/// (`bodymark synth --seed 901 --poses standing`) of the normals within 2 cm of the
/// ground-truth point. The arm landmarks vary with the arm's pose (their normals agree to
/// 0.5–0.75 across the bodies, the others to 0.87–1). `detect` uses it to tell which
/// landmarks a single-view scan cannot have seen.
pub fn canonical_normal(name: &str) -> Option<[f64; 3]> {
    Some(match name {
        "head_top" => [0.01, 0.03, 1.00],
        "nose_tip" => [0.00, 0.82, -0.57],
        "mouth" => [-0.01, 0.75, -0.67],
        "chin" => [-0.01, 0.63, -0.78],
        "neck_front" => [0.00, 0.99, 0.12],
        "neck_back" => [0.01, -0.90, 0.44],
        "navel" => [-0.01, 1.00, 0.09],
        "crotch" => [-0.03, -0.21, -0.98],
        "eye_l" => [0.22, 0.96, -0.18],
        "eye_r" => [-0.23, 0.96, -0.17],
        "ear_l" => [0.96, 0.13, -0.25],
        "ear_r" => [-0.97, 0.12, -0.22],
        "acromion_l" => [0.43, 0.09, 0.90],
        "acromion_r" => [-0.44, 0.10, 0.89],
        "axilla_l" => [0.52, 0.53, -0.67],
        "axilla_r" => [-0.63, 0.65, -0.43],
        "nipple_l" => [0.40, 0.91, 0.04],
        "nipple_r" => [-0.42, 0.91, 0.04],
        "elbow_l" => [0.89, -0.42, 0.20],
        "elbow_r" => [-0.92, -0.34, 0.19],
        "elbow_inner_l" => [-0.34, 0.82, 0.47],
        "elbow_inner_r" => [0.27, 0.84, 0.46],
        "wrist_l" => [-0.92, 0.24, 0.30],
        "wrist_r" => [0.92, 0.14, 0.38],
        "knuckle_l" => [0.80, 0.52, 0.30],
        "knuckle_r" => [-0.74, 0.61, 0.30],
        "fingertip_l" => [0.37, 0.77, -0.53],
        "fingertip_r" => [-0.34, 0.87, -0.35],
        "waist_l" => [0.98, 0.12, 0.15],
        "waist_r" => [-0.99, 0.09, 0.14],
        "iliocristale_l" => [0.96, 0.11, 0.27],
        "iliocristale_r" => [-0.97, 0.10, 0.20],
        "hip_l" => [0.97, 0.22, 0.13],
        "hip_r" => [-0.96, 0.24, 0.17],
        "knee_l" => [0.33, 0.93, -0.13],
        "knee_r" => [-0.34, 0.93, -0.15],
        "knee_inner_l" => [0.09, -0.99, 0.09],
        "knee_inner_r" => [-0.09, -0.99, 0.11],
        "ankle_l" => [0.96, -0.28, 0.02],
        "ankle_r" => [-0.96, -0.27, 0.02],
        "heel_l" => [-0.05, -0.96, -0.28],
        "heel_r" => [0.06, -0.96, -0.28],
        "toe_l" => [-0.11, 0.86, 0.49],
        "toe_r" => [0.10, 0.88, 0.47],
        _ => return None,
    })
}

/// Look a landmark up by name.
pub fn landmark(name: &str) -> Option<&'static LandmarkDef> {
    LANDMARKS.iter().find(|d| d.name == name)
}

/// Index of a landmark in [`LANDMARKS`].
pub fn landmark_index(name: &str) -> Option<usize> {
    LANDMARKS.iter().position(|d| d.name == name)
}

/// The mirror name of a landmark or part (`x_l` ↔ `x_r`); `None` when it has no side.
pub fn mirror_name(name: &str) -> Option<&'static str> {
    let other = if let Some(stem) = name.strip_suffix("_l") {
        format!("{stem}_r")
    } else if let Some(stem) = name.strip_suffix("_r") {
        format!("{stem}_l")
    } else {
        return None;
    };
    LANDMARKS
        .iter()
        .map(|d| d.name)
        .chain(PARTS14)
        .find(|n| *n == other)
}

fn closest_name<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> String {
    let best = candidates
        .into_iter()
        .map(|c| (levenshtein(name, c), c))
        .min_by_key(|(d, _)| *d);
    match best {
        Some((d, c)) if d <= 3 => format!("; did you mean '{c}'?"),
        _ => String::new(),
    }
}

fn levenshtein(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            cur[j + 1] = (prev[j] + usize::from(ca != *cb))
                .min(prev[j + 1] + 1)
                .min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// Check a landmark name against the catalog.
///
/// # Errors
/// [`Error::UnknownName`] naming `context` and suggesting the closest catalog name.
pub fn check_landmark(name: &str, context: &str) -> Result<&'static LandmarkDef> {
    landmark(name).ok_or_else(|| Error::UnknownName {
        context: context.to_string(),
        kind: "landmark",
        name: name.to_string(),
        hint: closest_name(name, LANDMARKS.iter().map(|d| d.name)),
    })
}

/// Resolve a landmark set: a set name (`all`, `seed17`, `seed16`, `seed8`) or a comma-separated
/// list of catalog names. The result is in catalog order, without duplicates.
///
/// # Errors
/// [`Error::UnknownName`] for an unknown set or landmark name.
pub fn landmark_set(spec: &str) -> Result<Vec<&'static str>> {
    let names: Vec<&'static str> = match spec.trim() {
        "all" => LANDMARKS.iter().map(|d| d.name).collect(),
        "seed17" => SEED17.to_vec(),
        "seed16" => SEED16.to_vec(),
        "seed8" => SEED8.to_vec(),
        list => {
            let mut v = Vec::new();
            for n in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
                let def = landmark(n).ok_or_else(|| Error::UnknownName {
                    context: "--landmarks".to_string(),
                    kind: if list.contains(',') {
                        "landmark"
                    } else {
                        "landmark set or landmark"
                    },
                    name: n.to_string(),
                    hint: closest_name(
                        n,
                        SET_NAMES
                            .iter()
                            .copied()
                            .chain(LANDMARKS.iter().map(|d| d.name)),
                    ),
                })?;
                v.push(def.name);
            }
            if v.is_empty() {
                return Err(Error::UnknownName {
                    context: "--landmarks".to_string(),
                    kind: "landmark set",
                    name: spec.to_string(),
                    hint: format!("; use one of {} or a list", SET_NAMES.join(", ")),
                });
            }
            v
        }
    };
    let mut idx: Vec<usize> = names.iter().filter_map(|n| landmark_index(n)).collect();
    idx.sort_unstable();
    idx.dedup();
    Ok(idx.into_iter().map(|i| LANDMARKS[i].name).collect())
}

/// Paper 000's eight symmetric segmentation labels (left and right share a label).
pub const PARTS8: [&str; 8] = [
    "head",
    "torso",
    "upper_arm",
    "forearm",
    "hand",
    "thigh",
    "shank",
    "foot",
];

/// The 14 segments after left/right splitting.
pub const PARTS14: [&str; 14] = [
    "head",
    "torso",
    "upper_arm_l",
    "upper_arm_r",
    "forearm_l",
    "forearm_r",
    "hand_l",
    "hand_r",
    "thigh_l",
    "thigh_r",
    "shank_l",
    "shank_r",
    "foot_l",
    "foot_r",
];

/// The 17 finer parts (the synthetic-body spec's skinning-weight groups).
pub const PARTS17: [&str; 17] = [
    "head",
    "neck",
    "chest",
    "abdomen",
    "pelvis",
    "upper_arm_l",
    "upper_arm_r",
    "forearm_l",
    "forearm_r",
    "hand_l",
    "hand_r",
    "thigh_l",
    "thigh_r",
    "shank_l",
    "shank_r",
    "foot_l",
    "foot_r",
];

/// The `parts8` label of a `parts14` label (index into [`PARTS8`]).
pub fn parts14_to_parts8(i14: usize) -> usize {
    match i14 {
        0 => 0,
        1 => 1,
        i => 2 + (i - 2) / 2,
    }
}

/// The `parts14` label of a `parts17` label (index into [`PARTS14`]): neck joins the head,
/// chest, abdomen and pelvis form the torso.
pub fn parts17_to_parts14(i17: usize) -> usize {
    match i17 {
        0 | 1 => 0,
        2..=4 => 1,
        i => i - 3,
    }
}

/// The mirror label of a `parts14` label (`hand_l` ↔ `hand_r`).
pub fn parts14_mirror(i14: usize) -> usize {
    match i14 {
        0 | 1 => i14,
        i if i % 2 == 0 => i + 1,
        i => i - 1,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_landmark_has_a_unit_canonical_normal_mirrored_across_sides() {
        for d in &LANDMARKS {
            let n = canonical_normal(d.name).unwrap_or_else(|| panic!("{}", d.name));
            let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            assert!((len - 1.0).abs() < 0.02, "{}: {len}", d.name);
            if let Some(m) = d.mirror() {
                let k = canonical_normal(m).unwrap();
                // The mirror's left component has the other sign (arms vary more).
                assert!(n[0] * k[0] <= 0.05, "{} / {m}", d.name);
            }
        }
    }

    #[test]
    fn catalog_counts_and_mirrors() {
        assert_eq!(LANDMARKS.len(), 44);
        let mid = LANDMARKS.iter().filter(|d| d.side == Side::Mid).count();
        assert_eq!(mid, 8);
        for d in &LANDMARKS {
            match d.side {
                Side::Mid => assert!(d.mirror().is_none()),
                _ => {
                    let m = landmark(d.mirror().unwrap()).unwrap();
                    assert_eq!(m.mirror(), Some(d.name));
                    assert_ne!(m.side, d.side);
                }
            }
        }
        let mut names: Vec<_> = LANDMARKS.iter().map(|d| d.name).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), 44);
    }

    #[test]
    fn sets_resolve() {
        assert_eq!(landmark_set("all").unwrap().len(), 44);
        assert_eq!(landmark_set("seed17").unwrap().len(), 17);
        assert_eq!(landmark_set("seed16").unwrap().len(), 16);
        assert_eq!(landmark_set("seed8").unwrap().len(), 8);
        assert_eq!(
            landmark_set("knee_r, head_top,knee_r").unwrap(),
            vec!["head_top", "knee_r"]
        );
        let e = landmark_set("seed71").unwrap_err().to_string();
        assert!(e.contains("did you mean 'seed17'"), "{e}");
        let e = landmark_set("knee_l,kne_r").unwrap_err().to_string();
        assert!(e.contains("'kne_r'") && e.contains("knee_r"), "{e}");
    }

    #[test]
    fn part_maps() {
        assert_eq!(PARTS8[parts14_to_parts8(7)], "hand");
        assert_eq!(PARTS14[parts17_to_parts14(1)], "head");
        assert_eq!(PARTS14[parts17_to_parts14(3)], "torso");
        for (i, name) in PARTS17.iter().enumerate().skip(5) {
            assert_eq!(*name, PARTS14[parts17_to_parts14(i)]);
        }
        for (i, name) in PARTS14.iter().enumerate() {
            let m = parts14_mirror(i);
            assert_eq!(parts14_mirror(m), i);
            assert_eq!(parts14_to_parts8(m), parts14_to_parts8(i));
            if i >= 2 {
                assert_eq!(mirror_name(name), Some(PARTS14[m]));
            }
        }
    }
}
