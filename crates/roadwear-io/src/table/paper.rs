//! Table 5-1, ours against the paper's: `table5_1.csv` (the columns of
//! [`roadwear::paper::TABLE5_1_COLUMNS`]) and `table5_1.md` (laid out like the
//! paper, with the differences and the band summary).

use std::fmt::Write as _;

use roadwear::paper::{BandStat, TABLE5_1_COLUMNS, TABLE5_1_SPREAD_COLUMNS, TableRow};
use roadwear::study::{PAPER_CROSSFALL_PCT, PAPER_IRI_M_PER_KM, PAPER_SPEED_KMH};

use super::{Table, Value};
use crate::{fmt_f64, one_line};

/// Table 5-1 as a table: ours, the paper's, the difference; with more than
/// one realization also the count, the t-interval of the mean and the spread
/// of single realizations. `note` (on the realizations) joins the preamble.
pub fn table5_1(rows: &[TableRow], realizations: usize, note: &str) -> Table {
    let intervals = realizations > 1;
    let mut columns = super::study::typed_columns(TABLE5_1_COLUMNS);
    if intervals {
        columns.extend(super::study::typed_columns(TABLE5_1_SPREAD_COLUMNS));
    }
    let mut t = Table::new(columns);
    t.preamble.push(format!(
        "Table 5-1: left-right difference of the 95th-percentile aggregate fourth-power force, %. \
         ours_pct = our value{}; paper_pct = the paper's Table 5-1; diff_pp = ours_pct - paper_pct, percentage points{}",
        if intervals {
            " (mean over the seeds)"
        } else {
            ""
        },
        if intervals {
            "; n = realizations; ci95 = 95 % t-interval of the mean; p2_5/p97_5 = 2.5/97.5 percentiles of \
             single realizations (where one realization, like the paper's, may fall)"
        } else {
            ""
        }
    ));
    t.preamble.push(note.to_string());
    for r in rows {
        let mut f = vec![
            Value::Num(r.speed_kmh),
            Value::Num(r.crossfall_pct),
            Value::Num(r.iri_m_per_km),
            Value::Num(r.ours.mean),
            Value::Num(r.paper_pct),
            Value::Num(r.diff_pp()),
        ];
        if intervals {
            f.push(Value::Int(r.ours.n as u64));
            let (lo, hi) = r.ours.ci95.unzip();
            f.extend([lo, hi].map(Value::opt_num));
            f.extend([r.ours.p2_5, r.ours.p97_5].map(Value::Num));
        }
        t.rows.push(f);
    }
    t
}

fn find_row(rows: &[TableRow], speed: f64, crossfall: f64, iri: f64) -> Option<&TableRow> {
    rows.iter()
        .find(|r| r.speed_kmh == speed && r.crossfall_pct == crossfall && r.iri_m_per_km == iri)
}

/// One Markdown table over the paper's grid: rows speed × crossfall, columns IRI.
fn md_grid(s: &mut String, rows: &[TableRow], cell: impl Fn(&TableRow) -> String) {
    s.push_str("| speed (km/h) | crossfall (%) |");
    for iri in PAPER_IRI_M_PER_KM {
        let _ = write!(s, " IRI {} |", fmt_f64(iri));
    }
    s.push_str("\n| ---: | ---: |");
    for _ in PAPER_IRI_M_PER_KM {
        s.push_str(" ---: |");
    }
    s.push('\n');
    for speed in PAPER_SPEED_KMH {
        for (k, c) in PAPER_CROSSFALL_PCT.iter().enumerate() {
            let label = if k == 0 {
                fmt_f64(speed)
            } else {
                String::new()
            };
            let _ = write!(s, "| {label} | {} |", fmt_f64(*c));
            for iri in PAPER_IRI_M_PER_KM {
                let text = find_row(rows, speed, *c, iri).map_or_else(|| "–".to_string(), &cell);
                let _ = write!(s, " {text} |");
            }
            s.push('\n');
        }
    }
}

