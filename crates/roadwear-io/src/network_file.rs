//! Network files: a road agency's sections and the fleet that uses them, in TOML,
//! as `roadwear network` runs them (documented in `examples/network/network.toml`).
//!
//! ```toml
//! segment_m = 100         # default 100
//! power = 4               # default 4
//! lead_in_m = 100         # road before each section's first station, default 100
//! p_std_n = 40000         # ESAL standard wheel load, default 40 kN
//!
//! [[sections]]
//! id = "A1-N-1"
//! profile = "a1-north.csv"            # CSV, ERD or OpenCRG, relative to this file
//! geometry = "a1-north-geometry.csv"  # or crossfall_pct = 2.5 (default: the profile's own, else 0)
//! chainage_offset_m = 0               # added to the profile's (and geometry's) distances
//! direction = "north"                 # labels, for the outputs
//! lane = "1"
//! speed_kmh = 70                      # every vehicle on this section (default: the fleet's)
//!
//! [[fleet]]
//! vehicle = "tractor-semitrailer-3s3" # a preset or a vehicle file
//! trucks_per_day = 1200
//! speed_kmh = 80
//! ```
//!
//! Every key is checked and unknown keys are refused, with errors naming the
//! file, the line and the key. The fleet's vehicles are read and checked here;
//! the sections' profile and geometry files are not read here: a section whose
//! files are bad fails on its own when it is run, and the others go on.

use std::path::{Path, PathBuf};

use roadwear::limits::{MAX_CROSSFALL_PCT, MAX_POWER, SPEED_RANGE_KMH};
use roadwear::network::{FleetVehicle, NetworkSpec};
use toml::de::{DeTable, DeValue};

use roadwear::network::Section;
use roadwear::road::Geometry;

use crate::profile::{ChannelChoice, crg::CrgOptions, read_road_with};
use crate::study_file::{Reader, Value, field_error, missing, syntax_error};
use crate::{FileError, Found, vehicle_file};

const TOP_KEYS: [&str; 6] = [
    "segment_m",
    "power",
    "lead_in_m",
    "p_std_n",
    "sections",
    "fleet",
];
const SECTION_KEYS: [&str; 10] = [
    "id",
    "profile",
    "geometry",
    "crossfall_pct",
    "chainage_offset_m",
    "direction",
    "lane",
    "speed_kmh",
    "left_channel",
    "right_channel",
];
const FLEET_KEYS: [&str; 4] = ["vehicle", "name", "trucks_per_day", "speed_kmh"];
/// Most sections in one network file.
pub const MAX_SECTIONS: usize = 100_000;
/// Most vehicle types in one fleet.
pub const MAX_FLEET: usize = 100;

/// One section as the file gives it (its files not yet read).
#[derive(Debug, Clone, PartialEq)]
pub struct SectionEntry {
    /// Identifier (unique).
    pub id: String,
    /// The profile file, resolved against the network file's directory.
    pub profile: PathBuf,
    /// A geometry file, resolved likewise.
    pub geometry: Option<PathBuf>,
    /// A constant crossfall, %.
    pub crossfall_pct: Option<f64>,
    /// Added to the profile's and geometry's distances, m.
    pub chainage_offset_m: f64,
    /// Labels.
    pub direction: String,
    /// Labels.
    pub lane: String,
    /// Speed for every vehicle here, km/h.
    pub speed_kmh: Option<f64>,
    /// Channel choices (names or 1-based numbers), as written.
    pub left_channel: Option<String>,
    /// Channel choices, as written.
    pub right_channel: Option<String>,
    /// The line of the section's `id`, for messages.
    pub line: usize,
}

/// A network file, checked.
#[derive(Debug, Clone)]
pub struct NetworkFile {
    /// Segments, exponent, lead-in.
    pub spec: NetworkSpec,
    /// The sections, in file order.
    pub sections: Vec<SectionEntry>,
    /// The fleet, in file order.
    pub fleet: Vec<FleetVehicle>,
}

/// Read and check the network file `path`; paths in it are relative to its directory.
pub fn load_network(path: &Path) -> Result<NetworkFile, FileError> {
    let text = crate::vehicle_file::read_text(path)?;
    let base = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    // An error in a fleet's vehicle file names that file, not this one.
    parse_network(&text, &base).map_err(|e| match e.path {
        Some(_) => e,
        None => e.in_file(path),
    })
}

