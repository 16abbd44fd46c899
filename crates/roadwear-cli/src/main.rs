//! The `roadwear` binary: parse the command line, run, map errors to exit codes.

use std::process::ExitCode;

use clap::Parser;
use roadwear_cli::commands::Cli;

fn main() -> ExitCode {
    roadwear_cli::install_panic_hook();
    roadwear_cli::install_interrupt_handler();
    let cli = Cli::try_parse().unwrap_or_else(|e| roadwear_cli::clap_error_exit(e));
    match cli.command.run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => roadwear_cli::report(&e),
    }
}
