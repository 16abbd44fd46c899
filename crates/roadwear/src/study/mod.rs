//! Sweeps over vehicles, roads, speeds, crossfalls and force exponents, and the
//! paper's own grid (Table 5-1, Figure 5-1).
//!
//! Structure: for each realization one road *shape* is synthesized (unit
//! `G_d(n0)`, seed `seed + realization`) and every synthetic road level (an IRI,
//! a class, a `G_d(n0)`) is that shape scaled — "one road realization per IRI
//! level scaled from the same seed", as the paper's smooth table suggests. While
//! every tyre touches the road the truck is linear and starts at rest in
//! equilibrium, so for a fixed vehicle, speed and crossfall the dynamic part of
//! every tyre force scales exactly with the road: one linear run per (vehicle,
//! speed, crossfall, realization) serves every level, and a level at which some
//! tyre would leave the road gets a full nonlinear run ([`crate::sim::LinearResponse`]).
//! Crossfall is not separable that way (it changes the lateral tyre coefficients
//! through cos Ψ), nor is speed. Runs are independent and collected in a fixed
//! order, so results do not depend on the thread count.
//!
//! Pieces: the study and its results (this file), the plan worked out before any
//! run (`plan.rs`: slot numbering, road shapes, given profiles), running it
//! (`execute.rs`, one run in `run_one.rs`), reading it back in order with the
//! cells over realizations (`order.rs`), a run's numbers as an array
//! (`record.rs`) and the paper's grid and table (`paper.rs`).

use crate::damage::Criteria;
use crate::road::Profile;
use crate::road::iso8608::{IsoClass, RoadSpec};
use crate::vehicle::Vehicle;
use crate::warnings::WarningSet;
use crate::{Error, Result};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

pub mod columns;
mod execute;
mod order;
mod paper;
mod plan;
mod record;
mod run_one;
mod shard;

pub use execute::{run_into, run_shard_into};
pub use order::{Cell, Item, cells, road_iri, visit};
pub use paper::{
    PAPER_CROSSFALL_PCT, PAPER_IRI_M_PER_KM, PAPER_SPEED_KMH, PAPER_TABLE_5_1, PAPER_TEXT_P95_NORM,
    paper_table_5_1,
};
pub use plan::realization_note;
pub use record::{
    CRITERIA_FIELDS, criteria_fields, criteria_from_array, criteria_len, criteria_to_array,
    non_finite, non_finite_word,
};
pub use shard::{MAX_SHARDS, SHARD_ENV_VARS, Shard};

/// Moved to [`crate::stats`]; kept here under the old paths.
pub use crate::stats::{Spread, t95};

use crate::limits::MAX_REALIZATIONS;
/// The speeds a study runs (the simulator's), under their old names here
/// ([`crate::limits`] says why).
pub use crate::limits::{MAX_SPEED_KMH, MIN_SPEED_KMH};

/// One road of a study.
#[derive(Debug, Clone, PartialEq)]
pub enum RoadCase {
    /// Synthetic, scaled to this left-track IRI, m/km.
    Iri(f64),
    /// Synthetic, at this class's geometric-mean `G_d(n0)`.
    Class(IsoClass),
    /// Synthetic, at this `G_d(n0)`, m³.
    Gd0(f64),
    /// A given (measured) profile; realizations do not apply.
    Profile {
        /// Label (usually the file name).
        name: String,
        /// The profile.
        profile: Arc<Profile>,
    },
}

impl RoadCase {
    /// A short label for tables: `iri 2`, `class C`, `gd0 6.4e-05`, or the profile's name.
    pub fn label(&self) -> String {
        match self {
            RoadCase::Iri(x) => format!("iri {x}"),
            RoadCase::Class(c) => format!("class {}", c.letter()),
            RoadCase::Gd0(g) => format!("gd0 {g:e}"),
            RoadCase::Profile { name, .. } => name.clone(),
        }
    }
}

/// One vehicle of a study.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleCase {
    /// Label (file name, or `table 3-1`).
    pub name: String,
    /// The vehicle.
    pub vehicle: Vehicle,
}

