//! Stanford PLY reader and writer (ASCII, binary little endian, binary big endian).
//!
//! Reads any numeric type for any property (`char uchar short ushort int uint float double`
//! and their `int8 … float64` aliases), vertex positions `x y z`, normals `nx ny nz`, colours
//! `red green blue` (integer or float), integer `label`s, face lists `vertex_indices` (or
//! `vertex_index`) with any integer count and index types, and triangle strips
//! (`tristrips`, `-1` restarts). Unknown properties and elements are skipped and listed in
//! [`ReadInfo::skipped`]. Polygons are fan-triangulated.
//!
//! Reference: Greg Turk, "The PLY Polygon File Format" (1994).

use super::builder::Builder;
use super::text::{parse_error, parse_f64, parse_i64, show, tokens, Lines};
use super::{Encoding, Format, PlyExtras, ReadInfo};
use crate::{DVec3, Error, Mesh, Result};
use std::fmt::Write as _;

/// A PLY scalar type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(s: &[u8]) -> Option<Scalar> {
        Some(match s {
            b"char" | b"int8" => Scalar::I8,
            b"uchar" | b"uint8" => Scalar::U8,
            b"short" | b"int16" => Scalar::I16,
            b"ushort" | b"uint16" => Scalar::U16,
            b"int" | b"int32" => Scalar::I32,
            b"uint" | b"uint32" => Scalar::U32,
            b"float" | b"float32" => Scalar::F32,
            b"double" | b"float64" => Scalar::F64,
            _ => return None,
        })
    }
    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }
    fn is_float(self) -> bool {
        matches!(self, Scalar::F32 | Scalar::F64)
    }
}

#[derive(Debug, Clone)]
enum Kind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Debug, Clone)]
struct Property {
    name: String,
    kind: Kind,
}

#[derive(Debug, Clone)]
struct Element {
    name: String,
    count: usize,
    props: Vec<Property>,
}

impl Element {
    /// Smallest number of bytes one element can take in a binary file.
    fn min_binary_size(&self) -> usize {
        self.props
            .iter()
            .map(|p| match p.kind {
                Kind::Scalar(s) => s.size(),
                Kind::List { count, .. } => count.size(),
            })
            .sum()
    }
}

struct Header {
    encoding: Encoding,
    elements: Vec<Element>,
    /// Byte offset of the first data byte.
    data_start: usize,
}

fn header_error(line: usize, message: impl Into<String>) -> Error {
    parse_error(format!("header line {line}"), message)
}

