//! The one mapping of the library's errors to Python exceptions: bad input is a
//! `crashsweep.ConfigError` (a `ValueError`) that carries the file, the key and the problem; a
//! backend that fails is a `crashsweep.BackendError` (a `RuntimeError`); a file that cannot be
//! read or written is an `OSError`. No error aborts the interpreter.

use crashsweep::error::{AppError, InputError};
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

pyo3::create_exception!(
    crashsweep,
    ConfigError,
    PyValueError,
    "Bad input: a config file, a key, an input name or value. `str(e)` names the file, the key \
     and what is wrong (with the key's valid range where it has one); the attributes `source`, \
     `key` and `problem` hold them apart. Raised before any work starts."
);
pyo3::create_exception!(
    crashsweep,
    BackendError,
    PyRuntimeError,
    "The backend failed: no GPU adapter where one was required, a device lost, a run that \
     could not complete."
);

/// A `ConfigError` with the input error's parts as attributes.
pub fn input_error(py: Python<'_>, e: &InputError) -> PyErr {
    let err = ConfigError::new_err(e.to_string());
    let value = err.value(py);
    let _ = value.setattr("source", e.source.as_str());
    let _ = value.setattr("key", e.key.as_str());
    let _ = value.setattr("problem", e.message.as_str());
    err
}

/// A `ConfigError` of a problem with no file behind it (an argument of a Python call).
pub fn argument_error(py: Python<'_>, argument: &str, problem: String) -> PyErr {
    input_error(py, &InputError::new("argument", argument, problem))
}

/// The library's error as the Python exception it maps to.
pub fn to_py(py: Python<'_>, e: AppError) -> PyErr {
    match e {
        AppError::Input(i) => input_error(py, &i),
        AppError::Refused(m) => {
            let err = ConfigError::new_err(m.clone());
            let value = err.value(py);
            let _ = value.setattr("source", "");
            let _ = value.setattr("key", "");
            let _ = value.setattr("problem", m);
            err
        }
        AppError::Io { .. } => PyOSError::new_err(e.to_string()),
        AppError::Backend(_) | AppError::Runtime(_) => BackendError::new_err(e.to_string()),
    }
}

/// `to_py` for any error the library converts into an `AppError`.
pub fn py_err(py: Python<'_>) -> impl Fn(AppError) -> PyErr + '_ {
    move |e| to_py(py, e)
}
