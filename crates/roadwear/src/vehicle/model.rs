//! The assembled equations of motion of a vehicle of any layout (MODEL.md 6.2–6.4).
//!
//! Every inertia, spring, damper, bar, coupling and tyre is an *element*: a
//! displacement that is a linear function `J·q` of the coordinates (its Jacobian
//! row). Rows are built in the full coordinates of MODEL.md 6.2 (per unit
//! `[z_u, θ_u, φ_u, y_u]`, per axle `[z_j, θ_j]`) as combinations of the rows of
//! `T` (`q = T·q_r`, the couplings' normal and lateral constraints eliminating
//! `z_{u+1}` and `y_{u+1}`), so each row is already reduced: `M_r = Σ m_e·J_eᵀJ_e
//! = TᵀMT`, `K_r = TᵀKT`, forces `TᵀQ`. No equation is expanded by hand and no
//! layout has its own code: the paper's 4x2 is one unit with two axles.

use super::{Vehicle, VehicleParams};
use crate::limits::{MAX_CROSSFALL_PCT, MAX_SPRING_DEFLECTION_M, MAX_TYRE_DEFLECTION_M};

use crate::{Error, G_M_S2, Result};
use nalgebra::{DMatrix, DVector};

/// Smallest pivot of the static stiffness's factorization, as a fraction of its
/// diagonal entry, for a vehicle that stands ([`Model::stiffness_factor`]): a
/// mechanism leaves round-off (10⁻¹⁶); the presets give 0.2–0.8, and springs
/// a thousand times stiffer than a truck's about 10⁻⁶.
const MIN_PIVOT_RATIO: f64 = 1e-10;

/// A moment for an error message: whole N·m/rad, or three digits when absurd.
fn moment_text(m: f64) -> String {
    if m.abs() < 1e12 {
        format!("{m:.0}")
    } else {
        format!("{m:.3e}")
    }
}

/// A linear displacement `J·q` with a stiffness and a damping on it.
#[derive(Debug, Clone)]
pub struct Element {
    /// What it is (`spring_front_left`, `bar_rear`, `coupling1_roll`, …).
    pub name: String,
    /// Jacobian row in the reduced coordinates.
    pub jac: DVector<f64>,
    /// Stiffness on the displacement (N/m or N·m/rad).
    pub k: f64,
    /// Damping on its rate (N·s/m or N·m·s/rad).
    pub c: f64,
}

/// One tyre: its normal displacement `w = J·q` at the contact patch.
#[derive(Debug, Clone)]
pub struct Tyre {
    /// Jacobian row of `w`.
    pub jac: DVector<f64>,
    /// Vertical stiffness, N/m.
    pub k: f64,
    /// Vertical damping, N·s/m.
    pub c: f64,
    /// Its wheel: `2·axle + side` (side 0 left, 1 right); a dual pair shares one.
    pub wheel: usize,
}

/// A nonlinear part of a suspension, acting on one extension `e = J·q` (MODEL.md 6.3).
#[derive(Debug, Clone)]
pub struct NonlinearElement {
    /// What it is (`friction_rear1_left`, `damper_steer_right`, …).
    pub name: String,
    /// Jacobian row of the extension `e`.
    pub jac: DVector<f64>,
    /// Its force law on `ė`.
    pub law: Law,
}

/// The force of a nonlinear element as a function of its extension rate `ė`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Law {
    /// Coulomb friction regularized: `−F_c·tanh(ė/v_c)`.
    Friction {
        /// `F_c`, N.
        force_n: f64,
        /// `v_c`, m/s.
        velocity_m_per_s: f64,
    },
    /// The part of an asymmetric damper beyond its mean `(c_ext + c_comp)/2` (which is
    /// in the linear damping): `−½(c_ext − c_comp)·|ė|`.
    DamperAsymmetry {
        /// `c_ext − c_comp`, N·s/m.
        difference_n_s_per_m: f64,
    },
}

impl Law {
    /// Force and its derivative with respect to `ė`.
    #[inline]
    pub fn force_and_slope(&self, rate_m_per_s: f64) -> (f64, f64) {
        match *self {
            Law::Friction {
                force_n,
                velocity_m_per_s,
            } => {
                let t = tanh_by_exp(rate_m_per_s / velocity_m_per_s);
                (-force_n * t, -force_n / velocity_m_per_s * (1.0 - t * t))
            }
            Law::DamperAsymmetry {
                difference_n_s_per_m,
            } => {
                let half = 0.5 * difference_n_s_per_m;
                (-half * rate_m_per_s.abs(), -half * rate_m_per_s.signum())
            }
        }
    }
}

/// `tanh x` as `(1 − e)/(1 + e)` with `e = exp(−2|x|)`, its sign restored: one
/// `exp`, where the library's `tanh` takes an `expm1` and was a fifth of a
/// friction run's time. Its error is absolute, within a few 10⁻¹⁶ (`1 − e` near `x = 0` loses the
/// relative accuracy, not the absolute): a friction force within `F_c·10⁻¹⁵`,
/// 10⁻¹¹ N at 10 kN, far inside Newton's tolerance on it.
#[inline]
pub(crate) fn tanh_by_exp(x: f64) -> f64 {
    let e = (-2.0 * x.abs()).exp();
    ((1.0 - e) / (1.0 + e)).copysign(x)
}