fn parse_header(data: &[u8]) -> Result<Header> {
    let mut lines = Lines::new(data);
    fn next_line<'a>(lines: &mut Lines<'a>) -> Option<(usize, &'a [u8])> {
        lines.next()
    }
    match next_line(&mut lines) {
        Some((_, l)) if l.trim_ascii() == b"ply" => {}
        _ => {
            return Err(parse_error(
                "byte 0",
                "not a PLY file: the first line must be 'ply'",
            ))
        }
    }
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        let Some((n, line)) = next_line(&mut lines) else {
            return Err(parse_error(
                "header",
                "the header has no 'end_header' line (file truncated or not PLY)",
            ));
        };
        let mut t = tokens(line);
        let Some(key) = t.next() else { continue };
        match key {
            b"end_header" => break,
            b"comment" | b"obj_info" => {}
            b"format" => {
                let f = t.next().unwrap_or_default();
                encoding = Some(match f {
                    b"ascii" => Encoding::Ascii,
                    b"binary_little_endian" => Encoding::BinaryLittleEndian,
                    b"binary_big_endian" => Encoding::BinaryBigEndian,
                    other => {
                        return Err(header_error(
                            n,
                            format!(
                                "unknown format '{}': expected ascii, binary_little_endian or binary_big_endian",
                                show(other)
                            ),
                        ))
                    }
                });
            }
            b"element" => {
                let (Some(name), Some(count)) = (t.next(), t.next()) else {
                    return Err(header_error(n, "expected 'element NAME COUNT'"));
                };
                let count = match parse_i64(count) {
                    Some(c) if (0..=i64::from(u32::MAX)).contains(&c) => c as usize,
                    _ => {
                        return Err(header_error(
                            n,
                            format!("element count '{}' is not a valid count", show(count)),
                        ))
                    }
                };
                elements.push(Element {
                    name: String::from_utf8_lossy(name).into_owned(),
                    count,
                    props: Vec::new(),
                });
            }
            b"property" => {
                let Some(el) = elements.last_mut() else {
                    return Err(header_error(
                        n,
                        "a 'property' line comes before any 'element'",
                    ));
                };
                let ty = t.next().unwrap_or_default();
                let kind = if ty == b"list" {
                    let (Some(c), Some(i)) = (t.next(), t.next()) else {
                        return Err(header_error(
                            n,
                            "expected 'property list COUNT_TYPE ITEM_TYPE NAME'",
                        ));
                    };
                    let (Some(count), Some(item)) = (Scalar::parse(c), Scalar::parse(i)) else {
                        return Err(header_error(
                            n,
                            format!("unknown list types '{}' '{}'", show(c), show(i)),
                        ));
                    };
                    if count.is_float() {
                        return Err(header_error(
                            n,
                            "a list's count type must be an integer type",
                        ));
                    }
                    Kind::List { count, item }
                } else {
                    Kind::Scalar(Scalar::parse(ty).ok_or_else(|| {
                        header_error(
                            n,
                            format!(
                                "unknown property type '{}': expected char uchar short ushort int uint float double (or int8 … float64)",
                                show(ty)
                            ),
                        )
                    })?)
                };
                let Some(name) = t.next() else {
                    return Err(header_error(n, "a property has no name"));
                };
                el.props.push(Property {
                    name: String::from_utf8_lossy(name).into_owned(),
                    kind,
                });
            }
            other => {
                return Err(header_error(
                    n,
                    format!("unexpected header keyword '{}'", show(other)),
                ))
            }
        }
    }
    let encoding =
        encoding.ok_or_else(|| parse_error("header", "the header has no 'format' line"))?;
    Ok(Header {
        encoding,
        elements,
        data_start: lines.offset().min(data.len()),
    })
}

/// Where values come from: a binary cursor or an ASCII token stream.
trait Source {
    /// Read one value of type `ty` as `f64` (integers exactly).
    fn value(&mut self, ty: Scalar, what: &dyn Fn() -> String) -> Result<f64>;
    /// Read one integer value (floats are rejected).
    fn int(&mut self, ty: Scalar, what: &dyn Fn() -> String) -> Result<i64>;
    /// Bytes not read yet (an upper bound on how many more elements can follow).
    fn remaining(&self) -> usize;
    /// Binary sources: the data, the read position and whether it is big endian (for fast
    /// paths over fixed layouts).
    fn raw(&mut self) -> Option<(&[u8], &mut usize, bool)> {
        None
    }
}

struct Binary<'a> {
    data: &'a [u8],
    pos: usize,
    big: bool,
}

impl Binary<'_> {
    #[inline]
    fn take<const N: usize>(&mut self, what: &dyn Fn() -> String) -> Result<[u8; N]> {
        match self.data.get(self.pos..self.pos + N) {
            Some(s) => {
                self.pos += N;
                let mut a = [0u8; N];
                a.copy_from_slice(s);
                if self.big {
                    a.reverse();
                }
                Ok(a)
            }
            None => Err(parse_error(
                what(),
                format!(
                    "the file ends early (truncated at byte {} of {}); re-export or re-download it",
                    self.data.len(),
                    self.pos + N
                ),
            )),
        }
    }
}

