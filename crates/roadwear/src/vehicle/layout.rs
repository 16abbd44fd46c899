//! A vehicle of any layout (MODEL.md 6.1): units front to back, their axles, the
//! couplings between them. Field names are the keys of a vehicle file
//! (VEHICLE_FILE.md), so a file deserializes straight into these types.

use super::VehicleParams;
use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// Default cornering coefficient `C_c`, rad⁻¹ (MODEL.md 3.1).
pub const DEFAULT_CORNERING_PER_RAD: f64 = 6.0;
/// Default regularizing velocity of Coulomb friction `v_c`, m/s (MODEL.md 6.1).
pub const DEFAULT_FRICTION_VELOCITY_M_PER_S: f64 = 0.01;

/// A vehicle: a chain of units joined by couplings (MODEL.md 6.1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vehicle {
    /// Free text.
    #[serde(default)]
    pub name: String,
    /// `C_c`: lateral force per unit vertical load per radian of slip, one per vehicle.
    #[serde(default = "default_cornering")]
    pub cornering_coefficient_per_rad: f64,
    /// Units front to back (one for a rigid truck).
    pub units: Vec<Unit>,
    /// One coupling per pair of consecutive units, in order.
    #[serde(default)]
    pub couplings: Vec<Coupling>,
}

/// A sprung body (MODEL.md 6.1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Unit {
    /// Its name (`truck`, `tractor`, `semitrailer`, …).
    #[serde(default)]
    pub name: String,
    /// Sprung mass `m_u`, kg.
    pub mass_kg: f64,
    /// Roll inertia `I_r,u` about the CG, kg·m².
    pub roll_inertia_kg_m2: f64,
    /// Pitch inertia `I_p,u` about the CG, kg·m².
    pub pitch_inertia_kg_m2: f64,
    /// CG height `h_u`, m.
    pub cg_height_m: f64,
    /// Roll-axis height at the CG station `h1_u`, m.
    pub roll_axis_height_m: f64,
    /// Roll-axis slope `s_u`, rise per metre forward.
    #[serde(default)]
    pub roll_axis_slope: f64,
    /// Lateral CG eccentricity `E_u`, m (positive to the left).
    #[serde(default)]
    pub lateral_offset_m: f64,
    /// Axles front to back.
    #[serde(default)]
    pub axles: Vec<Axle>,
}

/// An axle with its tyres and its suspension per side (MODEL.md 6.1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axle {
    /// Its name: the forces' column prefix (`front`, `steer`, `drive1`, …).
    #[serde(default)]
    pub name: String,
    /// Station from the unit's CG, m, positive forward.
    pub x_m: f64,
    /// Axle mass `m_j`, kg.
    pub mass_kg: f64,
    /// Roll inertia `I_j` about the axle CG, kg·m².
    pub roll_inertia_kg_m2: f64,
    /// `T_j`: half track of the tyre, or of the centre of a dual pair, m.
    pub half_track_m: f64,
    /// `S_j`: half spring track, m.
    pub half_spring_track_m: f64,
    /// Roll-centre height `h1_j`, m.
    pub roll_centre_height_m: f64,
    /// Axle CG height `h2_j`, m.
    pub cg_height_m: f64,
    /// Tyres per side `n_j`: 1, or 2 for duals.
    #[serde(default = "one")]
    pub tyres_per_side: u32,
    /// Dual spacing `d_j`, centre to centre, m (needed when `tyres_per_side = 2`).
    #[serde(default)]
    pub dual_spacing_m: Option<f64>,
    /// Per-tyre vertical stiffness `k_t,j`, N/m.
    pub tyre_stiffness_n_per_m: f64,
    /// Per-tyre vertical damping `c_t,j`, N·s/m.
    #[serde(default)]
    pub tyre_damping_n_s_per_m: f64,
    /// Tyre relaxation length `L_j`, m.
    #[serde(default = "one_f64")]
    pub relaxation_length_m: f64,
    /// Suspension spring `k_j` per side, N/m.
    pub spring_n_per_m: f64,
    /// Symmetric damper `c_j` per side, N·s/m (or the pair below).
    #[serde(default)]
    pub damping_n_s_per_m: Option<f64>,
    /// Damper in extension `c_ext,j` per side, N·s/m.
    #[serde(default)]
    pub damping_extension_n_s_per_m: Option<f64>,
    /// Damper in compression `c_comp,j` per side, N·s/m.
    #[serde(default)]
    pub damping_compression_n_s_per_m: Option<f64>,
    /// Coulomb friction `F_c` per side, N (leaf springs).
    #[serde(default)]
    pub friction_n: f64,
    /// Regularizing velocity `v_c` of the friction, m/s.
    #[serde(default = "default_friction_velocity")]
    pub friction_velocity_m_per_s: f64,
    /// Anti-roll bar `R_j`, N·m/rad.
    #[serde(default)]
    pub anti_roll_n_m_per_rad: f64,
    /// Load-sharing group: axles of one unit with the same non-empty name share load.
    #[serde(default)]
    pub load_sharing_group: String,
}

