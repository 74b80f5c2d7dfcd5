//! Reading a calibration config and checking every rule before anything runs: the base model
//! config, each parameter (a known key, bounds inside its valid range, lo < hi, a log scale
//! over positive values), each target (a known metric of the right kind, cases of the base,
//! tolerances and weights, a curve file that reads and covers its window, a history channel),
//! the search's sizes. Errors name the file and the key; exit 2, nothing written.

use super::config::*;
use super::space::{Parameter, Space};
use super::targets::{Target, TargetCheck};
use crate::catalogue::Kind;
use crate::config::LoadedConfig;
use crate::error::InputError;
use crate::eval::inputs::{
    base_value, check_input_name, first_class_key, input_range, key_path, list_values, KeyPath,
    FIRST_CLASS,
};
use std::path::Path;

/// A checked calibration config with its base model config and curve files.
#[derive(Debug, Clone)]
pub struct LoadedCalibration {
    pub source: String,
    pub file: CalibrationFile,
    pub base: LoadedConfig,
    /// The base config as a TOML table, for setting parameters by key.
    pub base_table: toml::Table,
    /// The base config's path as the config names it (calibrated.toml's `base`).
    pub base_path: std::path::PathBuf,
    pub space: Space,
    pub targets: Vec<Target>,
    /// The cases any target reads, ascending: each candidate runs these.
    pub cases: Vec<u32>,
    /// The global stage's size.
    pub global: u64,
    /// Both configs' and every curve file's text, for the run's identity.
    pub text: String,
}

pub fn load_calibration(path: &Path) -> Result<LoadedCalibration, InputError> {
    let source = path.display().to_string();
    let text = crate::error::read_text(path).map_err(|e| {
        InputError::new(&source, "", format!("cannot read calibration config: {e}"))
    })?;
    let file = parse_calibration(&source, &text)?;
    check_calibration(path, source, text, file)
}

