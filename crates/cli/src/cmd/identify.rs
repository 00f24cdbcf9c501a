//! `hydrac identify`: placeholder until its issue lands; it refuses to run rather than pretend.

/// Arguments of `hydrac identify`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `hydrac identify`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`hydrac identify` is not built yet")
}
