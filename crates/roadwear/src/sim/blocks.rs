//! Runs of usual steps (every tyre on the road, linear suspensions) taken a block
//! of steps at a time: first the state steps one after another, each product
//! reading its input where the one before wrote it; then, for the whole block,
//! each tyre's motion and force, the guard, the wheel sums and the stations, in
//! loops over the steps.
//!
//! Why: step by step, a dozen short loops over the tyres and wheels (outputs,
//! guard, sums, the sampler's copies and interpolation) ran between two products,
//! and the copies into and out of the mirror's halves around each; for a
//! `tractor-semitrailer-3s3` they were more than half of a run. The outputs are
//! the same expressions as the step loop's, in the same order. The products are
//! the mirror's halves of the state rows wherever the vehicle is its own mirror
//! image: where the step loop takes them too (a 3s3, a B-double) the bits are
//! its own; where it takes a dense product (a 4x2, whose halves do not pay for
//! their copies step by step) the numbers agree to the halves' round-off, 10⁻¹⁴
//! relative (tested, both).
//!
//! A step whose tyre leaves the road (or fails the guard) ends the block there:
//! the steps before it go to the sink, and the step loop redoes that step from
//! the state before it, as it does after the step-by-step run.
//!
//! Steps with friction or asymmetric dampers and every tyre on the road go by
//! blocks too ([`Kind::Dense`]): each step's elements are solved by the step
//! loop's Newton's method right after its product, the corrections added as the
//! step loop adds them (the same bits, tested), and only the outputs wait for
//! the block's end. For a `rigid-6x4` with friction the step loop's outputs and
//! stations were a third of a run.

use super::Simulator;
use super::discrete::Discrete;
use super::dynamics::Dynamics;
use super::integrate::{Guard, RoadAt, StepSink, copy_short};
use super::kinks::{KinkPlan, Phase};
use super::mirror::Mirror;
use super::road_input::RoadInput;
use super::sampler::StepData;

/// Steps per block: the block's inputs and outputs stay in the first cache
/// levels beside the step matrices.
pub(super) const BLOCK_STEPS: usize = 64;

/// Values per wheel of the road at the block's step ends (its start, then each step's end).
const ENDS: usize = BLOCK_STEPS + 1;

/// Whether this CPU runs AVX2: the blocks' loops over their steps are compiled
/// for it too (multiplications, additions and comparisons only, no fused
/// multiply–add: the same bits as the baseline code; `ROADWEAR_BASELINE_SIMD`
/// forces the baseline).
pub(super) fn avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        static AVX2: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
        *AVX2.get_or_init(|| {
            std::env::var_os("ROADWEAR_BASELINE_SIMD").is_none()
                && std::arch::is_x86_feature_detected!("avx2")
        })
    }
    #[cfg(not(target_arch = "x86_64"))]
    false
}

/// How a block's state steps are taken (as [`Simulator::exact_step`] takes them).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Kind {
    /// By the mirror's halves (every step of the run: the base step and every
    /// phase with kinks), the state rows only.
    Mirror,
    /// By the dense matrix's state rows (the forces from the state).
    Dense,
}

/// A tyre's `w = v₀·q[i₀] + v₁·q[i₁]` and `ẇ` as [`super::discrete::Discrete`]'s
/// flat tyre row has them, over the block's columns of the coordinates it sees
/// (indices into [`Blocks::coords`]).
#[derive(Debug, Clone)]
struct Motion {
    q: [usize; 2],
    qd: [usize; 2],
    v: [f64; 2],
}

/// The buffers of a run's blocks (made at its first block, kept for the rest).
pub(super) struct Blocks {
    kind: Kind,
    /// The next block's steps: after a block cut short by a step that was not
    /// usual, one, then twice as many each block (a rough road's blocks do not
    /// step far past the lift-offs they stop at).
    next_len: usize,
    /// Values per slot: slot `b` is step `b`'s input `[state; road; 1; kinks]`
    /// (for [`Kind::Mirror`]: the sum half's, then from `half_d` the difference
    /// half's), and step `b − 1`'s output state.
    stride: usize,
    half_d: usize,
    slots: Vec<f64>,
    /// The kink heights carried from step to step, as `z`'s tail is, and as they
    /// were at the block's start.
    kinks: Vec<f64>,
    kinks_start: Vec<f64>,
    /// Per step end `e` (0: the block's start), the road under each wheel.
    road: Vec<f64>,
    /// The same per wheel ([`ENDS`] each), and per wheel and step its kink
    /// (fraction, NaN: none) and height.
    road_t: Vec<f64>,
    tau: Vec<f64>,
    kink_value: Vec<f64>,
    /// Whether some step of the block has a kink.
    kinked: bool,
    /// The slot places of the coordinates the tyres see, and per coordinate its
    /// values at the block's step ends.
    coords: Vec<usize>,
    columns: Vec<f64>,
    /// Per tyre, per step: `w`, `ẇ`, the linear force.
    w: Vec<f64>,
    wd: Vec<f64>,
    force: Vec<f64>,
    /// Per wheel, per step: the wheel force.
    wheel: Vec<f64>,
    motion: Vec<Motion>,
    /// Each original state coordinate's place in a slot.
    state_at: Vec<usize>,
    /// With nonlinear elements (friction, damper asymmetry; [`Kind::Dense`] only):
    /// their forces at the block's start and each step's end, and Newton's
    /// working space.
    solved: Solved,
}

