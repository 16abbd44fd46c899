//! Running the simulation, and `summary.json`.

use roadwear::Scenario;
use roadwear::damage::Criteria;
use roadwear::evaluate::AxleEquivalency;
use roadwear::named::Named;
use roadwear::segments::{Along, Segment, SegmentSpec};
use roadwear::sim::Run;
use roadwear::vehicle::Vehicle;
use serde::Serialize;

use super::*;

/// Inputs recorded in `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Inputs {
    /// Speed, km/h.
    pub speed_kmh: f64,
    /// Crossfall, %, positive when the road falls to the left (where it varies
    /// along the road: its mean over the stations).
    pub crossfall_pct: f64,
    /// Where the crossfall and curvature along the road came from, when they vary
    /// or curve (a geometry file, or the road file's own); `null`: `--crossfall`.
    pub geometry: Option<String>,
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
    /// Dynamic load coefficient per wheel (`front_left`, …: `<axle>_<side>`).
    pub dlc: Named<f64>,
    /// 95th percentile of the left aggregate, N^n.
    pub p95_left: f64,
    /// 95th percentile of the right aggregate, N^n.
    pub p95_right: f64,
    /// Deprecated (kept for one release, written only when n = 4): the same value as
    /// `static_aggregate_zero_crossfall`, whose name does not assume the power.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub static_aggregate_n4: Option<f64>,
    /// Static zero-crossfall aggregate of one wheel path, N^n.
    pub static_aggregate_zero_crossfall: f64,
    /// Static aggregate of the left wheel path at this crossfall, N^n.
    pub static_aggregate_left: f64,
    /// Static aggregate of the right wheel path at this crossfall, N^n.
    pub static_aggregate_right: f64,
    /// Static wheel loads at this crossfall, N (a dual pair is one wheel).
    pub static_tyre_loads_n: Named<f64>,
    /// Static wheel loads at zero crossfall, N.
    pub static_tyre_loads_zero_crossfall_n: Named<f64>,
    /// Mean wheel forces over the stations, N.
    pub mean_force_n: Named<f64>,
    /// Stations at which some tyre is off the ground.
    pub liftoff_stations: usize,
    /// `liftoff_stations / stations`.
    pub liftoff_fraction: f64,
    /// Time steps (lead-in included) with some tyre off the ground.
    pub liftoff_steps: usize,
    /// Per axle load equivalency, by axle name.
    pub load_equivalency: Named<AxleEquivalency>,
    /// Everything flagged while running.
    pub warnings: Vec<String>,
    /// The kinds of the library's warnings (`liftoff`, `cross_slope`, …), in order.
    pub warning_kinds: Vec<&'static str>,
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
    /// The segments of `--segment` (MODEL.md 7.3), if asked for.
    pub segments: Option<Vec<Segment>>,
}

/// Run the simulation of `setup` and compute everything that is written.
pub fn compute(
    args: &SimulateArgs,
    vehicle: &Vehicle,
    vehicle_name: &str,
    setup: &mut Setup,
) -> anyhow::Result<Outcome> {
    let geometry = &setup.geometry;
    let scenario = Scenario {
        speed_kmh: args.speed,
        crossfall_pct: geometry.crossfall_pct[0],
        power: args.power,
        stations: setup.stations,
    };
    let report = roadwear::evaluate_on(vehicle, &setup.profile, Some(geometry), &scenario)?;
    let crossfall_pct = if geometry.is_constant() {
        geometry.crossfall_pct[0]
    } else {
        geometry.mean_at(&report.run.distance_m).0
    };
    let warnings = &mut setup.warnings;
    for w in &report.warnings {
        warn(warnings, w.to_string());
    }
    let cfg = &report.config;
    let criteria = report.criteria.clone();
    let [iri_left, iri_right] = report.iri_m_per_km;
    let run = &report.run;
    let wheels = &run.wheel_names;
    let summary = Summary {
        inputs: Inputs {
            speed_kmh: args.speed,
            crossfall_pct,
            geometry: setup.geometry_source.clone(),
            power: args.power,
            lead_in_m: report.lead_in_m(),
            length_m: cfg.section_m.1 - cfg.section_m.0,
            dx_m: cfg.station_dx_m,
            stations: run.distance_m.len(),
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
        dlc: Named::zip(wheels, &criteria.dlc),
        p95_left: criteria.p95_left,
        p95_right: criteria.p95_right,
        static_aggregate_n4: (criteria.power == 4.0)
            .then_some(criteria.static_aggregate_zero_crossfall),
        static_aggregate_zero_crossfall: criteria.static_aggregate_zero_crossfall,
        static_aggregate_left: criteria.static_aggregate_left,
        static_aggregate_right: criteria.static_aggregate_right,
        static_tyre_loads_n: Named::zip(wheels, &run.static_loads_n),
        static_tyre_loads_zero_crossfall_n: Named::zip(wheels, &report.static_zero_crossfall_n),
        mean_force_n: Named::zip(wheels, &criteria.mean_force_n),
        liftoff_stations: run.liftoff_stations,
        liftoff_fraction: criteria.liftoff_fraction,
        liftoff_steps: run.liftoff_steps,
        load_equivalency: report.load_equivalency_by_axle(),
        warnings: warnings.clone(),
        warning_kinds: report.warnings.iter().map(|w| w.kind()).collect(),
    };
    let aggregate = report.aggregates();
    let model;
    let along = if geometry.is_constant() {
        Along::Constant {
            crossfall_pct: geometry.crossfall_pct[0],
            curvature_1_per_m: geometry.curvature_1_per_m[0],
        }
    } else {
        model = roadwear::vehicle::Model::new(vehicle, 0.0)?;
        Along::Varying {
            geometry,
            model: &model,
            speed_mps: args.speed / 3.6,
        }
    };
    let segments = args
        .segment
        .map(|segment_m| {
            roadwear::segments::segments_on(
                &report.run,
                &setup.profile,
                &report.config,
                &along,
                &report.static_zero_crossfall_n,
                args.power,
                &SegmentSpec {
                    segment_m,
                    ..SegmentSpec::default()
                },
            )
        })
        .transpose()?;
    Ok(Outcome {
        run: report.run,
        criteria,
        aggregate,
        summary,
        segments,
    })
}

/// `summary.json`'s text.
pub fn summary_json(s: &Summary) -> String {
    // Plain structs of numbers and strings cannot fail to serialize.
    serde_json::to_string_pretty(s).unwrap_or_default() + "\n"
}
