//! `roadwear network NETWORK.toml --out DIR`: every section of a road network
//! under a fleet (`roadwear::network`), sections in parallel.
//!
//! | file | content |
//! | --- | --- |
//! | `segments.csv` | per section, vehicle and segment: the section's labels, the vehicle and its speed, then the 16 columns of `simulate --segment`'s `segments.csv` |
//! | `fleet.csv` | per section and segment: the fleet's dynamic ESALs per day of each wheel path and their ratio L/R |
//! | `summary.json` | the inputs, and per section how it went (done, failed and why, not run) with each vehicle's whole-section p95s and warnings |
//! | `map-<id>.svg`, `.png` | per section, a strip map along the chainage: IRI, crossfall, the fleet's ESALs per day left and right |
//! | `network.geojson` | where a section's geometry has coordinates (or its profile CSV its own `Lat`/`Lon`): one LineString per segment with its results as properties (QGIS, web maps) |
//! | `report.html` | with `--report`: the fleet, each section's status and strip map, the fleet table in one self-contained page (`crate::report::network`) |
//!
//! A section whose files are bad, or whose run fails, is reported and skipped;
//! the others complete and are written, and the exit code is 1. Ctrl-C stops
//! starting sections, writes the finished ones and exits with 130. The output
//! does not depend on the thread count: sections are run in parallel and written
//! in file order.
//!
//! Each section's results are reduced to a [`SectionPart`] (its summary entry,
//! its table rows, its GeoJSON features; its map is drawn as it finishes) and
//! the files are written from the parts by [`write_outputs`]. `--shard I/N`
//! runs a contiguous block of sections and keeps their parts and maps
//! ([`super::network_shard`]); `roadwear merge` writes the same files from the
//! shards' parts with [`write_outputs`], byte for byte the unsharded run's.

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

use clap::Args;
use rayon::prelude::*;
use roadwear::network::{FleetVehicle, Section, SectionRun, run_section};
use roadwear::road::Geometry;
use roadwear_io::network_file::{self, NetworkFile, SectionEntry, load_network};
use roadwear_io::table::meta::Provenance;
use roadwear_io::table::{Column, Kind, Table, Value};
use serde::{Deserialize, Serialize};

use crate::formats;
use crate::study_out::{self, threads_arg};
use crate::{CliError, output, plot};

/// `roadwear network`.
#[derive(Debug, Args)]
pub struct NetworkArgs {
    /// The network file (TOML: `[[sections]]` and `[[fleet]]`; see examples/network/network.toml).
    #[arg(value_name = "NETWORK.toml")]
    pub network: PathBuf,
    /// Output directory (created if missing).
    #[arg(long, short = 'o', value_name = "DIR")]
    pub out: PathBuf,
    /// Write into a non-empty output directory (files in it may be replaced).
    #[arg(long)]
    pub force: bool,
    /// Worker threads (default: one per core); the output is the same for any count.
    #[arg(long, value_name = "N", value_parser = threads_arg)]
    pub threads: Option<usize>,
    /// Read CSV profiles a block at a time instead of whole (memory that does not grow
    /// with a section's length; the same numbers): `auto` for files over 32 MB.
    #[arg(long, value_enum, default_value_t = Stream::Auto)]
    pub stream: Stream,
    /// Also write report.html: the fleet, each section's status and strip map, the fleet table, in one self-contained page.
    #[arg(long)]
    pub report: bool,
    /// Table format (`--format`, `--csv-comments`).
    #[command(flatten)]
    pub tables: crate::tables::TableArgs,
    /// Sharding for clusters (a shard is a contiguous block of sections, in file order).
    #[command(flatten)]
    pub shard: study_out::shard::ShardOpts,
}

/// When sections are streamed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Stream {
    /// CSV profiles over [`STREAM_BYTES`].
    Auto,
    /// Every CSV profile without geometry columns.
    Always,
    /// None.
    Never,
}

/// Profile files larger than this are streamed under `--stream auto`, bytes (about
/// 50 km of two wheel paths at 0.05 m).
pub const STREAM_BYTES: u64 = 32 << 20;

