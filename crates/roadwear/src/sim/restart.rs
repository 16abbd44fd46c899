//! A run resumed from its in-contact linear response just before the first lift-off
//! (issue 11): until a tyre leaves the road the run *is* the linear response,
//! scaled, so only the rest needs the nonlinear step loop.
//!
//! A [`LinearResponse`] keeps its state every [`CHECKPOINT_STEPS`] steps, and the
//! smallest dynamic force of each tyre between two checkpoints. The road scaled by
//! `s` keeps every tyre on the ground up to the first interval where
//! `static + s·min ≤ 10⁻⁶·static` ([`CONTACT_MARGIN`]); the run resumes at the
//! checkpoint one interval before
//! that one (every step before it in contact, so every step the full run takes
//! there is a usual step), from the state `x_static + s·(x − x_static)` (the
//! vehicle is affine in the road while in contact). Stations passed up to that step
//! take `static + s·dynamic` from the response, as the scaled rows do. The numbers
//! agree with the full run's to rounding (a test compares them); where a tyre may
//! leave the road in the first interval, or the response cannot say (damped tyres,
//! whose force at the resume would need the road's rate there), the run starts at
//! the start.

use super::{LinearResponse, Run, Simulator};
use crate::Result;
use crate::road::Profile;

/// Steps between a linear response's checkpoints: a resumed run redoes at most
/// twice this many in-contact steps (2 × 128 of the paper's 22 000), and a 4x2's
/// checkpoints take about 30 kB.
pub const CHECKPOINT_STEPS: usize = 128;

/// A tyre counts as possibly off the ground in an interval where its scaled force
/// may come within this fraction of its static load of zero (so rounding between
/// the scaled response and the run never hides a lift-off).
const CONTACT_MARGIN: f64 = 1e-6;

/// What a [`LinearResponse`] keeps to resume a run mid-way ([`Simulator::run_resumed`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Checkpoints {
    /// Steps between checkpoints ([`CHECKPOINT_STEPS`]).
    pub every_steps: usize,
    /// The speed of the simulator that made them, m/s: a run resumes only on it
    /// (with the two below).
    pub speed_mps: f64,
    /// Its integration step, m.
    pub step_m: f64,
    /// Its static tyre loads, N (they differ with the crossfall and the vehicle).
    pub tyre_static_n: Vec<f64>,
    /// The state's dynamic part `x − x_static` at steps `0, every, 2·every, …`.
    pub state: Vec<Vec<f64>>,
    /// Per interval `[i·every, (i+1)·every)` of steps, each tyre's smallest dynamic
    /// force (as [`LinearResponse::min_dynamic_n`]), N.
    pub min_dynamic_n: Vec<Vec<f64>>,
}

impl Checkpoints {
    /// None yet for `sim`'s runs, one every [`CHECKPOINT_STEPS`].
    pub(super) fn new(sim: &Simulator) -> Checkpoints {
        Checkpoints {
            every_steps: CHECKPOINT_STEPS,
            speed_mps: sim.dynamics.speed_mps,
            step_m: sim.step_m,
            tyre_static_n: sim.statics.tyre_loads_n.clone(),
            ..Default::default()
        }
    }

    /// Record step `k`: its state `x` (kept as `x − x_static` where a checkpoint
    /// falls) and its tyres' dynamic forces `dynamic_n`.
    #[inline(always)]
    pub(super) fn record(&mut self, k: usize, x: &[f64], x_static: &[f64], dynamic_n: &[f64]) {
        if k.is_multiple_of(CHECKPOINT_STEPS) {
            self.checkpoint(x, x_static, dynamic_n);
        } else if let Some(m) = self.min_dynamic_n.last_mut() {
            for (m, &d) in m.iter_mut().zip(dynamic_n) {
                *m = m.min(d);
            }
        }
    }

