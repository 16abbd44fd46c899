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
//! - `#` comment lines and blank lines anywhere; whitespace around fields is
//!   trimmed. A units row directly under the header (`m,%,1/m,deg,deg`, units
//!   optionally in brackets) is checked and skipped.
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

    /// The column a header name is (case-insensitive), if a geometry one.
    pub(crate) fn from_name(name: &str) -> Option<GeoCol> {
        GeoCol::ALL
            .into_iter()
            .find(|c| c.name().eq_ignore_ascii_case(name.trim()))
    }

    /// The value of a cell: crossfall %, curvature 1/m (a radius cell gives
    /// its curvature), degrees; every error names `line` and the column.
    pub(crate) fn value(self, field: &str, line: usize) -> Result<f64, ParseError> {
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
            let r = parse_finite(f).ok_or_else(|| {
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
        let v =
            parse_finite(f).ok_or_else(|| ParseError::new(line, name, found, "a finite number"))?;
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
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut header: Option<(Vec<GeoCol>, usize, String)> = None;
    let mut units_checked = false;
    let mut distance: Vec<f64> = Vec::new();
    let mut values: Vec<Vec<f64>> = Vec::new();
    let mut prev_text = String::new();
    let mut last_line = 0;
    let mut fields: Vec<&str> = Vec::new();
    for (idx, raw) in text.lines().enumerate() {
        let no = idx + 1;
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        last_line = no;
        fields.clear();
        fields.extend(line.split(',').map(str::trim));
        let Some((cols, _, _)) = &header else {
            let first = fields[0];
            if !first.eq_ignore_ascii_case("distance_m") {
                return Err(ParseError::new(no, "header", Some(line), HEADER_EXPECTED));
            }
            let mut cols = Vec::with_capacity(fields.len() - 1);
            for f in &fields[1..] {
                match GeoCol::from_name(f) {
                    Some(c) => cols.push(c),
                    None => {
                        return Err(ParseError::new(
                            no,
                            "header",
                            Some(f),
                            format!(
                                "a geometry column: {}",
                                GeoCol::ALL.map(|c| format!("`{}`", c.name())).join(", ")
                            ),
                        ));
                    }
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
            values = vec![Vec::new(); cols.len()];
            header = Some((cols, no, line.to_string()));
            continue;
        };
        let ncols = cols.len() + 1;
        let names = || {
            std::iter::once("distance_m")
                .chain(cols.iter().map(|c| c.name()))
                .collect::<Vec<_>>()
                .join(",")
        };
        if fields.len() != ncols {
            if fields.len() < ncols {
                let name = cols[fields.len() - 1].name();
                return Err(ParseError::new(
                    no,
                    name,
                    None,
                    format!("a value in each of the {ncols} columns `{}`", names()),
                ));
            }
            return Err(ParseError::new(
                no,
                "columns",
                Some(&format!("{} values", fields.len())),
                format!("{ncols} columns `{}` as in the header", names()),
            ));
        }
        // A units row right under the header.
        if !units_checked && distance.is_empty() && parse_finite(fields[0]).is_none() {
            units_checked = true;
            if is_unit(fields[0], &["m"]) {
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
        let d = parse_finite(fields[0]).ok_or_else(|| {
            let found = (!fields[0].is_empty()).then_some(fields[0]);
            ParseError::new(no, "distance_m", found, "a finite chainage, m")
        })?;
        let d =
            check_distance(d).map_err(|e| ParseError::new(no, "distance_m", Some(fields[0]), e))?;
        if let Some(&prev) = distance.last()
            && d <= prev
        {
            return Err(ParseError::new(
                no,
                "distance_m",
                Some(fields[0]),
                format!(
                    "a chainage greater than the previous row's {prev_text} (chainages must strictly increase)"
                ),
            ));
        }
        for (k, c) in cols.iter().enumerate() {
            values[k].push(c.value(fields[k + 1], no)?);
        }
        distance.push(d);
        prev_text.clear();
        prev_text.push_str(fields[0]);
    }
    let Some((cols, header_line, _)) = header else {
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
    build(distance, &cols, values, header_line)
}

/// Read a geometry CSV file; errors name the file and line.
pub fn read_geometry(path: &Path) -> Result<Geometry, FileError> {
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
    parse(&text).map_err(|e| e.in_file(path))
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
