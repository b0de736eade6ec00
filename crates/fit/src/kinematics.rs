//! The body model as the fitter sees it: a shape vector (macro phenotype and local changes),
//! one world-frame rest-relative rotation per fitted bone, a global scale and translation;
//! posing by linear-blend skinning and its analytic Jacobian.
//!
//! Pose is stored as `G_j = R_j D_j R_jᵀ` (the rotation of bone `j` expressed in world axes
//! at rest, SPEC §4.4 of `../shared/synth`), not as the local `D_j`: then a change of shape,
//! which moves the joints and their rest frames, leaves the pose alone, and the skinning
//! transforms are `A_j = A_parent·G_j`, `t_j = t_parent + (A_parent − A_j)·h_j` (the
//! forward kinematics of `bodymark_synth::rig::forward_kinematics`, rewritten in `G`).

use crate::{Error, Result};
use bodymark_synth::landmarks::{frozen_table, resolve, SkinLandmark};
use bodymark_synth::model::BodyModel;
use bodymark_synth::pose::rom_of;
use bodymark_synth::rig::rest_frames;
use bodymark_synth::Phenotype;
use glam::{DMat3, DVec3};
use rayon::prelude::*;

/// The bones whose rotations are fitted (the others follow their parent).
pub const FIT_BONES: [&str; 20] = [
    "root",
    "spine05",
    "spine03",
    "spine01",
    "neck01",
    "head",
    "clavicle.L",
    "clavicle.R",
    "upperarm01.L",
    "upperarm01.R",
    "lowerarm01.L",
    "lowerarm01.R",
    "wrist.L",
    "wrist.R",
    "upperleg01.L",
    "upperleg01.R",
    "lowerleg01.L",
    "lowerleg01.R",
    "foot.L",
    "foot.R",
];

/// The macro phenotype parameters that are fitted, in the order of the shape vector.
pub const MACRO: [&str; 8] = [
    "gender",
    "age",
    "muscle",
    "weight",
    "height",
    "proportions",
    "cupsize",
    "firmness",
];

/// Shape-vector step of the finite differences that linearise the blend shapes.
const FD_STEP: f64 = 0.04;

/// Largest change of a shape parameter away from the linearisation point before the blend
/// shapes are linearised again.
pub const TRUST: f64 = 0.15;

/// Column of the global translation in the parameter vector.
pub const COL_T: usize = 0;
/// Column of the global scale.
pub const COL_SCALE: usize = 3;
/// First column of the bone rotations (3 per fitted bone).
pub const COL_BONES: usize = 4;

/// The body model prepared for fitting.
pub struct FitModel<'m> {
    /// The body model.
    pub model: &'m BodyModel,
    /// Names of the shape parameters: [`MACRO`], then the model's local changes.
    pub shape_names: Vec<String>,
    /// Lower bounds of the shape parameters.
    pub shape_lo: Vec<f64>,
    /// Upper bounds.
    pub shape_hi: Vec<f64>,
    /// Prior means.
    pub shape_mean: Vec<f64>,
    /// Prior standard deviations.
    pub shape_sd: Vec<f64>,
    /// Rig index of each fitted bone.
    pub fit_bones: Vec<usize>,
    /// For every rig bone, the fitted bones on its chain to the root (itself first), as
    /// indices into `fit_bones`.
    pub anc: Vec<Vec<usize>>,
    /// Parent of every rig bone.
    pub parent: Vec<Option<usize>>,
    /// Skin weights per skin vertex: `(bone, weight)`.
    pub weights: Vec<Vec<(usize, f64)>>,
    /// The 44 landmarks on the skin.
    pub landmarks: Vec<SkinLandmark>,
    /// `true` for skin vertices of the eye sockets and the mouth cavity.
    pub cavity: Vec<bool>,
}

/// The shape linearised about `s0`: skin vertices, joints and their derivatives.
#[derive(Debug, Clone)]
pub struct Linearization {
    /// The shape vector it was taken at.
    pub s0: Vec<f64>,
    /// Rest skin vertices at `s0`.
    pub rest: Vec<DVec3>,
    /// `∂rest/∂s`, `rest.len() × ns`, row-major.
    pub d_rest: Vec<DVec3>,
    /// Bone heads at `s0`.
    pub heads: Vec<DVec3>,
    /// `∂heads/∂s`, `heads.len() × ns`.
    pub d_heads: Vec<DVec3>,
    /// Bone rest frames at `s0` (for the joint limits and the reported local rotations).
    pub frames: Vec<DMat3>,
}