/// A section ready to run: whole, or known by its shape and read as it runs.
enum Loaded {
    /// The section, and where it lies when only its profile says so (a map).
    Whole(Section, Option<Geometry>),
    Streamed {
        spool: formats::stream::Spool,
        shape: roadwear::sim::RoadShape,
        geometry: Geometry,
    },
}

/// How one section went.
pub(crate) enum Outcome {
    Done(Box<(Geometry, SectionRun)>),
    Failed(String),
    NotRun,
}

/// A section's file name part: its id with anything but `[A-Za-z0-9._-]` as `_`.
pub(crate) fn file_id(id: &str) -> String {
    id.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-') {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Read a section's files (or, streamed, their shape) and make it ready to run.
fn load_section(e: &SectionEntry, mode: Stream) -> anyhow::Result<Loaded> {
    let is_csv = formats::Format::from_extension(&e.profile) == Some(formats::Format::Csv);
    let big = std::fs::metadata(&e.profile).is_ok_and(|m| m.len() > STREAM_BYTES);
    let stream = match mode {
        Stream::Never => false,
        Stream::Always => true,
        Stream::Auto => big,
    } && is_csv
        && formats::stream::streamable_csv(&e.profile);
    if !stream {
        let (section, map) = network_file::read_section_mapped(e)?;
        return Ok(Loaded::Whole(section, map));
    }
    let choice = network_file::channel_choice(e)?;
    let (mut shape, spool) = formats::stream::open_csv(&e.profile, &choice)?;
    let geometry = network_file::given_geometry(e)?.ok_or_else(|| network_file::no_crossfall(e))?;
    shape.start_m += e.chainage_offset_m;
    Ok(Loaded::Streamed {
        spool,
        shape,
        geometry,
    })
}

/// Run a loaded section.
fn run_loaded(
    e: &SectionEntry,
    loaded: Loaded,
    net: &NetworkFile,
) -> roadwear::Result<(Geometry, SectionRun)> {
    match loaded {
        // The geometry kept is the map's: the section's, or its profile's coordinates.
        Loaded::Whole(sec, map) => {
            run_section(&sec, &net.fleet, &net.spec).map(|r| (map.unwrap_or(sec.geometry), r))
        }
        Loaded::Streamed {
            spool,
            shape,
            geometry,
        } => {
            // Each vehicle reads the samples spooled by the section's one parse.
            let open = || -> roadwear::Result<Box<dyn roadwear::sim::TrackSource>> {
                Ok(Box::new(spool.stream()))
            };
            roadwear::network::run_section_streamed(
                &e.id,
                &shape,
                &geometry,
                e.speed_kmh,
                &net.fleet,
                &net.spec,
                &open,
            )
            .map(|r| (geometry, r))
        }
    }
}

/// `segments.csv`: its columns and preamble, the rows of every section's part in order.
fn segments_table(net: &NetworkFile, parts: &mut [SectionPart]) -> Table {
    let text = |n: &str| Column::new(n, "").of(Kind::Text);
    let mut cols = vec![
        text("section_id").described("the section's id in the network file"),
        text("direction"),
        text("lane"),
        text("vehicle").described("the fleet vehicle's name"),
        Column::new("speed_kmh", "km/h"),
    ];
    cols.extend(roadwear_io::table::segments::columns());
    cols.push(
        Column::new("short", "")
            .of(Kind::Bool)
            .described("the section's last segment, shorter than the segment length"),
    );
    let mut t = Table::new(cols);
    t.preamble.push(format!(
        "roadwear {} network: per section, vehicle and segment of {} m (MODEL.md 7.3)",
        env!("CARGO_PKG_VERSION"),
        formats::fmt_f64(net.spec.segments.segment_m)
    ));
    t.preamble.push(format!(
        "p95 and mean of A = sum over the axles of P^{} per wheel path, over the static aggregate at 0 % crossfall; ESALs per pass against {} N per wheel",
        formats::fmt_f64(net.spec.power),
        formats::fmt_f64(net.spec.segments.p_std_n)
    ));
    for p in parts {
        t.rows.append(&mut p.segments);
    }
    t
}

/// A section's rows of `segments.csv`.
fn segment_rows(e: &SectionEntry, r: &SectionRun) -> Vec<Vec<Value>> {
    let mut rows = Vec::new();
    for v in &r.vehicles {
        for s in &v.segments {
            let mut row = vec![
                Value::Text(e.id.clone()),
                Value::Text(e.direction.clone()),
                Value::Text(e.lane.clone()),
                Value::Text(v.vehicle.clone()),
                Value::Num(v.speed_kmh),
            ];
            row.extend(roadwear_io::table::segments::row(s));
            row.push(Value::Bool(s.short));
            rows.push(row);
        }
    }
    rows
}

/// `fleet.csv`: its columns and preamble, the rows of every section's part in order.
fn fleet_table(net: &NetworkFile, parts: &mut [SectionPart]) -> Table {
    let text = |n: &str| Column::new(n, "").of(Kind::Text);
    let mut cols = vec![text("section_id"), text("direction"), text("lane")];
    cols.extend(Column::list(&[
        ("from_m", "m"),
        ("to_m", "m"),
        ("esal_per_day_left", "1/day"),
        ("esal_per_day_right", "1/day"),
        ("lr_ratio", ""),
    ]));
    let mut t = Table::new(cols);
    let fleet: Vec<String> = net
        .fleet
        .iter()
        .map(|f| {
            format!(
                "{} × {}/day at {} km/h",
                f.name,
                formats::fmt_f64(f.trucks_per_day),
                formats::fmt_f64(f.speed_kmh)
            )
        })
        .collect();
    t.preamble.push(format!(
        "roadwear {} network: the fleet's dynamic ESALs per day per segment and wheel path (sum over the fleet of trucks per day × ESALs per pass)",
        env!("CARGO_PKG_VERSION")
    ));
    t.preamble.push(format!("fleet: {}", fleet.join("; ")));
    for p in parts {
        t.rows.append(&mut p.fleet);
    }
    t
}

/// A section's rows of `fleet.csv`.
fn fleet_rows(e: &SectionEntry, r: &SectionRun) -> Vec<Vec<Value>> {
    r.fleet
        .iter()
        .map(|f| {
            vec![
                Value::Text(e.id.clone()),
                Value::Text(e.direction.clone()),
                Value::Text(e.lane.clone()),
                Value::Num(f.from_m),
                Value::Num(f.to_m),
                Value::Num(f.esal_per_day[0]),
                Value::Num(f.esal_per_day[1]),
                Value::Num(f.lr_ratio),
            ]
        })
        .collect()
}

/// The GeoJSON layer of the parts' features (in section order), if any.
fn geojson(parts: &[SectionPart]) -> Option<String> {
    let features: Vec<&serde_json::Value> = parts.iter().flat_map(|p| &p.features).collect();
    if features.is_empty() {
        return None;
    }
    let layer = serde_json::json!({"type": "FeatureCollection", "features": features});
    Some(serde_json::to_string_pretty(&layer).unwrap_or_default() + "\n")
}

/// A section's GeoJSON features: a LineString per segment, if its geometry has coordinates.
fn features(e: &SectionEntry, g: &Geometry, r: &SectionRun) -> Vec<serde_json::Value> {
    let mut features = Vec::new();
    {
        if g.coordinates_deg.is_none() {
            return features;
        }
        for (s, f) in r.fleet.iter().enumerate() {
            // The segment's ends and every geometry point between them.
            let mut xs = vec![f.from_m];
            xs.extend(
                g.distance_m
                    .iter()
                    .copied()
                    .filter(|&x| x > f.from_m && x < f.to_m),
            );
            xs.push(f.to_m);
            let coords: Vec<[f64; 2]> = xs
                .iter()
                .filter_map(|&x| g.coordinates_at(x))
                .map(|(lat, lon)| [lon, lat])
                .collect();
            let mut props = serde_json::Map::new();
            props.insert("section_id".into(), e.id.clone().into());
            props.insert("direction".into(), e.direction.clone().into());
            props.insert("lane".into(), e.lane.clone().into());
            props.insert("from_m".into(), f.from_m.into());
            props.insert("to_m".into(), f.to_m.into());
            props.insert("esal_per_day_left".into(), f.esal_per_day[0].into());
            props.insert("esal_per_day_right".into(), f.esal_per_day[1].into());
            props.insert("lr_ratio".into(), f.lr_ratio.into());
            let first = &r.vehicles[0].segments[s];
            let opt = |v: Option<f64>| v.map_or(serde_json::Value::Null, Into::into);
            props.insert("iri_left_m_per_km".into(), opt(first.iri_m_per_km[0]));
            props.insert("iri_right_m_per_km".into(), opt(first.iri_m_per_km[1]));
            props.insert("crossfall_pct_mean".into(), first.crossfall_pct_mean.into());
            props.insert(
                "curvature_1_per_m_mean".into(),
                first.curvature_1_per_m_mean.into(),
            );
            for v in &r.vehicles {
                let seg = &v.segments[s];
                props.insert(
                    format!("{}_p95_norm_left", v.vehicle),
                    seg.p95_norm[0].into(),
                );
                props.insert(
                    format!("{}_p95_norm_right", v.vehicle),
                    seg.p95_norm[1].into(),
                );
                props.insert(
                    format!("{}_lr_difference_pct", v.vehicle),
                    seg.lr_difference_pct.into(),
                );
            }
            features.push(serde_json::json!({
                "type": "Feature",
                "geometry": {"type": "LineString", "coordinates": coords},
                "properties": props,
            }));
        }
    }
    features
}

/// `summary.json`.
#[derive(Serialize)]
struct Summary<'a> {
    roadwear: &'static str,
    network: String,
    segment_m: f64,
    p_std_n: f64,
    power: f64,
    lead_in_m: f64,
    fleet: Vec<FleetSummary<'a>>,
    sections_done: usize,
    sections_failed: usize,
    sections_not_run: usize,
    interrupted: bool,
    sections: Vec<SectionSummary>,
}

