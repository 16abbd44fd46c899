//! `roadwear simulate`: the truck over one road at one speed and crossfall
//! (MODEL.md 3–5).
//!
//! Writes into `--out DIR`:
//!
//! | file | what |
//! | --- | --- |
//! | `forces.csv` | per station: distance, the four tyre forces (N) and the left/right aggregate `Σ_axles P^n` (N^n); the inputs and units in `forces.csv.meta.json` (or as `#` lines with `--csv-comments`; `forces.parquet` with `--format parquet`/`both`: [`crate::tables`]) |
//! | `summary.json` | inputs, IRI of both tracks over the section, the damage criteria (MODEL.md 4), static loads, lift-off, load equivalency, warnings |
//! | `forces.svg`, `forces.png` | front and rear tyre forces with their static loads, and the aggregates normalized by the static zero-crossfall aggregate with their 95th percentiles |
//! | `segments.csv` | with `--segment M`: per segment of `M` m (MODEL.md 7.3) its chainage, IRI per track, crossfall, curvature, p95 and mean of the normalized aggregates, L–R difference and ratio, DAFC and ESALs per wheel path; the `segments:` line of its preamble names the short last segment |
//! | `segments.svg`, `segments.png` | with `--segment`: IRI, crossfall and the p95 of each wheel path per segment along the road |
//!
//! Stations on a road file: its recorded section (`# section_m:`, ERD
//! `SECTION`) if it has one and none of `--section`, `--lead-in`, `--length` is
//! given; else `--section FROM:TO` in the file's own chainage (the run starts
//! `--lead-in`, default 100 m, before it, or at the road's start); else every
//! sample from the road's start + `--lead-in` for `--length`, or to the end.
//! Always clipped to the last station both axles reach (the road's end minus the
//! wheelbase). The vehicle starts on the road (MODEL.md 7.1), so any lead-in of at
//! least the wheelbase works; one shorter than the start transient's settling
//! distance gets a warning. A synthesized road (`--iri`) is laid out exactly for
//! the asked lead-in and length, with `max(10 m, wheelbase + 1 m)` of road after it.

mod args;
mod files;
mod setup;
mod summary;

pub use args::*;
pub use files::*;
pub use setup::*;
pub use summary::*;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use roadwear::vehicle::Model;

use crate::CliError;
use crate::commands::print_stdout;
use crate::commands::vehicle;
use crate::formats::fmt_f64;
use crate::output;
use crate::plot;
use crate::tables::{self, TableArgs};
use roadwear_io::table::meta::Provenance;

/// The short report on stdout.
fn human_summary(o: &Outcome, out: &Path, files: &[PathBuf]) -> String {
    let s = &o.summary;
    let i = &s.inputs;
    let c = &o.criteria;
    let mut t = String::new();
    let road = match &i.road {
        RoadSource::File(f) => f.clone(),
        RoadSource::Generated(g) => format!(
            "generated, IRI {} m/km, seed {}",
            fmt_f64(g.iri_m_per_km),
            g.seed
        ),
    };
    let iri = |v: Option<f64>| v.map_or_else(|| "n/a".to_string(), |v| format!("{v:.3}"));
    let _ = writeln!(
        t,
        "road       {road}; IRI left {}, right {} m/km",
        iri(s.iri_left),
        iri(s.iri_right)
    );
    let _ = writeln!(
        t,
        "section    {}–{} m, {} stations at {} m",
        roadwear::fmt::human_m(i.section_m[0], i.dx_m),
        roadwear::fmt::human_m(i.section_m[1], i.dx_m),
        i.stations,
        fmt_f64(i.dx_m)
    );
    let _ = writeln!(
        t,
        "run        {}, {} km/h, crossfall {} %, power {}",
        i.vehicle,
        fmt_f64(i.speed_kmh),
        fmt_f64(i.crossfall_pct),
        fmt_f64(i.power)
    );
    let _ = writeln!(
        t,
        "p95/static left {:.4}, right {:.4}; L–R difference {:.2} %",
        c.p95_norm_left, c.p95_norm_right, c.lr_difference_pct
    );
    let _ = writeln!(
        t,
        "DAFC       left {:.4}, right {:.4}",
        c.dafc_left, c.dafc_right
    );
    let _ = writeln!(
        t,
        "lift-off   {} of {} stations ({:.2} %)",
        s.liftoff_stations,
        i.stations,
        100.0 * s.liftoff_fraction
    );
    let names: Vec<String> = files
        .iter()
        .map(|f| {
            f.file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
        })
        .collect();
    let _ = writeln!(t, "wrote      {}: {}", out.display(), names.join(", "));
    t
}

/// The figures `--segment` adds (beside the `segments` table).
const SEGMENT_FIGURES: [&str; 2] = ["segments.svg", "segments.png"];

