//! The generated corpus of broken meshes: each defect gives the documented repair or error.

use super::*;
use crate::shapes;

/// Output vertices sit where their input vertices were; output faces use the positions of
/// their input faces (possibly reordered or reversed), up to the merge distance.
fn check_maps(input: &Mesh, out: &Mesh, r: &RepairReport) {
    assert_eq!(r.vertex_map.len(), out.vertex_count());
    assert_eq!(r.face_map.len(), out.face_count());
    for (v, &o) in r.vertex_map.iter().enumerate() {
        assert_eq!(out.positions[v], input.positions[o as usize]);
    }
    let tol = r.merge_distance;
    for (f, &o) in r.face_map.iter().enumerate() {
        let a = out.triangle(f);
        let b = input.triangle(o as usize);
        for p in a {
            assert!(
                b.iter().any(|q| q.distance(p) <= tol),
                "face {f} (input {o}): {a:?} vs {b:?}"
            );
        }
    }
    assert_eq!(r.output_vertices, out.vertex_count());
    assert_eq!(r.output_faces, out.face_count());
}

fn run(m: &Mesh) -> (Mesh, RepairReport) {
    let (out, r) = repair(m.clone(), &RepairOptions::default()).unwrap();
    check_maps(m, &out, &r);
    out.validate().unwrap();
    (out, r)
}

/// Idempotence: repairing a repaired mesh changes nothing.
fn assert_stable(m: &Mesh) {
    let (again, r) = repair(m.clone(), &RepairOptions::default()).unwrap();
    assert!(!r.changed(), "second repair changed: {:?}", r.lines());
    assert_eq!(&again, m);
}

#[test]
fn clean_mesh_is_unchanged() {
    let m = shapes::icosphere(1.0, 3);
    let (out, r) = run(&m);
    assert!(!r.changed());
    assert!(r.lines().is_empty());
    assert_eq!(out, m);
    assert!(r.closed);
    assert_eq!((r.boundary_loops, r.output_components), (0, 1));
}

#[test]
fn unwelded_triangle_soup_is_welded() {
    let m = shapes::icosphere(1.0, 2);
    let soup = Mesh {
        positions: m
            .faces
            .iter()
            .flat_map(|f| f.map(|v| m.positions[v as usize]))
            .collect(),
        faces: (0..m.face_count() as u32)
            .map(|f| [3 * f, 3 * f + 1, 3 * f + 2])
            .collect(),
        ..Default::default()
    };
    let (out, r) = run(&soup);
    assert_eq!(r.vertices_merged, 3 * m.face_count() - m.vertex_count());
    assert_eq!(r.unreferenced_vertices_removed, r.vertices_merged);
    assert_eq!(out.vertex_count(), m.vertex_count());
    assert!(r.closed && Topology::new(&out).is_manifold());
    // Near-coincident copies (within the tolerance) merge too; farther ones do not.
    let mut near = soup.clone();
    near.positions[0] += DVec3::splat(1e-8);
    assert_eq!(run(&near).1.vertices_merged, r.vertices_merged);
    let mut far = soup;
    far.positions[0] += DVec3::splat(1e-3);
    assert_eq!(run(&far).1.vertices_merged, r.vertices_merged - 1);
    assert_stable(&out);
}

/// Brute-force reference for the merge: clusters of the "closer than `d`" graph, each
/// mapped to its lowest index (O(V²), for small meshes only).
fn brute_force_clusters(p: &[DVec3], d: f64) -> Vec<u32> {
    let mut target: Vec<u32> = (0..p.len() as u32).collect();
    loop {
        let mut changed = false;
        for i in 0..p.len() {
            for j in 0..p.len() {
                if p[i].distance_squared(p[j]) <= d * d && target[j] < target[i] {
                    target[i] = target[j];
                    changed = true;
                }
            }
        }
        if !changed {
            return target;
        }
    }
}

