//! The vehicle and its simulation (MODEL.md 3, 5): statics, symmetry, exactness,
//! lift-off, step halving and modes, each against an independent prediction.

use roadwear::damage;
use roadwear::road::{Profile, Track};
use roadwear::sim::{Dynamics, RunConfig, Simulator, simulate};
use roadwear::vehicle::{Model, VehicleParams};
use roadwear::{Error, G_M_S2};

const GOLDEN_ROAD: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/data/golden/road_iri2_seed3.csv"
);

fn golden_road() -> Profile {
    let text = std::fs::read_to_string(GOLDEN_ROAD).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let track = |c: usize, name: &str| Track {
        name: name.into(),
        elevation_m: rows.iter().map(|r| r[c]).collect(),
    };
    Profile::new(0.0, 0.05, vec![track(1, "left"), track(2, "right")]).unwrap()
}

fn profile(left: Vec<f64>, right: Vec<f64>, dx: f64) -> Profile {
    Profile::dual(0.0, dx, left, right).unwrap()
}

fn scaled(p: &Profile, s: f64) -> Profile {
    let mut q = p.clone();
    for t in &mut q.tracks {
        for v in &mut t.elevation_m {
            *v *= s;
        }
    }
    q
}

fn run(
    p: &VehicleParams,
    crossfall: f64,
    speed: f64,
    road: &Profile,
    length: f64,
) -> roadwear::sim::Run {
    let cfg = RunConfig::new(road, p.wheelbase_m(), speed, 100.0, Some(length)).unwrap();
    simulate(p, crossfall, road, &cfg).unwrap()
}

#[test]
fn identical_tracks_at_zero_crossfall_give_identical_sides() {
    // Mirror symmetry of the truck: nothing distinguishes left from right.
    let g = golden_road();
    let road = profile(g.left().to_vec(), g.left().to_vec(), g.dx_m);
    let r = run(&VehicleParams::default(), 0.0, 80.0, &road, 500.0);
    for k in 0..r.distance_m.len() {
        for (l, rt) in [(0, 1), (2, 3)] {
            let (a, b) = (r.force_n[l][k], r.force_n[rt][k]);
            assert!((a - b).abs() <= 1e-9 * a.abs(), "station {k}: {a} vs {b}");
        }
    }
}

#[test]
fn crossfall_sign_and_track_swap_mirror() {
    // Crossfall +c over (L, R) is the mirror image of crossfall −c over (R, L).
    let g = golden_road();
    let swapped = profile(g.right().to_vec(), g.left().to_vec(), g.dx_m);
    let p = VehicleParams::default();
    let a = run(&p, 3.0, 100.0, &g, 400.0);
    let b = run(&p, -3.0, 100.0, &swapped, 400.0);
    for k in 0..a.distance_m.len() {
        for (l, r) in [(0, 1), (2, 3)] {
            assert!((a.force_n[l][k] - b.force_n[r][k]).abs() < 1e-8 * a.force_n[l][k]);
            assert!((a.force_n[r][k] - b.force_n[l][k]).abs() < 1e-8 * a.force_n[r][k]);
        }
    }
}

#[test]
fn flat_road_with_crossfall_stays_at_static_equilibrium() {
    let p = VehicleParams::default();
    let n = 4001;
    let road = profile(vec![0.0; n], vec![0.0; n], 0.05);
    for c in [0.0, 2.0, 5.0] {
        let r = run(&p, c, 80.0, &road, 150.0);
        for t in 0..4 {
            for &f in &r.force_n[t] {
                assert!(
                    (f - r.static_loads_n[t]).abs() < 1e-6,
                    "{c}%: {f} vs {}",
                    r.static_loads_n[t]
                );
            }
        }
    }
}