    /// A new checkpoint and interval (out of the step's line).
    #[inline(never)]
    fn checkpoint(&mut self, x: &[f64], x_static: &[f64], dynamic_n: &[f64]) {
        self.state
            .push(x.iter().zip(x_static).map(|(x, s)| x - s).collect());
        self.min_dynamic_n.push(dynamic_n.to_vec());
    }
}

/// Where and how a run resumes.
pub(super) struct Resume<'a> {
    /// The step it resumes at.
    pub(super) step: usize,
    /// The state there.
    pub(super) x0: Vec<f64>,
    /// The response whose stations it takes before that step, and the road's scale.
    pub(super) linear: &'a LinearResponse,
    pub(super) scale: f64,
}

impl Simulator {
    /// The step a run on `lin`'s road scaled by `scale` can resume at, and its state
    /// there; `None` when it must start at the start (a tyre may leave the road in
    /// the first interval, damped tyres, or a response of another simulator).
    fn resume_point(&self, lin: &LinearResponse, scale: f64) -> Option<(usize, Vec<f64>)> {
        let lay = self.discrete.layout;
        let cp = &lin.checkpoints;
        let usable = lay.nd == 0
            && lay.ne == 0
            && cp.speed_mps == self.dynamics.speed_mps
            && cp.step_m == self.step_m
            && cp.tyre_static_n == self.statics.tyre_loads_n
            && cp.every_steps > 0
            && cp.state.iter().all(|x| x.len() == lay.nx)
            && cp.min_dynamic_n.iter().all(|m| m.len() == lay.nt)
            && lin.tyre_static_n.len() == lay.nt;
        if !usable || !scale.is_finite() {
            return None;
        }
        let lifts = |m: &Vec<f64>| {
            m.iter()
                .zip(&lin.tyre_static_n)
                .any(|(&d, &s)| s + scale * d <= CONTACT_MARGIN * s)
        };
        let first_off = cp.min_dynamic_n.iter().position(lifts)?;
        let at = first_off.checked_sub(1).filter(|&i| i > 0)?;
        let x_static = self.initial_state();
        let x0 = x_static
            .iter()
            .zip(&cp.state[at])
            .map(|(s, d)| s + scale * d)
            .collect();
        Some((at * cp.every_steps, x0))
    }

