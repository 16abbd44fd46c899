//! The 8-DOF rigid 4x2 truck of MODEL.md 3: mass matrix, element Jacobians, statics, modes.
//!
//! Coordinates (MODEL.md 3.2) `q = [z_s, θ_s, φ, y, z_f, θ_f, z_r, θ_r]`. Every
//! inertia, spring, damper, bar and tyre is an *element*: a displacement that is
//! a linear function `J·q` of the coordinates (its Jacobian row, MODEL.md 3.3).
//! The mass matrix is `Σ m_e·J_eᵀJ_e` (from the kinetic energy) and every
//! generalized force is `force·J_eᵀ`, so the equations of motion are assembled,
//! not hand-expanded.

use super::VehicleParams;
use crate::limits::MAX_CROSSFALL_PCT;
use crate::{Error, G_M_S2, Result};
use nalgebra::{SMatrix, SVector};

/// Number of generalized coordinates.
pub const NQ: usize = 8;
/// Coordinate names in the order of `q`.
pub const COORDS: [&str; NQ] = ["z_s", "th_s", "phi", "y", "z_f", "th_f", "z_r", "th_r"];
/// Tyre names in the order used everywhere (forces, CSV columns).
pub const TYRES: [&str; 4] = ["front_left", "front_right", "rear_left", "rear_right"];

const Z_S: usize = 0;
const TH_S: usize = 1;
const PHI: usize = 2;
const Y: usize = 3;
const Z_F: usize = 4;
const TH_F: usize = 5;
const Z_R: usize = 6;
const TH_R: usize = 7;

pub(crate) type M8 = SMatrix<f64, NQ, NQ>;
pub(crate) type V8 = SVector<f64, NQ>;

/// A linear displacement `J·q` with a stiffness and a damping acting on it.
#[derive(Debug, Clone)]
pub struct Element {
    /// What it is (`spring_front_left`, `bar_rear`, …).
    pub name: &'static str,
    /// Jacobian row: the displacement per unit of each coordinate.
    pub jac: V8,
    /// Stiffness on the displacement (N/m or N·m/rad).
    pub k: f64,
    /// Damping on its rate (N·s/m or N·m·s/rad).
    pub c: f64,
}

/// The assembled model at one crossfall; speed enters only the lateral tyre lag.
#[derive(Debug, Clone)]
pub struct Model {
    /// The parameters it was built from.
    pub params: VehicleParams,
    /// Crossfall, % (positive: the road falls to the left).
    pub crossfall_pct: f64,
    /// Mass matrix from the kinetic energy (MODEL.md 3.4).
    pub mass: M8,
    /// Stiffness of springs, bars and the sprung overturning term (tyres excluded).
    pub stiffness: M8,
    /// Damping of the suspension dampers (tyres excluded).
    pub damping: M8,
    /// Tyre normal displacements `w` (FL, FR, RL, RR): Jacobian, `k_t`, `c_t`.
    pub tyres: [Element; 4],
    /// Contact-patch lateral displacements `y_cj` (front, rear).
    pub lateral: [V8; 2],
    /// Constant generalized forces: gravity, eccentricity, static lateral tyre forces.
    pub constant_force: V8,
    /// Static axle loads `P0_j = (m_s·β_j + m_j)·g·cosΨ` in the tyre lag (front, rear), N.
    pub axle_load_lag_n: [f64; 2],
    /// Suspension springs/dampers and bars, for inspection and tests.
    pub elements: Vec<Element>,
}

/// The static equilibrium on a flat road (MODEL.md 3.5).
#[derive(Debug, Clone, PartialEq)]
pub struct StaticState {
    /// Coordinates `q` at rest (`y = 0`).
    pub q: [f64; NQ],
    /// Tyre loads FL, FR, RL, RR, N.
    pub tyre_loads_n: [f64; 4],
}

