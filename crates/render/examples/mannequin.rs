//! Example pictures for the documentation, made from analytic shapes only.
//!
//! `cargo run --release -p bodymark-render --example mannequin -- OUT_DIR` writes
//! `render_mannequin.png` (a mannequin of ellipsoids in three views with part colours and
//! labelled landmarks) and `render_errors.png` (the same landmarks as ground truth against a
//! shifted "prediction", with error lines).

use bodymark_data::catalog::PARTS17;
use bodymark_mesh::{shapes, DQuat, DVec3, Mesh};
use bodymark_render::{render, Coloring, Marker, MarkerStyle, RenderOptions, View};
use std::path::PathBuf;

/// An ellipsoid with semi-axes `radii` (x, y, z), rotated so its z axis points along `axis`,
/// centred at `center`.
fn ellipsoid(center: DVec3, radii: DVec3, axis: DVec3, subdivisions: u32) -> Mesh {
    let mut m = shapes::icosphere(1.0, subdivisions);
    let rot = DQuat::from_rotation_arc(DVec3::Z, axis.normalize());
    for p in &mut m.positions {
        *p = center + rot * (*p * radii);
    }
    m
}

/// A limb segment from `a` to `b` of radius `r` (an elongated ellipsoid).
fn segment(a: DVec3, b: DVec3, r: f64) -> Mesh {
    let d = b - a;
    let half = 0.5 * d.length() + 0.35 * r;
    ellipsoid((a + b) * 0.5, DVec3::new(r, r, half), d, 3)
}

fn append(dst: &mut Mesh, labels: &mut Vec<i32>, part: &str, m: Mesh) {
    let base = dst.positions.len() as u32;
    let label = PARTS17
        .iter()
        .position(|p| *p == part)
        .expect("a PARTS17 name") as i32;
    dst.positions.extend(m.positions);
    dst.faces.extend(
        m.faces
            .iter()
            .map(|f| [f[0] + base, f[1] + base, f[2] + base]),
    );
    labels.extend(std::iter::repeat_n(
        label,
        dst.positions.len() - labels.len(),
    ));
}

/// A standing mannequin, Z up, facing −Y, about 1.75 units tall (subject's left = +X).
fn mannequin() -> (Mesh, Vec<i32>) {
    let mut m = Mesh::default();
    let mut l = Vec::new();
    let v = DVec3::new;
    append(
        &mut m,
        &mut l,
        "head",
        ellipsoid(v(0.0, 0.0, 1.62), v(0.08, 0.095, 0.11), DVec3::Z, 4),
    );
    append(
        &mut m,
        &mut l,
        "head",
        ellipsoid(v(0.0, -0.092, 1.615), v(0.016, 0.03, 0.028), DVec3::Z, 2),
    );
    append(
        &mut m,
        &mut l,
        "neck",
        ellipsoid(v(0.0, 0.0, 1.49), v(0.05, 0.05, 0.08), DVec3::Z, 3),
    );
    append(
        &mut m,
        &mut l,
        "chest",
        ellipsoid(v(0.0, 0.0, 1.30), v(0.17, 0.11, 0.19), DVec3::Z, 4),
    );
    append(
        &mut m,
        &mut l,
        "abdomen",
        ellipsoid(v(0.0, 0.0, 1.08), v(0.145, 0.10, 0.14), DVec3::Z, 4),
    );
    append(
        &mut m,
        &mut l,
        "pelvis",
        ellipsoid(v(0.0, 0.0, 0.93), v(0.17, 0.11, 0.11), DVec3::Z, 4),
    );
    for (s, side) in [(1.0, "l"), (-1.0, "r")] {
        let shoulder = v(0.19 * s, 0.0, 1.42);
        let elbow = v(0.30 * s, 0.01, 1.15);
        let wrist = v(0.37 * s, -0.02, 0.91);
        let tip = v(0.41 * s, -0.03, 0.73);
        let hip = v(0.09 * s, 0.0, 0.88);
        let knee = v(0.105 * s, -0.01, 0.48);
        let ankle = v(0.115 * s, 0.01, 0.08);
        append(
            &mut m,
            &mut l,
            &format!("upper_arm_{side}"),
            segment(shoulder, elbow, 0.048),
        );
        append(
            &mut m,
            &mut l,
            &format!("forearm_{side}"),
            segment(elbow, wrist, 0.038),
        );
        append(
            &mut m,
            &mut l,
            &format!("hand_{side}"),
            ellipsoid((wrist + tip) * 0.5, v(0.045, 0.02, 0.095), tip - wrist, 3),
        );
        append(
            &mut m,
            &mut l,
            &format!("thigh_{side}"),
            segment(hip, knee, 0.075),
        );
        append(
            &mut m,
            &mut l,
            &format!("shank_{side}"),
            segment(knee, ankle, 0.05),
        );
        append(
            &mut m,
            &mut l,
            &format!("foot_{side}"),
            ellipsoid(
                v(0.12 * s, -0.05, 0.04),
                v(0.045, 0.125, 0.035),
                DVec3::Z,
                3,
            ),
        );
    }
    m.validate().expect("a valid mesh");
    (m, l)
}

