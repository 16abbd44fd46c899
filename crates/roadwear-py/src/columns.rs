//! Tables as column dicts: `{name: column}` with NumPy arrays for numbers and
//! flags and lists for text, which `pandas.DataFrame(d)` and `polars.DataFrame(d)`
//! take as they are.

use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use roadwear_io::table::{Table, Value};

/// One column of `table` as a Python object: all numbers (empty cells NaN) → a
/// float64 array; all whole numbers → int64; all flags → bool; else a list
/// (text, or whole numbers with empty cells as `None`).
fn column<'py>(py: Python<'py>, table: &Table, j: usize) -> PyResult<Bound<'py, PyAny>> {
    let cells = table.rows.iter().map(|r| &r[j]);
    let all = |f: fn(&Value) -> bool| table.rows.iter().all(|r| f(&r[j]));
    if all(|v| matches!(v, Value::Int(_))) && !table.rows.is_empty() {
        let v: Vec<i64> = cells
            .map(|c| match c {
                Value::Int(i) => *i as i64,
                _ => 0,
            })
            .collect();
        return Ok(v.into_pyarray(py).into_any());
    }
    if all(|v| matches!(v, Value::Bool(_))) && !table.rows.is_empty() {
        let v: Vec<bool> = cells.map(|c| matches!(c, Value::Bool(true))).collect();
        return Ok(v.into_pyarray(py).into_any());
    }
    if all(|v| matches!(v, Value::Num(_) | Value::Empty)) {
        let v: Vec<f64> = cells
            .map(|c| match c {
                Value::Num(x) => *x,
                _ => f64::NAN,
            })
            .collect();
        return Ok(v.into_pyarray(py).into_any());
    }
    let items: Vec<Bound<'py, PyAny>> = cells
        .map(|c| -> PyResult<Bound<'py, PyAny>> {
            Ok(match c {
                Value::Num(x) => x.into_pyobject(py)?.into_any(),
                Value::Int(i) => i.into_pyobject(py)?.into_any(),
                Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
                Value::Text(s) => s.into_pyobject(py)?.into_any(),
                Value::Empty => py.None().into_bound(py),
            })
        })
        .collect::<PyResult<_>>()?;
    Ok(pyo3::types::PyList::new(py, items)?.into_any())
}

/// `table` as `{column name: column}`, in the table's column order.
pub fn dict<'py>(py: Python<'py>, table: &Table) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (j, c) in table.columns.iter().enumerate() {
        d.set_item(&c.name, column(py, table, j)?)?;
    }
    Ok(d)
}
