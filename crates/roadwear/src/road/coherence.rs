//! Coherence between two parallel wheel paths (MODEL.md 2.3).

use std::borrow::Borrow;
use std::f64::consts::PI;
use std::sync::Arc;

use crate::{Error, Result};

/// How the second track relates to the first.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Coherence {
    /// Homogeneous isotropic surface: `ρ(n) = 2(κ/2)^ν K_ν(κ)/Γ(ν)`, `κ = 2πnB`, `ν = w/2`.
    #[default]
    Isotropic,
    /// Independent tracks (`ρ = 0`).
    Independent,
    /// The same profile under both wheels (`ρ = 1`).
    Identical,
    /// A tabulated coherence `γ²(n)` (fitted to a measured pair or read from a
    /// file): `ρ = sqrt(γ²)`, the table interpolated as [`CoherenceTable::gamma2`] says.
    Table(Arc<CoherenceTable>),
}

impl Coherence {
    /// Lower-case name as used in titles and files.
    pub fn name(&self) -> &'static str {
        match self {
            Coherence::Isotropic => "isotropic",
            Coherence::Independent => "independent",
            Coherence::Identical => "identical",
            Coherence::Table(_) => "tabulated",
        }
    }
}

/// A coherence `γ²(n) = |G_LR|²/(G_LL·G_RR)` (magnitude-squared, as `road analyze`
/// estimates it) at increasing spatial frequencies.
///
/// Between the points it is linear in `ln n`, beyond the ends it is held at the
/// end values, and it is clamped to `[0, 1]`.
#[derive(Debug, Clone, PartialEq)]
pub struct CoherenceTable {
    n_cycles_per_m: Vec<f64>,
    gamma2: Vec<f64>,
}

impl CoherenceTable {
    /// A checked table: at least one point, frequencies finite, `> 0` and
    /// strictly increasing, every `γ²` in `[0, 1]`; errors name the point.
    pub fn new(n_cycles_per_m: Vec<f64>, gamma2: Vec<f64>) -> Result<Self> {
        if n_cycles_per_m.len() != gamma2.len() {
            return Err(Error::param(
                "coherence table",
                format!(
                    "{} frequencies, {} values",
                    n_cycles_per_m.len(),
                    gamma2.len()
                ),
                "one coherence per frequency",
            ));
        }
        if n_cycles_per_m.is_empty() {
            return Err(Error::param(
                "coherence table",
                "no point",
                "at least one point",
            ));
        }
        for (i, (&n, &g)) in n_cycles_per_m.iter().zip(&gamma2).enumerate() {
            if !(n.is_finite() && n > 0.0) {
                return Err(Error::param(
                    &format!("n_cycles_per_m[{i}]"),
                    n,
                    "a finite frequency > 0 cycles/m",
                ));
            }
            if i > 0 && n <= n_cycles_per_m[i - 1] {
                return Err(Error::param(
                    &format!("n_cycles_per_m[{i}]"),
                    n,
                    &format!(
                        "a frequency above the previous one, {}",
                        n_cycles_per_m[i - 1]
                    ),
                ));
            }
            if !(0.0..=1.0).contains(&g) {
                return Err(Error::param(
                    &format!("coherence[{i}]"),
                    g,
                    "a coherence γ² in [0, 1]",
                ));
            }
        }
        Ok(CoherenceTable {
            n_cycles_per_m,
            gamma2,
        })
    }

    /// The tabulated frequencies, cycles/m.
    pub fn n_cycles_per_m(&self) -> &[f64] {
        &self.n_cycles_per_m
    }

    /// The tabulated coherences `γ²`.
    pub fn gamma2_values(&self) -> &[f64] {
        &self.gamma2
    }

