//! The metadata of a table as JSON: the sidecar `NAME.csv.meta.json` beside a
//! plain CSV file, and the `roadwear` key of a Parquet file's metadata.
//!
//! A plain CSV holds a header and rows only, so that any CSV reader
//! (`csv.DictReader`, `numpy.genfromtxt`, a spreadsheet) reads it as it is;
//! what the `#` preamble said goes here:
//!
//! ```json
//! {
//!   "file": "forces.csv",
//!   "roadwear_version": "0.1.0",
//!   "command": "simulate",
//!   "preamble": ["roadwear 0.1.0 simulate: …", "speed_kmh: 80", …],
//!   "columns": [
//!     {"name": "distance_m", "unit": "m", "type": "f64", "description": "…"},
//!     …
//!   ],
//!   "rows": 20001
//! }
//! ```
//!
//! `type` is `f64`, `u64`, `bool` or `utf8` ([`Kind::name`]); an empty cell is
//! a missing value of any type. The bytes depend on the table only (no dates).

use std::io::{self, Write};

use super::json::string;
use super::{Column, Kind, TableWriter, Value};

/// Who wrote a table: the version of roadwear and the command.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Provenance {
    /// roadwear's version (`CARGO_PKG_VERSION`).
    pub version: String,
    /// The command that wrote it (`simulate`, `paper`, `sweep`, …).
    pub command: String,
}

impl Provenance {
    /// This roadwear's version and `command`.
    pub fn of(command: &str) -> Provenance {
        Provenance {
            version: env!("CARGO_PKG_VERSION").to_string(),
            command: command.to_string(),
        }
    }
}

/// The sidecar's name for the table file `file`: `forces.csv` → `forces.csv.meta.json`.
pub fn sidecar_name(file: &str) -> String {
    format!("{file}.meta.json")
}

/// The metadata JSON of a table (see the module's docs); `rows` is left out when `None`.
pub fn json(
    file: &str,
    who: &Provenance,
    preamble: &[String],
    columns: &[Column],
    rows: Option<u64>,
) -> String {
    let mut s = String::from("{\n");
    s.push_str(&format!("  \"file\": {},\n", string(file)));
    s.push_str(&format!(
        "  \"roadwear_version\": {},\n",
        string(&who.version)
    ));
    s.push_str(&format!("  \"command\": {},\n", string(&who.command)));
    let pre: Vec<String> = preamble
        .iter()
        .map(|l| format!("    {}", string(l)))
        .collect();
    if pre.is_empty() {
        s.push_str("  \"preamble\": [],\n");
    } else {
        s.push_str(&format!("  \"preamble\": [\n{}\n  ],\n", pre.join(",\n")));
    }
    let cols: Vec<String> = columns
        .iter()
        .map(|c| {
            format!(
                "    {{\"name\": {}, \"unit\": {}, \"type\": {}, \"description\": {}}}",
                string(&c.name),
                string(&c.unit),
                string(c.kind.name()),
                string(&c.description)
            )
        })
        .collect();
    if cols.is_empty() {
        s.push_str("  \"columns\": []");
    } else {
        s.push_str(&format!("  \"columns\": [\n{}\n  ]", cols.join(",\n")));
    }
    if let Some(n) = rows {
        s.push_str(&format!(",\n  \"rows\": {n}"));
    }
    s.push_str("\n}\n");
    s
}

/// Writes the sidecar of the table file `file` to `W` at [`TableWriter::finish`]
/// (it counts the rows; it keeps none). Checks that each row is as long as the
/// columns and each value of the column's [`Kind`], so the sidecar says the truth.
#[derive(Debug)]
pub struct MetaWriter<W: Write> {
    out: W,
    file: String,
    who: Provenance,
    preamble: Vec<String>,
    columns: Vec<Column>,
    rows: u64,
}

