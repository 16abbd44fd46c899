//! `roadwear vehicle` and `roadwear simulate`, run as a user runs them.
//!
//! Every number checked here names its source: MODEL.md, the golden files of
//! an independent numpy implementation (`crates/roadwear/tests/data/golden/`,
//! copied from `shared/golden/`), or a hand formula.

use std::path::{Path, PathBuf};

use crate::util::{Csv, run, stderr, stdout};

use roadwear::vehicle::VehicleParams;
use serde_json::Value;
use std::process::Output;

const G: f64 = 9.81; // MODEL.md 1

/// `roadwear simulate --road ROAD --speed SPEED --crossfall CROSSFALL --out OUT`.
fn simulate_road(road: &str, speed: &str, crossfall: &str, out: &str) -> Output {
    run(&[
        "simulate",
        "--road",
        road,
        "--speed",
        speed,
        "--crossfall",
        crossfall,
        "--out",
        out,
    ])
}

/// Run and expect success; the stdout.
fn ok(args: &[&str]) -> String {
    let o = run(args);
    assert!(o.status.success(), "{args:?} failed: {}", stderr(&o));
    stdout(&o)
}

fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

fn vehicle_data(name: &str) -> String {
    data("tests/data/vehicles").join(name).display().to_string()
}

fn golden(name: &str) -> PathBuf {
    data("../roadwear/tests/data/golden").join(name)
}

fn golden_road() -> String {
    golden("road_iri2_seed3.csv").display().to_string()
}

fn json(text: &str) -> Value {
    serde_json::from_str(text).unwrap_or_else(|e| panic!("not JSON ({e}): {text}"))
}

