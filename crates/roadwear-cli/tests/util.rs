//! What every test of the binary needs: run it, read what it printed.

use std::process::{Command, Output};

/// The `roadwear` binary built for these tests.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_roadwear"))
}

/// Run `roadwear ARGS` to completion.
pub fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("the roadwear binary runs")
}

/// Its stdout, lossily as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Its stderr, lossily as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}
