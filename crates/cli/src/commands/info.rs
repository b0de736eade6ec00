//! `bodymark info`.

use super::Global;

/// Arguments of `bodymark info`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Run `bodymark info`.
pub fn run(_args: Args, _g: &Global) -> anyhow::Result<()> {
    anyhow::bail!("`bodymark info` is not available in this build yet")
}