fn num(v: &Value, path: &str) -> f64 {
    let mut cur = v;
    for key in path.split('.') {
        cur = &cur[key];
    }
    cur.as_f64()
        .unwrap_or_else(|| panic!("`{path}` is not a number in {v}"))
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// An error run: exit code 2, one line on stderr starting `roadwear: error:`, no panic.
fn input_error(args: &[&str]) -> String {
    let o = run(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert!(
        !err.contains("panicked") && !err.contains("internal error"),
        "{args:?}: {err}"
    );
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "{args:?}: not one line: {err}");
    assert!(lines[0].starts_with("roadwear: error: "), "{err}");
    lines[0].to_string()
}

// ---------------------------------------------------------------- vehicle show

#[test]
fn show_json_static_loads_and_modes_of_the_preset() {
    let v = json(&ok(&["vehicle", "show", "--json"]));
    // MODEL.md 3.5: (m_s g b/W + m_uf g)/2 = 30 615.6 N front, (m_s g a/W + m_ur g)/2 = 39 064.8 N rear, per tyre.
    for (tyre, want) in [
        ("front_left", 30_616.0),
        ("front_right", 30_616.0),
        ("rear_left", 39_065.0),
        ("rear_right", 39_065.0),
    ] {
        let got = num(&v, &format!("static_loads_n.{tyre}"));
        assert!((got - want).abs() < 1.0, "{tyre}: {got}");
    }
    // shared/golden/static_and_modes.json: undamped in-contact modes at 0 %.
    let modes = v["modes"].as_array().expect("modes");
    let freq = |name: &str| {
        modes
            .iter()
            .find(|m| m["name"] == name)
            .and_then(|m| m["frequency_hz"].as_f64())
            .unwrap_or_else(|| panic!("no {name} mode in {modes:?}"))
    };
    assert!((freq("roll") - 0.4468).abs() < 5e-4, "{}", freq("roll"));
    assert!((freq("pitch") - 1.0295).abs() < 5e-4, "{}", freq("pitch"));
    assert!((freq("bounce") - 1.3702).abs() < 5e-4, "{}", freq("bounce"));
    assert_eq!(modes.len(), 7, "8 DOF minus the free lateral translation");
    for m in modes {
        let z = m["damping_ratio"].as_f64().expect("damping_ratio");
        assert!(z > 0.0 && z < 1.0, "{m}");
    }
    // Table 3-1 and MODEL.md 3.1: W = a + b = 3.5 m, h1 = (b·h1f + a·h1r)/W = 0.6 m.
    assert!((num(&v, "wheelbase_m") - 3.5).abs() < 1e-12);
    assert!((num(&v, "roll_axis_height_m") - 0.6).abs() < 1e-12);
    assert_eq!(num(&v, "crossfall_pct"), 0.0);
    assert_eq!(num(&v, "params.m_s"), 12_500.0);
    assert_eq!(num(&v, "params.k_r"), 400_000.0);
}

#[test]
fn show_json_at_a_crossfall_matches_the_golden_static_loads() {
    // shared/golden/static_and_modes.json, "2%": to 0.01 N (golden/README.md).
    let v = json(&ok(&["vehicle", "show", "--json", "--crossfall", "2"]));
    for (tyre, want) in [
        ("front_left", 32_072.22),
        ("front_right", 29_146.755),
        ("rear_left", 41_569.42),
        ("rear_right", 36_544.602),
    ] {
        let got = num(&v, &format!("static_loads_n.{tyre}"));
        assert!((got - want).abs() < 0.01, "{tyre}: {got}");
    }
    assert_eq!(num(&v, "crossfall_pct"), 2.0);
}

#[test]
fn show_table_lists_parameters_loads_and_modes() {
    let text = ok(&["vehicle", "show", "--crossfall", "-1.5"]);
    for needle in [
        "m_s",
        "sprung mass",
        "static tyre loads",
        "roll",
        "pitch",
        "bounce",
        "Hz",
        "falling to the right",
    ] {
        assert!(text.contains(needle), "missing `{needle}` in\n{text}");
    }
}

// ---------------------------------------------------------------- templates and files

#[test]
fn template_round_trips_to_the_preset() {
    let text = ok(&["vehicle", "template"]);
    assert_eq!(
        roadwear_cli::vehicle_file::parse_flat_vehicle(&text).unwrap(),
        VehicleParams::default()
    );
    assert!(
        text.starts_with('#') && text.contains("half"),
        "header comment explains half-tracks"
    );
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("truck.toml");
    std::fs::write(&file, &text).unwrap();
    let from_file = json(&ok(&[
        "vehicle",
        "show",
        "--json",
        "--vehicle",
        file.to_str().unwrap(),
    ]));
    let preset = json(&ok(&["vehicle", "show", "--json"]));
    assert_eq!(from_file["params"], preset["params"]);
    assert_eq!(from_file["static_loads_n"], preset["static_loads_n"]);
    assert_eq!(from_file["modes"], preset["modes"]);
}

#[test]
fn a_partial_file_changes_the_static_loads_as_the_hand_formula_says() {
    // heavy_body.toml holds only `m_s = 15000`; the rest is Table 3-1.
    let v = json(&ok(&[
        "vehicle",
        "show",
        "--json",
        "--vehicle",
        &vehicle_data("heavy_body.toml"),
    ]));
    let p = VehicleParams {
        m_s: 15_000.0,
        ..VehicleParams::default()
    };
    let w = p.a + p.b;
    // MODEL.md 3.5 at zero crossfall: (m_s g b/W + m_uf g)/2 front, (m_s g a/W + m_ur g)/2 rear.
    let front = (p.m_s * G * p.b / w + p.m_uf * G) / 2.0;
    let rear = (p.m_s * G * p.a / w + p.m_ur * G) / 2.0;
    assert!(
        (front - 36_046.1).abs() < 0.1 && (rear - 45_896.8).abs() < 0.1,
        "{front} {rear}"
    );
    for (tyre, want) in [
        ("front_left", front),
        ("front_right", front),
        ("rear_left", rear),
        ("rear_right", rear),
    ] {
        let got = num(&v, &format!("static_loads_n.{tyre}"));
        assert!((got - want).abs() < 1e-6, "{tyre}: {got} vs {want}");
    }
    assert_eq!(num(&v, "params.m_s"), 15_000.0);
    assert_eq!(num(&v, "params.m_uf"), 706.0);
}

#[test]
fn bad_vehicle_files_are_input_errors_naming_file_line_and_key() {
    let cases = [
        ("unknown_key.toml", ":3:", "`m_x`"),
        ("negative_mass.toml", ":2:", "`m_s`"),
        ("string_value.toml", ":1:", "`k_f`"),
        ("roll_unstable.toml", ":2:", "`k_f`"),
        ("syntax_error.toml", ":2:", "TOML"),
    ];
    for (file, line, key) in cases {
        let path = vehicle_data(file);
        for args in [
            vec!["vehicle", "show", "--vehicle", path.as_str()],
            vec![
                "simulate",
                "--iri",
                "2",
                "--speed",
                "80",
                "--crossfall",
                "2",
                "--vehicle",
                path.as_str(),
                "--out",
                "/nonexistent/never",
            ],
        ] {
            let msg = input_error(&args);
            assert!(msg.contains(&format!("{file}{line}")), "{file}: {msg}");
            assert!(msg.contains(key), "{file}: {msg}");
        }
    }
    let msg = input_error(&[
        "vehicle",
        "show",
        "--vehicle",
        &vehicle_data("roll_unstable.toml"),
    ]);
    assert!(msg.contains("roll"), "{msg}");
    let msg = input_error(&[
        "vehicle",
        "show",
        "--vehicle",
        &vehicle_data("string_value.toml"),
    ]);
    assert!(msg.contains("found `\"soft\"`"), "{msg}");
    let msg = input_error(&[
        "vehicle",
        "show",
        "--vehicle",
        &vehicle_data("missing.toml"),
    ]);
    assert!(
        msg.contains("missing.toml") && msg.contains("no such file"),
        "{msg}"
    );
}

// ---------------------------------------------------------------- presets and layouts

#[test]
fn vehicle_list_shows_every_preset() {
    let text = ok(&["vehicle", "list"]);
    for name in [
        "paper-4x2",
        "rigid-6x4",
        "tractor-semitrailer-3s3",
        "b-double",
    ] {
        assert!(text.contains(name), "missing {name} in\n{text}");
    }
    let rows = json(&ok(&["vehicle", "list", "--json"]));
    let rows = rows.as_array().unwrap();
    assert_eq!(rows.len(), 4);
    // Hand sums of the preset files: units and axle masses.
    let b = &rows[3];
    assert_eq!(b["name"], "b-double");
    assert_eq!(
        (b["units"].as_u64(), b["axles"].as_u64()),
        (Some(3), Some(9))
    );
    assert_eq!(b["total_mass_kg"].as_f64(), Some(63_500.0));
    assert_eq!(rows[0]["total_mass_kg"].as_f64(), Some(14_206.0));
}

#[test]
fn template_layouts_read_back_to_their_presets() {
    for (layout, preset) in [
        ("rigid-4x2", "paper-4x2"),
        ("rigid-6x4", "rigid-6x4"),
        ("tractor-semitrailer", "tractor-semitrailer-3s3"),
        ("b-double", "b-double"),
    ] {
        let text = ok(&["vehicle", "template", "--layout", layout]);
        assert!(text.contains("[[units]]"), "{layout}");
        assert_eq!(
            roadwear_cli::vehicle_file::parse_vehicle(&text).unwrap(),
            roadwear_io::presets::get(preset).unwrap(),
            "{layout}"
        );
    }
    // The rigid-4x2 layout is the flat default's twin.
    let units = ok(&["vehicle", "template", "--layout", "rigid-4x2"]);
    let flat = ok(&["vehicle", "template"]);
    assert_eq!(
        roadwear_cli::vehicle_file::parse_vehicle(&units).unwrap(),
        roadwear_cli::vehicle_file::parse_vehicle(&flat).unwrap()
    );
    let o = run(&["vehicle", "template", "--layout", "rigid-8x4"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("possible values: rigid-4x2"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn vehicle_accepts_a_preset_name() {
    // The paper's twin shows exactly what the default shows, but for its name.
    let mut twin = json(&ok(&[
        "vehicle",
        "show",
        "--json",
        "--vehicle",
        "paper-4x2",
    ]));
    let preset = json(&ok(&["vehicle", "show", "--json"]));
    assert_eq!(twin["vehicle"], "paper-4x2");
    twin["vehicle"] = preset["vehicle"].clone();
    assert_eq!(twin, preset);
    // A units-form file of the same truck shows the same.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("twin.toml");
    std::fs::write(&file, ok(&["vehicle", "template", "--layout", "rigid-4x2"])).unwrap();
    let mut from_file = json(&ok(&[
        "vehicle",
        "show",
        "--json",
        "--vehicle",
        file.to_str().unwrap(),
    ]));
    from_file["vehicle"] = preset["vehicle"].clone();
    assert_eq!(from_file, preset);
    // Neither a file nor a preset: the presets and the nearest name.
    let msg = input_error(&["vehicle", "show", "--vehicle", "rigid-6x5"]);
    assert!(
        msg.contains("no such file or preset; presets: paper-4x2")
            && msg.contains("did you mean `rigid-6x4`?"),
        "{msg}"
    );
    // Any layout: the B-double's 9 axles, 4 groups and 3 units, its group loads
    // adding up to its weight (MODEL.md 6.4).
    let b = json(&ok(&["vehicle", "show", "--json", "--vehicle", "b-double"]));
    assert_eq!(b["axles"].as_array().unwrap().len(), 9);
    assert_eq!(b["units"].as_array().unwrap().len(), 3);
    let groups = b["groups"].as_array().unwrap();
    assert_eq!(groups.len(), 4);
    let total: f64 = groups.iter().map(|g| g["static_n"].as_f64().unwrap()).sum();
    assert!(
        rel(total, num(&b, "total_mass_kg") * 9.81) < 1e-9,
        "{total}"
    );
}

// ---------------------------------------------------------------- simulate

/// Rows of a forces.csv: header and numbers.
fn read_forces(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<String> = lines
        .next()
        .expect("header")
        .split(',')
        .map(String::from)
        .collect();
    let rows = lines
        .map(|l| {
            l.split(',')
                .map(|x| x.parse::<f64>().unwrap_or_else(|_| panic!("{l}")))
                .collect()
        })
        .collect();
    (header, rows)
}

fn simulate_golden(out: &Path) -> String {
    ok(&[
        "simulate",
        "--road",
        &golden_road(),
        "--section",
        "100:1100",
        "--speed",
        "80",
        "--crossfall",
        "2",
        "--out",
        out.to_str().unwrap(),
    ])
}

#[test]
fn golden_case_reproduces_the_independent_summary() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let printed = simulate_golden(&out);
    assert!(
        printed.contains("1.6296") && printed.contains("1.0425") && printed.contains("43.94"),
        "{printed}"
    );
    for f in ["forces.csv", "summary.json", "forces.svg", "forces.png"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let s = json(&std::fs::read_to_string(out.join("summary.json")).unwrap());
    let g = json(&std::fs::read_to_string(golden("summary_80kmh_2pct.json")).unwrap());

    // golden/README.md: 95th percentiles within 0.05 % for a correct implementation with another integrator.
    for key in ["p95_norm_left", "p95_norm_right", "lr_difference_pct"] {
        let (got, want) = (num(&s, key), num(&g, key));
        assert!(
            rel(got, want) < 5e-4,
            "{key}: {got} vs golden {want} ({:.2e})",
            rel(got, want)
        );
    }
    assert!((num(&s, "p95_norm_left") - 1.6296).abs() < 1e-3);
    assert!((num(&s, "p95_norm_right") - 1.0425).abs() < 1e-3);
    assert!((num(&s, "lr_difference_pct") - 43.94).abs() < 0.02);
    for key in [
        "dafc_left",
        "dafc_right",
        "dlc.front_left",
        "dlc.front_right",
        "dlc.rear_left",
        "dlc.rear_right",
    ] {
        let (got, want) = (num(&s, key), num(&g, key));
        assert!(rel(got, want) < 1e-3, "{key}: {got} vs golden {want}");
    }
    // golden/README.md: static loads to 0.01 N.
    for tyre in ["front_left", "front_right", "rear_left", "rear_right"] {
        let key = format!("static_tyre_loads_n.{tyre}");
        assert!((num(&s, &key) - num(&g, &key)).abs() < 0.01, "{key}");
    }
    // MODEL.md 4: the default vehicle's static zero-crossfall aggregate, 3.2074·10¹⁸ N⁴.
    let a0 = num(&g, "static_aggregate_n4_zero_crossfall");
    assert!(rel(num(&s, "static_aggregate_n4"), a0) < 1e-9);
    assert!(rel(num(&s, "static_aggregate_zero_crossfall"), a0) < 1e-9);
    // golden/README.md: the left track's IRI over [100, 1100] m is 2.000 m/km, the right's 2.033.
    for (key, want) in [
        ("iri_left", 2.0),
        ("iri_right", 2.032886),
        ("iri_left_m_per_km", 2.0),
        ("iri_right_m_per_km", 2.032886),
    ] {
        assert!(
            (num(&s, key) - want).abs() < 1e-5,
            "{key}: {}",
            num(&s, key)
        );
    }
    assert_eq!(s["liftoff_stations"], 0);
    assert_eq!(num(&s, "liftoff_fraction"), 0.0);
    assert_eq!(s["inputs"]["stations"], 20_001);
    assert_eq!(num(&s, "inputs.speed_kmh"), 80.0);
    assert_eq!(num(&s, "inputs.crossfall_pct"), 2.0);
    assert_eq!(num(&s, "inputs.power"), 4.0);
    assert_eq!(num(&s, "inputs.lead_in_m"), 100.0);
    assert_eq!(num(&s, "inputs.dx_m"), 0.05);
    assert_eq!(s["inputs"]["vehicle"], "table 3-1");
    assert!(
        s["inputs"]["road"]
            .as_str()
            .unwrap()
            .ends_with("road_iri2_seed3.csv")
    );
    assert_eq!(s["warnings"], Value::Array(vec![]));
    // Load equivalency: the axle loads barely change with crossfall (cos Ψ), the tyres do.
    let front = &s["load_equivalency"]["front"];
    assert!((num(front, "static_lef") - 1.0).abs() < 2e-3, "{front}");
    assert!(
        num(front, "static_lef_left_tyre") > 1.1 && num(front, "static_lef_right_tyre") < 0.9,
        "{front}"
    );
}

#[test]
fn golden_case_forces_csv_rows_columns_and_aggregates() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    simulate_golden(&out);
    // The inputs are recorded in the sidecar; the CSV is a header and rows.
    let forces = Csv::read(&out.join("forces.csv"));
    assert!(
        forces.comments.iter().any(|l| l == "speed_kmh: 80")
            && forces
                .comments
                .iter()
                .any(|l| l.starts_with("crossfall_pct: 2 ")),
        "inputs recorded: {:?}",
        forces.comments
    );
    assert_eq!(forces.units[0], "m");
    assert!(forces.units[1..5].iter().all(|u| u == "N"));
    assert_eq!(forces.units[5], "N^4");
    let (header, rows) = read_forces(&out.join("forces.csv"));
    assert_eq!(
        header,
        [
            "distance_m",
            "front_left_n",
            "front_right_n",
            "rear_left_n",
            "rear_right_n",
            "aggregate_left_n4",
            "aggregate_right_n4"
        ]
    );
    // MODEL.md 4: 1 km after a 100 m lead-in at dx = 0.05 m is 20 001 stations, both ends included.
    assert_eq!(rows.len(), 20_001);
    assert!((rows[0][0] - 100.0).abs() < 1e-9 && (rows[20_000][0] - 1100.0).abs() < 1e-9);
    for w in rows.windows(2) {
        assert!((w[1][0] - w[0][0] - 0.05).abs() < 1e-9);
    }
    // Paper Eq. 2: A = Σ_axles P⁴ per wheel path.
    for r in &rows {
        let left = r[1].powi(4) + r[3].powi(4);
        let right = r[2].powi(4) + r[4].powi(4);
        assert!(rel(r[5], left) < 1e-12 && rel(r[6], right) < 1e-12, "{r:?}");
    }
    // golden/README.md: station forces within about 0.1 % RMS of the independent RK4 solution.
    let (_, want) = read_forces(&golden("forces_80kmh_2pct.csv"));
    assert_eq!(want.len(), rows.len());
    for t in 1..=4 {
        let (mut se, mut ss) = (0.0, 0.0);
        for (a, b) in rows.iter().zip(&want) {
            assert!((a[0] - b[0]).abs() < 1e-6);
            se += (a[t] - b[t]).powi(2);
            ss += b[t].powi(2);
        }
        let rms = (se / ss).sqrt();
        assert!(rms < 1e-3, "column {t}: relative RMS {rms:.2e}");
    }
}

#[test]
fn same_inputs_give_byte_identical_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    simulate_golden(&a);
    simulate_golden(&b);
    for f in ["forces.csv", "summary.json"] {
        assert!(
            std::fs::read(a.join(f)).unwrap() == std::fs::read(b.join(f)).unwrap(),
            "{f} differs"
        );
    }
}

#[test]
fn synthesized_road_hits_its_iri_and_records_the_generator() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("iri");
    let args = [
        "simulate",
        "--iri",
        "3",
        "--seed",
        "7",
        "--length",
        "200",
        "--speed",
        "60",
        "--crossfall",
        "-3",
        "--power",
        "2",
        "--out",
    ];
    let mut full: Vec<&str> = args.to_vec();
    full.push(out.to_str().unwrap());
    ok(&full);
    let s = json(&std::fs::read_to_string(out.join("summary.json")).unwrap());
    // MODEL.md 2.2: the left track is scaled to the target IRI over the evaluated section.
    assert!(
        (num(&s, "iri_left") - 3.0).abs() < 1e-9,
        "{}",
        num(&s, "iri_left")
    );
    // 200 m at 0.05 m after the default 100 m lead-in: 4001 stations.
    assert_eq!(s["inputs"]["stations"], 4001);
    assert_eq!(s["inputs"]["section_m"], serde_json::json!([100.0, 300.0]));
    assert_eq!(s["inputs"]["road"]["seed"], 7);
    assert_eq!(num(&s, "inputs.road.iri_m_per_km"), 3.0);
    // Crossfall falling to the right loads the right wheel path more.
    assert!(num(&s, "p95_norm_right") > num(&s, "p95_norm_left"));
    let (header, rows) = read_forces(&out.join("forces.csv"));
    assert_eq!(header[5], "aggregate_left_n2");
    for r in &rows {
        assert!(rel(r[5], r[1] * r[1] + r[3] * r[3]) < 1e-12);
    }
}

#[test]
fn one_track_road_drives_both_wheel_paths_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let road = dir.path().join("one.csv");
    let mut text = String::from("distance_m,elevation_m\n");
    for i in 0..=2400 {
        let x = i as f64 * 0.05;
        let _ = std::fmt::Write::write_fmt(
            &mut text,
            format_args!("{x},{}\n", 0.003 * (x * 0.7).sin()),
        );
    }
    std::fs::write(&road, text).unwrap();
    let out = dir.path().join("run");
    let o = simulate_road(road.to_str().unwrap(), "70", "0", out.to_str().unwrap());
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("roadwear: warning:") && err.contains("one track"),
        "{err}"
    );
    let s = json(&std::fs::read_to_string(out.join("summary.json")).unwrap());
    // Symmetric truck, level road, same road under both wheels: left and right agree.
    assert!(
        num(&s, "lr_difference_pct").abs() < 1e-6,
        "{}",
        num(&s, "lr_difference_pct")
    );
    // The road ends at 120 m: stations from 100 m to 120 − W = 116.5 m.
    assert_eq!(s["inputs"]["stations"], 331);
    let warnings = s["warnings"].as_array().unwrap();
    assert!(
        warnings
            .iter()
            .any(|w| w.as_str().unwrap().contains("one track"))
    );
    // No --length: the whole road after the lead-in is evaluated, nothing is shortened.
    assert!(
        !warnings
            .iter()
            .any(|w| w.as_str().unwrap().contains("shortened"))
    );
}

