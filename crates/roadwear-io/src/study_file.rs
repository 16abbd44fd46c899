//! Study files: a full-factorial study (vehicles × roads × speeds ×
//! crossfalls × exponents) in TOML, as `roadwear sweep` runs it.
//!
//! The file (documented in `examples/study.toml`):
//!
//! ```toml
//! speeds_kmh = [60, 80, 100]
//! crossfalls_pct = [0, 2, 4]
//! powers = [4]            # default [4]
//! realizations = 2        # default 1
//! seed = 1                # default 1
//! vehicles = []           # vehicle files, relative to this file; default: Table 3-1
//! [roads]
//! iri_m_per_km = [1, 2, 4]
//! classes = ["B", "C"]
//! gd0_m3 = []
//! files = []              # CSV/ERD profiles, relative to this file
//! [road]                  # synthesis settings (defaults: RoadSpec::default())
//! length_m = 1000
//! lead_in_m = 100
//! dx_m = 0.05
//! waviness = 2
//! track_width_m = 2
//! coherence = "isotropic" # or "independent", "identical"
//! ```
//!
//! Every key is checked; an error is a [`FileError`] on one line naming the
//! file, the line and the key, as the profile and vehicle readers do:
//! `study.toml:2: field `speeds_kmh`: found `-5`, expected speeds from 1 to 250 km/h`.
//! Unknown keys are refused. Vehicle and road files named in the study are
//! read (relative to the study file) and checked here too.

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use roadwear::road::iri::iri_m_per_km;
use roadwear::road::iso8608::ISO_BAND_CYCLES_PER_M;
use roadwear::road::{Coherence, IsoClass, RoadSpec};
use roadwear::study::{MIN_SPEED_KMH, RoadCase, Study, VehicleCase};
use roadwear::vehicle::{Model, Vehicle};
use toml::Spanned;
use toml::de::{DeArray, DeTable, DeValue};

use crate::text::{line_of, one_line, suggestion};
use crate::{FileError, Found, Problem, fmt_f64, profile, vehicle_file};

/// Highest speed of a study, km/h (the simulation's own limit; `roadwear
/// simulate --speed` has the same).
pub const MAX_SPEED_KMH: f64 = roadwear::limits::MAX_SPEED_KMH;
/// Largest damage exponent of a study (as `roadwear simulate --power`).
pub const MAX_POWER: f64 = roadwear::limits::MAX_POWER;
/// Most realizations of the synthetic roads in a study.
pub const MAX_REALIZATIONS: usize = roadwear::limits::MAX_REALIZATIONS;

/// Top-level keys.
const TOP_KEYS: [&str; 8] = [
    "speeds_kmh",
    "crossfalls_pct",
    "powers",
    "realizations",
    "seed",
    "vehicles",
    "roads",
    "road",
];
/// Keys of `[roads]`, in the order their roads are run.
const ROADS_KEYS: [&str; 4] = ["iri_m_per_km", "classes", "gd0_m3", "files"];
/// Keys of `[road]`.
const ROAD_KEYS: [&str; 6] = [
    "length_m",
    "lead_in_m",
    "dx_m",
    "waviness",
    "track_width_m",
    "coherence",
];
/// Largest crossfall magnitude, % (the model's own limit).
const MAX_CROSSFALL_PCT: f64 = roadwear::limits::MAX_CROSSFALL_PCT;
/// Largest IRI level, m/km (beyond any paved or unpaved road).
const MAX_IRI_M_PER_KM: f64 = 100.0;
/// Longest evaluated road, m: a study's road shapes are held a batch at a
/// time, 16 bytes per sample (100 km at 0.05 m: 32 MB each).
const MAX_LENGTH_M: f64 = 100_000.0;
/// Longest lead-in, m.
const MAX_LEAD_IN_M: f64 = 10_000.0;
/// Widest distance between the wheel paths, m (a truck is about 2 m wide).
const MAX_TRACK_WIDTH_M: f64 = 10.0;
/// Longest quoted `found` text.
const FOUND_MAX_CHARS: usize = 60;

