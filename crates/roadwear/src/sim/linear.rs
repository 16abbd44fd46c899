//! The in-contact linear response of a run, from which every road level scaled
//! from the same shape follows exactly (the studies' shortcut).

use super::discrete::ROWS;
use super::road_input::RoadInput;
use super::sampler::Sampler;
use super::{NX, Simulator};
use crate::road::Profile;
use crate::{Error, Result};

/// The in-contact linear response of one run (see [`Simulator::linear_response`]).
#[derive(Debug, Clone, PartialEq)]
pub struct LinearResponse {
    /// Station distances, m.
    pub distance_m: Vec<f64>,
    /// Dynamic part of each tyre force at the stations, N (FL, FR, RL, RR).
    pub dynamic_n: [Vec<f64>; 4],
    /// Static tyre loads, N.
    pub static_loads_n: [f64; 4],
    /// Smallest dynamic force of each tyre over every time step of the run, N.
    pub min_dynamic_n: [f64; 4],
    /// Mean of the dynamic part at the stations, N.
    pub dynamic_mean_n: [f64; 4],
    /// Population standard deviation of the dynamic part at the stations, N.
    pub dynamic_std_n: [f64; 4],
    /// Time steps of the run.
    pub steps: usize,
}

impl LinearResponse {
    /// Whether the road scaled by `scale` keeps every tyre on the ground at every step.
    pub fn stays_in_contact(&self, scale: f64) -> bool {
        (0..4).all(|t| self.static_loads_n[t] + scale * self.min_dynamic_n[t] > 0.0)
    }
}

impl Simulator {
    /// The in-contact linear response to `profile`: the dynamic part of every tyre
    /// force (force − static load), never clamped. While every tyre touches the road
    /// the model is linear and starts in equilibrium on the road (MODEL.md 7.1, linear
    /// in the road too), so the road scaled by `s` gives exactly `static + s·dynamic`
    /// ([`crate::damage::criteria_scaled`]).
    pub fn linear_response(
        &self,
        profile: &Profile,
        section_m: (f64, f64),
        station_dx_m: f64,
    ) -> Result<LinearResponse> {
        let steps = self.steps_for(profile, section_m, station_dx_m)?;
        let road = RoadInput::new(profile, self.step_m, self.model.params.wheelbase_m());
        let statics = self.statics.tyre_loads_n;
        let d = &self.dynamics;
        let mut sampler = Sampler::new(self, profile.start_m, section_m, station_dx_m, steps);
        let (mut z, rd0) = self.start_vector(&road, false)?;
        let mut out = [0.0; ROWS];
        let mut r0 = road.at(0);
        let x0: [f64; NX] = std::array::from_fn(|i| z[i]);
        let f = d.tyre_forces_linear(&x0, &r0, &rd0);
        let first: [f64; 4] = std::array::from_fn(|t| f[t] - statics[t]);
        sampler.push(first);
        let mut min_dynamic_n = first;
        for k in 0..steps {
            let r1 = road.at(k + 1);
            z[NX..NX + 4].copy_from_slice(&r0);
            z[NX + 4..NX + 8].copy_from_slice(&r1);
            (self.discrete.kernel)(&self.discrete.g, &z, &mut out);
            let dynamic: [f64; 4] = std::array::from_fn(|t| out[NX + t] - statics[t]);
            for t in 0..4 {
                // Contact needs a positive deflection too; with tyre damping the force can
                // stay positive a moment after the deflection vanishes: take the smaller margin.
                let by_deflection = d.tyre_k[t] * out[NX + 4 + t] - statics[t];
                min_dynamic_n[t] = min_dynamic_n[t].min(dynamic[t]).min(by_deflection);
            }
            z[..NX].copy_from_slice(&out[..NX]);
            sampler.push(dynamic);
            r0 = r1;
        }
        if z.iter().any(|v| !v.is_finite()) {
            return Err(Error::Numerical {
                reason: "the state became non-finite".into(),
            });
        }
        let (distance_m, dynamic_n) = sampler.finish(self, profile.start_m);
        let moments: [(f64, f64); 4] =
            std::array::from_fn(|t| crate::stats::mean_std(&dynamic_n[t]));
        Ok(LinearResponse {
            dynamic_mean_n: moments.map(|m| m.0),
            dynamic_std_n: moments.map(|m| m.1),
            distance_m,
            dynamic_n,
            static_loads_n: statics,
            min_dynamic_n,
            steps,
        })
    }
}