/// `table5_1.md`: ours (paper), the differences, the band summary and the note.
pub fn table5_1_md(
    rows: &[TableRow],
    bands: &[BandStat],
    realizations: usize,
    note: &str,
    interrupted: bool,
) -> String {
    let mut s = String::new();
    s.push_str("# Table 5-1: left-right difference of the 95th-percentile aggregate fourth-power force (%)\n\n");
    if interrupted {
        s.push_str("**Interrupted:** only the cells finished before Ctrl-C are filled in (`–`: not run).\n\n");
    }
    // Which cells hold fewer realizations than asked (Ctrl-C, failed runs): say so, with a grid of counts.
    let partial = interrupted || rows.iter().any(|r| r.ours.n < realizations);
    if partial {
        let _ = writeln!(
            s,
            "**Incomplete:** not every cell holds all {realizations} realization{}; the table \
             \"Realizations per cell\" below gives each cell's count.\n",
            if realizations == 1 { "" } else { "s" }
        );
    }
    let _ = writeln!(
        s,
        "Each cell: ours (paper){}. Ours: `roadwear paper`, Table 3-1 truck, n = 4.\n",
        if realizations > 1 {
            format!(", ours the mean over {realizations} road realizations")
        } else {
            String::new()
        }
    );
    md_grid(&mut s, rows, |r| {
        format!("{:.2} ({:.2})", r.ours.mean, r.paper_pct)
    });
    s.push_str("\n## Difference, ours - paper (percentage points)\n\n");
    md_grid(&mut s, rows, |r| format!("{:+.2}", r.diff_pp()));
    s.push_str("\n## Summary of |ours - paper| (percentage points)\n\n");
    s.push_str("| IRI band | cells | worst | where (km/h, %, m/km) | RMS |\n| --- | ---: | ---: | --- | ---: |\n");
    for b in bands {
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
                format!("{x:.2}")
            } else {
                "–".to_string()
            }
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {at} | {} |",
            b.band,
            b.cells,
            num(b.worst_abs_diff_pp),
            num(b.rms_diff_pp)
        );
    }
    if partial {
        s.push_str("\n## Realizations per cell\n\n");
        md_grid(&mut s, rows, |r| r.ours.n.to_string());
    }
    let _ = writeln!(s, "\nNote on realizations: {}.", one_line(note));
    s
}

#[cfg(test)]
mod unit_tests {
    use super::*;
    use roadwear::paper::band_stats;
    use roadwear::study::{Spread, paper_table_5_1};

    fn spread(mean: f64) -> Spread {
        Spread {
            n: 1,
            mean,
            std: 0.0,
            ci95: None,
            p2_5: mean,
            p97_5: mean,
        }
    }

    fn row(speed: f64, c: f64, iri: f64, ours: f64) -> TableRow {
        TableRow {
            speed_kmh: speed,
            crossfall_pct: c,
            iri_m_per_km: iri,
            ours: spread(ours),
            paper_pct: paper_table_5_1(speed, c, iri).unwrap(),
        }
    }

    #[test]
    fn bands_are_cumulative_and_find_the_worst() {
        let p = |s, c, i| paper_table_5_1(s, c, i).unwrap();
        let rows = vec![
            row(80.0, 2.0, 1.0, p(80.0, 2.0, 1.0) + 0.5),
            row(80.0, 2.0, 4.0, p(80.0, 2.0, 4.0) - 1.0),
            row(80.0, 2.0, 10.0, p(80.0, 2.0, 10.0) + 3.0),
        ];
        let b = band_stats(&rows);
        assert_eq!(b.iter().map(|x| x.cells).collect::<Vec<_>>(), [1, 2, 3]);
        assert!((b[0].worst_abs_diff_pp - 0.5).abs() < 1e-9);
        assert!((b[1].worst_abs_diff_pp - 1.0).abs() < 1e-9);
        assert!((b[2].worst_abs_diff_pp - 3.0).abs() < 1e-9);
        assert_eq!(b[2].worst_at.as_ref().unwrap().iri_m_per_km, 10.0);
        // RMS of 0.5, −1, 3 = sqrt((0.25 + 1 + 9)/3).
        assert!((b[2].rms_diff_pp - (10.25f64 / 3.0).sqrt()).abs() < 1e-9);
    }

    #[test]
    fn interrupted_table_says_how_many_realizations_each_cell_holds() {
        let mut a = row(40.0, 0.0, 0.5, 0.0);
        a.ours.n = 3;
        let mut b = row(40.0, 0.0, 1.0, 0.0);
        b.ours.n = 2;
        let rows = vec![a, b];
        let md = table5_1_md(&rows, &band_stats(&rows), 3, "note", true);
        assert!(md.contains("**Interrupted:**"), "{md}");
        assert!(
            md.contains("not every cell holds all 3 realizations"),
            "{md}"
        );
        let grid = md
            .split("## Realizations per cell")
            .nth(1)
            .expect("the grid");
        assert!(grid.contains("| 40 | 0 | 3 | 2 | – |"), "{grid}");
        // Empty bands print a dash, not NaN.
        let md = table5_1_md(&[], &band_stats(&[]), 1, "note", true);
        assert!(!md.contains("NaN"), "{md}");
        assert!(md.contains("| all | 0 | – | – | – |"), "{md}");
        // A table whose cells hold every realization has no such grid.
        let rows = vec![row(40.0, 0.0, 0.5, 0.0)];
        let md = table5_1_md(&rows, &band_stats(&rows), 1, "note", false);
        assert!(
            !md.contains("Incomplete") && !md.contains("Realizations per cell"),
            "{md}"
        );
    }

    #[test]
    fn markdown_lays_out_the_paper_grid() {
        let rows = vec![row(40.0, 0.0, 0.5, 0.0)];
        let md = table5_1_md(&rows, &band_stats(&rows), 1, "note", false);
        assert!(md.contains("| 40 | 0 | 0.00 (-0.01) | – |"), "{md}");
        assert!(md.contains("| +0.01 |"), "{md}");
        // 5 speeds × 6 crossfalls rows in each of the two grids
        assert_eq!(
            md.lines()
                .filter(|l| l.starts_with("| ") && l.contains(" | 5 |"))
                .count(),
            10
        );
    }
}
