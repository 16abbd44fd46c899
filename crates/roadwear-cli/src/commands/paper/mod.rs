//! `roadwear paper`: the paper's study (section 5) reproduced and compared.
//!
//! Runs [`Study::paper`] (Table 3-1 truck; IRI 0.5–10 m/km × crossfall 0–5 % ×
//! 40–120 km/h; n = 4) and writes into `--out`:
//!
//! | file | what |
//! | --- | --- |
//! | `runs.csv` | one row per run (speed, crossfall, IRI, seed, realization, criteria) |
//! | `table5_1.csv` | Table 5-1: ours, the paper's, the difference (and with `--realizations` > 1 the t-interval of the mean and the spread of single realizations) |
//! | `table5_1.md` | the same laid out like the paper, the differences, worst and RMS per IRI band |
//! | `figure5_1.svg/.png` | normalized p95 aggregate force, left and right, per speed, one line per crossfall, with the section-5 values |
//! | `figure4_4.svg/.png` | the left aggregate force along the road at 2 m/km, 80 km/h, 2 % with its p95 and the static level |
//! | `summary.json` | inputs, timing, worst/RMS differences, the section-5 values ours vs the paper, lift-off counts |
//! | `report.html` | with `--report`: all of it in one self-contained page (`crate::report::paper`) |
//!
//! Each CSV table has its `NAME.csv.meta.json` sidecar (units, notes), or the
//! notes as `#` lines with `--csv-comments`; `--format parquet|both` writes
//! `runs.parquet` ([`crate::tables`]).
//!
//! The paper's numbers come only from [`roadwear::study`]'s transcription.

mod summary;

use std::path::PathBuf;

use clap::Args;
use roadwear::figures;
use roadwear::paper::{POWER, band_stats, figure_4_4_run, section5, table_rows};
use roadwear::study::{self, PAPER_IRI_M_PER_KM, PAPER_SPEED_KMH, Study};
use roadwear_io::table::meta::Provenance;
use roadwear_io::table::paper::{table5_1, table5_1_md};

use crate::CliError;
use crate::commands::print_stdout;
use crate::output;
use crate::plot;
use crate::study_out::{self, RoadSettings, realizations_arg, threads_arg};
use crate::tables::TableArgs;
use summary::{Fig44Summary, Grid, Inputs, Summary, stdout_summary};

/// Image sizes, pixels.
const FIG51_SIZE: (u32, u32) = (2300, 1000);
const FIG44_SIZE: (u32, u32) = (1600, 650);

/// `roadwear paper`.
#[derive(Debug, Args)]
#[command(after_help = study_out::EXIT_CODES_HELP)]
pub struct PaperArgs {
    /// Output directory (created if missing; must be empty unless --force). Its
    /// files appear together at the end, or not at all after an error or a
    /// second Ctrl-C; one run at a time per directory.
    #[arg(long, short = 'o', value_name = "DIR")]
    pub out: PathBuf,
    /// Independent road realizations per IRI level (seeds SEED, SEED+1, …); tables show their mean.
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = realizations_arg)]
    pub realizations: usize,
    /// First road seed: the same seed gives the same results on every machine and thread count.
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub seed: u64,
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
    /// The vehicle: a file (either form of `roadwear vehicle template`) or a preset
    /// (`roadwear vehicle list`); default: the paper's truck (Table 3-1). The
    /// comparison with the paper's numbers is then a comparison with its truck.
    #[arg(long, value_name = "FILE|PRESET")]
    pub vehicle: Option<String>,
    /// Also write report.html: Table 5-1 beside the paper's, the differences, Figures 5-1 and 4-4, the warnings, in one self-contained page.
    #[arg(long)]
    pub report: bool,
    /// Table formats (`--format`, `--csv-comments`; `table5_1.csv` is always CSV).
    #[command(flatten)]
    pub tables: crate::tables::TableArgs,
}

/// The files `roadwear paper` may write (each table in any of its forms:
/// [`crate::tables`]).
pub fn paper_files() -> Vec<String> {
    let mut v: Vec<String> = ["runs", "failures", "table5_1"]
        .iter()
        .flat_map(|t| TableArgs::all_names(t))
        .collect();
    v.extend(
        [
            "table5_1.md",
            "figure5_1.svg",
            "figure5_1.png",
            "figure4_4.svg",
            "figure4_4.png",
            "summary.json",
            crate::report::REPORT_FILE,
        ]
        .map(String::from),
    );
    v
}

