//! Geometry CSV: crossfall and horizontal curvature along the road
//! (MODEL.md 7.2), `--geometry FILE`.
//!
//! ```text
//! # roadwear road geometry
//! distance_m,crossfall_pct,curvature_1_per_m,latitude_deg,longitude_deg
//! 0,2.5,0,59.33,18.06
//! 120,2.5,0.002,59.331,18.062
//! ```
//!
//! - `distance_m` (chainage, m, strictly increasing) first, then
//!   `crossfall_pct` (%, positive when the surface falls to the left, MODEL.md 1),
//!   optionally `curvature_1_per_m` (1/m, positive for a curve to the left) **or**
//!   `radius_m` (m, signed the same way: curvature = 1/radius; an empty cell or
//!   `inf` is a straight, a radius of 0 is an error), optionally the pair
//!   `latitude_deg,longitude_deg` (WGS 84). The columns after `distance_m` may
//!   come in any order; names match case-insensitively.
//! - Other programs' spellings read the same (`GeoCol::from_header`): the
//!   distance as a profile CSV's (`chainage (m)`, `station_ft`), `Crossfall
//!   (%)`, `cross slope [%]`, `superelevation_pct`, `crossfall (m/m)`,
//!   `curvature (1/km)`, `Radius (ft)`, `Lat`, `Lon`. A geometry name without
//!   its unit (`crossfall`: % or m/m?) is refused. Columns that are not
//!   geometry (`Grade (%)`, `Heading (deg)`, `Elevation (m)`) are noted and not
//!   read; one a misspelling away from a geometry name (`radious (m)`) is
//!   refused. Semicolons or tabs may separate the fields, and under them a
//!   comma is the decimal mark.
//! - `#` comment lines and blank lines anywhere; whitespace around fields is
//!   trimmed. A units row directly under the header (`m,%,1/m,deg,deg`, units
//!   optionally in brackets) is checked and skipped, or, under names without
//!   units (`Chainage,Crossfall,Radius`), gives them their units.
//! - At least one data row; values are linearly interpolated between rows and
//!   the end values hold beyond them (`roadwear::road::Geometry`). Crossfall
//!   within ±20 %, curvature within ±0.1 1/m (radius ≥ 10 m).
//!
//! Every error names the line, the field, what was found and what was
//! expected, as the profile readers' do. [`write()`] prints every number in
//! shortest round-trip form (curvature, never radius), so [`parse()`] of its
//! text gives the same geometry bit for bit.

use std::path::Path;

use roadwear::limits::MAX_CROSSFALL_PCT;
use roadwear::road::Geometry;
use roadwear::road::geometry::MAX_ABS_CURVATURE_1_PER_M;

use crate::FileError;
use crate::profile::csv;
use crate::profile::{ParseError, check_distance, fmt_f64, parse_finite};

/// Largest geometry file read, bytes (a geometry point every metre over
/// 10 000 km is about 0.5 GB).
pub const MAX_GEOMETRY_BYTES: u64 = 1 << 30;

const HEADER_EXPECTED: &str = "a header `distance_m,crossfall_pct[,curvature_1_per_m or radius_m][,latitude_deg,longitude_deg]`";

/// A geometry column (of a geometry CSV, or extra columns of a profile CSV).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum GeoCol {
    Crossfall,
    Curvature,
    Radius,
    Latitude,
    Longitude,
}

impl GeoCol {
    pub(crate) const ALL: [GeoCol; 5] = [
        GeoCol::Crossfall,
        GeoCol::Curvature,
        GeoCol::Radius,
        GeoCol::Latitude,
        GeoCol::Longitude,
    ];

