//! The `roadwear` command line: arguments, plots, outputs; the file formats
//! are the `roadwear-io` crate's (re-exported as [`formats`] and [`vehicle_file`]).
//!
//! # Errors and exit codes
//!
//! Commands return [`anyhow::Result`]. [`report`] turns an error into one
//! line on stderr (`roadwear: error: …`) and an exit code:
//!
//! | code | when |
//! | --- | --- |
//! | 0 | success |
//! | 1 | a failure while running ([`CliError::Run`], I/O, numerical failures) |
//! | 2 | bad input: an unreadable or unparseable file, an invalid flag value, a refused overwrite ([`CliError::Input`]), a file refused by a reader ([`roadwear_io::FileError`]), or the library's [`roadwear::Error::InvalidParameter`] / [`roadwear::Error::InvalidProfile`] |
//!
//! clap's own usage errors also exit with 2 ([`clap_error_exit`] prints them
//! on one line too). The code is found by walking the error chain, so a
//! command may add context with [`anyhow::Context`] without changing it.

pub mod commands;
pub mod formats;
pub mod output;
pub mod plot;
pub mod study_out;
pub mod tables;
/// Vehicle files (TOML): [`roadwear_io::vehicle_file`], re-exported for the commands.
pub use roadwear_io::vehicle_file;

use std::fmt::Display;
use std::process::ExitCode;

/// Exit code for a failure while running.
pub const EXIT_RUN: u8 = 1;
/// Exit code for bad input (files, flags).
pub const EXIT_INPUT: u8 = 2;

/// The CLI's own errors, classified by exit code.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CliError {
    /// Bad input: unreadable or unparseable file, invalid flag value,
    /// an output that would be overwritten without `--force` (exit code 2).
    #[error("{0}")]
    Input(String),
    /// A failure while running (exit code 1).
    #[error("{0}")]
    Run(String),
}

impl CliError {
    /// A [`CliError::Input`] from any displayable message.
    pub fn input(msg: impl Display) -> Self {
        CliError::Input(msg.to_string())
    }

    /// A [`CliError::Run`] from any displayable message.
    pub fn run(msg: impl Display) -> Self {
        CliError::Run(msg.to_string())
    }

    /// The process exit code for this error.
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Input(_) => EXIT_INPUT,
            CliError::Run(_) => EXIT_RUN,
        }
    }
}

impl From<roadwear::Error> for CliError {
    fn from(e: roadwear::Error) -> Self {
        if library_error_is_input(&e) {
            CliError::Input(e.to_string())
        } else {
            CliError::Run(e.to_string())
        }
    }
}

/// A file refused by a reader is bad input (exit 2), whether it could not be
/// read at all or was read and found wrong (as before the readers moved to
/// `roadwear-io`, every one of their errors is [`CliError::Input`]).
impl From<roadwear_io::FileError> for CliError {
    fn from(e: roadwear_io::FileError) -> Self {
        CliError::Input(e.to_string())
    }
}

/// Whether a library error means the input was bad (exit 2) rather than a run failure.
fn library_error_is_input(e: &roadwear::Error) -> bool {
    matches!(
        e,
        roadwear::Error::InvalidParameter { .. } | roadwear::Error::InvalidProfile { .. }
    )
}

/// The exit code of an error: the first [`CliError`], [`roadwear_io::FileError`]
/// (always bad input, 2) or [`roadwear::Error`] found in its chain decides;
/// anything else is a run failure (1).
pub fn exit_code(err: &anyhow::Error) -> u8 {
    for cause in err.chain() {
        if let Some(e) = cause.downcast_ref::<CliError>() {
            return e.exit_code();
        }
        if cause.downcast_ref::<roadwear_io::FileError>().is_some() {
            return EXIT_INPUT;
        }
        if let Some(e) = cause.downcast_ref::<roadwear::Error>() {
            return if library_error_is_input(e) {
                EXIT_INPUT
            } else {
                EXIT_RUN
            };
        }
    }
    EXIT_RUN
}

