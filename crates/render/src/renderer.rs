//! The picture pipeline: layout of the views, rasterising and shading each once, then the
//! markers, labels, captions, title and legend on top.

use crate::camera::{BodyFrame, Camera, View};
use crate::color::{ink_of, side_color, LEFT_COLOR, MID_COLOR, RIGHT_COLOR};
use crate::draw::line;
use crate::font::{draw_text, text_width};
use crate::label_layout::{layout, Rect, Request};
use crate::legend::{legend, Group, Item};
use crate::markers::{draw_marker, Marker, MarkerStyle, Occluded};
use crate::rasterizer::rasterize;
use crate::shading::{shade, Pass, Shading, Surface};
use crate::{Coloring, Error, Image, Result};
use bodymark_data::catalog::{Side, LANDMARKS};
use bodymark_mesh::{DVec3, Mesh};
use rayon::prelude::*;
use std::collections::HashMap;

/// How to draw a picture. Sizes are per view; the picture is the views side by side, with
/// A line on the body for [`Renderer::render_with_polylines`] (a tape, a ruler).
#[derive(Debug, Clone, PartialEq)]
pub struct Polyline {
    /// Points in the mesh's coordinates.
    pub points: Vec<DVec3>,
    /// Whether the last point joins the first.
    pub closed: bool,
    /// Colour.
    pub color: [u8; 3],
}

/// the title above and the legend below.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderOptions {
    /// Width of one view in pixels (default 800).
    pub width: u32,
    /// Height of one view in pixels (default 800).
    pub height: u32,
    /// The views, left to right (default: front only).
    pub views: Vec<View>,
    /// The subject's up direction in mesh coordinates; `None` = guess (see
    /// [`BodyFrame::for_mesh`]).
    pub up: Option<DVec3>,
    /// The direction the subject faces; `None` = guess.
    pub front: Option<DVec3>,
    /// Background colour (default white).
    pub background: [u8; 3],
    /// Label markers (default true). Labels sit in columns beside the body with leader lines.
    pub show_labels: bool,
    /// Title above the views (default none).
    pub title: Option<String>,
    /// Supersampling factor per axis, 1–4 (default 2, i.e. 2×2 samples per pixel).
    pub supersample: u32,
    /// Lighting (with a [`Coloring::Scalar`] the specular and rim terms are toned down so
    /// that highlights do not read as values).
    pub shading: Shading,
    /// Dark outline along the silhouette and where one part overlaps another (default true).
    pub outline: bool,
    /// Draw the triangle edges over the surface (default false).
    pub wireframe: bool,
    /// Colour of the wireframe (default dark grey).
    pub wire_color: [u8; 3],
    /// What to do with markers the body hides (default hollow, unlabelled).
    pub occluded: Occluded,
    /// Also label hidden markers (default false: each landmark is labelled in the views
    /// where it is visible).
    pub label_occluded: bool,
    /// Marker radius in pixels (default: `height / 150`, at least 3).
    pub marker_radius: Option<f64>,
    /// Text height in pixels (default: `height / 60`, between 10 and 24).
    pub text_size: Option<f64>,
    /// Caption each view (`front`, `left side`, …) with orientation letters at its edges:
    /// `R`/`L` for the subject's right/left, `A`/`P` for anterior/posterior (default true).
    pub captions: bool,
    /// Draw the legend strip (marker sides and styles, parts, colour bar; default true).
    pub legend: bool,
    /// Names of marker sets by style for the legend, e.g. `[(Dot, "prediction"), (Diamond,
    /// "ground truth")]` (default none).
    pub marker_sets: Vec<(MarkerStyle, String)>,
    /// Join markers of different styles that share a label with a line (default true).
    pub error_lines: bool,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            width: 800,
            height: 800,
            views: vec![View::Front],
            up: None,
            front: None,
            background: [255, 255, 255],
            show_labels: true,
            title: None,
            supersample: 2,
            shading: Shading::default(),
            outline: true,
            wireframe: false,
            wire_color: [40, 40, 48],
            occluded: Occluded::Hollow,
            label_occluded: false,
            marker_radius: None,
            text_size: None,
            captions: true,
            legend: true,
            marker_sets: Vec::new(),
            error_lines: true,
        }
    }
}

