//! `roadwear road …` end to end: the binary, its files, its exit codes.

use std::path::{Path, PathBuf};
use std::process::Output;

use crate::util::{run as roadwear, stderr, stdout};

fn p(path: &Path) -> &str {
    path.to_str().expect("temp paths are UTF-8")
}

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// A successful run; otherwise fail with its stderr.
fn ok(args: &[&str]) -> Output {
    let o = roadwear(args);
    assert!(
        o.status.success(),
        "roadwear {args:?} failed: {}",
        stderr(&o)
    );
    o
}

/// Exit code 2, one `roadwear: error:` line on stderr, no panic; returns that line.
fn bad_input(args: &[&str]) -> String {
    let o = roadwear(args);
    let err = stderr(&o);
    assert_eq!(
        o.status.code(),
        Some(2),
        "roadwear {args:?}: expected exit 2, stderr: {err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "one line expected: {err:?}"
    );
    assert!(err.starts_with("roadwear: error: "), "{err}");
    err
}

fn generate(out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "road",
        "generate",
        "--iri",
        "2.5",
        "--seed",
        "7",
        "--out",
        p(out),
    ];
    args.extend_from_slice(extra);
    ok(&args)
}

fn analyze_json(file: &Path) -> serde_json::Value {
    let o = ok(&["road", "analyze", p(file), "--json"]);
    serde_json::from_str(&stdout(&o)).expect("analyze --json prints JSON")
}

#[test]
fn generated_road_has_the_requested_iri() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["road.csv", "road.erd"] {
        let path = dir.path().join(name);
        let o = generate(&path, &[]);
        let summary = stdout(&o);
        assert_eq!(summary.trim_end().lines().count(), 1, "{summary}");
        assert!(summary.contains("left 2.500 m/km"), "{summary}");
        let j = analyze_json(&path);
        let left = &j["tracks"][0];
        assert_eq!(left["name"], "left");
        // MODEL.md 2.2: scaled so the left IRI over the evaluated section is the target
        let iri = left["iri_m_per_km"].as_f64().unwrap();
        assert_eq!(format!("{iri:.3}"), "2.500", "{j}");
        // defaults: lead-in 100 m, length 1000 m, dx 0.05 m
        assert_eq!(j["section_m"][0].as_f64(), Some(100.0));
        assert_eq!(j["section_m"][1].as_f64(), Some(1100.0));
        assert_eq!(j["dx_m"].as_f64(), Some(0.05));
        let tracks = j["tracks"].as_array().unwrap();
        assert_eq!(tracks.len(), 2);
        for t in tracks {
            for key in [
                "iri_m_per_km",
                "gd0_m3",
                "waviness",
                "gd0_fitted_w_m3",
                "waviness_fitted",
            ] {
                assert!(t[key].as_f64().is_some_and(f64::is_finite), "{key} in {t}");
            }
            assert_eq!(t["waviness"].as_f64(), Some(2.0));
            let class = t["iso_class"].as_str().unwrap();
            assert!(("A"..="H").contains(&class) && class.len() == 1, "{class}");
            // 10 segments of 100 m over [100, 1100]
            let segs = t["segments"].as_array().unwrap();
            assert_eq!(segs.len(), 10, "{t}");
            assert!((segs[0]["from_m"].as_f64().unwrap() - 100.0).abs() < 1e-9);
            assert!((segs[9]["to_m"].as_f64().unwrap() - 1100.0).abs() < 1e-9);
        }
    }
}

#[test]
fn analyze_table_section_and_segment_flags() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("road.csv");
    generate(&path, &[]);
    let o = ok(&["road", "analyze", p(&path)]);
    let table = stdout(&o);
    for want in ["IRI", "class", "left", "right", "coherence", "segment"] {
        assert!(table.contains(want), "{want} missing in\n{table}");
    }
    let o = ok(&[
        "road",
        "analyze",
        p(&path),
        "--json",
        "--section",
        "200:700",
        "--segment",
        "250",
    ]);
    let j: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(j["section_m"][0].as_f64(), Some(200.0));
    assert_eq!(j["section_m"][1].as_f64(), Some(700.0));
    assert_eq!(j["tracks"][0]["segments"].as_array().unwrap().len(), 2);
    // outside the profile: bad input
    let err = bad_input(&["road", "analyze", p(&path), "--section", "0:5000"]);
    assert!(err.contains("section"), "{err}");
}

