//! OpenCRG (`.crg`, ASAM's curved regular grid): two wheel-path profiles,
//! the crossfall and the curvature of a road surface grid.
//!
//! Read as the ASAM OpenCRG 1.2 specification and its reference readers
//! (`crg_read.m`/`ipl_read.m`, `crgLoader.c`) define it:
//!
//! - Sections `$KEYWORD … $`; `*` in column 1 makes a comment line, `!` an
//!   inline comment; header lines count up to column 72. The road data starts
//!   after a line beginning `$$` (`$$$$…`) outside a section.
//! - `$ROAD_CRG`: `REFERENCE_LINE_INCREMENT` (mandatory: the spacing of the
//!   cross sections), `REFERENCE_LINE_START_U` (default 0), `…_END_U` (checked
//!   against the rows), `LONG_SECTION_V_RIGHT/LEFT/INCREMENT` (for
//!   `long section N` channels), `…_START_PHI/END_PHI`, `…_START_B/END_B`,
//!   `…_START_S/END_S`. Other keys (positions, WGS 84) are not needed here.
//! - `$KD_Definition`: `#:LRFI`/`#:LDFI` (text, 10/20-character fields, 8/4 per
//!   80-column record, each row starting a new record) or `#:KRBI`/`#:KDBI`
//!   (IEEE big-endian `f32`/`f64`, rows packed one after the other, the last
//!   80-byte record padded with NaN); without `#:` the data is KRBI. Channels
//!   `D:reference line phi,rad`, `D:reference line banking,m/m`,
//!   `D:reference line slope,m/m`, `D:long section at v = X,m` or
//!   `D:long section N,m`; other `D:` channels are skipped, `U:` ones ignored.
//!   `long section N` sits at `v = LONG_SECTION_V_RIGHT + (N − 1)·LONG_SECTION_V_INCREMENT`
//!   (the increment, if not given, `(LEFT − RIGHT)/(n − 1)`; without
//!   `LONG_SECTION_V_RIGHT` the sections are centred on the reference line, as
//!   `crg_read.m` places them and as ASAM's `handmade_straight_minimalist.crg`
//!   says it means; the C-API would start them at v = 0).
//!   A text field that starts with `*` (`*missing*`, `**unused**`) or reads
//!   `NaN` is missing. LRFI values are single precision (`real`, rounded to
//!   `f32` as KRBI holds them and the reference readers store them), so text
//!   and binary files of the same numbers read identically.
//! - Heading: the phi of row `i ≥ 1` is the heading of the straight piece from
//!   row `i − 1` to row `i` (row 0's value is not used), as `crg_read.m`
//!   reads it. The curvature at row `i` is the turn there over the increment,
//!   `κ_i = wrap(φ_{i+1} − φ_i)/Δu` (positive to the left), held at the two end
//!   rows. Without a phi channel the reference line is straight
//!   (`REFERENCE_LINE_END_PHI` must then equal the start heading).
//! - Elevation at `(u, v)`: OpenCRG evaluates
//!   `z = grid(u, v) + z_ref(u) + v·banking(u)` (`crg_eval_uv2z.m`), `v`
//!   positive to the left. Banking > 0 thus raises the left side, so the
//!   surface falls to the right: crossfall (MODEL.md 1, positive falling to
//!   the left) is `crossfall_pct = −100·banking`. The wheel paths are the grid
//!   values, i.e. relative to the banked and sloped reference plane, linearly
//!   interpolated across `v` between the long sections; the slope (grade) is
//!   not crossfall and is left out (elevations are relative), with a note.
//! - Missing values: as the default modifier `GRID_NAN_MODE = 2` (or the
//!   file's `$ROAD_CRG_MODS`: 0 keep, 1 zero, 2 last valid, plus
//!   `GRID_NAN_OFFSET`), NaN at the left and right borders of a cross
//!   section take the nearest valid value; a NaN a wheel path still touches
//!   (inside the cross section, or mode 0) is an error naming its `u`.
//!   `SCALE_Z_GRID` and `SCALE_BANKING` are applied; `SCALE_LENGTH`,
//!   `SCALE_WIDTH` and `SCALE_CURVATURE` are refused; re-positioning
//!   modifiers only move the road in x/y/z and change nothing here.
//!   `$ROAD_CRG_FILE` references are not followed (refused).
//!
//! The rows are streamed: only the two wheel paths and the reference-line
//! channels are kept, so a grid of 10⁶ × 351 values needs tens of MB, not GB.
//!
//! The profile runs at the cross sections: start `REFERENCE_LINE_START_U`,
//! spacing `REFERENCE_LINE_INCREMENT`; the left track at `v = v_centre + offset`,
//! the right at `v = v_centre − offset`; the geometry is given at every row.
//! With a lane centre off the reference line the curvature is that of the
//! lane's path, `κ/(1 − v_centre·κ)`; chainages stay the reference line's `u`.

use roadwear::limits::MAX_CROSSFALL_PCT;
use roadwear::road::geometry::MAX_ABS_CURVATURE_1_PER_M;
use roadwear::road::{Geometry, Profile, Track};

use super::{ParseError, RoadRead, check_elevation, fmt_f64};

/// Header lines count up to this column (the IPLOS record length).
const HEADER_COLUMNS: usize = 72;
/// Data records (text) count up to this column.
const DATA_COLUMNS: usize = 80;
/// Tolerance on u and v consistency checks, m (`crg_check_data.m`'s
/// `0.1·CHECK_INC`).
const CHECK_TOL_M: f64 = 1e-4;
/// Relative tolerance of the consistency checks (`CHECK_EPS`).
const CHECK_EPS: f64 = 1e-6;

/// Where the two wheel paths run across the grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CrgOptions {
    /// Half the distance between the wheel paths, m (> 0): the left path at
    /// `v_centre_m + offset_m`, the right at `v_centre_m − offset_m`.
    pub offset_m: f64,
    /// The lane centre's lateral position from the reference line, m
    /// (positive to the left; 0: on the reference line).
    pub v_centre_m: f64,
}

