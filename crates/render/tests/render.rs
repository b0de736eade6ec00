//! Pixel facts about rendered analytic shapes.

use bodymark_mesh::{shapes, DVec3, Mesh};
use bodymark_render::{
    part_color, render, Coloring, Error, Image, Marker, MarkerStyle, Occluded, RenderOptions,
    Renderer, Shading, View,
};

const BG: [u8; 3] = [255, 255, 255];

/// Z up, facing −Y (so the subject's left is +X), no captions or legend: the picture is
/// exactly the views.
fn opts(size: u32, views: Vec<View>) -> RenderOptions {
    RenderOptions {
        width: size,
        height: size,
        views,
        up: Some(DVec3::Z),
        front: Some(DVec3::NEG_Y),
        background: BG,
        captions: false,
        legend: false,
        ..Default::default()
    }
}

fn count(img: &Image, pred: impl Fn([u8; 3]) -> bool) -> usize {
    img.rgb
        .chunks(3)
        .filter(|p| pred([p[0], p[1], p[2]]))
        .count()
}

#[test]
fn sphere_silhouette_area_is_pi_r_squared() {
    let mesh = shapes::icosphere(1.0, 5);
    for ss in [1, 2] {
        let o = RenderOptions {
            supersample: ss,
            outline: false,
            show_labels: false,
            ..opts(300, vec![View::Front])
        };
        let r = Renderer::new(&mesh, &Coloring::Flat([90, 90, 90]), &o).unwrap();
        let c = r.project(0, DVec3::ZERO).unwrap();
        let e = r.project(0, DVec3::X).unwrap();
        let radius = e[0] - c[0];
        assert!(
            radius > 100.0,
            "the sphere should fill the view: r = {radius}"
        );
        let img = r.render(&[]).unwrap();
        let covered = count(&img, |p| p != BG) as f64;
        let expected = std::f64::consts::PI * radius * radius;
        let rel = (covered - expected).abs() / expected;
        assert!(
            rel < 0.015,
            "ss {ss}: {covered} pixels vs π r² = {expected:.0} ({rel:.4})"
        );
    }
}

#[test]
fn brightest_pixel_faces_the_light() {
    let mesh = shapes::icosphere(1.0, 5);
    let light = DVec3::new(-0.45, 0.55, 0.70).normalize();
    let o = RenderOptions {
        shading: Shading {
            light: light.to_array(),
            ambient: 0.0,
            diffuse: 0.9,
            fill: 0.0,
            specular: 0.0,
            rim: 0.0,
            ..Default::default()
        },
        outline: false,
        background: [0, 0, 0],
        ..opts(300, vec![View::Front])
    };
    let r = Renderer::new(&mesh, &Coloring::Flat([255, 255, 255]), &o).unwrap();
    let img = r.render(&[]).unwrap();
    let lum = |x: u32, y: u32| img.pixel(x, y).iter().map(|&v| u32::from(v)).sum::<u32>();
    let max = (0..img.height)
        .flat_map(|y| (0..img.width).map(move |x| (x, y)))
        .map(|(x, y)| lum(x, y))
        .max()
        .unwrap();
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0.0);
    for y in 0..img.height {
        for x in 0..img.width {
            if lum(x, y) >= max.saturating_sub(3) {
                sx += f64::from(x) + 0.5;
                sy += f64::from(y) + 0.5;
                n += 1.0;
            }
        }
    }
    let (bx, by) = (sx / n, sy / n);
    // The point of the sphere whose normal is the light direction; in camera space x = right
    // (+X), y = up (+Z), z = towards the viewer (−Y).
    let world = DVec3::new(light.x, -light.z, light.y);
    let want = r.project(0, world).unwrap();
    let radius = r.project(0, DVec3::X).unwrap()[0] - r.project(0, DVec3::ZERO).unwrap()[0];
    let err = ((bx - want[0]).powi(2) + (by - want[1]).powi(2)).sqrt();
    assert!(
        err < 0.04 * radius,
        "brightest at ({bx:.1}, {by:.1}), expected ({:.1}, {:.1})",
        want[0],
        want[1]
    );
    // And it is upper left of the centre, as the light is.
    let c = r.project(0, DVec3::ZERO).unwrap();
    assert!(bx < c[0] && by < c[1]);
}