/// `load_calibration` after parsing.
pub fn check_calibration(
    path: &Path,
    source: String,
    text: String,
    file: CalibrationFile,
) -> Result<LoadedCalibration, InputError> {
    let c = &file.calibration;
    let err = |key: &str, msg: String| InputError::new(&source, key, msg);
    let (base, base_table, base_text) =
        crate::sweep::config::load_base(&source, "calibration.base", path, &c.base)?;
    let base_path = path.parent().unwrap_or(Path::new(".")).join(&c.base);
    let d = file.parameters.len();
    if d == 0 || d > MAX_PARAMETERS {
        return Err(err(
            "parameters",
            format!("give 1 to {MAX_PARAMETERS} [parameters.NAME] tables (got {d})"),
        ));
    }
    if file.targets.is_empty() || file.targets.len() > MAX_TARGETS {
        return Err(err(
            "targets",
            format!(
                "give 1 to {MAX_TARGETS} [[targets]] (got {})",
                file.targets.len()
            ),
        ));
    }
    let positive = |key: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(err(key, format!("must be a positive number (got {v})")))
        }
    };
    positive("calibration.sigma0", c.sigma0)?;
    if c.sigma0 > 1.0 {
        return Err(err(
            "calibration.sigma0",
            format!(
                "is a share of each parameter's range: at most 1 (got {})",
                c.sigma0
            ),
        ));
    }
    positive("calibration.tol_fun", c.tol_fun)?;
    positive("calibration.tol_x", c.tol_x)?;
    if !c.target_objective.is_finite() || c.target_objective < 0.0 {
        return Err(err(
            "calibration.target_objective",
            format!("must be 0 or more (got {})", c.target_objective),
        ));
    }
    if c.population == 1 || c.population > MAX_POPULATION {
        return Err(err(
            "calibration.population",
            format!(
                "must be 0 (pycma's default) or 2 to {MAX_POPULATION} (got {})",
                c.population
            ),
        ));
    }
    if c.restarts > MAX_RESTARTS {
        return Err(err(
            "calibration.restarts",
            format!("at most {MAX_RESTARTS} (got {})", c.restarts),
        ));
    }
    if c.profile_points > MAX_PROFILE_POINTS || matches!(c.profile_points, 1 | 2) {
        return Err(err(
            "calibration.profile_points",
            format!(
                "must be 0 (no profiles) or 3 to {MAX_PROFILE_POINTS} (got {})",
                c.profile_points
            ),
        ));
    }
    let global = c.global.unwrap_or(default_global(d, c.budget));
    let lambda = match c.population {
        0 => 4 + (3.0 * (d as f64).ln()).floor() as u64,
        p => p,
    };
    if c.budget > MAX_BUDGET || c.budget < global + lambda {
        return Err(err(
            "calibration.budget",
            format!(
                "must leave CMA-ES one generation after the global stage: at least {} \
                 (global {global} + population {lambda}) and at most {MAX_BUDGET} (got {})",
                global + lambda,
                c.budget
            ),
        ));
    }
    if c.global == Some(0) {
        return Err(err(
            "calibration.global",
            "must be at least 1: CMA-ES starts from the global stage's best".into(),
        ));
    }
    let mut parameters = Vec::with_capacity(d);
    for (name, spec) in &file.parameters {
        parameters.push(check_parameter(&source, &base, &base_table, name, spec)?);
    }
    check_overlaps(&source, &parameters)?;
    let check = TargetCheck {
        source: &source,
        dir: path.parent().unwrap_or(Path::new(".")),
        base: &base,
    };
    let mut targets = Vec::with_capacity(file.targets.len());
    let mut curve_text = String::new();
    for (i, spec) in file.targets.iter().enumerate() {
        let t = check.target(i, spec)?;
        if let Some(curve) = &t.curve {
            curve_text.push_str(&format!("\n---\n{:?}", curve.reference));
        }
        if let Some(other) = targets.iter().position(|o: &Target| o.name == t.name) {
            return Err(err(
                &format!("targets[{i}].name"),
                format!(
                    "`{}` is also targets[{other}]'s name: give each target its own `name`",
                    t.name
                ),
            ));
        }
        targets.push(t);
    }
    let mut cases: Vec<u32> = targets.iter().flat_map(|t| t.spec.cases()).collect();
    cases.sort_unstable();
    cases.dedup();
    let text = format!("{text}\n---\n{base_text}{curve_text}");
    Ok(LoadedCalibration {
        source,
        file,
        base,
        base_table,
        base_path,
        space: Space { parameters },
        targets,
        cases,
        global,
        text,
    })
}

