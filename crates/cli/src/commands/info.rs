//! `bodymark info`: what a mesh holds, its defects, and guesses of its units and orientation.

use super::Global;
use bodymark_mesh::io::{self, ReadInfo};
use bodymark_mesh::orient::{self, AxisGuess};
use bodymark_mesh::repair::{find_defects, repair, Defects, OutlierReport, RepairOptions};
use bodymark_mesh::topology::{Topology, TopologySummary};
use bodymark_mesh::{DVec3, Mesh, Units};
use serde::Serialize;
use std::path::PathBuf;

/// Arguments of `bodymark info`.
///
/// Reads MESH and prints its size, attributes, connected components, boundary loops (holes),
/// non-manifold edges and vertices, orientation problems, degenerate and duplicate faces,
/// outliers (isolated vertices, spikes, debris pieces), area, volume (when closed), bounding
/// box, and guesses of its units, up axis and front (made on the mesh without its outliers,
/// from robust extents). Nothing is changed; `bodymark convert --repair` fixes what can be
/// fixed.
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:\n  \
    bodymark info scan.ply\n  \
    bodymark info scan.obj --json > scan.info.json\n  \
    bodymark info scan.stl --units mm --up z")]
pub struct Args {
    /// The mesh (.ply, .obj, .off, .stl, optionally .gz-compressed).
    pub mesh: PathBuf,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// The mesh's length unit (m, cm, mm, in) [default: guessed from the body's height].
    #[arg(long, value_name = "UNIT")]
    pub units: Option<Units>,
    /// The subject's up (head) axis: x, y, z, -x, -y, -z or three numbers such as 0,0.1,1
    /// [default: guessed].
    #[arg(long, value_name = "AXIS", value_parser = parse_axis, allow_hyphen_values = true)]
    pub up: Option<DVec3>,
    /// The direction the subject faces, as for --up (made perpendicular to up)
    /// [default: guessed].
    #[arg(long, value_name = "AXIS", value_parser = parse_axis, allow_hyphen_values = true)]
    pub front: Option<DVec3>,
}

/// Parse `x`, `-y`, `+z` or `a,b,c` into a unit vector.
pub fn parse_axis(s: &str) -> Result<DVec3, String> {
    let t = s.trim().to_ascii_lowercase();
    let v = match t.as_str() {
        "x" | "+x" => DVec3::X,
        "y" | "+y" => DVec3::Y,
        "z" | "+z" => DVec3::Z,
        "-x" => DVec3::NEG_X,
        "-y" => DVec3::NEG_Y,
        "-z" => DVec3::NEG_Z,
        other => {
            let parts: Vec<f64> = other
                .split(',')
                .map(|p| p.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|_| {
                    format!("'{s}' is not an axis; use x, y, z, -x, -y, -z or three numbers a,b,c")
                })?;
            let v = match parts[..] {
                [a, b, c] => DVec3::new(a, b, c),
                _ => return Err(format!("'{s}' is not an axis; give three numbers a,b,c")),
            };
            if !v.is_finite() || v.length() < 1e-12 {
                return Err(format!("'{s}': the axis must be finite and non-zero"));
            }
            v
        }
    };
    Ok(v.normalize())
}

/// Where a value came from.
#[derive(Debug, Clone, Copy, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Source {
    /// The user said so.
    Given,
    /// Guessed from the mesh.
    Guess,
}

/// A direction with its provenance.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Direction {
    /// Unit vector.
    pub axis: [f64; 3],
    /// Given or guessed.
    pub source: Source,
    /// Confidence of a guess (1 when given).
    pub confidence: f64,
    /// Why.
    pub reason: String,
}

/// The units with their provenance.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct UnitsReport {
    /// `m`, `cm`, `mm`, `in` or `unknown`.
    #[serde(rename = "value")]
    pub units: Units,
    /// Given or guessed.
    pub source: Source,
    /// Confidence of a guess (1 when given).
    pub confidence: f64,
    /// Why.
    pub reason: String,
}

