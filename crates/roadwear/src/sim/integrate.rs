//! The step loop: exact in-contact steps, the nonlinear corrections solved
//! implicitly where a tyre is off the ground or a suspension is nonlinear, and the
//! guard that stops a run that has blown up.
//!
//! Why this integrator (MODEL.md 5, 6.5): the linear part — every spring, damper
//! mean, tyre and lag — is stepped exactly (its matrix exponential), so only the
//! nonlinear remainder is approximated. With every tyre on the road that remainder
//! is a few scalar forces `u` (friction `−F_c·tanh(ė/v_c)`, a damper's asymmetry),
//! each a function of one extension rate at the step's end. They are held linear
//! over the step (first-order hold, second order in the step) and solved at its end
//! by Newton's method on that small system: implicit, so the stiff regularized
//! friction (`F_c/v_c` of 10⁵–10⁶ N·s/m) needs no small steps, and a vehicle with
//! linear suspensions pays nothing for it. A step in which a tyre is, or would go,
//! off the ground is redone with the whole nonlinear model by RK4 on substeps
//! (at least [`super::FALLBACK_SUBSTEPS`], more for stiff modes or friction): a
//! contact that switches within the step is not smooth enough for held forces
//! (tried: with 10¹⁰ N/m tyres they chatter and the run diverges).

use super::discrete::{Discrete, Layout};
use super::geometry::GeoPath;
use super::kinks::KinkPlan;
use super::road_input::RoadInput;
use super::sampler::StepData;
use super::{MAX_DEFLECTION_M, MAX_FORCE_RATIO, Simulator};
use crate::sim::dynamics::Dynamics;
use crate::{Error, Result};

/// Newton iterations before the step is refused as not converging.
const MAX_NEWTON_ITERATIONS: usize = 100;

/// Newton's tolerance on the nonlinear elements' forces, N: a micronewton plus
/// 10⁻¹⁰ of the largest of them, 10⁻¹⁰ of the tyre forces (tens of kN) and far
/// inside the step's own error (the forces held linear over it). Measured on the
/// 6x4 (IRI 2, 40–120 km/h): station forces within 6·10⁻¹⁰ N of a solve to
/// 10⁻⁹ N, in three iterations a step where that took four.
const NEWTON_TOL_N: f64 = 1e-6;
/// See [`NEWTON_TOL_N`].
const NEWTON_TOL_REL: f64 = 1e-10;

/// Stops a run that has blown up: a non-finite force, a force above
/// [`MAX_FORCE_RATIO`] times the static load, or a tyre deflection (or a wheel's
/// height above the road) beyond [`MAX_DEFLECTION_M`].
pub(super) struct Guard {
    max_force_n: Vec<f64>,
    /// Per tyre, the most force an undamped tyre on the road may carry: the lower of
    /// [`Guard::max_force_n`] and `k_t·`[`MAX_DEFLECTION_M`].
    contact_limit_n: Vec<f64>,
    tyre_names: Vec<String>,
    step_m: f64,
    start_m: f64,
}

impl Guard {
    pub(super) fn new(sim: &Simulator, start_m: f64) -> Guard {
        Guard {
            max_force_n: sim
                .statics
                .tyre_loads_n
                .iter()
                .map(|l| MAX_FORCE_RATIO * l)
                .collect(),
            contact_limit_n: sim
                .statics
                .tyre_loads_n
                .iter()
                .zip(&sim.dynamics.tyre_k)
                .map(|(l, k)| (MAX_FORCE_RATIO * l).min(k * MAX_DEFLECTION_M))
                .collect(),
            tyre_names: sim.tyre_names(),
            step_m: sim.step_m,
            start_m,
        }
    }

    /// Check the tyre forces and deflections at time step `k`.
    #[inline]
    fn check(&self, k: usize, force_n: &[f64], deflection_m: &[f64]) -> Result<()> {
        for t in 0..force_n.len() {
            // Written so that NaN fails too.
            if !(force_n[t] <= self.max_force_n[t] && deflection_m[t].abs() <= MAX_DEFLECTION_M) {
                return Err(self.failure(k, t, force_n[t], deflection_m[t]));
            }
        }
        Ok(())
    }

    /// [`Guard::check`] for tyres on the road without damping: `δ = P/k_t ≥ 0`, so a
    /// force within both bounds is all there is to check.
    #[inline]
    fn check_in_contact(&self, k: usize, force_n: &[f64], k_t: &[f64]) -> Result<()> {
        for t in 0..force_n.len() {
            let f = force_n[t];
            // Written so that NaN fails too.
            if !(f <= self.max_force_n[t] && f <= k_t[t] * MAX_DEFLECTION_M) {
                return Err(self.failure(k, t, f, f / k_t[t]));
            }
        }
        Ok(())
    }

    /// Tyre `t`'s most force on the road without damping ([`Guard::all_in_contact`]).
    #[inline(always)]
    pub(super) fn contact_limit(&self, t: usize) -> f64 {
        self.contact_limit_n[t]
    }

    /// Whether every undamped tyre's force `P` is on the road and passes
    /// [`Guard::check_in_contact`] (`0 < P ≤` its limit; NaN fails): one pass, the
    /// usual step's only check.
    #[inline]
    fn all_in_contact(&self, force_n: &[f64]) -> bool {
        force_n
            .iter()
            .zip(&self.contact_limit_n)
            .all(|(&f, &lim)| f > 0.0 && f <= lim)
    }

    #[cold]
    fn failure(&self, k: usize, t: usize, force_n: f64, deflection_m: f64) -> Error {
        let at = self.start_m + k as f64 * self.step_m;
        let tyre = &self.tyre_names[t];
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
            "the run blew up with the last axle at {at:.2} m: {why} (the road is too rough for this vehicle and speed)"
        ))
    }
}

/// The road under each wheel at step `k`, into `out`: a closure, or a
/// [`RoadInput`] read inline in the step loop (a closure's call was not).
pub(super) trait RoadAt {
    fn road_at(&self, k: usize, out: &mut [f64]);

