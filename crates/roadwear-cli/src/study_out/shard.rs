//! Shards of a study on a cluster: `--shard I/N|auto` (with `--shards N`), the
//! shard's output folder, and reading shards back for `roadwear merge`.
//!
//! A shard's folder holds what merge needs and a readable part:
//!
//! | file | what |
//! | --- | --- |
//! | `shard.json` | the manifest ([`ShardManifest`]): the study's identity (SHA-256 of the resolved study), roadwear's version, `I/N`, the tasks and runs it holds, whether it finished |
//! | `shard-runs.bin`, `shard-reasons.bin` | its runs exactly as computed ([`SpillStore`]'s format: raw `f64` bits) |
//! | `runs.csv`, `failures.csv` (their sidecars, or `.parquet`, as `--format`, `--csv-comments` say) | its rows, as the unsharded run writes them (for a look; merge does not read them) |
//!
//! [`load_shards`] checks that the folders are every shard `1/N` … `N/N` of one
//! study exactly once, all finished, and gives a [`RunStore`] over them that is
//! the unsharded run's store slot for slot; the command then writes its files
//! from it with the unsharded code, so they are byte-identical.
//!
//! The table flags (`--format`, `--csv-comments`) are the shards': each
//! manifest records them, shards run with different flags are refused, and
//! merge writes its tables with them (merge has no table flags of its own).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use roadwear::study::{RunOutcome, RunStore, Shard, Study};
use roadwear_io::table::meta::Provenance;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::CliError;
use crate::commands::print_stdout;
use crate::output;
use crate::tables::{TableArgs, TableFormat};

use super::SpillStore;

/// The manifest's `format`.
pub const SHARD_FORMAT: &str = "roadwear shard 1";
/// The manifest's file name.
pub const MANIFEST: &str = "shard.json";
/// The shard's runs.
pub const SHARD_RUNS: &str = "shard-runs.bin";
/// The failed runs' reasons.
pub const SHARD_REASONS: &str = "shard-reasons.bin";
/// The files a shard may write (its tables in any of their forms).
pub fn shard_files() -> Vec<String> {
    let mut v: Vec<String> = ["runs", "failures"]
        .iter()
        .flat_map(|t| TableArgs::all_names(t))
        .collect();
    v.extend([MANIFEST, SHARD_RUNS, SHARD_REASONS].map(String::from));
    v
}

/// The table flags a shard ran with, as its manifest records them.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShardTables {
    /// `--format`: `csv`, `parquet` or `both`.
    pub format: String,
    /// `--csv-comments`.
    pub csv_comments: bool,
}

impl Default for ShardTables {
    /// The default flags (manifests written before the table flags were recorded).
    fn default() -> Self {
        ShardTables::of(&TableArgs::default())
    }
}

impl ShardTables {
    /// What the manifest records of `args`.
    pub fn of(args: &TableArgs) -> ShardTables {
        let format = args
            .format
            .to_possible_value()
            .map_or_else(|| "csv".to_string(), |v| v.get_name().to_string());
        ShardTables {
            format,
            csv_comments: args.csv_comments,
        }
    }

    /// The flags again; `None` for a format this roadwear does not know.
    pub fn args(&self) -> Option<TableArgs> {
        Some(TableArgs {
            format: TableFormat::from_str(&self.format, false).ok()?,
            csv_comments: self.csv_comments,
        })
    }

    /// The flags as a command line would give them.
    pub fn flags(&self) -> String {
        format!(
            "--format {}{}",
            self.format,
            if self.csv_comments {
                " --csv-comments"
            } else {
                ""
            }
        )
    }
}

