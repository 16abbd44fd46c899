//! `roadwear simulate`: the truck over one road at one speed and crossfall
//! (MODEL.md 3–5).
//!
//! Writes into `--out DIR`:
//!
//! | file | what |
//! | --- | --- |
//! | `forces.csv` | per station: distance, the four tyre forces (N) and the left/right aggregate `Σ_axles P^n` (N^n), after `#` lines with the inputs |
//! | `summary.json` | inputs, IRI of both tracks over the section, the damage criteria (MODEL.md 4), static loads, lift-off, load equivalency, warnings |
//! | `forces.svg`, `forces.png` | front and rear tyre forces with their static loads, and the aggregates normalized by the static zero-crossfall aggregate with their 95th percentiles |
//!
//! Stations: every sample of the road from its start + `--lead-in` for
//! `--length`, clipped to the last station both axles reach (the road's end
//! minus the wheelbase). A road file that records its evaluated section
//! (`# section_m:`) is evaluated over that section unless `--lead-in` or
//! `--length` is given. A synthesized road (`--iri`) is laid out exactly for
//! the asked lead-in and length, with `max(10 m, wheelbase + 1 m)` of road
//! after it.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::{ArgGroup, Args};
use plotters::style::RGBColor;
use roadwear::damage::{self, Criteria, PerTyre};
use roadwear::road::Profile;
use roadwear::road::iri::iri_m_per_km;
use roadwear::road::iso8608::{RoadSpec, Roughness, generate};
use roadwear::sim::{Run, RunConfig, simulate};
use roadwear::vehicle::{Model, VehicleParams};
use serde::Serialize;

use super::vehicle::{self, crossfall_pct};
use super::{non_negative_f64, positive_f64, print_stdout};
use crate::CliError;
use crate::formats::{self, fmt_f64};
use crate::output;
use crate::plot::{self, Panel, Series};

/// Default lead-in before the evaluated section, m (MODEL.md 4).
pub const DEFAULT_LEAD_IN_M: f64 = 100.0;
/// Default evaluated length, m (MODEL.md 4).
pub const DEFAULT_LENGTH_M: f64 = 1000.0;
/// Largest force exponent accepted (`P^n` of a 40 kN load overflows near n = 67).
pub const MAX_POWER: f64 = 20.0;
/// IRI above which a road is flagged as beyond the paper's range, m/km.
pub const IRI_WARN_M_PER_KM: f64 = 10.0;
/// Speeds outside this range are flagged, km/h.
pub const SPEED_WARN_KMH: (f64, f64) = (20.0, 150.0);
/// Highest in-contact frequency the station spacing should resolve, Hz (axle hop).
pub const AXLE_HOP_HZ: f64 = 10.0;
/// Samples per axle-hop period below which the spacing is flagged.
pub const SAMPLES_PER_PERIOD: f64 = 20.0;
/// Points kept per plotted series (min/max envelope per bucket beyond that).
const PLOT_POINTS: usize = 1200;

/// `roadwear simulate`: exactly one of `--road`, `--iri`.
#[derive(Debug, Args)]
#[command(group(ArgGroup::new("road_source").required(true).args(["road", "iri"])))]
pub struct SimulateArgs {
    /// Road profile file (.csv or .erd); a one-track file drives both wheel paths.
    #[arg(long, value_name = "FILE")]
    pub road: Option<PathBuf>,
    /// Synthesize an ISO 8608 dual-track road whose left track has this IRI over the section, m/km.
    #[arg(long, value_name = "M_PER_KM", value_parser = positive_f64, allow_negative_numbers = true)]
    pub iri: Option<f64>,
    /// Random seed of the synthesized road (with --iri; default 1).
    #[arg(long, value_name = "N", conflicts_with = "road")]
    pub seed: Option<u64>,
    /// Forward speed, km/h (at most 400).
    #[arg(long, value_name = "KMH", value_parser = speed_arg, allow_negative_numbers = true)]
    pub speed: f64,
    /// Road crossfall, %, positive when the road falls to the left (within ±20).
    #[arg(long, value_name = "PCT", value_parser = crossfall_pct, allow_negative_numbers = true)]
    pub crossfall: f64,
    /// Vehicle file (TOML, any subset of the keys of `roadwear vehicle template`); default: Table 3-1.
    #[arg(long, value_name = "FILE")]
    pub vehicle: Option<PathBuf>,
    /// Force exponent n of the aggregate Σ P^n (the fourth-power law by default).
    #[arg(long, value_name = "N", default_value_t = 4.0, value_parser = power_arg, allow_negative_numbers = true)]
    pub power: f64,
    /// Road before the evaluated section, not evaluated, m (default 100; at least the wheelbase).
    #[arg(long = "lead-in", value_name = "M", value_parser = non_negative_f64, allow_negative_numbers = true)]
    pub lead_in: Option<f64>,
    /// Length of the evaluated section, m (default 1000; clipped to what both axles reach on a road file).
    #[arg(long, value_name = "M", value_parser = positive_f64, allow_negative_numbers = true)]
    pub length: Option<f64>,
    /// Write into a non-empty output directory (files in it may be replaced).
    #[arg(long)]
    pub force: bool,
    /// Output directory (created if missing).
    #[arg(long, short = 'o', value_name = "DIR")]
    pub out: PathBuf,
}