#[test]
fn marker_colour_is_at_its_projected_pixel() {
    let mesh = shapes::icosphere(1.0, 4);
    let color = [10, 200, 30];
    let p = DVec3::new(0.3, -1.0, 0.2).normalize();
    let markers = [Marker {
        label: "nose_tip".into(),
        position: p,
        color,
        style: MarkerStyle::Dot,
    }];
    let o = opts(300, vec![View::Front, View::Left]);
    let r = Renderer::new(&mesh, &Coloring::default(), &o).unwrap();
    let img = r.render(&markers).unwrap();
    for view in 0..2 {
        let q = r.project(view, p).unwrap();
        assert_eq!(r.is_visible(view, p), Some(true));
        assert_eq!(
            img.pixel(q[0] as u32, q[1] as u32),
            color,
            "view {view} at {q:?}"
        );
    }
    // Drawn through the one-off function too, with the same result at that pixel.
    let one = render(&mesh, &Coloring::default(), &markers, &o).unwrap();
    let q = r.project(0, p).unwrap();
    assert_eq!(one.pixel(q[0] as u32, q[1] as u32), color);
}

#[test]
fn occluded_marker_is_hollow_or_hidden() {
    let mesh = shapes::icosphere(1.0, 4);
    let color = [10, 200, 30];
    let back = DVec3::new(0.0, 1.0, 0.0);
    let markers = [Marker {
        label: "neck_back".into(),
        position: back,
        color,
        style: MarkerStyle::Dot,
    }];
    let near = |p: [u8; 3]| {
        p.iter()
            .zip(color)
            .all(|(&a, b)| (i32::from(a) - i32::from(b)).abs() < 12)
    };
    let base = RenderOptions {
        marker_radius: Some(8.0),
        ..opts(300, vec![View::Front, View::Back])
    };
    let r = Renderer::new(&mesh, &Coloring::default(), &base).unwrap();
    assert_eq!(r.is_visible(0, back), Some(false));
    assert_eq!(r.is_visible(1, back), Some(true));
    let img = r.render(&markers).unwrap();
    let q = r.project(0, back).unwrap();
    let centre = img.pixel(q[0] as u32, q[1] as u32);
    assert!(
        !near(centre),
        "a hidden marker's centre shows the surface, got {centre:?}"
    );
    // Its ring is there: marker colour within the radius around the centre, in the front view.
    let ring = (0..300u32)
        .flat_map(|y| (0..300u32).map(move |x| (x, y)))
        .filter(|&(x, y)| near(img.pixel(x, y)))
        .filter(|&(x, y)| {
            ((f64::from(x) - q[0]).powi(2) + (f64::from(y) - q[1]).powi(2)).sqrt() < 10.0
        })
        .count();
    assert!(ring >= 8, "hollow ring pixels: {ring}");
    // In the back view it is a filled dot.
    let qb = r.project(1, back).unwrap();
    assert_eq!(img.pixel(qb[0] as u32, qb[1] as u32), color);

    let hidden = RenderOptions {
        occluded: Occluded::Hidden,
        ..base.clone()
    };
    let img = render(&mesh, &Coloring::default(), &markers, &hidden).unwrap();
    let front_half = (0..300u32).flat_map(|y| (0..300u32).map(move |x| (x, y)));
    assert_eq!(
        front_half.filter(|&(x, y)| near(img.pixel(x, y))).count(),
        0,
        "hidden means not drawn"
    );
}

