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

use crate::road::Profile;
use crate::vehicle::rigid4x2::{Model, NQ, StaticState};
use crate::{Error, Result};
use nalgebra::DMatrix;

/// State size: coordinates, velocities, two lateral tyre-force lags.
pub const NX: usize = 2 * NQ + 2;
/// RK4 substeps per time step in steps where a tyre is or goes off the ground.
pub const LIFTOFF_SUBSTEPS: usize = 32;

/// The continuous-time model at one speed and crossfall, in plain arrays for the step loop.
#[derive(Debug, Clone)]
pub struct Dynamics {
    /// Inverse mass matrix.
    minv: [[f64; NQ]; NQ],
    /// Spring/bar/overturning stiffness.
    k: [[f64; NQ]; NQ],
    /// Suspension damping.
    c: [[f64; NQ]; NQ],
    /// Tyre Jacobian rows (FL, FR, RL, RR).
    tyre_jac: [[f64; NQ]; 4],
    tyre_k: [f64; 4],
    tyre_c: [f64; 4],
    /// Contact-patch lateral rows (front, rear).
    lat_jac: [[f64; NQ]; 2],
    /// `V/L_j`, 1/s.
    lag_rate: [f64; 2],
    /// `C_c·P0_j/L_j`, N·s/m per (m/s)… the lag's input gain.
    lag_gain: [f64; 2],
    /// Constant generalized forces.
    f_const: [f64; NQ],
    /// Speed, m/s.
    pub speed_mps: f64,
}

impl Dynamics {
    /// The dynamics of `model` at `speed_mps`.
    pub fn new(model: &Model, speed_mps: f64) -> Result<Dynamics> {
        if !(speed_mps.is_finite() && speed_mps > 0.0) {
            return Err(Error::param("--speed", speed_mps * 3.6, "a speed > 0 km/h"));
        }
        let minv = model.mass.try_inverse().ok_or_else(|| Error::Numerical {
            reason: "singular mass matrix".into(),
        })?;
        let to_arr = |m: &nalgebra::SMatrix<f64, NQ, NQ>| {
            let mut a = [[0.0; NQ]; NQ];
            for (i, row) in a.iter_mut().enumerate() {
                for (j, v) in row.iter_mut().enumerate() {
                    *v = m[(i, j)];
                }
            }
            a
        };
        let vec_arr = |v: &nalgebra::SVector<f64, NQ>| {
            let mut a = [0.0; NQ];
            a.copy_from_slice(v.as_slice());
            a
        };
        let p = &model.params;
        let l = [p.l_f, p.l_r];
        Ok(Dynamics {
            minv: to_arr(&minv),
            k: to_arr(&model.stiffness),
            c: to_arr(&model.damping),
            tyre_jac: std::array::from_fn(|i| vec_arr(&model.tyres[i].jac)),
            tyre_k: std::array::from_fn(|i| model.tyres[i].k),
            tyre_c: std::array::from_fn(|i| model.tyres[i].c),
            lat_jac: std::array::from_fn(|j| vec_arr(&model.lateral[j])),
            lag_rate: std::array::from_fn(|j| speed_mps / l[j]),
            lag_gain: std::array::from_fn(|j| p.c_c * model.axle_load_lag_n[j] / l[j]),
            f_const: vec_arr(&model.constant_force),
            speed_mps,
        })
    }

    /// Tyre normal forces for state `x`, road `r` and road rate `rd` under each tyre (nonlinear law).
    #[inline]
    pub fn tyre_forces(&self, x: &[f64; NX], r: &[f64; 4], rd: &[f64; 4]) -> [f64; 4] {
        let mut out = [0.0; 4];
        for i in 0..4 {
            let jac = &self.tyre_jac[i];
            let mut w = 0.0;
            let mut wd = 0.0;
            for j in 0..NQ {
                w += jac[j] * x[j];
                wd += jac[j] * x[NQ + j];
            }
            let delta = r[i] - w;
            out[i] = if delta > 0.0 {
                (self.tyre_k[i] * delta + self.tyre_c[i] * (rd[i] - wd)).max(0.0)
            } else {
                0.0
            };
        }
        out
    }