#[test]
fn static_load_split_matches_the_roll_moment_balance() {
    // Whole-vehicle moment about the road-level centre line (a virtual rigid roll of
    // every body): Σ_j T_j (P_jL − P_jR) = g sinΨ (m_s h + Σ m_j h2j)
    //                                     + m_s g cosΨ ((h − h1) θ_s + E_s),
    // the lateral gravity at the CG heights plus the sprung CG's lateral shift.
    // Vertical balance per axle: P_jL + P_jR = (m_s β_j + m_j) g cosΨ.
    for (c, e_s) in [(1.0, 0.0), (3.0, 0.0), (5.0, 0.0), (2.0, 0.05)] {
        let p = VehicleParams {
            e_s,
            ..VehicleParams::default()
        };
        let m = Model::new(&p, c).unwrap();
        let s = m.static_state().unwrap();
        let psi = (c / 100.0f64).atan();
        let (sn, cs) = psi.sin_cos();
        let h1 = p.h1_m();
        let l = s.tyre_loads_n;
        let lhs = p.t_f * (l[0] - l[1]) + p.t_r * (l[2] - l[3]);
        let rhs = G_M_S2 * sn * (p.m_s * p.h + p.m_uf * p.h2f + p.m_ur * p.h2r)
            + p.m_s * G_M_S2 * cs * ((p.h - h1) * s.q[m.unit_coord(0, "th").unwrap()] + e_s);
        assert!((lhs - rhs).abs() < 1e-6 * rhs.abs(), "{c}%: {lhs} vs {rhs}");
        let w = p.wheelbase_m();
        let front = (p.m_s * p.b / w + p.m_uf) * G_M_S2 * cs;
        let rear = (p.m_s * p.a / w + p.m_ur) * G_M_S2 * cs;
        assert!((l[0] + l[1] - front).abs() < 1e-6 && (l[2] + l[3] - rear).abs() < 1e-6);
        // The load moves to the low (left) side.
        assert!(l[0] > l[1] && l[2] > l[3]);
    }
}

#[test]
fn linear_system_equals_the_element_derivative() {
    // A, B_r, B_rd, g (assembled as matrices) against the element-by-element
    // derivative with every tyre in contact, for an arbitrary state.
    let m = Model::new(
        &VehicleParams {
            c_tf: 500.0,
            c_tr: 800.0,
            ..Default::default()
        },
        2.0,
    )
    .unwrap();
    let sim = Simulator::new(&m, 80.0, 0.05).unwrap();
    let ls = sim.dynamics.linear_system();
    let (a, br, brd, g) = (ls.a, ls.br, ls.brd, ls.g);
    let nx = sim.nx();
    let mut x = sim.initial_state();
    for (i, v) in x.iter_mut().enumerate() {
        *v += 1e-3 * ((i as f64) * 0.7).sin();
    }
    let r = [0.004, -0.003, 0.002, 0.001];
    let rd = [0.05, -0.02, 0.01, 0.03];
    let d = sim.dynamics.derivative(&x, &r, &rd);
    for i in 0..nx {
        let mut lin = g[i];
        for j in 0..nx {
            lin += a[(i, j)] * x[j];
        }
        for k in 0..4 {
            lin += br[(i, k)] * r[k] + brd[(i, k)] * rd[k];
        }
        assert!(
            (lin - d[i]).abs() < 1e-9 * (1.0 + d[i].abs()),
            "row {i}: {lin} vs {}",
            d[i]
        );
    }
}