/// A field error at `line` (`None`: a missing key, or a default at fault),
/// folded onto one line.
pub(crate) fn field_error(
    line: Option<usize>,
    field: &str,
    found: Found,
    expected: impl Into<String>,
) -> FileError {
    let found = match found {
        Found::Described(s) => Found::Described(one_line(&s)),
        other => other,
    };
    FileError {
        path: None,
        line,
        problem: Problem::Field {
            field: one_line(field),
            found,
            expected: one_line(&expected.into()),
        },
    }
}

/// A short, one-line rendering of source text (quoted when printed).
fn quoted(s: &str) -> Found {
    let s = one_line(s.trim());
    let mut out: String = s.chars().take(FOUND_MAX_CHARS).collect();
    if s.chars().count() > FOUND_MAX_CHARS {
        out.push('…');
    }
    Found::Text(out)
}

/// The key a line sets (`key = …` or `[table]`), for syntax errors.
fn key_on_line(line: &str) -> Option<String> {
    let t = line.trim();
    let key = if let Some(rest) = t.strip_prefix('[') {
        rest.trim_start_matches('[').split(']').next()?.trim()
    } else {
        t.split_once('=')?.0.trim()
    };
    let key = key.trim_matches(|c| c == '"' || c == '\'');
    let bare = !key.is_empty()
        && key
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.');
    bare.then(|| key.to_string())
}

pub(crate) fn syntax_error(text: &str, e: &toml::de::Error) -> FileError {
    let line = e.span().map_or(1, |s| line_of(text, s.start));
    let field = text.lines().nth(line - 1).and_then(key_on_line);
    FileError {
        path: None,
        line: Some(line),
        problem: Problem::Syntax {
            field,
            message: e.message().to_string(),
        },
    }
}

pub(crate) type Value<'i> = Spanned<DeValue<'i>>;

/// A number: a TOML integer or a finite float.
pub(crate) fn as_number(v: &DeValue) -> Option<f64> {
    match v {
        DeValue::Integer(i) => i64::from_str_radix(i.as_str(), i.radix())
            .ok()
            .map(|x| x as f64),
        DeValue::Float(f) => f.as_str().parse::<f64>().ok().filter(|x| x.is_finite()),
        _ => None,
    }
}

/// Reads values of one study text, with their lines.
pub(crate) struct Reader<'a> {
    pub(crate) text: &'a str,
}

