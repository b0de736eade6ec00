//! The z-buffered triangle rasteriser.
//!
//! Scan conversion with edge functions over each triangle's pixel bounding box (Pineda 1988,
//! "A parallel algorithm for polygon rasterization"), sampling at pixel centres, with a
//! depth test per sample. Both windings are drawn (scans have holes through which the inside
//! shows). The result is a G-buffer — nearest depth and face per sample — that the shading
//! pass turns into colours; barycentric coordinates are recomputed there from the face.

use rayon::prelude::*;

/// Face id of a sample that no triangle covers.
pub(crate) const NO_FACE: u32 = u32::MAX;

/// Nearest depth and face id per sample, `width × height`, row-major from the top, and the
/// edge-function set-up of every face that covers a sample.
pub(crate) struct GBuffer {
    pub width: usize,
    pub height: usize,
    /// Depth towards the camera (larger = nearer); `-inf` where empty.
    pub depth: Vec<f32>,
    /// Face covering the sample, or [`NO_FACE`].
    pub face: Vec<u32>,
    /// Set-up per face (`None` for faces off-screen or degenerate on screen).
    pub setups: Vec<Option<TriangleSetup>>,
}

/// Edge-function set-up of one screen triangle.
#[derive(Clone, Copy)]
pub(crate) struct TriangleSetup {
    /// `w_i(x, y) = a_i·x + b_i·y + c_i`, normalised so that the three sum to one.
    a: [f64; 3],
    b: [f64; 3],
    c: [f64; 3],
}

impl TriangleSetup {
    /// Set-up for screen points `p0, p1, p2` (x, y); `None` for a degenerate triangle.
    #[inline]
    pub fn new(p: [[f64; 3]; 3]) -> Option<TriangleSetup> {
        let area =
            (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[1][1] - p[0][1]) * (p[2][0] - p[0][0]);
        if area.is_nan() || area.abs() <= 1e-12 {
            return None;
        }
        let inv = 1.0 / area;
        let mut a = [0.0; 3];
        let mut b = [0.0; 3];
        let mut c = [0.0; 3];
        for i in 0..3 {
            // Weight of corner i: edge function of the opposite edge (j → k).
            let (j, k) = ((i + 1) % 3, (i + 2) % 3);
            let (xj, yj, xk, yk) = (p[j][0], p[j][1], p[k][0], p[k][1]);
            a[i] = (yj - yk) * inv;
            b[i] = (xk - xj) * inv;
            c[i] = (xj * yk - xk * yj) * inv;
        }
        Some(TriangleSetup { a, b, c })
    }

    /// Barycentric coordinates of `(x, y)`.
    #[inline]
    pub fn bary(&self, x: f64, y: f64) -> [f64; 3] {
        [
            self.a[0] * x + self.b[0] * y + self.c[0],
            self.a[1] * x + self.b[1] * y + self.c[1],
            self.a[2] * x + self.b[2] * y + self.c[2],
        ]
    }

    /// Distance in pixels from `(x, y)` to the line of the edge opposite corner `i`, given the
    /// barycentric weight `w_i` there.
    #[inline]
    pub fn edge_distance(&self, i: usize, w: f64) -> f64 {
        w.abs() / (self.a[i] * self.a[i] + self.b[i] * self.b[i]).sqrt()
    }
}

/// Rows per band of parallel rasterisation.
const BAND: usize = 32;

