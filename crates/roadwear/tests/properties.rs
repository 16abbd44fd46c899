//! Property tests (proptest) of the library's invariants, each on random input:
//!
//! - random valid vehicles at random crossfall stay in static equilibrium on a flat road,
//!   and their static state balances the normal gravity exactly;
//! - random ISO 8608 roads at random speed and crossfall give finite, non-negative tyre
//!   forces, and `Run::liftoff_stations` counts the stations with a tyre at zero force;
//! - IRI and Welch spectra never panic on any input; IRI is non-negative, linear in
//!   the profile's amplitude and zero (to 1e-12 m/km) for a straight sloped line;
//! - `damage::percentile` equals a sort-based (numpy "linear") reference.
//!
//! Case counts are modest so that the whole file runs in a few seconds in the test
//! profile (`opt-level = 2`); raise them with `PROPTEST_CASES=N` for a longer search
//! (it overrides every block's count). Failing inputs are not persisted to files:
//! a failure found here becomes a named regression test at the end of the file.

use proptest::prelude::*;
use proptest::test_runner::Config;
use roadwear::damage;
use roadwear::road::iso8608::{self, RoadSpec, Roughness};
use roadwear::road::{Profile, Track, iri, spectrum};
use roadwear::sim::{Run, RunConfig, simulate};
use roadwear::vehicle::params::KEYS;
use roadwear::vehicle::{Model, VehicleParams};
use roadwear::{Error, G_M_S2};

/// `cases` cases, no failure files, few shrink iterations (a shrink re-runs simulations).
fn config(cases: u32) -> Config {
    Config {
        cases: std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(cases),
        failure_persistence: None,
        max_shrink_iters: 256,
        ..Config::default()
    }
}

// ---------------------------------------------------------------------------
// Vehicles
// ---------------------------------------------------------------------------

/// Scale every field of `p` by `f[i]`, in the order of [`KEYS`].
macro_rules! scale_fields {
    ($p:expr, $f:expr, [$($field:ident),* $(,)?]) => {{
        let mut i = 0usize;
        $(
            $p.$field *= $f[i];
            i += 1;
        )*
        i
    }};
}

/// The default vehicle with every field multiplied by a factor in [0.7, 1.3] (±30 %).
///
/// The fields whose default is 0 (tyre damping `c_tf`/`c_tr`, anti-roll bars `r_f`/`r_r`,
/// eccentricity `e_s`) stay 0 under a factor; so that they are exercised too, each is
/// either left at 0 or drawn from a range of the order of its neighbours' terms:
/// `c_t` ∈ [0, 2000] N·s/m (the suspension dampers are 5000–10 000), `r` ∈ [0, 50 000]
/// N·m/rad (the springs give 432 000 N·m/rad of roll stiffness), `e_s` ∈ ±0.05 m.
fn vehicle() -> impl Strategy<Value = VehicleParams> {
    let zero_or = |lo: f64, hi: f64| prop_oneof![Just(0.0), lo..hi];
    (
        prop::collection::vec(0.7f64..=1.3, KEYS.len()),
        (
            zero_or(0.0, 2000.0),
            zero_or(0.0, 2000.0),
            zero_or(0.0, 50_000.0),
            zero_or(0.0, 50_000.0),
            zero_or(-0.05, 0.05),
        ),
    )
        .prop_map(|(f, (c_tf, c_tr, r_f, r_r, e_s))| {
            let mut p = VehicleParams::default();
            let n = scale_fields!(
                p,
                f,
                [
                    m_s, m_uf, m_ur, t_f, t_r, s_f, s_r, k_tf, k_tr, c_tf, c_tr, k_f, k_r, c_f,
                    c_r, a, b, h1f, h1r, h2f, h2r, h, i_sr, i_sp, i_uf, i_ur, l_f, l_r, r_f, r_r,
                    e_s, c_c,
                ]
            );
            assert_eq!(n, KEYS.len(), "every field is scaled");
            if p.c_tf == 0.0 {
                p.c_tf = c_tf;
            }
            if p.c_tr == 0.0 {
                p.c_tr = c_tr;
            }
            if p.r_f == 0.0 {
                p.r_f = r_f;
            }
            if p.r_r == 0.0 {
                p.r_r = r_r;
            }
            if p.e_s == 0.0 {
                p.e_s = e_s;
            }
            p
        })
}