impl Default for CrgOptions {
    /// Wheel paths 1 m left and right of the reference line.
    fn default() -> Self {
        CrgOptions {
            offset_m: 1.0,
            v_centre_m: 0.0,
        }
    }
}

/// Data format of the road data section.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum DataFormat {
    /// Text, 10-character fields (`LRFI`).
    TextSingle,
    /// Text, 20-character fields (`LDFI`).
    TextDouble,
    /// Big-endian `f32` (`KRBI`).
    BinarySingle,
    /// Big-endian `f64` (`KDBI`).
    BinaryDouble,
}

/// A `D:` channel's meaning.
#[derive(Debug, Clone, PartialEq)]
enum Kind {
    Phi,
    Banking,
    Slope,
    /// A long section at a v position, m.
    AtV(f64),
    /// The N-th long section (1-based).
    Number(usize),
    Other,
}

/// A `KEY = value` of a section, with its line.
#[derive(Debug, Clone)]
struct Entry {
    value: f64,
    text: String,
    line: usize,
}

#[derive(Debug, Default)]
struct Keys {
    entries: Vec<(String, Entry)>,
}

impl Keys {
    fn get(&self, key: &str) -> Option<&Entry> {
        // The last definition wins, as in the reference readers.
        self.entries
            .iter()
            .rev()
            .find(|(k, _)| k == key)
            .map(|(_, e)| e)
    }
}

/// A header line: its 1-based number and its text (to column 72).
struct Line {
    no: usize,
    text: String,
}

/// What the header says.
struct Header {
    road: Keys,
    road_line: Option<usize>,
    mods: Option<Keys>,
    kd: Vec<Line>,
    kd_line: Option<usize>,
    title: String,
    /// The line of the `$$` data marker and the byte offset after it.
    data: Option<(usize, usize)>,
}

