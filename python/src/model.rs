//! `crashsweep._native.NativeModel`: a base model config loaded and checked once, a backend
//! opened once, and rows of inputs evaluated through the library's evaluation seam
//! (`crashsweep::eval::CrashModel`), in chunks with the GIL released and Ctrl-C checked
//! between them. The Python class `crashsweep.Model` wraps it (numpy and pandas live there).

use crate::args;
use crate::errors::{argument_error, input_error, py_err};
use crashsweep::backend::{BackendSpec, Runner, StopFlag};
use crashsweep::catalogue::history::HISTORY_COLUMNS;
use crashsweep::catalogue::Kind;
use crashsweep::config::{load_config, parse_config, LoadedConfig};
use crashsweep::error::{AppError, InputError};
use crashsweep::eval::inputs::{base_value, input_range, key_path, number, KeyPath, FIRST_CLASS};
use crashsweep::eval::model::EvalError;
use crashsweep::eval::{CrashModel, Histories, Model, Row, RowResult};
use crashsweep::gpu::GpuError;
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// The paper's model config, shipped inside the package (`Model(config=None)`).
pub use crashsweep::config::PAPER_TOML;
/// How `Model(config=None)` names the shipped config in errors.
pub const PAPER_SOURCE: &str = "crashsweep/paper.toml (shipped)";

/// Rows per backend call: the sweep's chunk, so that `evaluate` runs as `crashsweep sweep` does
/// (one call for its 10,000 scenarios, GPU batches as large as the device allows) and holds
/// one chunk's parameters and outputs besides the table.
const CHUNK_ROWS: usize = crashsweep::sweep::run::CHUNK as usize;
/// Bytes of one output value (an f32).
const F32_BYTES: usize = std::mem::size_of::<f32>();
/// How often Ctrl-C is checked and progress reported while a chunk runs.
const REPORT_PERIOD: Duration = Duration::from_millis(100);
/// How many refused rows `evaluate` describes (the rest are counted by their status).
const REJECTED_EXAMPLES: usize = 20;

/// Where the base config came from.
#[derive(Clone)]
enum Origin {
    Paper,
    File(PathBuf),
}

impl Origin {
    fn load(&self, sets: &[String]) -> Result<LoadedConfig, InputError> {
        match self {
            Origin::Paper => parse_config(PAPER_SOURCE, PAPER_TOML, sets),
            Origin::File(p) => load_config(p, sets),
        }
    }
}

/// A loaded config and the table its dotted keys are set on (the config as resolved, with its
/// `base` chain and the overrides merged).
struct Base {
    loaded: LoadedConfig,
    table: toml::Table,
}

impl Base {
    fn load(origin: &Origin, sets: &[String]) -> Result<Self, InputError> {
        let loaded = origin.load(sets)?;
        let table = toml::Table::try_from(&loaded.config)
            .map_err(|e| InputError::new(&loaded.source, "", e.to_string()))?;
        Ok(Base { loaded, table })
    }

    /// The seam's crash model with `names` as its inputs.
    fn model<'a>(&'a self, names: Vec<&'a str>) -> Result<CrashModel<'a>, InputError> {
        CrashModel::new(&self.loaded.source, &self.loaded, Some(&self.table), names)
    }
}

/// What `evaluate` gives Python: the outputs (column-major f32), the statuses (u32) and the
/// first refused rows with why.
type Evaluated<'py> = (
    Bound<'py, PyBytes>,
    Bound<'py, PyBytes>,
    Vec<(usize, String)>,
);

/// The engine behind `crashsweep.Model`.
#[pyclass(frozen, module = "crashsweep._native")]
pub struct NativeModel {
    origin: Origin,
    sets: Vec<String>,
    base: Base,
    /// One backend per model: calls on one model from several threads take turns; two models
    /// run at once.
    runner: Mutex<Runner>,
    #[pyo3(get)]
    backend: String,
    /// The notice of an `auto` backend that fell back to the CPU (None otherwise).
    #[pyo3(get)]
    notice: Option<String>,
}

/// The backend spec of the Python arguments.
fn spec(
    py: Python<'_>,
    backend: &str,
    adapter: Option<String>,
    precision: &str,
) -> PyResult<BackendSpec> {
    Ok(BackendSpec {
        choice: args::backend_choice(py, backend)?,
        adapter,
        precision: args::precision(py, precision)?,
        ..Default::default()
    })
}