impl Study {
    /// The wheels of the study's vehicles, in order of first appearance
    /// (`front_left`, …, then any a later vehicle adds): the per-wheel columns.
    pub fn wheel_names(&self) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        for v in &self.vehicles {
            for w in v.vehicle.wheel_names() {
                if !out.contains(&w) {
                    out.push(w);
                }
            }
        }
        out
    }

    /// The wheels of the vehicle labelled `name` (empty if there is none).
    pub fn vehicle_wheels(&self, name: &str) -> Vec<String> {
        self.vehicles
            .iter()
            .find(|v| v.name == name)
            .map(|v| v.vehicle.wheel_names())
            .unwrap_or_default()
    }

    /// The most wheels of any of the study's vehicles.
    pub fn max_wheels(&self) -> usize {
        self.vehicles
            .iter()
            .map(|v| 2 * v.vehicle.axles().len())
            .max()
            .unwrap_or(0)
    }
}

/// A full-factorial sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Study {
    /// Vehicles.
    pub vehicles: Vec<VehicleCase>,
    /// Roads.
    pub roads: Vec<RoadCase>,
    /// Speeds, km/h.
    pub speeds_kmh: Vec<f64>,
    /// Crossfalls, % (positive: falling to the left).
    pub crossfalls_pct: Vec<f64>,
    /// Force exponents `n`.
    pub powers: Vec<f64>,
    /// Independent road realizations per synthetic road (seeds `seed`, `seed + 1`, …).
    pub realizations: usize,
    /// First seed.
    pub seed: u64,
    /// Synthesis settings of the synthetic roads (roughness and seed are set per run);
    /// `lead_in_m` and `length_m` also fix the evaluated section of given profiles.
    pub road_spec: RoadSpec,
}

impl Study {
    /// The paper's grid: Table 3-1 truck, IRI 0.5–10 m/km × 0–5 % × 40–120 km/h, n = 4,
    /// 1 km evaluated after a 100 m lead-in, at 0.05 m.
    pub fn paper(seed: u64, realizations: usize) -> Study {
        Study {
            vehicles: vec![VehicleCase {
                name: "table 3-1".into(),
                vehicle: Vehicle::default(),
            }],
            roads: PAPER_IRI_M_PER_KM
                .iter()
                .map(|&x| RoadCase::Iri(x))
                .collect(),
            speeds_kmh: PAPER_SPEED_KMH.to_vec(),
            crossfalls_pct: PAPER_CROSSFALL_PCT.to_vec(),
            powers: vec![4.0],
            realizations,
            seed,
            road_spec: RoadSpec::default(),
        }
    }

    /// Number of result rows (runs × powers).
    pub fn row_count(&self) -> usize {
        let synthetic = self
            .roads
            .iter()
            .filter(|r| !matches!(r, RoadCase::Profile { .. }))
            .count();
        let given = self.roads.len() - synthetic;
        self.vehicles.len()
            * self.speeds_kmh.len()
            * self.crossfalls_pct.len()
            * (synthetic * self.realizations + given)
            * self.powers.len()
    }

    fn validate(&self) -> Result<()> {
        let nonempty = |n: usize, what: &str| {
            if n == 0 {
                Err(Error::param(what, "an empty list", "at least one value"))
            } else {
                Ok(())
            }
        };
        nonempty(self.vehicles.len(), "vehicles")?;
        nonempty(self.roads.len(), "roads")?;
        nonempty(self.speeds_kmh.len(), "speeds_kmh")?;
        nonempty(self.crossfalls_pct.len(), "crossfalls_pct")?;
        nonempty(self.powers.len(), "powers")?;
        if self.realizations == 0 || self.realizations > MAX_REALIZATIONS {
            return Err(Error::param(
                "realizations",
                self.realizations,
                &format!("1 to {MAX_REALIZATIONS}"),
            ));
        }
        for &v in &self.speeds_kmh {
            if !(v.is_finite() && (MIN_SPEED_KMH..=MAX_SPEED_KMH).contains(&v)) {
                return Err(Error::param(
                    "speeds_kmh",
                    v,
                    &format!("speeds from {MIN_SPEED_KMH} to {MAX_SPEED_KMH} km/h"),
                ));
            }
        }
        for &c in &self.crossfalls_pct {
            if !c.is_finite() {
                return Err(Error::param("crossfalls_pct", c, "finite crossfalls, %"));
            }
        }
        realization_seed(self.seed, self.realizations - 1)?;
        for &p in &self.powers {
            if !(p.is_finite() && p > 0.0) {
                return Err(Error::param("powers", p, "force exponents > 0"));
            }
        }
        for r in &self.roads {
            match *r {
                RoadCase::Iri(x) if !(x.is_finite() && x > 0.0) => {
                    return Err(Error::param("roads", x, "IRI levels > 0 m/km"));
                }
                RoadCase::Gd0(g) if !(g.is_finite() && g > 0.0) => {
                    return Err(Error::param("roads", g, "G_d(n0) > 0 m³"));
                }
                _ => {}
            }
        }
        Ok(())
    }
}

