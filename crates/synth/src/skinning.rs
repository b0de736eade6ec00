//! Sparse skinning weights, linear blend skinning and dual-quaternion skinning.

use glam::{DAffine3, DMat3, DQuat, DVec3};
use serde::{Deserialize, Serialize};

/// Which skinning formula to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Skinning {
    /// Linear blend skinning: `v' = Σ_j w_j T_j v`.
    #[default]
    Lbs,
    /// Dual-quaternion skinning (Kavan et al. 2007): less candy-wrapper collapse under twist.
    Dqs,
}

/// Per-vertex sparse weights in CSR form, rows normalised to sum 1.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SkinWeights {
    /// Row starts, `#V + 1`.
    pub offsets: Vec<u32>,
    /// Bone index of each entry.
    pub bones: Vec<u16>,
    /// Weight of each entry.
    pub weights: Vec<f64>,
}

impl SkinWeights {
    /// Build from `(vertex, bone, weight)` triples: duplicates add up, zero rows stay empty,
    /// each row is normalised to sum 1.
    pub fn from_triples(vertex_count: usize, mut t: Vec<(u32, u16, f64)>) -> SkinWeights {
        t.sort_by_key(|&(v, b, _)| (v, b));
        let mut out = SkinWeights {
            offsets: Vec::with_capacity(vertex_count + 1),
            ..Default::default()
        };
        let mut k = 0;
        for v in 0..vertex_count as u32 {
            out.offsets.push(out.bones.len() as u32);
            let start = out.bones.len();
            while k < t.len() && t[k].0 == v {
                let (_, b, w) = t[k];
                if out.bones.len() > start && *out.bones.last().unwrap() == b {
                    *out.weights.last_mut().unwrap() += w;
                } else {
                    out.bones.push(b);
                    out.weights.push(w);
                }
                k += 1;
            }
            let s: f64 = out.weights[start..].iter().sum();
            if s > 0.0 {
                out.weights[start..].iter_mut().for_each(|w| *w /= s);
            }
        }
        out.offsets.push(out.bones.len() as u32);
        out
    }

