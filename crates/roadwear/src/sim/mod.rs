//! The truck driven over a road at constant speed: tyre forces per station (MODEL.md 3.4, 4, 5).
//!
//! State `x = [q (8), q̇ (8), f_f, f_r]` (18). While every tyre touches the road the
//! model is linear, and a step is taken with its exact discretization for a road
//! that is linear between samples (first-order hold): `x₁ = Φx₀ + E₀r₀ + E₁r₁ + γ`,
//! with `Φ`, `E₀`, `E₁`, `γ` from one matrix exponential per speed and crossfall.
//! A step in which a tyre is, or would go, off the ground is redone with the
//! nonlinear tyre law (`P = max(0, k_t·δ + c_t·δ̇)`) by RK4 on [`LIFTOFF_SUBSTEPS`]
//! substeps, so lift-off is never assumed away.
//!
//! Time grid: the rear axle is at the road's start at `t = 0` and moves one
//! integration step `step_m` (the profile's spacing by default) per time step;
//! the front axle reads the road `W` ahead. A station's force is the force when
//! that axle passes it, interpolated linearly between time steps when the
//! station is not on the time grid (for the front axle only when `W` is not a
//! multiple of the step).
//!
//! Pieces: [`Dynamics`] (the continuous model, `dynamics.rs`), [`Discrete`] (the
//! exact in-contact step and its SIMD kernels, `discrete.rs`), the step loop with
//! its lift-off substeps and blow-up guard (`integrate.rs`), the road under the
//! tyres and its start slope (`road_input.rs`), the station sampler (`sampler.rs`)
//! and the in-contact [`LinearResponse`] (`linear.rs`). This file holds the
//! [`Simulator`], [`RunConfig`], [`Run`], [`simulate`] and the start on the road.

mod discrete;
mod dynamics;
mod integrate;
mod linear;
mod road_input;
mod sampler;

pub use discrete::Discrete;
pub use dynamics::Dynamics;
pub use linear::LinearResponse;
pub use road_input::{START_SLOPE_BASE_M, track_level_m};

use crate::road::Profile;
use crate::vehicle::rigid4x2::{Model, NQ, StaticState};
use crate::{Error, Result};
use discrete::COLS;
use integrate::Guard;
use road_input::RoadInput;
use sampler::Sampler;

/// State size: coordinates, velocities, two lateral tyre-force lags.
pub const NX: usize = 2 * NQ + 2;
/// RK4 substeps per time step in steps where a tyre is or goes off the ground.
pub const LIFTOFF_SUBSTEPS: usize = 32;

/// The run limits, under their old names here ([`crate::limits`] says why).
pub use crate::limits::{MAX_DEFLECTION_M, MAX_FORCE_RATIO, SPEED_RANGE_KMH};

/// What to run: speed, the evaluated section and the grids.
#[derive(Debug, Clone, PartialEq)]
pub struct RunConfig {
    /// Constant forward speed, km/h.
    pub speed_kmh: f64,
    /// Evaluated section `[from, to]`, m in the profile's distance frame (both ends are stations).
    pub section_m: (f64, f64),
    /// Station spacing, m (the profile's spacing by default).
    pub station_dx_m: f64,
    /// Integration step in distance travelled, m (the profile's spacing by default).
    pub step_m: f64,
}

impl RunConfig {
    /// Stations every sample from `lead_in_m` after the road's start, for `length_m`
    /// (`None`: to the last station both axles reach), at `speed_kmh`.
    pub fn new(
        profile: &Profile,
        params_wheelbase_m: f64,
        speed_kmh: f64,
        lead_in_m: f64,
        length_m: Option<f64>,
    ) -> Result<RunConfig> {
        if !(lead_in_m.is_finite() && lead_in_m >= 0.0) {
            return Err(Error::param("lead_in_m", lead_in_m, "a lead-in ≥ 0 m"));
        }
        let from = profile.start_m + lead_in_m;
        let last_reached = last_station_m(profile, params_wheelbase_m);
        let to = match length_m {
            Some(l) if !(l.is_finite() && l > 0.0) => {
                return Err(Error::param("length_m", l, "a length > 0 m"));
            }
            Some(l) => (from + l).min(last_reached),
            None => last_reached,
        };
        // Snap the end to the station grid from `from`.
        let n = ((to - from) / profile.dx_m + 1e-9).floor();
        Ok(RunConfig {
            speed_kmh,
            section_m: (from, from + n * profile.dx_m),
            station_dx_m: profile.dx_m,
            step_m: profile.dx_m,
        })
    }

    /// Number of stations.
    pub fn station_count(&self) -> usize {
        ((self.section_m.1 - self.section_m.0) / self.station_dx_m + 1e-6).floor() as usize + 1
    }
}

