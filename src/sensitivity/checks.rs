//! The per-method and per-model checks of a sensitivity config (`load_sensitivity` calls them
//! in order, each naming the key it refuses): the settings of other methods, the common
//! settings, the analytic models' refusals, the crash model's inputs as a sweep, the cases, the
//! factors and groups, the Sobol, Morris and grid settings, a grid axis's values.

use super::config::*;
use super::flag_rules::FlagRules;
use super::grid::axis_values;
use crate::backend::BackendChoice;
use crate::error::InputError;
use crate::sweep::config::{check_sweep, LoadedSweep, SweepFile, SweepSection, MAX_INPUTS, MAX_N};
use crate::sweep::dist::Dist;
use crate::sweep::plan::Plan;
use std::path::Path;

/// The crash model's inputs as a sweep: the base config, and the inputs (a grid's axes as
/// discrete inputs, its nominal values as fixed ones), checked as a sweep's.
pub(super) fn crash_sweep(
    path: &Path,
    source: &str,
    text: &str,
    file: &SensitivityFile,
    method: Method,
    batch_size: u64,
) -> Result<LoadedSweep, InputError> {
    let s = &file.sensitivity;
    let err = |key: &str, msg: String| InputError::new(source, key, msg);
    use Method::*;
    let base = s.base.clone().ok_or_else(|| {
        err(
            "sensitivity.base",
            "missing: the model config the crash runs start from, e.g. base = \"paper.toml\""
                .into(),
        )
    })?;
    let mut inputs = file.inputs.clone();
    if method == Grid {
        if !file.inputs.is_empty() {
            return Err(err(
                "inputs",
                "a grid varies its [grid.NAME] axes and holds the rest at the base config's \
             values or [nominal]; distributions are for sobol and morris"
                    .into(),
            ));
        }
        for (table, present) in [
            ("grid.case", file.grid.contains_key("case")),
            ("nominal.case", file.nominal.contains_key("case")),
        ] {
            if present {
                return Err(err(
                    table,
                    "a grid runs every case listed in sensitivity.cases (default: all the \
             base config's cases); the case is not an axis or a nominal value"
                        .into(),
                ));
            }
        }
        for (name, axis) in &file.grid {
            inputs.insert(
                name.clone(),
                Dist::Discrete {
                    values: axis_values(source, name, axis)?,
                    weights: None,
                },
            );
        }
        for (name, v) in &file.nominal {
            if file.grid.contains_key(name) {
                return Err(err(
                    &format!("nominal.{name}"),
                    "is a grid axis: an input is either varied or nominal".into(),
                ));
            }
            inputs.insert(name.clone(), Dist::Fixed { value: *v });
        }
    }
    let sweep_file = SweepFile {
        sweep: SweepSection {
            base,
            n: s.n.unwrap_or(1).clamp(1, MAX_N),
            seed: s.seed,
            plan: Plan::Sobol,
            backend: s.backend.unwrap_or(BackendChoice::Auto),
            batch_size,
            scenarios_csv: false,
            histogram_bins: 1,
        },
        inputs,
    };
    let loaded =
        check_sweep(path, source.to_string(), text.to_string(), sweep_file).map_err(|mut e| {
            // The sweep checks name inputs.X; a grid's are grid.X or nominal.X here.
            if e.key == "sweep.base" {
                e.key = "sensitivity.base".into();
            }
            if let Some(rest) = e.key.clone().strip_prefix("inputs.") {
                let name = rest.split('.').next().unwrap_or(rest);
                if let Some(axis) = file.grid.get(name) {
                    e.key = format!("grid.{rest}");
                    // An axis given by its ends: name the end outside the range (the points
                    // between lie between them), not a `values` the file does not have.
                    if let (Some(lo), Some(r)) = (axis.lo, crate::eval::inputs::input_range(name)) {
                        let (a, b) = r.bounds();
                        let end = if lo < a || lo > b { "lo" } else { "hi" };
                        e.key = format!("grid.{name}.{end}");
                    }
                } else if file.nominal.contains_key(name) {
                    e.key = format!("nominal.{name}");
                }
            }
            e
        })?;
    Ok(loaded)
}