    /// The entries `(bone, weight)` of vertex `v`.
    #[inline]
    pub fn row(&self, v: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let (a, b) = (self.offsets[v] as usize, self.offsets[v + 1] as usize);
        self.bones[a..b]
            .iter()
            .zip(&self.weights[a..b])
            .map(|(&j, &w)| (j as usize, w))
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// The rows of the listed vertices, in that order.
    pub fn select(&self, vertices: &[u32]) -> SkinWeights {
        let mut out = SkinWeights::default();
        for &v in vertices {
            out.offsets.push(out.bones.len() as u32);
            for (j, w) in self.row(v as usize) {
                out.bones.push(j as u16);
                out.weights.push(w);
            }
        }
        out.offsets.push(out.bones.len() as u32);
        out
    }
}

/// Linear blend skinning of `rest` (one row of `w` per point) with transforms `t`.
///
/// # Panics
/// If `rest.len() != w.vertex_count()` or a bone index is out of range of `t`.
pub fn lbs(rest: &[DVec3], w: &SkinWeights, t: &[DAffine3]) -> Vec<DVec3> {
    assert_eq!(rest.len(), w.vertex_count());
    rest.iter()
        .enumerate()
        .map(|(v, p)| {
            let mut m = DMat3::ZERO;
            let mut tr = DVec3::ZERO;
            for (j, wj) in w.row(v) {
                m += t[j].matrix3 * wj;
                tr += t[j].translation * wj;
            }
            m * *p + tr
        })
        .collect()
}

/// A unit dual quaternion `q_r + ε q_d` for a rigid transform.
#[derive(Debug, Clone, Copy)]
struct DualQuat {
    r: DQuat,
    d: DQuat,
}

impl DualQuat {
    fn from_affine(a: &DAffine3) -> DualQuat {
        let r = DQuat::from_mat3(&a.matrix3).normalize();
        let t = a.translation;
        let tq = DQuat::from_xyzw(t.x, t.y, t.z, 0.0);
        DualQuat {
            r,
            d: (tq * r) * 0.5,
        }
    }
}

/// Dual-quaternion skinning (Kavan, Collins, Žára, O'Sullivan 2007, "Skinning with dual
/// quaternions", Eq. 4–5): blend unit dual quaternions with antipodality correction relative
/// to the vertex's heaviest bone, normalise, apply. The transforms must be rigid (FK output is).
///
/// # Panics
/// As [`lbs`].
pub fn dqs(rest: &[DVec3], w: &SkinWeights, t: &[DAffine3]) -> Vec<DVec3> {
    assert_eq!(rest.len(), w.vertex_count());
    let dq: Vec<DualQuat> = t.iter().map(DualQuat::from_affine).collect();
    rest.iter()
        .enumerate()
        .map(|(v, p)| {
            let pivot = w
                .row(v)
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(j, _)| dq[j].r)
                .unwrap_or(DQuat::IDENTITY);
            let (mut r, mut d) = (
                DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0),
                DQuat::from_xyzw(0.0, 0.0, 0.0, 0.0),
            );
            for (j, wj) in w.row(v) {
                let s = if dq[j].r.dot(pivot) < 0.0 { -wj } else { wj };
                r += dq[j].r * s;
                d += dq[j].d * s;
            }
            let n = r.length();
            if n < 1e-12 {
                return *p;
            }
            let (r, d) = (r * (1.0 / n), d * (1.0 / n));
            // translation = 2 · d · conj(r)
            let tq = (d * r.conjugate()) * 2.0;
            r * *p + DVec3::new(tq.x, tq.y, tq.z)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_bone() -> (SkinWeights, Vec<DAffine3>) {
        let w = SkinWeights::from_triples(
            3,
            vec![
                (0, 0, 2.0),
                (1, 0, 1.0),
                (1, 1, 1.0),
                (2, 1, 0.5),
                (2, 1, 0.5),
            ],
        );
        let t = vec![
            DAffine3::from_translation(DVec3::new(1.0, 0.0, 0.0)),
            DAffine3::from_rotation_z(0.3) * DAffine3::from_translation(DVec3::Y),
        ];
        (w, t)
    }

    #[test]
    fn weights_normalise_and_merge() {
        let (w, _) = two_bone();
        assert_eq!(w.row(0).collect::<Vec<_>>(), vec![(0, 1.0)]);
        assert_eq!(w.row(2).collect::<Vec<_>>(), vec![(1, 1.0)]);
        assert_eq!(w.row(1).count(), 2);
        let s = w.select(&[2, 0]);
        assert_eq!(s.row(0).collect::<Vec<_>>(), vec![(1, 1.0)]);
    }

    #[test]
    fn lbs_and_dqs_agree_on_rigid_rows() {
        let (w, t) = two_bone();
        let rest = vec![
            DVec3::new(0.1, 0.2, 0.3),
            DVec3::new(-0.4, 0.5, 0.0),
            DVec3::ONE,
        ];
        let a = lbs(&rest, &w, &t);
        let b = dqs(&rest, &w, &t);
        for v in [0, 2] {
            let j = if v == 0 { 0 } else { 1 };
            let want = t[j].transform_point3(rest[v]);
            assert!((a[v] - want).length() < 1e-12);
            assert!((b[v] - want).length() < 1e-12, "{} {}", b[v], want);
        }
        // blended row: DQS keeps the point at the same distance from a common rotation axis
        assert!((a[1] - b[1]).length() < 0.1);
    }

    #[test]
    fn dqs_preserves_length_under_twist() {
        // two bones twisting ±80° about X; LBS collapses the midpoint towards the axis, DQS not
        let w = SkinWeights::from_triples(1, vec![(0, 0, 0.5), (0, 1, 0.5)]);
        let t = vec![
            DAffine3::from_rotation_x(80f64.to_radians()),
            DAffine3::from_rotation_x(-80f64.to_radians()),
        ];
        let p = vec![DVec3::new(0.0, 1.0, 0.0)];
        let l = lbs(&p, &w, &t)[0];
        let d = dqs(&p, &w, &t)[0];
        assert!((l.length() - 80f64.to_radians().cos()).abs() < 1e-12);
        assert!((d.length() - 1.0).abs() < 1e-12);
    }
}
