//! Sharding a study for clusters: shard `I/N` runs a deterministic 1/N of the
//! study's tasks, and the shards together are exactly the whole study.
//!
//! A *task* is the unit a shard takes: one (vehicle, speed, crossfall) group on
//! one given profile, or one group on one realization's road shape (every
//! synthetic road level of that realization, since they share one linear run).
//! Tasks are numbered in slot order ([`Study::task_count`]), so the tasks of a
//! shard, a contiguous block ([`Shard::tasks`]), are a contiguous range of slots
//! ([`Study::shard_slots`]): the shards' outcomes put end to end are the
//! unsharded run's. Every task's numbers depend on the task only (its road
//! seed is `seed + realization`), never on `N` or on which shard ran it.

use std::fmt;
use std::ops::Range;
use std::str::FromStr;

use super::Study;
use super::plan::{Layout, RoadSlot};

/// Shard `index` of `count` (1-based: `1/4` … `4/4`); `1/1` is the whole study.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Shard {
    /// Which shard, 1..=`count`.
    pub index: usize,
    /// How many shards the study is cut into, ≥ 1.
    pub count: usize,
}

/// Most shards a study may be cut into.
pub const MAX_SHARDS: usize = 1_000_000;

/// What `--shard auto` reads, in this order: a Slurm job array, a Kubernetes
/// Indexed Job, an AWS Batch array job.
pub const SHARD_ENV_VARS: [&str; 3] = [
    "SLURM_ARRAY_TASK_ID",
    "JOB_COMPLETION_INDEX",
    "AWS_BATCH_JOB_ARRAY_INDEX",
];

impl Shard {
    /// The whole study (`1/1`).
    pub const ALL: Shard = Shard { index: 1, count: 1 };

    /// Shard `index` of `count`, checked (1 ≤ index ≤ count ≤ [`MAX_SHARDS`]).
    pub fn new(index: usize, count: usize) -> Result<Shard, String> {
        if count == 0 || count > MAX_SHARDS {
            return Err(format!("a shard count from 1 to {MAX_SHARDS}, not {count}"));
        }
        if index == 0 || index > count {
            return Err(format!(
                "a shard index from 1 to {count} (I/N counts from 1), not {index}"
            ));
        }
        Ok(Shard { index, count })
    }

    /// Whether this is the whole study.
    pub fn is_all(&self) -> bool {
        self.count == 1
    }

    /// This shard's block of `total` tasks: `[⌊(I−1)·T/N⌋, ⌊I·T/N⌋)`, blocks of
    /// equal size ±1 that cover `0..total` once in order (some empty if N > T).
    pub fn tasks(&self, total: usize) -> Range<usize> {
        let at = |i: usize| ((i as u128 * total as u128) / self.count as u128) as usize;
        at(self.index - 1)..at(self.index)
    }

