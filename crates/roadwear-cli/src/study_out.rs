//! What `roadwear paper` and `roadwear sweep` share: running a study with a
//! progress bar and Ctrl-C, and writing its results.
//!
//! - [`execute`] runs a [`Study`] on rayon (optionally on `--threads N`), shows
//!   an indicatif bar on stderr (hidden when stderr is not a terminal) and
//!   turns the first Ctrl-C into a cancel request: the runs in flight finish,
//!   the finished rows come back, and the command writes them before
//!   [`exit_interrupted`] (exit code 130). A second Ctrl-C exits at once.
//! - [`runs_csv`] (one row per run and force exponent) and [`cells_csv`] (mean,
//!   95 % t-interval of the mean and 2.5–97.5 % spread of single realizations
//!   per cell) print numbers in the shortest round-trip form, so a file read
//!   back gives the computed values exactly and the same inputs give the same
//!   bytes whatever the thread count.
//! - [`crossfall_series`] draws one line per crossfall on a sequential colour
//!   scale ([`crossfall_color`]), the layout of the paper's Figure 5-1.

use std::fmt::Write as _;
use std::io::{IsTerminal, Write as _};
use std::path::Path;
use std::sync::Once;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use plotters::style::RGBColor;
use roadwear::road::RoadSpec;
use roadwear::study::{self, Cell, RunRecord, Spread, Study, StudyOutcome};
use serde::Serialize;

use crate::CliError;
use crate::formats::fmt_f64;
use crate::output;
use crate::plot::{LineKind, Rgb, Series, Style};

/// Exit code after Ctrl-C: 128 + SIGINT, as shells report an interrupted command.
pub const EXIT_INTERRUPTED: i32 = 130;

/// Most worker threads `--threads` accepts.
pub const MAX_THREADS: usize = 1024;

/// Most realizations (the library's own limit).
pub const MAX_REALIZATIONS: usize = 100_000;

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

/// Set by the first Ctrl-C; the study stops scheduling runs.
static CANCEL: AtomicBool = AtomicBool::new(false);
/// Whether a study is running and stops cleanly on Ctrl-C.
static RUNNING: AtomicBool = AtomicBool::new(false);
/// Ctrl-C presses while a study ran.
static PRESSES: AtomicUsize = AtomicUsize::new(0);
static HANDLER: Once = Once::new();

/// What a Ctrl-C handler calls first: if a study is running and this is the
/// first press, ask it to stop (the finished rows are then written) and
/// return `true`; otherwise return `false`, and the handler should exit now
/// with [`EXIT_INTERRUPTED`].
pub fn request_cancel() -> bool {
    if !RUNNING.load(Ordering::SeqCst) || PRESSES.fetch_add(1, Ordering::SeqCst) > 0 {
        return false;
    }
    CANCEL.store(true, Ordering::SeqCst);
    eprintln!(
        "\nroadwear: interrupted: finishing the runs in flight, then writing the finished rows \
         (Ctrl-C again to quit without writing)"
    );
    true
}

/// Install a Ctrl-C handler that calls [`request_cancel`] and otherwise
/// exits with [`EXIT_INTERRUPTED`]. ctrlc allows one handler per process: if
/// the binary registered its own already, that one is kept (it must call
/// [`request_cancel`] for a study to stop cleanly).
fn install_ctrlc() {
    HANDLER.call_once(|| {
        let installed = ctrlc::set_handler(|| {
            if !request_cancel() {
                crate::output::remove_pending_temp_files();
                eprintln!("\nroadwear: interrupted");
                std::process::exit(EXIT_INTERRUPTED);
            }
        });
        match installed {
            Ok(()) | Err(ctrlc::Error::MultipleHandlers) => {}
            Err(e) => eprintln!("roadwear: warning: cannot handle Ctrl-C: {e}"),
        }
    });
}

/// Marks a study as running (for [`request_cancel`]) until dropped.
struct Running;

