//! Readers for the raw asset formats: the hm08 OBJ, `.target.gz` blend shapes, the mirror
//! table, rig and weight JSON, and torch `.pth` archives (a small pickle interpreter, no torch).

use crate::{Error, Result};
use glam::DVec3;
use serde::de::{Deserialize, Deserializer, MapAccess, Visitor};
use std::collections::HashMap;
use std::io::Read;
use std::path::{Path, PathBuf};

/// MakeHuman raw coordinates (Y-up, decimetres, facing +Z) → world (Z-up, metres, facing −Y,
/// subject's left = +X): `p_world = 0.1·(x, −z, y)` (SPEC §2.1).
#[inline]
pub fn mh_to_world(x: f64, y: f64, z: f64) -> DVec3 {
    DVec3::new(0.1 * x, -0.1 * z, 0.1 * y)
}

/// One polygon of an OBJ file: vertex indices and (when given) texture-coordinate indices,
/// both 0-based.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ObjFace {
    /// Vertex indices (3 or 4).
    pub v: Vec<u32>,
    /// Texture-coordinate indices (same length as `v`, or empty).
    pub vt: Vec<u32>,
}

/// The content of an OBJ file: raw positions, texture coordinates and faces by group.
#[derive(Debug, Clone, Default)]
pub struct ObjData {
    /// Raw `v` positions, in the file's own axes and units.
    pub positions: Vec<DVec3>,
    /// `vt` coordinates.
    pub uvs: Vec<[f64; 2]>,
    /// Faces by group name in order of first appearance; repeated groups are concatenated and
    /// faces before the first `g` go to `noname`.
    pub groups: Vec<(String, Vec<ObjFace>)>,
}

impl ObjData {
    /// The faces of group `name`, if it exists.
    pub fn group(&self, name: &str) -> Option<&[ObjFace]> {
        self.groups
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, f)| f.as_slice())
    }

    /// The distinct vertices used by group `name`, sorted.
    pub fn group_vertices(&self, name: &str) -> Option<Vec<u32>> {
        let mut v: Vec<u32> = self
            .group(name)?
            .iter()
            .flat_map(|f| f.v.iter().copied())
            .collect();
        v.sort_unstable();
        v.dedup();
        Some(v)
    }
}

/// Read an OBJ file with `v`, `vt`, `g` and `f a/t/n` records (polygons of any size; other
/// records are ignored).
///
/// # Errors
/// [`Error::Io`], or [`Error::Asset`] naming the line of a malformed record or an index out of
/// range.
pub fn read_obj(path: &Path) -> Result<ObjData> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let mut out = ObjData::default();
    let mut current = usize::MAX;
    let bad = |line: usize, msg: &str| Error::asset(path, format!("line {}", line + 1), msg);
    for (ln, line) in text.lines().enumerate() {
        let mut it = line.split_ascii_whitespace();
        let Some(tag) = it.next() else { continue };
        match tag {
            "v" => {
                let mut c = [0.0; 3];
                for x in &mut c {
                    *x = it
                        .next()
                        .and_then(|s| s.parse().ok())
                        .ok_or_else(|| bad(ln, "a `v` record needs three numbers"))?;
                }
                out.positions.push(DVec3::from_array(c));
            }
            "vt" => {
                let mut c = [0.0; 2];
                for x in &mut c {
                    *x = it
                        .next()
                        .and_then(|s| s.parse().ok())
                        .ok_or_else(|| bad(ln, "a `vt` record needs two numbers"))?;
                }
                out.uvs.push(c);
            }
            "g" | "o" => {
                let name = it.next().unwrap_or("noname").to_string();
                current = match out.groups.iter().position(|(n, _)| *n == name) {
                    Some(i) => i,
                    None => {
                        out.groups.push((name, Vec::new()));
                        out.groups.len() - 1
                    }
                };
            }
            "f" => {
                let mut face = ObjFace {
                    v: Vec::with_capacity(4),
                    vt: Vec::with_capacity(4),
                };
                for corner in it {
                    let mut parts = corner.split('/');
                    let v: i64 = parts
                        .next()
                        .and_then(|s| s.parse().ok())
                        .ok_or_else(|| bad(ln, "malformed face corner"))?;
                    if v < 1 {
                        return Err(bad(ln, "face indices must be positive (1-based)"));
                    }
                    face.v.push((v - 1) as u32);
                    if let Some(t) = parts.next().filter(|s| !s.is_empty()) {
                        let t: i64 = t.parse().map_err(|_| bad(ln, "malformed uv index"))?;
                        if t < 1 {
                            return Err(bad(ln, "uv indices must be positive (1-based)"));
                        }
                        face.vt.push((t - 1) as u32);
                    }
                }
                if face.v.len() < 3 {
                    return Err(bad(ln, "a face needs at least three corners"));
                }
                if current == usize::MAX {
                    out.groups.push(("noname".to_string(), Vec::new()));
                    current = out.groups.len() - 1;
                }
                out.groups[current].1.push(face);
            }
            _ => {}
        }
    }
    let (nv, nt) = (out.positions.len(), out.uvs.len());
    for (g, faces) in &out.groups {
        for (i, f) in faces.iter().enumerate() {
            if f.v.iter().any(|&v| v as usize >= nv) || f.vt.iter().any(|&t| t as usize >= nt) {
                return Err(Error::asset(
                    path,
                    format!("group {g}, face {i}"),
                    format!("index out of range ({nv} vertices, {nt} uvs)"),
                ));
            }
        }
    }
    Ok(out)
}

