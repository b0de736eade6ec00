//! `bodymark train`.

use super::Global;

/// Arguments of `bodymark train`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Run `bodymark train`.
pub fn run(_args: Args, _g: &Global) -> anyhow::Result<()> {
    anyhow::bail!("`bodymark train` is not available in this build yet")
}
