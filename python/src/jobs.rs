//! The library's jobs for Python: a sweep, a sensitivity study or a calibration written into
//! a fresh output directory (the Python result objects read its tables, and `save` copies it
//! where the user says, with the command line's rules: never over results without `force`,
//! never over another kind's), `verify`'s report, and the adapters wgpu sees. The same job
//! functions the command line calls, so the files are the same.

use crate::args;
use crate::errors::{argument_error, py_err};
use crashsweep::backend::{BackendChoice, BackendSpec, Runner};
use crashsweep::error::AppError;
use crashsweep::gpu::RunOptions;
use crashsweep::io::checkpoint::DEFAULT_INTERVAL_S;
use crashsweep::io::output_dir::{OutputCommand, OutputDir};
use crashsweep::io::progress::ProgressMode;
use crashsweep::jobs::outcome::{JobOutcome, ProgressOptions};
use crashsweep::jobs::resume::Resume;
use crashsweep::sweep::run::{Shard, CHUNK};
use pyo3::prelude::*;
use std::path::{Path, PathBuf};

/// What a finished job gives Python: the directory, the units run and failed, the unit's name
/// and the backend it ran on.
type Finished = (PathBuf, u64, u64, &'static str, String);

fn finished(o: JobOutcome, runner: Option<&Runner>) -> Finished {
    let on = runner.map_or("none (analytic model)".into(), Runner::describe);
    (o.path, o.scenarios, o.failed, o.unit, on)
}

/// Checkpoints as the command line's defaults (a checkpoint a minute into the staging
/// directory, removed when the job commits).
fn resume<C>(py: Python<'_>) -> PyResult<Resume<C>> {
    Resume::from_options(DEFAULT_INTERVAL_S, CHUNK).map_err(py_err(py))
}

/// The backend a job runs on: the config's choice unless `backend` is given.
fn job_spec(
    py: Python<'_>,
    configured: BackendChoice,
    backend: Option<&str>,
    batch_size: u64,
    precision: &str,
) -> PyResult<BackendSpec> {
    let choice = match backend {
        None => configured,
        Some(b) => args::backend_choice(py, b)?,
    };
    let precision = args::precision(py, precision)?;
    Ok(BackendSpec {
        choice,
        adapter: None,
        precision,
        gpu: RunOptions {
            batch_size: (batch_size > 0).then_some(batch_size as usize),
            ..Default::default()
        },
        measured: None,
    })
}

/// Progress as the command line shows it when stderr is no terminal: a line now and then.
fn quiet_progress() -> ProgressOptions {
    ProgressOptions {
        mode: ProgressMode::Auto,
        interval: std::time::Duration::from_secs(10),
    }
}

fn open(py: Python<'_>, spec: &BackendSpec) -> PyResult<Runner> {
    let (runner, notice) = py
        .detach(|| Runner::open(&crashsweep::jobs::auto_backend::with_calibration(spec)))
        .map_err(|e| py_err(py)(AppError::from(e)))?;
    if let Some(n) = notice {
        eprintln!("{n}");
    }
    Ok(runner)
}

/// A sweep config run whole into `out` (which must not exist).
#[pyfunction]
#[pyo3(signature = (config, out, backend, precision))]
pub fn run_sweep(
    py: Python<'_>,
    config: PathBuf,
    out: PathBuf,
    backend: Option<&str>,
    precision: &str,
) -> PyResult<Finished> {
    let err = py_err(py);
    let plan = crashsweep::sweep::config::load_sweep(&config).map_err(|e| err(e.into()))?;
    crashsweep::sweep::run::preflight(&plan).map_err(|e| err(e.into()))?;
    let s = &plan.file.sweep;
    let spec = job_spec(py, s.backend, backend, s.batch_size, precision)?;
    let dir = OutputDir::prepare(&out, false, OutputCommand::Sweep).map_err(&err)?;
    let mut runner = open(py, &spec)?;
    let resume = resume(py)?;
    let outcome = py
        .detach(|| {
            crashsweep::jobs::sweep::sweep_job(
                &plan,
                &mut runner,
                Shard::WHOLE,
                dir,
                quiet_progress(),
                resume,
            )
        })
        .map_err(&err)?;
    Ok(finished(outcome, Some(&runner)))
}

/// A sensitivity config run whole into `out`.
#[pyfunction]
#[pyo3(signature = (config, out, backend, precision))]
pub fn run_sensitivity(
    py: Python<'_>,
    config: PathBuf,
    out: PathBuf,
    backend: Option<&str>,
    precision: &str,
) -> PyResult<Finished> {
    let err = py_err(py);
    let study =
        crashsweep::sensitivity::config::load_sensitivity(&config).map_err(|e| err(e.into()))?;
    crashsweep::jobs::sensitivity::unit_range(&study, Shard::WHOLE).map_err(&err)?;
    let spec = job_spec(py, study.backend, backend, study.batch_size, precision)?;
    let dir = OutputDir::prepare(&out, false, OutputCommand::Sensitivity).map_err(&err)?;
    // The analytic test models are evaluated directly: no backend to open.
    let mut runner = match study.sweep {
        Some(_) => Some(open(py, &spec)?),
        None => None,
    };
    let resume = resume(py)?;
    let outcome = py
        .detach(|| {
            crashsweep::jobs::sensitivity::sensitivity_job(
                &study,
                runner.as_mut(),
                Shard::WHOLE,
                dir,
                quiet_progress(),
                resume,
            )
        })
        .map_err(&err)?;
    Ok(finished(outcome, runner.as_ref()))
}

/// A calibration config run into `out`.
#[pyfunction]
#[pyo3(signature = (config, out, backend, precision))]
pub fn run_calibration(
    py: Python<'_>,
    config: PathBuf,
    out: PathBuf,
    backend: Option<&str>,
    precision: &str,
) -> PyResult<Finished> {
    let err = py_err(py);
    let cal = crashsweep::calibrate::load_calibration(&config).map_err(|e| err(e.into()))?;
    let spec = job_spec(py, cal.file.calibration.backend, backend, 0, precision)?;
    let dir = OutputDir::prepare(&out, false, OutputCommand::Calibrate).map_err(&err)?;
    let mut runner = open(py, &spec)?;
    let outcome = py
        .detach(|| crashsweep::jobs::calibrate::calibrate_job(&cal, &mut runner, dir))
        .map_err(&err)?;
    Ok(finished(outcome, Some(&runner)))
}

/// The command whose output `kind` names.
fn command(py: Python<'_>, kind: &str) -> PyResult<OutputCommand> {
    Ok(match kind {
        "sweep" => OutputCommand::Sweep,
        "sensitivity" => OutputCommand::Sensitivity,
        "calibrate" => OutputCommand::Calibrate,
        other => {
            return Err(argument_error(
                py,
                "kind",
                format!("no output kind {other:?}"),
            ))
        }
    })
}

/// Copy the finished output `src` (of `kind`) to `dest` as the command line writes its
/// outputs: whole or not at all, never over results without `force`, never over another
/// command's output even with it.
#[pyfunction]
#[pyo3(signature = (src, dest, kind, force))]
pub fn save_output(
    py: Python<'_>,
    src: PathBuf,
    dest: PathBuf,
    kind: &str,
    force: bool,
) -> PyResult<PathBuf> {
    let err = py_err(py);
    let kind = command(py, kind)?;
    let dir = OutputDir::prepare(&dest, force, kind).map_err(&err)?;
    copy_into(&dir, &src, Path::new("")).map_err(&err)?;
    dir.commit().map_err(&err)
}

/// Every file under `src/rel` into `dir`'s staging directory at `rel` (the kind marker
/// `prepare` wrote is the same and is kept).
fn copy_into(dir: &OutputDir, src: &Path, rel: &Path) -> Result<(), AppError> {
    let here = src.join(rel);
    let entries = std::fs::read_dir(&here).map_err(|e| AppError::io(&here, "cannot read", e))?;
    for e in entries {
        let e = e?;
        let rel = rel.join(e.file_name());
        if e.file_type()?.is_dir() {
            copy_into(dir, src, &rel)?;
        } else if !dir.staging_path(&rel.to_string_lossy()).exists() {
            let bytes =
                std::fs::read(e.path()).map_err(|x| AppError::io(&e.path(), "cannot read", x))?;
            dir.write_bytes(&rel.to_string_lossy(), &bytes)?;
        }
    }
    Ok(())
}

/// `crashsweep verify`: `n` random scenarios on the GPU and on the CPU reference; (passed,
/// report text).
#[pyfunction]
#[pyo3(signature = (n, seed, config, sets, reference))]
pub fn verify(
    py: Python<'_>,
    n: usize,
    seed: u64,
    config: Option<PathBuf>,
    sets: Vec<String>,
    reference: &str,
) -> PyResult<(bool, String)> {
    let err = py_err(py);
    if !(1..=1_000_000).contains(&n) {
        return Err(argument_error(
            py,
            "n",
            format!("must be between 1 and 1000000 (got {n})"),
        ));
    }
    let cfg = match config {
        Some(p) => crashsweep::config::load_config(&p, &sets),
        None => crashsweep::config::parse_config(
            crate::model::PAPER_SOURCE,
            crate::model::PAPER_TOML,
            &sets,
        ),
    }
    .map_err(|e| err(e.into()))?;
    // The GPU path by definition (`auto` would take the CPU path on a machine whose only
    // adapter is an uncalibrated CPU device): no adapter is a BackendError.
    let spec = job_spec(py, BackendChoice::Gpu, None, 0, "f32")?;
    let reference = job_spec(py, BackendChoice::Cpu, None, 0, reference)?.precision;
    let mut gpu = open(py, &spec)?;
    let report = py
        .detach(|| crashsweep::jobs::verify::verify_report(n, seed, &cfg, &mut gpu, reference))
        .map_err(&err)?;
    Ok((report.passed, report.text))
}

/// The adapters wgpu sees: (name, backend, device type, driver, SHADER_F64).
#[pyfunction]
pub fn devices(py: Python<'_>) -> Vec<(String, String, String, String, bool)> {
    py.detach(crashsweep::gpu::context::list_adapters)
        .into_iter()
        .map(|a| {
            (
                a.name,
                a.backend,
                format!("{:?}", a.device_type),
                a.driver,
                a.shader_f64,
            )
        })
        .collect()
}
