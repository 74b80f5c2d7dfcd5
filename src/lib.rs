//! crashsweep: full-frontal vehicle-to-barrier crash scenarios (vehicle dynamics/crash model with
//! VDCS and an extendable bumper), integrated in parallel, turned into injury-risk statistics.
//!
//! Layers, bottom-up; each uses only its own and those below it (tests/layers.rs holds this):
//!
//! 1. `model`: the physics and the parameter derivations, generic over f32/f64, no I/O; the
//!    flat `Params` and `Outputs` every path shares.
//! 2. `error`: input errors that name file, key and problem; the CLI's error kinds.
//! 3. `catalogue`: the output catalogue (names, units, time-history channels, status names).
//! 4. `config`: model configs (schema, loading with `--set`, valid ranges, checks, resolution
//!    into `Params`).
//! 5. `cpu` and `gpu`: the CPU reference path (rayon) and the WGSL twin with its batch engine;
//!    neither uses the other.
//! 6. `backend`: choosing and running one of them.
//! 7. `eval`: the evaluation seam: a model (the crash model, the analytic test models)
//!    declares its inputs and output columns and evaluates rows of inputs in chunks on a
//!    backend, with time histories of any rows on request; one pipeline driver for every job.
//! 8. `sweep` and `sensitivity`, side by side: sweep configs, distributions, sampling plans;
//!    sensitivity configs and designs (Sobol, Morris, grid).
//! 9. `stats`: streaming mergeable statistics, intervals, the CPU-GPU comparison, the
//!    sensitivity estimators.
//! 10. `io`: file formats (CSV, the sweep files), output directories, progress, signals.
//! 11. `analysis` and `plot`, side by side: analyses as types (a design, what its runs fold
//!     into, how shards merge, the files it gives; Sobol, Morris, grid) run through the seam;
//!     figures of the output files (what a figure shows, its PNG/SVG drawing) and the HTML
//!     report.
//!     `calibrate` beside them: fitting a model config to figures and curves (a global stage,
//!     then CMA-ES), its targets' residuals and the files it writes.
//! 12. `jobs`: paper, run, sweep, sensitivity, merge, verify, plot, devices, calibrate.
//!
//! The `crashsweep` binary (src/main.rs) parses arguments and calls a job; the Python package
//! (python/, PyO3) calls the seam and the jobs beside it.

pub mod analysis;
pub mod backend;
pub mod calibrate;
pub mod catalogue;
pub mod config;
pub mod cpu;
pub mod error;
pub mod eval;
pub mod gpu;
pub mod io;
pub mod jobs;
pub mod model;
pub mod plot;
pub mod sensitivity;
pub mod stats;
pub mod sweep;