#[derive(Serialize)]
struct FleetSummary<'a> {
    name: &'a str,
    trucks_per_day: f64,
    speed_kmh: f64,
    axles: usize,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
struct SectionSummary {
    id: String,
    direction: String,
    lane: String,
    profile: String,
    status: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    error: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    section_m: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    vehicles: Vec<VehicleSummary>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
struct VehicleSummary {
    vehicle: String,
    speed_kmh: f64,
    /// Over the whole section (`null` in files of versions that did not stream it).
    p95_norm_left: Option<f64>,
    p95_norm_right: Option<f64>,
    warnings: Vec<String>,
}

/// One section's results as the outputs need them: its entry in `summary.json`,
/// its rows of `segments.csv` and `fleet.csv`, its GeoJSON features. The
/// unsharded run and `roadwear merge` of shards write every file from these.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(crate) struct SectionPart {
    summary: SectionSummary,
    #[serde(with = "exact_rows")]
    segments: Vec<Vec<Value>>,
    #[serde(with = "exact_rows")]
    fleet: Vec<Vec<Value>>,
    features: Vec<serde_json::Value>,
}

impl SectionPart {
    /// The section's id.
    pub(crate) fn id(&self) -> &str {
        &self.summary.id
    }

    /// `done`, `failed` or `not run`.
    pub(crate) fn status(&self) -> &str {
        &self.summary.status
    }
}