    /// [`Simulator::run`] on `profile`, which is `lin`'s road scaled by `scale`
    /// (`lin` from this simulator, the same section and stations): resumed from the
    /// response just before the first lift-off (this module), or from the start where
    /// it cannot be. The same numbers as [`Simulator::run`] to rounding.
    pub fn run_resumed(
        &self,
        profile: &Profile,
        section_m: (f64, f64),
        station_dx_m: f64,
        lin: &LinearResponse,
        scale: f64,
    ) -> Result<Run> {
        let shape = super::RoadShape::of(profile);
        let steps = self.steps_for(&shape, section_m, station_dx_m)?;
        let same_run = lin.steps == steps
            && lin.distance_m.len()
                == self
                    .passes(shape.start_m, section_m, station_dx_m)
                    .n_stations();
        let point = same_run.then(|| self.resume_point(lin, scale)).flatten();
        let Some((step, x0)) = point else {
            return self.run(profile, section_m, station_dx_m);
        };
        let road = super::road_input::RoadInput::new(
            profile,
            shape.level_m,
            self.step_m,
            &self.axle_distances_m,
        );
        let resume = Resume {
            step,
            x0,
            linear: lin,
            scale,
        };
        self.drive(
            &road,
            &shape,
            steps,
            None,
            section_m,
            station_dx_m,
            None,
            Some(&resume),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::paper_road;
    use crate::road::Profile;
    use crate::sim::RunConfig;
    use crate::vehicle::{Model, Vehicle};

    fn scaled(p: &Profile, s: f64) -> Profile {
        let mut q = p.clone();
        for t in &mut q.tracks {
            for e in &mut t.elevation_m {
                *e *= s;
            }
        }
        q
    }

    /// A resumed run against the full run of the same scaled road, for the first
    /// scale (of a rising list) whose run resumes past a third of its steps.
    fn resumed_matches_full(vehicle: &Vehicle, speed_kmh: f64, station_dx_m: f64) {
        let road = paper_road(1.0, 2).unwrap();
        let model = Model::new(vehicle, 2.0).unwrap();
        let cfg =
            RunConfig::new(&road, vehicle.length_m(), speed_kmh, 100.0, Some(1000.0)).unwrap();
        let sim = Simulator::new(&model, speed_kmh, cfg.step_m).unwrap();
        let lin = sim
            .linear_response(&road, cfg.section_m, station_dx_m)
            .unwrap();
        let scale = (10..200)
            .map(|i| i as f64 * 0.25)
            .find(|&s| {
                !lin.stays_in_contact(s)
                    && sim
                        .resume_point(&lin, s)
                        .is_some_and(|(k, _)| 3 * k > lin.steps)
            })
            .expect("a scale that lifts a tyre off late in the run");
        let q = scaled(&road, scale);
        let full = sim.run(&q, cfg.section_m, station_dx_m).unwrap();
        let resumed = sim
            .run_resumed(&q, cfg.section_m, station_dx_m, &lin, scale)
            .unwrap();
        assert!(full.liftoff_steps > 0, "the road lifts a tyre off");
        assert_eq!(full.distance_m, resumed.distance_m);
        assert_eq!(full.liftoff_steps, resumed.liftoff_steps);
        assert_eq!(full.liftoff_stations, resumed.liftoff_stations);
        for (w, (a, b)) in full.force_n.iter().zip(&resumed.force_n).enumerate() {
            let tol = 1e-9 * full.static_loads_n[w];
            for (i, (x, y)) in a.iter().zip(b).enumerate() {
                assert!((x - y).abs() <= tol, "wheel {w} station {i}: {x} vs {y}");
            }
        }
    }

    #[test]
    fn a_resumed_run_gives_the_full_run_s_forces() {
        // Every station on the time grid (the paper's truck).
        resumed_matches_full(&Vehicle::default(), 80.0, 0.05);
        // Stations between steps, found per station.
        resumed_matches_full(&Vehicle::default(), 100.0, 0.13);
    }

    #[test]
    fn a_resumed_semitrailer_run_gives_the_full_run_s_forces() {
        // Axles between samples (kinks inside the steps), duals, stations rebuilt
        // between steps on a schedule.
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../vehicles/tractor-semitrailer-3s3.toml"
        );
        let v: Vehicle = toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        resumed_matches_full(&v, 80.0, 0.05);
    }

    #[test]
    fn a_response_in_contact_to_the_end_or_lifting_off_at_once_is_not_resumed() {
        let road = paper_road(2.0, 1).unwrap();
        let (sim, cfg) = crate::reference::paper_simulator(&road, 80.0, 2.0).unwrap();
        let lin = sim
            .linear_response(&road, cfg.section_m, cfg.station_dx_m)
            .unwrap();
        assert!(lin.stays_in_contact(1.0));
        assert!(sim.resume_point(&lin, 1.0).is_none());
        // A road so rough that a tyre leaves it in the first interval.
        assert!(sim.resume_point(&lin, 1e6).is_none());
        assert_eq!(
            lin.checkpoints.state.len(),
            lin.steps / CHECKPOINT_STEPS + 1
        );
        // Another simulator's response (another speed, another crossfall) is not used.
        let scale = (10..200)
            .map(|i| i as f64 * 0.25)
            .find(|&s| sim.resume_point(&lin, s).is_some())
            .expect("a scale that resumes");
        for (speed, crossfall) in [(100.0, 2.0), (80.0, 3.0)] {
            let (other, _) = crate::reference::paper_simulator(&road, speed, crossfall).unwrap();
            assert!(
                other.resume_point(&lin, scale).is_none(),
                "{speed} km/h, {crossfall} %"
            );
        }
    }
}