impl Source for Binary<'_> {
    #[inline]
    fn value(&mut self, ty: Scalar, what: &dyn Fn() -> String) -> Result<f64> {
        Ok(match ty {
            Scalar::I8 => f64::from(i8::from_le_bytes(self.take::<1>(what)?)),
            Scalar::U8 => f64::from(self.take::<1>(what)?[0]),
            Scalar::I16 => f64::from(i16::from_le_bytes(self.take(what)?)),
            Scalar::U16 => f64::from(u16::from_le_bytes(self.take(what)?)),
            Scalar::I32 => f64::from(i32::from_le_bytes(self.take(what)?)),
            Scalar::U32 => f64::from(u32::from_le_bytes(self.take(what)?)),
            Scalar::F32 => f64::from(f32::from_le_bytes(self.take(what)?)),
            Scalar::F64 => f64::from_le_bytes(self.take(what)?),
        })
    }
    #[inline]
    fn int(&mut self, ty: Scalar, what: &dyn Fn() -> String) -> Result<i64> {
        Ok(match ty {
            Scalar::I8 => i64::from(i8::from_le_bytes(self.take::<1>(what)?)),
            Scalar::U8 => i64::from(self.take::<1>(what)?[0]),
            Scalar::I16 => i64::from(i16::from_le_bytes(self.take(what)?)),
            Scalar::U16 => i64::from(u16::from_le_bytes(self.take(what)?)),
            Scalar::I32 => i64::from(i32::from_le_bytes(self.take(what)?)),
            Scalar::U32 => i64::from(u32::from_le_bytes(self.take(what)?)),
            Scalar::F32 | Scalar::F64 => {
                let v = self.value(ty, what)?;
                if v.fract() != 0.0 || !v.is_finite() || v.abs() > 9.0e15 {
                    return Err(parse_error(
                        what(),
                        format!("expected an integer, found {v}"),
                    ));
                }
                v as i64
            }
        })
    }
    fn remaining(&self) -> usize {
        self.data.len().saturating_sub(self.pos)
    }
    fn raw(&mut self) -> Option<(&[u8], &mut usize, bool)> {
        Some((self.data, &mut self.pos, self.big))
    }
}

/// Fast path for binary faces stored as `list uchar int|uint vertex_indices` and nothing
/// else: reads the leading run of triangles directly and returns how many faces it read
/// (the general loop takes over at the first face that is not a valid triangle).
fn read_binary_triangles<S: Source>(
    el: &Element,
    src: &mut S,
    b: &mut Builder,
    vertex_count: usize,
) -> usize {
    let [Property {
        kind: Kind::List { count, item },
        ..
    }] = el.props.as_slice()
    else {
        return 0;
    };
    if !matches!(count, Scalar::U8 | Scalar::I8) || !matches!(item, Scalar::I32 | Scalar::U32) {
        return 0;
    }
    let Some((data, pos, big)) = src.raw() else {
        return 0;
    };
    let word = |at: usize| {
        let w: [u8; 4] = data[at..at + 4].try_into().expect("4 bytes");
        if big {
            u32::from_be_bytes(w)
        } else {
            u32::from_le_bytes(w)
        }
    };
    // Both int and uint indices are valid only below the vertex count (< 2^31 for int).
    let limit = vertex_count.min(u32::MAX as usize) as u64;
    let mut done = 0;
    while done < el.count {
        let at = *pos;
        if at + 13 > data.len() || data[at] != 3 {
            break;
        }
        let t = [word(at + 1), word(at + 5), word(at + 9)];
        if t.iter().any(|&v| u64::from(v) >= limit) {
            break;
        }
        b.polygon(&t);
        *pos = at + 13;
        done += 1;
    }
    done
}

struct Ascii<'a> {
    data: &'a [u8],
    pos: usize,
    line: usize,
}

impl<'a> Ascii<'a> {
    /// The next whitespace-separated token, or an error naming `what`.
    #[inline]
    fn token(&mut self, what: &dyn Fn() -> String) -> Result<&'a [u8]> {
        let d = self.data;
        while self.pos < d.len() && d[self.pos].is_ascii_whitespace() {
            if d[self.pos] == b'\n' {
                self.line += 1;
            }
            self.pos += 1;
        }
        let start = self.pos;
        while self.pos < d.len() && !d[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        if start == self.pos {
            return Err(parse_error(
                what(),
                "the file ends early (truncated); re-export or re-download it",
            ));
        }
        Ok(&d[start..self.pos])
    }
}

