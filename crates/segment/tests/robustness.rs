//! The segmenter on inputs that are not bodies, or broken: warnings, never a panic.

use bodymark_mesh::{shapes, DVec3, Mesh};
use bodymark_segment::{Error, Segmenter, Warning};

fn seg() -> Segmenter {
    Segmenter::default_model().expect("the embedded model decodes")
}

#[test]
fn a_sphere_and_a_box_are_not_bodies() {
    let s = seg();
    for mesh in [
        shapes::icosphere(0.3, 4),
        shapes::subdivided_box(DVec3::ZERO, DVec3::new(0.4, 0.3, 1.7), 12),
    ] {
        let r = s.segment(&mesh).unwrap();
        assert_eq!(r.parts14.len(), mesh.vertex_count());
        assert!(
            r.warnings
                .iter()
                .any(|w| matches!(w, Warning::NotABody { .. })),
            "{:?}",
            r.warnings
        );
        assert!(r.confidence.segmentation < 0.2, "{:?}", r.confidence);
        assert!(r.confidence.frame < 0.2, "{:?}", r.confidence);
        // The frame is still a right-handed orthonormal frame.
        let f = r.frame;
        assert!((f.up.cross(f.front) - f.left).length() < 1e-9);
    }
}

#[test]
fn empty_and_degenerate_meshes_are_errors_not_panics() {
    let s = seg();
    let e = s.segment(&Mesh::default()).unwrap_err();
    assert!(matches!(e, Error::BadMesh(_)), "{e}");
    let flat = Mesh::new(vec![DVec3::ZERO, DVec3::X, DVec3::X * 2.0], vec![[0, 1, 2]]).unwrap();
    assert!(s.segment(&flat).is_err());
    let tiny = shapes::icosphere(1.0, 0);
    assert!(s.segment(&tiny).is_err());
}

#[test]
fn the_embedded_model_round_trips() {
    let s = seg();
    let bytes = s.to_bytes();
    let back = Segmenter::from_bytes(&bytes, std::path::Path::new("m.bmseg")).unwrap();
    assert_eq!(back, s);
    let e = Segmenter::from_bytes(b"nonsense", std::path::Path::new("m.bmseg")).unwrap_err();
    assert!(
        e.to_string()
            .contains("m.bmseg: not a bodymark segmentation model"),
        "{e}"
    );
    let e =
        Segmenter::from_bytes(&bytes[..bytes.len() / 2], std::path::Path::new("m")).unwrap_err();
    assert!(e.to_string().contains("corrupt"), "{e}");
}
