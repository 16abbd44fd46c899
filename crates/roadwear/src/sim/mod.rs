//! A vehicle of any layout driven over a road at constant speed: wheel forces per
//! station (MODEL.md 3.4, 4, 5, 6).
//!
//! State `x = [q, q̇, f]` (coordinates, velocities, one lateral-force lag per axle).
//! With every tyre on the road the model is linear apart from friction and damper
//! asymmetry, and a step is taken with its exact discretization for a road that is
//! linear between samples: `x₁ = Φx₀ + E₀r₀ + E₁r₁ + γ` (plus a column per sample
//! the step passes over, `kinks.rs`), from one matrix exponential per speed and
//! crossfall. Friction and asymmetric dampers enter as forces solved implicitly at
//! each step's end; a step with a tyre off the ground is redone by RK4 substeps of
//! the whole nonlinear model (`integrate.rs` says why), so lift-off is never assumed
//! away.
//!
//! Time grid: the last axle is at the road's start at `t = 0` and moves one
//! integration step `step_m` (the profile's spacing by default) per time step;
//! axle `j` reads the road `D_last − D_j` ahead. A station's force is the force when
//! that axle passes it, rebuilt from the two steps around it when the station is not
//! on the time grid (`sampler.rs`).
//!
//! Pieces: [`Dynamics`] (the continuous model, `dynamics.rs`), [`Discrete`] (the
//! exact step and its SIMD kernels, `discrete.rs`; for a vehicle that is its own
//! mirror image, as two half-size blocks, `mirror.rs`), the road's kinks inside a step
//! (`kinks.rs`), the step loop with its corrections and blow-up guard
//! (`integrate.rs`), the road under the wheels and its start slope
//! (`road_input.rs`), the station sampler (`sampler.rs`) and the in-contact
//! [`LinearResponse`] (`linear.rs`). This file holds the [`Simulator`],
//! [`RunConfig`], [`Run`], [`simulate`] and the start on the road.

mod blocks;
mod discrete;
mod dynamics;
mod geometry;
mod integrate;
mod kinks;
mod linear;
mod mirror;
mod restart;
mod road_input;
mod sampler;

pub use discrete::{Discrete, Layout};
pub use dynamics::{Dynamics, GeoInputs, LinearSystem};
pub use geometry::GeoPath;
pub use linear::LinearResponse;
pub use restart::{CHECKPOINT_STEPS, Checkpoints};
pub use road_input::{START_SLOPE_BASE_M, TrackSource, track_level_m};

use crate::road::{Geometry, Profile};
use crate::vehicle::{Model, StaticState};
use crate::{Error, Result};
use integrate::Guard;
use nalgebra::DMatrix;
use road_input::RoadInput;
use sampler::{Passes, Sampler, Value};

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
    /// (`None`: to the last station every axle reaches), at `speed_kmh`, for a
    /// vehicle whose axles spread over `axle_spread_m` (`D_last`; the wheelbase of a 4x2).
    pub fn new(
        profile: &Profile,
        axle_spread_m: f64,
        speed_kmh: f64,
        lead_in_m: f64,
        length_m: Option<f64>,
    ) -> Result<RunConfig> {
        if !(lead_in_m.is_finite() && lead_in_m >= 0.0) {
            return Err(Error::param("lead_in_m", lead_in_m, "a lead-in ≥ 0 m"));
        }
        let from = profile.start_m + lead_in_m;
        let last_reached = last_station_m(profile, axle_spread_m);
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

/// The last station every axle of a vehicle whose axles spread over `axle_spread_m`
/// reaches on `profile`: the last sample at least that far before the road's end (a
/// station between samples would need the step after it, that far further on).
pub fn last_station_m(profile: &Profile, axle_spread_m: f64) -> f64 {
    let k = ((profile.end_m() - axle_spread_m - profile.start_m) / profile.dx_m + 1e-9).floor();
    profile.start_m + k * profile.dx_m
}

/// [`last_station_m`] of a road known by its [`RoadShape`].
pub fn last_station_of(road: &RoadShape, axle_spread_m: f64) -> f64 {
    let k = ((road.end_m() - axle_spread_m - road.start_m) / road.dx_m + 1e-9).floor();
    road.start_m + k * road.dx_m
}

/// The result of one run: wheel forces at each station.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// Station distances, m.
    pub distance_m: Vec<f64>,
    /// Wheel normal forces at each station, N, per wheel: left then right of each
    /// axle, front to back (FL, FR, RL, RR for a 4x2); a dual pair is one wheel.
    pub force_n: Vec<Vec<f64>>,
    /// Static wheel loads at this crossfall, N (same order).
    pub static_loads_n: Vec<f64>,
    /// Wheel names, `<axle>_left`, `<axle>_right` (same order).
    pub wheel_names: Vec<String>,
    /// Time steps (whole run, lead-in included) in which some tyre was off the ground.
    pub liftoff_steps: usize,
    /// Stations at which some wheel's force is zero.
    pub liftoff_stations: usize,
    /// Total time steps.
    pub steps: usize,
}

