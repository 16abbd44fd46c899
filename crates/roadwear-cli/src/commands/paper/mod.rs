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
//! | `summary.json` | inputs, worst/RMS differences, the section-5 values ours vs the paper, lift-off counts (no timing: stdout has it, and the file is the same bytes for a whole run and for its shards merged by `roadwear merge`) |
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
use crate::commands::sweep;
use crate::output;
use crate::plot;
use crate::study_out::{self, RoadSettings, realizations_arg, threads_arg};
use crate::tables::TableArgs;
pub(crate) use summary::Summary;
use summary::{Fig44Summary, Grid, Inputs, stdout_summary};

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
    /// Sharding for clusters.
    #[command(flatten)]
    pub shard: study_out::shard::ShardOpts,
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

/// The paper's study with `--vehicle` (a file or a preset; `vehicle_path` reads
/// the file from there instead, for merge), its vehicle case, and the vehicle's name.
pub(crate) fn paper_study(
    seed: u64,
    realizations: usize,
    vehicle: Option<&str>,
    vehicle_path: Option<&str>,
) -> anyhow::Result<(Study, Option<roadwear::study::VehicleCase>, String)> {
    if study::realization_seed(seed, realizations - 1).is_err() {
        return Err(CliError::input(format!(
            "--seed {seed} with --realizations {realizations}: the seeds would pass u64::MAX ({}); \
             expected --seed at most {}",
            u64::MAX,
            u64::MAX - (realizations as u64 - 1)
        ))
        .into());
    }
    // `--vehicle`: the paper's study with another vehicle (a file or a preset).
    let vehicle = match vehicle {
        None => None,
        Some(spec) => {
            let v = crate::vehicle_file::resolve_vehicle(vehicle_path.unwrap_or(spec))?;
            roadwear::vehicle::Model::new(&v, 0.0)
                .map_err(|e| anyhow::Error::new(e).context(spec.to_string()))?;
            Some(roadwear::study::VehicleCase {
                name: spec.to_string(),
                vehicle: v,
            })
        }
    };
    let vehicle_name = vehicle
        .as_ref()
        .map_or(crate::vehicle_file::PRESET_NAME.to_string(), |c| {
            c.name.clone()
        });
    let mut study = Study::paper(seed, realizations);
    if let Some(case) = &vehicle {
        study.vehicles = vec![case.clone()];
    }
    Ok((study, vehicle, vehicle_name))
}

/// The `#` lines of `runs.csv`.
fn comments(seed: u64, realizations: usize) -> [String; 2] {
    [
        roadwear::study::realization_note(seed, realizations, true),
        format!(
            "roadwear {} paper --seed {} --realizations {}: Table 3-1 truck, n = 4, normalized by the static \
             aggregate at zero crossfall; rows: speed, crossfall, IRI, realization",
            env!("CARGO_PKG_VERSION"),
            seed,
            realizations
        ),
    ]
}

/// The identity of the paper's study, as shards record it.
pub(crate) fn identity(study: &Study) -> String {
    study_out::shard::study_identity(study, &["paper".to_string()])
}

/// Run `roadwear paper`.
pub fn run(args: &PaperArgs) -> anyhow::Result<()> {
    let shard = args.shard.resolve()?;
    let (study, vehicle, vehicle_name) =
        paper_study(args.seed, args.realizations, args.vehicle.as_deref(), None)?;
    if let Some(shard) = shard {
        let vehicle_path = args
            .vehicle
            .as_deref()
            .filter(|v| std::path::Path::new(v).exists())
            .map(|v| std::path::absolute(v).map(|p| p.display().to_string()))
            .transpose()
            .map_err(|e| CliError::input(format!("--vehicle: {e}")))?;
        let job = study_out::shard::ShardJob {
            command: "paper",
            study: &study,
            study_file: "paper".into(),
            study_path: String::new(),
            identity: identity(&study),
            paper: Some(study_out::shard::PaperShard {
                seed: args.seed,
                realizations: args.realizations,
                vehicle: args.vehicle.clone(),
                vehicle_path,
            }),
            labels: false,
            comments: comments(args.seed, args.realizations).to_vec(),
            tables: args.tables.clone(),
        };
        return study_out::shard::run_shard(
            &job,
            shard,
            &args.out,
            args.force,
            args.threads,
            args.fail_fast,
        );
    }
    let names = paper_files();
    let check: Vec<&str> = names.iter().map(String::as_str).collect();
    let set = output::OutputSet::begin(&args.out, args.force, &check)?;
    let mut store = study_out::SpillStore::create(&set, study.powers.len(), study.max_wheels())?;
    let exec = study_out::execute(&study, args.threads, args.fail_fast, &mut store)?;
    let interrupted = exec.interrupted;
    let status = sweep::Status {
        interrupted,
        stopped_at_first_failure: exec.ran.cancelled && !interrupted,
        incomplete: exec.ran.cancelled,
        report: args.report.then(std::path::PathBuf::new),
    };
    let (summary, failures) = write_outputs(
        &study,
        vehicle.as_ref(),
        &vehicle_name,
        (args.seed, args.realizations),
        &args.tables,
        &mut store,
        set,
        status,
    )?;
    drop(store);
    print_stdout(&stdout_summary(
        &summary,
        &args.out.display().to_string(),
        Some((exec.elapsed_s, exec.threads)),
    ))?;
    if interrupted {
        study_out::exit_interrupted(summary.rows, summary.total_rows, &args.out);
    }
    study_out::failed_runs_error(failures, &args.out)
}

