//! The `merge` job: check shard directories, then combine them into the files of a single run.

use super::manifest::Manifest;
use super::outcome::{report_rejected, JobOutcome};
use super::sweep::write_final;
use crate::config::LoadedConfig;
use crate::error::AppError;
use crate::io::output_dir::OutputDir;
use crate::io::sweep_files::*;
use crate::sweep::run::Shard;
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};

/// Read and check every shard before anything is written (the caller takes the output's lock
/// after this): each one's checksum and invariants,
/// then the set (same sweep and version, every index once, no mix unless allowed).
pub fn check_merge(
    shard_dirs: &[PathBuf],
    allow_mixed: bool,
) -> Result<Vec<(PathBuf, Partial)>, AppError> {
    if shard_dirs.is_empty() {
        return Err(AppError::Refused(
            "merge: name at least one shard directory".into(),
        ));
    }
    let mut parts = Vec::new();
    for d in shard_dirs {
        let p = read_partial(d)?;
        check_shard(d, &p)?;
        parts.push((d.clone(), p));
    }
    let (first_dir, first) = &parts[0];
    for (d, p) in &parts[1..] {
        check_same_run(
            "sweep",
            (
                d,
                &p.version,
                p.identity == first.identity && p.n == first.n,
                p.shard_count,
            ),
            (first_dir, &first.version, first.shard_count),
        )?;
        if p.scenarios_csv != first.scenarios_csv {
            return Err(AppError::Refused(format!(
                "{}: scenarios.csv {} but {} in {}",
                d.display(),
                if p.scenarios_csv {
                    "written"
                } else {
                    "not written"
                },
                if first.scenarios_csv {
                    "written"
                } else {
                    "not written"
                },
                first_dir.display()
            )));
        }
    }
    let shards: Vec<(&PathBuf, u64, &RunInfo)> = parts
        .iter()
        .map(|(d, p)| (d, p.shard_index, &p.run))
        .collect();
    check_shard_set_and_mix(&shards, first.shard_count, allow_mixed)?;
    parts.sort_by_key(|(_, p)| p.shard_index);
    Ok(parts)
}

/// What every merge checks of its set of shards `(dir, index, run)`: every index of `count`
/// exactly once, and one backend and precision unless a mix is allowed.
pub(super) fn check_shard_set_and_mix(
    shards: &[(&PathBuf, u64, &RunInfo)],
    count: u64,
    allow_mixed: bool,
) -> Result<(), AppError> {
    let indexed: Vec<(&PathBuf, u64)> = shards.iter().map(|(d, i, _)| (*d, *i)).collect();
    check_shard_set(&indexed, count)?;
    let mut kinds: Vec<(&PathBuf, u64, String)> = shards
        .iter()
        .map(|(d, i, r)| (*d, *i, format!("{} {}", r.backend, r.precision)))
        .collect();
    // Listed in shard order, as the merged manifest lists them.
    kinds.sort_by_key(|(_, i, _)| *i);
    let kinds: Vec<(&PathBuf, String)> = kinds.into_iter().map(|(d, _, k)| (d, k)).collect();
    check_mix(&kinds, allow_mixed)
}

/// A shard `(dir, version, same config, count)` against the first `(dir, version, count)`:
/// the same crate version, and a shard of the same `what` config split as many ways.
pub(super) fn check_same_run(
    what: &str,
    shard: (&PathBuf, &str, bool, u64),
    first: (&PathBuf, &str, u64),
) -> Result<(), AppError> {
    let ((d, version, same_config, count), (first_dir, first_version, first_count)) =
        (shard, first);
    if version != first_version {
        return Err(AppError::Refused(format!(
            "{}: crate version {version} differs from {first_version} in {}",
            d.display(),
            first_dir.display()
        )));
    }
    if !same_config || count != first_count {
        return Err(AppError::Refused(format!(
            "{}: shard of a different {what} config than {}",
            d.display(),
            first_dir.display()
        )));
    }
    Ok(())
}

/// A shard's index must be below its count.
pub(super) fn check_index(partial: &Path, index: u64, count: u64) -> Result<(), AppError> {
    if count == 0 || index >= count {
        return Err(AppError::Refused(format!(
            "{}: inconsistent partial.json: shard index {index} is not below its count {count}",
            partial.display()
        )));
    }
    Ok(())
}

