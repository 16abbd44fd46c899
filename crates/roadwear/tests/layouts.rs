//! Vehicles of any layout (MODEL.md 6): the assembly against an independent
//! derivation from the energies, statics per unit with the coupling force, load
//! sharing, symmetry, a flat road, the paper's truck as one layout, friction and
//! the step-halving rule with friction, duals and lift-off together.

use roadwear::damage;
use roadwear::road::Profile;
use roadwear::road::iso8608::{RoadSpec, Roughness, generate};
use roadwear::sim::{RunConfig, Simulator, simulate};
use roadwear::vehicle::{Model, Vehicle, VehicleParams};
use roadwear::{G_M_S2, Scenario, evaluate};

fn small_semi() -> Vehicle {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/vehicles/small_semi.toml"
    ))
    .unwrap();
    toml::from_str(&text).unwrap()
}

/// The semi with linear suspensions (no friction, symmetric dampers).
fn linear_semi() -> Vehicle {
    let mut v = small_semi();
    for u in &mut v.units {
        for a in &mut u.axles {
            a.friction_n = 0.0;
            if a.damping_n_s_per_m.is_none() {
                a.damping_n_s_per_m = Some(9000.0);
                a.damping_extension_n_s_per_m = None;
                a.damping_compression_n_s_per_m = None;
            }
        }
    }
    v
}

/// The full coordinates of MODEL.md 6.2 for reduced coordinates `q` (by the model's
/// coordinate names), written out from the constraint equations, not from `T`.
struct Full {
    /// Per unit `[z, θ, φ, y]`.
    unit: Vec<[f64; 4]>,
    /// Per axle `[z, θ]`.
    axle: Vec<[f64; 2]>,
}

fn full(v: &Vehicle, m: &Model, q: &[f64]) -> Full {
    let get = |name: String| q[m.coords.iter().position(|c| *c == name).unwrap()];
    let units = v.unit_names();
    let mut unit: Vec<[f64; 4]> = Vec::new();
    for (u, name) in units.iter().enumerate() {
        let th = get(format!("th_{name}"));
        let phi = get(format!("phi_{name}"));
        if u == 0 {
            unit.push([get(format!("z_{name}")), th, phi, get(format!("y_{name}"))]);
        } else {
            let c = &v.couplings[u - 1];
            let (pu, this) = (&v.units[u - 1], &v.units[u]);
            let [z0, th0, phi0, y0] = unit[u - 1];
            // z_u − x_cf φ_u = z_{u+1} − x_cb φ_{u+1}
            let z = z0 - c.front_x_m * phi0 + c.rear_x_m * phi;
            // y_u + (h_c − h1_u − s_u x_cf) θ_u = y_{u+1} + (h_c − h1_{u+1} − s_{u+1} x_cb) θ_{u+1}
            let y = y0
                + (c.height_m - pu.roll_axis_height_m - pu.roll_axis_slope * c.front_x_m) * th0
                - (c.height_m - this.roll_axis_height_m - this.roll_axis_slope * c.rear_x_m) * th;
            unit.push([z, th, phi, y]);
        }
    }
    let axle = v
        .axle_names()
        .iter()
        .map(|a| [get(format!("z_{a}")), get(format!("th_{a}"))])
        .collect();
    Full { unit, axle }
}

/// Kinetic energy (MODEL.md 3.4 per body, 6.2's kinematics) for velocities `qd`.
fn kinetic(v: &Vehicle, m: &Model, qd: &[f64]) -> f64 {
    let f = full(v, m, qd);
    let mut t = 0.0;
    for (u, unit) in v.units.iter().enumerate() {
        let [z, th, phi, y] = f.unit[u];
        let dh = unit.cg_height_m - unit.roll_axis_height_m;
        t += 0.5 * unit.mass_kg * z * z;
        t += 0.5 * unit.mass_kg * (y + dh * th).powi(2);
        t += 0.5 * unit.roll_inertia_kg_m2 * th * th;
        t += 0.5 * (unit.pitch_inertia_kg_m2 + unit.mass_kg * dh * dh) * phi * phi;
    }
    for (j, a) in v.axles().iter().enumerate() {
        let unit = &v.units[a.unit];
        let ax = a.axle;
        let [_, th_u, _, y_u] = f.unit[a.unit];
        let [z, th] = f.axle[j];
        let y_rc = y_u
            + (ax.roll_centre_height_m - unit.roll_axis_height_m - unit.roll_axis_slope * ax.x_m)
                * th_u;
        let y_cg = y_rc - (ax.roll_centre_height_m - ax.cg_height_m) * th;
        t += 0.5 * ax.mass_kg * (z * z + y_cg * y_cg) + 0.5 * ax.roll_inertia_kg_m2 * th * th;
    }
    t
}

