//! The tables as files: plain CSV with its `.csv.meta.json` sidecar, Parquet
//! (`--format parquet|both`) holding the same values bit for bit, and the old
//! `#` preamble with `--csv-comments`.

use std::fs;
use std::path::Path;

use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::record::Field;

use crate::util::{Csv, run, stderr};

fn ok(args: &[&str]) {
    let o = run(args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// A Parquet file's column names, rows (fields in column order) and key-value metadata.
type Parquet = (Vec<String>, Vec<Vec<Field>>, Vec<(String, String)>);

/// Read a Parquet file written by the tool.
fn read_parquet(path: &Path) -> Parquet {
    let r = SerializedFileReader::new(fs::File::open(path).unwrap()).unwrap();
    let meta = r.metadata().file_metadata();
    let names = meta
        .schema_descr()
        .columns()
        .iter()
        .map(|c| c.name().to_string())
        .collect();
    let kv = meta
        .key_value_metadata()
        .unwrap()
        .iter()
        .map(|e| (e.key.clone(), e.value.clone().unwrap_or_default()))
        .collect();
    let rows = r
        .get_row_iter(None)
        .unwrap()
        .map(|row| {
            row.unwrap()
                .get_column_iter()
                .map(|(_, f)| f.clone())
                .collect()
        })
        .collect();
    (names, rows, kv)
}

/// Assert the CSV table and the Parquet file hold the same values: numbers with
/// the same bits, whole numbers, flags and text equal, an empty cell a null; and
/// every unit of the sidecar in the Parquet metadata.
fn assert_same_table(csv_path: &Path, parquet_path: &Path) {
    let csv = Csv::read(csv_path);
    let (names, rows, kv) = read_parquet(parquet_path);
    assert_eq!(names, csv.header, "{}", parquet_path.display());
    assert_eq!(rows.len(), csv.rows.len(), "{}", parquet_path.display());
    for (k, (pr, cr)) in rows.iter().zip(&csv.rows).enumerate() {
        for (j, (f, c)) in pr.iter().zip(cr).enumerate() {
            let same = match f {
                Field::Null => c.is_empty(),
                Field::Double(x) => c.parse::<f64>().map(f64::to_bits) == Ok(x.to_bits()),
                Field::ULong(n) => c.parse::<u64>() == Ok(*n),
                Field::Bool(b) => c == if *b { "true" } else { "false" },
                Field::Str(s) => c == s,
                other => panic!("unexpected {other:?}"),
            };
            assert!(
                same,
                "{} row {k} `{}`: {f:?} vs `{c}`",
                parquet_path.display(),
                names[j]
            );
        }
    }
    let get = |key: &str| kv.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str());
    for (name, unit) in csv.header.iter().zip(&csv.units) {
        let want = (!unit.is_empty()).then_some(unit.as_str());
        assert_eq!(get(&format!("unit:{name}")), want, "{name}");
    }
    let meta: serde_json::Value = serde_json::from_str(get("roadwear").unwrap()).unwrap();
    let units: Vec<&str> = meta["columns"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["unit"].as_str().unwrap())
        .collect();
    assert_eq!(units, csv.units);
    let preamble: Vec<&str> = meta["preamble"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l.as_str().unwrap())
        .collect();
    assert_eq!(preamble, csv.comments);
}

fn simulate(out: &Path, extra: &[&str]) {
    let mut args = vec![
        "simulate",
        "--iri",
        "3",
        "--length",
        "300",
        "--speed",
        "80",
        "--crossfall",
        "2",
        "--segment",
        "100",
        "--out",
        p(out),
    ];
    args.extend_from_slice(extra);
    ok(&args);
}

#[test]
fn simulate_parquet_holds_the_csv_values_and_units_and_the_same_bytes_twice() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    simulate(&a, &["--format", "both"]);
    simulate(&b, &["--format", "parquet"]);
    for t in ["forces", "segments"] {
        assert_same_table(&a.join(format!("{t}.csv")), &a.join(format!("{t}.parquet")));
        // Same inputs, same bytes.
        assert_eq!(
            fs::read(a.join(format!("{t}.parquet"))).unwrap(),
            fs::read(b.join(format!("{t}.parquet"))).unwrap(),
            "{t}.parquet"
        );
        assert!(!b.join(format!("{t}.csv")).exists(), "parquet only");
        assert!(!b.join(format!("{t}.csv.meta.json")).exists());
    }
    let forces = Csv::read(&a.join("forces.csv"));
    assert_eq!(forces.rows.len(), 6001, "300 m at 0.05 m");
    assert_eq!(forces.units[1], "N");
}

