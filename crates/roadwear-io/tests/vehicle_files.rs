//! Vehicle files of both forms (VEHICLE_FILE.md): every check as a bad input,
//! each error asserted for its file, line, key and the words of what was
//! expected; the presets; the paper's twin; the templates.

use std::path::Path;

use roadwear::vehicle::{Vehicle, VehicleParams};
use roadwear_io::vehicle_file::{load_vehicle, parse_vehicle, resolve_vehicle};
use roadwear_io::{FileError, Found, Problem, presets};

/// A small valid units-form file: a tractor (steer, drive) and a semitrailer on
/// a load-sharing tandem, one coupling.
const BASE: &str = r#"name = "test 2s2"
cornering_coefficient_per_rad = 6.0

[[units]]
name = "tractor"
mass_kg = 7000.0
roll_inertia_kg_m2 = 7000.0
pitch_inertia_kg_m2 = 24000.0
cg_height_m = 1.15
roll_axis_height_m = 0.65

  [[units.axles]]
  name = "steer"
  x_m = 1.4
  mass_kg = 700.0
  roll_inertia_kg_m2 = 570.0
  half_track_m = 1.03
  half_spring_track_m = 0.43
  roll_centre_height_m = 0.65
  cg_height_m = 0.5
  tyre_stiffness_n_per_m = 1.0e6
  spring_n_per_m = 3.5e5
  damping_n_s_per_m = 10000.0

  [[units.axles]]
  name = "drive"
  x_m = -2.6
  mass_kg = 1100.0
  roll_inertia_kg_m2 = 1100.0
  half_track_m = 0.92
  half_spring_track_m = 0.5
  roll_centre_height_m = 0.65
  cg_height_m = 0.5
  tyres_per_side = 2
  dual_spacing_m = 0.34
  tyre_stiffness_n_per_m = 9.0e5
  spring_n_per_m = 3.0e5
  damping_n_s_per_m = 16000.0

[[units]]
name = "semitrailer"
mass_kg = 25000.0
roll_inertia_kg_m2 = 27000.0
pitch_inertia_kg_m2 = 400000.0
cg_height_m = 2.0
roll_axis_height_m = 0.7

  [[units.axles]]
  name = "t1"
  x_m = -2.7
  mass_kg = 800.0
  roll_inertia_kg_m2 = 800.0
  half_track_m = 0.92
  half_spring_track_m = 0.65
  roll_centre_height_m = 0.7
  cg_height_m = 0.5
  tyres_per_side = 2
  dual_spacing_m = 0.34
  tyre_stiffness_n_per_m = 9.0e5
  spring_n_per_m = 3.0e5
  damping_extension_n_s_per_m = 20000.0
  damping_compression_n_s_per_m = 8000.0
  load_sharing_group = "tandem"

  [[units.axles]]
  name = "t2"
  x_m = -4.0
  mass_kg = 800.0
  roll_inertia_kg_m2 = 800.0
  half_track_m = 0.92
  half_spring_track_m = 0.65
  roll_centre_height_m = 0.7
  cg_height_m = 0.5
  tyres_per_side = 2
  dual_spacing_m = 0.34
  tyre_stiffness_n_per_m = 9.0e5
  spring_n_per_m = 3.0e5
  damping_extension_n_s_per_m = 20000.0
  damping_compression_n_s_per_m = 8000.0
  friction_n = 500.0
  load_sharing_group = "tandem"

[[couplings]]
front_x_m = -2.0
rear_x_m = 4.5
height_m = 1.25
roll_stiffness_n_m_per_rad = 5.0e6
"#;

/// The error of `text` as read from `v.toml`, on one line.
fn err(text: &str) -> String {
    let e = parse_vehicle(text)
        .expect_err("the file should be refused")
        .in_file(Path::new("v.toml"))
        .to_string();
    assert!(!e.contains('\n'), "one line: {e}");
    e
}

/// The 1-based line of the `nth` (0-based) line of `text` that contains `needle`.
fn line(text: &str, needle: &str, nth: usize) -> usize {
    text.lines()
        .enumerate()
        .filter(|(_, l)| l.contains(needle))
        .nth(nth)
        .unwrap_or_else(|| panic!("no {nth}th `{needle}`"))
        .0
        + 1
}

