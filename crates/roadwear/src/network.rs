//! A road network under a fleet: per section, segment and vehicle the segment
//! results of MODEL.md 7.3 on the section's own geometry (7.2), and per segment the
//! fleet's dynamic ESALs per day in each wheel path.
//!
//! A section is run once per fleet vehicle, each over the same stations: from the
//! lead-in after the section's first sample to the last station every vehicle of
//! the fleet reaches, so the vehicles' segments line up and add into the fleet's.
//! Sections are independent: a front end runs them in parallel and keeps them in
//! their order, so the results do not depend on the thread count.

use crate::evaluate::{Scenario, Stations, drive_checked, resolve_stations};
use crate::road::{Geometry, Profile};
use crate::segments::{Along, Segment, SegmentSpec, road_iris, segments_sharing};
use crate::sim::{RoadShape, TrackSource, last_station_m};
use crate::vehicle::{Model, Vehicle};
use crate::warnings::Warning;
use crate::{Error, Result};

/// One section of the network: a measured profile with its geometry.
#[derive(Debug, Clone)]
pub struct Section {
    /// Identifier, unique in the network.
    pub id: String,
    /// Direction label (free text, e.g. `northbound`).
    pub direction: String,
    /// Lane label (free text, e.g. `1`).
    pub lane: String,
    /// The wheel-path profile (left, right), in the section's chainage.
    pub profile: Profile,
    /// Crossfall and curvature along it (a constant crossfall is a one-point geometry).
    pub geometry: Geometry,
    /// A speed for every vehicle on this section, km/h (overrides the fleet's).
    pub speed_kmh: Option<f64>,
}

/// One vehicle type of the fleet.
#[derive(Debug, Clone)]
pub struct FleetVehicle {
    /// Its name in outputs (the preset or file name).
    pub name: String,
    /// The vehicle.
    pub vehicle: Vehicle,
    /// Passes per day (in the section's direction and lane).
    pub trucks_per_day: f64,
    /// Speed, km/h.
    pub speed_kmh: f64,
}

/// What every section is run with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NetworkSpec {
    /// Segment length and standard wheel load.
    pub segments: SegmentSpec,
    /// Force exponent `n`.
    pub power: f64,
    /// Road driven before a section's first station, m (not evaluated).
    pub lead_in_m: f64,
}

impl Default for NetworkSpec {
    fn default() -> Self {
        NetworkSpec {
            segments: SegmentSpec::default(),
            power: 4.0,
            lead_in_m: crate::limits::LEAD_IN_M,
        }
    }
}

/// One vehicle's results on a section.
#[derive(Debug, Clone)]
pub struct VehicleRun {
    /// The fleet vehicle's name.
    pub vehicle: String,
    /// Its speed on this section, km/h.
    pub speed_kmh: f64,
    /// Its segments.
    pub segments: Vec<Segment>,
    /// Criteria over the whole section: normalized 95th percentiles `[left, right]`
    /// (streamed or held whole, the same bits).
    pub p95_norm: [f64; 2],
    /// Its warnings.
    pub warnings: Vec<Warning>,
}

/// The fleet's dynamic ESALs on one segment.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FleetSegment {
    /// Start of the segment, m.
    pub from_m: f64,
    /// End of the segment, m.
    pub to_m: f64,
    /// `Σ_v trucks_per_day_v · ESAL_v` per wheel path `[left, right]`, per day.
    pub esal_per_day: [f64; 2],
    /// `esal_per_day[0] / esal_per_day[1]`.
    pub lr_ratio: f64,
}

/// A section's results.
#[derive(Debug, Clone)]
pub struct SectionRun {
    /// The section's id.
    pub id: String,
    /// Per fleet vehicle, in fleet order.
    pub vehicles: Vec<VehicleRun>,
    /// Per segment, the fleet's ESALs per day.
    pub fleet: Vec<FleetSegment>,
    /// The evaluated stations, m: first and last.
    pub section_m: (f64, f64),
}

