//! Profile CSV: `distance_m,left_m,right_m` (two tracks) or
//! `distance_m,elevation_m` (one track) — or as other programs write it: a
//! distance column first (`distance`, `dist`, `chainage`, `station`, `sta`,
//! `position`, `x`, `s`, any case), then any number of elevation channels, each
//! name carrying its unit (`_m`, ` (mm)`, `[in]`, `-ft`: m, mm, cm, in, ft; the
//! distance also km, mi), read in metres. Which channels are the wheel paths is
//! decided from their names or `--left-channel`/`--right-channel`
//! ([`super::channels`]). A name without a unit is refused: millimetres read
//! as metres would be a wrong answer, not a doubtful one.
//!
//! ```text
//! # roadwear road profile
//! # title: ISO 8608 road, IRI 2.5 m/km, seed 7
//! # section_m: 100 1100
//! # dx_m: 0.05
//! # generator: roadwear 0.1.0 road generate --iri 2.5 …
//! distance_m,left_m,right_m
//! 0,-0.0026350847901345262,-0.0021089989659274413
//! 0.05,-0.0027078830985467115,-0.0020196238878213272
//! ```
//!
//! Reading:
//! - `#` comment lines may appear anywhere (also before the header); blank
//!   lines are ignored; whitespace around fields is trimmed; header names
//!   are matched case-insensitively.
//! - Comment keys: `# title: …` sets the title, `# section_m: FROM TO` the
//!   evaluated section (m), `# dx_m: DX` the exact spacing (it must agree
//!   with the distances; it only makes a round trip bit-exact). Other
//!   comments are ignored.
//! - Every data line has exactly the header's number of columns, each a
//!   finite number; elevations within ±10 km, distances within ±10 000 km
//!   (`formats` bounds); at most 5·10⁷ data rows, at least two.
//! - Distances strictly increase and are evenly spaced. The spacing `dx` is
//!   the mean spacing `(last − first)/(n − 1)` (or the recorded `dx_m`), and
//!   each distance must be on the grid `start + i·dx` within `1e-6·dx + 1e-9`
//!   m — or, for distances rounded when printed, within half the printed
//!   resolution `u` of an evenly spaced grid. `u` is one unit in the last
//!   digit of the most precisely printed distance (0.001 for `0.025`; capped at
//!   half the spacing), and the test is exact: the narrowest strip
//!   `d_i − i·δ` over all spacings δ must be narrower than `u` (minus 10⁻⁶·u,
//!   so a row slipped by exactly one printed digit is refused; a file of
//!   more than about 10⁶ rows whose spacing rounds in a dense pattern can
//!   come that close to `u` and is then refused too). Each step must
//!   also be within `u` (+ the tolerance) of the first step, which gives the
//!   early error on the line where the spacing changes. 1-inch data printed
//!   as `0, 0.025, 0.051, 0.076, …` thus reads with dx = 0.0254 m: the mean,
//!   snapped to the shortest decimal within its uncertainty `u/(n − 1)` once
//!   that is below 0.1 % of the spacing.
//!
//! - Geometry columns may stand among the profile columns (in any order):
//!   `crossfall_pct`, `curvature_1_per_m` or `radius_m`, `latitude_deg` and
//!   `longitude_deg`, or the other programs' spellings the geometry CSV reads
//!   (`Crossfall (%)`, `Radius (ft)`; [`crate::geometry`]: an empty or `inf`
//!   radius is a straight). They are never wheel paths; [`parse_road_with`]
//!   returns them as a geometry at the profile's distances,
//!   [`parse`]/[`parse_with`] read past them.
//! - Latitude and longitude without a crossfall column are no geometry (a 0 %
//!   crossfall nobody gave): they are noted, and returned as a map only
//!   ([`super::RoadRead::map`]: where the road lies, for the network's GeoJSON).
//! - Columns a survey records beside the profile are noted and not read: a
//!   unit that is not a length (`Speed (km/h)`, `time_s`, `grade [%]`) or a
//!   name such as `event`, `gps`, `speed`, `comment`, `sample`; such columns
//!   may also come before the distance column. A name a misspelling
//!   away from a geometry column's (`crosfall (%)`) is refused instead.
//! - Under semicolons or tabs (a decimal-comma locale's spreadsheet) a comma
//!   in a data row is the decimal mark: `0,05;1,5`.
//!
//! Writing prints distances as `start + i·dx` (exactly what the reader's
//! [`Profile::distance_m`] gives) and every number in shortest round-trip
//! form, so a round trip is lossless.

use roadwear::road::{Profile, Track};

use super::channels::{self, ChannelChoice, ChannelInfo};
use super::{
    MAX_ROWS, ParseError, ProfileRead, check_distance, check_elevation, fmt_f64, parse_finite,
    single_line,
};
use crate::FileError;
use crate::geometry::{GeoCol, GeoField, check_columns};

/// Relative tolerance on the spacing, fraction of `dx`.
const SPACING_REL_TOL: f64 = 1e-6;
/// Absolute tolerance on the spacing, m (distances printed to a few decimals).
const SPACING_ABS_TOL_M: f64 = 1e-9;
/// A printed resolution coarser than this fraction of the mean spacing
/// cannot stand for an evenly spaced grid; it is capped there.
const MAX_RESOLUTION_OF_DX: f64 = 0.5;
/// The strip of a rounded grid must be narrower than the printed resolution
/// by this fraction (so an integral slip of one printed digit, which lands
/// exactly on the boundary, is refused; float noise is far below it).
const STRIP_MARGIN: f64 = 1e-6;

const DUAL: [&str; 3] = ["distance_m", "left_m", "right_m"];
const SINGLE: [&str; 2] = ["distance_m", "elevation_m"];
const EXPECTED_HEADER: &str = "a header `distance_m,left_m,right_m` or `distance_m,elevation_m`: a distance column (`distance`, `chainage`, `station`, … with its unit: `_m`, ` (ft)`, …) then the elevation channels, each with its unit (`left (mm)`, `lwp_in`, …), then optional geometry columns `crossfall_pct`, `curvature_1_per_m` or `radius_m`, `latitude_deg,longitude_deg`";

/// Track names given to the columns when read.
const DUAL_TRACKS: [&str; 2] = ["left", "right"];
const SINGLE_TRACK: &str = "elevation";

fn spacing_tol(dx: f64) -> f64 {
    SPACING_REL_TOL * dx.abs() + SPACING_ABS_TOL_M
}

/// `v` printed with as many decimals as `like` (a distance as the file prints
/// it), or in shortest form when `like` has an exponent.
fn as_printed(v: f64, like: &str) -> String {
    if like.contains(['e', 'E']) {
        return fmt_f64(v);
    }
    let decimals = like.find('.').map_or(0, |k| like.len() - k - 1);
    format!("{v:.decimals$}")
}

/// The value of one unit in the last printed digit of a number's text
/// (`0.025` → 0.001, `12` → 1, `2.5e-2` → 0.001), at least the spacing of
/// `f64` there.
pub(crate) fn last_digit_unit(s: &str) -> f64 {
    let (mantissa, exp) = match s.find(['e', 'E']) {
        Some(k) => (&s[..k], s[k + 1..].parse::<i32>().unwrap_or(0)),
        None => (s, 0),
    };
    let decimals = mantissa
        .find('.')
        .map_or(0, |k| mantissa[k + 1..].len() as i32);
    10f64.powi(exp.saturating_sub(decimals).clamp(-320, 308))
}

/// Parse a profile CSV text.
pub fn parse(text: &str) -> Result<Profile, ParseError> {
    parse_with(text, &ChannelChoice::auto()).map(|r| r.profile)
}

/// Parse a profile CSV text, taking the wheel paths `choice` names: the
/// elevation columns are channels 1, 2, … in file order (`left_m`, `right_m`);
/// names match with or without their unit.
pub fn parse_with(text: &str, choice: &ChannelChoice) -> Result<ProfileRead, ParseError> {
    parse_road_with(text, choice).map(|r| ProfileRead {
        profile: r.profile,
        notes: r.notes,
    })
}

/// A profile CSV's columns: the distance, the elevation channels and the
/// geometry ones, in file order.
struct Columns {
    /// Elevation channels (the columns after the distance).
    channels: usize,
    /// Per file column: what it is.
    order: Vec<Col>,
    geo: Vec<GeoField>,
    /// Whether the geometry columns are coordinates alone: a map, not a geometry
    /// (said in a note).
    map: bool,
    /// The columns read as neither (a speed, a time, an event), with why.
    ignored: Vec<String>,
    /// The file's names, in file order.
    names: Vec<String>,
    /// Metres per file unit of each profile column (distance first).
    to_m: Vec<f64>,
    /// What each elevation channel is called (its name, and without its unit).
    infos: Vec<ChannelInfo>,
    /// The field separator: `,`, or `;` or a tab where the header has no comma.
    delim: Delim,
    /// The distance column's place in the file.
    distance_col: usize,
}

/// What a profile CSV's column is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Col {
    /// The distance (`0`) or elevation channel `k` (1-based).
    Profile(usize),
    /// The g-th geometry column.
    Geo(usize),
    /// A column that is neither (a speed, a time, an event): not read.
    Ignored,
}