/// Parse an OpenCRG file's bytes: the wheel-path profiles, crossfall and
/// curvature (see the module docs). Errors name the line and the key, channel
/// or field.
pub fn parse(bytes: &[u8], options: &CrgOptions) -> Result<RoadRead, ParseError> {
    if !(options.offset_m.is_finite() && options.offset_m > 0.0) {
        return Err(ParseError::new(
            1,
            "offset_m",
            Some(&fmt_f64(options.offset_m)),
            "a wheel-path offset > 0 m",
        ));
    }
    if !options.v_centre_m.is_finite() {
        return Err(ParseError::new(
            1,
            "v_centre_m",
            Some(&fmt_f64(options.v_centre_m)),
            "a finite lane centre position, m",
        ));
    }
    let header = read_header(bytes)?;
    let Some((marker_line, data_start)) = header.data else {
        let last = bytes.iter().filter(|&&b| b == b'\n').count() + 1;
        return Err(ParseError::new(
            last,
            "road data",
            None,
            "a road data section after a `$$$$` line (an OpenCRG file with road data)",
        ));
    };
    let kd_line = header.kd_line.ok_or_else(|| {
        ParseError::new(
            marker_line,
            "$KD_Definition",
            None,
            "a `$KD_Definition` section defining the road data's channels",
        )
    })?;
    let road_line = header.road_line.ok_or_else(|| {
        ParseError::new(
            marker_line,
            "$ROAD_CRG",
            None,
            "a `$ROAD_CRG` section (with REFERENCE_LINE_INCREMENT)",
        )
    })?;

    // ---- channel definitions
    let mut format: Option<(DataFormat, usize)> = None;
    let mut kinds: Vec<(Kind, usize, String)> = Vec::new();
    let mut u_channel: (Option<f64>, Option<f64>) = (None, None);
    for l in &header.kd {
        let text = strip_comment(&l.text);
        let t = text.trim();
        if let Some(code) = t.strip_prefix("#:") {
            let code = code.trim();
            let f = match code.to_ascii_uppercase().as_str() {
                "LRFI" => DataFormat::TextSingle,
                "LDFI" => DataFormat::TextDouble,
                "KRBI" => DataFormat::BinarySingle,
                "KDBI" => DataFormat::BinaryDouble,
                _ => {
                    return Err(ParseError::new(
                        l.no,
                        "#:",
                        Some(code),
                        "a data format LRFI, LDFI, KRBI or KDBI",
                    ));
                }
            };
            format = Some((f, l.no));
        } else if let Some(def) = t.strip_prefix("D:") {
            kinds.push((channel_kind(def, l.no)?, l.no, def.trim().to_string()));
        } else if let Some(def) = t.strip_prefix("U:") {
            // `U:reference line u,m,START,INCREMENT` (virtual; crg_read.m reads it).
            let parts: Vec<&str> = def.split(',').map(str::trim).collect();
            if parts
                .first()
                .is_some_and(|n| n.eq_ignore_ascii_case("reference line u"))
                && parts.get(1).is_some_and(|u| *u == "m")
            {
                u_channel = (
                    parts.get(2).and_then(|s| number(s)),
                    parts.get(3).and_then(|s| number(s)),
                );
            }
        }
    }
    let format = format.map_or(DataFormat::BinarySingle, |(f, _)| f);
    let nc = kinds.len();
    if nc == 0 {
        return Err(ParseError::new(
            kd_line,
            "D:",
            None,
            "channel definitions `D:…` in the `$KD_Definition` section",
        ));
    }

    // ---- u axis
    let road = &header.road;
    let uinc = match road.get("reference_line_increment") {
        Some(e) => {
            if e.value <= 0.0 {
                return Err(ParseError::new(
                    e.line,
                    "REFERENCE_LINE_INCREMENT",
                    Some(&e.text),
                    "a spacing of the cross sections > 0 m",
                ));
            }
            e.value
        }
        None => match u_channel.1.filter(|d| *d > 0.0) {
            Some(d) => d,
            None => {
                return Err(ParseError::new(
                    road_line,
                    "REFERENCE_LINE_INCREMENT",
                    None,
                    "the spacing of the cross sections, m (mandatory in `$ROAD_CRG`)",
                ));
            }
        },
    };
    let ubeg = road
        .get("reference_line_start_u")
        .map(|e| e.value)
        .or(u_channel.0)
        .unwrap_or(0.0);
    // ---- v positions of the long sections
    let sections: Vec<(usize, &Kind, usize)> = kinds
        .iter()
        .enumerate()
        .filter(|(_, (k, _, _))| matches!(k, Kind::AtV(_) | Kind::Number(_)))
        .map(|(c, (k, line, _))| (c, k, *line))
        .collect();
    if sections.len() < 2 {
        return Err(ParseError::new(
            kd_line,
            "D:long section",
            Some(&format!("{} long section(s)", sections.len())),
            "at least 2 channels `D:long section at v = X,m` or `D:long section N,m`",
        ));
    }
    let by_pos = sections.iter().any(|(_, k, _)| matches!(k, Kind::AtV(_)));
    let by_num = sections
        .iter()
        .any(|(_, k, _)| matches!(k, Kind::Number(_)));
    if by_pos && by_num {
        let line = sections
            .iter()
            .find(|(_, k, _)| matches!(k, Kind::Number(_)))
            .map_or(kd_line, |s| s.2);
        return Err(ParseError::new(
            line,
            "D:long section",
            Some("both `long section at v = X` and `long section N`"),
            "long sections defined all by position or all by number",
        ));
    }
    // (v, channel), sorted by v.
    let mut columns: Vec<(f64, usize)> = Vec::with_capacity(sections.len());
    let ns = sections.len();
    if by_pos {
        for (c, k, _) in &sections {
            if let Kind::AtV(v) = k {
                columns.push((*v, *c));
            }
        }
        columns.sort_by(|a, b| a.0.total_cmp(&b.0));
        for w in columns.windows(2) {
            if w[1].0 - w[0].0 < 1e-6 {
                return Err(ParseError::new(
                    kinds[w[1].1].1,
                    "D:long section",
                    Some(&kinds[w[1].1].2),
                    "long sections at distinct v positions (at least 1 µm apart)",
                ));
            }
        }
        let (vmin, vmax) = (columns[0].0, columns[ns - 1].0);
        for (key, want) in [
            ("long_section_v_right", vmin),
            ("long_section_v_left", vmax),
        ] {
            if let Some(e) = road.get(key)
                && (e.value - want).abs()
                    > (CHECK_EPS * (e.value.abs() + want.abs())).max(CHECK_TOL_M)
            {
                return Err(ParseError::new(
                    e.line,
                    key.to_ascii_uppercase(),
                    Some(&e.text),
                    format!(
                        "{} m, the v of the outermost long section defined in `$KD_Definition`",
                        fmt_f64(want)
                    ),
                ));
            }
        }
    } else {
        let mut nums: Vec<(usize, usize, usize)> = sections
            .iter()
            .filter_map(|(c, k, line)| match k {
                Kind::Number(n) => Some((*n, *c, *line)),
                _ => None,
            })
            .collect();
        nums.sort();
        for (i, (n, _, line)) in nums.iter().enumerate() {
            if *n != i + 1 {
                return Err(ParseError::new(
                    *line,
                    "D:long section",
                    Some(&format!("long section {n}")),
                    format!("long sections numbered 1 to {ns}, each once"),
                ));
            }
        }
        let right = road.get("long_section_v_right");
        let left = road.get("long_section_v_left");
        let inc = match (road.get("long_section_v_increment"), right, left) {
            (Some(e), _, _) => {
                if e.value <= 0.0 {
                    return Err(ParseError::new(
                        e.line,
                        "LONG_SECTION_V_INCREMENT",
                        Some(&e.text),
                        "a spacing of the long sections > 0 m",
                    ));
                }
                e.value
            }
            (None, Some(r), Some(l)) if l.value > r.value => (l.value - r.value) / (ns - 1) as f64,
            _ => {
                return Err(ParseError::new(
                    road_line,
                    "LONG_SECTION_V_INCREMENT",
                    None,
                    "the spacing of the long sections (or LONG_SECTION_V_RIGHT and LONG_SECTION_V_LEFT), needed for `long section N` channels",
                ));
            }
        };
        let width = inc * (ns - 1) as f64;
        let vmin = match (right, left) {
            (Some(r), _) => r.value,
            (None, Some(l)) => l.value - width,
            (None, None) => -width / 2.0,
        };
        if let (Some(r), Some(l)) = (right, left) {
            let want = r.value + width;
            if (l.value - want).abs() > (CHECK_EPS * (l.value.abs() + want.abs())).max(CHECK_TOL_M)
            {
                return Err(ParseError::new(
                    l.line,
                    "LONG_SECTION_V_LEFT",
                    Some(&l.text),
                    format!(
                        "{} m (LONG_SECTION_V_RIGHT + ({ns} − 1)·LONG_SECTION_V_INCREMENT for the {ns} long sections)",
                        fmt_f64(want)
                    ),
                ));
            }
        }
        for (i, (_, c, _)) in nums.iter().enumerate() {
            columns.push((vmin + i as f64 * inc, *c));
        }
    }

    // ---- modifiers
    let no_mods = Keys::default();
    let mods = header.mods.as_ref().unwrap_or(&no_mods);
    for key in ["scale_length", "scale_width", "scale_curvature"] {
        if let Some(e) = mods.get(key)
            && e.value != 1.0
        {
            return Err(ParseError::new(
                e.line,
                key.to_ascii_uppercase(),
                Some(&e.text),
                "no such modifier (not supported: apply it with the OpenCRG tools and write the file anew)",
            ));
        }
    }
    let nan_mode = match mods.get("grid_nan_mode") {
        Some(e) => {
            if ![0.0, 1.0, 2.0].contains(&e.value) {
                return Err(ParseError::new(
                    e.line,
                    "GRID_NAN_MODE",
                    Some(&e.text),
                    "0 (keep NaN), 1 (set zero) or 2 (keep last)",
                ));
            }
            e.value as u8
        }
        // The default modifier, removed by a `$ROAD_CRG_MODS` section.
        None if header.mods.is_none() => 2,
        None => 0,
    };
    let nan_offset = mods.get("grid_nan_offset").map_or(0.0, |e| e.value);
    let z_scale = mods
        .get("scale_z_grid")
        .map_or(1.0, |e| if e.value == 0.0 { 1.0 } else { e.value });
    let bank_scale = mods.get("scale_banking").map_or(1.0, |e| e.value);

    // ---- wheel paths
    let vs: Vec<f64> = columns.iter().map(|c| c.0).collect();
    let (vmin, vmax) = (vs[0], vs[ns - 1]);
    let mut notes = Vec::new();
    let mut tracks = Vec::with_capacity(2);
    let mut row_z = vec![f64::NAN; ns];
    let paths = [
        ("left", options.v_centre_m + options.offset_m),
        ("right", options.v_centre_m - options.offset_m),
    ];
    for (side, v) in paths {
        if v < vmin - 1e-9 || v > vmax + 1e-9 {
            return Err(ParseError::new(
                kd_line,
                "offset_m",
                Some(&format!("the {side} wheel path at v = {} m", fmt_f64(v))),
                format!(
                    "wheel paths on the grid, whose long sections span v = {} to {} m",
                    fmt_f64(vmin),
                    fmt_f64(vmax)
                ),
            ));
        }
    }
    let weights: Vec<(usize, f64)> = paths
        .iter()
        .map(|&(_, v)| {
            let v = v.clamp(vmin, vmax);
            let j = vs.partition_point(|&x| x <= v).clamp(1, ns - 1) - 1;
            (j, ((v - vs[j]) / (vs[j + 1] - vs[j])).clamp(0.0, 1.0))
        })
        .collect();
    // ---- the data, row by row (only the wheel paths and the reference line
    // channels are kept)
    let expected_rows = {
        let r = &header.road;
        match (
            r.get("reference_line_start_u")
                .map(|e| e.value)
                .or(u_channel.0)
                .or(Some(0.0)),
            r.get("reference_line_end_u"),
            r.get("reference_line_increment")
                .map(|e| e.value)
                .or(u_channel.1),
        ) {
            (Some(a), Some(b), Some(d)) if d > 0.0 && b.value > a => {
                let n = ((b.value - a) / d).round() + 1.0;
                (n <= super::MAX_ROWS as f64).then_some(n as usize)
            }
            _ => None,
        }
    };
    let channel = |want: &Kind| kinds.iter().position(|(k, _, _)| k == want);
    let mut kept: Vec<Option<Vec<f64>>> = vec![None; nc];
    for k in [Kind::Phi, Kind::Banking, Kind::Slope] {
        if let Some(c) = channel(&k) {
            kept[c] = Some(Vec::new());
        }
    }
    let mut lines: Vec<usize> = Vec::new();
    let mut elev = [Vec::new(), Vec::new()];
    let mut sink = |row: &[f64], line: usize| -> Result<(), ParseError> {
        let i = lines.len();
        if i == super::MAX_ROWS {
            return Err(ParseError::new(
                line,
                "road data",
                Some(&format!("more than {} cross sections", super::MAX_ROWS)),
                format!("at most {} cross sections", super::MAX_ROWS),
            ));
        }
        lines.push(line);
        for (c, k) in kept.iter_mut().enumerate() {
            if let Some(k) = k {
                k.push(row[c]);
            }
        }
        for (k, (_, c)) in columns.iter().enumerate() {
            row_z[k] = row[*c];
        }
        let u = ubeg + i as f64 * uinc;
        fill_nan(&mut row_z, nan_mode, nan_offset).map_err(|()| {
            ParseError::new(
                line,
                "road data",
                Some(&format!(
                    "no valid elevation in the cross section at u = {} m",
                    fmt_f64(u)
                )),
                "at least one elevation in each cross section",
            )
        })?;
        for (p, &(j, t)) in weights.iter().enumerate() {
            let z = if t == 0.0 {
                row_z[j]
            } else if t == 1.0 {
                row_z[j + 1]
            } else {
                row_z[j] + t * (row_z[j + 1] - row_z[j])
            };
            if z.is_nan() {
                let missing = if row_z[j].is_nan() { j } else { j + 1 };
                return Err(ParseError::new(
                    line,
                    &kinds[columns[missing].1].2,
                    Some("a missing value (NaN)"),
                    format!(
                        "an elevation at u = {} m under the {} wheel path (v = {} m)",
                        fmt_f64(u),
                        paths[p].0,
                        fmt_f64(paths[p].1)
                    ),
                ));
            }
            let z = check_elevation(z * z_scale)
                .map_err(|e| ParseError::new(line, &kinds[columns[j].1].2, Some(&fmt_f64(z)), e))?;
            elev[p].push(z);
        }
        Ok(())
    };
    match format {
        DataFormat::TextSingle => {
            read_text(bytes, data_start, marker_line, nc, 10, &mut sink)?;
        }
        DataFormat::TextDouble => {
            read_text(bytes, data_start, marker_line, nc, 20, &mut sink)?;
        }
        DataFormat::BinarySingle => {
            read_binary(
                bytes,
                data_start,
                marker_line,
                nc,
                4,
                expected_rows,
                &mut sink,
            )?;
        }
        DataFormat::BinaryDouble => {
            read_binary(
                bytes,
                data_start,
                marker_line,
                nc,
                8,
                expected_rows,
                &mut sink,
            )?;
        }
    }
    let nu = lines.len();
    let row_line = |i: usize| lines[i];
    let value = |i: usize, c: usize| kept[c].as_ref().map_or(f64::NAN, |k| k[i]);
    if nu < 2 {
        return Err(ParseError::new(
            marker_line,
            "road data",
            Some(&format!("{nu} cross section(s)")),
            "at least 2 cross sections (rows)",
        ));
    }
    let uend = ubeg + (nu - 1) as f64 * uinc;
    if let Some(e) = road.get("reference_line_end_u")
        && (e.value - uend).abs() > (CHECK_EPS * (e.value.abs() + uend.abs())).max(CHECK_TOL_M)
    {
        return Err(ParseError::new(
            e.line,
            "REFERENCE_LINE_END_U",
            Some(&e.text),
            format!(
                "{} m (REFERENCE_LINE_START_U + (rows − 1)·REFERENCE_LINE_INCREMENT with the {nu} rows of the road data)",
                fmt_f64(uend)
            ),
        ));
    }
    for (name, x) in [
        ("REFERENCE_LINE_START_U", ubeg),
        ("REFERENCE_LINE_END_U", uend),
    ] {
        super::check_distance(x).map_err(|e| {
            ParseError::new(
                road.get(&name.to_ascii_lowercase())
                    .map_or(road_line, |e| e.line),
                name,
                Some(&fmt_f64(x)),
                e,
            )
        })?;
    }

    let [left, right] = elev;
    // The grid's own cross slope between the wheel paths is not crossfall
    // (MODEL.md 7.1); say so when it is large.
    let tilt = left
        .iter()
        .zip(&right)
        .map(|(l, r)| (l - r) / (2.0 * options.offset_m))
        .sum::<f64>()
        / nu as f64;
    tracks.push(Track {
        name: "left".into(),
        elevation_m: left,
    });
    tracks.push(Track {
        name: "right".into(),
        elevation_m: right,
    });
    notes.push(format!(
        "OpenCRG wheel paths at v = {} m (left) and {} m (right) of the reference line, grid elevations relative to the banked reference plane",
        fmt_f64(paths[0].1),
        fmt_f64(paths[1].1)
    ));
    if tilt.abs() > 0.005 {
        notes.push(format!(
            "the grid itself rises {} % to the left between the wheel paths (mean); crossfall is taken from the OpenCRG banking only",
            fmt_f64((tilt * 1e4).round() / 100.0)
        ));
    }

    // ---- banking → crossfall
    let mut crossfall_pct = Vec::with_capacity(nu);
    match channel(&Kind::Banking) {
        Some(c) => {
            for i in 0..nu {
                let b = value(i, c) * bank_scale;
                crossfall_pct.push(bank_to_crossfall(b).map_err(|e| {
                    ParseError::new(row_line(i), &kinds[c].2, Some(&fmt_f64(value(i, c))), e)
                })?);
            }
        }
        None => {
            let start = road.get("reference_line_start_b");
            let b0 = start.map_or(0.0, |e| e.value);
            if let Some(e) = road.get("reference_line_end_b")
                && (e.value - b0).abs() > CHECK_EPS
            {
                return Err(ParseError::new(
                    e.line,
                    "REFERENCE_LINE_END_B",
                    Some(&e.text),
                    format!(
                        "{} (REFERENCE_LINE_START_B: without a `reference line banking` channel the banking is constant)",
                        fmt_f64(b0)
                    ),
                ));
            }
            let c = bank_to_crossfall(b0 * bank_scale).map_err(|e| {
                ParseError::new(
                    start.map_or(road_line, |s| s.line),
                    "REFERENCE_LINE_START_B",
                    start.map(|s| s.text.as_str()),
                    e,
                )
            })?;
            crossfall_pct.resize(nu, c);
        }
    }
    if crossfall_pct.iter().any(|&c| c != 0.0) {
        notes.push(
            "OpenCRG banking taken as crossfall: crossfall_pct = −100·banking (banking > 0 raises the left side)".into(),
        );
    }

    // ---- slope: not crossfall
    let slope_nonzero = match channel(&Kind::Slope) {
        Some(c) => (1..nu).any(|i| value(i, c) != 0.0 && !value(i, c).is_nan()),
        None => ["reference_line_start_s", "reference_line_end_s"]
            .iter()
            .any(|k| road.get(k).is_some_and(|e| e.value != 0.0)),
    };
    if slope_nonzero {
        notes.push(
            "OpenCRG slope (grade) not applied: the wheel paths are relative to the sloped reference line".into(),
        );
    }

    // ---- heading → curvature
    let mut curvature = vec![0.0; nu];
    match channel(&Kind::Phi) {
        Some(c) => {
            for i in 1..nu {
                if !value(i, c).is_finite() {
                    return Err(ParseError::new(
                        row_line(i),
                        &kinds[c].2,
                        Some(&fmt_f64(value(i, c))),
                        "a finite heading, rad (only the first row's may be missing)",
                    ));
                }
            }
            // Segment k (row k → k + 1) has the heading of row k + 1.
            for (i, k) in curvature.iter_mut().enumerate().take(nu - 1).skip(1) {
                *k = wrap_pi(value(i + 1, c) - value(i, c)) / uinc;
            }
            if nu > 2 {
                curvature[0] = curvature[1];
                curvature[nu - 1] = curvature[nu - 2];
            }
        }
        None => {
            let p0 = road
                .get("reference_line_start_phi")
                .map_or(0.0, |e| e.value);
            if let Some(e) = road.get("reference_line_end_phi")
                && wrap_pi(e.value - p0).abs() > std::f64::consts::PI * CHECK_EPS
            {
                return Err(ParseError::new(
                    e.line,
                    "REFERENCE_LINE_END_PHI",
                    Some(&e.text),
                    format!(
                        "{} rad, REFERENCE_LINE_START_PHI (without a `reference line phi` channel the reference line is straight)",
                        fmt_f64(p0)
                    ),
                ));
            }
        }
    }
    let vc = options.v_centre_m;
    for (i, k) in curvature.iter_mut().enumerate() {
        if vc != 0.0 && *k != 0.0 {
            let scale = 1.0 - vc * *k;
            if scale <= 0.0 {
                return Err(ParseError::new(
                    kd_line,
                    "v_centre_m",
                    Some(&fmt_f64(vc)),
                    format!(
                        "a lane centre inside the curve's radius {} m at u = {} m",
                        fmt_f64(1.0 / *k),
                        fmt_f64(ubeg + i as f64 * uinc)
                    ),
                ));
            }
            *k /= scale;
        }
        if !k.is_finite() || k.abs() > MAX_ABS_CURVATURE_1_PER_M {
            let c = channel(&Kind::Phi).unwrap_or(0);
            return Err(ParseError::new(
                row_line(i.min(nu - 2) + 1),
                &kinds[c].2,
                Some(&format!("a curvature of {} 1/m", fmt_f64(*k))),
                format!(
                    "headings turning at most {MAX_ABS_CURVATURE_1_PER_M} rad/m (a radius of 10 m or more) at u = {} m",
                    fmt_f64(ubeg + i as f64 * uinc)
                ),
            ));
        }
    }

    let distance: Vec<f64> = (0..nu).map(|i| ubeg + i as f64 * uinc).collect();
    let geometry = Geometry::new(distance, crossfall_pct, curvature, None)
        .map_err(|e| ParseError::new(marker_line, "geometry", None, e.to_string()))?;
    let mut profile = Profile::new(ubeg, uinc, tracks)
        .map_err(|e| ParseError::new(marker_line, "profile", None, e.to_string()))?;
    profile.title = header.title;
    Ok(RoadRead {
        profile,
        geometry: Some(geometry),
        notes,
        map: None,
    })
}

