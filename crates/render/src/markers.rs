//! Landmark markers: what they are, how they are coloured and how they are drawn.

use crate::color::{side_color, side_of};
use crate::draw::{fill_sdf, segment_distance};
use crate::Image;
use bodymark_data::format::LandmarkFile;
use bodymark_mesh::DVec3;

/// The shape of a marker. Use one shape per landmark set (e.g. [`MarkerStyle::Dot`] for a
/// prediction, [`MarkerStyle::Diamond`] for ground truth).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum MarkerStyle {
    /// A filled disc (default).
    #[default]
    Dot,
    /// A filled square.
    Square,
    /// A filled diamond.
    Diamond,
    /// A filled triangle pointing up.
    Triangle,
    /// A diagonal cross.
    Cross,
}

impl MarkerStyle {
    /// All styles, in a fixed order.
    pub const ALL: [MarkerStyle; 5] = [
        MarkerStyle::Dot,
        MarkerStyle::Square,
        MarkerStyle::Diamond,
        MarkerStyle::Triangle,
        MarkerStyle::Cross,
    ];
}

impl std::str::FromStr for MarkerStyle {
    type Err = String;

    /// `dot`, `square`, `diamond`, `triangle` or `cross`.
    fn from_str(s: &str) -> Result<Self, String> {
        match s.trim().to_ascii_lowercase().as_str() {
            "dot" | "circle" | "disc" => Ok(MarkerStyle::Dot),
            "square" => Ok(MarkerStyle::Square),
            "diamond" => Ok(MarkerStyle::Diamond),
            "triangle" => Ok(MarkerStyle::Triangle),
            "cross" | "x" => Ok(MarkerStyle::Cross),
            other => Err(format!(
                "unknown marker style '{other}'; use dot, square, diamond, triangle or cross"
            )),
        }
    }
}

/// A labelled point to draw on top of the body.
#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    /// Text of the label (usually the landmark's catalog name). Markers of different styles
    /// that share a label are joined by an error line and labelled once.
    pub label: String,
    /// Position in the mesh's coordinates.
    pub position: DVec3,
    /// Fill colour (see [`side_color`](crate::side_color)).
    pub color: [u8; 3],
    /// Shape.
    pub style: MarkerStyle,
}

impl Marker {
    /// A [`MarkerStyle::Dot`] marker coloured by the side of `label` (catalog side, else the
    /// `_l` / `_r` suffix).
    pub fn new(label: impl Into<String>, position: DVec3) -> Marker {
        let label = label.into();
        Marker {
            color: side_color(side_of(&label)),
            label,
            position,
            style: MarkerStyle::Dot,
        }
    }
}

/// Markers for every landmark of a `.landmarks.json` file, as dots coloured by side: subject's
/// left blue, right red, mid-line amber.
pub fn markers_from_landmarks(file: &LandmarkFile) -> Vec<Marker> {
    markers_from_landmarks_styled(file, MarkerStyle::Dot)
}

/// Like [`markers_from_landmarks`] with another marker shape (for a second landmark set).
pub fn markers_from_landmarks_styled(file: &LandmarkFile, style: MarkerStyle) -> Vec<Marker> {
    file.landmarks
        .iter()
        .map(|l| Marker {
            style,
            ..Marker::new(l.name.clone(), DVec3::from_array(l.position))
        })
        .collect()
}

/// What to do with a marker that the body hides in a view.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Occluded {
    /// Draw it hollow (outline only), without a label (default).
    #[default]
    Hollow,
    /// Do not draw it.
    Hidden,
    /// Draw it like a visible one.
    Shown,
}

/// Signed distance (pixels, negative inside) from `(dx, dy)` (offset from the centre, y down)
/// to a marker of nominal radius `r`.
pub(crate) fn marker_sdf(style: MarkerStyle, r: f64, dx: f64, dy: f64) -> f64 {
    match style {
        MarkerStyle::Dot => (dx * dx + dy * dy).sqrt() - r,
        MarkerStyle::Square => {
            let h = 0.88 * r;
            let (qx, qy) = (dx.abs() - h, dy.abs() - h);
            let outside = (qx.max(0.0).powi(2) + qy.max(0.0).powi(2)).sqrt();
            outside + qx.max(qy).min(0.0)
        }
        MarkerStyle::Diamond => (dx.abs() + dy.abs() - 1.25 * r) / std::f64::consts::SQRT_2,
        MarkerStyle::Triangle => {
            // Equilateral, pointing up, circumradius 1.3 r, centroid at the centre.
            let rc = 1.3 * r;
            let inr = 0.5 * rc;
            let (s, c) = (
                std::f64::consts::FRAC_PI_6.sin(),
                std::f64::consts::FRAC_PI_6.cos(),
            );
            // Edge normals: down (bottom edge) and the two upper sides.
            let e1 = dy - inr;
            let e2 = -dy * s + dx * c - inr;
            let e3 = -dy * s - dx * c - inr;
            e1.max(e2).max(e3)
        }
        MarkerStyle::Cross => {
            let a = 1.05 * r;
            let d1 = segment_distance([dx, dy], [-a, -a], [a, a]);
            let d2 = segment_distance([dx, dy], [-a, a], [a, -a]);
            d1.min(d2) - 0.42 * r
        }
    }
}

