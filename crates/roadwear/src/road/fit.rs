//! The statistics of a measured pair of tracks that `road generate --like`
//! synthesizes again (MODEL.md 2.1, 2.3): `G_d(n0)` and `w` of ISO 8608, and the
//! coherence `γ²(n)` of the two tracks, binned in `ln n`.
//!
//! Each track is detrended (a least-squares line over the section removed: a
//! grade is not roughness, and a 2 % grade's leakage through the Hann window
//! would dominate the lowest octave), then Welch-analysed with the segment
//! length and band `road analyze` uses ([`welch_segment_len`]).
//!
//! - `G_d(n0)`, `w`: one least-squares line through `ln G(n)` against
//!   `ln(n/n0)` of both tracks' Welch points in the band (each point equal
//!   weight), as `road analyze`'s free-`w` fit does for one track, with two
//!   corrections `road analyze` does not make: the Hann window's leakage at
//!   the lowest bins of a steep spectrum (it raises bin `k` by about
//!   `w(w+1)/(6k²)`, divided out, iterating on `w`), and the mean log of a
//!   Welch value `G·χ²_ν/ν` (`ν` equivalent degrees of freedom), low by about
//!   `1/ν + 1/(3ν²)`, added to `ln G_d(n0)`.
//! - Coherence: the Welch magnitude-squared coherence `|G_LR|²/(G_LL·G_RR)`
//!   averaged over bins ten to a decade (bins holding fewer than two Welch
//!   frequencies merged upward), each bin's mean corrected for the estimator's
//!   bias `E[γ̂²] ≈ γ² + (1 − γ²)²/K` (Carter, Knapp & Nuttall 1973, `K = ν/2`
//!   effective segments) and clamped to `[0, 1]`.

use super::analysis::welch_segment_len;
use super::coherence::CoherenceTable;
use super::iso8608::{ISO_BAND_CYCLES_PER_M, N0_CYCLES_PER_M};
use super::spectrum::{coherence, welch_psd};
use super::{IsoClass, Profile};
use crate::{Error, Result};

/// Coherence bins per decade of spatial frequency.
pub const COHERENCE_BINS_PER_DECADE: f64 = 10.0;
/// Passes of the fit with the leakage correction of the previous pass's `w`
/// (the first pass has none).
pub const LEAKAGE_PASSES: usize = 4;
/// Fewest Welch frequencies in a coherence bin (sparser bins merge upward).
pub const MIN_BIN_POINTS: usize = 2;

/// One bin of the fitted coherence.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoherenceBin {
    /// Lowest and highest Welch frequency in the bin, cycles/m.
    pub n_range_cycles_per_m: (f64, f64),
    /// The bin's frequency, cycles/m: the geometric mean of its Welch frequencies.
    pub n_cycles_per_m: f64,
    /// Number of Welch frequencies averaged.
    pub points: usize,
    /// Mean estimated `γ̂²` over them (biased high by about `(1 − γ²)²/K`).
    pub gamma2_raw: f64,
    /// Bias-corrected `γ²`, in `[0, 1]`.
    pub gamma2: f64,
}

/// What [`fit_like`] measures of a profile's section.
#[derive(Debug, Clone, PartialEq)]
pub struct LikeFit {
    /// Samples in the section.
    pub samples: usize,
    /// Sample spacing, m.
    pub dx_m: f64,
    /// Section length, m (`(samples − 1)·dx`).
    pub length_m: f64,
    /// Welch segment length, samples.
    pub welch_segment: usize,
    /// Number of (50 % overlapping) Welch segments.
    pub welch_segments: usize,
    /// Equivalent degrees of freedom `ν` of one Welch PSD value.
    pub dof: f64,
    /// Band of the fit, cycles/m: ISO 8608's band cut to what the segments resolve.
    pub band_cycles_per_m: (f64, f64),
    /// Tracks fitted (1 or 2).
    pub tracks: usize,
    /// Fitted `G_d(n0)`, m³.
    pub gd0_m3: f64,
    /// Fitted waviness `w`.
    pub waviness: f64,
    /// The ISO 8608 class of `gd0_m3`.
    pub class: IsoClass,
    /// The coherence bins (empty for a single track).
    pub coherence_bins: Vec<CoherenceBin>,
}

impl LikeFit {
    /// The fitted coherence as a table (`None` for a single track).
    pub fn coherence_table(&self) -> Option<CoherenceTable> {
        if self.coherence_bins.is_empty() {
            return None;
        }
        CoherenceTable::new(
            self.coherence_bins
                .iter()
                .map(|b| b.n_cycles_per_m)
                .collect(),
            self.coherence_bins.iter().map(|b| b.gamma2).collect(),
        )
        .ok()
    }
}

