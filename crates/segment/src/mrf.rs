//! Spatial regularisation of the classifier's labels on the mesh: a Potts-like MRF on the
//! vertex graph, with boundaries cheaper along concave creases and between parts that touch,
//! minimised by α-expansion.
//!
//! Energy (after Kalogerakis, Hertzmann & Singh 2010, "Learning 3D mesh segmentation and
//! labeling", Eq. (1)–(3), on vertices instead of faces):
//! $E = \sum_v \frac{a_v}{\bar a}\big(-\ln(p_v(l_v)+\epsilon)\big) + \lambda \sum_{(u,v)}
//! \frac{\ell_{uv}}{\bar\ell}\,\frac{V(l_u,l_v)}{1+\kappa\,c_{uv}}$, with `a_v` the vertex area,
//! `ℓ` the edge length, `c_uv ∈ [0,1]` the concavity of the edge (its dihedral angle over 90°
//! when concave, else 0) and `V` the metric of [`crate::anatomy::label_cost`].

use crate::alpha_expansion::{alpha_expansion, MrfProblem};
use crate::anatomy::{label_cost, LABELS};
use crate::graph::MeshGraph;
use bodymark_mesh::Mesh;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// MRF settings. `Default` gives the stated values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MrfOptions {
    /// Weight `λ` of the boundary term (default 1.0; 0 turns smoothing off).
    pub smoothness: f64,
    /// Discount `κ` of boundaries along concave creases (default 2.0).
    pub concave_discount: f64,
    /// Probability floor `ε` in the data term (default 1e-3).
    pub epsilon: f64,
    /// Largest number of expansion cycles (default 4).
    pub cycles: usize,
}

impl Default for MrfOptions {
    fn default() -> Self {
        MrfOptions {
            smoothness: 1.0,
            concave_discount: 2.0,
            epsilon: 1e-3,
            cycles: 4,
        }
    }
}

/// Concavity `c ∈ [0, 1]` of every edge of `graph.edges` (0 on boundary, convex and
/// non-manifold edges). Face normals are taken outwards when the signed volume is positive.
pub fn edge_concavity(mesh: &Mesh, graph: &MeshGraph) -> Vec<f64> {
    let mut faces_of: HashMap<(u32, u32), Vec<u32>> = HashMap::with_capacity(graph.edges.len());
    for (f, t) in mesh.faces.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            faces_of
                .entry((a.min(b), a.max(b)))
                .or_default()
                .push(f as u32);
        }
    }
    let outward = if mesh.signed_volume() < 0.0 {
        -1.0
    } else {
        1.0
    };
    graph
        .edges
        .iter()
        .map(|e| match faces_of.get(e).map(Vec::as_slice) {
            Some(&[f1, f2]) => {
                let n1 = mesh.face_normal(f1 as usize) * outward;
                let n2 = mesh.face_normal(f2 as usize) * outward;
                let c = |f: u32| {
                    let [a, b, c] = mesh.triangle(f as usize);
                    (a + b + c) / 3.0
                };
                let theta = n1.dot(n2).clamp(-1.0, 1.0).acos();
                let concave = (c(f2) - c(f1)).dot(n1) > 0.0;
                if concave {
                    (theta / std::f64::consts::FRAC_PI_2).min(1.0)
                } else {
                    0.0
                }
            }
            _ => 0.0,
        })
        .collect()
}

