//! Sensitivity files: which vehicle keys to vary, by how much, in which
//! scenario, as `roadwear sensitivity` runs them (documented in
//! `examples/sensitivity.toml`), and the vehicle perturbed by key ([`VaryKey`]).
//!
//! ```toml
//! vehicle = "paper-4x2"     # a preset or a vehicle file (relative to this file)
//! speed_kmh = 80
//! crossfall_pct = 3
//! power = 4                 # default 4
//! iri_m_per_km = 2          # a synthetic road (ISO 8608, isotropic), or road_file = "road.csv"
//! seed = 1                  # first road seed, default 1
//! realizations = 4          # outputs are means over this many roads (seeds seed, seed+1, …)
//! length_m = 1000           # evaluated length, default 1000
//! lead_in_m = 100           # road before the first station, default 100
//! outputs = ["lr_difference_pct", "p95_norm_left", "p95_norm_right"]   # the default
//! method = "both"           # "oat", "morris" or "both" (default)
//! trajectories = 16         # Morris r, default 16
//! levels = 4                # Morris grid levels p (even), default 4
//! morris_seed = 1           # default 1
//! vary_all = "±10%"         # every numeric key of the vehicle, unless [vary] gives it
//! [vary]
//! m_s = "±10%"                                      # relative step (flat key of the paper's truck)
//! "units[0].axles[1].spring_n_per_m" = { step = 50000 }   # absolute step (quoted: a path)
//! "units[0].cg_height_m" = { range = [1.2, 1.6] }   # a range around the vehicle's own value
//! ```
//!
//! A key is a path into the units form of VEHICLE_FILE.md (`cornering_coefficient_per_rad`,
//! `units[u].<key>`, `units[u].axles[j].<key>`, `couplings[n].<key>`), or, for a vehicle
//! of the paper's flat layout, one of the 32 flat keys (`m_s`, `k_r`, …; they set the
//! units form as `Vehicle::from(&VehicleParams)` does, e.g. `h1f` moves the roll
//! axis too). The spring of an axle in a load-sharing group sets every spring of its
//! group (the file requires them equal). Counts (`tyres_per_side`) and names are
//! not varied; `vary_all` takes every other number the vehicle has (the flat keys
//! for a flat vehicle), skipping keys that are 0 (a relative step moves nothing)
//! and the springs of a group after its first axle.
//!
//! Every key is checked; each factor's low and high vehicles must be valid
//! (VEHICLE_FILE.md's checks and statics) here, so a bad step is an error on its
//! own line: `sens.toml:12: field `vary.m_x`: found an unknown key, expected a
//! vehicle key (did you mean `m_s`?)`.

use std::path::{Path, PathBuf};

use roadwear::limits::{MAX_CROSSFALL_PCT, MAX_POWER, SPEED_RANGE_KMH};
use roadwear::sensitivity::{
    DEFAULT_LEVELS, DEFAULT_TRAJECTORIES, Factor, MAX_LEVELS, MAX_TRAJECTORIES,
};
use roadwear::vehicle::{Vehicle, VehicleParams};
use toml::de::{DeTable, DeValue};

use crate::study_file::{Reader, Value, field_error, missing, syntax_error};
use crate::text::suggestion;
use crate::{FileError, Found, fmt_f64, vehicle_file};

const TOP_KEYS: [&str; 18] = [
    "vehicle",
    "speed_kmh",
    "crossfall_pct",
    "power",
    "iri_m_per_km",
    "road_file",
    "seed",
    "realizations",
    "length_m",
    "lead_in_m",
    "outputs",
    "method",
    "trajectories",
    "levels",
    "morris_seed",
    "vary_all",
    "vary",
    "name",
];
/// The outputs when the file names none.
pub const DEFAULT_OUTPUTS: [&str; 3] = ["lr_difference_pct", "p95_norm_left", "p95_norm_right"];
/// Most road realizations per design point.
pub const MAX_REALIZATIONS: usize = 1000;

/// Which methods a file asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Methods {
    /// One at a time: elasticities and the tornado.
    pub oat: bool,
    /// Morris elementary effects.
    pub morris: bool,
}

/// The road every design point runs on.
#[derive(Debug, Clone, PartialEq)]
pub enum SensRoad {
    /// ISO 8608 roads scaled to this IRI, m/km, one per seed.
    Iri(f64),
    /// A profile file (one road; `realizations` must be 1).
    File(PathBuf),
}

/// One vehicle key to vary: what it sets.
#[derive(Debug, Clone, PartialEq)]
pub enum VaryKey {
    /// A flat-form key of the paper's layout (`m_s`).
    Flat(String),
    /// A path into the units form (`units[0].axles[1].spring_n_per_m`), with the
    /// other springs of its load-sharing group (set together with it).
    Path {
        /// The path as written.
        path: String,
        /// Paths of the rest of its load-sharing group (springs only).
        group: Vec<String>,
    },
}

