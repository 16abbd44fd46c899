//! The CSV table writer: a header, RFC 4180 fields; the preamble as `#` lines
//! before the header ([`CsvWriter::new`]) or not at all ([`CsvWriter::plain`],
//! which plain CSV readers read as it is: the preamble then goes to a
//! [`super::meta`] sidecar).

use std::io::{self, Write};

use super::{Column, TableWriter, Value};
use crate::{fmt_f64, one_line};

/// A CSV field: quoted (RFC 4180) if it holds a comma, quote or line break.
pub fn field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Append `v` as a CSV field to `out`: numbers by [`fmt_f64`], text quoted
/// only when needed, [`Value::Empty`] as nothing.
pub fn push_value(out: &mut String, v: &Value) {
    match v {
        Value::Num(x) => out.push_str(&fmt_f64(*x)),
        Value::Int(n) => out.push_str(&n.to_string()),
        Value::Bool(b) => out.push_str(if *b { "true" } else { "false" }),
        Value::Text(s) => out.push_str(&field(s)),
        Value::Empty => {}
    }
}

/// Writes a table as CSV to `W` (buffer it for files). The preamble lines
/// are folded onto one line each and written as `# line`, unless [`CsvWriter::plain`].
#[derive(Debug)]
pub struct CsvWriter<W: Write> {
    out: W,
    line: String,
    comments: bool,
}

impl<W: Write> CsvWriter<W> {
    /// A writer into `out` that writes the preamble as `#` lines.
    pub fn new(out: W) -> Self {
        CsvWriter {
            out,
            line: String::with_capacity(256),
            comments: true,
        }
    }

    /// A writer into `out` of the header and rows only (the preamble is left out).
    pub fn plain(out: W) -> Self {
        CsvWriter {
            comments: false,
            ..CsvWriter::new(out)
        }
    }

    /// The underlying writer.
    pub fn into_inner(self) -> W {
        self.out
    }
}

impl<W: Write> TableWriter for CsvWriter<W> {
    fn begin(&mut self, preamble: &[String], columns: &[Column]) -> io::Result<()> {
        let mut s = String::new();
        for l in preamble.iter().filter(|_| self.comments) {
            s.push_str("# ");
            s.push_str(&one_line(l));
            s.push('\n');
        }
        let names: Vec<String> = columns.iter().map(|c| field(&c.name)).collect();
        s.push_str(&names.join(","));
        s.push('\n');
        self.out.write_all(s.as_bytes())
    }

    fn row(&mut self, row: &[Value]) -> io::Result<()> {
        self.line.clear();
        for (i, v) in row.iter().enumerate() {
            if i > 0 {
                self.line.push(',');
            }
            push_value(&mut self.line, v);
        }
        self.line.push('\n');
        self.out.write_all(self.line.as_bytes())
    }

    fn finish(&mut self) -> io::Result<()> {
        self.out.flush()
    }
}

#[cfg(test)]
mod unit_tests {
    use super::*;
    use crate::table::Table;

    #[test]
    fn fields_are_quoted_only_when_needed() {
        assert_eq!(field("iri 2"), "iri 2");
        assert_eq!(field("a,b.csv"), "\"a,b.csv\"");
        assert_eq!(field("say \"x\""), "\"say \"\"x\"\"\"");
    }

    #[test]
    fn values_keep_their_form() {
        let mut t = Table::new(Column::list(&[("a", ""), ("b", ""), ("c", ""), ("d", "")]));
        t.preamble.push("two\nlines".into());
        t.rows.push(vec![
            Value::Num(0.1),
            Value::Int(7),
            Value::Bool(false),
            Value::Empty,
        ]);
        t.rows.push(vec![
            Value::Num(1e20),
            Value::Int(0),
            Value::Bool(true),
            Value::text("x"),
        ]);
        assert_eq!(
            t.to_csv(),
            "# two lines\na,b,c,d\n0.1,7,false,\n1e20,0,true,x\n"
        );
        let mut out = Vec::new();
        t.write(&mut CsvWriter::plain(&mut out)).unwrap();
        assert_eq!(
            String::from_utf8(out).unwrap(),
            "a,b,c,d\n0.1,7,false,\n1e20,0,true,x\n"
        );
    }
}
