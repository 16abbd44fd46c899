//! ERD text files (UMTRI's Engineering Research Division format, as written
//! by ProVAL and the LTPP database).
//!
//! ```text
//! ERDFILEV2.00
//!       3,   6295,     -1,      1,      5,       0.0250,     -1,
//! TITLE   LTPP SPS Section 06B410SF: Run 1
//! UNITSNAMmm      mm      mm
//! XUNITS  m
//! DATE    11/Apr/1997
//! END
//!   1.234, -0.512, 0.003
//!   …
//! ```
//!
//! # What is read, and what is assumed
//!
//! - Line 1 starts with `ERDFILE` (any case; the version is not checked).
//! - Line 2 holds at least six numbers separated by commas and/or spaces.
//!   Field 1 is the number of channels (columns of the data), field 2 the
//!   number of samples per channel (rows; `-1` means "not stated", then any
//!   number of rows ≥ 2 is accepted), field 6 the sample spacing in
//!   `XUNITS`. Fields 3, 4, 5 and 7 are not interpreted: in the files seen
//!   they are `-1`, `1`, the number of header lines after line 2 up to and
//!   including `END` (5 in the example), and `-1` (text data); the writer
//!   emits those values.
//! - Header key lines up to `END`: an 8-character key then the value
//!   (`UNITSNAMmm      mm`), or a shorter key followed by spaces. Read keys:
//!   `TITLE` (the profile title), `UNITSNAM` (one unit per channel, in
//!   8-character columns or separated by spaces), `SHORTNAM` and `LONGNAME`
//!   (channel names, used to find the left and right tracks), `XUNITS` (unit
//!   of the spacing and distances; `m` if absent), `XSTART` or `XOFFSET`
//!   (distance of the first sample, in `XUNITS`; 0 if absent), and
//!   `SECTION FROM TO` (the evaluated section in `XUNITS`; written by
//!   roadwear, not a ProVAL key), and `SCALFACT` (one factor per channel:
//!   the ERD specification's data values are multiplied by them to give
//!   values in `UNITSNAM`, as integer data is written; applied, with a note,
//!   when one of the used channels' factors is not 1). `DATE`, `COMMENT` and
//!   unknown keys are ignored. Blank header lines are skipped.
//! - Units (any case): `m`, `mm`, `cm`, `km`, `um`/`µm`/`micron`, `in`/`inch`,
//!   `mil`/`mils` (1/1000 in), `ft`/`feet`, `mi`/`mile`; all converted to m.
//!   An unknown unit is an error for the channels used (other channels may
//!   hold anything).
//! - Data: one row per sample after `END`, one value per channel, separated by
//!   commas and/or spaces (a trailing comma is allowed). Binary data (`.bin`
//!   files) and values wrapped over several lines are not supported.
//! - Tracks: one channel gives a one-track profile. With two or more, the
//!   channel names (SHORTNAM and LONGNAME) decide which channels are the left
//!   and right wheel paths, or `--left-channel`/`--right-channel` do
//!   (`formats::channels`: `Right Left` puts channel 2 on the left; three
//!   channels `Left Center Right` use 1 and 3, with a note); without telling
//!   names, channels 1 and 2 are. Other channels are dropped (their values
//!   must still be finite numbers).
//! - Bounds: at most 1000 channels and 5·10⁷ rows; the chosen channels'
//!   elevations within ±10 km and the start and end distances within
//!   ±10 000 km, in metres.
//! - Spacing: an imperial spacing printed as a rounded fraction of its unit
//!   (`0.083333` ft) is that fraction (1/12 ft = 0.0254 m), see `spacing_m`.
//!
//! The writer emits a complete header with `XUNITS m`, `UNITSNAM m …` and
//! full-precision numbers, so a round trip is lossless.

use roadwear::road::{Profile, Track};

use super::channels::{self, ChannelChoice, ChannelInfo};
use super::{
    MAX_ROWS, ParseError, ProfileRead, check_distance, check_elevation, fmt_f64, parse_finite,
    single_line,
};
use crate::FileError;