/// Everything that is fitted.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Shape vector (see [`FitModel::shape_names`]).
    pub shape: Vec<f64>,
    /// `G_j` of every rig bone (identity for bones that are not fitted).
    pub g: Vec<DMat3>,
    /// Global scale.
    pub scale: f64,
    /// Global translation (scan coordinates in metres).
    pub translation: DVec3,
}

/// A posed body.
#[derive(Debug, Clone)]
pub struct Posed {
    /// `A_j` per bone.
    pub a: Vec<DMat3>,
    /// `t_j` per bone.
    pub t: Vec<DVec3>,
    /// Posed joint centres (bone heads) before the global similarity.
    pub centre: Vec<DVec3>,
    /// `∂t_j/∂s`, bones × ns.
    pub dt: Vec<DVec3>,
    /// Rest skin vertices at the current shape.
    pub rest: Vec<DVec3>,
    /// Skinned vertices before the global similarity.
    pub skinned: Vec<DVec3>,
    /// Final vertices `scale·skinned + translation`.
    pub p: Vec<DVec3>,
}

impl<'m> FitModel<'m> {
    /// Prepare `model` for fitting.
    ///
    /// # Errors
    /// [`Error::Model`] when a fitted bone is missing from the rig or the landmark table does
    /// not resolve.
    pub fn new(model: &'m BodyModel) -> Result<FitModel<'m>> {
        let rig = &model.rig;
        let fit_bones: Vec<usize> = FIT_BONES
            .iter()
            .map(|n| {
                rig.index(n)
                    .ok_or_else(|| Error::Model(format!("the rig has no bone '{n}'")))
            })
            .collect::<Result<_>>()?;
        let parent: Vec<Option<usize>> = rig.bones.iter().map(|b| b.parent).collect();
        let mut anc = vec![Vec::new(); rig.len()];
        for (b, a) in anc.iter_mut().enumerate() {
            let mut j = Some(b);
            while let Some(x) = j {
                if let Some(k) = fit_bones.iter().position(|&f| f == x) {
                    a.push(k);
                }
                j = parent[x];
            }
        }
        let sw = model.skin_weights();
        let weights: Vec<Vec<(usize, f64)>> = (0..sw.vertex_count())
            .map(|v| sw.row(v).collect())
            .collect();
        let table = frozen_table().map_err(|e| Error::Model(e.to_string()))?;
        let landmarks = resolve(&model.skin, &table).map_err(|e| Error::Model(e.to_string()))?;
        let cavity = model
            .skin
            .hm08
            .iter()
            .map(|&v| model.cavity[v as usize])
            .collect();
        let mut shape_names: Vec<String> = MACRO.iter().map(|s| s.to_string()).collect();
        let mut shape_lo = vec![0.0, 0.05, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let mut shape_hi = vec![1.0; 8];
        let mut shape_mean = vec![0.5, 0.6, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5];
        let mut shape_sd = vec![1.0, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5];
        for n in model.local_change_names() {
            shape_names.push(n.to_string());
            shape_lo.push(-1.0);
            shape_hi.push(1.0);
            shape_mean.push(0.0);
            shape_sd.push(0.5);
        }
        Ok(FitModel {
            model,
            shape_names,
            shape_lo,
            shape_hi,
            shape_mean,
            shape_sd,
            fit_bones,
            anc,
            parent,
            weights,
            landmarks,
            cavity,
        })
    }

    /// The `parts14` label of every skin vertex (from the skinning weights, as
    /// `bodymark synth` labels its bodies).
    pub fn skin_parts14(&self) -> Vec<i32> {
        let p17 = bodymark_synth::parts::parts17_labels(&self.model.rig, self.model.skin_weights());
        bodymark_synth::parts::to_parts14(&p17)
    }

    /// Number of shape parameters.
    pub fn ns(&self) -> usize {
        self.shape_names.len()
    }

    /// Number of parameters of the Gauss–Newton step.
    pub fn np(&self) -> usize {
        COL_BONES + 3 * self.fit_bones.len() + self.ns()
    }

    /// First column of the shape parameters.
    pub fn col_shape(&self) -> usize {
        COL_BONES + 3 * self.fit_bones.len()
    }

    /// The average body at rest, unit scale, at the origin.
    pub fn initial_state(&self) -> State {
        State {
            shape: self.shape_mean.clone(),
            g: vec![DMat3::IDENTITY; self.model.rig.len()],
            scale: 1.0,
            translation: DVec3::ZERO,
        }
    }

    /// The phenotype of a shape vector (race one third each: fitting the race mix helped the
    /// synthetic sets, which draw it, but fitted the example body and SHREC'07 worse, so it is
    /// not in the shape vector).
    pub fn phenotype(&self, s: &[f64]) -> Phenotype {
        let mut p = Phenotype::default();
        for (k, name) in self.shape_names.iter().enumerate() {
            let v = s[k];
            match name.as_str() {
                "gender" => p.gender = v,
                "age" => p.age = v,
                "muscle" => p.muscle = v,
                "weight" => p.weight = v,
                "height" => p.height = v,
                "proportions" => p.proportions = v,
                "cupsize" => p.cupsize = v,
                "firmness" => p.firmness = v,
                _ => {
                    p.local.insert(name.clone(), v);
                }
            }
        }
        p
    }

    /// Rest skin vertices and bone heads of a shape vector.
    ///
    /// # Errors
    /// [`Error::Model`] when the model rejects the phenotype.
    pub fn rest(&self, s: &[f64]) -> Result<(Vec<DVec3>, Vec<DVec3>, Vec<DVec3>)> {
        let (all, _) = self
            .model
            .rest_vertices(&self.phenotype(s))
            .map_err(|e| Error::Model(e.to_string()))?;
        let (heads, tails) = self.model.rig.joints(&all);
        Ok((self.model.skin.pick(&all), heads, tails))
    }

    /// Linearise the blend shapes about `s0` by one-sided finite differences (towards the
    /// inside of the bounds): the macro shapes are piecewise linear in the phenotype (anny's
    /// hat weights, SPEC §3.4) and the local changes are linear on each side of 0.
    ///
    /// # Errors
    /// As [`FitModel::rest`].
    pub fn linearize(&self, s0: &[f64]) -> Result<Linearization> {
        let ns = self.ns();
        let (rest, heads, tails) = self.rest(s0)?;
        let frames = rest_frames(&self.model.rig, &heads, &tails);
        let cols: Vec<(Vec<DVec3>, Vec<DVec3>)> = (0..ns)
            .into_par_iter()
            .map(|k| {
                let mut s = s0.to_vec();
                let h = if s0[k] + FD_STEP <= self.shape_hi[k] {
                    FD_STEP
                } else {
                    -FD_STEP
                };
                s[k] += h;
                let (r, hd, _) = self.rest(&s)?;
                let dr = r.iter().zip(&rest).map(|(a, b)| (*a - *b) / h).collect();
                let dh = hd.iter().zip(&heads).map(|(a, b)| (*a - *b) / h).collect();
                Ok((dr, dh))
            })
            .collect::<Result<_>>()?;
        let mut d_rest = vec![DVec3::ZERO; rest.len() * ns];
        let mut d_heads = vec![DVec3::ZERO; heads.len() * ns];
        for (k, (dr, dh)) in cols.iter().enumerate() {
            for (i, d) in dr.iter().enumerate() {
                d_rest[i * ns + k] = *d;
            }
            for (i, d) in dh.iter().enumerate() {
                d_heads[i * ns + k] = *d;
            }
        }
        Ok(Linearization {
            s0: s0.to_vec(),
            rest,
            d_rest,
            heads,
            d_heads,
            frames,
        })
    }

    /// Pose the linearised body.
    pub fn pose(&self, lin: &Linearization, st: &State) -> Posed {
        let ns = self.ns();
        let ds: Vec<f64> = st.shape.iter().zip(&lin.s0).map(|(a, b)| a - b).collect();
        let nb = lin.heads.len();
        let mut a = Vec::with_capacity(nb);
        let mut t: Vec<DVec3> = Vec::with_capacity(nb);
        let mut centre = Vec::with_capacity(nb);
        let mut dt = vec![DVec3::ZERO; nb * ns];
        for b in 0..nb {
            let mut h = lin.heads[b];
            for k in 0..ns {
                h += lin.d_heads[b * ns + k] * ds[k];
            }
            let (ap, tp) = match self.parent[b] {
                Some(p) => (a[p], t[p]),
                None => (DMat3::IDENTITY, DVec3::ZERO),
            };
            let ab: DMat3 = ap * st.g[b];
            let diff = ap - ab;
            let tb = tp + diff * h;
            for k in 0..ns {
                let dtp = match self.parent[b] {
                    Some(p) => dt[p * ns + k],
                    None => DVec3::ZERO,
                };
                dt[b * ns + k] = dtp + diff * lin.d_heads[b * ns + k];
            }
            centre.push(ab * h + tb);
            a.push(ab);
            t.push(tb);
        }
        let rest: Vec<DVec3> = (0..lin.rest.len())
            .map(|i| {
                let mut r = lin.rest[i];
                for k in 0..ns {
                    r += lin.d_rest[i * ns + k] * ds[k];
                }
                r
            })
            .collect();
        let skinned: Vec<DVec3> = rest
            .iter()
            .zip(&self.weights)
            .map(|(r, w)| w.iter().map(|&(b, wb)| (a[b] * *r + t[b]) * wb).sum())
            .collect();
        let p = skinned
            .iter()
            .map(|v| *v * st.scale + st.translation)
            .collect();
        Posed {
            a,
            t,
            centre,
            dt,
            rest,
            skinned,
            p,
        }
    }

    /// The Jacobian of the final position of skin vertex `i`: `(column, ∂p/∂θ_column)` for
    /// every column that can be non-zero. Bone columns are world-frame rotation increments
    /// `ω` about the posed joint centre, `∂p/∂ω = −scale·[u]ₓ` with
    /// `u = Σ_{b below the joint} w_b (A_b r + t_b − c_joint)` (the LBS derivative, e.g.
    /// Loper et al. 2015 SMPL §3 in this parametrisation).
    pub fn jacobian(
        &self,
        lin: &Linearization,
        st: &State,
        posed: &Posed,
        i: usize,
        out: &mut Vec<(usize, DVec3)>,
    ) {
        out.clear();
        let ns = self.ns();
        out.push((COL_T, DVec3::X));
        out.push((COL_T + 1, DVec3::Y));
        out.push((COL_T + 2, DVec3::Z));
        out.push((COL_SCALE, posed.skinned[i]));
        let r = posed.rest[i];
        let mut u: [DVec3; FIT_BONES.len()] = [DVec3::ZERO; FIT_BONES.len()];
        let mut touched = 0u32;
        for &(b, w) in &self.weights[i] {
            let x = posed.a[b] * r + posed.t[b];
            for &k in &self.anc[b] {
                u[k] += (x - posed.centre[self.fit_bones[k]]) * w;
                touched |= 1 << k;
            }
        }
        let s = st.scale;
        for (k, uk) in u.iter().enumerate() {
            if touched & (1 << k) == 0 {
                continue;
            }
            let c = COL_BONES + 3 * k;
            out.push((c, DVec3::new(0.0, -uk.z, uk.y) * s));
            out.push((c + 1, DVec3::new(uk.z, 0.0, -uk.x) * s));
            out.push((c + 2, DVec3::new(-uk.y, uk.x, 0.0) * s));
        }
        let c0 = self.col_shape();
        for k in 0..ns {
            let mut d = DVec3::ZERO;
            for &(b, w) in &self.weights[i] {
                d += (posed.a[b] * lin.d_rest[i * ns + k] + posed.dt[b * ns + k]) * w;
            }
            out.push((c0 + k, d * s));
        }
    }

    /// Apply a Gauss–Newton step `delta` (see [`FitModel::jacobian`] for its columns), then
    /// clamp the shape to its bounds and the bones to their range of motion.
    pub fn apply(&self, lin: &Linearization, st: &State, posed: &Posed, delta: &[f64]) -> State {
        let mut n = self.step(st, posed, delta);
        for k in 0..self.ns() {
            // the linearisation's trust region: blend-shape weights are piecewise linear, so
            // a step far from `s0` leaves the region where the linear model holds
            let (lo, hi) = (lin.s0[k] - TRUST, lin.s0[k] + TRUST);
            n.shape[k] = n.shape[k]
                .clamp(lo, hi)
                .clamp(self.shape_lo[k], self.shape_hi[k]);
        }
        self.clamp_rom(lin, &mut n);
        n
    }

    /// The step of [`FitModel::apply`] without the bounds and the range of motion (the exact
    /// update whose first-order effect [`FitModel::jacobian`] gives).
    pub fn step(&self, st: &State, posed: &Posed, delta: &[f64]) -> State {
        let mut n = st.clone();
        n.translation += DVec3::new(delta[0], delta[1], delta[2]);
        n.scale = (n.scale + delta[COL_SCALE])
            .clamp(crate::fitter::SCALE_RANGE.0, crate::fitter::SCALE_RANGE.1);
        for (k, &j) in self.fit_bones.iter().enumerate() {
            let c = COL_BONES + 3 * k;
            let w = DVec3::new(delta[c], delta[c + 1], delta[c + 2]);
            let ang = w.length();
            if ang < 1e-14 {
                continue;
            }
            let q = DMat3::from_axis_angle(w / ang, ang.min(1.0));
            let ap = match self.parent[j] {
                Some(p) => posed.a[p],
                None => DMat3::IDENTITY,
            };
            n.g[j] = orthonormalize(ap.transpose() * q * ap * n.g[j]);
        }
        let c0 = self.col_shape();
        for k in 0..self.ns() {
            n.shape[k] += delta[c0 + k];
        }
        n
    }

    /// Clamp every fitted bone but the root to its range of motion (`bodymark_synth::pose`'s
    /// limits, widened by 15° since the bones between fitted ones are not fitted).
    pub fn clamp_rom(&self, lin: &Linearization, st: &mut State) {
        for &j in self.fit_bones.iter().skip(1) {
            let name = &self.model.rig.bones[j].name;
            let Some(lim) = rom_of(name) else { continue };
            let r = lin.frames[j];
            let d = r.transpose() * st.g[j] * r;
            let e = euler_from(d);
            let mut c = e;
            for k in 0..3 {
                let (lo, hi) = (lim[k][0] - 15.0, lim[k][1] + 15.0);
                c[k] = c[k].clamp(lo.to_radians(), hi.to_radians());
            }
            if c != e {
                st.g[j] = r * bodymark_synth::rig::euler_xyz(c[0], c[1], c[2]) * r.transpose();
            }
        }
    }

    /// Local rotations `D_j = R_jᵀ G_j R_j` in the rest frames of a shape (what
    /// [`BodyModel::pose`] takes), and the Euler angles (degrees) of the fitted bones.
    pub fn local_rotations(&self, frames: &[DMat3], st: &State) -> Vec<DMat3> {
        st.g.iter()
            .zip(frames)
            .map(|(g, r)| r.transpose() * *g * *r)
            .collect()
    }
}

/// Blender `XYZ` Euler angles (radians) of `Rz(z)·Ry(y)·Rx(x)`.
pub fn euler_from(m: DMat3) -> [f64; 3] {
    let y = (-m.x_axis.z).clamp(-1.0, 1.0).asin();
    let x = m.y_axis.z.atan2(m.z_axis.z);
    let z = m.x_axis.y.atan2(m.x_axis.x);
    [x, y, z]
}

/// The rotation nearest to `m` (re-orthonormalised by Gram–Schmidt; `m` is a rotation up to
/// rounding).
pub fn orthonormalize(m: DMat3) -> DMat3 {
    let x = m.x_axis.normalize();
    let y = (m.y_axis - x * x.dot(m.y_axis)).normalize();
    let z = x.cross(y);
    DMat3::from_cols(x, y, z)
}

/// Axis-angle vector of a rotation.
pub fn rotvec(m: DMat3) -> DVec3 {
    let q = glam::DQuat::from_mat3(&m);
    let (axis, angle) = q.to_axis_angle();
    let a = if angle > std::f64::consts::PI {
        angle - 2.0 * std::f64::consts::PI
    } else {
        angle
    };
    axis * a
}
