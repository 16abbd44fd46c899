//! `roadwear.evaluate`: one vehicle over one road in one scenario
//! ([`roadwear::evaluate`]), its report as Python objects.

use std::sync::Mutex;

use numpy::IntoPyArray;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyDict;
use roadwear::damage::{self, Criteria};
use roadwear::evaluate::AxleEquivalency;
use roadwear::limits::LEAD_IN_M;
use roadwear::named::Named;
use roadwear::road::Profile;
use roadwear::{RunReport, Scenario, Stations};

use crate::errors;
use crate::road::Road;
use crate::vehicle;

/// Everything one run produced (`roadwear simulate`'s `forces.csv` and `summary.json`).
///
/// The dicts are built on first access and kept (`r.forces is r.forces`): a caller
/// that reads only the criteria pays for no force arrays, and the aggregate series
/// are computed only when `forces` is read.
#[pyclass(frozen, module = "roadwear")]
pub struct RunResult {
    /// The force series until `forces` moves them into NumPy (then `None`).
    series: Mutex<Option<Series>>,
    forces: PyOnceLock<Py<PyDict>>,
    criteria_values: Criteria,
    criteria: PyOnceLock<Py<PyDict>>,
    static_n: Vec<f64>,
    static_loads_n: PyOnceLock<Py<PyDict>>,
    static_zero_crossfall_n: Vec<f64>,
    static_loads_zero_crossfall_n: PyOnceLock<Py<PyDict>>,
    axles: Vec<AxleEquivalency>,
    load_equivalency: PyOnceLock<Py<PyAny>>,
    /// Stations of the run (the length of every force column).
    stations: usize,
    /// IRI of the left and right tracks over the stations, m/km (`None`: too short).
    #[pyo3(get)]
    iri_m_per_km: (Option<f64>, Option<f64>),
    /// First and last station, m (road chainage).
    #[pyo3(get)]
    section_m: (f64, f64),
    /// Where the vehicle started, m.
    #[pyo3(get)]
    start_m: f64,
    /// Road driven before the first station, m.
    #[pyo3(get)]
    lead_in_m: f64,
    /// Wheel names, in the order of the force columns.
    #[pyo3(get)]
    wheel_names: Vec<String>,
    /// Stations at which some tyre had lifted off.
    #[pyo3(get)]
    liftoff_stations: usize,
    /// Time steps run by the nonlinear fallback (a tyre off the ground).
    #[pyo3(get)]
    liftoff_steps: usize,
    /// The run's warnings, as `roadwear simulate` prints them.
    #[pyo3(get)]
    warnings: Vec<String>,
    /// Their kinds (`rough_road`, `liftoff`, …).
    #[pyo3(get)]
    warning_kinds: Vec<&'static str>,
}

/// The force series of a run, held in Rust until `forces` is first read.
struct Series {
    distance_m: Vec<f64>,
    force_n: Vec<Vec<f64>>,
}

impl RunResult {
    /// The column dict: the series moved into NumPy arrays (no copy), the two
    /// aggregates computed from them first.
    fn build_forces(&self, py: Python<'_>) -> PyResult<Py<PyDict>> {
        let taken = self.series.lock().map(|mut s| s.take()).unwrap_or(None);
        let Some(Series {
            distance_m,
            force_n,
        }) = taken
        else {
            return Err(PyRuntimeError::new_err(
                "the force series of this result were lost to an earlier error",
            ));
        };
        let power = self.criteria_values.power;
        let aggregates = [0, 1].map(|side| {
            let tracks: Vec<&[f64]> = force_n
                .iter()
                .skip(side)
                .step_by(2)
                .map(Vec::as_slice)
                .collect();
            damage::aggregate(&tracks, power)
        });
        let tyres: Vec<&str> = self.wheel_names.iter().map(String::as_str).collect();
        let names = roadwear_io::table::forces::columns(&tyres, &["left", "right"], power);
        let forces = PyDict::new(py);
        let columns = std::iter::once(distance_m).chain(force_n).chain(aggregates);
        for (col, data) in names.iter().zip(columns) {
            forces.set_item(&col.name, data.into_pyarray(py))?;
        }
        Ok(forces.unbind())
    }
}

#[pymethods]
impl RunResult {
    /// Column dict: `distance_m`, `<wheel>_n` per wheel, `aggregate_left_n<p>`,
    /// `aggregate_right_n<p>` (NumPy float64 arrays, moved out of the run, no copy).
    #[getter]
    fn forces(&self, py: Python<'_>) -> PyResult<Py<PyDict>> {
        self.forces
            .get_or_try_init(py, || self.build_forces(py))
            .map(|d| d.clone_ref(py))
    }

    /// The damage criteria (MODEL.md 4): `p95_norm_left`, `lr_difference_pct`,
    /// `dafc_left`, `dlc_<wheel>`, `mean_force_<wheel>_n`, … (floats).
    #[getter]
    fn criteria(&self, py: Python<'_>) -> PyResult<Py<PyDict>> {
        self.criteria
            .get_or_try_init(py, || {
                let c = &self.criteria_values;
                let d = PyDict::new(py);
                for (k, v) in c.values(&self.wheel_names) {
                    d.set_item(k, v)?;
                }
                d.set_item(
                    "static_aggregate_zero_crossfall_right",
                    c.static_aggregate_zero_crossfall_right,
                )?;
                Ok::<_, PyErr>(d.unbind())
            })
            .map(|d| d.clone_ref(py))
    }