/// The model, or `None` when it is (correctly) refused: any refusal other than
/// `UnstableRoll` or `InvalidParameter` fails the test.
fn model_or_refused(p: &VehicleParams, crossfall_pct: f64) -> Result<Option<Model>, TestCaseError> {
    match Model::new(p, crossfall_pct) {
        Ok(m) => Ok(Some(m)),
        Err(Error::UnstableRoll { .. } | Error::InvalidParameter { .. }) => Ok(None),
        Err(e) => Err(TestCaseError::fail(format!(
            "Model::new refused with an unexpected error: {e:?}"
        ))),
    }
}

fn flat(n: usize, dx: f64) -> Profile {
    Profile::new(
        0.0,
        dx,
        vec![
            Track {
                name: "left".into(),
                elevation_m: vec![0.0; n],
            },
            Track {
                name: "right".into(),
                elevation_m: vec![0.0; n],
            },
        ],
    )
    .unwrap()
}

proptest! {
    #![proptest_config(config(256))]

    /// On a flat road every station force is the static load, whatever the vehicle,
    /// crossfall and speed (the run starts in equilibrium and nothing excites it).
    #[test]
    fn flat_road_keeps_random_vehicles_at_static_equilibrium(
        p in vehicle(),
        crossfall in -6.0f64..=6.0,
        speed in 20.0f64..=150.0,
    ) {
        let Some(model) = model_or_refused(&p, crossfall)? else {
            // Refused with UnstableRoll / InvalidParameter: a skipped case, not a failure.
            return Err(TestCaseError::reject("vehicle refused"));
        };
        let statics = match model.static_state() {
            Ok(s) => s,
            Err(Error::InvalidParameter { .. }) => {
                // A tyre would have to pull at rest.
                return Err(TestCaseError::reject("no static state"));
            }
            Err(e) => return Err(TestCaseError::fail(format!("static_state: {e:?}"))),
        };
        // 200 m of flat road at 0.05 m, 100 m lead-in (the wheelbase is generally not a
        // whole number of samples here, so the interpolating road input is used too).
        let road = flat(4001, 0.05);
        let cfg = RunConfig::new(&road, p.wheelbase_m(), speed, 100.0, None).unwrap();
        let run = simulate(&p, crossfall, &road, &cfg)
            .map_err(|e| TestCaseError::fail(format!("simulate: {e:?}")))?;
        prop_assert_eq!(&run.static_loads_n, &statics.wheel_loads_n);
        prop_assert_eq!(run.distance_m.len(), cfg.station_count());
        prop_assert!(run.distance_m.len() > 1000);
        for t in 0..4 {
            let s = statics.tyre_loads_n[t];
            prop_assert!(s > 0.0);
            for (k, &f) in run.force_n[t].iter().enumerate() {
                prop_assert!(
                    (f - s).abs() <= 1e-6 * s,
                    "tyre {} station {}: {} vs static {}", t, k, f, s
                );
            }
        }
        prop_assert_eq!(run.liftoff_steps, 0);
        prop_assert_eq!(run.liftoff_stations, 0);
    }
}