#[test]
fn same_seed_gives_byte_identical_files() {
    let dir = tempfile::tempdir().unwrap();
    for ext in ["csv", "erd"] {
        let a = dir.path().join(format!("a.{ext}"));
        let b = dir.path().join(format!("b.{ext}"));
        let c = dir.path().join(format!("c.{ext}"));
        generate(&a, &[]);
        generate(&b, &[]);
        ok(&[
            "road",
            "generate",
            "--iri",
            "2.5",
            "--seed",
            "8",
            "--out",
            p(&c),
        ]);
        let (a, b, c) = (
            std::fs::read(a).unwrap(),
            std::fs::read(b).unwrap(),
            std::fs::read(c).unwrap(),
        );
        assert!(a == b, "same seed, different {ext} files");
        assert!(a != c, "different seeds, same {ext} file");
    }
}

#[test]
fn generated_csv_and_erd_hold_the_same_profile() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("r.csv");
    let erd = dir.path().join("r.erd");
    generate(&csv, &["--length", "200", "--lead-in", "20"]);
    generate(&erd, &["--length", "200", "--lead-in", "20"]);
    let a = roadwear_cli::formats::read_profile(&csv).unwrap();
    let b = roadwear_cli::formats::read_profile(&erd).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.section_m, Some((20.0, 220.0)));
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(
        text.starts_with("# roadwear road profile\n# title: "),
        "{}",
        &text[..200]
    );
    assert!(text.contains("# section_m: 20 220\n"));
    assert!(text.contains("--seed 7"));
}

#[test]
fn other_roughness_flags() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("c.csv");
    ok(&[
        "road",
        "generate",
        "--class",
        "c",
        "--length",
        "300",
        "--dx",
        "0.1",
        "--coherence",
        "independent",
        "--out",
        p(&path),
    ]);
    let j = analyze_json(&path);
    assert_eq!(j["dx_m"].as_f64(), Some(0.1));
    let path = dir.path().join("g.erd");
    ok(&[
        "road",
        "generate",
        "--gd0",
        "64e-6",
        "--waviness",
        "2.5",
        "--track-width",
        "1.8",
        "--out",
        p(&path),
    ]);
    analyze_json(&path);
}

#[test]
fn existing_output_needs_force() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("road.csv");
    generate(&path, &[]);
    let before = std::fs::read(&path).unwrap();
    let err = bad_input(&[
        "road",
        "generate",
        "--iri",
        "3",
        "--seed",
        "1",
        "--out",
        p(&path),
    ]);
    assert!(err.contains("--force") && err.contains("road.csv"), "{err}");
    assert_eq!(std::fs::read(&path).unwrap(), before, "file was touched");
    ok(&[
        "road",
        "generate",
        "--iri",
        "3",
        "--seed",
        "1",
        "--out",
        p(&path),
        "--force",
    ]);
    assert_ne!(std::fs::read(&path).unwrap(), before);
    // no temporary files left in the directory
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, vec!["road.csv".to_string()]);
}

#[test]
fn psd_plots_are_written_as_svg_and_png() {
    let dir = tempfile::tempdir().unwrap();
    let road = dir.path().join("road.csv");
    generate(&road, &[]);
    let svg = dir.path().join("psd.svg");
    let png = dir.path().join("psd.png");
    ok(&["road", "analyze", p(&road), "--plot", p(&svg)]);
    ok(&["road", "analyze", p(&road), "--json", "--plot", p(&png)]);
    let s = std::fs::read_to_string(&svg).unwrap();
    assert!(s.contains("<svg"), "not an SVG");
    assert!(
        s.contains("cycles/m") && s.contains("left PSD") && s.contains("coherence"),
        "labels missing"
    );
    let b = std::fs::read(&png).unwrap();
    assert!(b.len() > 1000);
    assert!(b.starts_with(b"\x89PNG\r\n\x1a\n"), "not a PNG");
    // an existing plot is kept without --force
    let err = bad_input(&["road", "analyze", p(&road), "--plot", p(&png)]);
    assert!(err.contains("--force"), "{err}");
    ok(&["road", "analyze", p(&road), "--plot", p(&png), "--force"]);
    bad_input(&[
        "road",
        "analyze",
        p(&road),
        "--plot",
        p(&dir.path().join("psd.pdf")),
    ]);
}

