//! ISO 8608 road roughness: PSD, classes, seeded dual-track synthesis (MODEL.md 2.1–2.3).
//!
//! The synthesis is a sum of harmonics `n_i = i/L` (`L = N·dx`, the grid's
//! period) with amplitudes `sqrt(2·G_d(n_i)/L)`, evaluated by one inverse
//! real FFT, so the profile is periodic with period `L`.
//!
//! Random stream (fixes the bytes): `ChaCha8Rng::seed_from_u64(seed)`; for
//! each harmonic in increasing `i` one left phase, then for each harmonic in
//! increasing `i` one independent phase (always drawn, whatever the coherence
//! model, so the left track never depends on it); each phase is
//! `2π·(next_u64() >> 11)·2⁻⁵³`, uniform in `[0, 2π)`.

use std::f64::consts::PI;

use rand::rngs::ChaCha8Rng;
use rand::{Rng, SeedableRng};
use realfft::RealFftPlanner;
use realfft::num_complex::Complex;

use super::{Coherence, Profile, coherence, iri};
use crate::{Error, Result};

/// Reference spatial frequency `n0`, cycles/m.
pub const N0_CYCLES_PER_M: f64 = 0.1;
/// ISO 8608's spatial-frequency band, cycles/m (synthesis default and fitting band).
pub const ISO_BAND_CYCLES_PER_M: (f64, f64) = (0.011, 2.83);

/// ISO 8608 road classes A (best) to H.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum IsoClass {
    /// Class A: `G_d(n0)` = 16·10⁻⁶ m³ (geometric mean).
    A,
    /// Class B: `G_d(n0)` = 64·10⁻⁶ m³ (geometric mean).
    B,
    /// Class C: `G_d(n0)` = 256·10⁻⁶ m³ (geometric mean).
    C,
    /// Class D: `G_d(n0)` = 1 024·10⁻⁶ m³ (geometric mean).
    D,
    /// Class E: `G_d(n0)` = 4 096·10⁻⁶ m³ (geometric mean).
    E,
    /// Class F: `G_d(n0)` = 16 384·10⁻⁶ m³ (geometric mean).
    F,
    /// Class G: `G_d(n0)` = 65 536·10⁻⁶ m³ (geometric mean).
    G,
    /// Class H: `G_d(n0)` = 262 144·10⁻⁶ m³ (geometric mean).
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
            length_m: crate::limits::LENGTH_M,
            lead_in_m: crate::limits::LEAD_IN_M,
            tail_m: crate::limits::TAIL_M,
            dx_m: 0.05,
            track_width_m: 2.0,
            band_cycles_per_m: ISO_BAND_CYCLES_PER_M,
            coherence: Coherence::Isotropic,
            seed: 1,
        }
    }
}

/// Generation limits, under their old names here ([`crate::limits`] says why).
pub use crate::limits::{MAX_GENERATE_DX_M, MAX_SAMPLES};

