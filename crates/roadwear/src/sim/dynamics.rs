//! The continuous-time model at one speed and crossfall (MODEL.md 3.4, 6.3): the
//! in-contact linear system, the inputs of the nonlinear corrections, and the full
//! nonlinear derivative (a reference the step is tested against).

use crate::vehicle::Model;
use crate::vehicle::model::Law;
use crate::{Error, Result};
use nalgebra::{DMatrix, DVector};

/// The continuous-time model of a vehicle at one speed and crossfall.
///
/// State `x = [q (n), q̇ (n), f (one lateral-force lag per axle)]`. With every tyre on
/// the road and the suspensions at their linear part,
/// `ẋ = A·x + B_r·r + B_rd·ṙ + g + B_u·u`, where `r` is the road under each wheel and
/// `u` the corrections that make it exact: per tyre, its true force minus its
/// in-contact linear force (nonzero only off the ground), then per nonlinear
/// suspension element its force ([`crate::vehicle::model::NonlinearElement`]).
#[derive(Debug, Clone)]
pub struct Dynamics {
    /// Coordinates.
    pub n: usize,
    /// Axles (lateral lags).
    pub n_axles: usize,
    /// Tyre normal-displacement rows `J_t`, with `k_t`, `c_t` and the wheel each reads.
    pub(super) tyre_jac: Vec<DVector<f64>>,
    /// The nonzeros of each tyre row (an axle's `z` and `θ`: two), for the per-step sums.
    pub(super) tyre_nz: Vec<Vec<(usize, f64)>>,
    /// The tyres of each wheel (one, or a dual pair).
    pub(super) wheel_tyres: Vec<Vec<usize>>,
    pub(super) tyre_k: Vec<f64>,
    pub(super) tyre_c: Vec<f64>,
    pub(super) tyre_wheel: Vec<usize>,
    /// Nonlinear elements: extension rows and laws.
    pub(super) elem_jac: Vec<DVector<f64>>,
    pub(super) elem_law: Vec<Law>,
    /// Inverse mass matrix.
    minv: DMatrix<f64>,
    /// Linear stiffness and damping, tyres excluded.
    k: DMatrix<f64>,
    c: DMatrix<f64>,
    /// Contact-patch lateral rows, one per axle.
    lat_jac: Vec<DVector<f64>>,
    /// `V/L_j`, 1/s.
    lag_rate: Vec<f64>,
    /// `C_c·P0_j/L_j`: the lag's input gain.
    lag_gain: Vec<f64>,
    /// Constant generalized forces.
    f_const: DVector<f64>,
    /// `M⁻¹`, `K`, `C` row-major, for the allocation-free derivative.
    minv_rows: Vec<f64>,
    k_rows: Vec<f64>,
    c_rows: Vec<f64>,
    /// Speed, m/s.
    pub speed_mps: f64,
    /// The geometry inputs of MODEL.md 7.2 (used only where the geometry varies).
    pub(super) geo: GeoInputs,
    /// How many of the first coordinates a left/right mirror keeps (`z`, `φ`; the
    /// rest, `θ` and `y`, it reverses), when the model numbers them so
    /// ([`crate::vehicle::Model`] does): what [`super::mirror`] needs.
    pub(super) mirror_kept: Option<usize>,
}

/// How crossfall and curvature that vary along the road enter (MODEL.md 7.2), as
/// inputs `u_g` beside the model's own reference geometry: per body `b` (units, then
/// axles) `Δn_b`, `Δl_b`, the changes of `g_n/g` and `g_l/g` at its position; then
/// the state-dependent products `Δn·(row·x)`: each unit's overturning on its roll,
/// each axle's lag gain on its contact-patch lateral rate.
#[derive(Debug, Clone)]
pub struct GeoInputs {
    /// Each body's distance behind the first axle, m.
    pub distance_m: Vec<f64>,
    /// The state-dependent inputs: the body whose `Δn` scales it, and its sparse row over `x`.
    pub products: Vec<(usize, Vec<(usize, f64)>)>,
    /// `∂ẋ/∂u_g`, `nx × (2·bodies + products)`.
    pub b: DMatrix<f64>,
}