/// Highest speed accepted, km/h (the simulator's limit).
pub const MAX_SPEED_KMH: f64 = 400.0;

/// clap value parser: a speed in (0, [`MAX_SPEED_KMH`]] km/h.
fn speed_arg(s: &str) -> Result<f64, String> {
    let v = positive_f64(s)?;
    if v <= MAX_SPEED_KMH {
        Ok(v)
    } else {
        Err(format!("expected a speed in (0, {MAX_SPEED_KMH}] km/h"))
    }
}

/// clap value parser: a force exponent in (0, [`MAX_POWER`]].
fn power_arg(s: &str) -> Result<f64, String> {
    let v = positive_f64(s)?;
    if v <= MAX_POWER {
        Ok(v)
    } else {
        Err(format!("expected an exponent in (0, {MAX_POWER}]"))
    }
}

/// Where the road came from, as recorded in `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum RoadSource {
    /// The `--road` file, as given.
    File(String),
    /// The generator settings of `--iri`.
    Generated(GeneratorSettings),
}

/// The synthesized road's settings (MODEL.md 2).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GeneratorSettings {
    /// `iso8608`.
    pub generator: String,
    /// Target IRI of the left track over the section, m/km.
    pub iri_m_per_km: f64,
    /// Random seed.
    pub seed: u64,
    /// Lead-in, m.
    pub lead_in_m: f64,
    /// Evaluated length, m.
    pub length_m: f64,
    /// Road after the section, m.
    pub tail_m: f64,
    /// Sample spacing, m.
    pub dx_m: f64,
    /// ISO 8608 waviness.
    pub waviness: f64,
    /// Distance between the tracks, m.
    pub track_width_m: f64,
    /// Coherence model of the two tracks.
    pub coherence: String,
}

/// The road, the stations and the warnings found while setting them up.
#[derive(Debug, Clone)]
pub struct Setup {
    /// The profile driven over.
    pub profile: Profile,
    /// Where it came from.
    pub source: RoadSource,
    /// Speed and stations.
    pub config: RunConfig,
    /// Warnings so far.
    pub warnings: Vec<String>,
}

/// Record a warning and print it on stderr.
fn warn(warnings: &mut Vec<String>, msg: String) {
    eprintln!("roadwear: warning: {msg}");
    warnings.push(msg);
}

/// The flag errors that need the vehicle: `--lead-in` at least the wheelbase.
fn check_lead_in(lead_in_m: f64, wheelbase_m: f64) -> Result<(), CliError> {
    if lead_in_m < wheelbase_m - 1e-9 {
        return Err(CliError::input(format!(
            "--lead-in {}: expected at least the wheelbase, {} m (the front axle starts that far into the road)",
            fmt_f64(lead_in_m),
            fmt_f64(wheelbase_m)
        )));
    }
    Ok(())
}

