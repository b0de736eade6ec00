//! Development picture: a few samples of every pose family.
//!
//! `cargo run -p bodymark-synth --release --features sheet --example pose_gallery -- OUT.png [SEED]`

use bodymark_mesh::DVec3;
use bodymark_render::{render, Coloring, Image, Marker, RenderOptions, View};
use bodymark_synth::{AssetPaths, BodyModel, Generator, PoseFamily, SynthOptions};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args().nth(1).unwrap_or("/tmp/poses".into());
    let seed: u64 = std::env::args()
        .nth(2)
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(1);
    let m = BodyModel::load(&AssetPaths::discover(None)?)?;
    let mut rows = Vec::new();
    for fam in PoseFamily::ALL.iter().skip(1) {
        let gen = Generator::new(
            &m,
            SynthOptions {
                poses: vec![*fam],
                ..Default::default()
            },
        );
        let mut row = Vec::new();
        for i in 0..3 {
            let s = gen.sample(seed, i)?;
            let markers: Vec<Marker> = s
                .landmarks
                .iter()
                .map(|(n, _, x)| Marker::new(*n, *x))
                .collect();
            let opts = RenderOptions {
                width: 220,
                height: 300,
                views: vec![View::Front, View::Left],
                up: Some(DVec3::Z),
                front: Some(DVec3::NEG_Y),
                show_labels: false,
                legend: false,
                title: Some(format!(
                    "{} #{i} rej {}",
                    fam.name(),
                    s.meta.pose_rejections
                )),
                ..Default::default()
            };
            let coloring = Coloring::Parts {
                labels: s.parts14.clone(),
                names: bodymark_data::catalog::PARTS14
                    .iter()
                    .map(|x| x.to_string())
                    .collect(),
            };
            row.push(render(&s.mesh, &coloring, &markers, &opts)?);
        }
        rows.push(Image::hstack(&row, [255, 255, 255]));
    }
    for (k, chunk) in rows.chunks(4).enumerate() {
        Image::vstack(chunk, [255, 255, 255]).save_png(format!("{out}.{k}.png"))?;
    }
    Ok(())
}