/// `line.split(delim)` for a [`Delim`], by one SIMD search over the line instead
/// of a `char` search per field (an ASCII byte is always a character boundary).
/// A field that starts with a double quote (after blanks) runs to its closing
/// quote, separators and all (RFC 4180: `"Elevation, Left (mm)"` is one field;
/// `""` inside is a quote); a quote inside an unquoted field is a character
/// (`Left 6" laser`, an inch mark).
pub(crate) fn split_at(line: &str, delim: Delim) -> impl Iterator<Item = &str> {
    let quoted = memchr::memchr(b'"', line.as_bytes()).is_some();
    let bytes = line.as_bytes();
    let d = delim.byte();
    let mut ends = memchr::memchr_iter(d, bytes);
    let mut start = Some(0);
    std::iter::from_fn(move || {
        let from = start?;
        // Where this field's separator search may begin: after its closing quote.
        let mut past = from;
        if quoted {
            let lead = bytes[from..]
                .iter()
                .take_while(|b| **b == b' ' || **b == b'\t')
                .count();
            if bytes.get(from + lead) == Some(&b'"') {
                let mut i = from + lead + 1;
                while i < bytes.len() {
                    if bytes[i] == b'"' {
                        if bytes.get(i + 1) == Some(&b'"') {
                            i += 2;
                            continue;
                        }
                        break;
                    }
                    i += 1;
                }
                past = i;
            }
        }
        loop {
            match ends.next() {
                Some(end) if end < past => {}
                Some(end) => {
                    start = Some(end + 1);
                    return Some(&line[from..end]);
                }
                None => {
                    start = None;
                    return Some(&line[from..]);
                }
            }
        }
    })
}

/// A field separator: one of the ASCII characters [`delimiter_of`] picks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Delim(u8);

impl Delim {
    pub(crate) fn byte(self) -> u8 {
        self.0
    }

    pub(crate) fn char(self) -> char {
        char::from(self.0)
    }
}

/// The field separator of a file whose header is `line`: a comma, else a
/// semicolon (spreadsheets in decimal-comma locales), else a tab.
pub(crate) fn delimiter_of(line: &str) -> Delim {
    // Only what stands outside quoted fields separates (`"Left, mm";…`): the
    // first separator that splits the line into whole fields (each quoted one
    // closing just before a separator), else the first that splits it at all.
    let whole = |f: &str| {
        let t = f.trim();
        !t.starts_with('"') || (t.len() >= 2 && t.ends_with('"'))
    };
    let candidates = [b',', b';', b'\t'].map(Delim);
    let splits = |d: Delim| split_at(line, d).nth(1).is_some();
    candidates
        .into_iter()
        .find(|&d| splits(d) && split_at(line, d).all(whole))
        .or_else(|| candidates.into_iter().find(|&d| splits(d)))
        .unwrap_or(Delim(b','))
}

/// `line` with its decimal commas as points when fields are separated by
/// something else (`;`, a tab: spreadsheets in decimal-comma locales write
/// `0,05;1,5`), in `buf`; else `line` itself.
///
/// Under commas, a quoted number with one comma and no point (`"0,05"`: a
/// decimal-comma locale's export with comma separators) has its comma as the
/// point too.
pub(crate) fn decimal_points<'a>(line: &'a str, delim: Delim, buf: &'a mut String) -> &'a str {
    if memchr::memchr(b',', line.as_bytes()).is_none() {
        return line;
    }
    if delim == Delim(b',') {
        if memchr::memchr(b'"', line.as_bytes()).is_none() {
            return line;
        }
        // `"1,234"` may be 1.234 or 1234; `"0,05"`, `"12,5"` can only be decimal
        // commas. A row's commas are decimal marks only when one of its quoted
        // numbers shows it, else they stay (and `1,234` is an error, not a guess).
        let kinds: Vec<Option<bool>> = split_at(line, delim).map(quoted_comma_number).collect();
        if !kinds.contains(&Some(true)) {
            return line;
        }
        buf.clear();
        for (i, (field, kind)) in split_at(line, delim).zip(&kinds).enumerate() {
            if i > 0 {
                buf.push(',');
            }
            match kind {
                Some(_) => buf.push_str(&unquote(field).replace(',', ".")),
                None => buf.push_str(field),
            }
        }
        return buf;
    }
    buf.clear();
    buf.extend(line.chars().map(|c| if c == ',' { '.' } else { c }));
    buf
}

/// A quoted number with one comma and no point (`"0,05"`): `Some(true)` when the
/// comma can only be a decimal mark (not three digits after it, or a zero before
/// it), `Some(false)` when it could be a thousands separator (`"1,234"`), `None`
/// for any other field.
fn quoted_comma_number(field: &str) -> Option<bool> {
    let inner = unquote(field);
    let quoted = inner.len() + 2 <= field.trim().len();
    let numeric = inner.matches(',').count() == 1
        && !inner.contains('.')
        && inner
            .chars()
            .all(|c| c.is_ascii_digit() || matches!(c, ',' | '-' | '+' | 'e' | 'E'));
    if !(quoted && numeric) {
        return None;
    }
    let (int, frac) = inner.split_once(',')?;
    let digits = frac.chars().take_while(char::is_ascii_digit).count();
    let int = int.trim_start_matches(['-', '+']);
    Some(digits != 3 || int.is_empty() || int == "0")
}

/// A field without its surrounding whitespace and double quotes (spreadsheets
/// quote names with spaces).
pub(crate) fn unquote(field: &str) -> &str {
    let f = field.trim();
    f.strip_prefix('"')
        .and_then(|g| g.strip_suffix('"'))
        .map_or(f, str::trim)
}

/// Most lines of text a profile CSV may have before its header.
const MAX_PREAMBLE_LINES: usize = 50;

/// The note saying which lines before the header were skipped, if any.
fn preamble_note(lines: &[usize], header_line: usize) -> Option<String> {
    let (first, last) = (lines.first()?, lines.last()?);
    let which = if first == last {
        format!("line {first}")
    } else {
        format!("lines {first}–{last}")
    };
    Some(format!(
        "{which} before the header (line {header_line}): neither a header nor data, skipped"
    ))
}

/// Most columns a profile CSV can have.
const MAX_COLUMNS: usize = 64;

