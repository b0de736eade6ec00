//! Wavefront OBJ reader and writer.
//!
//! Reads `v` (with optional `w` or per-vertex `r g b` colour, as written by many scanners),
//! `vn` (kept as per-vertex normals when every vertex has one consistent normal), `f` with
//! `v`, `v/vt`, `v/vt/vn` or `v//vn` corners, 1-based or negative (relative) indices, n-gons
//! fan-triangulated. `vt`, `g`, `o`, `s`, `usemtl`, `mtllib`, `l`, `p` and comments are accepted
//! and ignored (counted in [`ReadInfo::skipped`]).

use super::builder::Builder;
use super::text::{
    at_line, binary_byte, finite_f64, line_column, parse_error, parse_i64, show, tokens, Lines,
};
use super::{Encoding, Format, ReadInfo};
use crate::{DVec3, Mesh, Result};
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// Resolve an OBJ index (1-based, or negative relative to `count` elements defined so far) to
/// a 0-based index. `None` for index 0 or a negative index before the first element.
#[inline]
fn resolve(raw: i64, count: usize) -> Option<i64> {
    if raw > 0 {
        Some(raw - 1)
    } else if raw < 0 {
        let r = count as i64 + raw;
        (r >= 0).then_some(r)
    } else {
        None
    }
}

/// An error for data that is not OBJ text: binary bytes near the start.
fn not_text(data: &[u8]) -> Option<crate::Error> {
    let head = &data[..data.len().min(4096)];
    let (at, byte) = binary_byte(head)?;
    let (line, col) = line_column(head, at);
    Some(parse_error(
        format!("line {line}"),
        format!(
            "not an OBJ file: byte 0x{byte:02x} at column {col} is binary data, and OBJ is a \
             text format (is this a binary PLY or STL, or a compressed file, with the wrong \
             extension?)"
        ),
    ))
}