/// Run `fleet` over `section` with `spec`.
pub fn run_section(
    section: &Section,
    fleet: &[FleetVehicle],
    spec: &NetworkSpec,
) -> Result<SectionRun> {
    if fleet.is_empty() {
        return Err(Error::param("fleet", "none", "at least one vehicle"));
    }
    let profile = &section.profile;
    if profile.tracks.len() < 2 {
        return Err(Error::profile(
            "a network section needs both wheel paths (left and right tracks)",
        ));
    }
    let longest = fleet
        .iter()
        .map(|v| v.vehicle.length_m())
        .fold(0.0, f64::max);
    let from_m = profile.start_m + spec.lead_in_m;
    let to_m = last_station_m(profile, longest);
    if to_m <= from_m {
        return Err(Error::profile(format!(
            "section `{}` is too short: {:.1} m of road for a {} m lead-in and a {longest:.1} m vehicle",
            section.id,
            profile.end_m() - profile.start_m,
            spec.lead_in_m
        )));
    }
    let mut vehicles = Vec::with_capacity(fleet.len());
    // The road's IRIs (the section's and its segments'), the same for every
    // vehicle over the same stations: one pass for the first, shared after.
    let mut shared: Option<(SectionM, [Option<f64>; 2])> = None;
    let mut segment_iri = None;
    for fv in fleet {
        let speed_kmh = section.speed_kmh.unwrap_or(fv.speed_kmh);
        let scenario = Scenario {
            speed_kmh,
            crossfall_pct: 0.0,
            power: spec.power,
            stations: Stations::Section {
                from_m,
                to_m,
                lead_in_m: spec.lead_in_m,
            },
        };
        let in_vehicle = |e: Error| {
            Error::run_failed(format!(
                "vehicle `{}` on section `{}`: {e}",
                fv.name, section.id
            ))
        };
        if let Ok((_, config)) = resolve_stations(
            profile,
            fv.vehicle.length_m(),
            speed_kmh,
            &scenario.stations,
            &mut Vec::new(),
        ) && shared.map(|s| s.0) != Some(config.section_m)
        {
            // (When this fails, the run below reports why, or computes them itself.)
            let iris = road_iris(profile, &config, spec.segments.segment_m).ok();
            shared = iris.as_ref().map(|i| (config.section_m, i.0));
            segment_iri = iris.map(|i| i.1);
        }
        // Of the whole section's criteria the network writes only the 95th
        // percentiles: the run and its warnings without the rest.
        let report = drive_checked(
            &fv.vehicle,
            profile,
            Some(&section.geometry),
            &scenario,
            shared.map(|s| s.1),
        )
        .map_err(in_vehicle)?;
        let p95_norm =
            crate::damage::p95_norm(&report.run, &report.static_zero_crossfall_n, spec.power)
                .map_err(in_vehicle)?;
        // The model of the segments' static loads, for a varying geometry only.
        let model;
        let along = if section.geometry.is_constant() {
            Along::Constant {
                crossfall_pct: section.geometry.crossfall_pct[0],
                curvature_1_per_m: section.geometry.curvature_1_per_m[0],
            }
        } else {
            model = Model::new(&fv.vehicle, 0.0).map_err(in_vehicle)?;
            Along::Varying {
                geometry: &section.geometry,
                model: &model,
                speed_mps: speed_kmh / 3.6,
            }
        };
        let segments = segments_sharing(
            &report.run,
            profile,
            &report.config,
            &along,
            &report.static_zero_crossfall_n,
            spec.power,
            &spec.segments,
            &mut segment_iri,
        )
        .map_err(in_vehicle)?;
        vehicles.push(VehicleRun {
            vehicle: fv.name.clone(),
            speed_kmh,
            p95_norm,
            segments,
            warnings: report.warnings,
        });
    }
    Ok(SectionRun {
        id: section.id.clone(),
        fleet: fleet_segments(fleet, &vehicles),
        vehicles,
        section_m: (from_m, to_m),
    })
}

/// A section's first and last station, m.
type SectionM = (f64, f64);

/// The fleet's ESALs per day per segment from each vehicle's segments.
fn fleet_segments(fleet: &[FleetVehicle], vehicles: &[VehicleRun]) -> Vec<FleetSegment> {
    (0..vehicles[0].segments.len())
        .map(|s| {
            let mut esal = [0.0; 2];
            for (fv, vr) in fleet.iter().zip(vehicles) {
                for (side, e) in esal.iter_mut().enumerate() {
                    *e += fv.trucks_per_day * vr.segments[s].esal[side];
                }
            }
            let seg = &vehicles[0].segments[s];
            FleetSegment {
                from_m: seg.from_m,
                to_m: seg.to_m,
                esal_per_day: esal,
                lr_ratio: esal[0] / esal[1],
            }
        })
        .collect()
}

/// [`run_section`] on a section too long to hold (`crate::stream`): its road is
/// known by its `shape` and read anew for each vehicle from `open()`.
pub fn run_section_streamed(
    id: &str,
    shape: &RoadShape,
    geometry: &Geometry,
    speed_kmh: Option<f64>,
    fleet: &[FleetVehicle],
    spec: &NetworkSpec,
    open: &dyn Fn() -> Result<Box<dyn TrackSource>>,
) -> Result<SectionRun> {
    if fleet.is_empty() {
        return Err(Error::param("fleet", "none", "at least one vehicle"));
    }
    let longest = fleet
        .iter()
        .map(|v| v.vehicle.length_m())
        .fold(0.0, f64::max);
    let from_m = shape.start_m + spec.lead_in_m;
    let to_m = crate::sim::last_station_of(shape, longest);
    if to_m <= from_m {
        return Err(Error::profile(format!(
            "section `{id}` is too short: {:.1} m of road for a {} m lead-in and a {longest:.1} m vehicle",
            shape.end_m() - shape.start_m,
            spec.lead_in_m
        )));
    }
    let mut vehicles = Vec::with_capacity(fleet.len());
    for fv in fleet {
        let speed = speed_kmh.unwrap_or(fv.speed_kmh);
        let in_vehicle =
            |e: Error| Error::run_failed(format!("vehicle `{}` on section `{id}`: {e}", fv.name));
        let mut source = open().map_err(in_vehicle)?;
        let streamed = crate::stream::segments_streamed(
            &fv.vehicle,
            &mut *source,
            shape,
            geometry,
            speed,
            spec.power,
            &spec.segments,
            &Stations::Section {
                from_m,
                to_m,
                lead_in_m: spec.lead_in_m,
            },
        )
        .map_err(in_vehicle)?;
        vehicles.push(VehicleRun {
            vehicle: fv.name.clone(),
            speed_kmh: speed,
            segments: streamed.segments,
            p95_norm: streamed.p95_norm,
            warnings: streamed.warnings,
        });
    }
    Ok(SectionRun {
        id: id.to_string(),
        fleet: fleet_segments(fleet, &vehicles),
        vehicles,
        section_m: (from_m, to_m),
    })
}
