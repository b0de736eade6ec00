//! PCK plots (paper 000, Fig. 15): one curve per model over ε ∈ [0, 0.1], as PNG and SVG.
//!
//! Text is drawn with a TrueType font found at run time: the file named by the
//! `BODYMARK_FONT` environment variable, else a common sans-serif font of the system (DejaVu
//! Sans, Liberation Sans, Arial, …), else the first `.ttf` under the system font folders.
//! Without any font the plot is still drawn, without text, and a warning is logged.

use crate::stats::PckCurve;
use crate::{Error, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Colour-blind-safe line colours (Okabe & Ito, 2008), then black.
const COLOURS: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(240, 228, 66),
    RGBColor(0, 0, 0),
];

const FONT: &str = "sans-serif";

/// Find and register a font once; `true` when text can be drawn.
fn font_ready() -> bool {
    static READY: OnceLock<bool> = OnceLock::new();
    *READY.get_or_init(|| {
        for path in font_candidates() {
            let Ok(bytes) = std::fs::read(&path) else {
                continue;
            };
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            if plotters::style::register_font(FONT, FontStyle::Normal, bytes).is_ok() {
                log::debug!("plots use the font {}", path.display());
                return true;
            }
        }
        log::warn!(
            "no TrueType font found: PCK plots are drawn without text (set BODYMARK_FONT to a .ttf file)"
        );
        false
    })
}

fn font_candidates() -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = Vec::new();
    if let Some(p) = std::env::var_os("BODYMARK_FONT") {
        out.push(PathBuf::from(p));
        return out;
    }
    for p in [
        "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
        "/usr/share/fonts/dejavu/DejaVuSans.ttf",
        "/usr/share/fonts/TTF/DejaVuSans.ttf",
        "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
        "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
        "/usr/share/fonts/liberation-sans/LiberationSans-Regular.ttf",
        "/usr/share/fonts/truetype/noto/NotoSans-Regular.ttf",
        "/System/Library/Fonts/Supplemental/Arial.ttf",
        "/Library/Fonts/Arial.ttf",
        "C:\\Windows\\Fonts\\arial.ttf",
    ] {
        out.push(PathBuf::from(p));
    }
    // Any .ttf under the usual folders, sans-serif faces first, in a stable order.
    let mut found = Vec::new();
    for root in ["/usr/share/fonts", "/usr/local/share/fonts"] {
        collect_ttf(Path::new(root), 0, &mut found);
    }
    found.sort_by_key(|p: &PathBuf| {
        let n = p.to_string_lossy().to_ascii_lowercase();
        (
            !n.contains("sans"),
            n.contains("bold") || n.contains("italic"),
            n,
        )
    });
    out.extend(found);
    out
}

fn collect_ttf(dir: &Path, depth: usize, out: &mut Vec<PathBuf>) {
    if depth > 4 {
        return;
    }
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    for e in rd.flatten() {
        let p = e.path();
        if p.is_dir() {
            collect_ttf(&p, depth + 1, out);
        } else if p.extension().is_some_and(|x| x.eq_ignore_ascii_case("ttf")) {
            out.push(p);
        }
    }
}

/// Draw the PCK curves of several models on one plot. The format follows the extension of
/// `path` (`.png` or `.svg`).
///
/// # Errors
/// [`Error::Plot`] for another extension or a drawing failure, naming the file.
pub fn write_pck_plot(path: &Path, curves: &[(&str, &PckCurve)], title: &str) -> Result<()> {
    let text = font_ready();
    write_pck_plot_with(path, curves, title, text)
}