    /// Tyre normal forces of the in-contact linear model (may be negative).
    #[inline]
    pub fn tyre_forces_linear(&self, x: &[f64; NX], r: &[f64; 4], rd: &[f64; 4]) -> [f64; 4] {
        std::array::from_fn(|i| {
            let jac = &self.tyre_jac[i];
            let mut w = 0.0;
            let mut wd = 0.0;
            for j in 0..NQ {
                w += jac[j] * x[j];
                wd += jac[j] * x[NQ + j];
            }
            self.tyre_k[i] * (r[i] - w) + self.tyre_c[i] * (rd[i] - wd)
        })
    }

    /// `ẋ` of the full nonlinear model (tyres may leave the road).
    pub fn derivative(&self, x: &[f64; NX], r: &[f64; 4], rd: &[f64; 4]) -> [f64; NX] {
        let p = self.tyre_forces(x, r, rd);
        let (q, rest) = x.split_at(NQ);
        let (qd, f) = rest.split_at(NQ);
        let mut q_gen = self.f_const;
        for i in 0..NQ {
            let mut s = 0.0;
            for j in 0..NQ {
                s += self.k[i][j] * q[j] + self.c[i][j] * qd[j];
            }
            q_gen[i] -= s;
        }
        for (t, &pt) in p.iter().enumerate() {
            for i in 0..NQ {
                q_gen[i] += pt * self.tyre_jac[t][i];
            }
        }
        for j in 0..2 {
            for i in 0..NQ {
                q_gen[i] += f[j] * self.lat_jac[j][i];
            }
        }
        let mut dx = [0.0; NX];
        dx[..NQ].copy_from_slice(qd);
        for i in 0..NQ {
            let mut s = 0.0;
            for j in 0..NQ {
                s += self.minv[i][j] * q_gen[j];
            }
            dx[NQ + i] = s;
        }
        for j in 0..2 {
            let mut yd = 0.0;
            for i in 0..NQ {
                yd += self.lat_jac[j][i] * qd[i];
            }
            dx[2 * NQ + j] = -self.lag_rate[j] * f[j] - self.lag_gain[j] * yd;
        }
        dx
    }

    /// One RK4 step of length `h_s` of the nonlinear model, the road moving linearly
    /// from `r0` to `r1` over the step.
    pub fn rk4_step(&self, x: &[f64; NX], r0: &[f64; 4], r1: &[f64; 4], h_s: f64) -> [f64; NX] {
        let rd: [f64; 4] = std::array::from_fn(|i| (r1[i] - r0[i]) / h_s);
        let rm: [f64; 4] = std::array::from_fn(|i| 0.5 * (r0[i] + r1[i]));
        let add = |a: &[f64; NX], b: &[f64; NX], s: f64| -> [f64; NX] { std::array::from_fn(|i| a[i] + s * b[i]) };
        let k1 = self.derivative(x, r0, &rd);
        let k2 = self.derivative(&add(x, &k1, 0.5 * h_s), &rm, &rd);
        let k3 = self.derivative(&add(x, &k2, 0.5 * h_s), &rm, &rd);
        let k4 = self.derivative(&add(x, &k3, h_s), r1, &rd);
        std::array::from_fn(|i| x[i] + h_s / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
    }

    /// The continuous in-contact linear system `ẋ = A x + B_r r + B_rd ṙ + g`, assembled
    /// from the same element data as [`Dynamics::derivative`] (which tests check it against).
    pub fn linear_system(&self) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, Vec<f64>) {
        let minv = DMatrix::from_fn(NQ, NQ, |i, j| self.minv[i][j]);
        let mut kc = DMatrix::from_fn(NQ, NQ, |i, j| self.k[i][j]);
        let mut cc = DMatrix::from_fn(NQ, NQ, |i, j| self.c[i][j]);
        let mut kr = DMatrix::zeros(NQ, 4);
        let mut cr = DMatrix::zeros(NQ, 4);
        for t in 0..4 {
            let jac = &self.tyre_jac[t];
            for i in 0..NQ {
                for j in 0..NQ {
                    kc[(i, j)] += self.tyre_k[t] * jac[i] * jac[j];
                    cc[(i, j)] += self.tyre_c[t] * jac[i] * jac[j];
                }
                kr[(i, t)] = self.tyre_k[t] * jac[i];
                cr[(i, t)] = self.tyre_c[t] * jac[i];
            }
        }
        let lat = DMatrix::from_fn(NQ, 2, |i, j| self.lat_jac[j][i]);
        let mk = -&minv * kc;
        let mc = -&minv * cc;
        let ml = &minv * lat;
        let mut a = DMatrix::zeros(NX, NX);
        for i in 0..NQ {
            a[(i, NQ + i)] = 1.0;
            for j in 0..NQ {
                a[(NQ + i, j)] = mk[(i, j)];
                a[(NQ + i, NQ + j)] = mc[(i, j)];
            }
            for j in 0..2 {
                a[(NQ + i, 2 * NQ + j)] = ml[(i, j)];
                a[(2 * NQ + j, NQ + i)] = -self.lag_gain[j] * self.lat_jac[j][i];
            }
        }
        for j in 0..2 {
            a[(2 * NQ + j, 2 * NQ + j)] = -self.lag_rate[j];
        }
        let mkr = &minv * kr;
        let mcr = &minv * cr;
        let mut br = DMatrix::zeros(NX, 4);
        let mut brd = DMatrix::zeros(NX, 4);
        for i in 0..NQ {
            for m in 0..4 {
                br[(NQ + i, m)] = mkr[(i, m)];
                brd[(NQ + i, m)] = mcr[(i, m)];
            }
        }
        let mut g = vec![0.0; NX];
        for i in 0..NQ {
            g[NQ + i] = (0..NQ).map(|j| self.minv[i][j] * self.f_const[j]).sum();
        }
        (a, br, brd, g)
    }
}