    /// `γ²(n)`: linear in `ln n` between the points, held beyond the ends
    /// (and for `n ≤ 0`), clamped to `[0, 1]`; NaN for a NaN `n`.
    pub fn gamma2(&self, n_cycles_per_m: f64) -> f64 {
        let (ns, gs) = (&self.n_cycles_per_m, &self.gamma2);
        let n = n_cycles_per_m.abs();
        if n.is_nan() {
            return f64::NAN;
        }
        let last = ns.len() - 1;
        let g = if n <= ns[0] {
            gs[0]
        } else if n >= ns[last] {
            gs[last]
        } else {
            // First point above n: 1 ≤ k ≤ last.
            let k = ns.partition_point(|&x| x <= n);
            let t = (n / ns[k - 1]).ln() / (ns[k] / ns[k - 1]).ln();
            gs[k - 1] + t * (gs[k] - gs[k - 1])
        };
        g.clamp(0.0, 1.0)
    }
}

/// The (real) coherence function `ρ(n)` between tracks `track_width_m` apart
/// for a surface of waviness `waviness`; the estimated coherence is `ρ²`.
///
/// Isotropic: exactly 1 when `n = 0` or `B = 0`, clamped to `[0, 1]`;
/// `|n|` and `|B|` are used; `waviness ≤ 0` is the limit `ν → 0` (ρ = 0 for κ > 0).
/// A NaN input gives NaN.
/// A table ignores the track width and waviness: `ρ = sqrt(γ²(n))`.
pub fn rho(
    model: impl Borrow<Coherence>,
    n_cycles_per_m: f64,
    track_width_m: f64,
    waviness: f64,
) -> f64 {
    match model.borrow() {
        Coherence::Independent => 0.0,
        Coherence::Identical => 1.0,
        Coherence::Isotropic => isotropic(n_cycles_per_m, track_width_m, waviness),
        Coherence::Table(t) => t.gamma2(n_cycles_per_m).sqrt(),
    }
}

