//! Road physics checks (MODEL.md 2): ISO 8608 synthesis, coherence, IRI, spectra.

use std::f64::consts::PI;
use std::sync::OnceLock;

use roadwear::road::coherence::{self, Coherence};
use roadwear::road::iri::{self, C_PER_S, K1_PER_S2, K2_PER_S2, MU, SPEED_M_S};
use roadwear::road::iso8608::{self, IsoClass, RoadSpec, Roughness, psd_m3};
use roadwear::road::{Profile, spectrum};

/// Welch segment for the 20 km roads: 2^14 samples = 819.2 m, 0.00122 cycles/m
/// resolution, 9 bins in the lowest octave 0.011–0.022 cycles/m, 47 segments.
const SEG: usize = 1 << 14;

fn road_20km(coherence: Coherence) -> Profile {
    iso8608::generate(&RoadSpec {
        roughness: Roughness::Class(IsoClass::C),
        waviness: 2.0,
        length_m: 20_000.0,
        lead_in_m: 0.0,
        tail_m: 0.0,
        dx_m: 0.05,
        coherence,
        seed: 7,
        ..RoadSpec::default()
    })
    .unwrap()
}

fn isotropic_20km() -> &'static Profile {
    static P: OnceLock<Profile> = OnceLock::new();
    P.get_or_init(|| road_20km(Coherence::Isotropic))
}

/// Octave bands `[0.011·2^k, 0.011·2^(k+1))` inside the ISO band (8 of them, to 2.816 cycles/m).
fn octaves() -> Vec<(f64, f64)> {
    (0..8)
        .map(|k| (0.011 * 2f64.powi(k), 0.011 * 2f64.powi(k + 1)))
        .collect()
}

/// Mean of `f(n, value)` over the spectrum's bins with `n` in `[lo, hi)`.
fn band_mean(s: &spectrum::Spectrum, (lo, hi): (f64, f64), f: impl Fn(f64, f64) -> f64) -> f64 {
    let v: Vec<f64> = s
        .n_cycles_per_m
        .iter()
        .zip(&s.value)
        .filter(|&(&n, _)| n >= lo && n < hi)
        .map(|(&n, &g)| f(n, g))
        .collect();
    assert!(!v.is_empty());
    v.iter().sum::<f64>() / v.len() as f64
}

/// The golden car's complex response from road (or road slope) to
/// sprung − unsprung displacement (or slope), written out by hand from
/// `s²zs = −(k2 + cs)(zs − zu)`, `μs²zu = (k2 + cs)(zs − zu) − k1(zu − r)`:
/// `H(s) = −k1·s² / (μs⁴ + (1+μ)(k2+cs)s² + k1·s² + k1(k2+cs))`.
fn golden_h(omega: f64) -> (f64, f64) {
    // Complex arithmetic on (re, im) pairs.
    let mul = |a: (f64, f64), b: (f64, f64)| (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0);
    let s = (0.0, omega);
    let s2 = mul(s, s);
    let s4 = mul(s2, s2);
    let p = (K2_PER_S2, C_PER_S * omega);
    let ps2 = mul(p, s2);
    let den = (
        MU * s4.0 + (1.0 + MU) * ps2.0 + K1_PER_S2 * s2.0 + K1_PER_S2 * p.0,
        MU * s4.1 + (1.0 + MU) * ps2.1 + K1_PER_S2 * s2.1 + K1_PER_S2 * p.1,
    );
    let num = (-K1_PER_S2 * s2.0, -K1_PER_S2 * s2.1);
    let d2 = den.0 * den.0 + den.1 * den.1;
    (
        (num.0 * den.0 + num.1 * den.1) / d2,
        (num.1 * den.0 - num.0 * den.1) / d2,
    )
}

