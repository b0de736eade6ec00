//! The skeleton: bones from the MPFB rig JSON, joint positions regressed from the shaped
//! mesh, Blender bone frames, and forward kinematics (SPEC §4.1, §4.3, §4.4).

use crate::readers::{read_json, Ordered};
use crate::{Error, Result};
use glam::{DAffine3, DMat3, DVec3};
use serde::Deserialize;
use std::path::Path;

/// One bone of the rig.
#[derive(Debug, Clone, PartialEq)]
pub struct Bone {
    /// Name, e.g. `upperarm01.L`.
    pub name: String,
    /// Parent bone index (parents come before children), `None` for the root.
    pub parent: Option<usize>,
    /// hm08 vertices whose mean is the head.
    pub head: Vec<u32>,
    /// hm08 vertices whose mean is the tail.
    pub tail: Vec<u32>,
    /// Blender bone roll, radians.
    pub roll: f64,
    /// MPFB's default-human head position (world, metres), a test fixture.
    pub default_head: DVec3,
}

/// A rig: bones in depth-first order from `root`, children in file order.
#[derive(Debug, Clone, PartialEq)]
pub struct Rig {
    /// The bones; `bones[0]` is the root.
    pub bones: Vec<Bone>,
}

#[derive(Deserialize)]
struct JointJson {
    strategy: String,
    #[serde(default)]
    vertex_index: Option<u32>,
    #[serde(default)]
    vertex_indices: Option<Vec<u32>>,
    #[serde(default)]
    cube_name: Option<String>,
    #[serde(default)]
    default_position: Option<[f64; 3]>,
}

#[derive(Deserialize)]
struct BoneJson {
    #[serde(default)]
    parent: String,
    head: JointJson,
    tail: JointJson,
    #[serde(default)]
    roll: f64,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum RigFile {
    Wrapped { bones: Ordered<BoneJson> },
    Plain(Ordered<BoneJson>),
}

impl Rig {
    /// Read a rig JSON (`rig.default.json` or a `{"bones": …}` wrapper). `cube` gives the
    /// vertices of an OBJ group `joint-*` for `CUBE` joints.
    ///
    /// # Errors
    /// [`Error::Json`], or [`Error::Asset`] naming the bone for an unknown strategy, an unknown
    /// cube, a missing parent or not exactly one root.
    pub fn read(path: &Path, cube: impl Fn(&str) -> Option<Vec<u32>>) -> Result<Rig> {
        let file: RigFile = read_json(path)?;
        let entries = match file {
            RigFile::Wrapped { bones } => bones.0,
            RigFile::Plain(b) => b.0,
        };
        let roots: Vec<&str> = entries
            .iter()
            .filter(|(_, b)| b.parent.is_empty())
            .map(|(n, _)| n.as_str())
            .collect();
        if roots.len() != 1 {
            return Err(Error::asset(
                path,
                "bones",
                format!("expected exactly one root bone, found {roots:?}"),
            ));
        }
        for (n, b) in &entries {
            if !b.parent.is_empty() && !entries.iter().any(|(m, _)| *m == b.parent) {
                return Err(Error::asset(
                    path,
                    format!("bone {n}"),
                    format!("parent {} does not exist", b.parent),
                ));
            }
        }
        let joint = |bone: &str, j: &JointJson| -> Result<Vec<u32>> {
            let loc = format!("bone {bone}");
            match j.strategy.as_str() {
                "VERTEX" => j
                    .vertex_index
                    .map(|v| vec![v])
                    .ok_or_else(|| Error::asset(path, &loc, "VERTEX joint without vertex_index")),
                "MEAN" => j
                    .vertex_indices
                    .clone()
                    .filter(|v| !v.is_empty())
                    .ok_or_else(|| Error::asset(path, &loc, "MEAN joint without vertex_indices")),
                "CUBE" => {
                    let name = j
                        .cube_name
                        .as_deref()
                        .ok_or_else(|| Error::asset(path, &loc, "CUBE joint without cube_name"))?;
                    cube(name).ok_or_else(|| {
                        Error::asset(path, &loc, format!("no OBJ group {name} in base.obj"))
                    })
                }
                s => Err(Error::asset(
                    path,
                    &loc,
                    format!("unknown joint strategy {s}"),
                )),
            }
        };
        let mut bones: Vec<Bone> = Vec::with_capacity(entries.len());
        // depth-first from the root, children in file order
        let mut stack: Vec<(usize, Option<usize>)> = vec![(
            entries.iter().position(|(n, _)| n == roots[0]).unwrap(),
            None,
        )];
        while let Some((e, parent)) = stack.pop() {
            let (name, b) = &entries[e];
            let me = bones.len();
            bones.push(Bone {
                name: name.clone(),
                parent,
                head: joint(name, &b.head)?,
                tail: joint(name, &b.tail)?,
                roll: b.roll,
                default_head: DVec3::from_array(b.head.default_position.unwrap_or_default()),
            });
            let children: Vec<usize> = entries
                .iter()
                .enumerate()
                .filter(|(_, (_, c))| c.parent == *name)
                .map(|(i, _)| i)
                .collect();
            for c in children.into_iter().rev() {
                stack.push((c, Some(me)));
            }
        }
        if bones.len() != entries.len() {
            return Err(Error::asset(
                path,
                "bones",
                "some bones are not reachable from the root (a parent cycle)",
            ));
        }
        Ok(Rig { bones })
    }