#[test]
fn flat_axis_aligned_soup_merges_like_brute_force() {
    // A grid in the plane x = 0 (every x identical, rows and columns aligned: the worst case
    // for a sweep along one axis), made into a soup with jittered copies, plus one chain of
    // three points each within the tolerance of the next (one cluster, not two).
    let g = shapes::grid(12, 9, 1.0, 1.0);
    let mut soup = Mesh {
        positions: g
            .faces
            .iter()
            .enumerate()
            .flat_map(|(f, t)| {
                t.map(|v| {
                    let q = g.positions[v as usize];
                    // Tiny jitter below the merge distance on some corners.
                    let j = if f % 3 == 0 { 1e-9 } else { 0.0 };
                    DVec3::new(0.0, q.x + j, q.y)
                })
            })
            .collect(),
        faces: (0..g.face_count() as u32)
            .map(|f| [3 * f, 3 * f + 1, 3 * f + 2])
            .collect(),
        ..Default::default()
    };
    let diag = soup.bounding_box().unwrap().diagonal();
    let tol = 1e-6 * diag;
    let base = soup.positions.len() as u32;
    let far = DVec3::new(0.0, 5.0, 5.0);
    soup.positions
        .extend([far, far + DVec3::Y * 0.9 * tol, far + DVec3::Y * 1.8 * tol]);
    soup.positions.push(far + DVec3::Z * 0.3);
    soup.faces.push([base, base + 3, base + 1]);
    soup.faces.push([base + 2, base + 3, base]);
    let want = brute_force_clusters(&soup.positions, tol);
    let mut w = Work {
        mesh: soup.clone(),
        vertex_map: Vec::new(),
        face_map: Vec::new(),
        flipped: Vec::new(),
    };
    let merged = merge_vertices(&mut w, tol);
    let expect_merged = want
        .iter()
        .enumerate()
        .filter(|(v, &t)| t as usize != *v)
        .count();
    assert_eq!(merged, expect_merged);
    for (f, (a, b)) in w.mesh.faces.iter().zip(&soup.faces).enumerate() {
        assert_eq!(*a, b.map(|v| want[v as usize]), "face {f}");
    }
    // The chain is one cluster although its ends are 1.8 tolerances apart.
    assert_eq!(want[base as usize + 2], base);
    // Exact merge only: the jittered copies stay apart.
    let mut w0 = Work {
        mesh: soup.clone(),
        vertex_map: Vec::new(),
        face_map: Vec::new(),
        flipped: Vec::new(),
    };
    assert!(merge_vertices(&mut w0, 0.0) < merged);
    let (out, r) = run(&soup);
    assert_eq!(r.vertices_merged, merged);
    assert!(Topology::new(&out).is_manifold());
}

#[test]
fn random_cloud_merges_like_brute_force_in_every_direction() {
    // 400 points in a unit cube, merge distance comparable to their spacing: pairs across
    // cell boundaries in all 26 directions, chains, and crowded cells.
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let positions: Vec<DVec3> = (0..400)
        .map(|_| DVec3::new(next(), next(), next()))
        .collect();
    for d in [0.02, 0.05, 0.11] {
        let want = brute_force_clusters(&positions, d);
        let faces: Vec<[u32; 3]> = (0..398u32).map(|i| [i, i + 1, i + 2]).collect();
        let mut w = Work {
            mesh: Mesh {
                positions: positions.clone(),
                faces: faces.clone(),
                ..Default::default()
            },
            vertex_map: Vec::new(),
            face_map: Vec::new(),
            flipped: Vec::new(),
        };
        let merged = merge_vertices(&mut w, d);
        let expect = want
            .iter()
            .enumerate()
            .filter(|(v, &t)| t as usize != *v)
            .count();
        assert!(expect > 0, "d = {d}: the case must merge something");
        assert_eq!(merged, expect, "d = {d}");
        for (a, b) in w.mesh.faces.iter().zip(&faces) {
            assert_eq!(*a, b.map(|v| want[v as usize]), "d = {d}");
        }
    }
}

#[test]
fn invalid_input_is_an_error() {
    let mut m = shapes::icosphere(1.0, 1);
    m.positions[7].y = f64::NAN;
    let e = repair(m, &RepairOptions::default()).unwrap_err();
    assert!(matches!(e, Error::NonFinite { vertex: 7, .. }), "{e}");
    let mut m = shapes::icosphere(1.0, 1);
    m.faces[3][1] = 1000;
    let e = repair(m, &RepairOptions::default()).unwrap_err();
    assert!(
        e.to_string().contains("face 3 refers to vertex 1000"),
        "{e}"
    );
    // Every face degenerate: nothing left.
    let m = Mesh::new(
        vec![DVec3::ZERO, DVec3::X, DVec3::Y],
        vec![[0, 0, 1], [1, 2, 2]],
    )
    .unwrap();
    assert!(matches!(
        repair(m, &RepairOptions::default()),
        Err(Error::Empty(_))
    ));
}

