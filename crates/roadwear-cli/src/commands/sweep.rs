//! `roadwear sweep STUDY.toml`: a full-factorial study from a TOML file.
//!
//! The file (documented in `examples/study.toml`):
//!
//! ```toml
//! speeds_kmh = [60, 80, 100]
//! crossfalls_pct = [0, 2, 4]
//! powers = [4]            # default [4]
//! realizations = 2        # default 1
//! seed = 1                # default 1
//! vehicles = []           # vehicle files, relative to this file; default: Table 3-1
//! [roads]
//! iri_m_per_km = [1, 2, 4]
//! classes = ["B", "C"]
//! gd0_m3 = []
//! files = []              # CSV/ERD profiles, relative to this file
//! [road]                  # synthesis settings (defaults: RoadSpec::default())
//! length_m = 1000
//! lead_in_m = 100
//! dx_m = 0.05
//! waviness = 2
//! track_width_m = 2
//! coherence = "isotropic" # or "independent", "identical"
//! ```
//!
//! The file's schema, defaults and checks are [`roadwear_io::study_file`]:
//! every key is checked; an error is one line naming the file, the line and
//! the key. This module parses the arguments, runs the study and writes
//! `runs.csv`, `cells.csv` (each with its `.csv.meta.json`; or `.parquet`:
//! [`crate::tables`]), `summary.json` and `figure.svg`/`.png` into `--out`.
//!
//! With `--shard I/N` (or `auto`) it runs a deterministic 1/N of the study's
//! tasks and writes a shard folder ([`crate::study_out::shard`]); `roadwear
//! merge` ([`super::merge`]) writes the same files from the N shards with
//! [`write_outputs`], byte for byte those of the unsharded run.
//!
//! With `--report`, also `report.html` ([`crate::report::sweep`]).

use std::fmt::Write as _;
use std::path::PathBuf;

use clap::Args;
use roadwear::study::{RoadCase, RunStore, Shard};
use roadwear_io::study_file::{StudyFile, load_study};
use roadwear_io::table::meta::Provenance;
use roadwear_io::table::study::cells_table;
use serde::Serialize;

use super::print_stdout;
use crate::CliError;
use crate::formats::fmt_f64;
use crate::output;
use crate::plot;
use crate::study_out::{self, RoadSettings, shard, threads_arg};
use crate::tables::TableArgs;

/// `roadwear sweep`.
#[derive(Debug, Args)]
#[command(after_help = study_out::EXIT_CODES_HELP)]
pub struct SweepArgs {
    /// Study file (TOML; see examples/study.toml).
    #[arg(value_name = "STUDY.toml")]
    pub study: PathBuf,
    /// Output directory (created if missing; must be empty unless --force). Its
    /// files appear together at the end, or not at all after an error or a
    /// second Ctrl-C; one run at a time per directory.
    #[arg(long, short = 'o', value_name = "DIR")]
    pub out: PathBuf,
    /// Worker threads (default: one per core).
    #[arg(long, value_name = "N", value_parser = threads_arg)]
    pub threads: Option<usize>,
    /// Write into a non-empty output directory (files of the same names are replaced).
    #[arg(long)]
    pub force: bool,
    /// Stop at the first failed run. Default: keep going; every other run is
    /// finished and written, the failed runs are listed (vehicle, road, speed,
    /// crossfall, realization, seed, reason) on stderr and in failures.csv, and
    /// the exit code is 1.
    #[arg(long)]
    pub fail_fast: bool,
    /// Also write report.html: the inputs, the cells, the figure and the warnings in one self-contained page.
    #[arg(long)]
    pub report: bool,
    /// Table formats (`--format`, `--csv-comments`).
    #[command(flatten)]
    pub tables: crate::tables::TableArgs,
    /// Sharding for clusters.
    #[command(flatten)]
    pub shard: shard::ShardOpts,
}

