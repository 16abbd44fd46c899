//! Roads like a measured one (`roadwear::road::fit`): synthesize from known
//! statistics, fit them back, recover them within their sampling error — the
//! spread of the fits over independent seeds.

use std::sync::Arc;

use roadwear::road::coherence::{self, Coherence, CoherenceTable};
use roadwear::road::fit::{LikeFit, fit_like};
use roadwear::road::iso8608::generate;
use roadwear::road::{Profile, RoadSpec, Roughness};

fn spec(gd0_m3: f64, waviness: f64, coherence: Coherence, seed: u64) -> RoadSpec {
    RoadSpec {
        roughness: Roughness::Gd0(gd0_m3),
        waviness,
        length_m: 1000.0,
        coherence,
        seed,
        ..RoadSpec::default()
    }
}

fn fit_section(p: &Profile) -> LikeFit {
    let (a, b) = p.section_m.unwrap();
    fit_like(p, p.index_range(a, b).unwrap()).unwrap()
}

/// Mean and sample standard deviation.
fn stats(v: &[f64]) -> (f64, f64) {
    let m = v.iter().sum::<f64>() / v.len() as f64;
    let s = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt();
    (m, s)
}

/// Fits of `seeds` roads from `make(seed)`; checks that G_d(n0), w and each
/// coherence bin are recovered: the mean over the seeds within one fit's
/// sampling error σ (the seeds' spread) of the truth — i.e. the fit's bias is
/// below its scatter — and every single fit within 4σ; each coherence bin's mean
/// within 1.5σ of `rho2(n)`, the true coherence averaged over the bin's Welch
/// frequencies.
fn check_recovery(
    seeds: u64,
    gd0_m3: f64,
    waviness: f64,
    rho2: impl Fn(f64) -> f64,
    make: impl Fn(u64) -> Profile,
) {
    let fits: Vec<LikeFit> = (1..=seeds).map(|s| fit_section(&make(s))).collect();
    let lg: Vec<f64> = fits.iter().map(|f| f.gd0_m3.ln()).collect();
    let w: Vec<f64> = fits.iter().map(|f| f.waviness).collect();
    for (name, v, truth) in [("ln G_d(n0)", &lg, gd0_m3.ln()), ("w", &w, waviness)] {
        let (m, s) = stats(v);
        assert!(
            s > 0.0 && (m - truth).abs() < s,
            "{name}: mean {m}, σ {s}, truth {truth}"
        );
        for x in v.iter() {
            assert!(
                (x - truth).abs() < 4.0 * s,
                "{name}: {x}, σ {s}, truth {truth}"
            );
        }
    }
    // The same bins for every seed (same grid).
    let f0 = &fits[0];
    assert!(f0.coherence_bins.len() >= 10, "{}", f0.coherence_bins.len());
    let dn = 1.0 / (f0.welch_segment as f64 * f0.dx_m);
    for (j, b) in f0.coherence_bins.iter().enumerate() {
        let v: Vec<f64> = fits.iter().map(|f| f.coherence_bins[j].gamma2).collect();
        let (m, s) = stats(&v);
        let k0 = (b.n_range_cycles_per_m.0 / dn).round() as usize;
        let truth = (0..b.points)
            .map(|i| rho2((k0 + i) as f64 * dn))
            .sum::<f64>()
            / b.points as f64;
        // Near γ² = 0 the clamp leaves a bias ≈ σ/√(2π) ≤ σ; at the lowest bins
        // the Hann window smooths a fast-falling γ² (about σ there); an exact 0 has σ 0.
        let sigma = s.max(1e-12);
        assert!(
            (m - truth).abs() <= 1.5 * sigma,
            "bin {j} at {} cycles/m: mean γ² {m}, σ {s}, truth {truth}",
            b.n_cycles_per_m
        );
    }
}

#[test]
fn isotropic_road_gd0_w_and_coherence_are_recovered() {
    let iso = |n: f64| coherence::rho(Coherence::Isotropic, n, 2.0, 2.0).powi(2);
    check_recovery(16, 256e-6, 2.0, iso, |s| {
        generate(&spec(256e-6, 2.0, Coherence::Isotropic, s)).unwrap()
    });
}

#[test]
fn tabulated_coherence_and_another_waviness_are_recovered() {
    // A coherence falling from 0.95 to 0.1 between 0.02 and 1 cycles/m.
    let table = CoherenceTable::new(vec![0.02, 0.2, 1.0], vec![0.95, 0.5, 0.1]).unwrap();
    let t = Arc::new(table.clone());
    check_recovery(
        16,
        1024e-6,
        2.6,
        |n| table.gamma2(n),
        |s| generate(&spec(1024e-6, 2.6, Coherence::Table(t.clone()), s)).unwrap(),
    );
}

