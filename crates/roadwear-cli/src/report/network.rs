//! `roadwear network --report`: the fleet, each section's status and strip
//! map, the fleet's ESALs per day.

use std::path::Path;

use roadwear::network::SectionRun;
use roadwear::road::Geometry;
use roadwear_io::fmt_f64;
use roadwear_io::network_file::{NetworkFile, SectionEntry};
use roadwear_io::table::{Column, Table, Value};

use super::{Block, Provenance, Report, Section};

/// What `roadwear network` has at its end, for its report.
pub struct NetworkReport<'a> {
    /// The network file, as given.
    pub network_file: &'a Path,
    /// What it holds.
    pub network: &'a NetworkFile,
    /// The sections run, in file order.
    pub done: &'a [(&'a SectionEntry, &'a Geometry, &'a SectionRun)],
    /// The sections that failed, with why.
    pub failed: &'a [(&'a SectionEntry, &'a String)],
    /// `fleet.csv`'s table.
    pub fleet: &'a Table,
    /// Whether Ctrl-C stopped the run.
    pub interrupted: bool,
}

/// Warnings of the runs listed (the rest are counted; summary.json has them all).
const MAX_WARNINGS: usize = 50;

/// Strip map image size per panel row, pixels (as `map-<id>.svg`).
const MAP_WIDTH: u32 = 1200;
const MAP_ROW_HEIGHT: u32 = 300;