#[test]
fn degenerate_and_duplicate_faces_are_dropped() {
    let mut m = shapes::icosphere(1.0, 2);
    let n = m.vertex_count() as u32;
    m.faces.push([0, 0, 1]); // repeated corner
                             // Collinear corners: a new vertex at the midpoint of an edge, face (a, mid, b).
    let [a, b, _] = m.faces[0];
    m.positions
        .push((m.positions[a as usize] + m.positions[b as usize]) * 0.5);
    m.faces.push([a, n, b]);
    let f5 = m.faces[5];
    m.faces.push(f5); // exact duplicate
    m.faces.push([f5[0], f5[2], f5[1]]); // reversed duplicate
    let d = find_defects(&m, &Topology::new(&m));
    assert_eq!(
        (
            d.degenerate_faces,
            d.zero_area_faces,
            d.duplicate_faces,
            d.isolated_vertices
        ),
        (1, 1, 2, 0)
    );
    let (out, r) = run(&m);
    assert!(find_defects(&out, &Topology::new(&out)).is_clean());
    assert_eq!(r.degenerate_faces_removed, 1);
    assert_eq!(r.zero_area_faces_removed, 1);
    assert_eq!(r.duplicate_faces_removed, 2);
    assert_eq!(r.unreferenced_vertices_removed, 1);
    assert_eq!(out.face_count(), 320);
    assert!(r.closed);
    assert_stable(&out);
}

#[test]
fn non_manifold_fan_edge_is_split() {
    // A closed sphere with a fin: an extra triangle on one of its edges.
    let mut m = shapes::icosphere(1.0, 2);
    let [a, b, _] = m.faces[0];
    m.positions.push(DVec3::splat(3.0));
    let tip = (m.positions.len() - 1) as u32;
    m.faces.push([a, b, tip]);
    // And a "book" of three triangles on one free edge, away from the sphere.
    let base = m.positions.len() as u32;
    m.positions.extend([
        DVec3::new(5.0, 0.0, 0.0),
        DVec3::new(5.0, 0.0, 1.0),
        DVec3::new(6.0, 0.0, 0.0),
        DVec3::new(5.0, 1.0, 0.0),
        DVec3::new(4.0, 0.0, 0.0),
    ]);
    for k in 2..5 {
        m.faces.push([base, base + 1, base + k]);
    }
    let before = Topology::new(&m);
    assert_eq!(before.non_manifold_edges().len(), 2);
    // The fin's tip stands 20× its base edge off the sphere (a spike) and the book is far
    // debris: both outlier steps are off here, to see the split alone.
    let opts = RepairOptions {
        min_component_area: 0.0,
        relocate_spikes: false,
        remove_far_components: false,
        ..Default::default()
    };
    let (out, r) = repair(m.clone(), &opts).unwrap();
    check_maps(&m, &out, &r);
    assert_eq!(r.non_manifold_edges, 2);
    let after = Topology::new(&out);
    assert!(after.is_manifold(), "{:?}", after.summary());
    // The fin gets its own copies of a and b (2); the book's three pages become separate
    // triangles (2 copies at each of the 2 spine vertices).
    assert_eq!(r.vertices_split, 2 + 4);
    // The sphere stays closed; the fin is a separate triangle now.
    assert_eq!(after.components().len(), 1 + 1 + 3);
    assert!(after.boundary_loops().len() == 4);
    // Repairing again merges the coincident split copies and splits them again: the same mesh.
    assert_eq!(repair(out.clone(), &opts).unwrap().0, out);
}

#[test]
fn bow_tie_vertex_is_split() {
    // Two closed tetrahedra touching at one vertex.
    let tet = |o: DVec3, s: f64| -> (Vec<DVec3>, Vec<[u32; 3]>) {
        (
            vec![o, o + DVec3::X * s, o + DVec3::Y * s, o + DVec3::Z * s],
            vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        )
    };
    let (p1, f1) = tet(DVec3::ZERO, 1.0);
    let (p2, f2) = tet(DVec3::ZERO, -1.0);
    let mut positions = p1;
    positions.extend(&p2[1..]); // shares vertex 0
    let mut faces = f1;
    faces.extend(f2.iter().map(|f| f.map(|v| if v == 0 { 0 } else { v + 3 })));
    let m = Mesh::new(positions, faces).unwrap();
    assert_eq!(Topology::new(&m).non_manifold_vertices(), &[0]);
    let (out, r) = run(&m);
    assert_eq!((r.non_manifold_vertices, r.vertices_split), (1, 1));
    assert_eq!(out.vertex_count(), 8);
    let t = Topology::new(&out);
    assert!(t.is_manifold() && t.is_closed() && t.components().len() == 2);
    // Both tetrahedra are oriented outwards (the second was built mirrored, i.e. inside out).
    assert!(r.patches_turned_outward == 1, "{r:?}");
    assert!((out.signed_volume() - 2.0 / 6.0).abs() < 1e-12);
}

