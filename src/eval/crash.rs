//! The crash model as a model of the seam: a base model config and the inputs a row varies
//! (first-class inputs with their propagation rules, or any numeric dotted key of the base
//! config), each row resolved into `Params` (checked as a scenario, refused rows named) and
//! integrated on a backend in one batch; the rows that asked for histories in groups within
//! `HISTORY_BUDGET_BYTES`.

use super::inputs::{apply_first_class, check_input_name, input_range, set_key, FIRST_CLASS};
use super::model::*;
use crate::backend::{Runner, StopFlag};
use crate::catalogue::history::History;
use crate::catalogue::Column;
use crate::config::{validate_scenario, Config, LoadedConfig};
use crate::error::InputError;
use crate::model::history::HISTORY_CHANNELS;
use crate::model::{Outputs, Params};
use rayon::prelude::*;

/// A base config and the names of the inputs each row's values set, in order.
#[derive(Clone)]
pub struct CrashModel<'a> {
    /// The file that declared the inputs (errors name it and the row).
    pub source: &'a str,
    pub base: &'a LoadedConfig,
    /// The base config as a TOML table, to set inputs that are dotted keys (none needed when
    /// every input is first-class).
    pub base_table: Option<&'a toml::Table>,
    pub names: Vec<&'a str>,
    /// The output columns, computed on first use.
    pub columns: std::sync::OnceLock<Vec<Column>>,
    /// Once set, an evaluation ends with `GpuError::Stopped` (`with_stop`).
    pub stop: Option<StopFlag>,
}

impl<'a> CrashModel<'a> {
    /// The model of `base` with `names` as its inputs; a name that is neither a first-class
    /// input nor a numeric key of the base table is refused, naming `source`.
    pub fn new(
        source: &'a str,
        base: &'a LoadedConfig,
        base_table: Option<&'a toml::Table>,
        names: Vec<&'a str>,
    ) -> Result<Self, InputError> {
        for n in &names {
            check_input_name(source, &base.source, base_table, n)?;
        }
        Ok(CrashModel {
            source,
            base,
            base_table,
            names,
            columns: std::sync::OnceLock::new(),
            stop: None,
        })
    }

    /// The config's cases as given: no inputs, a row is its case (the `paper` and `run` jobs,
    /// the accuracy gate's case set).
    pub fn nominal(base: &'a LoadedConfig) -> Self {
        CrashModel {
            source: &base.source,
            base,
            base_table: None,
            names: Vec::new(),
            columns: std::sync::OnceLock::new(),
            stop: None,
        }
    }

    /// The same model, its evaluations stopped once `stop` is set (between scenarios on the
    /// CPU, between dispatches on the GPU): the Python package's Ctrl-C.
    pub fn with_stop(self, stop: StopFlag) -> Self {
        CrashModel {
            stop: Some(stop),
            ..self
        }
    }

    /// The nominal rows of `cases` (row k is `cases[k]`).
    pub fn case_rows(cases: &[u32]) -> Vec<Row> {
        cases
            .iter()
            .enumerate()
            .map(|(k, &case)| Row {
                index: k as u64,
                case,
                values: Vec::new(),
            })
            .collect()
    }

    /// The output columns: every metric, risk and limit indicator of the base config.
    pub fn columns(&self) -> &[Column] {
        self.columns.get_or_init(|| self.base.columns())
    }

    /// Any input is a dotted key (not first-class).
    fn generic(&self) -> bool {
        self.names.iter().any(|n| !FIRST_CLASS.contains(n))
    }

    /// The flat parameters of one row.
    pub fn resolve(&self, row: &Row) -> Result<Params, InputError> {
        let config = self.config(row)?;
        let source = format!("{} (scenario {})", self.source, row.index);
        validate_scenario(&source, &config)?;
        LoadedConfig { source, config }.resolve(row.case)
    }

    /// The model config of one row: the base with the row's inputs applied (not yet checked
    /// as a scenario; `resolve` checks it).
    pub fn config(&self, row: &Row) -> Result<Config, InputError> {
        let mut config: Config = if self.generic() {
            let mut t = self
                .base_table
                .expect("dotted-key inputs checked against the table at construction")
                .clone();
            for (n, v) in self.names.iter().zip(&row.values) {
                if !FIRST_CLASS.contains(n) {
                    set_key(&mut t, n, *v);
                }
            }
            t.try_into().map_err(|e: toml::de::Error| {
                InputError::new(self.source, "inputs", e.to_string())
            })?
        } else {
            self.base.config.clone()
        };
        for (n, v) in self.names.iter().zip(&row.values) {
            apply_first_class(&mut config, n, *v);
        }
        Ok(config)
    }