/// Suspension extension of axle `j` on `side` (0 left, 1 right), MODEL.md 3.3 / 6.2.
fn extension(v: &Vehicle, f: &Full, j: usize, side: usize) -> f64 {
    let a = v.axles()[j];
    let s = a.axle.half_spring_track_m * if side == 0 { -1.0 } else { 1.0 };
    let [zu, thu, phiu, _] = f.unit[a.unit];
    let [z, th] = f.axle[j];
    (zu + s * thu - a.axle.x_m * phiu) - (z + s * th)
}

/// Elastic potential with every tyre on a flat road, plus the overturning terms.
fn potential(v: &Vehicle, m: &Model, q: &[f64], crossfall_pct: f64) -> f64 {
    let f = full(v, m, q);
    let cos_psi = (crossfall_pct / 100.0).atan().cos();
    let refs = v.axles();
    let mut e = 0.0;
    for (u, unit) in v.units.iter().enumerate() {
        let th = f.unit[u][1];
        let dh = unit.cg_height_m - unit.roll_axis_height_m;
        e -= 0.5 * unit.mass_kg * G_M_S2 * cos_psi * dh * th * th;
    }
    let mut grouped: Vec<String> = Vec::new();
    for (j, a) in refs.iter().enumerate() {
        let ax = a.axle;
        let [z, th] = f.axle[j];
        let th_u = f.unit[a.unit][1];
        e += 0.5 * ax.anti_roll_n_m_per_rad * (th_u - th).powi(2);
        for side in 0..2 {
            let sign = if side == 0 { -1.0 } else { 1.0 };
            for o in ax.tyre_offsets_m() {
                e += 0.5 * ax.tyre_stiffness_n_per_m * (z + sign * o * th).powi(2);
            }
        }
        let g = &ax.load_sharing_group;
        if g.is_empty() {
            for side in 0..2 {
                e += 0.5 * ax.spring_n_per_m * extension(v, &f, j, side).powi(2);
            }
        } else if !grouped.contains(g) {
            grouped.push(g.clone());
            let members: Vec<usize> = (0..refs.len())
                .filter(|&k| refs[k].unit == a.unit && &refs[k].axle.load_sharing_group == g)
                .collect();
            let n = members.len() as f64;
            for side in 0..2 {
                let mean = members
                    .iter()
                    .map(|&k| extension(v, &f, k, side))
                    .sum::<f64>()
                    / n;
                e += 0.5 * n * ax.spring_n_per_m * mean * mean;
            }
        }
    }
    for (c, coupling) in v.couplings.iter().enumerate() {
        e += 0.5 * coupling.roll_stiffness_n_m_per_rad * (f.unit[c][1] - f.unit[c + 1][1]).powi(2);
    }
    e
}

/// The matrix of a quadratic form `w` by polarization: `w(eᵢ + eⱼ) − w(eᵢ) − w(eⱼ)`.
fn polarize(n: usize, w: impl Fn(&[f64]) -> f64) -> Vec<Vec<f64>> {
    let unit = |i: usize, j: Option<usize>| {
        let mut q = vec![0.0; n];
        q[i] += 1.0;
        if let Some(j) = j {
            q[j] += 1.0;
        }
        q
    };
    (0..n)
        .map(|i| {
            (0..n)
                .map(|j| {
                    if i == j {
                        2.0 * w(&unit(i, None))
                    } else {
                        w(&unit(i, Some(j))) - w(&unit(i, None)) - w(&unit(j, None))
                    }
                })
                .collect()
        })
        .collect()
}

