//! The stations: each axle's wheel forces when it passes each station, picked out
//! of the steps as they go by (no per-step history, so memory does not grow with
//! the road).
//!
//! When an axle passes a station between two time steps (its distance behind the
//! first axle, or the station spacing, is not a whole number of steps), its force
//! there is rebuilt from the two steps: each tyre's normal displacement `w = J·q`
//! by cubic Hermite interpolation of `w` and `ẇ` at both ends (fourth order: the
//! motion is smooth), the road under it as the integrator saw it (linear over the
//! step), and the tyre law applied to the result. Interpolating the forces
//! themselves instead (second order, and blind to the tyre law) moved a
//! semitrailer's p95 by 0.26 % between a step and its half on a rough road.

use super::blocks::BlockSteps;
use super::dynamics::Dynamics;

/// When each axle passes the stations: axle `j` is `ahead_m[j]` ahead of the last
/// axle, which is at the road's start at step 0.
pub(super) struct Passes {
    pub(super) start_m: f64,
    pub(super) step_m: f64,
    pub(super) ahead_m: Vec<f64>,
    pub(super) section_m: (f64, f64),
    pub(super) station_dx_m: f64,
}

impl Passes {
    pub(super) fn n_stations(&self) -> usize {
        let (from, to) = self.section_m;
        ((to - from) / self.station_dx_m + 1e-6).floor() as usize + 1
    }

    fn distances_m(&self) -> Vec<f64> {
        (0..self.n_stations())
            .map(|s| self.section_m.0 + s as f64 * self.station_dx_m)
            .collect()
    }

    /// The (fractional) step at which axle `j` passes station `s`.
    fn step_of(&self, j: usize, s: usize) -> f64 {
        let x = self.section_m.0 + s as f64 * self.station_dx_m;
        (x - self.start_m - self.ahead_m[j]) / self.step_m
    }
}

/// What a station value is: the force by the tyre law, or the in-contact linear
/// force minus the static load (for the linear response: never clamped).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Value {
    Law,
    Dynamic,
}

/// One time step as the sampler needs it.
pub(super) struct StepData<'a> {
    /// Wheel values (forces or dynamic parts) at the step.
    pub(super) wheel: &'a [f64],
    /// The state `[q, q̇, f]` at the step.
    pub(super) state: &'a [f64],
    /// The road under each wheel at the step.
    pub(super) road: &'a [f64],
    /// Per wheel, where its road had a kink in the step that ended here (a fraction;
    /// NaN: none), and the sample's height there.
    pub(super) kink_tau: &'a [f64],
    pub(super) kink_value: &'a [f64],
    /// Each tyre's `w`, then `ẇ`, of `state` if the step has them at hand.
    pub(super) motion: Option<&'a [f64]>,
    /// Whether every tyre is known to be on the road (a usual step: every wheel
    /// force positive); `false`: not known.
    pub(super) on_road: bool,
}

/// Per tyre `w`, `ẇ`, and per wheel the road, at one step.
#[derive(Clone, Default)]
pub(super) struct Kept {
    w: Vec<f64>,
    wd: Vec<f64>,
    road: Vec<f64>,
    kink_tau: Vec<f64>,
    kink_value: Vec<f64>,
}

/// Collects the station values per wheel (left and right of each axle).
pub(super) enum Sampler<'d> {
    /// Every station on the time grid for every axle (the usual case).
    OnGrid {
        passes: Passes,
        /// Step at which each axle passes its next station.
        next: Vec<usize>,
        /// Steps per station.
        ratio: usize,
        n_stations: usize,
        step: usize,
        force_n: Vec<Vec<f64>>,
        /// Stations already taken out ([`Sampler::take_complete`]).
        taken: usize,
    },
    /// Some station between steps: rebuilt from the two steps around it.
    Between {
        passes: Passes,
        dynamics: &'d Dynamics,
        value: Value,
        /// Static tyre loads (for [`Value::Dynamic`]).
        static_n: Vec<f64>,
        /// Next station of each axle.
        next: Vec<usize>,
        n_stations: usize,
        step: usize,
        prev: Box<Kept>,
        prev_wheel: Vec<f64>,
        cur: Box<Kept>,
        force_n: Vec<Vec<f64>>,
        /// When the station spacing is a whole number of steps, each axle passes its
        /// stations at the same fraction of a step every time: the steps and the
        /// interpolation weights, computed once (else `None`: found per station).
        schedule: Option<Box<Schedule>>,
        /// The time step, s.
        h_s: f64,
        /// The step of the first push (0, or where a resumed run starts): it has no
        /// step before it to interpolate from.
        first: usize,
    },
}