/// `text` with the `nth` (0-based) line containing `needle` replaced by `with`
/// (`with` may hold several lines, or be empty to delete the line).
fn edit(text: &str, needle: &str, nth: usize, with: &str) -> String {
    let at = line(text, needle, nth) - 1;
    let mut out: Vec<String> = text.lines().map(str::to_string).collect();
    if with.is_empty() {
        out.remove(at);
    } else {
        out[at] = with.to_string();
    }
    out.join("\n") + "\n"
}

/// Assert `e` starts with `v.toml:LINE: field `KEY`` and holds every word of `words`.
fn assert_err(e: &str, line: usize, key: &str, words: &[&str]) {
    let head = format!("v.toml:{line}: field `{key}`");
    assert!(e.starts_with(&head), "expected `{head}…`, got\n{e}");
    for w in words {
        assert!(e.contains(w), "missing `{w}` in\n{e}");
    }
}

#[test]
fn the_base_file_reads() {
    let v = parse_vehicle(BASE).unwrap();
    assert_eq!(v.name, "test 2s2");
    assert_eq!(v.units.len(), 2);
    assert_eq!(v.couplings.len(), 1);
    assert_eq!(v.axle_names(), ["steer", "drive", "t1", "t2"]);
    let t2 = &v.units[1].axles[1];
    assert_eq!(t2.dampers_n_s_per_m(), (20000.0, 8000.0));
    assert_eq!(t2.friction_n, 500.0);
    // Defaults of VEHICLE_FILE.md for keys not given.
    let steer = &v.units[0].axles[0];
    assert_eq!(steer.tyres_per_side, 1);
    assert_eq!(steer.relaxation_length_m, 1.0);
    assert_eq!(steer.friction_velocity_m_per_s, 0.01);
    assert_eq!(steer.tyre_damping_n_s_per_m, 0.0);
    assert_eq!(v.units[0].roll_axis_slope, 0.0);
    assert_eq!(v.units[0].lateral_offset_m, 0.0);
    // Integers are numbers too, and the default cornering coefficient is 6.
    let v = parse_vehicle(&edit(BASE, "cornering_coefficient_per_rad", 0, "")).unwrap();
    assert_eq!(v.cornering_coefficient_per_rad, 6.0);
    let v = parse_vehicle(&edit(BASE, "mass_kg = 7000.0", 0, "mass_kg = 7000")).unwrap();
    assert_eq!(v.units[0].mass_kg, 7000.0);
}

// ------------------------------------------------------------ unknown keys, any depth

#[test]
fn unknown_keys_at_every_depth_get_a_suggestion() {
    let t = edit(
        BASE,
        "cornering_coefficient_per_rad",
        0,
        "cornering_coeficient_per_rad = 6.0",
    );
    assert_err(
        &err(&t),
        2,
        "cornering_coeficient_per_rad",
        &[
            "found `cornering_coeficient_per_rad = 6.0`",
            "expected a key of the top level of the file",
            "did you mean `cornering_coefficient_per_rad`?",
        ],
    );
    let t = edit(BASE, "mass_kg = 25000.0", 0, "mass_kgs = 25000.0");
    assert_err(
        &err(&t),
        line(&t, "mass_kgs", 0),
        "units[1].mass_kgs",
        &["expected a key of [[units]]", "did you mean `mass_kg`?"],
    );
    let t = edit(BASE, "spring_n_per_m", 1, "  spring_n_per_mm = 3.0e5");
    assert_err(
        &err(&t),
        line(&t, "spring_n_per_mm", 0),
        "units[0].axles[1].spring_n_per_mm",
        &[
            "expected a key of [[units.axles]]",
            "did you mean `spring_n_per_m`?",
        ],
    );
    let t = edit(BASE, "height_m = 1.25", 0, "hieght_m = 1.25");
    assert_err(
        &err(&t),
        line(&t, "hieght_m", 0),
        "couplings[0].hieght_m",
        &[
            "expected a key of [[couplings]]",
            "did you mean `height_m`?",
        ],
    );
}