    /// Index of the bone named `name`.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.bones.iter().position(|b| b.name == name)
    }

    /// Number of bones.
    pub fn len(&self) -> usize {
        self.bones.len()
    }

    /// `true` when the rig has no bones.
    pub fn is_empty(&self) -> bool {
        self.bones.is_empty()
    }

    /// Joint heads and tails: the means of their vertex sets on the shaped rest mesh (all
    /// hm08 vertices, helpers and joint cubes included).
    pub fn joints(&self, rest: &[DVec3]) -> (Vec<DVec3>, Vec<DVec3>) {
        let mean =
            |ix: &[u32]| ix.iter().map(|&i| rest[i as usize]).sum::<DVec3>() / ix.len() as f64;
        self.bones
            .iter()
            .map(|b| (mean(&b.head), mean(&b.tail)))
            .unzip()
    }
}

/// Blender bone rest orientation (`vec_roll_to_mat3`; SPEC §4.3): the minimal rotation taking
/// world +Y to the bone direction `tail − head`, then the roll about local Y. The degenerate
/// case (bone along −Y) uses anny's choice `diag(1, −1, −1)`.
pub fn bone_frame(head: DVec3, tail: DVec3, roll: f64) -> DMat3 {
    let y = (tail - head).normalize_or_zero();
    let cross = y.cross(DVec3::Y);
    let s = cross.length();
    let c = y.dot(DVec3::Y);
    let r0 = if s > 1e-12 {
        DMat3::from_axis_angle(cross / s, -s.atan2(c))
    } else if c > 0.0 {
        DMat3::IDENTITY
    } else {
        DMat3::from_diagonal(DVec3::new(1.0, -1.0, -1.0))
    };
    r0 * DMat3::from_rotation_y(roll)
}

/// The rest frames of every bone; the root gets the identity (anny's
/// `root_identity_orientation`).
pub fn rest_frames(rig: &Rig, heads: &[DVec3], tails: &[DVec3]) -> Vec<DMat3> {
    let mut r: Vec<DMat3> = rig
        .bones
        .iter()
        .enumerate()
        .map(|(j, b)| bone_frame(heads[j], tails[j], b.roll))
        .collect();
    if let Some(r0) = r.first_mut() {
        *r0 = DMat3::IDENTITY;
    }
    r
}

/// Blender Euler `XYZ` rotation (X applied first): `Rz(z)·Ry(y)·Rx(x)`, radians.
pub fn euler_xyz(x: f64, y: f64, z: f64) -> DMat3 {
    DMat3::from_rotation_z(z) * DMat3::from_rotation_y(y) * DMat3::from_rotation_x(x)
}