/// Every shard index of `count` exactly once.
fn check_shard_set(parts: &[(&PathBuf, u64)], count: u64) -> Result<(), AppError> {
    let mut seen: Vec<Vec<&PathBuf>> = vec![Vec::new(); count as usize];
    for (d, i) in parts {
        seen[*i as usize].push(d);
    }
    let dup: Vec<String> = seen
        .iter()
        .enumerate()
        .filter(|(_, v)| v.len() > 1)
        .map(|(i, v)| {
            format!(
                "{i} ({})",
                v.iter()
                    .map(|d| d.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })
        .collect();
    if !dup.is_empty() {
        return Err(AppError::Refused(format!(
            "merge: duplicated shards: {}",
            dup.join("; ")
        )));
    }
    let missing: Vec<String> = seen
        .iter()
        .enumerate()
        .filter(|(_, v)| v.is_empty())
        .map(|(i, _)| i.to_string())
        .collect();
    if !missing.is_empty() {
        return Err(AppError::Refused(format!(
            "merge: missing shards {} of {count}",
            missing.join(", "),
        )));
    }
    Ok(())
}

/// Shards of one backend and precision, unless a mix is allowed (then warned about).
fn check_mix(kinds: &[(&PathBuf, String)], allow_mixed: bool) -> Result<(), AppError> {
    if kinds.iter().all(|(_, k)| *k == kinds[0].1) {
        return Ok(());
    }
    let list: Vec<String> = kinds
        .iter()
        .map(|(d, k)| format!("{} ({k})", d.display()))
        .collect();
    if !allow_mixed {
        return Err(AppError::Refused(format!(
            "merge: the shards ran on different backends or precisions: {}; pass \
             --allow-mixed to merge them anyway (the manifest records the mix)",
            list.join(", ")
        )));
    }
    eprintln!(
        "warning: merging shards of different backends or precisions: {}",
        list.join(", ")
    );
    Ok(())
}

/// One shard's invariants: its index, its range, its n, its counts.
fn check_shard(d: &Path, p: &Partial) -> Result<(), AppError> {
    let bad = |what: String| {
        AppError::Refused(format!(
            "{}: inconsistent partial.json: {what}",
            d.join("partial.json").display()
        ))
    };
    check_index(&d.join("partial.json"), p.shard_index, p.shard_count)?;
    if p.n != p.sweep.sweep.n {
        return Err(bad(format!(
            "n = {} but its sweep config says n = {}",
            p.n, p.sweep.sweep.n
        )));
    }
    let range = Shard {
        index: p.shard_index,
        count: p.shard_count,
    }
    .range(p.n);
    if (p.first, p.end) != (range.start, range.end) {
        return Err(bad(format!(
            "it holds scenarios {}..{}, but shard {}/{} of n = {} is {}..{}",
            p.first, p.end, p.shard_index, p.shard_count, p.n, range.start, range.end
        )));
    }
    let base = LoadedConfig {
        source: "merged".into(),
        config: p.base.clone(),
    };
    let cases: Vec<u32> = p.base.cases.iter().map(|c| c.id).collect();
    p.aggregate
        .check(&base.columns(), &cases, p.end - p.first)
        .map_err(bad)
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

/// Concatenate the CSV file `name` of every shard directory, in the order given, into the
/// merged directory: the same header in each, `rows` rows each, every row passing `check`
/// (shard position, row number from 0, the line; `Some(why)` refuses).
pub(super) fn concat_csv(
    dir: &OutputDir,
    name: &str,
    files: &[(PathBuf, u64)],
    check: &dyn Fn(usize, u64, &str) -> Option<String>,
) -> Result<(), AppError> {
    let out = std::fs::File::create(dir.staging_path(name))?;
    let mut out = std::io::BufWriter::new(out);
    let mut header: Option<String> = None;
    for (part, (d, rows)) in files.iter().enumerate() {
        let path = d.join(name);
        let f = std::fs::File::open(&path)
            .map_err(|e| AppError::Refused(format!("{}: cannot read: {e}", path.display())))?;
        let mut lines = std::io::BufReader::new(f).lines();
        let h = lines
            .next()
            .transpose()?
            .ok_or_else(|| AppError::Refused(format!("{}: empty file", path.display())))?;
        match &header {
            None => {
                writeln!(out, "{h}")?;
                header = Some(h);
            }
            Some(first) if *first != h => {
                return Err(AppError::Refused(format!(
                    "{}: header differs from the first shard's",
                    path.display()
                )))
            }
            Some(_) => {}
        }
        let mut k = 0u64;
        for line in lines {
            let line = line?;
            let why = if k >= *rows {
                Some(format!("more than the shard's {rows} rows"))
            } else {
                check(part, k, &line)
            };
            if let Some(why) = why {
                return Err(AppError::Refused(format!("{}: {why}", path.display())));
            }
            writeln!(out, "{line}")?;
            k += 1;
        }
        if k != *rows {
            return Err(AppError::Refused(format!(
                "{}: {k} rows, the shard holds {rows}",
                path.display()
            )));
        }
    }
    out.into_inner().map_err(|e| e.into_error())?.sync_all()?;
    Ok(())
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
    let runs: Vec<RunInfo> = parts.iter().map(|(_, p)| p.run.clone()).collect();
    let merged_from: Vec<(PathBuf, u64)> = parts
        .iter()
        .map(|(d, p)| (d.clone(), p.shard_index))
        .collect();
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
    let rejected: u64 = runs.iter().map(|r| r.rejected).sum();
    let examples: Vec<String> = runs
        .iter()
        .flat_map(|r| r.rejected_examples.clone())
        .collect();
    report_rejected(rejected, &examples);
    Ok(JobOutcome {
        path,
        unit: "scenario",
        scenarios: all.scenarios,
        failed: all.failed,
    })
}