#[test]
fn a_misplaced_or_flat_key_says_where_it_belongs() {
    // An axle key in a unit's table.
    let t = edit(
        BASE,
        "roll_axis_height_m = 0.7",
        0,
        "roll_axis_height_m = 0.7\nhalf_track_m = 0.95",
    );
    assert_err(
        &err(&t),
        line(&t, "half_track_m = 0.95", 0),
        "units[1].half_track_m",
        &[
            "a key of [[units]]",
            "`half_track_m` belongs in [[units.axles]]",
        ],
    );
    // A flat-form key in a units-form file.
    let t = format!("m_s = 12500.0\n{BASE}");
    assert_err(&err(&t), 1, "m_s", &["is a flat-form key", "units form"]);
}

// ------------------------------------------------------------ missing keys

#[test]
fn a_missing_required_key_names_its_table_at_the_tables_line() {
    let t = edit(BASE, "pitch_inertia_kg_m2", 1, "");
    assert_err(
        &err(&t),
        line(&t, "[[units]]", 1),
        "units[1].pitch_inertia_kg_m2",
        &[
            "found nothing",
            "a finite number, kg·m²",
            "required in [[units]], this table",
        ],
    );
    let t = edit(BASE, "tyre_stiffness_n_per_m", 2, "");
    assert_err(
        &err(&t),
        line(&t, "[[units.axles]]", 2),
        "units[1].axles[0].tyre_stiffness_n_per_m",
        &["found nothing", "N/m", "required in [[units.axles]]"],
    );
    let t = edit(BASE, "roll_stiffness_n_m_per_rad", 0, "");
    assert_err(
        &err(&t),
        line(&t, "[[couplings]]", 0),
        "couplings[0].roll_stiffness_n_m_per_rad",
        &["found nothing", "N·m/rad", "required in [[couplings]]"],
    );
}

#[test]
fn units_form_keys_without_units_ask_for_units() {
    let t = "cornering_coefficient_per_rad = 6.0\n\n[[couplings]]\nfront_x_m = 1.0\n";
    assert_err(
        &err(t),
        1,
        "units",
        &[
            "found nothing",
            "at least one [[units]] table",
            "`cornering_coefficient_per_rad` is a key of the units form",
        ],
    );
}

// ------------------------------------------------------------ types

#[test]
fn wrong_types_name_the_type_expected() {
    let t = edit(BASE, "x_m = 1.4", 0, "  x_m = \"front\"");
    assert_err(
        &err(&t),
        line(&t, "x_m = \"front\"", 0),
        "units[0].axles[0].x_m",
        &["found `\"front\"`", "expected a finite number, m"],
    );
    let t = edit(BASE, "tyres_per_side", 0, "  tyres_per_side = 2.0");
    assert_err(
        &err(&t),
        line(&t, "tyres_per_side = 2.0", 0),
        "units[0].axles[1].tyres_per_side",
        &["found `2.0`", "a whole number, 1 or 2 (dual)"],
    );
    let t = edit(BASE, "name = \"semitrailer\"", 0, "name = 2");
    assert_err(
        &err(&t),
        line(&t, "name = 2", 0),
        "units[1].name",
        &["found `2`", "free text (a TOML string in quotes)"],
    );
    let t = edit(BASE, "load_sharing_group", 0, "  load_sharing_group = true");
    assert_err(
        &err(&t),
        line(&t, "load_sharing_group = true", 0),
        "units[1].axles[0].load_sharing_group",
        &["found `true`", "free text"],
    );
    let t = edit(BASE, "cg_height_m = 2.0", 0, "cg_height_m = nan");
    assert_err(
        &err(&t),
        line(&t, "cg_height_m = nan", 0),
        "units[1].cg_height_m",
        &["found `nan`", "a finite number, m"],
    );
    // `[units]` (one table) where an array of tables is meant.
    let t = "[units]\nmass_kg = 1.0\n";
    assert_err(
        &err(t),
        1,
        "units",
        &[
            "found `a table`",
            "an array of tables, one [[units]] header each",
        ],
    );
}