impl GeoInputs {
    fn new(model: &Model, minv: &DMatrix<f64>, c_c: f64) -> GeoInputs {
        let n = model.n_coords();
        let nx = 2 * n + model.n_axles();
        let nb = model.body_loads.len();
        let mut products = Vec::new();
        let mut cols: Vec<DVector<f64>> = Vec::new();
        let velocity_col = |f: &DVector<f64>| {
            let mut c = DVector::zeros(nx);
            c.rows_mut(n, n).copy_from(&(minv * f));
            c
        };
        for b in &model.body_loads {
            cols.push(velocity_col(&b.normal));
            cols.push(velocity_col(&b.lateral));
        }
        let sparse = |row: &DVector<f64>, offset: usize| -> Vec<(usize, f64)> {
            row.iter()
                .enumerate()
                .filter(|(_, v)| **v != 0.0)
                .map(|(i, v)| (offset + i, *v))
                .collect()
        };
        for (i, b) in model.body_loads.iter().enumerate() {
            if let Some((k_per_n, row)) = &b.overturning {
                // Q += −k·Δn·(θ·q)·θ, the stiffness `k·(g_n/g)·θθᵀ` of the model.
                products.push((i, sparse(row, 0)));
                cols.push(velocity_col(&(-k_per_n * row)));
            }
        }
        for (i, b) in model.body_loads.iter().enumerate() {
            if let Some((j, p0_n)) = b.lag_axle {
                // ḟ_j += −(C_c·P0⁰/L_j)·Δn·ẏ_cj.
                products.push((i, sparse(&model.lateral[j], n)));
                let mut c = DVector::zeros(nx);
                c[2 * n + j] = -c_c * p0_n / model.relaxation_m[j];
                cols.push(c);
            }
        }
        debug_assert_eq!(cols.len(), 2 * nb + products.len());
        GeoInputs {
            distance_m: model.body_loads.iter().map(|b| b.distance_m).collect(),
            products,
            b: DMatrix::from_columns(&cols),
        }
    }

    /// Number of bodies.
    pub fn n_bodies(&self) -> usize {
        self.distance_m.len()
    }

    /// Number of inputs `u_g`.
    pub fn n_inputs(&self) -> usize {
        self.b.ncols()
    }

    /// The inputs `u_g` for state `x` and the bodies' `[Δn_b, Δl_b]` in `delta`.
    #[inline]
    pub fn inputs(&self, x: &[f64], delta: &[f64], u: &mut [f64]) {
        let nb2 = delta.len();
        u[..nb2].copy_from_slice(delta);
        self.products_into(x, delta, &mut u[nb2..]);
    }

    /// The state-dependent inputs alone (the tail of [`GeoInputs::inputs`]).
    #[inline]
    pub fn products_into(&self, x: &[f64], delta: &[f64], u: &mut [f64]) {
        for (p, (body, row)) in self.products.iter().enumerate() {
            let dn = delta[2 * body];
            u[p] = if dn == 0.0 {
                0.0
            } else {
                dn * row.iter().map(|&(i, v)| v * x[i]).sum::<f64>()
            };
        }
    }
}

/// Working space of [`Dynamics::rk4_step_into`] (no allocation per substep).
#[derive(Debug, Clone, Default)]
pub struct Rk4Work {
    k: [Vec<f64>; 4],
    tmp: Vec<f64>,
    q_gen: Vec<f64>,
    rd: Vec<f64>,
    rm: Vec<f64>,
    ug: Vec<f64>,
    gm: Vec<f64>,
}

