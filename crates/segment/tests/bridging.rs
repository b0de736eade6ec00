//! A scanner hole round a knee cuts the lower leg off the body. With the pieces bridged back
//! on (`SegmentOptions::bridge_gaps`, the default) the cut-off shank and foot are segmented as
//! shank and foot; segmenting the largest component alone leaves them to take the label of
//! the nearest body surface — the thigh — and the knee is taken for a foot.
//!
//! Needs the body assets (`BODYMARK_ASSETS`, set by `scripts/test.sh`); skips when they are
//! missing.

use bodymark_mesh::Mesh;
use bodymark_segment::{Segmenter, Warning};
use bodymark_synth::{Generator, SynthOptions};

mod common;

/// `PARTS14` indices.
const THIGH_L: i32 = 8;
const SHANK_L: i32 = 10;
const FOOT_L: i32 = 12;
/// `PARTS8` indices.
const SHANK: i32 = 6;
const FOOT: i32 = 7;

/// Remove every face with a vertex on a face that holds both a left-thigh and a left-shank
/// vertex: a gap of about two rings of faces round the left knee.
fn cut_left_knee(mesh: &Mesh, parts14: &[i32]) -> Mesh {
    let mut band = vec![false; mesh.vertex_count()];
    for t in &mesh.faces {
        let has = |l: i32| t.iter().any(|&v| parts14[v as usize] == l);
        if has(THIGH_L) && has(SHANK_L) {
            for &v in t {
                band[v as usize] = true;
            }
        }
    }
    let (cut, kept) = mesh.submesh(|f| !mesh.faces[f].iter().any(|&v| band[v as usize]));
    // Keep the vertex order (and the truth) of the input: `submesh` renumbers, so map back.
    let mut out = mesh.clone();
    out.faces = cut
        .faces
        .iter()
        .map(|t| t.map(|v| kept[v as usize]))
        .collect();
    out
}

#[test]
fn a_lower_leg_cut_off_at_the_knee_is_still_shank_and_foot() {
    let Some(model) = common::body_model() else {
        return;
    };
    let generator = Generator::new(
        &model,
        SynthOptions {
            vertices: Some(5000),
            ..SynthOptions::default()
        },
    );
    let bridged = Segmenter::default_model().expect("embedded model");
    let mut alone = bridged.clone();
    let mut o = alone.options().clone();
    o.bridge_gaps = false;
    alone.set_options(o);
    let (mut with, mut without) = (Vec::new(), Vec::new());
    for index in 0..4 {
        let s = generator.sample(4343, index).expect("sample");
        let mesh = cut_left_knee(&s.mesh, &s.parts14);
        let (_, count) = bodymark_spectral::topology::connected_components(&mesh);
        assert!(count >= 2, "body {index}: the cut left one piece");
        // The vertices of the cut-off lower leg that are still on a face.
        let mut on_face = vec![false; mesh.vertex_count()];
        for t in &mesh.faces {
            for &v in t {
                on_face[v as usize] = true;
            }
        }
        let lower: Vec<usize> = (0..mesh.vertex_count())
            .filter(|&v| on_face[v] && matches!(s.parts14[v], SHANK_L | FOOT_L))
            .collect();
        assert!(
            lower.len() > 100,
            "body {index}: {} lower-leg vertices",
            lower.len()
        );
        let score = |seg: &Segmenter| {
            let r = seg.segment(&mesh).expect("segments");
            let right = lower
                .iter()
                .filter(|&&v| r.parts8[v] == s.parts8[v] && matches!(r.parts8[v], SHANK | FOOT))
                .count();
            (right as f64 / lower.len() as f64, r.warnings)
        };
        let (a, warnings) = score(&bridged);
        let (b, _) = score(&alone);
        eprintln!(
            "body {index} ({}): lower leg right {:.1}% bridged, {:.1}% alone",
            s.meta.pose.family.name(),
            100.0 * a,
            100.0 * b
        );
        assert!(
            warnings.iter().any(|w| matches!(
                w,
                Warning::SeveralComponents { joined, .. } if *joined >= 1
            )),
            "body {index}: no warning of the joined piece: {warnings:?}"
        );
        with.push(a);
        without.push(b);
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    // (Alone, a cut-off leg is right only where the nearest surface happens to be the other
    // shank: 0–98% on these bodies.)
    assert!(
        with.iter().all(|&a| a > 0.9),
        "bridged: lower legs {with:?} labelled right"
    );
    assert!(
        mean(&with) > mean(&without) + 0.2,
        "bridged {with:?} vs largest component alone {without:?}"
    );
}