impl VaryKey {
    /// The key as the outputs name it.
    pub fn name(&self) -> &str {
        match self {
            VaryKey::Flat(k) => k,
            VaryKey::Path { path, .. } => path,
        }
    }
}

/// A sensitivity file, checked.
#[derive(Debug, Clone)]
pub struct SensitivityFile {
    /// The vehicle as written (preset name or path).
    pub vehicle_name: String,
    /// The baseline vehicle.
    pub vehicle: Vehicle,
    /// Speed, km/h.
    pub speed_kmh: f64,
    /// Crossfall, %.
    pub crossfall_pct: f64,
    /// Force exponent.
    pub power: f64,
    /// The road.
    pub road: SensRoad,
    /// First road seed.
    pub seed: u64,
    /// Roads averaged per design point.
    pub realizations: usize,
    /// Evaluated length, m.
    pub length_m: f64,
    /// Lead-in, m.
    pub lead_in_m: f64,
    /// Criteria names (of `Criteria::values`).
    pub outputs: Vec<String>,
    /// Methods.
    pub methods: Methods,
    /// Morris trajectories.
    pub trajectories: usize,
    /// Morris grid levels.
    pub levels: usize,
    /// Morris seed.
    pub morris_seed: u64,
    /// The keys, in file order (then `vary_all`'s in the vehicle's order).
    pub keys: Vec<VaryKey>,
    /// Each key's baseline and range.
    pub factors: Vec<Factor>,
}

/// Read and check the sensitivity file `path`; paths in it are relative to its directory.
pub fn load_sensitivity(path: &Path) -> Result<SensitivityFile, FileError> {
    let text = vehicle_file::read_text(path)?;
    let base = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    parse_sensitivity(&text, &base).map_err(|e| e.in_file(path))
}

/// How a key is varied, as written.
#[derive(Debug, Clone, Copy)]
enum Step {
    Relative(f64),
    Absolute(f64),
    Range(f64, f64),
}

/// `"±10%"` / `"+-10 %"` as 0.1.
fn relative_step(s: &str) -> Option<f64> {
    let t = s.trim();
    let t = t.strip_prefix('±').or_else(|| t.strip_prefix("+-"))?;
    let t = t.trim().strip_suffix('%')?.trim();
    t.parse::<f64>()
        .ok()
        .filter(|x| x.is_finite() && *x > 0.0 && *x < 100.0)
        .map(|x| x / 100.0)
}

const STEP_WHAT: &str = "a relative step \"±10%\" (under 100 %), { step = … } (> 0, the key's units) or { range = [low, high] } around the vehicle's value";

fn read_step(r: &Reader<'_>, v: &Value<'_>, field: &str) -> Result<Step, FileError> {
    match v.get_ref() {
        DeValue::String(s) => relative_step(s)
            .map(Step::Relative)
            .ok_or_else(|| r.err(v, field, STEP_WHAT)),
        DeValue::Table(t) => {
            let entries = r.entries(t, &format!("{field}."), &["step", "range"])?;
            match entries.as_slice() {
                [(k, _, x)] if k.ends_with(".step") => r
                    .number(x, k, "a step > 0 in the key's units", |s| s > 0.0)
                    .map(Step::Absolute),
                [(k, _, x)] => {
                    let xs = r.numbers(x, k, "two numbers low < high", |_| true, false)?;
                    match xs.as_slice() {
                        [lo, hi] if lo < hi => Ok(Step::Range(*lo, *hi)),
                        _ => Err(r.err(x, k, "[low, high] with low < high")),
                    }
                }
                _ => Err(r.err(v, field, STEP_WHAT)),
            }
        }
        _ => Err(r.err(v, field, STEP_WHAT)),
    }
}

/// The unit of a vehicle key, as a person writes it (`kg`, `N/m`; `-` for a ratio):
/// from a path's suffix (VEHICLE_FILE.md names every key with its unit) or the
/// flat form's Table 3-1.
pub fn key_unit(key: &str) -> &'static str {
    let leaf = key.rsplit('.').next().unwrap_or(key);
    const SUFFIXES: [(&str, &str); 10] = [
        ("_n_m_per_rad", "N·m/rad"),
        ("_n_s_per_m", "N·s/m"),
        ("_n_per_m", "N/m"),
        ("_m_per_s", "m/s"),
        ("_kg_m2", "kg·m²"),
        ("_per_rad", "1/rad"),
        ("_kg", "kg"),
        ("_n", "N"),
        ("_m", "m"),
        ("_slope", "-"),
    ];
    if let Some((_, u)) = SUFFIXES.iter().find(|(s, _)| leaf.ends_with(s)) {
        return u;
    }
    match leaf {
        "c_c" => "1/rad",
        k if k.starts_with("m_") => "kg",
        k if k.starts_with("i_") => "kg·m²",
        k if k.starts_with("k_") => "N/m",
        k if k.starts_with("c_") => "N·s/m",
        k if k.starts_with("r_") => "N·m/rad",
        "a" | "b" | "h" | "e_s" => "m",
        k if ["t_", "s_", "h1", "h2", "l_"]
            .iter()
            .any(|p| k.starts_with(p)) =>
        {
            "m"
        }
        _ => "",
    }
}