/// Rasterise `faces` over screen-space vertices `screen` (`[x, y, depth]`, pixels, y down)
/// into a `width × height` G-buffer.
///
/// Faces are binned into horizontal bands that are rasterised in parallel, each band taking
/// its faces in mesh order, so the result does not depend on the number of threads.
pub(crate) fn rasterize(
    screen: &[[f64; 3]],
    faces: &[[u32; 3]],
    width: usize,
    height: usize,
) -> GBuffer {
    // Per face: set-up and the inclusive pixel-centre box it can cover.
    let prepared: Vec<Option<(TriangleSetup, [usize; 4])>> = faces
        .par_iter()
        .map(|tri| {
            let p = [
                screen[tri[0] as usize],
                screen[tri[1] as usize],
                screen[tri[2] as usize],
            ];
            let xmin = p[0][0].min(p[1][0]).min(p[2][0]);
            let xmax = p[0][0].max(p[1][0]).max(p[2][0]);
            let ymin = p[0][1].min(p[1][1]).min(p[2][1]);
            let ymax = p[0][1].max(p[1][1]).max(p[2][1]);
            // Sample centres at i + 0.5 inside [xmin, xmax].
            let x0 = (xmin - 0.5).ceil().max(0.0);
            let x1 = (xmax - 0.5).floor().min(width as f64 - 1.0);
            let y0 = (ymin - 0.5).ceil().max(0.0);
            let y1 = (ymax - 0.5).floor().min(height as f64 - 1.0);
            if !(x0 <= x1 && y0 <= y1) {
                return None;
            }
            let t = TriangleSetup::new(p)?;
            Some((t, [x0 as usize, x1 as usize, y0 as usize, y1 as usize]))
        })
        .collect();
    let bands = height.div_ceil(BAND);
    let mut bins: Vec<Vec<u32>> = vec![Vec::new(); bands];
    for (f, prep) in prepared.iter().enumerate() {
        if let Some((_, [_, _, y0, y1])) = prep {
            for bin in &mut bins[y0 / BAND..=y1 / BAND] {
                bin.push(f as u32);
            }
        }
    }
    let mut depth = vec![f32::NEG_INFINITY; width * height];
    let mut face = vec![NO_FACE; width * height];
    // Samples on an edge belong to both triangles; the tolerance closes rounding cracks.
    const EPS: f64 = -1e-9;
    depth
        .par_chunks_mut(width * BAND)
        .zip(face.par_chunks_mut(width * BAND))
        .zip(bins.par_iter())
        .enumerate()
        .for_each(|(band, ((depth, face), bin))| {
            let row0 = band * BAND;
            let row1 = (row0 + BAND).min(height) - 1;
            for &f in bin {
                let Some((t, [x0, x1, y0, y1])) = &prepared[f as usize] else {
                    continue;
                };
                let tri = faces[f as usize];
                let z = [
                    screen[tri[0] as usize][2],
                    screen[tri[1] as usize][2],
                    screen[tri[2] as usize][2],
                ];
                for y in (*y0).max(row0)..=(*y1).min(row1) {
                    let sy = y as f64 + 0.5;
                    let row = (y - row0) * width;
                    for x in *x0..=*x1 {
                        let w = t.bary(x as f64 + 0.5, sy);
                        if w[0] < EPS || w[1] < EPS || w[2] < EPS {
                            continue;
                        }
                        let d = (w[0] * z[0] + w[1] * z[1] + w[2] * z[2]) as f32;
                        let i = row + x;
                        if d > depth[i] {
                            depth[i] = d;
                            face[i] = f;
                        }
                    }
                }
            }
        });
    GBuffer {
        width,
        height,
        depth,
        face,
        setups: prepared.into_iter().map(|p| p.map(|(t, _)| t)).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_covers_its_pixels_and_depth_test_keeps_the_nearest() {
        // Two triangles forming the square [2, 6] × [1, 5] at depth 0 and one nearer triangle.
        let screen = vec![
            [2.0, 1.0, 0.0],
            [6.0, 1.0, 0.0],
            [6.0, 5.0, 0.0],
            [2.0, 5.0, 0.0],
            [0.0, 0.0, 1.0],
            [10.0, 0.0, 1.0],
            [0.0, 10.0, 1.0],
        ];
        let faces = vec![[0, 1, 2], [0, 2, 3]];
        let g = rasterize(&screen, &faces, 10, 8);
        let covered = g.face.iter().filter(|&&f| f != NO_FACE).count();
        assert_eq!(covered, 16, "a 4×4 square covers 16 pixel centres");
        // Pixel (2, 1) has its centre (2.5, 1.5) inside; (1, 1) and (6, 1) are outside.
        assert_ne!(g.face[10 + 2], NO_FACE);
        assert_eq!(g.face[10 + 1], NO_FACE);
        assert_eq!(g.face[10 + 6], NO_FACE);
        let with_near = rasterize(&screen, &[[0, 1, 2], [0, 2, 3], [4, 5, 6]], 10, 8);
        // The near triangle covers x + y < 10 and wins there.
        assert_eq!(with_near.face[2 * 10 + 3], 2);
        assert_eq!(with_near.depth[2 * 10 + 3], 1.0);
        // Order does not matter.
        let rev = rasterize(&screen, &[[4, 5, 6], [0, 2, 3], [0, 1, 2]], 10, 8);
        assert_eq!(rev.depth, with_near.depth);
    }

    /// Every sample against every triangle, no binning: the reference for [`rasterize`].
    fn brute_force(screen: &[[f64; 3]], faces: &[[u32; 3]], w: usize, h: usize) -> Vec<u32> {
        let mut depth = vec![f32::NEG_INFINITY; w * h];
        let mut face = vec![NO_FACE; w * h];
        for (f, tri) in faces.iter().enumerate() {
            let p = [
                screen[tri[0] as usize],
                screen[tri[1] as usize],
                screen[tri[2] as usize],
            ];
            let Some(t) = TriangleSetup::new(p) else {
                continue;
            };
            for y in 0..h {
                for x in 0..w {
                    let b = t.bary(x as f64 + 0.5, y as f64 + 0.5);
                    if b.iter().any(|&v| v < -1e-9) {
                        continue;
                    }
                    let d = (b[0] * p[0][2] + b[1] * p[1][2] + b[2] * p[2][2]) as f32;
                    if d > depth[y * w + x] {
                        depth[y * w + x] = d;
                        face[y * w + x] = f as u32;
                    }
                }
            }
        }
        face
    }

    #[test]
    fn banded_rasteriser_matches_brute_force() {
        // A projected sphere with random-ish depth perturbations, across several bands.
        let mesh = bodymark_mesh::shapes::icosphere(1.0, 3);
        let (w, h) = (90, 101);
        let screen: Vec<[f64; 3]> = mesh
            .positions
            .iter()
            .enumerate()
            .map(|(i, p)| {
                [
                    45.0 + 40.0 * p.x,
                    50.0 - 48.0 * p.z,
                    -p.y + 0.01 * ((i * 7919 % 13) as f64),
                ]
            })
            .collect();
        let g = rasterize(&screen, &mesh.faces, w, h);
        assert_eq!(g.face, brute_force(&screen, &mesh.faces, w, h));
        assert!(g.face.iter().filter(|&&f| f != NO_FACE).count() > 4000);
    }

    #[test]
    fn barycentrics_and_edge_distance() {
        let t = TriangleSetup::new([[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [0.0, 4.0, 0.0]]).unwrap();
        let w = t.bary(1.0, 1.0);
        assert!(
            (w[0] - 0.5).abs() < 1e-12
                && (w[1] - 0.25).abs() < 1e-12
                && (w[2] - 0.25).abs() < 1e-12
        );
        // Distance from (1, 1) to the edge y = 0 (opposite corner 2) is 1.
        assert!((t.edge_distance(2, w[2]) - 1.0).abs() < 1e-12);
        // Distance to the hypotenuse x + y = 4 (opposite corner 0) is 2/√2.
        assert!((t.edge_distance(0, w[0]) - 2f64.sqrt()).abs() < 1e-12);
        assert!(TriangleSetup::new([[0.0, 0.0, 0.0], [1.0, 1.0, 0.0], [2.0, 2.0, 0.0]]).is_none());
    }
}