impl Reader<'_> {
    pub(crate) fn line(&self, span: Range<usize>) -> usize {
        line_of(self.text, span.start)
    }

    /// The value as written (a table: `a table`).
    pub(crate) fn found(&self, v: &Value) -> Found {
        match v.get_ref() {
            DeValue::Table(_) => Found::Described("a table".to_string()),
            _ => self
                .text
                .get(v.span())
                .filter(|s| !s.trim().is_empty())
                .map_or_else(|| Found::Described("a value".to_string()), quoted),
        }
    }

    pub(crate) fn err(&self, v: &Value, field: &str, expected: impl Into<String>) -> FileError {
        field_error(Some(self.line(v.span())), field, self.found(v), expected)
    }

    /// The entries of `table` in file order as (dotted key, line of the key,
    /// value); an unknown key is an error.
    pub(crate) fn entries<'t, 'i>(
        &self,
        table: &'t DeTable<'i>,
        prefix: &str,
        known: &[&str],
    ) -> Result<Vec<(String, usize, &'t Value<'i>)>, FileError> {
        let mut out: Vec<(usize, String, usize, &'t Value<'i>)> = table
            .iter()
            .map(|(k, v)| {
                (
                    k.span().start,
                    k.get_ref().to_string(),
                    self.line(k.span()),
                    v,
                )
            })
            .collect();
        out.sort_by_key(|e| e.0);
        for (_, key, line, _) in &out {
            if !known.contains(&key.as_str()) {
                return Err(field_error(
                    Some(*line),
                    &format!("{prefix}{key}"),
                    Found::Described("an unknown key".into()),
                    format!(
                        "one of {}{}",
                        known.join(", "),
                        suggestion(key, known.iter().copied())
                    ),
                ));
            }
        }
        Ok(out
            .into_iter()
            .map(|(_, k, l, v)| (format!("{prefix}{k}"), l, v))
            .collect())
    }

    pub(crate) fn table<'t, 'i>(
        &self,
        v: &'t Value<'i>,
        field: &str,
        keys: &[&str],
    ) -> Result<&'t DeTable<'i>, FileError> {
        match v.get_ref() {
            DeValue::Table(t) => Ok(t),
            _ => Err(self.err(
                v,
                field,
                format!("a table [{field}] of {}", keys.join(", ")),
            )),
        }
    }

    pub(crate) fn array<'t, 'i>(
        &self,
        v: &'t Value<'i>,
        field: &str,
        what: &str,
    ) -> Result<&'t DeArray<'i>, FileError> {
        match v.get_ref() {
            DeValue::Array(a) => Ok(a),
            _ => Err(self.err(
                v,
                field,
                format!("an array of {what}, e.g. [{}]", example(field)),
            )),
        }
    }

    /// A non-empty (unless `allow_empty`) array of distinct numbers each passing `ok`.
    pub(crate) fn numbers(
        &self,
        v: &Value,
        field: &str,
        what: &str,
        ok: impl Fn(f64) -> bool,
        allow_empty: bool,
    ) -> Result<Vec<f64>, FileError> {
        let arr = self.array(v, field, what)?;
        if arr.is_empty() && !allow_empty {
            return Err(self.err(v, field, format!("at least one of {what}")));
        }
        let mut out: Vec<f64> = Vec::with_capacity(arr.len());
        for item in arr.iter() {
            let x = as_number(item.get_ref())
                .filter(|&x| ok(x))
                .ok_or_else(|| self.err(item, field, what.to_string()))?;
            if out.contains(&x) {
                return Err(self.err(
                    item,
                    field,
                    format!("distinct {what} (this one is listed twice)"),
                ));
            }
            out.push(x);
        }
        Ok(out)
    }

    /// An array of distinct strings, each with its value (for errors).
    pub(crate) fn strings<'t, 'i>(
        &self,
        v: &'t Value<'i>,
        field: &str,
        what: &str,
    ) -> Result<Vec<(String, &'t Value<'i>)>, FileError> {
        let arr = self.array(v, field, what)?;
        let mut out: Vec<(String, &Value)> = Vec::with_capacity(arr.len());
        for item in arr.iter() {
            let s = item
                .get_ref()
                .as_str()
                .filter(|s| !s.trim().is_empty())
                .ok_or_else(|| self.err(item, field, format!("{what} as quoted strings")))?;
            if out.iter().any(|(x, _)| x == s) {
                return Err(self.err(
                    item,
                    field,
                    format!("distinct {what} (this one is listed twice)"),
                ));
            }
            out.push((s.to_string(), item));
        }
        Ok(out)
    }

    pub(crate) fn number(
        &self,
        v: &Value,
        field: &str,
        what: &str,
        ok: impl Fn(f64) -> bool,
    ) -> Result<f64, FileError> {
        as_number(v.get_ref())
            .filter(|&x| ok(x))
            .ok_or_else(|| self.err(v, field, what.to_string()))
    }

    pub(crate) fn integer(
        &self,
        v: &Value,
        field: &str,
        range: std::ops::RangeInclusive<i64>,
    ) -> Result<i64, FileError> {
        let what = || format!("a whole number from {} to {}", range.start(), range.end());
        match v.get_ref() {
            DeValue::Integer(i) => i64::from_str_radix(i.as_str(), i.radix())
                .ok()
                .filter(|x| range.contains(x))
                .ok_or_else(|| self.err(v, field, what())),
            _ => Err(self.err(v, field, what())),
        }
    }
}

/// An example list for a key, in messages.
fn example(field: &str) -> &'static str {
    match field {
        "speeds_kmh" => "60, 80, 100",
        "crossfalls_pct" => "0, 2, 4",
        "powers" => "4",
        "vehicles" => "\"truck.toml\"",
        "roads.iri_m_per_km" => "1, 2, 4",
        "roads.classes" => "\"B\", \"C\"",
        "roads.gd0_m3" => "6.4e-5",
        "roads.files" => "\"road.csv\"",
        _ => "…",
    }
}

pub(crate) fn missing(field: &str, expected: &str) -> FileError {
    field_error(None, field, Found::Nothing, expected)
}