impl RoadSpec {
    /// Check every field; errors name the field.
    pub fn validate(&self) -> Result<()> {
        let s = self;
        if !(s.dx_m.is_finite() && s.dx_m > 0.0 && s.dx_m <= MAX_GENERATE_DX_M) {
            return Err(Error::param("dx_m", s.dx_m, "a spacing in (0, 0.25] m"));
        }
        if !(s.length_m.is_finite() && s.length_m > 0.0) {
            return Err(Error::param(
                "length_m",
                s.length_m,
                "a finite length > 0 m",
            ));
        }
        if !(s.lead_in_m.is_finite() && s.lead_in_m >= 0.0) {
            return Err(Error::param(
                "lead_in_m",
                s.lead_in_m,
                "a finite length ≥ 0 m",
            ));
        }
        if !(s.tail_m.is_finite() && s.tail_m >= 0.0) {
            return Err(Error::param("tail_m", s.tail_m, "a finite length ≥ 0 m"));
        }
        if !(s.waviness > 0.0 && s.waviness <= 5.0) {
            return Err(Error::param(
                "waviness",
                s.waviness,
                "a waviness w in (0, 5]",
            ));
        }
        if !(s.track_width_m.is_finite() && s.track_width_m >= 0.0) {
            return Err(Error::param(
                "track_width_m",
                s.track_width_m,
                "a finite distance ≥ 0 m",
            ));
        }
        let (lo, hi) = s.band_cycles_per_m;
        let band = format!("{lo}:{hi}");
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo) {
            return Err(Error::param(
                "band_cycles_per_m",
                band,
                "N_MIN:N_MAX cycles/m with 0 < N_MIN < N_MAX",
            ));
        }
        let nyquist = 0.5 / s.dx_m;
        if hi > nyquist * (1.0 + 1e-12) {
            return Err(Error::param(
                "band_cycles_per_m",
                band,
                &format!(
                    "N_MAX ≤ the grid's Nyquist 1/(2·dx) = {nyquist} cycles/m (or a smaller dx_m)"
                ),
            ));
        }
        match s.roughness {
            Roughness::Iri(v) if !(v.is_finite() && v > 0.0) => {
                return Err(Error::param("iri_m_per_km", v, "a finite IRI > 0 m/km"));
            }
            Roughness::Gd0(g) if !(g.is_finite() && g > 0.0) => {
                return Err(Error::param("gd0_m3", g, "a finite G_d(n0) > 0 m³"));
            }
            _ => {}
        }
        let total = s.lead_in_m + s.length_m + s.tail_m;
        let n = (total / s.dx_m).round();
        if n.is_nan() || n > MAX_SAMPLES as f64 {
            return Err(Error::param(
                "length_m",
                s.length_m,
                &format!(
                    "a road of at most {MAX_SAMPLES} samples in all (lead-in + length + tail)"
                ),
            ));
        }
        if n < 2.0 {
            return Err(Error::param(
                "length_m",
                s.length_m,
                "a road of at least 2 sample intervals",
            ));
        }
        if (lo * n * s.dx_m).ceil() > hi * n * s.dx_m {
            return Err(Error::param(
                "band_cycles_per_m",
                band,
                &format!(
                    "a band holding at least one harmonic i/L, L = {} m",
                    n * s.dx_m
                ),
            ));
        }
        Ok(())
    }

    /// Short description of the settings (the generated profile's title).
    pub fn describe(&self) -> String {
        let r = match self.roughness {
            Roughness::Iri(v) => format!("IRI {v} m/km (left track, evaluated section)"),
            Roughness::Class(c) => format!("class {} (G_d(n0) = {:e} m³)", c.letter(), c.gd0_m3()),
            Roughness::Gd0(g) => format!("G_d(n0) = {g:e} m³"),
        };
        format!(
            "ISO 8608 dual track: {r}, w {}, band {}-{} cycles/m, {} coherence, tracks {} m apart, \
             lead-in {} m, length {} m, tail {} m, dx {} m, seed {}",
            self.waviness,
            self.band_cycles_per_m.0,
            self.band_cycles_per_m.1,
            self.coherence.name(),
            self.track_width_m,
            self.lead_in_m,
            self.length_m,
            self.tail_m,
            self.dx_m,
            self.seed
        )
    }
}

/// One phase uniform in `[0, 2π)` from the top 53 bits of a `u64`.
fn phase(rng: &mut ChaCha8Rng) -> f64 {
    2.0 * PI * ((rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64))
}

/// Samples `0..=N` of `Σ Re(Z_i·e^{2πi·i·m/N})` from the one-sided bins (`X_i = Z_i/2`).
fn synthesize(
    planner: &mut RealFftPlanner<f64>,
    n: usize,
    bins: &mut [Complex<f64>],
) -> Result<Vec<f64>> {
    let c2r = planner.plan_fft_inverse(n);
    bins[0].im = 0.0;
    if n.is_multiple_of(2) {
        bins[n / 2].im = 0.0;
    }
    let mut out = c2r.make_output_vec();
    c2r.process(bins, &mut out).map_err(|e| Error::Numerical {
        reason: format!("inverse FFT: {e}"),
    })?;
    out.push(out[0]); // periodic: sample N is sample 0
    Ok(out)
}