/// `--shard` and `--shards`, for any command that runs a study (flatten it).
#[derive(Debug, Clone, Args)]
pub struct ShardOpts {
    /// Run only shard I of N (1-based, e.g. 2/4) of the study's tasks, or `auto`:
    /// from a Slurm job array (SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_COUNT), a
    /// Kubernetes Indexed Job (JOB_COMPLETION_INDEX, with --shards N) or an AWS
    /// Batch array job (AWS_BATCH_JOB_ARRAY_INDEX, with --shards N). --out then
    /// receives the shard (shard.json, its runs, its rows in runs.csv); `roadwear
    /// merge` joins the N shards into exactly the unsharded output.
    #[arg(long, value_name = "I/N|auto", value_parser = shard_spec)]
    pub shard: Option<ShardSpec>,
    /// The shard count for `--shard auto` where the environment has none
    /// (Kubernetes: the Job's completions; AWS Batch: the array size).
    #[arg(long, value_name = "N", requires = "shard", value_parser = shard_count)]
    pub shards: Option<usize>,
}

/// What `--shard` says.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShardSpec {
    /// `I/N`.
    Fixed(Shard),
    /// `auto`: from the environment.
    Auto,
}

/// clap value parser of `--shard`.
pub fn shard_spec(s: &str) -> Result<ShardSpec, String> {
    if s.trim().eq_ignore_ascii_case("auto") {
        Ok(ShardSpec::Auto)
    } else {
        s.parse::<Shard>().map(ShardSpec::Fixed)
    }
}

/// clap value parser of `--shards`.
pub fn shard_count(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(n) if (1..=roadwear::study::MAX_SHARDS).contains(&n) => Ok(n),
        _ => Err(format!(
            "expected a whole number of shards from 1 to {}",
            roadwear::study::MAX_SHARDS
        )),
    }
}

impl ShardOpts {
    /// The shard to run (`None`: the whole study, unsharded); `auto` reads the
    /// process environment.
    pub fn resolve(&self) -> Result<Option<Shard>, CliError> {
        self.resolve_with(|k| std::env::var(k).ok())
    }

    /// [`ShardOpts::resolve`] with the environment looked up by `get`.
    pub fn resolve_with(
        &self,
        get: impl Fn(&str) -> Option<String>,
    ) -> Result<Option<Shard>, CliError> {
        match self.shard {
            None => Ok(None),
            Some(ShardSpec::Fixed(s)) => {
                if let Some(n) = self.shards.filter(|&n| n != s.count) {
                    return Err(CliError::input(format!(
                        "--shards {n} disagrees with --shard {s} (--shards is for --shard auto)"
                    )));
                }
                Ok(Some(s))
            }
            Some(ShardSpec::Auto) => Shard::from_env(get, self.shards)
                .map(Some)
                .map_err(CliError::input),
        }
    }
}

/// A shard's `shard.json`: what [`load_shards`] checks before joining shards.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShardManifest {
    /// [`SHARD_FORMAT`].
    pub format: String,
    /// The roadwear version that ran it (shards of other versions are refused).
    pub roadwear: String,
    /// The command (`sweep`).
    pub command: String,
    /// The study file as given on the command line (as the outputs name it).
    pub study_file: String,
    /// The study file's absolute path when the shard ran (where merge reads it).
    pub study_path: String,
    /// SHA-256 of the resolved study ([`study_identity`]).
    pub study_sha256: String,
    /// `I/N`.
    pub shard: String,
    /// I, 1-based.
    pub index: usize,
    /// N.
    pub count: usize,
    /// Tasks of the whole study.
    pub tasks: usize,
    /// The shard's tasks, `[first, end)`.
    pub task_range: [usize; 2],
    /// Runs (slots) of the whole study.
    pub runs: usize,
    /// The shard's runs, `[first, end)`, in the study's slot order.
    pub run_range: [usize; 2],
    /// Force exponents (sets the size of a run in `shard-runs.bin`).
    pub powers: usize,
    /// Most wheels of the study's vehicles (likewise).
    pub max_wheels: usize,
    /// Whether every run of the shard was run (false: interrupted or `--fail-fast`).
    pub complete: bool,
    /// Rows written to its `runs.csv`.
    pub rows: usize,
    /// Runs that failed.
    pub failed_runs: usize,
    /// Worker threads.
    pub threads: usize,
    /// Wall time of its runs, s.
    pub elapsed_s: f64,
    /// `roadwear paper`'s flags (None for a sweep).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub paper: Option<PaperShard>,
    /// The table flags it ran with; merge writes its tables with them.
    #[serde(default)]
    pub tables: ShardTables,
}