/// The files `roadwear sweep` may write (each table in any of its forms:
/// [`crate::tables`]).
pub fn sweep_files() -> Vec<String> {
    let mut v: Vec<String> = ["runs", "failures", "cells"]
        .iter()
        .flat_map(|t| TableArgs::all_names(t))
        .collect();
    v.extend(
        [
            "figure.svg",
            "figure.png",
            "summary.json",
            crate::report::REPORT_FILE,
        ]
        .map(String::from),
    );
    v
}

#[derive(Debug, Clone, Serialize)]
struct Inputs {
    vehicles: Vec<String>,
    roads: Vec<String>,
    road_files: Vec<String>,
    speeds_kmh: Vec<f64>,
    crossfalls_pct: Vec<f64>,
    powers: Vec<f64>,
    realizations: usize,
    seed: u64,
    road: RoadSettings,
}

#[derive(Debug, Clone, Serialize)]
struct RoadIri {
    road: String,
    iri_left_m_per_km: f64,
    iri_right_m_per_km: f64,
}

#[derive(Debug, Clone, Serialize)]
pub(crate) struct Highest {
    vehicle: String,
    road: String,
    speed_kmh: f64,
    crossfall_pct: f64,
    power: f64,
    p95_norm_left: f64,
    p95_norm_right: f64,
}

/// `summary.json`. No wall time or thread count (stdout has them): the file is
/// the same bytes for a whole run and for its shards merged.
#[derive(Debug, Clone, Serialize)]
struct Summary {
    command: String,
    study_file: String,
    inputs: Inputs,
    rows: usize,
    total_rows: usize,
    interrupted: bool,
    /// Runs that failed (listed in failures.csv).
    failed_runs: usize,
    /// `--fail-fast` stopped the study at a failed run.
    stopped_at_first_failure: bool,
    cells: usize,
    nonlinear_runs: usize,
    rows_with_liftoff: usize,
    /// Rows raising each kind of warning (the `warnings` column of runs.csv), as `simulate`'s.
    warning_rows: std::collections::BTreeMap<&'static str, usize>,
    road_iri_m_per_km: Vec<RoadIri>,
    highest_p95_norm_left: Option<Highest>,
    note: String,
    files: Vec<String>,
}

/// How the study's runs went, for the summary.
#[derive(Debug, Clone)]
pub(crate) struct Status {
    /// Ctrl-C cut it short.
    pub(crate) interrupted: bool,
    /// `--fail-fast` stopped it at a failed run.
    pub(crate) stopped_at_first_failure: bool,
    /// Some run was not run (cancelled by either).
    pub(crate) incomplete: bool,
    /// With `--report`: the study file as given, for `report.html` (`roadwear
    /// merge` writes none: its inputs are the shards).
    pub(crate) report: Option<std::path::PathBuf>,
}

/// What [`write_outputs`] wrote.
pub(crate) struct Written {
    pub(crate) rows: usize,
    pub(crate) total_rows: usize,
    pub(crate) failures: usize,
    pub(crate) nonlinear_runs: usize,
    pub(crate) highest: Option<Highest>,
    pub(crate) files: Vec<String>,
    pub(crate) warning_line: Option<String>,
}

