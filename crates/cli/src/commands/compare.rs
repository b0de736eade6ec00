//! `bodymark compare`.

use super::Global;

/// Arguments of `bodymark compare`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Run `bodymark compare`.
pub fn run(_args: Args, _g: &Global) -> anyhow::Result<()> {
    anyhow::bail!("`bodymark compare` is not available in this build yet")
}
