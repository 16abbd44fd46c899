//! What every test of the binary needs: run it, read what it printed.

use std::fs;
use std::path::Path;
use std::process::{Command, Output};

/// The `roadwear` binary built for these tests.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_roadwear"))
}

/// Run `roadwear ARGS` to completion.
pub fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("the roadwear binary runs")
}

/// Its stdout, lossily as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Its stderr, lossily as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A CSV table written by the tool: a header and rows, and its preamble (from the
/// `NAME.csv.meta.json` sidecar, or from the `#` lines of `--csv-comments`).
pub struct Csv {
    /// The preamble lines (without `# `).
    pub comments: Vec<String>,
    /// The column names.
    pub header: Vec<String>,
    /// The cells, row by row.
    pub rows: Vec<Vec<String>>,
    /// Each column's unit (from the sidecar; empty strings without one).
    pub units: Vec<String>,
}

impl Csv {
    /// Read `path` (panics with its name if it cannot). A file with a sidecar must
    /// be plain: parsed by the `csv` crate as it is (no comment lines), every
    /// record as long as the header, and the sidecar naming every column with
    /// its unit and type.
    pub fn read(path: &Path) -> Csv {
        let text = fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let sidecar = path.with_file_name(format!(
            "{}.meta.json",
            path.file_name().unwrap().to_string_lossy()
        ));
        if text.starts_with('#') {
            assert!(
                !sidecar.exists(),
                "{}: # lines and a sidecar",
                path.display()
            );
            let comments = text
                .lines()
                .take_while(|l| l.starts_with('#'))
                .map(|l| l.strip_prefix("# ").unwrap_or(l).to_string())
                .collect();
            let body: String = text
                .lines()
                .filter(|l| !l.starts_with('#'))
                .map(|l| format!("{l}\n"))
                .collect();
            let (header, rows) = parse_plain(&body, path);
            let units = vec![String::new(); header.len()];
            return Csv {
                comments,
                header,
                rows,
                units,
            };
        }
        let (header, rows) = parse_plain(&text, path);
        let meta: serde_json::Value = serde_json::from_str(
            &fs::read_to_string(&sidecar).unwrap_or_else(|e| panic!("{}: {e}", sidecar.display())),
        )
        .unwrap_or_else(|e| panic!("{}: {e}", sidecar.display()));
        assert_eq!(
            meta["file"].as_str(),
            path.file_name().unwrap().to_str(),
            "{}",
            sidecar.display()
        );
        assert_eq!(meta["rows"].as_u64(), Some(rows.len() as u64));
        let cols = meta["columns"].as_array().expect("columns");
        let names: Vec<&str> = cols.iter().map(|c| c["name"].as_str().unwrap()).collect();
        assert_eq!(
            names,
            header,
            "{}: the sidecar's columns",
            sidecar.display()
        );
        let units: Vec<String> = cols
            .iter()
            .map(|c| c["unit"].as_str().expect("a unit per column").to_string())
            .collect();
        // Every non-empty cell of a typed column parses as its type.
        for (j, c) in cols.iter().enumerate() {
            let ty = c["type"].as_str().unwrap();
            for r in rows.iter().filter(|r| !r[j].is_empty()) {
                let ok = match ty {
                    "f64" => r[j].parse::<f64>().is_ok(),
                    "u64" => r[j].parse::<u64>().is_ok(),
                    "bool" => r[j] == "true" || r[j] == "false",
                    "utf8" => true,
                    t => panic!("type {t}"),
                };
                assert!(
                    ok,
                    "{}: `{}` is not {ty} ({})",
                    path.display(),
                    r[j],
                    names[j]
                );
            }
        }
        let comments = meta["preamble"]
            .as_array()
            .expect("preamble")
            .iter()
            .map(|l| l.as_str().unwrap().to_string())
            .collect();
        Csv {
            comments,
            header,
            rows,
            units,
        }
    }

    /// The index of column `name` (panics if there is none).
    pub fn col(&self, name: &str) -> usize {
        self.header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column `{name}` in {:?}", self.header))
    }

    /// Column `name` as numbers (panics on a cell that is not one).
    pub fn f64s(&self, name: &str) -> Vec<f64> {
        let c = self.col(name);
        self.rows
            .iter()
            .map(|r| {
                r[c].parse::<f64>()
                    .unwrap_or_else(|_| panic!("`{name}`: `{}` is not a number", r[c]))
            })
            .collect()
    }
}

/// Header and records of plain CSV `text`, by the `csv` crate (RFC 4180, no
/// comment lines), each record as long as the header.
fn parse_plain(text: &str, path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::ReaderBuilder::new().from_reader(text.as_bytes());
    let header: Vec<String> = r
        .headers()
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .iter()
        .map(String::from)
        .collect();
    let rows = r
        .records()
        .map(|rec| {
            let rec = rec.unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert_eq!(rec.len(), header.len(), "{}", path.display());
            rec.iter().map(String::from).collect()
        })
        .collect();
    (header, rows)
}
