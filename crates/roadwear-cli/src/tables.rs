//! How the commands write their tables: `--format` and `--csv-comments`.
//!
//! A table `NAME` is written, into a command's [`OutputSet`], as
//!
//! | flags | files |
//! | --- | --- |
//! | (default, `--format csv`) | `NAME.csv` (a header and rows, nothing else) and `NAME.csv.meta.json` (the notes and inputs, each column's unit, type and description, the version and command: [`roadwear_io::table::meta`]) |
//! | `--csv-comments` | `NAME.csv` with the notes as `#` lines before the header, as roadwear wrote it before, and no sidecar |
//! | `--format parquet` | `NAME.parquet` (typed columns, units and notes in its metadata: [`roadwear_io::table::parquet`]) |
//! | `--format both` | all of them |
//!
//! Tables that are only CSV (`failures.csv`, `table5_1.csv`) follow `--csv-comments`
//! and stay CSV whatever `--format` says.

use std::io::{self, BufWriter};
use std::path::PathBuf;

use clap::{Args, ValueEnum};
use roadwear_io::table::csv::CsvWriter;
use roadwear_io::table::meta::{MetaWriter, Provenance, sidecar_name};
use roadwear_io::table::parquet::ParquetWriter;
use roadwear_io::table::{Column, Table, TableWriter, Tee, Value};

use crate::CliError;
use crate::output::OutputSet;

/// The file format of the tables a command writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ValueEnum)]
pub enum TableFormat {
    /// Plain CSV with a `.csv.meta.json` sidecar (or `#` lines with --csv-comments).
    #[default]
    Csv,
    /// Parquet (typed columns; units and notes in the file's metadata).
    Parquet,
    /// CSV and Parquet.
    Both,
}

/// `--format` and `--csv-comments`, for every command that writes tables.
#[derive(Debug, Clone, Default, Args)]
pub struct TableArgs {
    /// File format of the tables (runs, cells, forces, segments): csv (a header
    /// and rows, the units and notes in NAME.csv.meta.json beside it), parquet
    /// (NAME.parquet, units and notes in its metadata) or both.
    #[arg(long, value_enum, value_name = "FORMAT", default_value_t = TableFormat::Csv)]
    pub format: TableFormat,
    /// Write the notes and inputs into the CSV files as `#` lines before the
    /// header, as earlier versions did, instead of into NAME.csv.meta.json.
    #[arg(long)]
    pub csv_comments: bool,
}

impl TableArgs {
    /// Whether table `stem` is written as CSV (tables without a Parquet form always are).
    fn csv(&self, parquet_ok: bool) -> bool {
        !parquet_ok || self.format != TableFormat::Parquet
    }

    /// Whether table `stem` is written as Parquet.
    fn parquet(&self, parquet_ok: bool) -> bool {
        parquet_ok && self.format != TableFormat::Csv
    }

    /// Every name table `stem` may be written under, whatever the flags (for
    /// [`OutputSet::begin`]'s early check).
    pub fn all_names(stem: &str) -> [String; 3] {
        let csv = format!("{stem}.csv");
        [sidecar_name(&csv), format!("{stem}.parquet"), csv]
    }

    /// The files table `stem` is written to with these flags, in order; Parquet only
    /// if `parquet_ok`.
    pub fn names(&self, stem: &str, parquet_ok: bool) -> Vec<String> {
        let mut v = Vec::new();
        if self.csv(parquet_ok) {
            let csv = format!("{stem}.csv");
            if !self.csv_comments {
                v.push(sidecar_name(&csv));
            }
            v.push(csv);
        }
        if self.parquet(parquet_ok) {
            v.push(format!("{stem}.parquet"));
        }
        // The CSV first, its sidecar after it.
        v.sort_by_key(|n| (n.ends_with(".parquet"), n.ends_with(".meta.json")));
        v
    }