/// Largest number of pixels (all views, before supersampling) a picture may have.
const MAX_PIXELS: u64 = 64 << 20;
/// A marker is hidden when the surface is nearer the camera than it by more than this
/// fraction of the mesh's bounding-box diagonal.
const OCCLUSION_TOLERANCE: f64 = 0.012;
/// Error-line colour.
const ERROR_INK: [u8; 3] = [40, 40, 46];
const CAPTION_INK: [u8; 3] = [60, 60, 68];

/// One rasterised and shaded view.
struct Panel {
    view: View,
    camera: Camera,
    /// The shaded view with its caption.
    base: Image,
    /// Supersampled depth buffer (`-inf` where empty) for marker occlusion.
    depth: Vec<f32>,
    ss: usize,
    /// The projected bounding box of the mesh.
    body: Rect,
    /// Where labels may go.
    label_area: Rect,
}

/// A mesh drawn once in every view, ready to take any number of marker sets.
///
/// The stateful counterpart of [`render`](crate::render): rasterising and shading happen in
/// [`Renderer::new`]; [`Renderer::render`] only draws markers, labels and legend, so a sheet
/// of pictures of one mesh with different landmarks costs one rasterisation.
pub struct Renderer {
    opts: RenderOptions,
    frame: BodyFrame,
    panels: Vec<Panel>,
    title_height: u32,
    text: f64,
    radius: f64,
    tolerance: f64,
    coloring_legend: Vec<Group>,
    frame_confidence: Option<f64>,
}

fn auto_text(opts: &RenderOptions) -> f64 {
    opts.text_size
        .unwrap_or_else(|| (f64::from(opts.height) / 60.0).clamp(10.0, 24.0))
}

fn check_options(opts: &RenderOptions) -> Result<()> {
    if opts.width < 32 || opts.height < 32 || opts.width > 16384 || opts.height > 16384 {
        return Err(Error::option(
            "size",
            format!(
                "{}×{} per view; use 32 to 16384 pixels per side",
                opts.width, opts.height
            ),
        ));
    }
    if opts.views.is_empty() {
        return Err(Error::option(
            "views",
            "no views given; use e.g. front,side,back",
        ));
    }
    let total = u64::from(opts.width) * u64::from(opts.height) * opts.views.len() as u64;
    if total > MAX_PIXELS {
        return Err(Error::option(
            "size",
            format!(
                "{} views of {}×{} make {total} pixels, more than {MAX_PIXELS}; use fewer or smaller views",
                opts.views.len(),
                opts.width,
                opts.height
            ),
        ));
    }
    if !(1..=4).contains(&opts.supersample) {
        return Err(Error::option(
            "supersample",
            format!("{} is not in 1..=4", opts.supersample),
        ));
    }
    for (name, v) in [
        ("marker_radius", opts.marker_radius),
        ("text_size", opts.text_size),
    ] {
        if let Some(x) = v {
            if !(x.is_finite() && x > 0.0 && x < 1000.0) {
                return Err(Error::option(
                    name,
                    format!("{x} must be a positive number of pixels"),
                ));
            }
        }
    }
    for v in &opts.views {
        if let View::Yaw(a) = v {
            if !a.is_finite() {
                return Err(Error::option(
                    "views",
                    format!("yaw angle {a} is not finite"),
                ));
            }
        }
    }
    Ok(())
}

