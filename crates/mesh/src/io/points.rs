//! Point-cloud readers: `.xyz`/`.txt`/`.asc` and `.pts` text, PCL's `.pcd` (ASCII, binary and
//! binary_compressed), and any mesh file without faces (a PLY of vertices only is the most
//! common scanner export).

use super::text::{parse_error, parse_f64, show, Lines};
use super::{Encoding, ReadInfo};
use crate::{DVec3, Error, Result};
use serde::{Deserialize, Serialize};

/// A point cloud as read.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PointCloud {
    /// Point positions.
    pub positions: Vec<DVec3>,
    /// Per-point normals, when the file has them (as given: not necessarily unit or
    /// oriented).
    pub normals: Option<Vec<DVec3>>,
    /// Per-point RGB colours, when the file has them.
    pub colors: Option<Vec<[u8; 3]>>,
}

/// A point-cloud file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CloudFormat {
    /// A PLY file of vertices only.
    Ply,
    /// An OBJ file of `v` lines only.
    Obj,
    /// An OFF file without faces.
    Off,
    /// Text, one point per line: `x y z`, optionally followed by normals or colours.
    Xyz,
    /// Leica PTS text: an optional count line, then `x y z [intensity] [r g b]`.
    Pts,
    /// Point Cloud Library PCD (v0.7): ASCII, binary or binary_compressed.
    Pcd,
}

impl CloudFormat {
    /// The format of a point-cloud-only extension (`.xyz`, `.txt`, `.asc`, `.pts`, `.pcd`, any
    /// case, `.gz` looked through), or `None`.
    pub fn from_path(path: &std::path::Path) -> Option<CloudFormat> {
        let mut p = path.to_path_buf();
        if p.extension().is_some_and(|e| e.eq_ignore_ascii_case("gz")) {
            p = p.with_extension("");
        }
        let ext = p.extension()?.to_str()?.to_ascii_lowercase();
        Some(match ext.as_str() {
            "xyz" | "txt" | "asc" => CloudFormat::Xyz,
            "pts" => CloudFormat::Pts,
            "pcd" => CloudFormat::Pcd,
            _ => return None,
        })
    }
}

impl std::fmt::Display for CloudFormat {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            CloudFormat::Ply => "PLY",
            CloudFormat::Obj => "OBJ",
            CloudFormat::Off => "OFF",
            CloudFormat::Xyz => "XYZ",
            CloudFormat::Pts => "PTS",
            CloudFormat::Pcd => "PCD",
        })
    }
}

/// What a point-cloud reader found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CloudInfo {
    /// The format read.
    pub format: CloudFormat,
    /// Text or binary.
    pub encoding: Encoding,
    /// Whether the file was gzip-compressed.
    pub gzip: bool,
    /// Points as stored in the file.
    pub stored: usize,
    /// Points dropped because a coordinate was not finite (PCD's organised clouds mark
    /// missing pixels with NaN).
    pub non_finite_dropped: usize,
    /// What the file held that was not kept, one line each.
    pub skipped: Vec<String>,
}

impl CloudInfo {
    fn new(format: CloudFormat, encoding: Encoding) -> Self {
        Self {
            format,
            encoding,
            gzip: false,
            stored: 0,
            non_finite_dropped: 0,
            skipped: Vec::new(),
        }
    }

    /// The info of a mesh file read without faces.
    pub(crate) fn from_mesh_info(info: &ReadInfo) -> Self {
        let format = match info.format {
            super::Format::Ply => CloudFormat::Ply,
            super::Format::Obj => CloudFormat::Obj,
            super::Format::Off | super::Format::Stl => CloudFormat::Off,
        };
        Self {
            format,
            encoding: info.encoding,
            gzip: info.gzip,
            stored: info.vertices,
            non_finite_dropped: 0,
            skipped: info.skipped.clone(),
        }
    }
}

fn unit_like(v: &[f64]) -> bool {
    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    (l - 1.0).abs() < 0.02
}

fn colour_like(v: &[f64]) -> bool {
    v.iter()
        .all(|&x| x.fract() == 0.0 && (0.0..=255.0).contains(&x))
}