/// A study file, checked and resolved.
#[derive(Debug, Clone)]
pub struct StudyFile {
    /// The study to run.
    pub study: Study,
    /// Road files by label, as written in the file.
    pub road_files: Vec<String>,
}

/// Read and check the study file `path`; paths in it are relative to its directory.
pub fn load_study(path: &Path) -> Result<StudyFile, FileError> {
    let bytes = std::fs::read(path).map_err(|e| {
        let reason = match e.kind() {
            std::io::ErrorKind::NotFound => "no such file".to_string(),
            std::io::ErrorKind::PermissionDenied => "permission denied".to_string(),
            _ if path.is_dir() => "is a directory, expected a study file (.toml)".to_string(),
            _ => e.to_string(),
        };
        FileError::read(path, reason)
    })?;
    let text = String::from_utf8(bytes).map_err(|_| FileError::read(path, "not UTF-8 text"))?;
    let base = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    parse_study(&text, &base).map_err(|e| e.in_file(path))
}

/// Parse and check a study text; vehicle and road files are read relative to `base`.
pub fn parse_study(text: &str, base: &Path) -> Result<StudyFile, FileError> {
    let root = DeTable::parse(text).map_err(|e| syntax_error(text, &e))?;
    let r = Reader { text };
    let top = r.entries(root.get_ref(), "", &TOP_KEYS)?;
    let get = |k: &str| {
        top.iter()
            .find(|(key, ..)| key == k)
            .map(|(_, line, v)| (*line, *v))
    };

    let speeds_what = format!("speeds from {MIN_SPEED_KMH} to {MAX_SPEED_KMH} km/h");
    let speeds_kmh = match get("speeds_kmh") {
        Some((_, v)) => r.numbers(
            v,
            "speeds_kmh",
            &speeds_what,
            |x| (MIN_SPEED_KMH..=MAX_SPEED_KMH).contains(&x),
            false,
        )?,
        None => {
            return Err(missing(
                "speeds_kmh",
                &format!("an array of {speeds_what}, e.g. [60, 80, 100]"),
            ));
        }
    };
    let cf_what =
        format!("crossfalls within ±{MAX_CROSSFALL_PCT} % (positive: falling to the left)");
    let crossfalls_line = get("crossfalls_pct").map(|(_, v)| r.line(v.span()));
    let crossfalls_pct = match get("crossfalls_pct") {
        Some((_, v)) => r.numbers(
            v,
            "crossfalls_pct",
            &cf_what,
            |x| x.abs() <= MAX_CROSSFALL_PCT,
            false,
        )?,
        None => {
            return Err(missing(
                "crossfalls_pct",
                &format!("an array of {cf_what}, e.g. [0, 2, 4]"),
            ));
        }
    };
    let powers = match get("powers") {
        Some((_, v)) => r.numbers(
            v,
            "powers",
            &format!("force exponents in (0, {MAX_POWER}]"),
            |x| x > 0.0 && x <= MAX_POWER,
            false,
        )?,
        None => vec![4.0],
    };
    let realizations = match get("realizations") {
        Some((_, v)) => r.integer(v, "realizations", 1..=MAX_REALIZATIONS as i64)? as usize,
        None => 1,
    };
    let seed = match get("seed") {
        Some((_, v)) => r.integer(v, "seed", 0..=i64::MAX)? as u64,
        None => RoadSpec::default().seed,
    };

    // [road]: the synthesis settings.
    let mut spec = RoadSpec::default();
    let mut lead_in_line = None;
    if let Some((line, v)) = get("road") {
        let t = r.table(v, "road", &ROAD_KEYS)?;
        let dx_max = 0.5 / spec.band_cycles_per_m.1;
        for (key, _, v) in r.entries(t, "road.", &ROAD_KEYS)? {
            match key.as_str() {
                "road.length_m" => {
                    spec.length_m = r.number(
                        v,
                        &key,
                        &format!("a length in (0, {MAX_LENGTH_M}] m"),
                        |x| x > 0.0 && x <= MAX_LENGTH_M,
                    )?
                }
                "road.lead_in_m" => {
                    spec.lead_in_m = r.number(
                        v,
                        &key,
                        &format!("a length in [0, {MAX_LEAD_IN_M}] m"),
                        |x| (0.0..=MAX_LEAD_IN_M).contains(&x),
                    )?;
                    lead_in_line = Some(r.line(v.span()));
                }
                "road.dx_m" => {
                    spec.dx_m = r.number(
                        v,
                        &key,
                        &format!(
                            "a spacing in (0, {}] m (the synthesis band reaches {} cycles/m)",
                            fmt_f64((dx_max * 1e4).floor() / 1e4),
                            ISO_BAND_CYCLES_PER_M.1
                        ),
                        |x| x > 0.0 && x <= dx_max,
                    )?
                }
                "road.waviness" => {
                    spec.waviness =
                        r.number(v, &key, "a waviness w in (0, 5]", |x| x > 0.0 && x <= 5.0)?
                }
                "road.track_width_m" => {
                    spec.track_width_m = r.number(
                        v,
                        &key,
                        &format!("a distance in [0, {MAX_TRACK_WIDTH_M}] m"),
                        |x| (0.0..=MAX_TRACK_WIDTH_M).contains(&x),
                    )?
                }
                "road.coherence" => {
                    spec.coherence = match v.get_ref().as_str() {
                        Some("isotropic") => Coherence::Isotropic,
                        Some("independent") => Coherence::Independent,
                        Some("identical") => Coherence::Identical,
                        _ => {
                            return Err(r.err(
                                v,
                                &key,
                                "\"isotropic\", \"independent\" or \"identical\"",
                            ));
                        }
                    }
                }
                _ => unreachable!("entries() refuses unknown keys"),
            }
        }
        spec.validate().map_err(|e| {
            field_error(
                Some(line),
                "road",
                Found::Described("settings that cannot make a road".into()),
                format!("valid synthesis settings ({e})"),
            )
        })?;
    }

    // Vehicles.
    let mut vehicles = Vec::new();
    if let Some((_, v)) = get("vehicles") {
        for (name, item) in r.strings(v, "vehicles", "vehicle file paths or presets")? {
            // A file beside the study (either form) wins; else a preset; else the
            // file's own error (no such file).
            let path = base.join(&name);
            let vehicle = match crate::presets::get(&name) {
                Some(p) if !path.exists() => Ok(p),
                _ => vehicle_file::load_vehicle(&path),
            }
            .map_err(|e| {
                r.err(
                    item,
                    "vehicles",
                    format!("a valid vehicle file or a preset ({e})"),
                )
            })?;
            vehicles.push(VehicleCase { name, vehicle });
        }
    }
    if vehicles.is_empty() {
        vehicles.push(VehicleCase {
            name: vehicle_file::PRESET_NAME.to_string(),
            vehicle: Vehicle::default(),
        });
    }
    let max_wheelbase = vehicles
        .iter()
        .map(|v| v.vehicle.length_m())
        .fold(0.0, f64::max);
    if spec.lead_in_m < max_wheelbase {
        return Err(field_error(
            lead_in_line,
            "road.lead_in_m",
            Found::Text(fmt_f64(spec.lead_in_m)),
            format!(
                "at least the longest wheelbase, {} m (the front axle starts that far into the road)",
                fmt_f64(max_wheelbase)
            ),
        ));
    }

    // [roads], in the fixed order of ROADS_KEYS.
    let Some((roads_line, roads_v)) = get("roads") else {
        return Err(missing(
            "roads",
            "a [roads] table with at least one of iri_m_per_km, classes, gd0_m3, files",
        ));
    };
    let t = r.table(roads_v, "roads", &ROADS_KEYS)?;
    let entries = r.entries(t, "roads.", &ROADS_KEYS)?;
    let mut roads = Vec::new();
    let mut road_files = Vec::new();
    for key in ROADS_KEYS {
        let field = format!("roads.{key}");
        let Some((_, _, v)) = entries.iter().find(|(k, ..)| *k == field) else {
            continue;
        };
        match key {
            "iri_m_per_km" => {
                let what = format!("IRI levels in (0, {MAX_IRI_M_PER_KM}] m/km");
                for x in r.numbers(v, &field, &what, |x| x > 0.0 && x <= MAX_IRI_M_PER_KM, true)? {
                    roads.push(RoadCase::Iri(x));
                }
            }
            "classes" => {
                for (s, item) in r.strings(v, &field, "ISO 8608 class letters A..H")? {
                    let c = IsoClass::from_letter(&s)
                        .ok_or_else(|| r.err(item, &field, "an ISO 8608 class letter A..H"))?;
                    if roads.contains(&RoadCase::Class(c)) {
                        return Err(r.err(
                            item,
                            &field,
                            "distinct classes (this one is listed twice)",
                        ));
                    }
                    roads.push(RoadCase::Class(c));
                }
            }
            "gd0_m3" => {
                for g in r.numbers(v, &field, "G_d(n0) values > 0 m³", |x| x > 0.0, true)? {
                    roads.push(RoadCase::Gd0(g));
                }
            }
            "files" => {
                for (name, item) in r.strings(v, &field, "profile file paths")? {
                    let profile = read_road_file(&base.join(&name), &spec, max_wheelbase)
                        .map_err(|why| r.err(item, &field, why))?;
                    road_files.push(name.clone());
                    roads.push(RoadCase::Profile {
                        name,
                        profile: Arc::new(profile),
                    });
                }
            }
            _ => unreachable!("ROADS_KEYS"),
        }
    }
    if roads.is_empty() {
        return Err(field_error(
            Some(roads_line),
            "roads",
            Found::Described("no roads".into()),
            "at least one of iri_m_per_km, classes, gd0_m3, files",
        ));
    }
    // Rows are ordered and grouped by label: labels must differ.
    for (i, a) in roads.iter().enumerate() {
        if roads[..i].iter().any(|b| b.label() == a.label()) {
            return Err(field_error(
                Some(roads_line),
                "roads",
                Found::Described(format!("two roads labelled `{}`", a.label())),
                "roads with distinct labels",
            ));
        }
    }

    // Every vehicle must rest on all its tyres at every crossfall: a tyre that would
    // have to pull is a bad study, named here, not a failed run later.
    for v in &vehicles {
        for &c in &crossfalls_pct {
            let statics = Model::new(&v.vehicle, c).and_then(|m| m.static_state());
            if let Err(e) = statics {
                let why = match e {
                    roadwear::Error::InvalidParameter { value, .. } => value,
                    other => other.to_string(),
                };
                return Err(field_error(
                    crossfalls_line,
                    "crossfalls_pct",
                    Found::Described(fmt_f64(c)),
                    format!(
                        "crossfalls at which every tyre of vehicle `{}` is loaded at rest (at {} % its {why})",
                        v.name,
                        fmt_f64(c)
                    ),
                ));
            }
        }
    }

    Ok(StudyFile {
        study: Study {
            vehicles,
            roads,
            speeds_kmh,
            crossfalls_pct,
            powers,
            realizations,
            seed,
            road_spec: spec,
        },
        road_files,
    })
}

