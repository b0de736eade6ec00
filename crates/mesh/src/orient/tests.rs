//! Guesses on a crude analytic body (ellipsoids for head, torso, arms, legs and feet) in
//! every orientation and unit, and on shapes that are not bodies.

use super::*;
use crate::shapes;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A 1.7 m standing body, up +z, front +x, left +y, as separate ellipsoids.
pub(crate) fn stick_body() -> Mesh {
    let parts: [(DVec3, DVec3); 10] = [
        (DVec3::new(0.0, 0.0, 1.6), DVec3::new(0.09, 0.08, 0.1)), // head
        (DVec3::new(0.0, 0.0, 1.47), DVec3::new(0.05, 0.05, 0.07)), // neck
        (DVec3::new(0.0, 0.0, 1.15), DVec3::new(0.12, 0.19, 0.3)), // torso
        (DVec3::new(0.0, 0.25, 1.1), DVec3::new(0.045, 0.045, 0.33)), // left arm
        (DVec3::new(0.0, -0.25, 1.1), DVec3::new(0.045, 0.045, 0.33)), // right arm
        (DVec3::new(0.0, 0.1, 0.5), DVec3::new(0.07, 0.07, 0.43)), // left leg
        (DVec3::new(0.0, -0.1, 0.5), DVec3::new(0.07, 0.07, 0.43)), // right leg
        (DVec3::new(0.07, 0.1, 0.035), DVec3::new(0.13, 0.05, 0.035)), // left foot
        (DVec3::new(0.07, -0.1, 0.035), DVec3::new(0.13, 0.05, 0.035)), // right foot
        (DVec3::new(0.0, 0.0, 0.93), DVec3::new(0.11, 0.17, 0.1)), // hips
    ];
    let mut m = Mesh::default();
    for (c, r) in parts {
        let s = shapes::uv_sphere(1.0, 12, 24);
        let base = m.positions.len() as u32;
        m.positions.extend(s.positions.iter().map(|p| c + *p * r));
        m.faces.extend(s.faces.iter().map(|f| f.map(|v| v + base)));
    }
    m
}

fn random_rotation(rng: &mut ChaCha8Rng) -> DMat3 {
    let axis = DVec3::new(
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
    )
    .normalize();
    DMat3::from_axis_angle(axis, rng.random_range(0.0..std::f64::consts::TAU))
}

#[test]
fn eigen_decomposition_of_symmetric_3x3() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for _ in 0..200 {
        let r = random_rotation(&mut rng);
        let d = DVec3::new(
            rng.random_range(0.0..5.0),
            rng.random_range(0.0..5.0),
            rng.random_range(-1.0..1.0),
        );
        let m = r * DMat3::from_diagonal(d) * r.transpose();
        let (vals, vecs) = sym_eigen3(m);
        let mut expect = d.to_array();
        expect.sort_by(|a, b| b.total_cmp(a));
        for k in 0..3 {
            assert!(
                (vals[k] - expect[k]).abs() < 1e-10,
                "{vals:?} vs {expect:?}"
            );
            assert!((m * vecs[k] - vecs[k] * vals[k]).length() < 1e-9);
        }
    }
}

#[test]
fn body_up_front_and_units_in_any_orientation() {
    let body = stick_body();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for trial in 0..30 {
        let r = if trial == 0 {
            DMat3::IDENTITY
        } else {
            random_rotation(&mut rng)
        };
        let mut m = body.clone();
        m.transform(r, DVec3::new(3.0, -2.0, 0.5));
        let up = guess_up(&m);
        assert!(
            up.axis.dot(r * DVec3::Z) > 0.98,
            "trial {trial}: up {} ({}), true {}",
            up.axis,
            up.reason,
            r * DVec3::Z
        );
        assert!(up.confidence > 0.6, "{up:?}");
        // Snapping (within 5°) can add up for up and front.
        let front = guess_front(&m, up.axis);
        assert!(
            front.axis.dot(r * DVec3::X) > 0.9,
            "trial {trial}: front {} ({})",
            front.axis,
            front.reason
        );
        assert!(front.axis.dot(up.axis).abs() < 1e-9);
        assert!(front.confidence > 0.5, "{front:?}");
        let frame = guess_frame(&m);
        assert!(frame.left.dot(r * DVec3::Y) > 0.9);
    }
    // Upside down and facing back: still found.
    let mut m = body.clone();
    m.transform(DMat3::from_rotation_y(std::f64::consts::PI), DVec3::ZERO);
    assert!(guess_up(&m).axis.dot(DVec3::NEG_Z) > 0.999);
    assert!(guess_front(&m, DVec3::NEG_Z).axis.dot(DVec3::NEG_X) > 0.999);
    // Axis-aligned input snaps exactly.
    assert_eq!(guess_up(&body).axis, DVec3::Z);
    assert_eq!(guess_front(&body, DVec3::Z).axis, DVec3::X);
}

