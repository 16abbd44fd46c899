//! The golden case of `shared/golden` (an independent numpy implementation of MODEL.md,
//! copied into `tests/data/golden`): default truck, 80 km/h, 2 % crossfall, IRI 2 road.

use roadwear::road::{Profile, Track};
use roadwear::sim::{RunConfig, simulate};
use roadwear::vehicle::{Model, VehicleParams};
use roadwear::{damage, road};

const DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/golden");

fn read_csv(name: &str) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(format!("{DIR}/{name}")).unwrap();
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect()
}

fn json(name: &str) -> serde_json_lite::Value {
    serde_json_lite::parse(&std::fs::read_to_string(format!("{DIR}/{name}")).unwrap())
}

/// A minimal JSON number lookup (the library has no JSON dependency).
mod serde_json_lite {
    pub struct Value(pub String);
    pub fn parse(s: &str) -> Value {
        Value(s.to_string())
    }
    impl Value {
        /// The first number after `"key":` following the path of keys.
        pub fn num(&self, path: &[&str]) -> f64 {
            let mut at = 0;
            for key in path {
                let pat = format!("\"{key}\"");
                at += self.0[at..]
                    .find(&pat)
                    .unwrap_or_else(|| panic!("no key {key}"))
                    + pat.len();
            }
            let rest = self.0[at..].trim_start_matches([':', ' ', '\n']);
            let end = rest.find([',', '\n', '}']).unwrap();
            rest[..end].trim().parse().unwrap()
        }
    }
}

fn golden_road() -> Profile {
    let rows = read_csv("road_iri2_seed3.csv");
    let dx = (rows[rows.len() - 1][0] - rows[0][0]) / (rows.len() - 1) as f64;
    let track = |c: usize, name: &str| Track {
        name: name.into(),
        elevation_m: rows.iter().map(|r| r[c]).collect(),
    };
    Profile::new(0.0, dx, vec![track(1, "left"), track(2, "right")]).unwrap()
}

#[test]
fn static_loads_match_golden_at_every_crossfall() {
    let g = json("static_and_modes.json");
    let p = VehicleParams::default();
    for c in 0..=5 {
        let s = Model::new(&p, c as f64).unwrap().static_state().unwrap();
        for (i, name) in ["front_left", "front_right", "rear_left", "rear_right"]
            .iter()
            .enumerate()
        {
            let expect = g.num(&["static_tyre_loads_n", &format!("{c}%"), name]);
            // README of shared/golden: static loads to 0.01 N.
            assert!(
                (s.tyre_loads_n[i] - expect).abs() < 0.01,
                "{c}% {name}: {} vs {expect}",
                s.tyre_loads_n[i]
            );
        }
    }
}

#[test]
fn static_state_and_modes_match_golden() {
    let g = json("static_and_modes.json");
    let p = VehicleParams::default();
    let m = Model::new(&p, 2.0).unwrap();
    let s = m.static_state().unwrap();
    // The golden's names against the model's coordinates (found by owner and motion:
    // the model numbers them in its own order).
    let at = |owner: Option<usize>, motion: &str| {
        (0..m.n_coords())
            .find(|&i| m.owner[i] == (0, owner) && m.coords[i].starts_with(&format!("{motion}_")))
            .unwrap()
    };
    for (i, name) in ["z_s", "th_s", "phi", "z_f", "th_f", "z_r", "th_r"]
        .iter()
        .enumerate()
    {
        let idx = [
            at(None, "z"),
            at(None, "th"),
            at(None, "phi"),
            at(Some(0), "z"),
            at(Some(0), "th"),
            at(Some(1), "z"),
            at(Some(1), "th"),
        ][i];
        let expect = g.num(&["static_state_at_2pct", name]);
        assert!(
            (s.q[idx] - expect).abs() < 1e-9 + 1e-7 * expect.abs(),
            "{name}: {} vs {expect}",
            s.q[idx]
        );
    }
    let modes = Model::new(&p, 0.0).unwrap().modes().unwrap();
    let golden_hz = [0.4468, 1.0295, 1.3702, 8.4203, 8.464, 9.2928, 9.6923];
    let names = [
        "roll",
        "pitch",
        "bounce",
        "rear_axle_roll",
        "rear_axle_hop",
        "front_axle_hop",
        "front_axle_roll",
    ];
    assert_eq!(modes.len(), 7);
    for ((m, hz), name) in modes.iter().zip(golden_hz).zip(names) {
        assert!(
            (m.frequency_hz - hz).abs() < 1e-4,
            "{}: {} vs {hz}",
            m.name,
            m.frequency_hz
        );
        assert_eq!(m.name, name);
    }
}

#[test]
fn station_forces_and_criteria_match_golden() {
    let road = golden_road();
    let golden = read_csv("forces_80kmh_2pct.csv");
    let p = VehicleParams::default();
    let cfg = RunConfig::new(&road, p.wheelbase_m(), 80.0, 100.0, Some(1000.0)).unwrap();
    let run = simulate(&p, 2.0, &road, &cfg).unwrap();
    assert_eq!(run.distance_m.len(), golden.len());
    // RMS relative difference of the station forces: README expects about 0.1 %.
    for t in 0..4 {
        let mut se = 0.0;
        let mut s2 = 0.0;
        for (k, row) in golden.iter().enumerate() {
            assert!((run.distance_m[k] - row[0]).abs() < 1e-6);
            se += (run.force_n[t][k] - row[t + 1]).powi(2);
            s2 += (row[t + 1] - run.static_loads_n[t]).powi(2);
        }
        let rel = (se / s2).sqrt();
        eprintln!("tyre {t}: RMS error of the dynamic part {rel:.2e}");
        assert!(rel < 2e-4, "tyre {t}: dynamic-part RMS error {rel}");
    }
    let zero = Model::zero_crossfall_loads_n(&p).unwrap();
    let c = damage::criteria(&run, &zero, 4.0).unwrap();
    let g = json("summary_80kmh_2pct.json");
    let close = |a: f64, b: f64, tol: f64, what: &str| {
        eprintln!("{what}: ours {a} golden {b} rel {:.2e}", (a - b) / b);
        assert!(((a - b) / b).abs() < tol, "{what}: {a} vs {b}");
    };
    // README: 95th percentiles within 0.05 %.
    close(c.p95_norm_left, g.num(&["p95_norm_left"]), 1e-4, "p95 left");
    close(
        c.p95_norm_right,
        g.num(&["p95_norm_right"]),
        1e-4,
        "p95 right",
    );
    close(
        c.lr_difference_pct,
        g.num(&["lr_difference_pct"]),
        1e-3,
        "L-R",
    );
    close(c.dafc_left, g.num(&["dafc_left"]), 5e-4, "dafc left");
    close(c.dafc_right, g.num(&["dafc_right"]), 5e-4, "dafc right");
    close(c.dlc[0], g.num(&["dlc", "front_left"]), 2e-3, "dlc fl");
    close(c.dlc[3], g.num(&["dlc", "rear_right"]), 2e-3, "dlc rr");
    close(
        c.static_aggregate_zero_crossfall,
        3.207420281997786e18,
        1e-9,
        "static aggregate",
    );
    assert_eq!(run.liftoff_stations, 0);
    let iri = road::iri::iri_m_per_km(&road.left()[2000..=22000], road.dx_m);
    if let Ok(iri) = iri {
        close(iri, 2.0, 1e-3, "iri left");
    }
}
