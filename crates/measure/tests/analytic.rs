//! Closed-form checks of the measuring geometry (issue 15's acceptance: volume and area within
//! 0.5%, girths within 0.5 mm): circular and elliptic cylinders cut straight and tilted, a
//! sphere, a spheroid and a torus.

use bodymark_measure::section::Plane;
use bodymark_measure::{girth, volume};
use bodymark_mesh::{shapes, DVec3, Mesh};
use std::f64::consts::PI;

/// Ramanujan's second approximation of an ellipse's perimeter (relative error ~ h⁵/2¹⁷·…,
/// below 1e-9 for the eccentricities used here).
fn ellipse_perimeter(a: f64, b: f64) -> f64 {
    let h = ((a - b) / (a + b)).powi(2);
    PI * (a + b) * (1.0 + 3.0 * h / (10.0 + (4.0 - 3.0 * h).sqrt()))
}

/// A closed elliptic cylinder of semi-axes `a` (x), `b` (y) from z = 0 to `len`, `seg`
/// segments around and `rings` along, capped by fans.
fn cylinder(a: f64, b: f64, len: f64, seg: usize, rings: usize) -> Mesh {
    let mut p = Vec::new();
    let mut f = Vec::new();
    for r in 0..=rings {
        let z = len * r as f64 / rings as f64;
        for k in 0..seg {
            let t = 2.0 * PI * k as f64 / seg as f64;
            p.push(DVec3::new(a * t.cos(), b * t.sin(), z));
        }
    }
    for r in 0..rings {
        for k in 0..seg {
            let (i, j) = ((r * seg + k) as u32, (r * seg + (k + 1) % seg) as u32);
            let (i2, j2) = (i + seg as u32, j + seg as u32);
            f.push([i, j, j2]);
            f.push([i, j2, i2]);
        }
    }
    let bottom = p.len() as u32;
    p.push(DVec3::ZERO);
    let top = p.len() as u32;
    p.push(DVec3::new(0.0, 0.0, len));
    let last = (rings * seg) as u32;
    for k in 0..seg as u32 {
        let kn = (k + 1) % seg as u32;
        f.push([bottom, kn, k]);
        f.push([top, last + k, last + kn]);
    }
    Mesh::new(p, f).unwrap()
}

#[test]
fn girths_of_cylinders_straight_and_tilted_are_within_half_a_millimetre() {
    // a thigh-sized circular cylinder (radius 90 mm) and a waist-sized elliptic one
    for (a, b) in [(90.0, 90.0), (160.0, 110.0)] {
        let m = cylinder(a, b, 600.0, 720, 30);
        let all = |_| true;
        let anchor = DVec3::new(0.0, 0.0, 300.0);
        let straight = girth(
            &m.positions,
            &m.faces,
            all,
            &Plane::new(anchor, DVec3::Z).unwrap(),
            anchor,
            1e4,
        )
        .unwrap();
        let exact = ellipse_perimeter(a, b);
        assert!(
            (straight.length - exact).abs() < 0.5,
            "{a}x{b}: {} vs {exact}",
            straight.length
        );
        assert!(straight.bridged < 1e-9, "a closed loop bridges nothing");
        // tilted by 25° about y: the section is an ellipse with the x semi-axis a / cos 25°
        let th = 25f64.to_radians();
        let n = DVec3::new(th.sin(), 0.0, th.cos());
        let tilted = girth(
            &m.positions,
            &m.faces,
            all,
            &Plane::new(anchor, n).unwrap(),
            anchor,
            1e4,
        )
        .unwrap();
        let exact = ellipse_perimeter(a / th.cos(), b);
        assert!(
            (tilted.length - exact).abs() < 0.5,
            "{a}x{b} tilted: {} vs {exact}",
            tilted.length
        );
        // every tape corner lies in its plane
        assert!(tilted
            .corners
            .iter()
            .all(|c| (*c - anchor).dot(n).abs() < 1e-9));
    }
}

#[test]
fn a_tape_bridges_hollows_and_gaps_like_a_real_one() {
    // two separate cylinders side by side (two thighs): the tape around both is the convex
    // hull — two half circles and two straight bridges
    let r = 80.0;
    let gap = 40.0;
    let mut a = cylinder(r, r, 400.0, 720, 8);
    let b = cylinder(r, r, 400.0, 720, 8);
    let off = a.positions.len() as u32;
    a.positions.extend(
        b.positions
            .iter()
            .map(|p| *p + DVec3::new(0.0, 2.0 * r + gap, 0.0)),
    );
    a.faces.extend(b.faces.iter().map(|t| t.map(|v| v + off)));
    let anchor = DVec3::new(0.0, r + gap / 2.0, 200.0);
    let t = girth(
        &a.positions,
        &a.faces,
        |_| true,
        &Plane::new(anchor, DVec3::Z).unwrap(),
        anchor,
        1e4,
    )
    .unwrap();
    let exact = 2.0 * PI * r + 2.0 * (2.0 * r + gap);
    assert!((t.length - exact).abs() < 0.5, "{} vs {exact}", t.length);
    assert!(
        (t.bridged - 2.0 * (2.0 * r + gap)).abs() < 1.0,
        "{}",
        t.bridged
    );
    // with a radius that only reaches the first, the tape goes round one
    let one = girth(
        &a.positions,
        &a.faces,
        |_| true,
        &Plane::new(DVec3::new(0.0, 0.0, 200.0), DVec3::Z).unwrap(),
        DVec3::new(0.0, 0.0, 200.0),
        r + 1.0,
    )
    .unwrap();
    assert!((one.length - 2.0 * PI * r).abs() < 0.5);
    // and a face filter picks one as well
    let nf = a.faces.len() / 2;
    let other = girth(
        &a.positions,
        &a.faces,
        |f| f >= nf,
        &Plane::new(anchor, DVec3::Z).unwrap(),
        anchor,
        1e4,
    )
    .unwrap();
    assert!((other.length - 2.0 * PI * r).abs() < 0.5);
}