#[test]
fn a_syntax_error_names_its_line() {
    let t = edit(BASE, "mass_kg = 700.0", 0, "  mass_kg = = 700.0");
    let e = err(&t);
    let want = format!("v.toml:{}: TOML syntax error", line(&t, "= = 700", 0));
    assert!(e.starts_with(&want), "{e}");
}

// ------------------------------------------------------------ layout checks

#[test]
fn every_unit_has_an_axle() {
    // Drop the semitrailer's two axles: lines from its first [[units.axles]] to [[couplings]].
    let from = line(BASE, "[[units.axles]]", 2) - 1;
    let to = line(BASE, "[[couplings]]", 0) - 1;
    let lines: Vec<&str> = BASE.lines().collect();
    let t = [&lines[..from], &lines[to..]].concat().join("\n");
    assert_err(
        &err(&t),
        line(&t, "[[units]]", 1),
        "units[1].axles",
        &["at least one axle", "not in this [[units]] table"],
    );
}

#[test]
fn couplings_are_one_fewer_than_units() {
    let from = line(BASE, "[[couplings]]", 0) - 1;
    let t: String = BASE.lines().take(from).map(|l| format!("{l}\n")).collect();
    let e = err(&t);
    assert_err(
        &e,
        1,
        "couplings",
        &["exactly one coupling per pair of consecutive units (1 for 2 units)"],
    );
    let t = format!(
        "{BASE}\n[[couplings]]\nfront_x_m = -2.0\nrear_x_m = 4.5\nheight_m = 1.25\nroll_stiffness_n_m_per_rad = 5.0e6\n"
    );
    assert_err(
        &err(&t),
        line(&t, "[[couplings]]", 0),
        "couplings",
        &["found 2 entries", "(1 for 2 units)"],
    );
}

#[test]
fn a_load_sharing_group_has_two_axles_with_equal_springs() {
    let t = edit(
        BASE,
        "load_sharing_group",
        1,
        "  load_sharing_group = \"other\"",
    );
    assert_err(
        &err(&t),
        line(&t, "load_sharing_group = \"tandem\"", 0),
        "units[1].axles[0].load_sharing_group",
        &[
            "found `\"tandem\"`",
            "a group of two or more axles of one unit",
        ],
    );
    let t = edit(BASE, "spring_n_per_m", 3, "  spring_n_per_m = 3.5e5");
    assert_err(
        &err(&t),
        line(&t, "spring_n_per_m = 3.5e5", 1),
        "units[1].axles[1].spring_n_per_m",
        &[
            "found `3.5e5`",
            "the same spring as the other axles of load-sharing group \"tandem\"",
        ],
    );
    // Groups are per unit: the same name on another unit's axle is another group.
    let t = edit(
        BASE,
        "damping_n_s_per_m = 16000.0",
        0,
        "  damping_n_s_per_m = 16000.0\n  load_sharing_group = \"tandem\"",
    );
    assert_err(
        &err(&t),
        line(&t, "load_sharing_group = \"tandem\"", 0),
        "units[0].axles[1].load_sharing_group",
        &["two or more axles of one unit"],
    );
}

/// A vehicle unstable in roll says which unit, when one tips over on its own
/// axles, and each unit's overturning moment when only the coupled vehicle does.
#[test]
fn a_vehicle_unstable_in_roll_names_its_units() {
    let t = edit(BASE, "cg_height_m = 2.0", 0, "cg_height_m = 12.0");
    // m·g·(h − h_r): 7000·9.81·(1.15 − 0.65) = 34 335 and 25 000·9.81·(12 − 0.7)
    // = 2 771 325 N·m/rad.
    assert_err(
        &err(&t),
        line(&t, "[[units]]", 0),
        "units",
        &[
            "(tractor 34335, semitrailer 2771325 N·m/rad",
            "the coupled vehicle does not",
        ],
    );
}

