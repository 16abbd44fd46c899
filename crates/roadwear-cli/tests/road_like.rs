//! `roadwear road generate --like FILE` and `--coherence FILE.csv` end to end.

use std::fs;
use std::path::Path;

use crate::util::{Csv, run as roadwear, stderr};

fn p(path: &Path) -> &str {
    path.to_str().expect("temp paths are UTF-8")
}

fn ok(args: &[&str]) -> String {
    let o = roadwear(args);
    assert!(o.status.success(), "roadwear {args:?}: {}", stderr(&o));
    stderr(&o)
}

/// The number after `key` in `text`.
fn number_after(text: &str, key: &str) -> f64 {
    let i = text
        .find(key)
        .unwrap_or_else(|| panic!("no `{key}` in {text}"))
        + key.len();
    let tail: String = text[i..]
        .chars()
        .take_while(|c| c.is_ascii_digit() || "+-.e".contains(*c))
        .collect();
    tail.parse().unwrap_or_else(|_| panic!("`{key}`: {tail}"))
}

#[test]
fn like_a_measured_shaped_file_with_a_grade_at_quarter_metre_spacing() {
    let dir = tempfile::tempdir().unwrap();
    let fine = dir.path().join("fine.csv");
    ok(&[
        "road",
        "generate",
        "--gd0",
        "256e-6",
        "--length",
        "1500",
        "--lead-in",
        "0",
        "--seed",
        "4",
        "--out",
        p(&fine),
    ]);
    // Every 5th sample (0.25 m), as is and on absolute elevations ~500 m on a 2 % grade.
    let csv = Csv::read(&fine);
    let write = |name: &str, graded: bool| {
        let mut text = String::from("distance_m,left_m,right_m\n");
        for row in csv.rows.iter().step_by(5) {
            let x: f64 = row[0].parse().unwrap();
            let base = if graded { 500.0 + 0.02 * x } else { 0.0 };
            let l: f64 = row[1].parse().unwrap();
            let r: f64 = row[2].parse().unwrap();
            text.push_str(&format!("{x},{},{}\n", base + l, base + r));
        }
        let path = dir.path().join(name);
        fs::write(&path, text).unwrap();
        path
    };
    let flat = write("flat.csv", false);
    let measured = write("measured.csv", true);
    let out = dir.path().join("like.csv");
    let err = ok(&[
        "road",
        "generate",
        "--like",
        p(&measured),
        "--seed",
        "9",
        "--out",
        p(&out),
    ]);
    let err_flat = ok(&[
        "road",
        "generate",
        "--like",
        p(&flat),
        "--seed",
        "9",
        "--out",
        p(&dir.path().join("like_flat.csv")),
    ]);
    let gd0 = number_after(&err, "G_d(n0) = ");
    let w = number_after(&err, ", w = ");
    // Detrended, the grade and the offset change nothing (printed to 5 digits).
    assert_eq!(gd0, number_after(&err_flat, "G_d(n0) = "));
    assert_eq!(w, number_after(&err_flat, ", w = "));
    // The decimation folds the 2–2.83 cycles/m band onto 1.17–2 cycles/m, which
    // flattens the fitted slope a little: loose bounds here, the library's tests
    // check the recovery against its sampling error.
    assert!((gd0 / 256e-6).ln().abs() < 0.25, "G_d(n0) {gd0}");
    assert!((w - 2.0).abs() < 0.2, "w {w}");
    assert!(err.contains("like fitted coherence γ²"), "{err}");
    let g = Csv::read(&out);
    assert!(
        g.comments.iter().any(|c| c.contains("dx_m: 0.25")),
        "{:?}",
        g.comments
    );
    assert!(
        g.comments
            .iter()
            .any(|c| c.contains("like fitted: G_d(n0)"))
    );
    assert!(
        g.comments.iter().any(|c| c.contains("section_m: 100 1610")),
        "{:?}",
        g.comments
    );
    // 100 m lead-in + 1500 m + 10 m tail at 0.25 m.
    assert_eq!(g.rows.len(), 6481); // 100 m lead-in + the file's 1510 m + 10 m tail at 0.25 m
}

#[test]
fn a_table_of_coherence_one_gives_identical_tracks() {
    let dir = tempfile::tempdir().unwrap();
    let table = dir.path().join("one.csv");
    fs::write(&table, "n_cycles_per_m,coherence\n0.01,1\n3,1\n").unwrap();
    let out = dir.path().join("r.csv");
    ok(&[
        "road",
        "generate",
        "--class",
        "C",
        "--length",
        "200",
        "--coherence",
        p(&table),
        "--out",
        p(&out),
    ]);
    let g = Csv::read(&out);
    assert!(g.rows.iter().all(|r| r[1] == r[2]));
    assert!(
        g.comments.iter().any(|c| c.contains("tabulated coherence")),
        "{:?}",
        g.comments
    );
}

#[test]
fn a_bad_table_names_its_line_and_field_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let table = dir.path().join("bad.csv");
    fs::write(&table, "n_cycles_per_m,coherence\n0.1,0.5\n0.05,0.4\n").unwrap();
    let out = dir.path().join("r.csv");
    let o = roadwear(&[
        "road",
        "generate",
        "--class",
        "C",
        "--coherence",
        p(&table),
        "--out",
        p(&out),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("bad.csv:3: field `n_cycles_per_m`: found `0.05`"),
        "{e}"
    );
    assert!(!out.exists());
    let o = roadwear(&[
        "road",
        "generate",
        "--like",
        "nonexistent.csv",
        "--out",
        p(&out),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(!out.exists());
}