/// Text clouds: one point per line, fields split by whitespace, commas or semicolons; `#` and
/// `//` comment lines and a first line of column names are skipped. Columns 4–6 are taken
/// for normals when they are of unit length on every line, for colours when they are
/// integers 0–255 on every line (PTS: column 4 is the intensity, 5–7 the colour).
pub(crate) fn read_text(
    data: &[u8],
    format: CloudFormat,
) -> Result<(super::PointCloud, CloudInfo)> {
    if let Some((at, b)) = super::text::binary_byte(data) {
        let (line, col) = super::text::line_column(data, at);
        return Err(parse_error(
            format!("line {line}, column {col}"),
            format!("byte 0x{b:02x} is not text; a {format} file is text, one point per line"),
        ));
    }
    let mut info = CloudInfo::new(format, Encoding::Ascii);
    let mut rows: Vec<f64> = Vec::new();
    let mut width = 0usize;
    let mut first = true;
    let mut count_line: Option<usize> = None;
    for (ln, line) in Lines::new(data) {
        let t = line.trim_ascii();
        if t.is_empty() || t.starts_with(b"#") || t.starts_with(b"//") {
            continue;
        }
        let toks: Vec<&[u8]> = t
            .split(|&b| b.is_ascii_whitespace() || b == b',' || b == b';')
            .filter(|s| !s.is_empty())
            .collect();
        let nums: Option<Vec<f64>> = toks.iter().map(|s| parse_f64(s)).collect();
        let was_first = std::mem::replace(&mut first, false);
        let Some(nums) = nums else {
            if was_first {
                info.skipped.push(format!("header line '{}'", show(t)));
                continue;
            }
            let bad = toks
                .iter()
                .find(|s| parse_f64(s).is_none())
                .copied()
                .unwrap_or(t);
            return Err(parse_error(
                format!("line {ln}"),
                format!("expected numbers (x y z …), found '{}'", show(bad)),
            ));
        };
        if was_first && nums.len() == 1 && format == CloudFormat::Pts {
            count_line = Some(nums[0] as usize);
            continue;
        }
        if nums.len() < 3 {
            return Err(parse_error(
                format!("line {ln}"),
                format!(
                    "a point needs x y z; this line has {} number(s)",
                    nums.len()
                ),
            ));
        }
        if width == 0 {
            width = nums.len();
        } else if nums.len() != width {
            return Err(parse_error(
                format!("line {ln}"),
                format!("{} numbers where the lines before have {width}", nums.len()),
            ));
        }
        rows.extend_from_slice(&nums);
    }
    if width == 0 {
        return Err(Error::Empty("the file holds no points".into()));
    }
    let n = rows.len() / width;
    info.stored = n;
    if let Some(c) = count_line.filter(|&c| c != n) {
        log::warn!("the PTS count line says {c} points; the file holds {n}");
    }
    let row = |i: usize| &rows[i * width..(i + 1) * width];
    let (normal_cols, colour_cols) = match (format, width) {
        (CloudFormat::Pts, 7) => (None, Some(4)),
        (CloudFormat::Pts, 6) => (None, Some(3)),
        (_, w) if w >= 6 => {
            if (0..n).all(|i| unit_like(&row(i)[3..6])) {
                (
                    Some(3),
                    (w >= 9 && (0..n).all(|i| colour_like(&row(i)[6..9]))).then_some(6),
                )
            } else if (0..n).all(|i| colour_like(&row(i)[3..6])) {
                (
                    (w >= 9 && (0..n).all(|i| unit_like(&row(i)[6..9]))).then_some(6),
                    Some(3),
                )
            } else {
                (None, None)
            }
        }
        _ => (None, None),
    };
    let used = 3 + normal_cols.map_or(0, |_| 3) + colour_cols.map_or(0, |_| 3);
    if width > used {
        info.skipped.push(format!(
            "{} column(s) besides x y z{}{}",
            width - used,
            if normal_cols.is_some() {
                ", normals"
            } else {
                ""
            },
            if colour_cols.is_some() {
                ", colours"
            } else {
                ""
            }
        ));
    }
    let mut cloud = super::PointCloud {
        positions: Vec::with_capacity(n),
        normals: normal_cols.map(|_| Vec::with_capacity(n)),
        colors: colour_cols.map(|_| Vec::with_capacity(n)),
    };
    for i in 0..n {
        let r = row(i);
        let p = DVec3::new(r[0], r[1], r[2]);
        if !p.is_finite() {
            info.non_finite_dropped += 1;
            continue;
        }
        cloud.positions.push(p);
        if let (Some(c), Some(v)) = (normal_cols, cloud.normals.as_mut()) {
            v.push(DVec3::new(r[c], r[c + 1], r[c + 2]));
        }
        if let (Some(c), Some(v)) = (colour_cols, cloud.colors.as_mut()) {
            v.push([r[c] as u8, r[c + 1] as u8, r[c + 2] as u8]);
        }
    }
    Ok((cloud, info))
}