/// [`parse_with`], also reading the geometry columns a profile CSV may carry
/// after its profile columns: `crossfall_pct`, `curvature_1_per_m` or
/// `radius_m`, `latitude_deg` and `longitude_deg` (as the geometry CSV's,
/// [`crate::geometry`]; a missing crossfall is 0 %, a missing curvature
/// straight). They are never wheel paths. The geometry is at the profile's
/// distances (`start + i·dx`).
pub fn parse_road_with(text: &str, choice: &ChannelChoice) -> Result<super::RoadRead, ParseError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut columns: Option<Columns> = None;
    let mut geo_values: Vec<Vec<f64>> = Vec::new();
    let mut header_line = 0;
    // Lines of text before the header, and the first one's error as a header.
    let mut preamble: Vec<usize> = Vec::new();
    let mut first_error: Option<ParseError> = None;
    let mut title = String::new();
    let mut section: Option<(f64, f64)> = None;
    let mut recorded_dx: Option<(f64, usize, String)> = None;

    // Only the numbers are kept per row (no text, no line numbers: an error
    // found after the last row looks its line up again).
    let reserve = super::line_count(text).min(MAX_ROWS + 1);
    let mut distance: Vec<f64> = Vec::new();
    let mut values: Vec<Vec<f64>> = Vec::new();
    let mut last_line = 0;
    let mut first_step = 0.0;
    let mut prev_text = String::new();
    // Finest printed resolution of the distances seen so far, m.
    let mut unit = f64::INFINITY;

    let mut decimal_buf = String::new();
    // The last line that was not a header: a header whose units come on the
    // next line (`Distance,Left,Right` then `m,mm,mm`), and that units line.
    let mut pending: Option<(usize, String)> = None;
    let mut units_line: Option<usize> = None;
    for (idx, raw) in super::lines_of(text).enumerate() {
        let line_no = idx + 1;
        let line = raw.trim();
        if line.is_empty() {
            continue;
        }
        last_line = line_no;
        if let Some(comment) = line.strip_prefix('#') {
            parse_comment(
                comment.trim(),
                line_no,
                &mut title,
                &mut section,
                &mut recorded_dx,
            )?;
            continue;
        }
        let Some(header) = &columns else {
            // The line before, named, with its units on this line.
            let under = pending.as_ref().and_then(|(at, names)| {
                let units = units_row(line, delimiter_of(names))?;
                let named = with_units(names, &units)?;
                parse_header(&named, *at).ok().map(|h| (*at, h))
            });
            if let Some((at, h)) = under {
                preamble.retain(|&l| l != at);
                header_line = at;
                units_line = Some(line_no);
                distance.reserve_exact(reserve);
                values = vec![Vec::with_capacity(reserve); h.channels];
                geo_values = vec![Vec::with_capacity(reserve); h.geo.len()];
                columns = Some(h);
                continue;
            }
            // Lines of text before the header (another program's title, date,
            // operator) are skipped, with a note; a number where the header
            // should be, or no header at all, is the first line's error.
            let h = match parse_header(line, line_no) {
                Ok(h) => h,
                Err(e) => {
                    let numeric = split_at(line, delimiter_of(line))
                        .next()
                        .is_some_and(|f| parse_finite(unquote(f)).is_some());
                    if numeric || preamble.len() >= MAX_PREAMBLE_LINES {
                        return Err(first_error.unwrap_or(e));
                    }
                    first_error.get_or_insert(e);
                    preamble.push(line_no);
                    pending = Some((line_no, line.to_string()));
                    continue;
                }
            };
            header_line = line_no;
            distance.reserve_exact(reserve);
            values = vec![Vec::with_capacity(reserve); h.channels];
            geo_values = vec![Vec::with_capacity(reserve); h.geo.len()];
            columns = Some(h);
            continue;
        };
        let cols = &header.names;
        // A row of units under a header that names its units already: skipped if
        // it says the same.
        if distance.is_empty()
            && units_line.is_none()
            && let Some(units) = units_row(line, header.delim)
        {
            check_units_row(header, &units, line_no)?;
            units_line = Some(line_no);
            continue;
        }
        // Under semicolons or tabs (a decimal-comma locale's spreadsheet) a comma
        // cannot separate fields: it is the decimal mark.
        let raw = line;
        let line = decimal_points(line, header.delim, &mut decimal_buf);

        let mut fields = [""; MAX_COLUMNS];
        let mut nfields = 0;
        for f in split_at(line, header.delim) {
            if nfields < fields.len() {
                fields[nfields] = unquote(f);
            }
            nfields += 1;
        }
        // Empty fields past the header's columns (trailing separators) are none.
        while nfields > cols.len() && nfields <= fields.len() && fields[nfields - 1].is_empty() {
            nfields -= 1;
        }
        if nfields < cols.len() {
            return Err(ParseError::new(
                line_no,
                &cols[nfields],
                None,
                format!(
                    "a value in each of the {} columns `{}`",
                    cols.len(),
                    cols.join(",")
                ),
            ));
        }
        if nfields > cols.len() {
            return Err(ParseError::new(
                line_no,
                "columns",
                Some(&format!("{nfields} values")),
                format!(
                    "{} columns `{}` as in the header",
                    cols.len(),
                    cols.join(",")
                ),
            ));
        }
        if distance.len() == MAX_ROWS {
            return Err(ParseError::new(
                line_no,
                "rows",
                Some(&format!("more than {MAX_ROWS} data rows")),
                format!("at most {MAX_ROWS} data rows (1250 km at 25 mm)"),
            ));
        }
        let mut row = [0.0; MAX_COLUMNS];
        let mut geo_row = [0.0; MAX_COLUMNS];
        for (c, ((field, name), col)) in fields
            .iter()
            .zip(cols.iter())
            .zip(&header.order)
            .enumerate()
        {
            let k = match *col {
                Col::Profile(k) => k,
                Col::Geo(g) => {
                    let f = header.geo[g];
                    geo_row[g] = f.col.value(f.scale, field, line_no)?;
                    continue;
                }
                Col::Ignored => continue,
            };
            let v = parse_finite(field).ok_or_else(|| {
                // The field as the file has it (not with its commas made points).
                let original = split_at(raw, header.delim).nth(c).map_or(*field, unquote);
                let found = if original.is_empty() { None } else { Some(original) };
                let expected = if original.contains(',') && original.contains('.') {
                    "a finite number (thousands separators are not read: `12000,5` or `12000.5`, not `12.000,5`)"
                } else if original.contains(',') {
                    "a finite number (a comma under comma separators is a decimal mark only where its row shows it is one, as `0,05` or `12,5` do: `1,234` may be a thousands separator; write `1234` or `1.234`)"
                } else {
                    "a finite number"
                };
                ParseError::new(line_no, name, found, expected)
            })? * header.to_m[k];
            let checked = if k == 0 {
                check_distance(v)
            } else {
                check_elevation(v)
            };
            row[k] = checked.map_err(|e| ParseError::new(line_no, name, Some(field), e))?;
        }
        let dfield = fields[header
            .order
            .iter()
            .position(|c| *c == Col::Profile(0))
            .unwrap_or(0)];

        let d = row[0];
        let k = distance.len();
        unit = unit.min(last_digit_unit(dfield) * header.to_m[0]);
        if let Some(&prev) = distance.last() {
            if d <= prev {
                // Falling from the first rows on: a survey of the other direction,
                // whose chainage counts down as the profiler drives. Its rows are
                // in the order driven; reversing them would drive the road
                // backwards with the wheel paths swapped, so it is not guessed.
                let counting_down = if distance.len() == 1 && d < prev {
                    " (the chainage falls from the first rows on: a survey in the direction of falling chainage; replace it by the distance driven, `first chainage − chainage`)"
                } else if d == prev {
                    " (two rows at the same distance: is the distance printed to fewer decimals than its spacing needs? write it with more, or as metres)"
                } else {
                    ""
                };
                return Err(ParseError::new(
                    line_no,
                    &header.names[header.distance_col],
                    Some(dfield),
                    format!(
                        "a distance greater than the previous row's {prev_text} (distances must strictly increase){counting_down}"
                    ),
                ));
            }
            // Steps of a grid printed to a resolution u differ by at most one u.
            if k == 1 {
                first_step = d - prev;
            } else if ((d - prev) - first_step).abs()
                > spacing_tol(first_step) + unit.min(MAX_RESOLUTION_OF_DX * first_step)
            {
                return Err(ParseError::new(
                    line_no,
                    &header.names[header.distance_col],
                    Some(dfield),
                    format!(
                        "{} (evenly spaced distances, {} m apart as in the first two rows)",
                        as_printed((prev + first_step) / header.to_m[0], dfield),
                        fmt_f64(first_step)
                    ),
                ));
            }
        }
        distance.push(d);
        prev_text.clear();
        prev_text.push_str(dfield);
        for (c, v) in values.iter_mut().zip(&row[1..]) {
            c.push(*v);
        }
        for (c, v) in geo_values.iter_mut().zip(&geo_row) {
            c.push(*v);
        }
    }

    let Some(header) = columns else {
        return Err(first_error.unwrap_or_else(|| {
            ParseError::new(last_line.max(1), "header", None, EXPECTED_HEADER)
        }));
    };
    let n = distance.len();
    if n < 2 {
        let found = if n == 0 { "no data row" } else { "1 data row" };
        return Err(ParseError::new(
            last_line.max(header_line),
            "rows",
            Some(found),
            "at least 2 data rows after the header",
        ));
    }
    // `+ 0.0` turns a `-0` start into 0, which is what the writer prints.
    let start = distance[0] + 0.0;
    let mean_dx = (distance[n - 1] - start) / (n - 1) as f64;
    // Each distance is within u/2 of the true grid, so the true spacing is
    // within u/(n − 1) of the mean spacing.
    let u = unit.min(MAX_RESOLUTION_OF_DX * mean_dx);
    let dx_halfwidth = u / (n - 1) as f64;
    let dx = match recorded_dx {
        Some((rec, line_no, raw)) => {
            if (rec - mean_dx).abs() > spacing_tol(mean_dx) + dx_halfwidth {
                return Err(ParseError::new(
                    line_no,
                    "dx_m",
                    Some(&raw),
                    format!("the mean spacing of the distances, {} m", fmt_f64(mean_dx)),
                ));
            }
            rec
        }
        None => nominal_spacing(mean_dx, dx_halfwidth),
    };
    check_grid(text, &distance, start, dx, mean_dx, u)?;

    let chosen = channels::choose(&header.infos, choice, header_line)?;
    let names: &[&str] = if chosen.channels.len() == 2 {
        &DUAL_TRACKS
    } else {
        &[SINGLE_TRACK]
    };
    let tracks: Vec<Vec<f64>> = if chosen.channels.len() == values.len()
        && chosen.channels.iter().enumerate().all(|(i, &c)| c == i)
    {
        values
    } else {
        chosen.channels.iter().map(|&c| values[c].clone()).collect()
    };
    let tracks = names
        .iter()
        .zip(tracks)
        .map(|(name, elevation_m)| Track {
            name: name.to_string(),
            elevation_m,
        })
        .collect();
    let mut profile = Profile::new(start, dx, tracks)
        .map_err(|e| ParseError::new(header_line, "profile", None, e.to_string()))?;
    profile.section_m = section;
    profile.title = title;
    let geometry = if header.geo.is_empty() {
        None
    } else {
        let at: Vec<f64> = (0..n).map(|i| profile.distance_m(i)).collect();
        let cols: Vec<GeoCol> = header.geo.iter().map(|f| f.col).collect();
        Some(crate::geometry::build(at, &cols, geo_values, header_line)?)
    };
    // Coordinates alone are a map, not a geometry (no crossfall was given).
    let (geometry, map) = if header.map {
        (None, geometry)
    } else {
        (geometry, None)
    };
    Ok(super::RoadRead {
        profile,
        geometry,
        notes: preamble_note(&preamble, header_line)
            .into_iter()
            .chain(units_line.map(|l| format!("units from line {l}, under the header")))
            .chain(ignored_note(&header.ignored))
            .chain(header.map.then(|| {
                "latitude and longitude without a crossfall column: coordinates for maps only (a network's GeoJSON), no geometry; the crossfall comes from --crossfall, --geometry or the network file".to_string()
            }))
            .chain(chosen.notes)
            .collect(),
        map,
    })
}

