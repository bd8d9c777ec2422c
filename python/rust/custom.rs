//! Functions made in Python (`make_function`): each `_Function` object is registered with the
//! engine once, as its own engine function (two objects under one name are two functions), and
//! an estimator parses its programs with its own functions in scope
//! ([`normfit::gp::functions::with_functions`]), so one estimator's function never answers for
//! another's. A callable that raises (any exception, KeyboardInterrupt and SystemExit included)
//! or returns an array of another shape makes the call that ran it (a fit, an evaluation)
//! stop and raise that exception, as gplearn raises it.

use normfit::gp::functions::{self, CustomCall, Function};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

/// The first failure of each registered function since it was last taken.
fn failures() -> &'static Mutex<HashMap<u16, PyErr>> {
    static F: OnceLock<Mutex<HashMap<u16, PyErr>>> = OnceLock::new();
    F.get_or_init(|| Mutex::new(HashMap::new()))
}

/// Registers `function` (numpy arrays in, one array of their shape out) as an engine function
/// `name` of `arity`; returns its id.
pub fn register(name: &str, arity: usize, function: Py<PyAny>) -> PyResult<u16> {
    let me: Arc<OnceLock<u16>> = Arc::new(OnceLock::new());
    let id_cell = me.clone();
    let fname = name.to_string();
    let call: CustomCall = Arc::new(move |args: &[&[f64]], out: &mut [f64]| {
        let got = Python::attach(|py| -> PyResult<Vec<f64>> {
            let arrays = args
                .iter()
                .map(|a| crate::array_of(py, a))
                .collect::<PyResult<Vec<_>>>()?;
            let tuple = pyo3::types::PyTuple::new(py, arrays)?;
            let r = function.bind(py).call1(tuple)?;
            row_values(py, &r, out.len(), &fname)
        });
        match got {
            Ok(v) => out.copy_from_slice(&v),
            Err(e) => {
                out.fill(f64::NAN);
                if let Some(&id) = id_cell.get() {
                    let mut f = failures().lock().unwrap_or_else(|p| p.into_inner());
                    f.entry(id).or_insert(e);
                }
            }
        }
    });
    let f = functions::register(name, arity, call).map_err(crate::value_error)?;
    let Function::Custom(id) = f else {
        return Err(PyValueError::new_err(
            "make_function: not a registered function",
        ));
    };
    let _ = me.set(id);
    Ok(id)
}

/// The engine functions of `ids` (what [`functions::with_functions`] takes).
pub fn scope(ids: &[u16]) -> Vec<Function> {
    ids.iter().map(|&i| Function::Custom(i)).collect()
}

/// Whether one of `ids` has failed since its failure was last taken.
pub fn failed(ids: &[u16]) -> bool {
    let f = failures().lock().unwrap_or_else(|p| p.into_inner());
    ids.iter().any(|i| f.contains_key(i))
}

/// The failure of the first of `ids` that failed, taken (so the next call starts clean).
pub fn take_failure(ids: &[u16]) -> Option<PyErr> {
    let mut f = failures().lock().unwrap_or_else(|p| p.into_inner());
    let mut first = None;
    for i in ids {
        if let Some(e) = f.remove(i) {
            first.get_or_insert(e);
        }
    }
    first
}

/// The float64 values of a function's result, which must be one value per row: an array of
/// shape `(rows,)`, as gplearn's `make_function` requires.
fn row_values(py: Python<'_>, r: &Bound<'_, PyAny>, rows: usize, name: &str) -> PyResult<Vec<f64>> {
    let shape: Vec<usize> = py.import("numpy")?.call_method1("shape", (r,))?.extract()?;
    if shape != [rows] {
        return Err(PyValueError::new_err(format!(
            "function {name}: returned an array of shape {shape:?} for {rows} rows: allowed one value per row, shape ({rows},)"
        )));
    }
    crate::values_of(py, r)
}
