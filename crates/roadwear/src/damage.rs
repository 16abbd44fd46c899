//! Road-wear criteria from station forces (MODEL.md 4).
//!
//! Conventions (checked against the independent implementation in `shared/golden`):
//! standard deviations are population ones (divide by N); the 95th percentile is
//! numpy's default (linear interpolation between order statistics at rank
//! `p·(N−1)`), both from [`crate::stats`]; DAFC divides by the static aggregate of that wheel path *at the run's
//! crossfall*, while the 95th percentile is normalized by the static aggregate at
//! zero crossfall (the paper's 3.2·10¹⁸ N⁴).

use crate::sim::{LinearResponse, Run};
use crate::stats::percentile_with_moments;
use crate::{Error, Result};
use serde::Serialize;

/// Moved to [`crate::stats`]; kept here under the old paths.
pub use crate::stats::{mean_std, percentile, percentile_in_place};

/// Aggregate n-th power force per station over the axles of one wheel path
/// (paper Eq. 2): `A_k = Σ_j P_jk^n`, N^n.
pub fn aggregate(axle_forces_n: &[&[f64]], power: f64) -> Vec<f64> {
    let n = axle_forces_n.first().map_or(0, |f| f.len());
    let mut out = vec![0.0; n];
    for forces in axle_forces_n {
        for (a, &p) in out.iter_mut().zip(forces.iter()) {
            *a += pow(p, power);
        }
    }
    out
}

/// `p^n`, exact repeated multiplication for the usual integer powers.
#[inline]
fn pow(p: f64, n: f64) -> f64 {
    if n == 4.0 {
        let p2 = p * p;
        p2 * p2
    } else if n.fract() == 0.0 && n.abs() <= 16.0 {
        p.powi(n as i32)
    } else {
        p.powf(n)
    }
}

/// Load equivalency factor of an axle load (paper Eq. 1): `(P/P_ref)^n`.
pub fn load_equivalency(axle_load_n: f64, reference_load_n: f64, power: f64) -> f64 {
    pow(axle_load_n / reference_load_n, power)
}

/// Per-tyre values in the order FL, FR, RL, RR.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PerTyre {
    /// Front left.
    pub front_left: f64,
    /// Front right.
    pub front_right: f64,
    /// Rear left.
    pub rear_left: f64,
    /// Rear right.
    pub rear_right: f64,
}

impl From<[f64; 4]> for PerTyre {
    fn from(v: [f64; 4]) -> Self {
        PerTyre {
            front_left: v[0],
            front_right: v[1],
            rear_left: v[2],
            rear_right: v[3],
        }
    }
}

impl PerTyre {
    /// As an array FL, FR, RL, RR.
    pub fn to_array(self) -> [f64; 4] {
        [
            self.front_left,
            self.front_right,
            self.rear_left,
            self.rear_right,
        ]
    }
}

/// Every road-wear criterion of one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Criteria {
    /// The force exponent `n`.
    pub power: f64,
    /// Static aggregate at zero crossfall, `Σ_j P_j,static^n`, N^n (the normalizer).
    pub static_aggregate_zero_crossfall: f64,
    /// Static aggregates of the left and right wheel paths at this crossfall, N^n.
    pub static_aggregate_left: f64,
    /// See `static_aggregate_left`.
    pub static_aggregate_right: f64,
    /// 95th percentile of the left aggregate over the stations, N^n.
    pub p95_left: f64,
    /// 95th percentile of the right aggregate, N^n.
    pub p95_right: f64,
    /// `p95_left` / static zero-crossfall aggregate.
    pub p95_norm_left: f64,
    /// `p95_right` / static zero-crossfall aggregate.
    pub p95_norm_right: f64,
    /// `100·(A95_L − A95_R)/((A95_L + A95_R)/2)`, % (Table 5-1).
    pub lr_difference_pct: f64,
    /// DAFC `1 + 1.65·σ_A/m_A` of the left wheel path (paper Eq. 3).
    pub dafc_left: f64,
    /// DAFC of the right wheel path.
    pub dafc_right: f64,
    /// Dynamic load coefficient (std/mean) of each tyre.
    pub dlc: PerTyre,
    /// Mean tyre force at the stations, N.
    pub mean_force_n: PerTyre,
    /// Load equivalency of each static axle load at this crossfall relative to the
    /// zero-crossfall static axle load, per wheel path (`(P/P_ref)^n` summed over the
    /// wheel path's tyres divided by their number): left, right.
    pub static_lef_left: f64,
    /// See `static_lef_left`.
    pub static_lef_right: f64,
    /// Fraction of stations at which some tyre had lifted off.
    pub liftoff_fraction: f64,
}