impl Source for Ascii<'_> {
    #[inline]
    fn value(&mut self, _ty: Scalar, what: &dyn Fn() -> String) -> Result<f64> {
        let tok = self.token(what)?;
        parse_f64(tok).ok_or_else(|| {
            parse_error(
                format!("{} (line {})", what(), self.line),
                format!("expected a number, found '{}'", show(tok)),
            )
        })
    }
    #[inline]
    fn int(&mut self, _ty: Scalar, what: &dyn Fn() -> String) -> Result<i64> {
        let tok = self.token(what)?;
        parse_i64(tok).ok_or_else(|| {
            parse_error(
                format!("{} (line {})", what(), self.line),
                format!("expected an integer, found '{}'", show(tok)),
            )
        })
    }
    fn remaining(&self) -> usize {
        self.data.len().saturating_sub(self.pos)
    }
}

/// What a vertex property is used for.
#[derive(Clone, Copy, PartialEq)]
enum Role {
    Pos(usize),
    Normal(usize),
    Color(usize),
    Label,
    Extra(usize),
    Skip,
}

fn color_value(v: f64, ty: Scalar) -> u8 {
    let v = match ty {
        Scalar::F32 | Scalar::F64 => v * 255.0,
        Scalar::U16 => v / 257.0,
        _ => v,
    };
    if v.is_finite() {
        v.round().clamp(0.0, 255.0) as u8
    } else {
        0
    }
}

/// Per-vertex scalar properties that are not positions, normals, colours or labels.
pub(crate) type Extras = Vec<(String, Vec<f64>)>;

pub(crate) fn read(data: &[u8], want_extras: bool) -> Result<(Mesh, ReadInfo, Extras)> {
    let header = parse_header(data)?;
    let mut info = ReadInfo::new(Format::Ply, header.encoding);
    let body = &data[header.data_start..];
    let vertex_count = header
        .elements
        .iter()
        .find(|e| e.name == "vertex")
        .map(|e| e.count)
        .ok_or_else(|| parse_error("header", "the file has no 'vertex' element"))?;
    // A header that claims more than the data holds would otherwise read face bytes as
    // vertices and then fail on garbage indices, or even succeed on garbage.
    if let Some(message) = overclaim(&header, body) {
        return Err(parse_error("header", message));
    }
    match header.encoding {
        Encoding::Ascii => {
            let mut src = Ascii {
                data: body,
                pos: 0,
                line: 0,
            };
            // Line numbers in the file: the data starts after the header's lines.
            src.line = 1 + data[..header.data_start]
                .iter()
                .filter(|&&b| b == b'\n')
                .count();
            read_body(&header, &mut src, vertex_count, want_extras, &mut info)
        }
        Encoding::BinaryLittleEndian | Encoding::BinaryBigEndian => {
            let mut src = Binary {
                data: body,
                pos: 0,
                big: header.encoding == Encoding::BinaryBigEndian,
            };
            let r = read_body(&header, &mut src, vertex_count, want_extras, &mut info)?;
            if src.pos < body.len() {
                info.skipped.push(format!(
                    "{} trailing byte(s) after the last element",
                    body.len() - src.pos
                ));
            }
            Ok(r)
        }
    }
    .map(|(mesh, extras)| (mesh, info, extras))
}

