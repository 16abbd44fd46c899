//! The continuous-time model at one speed and crossfall (MODEL.md 3.4): the nonlinear
//! derivative with the tyre law, RK4, and the in-contact linear system.

use super::NX;
use crate::vehicle::rigid4x2::{Model, NQ};
use crate::{Error, Result};
use nalgebra::DMatrix;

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
    pub(super) tyre_jac: [[f64; NQ]; 4],
    pub(super) tyre_k: [f64; 4],
    pub(super) tyre_c: [f64; 4],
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
