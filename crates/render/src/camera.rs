//! Views, the body frame and the orthographic camera.
//!
//! The **body frame** is three orthonormal world directions: `up` (feet → head), `front` (the
//! way the subject faces) and `left` = `up × front` (the subject's own left). With the common
//! convention up = +Z and front = −Y, the subject's left is +X.

use crate::{Error, Result};
use bodymark_mesh::{orient, DVec3, Mesh};
use std::fmt;
use std::str::FromStr;

/// Which way the camera looks at the body.
///
/// Every view is orthographic with the body's up pointing up in the picture (except
/// [`View::Top`]). In the [`View::Front`] view the camera looks at the subject's face, so the
/// subject's left appears on the **viewer's right**.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum View {
    /// From in front, looking at the face; subject's left on the picture's right.
    Front,
    /// From behind; subject's left on the picture's left.
    Back,
    /// From the subject's left side (the left profile); the subject faces the picture's left.
    Left,
    /// From the subject's right side; the subject faces the picture's right.
    Right,
    /// From above, the subject's front towards the top of the picture.
    Top,
    /// Orbit around the up axis by this many degrees: 0 = front, 90 = left side, 180 = back,
    /// 270 (or −90) = right side.
    Yaw(f64),
}

impl View {
    /// Parse a comma-separated list such as `front,side,back`.
    ///
    /// # Errors
    /// [`Error::UnknownView`] for the first bad entry, or when the list is empty.
    pub fn parse_list(s: &str) -> Result<Vec<View>> {
        let v: Vec<View> = s
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(View::from_str)
            .collect::<Result<_>>()?;
        if v.is_empty() {
            return Err(Error::UnknownView(s.to_string()));
        }
        Ok(v)
    }

    /// The picture caption: `front`, `back`, `left side`, `right side`, `top`, `yaw 30°`.
    pub fn caption(&self) -> String {
        match self {
            View::Front => "front".into(),
            View::Back => "back".into(),
            View::Left => "left side".into(),
            View::Right => "right side".into(),
            View::Top => "top".into(),
            View::Yaw(a) => format!("yaw {}°", trim_number(*a)),
        }
    }

    /// Camera basis in world coordinates: `(right, up, toward)` where `right` and `up` span
    /// the picture (x right, y up) and `toward` points from the subject to the camera.
    /// Right-handed: `right × up = toward`.
    pub fn basis(&self, frame: &BodyFrame) -> (DVec3, DVec3, DVec3) {
        let yaw = |deg: f64| {
            let (s, c) = deg.to_radians().sin_cos();
            let toward = (frame.front * c + frame.left * s).normalize();
            let up = frame.up;
            (up.cross(toward), up, toward)
        };
        match self {
            View::Front => yaw(0.0),
            View::Left => yaw(90.0),
            View::Back => yaw(180.0),
            View::Right => yaw(270.0),
            View::Yaw(a) => yaw(*a),
            View::Top => {
                let toward = frame.up;
                let up = frame.front;
                (up.cross(toward), up, toward)
            }
        }
    }

    /// Orientation letters for the picture's left and right edges: `R`/`L` (subject's right
    /// and left) when the picture's horizontal runs across the body, `A`/`P` (anterior,
    /// posterior) when it runs front to back.
    pub fn edge_letters(&self, frame: &BodyFrame) -> (&'static str, &'static str) {
        let (right, _, _) = self.basis(frame);
        let l = right.dot(frame.left);
        let f = right.dot(frame.front);
        if l.abs() >= f.abs() {
            if l > 0.0 {
                ("R", "L")
            } else {
                ("L", "R")
            }
        } else if f > 0.0 {
            ("P", "A")
        } else {
            ("A", "P")
        }
    }
}

fn trim_number(a: f64) -> String {
    if (a - a.round()).abs() < 1e-9 {
        format!("{}", a.round() as i64)
    } else {
        format!("{a:.1}")
    }
}

impl fmt::Display for View {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            View::Front => f.write_str("front"),
            View::Back => f.write_str("back"),
            View::Left => f.write_str("left"),
            View::Right => f.write_str("right"),
            View::Top => f.write_str("top"),
            View::Yaw(a) => write!(f, "yaw{}", trim_number(*a)),
        }
    }
}

impl FromStr for View {
    type Err = Error;