/// When the data is too short for the header's element counts (a truncated file, or a
/// header that over-claims), a message saying so with the counts, else `None`.
///
/// Binary: each element needs its fixed-size properties, each list its count, and a
/// `vertex_indices` list at least three indices. ASCII: each element needs a non-blank line.
fn overclaim(header: &Header, body: &[u8]) -> Option<String> {
    let counts = header
        .elements
        .iter()
        .map(|e| format!("{} {}", e.count, e.name))
        .collect::<Vec<_>>()
        .join(" and ");
    let vertex = header.elements.iter().find(|e| e.name == "vertex")?;
    let fixed = |e: &Element| e.props.iter().all(|p| matches!(p.kind, Kind::Scalar(_)));
    if header.encoding == Encoding::Ascii {
        let lines = body
            .split(|&b| b == b'\n')
            .filter(|l| !l.trim_ascii().is_empty())
            .count();
        let need: usize = header.elements.iter().map(|e| e.count).sum();
        if lines >= need {
            return None;
        }
        let there = vertex.count.saturating_sub(need - lines);
        return Some(format!(
            "the header claims {counts} elements ({need} lines of data), but the file has only \
             {lines} data lines: it is truncated, or the header over-claims (it would hold about \
             {there} vertices); re-export or re-download it"
        ));
    }
    let min_size = |e: &Element| -> usize {
        e.props
            .iter()
            .map(|p| match p.kind {
                Kind::Scalar(t) => t.size(),
                Kind::List { count, item } => {
                    let corners = if p.name == "vertex_indices" || p.name == "vertex_index" {
                        3
                    } else {
                        0
                    };
                    count.size() + corners * item.size()
                }
            })
            .sum()
    };
    let need = header.elements.iter().fold(0usize, |acc, e| {
        acc.saturating_add(e.count.saturating_mul(min_size(e)))
    });
    if body.len() >= need {
        return None;
    }
    let mut message = format!(
        "the header claims {counts} elements, which take at least {need} bytes, but the file \
         has only {} bytes after the header: it is truncated, or the header over-claims",
        body.len()
    );
    let vsize = min_size(vertex);
    if fixed(vertex) && vsize > 0 {
        let short = need - body.len();
        let there = vertex.count.saturating_sub(short.div_ceil(vsize));
        let _ = write!(
            message,
            " (if the faces are triangles, the data holds at most {there} of the {} vertices)",
            vertex.count
        );
    }
    message.push_str("; re-export or re-download it");
    Some(message)
}

fn read_body<S: Source>(
    header: &Header,
    src: &mut S,
    vertex_count: usize,
    want_extras: bool,
    info: &mut ReadInfo,
) -> Result<(Mesh, Extras)> {
    let mut b = Builder::default();
    let mut extras: Extras = Vec::new();
    let mut seen_vertex = false;
    for el in &header.elements {
        // Refuse counts the remaining bytes cannot hold before allocating anything.
        let ascii = matches!(header.encoding, Encoding::Ascii);
        let min_bytes = if ascii {
            el.props.len() * 2
        } else {
            el.min_binary_size()
        };
        if el.count.saturating_mul(min_bytes) > src.remaining() + usize::from(ascii) {
            return Err(parse_error(
                format!("element '{}'", el.name),
                format!(
                    "the header announces {} {} element(s) but the file is too short for them (truncated?)",
                    el.count, el.name
                ),
            ));
        }
        match el.name.as_str() {
            "vertex" if !seen_vertex => {
                seen_vertex = true;
                read_vertices(el, src, &mut b, want_extras, &mut extras, info)?;
            }
            "face" => read_faces(el, src, &mut b, vertex_count, false, info)?,
            "tristrips" => read_faces(el, src, &mut b, vertex_count, true, info)?,
            _ => {
                if el.count > 0 {
                    info.skipped
                        .push(format!("element '{}' ({} entries)", el.name, el.count));
                }
                if !el.props.is_empty() {
                    for i in 0..el.count {
                        let what = || format!("{} {i}", el.name);
                        skip_element(el, src, &what)?;
                    }
                }
            }
        }
    }
    info.vertices = b.positions.len();
    let mesh = b.finish(info)?;
    Ok((mesh, extras))
}

fn skip_element<S: Source>(el: &Element, src: &mut S, what: &dyn Fn() -> String) -> Result<()> {
    for p in &el.props {
        match p.kind {
            Kind::Scalar(ty) => {
                src.value(ty, what)?;
            }
            Kind::List { count, item } => {
                let n = src.int(count, what)?;
                if n < 0 {
                    return Err(parse_error(what(), format!("negative list length {n}")));
                }
                for _ in 0..n {
                    src.value(item, what)?;
                }
            }
        }
    }
    Ok(())
}