impl Renderer {
    /// Lay out, rasterise and shade `mesh` in every view of `opts`.
    ///
    /// Label columns are reserved beside the body when `opts.show_labels` is true.
    ///
    /// # Errors
    /// [`Error::EmptyMesh`], [`Error::Mesh`] for an invalid mesh, [`Error::ColoringLength`] /
    /// [`Error::PartLabel`] for a colouring that does not fit the mesh, [`Error::Option`]
    /// for unusable options.
    pub fn new(mesh: &Mesh, coloring: &Coloring, opts: &RenderOptions) -> Result<Renderer> {
        check_options(opts)?;
        if mesh.faces.is_empty() {
            return Err(Error::EmptyMesh(format!(
                "{} vertices, no faces",
                mesh.vertex_count()
            )));
        }
        mesh.validate()?;
        coloring.check(mesh.vertex_count())?;
        let (frame, frame_confidence) =
            BodyFrame::for_mesh_with_confidence(mesh, opts.up, opts.front)?;

        let mut used = vec![false; mesh.vertex_count()];
        for f in &mesh.faces {
            for &v in f {
                used[v as usize] = true;
            }
        }
        let used_points: Vec<DVec3> = mesh
            .positions
            .iter()
            .zip(&used)
            .filter(|(_, &u)| u)
            .map(|(p, _)| *p)
            .collect();
        let bbox = bodymark_mesh::Aabb::from_points(&used_points).expect("faces use vertices");
        let diag = bbox.diagonal();
        if diag.is_nan() || diag <= 0.0 {
            return Err(Error::EmptyMesh(
                "all vertices coincide; the mesh has zero size".into(),
            ));
        }

        let normals = match &mesh.normals {
            Some(n) if n.len() == mesh.vertex_count() => {
                n.iter().map(|v| v.normalize_or_zero()).collect()
            }
            _ => mesh.vertex_normals(),
        };
        let (albedo, coloring_legend) = coloring.resolve();
        // Highlights change the perceived value of a heat map: tone them down there.
        let mut shading = opts.shading;
        if matches!(coloring, Coloring::Scalar { .. }) {
            shading.specular *= 0.3;
            shading.rim *= 0.5;
        }
        let surface = Surface {
            faces: &mesh.faces,
            normals,
            face_normals: mesh.face_normals(),
            albedo,
        };

        // Layout shared by all views.
        let (w, h) = (f64::from(opts.width), f64::from(opts.height));
        let text = auto_text(opts);
        let radius = opts.marker_radius.unwrap_or_else(|| (h / 150.0).max(3.0));
        let pad = (0.025 * h).max(6.0);
        let caption_h = if opts.captions {
            (2.1 * text).round()
        } else {
            0.0
        };
        let gap = 0.9 * text;
        let longest = LANDMARKS
            .iter()
            .map(|d| d.name.chars().count())
            .max()
            .unwrap_or(12);
        let margin = if opts.show_labels {
            (text_width(&"m".repeat(longest), text) + 2.0 * gap).min(0.27 * w)
        } else {
            pad
        };
        let area = Rect {
            x0: margin,
            y0: caption_h + pad,
            x1: w - margin,
            y1: h - pad,
        };

        // One scale for every view, so they can be compared.
        let bases: Vec<(DVec3, DVec3, DVec3)> =
            opts.views.iter().map(|v| v.basis(&frame)).collect();
        let mut extents = Vec::with_capacity(bases.len());
        let mut scale = f64::INFINITY;
        for (r, u, _) in &bases {
            let (mut xmin, mut xmax, mut ymin, mut ymax) = (
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
            );
            for p in &used_points {
                let (x, y) = (p.dot(*r), p.dot(*u));
                xmin = xmin.min(x);
                xmax = xmax.max(x);
                ymin = ymin.min(y);
                ymax = ymax.max(y);
            }
            let ex = (xmax - xmin).max(1e-9 * diag);
            let ey = (ymax - ymin).max(1e-9 * diag);
            scale = scale.min(area.width() / ex).min((area.y1 - area.y0) / ey);
            extents.push([xmin, xmax, ymin, ymax]);
        }

        let ss = opts.supersample as usize;
        let (sw, sh) = (opts.width as usize * ss, opts.height as usize * ss);
        let origin = [0.5 * (area.x0 + area.x1), 0.5 * (area.y0 + area.y1)];
        // Views in parallel (each also parallel inside); the result is the same on any
        // number of threads.
        let panels: Vec<Panel> = opts
            .views
            .par_iter()
            .enumerate()
            .map(|(k, view)| {
                let (right, up, toward) = bases[k];
                let [xmin, xmax, ymin, ymax] = extents[k];
                let center = right * (0.5 * (xmin + xmax))
                    + up * (0.5 * (ymin + ymax))
                    + toward * bbox.center().dot(toward);
                let camera = Camera {
                    right,
                    up,
                    toward,
                    center,
                    scale,
                    origin,
                };
                let screen: Vec<[f64; 3]> = mesh
                    .positions
                    .iter()
                    .map(|&p| {
                        let q = camera.project(p);
                        [q[0] * ss as f64, q[1] * ss as f64, q[2]]
                    })
                    .collect();
                let g = rasterize(&screen, &mesh.faces, sw, sh);
                let pass = Pass {
                    shading: &shading,
                    right,
                    up,
                    toward,
                    ss,
                    background: opts.background,
                    outline: if opts.outline { 1.0 } else { 0.0 },
                    crease_depth: (0.04 * diag) as f32,
                    wireframe: opts.wireframe.then_some((opts.wire_color, 0.8)),
                };
                let mut base = shade(&g, &surface, &pass);
                let half_w = 0.5 * (xmax - xmin) * scale;
                let half_h = 0.5 * (ymax - ymin) * scale;
                let body = Rect {
                    x0: origin[0] - half_w,
                    y0: origin[1] - half_h,
                    x1: origin[0] + half_w,
                    y1: origin[1] + half_h,
                };
                if opts.captions {
                    draw_caption(&mut base, view, &frame, text, caption_h, body);
                }
                Panel {
                    view: *view,
                    camera,
                    base,
                    depth: g.depth,
                    ss,
                    body,
                    label_area: Rect {
                        x0: 3.0,
                        y0: caption_h.max(3.0),
                        x1: w - 3.0,
                        y1: h - 3.0,
                    },
                }
            })
            .collect();
        let title_height = match &opts.title {
            Some(t) if !t.is_empty() => (3.0 * text).round() as u32,
            _ => 0,
        };
        Ok(Renderer {
            opts: opts.clone(),
            frame,
            panels,
            title_height,
            text,
            radius,
            tolerance: OCCLUSION_TOLERANCE * diag,
            coloring_legend,
            frame_confidence,
        })
    }