/// Road, stations and early warnings for `args` and a truck of `wheelbase_m`.
pub fn setup(args: &SimulateArgs, wheelbase_m: f64) -> anyhow::Result<Setup> {
    let mut warnings = Vec::new();
    if let Some(l) = args.lead_in {
        check_lead_in(l, wheelbase_m)?;
    }
    let (profile, source, config) = match (&args.road, args.iri) {
        (None, Some(iri)) => {
            let lead_in = args.lead_in.unwrap_or(DEFAULT_LEAD_IN_M);
            check_lead_in(lead_in, wheelbase_m)?;
            let length = args.length.unwrap_or(DEFAULT_LENGTH_M);
            let spec = RoadSpec {
                roughness: Roughness::Iri(iri),
                seed: args.seed.unwrap_or(RoadSpec::default().seed),
                length_m: length,
                lead_in_m: lead_in,
                tail_m: (wheelbase_m + 1.0).max(10.0),
                ..RoadSpec::default()
            };
            let profile = generate(&spec)?;
            let config = RunConfig::new(&profile, wheelbase_m, args.speed, lead_in, Some(length))?;
            let source = RoadSource::Generated(GeneratorSettings {
                generator: "iso8608".into(),
                iri_m_per_km: iri,
                seed: spec.seed,
                lead_in_m: spec.lead_in_m,
                length_m: spec.length_m,
                tail_m: spec.tail_m,
                dx_m: spec.dx_m,
                waviness: spec.waviness,
                track_width_m: spec.track_width_m,
                coherence: spec.coherence.name().into(),
            });
            (profile, source, config)
        }
        (Some(path), None) => {
            let profile = formats::read_profile(path)?;
            let name = path.display().to_string();
            match profile.tracks.len() {
                1 => warn(
                    &mut warnings,
                    format!(
                        "{name} has one track (`{}`): it drives both wheel paths, so left and right see the same road",
                        profile.tracks[0].name
                    ),
                ),
                2 => {}
                n => warn(
                    &mut warnings,
                    format!(
                        "{name} has {n} tracks: `{}` is the left wheel path, `{}` the right; the others are not used",
                        profile.tracks[0].name, profile.tracks[1].name
                    ),
                ),
            }
            let config = file_stations(args, &profile, wheelbase_m, &name, &mut warnings)?;
            (profile, RoadSource::File(name), config)
        }
        // clap's group makes exactly one of them present.
        _ => {
            return Err(
                CliError::input("expected exactly one of --road FILE and --iri M_PER_KM").into(),
            );
        }
    };
    Ok(Setup {
        profile,
        source,
        config,
        warnings,
    })
}

/// The stations on a road file (see the module docs).
fn file_stations(
    args: &SimulateArgs,
    profile: &Profile,
    wheelbase_m: f64,
    name: &str,
    warnings: &mut Vec<String>,
) -> Result<RunConfig, CliError> {
    let dx = profile.dx_m;
    let last_reached = profile.end_m() - wheelbase_m;
    let recorded = if args.lead_in.is_none() && args.length.is_none() {
        profile.section_m
    } else {
        None
    };
    let (from, wanted_to, what) = match recorded {
        Some((a, b)) => {
            if a - profile.start_m < wheelbase_m - 1e-9 {
                return Err(CliError::input(format!(
                    "{name}: its recorded section {}–{} m starts {} m into the road, less than the wheelbase ({} m); pass --lead-in and --length",
                    fmt_f64(a),
                    fmt_f64(b),
                    fmt_f64(a - profile.start_m),
                    fmt_f64(wheelbase_m)
                )));
            }
            (a, b, "the file's recorded section")
        }
        None => {
            let lead_in = args.lead_in.unwrap_or(DEFAULT_LEAD_IN_M);
            check_lead_in(lead_in, wheelbase_m)?;
            let from = profile.start_m + lead_in;
            (
                from,
                from + args.length.unwrap_or(DEFAULT_LENGTH_M),
                "the requested section",
            )
        }
    };
    let to = wanted_to.min(last_reached);
    let n = ((to - from) / dx + 1e-9).floor();
    // Fewer than two stations (or NaN from a degenerate road) is no section.
    if n.is_nan() || n < 1.0 {
        let flag = if recorded.is_some() {
            "the file's recorded section".to_string()
        } else {
            format!("--lead-in {}", fmt_f64(from - profile.start_m))
        };
        return Err(CliError::input(format!(
            "{flag}: {name} runs {}–{} m, so no section both axles reach is left after {} m (the last station is at {} m, the road's end minus the wheelbase)",
            fmt_f64(profile.start_m),
            fmt_f64(profile.end_m()),
            fmt_f64(from),
            fmt_f64(last_reached)
        )));
    }
    let to = from + n * dx;
    if wanted_to - to > 0.5 * dx {
        warn(
            warnings,
            format!(
                "{name} ends at {} m: {what} {}–{} m is shortened to {}–{} m, the last station both axles reach",
                fmt_f64(profile.end_m()),
                fmt_f64(from),
                fmt_f64(wanted_to),
                fmt_f64(from),
                fmt_f64(to)
            ),
        );
    }
    Ok(RunConfig {
        speed_kmh: args.speed,
        section_m: (from, to),
        station_dx_m: dx,
        step_m: dx,
    })
}

/// Inputs recorded in `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Inputs {
    /// Speed, km/h.
    pub speed_kmh: f64,
    /// Crossfall, %, positive when the road falls to the left.
    pub crossfall_pct: f64,
    /// Force exponent n.
    pub power: f64,
    /// Section start minus road start, m.
    pub lead_in_m: f64,
    /// Section length, m.
    pub length_m: f64,
    /// Station spacing (the road's sample spacing), m.
    pub dx_m: f64,
    /// Number of stations.
    pub stations: usize,
    /// First and last station, m.
    pub section_m: [f64; 2],
    /// The road file or the generator settings.
    pub road: RoadSource,
    /// The vehicle file, or `table 3-1`.
    pub vehicle: String,
}

