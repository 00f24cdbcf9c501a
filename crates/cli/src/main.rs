//! The `hydrac` binary: a thin shell that parses the command line and hands over to the
//! `hydrac` library (see `lib.rs`). All work happens in the library's `cmd` modules.

fn main() -> std::process::ExitCode {
    hydrac::cli_main()
}