#[test]
fn bad_flags_are_input_errors_naming_the_flag() {
    let road = golden_road();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("never");
    let out = out.to_str().unwrap();
    let base = |extra: &[&str]| -> Vec<String> {
        let mut v: Vec<String> = ["simulate", "--road", road.as_str(), "--out", out]
            .iter()
            .map(|s| s.to_string())
            .collect();
        v.extend(extra.iter().map(|s| s.to_string()));
        v
    };
    let cases: Vec<(Vec<String>, &str)> = vec![
        (base(&["--speed", "0", "--crossfall", "2"]), "--speed"),
        (base(&["--speed", "-3", "--crossfall", "2"]), "--speed"),
        (base(&["--speed", "nan", "--crossfall", "2"]), "--speed"),
        (base(&["--speed", "80", "--crossfall", "25"]), "--crossfall"),
        (
            base(&["--speed", "80", "--crossfall", "-21"]),
            "--crossfall",
        ),
        (
            base(&["--speed", "80", "--crossfall", "2", "--power", "0"]),
            "--power",
        ),
        (
            base(&["--speed", "80", "--crossfall", "2", "--length", "0"]),
            "--length",
        ),
        (
            base(&["--speed", "80", "--crossfall", "2", "--lead-in", "1"]),
            "--lead-in",
        ),
        (
            base(&["--speed", "80", "--crossfall", "2", "--iri", "2"]),
            "--iri",
        ),
        (
            base(&["--speed", "80", "--crossfall", "2", "--seed", "3"]),
            "--seed",
        ),
        (
            [
                "simulate",
                "--iri",
                "0",
                "--speed",
                "80",
                "--crossfall",
                "2",
                "--out",
                out,
            ]
            .iter()
            .map(|s| s.to_string())
            .collect(),
            "--iri",
        ),
        (
            [
                "simulate",
                "--speed",
                "80",
                "--crossfall",
                "2",
                "--out",
                out,
            ]
            .iter()
            .map(|s| s.to_string())
            .collect(),
            "--road",
        ),
        (
            [
                "simulate",
                "--road",
                "no/such/road.csv",
                "--speed",
                "80",
                "--crossfall",
                "2",
                "--out",
                out,
            ]
            .iter()
            .map(|s| s.to_string())
            .collect(),
            "no/such/road.csv",
        ),
        (
            ["vehicle", "show", "--crossfall", "30"]
                .iter()
                .map(|s| s.to_string())
                .collect(),
            "--crossfall",
        ),
    ];
    for (args, flag) in cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let msg = input_error(&args);
        assert!(msg.contains(flag), "{args:?}: {msg}");
    }
    assert!(
        !Path::new(out).exists(),
        "no output directory is created for bad input"
    );
}