#[test]
fn small_components_are_removed_by_area() {
    let mut m = shapes::icosphere(1.0, 3);
    let small = shapes::icosphere(0.05, 1); // 0.25 % of the big sphere's area
    let base = m.vertex_count() as u32;
    m.positions
        .extend(small.positions.iter().map(|p| *p + DVec3::X * 3.0));
    m.faces
        .extend(small.faces.iter().map(|f| f.map(|v| v + base)));
    let (out, r) = run(&m);
    assert_eq!((r.components_found, r.components_removed), (2, 1));
    assert_eq!(r.faces_removed_with_components, small.face_count());
    assert_eq!(r.unreferenced_vertices_removed, small.vertex_count());
    assert!((r.removed_component_areas[0] - small.area()).abs() < 1e-12);
    assert_eq!(out.vertex_count(), base as usize);
    // Threshold and far-debris removal off: both kept; keep_largest_only: removed whatever
    // its size.
    let keep_all = RepairOptions {
        min_component_area: 0.0,
        remove_far_components: false,
        ..Default::default()
    };
    assert_eq!(repair(m.clone(), &keep_all).unwrap().1.output_components, 2);
    let mut two_big = shapes::icosphere(1.0, 2);
    let b2 = two_big.vertex_count() as u32;
    let other = shapes::icosphere(0.9, 2);
    two_big
        .positions
        .extend(other.positions.iter().map(|p| *p + DVec3::X * 5.0));
    two_big
        .faces
        .extend(other.faces.iter().map(|f| f.map(|v| v + b2)));
    assert_eq!(run(&two_big).1.output_components, 2);
    let largest = RepairOptions {
        keep_largest_only: true,
        ..Default::default()
    };
    let (only, r) = repair(two_big, &largest).unwrap();
    assert_eq!(
        (r.components_removed, only.vertex_count()),
        (1, b2 as usize)
    );
}

#[test]
fn flipped_faces_are_made_consistent_and_outward() {
    let m = shapes::icosphere(2.0, 3);
    let mut bad = m.clone();
    let flipped: Vec<usize> = (0..bad.face_count())
        .filter(|f| f % 7 == 3 || f % 11 == 0)
        .collect();
    for &f in &flipped {
        bad.faces[f].swap(1, 2);
    }
    assert!(!Topology::new(&bad).is_consistently_oriented());
    let (out, r) = run(&bad);
    assert_eq!(r.faces_flipped, flipped.len());
    assert_eq!(out.faces.len(), m.faces.len());
    assert!(Topology::new(&out).is_consistently_oriented());
    assert!((out.closed_volume().unwrap() - m.signed_volume()).abs() < 1e-9);
    // Entirely inside out: turned as a whole.
    let mut inside_out = m.clone();
    inside_out.flip_faces();
    let (out, r) = run(&inside_out);
    assert_eq!(
        (r.faces_flipped, r.patches_turned_outward),
        (m.face_count(), 1)
    );
    assert_eq!(out, m);
}

#[test]
fn holes_are_counted_with_their_lengths_not_filled() {
    // A sphere with two polar caps cut off, inside out (like a scan with open ends).
    let m = shapes::icosphere(1.0, 4);
    let (mut open, _) = m.submesh(|f| {
        let z = m.triangle(f).iter().map(|p| p.z).sum::<f64>() / 3.0;
        z.abs() < 0.6
    });
    open.flip_faces();
    let (out, r) = run(&open);
    assert_eq!(r.boundary_loops, 2);
    assert_eq!(r.boundary_loop_lengths.len(), 2);
    for l in &r.boundary_loop_lengths {
        // Rims near circles of radius 0.8: 2π·0.8 ≈ 5.03, longer when zig-zagging.
        assert!(*l > 4.9 && *l < 7.0, "{l}");
    }
    assert!(!r.closed);
    assert_eq!(out.face_count(), open.face_count());
    // Outward again: the band's normals point away from the axis.
    let n = out.face_normals();
    let outward = (0..out.face_count())
        .filter(|&f| {
            let c = out.triangle(f).iter().sum::<DVec3>() / 3.0;
            n[f].dot(DVec3::new(c.x, c.y, 0.0)) > 0.0
        })
        .count();
    assert_eq!(outward, out.face_count());
    assert_eq!(r.patches_turned_outward, 1);
}

