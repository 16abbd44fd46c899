//! The in-contact linear response of a run, from which every road level scaled
//! from the same shape follows exactly (the studies' shortcut).

use super::Simulator;
use super::road_input::RoadInput;
use super::sampler::{Sampler, StepData, Value};
use crate::road::Profile;
use crate::{Error, Result};

/// The in-contact linear response of one run (see [`Simulator::linear_response`]).
#[derive(Debug, Clone, PartialEq)]
pub struct LinearResponse {
    /// Station distances, m.
    pub distance_m: Vec<f64>,
    /// Dynamic part of each wheel force at the stations, N (FL, FR, RL, RR, …).
    pub dynamic_n: Vec<Vec<f64>>,
    /// Static wheel loads, N.
    pub static_loads_n: Vec<f64>,
    /// Static load of each tyre, N.
    pub tyre_static_n: Vec<f64>,
    /// Smallest dynamic force of each tyre over every time step of the run, N.
    pub min_dynamic_n: Vec<f64>,
    /// Mean of the dynamic part at the stations, N (per wheel).
    pub dynamic_mean_n: Vec<f64>,
    /// Population standard deviation of the dynamic part at the stations, N (per wheel).
    pub dynamic_std_n: Vec<f64>,
    /// Wheel names.
    pub wheel_names: Vec<String>,
    /// Time steps of the run.
    pub steps: usize,
    /// Its state every few steps, to resume a run of a scaled road that leaves the
    /// road later ([`Simulator::run_resumed`]).
    pub checkpoints: super::Checkpoints,
}

impl LinearResponse {
    /// Whether the road scaled by `scale` keeps every tyre on the ground at every step.
    pub fn stays_in_contact(&self, scale: f64) -> bool {
        self.tyre_static_n
            .iter()
            .zip(&self.min_dynamic_n)
            .all(|(s, m)| s + scale * m > 0.0)
    }
}

