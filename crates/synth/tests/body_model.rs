//! Regression tests of the body model against the fixtures the synthetic-body spec lists
//! (SPEC §7.4): anny's `soma/base_body.obj`, the rig's default joint positions, MPFB's T-pose.

mod common;

use bodymark_synth::model::SurfaceOptions;
use bodymark_synth::readers::read_obj;
use bodymark_synth::rig::euler_xyz;
use bodymark_synth::{Phenotype, Skinning};
use glam::{DMat3, DVec3};
use std::collections::HashMap;

#[test]
fn skin_surface_is_closed_manifold_with_the_spec_counts() {
    let Some(m) = common::model() else { return };
    assert_eq!(m.template.len(), 19158);
    assert_eq!(m.skin.vertex_count(), 13348);
    assert_eq!(m.skin.triangles.len(), 26692);
    let mut edges: HashMap<(u32, u32), i32> = HashMap::new();
    for t in &m.skin.triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            // oriented: each directed edge once, its reverse once
            *edges.entry((a, b)).or_default() += 1;
        }
    }
    for (&(a, b), &n) in &edges {
        assert_eq!(n, 1, "directed edge {a}->{b} used {n} times");
        assert_eq!(edges.get(&(b, a)), Some(&1), "edge {a}-{b} is a boundary");
    }
    let mesh = m.skin.mesh(m.skin.pick(&m.template));
    assert!(
        mesh.signed_volume() > 0.02,
        "outward orientation, volume {}",
        mesh.signed_volume()
    );
    let anny = m.surface(SurfaceOptions::ANNY);
    assert_eq!(anny.vertex_count(), 13718);
    // the skin is closed under the mirror map
    for &v in &m.skin.hm08 {
        assert_ne!(m.skin.of_hm08[m.mirror[v as usize] as usize], u32::MAX);
    }
}

#[test]
fn default_body_matches_annys_base_body() {
    let (Some(m), Some(a)) = (common::model(), common::assets()) else {
        return;
    };
    let (rest, active) = m.rest_vertices(&Phenotype::default()).unwrap();
    assert!(active > 0);
    let surf = m.surface(SurfaceOptions::ANNY);
    let ours = surf.pick(&rest);
    let fixture = read_obj(&a.soma_base_body()).unwrap();
    assert_eq!(fixture.positions.len(), ours.len());
    // the fixture is Y-up metres: world = (x, −z, y); it is the rest body minus the root head
    let root = rest[4223];
    let mut max_err: f64 = 0.0;
    for (p, q) in fixture.positions.iter().zip(&ours) {
        let w = DVec3::new(p.x, -p.z, p.y);
        max_err = max_err.max((w - (*q - root)).length());
    }
    assert!(
        max_err < 1e-6,
        "max deviation from base_body.obj {max_err:e} m"
    );
    assert!(
        (root - DVec3::new(0.0, 0.06099, 0.03230)).length() < 2e-5,
        "root {root}"
    );
}

#[test]
fn joint_heads_match_the_rig_default_positions() {
    let Some(m) = common::model() else { return };
    // MPFB's default human: race targets at 0.5/3 each for young male and female
    let c: Vec<f64> = m
        .macro_shapes
        .iter()
        .map(|s| {
            let l = s.label();
            if l.starts_with("race:") && l.ends_with("-young") {
                0.5 / 3.0
            } else {
                0.0
            }
        })
        .collect();
    assert_eq!(c.iter().filter(|&&x| x > 0.0).count(), 6);
    let (rest, _) = m.rest_vertices_with(&c);
    let (heads, _) = m.rig.joints(&rest);
    let mut errs: Vec<f64> = m
        .rig
        .bones
        .iter()
        .zip(&heads)
        .map(|(b, h)| (b.default_head - *h).length())
        .collect();
    errs.sort_by(f64::total_cmp);
    let median = errs[errs.len() / 2];
    assert!(median < 1e-6, "median head error {median:e} m");
    assert!(
        errs[errs.len() * 9 / 10] < 1e-4,
        "90th percentile {:e}",
        errs[errs.len() * 9 / 10]
    );
}