/// Static and dynamic load equivalency of one axle (paper Eq. 1, `(P/P_ref)^n`,
/// `P_ref` the static load at zero crossfall).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AxleEquivalency {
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

/// Front and rear axle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LoadEquivalency {
    /// Front axle.
    pub front: AxleEquivalency,
    /// Rear axle.
    pub rear: AxleEquivalency,
}

/// `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// What was run.
    pub inputs: Inputs,
    /// IRI of the left track over the section, m/km (`null` if it cannot be computed).
    pub iri_left: Option<f64>,
    /// IRI of the right track over the section, m/km.
    pub iri_right: Option<f64>,
    /// Same as `iri_left`.
    pub iri_left_m_per_km: Option<f64>,
    /// Same as `iri_right`.
    pub iri_right_m_per_km: Option<f64>,
    /// 95th percentile of the left aggregate over the static zero-crossfall aggregate.
    pub p95_norm_left: f64,
    /// 95th percentile of the right aggregate over the static zero-crossfall aggregate.
    pub p95_norm_right: f64,
    /// `100·(A95_L − A95_R)/((A95_L + A95_R)/2)`, %.
    pub lr_difference_pct: f64,
    /// DAFC of the left wheel path.
    pub dafc_left: f64,
    /// DAFC of the right wheel path.
    pub dafc_right: f64,
    /// Dynamic load coefficient per tyre.
    pub dlc: PerTyre,
    /// 95th percentile of the left aggregate, N^n.
    pub p95_left: f64,
    /// 95th percentile of the right aggregate, N^n.
    pub p95_right: f64,
    /// Deprecated (kept one release, only when n = 4): the same value as
    /// `static_aggregate_zero_crossfall`, whose power is `inputs.power`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub static_aggregate_n4: Option<f64>,
    /// Static zero-crossfall aggregate of one wheel path, N^n.
    pub static_aggregate_zero_crossfall: f64,
    /// Static aggregate of the left wheel path at this crossfall, N^n.
    pub static_aggregate_left: f64,
    /// Static aggregate of the right wheel path at this crossfall, N^n.
    pub static_aggregate_right: f64,
    /// Static tyre loads at this crossfall, N.
    pub static_tyre_loads_n: PerTyre,
    /// Static tyre loads at zero crossfall, N.
    pub static_tyre_loads_zero_crossfall_n: PerTyre,
    /// Mean tyre forces over the stations, N.
    pub mean_force_n: PerTyre,
    /// Stations at which some tyre is off the ground.
    pub liftoff_stations: usize,
    /// `liftoff_stations / stations`.
    pub liftoff_fraction: f64,
    /// Time steps (lead-in included) with some tyre off the ground.
    pub liftoff_steps: usize,
    /// Per axle load equivalency.
    pub load_equivalency: LoadEquivalency,
    /// Everything flagged while running.
    pub warnings: Vec<String>,
}

/// IRI of `track` over the section's samples; `None` (with a warning) if it cannot be computed.
fn section_iri(
    profile: &Profile,
    track: &[f64],
    section_m: (f64, f64),
    warnings: &mut Vec<String>,
) -> Option<f64> {
    let result = profile
        .index_range(section_m.0, section_m.1)
        .and_then(|(i0, i1)| iri_m_per_km(&track[i0..=i1], profile.dx_m));
    match result {
        Ok(v) => Some(v),
        Err(e) => {
            if !warnings.iter().any(|w| w.starts_with("IRI not computed")) {
                warn(warnings, format!("IRI not computed over the section: {e}"));
            }
            None
        }
    }
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// Load equivalency of the axle whose tyres are `l`, `r` (indices FL, FR, RL, RR).
fn axle_equivalency(run: &Run, zero: [f64; 4], l: usize, r: usize, power: f64) -> AxleEquivalency {
    let s = run.static_loads_n;
    let static_load = s[l] + s[r];
    let zero_load = zero[l] + zero[r];
    let dynamic: Vec<f64> = run.force_n[l]
        .iter()
        .zip(&run.force_n[r])
        .map(|(a, b)| a + b)
        .collect();
    let dyn_mean = mean(&dynamic);
    AxleEquivalency {
        static_load_n: static_load,
        static_load_zero_crossfall_n: zero_load,
        dynamic_mean_load_n: dyn_mean,
        static_lef: damage::load_equivalency(static_load, zero_load, power),
        dynamic_mean_lef: damage::load_equivalency(dyn_mean, zero_load, power),
        static_lef_left_tyre: damage::load_equivalency(s[l], zero[l], power),
        static_lef_right_tyre: damage::load_equivalency(s[r], zero[r], power),
    }
}

/// Everything a run produces, before it is written.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The forces.
    pub run: Run,
    /// The criteria.
    pub criteria: Criteria,
    /// Left and right aggregates per station, N^n.
    pub aggregate: [Vec<f64>; 2],
    /// `summary.json`'s content.
    pub summary: Summary,
}

