//! Road-wear criteria from station forces (MODEL.md 4).
//!
//! Conventions (checked against the independent implementation in `shared/golden`):
//! standard deviations are population ones (divide by N); the 95th percentile is
//! numpy's default (linear interpolation between order statistics at rank
//! `p·(N−1)`), both from [`crate::stats`]; DAFC divides by the static aggregate of that wheel path *at the run's
//! crossfall*, while the 95th percentile is normalized by the static aggregate at
//! zero crossfall (the paper's 3.2·10¹⁸ N⁴).

use crate::sim::{LinearResponse, Run};
use crate::stats::{LaneSum, percentile_with_moments, std_about};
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

/// Every road-wear criterion of one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Criteria {
    /// The force exponent `n`.
    pub power: f64,
    /// Static aggregate of the left wheel path at zero crossfall, `Σ_j P_j,static^n`,
    /// N^n (the normalizer of `p95_norm_left`; the right one's for a symmetric vehicle).
    pub static_aggregate_zero_crossfall: f64,
    /// Static aggregate of the right wheel path at zero crossfall, N^n (MODEL.md 4:
    /// each wheel path is normalized by its own; they differ only with an eccentric CG).
    pub static_aggregate_zero_crossfall_right: f64,
    /// Static aggregates of the left and right wheel paths at this crossfall, N^n.
    pub static_aggregate_left: f64,
    /// See `static_aggregate_left`.
    pub static_aggregate_right: f64,
    /// 95th percentile of the left aggregate over the stations, N^n.
    pub p95_left: f64,
    /// 95th percentile of the right aggregate, N^n.
    pub p95_right: f64,
    /// `p95_left` / the left path's static zero-crossfall aggregate.
    pub p95_norm_left: f64,
    /// `p95_right` / the right path's static zero-crossfall aggregate.
    pub p95_norm_right: f64,
    /// `100·(A95_L − A95_R)/((A95_L + A95_R)/2)`, % (Table 5-1).
    pub lr_difference_pct: f64,
    /// DAFC `1 + 1.65·σ_A/m_A` of the left wheel path (paper Eq. 3).
    pub dafc_left: f64,
    /// DAFC of the right wheel path.
    pub dafc_right: f64,
    /// Dynamic load coefficient (std/mean) of each wheel force (FL, FR, RL, RR, …).
    pub dlc: Vec<f64>,
    /// Mean wheel force at the stations, N (same order).
    pub mean_force_n: Vec<f64>,
    /// Load equivalency of each static axle load at this crossfall relative to the
    /// zero-crossfall static axle load, per wheel path (`(P/P_ref)^n` averaged over
    /// the wheel path's axles): left, right.
    pub static_lef_left: f64,
    /// See `static_lef_left`.
    pub static_lef_right: f64,
    /// Fraction of stations at which some wheel had lifted off.
    pub liftoff_fraction: f64,
}

impl Criteria {
    /// Every scalar number with its name, in the order of the fields (the per-wheel
    /// ones as `dlc_<wheel>` and `mean_force_<wheel>_n` with `wheel_names`).
    pub fn values(&self, wheel_names: &[String]) -> Vec<(String, f64)> {
        let mut v: Vec<(String, f64)> = [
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
        ]
        .into_iter()
        .map(|(k, x)| (k.to_string(), x))
        .collect();
        for (w, x) in wheel_names.iter().zip(&self.dlc) {
            v.push((format!("dlc_{w}"), *x));
        }
        for (w, x) in wheel_names.iter().zip(&self.mean_force_n) {
            v.push((format!("mean_force_{w}_n"), *x));
        }
        v.push(("static_lef_left".into(), self.static_lef_left));
        v.push(("static_lef_right".into(), self.static_lef_right));
        v.push(("liftoff_fraction".into(), self.liftoff_fraction));
        v
    }

