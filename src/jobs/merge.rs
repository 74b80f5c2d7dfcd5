//! The `merge` job of sweep shards: check them (`shards`), then combine their exact sums into
//! the files of a single run.

use super::manifest::Manifest;
use super::outcome::JobOutcome;
use super::shards::{
    concat_csv, read_shards, report_rejected_runs, shard_fields, shard_runs, ShardPartial,
};
use super::sweep::write_final;
use crate::config::LoadedConfig;
use crate::error::AppError;
use crate::io::output_dir::OutputDir;
use crate::io::sweep_files::*;
use crate::sweep::run::Shard;
use std::path::PathBuf;

impl ShardPartial for Partial {
    const FORMAT: &'static str = PARTIAL_FORMAT;
    const WHAT: &'static str = "sweep";

    shard_fields!();

    /// Its range, its n, its counts.
    fn check(&self) -> Result<(), String> {
        let p = self;
        if p.n != p.sweep.sweep.n {
            return Err(format!(
                "n = {} but its sweep config says n = {}",
                p.n, p.sweep.sweep.n
            ));
        }
        let range = Shard {
            index: p.shard_index,
            count: p.shard_count,
        }
        .range(p.n);
        if (p.first, p.end) != (range.start, range.end) {
            return Err(format!(
                "it holds scenarios {}..{}, but shard {}/{} of n = {} is {}..{}",
                p.first, p.end, p.shard_index, p.shard_count, p.n, range.start, range.end
            ));
        }
        let base = LoadedConfig {
            source: "merged".into(),
            config: p.base.clone(),
        };
        let cases: Vec<u32> = p.base.cases.iter().map(|c| c.id).collect();
        p.aggregate.check(&base.columns(), &cases, p.end - p.first)
    }

    fn config_difference(&self, first: &Self) -> Option<String> {
        if self.identity != first.identity {
            let recorded = |p: &Self| serde_json::json!({"sweep": p.sweep, "base": p.base});
            Some(super::shards::identity_difference(
                super::shards::first_difference(&recorded(self), &recorded(first)),
            ))
        } else if self.n != first.n {
            Some("n".into())
        } else {
            None
        }
    }

    fn differs(&self, first: &Self) -> Option<String> {
        let written = |w: bool| if w { "written" } else { "not written" };
        (self.scenarios_csv != first.scenarios_csv).then(|| {
            format!(
                "scenarios.csv {} but {}",
                written(self.scenarios_csv),
                written(first.scenarios_csv)
            )
        })
    }
}

/// A shard's failed scenarios (its failures.csv rows).
fn shard_failed(p: &Partial) -> u64 {
    p.aggregate
        .groups
        .get(crate::stats::ALL)
        .map_or(0, |g| g.failed)
}

/// Read and check every sweep shard before anything is written.
pub fn check_merge(
    shard_dirs: &[PathBuf],
    allow_mixed: bool,
) -> Result<Vec<(PathBuf, Partial)>, AppError> {
    read_shards(shard_dirs, allow_mixed)
}

/// Copy every shard's scenarios.csv, in scenario order, into one file; each must have the same
/// header and exactly its shard's rows.
fn concat_scenarios(dir: &OutputDir, parts: &[(PathBuf, Partial)]) -> Result<(), AppError> {
    let files: Vec<(PathBuf, u64)> = parts
        .iter()
        .map(|(d, p)| (d.clone(), p.end - p.first))
        .collect();
    concat_csv(dir, "scenarios.csv", &files, &|part, k, line| {
        let p = &parts[part].1;
        let index: Option<u64> = line.split(',').next().and_then(|c| c.parse().ok());
        (index != Some(p.first + k)).then(|| {
            format!(
                "row {} should be scenario {} of the shard's {}..{}",
                k + 1,
                p.first + k,
                p.first,
                p.end
            )
        })
    })
}

/// Combine checked shards into the files of a single run.
pub fn merge_job(parts: Vec<(PathBuf, Partial)>, dir: OutputDir) -> Result<JobOutcome, AppError> {
    let first = &parts[0].1;
    let mut agg = first.aggregate.clone();
    for (_, p) in &parts[1..] {
        agg.merge(&p.aggregate);
    }
    let base = LoadedConfig {
        source: "merged".into(),
        config: first.base.clone(),
    };
    write_final(&dir, &agg, &base, first.sweep.sweep.histogram_bins)?;
    if first.scenarios_csv {
        concat_scenarios(&dir, &parts)?;
    }
    // The shards' failures.csv, where a shard had failures, in scenario order.
    let failed: Vec<(PathBuf, u64)> = parts
        .iter()
        .map(|(d, p)| (d.clone(), shard_failed(p)))
        .filter(|(_, n)| *n > 0)
        .collect();
    if !failed.is_empty() {
        concat_csv(&dir, FAILURES_CSV, &failed, &|_, _, _| None)?;
    }
    let (runs, merged_from) = shard_runs(&parts);
    let manifest = Manifest {
        identity: first.identity.clone(),
        version: first.version.clone(),
        sweep: &first.sweep,
        base: &first.base,
        shard: None,
        agg: &agg,
        runs: &runs,
        merged_from: &merged_from,
        complete: true,
    };
    dir.write("manifest.json", &to_json(&manifest.json())?)?;
    let all = agg
        .groups
        .get(crate::stats::ALL)
        .cloned()
        .unwrap_or_default();
    let path = dir.commit()?;
    eprintln!(
        "merge: {} shards, {} scenarios ({} failed) -> {}",
        parts.len(),
        all.scenarios,
        all.failed,
        path.display()
    );
    report_rejected_runs(&runs);
    Ok(JobOutcome {
        path,
        unit: "scenario",
        scenarios: all.scenarios,
        failed: all.failed,
    })
}