/// A block's nonlinear elements, solved at each step's end as the step loop
/// solves them ([`Simulator::solve_corrections`]; empty for a linear vehicle).
struct Solved {
    /// Per step end `e` (0: the block's start), each element's force.
    u: Vec<f64>,
    /// Per tyre its force at the step's end, then per element its rate: the step
    /// loop's output rows, before and after the corrections.
    outs: Vec<f64>,
    jac: Vec<f64>,
    rhs: Vec<f64>,
}

impl Blocks {
    /// How its steps are taken.
    pub(super) fn kind(&self) -> Kind {
        self.kind
    }
}

/// The steps of one block as a sink reads them.
pub(super) struct BlockSteps<'a> {
    /// Steps in the block.
    pub(super) len: usize,
    blocks: &'a Blocks,
    nt: usize,
    nw: usize,
}

impl BlockSteps<'_> {
    /// Wheel `wheel`'s force at the end of step `b`.
    #[inline(always)]
    pub(super) fn wheel(&self, wheel: usize, b: usize) -> f64 {
        self.blocks.wheel[wheel * BLOCK_STEPS + b]
    }

    /// Wheel `wheel`'s force at the end of each step.
    #[inline(always)]
    pub(super) fn wheel_forces(&self, wheel: usize) -> &[f64] {
        &self.blocks.wheel[wheel * BLOCK_STEPS..wheel * BLOCK_STEPS + self.len]
    }

    /// Tyre `t`'s `w` and `ẇ` at the end of each step.
    #[inline(always)]
    pub(super) fn tyre_motion(&self, t: usize) -> (&[f64], &[f64]) {
        let r = t * BLOCK_STEPS..t * BLOCK_STEPS + self.len;
        (&self.blocks.w[r.clone()], &self.blocks.wd[r])
    }

    /// The road under `wheel` at the block's start and each step's end.
    #[inline(always)]
    pub(super) fn road_ends(&self, wheel: usize) -> &[f64] {
        &self.blocks.road_t[wheel * ENDS..wheel * ENDS + self.len + 1]
    }

    /// `wheel`'s kink in each step (fraction, NaN: none; and its height), or
    /// `None` when no step of the block has a kink.
    #[inline(always)]
    pub(super) fn kinks(&self, wheel: usize) -> Option<(&[f64], &[f64])> {
        let r = wheel * BLOCK_STEPS..wheel * BLOCK_STEPS + self.len;
        let blk = self.blocks;
        blk.kinked
            .then(|| (&blk.tau[r.clone()], &blk.kink_value[r]))
    }

    /// Step `b` as the step loop hands it over.
    pub(super) fn step_data<'s>(&'s self, b: usize, buf: &'s mut [Vec<f64>; 6]) -> StepData<'s> {
        let blk = self.blocks;
        let slot = &blk.slots[(b + 1) * blk.stride..(b + 2) * blk.stride];
        let [state, wheel, motion, road, tau, value] = buf;
        state.clear();
        state.extend(blk.state_at.iter().map(|&i| slot[i]));
        wheel.clear();
        wheel.extend((0..self.nw).map(|w| self.wheel(w, b)));
        motion.clear();
        motion.extend((0..self.nt).map(|t| self.tyre_motion(t).0[b]));
        motion.extend((0..self.nt).map(|t| self.tyre_motion(t).1[b]));
        road.clear();
        road.extend((0..self.nw).map(|w| self.road_ends(w)[b + 1]));
        tau.clear();
        tau.extend((0..self.nw).map(|w| blk.tau[w * BLOCK_STEPS + b]));
        value.clear();
        value.extend((0..self.nw).map(|w| blk.kink_value[w * BLOCK_STEPS + b]));
        StepData {
            wheel,
            state,
            road,
            kink_tau: tau,
            kink_value: value,
            motion: Some(motion),
            on_road: true,
        }
    }
}

/// Hand every step of `steps` to `sink` one at a time (a sink without a block
/// method of its own).
pub(super) fn take_each(sink: &mut impl StepSink, steps: &BlockSteps<'_>) {
    let mut buf: [Vec<f64>; 6] = Default::default();
    for b in 0..steps.len {
        sink.take(steps.step_data(b, &mut buf));
    }
}