    /// The shard of this array task from the environment (`get` looks a variable
    /// up; `std::env::var(k).ok()` in a program). `shards` is `--shards N`,
    /// needed where the environment has no count (Kubernetes, AWS Batch) and
    /// checked against it where it has one (Slurm).
    ///
    /// - Slurm: `SLURM_ARRAY_TASK_ID` with `SLURM_ARRAY_TASK_COUNT`; the index
    ///   counts from `SLURM_ARRAY_TASK_MIN` in steps of `SLURM_ARRAY_TASK_STEP`
    ///   (`--array=0-3` and `--array=1-4` both give `1/4` … `4/4`).
    /// - Kubernetes Indexed Job: `JOB_COMPLETION_INDEX` (0-based), count `--shards`.
    /// - AWS Batch array job: `AWS_BATCH_JOB_ARRAY_INDEX` (0-based), count `--shards`
    ///   (or `AWS_BATCH_JOB_ARRAY_SIZE` if set).
    pub fn from_env(
        get: impl Fn(&str) -> Option<String>,
        shards: Option<usize>,
    ) -> Result<Shard, String> {
        let num =
            |name: &str| -> Result<Option<usize>, String> {
                match get(name) {
                    None => Ok(None),
                    Some(s) => s.trim().parse::<usize>().map(Some).map_err(|_| {
                        format!("--shard auto: {name}={s:?} is not a whole number ≥ 0")
                    }),
                }
            };
        let with_count = |zero_based: usize, count: usize, from: &str| {
            Shard::new(zero_based + 1, count)
                .map_err(|e| format!("--shard auto ({from}): expected {e}"))
        };
        if let Some(id) = num("SLURM_ARRAY_TASK_ID")? {
            let count = num("SLURM_ARRAY_TASK_COUNT")?.ok_or(
                "--shard auto: SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT is not \
                 (run under `sbatch --array`)",
            )?;
            let min = num("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let step = num("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1).max(1);
            if id < min || (id - min) % step != 0 {
                return Err(format!(
                    "--shard auto: SLURM_ARRAY_TASK_ID={id} is not SLURM_ARRAY_TASK_MIN={min} \
                     plus a multiple of SLURM_ARRAY_TASK_STEP={step}"
                ));
            }
            if let Some(n) = shards.filter(|&n| n != count) {
                return Err(format!(
                    "--shard auto: --shards {n} disagrees with SLURM_ARRAY_TASK_COUNT={count}"
                ));
            }
            return with_count((id - min) / step, count, "Slurm");
        }
        let need = |name: &str, count: Option<usize>| {
            count.ok_or(format!(
                "--shard auto: {name} gives the index but not the count: add --shards N \
                 (the Job's completions, the array's size)"
            ))
        };
        if let Some(i) = num("JOB_COMPLETION_INDEX")? {
            let n = need("JOB_COMPLETION_INDEX", shards)?;
            return with_count(i, n, "Kubernetes JOB_COMPLETION_INDEX");
        }
        if let Some(i) = num("AWS_BATCH_JOB_ARRAY_INDEX")? {
            let size = num("AWS_BATCH_JOB_ARRAY_SIZE")?;
            if let (Some(n), Some(s)) = (shards, size)
                && n != s
            {
                return Err(format!(
                    "--shard auto: --shards {n} disagrees with AWS_BATCH_JOB_ARRAY_SIZE={s}"
                ));
            }
            let n = need("AWS_BATCH_JOB_ARRAY_INDEX", shards.or(size))?;
            return with_count(i, n, "AWS_BATCH_JOB_ARRAY_INDEX");
        }
        Err(format!(
            "--shard auto: none of {} is set (not an array task of Slurm, a Kubernetes \
             Indexed Job or AWS Batch); give --shard I/N instead",
            SHARD_ENV_VARS.join(", ")
        ))
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for Shard {
    type Err = String;
    /// `I/N`, e.g. `2/4` (whole numbers, 1 ≤ I ≤ N).
    fn from_str(s: &str) -> Result<Shard, String> {
        let bad =
            || format!("expected I/N with whole numbers 1 ≤ I ≤ N (e.g. 2/4), or auto; not {s:?}");
        let (i, n) = s.trim().split_once('/').ok_or_else(bad)?;
        let whole = |t: &str| {
            let t = t.trim();
            if t.is_empty() || !t.bytes().all(|b| b.is_ascii_digit()) {
                return Err(bad());
            }
            t.parse::<usize>().map_err(|_| bad())
        };
        let (i, n) = (whole(i)?, whole(n)?);
        Shard::new(i, n).map_err(|e| format!("{}: expected {e}", s.trim()))
    }
}

impl Study {
    /// Tasks of the study (the units shards take): one per group and given
    /// profile, then one per group and realization if there are synthetic roads.
    pub fn task_count(&self) -> usize {
        let l = Layout::of(self);
        let synthetic = if l.synthetic.is_empty() {
            0
        } else {
            l.realizations
        };
        l.groups * (l.given.len() + synthetic)
    }

    /// The slots (runs, in the order the store receives them) of `shard`'s tasks:
    /// a contiguous range; the shards' ranges put end to end are `0..` all runs.
    pub fn shard_slots(&self, shard: Shard) -> Range<usize> {
        let l = Layout::of(self);
        let t = shard.tasks(self.task_count());
        l.task_slot(t.start)..l.task_slot(t.end)
    }

    /// Rows of `shard` (its runs × exponents).
    pub fn shard_rows(&self, shard: Shard) -> usize {
        self.shard_slots(shard).len() * self.powers.len()
    }
}

impl Layout {
    /// Given-profile tasks (and slots): every group's given profiles first.
    pub(super) fn given_tasks(&self) -> usize {
        self.groups * self.given.len()
    }

    /// The first slot of task `t` (for `t` = the task count: the slot count).
    pub(super) fn task_slot(&self, t: usize) -> usize {
        let given = self.given_tasks();
        if t <= given {
            t
        } else {
            given + (t - given) * self.synthetic.len()
        }
    }

    /// The task of given profile `j` in group `g`.
    pub(super) fn given_task(&self, g: usize, j: usize) -> usize {
        self.slot(g, RoadSlot::Given(j), 0)
    }

    /// The task of realization `r` in group `g` (all its synthetic roads).
    pub(super) fn synthetic_task(&self, g: usize, r: usize) -> usize {
        let first = self.slot(g, RoadSlot::Synthetic(0), r);
        self.given_tasks() + (first - self.given_tasks()) / self.synthetic.len()
    }
}

#[cfg(test)]
mod tests {
    use super::super::BATCH_REALIZATIONS;
    use super::*;
    use crate::road::Profile;
    use crate::road::Track;
    use crate::study::RoadCase;
    use std::collections::HashMap;
    use std::sync::Arc;

    #[test]
    fn parses_i_of_n_and_refuses_the_rest() {
        assert_eq!("2/3".parse::<Shard>(), Ok(Shard { index: 2, count: 3 }));
        assert_eq!(" 1/1 ".parse::<Shard>(), Ok(Shard::ALL));
        for bad in [
            "0/3", "4/3", "a/b", "1/0", "3", "1/3/4", "-1/3", "+1/3", "", "1/",
        ] {
            assert!(bad.parse::<Shard>().is_err(), "{bad:?} accepted");
        }
        assert!("0/3".parse::<Shard>().unwrap_err().contains("from 1 to 3"));
        assert_eq!(Shard { index: 2, count: 5 }.to_string(), "2/5");
    }

    #[test]
    fn blocks_cover_every_task_once_in_order() {
        for total in [0, 1, 7, 30, 270] {
            for n in [1, 2, 3, 4, 5, 31, 300] {
                let mut next = 0;
                for i in 1..=n {
                    let r = Shard::new(i, n).unwrap().tasks(total);
                    assert_eq!(r.start, next);
                    // Equal blocks ±1.
                    assert!(r.len() == total / n || r.len() == total / n + 1);
                    next = r.end;
                }
                assert_eq!(next, total);
            }
        }
    }

    #[test]
    fn tasks_are_contiguous_slot_ranges() {
        let mut study = Study::paper(1, BATCH_REALIZATIONS + 3);
        study.speeds_kmh = vec![60.0, 80.0];
        study.crossfalls_pct = vec![0.0, 2.0];
        let track = |name: &str| Track {
            name: name.into(),
            elevation_m: vec![0.0; 100],
        };
        let flat = Profile::new(0.0, 0.05, vec![track("left"), track("right")]).unwrap();
        study.roads = vec![
            RoadCase::Iri(1.0),
            RoadCase::Profile {
                name: "flat".into(),
                profile: Arc::new(flat),
            },
            RoadCase::Gd0(1e-5),
        ];
        let l = Layout::of(&study);
        let tasks = study.task_count();
        assert_eq!(tasks, 4 * (1 + BATCH_REALIZATIONS + 3));
        // Every slot belongs to the task whose slot range holds it.
        let mut owner = HashMap::new();
        for g in 0..l.groups {
            owner.insert(l.slot(g, RoadSlot::Given(0), 0), l.given_task(g, 0));
            for r in 0..l.realizations {
                for i in 0..2 {
                    owner.insert(l.slot(g, RoadSlot::Synthetic(i), r), l.synthetic_task(g, r));
                }
            }
        }
        assert_eq!(owner.len(), l.task_slot(tasks));
        for (slot, t) in owner {
            assert!(
                (l.task_slot(t)..l.task_slot(t + 1)).contains(&slot),
                "slot {slot} task {t}"
            );
        }
        let n = 5;
        let mut next = 0;
        for i in 1..=n {
            let s = study.shard_slots(Shard::new(i, n).unwrap());
            assert_eq!(s.start, next);
            next = s.end;
        }
        assert_eq!(next, l.task_slot(tasks));
    }

    #[test]
    fn auto_reads_slurm_kubernetes_and_aws() {
        fn env<'a>(pairs: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
            move |k: &str| {
                pairs
                    .iter()
                    .find(|(n, _)| *n == k)
                    .map(|(_, v)| v.to_string())
            }
        }
        let s = |i, n| Ok(Shard { index: i, count: n });
        let slurm = [
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ];
        assert_eq!(Shard::from_env(env(&slurm), None), s(3, 4));
        assert!(Shard::from_env(env(&slurm), Some(5)).is_err());
        let one_based = [
            ("SLURM_ARRAY_TASK_ID", "4"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
        ];
        assert_eq!(Shard::from_env(env(&one_based), None), s(4, 4));
        let stepped = [
            ("SLURM_ARRAY_TASK_ID", "8"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_STEP", "4"),
        ];
        assert_eq!(Shard::from_env(env(&stepped), None), s(3, 4));
        let k8s = [("JOB_COMPLETION_INDEX", "0")];
        assert_eq!(Shard::from_env(env(&k8s), Some(3)), s(1, 3));
        assert!(
            Shard::from_env(env(&k8s), None)
                .unwrap_err()
                .contains("--shards")
        );
        let k8s_out = [("JOB_COMPLETION_INDEX", "3")];
        assert!(Shard::from_env(env(&k8s_out), Some(3)).is_err());
        let aws = [("AWS_BATCH_JOB_ARRAY_INDEX", "1")];
        assert_eq!(Shard::from_env(env(&aws), Some(2)), s(2, 2));
        assert!(
            Shard::from_env(env(&[]), Some(2))
                .unwrap_err()
                .contains("none of")
        );
        let junk = [
            ("SLURM_ARRAY_TASK_ID", "x"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ];
        assert!(Shard::from_env(env(&junk), None).is_err());
    }

    #[test]
    fn shards_end_to_end_are_the_whole_run() {
        use crate::study::{MemoryStore, RunOutcome, run_into, run_shard_into};
        // Two batches of realizations, two synthetic levels and a given profile.
        let mut study = Study::paper(7, BATCH_REALIZATIONS + 1);
        study.speeds_kmh = vec![80.0];
        study.crossfalls_pct = vec![0.0, 3.0];
        study.road_spec.length_m = 200.0;
        let road = crate::road::iso8608::generate(&crate::road::iso8608::RoadSpec {
            seed: 99,
            length_m: 600.0,
            ..Default::default()
        })
        .unwrap();
        study.roads = vec![
            RoadCase::Iri(2.0),
            RoadCase::Profile {
                name: "measured".into(),
                profile: Arc::new(road),
            },
            RoadCase::Iri(6.0),
        ];
        let mut whole = MemoryStore::default();
        run_into(&study, &(), false, &mut whole).unwrap();
        let all: Vec<Option<RunOutcome>> = whole.0.clone();
        assert!(
            all.iter()
                .all(|o| matches!(o, Some(RunOutcome::Done { .. })))
        );
        for n in [2, 3, 7, 200] {
            let mut joined: Vec<Option<RunOutcome>> = Vec::new();
            for i in 1..=n {
                let shard = Shard::new(i, n).unwrap();
                let mut part = MemoryStore::default();
                let ran = run_shard_into(&study, shard, &(), false, &mut part).unwrap();
                assert_eq!(part.0.len(), study.shard_slots(shard).len());
                assert_eq!(ran.total_rows, part.0.len() * study.powers.len());
                assert!(!ran.cancelled);
                joined.extend(part.0);
            }
            // Bit for bit: PartialEq on f64 would let -0.0 == 0.0 pass.
            assert_eq!(format!("{joined:?}"), format!("{all:?}"), "N = {n}");
        }
    }
}
