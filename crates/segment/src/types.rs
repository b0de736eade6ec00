//! The results of segmentation and alignment: body frame, skeleton, confidence, warnings.

use bodymark_mesh::{DMat3, DVec3, Mesh};
use serde::{Deserialize, Serialize};
use std::fmt;

/// A right-handed body frame: `up` (feet → head), `front` (the way the subject faces) and the
/// subject's own `left = up × front`, with an origin on the body.
///
/// All vectors are unit length and mutually orthogonal, in the coordinates and units of the
/// mesh that was segmented.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BodyFrame {
    /// Unit up direction (waist → chest, feet → head in a standing pose).
    pub up: DVec3,
    /// Unit front direction (where the subject faces).
    pub front: DVec3,
    /// Unit subject's left, `up × front`.
    pub left: DVec3,
    /// Origin: the middle of the two hip skeleton points (paper 000's `P'_1`), or the surface
    /// centroid when there are no hips.
    pub origin: DVec3,
}

impl BodyFrame {
    /// A frame from `up` and a `front` guess (made orthogonal to `up`), with `left = up × front`.
    /// Returns `None` when either is zero or they are parallel.
    pub fn from_up_front(up: DVec3, front: DVec3, origin: DVec3) -> Option<BodyFrame> {
        let up = up.try_normalize()?;
        let front = (front - up * front.dot(up)).try_normalize()?;
        let left = up.cross(front);
        Some(BodyFrame {
            up,
            front,
            left,
            origin,
        })
    }

    /// The rotation `R` and translation `t` of `p ↦ R·p + t` that moves the body into its own
    /// frame with the common axis convention of `bodymark render` and `bodymark align`:
    /// **+X = subject's left, −Y = front, +Z = up**, origin at [`BodyFrame::origin`].
    pub fn aligning_transform(&self) -> (DMat3, DVec3) {
        // Rows of R are the new axes written in the old coordinates.
        let r = DMat3::from_cols(self.left, -self.front, self.up).transpose();
        (r, -(r * self.origin))
    }

    /// `p` in frame coordinates (see [`BodyFrame::aligning_transform`]).
    pub fn to_frame(&self, p: DVec3) -> DVec3 {
        let (r, t) = self.aligning_transform();
        r * p + t
    }

    /// Angle in degrees between this frame's `up` and another direction.
    pub fn up_error_deg(&self, true_up: DVec3) -> f64 {
        angle_deg(self.up, true_up)
    }

    /// Angle in degrees between this frame's `front` and another direction.
    pub fn front_error_deg(&self, true_front: DVec3) -> f64 {
        angle_deg(self.front, true_front)
    }
}

/// Angle between two vectors in degrees (0 … 180; 180 for a zero vector).
pub fn angle_deg(a: DVec3, b: DVec3) -> f64 {
    match (a.try_normalize(), b.try_normalize()) {
        (Some(a), Some(b)) => a.dot(b).clamp(-1.0, 1.0).acos().to_degrees(),
        _ => 180.0,
    }
}

/// A skeleton point (paper 000 §3.2): the centre of a boundary curve between two segments, a
/// leaf extension (the farthest vertex of a leaf segment from its boundary), or a torso point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SkeletonJoint {
    /// Name: `neck`, `shoulder_l`, `elbow_l`, `wrist_l`, `hip_l`, `knee_l`, `ankle_l` (and
    /// `_r`) for boundary centres; `head_tip`, `hand_tip_l/r`, `foot_tip_l/r` for leaf
    /// extensions; `chest` (`P0`) and `waist` (`P1`) on the torso.
    pub name: String,
    /// Position, in mesh coordinates.
    pub position: DVec3,
}

/// The kinematic skeleton extracted from the segments.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Skeleton {
    /// The joints found (missing segments mean missing joints).
    pub joints: Vec<SkeletonJoint>,
    /// Bones as pairs of joint names.
    pub bones: Vec<(String, String)>,
}

impl Skeleton {
    /// Position of a named joint.
    pub fn joint(&self, name: &str) -> Option<DVec3> {
        self.joints
            .iter()
            .find(|j| j.name == name)
            .map(|j| j.position)
    }
}

/// How much to trust the result, each in `0 … 1`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Confidence {
    /// Segmentation: area-weighted classifier probability of the final labels, lowered for
    /// structural problems (missing, merged or extra segments).
    pub segmentation: f64,
    /// Body frame and left/right: from the agreement of the two feet, the extremity typing
    /// margin and the completeness of the leg chains.
    pub frame: f64,
}

