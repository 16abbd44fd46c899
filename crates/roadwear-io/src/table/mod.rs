//! Tables as data, and one writer per file format.
//!
//! A [`Table`] is a preamble of metadata lines, named [`Column`]s (with their
//! units) and rows of typed [`Value`]s. A writer turns it into a file format:
//! [`csv::CsvWriter`] (the `#` preamble, a header, RFC 4180 fields, numbers in
//! the shortest round-trip form of [`crate::fmt_f64`]) and
//! [`json::JsonWriter`], [`parquet::ParquetWriter`] (typed columns, units in
//! the file's metadata) and [`meta::MetaWriter`] (the `NAME.csv.meta.json`
//! sidecar beside a plain CSV: preamble, columns, units, types). [`Tee`] writes
//! one table to several of them at once. A new format is one more file
//! implementing [`TableWriter`].
//!
//! Long tables (10⁷ rows of `forces.csv`) need not be held: call a writer's
//! [`TableWriter::begin`], then [`TableWriter::row`] per row, then
//! [`TableWriter::finish`].
//!
//! The schemas of roadwear's own tables live once each: the study's run, cell
//! and failure tables in [`study`] (column names from
//! [`roadwear::study::columns`]), `forces.csv` in [`forces`], `segments.csv` in [`segments`], Table 5-1 in
//! [`paper`].
//!
//! ```
//! use roadwear_io::table::{Column, Table, Value};
//!
//! let mut t = Table::new(vec![Column::new("distance_m", "m"), Column::new("note", "")]);
//! t.preamble.push("made by a doctest".into());
//! t.rows.push(vec![Value::Num(0.5), Value::Text("a, b".into())]);
//! t.rows.push(vec![Value::Num(1e-7), Value::Empty]);
//! assert_eq!(t.to_csv(), "# made by a doctest\ndistance_m,note\n0.5,\"a, b\"\n1e-7,\n");
//! assert!(t.to_json().contains("\"rows\": ["));
//! ```

pub mod csv;
pub mod forces;
pub mod json;
pub mod meta;
pub mod paper;
pub mod parquet;
pub mod segments;
pub mod study;

use std::io;

/// What a column holds: the type of its non-empty cells (Parquet's column type).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Kind {
    /// [`Value::Num`]: a 64-bit float.
    #[default]
    F64,
    /// [`Value::Int`]: an unsigned 64-bit whole number.
    U64,
    /// [`Value::Bool`].
    Bool,
    /// [`Value::Text`]: UTF-8.
    Text,
}

impl Kind {
    /// The name in a sidecar's `type` (`f64`, `u64`, `bool`, `utf8`).
    pub fn name(self) -> &'static str {
        match self {
            Kind::F64 => "f64",
            Kind::U64 => "u64",
            Kind::Bool => "bool",
            Kind::Text => "utf8",
        }
    }
}

/// A named column: its unit (empty for a label, a count or a ratio), the kind of
/// its values and what it is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Column {
    /// Header name (with its unit in the name where the file has one: `speed_kmh`).
    pub name: String,
    /// Unit, as a person writes it (`km/h`, `%`, `N`); empty if none.
    pub unit: String,
    /// The kind of its non-empty cells (numbers unless said otherwise).
    pub kind: Kind,
    /// What the column is, for the metadata files (may be empty).
    pub description: String,
}

impl Column {
    /// A column `name` in `unit`, of numbers.
    pub fn new(name: impl Into<String>, unit: impl Into<String>) -> Column {
        Column {
            name: name.into(),
            unit: unit.into(),
            kind: Kind::F64,
            description: String::new(),
        }
    }

    /// The column with values of `kind`.
    pub fn of(mut self, kind: Kind) -> Column {
        self.kind = kind;
        self
    }

    /// The column with its description.
    pub fn described(mut self, description: impl Into<String>) -> Column {
        self.description = description.into();
        self
    }

    /// Columns from `(name, unit)` pairs.
    pub fn list(spec: &[(&str, &str)]) -> Vec<Column> {
        spec.iter().map(|&(n, u)| Column::new(n, u)).collect()
    }
}

