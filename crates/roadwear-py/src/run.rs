//! `roadwear.evaluate`: one vehicle over one road in one scenario
//! ([`roadwear::evaluate`]), its report as Python objects.

use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use roadwear::limits::LEAD_IN_M;
use roadwear::road::Profile;
use roadwear::{RunReport, Scenario, Stations};

use crate::errors;
use crate::road::Road;
use crate::vehicle;

/// Everything one run produced (`roadwear simulate`'s `forces.csv` and `summary.json`).
#[pyclass(frozen, get_all, module = "roadwear")]
pub struct RunResult {
    /// Column dict: `distance_m`, `<wheel>_n` per wheel, `aggregate_left_n<p>`,
    /// `aggregate_right_n<p>` (NumPy float64 arrays, moved out of the run, no copy).
    pub forces: Py<PyDict>,
    /// The damage criteria (MODEL.md 4): `p95_norm_left`, `lr_difference_pct`,
    /// `dafc_left`, `dlc_<wheel>`, `mean_force_<wheel>_n`, … (floats).
    pub criteria: Py<PyDict>,
    /// Static wheel loads at the run's crossfall, `{wheel: N}`.
    pub static_loads_n: Py<PyDict>,
    /// Static wheel loads at zero crossfall (the normalizers), `{wheel: N}`.
    pub static_loads_zero_crossfall_n: Py<PyDict>,
    /// Per axle load equivalency, `{axle: {static_load_n, …}}`.
    pub load_equivalency: Py<PyAny>,
    /// IRI of the left and right tracks over the stations, m/km (`None`: too short).
    pub iri_m_per_km: (Option<f64>, Option<f64>),
    /// First and last station, m (road chainage).
    pub section_m: (f64, f64),
    /// Where the vehicle started, m.
    pub start_m: f64,
    /// Road driven before the first station, m.
    pub lead_in_m: f64,
    /// Wheel names, in the order of the force columns.
    pub wheel_names: Vec<String>,
    /// Stations at which some tyre had lifted off.
    pub liftoff_stations: usize,
    /// Time steps run by the nonlinear fallback (a tyre off the ground).
    pub liftoff_steps: usize,
    /// The run's warnings, as `roadwear simulate` prints them.
    pub warnings: Vec<String>,
    /// Their kinds (`rough_road`, `liftoff`, …).
    pub warning_kinds: Vec<&'static str>,
}

#[pymethods]
impl RunResult {
    fn __repr__(&self, py: Python<'_>) -> String {
        let c = self.criteria.bind(py);
        let get = |k: &str| {
            c.get_item(k)
                .ok()
                .flatten()
                .and_then(|v| v.extract::<f64>().ok())
                .unwrap_or(f64::NAN)
        };
        format!(
            "RunResult(p95_norm_left={:.4}, p95_norm_right={:.4}, lr_difference_pct={:.2}, stations={})",
            get("p95_norm_left"),
            get("p95_norm_right"),
            get("lr_difference_pct"),
            self.forces
                .bind(py)
                .get_item("distance_m")
                .ok()
                .flatten()
                .and_then(|d| d.len().ok())
                .unwrap_or(0)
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

/// The report as a [`RunResult`], the force series moved into NumPy arrays.
fn result(py: Python<'_>, report: RunReport) -> PyResult<RunResult> {
    let aggregates = report.aggregates();
    let c = &report.criteria;
    let criteria = PyDict::new(py);
    for (k, v) in c.values(&report.run.wheel_names) {
        criteria.set_item(k, v)?;
    }
    criteria.set_item(
        "static_aggregate_zero_crossfall_right",
        c.static_aggregate_zero_crossfall_right,
    )?;
    let load_equivalency = pythonize::pythonize(py, &report.load_equivalency_by_axle())?.unbind();
    let RunReport {
        config,
        start_m,
        run,
        static_zero_crossfall_n,
        iri_m_per_km,
        warnings,
        ..
    } = report;
    let wheels = run.wheel_names.clone();
    let tyres: Vec<&str> = wheels.iter().map(String::as_str).collect();
    let names = roadwear_io::table::forces::columns(&tyres, &["left", "right"], c.power);
    let forces = PyDict::new(py);
    let columns = std::iter::once(run.distance_m)
        .chain(run.force_n)
        .chain(aggregates);
    for (col, data) in names.iter().zip(columns) {
        forces.set_item(&col.name, data.into_pyarray(py))?;
    }
    Ok(RunResult {
        forces: forces.unbind(),
        criteria: criteria.unbind(),
        static_loads_n: named(py, &wheels, &run.static_loads_n)?,
        static_loads_zero_crossfall_n: named(py, &wheels, &static_zero_crossfall_n)?,
        load_equivalency,
        iri_m_per_km: (iri_m_per_km[0], iri_m_per_km[1]),
        section_m: config.section_m,
        start_m,
        lead_in_m: config.section_m.0 - start_m,
        wheel_names: wheels,
        liftoff_stations: run.liftoff_stations,
        liftoff_steps: run.liftoff_steps,
        warning_kinds: warnings.iter().map(|w| w.kind()).collect(),
        warnings: warnings.iter().map(|w| w.to_string()).collect(),
    })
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
    result(py, report)
}