/// Forward kinematics (SPEC §4.4, anny's `local-bone-world` with Blender frames).
///
/// `local[j]` is bone `j`'s pose rotation in its own rest frame (Blender's pose-bone
/// `matrix_basis`), `root_translation` a world translation applied after the root. With
/// `G_j = R_j D_j R_jᵀ` and `L_j = [G_j | h_j − G_j h_j]`, the skinning transforms are
/// `T_root = [I | t]·L_root`, `T_j = T_parent(j)·L_j`: they map rest-space points to posed
/// space. Bones not posed (identity `D`) inherit their parent's transform exactly.
///
/// # Panics
/// If `local`, `heads` or `frames` do not have one entry per bone.
pub fn forward_kinematics(
    rig: &Rig,
    heads: &[DVec3],
    frames: &[DMat3],
    local: &[DMat3],
    root_translation: DVec3,
) -> Vec<DAffine3> {
    assert!(local.len() == rig.len() && heads.len() == rig.len() && frames.len() == rig.len());
    let mut t: Vec<DAffine3> = Vec::with_capacity(rig.len());
    for (j, b) in rig.bones.iter().enumerate() {
        let g = frames[j] * local[j] * frames[j].transpose();
        let l = DAffine3 {
            matrix3: g,
            translation: heads[j] - g * heads[j],
        };
        let tj = match b.parent {
            None => DAffine3::from_translation(root_translation) * l,
            Some(p) => t[p] * l,
        };
        t.push(tj);
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_are_rotations_along_the_bone() {
        for (h, t, roll) in [
            (DVec3::ZERO, DVec3::new(0.3, 0.2, -0.5), 0.7),
            (DVec3::ONE, DVec3::new(1.0, 3.0, 1.0), -0.2),
            (DVec3::ZERO, DVec3::NEG_Y, 0.0),
        ] {
            let r = bone_frame(h, t, roll);
            assert!((r.determinant() - 1.0).abs() < 1e-12);
            assert!((r * r.transpose() - DMat3::IDENTITY).abs_diff_eq(DMat3::ZERO, 1e-12));
            let y = r * DVec3::Y;
            assert!((y - (t - h).normalize()).length() < 1e-12);
        }
        // roll spins the local X axis about the bone
        let a = bone_frame(DVec3::ZERO, DVec3::Z, 0.0);
        let b = bone_frame(DVec3::ZERO, DVec3::Z, 0.5);
        assert!(((a * DVec3::X).dot(b * DVec3::X) - 0.5f64.cos()).abs() < 1e-12);
    }

    #[test]
    fn fk_rotates_children_about_the_joint() {
        // a chain root → a → b along +Z
        let rig = Rig {
            bones: (0..3)
                .map(|i: usize| Bone {
                    name: format!("b{i}"),
                    parent: i.checked_sub(1),
                    head: vec![],
                    tail: vec![],
                    roll: 0.0,
                    default_head: DVec3::ZERO,
                })
                .collect(),
        };
        let heads = vec![DVec3::ZERO, DVec3::Z, DVec3::Z * 2.0];
        let tails = vec![DVec3::Z, DVec3::Z * 2.0, DVec3::Z * 3.0];
        let frames = rest_frames(&rig, &heads, &tails);
        let mut local = vec![DMat3::IDENTITY; 3];
        local[1] = DMat3::from_rotation_x(std::f64::consts::FRAC_PI_2);
        let t = forward_kinematics(&rig, &heads, &frames, &local, DVec3::new(0.0, 0.0, 1.0));
        // joint 1's head stays put (up to the root translation); the tip of bone 2 swings 90°
        assert!((t[1].transform_point3(heads[1]) - DVec3::new(0.0, 0.0, 2.0)).length() < 1e-12);
        let tip = t[2].transform_point3(tails[2]);
        assert!(((tip - t[1].transform_point3(heads[1])).length() - 2.0).abs() < 1e-12);
        assert!((tip.z - 2.0).abs() < 1e-12, "{tip}");
        // identity pose = rest (translation only)
        let t0 = forward_kinematics(&rig, &heads, &frames, &[DMat3::IDENTITY; 3], DVec3::ZERO);
        for x in &t0 {
            assert!(x.abs_diff_eq(DAffine3::IDENTITY, 1e-15));
        }
    }
}