    pub(crate) fn name(self) -> &'static str {
        match self {
            GeoCol::Crossfall => "crossfall_pct",
            GeoCol::Curvature => "curvature_1_per_m",
            GeoCol::Radius => "radius_m",
            GeoCol::Latitude => "latitude_deg",
            GeoCol::Longitude => "longitude_deg",
        }
    }

    fn units(self) -> &'static [&'static str] {
        match self {
            GeoCol::Crossfall => &["%", "pct", "percent"],
            GeoCol::Curvature => &["1/m", "m^-1", "m-1", "1/m)"],
            GeoCol::Radius => &["m"],
            GeoCol::Latitude | GeoCol::Longitude => &["deg", "°", "degree", "degrees"],
        }
    }

    /// The column a header name is, with the factor from its unit to the
    /// column's own (%, 1/m, m, degrees): `roadwear`'s own names
    /// (`crossfall_pct`), and the ways other programs spell them, any case
    /// (`Crossfall (%)`, `cross slope [%]`, `superelevation_pct`, `Radius (ft)`,
    /// `curvature_1_per_km`, `Lat`, `Longitude`). `Ok(None)`: not a geometry
    /// name; `Err(expected)`: a geometry name whose unit is missing or is not
    /// one for it (a crossfall without its unit would be a guess: % or m/m).
    pub(crate) fn from_header(name: &str) -> Result<Option<GeoField>, String> {
        let lower = name.trim().to_lowercase();
        let (base, unit) = split_geo_unit(&lower);
        let col = match csv::name_key(&base).as_str() {
            "crossfall" | "crossslope" | "xfall" | "superelevation" | "superelev" => {
                GeoCol::Crossfall
            }
            "curvature" | "curv" | "horizontalcurvature" => GeoCol::Curvature,
            "radius" | "curveradius" | "horizontalradius" | "radiusofcurvature" => GeoCol::Radius,
            "latitude" | "lat" | "gpslat" | "gpslatitude" => GeoCol::Latitude,
            "longitude" | "lon" | "long" | "lng" | "gpslon" | "gpslong" | "gpslongitude"
            | "gpslng" => GeoCol::Longitude,
            _ => return Ok(None),
        };
        let scale = match (col, unit.as_deref()) {
            (GeoCol::Crossfall, Some("%" | "pct" | "percent")) => Some(1.0),
            (GeoCol::Crossfall, Some("m/m")) => Some(100.0),
            (GeoCol::Curvature, Some("1/m" | "1_per_m" | "per_m" | "m^-1" | "m-1" | "/m")) => {
                Some(1.0)
            }
            (GeoCol::Curvature, Some("1/km" | "1_per_km" | "per_km" | "km^-1" | "/km")) => {
                Some(1e-3)
            }
            (GeoCol::Radius, Some("m" | "metre" | "metres" | "meter" | "meters")) => Some(1.0),
            (GeoCol::Radius, Some("ft" | "feet" | "foot")) => Some(0.3048),
            (GeoCol::Radius, Some("km")) => Some(1e3),
            (
                GeoCol::Latitude | GeoCol::Longitude,
                None | Some("deg" | "°" | "degree" | "degrees"),
            ) => Some(1.0),
            _ => None,
        };
        let Some(scale) = scale else {
            let units = match col {
                GeoCol::Crossfall => {
                    "`crossfall_pct`, `crossfall (%)` or `crossfall (m/m)`: a crossfall without its unit would be a guess"
                }
                GeoCol::Curvature => "`curvature_1_per_m`, `curvature (1/m)` or `curvature (1/km)`",
                GeoCol::Radius => "`radius_m`, `radius (m)`, `radius (ft)` or `radius (km)`",
                GeoCol::Latitude | GeoCol::Longitude => {
                    "WGS 84 degrees: `latitude_deg`, `longitude_deg`"
                }
            };
            return Err(format!("a {} column with its unit: {units}", col.what()));
        };
        Ok(Some(GeoField { col, scale }))
    }

    /// What the column holds, in words.
    fn what(self) -> &'static str {
        match self {
            GeoCol::Crossfall => "crossfall",
            GeoCol::Curvature => "curvature",
            GeoCol::Radius => "radius",
            GeoCol::Latitude => "latitude",
            GeoCol::Longitude => "longitude",
        }
    }

    /// The value of a cell, its number times `scale` (its unit's factor,
    /// [`GeoCol::from_header`]): crossfall %, curvature 1/m (a radius cell gives
    /// its curvature), degrees; every error names `line` and the column.
    pub(crate) fn value(self, scale: f64, field: &str, line: usize) -> Result<f64, ParseError> {
        let name = self.name();
        let f = field.trim();
        let found = if f.is_empty() { None } else { Some(f) };
        if self == GeoCol::Radius {
            let lower = f.to_ascii_lowercase();
            let straight = [
                "",
                "inf",
                "+inf",
                "-inf",
                "infinity",
                "+infinity",
                "-infinity",
            ];
            if straight.contains(&lower.as_str()) {
                return Ok(0.0);
            }
            let r = scale
                * parse_finite(f).ok_or_else(|| {
                ParseError::new(
                    line,
                    name,
                    found,
                    "a radius in m (signed, positive to the left), or empty or `inf` for a straight",
                )
            })?;
            let min_r = 1.0 / MAX_ABS_CURVATURE_1_PER_M;
            if r == 0.0 || r.abs() < min_r {
                return Err(ParseError::new(
                    line,
                    name,
                    found,
                    format!(
                        "a radius of at least {} m in magnitude (signed, positive to the left), or empty or `inf` for a straight",
                        fmt_f64(min_r)
                    ),
                ));
            }
            return Ok(1.0 / r);
        }
        let v = scale
            * parse_finite(f)
                .ok_or_else(|| ParseError::new(line, name, found, "a finite number"))?;
        let (bound, what) = match self {
            GeoCol::Crossfall => (
                MAX_CROSSFALL_PCT,
                "a crossfall within ±20 % (positive falling to the left)".to_string(),
            ),
            GeoCol::Curvature => (
                MAX_ABS_CURVATURE_1_PER_M,
                format!(
                    "a curvature within ±{} 1/m (a radius of 10 m or more; positive to the left)",
                    fmt_f64(MAX_ABS_CURVATURE_1_PER_M)
                ),
            ),
            GeoCol::Latitude => (90.0, "a latitude within ±90°".to_string()),
            GeoCol::Longitude => (180.0, "a longitude within ±180°".to_string()),
            GeoCol::Radius => unreachable!("handled above"),
        };
        if v.abs() > bound {
            return Err(ParseError::new(line, name, found, what));
        }
        Ok(v)
    }
}

