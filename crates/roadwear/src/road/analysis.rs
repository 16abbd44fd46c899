//! What `road analyze` reports of a profile (MODEL.md 2): IRI overall and per
//! segment, Welch PSD, ISO 8608 fits (w = 2 and w fitted) and the coherence of the
//! first two tracks, leaving out — with a note saying why — what a short section
//! cannot give.

use super::Profile;
use super::iri::iri_report;
use super::iso8608::{ISO_BAND_CYCLES_PER_M, N0_CYCLES_PER_M};
use super::spectrum::{IsoFit, Spectrum, coherence, fit_iso, welch_psd};
use crate::Result;
use crate::fmt::{human_m, human_sig};

/// Waviness of the fixed-w fit and of the coherence model.
pub const FIT_WAVINESS: f64 = 2.0;
/// Shortest Welch segment worth a spectrum, samples.
pub const MIN_WELCH_SEGMENT: usize = 16;

/// Analysis of one track over the evaluated section.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackAnalysis {
    /// Track name.
    pub name: String,
    /// IRI over the section, m/km.
    pub iri_m_per_km: f64,
    /// `(from_m, to_m, iri_m_per_km)` per segment, distances in the profile's frame.
    pub segments: Vec<(f64, f64, f64)>,
    /// Welch PSD, m³ (`None`: the section is too short for one; see the notes).
    pub psd: Option<Spectrum>,
    /// ISO fit with w = 2 (`None`: no spectrum, or it does not reach n0; see the notes).
    pub fit_w2: Option<IsoFit>,
    /// ISO fit with w fitted (`None` as `fit_w2`).
    pub fit_free: Option<IsoFit>,
}

/// What `road analyze` computes.
#[derive(Debug, Clone, PartialEq)]
pub struct Analysis {
    /// Evaluated section, m (the distances of its first and last samples).
    pub section_m: (f64, f64),
    /// Sample spacing, m.
    pub dx_m: f64,
    /// Samples in the section.
    pub samples: usize,
    /// Welch segment length, samples (`None`: no spectrum).
    pub welch_segment: Option<usize>,
    /// Band of the ISO fits, cycles/m (`None`: no fit).
    pub fit_band: Option<(f64, f64)>,
    /// Per track.
    pub tracks: Vec<TrackAnalysis>,
    /// Estimated coherence γ² of the first two tracks.
    pub coherence: Option<Spectrum>,
    /// Track width of the coherence model, m.
    pub track_width_m: f64,
    /// What was left out and why (and, from the reader, which channels were used).
    pub notes: Vec<String>,
}

fn largest_pow2_at_most(n: usize) -> usize {
    if n == 0 {
        0
    } else {
        1 << (usize::BITS - 1 - n.leading_zeros())
    }
}

/// Welch segment length for `n` samples at `dx_m`: the largest power of two
/// ≤ n/8; if that is shorter than `1/n_min` (so the lowest band frequency
/// would be missed), the smallest power of two covering it, up to n/2.
/// `None` if even n/2 gives fewer than 16 samples.
pub fn welch_segment_len(n: usize, dx_m: f64, n_min_cycles_per_m: f64) -> Option<usize> {
    let mut seg = largest_pow2_at_most(n / 8);
    let need = (1.0 / (n_min_cycles_per_m * dx_m)).ceil();
    if (seg as f64) < need {
        let cap = largest_pow2_at_most(n / 2);
        let want = if need < (usize::MAX / 2) as f64 {
            (need as usize).next_power_of_two()
        } else {
            cap
        };
        seg = want.min(cap).max(seg);
    }
    (seg >= MIN_WELCH_SEGMENT).then_some(seg)
}