#[test]
fn ltpp_erd_of_20_samples_gets_iri_and_says_what_is_left_out() {
    // 20 samples (0.475 m) are too few for a spectrum but enough for the IRI
    // filter (K = 10, two steps): the IRI, nulls for the rest, and notes.
    let o = ok(&["road", "analyze", p(&data("ltpp_3ch.erd")), "--json"]);
    let j: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let t = &j["tracks"][0];
    assert!(
        t["iri_m_per_km"].as_f64().is_some_and(f64::is_finite),
        "{j}"
    );
    for key in [
        "gd0_m3",
        "iso_class",
        "waviness",
        "gd0_fitted_w_m3",
        "waviness_fitted",
    ] {
        assert!(t[key].is_null(), "{key} in {t}");
    }
    let notes = j["notes"].to_string();
    assert!(notes.contains("no spectrum"), "{notes}");
    // Three unnamed channels: which two were used is said, on stderr too.
    assert!(notes.contains("the file has 3"), "{notes}");
    assert!(stderr(&o).contains("roadwear: warning:"), "{}", stderr(&o));
}

/// Write `text` to `dir/name` and check `road analyze` rejects it naming the file and line.
fn rejects(dir: &Path, name: &str, text: &str, line: usize, field: &str) {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    let err = bad_input(&["road", "analyze", p(&path)]);
    let want = format!("{}:{line}: field `{field}`", path.display());
    assert!(err.contains(&want), "expected `{want}` in: {err}");
}

const ERD_OK: &str = "ERDFILEV2.00
      2,      3,     -1,      1,      4,       0.0250,     -1,
TITLE   test
UNITSNAMmm      mm
XUNITS  m
END
1, 2
3, 4
5, 6
";

#[test]
fn bad_profile_files_exit_2_naming_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let head = "# c\ndistance_m,left_m,right_m\n0,1,2\n";
    rejects(d, "nan.csv", &format!("{head}0.05,NaN,2\n"), 4, "left_m");
    rejects(d, "inf.csv", &format!("{head}0.05,1,inf\n"), 4, "right_m");
    rejects(d, "missing.csv", &format!("{head}0.05,1\n"), 4, "right_m");
    rejects(d, "extra.csv", &format!("{head}0.05,1,2,3\n"), 4, "columns");
    rejects(
        d,
        "uneven.csv",
        &format!("{head}0.05,1,2\n0.2,1,2\n"),
        5,
        "distance_m",
    );
    rejects(
        d,
        "decreasing.csv",
        &format!("{head}0.05,1,2\n0.05,1,2\n"),
        5,
        "distance_m",
    );
    rejects(d, "header.csv", "dist,z\n0,1\n1,2\n", 1, "header");
    rejects(d, "empty.csv", "", 1, "header");
    rejects(d, "onerow.csv", "distance_m,elevation_m\n0,1\n", 2, "rows");
    rejects(d, "text.csv", &format!("{head}0.05,abc,2\n"), 4, "left_m");
    rejects(
        d,
        "count_more.erd",
        &ERD_OK.replace("      3,", "      4,"),
        9,
        "samples",
    );
    rejects(
        d,
        "count_less.erd",
        &format!("{ERD_OK}7, 8\n"),
        10,
        "samples",
    );
    rejects(
        d,
        "unit.erd",
        &ERD_OK.replace("UNITSNAMmm      mm", "UNITSNAMmm      parsec"),
        4,
        "UNITSNAM (channel 2)",
    );
    rejects(
        d,
        "units_count.erd",
        &ERD_OK.replace("UNITSNAMmm      mm", "UNITSNAMmm"),
        4,
        "UNITSNAM",
    );
    rejects(
        d,
        "magic.erd",
        &ERD_OK
            .replace("ERDFILEV2.00", "ERDFILE")
            .replacen("ERDFILE", "PROFILE", 1),
        1,
        "magic",
    );
    rejects(d, "row.erd", &ERD_OK.replace("3, 4", "3"), 8, "channel 2");
    rejects(
        d,
        "nan.erd",
        &ERD_OK.replace("3, 4", "3, nan"),
        8,
        "channel 2",
    );
    rejects(
        d,
        "line2.erd",
        &ERD_OK.replace("0.0250", "zero"),
        2,
        "spacing (line 2, field 6)",
    );
}