/// `2(κ/2)^ν K_ν(κ)/Γ(ν)` with the limits handled so `puruspe` never panics.
fn isotropic(n: f64, b: f64, w: f64) -> f64 {
    if n.is_nan() || b.is_nan() || w.is_nan() {
        return f64::NAN;
    }
    let kappa = 2.0 * PI * n.abs() * b.abs();
    if kappa == 0.0 {
        return 1.0;
    }
    if w <= 0.0 || kappa > 700.0 || kappa.is_infinite() {
        // ν → 0 makes 1/Γ(ν) → 0; for κ > 700, K_ν(κ) ~ e^{−κ} underflows.
        return 0.0;
    }
    let nu = 0.5 * w;
    if nu.is_infinite() {
        return 1.0;
    }
    if nu * (2.0 / kappa).ln() > 600.0 {
        // K_ν(κ) would overflow; here 1 − ρ is below round-off for any ν > 1
        // and below 1e-5 for any ν (κ < 1e-100).
        return 1.0;
    }
    let (_, k_nu, _, _) = puruspe::besselik(nu, kappa);
    let r = 2.0 * (0.5 * kappa).powf(nu) / puruspe::gamma(nu) * k_nu;
    r.clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_checks_and_interpolates() {
        assert!(CoherenceTable::new(vec![], vec![]).is_err());
        assert!(CoherenceTable::new(vec![0.1, 0.1], vec![0.5, 0.5]).is_err());
        assert!(CoherenceTable::new(vec![0.0, 0.1], vec![0.5, 0.5]).is_err());
        assert!(CoherenceTable::new(vec![0.1], vec![1.5]).is_err());
        assert!(CoherenceTable::new(vec![0.1], vec![0.5, 0.2]).is_err());
        let t = CoherenceTable::new(vec![0.01, 0.1, 1.0], vec![1.0, 0.5, 0.0]).unwrap();
        assert_eq!(t.gamma2(0.001), 1.0);
        assert_eq!(t.gamma2(0.1), 0.5);
        assert_eq!(t.gamma2(5.0), 0.0);
        // A quarter of the way from 0.1 to 1 in ln n.
        assert!((t.gamma2(10f64.powf(-0.75)) - 0.375).abs() < 1e-15);
        assert!(t.gamma2(f64::NAN).is_nan());
        let one = CoherenceTable::new(vec![0.3], vec![0.25]).unwrap();
        assert_eq!(one.gamma2(0.01), 0.25);
        assert_eq!(one.gamma2(3.0), 0.25);
    }

    #[test]
    fn w2_matches_kappa_k1() {
        // K_1(1) = 0.6019072302 (Abramowitz & Stegun table 9.8), κ = 1 ⇒ ρ = K_1(1).
        let b = 1.0 / (2.0 * PI);
        let r = rho(Coherence::Isotropic, 1.0, b, 2.0);
        assert!((r - 0.601_907_230_2).abs() < 1e-9, "{r}");
        // K_1(0.1) = 9.853844780870606 (A&S 9.8) ⇒ ρ(κ = 0.1) = 0.9853844780870606.
        let r = rho(Coherence::Isotropic, 0.1, b, 2.0);
        assert!((r - 0.985_384_478_087_060_6).abs() < 1e-9, "{r}");
        // K_1(2) = 0.1398658818 (A&S 9.8) ⇒ ρ(κ = 2) = 0.2797317636.
        let r = rho(Coherence::Isotropic, 2.0, b, 2.0);
        assert!((r - 0.279_731_763_6).abs() < 1e-9, "{r}");
    }

    #[test]
    fn w3_matches_closed_form_k_three_halves() {
        // K_{3/2}(x) = sqrt(π/(2x))·e^{−x}·(1 + 1/x); Γ(3/2) = sqrt(π)/2.
        let b = 1.0 / (2.0 * PI);
        for kappa in [0.01, 0.3, 1.0, 2.5, 7.0, 20.0] {
            let k = (PI / (2.0 * kappa)).sqrt() * (-kappa).exp() * (1.0 + 1.0 / kappa);
            let expect = 2.0 * (kappa / 2.0f64).powf(1.5) * k / (PI.sqrt() / 2.0);
            let r = rho(Coherence::Isotropic, kappa, b, 3.0);
            assert!(
                (r - expect).abs() < 1e-12 * (1.0 + expect),
                "κ {kappa}: {r} vs {expect}"
            );
        }
    }

    #[test]
    fn limits_and_other_models() {
        assert_eq!(rho(Coherence::Isotropic, 0.0, 2.0, 2.0), 1.0);
        assert_eq!(rho(Coherence::Isotropic, 0.3, 0.0, 2.0), 1.0);
        assert_eq!(rho(Coherence::Isotropic, 1e6, 2.0, 2.0), 0.0);
        assert_eq!(rho(Coherence::Isotropic, 1e-200, 2.0, 5.0), 1.0);
        assert_eq!(rho(Coherence::Independent, 0.1, 2.0, 2.0), 0.0);
        assert_eq!(rho(Coherence::Identical, 0.1, 2.0, 2.0), 1.0);
        let t = Coherence::Table(Arc::new(
            CoherenceTable::new(vec![0.1, 1.0], vec![0.81, 0.01]).unwrap(),
        ));
        assert_eq!(rho(&t, 0.01, 2.0, 2.0), 0.9);
        assert_eq!(rho(&t, 10.0, 2.0, 2.0), 0.1);
        // Halfway in ln n: γ² = 0.41.
        assert!((rho(&t, 10f64.sqrt() / 10.0, 2.0, 2.0) - 0.41f64.sqrt()).abs() < 1e-15);
        // Monotone decreasing in κ, inside [0, 1], for every allowed waviness.
        for w in [0.5, 1.0, 2.0, 3.0, 4.5, 5.0] {
            let mut prev = 1.0;
            for i in 1..400 {
                let r = rho(Coherence::Isotropic, 0.005 * i as f64, 2.0, w);
                assert!(
                    (0.0..=1.0).contains(&r) && r <= prev + 1e-12,
                    "w {w}, i {i}: {r}"
                );
                prev = r;
            }
        }
        // Small κ, ν = 1: ρ ≈ 1 + (κ²/2)·ln(κ/2) (series of κ K_1(κ)), so ρ → 1.
        let r = rho(Coherence::Isotropic, 1e-6, 1.0, 2.0);
        assert!((1.0 - r) < 1e-9, "{r}");
    }
}