fn read_vertices<S: Source>(
    el: &Element,
    src: &mut S,
    b: &mut Builder,
    want_extras: bool,
    extras: &mut Extras,
    info: &mut ReadInfo,
) -> Result<()> {
    let mut roles = Vec::with_capacity(el.props.len());
    let mut have = [false; 10]; // x y z nx ny nz r g b label
    for p in &el.props {
        let role = match (p.name.as_str(), &p.kind) {
            ("x", Kind::Scalar(_)) => Role::Pos(0),
            ("y", Kind::Scalar(_)) => Role::Pos(1),
            ("z", Kind::Scalar(_)) => Role::Pos(2),
            ("nx", Kind::Scalar(_)) => Role::Normal(0),
            ("ny", Kind::Scalar(_)) => Role::Normal(1),
            ("nz", Kind::Scalar(_)) => Role::Normal(2),
            ("red" | "diffuse_red" | "r", Kind::Scalar(_)) => Role::Color(0),
            ("green" | "diffuse_green" | "g", Kind::Scalar(_)) => Role::Color(1),
            ("blue" | "diffuse_blue" | "b", Kind::Scalar(_)) => Role::Color(2),
            ("label", Kind::Scalar(t)) if !t.is_float() => Role::Label,
            (name, Kind::Scalar(_)) => {
                info.skipped.push(format!("vertex property '{name}'"));
                if want_extras {
                    extras.push((name.to_string(), Vec::with_capacity(el.count)));
                    Role::Extra(extras.len() - 1)
                } else {
                    Role::Skip
                }
            }
            (name, Kind::List { .. }) => {
                info.skipped.push(format!("vertex list property '{name}'"));
                Role::Skip
            }
        };
        let slot = match role {
            Role::Pos(k) => Some(k),
            Role::Normal(k) => Some(3 + k),
            Role::Color(k) => Some(6 + k),
            Role::Label => Some(9),
            _ => None,
        };
        if let Some(s) = slot {
            if have[s] {
                return Err(parse_error(
                    "header",
                    format!("vertex property '{}' appears twice", p.name),
                ));
            }
            have[s] = true;
        }
        roles.push(role);
    }
    if !(have[0] && have[1] && have[2]) {
        return Err(parse_error(
            "header",
            "the vertex element lacks one of the properties x, y, z",
        ));
    }
    let normals = have[3] && have[4] && have[5];
    let colors = have[6] && have[7] && have[8];
    if (have[3] || have[4] || have[5]) && !normals {
        info.skipped
            .push("incomplete normals (need nx ny nz)".into());
    }
    if (have[6] || have[7] || have[8]) && !colors {
        info.skipped
            .push("incomplete colours (need red green blue)".into());
    }
    let n = el.count;
    b.positions.reserve_exact(n);
    let mut ns = Vec::with_capacity(if normals { n } else { 0 });
    let mut cs = Vec::with_capacity(if colors { n } else { 0 });
    let mut ls = Vec::with_capacity(if have[9] { n } else { 0 });
    for i in 0..n {
        let what = || format!("vertex {i}");
        let (mut p, mut nn, mut c, mut label) = ([0.0; 3], [0.0; 3], [0u8; 3], 0i64);
        for (prop, role) in el.props.iter().zip(&roles) {
            match (*role, &prop.kind) {
                (Role::Pos(k), Kind::Scalar(t)) => p[k] = src.value(*t, &what)?,
                (Role::Normal(k), Kind::Scalar(t)) => nn[k] = src.value(*t, &what)?,
                (Role::Color(k), Kind::Scalar(t)) => c[k] = color_value(src.value(*t, &what)?, *t),
                (Role::Label, Kind::Scalar(t)) => label = src.int(*t, &what)?,
                (Role::Extra(k), Kind::Scalar(t)) => {
                    let v = src.value(*t, &what)?;
                    extras[k].1.push(v);
                }
                (_, Kind::Scalar(t)) => {
                    src.value(*t, &what)?;
                }
                (_, Kind::List { count, item }) => {
                    let m = src.int(*count, &what)?;
                    if m < 0 {
                        return Err(parse_error(what(), format!("negative list length {m}")));
                    }
                    for _ in 0..m {
                        src.value(*item, &what)?;
                    }
                }
            }
        }
        let p = DVec3::from_array(p);
        Builder::check_finite(p, i, what)?;
        b.positions.push(p);
        if normals {
            let v = DVec3::from_array(nn);
            ns.push(if v.is_finite() { v } else { DVec3::ZERO });
        }
        if colors {
            cs.push(c);
        }
        if have[9] {
            ls.push(label.clamp(i64::from(i32::MIN), i64::from(i32::MAX)) as i32);
        }
    }
    b.normals = normals.then_some(ns);
    b.colors = colors.then_some(cs);
    b.labels = have[9].then_some(ls);
    Ok(())
}