impl Running {
    fn start() -> Running {
        CANCEL.store(false, Ordering::SeqCst);
        PRESSES.store(0, Ordering::SeqCst);
        RUNNING.store(true, Ordering::SeqCst);
        Running
    }
}

impl Drop for Running {
    fn drop(&mut self) {
        RUNNING.store(false, Ordering::SeqCst);
    }
}

/// A finished (or interrupted) study.
#[derive(Debug)]
pub struct Executed {
    /// Rows, in the study's fixed order; `cancelled` if Ctrl-C cut it short.
    pub outcome: StudyOutcome,
    /// Wall-clock time of the runs, s.
    pub elapsed_s: f64,
    /// Worker threads used.
    pub threads: usize,
}

/// A progress bar on stderr, hidden when stderr is not a terminal.
fn progress_bar(total: u64) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(total);
    if let Ok(style) = ProgressStyle::with_template(
        "{elapsed_precise} [{bar:40.cyan/blue}] {pos}/{len} rows, {eta} left",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

/// Run `study` with a progress bar, on `threads` workers (default: rayon's
/// pool, one per core), stopping early on Ctrl-C (see the module docs).
pub fn execute(study: &Study, threads: Option<usize>) -> anyhow::Result<Executed> {
    install_ctrlc();
    let running = Running::start();
    let bar = progress_bar(study.row_count() as u64);
    let shown = AtomicUsize::new(0);
    // Runs finish out of order: show the largest count reported so far.
    let progress = |done: usize, _total: usize| {
        if done > shown.fetch_max(done, Ordering::Relaxed) {
            bar.set_position(done as u64);
        }
    };
    let start = Instant::now();
    let go = || study::run(study, &progress, &CANCEL);
    let (outcome, threads) = match threads {
        Some(n) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| CliError::run(format!("cannot start {n} worker threads: {e}")))?;
            (pool.install(go), n)
        }
        None => (go(), rayon::current_num_threads()),
    };
    bar.finish_and_clear();
    drop(running);
    Ok(Executed {
        outcome: outcome?,
        elapsed_s: start.elapsed().as_secs_f64(),
        threads,
    })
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

/// Write `text` to `dir/name` atomically.
pub fn write_file(dir: &Path, name: &str, text: &str) -> Result<(), CliError> {
    output::write_atomic(&dir.join(name), text.as_bytes())
}

/// Pretty JSON with a final newline.
pub fn json_text<T: Serialize>(value: &T) -> Result<String, CliError> {
    serde_json::to_string_pretty(value)
        .map(|s| s + "\n")
        .map_err(|e| CliError::run(format!("cannot encode the summary: {e}")))
}

/// A CSV field: quoted (RFC 4180) if it holds a comma, quote or line break.
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// An optional number: empty when absent.
fn opt_f64(x: Option<f64>) -> String {
    x.map(fmt_f64).unwrap_or_default()
}

/// `runs.csv` columns before `power` in `roadwear paper`'s layout.
pub const RUN_COLUMNS: [&str; 12] = [
    "speed_kmh",
    "crossfall_pct",
    "iri_target_m_per_km",
    "seed",
    "realization",
    "iri_left_m_per_km",
    "iri_right_m_per_km",
    "p95_norm_left",
    "p95_norm_right",
    "lr_difference_pct",
    "dafc_left",
    "dafc_right",
];

/// `runs.csv` columns after `power`.
pub const RUN_TAIL_COLUMNS: [&str; 6] = [
    "dlc_front_left",
    "dlc_front_right",
    "dlc_rear_left",
    "dlc_rear_right",
    "liftoff_fraction",
    "nonlinear_run",
];

