//! A design's mergeable state as files hold it: what every run, shard and merge knows of the
//! design (`DesignMeta`), the method's estimates (`DesignState`, one variant per method: the one
//! place the method is dispatched), and a shard's partial.json (`SensitivityPartial`).

use super::run::{run_design, AtChunkEnd, DesignEvaluator, DesignStart, DesignWriter, Tally};
use super::{grid::GridAnalysis, morris::MorrisAnalysis, sobol::SobolAnalysis, Estimates};
use crate::error::AppError;
use crate::io::sensitivity_files::DesignFailuresCsv;
use crate::sensitivity::config::{AnalysedModel, LoadedSensitivity, Method, Settings};
use crate::sensitivity::runs::{output_names, varied_names};
use crate::stats::design_failures::DesignFailures;
use crate::stats::index_flags::FlagRules;
use crate::stats::morris_effects::MorrisGroup;
use crate::stats::sobol_analysis::SobolGroup;
use serde::{Deserialize, Serialize};
use std::ops::Range;

/// File format tag of a sensitivity shard's partial.json.
pub const SENSITIVITY_PARTIAL_FORMAT: &str = "crashsweep-sensitivity-partial-1";

/// What the final files and the manifest need to know of a design, whichever run or merge
/// writes them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DesignMeta {
    pub method: Method,
    pub model: AnalysedModel,
    /// Varied inputs (grid: axes).
    pub parameters: Vec<String>,
    pub outputs: Vec<String>,
    pub groups: Vec<String>,
    /// Design units: base rows N, trajectories r, or grid points × cases.
    pub units: u64,
    pub runs_per_unit: u64,
    pub seed: u64,
    pub resamples: u32,
    pub confidence_level: f64,
    /// Grids: the cases each point runs.
    pub cases: usize,
    /// The rules of sobol.csv's and morris.csv's `flag` column (`[sensitivity.flags]`); a
    /// shard from before the column reads as the defaults.
    #[serde(default)]
    pub flags: FlagRules,
}

impl DesignMeta {
    pub fn of(study: &LoadedSensitivity) -> Self {
        let (resamples, confidence_level) = match study.settings {
            Settings::Sobol {
                resamples,
                confidence_level,
                ..
            }
            | Settings::Morris {
                resamples,
                confidence_level,
                ..
            } => (resamples, confidence_level),
            Settings::Grid { .. } => (0, 0.0),
        };
        DesignMeta {
            method: study.method(),
            model: study.model,
            parameters: varied_names(study),
            outputs: output_names(study),
            groups: study.groups.iter().map(|g| g.name.clone()).collect(),
            units: study.units(),
            runs_per_unit: study.runs_per_unit(),
            seed: study.seed,
            resamples,
            confidence_level,
            cases: match &study.settings {
                Settings::Grid { cases, .. } => cases.len(),
                _ => 1,
            },
            flags: study.flags,
        }
    }

    /// Runs of `units` design units, every group.
    pub fn runs_of(&self, units: u64) -> u64 {
        units * self.runs_per_unit * self.groups.len() as u64
    }
}

/// The mergeable estimates of a design's analysis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DesignState {
    Sobol(Vec<SobolGroup>),
    Morris(Vec<MorrisGroup>),
    /// grid.csv's rows, formatted, in index order.
    Grid(Vec<Vec<String>>),
}