/// The vehicle's numeric keys: flat keys for a flat vehicle (if `flat`), else the
/// units-form paths of every float, in order.
pub fn numeric_keys(vehicle: &Vehicle, flat: bool) -> Vec<String> {
    if flat && let Some(p) = vehicle_file::as_flat(vehicle) {
        return match toml::Table::try_from(&p) {
            Ok(t) => t.keys().cloned().collect::<Vec<_>>(),
            Err(_) => Vec::new(),
        }
        .into_iter()
        .collect();
    }
    let mut out = Vec::new();
    if let Ok(t) = toml::Table::try_from(vehicle) {
        leaves(&toml::Value::Table(t), "", &mut out);
    }
    out
}

fn leaves(v: &toml::Value, at: &str, out: &mut Vec<String>) {
    match v {
        toml::Value::Float(_) => out.push(at.to_string()),
        toml::Value::Table(t) => {
            for (k, x) in t {
                let p = if at.is_empty() {
                    k.clone()
                } else {
                    format!("{at}.{k}")
                };
                leaves(x, &p, out);
            }
        }
        toml::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                leaves(x, &format!("{at}[{i}]"), out);
            }
        }
        _ => {}
    }
}

/// The flat keys in Table 3-1's order (VehicleParams' fields).
fn flat_keys() -> Vec<String> {
    // Field order of the struct; serde's serializer keeps it.
    let mut out = Vec::new();
    if let Ok(toml::Value::Table(t)) = toml::Value::try_from(VehicleParams::default()) {
        out.extend(t.keys().cloned());
    }
    out
}

/// Walk `path` (`units[0].axles[1].k`) in `v`, mutably.
fn walk<'v>(v: &'v mut toml::Value, path: &str) -> Option<&'v mut toml::Value> {
    let mut cur = v;
    for part in path.split('.') {
        let (name, idx) = match part.split_once('[') {
            Some((n, rest)) => (n, Some(rest.strip_suffix(']')?.parse::<usize>().ok()?)),
            None => (part, None),
        };
        cur = cur.as_table_mut()?.get_mut(name)?;
        if let Some(i) = idx {
            cur = cur.as_array_mut()?.get_mut(i)?;
        }
    }
    Some(cur)
}

/// `base` with each key set to its value (flat keys first, then paths; a group
/// spring sets its whole group); not yet validated.
pub fn perturb(base: &Vehicle, keys: &[VaryKey], values: &[f64]) -> Result<Vehicle, String> {
    let mut vehicle = base.clone();
    let flat: Vec<(&str, f64)> = keys
        .iter()
        .zip(values)
        .filter_map(|(k, &x)| match k {
            VaryKey::Flat(n) => Some((n.as_str(), x)),
            VaryKey::Path { .. } => None,
        })
        .collect();
    if !flat.is_empty() {
        let p = vehicle_file::as_flat(&vehicle)
            .ok_or("flat keys on a vehicle that is not the flat layout")?;
        let mut t = toml::Value::try_from(p).map_err(|e| e.to_string())?;
        for (k, x) in flat {
            *walk(&mut t, k).ok_or_else(|| format!("no flat key `{k}`"))? = toml::Value::Float(x);
        }
        let p: VehicleParams = t.try_into().map_err(|e: toml::de::Error| e.to_string())?;
        let named = Vehicle::from(&p);
        // Keep the names of the baseline (units and axles).
        let mut v = named;
        v.name = vehicle.name.clone();
        v.units[0].name = vehicle.units[0].name.clone();
        for (a, b) in v.units[0].axles.iter_mut().zip(&vehicle.units[0].axles) {
            a.name = b.name.clone();
        }
        vehicle = v;
    }
    let mut t = toml::Value::try_from(&vehicle).map_err(|e| e.to_string())?;
    for (k, &x) in keys.iter().zip(values) {
        if let VaryKey::Path { path, group } = k {
            for p in std::iter::once(path).chain(group) {
                *walk(&mut t, p).ok_or_else(|| format!("no key `{p}` in the vehicle"))? =
                    toml::Value::Float(x);
            }
        }
    }
    t.try_into().map_err(|e: toml::de::Error| e.to_string())
}

