//! The shading pass: per-sample smooth (Phong-interpolated) normals, Lambert diffuse with a
//! key and a fill light, hemispherical ambient, Blinn–Phong specular and a rim term, then
//! silhouette/crease outlines, an optional wireframe and the box-filter downsample of the
//! supersampled buffer. Colours are computed in linear light.
//!
//! Lighting follows Blinn 1977, "Models of light reflection for computer synthesized
//! pictures", in camera space with the view direction $v = (0, 0, 1)$:
//!
//! $c = a·(k_a·h + k_d·\max(0, n·l_1) + k_f·\max(0, n·l_2)) + k_s·\max(0, n·h_{1})^s + k_r·(1 − n·v)^3$
//!
//! where $a$ is the albedo, $l_1$ / $l_2$ the key and fill light, $h_1$ the half vector of
//! $l_1$ and $v$, and $h = 0.75 + 0.25·n_y$ a hemispherical ambient (brighter from above).

use crate::color::{heat_linear, to_linear, to_srgb, Linear};
use crate::rasterizer::{GBuffer, NO_FACE};
use crate::Image;
use bodymark_mesh::DVec3;
use rayon::prelude::*;

/// Lighting parameters. Directions are in camera space: x to the picture's right, y up,
/// z towards the viewer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shading {
    /// Direction *towards* the key light (default: upper left, in front of the subject).
    pub light: [f64; 3],
    /// Ambient weight `k_a` (default 0.22).
    pub ambient: f64,
    /// Key-light diffuse weight `k_d` (default 0.72).
    pub diffuse: f64,
    /// Fill-light weight `k_f` (default 0.16); the fill comes from the right, slightly below.
    pub fill: f64,
    /// Specular weight `k_s` (default 0.10).
    pub specular: f64,
    /// Specular exponent `s` (default 40).
    pub shininess: f64,
    /// Rim-light weight `k_r` (default 0.12); lightens grazing angles so the silhouette reads.
    pub rim: f64,
    /// Interpolate vertex normals (smooth shading, default) or use face normals (flat).
    pub smooth: bool,
}

impl Default for Shading {
    fn default() -> Self {
        Shading {
            light: [-0.45, 0.55, 0.70],
            ambient: 0.22,
            diffuse: 0.72,
            fill: 0.16,
            specular: 0.10,
            shininess: 40.0,
            rim: 0.12,
            smooth: true,
        }
    }
}

/// Direction towards the fill light (camera space).
const FILL: [f64; 3] = [0.65, -0.15, 0.55];
/// Tint of the inside (back faces seen through holes).
const BACK_TINT: Linear = [0.50, 0.47, 0.58];
/// Outline colour.
const OUTLINE: [u8; 3] = [28, 28, 36];

/// How a surface sample gets its base colour.
pub(crate) enum Albedo {
    /// One colour.
    Flat(Linear),
    /// Per-vertex colours, interpolated.
    Smooth(Vec<Linear>),
    /// Per-vertex colours, nearest corner (crisp region boundaries for part labels).
    Nearest(Vec<Linear>),
    /// Per-vertex values in `[0, 1]` interpolated then mapped through the heat map; NaN = none.
    Scalar(Vec<f32>, Linear),
}

/// What the shading pass needs from the mesh (view-independent).
pub(crate) struct Surface<'a> {
    pub faces: &'a [[u32; 3]],
    /// Unit vertex normals, `#V` (may be zero for isolated vertices).
    pub normals: Vec<DVec3>,
    /// Unit face normals, `#F`.
    pub face_normals: Vec<DVec3>,
    pub albedo: Albedo,
}

/// View-dependent settings of one shading pass.
pub(crate) struct Pass<'a> {
    pub shading: &'a Shading,
    pub right: DVec3,
    pub up: DVec3,
    pub toward: DVec3,
    /// Supersampling factor: the G-buffer is `ss` times the output size.
    pub ss: usize,
    pub background: [u8; 3],
    /// Outline width in output pixels (0 = none).
    pub outline: f64,
    /// Depth jump (mesh units) that counts as a crease between overlapping parts.
    pub crease_depth: f32,
    /// Wireframe colour and width in output pixels.
    pub wireframe: Option<([u8; 3], f64)>,
}