#[test]
fn axles_and_units_have_names_of_their_own() {
    // The semitrailer's second axle named as the tractor's drive axle: forces.csv
    // would have two `drive_left_n` columns.
    let t = edit(BASE, "name = \"t2\"", 0, "  name = \"drive\"");
    assert_err(
        &err(&t),
        line(&t, "name = \"drive\"", 1),
        "units[1].axles[1].name",
        &["found `\"drive\"`", "units[0].axles[1] has it"],
    );
    let t = edit(BASE, "name = \"semitrailer\"", 0, "name = \"tractor\"");
    assert_err(
        &err(&t),
        line(&t, "name = \"tractor\"", 1),
        "units[1].name",
        &["a name of its own (units[0] has it)"],
    );
}

#[test]
fn axles_are_front_to_back_within_a_unit_and_along_the_vehicle() {
    let t = edit(BASE, "x_m = -4.0", 0, "  x_m = -2.5");
    assert_err(
        &err(&t),
        line(&t, "x_m = -2.5", 0),
        "units[1].axles[1].x_m",
        &[
            "found `-2.5`",
            "axles front to back",
            "below the axle before it",
        ],
    );
    // The semitrailer's first axle ahead of the tractor's drive axle.
    // (its station: −2.0 − 4.5 + 4.2 = −2.3 m, ahead of the drive axle's −2.6 m).
    let t = edit(BASE, "x_m = -2.7", 0, "  x_m = 4.2");
    assert_err(
        &err(&t),
        line(&t, "x_m = 4.2", 0),
        "units[1].axles[0].x_m",
        &["found `4.2`", "along the whole vehicle"],
    );
}

#[test]
fn dampers_are_one_coefficient_or_the_pair() {
    let t = edit(
        BASE,
        "damping_compression_n_s_per_m",
        0,
        "  damping_compression_n_s_per_m = 8000.0\n  damping_n_s_per_m = 12000.0",
    );
    assert_err(
        &err(&t),
        line(&t, "damping_extension_n_s_per_m", 0),
        "units[1].axles[0].damping_extension_n_s_per_m",
        &["either damping_n_s_per_m or the extension/compression pair, not both"],
    );
    let t = edit(BASE, "damping_compression_n_s_per_m", 0, "");
    assert_err(
        &err(&t),
        line(&t, "[[units.axles]]", 2),
        "units[1].axles[0].damping_compression_n_s_per_m",
        &[
            "found nothing",
            "the compression damping with the extension one",
        ],
    );
    let t = edit(BASE, "damping_n_s_per_m", 0, "");
    assert_err(
        &err(&t),
        line(&t, "[[units.axles]]", 0),
        "units[0].axles[0].damping_n_s_per_m",
        &["found nothing", "the damping per side"],
    );
}

#[test]
fn values_are_checked_on_their_line() {
    let t = edit(BASE, "mass_kg = 800.0", 1, "  mass_kg = -800.0");
    assert_err(
        &err(&t),
        line(&t, "mass_kg = -800.0", 0),
        "units[1].axles[1].mass_kg",
        &["found `-800.0`", "a value > 0"],
    );
    let t = edit(BASE, "tyres_per_side", 0, "  tyres_per_side = 3");
    assert_err(
        &err(&t),
        line(&t, "tyres_per_side = 3", 0),
        "units[0].axles[1].tyres_per_side",
        &["found `3`", "1 or 2 (dual)"],
    );
    // Duals without their spacing: the key is absent, so the axle's table line.
    let t = edit(BASE, "dual_spacing_m", 0, "");
    assert_err(
        &err(&t),
        line(&t, "[[units.axles]]", 1),
        "units[0].axles[1].dual_spacing_m",
        &[
            "found nothing",
            "centre-to-centre spacing of the dual tyres",
        ],
    );
    let t = edit(BASE, "dual_spacing_m", 0, "  dual_spacing_m = 2.0");
    assert_err(
        &err(&t),
        line(&t, "dual_spacing_m = 2.0", 0),
        "units[0].axles[1].dual_spacing_m",
        &["under twice the half track"],
    );
    let t = edit(BASE, "cg_height_m = 1.15", 0, "cg_height_m = 0.6");
    assert_err(
        &err(&t),
        line(&t, "cg_height_m = 0.6", 0),
        "units[0].cg_height_m",
        &["a CG above the roll axis"],
    );
    let t = edit(
        BASE,
        "cornering_coefficient_per_rad",
        0,
        "cornering_coefficient_per_rad = 0",
    );
    assert_err(
        &err(&t),
        2,
        "cornering_coefficient_per_rad",
        &["a value > 0"],
    );
    let t = edit(BASE, "height_m = 1.25", 0, "height_m = -1.0");
    assert_err(
        &err(&t),
        line(&t, "height_m = -1.0", 0),
        "couplings[0].height_m",
        &["a value ≥ 0"],
    );
}

