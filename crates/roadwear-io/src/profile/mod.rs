//! Profile files: CSV and ERD (read and written), OpenCRG (read, [`crg`]).
//!
//! [`read_road_with`] reads a road: the profile and, when the file gives it,
//! the geometry along the road ([`RoadRead`]: geometry columns of a profile
//! CSV, OpenCRG banking and heading); [`read_profile_with`] the profile alone.
//!
//! The parsers ([`csv::parse`], [`erd::parse`]) and writers ([`csv::write`],
//! [`erd::write`]) are pure functions of text, so they can be fuzzed and
//! property-tested; [`read_profile`] is the thin file wrapper that picks the
//! format, bounds the read and adds the path to errors. Writing a file is the
//! caller's (the CLI writes [`render`]'s text atomically; [`Format::of_output`]
//! picks the format from the name).
//!
//! Every parse error names the 1-based line, the field, what was found and
//! what was expected; the file wrapper prefixes the path:
//! `road.csv:12: field `left_m`: found `NaN`, expected a finite number`.
//!
//! Both writers print numbers in Rust's shortest round-trip form, so reading
//! a written profile back gives bit-identical elevations, spacing, start and
//! section.
//!
//! # Bounds
//!
//! - A profile file is at most [`MAX_PROFILE_BYTES`] (2 GiB) and holds at most
//!   [`MAX_ROWS`] samples per track; a bigger one is refused before it is read
//!   (regular files) or as soon as the bound is passed (pipes, devices). A file
//!   with a NUL byte is not a text profile and is refused at that byte, so
//!   `/dev/zero` or a binary file is not read to the end.
//! - Elevations are within ±[`MAX_ABS_ELEVATION_M`] (10 km) and distances
//!   within ±[`MAX_ABS_DISTANCE_M`] (10 000 km), after unit conversion; a
//!   finite but absurd number (`1e308`) is refused on its line and field.
//!
//! # Channels
//!
//! [`read_profile_with`] takes a [`ChannelChoice`] (which file channels are
//! the left and right wheel paths) and returns the notes saying what was
//! chosen; [`read_profile`] is the same with the choice made from the names
//! (see [`channels`]).

pub mod channels;
pub mod crg;
pub mod csv;
pub mod erd;
pub mod stream;

use std::fmt;
use std::io::Read;
use std::path::Path;

use roadwear::road::{Geometry, Profile};

use crate::FileError;
pub use crate::number::fmt_f64;

pub use channels::{Channel, ChannelChoice};
pub use crg::CrgOptions;

/// Longest `found` text quoted in an error message; longer ones are cut.
const FOUND_MAX_CHARS: usize = 60;

/// Largest profile file read, bytes (2 GiB: a 10⁷-row two-track CSV in full
/// precision is about 0.6 GB).
pub const MAX_PROFILE_BYTES: u64 = 2 << 30;
/// Most samples per track in a profile file (5·10⁷: 1250 km at 25 mm), so
/// the parsed tracks stay within a few hundred MB.
pub const MAX_ROWS: usize = 50_000_000;
/// Largest |elevation| accepted, m: higher than Everest above sea level and
/// deeper than any road below it; beyond it a number is a unit or file error.
pub const MAX_ABS_ELEVATION_M: f64 = 10_000.0;
/// Largest |distance| accepted, m (10 000 km, a quarter of the equator):
/// beyond it a number is a unit or file error, and `f64` distances still
/// resolve 2 nm.
pub const MAX_ABS_DISTANCE_M: f64 = 1e7;
/// Bytes read at a time (and scanned for NUL) from a profile file.
const READ_CHUNK: u64 = 1 << 16;

/// A profile read from a file, and what was decided on the way (which
/// channels are the wheel paths), for stderr and JSON.
#[derive(Debug, Clone, PartialEq)]
pub struct ProfileRead {
    /// The profile.
    pub profile: Profile,
    /// Notes on what was read (channels used); empty when nothing needs saying.
    pub notes: Vec<String>,
}

/// A road read from a file: the profile and, when the file gives it, the
/// geometry along the road (crossfall, curvature; at the file's chainages,
/// the profile's distance frame), with notes on what was decided.
#[derive(Debug, Clone, PartialEq)]
pub struct RoadRead {
    /// The profile.
    pub profile: Profile,
    /// Crossfall and curvature along the road, when the file has them
    /// (geometry columns of a profile CSV, an OpenCRG file).
    pub geometry: Option<Geometry>,
    /// Notes on what was read; empty when nothing needs saying.
    pub notes: Vec<String>,
    /// Where the road lies, for maps only, when the file gives coordinates but no
    /// crossfall (a GPS-tagged profile): a geometry whose coordinates are the
    /// file's (its crossfall and curvature are zeros and mean nothing).
    pub map: Option<Geometry>,
}

