//! Object File Format (OFF) reader and writer, with the `COFF`, `NOFF`, `CNOFF` and `STOFF`
//! variants and `#` comments.
//!
//! Layout (Geomview): an optional keyword `[ST][C][N]OFF`, then `#V #F #E`, then one vertex per
//! line (`x y z [nx ny nz] [r g b [a]] [s t]`), then one face per line (`n i0 … i(n-1)
//! [colour]`). Colours may be integers 0–255 or floats 0–1. Faces are fan-triangulated; face
//! colours, texture coordinates and 4-D/n-D variants are not kept (`4OFF`, `nOFF` and binary
//! OFF are refused with an explanation).

use super::builder::Builder;
use super::text::{
    at_line, binary_byte, finite_f64, parse_count, parse_error, parse_f64, parse_i64, show, tokens,
    Lines,
};
use super::{Encoding, Format, ReadInfo};
use crate::{DVec3, Mesh, Result};
use std::fmt::Write as _;

/// Lines with comments removed and blank lines skipped.
fn content_lines(data: &[u8]) -> impl Iterator<Item = (usize, &[u8])> {
    Lines::new(data).filter_map(|(n, l)| {
        let l = match l.iter().position(|&c| c == b'#') {
            Some(k) => &l[..k],
            None => l,
        };
        (!l.trim_ascii().is_empty()).then_some((n, l))
    })
}