/// The assembled model at one crossfall; speed enters only the lateral tyre lags.
#[derive(Debug, Clone)]
pub struct Model {
    /// The vehicle it was built from.
    pub vehicle: Vehicle,
    /// Crossfall, % (positive: the road falls to the left).
    pub crossfall_pct: f64,
    /// Names of the reduced coordinates, in order.
    pub coords: Vec<String>,
    /// Index of `y_1` (the free lateral translation) in the coordinates.
    pub y1: usize,
    /// Mass matrix from the kinetic energy.
    pub mass: DMatrix<f64>,
    /// Springs, bars, coupling roll springs and the sprung overturning terms (no tyres).
    pub stiffness: DMatrix<f64>,
    /// Linear damping: symmetric dampers, and the mean of asymmetric ones (no tyres).
    pub damping: DMatrix<f64>,
    /// Every tyre, axle by axle, left side first, inner tyre first.
    pub tyres: Vec<Tyre>,
    /// Friction and damper asymmetry (empty for a linear vehicle).
    pub nonlinear: Vec<NonlinearElement>,
    /// Contact-patch lateral displacement `y_cj` of each axle.
    pub lateral: Vec<DVector<f64>>,
    /// Relaxation length `L_j` of each axle, m.
    pub relaxation_m: Vec<f64>,
    /// Static axle loads `P0_j` at this crossfall in the tyre lags, N.
    pub axle_load_lag_n: Vec<f64>,
    /// Constant generalized forces: gravity, eccentricity, static lateral tyre forces.
    pub constant_force: DVector<f64>,
    /// Suspension springs, dampers, bars and coupling roll springs, for inspection.
    pub elements: Vec<Element>,
    /// For each coordinate: `(unit, None)` for a unit's, `(unit, Some(axle))` for an axle's.
    pub owner: Vec<(usize, Option<usize>)>,
    /// Static wheel loads at zero crossfall (the normalizers of MODEL.md 4), N.
    pub zero_crossfall_wheel_loads_n: Vec<f64>,
    /// Centripetal acceleration `V²κ` of a curve this model is on, m/s² (0: straight).
    pub centripetal_m_s2: f64,
    /// How each body's gravity enters, for geometry varying along the road (MODEL.md 7.2).
    pub body_loads: Vec<BodyLoad>,
}

/// One body's share of the specific-force terms (MODEL.md 7.2): the generalized
/// forces per unit of `g_n/g` and `g_l/g` at the body's own position along the road.
#[derive(Debug, Clone)]
pub struct BodyLoad {
    /// Distance along the road behind the first axle, m (its `D`).
    pub distance_m: f64,
    /// `∂Q/∂(g_n/g)`: normal gravity (and the eccentricity's moment).
    pub normal: DVector<f64>,
    /// `∂Q/∂(g_l/g)`: lateral gravity, and for an axle its static lateral tyre force.
    pub lateral: DVector<f64>,
    /// A unit's overturning stiffness per unit of `g_n/g` on its roll row, `−m·g·(h − h1)`.
    pub overturning: Option<(f64, DVector<f64>)>,
    /// An axle's index and static load at zero crossfall `P0⁰`, N: its lag gain
    /// `C_c·P0⁰·(g_n/g)/L` scales with `g_n/g` there.
    pub lag_axle: Option<(usize, f64)>,
}

/// `g_n/g` and `g_l/g` (MODEL.md 7.2) at crossfall `crossfall_pct` on a curve of
/// centripetal acceleration `centripetal_m_s2`: `cosΨ + (V²κ/g)·sinΨ`, `sinΨ − (V²κ/g)·cosΨ`.
pub fn specific_force(crossfall_pct: f64, centripetal_m_s2: f64) -> (f64, f64) {
    let (sin_psi, cos_psi) = (crossfall_pct / 100.0).atan().sin_cos();
    let a = centripetal_m_s2 / G_M_S2;
    (cos_psi + a * sin_psi, sin_psi - a * cos_psi)
}

/// The static equilibrium on a flat road (MODEL.md 3.5, 6.4).
#[derive(Debug, Clone, PartialEq)]
pub struct StaticState {
    /// Coordinates `q` at rest (`y_1 = 0`).
    pub q: Vec<f64>,
    /// Load of every tyre, N (the order of [`Model::tyres`]).
    pub tyre_loads_n: Vec<f64>,
    /// Load of every wheel (a side of an axle, a dual pair together), N: FL, FR, RL, RR, ….
    pub wheel_loads_n: Vec<f64>,
}

/// One in-contact linear mode.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Mode {
    /// `bounce`, `pitch`, `roll` (prefixed by the unit's name when there are several
    /// units), or `<axle>_axle_hop`, `<axle>_axle_roll`.
    pub name: String,
    /// Undamped natural frequency, Hz.
    pub frequency_hz: f64,
    /// Modal damping ratio `φᵀCφ/(2ω·φᵀMφ)` (linear suspension and tyre damping).
    pub damping_ratio: f64,
    /// Share of the mode's kinetic energy in each coordinate, in the order of [`Model::coords`].
    pub energy_share: Vec<f64>,
}

/// Anything a model can be built from: a [`Vehicle`], or the paper's flat
/// [`VehicleParams`] (checked by their own keys, then converted).
pub trait VehicleSpec {
    /// The vehicle, checked as far as its own form allows.
    fn to_vehicle(&self) -> Result<std::borrow::Cow<'_, Vehicle>>;
}

impl VehicleSpec for Vehicle {
    fn to_vehicle(&self) -> Result<std::borrow::Cow<'_, Vehicle>> {
        Ok(std::borrow::Cow::Borrowed(self))
    }
}

impl VehicleSpec for VehicleParams {
    fn to_vehicle(&self) -> Result<std::borrow::Cow<'_, Vehicle>> {
        self.validate()?;
        Ok(std::borrow::Cow::Owned(Vehicle::from(self)))
    }
}

/// The reduced-coordinate rows of a unit's full coordinates `[z, θ, φ, y]`.
struct UnitRows {
    z: DVector<f64>,
    th: DVector<f64>,
    phi: DVector<f64>,
    y: DVector<f64>,
}

