//! The `hydrac` binary under test, for the end-to-end tests that include this file by
//! `#[path]`: a command for it, a quiet `hydrac run` (no progress, no plots), and the
//! check that a finished command succeeded, showing its output when it did not.

#![allow(dead_code)] // each test file uses the part it needs

use std::path::Path;
use std::process::{Command, Output};

/// A command for the `hydrac` binary this test target was built with.
pub fn hydrac() -> Command {
    Command::new(env!("CARGO_BIN_EXE_hydrac"))
}

/// `hydrac run SCRIPT --out OUT --quiet --no-plots EXTRA...`, finished.
pub fn run_quiet(script: &Path, out: &Path, extra: &[&str]) -> Output {
    hydrac()
        .arg("run")
        .arg(script)
        .arg("--out")
        .arg(out)
        .args(["--quiet", "--no-plots"])
        .args(extra)
        .output()
        .unwrap()
}

/// `o`, after asserting that `what` succeeded (its stdout and stderr in the message if not).
pub fn expect_ok(what: &str, o: Output) -> Output {
    assert!(
        o.status.success(),
        "{what} failed:\n{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    o
}