/// `crossfall_pct = −100·banking`, within ±[`MAX_CROSSFALL_PCT`], or the
/// `expected` text of the error.
fn bank_to_crossfall(b: f64) -> Result<f64, String> {
    let c = -100.0 * b;
    if c.is_finite() && c.abs() <= MAX_CROSSFALL_PCT {
        Ok(c + 0.0)
    } else {
        Err(format!(
            "a banking within ±{} m/m (a crossfall within ±{MAX_CROSSFALL_PCT} %)",
            fmt_f64(MAX_CROSSFALL_PCT / 100.0)
        ))
    }
}

/// An angle difference wrapped to (−π, π].
fn wrap_pi(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if a > -PI && a <= PI {
        return a;
    }
    let w = a - TAU * (a / TAU).round();
    if w <= -PI { w + TAU } else { w }
}

/// Replace NaN at the borders of a cross section (`GRID_NAN_MODE`): 0 keep,
/// 1 the offset, 2 the nearest valid value plus the offset. `Err` when the
/// cross section has no valid value at all.
fn fill_nan(z: &mut [f64], mode: u8, offset: f64) -> Result<(), ()> {
    let Some(first) = z.iter().position(|x| !x.is_nan()) else {
        return Err(());
    };
    let last = z.iter().rposition(|x| !x.is_nan()).unwrap_or(first);
    let (zr, zl) = (z[first], z[last]);
    let n = z.len();
    match mode {
        1 => {
            z[..first].fill(offset);
            z[last + 1..n].fill(offset);
        }
        2 => {
            z[..first].fill(zr + offset);
            z[last + 1..n].fill(zl + offset);
        }
        _ => {}
    }
    Ok(())
}