/// Bounding box in mesh units.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct BoxReport {
    /// Smallest corner.
    pub min: [f64; 3],
    /// Largest corner.
    pub max: [f64; 3],
    /// `max − min`.
    pub size: [f64; 3],
}

/// Everything `bodymark info` reports (`--json` prints this).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Report {
    /// The file.
    pub file: PathBuf,
    /// File size in bytes.
    pub bytes: u64,
    /// What the reader found (a mesh file).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub read: Option<ReadInfo>,
    /// For a point cloud: what the file held and how the surface that the rest of this
    /// report describes was made from it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub point_cloud: Option<serde_json::Value>,
    /// Vertices.
    pub vertices: usize,
    /// Triangles.
    pub faces: usize,
    /// Per-vertex normals present.
    pub has_normals: bool,
    /// Per-vertex colours present.
    pub has_colors: bool,
    /// Per-vertex labels present.
    pub has_labels: bool,
    /// Connectivity counts.
    pub topology: TopologySummary,
    /// Defects.
    pub defects: Defects,
    /// Outliers that `convert --repair` (and every detection) fixes first: isolated vertices,
    /// spikes, debris components; `null` when the mesh cannot be repaired at all.
    pub outliers: Option<OutlierReport>,
    /// Surface area (mesh units²).
    pub area: f64,
    /// Enclosed volume (mesh units³) when the mesh is closed and consistently oriented.
    pub volume: Option<f64>,
    /// Bounding box.
    pub bounding_box: Option<BoxReport>,
    /// Mean edge length (mesh units).
    pub mean_edge_length: f64,
    /// Height along the up axis (mesh units).
    pub height: f64,
    /// Height in metres, when the units are known.
    pub height_m: Option<f64>,
    /// Units.
    pub units: UnitsReport,
    /// Up (head) direction.
    pub up: Direction,
    /// Front direction.
    pub front: Direction,
}

fn given(axis: DVec3, what: &str) -> Direction {
    Direction {
        axis: axis.to_array(),
        source: Source::Given,
        confidence: 1.0,
        reason: format!("given with {what}"),
    }
}

fn guessed(g: AxisGuess) -> Direction {
    Direction {
        axis: g.axis.to_array(),
        source: Source::Guess,
        confidence: g.confidence,
        reason: g.reason,
    }
}

/// Build the report for a mesh already read.
pub fn report(
    file: PathBuf,
    bytes: u64,
    mesh: &Mesh,
    read: Option<ReadInfo>,
    units: Option<Units>,
    up: Option<DVec3>,
    front: Option<DVec3>,
) -> Report {
    let t = Topology::new(mesh);
    let topology = t.summary();
    let volume =
        (topology.closed && topology.inconsistent_edges == 0).then(|| mesh.signed_volume());
    // The guesses look at the mesh as the pipeline will: without spikes and debris.
    let bare = Mesh {
        positions: mesh.positions.clone(),
        faces: mesh.faces.clone(),
        ..Default::default()
    };
    let repaired = repair(bare, &RepairOptions::default()).ok();
    let outliers = repaired.as_ref().map(|r| r.1.outliers.clone());
    let clean = repaired.as_ref().map_or(mesh, |r| &r.0);
    let up = match up {
        Some(a) => given(a, "--up"),
        None => guessed(orient::guess_up(clean)),
    };
    let up_axis = DVec3::from_array(up.axis);
    let front = match front {
        Some(a) => {
            let f = (a - up_axis * a.dot(up_axis)).normalize_or_zero();
            let mut d = given(if f == DVec3::ZERO { a } else { f }, "--front");
            if f == DVec3::ZERO {
                d.reason = "given with --front, but parallel to up".into();
            }
            d
        }
        None => guessed(orient::guess_front(clean, up_axis)),
    };
    let ug = orient::guess_units(clean, up_axis);
    let units = match units {
        Some(u) => UnitsReport {
            units: u,
            source: Source::Given,
            confidence: 1.0,
            reason: "given with --units".into(),
        },
        None => UnitsReport {
            units: ug.units,
            source: Source::Guess,
            confidence: ug.confidence,
            reason: ug.reason,
        },
    };
    Report {
        file,
        bytes,
        vertices: mesh.vertex_count(),
        faces: mesh.face_count(),
        has_normals: mesh.normals.is_some(),
        has_colors: mesh.colors.is_some(),
        has_labels: mesh.labels.is_some(),
        defects: find_defects(mesh, &t),
        outliers,
        topology,
        area: mesh.area(),
        volume,
        bounding_box: mesh.bounding_box().map(|b| BoxReport {
            min: b.min.to_array(),
            max: b.max.to_array(),
            size: b.extent().to_array(),
        }),
        mean_edge_length: mesh.mean_edge_length(),
        height: ug.height,
        height_m: units.units.to_metres().map(|m| m * ug.height),
        units,
        up,
        front,
        read,
        point_cloud: None,
    }
}

