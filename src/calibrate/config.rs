//! Calibration configs (TOML): the `[calibration]` table (the base model config, seed, budget
//! and the search's settings), the `[parameters.NAME]` fitted and the `[[targets]]` they are
//! fitted to. Parsed with unknown keys refused; every rule checked by `check` before anything
//! runs (exit 2 naming file and key).

use crate::backend::BackendChoice;
use crate::error::InputError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Largest sizes a calibration config may ask for.
pub const MAX_BUDGET: u64 = 10_000_000;
pub const MAX_PARAMETERS: usize = 64;
pub const MAX_TARGETS: usize = 256;
pub const MAX_POPULATION: u64 = 100_000;
pub const MAX_RESTARTS: u32 = 20;
pub const MAX_PROFILE_POINTS: u32 = 101;

/// The `[calibration]` table. The optional keys' defaults are the functions below, each with
/// its reason; docs/CALIBRATION.md lists them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationSection {
    /// The model config, relative to this file.
    pub base: String,
    /// The global stage's points and CMA-ES's samples depend only on it.
    pub seed: u64,
    /// Candidates the search evaluates in all (global stage and CMA-ES; the base and the
    /// profiles come on top). One candidate is one evaluation of every case it needs.
    pub budget: u64,
    /// Candidates of the global stage (a scrambled Sobol set over the parameter box) before
    /// CMA-ES starts from its best; default `default_global`.
    #[serde(default)]
    pub global: Option<u64>,
    /// CMA-ES's first population; 0: pycma's default 4 + ⌊3 ln d⌋.
    #[serde(default)]
    pub population: u64,
    /// IPOP restarts, each doubling the population.
    #[serde(default = "default_restarts")]
    pub restarts: u32,
    /// CMA-ES's initial step, as a share of every parameter's (scaled) range.
    #[serde(default = "default_sigma0")]
    pub sigma0: f64,
    /// A run stops when its recent best objectives span less than this (pycma's tolfun).
    #[serde(default = "default_tol_fun")]
    pub tol_fun: f64,
    /// A run stops when every step is below this share of the ranges (pycma's tolx).
    #[serde(default = "default_tol_x")]
    pub tol_x: f64,
    /// Stop once the objective is at or below this.
    #[serde(default)]
    pub target_objective: f64,
    /// Points of each parameter's profile over its range (0: none).
    #[serde(default = "default_profile_points")]
    pub profile_points: u32,
    /// auto | cpu | gpu (the command line's --backend overrides it).
    #[serde(default = "default_backend")]
    pub backend: BackendChoice,
}

/// Four IPOP restarts: populations up to 16× the first, within a budget of a few thousand.
fn default_restarts() -> u32 {
    4
}

/// pycma's advice: about a quarter to a third of the range.
fn default_sigma0() -> f64 {
    0.25
}

/// Objectives are sums of squared residuals in tolerances: 1e-9 is far below one tolerance.
fn default_tol_fun() -> f64 {
    1e-9
}

/// 1e-6 of a parameter's range: below any figure's sensitivity.
fn default_tol_x() -> f64 {
    1e-6
}

/// 21 points: the profile's shape over the range at 5 % steps.
fn default_profile_points() -> u32 {
    21
}

/// A GPU when there is one (a generation runs as one batch), else the CPU.
fn default_backend() -> BackendChoice {
    BackendChoice::Auto
}

/// The global stage's size when not given: 10 candidates per parameter, at least 32, at most a
/// fifth of the budget (and never none: CMA-ES starts from its best).
pub fn default_global(parameters: usize, budget: u64) -> u64 {
    (10 * parameters as u64).max(32).min(budget / 5).max(1)
}

/// How a parameter's range is searched.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Scale {
    #[default]
    Linear,
    /// Uniform in ln(value): for a stiffness or a gain known to a factor, not to a term.
    Log,
}

/// One `[parameters.NAME]`: NAME a first-class input, a numeric dotted key of the base config,
/// a list of numbers named whole (one scale factor on every element) or one element of it
/// (`rails.upper.force_kn[2]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterSpec {
    pub lo: f64,
    pub hi: f64,
    #[serde(default)]
    pub scale: Scale,
}

/// How a curve target is rated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CurveRating {
    /// ISO/TS 18571's overall rating R in [0, 1]: the residual is (1 − R) / tolerance.
    Iso18571,
    /// The root mean square difference: the residual is RMS / tolerance.
    L2,
}

