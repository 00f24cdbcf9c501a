//! # hydrac-io
//!
//! Everything between an algorithm and the outside world: the backends that close the loop
//! (simulated plant, serial DAQ, log replay), the MCAP recorder, and streaming readers of
//! signals from MCAP (`TOPIC.FIELD`) and CSV (column name) logs.
//!
//! **Architecture invariant:** this crate knows nothing about Rhai or the command line.
