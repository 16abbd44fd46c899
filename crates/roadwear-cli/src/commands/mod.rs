//! Subcommands.
//!
//! Adding one (say `vehicle`): write `commands/vehicle.rs` with a clap
//! `Args`/`Subcommand` type and `pub fn run(args) -> anyhow::Result<()>`,
//! then add `pub mod vehicle;`, a variant to [`Command`] and an arm to
//! [`Command::run`]. Return [`crate::CliError::Input`] for bad input (exit
//! 2) and anything else for run failures (exit 1); `main` does the rest.

pub mod merge;
pub mod network;
pub mod network_shard;
pub mod paper;
pub mod road;
pub mod sensitivity;
pub mod simulate;
pub mod sweep;
pub mod vehicle;

use std::io::Write;

use clap::{Parser, Subcommand};

/// Dynamic road wear of a rigid 4x2 heavy vehicle on dual-track roads with crossfall.
#[derive(Debug, Parser)]
#[command(name = "roadwear", version, about, propagate_version = true)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The top-level subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Road profiles: synthesize (ISO 8608) and analyze (IRI, PSD, class, coherence).
    #[command(subcommand)]
    Road(road::RoadCommand),
    /// The truck: parameters, static loads and modes; a vehicle-file template.
    #[command(subcommand)]
    Vehicle(vehicle::VehicleCommand),
    /// Drive the truck over a road: tyre forces, damage criteria, plots.
    Simulate(simulate::SimulateArgs),
    /// Reproduce the paper's study (Table 5-1, Figures 4-4 and 5-1) and compare with it.
    Paper(paper::PaperArgs),
    /// Run a study file: vehicles × roads × speeds × crossfalls × force exponents.
    Sweep(sweep::SweepArgs),
    /// Join the shards of a study (`sweep|paper --shard I/N`) into the unsharded run's files.
    Merge(merge::MergeArgs),
    /// Run a road network's sections under a fleet: segments, fleet ESALs per day, maps, GeoJSON.
    Network(network::NetworkArgs),
    /// Which vehicle keys matter: one-at-a-time elasticities (tornado) and Morris μ*, μ, σ.
    Sensitivity(sensitivity::SensitivityArgs),
}

impl Command {
    /// Run the subcommand.
    pub fn run(self) -> anyhow::Result<()> {
        match self {
            Command::Road(cmd) => road::run(cmd),
            Command::Vehicle(cmd) => vehicle::run(cmd),
            Command::Simulate(args) => simulate::run(&args),
            Command::Paper(args) => paper::run(&args),
            Command::Sweep(args) => sweep::run(&args),
            Command::Merge(args) => merge::run(&args),
            Command::Network(args) => network::run(&args),
            Command::Sensitivity(args) => sensitivity::run(&args),
        }
    }
}

/// clap value parser: a finite number > 0.
pub fn positive_f64(s: &str) -> Result<f64, String> {
    let v = number(s)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err("expected a finite number > 0".into())
    }
}

/// clap value parser: a finite number ≥ 0.
pub fn non_negative_f64(s: &str) -> Result<f64, String> {
    let v = number(s)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err("expected a finite number ≥ 0".into())
    }
}

/// clap value parser: any finite number.
pub fn finite_f64(s: &str) -> Result<f64, String> {
    number(s)
}

fn number(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err("expected a finite number".into()),
        Err(_) => Err("expected a number".into()),
    }
}

/// Print `text` on stdout; a closed pipe (`roadwear … | head`) is not an error.
pub fn print_stdout(text: &str) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(crate::CliError::run(format!("cannot write to stdout: {e}")).into()),
    }
}

#[cfg(test)]
mod unit_tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn cli_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn number_parsers() {
        assert_eq!(positive_f64("0.05"), Ok(0.05));
        assert!(positive_f64("0").is_err());
        assert!(positive_f64("-1").is_err());
        assert!(positive_f64("nan").is_err());
        assert!(positive_f64("x").is_err());
        assert_eq!(non_negative_f64("0"), Ok(0.0));
        assert!(non_negative_f64("-0.5").is_err());
        assert_eq!(finite_f64("-3"), Ok(-3.0));
    }
}
