//! `merge` of sensitivity shards: check them (`shards`; each one's range of design units and
//! its estimates against the design), then merge their estimates (exact sums, effects, or grid
//! rows) and write the files of a single run, bit for bit.

use super::outcome::JobOutcome;
use super::sensitivity::{manifest_json, unit_outcome, write_final};
use super::shards::{
    concat_csv, read_shards, report_rejected_runs, shard_fields, shard_runs, ShardPartial,
};
use crate::analysis::shard_units;
use crate::analysis::state::{SensitivityPartial, SENSITIVITY_PARTIAL_FORMAT};
use crate::error::AppError;
use crate::io::output_dir::OutputDir;
use crate::io::sweep_files::{partial_format, to_json, RunInfo, FAILURES_CSV};
use crate::sweep::run::Shard;
use std::path::PathBuf;

impl ShardPartial for SensitivityPartial {
    const FORMAT: &'static str = SENSITIVITY_PARTIAL_FORMAT;
    const WHAT: &'static str = "sensitivity";

    shard_fields!();

    /// Its range of design units, and its estimates against the design.
    fn check(&self) -> Result<(), String> {
        let p = self;
        let shard = Shard {
            index: p.shard_index,
            count: p.shard_count,
        };
        let range = shard_units(p.meta.method, p.meta.units, shard);
        if (p.first, p.end) != (range.start, range.end) {
            return Err(format!(
                "it holds design units {}..{}, but shard {}/{} of {} is {}..{}",
                p.first, p.end, p.shard_index, p.shard_count, p.meta.units, range.start, range.end
            ));
        }
        p.state.check(&p.meta, p.first..p.end)
    }

    fn config_difference(&self, first: &Self) -> Option<String> {
        if self.identity != first.identity {
            let recorded = |p: &Self| serde_json::json!({"config": p.config, "base": p.base});
            Some(super::shards::identity_difference(
                super::shards::first_difference(&recorded(self), &recorded(first)),
            ))
        } else if self.meta != first.meta {
            let at = super::shards::first_difference(&self.meta, &first.meta);
            Some(format!(
                "meta{}",
                at.map(|a| format!(".{a}")).unwrap_or_default()
            ))
        } else if self.design_csv != first.design_csv {
            Some("design_csv".into())
        } else {
            None
        }
    }
}

/// Whether the shards are a sensitivity design's (by the first one's partial.json).
pub fn is_sensitivity(shard_dirs: &[PathBuf]) -> Result<bool, AppError> {
    match shard_dirs.first() {
        Some(d) => Ok(partial_format(d)? == SENSITIVITY_PARTIAL_FORMAT),
        None => Ok(false),
    }
}

/// Read and check every sensitivity shard before anything is written.
pub fn check_sensitivity_merge(
    shard_dirs: &[PathBuf],
    allow_mixed: bool,
) -> Result<Vec<(PathBuf, SensitivityPartial)>, AppError> {
    read_shards(shard_dirs, allow_mixed)
}

/// Combine checked shards (in shard order) into the files of a single run.
pub fn merge_sensitivity_job(
    parts: Vec<(PathBuf, SensitivityPartial)>,
    dir: OutputDir,
) -> Result<JobOutcome, AppError> {
    let first = &parts[0].1;
    let mut state = first.state.clone();
    for (_, p) in &parts[1..] {
        state.merge(&p.state);
    }
    write_final(&dir, &first.meta, &state)?;
    if first.design_csv {
        let files: Vec<(PathBuf, u64)> = parts
            .iter()
            .map(|(d, p)| (d.clone(), p.meta.runs_of(p.end - p.first)))
            .collect();
        concat_csv(&dir, "design.csv", &files, &|_, _, _| None)?;
    }
    let failed: Vec<(PathBuf, u64)> = parts
        .iter()
        .filter(|(_, p)| p.failed_runs > 0)
        .map(|(d, p)| (d.clone(), p.failed_runs))
        .collect();
    if !failed.is_empty() {
        concat_csv(&dir, FAILURES_CSV, &failed, &|_, _, _| None)?;
    }
    let (runs, merged_from) = shard_runs(&parts);
    let manifest = manifest_json(
        &first.identity,
        &first.config,
        first.base.as_ref(),
        &first.meta,
        &state,
        &runs,
        None,
        &merged_from,
    );
    dir.write("manifest.json", &to_json(&manifest)?)?;
    let total = first.meta.runs_of(first.meta.units);
    let path = dir.commit()?;
    eprintln!(
        "merge: {} sensitivity shards, {total} runs -> {}",
        parts.len(),
        path.display()
    );
    report_rejected_runs(&runs);
    Ok(unit_outcome(path, &first.meta, &state))
}
