//! Mesh readers and writers: OBJ, PLY, OFF, STL (optionally gzip-compressed on input).
//!
//! [`read`] picks the format by extension, then by content (a file whose first bytes say
//! `ply` or `OFF` is read as such whatever its name). [`write`] picks it by extension.
//! Readers never panic on malformed input: they return [`Error::Parse`] naming the file and
//! the line or element, and they never allocate more than the file's size can justify.
//!
//! | format | read | write |
//! |---|---|---|
//! | PLY | ASCII, binary LE/BE; any numeric types; normals, colours, `label`; unknown properties skipped | ASCII, binary LE (default) or BE; normals, colours, labels, named `float` scalars |
//! | OBJ | `v` (+ `r g b`), `vn`, `f` (n-gons, negative indices); `vt g o s usemtl mtllib l p` ignored | `v` (+ colour), `vn`, `f` |
//! | OFF | `OFF COFF NOFF CNOFF STOFF`, comments | `OFF` / `COFF` |
//! | STL | ASCII and binary; identical corners merged | binary (`f32`) or ASCII |
//!
//! **Architecture invariant:** this is the only module of the crate that touches files.
//!
//! ```
//! use bodymark_mesh::{io, shapes};
//! let mesh = shapes::icosphere(1.0, 2);
//! let bytes = io::encode(&mesh, io::Format::Ply).unwrap();
//! let (back, info) = io::read_bytes(&bytes, io::Format::Ply, "sphere.ply".as_ref()).unwrap();
//! assert_eq!(back, mesh);
//! assert_eq!(info.triangles, mesh.face_count());
//! ```

mod builder;
mod obj;
mod off;
mod ply;
mod points;
mod stl;
mod text;

use crate::{Error, Mesh, Result};
pub use points::{CloudFormat, CloudInfo, PointCloud};
use serde::{Deserialize, Serialize};
use std::io::Read as _;
use std::path::{Path, PathBuf};

/// A mesh file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// Wavefront OBJ.
    Obj,
    /// Stanford PLY.
    Ply,
    /// Object File Format (Geomview OFF).
    Off,
    /// Stereolithography STL.
    Stl,
}

impl Format {
    /// The format named by a file's extension (`.ply`, `.obj`, `.off`, `.stl`, any case; a
    /// trailing `.gz` is looked through), or `None`.
    pub fn from_path(path: &Path) -> Option<Format> {
        let mut p = path.to_path_buf();
        if p.extension().is_some_and(|e| e.eq_ignore_ascii_case("gz")) {
            p = p.with_extension("");
        }
        let ext = p.extension()?.to_str()?.to_ascii_lowercase();
        Some(match ext.as_str() {
            "ply" => Format::Ply,
            "obj" => Format::Obj,
            "off" => Format::Off,
            "stl" => Format::Stl,
            _ => return None,
        })
    }

    /// The format the content shows, or `None` when it is not recognisable.
    ///
    /// PLY and OFF have magic words; binary STL is recognised by its exact size
    /// (84 + 50·n bytes), ASCII STL by `solid` … `facet`, OBJ by `v`/`f` lines.
    pub fn sniff(data: &[u8]) -> Option<Format> {
        let head = &data[..data.len().min(4096)];
        let first_line = head
            .split(|&b| b == b'\n')
            .next()
            .unwrap_or_default()
            .trim_ascii();
        if first_line == b"ply" {
            return Some(Format::Ply);
        }
        let first_tok = first_line
            .split(|b| b.is_ascii_whitespace())
            .next()
            .unwrap_or_default();
        if matches!(
            first_tok,
            b"OFF" | b"COFF" | b"NOFF" | b"CNOFF" | b"STOFF" | b"STCOFF" | b"STCNOFF" | b"CNOFF4"
        ) {
            return Some(Format::Off);
        }
        if stl::looks_binary(data) {
            return Some(Format::Stl);
        }
        let text = String::from_utf8_lossy(head);
        if text.trim_start().starts_with("solid") && text.contains("facet") {
            return Some(Format::Stl);
        }
        let obj_lines = text
            .lines()
            .filter(|l| {
                let l = l.trim_start();
                l.starts_with("v ") || l.starts_with("f ") || l.starts_with("vn ")
            })
            .count();
        (obj_lines >= 2).then_some(Format::Obj)
    }