/// Something the caller should know about a result. Every warning is also a sentence
/// (`Display`) that says what was seen and what it means.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Warning {
    /// The shape does not look like a human body (wrong number of extremities or segments).
    NotABody {
        /// Why.
        reason: String,
    },
    /// No foot segment was found, so front and left/right cannot come from the feet.
    NoFeet,
    /// Only one foot segment was found; the frame rests on it alone.
    OneFoot,
    /// The two feet point in directions that disagree by more than the tolerance.
    FeetDisagree {
        /// Angle between the two straightened feet, degrees.
        angle_deg: f64,
    },
    /// Two limbs of the same kind were found as one segment (e.g. legs touching).
    MergedLimbs {
        /// The `parts8` name of the segment.
        part: String,
    },
    /// The surface has handles: two body parts are fused into one surface (an arm grown onto
    /// the torso, legs joined by a bridge, a hand touching the body in the scan).
    JoinedLimbs {
        /// Number of handles (genus of the working mesh after its holes were capped).
        handles: usize,
        /// `parts14` segments that touch although they are not neighbours on a body
        /// (`a–b`), where the fusion most likely is; may be empty.
        contacts: Vec<String>,
    },
    /// More segments of one label than a body has (after clean-up).
    TooManyComponents {
        /// The `parts8` name.
        part: String,
        /// How many were found.
        count: usize,
    },
    /// Fewer segments of one label than a body has.
    MissingPart {
        /// The `parts8` name.
        part: String,
        /// How many were found.
        found: usize,
        /// How many were expected.
        expected: usize,
    },
    /// Two segments touch that are not neighbours in a body (e.g. hand on torso).
    ImplausibleAdjacency {
        /// `parts8` name of one.
        a: String,
        /// `parts8` name of the other.
        b: String,
    },
    /// Much of the surface was classified with a small margin.
    LowMargin {
        /// Fraction of the area whose top-two class probabilities differ by less than 0.2.
        fraction: f64,
    },
    /// The mesh has several components: the largest was segmented with the pieces that could
    /// be joined onto it across scanner holes ([`crate::bridge`]); the others took the label
    /// of the nearest body surface.
    SeveralComponents {
        /// Number of components.
        count: usize,
        /// Pieces joined onto the largest component across gaps.
        #[serde(default)]
        joined: usize,
        /// Area outside the segmented (largest and joined) components, as a fraction of the
        /// total.
        other_area_fraction: f64,
    },
    /// The extremities (head, hands, feet) could not be told apart with confidence.
    AmbiguousExtremities {
        /// Details.
        reason: String,
    },
    /// Spike vertices (far off the surface their neighbours span) were moved back to the
    /// median of their neighbours before segmenting.
    Spikes {
        /// How many.
        #[serde(default)]
        count: usize,
        /// How far the farthest stood from its neighbours (mesh units).
        #[serde(default)]
        max_offset: f64,
    },
    /// The legs join far below the crotch ([`crate::garments::legs_join`]): a skirt, a dress
    /// or a long coat joins them, or they are pressed together.
    JoinedLegs {
        /// Where they join, as a share of the geodesic distance from the feet to the head.
        split: f64,
    },
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Warning::NotABody { reason } => {
                write!(f, "this does not look like a human body ({reason}); the segmentation and frame are unreliable")
            }
            Warning::NoFeet => write!(
                f,
                "no feet found: front and left/right cannot be taken from the feet; the frame is a low-confidence guess"
            ),
            Warning::OneFoot => write!(
                f,
                "only one foot found: the front direction rests on that foot alone"
            ),
            Warning::FeetDisagree { angle_deg } => write!(
                f,
                "the two feet point {angle_deg:.0}° apart after straightening the legs: front and left/right may be wrong"
            ),
            Warning::MergedLimbs { part } => write!(
                f,
                "two {part} segments were merged into one (limbs touching?); they were split along the geodesic midline"
            ),
            Warning::JoinedLimbs { handles, contacts } => write!(
                f,
                "the surface has {handles} handle(s): two body parts are joined into one surface{} (limbs fused to each other or to the torso); segments and left/right near the join are doubtful",
                if contacts.is_empty() {
                    String::new()
                } else {
                    format!(" ({})", contacts.join(", "))
                }
            ),
            Warning::TooManyComponents { part, count } => write!(
                f,
                "{count} separate {part} segments remain after clean-up; a body has fewer"
            ),
            Warning::MissingPart {
                part,
                found,
                expected,
            } => write!(
                f,
                "found {found} {part} segment(s), expected {expected} (missing from the scan, or merged into a neighbour)"
            ),
            Warning::ImplausibleAdjacency { a, b } => write!(
                f,
                "a {a} segment touches a {b} segment, which are not neighbours on a body (contact, or a classification error)"
            ),
            Warning::LowMargin { fraction } => write!(
                f,
                "{:.0}% of the surface was classified with a small margin",
                fraction * 100.0
            ),
            Warning::SeveralComponents {
                count,
                joined,
                other_area_fraction,
            } => {
                write!(f, "the mesh has {count} components; ")?;
                if *joined > 0 {
                    write!(
                        f,
                        "the largest was segmented with {joined} piece(s) joined onto it across scanner holes"
                    )?;
                } else {
                    write!(f, "only the largest was segmented")?;
                }
                write!(
                    f,
                    " ({:.1}% of the area is elsewhere and took the nearest label)",
                    other_area_fraction * 100.0
                )
            }
            Warning::AmbiguousExtremities { reason } => {
                write!(f, "head, hands and feet could not be told apart with confidence ({reason})")
            }
            Warning::Spikes { count, max_offset } => write!(
                f,
                "{count} spike vertex(es) (up to {max_offset:.4} off the surface) were moved back to their neighbours before segmenting"
            ),
            Warning::JoinedLegs { split } => write!(
                f,
                "the legs join only {:.0}% of the way from the feet to the head (a bare body's crotch is at about 50%): a skirt, a dress or a long coat joins them, or they are pressed together; the crotch, the hips and the inner legs are the garment's, not the body's",
                split * 100.0
            ),
        }
    }
}

