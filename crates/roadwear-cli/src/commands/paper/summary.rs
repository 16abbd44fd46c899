//! `roadwear paper`'s `summary.json` and the lines it prints on stdout.

use std::fmt::Write as _;

use roadwear::paper::{BandStat, Section5};
use serde::Serialize;

use crate::formats::fmt_f64;
use crate::study_out::RoadSettings;

/// The study's grid, for the summary.
#[derive(Debug, Clone, Serialize)]
pub(super) struct Grid {
    pub(super) vehicle: String,
    pub(super) speeds_kmh: Vec<f64>,
    pub(super) crossfalls_pct: Vec<f64>,
    pub(super) iri_m_per_km: Vec<f64>,
    pub(super) power: f64,
    pub(super) road: RoadSettings,
}

#[derive(Debug, Clone, Serialize)]
pub(super) struct Inputs {
    pub(super) seed: u64,
    pub(super) realizations: usize,
    pub(super) grid: Grid,
}

#[derive(Debug, Clone, Serialize)]
pub(super) struct Fig44Summary {
    pub(super) seed: u64,
    pub(super) p95_norm_left: f64,
    pub(super) static_norm_left: f64,
}

#[derive(Debug, Clone, Serialize)]
pub(crate) struct Summary {
    pub(super) command: String,
    pub(super) inputs: Inputs,
    pub(super) rows: usize,
    pub(super) total_rows: usize,
    pub(super) interrupted: bool,
    /// Runs that failed (listed in failures.csv).
    pub(super) failed_runs: usize,
    /// `--fail-fast` stopped the study at a failed run.
    pub(super) stopped_at_first_failure: bool,
    pub(super) table5_1_abs_diff_pp: Vec<BandStat>,
    pub(super) section5_p95_norm: Vec<Section5>,
    pub(super) nonlinear_runs: usize,
    pub(super) rows_with_liftoff: usize,
    /// Rows raising each kind of warning (the `warnings` column of runs.csv), as `simulate`'s.
    pub(super) warning_rows: std::collections::BTreeMap<&'static str, usize>,
    pub(super) figure4_4: Option<Fig44Summary>,
    pub(super) note: String,
    pub(super) files: Vec<String>,
}

/// The few lines printed on stdout.
/// `timing`: the runs' wall time, s, and threads (None after a merge).
pub(super) fn stdout_summary(s: &Summary, dir: &str, timing: Option<(f64, usize)>) -> String {
    let mut o = String::new();
    let g = &s.inputs.grid;
    let took = match timing {
        Some((t, n)) => format!(
            " in {t:.2} s on {n} thread{}",
            if n == 1 { "" } else { "s" }
        ),
        None => " merged from shards".to_string(),
    };
    let _ = writeln!(
        o,
        "paper{}: {} of {} rows ({} speeds x {} crossfalls x {} IRI levels x {} realization{}, seed {}){took}; \
         {} needed a full nonlinear run (lift-off, friction or damper asymmetry)",
        if s.interrupted { " (interrupted)" } else { "" },
        s.rows,
        s.total_rows,
        g.speeds_kmh.len(),
        g.crossfalls_pct.len(),
        g.iri_m_per_km.len(),
        s.inputs.realizations,
        if s.inputs.realizations == 1 { "" } else { "s" },
        s.inputs.seed,
        s.nonlinear_runs
    );
    let bands: Vec<String> = s
        .table5_1_abs_diff_pp
        .iter()
        .map(|b| {
            format!(
                "{}: worst {:.2}, RMS {:.2}",
                b.band, b.worst_abs_diff_pp, b.rms_diff_pp
            )
        })
        .collect();
    let _ = writeln!(
        o,
        "Table 5-1, |ours - paper| (points{}): {}",
        if s.interrupted {
            ", finished cells only"
        } else {
            ""
        },
        bands.join("; ")
    );
    let _ = writeln!(
        o,
        "section 5, normalized p95 aggregate force, ours (paper, difference):"
    );
    if s.section5_p95_norm.is_empty() {
        let _ = writeln!(o, "  (not reached before the interruption)");
    }
    for v in &s.section5_p95_norm {
        let _ = writeln!(
            o,
            "  {} km/h, {} m/km, {} %: left {:.3} ({}, {:+.1} %), right {:.3} ({}, {:+.1} %)",
            fmt_f64(v.speed_kmh),
            fmt_f64(v.iri_m_per_km),
            fmt_f64(v.crossfall_pct),
            v.left.ours,
            fmt_f64(v.left.paper),
            v.left.diff_pct,
            v.right.ours,
            fmt_f64(v.right.paper),
            v.right.diff_pct
        );
    }
    let _ = writeln!(o, "wrote {dir}: {}", s.files.join(" "));
    o
}
