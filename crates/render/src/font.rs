//! Text from the embedded public-domain 8×8 bitmap font (`font8x8`), smoothed and drawn at any
//! size with antialiasing and an optional halo.
//!
//! Each glyph is enlarged 4× with two passes of the EPX / Scale2x pixel-art filter (Johnston
//! 1992; Mazzoleni 2001, "Scale2x"), which rounds the staircase of diagonal strokes, then
//! sampled 4 × 4 times per output pixel for coverage. Glyphs are drawn `0.8·size` wide (the
//! font's square cells look stretched otherwise).

use crate::Image;
use std::collections::HashMap;

/// Horizontal advance per character, as a fraction of the text size.
pub(crate) const ADVANCE: f64 = 0.8;
const MASK: usize = 32;
const SUB: usize = 4;

/// Width in pixels of `text` at `size` pixels.
pub(crate) fn text_width(text: &str, size: f64) -> f64 {
    text.chars().count() as f64 * size * ADVANCE
}

fn glyph_rows(c: char) -> [u8; 8] {
    let code = c as u32;
    match code {
        0x20..=0x7e => font8x8::legacy::BASIC_LEGACY[code as usize],
        0xa0..=0xff => font8x8::legacy::LATIN_LEGACY[(code - 0xa0) as usize],
        _ => match c {
            '–' | '—' | '−' => font8x8::legacy::BASIC_LEGACY[b'-' as usize],
            '’' | '‘' => font8x8::legacy::BASIC_LEGACY[b'\'' as usize],
            '“' | '”' => font8x8::legacy::BASIC_LEGACY[b'"' as usize],
            _ => font8x8::legacy::BASIC_LEGACY[b'?' as usize],
        },
    }
}

/// EPX / Scale2x: a binary `n × n` bitmap to `2n × 2n`.
fn scale2x(src: &[bool], n: usize) -> Vec<bool> {
    let at = |x: isize, y: isize| -> bool {
        if x < 0 || y < 0 || x >= n as isize || y >= n as isize {
            false
        } else {
            src[y as usize * n + x as usize]
        }
    };
    let m = 2 * n;
    let mut out = vec![false; m * m];
    for y in 0..n as isize {
        for x in 0..n as isize {
            let p = at(x, y);
            let (a, b, c, d) = (at(x, y - 1), at(x + 1, y), at(x - 1, y), at(x, y + 1));
            let e0 = if c == a && c != d && a != b { a } else { p };
            let e1 = if a == b && a != c && b != d { b } else { p };
            let e2 = if d == c && d != b && c != a { c } else { p };
            let e3 = if b == d && b != a && d != c { d } else { p };
            let (ox, oy) = (2 * x as usize, 2 * y as usize);
            out[oy * m + ox] = e0;
            out[oy * m + ox + 1] = e1;
            out[(oy + 1) * m + ox] = e2;
            out[(oy + 1) * m + ox + 1] = e3;
        }
    }
    out
}

/// The smoothed `32 × 32` mask of a character.
fn glyph_mask(c: char) -> Vec<bool> {
    let rows = glyph_rows(c);
    let mut bits = vec![false; 64];
    for (y, r) in rows.iter().enumerate() {
        for x in 0..8 {
            bits[y * 8 + x] = (r >> x) & 1 == 1;
        }
    }
    scale2x(&scale2x(&bits, 8), 16)
}

/// Coverage in `[0, 1]` of each pixel of a `w × h` box (`size_px`) whose top-left pixel
/// corner is at `(ox, oy)` (`corner`), for `text` with its top-left at `(x, y)`.
fn coverage(
    text: &str,
    x: f64,
    y: f64,
    size: f64,
    corner: [i64; 2],
    size_px: [usize; 2],
) -> Vec<f32> {
    let ([ox, oy], [w, h]) = (corner, size_px);
    let chars: Vec<char> = text.chars().collect();
    let mut masks: HashMap<char, Vec<bool>> = HashMap::new();
    for &c in &chars {
        masks.entry(c).or_insert_with(|| glyph_mask(c));
    }
    let cell = size * ADVANCE;
    let mut cov = vec![0.0f32; w * h];
    for j in 0..h {
        for i in 0..w {
            let mut hits = 0u32;
            for sj in 0..SUB {
                let py = (oy + j as i64) as f64 + (sj as f64 + 0.5) / SUB as f64;
                let v = (py - y) / size;
                if !(0.0..1.0).contains(&v) {
                    continue;
                }
                let my = (v * MASK as f64) as usize;
                for si in 0..SUB {
                    let px = (ox + i as i64) as f64 + (si as f64 + 0.5) / SUB as f64;
                    let u = (px - x) / cell;
                    if u < 0.0 {
                        continue;
                    }
                    let k = u.floor() as usize;
                    if k >= chars.len() {
                        continue;
                    }
                    let mx = ((u - k as f64) * MASK as f64) as usize;
                    if masks[&chars[k]][my.min(MASK - 1) * MASK + mx.min(MASK - 1)] {
                        hits += 1;
                    }
                }
            }
            cov[j * w + i] = hits as f32 / (SUB * SUB) as f32;
        }
    }
    cov
}

