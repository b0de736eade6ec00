//! Failure detection on damaged synthetic bodies: a body without feet, a body with one foot
//! turned sideways (feet that disagree) and a body whose legs are joined by a bridge (merged
//! limbs) must each give a clear warning and a lower confidence than the intact body — never a
//! silent answer. (Merged limbs at the label level:
//! `cleanup::tests::a_thigh_touching_two_shanks_is_split`.)
//!
//! Needs the body assets (`BODYMARK_ASSETS`, set by `scripts/test.sh`); skips when they are
//! missing.

use bodymark_mesh::{DMat3, DVec3, Mesh};
use bodymark_segment::{Segmentation, Segmenter, Warning};
use bodymark_synth::{Generator, PoseFamily, SynthOptions, SynthSample};
use std::sync::OnceLock;

mod common;

/// parts14 indices (catalog order).
const FOOT_L: i32 = 12;
/// parts8 index of the foot.
const FOOT: i32 = 7;

fn body() -> Option<&'static SynthSample> {
    static BODY: OnceLock<Option<SynthSample>> = OnceLock::new();
    BODY.get_or_init(|| {
        let model = common::body_model()?;
        let opts = SynthOptions {
            vertices: Some(3000),
            poses: vec![PoseFamily::APose],
            ..SynthOptions::default()
        };
        Some(Generator::new(&model, opts).sample(7, 3).expect("sample"))
    })
    .as_ref()
}

fn segment(mesh: &Mesh) -> Segmentation {
    Segmenter::default_model()
        .expect("embedded model")
        .segment(mesh)
        .expect("segments")
}

fn has(r: &Segmentation, f: impl Fn(&Warning) -> bool) -> bool {
    r.warnings.iter().any(f)
}

/// The mesh without the faces that touch a vertex of `drop`, unused vertices removed.
fn without(mesh: &Mesh, drop: impl Fn(usize) -> bool) -> Mesh {
    let faces: Vec<[u32; 3]> = mesh
        .faces
        .iter()
        .filter(|f| !f.iter().any(|&v| drop(v as usize)))
        .copied()
        .collect();
    let mut map = vec![u32::MAX; mesh.vertex_count()];
    let mut positions = Vec::new();
    for f in &faces {
        for &v in f {
            if map[v as usize] == u32::MAX {
                map[v as usize] = positions.len() as u32;
                positions.push(mesh.positions[v as usize]);
            }
        }
    }
    let faces = faces.iter().map(|f| f.map(|v| map[v as usize])).collect();
    Mesh::new(positions, faces).expect("valid mesh")
}

#[test]
fn the_intact_body_is_confident_and_warning_free() {
    let Some(s) = body() else { return };
    let r = segment(&s.mesh);
    let acc = bodymark_segment::eval::area_accuracy(&s.mesh, &s.parts8, &r.parts8);
    assert!(acc > 0.93, "accuracy {acc}");
    assert!(bodymark_segment::eval::left_right(&s.mesh, &s.parts14, &r.parts14).correct);
    assert!(r.frame.up_error_deg(DVec3::Z) < 5.0);
    assert!(r.frame.front_error_deg(-DVec3::Y) < 10.0);
    assert!(r.confidence.segmentation > 0.6, "{:?}", r.confidence);
    assert!(r.confidence.frame > 0.8, "{:?}", r.confidence);
    assert!(
        !has(&r, |w| matches!(
            w,
            Warning::NoFeet
                | Warning::OneFoot
                | Warning::FeetDisagree { .. }
                | Warning::MergedLimbs { .. }
                | Warning::NotABody { .. }
        )),
        "{:?}",
        r.warnings
    );
}

#[test]
fn a_body_without_feet_is_reported() {
    let Some(s) = body() else { return };
    let intact = segment(&s.mesh);
    let mesh = without(&s.mesh, |v| s.parts8[v] == FOOT);
    let r = segment(&mesh);
    assert!(
        has(&r, |w| matches!(w, Warning::NoFeet | Warning::OneFoot)),
        "{:?}",
        r.warnings
    );
    assert!(
        r.confidence.frame < 0.7 * intact.confidence.frame,
        "{:?} vs intact {:?}",
        r.confidence,
        intact.confidence
    );
}

#[test]
fn a_turned_foot_is_reported() {
    let Some(s) = body() else { return };
    let intact = segment(&s.mesh);
    let ankle = s
        .joints
        .iter()
        .find(|(n, _)| n == "foot.L")
        .map(|j| j.1)
        .expect("left ankle joint");
    // Turn the left foot 100° about the vertical axis through the ankle.
    let rot = DMat3::from_rotation_z(100f64.to_radians());
    let mut mesh = s.mesh.clone();
    for (v, p) in mesh.positions.iter_mut().enumerate() {
        if s.parts14[v] == FOOT_L {
            *p = ankle + rot * (*p - ankle);
        }
    }
    let r = segment(&mesh);
    assert!(
        has(
            &r,
            |w| matches!(w, Warning::FeetDisagree { angle_deg } if *angle_deg > 45.0)
        ),
        "{:?}",
        r.warnings
    );
    assert!(
        r.confidence.frame < 0.7 * intact.confidence.frame,
        "{:?} vs intact {:?}",
        r.confidence,
        intact.confidence
    );
}