/// One field of a PCD header.
struct PcdField {
    name: String,
    size: usize,
    kind: u8,
    count: usize,
}

impl PcdField {
    fn bytes(&self) -> usize {
        self.size * self.count
    }

    /// The value of element 0 of this field stored at `b` (little endian).
    fn value(&self, b: &[u8]) -> f64 {
        match (self.kind, self.size) {
            (b'F', 4) => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            (b'F', 8) => f64::from_le_bytes(b[..8].try_into().expect("8 bytes")),
            (b'I', 1) => f64::from(b[0] as i8),
            (b'I', 2) => f64::from(i16::from_le_bytes([b[0], b[1]])),
            (b'I', 4) => f64::from(i32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            (b'U', 1) => f64::from(b[0]),
            (b'U', 2) => f64::from(u16::from_le_bytes([b[0], b[1]])),
            (b'U', 4) => f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            (b'I', 8) => i64::from_le_bytes(b[..8].try_into().expect("8 bytes")) as f64,
            (b'U', 8) => u64::from_le_bytes(b[..8].try_into().expect("8 bytes")) as f64,
            _ => f64::NAN,
        }
    }
}

/// A packed PCD colour word (`0x00RRGGBB`, little endian) from a field's bytes (fewer than
/// four are padded with zeros).
fn packed_colour(b: &[u8]) -> u32 {
    let at = |i: usize| b.get(i).copied().unwrap_or(0);
    u32::from_le_bytes([at(0), at(1), at(2), at(3)])
}

/// LZF decompression (Lehmann's liblzf format, which PCD's `binary_compressed` uses).
fn lzf_decompress(input: &[u8], out_len: usize) -> Option<Vec<u8>> {
    let mut out = Vec::with_capacity(out_len);
    let mut i = 0;
    while i < input.len() {
        let ctrl = input[i] as usize;
        i += 1;
        if ctrl < 32 {
            let len = ctrl + 1;
            if i + len > input.len() || out.len() + len > out_len {
                return None;
            }
            out.extend_from_slice(&input[i..i + len]);
            i += len;
        } else {
            let mut len = ctrl >> 5;
            if len == 7 {
                len += *input.get(i)? as usize;
                i += 1;
            }
            len += 2;
            let back = ((ctrl & 0x1f) << 8) + *input.get(i)? as usize + 1;
            i += 1;
            if back > out.len() || out.len() + len > out_len {
                return None;
            }
            let start = out.len() - back;
            for k in 0..len {
                out.push(out[start + k]);
            }
        }
    }
    (out.len() == out_len).then_some(out)
}

/// PCD v0.7 (Point Cloud Library): the header, then ASCII rows, binary rows, or LZF-compressed
/// field-major data. Fields `x y z`, `normal_x normal_y normal_z`, and `rgb`/`rgba` (packed
/// in a float or an unsigned int) are kept.
pub(crate) fn read_pcd(data: &[u8]) -> Result<(super::PointCloud, CloudInfo)> {
    let mut fields: Vec<PcdField> = Vec::new();
    let (mut sizes, mut types, mut counts): (Vec<usize>, Vec<u8>, Vec<usize>) = Default::default();
    let mut points: Option<usize> = None;
    let (mut width, mut height) = (None, None);
    let mut lines = Lines::new(data);
    let mut encoding = None;
    for (ln, line) in lines.by_ref() {
        let t = line.trim_ascii();
        if t.is_empty() || t.starts_with(b"#") {
            continue;
        }
        let mut toks = t
            .split(|b| b.is_ascii_whitespace())
            .filter(|s| !s.is_empty());
        let key = toks.next().unwrap_or_default().to_ascii_uppercase();
        let rest: Vec<&[u8]> = toks.collect();
        let num = |s: &[u8]| -> Result<usize> {
            std::str::from_utf8(s)
                .ok()
                .and_then(|s| s.parse().ok())
                .ok_or_else(|| {
                    parse_error(
                        format!("line {ln}"),
                        format!("expected a count, found '{}'", show(s)),
                    )
                })
        };
        match key.as_slice() {
            b"VERSION" | b"VIEWPOINT" => {}
            b"FIELDS" => {
                fields = rest
                    .iter()
                    .map(|s| PcdField {
                        name: String::from_utf8_lossy(s).into_owned(),
                        size: 4,
                        kind: b'F',
                        count: 1,
                    })
                    .collect()
            }
            b"SIZE" => sizes = rest.iter().map(|s| num(s)).collect::<Result<_>>()?,
            b"TYPE" => types = rest.iter().map(|s| s.first().copied().unwrap_or(b'?').to_ascii_uppercase()).collect(),
            b"COUNT" => counts = rest.iter().map(|s| num(s)).collect::<Result<_>>()?,
            b"WIDTH" => width = Some(num(rest.first().copied().unwrap_or_default())?),
            b"HEIGHT" => height = Some(num(rest.first().copied().unwrap_or_default())?),
            b"POINTS" => points = Some(num(rest.first().copied().unwrap_or_default())?),
            b"DATA" => {
                encoding = Some(String::from_utf8_lossy(rest.first().copied().unwrap_or_default()).to_ascii_lowercase());
                break;
            }
            _ => {
                return Err(parse_error(
                    format!("line {ln}"),
                    format!("'{}' is not a PCD header keyword (VERSION FIELDS SIZE TYPE COUNT WIDTH HEIGHT VIEWPOINT POINTS DATA)", show(&key)),
                ))
            }
        }
    }
    let Some(encoding) = encoding else {
        return Err(parse_error(
            "header",
            "no DATA line: this is not a complete PCD header",
        ));
    };
    if fields.is_empty() {
        return Err(parse_error("header", "no FIELDS line"));
    }
    for (i, f) in fields.iter_mut().enumerate() {
        if let Some(&s) = sizes.get(i) {
            f.size = s;
        }
        if let Some(&t) = types.get(i) {
            f.kind = t;
        }
        if let Some(&c) = counts.get(i) {
            f.count = c;
        }
        let ok = matches!(
            (f.kind, f.size),
            (b'F', 4 | 8) | (b'I' | b'U', 1 | 2 | 4 | 8)
        ) && (1..=65_536).contains(&f.count);
        if !ok {
            return Err(parse_error(
                "header",
                format!(
                    "field '{}' has TYPE {} SIZE {} COUNT {}, which PCD does not define",
                    f.name, f.kind as char, f.size, f.count
                ),
            ));
        }
    }
    if fields.len() > 4096 {
        return Err(parse_error(
            "header",
            format!("{} fields: more than a point cloud has", fields.len()),
        ));
    }
    let n = points
        .or_else(|| width?.checked_mul(height.unwrap_or(1)))
        .ok_or_else(|| {
            parse_error(
                "header",
                "neither POINTS nor WIDTH says how many points there are",
            )
        })?;
    let find = |name: &str| fields.iter().position(|f| f.name == name);
    let (Some(ix), Some(iy), Some(iz)) = (find("x"), find("y"), find("z")) else {
        return Err(parse_error("header", "the fields must include x, y and z"));
    };
    let normal_ix = match (find("normal_x"), find("normal_y"), find("normal_z")) {
        (Some(a), Some(b), Some(c)) => Some([a, b, c]),
        _ => None,
    };
    let colour_ix = find("rgb").or_else(|| find("rgba"));
    let offsets: Vec<usize> = fields
        .iter()
        .scan(0, |acc, f| {
            let o = *acc;
            *acc += f.bytes();
            Some(o)
        })
        .collect();
    let stride: usize = fields.iter().map(PcdField::bytes).sum();
    let body = &data[lines.offset().min(data.len())..];
    let enc = match encoding.as_str() {
        "ascii" => Encoding::Ascii,
        "binary" | "binary_compressed" => Encoding::BinaryLittleEndian,
        other => {
            return Err(parse_error(
                "header",
                format!("DATA '{other}' is not ascii, binary or binary_compressed"),
            ))
        }
    };
    let mut info = CloudInfo::new(CloudFormat::Pcd, enc);
    info.stored = n;
    let kept: Vec<&str> = [
        "x", "y", "z", "normal_x", "normal_y", "normal_z", "rgb", "rgba",
    ]
    .to_vec();
    for f in &fields {
        if !kept.contains(&f.name.as_str()) {
            info.skipped.push(format!("field '{}'", f.name));
        }
    }
    // Values as (point, field) → f64, plus the raw colour word.
    let mut values: Vec<f64> = Vec::new();
    let mut colours: Vec<u32> = Vec::new();
    let nf = fields.len();
    match encoding.as_str() {
        "ascii" => {
            // Every value takes at least two bytes ("0 ").
            let want: usize = fields.iter().map(|f| f.count).sum();
            if n.saturating_mul(want) > body.len() / 2 + 1 {
                return Err(parse_error(
                    "header",
                    format!("POINTS says {n}, more than the file can hold"),
                ));
            }
            values.reserve(n * nf);
            let mut row = 0;
            for (ln, line) in Lines::new(body) {
                let t = line.trim_ascii();
                if t.is_empty() {
                    continue;
                }
                if row == n {
                    break;
                }
                let toks: Vec<&[u8]> = t
                    .split(|b| b.is_ascii_whitespace())
                    .filter(|s| !s.is_empty())
                    .collect();
                let want: usize = fields.iter().map(|f| f.count).sum();
                if toks.len() < want {
                    return Err(parse_error(
                        format!("data line {ln}"),
                        format!("{} values where the fields need {want}", toks.len()),
                    ));
                }
                let mut k = 0;
                for (fi, f) in fields.iter().enumerate() {
                    let tok = toks[k];
                    let v = parse_f64(tok).ok_or_else(|| {
                        parse_error(
                            format!("data line {ln}"),
                            format!("expected a number for '{}', found '{}'", f.name, show(tok)),
                        )
                    })?;
                    if Some(fi) == colour_ix {
                        // Packed colour. PCL writes it as the integer 0x00RRGGBB whatever the
                        // TYPE; other writers print the float whose bits hold it.
                        let as_int = std::str::from_utf8(tok)
                            .ok()
                            .and_then(|t| t.parse::<u32>().ok());
                        colours.push(match as_int {
                            Some(w) => w,
                            None if f.kind == b'F' => (v as f32).to_bits(),
                            None => v as u32,
                        });
                    }
                    values.push(v);
                    k += f.count;
                }
                row += 1;
            }
            if row < n {
                return Err(parse_error(
                    "data",
                    format!("POINTS says {n} but the file holds {row} rows"),
                ));
            }
        }
        "binary" => {
            if stride == 0 || body.len() < n.saturating_mul(stride) {
                return Err(parse_error(
                    "data",
                    format!(
                        "{n} points of {stride} bytes need {} bytes; the file has {}",
                        n.saturating_mul(stride),
                        body.len()
                    ),
                ));
            }
            values.reserve(n * nf);
            for i in 0..n {
                let rec = &body[i * stride..(i + 1) * stride];
                for (fi, (f, &o)) in fields.iter().zip(&offsets).enumerate() {
                    let b = &rec[o..o + f.size];
                    if Some(fi) == colour_ix {
                        colours.push(packed_colour(b));
                    }
                    values.push(f.value(b));
                }
            }
        }
        _ => {
            // binary_compressed: u32 compressed size, u32 uncompressed size, LZF data; the
            // uncompressed data is field-major (all x, then all y, …).
            if body.len() < 8 {
                return Err(parse_error(
                    "data",
                    "the compressed block's sizes are missing",
                ));
            }
            let csize = u32::from_le_bytes(body[0..4].try_into().expect("4 bytes")) as usize;
            let usize_ = u32::from_le_bytes(body[4..8].try_into().expect("4 bytes")) as usize;
            if body.len() < 8 + csize
                || usize_ != n.saturating_mul(stride)
                || usize_ > 16 * body.len().max(1024)
            {
                return Err(parse_error(
                    "data",
                    format!("the compressed block says {csize} → {usize_} bytes, which does not fit {n} points of {stride} bytes in this file"),
                ));
            }
            let raw = lzf_decompress(&body[8..8 + csize], usize_)
                .ok_or_else(|| parse_error("data", "the LZF-compressed block is damaged"))?;
            values.reserve(n * nf);
            let field_start: Vec<usize> = offsets.iter().map(|&o| o * n).collect();
            for i in 0..n {
                for (fi, (f, &s)) in fields.iter().zip(&field_start).enumerate() {
                    let at = s + i * f.bytes();
                    let b = &raw[at..at + f.size];
                    if Some(fi) == colour_ix {
                        colours.push(packed_colour(b));
                    }
                    values.push(f.value(b));
                }
            }
        }
    }
    let mut cloud = super::PointCloud {
        positions: Vec::with_capacity(n),
        normals: normal_ix.map(|_| Vec::with_capacity(n)),
        colors: colour_ix.map(|_| Vec::with_capacity(n)),
    };
    for i in 0..n {
        let v = &values[i * nf..(i + 1) * nf];
        let p = DVec3::new(v[ix], v[iy], v[iz]);
        if !p.is_finite() {
            info.non_finite_dropped += 1;
            continue;
        }
        cloud.positions.push(p);
        if let (Some([a, b, c]), Some(out)) = (normal_ix, cloud.normals.as_mut()) {
            out.push(DVec3::new(v[a], v[b], v[c]));
        }
        if let Some(out) = cloud.colors.as_mut() {
            let w = colours[i];
            out.push([(w >> 16) as u8, (w >> 8) as u8, w as u8]);
        }
    }
    Ok((cloud, info))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::{read_scan, Scan};

    fn write(dir: &std::path::Path, name: &str, bytes: &[u8]) -> std::path::PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    }