/// The vertex of part `part` nearest to `target`.
fn snap(m: &Mesh, labels: &[i32], part: &str, target: DVec3) -> DVec3 {
    let want = PARTS17
        .iter()
        .position(|p| *p == part)
        .expect("a PARTS17 name") as i32;
    *m.positions
        .iter()
        .zip(labels)
        .filter(|(_, &l)| l == want)
        .map(|(p, _)| p)
        .min_by(|a, b| {
            a.distance_squared(target)
                .total_cmp(&b.distance_squared(target))
        })
        .expect("vertices")
}

/// The vertex nearest to `target` (any part).
fn nearest_vertex(m: &Mesh, target: DVec3) -> DVec3 {
    *m.positions
        .iter()
        .min_by(|a, b| {
            a.distance_squared(target)
                .total_cmp(&b.distance_squared(target))
        })
        .expect("vertices")
}

fn landmarks(m: &Mesh, labels: &[i32]) -> Vec<Marker> {
    let v = DVec3::new;
    let at =
        |name: String, part: &str, target: DVec3| Marker::new(name, snap(m, labels, part, target));
    let mut out = vec![
        at("head_top".into(), "head", v(0.0, 0.0, 1.8)),
        at("nose_tip".into(), "head", v(0.0, -0.2, 1.615)),
        at("chin".into(), "head", v(0.0, -0.09, 1.50)),
        at("neck_front".into(), "neck", v(0.0, -0.2, 1.45)),
        at("neck_back".into(), "neck", v(0.0, 0.2, 1.47)),
        at("navel".into(), "abdomen", v(0.0, -0.2, 1.05)),
        at("crotch".into(), "pelvis", v(0.0, -0.02, 0.80)),
    ];
    for (s, side) in [(1.0, "l"), (-1.0, "r")] {
        let n = |name: &str| format!("{name}_{side}");
        out.extend([
            at(n("eye"), "head", v(0.035 * s, -0.2, 1.65)),
            at(n("ear"), "head", v(0.2 * s, 0.0, 1.62)),
            at(n("acromion"), &n("upper_arm"), v(0.2 * s, 0.0, 1.52)),
            at(n("nipple"), "chest", v(0.09 * s, -0.2, 1.30)),
            at(n("elbow"), &n("upper_arm"), v(0.33 * s, 0.06, 1.15)),
            at(n("wrist"), &n("forearm"), v(0.39 * s, -0.06, 0.91)),
            at(n("fingertip"), &n("hand"), v(0.43 * s, -0.03, 0.6)),
            at(n("waist"), "abdomen", v(0.3 * s, 0.0, 1.08)),
            at(n("hip"), "pelvis", v(0.3 * s, 0.0, 0.92)),
            at(n("knee"), &n("thigh"), v(0.105 * s, -0.2, 0.48)),
            at(n("ankle"), &n("shank"), v(0.25 * s, 0.01, 0.09)),
            at(n("heel"), &n("foot"), v(0.12 * s, 0.2, 0.04)),
            at(n("toe"), &n("foot"), v(0.12 * s, -0.3, 0.04)),
        ]);
    }
    out
}

fn main() {
    let out = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "docs/images".into()),
    );
    std::fs::create_dir_all(&out).expect("output directory");
    let (mesh, labels) = mannequin();
    let names: Vec<String> = PARTS17.iter().map(|s| s.to_string()).collect();
    let truth = landmarks(&mesh, &labels);
    let coloring = Coloring::Parts {
        labels: labels.clone(),
        names,
    };
    let opts = RenderOptions {
        width: 640,
        height: 720,
        views: vec![View::Front, View::Left, View::Back],
        up: Some(DVec3::Z),
        front: Some(DVec3::NEG_Y),
        title: Some("mannequin of ellipsoids: parts17 colours, landmarks".into()),
        ..Default::default()
    };
    let t = std::time::Instant::now();
    let img = render(&mesh, &coloring, &truth, &opts).expect("render");
    eprintln!("mannequin: {} faces, {:?}", mesh.face_count(), t.elapsed());
    img.save_png(out.join("render_mannequin.png"))
        .expect("write");

    // Ground truth as diamonds, a perturbed "prediction" as dots, on the plain surface.
    let mut both: Vec<Marker> = truth
        .iter()
        .map(|m| Marker {
            style: MarkerStyle::Diamond,
            ..m.clone()
        })
        .collect();
    for (i, m) in truth.iter().enumerate() {
        let k = i as f64;
        let off = DVec3::new((k * 1.7).sin(), (k * 2.3).cos() * 0.3, (k * 0.9).cos()) * 0.05;
        both.push(Marker {
            position: nearest_vertex(&mesh, m.position + off),
            ..m.clone()
        });
    }
    let opts2 = RenderOptions {
        views: vec![View::Front, View::Back],
        title: Some("prediction (dots) against ground truth (diamonds)".into()),
        marker_sets: vec![
            (MarkerStyle::Dot, "prediction".into()),
            (MarkerStyle::Diamond, "ground truth".into()),
        ],
        ..opts.clone()
    };
    let img = render(&mesh, &Coloring::default(), &both, &opts2).expect("render");
    img.save_png(out.join("render_errors.png")).expect("write");
}
