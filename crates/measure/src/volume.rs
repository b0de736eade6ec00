//! Volume and area of a closed surface, and of its labelled parts.
//!
//! The volume of a closed, outward-oriented triangle surface is the sum of the signed volumes
//! of the tetrahedra from any fixed point to its faces (the divergence theorem; e.g. Zhang &
//! Chen 2001, "Efficient feature extraction for 2D/3D objects in mesh representation", §2).
//! A part of the surface (the faces of one label) is closed by capping each of its boundary
//! loops with a fan from the loop's centroid; the two parts on either side of a loop share
//! that cap with opposite orientations, so the part volumes add up to the whole.

use bodymark_mesh::DVec3;

/// Signed volume of the tetrahedron `(o, a, b, c)` times 6.
fn tet6(o: DVec3, a: DVec3, b: DVec3, c: DVec3) -> f64 {
    (a - o).dot((b - o).cross(c - o))
}

/// Signed volume enclosed by the faces (positive for outward orientation).
pub fn signed_volume(positions: &[DVec3], faces: &[[u32; 3]]) -> f64 {
    let o = positions.first().copied().unwrap_or(DVec3::ZERO);
    faces
        .iter()
        .map(|t| {
            tet6(
                o,
                positions[t[0] as usize],
                positions[t[1] as usize],
                positions[t[2] as usize],
            )
        })
        .sum::<f64>()
        / 6.0
}

/// Volume of the faces of each label `0..labels` (`face_label[f]`, negative = none), every
/// part closed by fans over its boundary loops. Faces without a label count in no part.
pub fn part_volumes(
    positions: &[DVec3],
    faces: &[[u32; 3]],
    face_label: &[i32],
    labels: usize,
) -> Vec<f64> {
    let o = positions.first().copied().unwrap_or(DVec3::ZERO);
    let mut vol = vec![0.0; labels];
    let mut part_faces: Vec<Vec<[u32; 3]>> = vec![Vec::new(); labels];
    for (t, &l) in faces.iter().zip(face_label) {
        if l < 0 || l as usize >= labels {
            continue;
        }
        let p = t.map(|v| positions[v as usize]);
        vol[l as usize] += tet6(o, p[0], p[1], p[2]);
        part_faces[l as usize].push(*t);
    }
    for l in 0..labels {
        // each boundary loop of the part capped by a fan from its centroid, against the
        // boundary's direction: triangles (c, b, a)
        for lp in bodymark_mesh::holes::face_boundary_loops(&part_faces[l]) {
            let c = lp.iter().map(|&v| positions[v as usize]).sum::<DVec3>() / lp.len() as f64;
            for k in 0..lp.len() {
                let (a, b) = (lp[k], lp[(k + 1) % lp.len()]);
                vol[l] += tet6(o, c, positions[b as usize], positions[a as usize]);
            }
        }
        vol[l] /= 6.0;
    }
    vol
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::shapes;

    #[test]
    fn halves_of_a_sphere_add_up_and_each_is_a_closed_hemisphere() {
        let m = shapes::icosphere(1.0, 5);
        let total = signed_volume(&m.positions, &m.faces);
        let exact = 4.0 / 3.0 * std::f64::consts::PI;
        assert!((total - exact).abs() < 0.002 * exact, "{total}");
        let lab: Vec<i32> = m
            .faces
            .iter()
            .map(|t| {
                let z: f64 = t.iter().map(|&v| m.positions[v as usize].z).sum();
                i32::from(z > 0.9)
            })
            .collect();
        let v = part_volumes(&m.positions, &m.faces, &lab, 2);
        assert!((v[0] + v[1] - total).abs() < 1e-9 * total);
        // the cap at z = h (~0.3) closes the upper piece: a spherical cap of height 1 - h
        let h: f64 = {
            let mut zs: Vec<f64> = Vec::new();
            for (t, &l) in m.faces.iter().zip(&lab) {
                if l == 1 {
                    zs.extend(t.iter().map(|&v| m.positions[v as usize].z));
                }
            }
            zs.iter().copied().fold(f64::INFINITY, f64::min)
        };
        let cap = std::f64::consts::PI * (1.0 - h).powi(2) * (3.0 - (1.0 - h)) / 3.0;
        assert!((v[1] - cap).abs() < 0.05 * cap, "{} vs {cap} (h {h})", v[1]);
        // moving the reference point changes nothing
        let shifted: Vec<DVec3> = m
            .positions
            .iter()
            .map(|p| *p + DVec3::new(5.0, -3.0, 2.0))
            .collect();
        let w = part_volumes(&shifted, &m.faces, &lab, 2);
        assert!((w[1] - v[1]).abs() < 1e-9);
    }
}
