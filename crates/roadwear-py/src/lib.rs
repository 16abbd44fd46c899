//! The `roadwear` Python module: a thin front end over the Rust library (roads,
//! vehicles, `evaluate`, studies), NumPy arrays in and out, results as column
//! dicts that `pandas.DataFrame(...)` and `polars.DataFrame(...)` take directly.
//!
//! Every library error is a `roadwear.RoadwearError`, a `ValueError` carrying the
//! library's one-line message (which names the field). Runs release the GIL.
//! The Python API is documented in `roadwear.pyi`.

use pyo3::prelude::*;

mod columns;
mod errors;
mod network;
mod road;
mod run;
mod study;
mod vehicle;

pub use errors::RoadwearError;

/// The module: classes, functions, the exception and the version.
#[pymodule]
#[pyo3(name = "roadwear")]
fn roadwear_module(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("RoadwearError", m.py().get_type::<RoadwearError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<road::Road>()?;
    m.add_class::<vehicle::Vehicle>()?;
    m.add_class::<run::RunResult>()?;
    m.add_class::<study::StudyResult>()?;
    m.add_function(wrap_pyfunction!(run::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(study::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(study::paper, m)?)?;
    m.add_class::<network::NetworkResult>()?;
    m.add_function(wrap_pyfunction!(network::network, m)?)?;
    Ok(())
}