/// Parse and check a network text; vehicle files are read relative to `base`.
pub fn parse_network(text: &str, base: &Path) -> Result<NetworkFile, FileError> {
    let root = DeTable::parse(text).map_err(|e| syntax_error(text, &e))?;
    let r = Reader { text };
    let top = r.entries(root.get_ref(), "", &TOP_KEYS)?;
    let get = |k: &str| top.iter().find(|(key, ..)| key == k).map(|(_, _, v)| *v);
    let mut spec = NetworkSpec::default();
    if let Some(v) = get("segment_m") {
        spec.segments.segment_m =
            r.number(v, "segment_m", "a segment length > 0 m", |x| x > 0.0)?;
    }
    if let Some(v) = get("p_std_n") {
        spec.segments.p_std_n =
            r.number(v, "p_std_n", "a standard wheel load > 0 N", |x| x > 0.0)?;
    }
    if let Some(v) = get("power") {
        spec.power = r.number(
            v,
            "power",
            &format!("a force exponent in (0, {MAX_POWER}]"),
            |x| x > 0.0 && x <= MAX_POWER,
        )?;
    }
    if let Some(v) = get("lead_in_m") {
        spec.lead_in_m = r.number(v, "lead_in_m", "a lead-in from 0 to 10000 m", |x| {
            (0.0..=10_000.0).contains(&x)
        })?;
    }

    let sections_v =
        get("sections").ok_or_else(|| missing("sections", "at least one [[sections]] table"))?;
    let sections = read_sections(&r, sections_v, base)?;
    let fleet_v = get("fleet").ok_or_else(|| missing("fleet", "at least one [[fleet]] table"))?;
    let fleet = read_fleet(&r, fleet_v, base)?;
    // Every vehicle starts with its last axle on the road: the lead-in must hold
    // the longest (else every section fails, naming its stations).
    if let Some(longest) = fleet
        .iter()
        .max_by(|a, b| a.vehicle.length_m().total_cmp(&b.vehicle.length_m()))
        && spec.lead_in_m < longest.vehicle.length_m()
    {
        let what = format!(
            "a lead-in of at least the longest vehicle's first-to-last axle distance, {} m (`{}`)",
            roadwear::fmt::human_m(longest.vehicle.length_m(), 0.001),
            longest.name
        );
        return Err(match get("lead_in_m") {
            Some(v) => r.err(v, "lead_in_m", what),
            None => missing("lead_in_m", &what),
        });
    }
    // The fleet's L/R ratio of ESALs per day divides by its traffic: no traffic, no ratio.
    if fleet.iter().all(|f| f.trucks_per_day == 0.0) {
        return Err(r.err(
            fleet_v,
            "fleet",
            "at least one vehicle with trucks_per_day > 0 (the fleet's ESALs per day and their L/R ratio need traffic)",
        ));
    }
    Ok(NetworkFile {
        spec,
        sections,
        fleet,
    })
}

/// The tables of an array of tables `field`.
fn tables<'t, 'i>(
    r: &Reader<'_>,
    v: &'t Value<'i>,
    field: &str,
    keys: &[&str],
    most: usize,
) -> Result<Vec<&'t DeTable<'i>>, FileError> {
    let what = format!("[[{field}]] tables of {}", keys.join(", "));
    let DeValue::Array(a) = v.get_ref() else {
        return Err(r.err(v, field, what));
    };
    if a.is_empty() {
        return Err(r.err(v, field, format!("at least one of {what}")));
    }
    if a.len() > most {
        return Err(r.err(v, field, format!("at most {most} [[{field}]] tables")));
    }
    a.iter()
        .map(|item| match item.get_ref() {
            DeValue::Table(t) => Ok(t),
            _ => Err(r.err(item, field, what.clone())),
        })
        .collect()
}

fn text_value(r: &Reader<'_>, v: &Value<'_>, field: &str, what: &str) -> Result<String, FileError> {
    v.get_ref()
        .as_str()
        .filter(|s| !s.trim().is_empty())
        .map(str::to_string)
        .ok_or_else(|| r.err(v, field, format!("{what} as a quoted string")))
}

fn speed(r: &Reader<'_>, v: &Value<'_>, field: &str) -> Result<f64, FileError> {
    let (lo, hi) = SPEED_RANGE_KMH;
    r.number(v, field, &format!("a speed from {lo} to {hi} km/h"), |x| {
        (lo..=hi).contains(&x)
    })
}

/// The checked keys of one `[[sections]]` or `[[fleet]]` table, with their lines.
struct TableKeys<'t, 'i> {
    /// `sections[i].`, `fleet[i].`: the keys' path in messages.
    prefix: String,
    entries: Vec<(String, usize, &'t Value<'i>)>,
}