/// The text before an inline `!` comment.
fn strip_comment(s: &str) -> &str {
    s.split('!').next().unwrap_or("")
}

/// A number as the headers write it (`1.5`, `-1.50`, `1e-3`, Fortran `1.0D0`).
fn number(s: &str) -> Option<f64> {
    let s = s.trim();
    let v = s
        .parse::<f64>()
        .ok()
        .or_else(|| s.replace(['d', 'D'], "e").parse::<f64>().ok())?;
    v.is_finite().then_some(v)
}

/// A header value as the reference readers take it (C `atof`, Matlab
/// `%f`): the longest leading number (`2.000000000+e00` is 2, as the sample
/// `handmade_platform.crg` writes it); `None` without one.
fn header_number(s: &str) -> Option<f64> {
    let s = s.trim();
    if let Some(v) = number(s) {
        return Some(v);
    }
    let b = s.as_bytes();
    let mut i = 0;
    if i < b.len() && (b[i] == b'+' || b[i] == b'-') {
        i += 1;
    }
    let digits_from = i;
    while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
        i += 1;
    }
    if i == digits_from {
        return None;
    }
    let mut end = i;
    if i < b.len() && matches!(b[i], b'e' | b'E' | b'd' | b'D') {
        let mut j = i + 1;
        if j < b.len() && (b[j] == b'+' || b[j] == b'-') {
            j += 1;
        }
        let k = j;
        while j < b.len() && b[j].is_ascii_digit() {
            j += 1;
        }
        if j > k {
            end = j;
        }
    }
    (1..=end).rev().find_map(|e| number(&s[..e]))
}

