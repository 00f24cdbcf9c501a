//! The subcommands of `hydrac`, one module each. Each module exposes `Args` (clap) and
//! `run(Args) -> anyhow::Result<()>`.

pub mod bench;
pub mod identify;
pub mod linearize;
pub mod plot;
pub mod replay;
pub mod rig;
pub mod run;
pub mod thesis;
