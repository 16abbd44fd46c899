//! `roadwear.sweep` and `roadwear.paper`: studies ([`roadwear::study::run`]),
//! their tables (`runs.csv`, `cells.csv`, `failures.csv`, `table5_1.csv`) as
//! column dicts with the CLI's column names.

use std::path::PathBuf;

use pyo3::prelude::*;
use pyo3::types::PyDict;
use roadwear::study::{self, RoadCase, Study, StudyOutcome, VehicleCase};
use roadwear_io::study_file;
use roadwear_io::table::{Table, study as tables};

use crate::road::Road;
use crate::{columns, errors, vehicle};

/// A study's results: column dicts with the CLI's columns.
#[pyclass(frozen, get_all, module = "roadwear")]
pub struct StudyResult {
    /// One row per run and force exponent (`runs.csv`).
    pub runs: Py<PyDict>,
    /// One row per cell over the realizations (`cells.csv`): mean, std, 95 %
    /// t-interval and 2.5/97.5 percentiles of the normalized p95s and L–R difference.
    pub cells: Py<PyDict>,
    /// The runs that failed (`failures.csv`), with the library's reason.
    pub failures: Py<PyDict>,
    /// `roadwear.paper` only: Table 5-1, ours against the paper's (`table5_1.csv`).
    pub table5_1: Option<Py<PyDict>>,
    /// Rows the full study has.
    pub total_rows: usize,
}

#[pymethods]
impl StudyResult {
    fn __repr__(&self, py: Python<'_>) -> String {
        let rows = |d: &Py<PyDict>| {
            d.bind(py)
                .values()
                .iter()
                .next()
                .and_then(|c| c.len().ok())
                .unwrap_or(0)
        };
        format!(
            "StudyResult({} runs rows, {} cells, {} failures)",
            rows(&self.runs),
            rows(&self.cells),
            rows(&self.failures)
        )
    }
}

/// Run `study` with the GIL released, on `threads` workers (default: rayon's pool).
fn run(py: Python<'_>, study: &Study, threads: Option<usize>) -> PyResult<StudyOutcome> {
    let go = || study::run(study, &());
    let out = match threads {
        None => py.detach(go),
        Some(0) => return Err(errors::arg("threads", 0, "at least 1 worker thread")),
        Some(n) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| errors::RoadwearError::new_err(format!("threads: {e}")))?;
            py.detach(|| pool.install(go))
        }
    };
    out.map_err(errors::lib)
}

/// The runs, cells and failures tables of an outcome; `labels`: the sweep's
/// layout (`vehicle,road,power` first), else the paper's.
fn tables_of(
    study: &Study,
    out: &StudyOutcome,
    labels: bool,
) -> (Table, Vec<study::Cell>, Table, Table) {
    let wheels = study.wheel_names();
    let own: Vec<(String, Vec<String>)> = study
        .vehicles
        .iter()
        .map(|v| (v.name.clone(), study.vehicle_wheels(&v.name)))
        .collect();
    let mut runs = Table::new(tables::run_columns(labels, &wheels));
    let mut iri: Vec<(String, f64, f64, usize)> = Vec::new();
    for r in &out.records {
        let own_wheels = own
            .iter()
            .find(|(n, _)| *n == r.vehicle)
            .map_or(&[][..], |(_, w)| w.as_slice());
        runs.rows
            .push(tables::run_row(r, labels, &wheels, own_wheels));
        match iri.iter_mut().find(|(n, ..)| *n == r.road) {
            Some(e) => {
                e.1 += r.iri_left_m_per_km;
                e.2 += r.iri_right_m_per_km;
                e.3 += 1;
            }
            None => iri.push((r.road.clone(), r.iri_left_m_per_km, r.iri_right_m_per_km, 1)),
        }
    }
    let iri: Vec<(String, f64, f64)> = iri
        .into_iter()
        .map(|(n, l, r, k)| (n, l / k as f64, r / k as f64))
        .collect();
    let cells = study::cells(&out.records);
    let cells_table = tables::cells_table(&cells, &iri, &[]);
    let mut failures = Table::new(tables::failure_columns());
    for f in &out.failures {
        failures.rows.push(tables::FailureRow::of_run(f).values());
    }
    (runs, cells, cells_table, failures)
}