/// Each axle's passes when the station spacing is `ratio` steps: the step at
/// which its next station is taken and where in the step before it lies.
pub(super) struct Schedule {
    ratio: usize,
    /// Per axle: the step at which its next station is taken.
    next_k: Vec<usize>,
    /// Per axle: the fraction of the step before `next_k` (0: on the step itself).
    phi: Vec<f64>,
    weights: Vec<Hermite>,
    /// Every tyre at once when no tyre is damped (`None` otherwise).
    batch: Option<Batch>,
    /// A block's roads and totals of one wheel ([`between_block`]).
    block_road: Vec<f64>,
    block_total: Vec<f64>,
}

/// The station values of all tyres in one pass per step: [`between`]'s numbers
/// (the same operations in the same order), without a call and its set-up per
/// wheel (it was a fifth of a 3s3 run).
struct Batch {
    /// Per tyre: its wheel, its `k_t`, and its axle's Hermite weights of `w_a`,
    /// `ẇ_a` (times the step), `w_b`, `ẇ_b`.
    wheel: Vec<usize>,
    k: Vec<f64>,
    h: [Vec<f64>; 4],
    /// Per wheel, the road at its axle's fraction; per tyre, its value.
    road: Vec<f64>,
    value: Vec<f64>,
}

impl Batch {
    /// The batch for `d`'s tyres with axle fractions `weights`, or `None` when a
    /// tyre is damped (its rate terms: [`between`]).
    fn new(d: &Dynamics, weights: &[Hermite], h_s: f64) -> Option<Batch> {
        if d.tyre_c.iter().any(|&c| c != 0.0) {
            return None;
        }
        let nt = d.n_tyres();
        let axle = |t: usize| d.tyre_wheel[t] / 2;
        let h = std::array::from_fn(|i| {
            (0..nt)
                .map(|t| {
                    let w = weights[axle(t)].h[i];
                    if i % 2 == 1 { w * h_s } else { w }
                })
                .collect()
        });
        Some(Batch {
            wheel: d.tyre_wheel.clone(),
            k: d.tyre_k.clone(),
            h,
            road: vec![0.0; d.wheel_tyres.len()],
            value: vec![0.0; nt],
        })
    }

    /// Every tyre's value between steps `a` and `b` at its axle's fraction `phi`.
    fn fill(&mut self, value: Value, static_n: &[f64], a: &Kept, b: &Kept, phi: &[f64]) {
        for (w, r) in self.road.iter_mut().enumerate() {
            *r = super::integrate::road_between(
                a.road[w],
                b.road[w],
                b.kink_tau[w],
                b.kink_value[w],
                phi[w / 2],
            );
        }
        let n = self.value.len();
        // Each tyre's deflection first (the road gathered by wheel), then its value
        // in a loop of its own per kind of value: straight-line loops that vectorize.
        for (v, &w) in self.value.iter_mut().zip(&self.wheel) {
            *v = self.road[w];
        }
        let [h00, h10, h01, h11] = &self.h;
        let (h00, h10, h01, h11) = (&h00[..n], &h10[..n], &h01[..n], &h11[..n]);
        let (aw, awd, bw, bwd) = (&a.w[..n], &a.wd[..n], &b.w[..n], &b.wd[..n]);
        for t in 0..n {
            let w = h00[t] * aw[t] + h10[t] * awd[t] + h01[t] * bw[t] + h11[t] * bwd[t];
            self.value[t] -= w;
        }
        let k = &self.k[..n];
        match value {
            Value::Law => {
                for (v, &k) in self.value.iter_mut().zip(k) {
                    let delta = *v;
                    *v = Dynamics::tyre_law(delta, k * delta);
                }
            }
            Value::Dynamic => {
                for ((v, &k), &s) in self.value.iter_mut().zip(k).zip(&static_n[..n]) {
                    *v = k * *v - s;
                }
            }
        }
    }
}