impl Run {
    /// Number of axles.
    pub fn n_axles(&self) -> usize {
        self.force_n.len() / 2
    }

    /// The forces of one wheel path (0 left, 1 right), one series per axle.
    pub fn side(&self, side: usize) -> Vec<&[f64]> {
        self.force_n
            .iter()
            .skip(side)
            .step_by(2)
            .map(|f| f.as_slice())
            .collect()
    }
}

/// A prepared simulator for one vehicle, crossfall, speed and step: reuse it across roads.
#[derive(Debug, Clone)]
pub struct Simulator {
    /// The assembled model.
    pub model: Model,
    /// Its static equilibrium on a flat road.
    pub statics: StaticState,
    /// `∂q/∂r` per wheel: how the equilibrium moves with the road ([`Model::road_gain`]).
    pub road_gain: DMatrix<f64>,
    /// Continuous dynamics.
    pub dynamics: Dynamics,
    /// Exact discretization for the step.
    pub discrete: Discrete,
    /// Integration step in distance, m.
    pub step_m: f64,
    /// `D_j`: each axle's distance behind the first, m.
    pub axle_distances_m: Vec<f64>,
    /// RK4 substeps of a step with a tyre off the ground or corrections that do not
    /// converge: enough for the stiffest mode and friction (at least [`FALLBACK_SUBSTEPS`]).
    pub fallback_substeps: usize,
    /// Whether a step with the same tyres off the ground as the one before is taken
    /// by that vehicle's exact step (default) instead of RK4 substeps: the same
    /// numbers to rounding (tested), several times faster on rough roads.
    pub airborne_exact: bool,
    /// Whether runs of usual steps, and of steps whose friction or damper
    /// asymmetry Newton's method solves with every tyre on the road, are taken a
    /// block of steps at a time ([`blocks`], default) instead of step by step:
    /// faster, and the same bits where the step loop takes the same products (the
    /// mirror's halves, the dense state rows), else the same numbers to the
    /// halves' round-off (tested).
    pub blocks: bool,
    /// The kink plans of the road spacings run so far ([`kinks`]), shared by clones.
    kink_plans: KinkPlans,
    /// The exact steps with some tyres off the ground built so far (per set of
    /// tyres off, as a bit mask), shared by clones ([`Simulator::airborne_step`]).
    airborne: Airborne,
}

/// Exact steps of a simulator with the tyres of a bit mask off the ground.
type Airborne = std::sync::Arc<std::sync::Mutex<Vec<(u64, std::sync::Arc<Discrete>)>>>;

/// The most sets of tyres off the ground a simulator keeps exact steps for.
const AIRBORNE_KEPT: usize = 256;

/// The kink plans of a simulator per road spacing (its `f64` bits), shared by clones.
type KinkPlans =
    std::sync::Arc<std::sync::Mutex<Vec<(u64, Option<std::sync::Arc<kinks::KinkPlan>>)>>>;

