//! Anthropometric measurements of a body surface (issue 15): heights, tape-measure girths,
//! breadths, depths, surface lengths, volume, area and segment volumes, by the definitions of
//! ISO 8559-1:2017 and ISO 7250-1:2017 listed in [`bodymark_data::measurements`].
//!
//! [`measure`] takes a [`BodyInput`] — a mesh in any units and orientation, its body frame
//! (up and front), the `parts14` label of every vertex and the catalog landmarks — and
//! returns a [`Sheet`] of [`Measurement`]s in mm, m², L and kg, each with the path a tape or
//! ruler follows on the body (for pictures and viewers), a confidence and warnings.
//!
//! How the geometry is done:
//! * a **girth** is the perimeter of the planar convex hull of a plane section
//!   ([`section`], [`hull`]) — what a taut tape measures — taken in that plane, so tilted
//!   sections (a limb's own axis, the neck) are measured in their own plane; the section is
//!   restricted to the faces of the right segments (one thigh, the torso without the arms);
//! * a **height** is measured along the body frame's up axis from the floor (the body's
//!   lowest point);
//! * a **surface length** is the taut string over the section polyline in a plane;
//! * **volume and area** are those of the surface closed by faired patches over its holes
//!   ([`bodymark_mesh::holes::fill_holes_fair`]); segment volumes close each segment with
//!   caps over its boundaries ([`volume`]).
//!
//! The crate knows nothing of how the landmarks, labels or frame were found: `bodymark
//! measure` takes them from the detector and segmenter, `bodymark synth` from the body model
//! (its ground truth), so a measured scan and its true body are measured the same way.

// Index loops mirror the geometry they implement.
#![allow(clippy::needless_range_loop)]

pub mod cylinders;
pub mod denoise;
pub mod hull;
pub mod section;
pub mod volume;

use bodymark_data::measurements::{
    measurement, segment_volume_name, MeasurementDef, BODY_DENSITY_KG_PER_L,
};
use bodymark_mesh::{DVec3, Mesh};
use section::{Piece, Plane};
use std::collections::BTreeMap;

/// Errors of [`measure`].
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The input cannot be measured (and why).
    #[error("{0}")]
    Input(String),
}

/// `Result` with [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

/// A landmark as [`measure`] reads it.
#[derive(Debug, Clone, PartialEq)]
pub struct InputLandmark {
    /// Catalog name.
    pub name: String,
    /// Position in the mesh's coordinates.
    pub position: DVec3,
    /// Confidence in `[0, 1]` (1 for ground truth).
    pub confidence: f64,
}

/// What is measured.
#[derive(Debug, Clone, Copy)]
pub struct BodyInput<'a> {
    /// The body surface, in its own coordinates and units.
    pub mesh: &'a Mesh,
    /// Millimetres per mesh unit (1000 for metres).
    pub mm_per_unit: f64,
    /// The body's up direction (feet to head).
    pub up: DVec3,
    /// The direction the body faces (need not be exactly perpendicular to `up`).
    pub front: DVec3,
    /// `parts14` label of every vertex (`-1` = none).
    pub parts14: &'a [i32],
    /// The landmarks.
    pub landmarks: &'a [InputLandmark],
    /// A complete surface of the same body (the body model fitted to the scan) for the tapes
    /// where the scan has holes; `None`: large holes are spanned (see [`Support`]).
    pub support: Option<Support<'a>>,
}

/// A complete, closed surface of the same body in the same coordinates as
/// [`BodyInput::mesh`] — the body model fitted to the scan — whose faces over the scan's holes
/// (closer to a hole's faired patch than to the scan) join the scan's faces for the tapes and
/// the stature: a tape goes over the fitted surface where the scan has none instead of
/// spanning the hole. Volume and area stay those of the scan closed by faired patches.
#[derive(Debug, Clone, Copy)]
pub struct Support<'a> {
    /// The surface (any topology, closed).
    pub mesh: &'a Mesh,
    /// `parts14` label of every vertex of `mesh`.
    pub parts14: &'a [i32],
}

/// The seam between the scan and its support: hull edges between a piece of the scan and a
/// piece of the support up to twice the median edge of the support's faces over the holes
/// plus this (mm) follow the surface.
pub const SUPPORT_GAP_MM: f64 = 3.0;

/// Options of [`measure`].
#[derive(Debug, Clone)]
pub struct MeasureOptions {
    /// Fairing iterations of the hole patches before volume and area.
    pub fill_iterations: usize,
    /// Only these measurements (`None`: all).
    pub only: Option<Vec<String>>,
    /// Also build the deformed cylinder model's volume ([`Sheet::cylinder_model`]) when the
    /// body volume is asked for (off for ground truth, which does not keep it).
    pub cylinders: bool,
}

impl Default for MeasureOptions {
    fn default() -> Self {
        MeasureOptions {
            fill_iterations: 200,
            only: None,
            cylinders: true,
        }
    }
}

/// One measurement taken.
#[derive(Debug, Clone, PartialEq)]
pub struct Measurement {
    /// Its catalog entry.
    pub def: &'static MeasurementDef,
    /// Value in `def.unit`.
    pub value: f64,
    /// Confidence in `[0, 1]`: the lowest confidence of the landmarks it reads, lowered when
    /// the tape bridges gaps.
    pub confidence: f64,
    /// What may be wrong with it.
    pub warnings: Vec<String>,
    /// The tape or ruler on the body, in the mesh's coordinates (empty for volumes).
    pub path: Vec<DVec3>,
    /// Whether `path` is a closed loop.
    pub closed: bool,
}

/// What [`measure`] returns.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Sheet {
    /// The measurements taken, in catalog order.
    pub measurements: Vec<Measurement>,
    /// Measurements not taken and other notes for the user.
    pub warnings: Vec<String>,
    /// Holes filled before volume and area.
    pub holes_filled: usize,
    /// Their area, m².
    pub filled_area_m2: f64,
    /// The body volume by the compound deformed cylinder model of paper 004 (§3.3, §3.5), on
    /// the scan's own faces: a check of `body_volume` by another method (`None` when the
    /// volume was not asked for).
    pub cylinder_model: Option<cylinders::ModelVolume>,
}

impl Sheet {
    /// The measurement named `name`.
    pub fn get(&self, name: &str) -> Option<&Measurement> {
        self.measurements.iter().find(|m| m.def.name == name)
    }
}

// parts14 indices (bodymark_data::catalog::PARTS14)
const HEAD: i32 = 0;
const TORSO: i32 = 1;
const UPPER_ARM: [i32; 2] = [2, 3];
const FOREARM: [i32; 2] = [4, 5];
const HAND: [i32; 2] = [6, 7];
const THIGH: [i32; 2] = [8, 9];
const SHANK: [i32; 2] = [10, 11];

/// A tape laid around a plane section: what [`girth`] returns.
#[derive(Debug, Clone, PartialEq)]
pub struct Tape {
    /// Length of the tape (the perimeter of the section's convex hull in its plane).
    pub length: f64,
    /// The hull's corners in order around the loop, in the mesh's coordinates.
    pub corners: Vec<DVec3>,
    /// Length of the hull edges that span gaps between section points (holes, hollows,
    /// other segments) rather than following the surface.
    pub bridged: f64,
}

/// The tape-measure girth of the section of the faces for which `keep(face)` holds by
/// `plane`, over the section pieces that come within `radius` of `anchor`: the perimeter of
/// their points' convex hull in the plane. `None` when no piece comes near enough or the
/// pieces are degenerate (fewer than three points off a line).
pub fn girth(
    positions: &[DVec3],
    faces: &[[u32; 3]],
    keep: impl Fn(usize) -> bool,
    plane: &Plane,
    anchor: DVec3,
    radius: f64,
) -> Option<Tape> {
    girth_joined(
        positions,
        faces,
        keep,
        plane,
        anchor,
        radius,
        (faces.len(), 0.0),
    )
}