    /// `self` if every number is finite, else a run failure naming the first that
    /// is not: no `inf` or `NaN` ever leaves the library as a result.
    pub fn checked(self) -> Result<Criteria> {
        let names: Vec<String> = (0..self.dlc.len()).map(|w| format!("wheel{w}")).collect();
        match self
            .values(&names)
            .into_iter()
            .chain(std::iter::once((
                "static_aggregate_zero_crossfall_right".to_string(),
                self.static_aggregate_zero_crossfall_right,
            )))
            .find(|(_, v)| !v.is_finite())
        {
            None => Ok(self),
            Some((name, v)) => Err(Error::run_failed(format!(
                "criterion `{name}` came out as {v} (forces too large for the power {}, or every tyre off the road)",
                self.power
            ))),
        }
    }
}

/// The criteria of `run` for force exponent `power`, normalized by the static wheel
/// loads at zero crossfall `static_zero_n` (FL, FR, RL, RR, …).
pub fn criteria(run: &Run, static_zero_n: &[f64], power: f64) -> Result<Criteria> {
    criteria_of(
        &run.force_n,
        &run.static_loads_n,
        run.liftoff_stations,
        static_zero_n,
        power,
    )
}

/// `Σ_axles f(wheel)` over one wheel path's wheels (`side` 0 left, 1 right), in axle order.
#[inline]
fn path_sum(nw: usize, side: usize, f: impl Fn(usize) -> f64) -> f64 {
    let mut s = f(side);
    let mut w = side + 2;
    while w < nw {
        s += f(w);
        w += 2;
    }
    s
}