    /// The usual file extension.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Obj => "obj",
            Format::Ply => "ply",
            Format::Off => "off",
            Format::Stl => "stl",
        }
    }
}

impl std::fmt::Display for Format {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Format::Obj => "OBJ",
            Format::Ply => "PLY",
            Format::Off => "OFF",
            Format::Stl => "STL",
        })
    }
}

/// How a file's numbers are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Encoding {
    /// Text.
    Ascii,
    /// Binary, little endian (the default for writing PLY).
    #[default]
    BinaryLittleEndian,
    /// Binary, big endian.
    BinaryBigEndian,
}

/// What a reader found besides the mesh: format, counts as read, and what was changed or
/// skipped on the way.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReadInfo {
    /// The format that was read.
    pub format: Format,
    /// Text or binary (and byte order).
    pub encoding: Encoding,
    /// Whether the file was gzip-compressed.
    pub gzip: bool,
    /// Vertices as stored in the file (for STL: triangle corners, before merging).
    pub vertices: usize,
    /// Faces (polygons, facets) as stored in the file.
    pub faces: usize,
    /// Triangles after fan triangulation (`== mesh.face_count()`).
    pub triangles: usize,
    /// Polygons with more than three corners that were fan-triangulated.
    pub polygons_triangulated: usize,
    /// Corners merged into shared vertices (STL only: bit-identical coordinates).
    pub duplicates_merged: usize,
    /// Things the file held that were not kept, one human-readable line each
    /// (`"3 'l' line(s)"`, `"vertex property 'confidence'"`, …).
    pub skipped: Vec<String>,
}

impl ReadInfo {
    pub(crate) fn new(format: Format, encoding: Encoding) -> Self {
        ReadInfo {
            format,
            encoding,
            gzip: false,
            vertices: 0,
            faces: 0,
            triangles: 0,
            polygons_triangulated: 0,
            duplicates_merged: 0,
            skipped: Vec::new(),
        }
    }
}

/// Read a mesh file (`.ply`, `.obj`, `.off`, `.stl`, optionally `.gz`-compressed), choosing
/// the format by extension and then by content.
///
/// # Errors
/// [`Error::Io`], [`Error::Parse`] (naming the file and the line or element),
/// [`Error::UnknownFormat`], or [`Error::Empty`] when the file holds no faces.
pub fn read(path: &Path) -> Result<Mesh> {
    read_with_info(path).map(|(m, _)| m)
}

/// [`read`], also returning what the reader found ([`ReadInfo`]).
///
/// # Errors
/// As [`read`].
pub fn read_with_info(path: &Path) -> Result<(Mesh, ReadInfo)> {
    let (data, gzip) = load(path)?;
    let format = choose_format(path, &data)?;
    let (mesh, mut info) = read_bytes(&data, format, path)?;
    info.gzip = gzip;
    Ok((mesh, info))
}

/// Named per-vertex scalar properties: `(name, #V values)` in file order.
pub type VertexScalars = Vec<(String, Vec<f64>)>;

/// Read a PLY file and also return its extra per-vertex scalar properties (anything besides
/// positions, normals, colours and `label`), as `(name, values)` pairs in header order.
///
/// # Errors
/// As [`read`]; [`Error::UnknownFormat`] when the file is not PLY.
pub fn read_ply_with_scalars(path: &Path) -> Result<(Mesh, VertexScalars)> {
    let (data, _) = load(path)?;
    if choose_format(path, &data)? != Format::Ply {
        return Err(Error::UnknownFormat {
            path: path.to_path_buf(),
            message: "per-vertex scalars can only be read from PLY files".into(),
        });
    }
    let (mesh, _, extras) = ply::read(&data, true).map_err(|e| e.with_path(path))?;
    require_faces(&mesh, path)?;
    Ok((mesh, extras))
}