/// What a `D:` channel definition (`name,unit`) means.
fn channel_kind(def: &str, line: usize) -> Result<Kind, ParseError> {
    let (name, unit) = def.split_once(',').unwrap_or((def, ""));
    let name = name.split_whitespace().collect::<Vec<_>>().join(" ");
    let lower = name.to_ascii_lowercase();
    let unit = unit.split(',').next().unwrap_or("").trim();
    let want_unit = |want: &str, kind: Kind| {
        if unit == want {
            Ok(kind)
        } else {
            Err(ParseError::new(
                line,
                format!("D:{name}"),
                Some(if unit.is_empty() { "no unit" } else { unit }),
                format!("the unit `{want}`"),
            ))
        }
    };
    match lower.as_str() {
        "reference line phi" => return want_unit("rad", Kind::Phi),
        "reference line banking" => return want_unit("m/m", Kind::Banking),
        "reference line slope" => return want_unit("m/m", Kind::Slope),
        _ => {}
    }
    let Some(rest) = lower.strip_prefix("long section ") else {
        return Ok(Kind::Other);
    };
    let kind = if let Some(pos) = rest.strip_prefix("at v") {
        let pos = pos.trim_start().strip_prefix('=').unwrap_or(pos).trim();
        match number(pos) {
            Some(v) if v.abs() <= 1e3 => Kind::AtV(v),
            _ => {
                return Err(ParseError::new(
                    line,
                    format!("D:{name}"),
                    Some(pos),
                    "a v position in m (`long section at v = -1.5,m`)",
                ));
            }
        }
    } else {
        match rest.trim().parse::<usize>() {
            Ok(n) if n >= 1 => Kind::Number(n),
            _ => {
                return Err(ParseError::new(
                    line,
                    format!("D:{name}"),
                    Some(rest.trim()),
                    "a long section number 1, 2, … (`long section 3,m`) or a position (`long section at v = -1.5,m`)",
                ));
            }
        }
    };
    want_unit("m", kind)
}

