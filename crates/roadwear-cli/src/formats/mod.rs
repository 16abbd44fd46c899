//! Profile files: CSV and ERD.
//!
//! The parsers ([`csv::parse`], [`erd::parse`]) and writers ([`csv::write`],
//! [`erd::write`]) are pure functions of text, so they can be fuzzed and
//! property-tested; [`read_profile`] and [`write_profile`] are the thin file
//! wrappers that pick the format, add the path to errors and write atomically.
//!
//! Every parse error names the 1-based line, the field, what was found and
//! what was expected; the file wrapper prefixes the path:
//! `road.csv:12: field `left_m`: found `NaN`, expected a finite number`.
//!
//! Both writers print numbers in Rust's shortest round-trip form, so reading
//! a written profile back gives bit-identical elevations, spacing, start and
//! section.

pub mod csv;
pub mod erd;

use std::fmt;
use std::path::Path;

use roadwear::road::Profile;

use crate::CliError;
use crate::output;

/// Longest `found` text quoted in an error message; longer ones are cut.
const FOUND_MAX_CHARS: usize = 60;

/// Why a profile text could not be read: where, which field, what was there
/// and what should have been.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ParseError {
    /// 1-based line number.
    pub line: usize,
    /// The field (column, channel or header key).
    pub field: String,
    /// What was found (`None`: nothing, e.g. a missing column or an empty file).
    pub found: Option<String>,
    /// What was expected.
    pub expected: String,
}

impl ParseError {
    /// A parse error; `found` is shortened and made printable on one line.
    pub fn new(
        line: usize,
        field: impl Into<String>,
        found: Option<&str>,
        expected: impl Into<String>,
    ) -> Self {
        ParseError {
            line,
            field: printable(&field.into()),
            found: found.map(printable),
            expected: expected.into(),
        }
    }

    /// The error as a [`CliError::Input`] naming `path`.
    pub fn in_file(&self, path: &Path) -> CliError {
        CliError::Input(format!("{}:{self}", path.display()))
    }
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: field `{}`: ", self.line, self.field)?;
        match &self.found {
            Some(s) => write!(f, "found `{s}`")?,
            None => write!(f, "found nothing")?,
        }
        write!(f, ", expected {}", self.expected)
    }
}

impl std::error::Error for ParseError {}

/// One-line, bounded rendering of a found value.
fn printable(s: &str) -> String {
    let mut out: String = s
        .chars()
        .take(FOUND_MAX_CHARS)
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect();
    if s.chars().count() > FOUND_MAX_CHARS {
        out.push('…');
    }
    out
}

/// Shortest text that parses back to exactly `x` (Rust's round-trip float
/// formatting): plain decimals for ordinary magnitudes, exponent form for
/// very small or very large ones.
pub fn fmt_f64(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || (1e-5..1e16).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// Text for a one-line header field: line breaks and other control
/// characters become spaces, surrounding whitespace is trimmed (as the
/// readers trim it), inner spacing is kept.
pub(crate) fn single_line(s: &str) -> String {
    s.chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect::<String>()
        .trim()
        .to_string()
}

/// Parse a number the way both readers do: trimmed, finite.
pub(crate) fn parse_finite(s: &str) -> Option<f64> {
    s.trim().parse::<f64>().ok().filter(|v| v.is_finite())
}

/// A profile file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// `distance_m,left_m,right_m` or `distance_m,elevation_m` CSV.
    Csv,
    /// ProVAL/UMTRI ERD text.
    Erd,
}

impl Format {
    /// The format named by a path's extension (`.csv`, `.erd`, any case).
    pub fn from_extension(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?;
        if ext.eq_ignore_ascii_case("csv") {
            Some(Format::Csv)
        } else if ext.eq_ignore_ascii_case("erd") {
            Some(Format::Erd)
        } else {
            None
        }
    }

    /// The format of a text without a telling extension: ERD if the first
    /// line starts with `ERDFILE`, else CSV.
    pub fn sniff(text: &str) -> Format {
        let first = text
            .trim_start_matches('\u{feff}')
            .lines()
            .next()
            .unwrap_or("");
        if first
            .trim_start()
            .to_ascii_uppercase()
            .starts_with("ERDFILE")
        {
            Format::Erd
        } else {
            Format::Csv
        }
    }
}