#[pymethods]
impl NativeModel {
    /// `config`: a path (None: the shipped paper config); `sets`: `KEY=VALUE` overrides with
    /// TOML values, as `--set` takes them.
    #[new]
    #[pyo3(signature = (config, sets, backend, adapter, precision))]
    fn new(
        py: Python<'_>,
        config: Option<PathBuf>,
        sets: Vec<String>,
        backend: &str,
        adapter: Option<String>,
        precision: &str,
    ) -> PyResult<Self> {
        let spec = spec(py, backend, adapter, precision)?;
        let origin = config.map_or(Origin::Paper, Origin::File);
        let base = Base::load(&origin, &sets).map_err(|e| input_error(py, &e))?;
        let (runner, notice) = py
            .detach(|| Runner::open(&crashsweep::jobs::auto_backend::with_calibration(&spec)))
            .map_err(|e| py_err(py)(AppError::from(e)))?;
        Ok(NativeModel {
            origin,
            sets,
            base,
            backend: runner.describe(),
            runner: Mutex::new(runner),
            notice,
        })
    }

    /// The file the config was read from.
    #[getter]
    fn source(&self) -> String {
        self.base.loaded.source.clone()
    }

    /// The config's cases as (id, name).
    fn cases(&self) -> Vec<(u32, String)> {
        let c = &self.base.loaded.config.cases;
        c.iter().map(|c| (c.id, c.name.clone())).collect()
    }

    /// The config as TOML (its `base` chain and overrides merged).
    fn config_toml(&self) -> String {
        self.base.table.to_string()
    }

    /// Every input a row may set: (name, kind, lo, hi, unit, base value); kind is
    /// `first_class`, `key` (a number), `factor` (a list of numbers named whole, scaled by the
    /// value) or `element` (`key[i]`).
    fn inputs(&self) -> Vec<(String, &'static str, f64, f64, &'static str, f64)> {
        let t = &self.base.table;
        let mut keys = Vec::new();
        numeric_keys(t, "", &mut keys);
        // Whole-number keys (step limits, counts) are settings, not inputs of a row.
        keys.retain(|k| !input_range(k).is_some_and(|r| r.integer));
        let first_class = FIRST_CLASS.iter().copied().filter(|n| *n != "case");
        let names: Vec<&str> = first_class.chain(keys.iter().map(String::as_str)).collect();
        // The seam's own declaration of each input's range and unit.
        let specs = self
            .base
            .model(names)
            .expect("every first-class input and numeric key of the table is an input")
            .inputs();
        let v = crashsweep::eval::inputs::ScenarioInputs::nominal(&self.base.loaded, 0);
        specs
            .into_iter()
            .map(|s| {
                let (kind, value) = match s.name.as_str() {
                    "impact_speed_kmh" => ("first_class", v.impact_speed_kmh),
                    "mass_kg" => ("first_class", v.mass_kg),
                    "cg_height_m" => ("first_class", v.cg_height_m),
                    "belt_total_stiffness_npm" => ("first_class", v.belt_total_stiffness_npm),
                    key => {
                        let kind = match key_path(t, key) {
                            Some(KeyPath::Factor(_)) => "factor",
                            Some(KeyPath::Element(..)) => "element",
                            _ => "key",
                        };
                        (kind, base_value(t, key).unwrap_or(f64::NAN))
                    }
                };
                // A factor scales a list whose elements have their own ranges: any positive one.
                let lo = if kind == "factor" { 0.0 } else { s.lo };
                (s.name, kind, lo, s.hi, s.unit, value)
            })
            .collect()
    }

    /// Every output column: (name, unit, kind); kind is `continuous` or `flag`.
    fn outputs(&self) -> Vec<(String, &'static str, &'static str)> {
        self.base
            .loaded
            .columns()
            .iter()
            .map(|c| {
                let kind = match c.kind {
                    Kind::Continuous => "continuous",
                    Kind::Flag => "flag",
                };
                (c.name.clone(), c.unit.as_str(), kind)
            })
            .collect()
    }