    /// Create the files of table `stem` in `set` (see the module's docs), written
    /// by `who`; Parquet only if `parquet_ok`.
    pub fn open(
        &self,
        set: &mut OutputSet,
        stem: &str,
        parquet_ok: bool,
        who: &Provenance,
    ) -> Result<TableFiles, CliError> {
        let mut files = TableFiles {
            tee: Tee::default(),
            names: self.names(stem, parquet_ok),
        };
        for name in files.names.clone() {
            let path = set.target().join(&name);
            let out = BufWriter::new(set.create(&name)?);
            let inner: Box<dyn TableWriter> = if name.ends_with(".parquet") {
                Box::new(ParquetWriter::new(out, &name, who))
            } else if let Some(csv) = name.strip_suffix(".meta.json") {
                Box::new(MetaWriter::new(out, csv, who))
            } else if self.csv_comments {
                Box::new(CsvWriter::new(out))
            } else {
                Box::new(CsvWriter::plain(out))
            };
            files.tee.writers.push(Box::new(Named { path, inner }));
        }
        Ok(files)
    }

    /// Write the whole `table` as `stem` into `set`; the names of the files written.
    pub fn write(
        &self,
        set: &mut OutputSet,
        stem: &str,
        parquet_ok: bool,
        who: &Provenance,
        table: &Table,
    ) -> Result<Vec<String>, CliError> {
        let mut files = self.open(set, stem, parquet_ok, who)?;
        table.write(&mut files).map_err(write_error)?;
        Ok(files.names)
    }
}

/// An error of [`TableFiles`] (its message names the file) as a run failure.
pub fn write_error(e: io::Error) -> CliError {
    CliError::run(e)
}

/// One table's files being written: a [`TableWriter`] whose errors name the file.
#[derive(Debug)]
pub struct TableFiles {
    tee: Tee<'static>,
    names: Vec<String>,
}

impl TableFiles {
    /// The names of the files, in the output folder.
    pub fn names(&self) -> &[String] {
        &self.names
    }
}

impl TableWriter for TableFiles {
    fn begin(&mut self, preamble: &[String], columns: &[Column]) -> io::Result<()> {
        self.tee.begin(preamble, columns)
    }

    fn row(&mut self, row: &[Value]) -> io::Result<()> {
        self.tee.row(row)
    }

    fn finish(&mut self) -> io::Result<()> {
        self.tee.finish()
    }
}

/// A writer whose errors start `PATH: cannot write:`.
struct Named {
    path: PathBuf,
    inner: Box<dyn TableWriter>,
}

impl Named {
    fn wrap(&self, e: io::Error) -> io::Error {
        io::Error::new(
            e.kind(),
            format!("{}: cannot write: {e}", self.path.display()),
        )
    }
}

impl TableWriter for Named {
    fn begin(&mut self, preamble: &[String], columns: &[Column]) -> io::Result<()> {
        self.inner
            .begin(preamble, columns)
            .map_err(|e| self.wrap(e))
    }

    fn row(&mut self, row: &[Value]) -> io::Result<()> {
        self.inner.row(row).map_err(|e| self.wrap(e))
    }

    fn finish(&mut self) -> io::Result<()> {
        self.inner.finish().map_err(|e| self.wrap(e))
    }
}

#[cfg(test)]
mod unit_tests {
    use super::*;

    #[test]
    fn names_follow_the_flags() {
        let t = |format, csv_comments| TableArgs {
            format,
            csv_comments,
        };
        assert_eq!(
            t(TableFormat::Csv, false).names("runs", true),
            ["runs.csv", "runs.csv.meta.json"]
        );
        assert_eq!(t(TableFormat::Csv, true).names("runs", true), ["runs.csv"]);
        assert_eq!(
            t(TableFormat::Parquet, false).names("runs", true),
            ["runs.parquet"]
        );
        assert_eq!(
            t(TableFormat::Both, true).names("runs", true),
            ["runs.csv", "runs.parquet"]
        );
        // A table without a Parquet form stays CSV.
        assert_eq!(
            t(TableFormat::Parquet, false).names("failures", false),
            ["failures.csv", "failures.csv.meta.json"]
        );
    }
}