impl Model {
    /// Assemble the model of a flat-form (Table 3-1 keys) vehicle, checking its keys first.
    pub fn from_params(params: &VehicleParams, crossfall_pct: f64) -> Result<Model> {
        Model::new(params, crossfall_pct)
    }

    /// Assemble the model of `vehicle` (a [`Vehicle`], or the flat [`VehicleParams`],
    /// whose own keys are checked first) on a road of crossfall `crossfall_pct`,
    /// checking the vehicle (VEHICLE_FILE.md) and its statics: every tyre loaded, the
    /// stiffness without `y_1` positive definite, static deflections within bounds.
    pub fn new(vehicle: &(impl VehicleSpec + ?Sized), crossfall_pct: f64) -> Result<Model> {
        Model::on_curve(vehicle, crossfall_pct, 0.0)
    }

    /// [`Model::new`] on a curve: `centripetal_m_s2` is `V²κ` (positive for a curve to
    /// the left), which adds to gravity as MODEL.md 7.2 says.
    pub fn on_curve(
        vehicle: &(impl VehicleSpec + ?Sized),
        crossfall_pct: f64,
        centripetal_m_s2: f64,
    ) -> Result<Model> {
        let vehicle = &*vehicle.to_vehicle()?;
        vehicle.validate()?;
        if !crossfall_pct.is_finite() || crossfall_pct.abs() > MAX_CROSSFALL_PCT {
            return Err(Error::param(
                "crossfall_pct",
                crossfall_pct,
                &format!("a crossfall within ±{MAX_CROSSFALL_PCT} %"),
            ));
        }
        // The static axle loads at zero crossfall set the static lateral tyre forces
        // and the lag gains (MODEL.md 6.3); the normal statics do not depend on them.
        if !(centripetal_m_s2.is_finite() && centripetal_m_s2.abs() <= G_M_S2) {
            return Err(Error::param(
                "curvature_1_per_m",
                format!("a centripetal acceleration V²κ of {centripetal_m_s2} m/s²"),
                "a curve whose V²κ is within ±g (lower the speed or the curvature)",
            ));
        }
        let level = assemble(vehicle, 0.0, 0.0, (1.0, 0.0), None)?;
        let level_state = level.static_state()?;
        let p0 = level.axle_loads_n(&level_state.wheel_loads_n);
        let mut model = assemble(
            vehicle,
            crossfall_pct,
            centripetal_m_s2,
            specific_force(crossfall_pct, centripetal_m_s2),
            Some(&p0),
        )?;
        model.zero_crossfall_wheel_loads_n = level_state.wheel_loads_n;
        model.check_statics()?;
        Ok(model)
    }

    /// The static wheel loads (N, in wheel order) under the uniform specific force
    /// `g_n/g = normal`, `g_l/g = lateral` (MODEL.md 7.2: a DAFC's static aggregate
    /// where the geometry varies is that of the mean `g_n`, `g_l` over its stations).
    pub fn static_wheel_loads_at_n(&self, normal: f64, lateral: f64) -> Result<Vec<f64>> {
        let p0 = self.axle_loads_n(&self.zero_crossfall_wheel_loads_n);
        let model = assemble(
            &self.vehicle,
            self.crossfall_pct,
            self.centripetal_m_s2,
            (normal, lateral),
            Some(&p0),
        )?;
        Ok(model.static_state()?.wheel_loads_n)
    }

    /// Number of reduced coordinates.
    pub fn n_coords(&self) -> usize {
        self.coords.len()
    }

    /// Index of unit `unit`'s own coordinate `motion` (`"z"`, `"th"`, `"phi"`, `"y"`),
    /// if it is free (a towed unit's `z` and `y` are eliminated by its coupling).
    pub fn unit_coord(&self, unit: usize, motion: &str) -> Option<usize> {
        let prefix = format!("{motion}_");
        (0..self.n_coords())
            .find(|&i| self.owner[i] == (unit, None) && self.coords[i].starts_with(&prefix))
    }

    /// Number of axles.
    pub fn n_axles(&self) -> usize {
        self.lateral.len()
    }

    /// Number of wheels (two per axle; a dual pair is one wheel).
    pub fn n_wheels(&self) -> usize {
        2 * self.n_axles()
    }

    /// Whether any suspension element is nonlinear (friction, asymmetric dampers).
    pub fn is_nonlinear(&self) -> bool {
        !self.nonlinear.is_empty()
    }

    /// Wheel names, `<axle>_left`, `<axle>_right`, axle by axle (the forces' columns).
    pub fn wheel_names(&self) -> Vec<String> {
        self.vehicle.wheel_names()
    }

    /// Per-axle totals of per-wheel values.
    pub fn axle_loads_n(&self, wheel_loads_n: &[f64]) -> Vec<f64> {
        wheel_loads_n.chunks(2).map(|w| w[0] + w[1]).collect()
    }

    /// Stiffness with every tyre in contact.
    pub fn contact_stiffness(&self) -> DMatrix<f64> {
        let mut k = self.stiffness.clone();
        for t in &self.tyres {
            k.ger(t.k, &t.jac, &t.jac, 1.0);
        }
        k
    }

    /// Linear damping with every tyre in contact.
    pub fn contact_damping(&self) -> DMatrix<f64> {
        let mut c = self.damping.clone();
        for t in &self.tyres {
            c.ger(t.c, &t.jac, &t.jac, 1.0);
        }
        c
    }

    /// The coordinates held in statics: all but `y_1`.
    fn kept(&self) -> Vec<usize> {
        (0..self.n_coords()).filter(|&i| i != self.y1).collect()
    }

    fn reduced_stiffness(&self) -> DMatrix<f64> {
        let k = self.contact_stiffness();
        let keep = self.kept();
        DMatrix::from_fn(keep.len(), keep.len(), |i, j| k[(keep[i], keep[j])])
    }

