//! `roadwear paper` and `roadwear sweep`, run as the binary.
//!
//! Where the numbers come from: the paper's values only through
//! `roadwear::study` (its one transcription), so what `table5_1.csv` calls
//! `paper_pct` is checked against it; row counts from the study's own
//! definition (speeds × crossfalls × (synthetic roads × realizations + files)
//! × exponents); the 80 km/h, 2 m/km, 2 % left p95 against the paper's section
//! 5 (1.608) within 3 % for the mean of 5 realizations (the library's fidelity
//! test bounds 10 realizations by the same 3 %).

use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use crate::util::{Csv, bin, run, stderr, stdout};

use roadwear::study::{
    PAPER_CROSSFALL_PCT, PAPER_IRI_M_PER_KM, PAPER_SPEED_KMH, PAPER_TEXT_P95_NORM, paper_table_5_1,
};

fn assert_ok(o: &Output) {
    assert!(
        o.status.success(),
        "exit {:?}\nstdout: {}\nstderr: {}",
        o.status.code(),
        stdout(o),
        stderr(o)
    );
}

fn examples_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

fn studies_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/studies")
}

fn s(p: &Path) -> &str {
    p.to_str().expect("UTF-8 temp path")
}

const PAPER_FILES: [&str; 10] = [
    "runs.csv",
    "runs.csv.meta.json",
    "table5_1.csv",
    "table5_1.csv.meta.json",
    "table5_1.md",
    "figure5_1.svg",
    "figure5_1.png",
    "figure4_4.svg",
    "figure4_4.png",
    "summary.json",
];

const RUN_COLUMNS: [&str; 20] = [
    "speed_kmh",
    "crossfall_pct",
    "iri_target_m_per_km",
    "seed",
    "realization",
    "iri_left_m_per_km",
    "iri_right_m_per_km",
    "p95_norm_left",
    "p95_norm_right",
    "lr_difference_pct",
    "dafc_left",
    "dafc_right",
    "power",
    "dlc_front_left",
    "dlc_front_right",
    "dlc_rear_left",
    "dlc_rear_right",
    "liftoff_fraction",
    "nonlinear_run",
    "warnings",
];

fn assert_figure(path: &Path) {
    let bytes = fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    if path.extension().is_some_and(|e| e == "png") {
        assert!(
            bytes.starts_with(b"\x89PNG\r\n\x1a\n"),
            "{}",
            path.display()
        );
        assert!(
            bytes.len() > 20_000,
            "{}: only {} bytes",
            path.display(),
            bytes.len()
        );
    } else {
        let text = String::from_utf8(bytes).unwrap();
        assert!(
            text.contains("<svg") && text.contains("</svg>"),
            "{}",
            path.display()
        );
    }
}

fn key(speed: f64, crossfall: f64, iri: f64) -> (u64, u64, u64) {
    (speed.to_bits(), crossfall.to_bits(), iri.to_bits())
}

