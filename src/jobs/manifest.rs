//! manifest.json of a sweep, a shard and a merge: one builder for all three.

use crate::io::sweep_files::{group_counts, RunInfo};
use crate::stats::SweepAgg;
use crate::sweep::run::Shard;
use serde_json::json;
use std::path::PathBuf;

/// manifest.json, the same for a sweep, a shard and a merge.
pub(super) struct Manifest<'a> {
    pub(super) identity: String,
    pub(super) version: String,
    pub(super) sweep: &'a crate::sweep::config::SweepFile,
    pub(super) base: &'a crate::config::Config,
    /// The shard and its range, for a sweep run.
    pub(super) shard: Option<(Shard, u64, u64)>,
    pub(super) agg: &'a SweepAgg,
    /// One per run: the sweep's own, or every merged shard's.
    pub(super) runs: &'a [RunInfo],
    pub(super) merged_from: &'a [(PathBuf, u64)],
    pub(super) complete: bool,
}

impl Manifest<'_> {
    /// The integrator (with the adaptive one's pair before contact) and what it cost: totals
    /// and means per scenario of the accepted steps, rejected steps and right-hand sides over
    /// the scenarios that did not fail.
    fn solver(&self, all: &crate::stats::aggregate::GroupAgg) -> serde_json::Value {
        let s = &self.base.schedule;
        let mut m = json!({ "method": s.method });
        if s.method_descriptor().adaptive() {
            m["precrash_pair"] = json!(s.precrash_pair);
        }
        for name in ["steps", "steps_rejected", "rhs_evals"] {
            let Some(i) = self.agg.continuous.iter().position(|c| c == name) else {
                continue;
            };
            let Some(agg) = all.metrics.get(i) else {
                continue;
            };
            let total = agg.sum.value();
            m[name] = json!({
                "total": total,
                "per_scenario": total / (agg.n.max(1) as f64),
                "scenarios": agg.n,
            });
        }
        m
    }

    pub(super) fn json(&self) -> serde_json::Value {
        let all = self
            .agg
            .groups
            .get(crate::stats::ALL)
            .cloned()
            .unwrap_or_default();
        let same = |f: &dyn Fn(&RunInfo) -> String| same_or_mixed(self.runs, f);
        let wall: f64 = self.runs.iter().map(|r| r.wall_time_s).sum();
        let rejected: u64 = self.runs.iter().map(|r| r.rejected).sum();
        let mut m = json!({
            "crate": "crashsweep",
            "version": self.version,
            "identity": self.identity,
            "sweep_config": self.sweep,
            "base_config": self.base,
            "seed": self.sweep.sweep.seed,
            "n": self.sweep.sweep.n,
            "scenarios": all.scenarios,
            "failed": all.failed,
            "input_rejected": rejected,
            "groups": group_counts(self.agg),
            "backend": same(&|r| r.backend.clone()),
            "adapter": same(&|r| r.adapter.clone().unwrap_or_default()),
            "precision": same(&|r| r.precision.clone()),
            "description": same(&|r| r.description.clone()),
            "wall_time_s": wall,
            "scenarios_per_s": all.scenarios as f64 / wall.max(1e-9),
            "complete": self.complete,
            "solver": self.solver(&all),
        });
        if let Some((shard, first, end)) = self.shard {
            m["shard"] =
                json!({ "index": shard.index, "count": shard.count, "first": first, "end": end });
            m["rejected_examples"] = json!(self.runs[0].rejected_examples);
            if let Some(c) = &self.runs[0].checkpoints {
                m["checkpoints"] = json!(c);
            }
        } else {
            m["mixed"] = json!(self
                .runs
                .windows(2)
                .any(|w| { (&w[0].backend, &w[0].precision) != (&w[1].backend, &w[1].precision) }));
            m["wall_time_note"] = json!(
                "wall_time_s is the shards' wall times added up; scenarios_per_s is per worker"
            );
            m["shards"] = json!(self
                .merged_from
                .iter()
                .zip(self.runs)
                .map(|((dir, index), r)| json!({
                    "dir": dir.display().to_string(),
                    "index": index,
                    "backend": r.backend,
                    "adapter": r.adapter,
                    "precision": r.precision,
                    "description": r.description,
                    "wall_time_s": r.wall_time_s,
                    "scenarios_per_s": r.scenarios_per_s,
                    "rejected": r.rejected,
                }))
                .collect::<Vec<_>>());
        }
        m
    }
}

/// What every run says, or `mixed`.
pub(super) fn same_or_mixed(runs: &[RunInfo], f: &dyn Fn(&RunInfo) -> String) -> String {
    let first = runs.first().map(f).unwrap_or_default();
    if runs.iter().all(|r| f(r) == first) {
        first
    } else {
        "mixed".into()
    }
}
