//! # hydrac-io
//!
//! Everything between an algorithm and the outside world: the MCAP recorder and streaming
//! readers of signals from MCAP (`TOPIC.FIELD`) and CSV (column name) logs. (The serial DAQ
//! backend of design.md is not built yet; the simulated plant lives in `hydrac-plant`.)
//!
//! - [`read`]: streaming signal readers ([`read::SignalReader`]) for MCAP files with JSON
//!   messages and CSV files with a header row and a time column. Memory does not grow with
//!   the log's length.
//! - [`record`]: [`record::McapRecorder`], which writes JSON messages with JSON-schema
//!   schemas to an MCAP file, one channel per topic, flushing chunks periodically so that a
//!   crash leaves a readable prefix.
//! - [`Error`]: the one error type of this crate; every variant says where (file, topic,
//!   sequence, log time or CSV line) and what would be right.
//!
//! **Architecture invariant:** this crate knows nothing about Rhai or the command line.

mod error;
pub mod read;
pub mod record;

pub use error::{Error, Location, Result};
