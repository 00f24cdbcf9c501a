//! `hydrac replay`: placeholder until its issue lands; it refuses to run rather than pretend.

/// Arguments of `hydrac replay`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `hydrac replay`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`hydrac replay` is not built yet")
}
