//! `bodymark render`: a shaded picture of a mesh with landmarks, parts or a scalar.

use super::Global;
use anyhow::{bail, Context};
use bodymark_data::format::{LandmarkFile, PartsFile};
use bodymark_mesh::{DVec3, Mesh};
use bodymark_render::{
    markers_from_landmarks_styled, parse_axis, Coloring, Marker, MarkerStyle, Occluded,
    RenderOptions, Renderer, View,
};
use std::path::{Path, PathBuf};

/// A list of views (`front,side,back`).
#[derive(Debug, Clone)]
pub struct Views(pub Vec<View>);

fn parse_views(s: &str) -> Result<Views, String> {
    View::parse_list(s).map(Views).map_err(|e| e.to_string())
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let err = || format!("'{s}' is not a size; use WIDTHxHEIGHT in pixels per view, e.g. 800x800");
    let (w, h) = s.split_once(['x', 'X', '×']).ok_or_else(err)?;
    let w: u32 = w.trim().parse().map_err(|_| err())?;
    let h: u32 = h.trim().parse().map_err(|_| err())?;
    if !(32..=16384).contains(&w) || !(32..=16384).contains(&h) {
        return Err(format!("{w}x{h}: each side must be 32 to 16384 pixels"));
    }
    Ok((w, h))
}

fn parse_axis_arg(s: &str) -> Result<DVec3, String> {
    parse_axis(s).map_err(|e| e.to_string())
}

fn parse_range(s: &str) -> Result<(f64, f64), String> {
    let err = || format!("'{s}' is not a range; use MIN,MAX, e.g. 0,0.05");
    let (a, b) = s.split_once(',').ok_or_else(err)?;
    let (a, b): (f64, f64) = (
        a.trim().parse().map_err(|_| err())?,
        b.trim().parse().map_err(|_| err())?,
    );
    if !(a.is_finite() && b.is_finite() && a < b) {
        return Err(format!(
            "range {a},{b}: need two finite numbers, the first smaller"
        ));
    }
    Ok((a, b))
}

fn parse_color(s: &str) -> Result<[u8; 3], String> {
    let t = s.trim().trim_start_matches('#');
    let err = || format!("'{s}' is not a colour; use RRGGBB hex, e.g. ffffff or 202020");
    if t.len() != 6 {
        return Err(err());
    }
    let byte = |i: usize| u8::from_str_radix(&t[i..i + 2], 16).map_err(|_| err());
    Ok([byte(0)?, byte(2)?, byte(4)?])
}

/// What to do with landmarks that the body hides.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum Hidden {
    /// Draw them hollow, unlabelled.
    Hollow,
    /// Leave them out.
    Hide,
    /// Draw them like visible ones.
    Show,
}

/// Arguments of `bodymark render` (boxed: the options are many).
///
/// Draws MESH shaded, in the body's own frame, in one or more views side by side, with
/// landmarks (coloured by side: subject's left blue, right red, mid-line amber), body parts or
/// a per-vertex scalar. The front view shows the subject's left on the picture's right.
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:\n  \
    bodymark render scan.ply --landmarks scan.landmarks.json -o scan.png\n  \
    bodymark render scan.ply --landmarks pred.landmarks.json --truth scan.landmarks.json -o errors.png\n  \
    bodymark render body.ply --parts body.parts.json --views front,back -o parts.png\n  \
    bodymark render body.ply --scalar hks.csv --column hks_3 --views front -o hks.png")]
pub struct Args {
    #[command(flatten)]
    opts: Box<RenderArgs>,
}