/// A fifth wheel and kingpin between two consecutive units (MODEL.md 6.1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Coupling {
    /// `x_cf`: fifth wheel on the towing unit, from its CG, m (positive forward).
    pub front_x_m: f64,
    /// `x_cb`: kingpin on the towed unit, from its CG, m (positive forward).
    pub rear_x_m: f64,
    /// Coupling height `h_c`, m.
    pub height_m: f64,
    /// Roll stiffness `K_c`, N·m/rad.
    pub roll_stiffness_n_m_per_rad: f64,
}

fn default_cornering() -> f64 {
    DEFAULT_CORNERING_PER_RAD
}
fn default_friction_velocity() -> f64 {
    DEFAULT_FRICTION_VELOCITY_M_PER_S
}
fn one() -> u32 {
    1
}
fn one_f64() -> f64 {
    1.0
}

impl Axle {
    /// Damper coefficients per side in extension and in compression, N·s/m.
    pub fn dampers_n_s_per_m(&self) -> (f64, f64) {
        match (
            self.damping_n_s_per_m,
            self.damping_extension_n_s_per_m,
            self.damping_compression_n_s_per_m,
        ) {
            (Some(c), _, _) => (c, c),
            (None, e, c) => (e.unwrap_or(0.0), c.unwrap_or(0.0)),
        }
    }

    /// Whether its suspension is nonlinear: friction or a damper that differs by direction.
    pub fn is_nonlinear(&self) -> bool {
        let (e, c) = self.dampers_n_s_per_m();
        self.friction_n > 0.0 || e != c
    }

    /// The lateral offsets of its tyres on one side from the axle centre, m
    /// (one tyre at `T_j`, or a dual pair at `T_j ∓ d_j/2`, inner first).
    pub fn tyre_offsets_m(&self) -> Vec<f64> {
        if self.tyres_per_side == 2 {
            let d = self.dual_spacing_m.unwrap_or(0.0);
            vec![self.half_track_m - d / 2.0, self.half_track_m + d / 2.0]
        } else {
            vec![self.half_track_m]
        }
    }
}