/// Read the header sections, up to the `$$` data marker.
fn read_header(bytes: &[u8]) -> Result<Header, ParseError> {
    let mut h = Header {
        road: Keys::default(),
        road_line: None,
        mods: None,
        kd: Vec::new(),
        kd_line: None,
        title: String::new(),
        data: None,
    };
    // The current section: its keyword (upper case) and its line.
    let mut section: Option<(String, usize)> = None;
    let mut pos = 0;
    let mut no = 0;
    while pos < bytes.len() {
        let end = bytes[pos..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(bytes.len(), |k| pos + k);
        let next = (end + 1).min(bytes.len());
        no += 1;
        // ISO 8859-1: each byte is a char.
        let raw: String = bytes[pos..end]
            .iter()
            .take(HEADER_COLUMNS)
            .map(|&b| b as char)
            .collect();
        let text = raw.trim_end_matches(['\r', '\n']).to_string();
        pos = next;
        let is_end = text.starts_with('$')
            && text[1..]
                .split(['!', ' ', '\t'])
                .next()
                .unwrap_or("")
                .is_empty();
        match &section {
            None => {
                if !text.starts_with('$') {
                    continue;
                }
                if is_end {
                    return Err(ParseError::new(
                        no,
                        "$",
                        Some(&text),
                        "a section keyword (`$ROAD_CRG`, `$KD_Definition`, …) or the `$$$$` data marker: a section end outside a section",
                    ));
                }
                if text.starts_with("$$") {
                    h.data = Some((no, next));
                    break;
                }
                let key = text[1..]
                    .split(['!', ' ', '\t'])
                    .next()
                    .unwrap_or("")
                    .to_ascii_uppercase();
                match key.as_str() {
                    "ROAD_CRG" => h.road_line = Some(no),
                    "KD_DEFINITION" => h.kd_line = Some(no),
                    "ROAD_CRG_MODS" => h.mods = Some(Keys::default()),
                    "ROAD_CRG_FILE" => {
                        return Err(ParseError::new(
                            no,
                            "$ROAD_CRG_FILE",
                            Some(&text),
                            "an OpenCRG file holding its road data (file references are not followed: read the referenced file)",
                        ));
                    }
                    _ => {}
                }
                section = Some((key, no));
            }
            Some((key, start)) => {
                if is_end {
                    section = None;
                    continue;
                }
                if text.starts_with('$') && !text.starts_with("$$") {
                    return Err(ParseError::new(
                        no,
                        format!("${key}"),
                        Some(&text),
                        format!(
                            "a `$` line ending the section begun on line {start} before the next section"
                        ),
                    ));
                }
                if text.starts_with('*') {
                    continue;
                }
                match key.as_str() {
                    "CT" => {
                        let t = text.trim();
                        if h.title.is_empty() && !t.is_empty() && !t.starts_with('%') {
                            h.title = super::single_line(t);
                        }
                    }
                    "ROAD_CRG" => key_value(&text, no, &mut h.road)?,
                    "ROAD_CRG_MODS" => {
                        if let Some(m) = h.mods.as_mut() {
                            key_value(&text, no, m)?;
                        }
                    }
                    "KD_DEFINITION" => h.kd.push(Line { no, text }),
                    _ => {}
                }
            }
        }
    }
    if let Some((key, start)) = section {
        return Err(ParseError::new(
            no.max(1),
            format!("${key}"),
            None,
            format!("a `$` line ending the section begun on line {start}"),
        ));
    }
    Ok(h)
}

/// One `KEY = value` line of `$ROAD_CRG` or `$ROAD_CRG_MODS` (keys lower-cased).
fn key_value(text: &str, no: usize, keys: &mut Keys) -> Result<(), ParseError> {
    let t = strip_comment(text).trim();
    if t.is_empty() {
        return Ok(());
    }
    let Some((k, v)) = t.split_once('=') else {
        return Err(ParseError::new(no, t, None, "a `KEY = value` line"));
    };
    let key = k.trim().to_ascii_lowercase();
    let v = v.trim();
    // WGS 84 names and map projection strings are text; only numbers are needed.
    let Some(value) = header_number(v) else {
        if is_known_number(&key) {
            return Err(ParseError::new(
                no,
                key.to_ascii_uppercase(),
                Some(v),
                "a finite number",
            ));
        }
        return Ok(());
    };
    keys.entries.push((
        key,
        Entry {
            value,
            text: v.to_string(),
            line: no,
        },
    ));
    Ok(())
}

/// Whether a key is one this reader uses (so a bad value is an error, not ignored).
fn is_known_number(key: &str) -> bool {
    key.starts_with("reference_line_")
        || key.starts_with("long_section_")
        || key.starts_with("scale_")
        || key.starts_with("grid_nan_")
}

/// What receives each row of the road data: its values and its (first) line.
type RowSink<'a> = dyn FnMut(&[f64], usize) -> Result<(), ParseError> + 'a;

/// The rows of a text data section, each passed to `sink` with its first
/// line: `nc` values per row, each row starting on a new record (line), fields
/// of `width` characters, 80 / width per record; blank lines skipped. Fields of
/// 10 characters are `real`, rounded to `f32` as KRBI holds them.
fn read_text(
    bytes: &[u8],
    start: usize,
    marker_line: usize,
    nc: usize,
    width: usize,
    sink: &mut RowSink<'_>,
) -> Result<(), ParseError> {
    let per_record = DATA_COLUMNS / width;
    let mut row = Vec::with_capacity(nc);
    let mut no = marker_line;
    let mut row_line = 0;
    let mut pos = start;
    while pos < bytes.len() {
        let end = bytes[pos..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(bytes.len(), |k| pos + k);
        let mut line = &bytes[pos..end];
        pos = end + 1;
        no += 1;
        if let Some(l) = line.strip_suffix(b"\r") {
            line = l;
        }
        if line.iter().all(|b| b.is_ascii_whitespace()) {
            continue;
        }
        if row.is_empty() {
            row_line = no;
        }
        let line = &line[..line.len().min(DATA_COLUMNS)];
        for k in 0..per_record {
            if row.len() == nc {
                break;
            }
            let field: String = line
                .get(k * width..((k + 1) * width).min(line.len()))
                .unwrap_or(&[])
                .iter()
                .map(|&b| b as char)
                .collect();
            let v = text_value(&field, width).ok_or_else(|| {
                ParseError::new(
                    no,
                    format!("value {} of the row", row.len() + 1),
                    Some(field.trim()),
                    format!(
                        "a number in the {width}-character field at columns {}–{} (or a `*` placeholder for a missing value)",
                        k * width + 1,
                        (k + 1) * width
                    ),
                )
            })?;
            row.push(if width == 10 { f64::from(v as f32) } else { v });
        }
        if row.len() == nc {
            sink(&row, row_line)?;
            row.clear();
        }
    }
    if !row.is_empty() {
        return Err(ParseError::new(
            no,
            "road data",
            Some(&format!(
                "{} of the {nc} values of the row begun on line {row_line}",
                row.len()
            )),
            format!("{nc} values per row (one per `D:` channel): the file is truncated"),
        ));
    }
    Ok(())
}

/// A text field's value: a number, or NaN for a placeholder (`*missing*`,
/// `**unused**`, `NaN`); `None` for anything else (blank included).
fn text_value(field: &str, width: usize) -> Option<f64> {
    let t = field.trim();
    if t.is_empty() || field.chars().count() > width {
        return None;
    }
    if t.starts_with('*') || t.eq_ignore_ascii_case("nan") {
        return Some(f64::NAN);
    }
    number(t)
}

/// The rows of a binary data section, each passed to `sink` (with the data
/// marker's line): big-endian IEEE of `width` bytes, rows of `nc` packed one
/// after the other. With `rows` known (from `REFERENCE_LINE_END_U`) exactly
/// that many rows are read and what follows must be NaN padding, as
/// `crgLoader.c` reads; otherwise the whole rows there are, a trailing partial
/// value ignored (as `ipl_read.m`), the rest of a partial row required to be
/// NaN padding, trailing all-NaN rows dropped.
fn read_binary(
    bytes: &[u8],
    start: usize,
    marker_line: usize,
    nc: usize,
    width: usize,
    rows: Option<usize>,
    sink: &mut RowSink<'_>,
) -> Result<(), ParseError> {
    let data = bytes.get(start..).unwrap_or(&[]);
    let decode = |b: &[u8]| {
        if width == 4 {
            f64::from(f32::from_be_bytes([b[0], b[1], b[2], b[3]]))
        } else {
            f64::from_be_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]])
        }
    };
    let row_bytes = nc * width;
    let nr = match rows {
        Some(nu) => {
            let need = nu.saturating_mul(row_bytes);
            if data.len() < need {
                return Err(ParseError::new(
                    marker_line,
                    "road data",
                    Some(&format!(
                        "{} bytes of binary data after line {marker_line}",
                        data.len()
                    )),
                    format!(
                        "{need} bytes ({nu} rows of {nc} {width}-byte values, as REFERENCE_LINE_START_U, _END_U and _INCREMENT say): the file is truncated"
                    ),
                ));
            }
            // What follows is NaN padding; more numbers mean the u range is short.
            if data[need..]
                .chunks_exact(width)
                .map(decode)
                .any(|v| !v.is_nan())
            {
                return Err(ParseError::new(
                    marker_line,
                    "REFERENCE_LINE_END_U",
                    Some(&format!(
                        "{} bytes of binary data after line {marker_line}",
                        data.len()
                    )),
                    format!(
                        "{need} bytes and NaN padding ({nu} rows of {nc} {width}-byte values, as REFERENCE_LINE_START_U, _END_U and _INCREMENT say): the data holds more rows"
                    ),
                ));
            }
            nu
        }
        None => {
            let values = data.len() / width;
            let full = values / nc;
            let rest = &data[full * row_bytes..values * width];
            if rest.chunks_exact(width).map(decode).any(|v| !v.is_nan()) {
                return Err(ParseError::new(
                    marker_line,
                    "road data",
                    Some(&format!(
                        "{values} values ({full} rows of {nc} and {} more)",
                        values - full * nc
                    )),
                    format!(
                        "whole rows of {nc} values (one per `D:` channel), padded with NaN: the file is truncated"
                    ),
                ));
            }
            let mut nr = full;
            while nr > 0
                && data[(nr - 1) * row_bytes..nr * row_bytes]
                    .chunks_exact(width)
                    .map(decode)
                    .all(f64::is_nan)
            {
                nr -= 1;
            }
            nr
        }
    };
    let mut row = vec![0.0; nc];
    for chunk in data[..nr * row_bytes].chunks_exact(row_bytes) {
        for (v, b) in row.iter_mut().zip(chunk.chunks_exact(width)) {
            *v = decode(b);
        }
        sink(&row, marker_line)?;
    }
    Ok(())
}

