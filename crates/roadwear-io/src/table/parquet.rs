//! The Parquet table writer: one typed, nullable column per [`Column`].
//!
//! Column types from the column's [`Kind`]: `f64` → `DOUBLE`, `u64` → `INT64`
//! annotated unsigned, `bool` → `BOOLEAN`, `utf8` → `BYTE_ARRAY` annotated
//! `STRING`; every column is `OPTIONAL`, an empty cell is a null. Values are
//! stored as they are (an `f64` read back is the same bits). The file's
//! key-value metadata holds `roadwear` (the JSON of [`super::meta::json`]:
//! preamble, columns with units, types and descriptions, version, command) and
//! one `unit:COLUMN` key per column with a unit. Uncompressed (no codec is
//! built in, which keeps the build short), dictionary-encoded where that pays;
//! `created_by` is `roadwear VERSION` and nothing else depends on the time
//! or the machine, so the same table gives the same bytes.
//!
//! Rows are buffered [`ROW_GROUP_ROWS`] at a time and written as one row group.

use std::io::{self, Write};
use std::sync::Arc;

use parquet::basic::{IntType, LogicalType, Repetition, Type as PhysicalType};
use parquet::data_type::{BoolType, ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::errors::ParquetError;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;

use super::meta::{Provenance, check_row, json};
use super::{Column, Kind, TableWriter, Value};

/// Rows per row group (a 10⁷-row `forces` table is 77 groups of ~10 MB each in memory).
pub const ROW_GROUP_ROWS: usize = 1 << 17;

/// The values of one column in the current row group, and its definition levels
/// (1 for a value, 0 for a null).
#[derive(Debug)]
enum Buffer {
    F64(Vec<f64>),
    U64(Vec<i64>),
    Bool(Vec<bool>),
    Text(Vec<ByteArray>),
}

/// Writes a table as a Parquet file to `W` (buffer it for files).
pub struct ParquetWriter<W: Write + Send> {
    out: Option<W>,
    file: Option<SerializedFileWriter<W>>,
    name: String,
    who: Provenance,
    columns: Vec<Column>,
    buffers: Vec<(Buffer, Vec<i16>)>,
    rows: usize,
}

impl<W: Write + Send> std::fmt::Debug for ParquetWriter<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "ParquetWriter({})", self.name)
    }
}

fn io_error(e: ParquetError) -> io::Error {
    io::Error::other(e.to_string())
}

impl<W: Write + Send> ParquetWriter<W> {
    /// A writer into `out` of the table file named `name` (for its metadata), by `who`.
    pub fn new(out: W, name: &str, who: &Provenance) -> Self {
        ParquetWriter {
            out: Some(out),
            file: None,
            name: name.to_string(),
            who: who.clone(),
            columns: Vec::new(),
            buffers: Vec::new(),
            rows: 0,
        }
    }

    /// The Parquet schema of `columns`.
    fn schema(columns: &[Column]) -> Result<Type, ParquetError> {
        let fields = columns
            .iter()
            .map(|c| {
                let b = match c.kind {
                    Kind::F64 => Type::primitive_type_builder(&c.name, PhysicalType::DOUBLE),
                    Kind::U64 => Type::primitive_type_builder(&c.name, PhysicalType::INT64)
                        .with_logical_type(Some(LogicalType::Integer(IntType {
                            bit_width: 64,
                            is_signed: false,
                        }))),
                    Kind::Bool => Type::primitive_type_builder(&c.name, PhysicalType::BOOLEAN),
                    Kind::Text => Type::primitive_type_builder(&c.name, PhysicalType::BYTE_ARRAY)
                        .with_logical_type(Some(LogicalType::String)),
                };
                b.with_repetition(Repetition::OPTIONAL)
                    .build()
                    .map(Arc::new)
            })
            .collect::<Result<Vec<_>, _>>()?;
        Type::group_type_builder("schema")
            .with_fields(fields)
            .build()
    }

    /// Write the buffered rows as one row group.
    fn flush_group(&mut self) -> io::Result<()> {
        let Some(file) = self.file.as_mut() else {
            return Ok(());
        };
        if self.rows == 0 {
            return Ok(());
        }
        let mut group = file.next_row_group().map_err(io_error)?;
        for (buffer, defs) in &mut self.buffers {
            let mut col = group
                .next_column()
                .map_err(io_error)?
                .ok_or_else(|| io::Error::other("fewer Parquet columns than buffers"))?;
            match buffer {
                Buffer::F64(v) => col.typed::<DoubleType>().write_batch(v, Some(defs), None),
                Buffer::U64(v) => col.typed::<Int64Type>().write_batch(v, Some(defs), None),
                Buffer::Bool(v) => col.typed::<BoolType>().write_batch(v, Some(defs), None),
                Buffer::Text(v) => col
                    .typed::<ByteArrayType>()
                    .write_batch(v, Some(defs), None),
            }
            .map_err(io_error)?;
            col.close().map_err(io_error)?;
            match buffer {
                Buffer::F64(v) => v.clear(),
                Buffer::U64(v) => v.clear(),
                Buffer::Bool(v) => v.clear(),
                Buffer::Text(v) => v.clear(),
            }
            defs.clear();
        }
        group.close().map_err(io_error)?;
        self.rows = 0;
        Ok(())
    }
}