impl<W: Write> MetaWriter<W> {
    /// The sidecar of the table file named `file` (as written in it), by `who`.
    pub fn new(out: W, file: &str, who: &Provenance) -> Self {
        MetaWriter {
            out,
            file: file.to_string(),
            who: who.clone(),
            preamble: Vec::new(),
            columns: Vec::new(),
            rows: 0,
        }
    }
}

/// An error if `row` does not fit `columns` (length, and each value's kind).
pub fn check_row(columns: &[Column], row: &[Value]) -> io::Result<()> {
    if row.len() != columns.len() {
        return Err(io::Error::new(
            io::ErrorKind::InvalidData,
            format!(
                "a row of {} values for {} columns",
                row.len(),
                columns.len()
            ),
        ));
    }
    for (c, v) in columns.iter().zip(row) {
        let fits = matches!(
            (c.kind, v),
            (_, Value::Empty)
                | (Kind::F64, Value::Num(_))
                | (Kind::U64, Value::Int(_))
                | (Kind::Bool, Value::Bool(_))
                | (Kind::Text, Value::Text(_))
        );
        if !fits {
            return Err(io::Error::new(
                io::ErrorKind::InvalidData,
                format!(
                    "column `{}` holds {} values, got {v:?}",
                    c.name,
                    c.kind.name()
                ),
            ));
        }
    }
    Ok(())
}

impl<W: Write> TableWriter for MetaWriter<W> {
    fn begin(&mut self, preamble: &[String], columns: &[Column]) -> io::Result<()> {
        self.preamble = preamble.to_vec();
        self.columns = columns.to_vec();
        self.rows = 0;
        Ok(())
    }

    fn row(&mut self, row: &[Value]) -> io::Result<()> {
        check_row(&self.columns, row)?;
        self.rows += 1;
        Ok(())
    }

    fn finish(&mut self) -> io::Result<()> {
        let text = json(
            &self.file,
            &self.who,
            &self.preamble,
            &self.columns,
            Some(self.rows),
        );
        self.out.write_all(text.as_bytes())?;
        self.out.flush()
    }
}

#[cfg(test)]
mod unit_tests {
    use super::*;
    use crate::table::Table;

    #[test]
    fn a_sidecar() {
        let mut t = Table::new(vec![
            Column::new("x_m", "m").described("chainage"),
            Column::new("name", "").of(Kind::Text),
        ]);
        t.preamble.push("say \"hi\"".into());
        t.rows.push(vec![Value::Num(1.5), Value::text("a")]);
        t.rows.push(vec![Value::Empty, Value::Empty]);
        let who = Provenance {
            version: "9.9.9".into(),
            command: "test".into(),
        };
        let mut out = Vec::new();
        t.write(&mut MetaWriter::new(&mut out, "t.csv", &who))
            .unwrap();
        assert_eq!(
            String::from_utf8(out).unwrap(),
            "{\n  \"file\": \"t.csv\",\n  \"roadwear_version\": \"9.9.9\",\n  \"command\": \"test\",\n  \
             \"preamble\": [\n    \"say \\\"hi\\\"\"\n  ],\n  \"columns\": [\n    \
             {\"name\": \"x_m\", \"unit\": \"m\", \"type\": \"f64\", \"description\": \"chainage\"},\n    \
             {\"name\": \"name\", \"unit\": \"\", \"type\": \"utf8\", \"description\": \"\"}\n  ],\n  \"rows\": 2\n}\n"
        );
        // A value of the wrong kind, or a short row, is refused.
        t.rows.push(vec![Value::text("x"), Value::Empty]);
        let e = t
            .write(&mut MetaWriter::new(Vec::new(), "t.csv", &who))
            .unwrap_err();
        assert!(
            e.to_string().contains("column `x_m` holds f64 values"),
            "{e}"
        );
        t.rows.pop();
        t.rows.push(vec![Value::Empty]);
        let e = t
            .write(&mut MetaWriter::new(Vec::new(), "t.csv", &who))
            .unwrap_err();
        assert!(
            e.to_string().contains("a row of 1 values for 2 columns"),
            "{e}"
        );
    }
}