/// The report of a network run, as HTML.
pub fn build(r: &NetworkReport<'_>) -> Result<String, crate::CliError> {
    let net = r.network;
    let spec = &net.spec;
    let run_of = |e: &SectionEntry| {
        r.done
            .iter()
            .find(|(d, ..)| std::ptr::eq(*d, e))
            .map(|(_, s, run)| (*s, *run))
    };
    let error_of = |e: &SectionEntry| {
        r.failed
            .iter()
            .find(|(d, _)| std::ptr::eq(*d, e))
            .map(|(_, m)| m.as_str())
    };
    let provenance = Provenance {
        version: env!("CARGO_PKG_VERSION").to_string(),
        command: super::command_line(),
        seeds: "none: the sections' profiles are measured (read from their files), not synthesized"
            .into(),
        facts: vec![
            ("network file".into(), r.network_file.display().to_string()),
            ("sections".into(), net.sections.len().to_string()),
            (
                "segment length".into(),
                format!("{} m", fmt_f64(spec.segments.segment_m)),
            ),
            ("force exponent n".into(), fmt_f64(spec.power)),
            ("lead-in".into(), format!("{} m", fmt_f64(spec.lead_in_m))),
            (
                "standard wheel load (ESAL)".into(),
                format!("{} N", fmt_f64(spec.segments.p_std_n)),
            ),
        ],
    };

    let mut warnings = Vec::new();
    if r.interrupted {
        warnings.push(format!(
            "Interrupted (Ctrl-C): {} of {} sections were run.",
            r.done.len() + r.failed.len(),
            net.sections.len()
        ));
    }
    for (e, m) in r.failed {
        warnings.push(format!("Section {} failed and is skipped: {m}", e.id));
    }
    let run_warnings: Vec<String> = r
        .done
        .iter()
        .flat_map(|(e, _, run)| {
            run.vehicles.iter().flat_map(move |v| {
                v.warnings
                    .iter()
                    .map(move |w| format!("Section {}, {}: {w}", e.id, v.vehicle))
            })
        })
        .collect();
    let more = run_warnings.len().saturating_sub(MAX_WARNINGS);
    warnings.extend(run_warnings.into_iter().take(MAX_WARNINGS));
    if more > 0 {
        warnings.push(format!(
            "… and {more} more; summary.json lists every section's warnings."
        ));
    }

    // The fleet.
    let mut fleet = Table::new(Column::list(&[
        ("vehicle", ""),
        ("trucks_per_day", "1/day"),
        ("speed_kmh", "km/h"),
        ("axles", ""),
    ]));
    for f in &net.fleet {
        fleet.rows.push(vec![
            Value::text(&f.name),
            Value::Num(f.trucks_per_day),
            Value::Num(f.speed_kmh),
            Value::Int(f.vehicle.axles().len() as u64),
        ]);
    }
    // Per section: its status.
    let mut status = Table::new(Column::list(&[
        ("section_id", ""),
        ("direction", ""),
        ("lane", ""),
        ("profile", ""),
        ("status", ""),
        ("from_m", "m"),
        ("to_m", "m"),
        ("error", ""),
    ]));
    // Per section and vehicle: the whole section's p95.
    let mut p95 = Table::new(Column::list(&[
        ("section_id", ""),
        ("vehicle", ""),
        ("speed_kmh", "km/h"),
        ("p95_norm_left", ""),
        ("p95_norm_right", ""),
        ("warnings", ""),
    ]));
    for e in &net.sections {
        let run = run_of(e);
        let err = error_of(e);
        let (state, from, to) = match (run, err) {
            (Some((_, run)), _) => (
                "done",
                Value::Num(run.section_m.0),
                Value::Num(run.section_m.1),
            ),
            (None, Some(_)) => ("failed", Value::Empty, Value::Empty),
            (None, None) => ("not run", Value::Empty, Value::Empty),
        };
        status.rows.push(vec![
            Value::text(&e.id),
            Value::text(&e.direction),
            Value::text(&e.lane),
            Value::text(e.profile.display().to_string()),
            Value::text(state),
            from,
            to,
            err.map_or(Value::Empty, Value::text),
        ]);
        if let Some((_, run)) = run {
            for v in &run.vehicles {
                p95.rows.push(vec![
                    Value::text(&e.id),
                    Value::text(&v.vehicle),
                    Value::Num(v.speed_kmh),
                    Value::opt_num(Some(v.p95_norm[0])),
                    Value::opt_num(Some(v.p95_norm[1])),
                    Value::Int(v.warnings.len() as u64),
                ]);
            }
        }
    }
    let mut sections = vec![Section {
        heading: "Fleet and sections".into(),
        blocks: vec![
            Block::table("fleet", "The fleet", fleet),
            Block::table("sections", "Each section and how it went", status),
            Block::long_table(
                "section-p95",
                "Each vehicle's p95 / static over the whole section",
                p95,
                "summary.json",
            ),
        ],
    }];
    // Per section run: its strip map.
    let mut maps = Vec::new();
    for (e, _, run) in r.done {
        let Some(first) = run.vehicles.first() else {
            continue;
        };
        let mut panels = roadwear::figures::segments::section_panels(&first.segments, &run.fleet);
        let rows = panels.len();
        if let Some(p) = panels.first_mut() {
            p.title = format!("Section {} — {}", e.id, p.title);
        }
        maps.push(Block::figure(
            &format!("map-{}", crate::commands::network::file_id(&e.id)),
            format!(
                "Section {} ({}, lane {}): IRI, crossfall and the fleet's ESALs per day along the chainage (map-{}.svg).",
                e.id,
                e.direction,
                e.lane,
                crate::commands::network::file_id(&e.id)
            ),
            &panels,
            (rows, 1),
            (MAP_WIDTH, MAP_ROW_HEIGHT * rows as u32),
        )?);
    }
    if !maps.is_empty() {
        sections.push(Section {
            heading: "Strip maps".into(),
            blocks: maps,
        });
    }
    sections.push(Section {
        heading: "Fleet ESALs per day".into(),
        blocks: vec![Block::long_table(
            "fleet-esal",
            "The fleet's dynamic ESALs per day per segment and wheel path (fleet.csv)",
            r.fleet.clone(),
            "fleet.csv",
        )],
    });
    if let Some(b) = super::input_file(r.network_file) {
        sections.push(Section {
            heading: "Network file".into(),
            blocks: vec![b],
        });
    }
    Ok(Report {
        title: format!("roadwear network: {}", r.network_file.display()),
        provenance,
        warnings,
        sections,
    }
    .to_html())
}
