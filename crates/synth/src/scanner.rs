//! A virtual booth scanner: which faces cameras around the subject see (the rest become
//! holes), and small debris.

use bodymark_mesh::{shapes, DVec3, Mesh};
use rand::Rng;

/// Camera image size (pixels) used for visibility.
const W: usize = 256;
const H: usize = 384;

/// Visibility of each face from `cameras` pinhole cameras placed in a ring around the body's
/// vertical (Z) axis at 2.2 × the body height's half from it, alternating between hip and
/// head height, with a random start angle. A face is kept when its centroid passes the depth
/// test (within 4 mm) of at least one camera it faces. Soles, the top of the head, armpits
/// and the crotch are typically not seen.
pub fn visible_faces<R: Rng>(mesh: &Mesh, cameras: usize, rng: &mut R) -> Vec<bool> {
    let start: f64 = rng.random_range(0.0..std::f64::consts::TAU);
    let n = cameras.max(1);
    let views: Vec<(f64, f64)> = (0..n)
        .map(|k| {
            (
                start + std::f64::consts::TAU * k as f64 / n as f64,
                if k % 2 == 0 { 0.45 } else { 0.85 },
            )
        })
        .collect();
    visible_from(mesh, &views)
}

/// Visibility of each face from one side only, as a single depth camera (or a handheld scan
/// from one side) sees the body: two cameras at hip and head height at `azimuth` (radians
/// about Z; the synthetic bodies face −Y, so −π/2 is the front and π/2 the back).
pub fn single_view(mesh: &Mesh, azimuth: f64) -> Vec<bool> {
    visible_from(mesh, &[(azimuth, 0.45), (azimuth, 0.85)])
}

/// Visibility from cameras at `(azimuth, height as a share of the body's)` on the ring.
fn visible_from(mesh: &Mesh, views: &[(f64, f64)]) -> Vec<bool> {
    let nf = mesh.faces.len();
    let mut keep = vec![false; nf];
    let Some(bb) = mesh.bounding_box() else {
        return keep;
    };
    let centre = bb.center();
    let height = bb.extent().z.max(1e-6);
    let dist = 1.1 * height + 0.5 * bb.extent().x.max(bb.extent().y);
    let normals = mesh.face_normals();
    let cents: Vec<DVec3> = (0..nf)
        .map(|f| {
            let [a, b, c] = mesh.triangle(f);
            (a + b + c) / 3.0
        })
        .collect();
    for &(az, at) in views {
        let z = bb.min.z + height * at;
        let eye = DVec3::new(centre.x + dist * az.cos(), centre.y + dist * az.sin(), z);
        let fwd = (DVec3::new(centre.x, centre.y, z) - eye).normalize();
        let right = fwd.cross(DVec3::Z).normalize();
        let up = right.cross(fwd);
        // focal length so that the body's height fills the image
        let f = (H as f64 * 0.48) / (0.55 * height / dist);
        let project = |p: DVec3| -> Option<(f64, f64, f64)> {
            let r = p - eye;
            let d = r.dot(fwd);
            if d <= 1e-6 {
                return None;
            }
            Some((
                W as f64 * 0.5 + f * r.dot(right) / d,
                H as f64 * 0.5 - f * r.dot(up) / d,
                d,
            ))
        };
        let mut depth = vec![f64::INFINITY; W * H];
        for fi in 0..nf {
            let [a, b, c] = mesh.triangle(fi);
            let (Some(pa), Some(pb), Some(pc)) = (project(a), project(b), project(c)) else {
                continue;
            };
            let x0 = pa.0.min(pb.0).min(pc.0).floor().max(0.0) as usize;
            let x1 = (pa.0.max(pb.0).max(pc.0).ceil() as usize).min(W - 1);
            let y0 = pa.1.min(pb.1).min(pc.1).floor().max(0.0) as usize;
            let y1 = (pa.1.max(pb.1).max(pc.1).ceil() as usize).min(H - 1);
            let area = (pb.0 - pa.0) * (pc.1 - pa.1) - (pc.0 - pa.0) * (pb.1 - pa.1);
            if area.abs() < 1e-12 {
                continue;
            }
            for y in y0..=y1 {
                for x in x0..=x1 {
                    let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                    let w0 = ((pb.0 - px) * (pc.1 - py) - (pc.0 - px) * (pb.1 - py)) / area;
                    let w1 = ((pc.0 - px) * (pa.1 - py) - (pa.0 - px) * (pc.1 - py)) / area;
                    let w2 = 1.0 - w0 - w1;
                    if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                        continue;
                    }
                    let d = w0 * pa.2 + w1 * pb.2 + w2 * pc.2;
                    let slot = &mut depth[y * W + x];
                    if d < *slot {
                        *slot = d;
                    }
                }
            }
        }
        for fi in 0..nf {
            if keep[fi] || normals[fi].dot(eye - cents[fi]) <= 0.0 {
                continue;
            }
            if let Some((x, y, d)) = project(cents[fi]) {
                if x >= 0.0 && y >= 0.0 && (x as usize) < W && (y as usize) < H {
                    // nearest pixel and its neighbours (small triangles may miss pixel centres)
                    let (xi, yi) = (x as usize, y as usize);
                    let mut zb = f64::INFINITY;
                    for yy in yi.saturating_sub(1)..=(yi + 1).min(H - 1) {
                        for xx in xi.saturating_sub(1)..=(xi + 1).min(W - 1) {
                            zb = zb.min(depth[yy * W + xx]);
                        }
                    }
                    if d <= zb + 0.004 + 0.002 * d {
                        keep[fi] = true;
                    }
                }
            }
        }
    }
    keep
}