impl Simulator {
    /// How this run's usual steps (and its solved ones, with nonlinear elements:
    /// no mirror, so dense) go by blocks, if they can: the step loop's products
    /// for every step (the base one and every phase with kinks) are all the
    /// mirror's halves or all dense, and the outputs are the ones the blocks
    /// compute (undamped tyres whose rows the flat form holds where they come
    /// from the state).
    pub(super) fn block_kind(&self, kinks: Option<(&KinkPlan, &RoadInput<'_>)>) -> Option<Kind> {
        if !self.blocks {
            return None;
        }
        let disc = &self.discrete;
        let lay = disc.layout;
        if lay.nd > 0 {
            return None;
        }
        let phases: Vec<&Phase> = kinks.map_or(Vec::new(), |(p, _)| {
            p.phases.iter().filter(|ph| !ph.wheels.is_empty()).collect()
        });
        // The halves wherever the vehicle is its own mirror image (for a step
        // whose product the step loop takes dense, the same numbers to the
        // rounding of the parts between them: round-off, [`super::mirror`]).
        if disc.mirror.is_some()
            && lay.ne == 0
            && disc.block_halves.is_some()
            && phases.iter().all(|ph| ph.block_halves.is_some())
            && disc.has_tyre_rows()
        {
            return Some(Kind::Mirror);
        }
        // A step whose product gives the tyre forces too (a 4x2's without its
        // halves) is short enough that the step loop's own work is most of it: by
        // blocks it ran 13 % slower (2026-12-24, Zen 3), so it stays step by step.
        if disc.mirror.is_none() && disc.split && disc.has_tyre_rows() {
            return Some(Kind::Dense);
        }
        None
    }

    /// The buffers for blocks of `kind` on a road with the kinks of `plan`.
    pub(super) fn new_blocks(&self, kind: Kind, plan: Option<&KinkPlan>) -> Blocks {
        let max_kinks = plan.map_or(0, |p| p.max_kinks);
        let disc = &self.discrete;
        let lay = disc.layout;
        let (n, nx, nt, nw) = (lay.n, lay.nx, lay.nt, lay.nw);
        let (stride, half_d, state_at) = match kind {
            Kind::Mirror => {
                let mirror = disc.mirror.as_ref().expect("a mirror block has a mirror");
                let k = mirror.kept();
                let base = disc
                    .block_halves
                    .as_ref()
                    .expect("a mirror block has halves");
                let mut sizes = vec![Mirror::half_sizes(base)];
                if let Some(plan) = plan {
                    let phases = plan.phases.iter().filter_map(|p| p.block_halves.as_ref());
                    sizes.extend(phases.map(Mirror::half_sizes));
                }
                let room = |h: usize| sizes.iter().map(|s| s[h].0.max(s[h].1)).max().unwrap_or(0);
                let (ss, sd) = (room(0), room(1));
                // zs = [q[..k]; q̇[..k]; …], zd = [q[k..n]; q̇[k..n], lags; …].
                let at: Vec<usize> = (0..nx)
                    .map(|i| {
                        if i < k {
                            i
                        } else if i < n {
                            ss + (i - k)
                        } else if i < n + k {
                            k + (i - n)
                        } else {
                            ss + (n - k) + (i - n - k)
                        }
                    })
                    .collect();
                (ss + sd, ss, at)
            }
            Kind::Dense => ((lay.cols + max_kinks).max(lay.srows), 0, (0..nx).collect()),
        };
        // The coordinates the tyres see, each once.
        let mut coords: Vec<usize> = Vec::new();
        let mut column = |i: usize| match coords.iter().position(|&c| c == state_at[i]) {
            Some(c) => c,
            None => {
                coords.push(state_at[i]);
                coords.len() - 1
            }
        };
        let rows = disc
            .tyre_rows_flat()
            .expect("blocks are made for flat tyre rows");
        let motion = rows
            .iter()
            .map(|&(i, v)| Motion {
                q: [column(i[0]), column(i[1])],
                qd: [column(n + i[0]), column(n + i[1])],
                v,
            })
            .collect();
        let per = |count: usize| vec![0.0; count * BLOCK_STEPS];
        Blocks {
            kind,
            next_len: BLOCK_STEPS,
            stride,
            half_d,
            slots: vec![0.0; (BLOCK_STEPS + 1) * stride],
            kinks: vec![0.0; max_kinks],
            kinks_start: vec![0.0; max_kinks],
            road: vec![0.0; ENDS * nw],
            road_t: vec![0.0; ENDS * nw],
            tau: vec![f64::NAN; BLOCK_STEPS * nw],
            kink_value: per(nw),
            kinked: false,
            columns: per(coords.len()),
            coords,
            w: per(nt),
            wd: per(nt),
            force: per(nt),
            wheel: per(nw),
            motion,
            state_at,
            solved: Solved {
                u: vec![0.0; ENDS * lay.ne],
                outs: vec![0.0; nt + lay.ne],
                jac: vec![0.0; lay.ne * lay.ne],
                rhs: vec![0.0; lay.ne],
            },
        }
    }

    /// [`Simulator::usual_steps`] by blocks of `blk`'s kind: the same steps, the
    /// same numbers, the same step returned.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn usual_blocks(
        &self,
        mut k: usize,
        steps: usize,
        z: &mut [f64],
        scratch: &mut [f64],
        u0: &mut [f64],
        blk: &mut Blocks,
        road: &impl RoadAt,
        sink: &mut impl StepSink,
        guard: &Guard,
        kinks: Option<(&KinkPlan, &RoadInput<'_>)>,
        singles: bool,
    ) -> usize {
        let lay = self.discrete.layout;
        let (nx, nw, ne) = (lay.nx, lay.nw, lay.ne);
        let max_kinks = blk.kinks.len();
        let one = nx + 2 * nw;
        blk.solved.u[..ne].copy_from_slice(u0);
        // The block's start: the state, the road under the wheels and the kinks'
        // heights carried in `z`.
        blk.kinks.copy_from_slice(&z[one + 1..one + 1 + max_kinks]);
        copy_short(&mut blk.road[..nw], &z[nx..nx + nw]);
        let slot = &mut blk.slots[..blk.stride];
        for (i, &at) in blk.state_at.iter().enumerate() {
            slot[at] = z[i];
        }
        while k < steps {
            let len = blk.next_len.min(steps - k);
            blk.next_len = (2 * blk.next_len).min(BLOCK_STEPS);
            self.block_road(k, len, blk, road, kinks);
            blk.kinks_start.copy_from_slice(&blk.kinks);
            let done = self.block_states(k, len, blk, kinks, scratch);
            let ok = self.block_outputs(done, blk, guard, singles);
            if ok > 0 {
                sink.take_block(&BlockSteps {
                    len: ok,
                    blocks: blk,
                    nt: lay.nt,
                    nw,
                });
            }
            if ok < len || k + len == steps {
                // The state and road at the end of the last step taken, and the
                // kinks' carried heights, into `z`.
                let slot = &blk.slots[ok * blk.stride..(ok + 1) * blk.stride];
                for (i, &at) in blk.state_at.iter().enumerate() {
                    z[i] = slot[at];
                }
                copy_short(&mut z[nx..nx + nw], &blk.road[ok * nw..(ok + 1) * nw]);
                if ok < len {
                    // The heights as the step `ok` starts: the block's start's, then
                    // those its first `ok` steps set (its later ones set more).
                    let (now, start) = (&mut blk.kinks, &blk.kinks_start);
                    now.copy_from_slice(start);
                    self.carry_kinks(k, ok, blk, kinks.map(|(p, _)| p));
                }
                z[one + 1..one + 1 + max_kinks].copy_from_slice(&blk.kinks);
                u0.copy_from_slice(&blk.solved.u[ok * ne..(ok + 1) * ne]);
                // A block cut short: the next ones start short, and grow again.
                blk.next_len = if ok < len { 1 } else { BLOCK_STEPS };
                return k + ok;
            }
            // The last step's end is the next block's start.
            let (first, last) = blk.slots.split_at_mut(len * blk.stride);
            copy_short(&mut first[..blk.stride], &last[..blk.stride]);
            let (r_first, r_last) = blk.road.split_at_mut(len * nw);
            copy_short(&mut r_first[..nw], &r_last[..nw]);
            let (u_first, u_last) = blk.solved.u.split_at_mut(len * ne);
            u_first[..ne].copy_from_slice(&u_last[..ne]);
            k += len;
        }
        k
    }

    /// The kinks' heights the first `steps` steps of the block from `k` set into
    /// the carried tail, in order (as `set_kinks` sets them in `z`).
    fn carry_kinks(&self, k: usize, steps: usize, blk: &mut Blocks, plan: Option<&KinkPlan>) {
        let Some(plan) = plan else {
            return;
        };
        for b in 0..steps {
            let phase = &plan.phases[(k + b) % plan.m];
            for (c, &wheel) in phase.wheels.iter().enumerate() {
                blk.kinks[c] = blk.kink_value[wheel * BLOCK_STEPS + b];
            }
        }
    }

    /// The road under each wheel at the end of each of the `len` steps from `k`
    /// (by step and by wheel), and each step's kinks.
    fn block_road(
        &self,
        k: usize,
        len: usize,
        blk: &mut Blocks,
        road: &impl RoadAt,
        kinks: Option<(&KinkPlan, &RoadInput<'_>)>,
    ) {
        let nw = self.discrete.layout.nw;
        road.road_block(k + 1, len, nw, &mut blk.road[nw..(len + 1) * nw]);
        for (e, r) in blk.road.chunks_exact(nw).take(len + 1).enumerate() {
            for (wheel, &v) in r.iter().enumerate() {
                blk.road_t[wheel * ENDS + e] = v;
            }
        }
        let Some((plan, input)) = kinks else {
            blk.kinked = false;
            return;
        };
        blk.kinked = true;
        if let [phase] = &plan.phases[..] {
            // One phase: each wheel's kinks at the same place in every step.
            blk.tau.fill(f64::NAN);
            for (&wheel, &t) in phase.wheels.iter().zip(&phase.tau) {
                let at = wheel * BLOCK_STEPS;
                blk.tau[at..at + len].fill(t);
                input.next_samples(k, len, wheel, &mut blk.kink_value[at..at + len]);
            }
            return;
        }
        for b in 0..len {
            let phase = &plan.phases[(k + b) % plan.m];
            for wheel in 0..nw {
                blk.tau[wheel * BLOCK_STEPS + b] = f64::NAN;
            }
            // (A wheel without a kink here has no height: its `tau` says so.)
            for (&wheel, &t) in phase.wheels.iter().zip(&phase.tau) {
                blk.tau[wheel * BLOCK_STEPS + b] = t;
                blk.kink_value[wheel * BLOCK_STEPS + b] = input.next_sample(k + b, wheel);
            }
        }
    }

    /// The state steps of the block: step `b` from slot `b` into slot `b + 1`.
    /// Returns how many it took: all `len`, or, with nonlinear elements, up to the
    /// first step the step loop would not solve by Newton's method (a tyre off the
    /// ground in the prediction, Newton unsettled).
    fn block_states(
        &self,
        k: usize,
        len: usize,
        blk: &mut Blocks,
        kinks: Option<(&KinkPlan, &RoadInput<'_>)>,
        scratch: &mut [f64],
    ) -> usize {
        let disc = &self.discrete;
        let lay = disc.layout;
        let (nx, nw) = (lay.nx, lay.nw);
        let cols = lay.cols;
        let stride = blk.stride;
        // The phase of the kinks, counted on (not a division per step).
        let mut at = kinks.map_or(0, |(p, _)| k % p.m);
        for b in 0..len {
            let phase = kinks
                .map(|(p, _)| {
                    let ph = &p.phases[at];
                    at = if at + 1 == p.m { 0 } else { at + 1 };
                    ph
                })
                .filter(|ph| !ph.wheels.is_empty());
            // The kinks' heights into the carried tail, as `set_kinks` puts them in `z`.
            if let Some(ph) = phase {
                for (c, &wheel) in ph.wheels.iter().enumerate() {
                    blk.kinks[c] = blk.kink_value[wheel * BLOCK_STEPS + b];
                }
            }
            let (r0, r1) = blk.road[b * nw..(b + 2) * nw].split_at(nw);
            let (before, after) = blk.slots.split_at_mut((b + 1) * stride);
            let input = &mut before[b * stride..];
            let output = &mut after[..stride];
            match blk.kind {
                Kind::Mirror => {
                    let mirror = disc.mirror.as_ref().expect("a mirror block has a mirror");
                    let st = match phase {
                        Some(ph) => ph.block_halves.as_ref(),
                        None => disc.block_halves.as_ref(),
                    }
                    .expect("every step of a mirror block has halves");
                    let (zs, zd) = input.split_at_mut(blk.half_d);
                    mirror.fill_inputs(st, r0, r1, &blk.kinks, zs, zd);
                    let (ys, yd) = output.split_at_mut(blk.half_d);
                    mirror.apply_halves(st, zs, zd, ys, yd);
                }
                Kind::Dense => {
                    copy_short(&mut input[nx..nx + nw], r0);
                    copy_short(&mut input[nx + nw..nx + 2 * nw], r1);
                    input[nx + 2 * nw] = 1.0;
                    let (gs, used) = match phase {
                        Some(ph) => {
                            input[cols..cols + blk.kinks.len()].copy_from_slice(&blk.kinks);
                            (&ph.gs, ph.cols)
                        }
                        None => (&disc.gs, cols),
                    };
                    (disc.skernel)(gs, lay.srows, &input[..used], output, scratch);
                    if lay.ne > 0 {
                        let (r1, force) = (&blk.road[(b + 1) * nw..(b + 2) * nw], &mut blk.force);
                        if !self.solve_step(b, output, r1, &mut blk.solved, force) {
                            return b;
                        }
                    }
                }
            }
        }
        len
    }

    /// The nonlinear elements of block step `b`, whose state rows `y` the product
    /// left (the road `r1` at its end), as the step loop's
    /// [`Simulator::nonlinear_step`] solves them, to its bits: the tyre forces
    /// and the elements' rates from the state as [`Discrete::outputs_from_state`]
    /// has them, the corrections at the step's start added (`H₀·u₀`, column by
    /// column), Newton's method for those at its end, and their `H₁·u₁` added to
    /// the state and the forces (into `force`, per tyre and step). `false` where
    /// the step loop would take the step another way: a tyre off the ground in
    /// the prediction, or Newton unsettled. (A force the corrections take off the
    /// ground is the outputs' check to find.)
    fn solve_step(
        &self,
        b: usize,
        y: &mut [f64],
        r1: &[f64],
        sv: &mut Solved,
        force: &mut [f64],
    ) -> bool {
        let disc = &self.discrete;
        let d: &Dynamics = &self.dynamics;
        let lay = disc.layout;
        let (nx, nt, ne, rows) = (lay.nx, lay.nt, lay.ne, lay.rows);
        let (forces, rates) = sv.outs.split_at_mut(nt);
        disc.undamped_tyre_forces(y, r1, forces);
        Discrete::elem_rates(d, y, rates);
        let (u0, u1) = sv.u[b * ne..(b + 2) * ne].split_at_mut(ne);
        // `+= H·u` column by column over the state and the output rows, as the
        // step loop's `Discrete::add_correction` adds it (the tyre forces and
        // the rates follow the state rows: no deflection rows).
        #[inline(always)]
        fn add(h: &[f64], rows: usize, nt: usize, u: &[f64], y: &mut [f64], outs: &mut [f64]) {
            let (nx, no) = (y.len(), outs.len());
            for (c, &uc) in u.iter().enumerate() {
                if uc == 0.0 {
                    continue;
                }
                let col = &h[(nt + c) * rows..(nt + c + 1) * rows];
                for (o, v) in y.iter_mut().zip(&col[..nx]) {
                    *o += v * uc;
                }
                for (o, v) in outs.iter_mut().zip(&col[nx..nx + no]) {
                    *o += v * uc;
                }
            }
        }
        debug_assert_eq!((lay.force_row(), lay.rate_row()), (nx, nx + nt));
        add(&disc.h0, rows, nt, u0, &mut y[..nx], &mut sv.outs);
        let (forces, rates) = sv.outs.split_at(nt);
        // (`δ = P/k_t`: a force `≤ 0` is a tyre off the ground; NaN goes to Newton,
        // which does not settle on it.)
        if forces.iter().any(|&p| p <= 0.0) {
            return false;
        }
        if !self.solve_corrections(rates, u0, u1, &mut sv.jac, &mut sv.rhs) {
            return false;
        }
        add(&disc.h1, rows, nt, u1, &mut y[..nx], &mut sv.outs);
        for (t, &p) in sv.outs[..nt].iter().enumerate() {
            force[t * BLOCK_STEPS + b] = p;
        }
        true
    }

    /// Each tyre's `w`, `ẇ` and force and each wheel's force at the end of the
    /// block's steps; returns how many steps from the first are usual (every force
    /// on the road and within the guard, as [`Guard`]'s one-pass check).
    fn block_outputs(&self, len: usize, blk: &mut Blocks, guard: &Guard, singles: bool) -> usize {
        #[cfg(target_arch = "x86_64")]
        if avx2() {
            // SAFETY: this CPU has AVX2 (`avx2`).
            return unsafe { self.block_outputs_avx2(len, blk, guard, singles) };
        }
        self.block_outputs_body(len, blk, guard, singles)
    }

    /// [`Simulator::block_outputs`] compiled for AVX2 (its loops four steps wide).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn block_outputs_avx2(
        &self,
        len: usize,
        blk: &mut Blocks,
        guard: &Guard,
        singles: bool,
    ) -> usize {
        self.block_outputs_body(len, blk, guard, singles)
    }

    #[inline(always)]
    fn block_outputs_body(
        &self,
        len: usize,
        blk: &mut Blocks,
        guard: &Guard,
        singles: bool,
    ) -> usize {
        let d: &Dynamics = &self.dynamics;
        let stride = blk.stride;
        // The coordinates the tyres see, by coordinate: the steps' ends are slots 1..=len.
        let ends = blk.slots[stride..(len + 1) * stride].chunks_exact(stride);
        for (b, slot) in ends.enumerate() {
            let columns = blk.columns.chunks_exact_mut(BLOCK_STEPS);
            for (column, &at) in columns.zip(&blk.coords) {
                column[b] = slot[at];
            }
        }
        let col = |c: usize| &blk.columns[c * BLOCK_STEPS..c * BLOCK_STEPS + len];
        let solved = self.discrete.layout.ne > 0;
        let mut ok = len;
        for (t, Motion { q, qd, v }) in blk.motion.iter().enumerate() {
            let at = t * BLOCK_STEPS;
            let (w, wd, force) = (
                &mut blk.w[at..at + len],
                &mut blk.wd[at..at + len],
                &mut blk.force[at..at + len],
            );
            // As `Discrete::outputs_from_state`: `w`, `ẇ`, then `P = k_t·(r₁ − w)`;
            // and whether the tyre fails a step (a NaN fails too), all in one loop
            // without a branch; only then which step first.
            let (a, b, ad, bd) = (col(q[0]), col(q[1]), col(qd[0]), col(qd[1]));
            let kt = d.tyre_k[t];
            let wheel = d.tyre_wheel[t];
            let r1 = &blk.road_t[wheel * ENDS + 1..wheel * ENDS + 1 + len];
            let lim = guard.contact_limit(t);
            let fails = |f: f64| !(f > 0.0 && f <= lim);
            let mut any = false;
            if solved {
                // The forces are the solved steps' own.
                for i in 0..len {
                    w[i] = v[0] * a[i] + v[1] * b[i];
                    wd[i] = v[0] * ad[i] + v[1] * bd[i];
                    any |= fails(force[i]);
                }
            } else {
                for i in 0..len {
                    let x = v[0] * a[i] + v[1] * b[i];
                    w[i] = x;
                    wd[i] = v[0] * ad[i] + v[1] * bd[i];
                    let f = kt * (r1[i] - x);
                    force[i] = f;
                    any |= fails(f);
                }
            }
            if any {
                ok = ok.min(force.iter().position(|&f| fails(f)).unwrap_or(len));
            }
        }
        // Each wheel's tyres added in order from 0, as `wheel_sums` adds them.
        for (wheel, tyres) in d.wheel_tyres.iter().enumerate() {
            let at = wheel * BLOCK_STEPS;
            let total = &mut blk.wheel[at..at + ok];
            if singles {
                total.copy_from_slice(&blk.force[at..at + ok]);
                continue;
            }
            total.fill(0.0);
            for &t in tyres {
                let f = &blk.force[t * BLOCK_STEPS..t * BLOCK_STEPS + ok];
                for (s, &f) in total.iter_mut().zip(f) {
                    *s += f;
                }
            }
        }
        ok
    }
}

#[cfg(test)]
mod tests {
    use crate::reference::paper_road;
    use crate::sim::{RunConfig, Simulator};
    use crate::vehicle::{Model, Vehicle};

    /// The linear presets, and the 4x2 with damped tyres (not by blocks), named.
    fn vehicles() -> Vec<(String, Vehicle)> {
        let names = [
            "paper-4x2",
            "paper-4x2 with damped tyres",
            "rigid-6x4 without friction",
            "tractor-semitrailer-3s3",
            "b-double",
        ];
        let presets = super::super::mirror::tests::linear_presets();
        names.iter().map(|n| n.to_string()).zip(presets).collect()
    }

    /// Vehicles whose steps Newton's method solves: the 6x4 with its leaf
    /// friction, the 3s3 with asymmetric dampers (stiffer in extension) on its
    /// drive tandem and a friction on its steer axle, and a B-double with friction
    /// on all nine axles.
    fn solved_vehicles() -> Vec<(String, Vehicle)> {
        let preset = |name: &str| -> Vehicle {
            let path = format!("{}/../../vehicles/{name}.toml", env!("CARGO_MANIFEST_DIR"));
            toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
        };
        let mut semi = preset("tractor-semitrailer-3s3");
        for (i, a) in semi.units[0].axles.iter_mut().enumerate() {
            if i == 0 {
                a.friction_n = 1500.0;
            } else {
                let (e, c) = a.dampers_n_s_per_m();
                a.damping_n_s_per_m = None;
                a.damping_extension_n_s_per_m = Some(1.5 * e);
                a.damping_compression_n_s_per_m = Some(0.5 * c);
            }
        }
        // Eighteen elements (Newton's general loop), a stiff `v_c` on the last trailer.
        let mut bd = preset("b-double");
        for (u, unit) in bd.units.iter_mut().enumerate() {
            for a in &mut unit.axles {
                a.friction_n = 3000.0;
                if u == 2 {
                    a.friction_velocity_m_per_s = 0.002;
                }
            }
        }
        vec![
            ("rigid-6x4".into(), preset("rigid-6x4")),
            ("3s3 with asymmetric dampers and friction".into(), semi),
            ("b-double with friction on every axle".into(), bd),
        ]
    }

    /// Blocks and steps give the same bits where they take the same products
    /// (the halves, or the dense state rows: every station force, the lift-off
    /// counts), and the same numbers to the halves' round-off where the step loop
    /// takes a dense product (a 4x2): on smooth and rough roads (lift-offs cut
    /// blocks short), with kinks, stations on the steps, every other step and
    /// between steps, at 0 and 3 %.
    #[test]
    fn blocks_give_the_step_loops_numbers() {
        let roads = [(2.0, 80.0), (9.0, 120.0)];
        let mut kinds = std::collections::BTreeSet::new();
        let mut cases = vehicles()
            .into_iter()
            .map(|(n, v)| (n, v, false))
            .collect::<Vec<_>>();
        // The 6x4 as if it were not its own mirror image: dense blocks.
        cases.push((
            "rigid-6x4 without friction, dense".into(),
            cases[2].1.clone(),
            true,
        ));
        // Steps solved by Newton's method (dense blocks, the step loop's own product).
        cases.extend(solved_vehicles().into_iter().map(|(n, v)| (n, v, false)));
        for (name, v, dense) in cases {
            for &(iri, speed) in &roads {
                let road = paper_road(iri, 5).unwrap();
                for crossfall in [0.0, 3.0] {
                    let model = Model::new(&v, crossfall).unwrap();
                    let cfg =
                        RunConfig::new(&road, v.length_m(), speed, 100.0, Some(400.0)).unwrap();
                    let mut sim = Simulator::new(&model, speed, cfg.step_m).unwrap();
                    if dense {
                        sim.discrete.mirror = None;
                        sim.discrete.mirror_step = None;
                        sim.discrete.block_halves = None;
                    }
                    // The same products: the step loop's halves are the blocks'.
                    let same = match (&sim.discrete.mirror_step, &sim.discrete.block_halves) {
                        (Some(st), Some(_)) => !super::Mirror::has_outputs(st),
                        (None, None) => true,
                        _ => false,
                    };
                    let static_n = sim.statics.wheel_loads_n.clone();
                    if !sim.dynamics.elem_law.is_empty() {
                        // Solved steps go by dense blocks.
                        assert_eq!(sim.block_kind(None), Some(super::Kind::Dense), "{name}");
                    }
                    for dx in [0.05, 0.1, 0.07] {
                        sim.blocks = true;
                        let by_blocks = sim.run(&road, cfg.section_m, dx);
                        kinds.insert(format!(
                            "{:?}",
                            sim.block_kind(None).map(|k| format!("{k:?}"))
                        ));
                        sim.blocks = false;
                        let by_steps = sim.run(&road, cfg.section_m, dx);
                        let what =
                            format!("{name}, IRI {iri} at {speed} km/h, {crossfall} %, {dx} m");
                        match (by_blocks, by_steps) {
                            (Ok(a), Ok(b)) => {
                                assert_eq!(a.liftoff_steps, b.liftoff_steps, "{what}");
                                assert_eq!(a.liftoff_stations, b.liftoff_stations, "{what}");
                                assert_eq!(a.force_n.len(), b.force_n.len(), "{what}");
                                for (w, (fa, fb)) in a.force_n.iter().zip(&b.force_n).enumerate() {
                                    assert_eq!(fa.len(), fb.len(), "{what}");
                                    let tol = if same { 0.0 } else { 1e-9 * static_n[w] };
                                    let differ = fa.iter().zip(fb).position(|(x, y)| {
                                        if same {
                                            x.to_bits() != y.to_bits()
                                        } else {
                                            (x - y).abs() > tol
                                        }
                                    });
                                    assert_eq!(differ, None, "{what}: wheel {w}");
                                }
                            }
                            (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string(), "{what}"),
                            (a, b) => panic!("{what}: {:?} against {:?}", a.err(), b.err()),
                        }
                    }
                }
            }
        }
        // A road coarser than the step (two steps a sample: phases with and without
        // kinks in turn), and a survey's coarse spacing (0.25 m, stations between
        // steps), for a vehicle of each kind.
        let coarse = |dx_m: f64| {
            crate::road::iso8608::generate(&crate::road::iso8608::RoadSpec {
                roughness: crate::road::iso8608::Roughness::Iri(4.0),
                seed: 9,
                dx_m,
                length_m: 400.0,
                band_cycles_per_m: (0.011, 0.5 / dx_m),
                ..Default::default()
            })
            .unwrap()
        };
        for (name, v) in vehicles()
            .into_iter()
            .filter(|(n, _)| !n.contains("damped"))
            .chain(solved_vehicles())
        {
            for (road, step_m, station_m) in [(coarse(0.1), 0.05, 0.1), (coarse(0.25), 0.25, 0.05)]
            {
                let model = Model::new(&v, 2.0).unwrap();
                let cfg = RunConfig::new(&road, v.length_m(), 90.0, 100.0, Some(250.0)).unwrap();
                let mut sim = Simulator::new(&model, 90.0, step_m).unwrap();
                let same = match (&sim.discrete.mirror_step, &sim.discrete.block_halves) {
                    (Some(st), Some(_)) => !super::Mirror::has_outputs(st),
                    (None, None) => true,
                    _ => false,
                };
                sim.blocks = true;
                let a = sim.run(&road, cfg.section_m, station_m).unwrap();
                sim.blocks = false;
                let b = sim.run(&road, cfg.section_m, station_m).unwrap();
                let what = format!("{name} on a {} m road, step {step_m} m", road.dx_m);
                assert_eq!(a.liftoff_steps, b.liftoff_steps, "{what}");
                for (w, (fa, fb)) in a.force_n.iter().zip(&b.force_n).enumerate() {
                    let tol = if same {
                        0.0
                    } else {
                        1e-9 * sim.statics.wheel_loads_n[w]
                    };
                    let far = fa.iter().zip(fb).position(|(x, y)| (x - y).abs() > tol);
                    assert_eq!(far, None, "{what}: wheel {w}");
                }
            }
        }
        // Both kinds of block ran, and the damped tyres' steps did not.
        assert!(kinds.contains("Some(\"Mirror\")"), "{kinds:?}");
        assert!(kinds.contains("Some(\"Dense\")"), "{kinds:?}");
        assert!(kinds.contains("None"), "{kinds:?}");
    }
}