/// The last station both axles of a vehicle of wheelbase `wheelbase_m` reach on
/// `profile`: the last sample at least a wheelbase before the road's end (a station
/// between samples would need the step after it, a wheelbase further on).
pub fn last_station_m(profile: &Profile, wheelbase_m: f64) -> f64 {
    let k = ((profile.end_m() - wheelbase_m - profile.start_m) / profile.dx_m + 1e-9).floor();
    profile.start_m + k * profile.dx_m
}

/// The result of one run: tyre forces at each station.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// Station distances, m.
    pub distance_m: Vec<f64>,
    /// Tyre normal forces at each station, N: FL, FR, RL, RR.
    pub force_n: [Vec<f64>; 4],
    /// Static tyre loads at this crossfall, N.
    pub static_loads_n: [f64; 4],
    /// Time steps (whole run, lead-in included) in which some tyre was off the ground.
    pub liftoff_steps: usize,
    /// Stations at which some tyre's force is zero.
    pub liftoff_stations: usize,
    /// Total time steps.
    pub steps: usize,
}

/// A prepared simulator for one vehicle, crossfall, speed and step: reuse it across roads.
#[derive(Debug, Clone)]
pub struct Simulator {
    /// The assembled model.
    pub model: Model,
    /// Its static equilibrium on a flat road.
    pub statics: StaticState,
    /// `∂q/∂r`: how the equilibrium moves with the road under each tyre ([`Model::road_gain`]).
    pub road_gain: [[f64; 4]; NQ],
    /// Continuous dynamics.
    pub dynamics: Dynamics,
    /// Exact discretization for the step.
    pub discrete: Discrete,
    /// Integration step in distance, m.
    pub step_m: f64,
}

impl Simulator {
    /// Prepare `model` at `speed_kmh` with an integration step of `step_m` metres.
    pub fn new(model: &Model, speed_kmh: f64, step_m: f64) -> Result<Simulator> {
        let (lo, hi) = SPEED_RANGE_KMH;
        if !(speed_kmh.is_finite() && (lo..=hi).contains(&speed_kmh)) {
            return Err(Error::param(
                "speed_kmh",
                speed_kmh,
                &format!("a speed from {lo} to {hi} km/h"),
            ));
        }
        if !(step_m.is_finite() && step_m > 0.0) {
            return Err(Error::param("step_m", step_m, "a step > 0 m"));
        }
        let v = speed_kmh / 3.6;
        let dynamics = Dynamics::new(model, v)?;
        let discrete = Discrete::new(&dynamics, step_m / v);
        Ok(Simulator {
            model: model.clone(),
            statics: model.static_state()?,
            road_gain: model.road_gain()?,
            dynamics,
            discrete,
            step_m,
        })
    }

    /// Initial state on a flat road: static equilibrium at rest.
    pub fn initial_state(&self) -> [f64; NX] {
        let mut x = [0.0; NX];
        x[..NQ].copy_from_slice(&self.statics.q);
        x
    }

    /// The start of a run (MODEL.md 7.1): the static equilibrium on the road `r0`
    /// under the tyres, moving with the road's rate `rd0` under them (m/s), the lateral
    /// lags at rest. Refused, with the reason, when a tyre would be off the ground.
    ///
    /// Why the rate: "at rest" is read in the road-aligned frame of MODEL.md 1. On a
    /// grade the road under the tyres rises at `V·grade`; a truck held vertically still
    /// there would be dropped onto a moving road (a jolt of about 1 m/s on a 5 % grade,
    /// which moved a p95 by 2 % and lifted tyres off at 120 km/h in a test). Moving the
    /// equilibrium with the road makes a constant grade a rigid-body motion that
    /// changes no force, as on a real road; on a level road the fitted slope is nearly
    /// zero and this is the literal rest of MODEL.md 7.1.
    pub fn start_state(&self, r0: &[f64; 4], rd0: &[f64; 4]) -> Result<[f64; NX]> {
        let x = self.start_state_linear(r0, rd0);
        let f = self.dynamics.tyre_forces_linear(&x, r0, rd0);
        if let Some(t) = (0..4).find(|&t| f[t].is_nan() || f[t] <= 0.0) {
            let tyre = crate::vehicle::rigid4x2::TYRES[t];
            let carried = if f[t].abs() < 1e7 {
                format!("{:.0}", f[t])
            } else {
                format!("{:.3e}", f[t])
            };
            return Err(Error::run_failed(format!(
                "the vehicle cannot start on this road: the {tyre} tyre would carry {carried} N at rest (static load on a level road {:.0} N); the road under the tyres at the start is too uneven, start elsewhere",
                self.statics.tyre_loads_n[t]
            )));
        }
        Ok(x)
    }

