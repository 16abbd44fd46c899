//! The front door: one vehicle over one road in one scenario, and everything a
//! front end reports about it ([`evaluate`] → [`RunReport`]).
//!
//! The finer parts ([`crate::sim::Simulator`], [`crate::damage`],
//! [`crate::warnings`]) stay public for studies and experts; this module only
//! composes them the way `roadwear simulate` and the Python package do.

use serde::Serialize;

use crate::damage::{self, Criteria};
use crate::road::{Geometry, Profile, Track, iri};
use crate::sim::{RoadShape, Run, RunConfig, Simulator};
use crate::vehicle::model::VehicleSpec;
use crate::vehicle::{Model, Vehicle};
use crate::warnings::{self, Warning};
use crate::{Error, Result};

/// Which stations a run evaluates (MODEL.md 4). Stations are the road's samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stations {
    /// From `lead_in_m` after the road's start for `length_m` (`None`: to the last
    /// station both axles reach). The vehicle starts at the road's start.
    LeadIn {
        /// Road before the first station, m (at least the wheelbase).
        lead_in_m: f64,
        /// Evaluated length, m; clipped to the last station both axles reach.
        length_m: Option<f64>,
    },
    /// `[from_m, to_m]` in the road's own chainage; the vehicle starts `lead_in_m`
    /// before `from_m`, or at the road's start if that is nearer.
    Section {
        /// First station, m (chainage).
        from_m: f64,
        /// Last station, m (chainage).
        to_m: f64,
        /// Road driven before `from_m`, m.
        lead_in_m: f64,
    },
}

impl Default for Stations {
    /// MODEL.md 4: 1 km after a 100 m lead-in.
    fn default() -> Self {
        Stations::LeadIn {
            lead_in_m: crate::limits::LEAD_IN_M,
            length_m: Some(crate::limits::LENGTH_M),
        }
    }
}

/// What to run: speed, crossfall, force exponent, stations. `Default` is the paper's
/// standard run (80 km/h, level, fourth power, 1 km after 100 m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scenario {
    /// Constant forward speed, km/h.
    pub speed_kmh: f64,
    /// Crossfall, %, positive when the road falls to the left.
    pub crossfall_pct: f64,
    /// Force exponent `n` of the aggregate `Σ P^n`.
    pub power: f64,
    /// Which stations are evaluated.
    pub stations: Stations,
}

impl Default for Scenario {
    fn default() -> Self {
        Scenario {
            speed_kmh: 80.0,
            crossfall_pct: 0.0,
            power: 4.0,
            stations: Stations::default(),
        }
    }
}

/// Static and dynamic load equivalency of one axle (paper Eq. 1, `(P/P_ref)^n`,
/// `P_ref` the static load at zero crossfall).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AxleEquivalency {
    /// The axle's name (the key when written: see [`RunReport::load_equivalency_by_axle`]).
    #[serde(skip)]
    pub axle: String,
    /// Static axle load at this crossfall, N.
    pub static_load_n: f64,
    /// Static axle load at zero crossfall, N.
    pub static_load_zero_crossfall_n: f64,
    /// Mean of the axle load over the stations, N.
    pub dynamic_mean_load_n: f64,
    /// `(static / zero-crossfall static)^n` of the axle load.
    pub static_lef: f64,
    /// `(dynamic mean / zero-crossfall static)^n` of the axle load.
    pub dynamic_mean_lef: f64,
    /// `(static / zero-crossfall static)^n` of the left tyre.
    pub static_lef_left_tyre: f64,
    /// `(static / zero-crossfall static)^n` of the right tyre.
    pub static_lef_right_tyre: f64,
}

/// Everything one run produces.
#[derive(Debug, Clone)]
pub struct RunReport {
    /// The stations and grids that were run.
    pub config: RunConfig,
    /// Distance of the road's first sample that was driven, m (the vehicle's start).
    pub start_m: f64,
    /// Tyre forces at the stations.
    pub run: Run,
    /// The damage criteria (MODEL.md 4).
    pub criteria: Criteria,
    /// Static wheel loads at zero crossfall, N (FL, FR, RL, RR, …).
    pub static_zero_crossfall_n: Vec<f64>,
    /// IRI of the left and right tracks over the stations, m/km (`None` when the
    /// section is too short for the IRI filter).
    pub iri_m_per_km: [Option<f64>; 2],
    /// Per-axle load equivalency, front to back.
    pub load_equivalency: Vec<AxleEquivalency>,
    /// Everything doubtful about the run.
    pub warnings: Vec<Warning>,
}

impl RunReport {
    /// The left and right aggregates `Σ_axles P^n` at the stations, N^n.
    pub fn aggregates(&self) -> [Vec<f64>; 2] {
        let n = self.criteria.power;
        [
            damage::aggregate(&self.run.side(0), n),
            damage::aggregate(&self.run.side(1), n),
        ]
    }

