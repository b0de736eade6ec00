//! `bodymark bench`.

use super::Global;

/// Arguments of `bodymark bench`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Run `bodymark bench`.
pub fn run(_args: Args, _g: &Global) -> anyhow::Result<()> {
    anyhow::bail!("`bodymark bench` is not available in this build yet")
}