/// One in-contact linear mode.
#[derive(Debug, Clone, PartialEq)]
pub struct Mode {
    /// `bounce`, `pitch`, `roll`, `front_axle_hop`, `front_axle_roll`, `rear_axle_hop`, `rear_axle_roll`.
    pub name: String,
    /// Undamped natural frequency, Hz.
    pub frequency_hz: f64,
    /// Modal damping ratio `φᵀCφ/(2ω·φᵀMφ)` (suspension and tyre dampers; lateral tyres excluded).
    pub damping_ratio: f64,
    /// Share of the mode's kinetic energy in each coordinate, in the order of [`COORDS`].
    pub energy_share: [f64; NQ],
}

fn unit(i: usize) -> V8 {
    let mut v = V8::zeros();
    v[i] = 1.0;
    v
}

fn row(entries: &[(usize, f64)]) -> V8 {
    let mut v = V8::zeros();
    for &(i, x) in entries {
        v[i] += x;
    }
    v
}

impl Model {
    /// Assemble the model of `params` on a road of crossfall `crossfall_pct`.
    pub fn new(params: &VehicleParams, crossfall_pct: f64) -> Result<Model> {
        params.validate()?;
        if !crossfall_pct.is_finite() || crossfall_pct.abs() > MAX_CROSSFALL_PCT {
            return Err(Error::param(
                "crossfall_pct",
                crossfall_pct,
                &format!("a crossfall within ±{MAX_CROSSFALL_PCT} %"),
            ));
        }
        let p = params;
        let psi = (crossfall_pct / 100.0).atan();
        let (sin_psi, cos_psi) = psi.sin_cos();
        let g = G_M_S2;
        let w = p.wheelbase_m();
        let h1 = p.h1_m();
        let dh = p.h - h1;
        // Axle data: (z index, θ index, x position, half tyre track, half spring track,
        // spring k, damper c, bar R, roll-centre height h1j, axle CG height h2j, mass, roll inertia).
        struct Axle {
            z: usize,
            th: usize,
            x: f64,
            t: f64,
            s: f64,
            k: f64,
            c: f64,
            r: f64,
            h1: f64,
            h2: f64,
            m: f64,
            i: f64,
            kt: f64,
            ct: f64,
            beta: f64,
        }
        let axles = [
            Axle {
                z: Z_F,
                th: TH_F,
                x: p.a,
                t: p.t_f,
                s: p.s_f,
                k: p.k_f,
                c: p.c_f,
                r: p.r_f,
                h1: p.h1f,
                h2: p.h2f,
                m: p.m_uf,
                i: p.i_uf,
                kt: p.k_tf,
                ct: p.c_tf,
                beta: p.b / w,
            },
            Axle {
                z: Z_R,
                th: TH_R,
                x: -p.b,
                t: p.t_r,
                s: p.s_r,
                k: p.k_r,
                c: p.c_r,
                r: p.r_r,
                h1: p.h1r,
                h2: p.h2r,
                m: p.m_ur,
                i: p.i_ur,
                kt: p.k_tr,
                ct: p.c_tr,
                beta: p.a / w,
            },
        ];

        // Kinetic energy T = ½ Σ m_e (J_e·q̇)²  →  M = Σ m_e J_e J_eᵀ.
        let sprung_lateral = row(&[(Y, 1.0), (TH_S, dh)]);
        let mut inertias: Vec<(f64, V8)> = vec![
            (p.m_s, unit(Z_S)),
            (p.m_s, sprung_lateral),
            (p.i_sr, unit(TH_S)),
            (p.i_sp + p.m_s * dh * dh, unit(PHI)),
        ];
        let mut axle_lateral = [V8::zeros(); 2];
        for (j, ax) in axles.iter().enumerate() {
            axle_lateral[j] = row(&[(Y, 1.0), (ax.th, -(ax.h1 - ax.h2))]);
            inertias.push((ax.m, unit(ax.z)));
            inertias.push((ax.m, axle_lateral[j]));
            inertias.push((ax.i, unit(ax.th)));
        }
        let mut mass = M8::zeros();
        for (m, jac) in &inertias {
            mass += *m * jac * jac.transpose();
        }

        // Suspension springs and dampers (extension e, MODEL.md 3.3) and anti-roll bars.
        const SPRING_NAMES: [[&str; 2]; 2] = [
            ["spring_front_left", "spring_front_right"],
            ["spring_rear_left", "spring_rear_right"],
        ];
        const BAR_NAMES: [&str; 2] = ["bar_front", "bar_rear"];
        let mut elements = Vec::new();
        for (j, ax) in axles.iter().enumerate() {
            for (side, sign) in [(0, -1.0), (1, 1.0)] {
                // e = (z_s ∓ S θ_s − x φ) − (z_j ∓ S θ_j), left takes the minus sign.
                let jac = row(&[
                    (Z_S, 1.0),
                    (TH_S, sign * ax.s),
                    (PHI, -ax.x),
                    (ax.z, -1.0),
                    (ax.th, -sign * ax.s),
                ]);
                elements.push(Element {
                    name: SPRING_NAMES[j][side],
                    jac,
                    k: ax.k,
                    c: ax.c,
                });
            }
            elements.push(Element {
                name: BAR_NAMES[j],
                jac: row(&[(TH_S, 1.0), (ax.th, -1.0)]),
                k: ax.r,
                c: 0.0,
            });
        }
        let mut stiffness = M8::zeros();
        let mut damping = M8::zeros();
        for e in &elements {
            stiffness += e.k * e.jac * e.jac.transpose();
            damping += e.c * e.jac * e.jac.transpose();
        }
        // Sprung-mass overturning moment +m_s g cosΨ (h − h1) θ_s: a negative stiffness.
        stiffness[(TH_S, TH_S)] -= p.m_s * g * cos_psi * dh;

        // Tyres: normal displacement of each contact patch, w = z_j ∓ T_j θ_j.
        const TYRE_NAMES: [[&str; 2]; 2] = [
            ["tyre_front_left", "tyre_front_right"],
            ["tyre_rear_left", "tyre_rear_right"],
        ];
        let tyre = |j: usize, side: usize| {
            let ax = &axles[j];
            let sign = if side == 0 { -1.0 } else { 1.0 };
            Element {
                name: TYRE_NAMES[j][side],
                jac: row(&[(ax.z, 1.0), (ax.th, sign * ax.t)]),
                k: ax.kt,
                c: ax.ct,
            }
        };
        let tyres = [tyre(0, 0), tyre(0, 1), tyre(1, 0), tyre(1, 1)];

        // Constant generalized forces: gravity (normal and lateral on each body's CG),
        // the sprung CG's lateral eccentricity, and the static lateral tyre forces.
        let mut constant_force = V8::zeros();
        constant_force += -p.m_s * g * cos_psi * unit(Z_S) + p.m_s * g * sin_psi * sprung_lateral;
        constant_force[TH_S] += p.m_s * g * cos_psi * p.e_s;
        let mut lateral = [V8::zeros(); 2];
        let mut axle_load_lag_n = [0.0; 2];
        for (j, ax) in axles.iter().enumerate() {
            constant_force +=
                -ax.m * g * cos_psi * unit(ax.z) + ax.m * g * sin_psi * axle_lateral[j];
            lateral[j] = row(&[(Y, 1.0), (ax.th, -ax.h1)]);
            let carried = p.m_s * ax.beta + ax.m;
            constant_force += -carried * g * sin_psi * lateral[j];
            axle_load_lag_n[j] = carried * g * cos_psi;
        }

        let model = Model {
            params: p.clone(),
            crossfall_pct,
            mass,
            stiffness,
            damping,
            tyres,
            lateral,
            constant_force,
            axle_load_lag_n,
            elements,
        };
        // The in-contact stiffness without y must be positive definite, or the truck
        // has no stable static equilibrium.
        if model.reduced_stiffness().cholesky().is_none() {
            return Err(Error::UnstableRoll {
                roll_stiffness_nm_per_rad: p.roll_stiffness_nm_per_rad(),
                required_nm_per_rad: p.m_s * g * cos_psi * dh,
            });
        }
        Ok(model)
    }