#[test]
fn unreadable_files_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let err = bad_input(&["road", "analyze", p(dir.path())]);
    assert!(err.contains("is a directory"), "{err}");
    let missing = dir.path().join("nope.csv");
    let err = bad_input(&["road", "analyze", p(&missing)]);
    assert!(err.contains("nope.csv"), "{err}");
}

#[test]
fn bad_flags_exit_2_on_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.csv");
    let o = p(&out);
    let txt = dir.path().join("r.txt");
    let no_dir = dir.path().join("no/such/dir/r.csv");
    let cases: &[&[&str]] = &[
        &["road", "generate", "--iri", "2", "--dx", "0", "--out", o],
        &["road", "generate", "--iri", "-1", "--out", o],
        &["road", "generate", "--iri", "nan", "--out", o],
        &["road", "generate", "--class", "Z", "--out", o],
        &["road", "generate", "--iri", "2", "--class", "B", "--out", o],
        &["road", "generate", "--out", o],
        &["road", "generate", "--iri", "2"],
        &[
            "road", "generate", "--iri", "2", "--length", "-5", "--out", o,
        ],
        &[
            "road",
            "generate",
            "--iri",
            "2",
            "--lead-in",
            "-1",
            "--out",
            o,
        ],
        &["road", "generate", "--iri", "2", "--seed", "x", "--out", o],
        &[
            "road",
            "generate",
            "--iri",
            "2",
            "--coherence",
            "sideways",
            "--out",
            o,
        ],
        &["road", "generate", "--iri", "2", "--out", p(&txt)],
        &["road", "generate", "--iri", "2", "--out", p(&no_dir)],
        &["road", "analyze", o, "--segment", "0"],
        &["road", "analyze", o, "--section", "5:1"],
        &["road", "analyze", o, "--section", "x"],
        &["road", "analyse"],
        &["road", "generate", "--iri", "2", "--bogus", "--out", o],
    ];
    for args in cases {
        let err = bad_input(args);
        assert!(err.len() < 400, "{err}");
    }
    assert!(bad_input(cases[0]).contains("--dx"));
    assert!(bad_input(cases[3]).contains("--class"));
    assert!(!out.exists(), "nothing written on bad flags");
}

#[test]
fn help_and_version_succeed() {
    let o = ok(&["--help"]);
    assert!(stdout(&o).contains("road"));
    let o = ok(&["road", "generate", "--help"]);
    let help = stdout(&o);
    for flag in [
        "--iri",
        "--class",
        "--gd0",
        "--waviness",
        "--dx",
        "--seed",
        "--force",
        "--out",
    ] {
        assert!(help.contains(flag), "{flag} missing in help");
    }
    assert!(help.contains("[default: 0.05]"), "{help}");
    ok(&["--version"]);
}

// ---------------------------------------------------------------------------
// Issue 9: short and odd profiles, channels, truthful messages
// ---------------------------------------------------------------------------

