//! `bodymark align`.

use super::Global;

/// Arguments of `bodymark align`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Run `bodymark align`.
pub fn run(_args: Args, _g: &Global) -> anyhow::Result<()> {
    anyhow::bail!("`bodymark align` is not available in this build yet")
}