    /// Stiffness with every tyre in contact: springs, bars, overturning and tyres.
    pub fn contact_stiffness(&self) -> M8 {
        let mut k = self.stiffness;
        for t in &self.tyres {
            k += t.k * t.jac * t.jac.transpose();
        }
        k
    }

    /// Damping with every tyre in contact: suspension dampers and tyre dampers.
    pub fn contact_damping(&self) -> M8 {
        let mut c = self.damping;
        for t in &self.tyres {
            c += t.c * t.jac * t.jac.transpose();
        }
        c
    }

    /// The in-contact stiffness without the free lateral coordinate `y` (7×7).
    fn reduced_stiffness(&self) -> SMatrix<f64, 7, 7> {
        let k = self.contact_stiffness();
        let keep = [Z_S, TH_S, PHI, Z_F, TH_F, Z_R, TH_R];
        SMatrix::<f64, 7, 7>::from_fn(|i, j| k[(keep[i], keep[j])])
    }

    /// Static equilibrium on a flat road: `Q(q, 0) = 0` with every tyre in contact
    /// and `y = 0` (nothing resists `y` statically). Errors if a tyre would need to pull.
    pub fn static_state(&self) -> Result<StaticState> {
        let keep = [Z_S, TH_S, PHI, Z_F, TH_F, Z_R, TH_R];
        let k = self.reduced_stiffness();
        let f = SVector::<f64, 7>::from_fn(|i, _| self.constant_force[keep[i]]);
        let sol = k.lu().solve(&f).ok_or_else(|| Error::Numerical {
            reason: "singular static stiffness".into(),
        })?;
        let mut q = [0.0; NQ];
        for (i, &c) in keep.iter().enumerate() {
            q[c] = sol[i];
        }
        let qv = V8::from(q);
        let mut loads = [0.0; 4];
        for (l, t) in loads.iter_mut().zip(&self.tyres) {
            *l = -t.k * t.jac.dot(&qv);
        }
        if let Some(i) = loads.iter().position(|&l| l <= 0.0) {
            return Err(Error::param(
                "vehicle",
                format!("static {} tyre load {:.1} N", TYRES[i], loads[i]),
                "every tyre loaded at rest (reduce the crossfall or the eccentricity)",
            ));
        }
        Ok(StaticState {
            q,
            tyre_loads_n: loads,
        })
    }

