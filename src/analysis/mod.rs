//! Analyses as types. An analysis (Sobol indices, Morris effects, a grid; calibration and
//! rare-event estimation to come) is two things: its **design** in a run ([`Analysis`]: which
//! runs, cut into chunks, and how each chunk's results fold into its estimates) and its
//! **estimates** ([`Estimates`]: what a shard keeps in partial.json, how shards merge, how a
//! whole design finalises into files and counts). One runner (`run`) drives any analysis
//! through the evaluation seam's pipeline; one merge combines any analysis' shards
//! (`jobs::sensitivity_merge`). The method is dispatched in one place, `state`'s
//! [`state::DesignState`] (the mergeable estimates, a serde-tagged enum as partial.json holds
//! them) and its `run`.
//!
//! This layer sits above `io`, not beside `sweep`: an analysis folds into `stats`'s estimators
//! and writes `io`'s formats. The designs it draws (`sensitivity`: Saltelli rows, Morris
//! trajectories, grid points) stay below, beside `sweep`, as pure functions of the config.

pub mod bounds;
pub mod cmaes;
pub mod grid;
pub mod morris;
pub mod run;
pub mod sobol;
pub mod state;

use crate::sensitivity::config::Method;
use crate::sensitivity::runs::{DesignRun, Evaluated};
use crate::sweep::run::Shard;
use state::DesignMeta;
use std::ops::Range;

/// A method's design in a run: its runs, chunk by chunk, and how their results fold.
pub trait Analysis: Sync {
    type Estimates: Estimates;
    /// Design units per chunk of about `chunk_runs` runs (a chunk holds every group's runs of
    /// its units).
    fn units_per_chunk(&self, chunk_runs: u64) -> u64;
    /// The runs of design units `units`, every group, in the order `fold` takes them.
    fn runs(&self, units: Range<u64>) -> Vec<DesignRun>;
    /// The design units every run evaluates before its first chunk, whichever units it runs
    /// (a shard too), for `start`: the Sobol sums' shift comes from the first base row.
    fn start_units(&self) -> Range<u64> {
        0..0
    }
    /// The estimates of no run yet, from the results of `start_units`'s runs (in `runs`'s
    /// order).
    fn start(&self, first: &[Evaluated]) -> Self::Estimates;
    /// Fold one chunk's runs and their results (in `runs`'s order) into the estimates, saying
    /// how many of them are folded as it goes (`folded(k)`, the progress counts them: a Sobol
    /// chunk's bootstrap takes as long as its evaluation, or longer).
    fn fold(
        &self,
        estimates: &mut Self::Estimates,
        runs: &[DesignRun],
        evals: &[Evaluated],
        folded: &mut dyn FnMut(usize),
    );
}

/// What a method's estimates do, whether a run or a merge holds them.
pub trait Estimates: Clone + Send + Sync {
    /// The estimates as a checkpoint holds them (the method's variant, borrowed).
    fn as_state(&self) -> state::DesignStateRef<'_>;
    /// The estimates of a checkpoint's state, if it is this method's.
    fn from_state(state: state::DesignState) -> Option<Self>;
    /// The shard's last runs are in (the Sobol bootstrap flushes its open block).
    fn finalise(&mut self) {}
    /// Add another shard's estimates (shards in order).
    fn merge(&mut self, other: &Self);
    /// A shard's estimates against the design, for the design units `units`: a damaged or
    /// crafted partial.json is refused, never merged short or with a panic.
    fn check(&self, meta: &DesignMeta, units: Range<u64>) -> Result<(), String>;
    /// The files of a whole design: (file name, contents).
    fn files(&self, meta: &DesignMeta) -> Vec<(&'static str, String)>;
    /// Design units run and those that failed (dropped), over every group.
    fn units_and_failed(&self) -> (u64, u64);
    /// The manifest's per-group counts.
    fn group_counts(&self) -> serde_json::Value;
}

/// What a method calls its design unit, in each place that names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UnitNames {
    /// design.csv's column.
    pub column: &'static str,
    /// The job's outcome (`N base rows, M failed`).
    pub one: &'static str,
    /// The pieces a design can be sharded into.
    pub pieces: &'static str,
    /// manifest.json's `units_meaning`.
    pub meaning: &'static str,
}

pub fn unit_names(method: Method) -> UnitNames {
    match method {
        Method::Sobol => UnitNames {
            column: "base_row",
            one: "base row",
            pieces: "blocks of base rows",
            meaning: "base rows",
        },
        Method::Morris => UnitNames {
            column: "trajectory",
            one: "trajectory",
            pieces: "trajectories",
            meaning: "trajectories",
        },
        Method::Grid => UnitNames {
            column: "run",
            one: "grid run",
            pieces: "grid runs",
            meaning: "grid points × cases",
        },
    }
}

/// The pieces a design of `units` can be sharded into: Sobol base rows go by bootstrap blocks
/// (a block is never split, see stats::bootstrap), the others unit by unit.
pub fn shard_pieces(method: Method, units: u64) -> u64 {
    match method {
        Method::Sobol => units.div_ceil(crate::stats::bootstrap::BLOCK_ROWS),
        Method::Morris | Method::Grid => units,
    }
}

/// A shard's design units.
pub fn shard_units(method: Method, units: u64, shard: Shard) -> Range<u64> {
    match method {
        Method::Sobol => crate::stats::bootstrap::block_range(units, shard.index, shard.count),
        Method::Morris | Method::Grid => shard.range(units),
    }
}
