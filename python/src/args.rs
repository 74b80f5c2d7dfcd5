//! The Python calls' backend arguments, parsed once: `backend="auto"|"cpu"|"gpu"` and
//! `precision="f64"|"f32"`, refused with a `ConfigError` naming the argument.

use crate::errors::argument_error;
use crashsweep::backend::BackendChoice;
use crashsweep::cpu::Precision;
use pyo3::prelude::*;

pub fn backend_choice(py: Python<'_>, backend: &str) -> PyResult<BackendChoice> {
    match backend {
        "auto" => Ok(BackendChoice::Auto),
        "cpu" => Ok(BackendChoice::Cpu),
        "gpu" => Ok(BackendChoice::Gpu),
        other => Err(argument_error(
            py,
            "backend",
            format!("must be \"auto\", \"cpu\" or \"gpu\" (got {other:?})"),
        )),
    }
}

pub fn precision(py: Python<'_>, precision: &str) -> PyResult<Precision> {
    Precision::ALL
        .into_iter()
        .find(|p| p.name() == precision)
        .ok_or_else(|| {
            argument_error(
                py,
                "precision",
                format!("must be \"f64\" or \"f32\" (got {precision:?})"),
            )
        })
}
