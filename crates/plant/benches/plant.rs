//! Benchmarks of one control period of the simulated plants (filled below).
fn main() {}