/// `vehicle`'s value of a key.
fn value_of(vehicle: &Vehicle, key: &VaryKey) -> Option<f64> {
    let mut t = match key {
        VaryKey::Flat(_) => toml::Value::try_from(vehicle_file::as_flat(vehicle)?).ok()?,
        VaryKey::Path { .. } => toml::Value::try_from(vehicle).ok()?,
    };
    walk(&mut t, key.name())?.as_float()
}

/// The key `name` of `vehicle`, resolved (with its group), or why not.
fn resolve_key(vehicle: &Vehicle, name: &str, flat_ok: bool) -> Result<VaryKey, String> {
    let flat = flat_keys();
    if flat.iter().any(|k| k == name) {
        return if flat_ok {
            Ok(VaryKey::Flat(name.to_string()))
        } else {
            Err(format!(
                "a key of this vehicle's units form: `{name}` is a flat-form key of the paper's 4x2, and this vehicle is not that layout (keys are paths such as units[0].mass_kg)"
            ))
        };
    }
    let paths = numeric_keys(vehicle, false);
    if let Ok(mut t) = toml::Value::try_from(vehicle)
        && let Some(v) = walk(&mut t, name)
        && !v.is_float()
    {
        return Err(format!(
            "a continuous numeric key: `{name}` is {}, which is not varied",
            if v.is_integer() {
                "a count"
            } else {
                "not a number"
            }
        ));
    }
    if !paths.iter().any(|k| k == name) {
        let known: Vec<&str> = paths
            .iter()
            .map(String::as_str)
            .chain(flat.iter().map(String::as_str).filter(|_| flat_ok))
            .collect();
        return Err(format!(
            "a numeric key of the vehicle ({} paths such as units[0].mass_kg{}){}",
            paths.len(),
            if flat_ok {
                ", or a flat key such as m_s"
            } else {
                ""
            },
            suggestion(name, known.iter().copied())
        ));
    }
    // A group's spring: every member's.
    let mut group = Vec::new();
    if let Some(rest) = name.strip_prefix("units[")
        && let Some((u, rest)) = rest.split_once("].axles[")
        && let Some((j, "spring_n_per_m")) = rest.split_once("].")
        && let (Ok(u), Ok(j)) = (u.parse::<usize>(), j.parse::<usize>())
    {
        let axles = &vehicle.units[u].axles;
        let g = &axles[j].load_sharing_group;
        if !g.is_empty() {
            for (m, a) in axles.iter().enumerate() {
                if m != j && &a.load_sharing_group == g {
                    group.push(format!("units[{u}].axles[{m}].spring_n_per_m"));
                }
            }
        }
    }
    Ok(VaryKey::Path {
        path: name.to_string(),
        group,
    })
}

/// The factor of `key` at `step`, with its low and high vehicles checked.
fn factor_of(vehicle: &Vehicle, key: &VaryKey, step: Step) -> Result<Factor, String> {
    let name = key.name();
    let base = value_of(vehicle, key).ok_or_else(|| format!("a key the vehicle has (`{name}`)"))?;
    let f = match step {
        Step::Relative(frac) => {
            if base == 0.0 {
                return Err(format!(
                    "an absolute step or a range: the vehicle's {name} is 0, which a relative step does not move"
                ));
            }
            Factor::relative(name, base, frac)
        }
        Step::Absolute(s) => Factor::step(name, base, s),
        Step::Range(lo, hi) => Factor::range(name, base, lo, hi),
    };
    for x in [f.low, f.high] {
        let v = perturb(vehicle, std::slice::from_ref(key), &[x])?;
        v.validate()
            .map_err(|e| e.to_string())
            .and_then(|()| vehicle_file::check_statics(&v).map_err(|e| e.to_string()))
            .map_err(|why| {
                format!(
                    "a step that keeps the vehicle valid (with {name} = {}: {why})",
                    fmt_f64(x)
                )
            })?;
    }
    Ok(f)
}