#[test]
fn units_from_stature() {
    let body = stick_body();
    for (scale, units) in [
        (1.0, Units::Metres),
        (100.0, Units::Centimetres),
        (1000.0, Units::Millimetres),
        (1.0 / 0.0254, Units::Inches),
    ] {
        let mut m = body.clone();
        m.scale(scale);
        let g = guess_units(&m, DVec3::Z);
        assert_eq!(g.units, units, "scale {scale}: {}", g.reason);
        assert!(g.confidence > 0.6, "{g:?}");
        assert!((g.height - 1.705 * scale).abs() < 0.01 * scale);
    }
    // A child of 1.1 m in millimetres is still millimetres.
    let mut m = body.clone();
    m.scale(1100.0 / 1.705);
    assert_eq!(guess_units(&m, DVec3::Z).units, Units::Millimetres);
    // Implausible sizes: unknown.
    let mut m = body;
    m.scale(1e-5);
    let g = guess_units(&m, DVec3::Z);
    assert_eq!((g.units, g.confidence), (Units::Unknown, 0.0));
}

#[test]
fn confident_units_only_from_a_confident_guess() {
    let mut body = stick_body();
    body.scale(1000.0);
    assert_eq!(confident_units(&body), Ok(Units::Millimetres));
    body.scale(1e-8);
    assert_eq!(confident_units(&body), Err(Units::Unknown));
    let tri = Mesh::new(
        vec![DVec3::ZERO, DVec3::X * 0.3, DVec3::Z * 1.7],
        vec![[0, 1, 2]],
    )
    .unwrap();
    assert!(confident_units(&tri).is_err());
}

#[test]
fn non_bodies_get_low_confidence_and_no_panic() {
    let sphere = shapes::icosphere(1.0, 3);
    let up = guess_up(&sphere);
    assert!(up.confidence < 0.2, "{up:?}");
    assert!((up.axis.length() - 1.0).abs() < 1e-12);
    let empty = Mesh::default();
    assert_eq!(guess_up(&empty).confidence, 0.0);
    assert_eq!(guess_front(&empty, DVec3::Z).confidence, 0.0);
    assert_eq!(guess_units(&empty, DVec3::Z).units, Units::Unknown);
    // Zero-area mesh: falls back to vertices.
    let flat = Mesh::new(vec![DVec3::ZERO, DVec3::X, DVec3::X * 2.0], vec![[0, 1, 2]]).unwrap();
    assert!(guess_up(&flat).axis.dot(DVec3::X).abs() > 0.99);
    let _ = guess_frame(&flat);
}

#[test]
fn a_single_triangle_or_a_tiny_mesh_has_unknown_units() {
    // A 1.7-unit triangle used to come out as metres with confidence 1.00.
    let tri = Mesh::new(
        vec![
            DVec3::ZERO,
            DVec3::new(0.3, 0.0, 0.0),
            DVec3::new(0.0, 0.0, 1.7),
        ],
        vec![[0, 1, 2]],
    )
    .unwrap();
    let g = guess_units(&tri, DVec3::Z);
    assert_eq!((g.units, g.confidence), (Units::Unknown, 0.0), "{g:?}");
    assert!(g.reason.contains("1 face"), "{}", g.reason);
    assert!(guess_up(&tri).confidence <= 0.1);
    assert!(guess_front(&tri, DVec3::Z).confidence <= 0.1);
    // 80 faces: still too few.
    let small = shapes::icosphere(0.85, 1);
    assert!(small.face_count() < MIN_FACES);
    assert_eq!(guess_units(&small, DVec3::Z).units, Units::Unknown);
}

#[test]
fn a_stray_vertex_or_far_debris_moves_no_guess() {
    let body = stick_body();
    for stray in [
        DVec3::new(0.0, 0.0, 3.0),
        DVec3::new(3.0, 0.0, 0.0),
        DVec3::new(0.0, 0.0, 10_000.0),
    ] {
        let mut m = body.clone();
        m.positions[7] += stray;
        let up = guess_up(&m);
        assert_eq!(up.axis, DVec3::Z, "{stray}: {up:?}");
        let g = guess_units(&m, up.axis);
        assert_eq!(g.units, Units::Metres, "{stray}: {g:?}");
        assert!((g.height - 1.705).abs() < 0.01, "{stray}: {g:?}");
        assert_eq!(guess_front(&m, up.axis).axis, DVec3::X, "{stray}");
    }
    // A small far cluster of triangles 2 m away (a tripod foot, a speck of dust).
    let mut m = body.clone();
    let speck = shapes::icosphere(0.02, 0); // 12 vertices, 0.45 % of them
    let base = m.positions.len() as u32;
    m.positions.extend(
        speck
            .positions
            .iter()
            .map(|p| *p + DVec3::new(0.0, 2.0, 2.5)),
    );
    m.faces
        .extend(speck.faces.iter().map(|f| f.map(|v| v + base)));
    let g = guess_units(&m, DVec3::Z);
    assert_eq!(g.units, Units::Metres, "{g:?}");
    assert!((g.height - 1.705).abs() < 0.01, "{g:?}");
    assert_eq!(guess_up(&m).axis, DVec3::Z);
}
