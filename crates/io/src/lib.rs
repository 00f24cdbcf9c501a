//! # hydrac-io
//!
//! Everything between an algorithm and the outside world: the MCAP recorder, streaming
//! readers of signals from MCAP (`TOPIC.FIELD`) and CSV (column name) logs, and the serial
//! DAQ backend that closes the loop on the real chapter-6 rig (the simulated plants live in
//! `hydrac-plant`).
//!
//! - [`daq`]: the Modbus RTU DAQ backend: the TOML register map, sans-IO RTU framing,
//!   the serial link, [`daq::DaqPlant`] (the rig as a `hydrac_plant::Plant`, in real
//!   time, null command on every fault) and the emulator of `hydrac rig serve` (a simulated
//!   rig behind the register map on a pseudo-terminal).
//! - [`read`]: streaming signal readers ([`read::SignalReader`]) for MCAP files with JSON
//!   messages and CSV files with a header row and a time column. Memory does not grow with
//!   the log's length.
//! - [`replay`]: [`replay::ReplayPlant`], a recorded log (MCAP or CSV) standing in for
//!   the plant, so a scenario's controllers run on logged measurements (`hydrac run
//!   --replay`), with the logged commands compared to the replayed ones.
//! - [`record`]: [`record::McapRecorder`], which writes JSON messages with JSON-schema
//!   schemas to an MCAP file, one channel per topic, flushing chunks periodically so that a
//!   crash leaves a readable prefix.
//! - [`Error`]: the one error type of this crate; every variant says where (file, topic,
//!   sequence, log time or CSV line) and what would be right.
//!
//! **Architecture invariants:** this crate knows nothing about Rhai or the command line;
//! every fault of the DAQ path writes the valve's null command before it is reported.

pub mod daq;
mod error;
pub mod read;
pub mod record;
pub mod replay;

pub use error::{Error, Location, Result};