/// Read a road file and check the study can evaluate it: the section after
/// `lead_in_m` (up to `length_m`) must fit before the end less the wheelbase,
/// and its IRI must be computable. The error is the `expected` text.
fn read_road_file(
    path: &Path,
    spec: &RoadSpec,
    wheelbase_m: f64,
) -> Result<roadwear::road::Profile, String> {
    let profile =
        profile::read_profile(path).map_err(|e| format!("a readable profile file ({e})"))?;
    let from = profile.start_m + spec.lead_in_m;
    let to = (from + spec.length_m).min(profile.end_m() - wheelbase_m);
    if to - from < 2.0 * profile.dx_m {
        return Err(format!(
            "a profile longer than road.lead_in_m + the wheelbase ({} m); it is {} m long",
            fmt_f64(spec.lead_in_m + wheelbase_m),
            fmt_f64(profile.end_m() - profile.start_m)
        ));
    }
    profile
        .index_range(from, to)
        .and_then(|(i0, i1)| {
            iri_m_per_km(&profile.left()[i0..=i1], profile.dx_m)?;
            iri_m_per_km(&profile.right()[i0..=i1], profile.dx_m)
        })
        .map_err(|e| format!("a profile whose IRI can be computed ({e})"))?;
    Ok(profile)
}

#[cfg(test)]
mod unit_tests {
    use super::*;