/// One row of results: one run at one force exponent.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRecord {
    /// Vehicle label.
    pub vehicle: String,
    /// Road label.
    pub road: String,
    /// Target IRI of a synthetic IRI road, m/km.
    pub iri_target_m_per_km: Option<f64>,
    /// Speed, km/h.
    pub speed_kmh: f64,
    /// Crossfall, %.
    pub crossfall_pct: f64,
    /// Realization index (0 for given profiles).
    pub realization: usize,
    /// Seed of the synthetic road (None for given profiles).
    pub seed: Option<u64>,
    /// IRI of the left and right tracks over the evaluated section, m/km.
    pub iri_left_m_per_km: f64,
    /// See `iri_left_m_per_km`.
    pub iri_right_m_per_km: f64,
    /// The criteria (including the exponent).
    pub criteria: Criteria,
    /// Whether a full nonlinear run was needed (a tyre left the road).
    pub nonlinear_run: bool,
    /// The kinds of warnings the run raised (the same checks as `simulate`).
    pub warnings: WarningSet,
}

/// What [`run`] produced: the finished rows and the failed runs, in the study's
/// fixed order (vehicle → speed → crossfall → road → realization → exponent).
#[derive(Debug, Clone, PartialEq)]
pub struct StudyOutcome {
    /// Finished rows (all of them unless cancelled or some runs failed).
    pub records: Vec<RunRecord>,
    /// Runs that failed (each stands for one row per exponent).
    pub failures: Vec<RunFailure>,
    /// Rows the full study has.
    pub total_rows: usize,
    /// True if the study was cancelled before all rows were computed.
    pub cancelled: bool,
}

/// A run that failed: its identity and the library's reason. A failed run has
/// no rows (none of its exponents); the other runs of the study go on.
#[derive(Debug, Clone, PartialEq)]
pub struct RunFailure {
    /// Vehicle label.
    pub vehicle: String,
    /// Road label.
    pub road: String,
    /// Speed, km/h.
    pub speed_kmh: f64,
    /// Crossfall, %.
    pub crossfall_pct: f64,
    /// Realization index (0 for given profiles).
    pub realization: usize,
    /// Seed of the synthetic road (None for given profiles).
    pub seed: Option<u64>,
    /// Why it failed (the error's text).
    pub reason: String,
}

/// What one run (one vehicle, road, speed, crossfall and realization, every
/// exponent) produced, as a [`RunStore`] keeps it: the identity is the slot's.
#[derive(Debug, Clone, PartialEq)]
pub enum RunOutcome {
    /// Finished, every value finite.
    Done {
        /// IRI of the left track over the evaluated section, m/km.
        iri_left_m_per_km: f64,
        /// IRI of the right track, m/km.
        iri_right_m_per_km: f64,
        /// Whether a full nonlinear run was needed.
        nonlinear_run: bool,
        /// The kinds of warnings the run raised.
        warnings: WarningSet,
        /// The criteria, one per exponent in the study's order.
        criteria: Vec<Criteria>,
    },
    /// Failed; the reason.
    Failed {
        /// The error's text.
        reason: String,
    },
}

/// Where [`run_into`] puts the outcomes of runs and [`visit`] reads them back:
/// in memory ([`MemoryStore`]) or, for big studies, a file (the CLI's).
///
/// Runs are numbered by *slots* in the order they are produced; [`RunStore::push`]
/// receives them in that order, and [`RunStore::get`] may ask for any slot
/// pushed so far (a slot not pushed, or pushed as `None`, was not run).
pub trait RunStore {
    /// The store's error (its own I/O, or the library's).
    type Error: From<Error>;
    /// Keep the next `outcomes` (slots `pushed .. pushed + outcomes.len()`);
    /// `None`: not run (the study was cancelled).
    fn push(&mut self, outcomes: Vec<Option<RunOutcome>>) -> std::result::Result<(), Self::Error>;
    /// The outcome of `slot` (`None` if not run or not pushed).
    fn get(&mut self, slot: usize) -> std::result::Result<Option<RunOutcome>, Self::Error>;
}

/// A [`RunStore`] in memory (holds every run: for studies that fit).
#[derive(Debug, Default, Clone)]
pub struct MemoryStore(pub Vec<Option<RunOutcome>>);

