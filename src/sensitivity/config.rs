//! Sensitivity configs (TOML): the inputs of a sweep config (`[inputs.NAME]`, any sweep
//! distribution, first-class or dotted key) plus a `[sensitivity]` table naming the method and
//! its settings, `[grid.NAME]` axes for grids and `[nominal]` values for the rest. Every rule
//! is checked here, before anything runs, naming the key.

use super::checks::*;
use super::flag_rules::FlagRules;
use crate::backend::BackendChoice;
use crate::error::InputError;
use crate::sweep::config::LoadedSweep;
use crate::sweep::dist::Dist;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// How the sensitivities are computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Saltelli's design, S1/ST(/S2) with bootstrap intervals.
    Sobol,
    /// Morris elementary effects.
    Morris,
    /// A full-factorial grid over one or two inputs.
    Grid,
}

/// What is analysed: the crash model, or an analytic test function of the literature (to
/// check the estimators against known indices).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AnalysedModel {
    Crash,
    /// Ishigami, a = 7, b = 0.1, inputs x1..x3 uniform on [−π, π].
    Ishigami,
    /// Sobol's G-function, a = (0, 1, 4.5, 9, 99, 99, 99, 99), inputs x1..x8 uniform on [0, 1].
    GFunction,
}

pub use crate::eval::analytic::G_FUNCTION_A;

impl AnalysedModel {
    /// The seam's analytic model, for the analytic ones.
    pub fn analytic(&self) -> Option<crate::eval::analytic::Analytic> {
        use crate::eval::analytic::Analytic;
        match self {
            AnalysedModel::Crash => None,
            AnalysedModel::Ishigami => Some(Analytic::Ishigami),
            AnalysedModel::GFunction => Some(Analytic::GFunction),
        }
    }

    /// The analytic models' own inputs (none for the crash model: its come from `[inputs]`).
    pub fn analytic_inputs(&self) -> usize {
        match self {
            AnalysedModel::Crash => 0,
            AnalysedModel::Ishigami => 3,
            AnalysedModel::GFunction => G_FUNCTION_A.len(),
        }
    }
}

/// Defaults and limits of the settings.
pub const DEFAULT_RESAMPLES: u32 = 1000;
pub const MAX_RESAMPLES: u32 = 10_000;
pub const DEFAULT_CONFIDENCE_LEVEL: f64 = 0.95;
pub const DEFAULT_LEVELS: u32 = 4;
pub const MAX_TRAJECTORIES: u64 = 100_000;
pub const MAX_CANDIDATES: u64 = 1000;
pub const MAX_GRID_POINTS: u64 = 1_000_000;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensitivitySection {
    /// The model config, relative to this file (the crash model only).
    pub base: Option<String>,
    pub seed: u64,
    /// sobol | morris | grid (checked here, so the error names the key).
    pub method: String,
    /// crash (default) | ishigami | g_function.
    pub model: Option<String>,
    pub backend: Option<BackendChoice>,
    pub batch_size: Option<u64>,
    /// One analysis per VDCS case (the case fixed in each), instead of the case as a factor.
    pub by_case: Option<bool>,
    /// Which cases `by_case` and grids run (default: every case of the base config).
    pub cases: Option<Vec<u32>>,
    /// design.csv: one row per run, in SALib's order.
    pub design_csv: Option<bool>,
    // Sobol.
    /// Base rows N (a power of two).
    pub n: Option<u64>,
    pub second_order: Option<bool>,
    // Sobol and Morris.
    pub resamples: Option<u32>,
    pub confidence_level: Option<f64>,
    // Morris.
    pub trajectories: Option<u64>,
    pub levels: Option<u32>,
    /// Optimal trajectory selection: draw this many candidates, keep the `trajectories` most
    /// spread (0 or absent: no selection).
    pub optimal_from: Option<u64>,
    /// Sobol and Morris: the rules of the `flag` column (`stats::index_flags`).
    pub flags: Option<FlagsSection>,
}