impl From<&VehicleParams> for Vehicle {
    /// The paper's flat form (VEHICLE_FILE.md): one unit with two single-tyre axles,
    /// `front` at `x = a` and `rear` at `x = −b`, linear suspensions, the roll axis
    /// through both roll centres.
    fn from(p: &VehicleParams) -> Vehicle {
        let w = p.wheelbase_m();
        let axle = |name: &str, x, m, i, t, s, h1, h2, kt, ct, l, k, c, r| Axle {
            name: name.into(),
            x_m: x,
            mass_kg: m,
            roll_inertia_kg_m2: i,
            half_track_m: t,
            half_spring_track_m: s,
            roll_centre_height_m: h1,
            cg_height_m: h2,
            tyres_per_side: 1,
            dual_spacing_m: None,
            tyre_stiffness_n_per_m: kt,
            tyre_damping_n_s_per_m: ct,
            relaxation_length_m: l,
            spring_n_per_m: k,
            damping_n_s_per_m: Some(c),
            damping_extension_n_s_per_m: None,
            damping_compression_n_s_per_m: None,
            friction_n: 0.0,
            friction_velocity_m_per_s: DEFAULT_FRICTION_VELOCITY_M_PER_S,
            anti_roll_n_m_per_rad: r,
            load_sharing_group: String::new(),
        };
        Vehicle {
            name: String::new(),
            cornering_coefficient_per_rad: p.c_c,
            units: vec![Unit {
                name: "truck".into(),
                mass_kg: p.m_s,
                roll_inertia_kg_m2: p.i_sr,
                pitch_inertia_kg_m2: p.i_sp,
                cg_height_m: p.h,
                roll_axis_height_m: p.h1_m(),
                roll_axis_slope: (p.h1f - p.h1r) / w,
                lateral_offset_m: p.e_s,
                axles: vec![
                    axle(
                        "front", p.a, p.m_uf, p.i_uf, p.t_f, p.s_f, p.h1f, p.h2f, p.k_tf, p.c_tf,
                        p.l_f, p.k_f, p.c_f, p.r_f,
                    ),
                    axle(
                        "rear", -p.b, p.m_ur, p.i_ur, p.t_r, p.s_r, p.h1r, p.h2r, p.k_tr, p.c_tr,
                        p.l_r, p.k_r, p.c_r, p.r_r,
                    ),
                ],
            }],
            couplings: Vec::new(),
        }
    }
}

impl From<VehicleParams> for Vehicle {
    fn from(p: VehicleParams) -> Vehicle {
        Vehicle::from(&p)
    }
}

impl From<&Vehicle> for Vehicle {
    fn from(v: &Vehicle) -> Vehicle {
        v.clone()
    }
}

impl Default for Vehicle {
    /// The paper's truck (Table 3-1).
    fn default() -> Vehicle {
        Vehicle::from(&VehicleParams::default())
    }
}

/// One axle of the whole vehicle, with where it is.
#[derive(Debug, Clone, Copy)]
pub struct AxleRef<'a> {
    /// Index of its unit.
    pub unit: usize,
    /// Index within its unit.
    pub index: usize,
    /// The axle.
    pub axle: &'a Axle,
}

