//! `roadwear.Vehicle`: a vehicle of any layout, from a preset, a vehicle file or
//! a dict with the file's keys (the same readers and checks as the CLI).

use std::path::PathBuf;

use pyo3::prelude::*;
use pyo3::types::PyDict;
use roadwear_io::{presets, vehicle_file};

use crate::errors;

/// A checked vehicle (MODEL.md 6) and the label results name it by.
#[pyclass(frozen, module = "roadwear")]
#[derive(Clone)]
pub struct Vehicle {
    /// The vehicle.
    pub vehicle: roadwear::vehicle::Vehicle,
    /// Its label: the preset name, the file path as given, or the dict's `name`.
    pub label: String,
}

/// A vehicle argument: a `Vehicle`, or a preset name or file path (as `--vehicle`).
pub fn extract(obj: &Bound<'_, PyAny>) -> PyResult<Vehicle> {
    if let Ok(v) = obj.cast::<Vehicle>() {
        return Ok(v.get().clone());
    }
    let spec: PathBuf = obj.extract().map_err(|_| {
        errors::arg(
            "vehicle",
            format!(
                "a {}",
                obj.get_type().name().map_or("?".into(), |n| n.to_string())
            ),
            "a roadwear.Vehicle, a preset name or a vehicle file path",
        )
    })?;
    Vehicle::resolve(&spec)
}

impl Vehicle {
    fn resolve(spec: &std::path::Path) -> PyResult<Vehicle> {
        let label = spec.display().to_string();
        let vehicle = vehicle_file::resolve_vehicle(&label).map_err(errors::file)?;
        Ok(Vehicle { vehicle, label })
    }
}

#[pymethods]
impl Vehicle {
    /// `Vehicle(spec="paper-4x2")`: a preset name or a vehicle file path (a path
    /// that exists wins), as the CLI's `--vehicle`.
    #[new]
    #[pyo3(signature = (spec = PathBuf::from("paper-4x2")))]
    fn new(spec: PathBuf) -> PyResult<Self> {
        Vehicle::resolve(&spec)
    }

    /// A preset of the library (`Vehicle.presets()` lists them).
    #[staticmethod]
    fn preset(name: &str) -> PyResult<Self> {
        match presets::get(name) {
            Some(vehicle) => Ok(Vehicle {
                vehicle,
                label: name.to_string(),
            }),
            None => Err(errors::arg(
                "preset",
                format!("`{name}`"),
                &format!("one of {}", presets::names().join(", ")),
            )),
        }
    }

    /// The preset names.
    #[staticmethod]
    fn presets() -> Vec<&'static str> {
        presets::names()
    }

    /// A vehicle file (TOML, either form of VEHICLE_FILE.md).
    #[staticmethod]
    fn read(path: PathBuf) -> PyResult<Self> {
        let vehicle = vehicle_file::load_vehicle(&path).map_err(errors::file)?;
        Ok(Vehicle {
            vehicle,
            label: path.display().to_string(),
        })
    }

    /// A vehicle from a dict with the vehicle file's keys (flat form:
    /// `{"m_s": 15000, ...}`, the rest at Table 3-1; units form: `{"units": [...]}`),
    /// checked by the file reader: an error names the key.
    #[staticmethod]
    fn from_dict(d: &Bound<'_, PyDict>) -> PyResult<Self> {
        let table: toml::Table = pythonize::depythonize(d.as_any())
            .map_err(|e| crate::errors::RoadwearError::new_err(format!("vehicle dict: {e}")))?;
        let text = toml::to_string(&table)
            .map_err(|e| crate::errors::RoadwearError::new_err(format!("vehicle dict: {e}")))?;
        let vehicle =
            vehicle_file::parse_vehicle(&text).map_err(|e| errors::from_dict("vehicle", e))?;
        let label = match table.get("name").and_then(|n| n.as_str()) {
            Some(n) => n.to_string(),
            None => "dict".to_string(),
        };
        Ok(Vehicle { vehicle, label })
    }

    /// The label results name this vehicle by.
    #[getter]
    fn label(&self) -> String {
        self.label.clone()
    }

    /// The vehicle's own name (its file's `name`).
    #[getter]
    fn name(&self) -> String {
        self.vehicle.name.clone()
    }

    /// Axle names, front to back.
    #[getter]
    fn axle_names(&self) -> Vec<String> {
        self.vehicle.axle_names()
    }

    /// Wheel names (`<axle>_left`, `<axle>_right`, …): the force columns are `<wheel>_n`.
    #[getter]
    fn wheel_names(&self) -> Vec<String> {
        self.vehicle.wheel_names()
    }

    /// First to last axle, m.
    #[getter]
    fn length_m(&self) -> f64 {
        self.vehicle.length_m()
    }

    /// The vehicle at rest at `crossfall_pct` (`roadwear vehicle show --json`'s
    /// summary): static loads per axle and group, axle distances, modes.
    #[pyo3(signature = (crossfall_pct = 0.0))]
    fn show<'py>(&self, py: Python<'py>, crossfall_pct: f64) -> PyResult<Bound<'py, PyAny>> {
        let s = py
            .detach(|| roadwear::vehicle::summary::summary(&self.vehicle, crossfall_pct))
            .map_err(errors::lib)?;
        Ok(pythonize::pythonize(py, &s)?)
    }

    fn __repr__(&self) -> String {
        format!(
            "Vehicle({:?}: {} axles, {:.3} m)",
            self.label,
            self.vehicle.axle_names().len(),
            self.vehicle.length_m()
        )
    }
}