/// Most channels a file may declare on line 2 (ProVAL files have 1–3, some
/// multi-laser files a dozen).
const MAX_CHANNELS: usize = 1000;

/// Keys the reader interprets (or knows to ignore).
const KNOWN_KEYS: [&str; 12] = [
    "TITLE", "UNITSNAM", "SHORTNAM", "LONGNAME", "XUNITS", "DATE", "XSTART", "XOFFSET", "SECTION",
    "COMMENT", "END", "SCALFACT",
];

const EXPECTED_UNIT: &str = "a length unit (m, mm, cm, km, um, in, mils, ft, mi)";

/// A conversion to metres. Metric submultiples divide (so `25 mm` gives the
/// correctly rounded `0.025 m`); the others multiply.
#[derive(Debug, Clone, Copy, PartialEq)]
enum ToMetres {
    Mul(f64),
    Div(f64),
}

impl ToMetres {
    fn apply(self, x: f64) -> f64 {
        match self {
            ToMetres::Mul(f) => x * f,
            ToMetres::Div(d) => x / d,
        }
    }
}

fn unit(s: &str) -> Option<ToMetres> {
    let u = s.trim().trim_end_matches('.').to_lowercase();
    Some(match u.as_str() {
        "m" | "meter" | "meters" | "metre" | "metres" => ToMetres::Mul(1.0),
        "mm" | "millimeter" | "millimeters" | "millimetre" | "millimetres" => ToMetres::Div(1e3),
        "cm" | "centimeter" | "centimeters" | "centimetre" | "centimetres" => ToMetres::Div(1e2),
        "um" | "µm" | "μm" | "micron" | "microns" | "micrometer" | "micrometers" => {
            ToMetres::Div(1e6)
        }
        "km" | "kilometer" | "kilometers" | "kilometre" | "kilometres" => ToMetres::Mul(1e3),
        "in" | "inch" | "inches" => ToMetres::Mul(0.0254),
        "mil" | "mils" => ToMetres::Mul(0.0254e-3),
        "ft" | "feet" | "foot" => ToMetres::Mul(0.3048),
        "mi" | "mile" | "miles" => ToMetres::Mul(1609.344),
        _ => return None,
    })
}

/// Split a header line into its key and value: an 8-character key (the ERD
/// layout), or failing that the first word.
fn split_key(line: &str) -> (String, &str) {
    let cut = line.char_indices().nth(8).map_or(line.len(), |(i, _)| i);
    let k8 = line[..cut].trim().to_ascii_uppercase();
    if KNOWN_KEYS.contains(&k8.as_str()) {
        return (k8, &line[cut..]);
    }
    let word_end = line.find(char::is_whitespace).unwrap_or(line.len());
    (line[..word_end].to_ascii_uppercase(), &line[word_end..])
}

/// `n` column entries of a header value: whitespace-separated words if there
/// are exactly `n`, else fixed `width`-character columns, else `None`.
fn columns(value: &str, n: usize, width: usize) -> Option<Vec<String>> {
    let words: Vec<String> = value.split_whitespace().map(str::to_string).collect();
    if words.len() == n {
        return Some(words);
    }
    let chars: Vec<char> = value.trim_end().chars().collect();
    let fixed: Vec<String> = chars
        .chunks(width)
        .map(|c| c.iter().collect::<String>().trim().to_string())
        .collect();
    if fixed.len() == n {
        return Some(fixed);
    }
    None
}

/// Channel names from SHORTNAM / LONGNAME, best effort: words, runs of two or
/// more spaces, or equal-width columns.
fn names(value: &str, n: usize, width: usize) -> Option<Vec<String>> {
    // One channel: the whole value is its name (spaces and all), as `write` puts it.
    if n == 1 {
        return Some(vec![single_line(value)]);
    }
    if let Some(c) = columns(value, n, width) {
        return Some(c);
    }
    let runs: Vec<String> = value
        .trim()
        .split("  ")
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(str::to_string)
        .collect();
    if runs.len() == n {
        return Some(runs);
    }
    let len = value.trim_end().chars().count();
    columns(value, n, len.div_ceil(n).max(1))
}