/// An elevation within [`MAX_ABS_ELEVATION_M`], or the `expected` text of the error.
pub(crate) fn check_elevation(z_m: f64) -> Result<f64, String> {
    if z_m.is_finite() && z_m.abs() <= MAX_ABS_ELEVATION_M {
        Ok(z_m)
    } else {
        Err(format!(
            "an elevation within ±{MAX_ABS_ELEVATION_M} m (found {} m)",
            fmt_f64(z_m)
        ))
    }
}

/// A distance within [`MAX_ABS_DISTANCE_M`], or the `expected` text of the error.
pub(crate) fn check_distance(x_m: f64) -> Result<f64, String> {
    if x_m.is_finite() && x_m.abs() <= MAX_ABS_DISTANCE_M {
        Ok(x_m)
    } else {
        Err(format!(
            "a distance within ±{} m (found {} m)",
            fmt_f64(MAX_ABS_DISTANCE_M),
            fmt_f64(x_m)
        ))
    }
}

/// The `n` ≥ 1 lines of `text` (what `str::lines` gives), for reserving vectors.
pub(crate) fn line_count(text: &str) -> usize {
    memchr::memchr_iter(b'\n', text.as_bytes()).count() + 1
}

/// `text.lines()`, its line ends found by one SIMD search over the whole text
/// (`lines()` searches anew from each line, at a call's cost per line): split at
/// `\n`, a `\r` before it dropped, no empty last line after a final `\n`
/// (tested against `lines()`).
pub(crate) fn lines_of(text: &str) -> impl Iterator<Item = &str> {
    let mut ends = memchr::memchr_iter(b'\n', text.as_bytes());
    let mut start = 0;
    std::iter::from_fn(move || match ends.next() {
        Some(end) => {
            let line = &text[start..end];
            start = end + 1;
            Some(line.strip_suffix('\r').unwrap_or(line))
        }
        // A last line without `\n` keeps a `\r` (as `lines()` does).
        None if start < text.len() => {
            let line = &text[start..];
            start = text.len();
            Some(line)
        }
        None => None,
    })
}

/// Why a profile text could not be read: where, which field, what was there
/// and what should have been. The text parsers' error always has a line, so
/// it keeps it as a number; it is a [`FileError`] field error (`From`
/// converts, [`ParseError::in_file`] adds the path) and displays as one.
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

    /// The error as a [`FileError`] naming `path`.
    pub fn in_file(self, path: &Path) -> FileError {
        FileError::from(self).in_file(path)
    }
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", FileError::from(self.clone()))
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
    /// ASAM OpenCRG (text or binary road data), read only ([`crg`]).
    Crg,
}

impl Format {
    /// The format named by a path's extension (`.csv`, `.erd`, `.crg`, any case).
    pub fn from_extension(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?;
        if ext.eq_ignore_ascii_case("csv") {
            Some(Format::Csv)
        } else if ext.eq_ignore_ascii_case("erd") {
            Some(Format::Erd)
        } else if ext.eq_ignore_ascii_case("crg") {
            Some(Format::Crg)
        } else {
            None
        }
    }

    /// The format of a text without a telling extension: ERD if the first
    /// line starts with `ERDFILE`, OpenCRG if it starts with `$CT` or
    /// `$ROAD_CRG`, else CSV.
    pub fn sniff(text: &str) -> Format {
        Format::sniff_bytes(text.as_bytes())
    }

    /// [`Format::sniff`] on a file's bytes (an OpenCRG file may hold binary data).
    pub fn sniff_bytes(bytes: &[u8]) -> Format {
        let bytes = bytes.strip_prefix("\u{feff}".as_bytes()).unwrap_or(bytes);
        let first = bytes.split(|&b| b == b'\n').next().unwrap_or(&[]);
        let first = String::from_utf8_lossy(&first[..first.len().min(64)]).to_ascii_uppercase();
        let first = first.trim_start();
        if first.starts_with("ERDFILE") {
            Format::Erd
        } else if first.starts_with("$CT") || first.starts_with("$ROAD_CRG") {
            Format::Crg
        } else {
            Format::Csv
        }
    }

    /// The format to write `path` in, by its extension; any other name is an
    /// error naming the file.
    pub fn of_output(path: &Path) -> Result<Format, FileError> {
        match Format::from_extension(path) {
            Some(Format::Crg) => Err(FileError::refused(
                Some(path),
                "OpenCRG files are read only, expected a file name ending in .csv or .erd",
            )),
            Some(f) => Ok(f),
            None => Err(FileError::refused(
                Some(path),
                "unknown profile format, expected a file name ending in .csv or .erd",
            )),
        }
    }
}

