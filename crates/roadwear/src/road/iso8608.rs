//! ISO 8608 road roughness: PSD, classes, seeded dual-track synthesis (MODEL.md 2.1–2.3).

use super::{Coherence, Profile};
use crate::Result;

/// Reference spatial frequency `n0`, cycles/m.
pub const N0_CYCLES_PER_M: f64 = 0.1;
/// ISO 8608's spatial-frequency band, cycles/m (synthesis default and fitting band).
pub const ISO_BAND_CYCLES_PER_M: (f64, f64) = (0.011, 2.83);

/// ISO 8608 road classes A (best) to H.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum IsoClass {
    A,
    B,
    C,
    D,
    E,
    F,
    G,
    H,
}

impl IsoClass {
    /// All classes, best first.
    pub const ALL: [IsoClass; 8] = [
        IsoClass::A,
        IsoClass::B,
        IsoClass::C,
        IsoClass::D,
        IsoClass::E,
        IsoClass::F,
        IsoClass::G,
        IsoClass::H,
    ];

    /// Geometric-mean `G_d(n0)` of the class, m³ (A = 16·10⁻⁶ … H = 262 144·10⁻⁶).
    pub fn gd0_m3(self) -> f64 {
        16e-6 * 4f64.powi(self as i32)
    }

    /// Class limits of `G_d(n0)`, m³: a factor 2 either side of the geometric mean
    /// (A has no lower limit, H no upper one).
    pub fn bounds_m3(self) -> (f64, f64) {
        let g = self.gd0_m3();
        (g / 2.0, g * 2.0)
    }

    /// The class whose limits hold `gd0_m3`.
    pub fn classify(gd0_m3: f64) -> IsoClass {
        for c in IsoClass::ALL {
            if gd0_m3 < c.bounds_m3().1 {
                return c;
            }
        }
        IsoClass::H
    }

    /// The class letter.
    pub fn letter(self) -> char {
        (b'A' + self as u8) as char
    }

    /// Parse `A`..`H` (either case).
    pub fn from_letter(s: &str) -> Option<IsoClass> {
        let mut ch = s.trim().chars();
        let c = ch.next()?.to_ascii_uppercase();
        if ch.next().is_some() || !('A'..='H').contains(&c) {
            return None;
        }
        Some(IsoClass::ALL[(c as u8 - b'A') as usize])
    }
}

/// One-sided displacement PSD `G_d(n) = G_d(n0)·(n/n0)^(−w)`, m³.
pub fn psd_m3(gd0_m3: f64, waviness: f64, n_cycles_per_m: f64) -> f64 {
    gd0_m3 * (n_cycles_per_m / N0_CYCLES_PER_M).powf(-waviness)
}

/// How rough a generated road is asked to be.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Roughness {
    /// Scaled so the left track's IRI over the evaluated section is this, m/km (MODEL.md 2.2).
    Iri(f64),
    /// The class's geometric-mean `G_d(n0)`.
    Class(IsoClass),
    /// This `G_d(n0)`, m³.
    Gd0(f64),
}

/// Everything that defines a synthetic dual-track road.
#[derive(Debug, Clone, PartialEq)]
pub struct RoadSpec {
    /// Target roughness.
    pub roughness: Roughness,
    /// ISO 8608 waviness `w` (2 by default).
    pub waviness: f64,
    /// Evaluated length after the lead-in, m (1000).
    pub length_m: f64,
    /// Lead-in before the evaluated section, m (100).
    pub lead_in_m: f64,
    /// Extra road after the evaluated section so the front axle has road under it, m (10).
    pub tail_m: f64,
    /// Sample spacing, m (0.05).
    pub dx_m: f64,
    /// Distance between the two tracks, m (2).
    pub track_width_m: f64,
    /// Synthesis band, cycles/m (ISO band by default).
    pub band_cycles_per_m: (f64, f64),
    /// Coherence model between the tracks.
    pub coherence: Coherence,
    /// Random seed: the same seed gives the same road on every machine.
    pub seed: u64,
}

impl Default for RoadSpec {
    fn default() -> Self {
        RoadSpec {
            roughness: Roughness::Iri(2.0),
            waviness: 2.0,
            length_m: 1000.0,
            lead_in_m: 100.0,
            tail_m: 10.0,
            dx_m: 0.05,
            track_width_m: 2.0,
            band_cycles_per_m: ISO_BAND_CYCLES_PER_M,
            coherence: Coherence::Isotropic,
            seed: 1,
        }
    }
}

/// Synthesize a dual-track profile (tracks `left`, `right`) from `spec`,
/// starting at 0 m, with `section_m = [lead_in, lead_in + length]`.
pub fn generate(spec: &RoadSpec) -> Result<Profile> {
    let _ = spec;
    todo!("road helper")
}
