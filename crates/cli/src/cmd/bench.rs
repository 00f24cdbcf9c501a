//! `hydrac bench`: placeholder until its issue lands; it refuses to run rather than pretend.

/// Arguments of `hydrac bench`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `hydrac bench`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`hydrac bench` is not built yet")
}