/// What `roadwear paper --shard` ran, so merge can build the same study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PaperShard {
    /// `--seed`.
    pub seed: u64,
    /// `--realizations`.
    pub realizations: usize,
    /// `--vehicle` as given (None: the paper's truck).
    pub vehicle: Option<String>,
    /// Its absolute path if it is a file (where merge reads it).
    pub vehicle_path: Option<String>,
}

/// A shard to run: the study and what its manifest and tables say of it.
#[derive(Debug)]
pub struct ShardJob<'a> {
    /// The command (`sweep`, `paper`).
    pub command: &'static str,
    /// The study.
    pub study: &'a Study,
    /// The study file as given (`paper` for the paper's).
    pub study_file: String,
    /// Its absolute path (empty for the paper's).
    pub study_path: String,
    /// [`study_identity`] of the study.
    pub identity: String,
    /// The paper's flags, for `paper`.
    pub paper: Option<PaperShard>,
    /// Whether `runs.csv` has the sweep's label columns.
    pub labels: bool,
    /// The `#` lines of `runs.csv`.
    pub comments: Vec<String>,
    /// `--format`, `--csv-comments`.
    pub tables: TableArgs,
}

/// Run `shard` of `job`'s study and write the shard folder `out` (see the module
/// docs); exit codes as the unsharded command (1 if a run failed, 130 on Ctrl-C).
pub fn run_shard(
    job: &ShardJob<'_>,
    shard: Shard,
    out: &Path,
    force: bool,
    threads: Option<usize>,
    fail_fast: bool,
) -> anyhow::Result<()> {
    let study = job.study;
    let names = shard_files();
    let check: Vec<&str> = names.iter().map(String::as_str).collect();
    let mut set = output::OutputSet::begin(out, force, &check)?;
    let slots = study.shard_slots(shard);
    let mut store = SpillStore::create_at(
        set.file(SHARD_RUNS),
        set.file(SHARD_REASONS),
        study.powers.len(),
        study.max_wheels(),
    )?
    .starting_at(slots.start)
    .keep();
    let exec = super::execute_shard(study, shard, threads, fail_fast, &mut store)?;
    let tables = super::TableOut {
        args: &job.tables,
        who: Provenance::of(job.command),
    };
    let res = super::write_results(
        study,
        &mut store,
        &mut set,
        &tables,
        job.labels,
        &job.comments,
    )?;
    store.finish()?;
    let complete = !exec.ran.cancelled && store.len() == slots.len();
    drop(store);
    let tasks = shard.tasks(study.task_count());
    let manifest = ShardManifest {
        format: SHARD_FORMAT.into(),
        roadwear: env!("CARGO_PKG_VERSION").into(),
        command: job.command.into(),
        study_file: job.study_file.clone(),
        study_path: job.study_path.clone(),
        study_sha256: job.identity.clone(),
        shard: shard.to_string(),
        index: shard.index,
        count: shard.count,
        tasks: study.task_count(),
        task_range: [tasks.start, tasks.end],
        runs: study.shard_slots(Shard::ALL).end,
        run_range: [slots.start, slots.end],
        powers: study.powers.len(),
        max_wheels: study.max_wheels(),
        complete,
        rows: res.rows,
        failed_runs: res.failures,
        threads: exec.threads,
        elapsed_s: exec.elapsed_s,
        paper: job.paper.clone(),
        tables: ShardTables::of(&job.tables),
    };
    set.write(MANIFEST, super::json_text(&manifest)?.as_bytes())?;
    set.commit()?;
    if let Some(line) = res.warning_line() {
        eprintln!("roadwear: warning: {line}");
    }
    let mut o = String::new();
    let _ = writeln!(
        o,
        "{} shard {shard}{}: {} of {} rows (tasks {}..{} of {}) in {:.2} s on {} thread(s)",
        job.command,
        if exec.interrupted {
            " (interrupted)"
        } else {
            ""
        },
        res.rows,
        exec.ran.total_rows,
        tasks.start,
        tasks.end,
        study.task_count(),
        exec.elapsed_s,
        exec.threads,
    );
    let mut names = res.files.clone();
    names.extend([MANIFEST, SHARD_RUNS, SHARD_REASONS].map(String::from));
    let _ = writeln!(
        o,
        "wrote {}: {}; join the {} shards with `roadwear merge DIR... --out DIR`",
        out.display(),
        names.join(" "),
        shard.count
    );
    print_stdout(&o)?;
    if exec.interrupted {
        super::exit_interrupted(res.rows, exec.ran.total_rows, out);
    }
    super::failed_runs_error(res.failures, out)
}

