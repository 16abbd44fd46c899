//! Sensitivity designs and estimators, with no physics and no I/O: the points
//! to run and what their responses say about each factor.
//!
//! - **One at a time** ([`oat_points`], [`oat_effect`]): the baseline and, per
//!   factor, its low and high value with every other factor at its baseline;
//!   the central elasticity `((y₊ − y₋)/y₀) / ((p₊ − p₋)/p₀)` and the absolute
//!   effect `y₊ − y₋`.
//! - **Morris elementary effects** ([`morris_design`], [`morris_indices`]): `r`
//!   trajectories on a `p`-level grid of the unit hypercube (Morris 1991;
//!   Campolongo, Cariboni & Saltelli 2007 for μ*), each moving every factor once
//!   by `Δ = p / (2(p − 1))` in a random order. An elementary effect is
//!   `EE = (y(upper) − y(lower)) / Δ`, in output units per the factor's whole
//!   range (as SALib's); `μ* = mean |EE|`, `μ = mean EE`, `σ` the sample standard
//!   deviation (`r − 1` in the denominator) of EE.
//!
//! Trajectory `t` comes from `ChaCha8Rng::seed_from_u64(seed)` on stream `t`, so it
//! is the same whatever `r` and whatever thread runs it: the first `r′` of `r`
//! trajectories are exactly the design of `r′` ([`convergence_counts`]).
//!
//! ```
//! use roadwear::sensitivity::{Factor, morris_design, morris_indices};
//! // y = 3·x0 − 2·x1 on [0, 1]²: every elementary effect is the coefficient.
//! let f = [Factor::range("x0", 0.5, 0.0, 1.0), Factor::range("x1", 0.5, 0.0, 1.0)];
//! let d = morris_design(2, 8, 4, 1).unwrap();
//! let y: Vec<f64> = d.scaled(&f).iter().map(|x| 3.0 * x[0] - 2.0 * x[1]).collect();
//! let m = morris_indices(&d, &y, 8);
//! assert!((m[0].mu_star - 3.0).abs() < 1e-12 && (m[1].mu + 2.0).abs() < 1e-12);
//! assert!(m[0].sigma.abs() < 1e-12);
//! ```

use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};

use crate::{Error, Result};

/// Default Morris trajectories `r`.
pub const DEFAULT_TRAJECTORIES: usize = 16;
/// Default Morris grid levels `p` (even, so every level has one step inside the grid).
pub const DEFAULT_LEVELS: usize = 4;
/// Most Morris trajectories.
pub const MAX_TRAJECTORIES: usize = 10_000;
/// Most grid levels.
pub const MAX_LEVELS: usize = 100;

/// One uncertain input: its baseline and the interval it is varied over.
#[derive(Debug, Clone, PartialEq)]
pub struct Factor {
    /// Its name (a vehicle key).
    pub name: String,
    /// Baseline value (the vehicle's own).
    pub base: f64,
    /// Low end: OAT's low point, Morris's grid level 0.
    pub low: f64,
    /// High end: OAT's high point, Morris's grid level `p − 1`.
    pub high: f64,
}

impl Factor {
    /// `base · (1 ± fraction)` (a relative step, `fraction = 0.1` for ±10 %).
    pub fn relative(name: impl Into<String>, base: f64, fraction: f64) -> Factor {
        let d = (base * fraction).abs();
        Factor::range(name, base, base - d, base + d)
    }

    /// `base ± step` (an absolute step).
    pub fn step(name: impl Into<String>, base: f64, step: f64) -> Factor {
        Factor::range(name, base, base - step.abs(), base + step.abs())
    }

    /// `[low, high]` around `base`.
    pub fn range(name: impl Into<String>, base: f64, low: f64, high: f64) -> Factor {
        Factor {
            name: name.into(),
            base,
            low,
            high,
        }
    }

    /// The value at `u ∈ [0, 1]` of the range.
    pub fn at(&self, u: f64) -> f64 {
        self.low + u * (self.high - self.low)
    }
}

/// The OAT points: the baseline, then for each factor its low and its high value
/// (every other factor at its baseline); `1 + 2k` points of `k` values.
pub fn oat_points(factors: &[Factor]) -> Vec<Vec<f64>> {
    let base: Vec<f64> = factors.iter().map(|f| f.base).collect();
    let mut out = vec![base.clone()];
    for (i, f) in factors.iter().enumerate() {
        for v in [f.low, f.high] {
            let mut p = base.clone();
            p[i] = v;
            out.push(p);
        }
    }
    out
}

