//! STL reader and writer (ASCII and binary).
//!
//! STL stores unconnected triangles; the reader merges corners with bit-identical coordinates
//! into shared vertices (counted in [`ReadInfo::duplicates_merged`]), in order of first
//! appearance. Binary STL holds `f32` coordinates, so writing it rounds positions to single
//! precision; ASCII STL is written with full `f64` precision.

use super::builder::Builder;
use super::text::{finite_f64, parse_error, show, tokens, Lines};
use super::{Encoding, Format, ReadInfo};
use crate::hash::FxHashMap;
use crate::{DVec3, Mesh, Result};
use std::fmt::Write as _;

/// `true` when the bytes are laid out as binary STL (84-byte header + 50 bytes per triangle).
pub(crate) fn looks_binary(data: &[u8]) -> bool {
    if data.len() < 84 {
        return false;
    }
    let n = u32::from_le_bytes([data[80], data[81], data[82], data[83]]) as u64;
    84 + 50 * n == data.len() as u64
}

/// Merges bit-identical positions (with `-0.0` treated as `0.0`).
struct Merger {
    map: FxHashMap<[u64; 3], u32>,
    corners: usize,
}

impl Merger {
    fn new(capacity: usize) -> Self {
        Merger {
            map: FxHashMap::with_capacity_and_hasher(capacity, Default::default()),
            corners: 0,
        }
    }
    #[inline]
    fn index(&mut self, p: DVec3, b: &mut Builder) -> u32 {
        self.corners += 1;
        let key = [p.x + 0.0, p.y + 0.0, p.z + 0.0].map(f64::to_bits);
        *self.map.entry(key).or_insert_with(|| {
            b.positions.push(p);
            (b.positions.len() - 1) as u32
        })
    }
}

pub(crate) fn read(data: &[u8]) -> Result<(Mesh, ReadInfo)> {
    if looks_binary(data) || !data.trim_ascii_start().starts_with(b"solid") {
        read_binary(data)
    } else {
        read_ascii(data)
    }
}

fn read_binary(data: &[u8]) -> Result<(Mesh, ReadInfo)> {
    let mut info = ReadInfo::new(Format::Stl, Encoding::BinaryLittleEndian);
    if data.len() < 84 {
        return Err(parse_error(
            "header",
            format!(
                "a binary STL file needs at least 84 bytes, this one has {} (empty or truncated)",
                data.len()
            ),
        ));
    }
    let n = u32::from_le_bytes([data[80], data[81], data[82], data[83]]) as usize;
    let need = 84 + 50 * n as u64;
    if (data.len() as u64) < need {
        return Err(parse_error(
            format!("triangle {}", (data.len() - 84) / 50),
            format!(
                "the header announces {n} triangles ({need} bytes) but the file has only {} bytes (truncated?)",
                data.len()
            ),
        ));
    }
    if data.len() as u64 > need {
        info.skipped.push(format!(
            "{} trailing byte(s) after the last triangle",
            data.len() as u64 - need
        ));
    }
    let mut b = Builder::default();
    b.faces.reserve_exact(n);
    let mut m = Merger::new(n / 2 + 3);
    let f = |s: &[u8]| f64::from(f32::from_le_bytes([s[0], s[1], s[2], s[3]]));
    for t in 0..n {
        let rec = &data[84 + 50 * t..84 + 50 * t + 50];
        let mut tri = [0u32; 3];
        for (k, slot) in tri.iter_mut().enumerate() {
            let o = 12 + 12 * k;
            let p = DVec3::new(f(&rec[o..]), f(&rec[o + 4..]), f(&rec[o + 8..]));
            if !p.is_finite() {
                return Err(parse_error(
                    format!("triangle {t}"),
                    format!(
                        "corner {k} has a non-finite coordinate ({}, {}, {}); fix or remove that triangle",
                        p.x, p.y, p.z
                    ),
                ));
            }
            *slot = m.index(p, &mut b);
        }
        b.polygon(&tri);
    }
    finish(b, m, info)
}

