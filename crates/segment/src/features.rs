//! The per-vertex feature vector the classifier sees: intrinsic, pose-invariant and
//! normalised for body size.
//!
//! * geodesic distances (normalised by the mean head–foot distance) to the typed extremities —
//!   head, nearer/farther hand, nearer/farther foot — and to the geodesic centre, the average
//!   geodesic distance, and "chain coordinates": the position along the head→hand and
//!   head→foot geodesics and the excess `d(head,v) + d(v,tip) − d(head,tip)` that is zero on
//!   those paths;
//! * the five extremity distances sorted (independent of the typing);
//! * the shape thickness (shape diameter function);
//! * scale-normalised HKS at 8 times and WKS at 8 energies.
//!
//! Distances that need an extremity that was not found are NaN (the trees send NaN right).

use crate::descriptors::{eigenpairs, hks, thickness, wks};
use crate::extremities::{find_extremities, Extremities, ExtremityOptions};
use crate::graph::MeshGraph;
use crate::Result;
use bodymark_mesh::bvh::Bvh;
use bodymark_mesh::Mesh;
use bodymark_spectral::eigen::EigenPairs;
use serde::{Deserialize, Serialize};

/// Version of the feature layout; a model trained on another layout is refused.
pub const FEATURE_VERSION: u32 = 2;

/// Feature settings (stored in the model: training and prediction must agree).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FeatureOptions {
    /// Laplace–Beltrami eigenpairs for HKS and WKS (default 40).
    pub eigenpairs: usize,
    /// HKS times as fractions of the surface area (default 8 values from 0.004 to 0.4).
    pub hks_taus: Vec<f64>,
    /// WKS energies (default 8).
    pub wks_count: usize,
}

impl Default for FeatureOptions {
    fn default() -> Self {
        let taus = (0..8)
            .map(|i| 0.004 * 100f64.powf(i as f64 / 7.0))
            .collect();
        FeatureOptions {
            eigenpairs: 40,
            hks_taus: taus,
            wks_count: 8,
        }
    }
}

impl FeatureOptions {
    /// Number of features per vertex.
    pub fn dims(&self) -> usize {
        GEODESIC_FEATURES.len() + self.hks_taus.len() + self.wks_count
    }

    /// Feature names, in order.
    pub fn names(&self) -> Vec<String> {
        let mut v: Vec<String> = GEODESIC_FEATURES.iter().map(|s| s.to_string()).collect();
        v.extend(self.hks_taus.iter().map(|t| format!("hks_{t:.4}")));
        v.extend((0..self.wks_count).map(|i| format!("wks_{i}")));
        v
    }
}

const GEODESIC_FEATURES: [&str; 20] = [
    "d_head",
    "d_hand_near",
    "d_hand_far",
    "d_foot_near",
    "d_foot_far",
    "d_centre",
    "agd",
    "agd_rel",
    "arm_pos",
    "arm_excess",
    "leg_pos",
    "leg_excess",
    "hand_vs_foot",
    "hand_foot_excess",
    "sorted_1",
    "sorted_2",
    "sorted_3",
    "sorted_4",
    "sorted_5",
    "thickness",
];

/// Features of one working mesh, with the intermediate results later stages reuse.
#[derive(Debug, Clone)]
pub struct Features {
    /// Number of features per vertex.
    pub dims: usize,
    /// `#V × dims` values, row-major.
    pub values: Vec<f32>,
    /// The extremities and distance fields.
    pub extremities: Extremities,
    /// The length that normalises distances (mesh units).
    pub scale: f64,
}

/// Compute the features of a connected working mesh (its eigenpairs included).
///
/// # Errors
/// [`crate::Error::Spectral`] when the eigenpairs cannot be computed.
pub fn compute(mesh: &Mesh, graph: &MeshGraph, options: &FeatureOptions) -> Result<Features> {
    let pairs = eigenpairs(mesh, options.eigenpairs, false)?;
    Ok(compute_with(mesh, graph, options, &pairs))
}

