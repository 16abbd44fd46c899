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
/// Speeds a run accepts, km/h. Below 1 km/h a kilometre takes an hour of simulated
/// time and the lateral tyre lag (`L/V`) becomes meaningless; above 250 km/h no
/// heavy vehicle drives. Anything outside is refused, not simulated.
pub const SPEED_RANGE_KMH: (f64, f64) = (1.0, 250.0);
/// A tyre force above this multiple of its static load ends the run as blown up: no
/// road a truck survives gives a hundred times the static load.
pub const MAX_FORCE_RATIO: f64 = 100.0;
/// A tyre compressed by more than this, or a wheel this far above the road, ends the
/// run as blown up, m: the vehicle has left the road (or the numbers have).
pub const MAX_DEFLECTION_M: f64 = 1.0;
/// Length of road ahead of each tyre whose fitted slope sets the road's rate under
/// it at the start, m (shortened on a shorter road). Long enough that roughness
/// barely moves the fit (against the shared golden case, which starts with zero
/// velocities on a level road, forces agree to 1e-4 RMS with 100 m, 2e-3 with 11 m),
/// short enough to follow a vertical curve; a constant grade is exact at any length.
pub const START_SLOPE_BASE_M: f64 = 100.0;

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
            return Err(Error::param(
                "speed_kmh",
                speed_mps * 3.6,
                "a speed > 0 km/h",
            ));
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

    /// Tyre deflections `δ = r − w` (FL, FR, RL, RR), m: negative when a wheel is above the road.
    #[inline]
    pub fn deflections(&self, x: &[f64; NX], r: &[f64; 4]) -> [f64; 4] {
        std::array::from_fn(|i| {
            let jac = &self.tyre_jac[i];
            r[i] - (0..NQ).map(|j| jac[j] * x[j]).sum::<f64>()
        })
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
        let add = |a: &[f64; NX], b: &[f64; NX], s: f64| -> [f64; NX] {
            std::array::from_fn(|i| a[i] + s * b[i])
        };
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

/// Rows of the augmented step matrix: the state, then the four in-contact tyre
/// forces and the four tyre deflections at the end of the step, padded to 32 (a whole
/// number of 2-, 4- and 8-wide SIMD registers).
const ROWS: usize = 32;
/// Columns: the state at the start, the road at the start and at the end, and 1.
const COLS: usize = NX + 9;

/// Exact in-contact discretization for one time step `h_s` (first-order hold on the road).
///
/// One step is one matrix–vector product `[x₁; P₁; δ₁] = G·[x₀; r₀; r₁; 1]`, with `G`
/// stored by columns so the product is a sum of independent column updates (it
/// vectorizes; a row-by-row dot product would be bound by the latency of its additions).
#[derive(Debug, Clone)]
pub struct Discrete {
    /// `G` by columns: `g[j][i]`.
    g: Box<[[f64; ROWS]; COLS]>,
    /// The matrix–vector kernel for this CPU.
    kernel: Kernel,
    /// Time step, s.
    pub h_s: f64,
}

impl Discrete {
    /// Discretize `dyn_` for a time step of `h_s` seconds.
    pub fn new(dyn_: &Dynamics, h_s: f64) -> Discrete {
        let (a, br, brd, g) = dyn_.linear_system();
        // exp([[A, I, 0], [0, 0, I], [0, 0, 0]]·h) = [[Φ, Γ0, Γ2], …] with
        // Γ0 = ∫₀ʰ e^{Aτ} dτ and Γ2 = ∫₀ʰ e^{Aτ}(h − τ) dτ = h·Γ1; then for r linear
        // over the step, x₁ = Φx₀ + Γ0(B_r r₀ + B_rd ṙ + g) + Γ1 B_r (r₁ − r₀).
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
        // State rows: [Φ | E0 | E1 | γ].
        let mut m = DMatrix::<f64>::zeros(ROWS, COLS);
        for i in 0..n {
            for j in 0..n {
                m[(i, j)] = phi_m[(i, j)];
            }
            for t in 0..4 {
                m[(i, n + t)] = e0m[(i, t)];
                m[(i, n + 4 + t)] = e1m[(i, t)];
            }
            m[(i, n + 8)] = gv[i];
        }
        // Force and deflection rows at the end of the step, from the state rows:
        // P = k_t(r₁ − J q₁) + c_t((r₁ − r₀)/h − J q̇₁), δ = r₁ − J q₁.
        let state = m.rows(0, n).into_owned();
        for t in 0..4 {
            let jac = &dyn_.tyre_jac[t];
            let (kt, ct) = (dyn_.tyre_k[t], dyn_.tyre_c[t]);
            for j in 0..COLS {
                let mut w = 0.0;
                let mut wd = 0.0;
                for q in 0..NQ {
                    w += jac[q] * state[(q, j)];
                    wd += jac[q] * state[(NQ + q, j)];
                }
                m[(n + t, j)] = -kt * w - ct * wd;
                m[(n + 4 + t, j)] = -w;
            }
            m[(n + t, n + 4 + t)] += kt + ct / h_s;
            m[(n + t, n + t)] -= ct / h_s;
            m[(n + 4 + t, n + 4 + t)] += 1.0;
        }
        let mut g = Box::new([[0.0; ROWS]; COLS]);
        for (j, col) in g.iter_mut().enumerate() {
            for (i, v) in col.iter_mut().enumerate() {
                *v = m[(i, j)];
            }
        }
        Discrete {
            g,
            kernel: pick_kernel(),
            h_s,
        }
    }
}

/// `out = G·z`, column by column. Every lane does the same multiplications and
/// additions in the same order whatever the vector width, and no FMA is ever
/// enabled, so the wide variants give bit-identical results to the baseline one.
/// Even and odd columns go to two accumulators (two independent addition chains, so
/// the loop is not bound by the latency of one), summed at the end.
#[inline(always)]
fn matvec_generic(g: &[[f64; ROWS]; COLS], z: &[f64; COLS], out: &mut [f64; ROWS]) {
    let mut even = [0.0; ROWS];
    let mut odd = [0.0; ROWS];
    for j in (0..COLS - 1).step_by(2) {
        let (ze, zo) = (z[j], z[j + 1]);
        let (ce, co) = (&g[j], &g[j + 1]);
        for i in 0..ROWS {
            even[i] += ce[i] * ze;
            odd[i] += co[i] * zo;
        }
    }
    if COLS % 2 == 1 {
        let zl = z[COLS - 1];
        let cl = &g[COLS - 1];
        for i in 0..ROWS {
            even[i] += cl[i] * zl;
        }
    }
    for i in 0..ROWS {
        out[i] = even[i] + odd[i];
    }
}

type Kernel = fn(&[[f64; ROWS]; COLS], &[f64; COLS], &mut [f64; ROWS]);

fn matvec_baseline(g: &[[f64; ROWS]; COLS], z: &[f64; COLS], out: &mut [f64; ROWS]) {
    matvec_generic(g, z, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn matvec_avx(g: &[[f64; ROWS]; COLS], z: &[f64; COLS], out: &mut [f64; ROWS]) {
    matvec_generic(g, z, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn matvec_avx512(g: &[[f64; ROWS]; COLS], z: &[f64; COLS], out: &mut [f64; ROWS]) {
    matvec_generic(g, z, out)
}

/// The widest step kernel this CPU runs (checked once per discretization).
fn pick_kernel() -> Kernel {
    #[cfg(target_arch = "x86_64")]
    {
        if std::env::var_os("ROADWEAR_BASELINE_SIMD").is_none() {
            if std::arch::is_x86_feature_detected!("avx512f") {
                // SAFETY: the feature was detected on this CPU.
                return |g, z, o| unsafe { matvec_avx512(g, z, o) };
            }
            if std::arch::is_x86_feature_detected!("avx") {
                // SAFETY: the feature was detected on this CPU.
                return |g, z, o| unsafe { matvec_avx(g, z, o) };
            }
        }
    }
    matvec_baseline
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

/// Mean of a track's samples, m: the level each track is referenced to (MODEL.md 7.1).
/// Two passes (the mean of the departures corrects the first), so a profile stored
/// at 583 m above sea level loses no more than a few ulps of 583 m.
pub fn track_level_m(track: &[f64]) -> f64 {
    if track.is_empty() {
        return 0.0;
    }
    let n = track.len() as f64;
    let first = track.iter().sum::<f64>() / n;
    first + track.iter().map(|z| z - first).sum::<f64>() / n
}

/// The road under the four tyres (FL, FR, RL, RR) along a run, each track referenced
/// to its own level (MODEL.md 7.1): the rear axle is at the road's start at step 0
/// and moves `step_m` per step, the front axle reads the road a wheelbase ahead.
struct RoadInput<'a> {
    left: &'a [f64],
    right: &'a [f64],
    /// Levels subtracted from the left and right tracks, m.
    level_m: [f64; 2],
    start_m: f64,
    dx_m: f64,
    step_m: f64,
    wheelbase_m: f64,
    /// Samples per wheelbase, when every tyre reads a sample at every step (step =
    /// spacing, wheelbase a whole number of samples: the usual case).
    grid_lag: Option<usize>,
}

impl<'a> RoadInput<'a> {
    fn new(profile: &'a Profile, step_m: f64, wheelbase_m: f64) -> RoadInput<'a> {
        let (left, right) = (profile.left(), profile.right());
        let dx = profile.dx_m;
        let lag = wheelbase_m / dx;
        let on_grid = (step_m - dx).abs() <= 1e-12 * dx && (lag - lag.round()).abs() < 1e-9;
        RoadInput {
            left,
            right,
            level_m: [track_level_m(left), track_level_m(right)],
            start_m: profile.start_m,
            dx_m: dx,
            step_m,
            wheelbase_m,
            grid_lag: on_grid.then(|| lag.round() as usize),
        }
    }

    /// The road under the tyres at time step `k`.
    #[inline]
    fn at(&self, k: usize) -> [f64; 4] {
        let [l0, r0] = self.level_m;
        if let Some(lag) = self.grid_lag
            && k + lag < self.left.len()
        {
            return [
                self.left[k + lag] - l0,
                self.right[k + lag] - r0,
                self.left[k] - l0,
                self.right[k] - r0,
            ];
        }
        self.at_rear_m(self.start_m + k as f64 * self.step_m)
    }

    /// The road under the tyres when the rear axle is at `xr` (m, profile frame).
    fn at_rear_m(&self, xr: f64) -> [f64; 4] {
        let [l0, r0] = self.level_m;
        let xf = xr + self.wheelbase_m;
        let (s, dx) = (self.start_m, self.dx_m);
        [
            interp(self.left, s, dx, xf) - l0,
            interp(self.right, s, dx, xf) - r0,
            interp(self.left, s, dx, xr) - l0,
            interp(self.right, s, dx, xr) - r0,
        ]
    }

    /// The rate of the road under each tyre at the start, m/s: the speed times the
    /// slope at the tyre of the least-squares parabola through that track over the
    /// next [`START_SLOPE_BASE_M`] (a fit, not two samples, so texture or a spike does
    /// not set the start).
    fn start_rate(&self, speed_mps: f64) -> [f64; 4] {
        let end = self.start_m + (self.left.len() - 1) as f64 * self.dx_m;
        let base = START_SLOPE_BASE_M.min(end - self.start_m - self.wheelbase_m);
        let slope = |track: &[f64], from_m: f64| -> f64 {
            let i0 = ((from_m - self.start_m) / self.dx_m).round().max(0.0) as usize;
            let n =
                ((base / self.dx_m).floor() as usize + 1).min(track.len() - i0.min(track.len()));
            if n < 3 {
                return 0.0;
            }
            start_slope(&track[i0..i0 + n], self.dx_m)
        };
        let (xr, xf) = (self.start_m, self.start_m + self.wheelbase_m);
        [
            slope(self.left, xf),
            slope(self.right, xf),
            slope(self.left, xr),
            slope(self.right, xr),
        ]
        .map(|s| speed_mps * s)
    }
}

/// The slope at the first sample of `seg` (spacing `dx_m`) of the least-squares
/// parabola through it: exact for a grade and for a parabolic vertical curve (the
/// shape of road design), and insensitive to texture and spikes.
fn start_slope(seg: &[f64], dx_m: f64) -> f64 {
    // Fit z = c0 + c1·u + c2·u² in u = i/(n−1) ∈ [0, 1], by the normal equations
    // centred on the mean of u for conditioning; slope at u = 0 is c1 (per unit u).
    let n = seg.len();
    let len = (n - 1) as f64;
    let um = 0.5;
    let zm = seg.iter().sum::<f64>() / n as f64;
    let (mut s2, mut s3, mut s4, mut sz1, mut sz2) = (0.0, 0.0, 0.0, 0.0, 0.0);
    // Central moments of v = u − ½ and of v² − mean(v²).
    let v2m = (0..n).map(|i| (i as f64 / len - um).powi(2)).sum::<f64>() / n as f64;
    for (i, z) in seg.iter().enumerate() {
        let v = i as f64 / len - um;
        let w = v * v - v2m;
        let dz = z - zm;
        s2 += v * v;
        s3 += v * w;
        s4 += w * w;
        sz1 += v * dz;
        sz2 += w * dz;
    }
    let det = s2 * s4 - s3 * s3;
    if det.is_nan() || det == 0.0 {
        return 0.0;
    }
    // z ≈ zm + b1·v + b2·(v² − v2m); dz/dv at v = −½ is b1 − b2.
    let b1 = (sz1 * s4 - sz2 * s3) / det;
    let b2 = (s2 * sz2 - s3 * sz1) / det;
    (b1 - b2) / (len * dx_m)
}

/// Stops a run that has blown up: a non-finite force, a force above
/// [`MAX_FORCE_RATIO`] times the static load, or a tyre deflection (or a wheel's
/// height above the road) beyond [`MAX_DEFLECTION_M`].
struct Guard {
    max_force_n: [f64; 4],
    step_m: f64,
    start_m: f64,
}

impl Guard {
    fn new(sim: &Simulator, start_m: f64) -> Guard {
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
            std::array::from_fn(|t| crate::damage::mean_std(&dynamic_n[t]));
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

    fn integrate_guarded(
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

/// Collects the station forces from the per-step forces. When every station lies on
/// the time grid for both axles (the usual case) they are picked out as the steps go
/// by, with no per-step history; otherwise the history is kept and interpolated.
enum Sampler {
    OnGrid {
        /// Step at which the rear axle passes its next station.
        next_rear: usize,
        /// Step at which the front axle passes its next station (a wheelbase earlier).
        next_front: usize,
        /// Steps per station.
        ratio: usize,
        n_stations: usize,
        step: usize,
        section_m: (f64, f64),
        station_dx_m: f64,
        force_n: [Vec<f64>; 4],
    },
    Interpolate {
        history: Vec<[f64; 4]>,
        section_m: (f64, f64),
        station_dx_m: f64,
    },
}

impl Sampler {
    fn new(
        sim: &Simulator,
        start_m: f64,
        section_m: (f64, f64),
        station_dx_m: f64,
        steps: usize,
    ) -> Sampler {
        let h = sim.step_m;
        let (from, to) = section_m;
        let n_stations = ((to - from) / station_dx_m + 1e-6).floor() as usize + 1;
        let u_rear = (from - start_m) / h;
        let lag = sim.model.params.wheelbase_m() / h;
        let ratio = station_dx_m / h;
        let whole = |v: f64| (v - v.round()).abs() < 1e-9 && v.round() >= 0.0;
        if whole(u_rear) && whole(u_rear - lag) && whole(ratio) && ratio.round() >= 1.0 {
            let (i0, lag) = (u_rear.round() as usize, lag.round() as usize);
            Sampler::OnGrid {
                next_rear: i0,
                next_front: i0 - lag,
                ratio: ratio.round() as usize,
                n_stations,
                step: 0,
                section_m,
                station_dx_m,
                force_n: std::array::from_fn(|_| Vec::with_capacity(n_stations)),
            }
        } else {
            Sampler::Interpolate {
                history: Vec::with_capacity(steps + 1),
                section_m,
                station_dx_m,
            }
        }
    }

    /// The forces of the next time step.
    #[inline]
    fn push(&mut self, f: [f64; 4]) {
        match self {
            Sampler::OnGrid {
                next_rear,
                next_front,
                ratio,
                n_stations,
                step,
                force_n,
                ..
            } => {
                let k = *step;
                *step += 1;
                // Rear tyres pass station s at step i0 + s·ratio, front ones `lag` steps earlier.
                if k == *next_rear && force_n[2].len() < *n_stations {
                    force_n[2].push(f[2]);
                    force_n[3].push(f[3]);
                    *next_rear += *ratio;
                }
                if k == *next_front && force_n[0].len() < *n_stations {
                    force_n[0].push(f[0]);
                    force_n[1].push(f[1]);
                    *next_front += *ratio;
                }
            }
            Sampler::Interpolate { history, .. } => history.push(f),
        }
    }

    /// Station distances and forces.
    fn finish(self, sim: &Simulator, start_m: f64) -> (Vec<f64>, [Vec<f64>; 4]) {
        match self {
            Sampler::OnGrid {
                n_stations,
                section_m,
                station_dx_m,
                force_n,
                ..
            } => {
                let distance_m = (0..n_stations)
                    .map(|s| section_m.0 + s as f64 * station_dx_m)
                    .collect();
                (distance_m, force_n)
            }
            Sampler::Interpolate {
                history,
                section_m,
                station_dx_m,
            } => sim.sample_stations(&history, start_m, section_m, station_dx_m),
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicle::VehicleParams;

    #[test]
    fn simd_kernels_are_bit_identical_to_the_baseline() {
        // Determinism across machines: the AVX/AVX-512 variants must not change a bit.
        let m = Model::new(&VehicleParams::default(), 2.0).unwrap();
        let d = Discrete::new(&Dynamics::new(&m, 22.2).unwrap(), 0.05 / 22.2);
        let mut z = [0.0; COLS];
        for (i, v) in z.iter_mut().enumerate() {
            *v = ((i as f64) * 1.37).sin() * 10f64.powi(i as i32 % 5 - 2);
        }
        let mut base = [0.0; ROWS];
        matvec_baseline(&d.g, &z, &mut base);
        let mut picked = [0.0; ROWS];
        (d.kernel)(&d.g, &z, &mut picked);
        for i in 0..ROWS {
            assert_eq!(base[i].to_bits(), picked[i].to_bits(), "row {i}");
        }
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            let mut avx = [0.0; ROWS];
            // SAFETY: AVX was detected.
            unsafe { matvec_avx(&d.g, &z, &mut avx) };
            assert!(
                base.iter()
                    .zip(&avx)
                    .all(|(a, b)| a.to_bits() == b.to_bits())
            );
        }
    }
}
