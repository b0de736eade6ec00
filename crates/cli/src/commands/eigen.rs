//! `bodymark eigen`.

use super::Global;

/// Arguments of `bodymark eigen`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Run `bodymark eigen`.
pub fn run(_args: Args, _g: &Global) -> anyhow::Result<()> {
    anyhow::bail!("`bodymark eigen` is not available in this build yet")
}