    /// The body frame the views were drawn in.
    pub fn frame(&self) -> BodyFrame {
        self.frame
    }

    /// Confidence in `[0, 1]` of the guessed body frame (the less sure of up and front), or
    /// `None` when both were given. Below 0.5 the views may not show what their captions
    /// say; the legend then says so.
    pub fn frame_confidence(&self) -> Option<f64> {
        self.frame_confidence
    }

    /// The views, left to right.
    pub fn views(&self) -> Vec<View> {
        self.panels.iter().map(|p| p.view).collect()
    }

    /// Where a point of mesh space appears in the finished picture (pixels from its top-left
    /// corner, x right, y down) in view `view`; `None` for a view index out of range or a
    /// non-finite point. The point may lie outside the picture.
    pub fn project(&self, view: usize, p: DVec3) -> Option<[f64; 2]> {
        let panel = self.panels.get(view)?;
        if !p.is_finite() {
            return None;
        }
        let q = panel.camera.project(p);
        Some([
            q[0] + (view as u32 * self.opts.width) as f64,
            q[1] + f64::from(self.title_height),
        ])
    }

    /// Whether the point `p` is visible (not hidden behind the surface) in view `view`;
    /// `None` for an index out of range or a point outside the view.
    pub fn is_visible(&self, view: usize, p: DVec3) -> Option<bool> {
        let panel = self.panels.get(view)?;
        if !p.is_finite() {
            return None;
        }
        let q = panel.camera.project(p);
        self.visible_in(panel, q)
    }

    fn visible_in(&self, panel: &Panel, q: [f64; 3]) -> Option<bool> {
        let (w, h) = (
            self.opts.width as usize * panel.ss,
            self.opts.height as usize * panel.ss,
        );
        let (sx, sy) = (q[0] * panel.ss as f64, q[1] * panel.ss as f64);
        if !(sx >= 0.0 && sy >= 0.0 && sx < w as f64 && sy < h as f64) {
            return None;
        }
        let (cx, cy) = (sx as isize, sy as isize);
        let r = panel.ss as isize;
        let z = q[2] as f32 + self.tolerance as f32;
        for dy in -r..=r {
            for dx in -r..=r {
                let (x, y) = (cx + dx, cy + dy);
                if x < 0 || y < 0 || x >= w as isize || y >= h as isize {
                    continue;
                }
                if panel.depth[y as usize * w + x as usize] <= z {
                    return Some(true);
                }
            }
        }
        Some(false)
    }