#[test]
fn mpfb_t_pose_makes_the_arms_horizontal() {
    let (Some(m), Some(a)) = (common::model(), common::assets()) else {
        return;
    };
    #[derive(serde::Deserialize)]
    struct PoseFile {
        bone_rotations: HashMap<String, [f64; 3]>,
    }
    let text = std::fs::read_to_string(a.t_pose()).unwrap();
    let pose: PoseFile = serde_json::from_str(&text).unwrap();
    let rest = m.rest_body(&Phenotype::default()).unwrap();
    let mut local = vec![DMat3::IDENTITY; m.rig.len()];
    for (b, r) in &pose.bone_rotations {
        if let Some(j) = m.rig.index(b) {
            local[j] = euler_xyz(r[0], r[1], r[2]);
        }
    }
    let posed = m.pose(&rest, &local, DVec3::ZERO, Skinning::Lbs);
    let identity = m.pose(
        &rest,
        &vec![DMat3::IDENTITY; m.rig.len()],
        DVec3::ZERO,
        Skinning::Lbs,
    );
    for side in ["L", "R"] {
        let s = m.rig.index(&format!("upperarm01.{side}")).unwrap();
        let w = m.rig.index(&format!("wrist.{side}")).unwrap();
        let arm = |p: &bodymark_synth::PosedBody| p.heads[w] - p.heads[s];
        let elev = |d: DVec3| (d.z / d.length()).asin().to_degrees();
        let rest_elev = elev(arm(&identity));
        let t_elev = elev(arm(&posed));
        assert!(
            rest_elev < -30.0,
            "rest is an A-pose: arm {rest_elev}° from horizontal"
        );
        assert!(
            t_elev.abs() < 8.0,
            "T-pose arm {side} at {t_elev}° from horizontal"
        );
        // and the arm points outwards: +X for the left
        let x = arm(&posed).x;
        assert!(if side == "L" { x > 0.0 } else { x < 0.0 });
    }
    // identity pose is exactly the rest pose
    let skin_rest = m.skin.pick(&rest.vertices);
    for (p, q) in identity.skin.iter().zip(&skin_rest) {
        assert!((*p - *q).length() < 1e-12);
    }
}

#[test]
fn proof_bodies_have_the_prototypes_stature_and_volume() {
    let Some(m) = common::model() else { return };
    // SPEC §6: the numpy prototype's three bodies (stature m, volume L)
    let bodies = [
        (
            Phenotype {
                gender: 0.0,
                age: 0.8,
                muscle: 0.65,
                weight: 0.45,
                height: 0.42,
                proportions: 0.3,
                ..Default::default()
            },
            1.809,
            73.7,
        ),
        (
            Phenotype {
                gender: 1.0,
                age: 0.8,
                muscle: 0.3,
                weight: 0.9,
                height: 0.35,
                proportions: 0.5,
                cupsize: 0.8,
                firmness: 0.4,
                ..Default::default()
            },
            1.600,
            64.9,
        ),
        (
            Phenotype {
                gender: 0.4,
                age: 0.33,
                muscle: 0.5,
                weight: 0.3,
                height: 0.5,
                ..Default::default()
            },
            1.417,
            33.5,
        ),
    ];
    for (p, stature, litres) in bodies {
        let (v, _) = m.rest_vertices(&p).unwrap();
        let mesh = m.skin.mesh(m.skin.pick(&v));
        let bb = mesh.bounding_box().unwrap();
        let h = bb.extent().z;
        let vol = mesh.signed_volume() * 1000.0;
        assert!(
            (h - stature).abs() < 0.0015,
            "{p:?}: stature {h} m, want {stature}"
        );
        assert!(
            (vol - litres).abs() < 0.15,
            "{p:?}: volume {vol} L, want {litres}"
        );
    }
}

#[test]
fn parts_are_symmetric_and_anatomical() {
    use bodymark_data::catalog::{parts14_mirror, PARTS17};
    use bodymark_synth::parts::{parts17_labels, to_parts14};
    let Some(m) = common::model() else { return };
    let p17 = parts17_labels(&m.rig, m.skin_weights());
    assert!(p17.iter().all(|&l| l >= 0));
    let p14 = to_parts14(&p17);
    let mut counts = [0usize; 17];
    for &l in &p17 {
        counts[l as usize] += 1;
    }
    assert!(
        counts.iter().all(|&c| c > 50),
        "every part present: {counts:?}"
    );
    let mut asym = 0;
    for (i, &v) in m.skin.hm08.iter().enumerate() {
        let mi = m.skin.of_hm08[m.mirror[v as usize] as usize] as usize;
        if p14[mi] as usize != parts14_mirror(p14[i] as usize) {
            asym += 1;
        }
        // sides: a left part is at x > 0 (subject's left = +X)
        let name = PARTS17[p17[i] as usize];
        let x = m.template[v as usize].x;
        if name.ends_with("_l") {
            assert!(x > -0.01, "{name} vertex {v} at x = {x}");
        }
    }
    assert!(
        asym <= 10,
        "{asym} vertices whose mirror has a different part"
    );
    // the head part holds the top of the head, the feet the lowest vertices
    let top = (0..p17.len())
        .max_by(|&a, &b| {
            m.template[m.skin.hm08[a] as usize]
                .z
                .total_cmp(&m.template[m.skin.hm08[b] as usize].z)
        })
        .unwrap();
    assert_eq!(PARTS17[p17[top] as usize], "head");
}
