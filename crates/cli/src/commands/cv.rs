//! `bodymark cv`.

use super::Global;

/// Arguments of `bodymark cv`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Run `bodymark cv`.
pub fn run(_args: Args, _g: &Global) -> anyhow::Result<()> {
    anyhow::bail!("`bodymark cv` is not available in this build yet")
}