#[test]
fn paper_writes_every_file_and_the_same_bytes_on_any_thread_count() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("two"), tmp.path().join("one"));
    let o = run(&["paper", "--out", s(&a), "--threads", "2"]);
    assert_ok(&o);
    for f in PAPER_FILES {
        assert!(a.join(f).is_file(), "{f} missing");
    }
    // Only the outputs: no temporary files left.
    assert_eq!(fs::read_dir(&a).unwrap().count(), PAPER_FILES.len());
    for f in [
        "figure5_1.svg",
        "figure5_1.png",
        "figure4_4.svg",
        "figure4_4.png",
    ] {
        assert_figure(&a.join(f));
    }

    // runs.csv: the note first, every listed column, one row per run.
    let runs = Csv::read(&a.join("runs.csv"));
    assert!(
        runs.comments[0].contains("one road realization per IRI level, scaled from the same seed"),
        "{:?}",
        runs.comments
    );
    assert!(runs.comments[0].contains("seed 1"), "{:?}", runs.comments);
    assert_eq!(runs.header, RUN_COLUMNS);
    assert_eq!(runs.rows.len(), 270);
    // The same checks as simulate's, per run: on the paper's grid (0.05 m at 40–120
    // km/h resolves the 9.7 Hz axle roll with ≥ 20 samples; the 100 m lead-in) a row
    // warns exactly when a track's IRI is above 10 m/km or a tyre left the road.
    let (lift, warn) = (runs.f64s("liftoff_fraction"), runs.col("warnings"));
    let (il, ir) = (
        runs.f64s("iri_left_m_per_km"),
        runs.f64s("iri_right_m_per_km"),
    );
    assert!(lift.iter().any(|&f| f > 0.0), "the grid has lift-off rows");
    for (i, row) in runs.rows.iter().enumerate() {
        let mut want = Vec::new();
        if il[i].max(ir[i]) > 10.0 {
            want.push("rough_road");
        }
        if lift[i] > 0.0 {
            want.push("liftoff");
        }
        assert_eq!(row[warn], want.join(";"), "{row:?}");
    }

    // table5_1.csv: 270 rows on the paper's grid, paper_pct is the transcription, diff = ours − paper.
    let t = Csv::read(&a.join("table5_1.csv"));
    assert_eq!(
        t.header,
        [
            "speed_kmh",
            "crossfall_pct",
            "iri_m_per_km",
            "ours_pct",
            "paper_pct",
            "diff_pp"
        ]
    );
    assert_eq!(t.rows.len(), 270);
    let (speed, cf, iri) = (
        t.f64s("speed_kmh"),
        t.f64s("crossfall_pct"),
        t.f64s("iri_m_per_km"),
    );
    let (ours, paper, diff) = (t.f64s("ours_pct"), t.f64s("paper_pct"), t.f64s("diff_pp"));
    let mut seen = BTreeSet::new();
    for i in 0..t.rows.len() {
        let want = paper_table_5_1(speed[i], cf[i], iri[i]).expect("a grid point");
        assert_eq!(paper[i], want, "row {i}: paper_pct");
        assert_eq!(diff[i], ours[i] - paper[i], "row {i}: diff_pp");
        seen.insert(key(speed[i], cf[i], iri[i]));
    }
    let mut grid = BTreeSet::new();
    for v in PAPER_SPEED_KMH {
        for c in PAPER_CROSSFALL_PCT {
            for x in PAPER_IRI_M_PER_KM {
                grid.insert(key(v, c, x));
            }
        }
    }
    assert_eq!(seen, grid);

    // table5_1.md: the paper's layout, the differences, the band summary and the note.
    let md = fs::read_to_string(a.join("table5_1.md")).unwrap();
    assert!(md.contains("ours (paper)"), "{md}");
    assert!(md.contains("| 40 | 0 |") && md.contains("IRI 10 |"), "{md}");
    for band in ["IRI <= 1 m/km", "IRI <= 4 m/km", "| all |"] {
        assert!(md.contains(band), "{band} missing: {md}");
    }
    assert!(md.contains("Note on realizations"), "{md}");

    // summary.json: the section-5 values, worst/RMS per band, counts.
    let sum: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(a.join("summary.json")).unwrap()).unwrap();
    assert_eq!(sum["rows"], 270);
    assert_eq!(sum["interrupted"], false);
    assert_eq!(sum["inputs"]["seed"], 1);
    assert_eq!(sum["inputs"]["realizations"], 1);
    // No timing: the file is the same bytes for merged shards (stdout has it).
    assert!(sum.get("elapsed_s").is_none() && sum.get("threads").is_none());
    assert!(sum["nonlinear_runs"].as_u64().is_some());
    assert_eq!(sum["table5_1_abs_diff_pp"].as_array().unwrap().len(), 3);
    let s5 = sum["section5_p95_norm"].as_array().unwrap();
    assert_eq!(s5.len(), PAPER_TEXT_P95_NORM.len());
    for (v, p) in s5.iter().zip(PAPER_TEXT_P95_NORM) {
        assert_eq!(v["left"]["paper"].as_f64(), Some(p.3));
        assert_eq!(v["right"]["paper"].as_f64(), Some(p.4));
    }
    // One seed at 80 km/h, 2 m/km, 2 %: within 6 % of the paper's 1.608.
    let left = s5[1]["left"]["ours"].as_f64().unwrap();
    assert!(
        ((left - PAPER_TEXT_P95_NORM[1].3) / PAPER_TEXT_P95_NORM[1].3).abs() < 0.06,
        "{left}"
    );
    // Figure 4-4 is realization 0's road: its p95 is the study's row.
    let row = (0..runs.rows.len())
        .find(|&i| {
            let r = &runs.rows[i];
            r[runs.col("speed_kmh")] == "80"
                && r[runs.col("crossfall_pct")] == "2"
                && r[runs.col("iri_target_m_per_km")] == "2"
        })
        .unwrap();
    let study_p95 = runs.f64s("p95_norm_left")[row];
    let fig_p95 = sum["figure4_4"]["p95_norm_left"].as_f64().unwrap();
    assert!(
        (fig_p95 - study_p95).abs() <= 1e-9 * study_p95,
        "{fig_p95} vs {study_p95}"
    );
    let out = stdout(&o);
    assert!(
        out.contains("270 of 270 rows") && out.contains("80 km/h, 2 m/km, 2 %"),
        "{out}"
    );

    // The same seed on one thread: byte-identical rows and table.
    let o = run(&["paper", "--out", s(&b), "--threads", "1"]);
    assert_ok(&o);
    for f in [
        "runs.csv",
        "runs.csv.meta.json",
        "table5_1.csv",
        "table5_1.csv.meta.json",
    ] {
        assert!(
            fs::read(a.join(f)).unwrap() == fs::read(b.join(f)).unwrap(),
            "{f} differs between 1 and 2 threads"
        );
    }
}