/// The criteria of station forces `force_n` (per wheel: FL, FR, RL, RR, …) with
/// static loads `static_n` at the run's crossfall: one pass for the aggregates and
/// moments, then two linear-time selections for the percentiles.
pub fn criteria_of(
    force_n: &[Vec<f64>],
    static_n: &[f64],
    liftoff_stations: usize,
    static_zero_n: &[f64],
    power: f64,
) -> Result<Criteria> {
    let f = force_n;
    let (nw, _) = check_series(f, static_n, static_zero_n, power)?;
    let mut mean_force = vec![0.0; nw];
    let agg = |side: usize, out: &mut Vec<f64>, mean_force: &mut [f64]| {
        path_aggregate(f, side, power, out, mean_force)
    };
    with_scratch(|left, right| {
        let mean_left = agg(0, left, &mut mean_force);
        let mean_right = agg(1, right, &mut mean_force);
        let dlc = (0..nw)
            .map(|t| std_about(&f[t], mean_force[t]) / mean_force[t])
            .collect();
        let moments = [
            (mean_left, std_about(left, mean_left)),
            (mean_right, std_about(right, mean_right)),
        ];
        assemble(
            left,
            right,
            moments,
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

/// `(wheels, stations)` of station forces `f` (per wheel) with static loads
/// `static_n` and `static_zero_n` for each, when they fit together and `power`
/// is an exponent.
fn check_series(
    f: &[Vec<f64>],
    static_n: &[f64],
    static_zero_n: &[f64],
    power: f64,
) -> Result<(usize, usize)> {
    if !(power.is_finite() && power > 0.0) {
        return Err(Error::param("power", power, "a force exponent > 0"));
    }
    let nw = f.len();
    let n = f.first().map_or(0, |v| v.len());
    if nw < 2 || !nw.is_multiple_of(2) || static_n.len() != nw || static_zero_n.len() != nw {
        return Err(Error::param(
            "force_n",
            format!("{nw} wheel series"),
            "two per axle, with static loads for each",
        ));
    }
    if n == 0 || f.iter().any(|v| v.len() != n) {
        return Err(Error::param(
            "section",
            n,
            "at least one station, the same for every wheel",
        ));
    }
    Ok((nw, n))
}

/// The aggregate `Σ_j P_j^n` of wheel path `side` at every station into `out`,
/// wheel by wheel over whole series (it vectorizes), adding in the order of
/// `path_sum` (the same bits as station by station); each wheel's mean into
/// `mean_force`, and the aggregate's mean returned, from sums read in the same
/// pass (the bits of `mean_std`'s first pass).
fn path_aggregate(
    f: &[Vec<f64>],
    side: usize,
    power: f64,
    out: &mut Vec<f64>,
    mean_force: &mut [f64],
) -> f64 {
    let n = f[0].len();
    let nf = n as f64;
    out.clear();
    out.resize(n, 0.0);
    let mut sum_a = LaneSum::default();
    for (i, w) in (side..f.len()).step_by(2).enumerate() {
        let fw = &f[w][..n];
        let (sum_w, sum_out) = match (power == 4.0, i == 0) {
            (true, true) => LaneSum::zip_update(fw, out, |_, x| pow4(x)),
            (true, false) => LaneSum::zip_update(fw, out, |o, x| o + pow4(x)),
            (false, true) => LaneSum::zip_update(fw, out, |_, x| pow(x, power)),
            (false, false) => LaneSum::zip_update(fw, out, |o, x| o + pow(x, power)),
        };
        mean_force[w] = sum_w.total() / nf;
        sum_a = sum_out;
    }
    sum_a.total() / nf
}

/// The 95th percentiles of the left and right aggregates of `run`, normalized by
/// the static aggregates at zero crossfall: [`Criteria::p95_norm_left`] and
/// `_right` (the same bits) without the rest of the criteria, which a network
/// does not write for a whole section.
pub fn p95_norm(run: &Run, static_zero_n: &[f64], power: f64) -> Result<[f64; 2]> {
    let f = &run.force_n;
    let (nw, _) = check_series(f, &run.static_loads_n, static_zero_n, power)?;
    let mut mean_force = vec![0.0; nw];
    let p95 = with_scratch(|left, right| {
        [(0, left), (1, right)].map(|(side, a)| {
            let mean = path_aggregate(f, side, power, a, &mut mean_force);
            let sd = std_about(a, mean);
            let zero = path_sum(nw, side, |w| pow(static_zero_n[w], power));
            percentile_with_moments(a, 95.0, mean, sd) / zero
        })
    });
    match p95.iter().position(|v| !v.is_finite()) {
        None => Ok(p95),
        Some(side) => Err(Error::run_failed(format!(
            "criterion `p95_norm_{}` came out as {} (forces too large for the power {power}, or every tyre off the road)",
            ["left", "right"][side],
            p95[side]
        ))),
    }
}

/// The criteria of the in-contact run `lin` over its road scaled by `scale`
/// (forces `static + scale·dynamic`), without building the force series: the wheel
/// means and standard deviations follow from those of the dynamic part exactly.
/// The caller checks [`LinearResponse::stays_in_contact`] first.
pub fn criteria_scaled(
    lin: &LinearResponse,
    scale: f64,
    static_zero_n: &[f64],
    power: f64,
) -> Result<Criteria> {
    if !(power.is_finite() && power > 0.0) {
        return Err(Error::param("power", power, "a force exponent > 0"));
    }
    let s = &lin.static_loads_n;
    let d = &lin.dynamic_n;
    let nw = d.len();
    let n = d.first().map_or(0, |v| v.len());
    if n == 0 {
        return Err(Error::param("section", 0, "at least one station"));
    }
    // Wheel by wheel over whole series (it vectorizes), adding in the order of
    // `path_sum`: the same bits.
    let agg = |side: usize, out: &mut Vec<f64>| {
        out.clear();
        out.resize(n, 0.0);
        for (i, w) in (side..nw).step_by(2).enumerate() {
            let (sw, dw) = (s[w], &d[w][..n]);
            if power == 4.0 {
                if i == 0 {
                    out.iter_mut()
                        .zip(dw)
                        .for_each(|(o, x)| *o = pow4(sw + scale * x));
                } else {
                    out.iter_mut()
                        .zip(dw)
                        .for_each(|(o, x)| *o += pow4(sw + scale * x));
                }
            } else if i == 0 {
                out.iter_mut()
                    .zip(dw)
                    .for_each(|(o, x)| *o = pow(sw + scale * x, power));
            } else {
                out.iter_mut()
                    .zip(dw)
                    .for_each(|(o, x)| *o += pow(sw + scale * x, power));
            }
        }
    };
    let mut mean_force = vec![0.0; nw];
    let mut dlc = vec![0.0; nw];
    for t in 0..nw {
        mean_force[t] = s[t] + scale * lin.dynamic_mean_n[t];
        dlc[t] = scale.abs() * lin.dynamic_std_n[t] / mean_force[t];
    }
    with_scratch(|left, right| {
        agg(0, left);
        agg(1, right);
        let moments = [mean_std(left), mean_std(right)];
        assemble(
            left,
            right,
            moments,
            mean_force,
            dlc,
            s,
            0,
            static_zero_n,
            power,
        )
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

/// The criteria from the two aggregate series, their means and standard deviations,
/// and the per-wheel statistics.
#[allow(clippy::too_many_arguments)]
fn assemble(
    left: &mut [f64],
    right: &mut [f64],
    [(mean_left, sd_left), (mean_right, sd_right)]: [(f64, f64); 2],
    mean_force: Vec<f64>,
    dlc: Vec<f64>,
    static_n: &[f64],
    liftoff_stations: usize,
    static_zero_n: &[f64],
    power: f64,
) -> Criteria {
    let nf = left.len() as f64;
    let nw = static_n.len();
    let s = static_n;
    let static_zero_left = path_sum(nw, 0, |w| pow(static_zero_n[w], power));
    let static_zero_right = path_sum(nw, 1, |w| pow(static_zero_n[w], power));
    let static_left = path_sum(nw, 0, |w| pow(s[w], power));
    let static_right = path_sum(nw, 1, |w| pow(s[w], power));
    let p95_left = percentile_with_moments(left, 95.0, mean_left, sd_left);
    let p95_right = percentile_with_moments(right, 95.0, mean_right, sd_right);
    let axles = (nw / 2) as f64;
    let lef = |side: usize| {
        path_sum(nw, side, |w| {
            load_equivalency(s[w], static_zero_n[w], power)
        }) / axles
    };
    Criteria {
        power,
        static_aggregate_zero_crossfall: static_zero_left,
        static_aggregate_zero_crossfall_right: static_zero_right,
        static_aggregate_left: static_left,
        static_aggregate_right: static_right,
        p95_left,
        p95_right,
        p95_norm_left: p95_left / static_zero_left,
        p95_norm_right: p95_right / static_zero_right,
        lr_difference_pct: 100.0 * (p95_left - p95_right) / (0.5 * (p95_left + p95_right)),
        dafc_left: 1.0 + 1.65 * sd_left / static_left,
        dafc_right: 1.0 + 1.65 * sd_right / static_right,
        dlc,
        mean_force_n: mean_force,
        static_lef_left: lef(0),
        static_lef_right: lef(1),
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
    fn the_p95_alone_has_the_criteria_s_bits() {
        // A rough road with lift-off and a fractional power too.
        let road = crate::reference::paper_road(8.0, 3).unwrap();
        let (sim, cfg) = crate::reference::paper_simulator(&road, 100.0, 3.0).unwrap();
        let run = sim.run(&road, cfg.section_m, cfg.station_dx_m).unwrap();
        let zero = crate::vehicle::Model::zero_crossfall_loads_n(
            &crate::vehicle::VehicleParams::default(),
        )
        .unwrap();
        for power in [4.0, 2.5] {
            let c = criteria(&run, &zero, power).unwrap();
            let p = p95_norm(&run, &zero, power).unwrap();
            assert_eq!(p[0].to_bits(), c.p95_norm_left.to_bits(), "power {power}");
            assert_eq!(p[1].to_bits(), c.p95_norm_right.to_bits(), "power {power}");
            // And the wheels' means are `mean_std`'s.
            for (w, f) in run.force_n.iter().enumerate() {
                assert_eq!(c.mean_force_n[w].to_bits(), mean_std(f).0.to_bits());
                let dlc = mean_std(f).1 / mean_std(f).0;
                assert_eq!(c.dlc[w].to_bits(), dlc.to_bits());
            }
        }
    }

    #[test]
    fn load_equivalency_fourth_power_law() {
        // Twice the reference load does 2⁴ = 16 times the damage.
        assert!((load_equivalency(160_000.0, 80_000.0, 4.0) - 16.0).abs() < 1e-12);
    }
}