/// One `[[targets]]` entry, by `kind`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum TargetSpec {
    /// A metric of a case against a value, within `rel_tol` (a share of |value|) or `abs_tol`.
    Scalar {
        #[serde(default)]
        name: Option<String>,
        metric: String,
        case: u32,
        value: f64,
        #[serde(default)]
        rel_tol: Option<f64>,
        #[serde(default)]
        abs_tol: Option<f64>,
        #[serde(default)]
        weight: Option<f64>,
    },
    /// A metric of `case` minus the same metric of `minus_case`, against a value.
    Difference {
        #[serde(default)]
        name: Option<String>,
        metric: String,
        case: u32,
        minus_case: u32,
        value: f64,
        #[serde(default)]
        rel_tol: Option<f64>,
        #[serde(default)]
        abs_tol: Option<f64>,
        #[serde(default)]
        weight: Option<f64>,
    },
    /// A metric of case `below` at least `margin` under the same metric of case `above`: no
    /// cost when it holds, the shortfall in `abs_tol`s squared when broken.
    Ordering {
        #[serde(default)]
        name: Option<String>,
        metric: String,
        below: u32,
        above: u32,
        #[serde(default)]
        margin: f64,
        abs_tol: f64,
        #[serde(default)]
        weight: Option<f64>,
    },
    /// A flag of a case: residual 0 when it has `value`, 1 when not.
    Boolean {
        #[serde(default)]
        name: Option<String>,
        metric: String,
        case: u32,
        value: bool,
        #[serde(default)]
        weight: Option<f64>,
    },
    /// A measured curve (CSV `t_s, value`, relative to this file) against a history channel of
    /// a case over `window_s` (seconds from contact), rated by `rating`.
    Curve {
        #[serde(default)]
        name: Option<String>,
        file: String,
        channel: String,
        case: u32,
        window_s: [f64; 2],
        rating: CurveRating,
        /// iso18571: the shortfall 1 − R that counts one tolerance (default 0.06, the
        /// "excellent" grade's margin); l2: the RMS difference that does, in the channel's
        /// unit (required).
        #[serde(default)]
        tolerance: Option<f64>,
        #[serde(default)]
        weight: Option<f64>,
    },
}

/// An ISO/TS 18571 rating 0.94 or above is graded "excellent": 1 − 0.94 is one tolerance.
pub const ISO_DEFAULT_TOLERANCE: f64 = 0.06;

impl TargetSpec {
    pub fn kind(&self) -> &'static str {
        match self {
            TargetSpec::Scalar { .. } => "scalar",
            TargetSpec::Difference { .. } => "difference",
            TargetSpec::Ordering { .. } => "ordering",
            TargetSpec::Boolean { .. } => "boolean",
            TargetSpec::Curve { .. } => "curve",
        }
    }

    pub fn given_name(&self) -> Option<&str> {
        match self {
            TargetSpec::Scalar { name, .. }
            | TargetSpec::Difference { name, .. }
            | TargetSpec::Ordering { name, .. }
            | TargetSpec::Boolean { name, .. }
            | TargetSpec::Curve { name, .. } => name.as_deref(),
        }
    }

    pub fn weight(&self) -> Option<f64> {
        match self {
            TargetSpec::Scalar { weight, .. }
            | TargetSpec::Difference { weight, .. }
            | TargetSpec::Ordering { weight, .. }
            | TargetSpec::Boolean { weight, .. }
            | TargetSpec::Curve { weight, .. } => *weight,
        }
    }

    /// The name a target without one gets: what it compares.
    pub fn default_name(&self) -> String {
        match self {
            TargetSpec::Scalar { metric, case, .. } | TargetSpec::Boolean { metric, case, .. } => {
                format!("{metric}_case{case}")
            }
            TargetSpec::Difference {
                metric,
                case,
                minus_case,
                ..
            } => format!("{metric}_case{case}_minus_case{minus_case}"),
            TargetSpec::Ordering {
                metric,
                below,
                above,
                ..
            } => format!("{metric}_case{below}_below_case{above}"),
            TargetSpec::Curve { channel, case, .. } => format!("{channel}_case{case}_curve"),
        }
    }

    /// The cases the target reads.
    pub fn cases(&self) -> Vec<u32> {
        match self {
            TargetSpec::Scalar { case, .. }
            | TargetSpec::Boolean { case, .. }
            | TargetSpec::Curve { case, .. } => vec![*case],
            TargetSpec::Difference {
                case, minus_case, ..
            } => vec![*case, *minus_case],
            TargetSpec::Ordering { below, above, .. } => vec![*below, *above],
        }
    }
}

/// A calibration config file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationFile {
    pub calibration: CalibrationSection,
    pub parameters: BTreeMap<String, ParameterSpec>,
    pub targets: Vec<TargetSpec>,
}

/// Parse a calibration config's text (`source` names it in errors).
pub fn parse_calibration(source: &str, text: &str) -> Result<CalibrationFile, InputError> {
    toml::from_str(text).map_err(|e| {
        crate::config::toml_error_in(source, text, &e, &["calibration", "parameters", "targets"])
    })
}