/// Wall time of one stage, seconds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Timing {
    /// Stage name (`working mesh`, `eigenpairs`, `features`, `classifier`, `mrf`, `clean-up`,
    /// `skeleton and frame`, `transfer`).
    pub stage: String,
    /// Seconds.
    pub seconds: f64,
}

/// The segmentation at the working resolution (what the classifier and MRF saw).
#[derive(Debug, Clone)]
pub struct WorkingSegmentation {
    /// The working mesh (the largest component, simplified or subdivided to about
    /// [`crate::SegmentOptions::working_vertices`], in input coordinates).
    pub mesh: Mesh,
    /// For each working vertex, the input vertex at the same position, when there is one
    /// (simplification keeps a subset of the input's vertices; subdivision adds new ones).
    pub input_vertex: Vec<Option<u32>>,
    /// `parts14` label per working vertex (index into `catalog::PARTS14`, `-1` = none).
    pub parts14: Vec<i32>,
    /// `parts8` label per working vertex.
    pub parts8: Vec<i32>,
    /// Classifier probabilities of the 8 labels per working vertex (before smoothing).
    pub probabilities: Vec<[f32; 8]>,
    /// Laplace–Beltrami eigenpairs of [`WorkingSegmentation::mesh`] (cotangent Laplacian and
    /// lumped mass in the mesh's units, `M`-orthonormal, ascending, as
    /// `bodymark_spectral::LaplaceBeltrami::new(&mesh)` gives them): the first
    /// [`crate::SegmentOptions::keep_eigenpairs`] pairs, `None` when that is 0. Put them into
    /// a `LaplaceBeltrami` of the same mesh with `set_eigenpairs`.
    pub eigenpairs: Option<bodymark_spectral::eigen::EigenPairs>,
    /// Index of the first synthetic vertex: vertices `synthetic_from..` (and faces
    /// [`WorkingSegmentation::synthetic_faces_from`]`..`) cap the scanner holes of the input
    /// ([`crate::SegmentOptions::fill_holes`]); they are labelled, but are not on the input
    /// surface. Equal to the vertex count when nothing was filled.
    pub synthetic_from: usize,
    /// Index of the first synthetic (hole-capping) face of [`WorkingSegmentation::mesh`].
    pub synthetic_faces_from: usize,
}

/// Everything [`crate::Segmenter::segment`] found.
#[derive(Debug, Clone)]
pub struct Segmentation {
    /// `parts14` label of every input vertex (index into `catalog::PARTS14`; `-1` for vertices
    /// on no face).
    pub parts14: Vec<i32>,
    /// `parts8` label of every input vertex (index into `catalog::PARTS8`).
    pub parts8: Vec<i32>,
    /// The body frame.
    pub frame: BodyFrame,
    /// The kinematic skeleton, in input coordinates.
    pub skeleton: Skeleton,
    /// How much to trust it.
    pub confidence: Confidence,
    /// What went wrong or looks doubtful.
    pub warnings: Vec<Warning>,
    /// Time per stage.
    pub timings: Vec<Timing>,
    /// The result on the working mesh.
    pub working: WorkingSegmentation,
}

impl Segmentation {
    /// Total time of all stages, seconds.
    pub fn total_seconds(&self) -> f64 {
        self.timings.iter().map(|t| t.seconds).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_is_right_handed_and_aligns() {
        let f = BodyFrame::from_up_front(DVec3::Z * 2.0, DVec3::new(0.0, -1.0, 0.3), DVec3::ONE)
            .unwrap();
        assert!((f.left - DVec3::X).length() < 1e-12);
        assert!(f.front.dot(f.left).abs() < 1e-12);
        assert!((f.front.cross(f.left) - f.up).length() < 1e-12);
        // Moving into the frame: up → +Z, front → −Y, left → +X, origin → 0.
        let (r, t) = f.aligning_transform();
        assert!((r * f.up - DVec3::Z).length() < 1e-12);
        assert!((r * f.front + DVec3::Y).length() < 1e-12);
        assert!((r * f.left - DVec3::X).length() < 1e-12);
        assert!((r * f.origin + t).length() < 1e-12);
        assert!((r.determinant() - 1.0).abs() < 1e-12);
        assert!(BodyFrame::from_up_front(DVec3::Z, DVec3::Z, DVec3::ZERO).is_none());
        assert!((angle_deg(DVec3::X, DVec3::Y) - 90.0).abs() < 1e-9);
    }

    #[test]
    fn warnings_read_as_sentences() {
        let w = Warning::FeetDisagree { angle_deg: 71.2 };
        assert!(w.to_string().contains("71°"));
        let j = serde_json::to_string(&Warning::NoFeet).unwrap();
        assert_eq!(j, r#"{"kind":"no_feet"}"#);
    }
}
