//! Reading the runs back in the study's order and writing `runs.csv` and `failures.csv`.

use roadwear::study::{self, Cell, Item, RunStore, Spread, Study};

use roadwear_io::table::meta::Provenance;
use roadwear_io::table::study::FailureRow;
use roadwear_io::table::{self, TableWriter};

use crate::CliError;
use crate::output::OutputSet;
use crate::tables::{TableArgs, TableFiles, write_error};

/// `failures.csv` (and its sidecar), opened at the first failure.
pub type FailureFile = TableFiles;

/// How a study writes its tables: the flags and who writes them.
#[derive(Debug, Clone)]
pub struct TableOut<'a> {
    /// `--format`, `--csv-comments`.
    pub args: &'a TableArgs,
    /// The command, for the metadata.
    pub who: Provenance,
}

/// Failed runs printed on stderr (the rest are only in `failures.csv`).
const FAILURES_ON_STDERR: usize = 20;

/// What [`write_results`] wrote and gathered.
#[derive(Debug, Clone, Default)]
pub struct Results {
    /// Cells over the realizations, in the study's order (finite ones only).
    pub cells: Vec<Cell>,
    /// Mean IRI of each road's left and right track over its rows, m/km.
    pub iri: Vec<(String, f64, f64)>,
    /// Rows written to `runs.csv`.
    pub rows: usize,
    /// Rows that needed a full nonlinear run.
    pub nonlinear_runs: usize,
    /// Rows with lift-off at some station.
    pub rows_with_liftoff: usize,
    /// Failed runs and cells (in `failures.csv`).
    pub failures: usize,
    /// Rows raising each kind of warning, in `roadwear::warnings::KINDS` order.
    pub warning_rows: [usize; roadwear::warnings::KINDS.len()],
    /// The files written: the runs table's, then the failures' (if any).
    pub files: Vec<String>,
}

impl Results {
    /// `(kind, rows)` of every warning kind some row raised.
    pub fn warning_counts(&self) -> Vec<(&'static str, usize)> {
        roadwear::warnings::KINDS
            .iter()
            .zip(self.warning_rows)
            .filter(|(_, n)| *n > 0)
            .map(|(k, n)| (*k, n))
            .collect()
    }

    /// One stderr line counting the rows with warnings, if any.
    pub fn warning_line(&self) -> Option<String> {
        let counts = self.warning_counts();
        (!counts.is_empty()).then(|| {
            let list: Vec<String> = counts.iter().map(|(k, n)| format!("{k} {n}")).collect();
            format!(
                "rows with warnings (the `warnings` column of runs.csv): {}",
                list.join(", ")
            )
        })
    }
}

impl Results {
    /// Record a failure: a line on stderr (the first few), a row in `failures.csv`.
    pub fn fail(
        &mut self,
        set: &mut OutputSet,
        tables: &TableOut,
        file: &mut Option<FailureFile>,
        row: &FailureRow,
    ) -> Result<(), CliError> {
        self.failures += 1;
        if self.failures <= FAILURES_ON_STDERR {
            eprintln!("roadwear: run failed: {}", row.describe());
        } else if self.failures == FAILURES_ON_STDERR + 1 {
            eprintln!(
                "roadwear: more runs failed; every failure is listed in {}",
                set.target().join("failures.csv").display()
            );
        }
        if file.is_none() {
            let mut w = tables.args.open(set, "failures", false, &tables.who)?;
            w.begin(&[], &table::study::failure_columns())
                .map_err(write_error)?;
            *file = Some(w);
        }
        if let Some(w) = file.as_mut() {
            w.row(&row.values()).map_err(write_error)?;
        }
        Ok(())
    }
}

/// Whether every statistic of a spread is finite.
fn spread_finite(s: &Spread) -> bool {
    [s.mean, s.std, s.p2_5, s.p97_5]
        .iter()
        .all(|x| x.is_finite())
        && s.ci95.is_none_or(|(a, b)| a.is_finite() && b.is_finite())
}