#[test]
fn kept_eigenpairs_are_the_working_meshs_and_change_nothing() {
    let Some(s) = body() else { return };
    let mut seg = Segmenter::default_model().expect("embedded model");
    let plain = seg.segment(&s.mesh).expect("segments");
    assert!(plain.working.eigenpairs.is_none());
    let mut o = seg.options().clone();
    o.keep_eigenpairs = 60;
    seg.set_options(o);
    let r = seg.segment(&s.mesh).expect("segments");
    let pairs = r.working.eigenpairs.as_ref().expect("asked for");
    let wm = &r.working.mesh;
    assert_eq!(pairs.len(), 60);
    assert_eq!(pairs.vectors.nrows(), wm.vertex_count());
    assert_eq!(r.working.parts14.len(), wm.vertex_count());
    // The same pairs as the Laplace–Beltrami operator of the working mesh gives by itself.
    let mut lb = bodymark_spectral::LaplaceBeltrami::new(wm);
    let own = lb.eigenpairs(60).expect("eigenpairs");
    for (a, b) in pairs.values.iter().zip(own.values) {
        assert!((a - b).abs() <= 1e-6 * b.max(1e-3), "{a} vs {b}");
    }
    // Features from the first 40 of 60 pairs: the same segmentation.
    let same = r
        .parts14
        .iter()
        .zip(&plain.parts14)
        .filter(|(a, b)| a == b)
        .count();
    assert!(
        same as f64 >= 0.995 * r.parts14.len() as f64,
        "{same} of {} labels agree",
        r.parts14.len()
    );
    assert_eq!(
        r.timings.iter().filter(|t| t.stage == "eigenpairs").count(),
        1
    );
}

/// The body with its two shanks joined by a thin triangular tube between their closest
/// vertices (a scan where the legs touched): one handle.
fn bridged(s: &SynthSample) -> Mesh {
    const SHANK_L: i32 = 10;
    const SHANK_R: i32 = 11;
    let m = &s.mesh;
    let on = |l: i32| -> Vec<usize> {
        (0..m.vertex_count())
            .filter(|&v| s.parts14[v] == l)
            .collect()
    };
    let (left, right) = (on(SHANK_L), on(SHANK_R));
    let (mut a, mut b, mut best) = (0, 0, f64::INFINITY);
    for &i in &left {
        for &j in &right {
            let d = (m.positions[i] - m.positions[j]).length_squared();
            if d < best {
                (a, b, best) = (i, j, d);
            }
        }
    }
    let face_at = |v: usize, l: i32| {
        m.faces
            .iter()
            .position(|t| t.contains(&(v as u32)) && t.iter().all(|&w| s.parts14[w as usize] == l))
            .expect("a face inside the shank")
    };
    let (fa, fb) = (face_at(a, SHANK_L), face_at(b, SHANK_R));
    let (ta, tb) = (m.faces[fa], m.faces[fb]);
    let mut out = m.clone();
    out.faces = m
        .faces
        .iter()
        .enumerate()
        .filter(|(f, _)| *f != fa && *f != fb)
        .map(|(_, t)| *t)
        .collect();
    // Quads between edge a_i → a_{i+1} and b_{-(i+1)} → b_{-i}, oriented like the removed faces.
    let bi = |i: i64| tb[i.rem_euclid(3) as usize];
    for i in 0..3i64 {
        let (a0, a1) = (ta[i as usize], ta[((i + 1) % 3) as usize]);
        let (b1, b0) = (bi(-(i + 1)), bi(-i));
        out.faces.push([a0, a1, b1]);
        out.faces.push([a0, b1, b0]);
    }
    out
}

#[test]
fn legs_joined_by_a_bridge_are_reported() {
    let Some(s) = body() else { return };
    let intact = segment(&s.mesh);
    assert!(!has(&intact, |w| matches!(w, Warning::JoinedLimbs { .. })));
    let m = bridged(s);
    assert_eq!(bodymark_segment::cleanup::handles(&m), Some(1));
    assert_eq!(bodymark_segment::cleanup::handles(&s.mesh), Some(0));
    let r = segment(&m);
    assert!(
        has(&r, |w| matches!(w, Warning::JoinedLimbs { handles: 1, .. })),
        "{:?}",
        r.warnings
    );
    assert!(r.confidence.frame < intact.confidence.frame);
    let text = r
        .warnings
        .iter()
        .map(|w| w.to_string())
        .collect::<Vec<_>>()
        .join(" | ");
    assert!(text.contains("joined"), "{text}");
}