/// Parse a profile text in `format`.
pub fn parse(text: &str, format: Format) -> Result<Profile, ParseError> {
    match format {
        Format::Csv => csv::parse(text),
        Format::Erd => erd::parse(text),
    }
}

/// Read a profile file: the format from the extension (`.csv`/`.erd`, any
/// case), else sniffed from the first line. Every error is a
/// [`CliError::Input`] naming the file (and the line, for parse errors).
pub fn read_profile(path: &Path) -> Result<Profile, CliError> {
    let meta = std::fs::metadata(path).map_err(|e| {
        CliError::input(format!(
            "{}: cannot read: {}",
            path.display(),
            io_reason(&e)
        ))
    })?;
    if meta.is_dir() {
        return Err(CliError::input(format!(
            "{}: is a directory, expected a profile file (.csv or .erd)",
            path.display()
        )));
    }
    let bytes = std::fs::read(path).map_err(|e| {
        CliError::input(format!(
            "{}: cannot read: {}",
            path.display(),
            io_reason(&e)
        ))
    })?;
    let text = String::from_utf8_lossy(&bytes);
    let format = Format::from_extension(path).unwrap_or_else(|| Format::sniff(&text));
    parse(&text, format).map_err(|e| e.in_file(path))
}

/// The text of `profile` in `format`, with `notes` as extra header comment
/// lines (generator settings).
pub fn render(profile: &Profile, format: Format, notes: &[String]) -> Result<String, CliError> {
    match format {
        Format::Csv => csv::write(profile, notes),
        Format::Erd => erd::write(profile, notes),
    }
}

/// Write `profile` to `path` (format by extension, `.csv` or `.erd`)
/// atomically; an existing file is replaced only if `force`.
pub fn write_profile(
    path: &Path,
    profile: &Profile,
    notes: &[String],
    force: bool,
) -> Result<(), CliError> {
    let format = Format::from_extension(path).ok_or_else(|| {
        CliError::input(format!(
            "{}: unknown profile format, expected a file name ending in .csv or .erd",
            path.display()
        ))
    })?;
    let text = render(profile, format, notes)?;
    output::write_output(path, text.as_bytes(), force)
}

/// An I/O error's reason without the "(os error N)" noise.
fn io_reason(e: &std::io::Error) -> String {
    match e.kind() {
        std::io::ErrorKind::NotFound => "no such file".to_string(),
        std::io::ErrorKind::PermissionDenied => "permission denied".to_string(),
        _ => e.to_string(),
    }
}

#[cfg(test)]
mod unit_tests {
    use super::*;

    #[test]
    fn numbers_round_trip() {
        for x in [
            0.0,
            -0.0,
            1.0,
            0.05,
            0.1 + 0.2,
            -0.002635084790134526,
            1e-300,
            5e-324,
            1.7976931348623157e308,
            123456.789,
            3e-6,
        ] {
            let s = fmt_f64(x);
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{s}");
            assert!(s.len() < 30, "{s}");
        }
    }

    #[test]
    fn error_message_shape() {
        let e = ParseError::new(12, "left_m", Some("NaN"), "a finite number");
        assert_eq!(
            e.to_string(),
            "12: field `left_m`: found `NaN`, expected a finite number"
        );
        let e = ParseError::new(3, "right_m", None, "a number");
        assert_eq!(
            e.to_string(),
            "3: field `right_m`: found nothing, expected a number"
        );
        let long = "x".repeat(500);
        let e = ParseError::new(1, "header", Some(&long), "y");
        assert!(e.to_string().len() < 150);
    }

    #[test]
    fn sniffing() {
        assert_eq!(Format::sniff("ERDFILEV2.00\n"), Format::Erd);
        assert_eq!(Format::sniff("distance_m,elevation_m\n"), Format::Csv);
        assert_eq!(
            Format::from_extension(Path::new("a.ERD")),
            Some(Format::Erd)
        );
        assert_eq!(
            Format::from_extension(Path::new("a.Csv")),
            Some(Format::Csv)
        );
        assert_eq!(Format::from_extension(Path::new("a.txt")), None);
    }
}