/// Exact in-contact discretization for one time step `h_s` (first-order hold on the road).
#[derive(Debug, Clone)]
pub struct Discrete {
    /// State transition `e^{A h}`.
    phi: [[f64; NX]; NX],
    /// Gain on the road at the start of the step.
    e0: [[f64; 4]; NX],
    /// Gain on the road at the end of the step.
    e1: [[f64; 4]; NX],
    /// Constant (gravity) increment.
    gamma: [f64; NX],
    /// Time step, s.
    pub h_s: f64,
}

impl Discrete {
    /// Discretize `dyn_` for a time step of `h_s` seconds.
    pub fn new(dyn_: &Dynamics, h_s: f64) -> Discrete {
        let (a, br, brd, g) = dyn_.linear_system();
        // exp([[A, I, 0], [0, 0, I], [0, 0, 0]]·h) = [[Φ, Γ0, Γ2], …] with
        // Γ0 = ∫₀ʰ e^{Aτ} dτ and Γ2 = ∫₀ʰ e^{Aτ}(h − τ) dτ = h·Γ1.
        let n = NX;
        let mut big = DMatrix::<f64>::zeros(3 * n, 3 * n);
        for i in 0..n {
            for j in 0..n {
                big[(i, j)] = a[(i, j)] * h_s;
            }
            big[(i, n + i)] = h_s;
            big[(n + i, 2 * n + i)] = h_s;
        }
        let e = big.exp();
        let phi_m = e.view((0, 0), (n, n)).into_owned();
        let gam0 = e.view((0, n), (n, n)).into_owned();
        let gam1 = e.view((0, 2 * n), (n, n)).into_owned() / h_s;
        let e0m = &gam0 * &br - &gam1 * &br - &gam0 * &brd / h_s;
        let e1m = &gam1 * &br + &gam0 * &brd / h_s;
        let gv = &gam0 * nalgebra::DVector::from_vec(g);
        let mut d = Discrete {
            phi: [[0.0; NX]; NX],
            e0: [[0.0; 4]; NX],
            e1: [[0.0; 4]; NX],
            gamma: [0.0; NX],
            h_s,
        };
        for i in 0..n {
            for j in 0..n {
                d.phi[i][j] = phi_m[(i, j)];
            }
            for m in 0..4 {
                d.e0[i][m] = e0m[(i, m)];
                d.e1[i][m] = e1m[(i, m)];
            }
            d.gamma[i] = gv[i];
        }
        d
    }