    /// The Cholesky factor of the stiffness without `y_1`, or why the vehicle cannot
    /// stand. A mechanism's stiffness is singular, but round-off can leave its
    /// factorization a pivot of 10⁻¹⁶ of its diagonal entry; a pivot below
    /// [`MIN_PIVOT_RATIO`] of its entry is taken for one.
    fn stiffness_factor(&self) -> Result<nalgebra::Cholesky<f64, nalgebra::Dyn>> {
        let k = self.reduced_stiffness();
        let diagonal: Vec<f64> = (0..k.nrows()).map(|i| k[(i, i)]).collect();
        let chol = k.cholesky().ok_or_else(|| self.unstable_reason())?;
        let l = chol.l_dirty();
        let singular = diagonal.iter().enumerate().any(|(i, &d)| {
            (l[(i, i)] * l[(i, i)]).partial_cmp(&(MIN_PIVOT_RATIO * d))
                != Some(std::cmp::Ordering::Greater)
        });
        if singular {
            return Err(self.unstable_reason());
        }
        Ok(chol)
    }

    /// Static equilibrium on a flat road: `Q(q, 0) = 0` with every tyre in contact and
    /// `y_1 = 0` (nothing resists it statically). Errors if a tyre would need to pull.
    pub fn static_state(&self) -> Result<StaticState> {
        let keep = self.kept();
        let chol = self.stiffness_factor()?;
        let f = DVector::from_fn(keep.len(), |i, _| self.constant_force[keep[i]]);
        let sol = chol.solve(&f);
        let mut q = vec![0.0; self.n_coords()];
        for (i, &c) in keep.iter().enumerate() {
            q[c] = sol[i];
        }
        let qv = DVector::from_column_slice(&q);
        let tyre_loads_n: Vec<f64> = self.tyres.iter().map(|t| -t.k * t.jac.dot(&qv)).collect();
        let mut wheel_loads_n = vec![0.0; self.n_wheels()];
        for (t, l) in self.tyres.iter().zip(&tyre_loads_n) {
            wheel_loads_n[t.wheel] += l;
        }
        if let Some(t) = tyre_loads_n.iter().position(|&l| l.is_nan() || l <= 0.0) {
            let (key, what) = self.tyre_key(t);
            return Err(Error::param(
                &key,
                format!("static {what} tyre load {:.1} N", tyre_loads_n[t]),
                "every tyre loaded at rest (move the axle, the CG or its eccentricity, or reduce the crossfall)",
            ));
        }
        Ok(StaticState {
            q,
            tyre_loads_n,
            wheel_loads_n,
        })
    }

    /// The file key of tyre `t`'s axle and the tyre's name (`front_right`,
    /// `drive1_left_outer`).
    fn tyre_key(&self, t: usize) -> (String, String) {
        let wheel = self.tyres[t].wheel;
        let a = self.vehicle.axles()[wheel / 2];
        let name = &self.wheel_names()[wheel];
        let pair: Vec<usize> = (0..self.tyres.len())
            .filter(|&o| self.tyres[o].wheel == wheel)
            .collect();
        let what = match pair.iter().position(|&o| o == t) {
            Some(i) if pair.len() == 2 => format!("{name}_{}", ["inner", "outer"][i]),
            _ => name.clone(),
        };
        (format!("units[{}].axles[{}]", a.unit, a.index), what)
    }

    /// Why the stiffness without `y_1` is not positive definite, as an error naming the
    /// unit: too few supports (a mechanism) or too little roll stiffness.
    fn unstable_reason(&self) -> Error {
        let v = &self.vehicle;
        let names = v.unit_names();
        for (u, unit) in v.units.iter().enumerate() {
            let couplings = usize::from(u > 0) + usize::from(u + 1 < v.units.len());
            let supports = unit.axles.len() + couplings;
            if supports < 2 {
                return Error::param(
                    &format!("units[{u}].axles"),
                    format!("{} axle(s) and {couplings} coupling(s)", unit.axles.len()),
                    &format!(
                        "at least two supports (axles or couplings) under unit {}: on one it has no stiffness in pitch",
                        names[u]
                    ),
                );
            }
        }
        // A coupling carries one vertical force between its two units: a chain of
        // `u` units has `2u` heights and pitches, `u − 1` couplings, and needs the
        // other `u + 1` held by axles.
        let axles: usize = v.units.iter().map(|u| u.axles.len()).sum();
        if axles < v.units.len() + 1 {
            return Error::param(
                "units",
                format!("{axles} axle(s) under {} units", v.units.len()),
                &format!(
                    "at least {} axles: each unit needs two supports, and a coupling supports only one of the two units it joins (this vehicle is a mechanism, free to pitch at its couplings)",
                    v.units.len() + 1
                ),
            );
        }
        // A unit that cannot stand on its own axles and tyres with the other
        // units held: its block of the stiffness (its own and its axles'
        // coordinates) is not positive definite either.
        let k = self.contact_stiffness();
        for u in 0..v.units.len() {
            let own: Vec<usize> = self
                .kept()
                .into_iter()
                .filter(|&i| self.owner[i].0 == u)
                .collect();
            let block = DMatrix::from_fn(own.len(), own.len(), |i, j| k[(own[i], own[j])]);
            if own.is_empty() || block.cholesky().is_some() {
                continue;
            }
            return self.roll_unstable(u, "on its own axles");
        }
        // Units each stable on their own axles but not together (through their
        // couplings' roll stiffness): no one unit is to blame, so each one's
        // overturning moment is given.
        let moments: Vec<String> = v
            .units
            .iter()
            .zip(&names)
            .map(|(unit, name)| {
                let m = unit.mass_kg * G_M_S2 * (unit.cg_height_m - unit.roll_axis_height_m);
                format!("{name} {}", moment_text(m))
            })
            .collect();
        Error::param(
            "units",
            "a stiffness matrix that is not positive definite",
            &format!(
                "a vehicle stable in roll at rest: the springs, bars, tyres and couplings must out-stiffen the units' overturning moments m·g·(h − h_r) ({} N·m/rad; each unit stands on its own axles, the coupled vehicle does not: stiffer couplings in roll, springs or bars, or lower CGs)",
                moments.join(", ")
            ),
        )
    }