/// A geometry column as a header names it: which, and the factor from the
/// header's unit to the column's own.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct GeoField {
    pub(crate) col: GeoCol,
    pub(crate) scale: f64,
}

/// A lower-case header name's base and unit: `name (unit)`, `name [unit]`, or a
/// unit after the last `_`, ` ` or `-` when it is one a geometry column takes
/// (`curvature_1_per_m` splits at `_1_per_m`); no unit: the whole name.
fn split_geo_unit(lower: &str) -> (String, Option<String>) {
    for (open, close) in [('(', ')'), ('[', ']')] {
        if let Some(body) = lower.strip_suffix(close)
            && let Some(k) = body.rfind(open)
        {
            return (
                body[..k].trim().to_string(),
                Some(body[k + 1..].trim().to_string()),
            );
        }
    }
    const UNITS: [&str; 20] = [
        "1_per_km", "1_per_m", "per_km", "per_m", "1/km", "1/m", "km^-1", "m^-1", "m-1", "percent",
        "pct", "%", "m/m", "degrees", "degree", "deg", "°", "ft", "km", "m",
    ];
    for unit in UNITS {
        if let Some(base) = lower.strip_suffix(unit)
            && let Some(base) = base.strip_suffix(['_', ' ', '-'])
            && !base.trim().is_empty()
        {
            return (base.trim().to_string(), Some(unit.to_string()));
        }
    }
    (lower.trim().to_string(), None)
}