/// `[sensitivity.flags]`: when sobol.csv and morris.csv call an index `rare_output` or
/// `unreliable` (every key optional; defaults in `sensitivity::flag_rules`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlagsSection {
    /// Fraction of the runs an output must vary in, in [0, 1] (default 0.01).
    pub rare_fraction: Option<f64>,
    /// Runs an output must vary in (default 30).
    pub rare_runs: Option<u64>,
    /// Widest interval half-width of a readable index, > 0 (default 0.1; Morris: of the
    /// output's largest μ*).
    pub half_width: Option<f64>,
    /// How far outside [0, 1] a Sobol index may lie, ≥ 0 (default 0.1).
    pub index_margin: Option<f64>,
}

/// One grid axis: `values`, or `lo`, `hi` and `points` (evenly spaced, both ends included).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridAxis {
    pub values: Option<Vec<f64>>,
    pub lo: Option<f64>,
    pub hi: Option<f64>,
    pub points: Option<u64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensitivityFile {
    pub sensitivity: SensitivitySection,
    #[serde(default)]
    pub inputs: BTreeMap<String, Dist>,
    #[serde(default)]
    pub grid: BTreeMap<String, GridAxis>,
    #[serde(default)]
    pub nominal: BTreeMap<String, f64>,
}

/// A varied input: a Sobol or Morris factor.
#[derive(Debug, Clone, PartialEq)]
pub struct Factor {
    pub name: String,
    pub dist: Dist,
}

/// One analysis: `all` with the case a factor (or fixed), or one per case with `by_case`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Group {
    pub name: String,
    /// The case every run of the group uses; `None` when the case comes from the inputs.
    pub case: Option<u32>,
}

/// The method's settings, defaults applied.
#[derive(Debug, Clone, PartialEq)]
pub enum Settings {
    Sobol {
        n: u64,
        second_order: bool,
        resamples: u32,
        confidence_level: f64,
    },
    Morris {
        trajectories: u64,
        levels: u32,
        optimal_from: Option<u64>,
        resamples: u32,
        confidence_level: f64,
    },
    Grid {
        axes: Vec<(String, Vec<f64>)>,
        cases: Vec<u32>,
    },
}

/// A checked sensitivity config.
#[derive(Debug, Clone)]
pub struct LoadedSensitivity {
    pub source: String,
    pub file: SensitivityFile,
    pub model: AnalysedModel,
    pub settings: Settings,
    /// Sobol and Morris factors, in name order (the analytic models': x1, x2, ...).
    pub factors: Vec<Factor>,
    pub groups: Vec<Group>,
    /// The crash model's inputs as a sweep (how a run's inputs resolve into parameters).
    pub sweep: Option<LoadedSweep>,
    pub seed: u64,
    pub design_csv: bool,
    pub backend: BackendChoice,
    pub batch_size: u64,
    /// `[sensitivity.flags]`, defaults applied.
    pub flags: FlagRules,
    text: String,
}

pub(super) fn parse_enum<T: serde::de::DeserializeOwned>(
    source: &str,
    key: &str,
    v: &str,
    allowed: &str,
) -> Result<T, InputError> {
    T::deserialize(serde::de::value::StrDeserializer::<serde::de::value::Error>::new(v)).map_err(
        |_| {
            InputError::new(
                source,
                key,
                format!(
                    "unknown value `{}`: expected one of {allowed}",
                    crate::error::excerpt(v, 40)
                ),
            )
        },
    )
}

