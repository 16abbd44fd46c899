//! Crossfall and curvature along the road under each body (MODEL.md 7.2).
//!
//! The simulator's model is built at one reference geometry (its crossfall and
//! curve). Where the road's geometry differs, each body `b` — unit or axle — feels
//! `g_n/g` and `g_l/g` at its own position along the road; their changes from the
//! reference, `Δn_b` and `Δl_b`, drive the model as inputs `u_g` held linear over each
//! step (the geometry is linear between its chainages, and a step is a few
//! centimetres of a transition tens of metres long), exactly like the road. The
//! products of `Δn` with the state (a unit's overturning stiffness, an axle's lag
//! gain) are inputs too, evaluated at the step's ends; they are at most a few per
//! cent of terms that are themselves small, so one predictor–corrector pass leaves
//! an error far below the step-halving rule's 0.1 %.

use crate::road::Geometry;
#[cfg(test)]
use crate::vehicle::model::specific_force;

/// The geometry changes `[Δn_b, Δl_b]` of every body at every time step of a run.
#[derive(Debug, Clone)]
pub struct GeoPath<'a> {
    geometry: &'a Geometry,
    /// The reference `g_n/g`, `g_l/g` the model was built at.
    reference: (f64, f64),
    /// `V²`, m²/s².
    speed2: f64,
    /// Each body's position ahead of the last axle, m.
    ahead_m: Vec<f64>,
    /// Where the last axle is at step 0, m, and how far it moves per step.
    start_m: f64,
    step_m: f64,
    /// Each body's geometry interval at its last evaluation (a search hint).
    hints: Vec<std::cell::Cell<usize>>,
}

impl<'a> GeoPath<'a> {
    /// The path of bodies at `distance_m` behind the first axle (the last axle
    /// `spread_m` behind it, starting at `start_m`, `step_m` a step) at `speed_mps`.
    pub fn new(
        geometry: &'a Geometry,
        reference: (f64, f64),
        speed_mps: f64,
        distance_m: &[f64],
        spread_m: f64,
        start_m: f64,
        step_m: f64,
    ) -> GeoPath<'a> {
        GeoPath {
            geometry,
            reference,
            speed2: speed_mps * speed_mps,
            ahead_m: distance_m.iter().map(|d| spread_m - d).collect(),
            hints: distance_m.iter().map(|_| std::cell::Cell::new(0)).collect(),
            start_m,
            step_m,
        }
    }

    /// Number of values per step (two per body).
    pub fn len(&self) -> usize {
        2 * self.ahead_m.len()
    }

    /// Whether there are no bodies.
    pub fn is_empty(&self) -> bool {
        self.ahead_m.is_empty()
    }

    /// `g_n/g`, `g_l/g` at chainage `x_m`: [`crate::vehicle::model::specific_force`] with `cosΨ`, `sinΨ`
    /// of `Ψ = atan(c)` as `1/√(1+c²)`, `c/√(1+c²)` (the same numbers to rounding,
    /// a square root instead of three transcendental functions per body and step).
    #[inline]
    pub fn specific_force_at(&self, x_m: f64) -> (f64, f64) {
        let (c, k) = self.geometry.at(x_m);
        specific_force_sqrt(c, self.speed2 * k)
    }

    /// [`GeoPath::specific_force_at`] for body `b` (its search hint).
    #[inline]
    fn body_specific_force(&self, b: usize, x_m: f64) -> (f64, f64) {
        let mut hint = self.hints[b].get();
        let (c, k) = self.geometry.at_near(x_m, &mut hint);
        self.hints[b].set(hint);
        specific_force_sqrt(c, self.speed2 * k)
    }

    /// `[Δn_b, Δl_b]` per body at time step `k`.
    #[inline]
    pub fn at(&self, k: usize, out: &mut [f64]) {
        let last = self.start_m + k as f64 * self.step_m;
        for (b, ahead) in self.ahead_m.iter().enumerate() {
            // (The geometry is piecewise linear: a body's values change every step.)
            let (n, l) = self.body_specific_force(b, last + ahead);
            out[2 * b] = n - self.reference.0;
            out[2 * b + 1] = l - self.reference.1;
        }
    }
}

/// `g_n/g`, `g_l/g` at crossfall `crossfall_pct` and centripetal acceleration
/// `centripetal_m_s2`: `cosΨ`, `sinΨ` of `Ψ = atan(c)` as `1/√(1+c²)`, `c/√(1+c²)`
/// (the model's [`specific_force`] to rounding, with a square root instead of three
/// transcendental functions: it is evaluated per body and step).
#[inline]
pub fn specific_force_sqrt(crossfall_pct: f64, centripetal_m_s2: f64) -> (f64, f64) {
    let c = crossfall_pct / 100.0;
    let cos = 1.0 / (1.0 + c * c).sqrt();
    let sin = c * cos;
    let a = centripetal_m_s2 / crate::G_M_S2;
    (cos + a * sin, sin - a * cos)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_square_root_form_is_the_model_s_specific_force() {
        let g =
            Geometry::new(vec![0.0, 100.0], vec![-7.0, 12.0], vec![-0.004, 0.01], None).unwrap();
        let path = GeoPath::new(&g, (1.0, 0.0), 25.0, &[0.0], 0.0, 0.0, 0.05);
        for i in 0..=100 {
            let x = i as f64;
            let (c, k) = g.at(x);
            let (n, l) = specific_force(c, 625.0 * k);
            let (pn, pl) = path.specific_force_at(x);
            assert!(
                (n - pn).abs() < 4e-16 && (l - pl).abs() < 4e-16,
                "{x}: {n} {pn} {l} {pl}"
            );
        }
    }
}
