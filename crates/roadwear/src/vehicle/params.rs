//! Vehicle parameters, named as MODEL.md 3.1 and the TOML file name them.

use crate::{Error, G_M_S2, Result};
use serde::{Deserialize, Serialize};

/// Parameters of the rigid 4x2 truck, SI units. `t_*` and `s_*` are half-tracks.
/// [`VehicleParams::default`] is the paper's Table 3-1 plus MODEL.md 3.1's defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VehicleParams {
    /// Sprung mass, kg.
    pub m_s: f64,
    /// Front unsprung (axle) mass, kg.
    pub m_uf: f64,
    /// Rear unsprung (axle) mass, kg.
    pub m_ur: f64,
    /// Front half tyre track, m.
    pub t_f: f64,
    /// Rear half tyre track, m.
    pub t_r: f64,
    /// Front half spring track, m.
    pub s_f: f64,
    /// Rear half spring track, m.
    pub s_r: f64,
    /// Front tyre vertical stiffness per tyre, N/m.
    pub k_tf: f64,
    /// Rear tyre vertical stiffness per tyre, N/m.
    pub k_tr: f64,
    /// Front tyre vertical damping per tyre, N·s/m.
    pub c_tf: f64,
    /// Rear tyre vertical damping per tyre, N·s/m.
    pub c_tr: f64,
    /// Front suspension stiffness per side, N/m.
    pub k_f: f64,
    /// Rear suspension stiffness per side, N/m.
    pub k_r: f64,
    /// Front suspension damping per side, N·s/m.
    pub c_f: f64,
    /// Rear suspension damping per side, N·s/m.
    pub c_r: f64,
    /// Front axle ahead of the sprung CG, m.
    pub a: f64,
    /// Rear axle behind the sprung CG, m.
    pub b: f64,
    /// Front roll-centre height, m.
    pub h1f: f64,
    /// Rear roll-centre height, m.
    pub h1r: f64,
    /// Front axle CG height, m.
    pub h2f: f64,
    /// Rear axle CG height, m.
    pub h2r: f64,
    /// Sprung CG height, m.
    pub h: f64,
    /// Sprung-mass roll inertia about its CG, kg·m².
    pub i_sr: f64,
    /// Sprung-mass pitch inertia about its CG, kg·m².
    pub i_sp: f64,
    /// Front axle roll inertia, kg·m².
    pub i_uf: f64,
    /// Rear axle roll inertia, kg·m².
    pub i_ur: f64,
    /// Front tyre relaxation length, m.
    pub l_f: f64,
    /// Rear tyre relaxation length, m.
    pub l_r: f64,
    /// Front anti-roll bar stiffness, N·m/rad.
    pub r_f: f64,
    /// Rear anti-roll bar stiffness, N·m/rad.
    pub r_r: f64,
    /// Lateral eccentricity of the sprung CG, m (positive to the left).
    pub e_s: f64,
    /// Cornering coefficient: lateral force per unit vertical load per radian of slip, rad⁻¹.
    pub c_c: f64,
}

impl Default for VehicleParams {
    fn default() -> Self {
        VehicleParams {
            m_s: 12_500.0,
            m_uf: 706.0,
            m_ur: 1_000.0,
            t_f: 1.0,
            t_r: 1.0,
            s_f: 0.6,
            s_r: 0.6,
            k_tf: 1_000_000.0,
            k_tr: 1_000_000.0,
            c_tf: 0.0,
            c_tr: 0.0,
            k_f: 200_000.0,
            k_r: 400_000.0,
            c_f: 5_000.0,
            c_r: 10_000.0,
            a: 1.95,
            b: 1.55,
            h1f: 0.6,
            h1r: 0.6,
            h2f: 0.5,
            h2r: 0.5,
            h: 2.0,
            i_sr: 24_201.0,
            i_sp: 34_917.0,
            i_uf: 572.0,
            i_ur: 810.0,
            l_f: 1.0,
            l_r: 1.0,
            r_f: 0.0,
            r_r: 0.0,
            e_s: 0.0,
            c_c: 6.0,
        }
    }
}