#[test]
fn iri_of_sinusoids_matches_the_golden_car_response() {
    // Analytic steady state (MODEL.md 2.4): IRI = (2/π)·|H(ω)|·A·(2π/λ)·G_ma·1000 m/km,
    // ω = 2πV/λ, G_ma = sin(π·0.25/λ)/(π·0.25/λ); 2/π is the mean of |sin|.
    let amp_m = 5e-3;
    for dx in [0.025, 0.05] {
        let n = (2000.0 / dx) as usize + 1;
        for lambda in [2.0, 5.0, 10.0, 15.0, 20.0] {
            let p: Vec<f64> = (0..n)
                .map(|i| amp_m * (2.0 * PI * i as f64 * dx / lambda).sin())
                .collect();
            let got = iri::iri_m_per_km(&p, dx).unwrap();
            let h = golden_h(2.0 * PI * SPEED_M_S / lambda);
            let u = PI * 0.25 / lambda;
            let expect =
                2.0 / PI * h.0.hypot(h.1) * amp_m * 2.0 * PI / lambda * (u.sin() / u) * 1000.0;
            let err = got / expect - 1.0;
            println!(
                "IRI sinusoid dx {dx} m, λ {lambda:>4} m: {got:.5} vs analytic {expect:.5} m/km, error {:+.4} %",
                100.0 * err
            );
            assert!(err.abs() < 0.005, "dx {dx}, λ {lambda}: {got} vs {expect}");
        }
    }
}

#[test]
fn iri_is_fast() {
    // ~22 000 samples should take well under 1 ms (best of 20 runs).
    let p = iso8608::generate(&RoadSpec::default()).unwrap();
    let mut best = f64::INFINITY;
    for _ in 0..20 {
        let t = std::time::Instant::now();
        std::hint::black_box(iri::iri_report(std::hint::black_box(p.left()), 0.05, 100.0).unwrap());
        best = best.min(t.elapsed().as_secs_f64());
    }
    println!("IRI report of {} samples: {:.3} ms", p.len(), best * 1e3);
    assert!(best < 1e-3, "{best} s");
}

#[test]
fn golden_road_iri_if_present() {
    // /work/shared/golden/road_iri2_seed3.csv: left IRI over [100, 1100] m is 2.000, right 2.033
    // (an independent numpy implementation of MODEL.md 2.4). Skipped outside this workspace.
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/golden/road_iri2_seed3.csv"
    );
    let Ok(text) = std::fs::read_to_string(path) else {
        println!("golden road not found at {path}: skipped");
        return;
    };
    let (mut l, mut r) = (Vec::new(), Vec::new());
    for line in text.lines().skip(1) {
        let v: Vec<f64> = line.split(',').map(|s| s.trim().parse().unwrap()).collect();
        l.push(v[1]);
        r.push(v[2]);
    }
    let (il, ir) = (
        iri::iri_m_per_km(&l[2000..=22000], 0.05).unwrap(),
        iri::iri_m_per_km(&r[2000..=22000], 0.05).unwrap(),
    );
    println!("golden road: left IRI {il:.5}, right {ir:.5} m/km");
    assert!(
        (il - 2.000).abs() < 5e-4 && (ir - 2.033).abs() < 5e-4,
        "{il} {ir}"
    );
}

#[test]
fn psd_matches_iso8608_per_octave() {
    // Welch PSD of a 20 km class-C road (G_d(n0) = 256e-6 m³, w = 2) against G_d(n),
    // both averaged over the same bins of each octave: within ±10 %.
    let p = isotropic_20km();
    for (name, track) in [("left", p.left()), ("right", p.right())] {
        let s = spectrum::welch_psd(track, p.dx_m, SEG).unwrap();
        for band in octaves() {
            let est = band_mean(&s, band, |_, g| g);
            let iso = band_mean(&s, band, |n, _| psd_m3(256e-6, 2.0, n));
            let err = est / iso - 1.0;
            println!(
                "PSD {name} {:.3}-{:.3} cycles/m: error {:+.2} %",
                band.0,
                band.1,
                100.0 * err
            );
            assert!(err.abs() < 0.10, "{name} {band:?}: {err}");
        }
    }
}

