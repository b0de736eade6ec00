//! Per-vertex body parts from the skinning weights (SPEC §5.1, "finer parts"): each vertex
//! takes the part whose bones carry most of its weight. The topology is fixed, so the labels
//! are the same for every body and pose.

use crate::rig::Rig;
use crate::skinning::SkinWeights;
use bodymark_data::catalog::{parts14_to_parts8, parts17_to_parts14, PARTS17};

/// The `parts17` part of a bone (index into [`PARTS17`]), or `None` for bones outside every
/// part (none in the default rig).
///
/// Groups: head = `head` and all its descendants; neck = `neck01-03`; chest = `spine01-02`,
/// breasts, clavicles; abdomen = `spine03-04`; pelvis = `spine05`, `root`, `pelvis.*`;
/// upper arm = `shoulder01`, `upperarm01-02`; forearm = `lowerarm01-02`; hand = wrist,
/// metacarpals, fingers; thigh = `upperleg01-02`; shank = `lowerleg01-02`; foot = foot, toes.
pub fn bone_part(rig: &Rig, bone: usize) -> Option<usize> {
    let name = rig.bones[bone].name.as_str();
    // head and every descendant of it (eyes, jaw, tongue, face bones)
    let mut j = Some(bone);
    while let Some(k) = j {
        if rig.bones[k].name == "head" {
            return Some(0);
        }
        j = rig.bones[k].parent;
    }
    let side = if name.ends_with(".L") {
        Some(0)
    } else if name.ends_with(".R") {
        Some(1)
    } else {
        None
    };
    let sided = |base: usize| side.map(|s| base + s);
    let stem = name.trim_end_matches(".L").trim_end_matches(".R");
    match stem {
        s if s.starts_with("neck") => Some(1),
        "spine01" | "spine02" | "breast" | "clavicle" => Some(2),
        "spine03" | "spine04" => Some(3),
        "spine05" | "root" | "pelvis" => Some(4),
        s if s.starts_with("shoulder01") || s.starts_with("upperarm") => sided(5),
        s if s.starts_with("lowerarm") => sided(7),
        s if s.starts_with("wrist") || s.starts_with("metacarpal") || s.starts_with("finger") => {
            sided(9)
        }
        s if s.starts_with("upperleg") => sided(11),
        s if s.starts_with("lowerleg") => sided(13),
        s if s.starts_with("foot") || s.starts_with("toe") => sided(15),
        _ => None,
    }
}

/// `parts17` label of every row of `weights`: argmax over parts of the summed weights (ties
/// go to the lower part index; rows without weight get −1).
pub fn parts17_labels(rig: &Rig, weights: &SkinWeights) -> Vec<i32> {
    let part: Vec<Option<usize>> = (0..rig.len()).map(|j| bone_part(rig, j)).collect();
    (0..weights.vertex_count())
        .map(|v| {
            let mut acc = [0.0f64; 17];
            for (j, w) in weights.row(v) {
                if let Some(p) = part[j] {
                    acc[p] += w;
                }
            }
            let (best, w) =
                acc.iter().enumerate().fold(
                    (0, 0.0),
                    |(bi, bw), (i, &w)| if w > bw { (i, w) } else { (bi, bw) },
                );
            if w > 0.0 {
                best as i32
            } else {
                -1
            }
        })
        .collect()
}

/// Map `parts17` labels to `parts14` (neck joins the head; chest, abdomen and pelvis form the
/// torso). −1 stays −1.
pub fn to_parts14(p17: &[i32]) -> Vec<i32> {
    p17.iter()
        .map(|&l| {
            if l < 0 {
                -1
            } else {
                parts17_to_parts14(l as usize) as i32
            }
        })
        .collect()
}

/// Map `parts14` labels to the symmetric `parts8`. −1 stays −1.
pub fn to_parts8(p14: &[i32]) -> Vec<i32> {
    p14.iter()
        .map(|&l| {
            if l < 0 {
                -1
            } else {
                parts14_to_parts8(l as usize) as i32
            }
        })
        .collect()
}

/// The part names of [`PARTS17`] as owned strings (for `.parts.json`).
pub fn names17() -> Vec<String> {
    PARTS17.iter().map(|s| s.to_string()).collect()
}