/// An independent IRI (MODEL.md 2.4, ASTM E1926): the 250 mm moving-average slope
/// held over each interval, the golden car integrated by RK4 with 200 substeps
/// per interval from [s0, 0, s0, 0], s0 the slope from the first sample to the one
/// 11 m on — or, for a profile shorter than 11 m, to its last sample.
fn reference_iri(y: &[f64], dx: f64) -> f64 {
    let (k1, k2, c, mu, v) = (653.0, 63.3, 6.0, 0.15, 80.0 / 3.6);
    let k = ((0.25 / dx).round() as usize).max(1);
    let i11 = ((11.0 / dx).round() as usize).min(y.len() - 1);
    let s0 = (y[i11] - y[0]) / (i11 as f64 * dx);
    let f = |x: [f64; 4], u: f64| {
        let spring = k2 * (x[0] - x[2]) + c * (x[1] - x[3]);
        [x[1], -spring, x[3], (spring - k1 * (x[2] - u)) / mu]
    };
    let substeps = 200;
    let h = dx / v / substeps as f64;
    let mut x = [s0, 0.0, s0, 0.0];
    let steps = y.len() - k;
    let mut sum = 0.0;
    for i in 0..steps {
        let u = (y[i + k] - y[i]) / (k as f64 * dx);
        for _ in 0..substeps {
            let add = |a: [f64; 4], b: [f64; 4], s: f64| {
                [
                    a[0] + s * b[0],
                    a[1] + s * b[1],
                    a[2] + s * b[2],
                    a[3] + s * b[3],
                ]
            };
            let a1 = f(x, u);
            let a2 = f(add(x, a1, h / 2.0), u);
            let a3 = f(add(x, a2, h / 2.0), u);
            let a4 = f(add(x, a3, h), u);
            for r in 0..4 {
                x[r] += h / 6.0 * (a1[r] + 2.0 * a2[r] + 2.0 * a3[r] + a4[r]);
            }
        }
        sum += (x[0] - x[2]).abs();
    }
    1000.0 * sum / steps as f64
}

/// A survey-style profile: absolute elevation 1234.5 m, a 2 % grade, and a sinusoid of
/// amplitude `amp` and wavelength `lambda` on the left (the right: half the amplitude).
fn survey_csv(path: &Path, length_m: f64, dx: f64, amp: f64, lambda: f64) -> (Vec<f64>, Vec<f64>) {
    let n = (length_m / dx).round() as usize + 1;
    let x = |i: usize| i as f64 * dx;
    let shape = |i: usize| (2.0 * std::f64::consts::PI * x(i) / lambda).sin();
    let left: Vec<f64> = (0..n)
        .map(|i| 1234.5 + 0.02 * x(i) + amp * shape(i))
        .collect();
    let right: Vec<f64> = (0..n)
        .map(|i| 1234.5 + 0.02 * x(i) + 0.5 * amp * shape(i))
        .collect();
    let mut text = String::from("distance_m,left_m,right_m\n");
    for i in 0..n {
        text.push_str(&format!("{:.3},{},{}\n", x(i), left[i], right[i]));
    }
    std::fs::write(path, text).unwrap();
    (left, right)
}

#[test]
fn short_wtp46_profile_gets_iri_without_spectrum() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("wtp46_5m.csv");
    // 5 m at 0.25 m (WTP-46 rod-and-level style): 21 samples, K = 1.
    let (left, right) = survey_csv(&path, 5.0, 0.25, 5e-3, 2.0);
    let j = analyze_json(&path);
    for (k, y) in [left, right].iter().enumerate() {
        let t = &j["tracks"][k];
        let iri = t["iri_m_per_km"].as_f64().unwrap();
        let want = reference_iri(y, 0.25);
        assert!(
            (iri - want).abs() <= 1e-6 * want,
            "track {k}: {iri} vs independent {want}"
        );
        assert!(t["gd0_m3"].is_null() && t["iso_class"].is_null(), "{t}");
    }
    // Linear in the roughness (the grade and the level give nothing).
    let l = j["tracks"][0]["iri_m_per_km"].as_f64().unwrap();
    let r = j["tracks"][1]["iri_m_per_km"].as_f64().unwrap();
    assert!((l / r - 2.0).abs() < 1e-9, "{l} {r}");
    assert!(
        j["notes"][0].as_str().unwrap().contains("no spectrum"),
        "{j}"
    );
    // The table says so too, and prints the IRI.
    let table = stdout(&ok(&["road", "analyze", p(&path)]));
    assert!(table.contains("note: no spectrum"), "{table}");
    assert!(table.contains(&format!("{l:.3}")), "{table}");
    assert!(
        table.contains("section  0–5 m (21 samples); no spectrum"),
        "{table}"
    );
    // A plot of a spectrum that is not there is refused, naming the flag given.
    let svg = dir.path().join("psd.svg");
    let err = bad_input(&["road", "analyze", p(&path), "--plot", p(&svg)]);
    assert!(
        err.contains("--plot") && err.contains("no spectrum"),
        "{err}"
    );
    assert!(!svg.exists());
}