/// Check a set of geometry columns: no duplicates, not both curvature and
/// radius, latitude and longitude together; `header` is the header line's
/// text for the error.
pub(crate) fn check_columns(cols: &[GeoCol], line: usize, header: &str) -> Result<(), ParseError> {
    for (i, c) in cols.iter().enumerate() {
        if cols[..i].contains(c) {
            return Err(ParseError::new(
                line,
                c.name(),
                Some(header),
                format!("the column `{}` once", c.name()),
            ));
        }
    }
    if cols.contains(&GeoCol::Curvature) && cols.contains(&GeoCol::Radius) {
        return Err(ParseError::new(
            line,
            "radius_m",
            Some(header),
            "either `curvature_1_per_m` or `radius_m`, not both",
        ));
    }
    let lat = cols.contains(&GeoCol::Latitude);
    let lon = cols.contains(&GeoCol::Longitude);
    if lat != lon {
        let missing = if lat { "longitude_deg" } else { "latitude_deg" };
        return Err(ParseError::new(
            line,
            missing,
            None,
            "both `latitude_deg` and `longitude_deg` columns, or neither",
        ));
    }
    Ok(())
}

/// A geometry from parsed columns (`values[k]` for `cols[k]`) at `distance_m`;
/// no crossfall column: 0 %, no curvature or radius column: straight.
pub(crate) fn build(
    distance_m: Vec<f64>,
    cols: &[GeoCol],
    mut values: Vec<Vec<f64>>,
    line: usize,
) -> Result<Geometry, ParseError> {
    let n = distance_m.len();
    let mut take = |c: GeoCol| {
        cols.iter()
            .position(|&k| k == c)
            .map(|k| std::mem::take(&mut values[k]))
    };
    let crossfall = take(GeoCol::Crossfall).unwrap_or_else(|| vec![0.0; n]);
    let curvature = take(GeoCol::Curvature)
        .or_else(|| take(GeoCol::Radius))
        .unwrap_or_else(|| vec![0.0; n]);
    let coordinates = match (take(GeoCol::Latitude), take(GeoCol::Longitude)) {
        (Some(lat), Some(lon)) => Some(lat.into_iter().zip(lon).collect()),
        _ => None,
    };
    Geometry::new(distance_m, crossfall, curvature, coordinates)
        .map_err(|e| ParseError::new(line, "geometry", None, e.to_string()))
}

/// Whether `field` is the unit `want` (or one of its spellings), optionally
/// in brackets or parentheses.
fn is_unit(field: &str, wants: &[&str]) -> bool {
    let f = field
        .trim()
        .trim_start_matches(['[', '('])
        .trim_end_matches([']', ')'])
        .trim();
    wants.iter().any(|w| f.eq_ignore_ascii_case(w))
}

/// Parse a geometry CSV text (see the module docs).
pub fn parse(text: &str) -> Result<Geometry, ParseError> {
    parse_noted(text).map(|(g, _)| g)
}