pub(crate) fn read(data: &[u8]) -> Result<(Mesh, ReadInfo)> {
    let data = data.strip_prefix(b"\xef\xbb\xbf").unwrap_or(data);
    if let Some(e) = not_text(data) {
        return Err(e);
    }
    let mut info = ReadInfo::new(Format::Obj, Encoding::Ascii);
    // The first line whose keyword is not OBJ, for the message when nothing OBJ is found.
    let mut first_unknown: Option<(usize, String)> = None;
    let mut b = Builder::default();
    let mut colors: Vec<[f64; 3]> = Vec::new();
    let mut colored_vertices = 0usize;
    let mut vn: Vec<DVec3> = Vec::new();
    // Per vertex: the vn index its corners use (u32::MAX: none yet).
    let mut vn_of_v: Vec<u32> = Vec::new();
    let mut vn_conflicts = 0usize;
    let mut vn_bad = 0usize;
    let mut corners_with_vn = 0usize;
    let mut vt_count = 0usize;
    let mut ignored: BTreeMap<String, usize> = BTreeMap::new();
    // The largest forward reference (a positive index not yet defined) and its line.
    let mut forward: Option<(i64, usize)> = None;
    let mut corners: Vec<u32> = Vec::with_capacity(8);
    let mut corner_vn: Vec<Option<i64>> = Vec::with_capacity(8);

    for (line_no, line) in Lines::new(data) {
        let mut t = tokens(line);
        let Some(key) = t.next() else { continue };
        match key {
            b"v" => {
                let vertex = b.positions.len();
                let loc = || at_line(line_no);
                let mut vals = [0.0f64; 7];
                let mut n = 0;
                for tok in t.by_ref() {
                    if n == 7 {
                        return Err(parse_error(
                            at_line(line_no),
                            "a 'v' line has more than 7 numbers; expected 'v x y z [w]' or 'v x y z r g b'",
                        ));
                    }
                    vals[n] = finite_f64(tok, &format!("a coordinate of vertex {vertex}"), loc)?;
                    n += 1;
                }
                if n < 3 {
                    return Err(parse_error(
                        at_line(line_no),
                        format!("vertex {vertex} has {n} coordinate(s); a 'v' line needs x y z"),
                    ));
                }
                b.positions.push(DVec3::new(vals[0], vals[1], vals[2]));
                if n >= 6 {
                    colors.resize(vertex, [f64::NAN; 3]);
                    colors.push([vals[3], vals[4], vals[5]]);
                    colored_vertices += 1;
                }
            }
            b"vn" => {
                let mut vals = [0.0f64; 3];
                let mut n = 0;
                for tok in t.by_ref().take(3) {
                    vals[n] = finite_f64(tok, "a normal component", || at_line(line_no))?;
                    n += 1;
                }
                if n < 3 {
                    return Err(parse_error(
                        at_line(line_no),
                        "a 'vn' line needs three numbers",
                    ));
                }
                vn.push(DVec3::from_array(vals));
            }
            b"vt" => vt_count += 1,
            b"f" | b"fo" => {
                corners.clear();
                corner_vn.clear();
                for tok in t {
                    let mut parts = tok.split(|&c| c == b'/');
                    let vtok = parts.next().unwrap_or_default();
                    let raw = parse_i64(vtok).ok_or_else(|| {
                        parse_error(
                            at_line(line_no),
                            format!("expected a vertex index in a face, found '{}'", show(tok)),
                        )
                    })?;
                    let count = b.positions.len();
                    let idx = resolve(raw, count).ok_or_else(|| {
                        parse_error(
                            at_line(line_no),
                            format!(
                                "face refers to vertex {raw}, which does not exist ({count} vertices defined so far; OBJ indices start at 1)"
                            ),
                        )
                    })?;
                    if idx >= count as i64 && forward.is_none_or(|(m, _)| idx > m) {
                        forward = Some((idx, line_no));
                    }
                    if idx > i64::from(u32::MAX) {
                        return Err(parse_error(
                            at_line(line_no),
                            format!("vertex index {raw} is too large"),
                        ));
                    }
                    corners.push(idx as u32);
                    let _vt = parts.next();
                    corner_vn.push(match parts.next() {
                        Some(n) if !n.is_empty() => {
                            match parse_i64(n).and_then(|r| resolve(r, vn.len())) {
                                Some(k) if (k as usize) < vn.len() => Some(k),
                                _ => {
                                    vn_bad += 1;
                                    None
                                }
                            }
                        }
                        _ => None,
                    });
                }
                if vn_of_v.len() < b.positions.len() {
                    vn_of_v.resize(b.positions.len(), u32::MAX);
                }
                for (&v, n) in corners.iter().zip(&corner_vn) {
                    let Some(n) = *n else { continue };
                    corners_with_vn += 1;
                    let v = v as usize;
                    if v >= vn_of_v.len() {
                        vn_of_v.resize(v + 1, u32::MAX);
                    }
                    let slot = &mut vn_of_v[v];
                    if *slot == u32::MAX {
                        *slot = n as u32;
                    } else if *slot != n as u32 && vn[*slot as usize] != vn[n as usize] {
                        vn_conflicts += 1;
                    }
                }
                b.polygon(&corners);
            }
            _ if key.starts_with(b"#") => {}
            b"g" | b"o" | b"s" | b"usemtl" | b"mtllib" => {}
            other => {
                if first_unknown.is_none() {
                    first_unknown = Some((line_no, show(other)));
                }
                *ignored.entry(show(other)).or_default() += 1
            }
        }
    }
    if b.positions.is_empty() && b.polygons == 0 {
        if let Some((line, key)) = first_unknown {
            return Err(parse_error(
                at_line(line),
                format!(
                    "not an OBJ file: it has no 'v' or 'f' lines, and line {line} starts with \
                     '{key}', which is not an OBJ keyword (is the file in another format?)"
                ),
            ));
        }
    }

    let nv = b.positions.len();
    info.vertices = nv;
    if let Some((idx, line)) = forward {
        if idx >= nv as i64 {
            return Err(parse_error(
                at_line(line),
                format!(
                    "face refers to vertex {}, but the file defines only {nv} vertices",
                    idx + 1
                ),
            ));
        }
    }
    // Colours: kept when every vertex has one; values in [0, 1] (or 0–255 if any exceeds 1).
    if colored_vertices > 0 {
        if colored_vertices == nv {
            let scale = if colors.iter().flatten().any(|&c| c > 1.0) {
                1.0
            } else {
                255.0
            };
            b.colors = Some(
                colors
                    .iter()
                    .map(|c| c.map(|x| (x * scale).round().clamp(0.0, 255.0) as u8))
                    .collect(),
            );
        } else {
            info.skipped.push(format!(
                "vertex colours (only {colored_vertices} of {nv} vertices have one)"
            ));
        }
    }
    // Normals: kept when every referenced vertex has exactly one.
    if !vn.is_empty() || corners_with_vn > 0 {
        vn_of_v.resize(nv, u32::MAX);
        let mut referenced = vec![false; nv];
        for f in &b.faces {
            for &v in f {
                referenced[v as usize] = true;
            }
        }
        let missing = (0..nv)
            .filter(|&v| referenced[v] && vn_of_v[v] == u32::MAX)
            .count();
        if vn_bad == 0 && vn_conflicts == 0 && missing == 0 && corners_with_vn > 0 {
            b.normals = Some(
                vn_of_v
                    .iter()
                    .map(|&k| {
                        if k == u32::MAX {
                            DVec3::ZERO
                        } else {
                            vn[k as usize].normalize_or_zero()
                        }
                    })
                    .collect(),
            );
        } else {
            let mut why = String::new();
            if vn_bad > 0 {
                let _ = write!(why, "{vn_bad} corner(s) with an invalid normal index; ");
            }
            if vn_conflicts > 0 {
                let _ = write!(
                    why,
                    "{vn_conflicts} vertex corner(s) with differing normals; "
                );
            }
            if missing > 0 {
                let _ = write!(why, "{missing} vertex(es) without a normal; ");
            }
            if corners_with_vn == 0 {
                why.push_str("no face uses them; ");
            }
            info.skipped.push(format!(
                "{} normal(s) (vn): {}recompute them with Mesh::vertex_normals",
                vn.len(),
                why
            ));
        }
    }
    if vt_count > 0 {
        info.skipped
            .push(format!("{vt_count} texture coordinate(s) (vt)"));
    }
    for (k, n) in ignored {
        info.skipped.push(format!("{n} '{k}' line(s)"));
    }
    let mesh = b.finish(&mut info)?;
    Ok((mesh, info))
}