/// Values of a data row: split at commas, each piece at spaces; an empty
/// piece is a missing value unless it follows the last comma.
fn row_values(line: &str) -> Result<Vec<&str>, usize> {
    let pieces: Vec<&str> = line.split(',').collect();
    let last = pieces.len() - 1;
    let mut out = Vec::new();
    for (i, p) in pieces.iter().enumerate() {
        let words: Vec<&str> = p.split_whitespace().collect();
        if words.is_empty() {
            if i == last && i > 0 {
                continue;
            }
            return Err(out.len());
        }
        out.extend(words);
    }
    Ok(out)
}

/// Whether a unit is imperial (a spacing in it may be a rounded fraction, 1/12 ft).
fn imperial(u: ToMetres) -> bool {
    matches!(u, ToMetres::Mul(f) if f != 1.0 && f != 1e3)
}

/// The sample spacing in metres of the line-2 field `raw` (value `v`) in
/// `x_unit`. An imperial spacing printed as a rounded fraction of its unit
/// (`0.083333` ft, `0.16667` ft: 1 and 2 inches) is that fraction, p/q with
/// q ≤ 16, when the fraction is within half the last printed digit;
/// the result is snapped to 12 significant digits (so 1/12 ft is the same
/// `0.0254` m as 1 in).
fn spacing_m(raw: &str, v: f64, x_unit: ToMetres) -> f64 {
    if imperial(x_unit) {
        let half_digit = 0.5 * super::csv::last_digit_unit(raw);
        for q in 2..=16u32 {
            let p = (v * f64::from(q)).round();
            let frac = p / f64::from(q);
            if p >= 1.0 && frac != v && (frac - v).abs() <= half_digit {
                return super::csv::snap_spacing(x_unit.apply(p) / f64::from(q));
            }
        }
    }
    x_unit.apply(v)
}

/// Parse an ERD text.
pub fn parse(text: &str) -> Result<Profile, ParseError> {
    parse_with(text, &ChannelChoice::auto()).map(|r| r.profile)
}