impl Criteria {
    /// Every number with its name, in the order of the fields.
    pub fn values(&self) -> [(&'static str, f64); 22] {
        let (d, m) = (&self.dlc, &self.mean_force_n);
        [
            ("power", self.power),
            (
                "static_aggregate_zero_crossfall",
                self.static_aggregate_zero_crossfall,
            ),
            ("static_aggregate_left", self.static_aggregate_left),
            ("static_aggregate_right", self.static_aggregate_right),
            ("p95_left", self.p95_left),
            ("p95_right", self.p95_right),
            ("p95_norm_left", self.p95_norm_left),
            ("p95_norm_right", self.p95_norm_right),
            ("lr_difference_pct", self.lr_difference_pct),
            ("dafc_left", self.dafc_left),
            ("dafc_right", self.dafc_right),
            ("dlc_front_left", d.front_left),
            ("dlc_front_right", d.front_right),
            ("dlc_rear_left", d.rear_left),
            ("dlc_rear_right", d.rear_right),
            ("mean_force_front_left_n", m.front_left),
            ("mean_force_front_right_n", m.front_right),
            ("mean_force_rear_left_n", m.rear_left),
            ("mean_force_rear_right_n", m.rear_right),
            ("static_lef_left", self.static_lef_left),
            ("static_lef_right", self.static_lef_right),
            ("liftoff_fraction", self.liftoff_fraction),
        ]
    }

    /// `self` if every number is finite, else a run failure naming the first that
    /// is not: no `inf` or `NaN` ever leaves the library as a result.
    pub fn checked(self) -> Result<Criteria> {
        match self.values().into_iter().find(|(_, v)| !v.is_finite()) {
            None => Ok(self),
            Some((name, v)) => Err(Error::run_failed(format!(
                "criterion `{name}` came out as {v} (forces too large for the power {}, or every tyre off the road)",
                self.power
            ))),
        }
    }
}

/// The criteria of `run` for force exponent `power`, normalized by the static loads
/// at zero crossfall `static_zero_n` (FL, FR, RL, RR).
pub fn criteria(run: &Run, static_zero_n: [f64; 4], power: f64) -> Result<Criteria> {
    criteria_of(
        &run.force_n,
        run.static_loads_n,
        run.liftoff_stations,
        static_zero_n,
        power,
    )
}

/// The criteria of station forces `force_n` (FL, FR, RL, RR) with static loads
/// `static_n` at the run's crossfall: one pass for the aggregates and moments, then
/// two linear-time selections for the percentiles.
pub fn criteria_of(
    force_n: &[Vec<f64>; 4],
    static_n: [f64; 4],
    liftoff_stations: usize,
    static_zero_n: [f64; 4],
    power: f64,
) -> Result<Criteria> {
    if !(power.is_finite() && power > 0.0) {
        return Err(Error::param("power", power, "a force exponent > 0"));
    }
    let f = force_n;
    let n = f[0].len();
    if n == 0 || f.iter().any(|v| v.len() != n) {
        return Err(Error::param(
            "section",
            n,
            "at least one station, the same for every tyre",
        ));
    }
    let mut mean_force = [0.0; 4];
    let mut dlc = [0.0; 4];
    for t in 0..4 {
        let (m, sd) = mean_std(&f[t]);
        mean_force[t] = m;
        dlc[t] = sd / m;
    }
    let agg = |a: usize, b: usize, out: &mut Vec<f64>| {
        out.clear();
        if power == 4.0 {
            out.extend(f[a].iter().zip(&f[b]).map(|(&x, &y)| pow4(x) + pow4(y)));
        } else {
            out.extend(
                f[a].iter()
                    .zip(&f[b])
                    .map(|(&x, &y)| pow(x, power) + pow(y, power)),
            );
        }
    };
    with_scratch(|left, right| {
        agg(0, 2, left);
        agg(1, 3, right);
        assemble(
            left,
            right,
            mean_force,
            dlc,
            static_n,
            liftoff_stations,
            static_zero_n,
            power,
        )
    })
    .checked()
}

/// The criteria of the in-contact run `lin` over its road scaled by `scale`
/// (forces `static + scale·dynamic`), without building the force series: the tyre
/// means and standard deviations follow from those of the dynamic part exactly.
/// The caller checks [`LinearResponse::stays_in_contact`] first.
pub fn criteria_scaled(
    lin: &LinearResponse,
    scale: f64,
    static_zero_n: [f64; 4],
    power: f64,
) -> Result<Criteria> {
    if !(power.is_finite() && power > 0.0) {
        return Err(Error::param("power", power, "a force exponent > 0"));
    }
    let s = lin.static_loads_n;
    let d = &lin.dynamic_n;
    if d[0].is_empty() {
        return Err(Error::param("section", 0, "at least one station"));
    }
    let agg = |a: usize, b: usize, out: &mut Vec<f64>| {
        let (sa, sb) = (s[a], s[b]);
        out.clear();
        if power == 4.0 {
            out.extend(
                d[a].iter()
                    .zip(&d[b])
                    .map(|(&x, &y)| pow4(sa + scale * x) + pow4(sb + scale * y)),
            );
        } else {
            out.extend(
                d[a].iter()
                    .zip(&d[b])
                    .map(|(&x, &y)| pow(sa + scale * x, power) + pow(sb + scale * y, power)),
            );
        }
    };
    let mut mean_force = [0.0; 4];
    let mut dlc = [0.0; 4];
    for t in 0..4 {
        mean_force[t] = s[t] + scale * lin.dynamic_mean_n[t];
        dlc[t] = scale.abs() * lin.dynamic_std_n[t] / mean_force[t];
    }
    with_scratch(|left, right| {
        agg(0, 2, left);
        agg(1, 3, right);
        assemble(left, right, mean_force, dlc, s, 0, static_zero_n, power)
    })
    .checked()
}

thread_local! {
    /// Per-thread buffers for the two aggregate series: a study computes tens of
    /// thousands of criteria, and fresh 160 kB vectors each time cost page faults.
    static SCRATCH: std::cell::RefCell<(Vec<f64>, Vec<f64>)> = const { std::cell::RefCell::new((Vec::new(), Vec::new())) };
}

/// Run `f` with this thread's two scratch vectors.
fn with_scratch<T>(f: impl FnOnce(&mut Vec<f64>, &mut Vec<f64>) -> T) -> T {
    SCRATCH.with(|cell| {
        let mut guard = cell.borrow_mut();
        let (left, right) = &mut *guard;
        f(left, right)
    })
}

#[inline]
fn pow4(p: f64) -> f64 {
    let p2 = p * p;
    p2 * p2
}

/// The criteria from the two aggregate series and the per-tyre statistics.
#[allow(clippy::too_many_arguments)]
fn assemble(
    left: &mut [f64],
    right: &mut [f64],
    mean_force: [f64; 4],
    dlc: [f64; 4],
    static_n: [f64; 4],
    liftoff_stations: usize,
    static_zero_n: [f64; 4],
    power: f64,
) -> Criteria {
    let nf = left.len() as f64;
    let (mean_left, sd_left) = mean_std(left);
    let (mean_right, sd_right) = mean_std(right);
    let s = static_n;
    let static_zero = pow(static_zero_n[0], power) + pow(static_zero_n[2], power);
    let static_left = pow(s[0], power) + pow(s[2], power);
    let static_right = pow(s[1], power) + pow(s[3], power);
    let p95_left = percentile_with_moments(left, 95.0, mean_left, sd_left);
    let p95_right = percentile_with_moments(right, 95.0, mean_right, sd_right);
    let lef = |a: usize, b: usize| {
        0.5 * (load_equivalency(s[a], static_zero_n[a], power)
            + load_equivalency(s[b], static_zero_n[b], power))
    };
    Criteria {
        power,
        static_aggregate_zero_crossfall: static_zero,
        static_aggregate_left: static_left,
        static_aggregate_right: static_right,
        p95_left,
        p95_right,
        p95_norm_left: p95_left / static_zero,
        p95_norm_right: p95_right / static_zero,
        lr_difference_pct: 100.0 * (p95_left - p95_right) / (0.5 * (p95_left + p95_right)),
        dafc_left: 1.0 + 1.65 * sd_left / static_left,
        dafc_right: 1.0 + 1.65 * sd_right / static_right,
        dlc: dlc.into(),
        mean_force_n: mean_force.into(),
        static_lef_left: lef(0, 2),
        static_lef_right: lef(1, 3),
        liftoff_fraction: liftoff_stations as f64 / nf,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn aggregate_fourth_power_by_hand() {
        // Two axles, two stations: 10⁴ + 20⁴ = 170 000; 1⁴ + 2⁴ = 17.
        let a = aggregate(&[&[10.0, 1.0], &[20.0, 2.0]], 4.0);
        assert_eq!(a, vec![170_000.0, 17.0]);
        // n = 1: plain sum.
        assert_eq!(
            aggregate(&[&[10.0, 1.0], &[20.0, 2.0]], 1.0),
            vec![30.0, 3.0]
        );
    }

    #[test]
    fn load_equivalency_fourth_power_law() {
        // Twice the reference load does 2⁴ = 16 times the damage.
        assert!((load_equivalency(160_000.0, 80_000.0, 4.0) - 16.0).abs() < 1e-12);
    }
}