/// One parameter: a known key, its bounds inside the key's valid range.
fn check_parameter(
    source: &str,
    base: &LoadedConfig,
    table: &toml::Table,
    name: &str,
    spec: &ParameterSpec,
) -> Result<Parameter, InputError> {
    let key = parameter_key(name);
    let err = |sub: &str, msg: String| InputError::new(source, format!("{key}{sub}"), msg);
    if name == "case" {
        return Err(err(
            "",
            "the case is not a parameter: targets name the cases they read".into(),
        ));
    }
    check_input_name(source, &base.source, Some(table), name).map_err(|mut e| {
        e.key = key.clone();
        e
    })?;
    // None: a first-class input (checked above, so no key of the table).
    let path = key_path(table, name).filter(|_| !FIRST_CLASS.contains(&name));
    if !(spec.lo.is_finite() && spec.hi.is_finite()) || spec.lo >= spec.hi {
        return Err(err(
            "",
            format!(
                "needs finite bounds with lo < hi (got lo = {}, hi = {})",
                spec.lo, spec.hi
            ),
        ));
    }
    if spec.scale == Scale::Log && spec.lo <= 0.0 {
        return Err(err(
            ".scale",
            format!("a log scale needs lo > 0 (got lo = {})", spec.lo),
        ));
    }
    let (base_value, range_key) = match path {
        None => {
            let k = first_class_key(name).expect("a first-class input other than the case");
            (
                crate::config::ranges::range_of(k).map(|r| r.values(&base.config)[0]),
                k,
            )
        }
        Some(p) => (base_value(table, name), p.key()),
    };
    let base_value = base_value.unwrap_or(f64::NAN);
    let range = match path {
        Some(KeyPath::Factor(_)) | Some(KeyPath::Element(..)) => {
            crate::config::ranges::range_of(range_key)
        }
        _ => input_range(name),
    };
    let Some(range) = range else {
        return Err(err(
            "",
            format!("`{range_key}` has no declared valid range, so it cannot be fitted"),
        ));
    };
    if range.integer {
        return Err(err(
            "",
            format!("`{range_key}` takes whole numbers: only real-valued keys are fitted"),
        ));
    }
    if let Some(KeyPath::Factor(k)) = path {
        if spec.lo <= 0.0 {
            return Err(err(
                ".lo",
                format!("a scale factor on every element of `{k}` must be positive"),
            ));
        }
        let values = list_values(table, k).unwrap_or_default();
        for factor in [spec.lo, spec.hi] {
            if let Some(v) = values.iter().find(|v| !range.contains(*v * factor)) {
                return Err(err(
                    "",
                    format!(
                        "the factor {factor} takes `{k}`'s element {v} to {} outside its valid \
                         range {}",
                        v * factor,
                        range.describe()
                    ),
                ));
            }
        }
    } else if !range.contains_interval(spec.lo, spec.hi) {
        return Err(err(
            "",
            format!(
                "the bounds [{}, {}] reach outside `{range_key}`'s valid range {}",
                spec.lo,
                spec.hi,
                range.describe()
            ),
        ));
    }
    Ok(Parameter {
        name: name.to_string(),
        lo: spec.lo,
        hi: spec.hi,
        scale: spec.scale,
        base_value,
        key: range_key.to_string(),
        factor: matches!(path, Some(KeyPath::Factor(_))),
    })
}

/// `parameters.NAME` as TOML writes it: NAME quoted when it holds a dot or a bracket (as the
/// config must write it), so that the key an error names is the one to look for.
pub fn parameter_key(name: &str) -> String {
    let bare = !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if bare {
        format!("parameters.{name}")
    } else {
        format!(
            "parameters.\"{}\"",
            name.replace('\\', "\\\\").replace('"', "\\\"")
        )
    }
}

/// No two parameters set one value: a first-class input and its key (or a key its propagation
/// rule changes: the mass scales I_yy), or a list's factor and one of its elements (which
/// would apply in an order the config does not show).
fn check_overlaps(source: &str, parameters: &[Parameter]) -> Result<(), InputError> {
    // The keys a first-class input changes besides its own (its propagation rule).
    let feeds = |p: &Parameter| -> &[&str] {
        match p.name.as_str() {
            "mass_kg" => &["vehicle.iyy_kgm2"],
            _ => &[],
        }
    };
    for (i, a) in parameters.iter().enumerate() {
        for b in &parameters[..i] {
            let same = a.name == b.name
                || (a.key == b.key && (a.factor || b.factor))
                || (a.key == b.key && !a.name.contains('[') && !b.name.contains('['))
                || feeds(a).contains(&b.key.as_str())
                || feeds(b).contains(&a.key.as_str());
            if same {
                return Err(InputError::new(
                    source,
                    parameter_key(&a.name),
                    format!(
                        "sets `{}` as parameters.{} does: fit each value once (a list either \
                         by one factor or element by element)",
                        a.key, b.name
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// The metric `name` of the base config's columns and whether it is a flag.
pub fn column_kind(base: &LoadedConfig, name: &str) -> Option<Kind> {
    base.columns()
        .iter()
        .find(|c| c.name == name)
        .map(|c| c.kind)
}