proptest! {
    #![proptest_config(config(512))]

    /// The static tyre loads carry the normal component of the whole weight:
    /// Σ P = (m_s + m_uf + m_ur)·g·cosΨ (the springs are internal forces).
    #[test]
    fn static_state_balances_the_normal_weight(
        p in vehicle(),
        crossfall in -6.0f64..=6.0,
    ) {
        let Some(model) = model_or_refused(&p, crossfall)? else {
            return Err(TestCaseError::reject("vehicle refused"));
        };
        let statics = match model.static_state() {
            Ok(s) => s,
            Err(Error::InvalidParameter { .. }) => {
                return Err(TestCaseError::reject("no static state"));
            }
            Err(e) => return Err(TestCaseError::fail(format!("static_state: {e:?}"))),
        };
        let cos_psi = (crossfall / 100.0).atan().cos();
        let weight = (p.m_s + p.m_uf + p.m_ur) * G_M_S2 * cos_psi;
        let sum: f64 = statics.tyre_loads_n.iter().sum();
        prop_assert!(
            (sum - weight).abs() <= 1e-9 * weight,
            "Σ P = {} vs (m_s + m_uf + m_ur)·g·cosΨ = {} (rel {:e})",
            sum, weight, (sum - weight).abs() / weight
        );
        prop_assert!(statics.q.iter().all(|v| v.is_finite()));
        prop_assert_eq!(statics.q[model.y1], 0.0, "y is fixed at 0");
    }

    /// Model::new never panics on vehicles around the default, and refuses only with
    /// `UnstableRoll` or `InvalidParameter` (this sweeps the factors wider than ±30 %,
    /// into the unstable region).
    #[test]
    fn model_refusals_are_clean(
        f in prop::collection::vec(0.05f64..=3.0, KEYS.len()),
        crossfall in -25.0f64..=25.0,
    ) {
        let mut p = VehicleParams::default();
        scale_fields!(
            p,
            f,
            [
                m_s, m_uf, m_ur, t_f, t_r, s_f, s_r, k_tf, k_tr, c_tf, c_tr, k_f, k_r, c_f, c_r,
                a, b, h1f, h1r, h2f, h2r, h, i_sr, i_sp, i_uf, i_ur, l_f, l_r, r_f, r_r, e_s,
                c_c,
            ]
        );
        if let Some(m) = model_or_refused(&p, crossfall)? {
            match m.static_state() {
                Ok(s) => prop_assert!(s.tyre_loads_n.iter().all(|&l| l > 0.0 && l.is_finite())),
                Err(Error::InvalidParameter { .. }) => {}
                Err(e) => return Err(TestCaseError::fail(format!("static_state: {e:?}"))),
            }
        }
    }
}

// ---------------------------------------------------------------------------
// Random roads
// ---------------------------------------------------------------------------

fn liftoff_count(run: &Run) -> usize {
    (0..run.distance_m.len())
        .filter(|&k| run.force_n.iter().any(|f| f[k] == 0.0))
        .count()
}

proptest! {
    #![proptest_config(config(128))]

    /// Any ISO 8608 road, any speed and crossfall: tyre forces are finite and never
    /// negative (a tyre can only push), and the lift-off station count is the number of
    /// stations where some tyre's force is exactly zero.
    #[test]
    fn random_roads_give_finite_non_negative_forces(
        seed in any::<u64>(),
        iri_target in 0.5f64..=20.0,
        length in 200.0f64..=400.0,
        speed in 20.0f64..=150.0,
        crossfall in 0.0f64..=8.0,
    ) {
        let road = iso8608::generate(&RoadSpec {
            roughness: Roughness::Iri(iri_target),
            length_m: length,
            lead_in_m: 100.0,
            tail_m: 10.0,
            seed,
            ..RoadSpec::default()
        })
        .map_err(|e| TestCaseError::fail(format!("generate: {e:?}")))?;
        let p = VehicleParams::default();
        let cfg = RunConfig::new(&road, p.wheelbase_m(), speed, 100.0, Some(length)).unwrap();
        let run = simulate(&p, crossfall, &road, &cfg)
            .map_err(|e| TestCaseError::fail(format!("simulate: {e:?}")))?;
        prop_assert_eq!(run.distance_m.len(), cfg.station_count());
        for t in 0..4 {
            for (k, &f) in run.force_n[t].iter().enumerate() {
                prop_assert!(f.is_finite() && f >= 0.0, "tyre {} station {}: {}", t, k, f);
            }
        }
        prop_assert_eq!(run.liftoff_stations, liftoff_count(&run));
        prop_assert!(run.liftoff_steps <= run.steps);
    }
}

