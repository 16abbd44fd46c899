//! `roadwear.network(path)`: a network file's sections under its fleet (as
//! `roadwear network` runs them, sections whole), results as column dicts.

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rayon::prelude::*;
use roadwear::network::{SectionRun, run_section};
use roadwear_io::network_file::{load_network, read_section};
use roadwear_io::table::{Column, Kind, Table, Value};

use crate::{columns, errors};

/// A network's results: per section, vehicle and segment (`segments`), per
/// segment the fleet's ESALs per day (`fleet`), and how each section went.
#[pyclass(frozen, get_all, module = "roadwear")]
pub struct NetworkResult {
    /// `segments.csv`'s columns: section, labels, vehicle, speed, the segment columns.
    pub segments: Py<PyDict>,
    /// `fleet.csv`'s columns: section, labels, segment, ESALs per day per path, L/R.
    pub fleet: Py<PyDict>,
    /// Per section (file order) `{"id", "status": "done"|"failed", "error"}`.
    pub sections: Py<PyList>,
}

/// Run the network file `path` (relative paths in it from its folder) on `threads`
/// workers (default: one per core); a section that fails is reported in
/// `sections` and skipped, as the command does.
#[pyfunction]
#[pyo3(signature = (path, *, threads = None))]
pub fn network(
    py: Python<'_>,
    path: std::path::PathBuf,
    threads: Option<usize>,
) -> PyResult<NetworkResult> {
    let net = load_network(&path).map_err(errors::file)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| errors::arg("threads", e, "a number of threads the machine can start"))?;
    let runs: Vec<Result<SectionRun, String>> = py.detach(|| {
        pool.install(|| {
            net.sections
                .par_iter()
                .map(|e| {
                    let section = read_section(e).map_err(|e| e.to_string())?;
                    run_section(&section, &net.fleet, &net.spec).map_err(|e| e.to_string())
                })
                .collect()
        })
    });
    let text = |n: &str| Column::new(n, "").of(Kind::Text);
    let mut seg_cols = vec![
        text("section_id"),
        text("direction"),
        text("lane"),
        text("vehicle"),
    ];
    seg_cols.push(Column::new("speed_kmh", "km/h"));
    seg_cols.extend(roadwear_io::table::segments::columns());
    let mut segments = Table::new(seg_cols);
    let mut fleet_cols = vec![text("section_id"), text("direction"), text("lane")];
    fleet_cols.extend(Column::list(&[
        ("from_m", "m"),
        ("to_m", "m"),
        ("esal_per_day_left", "1/day"),
        ("esal_per_day_right", "1/day"),
        ("lr_ratio", ""),
    ]));
    let mut fleet = Table::new(fleet_cols);
    let sections = PyList::empty(py);
    for (e, r) in net.sections.iter().zip(&runs) {
        let labels = || {
            vec![
                Value::Text(e.id.clone()),
                Value::Text(e.direction.clone()),
                Value::Text(e.lane.clone()),
            ]
        };
        let entry = PyDict::new(py);
        entry.set_item("id", &e.id)?;
        match r {
            Ok(run) => {
                entry.set_item("status", "done")?;
                entry.set_item("error", py.None())?;
                for v in &run.vehicles {
                    for s in &v.segments {
                        let mut row = labels();
                        row.push(Value::Text(v.vehicle.clone()));
                        row.push(Value::Num(v.speed_kmh));
                        row.extend(roadwear_io::table::segments::row(s));
                        segments.rows.push(row);
                    }
                }
                for f in &run.fleet {
                    let mut row = labels();
                    row.extend([
                        Value::Num(f.from_m),
                        Value::Num(f.to_m),
                        Value::Num(f.esal_per_day[0]),
                        Value::Num(f.esal_per_day[1]),
                        Value::Num(f.lr_ratio),
                    ]);
                    fleet.rows.push(row);
                }
            }
            Err(m) => {
                entry.set_item("status", "failed")?;
                entry.set_item("error", m)?;
            }
        }
        sections.append(entry)?;
    }
    Ok(NetworkResult {
        segments: columns::dict(py, &segments)?.unbind(),
        fleet: columns::dict(py, &fleet)?.unbind(),
        sections: sections.unbind(),
    })
}
