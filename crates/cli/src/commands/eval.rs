//! `bodymark eval`.

use super::Global;

/// Arguments of `bodymark eval`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Run `bodymark eval`.
pub fn run(_args: Args, _g: &Global) -> anyhow::Result<()> {
    anyhow::bail!("`bodymark eval` is not available in this build yet")
}