/// A sphere of radius `r` stretched along z by `s` (a spheroid with semi-axes r, r, r·s).
fn spheroid(r: f64, s: f64) -> Mesh {
    let mut m = shapes::icosphere(r, 7);
    for p in &mut m.positions {
        p.z *= s;
    }
    m
}

#[test]
fn volume_and_area_of_sphere_spheroid_and_torus_are_within_half_a_percent() {
    // sphere
    let r = 120.0;
    let m = spheroid(r, 1.0);
    let v = volume::signed_volume(&m.positions, &m.faces);
    assert!(
        (v / (4.0 / 3.0 * PI * r.powi(3)) - 1.0).abs() < 0.005,
        "sphere volume {v}"
    );
    assert!((m.area() / (4.0 * PI * r * r) - 1.0).abs() < 0.005);
    // prolate spheroid (a head): a = b = r, c = 1.3 r; area in closed form
    let c = 1.3 * r;
    let m = spheroid(r, 1.3);
    let v = volume::signed_volume(&m.positions, &m.faces);
    assert!(
        (v / (4.0 / 3.0 * PI * r * r * c) - 1.0).abs() < 0.005,
        "spheroid volume {v}"
    );
    let e = (1.0 - r * r / (c * c)).sqrt();
    let area = 2.0 * PI * r * r * (1.0 + c / (r * e) * e.asin());
    assert!(
        (m.area() / area - 1.0).abs() < 0.005,
        "{} vs {area}",
        m.area()
    );
    // torus
    let (big, small) = (300.0, 60.0);
    let t = shapes::torus(big, small, 400, 160);
    let v = volume::signed_volume(&t.positions, &t.faces);
    assert!(
        (v / (2.0 * PI * PI * big * small * small) - 1.0).abs() < 0.005,
        "torus volume {v}"
    );
    assert!((t.area() / (4.0 * PI * PI * big * small) - 1.0).abs() < 0.005);
    // a circular cylinder, split in two labelled halves: the halves are closed by caps and add up
    let cyl = cylinder(100.0, 100.0, 500.0, 720, 50);
    let lab: Vec<i32> = cyl
        .faces
        .iter()
        .map(|f| {
            let z: f64 = f.iter().map(|&v| cyl.positions[v as usize].z).sum::<f64>() / 3.0;
            i32::from(z > 200.0)
        })
        .collect();
    let parts = volume::part_volumes(&cyl.positions, &cyl.faces, &lab, 2);
    let whole = volume::signed_volume(&cyl.positions, &cyl.faces);
    let exact = PI * 100.0 * 100.0 * 500.0;
    assert!((whole / exact - 1.0).abs() < 0.005);
    assert!((parts[0] + parts[1] - whole).abs() < 1e-6 * whole);
    assert!(
        (parts[0] / (PI * 1e4 * 200.0) - 1.0).abs() < 0.005,
        "{}",
        parts[0]
    );
}

/// The faces of `m` without those whose centroid lies between the heights `z` and in front
/// of `x` (a hole in the front of the wall).
fn cut_wall(m: &Mesh, z: (f64, f64), x: f64) -> Vec<[u32; 3]> {
    m.faces
        .iter()
        .copied()
        .filter(|t| {
            let c = t.iter().map(|&v| m.positions[v as usize]).sum::<DVec3>() / 3.0;
            !(c.z > z.0 && c.z < z.1 && c.x > x)
        })
        .collect()
}