/// The cases `by_case` and grids run: `sensitivity.cases`, checked, or every case of the base.
pub(super) fn cases_of(
    source: &str,
    s: &SensitivitySection,
    case_ids: &[u32],
) -> Result<Vec<u32>, InputError> {
    let err = |key: &str, msg: String| InputError::new(source, key, msg);
    Ok(match &s.cases {
        None => case_ids.to_vec(),
        Some(list) => {
            if list.is_empty() {
                return Err(err(
                    "sensitivity.cases",
                    "is empty: list at least one case".into(),
                ));
            }
            if let Some(c) = list
                .iter()
                .enumerate()
                .find_map(|(i, c)| list[..i].contains(c).then_some(c))
            {
                return Err(err(
                    "sensitivity.cases",
                    format!(
                        "case {c} is listed twice: each case is one analysis (grid: one column)"
                    ),
                ));
            }
            if let Some(c) = list.iter().find(|c| !case_ids.contains(c)) {
                return Err(err(
                    "sensitivity.cases",
                    format!("case {c} is not one of the base config's cases {case_ids:?}"),
                ));
            }
            list.clone()
        }
    })
}

/// Saltelli's design: N a power of two, second order with two inputs or more, the size.
pub(super) fn sobol_settings(
    source: &str,
    s: &SensitivitySection,
    d: usize,
    groups: usize,
    resamples: u32,
    confidence_level: f64,
) -> Result<Settings, InputError> {
    let err = |key: &str, msg: String| InputError::new(source, key, msg);
    let n = s.n.ok_or_else(|| {
        err(
            "sensitivity.n",
            "missing: the number of base rows N, a power of two (e.g. 1024)".into(),
        )
    })?;
    if n < 2 || !n.is_power_of_two() {
        return Err(err(
            "sensitivity.n",
            format!(
                "must be a power of two of at least 2 (got {n}): Saltelli's design on a \
                 Sobol sequence keeps its balance only at N = 2^k"
            ),
        ));
    }
    let second_order = s.second_order.unwrap_or(false);
    if second_order && d < 2 {
        return Err(err(
            "sensitivity.second_order",
            format!("second-order indices need at least two varied inputs (D = {d})"),
        ));
    }
    let runs = n as u128 * (2 + d as u128 * if second_order { 2 } else { 1 }) * groups as u128;
    if runs > MAX_N as u128 {
        return Err(err(
            "sensitivity.n",
            format!("the design would run {runs} scenarios, more than {MAX_N}"),
        ));
    }
    Ok(Settings::Sobol {
        n,
        second_order,
        resamples,
        confidence_level,
    })
}

/// Morris: trajectories, even levels, the optimal selection's candidates.
pub(super) fn morris_settings(
    source: &str,
    s: &SensitivitySection,
    resamples: u32,
    confidence_level: f64,
) -> Result<Settings, InputError> {
    let err = |key: &str, msg: String| InputError::new(source, key, msg);
    let trajectories = s.trajectories.ok_or_else(|| {
        err(
            "sensitivity.trajectories",
            "missing: the number of trajectories r (e.g. 20)".into(),
        )
    })?;
    if !(2..=MAX_TRAJECTORIES).contains(&trajectories) {
        return Err(err(
            "sensitivity.trajectories",
            format!("must be between 2 and {MAX_TRAJECTORIES} (got {trajectories})"),
        ));
    }
    let levels = s.levels.unwrap_or(DEFAULT_LEVELS);
    if !(2..=1000).contains(&levels) || !levels.is_multiple_of(2) {
        return Err(err(
            "sensitivity.levels",
            format!(
                "must be an even number between 2 and 1000 (got {levels}): with p even \
                 every level is visited equally often"
            ),
        ));
    }
    let optimal_from = s.optimal_from.filter(|m| *m > 0);
    if let Some(m) = optimal_from {
        if m < trajectories || m > MAX_CANDIDATES {
            return Err(err(
                "sensitivity.optimal_from",
                format!(
                    "candidates for optimal selection must be between trajectories \
                     ({trajectories}) and {MAX_CANDIDATES} (got {m})"
                ),
            ));
        }
    }
    Ok(Settings::Morris {
        trajectories,
        levels,
        optimal_from,
        resamples,
        confidence_level,
    })
}

/// A grid: one or two axes, their values, the size with the cases.
pub(super) fn grid_settings(
    source: &str,
    file: &SensitivityFile,
    cases: Vec<u32>,
) -> Result<Settings, InputError> {
    let err = |key: &str, msg: String| InputError::new(source, key, msg);
    if file.grid.is_empty() || file.grid.len() > 2 {
        return Err(err(
            "grid",
            format!(
                "a grid varies one or two inputs, each a [grid.NAME] table (got {})",
                file.grid.len()
            ),
        ));
    }
    let axes: Vec<(String, Vec<f64>)> = file
        .grid
        .iter()
        .map(|(name, a)| Ok((name.clone(), axis_values(source, name, a)?)))
        .collect::<Result<_, InputError>>()?;
    let points: u64 =
        axes.iter().map(|(_, v)| v.len() as u64).product::<u64>() * cases.len() as u64;
    if points > MAX_GRID_POINTS {
        return Err(err(
            "grid",
            format!("{points} runs (points × cases), more than {MAX_GRID_POINTS}"),
        ));
    }
    Ok(Settings::Grid { axes, cases })
}