#[test]
fn flat_sheets_are_not_flipped_and_mobius_strips_do_not_panic() {
    let g = shapes::grid(6, 6, 1.0, 1.0);
    let (out, r) = run(&g);
    assert_eq!(r.faces_flipped, 0);
    assert_eq!(out, g);
    // A Möbius strip: non-orientable, one conflicting edge remains.
    let n = 24;
    let mut p = Vec::new();
    for i in 0..n {
        let t = std::f64::consts::TAU * i as f64 / n as f64;
        let (c, s) = ((t / 2.0).cos(), (t / 2.0).sin());
        for w in [-0.3, 0.3] {
            let r = 1.0 + w * c;
            p.push(DVec3::new(r * t.cos(), r * t.sin(), w * s));
        }
    }
    let mut faces = Vec::new();
    for i in 0..n as u32 {
        let (a, b) = (2 * i, 2 * i + 1);
        let (c, d) = if i + 1 == n as u32 {
            (1, 0)
        } else {
            (2 * i + 2, 2 * i + 3)
        };
        faces.push([a, c, b]);
        faces.push([b, c, d]);
    }
    let m = Mesh::new(p, faces).unwrap();
    let (_, r) = run(&m);
    assert!(r.orientation_conflicts >= 1, "{r:?}");
    assert_eq!(r.boundary_loops, 1);
}

#[test]
fn report_serialises_without_the_maps() {
    let (_, r) = run(&shapes::icosphere(1.0, 1));
    let j = serde_json::to_value(&r).unwrap();
    assert_eq!(j["output_vertices"], 42);
    assert!(j.get("vertex_map").is_none() && j.get("face_map").is_none());
}

/// A 1.7 m tall closed "body" in metres: an ellipsoid of 10 242 vertices whose shortest edges
/// (a few mm) are well below 1 cm, up +z.
fn ellipsoid_body() -> Mesh {
    let mut m = shapes::icosphere(1.0, 5);
    for p in &mut m.positions {
        *p = DVec3::new(p.x * 0.15, p.y * 0.25, p.z * 0.85 + 0.85);
    }
    m
}

#[test]
fn stray_vertices_3_m_and_10_km_away_are_moved_back_and_merge_nothing() {
    // Before: the merge distance was 1e-6 of the bounding-box diagonal, which the 10 km
    // vertex made 1 cm: thousands of real vertices were merged away.
    let body = ellipsoid_body();
    let n = body.vertex_count();
    let mut m = body.clone();
    let (a, b) = (100usize, 5000usize);
    m.positions[a] += DVec3::new(3.0, 0.0, 0.0);
    m.positions[b] += DVec3::new(0.0, 0.0, 10_000.0);
    let (out, r) = repair(m.clone(), &RepairOptions::default()).unwrap();
    assert_eq!(r.outliers.spike_vertices, 2, "{:?}", r.lines());
    assert!(r.outliers.spike_max_offset > 9_000.0);
    assert_eq!(r.vertices_merged, 0, "{:?}", r.lines());
    assert_eq!(out.vertex_count(), n);
    assert_eq!(out.face_count(), body.face_count());
    assert!(r.closed);
    // Only the two spikes moved, and they are back within an edge of where they were.
    let mut moved = Vec::new();
    for (v, &o) in r.vertex_map.iter().enumerate() {
        if out.positions[v] != m.positions[o as usize] {
            moved.push(o as usize);
        }
    }
    moved.sort_unstable();
    assert_eq!(moved, vec![a, b]);
    let edge = r.median_edge_length;
    assert!(edge > 0.005 && edge < 0.05, "median edge {edge}");
    for (v, &o) in r.vertex_map.iter().enumerate() {
        if moved.contains(&(o as usize)) {
            assert!(out.positions[v].distance(body.positions[o as usize]) < 2.0 * edge);
        }
    }
    let text = r.lines().join("\n");
    assert!(text.contains("2 spike vertices"), "{text}");
    // Units and up from the mesh with its strays: still a 1.7 m body standing along +z.
    let up = crate::orient::guess_up(&m);
    assert!(up.axis.dot(DVec3::Z).abs() > 0.99, "{up:?}");
    let u = crate::orient::guess_units(&m, DVec3::Z);
    assert_eq!(u.units, crate::Units::Metres, "{u:?}");
    assert!((u.height - 1.7).abs() < 0.01, "{u:?}");
}