/// What one factor's OAT pair says about one output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OatEffect {
    /// Output at the baseline.
    pub y_base: f64,
    /// Output at the factor's low value.
    pub y_low: f64,
    /// Output at the factor's high value.
    pub y_high: f64,
    /// `y_high − y_low`, output units.
    pub delta_y: f64,
    /// `((y_high − y_low)/y_base) / ((high − low)/base)`: `None` when the output's
    /// or the factor's baseline is 0 (no relative change is defined).
    pub elasticity: Option<f64>,
}

/// The central effect of `factor` from its OAT outputs.
pub fn oat_effect(factor: &Factor, y_base: f64, y_low: f64, y_high: f64) -> OatEffect {
    let delta_y = y_high - y_low;
    let dp = factor.high - factor.low;
    let elasticity = (y_base != 0.0 && factor.base != 0.0 && dp != 0.0)
        .then(|| (delta_y / y_base) / (dp / factor.base))
        .filter(|e| e.is_finite());
    OatEffect {
        y_base,
        y_low,
        y_high,
        delta_y,
        elasticity,
    }
}

/// Indices of `values` by decreasing magnitude (ties: the earlier first): a ranking.
pub fn rank_by_magnitude(values: &[f64]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..values.len()).collect();
    idx.sort_by(|&a, &b| values[b].abs().total_cmp(&values[a].abs()).then(a.cmp(&b)));
    idx
}

/// One Morris trajectory in the unit hypercube: `k + 1` points, point `s + 1`
/// differing from point `s` in factor `order[s]` only, by ±Δ.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// The points, each `k` values in `[0, 1]`.
    pub points: Vec<Vec<f64>>,
    /// The factor moved at each step.
    pub order: Vec<usize>,
}

/// A Morris design: `r` trajectories of `k` factors on a `levels`-level grid.
#[derive(Debug, Clone, PartialEq)]
pub struct MorrisDesign {
    /// Factors `k`.
    pub factors: usize,
    /// Grid levels `p`.
    pub levels: usize,
    /// The step `Δ = p / (2(p − 1))`, unit scale.
    pub delta: f64,
    /// The trajectories.
    pub trajectories: Vec<Trajectory>,
}

/// `r` Morris trajectories for `k` factors on a `levels`-level grid from `seed`.
///
/// Each factor starts at a grid level drawn uniformly from the `p` levels and
/// moves by `+Δ` from the lower half, `−Δ` from the upper half (so every move
/// stays on the grid and the visited levels are uniform); the factors move in a
/// random order (Fisher–Yates).
pub fn morris_design(k: usize, r: usize, levels: usize, seed: u64) -> Result<MorrisDesign> {
    if k == 0 {
        return Err(Error::param("factors", 0, "at least one factor to vary"));
    }
    if !(1..=MAX_TRAJECTORIES).contains(&r) {
        return Err(Error::param(
            "trajectories",
            r,
            &format!("from 1 to {MAX_TRAJECTORIES} trajectories"),
        ));
    }
    if levels < 2 || !levels.is_multiple_of(2) || levels > MAX_LEVELS {
        return Err(Error::param(
            "levels",
            levels,
            &format!("an even number of grid levels from 2 to {MAX_LEVELS}"),
        ));
    }
    let p = levels;
    let delta = p as f64 / (2.0 * (p - 1) as f64);
    let half = p / 2;
    let trajectories = (0..r)
        .map(|t| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(t as u64);
            let start: Vec<usize> = (0..k).map(|_| rng.random_range(0..p)).collect();
            let mut order: Vec<usize> = (0..k).collect();
            for i in (1..k).rev() {
                order.swap(i, rng.random_range(0..=i));
            }
            let mut x: Vec<f64> = start.iter().map(|&l| l as f64 / (p - 1) as f64).collect();
            let mut points = vec![x.clone()];
            for &i in &order {
                // Level l moves to l + p/2 (lower half) or l − p/2 (upper half): ±Δ exactly.
                let to = if start[i] < half {
                    start[i] + half
                } else {
                    start[i] - half
                };
                x[i] = to as f64 / (p - 1) as f64;
                points.push(x.clone());
            }
            Trajectory { points, order }
        })
        .collect();
    Ok(MorrisDesign {
        factors: k,
        levels,
        delta,
        trajectories,
    })
}

impl MorrisDesign {
    /// Every point of every trajectory, in order, in the factors' own values.
    pub fn scaled(&self, factors: &[Factor]) -> Vec<Vec<f64>> {
        self.trajectories
            .iter()
            .flat_map(|t| t.points.iter())
            .map(|u| u.iter().zip(factors).map(|(&u, f)| f.at(u)).collect())
            .collect()
    }

    /// Points in all: `r·(k + 1)`.
    pub fn len(&self) -> usize {
        self.trajectories.len() * (self.factors + 1)
    }

    /// Whether it has no points.
    pub fn is_empty(&self) -> bool {
        self.trajectories.is_empty()
    }
}