/// Parse an ERD text, taking the wheel paths `choice` names (channel numbers
/// count the data columns from 1; names match SHORTNAM or LONGNAME entries).
pub fn parse_with(text: &str, choice: &ChannelChoice) -> Result<ProfileRead, ParseError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = super::lines_of(text).enumerate().map(|(i, l)| (i + 1, l));

    // Line 1: magic.
    let first = lines.next().map(|(_, l)| l.trim());
    match first {
        Some(l) if l.to_ascii_uppercase().starts_with("ERDFILE") => {}
        _ => {
            return Err(ParseError::new(
                1,
                "magic",
                first.filter(|l| !l.is_empty()),
                "`ERDFILEV2.00` (the first line of an ERD file)",
            ));
        }
    }

    // Line 2: storage description.
    let (l2_no, l2) = lines.next().map(|(n, l)| (n, l.trim())).unwrap_or((2, ""));
    let fields: Vec<&str> = l2
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter(|s| !s.is_empty())
        .collect();
    if fields.len() < 6 {
        return Err(ParseError::new(
            l2_no,
            "line 2",
            (!l2.is_empty()).then_some(l2),
            "at least 6 numbers `NCHAN, NSAMPLES, …, …, …, DX, …`",
        ));
    }
    let nchan: usize = fields[0]
        .parse()
        .ok()
        .filter(|n| (1..=MAX_CHANNELS).contains(n))
        .ok_or_else(|| {
            ParseError::new(
                l2_no,
                "channels (line 2, field 1)",
                Some(fields[0]),
                format!("a channel count from 1 to {MAX_CHANNELS}"),
            )
        })?;
    let nsamples: Option<usize> = match fields[1].parse::<i64>() {
        Ok(-1) => None,
        Ok(n) if n >= 1 && n as u64 <= MAX_ROWS as u64 => Some(n as usize),
        Ok(n) if n >= 1 => {
            return Err(ParseError::new(
                l2_no,
                "samples (line 2, field 2)",
                Some(fields[1]),
                format!("at most {MAX_ROWS} samples (1250 km at 25 mm)"),
            ));
        }
        _ => {
            return Err(ParseError::new(
                l2_no,
                "samples (line 2, field 2)",
                Some(fields[1]),
                "a sample count ≥ 1 (or -1)",
            ));
        }
    };
    let spacing = parse_finite(fields[5])
        .filter(|d| *d > 0.0)
        .ok_or_else(|| {
            ParseError::new(
                l2_no,
                "spacing (line 2, field 6)",
                Some(fields[5]),
                "a finite sample spacing > 0",
            )
        })?;

    // Header keys.
    let mut title = String::new();
    let mut units: Option<(usize, String)> = None;
    let mut short_names: Option<Vec<String>> = None;
    let mut names_line: Option<usize> = None;
    let mut long_names: Option<Vec<String>> = None;
    let mut x_unit = ToMetres::Mul(1.0);
    let mut x_start: Option<(f64, usize)> = None;
    let mut section: Option<(f64, f64)> = None;
    let mut section_no = 0;
    let mut scale_factors: Option<(usize, Vec<f64>)> = None;
    let mut end_line = None;
    let mut last_line = l2_no;
    for (no, raw) in lines.by_ref() {
        last_line = no;
        if raw.trim().is_empty() {
            continue;
        }
        let (key, value) = split_key(raw.trim_start());
        match key.as_str() {
            "END" => {
                end_line = Some(no);
                break;
            }
            "TITLE" => title = single_line(value),
            "UNITSNAM" => units = Some((no, value.to_string())),
            "SHORTNAM" => {
                short_names = names(value, nchan, 8);
                names_line = Some(no);
            }
            "LONGNAME" => {
                long_names = names(value, nchan, 8);
                names_line = names_line.or(Some(no));
            }
            "XUNITS" => {
                x_unit = unit(value).ok_or_else(|| {
                    ParseError::new(no, "XUNITS", Some(value.trim()), EXPECTED_UNIT)
                })?;
            }
            "XSTART" | "XOFFSET" => {
                let v = value.split_whitespace().next().unwrap_or("");
                let x = parse_finite(v).ok_or_else(|| {
                    ParseError::new(
                        no,
                        key.as_str(),
                        Some(value.trim()),
                        "a finite start distance",
                    )
                })?;
                x_start = Some((x, no));
            }
            "SECTION" => {
                section_no = no;
                section = Some(super::csv::parse_section(value).ok_or_else(|| {
                    ParseError::new(
                        no,
                        "SECTION",
                        Some(value.trim()),
                        "two distances `FROM TO` with FROM < TO",
                    )
                })?);
            }
            "SCALFACT" => {
                let words: Vec<&str> = value
                    .split(|c: char| c.is_whitespace() || c == ',')
                    .filter(|w| !w.is_empty())
                    .collect();
                let factors: Option<Vec<f64>> = (words.len() == nchan)
                    .then(|| {
                        words
                            .iter()
                            .map(|w| parse_finite(w).filter(|f| *f != 0.0))
                            .collect()
                    })
                    .flatten();
                let factors = factors.ok_or_else(|| {
                    ParseError::new(
                        no,
                        "SCALFACT",
                        Some(value.trim()),
                        format!("{nchan} finite non-zero scale factor(s), one per channel"),
                    )
                })?;
                scale_factors = Some((no, factors));
            }
            _ => {} // DATE, COMMENT and unknown keys
        }
    }
    let Some(end_line) = end_line else {
        return Err(ParseError::new(
            last_line,
            "END",
            None,
            "an `END` line closing the header",
        ));
    };

    // Units per channel.
    let Some((units_line, units_value)) = units else {
        return Err(ParseError::new(
            end_line,
            "UNITSNAM",
            None,
            format!("a UNITSNAM line with {nchan} unit(s), one per channel"),
        ));
    };
    let unit_names = columns(&units_value, nchan, 8).ok_or_else(|| {
        ParseError::new(
            units_line,
            "UNITSNAM",
            Some(units_value.trim()),
            format!("{nchan} unit(s), one per channel (line 2 says {nchan} channel(s))"),
        )
    })?;

    // Which channels are the tracks.
    let infos: Vec<ChannelInfo> = (0..nchan)
        .map(|i| ChannelInfo {
            names: [&short_names, &long_names]
                .iter()
                .filter_map(|v| v.as_ref().map(|v| v[i].trim().to_string()))
                .filter(|s| !s.is_empty())
                .collect(),
        })
        .collect();
    let picked = channels::choose(&infos, choice, names_line.unwrap_or(units_line))?;
    let chosen = picked.channels;
    let mut notes = picked.notes;
    // Each used channel's scale factor (1 without SCALFACT).
    let factor: Vec<f64> = chosen
        .iter()
        .map(|&c| scale_factors.as_ref().map_or(1.0, |(_, f)| f[c]))
        .collect();
    if let Some((no, _)) = &scale_factors
        && factor.iter().any(|&f| f != 1.0)
    {
        let listed: Vec<String> = chosen
            .iter()
            .zip(&factor)
            .map(|(c, f)| format!("channel {} × {}", c + 1, fmt_f64(*f)))
            .collect();
        notes.push(format!(
            "SCALFACT (line {no}): values multiplied by their scale factors ({}) before their units",
            listed.join(", ")
        ));
    }
    let mut scales = Vec::new();
    for &c in &chosen {
        scales.push(unit(&unit_names[c]).ok_or_else(|| {
            ParseError::new(
                units_line,
                format!("UNITSNAM (channel {})", c + 1),
                Some(unit_names[c].as_str()).filter(|s| !s.is_empty()),
                EXPECTED_UNIT,
            )
        })?);
    }

    // Data rows.
    // Start and spacing in metres, within bounds, before reading any data.
    let start = match x_start {
        Some((x, no)) => check_distance(x_unit.apply(x))
            .map_err(|e| ParseError::new(no, "XSTART", Some(&fmt_f64(x)), e))?,
        None => 0.0,
    };
    let dx = spacing_m(fields[5], spacing, x_unit);
    if !(dx.is_finite() && dx > 0.0 && dx <= super::MAX_ABS_DISTANCE_M) {
        return Err(ParseError::new(
            l2_no,
            "spacing (line 2, field 6)",
            Some(fields[5]),
            format!(
                "a sample spacing > 0 and at most {} m (found {} m)",
                fmt_f64(super::MAX_ABS_DISTANCE_M),
                fmt_f64(dx)
            ),
        ));
    }
    let capacity = nsamples
        .unwrap_or_else(|| super::line_count(text).saturating_sub(end_line))
        .min(MAX_ROWS);
    let mut data: Vec<Vec<f64>> = vec![Vec::with_capacity(capacity); chosen.len()];
    let mut rows = 0usize;
    let mut last_row_line = end_line;
    for (no, raw) in lines {
        let line = raw.trim();
        if line.is_empty() {
            continue;
        }
        if nsamples.is_none() && rows == MAX_ROWS {
            return Err(ParseError::new(
                no,
                "samples",
                Some(&format!("more than {MAX_ROWS} rows")),
                format!("at most {MAX_ROWS} rows (1250 km at 25 mm)"),
            ));
        }
        if let Some(n) = nsamples
            && rows == n
        {
            return Err(ParseError::new(
                no,
                "samples",
                Some(&format!("more than {n} rows")),
                format!("{n} rows, as line 2 says"),
            ));
        }
        let vals = row_values(line).map_err(|k| {
            ParseError::new(
                no,
                format!("channel {}", k + 1),
                None,
                format!("{nchan} values per row, one per channel"),
            )
        })?;
        if vals.len() < nchan {
            return Err(ParseError::new(
                no,
                format!("channel {}", vals.len() + 1),
                None,
                format!("{nchan} values per row, one per channel"),
            ));
        }
        if vals.len() > nchan {
            return Err(ParseError::new(
                no,
                "values",
                Some(&format!("{} values", vals.len())),
                format!("{nchan} values per row, one per channel"),
            ));
        }
        let mut parsed = [0.0f64; 2];
        for (k, v) in vals.iter().enumerate() {
            let x = parse_finite(v).ok_or_else(|| {
                ParseError::new(no, format!("channel {}", k + 1), Some(v), "a finite number")
            })?;
            for (j, &c) in chosen.iter().enumerate() {
                if c == k {
                    parsed[j] = check_elevation(scales[j].apply(x * factor[j])).map_err(|e| {
                        ParseError::new(no, format!("channel {}", k + 1), Some(v), e)
                    })?;
                }
            }
        }
        for (j, col) in data.iter_mut().enumerate() {
            col.push(parsed[j]);
        }
        rows += 1;
        last_row_line = no;
    }
    if let Some(n) = nsamples
        && rows != n
    {
        return Err(ParseError::new(
            last_row_line,
            "samples",
            Some(&format!("{rows} rows")),
            format!("{n} rows, as line 2 says"),
        ));
    }
    if rows < 2 {
        return Err(ParseError::new(
            last_row_line,
            "samples",
            Some(&format!("{rows} rows")),
            "at least 2 rows of data",
        ));
    }

    let track_names: Vec<String> = if chosen.len() == 2 {
        vec!["left".into(), "right".into()]
    } else {
        let n = short_names
            .as_ref()
            .map(|v| v[chosen[0]].clone())
            .filter(|s| !s.is_empty())
            .unwrap_or_else(|| "elevation".into());
        vec![n]
    };
    let tracks = track_names
        .into_iter()
        .zip(data)
        .map(|(name, elevation_m)| Track { name, elevation_m })
        .collect();
    let end = start + (rows - 1) as f64 * dx;
    check_distance(end).map_err(|e| {
        ParseError::new(
            l2_no,
            "spacing (line 2, field 6)",
            Some(fields[5]),
            format!("a spacing that keeps the last sample's distance in range: {e}"),
        )
    })?;
    let mut profile = Profile::new(start, dx, tracks)
        .map_err(|e| ParseError::new(l2_no, "profile", None, e.to_string()))?;
    profile.title = title;
    if let Some((a, b)) = section {
        // Check again in metres: a unit conversion can overflow or collapse the section.
        let (a, b) = (x_unit.apply(a), x_unit.apply(b));
        if !(a.is_finite() && b.is_finite() && a < b) {
            return Err(ParseError::new(
                section_no,
                "SECTION",
                Some(&format!("{a} {b} m")),
                "two finite distances `FROM TO` with FROM < TO after conversion to metres",
            ));
        }
        profile.section_m = Some((a, b));
    }
    Ok(ProfileRead { profile, notes })
}