/// Check that the distances are the grid `start + i·dx`: within the spacing
/// tolerance, or — distances printed to a resolution `u` — within `u/2` of
/// some evenly spaced grid (the narrowest strip `d_i − i·δ` over the spacings
/// δ the mean allows is narrower than `u`).
fn check_grid(
    text: &str,
    distance: &[f64],
    start: f64,
    dx: f64,
    mean_dx: f64,
    u: f64,
) -> Result<(), ParseError> {
    let tol = spacing_tol(dx);
    let deviation = |i: usize| (distance[i] - (start + i as f64 * dx)).abs();
    if (0..distance.len()).all(|i| deviation(i) <= tol) {
        return Ok(());
    }
    let n = distance.len();
    let mut best_delta = dx;
    if u > tol {
        let width = |delta: f64| {
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            // Relative to the first row, so the float noise scales with the
            // profile's length, not with its chainage.
            for (i, &d) in distance.iter().enumerate() {
                let r = (d - distance[0]) - i as f64 * delta;
                lo = lo.min(r);
                hi = hi.max(r);
            }
            hi - lo
        };
        // The strip width is convex in δ: golden-section search over the
        // spacings the end rows allow.
        let h = u / (n - 1) as f64;
        let (mut a, mut b) = (mean_dx - h, mean_dx + h);
        let g = (5f64.sqrt() - 1.0) / 2.0;
        let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
        let (mut fc, mut fd) = (width(c), width(d));
        for _ in 0..60 {
            if fc <= fd {
                b = d;
                d = c;
                fd = fc;
                c = b - g * (b - a);
                fc = width(c);
            } else {
                a = c;
                c = d;
                fc = fd;
                d = a + g * (b - a);
                fd = width(d);
            }
        }
        // Float slack of the residuals (a few ulps of the profile's length).
        let slack = 8.0 * f64::EPSILON * (distance[n - 1] - distance[0]);
        if fc.min(fd) < u * (1.0 - STRIP_MARGIN) + slack {
            return Ok(());
        }
        best_delta = if fc <= fd { c } else { d };
    }
    // Name the row farthest from the best evenly spaced fit: residuals against
    // the best spacing, less their median (robust to the bad rows themselves).
    let residual = |i: usize| (distance[i] - distance[0]) - i as f64 * best_delta;
    let mut sorted: Vec<f64> = (0..n).map(residual).collect();
    let mid = n / 2;
    let (_, median, _) = sorted.select_nth_unstable_by(mid, f64::total_cmp);
    let median = *median;
    let worst = (0..n)
        .max_by(|&i, &j| {
            (residual(i) - median)
                .abs()
                .total_cmp(&(residual(j) - median).abs())
        })
        .unwrap_or(0);
    let (line_no, raw) = data_row(text, worst);
    Err(ParseError::new(
        line_no,
        "distance_m",
        Some(&raw),
        format!(
            "{} (evenly spaced distances: start + i·dx with dx = {} m{})",
            fmt_f64(start + worst as f64 * dx),
            fmt_f64(dx),
            if u > tol {
                format!(", each within half a printed digit, {} m", fmt_f64(u / 2.0))
            } else {
                String::new()
            }
        ),
    ))
}

/// Line number and distance text of data row `k` (0-based) of a text that
/// parsed up to its last row.
fn data_row(text: &str, k: usize) -> (usize, String) {
    let mut header_seen = false;
    let mut row = 0;
    for (idx, raw) in super::lines_of(text).enumerate() {
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        if !header_seen {
            header_seen = true;
            continue;
        }
        if row == k {
            let d = split_at(line, delimiter_of(line))
                .next()
                .map_or("", unquote);
            return (idx + 1, d.to_string());
        }
        row += 1;
    }
    (1, String::new())
}

/// Names a distance column may have (before its unit), case-insensitively.
pub(crate) const DISTANCE_NAMES: [&str; 8] = [
    "distance", "dist", "chainage", "station", "sta", "position", "x", "s",
];

/// Why a column without a length unit is not an elevation, if it says so: a
/// unit that is not a length (`speed (km/h)`, `time_s`, `grade [%]`) or a name
/// survey programs use for what they record beside the profile (`event`,
/// `gps_time`, `speed`). `None` for a name that says neither (refused: it
/// might be an elevation), or one a misspelling away from a geometry column
/// (`crosfall (%)` must not be dropped as a mere percentage).
fn auxiliary(name: &str) -> Option<String> {
    let lower = name.trim().to_lowercase();
    let bracketed = [('(', ')'), ('[', ']')]
        .into_iter()
        .find_map(|(open, close)| {
            let body = lower.strip_suffix(close)?;
            let k = body.rfind(open)?;
            Some((
                body[..k].trim().to_string(),
                body[k + 1..].trim().to_string(),
            ))
        });
    let suffixed = || {
        let k = lower.rfind(['_', ' '])?;
        (k > 0).then(|| (lower[..k].trim().to_string(), lower[k + 1..].to_string()))
    };
    const NOT_LENGTHS: [&str; 34] = [
        "km/h", "kmh", "kph", "mph", "m/s", "mps", "ft/s", "s", "sec", "secs", "seconds", "ms",
        "h", "hr", "min", "utc", "deg", "°", "degrees", "rad", "%", "pct", "percent", "hz", "g",
        "m/s2", "m/s^2", "°c", "degc", "c", "°f", "m/km", "mm/m", "in/mi",
    ];
    const NAMES: [&str; 29] = [
        "time",
        "timestamp",
        "date",
        "datetime",
        "event",
        "events",
        "comment",
        "comments",
        "note",
        "notes",
        "flag",
        "flags",
        "marker",
        "markers",
        "gps",
        "gpstime",
        "utc",
        "speed",
        "velocity",
        "heading",
        "bearing",
        "grade",
        "lane",
        "id",
        "index",
        "sample",
        "record",
        "count",
        "no",
    ];
    let by_unit = bracketed.or_else(suffixed).filter(|(base, unit)| {
        !base.is_empty() && NOT_LENGTHS.contains(&unit.as_str()) && !near_geometry(base)
    });
    if let Some((_, unit)) = by_unit {
        return Some(format!("its unit {unit} is not a length"));
    }
    (NAMES.contains(&name_key(&lower).as_str()) && !near_geometry(&lower))
        .then(|| "not an elevation channel".to_string())
}

/// Why a column of a geometry CSV that is not a geometry column is not read:
/// [`auxiliary`], or any column with a length unit (an elevation, an offset)
/// whose name is not a misspelling away from a geometry column's.
pub(crate) fn not_geometry(name: &str) -> Option<String> {
    if let Some(why) = auxiliary(name) {
        return Some(why);
    }
    let (base, unit) = split_unit(name, true);
    (unit.is_some() && !base.is_empty() && !near_geometry(&base))
        .then(|| "not a geometry column".to_string())
}

/// Whether a column's name starts within two edits of a geometry column's
/// (`crosfall`, `radious (m)`, `curvture_1_per_m`): such a column is refused
/// rather than skipped, as dropping it would drop a curve. (Latitude and
/// longitude need no such check: one without the other is refused.)
fn near_geometry(base: &str) -> bool {
    let k: Vec<char> = name_key(base).chars().collect();
    [
        "crossfall",
        "crossslope",
        "superelevation",
        "curvature",
        "radius",
    ]
    .iter()
    .any(|g| {
        let n = g.len();
        (n - 2..=n + 2).any(|l| {
            l <= k.len() && {
                let head: String = k[..l].iter().collect();
                crate::text::levenshtein(&head, g) <= 2
            }
        })
    })
}

/// A column name as names are compared: lower case, without spaces, `_`, `-`
/// and `.` (`Cross Slope`, `cross_slope` and `cross-slope` are one name).
pub(crate) fn name_key(name: &str) -> String {
    name.to_lowercase()
        .chars()
        .filter(|c| !matches!(c, ' ' | '_' | '-' | '.'))
        .collect()
}

/// The note naming the columns not read, if any.
pub(crate) fn ignored_note(ignored: &[String]) -> Option<String> {
    (!ignored.is_empty()).then(|| format!("columns not read: {}", ignored.join(", ")))
}

/// A column name's unit: `name_m`, `name (mm)`, `name [ft]`, `name in`; the
/// name without it and metres per unit (`None` when the name states no unit).
/// Distance units also allow km and mi.
pub(crate) fn split_unit(name: &str, distance: bool) -> (String, Option<f64>) {
    let n = name.trim();
    let lower = n.to_ascii_lowercase();
    let factor = |u: &str| -> Option<f64> {
        match u.trim() {
            "m" | "metre" | "metres" | "meter" | "meters" => Some(1.0),
            "mm" => Some(1e-3),
            "cm" => Some(1e-2),
            "um" | "µm" | "μm" | "micron" | "microns" => Some(1e-6),
            "in" | "inch" | "inches" => Some(0.0254),
            "ft" | "feet" | "foot" => Some(0.3048),
            "km" if distance => Some(1e3),
            "mi" if distance => Some(1609.344),
            _ => None,
        }
    };
    // `(unit)` or `[unit]` at the end.
    for (open, close) in [('(', ')'), ('[', ']')] {
        if let Some(body) = lower.strip_suffix(close)
            && let Some(k) = body.rfind(open)
            && let Some(f) = factor(&body[k + 1..])
        {
            return (n[..k].trim().to_string(), Some(f));
        }
    }
    // `_unit`, `-unit` or ` unit` at the end (the name before it non-empty).
    if let Some(k) = lower.rfind(['_', '-', ' '])
        && k > 0
        && let Some(f) = factor(&lower[k + 1..])
    {
        return (n[..k].trim().to_string(), Some(f));
    }
    (n.to_string(), None)
}