/// Fewest RK4 substeps of a fallback step.
pub const FALLBACK_SUBSTEPS: usize = 32;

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
        // RK4 is stable to h·λ ≈ 2.8; keep h·λ ≤ 0.5 for the stiffest rate.
        let omega_max = model
            .modes()
            .ok()
            .and_then(|m| {
                m.last()
                    .map(|m| 2.0 * std::f64::consts::PI * m.frequency_hz)
            })
            .unwrap_or(0.0);
        // An overdamped mode (a very stiff damper) has a real rate `c/m` that no
        // natural frequency shows: the largest of `M⁻¹C` counts as well.
        let damping_rate = model
            .mass_factor_inverse()
            .ok()
            .map(|li| {
                let c = &li * model.contact_damping() * li.transpose();
                c.symmetric_eigenvalues()
                    .iter()
                    .copied()
                    .fold(0.0, f64::max)
            })
            .unwrap_or(0.0);
        let rate = omega_max
            .max(dynamics.friction_rate_per_s())
            .max(damping_rate);
        let fallback_substeps =
            ((discrete.h_s * rate / 0.5).ceil() as usize).clamp(FALLBACK_SUBSTEPS, 4096);
        Ok(Simulator {
            kink_plans: Default::default(),
            airborne: Default::default(),
            airborne_exact: true,
            blocks: true,
            fallback_substeps,
            model: model.clone(),
            statics: model.static_state()?,
            road_gain: model.road_gain()?,
            dynamics,
            discrete,
            step_m,
            axle_distances_m: model.vehicle.axle_distances_m(),
        })
    }

    /// The exact in-contact step of the vehicle with the tyres of `mask` off the
    /// ground (their `k_t`, `c_t` taken out: exactly the tyre law's zero force),
    /// built once per mask.
    fn airborne_step(&self, mask: u64) -> std::sync::Arc<Discrete> {
        let find = |kept: &[(u64, std::sync::Arc<Discrete>)]| {
            kept.iter()
                .find(|(m, _)| *m == mask)
                .map(|(_, d)| d.clone())
        };
        let lock = || {
            self.airborne
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner)
        };
        if let Some(d) = find(&lock()) {
            return d;
        }
        // Built outside the lock (a matrix exponential): the same matrix whichever
        // thread builds it, so which copy is kept does not matter.
        let mut d = self.dynamics.clone();
        for t in (0..d.n_tyres()).filter(|t| mask >> t & 1 == 1) {
            d.tyre_k[t] = 0.0;
            d.tyre_c[t] = 0.0;
        }
        let built = std::sync::Arc::new(Discrete::new(&d, self.discrete.h_s));
        let mut kept = lock();
        if let Some(d) = find(&kept) {
            return d;
        }
        if kept.len() < AIRBORNE_KEPT {
            kept.push((mask, built.clone()));
        }
        built
    }

    /// How many sets of tyres off the ground have their exact step built (see
    /// [`Simulator::airborne_exact`]).
    pub fn airborne_sets(&self) -> usize {
        self.airborne
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .len()
    }

    /// The kink plan for a road of spacing `dx_m` (built once per spacing).
    fn kink_plan(&self, dx_m: f64) -> Option<std::sync::Arc<kinks::KinkPlan>> {
        let mut plans = self
            .kink_plans
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        if let Some((_, p)) = plans.iter().find(|(bits, _)| *bits == dx_m.to_bits()) {
            return p.clone();
        }
        let last = self.axle_spread_m();
        let ahead: Vec<f64> = self.axle_distances_m.iter().map(|d| last - d).collect();
        let plan = kinks::KinkPlan::new(&self.dynamics, &self.discrete, &ahead, dx_m, self.step_m)
            .map(std::sync::Arc::new);
        plans.push((dx_m.to_bits(), plan.clone()));
        plan
    }

    /// `D_last`: the spread of the axles, m (the wheelbase of a 4x2).
    pub fn axle_spread_m(&self) -> f64 {
        self.axle_distances_m.last().copied().unwrap_or(0.0)
    }

    /// State size.
    pub fn nx(&self) -> usize {
        self.dynamics.nx()
    }

    /// Names of the tyres, for messages (`rear_left`, `drive1_left_outer`, …).
    pub fn tyre_names(&self) -> Vec<String> {
        let wheels = self.model.wheel_names();
        let mut seen = vec![0usize; wheels.len()];
        self.model
            .tyres
            .iter()
            .map(|t| {
                let name = &wheels[t.wheel];
                let duals = self
                    .model
                    .tyres
                    .iter()
                    .filter(|o| o.wheel == t.wheel)
                    .count();
                let i = seen[t.wheel];
                seen[t.wheel] += 1;
                if duals == 2 {
                    format!("{name}_{}", ["inner", "outer"][i])
                } else {
                    name.clone()
                }
            })
            .collect()
    }

    /// Initial state on a flat road: static equilibrium at rest.
    pub fn initial_state(&self) -> Vec<f64> {
        let mut x = vec![0.0; self.nx()];
        x[..self.statics.q.len()].copy_from_slice(&self.statics.q);
        x
    }

    /// The start of a run (MODEL.md 7.1): the static equilibrium on the road `r0`
    /// under the wheels, moving with the road's rate `rd0` under them (m/s), the
    /// lateral lags at rest. Refused, with the reason, when a tyre would be off the ground.
    ///
    /// Why the rate: "at rest" is read in the road-aligned frame of MODEL.md 1. On a
    /// grade the road under the tyres rises at `V·grade`; a truck held vertically still
    /// there would be dropped onto a moving road (a jolt of about 1 m/s on a 5 % grade,
    /// which moved a p95 by 2 % and lifted tyres off at 120 km/h in a test). Moving the
    /// equilibrium with the road makes a constant grade a rigid-body motion that
    /// changes no force, as on a real road; on a level road the fitted slope is nearly
    /// zero and this is the literal rest of MODEL.md 7.1.
    pub fn start_state(&self, r0: &[f64], rd0: &[f64]) -> Result<Vec<f64>> {
        let x = self.start_state_linear(r0, rd0);
        self.check_start(&x, r0, rd0)?;
        Ok(x)
    }

    /// [`Simulator::start_state`] where the geometry under the bodies differs from the
    /// model's by `delta` (`[Δn_b, Δl_b]` per body, MODEL.md 7.2): the equilibrium with
    /// those specific forces, `y_1 = 0` all the same.
    pub fn start_state_on(&self, r0: &[f64], rd0: &[f64], delta: &[f64]) -> Result<Vec<f64>> {
        let m = &self.model;
        let n = m.n_coords();
        let mut k = m.contact_stiffness();
        let mut f = m.constant_force.clone();
        let mut fd = nalgebra::DVector::zeros(n);
        for (b, load) in m.body_loads.iter().enumerate() {
            let (dn, dl) = (delta[2 * b], delta[2 * b + 1]);
            f.axpy(dn, &load.normal, 1.0);
            f.axpy(dl, &load.lateral, 1.0);
            if let Some((k_per_n, row)) = &load.overturning {
                k.ger(k_per_n * dn, row, row, 1.0);
            }
        }
        for t in &m.tyres {
            f.axpy(t.k * r0[t.wheel], &t.jac, 1.0);
            fd.axpy(t.k * rd0[t.wheel], &t.jac, 1.0);
        }
        let keep: Vec<usize> = (0..n).filter(|&i| i != m.y1).collect();
        let kr = DMatrix::from_fn(keep.len(), keep.len(), |i, j| k[(keep[i], keep[j])]);
        let chol = kr.cholesky().ok_or_else(|| Error::Numerical {
            reason: "the stiffness under the start's geometry is not positive definite".into(),
        })?;
        let solve = |v: &nalgebra::DVector<f64>| {
            chol.solve(&nalgebra::DVector::from_fn(keep.len(), |i, _| v[keep[i]]))
        };
        let (q, qd) = (solve(&f), solve(&fd));
        let mut x = vec![0.0; self.nx()];
        for (i, &c) in keep.iter().enumerate() {
            x[c] = q[i];
            x[n + c] = qd[i];
        }
        self.check_start(&x, r0, rd0)?;
        Ok(x)
    }

    /// Refuse a start with a tyre off the ground, naming it.
    fn check_start(&self, x: &[f64], r0: &[f64], rd0: &[f64]) -> Result<()> {
        let names = self.tyre_names();
        for t in 0..self.dynamics.n_tyres() {
            let (_, f) = self.dynamics.tyre_linear(t, x, r0, rd0);
            if f.is_nan() || f <= 0.0 {
                let carried = if f.abs() < 1e7 {
                    format!("{f:.0}")
                } else {
                    format!("{f:.3e}")
                };
                return Err(Error::run_failed(format!(
                    "the vehicle cannot start on this road: the {} tyre would carry {carried} N at rest (static load on a level road {:.0} N); the road under the tyres at the start is too uneven, start elsewhere",
                    names[t], self.statics.tyre_loads_n[t]
                )));
            }
        }
        Ok(())
    }

    /// [`Simulator::start_state`] without the contact check (linear in the road, for
    /// [`Simulator::linear_response`], whose scaled runs check contact themselves).
    fn start_state_linear(&self, r0: &[f64], rd0: &[f64]) -> Vec<f64> {
        let mut x = self.initial_state();
        let n = self.model.n_coords();
        for i in 0..n {
            let g = self.road_gain.row(i);
            x[i] += (0..r0.len()).map(|w| g[w] * r0[w]).sum::<f64>();
            x[n + i] = (0..rd0.len()).map(|w| g[w] * rd0[w]).sum::<f64>();
        }
        x
    }

    /// When each axle passes the stations of `section_m` on a road starting at `start_m`.
    fn passes(&self, start_m: f64, section_m: (f64, f64), station_dx_m: f64) -> Passes {
        let last = self.axle_spread_m();
        Passes {
            start_m,
            step_m: self.step_m,
            ahead_m: self.axle_distances_m.iter().map(|d| last - d).collect(),
            section_m,
            station_dx_m,
        }
    }

    /// Drive over `profile` and return the forces at the stations of `section_m`
    /// (every `station_dx_m`). The last axle starts at the road's start, on the road
    /// (MODEL.md 7.1); each track is referenced to its own mean.
    pub fn run(&self, profile: &Profile, section_m: (f64, f64), station_dx_m: f64) -> Result<Run> {
        self.run_on(profile, None, section_m, station_dx_m)
    }

    /// The reference `g_n/g`, `g_l/g` of the model (its crossfall and curve).
    pub fn reference_specific_force(&self) -> (f64, f64) {
        crate::vehicle::model::specific_force(self.model.crossfall_pct, self.model.centripetal_m_s2)
    }

    /// [`Simulator::run`] on a road whose crossfall and curvature vary as `geometry`
    /// (MODEL.md 7.2; `None`, or the model's own constant geometry: the model's).
    pub fn run_on(
        &self,
        profile: &Profile,
        geometry: Option<&Geometry>,
        section_m: (f64, f64),
        station_dx_m: f64,
    ) -> Result<Run> {
        let shape = RoadShape::of(profile);
        let steps = self.steps_for(&shape, section_m, station_dx_m)?;
        let road = RoadInput::new(profile, shape.level_m, self.step_m, &self.axle_distances_m);
        self.drive(
            &road,
            &shape,
            steps,
            geometry,
            section_m,
            station_dx_m,
            None,
            None,
        )
    }

    /// [`Simulator::run_on`] over a road read as the vehicle reaches it (a section
    /// too long to hold): `shape` says where its samples are and the levels of its
    /// tracks (MODEL.md 7.1: their means over the whole road, read beforehand). The
    /// stations' forces go to `sink` as every axle has passed them (first station
    /// index, then per wheel the forces of the next stations); the returned run holds
    /// everything but the forces.
    pub fn run_streamed(
        &self,
        source: &mut dyn TrackSource,
        shape: &RoadShape,
        geometry: Option<&Geometry>,
        section_m: (f64, f64),
        station_dx_m: f64,
        sink: &mut StationSink<'_>,
    ) -> Result<Run> {
        let steps = self.steps_for(shape, section_m, station_dx_m)?;
        let road = RoadInput::streamed(
            source,
            shape.samples,
            shape.start_m,
            shape.dx_m,
            shape.level_m,
            self.step_m,
            &self.axle_distances_m,
        );
        let run = self.drive(
            &road,
            shape,
            steps,
            geometry,
            section_m,
            station_dx_m,
            Some(sink),
            None,
        );
        match road.take_error() {
            Some(e) => Err(e),
            None => run,
        }
    }

    /// The run itself, on `road` of `shape`; with `sink`, the stations stream out;
    /// with `resume`, from its step and state (a constant geometry, no sink).
    #[allow(clippy::too_many_arguments, clippy::type_complexity)]
    fn drive(
        &self,
        road: &RoadInput<'_>,
        shape: &RoadShape,
        steps: usize,
        geometry: Option<&Geometry>,
        section_m: (f64, f64),
        station_dx_m: f64,
        mut sink: Option<&mut StationSink<'_>>,
        resume: Option<&restart::Resume<'_>>,
    ) -> Result<Run> {
        let first = resume.map_or(0, |r| r.step);
        let r0 = road.at_vec(first);
        // A resumed run's tyres are undamped: the road's rate there enters no force.
        let rd0 = match resume {
            Some(_) => vec![0.0; r0.len()],
            None => road.start_rate(self.dynamics.speed_mps),
        };
        let v = self.dynamics.speed_mps;
        let own = |g: &Geometry| {
            g.is_constant() && {
                let (c, k) = (g.crossfall_pct[0], g.curvature_1_per_m[0]);
                c == self.model.crossfall_pct && v * v * k == self.model.centripetal_m_s2
            }
        };
        let path = geometry.filter(|g| !own(g)).map(|g| {
            GeoPath::new(
                g,
                self.reference_specific_force(),
                v,
                &self.dynamics.geo.distance_m,
                self.axle_spread_m(),
                shape.start_m,
                self.step_m,
            )
        });
        let x0 = match (&path, resume) {
            (None, Some(r)) => r.x0.clone(),
            (Some(_), Some(_)) => {
                return Err(Error::Numerical {
                    reason: "internal: a resumed run on a varying geometry".into(),
                });
            }
            (Some(p), None) => {
                let mut delta = vec![0.0; p.len()];
                p.at(0, &mut delta);
                self.start_state_on(&r0, &rd0, &delta)?
            }
            (None, None) => self.start_state(&r0, &rd0)?,
        };
        let passes = self.passes(shape.start_m, section_m, station_dx_m);
        let n_stations = passes.n_stations();
        let mut sampler = Sampler::with_room(
            passes,
            &self.dynamics,
            Value::Law,
            &self.statics.tyre_loads_n,
            sink.is_some(),
        );
        if let Some(r) = resume {
            let (lin, s) = (r.linear, r.scale);
            sampler.resume_at(first, |w, i| {
                lin.static_loads_n[w] + s * lin.dynamic_n[w][i]
            });
        }
        let guard = Guard::new(self, shape.start_m);
        let plan = self.kink_plan(shape.dx_m);
        let on_grid = sampler.on_grid();
        let mut stations = Stations {
            sampler,
            every_step_on: true,
            sink: sink.as_deref_mut(),
            buffer: vec![Vec::new(); self.model.n_wheels()],
            taken: 0,
            liftoff_stations: 0,
        };
        let liftoff_steps = self.integrate_guarded(
            &x0,
            &rd0,
            first,
            steps,
            road,
            &mut stations,
            &guard,
            plan.as_deref().map(|p| (p, road)),
            path.as_ref(),
        )?;
        let Stations {
            sampler,
            every_step_on,
            taken,
            mut liftoff_stations,
            ..
        } = stations;
        let (distance_m, force_n) = if sink.is_some() {
            (Vec::new(), Vec::new())
        } else {
            let (d, f) = sampler.finish();
            if !(on_grid && every_step_on) {
                liftoff_stations = stations_off(&f, d.len());
            }
            (d, f)
        };
        if sink.is_some() && taken != n_stations {
            return Err(Error::Numerical {
                reason: format!("the streamed run gave {taken} of its {n_stations} stations"),
            });
        }
        // Where the geometry varies, the static loads of the mean specific force over
        // the stations (MODEL.md 7.2: a DAFC's static aggregate).
        let static_loads_n = match (&path, geometry) {
            (Some(_), Some(g)) => {
                let xs = (0..n_stations).map(|s| section_m.0 + s as f64 * station_dx_m);
                let (n, l) = mean_specific_force_of(g, v, xs);
                self.model.static_wheel_loads_at_n(n, l)?
            }
            _ => self.statics.wheel_loads_n.clone(),
        };
        Ok(Run {
            distance_m,
            force_n,
            static_loads_n,
            wheel_names: self.model.wheel_names(),
            liftoff_steps,
            liftoff_stations,
            steps,
        })
    }

    /// Check `section_m` against the road and count the time steps that cover it.
    fn steps_for(
        &self,
        profile: &RoadShape,
        section_m: (f64, f64),
        station_dx_m: f64,
    ) -> Result<usize> {
        let w = self.axle_spread_m();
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
                    "a lead-in of at least the wheelbase, {w} m (first to last axle: the front axle starts that far in)"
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
                    "a section ending at most the wheelbase ({w} m, first to last axle) before the road's end at {} m",
                    profile.end_m()
                ),
            ));
        }
        Ok(steps)
    }
}