/// The identity of a resolved study: SHA-256 (hex) of its every number and
/// label (vehicles, road profiles' samples, grid, synthesis settings) with
/// `extra` (e.g. the road files' names), so shards of a changed study, or of
/// another, are told apart.
pub fn study_identity(study: &Study, extra: &[String]) -> String {
    // Debug prints every f64 in its shortest round-trip form: equal text is an
    // equal study; the study holds no map, so the text is deterministic.
    let mut h = Sha256::new();
    h.update(format!("{study:?}\n{extra:?}").as_bytes());
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// A [`RunStore`] over the shards of one study, each answering for its own
/// run range: slot for slot the unsharded run's store.
#[derive(Debug)]
pub struct ShardedStore {
    parts: Vec<(usize, SpillStore)>,
}

impl RunStore for ShardedStore {
    type Error = CliError;
    fn push(&mut self, _: Vec<Option<RunOutcome>>) -> Result<(), CliError> {
        Err(CliError::run("internal: merged shards are read-only"))
    }
    fn get(&mut self, slot: usize) -> Result<Option<RunOutcome>, CliError> {
        let i = self.parts.partition_point(|(first, _)| *first <= slot);
        match i.checked_sub(1) {
            Some(i) => self.parts[i].1.get(slot),
            None => Ok(None),
        }
    }
}

/// Shards read back and checked by [`load_shards`].
#[derive(Debug)]
pub struct LoadedShards {
    /// The manifests, ordered `1/N` … `N/N`.
    pub manifests: Vec<ShardManifest>,
    /// Their folders, in the same order.
    pub dirs: Vec<PathBuf>,
    /// Their runs.
    pub store: ShardedStore,
    /// The table flags they ran with (all the same).
    pub tables: TableArgs,
}

/// Read the manifest of shard folder `dir`.
pub fn read_manifest(dir: &Path) -> Result<ShardManifest, CliError> {
    let path = dir.join(MANIFEST);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        CliError::input(format!(
            "{}: cannot read: {e} (is {} a shard folder, written by `--shard I/N`?)",
            path.display(),
            dir.display()
        ))
    })?;
    let m: ShardManifest = serde_json::from_str(&text)
        .map_err(|e| CliError::input(format!("{}: not a shard manifest: {e}", path.display())))?;
    if m.format != SHARD_FORMAT {
        return Err(CliError::input(format!(
            "{}: format {:?}, expected {SHARD_FORMAT:?}",
            path.display(),
            m.format
        )));
    }
    Ok(m)
}