impl<W: Write + Send> TableWriter for ParquetWriter<W> {
    fn begin(&mut self, preamble: &[String], columns: &[Column]) -> io::Result<()> {
        let out = self
            .out
            .take()
            .ok_or_else(|| io::Error::other("a Parquet writer writes one table"))?;
        let mut kv = vec![KeyValue::new(
            "roadwear".into(),
            json(&self.name, &self.who, preamble, columns, None),
        )];
        kv.extend(
            columns
                .iter()
                .filter(|c| !c.unit.is_empty())
                .map(|c| KeyValue::new(format!("unit:{}", c.name), c.unit.clone())),
        );
        let props = WriterProperties::builder()
            .set_created_by(format!("roadwear {}", self.who.version))
            .set_key_value_metadata(Some(kv))
            .set_max_row_group_row_count(Some(ROW_GROUP_ROWS))
            .build();
        let schema = Self::schema(columns).map_err(io_error)?;
        self.file = Some(
            SerializedFileWriter::new(out, Arc::new(schema), Arc::new(props)).map_err(io_error)?,
        );
        self.columns = columns.to_vec();
        self.buffers = columns
            .iter()
            .map(|c| {
                let b = match c.kind {
                    Kind::F64 => Buffer::F64(Vec::new()),
                    Kind::U64 => Buffer::U64(Vec::new()),
                    Kind::Bool => Buffer::Bool(Vec::new()),
                    Kind::Text => Buffer::Text(Vec::new()),
                };
                (b, Vec::new())
            })
            .collect();
        self.rows = 0;
        Ok(())
    }

    fn row(&mut self, row: &[Value]) -> io::Result<()> {
        check_row(&self.columns, row)
            .map_err(|e| io::Error::new(e.kind(), format!("{}: {e}", self.name)))?;
        for ((buffer, defs), v) in self.buffers.iter_mut().zip(row) {
            let present = match (buffer, v) {
                (Buffer::F64(b), Value::Num(x)) => {
                    b.push(*x);
                    true
                }
                // Stored as the same 64 bits; the column is annotated unsigned.
                (Buffer::U64(b), Value::Int(n)) => {
                    b.push(*n as i64);
                    true
                }
                (Buffer::Bool(b), Value::Bool(x)) => {
                    b.push(*x);
                    true
                }
                (Buffer::Text(b), Value::Text(s)) => {
                    b.push(ByteArray::from(s.as_str()));
                    true
                }
                // check_row let only empties through otherwise.
                _ => false,
            };
            defs.push(i16::from(present));
        }
        self.rows += 1;
        if self.rows >= ROW_GROUP_ROWS {
            self.flush_group()?;
        }
        Ok(())
    }

    fn finish(&mut self) -> io::Result<()> {
        self.flush_group()?;
        let Some(file) = self.file.take() else {
            return Ok(());
        };
        let mut out = file.into_inner().map_err(io_error)?;
        out.flush()
    }
}

#[cfg(test)]
mod unit_tests {
    use super::*;
    use crate::table::Table;
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;

    fn table() -> Table {
        let mut t = Table::new(vec![
            Column::new("x_m", "m"),
            Column::new("n", "").of(Kind::U64),
            Column::new("ok", "").of(Kind::Bool),
            Column::new("name", "").of(Kind::Text),
        ]);
        t.preamble = vec!["a note".into()];
        t.rows.push(vec![
            Value::Num(0.1),
            Value::Int(u64::MAX),
            Value::Bool(true),
            Value::text("a, b"),
        ]);
        t.rows
            .push(vec![Value::Empty, Value::Empty, Value::Empty, Value::Empty]);
        t.rows.push(vec![
            Value::Num(-1e-300),
            Value::Int(7),
            Value::Bool(false),
            Value::text(""),
        ]);
        t
    }

    /// A reader of the Parquet bytes `b` (through a temporary file).
    fn reader(b: Vec<u8>) -> SerializedFileReader<std::fs::File> {
        use std::io::{Seek, Write as _};
        let mut f = tempfile::tempfile().unwrap();
        f.write_all(&b).unwrap();
        f.rewind().unwrap();
        SerializedFileReader::new(f).unwrap()
    }

    fn bytes(t: &Table) -> Vec<u8> {
        let mut out = Vec::new();
        t.write(&mut ParquetWriter::new(
            &mut out,
            "t.parquet",
            &Provenance::of("test"),
        ))
        .unwrap();
        out
    }