/// Run the simulation of `setup` and compute everything that is written.
pub fn compute(
    args: &SimulateArgs,
    params: &VehicleParams,
    vehicle_name: &str,
    setup: &mut Setup,
) -> anyhow::Result<Outcome> {
    let warnings = &mut setup.warnings;
    let cfg = &setup.config;
    let profile = &setup.profile;
    let run = simulate(params, args.crossfall, profile, cfg)?;
    let zero = Model::zero_crossfall_loads_n(params)?;
    let criteria = damage::criteria(&run, zero, args.power)?;
    let f = &run.force_n;
    let aggregate = [
        damage::aggregate(&[&f[0], &f[2]], args.power),
        damage::aggregate(&[&f[1], &f[3]], args.power),
    ];
    let stations = run.distance_m.len();
    let iri_left = section_iri(profile, profile.left(), cfg.section_m, warnings);
    let iri_right = section_iri(profile, profile.right(), cfg.section_m, warnings);
    let iri_max = match (args.iri, iri_left, iri_right) {
        (Some(target), _, _) => Some(target.max(iri_right.unwrap_or(0.0))),
        (None, Some(a), Some(b)) => Some(a.max(b)),
        (None, a, b) => a.or(b),
    };
    if let Some(iri) = iri_max.filter(|&v| v > IRI_WARN_M_PER_KM) {
        warn(
            warnings,
            format!(
                "IRI {iri:.2} m/km is above {IRI_WARN_M_PER_KM} m/km: a very rough road, beyond the range the model was built for"
            ),
        );
    }
    if args.speed < SPEED_WARN_KMH.0 || args.speed > SPEED_WARN_KMH.1 {
        warn(
            warnings,
            format!(
                "speed {} km/h is outside {}–{} km/h, the range of ordinary truck speeds the model assumes",
                fmt_f64(args.speed),
                SPEED_WARN_KMH.0,
                SPEED_WARN_KMH.1
            ),
        );
    }
    let speed_mps = args.speed / 3.6;
    let dx_max = speed_mps / (SAMPLES_PER_PERIOD * AXLE_HOP_HZ);
    if cfg.station_dx_m > dx_max * (1.0 + 1e-12) {
        warn(
            warnings,
            format!(
                "dx {} m gives {:.1} samples per {AXLE_HOP_HZ} Hz axle-hop period at {} km/h, fewer than {SAMPLES_PER_PERIOD}: the axle-hop response is coarsely resolved (a road file sampled at {:.4} m or finer, or a higher speed, avoids this)",
                fmt_f64(cfg.station_dx_m),
                speed_mps / (AXLE_HOP_HZ * cfg.station_dx_m),
                fmt_f64(args.speed),
                dx_max
            ),
        );
    }
    if run.liftoff_stations > 0 {
        warn(
            warnings,
            format!(
                "a tyre left the road at {} of {stations} stations ({:.2} %): the forces there are 0 N",
                run.liftoff_stations,
                100.0 * criteria.liftoff_fraction
            ),
        );
    }
    let summary = Summary {
        inputs: Inputs {
            speed_kmh: args.speed,
            crossfall_pct: args.crossfall,
            power: args.power,
            lead_in_m: cfg.section_m.0 - profile.start_m,
            length_m: cfg.section_m.1 - cfg.section_m.0,
            dx_m: cfg.station_dx_m,
            stations,
            section_m: [cfg.section_m.0, cfg.section_m.1],
            road: setup.source.clone(),
            vehicle: vehicle_name.to_string(),
        },
        iri_left,
        iri_right,
        iri_left_m_per_km: iri_left,
        iri_right_m_per_km: iri_right,
        p95_norm_left: criteria.p95_norm_left,
        p95_norm_right: criteria.p95_norm_right,
        lr_difference_pct: criteria.lr_difference_pct,
        dafc_left: criteria.dafc_left,
        dafc_right: criteria.dafc_right,
        dlc: criteria.dlc,
        p95_left: criteria.p95_left,
        p95_right: criteria.p95_right,
        static_aggregate_n4: (args.power == 4.0)
            .then_some(criteria.static_aggregate_zero_crossfall),
        static_aggregate_zero_crossfall: criteria.static_aggregate_zero_crossfall,
        static_aggregate_left: criteria.static_aggregate_left,
        static_aggregate_right: criteria.static_aggregate_right,
        static_tyre_loads_n: run.static_loads_n.into(),
        static_tyre_loads_zero_crossfall_n: zero.into(),
        mean_force_n: criteria.mean_force_n,
        liftoff_stations: run.liftoff_stations,
        liftoff_fraction: criteria.liftoff_fraction,
        liftoff_steps: run.liftoff_steps,
        load_equivalency: LoadEquivalency {
            front: axle_equivalency(&run, zero, 0, 1, args.power),
            rear: axle_equivalency(&run, zero, 2, 3, args.power),
        },
        warnings: warnings.clone(),
    };
    Ok(Outcome {
        run,
        criteria,
        aggregate,
        summary,
    })
}

