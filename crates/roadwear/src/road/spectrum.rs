//! Welch spectra of profiles and ISO 8608 classification by fitting `G_d(n0)`.

use super::iso8608::IsoClass;
use crate::Result;

/// A one-sided spectrum on spatial frequencies.
#[derive(Debug, Clone, PartialEq)]
pub struct Spectrum {
    /// Spatial frequencies, cycles/m.
    pub n_cycles_per_m: Vec<f64>,
    /// Values at those frequencies (PSD in m³, or a dimensionless coherence).
    pub value: Vec<f64>,
}

/// Welch estimate of the one-sided PSD (m³) of `x` sampled every `dx_m`,
/// Hann-windowed segments of `segment_len` samples with 50 % overlap.
pub fn welch_psd(x: &[f64], dx_m: f64, segment_len: usize) -> Result<Spectrum> {
    let _ = (x, dx_m, segment_len);
    todo!("road helper")
}

/// Welch cross-PSD of `x` and `y`: frequencies and complex values `(re, im)`, m³.
pub fn welch_cross_psd(
    x: &[f64],
    y: &[f64],
    dx_m: f64,
    segment_len: usize,
) -> Result<(Vec<f64>, Vec<(f64, f64)>)> {
    let _ = (x, y, dx_m, segment_len);
    todo!("road helper")
}

/// Magnitude-squared coherence `|G_xy|²/(G_xx·G_yy)` of `x` and `y`.
pub fn coherence(x: &[f64], y: &[f64], dx_m: f64, segment_len: usize) -> Result<Spectrum> {
    let _ = (x, y, dx_m, segment_len);
    todo!("road helper")
}

/// An ISO 8608 fit of a measured PSD.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IsoFit {
    /// Fitted `G_d(n0)`, m³.
    pub gd0_m3: f64,
    /// Waviness used (fixed or fitted).
    pub waviness: f64,
    /// The class of `gd0_m3`.
    pub class: IsoClass,
}

/// Least-squares fit of `log G_d(n) = log G_d(n0) − w·log(n/n0)` over `band`;
/// `waviness = Some(w)` fixes `w`, `None` fits it.
pub fn fit_iso(psd: &Spectrum, band_cycles_per_m: (f64, f64), waviness: Option<f64>) -> Result<IsoFit> {
    let _ = (psd, band_cycles_per_m, waviness);
    todo!("road helper")
}
