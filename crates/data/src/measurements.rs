//! The measurement catalog: every anthropometric measurement `bodymark measure` reports, with
//! its unit, the standard it follows, how bodymark takes it, the landmarks it reads and the
//! allowable error it is scored against (`bodymark eval --measurements`).
//!
//! Names are snake_case with `_l` / `_r` for the subject's left and right. Lengths are in
//! `mm`, areas in `m2`, volumes in `L`, masses in `kg`.
//!
//! Allowable errors: ISO 20685-1:2018 gives a maximum allowable error per kind of
//! measurement (4 mm for heights, small girths and breadths, 5 mm for segment lengths and
//! depths, 9 mm for large girths, 2 mm for head measurements); where the issue that asked for
//! these measurements named a per-measurement value (the ANSUR-based table of ISO 20685:2010:
//! stature 4 mm, chest girth 15 mm, hip girth 12 mm, neck girth 11 mm) that value is used.
//! Volumes, areas and the mass are scored relative to the true value.

/// What a measurement is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MeasurementKind {
    /// Vertical distance from the floor along the body's up axis.
    Height,
    /// Length of the tape-measure contour of a plane section.
    Girth,
    /// Straight distance across the body.
    Breadth,
    /// Front-to-back extent of a section.
    Depth,
    /// Length along the surface or along a chain of landmarks.
    Length,
    /// Enclosed volume.
    Volume,
    /// Surface area.
    Area,
    /// Mass estimated from the volume.
    Mass,
}

impl MeasurementKind {
    /// Lower-case name (`height`, `girth`, …).
    pub fn as_str(self) -> &'static str {
        match self {
            MeasurementKind::Height => "height",
            MeasurementKind::Girth => "girth",
            MeasurementKind::Breadth => "breadth",
            MeasurementKind::Depth => "depth",
            MeasurementKind::Length => "length",
            MeasurementKind::Volume => "volume",
            MeasurementKind::Area => "area",
            MeasurementKind::Mass => "mass",
        }
    }
}

/// How a measurement's error is judged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Tolerance {
    /// Absolute, in the measurement's unit (mm).
    Absolute(f64),
    /// Relative to the true value (0.01 = 1%).
    Relative(f64),
}

/// One entry of the measurement catalog.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeasurementDef {
    /// snake_case name, `_l`/`_r` for sides.
    pub name: &'static str,
    /// What it is.
    pub kind: MeasurementKind,
    /// Unit string: `mm`, `m2`, `L` or `kg`.
    pub unit: &'static str,
    /// The standard measurement it follows (ISO 8559-1:2017, ISO 7250-1:2017 or CAESAR name).
    pub standard: &'static str,
    /// How bodymark takes it.
    pub method: &'static str,
    /// The catalog landmarks it reads.
    pub landmarks: &'static [&'static str],
    /// Allowable error.
    pub tolerance: Tolerance,
    /// Where the allowable error comes from.
    pub tolerance_source: &'static str,
}

impl MeasurementDef {
    /// The `definition` string of a measurements file: standard, then method.
    pub fn definition(&self) -> String {
        format!("{}: {}", self.standard, self.method)
    }

    /// Whether an error `err` (measured − true) of a measurement whose true value is `truth`
    /// is within the allowable error.
    pub fn within(&self, err: f64, truth: f64) -> bool {
        match self.tolerance {
            Tolerance::Absolute(t) => err.abs() <= t,
            Tolerance::Relative(r) => err.abs() <= r * truth.abs(),
        }
    }
}

const H: &str = "ISO 20685-1:2018, heights: 4 mm";
const SG: &str = "ISO 20685-1:2018, small girths: 4 mm";
const LG: &str = "ISO 20685-1:2018, large girths: 9 mm";
const BR: &str = "ISO 20685-1:2018, breadths: 4 mm";
const DP: &str = "ISO 20685-1:2018, depths: 5 mm";
const SL: &str = "ISO 20685-1:2018, segment lengths: 5 mm";
const HD: &str = "ISO 20685-1:2018, head measurements including hair: 2 mm";
const T2010: &str = "ISO 20685:2010 table (as given in issue 15)";
const REL: &str = "bodymark: 1% of the true value (issue 15's acceptance for the volume)";
const REL2: &str = "bodymark: 2% of the true value";

macro_rules! m {
    ($name:expr, $kind:ident, $unit:expr, $std:expr, $method:expr, [$($lm:expr),*], $tol:expr, $src:expr) => {
        MeasurementDef {
            name: $name,
            kind: MeasurementKind::$kind,
            unit: $unit,
            standard: $std,
            method: $method,
            landmarks: &[$($lm),*],
            tolerance: $tol,
            tolerance_source: $src,
        }
    };
}

