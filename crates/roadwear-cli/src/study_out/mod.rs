//! What `roadwear paper` and `roadwear sweep` share: running a study with a
//! progress bar and Ctrl-C, and writing its results.
//!
//! - [`execute`] runs a [`Study`](roadwear::study::Study) on rayon (optionally on `--threads N`), shows
//!   an indicatif bar on stderr (hidden when stderr is not a terminal) and
//!   turns the first Ctrl-C into a cancel request: the runs in flight finish,
//!   the finished rows come back, and the command writes them before
//!   [`exit_interrupted`] (exit code 130). A second Ctrl-C, or one while the
//!   files are written, exits at once and leaves no output at all (the
//!   command's [`OutputSet`](crate::output::OutputSet) is rolled back).
//! - [`execute`] runs the study into a [`SpillStore`] (a scratch file in the
//!   command's [`OutputSet`](crate::output::OutputSet): memory does not grow with the realization count)
//!   and [`write_results`] reads it back in the study's order, writing
//!   `runs.csv` (one row per run and force exponent) as it goes and the failed
//!   runs into `failures.csv`; `cells.csv` ([`roadwear_io::table::study::cells_table`]: mean, 95 % t-interval of the
//!   mean, empty for one realization, and 2.5–97.5 % spread of single
//!   realizations per cell). Both print numbers in the shortest round-trip form, so a file read
//!   back gives the computed values exactly and the same inputs give the same
//!   bytes whatever the thread count.

mod results;
mod run;
pub mod shard;
mod spill;

pub use results::*;
pub use run::*;
pub use spill::*;

use std::io::Write as _;
use std::path::Path;

use roadwear::road::RoadSpec;
use serde::Serialize;

use crate::CliError;

/// Exit code after Ctrl-C: 128 + SIGINT, as shells report an interrupted command.
pub const EXIT_INTERRUPTED: i32 = 130;

/// The exit codes of `paper` and `sweep`, for `--help`.
pub const EXIT_CODES_HELP: &str = "Exit codes: 0 every run finished; 1 some runs failed (every other \
    row is written, the failures are in failures.csv) or a failure while running; 2 bad input; \
    130 Ctrl-C (first press: the finished rows are written; second press: nothing is written).";

/// Most worker threads `--threads` accepts.
pub const MAX_THREADS: usize = 1024;

/// Most realizations (the library's own limit).
pub const MAX_REALIZATIONS: usize = roadwear::limits::MAX_REALIZATIONS;

/// clap value parser: a thread count 1..=[`MAX_THREADS`].
pub fn threads_arg(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(n) if (1..=MAX_THREADS).contains(&n) => Ok(n),
        _ => Err(format!(
            "expected a whole number of threads from 1 to {MAX_THREADS}"
        )),
    }
}

/// clap value parser: a realization count 1..=[`MAX_REALIZATIONS`].
pub fn realizations_arg(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(n) if (1..=MAX_REALIZATIONS).contains(&n) => Ok(n),
        _ => Err(format!(
            "expected a whole number from 1 to {MAX_REALIZATIONS}"
        )),
    }
}

/// After writing the finished rows of an interrupted study: say how far it
/// got and exit with [`EXIT_INTERRUPTED`].
pub fn exit_interrupted(rows: usize, total_rows: usize, out_dir: &Path) -> ! {
    let _ = std::io::stdout().flush();
    eprintln!(
        "roadwear: interrupted: {rows} of {total_rows} rows written to {}",
        out_dir.display()
    );
    std::process::exit(EXIT_INTERRUPTED);
}

/// After a study's files are in place: `Ok` if no run failed, else the error
/// (exit code 1) saying how many failed and where they are listed.
pub fn failed_runs_error(failures: usize, out_dir: &Path) -> anyhow::Result<()> {
    if failures == 0 {
        return Ok(());
    }
    Err(CliError::run(format!(
        "{failures} run{} failed (listed above and in {}); every other row is written",
        if failures == 1 { "" } else { "s" },
        out_dir.join("failures.csv").display()
    ))
    .into())
}

/// Pretty JSON with a final newline.
pub fn json_text<T: Serialize>(value: &T) -> Result<String, CliError> {
    serde_json::to_string_pretty(value)
        .map(|s| s + "\n")
        .map_err(|e| CliError::run(format!("cannot encode the summary: {e}")))
}

/// The synthesis settings of a study, for summaries.
#[derive(Debug, Clone, Serialize)]
pub struct RoadSettings {
    /// Evaluated length, m.
    pub length_m: f64,
    /// Road before the evaluated section, m.
    pub lead_in_m: f64,
    /// Sample spacing, m.
    pub dx_m: f64,
    /// ISO 8608 waviness.
    pub waviness: f64,
    /// Distance between the tracks, m.
    pub track_width_m: f64,
    /// Coherence model between the tracks.
    pub coherence: &'static str,
    /// Synthesis band, cycles/m.
    pub band_cycles_per_m: (f64, f64),
}

impl From<&RoadSpec> for RoadSettings {
    fn from(s: &RoadSpec) -> Self {
        RoadSettings {
            length_m: s.length_m,
            lead_in_m: s.lead_in_m,
            dx_m: s.dx_m,
            waviness: s.waviness,
            track_width_m: s.track_width_m,
            coherence: s.coherence.name(),
            band_cycles_per_m: s.band_cycles_per_m,
        }
    }
}

#[cfg(test)]
mod unit_tests {
    use super::*;

    #[test]
    fn parsers_bound_counts() {
        assert_eq!(threads_arg("2"), Ok(2));
        assert!(threads_arg("0").is_err());
        assert!(threads_arg("x").is_err());
        assert_eq!(realizations_arg("5"), Ok(5));
        assert!(realizations_arg("0").is_err());
        assert!(realizations_arg("100001").is_err());
    }
}
