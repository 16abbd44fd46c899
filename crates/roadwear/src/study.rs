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
use crate::{Error, Result};
use rayon::prelude::*;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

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
}

/// What a study produced: the finished rows, in the study's fixed order.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyOutcome {
    /// Finished rows (all of them unless cancelled).
    pub records: Vec<RunRecord>,
    /// Rows the full study has.
    pub total_rows: usize,
    /// True if the study was cancelled before all rows were computed.
    pub cancelled: bool,
}

/// One synthetic road shape (unit `G_d(n0)`) and its IRIs over the evaluated section.
struct Shape {
    profile: Profile,
    seed: u64,
    iri_left: f64,
    iri_right: f64,
}

/// A given profile with its IRIs.
struct Given {
    name: String,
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

/// Run `study` in parallel (rayon's current pool). `progress(done_rows, total_rows)` is
/// called as runs finish; setting `cancel` stops scheduling new runs.
pub fn run(
    study: &Study,
    progress: &(dyn Fn(usize, usize) + Sync),
    cancel: &AtomicBool,
) -> Result<StudyOutcome> {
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
    let has_synthetic = study
        .roads
        .iter()
        .any(|r| !matches!(r, RoadCase::Profile { .. }));

    // Road shapes, one per realization, in parallel; each from its own seed.
    let shapes: Vec<Shape> = if has_synthetic {
        (0..study.realizations)
            .into_par_iter()
            .map(|r| {
                let seed = study.seed.wrapping_add(r as u64);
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
                    seed,
                    iri_left,
                    iri_right,
                })
            })
            .collect::<Result<_>>()?
    } else {
        Vec::new()
    };
    let given: Vec<Given> = study
        .roads
        .iter()
        .filter_map(|r| match r {
            RoadCase::Profile { name, profile } => Some((name, profile)),
            _ => None,
        })
        .map(|(name, profile)| {
            let from = profile.start_m + spec.lead_in_m;
            let to = (from + spec.length_m).min(profile.end_m() - max_wheelbase);
            let (l, r) = section_iri(profile, from, to)?;
            Ok(Given {
                name: name.clone(),
                profile: profile.clone(),
                iri_left: l,
                iri_right: r,
            })
        })
        .collect::<Result<_>>()?;

    // Tasks: (vehicle, speed, crossfall, road source) where the source is a shape
    // (serving every synthetic level) or a given profile.
    #[derive(Clone, Copy)]
    enum Source {
        Shape(usize),
        Given(usize),
    }
    let mut tasks = Vec::new();
    for v in 0..study.vehicles.len() {
        for &speed in &study.speeds_kmh {
            for &c in &study.crossfalls_pct {
                for s in 0..shapes.len() {
                    tasks.push((v, speed, c, Source::Shape(s)));
                }
                for g in 0..given.len() {
                    tasks.push((v, speed, c, Source::Given(g)));
                }
            }
        }
    }
    let total_rows = study.row_count();
    let done = AtomicUsize::new(0);
    let synthetic: Vec<&RoadCase> = study
        .roads
        .iter()
        .filter(|r| !matches!(r, RoadCase::Profile { .. }))
        .collect();
    let results: Vec<Option<Vec<RunRecord>>> = tasks
        .par_iter()
        .map(|&(v, speed, c, source)| -> Result<Option<Vec<RunRecord>>> {
            if cancel.load(Ordering::Relaxed) {
                return Ok(None);
            }
            let vehicle = &study.vehicles[v];
            let zero = Model::zero_crossfall_loads_n(&vehicle.params)?;
            let model = Model::new(&vehicle.params, c)?;
            let mut rows = Vec::new();
            let mut push = |road: String,
                            target: Option<f64>,
                            seed,
                            realization,
                            iris: (f64, f64),
                            forces: Forces<'_>,
                            nonlinear|
             -> Result<()> {
                for &power in &study.powers {
                    rows.push(RunRecord {
                        vehicle: vehicle.name.clone(),
                        road: road.clone(),
                        iri_target_m_per_km: target,
                        speed_kmh: speed,
                        crossfall_pct: c,
                        realization,
                        seed,
                        iri_left_m_per_km: iris.0,
                        iri_right_m_per_km: iris.1,
                        criteria: match forces {
                            Forces::Run(run) => damage::criteria(run, zero, power)?,
                            Forces::Scaled(lin, a) => damage::criteria_scaled(lin, a, zero, power)?,
                        },
                        nonlinear_run: nonlinear,
                    });
                }
                Ok(())
            };
            match source {
                Source::Shape(s) => {
                    let shape = &shapes[s];
                    let p = &shape.profile;
                    let sim = Simulator::new(&model, speed, p.dx_m)?;
                    let cfg = RunConfig::new(
                        p,
                        vehicle.params.wheelbase_m(),
                        speed,
                        spec.lead_in_m,
                        Some(spec.length_m),
                    )?;
                    let linear = sim.linear_response(p, cfg.section_m, cfg.station_dx_m)?;
                    for road in &synthetic {
                        let (scale, target) = match **road {
                            RoadCase::Iri(x) => (x / shape.iri_left, Some(x)),
                            RoadCase::Class(k) => (k.gd0_m3().sqrt(), None),
                            RoadCase::Gd0(g) => (g.sqrt(), None),
                            RoadCase::Profile { .. } => unreachable!("filtered out"),
                        };
                        let iris = (scale * shape.iri_left, scale * shape.iri_right);
                        let label = road.label();
                        if linear.stays_in_contact(scale) {
                            let forces = Forces::Scaled(&linear, scale);
                            push(label, target, Some(shape.seed), s, iris, forces, false)?;
                        } else {
                            let mut q = p.clone();
                            for t in &mut q.tracks {
                                for e in &mut t.elevation_m {
                                    *e *= scale;
                                }
                            }
                            let run = sim.run(&q, cfg.section_m, cfg.station_dx_m)?;
                            push(
                                label,
                                target,
                                Some(shape.seed),
                                s,
                                iris,
                                Forces::Run(&run),
                                true,
                            )?;
                        }
                    }
                }
                Source::Given(g) => {
                    let given = &given[g];
                    let p = &*given.profile;
                    let sim = Simulator::new(&model, speed, p.dx_m)?;
                    let cfg = RunConfig::new(
                        p,
                        vehicle.params.wheelbase_m(),
                        speed,
                        spec.lead_in_m,
                        Some(spec.length_m),
                    )?;
                    let run = sim.run(p, cfg.section_m, cfg.station_dx_m)?;
                    let nonlinear = run.liftoff_steps > 0;
                    push(
                        given.name.clone(),
                        None,
                        None,
                        0,
                        (given.iri_left, given.iri_right),
                        Forces::Run(&run),
                        nonlinear,
                    )?;
                }
            }
            let n = done.fetch_add(rows.len(), Ordering::Relaxed) + rows.len();
            progress(n, total_rows);
            Ok(Some(rows))
        })
        .collect::<Result<_>>()?;

    // Reorder to vehicle → speed → crossfall → road → realization → power.
    let cancelled = results.iter().any(Option::is_none);
    let mut records: Vec<RunRecord> = results.into_iter().flatten().flatten().collect();
    let road_order = |label: &str| {
        study
            .roads
            .iter()
            .position(|r| r.label() == label)
            .unwrap_or(usize::MAX)
    };
    let vehicle_order = |label: &str| {
        study
            .vehicles
            .iter()
            .position(|v| v.name == label)
            .unwrap_or(usize::MAX)
    };
    let pos = |xs: &[f64], x: f64| xs.iter().position(|&v| v == x).unwrap_or(usize::MAX);
    records.sort_by_key(|r| {
        (
            vehicle_order(&r.vehicle),
            pos(&study.speeds_kmh, r.speed_kmh),
            pos(&study.crossfalls_pct, r.crossfall_pct),
            road_order(&r.road),
            r.realization,
            pos(&study.powers, r.criteria.power),
        )
    });
    Ok(StudyOutcome {
        records,
        total_rows,
        cancelled,
    })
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
    /// 95 % confidence interval of the mean, lower bound (= mean for n = 1).
    pub ci95_lo: f64,
    /// Upper bound.
    pub ci95_hi: f64,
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
        let half = if n > 1 {
            t95(n - 1) * std / (n as f64).sqrt()
        } else {
            0.0
        };
        Spread {
            n,
            mean,
            std,
            ci95_lo: mean - half,
            ci95_hi: mean + half,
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