/// A sphere with a smaller sphere on the subject's left (+X) and a nose in front (−Y).
fn asymmetric() -> (Mesh, Vec<[u8; 3]>) {
    let mut m = shapes::icosphere(1.0, 3);
    let mut colors = vec![[200, 200, 200]; m.vertex_count()];
    for (center, radius, color) in [
        (DVec3::new(1.3, 0.0, 0.0), 0.4, [0, 0, 255]),
        (DVec3::new(0.0, -1.1, 0.0), 0.3, [255, 0, 0]),
    ] {
        let mut s = shapes::icosphere(radius, 3);
        for p in &mut s.positions {
            *p += center;
        }
        let base = m.vertex_count() as u32;
        m.positions.extend(s.positions);
        m.faces.extend(
            s.faces
                .iter()
                .map(|f| [f[0] + base, f[1] + base, f[2] + base]),
        );
        colors.resize(m.vertex_count(), color);
    }
    (m, colors)
}

fn mean_x(img: &Image, pred: impl Fn([u8; 3]) -> bool) -> f64 {
    let (mut s, mut n) = (0.0, 0.0);
    for y in 0..img.height {
        for x in 0..img.width {
            if pred(img.pixel(x, y)) {
                s += f64::from(x);
                n += 1.0;
            }
        }
    }
    assert!(n > 50.0, "too few matching pixels ({n})");
    s / n
}

#[test]
fn front_view_puts_the_subjects_left_on_the_right() {
    let (mesh, colors) = asymmetric();
    let blue = |p: [u8; 3]| p[2] > 150 && p[0] < 80 && p[1] < 80;
    let red = |p: [u8; 3]| p[0] > 120 && p[1] < 60 && p[2] < 60;
    let w = 200.0;
    let front = render(
        &mesh,
        &Coloring::Vertex(colors.clone()),
        &[],
        &opts(200, vec![View::Front]),
    )
    .unwrap();
    assert!(
        mean_x(&front, blue) > 0.6 * w,
        "subject's left (+X) on the picture's right"
    );
    let back = render(
        &mesh,
        &Coloring::Vertex(colors.clone()),
        &[],
        &opts(200, vec![View::Back]),
    )
    .unwrap();
    assert!(
        mean_x(&back, blue) < 0.4 * w,
        "from behind, the subject's left is on the left"
    );
    // Left profile: the subject faces the picture's left, so the nose is left of the centre.
    let left = render(
        &mesh,
        &Coloring::Vertex(colors.clone()),
        &[],
        &opts(200, vec![View::Left]),
    )
    .unwrap();
    assert!(
        mean_x(&left, red) < 0.4 * w,
        "left profile faces the picture's left"
    );
    let right = render(
        &mesh,
        &Coloring::Vertex(colors),
        &[],
        &opts(200, vec![View::Right]),
    )
    .unwrap();
    assert!(mean_x(&right, red) > 0.6 * w);
    // The same with a Y-up mesh and the frame given by the caller.
    let mut yup = mesh.clone();
    for p in &mut yup.positions {
        *p = DVec3::new(p.x, p.z, -p.y); // up +Z → +Y, front −Y → +Z
    }
    let o = RenderOptions {
        up: Some(DVec3::Y),
        front: Some(DVec3::Z),
        ..opts(200, vec![View::Front])
    };
    let (_, colors) = asymmetric();
    let img = render(&yup, &Coloring::Vertex(colors), &[], &o).unwrap();
    assert!(mean_x(&img, blue) > 0.6 * w);
}

#[test]
fn part_colours_follow_the_labels() {
    let mesh = shapes::icosphere(1.0, 4);
    let labels: Vec<i32> = mesh
        .positions
        .iter()
        .map(|p| if p.x > 0.0 { 0 } else { 1 })
        .collect();
    let names = vec!["hand_l".to_string(), "hand_r".to_string()];
    let o = RenderOptions {
        outline: false,
        ..opts(200, vec![View::Front])
    };
    let img = render(&mesh, &Coloring::Parts { labels, names }, &[], &o).unwrap();
    // Hue test: the right half of the picture (subject's left) is dominated by hand_l's hue.
    let (l, r) = (part_color("hand_l"), part_color("hand_r"));
    let like = |p: [u8; 3], c: [u8; 3]| {
        let (sp, sc) = (
            p.iter().map(|&v| f64::from(v)).sum::<f64>().max(1.0),
            c.iter().map(|&v| f64::from(v)).sum::<f64>(),
        );
        (0..3).all(|k| (f64::from(p[k]) / sp - f64::from(c[k]) / sc).abs() < 0.06)
    };
    assert!(mean_x(&img, |p| like(p, l)) > 120.0);
    assert!(mean_x(&img, |p| like(p, r)) < 80.0);
}