/// Write every file of `roadwear paper` from the study's runs in `store` (a
/// whole run's, or merged shards') and commit `set`: the same bytes whichever it
/// was. The summary and the failures (runs, and Figure 4-4's).
#[allow(clippy::too_many_arguments)]
pub(crate) fn write_outputs<S: study::RunStore<Error = CliError>>(
    study: &Study,
    vehicle: Option<&roadwear::study::VehicleCase>,
    vehicle_name: &str,
    (seed, realizations): (u64, usize),
    table_args: &TableArgs,
    store: &mut S,
    mut set: output::OutputSet,
    status: sweep::Status,
) -> anyhow::Result<(Summary, usize)> {
    let interrupted = status.interrupted;
    let incomplete = status.incomplete;
    let note = roadwear::study::realization_note(seed, realizations, true);
    let comments = comments(seed, realizations);
    let tables = study_out::TableOut {
        args: table_args,
        who: Provenance::of("paper"),
    };
    let mut res = study_out::write_results(study, store, &mut set, &tables, false, &comments)?;
    let mut files = std::mem::take(&mut res.files);
    let cells = std::mem::take(&mut res.cells);
    let rows = table_rows(&cells);
    let bands = band_stats(&rows);
    files.extend(table_args.write(
        &mut set,
        "table5_1",
        false,
        &tables.who,
        &table5_1(&rows, realizations, &note),
    )?);
    let mut write = |set: &mut output::OutputSet, name: &str, text: &str| -> anyhow::Result<()> {
        set.write(name, text.as_bytes())?;
        files.push(name.to_string());
        Ok(())
    };
    write(
        &mut set,
        "table5_1.md",
        &table5_1_md(&rows, &bands, realizations, &note, interrupted),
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
        let v = vehicle.map_or_else(roadwear::vehicle::Vehicle::default, |c| c.vehicle.clone());
        match figure_4_4_run(&v, seed) {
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
    if status.report.is_some() {
        let html = crate::report::paper::build(&crate::report::paper::PaperReport {
            study,
            vehicle: vehicle_name,
            paper_truck: vehicle
                .as_ref()
                .is_none_or(|c| c.vehicle == roadwear::vehicle::Vehicle::default()),
            rows: &rows,
            bands: &bands,
            section5: &s5,
            figure5_1: (&fig51, (2, PAPER_SPEED_KMH.len()), FIG51_SIZE),
            figure4_4: fig44.as_ref().map(|f| (f, FIG44_SIZE)),
            results: &res,
            total_rows: study.row_count(),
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
            seed,
            realizations,
            grid: Grid {
                vehicle: vehicle_name.to_string(),
                speeds_kmh: study.speeds_kmh.clone(),
                crossfalls_pct: study.crossfalls_pct.clone(),
                iri_m_per_km: PAPER_IRI_M_PER_KM.to_vec(),
                power: POWER,
                road: RoadSettings::from(&study.road_spec),
            },
        },
        rows: res.rows,
        total_rows: study.row_count(),
        interrupted,
        failed_runs: res.failures,
        stopped_at_first_failure: status.stopped_at_first_failure,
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
    Ok((summary, res.failures))
}

/// `roadwear merge` of `paper --shard` shards: the same study built again from
/// the first manifest's flags, checked against the shards' identity, and every
/// file written as `roadwear paper` writes it.
pub(crate) fn merge(
    loaded: &mut study_out::shard::LoadedShards,
    out: &std::path::Path,
    force: bool,
) -> anyhow::Result<()> {
    let m = &loaded.manifests[0];
    let p = m.paper.clone().ok_or_else(|| {
        CliError::input(format!(
            "{}: a paper shard without the paper's flags: a damaged manifest",
            loaded.dirs[0].display()
        ))
    })?;
    let (study, vehicle, vehicle_name) = paper_study(
        p.seed,
        p.realizations,
        p.vehicle.as_deref(),
        p.vehicle_path.as_deref(),
    )?;
    let id = identity(&study);
    if id != m.study_sha256 || study.task_count() != m.tasks {
        return Err(CliError::input(format!(
            "the paper's study with --seed {} --realizations {}{} is not the one the shards ran \
             (sha256 {}, the shards' {}): the vehicle file changed since",
            p.seed,
            p.realizations,
            p.vehicle
                .as_deref()
                .map_or(String::new(), |v| format!(" --vehicle {v}")),
            &id[..12],
            &m.study_sha256[..12]
        ))
        .into());
    }
    let names = paper_files();
    let check: Vec<&str> = names.iter().map(String::as_str).collect();
    let set = output::OutputSet::begin(out, force, &check)?;
    let status = sweep::Status {
        interrupted: false,
        stopped_at_first_failure: false,
        incomplete: false,
        report: None,
    };
    let (summary, failures) = write_outputs(
        &study,
        vehicle.as_ref(),
        &vehicle_name,
        (p.seed, p.realizations),
        &loaded.tables,
        &mut loaded.store,
        set,
        status,
    )?;
    print_stdout(&stdout_summary(&summary, &out.display().to_string(), None))?;
    study_out::failed_runs_error(failures, out)
}