/// A sparse blend shape: `(hm08 vertex, world offset in metres)` pairs.
pub type SparseShape = Vec<(u32, [f32; 3])>;

/// Read a MakeHuman `.target` / `.target.gz` file: lines `index dx dy dz` in raw units and axes
/// (`#` comments and blank lines allowed), returned in world axes and metres. An empty file is
/// a zero shape.
///
/// # Errors
/// [`Error::Io`], or [`Error::Asset`] naming the line, for malformed lines or indices
/// `>= vertex_count`.
pub fn read_target(path: &Path, vertex_count: usize) -> Result<SparseShape> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut text = String::new();
    if path.extension().is_some_and(|e| e == "gz") {
        flate2::read::GzDecoder::new(file)
            .read_to_string(&mut text)
            .map_err(|e| Error::io(path, e))?;
    } else {
        std::io::BufReader::new(file)
            .read_to_string(&mut text)
            .map_err(|e| Error::io(path, e))?;
    }
    let mut out = Vec::with_capacity(text.len() / 24);
    for (ln, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let mut it = line.split_ascii_whitespace();
        let bad = || {
            Error::asset(
                path,
                format!("line {}", ln + 1),
                "expected `index dx dy dz`",
            )
        };
        let i: usize = it.next().and_then(|s| s.parse().ok()).ok_or_else(bad)?;
        let mut d = [0.0f64; 3];
        for x in &mut d {
            *x = it.next().and_then(|s| s.parse().ok()).ok_or_else(bad)?;
        }
        if i >= vertex_count {
            return Err(Error::asset(
                path,
                format!("line {}", ln + 1),
                format!("vertex {i} is out of range (the base mesh has {vertex_count})"),
            ));
        }
        let w = mh_to_world(d[0], d[1], d[2]);
        out.push((i as u32, [w.x as f32, w.y as f32, w.z as f32]));
    }
    Ok(out)
}

/// Which side of the body an hm08 vertex is on (from `hm08.mirror`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MirrorSide {
    /// Subject's left (+X).
    Left,
    /// Subject's right (−X).
    Right,
    /// On the mid-sagittal plane.
    Mid,
}