/// Add 1–4 small disconnected blobs (icospheres of 0.5–3 cm radius) within 30 cm of the body;
/// their vertices get label −1.
pub fn add_debris<R: Rng>(mesh: &mut Mesh, labels: &mut Vec<i32>, rng: &mut R) {
    let Some(bb) = mesh.bounding_box() else {
        return;
    };
    let n = rng.random_range(1..=4);
    for _ in 0..n {
        let r = rng.random_range(0.005..0.03);
        let s = shapes::icosphere(r, 1);
        let side = if rng.random_bool(0.5) {
            bb.max.x + rng.random_range(0.05..0.3)
        } else {
            bb.min.x - rng.random_range(0.05..0.3)
        };
        let c = DVec3::new(
            side,
            rng.random_range(bb.min.y..bb.max.y),
            rng.random_range(bb.min.z..bb.max.z),
        );
        let base = mesh.positions.len() as u32;
        mesh.positions.extend(s.positions.iter().map(|p| *p + c));
        mesh.faces
            .extend(s.faces.iter().map(|f| f.map(|v| v + base)));
        labels.extend(std::iter::repeat_n(-1, s.positions.len()));
    }
    mesh.normals = None;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_single_front_view_sees_the_front_only() {
        let mut sphere = shapes::icosphere(0.5, 4);
        // Stand it up as a body would: 1.7 tall.
        for p in &mut sphere.positions {
            p.z = (p.z + 0.5) * 1.7;
        }
        let normals = sphere.face_normals();
        let front = single_view(&sphere, -std::f64::consts::FRAC_PI_2);
        let back = single_view(&sphere, std::f64::consts::FRAC_PI_2);
        let facing = |keep: &[bool], dir: f64| {
            let (mut toward, mut away) = (0, 0);
            for (f, &k) in keep.iter().enumerate() {
                if k {
                    if normals[f].y * dir > 0.0 {
                        toward += 1;
                    } else {
                        away += 1;
                    }
                }
            }
            (toward, away)
        };
        let (t, a) = facing(&front, -1.0);
        assert!(
            t > sphere.faces.len() / 5 && a * 50 < t,
            "front: {t} toward, {a} away"
        );
        let (t, a) = facing(&back, 1.0);
        assert!(
            t > sphere.faces.len() / 5 && a * 50 < t,
            "back: {t} toward, {a} away"
        );
        assert!(
            front.iter().zip(&back).filter(|(a, b)| **a && **b).count() * 20 < sphere.faces.len()
        );
    }
}