#[test]
fn exact_discretization_agrees_with_a_converged_rk4_solution() {
    // Short road, no lift-off: the exact (matrix-exponential) in-contact step against
    // classical RK4 with 64 substeps per sample (error ~ (h/64)⁴, far below 1e-6).
    let g = golden_road();
    let short = profile(
        g.left()[..3000].to_vec(),
        g.right()[..3000].to_vec(),
        g.dx_m,
    );
    let p = VehicleParams {
        c_tf: 300.0,
        c_tr: 300.0,
        ..Default::default()
    };
    let m = Model::new(&p, 2.0).unwrap();
    let sim = Simulator::new(&m, 80.0, 0.05).unwrap();
    let w = p.wheelbase_m();
    let road_at = |k: usize| {
        let i = k;
        let f = i + (w / 0.05).round() as usize;
        [
            short.left()[f],
            short.right()[f],
            short.left()[i],
            short.right()[i],
        ]
    };
    let steps = 2900;
    let mut exact: Vec<Vec<f64>> = Vec::new();
    let lift = sim
        .integrate_into(
            &sim.initial_state(),
            &[0.0; 4],
            steps,
            |k, out| out.copy_from_slice(&road_at(k)),
            |f| exact.push(f.to_vec()),
        )
        .unwrap();
    assert_eq!(lift, 0);
    let h = sim.discrete.h_s;
    let mut x = sim.initial_state();
    let mut max_rel: f64 = 0.0;
    for k in 0..steps {
        let (r0, r1) = (road_at(k), road_at(k + 1));
        let sub = 64;
        for s in 0..sub {
            let a = s as f64 / sub as f64;
            let b = (s + 1) as f64 / sub as f64;
            let ra: [f64; 4] = std::array::from_fn(|i| r0[i] + a * (r1[i] - r0[i]));
            let rb: [f64; 4] = std::array::from_fn(|i| r0[i] + b * (r1[i] - r0[i]));
            x = sim.dynamics.rk4_step(&x, &ra, &rb, h / sub as f64);
        }
        let rd: [f64; 4] = std::array::from_fn(|i| (r1[i] - r0[i]) / h);
        let f: Vec<f64> = (0..4)
            .map(|t| {
                let (delta, lin) = sim.dynamics.tyre_linear(t, &x, &r1, &rd);
                Dynamics::tyre_law(delta, lin)
            })
            .collect();
        for t in 0..4 {
            let dynamic = (f[t] - sim.statics.tyre_loads_n[t]).abs().max(100.0);
            max_rel = max_rel.max((f[t] - exact[k + 1][t]).abs() / dynamic);
        }
    }
    assert!(
        max_rel < 1e-6,
        "max relative difference of the dynamic force {max_rel:e}"
    );
}

#[test]
fn a_large_bump_lifts_a_wheel_and_forces_stay_non_negative() {
    // A 0.12 m, 1.5 m long cosine bump under the left track at 100 km/h: the front
    // left tyre is thrown off the road (its unsprung mass cannot follow the far side).
    let n = 14_000;
    let dx = 0.05;
    let mut left = vec![0.0; n];
    for (i, v) in left.iter_mut().enumerate() {
        let x = i as f64 * dx - 150.0;
        if (0.0..1.5).contains(&x) {
            *v = 0.06 * (1.0 - (2.0 * std::f64::consts::PI * x / 1.5).cos());
        }
    }
    let road = profile(left, vec![0.0; n], dx);
    let p = VehicleParams::default();
    let r = run(&p, 2.0, 100.0, &road, 580.0);
    assert!(
        r.liftoff_steps > 0 && r.liftoff_stations > 0,
        "no lift-off detected"
    );
    for t in 0..4 {
        assert!(r.force_n[t].iter().all(|&f| f >= 0.0));
    }
    let zero = r.force_n[0].iter().filter(|&&f| f == 0.0).count();
    assert!(zero > 0);
    // 500 m (18 s, many roll periods) after the bump the run settles back to the static loads.
    let last = r.distance_m.len() - 1;
    assert!((r.force_n[0][last] - r.static_loads_n[0]).abs() < 0.01 * r.static_loads_n[0]);
}

fn p95s(r: &roadwear::sim::Run, zero: &[f64]) -> (f64, f64) {
    let c = damage::criteria(r, zero, 4.0).unwrap();
    (c.p95_left, c.p95_right)
}

#[test]
fn halving_the_step_changes_every_p95_by_less_than_a_tenth_of_a_percent() {
    // MODEL.md 5: same road, same stations, half the integration step. Checked on the
    // golden road (no lift-off) and on it scaled to IRI 10 at 120 km/h and 5 % (lift-off).
    let g = golden_road();
    let p = VehicleParams::default();
    let zero = Model::zero_crossfall_loads_n(&p).unwrap();
    for (scale, speed, c) in [(1.0, 80.0, 2.0), (5.0, 120.0, 5.0), (5.0, 40.0, 0.0)] {
        let road = scaled(&g, scale);
        let cfg = RunConfig::new(&road, p.wheelbase_m(), speed, 100.0, Some(1000.0)).unwrap();
        let m = Model::new(&p, c).unwrap();
        let full = Simulator::new(&m, speed, 0.05)
            .unwrap()
            .run(&road, cfg.section_m, 0.05)
            .unwrap();
        let half = Simulator::new(&m, speed, 0.025)
            .unwrap()
            .run(&road, cfg.section_m, 0.05)
            .unwrap();
        let (a, b) = (p95s(&full, &zero), p95s(&half, &zero));
        for (x, y) in [(a.0, b.0), (a.1, b.1)] {
            assert!(
                ((x - y) / y).abs() < 1e-3,
                "scale {scale} {speed} km/h {c}%: {x} vs {y}"
            );
        }
    }
}

