//! Software-rasterised pictures of meshes, landmarks and body parts.
//!
//! Everything in bodymark that draws a body goes through this crate: `bodymark render`,
//! `detect --render`, `segment --render`, the landmark sheet and report pictures. It is pure
//! Rust (no GPU, no system libraries, no system fonts):
//!
//! * a z-buffered triangle rasteriser with 2×2 supersampling, orthographic views from the
//!   body's own frame ([`View`], [`BodyFrame`]): front (the subject's left on the picture's
//!   right), back, left and right profiles, top, any yaw;
//! * smooth shading in linear light (Lambert key and fill light, ambient, specular, rim),
//!   silhouette outlines, an optional wireframe;
//! * surface colours ([`Coloring`]) from vertex colours, body parts (a fixed palette per part
//!   name, [`part_color`]: cool hues on the subject's left, warm on the right) or a scalar
//!   (viridis-like heat map with a colour bar);
//! * landmark [`Marker`]s coloured by side ([`markers_from_landmarks`]), hollow when hidden
//!   behind the body, labelled in columns beside the body with leader lines that do not
//!   cross; a second set in another [`MarkerStyle`] with error lines;
//! * captions with orientation letters, a title and a legend; PNG output ([`Image`]).
//!
//! **Architecture invariant:** this crate reads nothing; it writes only the PNG it is asked
//! to ([`Image::save_png`]).
//!
//! ```
//! use bodymark_render::{render, Coloring, Marker, RenderOptions, View};
//! use bodymark_mesh::{shapes, DVec3};
//!
//! let mesh = shapes::icosphere(1.0, 3);
//! let markers = [Marker::new("nose_tip", DVec3::new(0.0, -1.0, 0.0))];
//! let opts = RenderOptions {
//!     width: 200,
//!     height: 200,
//!     views: vec![View::Front, View::Left],
//!     up: Some(DVec3::Z),
//!     front: Some(DVec3::NEG_Y),
//!     ..Default::default()
//! };
//! let picture = render(&mesh, &Coloring::default(), &markers, &opts).unwrap();
//! assert_eq!(picture.width, 400);
//! # let dir = tempfile::tempdir().unwrap();
//! picture.save_png(dir.path().join("sphere.png")).unwrap();
//! ```

mod camera;
mod color;
mod coloring;
mod draw;
mod error;
mod font;
mod image;
mod label_layout;
mod legend;
mod markers;
mod rasterizer;
mod renderer;
mod shading;

pub use bodymark_mesh::DVec3;
pub use camera::{parse_axis, BodyFrame, View};
pub use color::{
    heat_color, mix, part_color, side_color, side_of, DEFAULT_SURFACE, LEFT_COLOR, MID_COLOR,
    NO_DATA, RIGHT_COLOR,
};
pub use coloring::Coloring;
pub use error::{Error, Result};
pub use image::Image;
pub use markers::{
    markers_from_landmarks, markers_from_landmarks_styled, Marker, MarkerStyle, Occluded,
};
pub use renderer::{Polyline, RenderOptions, Renderer};
pub use shading::Shading;

use bodymark_mesh::Mesh;

/// Draw `mesh` coloured by `coloring` with `markers` on top, in every view of `opts`, side by
/// side in one picture.
///
/// Label columns are reserved only when there are markers to label. For many pictures of
/// one mesh, build a [`Renderer`] once instead.
///
/// # Errors
/// As [`Renderer::new`] and [`Renderer::render`]: an empty or invalid mesh, a colouring of
/// the wrong length, unusable options or a marker with a non-finite position.
pub fn render(
    mesh: &Mesh,
    coloring: &Coloring,
    markers: &[Marker],
    opts: &RenderOptions,
) -> Result<Image> {
    let labels = opts.show_labels && markers.iter().any(|m| !m.label.is_empty());
    let opts = RenderOptions {
        show_labels: labels,
        ..opts.clone()
    };
    Renderer::new(mesh, coloring, &opts)?.render(markers)
}