#[test]
fn mass_and_stiffness_agree_with_an_independent_derivation_from_the_energies() {
    // MODEL.md 6.2: M and K from the kinetic and potential energies of every body and
    // element, in full coordinates written out from the constraints, against the
    // assembly (rows through T), for a tractor–semitrailer with a coupling, a
    // load-sharing pair, duals, inclined roll axes and an eccentric CG.
    let v = small_semi();
    for c in [0.0, 3.0] {
        let m = Model::new(&v, c).unwrap();
        let n = m.n_coords();
        let mass = polarize(n, |qd| kinetic(&v, &m, qd));
        let stiff = polarize(n, |q| potential(&v, &m, q, c));
        let k = m.contact_stiffness();
        let scale_m = m.mass.amax();
        let scale_k = k.amax();
        for i in 0..n {
            for j in 0..n {
                assert!(
                    (mass[i][j] - m.mass[(i, j)]).abs() <= 1e-9 * scale_m,
                    "M[{},{}]: {} vs {}",
                    m.coords[i],
                    m.coords[j],
                    mass[i][j],
                    m.mass[(i, j)]
                );
                assert!(
                    (stiff[i][j] - k[(i, j)]).abs() <= 1e-9 * scale_k,
                    "K[{},{}] at {c} %: {} vs {}",
                    m.coords[i],
                    m.coords[j],
                    stiff[i][j],
                    k[(i, j)]
                );
            }
        }
    }
}

#[test]
fn each_unit_balances_vertically_and_in_pitch_with_the_coupling_force() {
    // MODEL.md 6.4: the static solve. Per unit, the spring forces, its weight and the
    // coupling force balance vertically and in pitch about its CG; the coupling force
    // found from the semitrailer's vertical balance must balance its pitch and the
    // tractor's vertical and pitch equations too. Load sharing: equal drive loads.
    let v = linear_semi();
    let c = 0.0;
    let m = Model::new(&v, c).unwrap();
    let s = m.static_state().unwrap();
    let f = full(&v, &m, &s.q);
    let refs = v.axles();
    // Spring force on the unit (up) per axle, both sides: −k·e, or −k·ē in a group.
    let spring_up = |j: usize| -> f64 {
        let ax = refs[j].axle;
        let g = &ax.load_sharing_group;
        (0..2)
            .map(|side| {
                let e = if g.is_empty() {
                    extension(&v, &f, j, side)
                } else {
                    let members: Vec<usize> = (0..refs.len())
                        .filter(|&k| &refs[k].axle.load_sharing_group == g)
                        .collect();
                    members
                        .iter()
                        .map(|&k| extension(&v, &f, k, side))
                        .sum::<f64>()
                        / members.len() as f64
                };
                -ax.spring_n_per_m * e
            })
            .sum()
    };
    let weight = |u: usize| v.units[u].mass_kg * G_M_S2;
    let unit_of: Vec<usize> = refs.iter().map(|a| a.unit).collect();
    let on = |u: usize| -> Vec<usize> { (0..unit_of.len()).filter(|&j| unit_of[j] == u).collect() };
    let cp = &v.couplings[0];
    // Semitrailer: Σ F + F_c − W = 0 → F_c; pitch about its CG: Σ F·(−x) + F_c·(−x_cb) = 0.
    let springs2: f64 = on(1).into_iter().map(spring_up).sum();
    let f_c = weight(1) - springs2;
    assert!(f_c > 0.0, "the kingpin carries load: {f_c}");
    let pitch2: f64 = on(1)
        .into_iter()
        .map(|j| -spring_up(j) * refs[j].axle.x_m)
        .sum::<f64>()
        - f_c * cp.rear_x_m;
    assert!(
        pitch2.abs() < 1e-6 * weight(1),
        "semitrailer pitch residual {pitch2}"
    );
    // Tractor: the kingpin pushes down on the fifth wheel.
    let springs1: f64 = on(0).into_iter().map(spring_up).sum();
    assert!((springs1 - f_c - weight(0)).abs() < 1e-6 * weight(0));
    let pitch1: f64 = on(0)
        .into_iter()
        .map(|j| -spring_up(j) * refs[j].axle.x_m)
        .sum::<f64>()
        + f_c * cp.front_x_m;
    assert!(
        pitch1.abs() < 1e-6 * weight(0),
        "tractor pitch residual {pitch1}"
    );
    // Per axle: its tyres carry its springs and its weight.
    let axle_loads = m.axle_loads_n(&s.wheel_loads_n);
    for (j, a) in refs.iter().enumerate() {
        let expect = spring_up(j) + a.axle.mass_kg * G_M_S2;
        assert!((axle_loads[j] - expect).abs() < 1e-6 * expect, "axle {j}");
    }
    // The load-sharing drive tandem: equal geometry is not needed, equal springs are.
    let (d1, d2) = (
        axle_loads[1] - refs[1].axle.mass_kg * G_M_S2,
        axle_loads[2] - refs[2].axle.mass_kg * G_M_S2,
    );
    assert!(
        (d1 - d2).abs() < 1e-6 * d1,
        "drive springs carry {d1} and {d2}"
    );
}