fn row_major(m: &DMatrix<f64>) -> Vec<f64> {
    (0..m.nrows())
        .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
        .collect()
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
        let minv = model
            .mass
            .clone()
            .try_inverse()
            .ok_or_else(|| Error::Numerical {
                reason: "singular mass matrix".into(),
            })?;
        let c_c = model.vehicle.cornering_coefficient_per_rad;
        let minv_rows = row_major(&minv);
        let geo = GeoInputs::new(model, &minv, c_c);
        let kept = |c: &String| c.starts_with("z_") || c.starts_with("phi_");
        let n_kept = model.coords.iter().filter(|c| kept(c)).count();
        let mirror_kept = model.coords[..n_kept].iter().all(kept).then_some(n_kept);
        Ok(Dynamics {
            geo,
            mirror_kept,
            n: model.n_coords(),
            n_axles: model.n_axles(),
            tyre_jac: model.tyres.iter().map(|t| t.jac.clone()).collect(),
            wheel_tyres: (0..model.n_wheels())
                .map(|w| {
                    (0..model.tyres.len())
                        .filter(|&t| model.tyres[t].wheel == w)
                        .collect()
                })
                .collect(),
            tyre_nz: model
                .tyres
                .iter()
                .map(|t| {
                    t.jac
                        .iter()
                        .enumerate()
                        .filter(|(_, v)| **v != 0.0)
                        .map(|(i, v)| (i, *v))
                        .collect()
                })
                .collect(),
            tyre_k: model.tyres.iter().map(|t| t.k).collect(),
            tyre_c: model.tyres.iter().map(|t| t.c).collect(),
            tyre_wheel: model.tyres.iter().map(|t| t.wheel).collect(),
            elem_jac: model.nonlinear.iter().map(|e| e.jac.clone()).collect(),
            elem_law: model.nonlinear.iter().map(|e| e.law).collect(),
            minv,
            k: model.stiffness.clone(),
            c: model.damping.clone(),
            lat_jac: model.lateral.clone(),
            lag_rate: model.relaxation_m.iter().map(|l| speed_mps / l).collect(),
            lag_gain: model
                .relaxation_m
                .iter()
                .zip(&model.axle_load_lag_n)
                .map(|(l, p0)| c_c * p0 / l)
                .collect(),
            f_const: model.constant_force.clone(),
            minv_rows,
            k_rows: row_major(&model.stiffness),
            c_rows: row_major(&model.damping),
            speed_mps,
        })
    }

    /// State size.
    pub fn nx(&self) -> usize {
        2 * self.n + self.n_axles
    }

    /// Number of tyres.
    pub fn n_tyres(&self) -> usize {
        self.tyre_k.len()
    }

    /// Number of wheels (road inputs).
    pub fn n_wheels(&self) -> usize {
        2 * self.n_axles
    }

    /// Number of correction inputs `u`: tyres, then nonlinear elements.
    pub fn n_corrections(&self) -> usize {
        self.n_tyres() + self.elem_law.len()
    }

    /// Tyre `t`'s deflection `δ = r − J·q` and its in-contact linear force
    /// `k·δ + c·(ṙ − J·q̇)` for state `x`, road `r` and road rate `rd` per wheel.
    #[inline]
    pub fn tyre_linear(&self, t: usize, x: &[f64], r: &[f64], rd: &[f64]) -> (f64, f64) {
        let (w, wd) = self.tyre_motion(t, x);
        let wheel = self.tyre_wheel[t];
        let delta = r[wheel] - w;
        (
            delta,
            self.tyre_k[t] * delta + self.tyre_c[t] * (rd[wheel] - wd),
        )
    }

    /// Tyre `t`'s normal displacement `w = J·q` and its rate `ẇ = J·q̇` for state `x`.
    #[inline]
    pub fn tyre_motion(&self, t: usize, x: &[f64]) -> (f64, f64) {
        let (mut w, mut wd) = (0.0, 0.0);
        for &(j, v) in &self.tyre_nz[t] {
            w += v * x[j];
            wd += v * x[self.n + j];
        }
        (w, wd)
    }

    /// The fastest rate of the regularized friction, 1/s: `F_c/v_c · J M⁻¹ Jᵀ`, the
    /// inverse time constant of a friction element stuck between its bodies.
    pub fn friction_rate_per_s(&self) -> f64 {
        self.elem_jac
            .iter()
            .zip(&self.elem_law)
            .map(|(j, law)| match *law {
                Law::Friction {
                    force_n,
                    velocity_m_per_s,
                } => force_n / velocity_m_per_s * j.dot(&(&self.minv * j)),
                Law::DamperAsymmetry {
                    difference_n_s_per_m,
                } => difference_n_s_per_m.abs() * j.dot(&(&self.minv * j)),
            })
            .fold(0.0, f64::max)
    }

    /// The tyre law (MODEL.md 3.4): `max(0, k·δ + c·δ̇)` while `δ > 0`, else 0.
    #[inline]
    pub fn tyre_law(deflection_m: f64, linear_n: f64) -> f64 {
        if deflection_m > 0.0 {
            linear_n.max(0.0)
        } else {
            0.0
        }
    }

    /// `ẋ` of the full nonlinear model: tyres may leave the road, dampers and friction
    /// follow their laws.
    pub fn derivative(&self, x: &[f64], r: &[f64], rd: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.nx()];
        self.derivative_into(x, r, rd, &mut out, &mut Vec::new());
        out
    }

    /// [`Dynamics::derivative`] into `out`, with `q_gen` as working space.
    pub fn derivative_into(
        &self,
        x: &[f64],
        r: &[f64],
        rd: &[f64],
        out: &mut [f64],
        q_gen: &mut Vec<f64>,
    ) {
        self.derivative_geo_into(x, r, rd, None, out, q_gen, &mut Vec::new());
    }

    /// [`Dynamics::derivative_into`] with the geometry changes `[Δn_b, Δl_b]` per body
    /// of MODEL.md 7.2 (`None`: the model's own geometry); `ug` is working space.
    #[allow(clippy::too_many_arguments)]
    pub fn derivative_geo_into(
        &self,
        x: &[f64],
        r: &[f64],
        rd: &[f64],
        geo: Option<&[f64]>,
        out: &mut [f64],
        q_gen: &mut Vec<f64>,
        ug: &mut Vec<f64>,
    ) {
        let n = self.n;
        let (q, rest) = x.split_at(n);
        let (qd, f) = rest.split_at(n);
        q_gen.clear();
        q_gen.extend_from_slice(self.f_const.as_slice());
        for (i, g) in q_gen.iter_mut().enumerate() {
            let (kr, cr) = (
                &self.k_rows[i * n..(i + 1) * n],
                &self.c_rows[i * n..(i + 1) * n],
            );
            let mut s = 0.0;
            for j in 0..n {
                s += kr[j] * q[j] + cr[j] * qd[j];
            }
            *g -= s;
        }
        for t in 0..self.n_tyres() {
            let (delta, lin) = self.tyre_linear(t, x, r, rd);
            let p = Self::tyre_law(delta, lin);
            if p != 0.0 {
                for &(j, v) in &self.tyre_nz[t] {
                    q_gen[j] += p * v;
                }
            }
        }
        for (jac, law) in self.elem_jac.iter().zip(&self.elem_law) {
            let rate: f64 = jac.iter().zip(qd).map(|(a, b)| a * b).sum();
            let (force, _) = law.force_and_slope(rate);
            for (g, jv) in q_gen.iter_mut().zip(jac.iter()) {
                *g += force * jv;
            }
        }
        for (j, lat) in self.lat_jac.iter().enumerate() {
            for (g, lv) in q_gen.iter_mut().zip(lat.iter()) {
                *g += f[j] * lv;
            }
        }
        out[..n].copy_from_slice(qd);
        for i in 0..n {
            let mr = &self.minv_rows[i * n..(i + 1) * n];
            out[n + i] = mr.iter().zip(q_gen.iter()).map(|(a, b)| a * b).sum();
        }
        for (j, lat) in self.lat_jac.iter().enumerate() {
            let yd: f64 = lat.iter().zip(qd).map(|(a, b)| a * b).sum();
            out[2 * n + j] = -self.lag_rate[j] * f[j] - self.lag_gain[j] * yd;
        }
        if let Some(delta) = geo {
            ug.resize(self.geo.n_inputs(), 0.0);
            self.geo.inputs(x, delta, ug);
            for (c, &u) in ug.iter().enumerate() {
                if u != 0.0 {
                    for (o, b) in out.iter_mut().zip(self.geo.b.column(c).iter()) {
                        *o += b * u;
                    }
                }
            }
        }
    }

    /// One RK4 step of length `h_s` of the nonlinear model, the road moving linearly
    /// from `r0` to `r1` over the step (a reference for tests).
    pub fn rk4_step(&self, x: &[f64], r0: &[f64], r1: &[f64], h_s: f64) -> Vec<f64> {
        let mut x = x.to_vec();
        self.rk4_step_into(&mut x, r0, r1, h_s, &mut Rk4Work::default());
        x
    }

    /// [`Dynamics::rk4_step`] in place, with `work` as working space.
    pub fn rk4_step_into(
        &self,
        x: &mut [f64],
        r0: &[f64],
        r1: &[f64],
        h_s: f64,
        work: &mut Rk4Work,
    ) {
        self.rk4_step_geo_into(x, r0, r1, None, h_s, work);
    }

    /// [`Dynamics::rk4_step_into`] with the geometry changes per body moving linearly
    /// from `geo.0` to `geo.1` over the step (see [`Dynamics::derivative_geo_into`]).
    pub fn rk4_step_geo_into(
        &self,
        x: &mut [f64],
        r0: &[f64],
        r1: &[f64],
        geo: Option<(&[f64], &[f64])>,
        h_s: f64,
        work: &mut Rk4Work,
    ) {
        let nx = x.len();
        let Rk4Work {
            k,
            tmp,
            q_gen,
            rd,
            rm,
            ug,
            gm,
        } = work;
        if let Some((g0, g1)) = geo {
            gm.clear();
            gm.extend(g0.iter().zip(g1).map(|(a, b)| 0.5 * (a + b)));
        }
        let (g0, gm, g1) = match geo {
            Some((g0, g1)) => (Some(g0), Some(&gm[..]), Some(g1)),
            None => (None, None, None),
        };
        rd.clear();
        rd.extend(r0.iter().zip(r1).map(|(a, b)| (b - a) / h_s));
        rm.clear();
        rm.extend(r0.iter().zip(r1).map(|(a, b)| 0.5 * (a + b)));
        for v in k.iter_mut().chain(std::iter::once(&mut *tmp)) {
            v.resize(nx, 0.0);
        }
        let [k1, k2, k3, k4] = k;
        self.derivative_geo_into(x, r0, rd, g0, k1, q_gen, ug);
        for i in 0..nx {
            tmp[i] = x[i] + 0.5 * h_s * k1[i];
        }
        self.derivative_geo_into(tmp, rm, rd, gm, k2, q_gen, ug);
        for i in 0..nx {
            tmp[i] = x[i] + 0.5 * h_s * k2[i];
        }
        self.derivative_geo_into(tmp, rm, rd, gm, k3, q_gen, ug);
        for i in 0..nx {
            tmp[i] = x[i] + h_s * k3[i];
        }
        self.derivative_geo_into(tmp, r1, rd, g1, k4, q_gen, ug);
        for i in 0..nx {
            x[i] += h_s / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }

    /// The in-contact linear system `(A, B_r, B_rd, g, B_u)`, assembled from the same
    /// element data as [`Dynamics::derivative`] (which tests check it against).
    pub fn linear_system(&self) -> LinearSystem {
        let (n, na, nx, nw) = (self.n, self.n_axles, self.nx(), self.n_wheels());
        let mut kc = self.k.clone();
        let mut cc = self.c.clone();
        let mut kr = DMatrix::zeros(n, nw);
        let mut cr = DMatrix::zeros(n, nw);
        let mut ju = DMatrix::zeros(n, self.n_corrections());
        for t in 0..self.n_tyres() {
            let jac = &self.tyre_jac[t];
            kc.ger(self.tyre_k[t], jac, jac, 1.0);
            cc.ger(self.tyre_c[t], jac, jac, 1.0);
            let w = self.tyre_wheel[t];
            for i in 0..n {
                kr[(i, w)] += self.tyre_k[t] * jac[i];
                cr[(i, w)] += self.tyre_c[t] * jac[i];
                ju[(i, t)] = jac[i];
            }
        }
        for (e, jac) in self.elem_jac.iter().enumerate() {
            ju.set_column(self.n_tyres() + e, jac);
        }
        let lat = DMatrix::from_fn(n, na, |i, j| self.lat_jac[j][i]);
        let mk = -&self.minv * kc;
        let mc = -&self.minv * cc;
        let ml = &self.minv * lat;
        let mut a = DMatrix::zeros(nx, nx);
        for i in 0..n {
            a[(i, n + i)] = 1.0;
            for j in 0..n {
                a[(n + i, j)] = mk[(i, j)];
                a[(n + i, n + j)] = mc[(i, j)];
            }
            for j in 0..na {
                a[(n + i, 2 * n + j)] = ml[(i, j)];
                a[(2 * n + j, n + i)] = -self.lag_gain[j] * self.lat_jac[j][i];
            }
        }
        for j in 0..na {
            a[(2 * n + j, 2 * n + j)] = -self.lag_rate[j];
        }
        let velocity_rows = |m: DMatrix<f64>| {
            let mut out = DMatrix::zeros(nx, m.ncols());
            out.rows_mut(n, n).copy_from(&m);
            out
        };
        let br = velocity_rows(&self.minv * kr);
        let brd = velocity_rows(&self.minv * cr);
        let bu = velocity_rows(&self.minv * ju);
        let mut g = DVector::zeros(nx);
        g.rows_mut(n, n).copy_from(&(&self.minv * &self.f_const));
        let bg = self.geo.b.clone();
        LinearSystem {
            a,
            br,
            brd,
            g,
            bu,
            bg,
        }
    }
}

/// `ẋ = A·x + B_r·r + B_rd·ṙ + g + B_u·u` (see [`Dynamics`]).
#[derive(Debug, Clone)]
pub struct LinearSystem {
    /// State matrix.
    pub a: DMatrix<f64>,
    /// Road elevation input, per wheel.
    pub br: DMatrix<f64>,
    /// Road rate input, per wheel.
    pub brd: DMatrix<f64>,
    /// Constant input.
    pub g: DVector<f64>,
    /// Correction inputs: tyres, then nonlinear elements.
    pub bu: DMatrix<f64>,
    /// Geometry inputs of MODEL.md 7.2 ([`GeoInputs`]).
    pub bg: DMatrix<f64>,
}
