//! `bodymark detect`.

use super::Global;

/// Arguments of `bodymark detect`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Run `bodymark detect`.
pub fn run(_args: Args, _g: &Global) -> anyhow::Result<()> {
    anyhow::bail!("`bodymark detect` is not available in this build yet")
}