// ------------------------------------------------------------ the flat form

#[test]
fn the_flat_form_reads_as_one_unit_with_a_name() {
    assert_eq!(parse_vehicle("").unwrap(), Vehicle::default());
    let v = parse_vehicle("name = \"heavier\"\nm_s = 15000\n").unwrap();
    assert_eq!(v.name, "heavier");
    let want = VehicleParams {
        m_s: 15000.0,
        ..VehicleParams::default()
    };
    assert_eq!(
        Vehicle {
            name: String::new(),
            ..v
        },
        Vehicle::from(&want)
    );
    // The flat form's own errors, unchanged.
    assert_err(
        &err("m_s = 1\n\nm_x = 3\n"),
        3,
        "m_x",
        &["found `m_x = 3`", "did you mean `m_s`?"],
    );
    assert_err(&err("name = 3\n"), 1, "name", &["free text"]);
    assert_err(
        &err("[[unit]]\nmass_kg = 1\n"),
        1,
        "unit",
        &["did you mean `units`?"],
    );
}

// ------------------------------------------------------------ presets, twin, templates

#[test]
fn the_paper_preset_is_the_flat_default_field_for_field() {
    let twin = presets::get("paper-4x2").unwrap();
    assert_eq!(twin, Vehicle::from(&VehicleParams::default()));
    assert_eq!(twin, parse_vehicle("").unwrap());
    assert_eq!(
        presets::get("paper-4x2").unwrap().units[0].roll_axis_height_m,
        VehicleParams::default().h1_m()
    );
}

#[test]
fn every_preset_parses_and_validates() {
    assert_eq!(
        presets::names(),
        [
            "paper-4x2",
            "rigid-6x4",
            "tractor-semitrailer-3s3",
            "b-double"
        ]
    );
    let shape = [(1, 2), (1, 3), (2, 6), (3, 9)];
    for (name, (units, axles)) in presets::names().into_iter().zip(shape) {
        let v = presets::get(name).unwrap();
        v.validate().unwrap();
        assert_eq!((v.units.len(), v.axles().len()), (units, axles), "{name}");
        // The file under vehicles/ is the embedded one.
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../vehicles")
            .join(format!("{name}.toml"));
        assert_eq!(load_vehicle(&path).unwrap(), v, "{name}");
    }
    let v = presets::get("rigid-6x4").unwrap();
    assert!(v.is_nonlinear(), "the leaf tandem has friction");
    let t = &v.units[0].axles[1];
    assert_eq!(
        (t.tyres_per_side, t.load_sharing_group.as_str()),
        (2, "tandem")
    );
}

#[test]
fn every_preset_key_is_commented() {
    for p in presets::PRESETS {
        for (n, l) in p.text.lines().enumerate() {
            let l = l.trim();
            if l.contains('=') && !l.starts_with('#') {
                assert!(
                    l.contains('#'),
                    "vehicles/{}.toml:{}: no comment: {l}",
                    p.name,
                    n + 1
                );
            }
        }
    }
}

#[test]
fn every_template_reads_back_to_its_preset() {
    assert_eq!(
        presets::layouts(),
        ["rigid-4x2", "rigid-6x4", "tractor-semitrailer", "b-double"]
    );
    for p in presets::PRESETS {
        let t = presets::template(p.layout).unwrap();
        assert!(t.starts_with("# roadwear vehicle file"), "{}", p.layout);
        assert_eq!(parse_vehicle(&t).unwrap(), presets::get(p.name).unwrap());
    }
    assert!(presets::template("rigid-8x4").is_none());
}