/// A run's stations as the steps come: the sampler, and for a streamed run the
/// sink the stations every wheel has passed go to.
struct Stations<'d, 'k, 's> {
    sampler: Sampler<'d>,
    /// Whether every wheel force at every step's end was positive: then stations
    /// taken at step ends (on the grid) are all on the ground, no pass needed.
    every_step_on: bool,
    sink: Option<&'k mut StationSink<'s>>,
    buffer: Vec<Vec<f64>>,
    /// Stations handed to the sink, and those among them with a wheel off the ground.
    taken: usize,
    liftoff_stations: usize,
}

impl integrate::StepSink for Stations<'_, '_, '_> {
    #[inline(always)]
    fn take(&mut self, f: sampler::StepData<'_>) {
        self.every_step_on &= f.on_road || f.wheel.iter().all(|&p| p > 0.0);
        self.sampler.push(f);
        if self.sink.is_some() {
            self.stream_out();
        }
    }

    /// Every step is usual (every tyre on the road): `every_step_on` holds.
    fn take_block(&mut self, steps: &blocks::BlockSteps<'_>) {
        if !self.sampler.push_block(steps) {
            blocks::take_each(self, steps);
            return;
        }
        if self.sink.is_some() {
            self.stream_out();
        }
    }
}

impl Stations<'_, '_, '_> {
    /// Hand the stations every wheel has passed to the sink (out of the step's line).
    #[inline(never)]
    fn stream_out(&mut self) {
        let n = self.sampler.take_complete(&mut self.buffer);
        if let Some(sink) = self.sink.as_mut()
            && n > 0
        {
            self.liftoff_stations += stations_off(&self.buffer, n);
            sink(self.taken, &self.buffer);
            self.taken += n;
        }
    }
}