    /// The error naming unit `u` as unstable in roll (`how`), at its CG height.
    fn roll_unstable(&self, u: usize, how: &str) -> Error {
        let unit = &self.vehicle.units[u];
        let overturning = unit.mass_kg * G_M_S2 * (unit.cg_height_m - unit.roll_axis_height_m);
        Error::param(
            &format!("units[{u}].cg_height_m"),
            unit.cg_height_m,
            &format!(
                "unit {} stable in roll {how}: its springs, anti-roll bars and tyres (and coupling) must out-stiffen its overturning moment m·g·(h − h_r) = {} N·m/rad (stiffer or wider springs, anti-roll bars, a stiffer coupling in roll, or a lower CG)",
                self.vehicle.unit_names()[u],
                moment_text(overturning)
            ),
        )
    }

    /// Static tyre and spring deflections within physical bounds (a typo such as 1 N/m
    /// for 1e6 N/m is refused, naming the key).
    fn check_statics(&self) -> Result<()> {
        let s = self.static_state()?;
        let refs = self.vehicle.axles();
        for (t, tyre) in self.tyres.iter().enumerate() {
            let d = s.tyre_loads_n[t] / tyre.k;
            if d > MAX_TYRE_DEFLECTION_M {
                let a = refs[tyre.wheel / 2];
                return Err(Error::param(
                    &format!(
                        "units[{}].axles[{}].tyre_stiffness_n_per_m",
                        a.unit, a.index
                    ),
                    tyre.k,
                    &format!(
                        "a stiffness that holds the static tyre load of {:.0} N within {MAX_TYRE_DEFLECTION_M} m (at least {:.0} N/m; this one deflects {d:.3} m)",
                        s.tyre_loads_n[t],
                        s.tyre_loads_n[t] / MAX_TYRE_DEFLECTION_M
                    ),
                ));
            }
        }
        let q = DVector::from_column_slice(&s.q);
        for e in self
            .elements
            .iter()
            .filter(|e| e.name.starts_with("spring_"))
        {
            let ext = e.jac.dot(&q);
            if ext.abs() > MAX_SPRING_DEFLECTION_M {
                let j = self.spring_axle(&e.name);
                let a = refs[j];
                return Err(Error::param(
                    &format!("units[{}].axles[{}].spring_n_per_m", a.unit, a.index),
                    a.axle.spring_n_per_m,
                    &format!(
                        "a spring that holds its static load within {MAX_SPRING_DEFLECTION_M} m (this one deflects {:.3} m)",
                        ext.abs()
                    ),
                ));
            }
        }
        Ok(())
    }

    fn spring_axle(&self, name: &str) -> usize {
        let names = self.vehicle.axle_names();
        names
            .iter()
            .position(|a| name.starts_with(&format!("spring_{a}_")))
            .unwrap_or(0)
    }

    /// How the static equilibrium moves with the road (MODEL.md 7.1): column `w` is
    /// `∂q/∂r_w`, per metre of road under wheel `w` (both tyres of a dual pair), with
    /// `y_1` held at 0. The equilibrium on a road `r` is `q_static + G·r`.
    pub fn road_gain(&self) -> Result<DMatrix<f64>> {
        let keep = self.kept();
        let chol = self.stiffness_factor()?;
        let mut gain = DMatrix::zeros(self.n_coords(), self.n_wheels());
        for w in 0..self.n_wheels() {
            let mut f = DVector::zeros(keep.len());
            for t in self.tyres.iter().filter(|t| t.wheel == w) {
                for (i, &c) in keep.iter().enumerate() {
                    f[i] += t.k * t.jac[c];
                }
            }
            let sol = chol.solve(&f);
            for (i, &c) in keep.iter().enumerate() {
                gain[(c, w)] = sol[i];
            }
        }
        Ok(gain)
    }

    /// The in-contact undamped modes (generalized eigenproblem of `K`, `M`), lowest
    /// first, without the free lateral translation (0 Hz).
    pub fn modes(&self) -> Result<Vec<Mode>> {
        let n = self.n_coords();
        let linv = self.mass_factor_inverse()?;
        let k = self.contact_stiffness();
        let c = self.contact_damping();
        let a = &linv * &k * linv.transpose();
        let a = (&a + a.transpose()) * 0.5;
        let eig = a.symmetric_eigen();
        let scale = k.norm() / self.mass.norm();
        let unit_names = self.vehicle.unit_names();
        let axle_names = self.vehicle.axle_names();
        let several = self.vehicle.units.len() > 1;
        let mut modes = Vec::new();
        for idx in 0..n {
            let lambda = eig.eigenvalues[idx];
            let shape = linv.transpose() * eig.eigenvectors.column(idx);
            let m_shape = &self.mass * &shape;
            let modal_mass = shape.dot(&m_shape);
            let share: Vec<f64> = (0..n).map(|i| shape[i] * m_shape[i] / modal_mass).collect();
            let lateral: f64 = (0..n)
                .filter(|&i| self.coords[i].starts_with("y_"))
                .map(|i| share[i])
                .sum();
            if lateral > 0.5 && lambda.abs() < 1e-6 * scale {
                continue; // free lateral translation
            }
            let omega = lambda.max(0.0).sqrt();
            let dominant = (0..n)
                .max_by(|&i, &j| share[i].abs().total_cmp(&share[j].abs()))
                .expect("at least one coordinate");
            let kind = self.coords[dominant].split('_').next().unwrap_or("");
            let name = match self.owner[dominant] {
                (u, None) => {
                    let motion = match kind {
                        "z" => "bounce",
                        "phi" => "pitch",
                        _ => "roll",
                    };
                    if several {
                        format!("{}_{motion}", unit_names[u])
                    } else {
                        motion.to_string()
                    }
                }
                (_, Some(j)) => {
                    let motion = if kind == "z" { "hop" } else { "roll" };
                    format!("{}_axle_{motion}", axle_names[j])
                }
            };
            let zeta = if omega > 0.0 {
                shape.dot(&(&c * &shape)) / (2.0 * omega * modal_mass)
            } else {
                0.0
            };
            modes.push(Mode {
                name,
                frequency_hz: omega / (2.0 * std::f64::consts::PI),
                damping_ratio: zeta,
                energy_share: share,
            });
        }
        modes.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
        // Two modes dominated by one coordinate (a unit's roll, coupled two ways):
        // the higher ones get `_2`, `_3`, … so every name is a key.
        for i in 1..modes.len() {
            let base = modes[i].name.clone();
            let same = modes[..i]
                .iter()
                .filter(|m| m.name == base || m.name.starts_with(&format!("{base}_")))
                .count();
            if same > 0 {
                modes[i].name = format!("{base}_{}", same + 1);
            }
        }
        Ok(modes)
    }