/// [`parse()`], with the notes on what was not read (columns that are not
/// geometry: a grade, a heading).
pub fn parse_noted(text: &str) -> Result<(Geometry, Vec<String>), ParseError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut header: Option<Header> = None;
    let mut units_checked = false;
    let mut distance: Vec<f64> = Vec::new();
    let mut values: Vec<Vec<f64>> = Vec::new();
    let mut prev_text = String::new();
    let mut last_line = 0;
    let mut decimal_buf = String::new();
    // A header refused for want of units, kept a line: its units may follow
    // (`Chainage,Crossfall,Radius` then `m,%,m`).
    let mut pending: Option<(usize, String, ParseError)> = None;
    let mut notes = Vec::new();
    for (idx, raw) in text.lines().enumerate() {
        let no = idx + 1;
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        last_line = no;
        if let Some((at, names, e)) = pending.take() {
            let delim = csv::delimiter_of(&names);
            let named = csv::units_row(line, delim).and_then(|u| csv::with_units(&names, &u));
            let Some(named) = named else { return Err(e) };
            let fields: Vec<&str> = csv::split_at(&named, delim).map(csv::unquote).collect();
            let h = parse_header(&fields, at, &named, delim).map_err(|_| e)?;
            values = vec![Vec::new(); h.cols.len()];
            header = Some(h);
            units_checked = true;
            notes.push(format!("units from line {no}, under the header"));
            continue;
        }
        let delim = header
            .as_ref()
            .map_or_else(|| csv::delimiter_of(line), |h| h.delim);
        let line = if header.is_some() {
            csv::decimal_points(line, delim, &mut decimal_buf)
        } else {
            line
        };
        let mut fields: Vec<&str> = csv::split_at(line, delim).map(csv::unquote).collect();
        let Some(Header {
            cols,
            scales,
            to_m,
            read,
            names,
            ..
        }) = &header
        else {
            // Empty fields at the end of the header (a spreadsheet's trailing
            // separators) are no columns.
            while fields.len() > 1 && fields.last().is_some_and(|f| f.is_empty()) {
                fields.pop();
            }
            let h = match parse_header(&fields, no, line, delim) {
                Ok(h) => h,
                Err(e) => {
                    pending = Some((no, line.to_string(), e));
                    continue;
                }
            };
            values = vec![Vec::new(); h.cols.len()];
            header = Some(h);
            continue;
        };
        // Empty fields past the header's columns (trailing separators) are none.
        let width = names.len();
        while fields.len() > width && fields.last().is_some_and(|f| f.is_empty()) {
            fields.pop();
        }
        if fields.len() != width {
            let all = names.join(",");
            if fields.len() < width {
                return Err(ParseError::new(
                    no,
                    &names[fields.len()],
                    None,
                    format!("a value in each of the {width} columns `{all}`"),
                ));
            }
            return Err(ParseError::new(
                no,
                "columns",
                Some(&format!("{} values", fields.len())),
                format!("{width} columns `{all}` as in the header"),
            ));
        }
        // The distance, then the geometry columns (the others are not read).
        if read.len() + 1 != width {
            let row: Vec<&str> = std::iter::once(fields[0])
                .chain(read.iter().map(|&at| fields[at]))
                .collect();
            fields.clear();
            fields.extend(row);
        }
        // A units row right under the header (of a header without units).
        if !units_checked && distance.is_empty() && parse_finite(fields[0]).is_none() {
            units_checked = true;
            if is_unit(fields[0], &["m"]) && *to_m == 1.0 && scales.iter().all(|&k| k == 1.0) {
                for (f, c) in fields[1..].iter().zip(cols.iter()) {
                    if !is_unit(f, c.units()) {
                        return Err(ParseError::new(
                            no,
                            c.name(),
                            Some(f),
                            format!("the unit `{}` in the units row", c.units()[0]),
                        ));
                    }
                }
                continue;
            }
        }
        units_checked = true;
        // Errors name the file's own columns (`Chainage (m)`, `Radius (ft)`).
        let dname = &names[0];
        let d = to_m
            * parse_finite(fields[0]).ok_or_else(|| {
                let found = (!fields[0].is_empty()).then_some(fields[0]);
                ParseError::new(no, dname, found, "a finite chainage")
            })?;
        let d = check_distance(d).map_err(|e| ParseError::new(no, dname, Some(fields[0]), e))?;
        if let Some(&prev) = distance.last()
            && d <= prev
        {
            return Err(ParseError::new(
                no,
                dname,
                Some(fields[0]),
                format!(
                    "a chainage greater than the previous row's {prev_text} (chainages must strictly increase)"
                ),
            ));
        }
        for (k, c) in cols.iter().enumerate() {
            let v = c.value(scales[k], fields[k + 1], no).map_err(|mut e| {
                e.field.clone_from(&names[read[k]]);
                e
            })?;
            values[k].push(v);
        }
        distance.push(d);
        prev_text.clear();
        prev_text.push_str(fields[0]);
    }
    if let Some((_, _, e)) = pending {
        return Err(e);
    }
    let Some(Header {
        cols,
        line: header_line,
        ignored,
        ..
    }) = header
    else {
        return Err(ParseError::new(
            last_line.max(1),
            "header",
            None,
            HEADER_EXPECTED,
        ));
    };
    if distance.is_empty() {
        return Err(ParseError::new(
            last_line.max(header_line),
            "rows",
            Some("no data row"),
            "at least 1 data row after the header",
        ));
    }
    notes.extend(csv::ignored_note(&ignored));
    let geometry = build(distance, &cols, values, header_line)?;
    notes.extend(doubtful(&geometry));
    Ok((geometry, notes))
}