/// The `forces.csv` text.
pub fn forces_csv(o: &Outcome, args_line: &[String]) -> String {
    let p = fmt_f64(o.criteria.power);
    let run = &o.run;
    let mut s = String::with_capacity(run.distance_m.len() * 140 + 1024);
    let _ = writeln!(
        s,
        "# roadwear {} simulate: tyre normal forces at the stations (MODEL.md 4)",
        env!("CARGO_PKG_VERSION")
    );
    for line in args_line {
        let _ = writeln!(s, "# {line}");
    }
    let _ = writeln!(
        s,
        "# columns: distance_m (m); tyre normal forces (N) front/rear left/right; aggregate_{{left,right}}_n{p} = sum over the axles of P^{p} per wheel path (N^{p})"
    );
    let _ = writeln!(
        s,
        "distance_m,front_left_n,front_right_n,rear_left_n,rear_right_n,aggregate_left_n{p},aggregate_right_n{p}"
    );
    let f = &run.force_n;
    for (k, &x) in run.distance_m.iter().enumerate() {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{}",
            fmt_f64(x),
            fmt_f64(f[0][k]),
            fmt_f64(f[1][k]),
            fmt_f64(f[2][k]),
            fmt_f64(f[3][k]),
            fmt_f64(o.aggregate[0][k]),
            fmt_f64(o.aggregate[1][k])
        );
    }
    s
}

/// The inputs as `key: value` lines for the CSV header.
fn input_lines(summary: &Summary) -> Vec<String> {
    let i = &summary.inputs;
    let road = match &i.road {
        RoadSource::File(f) => format!("road: {f}"),
        RoadSource::Generated(g) => format!(
            "road: generated ISO 8608 dual track, IRI {} m/km (left track over the section), seed {}, lead-in {} m, length {} m, tail {} m, dx {} m, w {}, tracks {} m apart, {} coherence",
            fmt_f64(g.iri_m_per_km),
            g.seed,
            fmt_f64(g.lead_in_m),
            fmt_f64(g.length_m),
            fmt_f64(g.tail_m),
            fmt_f64(g.dx_m),
            fmt_f64(g.waviness),
            fmt_f64(g.track_width_m),
            g.coherence
        ),
    };
    vec![
        road,
        format!("vehicle: {}", i.vehicle),
        format!("speed_kmh: {}", fmt_f64(i.speed_kmh)),
        format!(
            "crossfall_pct: {} (positive: the road falls to the left)",
            fmt_f64(i.crossfall_pct)
        ),
        format!("power: {}", fmt_f64(i.power)),
        format!(
            "section_m: {} {}",
            fmt_f64(i.section_m[0]),
            fmt_f64(i.section_m[1])
        ),
        format!("dx_m: {}", fmt_f64(i.dx_m)),
        format!("stations: {}", i.stations),
    ]
}

/// `summary.json`'s text.
pub fn summary_json(s: &Summary) -> String {
    // Plain structs of numbers and strings cannot fail to serialize.
    serde_json::to_string_pretty(s).unwrap_or_default() + "\n"
}