#[test]
fn scalar_heat_map_runs_from_dark_to_light() {
    let mesh = shapes::icosphere(1.0, 4);
    let values: Vec<f64> = mesh.positions.iter().map(|p| p.z).collect();
    let o = RenderOptions {
        shading: Shading {
            ambient: 1.0,
            diffuse: 0.0,
            fill: 0.0,
            specular: 0.0,
            rim: 0.0,
            ..Default::default()
        },
        legend: true,
        ..opts(200, vec![View::Front])
    };
    let coloring = Coloring::Scalar {
        values,
        range: None,
        label: "height".into(),
    };
    let r = Renderer::new(&mesh, &coloring, &o).unwrap();
    let img = r.render(&[]).unwrap();
    assert!(img.height > 200, "the colour bar adds a legend strip");
    let top = r.project(0, DVec3::new(0.0, -0.3, 0.95)).unwrap();
    let bottom = r.project(0, DVec3::new(0.0, -0.3, -0.95)).unwrap();
    let (t, b) = (
        img.pixel(top[0] as u32, top[1] as u32),
        img.pixel(bottom[0] as u32, bottom[1] as u32),
    );
    // Viridis: yellow at the top (high red+green), violet at the bottom.
    assert!(t[1] > 180 && t[0] > 150, "top {t:?}");
    assert!(b[1] < 80 && b[2] > b[1], "bottom {b:?}");
}

#[test]
fn same_input_gives_identical_bytes() {
    let (mesh, colors) = asymmetric();
    let markers = vec![
        Marker::new("hand_l", DVec3::new(1.7, 0.0, 0.0)),
        Marker::new("nose_tip", DVec3::new(0.0, -1.4, 0.0)),
        Marker {
            style: MarkerStyle::Diamond,
            ..Marker::new("nose_tip", DVec3::new(0.1, -1.35, 0.1))
        },
    ];
    let o = RenderOptions {
        title: Some("determinism".into()),
        captions: true,
        legend: true,
        views: vec![View::Front, View::Left, View::Yaw(30.0)],
        ..opts(160, vec![])
    };
    let a = render(&mesh, &Coloring::Vertex(colors.clone()), &markers, &o)
        .unwrap()
        .to_png()
        .unwrap();
    let b = render(&mesh, &Coloring::Vertex(colors), &markers, &o)
        .unwrap()
        .to_png()
        .unwrap();
    assert_eq!(a, b);
}

#[test]
fn renderer_reuse_matches_the_one_off_function() {
    let mesh = shapes::torus(1.0, 0.3, 48, 24);
    let o = opts(150, vec![View::Front, View::Top]);
    let r = Renderer::new(&mesh, &Coloring::default(), &o).unwrap();
    assert_eq!(r.views(), vec![View::Front, View::Top]);
    let m1 = [Marker::new("a_l", DVec3::new(1.3, 0.0, 0.0))];
    let m2 = [Marker::new("b_r", DVec3::new(-1.3, 0.0, 0.0))];
    let first = r.render(&m1).unwrap();
    let _ = r.render(&m2).unwrap();
    assert_eq!(
        first,
        r.render(&m1).unwrap(),
        "rendering markers does not change the renderer"
    );
    assert_eq!(first, render(&mesh, &Coloring::default(), &m1, &o).unwrap());
}