#[test]
fn the_whole_vehicle_balances_normal_and_lateral_loads_at_3_pct() {
    // Σ tyre loads = Σ m·g·cosΨ, and the free lateral coordinate has no residual force:
    // the static lateral tyre forces −P0⁰·sinΨ exactly balance the lateral gravity.
    let v = small_semi();
    let c = 3.0;
    let m = Model::new(&v, c).unwrap();
    let s = m.static_state().unwrap();
    let cos_psi = (c / 100.0f64).atan().cos();
    let total: f64 = v.units.iter().map(|u| u.mass_kg).sum::<f64>()
        + v.axles().iter().map(|a| a.axle.mass_kg).sum::<f64>();
    let loads: f64 = s.tyre_loads_n.iter().sum();
    assert!((loads - total * G_M_S2 * cos_psi).abs() < 1e-6 * loads);
    let q = nalgebra::DVector::from_column_slice(&s.q);
    let residual = &m.constant_force - m.contact_stiffness() * q;
    assert!(
        residual[m.y1].abs() < 1e-6 * loads,
        "lateral residual {}",
        residual[m.y1]
    );
    // The left (downhill) wheels carry more on a road falling to the left.
    let left: f64 = s.wheel_loads_n.iter().step_by(2).sum();
    assert!(left > 0.5 * loads);
}

fn flat(n: usize, dx: f64) -> Profile {
    Profile::dual(0.0, dx, vec![0.0; n], vec![0.0; n]).unwrap()
}

#[test]
fn a_flat_road_keeps_every_vehicle_at_its_static_loads() {
    // Friction and asymmetric dampers included: at rest they carry nothing, and
    // nothing moves the vehicle on a flat road (to 1e-6 N), level or on 3 %.
    let road = flat(6001, 0.05);
    for v in [small_semi(), Vehicle::default()] {
        for c in [0.0, 3.0] {
            let cfg = RunConfig::new(&road, v.length_m(), 80.0, 20.0, None).unwrap();
            let run = simulate(&v, c, &road, &cfg).unwrap();
            for (w, f) in run.force_n.iter().enumerate() {
                let s = run.static_loads_n[w];
                let worst = f.iter().map(|x| (x - s).abs()).fold(0.0, f64::max);
                assert!(worst < 1e-6, "{} {c} %: wheel {w} moved {worst} N", v.name);
            }
        }
    }
}

#[test]
fn a_symmetric_vehicle_on_identical_tracks_loads_both_sides_equally() {
    let mut v = small_semi();
    v.units[0].lateral_offset_m = 0.0;
    let g = generate(&RoadSpec {
        roughness: Roughness::Iri(3.0),
        seed: 5,
        ..Default::default()
    })
    .unwrap();
    let same = Profile::dual(0.0, g.dx_m, g.left().to_vec(), g.left().to_vec()).unwrap();
    let cfg = RunConfig::new(&same, v.length_m(), 80.0, 100.0, Some(500.0)).unwrap();
    let run = simulate(&v, 0.0, &same, &cfg).unwrap();
    for j in 0..run.n_axles() {
        let (l, r) = (&run.force_n[2 * j], &run.force_n[2 * j + 1]);
        let s = run.static_loads_n[2 * j];
        for k in 0..l.len() {
            assert!(
                (l[k] - r[k]).abs() < 1e-6 * s,
                "axle {j} station {k}: {} vs {}",
                l[k],
                r[k]
            );
        }
    }
}