/// Read `hm08.mirror`: one line `i j side` per vertex, `j` the mirror vertex of `i`.
///
/// # Errors
/// [`Error::Io`], or [`Error::Asset`] for malformed lines, a count other than
/// `vertex_count`, or a table that is not an involution.
pub fn read_mirror(path: &Path, vertex_count: usize) -> Result<(Vec<u32>, Vec<MirrorSide>)> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let mut map = vec![u32::MAX; vertex_count];
    let mut side = vec![MirrorSide::Mid; vertex_count];
    for (ln, line) in text.lines().enumerate() {
        let mut it = line.split_ascii_whitespace();
        let Some(a) = it.next() else { continue };
        let bad = || Error::asset(path, format!("line {}", ln + 1), "expected `i j side`");
        let i: usize = a.parse().map_err(|_| bad())?;
        let j: usize = it.next().and_then(|s| s.parse().ok()).ok_or_else(bad)?;
        let s = match it.next() {
            Some("l") => MirrorSide::Left,
            Some("r") => MirrorSide::Right,
            Some("m") => MirrorSide::Mid,
            _ => return Err(bad()),
        };
        if i >= vertex_count || j >= vertex_count {
            return Err(Error::asset(
                path,
                format!("line {}", ln + 1),
                format!("vertex out of range ({vertex_count} vertices)"),
            ));
        }
        map[i] = j as u32;
        side[i] = s;
    }
    for (i, &j) in map.iter().enumerate() {
        if j == u32::MAX || map[j as usize] as usize != i {
            return Err(Error::asset(
                path,
                format!("vertex {i}"),
                "missing or not an involution (mirror of the mirror must be the vertex)",
            ));
        }
    }
    Ok((map, side))
}

/// A JSON object read with its keys in file order.
#[derive(Debug, Clone)]
pub struct Ordered<T>(pub Vec<(String, T)>);

impl<'de, T: Deserialize<'de>> Deserialize<'de> for Ordered<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V<T>(std::marker::PhantomData<T>);
        impl<'de, T: Deserialize<'de>> Visitor<'de> for V<T> {
            type Value = Ordered<T>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a JSON object")
            }
            fn visit_map<A: MapAccess<'de>>(
                self,
                mut map: A,
            ) -> std::result::Result<Self::Value, A::Error> {
                let mut v = Vec::new();
                while let Some((k, x)) = map.next_entry()? {
                    v.push((k, x));
                }
                Ok(Ordered(v))
            }
        }
        d.deserialize_map(V(std::marker::PhantomData))
    }
}

/// Read a JSON file into `T`, naming the file in errors.
///
/// # Errors
/// [`Error::Io`] or [`Error::Json`].
pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    serde_json::from_slice(&bytes).map_err(|source| Error::Json {
        path: path.to_path_buf(),
        source,
    })
}

// ------------------------------------------------------------------------------------------
// torch .pth (zip + pickle protocol 2) without torch

/// A value decoded from a torch pickle.
#[derive(Debug, Clone, PartialEq)]
pub enum PyValue {
    /// `None`.
    None,
    /// `bool`.
    Bool(bool),
    /// `int`.
    Int(i64),
    /// `float`.
    Float(f64),
    /// `str`.
    Str(String),
    /// `list` or `tuple`.
    List(Vec<PyValue>),
    /// `dict` / `OrderedDict`, in insertion order.
    Dict(Vec<(PyValue, PyValue)>),
    /// A tensor, flattened in row-major order, converted to `f64`.
    Tensor {
        /// Shape.
        shape: Vec<usize>,
        /// Values.
        data: Vec<f64>,
    },
    /// A class reference (`module name`), only as an intermediate.
    Global(String),
    /// A storage reference `(dtype, key)`, only as an intermediate.
    Storage(String, String),
}

impl PyValue {
    /// Look a key up in a dict.
    pub fn get(&self, key: &str) -> Option<&PyValue> {
        match self {
            PyValue::Dict(kv) => kv
                .iter()
                .find(|(k, _)| matches!(k, PyValue::Str(s) if s == key))
                .map(|(_, v)| v),
            _ => None,
        }
    }
    /// The numbers of a tensor or a list of numbers.
    pub fn numbers(&self) -> Option<Vec<f64>> {
        match self {
            PyValue::Tensor { data, .. } => Some(data.clone()),
            PyValue::List(v) => v
                .iter()
                .map(|x| match x {
                    PyValue::Int(i) => Some(*i as f64),
                    PyValue::Float(f) => Some(*f),
                    _ => None,
                })
                .collect(),
            _ => None,
        }
    }
}

