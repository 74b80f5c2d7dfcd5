//! `merge` of sensitivity shards: check every shard (checksum, identity, version, its range of
//! design units, each index once, one backend unless allowed), then fold their exact sums (or
//! effects, or grid rows) together and write the files of a single run, bit for bit.

use super::merge::{check_index, check_same_run, check_shard_set_and_mix, concat_csv};
use super::outcome::{report_rejected, JobOutcome};
use super::sensitivity::{design_range, manifest_json, unit_outcome, write_final};

use crate::error::AppError;
use crate::io::output_dir::OutputDir;
use crate::io::sensitivity_files::*;
use crate::io::sweep_files::{partial_format, read_envelope, to_json, RunInfo};
use crate::sensitivity::config::Method;
use crate::sweep::run::Shard;
use std::path::PathBuf;

/// Whether the shards are a sensitivity design's (by the first one's partial.json).
pub fn is_sensitivity(shard_dirs: &[PathBuf]) -> Result<bool, AppError> {
    match shard_dirs.first() {
        Some(d) => Ok(partial_format(d)? == SENSITIVITY_PARTIAL_FORMAT),
        None => Ok(false),
    }
}

/// Read and check every shard before anything is written.
pub fn check_sensitivity_merge(
    shard_dirs: &[PathBuf],
    allow_mixed: bool,
) -> Result<Vec<(PathBuf, SensitivityPartial)>, AppError> {
    let mut parts: Vec<(PathBuf, SensitivityPartial)> = Vec::new();
    for d in shard_dirs {
        let p: SensitivityPartial = read_envelope(d, SENSITIVITY_PARTIAL_FORMAT)?;
        let bad = |what: String| {
            AppError::Refused(format!(
                "{}: inconsistent partial.json: {what}",
                d.join("partial.json").display()
            ))
        };
        check_index(&d.join("partial.json"), p.shard_index, p.shard_count)?;
        let shard = Shard {
            index: p.shard_index,
            count: p.shard_count,
        };
        let range = design_range(p.meta.method, p.meta.units, shard);
        if (p.first, p.end) != (range.start, range.end) {
            return Err(bad(format!(
                "it holds design units {}..{}, but shard {}/{} of {} is {}..{}",
                p.first, p.end, p.shard_index, p.shard_count, p.meta.units, range.start, range.end
            )));
        }
        check_state(&p).map_err(bad)?;
        if let Some((d0, first)) = parts.first() {
            let same = p.identity == first.identity
                && p.meta == first.meta
                && p.design_csv == first.design_csv;
            check_same_run(
                "sensitivity",
                (d, &p.version, same, p.shard_count),
                (d0, &first.version, first.shard_count),
            )?;
        }
        parts.push((d.clone(), p));
    }
    let shards: Vec<(&PathBuf, u64, &RunInfo)> = parts
        .iter()
        .map(|(d, p)| (d, p.shard_index, &p.run))
        .collect();
    check_shard_set_and_mix(&shards, parts[0].1.shard_count, allow_mixed)?;
    parts.sort_by_key(|(_, p)| p.shard_index);
    Ok(parts)
}

/// A shard's state against its own design: one group per design group, each of the design's
/// shape and counting exactly the shard's units (a damaged or crafted file is refused, never
/// merged short or with a panic).
fn check_state(p: &SensitivityPartial) -> Result<(), String> {
    let m = &p.meta;
    let (d, outputs) = (m.parameters.len(), m.outputs.len());
    let groups = |n: usize| {
        if n == m.groups.len() {
            Ok(())
        } else {
            Err(format!("{n} groups, the design has {}", m.groups.len()))
        }
    };
    let method_ok = matches!(
        (&p.state, m.method),
        (DesignState::Sobol(_), Method::Sobol)
            | (DesignState::Morris(_), Method::Morris)
            | (DesignState::Grid(_), Method::Grid)
    );
    if !method_ok {
        return Err(format!(
            "its statistics are not those of a {:?} design",
            m.method
        ));
    }
    match &p.state {
        DesignState::Sobol(gs) => {
            groups(gs.len())?;
            for (g, name) in gs.iter().zip(&m.groups) {
                g.check(
                    name,
                    d,
                    outputs,
                    p.end - p.first,
                    m.seed,
                    m.resamples as usize,
                )?;
            }
        }
        DesignState::Morris(gs) => {
            groups(gs.len())?;
            for (g, name) in gs.iter().zip(&m.groups) {
                g.check(name, d, outputs, p.first..p.end)?;
            }
        }
        DesignState::Grid(rows) => {
            let cells = 2 + d + outputs + 1;
            if rows.len() as u64 != p.end - p.first || rows.iter().any(|r| r.len() != cells) {
                return Err(format!(
                    "its grid rows are not the shard's {} runs of {cells} cells",
                    p.end - p.first
                ));
            }
        }
    }
    Ok(())
}

/// Combine checked shards (in shard order) into the files of a single run.
pub fn merge_sensitivity_job(
    parts: Vec<(PathBuf, SensitivityPartial)>,
    dir: OutputDir,
) -> Result<JobOutcome, AppError> {
    let first = &parts[0].1;
    let mut state = first.state.clone();
    for (_, p) in &parts[1..] {
        match (&mut state, &p.state) {
            (DesignState::Sobol(a), DesignState::Sobol(b)) => {
                a.iter_mut().zip(b).for_each(|(x, y)| x.merge(y))
            }
            (DesignState::Morris(a), DesignState::Morris(b)) => {
                a.iter_mut().zip(b).for_each(|(x, y)| x.merge(y))
            }
            (DesignState::Grid(a), DesignState::Grid(b)) => a.extend(b.iter().cloned()),
            _ => unreachable!("checked: same method"),
        }
    }
    write_final(&dir, &first.meta, &state)?;
    if first.design_csv {
        concat_design(&dir, &parts)?;
    }
    let runs: Vec<RunInfo> = parts.iter().map(|(_, p)| p.run.clone()).collect();
    let merged_from: Vec<(PathBuf, u64)> = parts
        .iter()
        .map(|(d, p)| (d.clone(), p.shard_index))
        .collect();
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
    let total = first.meta.units * first.meta.runs_per_unit * first.meta.groups.len() as u64;
    let path = dir.commit()?;
    eprintln!(
        "merge: {} sensitivity shards, {total} runs -> {}",
        parts.len(),
        path.display()
    );
    let rejected: u64 = runs.iter().map(|r| r.rejected).sum();
    let examples: Vec<String> = runs
        .iter()
        .flat_map(|r| r.rejected_examples.clone())
        .collect();
    report_rejected(rejected, &examples);
    Ok(unit_outcome(path, &first.meta, &state))
}

/// Every shard's design.csv, in shard order, into one: same header, exactly its runs.
fn concat_design(dir: &OutputDir, parts: &[(PathBuf, SensitivityPartial)]) -> Result<(), AppError> {
    let files: Vec<(PathBuf, u64)> = parts
        .iter()
        .map(|(d, p)| {
            let runs = (p.end - p.first) * p.meta.runs_per_unit * p.meta.groups.len() as u64;
            (d.clone(), runs)
        })
        .collect();
    concat_csv(dir, "design.csv", &files, &|_, _, _| None)
}