    /// `front`, `back`, `side` or `left` (the subject's left profile), `right`, `top`, and
    /// `yaw30`, `yaw:30`, `yaw=-45` or a bare angle `30` in degrees. Case-insensitive.
    fn from_str(s: &str) -> Result<View> {
        let t = s.trim().to_ascii_lowercase();
        Ok(match t.as_str() {
            "front" | "f" | "anterior" => View::Front,
            "back" | "b" | "posterior" | "rear" => View::Back,
            "side" | "left" | "l" | "left-side" | "left_side" => View::Left,
            "right" | "r" | "right-side" | "right_side" => View::Right,
            "top" | "above" | "t" => View::Top,
            other => {
                let num = other
                    .strip_prefix("yaw")
                    .map(|r| r.trim_start_matches([':', '=', ' ']))
                    .unwrap_or(other);
                let num = num.trim_end_matches("deg").trim_end_matches('°');
                match num.parse::<f64>() {
                    Ok(a) if a.is_finite() => View::Yaw(a),
                    _ => return Err(Error::UnknownView(s.to_string())),
                }
            }
        })
    }
}

/// The subject's own directions in world coordinates (orthonormal, right-handed:
/// `left = up × front`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyFrame {
    /// Feet → head.
    pub up: DVec3,
    /// The direction the subject faces.
    pub front: DVec3,
    /// The subject's own left, `up × front`.
    pub left: DVec3,
}

impl BodyFrame {
    /// The frame of an `up` and a `front` direction. `front` is made orthogonal to `up`
    /// (Gram–Schmidt); neither needs to be unit length.
    ///
    /// # Errors
    /// [`Error::Option`] when a vector is zero or not finite, or the two are parallel.
    pub fn new(up: DVec3, front: DVec3) -> Result<BodyFrame> {
        if !up.is_finite() || up.length() < 1e-12 {
            return Err(Error::option(
                "up",
                format!("{up:?} is not a usable direction"),
            ));
        }
        if !front.is_finite() || front.length() < 1e-12 {
            return Err(Error::option(
                "front",
                format!("{front:?} is not a usable direction"),
            ));
        }
        let up = up.normalize();
        let f = front - up * front.dot(up);
        if f.length() < 1e-6 * front.length() {
            return Err(Error::option(
                "front",
                "the front direction is parallel to the up direction; pick a horizontal one",
            ));
        }
        let front = f.normalize();
        Ok(BodyFrame {
            up,
            front,
            left: up.cross(front),
        })
    }

    /// The frame to draw `mesh` in: `up` and `front` where given, guessed otherwise with
    /// [`bodymark_mesh::orient::guess_up`] (longest principal axis, signed by the feet/head
    /// asymmetry) and [`bodymark_mesh::orient::guess_front`] (towards the toes).
    ///
    /// # Errors
    /// [`Error::Option`] for unusable `up`/`front` vectors, or a `front` parallel to `up`.
    pub fn for_mesh(mesh: &Mesh, up: Option<DVec3>, front: Option<DVec3>) -> Result<BodyFrame> {
        BodyFrame::for_mesh_with_confidence(mesh, up, front).map(|(f, _)| f)
    }

    /// [`BodyFrame::for_mesh`], also returning the confidence in `[0, 1]` of the guessed
    /// directions (the smaller of the two when both are guessed; `None` when both are given).
    ///
    /// # Errors
    /// As [`BodyFrame::for_mesh`].
    pub fn for_mesh_with_confidence(
        mesh: &Mesh,
        up: Option<DVec3>,
        front: Option<DVec3>,
    ) -> Result<(BodyFrame, Option<f64>)> {
        let mut confidence: Option<f64> = None;
        let mut lower = |c: f64| confidence = Some(confidence.map_or(c, |x| x.min(c)));
        let up = match up {
            Some(u) => u,
            None => {
                let g = orient::guess_up(mesh);
                lower(g.confidence);
                g.axis
            }
        };
        let frame = match front {
            Some(f) => BodyFrame::new(up, f)?,
            None => {
                if !up.is_finite() || up.length() < 1e-12 {
                    return Err(Error::option(
                        "up",
                        format!("{up:?} is not a usable direction"),
                    ));
                }
                let g = orient::guess_front(mesh, up.normalize());
                lower(g.confidence);
                BodyFrame::new(up, g.axis)
                    .or_else(|_| BodyFrame::new(up, up.any_orthonormal_vector()))?
            }
        };
        Ok((frame, confidence))
    }
}