/// A channel name for SHORTNAM: no spaces, at most 7 characters (8-char columns).
fn short_name(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| if c.is_whitespace() { '_' } else { c })
        .take(7)
        .collect();
    if s.is_empty() { "elev".into() } else { s }
}

/// The ERD text of `profile`: all tracks as channels, in m, full precision,
/// with `notes` as `COMMENT` lines.
pub fn write(profile: &Profile, notes: &[String]) -> Result<String, FileError> {
    let nchan = profile.tracks.len();
    let n = profile.len();
    let mut keys: Vec<String> = Vec::new();
    keys.push(format!("{:<8}{}", "TITLE", single_line(&profile.title)));
    keys.push(format!(
        "{:<8}{}",
        "SHORTNAM",
        // One channel: its whole name (the reader takes one channel's whole value);
        // several: 8-character columns.
        if nchan == 1 {
            single_line(&profile.tracks[0].name)
        } else {
            profile
                .tracks
                .iter()
                .map(|t| format!("{:<8}", short_name(&t.name)))
                .collect::<String>()
                .trim_end()
                .to_string()
        }
    ));
    keys.push(format!(
        "{:<8}{}",
        "UNITSNAM",
        vec!["m       "; nchan].concat().trim_end()
    ));
    keys.push(format!("{:<8}m", "XUNITS"));
    keys.push(format!("{:<8}{}", "XSTART", fmt_f64(profile.start_m)));
    if let Some((a, b)) = profile.section_m {
        keys.push(format!("{:<8}{} {}", "SECTION", fmt_f64(a), fmt_f64(b)));
    }
    for note in notes {
        keys.push(format!("{:<8}{}", "COMMENT", single_line(note)));
    }
    keys.push("END".into());

    let mut out = String::with_capacity(28 * nchan * n + 512);
    out.push_str("ERDFILEV2.00\n");
    out.push_str(&format!(
        "{:>7},{:>7},{:>7},{:>7},{:>7},{:>13},{:>7},\n",
        nchan,
        n,
        -1,
        1,
        keys.len(),
        fmt_f64(profile.dx_m),
        -1
    ));
    for k in &keys {
        out.push_str(k);
        out.push('\n');
    }
    for i in 0..n {
        for (c, t) in profile.tracks.iter().enumerate() {
            if c > 0 {
                out.push_str(", ");
            }
            out.push_str(&fmt_f64(t.elevation_m[i]));
        }
        out.push('\n');
    }
    Ok(out)
}