/// [`girth`], where the faces from `support.0` on are a support's: a hull edge between a
/// piece of the scan and a piece of the support no longer than `support.1` follows the
/// surface (the seam between them).
fn girth_joined(
    positions: &[DVec3],
    faces: &[[u32; 3]],
    keep: impl Fn(usize) -> bool,
    plane: &Plane,
    anchor: DVec3,
    radius: f64,
    (split, join): (usize, f64),
) -> Option<Tape> {
    // (piece, from the support)
    let mut pieces: Vec<(Piece, bool)> =
        section::section(positions, faces, |f| f < split && keep(f), plane)
            .into_iter()
            .map(|p| (p, false))
            .collect();
    if split < faces.len() {
        pieces.extend(
            section::section(positions, faces, |f| f >= split && keep(f), plane)
                .into_iter()
                .map(|p| (p, true)),
        );
    }
    let (near, from_support): (Vec<&Piece>, Vec<bool>) = pieces
        .iter()
        .filter(|(pc, _)| pc.points.iter().any(|p| (*p - anchor).length() <= radius))
        .map(|(pc, s)| (pc, *s))
        .unzip();
    if near.is_empty() {
        return None;
    }
    let (u, v) = plane.basis(DVec3::X);
    let mut pts3 = Vec::new();
    // (piece, arc length from the piece's start) of every point, and each piece's length
    let mut owner: Vec<(usize, f64)> = Vec::new();
    let mut piece_len = Vec::new();
    for (k, pc) in near.iter().enumerate() {
        let mut arc = 0.0;
        for (i, p) in pc.points.iter().enumerate() {
            if i > 0 {
                arc += (*p - pc.points[i - 1]).length();
            }
            pts3.push(*p);
            owner.push((k, arc));
        }
        piece_len.push(pc.length());
    }
    let pts2 = hull::to_plane(&pts3, u, v);
    let h = hull::convex_hull(&pts2);
    if h.len() < 3 {
        return None;
    }
    let length = hull::perimeter(&pts2, &h);
    // A hull edge follows the surface when its ends are on one piece and the piece between
    // them is hardly longer than the edge; otherwise the tape spans a gap there.
    let mut bridged = 0.0;
    for k in 0..h.len() {
        let (a, b) = (h[k], h[(k + 1) % h.len()]);
        let chord = (pts3[a] - pts3[b]).length();
        let follows = owner[a].0 == owner[b].0 && {
            let pc = owner[a].0;
            let d = (owner[a].1 - owner[b].1).abs();
            let along = if near[pc].closed {
                d.min(piece_len[pc] - d)
            } else {
                d
            };
            along <= 1.05 * chord + 1e-9
        };
        let seam = from_support[owner[a].0] != from_support[owner[b].0] && chord <= join;
        if !(follows || seam) {
            bridged += chord;
        }
    }
    Some(Tape {
        length,
        corners: h.iter().map(|&i| pts3[i]).collect(),
        bridged,
    })
}

/// The body in measuring coordinates: millimetres, x = front, y = left, z = up, the floor at
/// z = 0.
struct Body<'a> {
    input: &'a BodyInput<'a>,
    /// Positions of the closed surface: the input's vertices, then the hole patches'.
    q: Vec<DVec3>,
    /// Faces of the closed surface: the input's, then the hole patches'.
    faces: Vec<[u32; 3]>,
    /// `parts14` label of every vertex of the closed surface (patches take their rims').
    vertex_label: Vec<i32>,
    face_label: Vec<i32>,
    /// Faces tapes are taken on: the scan's own, the patches of small holes (a patch over
    /// a large hole can bulge; a tape spans such a hole instead) and the support's over holes.
    tape_face: Vec<bool>,
    /// End of the closed surface (scan and patches) in `q` and `faces`; the support's faces
    /// over the holes follow.
    closed_vertices: usize,
    closed_faces: usize,
    /// Hull edges between a piece of the scan and a piece of the support shorter than this
    /// (mm) follow the surface: the seam between them (0 without support faces).
    join: f64,
    fill: bodymark_mesh::holes::FairFilled,
    axes: [DVec3; 3],
    floor: f64,
    stature: f64,
    lms: BTreeMap<&'a str, (DVec3, f64)>,
    /// Per parts14 label: (centroid, unit principal axis) of its vertices.
    part_axis: Vec<Option<(DVec3, DVec3)>>,
    part_centroid: Vec<Option<DVec3>>,
}