impl<'t, 'i> TableKeys<'t, 'i> {
    fn read(
        r: &Reader<'_>,
        t: &'t DeTable<'i>,
        prefix: String,
        known: &[&str],
    ) -> Result<Self, FileError> {
        let entries = r.entries(t, &prefix, known)?;
        Ok(TableKeys { prefix, entries })
    }

    /// Key `k`'s line and value, if the table sets it.
    fn get(&self, k: &str) -> Option<(usize, &'t Value<'i>)> {
        let full = format!("{}{k}", self.prefix);
        self.entries
            .iter()
            .find(|(key, ..)| *key == full)
            .map(|(_, line, v)| (*line, *v))
    }

    /// Key `k`, or an error at the table's first line saying `what` it needs.
    fn need(&self, k: &str, what: &str) -> Result<(usize, &'t Value<'i>), FileError> {
        let line = self.entries.first().map_or(1, |e| e.1);
        self.get(k).ok_or_else(|| {
            field_error(
                Some(line),
                &format!("{}{k}", self.prefix),
                Found::Nothing,
                what,
            )
        })
    }
}

fn read_sections(
    r: &Reader<'_>,
    v: &Value<'_>,
    base: &Path,
) -> Result<Vec<SectionEntry>, FileError> {
    let mut out: Vec<SectionEntry> = Vec::new();
    for (i, t) in tables(r, v, "sections", &SECTION_KEYS, MAX_SECTIONS)?
        .into_iter()
        .enumerate()
    {
        let keys = TableKeys::read(r, t, format!("sections[{i}]."), &SECTION_KEYS)?;
        let prefix = keys.prefix.clone();
        let get = |k: &str| keys.get(k);
        let need = |k: &str, what: &str| keys.need(k, what);
        let (id_line, id_v) = need("id", "an id for the section, e.g. id = \"A1-N-1\"")?;
        let id = text_value(r, id_v, &format!("{prefix}id"), "an id")?;
        if out.iter().any(|s| s.id == id) {
            return Err(r.err(
                id_v,
                &format!("{prefix}id"),
                "ids unique in the network (this one is used twice)",
            ));
        }
        let (_, p) = need(
            "profile",
            "a profile file (CSV, ERD or OpenCRG), e.g. profile = \"road.csv\"",
        )?;
        let profile = base.join(text_value(
            r,
            p,
            &format!("{prefix}profile"),
            "a profile file",
        )?);
        let geometry = get("geometry")
            .map(|(_, v)| {
                text_value(r, v, &format!("{prefix}geometry"), "a geometry file")
                    .map(|g| base.join(g))
            })
            .transpose()?;
        let crossfall_pct = get("crossfall_pct")
            .map(|(_, v)| {
                r.number(
                    v,
                    &format!("{prefix}crossfall_pct"),
                    &format!(
                        "a crossfall within ±{MAX_CROSSFALL_PCT} % (positive: falling to the left)"
                    ),
                    |x| x.abs() <= MAX_CROSSFALL_PCT,
                )
            })
            .transpose()?;
        if let (Some(_), Some((_, cv))) = (&geometry, get("crossfall_pct")) {
            return Err(r.err(
                cv,
                &format!("{prefix}crossfall_pct"),
                "either a geometry file or a constant crossfall, not both",
            ));
        }
        let chainage_offset_m = get("chainage_offset_m")
            .map(|(_, v)| {
                r.number(
                    v,
                    &format!("{prefix}chainage_offset_m"),
                    "a finite offset, m",
                    |x| x.abs() <= 1e7,
                )
            })
            .transpose()?
            .unwrap_or(0.0);
        let label = |k: &str| {
            get(k)
                .map(|(_, v)| text_value(r, v, &format!("{prefix}{k}"), "a label"))
                .transpose()
                .map(Option::unwrap_or_default)
        };
        let channel = |k: &str| -> Result<Option<String>, FileError> {
            get(k)
                .map(|(_, v)| match v.get_ref() {
                    DeValue::Integer(i) => Ok(i.as_str().to_string()),
                    _ => text_value(r, v, &format!("{prefix}{k}"), "a channel name or number"),
                })
                .transpose()
        };
        out.push(SectionEntry {
            id,
            profile,
            geometry,
            crossfall_pct,
            chainage_offset_m,
            direction: label("direction")?,
            lane: label("lane")?,
            speed_kmh: get("speed_kmh")
                .map(|(_, v)| speed(r, v, &format!("{prefix}speed_kmh")))
                .transpose()?,
            left_channel: channel("left_channel")?,
            right_channel: channel("right_channel")?,
            line: id_line,
        });
    }
    Ok(out)
}