/// Parse a profile text in `format`.
pub fn parse(text: &str, format: Format) -> Result<Profile, ParseError> {
    match format {
        Format::Csv => csv::parse(text),
        Format::Erd => erd::parse(text),
        Format::Crg => crg::parse(text.as_bytes(), &CrgOptions::default()).map(|r| r.profile),
    }
}

/// Parse a profile text in `format`, taking the wheel paths `choice` names.
pub fn parse_with(
    text: &str,
    format: Format,
    choice: &ChannelChoice,
) -> Result<ProfileRead, ParseError> {
    match format {
        Format::Csv => csv::parse_with(text, choice),
        Format::Erd => erd::parse_with(text, choice),
        Format::Crg => crg::parse(text.as_bytes(), &CrgOptions::default()).map(|r| ProfileRead {
            profile: r.profile,
            notes: r.notes,
        }),
    }
}

/// Parse a road file's bytes in `format`: the profile (wheel paths from
/// `choice`; for OpenCRG at the lateral positions of `crg`) and the geometry
/// the file gives (profile CSV geometry columns, OpenCRG banking and heading).
pub fn parse_road_with(
    bytes: &[u8],
    format: Format,
    choice: &ChannelChoice,
    crg: &CrgOptions,
) -> Result<RoadRead, ParseError> {
    match format {
        Format::Crg => crg::parse(bytes, crg),
        Format::Csv | Format::Erd => {
            parse_text_road(&String::from_utf8_lossy(bytes), format, choice)
        }
    }
}

/// [`parse_road_with`] of a text format (CSV, ERD) already decoded.
fn parse_text_road(
    text: &str,
    format: Format,
    choice: &ChannelChoice,
) -> Result<RoadRead, ParseError> {
    match format {
        Format::Erd => erd::parse_with(text, choice).map(|r| RoadRead {
            profile: r.profile,
            geometry: None,
            notes: r.notes,
            map: None,
        }),
        _ => csv::parse_road_with(text, choice),
    }
}

/// Read a profile file: the format from the extension (`.csv`/`.erd`, any
/// case), else sniffed from the first line; the wheel paths from the channel
/// names (see [`channels`]). Every error names the file (and the line, for
/// parse errors).
pub fn read_profile(path: &Path) -> Result<Profile, FileError> {
    read_profile_with(path, &ChannelChoice::auto()).map(|r| r.profile)
}

/// [`read_profile`] taking the wheel paths `choice` names (`--left-channel`,
/// `--right-channel`), with notes on the channels used (print them as
/// warnings and put them in JSON output). A name or number that is not a
/// channel of the file is an error naming the file and listing its channels.
pub fn read_profile_with(path: &Path, choice: &ChannelChoice) -> Result<ProfileRead, FileError> {
    let bytes = read_bytes(path)?;
    let format = Format::from_extension(path).unwrap_or_else(|| Format::sniff_bytes(&bytes));
    if format == Format::Crg {
        return parse_road_with(&bytes, format, choice, &CrgOptions::default())
            .map(|r| ProfileRead {
                profile: r.profile,
                notes: r.notes,
            })
            .map_err(|e| e.in_file(path));
    }
    let text = text_of(bytes, path)?;
    parse_with(&text, format, choice).map_err(|e| e.in_file(path))
}

/// Read a road file: the profile and the geometry it gives, if any (a profile
/// CSV with `crossfall_pct`, `curvature_1_per_m` or `radius_m`, `latitude_deg`,
/// `longitude_deg` columns; an OpenCRG file, whose wheel paths run where `crg`
/// says). The format as [`read_profile`]'s (`.crg` by extension or a `$CT` /
/// `$ROAD_CRG` first line); every error names the file.
pub fn read_road_with(
    path: &Path,
    choice: &ChannelChoice,
    crg: &CrgOptions,
) -> Result<RoadRead, FileError> {
    let bytes = read_bytes(path)?;
    let format = Format::from_extension(path).unwrap_or_else(|| Format::sniff_bytes(&bytes));
    if format == Format::Crg {
        return crg::parse(&bytes, crg).map_err(|e| e.in_file(path));
    }
    // (Decoded once: `parse_road_with` on its bytes would check the UTF-8 again.)
    let text = text_of(bytes, path)?;
    parse_text_road(&text, format, choice).map_err(|e| e.in_file(path))
}

