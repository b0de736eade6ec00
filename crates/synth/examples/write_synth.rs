//! Write a dataset like `bodymark synth` with default options: `cargo run -p bodymark-synth
//! --release --example write_synth -- COUNT SEED VERTICES OUT`.
use bodymark_synth::{write_dataset, AssetPaths, BodyModel, Generator, SynthOptions};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let (count, seed, k) = (a[0].parse()?, a[1].parse()?, a[2].parse()?);
    let model = BodyModel::load(&AssetPaths::discover(None)?)?;
    let gen = Generator::new(
        &model,
        SynthOptions {
            vertices: Some(k),
            ..Default::default()
        },
    );
    write_dataset(a[3].as_ref(), &gen, seed, count, 0, false, &|_| {})?;
    Ok(())
}
