//! `crashsweep._native`, the extension module of the Python package `crashsweep`
//! (python/crashsweep/): the library's evaluation seam and jobs, called directly, never the
//! command line. The package's Python code turns what it returns into numpy arrays and pandas
//! DataFrames.

mod args;
mod errors;
mod jobs;
mod model;

use pyo3::prelude::*;

/// What an older CPU is told at import instead of dying of SIGILL (a C string for
/// `PyErr_SetString`).
const CPU_MESSAGE: &std::ffi::CStr = c"this crashsweep was built for x86-64-v3 (AVX2, FMA; the \
    repository's .cargo/config.toml) and this CPU lacks them: rebuild it with RUSTFLAGS=\"-C \
    target-cpu=x86-64\" pip install ./python";

/// The module's entry point, which Python calls on `import crashsweep._native`: the CPU check
/// first, then PyO3's own initialisation (`PyInit__native_impl`, generated for `_native_impl`
/// below). PyO3's machinery is built for x86-64-v3 like everything else and ran into an
/// illegal instruction under `qemu-x86_64 -cpu Nehalem` before a check inside the module body
/// could run; this function touches only the integer-only check and the C API.
///
/// # Safety
/// Called by the interpreter, with the GIL held, as any `PyInit_` function.
#[no_mangle]
pub unsafe extern "C" fn PyInit__native() -> *mut pyo3::ffi::PyObject {
    if !crashsweep::cpu::features::cpu_runs_this_build() {
        // SAFETY: the interpreter holds the GIL while it initialises an extension module.
        unsafe { pyo3::ffi::PyErr_SetString(pyo3::ffi::PyExc_ImportError, CPU_MESSAGE.as_ptr()) };
        return std::ptr::null_mut();
    }
    // SAFETY: as above; PyO3's entry point, generated for the module below.
    unsafe { PyInit__native_impl() }
}

extern "C" {
    /// PyO3's entry point of `_native_impl`, exported by `#[pymodule]` in this library.
    fn PyInit__native_impl() -> *mut pyo3::ffi::PyObject;
}

#[pymodule]
fn _native_impl(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("ConfigError", py.get_type::<errors::ConfigError>())?;
    m.add("BackendError", py.get_type::<errors::BackendError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("PAPER_TOML", model::PAPER_TOML)?;
    m.add_class::<model::NativeModel>()?;
    m.add_function(wrap_pyfunction!(model::status_name, m)?)?;
    m.add_function(wrap_pyfunction!(jobs::run_sweep, m)?)?;
    m.add_function(wrap_pyfunction!(jobs::run_sensitivity, m)?)?;
    m.add_function(wrap_pyfunction!(jobs::run_calibration, m)?)?;
    m.add_function(wrap_pyfunction!(jobs::save_output, m)?)?;
    m.add_function(wrap_pyfunction!(jobs::verify, m)?)?;
    m.add_function(wrap_pyfunction!(jobs::devices, m)?)?;
    Ok(())
}