impl<'a> Body<'a> {
    fn new(input: &'a BodyInput<'a>, opts: &MeasureOptions) -> Result<Body<'a>> {
        let mesh = input.mesh;
        let n = mesh.vertex_count();
        if mesh.faces.is_empty() || n == 0 {
            return Err(Error::Input("the mesh is empty".into()));
        }
        if input.parts14.len() != n {
            return Err(Error::Input(format!(
                "{} part labels for a mesh of {n} vertices",
                input.parts14.len()
            )));
        }
        if !(input.mm_per_unit.is_finite() && input.mm_per_unit > 0.0) {
            return Err(Error::Input(format!(
                "the mesh's units are unknown or invalid (mm per unit {}); give them (--units)",
                input.mm_per_unit
            )));
        }
        let up = input
            .up
            .try_normalize()
            .ok_or_else(|| Error::Input("the body frame's up axis is zero".into()))?;
        let front = (input.front - up * input.front.dot(up))
            .try_normalize()
            .ok_or_else(|| Error::Input("the body frame's front is parallel to up".into()))?;
        let left = up.cross(front);
        let s = input.mm_per_unit;
        let mut q: Vec<DVec3> = mesh
            .positions
            .iter()
            .map(|p| DVec3::new(p.dot(front), p.dot(left), p.dot(up)) * s)
            .collect();
        let mut floor = q.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
        if !floor.is_finite() {
            return Err(Error::Input("the mesh has non-finite coordinates".into()));
        }
        for p in &mut q {
            p.z -= floor;
        }
        // Close the holes first (a faired patch over each): sections, volume and area are
        // taken on the closed surface, so a scanner hole does not cut a tape short.
        let (mut q, mut faces, mut vertex_label, fill) =
            close_holes(q, &mesh.faces, input.parts14, opts.fill_iterations);
        let (closed_vertices, closed_faces) = (q.len(), faces.len());
        // then the support's faces over the holes, for the tapes only
        let mut under = match input.support {
            Some(sup) => {
                let to_q = |p: &DVec3| {
                    DVec3::new(p.dot(front), p.dot(left), p.dot(up)) * s
                        - DVec3::new(0.0, 0.0, floor)
                };
                support_over_holes(&q, &faces, fill.filled.first_face, &sup, &to_q)?
            }
            None => SupportFaces::default(),
        };
        // the support may reach below the scan where the soles are a hole
        let below = under.positions.iter().map(|p| p.z).fold(0.0, f64::min);
        if below < 0.0 {
            floor += below;
            for p in q.iter_mut().chain(under.positions.iter_mut()) {
                p.z -= below;
            }
        }
        let first = q.len() as u32;
        q.append(&mut under.positions);
        vertex_label.append(&mut under.labels);
        faces.extend(under.faces.iter().map(|t| t.map(|v| v + first)));
        let face_label: Vec<i32> = faces
            .iter()
            .map(|t| majority(t.map(|v| vertex_label[v as usize])))
            .collect();
        let mut lms = BTreeMap::new();
        for l in input.landmarks {
            if !l.position.is_finite() {
                continue;
            }
            let p = DVec3::new(
                l.position.dot(front),
                l.position.dot(left),
                l.position.dot(up),
            ) * s
                - DVec3::new(0.0, 0.0, floor);
            lms.insert(l.name.as_str(), (p, l.confidence.clamp(0.0, 1.0)));
        }
        let mut part_axis = vec![None; 14];
        let mut part_centroid = vec![None; 14];
        for l in 0..14i32 {
            let pts: Vec<DVec3> = q
                .iter()
                .zip(input.parts14)
                .filter(|(_, &x)| x == l)
                .map(|(p, _)| *p)
                .collect();
            if pts.len() < 3 {
                continue;
            }
            let c = pts.iter().copied().sum::<DVec3>() / pts.len() as f64;
            part_centroid[l as usize] = Some(c);
            if pts.len() >= 20 {
                part_axis[l as usize] = bodymark_mesh::orient::principal_axis(&pts);
            }
        }
        // the scan's head, and the support's where it is over a hole (the top of the head is
        // where a scanner sees least)
        let head_top = q
            .iter()
            .zip(input.parts14)
            .chain(
                q[closed_vertices..]
                    .iter()
                    .zip(&vertex_label[closed_vertices..]),
            )
            .filter(|(_, &x)| x == HEAD)
            .map(|(p, _)| p.z)
            .fold(f64::NEG_INFINITY, f64::max);
        let stature = if head_top.is_finite() {
            head_top
        } else if let Some((p, _)) = lms.get("head_top") {
            p.z
        } else {
            q.iter().map(|p| p.z).fold(0.0, f64::max)
        };
        if stature.is_nan() || stature <= 0.0 {
            return Err(Error::Input(
                "the body has no height along its up axis".into(),
            ));
        }
        let mut tape_face = small_patch_faces(
            &q[..closed_vertices],
            &faces[..closed_faces],
            fill.filled.first_vertex,
            fill.filled.first_face,
        );
        tape_face.resize(faces.len(), true);
        Ok(Body {
            input,
            tape_face,
            q,
            faces,
            closed_vertices,
            closed_faces,
            join: under.join,
            vertex_label,
            face_label,
            fill,
            axes: [front, left, up],
            floor,
            stature,
            lms,
            part_axis,
            part_centroid,
        })
    }

    /// Back to the mesh's coordinates.
    fn to_mesh(&self, p: DVec3) -> DVec3 {
        let [f, l, u] = self.axes;
        (f * p.x + l * p.y + u * (p.z + self.floor)) / self.input.mm_per_unit
    }

    fn lm(&self, name: &str) -> std::result::Result<(DVec3, f64), String> {
        self.lms
            .get(name)
            .copied()
            .ok_or_else(|| format!("landmark '{name}' is missing"))
    }

    fn mid(&self, a: &str, b: &str) -> std::result::Result<(DVec3, f64), String> {
        let (pa, ca) = self.lm(a)?;
        let (pb, cb) = self.lm(b)?;
        Ok(((pa + pb) / 2.0, ca.min(cb)))
    }

    /// Tape of the section of faces labelled `labels` by `plane`, over the pieces that come
    /// within `radius` of `anchor`.
    fn tape(&self, plane: &Plane, labels: &[i32], anchor: DVec3, radius: f64) -> Option<Tape> {
        girth_joined(
            &self.q,
            &self.faces,
            |f| self.tape_face[f] && labels.contains(&self.face_label[f]),
            plane,
            anchor,
            radius,
            (self.closed_faces, self.join),
        )
    }

    /// Horizontal tape at height `z` around the faces labelled `labels`.
    fn horizontal(&self, z: f64, labels: &[i32]) -> Option<Tape> {
        let plane = Plane::new(DVec3::new(0.0, 0.0, z), DVec3::Z)?;
        // anchor: centre of the torso near that level (the whole torso's centre otherwise)
        let band = 0.02 * self.stature;
        let near: Vec<DVec3> = self
            .q
            .iter()
            .zip(&self.vertex_label)
            .filter(|(p, &l)| l == TORSO && (p.z - z).abs() < band)
            .map(|(p, _)| *p)
            .collect();
        let c = if near.is_empty() {
            self.part_centroid[TORSO as usize]?
        } else {
            near.iter().copied().sum::<DVec3>() / near.len() as f64
        };
        self.tape(&plane, labels, DVec3::new(c.x, c.y, z), 0.3 * self.stature)
    }

    /// The best horizontal tape of the faces labelled `labels` between `z0 - half` and
    /// `z0 + half` (steps of 0.4% of stature): the narrowest or widest, see [`pick`].
    fn horizontal_search(
        &self,
        z0: f64,
        half: f64,
        labels: &[i32],
        largest: bool,
    ) -> Option<(Tape, f64)> {
        let step = 0.004 * self.stature;
        let k = (half / step).ceil() as i32;
        let tapes: Vec<(Tape, f64)> = (-k..=k)
            .filter_map(|i| {
                let z = z0 + step * f64::from(i);
                self.horizontal(z, labels).map(|t| (t, z))
            })
            .collect();
        pick(tapes, largest)
    }

    /// The neck tape: the narrowest section of head and neck perpendicular to the neck axis
    /// (neck-base centre to the ears' midpoint) between 20% and 50% of the way up.
    fn neck(&self) -> std::result::Result<(Tape, f64), String> {
        let (base, c1) = self.mid("neck_front", "neck_back")?;
        let (ears, c2) = self.mid("ear_l", "ear_r")?;
        let axis = ears - base;
        let tapes: Vec<(Tape, f64)> = (4..=10)
            .filter_map(|k| {
                let anchor = base + axis * (k as f64 * 0.05);
                let plane = Plane::new(anchor, axis)?;
                self.tape(&plane, &[HEAD, TORSO], anchor, 0.07 * self.stature)
                    .map(|t| (t, 0.0))
            })
            .collect();
        let t = pick(tapes, false).ok_or("the section misses the neck")?.0;
        Ok((t, c1.min(c2)))
    }

    /// The crotch point: the crotch landmark, unless there is no support and a hole patch
    /// lies at it — then the patch's lowest point near the mid-line (within 2% of stature to either side, 5% to the
    /// front or back, 8% below and 5% above the landmark): on a scan with a hole between the
    /// legs a detector puts the crotch on the hole's rim, above the true one.
    fn crotch(&self) -> std::result::Result<(DVec3, f64), String> {
        let (p, c) = self.lm("crotch")?;
        let h = self.stature;
        if self.input.support.is_some() {
            // the landmarks come with the support (the fitted body's crotch over a hole):
            // on 20 holed, noisy synthetic scans the support's lowest point near the
            // landmark measured 11.7 mm mean absolute error, the landmark itself 5.8 mm
            return Ok((p, c));
        }
        let range = self.input.mesh.vertex_count()..self.closed_vertices;
        let low = self.q[range.clone()]
            .iter()
            .zip(&self.vertex_label[range])
            .filter(|(q, &l)| {
                (l == TORSO || l < 0)
                    && (q.y - p.y).abs() < 0.02 * h
                    && (q.x - p.x).abs() < 0.05 * h
                    && q.z > p.z - 0.08 * h
                    && q.z < p.z + 0.05 * h
            })
            .map(|(q, _)| *q)
            .min_by(|a, b| a.z.total_cmp(&b.z));
        Ok((low.unwrap_or(p), c))
    }

    /// The natural waist: the narrowest torso section within 2% of stature of the waist
    /// landmarks' level (ISO 8559-1's waist is the narrowest part of the torso). Its tape,
    /// level and the landmarks' confidence.
    fn waist(&self) -> std::result::Result<(Tape, f64, f64), String> {
        let (w, c) = self.mid("waist_l", "waist_r")?;
        let (t, z) = self
            .horizontal_search(w.z, 0.02 * self.stature, &[TORSO], false)
            .ok_or("the section misses the torso")?;
        Ok((t, z, c))
    }

    /// The bust: the torso section at the nipples' level.
    fn bust(&self) -> std::result::Result<(Tape, f64, f64), String> {
        let (p, c) = self.mid("nipple_l", "nipple_r")?;
        let t = self
            .horizontal(p.z, &[TORSO])
            .ok_or("the section misses the torso")?;
        Ok((t, p.z, c))
    }

    /// The tape length along the mid-sagittal section (the plane through `anchor` normal to
    /// the left axis) of the faces labelled `labels`, between the levels `lo` and `hi`, on
    /// the front (`Some(true)`), the back (`Some(false)`) or all round (`None`): the taut
    /// tape over the section's convex hull there.
    fn sagittal(
        &self,
        anchor: DVec3,
        labels: &[i32],
        lo: f64,
        hi: f64,
        side: Option<bool>,
    ) -> std::result::Result<(f64, Vec<DVec3>), String> {
        let plane = Plane::new(anchor, DVec3::Y).ok_or("degenerate plane")?;
        let t = self
            .tape(&plane, labels, anchor, 0.35 * self.stature)
            .ok_or("the mid-sagittal section misses the body")?;
        let keep = move |mid: DVec3, c: DVec3| match side {
            Some(front) => (mid.x > c.x) == front,
            None => true,
        };
        band_chain(&t.corners, lo, hi, |p| p.z, &keep)
            .ok_or_else(|| "the mid-sagittal section does not span the levels".to_string())
    }

    /// The joint between segments `a` and `b`: the centre of the scan's faces that have
    /// corners in both (the boundary ring between the two segments); `None` when they do not
    /// touch.
    fn joint(&self, a: i32, b: i32) -> Option<DVec3> {
        let labels = self.input.parts14;
        let n = self.input.mesh.faces.len();
        let mut sum = DVec3::ZERO;
        let mut count = 0usize;
        for t in &self.faces[..n] {
            let l = t.map(|v| labels[v as usize]);
            if l.contains(&a) && l.contains(&b) {
                sum +=
                    (self.q[t[0] as usize] + self.q[t[1] as usize] + self.q[t[2] as usize]) / 3.0;
                count += 1;
            }
        }
        (count >= 3).then(|| sum / count as f64)
    }

    /// A warning when the body is far from the standing scanning posture of ISO 20685 (a
    /// thigh or shank more than 25° from the up axis: sitting, kneeling, squatting, a raised
    /// leg), for which heights and horizontal girths are not defined; `None` when upright.
    fn posture(&self) -> Option<String> {
        let mut worst: Option<(f64, &str)> = None;
        for (part, name) in [
            (THIGH[0], "left thigh"),
            (THIGH[1], "right thigh"),
            (SHANK[0], "left shank"),
            (SHANK[1], "right shank"),
        ] {
            if let Some((_, a)) = self.part_axis[part as usize] {
                let deg = a.z.abs().clamp(0.0, 1.0).acos().to_degrees();
                if deg > 25.0 && worst.is_none_or(|w| deg > w.0) {
                    worst = Some((deg, name));
                }
            }
        }
        worst.map(|(deg, name)| {
            format!(
                "the body is not standing upright (the {name} is {deg:.0}° from vertical): heights and horizontal girths assume the standing scanning posture (ISO 20685-1) and are doubtful"
            )
        })
    }

    /// The principal axis of a limb segment, oriented from `from` towards `to`.
    fn limb_axis(&self, part: i32, from: DVec3, to: DVec3) -> Option<(DVec3, DVec3)> {
        let (c, a) = self.part_axis[part as usize]?;
        let a = if (to - from).dot(a) >= 0.0 { a } else { -a };
        Some((c, a))
    }

    /// Tape perpendicular to a limb axis `(c, a)` at parameter `s` along it.
    fn limb_tape(&self, axis: (DVec3, DVec3), s: f64, labels: &[i32]) -> Option<Tape> {
        let anchor = axis.0 + axis.1 * s;
        let plane = Plane::new(anchor, axis.1)?;
        self.tape(&plane, labels, anchor, 0.09 * self.stature)
    }
}