    /// `L⁻¹` of the mass matrix's Cholesky factor `M = L·Lᵀ`: the change of
    /// coordinates that makes the eigenproblem of `K`, `M` symmetric.
    pub fn mass_factor_inverse(&self) -> Result<DMatrix<f64>> {
        let chol = self
            .mass
            .clone()
            .cholesky()
            .ok_or_else(|| Error::Numerical {
                reason: "mass matrix not positive definite".into(),
            })?;
        chol.l().try_inverse().ok_or_else(|| Error::Numerical {
            reason: "singular mass matrix".into(),
        })
    }

    /// Static wheel loads at zero crossfall (FL, FR, RL, RR, …), N.
    pub fn zero_crossfall_loads_n(vehicle: &(impl VehicleSpec + ?Sized)) -> Result<Vec<f64>> {
        Ok(Model::new(vehicle, 0.0)?.zero_crossfall_wheel_loads_n)
    }
}

/// Build the model at `crossfall_pct`; `p0_level_n` are the axles' static loads at
/// zero crossfall (None: no static lateral tyre forces, lag gains 0 — for the level
/// statics that find them).
fn assemble(
    vehicle: &Vehicle,
    crossfall_pct: f64,
    centripetal_m_s2: f64,
    (cos_psi, sin_psi): (f64, f64),
    p0_level_n: Option<&[f64]>,
) -> Result<Model> {
    let v = vehicle;
    // `(cos_psi, sin_psi)` are `g_n/g`, `g_l/g` (MODEL.md 7.2); on a straight road
    // exactly `cosΨ`, `sinΨ`, the names of sections 3 and 6.
    let g = G_M_S2;
    let stations = v.axle_stations_m();
    let origins = v.unit_origins_m();
    let mut body_loads = Vec::new();
    let n_units = v.units.len();
    let axle_refs = v.axles();
    let axle_names = v.axle_names();
    let unit_names = v.unit_names();

    // Reduced coordinates: unit 1 [z, θ, φ, y], each towed unit [θ, φ], then every
    // axle [z, θ]; numbered with the motions a left/right mirror keeps (`z`, `φ`)
    // first and those it reverses (`θ`, `y`) after them, each part in that order, so
    // a mirror-symmetric step reads each half of the state as whole ranges
    // (`sim::mirror`).
    let mut listed: Vec<(String, (usize, Option<usize>))> = Vec::new();
    for (u, name) in unit_names.iter().enumerate() {
        let motions: &[&str] = if u == 0 {
            &["z", "th", "phi", "y"]
        } else {
            &["th", "phi"]
        };
        for c in motions {
            listed.push((format!("{c}_{name}"), (u, None)));
        }
    }
    for (j, a) in axle_refs.iter().enumerate() {
        for c in ["z", "th"] {
            listed.push((format!("{c}_{}", axle_names[j]), (a.unit, Some(j))));
        }
    }
    let kept_by_mirror = |name: &str| name.starts_with("z_") || name.starts_with("phi_");
    let n_even = listed.iter().filter(|(c, _)| kept_by_mirror(c)).count();
    let (mut next_even, mut next_odd) = (0, n_even);
    let index: Vec<usize> = listed
        .iter()
        .map(|(c, _)| {
            let slot = if kept_by_mirror(c) {
                &mut next_even
            } else {
                &mut next_odd
            };
            *slot += 1;
            *slot - 1
        })
        .collect();
    let mut coords = vec![String::new(); listed.len()];
    let mut owner = vec![(0, None); listed.len()];
    for ((c, o), &i) in listed.iter().zip(&index) {
        coords[i] = c.clone();
        owner[i] = *o;
    }
    // The listed positions of each unit's and axle's coordinates, in the numbering.
    let mut unit_free = Vec::new(); // (θ, φ, Some((z, y)) for the first unit)
    let mut at = 0;
    for u in 0..n_units {
        if u == 0 {
            unit_free.push((index[1], index[2], Some((index[0], index[3]))));
            at += 4;
        } else {
            unit_free.push((index[at], index[at + 1], None));
            at += 2;
        }
    }
    let axle_coord: Vec<(usize, usize)> = (0..axle_refs.len())
        .map(|j| (index[at + 2 * j], index[at + 2 * j + 1]))
        .collect();
    let n = coords.len();
    let e = |i: usize| {
        let mut r = DVector::zeros(n);
        r[i] = 1.0;
        r
    };

    // Rows of T: each unit's full coordinates through the coupling constraints.
    let mut units: Vec<UnitRows> = Vec::with_capacity(n_units);
    for (u, unit) in v.units.iter().enumerate() {
        let (th, phi, first) = unit_free[u];
        let rows = match first {
            Some((z, y)) => UnitRows {
                z: e(z),
                th: e(th),
                phi: e(phi),
                y: e(y),
            },
            None => {
                let c = &v.couplings[u - 1];
                let prev = &units[u - 1];
                let pu = &v.units[u - 1];
                // normal: z_u − x_cf·φ_u = z_{u+1} − x_cb·φ_{u+1}
                let z = &prev.z - c.front_x_m * &prev.phi + c.rear_x_m * e(phi);
                // lateral at the coupling point, height h_c
                let lever_prev =
                    c.height_m - pu.roll_axis_height_m - pu.roll_axis_slope * c.front_x_m;
                let lever =
                    c.height_m - unit.roll_axis_height_m - unit.roll_axis_slope * c.rear_x_m;
                let y = &prev.y + lever_prev * &prev.th - lever * e(th);
                UnitRows {
                    z,
                    th: e(th),
                    phi: e(phi),
                    y,
                }
            }
        };
        units.push(rows);
    }

    let mut mass = DMatrix::zeros(n, n);
    let mut constant_force = DVector::zeros(n);
    let mut stiffness = DMatrix::zeros(n, n);
    let add_inertia = |m: &mut DMatrix<f64>, k: f64, row: &DVector<f64>| m.ger(k, row, row, 1.0);
    for (u, unit) in v.units.iter().enumerate() {
        let r = &units[u];
        let dh = unit.cg_height_m - unit.roll_axis_height_m;
        let cg_lateral = &r.y + dh * &r.th;
        add_inertia(&mut mass, unit.mass_kg, &r.z);
        add_inertia(&mut mass, unit.mass_kg, &cg_lateral);
        add_inertia(&mut mass, unit.roll_inertia_kg_m2, &r.th);
        add_inertia(
            &mut mass,
            unit.pitch_inertia_kg_m2 + unit.mass_kg * dh * dh,
            &r.phi,
        );
        // Gravity: normal on the CG (at lateral E_u: `z − E·θ`), lateral on the CG.
        let weight = unit.mass_kg * g;
        constant_force.axpy(-weight * cos_psi, &r.z, 1.0);
        constant_force.axpy(weight * cos_psi * unit.lateral_offset_m, &r.th, 1.0);
        constant_force.axpy(weight * sin_psi, &cg_lateral, 1.0);
        // Overturning `+m·g·cosΨ·(h − h1)·θ`: a negative stiffness on θ.
        stiffness.ger(-weight * cos_psi * dh, &r.th, &r.th, 1.0);
        body_loads.push(BodyLoad {
            distance_m: stations[0] - origins[u],
            normal: -weight * &r.z + weight * unit.lateral_offset_m * &r.th,
            lateral: weight * &cg_lateral,
            overturning: Some((-weight * dh, r.th.clone())),
            lag_axle: None,
        });
    }

    let mut elements: Vec<Element> = Vec::new();
    let mut nonlinear = Vec::new();
    let mut tyres = Vec::new();
    let mut lateral = Vec::new();
    let mut relaxation_m = Vec::new();
    let mut axle_load_lag_n = Vec::new();
    let mut damping = DMatrix::zeros(n, n);
    // Extension rows per axle and side, for the load-sharing springs.
    let mut extension: Vec<[DVector<f64>; 2]> = Vec::new();
    for (j, a) in axle_refs.iter().enumerate() {
        let ax = a.axle;
        let unit = &v.units[a.unit];
        let r = &units[a.unit];
        let (zj, thj) = (e(axle_coord[j].0), e(axle_coord[j].1));
        let name = &axle_names[j];
        // Lateral motion of the roll centre, the axle CG and the contact patches.
        let y_rc = &r.y
            + (ax.roll_centre_height_m - unit.roll_axis_height_m - unit.roll_axis_slope * ax.x_m)
                * &r.th;
        let axle_lateral = &y_rc - (ax.roll_centre_height_m - ax.cg_height_m) * &thj;
        add_inertia(&mut mass, ax.mass_kg, &zj);
        add_inertia(&mut mass, ax.mass_kg, &axle_lateral);
        add_inertia(&mut mass, ax.roll_inertia_kg_m2, &thj);
        let weight = ax.mass_kg * g;
        constant_force.axpy(-weight * cos_psi, &zj, 1.0);
        constant_force.axpy(weight * sin_psi, &axle_lateral, 1.0);

        let (c_ext, c_comp) = ax.dampers_n_s_per_m();
        let c_mean = 0.5 * (c_ext + c_comp);
        let mut ext_rows = [DVector::zeros(n), DVector::zeros(n)];
        for (side, sign, word) in [(0, -1.0, "left"), (1, 1.0, "right")] {
            // e = (z_u ∓ S θ_u − x φ_u) − (z_j ∓ S θ_j); the left side takes the minus.
            let s = ax.half_spring_track_m;
            let ext = &r.z + sign * s * &r.th - ax.x_m * &r.phi - &zj - sign * s * &thj;
            damping.ger(c_mean, &ext, &ext, 1.0);
            elements.push(Element {
                name: format!("damper_{name}_{word}"),
                jac: ext.clone(),
                k: 0.0,
                c: c_mean,
            });
            if c_ext != c_comp {
                nonlinear.push(NonlinearElement {
                    name: format!("damper_{name}_{word}"),
                    jac: ext.clone(),
                    law: Law::DamperAsymmetry {
                        difference_n_s_per_m: c_ext - c_comp,
                    },
                });
            }
            if ax.friction_n > 0.0 {
                nonlinear.push(NonlinearElement {
                    name: format!("friction_{name}_{word}"),
                    jac: ext.clone(),
                    law: Law::Friction {
                        force_n: ax.friction_n,
                        velocity_m_per_s: ax.friction_velocity_m_per_s,
                    },
                });
            }
            for offset in ax.tyre_offsets_m() {
                tyres.push(Tyre {
                    jac: &zj + sign * offset * &thj,
                    k: ax.tyre_stiffness_n_per_m,
                    c: ax.tyre_damping_n_s_per_m,
                    wheel: 2 * j + side,
                });
            }
            ext_rows[side] = ext;
        }
        extension.push(ext_rows);
        let bar = &r.th - &thj;
        stiffness.ger(ax.anti_roll_n_m_per_rad, &bar, &bar, 1.0);
        elements.push(Element {
            name: format!("bar_{name}"),
            jac: bar,
            k: ax.anti_roll_n_m_per_rad,
            c: 0.0,
        });
        // Lateral tyre force at the contact patches: static part −P0⁰·sinΨ (= −P0·tanΨ),
        // the lag with gain C_c·P0, P0 = P0⁰·cosΨ (MODEL.md 6.3).
        let y_c = &y_rc - ax.roll_centre_height_m * &thj;
        let p0 = p0_level_n.map_or(0.0, |p| p[j]);
        constant_force.axpy(-p0 * sin_psi, &y_c, 1.0);
        body_loads.push(BodyLoad {
            distance_m: stations[0] - stations[j],
            normal: -weight * &zj,
            lateral: weight * &axle_lateral - p0 * &y_c,
            overturning: None,
            lag_axle: Some((j, p0)),
        });
        lateral.push(y_c);
        relaxation_m.push(ax.relaxation_length_m);
        axle_load_lag_n.push(p0 * cos_psi);
    }

    // Springs: an axle's own per side, or a load-sharing group's one spring of
    // stiffness n·k on the group's mean extension (MODEL.md 6.3).
    for u in 0..v.units.len() {
        let members = |j: usize| -> Vec<usize> {
            let a = &axle_refs[j].axle.load_sharing_group;
            (0..axle_refs.len())
                .filter(|&m| axle_refs[m].unit == u && &axle_refs[m].axle.load_sharing_group == a)
                .collect()
        };
        let mut done = Vec::new();
        for j in (0..axle_refs.len()).filter(|&j| axle_refs[j].unit == u) {
            let ax = axle_refs[j].axle;
            let group = if ax.load_sharing_group.is_empty() {
                vec![j]
            } else {
                members(j)
            };
            if done.contains(&group[0]) {
                continue;
            }
            done.push(group[0]);
            let count = group.len() as f64;
            for (side, word) in [(0, "left"), (1, "right")] {
                let mut mean = DVector::zeros(n);
                for &m in &group {
                    mean += &extension[m][side];
                }
                mean /= count;
                let k = count * ax.spring_n_per_m;
                stiffness.ger(k, &mean, &mean, 1.0);
                elements.push(Element {
                    name: format!("spring_{}_{word}", axle_names[group[0]]),
                    jac: mean,
                    k,
                    c: 0.0,
                });
            }
        }
    }
    // Coupling roll springs.
    for (c, coupling) in v.couplings.iter().enumerate() {
        let rel = &units[c].th - &units[c + 1].th;
        stiffness.ger(coupling.roll_stiffness_n_m_per_rad, &rel, &rel, 1.0);
        elements.push(Element {
            name: format!("coupling{}_roll", c + 1),
            jac: rel,
            k: coupling.roll_stiffness_n_m_per_rad,
            c: 0.0,
        });
    }
    let y1 = unit_free[0].2.expect("the first unit has z and y").1;
    Ok(Model {
        vehicle: v.clone(),
        crossfall_pct,
        coords,
        y1,
        mass,
        stiffness,
        damping,
        tyres,
        nonlinear,
        lateral,
        relaxation_m,
        axle_load_lag_n,
        constant_force,
        elements,
        owner,
        zero_crossfall_wheel_loads_n: Vec::new(),
        centripetal_m_s2,
        body_loads,
    })
}