/// Units that are not lengths a units row may hold (a length is any unit
/// [`split_unit`] reads).
const OTHER_UNITS: [&str; 23] = [
    "%", "pct", "percent", "m/m", "deg", "°", "degrees", "rad", "1/m", "1/km", "m^-1", "km/h",
    "kph", "mph", "m/s", "s", "sec", "h", "-", "n/a", "g", "m/s2", "m/s^2",
];

/// A row of units under a header (`m,mm,mm`, `[m];[mm];[mm]`): every field a
/// unit or empty, at least one a length. The units, in file order, without
/// their brackets.
pub(crate) fn units_row(line: &str, delim: Delim) -> Option<Vec<String>> {
    let mut length = false;
    let mut units = Vec::new();
    for f in split_at(line, delim).map(unquote) {
        let u = f
            .trim_start_matches(['(', '['])
            .trim_end_matches([')', ']'])
            .trim();
        let lower = u.to_ascii_lowercase();
        if split_unit(&format!("x ({lower})"), true).1.is_some() {
            length = true;
        } else if !(lower.is_empty() || OTHER_UNITS.contains(&lower.as_str())) {
            return None;
        }
        units.push(u.to_string());
    }
    while units.last().is_some_and(String::is_empty) {
        units.pop();
    }
    length.then_some(units)
}

/// The header `names` with each column's unit from a units row appended
/// (`Left` and `mm`: `Left (mm)`); `None` if the counts differ.
pub(crate) fn with_units(names: &str, units: &[String]) -> Option<String> {
    let delim = delimiter_of(names);
    let mut fields: Vec<&str> = split_at(names, delim).map(unquote).collect();
    while fields.len() > units.len() && fields.last().is_some_and(|n| n.is_empty()) {
        fields.pop();
    }
    if fields.len() != units.len() {
        return None;
    }
    let named: Vec<String> = fields
        .iter()
        .zip(units)
        .map(|(n, u)| {
            if u.is_empty() || split_unit(n, true).1.is_some() {
                n.to_string()
            } else {
                format!("{n} ({u})")
            }
        })
        .collect();
    Some(named.join(&delim.char().to_string()))
}

/// A units row under a header that has its units: each length unit must be the
/// header's own for that column.
fn check_units_row(header: &Columns, units: &[String], line_no: usize) -> Result<(), ParseError> {
    for ((name, col), unit) in header.names.iter().zip(&header.order).zip(units) {
        let Col::Profile(k) = *col else { continue };
        let Some(f) = split_unit(&format!("x ({unit})"), k == 0).1 else {
            continue;
        };
        if f != header.to_m[k] {
            return Err(ParseError::new(
                line_no,
                name,
                Some(unit),
                format!(
                    "the unit the header gives this column ({} m per unit), or none",
                    fmt_f64(header.to_m[k])
                ),
            ));
        }
    }
    Ok(())
}

/// The header: a distance column first, then the elevation channels (one or
/// more, any names, each with its unit in its name), optionally followed by
/// geometry columns.
fn parse_header(line: &str, line_no: usize) -> Result<Columns, ParseError> {
    let bad =
        |found: &str, expected: String| ParseError::new(line_no, "header", Some(found), expected);
    let delim = delimiter_of(line);
    let mut all: Vec<&str> = split_at(line, delim).map(unquote).collect();
    // Empty columns at the end (a spreadsheet's trailing separators) are none.
    while all.len() > 1 && all.last().is_some_and(|n| n.is_empty()) {
        all.pop();
    }
    if all.len() > MAX_COLUMNS {
        return Err(bad(
            &format!("{} columns", all.len()),
            format!("at most {MAX_COLUMNS} columns"),
        ));
    }
    // Columns some programs put before the distance (a time, a sample index) are
    // not read, like those after it.
    let lead = all
        .iter()
        .take_while(|n| {
            let (base, unit) = split_unit(n, true);
            let distance =
                unit.is_some() && DISTANCE_NAMES.iter().any(|d| d.eq_ignore_ascii_case(&base));
            !distance && auxiliary(n).is_some()
        })
        .count()
        .min(all.len().saturating_sub(1));
    if all.len() < lead + 2 {
        return Err(bad(line, EXPECTED_HEADER.into()));
    }
    let is_distance = |n: &str| {
        let base = split_unit(n, true).0;
        DISTANCE_NAMES.iter().any(|d| d.eq_ignore_ascii_case(&base))
    };
    // The distance first (after any time or index columns), as most programs
    // write it; else the one column a distance name calls so, wherever it is
    // (`Left Elev (mm),Chainage (m),Right Elev (mm)`).
    let di = if is_distance(all[lead]) {
        lead
    } else {
        let named: Vec<usize> = (lead..all.len()).filter(|&i| is_distance(all[i])).collect();
        match named[..] {
            [i] => i,
            _ => {
                return Err(bad(
                    all[lead],
                    format!(
                        "a distance column first, after any time or index columns, or one column named as a distance anywhere ({EXPECTED_HEADER})"
                    ),
                ));
            }
        }
    };
    let first = all[di];
    let dunit = split_unit(first, true).1;
    let Some(dunit) = dunit else {
        return Err(bad(
            first,
            "the distance column's unit in its name: `distance_m`, `chainage (m)`, `station_ft`, `distance [km]` (m, km, ft, in, mi), or in a row of units under the header (`m,mm,mm`): a distance without one would be a guess".into(),
        ));
    };
    let mut to_m = vec![dunit];
    let mut infos = Vec::with_capacity(all.len());
    let mut geo = Vec::new();
    let mut ignored: Vec<String> = all[..lead]
        .iter()
        .map(|e| format!("`{e}` ({})", auxiliary(e).unwrap_or_default()))
        .collect();
    let mut order = vec![Col::Ignored; lead];
    for (i, e) in all.iter().enumerate().skip(lead) {
        if i == di {
            order.push(Col::Profile(0));
            continue;
        }
        // Another distance (a chainage beside the distance driven) is no
        // elevation, whatever its unit.
        if is_distance(e) {
            order.push(Col::Ignored);
            ignored.push(format!("`{e}` (a second distance)"));
            continue;
        }
        // A geometry column (`crossfall_pct`, `Radius (m)`), else an elevation
        // (a length unit in its name), else one another program records beside
        // them (a speed, a time): not read, and said so.
        if let Some(f) = GeoCol::from_header(e).map_err(|expected| bad(e, expected))? {
            order.push(Col::Geo(geo.len()));
            geo.push(f);
            continue;
        }
        let (base, unit) = split_unit(e, false);
        let Some(unit) = unit else {
            if let Some(why) = auxiliary(e) {
                order.push(Col::Ignored);
                ignored.push(format!("`{e}` ({why})"));
                continue;
            }
            return Err(bad(
                e,
                "an elevation column with its unit in its name: `left_m`, `right (mm)`, `lwp_in`, `elevation [ft]` (m, mm, cm, in, ft), or in a row of units under the header: an elevation without one would be a guess; a column that is not an elevation says what it is by its unit or name (`speed (km/h)`, `time_s`, `event`) and is not read".into(),
            ));
        };
        order.push(Col::Profile(infos.len() + 1));
        to_m.push(unit);
        let mut names = vec![e.to_string()];
        if !base.is_empty() && !base.eq_ignore_ascii_case(e) {
            names.push(base);
        }
        infos.push(ChannelInfo { names });
    }
    if infos.is_empty() {
        return Err(bad(
            line,
            format!("at least one elevation column ({EXPECTED_HEADER})"),
        ));
    }
    let cols: Vec<GeoCol> = geo.iter().map(|f| f.col).collect();
    check_columns(&cols, line_no, line)?;
    let mut map = false;
    // Geometry without a crossfall would be a 0 % road nobody asked for: a
    // curve needs its crossfall beside it; coordinates alone are not read.
    if !geo.is_empty() && !cols.contains(&GeoCol::Crossfall) {
        if let Some(c) = cols
            .iter()
            .find(|c| matches!(c, GeoCol::Curvature | GeoCol::Radius))
        {
            return Err(ParseError::new(
                line_no,
                "crossfall_pct",
                None,
                format!(
                    "a crossfall column beside the `{}` column (`crossfall_pct`, `crossfall (%)`): a curve without its crossfall would be a guess; or give the geometry with --geometry",
                    c.name()
                ),
            ));
        }
        // Latitude and longitude alone: where the road lies, for maps only.
        map = true;
    }
    Ok(Columns {
        channels: infos.len(),
        order,
        geo,
        map,
        ignored,
        names: all.iter().map(|n| n.to_string()).collect(),
        to_m,
        infos,
        delim,
        distance_col: di,
    })
}

