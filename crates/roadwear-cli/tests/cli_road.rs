//! `roadwear road …` end to end: the binary, its files, its exit codes.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn roadwear(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_roadwear"))
        .args(args)
        .output()
        .expect("the roadwear binary runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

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
fn ltpp_erd_analyzes_as_a_single_short_profile_error_or_result() {
    // 20 samples are too few for a spectrum: a clean input error, not a panic
    let err = bad_input(&["road", "analyze", p(&data("ltpp_3ch.erd"))]);
    assert!(err.contains("ltpp_3ch.erd"), "{err}");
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