/// Majority of three labels, ignoring `-1` (the first corner's on a three-way tie).
fn majority(l: [i32; 3]) -> i32 {
    if l[1] == l[2] && l[1] >= 0 {
        return l[1];
    }
    if l[0] >= 0 {
        return l[0];
    }
    if l[1] >= 0 {
        l[1]
    } else {
        l[2]
    }
}

/// The convex polygon `poly` (corners in order, in one plane) clipped to the band
/// `lo ≤ coord(p) ≤ hi` (Sutherland & Hodgman 1974, "Reentrant polygon clipping", one
/// half-plane at a time).
fn clip_band(poly: &[DVec3], lo: f64, hi: f64, coord: fn(DVec3) -> f64) -> Vec<DVec3> {
    let clip = |pts: Vec<DVec3>, inside: &dyn Fn(DVec3) -> f64| -> Vec<DVec3> {
        let mut out = Vec::new();
        let n = pts.len();
        for k in 0..n {
            let (p, q) = (pts[k], pts[(k + 1) % n]);
            let (dp, dq) = (inside(p), inside(q));
            if dp >= 0.0 {
                out.push(p);
            }
            if (dp >= 0.0) != (dq >= 0.0) {
                out.push(p + (q - p) * (dp / (dp - dq)));
            }
        }
        out
    };
    let a = clip(poly.to_vec(), &|p: DVec3| hi - coord(p));
    clip(a, &|p: DVec3| coord(p) - lo)
}

/// The part of a tape (hull corners `poly`) inside the band `lo ≤ coord ≤ hi`, without the
/// two straight cuts, on the side `keep` picks (given an edge's midpoint and the clipped
/// polygon's centroid): its length and path in order.
fn band_chain(
    poly: &[DVec3],
    lo: f64,
    hi: f64,
    coord: fn(DVec3) -> f64,
    keep: &dyn Fn(DVec3, DVec3) -> bool,
) -> Option<(f64, Vec<DVec3>)> {
    let c = clip_band(poly, lo, hi, coord);
    let n = c.len();
    if n < 3 {
        return None;
    }
    let centroid = c.iter().copied().sum::<DVec3>() / n as f64;
    let scale = c
        .iter()
        .map(|p| (*p - centroid).length())
        .fold(0.0, f64::max);
    let eps = 1e-9 * scale.max(1.0);
    let on = |p: DVec3, x: f64| (coord(p) - x).abs() <= eps;
    let cut = |p: DVec3, q: DVec3| (on(p, lo) && on(q, lo)) || (on(p, hi) && on(q, hi));
    let start = (0..n).find(|&k| cut(c[k], c[(k + 1) % n])).unwrap_or(0);
    let mut path: Vec<DVec3> = Vec::new();
    let mut len = 0.0;
    for s in 1..=n {
        let (p, q) = (c[(start + s) % n], c[(start + s + 1) % n]);
        if !cut(p, q) && keep((p + q) / 2.0, centroid) {
            if path.last() != Some(&p) {
                path.push(p);
            }
            path.push(q);
            len += (q - p).length();
        }
    }
    (path.len() >= 2).then_some((len, path))
}

/// The best tape of a search: the largest (`largest`) or smallest of those that bridge less
/// than 15% of their length (a section across a badly filled hole is not trusted), or of all
/// when every one bridges more.
fn pick(tapes: Vec<(Tape, f64)>, largest: bool) -> Option<(Tape, f64)> {
    let good: Vec<&(Tape, f64)> = tapes
        .iter()
        .filter(|(t, _)| t.bridged < 0.15 * t.length)
        .collect();
    let pool: Vec<&(Tape, f64)> = if good.is_empty() {
        tapes.iter().collect()
    } else {
        good
    };
    let best = if largest {
        pool.into_iter()
            .max_by(|a, b| a.0.length.total_cmp(&b.0.length))
    } else {
        pool.into_iter()
            .min_by(|a, b| a.0.length.total_cmp(&b.0.length))
    };
    best.cloned()
}

type Taken = std::result::Result<(f64, f64, Vec<DVec3>, bool, Vec<String>), String>;