/// Synthesize a dual-track profile (tracks `left`, `right`) from `spec`,
/// starting at 0 m, with `section_m = [lead_in, lead_in + length]`.
///
/// `N = round((lead_in + length + tail)/dx)` intervals, `N + 1` samples; the
/// period `L = N·dx` sets the harmonics. Deterministic for a given spec.
pub fn generate(spec: &RoadSpec) -> Result<Profile> {
    spec.validate()?;
    let dx = spec.dx_m;
    let n = ((spec.lead_in_m + spec.length_m + spec.tail_m) / dx).round() as usize;
    let period_m = n as f64 * dx;
    let dn = 1.0 / period_m;
    let gd0 = match spec.roughness {
        Roughness::Gd0(g) => g,
        Roughness::Class(c) => c.gd0_m3(),
        Roughness::Iri(_) => 1.0,
    };
    let (lo, hi) = spec.band_cycles_per_m;
    let harmonics: Vec<usize> = (1..=n / 2)
        .filter(|&i| {
            let f = i as f64 / period_m;
            f >= lo && f <= hi
        })
        .collect();
    if harmonics.is_empty() {
        return Err(Error::param(
            "band_cycles_per_m",
            format!("{lo}:{hi}"),
            &format!("a band holding at least one harmonic i/L, L = {period_m} m"),
        ));
    }

    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    let left_phase: Vec<f64> = harmonics.iter().map(|_| phase(&mut rng)).collect();
    let indep_phase: Vec<f64> = harmonics.iter().map(|_| phase(&mut rng)).collect();

    let nyquist = n.is_multiple_of(2).then_some(n / 2);
    let mut left_bins = vec![Complex::new(0.0, 0.0); n / 2 + 1];
    let mut right_bins = left_bins.clone();
    for (j, &i) in harmonics.iter().enumerate() {
        let f = i as f64 / period_m;
        let amp = (2.0 * psd_m3(gd0, spec.waviness, f) * dn).sqrt();
        let zl = Complex::from_polar(amp, left_phase[j]);
        let zr = match spec.coherence {
            Coherence::Identical => zl,
            Coherence::Independent => Complex::from_polar(amp, indep_phase[j]),
            Coherence::Isotropic | Coherence::Table(_) => {
                let r = coherence::rho(&spec.coherence, f, spec.track_width_m, spec.waviness);
                zl * r + Complex::from_polar(amp, indep_phase[j]) * (1.0 - r * r).max(0.0).sqrt()
            }
        };
        // c2r adds bin i twice (i and N − i) except the Nyquist bin, added once.
        let half = if Some(i) == nyquist { 1.0 } else { 0.5 };
        left_bins[i] = zl * half;
        right_bins[i] = zr * half;
    }
    let mut planner = RealFftPlanner::<f64>::new();
    let left = synthesize(&mut planner, n, &mut left_bins)?;
    let right = if spec.coherence == Coherence::Identical {
        left.clone()
    } else {
        synthesize(&mut planner, n, &mut right_bins)?
    };

    let section = (spec.lead_in_m, spec.lead_in_m + spec.length_m);
    let mut p = Profile::dual(0.0, dx, left, right)?;
    if let Roughness::Iri(target) = spec.roughness {
        let (i0, i1) = p.index_range(section.0, section.1)?;
        let unit_iri = iri::iri_m_per_km(&p.left()[i0..=i1], dx)?;
        if !(unit_iri.is_finite() && unit_iri > 0.0) {
            return Err(Error::profile(format!(
                "the unit-roughness road has IRI {unit_iri} m/km over the section; cannot scale it"
            )));
        }
        let scale = target / unit_iri;
        for t in &mut p.tracks {
            t.elevation_m.iter_mut().for_each(|v| *v *= scale);
        }
    }
    p.section_m = Some(section);
    p.title = spec.describe();
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The documented sum, term by term, with the documented random stream.
    fn direct_sum(spec: &RoadSpec) -> (Vec<f64>, Vec<f64>) {
        let n = ((spec.lead_in_m + spec.length_m + spec.tail_m) / spec.dx_m).round() as usize;
        let l = n as f64 * spec.dx_m;
        let gd0 = match spec.roughness {
            Roughness::Gd0(g) => g,
            _ => panic!("Gd0 only"),
        };
        let idx: Vec<usize> = (1..=n / 2)
            .filter(|&i| {
                (i as f64 / l) >= spec.band_cycles_per_m.0
                    && (i as f64 / l) <= spec.band_cycles_per_m.1
            })
            .collect();
        let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
        let pl: Vec<f64> = idx.iter().map(|_| phase(&mut rng)).collect();
        let pi: Vec<f64> = idx.iter().map(|_| phase(&mut rng)).collect();
        let (mut zl, mut zr) = (vec![0.0; n + 1], vec![0.0; n + 1]);
        for (j, &i) in idx.iter().enumerate() {
            let f = i as f64 / l;
            let a = (2.0 * psd_m3(gd0, spec.waviness, f) / l).sqrt();
            let r = coherence::rho(&spec.coherence, f, spec.track_width_m, spec.waviness);
            let s = (1.0 - r * r).sqrt();
            for (m, (l, rt)) in zl.iter_mut().zip(zr.iter_mut()).enumerate() {
                let th = 2.0 * PI * f * m as f64 * spec.dx_m;
                *l += a * (th + pl[j]).cos();
                *rt += r * a * (th + pl[j]).cos() + s * a * (th + pi[j]).cos();
            }
        }
        (zl, zr)
    }

    fn check_against_direct_sum(spec: &RoadSpec) {
        let p = generate(spec).unwrap();
        let (zl, zr) = direct_sum(spec);
        assert_eq!(p.len(), zl.len());
        let scale = zl.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        for (m, (l, r)) in zl.iter().zip(&zr).enumerate() {
            assert!((p.left()[m] - l).abs() < 1e-11 * scale, "left {m}");
            assert!((p.right()[m] - r).abs() < 1e-11 * scale, "right {m}");
        }
    }

    fn short(length_m: f64, dx_m: f64, band: (f64, f64)) -> RoadSpec {
        RoadSpec {
            roughness: Roughness::Gd0(256e-6),
            length_m,
            lead_in_m: 0.0,
            tail_m: 0.0,
            dx_m,
            band_cycles_per_m: band,
            seed: 42,
            ..RoadSpec::default()
        }
    }

    #[test]
    fn fft_equals_the_cosine_sum() {
        // Even N = 400.
        check_against_direct_sum(&short(20.0, 0.05, ISO_BAND_CYCLES_PER_M));
        // Odd N = 401 (no Nyquist bin).
        check_against_direct_sum(&short(20.05, 0.05, ISO_BAND_CYCLES_PER_M));
        // Band up to the Nyquist frequency 5 cycles/m: harmonic N/2 = 100 included.
        check_against_direct_sum(&short(20.0, 0.1, (0.011, 5.0)));
        // w = 3, other track width.
        check_against_direct_sum(&RoadSpec {
            waviness: 3.0,
            track_width_m: 1.5,
            ..short(30.0, 0.05, (0.05, 2.0))
        });
    }

    #[test]
    fn variance_is_the_sum_of_harmonic_powers() {
        // Over one full period, mean(z²) = Σ A_i²/2 exactly (orthogonality of the harmonics).
        let spec = short(500.0, 0.05, ISO_BAND_CYCLES_PER_M);
        let p = generate(&spec).unwrap();
        let n = p.len() - 1;
        let l = n as f64 * spec.dx_m;
        let expect: f64 = (1..=n / 2)
            .map(|i| i as f64 / l)
            .filter(|&f| (0.011..=2.83).contains(&f))
            .map(|f| psd_m3(256e-6, 2.0, f) / l)
            .sum();
        let var = p.left()[..n].iter().map(|v| v * v).sum::<f64>() / n as f64;
        assert!((var / expect - 1.0).abs() < 1e-10, "{var} vs {expect}");
        assert_eq!(p.left()[0], p.left()[n]);
    }

    #[test]
    fn defaults_give_22201_samples_and_the_section() {
        let p = generate(&RoadSpec::default()).unwrap();
        assert_eq!(p.len(), 22_201);
        assert_eq!(p.section_m, Some((100.0, 1100.0)));
        assert_eq!(p.start_m, 0.0);
        assert_eq!(p.tracks[0].name, "left");
        assert_eq!(p.tracks[1].name, "right");
        assert!(
            p.title.contains("IRI 2 m/km") && p.title.contains("seed 1"),
            "{}",
            p.title
        );
    }

    #[test]
    fn classes() {
        assert_eq!(IsoClass::C.gd0_m3(), 256e-6);
        assert_eq!(IsoClass::classify(256e-6), IsoClass::C);
        assert_eq!(IsoClass::classify(600e-6), IsoClass::D);
        assert_eq!(IsoClass::from_letter("c"), Some(IsoClass::C));
    }
}