#[cfg(test)]
mod unit_tests {
    use super::*;

    #[test]
    fn angles_wrap() {
        use std::f64::consts::PI;
        assert_eq!(wrap_pi(0.1), 0.1);
        assert!((wrap_pi(2.0 * PI - 0.1) + 0.1).abs() < 1e-15);
        assert!((wrap_pi(-2.0 * PI + 0.1) - 0.1).abs() < 1e-15);
        assert_eq!(wrap_pi(PI), PI);
    }

    #[test]
    fn nan_borders() {
        let mut z = [f64::NAN, 1.0, f64::NAN, 3.0, f64::NAN];
        fill_nan(&mut z, 2, 0.5).unwrap();
        assert_eq!(z[0], 1.5);
        assert!(z[2].is_nan());
        assert_eq!(z[4], 3.5);
        assert!(fill_nan(&mut [f64::NAN, f64::NAN], 2, 0.0).is_err());
    }

    #[test]
    fn fields() {
        assert_eq!(text_value(" 0.0111111", 10), Some(0.0111111));
        assert!(text_value("*missing* ", 10).unwrap().is_nan());
        assert!(text_value("**unused**", 10).unwrap().is_nan());
        assert_eq!(text_value("          ", 10), None);
        assert_eq!(text_value("  1.2abc  ", 10), None);
        assert_eq!(text_value("   1.0D-02", 10), Some(0.01));
    }
}
