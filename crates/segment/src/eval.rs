//! Scoring a segmentation against ground truth: area-weighted accuracy, left/right
//! correctness of the symmetric segments, body-frame angles.

use bodymark_data::catalog::parts14_to_parts8;
use bodymark_mesh::Mesh;
use serde::{Deserialize, Serialize};

/// One third of the area of the faces around each vertex.
pub fn vertex_areas(mesh: &Mesh) -> Vec<f64> {
    let mut a = vec![0.0; mesh.vertex_count()];
    for (f, t) in mesh.faces.iter().enumerate() {
        let x = mesh.face_area(f) / 3.0;
        for &v in t {
            a[v as usize] += x;
        }
    }
    a
}

/// Area-weighted fraction of the labelled surface (`truth ≥ 0`) where `pred == truth`.
///
/// # Panics
/// If the label vectors are not `#V` long.
pub fn area_accuracy(mesh: &Mesh, truth: &[i32], pred: &[i32]) -> f64 {
    assert_eq!(truth.len(), mesh.vertex_count());
    assert_eq!(pred.len(), mesh.vertex_count());
    let a = vertex_areas(mesh);
    let (mut ok, mut all) = (0.0, 0.0);
    for v in 0..a.len() {
        if truth[v] >= 0 {
            all += a[v];
            if pred[v] == truth[v] {
                ok += a[v];
            }
        }
    }
    if all > 0.0 {
        ok / all
    } else {
        0.0
    }
}

/// The left/right verdict of one body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LeftRight {
    /// `true` when no symmetric segment took the wrong side.
    pub correct: bool,
    /// `parts14` labels (truth) of the segments that took the wrong side.
    pub swapped: Vec<usize>,
    /// Per judged segment: area fraction with the right side, among its vertices whose
    /// `parts8` label is right.
    pub fractions: Vec<(usize, f64)>,
}

/// Judge left/right: for each symmetric `parts14` segment of the truth, look at its vertices
/// whose predicted `parts8` label is right; the segment is swapped when less than half of
/// that area has the right side. Segments with less than 30% of their area right in
/// `parts8` are not judged.
///
/// # Panics
/// If the label vectors are not `#V` long.
pub fn left_right(mesh: &Mesh, truth14: &[i32], pred14: &[i32]) -> LeftRight {
    assert_eq!(truth14.len(), mesh.vertex_count());
    assert_eq!(pred14.len(), mesh.vertex_count());
    let a = vertex_areas(mesh);
    let mut all = [0.0f64; 14];
    let mut same8 = [0.0f64; 14];
    let mut same14 = [0.0f64; 14];
    for v in 0..a.len() {
        let t = truth14[v];
        if !(2..14).contains(&t) {
            continue;
        }
        let t = t as usize;
        all[t] += a[v];
        let p = pred14[v];
        if p >= 0 && parts14_to_parts8(p as usize) == parts14_to_parts8(t) {
            same8[t] += a[v];
            if p as usize == t {
                same14[t] += a[v];
            }
        }
    }
    let mut swapped = Vec::new();
    let mut fractions = Vec::new();
    for t in 2..14 {
        if all[t] <= 0.0 || same8[t] < 0.3 * all[t] {
            continue;
        }
        let f = same14[t] / same8[t];
        fractions.push((t, f));
        if f < 0.5 {
            swapped.push(t);
        }
    }
    LeftRight {
        correct: swapped.is_empty(),
        swapped,
        fractions,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accuracy_and_swaps() {
        let m = bodymark_mesh::shapes::icosphere(1.0, 2);
        let n = m.vertex_count();
        let truth: Vec<i32> = m
            .positions
            .iter()
            .map(|p| if p.x > 0.0 { 2 } else { 3 })
            .collect();
        assert_eq!(area_accuracy(&m, &truth, &truth), 1.0);
        let swapped: Vec<i32> = truth.iter().map(|&t| if t == 2 { 3 } else { 2 }).collect();
        let lr = left_right(&m, &truth, &swapped);
        assert!(!lr.correct);
        assert_eq!(lr.swapped, vec![2, 3]);
        assert!(left_right(&m, &truth, &truth).correct);
        // parts8 view of the swap is still perfect.
        let t8: Vec<i32> = truth
            .iter()
            .map(|&t| parts14_to_parts8(t as usize) as i32)
            .collect();
        let s8: Vec<i32> = swapped
            .iter()
            .map(|&t| parts14_to_parts8(t as usize) as i32)
            .collect();
        assert_eq!(area_accuracy(&m, &t8, &s8), 1.0);
        assert_eq!(n, truth.len());
    }
}
