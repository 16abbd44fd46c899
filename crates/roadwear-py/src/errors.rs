//! Library errors as Python exceptions, with the library's messages.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

pyo3::create_exception!(
    roadwear,
    RoadwearError,
    PyValueError,
    "Input the library refused, or a run it could not carry out; the message names the field."
);

/// A [`roadwear::Error`] as a `RoadwearError` (a `ValueError`).
pub fn lib(e: roadwear::Error) -> PyErr {
    RoadwearError::new_err(e.to_string())
}

/// A file reader's [`roadwear_io::FileError`] as a `RoadwearError` (path, line, field).
pub fn file(e: roadwear_io::FileError) -> PyErr {
    RoadwearError::new_err(e.to_string())
}

/// A reader's error on TOML text made from a dict: the line is of the generated
/// text, so it is dropped; the field stays.
pub fn from_dict(what: &str, mut e: roadwear_io::FileError) -> PyErr {
    e.line = None;
    e.path = None;
    RoadwearError::new_err(format!("{what} dict: {e}"))
}

/// A check of this front end's own arguments, named as the Python keyword.
pub fn arg(name: &str, got: impl std::fmt::Display, expected: &str) -> PyErr {
    lib(roadwear::Error::param(name, got, expected))
}
