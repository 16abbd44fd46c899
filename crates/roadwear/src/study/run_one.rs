//! One run's outcome: a shape's runs at every synthetic road level (scaled linear
//! responses, or full runs where a tyre leaves the road), a given profile's run,
//! their warnings and criteria.

use super::plan::{GivenProfile, RoadShape};
use super::{RoadCase, RunOutcome, Study, VehicleCase, non_finite, non_finite_word};
use crate::damage::{self, Criteria};
use crate::sim::{RunConfig, Simulator};
use crate::vehicle::Model;
use crate::warnings::{self, WarningSet};
use crate::{Error, Result};
use std::sync::{Arc, OnceLock};

/// Where a row's station forces come from: a full run, or an in-contact linear
/// response with the scale of its road.
#[derive(Clone, Copy)]
enum ForceSource<'a> {
    Run(&'a crate::sim::Run),
    Scaled(&'a crate::sim::LinearResponse, f64),
}

/// The criteria of every exponent.
fn criteria_all(study: &Study, forces: ForceSource<'_>, zero: &[f64]) -> Result<Vec<Criteria>> {
    study
        .powers
        .iter()
        .map(|&power| match forces {
            ForceSource::Run(run) => damage::criteria(run, zero, power),
            ForceSource::Scaled(lin, a) => damage::criteria_scaled(lin, a, zero, power),
        })
        .collect()
}

/// The warnings that depend on the vehicle, speed and stations only (as `simulate`'s).
fn task_warnings(model: &Model, speed: f64, cfg: &RunConfig, start_m: f64) -> WarningSet {
    let modes = model.modes().unwrap_or_default();
    let found = [
        warnings::unusual_speed(speed),
        warnings::coarse_spacing(&modes, speed, cfg.station_dx_m),
        warnings::short_lead_in(&modes, speed, cfg.section_m.0 - start_m),
    ];
    WarningSet::of(found.iter().flatten())
}

/// What every run of one vehicle, speed and crossfall on one road needs.
struct Prepared {
    zero: Vec<f64>,
    built: Arc<Built>,
    cfg: RunConfig,
}

/// A group's model and simulator (a matrix exponential and the caches of its
/// exact steps: about 8 % of a study of many realizations when built per road).
pub(super) struct Built {
    model: Model,
    sim: Simulator,
}

/// A group's [`Built`] (or why it cannot be built) for a road spacing, m, made by
/// whichever of its runs comes first; the same numbers whichever thread builds
/// it, so results do not depend on the order.
pub(super) type GroupCache = OnceLock<(f64, std::result::Result<Arc<Built>, Error>)>;

/// The static loads at zero crossfall, the model, the simulator and the stations
/// of `vehicle` at `speed` and crossfall `c` on road `p` (the study's section);
/// the model and simulator from `cache` when they were built for `p`'s spacing.
fn prepare(
    study: &Study,
    vehicle: &VehicleCase,
    speed: f64,
    c: f64,
    p: &crate::road::Profile,
    cache: &GroupCache,
) -> Result<Prepared> {
    let spec = &study.road_spec;
    let build = || -> Result<Arc<Built>> {
        let model = Model::new(&vehicle.vehicle, c)?;
        Ok(Arc::new(Built {
            sim: Simulator::new(&model, speed, p.dx_m)?,
            model,
        }))
    };
    let built = match cache.get_or_init(|| (p.dx_m, build())) {
        (dx, Ok(b)) if *dx == p.dx_m => b.clone(),
        (dx, Err(e)) if *dx == p.dx_m => return Err(e.clone()),
        _ => build()?,
    };
    let zero = built.model.zero_crossfall_wheel_loads_n.clone();
    Ok(Prepared {
        zero,
        built,
        cfg: RunConfig::new(
            p,
            vehicle.vehicle.length_m(),
            speed,
            spec.lead_in_m,
            Some(spec.length_m),
        )?,
    })
}

/// One shape's runs for one vehicle, speed and crossfall: an outcome per synthetic road.
pub(super) fn run_shape(
    study: &Study,
    vehicle: &VehicleCase,
    speed: f64,
    c: f64,
    shape: &RoadShape<'_>,
    synthetic: &[&RoadCase],
    cache: &GroupCache,
) -> Vec<RunOutcome> {
    let p = &shape.profile;
    let setup = (|| {
        let Prepared { zero, built, cfg } = prepare(study, vehicle, speed, c, p, cache)?;
        // A vehicle with friction or asymmetric dampers is not linear in the road:
        // every level gets a full run.
        let linear = if built.model.is_nonlinear() {
            None
        } else {
            Some(
                built
                    .sim
                    .linear_response(p, cfg.section_m, cfg.station_dx_m)?,
            )
        };
        let base = task_warnings(&built.model, speed, &cfg, p.start_m);
        Ok::<_, Error>((zero, built, cfg, linear, base))
    })();
    let (zero, built, cfg, linear, base) = match setup {
        Ok(x) => x,
        Err(e) => return vec![failed(&e); synthetic.len()],
    };
    let sim = &built.sim;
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
                if let Some(linear) = linear.as_ref().filter(|l| l.stays_in_contact(scale)) {
                    let crit = criteria_all(study, ForceSource::Scaled(linear, scale), &zero)?;
                    Ok(done(iris, false, crit, found))
                } else {
                    let mut q = p.clone();
                    for t in &mut q.tracks {
                        for e in &mut t.elevation_m {
                            *e *= scale;
                        }
                    }
                    // Resumed from the scaled response just before the first
                    // lift-off (`sim::restart`): the same numbers to rounding.
                    let (section, dx) = (cfg.section_m, cfg.station_dx_m);
                    let run = match linear.as_ref() {
                        Some(l) => sim.run_resumed(&q, section, dx, l, scale)?,
                        None => sim.run(&q, section, dx)?,
                    };
                    let crit = criteria_all(study, ForceSource::Run(&run), &zero)?;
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
pub(super) fn run_given(
    study: &Study,
    vehicle: &VehicleCase,
    speed: f64,
    c: f64,
    given: &GivenProfile,
    cache: &GroupCache,
) -> RunOutcome {
    let p = &*given.profile;
    let one = || -> Result<RunOutcome> {
        let Prepared { zero, built, cfg } = prepare(study, vehicle, speed, c, p, cache)?;
        let (model, sim) = (&built.model, &built.sim);
        let run = sim.run(p, cfg.section_m, cfg.station_dx_m)?;
        let crit = criteria_all(study, ForceSource::Run(&run), &zero)?;
        let v = &vehicle.vehicle;
        let found = [
            warnings::rough_road(&[given.iri_left, given.iri_right]),
            warnings::liftoff(run.liftoff_stations, run.distance_m.len()),
            warnings::one_track(p),
            warnings::cross_slope(p, 2.0 * v.mean_half_track_m()),
        ];
        let found = WarningSet(
            task_warnings(model, speed, &cfg, p.start_m).0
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

/// A failed run's outcome, with the error's reason.
pub(super) fn failed(e: &Error) -> RunOutcome {
    RunOutcome::Failed {
        // A run failure's own reason; other errors say what kind they are.
        reason: match e {
            Error::RunFailed { reason } => reason.clone(),
            other => other.to_string(),
        },
    }
}