#[test]
fn coherence_matches_rho_squared_per_octave() {
    // Estimated coherence of the pair (B = 2 m, w = 2) against ρ² = (κK_1(κ))²,
    // both averaged over the same Welch bins of each octave: within ±0.05.
    let p = isotropic_20km();
    let c = spectrum::coherence(p.left(), p.right(), p.dx_m, SEG).unwrap();
    for band in octaves() {
        let est = band_mean(&c, band, |_, g| g);
        let rho2 = band_mean(&c, band, |n, _| {
            coherence::rho(Coherence::Isotropic, n, 2.0, 2.0).powi(2)
        });
        println!(
            "coherence {:.3}-{:.3} cycles/m: {est:.4} vs ρ² {rho2:.4}, error {:+.4}",
            band.0,
            band.1,
            est - rho2
        );
        assert!((est - rho2).abs() < 0.05, "{band:?}: {est} vs {rho2}");
    }
    // The cross-PSD is real and equal to ρ·G_d on average: check its real part in the octave
    // where ρ is largest, to ±10 %.
    let (n, g) = spectrum::welch_cross_psd(p.left(), p.right(), p.dx_m, SEG).unwrap();
    let band = (0.011, 0.022);
    let (mut est, mut th, mut im) = (0.0, 0.0, 0.0);
    for (k, &f) in n
        .iter()
        .enumerate()
        .filter(|(_, f)| **f >= band.0 && **f < band.1)
    {
        est += g[k].0;
        im += g[k].1;
        th += coherence::rho(Coherence::Isotropic, f, 2.0, 2.0) * psd_m3(256e-6, 2.0, f);
    }
    println!(
        "cross-PSD 0.011-0.022: re/theory {:.4}, im/theory {:+.4}",
        est / th,
        im / th
    );
    assert!((est / th - 1.0).abs() < 0.10 && (im / th).abs() < 0.10);
}

#[test]
fn independent_and_identical_tracks() {
    let p = road_20km(Coherence::Independent);
    let c = spectrum::coherence(p.left(), p.right(), p.dx_m, SEG).unwrap();
    // Independent: the expected estimate is only the Welch bias, ≈ 1/(number of segments).
    for band in octaves() {
        let est = band_mean(&c, band, |_, g| g);
        println!(
            "independent coherence {:.3}-{:.3}: {est:.4}",
            band.0, band.1
        );
        assert!(est < 0.05, "{band:?}: {est}");
    }
    // The left track does not depend on the coherence model (documented random stream).
    assert_eq!(p.left(), isotropic_20km().left());
    let q = iso8608::generate(&RoadSpec {
        coherence: Coherence::Identical,
        ..RoadSpec::default()
    })
    .unwrap();
    assert_eq!(q.left(), q.right());
    // Isotropic with B = 0 is identical too (ρ = 1 exactly).
    let z = iso8608::generate(&RoadSpec {
        track_width_m: 0.0,
        ..RoadSpec::default()
    })
    .unwrap();
    assert_eq!(z.left(), z.right());
}

