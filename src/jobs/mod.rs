//! The jobs the command line runs, each over the library's layers: `paper` and `run` (cases),
//! `sweep`, `sensitivity`, `merge`, `verify` (and its accuracy gate), `plot`, `devices`, `calibrate`. Each checks its input, takes its output directory,
//! opens its backend, runs and writes; `main.rs` only parses arguments and calls one.

pub mod accuracy;
pub mod auto_backend;
pub mod calibrate;
pub mod devices;
pub mod manifest;
pub mod merge;
pub mod outcome;
pub mod paper;
pub mod plot;
pub mod report_answers;
pub mod resume;
pub mod sensitivity;
pub mod sensitivity_merge;
pub mod shards;
pub mod sweep;
pub mod verify;

use crate::backend::{BackendSpec, Runner};
use crate::error::AppError;

/// Open the backend the spec asks for, printing the fallback notice and what it runs on.
pub fn open_runner(spec: &BackendSpec, precision_given: bool) -> Result<Runner, AppError> {
    let (runner, notice) = Runner::open(&auto_backend::with_calibration(spec))?;
    if let Some(n) = notice {
        eprintln!("{n}");
    }
    if runner.is_gpu() && precision_given && spec.precision == crate::cpu::Precision::F64 {
        eprintln!("notice: --precision f64 applies to the CPU path; the GPU path runs in f32");
    }
    eprintln!("backend: {}", runner.describe());
    Ok(runner)
}