impl Vehicle {
    /// Every axle front to back, with its unit.
    pub fn axles(&self) -> Vec<AxleRef<'_>> {
        self.units
            .iter()
            .enumerate()
            .flat_map(|(u, unit)| {
                unit.axles.iter().enumerate().map(move |(i, axle)| AxleRef {
                    unit: u,
                    index: i,
                    axle,
                })
            })
            .collect()
    }

    /// Axle names front to back (unnamed ones get `axle1`, `axle2`, … by position).
    pub fn axle_names(&self) -> Vec<String> {
        self.axles()
            .iter()
            .enumerate()
            .map(|(n, a)| {
                if a.axle.name.is_empty() {
                    format!("axle{}", n + 1)
                } else {
                    a.axle.name.clone()
                }
            })
            .collect()
    }

    /// Wheel names, `<axle>_left`, `<axle>_right`, axle by axle (the forces' columns).
    pub fn wheel_names(&self) -> Vec<String> {
        self.axle_names()
            .iter()
            .flat_map(|a| [format!("{a}_left"), format!("{a}_right")])
            .collect()
    }

    /// Unit names front to back (unnamed ones get `unit1`, …).
    pub fn unit_names(&self) -> Vec<String> {
        self.units
            .iter()
            .enumerate()
            .map(|(n, u)| {
                if u.name.is_empty() {
                    format!("unit{}", n + 1)
                } else {
                    u.name.clone()
                }
            })
            .collect()
    }

    /// Station of every axle's roll centre along the vehicle from the first unit's CG,
    /// m (positive forward), through the couplings.
    pub fn axle_stations_m(&self) -> Vec<f64> {
        let origins = self.unit_origins_m();
        self.axles()
            .iter()
            .map(|a| origins[a.unit] + a.axle.x_m)
            .collect()
    }

    /// Where each unit's CG is along the vehicle from the first unit's CG, m.
    pub fn unit_origins_m(&self) -> Vec<f64> {
        let mut origins = vec![0.0];
        for (u, c) in self.couplings.iter().enumerate().take(self.units.len() - 1) {
            origins.push(origins[u] + c.front_x_m - c.rear_x_m);
        }
        origins
    }

    /// `D_j`: distance along the road from the first axle back to each axle, m (MODEL.md 6.4).
    pub fn axle_distances_m(&self) -> Vec<f64> {
        let x = self.axle_stations_m();
        x.iter().map(|xj| x[0] - xj).collect()
    }

    /// `D_last`: from the first axle to the last, m (the paper's wheelbase for a 4x2).
    pub fn length_m(&self) -> f64 {
        self.axle_distances_m().last().copied().unwrap_or(0.0)
    }

    /// Mean half tyre track `mean(T_j)` over the axles, m (MODEL.md 7.1's cross-slope test).
    pub fn mean_half_track_m(&self) -> f64 {
        let a = self.axles();
        a.iter().map(|a| a.axle.half_track_m).sum::<f64>() / a.len().max(1) as f64
    }

    /// Whether any suspension is nonlinear (friction, asymmetric dampers).
    pub fn is_nonlinear(&self) -> bool {
        self.axles().iter().any(|a| a.axle.is_nonlinear())
    }

    /// Check the layout and every value (VEHICLE_FILE.md): errors name the key as a
    /// path (`units[0].axles[1].spring_n_per_m`). Statics are checked by the model.
    pub fn validate(&self) -> Result<()> {
        let c = self.cornering_coefficient_per_rad;
        positive("cornering_coefficient_per_rad", c)?;
        if self.units.is_empty() {
            return Err(Error::param("units", "none", "at least one unit"));
        }
        if self.couplings.len() != self.units.len() - 1 {
            return Err(Error::param(
                "couplings",
                format!("{} entries", self.couplings.len()),
                &format!(
                    "exactly one coupling per pair of consecutive units ({} for {} units)",
                    self.units.len() - 1,
                    self.units.len()
                ),
            ));
        }
        // Names label the output columns (`<axle>_left_n`) and the modes: one each.
        let mut axle_at: Vec<(&str, String)> = Vec::new();
        for (u, unit) in self.units.iter().enumerate() {
            if let Some(v) = self.units[..u].iter().position(|o| o.name == unit.name) {
                return Err(Error::param(
                    &format!("units[{u}].name"),
                    unit.name.clone(),
                    &format!("a name of its own (units[{v}] has it)"),
                ));
            }
            for (i, a) in unit.axles.iter().enumerate() {
                if a.name.trim().is_empty() {
                    return Err(Error::param(
                        &format!("units[{u}].axles[{i}].name"),
                        "an empty name",
                        "a name (`steer`, `drive1`): the outputs name their columns by axle",
                    ));
                }
                if let Some((_, other)) = axle_at.iter().find(|(n, _)| *n == a.name) {
                    return Err(Error::param(
                        &format!("units[{u}].axles[{i}].name"),
                        a.name.clone(),
                        &format!(
                            "a name of its own: {other} has it, and the outputs name their columns by axle (`{}_left_n`)",
                            a.name
                        ),
                    ));
                }
                axle_at.push((&a.name, format!("units[{u}].axles[{i}]")));
            }
        }
        for (u, unit) in self.units.iter().enumerate() {
            let key = |k: &str| format!("units[{u}].{k}");
            positive(&key("mass_kg"), unit.mass_kg)?;
            positive(&key("roll_inertia_kg_m2"), unit.roll_inertia_kg_m2)?;
            positive(&key("pitch_inertia_kg_m2"), unit.pitch_inertia_kg_m2)?;
            positive(&key("cg_height_m"), unit.cg_height_m)?;
            non_negative(&key("roll_axis_height_m"), unit.roll_axis_height_m)?;
            finite(&key("roll_axis_slope"), unit.roll_axis_slope)?;
            finite(&key("lateral_offset_m"), unit.lateral_offset_m)?;
            if unit.cg_height_m <= unit.roll_axis_height_m {
                return Err(Error::param(
                    &key("cg_height_m"),
                    unit.cg_height_m,
                    &format!(
                        "a CG above the roll axis ({} m at the CG)",
                        unit.roll_axis_height_m
                    ),
                ));
            }
            if unit.axles.is_empty() {
                return Err(Error::param(&key("axles"), "none", "at least one axle"));
            }
            for (i, a) in unit.axles.iter().enumerate() {
                validate_axle(a, &format!("units[{u}].axles[{i}]"))?;
                if i > 0 && a.x_m >= unit.axles[i - 1].x_m {
                    return Err(Error::param(
                        &format!("units[{u}].axles[{i}].x_m"),
                        a.x_m,
                        &format!(
                            "axles front to back: an x_m below the axle before it ({} m)",
                            unit.axles[i - 1].x_m
                        ),
                    ));
                }
            }
            // Load-sharing groups: two or more axles of this unit, equal springs.
            let mut seen: Vec<&str> = Vec::new();
            for (i, a) in unit.axles.iter().enumerate() {
                let g = a.load_sharing_group.as_str();
                if g.is_empty() || seen.contains(&g) {
                    continue;
                }
                seen.push(g);
                let members: Vec<usize> = (0..unit.axles.len())
                    .filter(|&m| unit.axles[m].load_sharing_group == g)
                    .collect();
                if members.len() < 2 {
                    return Err(Error::param(
                        &format!("units[{u}].axles[{i}].load_sharing_group"),
                        format!("\"{g}\""),
                        "a group of two or more axles of one unit (no other axle of this unit has this group)",
                    ));
                }
                if let Some(&m) = members
                    .iter()
                    .find(|&&m| unit.axles[m].spring_n_per_m != a.spring_n_per_m)
                {
                    return Err(Error::param(
                        &format!("units[{u}].axles[{m}].spring_n_per_m"),
                        unit.axles[m].spring_n_per_m,
                        &format!(
                            "the same spring as the other axles of load-sharing group \"{g}\" ({} N/m)",
                            a.spring_n_per_m
                        ),
                    ));
                }
            }
        }
        for (n, c) in self.couplings.iter().enumerate() {
            let key = |k: &str| format!("couplings[{n}].{k}");
            finite(&key("front_x_m"), c.front_x_m)?;
            finite(&key("rear_x_m"), c.rear_x_m)?;
            non_negative(&key("height_m"), c.height_m)?;
            non_negative(
                &key("roll_stiffness_n_m_per_rad"),
                c.roll_stiffness_n_m_per_rad,
            )?;
        }
        // Axles in order along the whole vehicle.
        let x = self.axle_stations_m();
        let refs = self.axles();
        for j in 1..x.len() {
            if x[j] >= x[j - 1] {
                let a = refs[j];
                return Err(Error::param(
                    &format!("units[{}].axles[{}].x_m", a.unit, a.index),
                    a.axle.x_m,
                    &format!(
                        "axles front to back along the whole vehicle: this axle is {:.3} m behind the vehicle's first unit's CG, not behind the axle before it ({:.3} m)",
                        -x[j],
                        -x[j - 1]
                    ),
                ));
            }
        }
        Ok(())
    }
}