/// Table rows with their numbers exactly (as Rust prints and parses an `f64`:
/// the shortest text that reads back to the same bits, `NaN` and `inf` too), so
/// rows a shard keeps give the unsharded bytes.
mod exact_rows {
    use roadwear_io::table::Value;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    #[derive(Serialize, Deserialize)]
    enum Cell {
        N(String),
        I(u64),
        B(bool),
        T(String),
        E,
    }

    pub fn serialize<S: Serializer>(rows: &[Vec<Value>], s: S) -> Result<S::Ok, S::Error> {
        let cells: Vec<Vec<Cell>> = rows
            .iter()
            .map(|row| {
                row.iter()
                    .map(|v| match v {
                        Value::Num(x) => Cell::N(x.to_string()),
                        Value::Int(i) => Cell::I(*i),
                        Value::Bool(b) => Cell::B(*b),
                        Value::Text(t) => Cell::T(t.clone()),
                        Value::Empty => Cell::E,
                    })
                    .collect()
            })
            .collect();
        cells.serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Vec<Value>>, D::Error> {
        let cells = Vec::<Vec<Cell>>::deserialize(d)?;
        cells
            .into_iter()
            .map(|row| {
                row.into_iter()
                    .map(|c| {
                        Ok(match c {
                            Cell::N(x) => Value::Num(x.parse().map_err(|_| {
                                serde::de::Error::custom(format!("not a number: {x:?}"))
                            })?),
                            Cell::I(i) => Value::Int(i),
                            Cell::B(b) => Value::Bool(b),
                            Cell::T(t) => Value::Text(t),
                            Cell::E => Value::Empty,
                        })
                    })
                    .collect()
            })
            .collect()
    }
}

/// Reduce a section's outcome to its [`SectionPart`].
pub(crate) fn part_of(e: &SectionEntry, o: &Outcome) -> SectionPart {
    let summary = section_summary(e, o);
    match o {
        Outcome::Done(b) => SectionPart {
            summary,
            segments: segment_rows(e, &b.1),
            fleet: fleet_rows(e, &b.1),
            features: features(e, &b.0, &b.1),
        },
        _ => SectionPart {
            summary,
            segments: Vec::new(),
            fleet: Vec::new(),
            features: Vec::new(),
        },
    }
}

/// The map files of a section (`map-<id>.svg`, `.png`).
pub(crate) fn map_names(id: &str) -> [String; 2] {
    let id = file_id(id);
    [format!("map-{id}.svg"), format!("map-{id}.png")]
}

/// Every file `roadwear network` may write for `net` (`label`: the network file
/// as given, for the error); sections whose ids give the same file name are refused.
pub(crate) fn network_files(net: &NetworkFile, label: &str) -> Result<Vec<String>, CliError> {
    let mut names: Vec<String> = [
        "summary.json",
        "network.geojson",
        crate::report::REPORT_FILE,
    ]
    .map(String::from)
    .to_vec();
    for stem in ["segments", "fleet"] {
        names.extend(crate::tables::TableArgs::all_names(stem));
    }
    let mut ids: Vec<String> = Vec::new();
    for s in &net.sections {
        let id = file_id(&s.id);
        if ids.contains(&id) {
            return Err(CliError::input(format!(
                "{label}:{}: section id `{}` gives the same file name as another (map-{id}.svg); use ids that differ in letters, digits, `.`, `_` or `-`",
                s.line, s.id
            )));
        }
        names.extend(map_names(&s.id));
        ids.push(id);
    }
    Ok(names)
}

/// Run `sections` (a block of `net`'s, in file order) on `threads` workers with
/// a progress bar and Ctrl-C (which stops starting sections); each finished
/// section's map is drawn into `set` and its outcome reduced to its part.
/// The parts in order, and whether Ctrl-C cut the run short.
pub(crate) fn run_sections(
    net: &NetworkFile,
    sections: &[SectionEntry],
    stream: Stream,
    threads: Option<usize>,
    set: &mut output::OutputSet,
) -> anyhow::Result<(Vec<SectionPart>, bool)> {
    run_sections_keeping(net, sections, stream, threads, set).map(|(p, i, _)| (p, i))
}

/// Every section's run, where it ran (for the report).
type Runs = Vec<Option<(Geometry, SectionRun)>>;

/// [`run_sections`], also returning the runs themselves (for `--report`).
fn run_sections_keeping(
    net: &NetworkFile,
    sections: &[SectionEntry],
    stream: Stream,
    threads: Option<usize>,
    set: &mut output::OutputSet,
) -> anyhow::Result<(Vec<SectionPart>, bool, Runs)> {
    let threads = threads.unwrap_or_else(rayon::current_num_threads);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| CliError::run(format!("cannot start {threads} worker threads: {e}")))?;
    let running = study_out::Cancellable::start();
    let bar = study_out::progress_bar_of(sections.len() as u64, "sections");
    let lane_m = AtomicUsize::new(0);
    let started = std::time::Instant::now();
    let outcomes: Vec<Outcome> = pool.install(|| {
        sections
            .par_iter()
            .map(|entry| {
                if running.cancelled() {
                    return Outcome::NotRun;
                }
                let outcome = match load_section(entry, stream) {
                    Err(e) => Outcome::Failed(format!("{e:#}")),
                    Ok(loaded) => match run_loaded(entry, loaded, net) {
                        Ok((g, r)) => {
                            lane_m.fetch_add(
                                (r.section_m.1 - r.section_m.0) as usize,
                                Ordering::Relaxed,
                            );
                            Outcome::Done(Box::new((g, r)))
                        }
                        Err(e) => Outcome::Failed(e.to_string()),
                    },
                };
                bar.inc(1);
                let km = lane_m.load(Ordering::Relaxed) as f64 / 1000.0;
                bar.set_message(format!(
                    "{km:.1} lane-km, {:.1} lane-km/s",
                    km / started.elapsed().as_secs_f64().max(1e-9)
                ));
                outcome
            })
            .collect()
    });
    bar.finish_and_clear();
    let interrupted = running.cancelled();
    drop(running);
    let mut parts = Vec::with_capacity(sections.len());
    for (e, o) in sections.iter().zip(&outcomes) {
        if let Outcome::Done(b) = o {
            render_map(set, e, &b.1)?;
        }
        parts.push(part_of(e, o));
    }
    let runs = outcomes
        .into_iter()
        .map(|o| match o {
            Outcome::Done(b) => Some(*b),
            _ => None,
        })
        .collect();
    Ok((parts, interrupted, runs))
}