/// Whether a header line is one a profile can be streamed under: a profile
/// header without geometry columns, its distances in metres (a grid printed in
/// other units is snapped from all its rows at once), comma-separated.
pub(crate) fn streamable_header(line: &str) -> bool {
    parse_header(line, 0)
        .is_ok_and(|c| c.geo.is_empty() && c.to_m[0] == 1.0 && c.delim == Delim(b','))
}

/// `key: value` in a comment, the key matched case-insensitively.
fn comment_key<'a>(comment: &'a str, key: &str) -> Option<&'a str> {
    let (k, v) = comment.split_once(':')?;
    k.trim().eq_ignore_ascii_case(key).then_some(v.trim())
}

fn parse_comment(
    comment: &str,
    line_no: usize,
    title: &mut String,
    section: &mut Option<(f64, f64)>,
    recorded_dx: &mut Option<(f64, usize, String)>,
) -> Result<(), ParseError> {
    if let Some(v) = comment_key(comment, "title") {
        *title = single_line(v);
    } else if let Some(v) = comment_key(comment, "section_m") {
        *section = Some(parse_section(v).ok_or_else(|| {
            ParseError::new(
                line_no,
                "section_m",
                Some(v),
                "two finite distances `FROM TO` in m with FROM < TO",
            )
        })?);
    } else if let Some(v) = comment_key(comment, "dx_m") {
        let dx = parse_finite(v)
            .filter(|d| *d > 0.0)
            .ok_or_else(|| ParseError::new(line_no, "dx_m", Some(v), "a finite spacing > 0 m"))?;
        *recorded_dx = Some((dx, line_no, v.to_string()));
    }
    Ok(())
}

/// `FROM TO` (whitespace, comma or colon separated), finite, FROM < TO.
pub(crate) fn parse_section(v: &str) -> Option<(f64, f64)> {
    let parts: Vec<&str> = v
        .split(|c: char| c.is_whitespace() || c == ',' || c == ':')
        .filter(|s| !s.is_empty())
        .collect();
    let [a, b] = parts.as_slice() else {
        return None;
    };
    let (a, b) = (parse_finite(a)?, parse_finite(b)?);
    (a < b).then_some((a, b))
}

/// The CSV text of a one- or two-track profile, with `notes` as extra
/// `# ` header lines.
pub fn write(profile: &Profile, notes: &[String]) -> Result<String, FileError> {
    let ntracks = profile.tracks.len();
    let header = match ntracks {
        1 => SINGLE.join(","),
        2 => DUAL.join(","),
        _ => {
            return Err(FileError::refused(
                None,
                format!("a profile CSV holds one or two tracks, this profile has {ntracks}"),
            ));
        }
    };
    let n = profile.len();
    let mut out = String::with_capacity(64 * (n + 8));
    out.push_str("# roadwear road profile\n");
    out.push_str(&format!("# title: {}\n", single_line(&profile.title)));
    if let Some((from, to)) = profile.section_m {
        out.push_str(&format!("# section_m: {} {}\n", fmt_f64(from), fmt_f64(to)));
    }
    out.push_str(&format!("# dx_m: {}\n", fmt_f64(profile.dx_m)));
    for note in notes {
        out.push_str(&format!("# {}\n", single_line(note)));
    }
    out.push_str(&header);
    out.push('\n');
    for i in 0..n {
        out.push_str(&fmt_f64(profile.distance_m(i)));
        for t in &profile.tracks {
            out.push(',');
            out.push_str(&fmt_f64(t.elevation_m[i]));
        }
        out.push('\n');
    }
    Ok(out)
}

/// The spacing meant by distances whose mean spacing is `mean_dx`, known to
/// within `halfwidth` (half a printed digit of the end rows over the number of
/// steps): distances written in full precision (`halfwidth` below 10⁻¹²
/// of the spacing) snap to 12 significant digits as before; distances
/// rounded when printed (1-inch data written as 0, 0.025, 0.051, 0.076, …)
/// give the shortest decimal within `halfwidth` of the mean (0.0254), once
/// the rows pin the spacing to 0.1 %; otherwise the mean itself.
fn nominal_spacing(mean_dx: f64, halfwidth: f64) -> f64 {
    if !(mean_dx.is_finite() && mean_dx > 0.0) || halfwidth <= 1e-12 * mean_dx {
        return snap_spacing(mean_dx);
    }
    if halfwidth > 1e-3 * mean_dx {
        return mean_dx;
    }
    let e = mean_dx.log10().floor() as i32;
    for digits in 1..=15 {
        let places = digits - 1 - e;
        let c = if places >= 0 {
            let s = 10f64.powi(places);
            (mean_dx * s).round() / s
        } else {
            let s = 10f64.powi(-places);
            (mean_dx / s).round() * s
        };
        if (c - mean_dx).abs() <= halfwidth {
            return c;
        }
    }
    mean_dx
}

/// The mean spacing of distances printed with a few decimals is a hair off the
/// spacing meant (149.95 m / 2999 = 0.049999999999999996 m): snap it to 12
/// significant digits when that is within round-off, so `start + i·dx` lands on
/// the printed distances and a 3.5 m wheelbase is 70 samples, not 70.000000000000014.
pub(crate) fn snap_spacing(dx: f64) -> f64 {
    if !(dx.is_finite() && dx > 0.0) {
        return dx;
    }
    let scale = 10f64.powi(11 - dx.log10().floor() as i32);
    let snapped = (dx * scale).round() / scale;
    if (snapped - dx).abs() <= 1e-12 * dx {
        snapped
    } else {
        dx
    }
}

#[cfg(test)]
mod unit_tests {
    use super::*;

    #[test]
    fn split_at_is_str_split() {
        for line in ["", ",", "1,2,3", ",1,", "a;b;;c", "x\ty\t", "é,ü,,"] {
            for d in [',', ';', '\t'] {
                let ours: Vec<&str> = split_at(line, Delim(d as u8)).collect();
                let std: Vec<&str> = line.split(d).collect();
                assert_eq!(ours, std, "{line:?} by {d:?}");
            }
        }
    }

    #[test]
    fn quoted_fields_keep_their_separators() {
        // RFC 4180: a separator inside quotes is part of the field.
        let f: Vec<&str> = split_at("\"a, b\",c,\"d\"", Delim(b',')).collect();
        assert_eq!(f, ["\"a, b\"", "c", "\"d\""]);
        assert_eq!(delimiter_of("\"Elev, left\";\"Elev, right\""), Delim(b';'));
        // A quote inside an unquoted field is a character (an inch mark); `""`
        // inside a quoted one is a quote.
        let f: Vec<&str> = split_at("Left 6\" laser,Right 6\" laser", Delim(b',')).collect();
        assert_eq!(f, ["Left 6\" laser", "Right 6\" laser"]);
        assert_eq!(delimiter_of("Left 6\" laser,Right 6\" laser"), Delim(b','));
        let f: Vec<&str> = split_at("\"a \"\"b\"\", c\",d", Delim(b',')).collect();
        assert_eq!(f, ["\"a \"\"b\"\", c\"", "d"]);
        // Names with commas, and quoted decimal commas under comma separators,
        // read as the plain file.
        let plain = parse("distance_m,left_mm,right_mm\n0,1.5,2\n0.05,-2.25,3\n").unwrap();
        for text in [
            "\"Distance (m)\",\"Elevation, Left (mm)\",\"Elevation, Right (mm)\"\n0,1.5,2\n0.05,-2.25,3\n",
            "\"Distance (m)\",\"Left (mm)\",\"Right (mm)\"\n\"0\",\"1,5\",\"2\"\n\"0,05\",\"-2,25\",\"3\"\n",
        ] {
            let p = parse(text).unwrap();
            assert_eq!(
                (p.left(), p.right()),
                (plain.left(), plain.right()),
                "{text}"
            );
            assert_eq!(p.dx_m, plain.dx_m);
        }
        // `"1,234"` alone in its row could be 1234 (a thousands separator): an
        // error, not a guess; beside `"0,05"` it is a decimal comma.
        let e = err("\"Distance (m)\",\"Left (mm)\"\n\"0\",\"1,234\"\n\"1\",\"2,345\"\n");
        assert_eq!((e.line, e.found.as_deref()), (2, Some("1,234")), "{e}");
        assert!(e.to_string().contains("thousands separator"), "{e}");
        let p = parse("\"Distance (m)\",\"Left (mm)\"\n\"0,00\",\"1,234\"\n\"0,05\",\"2,345\"\n")
            .unwrap();
        let want = parse("distance_m,left_mm\n0,1.234\n0.05,2.345\n").unwrap();
        assert_eq!(p.left(), want.left());
    }