    /// Draw `markers` over the shaded views and assemble the picture.
    ///
    /// # Errors
    /// [`Error::MarkerPosition`] for a marker with a non-finite position.
    pub fn render(&self, markers: &[Marker]) -> Result<Image> {
        self.render_with_labels(markers).map(|(im, _)| im)
    }

    /// [`Renderer::render`] with polylines drawn on the surface first (tapes and rulers of
    /// `bodymark measure`): solid where visible, faint where the body hides them. Markers
    /// (e.g. one per polyline, labelled with its name) are drawn over them.
    ///
    /// # Errors
    /// As [`Renderer::render`].
    pub fn render_with_polylines(&self, markers: &[Marker], lines: &[Polyline]) -> Result<Image> {
        self.render_inner(markers, lines).map(|(im, _)| im)
    }

    /// [`Renderer::render`] that also returns the placed label boxes (picture pixels).
    pub(crate) fn render_with_labels(&self, markers: &[Marker]) -> Result<(Image, Vec<Rect>)> {
        self.render_inner(markers, &[])
    }

    fn draw_polylines(&self, img: &mut Image, panel: &Panel, lines: &[Polyline]) {
        let width = (self.text * 0.22).max(1.5);
        for l in lines {
            let n = l.points.len();
            if n < 2 {
                continue;
            }
            let segs = if l.closed { n } else { n - 1 };
            for k in 0..segs {
                let (a, b) = (l.points[k], l.points[(k + 1) % n]);
                if !(a.is_finite() && b.is_finite()) {
                    continue;
                }
                let (qa, qb) = (panel.camera.project(a), panel.camera.project(b));
                let mid = panel.camera.project((a + b) / 2.0);
                let seen = self.visible_in(panel, mid).unwrap_or(false);
                let alpha = if seen { 0.95 } else { 0.25 };
                crate::draw::line(img, [qa[0], qa[1]], [qb[0], qb[1]], width, l.color, alpha);
            }
        }
    }

    fn render_inner(&self, markers: &[Marker], lines: &[Polyline]) -> Result<(Image, Vec<Rect>)> {
        for (index, m) in markers.iter().enumerate() {
            if !m.position.is_finite() {
                return Err(Error::MarkerPosition {
                    index,
                    label: m.label.clone(),
                    position: m.position.to_array(),
                });
            }
        }
        let mut any_hidden = false;
        let mut any_error_line = false;
        let mut label_boxes = Vec::new();
        let mut images = Vec::with_capacity(self.panels.len());
        for (k, panel) in self.panels.iter().enumerate() {
            let mut img = panel.base.clone();
            self.draw_polylines(&mut img, panel, lines);
            let stats = self.draw_markers(&mut img, panel, markers, &mut label_boxes, k);
            any_hidden |= stats.0;
            any_error_line |= stats.1;
            images.push(img);
        }
        let mut row = Image::hstack(&images, self.opts.background);
        let divider = crate::color::mix(self.opts.background, [0, 0, 0], 0.12);
        for k in 1..self.panels.len() {
            let x = (k as u32 * self.opts.width) as i64;
            row.fill_rect(x, 0, x + 1, i64::from(row.height), divider);
        }
        if self.title_height > 0 {
            let mut bar = Image::new(row.width, self.title_height, self.opts.background);
            let size = 1.4 * self.text;
            let title = fit_text(
                self.opts.title.as_deref().unwrap_or(""),
                size,
                f64::from(row.width) - 8.0,
            );
            let title = title.as_str();
            let tw = text_width(title, size);
            let x = (0.5 * (f64::from(row.width) - tw)).max(4.0);
            draw_text(
                &mut bar,
                x,
                0.5 * (f64::from(self.title_height) - size),
                title,
                size,
                [20, 20, 24],
                None,
            );
            row = Image::vstack(&[bar, row], self.opts.background);
        }
        if self.opts.legend {
            let groups = self.legend_groups(markers, any_hidden, any_error_line);
            if let Some(strip) = legend(&groups, row.width, self.text, self.opts.background) {
                row = Image::vstack(&[row, strip], self.opts.background);
            }
        }
        Ok((row, label_boxes))
    }