/// The property above is not vacuous: a very rough road at speed does lift tyres off.
#[test]
fn a_very_rough_road_lifts_tyres_off() {
    let road = iso8608::generate(&RoadSpec {
        roughness: Roughness::Iri(20.0),
        length_m: 300.0,
        seed: 11,
        ..RoadSpec::default()
    })
    .unwrap();
    let p = VehicleParams::default();
    let cfg = RunConfig::new(&road, p.wheelbase_m(), 150.0, 100.0, Some(300.0)).unwrap();
    let run = simulate(&p, 8.0, &road, &cfg).unwrap();
    assert!(run.liftoff_stations > 0 && run.liftoff_steps > 0);
    assert_eq!(run.liftoff_stations, liftoff_count(&run));
}

// ---------------------------------------------------------------------------
// IRI and spectra
// ---------------------------------------------------------------------------

/// Any finite f64: every magnitude from subnormal to the largest.
fn any_finite() -> impl Strategy<Value = f64> {
    prop_oneof![
        prop::num::f64::NORMAL,
        prop::num::f64::SUBNORMAL,
        prop::num::f64::ZERO,
        -1.0f64..1.0,
        -1e-2f64..1e-2,
    ]
}

/// Any f64 as a spacing: invalid ones (0, negative, NaN, ∞, > 0.25 m) included.
fn any_dx() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => 0.001f64..=0.25,
        1 => Just(0.25),
        1 => Just(0.05),
        // Any f64, also the positive spacings below 1e-18 m that made `iri` panic
        // (`iri_refuses_a_subatomic_spacing` below).
        1 => prop::num::f64::ANY,
        1 => 0.25f64..10.0,
    ]
}

/// A profile with realistic magnitudes: an offset, a grade and roughness of a random
/// amplitude (10 µm to 1 m), `len` samples at `dx`.
fn rough_profile() -> impl Strategy<Value = (Vec<f64>, f64)> {
    (
        prop_oneof![Just(0.05), Just(0.25), 0.005f64..=0.25],
        50usize..3000,
        -100.0f64..100.0,
        -0.1f64..0.1,
        -5.0f64..0.0,
    )
        .prop_flat_map(|(dx, n, offset, grade, log_amp)| {
            let amp = 10f64.powf(log_amp);
            (
                Just((dx, offset, grade)),
                prop::collection::vec(-amp..=amp, n),
            )
        })
        .prop_map(|((dx, offset, grade), noise)| {
            let y = noise
                .iter()
                .enumerate()
                .map(|(i, e)| offset + grade * i as f64 * dx + e)
                .collect();
            (y, dx)
        })
}