/// Parse and check a sensitivity text; the vehicle and road files are relative to `base`.
pub fn parse_sensitivity(text: &str, base: &Path) -> Result<SensitivityFile, FileError> {
    let root = DeTable::parse(text).map_err(|e| syntax_error(text, &e))?;
    let r = Reader { text };
    let top = r.entries(root.get_ref(), "", &TOP_KEYS)?;
    let get = |k: &str| top.iter().find(|(key, ..)| key == k).map(|(_, _, v)| *v);

    let (vehicle_name, vehicle) = match get("vehicle") {
        Some(v) => {
            let name = v
                .get_ref()
                .as_str()
                .filter(|s| !s.trim().is_empty())
                .ok_or_else(|| {
                    r.err(
                        v,
                        "vehicle",
                        "a vehicle file or a preset as a quoted string",
                    )
                })?
                .to_string();
            let path = base.join(&name);
            let vehicle = match crate::presets::get(&name) {
                Some(p) if !path.exists() => Ok(p),
                _ => vehicle_file::load_vehicle(&path),
            }
            .map_err(|e| {
                r.err(
                    v,
                    "vehicle",
                    format!("a valid vehicle file or a preset ({e})"),
                )
            })?;
            (name, vehicle)
        }
        None => (vehicle_file::PRESET_NAME.to_string(), Vehicle::default()),
    };
    let (lo, hi) = SPEED_RANGE_KMH;
    let speed_kmh = match get("speed_kmh") {
        Some(v) => r.number(
            v,
            "speed_kmh",
            &format!("a speed from {lo} to {hi} km/h"),
            |x| (lo..=hi).contains(&x),
        )?,
        None => 80.0,
    };
    let crossfall_pct = match get("crossfall_pct") {
        Some(v) => r.number(
            v,
            "crossfall_pct",
            &format!("a crossfall within ±{MAX_CROSSFALL_PCT} % (positive: falling to the left)"),
            |x| x.abs() <= MAX_CROSSFALL_PCT,
        )?,
        None => 0.0,
    };
    let power = match get("power") {
        Some(v) => r.number(
            v,
            "power",
            &format!("a force exponent in (0, {MAX_POWER}]"),
            |x| x > 0.0 && x <= MAX_POWER,
        )?,
        None => 4.0,
    };
    let seed = match get("seed") {
        Some(v) => r.integer(v, "seed", 0..=i64::MAX)? as u64,
        None => 1,
    };
    let realizations = match get("realizations") {
        Some(v) => r.integer(v, "realizations", 1..=MAX_REALIZATIONS as i64)? as usize,
        None => 1,
    };
    let road = match (get("iri_m_per_km"), get("road_file")) {
        (Some(a), Some(_)) => {
            return Err(r.err(
                a,
                "iri_m_per_km",
                "either iri_m_per_km or road_file, not both",
            ));
        }
        (Some(v), None) => {
            SensRoad::Iri(r.number(v, "iri_m_per_km", "an IRI in (0, 100] m/km", |x| {
                x > 0.0 && x <= 100.0
            })?)
        }
        (None, Some(v)) => {
            let name = v
                .get_ref()
                .as_str()
                .filter(|s| !s.trim().is_empty())
                .ok_or_else(|| r.err(v, "road_file", "a profile file as a quoted string"))?;
            if realizations > 1 {
                return Err(r.err(
                    v,
                    "road_file",
                    "a synthetic road (iri_m_per_km) with realizations > 1; a road file is one road",
                ));
            }
            let path = base.join(name);
            if !path.is_file() {
                return Err(r.err(
                    v,
                    "road_file",
                    format!(
                        "an existing profile file ({}: no such file)",
                        path.display()
                    ),
                ));
            }
            SensRoad::File(path)
        }
        (None, None) => {
            return Err(missing(
                "iri_m_per_km",
                "a road: iri_m_per_km = 2 (synthetic, ISO 8608) or road_file = \"road.csv\"",
            ));
        }
    };
    let length_m = match get("length_m") {
        Some(v) => r.number(v, "length_m", "a length in (0, 100000] m", |x| {
            x > 0.0 && x <= 100_000.0
        })?,
        None => roadwear::limits::LENGTH_M,
    };
    let lead_in_m = match get("lead_in_m") {
        Some(v) => {
            let w = vehicle.length_m();
            r.number(
                v,
                "lead_in_m",
                &format!(
                    "a lead-in from the vehicle's length, {} m, to 10000 m",
                    fmt_f64(w)
                ),
                |x| x >= w && x <= 10_000.0,
            )?
        }
        None => roadwear::limits::LEAD_IN_M,
    };

    let wheels = vehicle.wheel_names();
    let known: Vec<String> =
        roadwear::damage::Criteria::values(&dummy_criteria(wheels.len()), &wheels)
            .into_iter()
            .map(|(k, _)| k)
            .filter(|k| k != "power")
            .collect();
    let outputs = match get("outputs") {
        Some(v) => {
            let mut out = Vec::new();
            for (s, item) in r.strings(v, "outputs", "criteria names")? {
                if !known.contains(&s) {
                    return Err(r.err(
                        item,
                        "outputs",
                        format!(
                            "a criterion of this vehicle's runs, one of {}{}",
                            known.join(", "),
                            suggestion(&s, known.iter().map(String::as_str))
                        ),
                    ));
                }
                out.push(s);
            }
            if out.is_empty() {
                return Err(r.err(v, "outputs", "at least one criterion name"));
            }
            out
        }
        None => DEFAULT_OUTPUTS.iter().map(|s| s.to_string()).collect(),
    };
    let methods = match get("method") {
        Some(v) => match v.get_ref().as_str() {
            Some("oat") => Methods {
                oat: true,
                morris: false,
            },
            Some("morris") => Methods {
                oat: false,
                morris: true,
            },
            Some("both") => Methods {
                oat: true,
                morris: true,
            },
            _ => return Err(r.err(v, "method", "\"oat\", \"morris\" or \"both\"")),
        },
        None => Methods {
            oat: true,
            morris: true,
        },
    };
    let trajectories = match get("trajectories") {
        Some(v) => r.integer(v, "trajectories", 2..=MAX_TRAJECTORIES as i64)? as usize,
        None => DEFAULT_TRAJECTORIES,
    };
    let levels = match get("levels") {
        Some(v) => {
            let l = r.integer(v, "levels", 2..=MAX_LEVELS as i64)?;
            if l % 2 != 0 {
                return Err(r.err(v, "levels", "an even number of grid levels (4, 6, 8, …)"));
            }
            l as usize
        }
        None => DEFAULT_LEVELS,
    };
    let morris_seed = match get("morris_seed") {
        Some(v) => r.integer(v, "morris_seed", 0..=i64::MAX)? as u64,
        None => 1,
    };

    // [vary], then vary_all for the keys it does not name.
    let flat_ok = vehicle_file::as_flat(&vehicle).is_some();
    let mut keys: Vec<VaryKey> = Vec::new();
    let mut factors = Vec::new();
    let mut taken: Vec<String> = Vec::new();
    if let Some(v) = get("vary") {
        let DeValue::Table(t) = v.get_ref() else {
            return Err(r.err(v, "vary", "a table [vary] of vehicle keys and their steps"));
        };
        let mut entries: Vec<_> = t.iter().collect();
        entries.sort_by_key(|(k, _)| k.span().start);
        for (k, x) in entries {
            let name = k.get_ref().to_string();
            let field = format!("vary.{name}");
            let line = r.line(k.span());
            let key = resolve_key(&vehicle, &name, flat_ok).map_err(|why| {
                field_error(
                    Some(line),
                    &field,
                    Found::Described("an unknown key".into()),
                    why,
                )
            })?;
            let step = read_step(&r, x, &field)?;
            let set: Vec<&String> = match &key {
                VaryKey::Path { path, group } => std::iter::once(path).chain(group).collect(),
                VaryKey::Flat(n) => vec![n],
            };
            if let Some(dup) = set.iter().find(|s| taken.contains(s)) {
                return Err(field_error(
                    Some(line),
                    &field,
                    Found::Text(name.clone()),
                    format!(
                        "each key varied once ({dup} is varied already, by this key's load-sharing group or an earlier line)"
                    ),
                ));
            }
            let f = factor_of(&vehicle, &key, step).map_err(|why| r.err(x, &field, why))?;
            taken.extend(set.into_iter().cloned());
            keys.push(key);
            factors.push(f);
        }
    }
    if let Some(v) = get("vary_all") {
        let frac = v
            .get_ref()
            .as_str()
            .and_then(relative_step)
            .ok_or_else(|| {
                r.err(
                    v,
                    "vary_all",
                    "a relative step such as \"±10%\" (under 100 %)",
                )
            })?;
        for name in numeric_keys(&vehicle, flat_ok) {
            if taken.contains(&name) {
                continue;
            }
            let Ok(key) = resolve_key(&vehicle, &name, flat_ok) else {
                continue;
            };
            if value_of(&vehicle, &key) == Some(0.0) {
                continue;
            }
            if let VaryKey::Path { group, .. } = &key
                && group.iter().any(|g| taken.contains(g))
            {
                continue;
            }
            let f = factor_of(&vehicle, &key, Step::Relative(frac)).map_err(|why| {
                r.err(
                    v,
                    "vary_all",
                    format!("{why}; give this key its own step in [vary]"),
                )
            })?;
            if let VaryKey::Path { path, group } = &key {
                taken.push(path.clone());
                taken.extend(group.iter().cloned());
            } else {
                taken.push(name.clone());
            }
            keys.push(key);
            factors.push(f);
        }
    }
    if keys.is_empty() {
        return Err(missing(
            "vary",
            "a [vary] table of vehicle keys (e.g. m_s = \"±10%\") or vary_all = \"±10%\"",
        ));
    }
    Ok(SensitivityFile {
        vehicle_name,
        vehicle,
        speed_kmh,
        crossfall_pct,
        power,
        road,
        seed,
        realizations,
        length_m,
        lead_in_m,
        outputs,
        methods,
        trajectories,
        levels,
        morris_seed,
        keys,
        factors,
    })
}

