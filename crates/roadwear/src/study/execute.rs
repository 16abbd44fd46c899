//! Running a study: the given profiles, then the synthetic roads batch by batch,
//! in parallel, each batch's outcomes pushed to the store in slot order.

use super::plan::{Plan, RoadShape, ShapeCounter};
use super::run_one::{GroupCache, failed, run_given, run_shape};
use super::{Progress, Ran, RunOutcome, RunStore, Shard, Study};
use crate::Error;
use rayon::prelude::*;
use std::ops::Range;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Run `study` in parallel (rayon's current pool) and push every run's outcome
/// into `store` in slot order. Realizations go in batches of
/// [`BATCH_REALIZATIONS`](super::BATCH_REALIZATIONS): their road shapes are synthesized, every
/// (vehicle, speed, crossfall) is run on them, the outcomes are pushed and the
/// shapes dropped, so memory does not grow with the realization count.
/// `progress` hears of finished rows; its [`Progress::cancelled`] is asked before
/// every shape and every run; with `fail_fast` the first failed run stops the study
/// too. The outcomes do not depend on the thread count.
pub fn run_into<S: RunStore>(
    study: &Study,
    progress: &dyn Progress,
    fail_fast: bool,
    store: &mut S,
) -> std::result::Result<Ran, S::Error> {
    run_shard_into(study, Shard::ALL, progress, fail_fast, store)
}

/// [`run_into`] for `shard`'s tasks only: `store` receives the outcomes of the
/// slots [`Study::shard_slots`] in order (its first push is the range's first
/// slot), each exactly what the whole study's run gives it; `Ran::total_rows`
/// is the shard's rows. [`Shard::ALL`] is [`run_into`].
pub fn run_shard_into<S: RunStore>(
    study: &Study,
    shard: Shard,
    progress: &dyn Progress,
    fail_fast: bool,
    store: &mut S,
) -> std::result::Result<Ran, S::Error> {
    study.validate()?;
    let plan = Plan::new(study)?;
    let exec = Execution {
        study,
        plan: &plan,
        progress,
        stop: AtomicBool::new(false),
        fail_fast,
        total_rows: study.shard_rows(shard),
        done_rows: AtomicUsize::new(0),
        failures: AtomicUsize::new(0),
        tasks: shard.tasks(study.task_count()),
        groups: (0..plan.groups.len()).map(|_| GroupCache::new()).collect(),
    };
    let mut cancelled = false;

    let outcomes = exec.given_profiles();
    cancelled |= outcomes.iter().any(Option::is_none);
    store.push(outcomes)?;

    let live = ShapeCounter::default();
    let batches = plan.layout.batches();
    for b in 0..batches {
        if !exec.batch_has_tasks(b) {
            continue;
        }
        let outcomes = exec.batch(b, &live);
        cancelled |= outcomes.iter().any(Option::is_none);
        store.push(outcomes)?;
        if exec.is_cancelled() {
            cancelled |= (b + 1..batches).any(|c| exec.batch_has_tasks(c));
            break;
        }
    }
    Ok(Ran {
        total_rows: exec.total_rows,
        cancelled,
        failed_runs: exec.failures.load(Ordering::SeqCst),
        batches,
        peak_live_shapes: live.peak(),
    })
}

/// A study being run: its plan, the caller's progress (and cancel) hook, the
/// fail-fast stop, and the counts of finished rows and failed runs.
struct Execution<'a, 's> {
    study: &'s Study,
    plan: &'a Plan<'s>,
    progress: &'a dyn Progress,
    /// Set by the first failed run under `fail_fast`.
    stop: AtomicBool,
    fail_fast: bool,
    total_rows: usize,
    done_rows: AtomicUsize,
    failures: AtomicUsize,
    /// The shard's tasks ([`Shard::tasks`]).
    tasks: Range<usize>,
    /// Per group, its model and simulator, built by the first of its runs and
    /// shared by the rest (every realization of a group drives the same vehicle
    /// at the same speed and crossfall).
    groups: Vec<GroupCache>,
}

impl Execution<'_, '_> {
    fn is_cancelled(&self) -> bool {
        self.stop.load(Ordering::SeqCst) || self.progress.cancelled()
    }

    /// Count finished `outcomes` (rows and failures), report progress, and with
    /// `fail_fast` cancel on a failure.
    fn count(&self, outcomes: &[Option<RunOutcome>]) {
        let powers = self.study.powers.len();
        let mut rows = 0;
        for o in outcomes.iter().flatten() {
            rows += powers;
            if matches!(o, RunOutcome::Failed { .. }) {
                self.failures.fetch_add(1, Ordering::Relaxed);
                if self.fail_fast {
                    self.stop.store(true, Ordering::SeqCst);
                }
            }
        }
        if rows > 0 {
            self.progress.advance(
                self.done_rows.fetch_add(rows, Ordering::Relaxed) + rows,
                self.total_rows,
            );
        }
    }

    /// Whether batch `b` has a task of the shard.
    fn batch_has_tasks(&self, b: usize) -> bool {
        let l = &self.plan.layout;
        let r = l.batch_range(b);
        let first = l.synthetic_task(0, r.start);
        let last = l.synthetic_task(l.groups - 1, r.end - 1);
        first < self.tasks.end && last >= self.tasks.start
    }

    /// The given profiles' runs of the shard: one per (group, profile), in slot order.
    fn given_profiles(&self) -> Vec<Option<RunOutcome>> {
        let plan = self.plan;
        let l = &plan.layout;
        let tasks: Vec<(usize, usize)> = (0..plan.groups.len())
            .flat_map(|g| (0..plan.given.len()).map(move |j| (g, j)))
            .filter(|&(g, j)| self.tasks.contains(&l.given_task(g, j)))
            .collect();
        tasks
            .par_iter()
            .map(|&(g, j)| {
                if self.is_cancelled() {
                    return None;
                }
                let group = plan.groups[g];
                let o = run_given(
                    self.study,
                    &self.study.vehicles[group.vehicle],
                    group.speed_kmh,
                    group.crossfall_pct,
                    &plan.given[j],
                    &self.groups[g],
                );
                let o = [Some(o)];
                self.count(&o);
                let [o] = o;
                o
            })
            .collect()
    }

    /// Batch `b` of realizations: the shapes the shard's tasks need synthesized,
    /// every task of the shard (a group on a realization) run on them (an
    /// outcome per synthetic road), in slot order; the shapes are dropped
    /// before returning.
    fn batch(&self, b: usize, live: &ShapeCounter) -> Vec<Option<RunOutcome>> {
        let plan = self.plan;
        let l = &plan.layout;
        let range = l.batch_range(b);
        let start = range.start;
        let tasks: Vec<(usize, usize)> = (0..plan.groups.len())
            .flat_map(|g| (0..range.len()).map(move |k| (g, k)))
            .filter(|&(g, k)| self.tasks.contains(&l.synthetic_task(g, start + k)))
            .collect();
        let needed: Vec<bool> = (0..range.len())
            .map(|k| tasks.iter().any(|&(_, kk)| kk == k))
            .collect();
        let shapes: Vec<Option<std::result::Result<RoadShape<'_>, Error>>> = range
            .clone()
            .into_par_iter()
            .map(|r| {
                if !needed[r - start] || self.is_cancelled() {
                    return None;
                }
                Some(RoadShape::make(self.study, r, plan, live))
            })
            .collect();
        let roads = plan.synthetic.len();
        let per_task: Vec<Vec<Option<RunOutcome>>> = tasks
            .par_iter()
            .map(|&(g, k)| {
                let shape = match &shapes[k] {
                    None => return vec![None; roads],
                    Some(Err(e)) => {
                        let o = vec![Some(failed(e)); roads];
                        self.count(&o);
                        return o;
                    }
                    Some(Ok(s)) => s,
                };
                if self.is_cancelled() {
                    return vec![None; roads];
                }
                let group = plan.groups[g];
                let o: Vec<Option<RunOutcome>> = run_shape(
                    self.study,
                    &self.study.vehicles[group.vehicle],
                    group.speed_kmh,
                    group.crossfall_pct,
                    shape,
                    &plan.synthetic,
                    &self.groups[g],
                )
                .into_iter()
                .map(Some)
                .collect();
                self.count(&o);
                o
            })
            .collect();
        drop(shapes);
        per_task.into_iter().flatten().collect()
    }
}