/// Which run this is, for a failure's message: vehicle, road, speed, crossfall (seed).
fn run_identity(args: &SimulateArgs, vehicle_name: &str, source: &RoadSource) -> String {
    let road = match source {
        RoadSource::File(f) => format!("road `{f}`"),
        RoadSource::Generated(g) => format!(
            "road `iso8608 IRI {} m/km` (seed {})",
            fmt_f64(g.iri_m_per_km),
            g.seed
        ),
    };
    let crossfall = match (&args.geometry, args.crossfall) {
        (Some(g), _) => format!("geometry `{}`", g.display()),
        (None, Some(c)) => format!("{} % crossfall", fmt_f64(c)),
        (None, None) => "the road file's geometry".to_string(),
    };
    format!(
        "vehicle `{vehicle_name}`, {road}, {} km/h, {crossfall}",
        fmt_f64(args.speed)
    )
}

/// Run `roadwear simulate`.
pub fn run(args: &SimulateArgs) -> anyhow::Result<()> {
    let (params, vehicle_name) = vehicle::load(args.vehicle.as_deref())?;
    let mut setup = setup(args, params.length_m())?;
    // Check the model (crossfall, static loads) before touching the output directory.
    let with_vehicle = |e: roadwear::Error| {
        let e = anyhow::Error::new(e);
        match &args.vehicle {
            Some(p) => e.context(p.display().to_string()),
            None => e,
        }
    };
    // At the steepest crossfalls either way (a curve's own check comes with the run).
    let g = &setup.geometry;
    for c in [
        g.crossfall_pct
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min),
        g.crossfall_pct
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max),
    ] {
        Model::new(&params, c)
            .and_then(|m| m.static_state())
            .map_err(with_vehicle)?;
    }
    if let Some(seg) = args.segment
        && seg < setup.profile.dx_m
    {
        return Err(CliError::input(format!(
            "--segment: got {} m, expected at least the road's sample spacing, {} m",
            fmt_f64(seg),
            fmt_f64(setup.profile.dx_m)
        ))
        .into());
    }
    let mut names: Vec<String> = TableArgs::all_names("forces").to_vec();
    names.extend(["summary.json", "forces.svg", "forces.png"].map(String::from));
    if args.segment.is_some() {
        names.extend(TableArgs::all_names("segments"));
        names.extend(SEGMENT_FIGURES.map(String::from));
    }
    let check: Vec<&str> = names.iter().map(String::as_str).collect();
    let mut set = output::OutputSet::begin(&args.out, args.force, &check)?;
    let identity = run_identity(args, &vehicle_name, &setup.source);
    let outcome = compute(args, &params, &vehicle_name, &mut setup)
        .map_err(|e| e.context(format!("the run of {identity}")))?;

    let who = Provenance::of("simulate");
    let mut written: Vec<String> = Vec::new();
    let inputs = input_lines(&outcome.summary);
    let mut forces = args.tables.open(&mut set, "forces", true, &who)?;
    write_forces(&mut forces, &outcome, &inputs).map_err(tables::write_error)?;
    written.extend_from_slice(forces.names());
    drop(forces);
    set.write("summary.json", summary_json(&outcome.summary).as_bytes())?;
    written.push("summary.json".into());
    let units: Vec<String> = {
        let names = params.unit_names();
        params
            .axles()
            .iter()
            .map(|a| names[a.unit].clone())
            .collect()
    };
    let panels = roadwear::figures::forces::panels(
        &outcome.run,
        &outcome.criteria,
        &outcome.aggregate,
        &units,
    );
    let rows = panels.len() as u32;
    for f in ["forces.svg", "forces.png"] {
        plot::render(
            &set.file(f),
            &panels,
            (rows as usize, 1),
            (1200, 420 * rows),
        )?;
        written.push(f.into());
    }
    if let (Some(segments), Some(segment_m)) = (&outcome.segments, args.segment) {
        let mut table = args.tables.open(&mut set, "segments", true, &who)?;
        write_segments(&mut table, &outcome, segments, segment_m, &inputs)
            .map_err(tables::write_error)?;
        written.extend_from_slice(table.names());
        drop(table);
        let panels = roadwear::figures::segments::panels(segments);
        let rows = panels.len() as u32;
        for f in SEGMENT_FIGURES {
            plot::render(
                &set.file(f),
                &panels,
                (rows as usize, 1),
                (1200, 300 * rows),
            )?;
            written.push(f.into());
        }
    }
    set.commit()?;
    let files: Vec<PathBuf> = written.iter().map(|f| args.out.join(f)).collect();
    print_stdout(&human_summary(&outcome, &args.out, &files))
}