    #[test]
    fn values_types_nulls_and_metadata_read_back() {
        let t = table();
        let b = bytes(&t);
        assert_eq!(b, bytes(&t), "same table, same bytes");
        let r = reader(b);
        let meta = r.metadata().file_metadata();
        assert_eq!(meta.num_rows(), 3);
        assert_eq!(
            meta.created_by(),
            Some(format!("roadwear {}", env!("CARGO_PKG_VERSION")).as_str())
        );
        let kv = meta.key_value_metadata().unwrap();
        let get = |k: &str| kv.iter().find(|e| e.key == k).and_then(|e| e.value.clone());
        assert_eq!(get("unit:x_m").as_deref(), Some("m"));
        assert_eq!(get("unit:n"), None);
        let j = get("roadwear").unwrap();
        assert!(
            j.contains("\"a note\"") && j.contains("\"type\": \"u64\""),
            "{j}"
        );
        let rows: Vec<Vec<Field>> = r
            .get_row_iter(None)
            .unwrap()
            .map(|row| {
                row.unwrap()
                    .get_column_iter()
                    .map(|(_, f)| f.clone())
                    .collect()
            })
            .collect();
        assert_eq!(
            rows[0],
            [
                Field::Double(0.1),
                Field::ULong(u64::MAX),
                Field::Bool(true),
                Field::Str("a, b".into())
            ]
        );
        assert_eq!(
            rows[1],
            [Field::Null, Field::Null, Field::Null, Field::Null]
        );
        assert_eq!(rows[2][0], Field::Double(-1e-300));
        assert_eq!(rows[2][3], Field::Str(String::new()));
    }

    #[test]
    fn row_groups_split_and_empty_tables_are_files() {
        let mut t = Table::new(vec![Column::new("k", "")]);
        t.rows = (0..ROW_GROUP_ROWS + 5)
            .map(|k| vec![Value::Num(k as f64)])
            .collect();
        let r = reader(bytes(&t));
        assert_eq!(r.num_row_groups(), 2);
        assert_eq!(
            r.metadata().file_metadata().num_rows() as usize,
            t.rows.len()
        );
        let r = reader(bytes(&Table::new(vec![Column::new("k", "")])));
        assert_eq!(r.metadata().file_metadata().num_rows(), 0);
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
        /// Any values (every f64 bit pattern, any u64, any text, nulls anywhere)
        /// read back as they were written.
        #[test]
        fn any_table_reads_back(
            rows in proptest::collection::vec(
                (
                    proptest::option::of(proptest::num::u64::ANY),
                    proptest::option::of(proptest::num::u64::ANY),
                    proptest::option::of(proptest::bool::ANY),
                    proptest::option::of(".*"),
                ),
                0..300,
            )
        ) {
            let mut t = Table::new(vec![
                Column::new("x", "m"),
                Column::new("n", "").of(Kind::U64),
                Column::new("b", "").of(Kind::Bool),
                Column::new("s", "").of(Kind::Text),
            ]);
            for (x, n, b, s) in &rows {
                t.rows.push(vec![
                    x.map_or(Value::Empty, |x| Value::Num(f64::from_bits(x))),
                    Value::opt_int(*n),
                    b.map_or(Value::Empty, Value::Bool),
                    s.clone().map_or(Value::Empty, Value::Text),
                ]);
            }
            let r = reader(bytes(&t));
            let back: Vec<Vec<Field>> = r
                .get_row_iter(None)
                .unwrap()
                .map(|row| row.unwrap().get_column_iter().map(|(_, f)| f.clone()).collect())
                .collect();
            proptest::prop_assert_eq!(back.len(), rows.len());
            for (f, (x, n, b, s)) in back.iter().zip(&rows) {
                let bits = match &f[0] {
                    Field::Double(v) => Some(v.to_bits()),
                    _ => None,
                };
                proptest::prop_assert_eq!(bits, *x);
                proptest::prop_assert_eq!(&f[1], &n.map_or(Field::Null, Field::ULong));
                proptest::prop_assert_eq!(&f[2], &b.map_or(Field::Null, Field::Bool));
                proptest::prop_assert_eq!(&f[3], &s.clone().map_or(Field::Null, Field::Str));
            }
        }
    }

    #[test]
    fn a_value_of_the_wrong_kind_is_an_error() {
        let mut t = table();
        t.rows.push(vec![
            Value::Int(1),
            Value::Empty,
            Value::Empty,
            Value::Empty,
        ]);
        let e = t
            .write(&mut ParquetWriter::new(
                Vec::new(),
                "t.parquet",
                &Provenance::of("test"),
            ))
            .unwrap_err();
        assert!(
            e.to_string()
                .contains("t.parquet: column `x_m` holds f64 values"),
            "{e}"
        );
    }
}