    /// Static wheel loads at the run's crossfall, `{wheel: N}`.
    #[getter]
    fn static_loads_n(&self, py: Python<'_>) -> PyResult<Py<PyDict>> {
        self.static_loads_n
            .get_or_try_init(py, || named(py, &self.wheel_names, &self.static_n))
            .map(|d| d.clone_ref(py))
    }

    /// Static wheel loads at zero crossfall (the normalizers), `{wheel: N}`.
    #[getter]
    fn static_loads_zero_crossfall_n(&self, py: Python<'_>) -> PyResult<Py<PyDict>> {
        self.static_loads_zero_crossfall_n
            .get_or_try_init(py, || {
                named(py, &self.wheel_names, &self.static_zero_crossfall_n)
            })
            .map(|d| d.clone_ref(py))
    }

    /// Per axle load equivalency, `{axle: {static_load_n, …}}`.
    #[getter]
    fn load_equivalency(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.load_equivalency
            .get_or_try_init(py, || {
                let by_axle = Named(
                    self.axles
                        .iter()
                        .map(|a| (a.axle.clone(), a.clone()))
                        .collect(),
                );
                Ok::<_, PyErr>(pythonize::pythonize(py, &by_axle)?.unbind())
            })
            .map(|d| d.clone_ref(py))
    }

    fn __repr__(&self) -> String {
        let c = &self.criteria_values;
        format!(
            "RunResult(p95_norm_left={:.4}, p95_norm_right={:.4}, lr_difference_pct={:.2}, stations={})",
            c.p95_norm_left, c.p95_norm_right, c.lr_difference_pct, self.stations
        )
    }
}

/// The stations of a run as `roadwear simulate` picks them on a road file: the
/// road's recorded section when none of `lead_in_m`, `length_m`, `section_m` is
/// given; else `section_m` (the run starting `lead_in_m`, default 100 m, before
/// it); else from the road's start + `lead_in_m` for `length_m` (or to the end).
fn stations(
    road: &Profile,
    wheelbase_m: f64,
    lead_in_m: Option<f64>,
    length_m: Option<f64>,
    section_m: Option<(f64, f64)>,
) -> Stations {
    if let Some((from_m, to_m)) = section_m {
        return Stations::Section {
            from_m,
            to_m,
            lead_in_m: lead_in_m.unwrap_or(LEAD_IN_M),
        };
    }
    if let (None, None, Some((a, b))) = (lead_in_m, length_m, road.section_m) {
        return Stations::Section {
            from_m: a,
            to_m: b.min(roadwear::sim::last_station_m(road, wheelbase_m)),
            lead_in_m: a - road.start_m,
        };
    }
    Stations::LeadIn {
        lead_in_m: lead_in_m.unwrap_or(LEAD_IN_M),
        length_m,
    }
}

/// A `{name: value}` dict.
fn named<'py>(py: Python<'py>, names: &[String], values: &[f64]) -> PyResult<Py<PyDict>> {
    let d = PyDict::new(py);
    for (n, v) in names.iter().zip(values) {
        d.set_item(n, v)?;
    }
    Ok(d.unbind())
}

/// The report as a [`RunResult`]: the numbers kept in Rust, the dicts built on
/// first access.
fn result(report: RunReport) -> RunResult {
    let RunReport {
        config,
        start_m,
        run,
        criteria,
        static_zero_crossfall_n,
        iri_m_per_km,
        load_equivalency,
        warnings,
    } = report;
    RunResult {
        stations: run.distance_m.len(),
        series: Mutex::new(Some(Series {
            distance_m: run.distance_m,
            force_n: run.force_n,
        })),
        forces: PyOnceLock::new(),
        criteria_values: criteria,
        criteria: PyOnceLock::new(),
        static_n: run.static_loads_n,
        static_loads_n: PyOnceLock::new(),
        static_zero_crossfall_n,
        static_loads_zero_crossfall_n: PyOnceLock::new(),
        axles: load_equivalency,
        load_equivalency: PyOnceLock::new(),
        iri_m_per_km: (iri_m_per_km[0], iri_m_per_km[1]),
        section_m: config.section_m,
        start_m,
        lead_in_m: config.section_m.0 - start_m,
        wheel_names: run.wheel_names,
        liftoff_stations: run.liftoff_stations,
        liftoff_steps: run.liftoff_steps,
        warning_kinds: warnings.iter().map(|w| w.kind()).collect(),
        warnings: warnings.iter().map(|w| w.to_string()).collect(),
    }
}

/// Drive `vehicle` over `road` at `speed_kmh` on `crossfall_pct` (positive: the
/// road falls to the left) with force exponent `power`; the GIL is released
/// during the run.
#[pyfunction]
#[pyo3(signature = (vehicle, road, *, speed_kmh = 80.0, crossfall_pct = 0.0, power = 4.0,
    lead_in_m = None, length_m = None, section_m = None))]
#[allow(clippy::too_many_arguments)]
pub fn evaluate(
    py: Python<'_>,
    vehicle: &Bound<'_, PyAny>,
    road: &Bound<'_, Road>,
    speed_kmh: f64,
    crossfall_pct: f64,
    power: f64,
    lead_in_m: Option<f64>,
    length_m: Option<f64>,
    section_m: Option<(f64, f64)>,
) -> PyResult<RunResult> {
    let v = vehicle::extract(vehicle)?;
    let profile = &road.get().profile;
    let scenario = Scenario {
        speed_kmh,
        crossfall_pct,
        power,
        stations: stations(
            profile,
            v.vehicle.length_m(),
            lead_in_m,
            length_m,
            section_m,
        ),
    };
    let report = py
        .detach(|| roadwear::evaluate(&v.vehicle, profile, &scenario))
        .map_err(errors::lib)?;
    Ok(result(report))
}