#[test]
fn csv_comments_give_the_old_file_and_no_sidecar() {
    let dir = tempfile::tempdir().unwrap();
    let (plain, old) = (dir.path().join("plain"), dir.path().join("old"));
    simulate(&plain, &[]);
    simulate(&old, &["--csv-comments"]);
    for t in ["forces.csv", "segments.csv"] {
        let with = fs::read_to_string(old.join(t)).unwrap();
        let without = fs::read_to_string(plain.join(t)).unwrap();
        assert!(!old.join(format!("{t}.meta.json")).exists());
        // The old file is the preamble as `# ` lines, then the plain file's bytes.
        let meta = Csv::read(&plain.join(t));
        let head: String = meta.comments.iter().map(|l| format!("# {l}\n")).collect();
        assert_eq!(with, format!("{head}{without}"), "{t}");
        assert!(head.starts_with("# roadwear "), "{head}");
    }
}

#[test]
fn sweep_tables_in_parquet_with_text_counts_flags_and_nulls() {
    let dir = tempfile::tempdir().unwrap();
    let road = dir.path().join("road.csv");
    ok(&[
        "road",
        "generate",
        "--iri",
        "2",
        "--seed",
        "5",
        "--length",
        "400",
        "--out",
        p(&road),
    ]);
    let study = dir.path().join("study.toml");
    fs::write(
        &study,
        "speeds_kmh = [60, 90]\ncrossfalls_pct = [0, 3]\nrealizations = 2\n\
         [roads]\niri_m_per_km = [2]\nfiles = [\"road.csv\"]\n\
         [road]\nlength_m = 200\nlead_in_m = 50\n",
    )
    .unwrap();
    let out = dir.path().join("s");
    ok(&[
        "sweep",
        p(&study),
        "--out",
        p(&out),
        "--format",
        "both",
        "--threads",
        "2",
    ]);
    for t in ["runs", "cells"] {
        assert_same_table(
            &out.join(format!("{t}.csv")),
            &out.join(format!("{t}.parquet")),
        );
    }
    // The road file's runs have no seed and no IRI target: nulls in Parquet.
    let runs = Csv::read(&out.join("runs.csv"));
    let seed = runs.col("seed");
    assert!(runs.rows.iter().any(|r| r[seed].is_empty()));
    assert!(runs.rows.iter().any(|r| !r[seed].is_empty()));
    let (names, rows, _) = read_parquet(&out.join("runs.parquet"));
    let at = |n: &str| names.iter().position(|c| c == n).unwrap();
    assert!(rows.iter().any(|r| r[at("seed")] == Field::Null));
    assert!(
        rows.iter()
            .all(|r| matches!(r[at("nonlinear_run")], Field::Bool(_)))
    );
    assert!(
        rows.iter()
            .all(|r| matches!(r[at("vehicle")], Field::Str(_)))
    );
    assert!(
        rows.iter()
            .all(|r| matches!(r[at("realization")], Field::ULong(_)))
    );
    let summary: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let files: Vec<&str> = summary["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap())
        .collect();
    for f in [
        "runs.csv",
        "runs.csv.meta.json",
        "runs.parquet",
        "cells.csv",
        "cells.csv.meta.json",
        "cells.parquet",
    ] {
        assert!(files.contains(&f), "{files:?}");
        assert!(out.join(f).is_file(), "{f}");
    }
}

#[test]
fn a_bad_format_is_a_usage_error() {
    let dir = tempfile::tempdir().unwrap();
    let o = run(&[
        "simulate",
        "--iri",
        "3",
        "--speed",
        "80",
        "--crossfall",
        "0",
        "--format",
        "xlsx",
        "--out",
        p(&dir.path().join("x")),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("xlsx"), "{}", stderr(&o));
    assert!(!dir.path().join("x").exists());
}