fn load(path: &Path) -> Result<(Vec<u8>, bool)> {
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let data = std::fs::read(path).map_err(io)?;
    if data.starts_with(&[0x1f, 0x8b]) {
        let mut out = Vec::with_capacity(data.len() * 4);
        flate2::read::MultiGzDecoder::new(&data[..])
            .read_to_end(&mut out)
            .map_err(|e| Error::Parse {
                path: path.to_path_buf(),
                location: "gzip stream".into(),
                message: format!("cannot decompress: {e}"),
            })?;
        Ok((out, true))
    } else {
        Ok((data, false))
    }
}

/// Extension first; content when the extension is unknown or contradicted by a magic word.
fn choose_format(path: &Path, data: &[u8]) -> Result<Format> {
    if data.is_empty() {
        return Err(Error::Parse {
            path: path.to_path_buf(),
            location: "byte 0".into(),
            message: "the file is empty (0 bytes)".into(),
        });
    }
    let by_ext = Format::from_path(path);
    let by_content = Format::sniff(data);
    match (by_ext, by_content) {
        (Some(e), Some(c)) if e != c && matches!(c, Format::Ply | Format::Off) => {
            log::warn!(
                "{}: the extension says {e} but the content is {c}; reading it as {c}",
                path.display()
            );
            Ok(c)
        }
        (Some(e), _) => Ok(e),
        (None, Some(c)) => Ok(c),
        (None, None) => Err(Error::UnknownFormat {
            path: path.to_path_buf(),
            message: "neither the extension nor the content names a mesh format".into(),
        }),
    }
}

/// Read a mesh from bytes already in memory, in a known format. `origin` names the data in
/// error messages (it is not opened).
///
/// # Errors
/// [`Error::Parse`] naming `origin` and the line or element; [`Error::Empty`] when there
/// are no faces.
pub fn read_bytes(data: &[u8], format: Format, origin: &Path) -> Result<(Mesh, ReadInfo)> {
    if data.is_empty() {
        return Err(Error::Parse {
            path: origin.to_path_buf(),
            location: "byte 0".into(),
            message: "the file is empty (0 bytes)".into(),
        });
    }
    let r = match format {
        Format::Obj => obj::read(data),
        Format::Ply => ply::read(data, false).map(|(m, i, _)| (m, i)),
        Format::Off => off::read(data),
        Format::Stl => stl::read(data),
    };
    let (mesh, info) = r.map_err(|e| e.with_path(origin))?;
    require_faces(&mesh, origin)?;
    Ok((mesh, info))
}

/// What a scan file holds: a triangle mesh, or points only.
#[derive(Debug, Clone)]
pub enum Scan {
    /// A mesh with faces.
    Mesh(Mesh, ReadInfo),
    /// Points without faces.
    Cloud(PointCloud, CloudInfo),
}

