//! Colour handling: sRGB ↔ linear conversion, the fixed part and side palettes and the
//! viridis-like heat map.
//!
//! Shading and blending happen in linear light; pictures are stored as 8-bit sRGB.

use bodymark_data::catalog::{self, Side};
use std::sync::OnceLock;

/// Linear-light RGB in `[0, 1]`.
pub(crate) type Linear = [f32; 3];

fn srgb_to_linear_exact(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

fn linear_to_srgb_exact(c: f32) -> f32 {
    if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

const ENCODE_STEPS: usize = 4096;

struct Tables {
    decode: [f32; 256],
    encode: Vec<u8>,
}

fn tables() -> &'static Tables {
    static T: OnceLock<Tables> = OnceLock::new();
    T.get_or_init(|| {
        let mut decode = [0.0; 256];
        for (i, d) in decode.iter_mut().enumerate() {
            *d = srgb_to_linear_exact(i as f32 / 255.0);
        }
        let encode = (0..ENCODE_STEPS)
            .map(|i| {
                let lin = i as f32 / (ENCODE_STEPS - 1) as f32;
                (linear_to_srgb_exact(lin) * 255.0 + 0.5).clamp(0.0, 255.0) as u8
            })
            .collect();
        Tables { decode, encode }
    })
}

/// 8-bit sRGB → linear light.
#[inline]
pub(crate) fn to_linear(c: [u8; 3]) -> Linear {
    let t = &tables().decode;
    [t[c[0] as usize], t[c[1] as usize], t[c[2] as usize]]
}

/// Linear light → 8-bit sRGB (clamped). Exact for colours that came from [`to_linear`].
#[inline]
pub(crate) fn to_srgb(c: Linear) -> [u8; 3] {
    let t = &tables();
    let one = |v: f32| -> u8 {
        let v = v.clamp(0.0, 1.0);
        let i = (v * (ENCODE_STEPS - 1) as f32 + 0.5) as usize;
        let guess = t.encode[i.min(ENCODE_STEPS - 1)];
        // The table is coarse near black; snap to the exact code when the decode agrees.
        for cand in [guess, guess.saturating_sub(1), guess.saturating_add(1)] {
            if (t.decode[cand as usize] - v).abs() < 1e-7 {
                return cand;
            }
        }
        guess
    };
    [one(c[0]), one(c[1]), one(c[2])]
}

/// Linear interpolation `a + (b − a)·t` of two sRGB colours, done in linear light.
pub fn mix(a: [u8; 3], b: [u8; 3], t: f64) -> [u8; 3] {
    let (la, lb) = (to_linear(a), to_linear(b));
    let t = t.clamp(0.0, 1.0) as f32;
    to_srgb([
        la[0] + (lb[0] - la[0]) * t,
        la[1] + (lb[1] - la[1]) * t,
        la[2] + (lb[2] - la[2]) * t,
    ])
}

/// The default surface colour of an uncoloured mesh: a light, slightly cool clay grey.
pub const DEFAULT_SURFACE: [u8; 3] = [200, 200, 206];

/// Colour of vertices without a part label (`-1`) or with a non-finite scalar.
pub const NO_DATA: [u8; 3] = [226, 226, 226];

/// Marker colour for landmarks on the subject's **left** (a strong blue).
pub const LEFT_COLOR: [u8; 3] = [30, 110, 240];
/// Marker colour for landmarks on the subject's **right** (a strong red).
pub const RIGHT_COLOR: [u8; 3] = [226, 40, 34];
/// Marker colour for mid-line landmarks (amber).
pub const MID_COLOR: [u8; 3] = [250, 196, 20];

/// The marker colour for a side of the body.
pub fn side_color(side: Side) -> [u8; 3] {
    match side {
        Side::Left => LEFT_COLOR,
        Side::Right => RIGHT_COLOR,
        Side::Mid => MID_COLOR,
    }
}

/// The side of a landmark name: the catalog's side, else the `_l` / `_r` suffix, else mid.
pub fn side_of(name: &str) -> Side {
    if let Some(def) = catalog::landmark(name) {
        return def.side;
    }
    let lower = name.to_ascii_lowercase();
    if lower.ends_with("_l") || lower.ends_with(".l") || lower.ends_with("_left") {
        Side::Left
    } else if lower.ends_with("_r") || lower.ends_with(".r") || lower.ends_with("_right") {
        Side::Right
    } else {
        Side::Mid
    }
}

/// The fixed colour of a body part name.
///
/// Every picture shows a part in the same colour. Parts on the subject's **left** get cool
/// hues (blues, greens, violet), parts on the **right** warm hues (reds, oranges, yellows), so
/// that a left/right swap is visible at a glance and matches the marker colours; mid-line
/// parts get muted neutrals. Names outside the catalog (see
/// [`bodymark_data::catalog::PARTS17`]) get a stable colour derived from a hash of the name.
pub fn part_color(name: &str) -> [u8; 3] {
    match name {
        // Mid-line parts: muted, distinct neutrals.
        "head" => [222, 196, 150],
        "neck" => [168, 118, 186],
        "torso" => [176, 178, 190],
        "chest" => [196, 198, 208],
        "abdomen" => [158, 162, 176],
        "pelvis" => [176, 146, 130],
        // Subject's left: cool.
        "upper_arm_l" => [52, 104, 220],
        "forearm_l" => [48, 178, 206],
        "hand_l" => [122, 84, 214],
        "thigh_l" => [38, 150, 100],
        "shank_l" => [124, 200, 110],
        "foot_l" => [24, 84, 130],
        // Subject's right: warm.
        "upper_arm_r" => [218, 58, 50],
        "forearm_r" => [244, 140, 52],
        "hand_r" => [214, 72, 156],
        "thigh_r" => [204, 160, 30],
        "shank_r" => [246, 204, 110],
        "foot_r" => [140, 60, 36],
        // Symmetric eight-part labels (no side).
        "upper_arm" => [148, 103, 189],
        "forearm" => [23, 170, 190],
        "hand" => [227, 119, 194],
        "thigh" => [120, 160, 40],
        "shank" => [255, 150, 40],
        "foot" => [140, 86, 75],
        other => hashed_color(other),
    }
}

/// A stable, reasonably saturated colour for an arbitrary name (FNV-1a hash → hue).
fn hashed_color(name: &str) -> [u8; 3] {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in name.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    let hue = (h % 360) as f64;
    let sat = 0.45 + 0.25 * ((h >> 16) % 100) as f64 / 100.0;
    let val = 0.70 + 0.2 * ((h >> 32) % 100) as f64 / 100.0;
    hsv(hue, sat, val)
}

/// HSV (hue in degrees, saturation and value in `[0, 1]`) → sRGB.
fn hsv(h: f64, s: f64, v: f64) -> [u8; 3] {
    let c = v * s;
    let hp = (h.rem_euclid(360.0)) / 60.0;
    let x = c * (1.0 - (hp % 2.0 - 1.0).abs());
    let (r, g, b) = match hp as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = v - c;
    let q = |t: f64| ((t + m) * 255.0).round().clamp(0.0, 255.0) as u8;
    [q(r), q(g), q(b)]
}

/// Stops of matplotlib's *viridis* colour map (CC0), sampled every 1/8.
const VIRIDIS: [[u8; 3]; 9] = [
    [68, 1, 84],
    [71, 44, 122],
    [59, 81, 139],
    [44, 113, 142],
    [33, 144, 141],
    [39, 173, 129],
    [92, 200, 99],
    [170, 220, 50],
    [253, 231, 37],
];

/// The viridis-like heat-map colour of `t ∈ [0, 1]` (clamped): dark violet → blue → green →
/// yellow, perceptually ordered and readable in grey scale. Interpolated in linear light between
/// nine stops of viridis.
pub fn heat_color(t: f64) -> [u8; 3] {
    to_srgb(heat_linear(t))
}

pub(crate) fn heat_linear(t: f64) -> Linear {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (VIRIDIS.len() - 1) as f64;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = (x - i as f64) as f32;
    let (a, b) = (to_linear(VIRIDIS[i]), to_linear(VIRIDIS[i + 1]));
    [
        a[0] + (b[0] - a[0]) * f,
        a[1] + (b[1] - a[1]) * f,
        a[2] + (b[2] - a[2]) * f,
    ]
}

/// Relative luminance (linear) of an sRGB colour, in `[0, 1]`.
pub(crate) fn luminance(c: [u8; 3]) -> f32 {
    let l = to_linear(c);
    0.2126 * l[0] + 0.7152 * l[1] + 0.0722 * l[2]
}

/// A dark, readable text colour of the same hue as `c` (for labels on a light background).
pub(crate) fn ink_of(c: [u8; 3]) -> [u8; 3] {
    // Darken until the luminance is low enough for contrast on white.
    let mut t = 0.0;
    let mut out = c;
    while luminance(out) > 0.09 && t < 1.0 {
        t += 0.05;
        out = mix(c, [0, 0, 0], t);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dist(a: [u8; 3], b: [u8; 3]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(&x, y)| (f64::from(x) - f64::from(y)).powi(2))
            .sum::<f64>()
            .sqrt()
    }

    #[test]
    fn srgb_round_trip_is_exact() {
        for v in 0..=255u8 {
            let c = [v, 255 - v, v / 2];
            assert_eq!(to_srgb(to_linear(c)), c);
        }
    }

    #[test]
    fn part_palettes_are_distinct_and_stable() {
        for set in [
            &catalog::PARTS8[..],
            &catalog::PARTS14[..],
            &catalog::PARTS17[..],
        ] {
            for (i, a) in set.iter().enumerate() {
                for b in &set[i + 1..] {
                    let d = dist(part_color(a), part_color(b));
                    assert!(d > 40.0, "{a} and {b} are too similar ({d:.0})");
                }
            }
        }
        assert_ne!(part_color("hand_l"), part_color("hand_r"));
        assert_eq!(part_color("my_part"), part_color("my_part"));
        assert_ne!(part_color("my_part"), part_color("my_other_part"));
        // Left parts are cool (green to violet hues), right parts warm (red, orange, yellow,
        // magenta).
        let hue = |c: [u8; 3]| {
            let [r, g, b] = c.map(f64::from);
            let (max, min) = (r.max(g).max(b), r.min(g).min(b));
            let h = if max == r {
                (g - b) / (max - min)
            } else if max == g {
                2.0 + (b - r) / (max - min)
            } else {
                4.0 + (r - g) / (max - min)
            };
            (h * 60.0).rem_euclid(360.0)
        };
        for name in catalog::PARTS14.iter().filter(|n| n.ends_with("_l")) {
            let h = hue(part_color(name));
            assert!(
                (90.0..290.0).contains(&h),
                "{name} should be cool: hue {h:.0}"
            );
            let mirror = name.replace("_l", "_r");
            let h = hue(part_color(&mirror));
            assert!(
                !(70.0..300.0).contains(&h),
                "{mirror} should be warm: hue {h:.0}"
            );
        }
    }

    #[test]
    fn sides_follow_the_catalog_and_suffixes() {
        assert_eq!(side_of("knee_l"), Side::Left);
        assert_eq!(side_of("knee_r"), Side::Right);
        assert_eq!(side_of("navel"), Side::Mid);
        assert_eq!(side_of("custom_point_l"), Side::Left);
        assert_eq!(side_of("Custom_R"), Side::Right);
        assert_ne!(side_color(Side::Left), side_color(Side::Right));
    }

    #[test]
    fn heat_map_gets_lighter_monotonically() {
        let mut last = -1.0;
        for i in 0..=100 {
            let l = luminance(heat_color(i as f64 / 100.0));
            assert!(
                l > last - 1e-4,
                "luminance must increase along the map (at {i})"
            );
            last = l;
        }
        assert_eq!(heat_color(0.0), VIRIDIS[0]);
        assert_eq!(heat_color(1.0), VIRIDIS[8]);
        assert_eq!(heat_color(-3.0), heat_color(0.0));
        assert_eq!(heat_color(f64::NAN), heat_color(0.0));
    }

    #[test]
    fn ink_is_dark_and_keeps_hue() {
        for c in [LEFT_COLOR, RIGHT_COLOR, MID_COLOR] {
            let ink = ink_of(c);
            assert!(luminance(ink) <= 0.09 + 1e-6);
            let argmax = |x: [u8; 3]| (0..3).max_by_key(|&i| x[i]).unwrap();
            assert_eq!(argmax(ink), argmax(c));
        }
    }
}