impl RunStore for MemoryStore {
    type Error = Error;
    fn push(&mut self, outcomes: Vec<Option<RunOutcome>>) -> Result<()> {
        self.0.extend(outcomes);
        Ok(())
    }
    fn get(&mut self, slot: usize) -> Result<Option<RunOutcome>> {
        Ok(self.0.get(slot).cloned().flatten())
    }
}

/// Road realizations whose shapes are synthesized and run together. Memory is
/// bounded by this, not by the realization count: a batch's shapes are dropped
/// before the next batch's are made. A constant, so the slot layout (and so
/// nothing at all) depends on the thread count.
pub const BATCH_REALIZATIONS: usize = 16;

/// How [`run_into`] went.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Ran {
    /// Rows the full study has.
    pub total_rows: usize,
    /// True if cancelled before every run was done.
    pub cancelled: bool,
    /// Runs that failed.
    pub failed_runs: usize,
    /// Batches of realizations run.
    pub batches: usize,
    /// Most road shapes alive at once (at most [`BATCH_REALIZATIONS`]).
    pub peak_live_shapes: usize,
}

/// What a running study reports to and asks: finished rows, and whether to stop.
/// `()` is the silent, never-cancelled one; an [`AtomicBool`] cancels when set.
pub trait Progress: Sync {
    /// `done_rows` of `total_rows` are finished (runs finish out of order: the
    /// counts only grow, but calls may arrive from several threads).
    fn advance(&self, done_rows: usize, total_rows: usize) {
        let _ = (done_rows, total_rows);
    }
    /// Whether to stop scheduling runs (the runs in flight finish).
    fn cancelled(&self) -> bool {
        false
    }
}

impl Progress for () {}

impl Progress for AtomicBool {
    fn cancelled(&self) -> bool {
        self.load(std::sync::atomic::Ordering::SeqCst)
    }
}

/// Run `study` in parallel (rayon's current pool), keeping every row in memory:
/// [`run_into`] a [`MemoryStore`], then [`visit`]. `progress` hears of finished
/// rows and can cancel ([`Progress`]; `&()` for neither). A run that fails is a
/// [`RunFailure`] in the outcome, not an error; an error is a study that cannot
/// start (an invalid study).
///
/// ```
/// use roadwear::study::{self, RoadCase, Study};
///
/// // The paper's truck on one IRI 2 road at 80 km/h, level and at 3 % crossfall.
/// let mut s = Study::paper(1, 1);
/// s.roads = vec![RoadCase::Iri(2.0)];
/// s.speeds_kmh = vec![80.0];
/// s.crossfalls_pct = vec![0.0, 3.0];
/// let out = study::run(&s, &())?;
/// assert_eq!(out.records.len(), 2);
/// // The left wheel path wears more on a crossfall falling to the left.
/// let c = &out.records[1].criteria;
/// assert!(c.lr_difference_pct > 50.0);
/// # Ok::<(), roadwear::Error>(())
/// ```
pub fn run(study: &Study, progress: &dyn Progress) -> Result<StudyOutcome> {
    let mut store = MemoryStore::default();
    let ran = run_into(study, progress, false, &mut store)?;
    let mut records = Vec::new();
    let mut failures = Vec::new();
    visit(study, &mut store, &mut |item| {
        match item {
            Item::Record(r) => records.push(r.clone()),
            Item::Failure(f) => failures.push(f.clone()),
            Item::Cell(_) => {}
        }
        Ok(())
    })?;
    Ok(StudyOutcome {
        records,
        failures,
        total_rows: ran.total_rows,
        cancelled: ran.cancelled,
    })
}

/// The seed of realization `r`: `seed + r`, refused past `u64::MAX`.
pub fn realization_seed(seed: u64, r: usize) -> Result<u64> {
    seed.checked_add(r as u64).ok_or_else(|| {
        Error::param(
            "seed",
            seed,
            &format!(
                "a first seed at most {} for {} realizations (seeds must not pass u64::MAX)",
                u64::MAX - r as u64,
                r + 1
            ),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_table_lookup() {
        assert_eq!(paper_table_5_1(80.0, 2.0, 2.0), Some(43.73));
        assert_eq!(paper_table_5_1(120.0, 5.0, 10.0), Some(78.39));
        assert_eq!(paper_table_5_1(70.0, 2.0, 2.0), None);
    }
}