#[test]
fn the_papers_flat_form_is_one_layout_of_the_general_model() {
    // Sections 3–5 as the special case of section 6: the flat Table 3-1 truck and its
    // units-form twin written out field by field give identical forces.
    let p = VehicleParams::default();
    let twin = Vehicle::from(&p);
    assert_eq!(twin.units.len(), 1);
    assert_eq!(twin.axle_names(), ["front", "rear"]);
    assert!((twin.length_m() - p.wheelbase_m()).abs() < 1e-15);
    let w = p.wheelbase_m();
    assert!((twin.units[0].roll_axis_height_m - (p.b * p.h1f + p.a * p.h1r) / w).abs() < 1e-15);
    let road = generate(&RoadSpec {
        roughness: Roughness::Iri(4.0),
        seed: 2,
        ..Default::default()
    })
    .unwrap();
    let s = Scenario {
        crossfall_pct: 3.0,
        ..Default::default()
    };
    let a = evaluate(&p, &road, &s).unwrap();
    let b = evaluate(&twin, &road, &s).unwrap();
    assert_eq!(a.run.force_n, b.run.force_n);
    assert_eq!(a.criteria, b.criteria);
    assert_eq!(
        b.run.wheel_names,
        ["front_left", "front_right", "rear_left", "rear_right"]
    );
}

/// p95s of a run of `v` on `road` at `speed`, crossfall `c`, integration step `step_m`.
fn p95s(v: &Vehicle, road: &Profile, speed: f64, c: f64, step_m: f64) -> (f64, f64, usize) {
    let m = Model::new(v, c).unwrap();
    let zero = Model::zero_crossfall_loads_n(v).unwrap();
    let cfg = RunConfig::new(road, v.length_m(), speed, 100.0, Some(1000.0)).unwrap();
    let run = Simulator::new(&m, speed, step_m)
        .unwrap()
        .run(road, cfg.section_m, cfg.station_dx_m)
        .unwrap();
    let c = damage::criteria(&run, &zero, 4.0).unwrap();
    (c.p95_left, c.p95_right, run.liftoff_steps)
}

#[test]
fn halving_the_step_with_friction_duals_and_liftoff_changes_every_p95_by_under_0_1_pct() {
    // MODEL.md 5 and 6.5: the same road and stations at half the integration step.
    // The semitrailer has friction on its drive tandem, duals, an asymmetric damper;
    // the rough road at 110 km/h lifts wheels off.
    let v = small_semi();
    let road = generate(&RoadSpec {
        roughness: Roughness::Iri(9.0),
        seed: 11,
        ..Default::default()
    })
    .unwrap();
    let (l1, r1, lift) = p95s(&v, &road, 110.0, 3.0, 0.05);
    let (l2, r2, _) = p95s(&v, &road, 110.0, 3.0, 0.025);
    assert!(lift > 0, "this case must lift a wheel off");
    for (a, b) in [(l1, l2), (r1, r2)] {
        assert!(((a - b) / b).abs() < 1e-3, "{a} vs {b}");
    }
}

#[test]
fn leaf_friction_raises_the_dynamic_load_coefficient() {
    // OECD DIVINE: steel (leaf) suspensions, whose Coulomb friction locks them on
    // smooth roads, are less road-friendly than the same suspension without friction.
    // Drive tandem friction a quarter of its static spring load per side, against
    // friction 0 with the same viscous dampers, on an IRI 2 road at 80 km/h. (With a
    // small friction the same model shows friction as extra damping, lowering the DLC:
    // the lock-up needs friction above the dynamic spring force; `explore` in git
    // history has the sweep.)
    let without = {
        let mut v = small_semi();
        for a in &mut v.units[0].axles {
            a.friction_n = 0.0;
        }
        v
    };
    let m = Model::new(&without, 0.0).unwrap();
    let loads = m.axle_loads_n(&m.static_state().unwrap().wheel_loads_n);
    let mut with = without.clone();
    for (a, load) in with.units[0].axles.iter_mut().zip(&loads).skip(1) {
        let spring_per_side = 0.5 * (load - a.mass_kg * G_M_S2);
        a.friction_n = 0.25 * spring_per_side;
    }
    let road = generate(&RoadSpec {
        roughness: Roughness::Iri(2.0),
        seed: 3,
        ..Default::default()
    })
    .unwrap();
    let s = Scenario::default();
    let a = evaluate(&with, &road, &s).unwrap();
    let b = evaluate(&without, &road, &s).unwrap();
    // Wheels 2..6: drive1 and drive2, left and right.
    for w in 2..6 {
        assert!(
            a.criteria.dlc[w] > b.criteria.dlc[w],
            "wheel {}: {} with friction vs {} without",
            a.run.wheel_names[w],
            a.criteria.dlc[w],
            b.criteria.dlc[w]
        );
    }
}