#[test]
fn short_profile_on_a_grade_has_zero_iri() {
    // 5 m at 25 mm, absolute elevations on a 3 % grade, no roughness: the initial
    // slope over the available 5 m is the grade, so the car starts in its steady
    // state and the IRI is 0 (up to the round-off of 1234.5 m elevations).
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("plane.csv");
    let mut text = String::from("distance_m,elevation_m\n");
    for i in 0..201 {
        text.push_str(&format!(
            "{:.3},{}\n",
            i as f64 * 0.025,
            1234.5 + 0.03 * i as f64 * 0.025
        ));
    }
    std::fs::write(&path, text).unwrap();
    let j = analyze_json(&path);
    let iri = j["tracks"][0]["iri_m_per_km"].as_f64().unwrap();
    assert!(iri.abs() < 1e-6, "{iri}");
}

#[test]
fn thirty_metre_profile_gets_iri_and_spectrum() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("wtp46_30m.csv");
    let (left, _) = survey_csv(&path, 30.0, 0.025, 2e-3, 5.0);
    let j = analyze_json(&path);
    let t = &j["tracks"][0];
    let iri = t["iri_m_per_km"].as_f64().unwrap();
    let want = reference_iri(&left, 0.025);
    assert!((iri - want).abs() <= 1e-6 * want, "{iri} vs {want}");
    // 1201 samples: 512-sample Welch segments (12.8 m) reach n0 = 0.1 cycles/m.
    assert!(t["gd0_m3"].as_f64().is_some_and(|g| g > 0.0), "{t}");
    assert!(t["iso_class"].is_string(), "{t}");
    assert_eq!(j["notes"].as_array().map(Vec::len), Some(0), "{j}");
    // The same 30 m at 0.25 m: a spectrum of 8 m segments starts at 0.125 cycles/m,
    // above n0, so G_d(n0) and the class are left out rather than extrapolated.
    let coarse = dir.path().join("wtp46_30m_coarse.csv");
    let (left, _) = survey_csv(&coarse, 30.0, 0.25, 2e-3, 5.0);
    let j = analyze_json(&coarse);
    let iri = j["tracks"][0]["iri_m_per_km"].as_f64().unwrap();
    let want = reference_iri(&left, 0.25);
    assert!((iri - want).abs() <= 1e-6 * want, "{iri} vs {want}");
    assert!(j["tracks"][0]["iso_class"].is_null(), "{j}");
    assert!(j["notes"].to_string().contains("no ISO 8608 fit"), "{j}");
}

#[test]
fn one_foot_ltpp_spacing_is_analyzed() {
    // 300 m at 1 ft (0.3048 m), distances printed to 2 decimals as LTPP exports do.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ltpp_ft.csv");
    let dx = 0.3048;
    let n = 985;
    let y: Vec<f64> = (0..n)
        .map(|i| 3e-3 * (2.0 * std::f64::consts::PI * i as f64 * dx / 7.0).sin())
        .collect();
    let mut text = String::from("distance_m,elevation_m\n");
    for (i, v) in y.iter().enumerate() {
        text.push_str(&format!("{:.2},{v}\n", i as f64 * dx));
    }
    std::fs::write(&path, text).unwrap();
    let j = analyze_json(&path);
    assert_eq!(j["dx_m"].as_f64(), Some(0.3048));
    let iri = j["tracks"][0]["iri_m_per_km"].as_f64().unwrap();
    let want = reference_iri(&y, dx);
    assert!((iri - want).abs() <= 1e-6 * want, "{iri} vs {want}");
    // Coarser than the IRI's limit (0.5 m): refused with the reason.
    let coarse = dir.path().join("coarse.csv");
    std::fs::write(&coarse, "distance_m,elevation_m\n0,0\n1,0\n2,0\n3,0\n").unwrap();
    let err = bad_input(&["road", "analyze", p(&coarse)]);
    assert!(
        err.contains("coarse.csv") && err.contains("0.5] m"),
        "{err}"
    );
}

