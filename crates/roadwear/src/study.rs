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

use crate::damage::{self, Criteria};
use crate::road::iso8608::{self, IsoClass, RoadSpec, Roughness};
use crate::road::{Profile, iri};
use crate::sim::{RunConfig, Simulator};
use crate::vehicle::{Model, VehicleParams};
use crate::warnings::{self, WarningSet};
use crate::{Error, Result};
use rayon::prelude::*;
use std::ops::Range;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Slowest speed a study runs, km/h (the simulator's, [`crate::sim::SPEED_RANGE_KMH`]):
/// below it a run is a parked truck, and a speed such as 1e-300 km/h would only make
/// the time step degenerate.
pub const MIN_SPEED_KMH: f64 = crate::sim::SPEED_RANGE_KMH.0;
/// Fastest speed a study runs, km/h (the simulator's).
pub const MAX_SPEED_KMH: f64 = crate::sim::SPEED_RANGE_KMH.1;

/// The paper's IRI levels, m/km.
pub const PAPER_IRI_M_PER_KM: [f64; 9] = [0.5, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0];
/// The paper's crossfalls, %.
pub const PAPER_CROSSFALL_PCT: [f64; 6] = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
/// The paper's speeds, km/h.
pub const PAPER_SPEED_KMH: [f64; 5] = [40.0, 60.0, 80.0, 100.0, 120.0];

/// The paper's Table 5-1: left–right difference of the 95th-percentile aggregate
/// fourth-power force, %, indexed `[speed][crossfall][iri]` in the order of
/// [`PAPER_SPEED_KMH`], [`PAPER_CROSSFALL_PCT`], [`PAPER_IRI_M_PER_KM`]. Transcribed
/// once, here, from `shared/seed/paper.md`.
pub const PAPER_TABLE_5_1: [[[f64; 9]; 6]; 5] = [
    [
        [
            -0.01, -0.02, -0.05, -0.06, -0.10, -0.14, -0.20, -0.32, -0.36,
        ],
        [
            23.52, 23.22, 22.63, 22.02, 21.43, 20.91, 20.41, 19.29, 18.28,
        ],
        [
            46.46, 45.89, 44.77, 43.68, 42.61, 41.61, 40.59, 38.62, 36.72,
        ],
        [
            68.25, 67.48, 65.92, 64.39, 62.88, 61.43, 60.06, 57.18, 54.64,
        ],
        [
            88.45, 87.52, 85.61, 83.70, 81.90, 80.10, 78.33, 74.91, 71.67,
        ],
        [
            106.73, 105.69, 103.55, 101.43, 99.35, 97.32, 95.29, 91.45, 87.75,
        ],
    ],
    [
        [-0.03, -0.05, -0.09, -0.13, -0.14, -0.12, -0.06, 0.00, -0.02],
        [
            23.48, 23.14, 22.47, 21.81, 21.18, 20.71, 20.14, 19.23, 18.28,
        ],
        [
            46.42, 45.74, 44.51, 43.32, 42.15, 41.04, 40.04, 38.16, 36.30,
        ],
        [
            68.17, 67.27, 65.51, 63.88, 62.26, 60.71, 59.21, 56.39, 53.85,
        ],
        [
            88.34, 87.27, 85.10, 83.03, 81.08, 79.16, 77.31, 73.81, 70.52,
        ],
        [
            106.61, 105.43, 103.02, 100.66, 98.44, 96.26, 94.07, 90.04, 86.15,
        ],
    ],
    [
        [
            -0.10, -0.18, -0.30, -0.48, -0.69, -0.82, -0.92, -1.15, -1.75,
        ],
        [
            23.33, 22.85, 21.94, 21.05, 20.26, 19.47, 18.65, 17.25, 15.74,
        ],
        [
            46.21, 45.35, 43.73, 42.24, 40.73, 39.33, 37.93, 35.50, 33.03,
        ],
        [
            67.94, 66.79, 64.55, 62.47, 60.45, 58.51, 56.69, 53.21, 49.87,
        ],
        [
            88.10, 86.74, 84.01, 81.47, 79.03, 76.66, 74.40, 70.06, 65.95,
        ],
        [
            106.37, 104.87, 101.87, 98.97, 96.22, 93.58, 90.90, 86.01, 81.21,
        ],
    ],
    [
        [0.13, 0.25, 0.48, 0.64, 0.76, 0.95, 1.05, 1.16, 0.98],
        [
            23.56, 23.29, 22.69, 22.05, 21.44, 20.92, 20.41, 19.20, 18.15,
        ],
        [
            46.37, 45.67, 44.34, 43.00, 41.72, 40.53, 39.34, 37.02, 34.95,
        ],
        [
            67.98, 66.99, 65.02, 63.07, 61.20, 59.46, 57.61, 54.22, 51.10,
        ],
        [
            87.95, 86.81, 84.27, 81.90, 79.60, 77.27, 75.00, 70.71, 66.78,
        ],
        [
            106.00, 104.78, 101.89, 99.14, 96.49, 93.87, 91.27, 86.31, 81.54,
        ],
    ],
    [
        [0.09, 0.18, 0.36, 0.56, 0.75, 0.84, 0.96, 1.25, 1.17],
        [
            23.62, 23.06, 22.25, 21.54, 20.89, 20.17, 19.57, 18.49, 17.32,
        ],
        [
            46.51, 45.65, 43.74, 42.22, 40.74, 39.26, 37.92, 35.50, 33.29,
        ],
        [
            68.00, 67.08, 64.31, 62.02, 59.96, 57.90, 55.94, 52.29, 48.90,
        ],
        [
            87.77, 86.78, 83.84, 80.57, 77.95, 75.51, 73.06, 68.37, 64.10,
        ],
        [
            105.79, 104.64, 101.63, 97.97, 94.62, 91.73, 89.07, 83.70, 78.39,
        ],
    ],
];

/// Normalized 95th percentiles quoted in the paper's text (section 5):
/// `(speed_kmh, iri_m_per_km, crossfall_pct, left, right)`.
pub const PAPER_TEXT_P95_NORM: [(f64, f64, f64, f64, f64); 4] = [
    (80.0, 2.0, 0.0, 1.293, 1.297),
    (80.0, 2.0, 2.0, 1.608, 1.031),
    (80.0, 2.0, 5.0, 2.189, 0.711),
    (80.0, 4.0, 3.0, 2.238, 1.199),
];

/// The paper's Table 5-1 value at a grid point, if it is one.
pub fn paper_table_5_1(speed_kmh: f64, crossfall_pct: f64, iri_m_per_km: f64) -> Option<f64> {
    let find = |xs: &[f64], v: f64| xs.iter().position(|&x| (x - v).abs() < 1e-9);
    let s = find(&PAPER_SPEED_KMH, speed_kmh)?;
    let c = find(&PAPER_CROSSFALL_PCT, crossfall_pct)?;
    let i = find(&PAPER_IRI_M_PER_KM, iri_m_per_km)?;
    Some(PAPER_TABLE_5_1[s][c][i])
}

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
    /// Its parameters.
    pub params: VehicleParams,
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
                params: VehicleParams::default(),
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
        if self.realizations == 0 || self.realizations > 100_000 {
            return Err(Error::param(
                "realizations",
                self.realizations,
                "1 to 100000",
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

/// Slot numbering: first every given profile (`group`-major), then for each
/// batch of realizations `(group, realization, synthetic road)`, where a group
/// is `(vehicle, speed, crossfall)` in the study's order.
#[derive(Debug, Clone)]
struct Layout {
    groups: usize,
    /// Indices into `study.roads` of the synthetic roads, and of the given profiles.
    synthetic: Vec<usize>,
    given: Vec<usize>,
    realizations: usize,
}

impl Layout {
    fn of(study: &Study) -> Layout {
        let (synthetic, given) = (0..study.roads.len())
            .partition(|&k| !matches!(study.roads[k], RoadCase::Profile { .. }));
        Layout {
            groups: study.vehicles.len() * study.speeds_kmh.len() * study.crossfalls_pct.len(),
            synthetic,
            given,
            realizations: study.realizations,
        }
    }

    fn batches(&self) -> usize {
        if self.synthetic.is_empty() {
            0
        } else {
            self.realizations.div_ceil(BATCH_REALIZATIONS)
        }
    }

    fn batch_range(&self, b: usize) -> Range<usize> {
        b * BATCH_REALIZATIONS..((b + 1) * BATCH_REALIZATIONS).min(self.realizations)
    }

    fn given_slot(&self, g: usize, j: usize) -> usize {
        g * self.given.len() + j
    }

    fn synthetic_slot(&self, g: usize, i: usize, r: usize) -> usize {
        let b = r / BATCH_REALIZATIONS;
        let range = self.batch_range(b);
        let nb = range.len();
        let rs = self.synthetic.len();
        self.groups * self.given.len()
            + b * self.groups * BATCH_REALIZATIONS * rs
            + ((g * nb + (r - range.start)) * rs + i)
    }
}

/// One synthetic road shape (unit `G_d(n0)`) and its IRIs over the evaluated section.
struct Shape<'a> {
    profile: Profile,
    iri_left: f64,
    iri_right: f64,
    _live: Live<'a>,
}

/// Counts live shapes (and the peak) by construction and drop.
struct LiveCounter {
    live: AtomicUsize,
    peak: AtomicUsize,
}

struct Live<'a>(&'a LiveCounter);

impl<'a> Live<'a> {
    fn new(c: &'a LiveCounter) -> Live<'a> {
        let n = c.live.fetch_add(1, Ordering::SeqCst) + 1;
        c.peak.fetch_max(n, Ordering::SeqCst);
        Live(c)
    }
}

impl Drop for Live<'_> {
    fn drop(&mut self) {
        self.0.live.fetch_sub(1, Ordering::SeqCst);
    }
}

/// A given profile with its IRIs.
struct Given {
    profile: Arc<Profile>,
    iri_left: f64,
    iri_right: f64,
}

/// Where a row's station forces come from: a full run, or an in-contact linear
/// response with the scale of its road.
#[derive(Clone, Copy)]
enum Forces<'a> {
    Run(&'a crate::sim::Run),
    Scaled(&'a crate::sim::LinearResponse, f64),
}

/// IRI of both tracks over `[from, to]`.
fn section_iri(p: &Profile, from: f64, to: f64) -> Result<(f64, f64)> {
    let (i0, i1) = p.index_range(from, to)?;
    Ok((
        iri::iri_m_per_km(&p.left()[i0..=i1], p.dx_m)?,
        iri::iri_m_per_km(&p.right()[i0..=i1], p.dx_m)?,
    ))
}

/// Names of the numbers of a [`Criteria`], in the order of [`criteria_to_array`].
pub const CRITERIA_FIELDS: [&str; 21] = [
    "power",
    "static_aggregate_zero_crossfall",
    "static_aggregate_left",
    "static_aggregate_right",
    "p95_left",
    "p95_right",
    "p95_norm_left",
    "p95_norm_right",
    "lr_difference_pct",
    "dafc_left",
    "dafc_right",
    "dlc_front_left",
    "dlc_front_right",
    "dlc_rear_left",
    "dlc_rear_right",
    "mean_force_front_left_n",
    "mean_force_front_right_n",
    "mean_force_rear_left_n",
    "mean_force_rear_right_n",
    "static_lef_left",
    "static_lef_right",
];

/// Every number of `c`, in the order of [`CRITERIA_FIELDS`] (plus the lift-off
/// fraction last), for checks and compact storage.
pub fn criteria_to_array(c: &Criteria) -> [f64; 22] {
    let d = c.dlc.to_array();
    let m = c.mean_force_n.to_array();
    [
        c.power,
        c.static_aggregate_zero_crossfall,
        c.static_aggregate_left,
        c.static_aggregate_right,
        c.p95_left,
        c.p95_right,
        c.p95_norm_left,
        c.p95_norm_right,
        c.lr_difference_pct,
        c.dafc_left,
        c.dafc_right,
        d[0],
        d[1],
        d[2],
        d[3],
        m[0],
        m[1],
        m[2],
        m[3],
        c.static_lef_left,
        c.static_lef_right,
        c.liftoff_fraction,
    ]
}

/// The inverse of [`criteria_to_array`].
pub fn criteria_from_array(a: &[f64; 22]) -> Criteria {
    Criteria {
        power: a[0],
        static_aggregate_zero_crossfall: a[1],
        static_aggregate_left: a[2],
        static_aggregate_right: a[3],
        p95_left: a[4],
        p95_right: a[5],
        p95_norm_left: a[6],
        p95_norm_right: a[7],
        lr_difference_pct: a[8],
        dafc_left: a[9],
        dafc_right: a[10],
        dlc: [a[11], a[12], a[13], a[14]].into(),
        mean_force_n: [a[15], a[16], a[17], a[18]].into(),
        static_lef_left: a[19],
        static_lef_right: a[20],
        liftoff_fraction: a[21],
    }
}

/// The first non-finite number of a record, by name: a run that produced one
/// blew up, and is a failure rather than a row.
pub fn non_finite(iri: (f64, f64), criteria: &[Criteria]) -> Option<(&'static str, f64)> {
    if !iri.0.is_finite() {
        return Some(("iri_left_m_per_km", iri.0));
    }
    if !iri.1.is_finite() {
        return Some(("iri_right_m_per_km", iri.1));
    }
    for c in criteria {
        let a = criteria_to_array(c);
        for (k, &x) in a.iter().enumerate() {
            if !x.is_finite() {
                return Some((
                    CRITERIA_FIELDS
                        .get(k)
                        .copied()
                        .unwrap_or("liftoff_fraction"),
                    x,
                ));
            }
        }
    }
    None
}

/// A finished run, or its failure if some number is not finite.
fn done(
    iri: (f64, f64),
    nonlinear_run: bool,
    criteria: Vec<Criteria>,
    warnings: WarningSet,
) -> RunOutcome {
    match non_finite(iri, &criteria) {
        Some((name, x)) => RunOutcome::Failed {
            reason: format!(
                "numerical failure: {name} is not finite ({}; the run blew up, no row is written for it)",
                non_finite_word(x)
            ),
        },
        None => RunOutcome::Done {
            iri_left_m_per_km: iri.0,
            iri_right_m_per_km: iri.1,
            nonlinear_run,
            criteria,
            warnings,
        },
    }
}

/// Words for a non-finite number, so no `inf`/`NaN` text reaches an output.
pub fn non_finite_word(x: f64) -> &'static str {
    if x.is_nan() {
        "not a number"
    } else if x > 0.0 {
        "overflowed to +infinity"
    } else {
        "overflowed to -infinity"
    }
}

fn failed(e: &Error) -> RunOutcome {
    RunOutcome::Failed {
        // A run failure's own reason; other errors say what kind they are.
        reason: match e {
            Error::RunFailed { reason } => reason.clone(),
            other => other.to_string(),
        },
    }
}

/// Run `study` in parallel (rayon's current pool), keeping every row in memory:
/// [`run_into`] a [`MemoryStore`], then [`visit`]. `progress(done_rows,
/// total_rows)` is called as runs finish; setting `cancel` stops scheduling new
/// runs. A run that fails is a [`RunFailure`] in the outcome, not an error; an
/// error is a study that cannot start (an invalid study).
pub fn run(
    study: &Study,
    progress: &(dyn Fn(usize, usize) + Sync),
    cancel: &AtomicBool,
) -> Result<StudyOutcome> {
    let mut store = MemoryStore::default();
    let ran = run_into(study, progress, cancel, false, &mut store)?;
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

/// Run `study` in parallel (rayon's current pool) and push every run's outcome
/// into `store` in slot order. Realizations go in batches of
/// [`BATCH_REALIZATIONS`]: their road shapes are synthesized, every
/// (vehicle, speed, crossfall) is run on them, the outcomes are pushed and the
/// shapes dropped, so memory does not grow with the realization count.
/// `cancel` is checked before every shape and every run; with `fail_fast` the
/// first failed run sets it. The outcomes do not depend on the thread count.
pub fn run_into<S: RunStore>(
    study: &Study,
    progress: &(dyn Fn(usize, usize) + Sync),
    cancel: &AtomicBool,
    fail_fast: bool,
    store: &mut S,
) -> std::result::Result<Ran, S::Error> {
    study.validate()?;
    let spec = &study.road_spec;
    let max_wheelbase = study
        .vehicles
        .iter()
        .map(|v| v.params.wheelbase_m())
        .fold(0.0, f64::max);
    for v in &study.vehicles {
        Model::new(&v.params, 0.0)?;
    }
    let section = (spec.lead_in_m, spec.lead_in_m + spec.length_m);
    let layout = Layout::of(study);
    let given: Vec<Given> = layout
        .given
        .iter()
        .filter_map(|&k| match &study.roads[k] {
            RoadCase::Profile { profile, .. } => Some(profile),
            _ => None,
        })
        .map(|profile| {
            let from = profile.start_m + spec.lead_in_m;
            let to = (from + spec.length_m).min(profile.end_m() - max_wheelbase);
            let (l, r) = section_iri(profile, from, to)?;
            Ok(Given {
                profile: profile.clone(),
                iri_left: l,
                iri_right: r,
            })
        })
        .collect::<Result<_>>()?;
    let synthetic: Vec<&RoadCase> = layout.synthetic.iter().map(|&k| &study.roads[k]).collect();
    let groups: Vec<(usize, f64, f64)> = (0..study.vehicles.len())
        .flat_map(|v| {
            study
                .speeds_kmh
                .iter()
                .flat_map(move |&s| study.crossfalls_pct.iter().map(move |&c| (v, s, c)))
        })
        .collect();
    let total_rows = study.row_count();
    let powers = study.powers.len();
    let done_rows = AtomicUsize::new(0);
    let failures = AtomicUsize::new(0);
    let counted = |outcomes: &[Option<RunOutcome>]| {
        let mut rows = 0;
        for o in outcomes.iter().flatten() {
            rows += powers;
            if matches!(o, RunOutcome::Failed { .. }) {
                failures.fetch_add(1, Ordering::Relaxed);
                if fail_fast {
                    cancel.store(true, Ordering::SeqCst);
                }
            }
        }
        if rows > 0 {
            progress(
                done_rows.fetch_add(rows, Ordering::Relaxed) + rows,
                total_rows,
            );
        }
    };
    let mut cancelled = false;

    // Given profiles: one run per (group, profile).
    let tasks: Vec<(usize, usize)> = (0..groups.len())
        .flat_map(|g| (0..given.len()).map(move |j| (g, j)))
        .collect();
    let outcomes: Vec<Option<RunOutcome>> = tasks
        .par_iter()
        .map(|&(g, j)| {
            if cancel.load(Ordering::SeqCst) {
                return None;
            }
            let (v, speed, c) = groups[g];
            let o = run_given(study, &study.vehicles[v], speed, c, &given[j]);
            let o = [Some(o)];
            counted(&o);
            let [o] = o;
            o
        })
        .collect();
    cancelled |= outcomes.iter().any(Option::is_none);
    store.push(outcomes)?;

    // Synthetic roads, batch by batch.
    let live = LiveCounter {
        live: AtomicUsize::new(0),
        peak: AtomicUsize::new(0),
    };
    let batches = layout.batches();
    for b in 0..batches {
        let range = layout.batch_range(b);
        let shapes: Vec<Option<std::result::Result<Shape<'_>, Error>>> = range
            .clone()
            .into_par_iter()
            .map(|r| {
                if cancel.load(Ordering::SeqCst) {
                    return None;
                }
                Some(make_shape(study, r, max_wheelbase, section, &live))
            })
            .collect();
        let tasks: Vec<(usize, usize)> = (0..groups.len())
            .flat_map(|g| (0..range.len()).map(move |k| (g, k)))
            .collect();
        let per_task: Vec<Vec<Option<RunOutcome>>> = tasks
            .par_iter()
            .map(|&(g, k)| {
                let shape = match &shapes[k] {
                    None => return vec![None; synthetic.len()],
                    Some(Err(e)) => {
                        let o = vec![Some(failed(e)); synthetic.len()];
                        counted(&o);
                        return o;
                    }
                    Some(Ok(s)) => s,
                };
                if cancel.load(Ordering::SeqCst) {
                    return vec![None; synthetic.len()];
                }
                let (v, speed, c) = groups[g];
                let o: Vec<Option<RunOutcome>> =
                    run_shape(study, &study.vehicles[v], speed, c, shape, &synthetic)
                        .into_iter()
                        .map(Some)
                        .collect();
                counted(&o);
                o
            })
            .collect();
        drop(shapes);
        let outcomes: Vec<Option<RunOutcome>> = per_task.into_iter().flatten().collect();
        cancelled |= outcomes.iter().any(Option::is_none);
        store.push(outcomes)?;
        if cancel.load(Ordering::SeqCst) {
            cancelled |= b + 1 < batches;
            break;
        }
    }
    Ok(Ran {
        total_rows,
        cancelled,
        failed_runs: failures.load(Ordering::SeqCst),
        batches,
        peak_live_shapes: live.peak.load(Ordering::SeqCst),
    })
}

/// Realization `r`'s road shape: unit `G_d(n0)`, seed `seed + r`.
fn make_shape<'a>(
    study: &Study,
    r: usize,
    max_wheelbase: f64,
    section: (f64, f64),
    live: &'a LiveCounter,
) -> Result<Shape<'a>> {
    let spec = &study.road_spec;
    let seed = realization_seed(study.seed, r)?;
    let s = RoadSpec {
        roughness: Roughness::Gd0(1.0),
        seed,
        tail_m: spec.tail_m.max(max_wheelbase + 1.0),
        ..spec.clone()
    };
    let profile = iso8608::generate(&s)?;
    let (iri_left, iri_right) = section_iri(&profile, section.0, section.1)?;
    Ok(Shape {
        profile,
        iri_left,
        iri_right,
        _live: Live::new(live),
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

/// The criteria of every exponent.
fn criteria_all(study: &Study, forces: Forces<'_>, zero: [f64; 4]) -> Result<Vec<Criteria>> {
    study
        .powers
        .iter()
        .map(|&power| match forces {
            Forces::Run(run) => damage::criteria(run, zero, power),
            Forces::Scaled(lin, a) => damage::criteria_scaled(lin, a, zero, power),
        })
        .collect()
}

/// The warnings that depend on the vehicle, speed and stations only (as `simulate`'s).
fn task_warnings(model: &Model, speed: f64, cfg: &RunConfig, start_m: f64) -> WarningSet {
    let found = [
        warnings::unusual_speed(speed),
        warnings::coarse_spacing(model, speed, cfg.station_dx_m),
        warnings::short_lead_in(model, speed, cfg.section_m.0 - start_m),
    ];
    WarningSet::of(found.iter().flatten())
}

/// One shape's runs for one vehicle, speed and crossfall: an outcome per synthetic road.
fn run_shape(
    study: &Study,
    vehicle: &VehicleCase,
    speed: f64,
    c: f64,
    shape: &Shape<'_>,
    synthetic: &[&RoadCase],
) -> Vec<RunOutcome> {
    let spec = &study.road_spec;
    let p = &shape.profile;
    let setup = (|| {
        let zero = Model::zero_crossfall_loads_n(&vehicle.params)?;
        let model = Model::new(&vehicle.params, c)?;
        let sim = Simulator::new(&model, speed, p.dx_m)?;
        let cfg = RunConfig::new(
            p,
            vehicle.params.wheelbase_m(),
            speed,
            spec.lead_in_m,
            Some(spec.length_m),
        )?;
        let linear = sim.linear_response(p, cfg.section_m, cfg.station_dx_m)?;
        let base = task_warnings(&model, speed, &cfg, p.start_m);
        Ok::<_, Error>((zero, sim, cfg, linear, base))
    })();
    let (zero, sim, cfg, linear, base) = match setup {
        Ok(x) => x,
        Err(e) => return vec![failed(&e); synthetic.len()],
    };
    synthetic
        .iter()
        .map(|road| {
            let scale = match **road {
                RoadCase::Iri(x) => x / shape.iri_left,
                RoadCase::Class(k) => k.gd0_m3().sqrt(),
                RoadCase::Gd0(g) => g.sqrt(),
                RoadCase::Profile { .. } => {
                    return RunOutcome::Failed {
                        reason: "internal: a given profile among the synthetic roads".into(),
                    };
                }
            };
            let iris = (scale * shape.iri_left, scale * shape.iri_right);
            let one = || -> Result<RunOutcome> {
                let rough = warnings::rough_road(&[iris.0, iris.1]);
                let mut found = WarningSet(base.0 | WarningSet::of(&rough).0);
                if linear.stays_in_contact(scale) {
                    let crit = criteria_all(study, Forces::Scaled(&linear, scale), zero)?;
                    Ok(done(iris, false, crit, found))
                } else {
                    let mut q = p.clone();
                    for t in &mut q.tracks {
                        for e in &mut t.elevation_m {
                            *e *= scale;
                        }
                    }
                    let run = sim.run(&q, cfg.section_m, cfg.station_dx_m)?;
                    let crit = criteria_all(study, Forces::Run(&run), zero)?;
                    let lift = warnings::liftoff(run.liftoff_stations, run.distance_m.len());
                    found.0 |= WarningSet::of(&lift).0;
                    Ok(done(iris, true, crit, found))
                }
            };
            one().unwrap_or_else(|e| failed(&e))
        })
        .collect()
}

/// A given profile's run for one vehicle, speed and crossfall.
fn run_given(
    study: &Study,
    vehicle: &VehicleCase,
    speed: f64,
    c: f64,
    given: &Given,
) -> RunOutcome {
    let spec = &study.road_spec;
    let p = &*given.profile;
    let one = || -> Result<RunOutcome> {
        let zero = Model::zero_crossfall_loads_n(&vehicle.params)?;
        let model = Model::new(&vehicle.params, c)?;
        let sim = Simulator::new(&model, speed, p.dx_m)?;
        let cfg = RunConfig::new(
            p,
            vehicle.params.wheelbase_m(),
            speed,
            spec.lead_in_m,
            Some(spec.length_m),
        )?;
        let run = sim.run(p, cfg.section_m, cfg.station_dx_m)?;
        let crit = criteria_all(study, Forces::Run(&run), zero)?;
        let params = &vehicle.params;
        let found = [
            warnings::rough_road(&[given.iri_left, given.iri_right]),
            warnings::liftoff(run.liftoff_stations, run.distance_m.len()),
            warnings::one_track(p),
            warnings::cross_slope(p, params.t_f + params.t_r),
        ];
        let found = WarningSet(
            task_warnings(&model, speed, &cfg, p.start_m).0
                | WarningSet::of(found.iter().flatten()).0,
        );
        Ok(done(
            (given.iri_left, given.iri_right),
            run.liftoff_steps > 0,
            crit,
            found,
        ))
    };
    one().unwrap_or_else(|e| failed(&e))
}

/// What [`visit`] hands on, in the study's fixed order.
#[derive(Debug, Clone, Copy)]
pub enum Item<'a> {
    /// A finished row.
    Record(&'a RunRecord),
    /// A failed run.
    Failure(&'a RunFailure),
    /// A cell over the realizations, after its last row (cells with no row are skipped).
    Cell(&'a Cell),
}

/// Read the outcomes of [`run_into`] back from `store` in the study's fixed order
/// (vehicle → speed → crossfall → road → realization → exponent) and hand on every
/// row and failure, and after each (vehicle, speed, crossfall, road) its cells (one
/// per exponent, over the finished realizations). Holds one road's values of one
/// (vehicle, speed, crossfall) at a time: 3 numbers per realization and exponent.
/// The cells are exactly [`cells`] of the rows.
pub fn visit<S: RunStore>(
    study: &Study,
    store: &mut S,
    f: &mut dyn FnMut(Item<'_>) -> std::result::Result<(), S::Error>,
) -> std::result::Result<(), S::Error> {
    let layout = Layout::of(study);
    let mut g = 0;
    for vehicle in &study.vehicles {
        for &speed in &study.speeds_kmh {
            for &c in &study.crossfalls_pct {
                for (k, road) in study.roads.iter().enumerate() {
                    let label = road.label();
                    let target = match road {
                        RoadCase::Iri(x) => Some(*x),
                        _ => None,
                    };
                    let src = match layout.synthetic.iter().position(|&x| x == k) {
                        Some(i) => Ok(i),
                        None => Err(layout.given.iter().position(|&x| x == k).unwrap_or(0)),
                    };
                    let count = if src.is_ok() { layout.realizations } else { 1 };
                    let slot = |r: usize| match src {
                        Ok(i) => layout.synthetic_slot(g, i, r),
                        Err(j) => layout.given_slot(g, j),
                    };
                    let synthetic = !matches!(road, RoadCase::Profile { .. });
                    let mut values: Vec<[Vec<f64>; 3]> =
                        vec![[Vec::new(), Vec::new(), Vec::new()]; study.powers.len()];
                    for r in 0..count {
                        let seed = if synthetic {
                            Some(realization_seed(study.seed, r)?)
                        } else {
                            None
                        };
                        match store.get(slot(r))? {
                            None => {}
                            Some(RunOutcome::Failed { reason }) => f(Item::Failure(&RunFailure {
                                vehicle: vehicle.name.clone(),
                                road: label.clone(),
                                speed_kmh: speed,
                                crossfall_pct: c,
                                realization: r,
                                seed,
                                reason,
                            }))?,
                            Some(RunOutcome::Done {
                                iri_left_m_per_km,
                                iri_right_m_per_km,
                                nonlinear_run,
                                criteria,
                                warnings,
                            }) => {
                                for (pi, crit) in criteria.into_iter().enumerate() {
                                    if let Some(v) = values.get_mut(pi) {
                                        v[0].push(crit.lr_difference_pct);
                                        v[1].push(crit.p95_norm_left);
                                        v[2].push(crit.p95_norm_right);
                                    }
                                    f(Item::Record(&RunRecord {
                                        vehicle: vehicle.name.clone(),
                                        road: label.clone(),
                                        iri_target_m_per_km: target,
                                        speed_kmh: speed,
                                        crossfall_pct: c,
                                        realization: r,
                                        seed,
                                        iri_left_m_per_km,
                                        iri_right_m_per_km,
                                        criteria: crit,
                                        nonlinear_run,
                                        warnings,
                                    }))?;
                                }
                            }
                        }
                    }
                    for (pi, v) in values.iter().enumerate() {
                        if v[0].is_empty() {
                            continue;
                        }
                        f(Item::Cell(&Cell {
                            vehicle: vehicle.name.clone(),
                            road: label.clone(),
                            iri_target_m_per_km: target,
                            speed_kmh: speed,
                            crossfall_pct: c,
                            power: study.powers[pi],
                            lr_difference_pct: Spread::of(&v[0]),
                            p95_norm_left: Spread::of(&v[1]),
                            p95_norm_right: Spread::of(&v[2]),
                        }))?;
                    }
                }
                g += 1;
            }
        }
    }
    Ok(())
}

/// Mean, 95 % confidence interval of the mean (Student t) and the 2.5–97.5 % spread of
/// single realizations, of a set of values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spread {
    /// Number of values.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (N − 1).
    pub std: f64,
    /// 95 % confidence interval of the mean (Student t), lower and upper bound;
    /// `None` for n = 1 (one value has no interval).
    pub ci95: Option<(f64, f64)>,
    /// 2.5th percentile of the values (where one realization may fall).
    pub p2_5: f64,
    /// 97.5th percentile of the values.
    pub p97_5: f64,
}

/// Two-sided 95 % Student-t quantile for `dof` degrees of freedom.
pub fn t95(dof: usize) -> f64 {
    let nu = dof as f64;
    // P(|T| > t) = I_{ν/(ν+t²)}(ν/2, 1/2) = 0.05.
    let x = puruspe::invbetai(0.05, nu / 2.0, 0.5);
    (nu * (1.0 - x) / x).sqrt()
}

impl Spread {
    /// The spread of `values` (non-empty).
    pub fn of(values: &[f64]) -> Spread {
        let n = values.len();
        let mean = values.iter().sum::<f64>() / n as f64;
        let std = if n > 1 {
            (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
        } else {
            0.0
        };
        let ci95 = (n > 1).then(|| {
            let half = t95(n - 1) * std / (n as f64).sqrt();
            (mean - half, mean + half)
        });
        Spread {
            n,
            mean,
            std,
            ci95,
            p2_5: damage::percentile(values, 2.5),
            p97_5: damage::percentile(values, 97.5),
        }
    }
}

/// A cell of results over realizations: rows with equal vehicle, road, speed,
/// crossfall and exponent.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    /// Vehicle label.
    pub vehicle: String,
    /// Road label.
    pub road: String,
    /// Target IRI, if a synthetic IRI road.
    pub iri_target_m_per_km: Option<f64>,
    /// Speed, km/h.
    pub speed_kmh: f64,
    /// Crossfall, %.
    pub crossfall_pct: f64,
    /// Exponent.
    pub power: f64,
    /// Left–right difference, %.
    pub lr_difference_pct: Spread,
    /// Normalized left p95.
    pub p95_norm_left: Spread,
    /// Normalized right p95.
    pub p95_norm_right: Spread,
}

/// Group `records` into cells over realizations, in first-appearance order.
pub fn cells(records: &[RunRecord]) -> Vec<Cell> {
    let mut keys: Vec<(String, String, u64, u64, u64)> = Vec::new();
    let mut groups: Vec<Vec<&RunRecord>> = Vec::new();
    for r in records {
        let key = (
            r.vehicle.clone(),
            r.road.clone(),
            r.speed_kmh.to_bits(),
            r.crossfall_pct.to_bits(),
            r.criteria.power.to_bits(),
        );
        match keys.iter().position(|k| *k == key) {
            Some(i) => groups[i].push(r),
            None => {
                keys.push(key);
                groups.push(vec![r]);
            }
        }
    }
    groups
        .into_iter()
        .map(|g| {
            let f = |get: fn(&RunRecord) -> f64| {
                Spread::of(&g.iter().map(|r| get(r)).collect::<Vec<_>>())
            };
            let r0 = g[0];
            Cell {
                vehicle: r0.vehicle.clone(),
                road: r0.road.clone(),
                iri_target_m_per_km: r0.iri_target_m_per_km,
                speed_kmh: r0.speed_kmh,
                crossfall_pct: r0.crossfall_pct,
                power: r0.criteria.power,
                lr_difference_pct: f(|r| r.criteria.lr_difference_pct),
                p95_norm_left: f(|r| r.criteria.p95_norm_left),
                p95_norm_right: f(|r| r.criteria.p95_norm_right),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t_quantiles_match_tables() {
        // Standard t tables: t_{0.975}(1) = 12.706, (9) = 2.262, (30) = 2.042.
        assert!((t95(1) - 12.706).abs() < 1e-3);
        assert!((t95(9) - 2.262).abs() < 1e-3);
        assert!((t95(30) - 2.042).abs() < 1e-3);
    }

    #[test]
    fn paper_table_lookup() {
        assert_eq!(paper_table_5_1(80.0, 2.0, 2.0), Some(43.73));
        assert_eq!(paper_table_5_1(120.0, 5.0, 10.0), Some(78.39));
        assert_eq!(paper_table_5_1(70.0, 2.0, 2.0), None);
    }
}