#[cfg(test)]
mod unit_tests {
    use super::*;

    const LTPP: &str = "ERDFILEV2.00
      3,      4,     -1,      1,      5,       0.0250,     -1,
TITLE   LTPP SPS Section 06B410SF: Run 1
UNITSNAMmm      mm      mm
XUNITS  m
DATE    11/Apr/1997

END
 1.0, 2.0, 3.0
 4.0 5.0 6.0
 7.0,8.0,9.0,
 -25, -50, 0
";

    #[test]
    fn reads_an_ltpp_style_file() {
        let p = parse(LTPP).unwrap();
        assert_eq!(p.dx_m, 0.025);
        assert_eq!(p.start_m, 0.0);
        assert_eq!(p.title, "LTPP SPS Section 06B410SF: Run 1");
        assert_eq!(p.tracks.len(), 2);
        assert_eq!(p.left(), &[0.001, 0.004, 0.007, -0.025]);
        assert_eq!(p.right(), &[0.002, 0.005, 0.008, -0.05]);
    }

    #[test]
    fn picks_tracks_by_name_and_converts_units() {
        let text = "ERDFILEV2.00
3, 3, -1, 1, 6, 1, -1
SHORTNAMCenter  Right   Left
UNITSNAMin      in      ft
XUNITS  ft
XSTART  10
END
1 2 3
1 2 3
1 2 3
";
        let p = parse(text).unwrap();
        assert_eq!(p.left(), &[3.0 * 0.3048; 3]);
        assert_eq!(p.right(), &[2.0 * 0.0254; 3]);
        assert_eq!(p.dx_m, 0.3048);
        assert_eq!(p.start_m, 10.0 * 0.3048);
        let one = "ERDFILEV2.00\n1,2,-1,1,3,0.25,-1\nUNITSNAMmm\nEND\n1\n2\n";
        let p = parse(one).unwrap();
        assert_eq!(p.tracks.len(), 1);
        assert_eq!(p.left(), &[0.001, 0.002]);
    }

