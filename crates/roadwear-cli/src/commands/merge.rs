//! `roadwear merge DIR... --out DIR`: join the shards of a study (`sweep
//! --shard I/N`, `paper --shard I/N`) or of a network (`network --shard I/N`:
//! [`super::network_shard`]) into exactly the files the unsharded run writes.
//!
//! The shards are checked first ([`crate::study_out::shard::load_shards`]): every
//! shard `1/N` … `N/N` once, of one study and one roadwear version, all
//! finished. The study file is read again (from where the shards ran it, or
//! `--study`) and must be the study the shards ran (its SHA-256); the outputs
//! are then written from the shards' runs by the sweep's own code, so `runs.csv`,
//! `cells.csv`, `failures.csv`, `summary.json` and the figures are byte for byte
//! the unsharded run's (which is why `summary.json` has no wall time). The
//! tables are written with the shards' `--format` and `--csv-comments` (from
//! their manifests; shards run with different table flags are refused).

use std::fmt::Write as _;
use std::path::PathBuf;

use clap::Args;
use roadwear_io::study_file::load_study;

use super::print_stdout;
use super::sweep;
use crate::CliError;
use crate::output;
use crate::study_out::{self, shard};

/// `roadwear merge`.
#[derive(Debug, Args)]
#[command(
    after_help = "Exit codes: 0 merged and no run failed; 1 some runs failed (as the \
    unsharded run: every other row is written, the failures are in failures.csv); 2 bad input \
    (a missing, duplicated, unfinished or foreign shard, a changed study file)."
)]
pub struct MergeArgs {
    /// Shard folders (`--out` of `roadwear sweep|paper --shard I/N`), in any order.
    #[arg(value_name = "DIR", required = true)]
    pub shards: Vec<PathBuf>,
    /// Output directory (created if missing; must be empty unless --force).
    #[arg(long, short = 'o', value_name = "DIR")]
    pub out: PathBuf,
    /// The study file (or network file), if not where the shards read it (it
    /// must be the same study or network).
    #[arg(long, visible_alias = "network", value_name = "STUDY.toml")]
    pub study: Option<PathBuf>,
    /// Write into a non-empty output directory (files of the same names are replaced).
    #[arg(long)]
    pub force: bool,
}

/// Run `roadwear merge`.
pub fn run(args: &MergeArgs) -> anyhow::Result<()> {
    let network: Vec<bool> = args
        .shards
        .iter()
        .map(|d| super::network_shard::is_network_shard(d))
        .collect();
    if let (Some(n), Some(s)) = (
        network.iter().position(|&b| b),
        network.iter().position(|&b| !b),
    ) {
        return Err(CliError::input(format!(
            "{} is a shard of `network`, {} is not: shards of different commands",
            args.shards[n].display(),
            args.shards[s].display()
        ))
        .into());
    }
    if network.first() == Some(&true) {
        return super::network_shard::merge(args);
    }
    let mut loaded = shard::load_shards(&args.shards)?;
    let m = loaded.manifests[0].clone();
    match m.command.as_str() {
        "sweep" => {}
        "paper" => return super::paper::merge(&mut loaded, &args.out, args.force),
        other => {
            return Err(CliError::input(format!(
                "{}: shards of `{other}`: merge joins shards of `sweep` and `paper`",
                loaded.dirs[0].display()
            ))
            .into());
        }
    }
    let path = args
        .study
        .clone()
        .unwrap_or_else(|| PathBuf::from(&m.study_path));
    let file = load_study(&path).map_err(|e| {
        CliError::input(format!(
            "{e} (the study the shards ran; give --study FILE if it has moved)"
        ))
    })?;
    let id = sweep::identity(&file);
    if id != m.study_sha256 {
        return Err(CliError::input(format!(
            "{}: not the study the shards ran (sha256 {}, the shards' {}): the file, a vehicle \
             or a road file changed since",
            path.display(),
            &id[..12],
            &m.study_sha256[..12]
        ))
        .into());
    }
    if file.study.shard_slots(roadwear::study::Shard::ALL).end != m.runs
        || file.study.task_count() != m.tasks
    {
        return Err(CliError::input(format!(
            "{}: the study has other tasks than its shards record: damaged manifests",
            path.display()
        ))
        .into());
    }
    let names = sweep::sweep_files();
    let check: Vec<&str> = names.iter().map(String::as_str).collect();
    let set = output::OutputSet::begin(&args.out, args.force, &check)?;
    let status = sweep::Status {
        interrupted: false,
        stopped_at_first_failure: false,
        incomplete: false,
        report: None,
    };
    let w = sweep::write_outputs(
        &file,
        &m.study_file,
        &loaded.tables,
        &mut loaded.store,
        set,
        status,
    )?;
    if let Some(line) = &w.warning_line {
        eprintln!("roadwear: warning: {line}");
    }
    let elapsed: f64 = loaded.manifests.iter().map(|m| m.elapsed_s).sum();
    let slowest = loaded
        .manifests
        .iter()
        .map(|m| m.elapsed_s)
        .fold(0.0, f64::max);
    let mut o = String::new();
    let _ = writeln!(
        o,
        "merged {} shards of {}: {} of {} rows; the shards ran {:.2} s in all, the slowest {:.2} s",
        m.count, m.study_file, w.rows, w.total_rows, elapsed, slowest
    );
    sweep::highest_line(&mut o, &w);
    let _ = writeln!(o, "wrote {}: {}", args.out.display(), w.files.join(" "));
    print_stdout(&o)?;
    study_out::failed_runs_error(w.failures, &args.out)
}