    /// Evaluate `n` rows: `x` the row-major f64 values of `names` (n × len(names)), `cases`
    /// the u32 case of each row. Returns the outputs as column-major f32 (one block of n per
    /// output column, NaN where a row has no value), the u32 status of each row, and the first
    /// refused rows with why. `progress(done, total)` after each chunk.
    #[pyo3(signature = (x, names, cases, progress=None))]
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyBytes>,
        names: Vec<String>,
        cases: &Bound<'py, PyBytes>,
        progress: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Evaluated<'py>> {
        let values: Vec<f64> = bytemuck::pod_collect_to_vec(x.as_bytes());
        let cases: Vec<u32> = bytemuck::pod_collect_to_vec(cases.as_bytes());
        let n = cases.len();
        let d = names.len();
        if values.len() != n * d {
            return Err(argument_error(
                py,
                "X",
                format!("{} values for {n} rows of {d} inputs", values.len()),
            ));
        }
        let name_refs: Vec<&str> = names.iter().map(String::as_str).collect();
        let model = self
            .base
            .model(name_refs)
            .map_err(|e| input_error(py, &e))?;
        self.check_cases(py, &cases)?;
        let columns = model.outputs().len();
        let mut status = vec![0u32; n];
        let mut rejected = Vec::new();
        let progress: Option<Py<PyAny>> = progress.map(Bound::unbind);
        let stop = StopFlag::default();
        let model = model.with_stop(stop.clone());
        // What stopped the evaluation (Ctrl-C's KeyboardInterrupt, the callback's exception).
        let mut stopped_by: Option<PyErr> = None;
        let mut result = Ok(());
        // The outputs go straight into the bytes object Python receives (column-major f32):
        // the table is held once, not in Rust and again in Python. The loop runs with the GIL
        // released (the runner's lock is taken without it, so a second Python thread waiting
        // for this model never holds the GIL against it). The backend calls `progress` on this
        // thread every 200 ms on the CPU and after every dispatch on the GPU: there the GIL is
        // taken back to check for Ctrl-C and to report, and the stop flag ends the run within
        // the scenarios under way.
        let block = PyBytes::new_with(py, n * columns * F32_BYTES, |out: &mut [u8]| {
            result = py.detach(|| -> Result<(), EvalError> {
                let mut runner = self.runner.lock().unwrap_or_else(|e| e.into_inner());
                let runner: &mut Runner = &mut runner;
                let mut last = Instant::now();
                for start in (0..n).step_by(CHUNK_ROWS) {
                    let end = (start + CHUNK_ROWS).min(n);
                    let rows: Vec<Row> = (start..end)
                        .map(|i| Row {
                            index: i as u64,
                            case: cases[i],
                            values: values[i * d..(i + 1) * d].to_vec(),
                        })
                        .collect();
                    let mut report = |done: f64, force: bool| {
                        if !force && last.elapsed() < REPORT_PERIOD {
                            return;
                        }
                        last = Instant::now();
                        let at = start + done as usize;
                        let checked = Python::attach(|py| -> PyResult<()> {
                            // Ctrl-C raises KeyboardInterrupt here.
                            py.check_signals()?;
                            if let Some(p) = &progress {
                                p.bind(py).call1((at, n))?;
                            }
                            Ok(())
                        });
                        if let Err(e) = checked {
                            stopped_by.get_or_insert(e);
                            stop.store(true, Ordering::Relaxed);
                        }
                    };
                    let evaluation = model.evaluate(
                        Some(&mut *runner),
                        &rows,
                        &Histories::NONE,
                        &mut |done| report(done, false),
                    )?;
                    for (k, r) in evaluation.results.iter().enumerate() {
                        let i = start + k;
                        status[i] = r.status();
                        if let RowResult::Rejected(e) = r {
                            if rejected.len() < REJECTED_EXAMPLES {
                                rejected.push((i, e.to_string()));
                            }
                        }
                        for (j, v) in model.values(r).into_iter().enumerate() {
                            let at = (j * n + i) * F32_BYTES;
                            out[at..at + F32_BYTES].copy_from_slice(&(v as f32).to_ne_bytes());
                        }
                    }
                    report((end - start) as f64, true);
                    if stop.load(Ordering::Relaxed) {
                        return Err(EvalError::Backend(GpuError::Stopped));
                    }
                }
                Ok(())
            });
            Ok(())
        })?;
        if let Some(e) = stopped_by {
            return Err(e);
        }
        result.map_err(|e| py_err(py)(e.into()))?;
        Ok((
            block,
            PyBytes::new(py, bytemuck::cast_slice(&status)),
            rejected,
        ))
    }

    /// One case with `sets` on top of the model's overrides and the first-class inputs
    /// `names` set to `values` (f64 bytes), its history recorded: (the output columns'
    /// values, the status, the history's channel names, its f64 rows column-major, the float
    /// type it was integrated in).
    #[pyo3(signature = (case, sets, names, values))]
    #[allow(clippy::type_complexity)]
    fn run<'py>(
        &self,
        py: Python<'py>,
        case: u32,
        sets: Vec<String>,
        names: Vec<String>,
        values: &Bound<'py, PyBytes>,
    ) -> PyResult<(
        Vec<f64>,
        u32,
        Vec<&'static str>,
        Bound<'py, PyBytes>,
        &'static str,
    )> {
        let values: Vec<f64> = bytemuck::pod_collect_to_vec(values.as_bytes());
        let base = if sets.is_empty() {
            None
        } else {
            let all: Vec<String> = self.sets.iter().chain(&sets).cloned().collect();
            Some(Base::load(&self.origin, &all).map_err(|e| input_error(py, &e))?)
        };
        let base = base.as_ref().unwrap_or(&self.base);
        base.loaded.case(case).map_err(|e| input_error(py, &e))?;
        let model = base
            .model(names.iter().map(String::as_str).collect())
            .map_err(|e| input_error(py, &e))?;
        let rows = [Row {
            index: 0,
            case,
            values,
        }];
        let evaluation = py
            .detach(|| {
                let mut runner = self.runner.lock().unwrap_or_else(|e| e.into_inner());
                model.evaluate(Some(&mut *runner), &rows, &Histories::of([0]), &mut |_| {})
            })
            .map_err(|e| py_err(py)(e.into()))?;
        let (outputs, histories) = evaluation.outputs().map_err(|e| input_error(py, &e))?;
        let o = RowResult::Outputs(outputs[0]);
        let history = &histories[0].1;
        let m = history.rows.len();
        let mut cols = vec![0.0f64; m * HISTORY_COLUMNS.len()];
        for (i, r) in history.rows.iter().enumerate() {
            for (j, v) in r.iter().enumerate() {
                cols[j * m + i] = *v;
            }
        }
        Ok((
            model.values(&o),
            o.status(),
            HISTORY_COLUMNS.iter().map(|c| c.0).collect(),
            PyBytes::new(py, bytemuck::cast_slice(&cols)),
            history.precision.name(),
        ))
    }
}