/// Take every measurement of the catalog that `input` allows.
///
/// # Errors
/// [`Error::Input`] when the mesh, labels, units or frame cannot be measured at all; a
/// single measurement that cannot be taken (a landmark missing, a section that misses the
/// body) is left out with a warning in [`Sheet::warnings`].
pub fn measure(input: &BodyInput, opts: &MeasureOptions) -> Result<Sheet> {
    let body = Body::new(input, opts)?;
    let mut sheet = Sheet::default();
    let posture = body.posture();
    if let Some(p) = &posture {
        sheet.warnings.push(p.clone());
    }
    let wanted = |name: &str| {
        opts.only
            .as_ref()
            .is_none_or(|o| o.iter().any(|x| x == name))
    };
    for def in bodymark_data::measurements::MEASUREMENTS {
        if !wanted(def.name)
            || matches!(
                def.kind,
                bodymark_data::measurements::MeasurementKind::Volume
                    | bodymark_data::measurements::MeasurementKind::Area
                    | bodymark_data::measurements::MeasurementKind::Mass
            )
        {
            continue;
        }
        match take(&body, def.name) {
            Ok((value, conf, path, closed, warnings)) => sheet.measurements.push(Measurement {
                def,
                value,
                confidence: conf.clamp(0.0, 1.0),
                warnings,
                path: path.into_iter().map(|p| body.to_mesh(p)).collect(),
                closed,
            }),
            Err(why) => sheet
                .warnings
                .push(format!("{} not measured: {why}", def.name)),
        }
    }
    if posture.is_some() {
        use bodymark_data::measurements::MeasurementKind as K;
        for m in &mut sheet.measurements {
            if matches!(m.def.kind, K::Height | K::Depth)
                || m.def.method.starts_with("horizontal")
                || m.def.method.contains(" horizontal ")
            {
                m.warnings.push(
                    "taken on a body that is not standing upright (see the sheet's warnings)"
                        .into(),
                );
                m.confidence *= 0.5;
            }
        }
    }
    volumes(&body, &mut sheet, &wanted);
    if opts.cylinders && wanted("body_volume") {
        let n = input.mesh.faces.len();
        sheet.cylinder_model = Some(cylinders::model_volume(
            &body.q,
            &body.faces[..n],
            &body.face_label[..n],
            DVec3::Z,
            &cylinders::CylinderOptions::default(),
        ));
    }
    // catalog order
    let order = |n: &str| {
        bodymark_data::measurements::MEASUREMENTS
            .iter()
            .position(|m| m.name == n)
            .unwrap_or(usize::MAX)
    };
    sheet.measurements.sort_by_key(|m| order(m.def.name));
    Ok(sheet)
}

/// Confidence and warnings of a tape (from the landmarks' confidence `c`).
fn tape_quality(t: &Tape, c: f64) -> (f64, Vec<String>) {
    let mut w = Vec::new();
    let share = t.bridged / t.length.max(1e-9);
    let mut conf = c;
    if share > 0.25 {
        w.push(format!(
            "the tape bridges {:.0} mm ({:.0}%) between section pieces (holes, contact with another segment or a deep hollow)",
            t.bridged,
            100.0 * share
        ));
        conf *= (1.25 - share).clamp(0.2, 1.0);
    }
    if c < 0.3 {
        w.push(format!("a landmark it reads has low confidence ({c:.2})"));
    }
    (conf, w)
}

fn girth_result(t: Option<Tape>, c: f64, what: &str) -> Taken {
    let t = t.ok_or_else(|| format!("the section misses the {what}"))?;
    if t.bridged > MAX_BRIDGED * t.length {
        return Err(format!(
            "the {what} section is mostly gaps (the tape would bridge {:.0}% of its {:.0} mm: holes, or the segments are wrong there)",
            100.0 * t.bridged / t.length,
            t.length
        ));
    }
    let (conf, w) = tape_quality(&t, c);
    Ok((t.length, conf, t.corners.clone(), true, w))
}

fn low(c: f64) -> Vec<String> {
    if c < 0.3 {
        vec![format!("a landmark it reads has low confidence ({c:.2})")]
    } else {
        Vec::new()
    }
}