    /// Draw error lines, markers and labels of one panel. Returns whether a marker was hidden
    /// and whether an error line was drawn.
    fn draw_markers(
        &self,
        img: &mut Image,
        panel: &Panel,
        markers: &[Marker],
        boxes: &mut Vec<Rect>,
        k: usize,
    ) -> (bool, bool) {
        struct Placed {
            index: usize,
            at: [f64; 3],
            visible: bool,
        }
        let mut placed: Vec<Placed> = Vec::new();
        for (index, m) in markers.iter().enumerate() {
            let q = panel.camera.project(m.position);
            if let Some(visible) = self.visible_in(panel, q) {
                placed.push(Placed {
                    index,
                    at: q,
                    visible,
                });
            }
        }
        let shown = |p: &Placed| p.visible || self.opts.occluded != Occluded::Hidden;
        let any_hidden = placed
            .iter()
            .any(|p| !p.visible && self.opts.occluded == Occluded::Hollow);

        // Error lines: every marker to the first marker of another style with its label.
        let mut any_line = false;
        if self.opts.error_lines {
            let mut first: HashMap<&str, usize> = HashMap::new();
            for (i, p) in placed.iter().enumerate() {
                first.entry(markers[p.index].label.as_str()).or_insert(i);
            }
            for p in &placed {
                let m = &markers[p.index];
                let f = &placed[first[m.label.as_str()]];
                if markers[f.index].style != m.style && (shown(p) || shown(f)) {
                    let both = p.visible && f.visible;
                    line(
                        img,
                        [p.at[0], p.at[1]],
                        [f.at[0], f.at[1]],
                        (0.28 * self.radius).max(1.2),
                        ERROR_INK,
                        if both { 0.9 } else { 0.45 },
                    );
                    any_line = true;
                }
            }
        }

        // Markers, far to near.
        let mut order: Vec<&Placed> = placed.iter().filter(|p| shown(p)).collect();
        order.sort_by(|a, b| a.at[2].total_cmp(&b.at[2]).then(a.index.cmp(&b.index)));
        for p in &order {
            let m = &markers[p.index];
            let hollow = !p.visible && self.opts.occluded == Occluded::Hollow;
            draw_marker(
                img,
                [p.at[0], p.at[1]],
                self.radius,
                m.style,
                m.color,
                hollow,
            );
        }

        // Labels: one per label text, on its first labelable marker.
        if self.opts.show_labels {
            let mut seen: HashMap<&str, ()> = HashMap::new();
            let mut reqs = Vec::new();
            let mut whose = Vec::new();
            for p in &placed {
                let m = &markers[p.index];
                if m.label.is_empty() || !(p.visible || (self.opts.label_occluded && shown(p))) {
                    continue;
                }
                if seen.insert(m.label.as_str(), ()).is_some() {
                    continue;
                }
                reqs.push(Request {
                    anchor: [p.at[0], p.at[1]],
                    width: text_width(&m.label, self.text),
                });
                whose.push(p);
            }
            let line_h = (1.3 * self.text).round();
            let spots = layout(
                &reqs,
                panel.body,
                panel.label_area,
                line_h,
                self.text,
                0.9 * self.text,
            );
            for (spot, p) in spots.iter().zip(&whose) {
                let m = &markers[p.index];
                let ink = ink_of(m.color);
                let (ax, ay) = (p.at[0], p.at[1]);
                let (dx, dy) = (spot.attach[0] - ax, spot.attach[1] - ay);
                let len = (dx * dx + dy * dy).sqrt();
                if len > 1.6 * self.radius {
                    let s = [ax + dx / len * self.radius, ay + dy / len * self.radius];
                    line(img, s, spot.attach, 1.1, ink, 0.75);
                }
                draw_text(
                    img,
                    spot.rect.x0,
                    spot.rect.y0,
                    &fit_text(&m.label, self.text, spot.rect.width()),
                    self.text,
                    ink,
                    Some(self.opts.background),
                );
                let dx = (k as u32 * self.opts.width) as f64;
                let dy = f64::from(self.title_height);
                boxes.push(Rect {
                    x0: spot.rect.x0 + dx,
                    y0: spot.rect.y0 + dy,
                    x1: spot.rect.x1 + dx,
                    y1: spot.rect.y1 + dy,
                });
            }
        }
        (any_hidden, any_line)
    }

