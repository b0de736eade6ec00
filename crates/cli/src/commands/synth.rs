//! `bodymark synth`.

use super::Global;

/// Arguments of `bodymark synth`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Run `bodymark synth`.
pub fn run(_args: Args, _g: &Global) -> anyhow::Result<()> {
    anyhow::bail!("`bodymark synth` is not available in this build yet")
}