#[test]
fn modes_agree_with_an_unsymmetric_eigen_solve() {
    // Ours: Cholesky-reduced symmetric eigenproblem. Independent: the eigenvalues of
    // M⁻¹K by nalgebra's real Schur decomposition (an unsymmetric algorithm).
    for c in [0.0, 4.0] {
        let m = Model::new(&VehicleParams::default(), c).unwrap();
        let modes = m.modes().unwrap();
        let a = m.mass.clone().try_inverse().unwrap() * m.contact_stiffness();
        let mut hz: Vec<f64> = a
            .complex_eigenvalues()
            .iter()
            .map(|l| l.re.max(0.0).sqrt() / (2.0 * std::f64::consts::PI))
            .filter(|&f| f > 1e-3)
            .collect();
        hz.sort_by(f64::total_cmp);
        assert_eq!(hz.len(), modes.len());
        for (m, f) in modes.iter().zip(&hz) {
            assert!(
                (m.frequency_hz - f).abs() < 1e-6 * f,
                "{}: {} vs {f}",
                m.name,
                m.frequency_hz
            );
            assert!(m.damping_ratio > 0.0 && m.damping_ratio < 1.0);
        }
    }
}

#[test]
fn bump_axle_hop_frequency_is_near_the_quarter_car_estimate() {
    // A rough independent estimate: front axle hop ≈ sqrt((2k_t + 2k_f)/m_uf)/2π.
    let p = VehicleParams::default();
    let m = Model::new(&p, 0.0).unwrap();
    let hop = m
        .modes()
        .unwrap()
        .into_iter()
        .find(|m| m.name == "front_axle_hop")
        .unwrap();
    let est = ((2.0 * p.k_tf + 2.0 * p.k_f) / p.m_uf).sqrt() / (2.0 * std::f64::consts::PI);
    assert!(
        (hop.frequency_hz - est).abs() < 0.05 * est,
        "{} vs {est}",
        hop.frequency_hz
    );
}

#[test]
fn unstable_and_invalid_vehicles_are_refused() {
    let soft = VehicleParams {
        k_f: 20_000.0,
        k_r: 20_000.0,
        ..Default::default()
    };
    assert!(matches!(
        Model::new(&soft, 0.0),
        Err(Error::UnstableRoll { .. })
    ));
    let neg = VehicleParams {
        m_s: -1.0,
        ..Default::default()
    };
    assert!(
        matches!(Model::new(&neg, 0.0), Err(Error::InvalidParameter { name, .. }) if name == "m_s")
    );
    let nan = VehicleParams {
        c_r: f64::NAN,
        ..Default::default()
    };
    assert!(Model::new(&nan, 0.0).is_err());
    assert!(Model::new(&VehicleParams::default(), 25.0).is_err());
    let m = Model::new(&VehicleParams::default(), 0.0).unwrap();
    assert!(Simulator::new(&m, 0.0, 0.05).is_err());
    assert!(Simulator::new(&m, -10.0, 0.05).is_err());
}

#[test]
fn a_wheelbase_off_the_sample_grid_matches_a_fine_grid_run() {
    // W = 3.53 m is 70.6 samples of 0.05 m: the front axle reads the road between
    // samples and its station forces are interpolated in time. Reference: the same
    // road resampled at 0.005 m (exact: the road is linear between samples), where
    // W is a whole number of samples, integrated with a step ten times smaller.
    let g = golden_road();
    let p = VehicleParams {
        a: 1.98,
        ..Default::default()
    };
    let zero = Model::zero_crossfall_loads_n(&p).unwrap();
    let m = Model::new(&p, 2.0).unwrap();
    let section = (100.0, 600.0);
    let coarse = Simulator::new(&m, 80.0, 0.05)
        .unwrap()
        .run(&g, section, 0.05)
        .unwrap();
    let fine_road = {
        let k = 10;
        let resample = |t: &[f64]| -> Vec<f64> {
            (0..(t.len() - 1) * k + 1)
                .map(|i| {
                    let (j, f) = (i / k, (i % k) as f64 / k as f64);
                    if f == 0.0 {
                        t[j]
                    } else {
                        t[j] + f * (t[j + 1] - t[j])
                    }
                })
                .collect()
        };
        profile(resample(g.left()), resample(g.right()), 0.005)
    };
    let fine = Simulator::new(&m, 80.0, 0.005)
        .unwrap()
        .run(&fine_road, section, 0.05)
        .unwrap();
    assert_eq!(coarse.distance_m.len(), fine.distance_m.len());
    let (a, b) = (p95s(&coarse, &zero), p95s(&fine, &zero));
    for (x, y) in [(a.0, b.0), (a.1, b.1)] {
        assert!(((x - y) / y).abs() < 1e-3, "{x} vs {y}");
    }
}