/// Read shard folders `dirs` (any order) and check they are every shard `1/N`
/// … `N/N` of one study, each once, all complete, of this roadwear version,
/// with runs that join end to end; the error names the folders at fault.
pub fn load_shards(dirs: &[PathBuf]) -> Result<LoadedShards, CliError> {
    if dirs.is_empty() {
        return Err(CliError::input("merge: no shard folders given"));
    }
    let mut shards: Vec<(ShardManifest, PathBuf)> = Vec::new();
    for d in dirs {
        shards.push((read_manifest(d)?, d.clone()));
    }
    let (first, first_dir) = shards[0].clone();
    for (m, d) in &shards {
        let at = d.display();
        let fd = first_dir.display();
        check_alike(
            (
                d,
                Alike::of(
                    m.roadwear.as_str(),
                    m.count,
                    &m.shard,
                    &m.tables,
                    m.complete,
                ),
            ),
            (
                &first_dir,
                Alike::of(
                    &first.roadwear,
                    first.count,
                    &first.shard,
                    &first.tables,
                    true,
                ),
            ),
            "interrupted or stopped by --fail-fast",
        )?;
        if m.command != first.command {
            return Err(CliError::input(format!(
                "{at} is a shard of `{}`, {fd} of `{}`: shards of different commands",
                m.command, first.command
            )));
        }
        if m.study_sha256 != first.study_sha256 {
            return Err(CliError::input(format!(
                "{at} is a shard of a different study than {fd} ({} with sha256 {} against {} \
                 with sha256 {}): merge only the shards of one study",
                m.study_file,
                short(&m.study_sha256),
                first.study_file,
                short(&first.study_sha256)
            )));
        }
    }
    check_set(&mut shards, first.count, |m| (m.index, m.shard.as_str()))?;
    let mut parts = Vec::new();
    let mut next = 0;
    for (m, d) in &shards {
        if m.run_range[0] != next || m.run_range[1] < m.run_range[0] || m.runs != first.runs {
            return Err(CliError::input(format!(
                "{}: shard {} holds runs {}..{}, expected runs from {next} of {}: a damaged manifest",
                d.display(),
                m.shard,
                m.run_range[0],
                m.run_range[1],
                first.runs
            )));
        }
        next = m.run_range[1];
        let store = SpillStore::open(
            d.join(SHARD_RUNS),
            d.join(SHARD_REASONS),
            m.powers,
            m.max_wheels,
            m.run_range[0],
            m.run_range[1] - m.run_range[0],
        )?;
        parts.push((m.run_range[0], store));
    }
    if next != first.runs {
        return Err(CliError::input(format!(
            "the shards hold runs 0..{next} of {}: a damaged manifest",
            first.runs
        )));
    }
    let tables = first.tables.args().ok_or_else(|| {
        CliError::input(format!(
            "{}: tables.format {:?}, expected \"csv\", \"parquet\" or \"both\"",
            first_dir.join(MANIFEST).display(),
            first.tables.format
        ))
    })?;
    let (manifests, dirs) = shards.into_iter().unzip();
    Ok(LoadedShards {
        manifests,
        dirs,
        store: ShardedStore { parts },
        tables,
    })
}

fn short(hash: &str) -> &str {
    &hash[..hash.len().min(12)]
}

/// What every kind of shard manifest records alike: version, `N`, `I/N`, the
/// table flags, whether it finished.
pub(crate) struct Alike<'a> {
    roadwear: &'a str,
    count: usize,
    shard: &'a str,
    tables: &'a ShardTables,
    complete: bool,
}

impl<'a> Alike<'a> {
    pub(crate) fn of(
        roadwear: &'a str,
        count: usize,
        shard: &'a str,
        tables: &'a ShardTables,
        complete: bool,
    ) -> Alike<'a> {
        Alike {
            roadwear,
            count,
            shard,
            tables,
            complete,
        }
    }
}