#[test]
fn layout_sizes() {
    let mesh = shapes::icosphere(1.0, 2);
    let o = RenderOptions {
        title: Some("title".into()),
        ..opts(120, vec![View::Front, View::Back, View::Top])
    };
    let img = render(&mesh, &Coloring::default(), &[], &o).unwrap();
    assert_eq!(img.width, 360);
    assert!(img.height > 120, "a title adds a bar");
    let plain = render(
        &mesh,
        &Coloring::default(),
        &[],
        &opts(120, vec![View::Front]),
    )
    .unwrap();
    assert_eq!((plain.width, plain.height), (120, 120));
    assert_eq!(plain.rgb.len(), 3 * 120 * 120);
}

#[test]
fn wireframe_and_outline_change_the_picture() {
    let mesh = shapes::icosphere(1.0, 2);
    let base = RenderOptions {
        outline: false,
        ..opts(150, vec![View::Front])
    };
    let plain = render(&mesh, &Coloring::default(), &[], &base).unwrap();
    let wire = render(
        &mesh,
        &Coloring::default(),
        &[],
        &RenderOptions {
            wireframe: true,
            ..base.clone()
        },
    )
    .unwrap();
    let outlined = render(
        &mesh,
        &Coloring::default(),
        &[],
        &RenderOptions {
            outline: true,
            ..base.clone()
        },
    )
    .unwrap();
    let darker = |a: &Image, b: &Image| a.rgb.iter().zip(&b.rgb).filter(|(x, y)| x < y).count();
    assert!(
        darker(&wire, &plain) > 1000,
        "wireframe darkens edge pixels"
    );
    assert!(
        darker(&outlined, &plain) > 300,
        "outline darkens the silhouette"
    );
}

#[test]
fn bad_input_gives_clear_errors() {
    let mesh = shapes::icosphere(1.0, 1);
    let o = opts(100, vec![View::Front]);
    let e = render(&Mesh::default(), &Coloring::default(), &[], &o).unwrap_err();
    assert!(matches!(e, Error::EmptyMesh(_)), "{e}");
    let e = render(&mesh, &Coloring::Vertex(vec![[0; 3]; 5]), &[], &o).unwrap_err();
    assert!(
        e.to_string().contains("5 entries") && e.to_string().contains("42 vertices"),
        "{e}"
    );
    let e = render(
        &mesh,
        &Coloring::Scalar {
            values: vec![1.0; 41],
            range: None,
            label: String::new(),
        },
        &[],
        &o,
    )
    .unwrap_err();
    assert!(matches!(e, Error::ColoringLength { len: 41, .. }), "{e}");
    let bad = [Marker::new("knee_l", DVec3::new(f64::NAN, 0.0, 0.0))];
    let e = render(&mesh, &Coloring::default(), &bad, &o).unwrap_err();
    assert!(e.to_string().contains("marker 0 ('knee_l')"), "{e}");
    for broken in [
        RenderOptions {
            width: 0,
            ..o.clone()
        },
        RenderOptions {
            views: vec![],
            ..o.clone()
        },
        RenderOptions {
            supersample: 9,
            ..o.clone()
        },
        RenderOptions {
            up: Some(DVec3::Z),
            front: Some(DVec3::Z),
            ..o.clone()
        },
        RenderOptions {
            marker_radius: Some(-1.0),
            ..o.clone()
        },
        RenderOptions {
            views: vec![View::Yaw(f64::NAN)],
            ..o.clone()
        },
    ] {
        let e = render(&mesh, &Coloring::default(), &[], &broken).unwrap_err();
        assert!(matches!(e, Error::Option { .. }), "{e}");
    }
    let mut invalid = mesh.clone();
    invalid.faces.push([0, 1, 999]);
    let e = render(&invalid, &Coloring::default(), &[], &o).unwrap_err();
    assert!(e.to_string().contains("999"), "{e}");
    let flat = Mesh::new(vec![DVec3::ZERO; 3], vec![[0, 1, 2]]).unwrap();
    assert!(matches!(
        render(&flat, &Coloring::default(), &[], &o).unwrap_err(),
        Error::EmptyMesh(_)
    ));
}