/// Notes on a geometry that reads but may not mean what its file meant: one row
/// (a constant, wherever its chainage is), or crossfalls so small they look like
/// fractions under a % label.
fn doubtful(g: &Geometry) -> Vec<String> {
    let mut notes = Vec::new();
    if let [d] = g.distance_m[..] {
        notes.push(format!(
            "one data row (at {} m): its crossfall and curvature hold along the whole road",
            fmt_f64(d)
        ));
    }
    let largest = g.crossfall_pct.iter().fold(0.0f64, |m, c| m.max(c.abs()));
    if largest > 0.0 && largest <= FRACTION_LIKE_PCT {
        notes.push(format!(
            "the crossfall is at most {} % everywhere: if the column holds fractions (0.025 for 2.5 %), name its unit m/m (`crossfall (m/m)`)",
            fmt_f64(largest)
        ));
    }
    let adverse = (0..g.distance_m.len()).find(|&i| {
        let (c, k) = (g.crossfall_pct[i], g.curvature_1_per_m[i]);
        k.abs() >= 1.0 / ADVERSE_RADIUS_M && c * k < 0.0 && c.abs() >= 1.0
    });
    if let Some(i) = adverse {
        let k = g.curvature_1_per_m[i];
        notes.push(format!(
            "at {} m the crossfall of {} % falls away from the curve (radius {} m, to the {}): adverse camber; a crossfall here is positive when the road falls to the left (MODEL.md 1), so a curve to the right is superelevated by a negative one: if the file gives superelevation as a magnitude, give it that sign",
            fmt_f64(g.distance_m[i]),
            fmt_f64(g.crossfall_pct[i]),
            fmt_f64((1.0 / k.abs()).round()),
            if k > 0.0 { "left" } else { "right" }
        ));
    }
    notes
}

/// Curves of this radius and tighter are superelevated on real roads, m: a
/// crossfall of 1 % or more falling away from one is noted (adverse camber).
const ADVERSE_RADIUS_M: f64 = 1000.0;

/// Crossfalls no larger than this everywhere (and not all zero) look like
/// fractions under a % label, %: a road drains at 1.5–3 %, a crown at least 1 %.
const FRACTION_LIKE_PCT: f64 = 0.1;

/// A geometry CSV's header: its columns after the distance, their units'
/// factors, the distance's metres per unit, its line and separator.
struct Header {
    cols: Vec<GeoCol>,
    /// Each geometry column's place in a row.
    read: Vec<usize>,
    /// The file's column names, all of them.
    names: Vec<String>,
    /// The columns not read, with why.
    ignored: Vec<String>,
    scales: Vec<f64>,
    to_m: f64,
    line: usize,
    delim: csv::Delim,
}

/// The header line's `fields`: a distance column with its unit (as a profile
/// CSV's: `distance_m`, `chainage (m)`, `station_ft`), then geometry columns
/// ([`GeoCol::from_header`]), among them a crossfall.
fn parse_header(
    fields: &[&str],
    no: usize,
    line: &str,
    delim: csv::Delim,
) -> Result<Header, ParseError> {
    let first = fields[0];
    let (dname, to_m) = csv::split_unit(first, true);
    let to_m = to_m.filter(|_| {
        csv::DISTANCE_NAMES
            .iter()
            .any(|d| d.eq_ignore_ascii_case(&dname))
    });
    let Some(to_m) = to_m else {
        return Err(ParseError::new(no, "header", Some(line), HEADER_EXPECTED));
    };
    let mut cols = Vec::with_capacity(fields.len() - 1);
    let mut scales = Vec::with_capacity(fields.len() - 1);
    let mut read = Vec::with_capacity(fields.len() - 1);
    let mut ignored = Vec::new();
    for (at, f) in fields.iter().enumerate().skip(1) {
        match GeoCol::from_header(f) {
            Ok(Some(g)) => {
                cols.push(g.col);
                scales.push(g.scale);
                read.push(at);
            }
            // What survey programs record beside the geometry (a grade, a
            // heading, an elevation): not read, and said so; a name a
            // misspelling away from a geometry column is refused below.
            Ok(None) if let Some(why) = csv::not_geometry(f) => {
                ignored.push(format!("`{f}` ({why})"));
            }
            Ok(None) => {
                return Err(ParseError::new(
                    no,
                    "header",
                    Some(f),
                    format!(
                        "a geometry column: {} (or the same with its unit in brackets, `crossfall (%)`, `radius [ft]`)",
                        GeoCol::ALL.map(|c| format!("`{}`", c.name())).join(", ")
                    ),
                ));
            }
            Err(expected) => return Err(ParseError::new(no, "header", Some(f), expected)),
        }
    }
    if !cols.contains(&GeoCol::Crossfall) {
        return Err(ParseError::new(
            no,
            "crossfall_pct",
            None,
            format!("a `crossfall_pct` column ({HEADER_EXPECTED})"),
        ));
    }
    check_columns(&cols, no, line)?;
    Ok(Header {
        cols,
        read,
        names: fields.iter().map(|f| f.to_string()).collect(),
        ignored,
        scales,
        to_m,
        line: no,
        delim,
    })
}

