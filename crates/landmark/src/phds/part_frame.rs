//! A body frame from the 14 labelled segments, for the orientation-dependent descriptors.

use bodymark_mesh::{DMat3, DVec3, Mesh};

/// A right-handed body frame: `up` (towards the head), `front` (the way the chest faces) and
/// the subject's `left = up × front`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PartFrame {
    /// Area-weighted centroid of the torso.
    pub origin: DVec3,
    /// Unit vector towards the subject's front.
    pub front: DVec3,
    /// Unit vector towards the subject's left.
    pub left: DVec3,
    /// Unit vector towards the head.
    pub up: DVec3,
}

impl PartFrame {
    /// The rotation taking world vectors to body coordinates `(front, left, up)`.
    pub fn to_body(&self) -> DMat3 {
        DMat3::from_cols(self.front, self.left, self.up).transpose()
    }
}

/// Area and area-weighted centroid of each of the 14 segments.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PartMoments {
    /// Area-weighted sum of the positions, per segment.
    sum: [DVec3; 14],
    /// Area of each segment (sum of its vertex areas; negative areas count as 0).
    pub area: [f64; 14],
}

impl PartMoments {
    /// The moments of `labels` (`parts14` index per vertex, `-1` = none) with `vertex_areas`.
    pub fn new(mesh: &Mesh, labels: &[i32], vertex_areas: &[f64]) -> PartMoments {
        let mut sum = [DVec3::ZERO; 14];
        let mut area = [0.0f64; 14];
        for (v, &l) in labels.iter().enumerate() {
            if (0..14).contains(&l) {
                let a = vertex_areas[v].max(0.0);
                sum[l as usize] += mesh.positions[v] * a;
                area[l as usize] += a;
            }
        }
        PartMoments { sum, area }
    }

    /// The centroid of segment `i`, `None` when it has no area (or `i` is not a segment).
    pub fn centroid(&self, i: usize) -> Option<DVec3> {
        (i < 14 && self.area[i] > 0.0).then(|| self.sum[i] / self.area[i])
    }
}

/// The body frame of a mesh whose vertices carry `parts14` labels (index into
/// `catalog::PARTS14`, `-1` = none).
///
/// `up` points from the torso's centroid to the head's; `left` is the sum of the
/// left-minus-right centroid differences of the upper arms and thighs, made orthogonal to
/// `up`; `front = left × up`. Because the segments already say which side is which (paper
/// 000 §3.2 breaks the symmetry before PHDS), the frame follows the labels: with correct
/// labels it is correct in any pose in which the trunk is not folded onto itself.
///
/// # Returns
/// `None` when the head, the torso or both left/right pairs are missing, or the directions
/// are degenerate.
pub fn frame_from_parts(mesh: &Mesh, labels: &[i32], vertex_areas: &[f64]) -> Option<PartFrame> {
    let parts = PartMoments::new(mesh, labels, vertex_areas);
    let centroid = |i: usize| parts.centroid(i);
    let head = centroid(0)?;
    let torso = centroid(1)?;
    let up = (head - torso).normalize_or_zero();
    if up == DVec3::ZERO {
        return None;
    }
    // upper_arm_l/r = 2/3, thigh_l/r = 8/9.
    let mut left = DVec3::ZERO;
    for (l, r) in [(2, 3), (8, 9), (4, 5), (10, 11)] {
        if let (Some(a), Some(b)) = (centroid(l), centroid(r)) {
            let d = a - b;
            left += d - up * d.dot(up);
        }
    }
    let left = left.normalize_or_zero();
    if left == DVec3::ZERO {
        return None;
    }
    let front = left.cross(up).normalize();
    Some(PartFrame {
        origin: torso,
        front,
        left,
        up,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::DQuat;

    /// Points standing for segments: head above the torso, left limbs at +y.
    fn figure() -> (Mesh, Vec<i32>) {
        let pts = [
            (DVec3::new(0.0, 0.0, 1.7), 0),
            (DVec3::new(0.0, 0.0, 1.2), 1),
            (DVec3::new(0.0, 0.25, 1.3), 2),
            (DVec3::new(0.0, -0.25, 1.3), 3),
            (DVec3::new(0.05, 0.1, 0.6), 8),
            (DVec3::new(0.05, -0.1, 0.6), 9),
        ];
        let mesh = Mesh {
            positions: pts.iter().map(|p| p.0).collect(),
            ..Default::default()
        };
        (mesh, pts.iter().map(|p| p.1).collect())
    }

    #[test]
    fn frame_follows_the_labels_under_rotation() {
        let (mut mesh, labels) = figure();
        let areas = vec![1.0; labels.len()];
        let f = frame_from_parts(&mesh, &labels, &areas).unwrap();
        assert!((f.up - DVec3::Z).length() < 1e-12);
        assert!((f.left - DVec3::Y).length() < 1e-12);
        assert!((f.front - DVec3::X).length() < 1e-12);
        let q = DQuat::from_euler(bodymark_mesh::glam::EulerRot::XYZ, 0.3, -1.2, 2.0);
        mesh.transform(DMat3::from_quat(q), DVec3::new(5.0, 1.0, 0.0));
        let g = frame_from_parts(&mesh, &labels, &areas).unwrap();
        assert!((g.up - q * DVec3::Z).length() < 1e-12);
        assert!((g.front - q * DVec3::X).length() < 1e-12);
        let r = g.to_body();
        assert!((r * g.left - DVec3::Y).length() < 1e-12);
        // Without a head there is no frame.
        let no_head: Vec<i32> = labels
            .iter()
            .map(|&l| if l == 0 { -1 } else { l })
            .collect();
        assert!(frame_from_parts(&mesh, &no_head, &areas).is_none());
    }
}