    fn legend_groups(&self, markers: &[Marker], any_hidden: bool, any_line: bool) -> Vec<Group> {
        let mut groups = Vec::new();
        if !markers.is_empty() {
            let mut items = Vec::new();
            let has = |c: [u8; 3]| markers.iter().any(|m| m.color == c);
            for (side, text) in [
                (Side::Left, "subject's left"),
                (Side::Right, "subject's right"),
                (Side::Mid, "mid-line"),
            ] {
                let c = side_color(side);
                if has(c) {
                    items.push(Item::Marker(MarkerStyle::Dot, c, false, text.into()));
                }
            }
            for (style, name) in &self.opts.marker_sets {
                if markers.iter().any(|m| m.style == *style) {
                    items.push(Item::Marker(*style, [150, 150, 158], false, name.clone()));
                }
            }
            if any_hidden {
                items.push(Item::Marker(
                    MarkerStyle::Dot,
                    [150, 150, 158],
                    true,
                    "hidden behind the body".into(),
                ));
            }
            if any_line {
                items.push(Item::Line(ERROR_INK, "error".into()));
            }
            if !items.is_empty() {
                groups.push(Group {
                    title: "landmarks".into(),
                    items,
                });
            }
        }
        groups.extend(self.coloring_legend.iter().cloned());
        let mut notes = Vec::new();
        if let Some(c) = self.frame_confidence.filter(|&c| c < 0.5) {
            notes.push(Item::Note(format!(
                "orientation guessed with low confidence ({c:.2}): the views may not be what their captions say"
            )));
        }
        if self.opts.captions && !groups.is_empty() {
            notes.push(Item::Note(
                "R/L: subject's right/left, A/P: front/back (anterior/posterior)".into(),
            ));
        }
        if !notes.is_empty() {
            groups.push(Group {
                title: String::new(),
                items: notes,
            });
        }
        groups
    }
}

/// `text`, shortened with `..` when it is wider than `max_width` at `size`.
fn fit_text(text: &str, size: f64, max_width: f64) -> String {
    if text_width(text, size) <= max_width + 1e-9 {
        return text.to_string();
    }
    let fits = ((max_width / (size * crate::font::ADVANCE)).floor() as usize).saturating_sub(2);
    let mut out: String = text.chars().take(fits).collect();
    out.push_str("..");
    out
}

/// The caption centred above the view, flanked by the orientation letters over the body's
/// left and right edges.
fn draw_caption(img: &mut Image, view: &View, frame: &BodyFrame, text: f64, band: f64, body: Rect) {
    let w = f64::from(img.width);
    let y = 0.5 * (band - text) + 0.2 * text;
    let cap = fit_text(&view.caption(), text * 1.1, w - 4.0 * text);
    let cw = text_width(&cap, text * 1.1);
    let cx = 0.5 * w;
    draw_text(
        img,
        cx - 0.5 * cw,
        y - 0.05 * text,
        &cap,
        text * 1.1,
        CAPTION_INK,
        None,
    );
    let (l, r) = view.edge_letters(frame);
    let color = |s: &str| match s {
        "L" => ink_of(LEFT_COLOR),
        "R" => ink_of(RIGHT_COLOR),
        _ => ink_of(MID_COLOR),
    };
    let size = 1.25 * text;
    let lw = text_width(l, size).max(text_width(r, size));
    let pad = 0.8 * text;
    let clear = 0.5 * cw + 2.0 * text;
    let xl = (body.x0 - lw).min(cx - clear - lw).max(pad);
    let xr = body.x1.max(cx + clear).min(w - pad - lw);
    draw_text(img, xl, y - 0.1 * text, l, size, color(l), None);
    draw_text(img, xr, y - 0.1 * text, r, size, color(r), None);
}

#[cfg(test)]
mod tests {
    use super::*;
    use bodymark_mesh::shapes;