fn take(b: &Body, name: &str) -> Taken {
    let h = b.stature;
    let height = |p: (DVec3, f64)| -> Taken {
        let (p, c) = p;
        Ok((p.z, c, vec![DVec3::new(p.x, p.y, 0.0), p], false, low(c)))
    };
    let side = |n: &str| -> usize { usize::from(n.ends_with("_r")) };
    let sfx = |n: &str| if n.ends_with("_r") { "r" } else { "l" };
    match name {
        "stature" => {
            let (ht, c) = b.lm("head_top").unwrap_or((DVec3::new(0.0, 0.0, h), 1.0));
            Ok((
                h,
                c,
                vec![DVec3::new(ht.x, ht.y, 0.0), DVec3::new(ht.x, ht.y, h)],
                false,
                Vec::new(),
            ))
        }
        "cervicale_height" => height(b.lm("neck_back")?),
        "acromion_height" => height(b.mid("acromion_l", "acromion_r")?),
        "chest_height" => height(b.mid("nipple_l", "nipple_r")?),
        "waist_height" => {
            let (t, z, c) = b.waist()?;
            let w = t
                .corners
                .iter()
                .copied()
                .max_by(|a, b| a.y.total_cmp(&b.y))
                .unwrap_or_default();
            Ok((
                z,
                c,
                vec![DVec3::new(w.x, w.y, 0.0), DVec3::new(w.x, w.y, z)],
                false,
                low(c),
            ))
        }
        "hip_height" => height(b.mid("hip_l", "hip_r")?),
        "crotch_height" => height(b.crotch()?),
        "knee_height" => height(b.mid("knee_l", "knee_r")?),
        "ankle_height" => height(b.mid("ankle_l", "ankle_r")?),
        "neck_girth" => {
            let (t, c) = b.neck()?;
            girth_result(Some(t), c, "neck")
        }
        "neck_base_girth" => {
            let (f, cf) = b.lm("neck_front")?;
            let (k, ck) = b.lm("neck_back")?;
            let (neck, _) = b.neck()?;
            let mut n = (f - k).cross(DVec3::Y);
            if n.z < 0.0 {
                n = -n;
            }
            let n = n.try_normalize().ok_or("jugulare and cervicale coincide")?;
            // The plane through cervicale and jugulare can run into the shoulders (the
            // acromia are about that high); the tape sits on the neck base just above them:
            // the lowest parallel plane (2 mm steps, up to 3 cm) whose tape is neck-sized
            // (at most 1.35 times the neck girth). Landmarks placed low on the neck (a
            // detector's or a fit's cervicale 2 cm down the back) are followed up to 6 cm,
            // with a warning and half the confidence; with no neck-sized tape at all, the
            // fallback is taken from the first 3 cm as before.
            let mut tapes = Vec::new();
            for step in 0..=30 {
                let anchor = (f + k) / 2.0 + n * (2.0 * step as f64);
                let Some(plane) = Plane::new(anchor, n) else {
                    continue;
                };
                if let Some(t) = b.tape(&plane, &[HEAD, TORSO], anchor, 0.09 * h) {
                    if t.length <= 1.35 * neck.length {
                        let mut r = girth_result(Some(t), cf.min(ck), "neck base")?;
                        if step > 15 {
                            r.1 *= 0.5;
                            r.4.push(format!(
                                "the tape first went round the neck alone {} mm above cervicale \
                                 and jugulare: are they placed low?",
                                2 * step
                            ));
                        }
                        return Ok(r);
                    }
                    if step <= 15 {
                        tapes.push((t, 0.0));
                    }
                }
            }
            let mut r = girth_result(pick(tapes, false).map(|x| x.0), cf.min(ck), "neck base")?;
            r.4.push("no plane above cervicale and jugulare went round the neck alone".into());
            Ok(r)
        }
        "chest_girth" => {
            let (p, c) = b.mid("axilla_l", "axilla_r")?;
            girth_result(b.horizontal(p.z - 0.01 * h, &[TORSO]), c, "torso")
        }
        "bust_girth" => {
            let (t, _, c) = b.bust()?;
            girth_result(Some(t), c, "torso")
        }
        "under_bust_girth" => {
            let (_, z, c) = b.bust()?;
            girth_result(b.horizontal(z - 0.04 * h, &[TORSO]), c, "torso")
        }
        "waist_girth" => {
            let (t, _, c) = b.waist()?;
            girth_result(Some(t), c, "torso")
        }
        "high_hip_girth" => {
            let (_, wz, c1) = b.waist()?;
            let (hp, c2) = b.mid("hip_l", "hip_r")?;
            let z = (wz + hp.z) / 2.0;
            girth_result(
                b.horizontal(z, &[TORSO, THIGH[0], THIGH[1]]),
                c1.min(c2),
                "hips",
            )
        }
        "hip_girth" => {
            let (hp, c) = b.mid("hip_l", "hip_r")?;
            let labels = [TORSO, THIGH[0], THIGH[1]];
            let best = b
                .horizontal_search(hp.z, 0.04 * h, &labels, true)
                .map(|x| x.0);
            girth_result(best, c, "hips")
        }
        n if n.starts_with("thigh_girth_") || n.starts_with("mid_thigh_girth_") => {
            let s = side(n);
            let (cr, c1) = b.crotch()?;
            let (knee, c2) = b.mid(
                &format!("knee_{}", sfx(n)),
                &format!("knee_inner_{}", sfx(n)),
            )?;
            let axis = b
                .limb_axis(THIGH[s], cr, knee)
                .ok_or("the thigh segment is missing or too small")?;
            let at = |p: DVec3| (p - axis.0).dot(axis.1);
            let t = if n.starts_with("thigh") {
                at(cr) + 0.03 * h
            } else {
                (at(cr) + at(knee)) / 2.0
            };
            girth_result(b.limb_tape(axis, t, &[THIGH[s]]), c1.min(c2), "thigh")
        }
        n if n.starts_with("knee_girth_") => {
            let s = side(n);
            let (knee, c) = b.mid(
                &format!("knee_{}", sfx(n)),
                &format!("knee_inner_{}", sfx(n)),
            )?;
            let (ankle, _) = b.lm(&format!("ankle_{}", sfx(n)))?;
            let (cr, _) = b.lm("crotch")?;
            // through the knee joint (the thigh–shank boundary; the landmarks' middle without
            // one), the axes oriented by the segments as at the elbow
            let joint = b.joint(THIGH[s], SHANK[s]);
            let knee = joint.unwrap_or(knee);
            let (a1, a2) = match (
                joint,
                b.part_centroid[THIGH[s] as usize],
                b.part_centroid[SHANK[s] as usize],
            ) {
                (Some(j), Some(c1), Some(c2)) => {
                    (b.limb_axis(THIGH[s], c1, j), b.limb_axis(SHANK[s], j, c2))
                }
                _ => (
                    b.limb_axis(THIGH[s], cr, knee),
                    b.limb_axis(SHANK[s], knee, ankle),
                ),
            };
            let a1 = a1.ok_or("the thigh segment is missing")?;
            let a2 = a2.ok_or("the shank segment is missing")?;
            let plane = Plane::new(knee, a1.1 + a2.1).ok_or("the leg axes are opposite")?;
            // anchor on the axis: the knee point moved to the segments' axis line
            let anchor = a2.0 + a2.1 * (knee - a2.0).dot(a2.1);
            girth_result(
                b.tape(&plane, &[THIGH[s], SHANK[s]], anchor, 0.09 * h),
                c,
                "knee",
            )
        }
        n if n.starts_with("calf_girth_") || n.starts_with("ankle_girth_") => {
            let s = side(n);
            let (knee, c1) = b.mid(
                &format!("knee_{}", sfx(n)),
                &format!("knee_inner_{}", sfx(n)),
            )?;
            let (ankle, c2) = b.lm(&format!("ankle_{}", sfx(n)))?;
            let axis = b
                .limb_axis(SHANK[s], knee, ankle)
                .ok_or("the shank segment is missing")?;
            let at = |p: DVec3| (p - axis.0).dot(axis.1);
            let (sk, sa) = (at(knee), at(ankle));
            let calf = n.starts_with("calf");
            let ts: Vec<f64> = if calf {
                (3..=11).map(|k| k as f64 * 0.05).collect()
            } else {
                (11..=18).map(|k| k as f64 * 0.05).collect()
            };
            let tapes: Vec<(Tape, f64)> = ts
                .iter()
                .filter_map(|t| {
                    b.limb_tape(axis, sk + t * (sa - sk), &[SHANK[s]])
                        .map(|x| (x, *t))
                })
                .collect();
            girth_result(pick(tapes, calf).map(|x| x.0), c1.min(c2), "shank")
        }
        n if n.starts_with("upper_arm_girth_") => {
            let s = side(n);
            let (ac, c1) = b.lm(&format!("acromion_{}", sfx(n)))?;
            let (el, c2) = b.mid(
                &format!("elbow_{}", sfx(n)),
                &format!("elbow_inner_{}", sfx(n)),
            )?;
            let axis = b
                .limb_axis(UPPER_ARM[s], ac, el)
                .ok_or("the upper arm segment is missing")?;
            let at = |p: DVec3| (p - axis.0).dot(axis.1);
            girth_result(
                b.limb_tape(axis, (at(ac) + at(el)) / 2.0, &[UPPER_ARM[s]]),
                c1.min(c2),
                "upper arm",
            )
        }
        n if n.starts_with("elbow_girth_") => {
            let s = side(n);
            let (ac, _) = b.lm(&format!("acromion_{}", sfx(n)))?;
            let (el, c) = b.mid(
                &format!("elbow_{}", sfx(n)),
                &format!("elbow_inner_{}", sfx(n)),
            )?;
            let (wr, _) = b.lm(&format!("wrist_{}", sfx(n)))?;
            // through the elbow joint (the upper arm–forearm boundary), perpendicular to the
            // mean of the two axes, each oriented towards the joint's far side by the
            // segments themselves (centroid → joint → centroid), not by the landmarks
            let joint = b.joint(UPPER_ARM[s], FOREARM[s]);
            let el = joint.unwrap_or(el);
            let (a1, a2) = match (
                joint,
                b.part_centroid[UPPER_ARM[s] as usize],
                b.part_centroid[FOREARM[s] as usize],
            ) {
                (Some(j), Some(c1), Some(c2)) => (
                    b.limb_axis(UPPER_ARM[s], c1, j),
                    b.limb_axis(FOREARM[s], j, c2),
                ),
                _ => (
                    b.limb_axis(UPPER_ARM[s], ac, el),
                    b.limb_axis(FOREARM[s], el, wr),
                ),
            };
            let a1 = a1.ok_or("the upper arm segment is missing")?;
            let a2 = a2.ok_or("the forearm segment is missing")?;
            let plane = Plane::new(el, a1.1 + a2.1).ok_or("the arm axes are opposite")?;
            let anchor = a2.0 + a2.1 * (el - a2.0).dot(a2.1);
            girth_result(
                b.tape(&plane, &[UPPER_ARM[s], FOREARM[s]], anchor, 0.07 * h),
                c,
                "elbow",
            )
        }
        n if n.starts_with("forearm_girth_") => {
            let s = side(n);
            let (el, c1) = b.mid(
                &format!("elbow_{}", sfx(n)),
                &format!("elbow_inner_{}", sfx(n)),
            )?;
            let (wr, c2) = b.lm(&format!("wrist_{}", sfx(n)))?;
            let axis = b
                .limb_axis(FOREARM[s], el, wr)
                .ok_or("the forearm segment is missing")?;
            let at = |p: DVec3| (p - axis.0).dot(axis.1);
            let (se, sw) = (at(el), at(wr));
            let tapes: Vec<(Tape, f64)> = (2..=9)
                .filter_map(|k| {
                    b.limb_tape(axis, se + k as f64 * 0.05 * (sw - se), &[FOREARM[s]])
                        .map(|x| (x, 0.0))
                })
                .collect();
            girth_result(pick(tapes, true).map(|x| x.0), c1.min(c2), "forearm")
        }
        n if n.starts_with("wrist_girth_") => {
            let s = side(n);
            let (el, _) = b.mid(
                &format!("elbow_{}", sfx(n)),
                &format!("elbow_inner_{}", sfx(n)),
            )?;
            let (wr, c) = b.lm(&format!("wrist_{}", sfx(n)))?;
            let axis = b
                .limb_axis(FOREARM[s], el, wr)
                .ok_or("the forearm segment is missing")?;
            let t = (wr - axis.0).dot(axis.1);
            let anchor = axis.0 + axis.1 * t;
            let plane = Plane::new(anchor, axis.1).ok_or("degenerate forearm axis")?;
            girth_result(
                b.tape(&plane, &[FOREARM[s], HAND[s]], anchor, 0.06 * h),
                c,
                "wrist",
            )
        }
        "head_girth" => {
            let (base, c1) = b.mid("neck_front", "neck_back")?;
            let (top, c2) = b.lm("head_top")?;
            let (eyes, c3) = b.mid("eye_l", "eye_r")?;
            let axis = (top - base).try_normalize().ok_or("degenerate head axis")?;
            let (se, st) = ((eyes - base).dot(axis), (top - base).dot(axis));
            let tapes: Vec<(Tape, f64)> = (3..=7)
                .filter_map(|k| {
                    let s = se + k as f64 * 0.05 * (st - se);
                    let anchor = base + axis * s;
                    let plane = Plane::new(anchor, axis)?;
                    b.tape(&plane, &[HEAD], anchor, 0.09 * h).map(|t| (t, s))
                })
                .collect();
            girth_result(pick(tapes, true).map(|x| x.0), c1.min(c2).min(c3), "head")
        }
        "shoulder_breadth" => {
            let (l, c1) = b.lm("acromion_l")?;
            let (r, c2) = b.lm("acromion_r")?;
            let c = c1.min(c2);
            Ok(((l - r).length(), c, vec![l, r], false, low(c)))
        }
        "across_back" | "across_front" => {
            let (al, c1) = b.lm("axilla_l")?;
            let (ar, c2) = b.lm("axilla_r")?;
            let (cl, c3) = b.lm("acromion_l")?;
            let (cr, c4) = b.lm("acromion_r")?;
            let z = ((al.z + ar.z) / 2.0 + (cl.z + cr.z) / 2.0) / 2.0;
            let t = b
                .horizontal(z, &[TORSO, UPPER_ARM[0], UPPER_ARM[1]])
                .ok_or("the section misses the torso")?;
            // the tape between the armpit folds: the hull clipped to the band between the
            // two axillae's lateral positions, less the two cuts
            // (the medial of armpit and acromion on each side: with the arms raised the
            // armpit apex moves out past the shoulder)
            let (yl, yr) = (al.y.min(cl.y), ar.y.max(cr.y));
            if yl <= yr {
                return Err("the armpits are not apart".into());
            }
            let want_back = name == "across_back";
            let keep = move |mid: DVec3, c: DVec3| (mid.x < c.x) == want_back;
            let (len, path) = band_chain(&t.corners, yr, yl, |p| p.y, &keep)
                .ok_or("the armpits are not apart")?;
            let c = c1.min(c2).min(c3).min(c4);
            Ok((len, c, path, false, low(c)))
        }
        "chest_depth" | "waist_depth" => {
            let (t, _, c) = if name == "chest_depth" {
                b.bust()?
            } else {
                b.waist()?
            };
            let f = t
                .corners
                .iter()
                .copied()
                .max_by(|a, b| a.x.total_cmp(&b.x))
                .ok_or("empty")?;
            let k = t
                .corners
                .iter()
                .copied()
                .min_by(|a, b| a.x.total_cmp(&b.x))
                .ok_or("empty")?;
            let back = DVec3::new(k.x, f.y, f.z);
            Ok((f.x - k.x, c, vec![f, back], false, low(c)))
        }
        n if n.starts_with("arm_length_") => {
            let (ac, c1) = b.lm(&format!("acromion_{}", sfx(n)))?;
            let (el, c2) = b.mid(
                &format!("elbow_{}", sfx(n)),
                &format!("elbow_inner_{}", sfx(n)),
            )?;
            let (wr, c3) = b.lm(&format!("wrist_{}", sfx(n)))?;
            let c = c1.min(c2).min(c3);
            Ok((
                (el - ac).length() + (wr - el).length(),
                c,
                vec![ac, el, wr],
                false,
                low(c),
            ))
        }
        "back_neck_to_waist" | "front_neck_to_waist" => {
            let back = name.starts_with("back");
            let (start, c1) = b.lm(if back { "neck_back" } else { "neck_front" })?;
            let (_, wz, c2) = b.waist()?;
            let (len, path) = b.sagittal(start, &[HEAD, TORSO], wz, start.z, Some(!back))?;
            let c = c1.min(c2);
            Ok((len, c, path, false, low(c)))
        }
        "crotch_length" => {
            let (cr, c1) = b.crotch()?;
            let (_, wz, c2) = b.waist()?;
            let (len, path) = b.sagittal(cr, &[TORSO], f64::NEG_INFINITY, wz, None)?;
            let c = c1.min(c2);
            Ok((len, c, path, false, low(c)))
        }
        other => Err(format!("no computation for '{other}'")),
    }
}