fn finish(b: Builder, m: Merger, mut info: ReadInfo) -> Result<(Mesh, ReadInfo)> {
    info.vertices = m.corners;
    info.duplicates_merged = m.corners - b.positions.len();
    let mesh = b.finish(&mut info)?;
    Ok((mesh, info))
}

fn read_ascii(data: &[u8]) -> Result<(Mesh, ReadInfo)> {
    let info = ReadInfo::new(Format::Stl, Encoding::Ascii);
    let mut b = Builder::default();
    let mut m = Merger::new(data.len() / 200 + 3);
    let mut facet: Vec<u32> = Vec::with_capacity(3);
    let mut in_facet: Option<usize> = None;
    for (n, line) in Lines::new(data) {
        let mut t = tokens(line);
        let Some(key) = t.next() else { continue };
        let loc = || format!("line {n}");
        match key {
            b"facet" => {
                if in_facet.is_some() {
                    return Err(parse_error(loc(), "'facet' before the previous 'endfacet'"));
                }
                in_facet = Some(n);
                facet.clear();
            }
            b"vertex" => {
                if in_facet.is_none() {
                    return Err(parse_error(loc(), "'vertex' outside a 'facet'"));
                }
                let mut p = [0.0; 3];
                for c in &mut p {
                    let tok = t.next().ok_or_else(|| {
                        parse_error(loc(), "a 'vertex' line needs three coordinates")
                    })?;
                    *c = finite_f64(tok, "a vertex coordinate", loc)?;
                }
                let idx = m.index(DVec3::from_array(p), &mut b);
                facet.push(idx);
            }
            b"endfacet" => {
                let Some(start) = in_facet.take() else {
                    return Err(parse_error(loc(), "'endfacet' without 'facet'"));
                };
                if facet.len() != 3 {
                    return Err(parse_error(
                        format!("line {start}"),
                        format!(
                            "a facet has {} vertices; STL facets have exactly 3",
                            facet.len()
                        ),
                    ));
                }
                b.polygon(&facet);
            }
            b"solid" | b"endsolid" | b"outer" | b"endloop" => {}
            other => {
                return Err(parse_error(
                    loc(),
                    format!("unexpected keyword '{}' in an ASCII STL file", show(other)),
                ))
            }
        }
    }
    if let Some(start) = in_facet {
        return Err(parse_error(
            format!("line {start}"),
            "the file ends inside a facet (truncated?)",
        ));
    }
    finish(b, m, info)
}

/// Encode a mesh as binary STL (`f32` coordinates, facet normals from the right-hand rule).
pub(crate) fn encode_binary(mesh: &Mesh) -> Vec<u8> {
    let mut out = Vec::with_capacity(84 + 50 * mesh.face_count());
    let mut header = [b' '; 80];
    let text = format!(
        "binary STL written by bodymark {}",
        env!("CARGO_PKG_VERSION")
    );
    header[..text.len()].copy_from_slice(text.as_bytes());
    out.extend_from_slice(&header);
    out.extend_from_slice(&(mesh.face_count() as u32).to_le_bytes());
    for f in 0..mesh.face_count() {
        let n = mesh.face_normal(f);
        for v in std::iter::once(n).chain(mesh.triangle(f)) {
            for x in v.to_array() {
                out.extend_from_slice(&(x as f32).to_le_bytes());
            }
        }
        out.extend_from_slice(&[0, 0]);
    }
    out
}

/// Encode a mesh as ASCII STL with full `f64` precision.
pub(crate) fn encode_ascii(mesh: &Mesh) -> Vec<u8> {
    let mut s = String::with_capacity(mesh.face_count() * 250);
    s.push_str("solid bodymark\n");
    for f in 0..mesh.face_count() {
        let n = mesh.face_normal(f);
        let _ = writeln!(
            s,
            "  facet normal {:?} {:?} {:?}\n    outer loop",
            n.x, n.y, n.z
        );
        for p in mesh.triangle(f) {
            let _ = writeln!(s, "      vertex {:?} {:?} {:?}", p.x, p.y, p.z);
        }
        s.push_str("    endloop\n  endfacet\n");
    }
    s.push_str("endsolid bodymark\n");
    s.into_bytes()
}
