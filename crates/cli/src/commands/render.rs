//! `bodymark render`.

use super::Global;

/// Arguments of `bodymark render`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Run `bodymark render`.
pub fn run(_args: Args, _g: &Global) -> anyhow::Result<()> {
    anyhow::bail!("`bodymark render` is not available in this build yet")
}