#[test]
fn clean_noisy_and_fan_capped_meshes_have_no_spikes() {
    use rand::{Rng, SeedableRng};
    // Noise of a quarter of an edge on every vertex.
    let mut m = ellipsoid_body();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    for p in &mut m.positions {
        *p += DVec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        ) * 0.003;
    }
    assert!(outliers::find_spikes(&m, &OutlierOptions::default()).is_empty());
    // A tube with 400 short rim edges closed by a fan from each centre: long spokes (60× the
    // rim edges) but the centre sits in the middle of its ring.
    let k = 400u32;
    let mut tube = Mesh::default();
    for ring in 0..2 {
        for i in 0..k {
            let t = std::f64::consts::TAU * i as f64 / k as f64;
            tube.positions
                .push(DVec3::new(t.cos(), t.sin(), 0.02 * ring as f64));
        }
    }
    tube.positions.push(DVec3::ZERO);
    tube.positions.push(DVec3::new(0.0, 0.0, 0.02));
    for i in 0..k {
        let j = (i + 1) % k;
        tube.faces.push([i, j, k + j]);
        tube.faces.push([i, k + j, k + i]);
        tube.faces.push([2 * k, j, i]);
        tube.faces.push([2 * k + 1, k + i, k + j]);
    }
    tube.validate().unwrap();
    assert!(outliers::find_spikes(&tube, &OutlierOptions::default()).is_empty());
    let (_, r) = repair(tube, &RepairOptions::default()).unwrap();
    assert!(r.outliers.is_empty(), "{:?}", r.outliers);
}

#[test]
fn far_debris_is_removed_and_counted_near_pieces_are_kept() {
    let body = ellipsoid_body();
    let total = body.area();
    // A piece of 2 % of the area (above the 1 % small-component threshold) 2 m away, and one
    // of the same size next to the body (a hand cut off by a scanner hole).
    let piece = shapes::icosphere((0.02 * total / (4.0 * std::f64::consts::PI)).sqrt(), 2);
    let mut m = body.clone();
    let add = |m: &mut Mesh, at: DVec3| {
        let base = m.positions.len() as u32;
        m.positions.extend(piece.positions.iter().map(|p| *p + at));
        m.faces
            .extend(piece.faces.iter().map(|f| f.map(|v| v + base)));
    };
    add(&mut m, DVec3::new(2.3, 0.0, 0.85));
    add(&mut m, DVec3::new(0.35, 0.0, 0.85));
    m.positions.push(DVec3::new(0.0, 50.0, 0.0)); // an isolated vertex
    let (out, r) = repair(m, &RepairOptions::default()).unwrap();
    let o = &r.outliers;
    assert_eq!(
        (o.debris_components, o.far_components, o.isolated_vertices),
        (1, 1, 1),
        "{o:?}"
    );
    assert_eq!(o.debris_vertices, piece.vertex_count());
    assert!(
        (o.debris_area_fraction - 0.02 / 1.04).abs() < 0.002,
        "{o:?}"
    );
    assert_eq!(
        out.vertex_count(),
        body.vertex_count() + piece.vertex_count()
    );
    assert_eq!(r.output_components, 2);
    let s = o.summary().unwrap();
    assert!(
        s.contains("1 debris piece")
            && s.contains("1 far from the body")
            && s.contains("1 isolated vertex"),
        "{s}"
    );
    // The old behaviour is one switch away.
    let keep = RepairOptions {
        remove_far_components: false,
        ..Default::default()
    };
    let m2 = {
        let mut m = body.clone();
        add(&mut m, DVec3::new(2.3, 0.0, 0.85));
        m
    };
    assert_eq!(repair(m2, &keep).unwrap().1.output_components, 2);
}

#[test]
fn robust_range_ignores_a_few_far_values_but_keeps_true_extremes() {
    let mut v: Vec<f64> = (0..1000).map(|i| i as f64 / 999.0).collect();
    assert_eq!(outliers::robust_range(&mut v.clone()), Some((0.0, 1.0)));
    v.push(1e6);
    v.push(-40.0);
    assert_eq!(outliers::robust_range(&mut v), Some((0.0, 1.0)));
    assert_eq!(outliers::robust_range(&mut []), None);
}