/// Draw a finished section's strip map into `set`.
fn render_map(set: &mut output::OutputSet, e: &SectionEntry, r: &SectionRun) -> anyhow::Result<()> {
    let panels = roadwear::figures::segments::section_panels(&r.vehicles[0].segments, &r.fleet);
    let rows = panels.len();
    for name in map_names(&e.id) {
        let mut panels = panels.clone();
        panels[0].title = format!("Section {} — {}", e.id, panels[0].title);
        plot::render(
            &set.file(&name),
            &panels,
            (rows, 1),
            (1200, 300 * rows as u32),
        )?;
    }
    Ok(())
}

/// What [`write_outputs`] found in the parts.
pub(crate) struct Written {
    /// Sections done.
    pub(crate) done: usize,
    /// Failed sections: id and why.
    pub(crate) failed: Vec<(String, String)>,
    /// `fleet`'s table (for the report).
    pub(crate) fleet: Table,
}

/// Write `segments`, `fleet` (as `tables` say), `network.geojson` and
/// `summary.json` of `net` from the sections' `parts` (every section, in file
/// order) into `set`; `label` is the network file as given. The maps are the
/// caller's (drawn as the sections finish, or copied from shards).
pub(crate) fn write_outputs(
    net: &NetworkFile,
    label: &str,
    tables: &crate::tables::TableArgs,
    mut parts: Vec<SectionPart>,
    interrupted: bool,
    set: &mut output::OutputSet,
) -> anyhow::Result<Written> {
    let who = Provenance::of("network");
    let segments = segments_table(net, &mut parts);
    tables.write(set, "segments", true, &who, &segments)?;
    drop(segments);
    let fleet = fleet_table(net, &mut parts);
    tables.write(set, "fleet", true, &who, &fleet)?;
    if let Some(layer) = geojson(&parts) {
        set.write("network.geojson", layer.as_bytes())?;
    }
    let count = |status: &str| parts.iter().filter(|p| p.status() == status).count();
    let failed: Vec<(String, String)> = parts
        .iter()
        .filter(|p| p.status() == "failed")
        .map(|p| {
            (
                p.summary.id.clone(),
                p.summary.error.clone().unwrap_or_default(),
            )
        })
        .collect();
    let done = count("done");
    let summary = Summary {
        roadwear: env!("CARGO_PKG_VERSION"),
        network: label.to_string(),
        segment_m: net.spec.segments.segment_m,
        p_std_n: net.spec.segments.p_std_n,
        power: net.spec.power,
        lead_in_m: net.spec.lead_in_m,
        fleet: net.fleet.iter().map(fleet_summary).collect(),
        sections_done: done,
        sections_failed: failed.len(),
        sections_not_run: count("not run"),
        interrupted,
        sections: parts.into_iter().map(|p| p.summary).collect(),
    };
    set.write(
        "summary.json",
        (serde_json::to_string_pretty(&summary).unwrap_or_default() + "\n").as_bytes(),
    )?;
    Ok(Written {
        done,
        failed,
        fleet,
    })
}