    fn cloud(p: &std::path::Path) -> (PointCloud, CloudInfo) {
        match read_scan(p).unwrap() {
            Scan::Cloud(c, i) => (c, i),
            Scan::Mesh(..) => panic!("read as a mesh"),
        }
    }

    #[test]
    fn xyz_columns_are_told_apart() {
        let d = tempfile::tempdir().unwrap();
        let (c, i) = cloud(&write(
            d.path(),
            "a.xyz",
            b"# comment\nX Y Z\n0 0 0\n1,2,3\n4;5;6\n",
        ));
        assert_eq!(c.positions[2], DVec3::new(4.0, 5.0, 6.0));
        assert!(c.normals.is_none() && c.colors.is_none());
        assert_eq!(i.skipped.len(), 1, "{:?}", i.skipped);
        let (c, _) = cloud(&write(d.path(), "n.xyz", b"0 0 0 0 0 1\n1 0 0 0.6 0.8 0\n"));
        assert_eq!(c.normals.unwrap()[1], DVec3::new(0.6, 0.8, 0.0));
        let (c, _) = cloud(&write(d.path(), "c.txt", b"0 0 0 255 0 10\n1 0 0 3 4 5\n"));
        assert_eq!(c.colors.unwrap(), vec![[255, 0, 10], [3, 4, 5]]);
        // PTS: a count line, then x y z intensity r g b.
        let (c, i) = cloud(&write(
            d.path(),
            "s.pts",
            b"2\n0 0 0 -120 1 2 3\n1 1 1 80 4 5 6\n",
        ));
        assert_eq!(i.format, CloudFormat::Pts);
        assert_eq!(c.colors.unwrap()[1], [4, 5, 6]);
        assert_eq!(c.positions.len(), 2);
    }