    /// [`Simulator::start_state`] without the contact check (linear in the road, for
    /// [`Simulator::linear_response`], whose scaled runs check contact themselves).
    fn start_state_linear(&self, r0: &[f64; 4], rd0: &[f64; 4]) -> [f64; NX] {
        let mut x = self.initial_state();
        for i in 0..NQ {
            let g = &self.road_gain[i];
            x[i] += (0..4).map(|t| g[t] * r0[t]).sum::<f64>();
            x[NQ + i] = (0..4).map(|t| g[t] * rd0[t]).sum::<f64>();
        }
        x
    }

    /// The start state and the step input `z = [x; r₀; r₁; 1]` for `road` (the road
    /// parts are filled in by each step).
    fn start_vector(
        &self,
        road: &RoadInput<'_>,
        check_contact: bool,
    ) -> Result<([f64; COLS], [f64; 4])> {
        let r0 = road.at(0);
        let rd0 = road.start_rate(self.dynamics.speed_mps);
        let x0 = if check_contact {
            self.start_state(&r0, &rd0)?
        } else {
            self.start_state_linear(&r0, &rd0)
        };
        let mut z = [0.0; COLS];
        z[..NX].copy_from_slice(&x0);
        z[NX + 8] = 1.0;
        Ok((z, rd0))
    }

    /// Drive over `profile` and return the forces at the stations of `section_m`
    /// (every `station_dx_m`). The rear axle starts at the road's start, on the road
    /// (MODEL.md 7.1); each track is referenced to its own mean.
    pub fn run(&self, profile: &Profile, section_m: (f64, f64), station_dx_m: f64) -> Result<Run> {
        let steps = self.steps_for(profile, section_m, station_dx_m)?;
        let road = RoadInput::new(profile, self.step_m, self.model.params.wheelbase_m());
        let (z0, rd0) = self.start_vector(&road, true)?;
        let x0: [f64; NX] = std::array::from_fn(|i| z0[i]);
        let mut sampler = Sampler::new(self, profile.start_m, section_m, station_dx_m, steps);
        let guard = Guard::new(self, profile.start_m);
        let liftoff_steps = self.integrate_guarded(
            &x0,
            &rd0,
            steps,
            |k| road.at(k),
            |f| sampler.push(f),
            &guard,
        )?;
        let (distance_m, force_n) = sampler.finish(self, profile.start_m);
        let liftoff_stations = (0..distance_m.len())
            .filter(|&s| force_n.iter().any(|f| f[s] <= 0.0))
            .count();
        Ok(Run {
            distance_m,
            force_n,
            static_loads_n: self.statics.tyre_loads_n,
            liftoff_steps,
            liftoff_stations,
            steps,
        })
    }

    /// Check `section_m` against the road and count the time steps that cover it.
    fn steps_for(
        &self,
        profile: &Profile,
        section_m: (f64, f64),
        station_dx_m: f64,
    ) -> Result<usize> {
        let w = self.model.params.wheelbase_m();
        let (from, to) = section_m;
        let tol = 1e-9 * profile.dx_m.max(1.0);
        if !(from.is_finite() && to.is_finite()) {
            return Err(Error::param(
                "section_m",
                format!("{from}:{to}"),
                "a finite section",
            ));
        }
        if from < profile.start_m + w - tol {
            return Err(Error::param(
                "lead_in_m",
                from - profile.start_m,
                &format!(
                    "a lead-in of at least the wheelbase, {w} m (the front axle starts that far in)"
                ),
            ));
        }
        if !(station_dx_m.is_finite() && station_dx_m > 0.0) || to < from {
            return Err(Error::param(
                "section_m",
                format!("{from}:{to}"),
                "a non-empty section",
            ));
        }
        let h = self.step_m;
        let steps = ((to - profile.start_m) / h - 1e-9).ceil().max(0.0) as usize;
        let front_end = profile.start_m + steps as f64 * h + w;
        if front_end > profile.end_m() + tol {
            return Err(Error::param(
                "section_m",
                format!("{from}:{to}"),
                &format!(
                    "a section ending at most the wheelbase ({w} m) before the road's end at {} m",
                    profile.end_m()
                ),
            ));
        }
        Ok(steps)
    }
}

/// Run `params` over `profile` at `crossfall_pct` with `cfg`: the one-call entry point.
pub fn simulate(
    params: &crate::vehicle::VehicleParams,
    crossfall_pct: f64,
    profile: &Profile,
    cfg: &RunConfig,
) -> Result<Run> {
    let model = Model::new(params, crossfall_pct)?;
    let sim = Simulator::new(&model, cfg.speed_kmh, cfg.step_m)?;
    sim.run(profile, cfg.section_m, cfg.station_dx_m)
}