fn axis_name(a: [f64; 3]) -> String {
    let v = DVec3::from_array(a);
    for (name, e) in [
        ("+x", DVec3::X),
        ("-x", DVec3::NEG_X),
        ("+y", DVec3::Y),
        ("-y", DVec3::NEG_Y),
        ("+z", DVec3::Z),
        ("-z", DVec3::NEG_Z),
    ] {
        if v.dot(e) > 1.0 - 1e-12 {
            return name.into();
        }
    }
    format!("({:.3}, {:.3}, {:.3})", v.x, v.y, v.z)
}

fn g(x: f64) -> String {
    // Up to 6 significant digits without trailing noise.
    if x == 0.0 {
        return "0".into();
    }
    let s = format!(
        "{:.*}",
        (5 - x.abs().log10().floor() as i32).clamp(0, 12) as usize,
        x
    );
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

fn v3(a: [f64; 3]) -> String {
    format!("({}, {}, {})", g(a[0]), g(a[1]), g(a[2]))
}

/// The text form of a report.
pub fn text(r: &Report) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let row = |s: &mut String, k: &str, v: String| {
        let _ = writeln!(s, "  {k:<22} {v}");
    };
    let empty = ReadInfo {
        format: io::Format::Ply,
        encoding: io::Encoding::Ascii,
        gzip: false,
        vertices: 0,
        faces: 0,
        triangles: 0,
        polygons_triangulated: 0,
        duplicates_merged: 0,
        skipped: Vec::new(),
    };
    let read = r.read.as_ref().unwrap_or(&empty);
    if let Some(c) = &r.point_cloud {
        let _ = writeln!(
            s,
            "{}: a point cloud ({}), {} bytes",
            r.file.display(),
            c["format"].as_str().unwrap_or("?"),
            r.bytes
        );
        row(
            &mut s,
            "points",
            format!(
                "{} (normals {}; {} not finite dropped)",
                c["points"],
                c["normals"].as_str().unwrap_or("?"),
                c["non_finite_dropped"]
            ),
        );
        row(
            &mut s,
            "surface made",
            format!(
                "from {} points after thinning, {} outliers removed; grid {} units; the rows below describe it",
                c["thinned_to"],
                c["outliers_removed"],
                g(c["grid_cell"].as_f64().unwrap_or(0.0))
            ),
        );
    } else {
        let enc = match read.encoding {
            io::Encoding::Ascii => "ASCII",
            io::Encoding::BinaryLittleEndian => "binary little endian",
            io::Encoding::BinaryBigEndian => "binary big endian",
        };
        let gz = if read.gzip { ", gzip" } else { "" };
        let _ = writeln!(
            s,
            "{}: {} ({enc}{gz}), {} bytes",
            r.file.display(),
            read.format,
            r.bytes
        );
    }
    let mut faces = format!("{} triangles", r.faces);
    if read.polygons_triangulated > 0 {
        faces += &format!(
            " (from {} polygons, {} fan-triangulated)",
            read.faces, read.polygons_triangulated
        );
    }
    row(&mut s, "vertices", r.vertices.to_string());
    row(&mut s, "faces", faces);
    if read.duplicates_merged > 0 {
        row(
            &mut s,
            "merged on reading",
            format!("{} duplicate STL corners", read.duplicates_merged),
        );
    }
    let attrs: Vec<&str> = [
        (r.has_normals, "normals"),
        (r.has_colors, "colours"),
        (r.has_labels, "labels"),
    ]
    .iter()
    .filter(|a| a.0)
    .map(|a| a.1)
    .collect();
    row(
        &mut s,
        "vertex attributes",
        if attrs.is_empty() {
            "none".into()
        } else {
            attrs.join(", ")
        },
    );
    let t = &r.topology;
    let total: f64 = t.component_areas.iter().sum();
    let mut comps = t.components.to_string();
    if t.components > 1 {
        let shown: Vec<String> = t
            .component_areas
            .iter()
            .take(5)
            .map(|a| format!("{:.1}%", 100.0 * a / total.max(f64::MIN_POSITIVE)))
            .collect();
        comps += &format!(
            " (areas {}{})",
            shown.join(", "),
            if t.components > 5 { ", …" } else { "" }
        );
    }
    row(&mut s, "components", comps);
    let mut loops = t.boundary_loops.to_string();
    if t.boundary_loops > 0 {
        let shown: Vec<String> = t
            .boundary_loop_lengths
            .iter()
            .zip(&t.boundary_loop_vertices)
            .take(5)
            .map(|(l, n)| format!("{} ({n} edges)", g(*l)))
            .collect();
        loops += &format!(
            ", lengths {}{}",
            shown.join(", "),
            if t.boundary_loops > 5 { ", …" } else { "" }
        );
    }
    row(&mut s, "boundary loops (holes)", loops);
    let d = &r.defects;
    row(
        &mut s,
        "non-manifold",
        format!(
            "{} edges, {} vertices",
            d.non_manifold_edges, d.non_manifold_vertices
        ),
    );
    row(
        &mut s,
        "orientation",
        if d.inconsistent_edges == 0 {
            "consistent".into()
        } else {
            format!(
                "{} edges where neighbouring faces disagree",
                d.inconsistent_edges
            )
        },
    );
    row(
        &mut s,
        "degenerate faces",
        format!(
            "{} with repeated corners, {} with zero area, {} duplicates",
            d.degenerate_faces, d.zero_area_faces, d.duplicate_faces
        ),
    );
    row(
        &mut s,
        "vertex defects",
        format!(
            "{} coincident, {} unused",
            d.coincident_vertices, d.isolated_vertices
        ),
    );
    row(
        &mut s,
        "outliers",
        match &r.outliers {
            None => "— (the mesh cannot be repaired)".into(),
            Some(o) => format!(
                "{} isolated vertices, {} spikes, {} debris components ({} vertices, {:.2}% of \
                 the area){}",
                o.isolated_vertices,
                o.spike_vertices,
                o.debris_components,
                o.debris_vertices,
                100.0 * o.debris_area_fraction,
                if o.is_empty() {
                    String::new()
                } else {
                    "; convert --repair fixes them".into()
                }
            ),
        },
    );
    row(
        &mut s,
        "closed",
        if t.closed {
            format!("yes (Euler characteristic {})", t.euler_characteristic)
        } else {
            format!("no (Euler characteristic {})", t.euler_characteristic)
        },
    );
    let u = match r.units.units {
        Units::Unknown => String::new(),
        u => format!(" {u}"),
    };
    row(&mut s, "area", format!("{}{u}²", g(r.area)));
    row(
        &mut s,
        "volume",
        match r.volume {
            Some(v) => format!("{}{u}³", g(v)),
            None => "— (not closed or not consistently oriented)".into(),
        },
    );
    if let Some(b) = &r.bounding_box {
        row(
            &mut s,
            "bounding box",
            format!("{} to {}", v3(b.min), v3(b.max)),
        );
        row(&mut s, "size", v3(b.size));
    }
    row(
        &mut s,
        "mean edge length",
        format!("{}{u}", g(r.mean_edge_length)),
    );
    let src = |x: Source, c: f64| match x {
        Source::Given => "given".to_string(),
        Source::Guess => format!("guess, confidence {c:.2}"),
    };
    row(
        &mut s,
        "units",
        format!(
            "{} ({}: {})",
            r.units.units,
            src(r.units.source, r.units.confidence),
            r.units.reason
        ),
    );
    let height = match r.height_m {
        Some(m) if r.units.units != Units::Metres => format!("{}{u} ({m:.3} m)", g(r.height)),
        _ => format!("{}{u}", g(r.height)),
    };
    row(&mut s, "height along up", height);
    row(
        &mut s,
        "up axis",
        format!(
            "{} ({}: {})",
            axis_name(r.up.axis),
            src(r.up.source, r.up.confidence),
            r.up.reason
        ),
    );
    row(
        &mut s,
        "front",
        format!(
            "{} ({}: {})",
            axis_name(r.front.axis),
            src(r.front.source, r.front.confidence),
            r.front.reason
        ),
    );
    if !read.skipped.is_empty() {
        row(&mut s, "not kept from the file", read.skipped.join("; "));
    }
    s
}