#[test]
fn resolve_takes_a_path_or_a_preset() {
    assert_eq!(
        resolve_vehicle("b-double").unwrap(),
        presets::get("b-double").unwrap()
    );
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("truck.toml");
    std::fs::write(&file, "m_s = 15000\n").unwrap();
    assert_eq!(
        resolve_vehicle(file.to_str().unwrap()).unwrap().units[0].mass_kg,
        15000.0
    );
    // A file's errors name the file.
    std::fs::write(&file, "m_s = -1\n").unwrap();
    let e = resolve_vehicle(file.to_str().unwrap())
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with(&format!("{}:1: field `m_s`", file.display())),
        "{e}"
    );
    // Neither a file nor a preset.
    let e = resolve_vehicle("rigid-6x5").unwrap_err();
    assert!(e.is_read_failure());
    let e = e.to_string();
    assert!(
        e.starts_with(
            "rigid-6x5: cannot read: no such file or preset; presets: paper-4x2, rigid-6x4,"
        ),
        "{e}"
    );
    assert!(e.contains("(did you mean `rigid-6x4`?)"), "{e}");
}

#[test]
fn errors_are_structured() {
    let t = edit(BASE, "roll_stiffness_n_m_per_rad", 0, "");
    match parse_vehicle(&t).unwrap_err() {
        FileError {
            path: None,
            line: Some(l),
            problem:
                Problem::Field {
                    field,
                    found: Found::Nothing,
                    ..
                },
        } => {
            assert_eq!(l, line(&t, "[[couplings]]", 0));
            assert_eq!(field, "couplings[0].roll_stiffness_n_m_per_rad");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn only_the_flat_layout_converts_back_to_flat_parameters() {
    use roadwear_io::vehicle_file::as_flat;
    assert_eq!(
        as_flat(&presets::get("paper-4x2").unwrap()),
        Some(VehicleParams::default())
    );
    let p = VehicleParams {
        m_s: 15000.0,
        e_s: 0.1,
        h1f: 0.7,
        ..VehicleParams::default()
    };
    let mut v = Vehicle::from(&p);
    v.units[0].axles[0].name = "steer".into();
    assert_eq!(as_flat(&v), Some(p));
    v.units[0].axles[1].friction_n = 100.0;
    assert_eq!(as_flat(&v), None);
    for name in ["rigid-6x4", "tractor-semitrailer-3s3", "b-double"] {
        assert_eq!(as_flat(&presets::get(name).unwrap()), None, "{name}");
    }
}

/// The key path of the `n`th line of BASE that sets a key, and that key: the
/// tables are counted as the reader counts them.
fn key_paths(text: &str) -> Vec<(usize, String, String)> {
    let (mut units, mut axles, mut couplings) = (-1i32, -1i32, -1i32);
    let mut table = String::new();
    let mut out = Vec::new();
    for (n, l) in text.lines().enumerate() {
        let l = l.trim();
        match l {
            "[[units]]" => {
                units += 1;
                axles = -1;
                table = format!("units[{units}].");
            }
            "[[units.axles]]" => {
                axles += 1;
                table = format!("units[{units}].axles[{axles}].");
            }
            "[[couplings]]" => {
                couplings += 1;
                table = format!("couplings[{couplings}].");
            }
            _ => {
                if let Some((k, _)) = l.split_once(" = ") {
                    out.push((n + 1, format!("{table}{k}"), k.to_string()));
                }
            }
        }
    }
    out
}

#[test]
fn a_wrong_type_on_any_key_is_reported_on_its_line() {
    for (line_no, path, key) in key_paths(BASE) {
        let bad = if key.contains("name") || key == "load_sharing_group" {
            "1.5"
        } else {
            "\"x\""
        };
        let lines: Vec<String> = BASE
            .lines()
            .enumerate()
            .map(|(n, l)| {
                if n + 1 == line_no {
                    format!("{key} = {bad}")
                } else {
                    l.to_string()
                }
            })
            .collect();
        let e = err(&lines.join("\n"));
        assert_err(&e, line_no, &path, &[&format!("found `{bad}`")]);
    }
}

#[test]
fn a_missing_required_key_is_reported_at_its_tables_line() {
    // Keys without a default (VEHICLE_FILE.md), per table.
    let required = [
        "units",
        "mass_kg",
        "roll_inertia_kg_m2",
        "pitch_inertia_kg_m2",
        "cg_height_m",
        "roll_axis_height_m",
        "x_m",
        "half_track_m",
        "half_spring_track_m",
        "roll_centre_height_m",
        "tyre_stiffness_n_per_m",
        "spring_n_per_m",
        "front_x_m",
        "rear_x_m",
        "height_m",
        "roll_stiffness_n_m_per_rad",
    ];
    for (line_no, path, key) in key_paths(BASE) {
        if !required.contains(&key.as_str()) {
            continue;
        }
        let lines: Vec<&str> = BASE.lines().collect();
        let header = (0..line_no - 1)
            .rev()
            .find(|&n| lines[n].trim().starts_with("[["))
            .unwrap()
            + 1;
        let t: Vec<&str> = lines
            .iter()
            .enumerate()
            .filter(|(n, _)| n + 1 != line_no)
            .map(|(_, l)| *l)
            .collect();
        let e = err(&t.join("\n"));
        assert_err(&e, header, &path, &["found nothing", "required in"]);
    }
}

#[test]
fn a_vehicle_written_by_serde_reads_back() {
    // The reader accepts whatever the types can hold, in TOML as serde writes it.
    for name in presets::names() {
        let v = presets::get(name).unwrap();
        let text = toml::to_string(&v).unwrap();
        assert_eq!(parse_vehicle(&text).unwrap(), v, "{name}\n{text}");
    }
}

mod mutations {
    use super::*;
    use proptest::prelude::*;

    /// Values a careless edit might leave in place of any value of a preset file.
    fn token() -> impl Strategy<Value = String> {
        prop_oneof![
            Just("-1.0".to_string()),
            Just("0".to_string()),
            Just("nan".to_string()),
            Just("inf".to_string()),
            Just("\"x\"".to_string()),
            Just("true".to_string()),
            Just("[1, 2]".to_string()),
            Just("{ a = 1 }".to_string()),
            Just("= 3".to_string()),
            Just("1e400".to_string()),
            (-1.0e7f64..1.0e7).prop_map(|x| format!("{x:?}")),
            (0i64..5).prop_map(|n| n.to_string()),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(400))]

        /// Any value of any preset replaced by anything: never a panic; a refusal
        /// is one line naming the file and a line of it; an acceptance is a
        /// valid vehicle that serde writes and the reader reads back.
        #[test]
        fn any_edit_is_read_or_refused_on_a_line(
            preset in 0usize..4,
            at in 0usize..1000,
            with in token(),
        ) {
            let text = presets::PRESETS[preset].text;
            let lines: Vec<&str> = text.lines().collect();
            let keyed: Vec<usize> = (0..lines.len())
                .filter(|&n| !lines[n].trim_start().starts_with('#') && lines[n].contains(" = "))
                .collect();
            let n = keyed[at % keyed.len()];
            let (key, _) = lines[n].split_once(" = ").unwrap();
            let mut edited: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
            edited[n] = format!("{key} = {with}");
            let edited = edited.join("\n");
            match parse_vehicle(&edited) {
                Ok(v) => {
                    prop_assert!(v.validate().is_ok());
                    let back = parse_vehicle(&toml::to_string(&v).unwrap()).unwrap();
                    prop_assert_eq!(back, v);
                }
                Err(e) => {
                    let msg = e.clone().in_file(Path::new("v.toml")).to_string();
                    prop_assert!(!msg.contains('\n'), "{}", msg);
                    let l = e.line.unwrap_or(0);
                    prop_assert!((1..=lines.len()).contains(&l), "{}", msg);
                    prop_assert!(msg.starts_with(&format!("v.toml:{l}: ")), "{}", msg);
                }
            }
        }
    }
}
