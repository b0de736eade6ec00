//! Development picture: all 44 landmarks on the rest template (whole body and close-ups).
//!
//! `cargo run -p bodymark-synth --release --example landmark_overview -- OUT_DIR`

use bodymark_mesh::{DVec3, Mesh};
use bodymark_render::{render, Coloring, Marker, RenderOptions, View};
use bodymark_synth::landmarks::{frozen_table, position, resolve};
use bodymark_synth::{AssetPaths, BodyModel};

fn crop(mesh: &Mesh, c: DVec3, r: f64) -> Mesh {
    mesh.submesh(|f| mesh.triangle(f).iter().all(|p| (*p - c).length() < r))
        .0
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::path::PathBuf::from(std::env::args().nth(1).unwrap_or("/tmp/lm".into()));
    std::fs::create_dir_all(&out)?;
    let m = BodyModel::load(&AssetPaths::discover(None)?)?;
    let lms = resolve(&m.skin, &frozen_table()?)?;
    let mesh = m.skin.mesh(m.skin.pick(&m.template));
    let markers: Vec<Marker> = lms
        .iter()
        .map(|l| Marker::new(l.name, position(l, &m.template)))
        .collect();
    let opts = |views: Vec<View>, h: u32| RenderOptions {
        width: h * 3 / 4,
        height: h,
        views,
        up: Some(DVec3::Z),
        front: Some(DVec3::NEG_Y),
        ..Default::default()
    };
    let pic = render(
        &mesh,
        &Coloring::default(),
        &markers,
        &opts(vec![View::Front, View::Left, View::Back], 1000),
    )?;
    pic.save_png(out.join("all.png"))?;
    for (name, centre, r) in [
        ("head", m.template[297], 0.13),
        (
            "shoulder",
            m.rig.joints(&m.template).0[m.rig.index("upperarm01.L").unwrap()],
            0.16,
        ),
        (
            "elbow",
            m.rig.joints(&m.template).0[m.rig.index("lowerarm01.L").unwrap()],
            0.12,
        ),
        (
            "hand",
            m.rig.joints(&m.template).0[m.rig.index("wrist.L").unwrap()],
            0.14,
        ),
        (
            "hip",
            m.rig.joints(&m.template).0[m.rig.index("upperleg01.L").unwrap()],
            0.25,
        ),
        (
            "knee",
            m.rig.joints(&m.template).0[m.rig.index("lowerleg01.L").unwrap()],
            0.12,
        ),
        (
            "foot",
            m.rig.joints(&m.template).0[m.rig.index("foot.L").unwrap()],
            0.16,
        ),
    ] {
        let sub = crop(&mesh, centre, r);
        let mk: Vec<Marker> = markers
            .iter()
            .filter(|mk| (mk.position - centre).length() < r * 0.95)
            .cloned()
            .collect();
        let pic = render(
            &sub,
            &Coloring::default(),
            &mk,
            &opts(vec![View::Front, View::Left, View::Back, View::Right], 700),
        )?;
        pic.save_png(out.join(format!("{name}.png")))?;
    }
    Ok(())
}