/// `x` minus its least-squares line against the sample index.
pub fn detrend(x: &[f64]) -> Vec<f64> {
    let n = x.len() as f64;
    let mi = (n - 1.0) / 2.0;
    let mx = x.iter().sum::<f64>() / n;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (i, v) in x.iter().enumerate() {
        let d = i as f64 - mi;
        sxy += d * (v - mx);
        sxx += d * d;
    }
    let slope = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    x.iter()
        .enumerate()
        .map(|(i, v)| v - mx - slope * (i as f64 - mi))
        .collect()
}

/// Welch segments of `n` samples in segments of `m` (hop `⌊m/2⌋`), and the
/// equivalent degrees of freedom `ν = 2K/(1 + 2Σ_j (1 − j/K)·c_j²)` of the
/// periodic Hann window's overlap correlations `c_j` (Welch 1967).
pub fn welch_dof(n: usize, m: usize) -> (usize, f64) {
    let hop = (m / 2).max(1);
    let k = if n >= m { (n - m) / hop + 1 } else { 0 };
    let w: Vec<f64> = (0..m)
        .map(|j| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * j as f64 / m as f64).cos())
        .collect();
    let w2: f64 = w.iter().map(|v| v * v).sum();
    let mut sum = 0.0;
    for j in 1..k {
        let shift = j * hop;
        if shift >= m {
            break;
        }
        let c: f64 = (0..m - shift).map(|i| w[i] * w[i + shift]).sum::<f64>() / w2;
        sum += (1.0 - j as f64 / k as f64) * c * c;
    }
    (k, 2.0 * k as f64 / (1.0 + 2.0 * sum))
}

/// The γ² whose expected Welch estimate with `k` effective segments is
/// `raw`: the root in `[0, 1]` of `g + (1 − g)²/k = raw`.
pub fn debias_gamma2(raw: f64, k: f64) -> f64 {
    if k.is_nan() || k <= 1.0 {
        return raw.clamp(0.0, 1.0);
    }
    // g²/k + g(1 − 2/k) + (1/k − raw) = 0
    let b = 1.0 - 2.0 / k;
    let disc = (b * b - 4.0 / k * (1.0 / k - raw)).max(0.0);
    (0.5 * k * (disc.sqrt() - b)).clamp(0.0, 1.0)
}