    #[test]
    fn micrometres_and_repeated_distances() {
        let p = parse("Distance (m),Left (um),Right (µm)\n0,1500,2000\n0.05,-2250,3000\n").unwrap();
        assert_eq!(p.left(), &[1.5e-3, -2.25e-3]);
        assert_eq!(p.right(), &[2e-3, 3e-3]);
        // A distance printed too coarsely for its spacing repeats: said so.
        let e = err("distance_m,left_m,right_m\n0.0,1,2\n0.1,1,2\n0.1,1,2\n");
        assert_eq!(e.line, 4);
        assert!(e.to_string().contains("fewer decimals"), "{e}");
        // Thousands separators: the field as written, and why.
        let e = err("Chainage (m);Left (mm);Right (mm)\n12.000,00;1,5;2\n");
        assert_eq!(e.found.as_deref(), Some("12.000,00"));
        assert!(e.to_string().contains("thousands separators"), "{e}");
    }

    fn err(text: &str) -> ParseError {
        parse(text).expect_err("should fail")
    }

    #[test]
    fn reads_comments_blank_lines_and_whitespace() {
        let p = parse(
            "# made by hand\n\n# title: test road\n  distance_m , left_m,right_m \n# section_m: 0.05 0.1\n0, 1, 2\n\n0.05,3,4\n0.1,5,6\n",
        )
        .unwrap();
        assert_eq!(p.tracks.len(), 2);
        assert_eq!(p.left(), &[1.0, 3.0, 5.0]);
        assert_eq!(p.right(), &[2.0, 4.0, 6.0]);
        assert_eq!(p.dx_m, 0.05);
        assert_eq!(p.section_m, Some((0.05, 0.1)));
        assert_eq!(p.title, "test road");
        let p = parse("distance_m,elevation_m\r\n10,1\r\n10.5,2\r\n").unwrap();
        assert_eq!(p.tracks.len(), 1);
        assert_eq!(p.start_m, 10.0);
        assert_eq!(p.dx_m, 0.5);
    }

    #[test]
    fn units_in_names_are_read_in_metres() {
        assert_eq!(split_unit("left_m", false), ("left".into(), Some(1.0)));
        assert_eq!(
            split_unit("Left Elevation (mm)", false),
            ("Left Elevation".into(), Some(1e-3))
        );
        assert_eq!(split_unit("LWP [in]", false), ("LWP".into(), Some(0.0254)));
        assert_eq!(
            split_unit("Station-ft", true),
            ("Station".into(), Some(0.3048))
        );
        assert_eq!(
            split_unit("chainage km", true),
            ("chainage".into(), Some(1000.0))
        );
        // A kilometre is no elevation unit; no unit, no factor; `m` alone is a name.
        assert_eq!(split_unit("left_km", false).1, None);
        assert_eq!(split_unit("left", false), ("left".into(), None));
        assert_eq!(split_unit("m", false), ("m".into(), None));
        // Millimetres and feet: the metre file's numbers.
        let m = parse(
            "distance_m,left_m,right_m\n0,0.0012,-0.0034\n0.25,0.0015,-0.0031\n0.5,0.0011,-0.003\n",
        )
        .unwrap();
        let mm =
            parse("Chainage (m),Left (mm),Right (mm)\n0,1.2,-3.4\n0.25,1.5,-3.1\n0.5,1.1,-3.0\n")
                .unwrap();
        for (a, b) in m
            .left()
            .iter()
            .chain(m.right())
            .zip(mm.left().iter().chain(mm.right()))
        {
            assert!((a - b).abs() < 1e-15, "{a} vs {b}");
        }
        // 0.25 m printed in feet to 4 decimals (0.8202 ft): the grid snaps back to 0.25 m.
        let mut ft = String::from("Station_ft,L_in,R_in\n");
        for i in 0..400 {
            ft.push_str(&format!(
                "{:.4},{:.4},{:.4}\n",
                i as f64 * 0.25 / 0.3048,
                1.0,
                2.0
            ));
        }
        let p = parse(&ft).unwrap();
        assert_eq!(p.dx_m, 0.25);
        assert!((p.left()[0] - 0.0254).abs() < 1e-15 && (p.right()[0] - 0.0508).abs() < 1e-15);
    }

    #[test]
    fn spreadsheet_exports_read_as_the_plain_file() {
        let plain = parse("distance_m,left_m,right_m\n0,1.5,2\n0.1,3,4\n0.2,5,6.25\n").unwrap();
        for text in [
            "distance_m;left_m;right_m\n0;1.5;2\n0.1;3;4\n0.2;5;6.25\n",
            "distance_m\tleft_m\tright_m\n0\t1.5\t2\n0.1\t3\t4\n0.2\t5\t6.25\n",
            "\"distance_m\",\"left_m\",\"right_m\"\n0,1.5,2\n0.1,3,\"4\"\n0.2,5,6.25\n",
            "distance_m,left_m,right_m,,\n0,1.5,2,,\n0.1,3,4,\n0.2,5,6.25\n",
        ] {
            assert_eq!(parse(text).unwrap(), plain, "{text}");
        }
        // Decimal commas under semicolons or tabs (a decimal-comma locale) are
        // decimal marks; under commas a comma is a separator.
        let dot = parse("distance_m,left_m,right_m\n0,1.5,2\n0.1,3,4.25\n").unwrap();
        for text in [
            "distance_m;left_m;right_m\n0;1,5;2\n0,1;3;4,25\n",
            "distance_m\tleft_m\tright_m\n0\t1,5\t2\n0,1\t3\t4,25\n",
        ] {
            assert_eq!(parse(text).unwrap(), dot, "{text}");
        }
        let e = err("distance_m,left_m,right_m\n0,1,5,2\n0.1,3,4\n");
        assert_eq!((e.line, e.field.as_str()), (2, "columns"));
    }

    #[test]
    fn columns_a_survey_records_beside_the_profile_are_noted_not_read() {
        let plain = parse("distance_m,left_m,right_m\n0,1.5,2\n0.1,3,4\n0.2,5,6.25\n").unwrap();
        let text = "Sample,time_s,Distance (m),Left (mm),Speed (km/h),Right (mm),Event\n\
                    1,0,0,1500,80.1,2000,bridge joint\n2,0.0045,0.1,3000,80.2,4000,\n\
                    3,0.009,0.2,5000,80.2,6250,x\n";
        let r = parse_with(text, &ChannelChoice::default()).unwrap();
        assert_eq!(r.profile, plain);
        let note = r.notes.iter().find(|n| n.contains("not read")).unwrap();
        for name in ["`Speed (km/h)`", "`Event`", "`time_s`", "`Sample`"] {
            assert!(note.contains(name), "{note}");
        }
        // A name that says neither what it is nor its unit might be an elevation;
        // one a misspelling away from a geometry column is not dropped either.
        // Coordinates alone give no geometry (no 0 % crossfall unasked): noted.
        let r = parse_road_with(
            "distance_m,left_m,right_m,Lat,Lon\n0,1.5,2,59.3,18.1\n0.1,3,4,59.3,18.1\n0.2,5,6.25,59.3,18.1\n",
            &ChannelChoice::default(),
        )
        .unwrap();
        assert!(r.geometry.is_none() && r.profile == plain);
        let map = r.map.unwrap();
        assert_eq!(map.coordinates_deg.unwrap()[2], (59.3, 18.1));
        assert!(
            r.notes.iter().any(|n| n.contains("maps only")),
            "{:?}",
            r.notes
        );
        // A curve without its crossfall is refused.
        let e = err("distance_m,left_m,right_m,radius_m\n0,1,2,300\n0.1,1,2,300\n");
        assert_eq!((e.line, e.field.as_str()), (1, "crossfall_pct"));
        for (header, found) in [
            ("distance_m,left_m,right", "right"),
            ("distance_m,left_m,right_m,crosfall (%)", "crosfall (%)"),
            ("distance_m,left_m,right_m,crossfall", "crossfall"),
        ] {
            let e = err(&format!("{header}\n0,1,2,3\n0.1,1,2,3\n"));
            assert_eq!(
                (e.line, e.found.as_deref()),
                (1, Some(found)),
                "{header}: {e}"
            );
        }
    }

    #[test]
    fn text_before_the_header_is_skipped_with_a_note() {
        let text = "Exported by SurveyPro 4.2\nDate: 2026-11-03\ndistance_m,left_m,right_m\n0,1,2\n0.1,3,4\n";
        let r = parse_with(text, &ChannelChoice::auto()).unwrap();
        assert_eq!(r.profile.left(), &[1.0, 3.0]);
        assert!(
            r.notes[0].contains("lines 1–2") && r.notes[0].contains("line 3"),
            "{:?}",
            r.notes
        );
        // A bad header followed by data is the header's error, on its line.
        let e = err("distance,left_m,right_m\n0,1,2\n0.1,3,4\n");
        assert_eq!((e.line, e.found.as_deref()), (1, Some("distance")));
        // Text and no header at all: the first line's error.
        assert_eq!(err("title\nmore text\n").line, 1);
    }