    #[test]
    fn scale_factors_multiply_the_values_with_a_note() {
        // Integer data in thousandths of a mm: the LTPP file's mm values.
        let scaled = LTPP
            .replace("DATE ", "SCALFACT0.001   0.001   0.001\nDATE ")
            .replace(" 1.0, 2.0, 3.0", " 1000, 2000, 3000")
            .replace(" 4.0 5.0 6.0", " 4000 5000 6000")
            .replace(" 7.0,8.0,9.0,", " 7000,8000,9000,")
            .replace(" -25, -50, 0", " -25000, -50000, 0");
        let read = parse_with(&scaled, &ChannelChoice::default()).unwrap();
        let plain = parse(LTPP).unwrap();
        for (a, b) in read.profile.left().iter().zip(plain.left()) {
            assert!((a - b).abs() <= 1e-15, "{a} {b}");
        }
        assert!(
            read.notes.iter().any(|n| n.contains("SCALFACT (line 6)")),
            "{:?}",
            read.notes
        );
        // Factors of 1: no note, the same bits.
        let ones = LTPP.replace("DATE ", "SCALFACT1 1 1\nDATE ");
        let read = parse_with(&ones, &ChannelChoice::default()).unwrap();
        assert_eq!(read.profile.left(), plain.left());
        assert!(read.notes.iter().all(|n| !n.contains("SCALFACT")));
        // One factor per channel, finite and non-zero.
        for bad in ["SCALFACT1 1", "SCALFACT1 0 1", "SCALFACT1 x 1"] {
            let e = parse(&LTPP.replace("DATE ", &format!("{bad}\nDATE "))).unwrap_err();
            assert_eq!((e.line, e.field.as_str()), (6, "SCALFACT"), "{bad}");
        }
    }