/// The options of `bodymark render`.
#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    /// The mesh to draw (.ply, .obj, .off, .stl, optionally gzip-compressed).
    pub mesh: PathBuf,
    /// Output PNG [default: MESH_STEM.png beside the mesh].
    #[arg(short, long, value_name = "OUT.png")]
    pub output: Option<PathBuf>,
    /// Replace the output file if it exists.
    #[arg(long)]
    pub force: bool,
    /// Landmarks to draw as dots (a .landmarks.json file, e.g. what `detect` wrote).
    #[arg(long, value_name = "FILE")]
    pub landmarks: Option<PathBuf>,
    /// Ground-truth landmarks, drawn as diamonds and joined to --landmarks by error lines.
    #[arg(long, value_name = "FILE")]
    pub truth: Option<PathBuf>,
    /// Colour the surface by body part (a .parts.json file).
    #[arg(long, value_name = "FILE", conflicts_with = "scalar")]
    pub parts: Option<PathBuf>,
    /// Colour the surface by a per-vertex value: a CSV with a header row and one row per
    /// vertex (in vertex order, or with a `vertex` column), or a PLY with extra per-vertex
    /// properties.
    #[arg(long, value_name = "FILE")]
    pub scalar: Option<PathBuf>,
    /// The CSV column or PLY property of --scalar [default: the only one].
    #[arg(long, value_name = "NAME", requires = "scalar")]
    pub column: Option<String>,
    /// Values at the two ends of the colour bar [default: smallest and largest value].
    #[arg(long, value_name = "MIN,MAX", requires = "scalar", value_parser = parse_range, allow_hyphen_values = true)]
    pub range: Option<(f64, f64)>,
    /// Views, left to right: front, side (= left), back, right, top, or a yaw angle in degrees
    /// such as yaw45 (0 = front, 90 = subject's left).
    #[arg(long, value_name = "LIST", default_value = "front,side,back", value_parser = parse_views)]
    pub views: Views,
    /// Size of each view in pixels.
    #[arg(long, value_name = "WxH", default_value = "800x800", value_parser = parse_size)]
    pub size: (u32, u32),
    /// The subject's up axis: x, y, z, -x, -y, -z or three numbers [default: guessed].
    #[arg(long, value_name = "AXIS", value_parser = parse_axis_arg, allow_hyphen_values = true)]
    pub up: Option<DVec3>,
    /// The direction the subject faces, as for --up [default: guessed].
    #[arg(long, value_name = "AXIS", value_parser = parse_axis_arg, allow_hyphen_values = true)]
    pub front: Option<DVec3>,
    /// Do not label the landmarks.
    #[arg(long)]
    pub no_labels: bool,
    /// What to do with landmarks hidden behind the body.
    #[arg(long, value_enum, default_value = "hollow")]
    pub hidden: Hidden,
    /// Title above the views [default: the mesh's file name].
    #[arg(long, value_name = "TEXT")]
    pub title: Option<String>,
    /// Draw the triangle edges.
    #[arg(long)]
    pub wireframe: bool,
    /// Leave out the legend under the views.
    #[arg(long)]
    pub no_legend: bool,
    /// Background colour as RRGGBB hex.
    #[arg(long, value_name = "RRGGBB", default_value = "ffffff", value_parser = parse_color)]
    pub background: [u8; 3],
    /// Supersampling per axis (1 = none, 2 = 2×2, up to 4).
    #[arg(long, value_name = "N", default_value_t = 2, value_parser = clap::value_parser!(u32).range(1..=4))]
    pub supersample: u32,
}