#[cfg(test)]
mod tests {
    use super::{Law, tanh_by_exp};

    /// Within a few 10⁻¹⁶ of the library's `tanh` everywhere (absolute), odd, and
    /// exactly ±1 and 0 at the ends and the middle.
    #[test]
    fn tanh_by_exp_is_tanh_to_rounding() {
        let mut worst = 0.0f64;
        for i in -40_000..=40_000 {
            // From 10⁻⁶, dense near 0 (where `1 − e` cancels), out to ±400.
            let x = 1e-3 * i as f64 * (i as f64 / 4000.0).abs().max(1e-3);
            let t = tanh_by_exp(x);
            worst = worst.max((t - x.tanh()).abs());
            assert_eq!(t.to_bits(), (-tanh_by_exp(-x)).to_bits(), "odd at {x}");
            assert!(t.abs() <= 1.0);
        }
        assert!(worst <= 4.5e-16, "worst {worst:e}");
        assert_eq!(tanh_by_exp(0.0), 0.0);
        assert_eq!(tanh_by_exp(40.0), 1.0);
        assert_eq!(tanh_by_exp(f64::NEG_INFINITY), -1.0);
        assert!(tanh_by_exp(f64::NAN).is_nan());
        // The friction law's force and slope at one rate, by hand.
        let law = Law::Friction {
            force_n: 10_000.0,
            velocity_m_per_s: 0.01,
        };
        let (f, s) = law.force_and_slope(0.005);
        let t = 0.5f64.tanh();
        assert!((f + 10_000.0 * t).abs() < 1e-11);
        assert!((s + 1e6 * (1.0 - t * t)).abs() < 1e-6);
    }
}