fn write_pck_plot_with(
    path: &Path,
    curves: &[(&str, &PckCurve)],
    title: &str,
    text: bool,
) -> Result<()> {
    let fail = |message: String| Error::Plot {
        path: path.to_path_buf(),
        message,
    };
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    let size = (900u32, 620u32);
    match ext.as_str() {
        // Drawn in memory, then written with the safe writer (atomic, never replacing a
        // FIFO or symlink with a regular file).
        "png" => {
            let mut rgb = vec![0u8; 3 * size.0 as usize * size.1 as usize];
            {
                let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
                draw(&root, curves, title, text).map_err(fail)?;
                root.present().map_err(|e| fail(e.to_string()))?;
            }
            let mut bytes = Vec::new();
            {
                let mut enc = png::Encoder::new(&mut bytes, size.0, size.1);
                enc.set_color(png::ColorType::Rgb);
                enc.set_depth(png::BitDepth::Eight);
                let mut w = enc.write_header().map_err(|e| fail(e.to_string()))?;
                w.write_image_data(&rgb).map_err(|e| fail(e.to_string()))?;
                w.finish().map_err(|e| fail(e.to_string()))?;
            }
            Ok(bodymark_data::format::write_bytes(path, &bytes, true)?)
        }
        "svg" => {
            let mut svg = String::new();
            {
                let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
                draw(&root, curves, title, text).map_err(fail)?;
                root.present().map_err(|e| fail(e.to_string()))?;
            }
            Ok(bodymark_data::format::write_bytes(
                path,
                svg.as_bytes(),
                true,
            )?)
        }
        other => Err(fail(format!(
            "unsupported plot format '.{other}': use .png or .svg"
        ))),
    }
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    curves: &[(&str, &PckCurve)],
    title: &str,
    text: bool,
) -> Result<(), String> {
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let mut builder = ChartBuilder::on(root);
    builder.margin(18);
    if text {
        builder
            .caption(title, (FONT, 22))
            .x_label_area_size(48)
            .y_label_area_size(58);
    } else {
        builder.x_label_area_size(8).y_label_area_size(8);
    }
    let mut chart = builder
        // Up to 1.02: a curve at PCK 1 is drawn whole, not half hidden by the frame.
        .build_cartesian_2d(0f64..0.1f64, 0f64..1.02f64)
        .map_err(e)?;
    {
        let mut mesh = chart.configure_mesh();
        mesh.light_line_style(RGBColor(246, 246, 246))
            .bold_line_style(RGBColor(205, 205, 205));
        if text {
            mesh.x_labels(11)
                .y_labels(11)
                .x_desc("geodesic error threshold ε (fraction of the geodesic diameter)")
                .y_desc("PCK (fraction of landmarks within ε)")
                .x_label_formatter(&|x| format!("{x:.2}"))
                .y_label_formatter(&|y| format!("{y:.1}"))
                .label_style((FONT, 15))
                .axis_desc_style((FONT, 16));
        } else {
            mesh.x_labels(0).y_labels(0);
        }
        mesh.draw().map_err(e)?;
    }
    for (i, (label, curve)) in curves.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        let pts: Vec<(f64, f64)> = curve
            .eps
            .iter()
            .copied()
            .zip(curve.pck.iter().copied())
            .collect();
        // Each segment is drawn on its own (a convex quad) with a disc at each joint:
        // plotters turns a wide polyline into one polygon whose inner joints self-intersect
        // where segments are shorter than the stroke, which left notches and dips that the
        // data does not have.
        let style = colour.stroke_width(3);
        let series = chart
            .draw_series(
                pts.windows(2)
                    .map(move |w| PathElement::new(vec![w[0], w[1]], style)),
            )
            .map_err(e)?;
        let series = {
            let _ = series;
            chart
                .draw_series(pts.iter().map(move |&p| Circle::new(p, 1, colour.filled())))
                .map_err(e)?
        };
        if text {
            series.label(label.to_string()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(3))
            });
        }
    }
    if text && !curves.is_empty() {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font((FONT, 15))
            .draw()
            .map_err(e)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::pck_thresholds;

    #[test]
    fn png_and_svg_are_written_with_and_without_text() {
        let dir = tempfile::tempdir().unwrap();
        let eps = pck_thresholds();
        let a = PckCurve::new(&[0.001, 0.02, 0.05], 1, &eps);
        let b = PckCurve::new(&[0.0, 0.004], 0, &eps);
        let curves = [("random-vertex", &a), ("template-nn", &b)];
        for text in [false, font_ready()] {
            for ext in ["png", "svg"] {
                let p = dir.path().join(format!("pck_{text}.{ext}"));
                write_pck_plot_with(&p, &curves, "PCK", text).unwrap();
                let bytes = std::fs::read(&p).unwrap();
                assert!(
                    bytes.len() > 200,
                    "{} is {} bytes",
                    p.display(),
                    bytes.len()
                );
                if ext == "png" {
                    assert_eq!(&bytes[1..4], b"PNG");
                } else {
                    let s = String::from_utf8(bytes).unwrap();
                    assert!(s.contains("<svg"));
                    assert_eq!(s.contains("template-nn"), text);
                }
            }
        }
        let e = write_pck_plot(&dir.path().join("x.jpg"), &curves, "PCK").unwrap_err();
        assert!(e.to_string().contains("use .png or .svg"), "{e}");
    }

    /// The top and bottom edges (smallest and largest row) of the first curve's colour in
    /// each pixel column of a picture drawn without text, for the columns that hold it.
    fn curve_edges(curve: &PckCurve) -> Vec<(usize, usize, usize)> {
        let (w, h) = (900usize, 620usize);
        let mut buf = vec![0u8; w * h * 3];
        {
            let root =
                BitMapBackend::with_buffer(&mut buf, (w as u32, h as u32)).into_drawing_area();
            draw(&root, &[("a", curve)], "", false).unwrap();
            root.present().unwrap();
        }
        let RGBColor(r, g, b) = COLOURS[0];
        let is_curve = |x: usize, y: usize| {
            let i = 3 * (y * w + x);
            buf[i] == r && buf[i + 1] == g && buf[i + 2] == b
        };
        (0..w)
            .filter_map(|x| {
                let top = (0..h).find(|&y| is_curve(x, y))?;
                let bottom = (0..h).rev().find(|&y| is_curve(x, y))?;
                Some((x, top, bottom))
            })
            .collect()
    }

    #[test]
    fn a_monotone_pck_is_drawn_without_dips() {
        // The phds curve of reports/phds/synth-seed17 (report.json, ε = 0 … 0.046, then flat):
        // its old plot dipped near ε = 0.045 and at ε = 0.1 and hid half the line at 0.0000, 0.0718, 0.2247, 0.4047, 0.5518, 0.6553, 0.7353, 0.7894, 0.8341, 0.8682, 0.8965, 0.9224, 0.9365, 0.9529, 0.9635, 0.9682, 0.9682, 0.9765, 0.9800, 0.9800, 0.9812, 0.9812, 0.9812, 0.9835, 0.9835, 0.9847, 0.9859, 0.9882, 0.9882, 0.9894, 0.9894, 0.9894, 0.9894, 0.9906, 0.9906, 0.9918, 0.9918, 0.9918, 0.9918, 0.9941, 0.9941, 0.9941, 0.9941, 0.9953, 0.9953, 0.9965, 0.9988 1.
        let mut pck = vec![
            0.0000, 0.0718, 0.2247, 0.4047, 0.5518, 0.6553, 0.7353, 0.7894, 0.8341, 0.8682, 0.8965,
            0.9224, 0.9365, 0.9529, 0.9635, 0.9682, 0.9682, 0.9765, 0.9800, 0.9800, 0.9812, 0.9812,
            0.9812, 0.9835, 0.9835, 0.9847, 0.9859, 0.9882, 0.9882, 0.9894, 0.9894, 0.9894, 0.9894,
            0.9906, 0.9906, 0.9918, 0.9918, 0.9918, 0.9918, 0.9941, 0.9941, 0.9941, 0.9941, 0.9953,
            0.9953, 0.9965, 0.9988,
        ];
        pck.resize(101, 0.9988);
        let curve = PckCurve {
            eps: pck_thresholds(),
            pck,
        };
        assert!(
            curve.pck.windows(2).all(|w| w[0] <= w[1]),
            "the data is monotone"
        );
        let edges = curve_edges(&curve);
        assert!(edges.len() > 600, "curve spans {} columns", edges.len());
        // Rows grow downwards: both edges of a rising curve's stroke only go up (a pixel of
        // rounding allowed), and the stroke never thins to one pixel.
        let (x0, x1) = (edges[0].0, edges[edges.len() - 1].0);
        let (mut top, mut bottom) = (usize::MAX, usize::MAX);
        // The first and last columns are clipped by the axes.
        for &(x, t, b) in edges.iter().filter(|e| e.0 > x0 + 2 && e.0 + 2 < x1) {
            assert!(
                t <= top.saturating_add(1),
                "dip at column {x}: top row {t} > {top}"
            );
            assert!(
                b <= bottom.saturating_add(1),
                "dip at column {x}: bottom row {b} > {bottom}"
            );
            top = top.min(t);
            bottom = bottom.min(b);
            assert!(b > t, "column {x}: the stroke is 1 px thick");
        }
        assert_eq!(edges.len(), x1 - x0 + 1, "the curve has gaps");
    }
}