fn read_fleet(r: &Reader<'_>, v: &Value<'_>, base: &Path) -> Result<Vec<FleetVehicle>, FileError> {
    let mut out: Vec<FleetVehicle> = Vec::new();
    for (i, t) in tables(r, v, "fleet", &FLEET_KEYS, MAX_FLEET)?
        .into_iter()
        .enumerate()
    {
        let keys = TableKeys::read(r, t, format!("fleet[{i}]."), &FLEET_KEYS)?;
        let prefix = keys.prefix.clone();
        let get = |k: &str| keys.get(k);
        let need = |k: &str, what: &str| keys.need(k, what);
        let (_, vv) = need(
            "vehicle",
            "a preset name or a vehicle file, e.g. vehicle = \"rigid-6x4\"",
        )?;
        let spec = text_value(
            r,
            vv,
            &format!("{prefix}vehicle"),
            "a preset or a vehicle file",
        )?;
        // A file relative to the network file, else a preset.
        let as_file = base.join(&spec);
        let vehicle = if as_file.exists() {
            vehicle_file::load_vehicle(&as_file)?
        } else {
            crate::presets::get(&spec).ok_or_else(|| {
                let names = crate::presets::names();
                r.err(
                    vv,
                    &format!("{prefix}vehicle"),
                    format!(
                        "a preset ({}) or a vehicle file relative to the network file{}",
                        names.join(", "),
                        crate::text::suggestion(&spec, names.iter().copied())
                    ),
                )
            })?
        };
        vehicle_file::check_statics(&vehicle).map_err(|e| match e.path {
            Some(_) => e,
            None => r.err(vv, &format!("{prefix}vehicle"), e.to_string()),
        })?;
        let name = match get("name") {
            Some((_, v)) => text_value(r, v, &format!("{prefix}name"), "a name")?,
            None => Path::new(&spec)
                .file_stem()
                .map_or(spec.clone(), |s| s.to_string_lossy().into_owned()),
        };
        if out.iter().any(|f| f.name == name) {
            return Err(r.err(
                vv,
                &format!("{prefix}name"),
                format!(
                    "names unique in the fleet (`{name}` is used twice: give each a name = \"…\")"
                ),
            ));
        }
        let (_, tv) = need(
            "trucks_per_day",
            "passes per day, e.g. trucks_per_day = 800",
        )?;
        let trucks_per_day = r.number(
            tv,
            &format!("{prefix}trucks_per_day"),
            "a number of passes per day ≥ 0",
            |x| (0.0..=1e7).contains(&x),
        )?;
        let (_, sv) = need("speed_kmh", "a speed, km/h, e.g. speed_kmh = 80")?;
        let speed_kmh = speed(r, sv, &format!("{prefix}speed_kmh"))?;
        out.push(FleetVehicle {
            name,
            vehicle,
            trucks_per_day,
            speed_kmh,
        });
    }
    Ok(out)
}

/// The wheel paths a section's `left_channel`, `right_channel` name.
pub fn channel_choice(e: &SectionEntry) -> Result<ChannelChoice, FileError> {
    let channel = |s: &Option<String>| {
        s.as_deref()
            .map(|s| {
                s.parse()
                    .map_err(|m: String| FileError::refused(Some(&e.profile), m))
            })
            .transpose()
    };
    Ok(ChannelChoice {
        left: channel(&e.left_channel)?,
        right: channel(&e.right_channel)?,
    })
}

/// The geometry the network file gives a section: its geometry file (shifted by
/// the chainage offset) or its constant crossfall; `None` when it gives neither.
pub fn given_geometry(e: &SectionEntry) -> Result<Option<Geometry>, FileError> {
    match (&e.geometry, e.crossfall_pct) {
        (Some(path), _) => Ok(Some(
            crate::geometry::read_geometry(path)?.shifted(e.chainage_offset_m),
        )),
        (None, Some(c)) => Geometry::constant(c)
            .map(Some)
            .map_err(|err| FileError::refused(Some(&e.profile), err.to_string())),
        (None, None) => Ok(None),
    }
}

/// The error of a section with no crossfall at all.
pub fn no_crossfall(e: &SectionEntry) -> FileError {
    FileError::refused(
        Some(&e.profile),
        format!(
            "no crossfall: give the section a geometry file or crossfall_pct (network file line {}), or a profile with crossfall columns",
            e.line
        ),
    )
}