/// Settings that belong to another method are refused rather than ignored.
pub(super) fn refuse_other_methods_settings(
    source: &str,
    file: &SensitivityFile,
    method: Method,
) -> Result<(), InputError> {
    let s = &file.sensitivity;
    let err = |key: &str, msg: String| InputError::new(source, key, msg);
    let only = |key: &str, present: bool, methods: &[Method]| -> Result<(), InputError> {
        if present && !methods.contains(&method) {
            let names: Vec<String> = methods
                .iter()
                .map(|m| format!("\"{}\"", format!("{m:?}").to_lowercase()))
                .collect();
            return Err(err(
                &format!("sensitivity.{key}"),
                format!(
                    "only for method = {} (this config's method is \"{}\")",
                    names.join(" or "),
                    s.method
                ),
            ));
        }
        Ok(())
    };
    use Method::*;
    only("n", s.n.is_some(), &[Sobol])?;
    only("second_order", s.second_order.is_some(), &[Sobol])?;
    only("resamples", s.resamples.is_some(), &[Sobol, Morris])?;
    only(
        "confidence_level",
        s.confidence_level.is_some(),
        &[Sobol, Morris],
    )?;
    only("trajectories", s.trajectories.is_some(), &[Morris])?;
    only("levels", s.levels.is_some(), &[Morris])?;
    only("optimal_from", s.optimal_from.is_some(), &[Morris])?;
    only("flags", s.flags.is_some(), &[Sobol, Morris])?;
    if method != Grid && !file.grid.is_empty() {
        return Err(err(
            "grid",
            "grid axes are only for method = \"grid\"".into(),
        ));
    }
    if method != Grid && !file.nominal.is_empty() {
        return Err(err(
            "nominal",
            "[nominal] is for method = \"grid\"; for sobol and morris fix an input with \
             dist = \"fixed\""
                .into(),
        ));
    }
    Ok(())
}

/// The settings every method reads, defaults applied: (resamples, confidence level, batch
/// size).
pub(super) fn common_settings(
    source: &str,
    s: &SensitivitySection,
) -> Result<(u32, f64, u64), InputError> {
    let err = |key: &str, msg: String| InputError::new(source, key, msg);
    let resamples = s.resamples.unwrap_or(DEFAULT_RESAMPLES);
    if !(2..=MAX_RESAMPLES).contains(&resamples) {
        return Err(err(
            "sensitivity.resamples",
            format!(
                "must be between 2 and {MAX_RESAMPLES} (got {resamples}): an interval needs \
                 the spread of at least two resamples"
            ),
        ));
    }
    let confidence_level = s.confidence_level.unwrap_or(DEFAULT_CONFIDENCE_LEVEL);
    if !(confidence_level > 0.0 && confidence_level < 1.0) {
        return Err(err(
            "sensitivity.confidence_level",
            format!("must be strictly between 0 and 1 (got {confidence_level})"),
        ));
    }
    let batch_size = s.batch_size.unwrap_or(0);
    if batch_size > crate::sweep::config::MAX_BATCH_SIZE {
        return Err(err(
            "sensitivity.batch_size",
            format!(
                "must be between 0 and {} (got {batch_size})",
                crate::sweep::config::MAX_BATCH_SIZE
            ),
        ));
    }
    Ok((resamples, confidence_level, batch_size))
}

/// `[sensitivity.flags]`, defaults applied, each key in its range.
pub(super) fn flag_rules(source: &str, s: &SensitivitySection) -> Result<FlagRules, InputError> {
    let mut rules = FlagRules::default();
    let Some(f) = &s.flags else {
        return Ok(rules);
    };
    let err =
        |key: &str, msg: String| InputError::new(source, format!("sensitivity.flags.{key}"), msg);
    if let Some(x) = f.rare_fraction {
        if !(0.0..=1.0).contains(&x) {
            return Err(err(
                "rare_fraction",
                format!("must be between 0 and 1 (got {x})"),
            ));
        }
        rules.rare_fraction = x;
    }
    if let Some(n) = f.rare_runs {
        rules.rare_runs = n;
    }
    if let Some(x) = f.half_width {
        if !(x > 0.0 && x.is_finite()) {
            return Err(err(
                "half_width",
                format!("must be a positive number (got {x})"),
            ));
        }
        rules.half_width = x;
    }
    if let Some(x) = f.index_margin {
        if !(x >= 0.0 && x.is_finite()) {
            return Err(err("index_margin", format!("must be 0 or more (got {x})")));
        }
        rules.index_margin = x;
    }
    Ok(rules)
}