/// Read the study's runs back from `store` in its fixed order and write the
/// `runs` table (`comments` as its preamble, one row per finished run and
/// exponent; CSV and/or Parquet as `tables` say) into `set` as it goes, the
/// failures into `failures.csv` (only if there are any) and on stderr, and
/// gather the cells. The last guard: a row or a cell with a number that is not
/// finite is a failure, never `inf`/`NaN` text.
pub fn write_results<S: RunStore<Error = CliError>>(
    study: &Study,
    store: &mut S,
    set: &mut OutputSet,
    tables: &TableOut,
    labels: bool,
    comments: &[String],
) -> Result<Results, CliError> {
    let mut runs = tables.args.open(set, "runs", true, &tables.who)?;
    let wheels = study.wheel_names();
    let own: Vec<(String, Vec<String>)> = study
        .vehicles
        .iter()
        .map(|v| (v.name.clone(), study.vehicle_wheels(&v.name)))
        .collect();
    let own_wheels = |name: &str| -> &[String] {
        own.iter()
            .find(|(n, _)| n == name)
            .map_or(&[], |(_, w)| w.as_slice())
    };
    runs.begin(comments, &table::study::run_columns(labels, &wheels))
        .map_err(write_error)?;
    let mut out = Results::default();
    let mut failures: Option<FailureFile> = None;
    let mut iri: Vec<(String, f64, f64, usize)> = Vec::new();
    study::visit(study, store, &mut |item| {
        match item {
            Item::Record(r) => {
                if let Some((name, x)) = study::non_finite(
                    (r.iri_left_m_per_km, r.iri_right_m_per_km),
                    std::slice::from_ref(&r.criteria),
                ) {
                    let row = FailureRow {
                        realization: Some(r.realization),
                        seed: r.seed,
                        power: Some(r.criteria.power),
                        vehicle: r.vehicle.clone(),
                        road: r.road.clone(),
                        speed_kmh: r.speed_kmh,
                        crossfall_pct: r.crossfall_pct,
                        reason: format!(
                            "numerical failure: {name} is not finite ({}; not written)",
                            study::non_finite_word(x)
                        ),
                    };
                    return out.fail(set, tables, &mut failures, &row);
                }
                runs.row(&table::study::run_row(
                    r,
                    labels,
                    &wheels,
                    own_wheels(&r.vehicle),
                ))
                .map_err(write_error)?;
                out.rows += 1;
                out.nonlinear_runs += usize::from(r.nonlinear_run);
                out.rows_with_liftoff += usize::from(r.criteria.liftoff_fraction > 0.0);
                for (i, n) in out.warning_rows.iter_mut().enumerate() {
                    *n += usize::from(r.warnings.0 & (1 << i) != 0);
                }
                let i = match iri.iter().position(|(name, ..)| *name == r.road) {
                    Some(i) => i,
                    None => {
                        iri.push((r.road.clone(), 0.0, 0.0, 0));
                        iri.len() - 1
                    }
                };
                iri[i].1 += r.iri_left_m_per_km;
                iri[i].2 += r.iri_right_m_per_km;
                iri[i].3 += 1;
            }
            Item::Failure(f) => out.fail(set, tables, &mut failures, &FailureRow::of_run(f))?,
            Item::Cell(c) => {
                let all = [&c.lr_difference_pct, &c.p95_norm_left, &c.p95_norm_right];
                if all.iter().all(|s| spread_finite(s)) {
                    out.cells.push(c.clone());
                } else {
                    let row = FailureRow {
                        vehicle: c.vehicle.clone(),
                        road: c.road.clone(),
                        speed_kmh: c.speed_kmh,
                        crossfall_pct: c.crossfall_pct,
                        realization: None,
                        seed: None,
                        power: Some(c.power),
                        reason: "numerical failure: the cell's statistics over its realizations \
                                 are not finite (not written)"
                            .into(),
                    };
                    out.fail(set, tables, &mut failures, &row)?;
                }
            }
        }
        Ok(())
    })?;
    runs.finish().map_err(write_error)?;
    out.files.extend_from_slice(runs.names());
    if let Some(mut w) = failures {
        w.finish().map_err(write_error)?;
        out.files.extend_from_slice(w.names());
    }
    out.iri = iri
        .into_iter()
        .map(|(name, l, r, n)| (name, l / n as f64, r / n as f64))
        .collect();
    Ok(out)
}