/// Read a section's files whole: its profile (CSV, ERD or OpenCRG; both wheel
/// paths), its geometry (the file's, the constant, or the profile's own), the
/// chainage offset applied to both.
pub fn read_section(e: &SectionEntry) -> Result<Section, FileError> {
    read_section_mapped(e).map(|(s, _)| s)
}

/// Closest spacing of a map's points, m: a profile's coordinates come every
/// sample (GPS is good to metres), and each is a vertex of the GeoJSON layer.
const MAP_SPACING_M: f64 = 1.0;

/// `g` with only the points at least `spacing_m` after the last kept one (and
/// its last point).
fn thinned(g: Geometry, spacing_m: f64) -> Geometry {
    let n = g.distance_m.len();
    let mut keep = Vec::with_capacity(n);
    for (i, &x) in g.distance_m.iter().enumerate() {
        let after_last = keep
            .last()
            .is_none_or(|&k: &usize| x - g.distance_m[k] >= spacing_m);
        if after_last || i + 1 == n {
            keep.push(i);
        }
    }
    let pick = |v: &[f64]| keep.iter().map(|&i| v[i]).collect::<Vec<f64>>();
    let coordinates = g
        .coordinates_deg
        .as_ref()
        .map(|c| keep.iter().map(|&i| c[i]).collect());
    Geometry::new(
        pick(&g.distance_m),
        pick(&g.crossfall_pct),
        pick(&g.curvature_1_per_m),
        coordinates,
    )
    .unwrap_or(g)
}