/// The analytic models bring their own inputs and run no integration: the crash model's keys
/// are refused.
pub(super) fn refuse_analytic_keys(
    source: &str,
    file: &SensitivityFile,
    model: AnalysedModel,
    method: Method,
) -> Result<(), InputError> {
    let s = &file.sensitivity;
    let err = |key: &str, msg: String| InputError::new(source, key, msg);
    if method == Method::Grid {
        return Err(err(
            "sensitivity.method",
            "grids run the crash model; the analytic models are for checking the sobol \
             and morris estimators"
                .into(),
        ));
    }
    for (key, present) in [
        ("inputs", !file.inputs.is_empty()),
        ("sensitivity.base", s.base.is_some()),
        ("sensitivity.by_case", s.by_case.is_some()),
        ("sensitivity.cases", s.cases.is_some()),
        ("sensitivity.backend", s.backend.is_some()),
        ("sensitivity.batch_size", s.batch_size.is_some()),
    ] {
        if present {
            return Err(err(
                key,
                format!(
                    "model = \"{}\" is evaluated directly on its own inputs x1..x{} (uniform): remove this key",
                    s.model.as_deref().unwrap_or(""),
                    model.analytic_inputs()
                ),
            ));
        }
    }
    Ok(())
}

/// The varied inputs, in name order: the crash model's `[inputs]` that are not fixed, or the
/// analytic model's x1, x2, ... At least one (but for grids, whose axes vary), at most
/// `MAX_INPUTS`.
pub(super) fn factors_of(
    source: &str,
    file: &SensitivityFile,
    model: AnalysedModel,
    method: Method,
) -> Result<Vec<Factor>, InputError> {
    let err = |key: &str, msg: String| InputError::new(source, key, msg);
    let factors: Vec<Factor> = if model == AnalysedModel::Crash {
        file.inputs
            .iter()
            .filter(|(_, d)| !matches!(d, Dist::Fixed { .. }))
            .map(|(name, dist)| Factor {
                name: name.clone(),
                dist: dist.clone(),
            })
            .collect()
    } else {
        let (lo, hi) = match model {
            AnalysedModel::Ishigami => (-std::f64::consts::PI, std::f64::consts::PI),
            _ => (0.0, 1.0),
        };
        (1..=model.analytic_inputs())
            .map(|k| Factor {
                name: format!("x{k}"),
                dist: Dist::Uniform { lo, hi },
            })
            .collect()
    };
    let d = factors.len();
    if method != Method::Grid && d == 0 {
        return Err(err(
            "inputs",
            "no varied input (D = 0): give at least one [inputs.NAME] with a distribution other \
             than fixed"
                .into(),
        ));
    }
    if d > MAX_INPUTS {
        return Err(err(
            "inputs",
            format!("at most {MAX_INPUTS} varied inputs (got {d})"),
        ));
    }
    Ok(factors)
}

/// The analyses to run: one (`all`) with the case an input (a factor, or fixed), or one per
/// case of `cases` with `by_case`; grids and the analytic models run one.
pub(super) fn groups_of(
    source: &str,
    file: &SensitivityFile,
    model: AnalysedModel,
    method: Method,
    cases: &[u32],
) -> Result<Vec<Group>, InputError> {
    let s = &file.sensitivity;
    let err = |key: &str, msg: String| InputError::new(source, key, msg);
    let all = || {
        vec![Group {
            name: crate::sweep::ALL_GROUP.into(),
            case: None,
        }]
    };
    let case_input = file.inputs.contains_key("case");
    if method == Method::Grid && s.by_case.is_some() {
        return Err(err(
            "sensitivity.by_case",
            "a grid runs every case of sensitivity.cases at every point: by_case is for sobol \
             and morris"
                .into(),
        ));
    }
    if model != AnalysedModel::Crash || method == Method::Grid {
        return Ok(all());
    }
    if s.by_case.unwrap_or(false) {
        if case_input {
            return Err(err(
                "sensitivity.by_case",
                "the case is an input ([inputs.case]) and fixed per analysis (by_case = true) \
                 at once: choose one"
                    .into(),
            ));
        }
        return Ok(cases
            .iter()
            .map(|c| Group {
                name: format!("case{c}"),
                case: Some(*c),
            })
            .collect());
    }
    if !case_input {
        return Err(err(
            "sensitivity.by_case",
            "the case is neither an input nor fixed per analysis: add [inputs.case] \
             (dist = \"discrete\" to analyse it as a factor, or \"fixed\") or set \
             by_case = true (one analysis per case)"
                .into(),
        ));
    }
    if s.cases.is_some() {
        return Err(err(
            "sensitivity.cases",
            "only with by_case = true or a grid (here the cases come from [inputs.case])".into(),
        ));
    }
    Ok(all())
}
