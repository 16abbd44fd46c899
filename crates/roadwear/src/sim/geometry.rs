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
///
/// Bodies a whole number of steps apart (the paper's truck: its unit and both axles
/// on the 0.05 m grid) see the same values some steps apart, so each such group
/// evaluates the geometry once per step, at its front body, into a ring of the
/// steps still ahead of its rear bodies.
#[derive(Debug, Clone)]
pub struct GeoPath<'a> {
    geometry: &'a Geometry,
    /// The reference `g_n/g`, `g_l/g` the model was built at.
    reference: (f64, f64),
    /// `V²`, m²/s².
    speed2: f64,
    /// Where the last axle is at step 0, m, and how far it moves per step.
    start_m: f64,
    step_m: f64,
    /// Per body: its group and how many steps ahead of the group's rearmost it is.
    body: Vec<(usize, usize)>,
    /// Per group: its rearmost body's position ahead of the last axle, m, and the
    /// most steps any of its bodies leads that one by.
    groups: Vec<(f64, usize)>,
    rings: std::cell::RefCell<Rings>,
}

/// Steps evaluated ahead of need in one batch.
const AHEAD: usize = 32;

/// Each group's `g_n/g`, `g_l/g` at the steps `lo..next` of its rearmost body (the
/// values of step `j` at `j mod len`), and its geometry interval (a search hint).
#[derive(Debug, Clone)]
struct Rings {
    lo: Vec<usize>,
    next: Vec<usize>,
    hint: Vec<usize>,
    values: Vec<Vec<(f64, f64)>>,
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
        let ahead_m: Vec<f64> = distance_m.iter().map(|d| spread_m - d).collect();
        // Groups of bodies a whole number of steps apart, each led by its rearmost.
        let mut order: Vec<usize> = (0..ahead_m.len()).collect();
        order.sort_by(|&a, &b| ahead_m[a].total_cmp(&ahead_m[b]));
        let mut groups: Vec<(f64, usize)> = Vec::new();
        let mut body = vec![(0, 0); ahead_m.len()];
        for b in order {
            let steps_ahead = |base: f64| {
                let q = (ahead_m[b] - base) / step_m;
                let r = q.round();
                ((q - r).abs() < 1e-9 && (0.0..=1e6).contains(&r)).then_some(r as usize)
            };
            match groups
                .iter()
                .enumerate()
                .find_map(|(g, &(base, _))| steps_ahead(base).map(|q| (g, q)))
            {
                Some((g, q)) => {
                    body[b] = (g, q);
                    groups[g].1 = groups[g].1.max(q);
                }
                None => {
                    body[b] = (groups.len(), 0);
                    groups.push((ahead_m[b], 0));
                }
            }
        }
        let rings = Rings {
            lo: vec![0; groups.len()],
            next: vec![0; groups.len()],
            hint: vec![0; groups.len()],
            values: groups
                .iter()
                .map(|g| vec![(0.0, 0.0); (g.1 + 2 + AHEAD).next_power_of_two()])
                .collect(),
        };
        GeoPath {
            geometry,
            reference,
            speed2: speed_mps * speed_mps,
            body,
            groups,
            rings: std::cell::RefCell::new(rings),
            start_m,
            step_m,
        }
    }

    /// Number of values per step (two per body).
    pub fn len(&self) -> usize {
        2 * self.body.len()
    }

    /// Whether there are no bodies.
    pub fn is_empty(&self) -> bool {
        self.body.is_empty()
    }

    /// `g_n/g`, `g_l/g` at chainage `x_m`: [`crate::vehicle::model::specific_force`] with `cosΨ`, `sinΨ`
    /// of `Ψ = atan(c)` as `1/√(1+c²)`, `c/√(1+c²)` (the same numbers to rounding,
    /// a square root instead of three transcendental functions per body and step).
    #[inline]
    pub fn specific_force_at(&self, x_m: f64) -> (f64, f64) {
        let (c, k) = self.geometry.at(x_m);
        specific_force_sqrt(c, self.speed2 * k)
    }

    /// `[Δn_b, Δl_b]` per body at time step `k` (steps taken in order cost one
    /// evaluation per group; any other order recomputes).
    #[inline]
    pub fn at(&self, k: usize, out: &mut [f64]) {
        let mut rings = self.rings.borrow_mut();
        let Rings {
            lo,
            next,
            hint,
            values,
        } = &mut *rings;
        for (g, &(ahead, lead)) in self.groups.iter().enumerate() {
            let ring = &mut values[g];
            let len = ring.len();
            if k < lo[g] || k > next[g] {
                (lo[g], next[g]) = (k, k);
            }
            // A batch at a time: the evaluations do not wait on each other, so
            // their divisions and square roots overlap.
            let upto = if next[g] <= k + lead {
                k + lead + AHEAD
            } else {
                0
            };
            while next[g] <= upto {
                let j = next[g];
                // (The geometry is piecewise linear: the values change every step.)
                let x = self.start_m + j as f64 * self.step_m + ahead;
                let (c, kappa) = self.geometry.at_near(x, &mut hint[g]);
                ring[j & (len - 1)] = specific_force_sqrt(c, self.speed2 * kappa);
                next[g] = j + 1;
                lo[g] = lo[g].max((j + 1).saturating_sub(len));
            }
        }
        for (b, &(g, q)) in self.body.iter().enumerate() {
            let ring = &values[g];
            let (n, l) = ring[(k + q) & (ring.len() - 1)];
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
    fn bodies_sharing_a_ring_see_the_geometry_at_their_own_positions() {
        let g = Geometry::new(
            vec![0.0, 7.0, 30.0, 31.0],
            vec![2.0, -3.0, 5.0, 5.0],
            vec![0.0, 0.002, -0.004, 0.0],
            None,
        )
        .unwrap();
        // Two bodies a whole number of steps apart (one ring), one between them.
        let distance_m = [0.0, 1.95, 3.5, 2.01];
        let (spread, start, h) = (3.5, 0.3, 0.05);
        let path = GeoPath::new(&g, (0.99, 0.01), 22.0, &distance_m, spread, start, h);
        assert_eq!(path.groups.len(), 2);
        let mut out = vec![0.0; path.len()];
        // In order, then back to earlier steps and a jump ahead.
        let steps: Vec<usize> = (0..700).chain([5, 3, 650, 651]).collect();
        for &k in &steps {
            path.at(k, &mut out);
            for (b, d) in distance_m.iter().enumerate() {
                let x = start + k as f64 * h + (spread - d);
                let (n, l) = path.specific_force_at(x);
                let (dn, dl) = (n - 0.99, l - 0.01);
                assert!(
                    (out[2 * b] - dn).abs() < 1e-14 && (out[2 * b + 1] - dl).abs() < 1e-14,
                    "step {k} body {b}: {} {dn} {} {dl}",
                    out[2 * b],
                    out[2 * b + 1]
                );
            }
        }
    }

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