/// Read a geometry CSV file; errors name the file and line.
pub fn read_geometry(path: &Path) -> Result<Geometry, FileError> {
    read_geometry_noted(path).map(|(g, _)| g)
}

/// [`read_geometry`], with [`parse_noted`]'s notes.
pub fn read_geometry_noted(path: &Path) -> Result<(Geometry, Vec<String>), FileError> {
    let cannot = |e: &std::io::Error| {
        FileError::read(
            path,
            match e.kind() {
                std::io::ErrorKind::NotFound => "no such file".to_string(),
                std::io::ErrorKind::PermissionDenied => "permission denied".to_string(),
                _ => e.to_string(),
            },
        )
    };
    let meta = std::fs::metadata(path).map_err(|e| cannot(&e))?;
    if meta.is_dir() {
        return Err(FileError::refused(
            Some(path),
            "is a directory, expected a geometry CSV file",
        ));
    }
    let file = std::fs::File::open(path).map_err(|e| cannot(&e))?;
    let mut bytes = Vec::new();
    use std::io::Read;
    file.take(MAX_GEOMETRY_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| cannot(&e))?;
    if bytes.len() as u64 > MAX_GEOMETRY_BYTES {
        return Err(FileError::refused(
            Some(path),
            format!(
                "more than {MAX_GEOMETRY_BYTES} bytes, expected a geometry CSV of at most 1 GiB"
            ),
        ));
    }
    if let Some(k) = bytes.iter().position(|&b| b == 0) {
        return Err(FileError::refused(
            Some(path),
            format!("byte {k}: found a NUL byte, expected a text geometry CSV"),
        ));
    }
    let text = String::from_utf8(bytes)
        .unwrap_or_else(|e| String::from_utf8_lossy(e.as_bytes()).into_owned());
    parse_noted(&text).map_err(|e| e.in_file(path))
}

/// The geometry CSV text of `geometry` (curvature, not radius; coordinates
/// when it has them), numbers in shortest round-trip form.
pub fn write(geometry: &Geometry) -> String {
    let coords = geometry.coordinates_deg.as_ref();
    let mut out = String::with_capacity(48 * (geometry.distance_m.len() + 2));
    out.push_str("# roadwear road geometry\n");
    out.push_str("distance_m,crossfall_pct,curvature_1_per_m");
    if coords.is_some() {
        out.push_str(",latitude_deg,longitude_deg");
    }
    out.push('\n');
    for i in 0..geometry.distance_m.len() {
        out.push_str(&fmt_f64(geometry.distance_m[i]));
        out.push(',');
        out.push_str(&fmt_f64(geometry.crossfall_pct[i]));
        out.push(',');
        out.push_str(&fmt_f64(geometry.curvature_1_per_m[i]));
        if let Some(c) = coords {
            out.push(',');
            out.push_str(&fmt_f64(c[i].0));
            out.push(',');
            out.push_str(&fmt_f64(c[i].1));
        }
        out.push('\n');
    }
    out
}