/// `runs.csv`: `comments` as `#` lines, a header, one row per record.
/// With `labels`, the columns start `vehicle,road,power` (sweeps); without,
/// `power` follows `dafc_right` (the paper's single truck and IRI roads).
pub fn runs_csv(records: &[RunRecord], labels: bool, comments: &[String]) -> String {
    let mut s = String::with_capacity(records.len() * 320 + 1024);
    for c in comments {
        let _ = writeln!(s, "# {}", crate::one_line(c));
    }
    let mut cols: Vec<&str> = Vec::new();
    if labels {
        cols.extend(["vehicle", "road", "power"]);
        cols.extend(RUN_COLUMNS);
    } else {
        cols.extend(RUN_COLUMNS);
        cols.push("power");
    }
    cols.extend(RUN_TAIL_COLUMNS);
    s.push_str(&cols.join(","));
    s.push('\n');
    for r in records {
        let c = &r.criteria;
        let mut f: Vec<String> = Vec::with_capacity(cols.len());
        if labels {
            f.push(csv_field(&r.vehicle));
            f.push(csv_field(&r.road));
            f.push(fmt_f64(c.power));
        }
        f.extend([
            fmt_f64(r.speed_kmh),
            fmt_f64(r.crossfall_pct),
            opt_f64(r.iri_target_m_per_km),
            r.seed.map(|x| x.to_string()).unwrap_or_default(),
            r.realization.to_string(),
            fmt_f64(r.iri_left_m_per_km),
            fmt_f64(r.iri_right_m_per_km),
            fmt_f64(c.p95_norm_left),
            fmt_f64(c.p95_norm_right),
            fmt_f64(c.lr_difference_pct),
            fmt_f64(c.dafc_left),
            fmt_f64(c.dafc_right),
        ]);
        if !labels {
            f.push(fmt_f64(c.power));
        }
        f.extend(c.dlc.to_array().map(fmt_f64));
        f.push(fmt_f64(c.liftoff_fraction));
        f.push(r.nonlinear_run.to_string());
        s.push_str(&f.join(","));
        s.push('\n');
    }
    s
}

/// Mean IRI of the left and right tracks of each road over its rows, m/km,
/// by road label in first-appearance order (every realization weighs the same
/// in a complete study: each has the same number of rows).
pub fn road_iri_means(records: &[RunRecord]) -> Vec<(String, f64, f64)> {
    let mut out: Vec<(String, f64, f64, usize)> = Vec::new();
    for r in records {
        let i = match out.iter().position(|(name, ..)| *name == r.road) {
            Some(i) => i,
            None => {
                out.push((r.road.clone(), 0.0, 0.0, 0));
                out.len() - 1
            }
        };
        out[i].1 += r.iri_left_m_per_km;
        out[i].2 += r.iri_right_m_per_km;
        out[i].3 += 1;
    }
    out.into_iter()
        .map(|(name, l, r, n)| (name, l / n as f64, r / n as f64))
        .collect()
}

/// The mean left and right IRI of road `label` in `means`.
pub fn road_iri(means: &[(String, f64, f64)], label: &str) -> (f64, f64) {
    means
        .iter()
        .find(|(name, ..)| name == label)
        .map_or((f64::NAN, f64::NAN), |(_, l, r)| (*l, *r))
}

/// Suffixes of a [`Spread`]'s columns.
const SPREAD_COLUMNS: [&str; 6] = ["mean", "std", "ci95_lo", "ci95_hi", "p2_5", "p97_5"];

fn spread_fields(s: &Spread) -> [String; 6] {
    [s.mean, s.std, s.ci95_lo, s.ci95_hi, s.p2_5, s.p97_5].map(fmt_f64)
}