/// Run `bodymark info`.
pub fn run(args: Args, _g: &Global) -> anyhow::Result<()> {
    let scan = io::read_scan(&args.mesh).map_err(|e| read_error(&args.mesh, e))?;
    let bytes = std::fs::metadata(&args.mesh).map(|m| m.len()).unwrap_or(0);
    let r = match scan {
        io::Scan::Mesh(mesh, read) => report(
            args.mesh.clone(),
            bytes,
            &mesh,
            Some(read),
            args.units,
            args.up,
            args.front,
        ),
        io::Scan::Cloud(points, info) => {
            let scan = bodymark_api::scan::Scan::from_cloud_file(points, info, &args.mesh)?;
            let mut r = report(
                args.mesh.clone(),
                bytes,
                &scan.mesh,
                None,
                args.units,
                args.up,
                args.front,
            );
            r.point_cloud = Some(scan.summary(None));
            r
        }
    };
    let out = if args.json {
        serde_json::to_string_pretty(&r)? + "\n"
    } else {
        text(&r)
    };
    print_out(&out)
}

/// A reading error as one line that names the file once and says the cause once (the reader's
/// messages already name the file, and an I/O error's cause is part of its message), kept a
/// mesh error for the exit code.
fn read_error(path: &std::path::Path, e: bodymark_mesh::Error) -> anyhow::Error {
    let message = e.to_string();
    let shown = path.display().to_string();
    let line = if message.contains(&shown) {
        format!("cannot read the mesh {message}")
    } else {
        format!("cannot read the mesh {shown}: {message}")
    };
    anyhow::Error::new(bodymark_mesh::Error::Invalid(line))
}

/// Print to stdout through the shared writer (a closed pipe ends the program quietly, a full
/// disk is an error: see `commands::output`).
pub fn print_out(s: &str) -> anyhow::Result<()> {
    Ok(crate::commands::output::stdout_write(format_args!("{s}"))?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_parse() {
        assert_eq!(parse_axis("-Y").unwrap(), DVec3::NEG_Y);
        assert_eq!(parse_axis("+z").unwrap(), DVec3::Z);
        assert!((parse_axis("0,3,4").unwrap() - DVec3::new(0.0, 0.6, 0.8)).length() < 1e-15);
        assert!(parse_axis("0,0,0").is_err());
        assert!(parse_axis("1,2").is_err());
        assert!(parse_axis("up").unwrap_err().contains("not an axis"));
        assert_eq!(axis_name([0.0, 0.0, -1.0]), "-z");
        assert_eq!(g(1234.5678), "1234.57");
        assert_eq!(g(0.000123456789), "0.000123457");
        assert_eq!(g(2.0), "2");
    }
}