    /// One exact in-contact step.
    #[inline]
    pub fn step(&self, x: &[f64; NX], r0: &[f64; 4], r1: &[f64; 4]) -> [f64; NX] {
        let mut out = self.gamma;
        for i in 0..NX {
            let row = &self.phi[i];
            let mut s = 0.0;
            for j in 0..NX {
                s += row[j] * x[j];
            }
            let (a, b) = (&self.e0[i], &self.e1[i]);
            out[i] += s + a[0] * r0[0] + a[1] * r0[1] + a[2] * r0[2] + a[3] * r0[3]
                + b[0] * r1[0] + b[1] * r1[1] + b[2] * r1[2] + b[3] * r1[3];
        }
        out
    }
}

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
    pub fn new(profile: &Profile, params_wheelbase_m: f64, speed_kmh: f64, lead_in_m: f64, length_m: Option<f64>) -> Result<RunConfig> {
        if !(lead_in_m.is_finite() && lead_in_m >= 0.0) {
            return Err(Error::param("--lead-in", lead_in_m, "a lead-in ≥ 0 m"));
        }
        let from = profile.start_m + lead_in_m;
        let last_reached = profile.end_m() - params_wheelbase_m;
        let to = match length_m {
            Some(l) if !(l.is_finite() && l > 0.0) => return Err(Error::param("--length", l, "a length > 0 m")),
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

/// Linear interpolation of a track at distance `x_m` (m in the profile frame).
#[inline]
fn interp(track: &[f64], start_m: f64, dx_m: f64, x_m: f64) -> f64 {
    let u = (x_m - start_m) / dx_m;
    let i = u.floor();
    let frac = u - i;
    let i = i as isize;
    let last = track.len() as isize - 1;
    if i >= last {
        return track[last as usize];
    }
    if i < 0 {
        return track[0];
    }
    let i = i as usize;
    if frac < 1e-12 {
        track[i]
    } else {
        track[i] + frac * (track[i + 1] - track[i])
    }
}

/// A prepared simulator for one vehicle, crossfall, speed and step: reuse it across roads.
#[derive(Debug, Clone)]
pub struct Simulator {
    /// The assembled model.
    pub model: Model,
    /// Its static equilibrium.
    pub statics: StaticState,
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
        if !(speed_kmh.is_finite() && speed_kmh > 0.0 && speed_kmh <= 400.0) {
            return Err(Error::param("--speed", speed_kmh, "a speed in (0, 400] km/h"));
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
            dynamics,
            discrete,
            step_m,
        })
    }

    /// Initial state: static equilibrium at rest.
    pub fn initial_state(&self) -> [f64; NX] {
        let mut x = [0.0; NX];
        x[..NQ].copy_from_slice(&self.statics.q);
        x
    }

    /// Drive over `profile` and return the forces at the stations of `section_m`
    /// (every `station_dx_m`). The rear axle starts at the road's start.
    pub fn run(&self, profile: &Profile, section_m: (f64, f64), station_dx_m: f64) -> Result<Run> {
        let steps = self.steps_for(profile, section_m, station_dx_m)?;
        let road_at = self.road_input(profile);
        let (history, liftoff_steps) = self.integrate(steps, road_at)?;
        let (distance_m, force_n) = self.sample_stations(&history, profile.start_m, section_m, station_dx_m);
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
    fn steps_for(&self, profile: &Profile, section_m: (f64, f64), station_dx_m: f64) -> Result<usize> {
        let w = self.model.params.wheelbase_m();
        let (from, to) = section_m;
        let tol = 1e-9 * profile.dx_m.max(1.0);
        if from < profile.start_m + w - tol {
            return Err(Error::param(
                "--lead-in",
                from - profile.start_m,
                &format!("a lead-in of at least the wheelbase, {w} m (the front axle starts that far in)"),
            ));
        }
        if !(station_dx_m.is_finite() && station_dx_m > 0.0) || to < from {
            return Err(Error::param("section", format!("{from}:{to}"), "a non-empty section"));
        }
        let h = self.step_m;
        let steps = ((to - profile.start_m) / h - 1e-9).ceil().max(0.0) as usize;
        let front_end = profile.start_m + steps as f64 * h + w;
        if front_end > profile.end_m() + tol {
            return Err(Error::param(
                "--length",
                format!("section to {to} m"),
                &format!(
                    "a section ending at most the wheelbase ({w} m) before the road's end at {} m",
                    profile.end_m()
                ),
            ));
        }
        Ok(steps)
    }

    /// The road under the four tyres (FL, FR, RL, RR) at each time step `k`.
    fn road_input<'a>(&self, profile: &'a Profile) -> impl Fn(usize) -> [f64; 4] + 'a {
        let w = self.model.params.wheelbase_m();
        let h = self.step_m;
        let (left, right) = (profile.left(), profile.right());
        let (start, dx) = (profile.start_m, profile.dx_m);
        move |k: usize| {
            let xr = start + k as f64 * h;
            let xf = xr + w;
            [
                interp(left, start, dx, xf),
                interp(right, start, dx, xf),
                interp(left, start, dx, xr),
                interp(right, start, dx, xr),
            ]
        }
    }

    /// Sample a per-step force history at the stations: the rear axle passes
    /// station `x` at step `(x − start)/h`, the front one `W/h` steps earlier.
    fn sample_stations(
        &self,
        history: &[[f64; 4]],
        start_m: f64,
        section_m: (f64, f64),
        station_dx_m: f64,
    ) -> (Vec<f64>, [Vec<f64>; 4]) {
        let w = self.model.params.wheelbase_m();
        let h = self.step_m;
        let (from, to) = section_m;
        let n_stations = ((to - from) / station_dx_m + 1e-6).floor() as usize + 1;
        let mut distance_m = Vec::with_capacity(n_stations);
        let mut force_n: [Vec<f64>; 4] = std::array::from_fn(|_| Vec::with_capacity(n_stations));
        for s in 0..n_stations {
            let x = from + s as f64 * station_dx_m;
            distance_m.push(x);
            for (axle, offset) in [(0usize, w), (1usize, 0.0)] {
                let u = (x - start_m - offset) / h;
                let i = (u + 1e-9).floor() as usize;
                let frac = (u - i as f64).max(0.0);
                for side in 0..2 {
                    let t = 2 * axle + side;
                    let f0 = history[i][t];
                    let f = if frac < 1e-9 || i + 1 >= history.len() {
                        f0
                    } else {
                        f0 + frac * (history[i + 1][t] - f0)
                    };
                    force_n[t].push(f);
                }
            }
        }
        (distance_m, force_n)
    }

    /// The in-contact linear response to `profile`: the dynamic part of every tyre
    /// force (force − static load), never clamped. While every tyre touches the road
    /// the model is linear and starts at rest in equilibrium, so the road scaled by
    /// `s` gives exactly `static + s·dynamic` ([`LinearResponse::scaled`]).
    pub fn linear_response(&self, profile: &Profile, section_m: (f64, f64), station_dx_m: f64) -> Result<LinearResponse> {
        let steps = self.steps_for(profile, section_m, station_dx_m)?;
        let road_at = self.road_input(profile);
        let statics = self.statics.tyre_loads_n;
        let h_s = self.discrete.h_s;
        let d = &self.dynamics;
        let mut x = self.initial_state();
        let mut history = Vec::with_capacity(steps + 1);
        let mut r0 = road_at(0);
        let dynamic = |x: &[f64; NX], r: &[f64; 4], rd: &[f64; 4]| -> [f64; 4] {
            let f = d.tyre_forces_linear(x, r, rd);
            std::array::from_fn(|t| f[t] - statics[t])
        };
        history.push(dynamic(&x, &r0, &[0.0; 4]));
        for k in 0..steps {
            let r1 = road_at(k + 1);
            let rd: [f64; 4] = std::array::from_fn(|i| (r1[i] - r0[i]) / h_s);
            x = self.discrete.step(&x, &r0, &r1);
            history.push(dynamic(&x, &r1, &rd));
            r0 = r1;
        }
        if x.iter().any(|v| !v.is_finite()) {
            return Err(Error::Numerical {
                reason: "the state became non-finite".into(),
            });
        }
        let mut min_dynamic_n = [f64::INFINITY; 4];
        for f in &history {
            for t in 0..4 {
                min_dynamic_n[t] = min_dynamic_n[t].min(f[t]);
            }
        }
        let (distance_m, dynamic_n) = self.sample_stations(&history, profile.start_m, section_m, station_dx_m);
        Ok(LinearResponse {
            distance_m,
            dynamic_n,
            static_loads_n: statics,
            min_dynamic_n,
            steps,
        })
    }

    /// Integrate `steps` time steps from the static state; `road_at(k)` gives the road
    /// under the four tyres at step `k`. Returns the tyre forces at every step and the
    /// number of steps with a tyre off the ground.
    pub fn integrate(&self, steps: usize, road_at: impl Fn(usize) -> [f64; 4]) -> Result<(Vec<[f64; 4]>, usize)> {
        let h_s = self.discrete.h_s;
        let dynamics = &self.dynamics;
        let mut x = self.initial_state();
        let mut history = Vec::with_capacity(steps + 1);
        let mut r0 = road_at(0);
        // Tyre damping sees the road rate of the step that ends at a time step (zero at the start).
        let forces = dynamics.tyre_forces(&x, &r0, &[0.0; 4]);
        let mut in_contact = forces.iter().all(|&f| f > 0.0);
        let mut liftoff_steps = 0;
        history.push(forces);
        for k in 0..steps {
            let r1 = road_at(k + 1);
            let rd: [f64; 4] = std::array::from_fn(|i| (r1[i] - r0[i]) / h_s);
            let mut next = None;
            if in_contact {
                let x1 = self.discrete.step(&x, &r0, &r1);
                let f1 = dynamics.tyre_forces(&x1, &r1, &rd);
                if f1.iter().all(|&f| f > 0.0) {
                    next = Some((x1, f1));
                }
            }
            let (x1, f1) = match next {
                Some(v) => v,
                None => {
                    liftoff_steps += 1;
                    let xs = self.nonlinear_step(&x, &r0, &r1);
                    (xs, dynamics.tyre_forces(&xs, &r1, &rd))
                }
            };
            in_contact = f1.iter().all(|&f| f > 0.0);
            history.push(f1);
            x = x1;
            r0 = r1;
        }
        if x.iter().any(|v| !v.is_finite()) {
            return Err(Error::Numerical {
                reason: "the state became non-finite".into(),
            });
        }
        Ok((history, liftoff_steps))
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
    /// Time steps of the run.
    pub steps: usize,
}