use Tolerance::{Absolute as A, Relative as R};

const HEIGHT: &str = "vertical distance along the body frame's up axis from the floor (the lowest point of the body) to the landmark level";

/// Every measurement, in report order.
pub const MEASUREMENTS: &[MeasurementDef] = &[
    m!("stature", Height, "mm", "ISO 7250-1:2017 4.1.2 stature", "highest point of the head segment above the floor, along the body frame's up axis", ["head_top"], A(4.0), T2010),
    m!("cervicale_height", Height, "mm", "ISO 8559-1:2017 cervical height", HEIGHT, ["neck_back"], A(4.0), H),
    m!("acromion_height", Height, "mm", "ISO 7250-1:2017 4.1.4 shoulder (acromial) height", "mean height of the two acromia above the floor", ["acromion_l", "acromion_r"], A(4.0), H),
    m!("chest_height", Height, "mm", "ISO 7250-1:2017 chest height (CAESAR: chest height at bust point)", "mean height of the nipples above the floor", ["nipple_l", "nipple_r"], A(4.0), H),
    m!("waist_height", Height, "mm", "ISO 8559-1:2017 waist height", "height above the floor of the natural waist: the level of the narrowest torso section within 2% of stature of the lateral waist points", ["waist_l", "waist_r"], A(4.0), H),
    m!("hip_height", Height, "mm", "ISO 8559-1:2017 hip height", "mean height of the two trochanteria above the floor", ["hip_l", "hip_r"], A(4.0), H),
    m!("crotch_height", Height, "mm", "ISO 7250-1:2017 4.1.7 crotch height (ISO 8559-1 inside leg length)", "height of the crotch point above the floor (where a hole patch lies at the crotch landmark, the patch's lowest point near the mid-line)", ["crotch"], A(4.0), H),
    m!("knee_height", Height, "mm", "ISO 8559-1:2017 knee height", "mean height of the two knee caps above the floor", ["knee_l", "knee_r"], A(4.0), H),
    m!("ankle_height", Height, "mm", "ISO 8559-1:2017 ankle height", "mean height of the two lateral malleoli above the floor", ["ankle_l", "ankle_r"], A(4.0), H),
    m!("neck_girth", Girth, "mm", "ISO 8559-1:2017 neck girth", "narrowest tape contour of the head-and-neck segment perpendicular to the neck axis (neck-base centre to the ears' midpoint), between 20% and 50% of the way up from the neck base (below the Adam's apple)", ["neck_front", "neck_back", "ear_l", "ear_r"], A(11.0), T2010),
    m!("neck_base_girth", Girth, "mm", "ISO 8559-1:2017 neck-base girth", "tape contour of the neck base in the plane through cervicale and jugulare containing the body's left axis, raised (2 mm steps, at most 3 cm; up to 6 cm, with a warning and half the confidence, when the neck landmarks sit low) until the tape goes round the neck alone (at most 1.35 times the neck girth) rather than over the shoulders", ["neck_front", "neck_back"], A(11.0), "as neck girth (ISO 20685:2010 table)"),
    m!("chest_girth", Girth, "mm", "ISO 8559-1:2017 chest girth", "horizontal tape contour of the torso just under the armpits (1% of stature below the axillae), arms excluded", ["axilla_l", "axilla_r"], A(15.0), T2010),
    m!("bust_girth", Girth, "mm", "ISO 8559-1:2017 bust girth", "horizontal tape contour of the torso at the bust points (nipples), arms excluded", ["nipple_l", "nipple_r"], A(9.0), LG),
    m!("under_bust_girth", Girth, "mm", "ISO 8559-1:2017 underbust girth", "horizontal tape contour of the torso 4% of stature (7 cm on 1.75 m) below the bust points, arms excluded", ["nipple_l", "nipple_r"], A(9.0), LG),
    m!("waist_girth", Girth, "mm", "ISO 8559-1:2017 waist girth", "narrowest horizontal tape contour of the torso within 2% of stature of the lateral waist points' level (the natural waist), arms and hands excluded", ["waist_l", "waist_r"], A(9.0), LG),
    m!("high_hip_girth", Girth, "mm", "ISO 8559-1:2017 high hip girth", "horizontal tape contour of torso and thighs halfway between the natural waist and the trochanters' level, arms and hands excluded", ["waist_l", "waist_r", "hip_l", "hip_r"], A(9.0), LG),
    m!("hip_girth", Girth, "mm", "ISO 8559-1:2017 hip girth", "greatest horizontal tape contour of torso and both thighs within 4% of stature of the trochanter level (the level of greatest buttock protrusion), arms and hands excluded", ["hip_l", "hip_r"], A(12.0), T2010),
    m!("thigh_girth_l", Girth, "mm", "ISO 8559-1:2017 thigh girth", "tape contour of the left thigh 3% of stature below the crotch level, perpendicular to the thigh's axis", ["crotch", "knee_l"], A(4.0), SG),
    m!("thigh_girth_r", Girth, "mm", "ISO 8559-1:2017 thigh girth", "tape contour of the right thigh 3% of stature below the crotch level, perpendicular to the thigh's axis", ["crotch", "knee_r"], A(4.0), SG),
    m!("mid_thigh_girth_l", Girth, "mm", "ISO 8559-1:2017 mid-thigh girth", "tape contour of the left thigh halfway between crotch level and knee, perpendicular to its axis", ["crotch", "knee_l"], A(4.0), SG),
    m!("mid_thigh_girth_r", Girth, "mm", "ISO 8559-1:2017 mid-thigh girth", "tape contour of the right thigh halfway between crotch level and knee, perpendicular to its axis", ["crotch", "knee_r"], A(4.0), SG),
    m!("knee_girth_l", Girth, "mm", "ISO 8559-1:2017 knee girth", "tape contour of the left leg through the knee joint (the centre of the thigh–shank boundary; the middle of knee cap and crease without one), perpendicular to the mean of the thigh and shank axes", ["knee_l", "knee_inner_l"], A(4.0), SG),
    m!("knee_girth_r", Girth, "mm", "ISO 8559-1:2017 knee girth", "tape contour of the right leg through the knee joint (the centre of the thigh–shank boundary; the middle of knee cap and crease without one), perpendicular to the mean of the thigh and shank axes", ["knee_r", "knee_inner_r"], A(4.0), SG),
    m!("calf_girth_l", Girth, "mm", "ISO 8559-1:2017 calf girth", "greatest tape contour of the left shank between 15% and 55% of the way from knee to ankle, perpendicular to its axis", ["knee_l", "ankle_l"], A(4.0), SG),
    m!("calf_girth_r", Girth, "mm", "ISO 8559-1:2017 calf girth", "greatest tape contour of the right shank between 15% and 55% of the way from knee to ankle, perpendicular to its axis", ["knee_r", "ankle_r"], A(4.0), SG),
    m!("ankle_girth_l", Girth, "mm", "ISO 8559-1:2017 ankle girth (minimum leg girth)", "smallest tape contour of the left shank between 10% and 45% of the way from ankle to knee, perpendicular to its axis", ["knee_l", "ankle_l"], A(4.0), SG),
    m!("ankle_girth_r", Girth, "mm", "ISO 8559-1:2017 ankle girth (minimum leg girth)", "smallest tape contour of the right shank between 10% and 45% of the way from ankle to knee, perpendicular to its axis", ["knee_r", "ankle_r"], A(4.0), SG),
    m!("upper_arm_girth_l", Girth, "mm", "ISO 8559-1:2017 upper arm girth", "tape contour of the left upper arm halfway between acromion and elbow, perpendicular to its axis", ["acromion_l", "elbow_l", "elbow_inner_l"], A(4.0), SG),
    m!("upper_arm_girth_r", Girth, "mm", "ISO 8559-1:2017 upper arm girth", "tape contour of the right upper arm halfway between acromion and elbow, perpendicular to its axis", ["acromion_r", "elbow_r", "elbow_inner_r"], A(4.0), SG),
    m!("elbow_girth_l", Girth, "mm", "ISO 8559-1:2017 elbow girth", "tape contour of the left arm through the elbow joint (the centre of the upper arm–forearm boundary; the middle of epicondyle and crease without one), perpendicular to the mean of the upper-arm and forearm axes", ["elbow_l", "elbow_inner_l"], A(4.0), SG),
    m!("elbow_girth_r", Girth, "mm", "ISO 8559-1:2017 elbow girth", "tape contour of the right arm through the elbow joint (the centre of the upper arm–forearm boundary; the middle of epicondyle and crease without one), perpendicular to the mean of the upper-arm and forearm axes", ["elbow_r", "elbow_inner_r"], A(4.0), SG),
    m!("forearm_girth_l", Girth, "mm", "ISO 7250-1:2017 forearm circumference (maximum)", "greatest tape contour of the left forearm between 10% and 45% of the way from elbow to wrist, perpendicular to its axis", ["elbow_l", "elbow_inner_l", "wrist_l"], A(4.0), SG),
    m!("forearm_girth_r", Girth, "mm", "ISO 7250-1:2017 forearm circumference (maximum)", "greatest tape contour of the right forearm between 10% and 45% of the way from elbow to wrist, perpendicular to its axis", ["elbow_r", "elbow_inner_r", "wrist_r"], A(4.0), SG),
    m!("wrist_girth_l", Girth, "mm", "ISO 8559-1:2017 wrist girth", "tape contour of the left forearm and hand through the wrist point, perpendicular to the forearm's axis", ["wrist_l"], A(4.0), SG),
    m!("wrist_girth_r", Girth, "mm", "ISO 8559-1:2017 wrist girth", "tape contour of the right forearm and hand through the wrist point, perpendicular to the forearm's axis", ["wrist_r"], A(4.0), SG),
    m!("head_girth", Girth, "mm", "ISO 8559-1:2017 head girth", "greatest tape contour of the head perpendicular to the head axis (neck-base centre to vertex), between the eyes' level and 30% of the way up to the vertex (above the brow ridges)", ["eye_l", "eye_r", "head_top", "neck_front", "neck_back"], A(2.0), HD),
    m!("shoulder_breadth", Breadth, "mm", "ISO 7250-1:2017 4.2.8 biacromial breadth", "straight distance between the two acromia", ["acromion_l", "acromion_r"], A(4.0), BR),
    m!("across_back", Breadth, "mm", "ISO 8559-1:2017 across back width", "back part of the horizontal tape contour of the torso and upper arms halfway between the armpit and acromion levels, between the armpit folds (the lateral positions of the axillae, or of the acromia where those are further in)", ["axilla_l", "axilla_r", "acromion_l", "acromion_r"], A(4.0), BR),
    m!("across_front", Breadth, "mm", "ISO 8559-1:2017 across front width", "front part of the horizontal tape contour of the torso and upper arms halfway between the armpit and acromion levels, between the armpit folds (the lateral positions of the axillae, or of the acromia where those are further in)", ["axilla_l", "axilla_r", "acromion_l", "acromion_r"], A(4.0), BR),
    m!("chest_depth", Depth, "mm", "ISO 7250-1:2017 4.1.9 chest depth", "front-to-back extent of the torso's horizontal section at the bust points", ["nipple_l", "nipple_r"], A(5.0), DP),
    m!("waist_depth", Depth, "mm", "ISO 8559-1:2017 waist depth (CAESAR waist depth)", "front-to-back extent of the torso's horizontal section at the natural waist", ["waist_l", "waist_r"], A(5.0), DP),
    m!("arm_length_l", Length, "mm", "ISO 8559-1:2017 arm length", "acromion to the middle of the elbow to the wrist point, straight segments, left arm", ["acromion_l", "elbow_l", "elbow_inner_l", "wrist_l"], A(5.0), SL),
    m!("arm_length_r", Length, "mm", "ISO 8559-1:2017 arm length", "acromion to the middle of the elbow to the wrist point, straight segments, right arm", ["acromion_r", "elbow_r", "elbow_inner_r", "wrist_r"], A(5.0), SL),
    m!("back_neck_to_waist", Length, "mm", "ISO 8559-1:2017 back waist length (cervicale to waist)", "taut tape over the back in the mid-sagittal plane through cervicale (the section's convex hull), from cervicale's level down to the natural waist", ["neck_back", "waist_l", "waist_r"], A(5.0), SL),
    m!("front_neck_to_waist", Length, "mm", "ISO 8559-1:2017 front waist length (jugulare to waist)", "taut tape over the front in the mid-sagittal plane through jugulare (the section's convex hull, over the bust), from jugulare's level down to the natural waist", ["neck_front", "waist_l", "waist_r"], A(5.0), SL),
    m!("crotch_length", Length, "mm", "ISO 8559-1:2017 crotch length (total)", "taut tape in the mid-sagittal plane through the crotch (the torso section's convex hull), from the front at the natural waist down through the crotch and up to the back at the natural waist", ["crotch", "waist_l", "waist_r"], A(5.0), SL),
    m!("body_volume", Volume, "L", "whole-body volume (CAESAR / plethysmography)", "volume of the closed surface, holes filled by a faired patch first", [], R(0.01), REL),
    m!("surface_area", Area, "m2", "body surface area", "area of the closed surface, holes filled by a faired patch first", [], R(0.01), REL),
    m!("volume_head", Volume, "L", "segment volume (head and neck)", "volume of the head segment, closed by caps over its boundaries", [], R(0.02), REL2),
    m!("volume_torso", Volume, "L", "segment volume (torso)", "volume of the torso segment, closed by caps over its boundaries", [], R(0.02), REL2),
    m!("volume_upper_arm_l", Volume, "L", "segment volume (left upper arm)", "volume of the segment, closed by caps over its boundaries", [], R(0.02), REL2),
    m!("volume_upper_arm_r", Volume, "L", "segment volume (right upper arm)", "volume of the segment, closed by caps over its boundaries", [], R(0.02), REL2),
    m!("volume_forearm_l", Volume, "L", "segment volume (left forearm)", "volume of the segment, closed by caps over its boundaries", [], R(0.02), REL2),
    m!("volume_forearm_r", Volume, "L", "segment volume (right forearm)", "volume of the segment, closed by caps over its boundaries", [], R(0.02), REL2),
    m!("volume_hand_l", Volume, "L", "segment volume (left hand)", "volume of the segment, closed by caps over its boundaries", [], R(0.02), REL2),
    m!("volume_hand_r", Volume, "L", "segment volume (right hand)", "volume of the segment, closed by caps over its boundaries", [], R(0.02), REL2),
    m!("volume_thigh_l", Volume, "L", "segment volume (left thigh)", "volume of the segment, closed by caps over its boundaries", [], R(0.02), REL2),
    m!("volume_thigh_r", Volume, "L", "segment volume (right thigh)", "volume of the segment, closed by caps over its boundaries", [], R(0.02), REL2),
    m!("volume_shank_l", Volume, "L", "segment volume (left shank)", "volume of the segment, closed by caps over its boundaries", [], R(0.02), REL2),
    m!("volume_shank_r", Volume, "L", "segment volume (right shank)", "volume of the segment, closed by caps over its boundaries", [], R(0.02), REL2),
    m!("volume_foot_l", Volume, "L", "segment volume (left foot)", "volume of the segment, closed by caps over its boundaries", [], R(0.02), REL2),
    m!("volume_foot_r", Volume, "L", "segment volume (right foot)", "volume of the segment, closed by caps over its boundaries", [], R(0.02), REL2),
    m!("mass", Mass, "kg", "body mass estimate", "body_volume times an assumed whole-body density of 1.01 kg/L (lean and fat tissue with the lungs' air; Krzywicki & Chinn 1967 report 1.01–1.10 for the tissue, less with the air)", [], R(0.01), REL),
];