/// Refuse shard `m` (in folder `at`) beside the first one `first` (in `fd`) when
/// they differ in version, `N` or table flags, or `m` did not finish (`why` says
/// what may have stopped it).
pub(crate) fn check_alike(
    (at, m): (&Path, Alike<'_>),
    (fd, first): (&Path, Alike<'_>),
    why: &str,
) -> Result<(), CliError> {
    let (at, fd) = (at.display(), fd.display());
    let version = env!("CARGO_PKG_VERSION");
    if m.roadwear != version {
        return Err(CliError::input(format!(
            "{at}: a shard of roadwear {}, this is roadwear {version}: run every shard and \
             the merge with one version",
            m.roadwear
        )));
    }
    if m.count != first.count {
        return Err(CliError::input(format!(
            "{at} is shard {} but {fd} is shard {}: shards of different counts N",
            m.shard, first.shard
        )));
    }
    if m.tables != first.tables {
        return Err(CliError::input(format!(
            "{at} ran with {}, {fd} with {}: shards of different table flags; run them \
             with the same --format and --csv-comments",
            m.tables.flags(),
            first.tables.flags()
        )));
    }
    if !m.complete {
        return Err(CliError::input(format!(
            "{at}: shard {} did not finish ({why}); run it again",
            m.shard
        )));
    }
    Ok(())
}

/// Sort `shards` by index and refuse a shard given twice or one of the `n` missing
/// (`key`: a manifest's index and its `I/N` text), for every kind of shard.
pub(crate) fn check_set<M>(
    shards: &mut [(M, PathBuf)],
    n: usize,
    key: impl Fn(&M) -> (usize, &str),
) -> Result<(), CliError> {
    shards.sort_by_key(|(m, _)| key(m).0);
    for w in shards.windows(2) {
        if key(&w[0].0).0 == key(&w[1].0).0 {
            return Err(CliError::input(format!(
                "shard {} given twice: {} and {}",
                key(&w[0].0).1,
                w[0].1.display(),
                w[1].1.display()
            )));
        }
    }
    let missing: Vec<String> = (1..=n)
        .filter(|i| !shards.iter().any(|(m, _)| key(m).0 == *i))
        .map(|i| format!("{i}/{n}"))
        .collect();
    if !missing.is_empty() {
        return Err(CliError::input(format!(
            "missing shard{} {} of {n} (given: {})",
            if missing.len() == 1 { "" } else { "s" },
            missing.join(", "),
            shards
                .iter()
                .map(|(m, d)| format!("{} in {}", key(m).1, d.display()))
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    Ok(())
}

#[cfg(test)]
mod unit_tests {
    use super::*;

    #[test]
    fn shard_flags() {
        let opts = |shard: Option<&str>, shards: Option<usize>| ShardOpts {
            shard: shard.map(|s| shard_spec(s).unwrap()),
            shards,
        };
        assert_eq!(opts(None, None).resolve_with(|_| None).unwrap(), None);
        assert_eq!(
            opts(Some("2/3"), None).resolve_with(|_| None).unwrap(),
            Some(Shard { index: 2, count: 3 })
        );
        assert!(opts(Some("2/3"), Some(4)).resolve_with(|_| None).is_err());
        let slurm = |k: &str| match k {
            "SLURM_ARRAY_TASK_ID" => Some("0".to_string()),
            "SLURM_ARRAY_TASK_COUNT" => Some("4".to_string()),
            _ => None,
        };
        assert_eq!(
            opts(Some("auto"), None).resolve_with(slurm).unwrap(),
            Some(Shard { index: 1, count: 4 })
        );
        assert!(shard_spec("0/3").is_err());
        assert!(shard_count("0").is_err());
    }

    #[test]
    fn identity_tells_studies_apart() {
        let a = Study::paper(1, 1);
        let mut b = a.clone();
        assert_eq!(study_identity(&a, &[]), study_identity(&b, &[]));
        b.seed = 2;
        assert_ne!(study_identity(&a, &[]), study_identity(&b, &[]));
        assert_eq!(study_identity(&a, &[]).len(), 64);
    }
}