/// Fit `profile`'s samples `i0..=i1` (the first two tracks; one track gives no
/// coherence). Errors when the section is too short for a spectrum reaching
/// `n0` or its PSD has fewer than 2 positive points in the band.
pub fn fit_like(profile: &Profile, (i0, i1): (usize, usize)) -> Result<LikeFit> {
    let dx = profile.dx_m;
    if i1 <= i0 || i1 >= profile.len() {
        return Err(Error::param(
            "section",
            format!("{i0}..={i1}"),
            "a range of at least two samples inside the profile",
        ));
    }
    let n = i1 - i0 + 1;
    let length_m = (n - 1) as f64 * dx;
    let seg = welch_segment_len(n, dx, ISO_BAND_CYCLES_PER_M.0).ok_or_else(|| {
        Error::profile(format!(
            "the {length_m} m section has {n} samples: too few for a Welch spectrum to fit"
        ))
    })?;
    let band = (
        ISO_BAND_CYCLES_PER_M.0.max(1.0 / (seg as f64 * dx)),
        ISO_BAND_CYCLES_PER_M.1.min(0.5 / dx),
    );
    if band.0 >= band.1 || band.0 > N0_CYCLES_PER_M {
        return Err(Error::profile(format!(
            "the {length_m} m section's {seg}-sample Welch segments start at {} cycles/m, above n0 = {N0_CYCLES_PER_M} cycles/m: G_d(n0) would be an extrapolation",
            band.0
        )));
    }
    let ntracks = profile.tracks.len().min(2);
    let z: Vec<Vec<f64>> = profile.tracks[..ntracks]
        .iter()
        .map(|t| detrend(&t.elevation_m[i0..=i1]))
        .collect();
    let (segments, dof) = welch_dof(n, seg);
    let in_band = |f: f64| f >= band.0 && f <= band.1 && f > 0.0;

    // Pooled log-log least squares over both tracks, on (bin k, u = ln(n/n0), ln G).
    let mut pts = Vec::new();
    for zt in &z {
        let psd = welch_psd(zt, dx, seg)?;
        for (k, (&f, &g)) in psd.n_cycles_per_m.iter().zip(&psd.value).enumerate() {
            if in_band(f) && g > 0.0 && g.is_finite() {
                pts.push((k as f64, (f / N0_CYCLES_PER_M).ln(), g.ln()));
            }
        }
    }
    let np = pts.len() as f64;
    let mu = pts.iter().map(|p| p.1).sum::<f64>() / np;
    let suu: f64 = pts.iter().map(|p| (p.1 - mu) * (p.1 - mu)).sum();
    if pts.len() < 2 || suu <= 0.0 {
        return Err(Error::profile(format!(
            "the PSD has fewer than 2 positive values at distinct frequencies inside {}–{} cycles/m (a flat or constant-grade profile)",
            band.0, band.1
        )));
    }
    // The Hann window averages G over ±1 bin (its spectral window's variance is
    // 1/3 bin²), raising a steep spectrum at bin k by ≈ w(w+1)/(6k²); that is
    // divided out, with w from the previous pass.
    let (mut slope, mut intercept) = (0.0, 0.0);
    for _ in 0..LEAKAGE_PASSES {
        let w = -slope;
        let v = |p: &(f64, f64, f64)| p.2 - (1.0 + w * (w + 1.0) / (6.0 * p.0 * p.0)).ln();
        let mv = pts.iter().map(v).sum::<f64>() / np;
        let suv: f64 = pts.iter().map(|p| (p.1 - mu) * (v(p) - mv)).sum();
        slope = suv / suu;
        intercept = mv - slope * mu;
    }
    // A Welch value is G·χ²_ν/ν; its logarithm is low by ψ(ν/2) − ln(ν/2) ≈ −1/ν − 1/(3ν²).
    let gd0 = (intercept + 1.0 / dof + 1.0 / (3.0 * dof * dof)).exp();

    let mut bins = Vec::new();
    if ntracks == 2 {
        let coh = coherence(&z[0], &z[1], dx, seg)?;
        let k_eff = 0.5 * dof;
        let bin_of = |f: f64| (f.log10() * COHERENCE_BINS_PER_DECADE).floor() as i64;
        let pts: Vec<(f64, f64)> = coh
            .n_cycles_per_m
            .iter()
            .zip(&coh.value)
            .filter(|&(&f, _)| in_band(f))
            .map(|(&f, &g)| (f, g))
            .collect();
        // Group by bin; a group with too few points joins the next one (the last, the one before).
        let mut groups: Vec<Vec<(f64, f64)>> = Vec::new();
        let mut open: Vec<(f64, f64)> = Vec::new();
        for (j, &p) in pts.iter().enumerate() {
            open.push(p);
            let bin_ends = pts.get(j + 1).is_none_or(|q| bin_of(q.0) != bin_of(p.0));
            if bin_ends && open.len() >= MIN_BIN_POINTS {
                groups.push(std::mem::take(&mut open));
            }
        }
        if !open.is_empty() {
            match groups.last_mut() {
                Some(g) => g.append(&mut open),
                None => groups.push(open),
            }
        }
        for group in &groups {
            let m = group.len() as f64;
            let raw = group.iter().map(|p| p.1).sum::<f64>() / m;
            let centre = (group.iter().map(|p| p.0.ln()).sum::<f64>() / m).exp();
            bins.push(CoherenceBin {
                n_range_cycles_per_m: (group[0].0, group[group.len() - 1].0),
                n_cycles_per_m: centre,
                points: group.len(),
                gamma2_raw: raw,
                gamma2: debias_gamma2(raw, k_eff),
            });
        }
    }
    Ok(LikeFit {
        samples: n,
        dx_m: dx,
        length_m,
        welch_segment: seg,
        welch_segments: segments,
        dof,
        band_cycles_per_m: band,
        tracks: ntracks,
        gd0_m3: gd0,
        waviness: -slope,
        class: IsoClass::classify(gd0),
        coherence_bins: bins,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dof_of_half_overlapping_hann() {
        // c₁ = 1/6 for the periodic Hann window at 50 % overlap, c₂ = 0.
        let (k, nu) = welch_dof(1024 * 19, 2048);
        assert_eq!(k, 18);
        let expect = 36.0 / (1.0 + 2.0 * (17.0 / 18.0) / 36.0);
        assert!((nu - expect).abs() < 1e-9, "{nu} vs {expect}");
    }

    #[test]
    fn debias_inverts_the_bias() {
        for k in [3.0, 10.0, 40.0] {
            for g in [0.0, 0.2, 0.5, 0.9, 1.0] {
                let raw = g + (1.0f64 - g).powi(2) / k;
                assert!((debias_gamma2(raw, k) - g).abs() < 1e-12);
            }
            assert_eq!(debias_gamma2(0.0, k), 0.0);
        }
    }

    #[test]
    fn detrend_removes_a_line() {
        let x: Vec<f64> = (0..101).map(|i| 500.0 + 0.02 * 0.25 * i as f64).collect();
        assert!(detrend(&x).iter().all(|v| v.abs() < 1e-9));
    }
}