/// Load and check a sensitivity config, every rule before anything runs: the method and model,
/// the settings no other method takes, the analytic models' own inputs, the crash model's
/// inputs as a sweep, the factors, the groups, the method's settings.
pub fn load_sensitivity(path: &Path) -> Result<LoadedSensitivity, InputError> {
    let source = path.display().to_string();
    let text = crate::error::read_text(path).map_err(|e| {
        InputError::new(&source, "", format!("cannot read sensitivity config: {e}"))
    })?;
    let file: SensitivityFile = toml::from_str(&text).map_err(|e| {
        crate::config::toml_error_in(
            &source,
            &text,
            &e,
            &["sensitivity", "inputs", "grid", "nominal"],
        )
    })?;
    let s = &file.sensitivity;
    let method: Method = parse_enum(
        &source,
        "sensitivity.method",
        &s.method,
        "sobol, morris, grid",
    )?;
    let model: AnalysedModel = match &s.model {
        None => AnalysedModel::Crash,
        Some(m) => parse_enum(
            &source,
            "sensitivity.model",
            m,
            "crash, ishigami, g_function",
        )?,
    };
    refuse_other_methods_settings(&source, &file, method)?;
    let (resamples, confidence_level, batch_size) = common_settings(&source, s)?;
    let flags = flag_rules(&source, s)?;
    if model != AnalysedModel::Crash {
        refuse_analytic_keys(&source, &file, model, method)?;
    }
    let sweep = if model == AnalysedModel::Crash {
        Some(crash_sweep(
            path, &source, &text, &file, method, batch_size,
        )?)
    } else {
        None
    };
    let case_ids: Vec<u32> = sweep
        .as_ref()
        .map(|w| w.base.config.cases.iter().map(|c| c.id).collect())
        .unwrap_or_default();
    let cases = cases_of(&source, s, &case_ids)?;
    let factors = factors_of(&source, &file, model, method)?;
    let groups = groups_of(&source, &file, model, method, &cases)?;
    let d = factors.len();
    let settings = match method {
        Method::Sobol => sobol_settings(&source, s, d, groups.len(), resamples, confidence_level)?,
        Method::Morris => morris_settings(&source, s, resamples, confidence_level)?,
        Method::Grid => grid_settings(&source, &file, cases)?,
    };
    if let Some(w) = &sweep {
        crate::sweep::run::preflight(w)?;
    }
    Ok(LoadedSensitivity {
        source,
        model,
        settings,
        factors,
        groups,
        seed: s.seed,
        design_csv: file.sensitivity.design_csv.unwrap_or(false),
        backend: s.backend.unwrap_or(BackendChoice::Auto),
        batch_size,
        flags,
        sweep,
        file,
        text,
    })
}

impl Settings {
    /// The method these are the settings of.
    pub fn method(&self) -> Method {
        match self {
            Settings::Sobol { .. } => Method::Sobol,
            Settings::Morris { .. } => Method::Morris,
            Settings::Grid { .. } => Method::Grid,
        }
    }
}

impl LoadedSensitivity {
    /// How the sensitivities are computed (its settings' method).
    pub fn method(&self) -> Method {
        self.settings.method()
    }

    /// Shards of other configs or versions must not merge.
    pub fn identity(&self) -> String {
        match &self.sweep {
            Some(s) => s.identity(),
            None => format!(
                "{:016x}",
                crate::sweep::config::fnv1a64(
                    format!("{}{}", self.text, env!("CARGO_PKG_VERSION")).as_bytes()
                )
            ),
        }
    }

    /// Runs per design unit (a Sobol base row, a Morris trajectory, a grid point) per group.
    pub fn runs_per_unit(&self) -> u64 {
        let d = self.factors.len() as u64;
        match &self.settings {
            Settings::Sobol { second_order, .. } => 2 + d * if *second_order { 2 } else { 1 },
            Settings::Morris { .. } => d + 1,
            Settings::Grid { .. } => 1,
        }
    }

    /// Design units: base rows, trajectories, or grid points × cases.
    pub fn units(&self) -> u64 {
        match &self.settings {
            Settings::Sobol { n, .. } => *n,
            Settings::Morris { trajectories, .. } => *trajectories,
            Settings::Grid { axes, cases } => {
                axes.iter().map(|(_, v)| v.len() as u64).product::<u64>() * cases.len() as u64
            }
        }
    }

    /// Every run of the design, all groups.
    pub fn total_runs(&self) -> u64 {
        self.units() * self.runs_per_unit() * self.groups.len() as u64
    }
}