const ERD_3CH: &str = "ERDFILEV2.00
3, 400, -1, 1, 4, 0.05, -1,
SHORTNAMRight   Center  Left
UNITSNAMmm      mm      mm
END
";

fn erd_3ch(path: &Path) {
    let mut text = String::from(ERD_3CH);
    for i in 0..400 {
        let x = i as f64 * 0.05;
        // Right rough, centre rougher, left smooth.
        let s = (x * 2.1).sin();
        text.push_str(&format!("{}, {}, {}\n", 3.0 * s, 9.0 * s, 1.0 * s));
    }
    std::fs::write(path, text).unwrap();
}

#[test]
fn analyze_honours_erd_channel_names_and_flags() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("three.erd");
    erd_3ch(&path);
    let o = ok(&["road", "analyze", p(&path), "--json"]);
    let j: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let iri = |j: &serde_json::Value, k: usize| j["tracks"][k]["iri_m_per_km"].as_f64().unwrap();
    // Left = channel 3 (amplitude 1), right = channel 1 (amplitude 3).
    assert!((iri(&j, 1) / iri(&j, 0) - 3.0).abs() < 1e-9, "{j}");
    let note = j["notes"][0].as_str().unwrap();
    assert!(
        note.contains("left = 3 `Left`, right = 1 `Right`"),
        "{note}"
    );
    assert!(stderr(&o).contains("channels used"), "{}", stderr(&o));
    // The flags, by name and by number.
    let o = ok(&[
        "road",
        "analyze",
        p(&path),
        "--json",
        "--left-channel",
        "center",
        "--right-channel",
        "3",
    ]);
    let k: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert!((iri(&k, 0) / iri(&j, 0) - 9.0).abs() < 1e-9, "{k}");
    assert!((iri(&k, 1) / iri(&j, 0) - 1.0).abs() < 1e-9, "{k}");
    // A channel that is not there: exit 2, the file, the flag and the channels.
    let err = bad_input(&["road", "analyze", p(&path), "--left-channel", "Middle"]);
    for want in [
        "three.erd:3: field `--left-channel`",
        "`Middle`",
        "1 `Right`, 2 `Center`, 3 `Left`",
    ] {
        assert!(err.contains(want), "{want} in {err}");
    }
    let err = bad_input(&["road", "analyze", p(&path), "--right-channel", "0"]);
    assert!(err.contains("--right-channel"), "{err}");
}

#[test]
fn human_output_rounds_numbers_and_json_keeps_them() {
    // Distances as a program's float loop prints them: 0.15000000000000002, …
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("float.csv");
    let mut text = String::from("distance_m,elevation_m\n");
    for i in 0..8000 {
        let x = i as f64 * 0.025;
        text.push_str(&format!("{},{}\n", x, 1e-3 * (x * 1.3).sin()));
    }
    std::fs::write(&path, text).unwrap();
    let table = stdout(&ok(&["road", "analyze", p(&path), "--segment", "50"]));
    assert!(table.contains("0–199.975 m, dx 0.025 m"), "{table}");
    assert!(
        table.contains("section  0–199.975 m (8000 samples)"),
        "{table}"
    );
    assert!(table.contains("       150    199.975"), "{table}");
    assert!(!table.contains("00000"), "{table}");
    let j = analyze_json(&path);
    assert_eq!(j["dx_m"].as_f64(), Some(0.025));
}