fn read_faces<S: Source>(
    el: &Element,
    src: &mut S,
    b: &mut Builder,
    vertex_count: usize,
    strips: bool,
    info: &mut ReadInfo,
) -> Result<()> {
    let list = el.props.iter().position(|p| {
        matches!(p.kind, Kind::List { .. })
            && (p.name == "vertex_indices" || p.name == "vertex_index")
    });
    let Some(list) = list else {
        return Err(parse_error(
            "header",
            format!(
                "the '{}' element has no 'vertex_indices' list property",
                el.name
            ),
        ));
    };
    for (k, p) in el.props.iter().enumerate() {
        if k != list {
            info.skipped
                .push(format!("{} property '{}'", el.name, p.name));
        }
    }
    b.faces.reserve(el.count);
    let fast = if strips {
        0
    } else {
        read_binary_triangles(el, src, b, vertex_count)
    };
    let mut corners: Vec<u32> = Vec::with_capacity(8);
    for i in fast..el.count {
        let what = || format!("{} {i}", el.name);
        for (k, p) in el.props.iter().enumerate() {
            match p.kind {
                Kind::Scalar(t) => {
                    src.value(t, &what)?;
                }
                Kind::List { count, item } => {
                    let m = src.int(count, &what)?;
                    if m < 0 {
                        return Err(parse_error(what(), format!("negative list length {m}")));
                    }
                    if k != list {
                        for _ in 0..m {
                            src.value(item, &what)?;
                        }
                        continue;
                    }
                    corners.clear();
                    for _ in 0..m {
                        let v = src.int(item, &what)?;
                        if strips && v < 0 {
                            strip_triangles(&corners, b);
                            corners.clear();
                            continue;
                        }
                        if v < 0 || v as u64 >= vertex_count as u64 {
                            return Err(parse_error(
                                what(),
                                format!(
                                    "refers to vertex {v}, but the file has only {vertex_count} vertices (valid: 0 to {})",
                                    vertex_count.saturating_sub(1)
                                ),
                            ));
                        }
                        corners.push(v as u32);
                    }
                    if strips {
                        strip_triangles(&corners, b);
                    } else {
                        b.polygon(&corners);
                    }
                }
            }
        }
    }
    Ok(())
}

/// Triangles of a strip `v0 v1 v2 v3 …`, alternating orientation.
fn strip_triangles(strip: &[u32], b: &mut Builder) {
    for k in 2..strip.len() {
        let (a, c, d) = (strip[k - 2], strip[k - 1], strip[k]);
        if a == c || c == d || a == d {
            continue; // degenerate joins between strips
        }
        b.polygon(&if k % 2 == 0 { [a, c, d] } else { [c, a, d] });
    }
}