/// Run `roadwear sweep`.
pub fn run(args: &SweepArgs) -> anyhow::Result<()> {
    let shard = args.shard.resolve()?;
    let file = load_study(&args.study)?;
    if let Some(shard) = shard {
        return run_shard(args, &file, shard);
    }
    let names = sweep_files();
    let check: Vec<&str> = names.iter().map(String::as_str).collect();
    let set = output::OutputSet::begin(&args.out, args.force, &check)?;
    let study = &file.study;
    let mut store = study_out::SpillStore::create(&set, study.powers.len(), study.max_wheels())?;
    let exec = study_out::execute(study, args.threads, args.fail_fast, &mut store)?;
    let interrupted = exec.interrupted;
    let status = Status {
        interrupted,
        stopped_at_first_failure: exec.ran.cancelled && !interrupted,
        incomplete: exec.ran.cancelled,
        report: args.report.then(|| args.study.clone()),
    };
    let label = args.study.display().to_string();
    let w = write_outputs(&file, &label, &args.tables, &mut store, set, status)?;
    drop(store);
    if let Some(line) = &w.warning_line {
        eprintln!("roadwear: warning: {line}");
    }

    let mut o = String::new();
    let _ = writeln!(
        o,
        "sweep{}: {} of {} rows ({} vehicle(s) x {} road(s) x {} speed(s) x {} crossfall(s) x {} exponent(s), \
         {} realization(s) of the synthetic roads) in {:.2} s on {} thread(s); {} needed a full nonlinear run (lift-off, friction or damper asymmetry)",
        if interrupted { " (interrupted)" } else { "" },
        w.rows,
        w.total_rows,
        study.vehicles.len(),
        study.roads.len(),
        study.speeds_kmh.len(),
        study.crossfalls_pct.len(),
        study.powers.len(),
        study.realizations,
        exec.elapsed_s,
        exec.threads,
        w.nonlinear_runs
    );
    highest_line(&mut o, &w);
    let dir = &args.out;
    let _ = writeln!(o, "wrote {}: {}", dir.display(), w.files.join(" "));
    print_stdout(&o)?;
    if interrupted {
        study_out::exit_interrupted(w.rows, w.total_rows, dir);
    }
    study_out::failed_runs_error(w.failures, dir)
}

/// The stdout line on the highest left p95.
pub(crate) fn highest_line(o: &mut String, w: &Written) {
    if let Some(h) = &w.highest {
        let _ = writeln!(
            o,
            "highest left p95 / static: {:.3} ({}, {}, {} km/h, {} %, n = {}; right {:.3})",
            h.p95_norm_left,
            h.vehicle,
            h.road,
            fmt_f64(h.speed_kmh),
            fmt_f64(h.crossfall_pct),
            fmt_f64(h.power),
            h.p95_norm_right
        );
    }
}

/// The `#` lines of the sweep's tables (`label`: the study file as given).
fn comments(study: &roadwear::study::Study, label: &str) -> [String; 2] {
    [
        roadwear::study::realization_note(study.seed, study.realizations, false),
        format!(
            "roadwear {} sweep {label}: p95 normalized by the static aggregate at zero crossfall",
            env!("CARGO_PKG_VERSION"),
        ),
    ]
}