fn norm3(v: [f64; 3]) -> [f64; 3] {
    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if l > 0.0 {
        [v[0] / l, v[1] / l, v[2] / l]
    } else {
        [0.0, 0.0, 1.0]
    }
}

/// Shade a G-buffer and downsample it to an
/// `(width / ss) × (height / ss)` picture.
pub(crate) fn shade(g: &GBuffer, surf: &Surface<'_>, pass: &Pass<'_>) -> Image {
    let sh = pass.shading;
    let key = norm3(sh.light);
    let fill = norm3(FILL);
    let half = norm3([key[0], key[1], key[2] + 1.0]);
    let bg = to_linear(pass.background);
    let (w, h) = (g.width, g.height);
    let mut lin: Vec<Linear> = vec![bg; w * h];
    lin.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        for (x, out) in row.iter_mut().enumerate() {
            let i = y * w + x;
            let f = g.face[i];
            if f == NO_FACE {
                continue;
            }
            let tri = surf.faces[f as usize];
            let Some(t) = &g.setups[f as usize] else {
                continue;
            };
            let (sx, sy) = (x as f64 + 0.5, y as f64 + 0.5);
            let mut b = t.bary(sx, sy);
            for v in &mut b {
                *v = v.max(0.0);
            }
            let s = b[0] + b[1] + b[2];
            if s > 0.0 {
                b.iter_mut().for_each(|v| *v /= s);
            } else {
                b = [1.0 / 3.0; 3];
            }
            let fnormal = surf.face_normals[f as usize];
            let facing = fnormal.dot(pass.toward) >= 0.0;
            let mut n = if sh.smooth {
                let m = surf.normals[tri[0] as usize] * b[0]
                    + surf.normals[tri[1] as usize] * b[1]
                    + surf.normals[tri[2] as usize] * b[2];
                if m.length_squared() > 1e-20 {
                    m.normalize()
                } else {
                    fnormal
                }
            } else {
                fnormal
            };
            if !facing {
                n = -n;
            }
            let nc = [n.dot(pass.right), n.dot(pass.up), n.dot(pass.toward)];
            let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
            let mut albedo = match &surf.albedo {
                Albedo::Flat(c) => *c,
                Albedo::Smooth(cs) => {
                    let (c0, c1, c2) = (
                        cs[tri[0] as usize],
                        cs[tri[1] as usize],
                        cs[tri[2] as usize],
                    );
                    let (b0, b1, b2) = (b[0] as f32, b[1] as f32, b[2] as f32);
                    [
                        c0[0] * b0 + c1[0] * b1 + c2[0] * b2,
                        c0[1] * b0 + c1[1] * b1 + c2[1] * b2,
                        c0[2] * b0 + c1[2] * b1 + c2[2] * b2,
                    ]
                }
                Albedo::Nearest(cs) => {
                    let k = if b[0] >= b[1] && b[0] >= b[2] {
                        0
                    } else if b[1] >= b[2] {
                        1
                    } else {
                        2
                    };
                    cs[tri[k] as usize]
                }
                Albedo::Scalar(vals, none) => {
                    let v = [
                        vals[tri[0] as usize],
                        vals[tri[1] as usize],
                        vals[tri[2] as usize],
                    ];
                    if v.iter().any(|x| x.is_nan()) {
                        *none
                    } else {
                        heat_linear(
                            f64::from(v[0]) * b[0]
                                + f64::from(v[1]) * b[1]
                                + f64::from(v[2]) * b[2],
                        )
                    }
                }
            };
            if !facing {
                for k in 0..3 {
                    albedo[k] *= BACK_TINT[k];
                }
            }
            let diffuse = sh.ambient * (0.75 + 0.25 * nc[1])
                + sh.diffuse * dot(nc, key).max(0.0)
                + sh.fill * dot(nc, fill).max(0.0);
            let lit = dot(nc, key) > 0.0;
            let spec = if lit && sh.specular > 0.0 {
                sh.specular * dot(nc, half).max(0.0).powf(sh.shininess)
            } else {
                0.0
            };
            let rim = if sh.rim > 0.0 {
                sh.rim * (1.0 - nc[2].clamp(0.0, 1.0)).powi(3)
            } else {
                0.0
            };
            let (d, add) = (diffuse as f32, (spec + rim) as f32);
            *out = [
                albedo[0] * d + add,
                albedo[1] * d + add,
                albedo[2] * d + add,
            ];
        }
    });

    let radius = (pass.outline * pass.ss as f64).round() as isize;
    if radius > 0 {
        outline(g, &mut lin, radius, pass.crease_depth);
    }
    if let Some((color, width)) = pass.wireframe {
        wireframe(g, &mut lin, color, width * pass.ss as f64);
    }
    downsample(&lin, w, h, pass.ss)
}

