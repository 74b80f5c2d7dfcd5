//! The per-method and per-model checks of a sensitivity config (`load_sensitivity` calls them
//! in order, each naming the key it refuses): the crash model's inputs as a sweep, the cases,
//! the Sobol, Morris and grid settings, a grid axis's values.

use super::config::*;
use crate::backend::BackendChoice;
use crate::error::InputError;
use crate::sweep::config::{check_sweep, LoadedSweep, SweepFile, SweepSection, MAX_N};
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
            if let Some(rest) = e.key.strip_prefix("inputs.") {
                let name = rest.split('.').next().unwrap_or(rest);
                if file.grid.contains_key(name) {
                    e.key = format!("grid.{rest}");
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

/// A grid axis's values, checked.
pub(super) fn axis_values(source: &str, name: &str, a: &GridAxis) -> Result<Vec<f64>, InputError> {
    let key = format!("grid.{name}");
    let err = |k: &str, m: &str| InputError::new(source, format!("{key}{k}"), m.to_string());
    match (&a.values, a.lo, a.hi, a.points) {
        (Some(v), None, None, None) => {
            if v.is_empty() {
                return Err(err(
                    ".values",
                    "is empty: a grid axis needs at least one point",
                ));
            }
            if v.iter().any(|x| !x.is_finite()) {
                return Err(err(".values", "must be finite numbers"));
            }
            Ok(v.clone())
        }
        (None, Some(lo), Some(hi), Some(points)) => {
            if points == 0 {
                return Err(err(".points", "is 0: a grid axis needs at least one point"));
            }
            if points > MAX_GRID_POINTS {
                return Err(err(".points", "too many points"));
            }
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(err("", "needs finite lo <= hi"));
            }
            if points == 1 && lo != hi {
                return Err(err(
                    ".points",
                    "is 1 but lo != hi: give values = [x] for one point",
                ));
            }
            Ok((0..points)
                .map(|k| {
                    if points == 1 {
                        lo
                    } else {
                        lo + (hi - lo) * k as f64 / (points - 1) as f64
                    }
                })
                .collect())
        }
        _ => Err(err(
            "",
            "give either values = [...] or lo, hi and points (evenly spaced, ends included)",
        )),
    }
}