/// Cubic Hermite weights on [0, 1] at one point, and their derivatives (per unit).
#[derive(Debug, Clone, Copy)]
pub(super) struct Hermite {
    h: [f64; 4],
    d: [f64; 4],
}

impl Hermite {
    fn at(phi: f64) -> Hermite {
        let (p2, p3) = (phi * phi, phi * phi * phi);
        Hermite {
            h: [
                2.0 * p3 - 3.0 * p2 + 1.0,
                p3 - 2.0 * p2 + phi,
                -2.0 * p3 + 3.0 * p2,
                p3 - p2,
            ],
            d: [
                6.0 * p2 - 6.0 * phi,
                3.0 * p2 - 4.0 * phi + 1.0,
                -6.0 * p2 + 6.0 * phi,
                3.0 * p2 - 2.0 * phi,
            ],
        }
    }
}

impl<'d> Sampler<'d> {
    pub(super) fn new(
        passes: Passes,
        dynamics: &'d Dynamics,
        value: Value,
        static_n: &[f64],
    ) -> Sampler<'d> {
        Sampler::with_room(passes, dynamics, value, static_n, false)
    }

    /// [`Sampler::new`]; `streamed`: the stations are taken out as the run goes.
    pub(super) fn with_room(
        passes: Passes,
        dynamics: &'d Dynamics,
        value: Value,
        static_n: &[f64],
        streamed: bool,
    ) -> Sampler<'d> {
        let h = passes.step_m;
        let n_stations = passes.n_stations();
        let nw = 2 * passes.ahead_m.len();
        let u_last = (passes.section_m.0 - passes.start_m) / h;
        let ratio = passes.station_dx_m / h;
        let whole = |v: f64| (v - v.round()).abs() < 1e-9 && v.round() >= 0.0;
        let firsts: Vec<f64> = passes.ahead_m.iter().map(|a| u_last - a / h).collect();
        // A streamed run takes its stations out as it goes: no room for all of them.
        let room = if streamed { 0 } else { n_stations };
        let force_n = (0..nw).map(|_| Vec::with_capacity(room)).collect();
        if firsts.iter().all(|&u| whole(u)) && whole(ratio) && ratio.round() >= 1.0 {
            Sampler::OnGrid {
                next: firsts.iter().map(|u| u.round() as usize).collect(),
                ratio: ratio.round() as usize,
                n_stations,
                step: 0,
                force_n,
                taken: 0,
                passes,
            }
        } else {
            let schedule = (whole(ratio) && ratio.round() >= 1.0).then(|| {
                let (mut next_k, mut phi) = (Vec::new(), Vec::new());
                for &u in &firsts {
                    // As the search per station: a pass within 1e-9 of a step is on it.
                    let i = (u + 1e-9).floor().max(0.0);
                    let f = (u - i).max(0.0);
                    let on = f < 1e-9;
                    next_k.push(i as usize + usize::from(!on));
                    phi.push(if on { 0.0 } else { f });
                }
                let weights: Vec<Hermite> = phi.iter().map(|&f| Hermite::at(f)).collect();
                Box::new(Schedule {
                    block_road: vec![0.0; super::blocks::BLOCK_STEPS],
                    block_total: vec![0.0; super::blocks::BLOCK_STEPS],
                    ratio: ratio.round() as usize,
                    batch: Batch::new(dynamics, &weights, passes.step_m / dynamics.speed_mps),
                    weights,
                    next_k,
                    phi,
                })
            });
            Sampler::Between {
                schedule,
                h_s: passes.step_m / dynamics.speed_mps,
                next: vec![0; passes.ahead_m.len()],
                n_stations,
                dynamics,
                value,
                static_n: static_n.to_vec(),
                step: 0,
                prev: Box::default(),
                prev_wheel: vec![0.0; nw],
                cur: Box::default(),
                force_n,
                passes,
                first: 0,
            }
        }
    }

    /// Start at step `first` instead of 0 (a run resumed there, [`super::restart`]):
    /// every station an axle passes up to that step (those a run from the start takes
    /// at steps `≤ first`) gets `earlier(wheel, station)` instead, and the first push
    /// is step `first`'s.
    pub(super) fn resume_at(&mut self, first: usize, earlier: impl Fn(usize, usize) -> f64) {
        let k = first as f64;
        match self {
            Sampler::OnGrid {
                next,
                ratio,
                n_stations,
                step,
                force_n,
                ..
            } => {
                *step = first;
                for (j, nj) in next.iter_mut().enumerate() {
                    while *nj <= first && force_n[2 * j].len() < *n_stations {
                        let s = force_n[2 * j].len();
                        force_n[2 * j].push(earlier(2 * j, s));
                        force_n[2 * j + 1].push(earlier(2 * j + 1, s));
                        *nj += *ratio;
                    }
                }
            }
            Sampler::Between {
                passes,
                next,
                n_stations,
                step,
                force_n,
                schedule,
                first: own_first,
                ..
            } => {
                *step = first;
                *own_first = first;
                for j in 0..next.len() {
                    while next[j] < *n_stations {
                        let taken_at = match schedule {
                            Some(sc) => sc.next_k[j] <= first,
                            None => passes.step_of(j, next[j]) <= k + 1e-9,
                        };
                        if !taken_at {
                            break;
                        }
                        for side in 0..2 {
                            force_n[2 * j + side].push(earlier(2 * j + side, next[j]));
                        }
                        next[j] += 1;
                        if let Some(sc) = schedule.as_mut() {
                            sc.next_k[j] += sc.ratio;
                        }
                    }
                }
            }
        }
    }

    /// The next time step (inline on the grid, where it is a few comparisons).
    #[inline(always)]
    pub(super) fn push(&mut self, data: StepData<'_>) {
        match self {
            Sampler::Between { .. } => self.push_between(data),
            Sampler::OnGrid {
                next,
                ratio,
                n_stations,
                step,
                force_n,
                taken,
                ..
            } => {
                let k = *step;
                *step += 1;
                // Axle j passes station s at step next_j(0) + s·ratio.
                for (j, nj) in next.iter_mut().enumerate() {
                    if k == *nj && force_n[2 * j].len() + *taken < *n_stations {
                        force_n[2 * j].push(data.wheel[2 * j]);
                        force_n[2 * j + 1].push(data.wheel[2 * j + 1]);
                        *nj += *ratio;
                    }
                }
            }
        }
    }

    /// [`Sampler::push`] between steps.
    #[inline(never)]
    fn push_between(&mut self, data: StepData<'_>) {
        match self {
            // (Never: `push` takes the grid's steps itself.)
            Sampler::OnGrid { .. } => {}
            Sampler::Between {
                passes,
                dynamics,
                value,
                static_n,
                next,
                n_stations,
                step,
                prev,
                prev_wheel,
                cur,
                force_n,
                schedule,
                h_s,
                first,
            } => {
                let k = *step;
                let first = *first;
                *step += 1;
                std::mem::swap(prev, cur);
                keep(dynamics, &data, cur);
                let d = &**dynamics;
                if let Some(sc) = schedule {
                    let batched = match &mut sc.batch {
                        Some(b) if k > first => {
                            b.fill(*value, static_n, prev, cur, &sc.phi);
                            Some(&*b)
                        }
                        _ => None,
                    };
                    for j in 0..next.len() {
                        if sc.next_k[j] != k || next[j] >= *n_stations {
                            continue;
                        }
                        for side in 0..2 {
                            let wheel = 2 * j + side;
                            let v = if sc.phi[j] == 0.0 || k == first {
                                data.wheel[wheel]
                            } else if let Some(b) = batched {
                                // The wheel's tyres added in order, as `between` does.
                                d.wheel_tyres[wheel]
                                    .iter()
                                    .fold(0.0, |total, &t| total + b.value[t])
                            } else {
                                let (w, phi) = (&sc.weights[j], sc.phi[j]);
                                between(d, *value, static_n, wheel, prev, cur, w, phi, *h_s)
                            };
                            force_n[wheel].push(v);
                        }
                        next[j] += 1;
                        sc.next_k[j] += sc.ratio;
                    }
                    super::integrate::copy_short(prev_wheel, data.wheel);
                    return;
                }
                for j in 0..next.len() {
                    while next[j] < *n_stations {
                        let u = passes.step_of(j, next[j]);
                        if u > k as f64 + 1e-9 {
                            break;
                        }
                        let i = (u + 1e-9).floor();
                        let phi = (u - i).max(0.0);
                        for side in 0..2 {
                            let wheel = 2 * j + side;
                            let v = if i as usize >= k || k == first {
                                data.wheel[wheel]
                            } else if phi < 1e-9 {
                                prev_wheel[wheel]
                            } else {
                                let w = Hermite::at(phi);
                                between(d, *value, static_n, wheel, prev, cur, &w, phi, *h_s)
                            };
                            force_n[wheel].push(v);
                        }
                        next[j] += 1;
                    }
                }
                super::integrate::copy_short(prev_wheel, data.wheel);
            }
        }
    }

    /// A block of usual steps ([`super::blocks`]) as [`Sampler::push`] of each of
    /// them would take it (the same values, in the same order), where the stations
    /// are on the steps, or a whole number of steps apart with undamped tyres;
    /// returns `false` (nothing taken) otherwise.
    pub(super) fn push_block(&mut self, steps: &BlockSteps<'_>) -> bool {
        let len = steps.len;
        match self {
            Sampler::OnGrid {
                next,
                ratio,
                n_stations,
                step,
                force_n,
                taken,
                ..
            } => {
                let k0 = *step;
                *step += len;
                for (j, nj) in next.iter_mut().enumerate() {
                    if !(k0..k0 + len).contains(nj) {
                        continue;
                    }
                    // The axle's stations in this block: steps `nj, nj + ratio, …`.
                    let b0 = *nj - k0;
                    let left = *n_stations - (force_n[2 * j].len() + *taken).min(*n_stations);
                    let count = (len - b0).div_ceil(*ratio).min(left);
                    for side in 0..2 {
                        let wheel = 2 * j + side;
                        let values = steps.wheel_forces(wheel);
                        if *ratio == 1 {
                            force_n[wheel].extend_from_slice(&values[b0..b0 + count]);
                        } else {
                            let at = (0..count).map(|i| values[b0 + i * *ratio]);
                            force_n[wheel].extend(at);
                        }
                    }
                    *nj += count * *ratio;
                }
                true
            }
            Sampler::Between {
                dynamics,
                value,
                static_n,
                next,
                n_stations,
                step,
                prev_wheel,
                cur,
                force_n,
                schedule: Some(sc),
                first,
                ..
            } => {
                let Some(batch) = &sc.batch else {
                    return false;
                };
                let d = &**dynamics;
                let k0 = *step;
                *step += len;
                let nt = d.n_tyres();
                let ratio = sc.ratio;
                for j in 0..next.len() {
                    let at = sc.next_k[j];
                    if !(k0..k0 + len).contains(&at) || next[j] >= *n_stations {
                        continue;
                    }
                    // This block's stations of the axle: steps `b0, b0 + ratio, …`.
                    let b0 = at - k0;
                    let count = (len - b0).div_ceil(ratio).min(*n_stations - next[j]);
                    let on_step = sc.phi[j] == 0.0 || at == *first;
                    for side in 0..2 {
                        let wheel = 2 * j + side;
                        let out = &mut force_n[wheel];
                        if on_step {
                            out.extend((0..count).map(|i| steps.wheel(wheel, b0 + i * ratio)));
                            continue;
                        }
                        let (road, total) = (&mut sc.block_road, &mut sc.block_total);
                        let at = (wheel, sc.phi[j]);
                        // (Stations on every step: a stride the compiler knows.)
                        let stride = if ratio == 1 { 1 } else { ratio };
                        let run = (b0, count, stride);
                        if ratio == 1 {
                            between_block(
                                d,
                                batch,
                                *value,
                                static_n,
                                cur,
                                steps,
                                at,
                                (b0, count, 1),
                                road,
                                total,
                            );
                        } else {
                            between_block(
                                d, batch, *value, static_n, cur, steps, at, run, road, total,
                            );
                        }
                        out.extend_from_slice(&total[..count]);
                    }
                    next[j] += count;
                    sc.next_k[j] += count * ratio;
                }
                // The block's last step is the next one's step before.
                let last = len - 1;
                let nw = prev_wheel.len();
                cur.w.resize(nt, 0.0);
                cur.wd.resize(nt, 0.0);
                for t in 0..nt {
                    let (w, wd) = steps.tyre_motion(t);
                    (cur.w[t], cur.wd[t]) = (w[last], wd[last]);
                }
                cur.road.clear();
                cur.road
                    .extend((0..nw).map(|w| steps.road_ends(w)[last + 1]));
                cur.kink_tau.clear();
                cur.kink_value.clear();
                for w in 0..nw {
                    let (tau, value) = steps
                        .kinks(w)
                        .map_or((f64::NAN, 0.0), |(t, v)| (t[last], v[last]));
                    cur.kink_tau.push(tau);
                    cur.kink_value.push(value);
                }
                for (w, p) in prev_wheel.iter_mut().enumerate() {
                    *p = steps.wheel(w, last);
                }
                true
            }
            Sampler::Between { .. } => false,
        }
    }

    /// Whether every station is a step's end (no value between steps).
    pub(super) fn on_grid(&self) -> bool {
        matches!(self, Sampler::OnGrid { .. })
    }

    /// Move the forces of the stations every wheel has passed (the oldest not taken
    /// yet) into `into` (cleared; per wheel, in station order), for a streamed run.
    pub(super) fn take_complete(&mut self, into: &mut [Vec<f64>]) -> usize {
        let force_n = match self {
            Sampler::OnGrid { force_n, taken, .. } => {
                let n = force_n.iter().map(Vec::len).min().unwrap_or(0);
                *taken += n;
                force_n
            }
            Sampler::Between { force_n, .. } => force_n,
        };
        let n = force_n.iter().map(Vec::len).min().unwrap_or(0);
        for (f, out) in force_n.iter_mut().zip(into.iter_mut()) {
            out.clear();
            out.extend(f.drain(..n));
        }
        n
    }

    /// Station distances and values per wheel.
    pub(super) fn finish(self) -> (Vec<f64>, Vec<Vec<f64>>) {
        match self {
            Sampler::OnGrid {
                passes, force_n, ..
            }
            | Sampler::Between {
                passes, force_n, ..
            } => (passes.distances_m(), force_n),
        }
    }
}