impl LinearResponse {
    /// Whether the road scaled by `scale` keeps every tyre on the ground at every step.
    pub fn stays_in_contact(&self, scale: f64) -> bool {
        (0..4).all(|t| self.static_loads_n[t] + scale * self.min_dynamic_n[t] > 0.0)
    }

    /// The run over the road scaled by `scale`, or `None` if a tyre would lift off
    /// (then the nonlinear run is needed).
    pub fn scaled(&self, scale: f64) -> Option<Run> {
        if !self.stays_in_contact(scale) {
            return None;
        }
        let force_n = std::array::from_fn(|t| {
            let s = self.static_loads_n[t];
            self.dynamic_n[t].iter().map(|&d| s + scale * d).collect()
        });
        Some(Run {
            distance_m: self.distance_m.clone(),
            force_n,
            static_loads_n: self.static_loads_n,
            liftoff_steps: 0,
            liftoff_stations: 0,
            steps: self.steps,
        })
    }
}

/// Run `params` over `profile` at `crossfall_pct` with `cfg`: the one-call entry point.
pub fn simulate(params: &crate::vehicle::VehicleParams, crossfall_pct: f64, profile: &Profile, cfg: &RunConfig) -> Result<Run> {
    let model = Model::new(params, crossfall_pct)?;
    let sim = Simulator::new(&model, cfg.speed_kmh, cfg.step_m)?;
    sim.run(profile, cfg.section_m, cfg.station_dx_m)
}
