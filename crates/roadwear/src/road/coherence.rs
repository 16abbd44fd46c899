//! Coherence between two parallel wheel paths (MODEL.md 2.3).

/// How the second track relates to the first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Coherence {
    /// Homogeneous isotropic surface: `ρ(n) = 2(κ/2)^ν K_ν(κ)/Γ(ν)`, `κ = 2πnB`, `ν = w/2`.
    #[default]
    Isotropic,
    /// Independent tracks (`ρ = 0`).
    Independent,
    /// The same profile under both wheels (`ρ = 1`).
    Identical,
}

/// The (real) coherence function `ρ(n)` between tracks `track_width_m` apart
/// for a surface of waviness `waviness`; the estimated coherence is `ρ²`.
pub fn rho(model: Coherence, n_cycles_per_m: f64, track_width_m: f64, waviness: f64) -> f64 {
    let _ = (model, n_cycles_per_m, track_width_m, waviness);
    todo!("road helper")
}
