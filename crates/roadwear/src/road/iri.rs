//! International Roughness Index, ASTM E1926 (MODEL.md 2.4).

use crate::Result;

/// IRI of a whole profile (all samples), m/km.
pub fn iri_m_per_km(elevation_m: &[f64], dx_m: f64) -> Result<f64> {
    let _ = (elevation_m, dx_m);
    todo!("road helper")
}

/// IRI of a profile overall and over consecutive segments of `segment_m`
/// (the last one may be shorter), from one continuous run of the golden car.
#[derive(Debug, Clone, PartialEq)]
pub struct IriReport {
    /// Whole-profile IRI, m/km.
    pub overall_m_per_km: f64,
    /// `(from_m, to_m, iri_m_per_km)` per segment, distances from the first sample.
    pub segments: Vec<(f64, f64, f64)>,
}

/// Whole and per-segment IRI.
pub fn iri_report(elevation_m: &[f64], dx_m: f64, segment_m: f64) -> Result<IriReport> {
    let _ = (elevation_m, dx_m, segment_m);
    todo!("road helper")
}
