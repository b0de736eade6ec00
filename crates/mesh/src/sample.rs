//! Points spread over a surface, the way a scanner that records only points sees it.

use crate::{DVec3, Mesh};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A point on a surface with the face it lies on and that face's unit normal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceSample {
    /// The position.
    pub position: DVec3,
    /// The unit normal of its face.
    pub normal: DVec3,
    /// The face it lies on.
    pub face: u32,
}

/// `n` points drawn uniformly by area over `mesh` (Turk 1990, "Generating random points in
/// triangles"), deterministic for `seed`. Empty when the mesh has no area or `n` is 0.
pub fn sample_surface(mesh: &Mesh, n: usize, seed: u64) -> Vec<SurfaceSample> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    sample_surface_with(mesh, n, || rng.random::<f64>())
}

/// [`sample_surface`] drawing its uniform numbers in `[0, 1)` from `uniform` (three per
/// point: the face, then the two barycentric draws), for callers with their own generator.
pub fn sample_surface_with(
    mesh: &Mesh,
    n: usize,
    mut uniform: impl FnMut() -> f64,
) -> Vec<SurfaceSample> {
    let mut cum = Vec::with_capacity(mesh.face_count());
    let mut total = 0.0;
    for f in 0..mesh.face_count() {
        let a = mesh.face_area(f);
        total += if a.is_finite() { a } else { 0.0 };
        cum.push(total);
    }
    if total <= 0.0 || n == 0 {
        return Vec::new();
    }
    (0..n)
        .map(|_| {
            let u = uniform() * total;
            let f = cum.partition_point(|&c| c <= u).min(cum.len() - 1);
            let (r1, r2) = (uniform().sqrt(), uniform());
            let [a, b, c] = mesh.triangle(f);
            SurfaceSample {
                position: a * (1.0 - r1) + b * (r1 * (1.0 - r2)) + c * (r1 * r2),
                normal: mesh.face_normal(f),
                face: f as u32,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_lie_on_the_surface_and_follow_area() {
        // Two triangles of areas 1 and 3 in the plane z = 0.
        let mesh = Mesh::new(
            vec![
                DVec3::ZERO,
                DVec3::new(2.0, 0.0, 0.0),
                DVec3::new(0.0, 1.0, 0.0),
                DVec3::new(10.0, 0.0, 0.0),
                DVec3::new(16.0, 0.0, 0.0),
                DVec3::new(10.0, 1.0, 0.0),
            ],
            vec![[0, 1, 2], [3, 4, 5]],
        )
        .unwrap();
        let s = sample_surface(&mesh, 8000, 7);
        assert_eq!(s.len(), 8000);
        assert!(s
            .iter()
            .all(|p| p.position.z == 0.0 && (p.normal - DVec3::Z).length() < 1e-12));
        let in_second = s.iter().filter(|p| p.face == 1).count() as f64 / 8000.0;
        assert!((in_second - 0.75).abs() < 0.03, "{in_second}");
        // Inside their triangles.
        assert!(s.iter().filter(|p| p.face == 0).all(|p| p.position.x >= 0.0
            && p.position.y >= 0.0
            && p.position.x / 2.0 + p.position.y <= 1.0 + 1e-12));
        assert_eq!(s, sample_surface(&mesh, 8000, 7));
        assert!(sample_surface(&mesh, 0, 7).is_empty());
    }
}