    fn ring_markers(n: usize) -> Vec<Marker> {
        LANDMARKS
            .iter()
            .take(n)
            .enumerate()
            .map(|(i, d)| {
                let a = i as f64 * 0.7;
                Marker::new(
                    d.name,
                    DVec3::new(1.3 * a.cos(), 1.3 * a.sin(), 0.3 * (i as f64).sin()),
                )
            })
            .collect()
    }

    fn label_boxes(w: u32, h: u32, markers: &[Marker]) -> (Image, Vec<Rect>) {
        let mesh = shapes::torus(1.0, 0.35, 40, 20);
        let opts = RenderOptions {
            width: w,
            height: h,
            views: vec![View::Front, View::Left, View::Top],
            up: Some(DVec3::Z),
            front: Some(DVec3::NEG_Y),
            title: Some("labels".into()),
            label_occluded: true,
            ..Default::default()
        };
        let r = Renderer::new(&mesh, &Coloring::default(), &opts).unwrap();
        r.render_with_labels(markers).unwrap()
    }

    #[test]
    fn labels_stay_inside_the_picture_and_their_view() {
        // All 44 catalog names in small views: crowded columns.
        let markers = ring_markers(44);
        for (w, h) in [(300, 300), (180, 420), (500, 200), (64, 64)] {
            let (img, boxes) = label_boxes(w, h, &markers);
            assert!(boxes.len() > 3 * 30, "{w}×{h}: only {} labels", boxes.len());
            let pic = Rect {
                x0: 0.0,
                y0: 0.0,
                x1: f64::from(img.width),
                y1: f64::from(img.height),
            };
            for (i, b) in boxes.iter().enumerate() {
                assert!(
                    pic.contains(b),
                    "{w}×{h}: label {i} {b:?} leaves the picture"
                );
                let view = (b.x0 / f64::from(w)) as u32;
                let panel = Rect {
                    x0: f64::from(view * w),
                    y0: 0.0,
                    x1: f64::from((view + 1) * w),
                    y1: pic.y1,
                };
                assert!(panel.contains(b), "{w}×{h}: label {i} straddles two views");
            }
        }
    }

    #[test]
    fn labels_do_not_overlap_when_there_is_room() {
        for (w, h, n) in [(300, 400, 20), (180, 420, 20), (800, 800, 44)] {
            let (_, boxes) = label_boxes(w, h, &ring_markers(n));
            for (i, b) in boxes.iter().enumerate() {
                for (j, c) in boxes.iter().enumerate().skip(i + 1) {
                    assert!(
                        !b.overlaps(c),
                        "{w}×{h}: labels {i} and {j} overlap: {b:?} {c:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn long_text_is_shortened_to_fit() {
        assert_eq!(fit_text("knee_l", 10.0, 100.0), "knee_l");
        let s = fit_text("a_very_long_custom_landmark_name", 10.0, 100.0);
        assert!(s.ends_with("..") && text_width(&s, 10.0) <= 100.0, "{s}");
        assert_eq!(fit_text("abc", 10.0, 1.0), "..");
    }

    #[test]
    fn left_landmarks_are_labelled_on_the_right_in_the_front_view() {
        let mesh = shapes::icosphere(1.0, 3);
        let markers = [
            Marker::new("knee_l", DVec3::new(0.6, -0.8, 0.0)),
            Marker::new("knee_r", DVec3::new(-0.6, -0.8, 0.0)),
        ];
        let opts = RenderOptions {
            width: 400,
            height: 400,
            views: vec![View::Front, View::Back],
            up: Some(DVec3::Z),
            front: Some(DVec3::NEG_Y),
            occluded: Occluded::Shown,
            label_occluded: true,
            ..Default::default()
        };
        let r = Renderer::new(&mesh, &Coloring::default(), &opts).unwrap();
        let (_, boxes) = r.render_with_labels(&markers).unwrap();
        assert_eq!(boxes.len(), 4);
        // Front: knee_l right of the centre, knee_r left; back: the other way round.
        assert!(boxes[0].x0 > 200.0 && boxes[1].x1 < 200.0, "{boxes:?}");
        assert!(boxes[2].x1 < 600.0 && boxes[3].x0 > 600.0, "{boxes:?}");
    }
}