/// `DesignState` borrowed: what a checkpoint serialises (the same JSON as `DesignState`'s).
#[derive(Debug, Clone, Copy, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DesignStateRef<'a> {
    Sobol(&'a Vec<SobolGroup>),
    Morris(&'a Vec<MorrisGroup>),
    Grid(&'a Vec<Vec<String>>),
}

impl DesignStart<DesignState> {
    /// The start with a checkpoint's estimates as method `E`'s (refused if they are another's).
    fn typed<E: Estimates>(self) -> Result<DesignStart<E>, AppError> {
        let estimates = match self.estimates {
            None => None,
            Some(s) => Some(E::from_state(s).ok_or_else(|| {
                AppError::Refused("the checkpoint holds another method's estimates".into())
            })?),
        };
        Ok(DesignStart {
            units: self.units,
            estimates,
            chunk_runs: self.chunk_runs,
        })
    }
}

/// `$body` on the estimates of whichever method `$state` holds, bound to `$e`.
macro_rules! on_estimates {
    ($state:expr, $e:ident => $body:expr) => {
        match $state {
            DesignState::Sobol($e) => $body,
            DesignState::Morris($e) => $body,
            DesignState::Grid($e) => $body,
        }
    };
}

impl DesignState {
    /// Run the design units `start.units` of `study` (`meta` its `DesignMeta`; one shard, all,
    /// or what a resumed run has left, `start.estimates` its checkpoint's state) on
    /// `evaluator`, writing design.csv's rows and collecting failures.csv's (the failed runs)
    /// as they come: the finalised estimates.
    #[allow(clippy::too_many_arguments)]
    pub fn run(
        study: &LoadedSensitivity,
        meta: &DesignMeta,
        evaluator: &mut DesignEvaluator,
        design: &mut Option<DesignWriter>,
        failures: &mut DesignFailuresCsv,
        tally: &mut Tally,
        start: DesignStart<DesignState>,
        at_chunk_end: &mut AtChunkEnd,
    ) -> Result<Self, AppError> {
        let (e, d, f, t, c) = (evaluator, design, failures, tally, at_chunk_end);
        Ok(match &study.settings {
            Settings::Sobol { .. } => {
                let a = SobolAnalysis::new(study, meta);
                DesignState::Sobol(run_design(&a, e, d, f, t, start.typed()?, c)?)
            }
            Settings::Morris { .. } => {
                let a = MorrisAnalysis::new(study, meta);
                DesignState::Morris(run_design(&a, e, d, f, t, start.typed()?, c)?)
            }
            Settings::Grid { .. } => {
                let a = GridAnalysis::new(study, meta);
                DesignState::Grid(run_design(&a, e, d, f, t, start.typed()?, c)?)
            }
        })
    }

    /// The method whose estimates these are.
    pub fn method(&self) -> Method {
        match self {
            DesignState::Sobol(_) => Method::Sobol,
            DesignState::Morris(_) => Method::Morris,
            DesignState::Grid(_) => Method::Grid,
        }
    }

    /// Add another shard's estimates (checked alike: same method).
    pub fn merge(&mut self, other: &DesignState) {
        match (self, other) {
            (DesignState::Sobol(a), DesignState::Sobol(b)) => a.merge(b),
            (DesignState::Morris(a), DesignState::Morris(b)) => a.merge(b),
            (DesignState::Grid(a), DesignState::Grid(b)) => a.merge(b),
            _ => unreachable!("checked: shards of one method"),
        }
    }

    /// A shard's estimates against its design (see `Estimates::check`).
    pub fn check(&self, meta: &DesignMeta, units: Range<u64>) -> Result<(), String> {
        if self.method() != meta.method {
            return Err(format!(
                "its statistics are not those of a {:?} design",
                meta.method
            ));
        }
        on_estimates!(self, e => e.check(meta, units))
    }

    pub fn files(&self, meta: &DesignMeta) -> Vec<(&'static str, String)> {
        on_estimates!(self, e => e.files(meta))
    }

    pub fn units_and_failed(&self) -> (u64, u64) {
        on_estimates!(self, e => e.units_and_failed())
    }

    pub fn group_counts(&self) -> serde_json::Value {
        on_estimates!(self, e => e.group_counts())
    }
}

/// A shard's groups against the design's.
pub(super) fn check_groups(meta: &DesignMeta, groups: usize) -> Result<(), String> {
    if groups == meta.groups.len() {
        Ok(())
    } else {
        Err(format!(
            "{groups} groups, the design has {}",
            meta.groups.len()
        ))
    }
}

/// A sensitivity shard's partial.json body.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SensitivityPartial {
    pub identity: String,
    pub version: String,
    pub shard_index: u64,
    pub shard_count: u64,
    /// The shard's design units, [first, end).
    pub first: u64,
    pub end: u64,
    pub design_csv: bool,
    /// The shard's failed runs (its failures.csv rows; none: no file).
    #[serde(default)]
    pub failed_runs: u64,
    pub run: crate::io::sweep_files::RunInfo,
    pub config: crate::sensitivity::config::SensitivityFile,
    pub base: Option<crate::config::Config>,
    pub meta: DesignMeta,
    pub state: DesignState,
}

/// A group of estimates that drops a design unit with a failed run (Sobol, Morris): its
/// name, the units it saw, the failures of those it dropped.
pub(super) type Dropping<'a> = (&'a str, u64, &'a DesignFailures);

/// Units seen and dropped over the groups.
pub(super) fn dropping_totals<'a>(groups: impl Iterator<Item = Dropping<'a>>) -> (u64, u64) {
    groups.fold((0, 0), |(u, d), (_, units, f)| (u + units, d + f.units))
}

/// The manifest's counts per group: units run, kept (N_effective) and dropped with their
/// reasons.
pub(super) fn dropping_counts<'a>(groups: impl Iterator<Item = Dropping<'a>>) -> serde_json::Value {
    groups
        .map(|(name, units, f)| (name.to_string(), dropped_counts(units, f)))
        .collect::<serde_json::Map<_, _>>()
        .into()
}

fn dropped_counts(units: u64, f: &DesignFailures) -> serde_json::Value {
    serde_json::json!({
        "units": units,
        "n_effective": units - f.units,
        "dropped": f.units,
        "dropped_non_finite": f.non_finite,
        "dropped_v0_not_converged": f.v0_not_converged,
        "dropped_energy_residual": f.energy_residual,
        "dropped_input_rejected": f.input_rejected,
        "dropped_step_cap": f.step_cap,
    })
}