/// Dark outline colour of markers.
pub(crate) const MARKER_INK: [u8; 3] = [20, 20, 24];

/// Outline width of a marker of radius `r`.
fn outline_width(r: f64) -> f64 {
    (0.26 * r).max(1.2)
}

/// Draw a marker centred at `c`: filled with a dark outline, or hollow (a coloured ring
/// between two dark rings, the surface showing through the middle).
pub(crate) fn draw_marker(
    img: &mut Image,
    c: [f64; 2],
    r: f64,
    style: MarkerStyle,
    color: [u8; 3],
    hollow: bool,
) {
    let reach = 1.6 * r + 2.0;
    let bbox = [c[0] - reach, c[1] - reach, c[0] + reach, c[1] + reach];
    let sd = |x: f64, y: f64| marker_sdf(style, r, x - c[0], y - c[1]);
    let ow = outline_width(r);
    if hollow {
        // Outer dark line, coloured band, thin inner dark line; the surface shows inside.
        let ow = (0.18 * r).max(1.0);
        let band = (0.3 * r).max(1.5);
        let inner = 0.8;
        fill_sdf(
            img,
            bbox,
            |x, y| (sd(x, y) + ow / 2.0).abs() - ow / 2.0,
            MARKER_INK,
            0.8,
        );
        fill_sdf(
            img,
            bbox,
            |x, y| (sd(x, y) + ow + band / 2.0).abs() - band / 2.0,
            color,
            1.0,
        );
        let at = ow + band + inner / 2.0;
        fill_sdf(
            img,
            bbox,
            |x, y| (sd(x, y) + at).abs() - inner / 2.0,
            MARKER_INK,
            0.5,
        );
    } else {
        fill_sdf(img, bbox, sd, MARKER_INK, 1.0);
        fill_sdf(img, bbox, |x, y| sd(x, y) + ow, color, 1.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_data::format::LandmarkRecord;

    #[test]
    fn landmark_markers_are_coloured_by_side() {
        let rec = |name: &str| LandmarkRecord {
            name: name.into(),
            position: [1.0, 2.0, 3.0],
            vertex: None,
            confidence: None,
        };
        let f = LandmarkFile {
            landmarks: vec![rec("knee_l"), rec("knee_r"), rec("navel")],
            ..Default::default()
        };
        let m = markers_from_landmarks(&f);
        assert_eq!(m.len(), 3);
        assert_eq!(m[0].color, crate::LEFT_COLOR);
        assert_eq!(m[1].color, crate::RIGHT_COLOR);
        assert_eq!(m[2].color, crate::MID_COLOR);
        assert_eq!(m[0].position, DVec3::new(1.0, 2.0, 3.0));
        let t = markers_from_landmarks_styled(&f, MarkerStyle::Diamond);
        assert!(t.iter().all(|m| m.style == MarkerStyle::Diamond));
        assert_eq!("Cross".parse::<MarkerStyle>(), Ok(MarkerStyle::Cross));
        assert!("blob".parse::<MarkerStyle>().is_err());
    }

    #[test]
    fn shapes_contain_their_centre_and_have_similar_size() {
        for s in MarkerStyle::ALL {
            assert!(marker_sdf(s, 10.0, 0.0, 0.0) < 0.0, "{s:?}");
            assert!(marker_sdf(s, 10.0, 20.0, 0.0) > 0.0, "{s:?}");
            assert!(marker_sdf(s, 10.0, 0.0, -20.0) > 0.0, "{s:?}");
            // Area within a factor 2 of the disc's.
            let mut inside = 0;
            for y in -30..30 {
                for x in -30..30 {
                    if marker_sdf(s, 10.0, x as f64 + 0.5, y as f64 + 0.5) < 0.0 {
                        inside += 1;
                    }
                }
            }
            let disc = std::f64::consts::PI * 100.0;
            let ratio = inside as f64 / disc;
            assert!((0.5..2.0).contains(&ratio), "{s:?} area ratio {ratio}");
        }
    }

    #[test]
    fn hollow_markers_leave_the_centre_alone() {
        let bg = [200, 200, 200];
        let mut img = Image::new(40, 40, bg);
        draw_marker(
            &mut img,
            [20.0, 20.0],
            8.0,
            MarkerStyle::Dot,
            [255, 0, 0],
            true,
        );
        assert_eq!(img.pixel(20, 20), bg);
        // The ring is red somewhere along the radius.
        assert!((10..20).any(|x| {
            let p = img.pixel(x, 20);
            p[0] > 200 && p[1] < 60
        }));
        let mut img = Image::new(40, 40, bg);
        draw_marker(
            &mut img,
            [20.0, 20.0],
            8.0,
            MarkerStyle::Dot,
            [255, 0, 0],
            false,
        );
        assert_eq!(img.pixel(20, 20), [255, 0, 0]);
        assert_eq!(img.pixel(20, 13), MARKER_INK, "outline at the rim");
    }
}
