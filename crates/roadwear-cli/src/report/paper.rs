//! `roadwear paper --report`: Table 5-1 as computed beside the paper's, the
//! differences, the section-5 values, Figures 5-1 and 4-4.

use roadwear::figures;
use roadwear::paper::{BandStat, Figure44, POWER, Section5, TableRow};
use roadwear::study::{PAPER_CROSSFALL_PCT, PAPER_IRI_M_PER_KM, PAPER_SPEED_KMH, Study};
use roadwear_io::fmt_f64;
use roadwear_io::table::{Column, Table, Value};

use super::{Block, Provenance, Report, Section, numbers, road_facts};
use crate::plot::Panel;
use crate::study_out::{Results, RoadSettings};

/// What `roadwear paper` has at its end, for its report.
pub struct PaperReport<'a> {
    /// The study run (the paper's grid, its vehicle or `--vehicle`'s).
    pub study: &'a Study,
    /// The vehicle's name (the preset's or the `--vehicle` argument).
    pub vehicle: &'a str,
    /// Whether the vehicle is the paper's truck (Table 3-1).
    pub paper_truck: bool,
    /// Table 5-1's cells, ours and the paper's.
    pub rows: &'a [TableRow],
    /// |ours − paper| per IRI band.
    pub bands: &'a [BandStat],
    /// The section-5 values, ours and the paper's.
    pub section5: &'a [Section5],
    /// Figure 5-1's panels, layout and size, as `figure5_1.svg` is drawn.
    pub figure5_1: (&'a [Panel], (usize, usize), (u32, u32)),
    /// Figure 4-4's run and image size (`None`: not drawn).
    pub figure4_4: Option<(&'a Figure44, (u32, u32))>,
    /// What the study wrote.
    pub results: &'a Results,
    /// Rows the study would have had, finished or not.
    pub total_rows: usize,
    /// Whether Ctrl-C stopped it.
    pub interrupted: bool,
    /// The note on the realizations (seeds).
    pub note: &'a str,
}

/// `x` rounded to `digits` decimals (for the report's derived tables; the CSV keep every digit).
fn round(x: f64, digits: i32) -> Value {
    let k = 10f64.powi(digits);
    Value::Num((x * k).round() / k)
}

/// A table over the paper's grid: rows speed × crossfall, one column per IRI.
fn grid(rows: &[TableRow], unit: &str, cell: impl Fn(&TableRow) -> String) -> Table {
    let mut cols = Column::list(&[("speed_kmh", "km/h"), ("crossfall_pct", "%")]);
    for iri in PAPER_IRI_M_PER_KM {
        cols.push(Column::new(format!("IRI {} m/km", fmt_f64(iri)), unit));
    }
    let mut t = Table::new(cols);
    for speed in PAPER_SPEED_KMH {
        for c in PAPER_CROSSFALL_PCT {
            let mut row = vec![Value::Num(speed), Value::Num(c)];
            for iri in PAPER_IRI_M_PER_KM {
                let r = rows.iter().find(|r| {
                    r.speed_kmh == speed && r.crossfall_pct == c && r.iri_m_per_km == iri
                });
                row.push(r.map_or(Value::text("–"), |r| Value::Text(cell(r))));
            }
            t.rows.push(row);
        }
    }
    t
}

/// The report of `roadwear paper`, as HTML.
pub fn build(r: &PaperReport<'_>) -> Result<String, crate::CliError> {
    let study = r.study;
    let res = r.results;
    let mut facts = vec![
        ("vehicle".to_string(), r.vehicle.to_string()),
        (
            "speeds".to_string(),
            format!("{} km/h", numbers(&study.speeds_kmh)),
        ),
        (
            "crossfalls".to_string(),
            format!("{} %", numbers(&study.crossfalls_pct)),
        ),
        (
            "IRI levels".to_string(),
            format!("{} m/km", numbers(&PAPER_IRI_M_PER_KM)),
        ),
        ("force exponent n".to_string(), fmt_f64(POWER)),
        ("realizations".to_string(), study.realizations.to_string()),
    ];
    facts.extend(road_facts(&RoadSettings::from(&study.road_spec)));
    let provenance = Provenance {
        version: env!("CARGO_PKG_VERSION").to_string(),
        command: super::command_line(),
        seeds: r.note.to_string(),
        facts,
    };

    let mut warnings = Vec::new();
    if r.interrupted {
        warnings.push(format!(
            "Interrupted (Ctrl-C): {} of {} rows were run; unfinished cells show –.",
            res.rows, r.total_rows
        ));
    }
    if res.failures > 0 {
        warnings.push(format!(
            "{} run(s) failed and are left out of the cells; failures.csv lists each with its reason.",
            res.failures
        ));
    }
    if r.figure4_4.is_none() {
        warnings.push("Figure 4-4 is not drawn: its run did not finish.".to_string());
    }
    if !r.paper_truck {
        warnings.push(format!(
            "The vehicle is {}, not the paper's truck (Table 3-1): the paper's numbers are its truck's.",
            r.vehicle
        ));
    }
    warnings.extend(super::study_warnings(&res.warning_counts(), res.rows));

    let mean = if study.realizations > 1 {
        format!(
            " Ours is the mean over {} road realizations.",
            study.realizations
        )
    } else {
        String::new()
    };
    let mut t51 = vec![
        Block::text(format!(
            "Left-right difference of the 95th-percentile aggregate fourth-power force, %: \
             100·(p95 left − p95 right)/p95 right, per speed, crossfall and IRI.{mean} \
             Each cell: ours (the paper's)."
        )),
        Block::table(
            "table5-1-grid",
            "Table 5-1, ours (paper), %",
            grid(r.rows, "%", |t| {
                format!("{:.2} ({:.2})", t.ours.mean, t.paper_pct)
            }),
        ),
        Block::table(
            "table5-1-diff",
            "Table 5-1, ours − paper, percentage points",
            grid(r.rows, "pp", |t| format!("{:+.2}", t.diff_pp())),
        ),
    ];
    let mut bands = Table::new(Column::list(&[
        ("IRI band", ""),
        ("cells", ""),
        ("worst |ours − paper|", "pp"),
        ("where (km/h, %, m/km): ours vs paper", ""),
        ("RMS ours − paper", "pp"),
    ]));
    for b in r.bands {
        let at = b.worst_at.as_ref().map_or_else(
            || "–".to_string(),
            |w| {
                format!(
                    "{}, {}, {}: {:.2} vs {:.2}",
                    fmt_f64(w.speed_kmh),
                    fmt_f64(w.crossfall_pct),
                    fmt_f64(w.iri_m_per_km),
                    w.ours_pct,
                    w.paper_pct
                )
            },
        );
        let num = |x: f64| {
            if x.is_finite() {
                round(x, 2)
            } else {
                Value::text("–")
            }
        };
        bands.rows.push(vec![
            Value::text(&b.band),
            Value::Int(b.cells as u64),
            num(b.worst_abs_diff_pp),
            Value::Text(at),
            num(b.rms_diff_pp),
        ]);
    }
    t51.push(Block::table(
        "table5-1-bands",
        "|ours − paper| per IRI band (cumulative)",
        bands,
    ));
    t51.push(Block::table(
        "table5-1",
        "Table 5-1 as written to table5_1.csv (every digit)",
        roadwear_io::table::paper::table5_1(r.rows, study.realizations, r.note),
    ));

    let mut s5 = Table::new(Column::list(&[
        ("speed_kmh", "km/h"),
        ("iri_m_per_km", "m/km"),
        ("crossfall_pct", "%"),
        ("left, ours", ""),
        ("left, paper", ""),
        ("left, difference", "%"),
        ("right, ours", ""),
        ("right, paper", ""),
        ("right, difference", "%"),
    ]));
    for v in r.section5 {
        s5.rows.push(vec![
            Value::Num(v.speed_kmh),
            Value::Num(v.iri_m_per_km),
            Value::Num(v.crossfall_pct),
            round(v.left.ours, 3),
            Value::Num(v.left.paper),
            round(v.left.diff_pct, 1),
            round(v.right.ours, 3),
            Value::Num(v.right.paper),
            round(v.right.diff_pct, 1),
        ]);
    }
    let (panels, layout, size) = r.figure5_1;
    let mut figs = vec![
        Block::text(
            "The normalized p95 aggregate force (p95 over the static aggregate at zero crossfall) \
             at the values the paper's section 5 quotes, ours and the paper's.",
        ),
        Block::table("section5", "Section 5 values, p95 / static", s5),
        Block::figure(
            "5-1",
            "Figure 5-1: p95 / static of the left and right wheel path per speed against IRI, one line per crossfall; \
             the section-5 values as markers (figure5_1.svg).",
            panels,
            layout,
            size,
        )?,
    ];
    if let Some((f, size)) = r.figure4_4 {
        figs.push(Block::figure(
            "4-4",
            format!(
                "Figure 4-4: the left aggregate force along the road at 2 m/km, 80 km/h, 2 % crossfall \
                 (seed {}), its p95 and the static level (figure4_4.svg).",
                f.seed
            ),
            &[figures::paper::figure_4_4(f)],
            (1, 1),
            size,
        )?);
    }
    Ok(Report {
        title: "roadwear paper: the paper's study reproduced and compared".into(),
        provenance,
        warnings,
        sections: vec![
            Section {
                heading: "Table 5-1 compared with the paper".into(),
                blocks: t51,
            },
            Section {
                heading: "Section 5 values and the figures".into(),
                blocks: figs,
            },
        ],
    }
    .to_html())
}