/// Read a `torch.save` zip archive: `{prefix}/data.pkl` plus raw little-endian storages
/// `{prefix}/data/<key>`. Supports the subset of pickle protocol 2 that plain dicts, lists,
/// numbers, strings and dense tensors need.
///
/// # Errors
/// [`Error::Io`], or [`Error::Asset`] for an archive or pickle this reader does not handle.
pub fn read_pth(path: &Path) -> Result<PyValue> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let err = |m: String| Error::asset(path, "torch archive", m);
    let mut zip = zip::ZipArchive::new(file).map_err(|e| err(e.to_string()))?;
    let pkl = (0..zip.len())
        .filter_map(|i| {
            zip.by_index(i)
                .ok()
                .and_then(|f| f.name().ok().map(|n| n.to_string()))
        })
        .find(|n| n.ends_with("data.pkl"))
        .ok_or_else(|| err("no data.pkl inside".into()))?;
    let prefix = pkl[..pkl.len() - "data.pkl".len()].to_string();
    let mut bytes = Vec::new();
    zip.by_name(&pkl)
        .map_err(|e| err(e.to_string()))?
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io(path, e))?;
    let mut storages: HashMap<String, Vec<u8>> = HashMap::new();
    let mut load = |key: &str| -> Result<Vec<u8>> {
        if let Some(b) = storages.get(key) {
            return Ok(b.clone());
        }
        let mut b = Vec::new();
        zip.by_name(&format!("{prefix}data/{key}"))
            .map_err(|e| err(format!("storage {key}: {e}")))?
            .read_to_end(&mut b)
            .map_err(|e| Error::io(path, e))?;
        storages.insert(key.to_string(), b.clone());
        Ok(b)
    };
    unpickle(&bytes, &mut load).map_err(err)
}