#[test]
fn a_table_of_the_isotropic_model_at_the_harmonics_gives_the_isotropic_road() {
    // Tabulated at every harmonic i/L of the grid, the table's interpolation is
    // exact there: the second track equals the isotropic one to round-off.
    let base = RoadSpec {
        length_m: 300.0,
        waviness: 2.4,
        track_width_m: 1.8,
        ..spec(256e-6, 2.4, Coherence::Isotropic, 5)
    };
    let iso = generate(&base).unwrap();
    let n = iso.len() - 1;
    let l = n as f64 * base.dx_m;
    let ns: Vec<f64> = (1..=n / 2).map(|i| i as f64 / l).collect();
    let g2: Vec<f64> = ns
        .iter()
        .map(|&f| coherence::rho(Coherence::Isotropic, f, 1.8, 2.4).powi(2))
        .collect();
    let table = Coherence::Table(Arc::new(CoherenceTable::new(ns, g2).unwrap()));
    let tab = generate(&RoadSpec {
        coherence: table,
        ..base.clone()
    })
    .unwrap();
    assert_eq!(iso.left(), tab.left());
    let scale = iso.right().iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let worst = iso
        .right()
        .iter()
        .zip(tab.right())
        .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
    assert!(worst < 1e-12 * scale, "{worst} vs {scale}");
}

#[test]
fn a_coarse_table_errs_by_its_interpolation_error() {
    // Linear interpolation in u = ln n with steps h errs by at most
    // h²/8·max|d²γ²/du²|; on a 10-per-decade table (h = ln 10/10) of the
    // isotropic ρ² (w = 2, B = 2 m) that bound is checked at 2000 points.
    let iso = |n: f64| coherence::rho(Coherence::Isotropic, n, 2.0, 2.0).powi(2);
    let ns: Vec<f64> = (-20..=5).map(|k| 10f64.powf(k as f64 / 10.0)).collect();
    let t = CoherenceTable::new(ns.clone(), ns.iter().map(|&n| iso(n)).collect()).unwrap();
    let h = 10f64.ln() / 10.0;
    let d2 = |u: f64| {
        let e = 1e-3;
        (iso((u + e).exp()) - 2.0 * iso(u.exp()) + iso((u - e).exp())) / (e * e)
    };
    let max_d2 = (0..=5000)
        .map(|i| d2((0.01f64).ln() + i as f64 * (3.0f64.ln() - 0.01f64.ln()) / 5000.0).abs())
        .fold(0.0, f64::max);
    let bound = h * h / 8.0 * max_d2;
    let mut worst = 0.0f64;
    for i in 0..2000 {
        let n = 0.01 * (300.0f64).powf(i as f64 / 1999.0);
        worst = worst.max((t.gamma2(n) - iso(n)).abs());
    }
    assert!(
        worst <= bound * 1.001 && worst > 0.2 * bound,
        "{worst} vs bound {bound}"
    );
}

#[test]
fn a_measured_shaped_profile_with_a_grade_fits_as_its_roughness() {
    // Absolute elevations ~500 m, a 2 % grade, 0.25 m spacing: detrended, the fit
    // is that of the roughness alone, to far below its sampling error.
    let s = RoadSpec {
        dx_m: 0.25,
        band_cycles_per_m: (0.011, 2.0),
        lead_in_m: 0.0,
        tail_m: 0.0,
        ..spec(256e-6, 2.0, Coherence::Isotropic, 9)
    };
    let rough = generate(&s).unwrap();
    let mut graded = rough.clone();
    for t in &mut graded.tracks {
        for (i, z) in t.elevation_m.iter_mut().enumerate() {
            *z += 500.0 + 0.02 * 0.25 * i as f64;
        }
    }
    let a = fit_section(&rough);
    let b = fit_section(&graded);
    assert_eq!(a.welch_segment, 512);
    assert_eq!(a.band_cycles_per_m, (0.011, 2.0));
    assert!(
        (a.gd0_m3 / b.gd0_m3 - 1.0).abs() < 1e-6,
        "{} vs {}",
        a.gd0_m3,
        b.gd0_m3
    );
    assert!((a.waviness - b.waviness).abs() < 1e-6);
    assert!((a.waviness - 2.0).abs() < 0.05, "{}", a.waviness);
    assert!((a.gd0_m3 / 256e-6).ln().abs() < 0.15, "{}", a.gd0_m3);
    for (x, y) in a.coherence_bins.iter().zip(&b.coherence_bins) {
        assert!((x.gamma2 - y.gamma2).abs() < 1e-6);
    }
}
