//! Coherence tables: a CSV `n_cycles_per_m,coherence` of the magnitude-squared
//! coherence `γ²(n) = |G_LR|²/(G_LL·G_RR)` of two wheel paths (what `road
//! analyze` reports), for `road generate --coherence FILE.csv`.
//!
//! One header line naming the two columns (any case, surrounding spaces
//! ignored), then one row per frequency: `n` finite, `> 0` and strictly
//! increasing, the coherence in `[0, 1]`. Blank lines and lines starting with
//! `#` are skipped. Between the rows the table is linear in `ln n`; beyond
//! them it is held ([`CoherenceTable::gamma2`]).

use std::path::Path;

use roadwear::road::CoherenceTable;

use crate::FileError;
use crate::profile::ParseError;

/// Largest coherence table read, bytes.
pub const MAX_TABLE_BYTES: u64 = 64 << 20;

/// The header's column names.
pub const COLUMNS: [&str; 2] = ["n_cycles_per_m", "coherence"];

/// Parse a coherence table's text; errors name the line and the field.
pub fn parse(text: &str) -> Result<CoherenceTable, ParseError> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let expected_header = format!("the header `{},{}`", COLUMNS[0], COLUMNS[1]);
    let Some((hl, header)) = lines.next() else {
        return Err(ParseError::new(1, "header", None, expected_header));
    };
    let cols: Vec<String> = header
        .split(',')
        .map(|c| c.trim().to_ascii_lowercase())
        .collect();
    if cols != COLUMNS {
        return Err(ParseError::new(hl, "header", Some(header), expected_header));
    }
    let (mut ns, mut gs) = (Vec::new(), Vec::new());
    for (ln, line) in lines {
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() != 2 {
            return Err(ParseError::new(
                ln,
                "row",
                Some(line),
                format!(
                    "2 fields ({},{}), found {}",
                    COLUMNS[0],
                    COLUMNS[1],
                    fields.len()
                ),
            ));
        }
        let n: f64 = fields[0].parse().unwrap_or(f64::NAN);
        if !(n.is_finite() && n > 0.0) {
            return Err(ParseError::new(
                ln,
                COLUMNS[0],
                Some(fields[0]),
                "a finite spatial frequency > 0 cycles/m",
            ));
        }
        if let Some(&prev) = ns.last()
            && n <= prev
        {
            return Err(ParseError::new(
                ln,
                COLUMNS[0],
                Some(fields[0]),
                format!(
                    "a frequency above the previous row's {} (strictly increasing)",
                    crate::fmt_f64(prev)
                ),
            ));
        }
        let g: f64 = fields[1].parse().unwrap_or(f64::NAN);
        if !(0.0..=1.0).contains(&g) {
            return Err(ParseError::new(
                ln,
                COLUMNS[1],
                Some(fields[1]),
                "a magnitude-squared coherence γ² in [0, 1]",
            ));
        }
        ns.push(n);
        gs.push(g);
    }
    if ns.is_empty() {
        return Err(ParseError::new(
            hl + 1,
            COLUMNS[0],
            None,
            "at least one row after the header",
        ));
    }
    // Every point was checked above; `new` cannot refuse them.
    CoherenceTable::new(ns, gs).map_err(|e| ParseError::new(hl, "table", None, e.to_string()))
}

/// Read a coherence table file; errors name the file (and line and field).
pub fn read(path: &Path) -> Result<CoherenceTable, FileError> {
    let meta = std::fs::metadata(path).map_err(|e| FileError::read(path, reason(&e)))?;
    if meta.is_dir() {
        return Err(FileError::refused(
            Some(path),
            "is a directory, expected a coherence table (.csv)",
        ));
    }
    if meta.len() > MAX_TABLE_BYTES {
        return Err(FileError::refused(
            Some(path),
            format!(
                "{} bytes, expected a coherence table of at most {MAX_TABLE_BYTES} bytes",
                meta.len()
            ),
        ));
    }
    let bytes = std::fs::read(path).map_err(|e| FileError::read(path, reason(&e)))?;
    let text = String::from_utf8_lossy(&bytes);
    parse(&text).map_err(|e| e.in_file(path))
}

/// The text of `table` as a coherence CSV (`parse` reads it back exactly).
pub fn render(table: &CoherenceTable) -> String {
    let mut s = format!("{},{}\n", COLUMNS[0], COLUMNS[1]);
    for (n, g) in table.n_cycles_per_m().iter().zip(table.gamma2_values()) {
        s.push_str(&format!("{},{}\n", crate::fmt_f64(*n), crate::fmt_f64(*g)));
    }
    s
}

fn reason(e: &std::io::Error) -> String {
    match e.kind() {
        std::io::ErrorKind::NotFound => "no such file".to_string(),
        std::io::ErrorKind::PermissionDenied => "permission denied".to_string(),
        _ => crate::one_line(&e.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_and_round_trips() {
        let t =
            parse("# measured\nN_cycles_per_m, Coherence\n0.01,0.98\n\n0.1,0.5\n1,0\n").unwrap();
        assert_eq!(t.n_cycles_per_m(), &[0.01, 0.1, 1.0]);
        assert_eq!(t.gamma2_values(), &[0.98, 0.5, 0.0]);
        assert_eq!(parse(&render(&t)).unwrap(), t);
    }

    #[test]
    fn errors_name_line_and_field() {
        let e = |s: &str| parse(s).unwrap_err().to_string();
        assert_eq!(
            e("n,coh\n"),
            "1: field `header`: found `n,coh`, expected the header `n_cycles_per_m,coherence`"
        );
        assert_eq!(
            e("n_cycles_per_m,coherence\n0.1,0.5\n0.1,0.4\n"),
            "3: field `n_cycles_per_m`: found `0.1`, expected a frequency above the previous row's 0.1 (strictly increasing)"
        );
        assert_eq!(
            e("n_cycles_per_m,coherence\n0,0.5\n"),
            "2: field `n_cycles_per_m`: found `0`, expected a finite spatial frequency > 0 cycles/m"
        );
        assert_eq!(
            e("n_cycles_per_m,coherence\n0.1,1.2\n"),
            "2: field `coherence`: found `1.2`, expected a magnitude-squared coherence γ² in [0, 1]"
        );
        assert_eq!(
            e("n_cycles_per_m,coherence\n0.1,NaN\n"),
            "2: field `coherence`: found `NaN`, expected a magnitude-squared coherence γ² in [0, 1]"
        );
        assert!(e("n_cycles_per_m,coherence\n0.1\n").starts_with("2: field `row`"));
        assert!(e("n_cycles_per_m,coherence\n").contains("at least one row"));
        assert!(e("").contains("field `header`: found nothing"));
    }
}