/// The values of `wheel` at its axle's fraction `phi` into the block's steps
/// `b0 + i·stride` (`i < count`): `Batch::fill`'s numbers for each of its tyres,
/// added in order from 0 as `push_between` adds them (loops over the steps, which
/// vectorize where `stride` is 1). The step before the block's first is `prev`.
#[allow(clippy::too_many_arguments)]
fn between_block(
    d: &Dynamics,
    batch: &Batch,
    value: Value,
    static_n: &[f64],
    prev: &Kept,
    steps: &BlockSteps<'_>,
    at: (usize, f64),
    run: (usize, usize, usize),
    road: &mut [f64],
    total: &mut [f64],
) {
    #[cfg(target_arch = "x86_64")]
    if super::blocks::avx2() {
        // SAFETY: this CPU has AVX2 (`avx2`).
        unsafe { between_block_avx2(d, batch, value, static_n, prev, steps, at, run, road, total) };
        return;
    }
    between_block_body(d, batch, value, static_n, prev, steps, at, run, road, total);
}

/// [`between_block`] compiled for AVX2 (its loops four steps wide).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
fn between_block_avx2(
    d: &Dynamics,
    batch: &Batch,
    value: Value,
    static_n: &[f64],
    prev: &Kept,
    steps: &BlockSteps<'_>,
    at: (usize, f64),
    run: (usize, usize, usize),
    road: &mut [f64],
    total: &mut [f64],
) {
    between_block_body(d, batch, value, static_n, prev, steps, at, run, road, total);
}

