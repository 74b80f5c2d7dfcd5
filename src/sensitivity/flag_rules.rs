//! `[sensitivity.flags]` as the study holds it: when sobol.csv and morris.csv call an index
//! `rare_output` or `unreliable` (the judging is `stats::index_flags`, beside the tally it
//! reads).

use serde::{Deserialize, Serialize};

/// Defaults of `[sensitivity.flags]`: reading rules, not physics.
pub const DEFAULT_RARE_FRACTION: f64 = 0.01;
pub const DEFAULT_RARE_RUNS: u64 = 30;
pub const DEFAULT_HALF_WIDTH: f64 = 0.1;
pub const DEFAULT_INDEX_MARGIN: f64 = 0.1;

/// The rules, `[sensitivity.flags]` with defaults applied.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FlagRules {
    /// `rare_output` below this fraction of the runs varying (default 0.01).
    pub rare_fraction: f64,
    /// ... or below this many runs varying (default 30).
    pub rare_runs: u64,
    /// `unreliable` when an interval's half-width exceeds this (Sobol; Morris: this fraction
    /// of the output's largest μ*), default 0.1.
    pub half_width: f64,
    /// `unreliable` when a Sobol index lies outside [−margin, 1 + margin] (default 0.1).
    pub index_margin: f64,
}

impl Default for FlagRules {
    fn default() -> Self {
        Self {
            rare_fraction: DEFAULT_RARE_FRACTION,
            rare_runs: DEFAULT_RARE_RUNS,
            half_width: DEFAULT_HALF_WIDTH,
            index_margin: DEFAULT_INDEX_MARGIN,
        }
    }
}
