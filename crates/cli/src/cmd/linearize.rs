//! `hydrac linearize`: placeholder until its issue lands; it refuses to run rather than pretend.

/// Arguments of `hydrac linearize`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `hydrac linearize`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`hydrac linearize` is not built yet")
}