    /// [`RunReport::load_equivalency`] keyed by axle name, in order (as written).
    pub fn load_equivalency_by_axle(&self) -> crate::named::Named<AxleEquivalency> {
        crate::named::Named(
            self.load_equivalency
                .iter()
                .map(|a| (a.axle.clone(), a.clone()))
                .collect(),
        )
    }

    /// Road before the first station, m.
    pub fn lead_in_m(&self) -> f64 {
        self.config.section_m.0 - self.start_m
    }
}

/// The stations of `stations` on `road` for a vehicle of wheelbase `wheelbase_m`,
/// and the part of the road driven (all of it, or from the lead-in before a
/// section). Stations are snapped to the road's samples; a section that runs past
/// the last station both axles reach is shortened with a warning.
pub fn resolve_stations(
    road: &Profile,
    wheelbase_m: f64,
    speed_kmh: f64,
    stations: &Stations,
    warnings: &mut Vec<Warning>,
) -> Result<(Option<usize>, RunConfig)> {
    let shape = RoadShape {
        start_m: road.start_m,
        dx_m: road.dx_m,
        samples: road.len(),
        level_m: [0.0; 2],
    };
    resolve_stations_on(&shape, wheelbase_m, speed_kmh, stations, warnings)
}

/// [`resolve_stations`] on a road known by its [`RoadShape`] (a streamed one).
pub fn resolve_stations_on(
    road: &RoadShape,
    wheelbase_m: f64,
    speed_kmh: f64,
    stations: &Stations,
    warnings: &mut Vec<Warning>,
) -> Result<(Option<usize>, RunConfig)> {
    let dx = road.dx_m;
    let last = crate::sim::last_station_of(road, wheelbase_m);
    let tol = 1e-9 * dx.max(1.0);
    let (first_sample, from, wanted_to) = match *stations {
        Stations::LeadIn {
            lead_in_m,
            length_m,
        } => {
            if !(lead_in_m.is_finite() && lead_in_m >= wheelbase_m - tol) {
                return Err(Error::param(
                    "lead_in_m",
                    lead_in_m,
                    &format!("a lead-in of at least the wheelbase, {wheelbase_m} m"),
                ));
            }
            if let Some(l) = length_m
                && !(l.is_finite() && l > 0.0)
            {
                return Err(Error::param("length_m", l, "a length > 0 m"));
            }
            let from = road.start_m + lead_in_m;
            (None, from, length_m.map_or(last, |l| from + l))
        }
        Stations::Section {
            from_m,
            to_m,
            lead_in_m,
        } => {
            let inside = |x: f64| x >= road.start_m + wheelbase_m - tol && x <= last + tol;
            if !(inside(from_m) && inside(to_m) && from_m < to_m) {
                return Err(Error::param(
                    "section_m",
                    format!("{from_m}:{to_m}"),
                    &format!(
                        "a section inside {}–{last} m, the part of the road both axles reach after a wheelbase of road",
                        road.start_m + wheelbase_m
                    ),
                ));
            }
            if !(lead_in_m.is_finite() && lead_in_m >= 0.0) {
                return Err(Error::param("lead_in_m", lead_in_m, "a lead-in ≥ 0 m"));
            }
            let start = (from_m - lead_in_m).max(road.start_m);
            let i0 = ((start - road.start_m) / dx + 1e-9).floor() as usize;
            (Some(i0), from_m, to_m)
        }
    };
    let start_m = road.start_m + first_sample.unwrap_or(0) as f64 * dx;
    // The first sample at or after `from`, and at least a wheelbase into the road driven.
    let mut from = road.start_m + ((from - road.start_m) / dx - 1e-9).ceil() * dx;
    while from < start_m + wheelbase_m - tol {
        from += dx;
    }
    let to = wanted_to.min(last);
    let n = ((to - from) / dx + 1e-9).floor();
    if n.is_nan() || n < 1.0 {
        return Err(Error::param(
            "section_m",
            format!("{from}:{wanted_to}"),
            &format!(
                "a section of at least two stations: the road runs {}–{} m and its last station both axles reach is at {last} m",
                road.start_m,
                road.end_m()
            ),
        ));
    }
    let to = from + n * dx;
    let clipped = matches!(
        stations,
        Stations::Section { .. }
            | Stations::LeadIn {
                length_m: Some(_),
                ..
            }
    );
    if clipped && wanted_to - to > 0.5 * dx {
        warnings.push(Warning::SectionShortened {
            asked_m: (from, wanted_to),
            got_m: (from, to),
            road_end_m: road.end_m(),
        });
    }
    let config = RunConfig {
        speed_kmh,
        section_m: (from, to),
        station_dx_m: dx,
        step_m: dx,
    };
    Ok((first_sample, config))
}