/// Encode a mesh as PLY.
pub(crate) fn encode(mesh: &Mesh, extras: &PlyExtras) -> Result<Vec<u8>> {
    mesh.validate()?;
    let n = mesh.vertex_count();
    let colors = extras.colors.or(mesh.colors.as_deref());
    let labels = extras.labels.or(mesh.labels.as_deref());
    let normals = if extras.normals {
        mesh.normals.as_deref()
    } else {
        None
    };
    let check = |attribute: &'static str, len: usize| {
        if len == n {
            Ok(())
        } else {
            Err(Error::AttributeLength {
                attribute,
                len,
                vertex_count: n,
            })
        }
    };
    if let Some(c) = colors {
        check("colors", c.len())?;
    }
    if let Some(l) = labels {
        check("labels", l.len())?;
    }
    const RESERVED: [&str; 10] = [
        "x", "y", "z", "nx", "ny", "nz", "red", "green", "blue", "label",
    ];
    for (name, values) in &extras.scalars {
        check("scalar", values.len())?;
        if name.is_empty()
            || !name.bytes().all(|c| c.is_ascii_alphanumeric() || c == b'_')
            || RESERVED.contains(name)
        {
            return Err(Error::Invalid(format!(
                "'{name}' cannot be a PLY property name: use letters, digits and '_', and not one of {RESERVED:?}"
            )));
        }
    }
    if n > i32::MAX as usize {
        return Err(Error::Invalid(format!(
            "{n} vertices is more than a PLY 'int' index can address"
        )));
    }
    let double = extras.double_precision;
    let real = if double { "double" } else { "float" };
    let mut h = String::new();
    let fmt = match extras.encoding {
        Encoding::Ascii => "ascii",
        Encoding::BinaryLittleEndian => "binary_little_endian",
        Encoding::BinaryBigEndian => "binary_big_endian",
    };
    let _ = writeln!(h, "ply\nformat {fmt} 1.0");
    let _ = writeln!(
        h,
        "comment written by bodymark {}",
        env!("CARGO_PKG_VERSION")
    );
    for c in &extras.comments {
        let _ = writeln!(h, "comment {}", c.replace(['\n', '\r'], " "));
    }
    let _ = writeln!(h, "element vertex {n}");
    for a in ["x", "y", "z"] {
        let _ = writeln!(h, "property {real} {a}");
    }
    if normals.is_some() {
        for a in ["nx", "ny", "nz"] {
            let _ = writeln!(h, "property {real} {a}");
        }
    }
    if colors.is_some() {
        h.push_str("property uchar red\nproperty uchar green\nproperty uchar blue\n");
    }
    if labels.is_some() {
        h.push_str("property int label\n");
    }
    for (name, _) in &extras.scalars {
        let _ = writeln!(h, "property float {name}");
    }
    let _ = writeln!(
        h,
        "element face {}\nproperty list uchar int vertex_indices\nend_header",
        mesh.face_count()
    );
    let mut out = h.into_bytes();
    if extras.encoding == Encoding::Ascii {
        let mut s = String::with_capacity(n * 48 + mesh.face_count() * 20);
        for i in 0..n {
            let p = mesh.positions[i];
            if double {
                let _ = write!(s, "{:?} {:?} {:?}", p.x, p.y, p.z);
            } else {
                let _ = write!(s, "{:?} {:?} {:?}", p.x as f32, p.y as f32, p.z as f32);
            }
            if let Some(ns) = normals {
                let v = ns[i];
                if double {
                    let _ = write!(s, " {:?} {:?} {:?}", v.x, v.y, v.z);
                } else {
                    let _ = write!(s, " {:?} {:?} {:?}", v.x as f32, v.y as f32, v.z as f32);
                }
            }
            if let Some(c) = colors {
                let _ = write!(s, " {} {} {}", c[i][0], c[i][1], c[i][2]);
            }
            if let Some(l) = labels {
                let _ = write!(s, " {}", l[i]);
            }
            for (_, v) in &extras.scalars {
                let _ = write!(s, " {:?}", v[i] as f32);
            }
            s.push('\n');
        }
        for f in &mesh.faces {
            let _ = writeln!(s, "3 {} {} {}", f[0], f[1], f[2]);
        }
        out.extend_from_slice(s.as_bytes());
        return Ok(out);
    }
    let big = extras.encoding == Encoding::BinaryBigEndian;
    let mut stride = if double { 24 } else { 12 };
    stride += normals.map_or(0, |_| if double { 24 } else { 12 });
    stride += colors.map_or(0, |_| 3) + labels.map_or(0, |_| 4) + 4 * extras.scalars.len();
    out.reserve(n * stride + mesh.face_count() * 13);
    macro_rules! put {
        ($v:expr) => {
            if big {
                out.extend_from_slice(&$v.to_be_bytes())
            } else {
                out.extend_from_slice(&$v.to_le_bytes())
            }
        };
    }
    for i in 0..n {
        let mut reals = |v: DVec3| {
            for x in v.to_array() {
                if double {
                    put!(x);
                } else {
                    put!(x as f32);
                }
            }
        };
        reals(mesh.positions[i]);
        if let Some(ns) = normals {
            reals(ns[i]);
        }
        if let Some(c) = colors {
            out.extend_from_slice(&c[i]);
        }
        if let Some(l) = labels {
            put!(l[i]);
        }
        for (_, v) in &extras.scalars {
            put!(v[i] as f32);
        }
    }
    for f in &mesh.faces {
        out.push(3);
        for &v in f {
            put!(v as i32);
        }
    }
    Ok(out)
}