/// The support's faces over the scan's holes, in measuring coordinates (before the floor
/// shift), re-indexed over the vertices they use.
#[derive(Default)]
struct SupportFaces {
    positions: Vec<DVec3>,
    faces: Vec<[u32; 3]>,
    labels: Vec<i32>,
    /// Seam tolerance for the tapes (mm): the gap between a hole's rim and the first support
    /// face kept, twice the median edge of the faces kept plus [`SUPPORT_GAP_MM`].
    join: f64,
}

/// The faces of `sup` over the holes of the closed surface `q`, `faces` (measuring
/// coordinates; the hole patches from `first_patch` on), mapped there by `to_q`: those whose
/// centroid's closest point on the closed surface is on a hole's patch. (The scan's closest
/// point is no test: beside a hole at the hip it is on the hanging arm.)
fn support_over_holes(
    q: &[DVec3],
    faces: &[[u32; 3]],
    first_patch: usize,
    sup: &Support,
    to_q: &dyn Fn(&DVec3) -> DVec3,
) -> Result<SupportFaces> {
    let n = sup.mesh.vertex_count();
    if sup.parts14.len() != n {
        return Err(Error::Input(format!(
            "{} part labels for a support surface of {n} vertices",
            sup.parts14.len()
        )));
    }
    if sup.mesh.faces.iter().flatten().any(|&v| v as usize >= n) {
        return Err(Error::Input(
            "the support surface has a face with a vertex index out of range".into(),
        ));
    }
    if first_patch >= faces.len() {
        return Ok(SupportFaces::default());
    }
    let closed = Mesh {
        positions: q.to_vec(),
        faces: faces.to_vec(),
        ..Default::default()
    };
    let bvh = bodymark_mesh::bvh::Bvh::new(&closed);
    let p: Vec<DVec3> = sup.mesh.positions.iter().map(to_q).collect();
    let mut map = vec![u32::MAX; n];
    let mut out = SupportFaces::default();
    let mut edges: Vec<f64> = Vec::new();
    for t in &sup.mesh.faces {
        let [a, b, c] = t.map(|v| p[v as usize]);
        let over = bvh
            .try_closest_point((a + b + c) / 3.0)
            .is_some_and(|h| h.point.face as usize >= first_patch);
        if !over {
            continue;
        }
        edges.extend([(b - a).length(), (c - b).length(), (a - c).length()]);
        out.faces.push(t.map(|v| {
            if map[v as usize] == u32::MAX {
                map[v as usize] = out.positions.len() as u32;
                out.positions.push(p[v as usize]);
                out.labels.push(sup.parts14[v as usize]);
            }
            map[v as usize]
        }));
    }
    edges.sort_by(f64::total_cmp);
    out.join = match edges.get(edges.len() / 2) {
        Some(median) => 2.0 * median + SUPPORT_GAP_MM,
        None => 0.0,
    };
    Ok(out)
}