/// Criteria with `n` wheels, for their names only.
fn dummy_criteria(n: usize) -> roadwear::damage::Criteria {
    roadwear::damage::Criteria {
        power: 4.0,
        static_aggregate_zero_crossfall: 0.0,
        static_aggregate_zero_crossfall_right: 0.0,
        static_aggregate_left: 0.0,
        static_aggregate_right: 0.0,
        p95_left: 0.0,
        p95_right: 0.0,
        p95_norm_left: 0.0,
        p95_norm_right: 0.0,
        lr_difference_pct: 0.0,
        dafc_left: 0.0,
        dafc_right: 0.0,
        dlc: vec![0.0; n],
        mean_force_n: vec![0.0; n],
        static_lef_left: 0.0,
        static_lef_right: 0.0,
        liftoff_fraction: 0.0,
    }
}

#[cfg(test)]
mod unit_tests {
    use super::*;

    fn parse(text: &str) -> Result<SensitivityFile, FileError> {
        parse_sensitivity(text, Path::new("."))
    }

    #[test]
    fn keys_have_units() {
        assert_eq!(key_unit("units[0].axles[1].spring_n_per_m"), "N/m");
        assert_eq!(key_unit("units[0].roll_inertia_kg_m2"), "kg·m²");
        assert_eq!(
            key_unit("couplings[0].roll_stiffness_n_m_per_rad"),
            "N·m/rad"
        );
        assert_eq!(key_unit("units[0].axles[0].damping_n_s_per_m"), "N·s/m");
        assert_eq!(key_unit("units[0].axles[0].friction_n"), "N");
        assert_eq!(key_unit("cornering_coefficient_per_rad"), "1/rad");
        assert_eq!(key_unit("units[0].roll_axis_slope"), "-");
        for (k, u) in [
            ("m_s", "kg"),
            ("k_tf", "N/m"),
            ("c_r", "N·s/m"),
            ("c_c", "1/rad"),
            ("i_sp", "kg·m²"),
            ("r_f", "N·m/rad"),
            ("h1f", "m"),
            ("t_r", "m"),
            ("l_f", "m"),
            ("e_s", "m"),
            ("b", "m"),
        ] {
            assert_eq!(key_unit(k), u, "{k}");
        }
        // Every flat key and every path of a preset has one.
        for k in flat_keys() {
            assert!(!key_unit(&k).is_empty(), "{k}");
        }
        for k in numeric_keys(&crate::presets::get("b-double").unwrap(), false) {
            assert!(!key_unit(&k).is_empty(), "{k}");
        }
    }