    /// How the static equilibrium moves with the road (MODEL.md 7.1): column `t` is
    /// `∂q/∂r_t`, the displacement of the in-contact equilibrium per metre of road
    /// elevation under tyre `t` (FL, FR, RL, RR), with `y` held at 0 as in
    /// [`Model::static_state`]. The equilibrium on a road `r` is `q_static + G·r`
    /// (the model is linear while every tyre is in contact).
    pub fn road_gain(&self) -> Result<[[f64; 4]; NQ]> {
        let keep = [Z_S, TH_S, PHI, Z_F, TH_F, Z_R, TH_R];
        let lu = self.reduced_stiffness().lu();
        let mut gain = [[0.0; 4]; NQ];
        for (t, tyre) in self.tyres.iter().enumerate() {
            // A road raised by r under tyre t adds the generalized force k_t·r·J_tᵀ.
            let f = SVector::<f64, 7>::from_fn(|i, _| tyre.k * tyre.jac[keep[i]]);
            let sol = lu.solve(&f).ok_or_else(|| Error::Numerical {
                reason: "singular static stiffness".into(),
            })?;
            for (i, &c) in keep.iter().enumerate() {
                gain[c][t] = sol[i];
            }
        }
        Ok(gain)
    }

    /// The in-contact undamped modes (generalized eigenproblem of `K`, `M`), lowest first,
    /// without the free lateral translation (0 Hz: the lateral tyres resist only velocity).
    pub fn modes(&self) -> Result<Vec<Mode>> {
        let chol = self.mass.cholesky().ok_or_else(|| Error::Numerical {
            reason: "mass matrix not positive definite".into(),
        })?;
        let l = chol.l();
        let linv = l.try_inverse().ok_or_else(|| Error::Numerical {
            reason: "singular mass matrix".into(),
        })?;
        let k = self.contact_stiffness();
        let c = self.contact_damping();
        let a = linv * k * linv.transpose();
        let a = (a + a.transpose()) * 0.5;
        let eig = a.symmetric_eigen();
        let mut modes = Vec::new();
        for idx in 0..NQ {
            let lambda = eig.eigenvalues[idx];
            let shape: V8 = linv.transpose() * eig.eigenvectors.column(idx);
            let m_shape = self.mass * shape;
            let modal_mass = shape.dot(&m_shape);
            let mut share = [0.0; NQ];
            for i in 0..NQ {
                share[i] = shape[i] * m_shape[i] / modal_mass;
            }
            if share[Y] > 0.5 && lambda.abs() < 1e-6 * k.norm() / self.mass.norm() {
                continue; // free lateral translation
            }
            let omega = lambda.max(0.0).sqrt();
            let dominant = (0..NQ)
                .max_by(|&i, &j| share[i].abs().total_cmp(&share[j].abs()))
                .expect("NQ > 0");
            let name = match dominant {
                Z_S => "bounce",
                TH_S | Y => "roll",
                PHI => "pitch",
                Z_F => "front_axle_hop",
                TH_F => "front_axle_roll",
                Z_R => "rear_axle_hop",
                _ => "rear_axle_roll",
            };
            let zeta = if omega > 0.0 {
                shape.dot(&(c * shape)) / (2.0 * omega * modal_mass)
            } else {
                0.0
            };
            modes.push(Mode {
                name: name.to_string(),
                frequency_hz: omega / (2.0 * std::f64::consts::PI),
                damping_ratio: zeta,
                energy_share: share,
            });
        }
        modes.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
        Ok(modes)
    }

