//! `bodymark segment`.

use super::Global;

/// Arguments of `bodymark segment`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Run `bodymark segment`.
pub fn run(_args: Args, _g: &Global) -> anyhow::Result<()> {
    anyhow::bail!("`bodymark segment` is not available in this build yet")
}
