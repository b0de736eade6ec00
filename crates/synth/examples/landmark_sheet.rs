//! The landmark sheet: `docs/landmarks/<name>.png` (three bodies; for each a whole-body view
//! and close-ups from the front, the landmark's side and the back) and
//! `docs/landmarks/README.md` (the index with every rule and the frozen vertices).
//!
//! `cargo run -p bodymark-synth --release --features sheet --example landmark_sheet -- docs/landmarks`

use bodymark_data::catalog::{Side, LANDMARKS};
use bodymark_mesh::{DVec3, Mesh};
use bodymark_render::{render, Coloring, Image, Marker, RenderOptions, View};
use bodymark_synth::landmark_rules::RULES;
use bodymark_synth::landmarks::{frozen_table, position, resolve};
use bodymark_synth::{AssetPaths, BodyModel, Phenotype};
use std::fmt::Write;

fn crop(mesh: &Mesh, c: DVec3, r: f64) -> Mesh {
    mesh.submesh(|f| mesh.triangle(f).iter().all(|p| (*p - c).length() < r))
        .0
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::path::PathBuf::from(std::env::args().nth(1).unwrap_or("docs/landmarks".into()));
    std::fs::create_dir_all(&out)?;
    let m = BodyModel::load(&AssetPaths::discover(None)?)?;
    let table = frozen_table()?;
    let lms = resolve(&m.skin, &table)?;
    let bodies = [
        (
            "adult man",
            Phenotype {
                gender: 0.0,
                age: 0.8,
                muscle: 0.65,
                weight: 0.45,
                height: 0.42,
                proportions: 0.3,
                ..Default::default()
            },
        ),
        (
            "adult woman, heavy",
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
        ),
        (
            "child, 8 years",
            Phenotype {
                gender: 0.4,
                age: 0.33,
                muscle: 0.5,
                weight: 0.3,
                height: 0.5,
                ..Default::default()
            },
        ),
    ];
    let shaped: Vec<(String, Mesh, Vec<DVec3>)> = bodies
        .iter()
        .map(|(n, p)| {
            let (v, _) = m.rest_vertices(p).unwrap();
            (n.to_string(), m.skin.mesh(m.skin.pick(&v)), v)
        })
        .collect();
    let opts =
        |views: Vec<View>, w: u32, h: u32, title: Option<String>, labels: bool| RenderOptions {
            width: w,
            height: h,
            views,
            up: Some(DVec3::Z),
            front: Some(DVec3::NEG_Y),
            show_labels: labels,
            legend: false,
            title,
            ..Default::default()
        };
    let mut index = String::new();
    writeln!(index, "# Landmark sheet\n")?;
    writeln!(index, "The 44 ground-truth landmarks of `bodymark synth`, each defined once on the MakeHuman hm08 template (rest A-pose; Z up, the subject facing −Y, the subject's left = +X) by the written rule below and frozen as hm08 vertices with weights in [`crates/synth/data/landmarks.json`](../../crates/synth/data/landmarks.json). Right-side landmarks are the left ones mapped through `hm08.mirror`, so pairs are exact mirrors. Because the topology is fixed, each landmark follows the body through every shape and pose.\n")?;
    writeln!(index, "Each picture shows three bodies (rows): the whole body, then close-ups from the front, from the landmark's side and from the back (a hollow marker is hidden behind the surface). Regenerate with `cargo run -p bodymark-synth --release --features sheet --example landmark_sheet -- docs/landmarks` (needs the assets, `scripts/fetch-assets.sh`); `cargo test -p bodymark-synth --test landmarks` checks that the rules still give the frozen table.\n")?;
    writeln!(index, "| landmark | definition (catalog) | rule on the template | frozen hm08 vertices (weights) |")?;
    writeln!(index, "|---|---|---|---|")?;
    for (l, def) in lms.iter().zip(&LANDMARKS) {
        let side_view = match def.side {
            Side::Right => View::Right,
            _ => View::Left,
        };
        let mut rows = Vec::new();
        for (bname, mesh, all) in &shaped {
            let x = position(l, all);
            let stature = mesh.bounding_box().unwrap().extent().z;
            let mk = [Marker::new(l.name, x)];
            let whole = render(
                mesh,
                &Coloring::default(),
                &mk,
                &opts(vec![View::Front], 150, 260, Some(bname.clone()), false),
            )?;
            let r = 0.2 * stature / 1.7;
            let sub = crop(mesh, x, r);
            let close = render(
                &sub,
                &Coloring::default(),
                &mk,
                &opts(
                    vec![View::Front, side_view, View::Back],
                    200,
                    260,
                    None,
                    true,
                ),
            )?;
            rows.push(Image::hstack(&[whole, close], [255, 255, 255]));
        }
        let pic = Image::vstack(&rows, [255, 255, 255]);
        pic.save_png(out.join(format!("{}.png", l.name)))?;
        let rule = table
            .landmarks
            .iter()
            .find(|f| f.name == l.name)
            .map(|f| f.rule.clone())
            .unwrap_or_default();
        let rule = if def.side == Side::Right {
            let src = def.mirror().unwrap();
            format!(
                "{rule} ({})",
                RULES.iter().find(|r| r.0 == src).map(|r| r.1).unwrap_or("")
            )
        } else {
            rule
        };
        let verts: Vec<String> = l
            .hm08
            .iter()
            .map(|(v, w)| {
                if l.hm08.len() == 1 {
                    format!("{v}")
                } else {
                    format!("{v} ({w:.3})")
                }
            })
            .collect();
        writeln!(
            index,
            "| [`{}`]({}.png) | {} ({}) | {} | {} |",
            l.name,
            l.name,
            def.definition,
            def.iso,
            rule.replace('|', "/"),
            verts.join(", ")
        )?;
    }
    std::fs::write(out.join("README.md"), index)?;
    Ok(())
}