/// Read a per-vertex column from a CSV file with a header row.
fn read_csv_column(
    path: &Path,
    column: Option<&str>,
    vertex_count: usize,
) -> anyhow::Result<(String, Vec<f64>)> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("{}: cannot read the scalar file", path.display()))?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'));
    let Some((_, header)) = lines.next() else {
        bail!(
            "{}: empty file; expected a header row and one row per vertex",
            path.display()
        );
    };
    let names: Vec<String> = header
        .split(',')
        .map(|s| s.trim().trim_matches('"').to_string())
        .collect();
    let index_col = names.iter().position(|n| n == "vertex" || n == "index");
    let value_cols: Vec<usize> = (0..names.len()).filter(|&i| Some(i) != index_col).collect();
    let col = match column {
        Some(c) => names.iter().position(|n| n == c).ok_or_else(|| {
            anyhow::anyhow!(
                "{}: no column '{c}'; the columns are {}",
                path.display(),
                value_cols
                    .iter()
                    .map(|&i| names[i].as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })?,
        None if value_cols.len() == 1 => value_cols[0],
        None => bail!(
            "{}: {} columns; pick one with --column ({})",
            path.display(),
            value_cols.len(),
            value_cols
                .iter()
                .map(|&i| names[i].as_str())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    let mut values = vec![f64::NAN; vertex_count];
    let mut rows = 0usize;
    for (line_no, line) in lines {
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let field = |i: usize| fields.get(i).copied().unwrap_or("");
        let parse = |s: &str| -> anyhow::Result<f64> {
            if s.is_empty() || s.eq_ignore_ascii_case("nan") || s.eq_ignore_ascii_case("na") {
                return Ok(f64::NAN);
            }
            s.parse::<f64>().map_err(|_| {
                anyhow::anyhow!(
                    "{}: line {}: '{s}' in column '{}' is not a number",
                    path.display(),
                    line_no + 1,
                    names[col]
                )
            })
        };
        let v = parse(field(col))?;
        let vertex = match index_col {
            Some(ic) => {
                let s = field(ic);
                s.parse::<usize>().map_err(|_| {
                    anyhow::anyhow!(
                        "{}: line {}: vertex index '{s}' is not a whole number",
                        path.display(),
                        line_no + 1
                    )
                })?
            }
            None => rows,
        };
        if vertex >= vertex_count {
            bail!(
                "{}: line {}: vertex {vertex} does not exist; the mesh has {vertex_count} vertices (is this the right mesh?)",
                path.display(),
                line_no + 1
            );
        }
        values[vertex] = v;
        rows += 1;
    }
    if index_col.is_none() && rows != vertex_count {
        bail!(
            "{}: {rows} rows of values for a mesh of {vertex_count} vertices (is this the right mesh?)",
            path.display()
        );
    }
    Ok((names[col].clone(), values))
}

fn read_scalar(
    path: &Path,
    column: Option<&str>,
    mesh: &Mesh,
) -> anyhow::Result<(String, Vec<f64>)> {
    let is_ply = path
        .file_name()
        .map(|n| n.to_string_lossy().to_ascii_lowercase())
        .is_some_and(|n| n.ends_with(".ply") || n.ends_with(".ply.gz"));
    if !is_ply {
        return read_csv_column(path, column, mesh.vertex_count());
    }
    let (m, scalars) = bodymark_mesh::io::read_ply_with_scalars(path)?;
    if m.vertex_count() != mesh.vertex_count() {
        bail!(
            "{}: {} vertices, but the mesh has {} (is this the right mesh?)",
            path.display(),
            m.vertex_count(),
            mesh.vertex_count()
        );
    }
    let names = || {
        scalars
            .iter()
            .map(|(n, _)| n.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let pick = match column {
        Some(c) => scalars.iter().find(|(n, _)| n == c).ok_or_else(|| {
            anyhow::anyhow!(
                "{}: no vertex property '{c}'; it has: {}",
                path.display(),
                names()
            )
        })?,
        None if scalars.len() == 1 => &scalars[0],
        None if scalars.is_empty() => bail!(
            "{}: no per-vertex properties besides positions, normals, colours and labels",
            path.display()
        ),
        None => bail!(
            "{}: {} vertex properties; pick one with --column ({})",
            path.display(),
            scalars.len(),
            names()
        ),
    };
    Ok(pick.clone())
}

/// Warn when most landmarks lie far outside the mesh (wrong file or units).
fn check_landmarks_near(mesh: &Mesh, markers: &[Marker], path: &Path) {
    let Some(bb) = mesh.bounding_box() else {
        return;
    };
    let slack = 0.1 * bb.diagonal();
    let outside = markers
        .iter()
        .filter(|m| {
            let p = m.position;
            let d = (bb.min - p).max(p - bb.max).max(DVec3::ZERO);
            d.length() > slack
        })
        .count();
    if outside > 0 {
        log::warn!(
            "{}: {outside} of {} landmarks lie well outside the mesh; is it the right file, in the mesh's units?",
            path.display(),
            markers.len()
        );
    }
}

/// Run `bodymark render`.
pub fn run(args: Args, g: &Global) -> anyhow::Result<()> {
    let args = *args.opts;
    let out = match &args.output {
        Some(o) => o.clone(),
        None => {
            let stem = args
                .mesh
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "render".into());
            let stem = stem
                .strip_suffix(".ply")
                .or_else(|| stem.strip_suffix(".obj"))
                .unwrap_or(&stem)
                .to_string();
            args.mesh.with_file_name(format!("{stem}.png"))
        }
    };
    bodymark_data::format::check_output(&out, args.force)?;
    if out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
        != Some("png")
    {
        log::warn!(
            "{}: the picture is written as PNG whatever the extension",
            out.display()
        );
    }

    let scan = bodymark_api::scan::read(&args.mesh)?;
    let mesh = &scan.mesh;

    let mut markers = Vec::new();
    let mut sets = Vec::new();
    if let Some(p) = &args.landmarks {
        let f = LandmarkFile::read(p)?;
        let m = markers_from_landmarks_styled(&f, MarkerStyle::Dot);
        check_landmarks_near(mesh, &m, p);
        sets.push((
            MarkerStyle::Dot,
            if args.truth.is_some() {
                "prediction"
            } else {
                "landmarks"
            }
            .to_string(),
        ));
        markers.extend(m);
    }
    if let Some(p) = &args.truth {
        let f = LandmarkFile::read(p)?;
        let m = markers_from_landmarks_styled(&f, MarkerStyle::Diamond);
        check_landmarks_near(mesh, &m, p);
        sets.push((MarkerStyle::Diamond, "ground truth".to_string()));
        markers.extend(m);
    }
    if sets.len() < 2 {
        sets.clear();
    }
    if args.landmarks.is_none() && args.truth.is_none() && !g.quiet {
        let side = bodymark_data::format::landmarks_path(&args.mesh);
        if side.exists() {
            eprintln!(
                "hint: {} exists; pass --landmarks {} to draw it",
                side.display(),
                side.display()
            );
        }
    }

    let coloring = if let Some(p) = &args.parts {
        let mut f = PartsFile::read(p)?;
        // A point cloud's parts (one label per input point) are carried to its surface.
        if let Some(l) = scan.labels_on_surface(&f.labels) {
            f.labels = l;
        }
        f.check(p, Some(mesh.vertex_count()))?;
        Coloring::from_parts(&f)
    } else if let Some(p) = &args.scalar {
        let (label, values) = read_scalar(p, args.column.as_deref(), mesh)?;
        Coloring::Scalar {
            values,
            range: args.range,
            label,
        }
    } else {
        Coloring::from_mesh(mesh)
    };

    let title = args.title.clone().unwrap_or_else(|| {
        args.mesh
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default()
    });
    let opts = RenderOptions {
        width: args.size.0,
        height: args.size.1,
        views: args.views.0.clone(),
        up: args.up,
        front: args.front,
        background: args.background,
        show_labels: !args.no_labels && !markers.is_empty(),
        title: (!title.is_empty()).then_some(title),
        supersample: args.supersample,
        wireframe: args.wireframe,
        occluded: match args.hidden {
            Hidden::Hollow => Occluded::Hollow,
            Hidden::Hide => Occluded::Hidden,
            Hidden::Show => Occluded::Shown,
        },
        legend: !args.no_legend,
        marker_sets: sets,
        ..Default::default()
    };
    let started = std::time::Instant::now();
    let renderer = Renderer::new(mesh, &coloring, &opts)
        .with_context(|| format!("cannot draw {}", args.mesh.display()))?;
    let frame = renderer.frame();
    log::info!(
        "body frame: up {:.3?}, front {:.3?}, subject's left {:.3?}",
        frame.up.to_array(),
        frame.front.to_array(),
        frame.left.to_array()
    );
    if let Some(c) = renderer.frame_confidence().filter(|&c| c < 0.5) {
        log::warn!(
            "{}: up/front guessed with low confidence ({c:.2}); if the views look wrong, pass --up and --front",
            args.mesh.display()
        );
    }
    let image = renderer.render(&markers)?;
    log::info!("drawn in {:.2} s", started.elapsed().as_secs_f64());
    let bytes = image.to_png()?;
    bodymark_data::format::write_bytes(&out, &bytes, args.force)?;
    if !g.quiet {
        let views: Vec<String> = opts.views.iter().map(View::caption).collect();
        outln!(
            "wrote {} ({}×{} px; {}; {} landmark{})",
            out.display(),
            image.width,
            image.height,
            views.join(", "),
            markers.len(),
            if markers.len() == 1 { "" } else { "s" }
        );
    }
    Ok(())
}