/// Encode a mesh as OBJ text: `v x y z [r g b]`, `vn` (when the mesh has normals) and `f`
/// lines. Numbers are printed with the shortest representation that reads back to the same
/// `f64`. Labels are not representable in OBJ and are not written.
pub(crate) fn encode(mesh: &Mesh) -> Vec<u8> {
    let mut s = String::with_capacity(mesh.vertex_count() * 40 + mesh.face_count() * 24);
    let _ = writeln!(
        s,
        "# written by bodymark {}\n# {} vertices, {} faces",
        env!("CARGO_PKG_VERSION"),
        mesh.vertex_count(),
        mesh.face_count()
    );
    for (i, p) in mesh.positions.iter().enumerate() {
        let _ = write!(s, "v {:?} {:?} {:?}", p.x, p.y, p.z);
        if let Some(c) = &mesh.colors {
            let [r, g, b] = c[i].map(|x| f64::from(x) / 255.0);
            let _ = write!(s, " {r:?} {g:?} {b:?}");
        }
        s.push('\n');
    }
    if let Some(ns) = &mesh.normals {
        for n in ns {
            let _ = writeln!(s, "vn {:?} {:?} {:?}", n.x, n.y, n.z);
        }
    }
    let with_n = mesh.normals.is_some();
    for f in &mesh.faces {
        let [a, b, c] = f.map(|v| v as u64 + 1);
        if with_n {
            let _ = writeln!(s, "f {a}//{a} {b}//{b} {c}//{c}");
        } else {
            let _ = writeln!(s, "f {a} {b} {c}");
        }
    }
    s.into_bytes()
}