/// Compute the features of a connected working mesh from eigenpairs computed by the caller
/// ([`crate::descriptors::eigenpairs`] of this mesh, in its own units); only the first
/// [`FeatureOptions::eigenpairs`] of them are used, so a larger set shared with other stages
/// gives the same features up to the eigensolver's tolerance.
pub fn compute_with(
    mesh: &Mesh,
    graph: &MeshGraph,
    options: &FeatureOptions,
    pairs: &EigenPairs,
) -> Features {
    let n = mesh.vertex_count();
    let ext = find_extremities(mesh, graph, &ExtremityOptions::default());
    let scale = ext.scale();
    let inv = 1.0 / scale;
    let nan = f32::NAN;
    let g = GEODESIC_FEATURES.len();
    let dims = options.dims();
    let mut values = vec![nan; n * dims];

    // Outward normals for the thickness.
    let mut normals = mesh.vertex_normals();
    if mesh.signed_volume() < 0.0 {
        normals.iter_mut().for_each(|x| *x = -*x);
    }
    let bvh = Bvh::new(mesh);
    let thick = thickness(mesh, &bvh, &normals, 0.5 * scale);

    let typed = ext.head.is_some();
    let f = &ext.fields;
    let agd_min = ext.agd[ext.centre as usize].max(f64::MIN_POSITIVE);
    // Distances between the typed tips.
    let tip = |i: usize| -> u32 {
        match i {
            0 => ext.head.unwrap_or(0),
            1 | 2 => ext.hands[i - 1],
            _ => ext.feet[i - 3],
        }
    };
    for v in 0..n {
        let row = &mut values[v * dims..(v + 1) * dims];
        row[5] = (ext.centre_field[v] * inv) as f32;
        row[6] = (ext.agd[v] * inv) as f32;
        row[7] = ((ext.agd[v] - agd_min) / agd_min) as f32;
        let mut sorted: Vec<f64> = f.iter().map(|fi| fi[v]).collect();
        sorted.sort_by(|a, b| a.total_cmp(b));
        for (k, d) in sorted.iter().take(5).enumerate() {
            row[14 + k] = (d * inv) as f32;
        }
        row[19] = (thick[v] * inv) as f32;
        if typed {
            let dh = f[0][v];
            let (h_near, h_far) = if f[1][v] <= f[2][v] { (1, 2) } else { (2, 1) };
            let (f_near, f_far) = if f[3][v] <= f[4][v] { (3, 4) } else { (4, 3) };
            row[0] = (dh * inv) as f32;
            row[1] = (f[h_near][v] * inv) as f32;
            row[2] = (f[h_far][v] * inv) as f32;
            row[3] = (f[f_near][v] * inv) as f32;
            row[4] = (f[f_far][v] * inv) as f32;
            let head_hand = f[0][tip(h_near) as usize].max(f64::MIN_POSITIVE);
            let head_foot = f[0][tip(f_near) as usize].max(f64::MIN_POSITIVE);
            row[8] = (f[h_near][v] / head_hand) as f32;
            row[9] = ((dh + f[h_near][v] - head_hand) * inv) as f32;
            row[10] = (f[f_near][v] / head_foot) as f32;
            row[11] = ((dh + f[f_near][v] - head_foot) * inv) as f32;
            let (a, b) = (f[h_near][v], f[f_near][v]);
            row[12] = (a / (a + b).max(f64::MIN_POSITIVE)) as f32;
            let hand_foot = f[h_near][tip(f_near) as usize];
            row[13] = ((a + b - hand_foot) * inv) as f32;
        }
    }
    // Spectral descriptors (scale-free: times and amplitudes relative to the area).
    let spectrum = pairs.spectrum().first(options.eigenpairs);
    let area = mesh.area();
    let h = hks(spectrum, area, &options.hks_taus);
    let w = wks(spectrum, area, options.wks_count);
    let nh = options.hks_taus.len();
    let nw = options.wks_count;
    for v in 0..n {
        let row = &mut values[v * dims..(v + 1) * dims];
        row[g..g + nh].copy_from_slice(&h[v * nh..(v + 1) * nh]);
        row[g + nh..g + nh + nw].copy_from_slice(&w[v * nw..(v + 1) * nw]);
    }
    Features {
        dims,
        values,
        extremities: ext,
        scale,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn features_are_invariant_to_rigid_motion_and_scale() {
        let m = crate::extremities::stick_figure();
        let s = bodymark_mesh::simplify::simplify(&m, 1500, &Default::default()).unwrap();
        let m = s.mesh;
        let g = MeshGraph::new(&m);
        let o = FeatureOptions::default();
        let a = compute(&m, &g, &o).unwrap();
        let mut m2 = m.clone();
        let r =
            bodymark_mesh::DMat3::from_euler(bodymark_mesh::glam::EulerRot::XYZ, 0.3, -1.2, 2.0);
        m2.transform(r, bodymark_mesh::DVec3::new(5.0, -3.0, 1.0));
        m2.scale(1000.0);
        let g2 = MeshGraph::new(&m2);
        let b = compute(&m2, &g2, &o).unwrap();
        assert_eq!(a.dims, o.dims());
        assert_eq!(o.names().len(), o.dims());
        let mut worst = 0.0f32;
        let mut worst_at = 0;
        for (i, (x, y)) in a.values.iter().zip(&b.values).enumerate() {
            if x.is_nan() {
                assert!(y.is_nan());
                continue;
            }
            let e = (x - y).abs() / (1.0 + x.abs());
            if e > worst {
                worst = e;
                worst_at = i % a.dims;
            }
        }
        assert!(
            worst < 2e-3,
            "largest relative difference {worst} in {}",
            o.names()[worst_at]
        );
        // Typed: the geodesic features are all present.
        assert!(a.values[..20].iter().all(|x| x.is_finite()));
    }
}