/// Analyze `profile` over its samples `i0..=i1`, the section `section` (the
/// requested one, else the file's recorded one; its ends are reported as given
/// when they are the samples' distances up to round-off).
///
/// The IRI is computed for any section long enough for the IRI filter (the
/// 250 mm average and two steps; one shorter than 11 m starts from its
/// end-to-end slope, see `roadwear::road::iri`). The Welch PSD, the ISO
/// 8608 fits and the coherence are left out — `None`, with a note saying
/// why — when the section is too short for a spectrum (fewer than 32
/// samples), or, for the fits only, when the spectrum does not reach the
/// ISO reference frequency n0 = 0.1 cycles/m (a section's Welch segments
/// shorter than 10 m): G_d(n0) would be an extrapolation, not a measurement.
pub fn analyze(
    profile: &Profile,
    (i0, i1): (usize, usize),
    section: Option<(f64, f64)>,
    segment_m: f64,
    track_width_m: f64,
) -> Result<Analysis> {
    let n = i1 - i0 + 1;
    let dx = profile.dx_m;
    let mut notes = Vec::new();
    let length = human_m((n - 1) as f64 * dx, dx);
    let seg = welch_segment_len(n, dx, ISO_BAND_CYCLES_PER_M.0);
    if seg.is_none() {
        notes.push(format!(
            "no spectrum: the {length} m section has {n} samples, a Welch PSD needs at least {}; PSD, ISO 8608 class and coherence are left out (null in --json)",
            2 * MIN_WELCH_SEGMENT
        ));
    }
    let mut band = seg.map(|seg| {
        (
            ISO_BAND_CYCLES_PER_M.0.max(1.0 / (seg as f64 * dx)),
            ISO_BAND_CYCLES_PER_M.1.min(0.5 / dx),
        )
    });
    if let (Some(seg), Some(b)) = (seg, band)
        && (b.0 >= b.1 || b.0 > N0_CYCLES_PER_M)
    {
        notes.push(format!(
            "no ISO 8608 fit: the spectrum of the {length} m section ({}-sample Welch segments, {} m) starts at {} cycles/m, above the reference frequency n0 = {N0_CYCLES_PER_M} cycles/m; G_d(n0) and the class are left out (null in --json)",
            seg,
            human_m(seg as f64 * dx, dx),
            human_sig(b.0, 3)
        ));
        band = None;
    }
    let from = profile.distance_m(i0);
    let mut tracks = Vec::new();
    for t in &profile.tracks {
        let z = &t.elevation_m[i0..=i1];
        let report = iri_report(z, dx, segment_m)?;
        let psd = match seg {
            Some(seg) => Some(welch_psd(z, dx, seg)?),
            None => None,
        };
        let (mut fit_w2, mut fit_free) = (None, None);
        if let (Some(psd), Some(band)) = (&psd, band) {
            match (
                fit_iso(psd, band, Some(FIT_WAVINESS)),
                fit_iso(psd, band, None),
            ) {
                (Ok(a), Ok(b)) => (fit_w2, fit_free) = (Some(a), Some(b)),
                _ => notes.push(format!(
                    "no ISO 8608 fit for track {}: its PSD has fewer than 2 positive values inside {}–{} cycles/m (a flat or constant-grade profile)",
                    t.name,
                    human_sig(band.0, 3),
                    human_sig(band.1, 3)
                )),
            }
        }
        tracks.push(TrackAnalysis {
            name: t.name.clone(),
            iri_m_per_km: report.overall_m_per_km,
            segments: report
                .segments
                .iter()
                .map(|&(a, b, iri)| (from + a, from + b, iri))
                .collect(),
            psd,
            fit_w2,
            fit_free,
        });
    }
    // Doubtful data (the run's warnings of the same name).
    let iris: Vec<f64> = tracks.iter().map(|t| t.iri_m_per_km).collect();
    let mut scan = crate::warnings::SpikeScan::default();
    let right: &[f64] = profile
        .tracks
        .get(1)
        .map_or(&[], |t| &t.elevation_m[i0..=i1]);
    scan.extend(&profile.tracks[0].elevation_m[i0..=i1], right);
    let name = |i: usize| profile.tracks.get(i).map_or("", |t| t.name.as_str());
    notes.extend(
        [
            crate::warnings::smooth_road(&iris),
            scan.finish(from, dx, [name(0), name(1)]),
        ]
        .into_iter()
        .flatten()
        .map(|w| w.to_string()),
    );
    let coherence = match seg {
        Some(seg) if profile.tracks.len() >= 2 => Some(coherence(
            &profile.tracks[0].elevation_m[i0..=i1],
            &profile.tracks[1].elevation_m[i0..=i1],
            dx,
            seg,
        )?),
        _ => None,
    };
    // Report the requested ends when they are the sample distances up to round-off.
    let snap = |want: Option<f64>, got: f64| match want {
        Some(w) if (w - got).abs() <= 1e-6 * dx => w,
        _ => got,
    };
    let req = section.or(profile.section_m);
    let section_m = (
        snap(req.map(|s| s.0), from),
        snap(req.map(|s| s.1), profile.distance_m(i1)),
    );
    Ok(Analysis {
        section_m,
        dx_m: dx,
        samples: n,
        welch_segment: seg,
        fit_band: band,
        tracks,
        coherence,
        track_width_m,
        notes,
    })
}

/// The isotropic coherence model's ρ² at `n` cycles/m for tracks
/// `track_width_m` apart, with the fit's waviness (w = 2): what an estimated
/// coherence is compared with.
pub fn model_rho2(n: f64, track_width_m: f64) -> f64 {
    let r = super::coherence::rho(super::Coherence::Isotropic, n, track_width_m, FIT_WAVINESS);
    r * r
}

#[cfg(test)]
mod unit_tests {
    use super::*;

    #[test]
    fn welch_segments() {
        // 1000 m at 0.05 m: n/8 = 2500 → 2048 samples = 102.4 m ≥ 1/0.011 m
        assert_eq!(welch_segment_len(20001, 0.05, 0.011), Some(2048));
        // 500 m: n/8 gives 1024 (51.2 m) < 90.9 m → 2048 (≤ n/2)
        assert_eq!(welch_segment_len(10001, 0.05, 0.011), Some(2048));
        // 100 m: capped at the largest power of two ≤ n/2
        assert_eq!(welch_segment_len(2001, 0.05, 0.011), Some(512));
        assert_eq!(welch_segment_len(20, 0.05, 0.011), None);
        assert_eq!(largest_pow2_at_most(1), 1);
        assert_eq!(largest_pow2_at_most(1023), 512);
        assert_eq!(largest_pow2_at_most(1024), 1024);
    }
}