#[test]
fn a_profile_that_does_not_start_at_zero_gives_the_same_forces() {
    // Distances are in the profile's own frame: shifting the origin shifts the stations only.
    let g = golden_road();
    let mut shifted = g.clone();
    shifted.start_m = 5_000.0;
    let p = VehicleParams::default();
    let a = run(&p, 2.0, 80.0, &g, 300.0);
    let b = run(&p, 2.0, 80.0, &shifted, 300.0);
    assert!((b.distance_m[0] - 5_100.0).abs() < 1e-9);
    for t in 0..4 {
        for k in 0..a.distance_m.len() {
            assert!((a.force_n[t][k] - b.force_n[t][k]).abs() < 1e-6);
        }
    }
}

#[test]
fn airborne_steps_taken_exactly_match_rk4_substeps() {
    // Steps with the same tyres off the ground are the exact step of the vehicle
    // without them (MODEL.md 5's law: their force is zero); the RK4 substeps of
    // the same steps (32, error ~(ωh/32)⁴) must agree to rounding. A very rough
    // road at speed, the paper's truck and a 6x4 with duals (no friction: linear),
    // at a spacing that puts its axles on the samples (no kinks inside steps).
    let road = roadwear::road::iso8608::generate(&roadwear::road::iso8608::RoadSpec {
        roughness: roadwear::road::iso8608::Roughness::Iri(14.0),
        length_m: 500.0,
        dx_m: 0.025,
        seed: 5,
        ..Default::default()
    })
    .unwrap();
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../vehicles/rigid-6x4.toml");
    let mut six: roadwear::vehicle::Vehicle =
        toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    for a in &mut six.units[0].axles {
        a.friction_n = 0.0;
    }
    let paper = roadwear::vehicle::Vehicle::default();
    // Damped tyres take no airborne steps (their force can vanish mid-step while
    // the deflection stays positive): the substeps, bit for bit.
    let mut damped = paper.clone();
    for a in &mut damped.units[0].axles {
        a.tyre_damping_n_s_per_m = 2000.0;
    }
    for (v, airborne) in [(paper, true), (damped, false), (six, true)] {
        let m = Model::new(&v, 3.0).unwrap();
        let cfg = RunConfig::new(&road, v.length_m(), 120.0, 100.0, Some(400.0)).unwrap();
        let exact = Simulator::new(&m, 120.0, cfg.step_m).unwrap();
        let mut rk4 = exact.clone();
        rk4.airborne_exact = false;
        let a = exact.run(&road, cfg.section_m, cfg.station_dx_m).unwrap();
        let b = rk4.run(&road, cfg.section_m, cfg.station_dx_m).unwrap();
        assert!(a.liftoff_steps > 100, "{} lift-off steps", a.liftoff_steps);
        assert_eq!(exact.airborne_sets() > 0, airborne, "airborne steps taken");
        if !airborne {
            assert_eq!(a.force_n, b.force_n);
        }
        assert_eq!(a.liftoff_steps, b.liftoff_steps);
        assert_eq!(a.liftoff_stations, b.liftoff_stations);
        for (w, (fa, fb)) in a.force_n.iter().zip(&b.force_n).enumerate() {
            let scale = a.static_loads_n[w];
            for (k, (x, y)) in fa.iter().zip(fb).enumerate() {
                assert!(
                    (x - y).abs() <= 1e-8 * scale,
                    "wheel {w} station {k}: {x} vs {y}"
                );
            }
        }
    }
}