    #[test]
    fn errors() {
        let e = parse("ERDFILEX\n").unwrap_err();
        assert_eq!(e.field, "line 2");
        let e = parse("hello\n").unwrap_err();
        assert_eq!((e.line, e.field.as_str()), (1, "magic"));
        let e = parse("").unwrap_err();
        assert_eq!((e.line, e.field.as_str(), e.found), (1, "magic", None));
        let bad_count = LTPP.replace("      4,", "      5,");
        let e = parse(&bad_count).unwrap_err();
        assert_eq!((e.line, e.field.as_str()), (12, "samples"));
        let bad_count = LTPP.replace("      4,", "      3,");
        let e = parse(&bad_count).unwrap_err();
        assert_eq!((e.line, e.field.as_str()), (12, "samples"));
        let e =
            parse(&LTPP.replace("UNITSNAMmm      mm      mm", "UNITSNAMmm      mm")).unwrap_err();
        assert_eq!((e.line, e.field.as_str()), (4, "UNITSNAM"));
        let e = parse(&LTPP.replace("UNITSNAMmm      mm      mm", "UNITSNAMmm      furlong mm"))
            .unwrap_err();
        assert_eq!(
            (e.line, e.field.as_str(), e.found.as_deref()),
            (4, "UNITSNAM (channel 2)", Some("furlong"))
        );
        let e = parse(&LTPP.replace(" 4.0 5.0 6.0", " 4.0 NaN 6.0")).unwrap_err();
        assert_eq!((e.line, e.field.as_str()), (10, "channel 2"));
        let e = parse(&LTPP.replace(" 4.0 5.0 6.0", " 4.0 5.0")).unwrap_err();
        assert_eq!((e.line, e.field.as_str(), e.found), (10, "channel 3", None));
        let e = parse(&LTPP.replace(" 4.0 5.0 6.0", " 4.0,,6.0")).unwrap_err();
        assert_eq!((e.line, e.field.as_str()), (10, "channel 2"));
        let e = parse(&LTPP.replace(" 4.0 5.0 6.0", " 4.0 5.0 6.0 7.0")).unwrap_err();
        assert_eq!((e.line, e.field.as_str()), (10, "values"));
        let e = parse(&LTPP.replace("XUNITS  m", "XUNITS  parsec")).unwrap_err();
        assert_eq!((e.line, e.field.as_str()), (5, "XUNITS"));
        let e = parse(&LTPP.replace("\nEND\n", "\n")).unwrap_err();
        assert_eq!(e.field, "END");
        let e = parse(&LTPP.replace("0.0250", "0")).unwrap_err();
        assert_eq!((e.line, e.field.as_str()), (2, "spacing (line 2, field 6)"));
    }

    #[test]
    fn round_trip_is_bit_exact() {
        let n = 1001;
        let mut p = Profile::new(
            12.5,
            0.1,
            vec![
                Track {
                    name: "left".into(),
                    elevation_m: (0..n).map(|i| (i as f64 * 0.37).sin() / 3e3).collect(),
                },
                Track {
                    name: "right".into(),
                    elevation_m: (0..n).map(|i| -(i as f64 * 0.21).cos() / 7e3).collect(),
                },
            ],
        )
        .unwrap();
        p.section_m = Some((20.0, 99.9));
        p.title = "synthetic: seed 7".into();
        let text = write(&p, &["generator: test".into()]).unwrap();
        let q = parse(&text).unwrap();
        assert_eq!(q, p);
        assert_eq!(write(&q, &["generator: test".into()]).unwrap(), text);
    }
}