    #[test]
    fn wheel_paths_are_chosen_among_named_channels() {
        let text = "dist_m,lwp_m,center_m,rwp_m\n0,1,2,3\n0.1,4,5,6\n";
        let r = parse_with(text, &ChannelChoice::auto()).unwrap();
        assert_eq!(
            (r.profile.left(), r.profile.right()),
            (&[1.0, 4.0][..], &[3.0, 6.0][..])
        );
        assert!(r.notes.iter().any(|n| n.contains("3")), "{:?}", r.notes);
        // Three channels none of which says its side: 1 and 2 (the ERD
        // convention), with a note saying so.
        let r = parse_with(
            "x_m,a_m,b_m,c_m\n0,1,2,3\n0.1,4,5,6\n",
            &ChannelChoice::auto(),
        )
        .unwrap();
        assert_eq!(
            (r.profile.left(), r.profile.right()),
            (&[1.0, 4.0][..], &[2.0, 5.0][..])
        );
        assert!(!r.notes.is_empty());
        // One side named, the other not, among three: refused, not guessed.
        let e = parse("x_m,left_m,b_m,c_m\n0,1,2,3\n0.1,4,5,6\n").expect_err("refused");
        assert_eq!(e.line, 1);
        // No unit on an elevation or the distance: refused, naming the column.
        let e = err("distance_m,left,right_m\n0,1,2\n0.1,3,4\n");
        assert_eq!(
            (e.line, e.field.as_str(), e.found.as_deref()),
            (1, "header", Some("left"))
        );
        let e = err("chainage,left_m,right_m\n0,1,2\n0.1,3,4\n");
        assert_eq!((e.line, e.found.as_deref()), (1, Some("chainage")));
        // A first column that is no distance.
        let e = err("left_m,right_m\n0,1\n0.1,3\n");
        assert_eq!((e.line, e.found.as_deref()), (1, Some("left_m")));
    }

    #[test]
    fn three_decimal_distances_read() {
        let mut s = String::from("distance_m,elevation_m\n");
        for i in 0..5000 {
            s.push_str(&format!("{:.3},0\n", 1234.5 + i as f64 * 0.025));
        }
        let p = parse(&s).unwrap();
        assert!((p.dx_m - 0.025).abs() < 1e-12);
    }

    #[test]
    fn units_from_a_row_under_the_header_and_the_distance_anywhere() {
        let rows = "0,1.2,-3.4\n0.25,1.5,-3.1\n0.5,1.1,-3.0\n";
        let want = parse(&format!("Chainage (m),Left (mm),Right (mm)\n{rows}")).unwrap();
        let read = |text: &str| parse_road_with(text, &ChannelChoice::default());
        let same = |p: &Profile| {
            assert_eq!((p.start_m, p.dx_m), (want.start_m, want.dx_m));
            assert_eq!(p.left(), want.left());
            assert_eq!(p.right(), want.right());
        };
        // Names on one line, their units on the next (loggers, spreadsheets).
        let r = read(&format!("Distance,Left,Right\nm,mm,mm\n{rows}")).unwrap();
        same(&r.profile);
        assert!(
            r.notes.iter().any(|n| n.contains("units from line 2")),
            "{:?}",
            r.notes
        );
        // Bracketed, semicolons and decimal commas, a trailing separator.
        let semi = rows.replace(',', ";").replace('.', ",");
        same(
            &read(&format!("Distance;Left;Right;\n[m];[mm];[mm];\n{semi}"))
                .unwrap()
                .profile,
        );
        // A units row under a header that names them: skipped if it agrees...
        same(
            &read(&format!(
                "Chainage (m),Left (mm),Right (mm)\nm,mm,mm\n{rows}"
            ))
            .unwrap()
            .profile,
        );
        // ...and an error where it does not.
        let e = read(&format!(
            "Chainage (m),Left (mm),Right (mm)\nm,m,mm\n{rows}"
        ))
        .unwrap_err();
        assert_eq!(
            (e.line, e.field.as_str(), e.found.as_deref()),
            (2, "Left (mm)", Some("m"))
        );
        // A row with a word that is no unit is no units row: the header's error.
        let e = read(&format!("Distance,Left,Right\nm,mm,left\n{rows}")).unwrap_err();
        assert_eq!((e.line, e.field.as_str()), (1, "header"));
        // The distance column where another program put it.
        let moved: String = rows
            .lines()
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                format!("{},{},{}\n", f[1], f[0], f[2])
            })
            .collect();
        same(&parse(&format!("Left (mm),Chainage (m),Right (mm)\n{moved}")).unwrap());
        // A chainage beside the distance driven is noted, never an elevation.
        let r = read(&format!(
            "Distance (m),Chainage (m),Left (mm),Right (mm)\n{}",
            rows.lines()
                .map(|l| l.replacen(',', ",7,", 1) + "\n")
                .collect::<String>()
        ))
        .unwrap();
        same(&r.profile);
        assert!(
            r.notes.iter().any(|n| n.contains("a second distance")),
            "{:?}",
            r.notes
        );
        // Two columns named as distances, neither first: which is it?
        let e = read(&format!("Left (mm),Station (m),Chainage (m)\n{rows}")).unwrap_err();
        assert_eq!((e.line, e.field.as_str()), (1, "header"));
        // Errors name the distance column, wherever it is.
        let e = read("Left (mm),Chainage (m),Right (mm)\n1,0,2\n1,0,2\n").unwrap_err();
        assert_eq!((e.line, e.field.as_str()), (3, "Chainage (m)"));
    }

    #[test]
    fn errors_name_line_and_field() {
        let e = err("distance_m,left_m,right_m\n0,1,2\n0.1,NaN,2\n");
        assert_eq!(
            (e.line, e.field.as_str(), e.found.as_deref()),
            (3, "left_m", Some("NaN"))
        );
        let e = err("distance_m,left_m,right_m\n0,1,2\n0.1,1\n");
        assert_eq!((e.line, e.field.as_str(), e.found), (3, "right_m", None));
        let e = err("distance_m,left_m,right_m\n0,1,2\n0.1,1,2,3\n");
        assert_eq!((e.line, e.field.as_str()), (3, "columns"));
        let e = err("distance_m,left_m,right_m\n0,1,2\n0.1,1,\n");
        assert_eq!((e.line, e.field.as_str(), e.found), (3, "right_m", None));
        let e = err("distance_m,left_m,right_m\n0,1,2\n0.1,1,2\n0.3,1,2\n");
        assert_eq!((e.line, e.field.as_str()), (4, "distance_m"));
        let e = err("distance_m,left_m,right_m\n0,1,2\n0.1,1,2\n0.1,1,2\n");
        assert_eq!((e.line, e.field.as_str()), (4, "distance_m"));
        assert!(e.expected.contains("strictly increase"));
        assert!(!e.expected.contains("falling chainage"));
        // A survey of the other direction: said what it is and what to give.
        let e = err("chainage_m,left_m,right_m\n100,1,2\n99.75,1,2\n99.5,1,2\n");
        assert_eq!((e.line, e.field.as_str()), (3, "chainage_m"));
        assert!(e.expected.contains("falling chainage"), "{}", e.expected);
        let e = err("distance,left,right\n0,1,2\n");
        assert_eq!((e.line, e.field.as_str()), (1, "header"));
        let e = err("");
        assert_eq!((e.line, e.field.as_str(), e.found), (1, "header", None));
        let e = err("# only a comment\n\n");
        assert_eq!(e.field, "header");
        let e = err("distance_m,elevation_m\n0,1\n");
        assert_eq!((e.line, e.field.as_str()), (2, "rows"));
        let e = err("distance_m,elevation_m\n0,inf\n1,2\n");
        assert_eq!((e.line, e.field.as_str()), (2, "elevation_m"));
        let e = err("# section_m: 5 1\ndistance_m,elevation_m\n0,1\n1,2\n");
        assert_eq!((e.line, e.field.as_str()), (1, "section_m"));
        let e = err("# dx_m: 0.2\ndistance_m,elevation_m\n0,1\n1,2\n");
        assert_eq!((e.line, e.field.as_str()), (1, "dx_m"));
    }

    #[test]
    fn round_trip_is_bit_exact() {
        let n = 2001;
        let left: Vec<f64> = (0..n)
            .map(|i| (i as f64 * 0.37).sin() * 1e-3 / 3.0)
            .collect();
        let right: Vec<f64> = (0..n)
            .map(|i| (i as f64 * 0.11).cos() * 7e-3 / 7.0)
            .collect();
        for (start, dx) in [(0.0, 0.05), (-3.3, 0.1), (100.0, 0.025), (0.7, 1.0 / 3.0)] {
            let mut p = Profile::new(
                start,
                dx,
                vec![
                    Track {
                        name: "left".into(),
                        elevation_m: left.clone(),
                    },
                    Track {
                        name: "right".into(),
                        elevation_m: right.clone(),
                    },
                ],
            )
            .unwrap();
            p.section_m = Some((start + 10.0 * dx, start + 1000.5 * dx));
            p.title = "round\ntrip".into();
            let text = write(&p, &["generator: test".into()]).unwrap();
            let q = parse(&text).unwrap();
            assert_eq!(q.start_m.to_bits(), p.start_m.to_bits());
            assert_eq!(q.dx_m.to_bits(), p.dx_m.to_bits());
            assert_eq!(q.section_m, p.section_m);
            assert_eq!(q.title, "round trip");
            for (a, b) in q.tracks.iter().zip(&p.tracks) {
                assert!(
                    a.elevation_m
                        .iter()
                        .zip(&b.elevation_m)
                        .all(|(x, y)| x.to_bits() == y.to_bits())
                );
            }
            assert_eq!(write(&q, &["generator: test".into()]).unwrap(), text);
        }
    }
}