/// Run `roadwear paper`.
pub fn run(args: &PaperArgs) -> anyhow::Result<()> {
    if study::realization_seed(args.seed, args.realizations - 1).is_err() {
        return Err(CliError::input(format!(
            "--seed {} with --realizations {}: the seeds would pass u64::MAX ({}); \
             expected --seed at most {}",
            args.seed,
            args.realizations,
            u64::MAX,
            u64::MAX - (args.realizations as u64 - 1)
        ))
        .into());
    }
    // `--vehicle`: the paper's study with another vehicle (a file or a preset).
    let vehicle = match &args.vehicle {
        None => None,
        Some(spec) => {
            let v = crate::vehicle_file::resolve_vehicle(spec)?;
            roadwear::vehicle::Model::new(&v, 0.0)
                .map_err(|e| anyhow::Error::new(e).context(spec.clone()))?;
            Some(roadwear::study::VehicleCase {
                name: spec.clone(),
                vehicle: v,
            })
        }
    };
    let vehicle_name = vehicle
        .as_ref()
        .map_or(crate::vehicle_file::PRESET_NAME.to_string(), |c| {
            c.name.clone()
        });
    let names = paper_files();
    let check: Vec<&str> = names.iter().map(String::as_str).collect();
    let mut set = output::OutputSet::begin(&args.out, args.force, &check)?;
    let mut study = Study::paper(args.seed, args.realizations);
    if let Some(case) = &vehicle {
        study.vehicles = vec![case.clone()];
    }
    let mut store = study_out::SpillStore::create(&set, study.powers.len(), study.max_wheels())?;
    let exec = study_out::execute(&study, args.threads, args.fail_fast, &mut store)?;
    let interrupted = exec.interrupted;
    let incomplete = exec.ran.cancelled;
    let note = roadwear::study::realization_note(args.seed, args.realizations, true);
    let comments = [
        note.clone(),
        format!(
            "roadwear {} paper --seed {} --realizations {}: Table 3-1 truck, n = 4, normalized by the static \
             aggregate at zero crossfall; rows: speed, crossfall, IRI, realization",
            env!("CARGO_PKG_VERSION"),
            args.seed,
            args.realizations
        ),
    ];
    let tables = study_out::TableOut {
        args: &args.tables,
        who: Provenance::of("paper"),
    };
    let mut res =
        study_out::write_results(&study, &mut store, &mut set, &tables, false, &comments)?;
    drop(store);
    let mut files = std::mem::take(&mut res.files);
    let cells = std::mem::take(&mut res.cells);
    let rows = table_rows(&cells);
    let bands = band_stats(&rows);
    files.extend(args.tables.write(
        &mut set,
        "table5_1",
        false,
        &tables.who,
        &table5_1(&rows, args.realizations, &note),
    )?);
    let mut write = |set: &mut output::OutputSet, name: &str, text: &str| -> anyhow::Result<()> {
        set.write(name, text.as_bytes())?;
        files.push(name.to_string());
        Ok(())
    };
    write(
        &mut set,
        "table5_1.md",
        &table5_1_md(&rows, &bands, args.realizations, &note, interrupted),
    )?;
    let fig51 = figures::paper::figure_5_1(&cells);
    for ext in ["svg", "png"] {
        let name = format!("figure5_1.{ext}");
        plot::render(
            &set.file(&name),
            &fig51,
            (2, PAPER_SPEED_KMH.len()),
            FIG51_SIZE,
        )?;
        files.push(name);
    }
    let fig44 = if incomplete {
        None
    } else {
        let v = vehicle
            .as_ref()
            .map_or_else(roadwear::vehicle::Vehicle::default, |c| c.vehicle.clone());
        match figure_4_4_run(&v, args.seed) {
            Ok(f) => {
                let panel = [figures::paper::figure_4_4(&f)];
                for ext in ["svg", "png"] {
                    let name = format!("figure4_4.{ext}");
                    plot::render(&set.file(&name), &panel, (1, 1), FIG44_SIZE)?;
                    files.push(name);
                }
                Some(f)
            }
            Err(e) => {
                res.failures += 1;
                eprintln!("roadwear: run failed: figure 4-4's run (not drawn): {e}");
                None
            }
        }
    };
    let s5 = section5(&cells);
    if args.report {
        let html = crate::report::paper::build(&crate::report::paper::PaperReport {
            study: &study,
            vehicle: &vehicle_name,
            paper_truck: vehicle
                .as_ref()
                .is_none_or(|c| c.vehicle == roadwear::vehicle::Vehicle::default()),
            rows: &rows,
            bands: &bands,
            section5: &s5,
            figure5_1: (&fig51, (2, PAPER_SPEED_KMH.len()), FIG51_SIZE),
            figure4_4: fig44.as_ref().map(|f| (f, FIG44_SIZE)),
            results: &res,
            total_rows: exec.ran.total_rows,
            interrupted,
            note: &note,
        })?;
        set.write(crate::report::REPORT_FILE, html.as_bytes())?;
        files.push(crate::report::REPORT_FILE.to_string());
    }
    files.push("summary.json".into());
    let summary = Summary {
        command: format!("roadwear {} paper", env!("CARGO_PKG_VERSION")),
        inputs: Inputs {
            seed: args.seed,
            realizations: args.realizations,
            grid: Grid {
                vehicle: vehicle_name.clone(),
                speeds_kmh: study.speeds_kmh.clone(),
                crossfalls_pct: study.crossfalls_pct.clone(),
                iri_m_per_km: PAPER_IRI_M_PER_KM.to_vec(),
                power: POWER,
                road: RoadSettings::from(&study.road_spec),
            },
        },
        threads: exec.threads,
        rows: res.rows,
        total_rows: exec.ran.total_rows,
        interrupted,
        failed_runs: res.failures,
        stopped_at_first_failure: incomplete && !interrupted,
        elapsed_s: exec.elapsed_s,
        table5_1_abs_diff_pp: bands.clone(),
        section5_p95_norm: s5.clone(),
        nonlinear_runs: res.nonlinear_runs,
        rows_with_liftoff: res.rows_with_liftoff,
        warning_rows: res.warning_counts().into_iter().collect(),
        figure4_4: fig44.as_ref().map(|f| Fig44Summary {
            seed: f.seed,
            p95_norm_left: f.p95_norm_left,
            static_norm_left: f.static_norm_left,
        }),
        note: note.clone(),
        files: files.clone(),
    };
    set.write("summary.json", study_out::json_text(&summary)?.as_bytes())?;
    set.commit()?;
    if let Some(line) = res.warning_line() {
        eprintln!("roadwear: warning: {line}");
    }

    print_stdout(&stdout_summary(&summary, &args.out.display().to_string()))?;
    if interrupted {
        study_out::exit_interrupted(res.rows, exec.ran.total_rows, &args.out);
    }
    study_out::failed_runs_error(res.failures, &args.out)
}