#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn between_block_body(
    d: &Dynamics,
    batch: &Batch,
    value: Value,
    static_n: &[f64],
    prev: &Kept,
    steps: &BlockSteps<'_>,
    (wheel, phi): (usize, f64),
    (b0, count, stride): (usize, usize, usize),
    road: &mut [f64],
    total: &mut [f64],
) {
    let (road, total) = (&mut road[..count], &mut total[..count]);
    // The road under the wheel at the step's start and end (the block's first
    // step starts where the step before it, taken before the block, ended).
    let ends = steps.road_ends(wheel);
    // (Without a branch: the loops vectorize.)
    let at =
        |r0: f64, r1: f64, t: f64, kv: f64| super::integrate::road_between_all(r0, r1, t, kv, phi);
    match (steps.kinks(wheel), stride) {
        (None, 1) => {
            let (e0, e1) = (&ends[b0..b0 + count], &ends[b0 + 1..b0 + 1 + count]);
            for ((r, &r0), &r1) in road.iter_mut().zip(e0).zip(e1) {
                *r = at(r0, r1, f64::NAN, 0.0);
            }
        }
        (Some((tau, kink)), 1) => {
            let (e0, e1) = (&ends[b0..b0 + count], &ends[b0 + 1..b0 + 1 + count]);
            let (tau, kink) = (&tau[b0..b0 + count], &kink[b0..b0 + count]);
            for (i, r) in road.iter_mut().enumerate() {
                *r = at(e0[i], e1[i], tau[i], kink[i]);
            }
        }
        (None, _) => {
            for (i, r) in road.iter_mut().enumerate() {
                let b = b0 + i * stride;
                *r = at(ends[b], ends[b + 1], f64::NAN, 0.0);
            }
        }
        (Some((tau, kink)), _) => {
            for (i, r) in road.iter_mut().enumerate() {
                let b = b0 + i * stride;
                *r = at(ends[b], ends[b + 1], tau[b], kink[b]);
            }
        }
    }
    total.fill(0.0);
    let [h00, h10, h01, h11] = &batch.h;
    let law = |delta: f64, k: f64, s: f64| match value {
        Value::Law => Dynamics::tyre_law(delta, k * delta),
        Value::Dynamic => k * delta - s,
    };
    for &t in &d.wheel_tyres[wheel] {
        let (h00, h10, h01, h11, k) = (h00[t], h10[t], h01[t], h11[t], batch.k[t]);
        let s = static_n[t];
        let (w, wd) = steps.tyre_motion(t);
        let interpolated =
            |aw: f64, awd: f64, bw: f64, bwd: f64| h00 * aw + h10 * awd + h01 * bw + h11 * bwd;
        // The block's first step: its start is the step taken before the block.
        let mut from = 0;
        if b0 == 0 {
            let wi = interpolated(prev.w[t], prev.wd[t], w[0], wd[0]);
            total[0] += law(road[0] - wi, k, s);
            from = 1;
        }
        if stride == 1 {
            // Straight runs of the steps (they vectorize).
            let (lo, n) = (b0 + from, count - from);
            let (aw, awd) = (&w[lo - 1..lo - 1 + n], &wd[lo - 1..lo - 1 + n]);
            let (bw, bwd) = (&w[lo..lo + n], &wd[lo..lo + n]);
            let (tot, rd) = (&mut total[from..], &road[from..]);
            for i in 0..n {
                tot[i] += law(rd[i] - interpolated(aw[i], awd[i], bw[i], bwd[i]), k, s);
            }
        } else {
            for i in from..count {
                let b = b0 + i * stride;
                let wi = interpolated(w[b - 1], wd[b - 1], w[b], wd[b]);
                total[i] += law(road[i] - wi, k, s);
            }
        }
    }
}