    #[test]
    fn relative_steps_read() {
        assert_eq!(relative_step("±10%"), Some(0.1));
        assert_eq!(relative_step("+- 5 %"), Some(0.05));
        assert_eq!(relative_step("10%"), None);
        assert_eq!(relative_step("±100%"), None);
    }

    #[test]
    fn keys_of_both_forms_resolve() {
        let f = parse(
            "iri_m_per_km = 2\n[vary]\nm_s = \"±10%\"\n\"units[0].axles[1].spring_n_per_m\" = { step = 50000 }\nh = { range = [1.3, 1.5] }\n",
        )
        .unwrap();
        assert_eq!(f.keys.len(), 3);
        assert_eq!(f.factors[0].low, 0.9 * f.vehicle.units[0].mass_kg);
        assert_eq!(f.factors[1].high, f.factors[1].base + 50_000.0);
        assert_eq!((f.factors[2].low, f.factors[2].high), (1.3, 1.5));
        assert_eq!(f.outputs, DEFAULT_OUTPUTS);
        // Setting m_s by its flat key is setting units[0].mass_kg.
        let v = perturb(&f.vehicle, &f.keys[..1], &[17_000.0]).unwrap();
        assert_eq!(v.units[0].mass_kg, 17_000.0);
        let w = perturb(
            &f.vehicle,
            &[VaryKey::Path {
                path: "units[0].mass_kg".into(),
                group: vec![],
            }],
            &[17_000.0],
        )
        .unwrap();
        assert_eq!(v, w);
    }