/// [`read_section`], with where the road lies when only the profile says so (its
/// coordinates, a GPS-tagged profile's `Lat`/`Lon`, while the section's geometry
/// has none): a map-only geometry for the GeoJSON layer, never crossfall input.
pub fn read_section_mapped(e: &SectionEntry) -> Result<(Section, Option<Geometry>), FileError> {
    let read = read_road_with(&e.profile, &channel_choice(e)?, &CrgOptions::default())?;
    let mut profile = read.profile;
    if profile.tracks.len() < 2 {
        return Err(FileError::refused(
            Some(&e.profile),
            "one track; a network section needs both wheel paths",
        ));
    }
    let off = e.chainage_offset_m;
    let geometry = match (given_geometry(e)?, read.geometry) {
        (Some(g), _) => g,
        (None, Some(g)) => g.shifted(off),
        (None, None) => return Err(no_crossfall(e)),
    };
    let map = read
        .map
        .filter(|_| geometry.coordinates_deg.is_none())
        .map(|g| thinned(g, MAP_SPACING_M).shifted(off));
    profile.start_m += off;
    profile.section_m = profile.section_m.map(|(a, b)| (a + off, b + off));
    Ok((
        Section {
            id: e.id.clone(),
            direction: e.direction.clone(),
            lane: e.lane.clone(),
            profile,
            geometry,
            speed_kmh: e.speed_kmh,
        },
        map,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<NetworkFile, FileError> {
        parse_network(text, Path::new("."))
    }

    const GOOD: &str = "segment_m = 50\n[[sections]]\nid = \"a\"\nprofile = \"a.csv\"\ncrossfall_pct = 2.5\n[[fleet]]\nvehicle = \"rigid-6x4\"\ntrucks_per_day = 100\nspeed_kmh = 80\n";

    #[test]
    fn a_gps_tagged_profile_gives_the_map_not_the_crossfall() {
        let dir = tempfile::tempdir().unwrap();
        let mut csv = String::from("Distance (m),Left (mm),Right (mm),Lat,Lon\n");
        for i in 0..401 {
            let (x, lat, lon) = (0.05 * i as f64, 59.3 + 1e-6 * i as f64, 18.0);
            csv.push_str(&format!(
                "{x},{},{},{lat},{lon}\n",
                (i % 7) as f64,
                (i % 5) as f64
            ));
        }
        std::fs::write(dir.path().join("a.csv"), &csv).unwrap();
        let text = GOOD.replace(
            "crossfall_pct = 2.5",
            "crossfall_pct = 2.5\nchainage_offset_m = 1000",
        );
        let net = parse_network(&text, dir.path()).unwrap();
        let (section, map) = read_section_mapped(&net.sections[0]).unwrap();
        // The crossfall is the network file's constant; the coordinates only map.
        assert_eq!(section.geometry, Geometry::constant(2.5).unwrap());
        let map = map.unwrap();
        let d = &map.distance_m;
        assert_eq!((d[0], *d.last().unwrap()), (1000.0, 1020.0));
        assert!(
            d.windows(2).all(|w| w[1] - w[0] >= MAP_SPACING_M - 1e-9),
            "{d:?}"
        );
        assert_eq!(map.coordinates_at(1000.0), Some((59.3, 18.0)));
        let (lat, _) = map.coordinates_at(1010.0).unwrap();
        assert!((lat - (59.3 + 1e-6 * 200.0)).abs() < 1e-12, "{lat}");
        // A profile with its own crossfall (and coordinates) is its own map.
        let with = csv
            .replace(",Lat,Lon", ",crossfall_pct,Lat,Lon")
            .lines()
            .enumerate()
            .map(|(i, l)| {
                if i == 0 {
                    l.to_string()
                } else {
                    let (a, b) = l.split_at(l.find(",59.").unwrap());
                    format!("{a},3{b}")
                }
            })
            .collect::<Vec<_>>()
            .join("\n");
        std::fs::write(dir.path().join("a.csv"), with).unwrap();
        let text = GOOD.replace("crossfall_pct = 2.5\n", "");
        let net = parse_network(&text, dir.path()).unwrap();
        let (section, map) = read_section_mapped(&net.sections[0]).unwrap();
        assert!(map.is_none());
        assert_eq!(section.geometry.crossfall_pct[0], 3.0);
        assert!(section.geometry.coordinates_deg.is_some());
    }

    #[test]
    fn reads_a_network() {
        let n = parse(GOOD).unwrap();
        assert_eq!(n.spec.segments.segment_m, 50.0);
        assert_eq!(n.sections[0].crossfall_pct, Some(2.5));
        assert_eq!(n.sections[0].line, 3);
        assert_eq!(n.fleet[0].name, "rigid-6x4");
        assert_eq!(n.fleet[0].vehicle.units[0].axles.len(), 3);
    }

    #[test]
    fn errors_name_the_line_and_key() {
        let e = parse(&GOOD.replace("trucks_per_day = 100", "trucks_per_day = 0")).unwrap_err();
        assert!(e.to_string().contains("trucks_per_day > 0"), "{e}");
        let e = parse(&GOOD.replace("speed_kmh = 80", "speed_kmh = 900")).unwrap_err();
        assert!(
            e.to_string().starts_with("9: field `fleet[0].speed_kmh`"),
            "{e}"
        );
        let e = parse(&GOOD.replace("crossfall_pct", "crosfall_pct")).unwrap_err();
        assert!(e.to_string().contains("`sections[0].crosfall_pct`"), "{e}");
        assert!(e.to_string().contains("crossfall_pct"), "{e}");
        let e = parse(&GOOD.replace("rigid-6x4", "rigid-6x5")).unwrap_err();
        assert!(
            e.to_string().starts_with("7: field `fleet[0].vehicle`"),
            "{e}"
        );
        let e =
            parse(&GOOD.replace("[[fleet]]", "[[fleet]]\nvehicle = \"x\"\n[[fleet]]")).unwrap_err();
        assert!(e.to_string().contains("fleet[0].vehicle"), "{e}");
        let e = parse("[[fleet]]\nvehicle = \"rigid-6x4\"\ntrucks_per_day = 1\nspeed_kmh = 80\n")
            .unwrap_err();
        assert!(e.to_string().contains("`sections`"), "{e}");
        // A lead-in shorter than a vehicle: named at its line, with the vehicle
        // (it had failed every section, naming their stations).
        let e = parse(&format!(
            "lead_in_m = 10\n{}",
            GOOD.replace("rigid-6x4", "b-double")
        ))
        .unwrap_err();
        assert!(
            e.to_string()
                .starts_with("1: field `lead_in_m`: found `10`")
                && e.to_string().contains("m (`b-double`)"),
            "{e}"
        );
    }

    #[test]
    fn a_bad_vehicle_file_is_named_itself() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("v.toml"), "# a flat-form truck\nm_s = -1\n").unwrap();
        std::fs::write(
            dir.path().join("net.toml"),
            GOOD.replace("rigid-6x4", "v.toml"),
        )
        .unwrap();
        let e = load_network(&dir.path().join("net.toml")).unwrap_err();
        assert_eq!(
            e.path.as_deref(),
            Some(dir.path().join("v.toml").as_path()),
            "{e}"
        );
        assert_eq!(e.line, Some(2), "{e}");
    }
}