/// At most about `2·buckets` points of `(xs, ys)` with each bucket's minimum and
/// maximum kept in order, so a long series plots with its peaks.
pub fn envelope(xs: &[f64], ys: &[f64], buckets: usize) -> (Vec<f64>, Vec<f64>) {
    let n = xs.len().min(ys.len());
    if buckets == 0 || n <= 2 * buckets {
        return (xs[..n].to_vec(), ys[..n].to_vec());
    }
    let (mut ox, mut oy) = (
        Vec::with_capacity(2 * buckets + 2),
        Vec::with_capacity(2 * buckets + 2),
    );
    for b in 0..buckets {
        let (i0, i1) = (b * n / buckets, ((b + 1) * n / buckets).min(n));
        if i0 >= i1 {
            continue;
        }
        let (mut lo, mut hi) = (i0, i0);
        for i in i0..i1 {
            if ys[i] < ys[lo] {
                lo = i;
            }
            if ys[i] > ys[hi] {
                hi = i;
            }
        }
        for i in if lo <= hi { [lo, hi] } else { [hi, lo] } {
            if ox.last() != Some(&xs[i]) {
                ox.push(xs[i]);
                oy.push(ys[i]);
            }
        }
    }
    (ox, oy)
}

/// A horizontal line at `y` over `x_range`.
fn hline(label: impl Into<String>, x_range: (f64, f64), y: f64, color: plot::Rgb) -> Series {
    Series::dashed(label, vec![x_range.0, x_range.1], vec![y, y], color)
}

/// The three panels of `forces.svg`/`forces.png`.
pub fn plot_panels(o: &Outcome) -> Vec<Panel> {
    let run = &o.run;
    let xs = &run.distance_m;
    let x_range = (xs[0], xs[xs.len() - 1]);
    let x_range = if x_range.1 > x_range.0 {
        x_range
    } else {
        (x_range.0 - 1.0, x_range.0 + 1.0)
    };
    let s = run.static_loads_n;
    let (left, right) = (plot::PALETTE[0], plot::PALETTE[3]);
    // Reference lines in darker shades of the data colours, so they show on the data.
    let (left_ref, right_ref) = (RGBColor(8, 48, 107), RGBColor(103, 0, 13));
    let thin = |mut s: Series| {
        s.style.width = 1;
        s
    };
    let axle_panel = |title: &str, name: &str, l: usize, r: usize| {
        let (lx, ly) = envelope(xs, &run.force_n[l], PLOT_POINTS);
        let (rx, ry) = envelope(xs, &run.force_n[r], PLOT_POINTS);
        Panel {
            title: format!("{title} axle tyre forces"),
            x_label: "distance (m)".into(),
            y_label: "tyre normal force (N)".into(),
            x_range: Some(x_range),
            series: vec![
                thin(Series::line(format!("{name} left"), lx, ly, left)),
                thin(Series::line(format!("{name} right"), rx, ry, right)),
                hline(
                    format!("static left {:.0} N", s[l]),
                    x_range,
                    s[l],
                    left_ref,
                ),
                hline(
                    format!("static right {:.0} N", s[r]),
                    x_range,
                    s[r],
                    right_ref,
                ),
            ],
            ..Panel::default()
        }
    };
    let c = &o.criteria;
    let a0 = c.static_aggregate_zero_crossfall;
    let p = fmt_f64(c.power);
    let norm = |a: &[f64]| a.iter().map(|v| v / a0).collect::<Vec<f64>>();
    let (alx, aly) = envelope(xs, &norm(&o.aggregate[0]), PLOT_POINTS);
    let (arx, ary) = envelope(xs, &norm(&o.aggregate[1]), PLOT_POINTS);
    let agg = Panel {
        title: format!("Aggregate force Σ P^{p} per wheel path / static at 0 % crossfall"),
        x_label: "distance (m)".into(),
        y_label: "normalized aggregate (-)".into(),
        x_range: Some(x_range),
        series: vec![
            thin(Series::line("left", alx, aly, left)),
            thin(Series::line("right", arx, ary, right)),
            hline(
                format!("p95 left {:.4}", c.p95_norm_left),
                x_range,
                c.p95_norm_left,
                left_ref,
            ),
            hline(
                format!("p95 right {:.4}", c.p95_norm_right),
                x_range,
                c.p95_norm_right,
                right_ref,
            ),
            hline("static, 0 % crossfall", x_range, 1.0, RGBColor(0, 0, 0)),
        ],
        ..Panel::default()
    };
    vec![
        axle_panel("Front", "front", 0, 1),
        axle_panel("Rear", "rear", 2, 3),
        agg,
    ]
}