/// One typed cell.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// A number (written in the shortest round-trip form).
    Num(f64),
    /// A whole number (a count, a seed, an index).
    Int(u64),
    /// A flag.
    Bool(bool),
    /// Text (quoted in CSV when it needs to be).
    Text(String),
    /// Nothing (an empty CSV field, JSON `null`).
    Empty,
}

impl Value {
    /// [`Value::Num`], or [`Value::Empty`] when absent.
    pub fn opt_num(x: Option<f64>) -> Value {
        x.map_or(Value::Empty, Value::Num)
    }

    /// [`Value::Int`], or [`Value::Empty`] when absent.
    pub fn opt_int(x: Option<u64>) -> Value {
        x.map_or(Value::Empty, Value::Int)
    }

    /// [`Value::Text`] of `s`.
    pub fn text(s: impl Into<String>) -> Value {
        Value::Text(s.into())
    }
}

/// A whole table in memory: preamble, columns, rows.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    /// Metadata lines (inputs, notes), written before the header (CSV: as `#` lines).
    pub preamble: Vec<String>,
    /// The columns.
    pub columns: Vec<Column>,
    /// The rows, each as long as `columns`.
    pub rows: Vec<Vec<Value>>,
}

impl Table {
    /// An empty table with these columns.
    pub fn new(columns: Vec<Column>) -> Table {
        Table {
            columns,
            ..Table::default()
        }
    }

    /// Write the whole table with `w`.
    pub fn write(&self, w: &mut dyn TableWriter) -> io::Result<()> {
        w.begin(&self.preamble, &self.columns)?;
        for r in &self.rows {
            w.row(r)?;
        }
        w.finish()
    }

    /// The table as CSV text.
    pub fn to_csv(&self) -> String {
        let mut out = Vec::new();
        // Writing to a Vec cannot fail.
        let _ = self.write(&mut csv::CsvWriter::new(&mut out));
        String::from_utf8(out).unwrap_or_default()
    }

    /// The table as JSON text.
    pub fn to_json(&self) -> String {
        let mut out = Vec::new();
        let _ = self.write(&mut json::JsonWriter::new(&mut out));
        String::from_utf8(out).unwrap_or_default()
    }
}

/// Writes one table to several writers at once (CSV, its sidecar, Parquet).
#[derive(Default)]
pub struct Tee<'a> {
    /// The writers, in order.
    pub writers: Vec<Box<dyn TableWriter + 'a>>,
}

impl std::fmt::Debug for Tee<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Tee({} writers)", self.writers.len())
    }
}

impl TableWriter for Tee<'_> {
    fn begin(&mut self, preamble: &[String], columns: &[Column]) -> io::Result<()> {
        self.writers
            .iter_mut()
            .try_for_each(|w| w.begin(preamble, columns))
    }

    fn row(&mut self, row: &[Value]) -> io::Result<()> {
        self.writers.iter_mut().try_for_each(|w| w.row(row))
    }

    fn finish(&mut self) -> io::Result<()> {
        self.writers.iter_mut().try_for_each(|w| w.finish())
    }
}

/// A file format for tables, written row by row.
pub trait TableWriter {
    /// Start the table: its preamble and columns.
    fn begin(&mut self, preamble: &[String], columns: &[Column]) -> io::Result<()>;
    /// One row, as long as the columns.
    fn row(&mut self, row: &[Value]) -> io::Result<()>;
    /// End the table and flush.
    fn finish(&mut self) -> io::Result<()>;
}

/// Write `columns` (equal-length numeric columns, any number of them) as rows
/// of numbers with `w`, after [`TableWriter::begin`]: row `k` holds `columns[j][k]`.
pub fn write_numeric_columns(w: &mut dyn TableWriter, columns: &[&[f64]]) -> io::Result<()> {
    let n = columns.iter().map(|c| c.len()).min().unwrap_or(0);
    let mut row = vec![Value::Empty; columns.len()];
    for k in 0..n {
        for (v, c) in row.iter_mut().zip(columns) {
            *v = Value::Num(c[k]);
        }
        w.row(&row)?;
    }
    Ok(())
}
