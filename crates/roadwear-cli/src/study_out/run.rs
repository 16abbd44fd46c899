//! Running a study: worker threads, the progress bar, Ctrl-C.

use std::io::IsTerminal;
use std::sync::Once;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use roadwear::study::{self, Ran, Shard, Study};

use crate::CliError;

use super::*;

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

/// A finished (or interrupted) study; its runs are in the [`SpillStore`].
#[derive(Debug)]
pub struct Executed {
    /// How it went (rows, cancelled, failed runs).
    pub ran: Ran,
    /// True if Ctrl-C cut it short.
    pub interrupted: bool,
    /// Wall-clock time of the runs, s.
    pub elapsed_s: f64,
    /// Worker threads used.
    pub threads: usize,
}

/// Ctrl-C for any command that runs many items: while it lives, the first press
/// asks the work to stop ([`Cancellable::cancelled`]), a second one quits.
pub struct Cancellable(Running);

impl Cancellable {
    /// Install the handler (once per process) and start listening.
    pub fn start() -> Cancellable {
        install_ctrlc();
        Cancellable(Running::start())
    }

    /// Whether Ctrl-C asked the work to stop.
    pub fn cancelled(&self) -> bool {
        CANCEL.load(Ordering::SeqCst)
    }
}

/// A progress bar on stderr counting `unit`s (with a message: rates), hidden
/// when stderr is not a terminal.
pub fn progress_bar_of(total: u64, unit: &str) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(total);
    if let Ok(style) = ProgressStyle::with_template(&format!(
        "{{elapsed_precise}} [{{bar:40.cyan/blue}}] {{pos}}/{{len}} {unit}, {{msg}} {{eta}} left"
    )) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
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

/// The progress bar and the Ctrl-C flag as the study's [`study::Progress`].
struct Hooks<'a> {
    advance: &'a (dyn Fn(usize, usize) + Sync),
}

impl study::Progress for Hooks<'_> {
    fn advance(&self, done_rows: usize, total_rows: usize) {
        (self.advance)(done_rows, total_rows)
    }
    fn cancelled(&self) -> bool {
        CANCEL.load(Ordering::SeqCst)
    }
}

/// Run `study` with a progress bar, on `threads` workers (default: rayon's
/// pool, one per core), into `store`, stopping early on Ctrl-C (see the module
/// docs) or, with `fail_fast`, at the first failed run.
pub fn execute(
    study: &Study,
    threads: Option<usize>,
    fail_fast: bool,
    store: &mut SpillStore,
) -> anyhow::Result<Executed> {
    execute_shard(study, Shard::ALL, threads, fail_fast, store)
}

/// [`execute`] for `shard`'s runs only (`store` receives them from the shard's
/// first slot; see [`study::run_shard_into`]).
pub fn execute_shard(
    study: &Study,
    shard: Shard,
    threads: Option<usize>,
    fail_fast: bool,
    store: &mut SpillStore,
) -> anyhow::Result<Executed> {
    install_ctrlc();
    let running = Running::start();
    let bar = progress_bar(study.shard_rows(shard) as u64);
    let shown = AtomicUsize::new(0);
    // Runs finish out of order: show the largest count reported so far.
    let progress = |done: usize, _total: usize| {
        if done > shown.fetch_max(done, Ordering::Relaxed) {
            bar.set_position(done as u64);
        }
    };
    let start = Instant::now();
    let hooks = Hooks { advance: &progress };
    let mut go = move || study::run_shard_into(study, shard, &hooks, fail_fast, store);
    let (ran, threads) = match threads {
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
    let interrupted = PRESSES.load(Ordering::SeqCst) > 0;
    drop(running);
    Ok(Executed {
        ran: ran?,
        interrupted,
        elapsed_s: start.elapsed().as_secs_f64(),
        threads,
    })
}

#[cfg(test)]
mod unit_tests {
    use super::*;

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
}