/// The short report on stdout.
fn human_summary(o: &Outcome, out: &Path, files: &[PathBuf]) -> String {
    let s = &o.summary;
    let i = &s.inputs;
    let c = &o.criteria;
    let mut t = String::new();
    let road = match &i.road {
        RoadSource::File(f) => f.clone(),
        RoadSource::Generated(g) => format!(
            "generated, IRI {} m/km, seed {}",
            fmt_f64(g.iri_m_per_km),
            g.seed
        ),
    };
    let iri = |v: Option<f64>| v.map_or_else(|| "n/a".to_string(), |v| format!("{v:.3}"));
    let _ = writeln!(
        t,
        "road       {road}; IRI left {}, right {} m/km",
        iri(s.iri_left),
        iri(s.iri_right)
    );
    let _ = writeln!(
        t,
        "section    {}–{} m, {} stations at {} m",
        fmt_f64(i.section_m[0]),
        fmt_f64(i.section_m[1]),
        i.stations,
        fmt_f64(i.dx_m)
    );
    let _ = writeln!(
        t,
        "run        {}, {} km/h, crossfall {} %, power {}",
        i.vehicle,
        fmt_f64(i.speed_kmh),
        fmt_f64(i.crossfall_pct),
        fmt_f64(i.power)
    );
    let _ = writeln!(
        t,
        "p95/static left {:.4}, right {:.4}; L–R difference {:.2} %",
        c.p95_norm_left, c.p95_norm_right, c.lr_difference_pct
    );
    let _ = writeln!(
        t,
        "DAFC       left {:.4}, right {:.4}",
        c.dafc_left, c.dafc_right
    );
    let _ = writeln!(
        t,
        "lift-off   {} of {} stations ({:.2} %)",
        s.liftoff_stations,
        i.stations,
        100.0 * s.liftoff_fraction
    );
    let names: Vec<String> = files
        .iter()
        .map(|f| {
            f.file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
        })
        .collect();
    let _ = writeln!(t, "wrote      {}: {}", out.display(), names.join(", "));
    t
}

/// Run `roadwear simulate`.
pub fn run(args: &SimulateArgs) -> anyhow::Result<()> {
    let (params, vehicle_name) = vehicle::load(args.vehicle.as_deref())?;
    let mut setup = setup(args, params.wheelbase_m())?;
    // Check the model (crossfall, static loads) before touching the output directory.
    let with_vehicle = |e: roadwear::Error| {
        let e = anyhow::Error::new(e);
        match &args.vehicle {
            Some(p) => e.context(p.display().to_string()),
            None => e,
        }
    };
    Model::new(&params, args.crossfall)
        .and_then(|m| m.static_state())
        .map_err(with_vehicle)?;
    let names = ["forces.csv", "summary.json", "forces.svg", "forces.png"];
    let mut set = output::OutputSet::begin(&args.out, args.force, &names)?;
    let outcome = compute(args, &params, &vehicle_name, &mut setup)?;

    let files = names.map(|f| args.out.join(f));
    let csv = forces_csv(&outcome, &input_lines(&outcome.summary));
    set.write(names[0], csv.as_bytes())?;
    set.write(names[1], summary_json(&outcome.summary).as_bytes())?;
    let panels = plot_panels(&outcome);
    for f in &names[2..] {
        plot::render(&set.file(f), &panels, (3, 1), (1200, 1260))?;
    }
    set.commit()?;
    print_stdout(&human_summary(&outcome, &args.out, &files))
}

#[cfg(test)]
mod unit_tests {
    use super::*;

    #[test]
    fn envelope_keeps_extremes_in_order() {
        let xs: Vec<f64> = (0..1000).map(f64::from).collect();
        let ys: Vec<f64> = xs.iter().map(|x| (x * 0.37).sin()).collect();
        let (ex, ey) = envelope(&xs, &ys, 50);
        assert!(ex.len() <= 100 && ex.len() >= 50);
        assert!(ex.windows(2).all(|w| w[0] < w[1]));
        let max = ys.iter().copied().fold(f64::MIN, f64::max);
        let min = ys.iter().copied().fold(f64::MAX, f64::min);
        assert_eq!(ey.iter().copied().fold(f64::MIN, f64::max), max);
        assert_eq!(ey.iter().copied().fold(f64::MAX, f64::min), min);
        let (sx, _) = envelope(&xs[..10], &ys[..10], 50);
        assert_eq!(sx.len(), 10);
    }

    #[test]
    fn power_flag() {
        assert_eq!(power_arg("4"), Ok(4.0));
        assert!(power_arg("0").is_err());
        assert!(power_arg("21").unwrap_err().contains("(0, 20]"));
    }

    #[test]
    fn lead_in_must_cover_the_wheelbase() {
        assert!(check_lead_in(3.5, 3.5).is_ok());
        let e = check_lead_in(1.0, 3.5).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("--lead-in 1: expected at least the wheelbase, 3.5 m"),
            "{e}"
        );
        assert_eq!(e.exit_code(), 2);
    }
}
