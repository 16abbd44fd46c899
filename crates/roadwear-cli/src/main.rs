//! The `roadwear` binary: parse the command line, run, map errors to exit codes.

use std::process::ExitCode;

use clap::Parser;
use roadwear_cli::commands::Cli;

/// mimalloc, not the system allocator: each run's station and force vectors are
/// freed and allocated again, and glibc handed them back to the kernel every time
/// (page faults and zeroing: a fifth of a 1 km 4x2 run). Results do not depend on it.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> ExitCode {
    roadwear_cli::install_panic_hook();
    roadwear_cli::install_interrupt_handler();
    let cli = Cli::try_parse().unwrap_or_else(|e| roadwear_cli::clap_error_exit(e));
    match cli.command.run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => roadwear_cli::report(&e),
    }
}