/// `cells.csv`: one row per (vehicle, road, speed, crossfall, exponent) over
/// the realizations: `n`, then mean, standard deviation, 95 % t-interval of
/// the mean and 2.5/97.5 percentiles of single realizations of the
/// normalized p95s and the left–right difference.
pub fn cells_csv(cells: &[Cell], iri: &[(String, f64, f64)], comments: &[String]) -> String {
    let mut s = String::with_capacity(cells.len() * 500 + 1024);
    for c in comments {
        let _ = writeln!(s, "# {}", crate::one_line(c));
    }
    let mut cols: Vec<String> = [
        "vehicle",
        "road",
        "iri_target_m_per_km",
        "iri_left_m_per_km",
        "iri_right_m_per_km",
        "speed_kmh",
        "crossfall_pct",
        "power",
        "n",
    ]
    .map(String::from)
    .to_vec();
    for m in ["p95_norm_left", "p95_norm_right", "lr_difference_pct"] {
        cols.extend(SPREAD_COLUMNS.iter().map(|c| format!("{m}_{c}")));
    }
    s.push_str(&cols.join(","));
    s.push('\n');
    for c in cells {
        let (il, ir) = road_iri(iri, &c.road);
        let mut f = vec![
            csv_field(&c.vehicle),
            csv_field(&c.road),
            opt_f64(c.iri_target_m_per_km),
            fmt_f64(il),
            fmt_f64(ir),
            fmt_f64(c.speed_kmh),
            fmt_f64(c.crossfall_pct),
            fmt_f64(c.power),
            c.p95_norm_left.n.to_string(),
        ];
        for sp in [&c.p95_norm_left, &c.p95_norm_right, &c.lr_difference_pct] {
            f.extend(spread_fields(sp));
        }
        s.push_str(&f.join(","));
        s.push('\n');
    }
    s
}

/// Rows that needed a full nonlinear run (a tyre left the road), and rows
/// with lift-off at some station.
pub fn nonlinear_counts(records: &[RunRecord]) -> (usize, usize) {
    (
        records.iter().filter(|r| r.nonlinear_run).count(),
        records
            .iter()
            .filter(|r| r.criteria.liftoff_fraction > 0.0)
            .count(),
    )
}