#[test]
fn a_non_empty_out_dir_is_refused_without_force() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let args = [
        "simulate",
        "--iri",
        "2",
        "--length",
        "50",
        "--speed",
        "80",
        "--crossfall",
        "2",
        "--out",
        out.to_str().unwrap(),
    ];
    let msg = input_error(&args);
    assert!(
        msg.contains("--force") && msg.contains("not empty"),
        "{msg}"
    );
    assert!(!out.join("summary.json").exists());
    let mut forced = args.to_vec();
    forced.push("--force");
    ok(&forced);
    assert!(out.join("summary.json").is_file());
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine",
        "nothing else is touched"
    );
}

#[test]
fn warnings_for_rough_slow_runs_with_liftoff() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rough");
    let o = run(&[
        "simulate",
        "--iri",
        "12",
        "--length",
        "300",
        "--speed",
        "100",
        "--crossfall",
        "5",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = json(&std::fs::read_to_string(out.join("summary.json")).unwrap());
    let warnings: Vec<&str> = s["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap())
        .collect();
    assert!(warnings.iter().any(|w| w.contains("IRI")), "{warnings:?}");
    // IRI 12 m/km at 100 km/h lifts the lightly loaded right tyres off now and then.
    let liftoff = s["liftoff_stations"].as_u64().unwrap();
    assert!(liftoff > 0, "expected some lift-off");
    assert!(
        warnings.iter().any(|w| w.contains("left the road")),
        "{warnings:?}"
    );
    assert!((num(&s, "liftoff_fraction") - liftoff as f64 / 6001.0).abs() < 1e-12);
    for w in &warnings {
        assert!(stderr(&o).contains(&format!("roadwear: warning: {w}")));
    }
    // 15 km/h: below 20 km/h, and dx = 0.05 m > V/200 = 0.0208 m.
    let out = dir.path().join("slow");
    let o = run(&[
        "simulate",
        "--iri",
        "2",
        "--length",
        "50",
        "--speed",
        "15",
        "--crossfall",
        "0",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("speed 15 km/h is outside"), "{err}");
    assert!(
        err.contains("samples per period of the vehicle's front_axle_roll mode (9.692 Hz)"),
        "{err}"
    );
}

/// The golden road with `f(x)` added to the left track and `g(x)` to the right, written
/// with full precision to `path` starting at chainage `start_m`.
fn write_golden_variant(path: &Path, start_m: f64, f: impl Fn(f64) -> f64, g: impl Fn(f64) -> f64) {
    let text = std::fs::read_to_string(golden("road_iri2_seed3.csv")).unwrap();
    let mut out = String::from("distance_m,left_m,right_m\n");
    for (i, line) in text.lines().skip(1).enumerate() {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        let x = i as f64 * 0.05;
        out.push_str(&format!(
            "{},{:?},{:?}\n",
            (start_m * 100.0 + i as f64 * 5.0) / 100.0,
            v[1] + f(x),
            v[2] + g(x)
        ));
    }
    std::fs::write(path, out).unwrap();
}

#[test]
fn survey_profile_at_583_m_with_a_grade_and_its_own_chainage_gives_the_golden_results() {
    // MODEL.md 7.1: absolute elevations, tracks at different levels and a 4 % grade
    // (a rigid-body motion) change no result; `--section` is in the file's chainage.
    let dir = tempfile::tempdir().unwrap();
    let road = dir.path().join("survey.csv");
    write_golden_variant(&road, 12_000.0, |x| 583.1 + 0.04 * x, |x| 582.9 + 0.04 * x);
    let out = dir.path().join("run");
    let printed = ok(&[
        "simulate",
        "--road",
        road.to_str().unwrap(),
        "--section",
        "12100:13100",
        "--speed",
        "80",
        "--crossfall",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    let s = json(&std::fs::read_to_string(out.join("summary.json")).unwrap());
    let g = json(&std::fs::read_to_string(golden("summary_80kmh_2pct.json")).unwrap());
    assert_eq!(s["inputs"]["stations"], 20001, "{printed}");
    assert_eq!(s["inputs"]["section_m"][0].as_f64(), Some(12_100.0));
    for key in ["p95_norm_left", "p95_norm_right", "lr_difference_pct"] {
        assert!(rel(num(&s, key), num(&g, key)) < 5e-5, "{key}");
    }
    // The 0.2 m level difference is constant: no cross-slope warning.
    let warnings = s["warnings"].as_array().unwrap();
    assert!(
        !warnings
            .iter()
            .any(|w| w.as_str().unwrap().contains("cross-slope")),
        "{warnings:?}"
    );
}

#[test]
fn a_cross_slope_in_the_track_levels_is_flagged_as_not_crossfall() {
    // The right track falls 1 mm per metre relative to the left: referenced to their
    // means the difference reaches ±0.55 m over the 1110 m, far above 0.5 % of 2 m.
    let dir = tempfile::tempdir().unwrap();
    let road = dir.path().join("tilted.csv");
    write_golden_variant(&road, 0.0, |_| 0.0, |x| -0.001 * x);
    let out = dir.path().join("run");
    let o = simulate_road(road.to_str().unwrap(), "80", "0", out.to_str().unwrap());
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("cross-slope") && stderr(&o).contains("crossfall input only"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_road_file_without_a_section_is_evaluated_to_its_end() {
    // MODEL.md 4 stations from the 100 m lead-in to the last station both axles reach:
    // the golden road's last sample is at 1109.95 m, less the 3.5 m wheelbase: 1106.45 m.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    ok(&[
        "simulate",
        "--road",
        &golden_road(),
        "--speed",
        "80",
        "--crossfall",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    let s = json(&std::fs::read_to_string(out.join("summary.json")).unwrap());
    let section = &s["inputs"]["section_m"];
    assert_eq!(section[0].as_f64(), Some(100.0));
    assert!((section[1].as_f64().unwrap() - 1106.45).abs() < 1e-9);
    assert_eq!(s["inputs"]["stations"], 20130);
}

#[test]
fn a_blown_up_run_exits_1_and_writes_no_numbers() {
    // IRI 10⁶ m/km: the road under the tyres at the start is metres uneven.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let o = run(&[
        "simulate",
        "--iri",
        "1e6",
        "--speed",
        "80",
        "--crossfall",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("run failed"), "{}", stderr(&o));
    assert!(!out.join("summary.json").exists() && !out.join("forces.csv").exists());
}

#[test]
fn a_stiff_tyre_is_flagged_by_its_own_hop_frequency() {
    // k_t = 10¹⁰ N/m puts axle hop near 850 Hz: dx = 0.05 m at 80 km/h is 0.5 samples
    // per period, not the 20 the warning asks for.
    let dir = tempfile::tempdir().unwrap();
    let veh = dir.path().join("stiff.toml");
    std::fs::write(&veh, "k_tf = 1e10\nk_tr = 1e10\n").unwrap();
    let out = dir.path().join("run");
    let o = run(&[
        "simulate",
        "--iri",
        "2",
        "--length",
        "100",
        "--vehicle",
        veh.to_str().unwrap(),
        "--speed",
        "80",
        "--crossfall",
        "0",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = stderr(&o);
    assert!(
        err.contains("samples per period") && err.contains("axle"),
        "{err}"
    );
}

#[test]
fn section_errors_name_only_the_flags_given() {
    let road = golden_road();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("never");
    let args = |extra: &[&str]| -> Vec<String> {
        let mut v: Vec<String> = [
            "simulate",
            "--road",
            &road,
            "--speed",
            "80",
            "--crossfall",
            "2",
            "--out",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        v.push(out.to_str().unwrap().to_string());
        v.extend(extra.iter().map(|s| s.to_string()));
        v
    };
    let check = |extra: &[&str], must: &str, must_not: &str| {
        let a = args(extra);
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        let msg = input_error(&a);
        assert!(
            msg.contains(must) && !msg.contains(must_not),
            "{extra:?}: {msg}"
        );
    };
    check(&["--lead-in", "1e9"], "--lead-in", "--length");
    check(&["--section", "5:2000"], "--section", "--lead-in");
    check(&["--section", "0:500"], "--section", "--length");
}

#[test]
fn one_foot_survey_data_runs_with_stations_on_its_samples() {
    // 1 ft spacing (0.3048 m): the 100 m lead-in is not a whole number of samples, so
    // the stations start at the first sample after it, 329 × 0.3048 = 100.2792 m, and
    // end at the last sample a wheelbase before the road's end (MODEL.md 4).
    let dir = tempfile::tempdir().unwrap();
    let road = dir.path().join("foot.csv");
    let n = 2000;
    let mut text = String::from("distance_m,left_m,right_m\n");
    for i in 0..n {
        let x = i as f64 * 0.3048;
        let z = 0.004 * (x / 3.1).sin() + 0.003 * (x / 11.0).cos();
        text.push_str(&format!("{:.4},{z:.6},{:.6}\n", x, 0.9 * z));
    }
    std::fs::write(&road, text).unwrap();
    let out = dir.path().join("run");
    let o = simulate_road(road.to_str().unwrap(), "80", "2", out.to_str().unwrap());
    assert!(o.status.success(), "{}", stderr(&o));
    let s = json(&std::fs::read_to_string(out.join("summary.json")).unwrap());
    let section = &s["inputs"]["section_m"];
    assert!((section[0].as_f64().unwrap() - 329.0 * 0.3048).abs() < 1e-9);
    // End: 1999 × 0.3048 − 3.5 = 605.8952 → sample 1987 (605.6376 m).
    assert!((section[1].as_f64().unwrap() - 1987.0 * 0.3048).abs() < 1e-9);
    assert_eq!(s["inputs"]["stations"], 1987 - 329 + 1);
    assert!(stderr(&o).contains("samples per period"), "{}", stderr(&o));
}
