//! `bodymark geodesic`.

use super::Global;

/// Arguments of `bodymark geodesic`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Run `bodymark geodesic`.
pub fn run(_args: Args, _g: &Global) -> anyhow::Result<()> {
    anyhow::bail!("`bodymark geodesic` is not available in this build yet")
}