fn unpickle(
    b: &[u8],
    load: &mut dyn FnMut(&str) -> Result<Vec<u8>>,
) -> std::result::Result<PyValue, String> {
    let mut stack: Vec<PyValue> = Vec::new();
    let mut marks: Vec<usize> = Vec::new();
    let mut memo: HashMap<u32, PyValue> = HashMap::new();
    let mut i = 0usize;
    let take = |i: &mut usize, n: usize| -> std::result::Result<&[u8], String> {
        let s = b.get(*i..*i + n).ok_or("truncated pickle")?;
        *i += n;
        Ok(s)
    };
    let pop_mark = |stack: &mut Vec<PyValue>,
                    marks: &mut Vec<usize>|
     -> std::result::Result<Vec<PyValue>, String> {
        let m = marks.pop().ok_or("MARK missing")?;
        Ok(stack.split_off(m))
    };
    loop {
        let op = *b.get(i).ok_or("pickle ends without STOP")?;
        i += 1;
        match op {
            0x80 => {
                take(&mut i, 1)?;
            } // PROTO
            b'.' => return stack.pop().ok_or_else(|| "empty stack at STOP".into()),
            b'}' => stack.push(PyValue::Dict(Vec::new())),
            b']' => stack.push(PyValue::List(Vec::new())),
            b')' => stack.push(PyValue::List(Vec::new())),
            b'N' => stack.push(PyValue::None),
            0x88 => stack.push(PyValue::Bool(true)),
            0x89 => stack.push(PyValue::Bool(false)),
            b'(' => marks.push(stack.len()),
            b'q' => {
                let k = take(&mut i, 1)?[0] as u32;
                memo.insert(k, stack.last().cloned().ok_or("BINPUT on empty stack")?);
            }
            b'r' => {
                let k = u32::from_le_bytes(take(&mut i, 4)?.try_into().unwrap());
                memo.insert(
                    k,
                    stack.last().cloned().ok_or("LONG_BINPUT on empty stack")?,
                );
            }
            b'h' => {
                let k = take(&mut i, 1)?[0] as u32;
                stack.push(memo.get(&k).cloned().ok_or("BINGET of unknown memo")?);
            }
            b'j' => {
                let k = u32::from_le_bytes(take(&mut i, 4)?.try_into().unwrap());
                stack.push(memo.get(&k).cloned().ok_or("LONG_BINGET of unknown memo")?);
            }
            b'K' => stack.push(PyValue::Int(take(&mut i, 1)?[0] as i64)),
            b'M' => stack.push(PyValue::Int(
                u16::from_le_bytes(take(&mut i, 2)?.try_into().unwrap()) as i64,
            )),
            b'J' => stack.push(PyValue::Int(
                i32::from_le_bytes(take(&mut i, 4)?.try_into().unwrap()) as i64,
            )),
            0x8a => {
                // LONG1
                let n = take(&mut i, 1)?[0] as usize;
                let s = take(&mut i, n)?;
                let mut v: i64 = 0;
                for (k, &byte) in s.iter().enumerate().take(8) {
                    v |= (byte as i64) << (8 * k);
                }
                if n > 0 && n < 8 && s[n - 1] & 0x80 != 0 {
                    v -= 1i64 << (8 * n);
                }
                stack.push(PyValue::Int(v));
            }
            b'G' => stack.push(PyValue::Float(f64::from_be_bytes(
                take(&mut i, 8)?.try_into().unwrap(),
            ))),
            b'X' => {
                let n = u32::from_le_bytes(take(&mut i, 4)?.try_into().unwrap()) as usize;
                let s = take(&mut i, n)?;
                stack.push(PyValue::Str(String::from_utf8_lossy(s).into_owned()));
            }
            0x8c => {
                let n = take(&mut i, 1)?[0] as usize;
                let s = take(&mut i, n)?;
                stack.push(PyValue::Str(String::from_utf8_lossy(s).into_owned()));
            }
            b'c' => {
                let rest = &b[i..];
                let nl1 = rest.iter().position(|&c| c == b'\n').ok_or("bad GLOBAL")?;
                let nl2 = rest[nl1 + 1..]
                    .iter()
                    .position(|&c| c == b'\n')
                    .ok_or("bad GLOBAL")?;
                let module = String::from_utf8_lossy(&rest[..nl1]).into_owned();
                let name = String::from_utf8_lossy(&rest[nl1 + 1..nl1 + 1 + nl2]).into_owned();
                i += nl1 + nl2 + 2;
                stack.push(PyValue::Global(format!("{module} {name}")));
            }
            b't' => {
                let items = pop_mark(&mut stack, &mut marks)?;
                stack.push(PyValue::List(items));
            }
            0x85..=0x87 => {
                let n = (op - 0x84) as usize;
                if stack.len() < n {
                    return Err("TUPLEn on short stack".into());
                }
                let items = stack.split_off(stack.len() - n);
                stack.push(PyValue::List(items));
            }
            b'Q' => {
                // BINPERSID: ('storage', dtype, key, location, numel)
                let pid = stack.pop().ok_or("BINPERSID on empty stack")?;
                match pid {
                    PyValue::List(v) if v.len() >= 3 => {
                        let dtype = match &v[1] {
                            PyValue::Global(g) => g.clone(),
                            _ => return Err("storage without dtype".into()),
                        };
                        let key = match &v[2] {
                            PyValue::Str(s) => s.clone(),
                            _ => return Err("storage without key".into()),
                        };
                        stack.push(PyValue::Storage(dtype, key));
                    }
                    _ => return Err("unsupported persistent id".into()),
                }
            }
            b'R' => {
                let args = stack.pop().ok_or("REDUCE on empty stack")?;
                let func = stack.pop().ok_or("REDUCE on empty stack")?;
                let PyValue::Global(f) = func else {
                    return Err("REDUCE of a non-callable".into());
                };
                let PyValue::List(args) = args else {
                    return Err("REDUCE without an argument tuple".into());
                };
                match f.as_str() {
                    "collections OrderedDict" => stack.push(PyValue::Dict(Vec::new())),
                    "torch._utils _rebuild_tensor_v2" | "torch._utils _rebuild_parameter"
                        if f.ends_with("_rebuild_parameter") =>
                    {
                        stack.push(args.into_iter().next().ok_or("empty parameter")?)
                    }
                    "torch._utils _rebuild_tensor_v2" => {
                        stack.push(rebuild_tensor(&args, load)?);
                    }
                    other => return Err(format!("unsupported callable {other}")),
                }
            }
            b's' => {
                let v = stack.pop().ok_or("SETITEM on short stack")?;
                let k = stack.pop().ok_or("SETITEM on short stack")?;
                match stack.last_mut() {
                    Some(PyValue::Dict(d)) => d.push((k, v)),
                    _ => return Err("SETITEM on a non-dict".into()),
                }
            }
            b'u' => {
                let items = pop_mark(&mut stack, &mut marks)?;
                let Some(PyValue::Dict(d)) = stack.last_mut() else {
                    return Err("SETITEMS on a non-dict".into());
                };
                let mut it = items.into_iter();
                while let (Some(k), Some(v)) = (it.next(), it.next()) {
                    d.push((k, v));
                }
            }
            b'a' => {
                let v = stack.pop().ok_or("APPEND on empty stack")?;
                match stack.last_mut() {
                    Some(PyValue::List(l)) => l.push(v),
                    _ => return Err("APPEND on a non-list".into()),
                }
            }
            b'e' => {
                let items = pop_mark(&mut stack, &mut marks)?;
                match stack.last_mut() {
                    Some(PyValue::List(l)) => l.extend(items),
                    _ => return Err("APPENDS on a non-list".into()),
                }
            }
            other => {
                return Err(format!(
                    "unsupported pickle opcode 0x{other:02x} at byte {}",
                    i - 1
                ))
            }
        }
    }
}