#[test]
fn realizations_add_the_interval_columns() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("p");
    assert_ok(&run(&[
        "paper",
        "--out",
        s(&out),
        "--realizations",
        "2",
        "--seed",
        "3",
    ]));
    let t = Csv::read(&out.join("table5_1.csv"));
    assert_eq!(
        t.header,
        [
            "speed_kmh",
            "crossfall_pct",
            "iri_m_per_km",
            "ours_pct",
            "paper_pct",
            "diff_pp",
            "n",
            "ci95_lo_pct",
            "ci95_hi_pct",
            "p2_5_pct",
            "p97_5_pct"
        ]
    );
    assert_eq!(t.rows.len(), 270);
    assert!(
        t.comments
            .iter()
            .any(|c| c.contains("t-interval of the mean")),
        "{:?}",
        t.comments
    );
    assert!(t.f64s("n").iter().all(|&n| n == 2.0));
    let (ours, lo, hi) = (
        t.f64s("ours_pct"),
        t.f64s("ci95_lo_pct"),
        t.f64s("ci95_hi_pct"),
    );
    let (p2, p97) = (t.f64s("p2_5_pct"), t.f64s("p97_5_pct"));
    for i in 0..ours.len() {
        assert!(lo[i] <= ours[i] && ours[i] <= hi[i], "row {i}");
        assert!(p2[i] <= ours[i] && ours[i] <= p97[i], "row {i}");
        // A t-interval on 1 degree of freedom is wider than the spread of two values.
        assert!(hi[i] - lo[i] >= p97[i] - p2[i], "row {i}");
    }
    let runs = Csv::read(&out.join("runs.csv"));
    assert_eq!(runs.rows.len(), 540);
    let seeds: BTreeSet<&str> = runs
        .rows
        .iter()
        .map(|r| r[runs.col("seed")].as_str())
        .collect();
    assert_eq!(seeds, BTreeSet::from(["3", "4"]));
}

#[test]
fn section_5_left_value_within_3_percent_over_five_realizations() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("p");
    assert_ok(&run(&["paper", "--out", s(&out), "--realizations", "5"]));
    let sum: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let (speed, iri, c, left, _) = PAPER_TEXT_P95_NORM[1];
    let v = sum["section5_p95_norm"]
        .as_array()
        .unwrap()
        .iter()
        .find(|v| v["speed_kmh"] == speed && v["iri_m_per_km"] == iri && v["crossfall_pct"] == c)
        .unwrap()
        .clone();
    let ours = v["left"]["ours"].as_f64().unwrap();
    assert_eq!(v["left"]["n"], 5);
    assert!(
        ((ours - left) / left).abs() <= 0.03,
        "{ours} vs the paper's {left}"
    );
    // The summary's mean is the mean of the five runs.
    let runs = Csv::read(&out.join("runs.csv"));
    let p95 = runs.f64s("p95_norm_left");
    let picked: Vec<f64> = (0..runs.rows.len())
        .filter(|&i| {
            let r = &runs.rows[i];
            r[runs.col("speed_kmh")] == "80"
                && r[runs.col("crossfall_pct")] == "2"
                && r[runs.col("iri_target_m_per_km")] == "2"
        })
        .map(|i| p95[i])
        .collect();
    assert_eq!(picked.len(), 5);
    let mean = picked.iter().sum::<f64>() / 5.0;
    assert!((mean - ours).abs() <= 1e-12 * ours, "{mean} vs {ours}");
}