    #[test]
    fn a_group_spring_sets_its_group() {
        let f = parse(
            "vehicle = \"rigid-6x4\"\niri_m_per_km = 2\n[vary]\n\"units[0].axles[1].spring_n_per_m\" = \"±10%\"\n",
        )
        .unwrap();
        let VaryKey::Path { group, .. } = &f.keys[0] else {
            panic!()
        };
        assert_eq!(group, &["units[0].axles[2].spring_n_per_m"]);
        let v = perturb(&f.vehicle, &f.keys, &[1e6]).unwrap();
        assert_eq!(v.units[0].axles[1].spring_n_per_m, 1e6);
        assert_eq!(v.units[0].axles[2].spring_n_per_m, 1e6);
        v.validate().unwrap();
        // The other spring of the group is then taken.
        let e = parse(
            "vehicle = \"rigid-6x4\"\niri_m_per_km = 2\n[vary]\n\"units[0].axles[1].spring_n_per_m\" = \"±10%\"\n\"units[0].axles[2].spring_n_per_m\" = \"±5%\"\n",
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with("5: field `vary.units[0].axles[2].spring_n_per_m`"),
            "{e}"
        );
    }

    #[test]
    fn vary_all_takes_every_nonzero_number() {
        let f = parse("iri_m_per_km = 2\nvary_all = \"±10%\"\n").unwrap();
        // The 32 flat keys less e_s = 0 (and c_tf = c_tr = 0 if zero).
        assert!(f.keys.iter().all(|k| matches!(k, VaryKey::Flat(_))));
        assert!(f.keys.len() >= 25 && f.keys.len() < 32, "{}", f.keys.len());
        assert!(!f.keys.iter().any(|k| k.name() == "e_s"));
        let g =
            parse("vehicle = \"tractor-semitrailer-3s3\"\niri_m_per_km = 2\nvary_all = \"±5%\"\n")
                .unwrap();
        assert!(
            g.keys
                .iter()
                .any(|k| k.name() == "couplings[0].roll_stiffness_n_m_per_rad")
        );
    }

    #[test]
    fn errors_name_the_line_and_the_key() {
        let cases = [
            (
                "iri_m_per_km = 2\n[vary]\nm_x = \"±10%\"\n",
                "3: field `vary.m_x`: found an unknown key, expected a numeric key of the vehicle",
            ),
            (
                "iri_m_per_km = 2\n[vary]\nm_x = \"±10%\"\n",
                "(did you mean `m_s`?)",
            ),
            (
                "iri_m_per_km = 2\n[vary]\n\"units[0].mass_k\" = \"±10%\"\n",
                "(did you mean `units[0].mass_kg`?)",
            ),
            (
                "iri_m_per_km = 2\n[vary]\nm_s = \"10%\"\n",
                "3: field `vary.m_s`: found `\"10%\"`, expected a relative step",
            ),
            (
                "iri_m_per_km = 2\n[vary]\nm_s = { step = -1 }\n",
                "3: field `vary.m_s.step`: found `-1`",
            ),
            (
                "iri_m_per_km = 2\n[vary]\nm_s = { range = [2, 1] }\n",
                "3: field `vary.m_s.range`",
            ),
            (
                "iri_m_per_km = 2\n[vary]\ne_s = \"±10%\"\n",
                "3: field `vary.e_s`: found `\"±10%\"`, expected an absolute step or a range",
            ),
            (
                "iri_m_per_km = 2\n[vary]\nk_f = { range = [1, 2] }\n",
                "3: field `vary.k_f`: found a table, expected a step that keeps the vehicle valid (with k_f = 1:",
            ),
            (
                "vehicle = \"rigid-6x4\"\niri_m_per_km = 2\n[vary]\nm_s = \"±10%\"\n",
                "4: field `vary.m_s`: found an unknown key, expected a key of this vehicle's units form",
            ),
            (
                "iri_m_per_km = 2\noutputs = [\"p95_left_norm\"]\n[vary]\nm_s = \"±1%\"\n",
                "2: field `outputs`: found `\"p95_left_norm\"`, expected a criterion",
            ),
            (
                "iri_m_per_km = 2\nmethod = \"sobol\"\n[vary]\nm_s = \"±1%\"\n",
                "2: field `method`",
            ),
            (
                "iri_m_per_km = 2\nlevels = 3\n[vary]\nm_s = \"±1%\"\n",
                "2: field `levels`: found `3`, expected an even number",
            ),
            ("iri_m_per_km = 2\n", "field `vary`: found nothing"),
            (
                "[vary]\nm_s = \"±1%\"\n",
                "field `iri_m_per_km`: found nothing",
            ),
            (
                "iri_m_per_km = 2\nvehicle = \"nope\"\n[vary]\nm_s = \"±1%\"\n",
                "2: field `vehicle`",
            ),
            (
                "iri_m_per_km = 2\nspeed = 80\n",
                "2: field `speed`: found an unknown key",
            ),
        ];
        for (text, want) in cases {
            let got = parse(text).unwrap_err().to_string();
            assert!(got.contains(want), "{text:?}\n got: {got}\nwant: {want}");
            assert!(!got.contains('\n'), "{got}");
        }
    }
}
