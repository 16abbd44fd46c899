//! The step loop: exact in-contact steps, RK4 substeps where a tyre is or goes off
//! the ground, and the guard that stops a run that has blown up.

use super::discrete::{COLS, ROWS};
use super::{LIFTOFF_SUBSTEPS, MAX_DEFLECTION_M, MAX_FORCE_RATIO, NX, Simulator};
use crate::{Error, Result};

/// Stops a run that has blown up: a non-finite force, a force above
/// [`MAX_FORCE_RATIO`] times the static load, or a tyre deflection (or a wheel's
/// height above the road) beyond [`MAX_DEFLECTION_M`].
pub(super) struct Guard {
    max_force_n: [f64; 4],
    step_m: f64,
    start_m: f64,
}

impl Guard {
    pub(super) fn new(sim: &Simulator, start_m: f64) -> Guard {
        Guard {
            max_force_n: sim.statics.tyre_loads_n.map(|l| MAX_FORCE_RATIO * l),
            step_m: sim.step_m,
            start_m,
        }
    }

    /// Check the forces and deflections at time step `k`.
    #[inline]
    fn check(&self, k: usize, force_n: &[f64; 4], deflection_m: &[f64; 4]) -> Result<()> {
        for t in 0..4 {
            // Written so that NaN fails too.
            if !(force_n[t] <= self.max_force_n[t] && deflection_m[t].abs() <= MAX_DEFLECTION_M) {
                return Err(self.failure(k, t, force_n[t], deflection_m[t]));
            }
        }
        Ok(())
    }

    #[cold]
    fn failure(&self, k: usize, t: usize, force_n: f64, deflection_m: f64) -> Error {
        let at = self.start_m + k as f64 * self.step_m;
        let tyre = crate::vehicle::rigid4x2::TYRES[t];
        let why = if !(force_n.is_finite() && deflection_m.is_finite()) {
            format!("the {tyre} tyre force became {force_n} N")
        } else if force_n > self.max_force_n[t] {
            format!(
                "the {tyre} tyre force reached {force_n:.3e} N, over {MAX_FORCE_RATIO} times its static load"
            )
        } else if deflection_m > 0.0 {
            format!(
                "the {tyre} tyre was compressed by {deflection_m:.3} m, more than {MAX_DEFLECTION_M} m"
            )
        } else {
            format!(
                "the {tyre} wheel rose {:.3} m above the road, more than {MAX_DEFLECTION_M} m: the vehicle left the road",
                -deflection_m
            )
        };
        Error::run_failed(format!(
            "the run blew up with the rear axle at {at:.2} m: {why} (the road is too rough for this vehicle and speed)"
        ))
    }
}

impl Simulator {
    /// Integrate `steps` time steps from the flat-road static state at rest
    /// ([`Simulator::initial_state`]); `road_at(k)` gives the road under the four tyres
    /// at step `k` (for a road that starts level, at elevation 0). Returns the tyre
    /// forces at every step and the number of steps with a tyre off the ground.
    pub fn integrate(
        &self,
        steps: usize,
        road_at: impl Fn(usize) -> [f64; 4],
    ) -> Result<(Vec<[f64; 4]>, usize)> {
        let mut history = Vec::with_capacity(steps + 1);
        let x0 = self.initial_state();
        let liftoff_steps =
            self.integrate_into(&x0, &[0.0; 4], steps, road_at, |f| history.push(f))?;
        Ok((history, liftoff_steps))
    }

    /// Integrate `steps` time steps from `x0` (road rate `rd0` under the tyres at the
    /// start, for the tyre dampers), handing each step's forces to `sink` (steps
    /// 0..=steps in order); returns the number of lift-off steps. A run that blows up
    /// (see [`MAX_FORCE_RATIO`], [`MAX_DEFLECTION_M`]) is an error.
    pub fn integrate_into(
        &self,
        x0: &[f64; NX],
        rd0: &[f64; 4],
        steps: usize,
        road_at: impl Fn(usize) -> [f64; 4],
        sink: impl FnMut([f64; 4]),
    ) -> Result<usize> {
        self.integrate_guarded(x0, rd0, steps, road_at, sink, &Guard::new(self, 0.0))
    }

    pub(super) fn integrate_guarded(
        &self,
        x0: &[f64; NX],
        rd0: &[f64; 4],
        steps: usize,
        road_at: impl Fn(usize) -> [f64; 4],
        mut sink: impl FnMut([f64; 4]),
        guard: &Guard,
    ) -> Result<usize> {
        let h_s = self.discrete.h_s;
        let dynamics = &self.dynamics;
        // z = [x; r₀; r₁; 1] is updated in place: no state copies in the loop.
        let mut z = [0.0; COLS];
        z[..NX].copy_from_slice(x0);
        z[NX + 8] = 1.0;
        let mut out = [0.0; ROWS];
        let mut r0 = road_at(0);
        let forces = dynamics.tyre_forces(x0, &r0, rd0);
        guard.check(0, &forces, &dynamics.deflections(x0, &r0))?;
        let mut in_contact = forces.iter().all(|&f| f > 0.0);
        let mut liftoff_steps = 0;
        sink(forces);
        for k in 0..steps {
            let r1 = road_at(k + 1);
            z[NX..NX + 4].copy_from_slice(&r0);
            z[NX + 4..NX + 8].copy_from_slice(&r1);
            if in_contact {
                (self.discrete.kernel)(&self.discrete.g, &z, &mut out);
                let f = [out[NX], out[NX + 1], out[NX + 2], out[NX + 3]];
                let deflection = [out[NX + 4], out[NX + 5], out[NX + 6], out[NX + 7]];
                if (0..4).all(|t| f[t] > 0.0 && deflection[t] > 0.0) {
                    guard.check(k + 1, &f, &deflection)?;
                    z[..NX].copy_from_slice(&out[..NX]);
                    sink(f);
                    r0 = r1;
                    continue;
                }
            }
            liftoff_steps += 1;
            let x: [f64; NX] = std::array::from_fn(|i| z[i]);
            let xs = self.nonlinear_step(&x, &r0, &r1);
            let rd: [f64; 4] = std::array::from_fn(|i| (r1[i] - r0[i]) / h_s);
            let f1 = dynamics.tyre_forces(&xs, &r1, &rd);
            guard.check(k + 1, &f1, &dynamics.deflections(&xs, &r1))?;
            in_contact = f1.iter().all(|&f| f > 0.0);
            z[..NX].copy_from_slice(&xs);
            sink(f1);
            r0 = r1;
        }
        if z.iter().any(|v| !v.is_finite()) {
            return Err(Error::Numerical {
                reason: "the state became non-finite".into(),
            });
        }
        Ok(liftoff_steps)
    }

    /// One time step of the nonlinear model by RK4 on [`LIFTOFF_SUBSTEPS`] substeps.
    fn nonlinear_step(&self, x: &[f64; NX], r0: &[f64; 4], r1: &[f64; 4]) -> [f64; NX] {
        let sub = self.discrete.h_s / LIFTOFF_SUBSTEPS as f64;
        let mut xs = *x;
        for s in 0..LIFTOFF_SUBSTEPS {
            let a = s as f64 / LIFTOFF_SUBSTEPS as f64;
            let b = (s + 1) as f64 / LIFTOFF_SUBSTEPS as f64;
            let ra: [f64; 4] = std::array::from_fn(|i| r0[i] + a * (r1[i] - r0[i]));
            let rb: [f64; 4] = std::array::from_fn(|i| r0[i] + b * (r1[i] - r0[i]));
            xs = self.dynamics.rk4_step(&xs, &ra, &rb, sub);
        }
        xs
    }
}