/// Needs the binary's Ctrl-C handler (`roadwear_cli::install_interrupt_handler`)
/// to call `study_out::request_cancel()` first: ctrlc allows one handler per
/// process, and one that exits at once leaves nothing to write.
#[cfg(unix)]
#[test]
fn ctrl_c_writes_the_finished_rows_and_exits_130() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("p");
    let child = bin()
        .args([
            "paper",
            "--out",
            s(&out),
            "--realizations",
            "200",
            "--threads",
            "1",
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // The lock beside the output is taken before the runs start (and the handler is installed).
    wait_for_lock(tmp.path(), "p");
    std::thread::sleep(std::time::Duration::from_millis(2000));
    let killed = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let o = child.wait_with_output().unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(130), "stderr: {err}");
    let line = err
        .lines()
        .find(|l| l.contains("rows written"))
        .unwrap_or_else(|| panic!("{err}"));
    // roadwear: interrupted: N of 54000 rows written to DIR
    let n: usize = line
        .split("interrupted: ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("{line}"));
    assert!(line.contains(" of 54000 rows written"), "{line}");
    assert!(n < 54000, "{line}");
    let runs = Csv::read(&out.join("runs.csv"));
    assert_eq!(runs.rows.len(), n);
    // Every run serves the 9 IRI levels of one speed, crossfall and realization.
    assert_eq!(n % 9, 0);
    let sum: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(sum["interrupted"], true);
    assert_eq!(sum["rows"], n);
    assert!(out.join("table5_1.csv").is_file());
    assert!(!out.join("figure4_4.png").exists());
    assert_no_temporaries(tmp.path());
    // The interrupted table says how many realizations each cell holds.
    let md = fs::read_to_string(out.join("table5_1.md")).unwrap();
    assert!(md.contains("## Realizations per cell"), "{md}");
}

/// Rows of a study file by its own definition, read with the toml crate.
fn expected_rows(study: &Path) -> (usize, usize) {
    let t: toml::Table = fs::read_to_string(study).unwrap().parse().unwrap();
    let len = |v: Option<&toml::Value>| v.and_then(|v| v.as_array()).map_or(0, Vec::len);
    let roads = t["roads"].as_table().unwrap();
    let synthetic =
        len(roads.get("iri_m_per_km")) + len(roads.get("classes")) + len(roads.get("gd0_m3"));
    let files = len(roads.get("files"));
    let realizations = t
        .get("realizations")
        .and_then(|v| v.as_integer())
        .unwrap_or(1) as usize;
    let powers = t.get("powers").map_or(1, |v| v.as_array().unwrap().len());
    let vehicles = len(t.get("vehicles")).max(1);
    let grid = vehicles * len(t.get("speeds_kmh")) * len(t.get("crossfalls_pct")) * powers;
    (
        grid * (synthetic * realizations + files),
        grid * (synthetic + files),
    )
}

#[test]
fn sweep_runs_the_example_study() {
    let study = examples_dir().join("study.toml");
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("s");
    let o = run(&["sweep", s(&study), "--out", s(&out), "--threads", "2"]);
    assert_ok(&o);
    for f in [
        "runs.csv",
        "cells.csv",
        "summary.json",
        "figure.svg",
        "figure.png",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    assert_figure(&out.join("figure.png"));
    assert_figure(&out.join("figure.svg"));
    let (rows, cells) = expected_rows(&study);
    let runs = Csv::read(&out.join("runs.csv"));
    assert_eq!(&runs.header[..3], ["vehicle", "road", "power"]);
    for c in RUN_COLUMNS {
        runs.col(c);
    }
    assert_eq!(runs.rows.len(), rows);
    assert!(runs.rows.iter().all(|r| r[0] == "table 3-1"));
    let c = Csv::read(&out.join("cells.csv"));
    assert_eq!(c.rows.len(), cells);
    for col in [
        "n",
        "p95_norm_left_mean",
        "p95_norm_left_ci95_lo",
        "p95_norm_right_p97_5",
        "lr_difference_pct_std",
    ] {
        c.col(col);
    }
    let sum: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(sum["rows"], rows);
    assert_eq!(sum["inputs"]["realizations"], 2);
    assert!(
        stdout(&o).contains(&format!("{rows} of {rows} rows")),
        "{}",
        stdout(&o)
    );
}

#[test]
fn sweep_with_a_vehicle_file_and_a_road_file() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    fs::copy(
        studies_dir().join("heavy_truck.toml"),
        dir.join("heavy_truck.toml"),
    )
    .unwrap();
    let road = dir.join("road.csv");
    assert_ok(&run(&[
        "road",
        "generate",
        "--iri",
        "3",
        "--length",
        "300",
        "--lead-in",
        "50",
        "--seed",
        "7",
        "--out",
        s(&road),
    ]));
    let study = dir.join("study.toml");
    fs::write(
        &study,
        "speeds_kmh = [80]\ncrossfalls_pct = [0, 3]\nrealizations = 2\nseed = 5\nvehicles = [\"heavy_truck.toml\"]\n\
         [roads]\niri_m_per_km = [2]\nfiles = [\"road.csv\"]\n[road]\nlength_m = 200\nlead_in_m = 50\n",
    )
    .unwrap();
    let out = dir.join("out");
    assert_ok(&run(&["sweep", s(&study), "--out", s(&out)]));
    let (rows, cells) = expected_rows(&study);
    assert_eq!((rows, cells), (6, 4));
    let runs = Csv::read(&out.join("runs.csv"));
    assert_eq!(runs.rows.len(), rows);
    assert!(
        runs.rows
            .iter()
            .all(|r| r[runs.col("vehicle")] == "heavy_truck.toml")
    );
    let file_rows: Vec<&Vec<String>> = runs
        .rows
        .iter()
        .filter(|r| r[runs.col("road")] == "road.csv")
        .collect();
    assert_eq!(file_rows.len(), 2);
    for r in file_rows {
        // A given profile has no seed or target, and its IRI is measured (3 m/km over its own section).
        assert_eq!(r[runs.col("seed")], "");
        assert_eq!(r[runs.col("iri_target_m_per_km")], "");
        let iri: f64 = r[runs.col("iri_left_m_per_km")].parse().unwrap();
        assert!(iri > 2.0 && iri < 4.0, "{iri}");
    }
    let seeds: BTreeSet<&str> = runs
        .rows
        .iter()
        .map(|r| r[runs.col("seed")].as_str())
        .collect();
    assert_eq!(seeds, BTreeSet::from(["", "5", "6"]));
    assert_eq!(Csv::read(&out.join("cells.csv")).rows.len(), cells);
}

#[test]
fn bad_study_files_exit_2_naming_file_line_and_key() {
    let cases = [
        ("unknown_key.toml", 2, "speed_kmh"),
        ("negative_speed.toml", 2, "speeds_kmh"),
        ("zero_realizations.toml", 4, "realizations"),
        ("bad_class.toml", 6, "roads.classes"),
        ("missing_road_file.toml", 6, "roads.files"),
        ("syntax_error.toml", 3, "crossfalls_pct"),
    ];
    let tmp = tempfile::tempdir().unwrap();
    for (file, line, key) in cases {
        let path = studies_dir().join(file);
        let out = tmp.path().join(file);
        let o = run(&["sweep", s(&path), "--out", s(&out)]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{file}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{file}: {err}");
        assert!(!err.contains("panicked"), "{file}: {err}");
        let want = format!("{file}:{line}: field `{key}`");
        assert!(
            err.starts_with("roadwear: error: ") && err.contains(&want),
            "{file}: want {want}, got {err}"
        );
        assert!(!out.exists(), "{file}: the output directory was created");
    }
    // The specific faults are named.
    let err = stderr(&run(&[
        "sweep",
        s(&studies_dir().join("negative_speed.toml")),
        "--out",
        "x",
    ]));
    assert!(
        err.contains("found `-5`, expected speeds from 1 to 250 km/h"),
        "{err}"
    );
    let err = stderr(&run(&[
        "sweep",
        s(&studies_dir().join("missing_road_file.toml")),
        "--out",
        "x",
    ]));
    assert!(
        err.contains("no_such_road.csv") && err.contains("no such file"),
        "{err}"
    );
    let err = stderr(&run(&[
        "sweep",
        s(&studies_dir().join("syntax_error.toml")),
        "--out",
        "x",
    ]));
    assert!(err.contains("TOML syntax error"), "{err}");
    // A study file that is not there.
    let o = run(&["sweep", "no_such_study.toml", "--out", "x"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("no_such_study.toml: cannot read: no such file"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn non_empty_output_directories_are_refused_without_force() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("busy");
    fs::create_dir(&out).unwrap();
    fs::write(out.join("keep.txt"), "mine").unwrap();
    let study = examples_dir().join("study.toml");
    for args in [
        vec!["paper", "--out", s(&out)],
        vec!["sweep", s(&study), "--out", s(&out)],
    ] {
        let o = run(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("not empty") && err.contains("--force"),
            "{err}"
        );
        assert_eq!(fs::read_dir(&out).unwrap().count(), 1);
    }
    assert_ok(&run(&["sweep", s(&study), "--out", s(&out), "--force"]));
    assert_eq!(fs::read_to_string(out.join("keep.txt")).unwrap(), "mine");
    assert!(out.join("runs.csv").is_file());
}

#[test]
fn bad_flags_exit_2() {
    for args in [
        ["paper", "--out", "x", "--realizations", "0"],
        ["paper", "--out", "x", "--threads", "0"],
        ["paper", "--out", "x", "--seed", "-1"],
    ] {
        let o = run(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert_eq!(stderr(&o).trim_end().lines().count(), 1, "{}", stderr(&o));
        assert!(!Path::new("x").exists());
    }
}

/// Wait (up to 60 s) until a run holds the lock beside `parent/name`.
fn wait_for_lock(parent: &Path, name: &str) {
    let lock = parent.join(format!(".roadwear-lock-{name}"));
    let start = std::time::Instant::now();
    while !lock.is_file() && start.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    assert!(lock.is_file(), "{} never appeared", lock.display());
}

/// No `.roadwear-*` temporaries, locks or backups left in `dir` or its subfolders.
fn assert_no_temporaries(dir: &Path) {
    for e in fs::read_dir(dir).unwrap() {
        let e = e.unwrap();
        let name = e.file_name().to_string_lossy().into_owned();
        assert!(
            !name.starts_with(".roadwear-"),
            "left behind: {}",
            e.path().display()
        );
        if e.path().is_dir() {
            assert_no_temporaries(&e.path());
        }
    }
}

/// Every file under `dir` with its bytes, sorted (a byte-for-byte listing).
fn listing(dir: &Path) -> Vec<(PathBuf, Option<Vec<u8>>)> {
    let mut out = Vec::new();
    fn walk(base: &Path, d: &Path, out: &mut Vec<(PathBuf, Option<Vec<u8>>)>) {
        for e in fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            let rel = p.strip_prefix(base).unwrap().to_path_buf();
            if p.is_dir() {
                out.push((rel, None));
                walk(base, &p, out);
            } else {
                out.push((rel, Some(fs::read(&p).unwrap())));
            }
        }
    }
    walk(dir, dir, &mut out);
    out.sort();
    out
}

/// A short sweep file (200 m roads) with these `[roads]` lines and top-level lines.
fn short_study(dir: &Path, top: &str, roads: &str) -> PathBuf {
    let p = dir.join("study.toml");
    fs::write(
        &p,
        format!(
            "speeds_kmh = [80]\ncrossfalls_pct = [0, 2]\n{top}\n[roads]\n{roads}\n[road]\nlength_m = 200\nlead_in_m = 20\n"
        ),
    )
    .unwrap();
    p
}

/// A number field written as text that is not finite.
fn has_non_finite_text(text: &str) -> bool {
    text.split([',', '\n', ' ', ':'])
        .map(|f| f.trim().trim_matches('"').to_ascii_lowercase())
        .any(|f| ["inf", "-inf", "nan", "infinity", "-infinity"].contains(&f.as_str()))
}

#[test]
fn sweep_with_one_blown_up_run_writes_the_others_and_exits_1() {
    let tmp = tempfile::tempdir().unwrap();
    // G_d(n0) = 1e300 m³ scales the road by 1e150: the run's forces overflow.
    let study = short_study(tmp.path(), "", "gd0_m3 = [6.4e-5, 1e300]");
    let out = tmp.path().join("out");
    let o = run(&["sweep", s(&study), "--out", s(&out)]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    // Each failure on stderr with its run's identity and reason.
    for c in ["0", "2"] {
        let want = format!(
            "roadwear: run failed: vehicle `table 3-1`, road `gd0 1e300`, 80 km/h, {c} % crossfall, realization 0 (seed 1): the vehicle cannot start on this road"
        );
        assert!(err.contains(&want), "want {want}\n got {err}");
    }
    assert!(err.contains("2 runs failed"), "{err}");
    // The finished rows are written: exactly the good road, as a study of it alone gives them.
    let runs = Csv::read(&out.join("runs.csv"));
    assert_eq!(runs.rows.len(), 2);
    assert!(
        runs.rows
            .iter()
            .all(|r| r[runs.col("road")] == "gd0 6.4e-5")
    );
    let alone = short_study(&tmp.path().join("."), "", "gd0_m3 = [6.4e-5]");
    let out_alone = tmp.path().join("alone");
    assert_ok(&run(&["sweep", s(&alone), "--out", s(&out_alone)]));
    assert_eq!(Csv::read(&out_alone.join("runs.csv")).rows, runs.rows);
    // failures.csv names each failed run.
    let f = Csv::read(&out.join("failures.csv"));
    assert_eq!(
        f.header,
        [
            "vehicle",
            "road",
            "speed_kmh",
            "crossfall_pct",
            "realization",
            "seed",
            "power",
            "reason"
        ]
    );
    assert_eq!(f.rows.len(), 2);
    for (row, c) in f.rows.iter().zip(["0", "2"]) {
        assert_eq!(&row[..6], ["table 3-1", "gd0 1e300", "80", c, "0", "1"]);
    }
    // No non-finite number anywhere.
    for name in ["runs.csv", "cells.csv", "summary.json", "failures.csv"] {
        let text = fs::read_to_string(out.join(name)).unwrap();
        assert!(!has_non_finite_text(&text), "{name}: {text}");
    }
    let sum: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(sum["failed_runs"], 2);
    assert_eq!(sum["rows"], 2);
    assert_eq!(sum["total_rows"], 4);
    assert_eq!(Csv::read(&out.join("cells.csv")).rows.len(), 2);
    assert_no_temporaries(tmp.path());
}

#[test]
fn fail_fast_stops_at_the_first_failed_run_and_exits_1() {
    let tmp = tempfile::tempdir().unwrap();
    // 40 realizations: three batches of 16; the first failure stops the rest.
    let study = short_study(tmp.path(), "realizations = 40", "gd0_m3 = [6.4e-5, 1e300]");
    let out = tmp.path().join("out");
    let o = run(&["sweep", s(&study), "--out", s(&out), "--fail-fast"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let sum: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(sum["stopped_at_first_failure"], true);
    assert_eq!(sum["total_rows"], 160);
    // At most the first batch ran: 2 crossfalls × 16 realizations, one good road each.
    let rows = sum["rows"].as_u64().unwrap();
    assert!(rows <= 32, "{rows}");
    assert_eq!(Csv::read(&out.join("runs.csv")).rows.len() as u64, rows);
    assert!(sum["failed_runs"].as_u64().unwrap() >= 1);
}

#[test]
fn directory_in_the_way_leaves_out_folder_unchanged() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("busy");
    fs::create_dir_all(out.join("summary.json")).unwrap();
    fs::write(out.join("summary.json/mine.txt"), "keep").unwrap();
    fs::write(out.join("runs.csv"), "old rows").unwrap();
    let before = listing(&out);
    let study = short_study(tmp.path(), "", "iri_m_per_km = [2]");
    for args in [
        vec!["paper", "--out", s(&out), "--force"],
        vec!["sweep", s(&study), "--out", s(&out), "--force"],
    ] {
        let o = run(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("summary.json: a directory is in the way of the output file"),
            "{err}"
        );
        assert_eq!(listing(&out), before, "{args:?}");
        assert_no_temporaries(tmp.path());
    }
}

#[test]
fn force_replaces_the_set_and_keeps_other_files() {
    let tmp = tempfile::tempdir().unwrap();
    let study = short_study(tmp.path(), "", "iri_m_per_km = [2]");
    let out = tmp.path().join("o");
    fs::create_dir(&out).unwrap();
    fs::write(out.join("runs.csv"), "old rows").unwrap();
    fs::write(out.join("notes.txt"), "mine").unwrap();
    // A leftover temporary of a killed older run inside the folder does not make it "not empty".
    let fresh = tmp.path().join("fresh");
    fs::create_dir(&fresh).unwrap();
    fs::write(fresh.join(".roadwear-abc123.tmp"), "half").unwrap();
    assert_ok(&run(&["sweep", s(&study), "--out", s(&fresh)]));
    assert!(fresh.join("runs.csv").is_file());
    assert_ok(&run(&["sweep", s(&study), "--out", s(&out), "--force"]));
    assert_eq!(fs::read_to_string(out.join("notes.txt")).unwrap(), "mine");
    assert_eq!(
        fs::read(out.join("runs.csv")).unwrap(),
        fs::read(fresh.join("runs.csv")).unwrap()
    );
    assert_no_temporaries(&out);
    for e in fs::read_dir(tmp.path()).unwrap() {
        let n = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!n.starts_with(".roadwear-"), "{n}");
    }
}

#[cfg(unix)]
fn sigint(pid: u32) {
    let killed = Command::new("kill")
        .args(["-INT", &pid.to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
}

#[cfg(unix)]
fn spawn_long_paper(out: &Path) -> std::process::Child {
    bin()
        .args([
            "paper",
            "--out",
            s(out),
            "--realizations",
            "200",
            "--threads",
            "1",
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap()
}

#[cfg(unix)]
#[test]
fn ctrl_c_at_a_random_time_leaves_the_complete_set_or_nothing() {
    // A random moment: from the clock's nanoseconds, 0–3 s after the lock is taken.
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .subsec_nanos();
    let delay = u64::from(nanos % 3000);
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("p");
    let child = spawn_long_paper(&out);
    wait_for_lock(tmp.path(), "p");
    std::thread::sleep(std::time::Duration::from_millis(delay));
    sigint(child.id());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    if out.exists() {
        // The complete set of an interrupted study.
        let mut names: Vec<String> = fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(
            names,
            [
                "figure5_1.png",
                "figure5_1.svg",
                "runs.csv",
                "runs.csv.meta.json",
                "summary.json",
                "table5_1.csv",
                "table5_1.csv.meta.json",
                "table5_1.md"
            ],
            "delay {delay} ms"
        );
        let sum: serde_json::Value =
            serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
        assert_eq!(
            Csv::read(&out.join("runs.csv")).rows.len() as u64,
            sum["rows"].as_u64().unwrap()
        );
    }
    assert_no_temporaries(tmp.path());

    // Two presses: the second quits at once and leaves nothing at all.
    let out = tmp.path().join("q");
    let child = spawn_long_paper(&out);
    wait_for_lock(tmp.path(), "q");
    std::thread::sleep(std::time::Duration::from_millis(300));
    let mut child = child;
    let err = child.stderr.take().expect("stderr piped");
    sigint(child.id());
    // The second press only after the first is taken (two signals close together
    // may reach the handler as one): wait for its message on stderr.
    let (tx, rx) = std::sync::mpsc::channel();
    let reader = std::thread::spawn(move || {
        use std::io::BufRead;
        let mut all = String::new();
        for line in std::io::BufReader::new(err).lines().map_while(Result::ok) {
            if line.contains("interrupted: finishing") {
                let _ = tx.send(());
            }
            all.push_str(&line);
            all.push('\n');
        }
        all
    });
    let acknowledged = rx.recv_timeout(std::time::Duration::from_secs(60)).is_ok();
    sigint(child.id());
    let status = child.wait().unwrap();
    let err = reader.join().unwrap();
    assert!(acknowledged, "the first Ctrl-C was not acknowledged: {err}");
    assert_eq!(status.code(), Some(130), "{err}");
    assert!(!out.exists(), "{err}");
    assert_no_temporaries(tmp.path());
}

#[cfg(unix)]
#[test]
fn concurrent_runs_with_same_out_second_fails() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("p");
    let first = spawn_long_paper(&out);
    wait_for_lock(tmp.path(), "p");
    let o = run(&["paper", "--out", s(&out)]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    let want = format!(
        "another roadwear (PID {}) is writing this output",
        first.id()
    );
    assert!(err.contains(&want), "want {want}\n got {err}");
    assert!(err.contains(".roadwear-lock-p"), "{err}");
    // The first run is untouched by the second: stop it (once its runs are
    // under way) and it writes its set.
    std::thread::sleep(std::time::Duration::from_millis(500));
    sigint(first.id());
    let o = first.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    assert!(out.join("summary.json").is_file());
    assert_no_temporaries(tmp.path());
}

#[test]
fn stale_lock_and_temporaries_of_a_dead_process_are_taken_over() {
    let tmp = tempfile::tempdir().unwrap();
    // A PID that no longer runs: a finished child's.
    let mut child = Command::new("true").spawn().unwrap();
    let dead = child.id();
    child.wait().unwrap();
    fs::write(tmp.path().join(".roadwear-lock-o"), format!("{dead}\n")).unwrap();
    let stale = tmp.path().join(format!(".roadwear-tmp-{dead}-0-o"));
    fs::create_dir(&stale).unwrap();
    fs::write(stale.join("runs.csv"), "half").unwrap();
    let study = short_study(tmp.path(), "", "iri_m_per_km = [2]");
    let out = tmp.path().join("o");
    assert_ok(&run(&["sweep", s(&study), "--out", s(&out)]));
    assert!(out.join("summary.json").is_file());
    assert!(!stale.exists());
    assert_no_temporaries(tmp.path());
}

#[test]
fn ci95_is_null_for_one_realization() {
    let tmp = tempfile::tempdir().unwrap();
    let study = short_study(tmp.path(), "", "iri_m_per_km = [2]");
    let out = tmp.path().join("o");
    assert_ok(&run(&["sweep", s(&study), "--out", s(&out)]));
    let c = Csv::read(&out.join("cells.csv"));
    assert_eq!(c.rows.len(), 2);
    for r in &c.rows {
        assert_eq!(r[c.col("n")], "1");
        for col in [
            "p95_norm_left_ci95_lo",
            "p95_norm_left_ci95_hi",
            "lr_difference_pct_ci95_hi",
        ] {
            assert_eq!(r[c.col(col)], "", "{col}");
        }
        // One value: its mean, no spread.
        assert_eq!(r[c.col("p95_norm_left_std")], "0");
        assert_eq!(
            r[c.col("p95_norm_left_p2_5")],
            r[c.col("p95_norm_left_mean")]
        );
    }
    // With two realizations the interval is there: mean ± t95(1)·s/√2.
    let study = short_study(tmp.path(), "realizations = 2", "iri_m_per_km = [2]");
    let out2 = tmp.path().join("o2");
    assert_ok(&run(&["sweep", s(&study), "--out", s(&out2)]));
    let runs = Csv::read(&out2.join("runs.csv"));
    let c = Csv::read(&out2.join("cells.csv"));
    let v = runs.f64s("p95_norm_left");
    let (a, b) = (v[0], v[1]); // crossfall 0: realizations 0 and 1
    let mean = (a + b) / 2.0;
    let sd = ((a - mean).powi(2) + (b - mean).powi(2)).sqrt();
    let half = 12.706_204_736_174_7 * sd / 2f64.sqrt();
    let lo = c.f64s("p95_norm_left_ci95_lo")[0];
    let hi = c.f64s("p95_norm_left_ci95_hi")[0];
    assert!(
        (lo - (mean - half)).abs() < 1e-9 && (hi - (mean + half)).abs() < 1e-9,
        "{lo} {hi}"
    );
    // paper: the section-5 ci95 is null for one realization.
    let p = tmp.path().join("p");
    assert_ok(&run(&["paper", "--out", s(&p)]));
    let sum: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(p.join("summary.json")).unwrap()).unwrap();
    for v in sum["section5_p95_norm"].as_array().unwrap() {
        assert!(
            v["left"]["ci95"].is_null() && v["right"]["ci95"].is_null(),
            "{v}"
        );
        assert_eq!(v["left"]["n"], 1);
    }
}

#[test]
fn seed_that_would_wrap_past_u64_max_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("p");
    let o = run(&[
        "paper",
        "--out",
        s(&out),
        "--seed",
        "18446744073709551615",
        "--realizations",
        "2",
    ]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains(
            "--seed 18446744073709551615 with --realizations 2: the seeds would pass u64::MAX"
        ) && err.contains("expected --seed at most 18446744073709551614"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn absurd_study_values_name_file_line_and_key() {
    let tmp = tempfile::tempdir().unwrap();
    let base = "speeds_kmh = [80]\ncrossfalls_pct = [0]\n[roads]\niri_m_per_km = [2]\n";
    let cases = [
        (
            "speeds_kmh = [1e-300]\ncrossfalls_pct = [0]\n[roads]\niri_m_per_km = [2]\n",
            "tiny.toml:1: field `speeds_kmh`: found `1e-300`, expected speeds from 1 to 250 km/h",
        ),
        (
            &*format!("{base}[road]\nlength_m = 1e12\n"),
            "long.toml:6: field `road.length_m`: found `1e12`, expected a length in (0, 100000] m",
        ),
        (
            &*format!("{base}[road]\nlead_in_m = 1e9\n"),
            "lead.toml:6: field `road.lead_in_m`: found `1e9`, expected a length in [0, 10000] m",
        ),
        (
            &*format!("{base}[road]\ntrack_width_m = 1e6\n"),
            "wide.toml:6: field `road.track_width_m`: found `1e6`, expected a distance in [0, 10] m",
        ),
    ];
    for (text, want) in cases {
        let name = want.split(':').next().unwrap();
        let path = tmp.path().join(name);
        fs::write(&path, text).unwrap();
        let out = tmp.path().join(format!("{name}.out"));
        let o = run(&["sweep", s(&path), "--out", s(&out)]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains(want), "want {want}\n got {err}");
        assert!(!out.exists());
    }
}

#[test]
fn a_crossfall_that_unloads_a_tyre_at_rest_names_the_study_line_and_key() {
    // A body 0.5 m off centre to the left on a 20 % crossfall falling left: the right
    // front tyre would have to pull (MODEL.md 3.5: statics are a linear solve).
    let dir = tempfile::tempdir().unwrap();
    fs::write(dir.path().join("offset.toml"), "e_s = 0.5\n").unwrap();
    let study = dir.path().join("s.toml");
    fs::write(
        &study,
        "speeds_kmh = [80]\ncrossfalls_pct = [0, 20]\nvehicles = [\"offset.toml\"]\n[roads]\niri_m_per_km = [2]\n",
    )
    .unwrap();
    let out = dir.path().join("out");
    let o = run(&[
        "sweep",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("s.toml:2: field `crossfalls_pct`: found 20")
            && err.contains("front_right tyre load -"),
        "{err}"
    );
    assert!(!out.exists());
}
