//! `bodymark describe`.

use super::Global;

/// Arguments of `bodymark describe`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Run `bodymark describe`.
pub fn run(_args: Args, _g: &Global) -> anyhow::Result<()> {
    anyhow::bail!("`bodymark describe` is not available in this build yet")
}