    fn parse(text: &str) -> Result<StudyFile, FileError> {
        parse_study(text, Path::new("."))
    }

    fn err(text: &str) -> String {
        parse(text).unwrap_err().to_string()
    }

    const MINIMAL: &str =
        "speeds_kmh = [80]\ncrossfalls_pct = [0, 2]\n[roads]\niri_m_per_km = [2]\n";

    #[test]
    fn defaults_fill_the_rest() {
        let f = parse(MINIMAL).unwrap();
        let s = &f.study;
        assert_eq!(s.powers, [4.0]);
        assert_eq!(s.realizations, 1);
        assert_eq!(s.seed, 1);
        assert_eq!(s.road_spec, RoadSpec::default());
        assert_eq!(s.vehicles.len(), 1);
        assert_eq!(s.vehicles[0].vehicle, Vehicle::default());
        assert_eq!(s.roads, [RoadCase::Iri(2.0)]);
        assert_eq!(s.row_count(), 2);
    }

    #[test]
    fn every_key_is_read() {
        let text = "speeds_kmh = [60, 80.5]\ncrossfalls_pct = [-1, 0, 2.5]\npowers = [1, 4]\nrealizations = 3\n\
                    seed = 0x10\n[roads]\nclasses = [\"c\", \"B\"]\ngd0_m3 = [1e-6]\niri_m_per_km = [1_0]\n\
                    [road]\nlength_m = 500\nlead_in_m = 50\ndx_m = 0.1\nwaviness = 2.5\ntrack_width_m = 1.8\n\
                    coherence = \"independent\"\n";
        let s = parse(text).unwrap().study;
        assert_eq!(s.speeds_kmh, [60.0, 80.5]);
        assert_eq!(s.crossfalls_pct, [-1.0, 0.0, 2.5]);
        assert_eq!(s.powers, [1.0, 4.0]);
        assert_eq!(s.realizations, 3);
        assert_eq!(s.seed, 16);
        // iri levels first, then classes, then G_d(n0), whatever the order in the file
        assert_eq!(
            s.roads,
            [
                RoadCase::Iri(10.0),
                RoadCase::Class(IsoClass::C),
                RoadCase::Class(IsoClass::B),
                RoadCase::Gd0(1e-6)
            ]
        );
        let r = &s.road_spec;
        assert_eq!(
            (r.length_m, r.lead_in_m, r.dx_m, r.waviness, r.track_width_m),
            (500.0, 50.0, 0.1, 2.5, 1.8)
        );
        assert_eq!(r.coherence, Coherence::Independent);
    }

