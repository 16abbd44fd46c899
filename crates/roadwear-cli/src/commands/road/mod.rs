//! `roadwear road generate` and `roadwear road analyze` (MODEL.md 2).

mod analyze;
mod generate;
mod report;

pub use analyze::*;
pub use generate::*;
pub use report::*;

use clap::{Subcommand, ValueEnum};
use roadwear::road::{Coherence, IsoClass, Profile};

/// `roadwear road …`
#[derive(Debug, Subcommand)]
pub enum RoadCommand {
    /// Synthesize a dual-track ISO 8608 road profile (CSV or ERD).
    Generate(GenerateArgs),
    /// IRI, PSD, ISO 8608 class and track coherence of a profile file.
    Analyze(AnalyzeArgs),
}

/// Run a `road` subcommand.
pub fn run(cmd: RoadCommand) -> anyhow::Result<()> {
    match cmd {
        RoadCommand::Generate(args) => run_generate(&args),
        RoadCommand::Analyze(args) => run_analyze(&args),
    }
}

/// Coherence model between the two tracks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CoherenceArg {
    /// Homogeneous isotropic surface (MODEL.md 2.3).
    Isotropic,
    /// Independent tracks.
    Independent,
    /// The same profile under both wheels.
    Identical,
}

impl From<CoherenceArg> for Coherence {
    fn from(c: CoherenceArg) -> Self {
        match c {
            CoherenceArg::Isotropic => Coherence::Isotropic,
            CoherenceArg::Independent => Coherence::Independent,
            CoherenceArg::Identical => Coherence::Identical,
        }
    }
}

pub(super) fn parse_class(s: &str) -> Result<IsoClass, String> {
    IsoClass::from_letter(s).ok_or_else(|| "expected an ISO 8608 class letter A..H".to_string())
}

/// The evaluated section's sample range: `requested`, else the profile's
/// recorded section, else all of it.
pub(super) fn section_range(
    p: &Profile,
    requested: Option<(f64, f64)>,
) -> Result<(usize, usize), roadwear::Error> {
    match requested.or(p.section_m) {
        Some((a, b)) => p.index_range(a, b),
        None => Ok((0, p.len() - 1)),
    }
}

/// `FROM_M:TO_M`.
pub(super) fn parse_section_arg(s: &str) -> Result<(f64, f64), String> {
    let (a, b) = s
        .split_once(':')
        .ok_or("expected FROM_M:TO_M, e.g. 100:1100")?;
    let a = super::finite_f64(a).map_err(|e| format!("FROM_M: {e}"))?;
    let b = super::finite_f64(b).map_err(|e| format!("TO_M: {e}"))?;
    if a < b {
        Ok((a, b))
    } else {
        Err("expected FROM_M < TO_M".into())
    }
}

#[cfg(test)]
mod unit_tests {
    use super::*;

    #[test]
    fn section_flag() {
        assert_eq!(parse_section_arg("100:1100"), Ok((100.0, 1100.0)));
        assert_eq!(parse_section_arg("-5:5"), Ok((-5.0, 5.0)));
        assert!(parse_section_arg("5:1").is_err());
        assert!(parse_section_arg("5").is_err());
        assert!(parse_section_arg("a:1").is_err());
    }
}