/// The elementary effects `[factor][trajectory]` of the first `r` trajectories
/// from the outputs `y` at the points of [`MorrisDesign::scaled`], in order.
///
/// # Panics
/// If `y` is shorter than the first `r` trajectories' points.
pub fn elementary_effects(design: &MorrisDesign, y: &[f64], r: usize) -> Vec<Vec<f64>> {
    let k = design.factors;
    let mut ee = vec![Vec::with_capacity(r); k];
    for (t, traj) in design.trajectories.iter().take(r).enumerate() {
        let ys = &y[t * (k + 1)..(t + 1) * (k + 1)];
        for (s, &i) in traj.order.iter().enumerate() {
            let up = traj.points[s + 1][i] > traj.points[s][i];
            let d = ys[s + 1] - ys[s];
            ee[i].push(if up { d } else { -d } / design.delta);
        }
    }
    ee
}

/// μ*, μ and σ of one factor's elementary effects.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MorrisIndex {
    /// Mean of |EE|, output units per the factor's range.
    pub mu_star: f64,
    /// Mean of EE.
    pub mu: f64,
    /// Sample standard deviation of EE (0 for one trajectory).
    pub sigma: f64,
}

/// [`MorrisIndex`] of each factor from the first `r` trajectories.
pub fn morris_indices(design: &MorrisDesign, y: &[f64], r: usize) -> Vec<MorrisIndex> {
    elementary_effects(design, y, r)
        .iter()
        .map(|e| {
            let n = e.len() as f64;
            let mu = e.iter().sum::<f64>() / n;
            let mu_star = e.iter().map(|x| x.abs()).sum::<f64>() / n;
            let sigma = if e.len() > 1 {
                (e.iter().map(|x| (x - mu).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
            } else {
                0.0
            };
            MorrisIndex { mu_star, mu, sigma }
        })
        .collect()
}

/// The trajectory counts the convergence of μ* is shown at: 2, 4, 8, … below `r`, and `r`.
pub fn convergence_counts(r: usize) -> Vec<usize> {
    let mut out = Vec::new();
    let mut n = 2;
    while n < r {
        out.push(n);
        n *= 2;
    }
    out.push(r);
    out
}

#[cfg(test)]
mod unit_tests {
    use super::*;

    #[test]
    fn trajectories_move_one_factor_by_delta_on_the_grid() {
        let d = morris_design(5, 20, 6, 7).unwrap();
        assert_eq!(d.delta, 0.6);
        for t in &d.trajectories {
            let mut o = t.order.clone();
            o.sort_unstable();
            assert_eq!(o, [0, 1, 2, 3, 4]);
            for (s, &i) in t.order.iter().enumerate() {
                for j in 0..5 {
                    let dx = t.points[s + 1][j] - t.points[s][j];
                    if j == i {
                        assert!((dx.abs() - 0.6).abs() < 1e-12);
                    } else {
                        assert_eq!(dx, 0.0);
                    }
                }
                let level = t.points[s + 1][i] * 5.0;
                assert!(
                    (level - level.round()).abs() < 1e-9
                        && (0.0..=1.0).contains(&t.points[s + 1][i])
                );
            }
        }
    }

    #[test]
    fn a_prefix_of_trajectories_is_the_smaller_design() {
        let a = morris_design(3, 4, 4, 9).unwrap();
        let b = morris_design(3, 16, 4, 9).unwrap();
        assert_eq!(a.trajectories[..], b.trajectories[..4]);
        assert_ne!(morris_design(3, 4, 4, 10).unwrap(), a);
    }

    #[test]
    fn bad_designs_are_refused() {
        assert!(morris_design(0, 4, 4, 1).is_err());
        assert!(morris_design(2, 0, 4, 1).is_err());
        assert!(morris_design(2, 4, 3, 1).is_err());
    }

    #[test]
    fn convergence_counts_double_up_to_r() {
        assert_eq!(convergence_counts(16), [2, 4, 8, 16]);
        assert_eq!(convergence_counts(10), [2, 4, 8, 10]);
        assert_eq!(convergence_counts(1), [1]);
    }

    #[test]
    fn oat_points_and_ranking() {
        let f = [
            Factor::relative("a", 10.0, 0.1),
            Factor::step("b", 0.0, 2.0),
        ];
        assert_eq!(
            oat_points(&f),
            [
                vec![10.0, 0.0],
                vec![9.0, 0.0],
                vec![11.0, 0.0],
                vec![10.0, -2.0],
                vec![10.0, 2.0]
            ]
        );
        // A factor at 0 has no elasticity.
        assert_eq!(oat_effect(&f[1], 1.0, 0.5, 1.5).elasticity, None);
        assert_eq!(rank_by_magnitude(&[1.0, -3.0, 2.0, 3.0]), [1, 3, 2, 0]);
    }
}