impl NativeModel {
    /// Every case id must be one of the config's.
    fn check_cases(&self, py: Python<'_>, cases: &[u32]) -> PyResult<()> {
        let known: Vec<u32> = self.base.loaded.config.cases.iter().map(|c| c.id).collect();
        if let Some((i, c)) = cases.iter().enumerate().find(|(_, c)| !known.contains(c)) {
            return Err(argument_error(
                py,
                "cases",
                format!(
                    "row {i}: case {c} is not one of {}'s cases {known:?}",
                    self.base.loaded.source
                ),
            ));
        }
        Ok(())
    }
}

/// The dotted names of every number, list of numbers and element of one in `t`.
fn numeric_keys(t: &toml::Table, prefix: &str, out: &mut Vec<String>) {
    for (k, v) in t {
        let name = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(inner) => numeric_keys(inner, &name, out),
            toml::Value::Float(_) | toml::Value::Integer(_) => out.push(name),
            toml::Value::Array(a) if !a.is_empty() && a.iter().all(|x| number(x).is_some()) => {
                out.push(name.clone());
                out.extend((0..a.len()).map(|i| format!("{name}[{i}]")));
            }
            _ => {}
        }
    }
}

/// The status word's name (`ok`, `step_cap`, `input_rejected`, ... joined by `+`).
#[pyfunction]
pub fn status_name(status: u32) -> String {
    crashsweep::catalogue::status_name(status)
}