/// How many of the first `n` stations have a wheel force `≤ 0` (a wheel off the
/// ground), wheel by wheel (it vectorizes).
fn stations_off(force_n: &[Vec<f64>], n: usize) -> usize {
    let mut off = vec![0u8; n];
    for f in force_n {
        for (o, &p) in off.iter_mut().zip(&f[..n]) {
            *o |= u8::from(p <= 0.0);
        }
    }
    off.iter().map(|&o| usize::from(o)).sum()
}

/// Where a streamed run's stations go: the first station's index, then per wheel
/// the forces of the next stations.
pub type StationSink<'a> = dyn FnMut(usize, &[Vec<f64>]) + 'a;

/// The mean `g_n/g`, `g_l/g` (MODEL.md 7.2) over the chainages `x_m` at `speed_mps`.
pub fn mean_specific_force(geometry: &Geometry, speed_mps: f64, x_m: &[f64]) -> (f64, f64) {
    mean_specific_force_of(geometry, speed_mps, x_m.iter().copied())
}

/// [`mean_specific_force`] over chainages given one by one.
pub fn mean_specific_force_of(
    geometry: &Geometry,
    speed_mps: f64,
    x_m: impl Iterator<Item = f64>,
) -> (f64, f64) {
    let mut sum = (0.0, 0.0);
    let mut count = 0usize;
    let mut hint = 0;
    for x in x_m {
        count += 1;
        let (c, k) = geometry.at_near(x, &mut hint);
        let (n, l) = geometry::specific_force_sqrt(c, speed_mps * speed_mps * k);
        sum.0 += n;
        sum.1 += l;
    }
    let count = count.max(1) as f64;
    (sum.0 / count, sum.1 / count)
}