/// The error and its causes on one line (`outer: inner: …`), newlines folded.
pub fn one_line_message(err: &anyhow::Error) -> String {
    one_line(&format!("{err:#}"))
}

pub use roadwear_io::one_line;

/// Print `roadwear: error: <message>` on stderr and return the exit code.
pub fn report(err: &anyhow::Error) -> ExitCode {
    eprintln!("roadwear: error: {}", one_line_message(err));
    ExitCode::from(exit_code(err))
}

/// Handle a clap parse error: help and version go to stdout (exit 0) as clap
/// prints them; a usage error is printed on one line as
/// `roadwear: error: …` and the process exits with 2.
pub fn clap_error_exit(err: clap::Error) -> ! {
    use clap::error::ErrorKind;
    match err.kind() {
        ErrorKind::DisplayHelp
        | ErrorKind::DisplayVersion
        | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => err.exit(),
        _ => {
            let rendered = err.to_string();
            // clap's message is: "error: <what>\n[details]\n\nUsage: …\n\nFor more information, try '--help'."
            let what: Vec<&str> = rendered
                .lines()
                .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
                .collect();
            let msg = one_line(&what.join(" "));
            let msg = msg.strip_prefix("error: ").unwrap_or(&msg);
            eprintln!("roadwear: error: {msg} (see --help)");
            std::process::exit(i32::from(EXIT_INPUT));
        }
    }
}

/// On Ctrl-C (SIGINT): delete the temporary files of outputs being
/// written, print `roadwear: interrupted` and exit with 130. Outputs are
/// written by rename, so no target is ever left half-written.
pub fn install_interrupt_handler() {
    let _ = ctrlc::set_handler(|| {
        // A study in progress stops scheduling runs and writes its finished rows.
        if study_out::request_cancel() {
            return;
        }
        output::remove_pending_temp_files();
        eprintln!("roadwear: interrupted");
        std::process::exit(130);
    });
}

/// Replace the default panic message (multi-line, with a backtrace hint)
/// by one line `roadwear: internal error: …`. A panic is a bug; the process
/// still exits with Rust's panic code (101).
pub fn install_panic_hook() {
    std::panic::set_hook(Box::new(|info| {
        let payload = info.payload();
        let msg = if let Some(s) = payload.downcast_ref::<&str>() {
            (*s).to_string()
        } else if let Some(s) = payload.downcast_ref::<String>() {
            s.clone()
        } else {
            "unknown cause".to_string()
        };
        let at = info
            .location()
            .map(|l| format!(" at {}:{}", l.file(), l.line()))
            .unwrap_or_default();
        eprintln!(
            "roadwear: internal error: {}{at} (this is a bug, please report it)",
            one_line(&msg)
        );
    }));
}

#[cfg(test)]
mod unit_tests {
    use super::*;

    #[test]
    fn exit_codes_follow_the_chain() {
        let e = anyhow::Error::new(CliError::input("bad")).context("reading x");
        assert_eq!(exit_code(&e), 2);
        assert_eq!(one_line_message(&e), "reading x: bad");
        let e = anyhow::Error::new(CliError::run("disk full"));
        assert_eq!(exit_code(&e), 1);
        let e = anyhow::Error::new(roadwear::Error::param("dx_m", 0, "> 0"));
        assert_eq!(exit_code(&e), 2);
        let e = anyhow::Error::new(roadwear::Error::Numerical { reason: "x".into() });
        assert_eq!(exit_code(&e), 1);
        let e = anyhow::Error::new(roadwear_io::FileError::read(
            std::path::Path::new("a.csv"),
            "no such file",
        ))
        .context("reading");
        assert_eq!(exit_code(&e), 2);
        assert_eq!(
            one_line_message(&e),
            "reading: a.csv: cannot read: no such file"
        );
        let e = anyhow::anyhow!("other\nthing");
        assert_eq!(exit_code(&e), 1);
        assert_eq!(one_line_message(&e), "other thing");
    }
}