pub(crate) fn read(data: &[u8]) -> Result<(Mesh, ReadInfo)> {
    let mut info = ReadInfo::new(Format::Off, Encoding::Ascii);
    let mut lines = content_lines(data);
    // Header keyword (optional) and the three counts, which may share the keyword's line or
    // follow on the next lines.
    let (mut has_normals, mut has_colors, mut has_tex) = (false, false, false);
    let mut counts: Vec<usize> = Vec::with_capacity(3);
    let mut first = true;
    while counts.len() < 3 {
        let Some((n, line)) = lines.next() else {
            return Err(parse_error(
                "header",
                "the file ends before the vertex and face counts (empty or not an OFF file)",
            ));
        };
        if let Some((col, byte)) = binary_byte(line) {
            let binary_off = first && tokens(line).nth(1) == Some(b"BINARY");
            if !binary_off {
                return Err(parse_error(
                    at_line(n),
                    format!(
                        "not an OFF file: byte 0x{byte:02x} at column {} of the header is binary \
                         data (OFF is a text format; is the file in another format?)",
                        col + 1
                    ),
                ));
            }
        }
        for (k, tok) in tokens(line).enumerate() {
            if first && k == 0 && tok.ends_with(b"OFF") {
                let prefix = &tok[..tok.len() - 3];
                let mut p = prefix;
                if let Some(r) = p.strip_prefix(b"ST") {
                    has_tex = true;
                    p = r;
                }
                if let Some(r) = p.strip_prefix(b"C") {
                    has_colors = true;
                    p = r;
                }
                if let Some(r) = p.strip_prefix(b"N") {
                    has_normals = true;
                    p = r;
                }
                if !p.is_empty() {
                    return Err(parse_error(
                        at_line(n),
                        format!(
                            "unsupported OFF variant '{}': bodymark reads OFF, COFF, NOFF, CNOFF and STOFF (3-D)",
                            show(tok)
                        ),
                    ));
                }
                continue;
            }
            if first && k == 1 && tok == b"BINARY" {
                return Err(parse_error(
                    at_line(n),
                    "binary OFF is not supported; convert the file to ASCII OFF, PLY or OBJ",
                ));
            }
            if counts.len() < 3 {
                counts.push(parse_count(tok, "a count in the OFF header", || {
                    at_line(n)
                })?);
            }
        }
        first = false;
    }
    let (nv, nf) = (counts[0], counts[1]);
    // Refuse counts that the file cannot hold (each vertex needs at least 6 bytes).
    if nv.saturating_mul(6) > data.len() || nf.saturating_mul(6) > data.len() {
        return Err(parse_error(
            "header",
            format!(
                "the header announces {nv} vertices and {nf} faces but the file has only {} bytes (truncated?)",
                data.len()
            ),
        ));
    }
    let mut b = Builder::default();
    b.positions.reserve_exact(nv);
    let mut normals = Vec::with_capacity(if has_normals { nv } else { 0 });
    let mut colors_raw: Vec<[f64; 3]> = Vec::with_capacity(if has_colors { nv } else { 0 });
    let mut extra_vertex_values = 0usize;
    for i in 0..nv {
        let Some((n, line)) = lines.next() else {
            return Err(parse_error(
                format!("vertex {i}"),
                format!("the file ends after {i} of {nv} vertices (truncated?)"),
            ));
        };
        let loc = || format!("line {n} (vertex {i})");
        let toks: Vec<&[u8]> = tokens(line).collect();
        let need = 3 + if has_normals { 3 } else { 0 } + if has_colors { 3 } else { 0 };
        if toks.len() < need {
            return Err(parse_error(
                loc(),
                format!(
                    "expected at least {need} numbers for a vertex, found {}",
                    toks.len()
                ),
            ));
        }
        let mut p = [0.0; 3];
        for k in 0..3 {
            p[k] = finite_f64(toks[k], &format!("a coordinate of vertex {i}"), loc)?;
        }
        b.positions.push(DVec3::from_array(p));
        let mut at = 3;
        if has_normals {
            let mut v = [0.0; 3];
            for k in 0..3 {
                v[k] = parse_f64(toks[at + k]).unwrap_or(0.0);
            }
            normals.push(DVec3::from_array(v));
            at += 3;
        }
        if has_colors {
            let mut c = [0.0; 3];
            for k in 0..3 {
                c[k] = finite_f64(toks[at + k], "a colour value", loc)?;
            }
            colors_raw.push(c);
            at += 3;
            if toks.len() > at && !(has_tex && toks.len() == at + 2) {
                at += 1; // alpha
            }
        }
        if has_tex {
            at += 2;
        }
        if toks.len() > at {
            extra_vertex_values += 1;
        }
    }
    info.vertices = nv;
    let mut corners: Vec<u32> = Vec::with_capacity(8);
    let mut face_colors = 0usize;
    for i in 0..nf {
        let Some((n, line)) = lines.next() else {
            return Err(parse_error(
                format!("face {i}"),
                format!("the file ends after {i} of {nf} faces (truncated?)"),
            ));
        };
        let loc = || format!("line {n} (face {i})");
        let mut t = tokens(line);
        let k = parse_count(
            t.next().unwrap_or_default(),
            "the corner count of a face",
            loc,
        )?;
        corners.clear();
        for _ in 0..k {
            let Some(tok) = t.next() else {
                return Err(parse_error(
                    loc(),
                    format!("the face announces {k} corners but lists fewer"),
                ));
            };
            match parse_i64(tok) {
                Some(v) if v >= 0 && (v as u64) < nv as u64 => corners.push(v as u32),
                Some(v) => {
                    return Err(parse_error(
                        loc(),
                        format!(
                            "face refers to vertex {v}, but the file has only {nv} vertices (valid: 0 to {})",
                            nv.saturating_sub(1)
                        ),
                    ))
                }
                None => {
                    return Err(parse_error(
                        loc(),
                        format!("expected a vertex index, found '{}'", show(tok)),
                    ))
                }
            }
        }
        if t.next().is_some() {
            face_colors += 1;
        }
        b.polygon(&corners);
    }
    if has_normals {
        b.normals = Some(
            normals
                .into_iter()
                .map(|v| if v.is_finite() { v } else { DVec3::ZERO })
                .collect(),
        );
    }
    if has_colors {
        let scale = if colors_raw.iter().flatten().any(|&c| c > 1.0) {
            1.0
        } else {
            255.0
        };
        b.colors = Some(
            colors_raw
                .iter()
                .map(|c| c.map(|x| (x * scale).round().clamp(0.0, 255.0) as u8))
                .collect(),
        );
    }
    if face_colors > 0 {
        info.skipped.push(format!("{face_colors} face colour(s)"));
    }
    if has_tex {
        info.skipped.push("texture coordinates (ST)".into());
    }
    if extra_vertex_values > 0 {
        info.skipped.push(format!(
            "extra values on {extra_vertex_values} vertex line(s)"
        ));
    }
    if lines.next().is_some() {
        info.skipped.push("content after the last face".into());
    }
    let mesh = b.finish(&mut info)?;
    Ok((mesh, info))
}

/// Encode a mesh as OFF (`COFF` with integer colours when the mesh has colours).
pub(crate) fn encode(mesh: &Mesh) -> Vec<u8> {
    let mut s = String::with_capacity(mesh.vertex_count() * 40 + mesh.face_count() * 20);
    let colors = mesh.colors.as_deref();
    let _ = writeln!(
        s,
        "{}\n# written by bodymark {}\n{} {} 0",
        if colors.is_some() { "COFF" } else { "OFF" },
        env!("CARGO_PKG_VERSION"),
        mesh.vertex_count(),
        mesh.face_count()
    );
    for (i, p) in mesh.positions.iter().enumerate() {
        let _ = write!(s, "{:?} {:?} {:?}", p.x, p.y, p.z);
        if let Some(c) = colors {
            let _ = write!(s, " {} {} {} 255", c[i][0], c[i][1], c[i][2]);
        }
        s.push('\n');
    }
    for f in &mesh.faces {
        let _ = writeln!(s, "3 {} {} {}", f[0], f[1], f[2]);
    }
    s.into_bytes()
}