    #[test]
    fn bad_text_is_named() {
        let d = tempfile::tempdir().unwrap();
        let p = write(d.path(), "bad.xyz", b"0 0 0\n1 2 x\n");
        let e = read_scan(&p).unwrap_err().to_string();
        assert!(
            e.contains("bad.xyz") && e.contains("line 2") && e.contains("'x'"),
            "{e}"
        );
        let p = write(d.path(), "ragged.xyz", b"0 0 0\n1 2 3 4\n");
        let e = read_scan(&p).unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("4 numbers"), "{e}");
        let p = write(d.path(), "empty.xyz", b"# nothing\n");
        let e = read_scan(&p).unwrap_err().to_string();
        assert!(e.contains("empty.xyz") && e.contains("no points"), "{e}");
    }

    fn pcd_header(data: &str, n: usize) -> String {
        format!(
            "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z normal_x normal_y normal_z rgb\nSIZE 4 4 4 4 4 4 4\nTYPE F F F F F F U\nCOUNT 1 1 1 1 1 1 1\nWIDTH {n}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA {data}\n"
        )
    }

    fn record(p: [f32; 3], n: [f32; 3], rgb: u32) -> Vec<u8> {
        let mut b = Vec::new();
        for v in p.iter().chain(&n) {
            b.extend_from_slice(&v.to_le_bytes());
        }
        b.extend_from_slice(&rgb.to_le_bytes());
        b
    }

    #[test]
    fn pcd_in_all_three_encodings() {
        let d = tempfile::tempdir().unwrap();
        let pts = [
            ([1.0f32, 2.0, 3.0], [0.0f32, 0.0, 1.0], 0x00ff_8001u32),
            ([f32::NAN, 0.0, 0.0], [0.0, 0.0, 1.0], 0),
            ([4.0, 5.0, 6.0], [1.0, 0.0, 0.0], 0x0000_00ff),
        ];
        // ASCII.
        let mut ascii = pcd_header("ascii", 3);
        for (p, n, c) in &pts {
            ascii += &format!(
                "{} {} {} {} {} {} {}\n",
                p[0], p[1], p[2], n[0], n[1], n[2], c
            );
        }
        // Binary.
        let mut binary = pcd_header("binary", 3).into_bytes();
        for (p, n, c) in &pts {
            binary.extend(record(*p, *n, *c));
        }
        // Binary compressed: field-major, LZF literal runs.
        let mut raw = Vec::new();
        for f in 0..7 {
            for (p, n, c) in &pts {
                let r = record(*p, *n, *c);
                raw.extend_from_slice(&r[f * 4..f * 4 + 4]);
            }
        }
        let mut lzf = Vec::new();
        for chunk in raw.chunks(32) {
            lzf.push((chunk.len() - 1) as u8);
            lzf.extend_from_slice(chunk);
        }
        let mut compressed = pcd_header("binary_compressed", 3).into_bytes();
        compressed.extend_from_slice(&(lzf.len() as u32).to_le_bytes());
        compressed.extend_from_slice(&(raw.len() as u32).to_le_bytes());
        compressed.extend(lzf);
        for (name, bytes) in [
            ("a.pcd", ascii.into_bytes()),
            ("b.pcd", binary),
            ("c.pcd", compressed),
        ] {
            let (c, i) = cloud(&write(d.path(), name, &bytes));
            assert_eq!(i.stored, 3, "{name}");
            assert_eq!(i.non_finite_dropped, 1, "{name}");
            assert_eq!(
                c.positions,
                vec![DVec3::new(1.0, 2.0, 3.0), DVec3::new(4.0, 5.0, 6.0)],
                "{name}"
            );
            assert_eq!(c.normals.unwrap()[1], DVec3::X, "{name}");
            assert_eq!(
                c.colors.unwrap(),
                vec![[0xff, 0x80, 0x01], [0, 0, 0xff]],
                "{name}"
            );
        }
        // A damaged compressed block and a short binary one are named, not a panic.
        let mut short = pcd_header("binary", 3).into_bytes();
        short.extend(record([0.0; 3], [0.0; 3], 0));
        let e = read_scan(&write(d.path(), "short.pcd", &short))
            .unwrap_err()
            .to_string();
        assert!(e.contains("short.pcd") && e.contains("need"), "{e}");
    }

    #[test]
    fn hostile_pcd_headers_are_refused_not_panics() {
        let d = tempfile::tempdir().unwrap();
        let cases: [(&str, &[u8], &str); 4] = [
            (
                "count.pcd",
                b"FIELDS a x y z\nCOUNT 9223372036854775808 9223372036854775808 1 1\nPOINTS 1\nDATA ascii\n1 2 3 4\n",
                "COUNT",
            ),
            (
                "many.pcd",
                b"FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 100000000\nDATA ascii\n\n\n\n",
                "more than the file can hold",
            ),
            (
                "lzf.pcd",
                b"FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 1\nDATA binary_compressed\n\x04\x00\x00\x00\x0c\x00\x00\x00\xe0\xff\x01\x02",
                "damaged",
            ),
            (
                "width.pcd",
                b"FIELDS x y z\nWIDTH 18446744073709551615\nHEIGHT 3\nDATA binary\n",
                "how many points",
            ),
        ];
        for (name, bytes, want) in cases {
            let e = read_scan(&write(d.path(), name, bytes))
                .unwrap_err()
                .to_string();
            assert!(e.contains(name) && e.contains(want), "{name}: {e}");
        }
    }

    #[test]
    fn pcl_ascii_colours_are_integers_even_when_typed_float() {
        let d = tempfile::tempdir().unwrap();
        let text = b"FIELDS x y z rgb rgba\nSIZE 4 4 4 4 4\nTYPE F F F F U\nPOINTS 1\nDATA ascii\n1 2 3 4294934529 255\n";
        let (c, _) = cloud(&write(d.path(), "pcl.pcd", text));
        // 0xFFFF8001: r = 0xFF, g = 0x80, b = 0x01, from the `rgb` field only.
        assert_eq!(c.colors.unwrap(), vec![[0xff, 0x80, 0x01]]);
    }

    #[test]
    fn lzf_back_references() {
        // "abcabcabc": 3 literals, then a back-reference of length 6 at distance 3.
        let input = [2u8, b'a', b'b', b'c', (4 << 5) as u8, 2];
        assert_eq!(lzf_decompress(&input, 9).unwrap(), b"abcabcabc");
        assert!(lzf_decompress(&input, 10).is_none());
        assert!(lzf_decompress(&[(1 << 5) as u8, 9], 3).is_none());
    }

    #[test]
    fn a_ply_of_vertices_is_a_cloud_and_a_mesh_is_a_mesh() {
        let d = tempfile::tempdir().unwrap();
        let ply = b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\nend_header\n0 0 0 0 0 1\n1 0 0 0 1 0\n";
        let (c, i) = cloud(&write(d.path(), "v.ply", ply));
        assert_eq!(i.format, CloudFormat::Ply);
        assert_eq!(c.normals.unwrap()[1], DVec3::Y);
        let mesh = crate::shapes::icosphere(1.0, 1);
        let p = d.path().join("m.ply");
        crate::io::write(&p, &mesh).unwrap();
        assert!(
            matches!(read_scan(&p).unwrap(), Scan::Mesh(m, _) if m.face_count() == mesh.face_count())
        );
        // And `read` still refuses the cloud with a message that says what it is.
        let e = crate::io::read(&d.path().join("v.ply"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("point cloud"), "{e}");
    }
}