/// The stderr lines and the exit of `roadwear network` (and of its merge) after
/// its files are in place: the failed sections, Ctrl-C (exit 130), the count.
pub(crate) fn finish(
    w: &Written,
    sections: usize,
    interrupted: bool,
    out: &std::path::Path,
) -> anyhow::Result<()> {
    for (id, m) in &w.failed {
        eprintln!("roadwear: section `{id}` failed: {m}");
    }
    if interrupted {
        study_out::exit_interrupted(w.done, sections, out);
    }
    eprintln!(
        "roadwear: {} of {} sections written to {}",
        w.done,
        sections,
        out.display()
    );
    if !w.failed.is_empty() {
        return Err(CliError::run(format!(
            "{} of {} sections failed (skipped; the others are written, see summary.json): {}",
            w.failed.len(),
            sections,
            w.failed
                .iter()
                .map(|(id, _)| id.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        ))
        .into());
    }
    Ok(())
}

/// Run `roadwear network`.
pub fn run(args: &NetworkArgs) -> anyhow::Result<()> {
    let shard = args.shard.resolve()?;
    let net = load_network(&args.network)?;
    let label = args.network.display().to_string();
    if let Some(shard) = shard {
        return super::network_shard::run_shard(args, &net, shard);
    }
    let names = network_files(&net, &label)?;
    let name_refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let mut set = output::OutputSet::begin(&args.out, args.force, &name_refs)?;
    let (parts, interrupted, runs) =
        run_sections_keeping(&net, &net.sections, args.stream, args.threads, &mut set)?;
    let w = write_outputs(&net, &label, &args.tables, parts, interrupted, &mut set)?;
    if args.report {
        let done: Vec<(&SectionEntry, &Geometry, &SectionRun)> = net
            .sections
            .iter()
            .zip(&runs)
            .filter_map(|(e, r)| r.as_ref().map(|(g, run)| (e, g, run)))
            .collect();
        let failed: Vec<(&SectionEntry, &String)> = w
            .failed
            .iter()
            .filter_map(|(id, m)| net.sections.iter().find(|e| &e.id == id).map(|e| (e, m)))
            .collect();
        let html = crate::report::network::build(&crate::report::network::NetworkReport {
            network_file: &args.network,
            network: &net,
            done: &done,
            failed: &failed,
            fleet: &w.fleet,
            interrupted,
        })?;
        set.write(crate::report::REPORT_FILE, html.as_bytes())?;
    }
    set.commit()?;
    finish(&w, net.sections.len(), interrupted, &args.out)
}

fn fleet_summary(f: &FleetVehicle) -> FleetSummary<'_> {
    FleetSummary {
        name: &f.name,
        trucks_per_day: f.trucks_per_day,
        speed_kmh: f.speed_kmh,
        axles: f.vehicle.axles().len(),
    }
}

fn section_summary(e: &SectionEntry, o: &Outcome) -> SectionSummary {
    let mut s = SectionSummary {
        id: e.id.clone(),
        direction: e.direction.clone(),
        lane: e.lane.clone(),
        profile: e.profile.display().to_string(),
        status: "not run".into(),
        error: None,
        section_m: None,
        vehicles: Vec::new(),
    };
    match o {
        Outcome::Done(b) => {
            let r = &b.1;
            s.status = "done".into();
            s.section_m = Some([r.section_m.0, r.section_m.1]);
            s.vehicles = r
                .vehicles
                .iter()
                .map(|v| VehicleSummary {
                    vehicle: v.vehicle.clone(),
                    speed_kmh: v.speed_kmh,
                    p95_norm_left: Some(v.p95_norm[0]),
                    p95_norm_right: Some(v.p95_norm[1]),
                    warnings: v.warnings.iter().map(|w| w.to_string()).collect(),
                })
                .collect();
        }
        Outcome::Failed(m) => {
            s.status = "failed".into();
            s.error = Some(m.clone());
        }
        Outcome::NotRun => {}
    }
    s
}