/// Which faces tapes may cross: every face of the scan, and the faces of hole patches of at
/// most [`SMALL_PATCH`] of the surface's area (the many small holes of a scan, where the faired
/// patch is close to the missing surface; a tape spans the large ones).
fn small_patch_faces(
    q: &[DVec3],
    faces: &[[u32; 3]],
    first_vertex: usize,
    first_face: usize,
) -> Vec<bool> {
    let area = |t: &[u32; 3]| {
        let (a, b, c) = (q[t[0] as usize], q[t[1] as usize], q[t[2] as usize]);
        (b - a).cross(c - a).length() / 2.0
    };
    let total: f64 = faces.iter().map(area).sum();
    let mut ok = vec![true; faces.len()];
    // patches: faces joined through their synthetic vertices (each hole's cap is appended in
    // one piece)
    let mut owner: std::collections::HashMap<u32, usize> = std::collections::HashMap::new();
    let mut patch_of = vec![usize::MAX; faces.len()];
    let mut patch_area: Vec<f64> = Vec::new();
    for f in first_face..faces.len() {
        let syn = faces[f]
            .iter()
            .copied()
            .find(|&v| v as usize >= first_vertex);
        let k = match syn.and_then(|v| owner.get(&v).copied()) {
            Some(k) => k,
            None => {
                patch_area.push(0.0);
                patch_area.len() - 1
            }
        };
        for &v in &faces[f] {
            if v as usize >= first_vertex {
                owner.insert(v, k);
            }
        }
        patch_of[f] = k;
        patch_area[k] += area(&faces[f]);
    }
    for f in first_face..faces.len() {
        ok[f] = patch_area[patch_of[f]] <= SMALL_PATCH * total;
    }
    ok
}

/// The largest share of a tape that may span gaps; a girth whose tape would bridge more is
/// not taken (left out with a warning) rather than reported wrong.
pub const MAX_BRIDGED: f64 = 0.5;

/// Largest hole patch, as a share of the surface's area, that tapes cross (0.2%: about
/// 30 cm² on an adult).
pub const SMALL_PATCH: f64 = 0.002;

/// The surface closed by faired patches over its holes, with labels for the patch vertices
/// spread from their rims.
fn close_holes(
    q: Vec<DVec3>,
    faces: &[[u32; 3]],
    parts14: &[i32],
    iterations: usize,
) -> (
    Vec<DVec3>,
    Vec<[u32; 3]>,
    Vec<i32>,
    bodymark_mesh::holes::FairFilled,
) {
    let n0 = q.len();
    let mut closed = Mesh {
        positions: q,
        faces: faces.to_vec(),
        ..Default::default()
    };
    let fill = bodymark_mesh::holes::fill_holes_fair(&mut closed, iterations);
    let mut vlab: Vec<i32> = parts14.to_vec();
    vlab.resize(closed.vertex_count(), -1);
    for _ in 0..64 {
        let mut changed = false;
        for t in &closed.faces[fill.filled.first_face..] {
            let known = t.iter().map(|&v| vlab[v as usize]).find(|&l| l >= 0);
            if let Some(l) = known {
                for &v in t {
                    if v as usize >= n0 && vlab[v as usize] < 0 {
                        vlab[v as usize] = l;
                        changed = true;
                    }
                }
            }
        }
        if !changed {
            break;
        }
    }
    (closed.positions, closed.faces, vlab, fill)
}

/// Volume, area, segment volumes and mass, on the surface closed by faired patches.
fn volumes(b: &Body, sheet: &mut Sheet, wanted: &dyn Fn(&str) -> bool) {
    let fill = b.fill;
    sheet.holes_filled = fill.filled.holes;
    sheet.filled_area_m2 = fill.area * 1e-6;
    let closed = Mesh {
        positions: b.q[..b.closed_vertices].to_vec(),
        faces: b.faces[..b.closed_faces].to_vec(),
        ..Default::default()
    };
    let topo = bodymark_mesh::topology::Topology::new(&closed);
    let mut common = Vec::new();
    if fill.filled.holes > 0 {
        common.push(format!(
            "{} hole(s) filled first ({:.4} m2, the largest {:.4} m2)",
            fill.filled.holes,
            fill.area * 1e-6,
            fill.largest * 1e-6
        ));
    }
    if !topo.is_closed() || !topo.non_manifold_edges().is_empty() {
        common.push(
            "the surface is not closed and manifold even after filling: the volume is approximate"
                .into(),
        );
    }
    let conf = if topo.is_closed() { 1.0 } else { 0.5 }
        * (1.0 - (fill.area / closed.area().max(1e-9)) * 5.0).clamp(0.2, 1.0);
    let flab = &b.face_label[..b.closed_faces];
    let total = volume::signed_volume(&closed.positions, &closed.faces) * 1e-6;
    let area = closed.area() * 1e-6;
    let mut push = |name: &str, value: f64, c: f64, extra: Vec<String>| {
        if !wanted(name) {
            return;
        }
        if let Some(def) = measurement(name) {
            let mut w = common.clone();
            w.extend(extra);
            sheet.measurements.push(Measurement {
                def,
                value,
                confidence: c,
                warnings: w,
                path: Vec::new(),
                closed: false,
            });
        }
    };
    if total <= 0.0 {
        sheet
            .warnings
            .push("volume not measured: the surface encloses no volume (inside out?)".into());
        return;
    }
    push("body_volume", total, conf, Vec::new());
    push("surface_area", area, conf, Vec::new());
    push(
        "mass",
        total * BODY_DENSITY_KG_PER_L,
        conf * 0.8,
        vec![format!(
            "assumes a whole-body density of {BODY_DENSITY_KG_PER_L} kg/L"
        )],
    );
    let parts = volume::part_volumes(&closed.positions, &closed.faces, flab, 14);
    for (p, v) in parts.iter().enumerate() {
        if let Some(name) = segment_volume_name(p) {
            if *v > 0.0 {
                push(name, v * 1e-6, conf, Vec::new());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tape(length: f64, bridged: f64) -> Tape {
        Tape {
            length,
            corners: Vec::new(),
            bridged,
        }
    }

    #[test]
    fn a_band_of_a_square_gives_its_two_sides_without_the_cuts() {
        // unit square in the x-y plane, clipped to 0.25 <= y <= 0.75: the chains on x = 0 and
        // x = 1 are 0.5 each; the cuts on y = 0.25 and y = 0.75 are left out
        let sq = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
        ];
        let c = clip_band(&sq, 0.25, 0.75, |p| p.y);
        assert_eq!(c.len(), 4);
        let (len, path) = band_chain(&sq, 0.25, 0.75, |p| p.y, &|m, c| m.x > c.x).unwrap();
        assert!(
            (len - 0.5).abs() < 1e-12 && path.iter().all(|p| p.x == 1.0),
            "{len} {path:?}"
        );
        let (all, _) = band_chain(&sq, 0.25, 0.75, |p| p.y, &|_, _| true).unwrap();
        assert!((all - 1.0).abs() < 1e-12);
        // open band below: the bottom edge and both sides up to the cut
        let (low, _) = band_chain(&sq, f64::NEG_INFINITY, 0.5, |p| p.y, &|_, _| true).unwrap();
        assert!((low - 2.0).abs() < 1e-12, "{low}");
    }

    #[test]
    fn searches_prefer_tapes_that_follow_the_surface_and_bridged_girths_are_refused() {
        let t = vec![
            (tape(500.0, 0.0), 1.0),
            (tape(400.0, 100.0), 2.0),
            (tape(450.0, 10.0), 3.0),
        ];
        // the smallest is 400 but bridges 25%: 450 is taken
        assert_eq!(pick(t.clone(), false).unwrap().1, 3.0);
        assert_eq!(pick(t, true).unwrap().1, 1.0);
        // when all bridge, the extreme of all
        let t = vec![(tape(500.0, 200.0), 1.0), (tape(400.0, 100.0), 2.0)];
        assert_eq!(pick(t, false).unwrap().1, 2.0);
        assert!(girth_result(Some(tape(300.0, 200.0)), 1.0, "elbow").is_err());
        let ok = girth_result(Some(tape(300.0, 90.0)), 1.0, "elbow").unwrap();
        assert!(
            ok.1 < 1.0 && !ok.4.is_empty(),
            "a tape bridging 30% is doubted"
        );
    }
}