fn validate_axle(a: &Axle, at: &str) -> Result<()> {
    let key = |k: &str| format!("{at}.{k}");
    finite(&key("x_m"), a.x_m)?;
    positive(&key("mass_kg"), a.mass_kg)?;
    positive(&key("roll_inertia_kg_m2"), a.roll_inertia_kg_m2)?;
    positive(&key("half_track_m"), a.half_track_m)?;
    positive(&key("half_spring_track_m"), a.half_spring_track_m)?;
    non_negative(&key("roll_centre_height_m"), a.roll_centre_height_m)?;
    non_negative(&key("cg_height_m"), a.cg_height_m)?;
    positive(&key("tyre_stiffness_n_per_m"), a.tyre_stiffness_n_per_m)?;
    non_negative(&key("tyre_damping_n_s_per_m"), a.tyre_damping_n_s_per_m)?;
    positive(&key("relaxation_length_m"), a.relaxation_length_m)?;
    positive(&key("spring_n_per_m"), a.spring_n_per_m)?;
    non_negative(&key("friction_n"), a.friction_n)?;
    positive(
        &key("friction_velocity_m_per_s"),
        a.friction_velocity_m_per_s,
    )?;
    non_negative(&key("anti_roll_n_m_per_rad"), a.anti_roll_n_m_per_rad)?;
    match a.tyres_per_side {
        1 => {}
        2 => match a.dual_spacing_m {
            None => {
                return Err(Error::param(
                    &key("dual_spacing_m"),
                    "missing",
                    "the centre-to-centre spacing of the dual tyres (tyres_per_side = 2)",
                ));
            }
            Some(d) => {
                positive(&key("dual_spacing_m"), d)?;
                if d / 2.0 >= a.half_track_m {
                    return Err(Error::param(
                        &key("dual_spacing_m"),
                        d,
                        &format!(
                            "a dual spacing under twice the half track ({} m), so the inner tyres stay on their side",
                            2.0 * a.half_track_m
                        ),
                    ));
                }
            }
        },
        n => return Err(Error::param(&key("tyres_per_side"), n, "1 or 2 (dual)")),
    }
    let pair = (
        a.damping_extension_n_s_per_m,
        a.damping_compression_n_s_per_m,
    );
    match (a.damping_n_s_per_m, pair) {
        (Some(_), (Some(_), _) | (_, Some(_))) => {
            let k = if pair.0.is_some() {
                "damping_extension_n_s_per_m"
            } else {
                "damping_compression_n_s_per_m"
            };
            return Err(Error::param(
                &key(k),
                "given with damping_n_s_per_m",
                "either damping_n_s_per_m or the extension/compression pair, not both",
            ));
        }
        (Some(c), _) => non_negative(&key("damping_n_s_per_m"), c)?,
        (None, (Some(e), Some(c))) => {
            non_negative(&key("damping_extension_n_s_per_m"), e)?;
            non_negative(&key("damping_compression_n_s_per_m"), c)?;
        }
        (None, (Some(_), None)) => {
            return Err(Error::param(
                &key("damping_compression_n_s_per_m"),
                "missing",
                "the compression damping with the extension one (or damping_n_s_per_m alone)",
            ));
        }
        (None, (None, Some(_))) => {
            return Err(Error::param(
                &key("damping_extension_n_s_per_m"),
                "missing",
                "the extension damping with the compression one (or damping_n_s_per_m alone)",
            ));
        }
        (None, (None, None)) => {
            return Err(Error::param(
                &key("damping_n_s_per_m"),
                "missing",
                "the damping per side (or the extension/compression pair)",
            ));
        }
    }
    Ok(())
}

fn finite(key: &str, v: f64) -> Result<()> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(Error::param(key, v, "a finite number"))
    }
}

fn positive(key: &str, v: f64) -> Result<()> {
    finite(key, v)?;
    if v > 0.0 {
        Ok(())
    } else {
        Err(Error::param(key, v, "a value > 0"))
    }
}

fn non_negative(key: &str, v: f64) -> Result<()> {
    finite(key, v)?;
    if v >= 0.0 {
        Ok(())
    } else {
        Err(Error::param(key, v, "a value ≥ 0"))
    }
}