impl Simulator {
    /// The in-contact linear response to `profile`: the dynamic part of every wheel
    /// force (force − static load), never clamped. While every tyre touches the road
    /// a vehicle with linear suspensions is linear and starts in equilibrium on the
    /// road (MODEL.md 7.1, linear in the road too), so the road scaled by `s` gives
    /// exactly `static + s·dynamic` ([`crate::damage::criteria_scaled`]). Refused for
    /// a vehicle with friction or asymmetric dampers (not linear).
    pub fn linear_response(
        &self,
        profile: &Profile,
        section_m: (f64, f64),
        station_dx_m: f64,
    ) -> Result<LinearResponse> {
        if self.model.is_nonlinear() {
            return Err(Error::Numerical {
                reason: "a linear response of a vehicle with friction or asymmetric dampers".into(),
            });
        }
        let shape = super::RoadShape::of(profile);
        let steps = self.steps_for(&shape, section_m, station_dx_m)?;
        let road = RoadInput::new(profile, shape.level_m, self.step_m, &self.axle_distances_m);
        let d = &self.dynamics;
        let lay = self.discrete.layout;
        let (nx, nw, nt) = (lay.nx, lay.nw, lay.nt);
        let wheel_static = &self.statics.wheel_loads_n;
        let tyre_static = &self.statics.tyre_loads_n;
        let mut sampler = Sampler::new(
            self.passes(profile.start_m, section_m, station_dx_m),
            d,
            Value::Dynamic,
            tyre_static,
        );
        let r0 = road.at_vec(0);
        let rd0 = road.start_rate(d.speed_mps);
        let x0 = self.start_state_linear(&r0, &rd0);
        let plan = self.kink_plan(profile.dx_m);
        let kinks = plan.as_deref().map(|p| (p, &road));
        let mut z = vec![0.0; lay.cols + plan.as_ref().map_or(0, |p| p.max_kinks)];
        let mut kink_tau = vec![f64::NAN; nw];
        let mut kink_value = vec![0.0; nw];
        z[..nx].copy_from_slice(&x0);
        z[nx..nx + nw].copy_from_slice(&r0);
        z[nx + 2 * nw] = 1.0;
        let mut out = vec![0.0; lay.rows];
        let mut scratch = vec![0.0; self.discrete.scratch_len()];
        let mut motion = vec![0.0; 2 * nt];
        let mut min_dynamic_n: Vec<f64> = (0..nt)
            .map(|t| d.tyre_linear(t, &x0, &r0, &rd0).1 - tyre_static[t])
            .collect();
        let mut wheel = vec![0.0; nw];
        for (t, m) in min_dynamic_n.iter().enumerate() {
            wheel[d.tyre_wheel[t]] += m;
        }
        let x_static = self.initial_state();
        let mut checkpoints = super::Checkpoints::new(self);
        checkpoints.record(0, &x0, &x_static, &min_dynamic_n);
        let mut step_min = vec![0.0; nt];
        let mut tyre_dynamic = vec![0.0; nt];
        sampler.push(StepData {
            wheel: &wheel,
            state: &x0,
            road: &r0,
            kink_tau: &kink_tau,
            kink_value: &kink_value,
            motion: None,
            on_road: false,
        });
        for k in 0..steps {
            road.at(k + 1, &mut z[nx + nw..nx + 2 * nw]);
            let moved = self.exact_step(
                k,
                kinks,
                &mut z,
                &mut out,
                &mut scratch,
                &mut kink_tau,
                &mut kink_value,
                &mut motion,
            );
            // Contact needs a positive deflection too; with tyre damping the force can
            // stay positive a moment after the deflection vanishes: take the smaller
            // margin. (Whole slices zipped: no bounds checks in the loop.)
            let fr = lay.force_row();
            let forces = &out[fr..fr + nt];
            let deflections = (lay.nd > 0).then(|| &out[lay.deflection_row()..][..nt]);
            let per_tyre = forces
                .iter()
                .zip(tyre_static)
                .zip(&d.tyre_k)
                .zip(tyre_dynamic.iter_mut())
                .zip(step_min.iter_mut().zip(min_dynamic_n.iter_mut()));
            for (t, ((((&p, &s), &k), dynamic), (step, least))) in per_tyre.enumerate() {
                *dynamic = p - s;
                // Undamped tyres: `δ = P/k_t`, the force's own margin (no division).
                *step = match deflections {
                    Some(row) => dynamic.min(k * row[t] - s),
                    None => *dynamic,
                };
                *least = least.min(*step);
            }
            super::integrate::wheel_sums(d, &tyre_dynamic, &mut wheel);
            checkpoints.record(k + 1, &out[..nx], &x_static, &step_min);
            sampler.push(StepData {
                wheel: &wheel,
                state: &out[..nx],
                road: &z[nx + nw..nx + 2 * nw],
                kink_tau: &kink_tau,
                kink_value: &kink_value,
                motion: moved.then_some(&motion[..]),
                on_road: false,
            });
            let (state, road_part) = z.split_at_mut(nx);
            super::integrate::copy_short(state, &out[..nx]);
            let (r0, r1) = road_part.split_at_mut(nw);
            super::integrate::copy_short(r0, &r1[..nw]);
        }
        if z.iter().any(|v| !v.is_finite()) {
            return Err(Error::Numerical {
                reason: "the state became non-finite".into(),
            });
        }
        let (distance_m, dynamic_n) = sampler.finish();
        let moments: Vec<(f64, f64)> = dynamic_n
            .iter()
            .map(|f| crate::stats::mean_std(f))
            .collect();
        Ok(LinearResponse {
            dynamic_mean_n: moments.iter().map(|m| m.0).collect(),
            dynamic_std_n: moments.iter().map(|m| m.1).collect(),
            distance_m,
            dynamic_n,
            static_loads_n: wheel_static.clone(),
            tyre_static_n: tyre_static.clone(),
            min_dynamic_n,
            wheel_names: self.model.wheel_names(),
            steps,
            checkpoints,
        })
    }
}