/// Read a scan: a mesh file ([`read`]), a mesh file without faces (as a point cloud), or a
/// point-cloud file (`.xyz`/`.txt`/`.asc`, `.pts`, `.pcd`; optionally `.gz`).
///
/// # Errors
/// As [`read`]; [`Error::Empty`] when the file holds neither faces nor points.
pub fn read_scan(path: &Path) -> Result<Scan> {
    let (data, gzip) = load(path)?;
    let sniff_pcd = {
        let head = String::from_utf8_lossy(&data[..data.len().min(512)]);
        let first = head
            .lines()
            .map(str::trim)
            .find(|l| !l.is_empty())
            .unwrap_or("");
        first.starts_with("# .PCD") || first.starts_with("VERSION")
    };
    let cloud_format = CloudFormat::from_path(path)
        .or(sniff_pcd.then_some(CloudFormat::Pcd))
        .filter(|_| Format::sniff(&data).is_none_or(|f| !matches!(f, Format::Ply | Format::Off)));
    if let Some(cf) = cloud_format {
        if data.is_empty() {
            return Err(Error::Parse {
                path: path.to_path_buf(),
                location: "byte 0".into(),
                message: "the file is empty (0 bytes)".into(),
            });
        }
        let r = match cf {
            CloudFormat::Pcd => points::read_pcd(&data),
            other => points::read_text(&data, other),
        };
        let (cloud, mut info) = r.map_err(|e| match e {
            Error::Empty(m) => Error::Empty(format!("{}: {m}", path.display())),
            e => e.with_path(path),
        })?;
        if cloud.positions.is_empty() {
            return Err(Error::Empty(format!(
                "{}: the file holds no finite points",
                path.display()
            )));
        }
        info.gzip = gzip;
        return Ok(Scan::Cloud(cloud, info));
    }
    let format = choose_format(path, &data)?;
    let r = match format {
        Format::Obj => obj::read(&data),
        Format::Ply => ply::read(&data, false).map(|(m, i, _)| (m, i)),
        Format::Off => off::read(&data),
        Format::Stl => stl::read(&data),
    };
    let (mesh, mut info) = r.map_err(|e| e.with_path(path))?;
    info.gzip = gzip;
    if !mesh.faces.is_empty() {
        return Ok(Scan::Mesh(mesh, info));
    }
    if mesh.positions.is_empty() {
        return Err(Error::Empty(format!(
            "{} holds no faces and no points",
            path.display()
        )));
    }
    let cinfo = CloudInfo::from_mesh_info(&info);
    Ok(Scan::Cloud(
        PointCloud {
            positions: mesh.positions,
            normals: mesh.normals,
            colors: mesh.colors,
        },
        cinfo,
    ))
}

fn require_faces(mesh: &Mesh, origin: &Path) -> Result<()> {
    if mesh.faces.is_empty() {
        return Err(Error::Empty(format!(
            "{} has {} vertices and no faces (a point cloud); this operation needs a triangle mesh (bodymark's commands make a surface from a point cloud first; `bodymark convert CLOUD surface.ply` writes it)",
            origin.display(),
            mesh.vertex_count()
        )));
    }
    Ok(())
}

/// Options for [`write_ply`]: encoding, precision and extra per-vertex data.
///
/// The mesh's own normals, colours and labels are written when present; `colors` and
/// `labels` here replace them (for example to write part labels or a heat map without
/// cloning the mesh). Defaults: binary little endian, `double` positions, normals written,
/// no scalars.
#[derive(Debug, Clone)]
pub struct PlyExtras<'a> {
    /// Named per-vertex scalars, written as `float` properties (`#V` values each). Names use
    /// letters, digits and `_`.
    pub scalars: Vec<(&'a str, &'a [f64])>,
    /// Per-vertex labels written as `int label` (replaces `mesh.labels`).
    pub labels: Option<&'a [i32]>,
    /// Per-vertex colours written as `uchar red green blue` (replaces `mesh.colors`).
    pub colors: Option<&'a [[u8; 3]]>,
    /// Write `mesh.normals` (as `nx ny nz`) when the mesh has them. Default `true`.
    pub normals: bool,
    /// Binary little endian (default), binary big endian or ASCII.
    pub encoding: Encoding,
    /// `double` positions and normals (default `true`, exact round trip); `false` writes
    /// `float`, which halves the size.
    pub double_precision: bool,
    /// Extra `comment` lines for the header.
    pub comments: Vec<String>,
}

impl Default for PlyExtras<'_> {
    fn default() -> Self {
        PlyExtras {
            scalars: Vec::new(),
            labels: None,
            colors: None,
            normals: true,
            encoding: Encoding::BinaryLittleEndian,
            double_precision: true,
            comments: Vec::new(),
        }
    }
}