/// Darken samples on the inner side of the silhouette (next to background) and on the far
/// side of depth jumps larger than `crease`.
fn outline(g: &GBuffer, lin: &mut [Linear], radius: isize, crease: f32) {
    let (w, h) = (g.width as isize, g.height as isize);
    let ink = to_linear(OUTLINE);
    lin.par_chunks_mut(g.width)
        .enumerate()
        .for_each(|(y, row)| {
            let y = y as isize;
            for (x, c) in row.iter_mut().enumerate() {
                let x = x as isize;
                let i = (y * w + x) as usize;
                if g.face[i] == NO_FACE {
                    continue;
                }
                let d = g.depth[i];
                let mut s = 0.0f32;
                'search: for k in 1..=radius {
                    for (dx, dy) in [(k, 0), (-k, 0), (0, k), (0, -k)] {
                        let (nx, ny) = (x + dx, y + dy);
                        if nx < 0 || ny < 0 || nx >= w || ny >= h {
                            continue;
                        }
                        let j = (ny * w + nx) as usize;
                        if g.face[j] == NO_FACE {
                            s = 1.0;
                            break 'search;
                        }
                        if g.depth[j] - d > crease {
                            s = s.max(0.75);
                        }
                    }
                }
                if s > 0.0 {
                    let a = 0.85 * s;
                    for k in 0..3 {
                        c[k] += (ink[k] - c[k]) * a;
                    }
                }
            }
        });
}

/// Blend `color` over samples closer than `width / 2` sample pixels to an edge of their face.
fn wireframe(g: &GBuffer, lin: &mut [Linear], color: [u8; 3], width: f64) {
    let ink = to_linear(color);
    let half = 0.5 * width.max(0.5);
    lin.par_chunks_mut(g.width)
        .enumerate()
        .for_each(|(y, row)| {
            for (x, c) in row.iter_mut().enumerate() {
                let f = g.face[y * g.width + x];
                if f == NO_FACE {
                    continue;
                }
                let Some(t) = &g.setups[f as usize] else {
                    continue;
                };
                let b = t.bary(x as f64 + 0.5, y as f64 + 0.5);
                let d = (0..3)
                    .map(|k| t.edge_distance(k, b[k]))
                    .fold(f64::INFINITY, f64::min);
                if d < half {
                    let a = 0.45 * (1.0 - (d / half) as f32 * 0.5);
                    for k in 0..3 {
                        c[k] += (ink[k] - c[k]) * a;
                    }
                }
            }
        });
}

/// Box-filter `ss × ss` blocks (in linear light) into an sRGB picture.
fn downsample(lin: &[Linear], w: usize, h: usize, ss: usize) -> Image {
    let (ow, oh) = (w / ss, h / ss);
    let norm = 1.0 / (ss * ss) as f32;
    let mut rgb = vec![0u8; 3 * ow * oh];
    rgb.par_chunks_mut(3 * ow)
        .enumerate()
        .for_each(|(oy, out)| {
            for ox in 0..ow {
                let mut acc = [0.0f32; 3];
                for sy in 0..ss {
                    let row = (oy * ss + sy) * w + ox * ss;
                    for c in &lin[row..row + ss] {
                        acc[0] += c[0];
                        acc[1] += c[1];
                        acc[2] += c[2];
                    }
                }
                let px = to_srgb([acc[0] * norm, acc[1] * norm, acc[2] * norm]);
                out[3 * ox..3 * ox + 3].copy_from_slice(&px);
            }
        });
    Image {
        width: ow as u32,
        height: oh as u32,
        rgb,
    }
}