fn max_abs(y: &[f64]) -> f64 {
    y.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

proptest! {
    #![proptest_config(config(512))]

    /// IRI and the Welch PSD return `Ok` or `Err`, never panic, for any finite elevations
    /// (any length, any spacing, any segment length). The values are checked by the
    /// tests below.
    #[test]
    fn iri_and_welch_never_panic(
        y in prop::collection::vec(any_finite(), 0..400),
        dx in any_dx(),
        seg in 0usize..500,
        segment_m in prop::num::f64::ANY,
    ) {
        let _ = iri::iri_m_per_km(&y, dx);
        let _ = iri::iri_report(&y, dx, segment_m);
        let _ = spectrum::welch_psd(&y, dx, seg);
    }

    /// On realistic magnitudes: IRI ≥ 0 and finite; Welch PSD values ≥ 0 and finite,
    /// one bin per `0..=M/2` on increasing frequencies from 0.
    #[test]
    fn iri_and_welch_values_are_non_negative((y, dx) in rough_profile(), seg_frac in 0.0f64..=1.0) {
        let v = iri::iri_m_per_km(&y, dx).map_err(|e| TestCaseError::fail(format!("{e:?}")))?;
        prop_assert!(v.is_finite() && v >= 0.0, "IRI {}", v);
        let seg = 4 + ((y.len() - 4) as f64 * seg_frac) as usize;
        let s = spectrum::welch_psd(&y, dx, seg).map_err(|e| TestCaseError::fail(format!("{e:?}")))?;
        prop_assert_eq!(s.value.len(), seg / 2 + 1);
        prop_assert_eq!(s.n_cycles_per_m.len(), seg / 2 + 1);
        prop_assert_eq!(s.n_cycles_per_m[0], 0.0);
        prop_assert!(s.n_cycles_per_m.windows(2).all(|w| w[1] > w[0]));
        prop_assert!(s.value.iter().all(|g| g.is_finite() && *g >= 0.0));
    }

    /// IRI is positively homogeneous: IRI(k·p) = |k|·IRI(p) (relative 1e-9, plus the
    /// round-off of the slopes of a profile with a large offset).
    #[test]
    fn iri_scales_linearly((y, dx) in rough_profile(), k in prop_oneof![-100.0f64..-1e-3, 1e-3f64..100.0, Just(-1.0)]) {
        let a = iri::iri_m_per_km(&y, dx).unwrap();
        let ky: Vec<f64> = y.iter().map(|v| k * v).collect();
        let b = iri::iri_m_per_km(&ky, dx).unwrap();
        // Scaling rounds each elevation by ~ε·|k·y|; the slopes over K·dx ≥ 0.25 m then
        // carry ~ε·|k|·max|y|/0.25, which the golden car passes with a gain of order 1.
        let roundoff = 1000.0 * 16.0 * f64::EPSILON * k.abs() * max_abs(&y) / 0.25;
        let tol = 1e-9 * k.abs() * a + roundoff;
        prop_assert!(
            (b - k.abs() * a).abs() <= tol,
            "IRI(k·p) = {} vs |k|·IRI(p) = {} (k = {}, IRI(p) = {}, tol {:e})",
            b, k.abs() * a, k, a, tol
        );
        if k == -1.0 {
            prop_assert_eq!(a, b, "a mirrored profile has exactly the same IRI");
        }
    }

    /// A straight sloped line (a plane) has no roughness. The line is sampled exactly
    /// (dyadic spacing, offset and grade: every sample and every slope is exact in
    /// binary floating point), so what is left is the filter's own round-off: at most
    /// 1e-12 m/km (see `iri_of_a_steep_exact_line_is_below_1e12` for the history).
    #[test]
    fn iri_of_an_exact_straight_line_is_zero(
        log2_inv_dx in 2u32..=7,
        n in 7usize..8000,
        y0 in -(1i64 << 20)..=(1i64 << 20),
        grade in -200i64..=200,
    ) {
        let dx = 0.5f64.powi(log2_inv_dx as i32); // 0.25 … 0.0078125 m
        let (y0, grade) = (y0 as f64 / (1u64 << 20) as f64, grade as f64 / 4096.0);
        let y: Vec<f64> = (0..n).map(|i| y0 + grade * (i as f64 * dx)).collect();
        prop_assert!(y.windows(3).all(|w| (w[2] - w[1]) == (w[1] - w[0])), "samples are exact");
        let tol = 1e-12;
        match iri::iri_m_per_km(&y, dx) {
            Ok(v) => prop_assert!(v.abs() <= tol, "IRI of a line = {:e} m/km > {:e}", v, tol),
            // Too short for two steps at this spacing.
            Err(Error::InvalidProfile { .. }) => {
                prop_assert!(n < ((iri::BASE_M / dx).round() as usize).max(1) + 2);
            }
            Err(e) => return Err(TestCaseError::fail(format!("{e:?}"))),
        }
    }

    /// A level line (any offset, exact samples or not) has an IRI of exactly 0.
    #[test]
    fn iri_of_a_level_line_is_exactly_zero(
        dx in 0.005f64..=0.25,
        n in 7usize..4000,
        y0 in prop_oneof![-1e3f64..1e3, any_finite().prop_filter("|y| ≤ 1e300", |v| v.abs() <= 1e300)],
    ) {
        // Too short a profile for two IRI steps is a clean error, not a value.
        let k = ((0.25 / dx).round() as usize).max(1);
        match iri::iri_m_per_km(&vec![y0; n], dx) {
            Ok(v) => prop_assert_eq!(v, 0.0),
            Err(e) => prop_assert!(n < k + 2, "{e:?}"),
        }
    }

    /// Any straight line `y0 + grade·x` in real parameters: its samples are rounded
    /// (by ≤ ε·|y|/2 each), and the IRI is round-off only — below
    /// `1000·16ε·max|y| / 0.25 m` m/km (e.g. 7e-12 m/km for |y| ≤ 0.5 m), never roughness.
    #[test]
    fn iri_of_a_rounded_straight_line_is_round_off(
        dx in prop_oneof![Just(0.05), Just(0.25), Just(0.1), 0.005f64..=0.25],
        n in 7usize..8000,
        y0 in -100.0f64..100.0,
        grade in -0.1f64..0.1,
    ) {
        let y: Vec<f64> = (0..n).map(|i| y0 + grade * (i as f64 * dx)).collect();
        let bound = 1000.0 * 16.0 * f64::EPSILON * max_abs(&y) / 0.25;
        match iri::iri_m_per_km(&y, dx) {
            Ok(v) => prop_assert!(v.abs() <= bound, "IRI of a line = {:e} m/km > {:e}", v, bound),
            Err(Error::InvalidProfile { .. }) => {
                prop_assert!(n < ((iri::BASE_M / dx).round() as usize).max(1) + 2);
            }
            Err(e) => return Err(TestCaseError::fail(format!("{e:?}"))),
        }
    }

    /// IRI of any finite elevations, up to the largest f64, is a finite number ≥ 0 or a
    /// clean `Err` (when the slopes overflow: `iri_of_huge_elevations_is_refused`).
    #[test]
    fn iri_of_any_finite_elevations_is_a_number(
        y in prop::collection::vec(any_finite(), 7..400),
        dx in 0.005f64..=0.25,
    ) {
        if let Ok(v) = iri::iri_m_per_km(&y, dx) {
            prop_assert!(v.is_finite() && v >= 0.0, "IRI {} for max|y| = {:e}", v, max_abs(&y));
        }
    }
}

// ---------------------------------------------------------------------------
// Percentiles
// ---------------------------------------------------------------------------

/// numpy's default percentile (linear interpolation at rank `q/100·(n−1)`) by a full sort.
fn reference_percentile(values: &[f64], q: f64) -> f64 {
    let mut s = values.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    let rank = q / 100.0 * (n - 1) as f64;
    let lo = rank.floor() as usize;
    let hi = (lo + 1).min(n - 1);
    let frac = rank - lo as f64;
    if frac == 0.0 || lo == hi {
        s[lo]
    } else {
        s[lo] + frac * (s[hi] - s[lo])
    }
}

/// Vectors with many ties (few distinct values), or continuous ones, of lengths around
/// the 1000 where `percentile_in_place` switches to its top-tail selection.
fn values() -> impl Strategy<Value = Vec<f64>> {
    let len = prop_oneof![1usize..20, 20usize..1000, 1000usize..3000];
    len.prop_flat_map(|n| {
        prop_oneof![
            prop::collection::vec((0u8..6).prop_map(f64::from), n),
            prop::collection::vec(prop_oneof![Just(1.0), Just(2.0), -1e3f64..1e3], n),
            prop::collection::vec(-1e18f64..1e18, n),
            // a long flat series with a few spikes (the shape of A_k on a smooth road)
            (
                prop::collection::vec(0.0f64..1.0, n),
                prop::collection::vec((0usize..n, 1e3f64..1e6), 0..10),
            )
                .prop_map(|(mut v, spikes)| {
                    for (i, s) in spikes {
                        v[i] = s;
                    }
                    v
                }),
        ]
    })
}

proptest! {
    #![proptest_config(config(1024))]

    /// The selection-based percentile equals the sort-based reference, exactly.
    #[test]
    fn percentile_matches_a_sort(
        v in values(),
        q in prop_oneof![0.0f64..=100.0, Just(0.0), Just(100.0), Just(95.0), Just(50.0), 80.0f64..=100.0],
    ) {
        let got = damage::percentile(&v, q);
        let want = reference_percentile(&v, q);
        prop_assert_eq!(got, want, "q = {}, n = {}", q, v.len());
        let mut w = v.clone();
        prop_assert_eq!(damage::percentile_in_place(&mut w, q), want);
    }
}

#[test]
fn percentile_of_nothing_is_nan() {
    assert!(damage::percentile(&[], 50.0).is_nan());
}

// ---------------------------------------------------------------------------
// Regressions found by the properties above (bugs in road/iri.rs, fixed in 837cb1c)
// ---------------------------------------------------------------------------

/// Found by `iri_and_welch_never_panic` (minimal input: no samples, dx = 2.06e-308 m): a
/// spacing far below a micrometre made `K = round(0.25/dx)` saturate to `usize::MAX`, and
/// `iri::run` computed `k + 2` (an overflow panic in debug builds; in release the wrapped
/// value let the loop index `y[i + k]` out of bounds, or `clamp(1, len − 1)` panic for one
/// sample). Now spacings below `iri::MIN_DX_M` are refused.
#[test]
fn iri_refuses_a_subatomic_spacing() {
    for dx in [2.0623203810125693e-308, 1e-300, 1e-20, 0.5 * iri::MIN_DX_M] {
        for len in [0usize, 1, 2, 10] {
            let y = vec![0.0; len];
            let r = std::panic::catch_unwind(|| iri::iri_m_per_km(&y, dx));
            assert!(
                matches!(r, Ok(Err(Error::InvalidParameter { .. }))),
                "iri_m_per_km(len {len}, dx {dx:e}) must be a clean Err"
            );
            let r = std::panic::catch_unwind(|| iri::iri_report(&y, dx, 1.0));
            assert!(
                matches!(r, Ok(Err(_))),
                "iri_report(len {len}, dx {dx:e}) must be a clean Err"
            );
        }
    }
}

/// Found by `iri_of_an_exact_straight_line_is_zero` (minimal input: dx = 0.125 m, 41
/// samples, y0 = 0, grade = −128/4096 = −3.125 %): every sample and slope of this line is
/// exact, yet the IRI was 1.02e-12 m/km, and a 5 % line got up to 4.1e-10 m/km (at
/// dx ≈ 0.0099 m): the rounded `ST` and `PR` did not map the steady state `[s, 0, s, 0]`
/// of a constant slope exactly onto itself. Now the filter runs on `s − s0` from the
/// zero state (exact in real arithmetic), and a plane gives 0.
#[test]
fn iri_of_a_steep_exact_line_is_below_1e12() {
    for (dx, n, grade) in [
        (0.125, 41usize, -0.03125),
        (0.125, 3000, 0.05),
        (0.05, 8000, 0.05),
        (0.0099, 40_000, 0.05),
    ] {
        let y: Vec<f64> = (0..n).map(|i| grade * (i as f64 * dx)).collect();
        let v = iri::iri_m_per_km(&y, dx).unwrap();
        assert!(
            v <= 1e-12,
            "dx {dx}, {n} samples, grade {grade}: IRI {v:e} m/km"
        );
    }
}

/// Found by `iri_of_any_finite_elevations_is_a_number`: finite elevations near the top
/// of the f64 range gave `Ok(NaN)` (the slope `y[i+k] − y[i]` overflows to ±∞ and
/// `x1 − x3` becomes ∞ − ∞), or `Ok(inf)`. Now they are an `Error::Numerical`.
#[test]
fn iri_of_huge_elevations_is_refused() {
    for big in [1e306, 1e307, f64::MAX] {
        let mut y = vec![0.0; 10];
        y[1] = big;
        y[2] = -big;
        let r = iri::iri_m_per_km(&y, 0.05);
        assert!(
            matches!(r, Ok(v) if v.is_finite()) || matches!(r, Err(Error::Numerical { .. })),
            "{big:e}: {r:?}"
        );
        let r = iri::iri_report(&y, 0.05, 0.1);
        assert!(
            matches!(&r, Ok(v) if v.overall_m_per_km.is_finite())
                || matches!(r, Err(Error::Numerical { .. })),
            "{big:e}: {r:?}"
        );
    }
}