/// `profile` from sample `i0` on (the same chainage; the recorded section dropped).
fn slice_from(profile: &Profile, i0: usize) -> Result<Profile> {
    let tracks = profile
        .tracks
        .iter()
        .map(|t| Track {
            name: t.name.clone(),
            elevation_m: t.elevation_m[i0..].to_vec(),
        })
        .collect();
    let mut p = Profile::new(profile.distance_m(i0), profile.dx_m, tracks)?;
    p.title = profile.title.clone();
    Ok(p)
}

/// IRI of the first two tracks over the stations of `config`.
fn section_iri(road: &Profile, config: &RunConfig) -> [Option<f64>; 2] {
    let (a, b) = config.section_m;
    let Ok((i0, i1)) = road.index_range(a, b) else {
        return [None, None];
    };
    let (l, r) = (&road.left()[i0..=i1], &road.right()[i0..=i1]);
    iri::iri_m_per_km_pair(l, r, road.dx_m).map(Result::ok)
}

/// Load equivalency of axle `j` (wheels `2j`, `2j + 1`), its mean load the sum of
/// its wheels' means (`mean_force_n`, the criteria's: no third pass over the forces).
fn axle_equivalency(
    run: &Run,
    mean_force_n: &[f64],
    zero: &[f64],
    j: usize,
    power: f64,
) -> AxleEquivalency {
    let (l, r) = (2 * j, 2 * j + 1);
    let s = &run.static_loads_n;
    let static_load = s[l] + s[r];
    let zero_load = zero[l] + zero[r];
    let dyn_mean = mean_force_n[l] + mean_force_n[r];
    let wheel = &run.wheel_names[l];
    AxleEquivalency {
        axle: wheel.strip_suffix("_left").unwrap_or(wheel).to_string(),
        static_load_n: static_load,
        static_load_zero_crossfall_n: zero_load,
        dynamic_mean_load_n: dyn_mean,
        static_lef: damage::load_equivalency(static_load, zero_load, power),
        dynamic_mean_lef: damage::load_equivalency(dyn_mean, zero_load, power),
        static_lef_left_tyre: damage::load_equivalency(s[l], zero[l], power),
        static_lef_right_tyre: damage::load_equivalency(s[r], zero[r], power),
    }
}

/// Drive `vehicle` over `road` in `scenario`: forces, criteria, section IRI, load
/// equivalency and warnings.
///
/// ```
/// use roadwear::{Scenario, evaluate};
/// use roadwear::road::{RoadSpec, Roughness, iso8608};
/// use roadwear::vehicle::Vehicle;
///
/// // A 1.11 km ISO 8608 road of IRI 2 m/km, the paper's truck at 80 km/h on 2 % crossfall.
/// let road = iso8608::generate(&RoadSpec { roughness: Roughness::Iri(2.0), ..Default::default() })?;
/// let scenario = Scenario { crossfall_pct: 2.0, ..Default::default() };
/// let report = evaluate(&Vehicle::default(), &road, &scenario)?;
/// // The left (downhill) wheel path carries more: its 95th percentile is the larger.
/// assert!(report.criteria.p95_norm_left > report.criteria.p95_norm_right);
/// assert_eq!(report.run.distance_m.len(), 20_001);
/// # Ok::<(), roadwear::Error>(())
/// ```
pub fn evaluate(
    vehicle: &(impl VehicleSpec + ?Sized),
    road: &Profile,
    scenario: &Scenario,
) -> Result<RunReport> {
    evaluate_on(vehicle, road, None, scenario)
}

/// [`evaluate`] on a road whose crossfall and curvature vary along it as `geometry`
/// (MODEL.md 7.2, in the road's chainage), which then replaces `scenario.crossfall_pct`.
///
/// The model is built at the geometry's mean over the stations (exactly the given
/// one when it is constant, so a constant geometry is the `crossfall_pct` run), and
/// the changes from it under each body drive the run.
pub fn evaluate_on(
    vehicle: &(impl VehicleSpec + ?Sized),
    road: &Profile,
    geometry: Option<&Geometry>,
    scenario: &Scenario,
) -> Result<RunReport> {
    evaluate_sharing(vehicle, road, geometry, scenario, None)
}