/// Keep `w = J·q`, `ẇ = J·q̇` of every tyre and the road of every wheel at a step.
/// (Copied in moves of four inline: a call to `memcpy` per vector was a twentieth
/// of a semitrailer's run.)
fn keep(d: &Dynamics, data: &StepData<'_>, into: &mut Kept) {
    use super::integrate::copy_short;
    let nt = d.n_tyres();
    into.w.resize(nt, 0.0);
    into.wd.resize(nt, 0.0);
    if let Some(m) = data.motion {
        copy_short(&mut into.w, &m[..nt]);
        copy_short(&mut into.wd, &m[nt..2 * nt]);
    } else {
        for t in 0..nt {
            (into.w[t], into.wd[t]) = d.tyre_motion(t, data.state);
        }
    }
    for (v, from) in [
        (&mut into.road, data.road),
        (&mut into.kink_tau, data.kink_tau),
        (&mut into.kink_value, data.kink_value),
    ] {
        v.resize(from.len(), 0.0);
        copy_short(v, from);
    }
}

/// The value of `wheel` a fraction `phi` of the step from `a` to `b` (`h_s` long):
/// per tyre, `w` and `ẇ` by cubic Hermite interpolation, the road linear over the
/// step, then the tyre law (or the dynamic linear force); `weights` are
/// [`Hermite::at`]`(phi)`.
#[allow(clippy::too_many_arguments)]
fn between(
    d: &Dynamics,
    value: Value,
    static_n: &[f64],
    wheel: usize,
    a: &Kept,
    b: &Kept,
    weights: &Hermite,
    phi: f64,
    h_s: f64,
) -> f64 {
    let ([h00, h10, h01, h11], [d00, d10, d01, d11]) = (weights.h, weights.d);
    let (h10, h11) = (h10 * h_s, h11 * h_s);
    // The road as the integrator saw it over this step (its kink is `b`'s).
    let (r0, r1, tau, kv) = (
        a.road[wheel],
        b.road[wheel],
        b.kink_tau[wheel],
        b.kink_value[wheel],
    );
    let r = super::integrate::road_between(r0, r1, tau, kv, phi);
    let mut total = 0.0;
    for &t in &d.wheel_tyres[wheel] {
        let w = h00 * a.w[t] + h10 * a.wd[t] + h01 * b.w[t] + h11 * b.wd[t];
        let delta = r - w;
        let c = d.tyre_c[t];
        // Without tyre damping neither rate enters (most tyres: skip the divisions).
        let lin = if c == 0.0 {
            d.tyre_k[t] * delta
        } else {
            let rd = if tau.is_nan() {
                (r1 - r0) / h_s
            } else if phi <= tau {
                (kv - r0) / (tau * h_s)
            } else {
                (r1 - kv) / ((1.0 - tau) * h_s)
            };
            let wd =
                (d00 * a.w[t] + d10 * h_s * a.wd[t] + d01 * b.w[t] + d11 * h_s * b.wd[t]) / h_s;
            d.tyre_k[t] * delta + c * (rd - wd)
        };
        total += match value {
            Value::Law => Dynamics::tyre_law(delta, lin),
            Value::Dynamic => lin - static_n[t],
        };
    }
    total
}