/// A text profile's bytes as text: refused at a NUL byte (binary files are not
/// text profiles); invalid UTF-8 becomes U+FFFD.
fn text_of(bytes: Vec<u8>, path: &Path) -> Result<String, FileError> {
    // `contains` on bytes is memchr; the position is only looked for on a hit.
    if bytes.contains(&0)
        && let Some(k) = bytes.iter().position(|&b| b == 0)
    {
        return Err(FileError::refused(
            Some(path),
            format!(
                "byte {k}: found a NUL byte, expected a text profile (CSV or ERD); binary files and devices are not read"
            ),
        ));
    }
    // Valid UTF-8 is taken as is (no copy); otherwise invalid bytes become U+FFFD.
    Ok(String::from_utf8(bytes)
        .unwrap_or_else(|e| String::from_utf8_lossy(e.as_bytes()).into_owned()))
}

/// The bytes of a profile file, read with the bounds of the module docs; a NUL
/// byte ends the read with an error unless the file is an OpenCRG one (binary
/// road data): named `.crg`, or starting with `$CT` / `$ROAD_CRG`.
fn read_bytes(path: &Path) -> Result<Vec<u8>, FileError> {
    let allow_nul = Format::from_extension(path) == Some(Format::Crg);
    let cannot = |e: &std::io::Error| FileError::read(path, io_reason(e));
    let meta = std::fs::metadata(path).map_err(|e| cannot(&e))?;
    if meta.is_dir() {
        return Err(FileError::refused(
            Some(path),
            "is a directory, expected a profile file (.csv or .erd)",
        ));
    }
    let too_big = |what: String| {
        FileError::refused(
            Some(path),
            format!("{what}, expected a profile file of at most {MAX_PROFILE_BYTES} bytes (2 GiB)"),
        )
    };
    if meta.is_file() && meta.len() > MAX_PROFILE_BYTES {
        return Err(too_big(format!("{} bytes", meta.len())));
    }
    let mut file = std::fs::File::open(path).map_err(|e| cannot(&e))?;
    let mut bytes: Vec<u8> = Vec::with_capacity(if meta.is_file() {
        // The size is known and bounded: one allocation, no doubling.
        meta.len() as usize + 1
    } else {
        READ_CHUNK as usize
    });
    loop {
        let before = bytes.len();
        let got = (&mut file)
            .take(READ_CHUNK)
            .read_to_end(&mut bytes)
            .map_err(|e| cannot(&e))?;
        if got == 0 {
            break;
        }
        // `contains` on bytes is memchr; the position is only looked for on a hit.
        let binary_ok =
            allow_nul || Format::sniff_bytes(&bytes[..bytes.len().min(256)]) == Format::Crg;
        if !binary_ok && bytes[before..].contains(&0) {
            let k = bytes[before..].iter().position(|&b| b == 0).unwrap_or(0);
            return Err(FileError::refused(
                Some(path),
                format!(
                    "byte {}: found a NUL byte, expected a text profile (CSV or ERD); binary files and devices are not read",
                    before + k
                ),
            ));
        }
        if bytes.len() as u64 > MAX_PROFILE_BYTES {
            return Err(too_big(format!("more than {MAX_PROFILE_BYTES} bytes")));
        }
    }
    Ok(bytes)
}

/// The text of `profile` in `format`, with `notes` as extra header comment
/// lines (generator settings).
pub fn render(profile: &Profile, format: Format, notes: &[String]) -> Result<String, FileError> {
    match format {
        Format::Csv => csv::write(profile, notes),
        Format::Erd => erd::write(profile, notes),
        Format::Crg => Err(FileError::refused(
            None,
            "OpenCRG files are read only, expected the output format CSV or ERD",
        )),
    }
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
    fn lines_of_is_str_lines() {
        for text in [
            "",
            "\n",
            "a",
            "a\n",
            "a\r\n",
            "a\r\nb",
            "a\n\nb\n",
            "\r\n\r\n",
            "a\rb\n",
            "a\r\r\nb\r",
            "é,ü\r\n1,2",
        ] {
            let ours: Vec<&str> = lines_of(text).collect();
            let std: Vec<&str> = text.lines().collect();
            assert_eq!(ours, std, "{text:?}");
            assert_eq!(line_count(text), text.matches('\n').count() + 1);
        }
    }

    proptest::proptest! {
        #[test]
        fn lines_of_is_str_lines_on_any_text(text in "[a,\r\né]{0,40}") {
            let ours: Vec<&str> = lines_of(&text).collect();
            let std: Vec<&str> = text.lines().collect();
            proptest::prop_assert_eq!(ours, std);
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