/// The assumed whole-body density behind `mass`, kg/L.
pub const BODY_DENSITY_KG_PER_L: f64 = 1.01;

/// The catalog entry named `name`.
pub fn measurement(name: &str) -> Option<&'static MeasurementDef> {
    MEASUREMENTS.iter().find(|m| m.name == name)
}

/// The segment volume name of a `parts14` label (`volume_head`, …).
pub fn segment_volume_name(part14: usize) -> Option<&'static str> {
    let part = crate::catalog::PARTS14.get(part14)?;
    MEASUREMENTS
        .iter()
        .find(|m| m.name.strip_prefix("volume_") == Some(part))
        .map(|m| m.name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_snake_case_and_landmarks_exist() {
        let mut seen = std::collections::HashSet::new();
        for m in MEASUREMENTS {
            assert!(seen.insert(m.name), "{} twice", m.name);
            assert!(m
                .name
                .chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_'));
            assert!(["mm", "m2", "L", "kg"].contains(&m.unit), "{}", m.unit);
            for l in m.landmarks {
                assert!(crate::catalog::landmark(l).is_some(), "{}: {l}", m.name);
            }
            // sided names come in pairs
            if let Some(base) = m.name.strip_suffix("_l") {
                assert!(measurement(&format!("{base}_r")).is_some(), "{}", m.name);
            }
        }
        assert!(MEASUREMENTS.len() >= 40);
        for p in 0..14 {
            assert!(segment_volume_name(p).is_some(), "part {p}");
        }
        let s = measurement("stature").unwrap();
        assert!(s.within(3.9, 1700.0) && !s.within(-4.1, 1700.0));
        let v = measurement("body_volume").unwrap();
        assert!(v.within(0.6, 70.0) && !v.within(0.8, 70.0));
    }
}