    /// Resolve rows, in parallel. With first-class inputs only (the usual sweep) each thread
    /// keeps one copy of the base config and, per row, restores the sections the first-class
    /// inputs touch (`apply_first_class`: scenario, vehicle, restraints), applies the row,
    /// checks and resolves it in place: the same `Params` and errors as `resolve`, without
    /// copying the whole config (its curves, cases, risks) for every row.
    pub fn resolve_rows(&self, rows: &[Row]) -> Vec<Result<Params, InputError>> {
        if self.generic() {
            return rows.par_iter().map(|r| self.resolve(r)).collect();
        }
        let base = &self.base.config;
        rows.par_iter()
            .map_init(
                || base.clone(),
                |config, r| {
                    config.scenario = base.scenario.clone();
                    config.vehicle = base.vehicle.clone();
                    config.restraints = base.restraints.clone();
                    for (n, v) in self.names.iter().zip(&r.values) {
                        apply_first_class(config, n, *v);
                    }
                    let scenario = |mut e: InputError| {
                        e.source = format!("{} (scenario {})", self.source, r.index);
                        e
                    };
                    validate_scenario(self.source, config).map_err(scenario)?;
                    crate::config::resolve::resolve_config(self.source, config, r.case)
                        .map_err(scenario)
                },
            )
            .collect()
    }
}

/// Bytes one recorded history of `p` takes (f64 rows on the host).
fn history_bytes(p: &Params) -> usize {
    let rows = (p.total_ticks / p.output_ticks.max(1) + 1) as usize;
    rows * HISTORY_CHANNELS * std::mem::size_of::<f64>()
}

impl Model for CrashModel<'_> {
    fn inputs(&self) -> Vec<InputSpec> {
        self.names
            .iter()
            .map(|n| {
                let r = input_range(n);
                let (lo, hi) = r.map_or((f64::NEG_INFINITY, f64::INFINITY), |r| r.bounds());
                InputSpec {
                    name: n.to_string(),
                    lo,
                    hi,
                    unit: r.map_or("-", |r| r.unit),
                }
            })
            .collect()
    }

    fn outputs(&self) -> Vec<OutputSpec> {
        self.columns()
            .iter()
            .map(|c| OutputSpec {
                unit: c.unit.to_string(),
                name: c.name.clone(),
            })
            .collect()
    }

    /// The rows that resolve are integrated in one backend call (the GPU engine cuts it into
    /// device-sized batches); those that asked for histories first, in groups within the
    /// history budget.
    fn evaluate(
        &self,
        backend: Option<&mut Runner>,
        rows: &[Row],
        histories: &Histories,
        progress: &mut dyn FnMut(f64),
    ) -> Result<Evaluation, EvalError> {
        let runner = backend.ok_or(EvalError::NoBackend)?;
        let resolved = self.resolve_rows(rows);
        let mut wanted = vec![false; rows.len()];
        for &i in &histories.rows {
            if let Some(w) = wanted.get_mut(i) {
                *w = resolved[i].is_ok();
            }
        }
        let mut outputs: Vec<Option<Outputs>> = vec![None; rows.len()];
        let mut recorded: Vec<(usize, History)> = Vec::new();
        let mut done = 0.0;
        // The recorded rows, in groups within the budget (at least one row a group).
        let order: Vec<usize> = (0..rows.len()).filter(|&i| wanted[i]).collect();
        let mut k = 0;
        while k < order.len() {
            let mut bytes = 0;
            let mut end = k;
            while end < order.len() {
                let b = history_bytes(resolved[order[end]].as_ref().expect("resolved"));
                if end > k && bytes + b > histories.budget_bytes {
                    break;
                }
                bytes += b;
                end += 1;
            }
            let group = &order[k..end];
            let params: Vec<Params> = group
                .iter()
                .map(|&i| *resolved[i].as_ref().expect("resolved"))
                .collect();
            let run = runner.run_until(
                &params,
                params.len(),
                &mut |d| progress(done + d),
                self.stop.as_ref(),
            )?;
            for ((&i, o), h) in group.iter().zip(run.outputs).zip(run.histories) {
                outputs[i] = Some(o);
                recorded.push((i, h));
            }
            done += params.len() as f64;
            k = end;
        }
        // The rest in one call.
        let rest: Vec<usize> = (0..rows.len())
            .filter(|&i| !wanted[i] && resolved[i].is_ok())
            .collect();
        let params: Vec<Params> = rest
            .iter()
            .map(|&i| *resolved[i].as_ref().expect("resolved"))
            .collect();
        if !params.is_empty() || order.is_empty() {
            let run =
                runner.run_until(&params, 0, &mut |d| progress(done + d), self.stop.as_ref())?;
            for (&i, o) in rest.iter().zip(run.outputs) {
                outputs[i] = Some(o);
            }
        }
        recorded.sort_by_key(|(i, _)| *i);
        let results = resolved
            .into_iter()
            .zip(outputs)
            .map(|(r, o)| match r {
                Ok(_) => RowResult::Outputs(o.expect("one output per resolved row")),
                Err(e) => RowResult::Rejected(e),
            })
            .collect();
        Ok(Evaluation {
            results,
            histories: recorded,
        })
    }

    fn values(&self, r: &RowResult) -> Vec<f64> {
        let columns = self.columns();
        match r {
            RowResult::Outputs(o) => columns
                .iter()
                .map(|c| c.get(o).num().unwrap_or(f64::NAN))
                .collect(),
            _ => vec![f64::NAN; columns.len()],
        }
    }
}