impl<'a> PlyExtras<'a> {
    /// Extras with one named per-vertex scalar.
    pub fn with_scalar(name: &'a str, values: &'a [f64]) -> Self {
        PlyExtras {
            scalars: vec![(name, values)],
            ..Default::default()
        }
    }
    /// Extras with per-vertex labels.
    pub fn with_labels(labels: &'a [i32]) -> Self {
        PlyExtras {
            labels: Some(labels),
            ..Default::default()
        }
    }
    /// Extras with per-vertex colours.
    pub fn with_colors(colors: &'a [[u8; 3]]) -> Self {
        PlyExtras {
            colors: Some(colors),
            ..Default::default()
        }
    }
}

/// Encode a mesh as PLY bytes (see [`PlyExtras`]).
///
/// # Errors
/// [`Error::AttributeLength`] when an extra has the wrong length, [`Error::Invalid`] for a
/// bad scalar name, or a validation error of the mesh.
pub fn encode_ply(mesh: &Mesh, extras: &PlyExtras) -> Result<Vec<u8>> {
    ply::encode(mesh, extras)
}

/// Encode a mesh in a format with default options (PLY: binary little endian, `double`;
/// STL: binary).
///
/// # Errors
/// A validation error of the mesh.
pub fn encode(mesh: &Mesh, format: Format) -> Result<Vec<u8>> {
    mesh.validate()?;
    Ok(match format {
        Format::Ply => ply::encode(mesh, &PlyExtras::default())?,
        Format::Obj => obj::encode(mesh),
        Format::Off => off::encode(mesh),
        Format::Stl => stl::encode_binary(mesh),
    })
}

/// Encode a mesh as ASCII STL (full `f64` precision).
///
/// # Errors
/// A validation error of the mesh.
pub fn encode_stl_ascii(mesh: &Mesh) -> Result<Vec<u8>> {
    mesh.validate()?;
    Ok(stl::encode_ascii(mesh))
}

/// Write a mesh; the format follows the extension (`.ply` binary little endian, `.obj`,
/// `.off`, `.stl` binary). The file is written to a temporary name beside `path` and renamed
/// into place, so a failed write never leaves a half-written mesh.
///
/// # Errors
/// [`Error::Io`] or [`Error::UnknownFormat`].
pub fn write(path: &Path, mesh: &Mesh) -> Result<()> {
    let format = Format::from_path(path).ok_or_else(|| Error::UnknownFormat {
        path: path.to_path_buf(),
        message: "cannot tell the output format from the extension; use .ply, .obj, .off or .stl"
            .into(),
    })?;
    write_file(path, &encode(mesh, format)?)
}

/// Write a PLY file with extras (see [`PlyExtras`]), whatever the extension.
///
/// # Errors
/// [`Error::Io`], or as [`encode_ply`].
pub fn write_ply(path: &Path, mesh: &Mesh, extras: &PlyExtras) -> Result<()> {
    write_file(path, &ply::encode(mesh, extras)?)
}

/// Write an OBJ file, whatever the extension (labels are not representable and are dropped).
///
/// # Errors
/// [`Error::Io`] or a validation error of the mesh.
pub fn write_obj(path: &Path, mesh: &Mesh) -> Result<()> {
    write_file(path, &encode(mesh, Format::Obj)?)
}

/// Write an OFF file, whatever the extension.
///
/// # Errors
/// [`Error::Io`] or a validation error of the mesh.
pub fn write_off(path: &Path, mesh: &Mesh) -> Result<()> {
    write_file(path, &encode(mesh, Format::Off)?)
}

/// Write an STL file (binary `f32`, or ASCII with full precision), whatever the extension.
///
/// # Errors
/// [`Error::Io`] or a validation error of the mesh.
pub fn write_stl(path: &Path, mesh: &Mesh, ascii: bool) -> Result<()> {
    let bytes = if ascii {
        encode_stl_ascii(mesh)?
    } else {
        encode(mesh, Format::Stl)?
    };
    write_file(path, &bytes)
}

/// Write bytes to `path` through a temporary file in the same directory and a rename.
fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(format!(".{}.partial", std::process::id()));
    let tmp: PathBuf = path.with_file_name(name);
    std::fs::write(&tmp, bytes).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io(e)
    })
}

#[cfg(test)]
mod tests;