fn rebuild_tensor(
    args: &[PyValue],
    load: &mut dyn FnMut(&str) -> Result<Vec<u8>>,
) -> std::result::Result<PyValue, String> {
    let (
        Some(PyValue::Storage(dtype, key)),
        Some(PyValue::Int(offset)),
        Some(PyValue::List(size)),
        Some(PyValue::List(stride)),
    ) = (args.first(), args.get(1), args.get(2), args.get(3))
    else {
        return Err("malformed tensor".into());
    };
    let ints = |v: &[PyValue]| -> std::result::Result<Vec<usize>, String> {
        v.iter()
            .map(|x| match x {
                PyValue::Int(i) if *i >= 0 => Ok(*i as usize),
                _ => Err("bad tensor shape".to_string()),
            })
            .collect()
    };
    let shape = ints(size)?;
    let stride = ints(stride)?;
    let raw = load(key).map_err(|e| e.to_string())?;
    let (width, conv): (usize, fn(&[u8]) -> f64) = match dtype.as_str() {
        "torch DoubleStorage" => (8, |s| f64::from_le_bytes(s.try_into().unwrap())),
        "torch FloatStorage" => (4, |s| f32::from_le_bytes(s.try_into().unwrap()) as f64),
        "torch LongStorage" => (8, |s| i64::from_le_bytes(s.try_into().unwrap()) as f64),
        "torch IntStorage" => (4, |s| i32::from_le_bytes(s.try_into().unwrap()) as f64),
        "torch BoolStorage" | "torch ByteStorage" => (1, |s| s[0] as f64),
        other => return Err(format!("unsupported storage type {other}")),
    };
    let count: usize = shape.iter().product();
    let mut data = Vec::with_capacity(count);
    let mut idx = vec![0usize; shape.len()];
    for _ in 0..count {
        let off = *offset as usize + idx.iter().zip(&stride).map(|(a, b)| a * b).sum::<usize>();
        let s = raw
            .get(off * width..(off + 1) * width)
            .ok_or("tensor outside its storage")?;
        data.push(conv(s));
        for d in (0..idx.len()).rev() {
            idx[d] += 1;
            if idx[d] < shape[d] {
                break;
            }
            idx[d] = 0;
        }
    }
    Ok(PyValue::Tensor { shape, data })
}