#[test]
fn a_single_axle_unit_without_a_coupling_is_refused_as_a_mechanism() {
    let mut v = Vehicle::default();
    v.units[0].axles.pop();
    let e = Model::new(&v, 0.0).unwrap_err().to_string();
    assert!(
        e.contains("units[0].axles") && e.contains("two supports"),
        "{e}"
    );
}

/// A tractor on its steer axle and a semitrailer on one axle: each unit has two
/// supports, but the coupling cannot hold both, so the pair is free to pitch. Its
/// stiffness factors to round-off pivots; it was taken for a vehicle (modes at
/// 0 Hz, plausible p95s in a sweep).
#[test]
fn a_combination_short_of_axles_is_refused_as_a_mechanism() {
    let mut v = linear_semi();
    for u in &mut v.units {
        u.axles.truncate(1);
        u.axles[0].load_sharing_group.clear();
    }
    let e = Model::new(&v, 0.0).unwrap_err().to_string();
    assert!(
        e.contains("`units`") && e.contains("at least 3 axles") && e.contains("mechanism"),
        "{e}"
    );
}

#[test]
fn each_wheel_reads_its_own_sides_track() {
    // A 10 mm, 0.5 m bump under the right track only (the tracks' own means move by
    // 1e-5 m, MODEL.md 7.1): before the first axle reaches it every wheel is at rest;
    // on it, the first axle's right wheel is loaded more than its left.
    let n = 8000;
    let mut right = vec![0.0; n];
    for (i, r) in right.iter_mut().enumerate() {
        let x = i as f64 * 0.05;
        if (250.0..250.5).contains(&x) {
            *r = 0.01;
        }
    }
    let road = Profile::dual(0.0, 0.05, vec![0.0; n], right).unwrap();
    let v = linear_semi();
    let cfg = RunConfig::new(&road, v.length_m(), 40.0, 100.0, None).unwrap();
    let run = simulate(&v, 0.0, &road, &cfg).unwrap();
    let at = |x: f64| run.distance_m.iter().position(|&d| d >= x).unwrap();
    let k = at(249.9);
    for w in 0..2 {
        let s = run.static_loads_n[w];
        assert!((run.force_n[w][k] - s).abs() < 1e-3 * s);
    }
    let k = at(250.25);
    assert!(run.force_n[1][k] > run.force_n[0][k] + 1000.0);
    // The last axle's right wheel (a dual pair) meets the bump too, D_last later.
    let last = run.n_axles() - 1;
    let k = at(250.25);
    assert!(run.force_n[2 * last + 1][k] > run.force_n[2 * last][k] + 1000.0);
}

/// A damper so stiff it locks its axle to the body (the paper truck's rear) (10⁹ N·s/m) is an overdamped
/// mode of rate `c/m` ≈ 10⁶/s that no natural frequency shows: the substeps of a
/// step with a tyre off the road count it too. They had not, and a run with
/// lift-off blew up "as if the road were too rough". At 10⁸ or 10⁹ (nearly locked
/// and locked) the p95s are close (within 10 %; 4 % here, a little lift-off).
#[test]
fn a_locking_damper_runs_through_lift_off() {
    let road = generate(&RoadSpec {
        roughness: Roughness::Iri(4.0),
        seed: 1,
        length_m: 600.0,
        ..Default::default()
    })
    .unwrap();
    let s = Scenario::default();
    let run = |c: f64| {
        let mut v = Vehicle::default();
        let a = &mut v.units[0].axles[1];
        a.damping_n_s_per_m = Some(c);
        a.damping_extension_n_s_per_m = None;
        a.damping_compression_n_s_per_m = None;
        evaluate(&v, &road, &s).unwrap()
    };
    let (a, b) = (run(1e8), run(1e9));
    assert!(a.run.liftoff_stations > 0 && b.run.liftoff_stations > 0);
    for (x, y) in [
        (a.criteria.p95_norm_left, b.criteria.p95_norm_left),
        (a.criteria.p95_norm_right, b.criteria.p95_norm_right),
    ] {
        assert!((x - y).abs() < 0.1 * x, "{x} vs {y}");
    }
}