/// Smooth per-vertex class probabilities (`#V × 8`) into labels.
pub fn smooth(
    mesh: &Mesh,
    graph: &MeshGraph,
    probs: &[[f32; LABELS]],
    opts: &MrfOptions,
) -> Vec<i32> {
    let n = graph.len();
    let init: Vec<usize> = probs.iter().map(|p| argmax(p)).collect();
    if opts.smoothness <= 0.0 || n == 0 {
        return init.iter().map(|&l| l as i32).collect();
    }
    let mean_area = graph.area.iter().sum::<f64>() / n as f64;
    let unary: Vec<f64> = (0..n)
        .flat_map(|v| {
            let w = graph.area[v] / mean_area.max(f64::MIN_POSITIVE);
            probs[v]
                .iter()
                .map(move |&p| -w * (p as f64 + opts.epsilon).ln())
                .collect::<Vec<_>>()
        })
        .collect();
    let lengths: Vec<f64> = graph
        .edges
        .iter()
        .map(|&(a, b)| (mesh.positions[a as usize] - mesh.positions[b as usize]).length())
        .collect();
    let mean_len = lengths.iter().sum::<f64>() / lengths.len().max(1) as f64;
    let conc = edge_concavity(mesh, graph);
    let edges: Vec<(u32, u32, f64)> = graph
        .edges
        .iter()
        .zip(&lengths)
        .zip(&conc)
        .map(|((&(a, b), &l), &c)| {
            let w = opts.smoothness * l
                / mean_len.max(f64::MIN_POSITIVE)
                / (1.0 + opts.concave_discount * c);
            (a, b, w)
        })
        .collect();
    let cost = label_cost();
    let problem = MrfProblem {
        labels: LABELS,
        unary: &unary,
        edges: &edges,
        label_cost: &cost,
    };
    let (labels, _) = alpha_expansion(&problem, &init, opts.cycles);
    labels.iter().map(|&l| l as i32).collect()
}

/// Index of the largest entry.
pub fn argmax(p: &[f32]) -> usize {
    let mut best = 0;
    for (i, &x) in p.iter().enumerate() {
        if x > p[best] {
            best = i;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::shapes;

    #[test]
    fn removes_speckle_and_keeps_a_clean_split() {
        // Sphere split by z into "head" (z > 0) and "torso", with noisy probabilities.
        let m = shapes::icosphere(1.0, 3);
        let g = MeshGraph::new(&m);
        let mut probs = vec![[0.0f32; LABELS]; m.vertex_count()];
        let mut flipped = 0;
        for (v, p) in m.positions.iter().enumerate() {
            let truth = if p.z > 0.0 { 0 } else { 1 };
            // Every 7th vertex is wrongly but weakly predicted.
            let (a, b) = if v % 7 == 0 { (0.4, 0.6) } else { (0.8, 0.2) };
            if v % 7 == 0 {
                flipped += 1;
            }
            probs[v][truth] = a;
            probs[v][1 - truth] = b;
        }
        assert!(flipped > 50);
        let raw: Vec<i32> = probs.iter().map(|p| argmax(p) as i32).collect();
        let lab = smooth(&m, &g, &probs, &MrfOptions::default());
        let wrong = |l: &[i32]| {
            (0..m.vertex_count())
                .filter(|&v| l[v] != if m.positions[v].z > 0.0 { 0 } else { 1 })
                .count()
        };
        assert!(wrong(&raw) >= flipped);
        assert!(wrong(&lab) < 10, "{} wrong after smoothing", wrong(&lab));
        // Smoothing off returns the arg-max.
        let off = MrfOptions {
            smoothness: 0.0,
            ..Default::default()
        };
        assert_eq!(smooth(&m, &g, &probs, &off), raw);
    }

    #[test]
    fn concavity_of_a_box_is_zero_and_of_a_fold_positive() {
        let m = shapes::subdivided_box(bodymark_mesh::DVec3::ZERO, bodymark_mesh::DVec3::ONE, 3);
        let g = MeshGraph::new(&m);
        assert!(edge_concavity(&m, &g).iter().all(|&c| c == 0.0));
        // An L-shaped fold of two quads, oriented so the inside corner is concave.
        use bodymark_mesh::DVec3;
        let p = vec![
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(0.0, 0.0, 1.0),
            DVec3::new(0.0, 1.0, 1.0),
        ];
        // Floor (normal +z) and wall at x = 0 (normal +x): a valley along the y axis.
        let f = vec![[0, 2, 3], [0, 3, 1], [0, 1, 5], [0, 5, 4]];
        let fold = Mesh::new(p, f).unwrap();
        let g = MeshGraph::new(&fold);
        let c = edge_concavity(&fold, &g);
        let k = g.edges.iter().position(|&e| e == (0, 1)).unwrap();
        assert!(c[k] > 0.9, "{c:?}");
    }
}