#[test]
fn analyze_errors_name_only_options_given() {
    let dir = tempfile::tempdir().unwrap();
    // A flat profile: IRI 0, no ISO fit (a PSD of zeros), not an `invalid band` error.
    let flat = dir.path().join("flat.csv");
    let mut text = String::from("distance_m,elevation_m\n");
    for i in 0..2001 {
        text.push_str(&format!("{:.2},12.5\n", i as f64 * 0.05));
    }
    std::fs::write(&flat, &text).unwrap();
    let j = analyze_json(&flat);
    assert_eq!(j["tracks"][0]["iri_m_per_km"].as_f64(), Some(0.0));
    assert!(j["tracks"][0]["gd0_m3"].is_null(), "{j}");
    assert!(!j.to_string().contains("band"), "{j}");
    // A recorded section outside the profile names the file's record, not --section.
    let rec = dir.path().join("recorded.csv");
    std::fs::write(&rec, format!("# section_m: 0 5000\n{text}")).unwrap();
    let err = bad_input(&["road", "analyze", p(&rec)]);
    assert!(
        err.contains("recorded.csv") && err.contains("recorded in the file"),
        "{err}"
    );
    assert!(
        !err.contains("--section") && !err.contains("`section`"),
        "{err}"
    );
    let err = bad_input(&["road", "analyze", p(&flat), "--section", "0:5000"]);
    assert!(err.contains("--section 0:5000"), "{err}");
}

#[test]
fn file_name_with_a_newline_keeps_the_table_lines() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("a\nb.csv");
    survey_csv(&path, 30.0, 0.025, 2e-3, 5.0);
    let table = stdout(&ok(&["road", "analyze", p(&path)]));
    assert!(
        table
            .lines()
            .next()
            .unwrap()
            .contains("a b.csv: 2 track(s)"),
        "{table}"
    );
}

#[test]
fn simulate_preamble_folds_a_road_file_name_with_a_newline() {
    // `# road: FILE` in forces.csv: a newline in FILE must not end the comment line.
    let dir = tempfile::tempdir().unwrap();
    let road = dir.path().join("my\nroad.csv");
    generate(&road, &["--length", "200"]);
    let out = dir.path().join("run");
    ok(&[
        "simulate",
        "--road",
        p(&road),
        "--speed",
        "80",
        "--crossfall",
        "0",
        "--csv-comments",
        "--out",
        p(&out),
    ]);
    let forces = std::fs::read_to_string(out.join("forces.csv")).unwrap();
    let header = forces
        .lines()
        .position(|l| l.starts_with("distance_m,"))
        .expect("a header line");
    assert!(
        forces.lines().take(header).all(|l| l.starts_with('#')),
        "{}",
        &forces[..forces.len().min(600)]
    );
    assert!(forces.contains("my road.csv"), "{}", &forces[..600]);

    // Without --csv-comments the name is kept whole in the sidecar's JSON, and the
    // CSV starts at its header.
    let plain = dir.path().join("plain");
    ok(&[
        "simulate",
        "--road",
        p(&road),
        "--speed",
        "80",
        "--crossfall",
        "0",
        "--out",
        p(&plain),
    ]);
    let forces = std::fs::read_to_string(plain.join("forces.csv")).unwrap();
    assert!(forces.starts_with("distance_m,"), "{}", &forces[..200]);
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(plain.join("forces.csv.meta.json")).unwrap())
            .unwrap();
    let road_line = format!("road: {}", road.display());
    assert!(
        meta["preamble"]
            .as_array()
            .unwrap()
            .iter()
            .any(|l| l.as_str() == Some(road_line.as_str())),
        "{meta}"
    );
}

/// A generated road keeps 10 m after its recorded section: a B-double (19.96 m
/// between its first and last axles) cannot reach its end, so the section is
/// shortened, and says so (it was shortened in silence).
#[test]
fn a_recorded_section_past_the_vehicle_s_reach_is_shortened_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let road = dir.path().join("r.csv");
    generate(&road, &[]);
    let out = dir.path().join("o");
    let run = |vehicle: &str, out: &Path| {
        let o = ok(&[
            "simulate",
            "--road",
            p(&road),
            "--speed",
            "80",
            "--crossfall",
            "0",
            "--vehicle",
            vehicle,
            "--out",
            p(out),
        ]);
        let s: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
        (stderr(&o), s["warnings"].to_string())
    };
    let (err, warnings) = run("b-double", &out);
    assert!(err.contains("is shortened to 100–"), "{err}");
    assert!(warnings.contains("is shortened to 100–"), "{warnings}");
    // The paper's truck reaches the section's end: no warning.
    let (err, _) = run("paper-4x2", &dir.path().join("o2"));
    assert!(!err.contains("shortened"), "{err}");
}
