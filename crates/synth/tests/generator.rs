//! End-to-end samples: determinism, ground truth on the surface, resampling, augmentation.

mod common;

use bodymark_mesh::repair::find_defects;
use bodymark_mesh::topology::Topology;
use bodymark_mesh::{DVec3, Mesh};
use bodymark_synth::{Augment, Generator, PoseFamily, SynthOptions};
use std::collections::HashMap;

fn boundary_edges(m: &Mesh) -> usize {
    let mut e: HashMap<(u32, u32), usize> = HashMap::new();
    for f in &m.faces {
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            *e.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    e.values().filter(|&&c| c == 1).count()
}

fn components(m: &Mesh) -> usize {
    let n = m.vertex_count();
    let mut p: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    for f in &m.faces {
        let a = find(&mut p, f[0] as usize);
        for &v in &f[1..] {
            let b = find(&mut p, v as usize);
            p[b] = a;
        }
    }
    (0..n).filter(|&v| find(&mut p, v) == v).count()
}

fn surface_distance(m: &Mesh, x: DVec3) -> f64 {
    (0..m.face_count())
        .map(|f| {
            let [a, b, c] = m.triangle(f);
            let (q, _) = bodymark_synth::landmark_rules::closest_point_triangle(x, a, b, c);
            (q - x).length()
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn samples_are_deterministic_and_carry_all_ground_truth() {
    let Some(m) = common::model() else { return };
    let gen = Generator::new(m, SynthOptions::default());
    let a = gen.sample(7, 3).unwrap();
    let b = gen.sample(7, 3).unwrap();
    assert_eq!(a.mesh, b.mesh);
    assert_eq!(a.meta, b.meta);
    let c = gen.sample(7, 4).unwrap();
    assert_ne!(a.mesh.positions, c.mesh.positions);
    assert_eq!(a.mesh.vertex_count(), 13348);
    assert_eq!(a.landmarks.len(), 44);
    assert_eq!(components(&a.mesh), 1);
    assert_eq!(boundary_edges(&a.mesh), 0);
    for (name, sp, x) in &a.landmarks {
        assert!((a.mesh.point_at(sp) - *x).length() < 1e-12, "{name}");
    }
    assert_eq!(a.parts14.len(), a.mesh.vertex_count());
    assert!(a.parts14.iter().all(|&l| (0..14).contains(&l)));
    assert!(a.parts8.iter().all(|&l| (0..8).contains(&l)));
    // standing on the floor
    let bb = a.mesh.bounding_box().unwrap();
    assert!(bb.min.z.abs() < 1e-12);
    assert!(a.joints.iter().any(|(n, _)| n == "lowerleg01.L"));
}

#[test]
fn resampled_bodies_have_k_vertices_new_triangulations_and_close_landmarks() {
    let Some(m) = common::model() else { return };
    let base = SynthOptions {
        poses: vec![PoseFamily::Walk, PoseFamily::ArmsRaised],
        ..Default::default()
    };
    let full = Generator::new(m, base.clone());
    let gen = Generator::new(
        m,
        SynthOptions {
            vertices: Some(2048),
            ..base
        },
    );
    let mut errs = Vec::new();
    for i in 0..3 {
        let s = gen.sample(11, i).unwrap();
        let t = full.sample(11, i).unwrap(); // same body and pose, template topology
        assert_eq!(s.meta.phenotype, t.meta.phenotype);
        let n = s.mesh.vertex_count();
        assert!(n.abs_diff(2048) <= 2048 / 50, "{n} vertices");
        assert_eq!(components(&s.mesh), 1);
        assert_eq!(boundary_edges(&s.mesh), 0);
        assert_eq!(s.landmarks.len(), 44);
        assert_eq!(s.parts14.len(), n);
        for ((name, sp, x), (_, _, y)) in s.landmarks.iter().zip(&t.landmarks) {
            assert!((s.mesh.point_at(sp) - *x).length() < 1e-12);
            errs.push(((*x - *y).length(), *name));
        }
        if i > 0 {
            let prev = gen.sample(11, i - 1).unwrap();
            assert_ne!(prev.mesh.faces.len(), 0);
        }
    }
    errs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let median = errs[errs.len() / 2].0;
    let worst = errs.last().unwrap();
    assert!(
        median < 0.005,
        "median landmark shift from resampling {median} m"
    );
    assert!(worst.0 < 0.03, "worst landmark shift {worst:?}");
}

#[test]
fn resampled_bodies_are_clean_closed_manifolds() {
    let Some(m) = common::model() else { return };
    let gen = Generator::new(
        m,
        SynthOptions {
            vertices: Some(2048),
            ..Default::default()
        },
    );
    // ten bodies of two dataset seeds, all pose families: what `bodymark info` checks
    for (seed, i) in (0..5).map(|i| (1, i)).chain((0..5).map(|i| (29, i))) {
        let s = gen.sample(seed, i).unwrap();
        let t = Topology::new(&s.mesh);
        let d = find_defects(&s.mesh, &t);
        let sm = t.summary();
        let what = format!("seed {seed}, sample {i}");
        assert!(d.is_clean(), "{what}: {d:?}");
        assert_eq!(sm.boundary_loops, 0, "{what}: holes");
        assert_eq!(
            sm.non_manifold_edges + sm.non_manifold_vertices,
            0,
            "{what}"
        );
        assert_eq!(sm.components, 1, "{what}: components");
        assert!(t.is_consistently_oriented(), "{what}");
        assert_eq!(sm.euler_characteristic, 2, "{what}: genus");
        assert!(s.mesh.signed_volume() > 0.0, "{what}: outward");
        assert!(s.mesh.vertex_count().abs_diff(2048) <= 2048 / 50, "{what}");
    }
}

#[test]
fn augmentation_keeps_landmarks_on_the_mesh() {
    let Some(m) = common::model() else { return };
    let gen = Generator::new(
        m,
        SynthOptions {
            vertices: Some(3000),
            augment: Augment::parse("noise=2,holes,rotate,units,debris").unwrap(),
            ..Default::default()
        },
    );
    let plain = Generator::new(
        m,
        SynthOptions {
            vertices: Some(3000),
            ..Default::default()
        },
    );
    for i in 0..3 {
        let s = gen.sample(5, i).unwrap();
        let p = plain.sample(5, i).unwrap();
        assert!(
            s.mesh.face_count() < p.mesh.face_count() + 200,
            "holes remove faces"
        );
        assert!(boundary_edges(&s.mesh) > 0, "holes leave boundaries");
        assert!(components(&s.mesh) >= 2, "debris is disconnected");
        let scale = s.units.to_metres().unwrap();
        assert!(s.landmarks.len() + s.meta.hidden_landmarks.len() == 44);
        assert!(
            s.landmarks.len() >= 30,
            "only {} landmarks visible",
            s.landmarks.len()
        );
        for (name, sp, x) in &s.landmarks {
            assert!((s.mesh.point_at(sp) - *x).length() * scale < 1e-9, "{name}");
            // independent check: brute-force distance to the whole surface, in metres
            assert!(
                surface_distance(&s.mesh, *x) * scale < 1e-3,
                "{name} is off the surface"
            );
        }
        // rotation and units preserve distances between landmarks up to the noise
        let d = |v: &[(&str, bodymark_mesh::SurfacePoint, DVec3)], a: &str, b: &str| {
            let f = |n: &str| v.iter().find(|l| l.0 == n).map(|l| l.2);
            Some((f(a)? - f(b)?).length())
        };
        if let (Some(x), Some(y)) = (
            d(&s.landmarks, "knee_l", "knee_r"),
            d(&p.landmarks, "knee_l", "knee_r"),
        ) {
            assert!((x * scale - y).abs() < 0.02, "{} vs {}", x * scale, y);
        }
    }
}

#[test]
fn poses_per_subject_keeps_one_body_in_several_poses() {
    let Some(m) = common::model() else { return };
    let gen = Generator::new(
        m,
        SynthOptions {
            poses_per_subject: 3,
            ..Default::default()
        },
    );
    let (a, b, c) = (
        gen.sample(5, 3).unwrap(),
        gen.sample(5, 5).unwrap(),
        gen.sample(5, 6).unwrap(),
    );
    // samples 3 and 5 are subject 1: one phenotype, one id, other poses
    assert_eq!(a.meta.subject, "s5-000001");
    assert_eq!(a.meta.subject, b.meta.subject);
    assert_eq!(a.meta.phenotype, b.meta.phenotype);
    assert_eq!(a.meta.age_years, b.meta.age_years);
    assert!((a.meta.stature_m - b.meta.stature_m).abs() < 1e-12);
    assert_ne!(a.meta.pose, b.meta.pose);
    // sample 6 is subject 2
    assert_eq!(c.meta.subject, "s5-000002");
    assert_ne!(a.meta.phenotype, c.meta.phenotype);
    // one sample per subject is the default, and the same bodies as before
    let one = Generator::new(m, SynthOptions::default());
    let d = one.sample(5, 1).unwrap();
    assert_eq!(d.meta.subject, "s5-000001");
    assert_eq!(d.meta.phenotype, a.meta.phenotype);
}

/// Whether `x` is inside the closed `mesh`: the parity of a ray's crossings (checked along
/// three directions, majority).
fn inside(mesh: &Mesh, x: DVec3) -> bool {
    let bvh = bodymark_mesh::bvh::Bvh::new(mesh);
    let dirs = [
        DVec3::new(1.0, 0.013, 0.007),
        DVec3::new(-0.011, 1.0, 0.017),
        DVec3::new(0.019, -0.009, 1.0),
    ];
    let odd = dirs
        .iter()
        .filter(|d| bvh.ray_cast_all(x, d.normalize(), 100.0).len() % 2 == 1)
        .count();
    odd >= 2
}

#[test]
fn clothes_cover_the_body_and_a_dress_joins_the_legs() {
    let Some(m) = common::model() else { return };
    let opts = |aug: &str| SynthOptions {
        vertices: Some(8000),
        poses: vec![PoseFamily::APose],
        augment: Augment::parse(aug).unwrap(),
        ..Default::default()
    };
    let bare = Generator::new(m, opts("none")).sample(3, 0).unwrap();
    let dressed = Generator::new(m, opts("clothes=dress"))
        .sample(3, 0)
        .unwrap();
    let s = &dressed;
    assert_eq!(s.meta.clothes.as_deref(), Some("dress"));
    assert_eq!(s.meta.augment, vec!["clothes=dress".to_string()]);
    // one closed surface of about the size asked for, parts on every vertex
    assert_eq!(boundary_edges(&s.mesh), 0);
    assert_eq!(components(&s.mesh), 1);
    let n = s.mesh.vertex_count();
    assert!((7000..=9000).contains(&n), "{n} vertices");
    assert_eq!(s.parts17.len(), n);
    // manifold, without duplicate or degenerate faces (a pinch the simplifier made and the
    // repair split may leave coincident vertices, as scans have)
    let t = Topology::new(&s.mesh);
    let d = find_defects(&s.mesh, &t);
    assert_eq!(
        d.non_manifold_edges + d.non_manifold_vertices + d.duplicate_faces + d.degenerate_faces,
        0,
        "{d:?}"
    );
    assert!(t.is_consistently_oriented());
    assert!(s.mesh.signed_volume() > 0.0, "outward");
    // every landmark on the new surface; the face's bare, the legs' inner side covered
    assert_eq!(s.landmarks.len(), 44);
    assert_eq!(s.meta.garment_depth_mm.len(), 44);
    for (name, sp, x) in &s.landmarks {
        assert!((s.mesh.point_at(sp) - *x).length() < 1e-9, "{name}");
        assert!(
            surface_distance(&s.mesh, *x) < 1e-6,
            "{name} is off the surface"
        );
    }
    let depth = |k: &str| s.meta.garment_depth_mm[k];
    assert!(depth("nose_tip") < 3.0 && depth("head_top") < 3.0);
    assert!(depth("crotch") > 20.0, "crotch {} mm", depth("crotch"));
    assert!(depth("knee_inner_l") > 5.0, "{}", depth("knee_inner_l"));
    // between the thighs: outside the bare body, inside the dress
    let crotch = bare.landmarks.iter().find(|l| l.0 == "crotch").unwrap().2;
    let between = crotch - DVec3::Z * 0.12;
    assert!(!inside(&bare.mesh, between));
    assert!(inside(&s.mesh, between));
    // same body and pose: the same stature within the garment's few millimetres
    let height = |m: &Mesh| m.bounding_box().unwrap().extent().z;
    assert!((height(&s.mesh) - height(&bare.mesh)).abs() < 0.01);
    // deterministic
    let again = Generator::new(m, opts("clothes=dress"))
        .sample(3, 0)
        .unwrap();
    assert_eq!(again.mesh, s.mesh);
}

#[test]
fn loose_clothes_need_a_standing_pose() {
    let Some(m) = common::model() else { return };
    let g = |aug: &str, poses: Vec<PoseFamily>| {
        Generator::new(
            m,
            SynthOptions {
                poses,
                augment: Augment::parse(aug).unwrap(),
                ..Default::default()
            },
        )
        .check()
    };
    let e = g(
        "clothes=skirt",
        vec![PoseFamily::Relaxed, PoseFamily::Sitting],
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("sitting") && e.contains("standing"), "{e}");
    assert!(g("clothes=random", vec![PoseFamily::Kneeling]).is_err());
    assert!(g("clothes=tight", vec![PoseFamily::Sitting]).is_ok());
    assert!(g("clothes=tshirt+trousers", vec![PoseFamily::Walk]).is_ok());
    assert!(Augment::parse("clothes").is_err());
    assert!(Augment::parse("clothes=cape").is_err());
}