/// Where a road's samples are, and the levels its tracks are referenced to
/// (MODEL.md 7.1), without the samples: what a streamed run needs beforehand.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoadShape {
    /// Distance of the first sample, m.
    pub start_m: f64,
    /// Sample spacing, m.
    pub dx_m: f64,
    /// Samples per track.
    pub samples: usize,
    /// The means of the left and right tracks over all their samples, m.
    pub level_m: [f64; 2],
}

impl RoadShape {
    /// The shape of `profile` (its levels as the in-memory run takes them).
    pub fn of(profile: &Profile) -> RoadShape {
        RoadShape {
            start_m: profile.start_m,
            dx_m: profile.dx_m,
            samples: profile.tracks[0].elevation_m.len(),
            level_m: [
                track_level_m(profile.left()),
                track_level_m(profile.right()),
            ],
        }
    }

    /// Distance of the last sample, m.
    pub fn end_m(&self) -> f64 {
        self.start_m + (self.samples - 1) as f64 * self.dx_m
    }
}

/// Run `vehicle` over `profile` at `crossfall_pct` with `cfg`: the one-call entry point.
pub fn simulate(
    vehicle: &(impl crate::vehicle::model::VehicleSpec + ?Sized),
    crossfall_pct: f64,
    profile: &Profile,
    cfg: &RunConfig,
) -> Result<Run> {
    let model = Model::new(vehicle, crossfall_pct)?;
    let sim = Simulator::new(&model, cfg.speed_kmh, cfg.step_m)?;
    sim.run(profile, cfg.section_m, cfg.station_dx_m)
}