    /// Static tyre loads at zero crossfall for these parameters, N (FL, FR, RL, RR).
    pub fn zero_crossfall_loads_n(params: &VehicleParams) -> Result<[f64; 4]> {
        Ok(Model::new(params, 0.0)?.static_state()?.tyre_loads_n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn static_loads_match_model_md_hand_values() {
        // MODEL.md 3.5: (m_s g b/W + m_uf g)/2 = 30 615.6 N, (m_s g a/W + m_ur g)/2 = 39 064.8 N.
        let p = VehicleParams::default();
        let s = Model::new(&p, 0.0).unwrap().static_state().unwrap();
        let w = p.a + p.b;
        let front = (p.m_s * G_M_S2 * p.b / w + p.m_uf * G_M_S2) / 2.0;
        let rear = (p.m_s * G_M_S2 * p.a / w + p.m_ur * G_M_S2) / 2.0;
        for (i, expect) in [front, front, rear, rear].iter().enumerate() {
            assert!(
                (s.tyre_loads_n[i] - expect).abs() < 1e-6,
                "{i}: {}",
                s.tyre_loads_n[i]
            );
        }
        assert!((front - 30_615.6).abs() < 0.05 && (rear - 39_064.8).abs() < 0.05);
    }

    #[test]
    fn mass_matrix_has_the_papers_inertias() {
        // MODEL.md 3.4: the kinetic energy gives I_sr + m_s(h−h1)², I_sp + m_s(h−h1)², I_uj + m_j(h1j−h2j)².
        let p = VehicleParams::default();
        let m = Model::new(&p, 0.0).unwrap().mass;
        let dh = p.h - p.h1_m();
        assert!((m[(TH_S, TH_S)] - (p.i_sr + p.m_s * dh * dh)).abs() < 1e-9);
        assert!((m[(PHI, PHI)] - (p.i_sp + p.m_s * dh * dh)).abs() < 1e-9);
        assert!((m[(TH_F, TH_F)] - (p.i_uf + p.m_uf * 0.01)).abs() < 1e-9);
        assert!((m[(Y, Y)] - (p.m_s + p.m_uf + p.m_ur)).abs() < 1e-9);
        assert!((m[(Y, TH_S)] - p.m_s * dh).abs() < 1e-9);
        assert!((m[(Y, TH_R)] + p.m_ur * 0.1).abs() < 1e-9);
    }
}