fn section_iri(p: &Profile, track: &[f64]) -> f64 {
    let (a, b) = p.section_m.unwrap();
    let (i0, i1) = p.index_range(a, b).unwrap();
    iri::iri_m_per_km(&track[i0..=i1], p.dx_m).unwrap()
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

#[test]
fn iri_target_is_met_and_both_tracks_scale_together() {
    for (target, seed) in [(2.0, 1), (0.5, 9), (7.3, 123)] {
        let spec = RoadSpec {
            roughness: Roughness::Iri(target),
            seed,
            ..RoadSpec::default()
        };
        let p = iso8608::generate(&spec).unwrap();
        let got = section_iri(&p, p.left());
        // IRI is linear in amplitude (MODEL.md 2.2): round-off only.
        assert!((got / target - 1.0).abs() < 1e-9, "{got} vs {target}");
        // The unit synthesis G_d(n0) = 1 m³ with the same seed, scaled by one factor.
        let unit = iso8608::generate(&RoadSpec {
            roughness: Roughness::Gd0(1.0),
            ..spec
        })
        .unwrap();
        let ratio = rms(p.right()) / rms(p.left());
        let unit_ratio = rms(unit.right()) / rms(unit.left());
        assert!(
            (ratio / unit_ratio - 1.0).abs() < 1e-12,
            "{ratio} vs {unit_ratio}"
        );
        let k = target / section_iri(&unit, unit.left());
        for (a, b) in p.right().iter().zip(unit.right()) {
            assert!((a - k * b).abs() <= 1e-12 * (k * b).abs().max(1e-300) + 1e-18);
        }
        println!(
            "IRI target {target}: left {got:.12}, right {:.4} m/km",
            section_iri(&p, p.right())
        );
    }
}

#[test]
fn kropac_mucka_iri_per_sqrt_gd0() {
    // Kropáč & Múčka (2009): for w = 2, IRI ≈ 0.54–0.55·sqrt(G_d(n0)/1e-6 m³) m/km.
    // Mean over 10 seeds of 1 km sections; the random spread of one 1 km road is a few %.
    let gd0 = 256e-6;
    let mut ratios = Vec::new();
    for seed in 1..=10 {
        let p = iso8608::generate(&RoadSpec {
            roughness: Roughness::Gd0(gd0),
            seed,
            ..RoadSpec::default()
        })
        .unwrap();
        ratios.push(section_iri(&p, p.left()) / (gd0 * 1e6).sqrt());
    }
    let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
    let sd =
        (ratios.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (ratios.len() - 1) as f64).sqrt();
    println!(
        "Kropáč–Múčka ratio IRI/sqrt(Gd0·1e6): mean {mean:.4}, sd {sd:.4}, per seed {ratios:.4?}"
    );
    assert!((0.50..=0.60).contains(&mean), "{mean}");
}

#[test]
fn same_seed_same_bytes_other_seed_other_road() {
    let spec = RoadSpec {
        seed: 99,
        ..RoadSpec::default()
    };
    let (a, b) = (
        iso8608::generate(&spec).unwrap(),
        iso8608::generate(&spec).unwrap(),
    );
    for (x, y) in a.tracks.iter().zip(&b.tracks) {
        assert!(
            x.elevation_m
                .iter()
                .zip(&y.elevation_m)
                .all(|(u, v)| u.to_bits() == v.to_bits())
        );
    }
    let c = iso8608::generate(&RoadSpec { seed: 100, ..spec }).unwrap();
    assert_ne!(a.left(), c.left());
    assert_ne!(a.right(), c.right());
}

#[test]
fn fit_iso_recovers_class_c() {
    // The 20 km class-C road (G_d(n0) = 256e-6 m³, w = 2); Welch with 2^12-sample
    // segments (204.8 m, 194 segments) for a low-variance log-log fit.
    let p = isotropic_20km();
    let s = spectrum::welch_psd(p.left(), p.dx_m, 1 << 12).unwrap();
    let fixed = spectrum::fit_iso(&s, iso8608::ISO_BAND_CYCLES_PER_M, Some(2.0)).unwrap();
    let free = spectrum::fit_iso(&s, iso8608::ISO_BAND_CYCLES_PER_M, None).unwrap();
    println!(
        "fit: fixed w: G_d(n0) {:.4e} ({:+.2} %); free: G_d(n0) {:.4e} ({:+.2} %), w {:.4}",
        fixed.gd0_m3,
        100.0 * (fixed.gd0_m3 / 256e-6 - 1.0),
        free.gd0_m3,
        100.0 * (free.gd0_m3 / 256e-6 - 1.0),
        free.waviness
    );
    assert_eq!(fixed.class, IsoClass::C);
    assert_eq!(free.class, IsoClass::C);
    assert!((fixed.gd0_m3 / 256e-6 - 1.0).abs() < 0.15);
    assert!((free.gd0_m3 / 256e-6 - 1.0).abs() < 0.15);
    assert!((free.waviness - 2.0).abs() < 0.15, "{}", free.waviness);
}

#[test]
fn bad_specs_are_errors_not_panics() {
    let d = RoadSpec::default();
    let cases: Vec<(RoadSpec, &str)> = vec![
        (
            RoadSpec {
                dx_m: 0.0,
                ..d.clone()
            },
            "dx_m",
        ),
        (
            RoadSpec {
                dx_m: 0.3,
                ..d.clone()
            },
            "dx_m",
        ),
        (
            RoadSpec {
                dx_m: f64::NAN,
                ..d.clone()
            },
            "dx_m",
        ),
        (
            RoadSpec {
                dx_m: -0.05,
                ..d.clone()
            },
            "dx_m",
        ),
        (
            RoadSpec {
                roughness: Roughness::Iri(-1.0),
                ..d.clone()
            },
            "iri_m_per_km",
        ),
        (
            RoadSpec {
                roughness: Roughness::Iri(0.0),
                ..d.clone()
            },
            "iri_m_per_km",
        ),
        (
            RoadSpec {
                roughness: Roughness::Iri(f64::NAN),
                ..d.clone()
            },
            "iri_m_per_km",
        ),
        (
            RoadSpec {
                roughness: Roughness::Iri(f64::INFINITY),
                ..d.clone()
            },
            "iri_m_per_km",
        ),
        (
            RoadSpec {
                roughness: Roughness::Gd0(0.0),
                ..d.clone()
            },
            "gd0_m3",
        ),
        (
            RoadSpec {
                roughness: Roughness::Gd0(f64::NAN),
                ..d.clone()
            },
            "gd0_m3",
        ),
        (
            RoadSpec {
                length_m: 0.0,
                ..d.clone()
            },
            "length_m",
        ),
        (
            RoadSpec {
                length_m: f64::NAN,
                ..d.clone()
            },
            "length_m",
        ),
        (
            RoadSpec {
                length_m: 1e12,
                ..d.clone()
            },
            "length_m",
        ),
        (
            RoadSpec {
                lead_in_m: -1.0,
                ..d.clone()
            },
            "lead_in_m",
        ),
        (
            RoadSpec {
                tail_m: f64::NAN,
                ..d.clone()
            },
            "tail_m",
        ),
        (
            RoadSpec {
                waviness: 0.0,
                ..d.clone()
            },
            "waviness",
        ),
        (
            RoadSpec {
                waviness: 5.5,
                ..d.clone()
            },
            "waviness",
        ),
        (
            RoadSpec {
                waviness: f64::NAN,
                ..d.clone()
            },
            "waviness",
        ),
        (
            RoadSpec {
                track_width_m: -2.0,
                ..d.clone()
            },
            "track_width_m",
        ),
        (
            RoadSpec {
                band_cycles_per_m: (0.0, 2.83),
                ..d.clone()
            },
            "band_cycles_per_m",
        ),
        (
            RoadSpec {
                band_cycles_per_m: (1.0, 0.5),
                ..d.clone()
            },
            "band_cycles_per_m",
        ),
        (
            RoadSpec {
                band_cycles_per_m: (0.011, f64::NAN),
                ..d.clone()
            },
            "band_cycles_per_m",
        ),
        // Nyquist at dx = 0.25 m is 2 cycles/m < 2.83.
        (
            RoadSpec {
                dx_m: 0.25,
                ..d.clone()
            },
            "band_cycles_per_m",
        ),
        // No harmonic i/1110 inside [0.0001, 0.0005].
        (
            RoadSpec {
                band_cycles_per_m: (1e-4, 5e-4),
                ..d.clone()
            },
            "band_cycles_per_m",
        ),
    ];
    for (spec, flag) in cases {
        match iso8608::generate(&spec) {
            Err(roadwear::Error::InvalidParameter { name, .. }) => {
                assert_eq!(name, flag, "{spec:?}")
            }
            other => panic!("{spec:?}: expected an error naming {flag}, got {other:?}"),
        }
    }
    // At dx = 0.25 m a band inside Nyquist is fine.
    let ok = RoadSpec {
        dx_m: 0.25,
        band_cycles_per_m: (0.011, 2.0),
        ..d
    };
    assert!(iso8608::generate(&ok).is_ok());
    // IRI input checks.
    // Coarser than iri::MAX_DX_M (0.5 m; 1 ft = 0.3048 m LTPP data is accepted).
    assert!(iri::iri_m_per_km(&[0.0; 100], 0.6).is_err());
    assert!(iri::iri_m_per_km(&[0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0.05).is_err());
}
