//! `bodymark convert`.

use super::Global;

/// Arguments of `bodymark convert`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Run `bodymark convert`.
pub fn run(_args: Args, _g: &Global) -> anyhow::Result<()> {
    anyhow::bail!("`bodymark convert` is not available in this build yet")
}