/// A study from a file path or a dict with the study file's keys (relative
/// paths in a dict are relative to the working directory).
fn load(study: &Bound<'_, PyAny>) -> PyResult<Study> {
    if let Ok(d) = study.cast::<PyDict>() {
        let table: toml::Table = pythonize::depythonize(d.as_any())
            .map_err(|e| errors::RoadwearError::new_err(format!("study dict: {e}")))?;
        let text = toml::to_string(&table)
            .map_err(|e| errors::RoadwearError::new_err(format!("study dict: {e}")))?;
        let base = std::env::current_dir().unwrap_or_else(|_| PathBuf::from("."));
        return study_file::parse_study(&text, &base)
            .map(|f| f.study)
            .map_err(|e| errors::from_dict("study", e));
    }
    let path: PathBuf = study.extract().map_err(|_| {
        errors::arg(
            "study",
            "neither a dict nor a path",
            "a study file path (TOML) or a dict with its keys",
        )
    })?;
    study_file::load_study(&path)
        .map(|f| f.study)
        .map_err(errors::file)
}

/// A full-factorial study (`roadwear sweep`): `study` is a study file (TOML) or a
/// dict with its keys; `vehicles` (Vehicle objects, preset names or paths) and
/// `roads` (Road objects, by label) replace the file's when given.
#[pyfunction]
#[pyo3(signature = (study, *, vehicles = None, roads = None, threads = None))]
pub fn sweep(
    py: Python<'_>,
    study: &Bound<'_, PyAny>,
    vehicles: Option<Vec<Bound<'_, PyAny>>>,
    roads: Option<Bound<'_, PyDict>>,
    threads: Option<usize>,
) -> PyResult<StudyResult> {
    let mut s = load(study)?;
    if let Some(vs) = vehicles {
        s.vehicles = vs
            .iter()
            .map(|v| {
                vehicle::extract(v).map(|v| VehicleCase {
                    name: v.label,
                    vehicle: v.vehicle,
                })
            })
            .collect::<PyResult<_>>()?;
    }
    if let Some(rs) = roads {
        s.roads = rs
            .iter()
            .map(|(k, v)| -> PyResult<RoadCase> {
                let road = v.cast::<Road>().map_err(|_| {
                    errors::arg(
                        "roads",
                        "a value that is not a Road",
                        "a {label: roadwear.Road} dict",
                    )
                })?;
                Ok(RoadCase::Profile {
                    name: k.extract()?,
                    profile: std::sync::Arc::new(road.get().profile.clone()),
                })
            })
            .collect::<PyResult<_>>()?;
    }
    let out = run(py, &s, threads)?;
    let (runs, _, cells, failures) = tables_of(&s, &out, true);
    Ok(StudyResult {
        runs: columns::dict(py, &runs)?.unbind(),
        cells: columns::dict(py, &cells)?.unbind(),
        failures: columns::dict(py, &failures)?.unbind(),
        table5_1: None,
        total_rows: out.total_rows,
    })
}

/// The paper's study (`roadwear paper`): Table 3-1 truck (or `vehicle`), IRI
/// 0.5–10 m/km × crossfall 0–5 % × 40–120 km/h, n = 4, `realizations` road
/// seeds from `seed`; `table5_1` compares with the paper's Table 5-1.
#[pyfunction]
#[pyo3(signature = (*, realizations = 1, seed = 1, vehicle = None, threads = None))]
pub fn paper(
    py: Python<'_>,
    realizations: usize,
    seed: u64,
    vehicle: Option<&Bound<'_, PyAny>>,
    threads: Option<usize>,
) -> PyResult<StudyResult> {
    let mut s = Study::paper(seed, realizations);
    if let Some(v) = vehicle {
        let v = vehicle::extract(v)?;
        s.vehicles = vec![VehicleCase {
            name: v.label,
            vehicle: v.vehicle,
        }];
    }
    let out = run(py, &s, threads)?;
    let (runs, cells, cells_table, failures) = tables_of(&s, &out, false);
    let rows = roadwear::paper::table_rows(&cells);
    let note = study::realization_note(seed, realizations, true);
    let t51 = roadwear_io::table::paper::table5_1(&rows, realizations, &note);
    Ok(StudyResult {
        runs: columns::dict(py, &runs)?.unbind(),
        cells: columns::dict(py, &cells_table)?.unbind(),
        failures: columns::dict(py, &failures)?.unbind(),
        table5_1: Some(columns::dict(py, &t51)?.unbind()),
        total_rows: out.total_rows,
    })
}
