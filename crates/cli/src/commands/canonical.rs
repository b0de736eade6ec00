//! `bodymark canonical`.

use super::Global;

/// Arguments of `bodymark canonical`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Run `bodymark canonical`.
pub fn run(_args: Args, _g: &Global) -> anyhow::Result<()> {
    anyhow::bail!("`bodymark canonical` is not available in this build yet")
}