/// Write every file of a sweep from the study's runs in `store` (a whole run's,
/// or merged shards') and commit `set`: the same bytes whichever it was.
/// `label` is the study file as given on the command line; `table_args` the table
/// flags (`--format`, `--csv-comments`).
pub(crate) fn write_outputs<S: RunStore<Error = CliError>>(
    file: &StudyFile,
    label: &str,
    table_args: &TableArgs,
    store: &mut S,
    mut set: output::OutputSet,
    status: Status,
) -> anyhow::Result<Written> {
    let study = &file.study;
    let note = roadwear::study::realization_note(study.seed, study.realizations, false);
    let comments = comments(study, label);
    let tables = study_out::TableOut {
        args: table_args,
        who: Provenance::of("sweep"),
    };
    let res = study_out::write_results(study, store, &mut set, &tables, true, &comments)?;
    let mut files = res.files.clone();
    let cells = &res.cells;
    let iri = &res.iri;
    let cells_t = cells_table(cells, iri, &comments);
    files.extend(table_args.write(&mut set, "cells", true, &tables.who, &cells_t)?);
    let (panels, layout) = roadwear::figures::sweep::figure(study, cells, iri);
    let size = (
        (layout.1 as u32 * 620).clamp(700, 4000),
        (layout.0 as u32 * 480).clamp(480, 4000),
    );
    for ext in ["svg", "png"] {
        let name = format!("figure.{ext}");
        plot::render(&set.file(&name), &panels, layout, size)?;
        files.push(name);
    }
    if let Some(study_file) = &status.report {
        let html = crate::report::sweep::build(&crate::report::sweep::SweepReport {
            study_file,
            study,
            cells: &cells_t,
            figure: (&panels, layout, size),
            results: &res,
            total_rows: study.row_count(),
            interrupted: status.interrupted,
        })?;
        set.write(crate::report::REPORT_FILE, html.as_bytes())?;
        files.push(crate::report::REPORT_FILE.to_string());
    }
    files.push("summary.json".to_string());
    let highest = cells
        .iter()
        .max_by(|a, b| a.p95_norm_left.mean.total_cmp(&b.p95_norm_left.mean))
        .map(|c| Highest {
            vehicle: c.vehicle.clone(),
            road: c.road.clone(),
            speed_kmh: c.speed_kmh,
            crossfall_pct: c.crossfall_pct,
            power: c.power,
            p95_norm_left: c.p95_norm_left.mean,
            p95_norm_right: c.p95_norm_right.mean,
        });
    let summary = Summary {
        command: format!("roadwear {} sweep", env!("CARGO_PKG_VERSION")),
        study_file: label.to_string(),
        inputs: Inputs {
            vehicles: study.vehicles.iter().map(|v| v.name.clone()).collect(),
            roads: study.roads.iter().map(RoadCase::label).collect(),
            road_files: file.road_files.clone(),
            speeds_kmh: study.speeds_kmh.clone(),
            crossfalls_pct: study.crossfalls_pct.clone(),
            powers: study.powers.clone(),
            realizations: study.realizations,
            seed: study.seed,
            road: RoadSettings::from(&study.road_spec),
        },
        rows: res.rows,
        total_rows: study.row_count(),
        interrupted: status.interrupted,
        failed_runs: res.failures,
        stopped_at_first_failure: status.stopped_at_first_failure,
        cells: cells.len(),
        nonlinear_runs: res.nonlinear_runs,
        rows_with_liftoff: res.rows_with_liftoff,
        warning_rows: res.warning_counts().into_iter().collect(),
        road_iri_m_per_km: iri
            .iter()
            .map(|(road, l, r)| RoadIri {
                road: road.clone(),
                iri_left_m_per_km: *l,
                iri_right_m_per_km: *r,
            })
            .collect(),
        highest_p95_norm_left: highest.clone(),
        note,
        files: files.clone(),
    };
    set.write("summary.json", study_out::json_text(&summary)?.as_bytes())?;
    set.commit()?;
    Ok(Written {
        rows: res.rows,
        total_rows: summary.total_rows,
        failures: res.failures,
        nonlinear_runs: res.nonlinear_runs,
        highest,
        files,
        warning_line: res.warning_line(),
    })
}

/// The identity of a study file's study, as shards record it.
pub(crate) fn identity(file: &StudyFile) -> String {
    shard::study_identity(&file.study, &file.road_files)
}

/// `roadwear sweep --shard I/N`: run the shard's tasks and write the shard folder.
fn run_shard(args: &SweepArgs, file: &StudyFile, shard: Shard) -> anyhow::Result<()> {
    let study_path = std::path::absolute(&args.study)
        .map_err(|e| CliError::input(format!("{}: {e}", args.study.display())))?;
    let label = args.study.display().to_string();
    let job = shard::ShardJob {
        command: "sweep",
        study: &file.study,
        study_file: label.clone(),
        study_path: study_path.display().to_string(),
        identity: identity(file),
        paper: None,
        labels: true,
        comments: comments(&file.study, &label).to_vec(),
        tables: args.tables.clone(),
    };
    shard::run_shard(
        &job,
        shard,
        &args.out,
        args.force,
        args.threads,
        args.fail_fast,
    )
}

#[cfg(test)]
mod unit_tests {
    /// The study file's limits are the commands' own.
    #[test]
    fn study_file_limits_are_the_commands() {
        use roadwear_io::study_file as sf;
        assert_eq!(sf::MAX_SPEED_KMH, super::super::simulate::MAX_SPEED_KMH);
        assert_eq!(sf::MAX_POWER, super::super::simulate::MAX_POWER);
        assert_eq!(sf::MAX_REALIZATIONS, crate::study_out::MAX_REALIZATIONS);
    }
}