/// Keys with their units and meaning, in file order (for the commented template).
pub const KEYS: [(&str, &str, &str); 32] = [
    ("m_s", "kg", "sprung mass"),
    ("m_uf", "kg", "front unsprung (axle) mass"),
    ("m_ur", "kg", "rear unsprung (axle) mass"),
    ("t_f", "m", "front half tyre track"),
    ("t_r", "m", "rear half tyre track"),
    ("s_f", "m", "front half spring track"),
    ("s_r", "m", "rear half spring track"),
    ("k_tf", "N/m", "front tyre vertical stiffness, per tyre"),
    ("k_tr", "N/m", "rear tyre vertical stiffness, per tyre"),
    ("c_tf", "N·s/m", "front tyre vertical damping, per tyre"),
    ("c_tr", "N·s/m", "rear tyre vertical damping, per tyre"),
    ("k_f", "N/m", "front suspension stiffness, per side"),
    ("k_r", "N/m", "rear suspension stiffness, per side"),
    ("c_f", "N·s/m", "front suspension damping, per side"),
    ("c_r", "N·s/m", "rear suspension damping, per side"),
    ("a", "m", "front axle ahead of the sprung CG"),
    ("b", "m", "rear axle behind the sprung CG"),
    ("h1f", "m", "front roll-centre height"),
    ("h1r", "m", "rear roll-centre height"),
    ("h2f", "m", "front axle CG height"),
    ("h2r", "m", "rear axle CG height"),
    ("h", "m", "sprung CG height"),
    ("i_sr", "kg·m²", "sprung-mass roll inertia about its CG"),
    ("i_sp", "kg·m²", "sprung-mass pitch inertia about its CG"),
    ("i_uf", "kg·m²", "front axle roll inertia"),
    ("i_ur", "kg·m²", "rear axle roll inertia"),
    ("l_f", "m", "front tyre relaxation length"),
    ("l_r", "m", "rear tyre relaxation length"),
    ("r_f", "N·m/rad", "front anti-roll bar stiffness"),
    ("r_r", "N·m/rad", "rear anti-roll bar stiffness"),
    (
        "e_s",
        "m",
        "lateral eccentricity of the sprung CG (positive to the left)",
    ),
    (
        "c_c",
        "1/rad",
        "cornering coefficient (lateral force per unit load per radian)",
    ),
];

/// Static-deflection limits, under their old names here ([`crate::limits`]).
pub use crate::limits::{MAX_SPRING_DEFLECTION_M, MAX_TYRE_DEFLECTION_M};

impl VehicleParams {
    /// Value of a parameter by its key (see [`KEYS`]).
    pub fn get(&self, key: &str) -> Option<f64> {
        Some(match key {
            "m_s" => self.m_s,
            "m_uf" => self.m_uf,
            "m_ur" => self.m_ur,
            "t_f" => self.t_f,
            "t_r" => self.t_r,
            "s_f" => self.s_f,
            "s_r" => self.s_r,
            "k_tf" => self.k_tf,
            "k_tr" => self.k_tr,
            "c_tf" => self.c_tf,
            "c_tr" => self.c_tr,
            "k_f" => self.k_f,
            "k_r" => self.k_r,
            "c_f" => self.c_f,
            "c_r" => self.c_r,
            "a" => self.a,
            "b" => self.b,
            "h1f" => self.h1f,
            "h1r" => self.h1r,
            "h2f" => self.h2f,
            "h2r" => self.h2r,
            "h" => self.h,
            "i_sr" => self.i_sr,
            "i_sp" => self.i_sp,
            "i_uf" => self.i_uf,
            "i_ur" => self.i_ur,
            "l_f" => self.l_f,
            "l_r" => self.l_r,
            "r_f" => self.r_f,
            "r_r" => self.r_r,
            "e_s" => self.e_s,
            "c_c" => self.c_c,
            _ => return None,
        })
    }

    /// Wheelbase `W = a + b`, m.
    pub fn wheelbase_m(&self) -> f64 {
        self.a + self.b
    }

    /// Roll-axis height under the sprung CG, `h1 = (b·h1f + a·h1r)/W`, m.
    pub fn h1_m(&self) -> f64 {
        (self.b * self.h1f + self.a * self.h1r) / self.wheelbase_m()
    }

    /// Roll stiffness of the sprung mass on its axles, N·m/rad: per axle the springs
    /// (`2·k·S²`) and the bar in series with the tyres (`2·k_t·T²`), summed over axles.
    pub fn roll_stiffness_nm_per_rad(&self) -> f64 {
        let series = |a: f64, b: f64| a * b / (a + b);
        let front = series(
            2.0 * self.k_f * self.s_f.powi(2) + self.r_f,
            2.0 * self.k_tf * self.t_f.powi(2),
        );
        let rear = series(
            2.0 * self.k_r * self.s_r.powi(2) + self.r_r,
            2.0 * self.k_tr * self.t_r.powi(2),
        );
        front + rear
    }