/// Parse an axis: `x`, `+y`, `-z` (case-insensitive) or three comma-separated numbers.
///
/// # Errors
/// [`Error::UnknownAxis`].
pub fn parse_axis(s: &str) -> Result<DVec3> {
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
                .collect::<std::result::Result<_, _>>()
                .map_err(|_| Error::UnknownAxis(s.to_string()))?;
            if parts.len() != 3 || parts.iter().any(|x| !x.is_finite()) {
                return Err(Error::UnknownAxis(s.to_string()));
            }
            let v = DVec3::new(parts[0], parts[1], parts[2]);
            if v.length() < 1e-12 {
                return Err(Error::UnknownAxis(s.to_string()));
            }
            v
        }
    };
    Ok(v)
}

/// An orthographic camera for one view, mapping world points to panel pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Camera {
    pub right: DVec3,
    pub up: DVec3,
    pub toward: DVec3,
    /// World point drawn at `origin`.
    pub center: DVec3,
    /// Pixels per mesh unit (final resolution).
    pub scale: f64,
    /// Panel pixel of `center`.
    pub origin: [f64; 2],
}

impl Camera {
    /// `(x, y)` panel pixel (y down) and depth (larger = nearer the camera, in mesh units).
    #[inline]
    pub fn project(&self, p: DVec3) -> [f64; 3] {
        let d = p - self.center;
        [
            self.origin[0] + d.dot(self.right) * self.scale,
            self.origin[1] - d.dot(self.up) * self.scale,
            d.dot(self.toward),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn z_up() -> BodyFrame {
        BodyFrame::new(DVec3::Z, DVec3::NEG_Y).unwrap()
    }

    #[test]
    fn frame_left_is_up_cross_front() {
        let f = z_up();
        assert!((f.left - DVec3::X).length() < 1e-15);
        let g = BodyFrame::new(DVec3::Y * 3.0, DVec3::new(0.0, 1.0, 2.0)).unwrap();
        assert!((g.front - DVec3::Z).length() < 1e-12);
        assert!((g.left - DVec3::X).length() < 1e-12);
        assert!(BodyFrame::new(DVec3::Z, DVec3::Z * 2.0).is_err());
        assert!(BodyFrame::new(DVec3::ZERO, DVec3::X).is_err());
    }

    #[test]
    fn views_look_where_they_should() {
        let f = z_up();
        // Front: camera on the face side (−Y), subject's left (+X) on the picture's right.
        let (r, u, t) = View::Front.basis(&f);
        assert!((t - DVec3::NEG_Y).length() < 1e-12);
        assert!((r - DVec3::X).length() < 1e-12);
        assert!((u - DVec3::Z).length() < 1e-12);
        // Left profile: camera on +X, the subject's front (−Y) on the picture's left.
        let (r, _, t) = View::Left.basis(&f);
        assert!((t - DVec3::X).length() < 1e-12);
        assert!(r.dot(f.front) < -0.99);
        // Back: subject's left on the picture's left.
        let (r, _, _) = View::Back.basis(&f);
        assert!(r.dot(f.left) < -0.99);
        // Yaw 90 is the left view; every basis is right-handed.
        let a = View::Yaw(90.0).basis(&f);
        let b = View::Left.basis(&f);
        assert!((a.0 - b.0).length() < 1e-12 && (a.2 - b.2).length() < 1e-12);
        for v in [
            View::Front,
            View::Back,
            View::Left,
            View::Right,
            View::Top,
            View::Yaw(33.0),
        ] {
            let (r, u, t) = v.basis(&f);
            assert!((r.cross(u) - t).length() < 1e-12, "{v}");
        }
        assert_eq!(View::Front.edge_letters(&f), ("R", "L"));
        assert_eq!(View::Back.edge_letters(&f), ("L", "R"));
        assert_eq!(View::Left.edge_letters(&f), ("A", "P"));
        assert_eq!(View::Right.edge_letters(&f), ("P", "A"));
        assert_eq!(View::Top.edge_letters(&f), ("L", "R"));
    }

    #[test]
    fn view_and_axis_parsing() {
        assert_eq!("side".parse::<View>().unwrap(), View::Left);
        assert_eq!(" Front ".parse::<View>().unwrap(), View::Front);
        assert_eq!("yaw45".parse::<View>().unwrap(), View::Yaw(45.0));
        assert_eq!("yaw:-30".parse::<View>().unwrap(), View::Yaw(-30.0));
        assert_eq!("120".parse::<View>().unwrap(), View::Yaw(120.0));
        let e = "sideways".parse::<View>().unwrap_err().to_string();
        assert!(e.contains("sideways") && e.contains("front"), "{e}");
        assert_eq!(
            View::parse_list("front,side,back").unwrap(),
            vec![View::Front, View::Left, View::Back]
        );
        assert!(View::parse_list(" , ").is_err());
        for v in [
            View::Front,
            View::Back,
            View::Left,
            View::Right,
            View::Top,
            View::Yaw(12.5),
        ] {
            assert_eq!(v.to_string().parse::<View>().unwrap(), v);
        }
        assert_eq!(parse_axis("-y").unwrap(), DVec3::NEG_Y);
        assert_eq!(parse_axis("Z").unwrap(), DVec3::Z);
        assert_eq!(parse_axis("0, 0.5, 1").unwrap(), DVec3::new(0.0, 0.5, 1.0));
        assert!(parse_axis("w").is_err());
        assert!(parse_axis("0,0,0").is_err());
        assert!(parse_axis("1,2").is_err());
    }

    #[test]
    fn given_axes_win_over_guesses() {
        let m = figure(DVec3::NEG_Y);
        let (f, c) =
            BodyFrame::for_mesh_with_confidence(&m, Some(DVec3::Y), Some(DVec3::X)).unwrap();
        assert_eq!((f.up, f.front, c), (DVec3::Y, DVec3::X, None));
        let (f, c) = BodyFrame::for_mesh_with_confidence(&m, Some(DVec3::NEG_Z), None).unwrap();
        assert_eq!(f.up, DVec3::NEG_Z);
        assert!(f.front.dot(f.up).abs() < 1e-12);
        assert!(c.is_some());
        assert!(BodyFrame::for_mesh(&m, Some(DVec3::Z), Some(DVec3::Z)).is_err());
        assert!(BodyFrame::for_mesh(&m, Some(DVec3::ZERO), None).is_err());
    }

    /// A crude standing figure along `up`: a tall narrow box with a foot reaching towards `toes`.
    fn figure(toes: DVec3) -> Mesh {
        use bodymark_mesh::shapes::subdivided_box;
        let mut m = subdivided_box(DVec3::new(-0.3, -0.1, 0.0), DVec3::new(0.3, 0.1, 1.7), 24);
        let lo = DVec3::new(-0.15, -0.05, 0.0) + toes * 0.02;
        let foot = subdivided_box(
            lo.min(lo + toes * 0.25),
            lo.max(lo + toes * 0.25) + DVec3::new(0.1, 0.1, 0.05),
            2,
        );
        let base = m.positions.len() as u32;
        m.positions.extend(foot.positions);
        m.faces.extend(
            foot.faces
                .iter()
                .map(|f| [f[0] + base, f[1] + base, f[2] + base]),
        );
        m
    }

    #[test]
    fn guessed_front_follows_the_toes() {
        for toes in [DVec3::Y, DVec3::NEG_Y] {
            let (f, c) =
                BodyFrame::for_mesh_with_confidence(&figure(toes), Some(DVec3::Z), None).unwrap();
            assert!(
                f.front.dot(toes) > 0.99,
                "toes {toes:?}: front {:?}",
                f.front
            );
            assert!(c.unwrap() > 0.0);
        }
    }

    #[test]
    fn camera_projects_to_pixels() {
        let f = z_up();
        let (right, up, toward) = View::Front.basis(&f);
        let cam = Camera {
            right,
            up,
            toward,
            center: DVec3::ZERO,
            scale: 100.0,
            origin: [50.0, 60.0],
        };
        let p = cam.project(DVec3::new(0.1, -0.5, 0.2));
        assert!((p[0] - 60.0).abs() < 1e-12);
        assert!((p[1] - 40.0).abs() < 1e-12);
        assert!((p[2] - 0.5).abs() < 1e-12);
    }
}