/// [`evaluate_on`] with the section's IRI given (`section_iri`, left and right:
/// the road's alone over the same stations, as another vehicle's report has it)
/// instead of computed.
pub(crate) fn evaluate_sharing(
    vehicle: &(impl VehicleSpec + ?Sized),
    road: &Profile,
    geometry: Option<&Geometry>,
    scenario: &Scenario,
    section_iri_m_per_km: Option<[Option<f64>; 2]>,
) -> Result<RunReport> {
    let d = drive_checked(vehicle, road, geometry, scenario, section_iri_m_per_km)?;
    let criteria = damage::criteria(&d.run, &d.static_zero_crossfall_n, scenario.power)?;
    let load_equivalency = (0..d.run.n_axles())
        .map(|j| {
            axle_equivalency(
                &d.run,
                &criteria.mean_force_n,
                &d.static_zero_crossfall_n,
                j,
                scenario.power,
            )
        })
        .collect();
    Ok(RunReport {
        config: d.config,
        start_m: d.start_m,
        run: d.run,
        criteria,
        static_zero_crossfall_n: d.static_zero_crossfall_n,
        iri_m_per_km: d.iri_m_per_km,
        load_equivalency,
        warnings: d.warnings,
    })
}

/// A run with its warnings, before its criteria: what [`RunReport`] is built on
/// (a network section takes only the criteria it writes).
pub(crate) struct Driven {
    /// See [`RunReport::config`].
    pub config: RunConfig,
    /// See [`RunReport::start_m`].
    pub start_m: f64,
    /// See [`RunReport::run`].
    pub run: Run,
    /// See [`RunReport::static_zero_crossfall_n`].
    pub static_zero_crossfall_n: Vec<f64>,
    /// See [`RunReport::iri_m_per_km`].
    pub iri_m_per_km: [Option<f64>; 2],
    /// See [`RunReport::warnings`].
    pub warnings: Vec<Warning>,
}

/// [`evaluate_sharing`] up to the criteria: the stations, the run, the section's
/// IRI (given, or computed) and the warnings.
pub(crate) fn drive_checked(
    vehicle: &(impl VehicleSpec + ?Sized),
    road: &Profile,
    geometry: Option<&Geometry>,
    scenario: &Scenario,
    section_iri_m_per_km: Option<[Option<f64>; 2]>,
) -> Result<Driven> {
    let vehicle: &Vehicle = &*vehicle.to_vehicle()?;
    let wheelbase_m = vehicle.length_m();
    let mut found = Vec::new();
    let (first_sample, config) = resolve_stations(
        road,
        wheelbase_m,
        scenario.speed_kmh,
        &scenario.stations,
        &mut found,
    )?;
    let sliced;
    let driven = match first_sample {
        Some(i0) if i0 > 0 => {
            sliced = slice_from(road, i0)?;
            &sliced
        }
        _ => road,
    };
    // One model: the modes for the two warnings that need them, the run, the
    // zero-crossfall normalizers.
    let speed_mps = config.speed_kmh / 3.6;
    let model = match geometry {
        None => Model::new(vehicle, scenario.crossfall_pct)?,
        Some(g) => {
            let (c, k) = if g.is_constant() {
                (g.crossfall_pct[0], g.curvature_1_per_m[0])
            } else {
                let n = config.station_count();
                let xs: Vec<f64> = (0..n)
                    .map(|i| config.section_m.0 + i as f64 * config.station_dx_m)
                    .collect();
                g.mean_at(&xs)
            };
            Model::on_curve(vehicle, c, speed_mps * speed_mps * k)?
        }
    };
    if let Some(g) = geometry {
        found.extend(warnings::geometry_coverage(g, config.section_m)?);
    }
    let modes = model.modes().unwrap_or_default();
    let run = Simulator::new(&model, config.speed_kmh, config.step_m)?.run_on(
        driven,
        geometry,
        config.section_m,
        config.station_dx_m,
    )?;
    let zero = model.zero_crossfall_wheel_loads_n.clone();
    let iri_m_per_km = section_iri_m_per_km.unwrap_or_else(|| section_iri(driven, &config));
    let stations = run.distance_m.len();
    let lead_in_m = config.section_m.0 - driven.start_m;
    let iri_max: Vec<f64> = iri_m_per_km.iter().flatten().copied().collect();
    found.extend(
        [
            warnings::one_track(driven),
            warnings::rough_road(&iri_max),
            warnings::smooth_road(&iri_max),
            warnings::spike(driven),
            warnings::unusual_speed(scenario.speed_kmh),
            warnings::coarse_spacing(&modes, scenario.speed_kmh, config.station_dx_m),
            warnings::cross_slope(driven, 2.0 * vehicle.mean_half_track_m()),
            warnings::short_lead_in(&modes, scenario.speed_kmh, lead_in_m),
            warnings::liftoff(run.liftoff_stations, stations),
        ]
        .into_iter()
        .flatten(),
    );
    if iri_m_per_km.iter().any(Option::is_none) {
        found.push(Warning::NoIri {
            section_m: config.section_m,
        });
    }
    Ok(Driven {
        config,
        start_m: driven.start_m,
        run,
        static_zero_crossfall_n: zero,
        iri_m_per_km,
        warnings: found,
    })
}