    #[test]
    fn errors_name_the_line_and_the_key() {
        let cases = [
            (
                "speeds_kmh = [-5]\n",
                "1: field `speeds_kmh`: found `-5`, expected speeds from 1 to 250 km/h",
            ),
            (
                "speeds_kmh = 80\n",
                "1: field `speeds_kmh`: found `80`, expected an array of speeds",
            ),
            (
                "speeds_kmh = []\n",
                "1: field `speeds_kmh`: found `[]`, expected at least one of speeds",
            ),
            (
                "speeds_kmh = [80, 80]\n",
                "1: field `speeds_kmh`: found `80`, expected distinct speeds",
            ),
            (
                "speed_kmh = [80]\n",
                "1: field `speed_kmh`: found an unknown key, expected one of speeds_kmh",
            ),
            ("speed_kmh = [80]\n", "(did you mean `speeds_kmh`?)"),
            (
                "speeds_kmh = [80]\n",
                "field `crossfalls_pct`: found nothing",
            ),
            (
                "speeds_kmh = [80]\ncrossfalls_pct = [30]\n",
                "2: field `crossfalls_pct`: found `30`",
            ),
            (
                "speeds_kmh = [80]\ncrossfalls_pct = [0]\nrealizations = 0\n",
                "3: field `realizations`: found `0`, expected a whole number from 1 to 100000",
            ),
            (
                "speeds_kmh = [80]\ncrossfalls_pct = [0]\nrealizations = 1.5\n",
                "3: field `realizations`: found `1.5`",
            ),
            (
                "speeds_kmh = [80]\ncrossfalls_pct = [0]\nseed = -1\n",
                "3: field `seed`: found `-1`",
            ),
            (
                "speeds_kmh = [80]\ncrossfalls_pct = [0]\npowers = [nan]\n",
                "3: field `powers`: found `nan`",
            ),
            (
                "speeds_kmh = [80]\ncrossfalls_pct = [0]\n",
                "field `roads`: found nothing",
            ),
            (
                "speeds_kmh = [80]\ncrossfalls_pct = [0]\n[roads]\n",
                "3: field `roads`: found no roads",
            ),
            (
                "speeds_kmh = [80]\ncrossfalls_pct = [0]\n[roads]\nclasses = [\"Z\"]\n",
                "4: field `roads.classes`: found `\"Z\"`, expected an ISO 8608 class letter A..H",
            ),
            (
                "speeds_kmh = [80]\ncrossfalls_pct = [0]\n[roads]\nclass = [\"A\"]\n",
                "4: field `roads.class`: found an unknown key",
            ),
            (
                "speeds_kmh = [80]\ncrossfalls_pct = [0]\n[roads]\niri_m_per_km = [0]\n",
                "4: field `roads.iri_m_per_km`: found `0`",
            ),
            (
                "speeds_kmh = [80]\ncrossfalls_pct = [0]\n[roads]\nfiles = [\"nope.csv\"]\n",
                "4: field `roads.files`: found `\"nope.csv\"`, expected a readable profile file (./nope.csv: cannot read: no such file)",
            ),
            (
                "speeds_kmh = [80]\ncrossfalls_pct = [0]\nvehicles = [\"nope.toml\"]\n[roads]\niri_m_per_km = [1]\n",
                "3: field `vehicles`: found `\"nope.toml\"`, expected a valid vehicle file or a preset (./nope.toml: cannot read: no such file)",
            ),
            (
                "speeds_kmh = [80]\ncrossfalls_pct = [0]\n[roads]\niri_m_per_km = [1]\n[road]\ndx_m = 0.2\n",
                "6: field `road.dx_m`: found `0.2`, expected a spacing in (0, 0.1766] m",
            ),
            (
                "speeds_kmh = [80]\ncrossfalls_pct = [0]\n[roads]\niri_m_per_km = [1]\n[road]\nlead_in_m = 1\n",
                "6: field `road.lead_in_m`: found `1`, expected at least the longest wheelbase",
            ),
            (
                "speeds_kmh = [80]\ncrossfalls_pct = [0]\n[roads]\niri_m_per_km = [1]\n[road]\ncoherence = \"full\"\n",
                "6: field `road.coherence`: found `\"full\"`",
            ),
            (
                "speeds_kmh = [80]\ncrossfalls_pct = [0]\nroads = 3\n",
                "3: field `roads`: found `3`, expected a table [roads]",
            ),
            (
                "speeds_kmh = [80, \ncrossfalls_pct = [0]\n",
                "TOML syntax error",
            ),
        ];
        for (text, want) in cases {
            let got = err(text);
            assert!(got.contains(want), "{text:?}\n got: {got}\nwant: {want}");
            assert!(!got.contains('\n'), "{got}");
        }
    }

    #[test]
    fn syntax_errors_name_the_key_on_their_line() {
        match parse("speeds_kmh = [80]\ncrossfalls_pct = [0\n").unwrap_err() {
            FileError {
                line: Some(line),
                problem: Problem::Syntax { .. },
                ..
            } => assert!(line >= 2, "{line}"),
            e => panic!("{e}"),
        }
        assert_eq!(key_on_line("  speeds_kmh = [1"), Some("speeds_kmh".into()));
        assert_eq!(key_on_line("[roads"), Some("roads".into()));
        assert_eq!(key_on_line("= 3"), None);
    }

    #[test]
    fn in_file_prefixes_the_path() {
        let e = parse("speeds_kmh = [-5]\n")
            .unwrap_err()
            .in_file(Path::new("s.toml"));
        assert_eq!(
            e.to_string(),
            "s.toml:1: field `speeds_kmh`: found `-5`, expected speeds from 1 to 250 km/h"
        );
        let e = parse("speeds_kmh = [5]\n")
            .unwrap_err()
            .in_file(Path::new("s.toml"));
        assert!(
            e.to_string()
                .starts_with("s.toml: field `crossfalls_pct`: found nothing"),
            "{e}"
        );
    }
}