    /// [`RoadAt::road_at`] for the steps `k..k + len`, one after another in `out`
    /// (`nw` wheels each).
    fn road_block(&self, k: usize, len: usize, nw: usize, out: &mut [f64]) {
        for (b, o) in out.chunks_exact_mut(nw).take(len).enumerate() {
            self.road_at(k + b, o);
        }
    }
}

impl<F: Fn(usize, &mut [f64])> RoadAt for F {
    #[inline(always)]
    fn road_at(&self, k: usize, out: &mut [f64]) {
        self(k, out)
    }
}

impl RoadAt for RoadInput<'_> {
    #[inline(always)]
    fn road_at(&self, k: usize, out: &mut [f64]) {
        self.at(k, out)
    }

    fn road_block(&self, k: usize, len: usize, _: usize, out: &mut [f64]) {
        self.block(k, len, out)
    }
}

/// Takes each step's data: a closure, or a type whose method is inline in the
/// step loop.
pub(super) trait StepSink {
    fn take(&mut self, data: StepData<'_>);

    /// A block of usual steps ([`super::blocks`]): each of them, in order.
    fn take_block(&mut self, steps: &super::blocks::BlockSteps<'_>)
    where
        Self: Sized,
    {
        super::blocks::take_each(self, steps);
    }
}

impl<F: FnMut(StepData<'_>)> StepSink for F {
    #[inline(always)]
    fn take(&mut self, data: StepData<'_>) {
        self(data)
    }
}

/// Working buffers of the step loop.
struct Work {
    z: Vec<f64>,
    /// The substeps' state, road and working space (kept between steps).
    rk4_x: Vec<f64>,
    rk4_ra: Vec<f64>,
    rk4_rb: Vec<f64>,
    rk4: crate::sim::dynamics::Rk4Work,
    /// Per wheel: where its road's kink is in this step (a fraction; NaN: none), and
    /// the sample's height there.
    kink_tau: Vec<f64>,
    kink_value: Vec<f64>,
    out: Vec<f64>,
    base: Vec<f64>,
    scratch: Vec<f64>,
    u0: Vec<f64>,
    u1: Vec<f64>,
    active: Vec<usize>,
    /// Every correction's index.
    all_cols: Vec<usize>,
    jac: Vec<f64>,
    rhs: Vec<f64>,
    tyre_f: Vec<f64>,
    tyre_d: Vec<f64>,
    /// Each tyre's `w`, then `ẇ`, at the step's end (for the sampler).
    motion: Vec<f64>,
    wheel_f: Vec<f64>,
    /// Geometry (MODEL.md 7.2), when it varies: `[Δn_b, Δl_b]` at the step's start
    /// and end, the inputs `u_g` there, and the substeps' values (empty: none).
    geo0: Vec<f64>,
    geo1: Vec<f64>,
    ug0: Vec<f64>,
    ug1: Vec<f64>,
    ugc: Vec<f64>,
    geo_a: Vec<f64>,
    geo_b: Vec<f64>,
    /// `[u_g0; u_g1]` and its product with `[H_g0 | H_g1]`.
    ugz: Vec<f64>,
    ugo: Vec<f64>,
    /// The exact steps with tyres off this run has used, by mask: looked up here
    /// before the simulator's shared store, whose lock would be taken every such
    /// step by every thread running the simulator.
    airborne: Vec<(u64, std::sync::Arc<super::discrete::Discrete>)>,
    /// Whether `u0` is known to be all zero (it stays so over usual steps), so the
    /// next step need not look.
    u0_zero: bool,
    /// The buffers of the runs of usual steps taken by blocks (made at the first).
    blocks: Option<Box<super::blocks::Blocks>>,
}

impl Work {
    /// [`Simulator::exact_step`] from `self.z` into `self.out`.
    #[inline(always)]
    fn exact_step(
        &mut self,
        sim: &Simulator,
        k: usize,
        kinks: Option<(&KinkPlan, &RoadInput<'_>)>,
    ) -> bool {
        sim.exact_step(
            k,
            kinks,
            &mut self.z,
            &mut self.out,
            &mut self.scratch,
            &mut self.kink_tau,
            &mut self.kink_value,
            &mut self.motion,
        )
    }

    /// The step's end for the sink: the wheel forces from the force rows of `out`
    /// (`from_out`: single tyres) or from `wheel_f`; `motion`: whether `self.motion`
    /// holds the step's `w`, `ẇ`; `on_road`: whether every tyre is known on the road.
    #[inline(always)]
    fn step_data(&self, lay: &Layout, from_out: bool, motion: bool, on_road: bool) -> StepData<'_> {
        let (nx, nw, fr) = (lay.nx, lay.nw, lay.force_row());
        StepData {
            wheel: if from_out {
                &self.out[fr..fr + lay.nt]
            } else {
                &self.wheel_f
            },
            state: &self.out[..nx],
            road: &self.z[nx + nw..nx + 2 * nw],
            kink_tau: &self.kink_tau,
            kink_value: &self.kink_value,
            motion: motion.then_some(&self.motion[..]),
            on_road,
        }
    }

    /// The step's end becomes the next one's start: the state from `out`, the road
    /// at the end as the road at the start (`nx` states, `nw` wheels).
    #[inline(always)]
    fn carry_over(&mut self, nx: usize, nw: usize) {
        let (state, road) = self.z.split_at_mut(nx);
        copy_short(state, &self.out[..nx]);
        let (r0, r1) = road.split_at_mut(nw);
        copy_short(r0, &r1[..nw]);
    }
}

impl Simulator {
    /// Integrate `steps` time steps from `x0` (road rate `rd0` under the wheels at the
    /// start, for the tyre dampers), with `road_at(k, out)` writing the road under
    /// each wheel at step `k`; hands each step's wheel forces to `sink` (steps
    /// 0..=steps in order) and returns the number of steps with a tyre off the ground.
    /// A run that blows up (see [`MAX_FORCE_RATIO`], [`MAX_DEFLECTION_M`]) is an error.
    pub fn integrate_into(
        &self,
        x0: &[f64],
        rd0: &[f64],
        steps: usize,
        road_at: impl Fn(usize, &mut [f64]),
        mut sink: impl FnMut(&[f64]),
    ) -> Result<usize> {
        self.integrate_guarded(
            x0,
            rd0,
            0,
            steps,
            &road_at,
            &mut |d: StepData<'_>| sink(d.wheel),
            &Guard::new(self, 0.0),
            None,
            None,
        )
    }

    /// [`Simulator::integrate_into`] from step `first` (the state `x0` at it, the
    /// road `road_at(first)`) to step `steps`, every index counted from the road's
    /// start (a run resumed from a linear response's state: [`super::restart`]).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn integrate_guarded(
        &self,
        x0: &[f64],
        rd0: &[f64],
        first: usize,
        steps: usize,
        road: &impl RoadAt,
        sink: &mut impl StepSink,
        guard: &Guard,
        kinks: Option<(&KinkPlan, &RoadInput<'_>)>,
        geo: Option<&GeoPath<'_>>,
    ) -> Result<usize> {
        let disc = &self.discrete;
        let d = &self.dynamics;
        let lay = disc.layout;
        let (nx, nw, nt, ne) = (lay.nx, lay.nw, lay.nt, lay.ne);
        let nu = lay.nu();
        let max_kinks = kinks.map_or(0, |(p, _)| p.max_kinks);
        let mut w = Work {
            z: vec![0.0; lay.cols + max_kinks],
            rk4_x: Vec::new(),
            rk4_ra: Vec::new(),
            rk4_rb: Vec::new(),
            rk4: Default::default(),
            kink_tau: vec![f64::NAN; nw],
            kink_value: vec![0.0; nw],
            out: vec![0.0; lay.rows],
            base: vec![0.0; lay.rows],
            scratch: vec![0.0; disc.scratch_len()],
            u0: vec![0.0; nu],
            u1: vec![0.0; nu],
            active: Vec::with_capacity(nu),
            all_cols: (0..nu).collect(),
            jac: vec![0.0; nu * nu],
            rhs: vec![0.0; nu],
            tyre_f: vec![0.0; nt],
            tyre_d: vec![0.0; nt],
            motion: vec![0.0; 2 * nt],
            wheel_f: vec![0.0; nw],
            geo0: Vec::new(),
            geo1: Vec::new(),
            ug0: Vec::new(),
            ug1: Vec::new(),
            ugc: Vec::new(),
            geo_a: Vec::new(),
            geo_b: Vec::new(),
            ugz: Vec::new(),
            ugo: Vec::new(),
            airborne: Vec::new(),
            u0_zero: false,
            blocks: None,
        };
        let ng = d.geo.n_inputs();
        let geo_cols: Vec<usize> = (0..ng).collect();
        if let Some(gp) = geo {
            w.geo0 = vec![0.0; gp.len()];
            w.geo1 = vec![0.0; gp.len()];
            w.geo_a = vec![0.0; gp.len()];
            w.geo_b = vec![0.0; gp.len()];
            w.ug0 = vec![0.0; ng];
            w.ug1 = vec![0.0; ng];
            w.ugc = vec![0.0; ng];
            gp.at(first, &mut w.geo0);
        }
        w.z[..nx].copy_from_slice(x0);
        w.z[nx + 2 * nw] = 1.0;
        // The start: forces by the tyre law, corrections of the nonlinear elements.
        let mut r0 = vec![0.0; nw];
        road.road_at(first, &mut r0);
        for t in 0..nt {
            let (delta, lin) = d.tyre_linear(t, x0, &r0, rd0);
            w.tyre_d[t] = delta;
            w.tyre_f[t] = Dynamics::tyre_law(delta, lin);
            w.u0[t] = w.tyre_f[t] - lin;
        }
        for e in 0..ne {
            let rate: f64 = (0..lay.n).map(|q| d.elem_jac[e][q] * x0[lay.n + q]).sum();
            w.u0[nt + e] = d.elem_law[e].force_and_slope(rate).0;
        }
        guard.check(first, &w.tyre_f, &w.tyre_d)?;
        wheel_sums(d, &w.tyre_f, &mut w.wheel_f);
        sink.take(StepData {
            wheel: &w.wheel_f,
            state: x0,
            road: &r0,
            kink_tau: &w.kink_tau,
            kink_value: &w.kink_value,
            motion: None,
            on_road: false,
        });
        let mut liftoff_steps = 0;
        // One tyre per wheel, in wheel order (single tyres): tyre forces are wheel forces.
        let singles = nt == nw && d.tyre_wheel.iter().enumerate().all(|(t, &w)| t == w);
        w.z[nx..nx + nw].copy_from_slice(&r0);
        // Steps with tyres off the ground and linear suspensions: while the same
        // tyres stay off, the vehicle is linear again (those tyres' forces are
        // exactly zero), so the step is that vehicle's exact step instead of RK4
        // substeps (MODEL.md 5's law, integrated exactly). Not with nonlinear
        // suspensions, a varying geometry or kinks inside the steps: their columns
        // would be needed per set too (tried for the kinks: the matrix exponentials
        // of a 3s3's or B-double's sets cost more than the RK4 steps they saved).
        // Not with damped tyres either: their force can vanish for part of a step
        // while the deflection stays positive (rebound), which only the substeps
        // see (tried: 3·10⁻⁵ of the static load off the substeps' forces).
        let airborne_ok = self.airborne_exact
            && ne == 0
            && lay.nd == 0
            && geo.is_none()
            && kinks.is_none()
            && nt <= 64;
        let mut off_mask = off_mask_of(&w.tyre_f);
        let mut seen: Vec<(u64, usize)> = Vec::new();
        let after = airborne_after(nx);
        // Runs of usual steps go through their own short loop ([`Simulator::usual_steps`]),
        // and so do runs of steps with every tyre on the road whose nonlinear
        // elements Newton's method solves, when they go by blocks.
        let runs_ok = lay.nd == 0 && geo.is_none();
        let solved_runs_ok = runs_ok && self.block_kind(kinks).is_some();
        let mut k = first;
        while k < steps {
            // Every tyre on the road, no tyre's correction carried (and for a
            // linear vehicle none at all).
            let run_starts = off_mask == 0
                && if ne == 0 {
                    runs_ok && w.u0_zero
                } else {
                    solved_runs_ok && (w.u0_zero || w.u0[..nt].iter().all(|&u| u == 0.0))
                };
            if run_starts {
                k = self.usual_steps(k, steps, &mut w, road, sink, guard, kinks, singles);
                if k == steps {
                    break;
                }
            }
            road.road_at(k + 1, &mut w.z[nx + nw..nx + 2 * nw]);
            let airborne = airborne_ok
                && off_mask != 0
                && seen_often(&mut seen, off_mask, after)
                && self.airborne_exact(&mut w, off_mask);
            let (moved, usual) = if airborne {
                liftoff_steps += 1;
                guard.check(k + 1, &w.tyre_f, &w.tyre_d)?;
                (false, false)
            } else {
                // A step that starts with tyres off and is not airborne throughout is
                // a switch: the RK4 substeps.
                let was_off = off_mask != 0;
                self.contact_step(
                    k,
                    &mut w,
                    kinks,
                    geo,
                    &geo_cols,
                    guard,
                    &mut liftoff_steps,
                    was_off,
                )?
            };
            let fr = lay.force_row();
            if !(usual && singles) {
                let forces = if usual {
                    &w.out[fr..fr + nt]
                } else {
                    &w.tyre_f[..]
                };
                wheel_sums(d, forces, &mut w.wheel_f);
            }
            // The step's own `w`, `ẇ` hold unless the state was changed after it.
            let motion = moved && usual && geo.is_none();
            sink.take(w.step_data(&lay, usual && singles, motion, usual));
            w.carry_over(nx, nw);
            if !usual {
                std::mem::swap(&mut w.u0, &mut w.u1);
            }
            w.u0_zero = usual;
            off_mask = if usual { 0 } else { off_mask_of(&w.tyre_f) };
            if geo.is_some() {
                std::mem::swap(&mut w.geo0, &mut w.geo1);
            }
            k += 1;
        }
        if w.z.iter().any(|v| !v.is_finite()) {
            return Err(Error::Numerical {
                reason: "the state became non-finite".into(),
            });
        }
        Ok(liftoff_steps)
    }

    /// Usual steps from step `k` (every tyre on the road, linear suspensions, no
    /// corrections, undamped tyres, the model's geometry) while they stay usual:
    /// the step loop's own numbers with few values live, so they stay in registers.
    /// With nonlinear elements (only by blocks), the steps the step loop would
    /// solve by Newton's method, every tyre on the road, their forces carried in
    /// `w.u0`. Returns the first step that is not usual (the step loop redoes it
    /// from the same `w.z`, to the same bits) or `steps`.
    #[allow(clippy::too_many_arguments)]
    #[inline(never)]
    fn usual_steps(
        &self,
        mut k: usize,
        steps: usize,
        w: &mut Work,
        road: &impl RoadAt,
        sink: &mut impl StepSink,
        guard: &Guard,
        kinks: Option<(&KinkPlan, &RoadInput<'_>)>,
        singles: bool,
    ) -> usize {
        if let Some(kind) = self.block_kind(kinks) {
            let fits = |b: &super::blocks::Blocks| b.kind() == kind;
            if !w.blocks.as_deref().is_some_and(fits) {
                w.blocks = Some(Box::new(self.new_blocks(kind, kinks.map(|(p, _)| p))));
            }
            let blk = w.blocks.as_deref_mut().expect("made above");
            let nt = self.discrete.layout.nt;
            let to = self.usual_blocks(
                k,
                steps,
                &mut w.z,
                &mut w.scratch,
                &mut w.u0[nt..],
                blk,
                road,
                sink,
                guard,
                kinks,
                singles,
            );
            // The nonlinear elements' forces carried on (none without them).
            w.u0_zero &= w.u0[nt..].iter().all(|&u| u == 0.0);
            return to;
        }
        let lay = self.discrete.layout;
        let (nx, nw, nt, fr) = (lay.nx, lay.nw, lay.nt, lay.force_row());
        while k < steps {
            road.road_at(k + 1, &mut w.z[nx + nw..nx + 2 * nw]);
            let moved = w.exact_step(self, k, kinks);
            if !guard.all_in_contact(&w.out[fr..fr + nt]) {
                return k;
            }
            if !singles {
                wheel_sums(&self.dynamics, &w.out[fr..fr + nt], &mut w.wheel_f);
            }
            sink.take(w.step_data(&lay, singles, moved, true));
            w.carry_over(nx, nw);
            k += 1;
        }
        k
    }

    /// One step from `w.z` by the in-contact exact step: the usual one (every tyre
    /// on the road, linear suspensions), or corrected by [`Simulator::nonlinear_step`].
    /// Returns (whether `w.motion` holds the tyres' `w`, `ẇ`; whether it was usual).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn contact_step(
        &self,
        k: usize,
        w: &mut Work,
        kinks: Option<(&KinkPlan, &RoadInput<'_>)>,
        geo: Option<&GeoPath<'_>>,
        geo_cols: &[usize],
        guard: &Guard,
        liftoff_steps: &mut usize,
        was_off: bool,
    ) -> Result<(bool, bool)> {
        let disc = &self.discrete;
        let d = &self.dynamics;
        let lay = disc.layout;
        let (nt, ne) = (lay.nt, lay.ne);
        let moved = w.exact_step(self, k, kinks);
        let carried = !w.u0_zero && w.u0.iter().any(|&u| u != 0.0);
        if carried {
            Discrete::add_correction(&disc.h0, lay.rows, &w.all_cols, &w.u0, &mut w.out);
        }
        if let Some(gp) = geo {
            gp.at(k + 1, &mut w.geo1);
            self.add_geometry(w, geo_cols);
        }
        let fr = lay.force_row();
        // The usual step: linear suspensions, every tyre on the road before and
        // after. The forces are the step's own rows.
        // Without deflection rows `δ = P/k_t`, so `P > 0` is contact.
        // Undamped tyres all on the road and within the guard: the usual case, one
        // pass (not looked at where the step cannot be usual).
        let may_be_usual = !carried && !was_off && ne == 0;
        let checked = may_be_usual && lay.nd == 0 && guard.all_in_contact(&w.out[fr..fr + nt]);
        let usual = may_be_usual
            && (checked
                || if lay.nd == 0 {
                    w.out[fr..fr + nt].iter().all(|&p| p > 0.0)
                } else {
                    (0..nt).all(|t| w.out[fr + t] > 0.0 && w.out[lay.deflection_row() + t] > 0.0)
                });
        if usual {
            if lay.nd == 0 {
                if !checked {
                    guard.check_in_contact(k + 1, &w.out[fr..fr + nt], &d.tyre_k)?;
                }
            } else {
                for t in 0..nt {
                    w.tyre_d[t] = lay.deflection(&w.out, t, d.tyre_k[t]);
                }
                guard.check(k + 1, &w.out[fr..fr + nt], &w.tyre_d)?;
            }
        } else {
            self.nonlinear_step(w, liftoff_steps, was_off);
            guard.check(k + 1, &w.tyre_f, &w.tyre_d)?;
        }
        Ok((moved, usual))
    }

    /// The step from `w.z` of the vehicle with the tyres of `mask` off the ground
    /// ([`Simulator::airborne_step`]), if at its end exactly those tyres are off
    /// (else `false`, and the step is taken the usual way). Leaves the forces and
    /// deflections in `w.tyre_f`, `w.tyre_d`, no corrections.
    fn airborne_exact(&self, w: &mut Work, mask: u64) -> bool {
        // Borrowed from the run's list, not cloned: an `Arc`'s count is shared by
        // every thread running the simulator.
        let i = match w.airborne.iter().position(|(m, _)| *m == mask) {
            Some(i) => i,
            None => {
                w.airborne.push((mask, self.airborne_step(mask)));
                w.airborne.len() - 1
            }
        };
        let d = &self.dynamics;
        let lay = self.discrete.layout;
        let (nx, nw, fr) = (lay.nx, lay.nw, lay.force_row());
        let step = &w.airborne[i].1;
        let used = lay.cols;
        (step.skernel)(
            &step.gs,
            step.layout.srows,
            &w.z[..used],
            &mut w.out,
            &mut w.scratch,
        );
        let h_s = self.discrete.h_s;
        for t in 0..lay.nt {
            let (wt, wdt) = d.tyre_motion(t, &w.out);
            let wheel = d.tyre_wheel[t];
            let (r0, r1) = (w.z[nx + wheel], w.z[nx + nw + wheel]);
            let delta = r1 - wt;
            let lin = d.tyre_k[t] * delta + d.tyre_c[t] * ((r1 - r0) / h_s - wdt);
            let law = Dynamics::tyre_law(delta, lin);
            if (mask >> t & 1 == 1) != (law == 0.0) {
                return false;
            }
            w.out[fr + t] = lin;
            if lay.nd > 0 {
                w.out[lay.deflection_row() + t] = delta;
            }
            w.tyre_f[t] = law;
            w.tyre_d[t] = delta;
        }
        w.u1.fill(0.0);
        true
    }

    /// Add the geometry inputs (MODEL.md 7.2) held linear over the step to `w.out`:
    /// at the start from the start state, at the end from the predicted state, then
    /// once more for the state-dependent products from the corrected state.
    fn add_geometry(&self, w: &mut Work, cols: &[usize]) {
        let disc = &self.discrete;
        let (rows, nx) = (disc.layout.rows, disc.layout.nx);
        let gi = &self.dynamics.geo;
        let ng = cols.len();
        w.ugz.resize(2 * ng, 0.0);
        w.ugo.resize(rows, 0.0);
        gi.inputs(&w.z[..nx], &w.geo0, &mut w.ugz[..ng]);
        gi.inputs(&w.out[..nx], &w.geo1, &mut w.ugz[ng..]);
        w.ug1.copy_from_slice(&w.ugz[ng..]);
        // `[H_g0 | H_g1]·[u_g0; u_g1]` in one kernel call.
        (disc.kernel)(&disc.hg, rows, &w.ugz, &mut w.ugo, &mut w.scratch);
        for (o, v) in w.out.iter_mut().zip(&w.ugo) {
            *o += v;
        }
        let nb2 = w.geo1.len();
        gi.products_into(&w.out[..nx], &w.geo1, &mut w.ugc[nb2..]);
        for p in nb2..cols.len() {
            w.ugc[p] -= w.ug1[p];
        }
        // Only the products change with the state (the bodies' own columns, the
        // first `nb2`, are exact already).
        Discrete::add_correction(&disc.hg1, rows, &cols[nb2..], &w.ugc, &mut w.out);
    }

    /// A step that is not the usual one: a tyre off the ground (RK4 substeps), or
    /// friction and damper asymmetry (Newton), from the linear prediction in `w.out`
    /// (`was_off`: a tyre was off the ground at the step's start); leaves the tyre
    /// forces and deflections in `w.tyre_f`, `w.tyre_d`.
    fn nonlinear_step(&self, w: &mut Work, liftoff_steps: &mut usize, was_off: bool) {
        let disc = &self.discrete;
        let lay = disc.layout;
        let (nt, ne, nu) = (lay.nt, lay.ne, lay.nu());
        let fr = lay.force_row();
        let k_t = &self.dynamics.tyre_k;
        let delta = |out: &[f64], t: usize| lay.deflection(out, t, k_t[t]);
        // A tyre that is, or would go, off the ground: the step is redone with the
        // whole nonlinear model by RK4 substeps (a contact switching within the step
        // is not smooth enough for the held corrections; as before the general
        // model, so the paper's truck gives the same numbers).
        let off = was_off
            || (0..nt).any(|t| w.u0[t] != 0.0 || w.out[fr + t] <= 0.0 || delta(&w.out, t) <= 0.0);
        w.u1.fill(0.0);
        if off {
            self.fallback_step(w);
        } else if ne > 0 {
            // Friction and damper asymmetry, every tyre on the road: their forces
            // at the step's end by Newton's method; a tyre the corrections lift
            // off sends the step to the substeps too.
            w.active.clear();
            w.active.extend(nt..nu);
            w.base.copy_from_slice(&w.out);
            let (rr, ne) = (lay.rate_row(), lay.ne);
            let settled = self.solve_corrections(
                &w.base[rr..rr + ne],
                &w.u0[nt..],
                &mut w.u1[nt..],
                &mut w.jac,
                &mut w.rhs,
            );
            if settled {
                w.out.copy_from_slice(&w.base);
                Discrete::add_correction(&disc.h1, lay.rows, &w.active, &w.u1, &mut w.out);
            }
            if !settled || (0..nt).any(|t| w.out[fr + t] <= 0.0 || delta(&w.out, t) <= 0.0) {
                self.fallback_step(w);
            }
        }
        let mut lifted = false;
        for t in 0..nt {
            w.tyre_d[t] = delta(&w.out, t);
            // The law itself (at convergence `P + u` is this, up to rounding).
            w.tyre_f[t] = Dynamics::tyre_law(w.tyre_d[t], w.out[fr + t]);
            lifted |= w.u1[t] != 0.0 || w.u0[t] != 0.0 || off;
        }
        *liftoff_steps += usize::from(lifted);
    }

    /// Solve the corrections `u` of the nonlinear elements at the end of the step
    /// by Newton's method, from `u0` (those at its start): `u = g(y(u))`, with the
    /// elements' rates `y = base + H₁·u` (`base`: the rates without them) and `g`
    /// each element's force law of its rate. `false` if it does not settle. The
    /// usual counts of elements get their own copy of the loop, compiled for that
    /// count (unrolled, no bounds checks; the same operations). `jac`, `rhs`:
    /// working space.
    pub(super) fn solve_corrections(
        &self,
        base: &[f64],
        u0: &[f64],
        u: &mut [f64],
        jac: &mut [f64],
        rhs: &mut [f64],
    ) -> bool {
        match base.len() {
            1 => self.newton(base, u0, u, jac, rhs, 1),
            2 => self.newton(base, u0, u, jac, rhs, 2),
            4 => self.newton(base, u0, u, jac, rhs, 4),
            6 => self.newton(base, u0, u, jac, rhs, 6),
            8 => self.newton(base, u0, u, jac, rhs, 8),
            12 => self.newton(base, u0, u, jac, rhs, 12),
            18 => self.newton(base, u0, u, jac, rhs, 18),
            na => self.newton(base, u0, u, jac, rhs, na),
        }
    }

    /// [`Simulator::solve_corrections`] for `na` elements.
    #[inline(always)]
    fn newton(
        &self,
        base: &[f64],
        u0: &[f64],
        u: &mut [f64],
        jac: &mut [f64],
        rhs: &mut [f64],
        na: usize,
    ) -> bool {
        let (base, u0, u) = (&base[..na], &u0[..na], &mut u[..na]);
        let h = &self.discrete.h1_rates[..na * na];
        let jac = &mut jac[..na * na];
        let rhs = &mut rhs[..na];
        let laws = &self.dynamics.elem_law[..na];
        // Start from the forces at the step's start.
        u.copy_from_slice(u0);
        let mut last = f64::INFINITY;
        for iter in 0..MAX_NEWTON_ITERATIONS {
            let mut scale = 1.0f64;
            for a in 0..na {
                // Residual and the row of the Jacobian `I − g'·H₁[rate, active]`.
                let h_a = &h[a * na..(a + 1) * na];
                let mut rate = base[a];
                for b in 0..na {
                    rate += h_a[b] * u[b];
                }
                let (g, slope) = laws[a].force_and_slope(rate);
                rhs[a] = g - u[a];
                scale = scale.max(u[a].abs());
                for b in 0..na {
                    let id = if a == b { 1.0 } else { 0.0 };
                    jac[a * na + b] = id - slope * h_a[b];
                }
            }
            if solve_dense(jac, rhs, na).is_none() {
                return false;
            }
            // Past a few iterations a kink (a damper's asymmetry) may make full steps
            // cycle: halve them.
            let damping = if iter < 30 { 1.0 } else { 0.5 };
            let mut biggest = 0.0f64;
            for a in 0..na {
                let du = damping * rhs[a];
                u[a] += du;
                biggest = biggest.max(du.abs());
            }
            if !biggest.is_finite() {
                return false;
            }
            // Settled when the correction just made, or the error it leaves, is
            // within the tolerance. The error left is estimated from the rate the
            // corrections shrink at, `θ = |Δu_k|/|Δu_{k−1}|`, as `θ/(1 − θ)·|Δu_k|`
            // (Hairer & Wanner, Solving ODEs II, IV.8): right while the iteration
            // contracts at a steady rate, and high for Newton's quadratic
            // convergence, so the last iteration, which would only confirm, is
            // not taken.
            let tol = NEWTON_TOL_N + NEWTON_TOL_REL * scale;
            // (No rate before the second correction: `last` is infinite, `θ` zero.)
            let theta = biggest / last;
            if biggest <= tol || (iter > 0 && theta < 1.0 && theta / (1.0 - theta) * biggest <= tol)
            {
                return true;
            }
            last = biggest;
        }
        false
    }

    /// One step of the full nonlinear model by RK4 on [`Simulator::fallback_substeps`]
    /// substeps from the state in `w.z` over the road in `w.z` (start and end), writing
    /// the state, the tyres' linear forces and deflections into `w.out` and the
    /// corrections at the step's end into `w.u1`, as a solved step would.
    fn fallback_step(&self, w: &mut Work) {
        let d = &self.dynamics;
        let lay = self.discrete.layout;
        let (n, nx, nw, nt) = (lay.n, lay.nx, lay.nw, lay.nt);
        let r0 = &w.z[nx..nx + nw];
        let r1 = &w.z[nx + nw..nx + 2 * nw];
        let subs = self.fallback_substeps;
        let h = self.discrete.h_s / subs as f64;
        let mut x = std::mem::take(&mut w.rk4_x);
        x.clear();
        x.extend_from_slice(&w.z[..nx]);
        let (tau, kv) = (&w.kink_tau, &w.kink_value);
        let at = |f: f64, out: &mut Vec<f64>| {
            out.clear();
            out.extend((0..nw).map(|i| road_between(r0[i], r1[i], tau[i], kv[i], f)));
        };
        let (mut ra, mut rb) = (std::mem::take(&mut w.rk4_ra), std::mem::take(&mut w.rk4_rb));
        at(0.0, &mut ra);
        let geo_on = !w.geo0.is_empty();
        for s in 0..subs {
            at((s + 1) as f64 / subs as f64, &mut rb);
            if geo_on {
                // The geometry changes linear over the step, as in the exact step.
                let (fa, fb) = (s as f64 / subs as f64, (s + 1) as f64 / subs as f64);
                for i in 0..w.geo0.len() {
                    let (g0, g1) = (w.geo0[i], w.geo1[i]);
                    w.geo_a[i] = g0 + fa * (g1 - g0);
                    w.geo_b[i] = g0 + fb * (g1 - g0);
                }
                d.rk4_step_geo_into(&mut x, &ra, &rb, Some((&w.geo_a, &w.geo_b)), h, &mut w.rk4);
            } else {
                d.rk4_step_into(&mut x, &ra, &rb, h, &mut w.rk4);
            }
            std::mem::swap(&mut ra, &mut rb);
        }
        w.rk4_ra = ra;
        w.rk4_rb = rb;
        // The tyre dampers see the last road segment's slope.
        let rd: Vec<f64> = (0..nw)
            .map(|i| {
                if tau[i].is_nan() {
                    (r1[i] - r0[i]) / self.discrete.h_s
                } else {
                    (r1[i] - kv[i]) / ((1.0 - tau[i]) * self.discrete.h_s)
                }
            })
            .collect();
        w.out[..nx].copy_from_slice(&x);
        w.u1.fill(0.0);
        for t in 0..nt {
            let (delta, lin) = d.tyre_linear(t, &x, r1, &rd);
            w.out[lay.force_row() + t] = lin;
            if lay.nd > 0 {
                w.out[lay.deflection_row() + t] = delta;
            }
            w.u1[t] = Dynamics::tyre_law(delta, lin) - lin;
        }
        for (e, jac) in d.elem_jac.iter().enumerate() {
            let rate: f64 = (0..n).map(|q| jac[q] * x[n + q]).sum();
            w.out[lay.rate_row() + e] = rate;
            w.u1[nt + e] = d.elem_law[e].force_and_slope(rate).0;
        }
        w.rk4_x = x;
    }
}

/// The road a fraction `f` into a step from `r0` to `r1`: linear, or with a kink at
/// `tau` (NaN: none) where it passes a sample of height `kink`.
#[inline]
pub(super) fn road_between(r0: f64, r1: f64, tau: f64, kink: f64, f: f64) -> f64 {
    if tau.is_nan() {
        r0 + f * (r1 - r0)
    } else if f <= tau {
        r0 + (kink - r0) * f / tau
    } else {
        kink + (r1 - kink) * (f - tau) / (1.0 - tau)
    }
}

/// [`road_between`] without a branch: each case computed as it computes it, then
/// the one that holds picked, so that a loop over many steps vectorizes (the
/// same bits, tested; two divisions per value, where `road_between` takes at most
/// one).
#[inline(always)]
pub(super) fn road_between_all(r0: f64, r1: f64, tau: f64, kink: f64, f: f64) -> f64 {
    let chord = r0 + f * (r1 - r0);
    let before = r0 + (kink - r0) * f / tau;
    let after = kink + (r1 - kink) * (f - tau) / (1.0 - tau);
    if tau.is_nan() {
        chord
    } else if f <= tau {
        before
    } else {
        after
    }
}

impl Simulator {
    /// The exact step `k → k + 1` with the road of both ends in `z`: the base step,
    /// or, where a wheel's road has a kink inside the step (`kinks`), its phase's
    /// step with the kinks' heights appended to `z` (`tau`, `value` per wheel, NaN
    /// where none). Returns whether it left each tyre's `w`, `ẇ` in `motion` (when
    /// the outputs were computed from the state, [`Discrete::outputs_from_state`]).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(super) fn exact_step(
        &self,
        k: usize,
        kinks: Option<(&KinkPlan, &RoadInput<'_>)>,
        z: &mut [f64],
        out: &mut [f64],
        scratch: &mut [f64],
        tau: &mut [f64],
        value: &mut [f64],
        motion: &mut [f64],
    ) -> bool {
        let disc = &self.discrete;
        let lay = disc.layout;
        let cols = lay.cols;
        let (mut g, mut gs) = (&disc.g, &disc.gs);
        let mut used = cols;
        let mut halves = disc.mirror_step.as_ref();
        if let Some(phase) = set_kinks(k, kinks, cols, z, tau, value) {
            (g, gs) = (&phase.g, &phase.gs);
            used = phase.cols;
            halves = phase.mirror.as_ref();
        }
        match (&disc.mirror, halves) {
            (Some(mirror), Some(st)) => mirror.apply(st, &z[..used], out, scratch),
            _ if !disc.split => (disc.kernel)(g, lay.rows, &z[..used], out, scratch),
            _ => (disc.skernel)(gs, lay.srows, &z[..used], out, scratch),
        }
        if !disc.split {
            return false;
        }
        // The outputs from the state rows.
        let (nx, nw) = (lay.nx, lay.nw);
        let (r0, r1) = z[nx..nx + 2 * nw].split_at(nw);
        disc.outputs_from_state(&self.dynamics, out, r0, r1, tau, value, motion);
        true
    }
}

/// Where the roads of step `k` have kinks (`kinks`): their samples' heights into
/// `z` after the `cols` base columns, their fractions into `tau` (NaN elsewhere)
/// and heights into `value`; the step's phase when it has kinks.
#[inline(always)]
fn set_kinks<'p>(
    k: usize,
    kinks: Option<(&'p KinkPlan, &RoadInput<'_>)>,
    cols: usize,
    z: &mut [f64],
    tau: &mut [f64],
    value: &mut [f64],
) -> Option<&'p super::kinks::Phase> {
    let (plan, road) = kinks?;
    let phase = &plan.phases[k % plan.m];
    tau.fill(f64::NAN);
    if phase.wheels.is_empty() {
        return None;
    }
    for (c, (&wheel, &t)) in phase.wheels.iter().zip(&phase.tau).enumerate() {
        let v = road.next_sample(k, wheel);
        z[cols + c] = v;
        tau[wheel] = t;
        value[wheel] = v;
    }
    Some(phase)
}

/// The tyres whose force is zero (off the ground), as a bit mask (tyres past 64
/// never count: such vehicles take no airborne steps).
fn off_mask_of(tyre_f: &[f64]) -> u64 {
    tyre_f
        .iter()
        .take(64)
        .enumerate()
        .filter(|(_, f)| **f <= 0.0)
        .fold(0, |m, (t, _)| m | 1 << t)
}

/// Steps with the same tyres off the ground a run of a vehicle of `nx` states
/// takes by RK4 before it takes them exactly ([`Simulator::airborne_step`]):
/// building one costs a matrix exponential, `∝ nx³`, against a few RK4 steps for
/// the paper's truck (16 states: one). Counted per run, so the numbers do not
/// depend on other runs.
fn airborne_after(nx: usize) -> usize {
    (nx as f64 / 16.0).powi(3).ceil() as usize
}

/// Count one more step with the tyres of `mask` off; whether it is past `after`.
fn seen_often(seen: &mut Vec<(u64, usize)>, mask: u64, after: usize) -> bool {
    match seen.iter_mut().find(|(m, _)| *m == mask) {
        Some((_, n)) => {
            *n += 1;
            *n > after
        }
        None => {
            seen.push((mask, 1));
            1 > after
        }
    }
}

/// `dst.copy_from_slice(src)` for the few values of a state or a road, in moves of
/// four inline (a call to `memcpy` per copy was a twentieth of a 4x2's run).
#[inline(always)]
pub(super) fn copy_short(dst: &mut [f64], src: &[f64]) {
    assert_eq!(dst.len(), src.len());
    let mut d = dst.chunks_exact_mut(4);
    let mut s = src.chunks_exact(4);
    for (a, b) in (&mut d).zip(&mut s) {
        let b: &[f64; 4] = b.try_into().unwrap();
        a.copy_from_slice(b);
    }
    for (a, b) in d.into_remainder().iter_mut().zip(s.remainder()) {
        *a = *b;
    }
}

/// Sum each wheel's tyres, in tyre order from 0 (the same sums as adding each
/// tyre into its wheel, without a chain of stores into one wheel per dual).
#[inline]
pub(super) fn wheel_sums(d: &Dynamics, tyre_f: &[f64], wheel_f: &mut [f64]) {
    for (total, tyres) in wheel_f.iter_mut().zip(&d.wheel_tyres) {
        *total = tyres.iter().fold(0.0, |s, &t| s + tyre_f[t]);
    }
}

/// Solve `a·x = b` in place (`b` becomes `x`), Gaussian elimination with partial
/// pivoting; `None` if singular. Inline, so that a call with a constant `n`
/// compiles to that size's own code.
#[inline(always)]
fn solve_dense(a: &mut [f64], b: &mut [f64], n: usize) -> Option<()> {
    for col in 0..n {
        let piv =
            (col..n).max_by(|&i, &j| a[i * n + col].abs().total_cmp(&a[j * n + col].abs()))?;
        if a[piv * n + col].abs() < 1e-300 || !a[piv * n + col].is_finite() {
            return None;
        }
        if piv != col {
            for j in 0..n {
                a.swap(piv * n + j, col * n + j);
            }
            b.swap(piv, col);
        }
        let p = a[col * n + col];
        for i in col + 1..n {
            let f = a[i * n + col] / p;
            if f == 0.0 {
                continue;
            }
            for j in col..n {
                a[i * n + j] -= f * a[col * n + j];
            }
            b[i] -= f * b[col];
        }
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for j in i + 1..n {
            s -= a[i * n + j] * b[j];
        }
        b[i] = s / a[i * n + i];
    }
    Some(())
}

#[cfg(test)]
mod road_between_tests {
    use super::{road_between, road_between_all};

    /// The branch-free form gives `road_between`'s bits: no kink, the kink before
    /// and after the point, on it, at the step's ends.
    #[test]
    fn both_forms_give_the_same_bits() {
        let taus = [f64::NAN, 1e-9, 0.1, 0.37, 0.5, 0.999, 1.0 - 1e-9];
        let fs = [0.0, 1e-12, 0.1, 0.37, 0.5, 0.73, 0.999, 1.0];
        for (i, &tau) in taus.iter().enumerate() {
            for &f in &fs {
                let (r0, r1, kink) = (0.013 * i as f64 - 0.02, -0.0071, 0.0044);
                let (a, b) = (
                    road_between(r0, r1, tau, kink, f),
                    road_between_all(r0, r1, tau, kink, f),
                );
                assert_eq!(a.to_bits(), b.to_bits(), "tau {tau}, f {f}");
            }
        }
    }
}