/// A torso-labelled elliptic cylinder (a = 150, b = 100 mm, 1 m tall) with the front of its
/// wall cut away between 450 and 550 mm, measured at the bust (nipples at 500 mm): alone, the
/// tape spans the hole (a chord for an arc, short of the ellipse); with the uncut cylinder as
/// the support, the tape goes over the support's faces in the hole and is the ellipse's
/// perimeter again.
#[test]
fn a_support_under_a_hole_gives_the_tape_its_missing_arc() {
    use bodymark_measure::{measure, BodyInput, InputLandmark, MeasureOptions, Support};
    let (a, b) = (150.0, 100.0);
    let full = cylinder(a, b, 1000.0, 96, 50);
    let cut = cut_wall(&full, (450.0, 550.0), 0.5 * a);
    assert!(cut.len() < full.faces.len() - 20);
    let holed = Mesh::new(full.positions.clone(), cut).unwrap();
    let parts = vec![1i32; full.vertex_count()];
    let lms: Vec<InputLandmark> = ["nipple_l", "nipple_r"]
        .iter()
        .zip([1.0, -1.0])
        .map(|(n, s)| InputLandmark {
            name: n.to_string(),
            position: DVec3::new(0.0, s * b, 500.0),
            confidence: 1.0,
        })
        .collect();
    let bust = |support: Option<Support>| {
        let input = BodyInput {
            mesh: &holed,
            mm_per_unit: 1.0,
            up: DVec3::Z,
            front: DVec3::X,
            parts14: &parts,
            landmarks: &lms,
            support,
        };
        let opts = MeasureOptions {
            only: Some(vec!["bust_girth".into()]),
            ..Default::default()
        };
        measure(&input, &opts)
            .unwrap()
            .get("bust_girth")
            .unwrap()
            .value
    };
    let exact = ellipse_perimeter(a, b);
    let alone = bust(None);
    let supported = bust(Some(Support {
        mesh: &full,
        parts14: &parts,
    }));
    assert!(alone < exact - 5.0, "alone {alone}, ellipse {exact}");
    assert!(
        (supported - exact).abs() < 0.5,
        "supported {supported}, ellipse {exact}"
    );
    // a support whose labels do not fit it is refused
    let bad = BodyInput {
        mesh: &holed,
        mm_per_unit: 1.0,
        up: DVec3::Z,
        front: DVec3::X,
        parts14: &parts,
        landmarks: &lms,
        support: Some(Support {
            mesh: &full,
            parts14: &parts[1..],
        }),
    };
    let err = measure(&bad, &MeasureOptions::default()).unwrap_err();
    assert!(err.to_string().contains("support"), "{err}");
}

/// The compound deformed cylinder model (paper 004 §3.3, §3.5): an elliptic cylinder and a
/// sphere, each one segment, give their closed-form volumes to 0.5% by cheese wedges and by
/// the B-spline rings; a hole in the cylinder's wall is bridged along the rays' columns (the
/// volume of the whole to 0.2%, the interpolated share reported), while the angular
/// interpolation alone cuts inside the wall.
#[test]
fn deformed_cylinders_give_the_volume_of_a_cylinder_and_a_sphere_even_with_a_hole() {
    use bodymark_measure::cylinders::{fit_cylinders, CylinderOptions};
    let opts = CylinderOptions::default();
    let (a, b, len) = (150.0, 100.0, 600.0);
    let cyl = cylinder(a, b, len, 96, 60);
    let exact = PI * a * b * len;
    let torso = [("torso", &[1][..])];
    let labels = vec![1; cyl.faces.len()];
    let m = fit_cylinders(&cyl.positions, &cyl.faces, &labels, &torso, DVec3::Z, &opts);
    assert_eq!(m.len(), 1);
    let c = &m[0];
    assert!(c.axis.z > 0.99, "axis {:?}", c.axis);
    for (what, v) in [("wedges", c.volume()), ("b-spline", c.bspline_volume())] {
        assert!((v - exact).abs() < 0.005 * exact, "{what}: {v} vs {exact}");
    }
    // the wedges and the model's own mesh agree
    let mesh = c.to_mesh();
    let mv = volume::signed_volume(&mesh.positions, &mesh.faces);
    assert!(
        (mv - c.volume()).abs() < 0.01 * c.volume(),
        "{mv} vs {}",
        c.volume()
    );

    let holed = cut_wall(&cyl, (250.0, 350.0), 0.7 * a);
    let labels = vec![1; holed.len()];
    let h = &fit_cylinders(&cyl.positions, &holed, &labels, &torso, DVec3::Z, &opts)[0];
    assert!(h.filled_share > 0.01, "filled {}", h.filled_share);
    assert!(
        (h.volume() - c.volume()).abs() < 0.002 * c.volume(),
        "holed {} vs whole {}",
        h.volume(),
        c.volume()
    );
    // without the column fill, the ring's interpolation in angle runs inside the wall there
    let ring_only = CylinderOptions {
        column_reach_mm: 0.0,
        ..opts
    };
    let r = &fit_cylinders(
        &cyl.positions,
        &holed,
        &labels,
        &torso,
        DVec3::Z,
        &ring_only,
    )[0];
    assert!(
        r.volume() < c.volume() - 0.005 * exact && r.volume() > 0.95 * exact,
        "ring-only {} vs whole {}",
        r.volume(),
        c.volume()
    );

    let r = 120.0;
    let sphere = spheroid(r, 1.0);
    let labels = vec![0; sphere.faces.len()];
    let s = &fit_cylinders(
        &sphere.positions,
        &sphere.faces,
        &labels,
        &[("head", &[0][..])],
        DVec3::Z,
        &opts,
    )[0];
    let exact = 4.0 / 3.0 * PI * r.powi(3);
    for (what, v) in [("wedges", s.volume()), ("b-spline", s.bspline_volume())] {
        assert!(
            (v - exact).abs() < 0.005 * exact,
            "sphere {what}: {v} vs {exact}"
        );
    }
}