/// The note on road realizations, for file headers and summaries. `paper`:
/// the roads are the paper's IRI levels (else any synthetic road level, and
/// road files are run once).
pub fn realization_note(seed: u64, realizations: usize, paper: bool) -> String {
    let seeds = if realizations == 1 {
        format!("seed {seed}")
    } else {
        format!(
            "seeds {seed}..={} (realization r uses seed {seed} + r)",
            seed.wrapping_add(realizations as u64 - 1)
        )
    };
    let mean = match (realizations, paper) {
        (1, true) => {
            "one realization, as in the paper; a single realization strays from the mean by a few \
                      points at IRI 8-10 m/km, --realizations N gives the mean over N seeds"
                .to_string()
        }
        (1, false) => "one realization".to_string(),
        (n, _) => format!("{n} independent realizations; cell values are their means"),
    };
    let (level, files) = if paper {
        ("IRI level", "")
    } else {
        ("synthetic road level", "; road files are run once")
    };
    format!(
        "one road realization per {level}, scaled from the same seed (every level of a realization is \
         the same ISO 8608 road shape scaled); {seeds}; {mean}{files}"
    )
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

/// Viridis, sampled every 0.1.
const VIRIDIS: [(u8, u8, u8); 11] = [
    (68, 1, 84),
    (72, 36, 117),
    (65, 68, 135),
    (53, 95, 141),
    (42, 120, 142),
    (33, 145, 140),
    (34, 168, 132),
    (68, 191, 112),
    (122, 209, 81),
    (189, 223, 38),
    (253, 231, 37),
];

/// Part of viridis used: its last, yellow tenth is too pale on white.
const VIRIDIS_SPAN: f64 = 0.85;

/// Colour `i` of `n` on a sequential scale (viridis, dark purple to green),
/// for ordered values such as crossfalls.
pub fn crossfall_color(i: usize, n: usize) -> Rgb {
    let t = if n <= 1 {
        0.0
    } else {
        VIRIDIS_SPAN * i as f64 / (n - 1) as f64
    };
    let u = t * (VIRIDIS.len() - 1) as f64;
    let k = (u.floor() as usize).min(VIRIDIS.len() - 2);
    let f = u - k as f64;
    let mix = |a: u8, b: u8| (f64::from(a) + f * (f64::from(b) - f64::from(a))).round() as u8;
    let (a, b) = (VIRIDIS[k], VIRIDIS[k + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Legend text of a crossfall.
pub fn crossfall_label(c: f64) -> String {
    format!("{} % crossfall", fmt_f64(c))
}

/// One line per crossfall through `cells` (already limited to one panel),
/// `x_of` against `y_of`, sorted by x, with markers so a single road shows:
/// coloured by [`crossfall_color`], drawn as `kind`, labelled if `label`.
pub fn crossfall_series(
    cells: &[&Cell],
    crossfalls: &[f64],
    x_of: impl Fn(&Cell) -> f64,
    y_of: impl Fn(&Cell) -> f64,
    kind: LineKind,
    label: bool,
) -> Vec<Series> {
    let mut out = Vec::new();
    for (i, &c) in crossfalls.iter().enumerate() {
        let mut pts: Vec<(f64, f64)> = cells
            .iter()
            .filter(|cell| cell.crossfall_pct == c)
            .map(|cell| (x_of(cell), y_of(cell)))
            .collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let xs: Vec<f64> = pts.iter().map(|p| p.0).collect();
        let ys: Vec<f64> = pts.iter().map(|p| p.1).collect();
        let color = crossfall_color(i, crossfalls.len());
        out.push(Series {
            label: if label {
                crossfall_label(c)
            } else {
                String::new()
            },
            xs: xs.clone(),
            ys: ys.clone(),
            style: Style {
                color,
                width: 2,
                kind,
            },
        });
        out.push(Series {
            label: String::new(),
            xs,
            ys,
            style: Style {
                color,
                width: 3,
                kind: LineKind::Points,
            },
        });
    }
    out
}

/// The range of `values` (finite ones) padded by `below` and `above` of its
/// width: room for a legend above the lines.
pub fn padded_range(
    values: impl Iterator<Item = f64>,
    below: f64,
    above: f64,
) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return None;
    }
    let w = if hi > lo {
        hi - lo
    } else {
        lo.abs().max(1.0) * 0.1
    };
    Some((lo - below * w, hi + above * w))
}

#[cfg(test)]
mod unit_tests {
    use super::*;

    #[test]
    fn csv_fields_are_quoted_only_when_needed() {
        assert_eq!(csv_field("iri 2"), "iri 2");
        assert_eq!(csv_field("a,b.csv"), "\"a,b.csv\"");
        assert_eq!(csv_field("say \"x\""), "\"say \"\"x\"\"\"");
    }

    #[test]
    fn colour_scale_runs_from_dark_to_light() {
        assert_eq!(crossfall_color(0, 6), RGBColor(68, 1, 84));
        let lum =
            |c: Rgb| 0.2126 * f64::from(c.0) + 0.7152 * f64::from(c.1) + 0.0722 * f64::from(c.2);
        for i in 1..6 {
            assert!(lum(crossfall_color(i, 6)) > lum(crossfall_color(i - 1, 6)));
        }
        assert_eq!(crossfall_color(0, 1), crossfall_color(0, 6));
    }

    #[test]
    fn ctrl_c_cancels_a_running_study_once() {
        assert!(!request_cancel(), "no study running: exit at once");
        let running = Running::start();
        assert!(request_cancel());
        assert!(CANCEL.load(Ordering::SeqCst));
        assert!(!request_cancel(), "a second press exits");
        drop(running);
        let _running = Running::start();
        assert!(!CANCEL.load(Ordering::SeqCst), "a new study starts afresh");
    }

    #[test]
    fn parsers_bound_counts() {
        assert_eq!(threads_arg("2"), Ok(2));
        assert!(threads_arg("0").is_err());
        assert!(threads_arg("x").is_err());
        assert_eq!(realizations_arg("5"), Ok(5));
        assert!(realizations_arg("0").is_err());
        assert!(realizations_arg("100001").is_err());
    }

    #[test]
    fn ranges_leave_room() {
        assert_eq!(
            padded_range([1.0, 2.0].into_iter(), 0.1, 0.5),
            Some((0.9, 2.5))
        );
        assert_eq!(padded_range([f64::NAN].into_iter(), 0.1, 0.5), None);
    }
}
