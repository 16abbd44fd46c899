//! The sensitivity estimators on functions with known answers, and on the
//! paper's truck where the physics says what a key can and cannot change.

use roadwear::road::{Profile, Track};
use roadwear::sensitivity::{
    Factor, elementary_effects, morris_design, morris_indices, oat_effect, oat_points,
};
use roadwear::{Scenario, VehicleParams, evaluate};

/// y = a·x1 + b·x2² + c·x1·x3.
fn f(x: &[f64]) -> f64 {
    2.0 * x[0] + 3.0 * x[1] * x[1] + 4.0 * x[0] * x[2]
}

#[test]
fn morris_effects_of_a_polynomial_are_its_derivatives() {
    let unit: Vec<Factor> = (0..3)
        .map(|i| Factor::range(format!("x{i}"), 0.5, 0.0, 1.0))
        .collect();
    let d = morris_design(3, 4000, 4, 11).unwrap();
    let y: Vec<f64> = d.scaled(&unit).iter().map(|x| f(x)).collect();
    // Each effect, exactly: x1's is a + c·x3, x2's b·(2·x2_low + Δ), x3's c·x1 at the step.
    let ee = elementary_effects(&d, &y, 4000);
    for (t, traj) in d.trajectories.iter().enumerate() {
        for (s, &i) in traj.order.iter().enumerate() {
            let (p, q) = (&traj.points[s], &traj.points[s + 1]);
            let low = p[i].min(q[i]);
            let want = match i {
                0 => 2.0 + 4.0 * p[2],
                1 => 3.0 * (2.0 * low + d.delta),
                _ => 4.0 * p[0],
            };
            assert!(
                (ee[i][t] - want).abs() < 1e-9,
                "{i} {t}: {} vs {want}",
                ee[i][t]
            );
        }
    }
    // Expectations over the uniform 4-level grid (levels 0, 1/3, 2/3, 1; Δ = 2/3):
    // E[x3] = 1/2 → μ1 = a + c/2 = 4; x2_low ∈ {0, 1/3} → μ2 = b(1/3 + 2/3) = b = 3,
    // σ2 = 2b·sd{0, 1/3} = b/3 = 1; μ3 = c/2 = 2. Within 4 standard errors.
    let m = morris_indices(&d, &y, 4000);
    let se = |s: f64| 4.0 * s / (4000f64).sqrt();
    assert!((m[0].mu - 4.0).abs() < se(m[0].sigma), "{:?}", m[0]);
    assert_eq!(m[0].mu, m[0].mu_star); // every effect of x1 is positive
    assert!((m[1].mu_star - 3.0).abs() < se(1.0), "{:?}", m[1]);
    assert!((m[1].sigma - 1.0).abs() < 0.05, "{:?}", m[1]);
    assert!((m[2].mu_star - 2.0).abs() < se(m[2].sigma), "{:?}", m[2]);
    // Ranked x1 > x2 > x3, as μ* says.
    assert!(m[0].mu_star > m[1].mu_star && m[1].mu_star > m[2].mu_star);
}

#[test]
fn morris_effects_scale_with_the_range() {
    // On [0, 10]: an effect is per the whole range, so a·x gives 10·a.
    let fs = [
        Factor::range("x", 5.0, 0.0, 10.0),
        Factor::range("z", 1.0, 0.0, 2.0),
    ];
    let d = morris_design(2, 5, 6, 3).unwrap();
    let y: Vec<f64> = d.scaled(&fs).iter().map(|x| 0.5 * x[0] - x[1]).collect();
    let m = morris_indices(&d, &y, 5);
    assert!((m[0].mu_star - 5.0).abs() < 1e-12 && (m[1].mu + 2.0).abs() < 1e-12);
}

#[test]
fn oat_elasticities_of_a_polynomial_are_analytic() {
    // At x = (1, 2, 0.5): y0 = 2 + 12 + 2 = 16. A central difference is exact on a
    // quadratic: ∂y/∂x2 = 6·x2 = 12, elasticity 12·2/16 = 1.5 at any step.
    let fs = [
        Factor::relative("x1", 1.0, 0.1),
        Factor::relative("x2", 2.0, 0.25),
        Factor::step("x3", 0.5, 0.1),
    ];
    let pts = oat_points(&fs);
    let y: Vec<f64> = pts.iter().map(|x| f(x)).collect();
    assert_eq!(y[0], 16.0);
    let e: Vec<_> = (0..3)
        .map(|i| oat_effect(&fs[i], y[0], y[1 + 2 * i], y[2 + 2 * i]))
        .collect();
    // ∂y/∂x1 = 2 + 4·x3 = 4 → 4·1/16 = 0.25; ∂y/∂x3 = 4·x1 = 4 → 4·0.5/16 = 0.125.
    let want = [0.25, 1.5, 0.125];
    for i in 0..3 {
        assert!(
            (e[i].elasticity.unwrap() - want[i]).abs() < 1e-12,
            "{i}: {:?}",
            e[i]
        );
    }
    assert!((e[1].delta_y - 12.0 * 1.0).abs() < 1e-12); // ∂y/∂x2 · (high − low) = 12 · 1
}

/// A flat key and how to reach it.
type Key = (&'static str, fn(&mut VehicleParams) -> &mut f64);

/// A level road (both tracks at 0) of 1.2 km at 0.05 m.
fn flat_road() -> Profile {
    let n = 24_001;
    let t = |name: &str| Track {
        name: name.into(),
        elevation_m: vec![0.0; n],
    };
    Profile::new(0.0, 0.05, vec![t("left"), t("right")]).unwrap()
}

#[test]
fn on_a_level_road_inertias_and_dampers_do_nothing_and_the_cg_height_much() {
    // At rest on a level road the forces are the static ones: inertias and dampers
    // cannot change them, the CG height (lateral load transfer) and the mass can.
    let base = VehicleParams::default();
    let keys: [Key; 5] = [
        ("i_sr", |p| &mut p.i_sr),
        ("i_sp", |p| &mut p.i_sp),
        ("c_f", |p| &mut p.c_f),
        ("h", |p| &mut p.h),
        ("m_s", |p| &mut p.m_s),
    ];
    let mut b = base.clone();
    let fs: Vec<Factor> = keys
        .iter()
        .map(|(n, k)| Factor::relative(*n, *k(&mut b), 0.1))
        .collect();
    let road = flat_road();
    let sc = Scenario {
        crossfall_pct: 3.0,
        ..Scenario::default()
    };
    let y: Vec<f64> = oat_points(&fs)
        .iter()
        .map(|x| {
            let mut p = base.clone();
            for (i, (_, k)) in keys.iter().enumerate() {
                *k(&mut p) = x[i];
            }
            evaluate(&p, &road, &sc).unwrap().criteria.lr_difference_pct
        })
        .collect();
    let e: Vec<f64> = (0..5)
        .map(|i| {
            oat_effect(&fs[i], y[0], y[1 + 2 * i], y[2 + 2 * i])
                .elasticity
                .unwrap()
        })
        .collect();
    for i in 0..3 {
        assert!(e[i].abs() < 1e-9, "{}: {}", fs[i].name, e[i]);
    }
    assert!(e[3] > 0.5, "h: {}", e[3]); // a higher CG moves more load downhill
    assert!(e[4].abs() > 0.05, "m_s: {}", e[4]);
}