    /// Check every parameter: finite; masses, inertias, stiffnesses of springs and
    /// tyres, half-tracks, `a`, `b`, `h`, relaxation lengths and `c_c` > 0; dampings (`c_*`),
    /// bar stiffnesses and heights ≥ 0; `h > h1`; static tyre and spring deflections
    /// within [`MAX_TYRE_DEFLECTION_M`] and [`MAX_SPRING_DEFLECTION_M`]; and stable in roll.
    pub fn validate(&self) -> Result<()> {
        const POSITIVE: [&str; 21] = [
            "m_s", "m_uf", "m_ur", "t_f", "t_r", "s_f", "s_r", "k_tf", "k_tr", "k_f", "k_r", "a",
            "b", "h", "i_sr", "i_sp", "i_uf", "i_ur", "l_f", "l_r", "c_c",
        ];
        const NON_NEGATIVE: [&str; 10] = [
            "c_tf", "c_tr", "c_f", "c_r", "r_f", "r_r", "h1f", "h1r", "h2f", "h2r",
        ];
        for (key, _, _) in KEYS {
            let v = self.get(key).expect("every key has a value");
            if !v.is_finite() {
                return Err(Error::param(key, v, "a finite number"));
            }
        }
        for key in POSITIVE {
            let v = self.get(key).expect("known key");
            if v <= 0.0 {
                return Err(Error::param(key, v, "a value > 0"));
            }
        }
        for key in NON_NEGATIVE {
            let v = self.get(key).expect("known key");
            if v < 0.0 {
                return Err(Error::param(key, v, "a value ≥ 0"));
            }
        }
        if self.s_f > self.t_f * 2.0 || self.s_r > self.t_r * 2.0 {
            // Not impossible physically, but almost certainly a full track typed as a half track.
            let (k, v) = if self.s_f > self.t_f * 2.0 {
                ("s_f", self.s_f)
            } else {
                ("s_r", self.s_r)
            };
            return Err(Error::param(
                k,
                v,
                "a half spring track at most twice the half tyre track",
            ));
        }
        let h1 = self.h1_m();
        if self.h <= h1 {
            return Err(Error::param(
                "h",
                self.h,
                &format!("a sprung CG above the roll axis (h1 = {h1} m)"),
            ));
        }
        // Static deflections a real vehicle can have: a tyre compressed by more than
        // 0.25 m, or a spring by more than 1 m, is a typo (1 N/m for 1e6 N/m), not a truck.
        let w = self.wheelbase_m();
        let sprung = [self.m_s * self.b / w / 2.0, self.m_s * self.a / w / 2.0];
        let per_tyre = [sprung[0] + self.m_uf / 2.0, sprung[1] + self.m_ur / 2.0];
        let deflection = |key: &str, k: f64, load_n: f64, limit_m: f64, what: &str| {
            if load_n / k > limit_m {
                return Err(Error::param(
                    key,
                    k,
                    &format!(
                        "a stiffness that holds the static {what} load of {load_n:.0} N within {limit_m} m (at least {:.0} N/m; this one deflects {:.3} m)",
                        load_n / limit_m,
                        load_n / k
                    ),
                ));
            }
            Ok(())
        };
        let (tyre, spring) = (MAX_TYRE_DEFLECTION_M, MAX_SPRING_DEFLECTION_M);
        deflection("k_tf", self.k_tf, per_tyre[0] * G_M_S2, tyre, "tyre")?;
        deflection("k_tr", self.k_tr, per_tyre[1] * G_M_S2, tyre, "tyre")?;
        // Roll stability of the sprung mass: the roll stiffness of each axle's springs
        // and bar in series with its tyres must exceed the overturning gradient
        // m_s·g·(h − h1).
        let roll = self.roll_stiffness_nm_per_rad();
        let required = self.m_s * G_M_S2 * (self.h - h1);
        if roll <= required {
            return Err(Error::UnstableRoll {
                roll_stiffness_nm_per_rad: roll,
                required_nm_per_rad: required,
            });
        }
        // Then the springs (after the roll check, which names a too-soft spring better).
        deflection("k_f", self.k_f, sprung[0] * G_M_S2, spring, "spring")?;
        deflection("k_r", self.k_r, sprung[1] * G_M_S2, spring, "spring")?;
        Ok(())
    }
}