/// A path inside the asset folder, for messages.
pub fn rel(root: &Path, p: &Path) -> PathBuf {
    p.strip_prefix(root)
        .map(Path::to_path_buf)
        .unwrap_or_else(|_| p.to_path_buf())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn obj_groups_and_errors() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.obj");
        std::fs::write(
            &p,
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nf 1/1 2/1 3/1\ng a\nf 1 2 4 3\ng b\nf 1 2 3\ng a\nf 2 4 3\n",
        )
        .unwrap();
        let o = read_obj(&p).unwrap();
        assert_eq!(o.groups.len(), 3);
        assert_eq!(o.group("noname").unwrap().len(), 1);
        assert_eq!(o.group("a").unwrap().len(), 2);
        assert_eq!(o.group("a").unwrap()[0].v, vec![0, 1, 3, 2]);
        assert_eq!(o.group_vertices("a").unwrap(), vec![0, 1, 2, 3]);
        std::fs::write(&p, "v 0 0 0\nf 1 2 3\n").unwrap();
        let e = read_obj(&p).unwrap_err().to_string();
        assert!(e.contains("out of range"), "{e}");
        std::fs::write(&p, "v 0 0\n").unwrap();
        let e = read_obj(&p).unwrap_err().to_string();
        assert!(e.contains("line 1"), "{e}");
    }

    #[test]
    fn target_world_axes() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.target");
        std::fs::write(&p, "# c\n\n2 1 2 3\n0 .5 -.002 0\n").unwrap();
        let t = read_target(&p, 3).unwrap();
        assert_eq!(t.len(), 2);
        assert_eq!(t[0].0, 2);
        let w = t[0].1;
        assert!(
            (w[0] - 0.1).abs() < 1e-7 && (w[1] + 0.3).abs() < 1e-7 && (w[2] - 0.2).abs() < 1e-7
        );
        let e = read_target(&p, 2).unwrap_err().to_string();
        assert!(e.contains("line 3") && e.contains("vertex 2"), "{e}");
    }

    #[test]
    fn mirror_must_be_an_involution() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("m");
        std::fs::write(&p, "0 1 l\n1 0 r\n2 2 m\n").unwrap();
        let (m, s) = read_mirror(&p, 3).unwrap();
        assert_eq!(m, vec![1, 0, 2]);
        assert_eq!(s[2], MirrorSide::Mid);
        std::fs::write(&p, "0 1 l\n1 2 r\n2 2 m\n").unwrap();
        assert!(read_mirror(&p, 3).is_err());
    }

    #[test]
    fn pickle_subset() {
        // {'a': [1, 300, 2.5], 'b': 'x'} pickled with protocol 2 by CPython.
        let mut b = vec![
            0x80, 2, b'}', b'q', 0, b'(', b'X', 1, 0, 0, 0, b'a', b']', b'q', 1, b'(',
        ];
        b.extend([b'K', 1, b'M', 44, 1, b'G']);
        b.extend(2.5f64.to_be_bytes());
        b.extend([
            b'e', b'X', 1, 0, 0, 0, b'b', b'X', 1, 0, 0, 0, b'x', b'u', b'.',
        ]);
        let v = unpickle(&b, &mut |_| Ok(vec![])).unwrap();
        assert_eq!(
            v.get("a").unwrap().numbers().unwrap(),
            vec![1.0, 300.0, 2.5]
        );
        assert_eq!(v.get("b"), Some(&PyValue::Str("x".into())));
        assert!(unpickle(&[0x80, 2, 0xff], &mut |_| Ok(vec![])).is_err());
    }
}
