//! `roadwear sweep --report`: the study's inputs, its cells, its figure.

use std::path::Path;

use roadwear::study::{RoadCase, Study};
use roadwear_io::table::{Column, Table, Value};

use super::{Block, Provenance, Report, Section, numbers, road_facts};
use crate::plot::Panel;
use crate::study_out::{Results, RoadSettings};

/// What `roadwear sweep` has at its end, for its report.
pub struct SweepReport<'a> {
    /// The study file, as given.
    pub study_file: &'a Path,
    /// The study it holds.
    pub study: &'a Study,
    /// `cells.csv`'s table.
    pub cells: &'a Table,
    /// The figure's panels, layout and size, as `figure.svg` is drawn.
    pub figure: (&'a [Panel], (usize, usize), (u32, u32)),
    /// What the study wrote.
    pub results: &'a Results,
    /// Rows the study would have had, finished or not.
    pub total_rows: usize,
    /// Whether Ctrl-C stopped it.
    pub interrupted: bool,
}

/// The report of a sweep, as HTML.
pub fn build(r: &SweepReport<'_>) -> Result<String, crate::CliError> {
    let study = r.study;
    let res = r.results;
    let mut facts = vec![
        ("study file".to_string(), r.study_file.display().to_string()),
        (
            "vehicles".to_string(),
            study
                .vehicles
                .iter()
                .map(|v| v.name.clone())
                .collect::<Vec<_>>()
                .join("; "),
        ),
        (
            "roads".to_string(),
            study
                .roads
                .iter()
                .map(RoadCase::label)
                .collect::<Vec<_>>()
                .join("; "),
        ),
        (
            "speeds".to_string(),
            format!("{} km/h", numbers(&study.speeds_kmh)),
        ),
        (
            "crossfalls".to_string(),
            format!("{} %", numbers(&study.crossfalls_pct)),
        ),
        ("force exponents n".to_string(), numbers(&study.powers)),
        ("realizations".to_string(), study.realizations.to_string()),
    ];
    facts.extend(road_facts(&RoadSettings::from(&study.road_spec)));
    let provenance = Provenance {
        version: env!("CARGO_PKG_VERSION").to_string(),
        command: super::command_line(),
        seeds: roadwear::study::realization_note(study.seed, study.realizations, false),
        facts,
    };

    let mut warnings = Vec::new();
    if r.interrupted {
        warnings.push(format!(
            "Interrupted (Ctrl-C): {} of {} rows were run; the tables and the figure hold those only.",
            res.rows, r.total_rows
        ));
    }
    if res.failures > 0 {
        warnings.push(format!(
            "{} run(s) failed and are left out of the cells; failures.csv lists each with its reason.",
            res.failures
        ));
    }
    warnings.extend(super::study_warnings(&res.warning_counts(), res.rows));

    let mut iri = Table::new(Column::list(&[
        ("road", ""),
        ("iri_left_m_per_km", "m/km"),
        ("iri_right_m_per_km", "m/km"),
    ]));
    for (road, l, rt) in &res.iri {
        iri.rows
            .push(vec![Value::text(road), Value::Num(*l), Value::Num(*rt)]);
    }
    let highest = res
        .cells
        .iter()
        .max_by(|a, b| a.p95_norm_left.mean.total_cmp(&b.p95_norm_left.mean));
    let mut results = vec![Block::text(format!(
        "{} of {} rows (runs × exponents) in {} cells: {} vehicle(s) × {} road(s) × {} speed(s) × {} crossfall(s) × {} exponent(s), \
         {} realization(s) of the synthetic roads. p95 is the 95th percentile of the aggregate force A = Σ P^n over the axles of a wheel path, \
         over the static aggregate at zero crossfall.",
        res.rows,
        r.total_rows,
        res.cells.len(),
        study.vehicles.len(),
        study.roads.len(),
        study.speeds_kmh.len(),
        study.crossfalls_pct.len(),
        study.powers.len(),
        study.realizations
    ))];
    if let Some(h) = highest {
        results.push(Block::text(format!(
            "Highest left p95 / static: {:.3} ({}, {}, {} km/h, {} % crossfall, n = {}; right {:.3}).",
            h.p95_norm_left.mean,
            h.vehicle,
            h.road,
            roadwear_io::fmt_f64(h.speed_kmh),
            roadwear_io::fmt_f64(h.crossfall_pct),
            roadwear_io::fmt_f64(h.power),
            h.p95_norm_right.mean
        )));
    }
    let (panels, layout, size) = r.figure;
    results.push(Block::figure(
        "sweep",
        "p95 / static of the left (solid) and right (dashed) wheel path against the road's IRI, one colour per crossfall (figure.svg).",
        panels,
        layout,
        size,
    )?);
    results.push(Block::long_table(
        "cells",
        "The cells: per vehicle, road, speed, crossfall and exponent, over the realizations (cells.csv).",
        r.cells.clone(),
        "cells.csv",
    ));
    results.push(Block::table(
        "road-iri",
        "Each road's IRI per wheel path, mean over its rows.",
        iri,
    ));

    let mut sections = vec![Section {
        heading: "Results".into(),
        blocks: results,
    }];
    if let Some(b) = super::input_file(r.study_file) {
        sections.push(Section {
            heading: "Study file".into(),
            blocks: vec![b],
        });
    }
    Ok(Report {
        title: format!("roadwear sweep: {}", r.study_file.display()),
        provenance,
        warnings,
        sections,
    }
    .to_html())
}