/// Draw `text` with its top-left corner at `(x, y)`, glyphs `size` pixels tall, in `color`,
/// over an optional halo (a soft outline in another colour that keeps it readable on any
/// background). Returns the text's width.
pub(crate) fn draw_text(
    img: &mut Image,
    x: f64,
    y: f64,
    text: &str,
    size: f64,
    color: [u8; 3],
    halo: Option<[u8; 3]>,
) -> f64 {
    let width = text_width(text, size);
    if text.is_empty() || size <= 0.0 {
        return width;
    }
    let hr = (size / 9.0).max(1.0);
    let pad = hr.ceil() as i64 + 1;
    let ox = x.floor() as i64 - pad;
    let oy = y.floor() as i64 - pad;
    let w = (width.ceil() as i64 + 2 * pad + 1) as usize;
    let h = (size.ceil() as i64 + 2 * pad + 1) as usize;
    let cov = coverage(text, x, y, size, [ox, oy], [w, h]);
    if let Some(halo_color) = halo {
        let r = hr.ceil() as isize;
        for j in 0..h as isize {
            for i in 0..w as isize {
                let mut a = 0.0f32;
                for dy in -r..=r {
                    for dx in -r..=r {
                        let (ni, nj) = (i + dx, j + dy);
                        if ni < 0 || nj < 0 || ni >= w as isize || nj >= h as isize {
                            continue;
                        }
                        let d = ((dx * dx + dy * dy) as f64).sqrt();
                        let wgt = (hr + 0.5 - d).clamp(0.0, 1.0) as f32;
                        a = a.max(cov[nj as usize * w + ni as usize] * wgt);
                    }
                }
                if a > 0.0 {
                    img.blend_pixel(ox + i as i64, oy + j as i64, halo_color, (a * 1.6).min(0.9));
                }
            }
        }
    }
    for j in 0..h {
        for i in 0..w {
            let a = cov[j * w + i];
            if a > 0.0 {
                img.blend_pixel(ox + i as i64, oy + j as i64, color, a);
            }
        }
    }
    width
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scale2x_rounds_diagonals_and_keeps_blocks() {
        // A solid 3×3 block keeps its inside and loses its four outer corners.
        let block = vec![true; 9];
        let s = scale2x(&block, 3);
        assert!(s[2 * 6 + 2] && s[3 * 6 + 3] && s[6 + 1]);
        assert!(!s[0] && !s[5] && !s[30] && !s[35]);
        assert_eq!(s.iter().filter(|&&b| b).count(), 32);
        // A diagonal of two pixels gains the corner pixels between them.
        let diag = vec![true, false, false, true];
        let s = scale2x(&diag, 2);
        assert!(
            s[1] && s[4],
            "EPX fills the inner corners of a diagonal: {s:?}"
        );
    }

    #[test]
    fn text_is_drawn_inside_its_box() {
        let mut img = Image::new(120, 40, [255, 255, 255]);
        let w = draw_text(
            &mut img,
            10.0,
            10.0,
            "knee_l",
            16.0,
            [0, 0, 0],
            Some([255, 0, 0]),
        );
        assert!((w - 6.0 * 16.0 * ADVANCE).abs() < 1e-9);
        let mut dark = 0;
        for y in 0..40 {
            for x in 0..120 {
                let p = img.pixel(x, y);
                if p[0] < 60 && p[1] < 60 {
                    dark += 1;
                    assert!(
                        (10..=10 + w as u32 + 1).contains(&x) && (10..=27).contains(&y),
                        "ink at ({x}, {y})"
                    );
                }
            }
        }
        assert!(
            dark > 100,
            "expected visible glyphs, got {dark} dark pixels"
        );
        // The halo colours some pixels red around the glyphs.
        assert!(img.rgb.chunks(3).any(|p| p[0] > 200 && p[1] < 120));
    }
}
