//! Antialiased 2-D drawing on a finished picture: shapes given by signed distance functions
//! (negative inside, in pixels), with coverage `clamp(0.5 − d, 0, 1)` at each pixel centre.

use crate::Image;

/// Fill the shape `sdf < 0` over the box `[x0, x1] × [y0, y1]` with `color` at opacity `alpha`.
pub(crate) fn fill_sdf(
    img: &mut Image,
    bbox: [f64; 4],
    sdf: impl Fn(f64, f64) -> f64,
    color: [u8; 3],
    alpha: f32,
) {
    let x0 = (bbox[0] - 1.0).floor().max(0.0) as i64;
    let y0 = (bbox[1] - 1.0).floor().max(0.0) as i64;
    let x1 = ((bbox[2] + 1.0).ceil() as i64).min(i64::from(img.width) - 1);
    let y1 = ((bbox[3] + 1.0).ceil() as i64).min(i64::from(img.height) - 1);
    for y in y0..=y1 {
        for x in x0..=x1 {
            let d = sdf(x as f64 + 0.5, y as f64 + 0.5);
            let cov = (0.5 - d).clamp(0.0, 1.0) as f32;
            if cov > 0.0 {
                img.blend_pixel(x, y, color, cov * alpha);
            }
        }
    }
}

/// Distance from `p` to the segment `a–b`.
pub(crate) fn segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (abx, aby) = (b[0] - a[0], b[1] - a[1]);
    let (apx, apy) = (p[0] - a[0], p[1] - a[1]);
    let len2 = abx * abx + aby * aby;
    let t = if len2 > 0.0 {
        ((apx * abx + apy * aby) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (dx, dy) = (apx - t * abx, apy - t * aby);
    (dx * dx + dy * dy).sqrt()
}

/// A line segment of the given width with round caps.
pub(crate) fn line(
    img: &mut Image,
    a: [f64; 2],
    b: [f64; 2],
    width: f64,
    color: [u8; 3],
    alpha: f32,
) {
    let r = 0.5 * width;
    let bbox = [
        a[0].min(b[0]) - r,
        a[1].min(b[1]) - r,
        a[0].max(b[0]) + r,
        a[1].max(b[1]) + r,
    ];
    fill_sdf(
        img,
        bbox,
        |x, y| segment_distance([x, y], a, b) - r,
        color,
        alpha,
    );
}

/// A filled disc.
#[cfg(test)]
pub(crate) fn disc(img: &mut Image, c: [f64; 2], r: f64, color: [u8; 3], alpha: f32) {
    let bbox = [c[0] - r, c[1] - r, c[0] + r, c[1] + r];
    fill_sdf(
        img,
        bbox,
        |x, y| ((x - c[0]).powi(2) + (y - c[1]).powi(2)).sqrt() - r,
        color,
        alpha,
    );
}

/// A filled axis-aligned rectangle `[x0, x1] × [y0, y1]` with antialiased edges.
pub(crate) fn rect(img: &mut Image, r: [f64; 4], color: [u8; 3], alpha: f32) {
    fill_sdf(
        img,
        r,
        |x, y| (r[0] - x).max(x - r[2]).max(r[1] - y).max(y - r[3]),
        color,
        alpha,
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn disc_area_matches_pi_r_squared() {
        let mut img = Image::new(60, 60, [0, 0, 0]);
        disc(&mut img, [30.0, 30.0], 20.0, [255, 255, 255], 1.0);
        // Sum coverage (linear light) over the picture.
        let total: f64 = img
            .rgb
            .chunks(3)
            .map(|p| f64::from(crate::color::to_linear([p[0], p[0], p[0]])[0]))
            .sum();
        let expected = std::f64::consts::PI * 400.0;
        assert!(
            (total - expected).abs() / expected < 0.01,
            "{total} vs {expected}"
        );
        assert_eq!(img.pixel(30, 30), [255, 255, 255]);
        assert_eq!(img.pixel(2, 2), [0, 0, 0]);
    }

    #[test]
    fn segment_distance_cases() {
        assert!((segment_distance([0.0, 1.0], [-1.0, 0.0], [1.0, 0.0]) - 1.0).abs() < 1e-12);
        assert!((segment_distance([3.0, 0.0], [-1.0, 0.0], [1.0, 0.0]) - 2.0).abs() < 1e-12);
        assert!((segment_distance([3.0, 4.0], [0.0, 0.0], [0.0, 0.0]) - 5.0).abs() < 1e-12);
    }
}
